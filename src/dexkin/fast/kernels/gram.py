# mypy: ignore-errors
"""Cholesky factor and solves of J_ocᵀ J_oc, in J_oc's block structure.

J_oc = [A | C]: object columns A (6m × 6, dense) and contact columns C (block diagonal, 6 × d_i
blocks).  In the permuted column order (contact columns first, then the object columns) its
Gram matrix is ``[[blkdiag(C_iᵀC_i), Cᵀ A], [Aᵀ C, AᵀA]]``, whose Cholesky factor keeps the
block-diagonal part (:func:`gram_chol`); :func:`gram_solve` solves with it.  The forward solve
uses them as corrected semi-normal equations (:mod:`dexkin.fast.kernels.solves`), only when
cond(J_oc) ≤ 1e4 (``GRAM_SAFE``), where they are as accurate as a QR solve (Björck, *Numerical
Methods for Least Squares Problems*, §2.5).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def gram_chol(Mg, m, dims, colofs, cdof, Lf, Li):
    """Cholesky factor L (lower) of J_ocᵀ J_oc in the permuted order; False if not positive.

    The contact blocks are decoupled, so L = [[blkdiag(L_i), 0], [K, L_S]]: a small Cholesky
    per block, its object rows K_i, and the Cholesky of the 6 × 6 Schur complement
    S = F − K Kᵀ (formed first: independent dot products, short dependency chains).  ``Li``
    gets the reciprocals of L's diagonal.
    """
    c = cdof + 6
    for i in range(m):
        d = dims[i]
        r0 = colofs[i] - 6
        for j in range(d):
            s = Mg[r0 + j, r0 + j]
            for k in range(j):
                s -= Lf[r0 + j, r0 + k] * Lf[r0 + j, r0 + k]
            if not s > 0.0:
                return False
            ljj = np.sqrt(s)
            Lf[r0 + j, r0 + j] = ljj
            inv = 1.0 / ljj
            Li[r0 + j] = inv
            for a in range(j + 1, d):
                t = Mg[r0 + a, r0 + j]
                for k in range(j):
                    t -= Lf[r0 + a, r0 + k] * Lf[r0 + j, r0 + k]
                Lf[r0 + a, r0 + j] = t * inv
            for a in range(6):
                t = Mg[cdof + a, r0 + j]
                for k in range(j):
                    t -= Lf[cdof + a, r0 + k] * Lf[r0 + j, r0 + k]
                Lf[cdof + a, r0 + j] = t * inv
    # S = F − K Kᵀ into the lower triangle of L's object block, then its Cholesky in place.
    for a in range(6):
        for b in range(a + 1):
            t = Mg[cdof + a, cdof + b]
            for k in range(cdof):
                t -= Lf[cdof + a, k] * Lf[cdof + b, k]
            Lf[cdof + a, cdof + b] = t
    for j in range(6):
        jj = cdof + j
        s = Lf[jj, jj]
        for k in range(cdof, jj):
            s -= Lf[jj, k] * Lf[jj, k]
        if not s > 0.0:
            return False
        ljj = np.sqrt(s)
        Lf[jj, jj] = ljj
        inv = 1.0 / ljj
        Li[jj] = inv
        for a in range(j + 1, 6):
            t = Lf[cdof + a, jj]
            for k in range(cdof, jj):
                t -= Lf[cdof + a, k] * Lf[jj, k]
            Lf[cdof + a, jj] = t * inv
    return c > 0


@njit(cache=True)
def gram_solve(Lf, Li, m, dims, colofs, cdof, y, x):
    """``x ← (L Lᵀ)⁻¹ y`` for the factor of :func:`gram_chol` (permuted order)."""
    for i in range(m):
        d = dims[i]
        r0 = colofs[i] - 6
        for j in range(d):
            s = y[r0 + j]
            for k in range(j):
                s -= Lf[r0 + j, r0 + k] * x[r0 + k]
            x[r0 + j] = s * Li[r0 + j]
    for j in range(6):
        jj = cdof + j
        s = y[jj]
        for k in range(cdof):
            s -= Lf[jj, k] * x[k]
        x[jj] = s
    for j in range(6):
        jj = cdof + j
        s = x[jj]
        for k in range(cdof, jj):
            s -= Lf[jj, k] * x[k]
        x[jj] = s * Li[jj]
    for j in range(5, -1, -1):
        jj = cdof + j
        s = x[jj]
        for a in range(j + 1, 6):
            s -= Lf[cdof + a, jj] * x[cdof + a]
        x[jj] = s * Li[jj]
    for i in range(m):
        d = dims[i]
        r0 = colofs[i] - 6
        for j in range(d):
            s = x[r0 + j]
            for a in range(6):
                s -= Lf[cdof + a, r0 + j] * x[cdof + a]
            x[r0 + j] = s
        for j in range(d - 1, -1, -1):
            s = x[r0 + j]
            for a in range(j + 1, d):
                s -= Lf[r0 + a, r0 + j] * x[r0 + a]
            x[r0 + j] = s * Li[r0 + j]


@njit(cache=True, forceinline=True)
def joc_gram_into(Joc, m, dims, colofs, cdof, Ae):
    """``Ae[:c, :c]`` ← J_ocᵀ J_oc in the permuted order (contact columns, then object columns).

    C_iᵀ C_i blocks on the diagonal, C_iᵀ A_i beside them, Σ A_iᵀ A_i in the corner (the
    other entries are zero).
    """
    c = cdof + 6
    R6 = 6 * m
    for a in range(c):
        for b in range(c):
            Ae[a, b] = 0.0
    for i in range(m):
        d = dims[i]
        co = colofs[i]
        r0 = co - 6
        for a in range(d):
            for b in range(a, d):
                s_ = 0.0
                for t in range(6):
                    s_ += Joc[6 * i + t, co + a] * Joc[6 * i + t, co + b]
                Ae[r0 + a, r0 + b] = s_
                Ae[r0 + b, r0 + a] = s_
            for b in range(6):
                s_ = 0.0
                for t in range(6):
                    s_ += Joc[6 * i + t, co + a] * Joc[6 * i + t, b]
                Ae[r0 + a, cdof + b] = s_
                Ae[cdof + b, r0 + a] = s_
    for a in range(6):
        for b in range(a, 6):
            s_ = 0.0
            for t in range(R6):
                s_ += Joc[t, a] * Joc[t, b]
            Ae[cdof + a, cdof + b] = s_
            Ae[cdof + b, cdof + a] = s_
