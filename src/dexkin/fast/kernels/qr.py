# mypy: ignore-errors
"""Householder QR of small dense blocks, in place, and the products with its Q.

:func:`house_cols` factors the first columns of a block (LAPACK's dgeqrf convention: R in the
upper triangle, the reflectors' vectors with implied unit first entry below it, their β
apart) and applies the reflectors to the remaining columns; :func:`q_mat` and :func:`qt_vec`
multiply by Q or Qᵀ, :func:`back_sub` solves with R.  The kernel factors each 6 × n_f block of
J_f and each 6 × d_i contact block of J_oc with them (:mod:`dexkin.fast.kernels.joc`).
Backward stable: the computed R is the exact R of A + ΔA with ‖ΔA‖ ≲ c·k·eps‖A‖ (Higham,
*Accuracy and Stability of Numerical Algorithms*, thm. 19.4).
"""

from __future__ import annotations

import numpy as np
from numba import njit, types

# One explicit signature each (C-contiguous float64 arrays, int64 sizes): the callers pass
# literal sizes, and Numba would compile one specialisation per combination of literals.
_M = types.float64[:, ::1]
_V = types.float64[::1]
_I = types.int64


@njit(types.void(_M, _I, types.float64, _I, _M, _I, _I), cache=True, forceinline=True)
def reflect(H, k, bk, r, X, j0, j1):
    """``X[k:r, j0:j1] ← (I − β v vᵀ) X[k:r, j0:j1]``.

    Reflector k of :func:`house_cols` (v = (1, H[k+1:r, k]), β = ``bk``) applied to columns
    j0 … j1 − 1 of X.
    """
    for j in range(j0, j1):
        w = X[k, j]
        for i in range(k + 1, r):
            w += H[i, k] * X[i, j]
        w *= bk
        X[k, j] -= w
        for i in range(k + 1, r):
            X[i, j] -= w * H[i, k]


@njit(types.void(_M, _I, _I, _I, _V), cache=True, forceinline=True)
def house_cols(A, r, nref, ncol, beta):
    """Householder QR of the first ``nref`` columns of ``A[:r, :ncol]``, in place.

    R goes to the upper triangle of those columns, the reflectors' vectors (unit first entry
    implied) below it, their β to ``beta``; the reflectors are applied to all ``ncol`` columns
    (so ``A[:nref, nref:ncol]`` and ``A[nref:r, nref:ncol]`` hold the rows of ``Qᵀ A``).
    """
    for k in range(nref):
        s = 0.0
        for i in range(k + 1, r):
            s += A[i, k] * A[i, k]
        x0 = A[k, k]
        if s == 0.0:
            beta[k] = 0.0
            continue
        mu = np.sqrt(x0 * x0 + s)
        v0 = x0 - mu if x0 <= 0.0 else -s / (x0 + mu)
        bk = 2.0 * v0 * v0 / (s + v0 * v0)
        beta[k] = bk
        for i in range(k + 1, r):
            A[i, k] /= v0
        A[k, k] = mu
        reflect(A, k, bk, r, A, k + 1, ncol)


@njit(types.void(_M, _V, _I, _I, _M, _I, types.boolean), cache=True, forceinline=True)
def q_mat(H, beta, r, nref, X, q, transpose):
    """``X[:r, :q] ← Q X[:r, :q]``, or ``Qᵀ X[:r, :q]`` when ``transpose``.

    For the reflectors of :func:`house_cols`: Q = H_0 ⋯ H_{nref-1}, so Q applies them last
    first and Qᵀ first first.
    """
    for kk in range(nref):
        k = kk if transpose else nref - 1 - kk
        bk = beta[k]
        if bk == 0.0:
            continue
        reflect(H, k, bk, r, X, 0, q)


@njit(types.void(_M, _V, _I, _I, _V, _I), cache=True, forceinline=True)
def qt_vec(H, beta, r, nref, x, x0):
    """``x[x0:x0+r] ← Qᵀ x[x0:x0+r]`` for the reflectors of :func:`house_cols`."""
    for k in range(nref):
        bk = beta[k]
        if bk == 0.0:
            continue
        w = x[x0 + k]
        for i in range(k + 1, r):
            w += H[i, k] * x[x0 + i]
        w *= bk
        x[x0 + k] -= w
        for i in range(k + 1, r):
            x[x0 + i] -= w * H[i, k]


@njit(types.void(_M, _I, _I, _I, _V, _V, _I), cache=True, forceinline=True)
def back_sub(R, r0, c0, k, b, x, x0):
    """Solve ``R[r0:r0+k, c0:c0+k] x[x0:x0+k] = b[:k]`` (upper triangular)."""
    for i in range(k - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, k):
            s -= R[r0 + i, c0 + j] * x[x0 + j]
        x[x0 + i] = s / R[r0 + i, c0 + i]
