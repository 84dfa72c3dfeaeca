"""Section 4 on whole batches: manipulable, kinematically determined, and the solves.

The decisions and numbers are those of :mod:`dexkin.analysis` (same tolerances: a singular
value counts when ``σ > RANK_RTOL · max(σ₁, 1)`` or ``> tol``; a residual is zero when
``≤ RANK_RTOL · max(‖·‖₂, 1)``, or ``FEASIBILITY_RTOL`` for the solves), computed with the
structure of the matrices:

* **J_f by blocks.**  With one contact per finger J_f is block diagonal (eq. 10): row block i is
  non-zero only in its finger's columns.  Its SVD is the union of the blocks' SVDs, so one
  batched ``np.linalg.svd`` on the ``(B, m, 6, n_f)`` stack of blocks replaces an SVD of the
  ``(6m, n)`` matrix, with the rank threshold taken from the largest σ over all blocks (as for
  the whole matrix).  ``(I − U₁U₁ᵀ)`` is then block diagonal too.
* **Spectral norms from Gram matrices.**  ``‖X‖₂² = λ_max(XᵀX)`` is computed from the small
  ``(6 + CDOF)`` or ``n`` Gram matrix: the largest eigenvalue of a Gram matrix has full relative
  accuracy (only small singular values lose it, and those come from SVDs here).
* **J_oc** has a dense object block, so it gets one thin batched SVD, shared by the
  determinacy test, ``‖J_oc‖₂`` and the forward solve's pseudo-inverse.

Bases (internal motions, J_ocg, N(J_oc)) are not computed: the results equal the reference
functions called with ``bases=False`` (and ``breaking=False`` for :func:`solve_forward`).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import EPS, FEASIBILITY_RTOL, RANK_RTOL
from dexkin._validation import as_float_array, guard_numerics
from dexkin.analysis.instantaneous import ForwardSolution, InverseSolution
from dexkin.analysis.kinematic import DeterminacyTest, ManipulabilityTest
from dexkin.analysis.linalg import check_tolerance
from dexkin.exceptions import DexkinError, ShapeError
from dexkin.fast.compiled import CompiledGrasp, FastKinematics

__all__ = ["Factors", "GraspAnalysis", "analyse", "factorize", "solve_forward", "solve_inverse"]

F = NDArray[np.float64]


class _SVD(NamedTuple):
    U: F  # (B, r, k) thin
    s: F  # (B, k)
    Vt: F  # (B, k, c)
    tol: F  # (B,)
    keep: NDArray[np.bool_]  # (B, k)
    rank: NDArray[np.int64]  # (B,)


class _BlockSVD(NamedTuple):
    """SVD of a block-diagonal J_f: blocks (B, m, 6, n_f) on column index sets."""

    U: F  # (B, m, 6, k)
    s: F  # (B, m, k)
    Vt: F  # (B, m, k, n_f)
    cols: NDArray[np.intp]  # (m, n_f)
    tol: F
    keep: NDArray[np.bool_]  # (B, m, k)
    rank: NDArray[np.int64]
    sigma: F  # (B, min(6m, n)) all singular values, descending


class Factors(NamedTuple):
    """Factorizations shared by the tests and the solves (flat batch ``B``).

    Attributes:
        J_f: the SVD of J_f (by blocks when block diagonal).
        J_oc: the thin SVD of J_oc.
    """

    J_f: _SVD | _BlockSVD
    J_oc: _SVD


def _threshold(s: F, tol: float | None) -> F:
    if tol is not None:
        return np.full(s.shape[0], float(tol))
    s1 = s.reshape(s.shape[0], -1).max(axis=1) if s.size else np.zeros(s.shape[0])
    return RANK_RTOL * np.maximum(s1, 1.0)


def _svd(A: F, tol: float | None) -> _SVD:
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    t = _threshold(s, tol)
    keep = s > t[:, None]
    return _SVD(U, s, Vt, t, keep, keep.sum(axis=-1))


def _block_svd(cg: CompiledGrasp, J_pf: F, tol: float | None) -> _BlockSVD:
    B, m, _, n = J_pf.shape
    cols = np.array(cg._cols_idx)  # (m, n_f)
    blocks = np.take_along_axis(J_pf, cols[None, :, None, :], axis=-1)  # (B, m, 6, n_f)
    U, s, Vt = np.linalg.svd(blocks, full_matrices=False)
    t = _threshold(s, tol)
    keep = s > t[:, None, None]
    rank = keep.sum(axis=(-2, -1))
    allsig = np.zeros((B, min(6 * m, n)))
    flat = -np.sort(-s.reshape(B, s.shape[1] * s.shape[2]), axis=-1)
    allsig[:, :flat.shape[1]] = flat
    return _BlockSVD(U, s, Vt, cols, t, keep, rank, allsig)


def _norm2(X: F) -> F:
    """Spectral norms of ``X (B, r, c)`` from the smaller Gram matrix."""
    if X.shape[-1] == 0 or X.shape[-2] == 0:
        return np.zeros(X.shape[0])
    Xt = np.swapaxes(X, -1, -2)
    Gm = Xt @ X if X.shape[-1] <= X.shape[-2] else X @ Xt
    lam = np.linalg.eigvalsh(Gm)[..., -1]
    return np.sqrt(np.maximum(lam, 0.0))


@guard_numerics
def factorize(cg: CompiledGrasp, kin: FastKinematics, tol: float | None = None) -> Factors:
    """The SVDs of J_f and J_oc for a flat batch (see the module docstring)."""
    tol = check_tolerance(tol)
    J_pf = kin.J_pf.reshape((-1,) + kin.J_pf.shape[-3:])
    J_oc = kin.J_oc.reshape((-1,) + kin.J_oc.shape[-2:])
    if cg.block_diagonal and cg._uniform_blocks:
        fsvd: _SVD | _BlockSVD = _block_svd(cg, J_pf, tol)
    else:
        fsvd = _svd(J_pf.reshape(J_pf.shape[0], 6 * J_pf.shape[1], J_pf.shape[-1]), tol)
    return Factors(fsvd, _svd(J_oc, tol))


def _apply_range_complement(f: _SVD | _BlockSVD, X: F) -> F:
    """``(I − U₁U₁ᵀ) X`` for J_f's U₁; X ``(B, 6m, c)``."""
    if isinstance(f, _BlockSVD):
        B, m = f.U.shape[:2]
        Xb = X.reshape(B, m, 6, X.shape[-1])
        U1 = f.U * f.keep[:, :, None, :]
        return (Xb - U1 @ (np.swapaxes(U1, -1, -2) @ Xb)).reshape(X.shape)
    U1 = f.U * f.keep[:, None, :]
    return X - U1 @ (np.swapaxes(U1, -1, -2) @ X)


def _sigma(f: _SVD | _BlockSVD) -> F:
    return f.sigma if isinstance(f, _BlockSVD) else f.s


def _sigma1(f: _SVD | _BlockSVD) -> F:
    s = _sigma(f)
    return s[:, 0] if s.shape[-1] else np.zeros(s.shape[0])


class GraspAnalysis(NamedTuple):
    """Section 4 at a batch of states.

    Attributes:
        manipulability: :class:`~dexkin.analysis.ManipulabilityTest` (sect. 4.1).
        determinacy: :class:`~dexkin.analysis.DeterminacyTest` (sect. 4.2).
        factors: the factorizations, to pass on to the solves.
    """

    manipulability: ManipulabilityTest
    determinacy: DeterminacyTest
    factors: Factors


@guard_numerics
def analyse(cg: CompiledGrasp, kin: FastKinematics, tol: float | None = None,
            factors: Factors | None = None) -> GraspAnalysis:
    """Manipulable (R(J_oc) ⊆ R(J_f)) and kinematically determined (J_oc full column rank).

    Equal to ``dexkin.analysis.manipulable(J_oc, J_f, tol)`` and
    ``kinematically_determined(J_oc, J_f, tol)`` on each state.

    Args:
        cg: the compiled grasp.
        kin: its matrices, from :meth:`CompiledGrasp.evaluate`.
        tol: absolute rank tolerance (default ``RANK_RTOL · max(σ₁, 1)``).
        factors: reuse factorizations from an earlier call with the same ``kin`` and ``tol``.
    """
    batch = kin.J_oc.shape[:-2]
    tol = check_tolerance(tol)
    fac = factors if factors is not None else factorize(cg, kin, tol)
    J_oc = kin.J_oc.reshape((-1,) + kin.J_oc.shape[-2:])
    J_f = kin.J_f.reshape((-1,) + kin.J_f.shape[-2:])
    fj, oj = fac.J_f, fac.J_oc
    cols = J_oc.shape[-1]
    # 4.1: ‖(I − U₁U₁ᵀ) J_oc‖₂ ≤ RANK_RTOL · max(‖J_oc‖₂, 1).
    nA = oj.s[:, 0] if oj.s.shape[-1] else np.zeros(J_oc.shape[0])
    res = _norm2(_apply_range_complement(fj, J_oc)) if cols else np.zeros(J_oc.shape[0])
    thr = RANK_RTOL * np.maximum(nA, 1.0)
    parts: list[Any] = [x.reshape(batch + x.shape[1:])
                        for x in (res <= thr, res, thr, fj.rank, _sigma(fj))]
    man = ManipulabilityTest(*parts)
    # 4.2: rank J_oc = 6 + CDOF; R(J_f) ⊆ R(J_oc).
    r = oj.rank
    smin = oj.s[:, cols - 1] if 0 < cols <= oj.s.shape[-1] else np.zeros(J_oc.shape[0])
    U1 = oj.U * oj.keep[:, None, :]
    PB = J_f - U1 @ (np.swapaxes(U1, -1, -2) @ J_f)
    resB = _norm2(PB) if J_f.shape[-1] else np.zeros(J_oc.shape[0])
    feas = resB <= RANK_RTOL * np.maximum(_sigma1(fj), 1.0)
    det = DeterminacyTest((r == cols).reshape(batch), r.reshape(batch), cols,
                          np.where(r == cols, smin, 0.0).reshape(batch), oj.tol.reshape(batch),
                          feas.reshape(batch))
    return GraspAnalysis(man, det, fac)


def _mv(A: F, x: F) -> F:
    return np.matmul(A, x[..., None])[..., 0]


def _pinv_apply(f: _SVD, b: F) -> F:
    """``A⁺ b`` from A's thin SVD (σ ≤ tol dropped)."""
    inv = np.where(f.keep, 1.0 / np.where(f.keep, f.s, 1.0), 0.0)
    return _mv(np.swapaxes(f.Vt, -1, -2), inv * _mv(np.swapaxes(f.U, -1, -2), b))


def _block_pinv_apply(f: _BlockSVD, b: F, n: int) -> F:
    B, m = f.U.shape[:2]
    bb = b.reshape(B, m, 6)
    inv = np.where(f.keep, 1.0 / np.where(f.keep, f.s, 1.0), 0.0)
    y = _mv(np.swapaxes(f.Vt, -1, -2), inv * _mv(np.swapaxes(f.U, -1, -2), bb))  # (B, m, n_f)
    out = np.zeros((B, n))
    np.put_along_axis(out, f.cols.reshape(1, -1).repeat(B, 0), y.reshape(B, f.cols.size),
                      axis=1)
    return out


def _jf_pinv_apply(cg: CompiledGrasp, kin_flat_Jpf: F, f: _SVD | _BlockSVD, b: F,
                   w: F | None, tol: float | None) -> F:
    """Minimum-(weighted-)norm least-squares solution of J_f x = b."""
    n = cg.n
    if w is None:
        return _block_pinv_apply(f, b, n) if isinstance(f, _BlockSVD) else _pinv_apply(f, b)
    s = 1.0 / np.sqrt(w)
    Jw = kin_flat_Jpf * s
    if isinstance(f, _BlockSVD):
        return s * _block_pinv_apply(_block_svd(cg, Jw, tol), b, n)
    return s * _pinv_apply(_svd(Jw.reshape(Jw.shape[0], 6 * Jw.shape[1], n), tol), b)


def _weights(weights: ArrayLike | None, n: int) -> F | None:
    if weights is None:
        return None
    w = as_float_array(weights, (n,), "weights", batch=False)
    if np.any(w <= 0):
        raise DexkinError(f"weights must be positive; got {w.tolist()}")
    return w


def _flat_vec(x: ArrayLike, k: int, name: str, B: int, batch: tuple[int, ...]) -> F:
    """``x (..., k)`` broadcast to the states' batch and flattened ``(B, k)``."""
    v = as_float_array(x, (k,), name)
    try:
        ok = np.broadcast_shapes(v.shape[:-1], batch) == batch
    except ValueError:
        ok = False
    if not ok:
        raise ShapeError(f"{name} has batch axes {v.shape[:-1]}, which do not broadcast to the "
                         f"batch {batch} of the states")
    return np.broadcast_to(v, batch + (k,)).reshape(B, k)


@guard_numerics
def solve_inverse(cg: CompiledGrasp, kin: FastKinematics, object_twist: ArrayLike | None = None,
                  contact_rates: ArrayLike | None = None, *, weights: ArrayLike | None = None,
                  tol: float | None = None, factors: Factors | None = None) -> InverseSolution:
    """Batched :func:`dexkin.analysis.solve_inverse` (``bases=False``): joint velocities.

    Args:
        cg: the compiled grasp.
        kin: its matrices.
        object_twist: ``(..., 6)`` V^b_po.
        contact_rates: ``(..., CDOF)`` η̇_gc.
        weights: ``(n,)`` positive weights of the joint-velocity norm.
        tol: absolute rank tolerance.
        factors: from :func:`analyse` or :func:`factorize` (same ``kin`` and ``tol``).

    Raises:
        DexkinError: when neither input is given.
    """
    batch = kin.J_oc.shape[:-2]
    B = int(np.prod(batch, dtype=np.int64))
    n, c = cg.n, 6 + cg.cdof
    w = _weights(weights, n)
    tol = check_tolerance(tol)
    if object_twist is None and contact_rates is None:
        raise DexkinError("give the object twist, the contact rates, or both")
    J_oc = kin.J_oc.reshape(B, 6 * cg.m, c)
    J_f = kin.J_f.reshape(B, 6 * cg.m, n)
    J_pf = kin.J_pf.reshape(B, cg.m, 6, n)
    fac = factors if factors is not None else factorize(cg, kin, tol)
    empty = (np.zeros((n, 0)), np.zeros((c, 0)))
    nA = fac.J_oc.s[:, 0] if fac.J_oc.s.shape[-1] else np.zeros(B)
    unique_f = fac.J_f.rank == n

    def out(mode: str, th: F, Vt: F, res: F, thr: F, unique: Any) -> InverseSolution:
        return InverseSolution(mode, th.reshape(batch + (n,)), Vt.reshape(batch + (c,)),
                               (res <= thr).reshape(batch), res.reshape(batch),
                               thr.reshape(batch), unique.reshape(batch), *empty)

    if contact_rates is None:
        V = _flat_vec(object_twist, 6, "object_twist", B, batch)  # type: ignore[arg-type]
        G = kin.G.reshape(B, 6, -1)
        J_h = kin.J_h.reshape(B, -1, n)
        b = _mv(np.swapaxes(G, -1, -2), V)
        if w is None:
            fh = _svd(J_h, tol)
            th = _pinv_apply(fh, b)
        else:
            sw = 1.0 / np.sqrt(w)
            th = sw * _pinv_apply(_svd(J_h * sw, tol), b)
            fh = _svd(J_h, tol)
        res = np.linalg.norm(b - _mv(J_h, th), axis=-1)
        thr = FEASIBILITY_RTOL * np.maximum(_norm2(G) * np.linalg.norm(V, axis=-1), EPS)
        rhs = _mv(J_f, th) - _mv(J_oc[..., :6], V)
        rates = _pinv_apply(_svd(J_oc[..., 6:], tol), rhs) if c > 6 else np.zeros((B, 0))
        Vt = np.concatenate([V, rates], axis=-1)
        return out("object", th, Vt, res, thr, fh.rank == n)
    rates = _flat_vec(contact_rates, cg.cdof, "contact_rates", B, batch)
    if object_twist is None:
        A_obj, A_c = J_oc[..., :6], J_oc[..., 6:]
        cc = _mv(A_c, rates)
        fo = _svd(A_obj, tol)
        U1 = fo.U * fo.keep[:, None, :]
        P = np.eye(6 * cg.m) - U1 @ np.swapaxes(U1, -1, -2)
        PJ = P @ J_f
        sw_g = None if w is None else 1.0 / np.sqrt(w)
        fp = _svd(PJ if sw_g is None else PJ * sw_g, tol)
        th_p = _pinv_apply(fp, _mv(P, cc))
        th = th_p if sw_g is None else sw_g * th_p
        V = _pinv_apply(fo, _mv(J_f, th) - cc)
        Vt = np.concatenate([V, rates], axis=-1)
        res = np.linalg.norm(_mv(J_oc, Vt) - _mv(J_f, th), axis=-1)
        thr = FEASIBILITY_RTOL * np.maximum(nA * np.linalg.norm(rates, axis=-1), EPS)
        return out("grasp_adjustment", th, Vt, res, thr, unique_f)
    V = _flat_vec(object_twist, 6, "object_twist", B, batch)
    Vt = np.concatenate([V, rates], axis=-1)
    b = _mv(J_oc, Vt)
    th = _jf_pinv_apply(cg, J_pf, fac.J_f, b, w, tol)
    res = np.linalg.norm(b - _mv(J_f, th), axis=-1)
    thr = FEASIBILITY_RTOL * np.maximum(nA * np.linalg.norm(Vt, axis=-1), EPS)
    return out("dextrous", th, Vt, res, thr, unique_f)


@guard_numerics
def solve_forward(cg: CompiledGrasp, kin: FastKinematics, joint_velocities: ArrayLike, *,
                  tol: float | None = None, factors: Factors | None = None) -> ForwardSolution:
    """Batched :func:`dexkin.analysis.solve_forward` (``breaking=False, bases=False``).

    ``violated`` names every contact of an infeasible state (no subset enumeration).
    """
    batch = kin.J_oc.shape[:-2]
    B = int(np.prod(batch, dtype=np.int64))
    n, c, m = cg.n, 6 + cg.cdof, cg.m
    tol = check_tolerance(tol)
    fac = factors if factors is not None else factorize(cg, kin, tol)
    th = _flat_vec(joint_velocities, n, "joint_velocities", B, batch)
    J_oc = kin.J_oc.reshape(B, 6 * m, c)
    J_f = kin.J_f.reshape(B, 6 * m, n)
    b = _mv(J_f, th)
    Vt = _pinv_apply(fac.J_oc, b)
    r = b - _mv(J_oc, Vt)
    res = np.linalg.norm(r, axis=-1)
    thr = FEASIBILITY_RTOL * np.maximum(_sigma1(fac.J_f) * np.linalg.norm(th, axis=-1), EPS)
    per = np.linalg.norm(r.reshape(B, m, 6), axis=-1)
    feasible = res <= thr
    violated = np.broadcast_to(~feasible[:, None], (B, m)).copy()
    return ForwardSolution(Vt.reshape(batch + (c,)), feasible.reshape(batch), res.reshape(batch),
                           thr.reshape(batch), per.reshape(batch + (m,)),
                           violated.reshape(batch + (m,)),
                           (fac.J_oc.rank == c).reshape(batch), np.zeros((c, 0)))
