"""The SVD-based steps of section 4 on one matrix, computed by one of two routes.

The formulas of section 4 (:mod:`dexkin.analysis.core`) need, of a matrix A ``(..., r, c)``:
its rank decision, ‖A‖₂, the minimum-norm least-squares solution A⁺b, the range projector
A A⁺, and the complement ``(I − U₁U₁ᵀ) X`` of its range (U₁ the left singular vectors kept by
the rank tolerance of :mod:`dexkin.analysis.linalg`).  A :class:`Factored` is A with these
steps; its route says how they are computed.  The two routes agree to rounding but not to the
last digit, which is why both are kept (and tested equal, tests/analysis/test_core.py):

* ``"reference"`` — each step as :mod:`dexkin.analysis` has always computed it, so that the
  numbers it reports (and the CLI prints to the last digit, tests/cli/golden) do not change:
  the rank and ‖A‖₂ from the singular values alone (``svd(A, compute_uv=False)``, as
  :func:`~dexkin.analysis.svd_rank` and ``np.linalg.norm(A, 2)``); A⁺ formed from the thin SVD
  (:func:`~dexkin.analysis.pinv`) and then applied; the complement as the projector ``U₂U₂ᵀ``
  of the full SVD; other matrices' spectral norms by LAPACK.
* ``"lean"`` — one thin SVD per matrix, shared by every step: the rank, ``‖A‖₂ = σ₁``,
  ``A⁺b = V Σ⁺ (Uᵀ b)`` (two matrix-vector products, no matrix product), and
  ``X − U₁(U₁ᵀX)``; other matrices' spectral norms from the smaller Gram matrix
  (``‖X‖₂² = λ_max(XᵀX)``: the largest eigenvalue of a Gram matrix keeps full relative
  accuracy; only small singular values lose it, and those come from SVDs here).  When the row
  blocks of J_f touch disjoint columns (one contact per finger, eq. 10; :class:`Blocks`) its SVD
  is the union of the blocks' SVDs: one batched SVD of the ``(..., m, 6, n_f)`` blocks instead
  of one of the ``(..., 6m, n)`` matrix, with the threshold from the largest σ over all blocks
  (as for the whole matrix); the complement is then block diagonal too.

Every array keeps its leading batch axes ``...`` (broadcast as NumPy does).  No validation
here: the public functions validate, then call these.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from dexkin.analysis.linalg import rank_by_svd, threshold

__all__ = ["Blocks", "Factor", "Factored", "Route", "matvec", "spectral_norm", "svd_factor"]

F = NDArray[np.float64]
B = NDArray[np.bool_]
I64 = NDArray[np.int64]

#: How the SVD-based steps are computed (module docstring).
Route = Literal["reference", "lean"]


def matvec(A: F, x: F) -> F:
    """``A (..., r, c) · x (..., c) → (..., r)``, batched (one formula for both routes)."""
    return np.einsum("...ij,...j->...i", A, x)


class Blocks(NamedTuple):
    """The block structure of J_f (eq. 10).

    Row block k (rows 6k … 6k+5) is non-zero only in the columns ``cols[k]``.

    Attributes:
        cols: ``(m, n_f)`` the columns of each contact's row block: pairwise disjoint, the same
            number for every contact.
    """

    cols: NDArray[np.intp]

    @classmethod
    def from_columns(cls, columns: Sequence[slice | Sequence[int]], n: int) -> Blocks | None:
        """The structure of a J_f with ``n`` columns whose row block k uses ``columns[k]``.

        Returns:
            None when the blocks share a column (two contacts on one finger) or differ in
            width (the batched block SVD needs one width).
        """
        idx = [np.arange(n)[c] if isinstance(c, slice) else np.asarray(c, dtype=np.intp)
               for c in columns]
        if not idx or len({len(c) for c in idx}) != 1:
            return None
        flat = np.concatenate(idx)
        if np.unique(flat).size != flat.size:
            return None
        return cls(np.stack(idx).astype(np.intp))


class Factor(NamedTuple):
    """A thin SVD with its rank decision: of A ``(..., r, c)``, or of each block of A.

    Attributes:
        U: ``(..., r, k)``, ``k = min(r, c)`` (``(..., r, r)`` for the full SVD); by blocks
            ``(..., m, 6, k)``.
        s: ``(..., k)`` descending (by blocks ``(..., m, k)``).
        Vt: ``(..., k, c)`` (by blocks ``(..., m, k, n_f)``).
        tol: ``(...)`` the threshold: a singular value counts when it exceeds it.
        keep: like ``s``, ``s > tol``.
        rank: ``(...)``.
        sigma: ``(..., min(r, c))`` every singular value of A, descending.
        blocks: the block structure, or None.
    """

    U: F
    s: F
    Vt: F
    tol: F
    keep: B
    rank: I64
    sigma: F
    blocks: Blocks | None


def svd_factor(A: F, tol: float | None, blocks: Blocks | None = None, *,
                full: bool = False) -> Factor:
    """The SVD of ``A (..., r, c)`` with the rank decision at ``tol`` (None: the default rule).

    Args:
        A: the matrix.
        tol: absolute rank tolerance, or None for ``RANK_RTOL · max(σ₁, 1)``.
        blocks: factor A by its row blocks (A has ``6m`` rows).
        full: the full SVD (U square), as the reference complement uses; not with blocks.
    """
    if blocks is None:
        U, s, Vt = np.linalg.svd(A, full_matrices=full)
        t = threshold(s, tol)
        keep = s > t[..., None]
        return Factor(U, s, Vt, t, keep, np.sum(keep, axis=-1), s, None)
    batch, (r, n) = A.shape[:-2], A.shape[-2:]
    m, nf = blocks.cols.shape
    parts = np.take_along_axis(A.reshape(batch + (m, 6, n)),
                               blocks.cols.reshape((1,) * len(batch) + (m, 1, nf)), axis=-1)
    U, s, Vt = np.linalg.svd(parts, full_matrices=False)  # (..., m, 6, k), (..., m, k), ...
    mk = m * s.shape[-1]  # ≤ min(6m, n): the blocks' columns are disjoint
    sigma = np.zeros(batch + (min(r, n),))
    sigma[..., :mk] = -np.sort(-s.reshape(batch + (mk,)), axis=-1)
    t = threshold(sigma, tol)  # from the largest σ over all blocks, as for the whole matrix
    keep = s > t[..., None, None]
    return Factor(U, s, Vt, t, keep, np.sum(keep, axis=(-2, -1)), sigma, blocks)


def _inverse_singular_values(f: Factor) -> F:
    return np.where(f.keep, 1.0 / np.where(f.keep, f.s, 1.0), 0.0)


def _gram_norm(X: F) -> F:
    Xt = np.swapaxes(X, -1, -2)
    Gm = Xt @ X if X.shape[-1] <= X.shape[-2] else X @ Xt
    return np.sqrt(np.maximum(np.linalg.eigvalsh(Gm)[..., -1], 0.0))


def spectral_norm(X: F, route: Route) -> F:
    """``‖X‖₂ (...)`` of ``X (..., r, c)``, 0 for an empty matrix.

    By LAPACK's SVD (reference) or the Gram matrix's largest eigenvalue (lean).
    """
    if X.shape[-1] == 0 or X.shape[-2] == 0:
        return np.zeros(X.shape[:-2])
    if route == "lean":
        return _gram_norm(X)
    return np.linalg.norm(X, ord=2, axis=(-2, -1))


class Factored:
    """A matrix ``A (..., r, c)`` and its SVD-based steps by ``route`` (module docstring).

    Each factorization is computed on first use and kept, so the steps of one route share it.

    Args:
        A: the matrix.
        tol: absolute rank tolerance, or None for the default rule.
        route: ``"reference"`` or ``"lean"``.
        blocks: J_f's block structure (lean route only; None: A is factored whole).
        factor: a thin (or block) factor of A at ``tol`` computed before (lean route).
    """

    def __init__(self, A: F, tol: float | None, route: Route, blocks: Blocks | None = None,
                 factor: Factor | None = None) -> None:
        if route == "reference" and (blocks is not None or factor is not None):
            raise ValueError("the reference route factors the whole matrix itself")
        self.A = A
        self.tol = tol
        self.route: Route = route
        self.blocks = blocks
        if factor is not None:
            self.__dict__["thin"] = factor

    @cached_property
    def thin(self) -> Factor:
        """The thin SVD (by blocks when given), shared by every lean step and A⁺."""
        return svd_factor(self.A, self.tol, self.blocks)

    @cached_property
    def complement_factor(self) -> Factor:
        """The factor whose U₁ :meth:`complement` removes (full SVD for the reference)."""
        return svd_factor(self.A, self.tol, full=True) if self.route == "reference" \
            else self.thin

    @cached_property
    def rank(self) -> I64:
        """``(...)`` the rank (reference: from ``svd(A, compute_uv=False)``, as svd_rank)."""
        if self.route == "lean":
            return self.thin.rank
        return rank_by_svd(self.A, self.tol).rank

    @cached_property
    def norm2(self) -> F:
        """``‖A‖₂ (...)``: σ₁ of the thin factor (lean) or LAPACK's (reference)."""
        if self.route == "reference":
            return spectral_norm(self.A, "reference")
        sig = self.thin.sigma
        return sig[..., 0] if sig.shape[-1] else np.zeros(self.A.shape[:-2])

    @cached_property
    def pinv(self) -> F:
        """``A⁺ (..., c, r)`` from the thin SVD (singular values up to tol dropped)."""
        f = self.thin
        if f.blocks is not None:
            raise ValueError("A⁺ of a block factor is applied (solve), not formed")
        return np.swapaxes(f.Vt, -1, -2) @ (_inverse_singular_values(f)[..., :, None]
                                            * np.swapaxes(f.U, -1, -2))

    def solve(self, b: F) -> F:
        """``A⁺ b (..., c)`` for ``b (..., r)``: the minimum-norm least-squares solution."""
        if self.route == "reference":
            return matvec(self.pinv, b)
        f = self.thin
        inv = _inverse_singular_values(f)
        if f.blocks is None:
            return matvec(np.swapaxes(f.Vt, -1, -2), inv * matvec(np.swapaxes(f.U, -1, -2), b))
        m, nf = f.blocks.cols.shape
        bb = b.reshape(b.shape[:-1] + (m, 6))
        y = matvec(np.swapaxes(f.Vt, -1, -2), inv * matvec(np.swapaxes(f.U, -1, -2), bb))
        out = np.zeros(y.shape[:-2] + (self.A.shape[-1],))
        out[..., f.blocks.cols.reshape(-1)] = y.reshape(y.shape[:-2] + (m * nf,))
        return out

    def range_projector(self) -> F:
        """``A A⁺ = U₁U₁ᵀ (..., r, r)``, the orthogonal projector onto R(A) (not by blocks)."""
        if self.route == "reference":
            return self.A @ self.pinv
        f = self.thin
        U1 = f.U * f.keep[..., None, :]
        return U1 @ np.swapaxes(U1, -1, -2)

    def complement(self, X: F) -> F:
        """``(I − U₁U₁ᵀ) X (..., r, k)``: X's part outside R(A)."""
        f = self.complement_factor
        if self.route == "reference":
            r = f.rank
            keep2 = np.arange(f.U.shape[-1]) >= r[..., None]  # the columns of U₂
            P = (f.U * keep2[..., None, :]) @ np.swapaxes(f.U, -1, -2)
            return P @ X
        if f.blocks is None:
            U1 = f.U * f.keep[..., None, :]
            return X - U1 @ (np.swapaxes(U1, -1, -2) @ X)
        m = f.blocks.cols.shape[0]
        Xb = X.reshape(X.shape[:-2] + (m, 6, X.shape[-1]))
        U1 = f.U * f.keep[..., None, :]
        return (Xb - U1 @ (np.swapaxes(U1, -1, -2) @ Xb)).reshape(X.shape)
