"""Stability at dataset scale: the Ferrari–Canny ε (L1 and L∞) and force closure over many grasps.

Size: ~630 lines, the three batched measures sharing one kernel run, and their benchmark.

:func:`epsilon_batch` computes exactly the ε of :func:`~dexkin.stability.ferrari_canny` (the
signed distance of the origin to the nearest facet of the wrench hull, module doc of
:mod:`dexkin.stability.quality`) for a whole batch of grasps — a batched
:class:`~dexkin.stability.ContactSystem` (``frames (B…, m, 4, 4)``, one friction model per
contact, ``length (B…)``) or batched :class:`~dexkin.grasp.GraspKinematics`:

1. the primitive wrenches ``G_s s_ij`` of every grasp at once
   (:meth:`ContactSystem.edge_wrenches`, one einsum per contact over the batch — the same
   arrays the reference builds);
2. on the Numba backend, the compiled expanding-polytope kernel
   (:mod:`dexkin.stability._hull_kernel`): it grows the hull Q of the support points the
   nearest facet asks for, and stops when the support function in that facet's direction
   equals its offset (then ``ε ∈ [b, b + tol]``, ``tol = EPA_RTOL × size of the wrenches``).
   It needs only the support function, so the L∞ hull's ``Π_i (n_gen,i + 1)`` Minkowski sums
   are never enumerated.  About 15 of the 32–40 points of 4–5 contacts with 8-edge cones
   are ever added (≈ 150–250 facets instead of Qhull's 1,000–1,700);
3. for L1, the grasps the expanding polytope leaves open — ``ε ≤ FORCE_CLOSURE_TOL`` (the
   origin on or outside the boundary, where the reference's value is its largest facet
   violation over *all* facets) or not certified — get the whole hull: every facet of
   conv(W), certified the same way, grown on from Q in the same kernel call for the former
   (``whole_below`` of :func:`_run_kernel`), by
   :func:`~dexkin.stability._hull_kernel.full_hull_batch` from a first simplex otherwise.
   For L∞ the origin is always in the hull, so a certified ``b ≤ 0`` means ``ε ∈ [0, tol]``:
   0 is returned;
4. every grasp the kernels cannot settle exactly **as the reference reports it** goes to the
   reference itself (``quality._hull``, Qhull, with its flat test, joggles and
   :class:`~dexkin.exceptions.HullError`): a (nearly) flat wrench set (``σ₆ ≤
   NEAR_FLAT_RTOL σ₁`` of the centred points) or a kernel status other than certified (module
   doc of the kernel).  :attr:`BatchedEpsilon.by_reference` says which grasps took the
   reference path.

For :func:`~dexkin.stability.robust_quality` (perturbed copies of one grasp) the L1 expanding
polytopes may start warm from the nominal grasp's rows (:func:`_run_kernel`; the same ε).

The NumPy backend (no Numba) runs step 4 for every grasp: the reference per grasp, on the
batched wrenches.  Both are tested equal to :func:`ferrari_canny` to 1e-9
(tests/stability/test_batched.py).

:func:`force_closure_batch` gives the force-closure verdict and margin of
:func:`~dexkin.stability.force_closure` (linearized cones) from the same kernel, as the exit point
of a ray through the same hull (its docstring), the reference LP (HiGHS) for what the kernel does
not certify.  :func:`stability_batch` adds ε and the singular-value measures (batched SVD) —
what a grasp-dataset tool needs per grasp.
:func:`benchmark` measures grasps per second of the batched and the reference path side by
side.
"""

from __future__ import annotations

import math
import time
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import FORCE_CLOSURE_TOL
from dexkin._validation import as_strict_int
from dexkin.analysis.linalg import brief
from dexkin.exceptions import ArgumentError
from dexkin.grasp.grasp import GraspKinematics
from dexkin.stability.closure import _system, force_closure
from dexkin.stability.friction import ContactFrictionModel, FrictionSpec, _check_n_edges
from dexkin.stability.quality import (
    HullNorm,
    _check_hull_arguments,
    _hull,
    _linf_points,
    _svd_measures,
    ferrari_canny,
)
from dexkin.stability.wrenches import ContactSystem

__all__ = ["EPA_RTOL", "NEAR_FLAT_RTOL", "Backend", "BatchedClosure", "BatchedEpsilon",
           "BatchedStability", "benchmark", "epsilon_batch", "force_closure_batch",
           "random_systems", "stability_batch"]

F = NDArray[np.float64]
B = NDArray[np.bool_]

#: ``backend=`` of :func:`epsilon_batch`: the compiled kernel when Numba is installed
#: (``"auto"``), or the reference per grasp (``"numpy"``).
Backend = Literal["auto", "numba", "numpy"]

#: The kernel's stopping tolerance, relative to the largest wrench coordinate (times the number
#: of contacts for L∞): the ε it certifies is exact to this (``ε ∈ [b, b + tol]``), far below the
#: 1e-9 of the tests and the ~1e-15 relative round-off of a facet's plane.
EPA_RTOL: float = 1e-12

#: Wrench sets with ``σ₆ ≤ NEAR_FLAT_RTOL σ₁`` (singular values of the centred points) go to the
#: reference path: its flat test (``HULL_FLAT_RTOL`` = 1e-12) and its joggles decide them, and a
#: first simplex of a set so thin would be ill-conditioned.
NEAR_FLAT_RTOL: float = 1e-6


class BatchedEpsilon(NamedTuple):
    """Result of :func:`epsilon_batch` (batch axes ``...`` of the grasps).

    Attributes:
        epsilon: ``(...)`` ε exactly as :func:`~dexkin.stability.ferrari_canny` defines it.
        weakest_direction: ``(..., 6)`` unit outward normal of the nearest facet (NaN when the
            set is flat).  Where several facets are equally near it may be another of them
            than the reference's.
        epsilon_error: ``(...)`` bound on ε's error (the exact ε lies in
            ``[epsilon − epsilon_error, epsilon]``): the reference's for grasps it computed,
            0 for the kernel's (exact to EPA_RTOL).
        by_reference: ``(...)`` bool: computed by the reference path (module doc).
        norm: ``"l1"`` or ``"linf"``.
        backend: ``"numba"`` or ``"numpy"``.
    """

    epsilon: F
    weakest_direction: F
    epsilon_error: F
    by_reference: B
    norm: HullNorm
    backend: str

    def __repr__(self) -> str:
        return (f"<BatchedEpsilon ({self.norm}, {self.backend}): ε {brief(self.epsilon)}, by the "
                f"reference {brief(self.by_reference)}>")


class BatchedStability(NamedTuple):
    """Result of :func:`stability_batch` (batch axes ``...``).

    Attributes:
        force_closure: ``(...)`` bool, as :func:`~dexkin.stability.force_closure`.
        margin: ``(...)`` the force-closure margin (linearized cones).
        epsilon_l1: ``(...)`` ε₁.
        epsilon_linf: ``(...)`` ε_∞, or None when not asked for.
        sigma_min, isotropy, ellipsoid_volume: ``(...)`` the singular-value measures.
    """

    force_closure: B
    margin: F
    epsilon_l1: F
    epsilon_linf: F | None
    sigma_min: F
    isotropy: F
    ellipsoid_volume: F

    def __repr__(self) -> str:
        return (f"<BatchedStability: force closure {brief(self.force_closure)}, margin "
                f"{brief(self.margin)}, ε₁ {brief(self.epsilon_l1)}>")


def _numba_available() -> bool:
    from dexkin.fast.pipeline import numba_available

    return numba_available()


def _check_backend(backend: object) -> str:
    if not isinstance(backend, str) or backend not in ("auto", "numba", "numpy"):
        raise ArgumentError(f"backend must be 'auto', 'numba' or 'numpy'; got {backend!r}")
    if backend == "numba" and not _numba_available():
        raise ArgumentError("backend='numba' needs Numba (pip install numba)")
    if backend == "auto":
        return "numba" if _numba_available() else "numpy"
    return backend


def _near_flat(W: F, linf: bool) -> B:
    """``(B,)`` True where the wrench set's affine span is (nearly) lower-dimensional.

    For L∞ the span is that of ``{0} ∪`` the edges (each ``conv({0} ∪ E_i)`` holds 0).  The
    singular values σ of the centred points are those of their 6 × 6 Gram matrix (``σ² =
    λ(CᵀC)``, 40 % faster than an SVD of the ``n × 6``): its eigenvalues carry an absolute
    error of ~n × 1e-16 σ₁², which moves the ``σ₆ = 1e-6 σ₁`` threshold by ~0.2 %.
    """
    if linf:
        W = np.concatenate([np.zeros(W.shape[:1] + (1, W.shape[2])), W], axis=1)
    if W.shape[1] <= W.shape[2]:
        return np.ones(W.shape[0], dtype=bool)
    C = W - W.mean(axis=1, keepdims=True)
    lam = np.linalg.eigvalsh(np.matmul(C.transpose(0, 2, 1), C))  # ascending, (B, 6)
    return np.asarray(~(lam[:, 0] > NEAR_FLAT_RTOL ** 2 * lam[:, -1]))


class _KernelRun(NamedTuple):
    """The kernel's answers for the grasps ``todo`` (indices into the flattened batch)."""

    todo: NDArray[np.int64]
    eps: F
    direction: F
    status: NDArray[np.int64]
    t_ray: F
    whole: NDArray[np.int64]


def _run_kernel(W: F, starts: NDArray[np.int64], linf: bool, ray: F | None,
                seq: NDArray[np.int64] | None = None, pilot: int = 32,
                whole_below: float = -math.inf) -> _KernelRun:
    """The compiled kernel on the grasps of ``W (B, n, 6)`` that are not (nearly) flat.

    ``ray (B, 6)``: also shoot it (:func:`force_closure_batch`); None: ε only.  ``seq``: rows
    to start every expanding polytope from (:func:`_warm_rows`; ε does not depend on it), used
    only if on the first ``pilot`` grasps (of more than ``2 pilot``) the warm runs add fewer
    points in all than the cold ones (the cost of a run is about its number of points).
    ``whole_below``: where a certified ε is not above it (L1, after the pilot), the kernel
    grows the whole hull on from Q (``whole`` its status, −1 where not grown; the ε and
    direction are then the whole hull's, as :func:`_run_full_hull`'s).

    Every grasp is run; the near-flat test (:func:`_near_flat`) is then needed only where the
    certified ε is not above ``2 m_∞ NEAR_FLAT_RTOL s √(3 n')`` (``s`` the largest wrench
    coordinate, ``n'`` the points of the test, ``m_∞`` the number of contacts for L∞, else 1):
    a ball of radius ε in the hull puts points at ``≥ ε/m_∞`` on both sides of every plane
    through the origin, so ``σ₆² ≥ 2 (ε/m_∞)² > 4 NEAR_FLAT_RTOL² · 6 n' s² ≥ 4
    NEAR_FLAT_RTOL² σ₁²``: such a set is not near-flat (the Gram eigenvalues' rounding, ~1e-14
    σ₁², is far below the factor 4).  The same grasps as testing every one take the kernel.
    """
    from dexkin.stability._hull_kernel import epa_batch

    nb = W.shape[0]
    e_k = np.zeros(nb)
    d_k = np.zeros((nb, 6))
    status = np.zeros(nb, dtype=np.int64)
    npts = np.zeros(nb, dtype=np.int64)
    t_k = np.zeros(nb)
    whole = np.full(nb, -1, dtype=np.int64)
    r = np.zeros((nb, 6)) if ray is None else np.ascontiguousarray(ray)
    cold = np.zeros(0, dtype=np.int64)
    W = np.ascontiguousarray(W)

    def run(a: int, b: int, warm: NDArray[np.int64], below: float = whole_below) -> None:
        epa_batch(W[a:b], starts, linf, EPA_RTOL, r[a:b], ray is not None, e_k[a:b], d_k[a:b],
                  status[a:b], npts[a:b], t_k[a:b], warm, below, whole[a:b])

    if seq is None or nb <= 2 * pilot:
        run(0, nb, cold)
    else:
        run(0, pilot, seq, -math.inf)
        warm_run = (e_k[:pilot].copy(), d_k[:pilot].copy(), status[:pilot].copy(),
                    t_k[:pilot].copy())
        n_warm = int(np.sum(npts[:pilot]))
        run(0, pilot, cold, -math.inf)
        if n_warm < int(np.sum(npts[:pilot])):
            e_k[:pilot], d_k[:pilot], status[:pilot], t_k[:pilot] = warm_run
            run(pilot, nb, seq)
        else:
            run(pilot, nb, cold)
    m = starts.size - 1 if linf else 1
    n_test = W.shape[1] + (1 if linf else 0)
    scale = np.max(np.abs(W), axis=(1, 2)) if nb else np.zeros(0)
    sure = (status == 0) & (e_k > 2 * m * NEAR_FLAT_RTOL * scale * math.sqrt(3 * n_test))
    flat = np.zeros(nb, dtype=bool)
    check = np.flatnonzero(~sure)
    if check.size:
        flat[check] = _near_flat(W[check], linf)
    todo = np.flatnonzero(~flat)
    return _KernelRun(todo, e_k[todo], d_k[todo], status[todo], t_k[todo], whole[todo])


def _warm_rows(nominal: ContactSystem, n: int, outer: bool,
               starts: NDArray[np.int64]) -> NDArray[np.int64] | None:
    """A warm start: rows the nominal grasp's expanding polytope (L1) started from and ended on.

    For a batch of perturbed copies of ``nominal`` whose rows are the same (contact i, edge j:
    ``starts`` equal), :func:`~dexkin.stability._hull_kernel.epa_vertices`; None otherwise or
    when the nominal's ε is not certified.  The ε of every copy does not depend on it (the
    kernel's module doc); only the rounds of expansion do.
    """
    from dexkin.stability._hull_kernel import epa_vertices

    W, s = _stacked(nominal.edge_wrenches(n, outer=outer), 1)
    if s.shape != starts.shape or np.any(s != starts) or bool(_near_flat(W, False)[0]):
        return None  # (a flat nominal's polytope is not certified)
    seq = epa_vertices(W[0], s, EPA_RTOL)
    return seq if seq.size else None


def _run_full_hull(W: F) -> tuple[F, F, B]:
    """The whole hull of each ``W (k, n, 6)``, by the compiled kernel.

    :func:`~dexkin.stability._hull_kernel.full_hull_batch`: the smallest facet offset (ε₁, of
    any sign), that facet's normal, and whether the answer is certified.
    """
    from dexkin.stability._hull_kernel import full_hull_batch

    k = W.shape[0]
    e = np.zeros(k)
    d = np.zeros((k, 6))
    status = np.zeros(k, dtype=np.int64)
    if k:
        full_hull_batch(np.ascontiguousarray(W), EPA_RTOL, e, d, status)
    return e, d, status == 0


def _stacked(edges: list[F], nb: int) -> tuple[F, NDArray[np.int64]]:
    """``(W (nb, n, 6), starts (m + 1,))`` from the per-contact edge wrenches."""
    starts = np.cumsum([0] + [e.shape[-2] for e in edges]).astype(np.int64)
    W = np.ascontiguousarray(np.concatenate(edges, axis=-2).reshape((nb, int(starts[-1]), 6)))
    return W, starts


def epsilon_batch(grasp: GraspKinematics | ContactSystem, friction: FrictionSpec = None, *,
                  norm: HullNorm = "l1", n_edges: int = 8, outer: bool = False,
                  length: float | ArrayLike | None = None, positive_part: bool = False,
                  backend: Backend = "auto") -> BatchedEpsilon:
    """Ferrari–Canny ε of every grasp of a batch (module doc), equal to :func:`ferrari_canny`.

    With ``positive_part=True`` it is ``max(ε, 0)``: the radius of the largest ball about the
    origin inside the hull, 0 when the origin is not interior (Ferrari and Canny's own
    definition).  The kernel certifies that one for every grasp (a facet plane of Q that
    supports P with the origin on or beyond it proves the origin not interior), while the
    negative values of ε (the largest violation of a facet plane of P) need P's whole hull and
    take the reference path: on grasps that are mostly not force closure, ``positive_part``
    is many times faster.

    Args:
        grasp: the grasps' matrices, or a batched ContactSystem ``frames (..., m, 4, 4)``.
        friction: friction per contact (not with a ContactSystem).
        norm: ``"l1"`` or ``"linf"``.
        n_edges: edges of the linearized cones.
        outer: the circumscribed pyramids instead of the inscribed ones.
        length: characteristic length L (not with a ContactSystem).
        positive_part: return ``max(ε, 0)`` (above).
        backend: ``"auto"`` (Numba when installed), ``"numba"`` or ``"numpy"``.

    Raises:
        HullError: the reference path's Qhull failed on a full-dimensional set (module doc of
            :mod:`dexkin.stability.quality`).
        ArgumentError: a bad argument (as :func:`ferrari_canny`), an unknown backend, or
            ``backend="numba"`` without Numba.
    """
    _check_hull_arguments(norm, outer)
    if not isinstance(positive_part, bool | np.bool_):
        raise ArgumentError(f"positive_part must be True or False; got {positive_part!r}")
    n = _check_n_edges(n_edges)
    chosen = _check_backend(backend)
    system = _system(grasp, friction, length)
    return _epsilon(system, n, bool(outer), norm, bool(positive_part), chosen, None)


def _epsilon(system: ContactSystem, n: int, outer: bool, norm: HullNorm, positive_part: bool,
             chosen: str, run: _KernelRun | None,
             nominal: ContactSystem | None = None) -> BatchedEpsilon:
    """:func:`epsilon_batch` on validated arguments.

    ``run``: the kernel's L1 answers when already computed (by :func:`_closure`), else None.
    ``nominal``: an unbatched grasp of which the batch holds perturbed copies
    (:func:`~dexkin.stability.robust_quality`): L1 expanding polytopes start warm from its rows
    (:func:`_warm_rows`).
    """
    edges = system.edge_wrenches(n, outer=outer)
    batch = system.batch_shape
    nb = math.prod(batch)
    linf = norm == "linf"
    W, starts = _stacked(edges, nb)
    eps = np.zeros(nb)
    direction = np.full((nb, 6), np.nan)
    err = np.zeros(nb)
    ref = np.ones(nb, dtype=bool)
    if chosen == "numba" and nb:
        seq = None if nominal is None or linf else _warm_rows(nominal, n, outer, starts)
        below = -math.inf if linf or positive_part else FORCE_CLOSURE_TOL
        k = _run_kernel(W, starts, linf, None, seq, whole_below=below) if run is None else run
        whole = k.whole == 0  # the whole hull grown on from Q: its ε, of any sign
        good = (k.status == 0) & ~whole
        if not (linf or positive_part):
            good &= k.eps > FORCE_CLOSURE_TOL
        keep = k.todo[good]
        eps[keep] = np.maximum(k.eps[good], 0.0)
        direction[keep] = k.direction[good]
        ref[keep] = False
        eps[k.todo[whole]] = k.eps[whole]
        direction[k.todo[whole]] = k.direction[whole]
        ref[k.todo[whole]] = False
        if not linf:
            rest = k.todo[~good & ~whole]
            e_h, d_h, ok = _run_full_hull(W[rest])
            eps[rest[ok]] = e_h[ok]
            direction[rest[ok]] = d_h[ok]
            ref[rest[ok]] = False
    for i in np.flatnonzero(ref):
        E = [e.reshape((nb,) + e.shape[-2:])[i] for e in edges]
        P = np.concatenate(E) if not linf else _linf_points(E)
        eps[i], _, direction[i], err[i] = _hull(P)
    if positive_part:
        eps = np.maximum(eps, 0.0)
    return BatchedEpsilon(eps.reshape(batch), direction.reshape(batch + (6,)), err.reshape(batch),
                          ref.reshape(batch), norm, chosen)


class BatchedClosure(NamedTuple):
    """Result of :func:`force_closure_batch` (batch axes ``...``).

    Attributes:
        force_closure: ``(...)`` bool, as :attr:`ForceClosureResult.force_closure
            <dexkin.stability.ForceClosureResult.force_closure>`.
        margin: ``(...)`` the force-closure margin (linearized cones), or with
            ``positive_part`` ``max(margin, 0)``.
        internal_force_depth: ``(...)`` the LP optimum d*; None with ``positive_part``.
        rank_G: ``(...)`` rank of the scaled grasp map on the columns the cones can use.
        by_reference: ``(...)`` bool: solved by the reference LP (HiGHS).
    """

    force_closure: B
    margin: F
    internal_force_depth: F | None
    rank_G: NDArray[np.int64]
    by_reference: B

    def __repr__(self) -> str:
        return (f"<BatchedClosure: force closure {brief(self.force_closure)}, margin "
                f"{brief(self.margin)}, rank G {brief(self.rank_G)}>")


def _kappa(model: ContactFrictionModel, n_edges: int) -> float | None:
    """κ with ``C^d = C + κ d e_z`` (the LP's cone shrunk by d), None when no such κ exists.

    The LP's constraints ``−a·λ_i ≥ d`` on the inscribed pyramid (apothem μ' = μ cos(π/n),
    unit facet rows ``(cos φ, sin φ, −μ')/√(1 + μ'²)``) and ``f_z ≥ d`` hold exactly when
    ``λ_i − κ d e_z`` lies in the pyramid, ``κ = √(1 + μ'²)/μ'``; for a frictionless contact
    κ = 1.  A soft finger's torsion facets shrink by another amount, and μ = 0 cones and fixed
    contacts have no pyramid: those grasps take the reference LP.
    """
    if model.kind == "frictionless":
        return 1.0
    if model.kind == "point_with_friction" and model.effective_mu > 0:
        mu = model.effective_mu * math.cos(math.pi / n_edges)
        return math.hypot(1.0, mu) / mu
    return None


def force_closure_batch(grasp: GraspKinematics | ContactSystem, friction: FrictionSpec = None,
                        *, n_edges: int = 8, length: float | ArrayLike | None = None,
                        tol: float = FORCE_CLOSURE_TOL, positive_part: bool = False,
                        backend: Backend = "auto") -> BatchedClosure:
    """Force closure and its margin (linearized cones) of every grasp of a batch.

    Equal to :func:`~dexkin.stability.force_closure` (``cone="linearized"``).  With every
    contact frictionless or a point contact with μ > 0, the LP is a ray shot through the wrench
    hull P = conv(G_s s_ij) (module doc of :func:`_kappa`): writing ``λ_i = c_i + κ_i d e_z``
    with ``c_i`` in the pyramid, ``G_s λ = 0`` and ``Σ f_z = 1`` become ``Σ α_ij w_ij =
    −d v``, ``Σ α + d Σκ = 1`` with ``v = Σ_i κ_i G_s e_z,i``, so for d* > 0 ::

        d* = 1 / (Σ_i κ_i + γ_P(−v)),    γ_P(x) = 1 / (where the ray t·x leaves P),

    which the kernel certifies after ε (it goes on growing Q along the ray).  d* > 0 needs
    ``0 ∈ P`` (v is in the cone of W), so a certified ε < −tol_kernel means d* ≤ 0: with
    ``positive_part`` such grasps get margin 0 without an LP.  Every other grasp (rank < 6,
    other contact kinds, ε near 0, uncertified, NumPy backend) is solved by the reference LP.

    Args:
        grasp: the grasps' matrices, or a batched ContactSystem.
        friction: friction per contact (not with a ContactSystem).
        n_edges: edges of the linearized cones.
        length: characteristic length L (not with a ContactSystem).
        tol: depth above which a full-rank grasp is force closure.
        positive_part: return ``max(margin, 0)`` (and no depth); faster on grasps that are
            clearly not force closure.
        backend: ``"auto"``, ``"numba"`` or ``"numpy"``.
    """
    from dexkin.stability.closure import _check_tol

    n = _check_n_edges(n_edges)
    tol = _check_tol(tol)
    if not isinstance(positive_part, bool | np.bool_):
        raise ArgumentError(f"positive_part must be True or False; got {positive_part!r}")
    chosen = _check_backend(backend)
    system = _system(grasp, friction, length)
    return _closure(system, n, tol, bool(positive_part), chosen)[0]


def _closure(system: ContactSystem, n: int, tol: float, positive_part: bool,
             chosen: str) -> tuple[BatchedClosure, _KernelRun | None]:
    """:func:`force_closure_batch` on validated arguments, and the kernel's L1 answers (ε)."""
    from dexkin.analysis.linalg import svd_rank
    from dexkin.stability.closure import _margin

    batch = system.batch_shape
    nb = math.prod(batch)
    Gs = system.scaled_grasp_map()
    rank = np.asarray(svd_rank(Gs[..., system.effective_columns()]).rank).reshape(nb)
    Gf = Gs.reshape((nb,) + Gs.shape[-2:])
    L = np.broadcast_to(system.length, batch).reshape(nb)
    depth = np.zeros(nb)
    ref = np.ones(nb, dtype=bool)
    outside = np.zeros(nb, dtype=bool)
    kappas = [_kappa(f, n) for f in system.friction]
    run = None
    if chosen == "numba" and nb and all(k is not None for k in kappas):
        kap = np.array(kappas, dtype=np.float64)
        fz = np.array([sl.start + (0 if f.kind == "frictionless" else 2)
                       for f, sl in zip(system.friction, system.column_slices, strict=True)])
        v = Gf[:, :, fz] @ kap  # (nb, 6)
        W, starts = _stacked(system.edge_wrenches(n), nb)
        run = _run_kernel(W, starts, False, -v)
        todo = run.todo
        inside = (run.status == 0) & (run.eps > tol) & (run.t_ray >= 0) & (rank[todo] == 6)
        with np.errstate(divide="ignore"):
            depth[todo[inside]] = 1.0 / (kap.sum() + 1.0 / run.t_ray[inside])
        ref[todo[inside]] = False
        if positive_part:
            scale = np.max(np.abs(W[todo]), axis=(-2, -1)) if todo.size else np.zeros(0)
            out = (run.status == 0) & (run.eps + EPA_RTOL * scale < 0)
            outside[todo[out]] = True
            ref[todo[out]] = False
    for i in np.flatnonzero(ref):
        depth[i] = _margin(Gf[i], system.friction, system.column_slices, float(L[i]), n, False)[0]
    full = rank == 6
    fc = full & (depth > tol) & ~outside
    margin = np.where(fc, depth, np.minimum(depth, 0.0))
    if positive_part:
        margin = np.maximum(margin, 0.0)
    return BatchedClosure(fc.reshape(batch), margin.reshape(batch),
                          None if positive_part else depth.reshape(batch), rank.reshape(batch),
                          ref.reshape(batch)), run


def stability_batch(grasp: GraspKinematics | ContactSystem, friction: FrictionSpec = None, *,
                    n_edges: int = 8, linf: bool = False,
                    length: float | ArrayLike | None = None, positive_part: bool = False,
                    backend: Backend = "auto") -> BatchedStability:
    """Force closure, margin, ε₁ (and ε_∞), σ-measures of every grasp of a batch (module doc).

    Args:
        grasp: the grasps' matrices, or a batched ContactSystem.
        friction: friction per contact (not with a ContactSystem).
        n_edges: edges of the linearized cones.
        linf: also ε_∞.
        length: characteristic length L (not with a ContactSystem).
        positive_part: margin and ε as ``max(·, 0)`` (:func:`epsilon_batch`,
            :func:`force_closure_batch`): the fast path for grasps that are not force closure.
        backend: of :func:`epsilon_batch`.
    """
    if not isinstance(linf, bool | np.bool_):
        raise ArgumentError(f"linf must be True or False; got {linf!r}")
    if not isinstance(positive_part, bool | np.bool_):
        raise ArgumentError(f"positive_part must be True or False; got {positive_part!r}")
    system = _system(grasp, friction, length)
    n = _check_n_edges(n_edges)
    chosen = _check_backend(backend)
    pp = bool(positive_part)
    fc, run = _closure(system, n, FORCE_CLOSURE_TOL, pp, chosen)  # one kernel run: margin and ε₁
    e1 = _epsilon(system, n, False, "l1", pp, chosen, run).epsilon
    einf = _epsilon(system, n, False, "linf", pp, chosen, None).epsilon if linf else None
    svd = _svd_measures(system.scaled_grasp_map()[..., system.effective_columns()])
    return BatchedStability(fc.force_closure, fc.margin, e1, einf, svd["sigma_min"],
                            svd["isotropy"], svd["ellipsoid_volume"])


def random_systems(n_grasps: int, n_contacts: int, *, mu: float = 0.5, seed: int = 0,
                   spread: float = 0.3) -> ContactSystem:
    """``n_grasps`` random point contacts with friction on the unit sphere (benchmarks, tests).

    Contact points uniform on the sphere; inward normals ``−p`` perturbed by a Gaussian of
    standard deviation ``spread`` (so some grasps are force closure and some are not).
    """
    b = as_strict_int(n_grasps, "n_grasps", low=1)
    m = as_strict_int(n_contacts, "n_contacts", low=1)
    rng = np.random.default_rng(seed)
    P = rng.normal(size=(b, m, 3))
    P /= np.linalg.norm(P, axis=-1, keepdims=True)
    N = -P + spread * rng.normal(size=(b, m, 3))
    return ContactSystem.from_points(P, N, ContactFrictionModel("point_with_friction", mu))


def benchmark(n_contacts: int = 4, *, n_grasps: int = 2000, n_reference: int = 40,
              n_edges: int = 8, seed: int = 0, repeats: int = 3) -> dict[str, float]:
    """Grasps per second of :func:`epsilon_batch` and of :func:`ferrari_canny` (ε₁), one run.

    All on the same random grasps (:func:`random_systems`): the batched path on ``n_grasps``
    of them at once (exact ε, ``positive_part=True``, and exact ε on the force-closure ones
    alone, where the kernel answers every grasp), the reference one grasp at a time on
    the first ``n_reference``; the best of ``repeats`` interleaved runs of each (first-call
    compilation excluded).  Also the force-closure margin: :func:`force_closure_batch` (exact,
    and ``positive_part``) against the reference LP (:func:`force_closure`, one grasp at a time).

    Returns:
        ``{"batched_grasps_per_s", "batched_positive_part_grasps_per_s",
        "batched_force_closure_only_grasps_per_s", "reference_grasps_per_s",
        "force_closure_grasps_per_s",
        "force_closure_batch_grasps_per_s", "force_closure_batch_positive_part_grasps_per_s",
        "fraction_by_reference",
        "fraction_force_closure", "max_abs_difference"}`` (the difference of the batched ε from
        the reference over the reference grasps).
    """
    if not isinstance(repeats, int) or repeats < 1:
        raise ArgumentError(f"repeats must be an integer ≥ 1; got {repeats!r}")
    system = random_systems(n_grasps, n_contacts, seed=seed)
    items = [system.item((i,)) for i in range(min(n_reference, n_grasps))]
    epsilon_batch(items[0], n_edges=n_edges)  # compile / load the kernel
    force_closure_batch(items[0], n_edges=n_edges)
    t_b = t_p = t_r = t_f = t_fb = t_fp = t_c = math.inf
    ref = np.zeros(len(items))
    res = epsilon_batch(system, n_edges=n_edges)
    keep = res.epsilon > 0
    closed = ContactSystem(system.frames[keep], system.friction, system.length[keep])
    for _ in range(repeats):
        t0 = time.perf_counter()
        epsilon_batch(closed, n_edges=n_edges)
        t_c = min(t_c, time.perf_counter() - t0)
        t0 = time.perf_counter()
        res = epsilon_batch(system, n_edges=n_edges)
        t_b = min(t_b, time.perf_counter() - t0)
        t0 = time.perf_counter()
        epsilon_batch(system, n_edges=n_edges, positive_part=True)
        t_p = min(t_p, time.perf_counter() - t0)
        t0 = time.perf_counter()
        force_closure_batch(system, n_edges=n_edges)
        t_fb = min(t_fb, time.perf_counter() - t0)
        t0 = time.perf_counter()
        force_closure_batch(system, n_edges=n_edges, positive_part=True)
        t_fp = min(t_fp, time.perf_counter() - t0)
        t0 = time.perf_counter()
        for i, s in enumerate(items):
            ref[i] = float(ferrari_canny(s, n_edges=n_edges).epsilon)
        t_r = min(t_r, time.perf_counter() - t0)
        t0 = time.perf_counter()
        for s in items:
            force_closure(s, n_edges=n_edges)
        t_f = min(t_f, time.perf_counter() - t0)
    return {"batched_grasps_per_s": n_grasps / t_b,
            "batched_positive_part_grasps_per_s": n_grasps / t_p,
            "batched_force_closure_only_grasps_per_s": int(np.sum(keep)) / t_c,
            "reference_grasps_per_s": len(items) / t_r,
            "force_closure_grasps_per_s": len(items) / t_f,
            "force_closure_batch_grasps_per_s": n_grasps / t_fb,
            "force_closure_batch_positive_part_grasps_per_s": n_grasps / t_fp,
            "fraction_by_reference": float(np.mean(res.by_reference)),
            "fraction_force_closure": float(np.mean(res.epsilon > 0)),
            "max_abs_difference": float(np.max(np.abs(res.epsilon[:len(items)] - ref)))}
