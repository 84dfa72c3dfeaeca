"""Section 4 of the paper: manipulability and kinematic determinacy of J_oc Ṽ_oc = J_f θ̇.

* **Manipulable** (sect. 4.1): ``R(J_oc) ⊆ R(J_f)`` — every object/contact velocity Ṽ_oc can be
  produced by some θ̇.  With ``J_f = U Σ Vᵀ`` and ``U = [U₁ U₂]`` (eq. 15) this is
  ``U₂ᵀ J_oc = 0``; the residual ``‖U₂ᵀ J_oc‖₂`` is the margin that decides it.
* **Kinematically determined** (sect. 4.2): given a feasible θ̇, Ṽ_oc is unique, i.e. J_oc has
  full column rank ``6 + CDOF``; the margin is σ_min(J_oc).
* The generalized parameterizations: ``J_ocg`` (eq. 17), a basis of ``N(U₂ᵀ J_oc)``, so that
  feasible ``Ṽ_oc = J_ocg Ṽ_ocg``; ``J_fgf`` (eq. 22), a basis of the feasible θ̇ (those with
  ``J_f θ̇ ∈ R(J_oc)``); and ``J_ocgf = J_oc⁺ J_f J_fgf`` (eq. 23).

Tolerances: ranks as in :mod:`dexkin.analysis.linalg`; a residual counts as zero when it is at
most ``RANK_RTOL · max(‖J_oc‖₂, 1)``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import RANK_RTOL
from dexkin._validation import as_matrix, broadcast_batch, guard_numerics
from dexkin.analysis.linalg import (
    check_tolerance,
    default_tolerance,
    left_null_space,
    null_space,
)
from dexkin.exceptions import ShapeError

__all__ = [
    "DeterminacyTest",
    "GeneralizedBases",
    "ManipulabilityTest",
    "generalized_bases",
    "kinematically_determined",
    "manipulable",
]

F = NDArray[np.float64]


def _pair(J_oc: ArrayLike, J_f: ArrayLike, names: tuple[str, str] = ("J_oc", "J_f")
          ) -> tuple[F, F]:
    """Validate two matrices with the same number of rows and broadcasting batch axes."""
    A = as_matrix(J_oc, names[0])
    B = as_matrix(J_f, names[1])
    if A.shape[-2] != B.shape[-2]:
        raise ShapeError(f"{names[0]} and {names[1]} must have the same number of rows (6m); "
                         f"got {A.shape[-2]} and {B.shape[-2]}")
    broadcast_batch((A, 2), (B, 2), names=names)
    return A, B


def _range_projector_complement(B: F, tol: float | None) -> tuple[F, NDArray[np.int64], F]:
    """(I − U₁U₁ᵀ) for R(B), batched, with rank and singular values."""
    U, s, _ = np.linalg.svd(B, full_matrices=True)
    t = default_tolerance(s) if tol is None else np.full(B.shape[:-2], float(tol))
    r = np.sum(s > t[..., None], axis=-1)
    keep = np.arange(U.shape[-1]) >= r[..., None]  # columns of U₂
    P = (U * keep[..., None, :]) @ np.swapaxes(U, -1, -2)
    return P, r, s


class ManipulabilityTest(NamedTuple):
    """Result of :func:`manipulable`.

    Attributes:
        manipulable: ``(...)`` bool, R(J_oc) ⊆ R(J_f).
        residual: ``(...)`` ‖U₂ᵀ J_oc‖₂, the part of R(J_oc) outside R(J_f) (0 if manipulable).
        threshold: ``(...)`` the residual below which it counts as zero.
        rank_J_f: ``(...)`` rank of J_f.
        sigma_J_f: ``(..., min(6m, n))`` singular values of J_f (σ_r, the smallest kept, is how
            far J_f is from losing rank).
    """

    manipulable: NDArray[np.bool_]
    residual: F
    threshold: F
    rank_J_f: NDArray[np.int64]
    sigma_J_f: F


@guard_numerics
def manipulable(J_oc: ArrayLike, J_f: ArrayLike, tol: float | None = None) -> ManipulabilityTest:
    """Is the system manipulable, R(J_oc) ⊆ R(J_f) (sect. 4.1)?  Batched.

    Args:
        J_oc: ``(..., 6m, 6 + CDOF)``.
        J_f: ``(..., 6m, n)``.
        tol: absolute rank tolerance for J_f (default: see :mod:`dexkin.analysis.linalg`).
    """
    A, B = _pair(J_oc, J_f)
    tol = check_tolerance(tol)
    P, r, s = _range_projector_complement(B, tol)
    res = np.linalg.norm(P @ A, ord=2, axis=(-2, -1)) if A.shape[-1] else np.zeros(A.shape[:-2])
    nA = np.linalg.norm(A, ord=2, axis=(-2, -1)) if A.shape[-1] else np.zeros(A.shape[:-2])
    thr = RANK_RTOL * np.maximum(nA, 1.0)
    return ManipulabilityTest(res <= thr, res, thr, r, s)


class DeterminacyTest(NamedTuple):
    """Result of :func:`kinematically_determined`.

    Attributes:
        determined: ``(...)`` bool, J_oc has full column rank.
        rank_J_oc: ``(...)`` its rank.
        columns: 6 + CDOF.
        sigma_min: ``(...)`` σ_min(J_oc), the margin (0 when the columns are dependent).
        threshold: ``(...)`` the rank threshold used.
        any_theta_dot_feasible: ``(...)`` bool, R(J_f) ⊆ R(J_oc) (no θ̇ breaks the contact mode).
    """

    determined: NDArray[np.bool_]
    rank_J_oc: NDArray[np.int64]
    columns: int
    sigma_min: F
    threshold: F
    any_theta_dot_feasible: NDArray[np.bool_]


@guard_numerics
def kinematically_determined(J_oc: ArrayLike, J_f: ArrayLike,
                             tol: float | None = None) -> DeterminacyTest:
    """Is Ṽ_oc determined by θ̇ (sect. 4.2)?  J_oc full column rank.  Batched."""
    A, B = _pair(J_oc, J_f)
    tol = check_tolerance(tol)
    P, r, s = _range_projector_complement(A, tol)
    cols = A.shape[-1]
    t = default_tolerance(s) if tol is None else np.full(A.shape[:-2], float(tol))
    smin = s[..., cols - 1] if 0 < cols <= s.shape[-1] else np.zeros(A.shape[:-2])
    resB = np.linalg.norm(P @ B, ord=2, axis=(-2, -1)) if B.shape[-1] else np.zeros(A.shape[:-2])
    nB = np.linalg.norm(B, ord=2, axis=(-2, -1)) if B.shape[-1] else np.zeros(A.shape[:-2])
    feas = resB <= RANK_RTOL * np.maximum(nB, 1.0)
    return DeterminacyTest(r == cols, r, cols, np.where(r == cols, smin, 0.0), t, feas)


class GeneralizedBases(NamedTuple):
    """Bases of section 4 (unbatched).

    Attributes:
        J_ocg: ``(6 + CDOF, k)`` basis of the feasible Ṽ_oc (eq. 17).
        J_fgf: ``(n, j)`` basis of the feasible θ̇ (eq. 22).
        J_ocgf: ``(6 + CDOF, j)`` ``J_oc⁺ J_f J_fgf`` (eq. 23).
        internal: ``(n, n − rank J_f)`` basis of N(J_f): joint motions that move nothing.
    """

    J_ocg: F
    J_fgf: F
    J_ocgf: F
    internal: F


@guard_numerics
def generalized_bases(J_oc: ArrayLike, J_f: ArrayLike,
                      tol: float | None = None) -> GeneralizedBases | list[GeneralizedBases]:
    """J_ocg (eq. 17), J_fgf (eq. 22), J_ocgf (eq. 23) and N(J_f); a list for batched input."""
    A, B = _pair(J_oc, J_f)
    tol = check_tolerance(tol)
    batch = broadcast_batch((A, 2), (B, 2), names=("J_oc", "J_f"))
    if batch:
        flatA = np.broadcast_to(A, batch + A.shape[-2:]).reshape((-1,) + A.shape[-2:])
        flatB = np.broadcast_to(B, batch + B.shape[-2:]).reshape((-1,) + B.shape[-2:])
        return [generalized_bases(a, b, tol) for a, b in zip(flatA, flatB, strict=True)]  # type: ignore[misc]
    U2 = _basis(left_null_space(B, tol))
    J_ocg = _basis(null_space(U2.T @ A, tol)) if U2.shape[1] else np.eye(A.shape[1])
    W2 = _basis(left_null_space(A, tol))
    J_fgf = _basis(null_space(W2.T @ B, tol)) if W2.shape[1] else np.eye(B.shape[1])
    J_ocgf = np.linalg.pinv(A) @ B @ J_fgf
    return GeneralizedBases(J_ocg, J_fgf, J_ocgf, _basis(null_space(B, tol)))


def _basis(b: F | list[F]) -> F:
    """The single basis of an unbatched call."""
    assert not isinstance(b, list)
    return b
