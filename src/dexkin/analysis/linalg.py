"""Ranks and subspaces by SVD, with one documented, settable tolerance.

A singular value σ_i counts as non-zero when ``σ_i > tol``, where by default
``tol = RANK_RTOL · max(σ_1, 1)`` with ``RANK_RTOL = 1e-9`` (relative to the largest singular
value, but never below 1e-9 in absolute terms, so that a matrix of tiny entries is rank 0, not
full rank).  Pass ``tol=`` (absolute) to override.  Every function is batched over leading axes;
bases, whose sizes can differ between batch items, come back as a list for a batched input.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import RANK_RTOL
from dexkin._validation import as_float, as_matrix, guard_numerics

__all__ = ["SVDRank", "check_tolerance", "default_tolerance", "left_null_space", "null_space",
           "range_space", "rank", "svd_rank"]

F = NDArray[np.float64]


class SVDRank(NamedTuple):
    """Rank decision with its evidence.

    Attributes:
        rank: ``(...)`` int, number of singular values above ``tol``.
        singular_values: ``(..., min(r, c))`` descending.
        tol: ``(...)`` the threshold used.
    """

    rank: NDArray[np.int64]
    singular_values: F
    tol: F


def _matrix(A: ArrayLike, name: str) -> F:
    return as_matrix(A, name)


def check_tolerance(tol: object, name: str = "tol") -> float | None:
    """An absolute rank tolerance: None (the default rule) or a finite number ≥ 0.

    Raises:
        ShapeError: for anything else.
    """
    return None if tol is None else as_float(tol, name, nonnegative=True)


def default_tolerance(singular_values: F) -> F:
    """``RANK_RTOL · max(σ_1, 1)`` per batch item."""
    s1 = singular_values[..., 0] if singular_values.shape[-1] else np.zeros(
        singular_values.shape[:-1])
    return RANK_RTOL * np.maximum(s1, 1.0)


@guard_numerics
def svd_rank(A: ArrayLike, tol: float | None = None, *, name: str = "A") -> SVDRank:
    """Rank of ``A (..., r, c)`` by SVD, with the singular values and the threshold used."""
    a = _matrix(A, name)
    tol = check_tolerance(tol)
    s: F = (np.linalg.svd(a, compute_uv=False).astype(np.float64) if min(a.shape[-2:])
            else np.zeros(a.shape[:-2] + (0,)))
    t = default_tolerance(s) if tol is None else np.full(a.shape[:-2], float(tol))
    return SVDRank(np.sum(s > t[..., None], axis=-1), s, t)


@guard_numerics
def rank(A: ArrayLike, tol: float | None = None) -> NDArray[np.int64]:
    """Rank ``(...)`` of ``A (..., r, c)`` (see module doc for the tolerance)."""
    return svd_rank(A, tol).rank


def _bases(a: F, tol: float | None, which: str) -> F | list[F]:
    batch = a.shape[:-2]
    r, c = a.shape[-2:]
    flat = a.reshape((-1, r, c))
    out = []
    for M in flat:  # one SVD per item: the bases' sizes differ between items
        U, s, Vt = np.linalg.svd(M, full_matrices=True)
        t = default_tolerance(s[None])[0] if tol is None else float(tol)
        k = int(np.sum(s > t))
        if which == "null":
            out.append(Vt[k:].T.copy())
        elif which == "range":
            out.append(U[:, :k].copy())
        else:
            out.append(U[:, k:].copy())
    if not batch:
        return out[0]
    return out


@guard_numerics
def null_space(A: ArrayLike, tol: float | None = None) -> F | list[F]:
    """Orthonormal basis ``(c, c − rank)`` of N(A); a list (flattened batch order) when batched."""
    return _bases(_matrix(A, "A"), check_tolerance(tol), "null")


@guard_numerics
def range_space(A: ArrayLike, tol: float | None = None) -> F | list[F]:
    """Orthonormal basis ``(r, rank)`` of R(A) (U₁ of eq. 15); a list when batched."""
    return _bases(_matrix(A, "A"), check_tolerance(tol), "range")


@guard_numerics
def left_null_space(A: ArrayLike, tol: float | None = None) -> F | list[F]:
    """Orthonormal basis ``(r, r − rank)`` of N(Aᵀ) = R(A)^⊥ (U₂ of eq. 15); a list when batched."""
    return _bases(_matrix(A, "A"), check_tolerance(tol), "left")
