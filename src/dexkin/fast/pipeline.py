"""The full pipeline in one call: matrices, section 4 tests, inverse and forward solves.

:func:`run_pipeline` (also :meth:`FastPipeline.__call__`) takes a batch of states and the
motion to solve for, and returns everything the controller or the sweep needs.  Two backends
compute the same numbers:

* ``"numba"`` — one compiled loop over the batch (:mod:`dexkin.fast._kernels`), used when
  Numba is installed and the grasp fits it (ellipsoid/sphere/spheroid, plane and cylinder
  charts, built-in contact models, one contact per finger, blocks with n_f ≤ 6 columns and
  ``6 + CDOF ≤ 6m``);
* ``"numpy"`` — :meth:`CompiledGrasp.evaluate`, :func:`~dexkin.fast.analysis.analyse` and the
  batched solves, for everything else.

``backend="auto"`` picks the first that applies.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import EPS, FEASIBILITY_RTOL, RANK_RTOL
from dexkin._validation import as_float_array, as_int, broadcast_batch, call_guarded
from dexkin.analysis.instantaneous import ForwardSolution, InverseSolution
from dexkin.analysis.kinematic import DeterminacyTest, ManipulabilityTest
from dexkin.analysis.linalg import check_tolerance
from dexkin.exceptions import DexkinError, ShapeError
from dexkin.fast.analysis import analyse, solve_forward, solve_inverse
from dexkin.fast.compiled import (
    _FIXED,
    _GENERAL,
    _PURE,
    _ROLL,
    CompiledGrasp,
)
from dexkin.surfaces import Cylinder, Ellipsoid, Plane
from dexkin.surfaces.base import Surface

__all__ = ["FastPipeline", "PipelineResult", "numba_available", "run_pipeline"]

F = NDArray[np.float64]


def numba_available() -> bool:
    """True when Numba can be imported (the compiled backend is possible)."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


class PipelineResult(NamedTuple):
    """Everything of one pipeline call (batch axes ``...`` of the input).

    Attributes:
        J_oc: ``(..., 6m, 6 + CDOF)``.
        J_f: ``(..., 6m, n)``.
        G: ``(..., 6, Σk)``.
        J_h: ``(..., Σk, n)``.
        manipulability: as :func:`dexkin.analysis.manipulable`.
        determinacy: as :func:`dexkin.analysis.kinematically_determined`.
        inverse: as :func:`dexkin.analysis.solve_inverse` (dextrous, ``bases=False``).
        forward: as :func:`dexkin.analysis.solve_forward` (``breaking=False, bases=False``).
        backend: ``"numba"`` or ``"numpy"``.
    """

    J_oc: F
    J_f: F
    G: F
    J_h: F
    manipulability: ManipulabilityTest
    determinacy: DeterminacyTest
    inverse: InverseSolution
    forward: ForwardSolution
    backend: str


def _surface_code(s: Surface) -> tuple[int, list[float]] | None:
    from dexkin.fast import _kernel_codes as kc

    d = type(s).derivatives
    if d is Ellipsoid.derivatives and isinstance(s, Ellipsoid):
        return kc.ELLIPSOID, [s.a, s.b, s.c]
    if d is Plane.derivatives and isinstance(s, Plane):
        return kc.PLANE, [0.0, 0.0, 0.0]
    if d is Cylinder.derivatives and isinstance(s, Cylinder):
        return kc.CYLINDER, [s.radius, 0.0, 0.0]
    return None


class FastPipeline:
    """The full pipeline of a compiled grasp (module docstring).

    Args:
        compiled: a :class:`CompiledGrasp` (or a Grasp, compiled here).
        backend: ``"auto"``, ``"numba"`` or ``"numpy"``.

    Raises:
        DexkinError: ``backend="numba"`` when Numba is missing or the grasp does not fit it.
    """

    def __init__(self, compiled: CompiledGrasp, backend: str = "auto") -> None:
        if not isinstance(compiled, CompiledGrasp):
            compiled = CompiledGrasp(compiled)
        self.cg = cg = compiled
        if backend not in ("auto", "numba", "numpy"):
            raise DexkinError(f"backend must be 'auto', 'numba' or 'numpy'; got {backend!r}")
        why = self._numba_unfit()
        if backend == "numba" and why:
            raise DexkinError(f"the numba backend is not available: {why}")
        self.backend = "numba" if backend != "numpy" and not why else "numpy"
        self._consts: tuple[object, ...] = ()
        if self.backend == "numba":
            self._prepare_numba()
        self._c = 6 + cg.cdof
        self._W = int(sum(cg.wrench_dims))

    def _numba_unfit(self) -> str:
        cg = self.cg
        if not numba_available():
            return "Numba is not installed (pip install numba)"
        if not cg.block_diagonal:
            return "a finger carries several contacts (J_f is not block diagonal)"
        if any(len(c) > 6 for c in cg._cols_idx):
            return "a finger has more than 6 joints"
        if 6 + cg.cdof > 6 * cg.m:
            return "6 + CDOF exceeds 6m (J_oc cannot have full column rank)"
        if any(k not in (_PURE, _ROLL, _GENERAL, _FIXED) for k in cg._kinds):
            return "a contact model's J_gc is not built in"
        surfs = [grp.surface for grp in cg._obj_groups + cg._fin_groups]
        if any(_surface_code(s) is None for s in surfs):
            return "a surface is not an ellipsoid, sphere, spheroid, plane or cylinder"
        return ""

    def _prepare_numba(self) -> None:
        cg = self.cg
        g = cg.grasp
        m = cg.m
        obj = [c.object_chart or g.object_surface for c in g.contacts]
        oc = [_surface_code(s) for s in obj]  # type: ignore[arg-type]
        fc = [_surface_code(c.surface) for c in g.contacts]  # type: ignore[arg-type]
        okind = np.array([o[0] for o in oc], dtype=np.int64)  # type: ignore[index]
        opar = np.array([o[1] for o in oc], dtype=np.float64)  # type: ignore[index]
        fkind = np.array([f[0] for f in fc], dtype=np.int64)  # type: ignore[index]
        fpar = np.array([f[1] for f in fc], dtype=np.float64)  # type: ignore[index]
        kind_map = {_PURE: 0, _ROLL: 1, _GENERAL: 2, _FIXED: 3}
        jkind = np.array([kind_map[k] for k in cg._kinds], dtype=np.int64)
        dims = np.array(cg.dims, dtype=np.int64)
        colofs = 6 + np.concatenate([[0], np.cumsum(dims)[:-1]]).astype(np.int64)
        hcount = np.array([len(h) for h in cg._H_rows], dtype=np.int64)
        hrows = np.zeros((m, 6), dtype=np.int64)
        for i, h in enumerate(cg._H_rows):
            hrows[i, :len(h)] = h
        hofs = np.concatenate([[0], np.cumsum(hcount)[:-1]]).astype(np.int64)
        fcol0 = np.array([s.start for s in cg.finger_columns], dtype=np.int64)
        fcol1 = np.array([s.stop for s in cg.finger_columns], dtype=np.int64)
        self._consts = (np.ascontiguousarray(cg._screws), np.ascontiguousarray(cg._A),
                        cg._g0_R.copy(), cg._g0_p.copy(), cg._base_R.copy(), cg._base_p.copy(),
                        np.ascontiguousarray(cg._sp_R), np.ascontiguousarray(cg._sp_p),
                        np.ascontiguousarray(cg._Ad_os), okind, opar, fkind, fpar, jkind, dims,
                        colofs, hrows, hcount, hofs, fcol0, fcol1)
        from dexkin.fast import _kernels

        self._kernel: Any = _kernels.pipeline_batch

    def __call__(self, theta: ArrayLike, g_po: ArrayLike, eta: ArrayLike,
                 V_tilde: ArrayLike, theta_dot: ArrayLike, *, tol: float | None = None,
                 check: bool = True, stage: int = 3) -> PipelineResult:
        """Run the pipeline.

        Args:
            theta: ``(..., n)`` joint angles.
            g_po: ``(..., 4, 4)`` object pose in the palm.
            eta: ``(..., m, 5)`` contact coordinates.
            V_tilde: ``(..., 6 + CDOF)`` desired Ṽ_oc for the dextrous inverse solve.
            theta_dot: ``(..., n)`` joint velocities for the forward solve.
            tol: absolute rank tolerance (default ``RANK_RTOL · max(σ₁, 1)``).
            check: validate the inputs (False: the lean path).
            stage: for timing the stages of the numba backend: 0 stops after the forward
                kinematics and body Jacobians, 1 after the matrices,
                2 after the section 4 tests (the later results are then zeros); 3, all.

        With ``check``, every input is validated (dtypes, shapes, finiteness, rigid transform,
        chart domains, broadcasting batch axes — an empty batch gives empty results) and a
        result beyond double precision (inputs near 1e300) raises a ShapeError instead of being
        returned.  ``check=False`` skips all of it (the lean path for a controller feeding
        states it built itself; bad input then gives NaN or wrong numbers).
        """
        if not check:
            return self._run(theta, g_po, eta, V_tilde, theta_dot, tol, False, stage)
        tol = check_tolerance(tol)
        stage = as_int(stage, "stage", minimum=0, maximum=3)
        if self.backend == "numpy":
            args = self._broadcast(theta, g_po, eta, V_tilde, theta_dot)
            return call_guarded("FastPipeline", self._run, *args, tol, True, stage)
        # Numba: one plain state passes the fast scalar test; anything else the validators.
        single = (self.cg.valid_single(theta, g_po, eta)
                  and isinstance(V_tilde, np.ndarray) and V_tilde.shape == (self._c,)
                  and isinstance(theta_dot, np.ndarray) and theta_dot.shape == (self.cg.n,)
                  and V_tilde.dtype == np.float64 and theta_dot.dtype == np.float64)
        if not single:
            theta, g_po, eta, V_tilde, theta_dot = self._broadcast(theta, g_po, eta, V_tilde,
                                                                  theta_dot)
        return self._run(theta, g_po, eta, V_tilde, theta_dot, tol, not single, stage,
                         finite=True)

    def _broadcast(self, theta: ArrayLike, g_po: ArrayLike, eta: ArrayLike, V_tilde: ArrayLike,
                   theta_dot: ArrayLike) -> tuple[F, F, F, F, F]:
        """The five inputs validated (dtype, trailing shapes) and broadcast to one batch."""
        cg = self.cg
        th = as_float_array(theta, (cg.n,), "theta")
        g = as_float_array(g_po, (4, 4), "g_po")
        e = as_float_array(eta, (cg.m, 5), "eta")
        Vt = as_float_array(V_tilde, (self._c,), "V_tilde")
        td = as_float_array(theta_dot, (cg.n,), "theta_dot")
        batch = broadcast_batch((th, 1), (g, 2), (e, 2), (Vt, 1), (td, 1),
                                names=("theta", "g_po", "eta", "V_tilde", "theta_dot"))
        return tuple(np.broadcast_to(x, batch + x.shape[x.ndim - k:])  # type: ignore[return-value]
                     for x, k in ((th, 1), (g, 2), (e, 2), (Vt, 1), (td, 1)))

    def _run(self, theta: ArrayLike, g_po: ArrayLike, eta: ArrayLike, V_tilde: ArrayLike,
             theta_dot: ArrayLike, tol: float | None, check: bool, stage: int,
             finite: bool = False) -> PipelineResult:
        """Both backends; ``check`` validates the states, ``finite`` refuses NaN/inf results."""
        cg = self.cg
        if self.backend == "numpy":
            kin = cg.evaluate(theta, g_po, eta, check=check)
            an = analyse(cg, kin, tol)
            Vt = np.asarray(V_tilde, dtype=np.float64)
            inv = solve_inverse(cg, kin, Vt[..., :6], Vt[..., 6:], tol=tol, factors=an.factors)
            fwd = solve_forward(cg, kin, theta_dot, tol=tol, factors=an.factors)
            return PipelineResult(kin.J_oc, kin.J_f, kin.G, kin.J_h, an.manipulability,
                                  an.determinacy, inv, fwd, "numpy")
        th, g, e, batch = cg._inputs(theta, g_po, eta, check)
        if check:
            for grp in cg._obj_groups:
                grp.surface.check_alpha(e[:, grp.contacts, 0:2], "alpha_o (eta[..., 0:2])")
            for grp in cg._fin_groups:
                grp.surface.check_alpha(e[:, grp.contacts, 2:4], "alpha_f (eta[..., 2:4])")
        B = th.shape[0]
        c, n, m, W = self._c, cg.n, cg.m, self._W
        Vt = _flat(V_tilde, batch, B, c)
        td = _flat(theta_dot, batch, B, n)
        out = _Outputs(B, m, n, c, W)
        self._kernel(_kernel_array(th), _kernel_array(g), _kernel_array(e),
                     _kernel_array(Vt), _kernel_array(td), *self._consts,
                     -1.0 if tol is None else float(tol), RANK_RTOL, FEASIBILITY_RTOL, EPS,
                     int(stage), *out.arrays())
        if finite:
            out.check_finite(Vt, td)
        return out.result(batch, Vt, td, n, c, m)


def _kernel_array(a: F) -> F:
    """``a`` as a writeable C-contiguous float64 array.

    Numba compiles one specialisation per array layout *and* per read-only flag, and each
    specialisation of the kernel costs ~25 s to compile: read-only views (broadcasts, arrays
    from ``np.frombuffer``) are copied so that every call uses the one signature.
    """
    if a.flags.c_contiguous and a.flags.writeable and a.dtype == np.float64:
        return a
    return np.array(a, dtype=np.float64, order="C")


def _flat(x: ArrayLike, batch: tuple[int, ...], B: int, k: int) -> F:
    a = np.asarray(x, dtype=np.float64)
    if B == 1 and a.shape == (k,):
        return np.ascontiguousarray(a[None])
    return np.ascontiguousarray(np.broadcast_to(a, batch + (k,)).reshape(B, k))


class _Outputs:
    """The kernel's output arrays (flat batch)."""

    def __init__(self, B: int, m: int, n: int, c: int, W: int) -> None:
        z: Any = np.zeros
        # The kernel writes every entry of the four matrices (zeros included) at every stage, so
        # they need no zero-filled allocation (that would write the ~9 KB per state twice).
        e: Any = np.empty
        self.J_oc, self.J_f, self.G, self.J_h = e((B, 6 * m, c)), e((B, 6 * m, n)), e((B, 6, W)), \
            e((B, W, n))
        self.sig_f = z((B, min(6 * m, n)))
        self.rank_f = z(B, dtype=np.int64)
        self.man_res, self.man_thr = z(B), z(B)
        self.rank_oc = z(B, dtype=np.int64)
        self.smin_oc, self.tol_oc = z(B), z(B)
        self.feasB = z(B, dtype=np.bool_)
        self.th_inv, self.res_inv, self.thr_inv = z((B, n)), z(B), z(B)
        self.Vt_fwd, self.res_fwd, self.thr_fwd = z((B, c)), z(B), z(B)
        self.per_fwd = z((B, m))
        self.used_svd = z(B, dtype=np.bool_)

    def check_finite(self, *inputs: F) -> None:
        """Refuse NaN or inf in any float output (one pass over all of them)."""
        floats = [a for a in self.arrays() if a.dtype == np.float64] + list(inputs)
        if not np.isfinite(np.concatenate([a.ravel() for a in floats])).all():
            raise ShapeError(
                "FastPipeline gives a non-finite result: its inputs are out of the range double "
                "precision can handle (magnitudes near 1e300?)")

    def arrays(self) -> tuple[Any, ...]:
        return (self.J_oc, self.J_f, self.G, self.J_h, self.sig_f, self.rank_f, self.man_res,
                self.man_thr, self.rank_oc, self.smin_oc, self.tol_oc, self.feasB, self.th_inv,
                self.res_inv, self.thr_inv, self.Vt_fwd, self.res_fwd, self.thr_fwd,
                self.per_fwd, self.used_svd)

    def result(self, batch: tuple[int, ...], Vt: Any, td: Any, n: int, c: int,
               m: int) -> PipelineResult:
        flat = len(batch) == 1

        def r(x: Any) -> Any:
            return x if flat else x.reshape(batch + x.shape[1:])

        man = ManipulabilityTest(r(self.man_res <= self.man_thr), r(self.man_res),
                                 r(self.man_thr), r(self.rank_f), r(self.sig_f))
        det = DeterminacyTest(r(self.rank_oc == c), r(self.rank_oc), c, r(self.smin_oc),
                              r(self.tol_oc), r(self.feasB))
        unique_f = self.rank_f == n
        inv = InverseSolution("dextrous", r(self.th_inv), r(Vt), r(self.res_inv <= self.thr_inv),
                              r(self.res_inv), r(self.thr_inv), r(unique_f), np.zeros((n, 0)),
                              np.zeros((c, 0)))
        feas = self.res_fwd <= self.thr_fwd
        fwd = ForwardSolution(r(self.Vt_fwd), r(feas), r(self.res_fwd), r(self.thr_fwd),
                              r(self.per_fwd), r(np.repeat(~feas[:, None], m, axis=1)),
                              r(self.rank_oc == c), np.zeros((c, 0)))
        return PipelineResult(r(self.J_oc), r(self.J_f), r(self.G), r(self.J_h), man, det, inv,
                              fwd, "numba")


def run_pipeline(compiled: CompiledGrasp, theta: ArrayLike, g_po: ArrayLike, eta: ArrayLike,
                 V_tilde: ArrayLike, theta_dot: ArrayLike, *, tol: float | None = None,
                 backend: str = "auto", check: bool = True) -> PipelineResult:
    """One-off :class:`FastPipeline` call (build the FastPipeline once in a loop)."""
    return FastPipeline(compiled, backend)(theta, g_po, eta, V_tilde, theta_dot, tol=tol,
                                          check=check)
