"""The full pipeline in one call: matrices, section 4 tests, inverse and forward solves.

:func:`run_pipeline` (also :meth:`FastPipeline.__call__`) takes a batch of states and the
motion to solve for, and returns everything the controller or the sweep needs.  Two backends
compute the same numbers:

* ``"numba"`` — one compiled loop over the batch (:mod:`dexkin.fast.kernels`), used when
  Numba is installed and the grasp fits it: surfaces whose
  :meth:`~dexkin.surfaces.Surface.kernel_chart` names a closed-form chart (ellipsoid, sphere,
  spheroid, plane, cylinder), built-in contact models, one contact per finger, blocks with
  n_f ≤ 6 columns and ``6 + CDOF ≤ 6m``;
* ``"numpy"`` — :meth:`CompiledGrasp.evaluate`, :func:`~dexkin.fast.analysis.analyse` and the
  batched solves, for everything else.

``backend="auto"`` picks the first that applies.  :func:`kernel_layout` is the one place the
kernel's arguments are built, from the grasp's :class:`~dexkin.grasp.layout.GraspLayout`.
"""

from __future__ import annotations

import operator
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import FEASIBILITY_RTOL, RANK_RTOL, ROTATION_TOL
from dexkin._validation import as_float_array, as_int, broadcast_batch, call_guarded
from dexkin.analysis.instantaneous import ForwardSolution, InverseSolution
from dexkin.analysis.kinematic import DeterminacyTest, ManipulabilityTest
from dexkin.analysis.linalg import check_tolerance
from dexkin.exceptions import ArgumentError, ShapeError
from dexkin.fast.analysis import analyse, solve_forward, solve_inverse
from dexkin.fast.compiled import CompiledGrasp
from dexkin.fast.kernels import announce_first_compile, compile_options
from dexkin.fast.kernels import constants as kc
from dexkin.fast.kernels.arguments import (
    KernelInputs,
    KernelLayout,
    KernelOutputs,
    KernelSettings,
    pack_layout,
)
from dexkin.grasp.layout import GraspLayout
from dexkin.surfaces.base import Surface

__all__ = ["FastPipeline", "PipelineResult", "kernel_layout", "numba_available", "run_pipeline"]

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


def _kernel_chart(s: Surface | None) -> tuple[int, tuple[float, float, float]]:
    """The kernel's chart code and parameters of ``s``; code −1 when it has no closed form."""
    chart = None if s is None else s.kernel_chart()
    if chart is None or chart[0] not in kc.CHART_CODES:
        return -1, (0.0, 0.0, 0.0)
    return kc.CHART_CODES[chart[0]], chart[1]


def kernel_layout(layout: GraspLayout) -> KernelLayout:
    """The kernel's constant arrays of a grasp, from its layout — the one place they are built.

    Every array is a fresh writeable C-contiguous copy (the GraspLayout's are read-only; the
    kernel is compiled for one signature, see :func:`_kernel_array`).  A surface without a
    closed-form chart (:meth:`~dexkin.surfaces.Surface.kernel_chart`) gets chart code −1, a
    contact model whose :attr:`~dexkin.contact.ContactModel.jgc_kind` the kernel does not
    evaluate J_gc code −1: :meth:`FastPipeline._numba_unfit` refuses such a grasp before the
    kernel sees it.
    """
    m = layout.m
    obj = [_kernel_chart(s) for s in layout.object_charts]
    fin = [_kernel_chart(s) for s in layout.finger_surfaces]
    h_rows = np.zeros((m, 6), dtype=np.int64)
    for i, h in enumerate(layout.wrench_rows):
        h_rows[i, :len(h)] = h

    def f64(a: ArrayLike) -> F:
        return np.array(a, dtype=np.float64, order="C")

    def i64(a: ArrayLike) -> NDArray[np.int64]:
        return np.array(a, dtype=np.int64, order="C")

    return KernelLayout(
        screws=f64(layout.screws), coupling=f64(layout.coupling),
        g0_R=f64(layout.g0[:, :3, :3]), g0_p=f64(layout.g0[:, :3, 3]),
        base_R=f64(layout.base[:, :3, :3]), base_p=f64(layout.base[:, :3, 3]),
        surface_R=f64(layout.surface_pose[:, :3, :3]),
        surface_p=f64(layout.surface_pose[:, :3, 3]), Ad_os=f64(layout.Ad_object_surface),
        obj_chart=i64([o[0] for o in obj]), obj_par=f64([o[1] for o in obj]),
        fin_chart=i64([f[0] for f in fin]), fin_par=f64([f[1] for f in fin]),
        jgc_kind=i64([kc.JGC_CODES.get(k, -1) for k in layout.jgc_kinds]),
        dims=i64(layout.dims), colofs=i64([s.start for s in layout.gc_columns]),
        h_rows=h_rows, h_count=i64([len(h) for h in layout.wrench_rows]),
        h_ofs=i64([s.start for s in layout.wrench_columns]),
        fcol0=i64([s.start for s in layout.finger_columns]),
        fcol1=i64([s.stop for s in layout.finger_columns]))


class FastPipeline:
    """The full pipeline of a compiled grasp (module docstring).

    Args:
        compiled: a :class:`CompiledGrasp` (or a Grasp, compiled here).
        backend: ``"auto"``, ``"numba"`` or ``"numpy"``.

    Raises:
        ArgumentError: an unknown backend, or ``backend="numba"`` when Numba is missing or the
            grasp does not fit it.
    """

    def __init__(self, compiled: CompiledGrasp, backend: str = "auto") -> None:
        if not isinstance(compiled, CompiledGrasp):
            compiled = CompiledGrasp(compiled)
        self.cg = cg = compiled
        if backend not in ("auto", "numba", "numpy"):
            raise ArgumentError(f"backend must be 'auto', 'numba' or 'numpy'; got {backend!r}")
        self._layout: KernelLayout | None = None
        why = self._numba_unfit()
        if backend == "numba" and why:
            raise ArgumentError(f"the numba backend is not available: {why}")
        self.backend = "numba" if backend != "numpy" and not why else "numpy"
        if self.backend == "numba":
            self._prepare_numba()
        self._c = 6 + cg.cdof
        self._dims = tuple(int(d) for d in cg.layout.dims)
        self._W = int(sum(cg.wrench_dims))
        # The results' empty bases (no data: one pair shared by all results).
        self._no_basis = (np.zeros((cg.n, 0)), np.zeros((self._c, 0)))

    def _numba_unfit(self) -> str:
        """Why the kernel cannot run this grasp ("" when it can; then ``self._layout`` is set)."""
        layout = self.cg.layout
        if not numba_available():
            return "Numba is not installed (pip install numba)"
        if not layout.block_diagonal:
            return "a finger carries several contacts (J_f is not block diagonal)"
        if any(s.stop - s.start > 6 for s in layout.finger_columns):
            return "a finger has more than 6 joints"
        if 6 + layout.cdof > 6 * layout.m:
            return "6 + CDOF exceeds 6m (J_oc cannot have full column rank)"
        lay = kernel_layout(layout)
        if (lay.jgc_kind < 0).any():
            return "a contact model's J_gc is not built in"
        if (lay.obj_chart < 0).any() or (lay.fin_chart < 0).any():
            return "a surface is not an ellipsoid, sphere, spheroid, plane or cylinder"
        self._layout = lay
        return ""

    def _prepare_numba(self) -> None:
        from dexkin.fast.kernels.checks import state_valid

        with compile_options():  # (the driver's imports compile the linear algebra)
            from dexkin.fast.kernels.driver import pipeline_batch_flat

        self._kernel: Any = pipeline_batch_flat
        self._packed = pack_layout(self._layout)  # type: ignore[arg-type]
        self._state_valid: Any = state_valid
        self._first_call = True

    def _first_kernel_call(self, *args: Any) -> None:
        """This pipeline's first kernel call: when it compiles, announced and without unrolling.

        (Reading the dispatcher's signatures costs ~30 µs: once per pipeline.)  Nothing
        compiled or loaded in this process: :func:`~dexkin.fast.kernels.announce_first_compile`,
        then the call under :func:`~dexkin.fast.kernels.compile_options`.
        """
        self._first_call = False
        if self._kernel.signatures:
            self._kernel(*args)
            return
        announce_first_compile(self._kernel)
        with compile_options():
            self._kernel(*args)

    def _valid_single(self, theta: ArrayLike, g_po: ArrayLike, eta: ArrayLike) -> bool:
        """:meth:`CompiledGrasp.valid_single`, its arithmetic compiled (kernels.checks).

        The compiled test takes C-contiguous writeable float64 arrays of one state (one
        specialisation); other inputs go to the Python test.
        """
        cg = self.cg
        if (isinstance(theta, np.ndarray) and isinstance(g_po, np.ndarray)
                and isinstance(eta, np.ndarray) and theta.shape == (cg.n,)
                and g_po.shape == (4, 4) and eta.shape == (cg.m, 5)
                and theta.dtype == np.float64 and g_po.dtype == np.float64
                and eta.dtype == np.float64):
            ft, fg, fe = theta.flags, g_po.flags, eta.flags
            if (ft.c_contiguous and fg.c_contiguous and fe.c_contiguous and ft.writeable
                    and fg.writeable and fe.writeable):
                return bool(self._state_valid(theta, g_po, eta, *cg.domain_bounds,
                                              ROTATION_TOL))
        return cg.valid_single(theta, g_po, eta)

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
        if tol is not None:
            tol = check_tolerance(tol)
        if stage.__class__ is not int or stage != 3:
            stage = as_int(stage, "stage", minimum=0, maximum=3)
        if self.backend == "numpy":
            args = self._broadcast(theta, g_po, eta, V_tilde, theta_dot)
            return call_guarded("FastPipeline", self._run, *args, tol, True, stage)
        # Numba: one plain state passes the fast scalar test; anything else the validators.
        single = (self._valid_single(theta, g_po, eta)
                  and isinstance(V_tilde, np.ndarray) and V_tilde.shape == (self._c,)
                  and isinstance(theta_dot, np.ndarray) and theta_dot.shape == (self.cg.n,)
                  and V_tilde.dtype == np.float64 and theta_dot.dtype == np.float64)
        if not single:
            theta, g_po, eta, V_tilde, theta_dot = self._broadcast(theta, g_po, eta, V_tilde,
                                                                  theta_dot)
        return self._run(theta, g_po, eta, V_tilde, theta_dot, tol, not single, stage,
                         finite=True)

    def matrices(self, theta: F, g_po: F, eta: F) -> tuple[F, F, tuple[F, ...]]:
        """J_oc, J_f and each contact's J_gc of a flat batch of trusted states (the lean path).

        The kernel's stage 1 (numba backend) or :meth:`CompiledGrasp.evaluate` with
        ``check=False`` (numpy backend): the same numbers to rounding (tests/fast).  Nothing
        is validated (as ``check=False``).

        Args:
            theta: ``(B, n)`` joint angles.
            g_po: ``(B, 4, 4)`` object poses in the palm.
            eta: ``(B, m, 5)`` contact coordinates.

        Returns:
            ``(J_oc (B, 6m, 6 + CDOF), J_f (B, 6m, n), J_gc)`` with ``J_gc`` per contact
            ``(B, 5, dim_k)`` (eq. 1).
        """
        cg = self.cg
        if self.backend == "numpy":
            kin = cg.evaluate(theta, g_po, eta, check=False)
            return kin.J_oc, kin.J_f, kin.J_gc
        B = theta.shape[0]
        out = _allocate_outputs(B, cg.m, cg.n, self._c, self._W)
        inp = KernelInputs(_kernel_array(theta), _kernel_array(g_po), _kernel_array(eta),
                           np.zeros((B, self._c)), np.zeros((B, cg.n)))
        if self._first_call:
            self._first_kernel_call(*self._packed, *inp, *_MATRICES_SETTINGS, *out)
        else:
            self._kernel(*self._packed, *inp, *_MATRICES_SETTINGS, *out)
        return out.J_oc, out.J_f, tuple(out.J_gc[:, k, :, :d] for k, d in enumerate(self._dims))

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
            for grp in cg.layout.object_groups:
                grp.surface.check_alpha(e[:, grp.contacts, 0:2], "alpha_o (eta[..., 0:2])")
            for grp in cg.layout.finger_groups:
                grp.surface.check_alpha(e[:, grp.contacts, 2:4], "alpha_f (eta[..., 2:4])")
        B = th.shape[0]
        c, n, m, W = self._c, cg.n, cg.m, self._W
        Vt = _flat(V_tilde, batch, B, c)
        td = _flat(theta_dot, batch, B, n)
        out = _allocate_outputs(B, m, n, c, W)
        inp = KernelInputs(_kernel_array(th), _kernel_array(g), _kernel_array(e),
                           _kernel_array(Vt), _kernel_array(td))
        settings = (_DEFAULT_SETTINGS[finite] if tol is None and stage == 3 else
                    KernelSettings(-1.0 if tol is None else float(tol), RANK_RTOL,
                                   FEASIBILITY_RTOL, int(stage), int(finite)))
        if self._first_call:
            self._first_kernel_call(*self._packed, *inp, *settings, *out)
        else:
            self._kernel(*self._packed, *inp, *settings, *out)
        if finite and not out.finite[0]:
            _check_finite(out, Vt, td)
        return _result(out, batch, Vt, self._no_basis)


#: The settings of :meth:`FastPipeline.matrices` (stage 1: the matrices only).
_MATRICES_SETTINGS = KernelSettings(-1.0, RANK_RTOL, FEASIBILITY_RTOL, 1, 0)

#: The settings of a call with the default tolerance, all stages (without, with the
#: finiteness check).
_DEFAULT_SETTINGS = (KernelSettings(-1.0, RANK_RTOL, FEASIBILITY_RTOL, 3, 0),
                     KernelSettings(-1.0, RANK_RTOL, FEASIBILITY_RTOL, 3, 1))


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


def _allocate_outputs(B: int, m: int, n: int, c: int, W: int) -> KernelOutputs:
    """The kernel's output arrays for a flat batch of B states."""
    z: Any = np.zeros
    # The kernel writes every entry of the four matrices (zeros included) and of the flags at
    # every stage, so they need no zero-filled allocation (that would write the ~9 KB per state
    # of the matrices twice).
    e: Any = np.empty
    return KernelOutputs(
        J_oc=e((B, 6 * m, c)), J_f=e((B, 6 * m, n)), G=e((B, 6, W)), J_h=e((B, W, n)),
        sig_f=z((B, min(6 * m, n))), rank_f=z(B, dtype=np.int64), man_res=z(B), man_thr=z(B),
        rank_oc=z(B, dtype=np.int64), smin_oc=z(B), tol_oc=z(B), feasB=z(B, dtype=np.bool_),
        th_inv=z((B, n)), res_inv=z(B), thr_inv=z(B), Vt_fwd=z((B, c)), res_fwd=z(B),
        thr_fwd=z(B), per_fwd=z((B, m)), used_svd=z(B, dtype=np.bool_),
        man_ok=e(B, dtype=np.bool_), oc_full=e(B, dtype=np.bool_), inv_ok=e(B, dtype=np.bool_),
        f_full=e(B, dtype=np.bool_), fwd_ok=e(B, dtype=np.bool_),
        breaking=e((B, m), dtype=np.bool_), finite=e(1, dtype=np.bool_), J_gc=e((B, m, 5, 5)))


def _check_finite(out: KernelOutputs, *inputs: F) -> None:
    """Refuse NaN or inf in any float output (one pass over all of them)."""
    floats = [a for a in out if a.dtype == np.float64] + list(inputs)
    if not np.isfinite(np.concatenate([a.ravel() for a in floats])).all():
        raise ShapeError(
            "FastPipeline gives a non-finite result: its inputs are out of the range double "
            "precision can handle (magnitudes near 1e300?)")


#: ``x[0, ...]`` (a C-level call: 26 per one-state result).
_first_entry = operator.itemgetter((0, Ellipsis))


def _result(out: KernelOutputs, batch: tuple[int, ...], Vt: Any,
            no_basis: tuple[F, F]) -> PipelineResult:
    """The kernel's outputs as a :class:`PipelineResult` with the batch axes ``batch``.

    One state (``batch == ()``, B = 1) takes each field's first entry as a view (``x[0, ...]``,
    the same array as ``x.reshape(x.shape[1:])`` at a third of the cost: this function was a
    fifth of a one-state call).
    """
    r: Any
    if not batch:
        r = _first_entry
    elif len(batch) == 1:
        def r(x: Any) -> Any:
            return x
    else:
        def r(x: Any) -> Any:
            return x.reshape(batch + x.shape[1:])

    man = ManipulabilityTest(r(out.man_ok), r(out.man_res), r(out.man_thr), r(out.rank_f),
                             r(out.sig_f))
    nb, cb = no_basis
    det = DeterminacyTest(r(out.oc_full), r(out.rank_oc), cb.shape[0], r(out.smin_oc),
                          r(out.tol_oc), r(out.feasB))
    inv = InverseSolution("dextrous", r(out.th_inv), r(Vt), r(out.inv_ok), r(out.res_inv),
                          r(out.thr_inv), r(out.f_full), nb, cb)
    fwd = ForwardSolution(r(out.Vt_fwd), r(out.fwd_ok), r(out.res_fwd), r(out.thr_fwd),
                          r(out.per_fwd), r(out.breaking), r(out.oc_full), cb)
    return PipelineResult(r(out.J_oc), r(out.J_f), r(out.G), r(out.J_h), man, det, inv, fwd,
                          "numba")


def run_pipeline(compiled: CompiledGrasp, theta: ArrayLike, g_po: ArrayLike, eta: ArrayLike,
                 V_tilde: ArrayLike, theta_dot: ArrayLike, *, tol: float | None = None,
                 backend: str = "auto", check: bool = True) -> PipelineResult:
    """One-off :class:`FastPipeline` call (build the FastPipeline once in a loop)."""
    return FastPipeline(compiled, backend)(theta, g_po, eta, V_tilde, theta_dot, tol=tol,
                                          check=check)
