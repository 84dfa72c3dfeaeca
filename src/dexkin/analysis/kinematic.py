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
most ``RANK_RTOL · max(‖J_oc‖₂, 1)``.  These are the validated fronts of
:mod:`dexkin.analysis.core` (the ``"reference"`` route); :mod:`dexkin.fast.analysis` calls the
same functions on whole batches.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._validation import as_matrix, broadcast_batch, guard_numerics
from dexkin.analysis import core
from dexkin.analysis.core import DeterminacyTest, GeneralizedBases, ManipulabilityTest
from dexkin.analysis.factored import Factored
from dexkin.analysis.linalg import check_tolerance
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


def _factored(J_oc: ArrayLike, J_f: ArrayLike, tol: object) -> tuple[Factored, Factored]:
    A, B = _pair(J_oc, J_f)
    t = check_tolerance(tol)
    return Factored(A, t, "reference"), Factored(B, t, "reference")


@guard_numerics
def manipulable(J_oc: ArrayLike, J_f: ArrayLike, tol: float | None = None) -> ManipulabilityTest:
    """Is the system manipulable, R(J_oc) ⊆ R(J_f) (sect. 4.1)?  Batched.

    Args:
        J_oc: ``(..., 6m, 6 + CDOF)``.
        J_f: ``(..., 6m, n)``.
        tol: absolute rank tolerance for J_f (default: see :mod:`dexkin.analysis.linalg`).
    """
    return core.manipulability_test(*_factored(J_oc, J_f, tol))


@guard_numerics
def kinematically_determined(J_oc: ArrayLike, J_f: ArrayLike,
                             tol: float | None = None) -> DeterminacyTest:
    """Is Ṽ_oc determined by θ̇ (sect. 4.2)?  J_oc full column rank.  Batched."""
    return core.determinacy_test(*_factored(J_oc, J_f, tol))


@guard_numerics
def generalized_bases(J_oc: ArrayLike, J_f: ArrayLike,
                      tol: float | None = None) -> GeneralizedBases:
    """J_ocg (eq. 17), J_fgf (eq. 22), J_ocgf (eq. 23) and N(J_f) of one state.

    Args:
        J_oc: ``(6m, 6 + CDOF)``.
        J_f: ``(6m, n)``.
        tol: absolute rank tolerance.

    Raises:
        ShapeError: malformed matrices, or a batch (for one, :func:`dexkin.analysis.core.
            generalized_bases` pads each basis with zero columns to the largest in the batch).
    """
    A, B = _pair(J_oc, J_f)
    tol = check_tolerance(tol)
    if A.ndim != 2 or B.ndim != 2:
        raise ShapeError(f"generalized_bases takes the matrices of one state; got J_oc "
                         f"{A.shape} and J_f {B.shape} (for a batch, "
                         "dexkin.analysis.core.generalized_bases pads the bases to one width)")
    return core.generalized_bases(A, B, tol)
