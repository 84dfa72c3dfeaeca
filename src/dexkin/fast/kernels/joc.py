# mypy: ignore-errors
"""J_oc's structured Householder QR and its products with J_oc.

J_oc = [A | C] (object columns A dense, contact columns C block diagonal with 6 × d_i blocks)
gets a structured Householder QR (:func:`joc_qr`): each contact block first (its reflectors
touch its six rows only), then the object columns on the stacked complement rows.  The factor
R is that of J_oc with the columns permuted (contact columns first: same singular values, same
range, same least-squares solution).  :func:`joc_t_vec` and :func:`joc_resid` are J_ocᵀ b and
b − J_oc V using the block structure.
"""

from __future__ import annotations

from numba import njit

from dexkin.fast.kernels.qr import house_cols


@njit(cache=True)
def joc_qr(Joc, m, dims, colofs, sofs, ns, cW, cb, St, sb):
    """Structured Householder QR of J_oc = [A | C] (module docstring).

    Contact block i: the QR of its 6 × d_i columns C_i, applied to the block's object columns
    A_i, in ``cW[i]`` (6 × (d_i + 6)): R_i and S_i in its first d_i rows, the complement rows
    below.  The stacked complement rows of all blocks, ``St`` (ns × 6, ns = 6m − CDOF), then get
    their own QR: R_A in its upper triangle.
    """
    for i in range(m):
        d = dims[i]
        co = colofs[i]
        W = cW[i]
        for a in range(6):
            for j in range(d):
                W[a, j] = Joc[6 * i + a, co + j]
            for j in range(6):
                W[a, d + j] = Joc[6 * i + a, j]
        house_cols(W, 6, d, d + 6, cb[i])
        for a in range(6 - d):
            for j in range(6):
                St[sofs[i] + a, j] = W[d + a, d + j]
    house_cols(St, ns, 6, 6, sb)


@njit(cache=True)
def joc_t_vec(Joc, m, dims, colofs, cdof, b, y):
    """``y ← J_ocᵀ b`` in the permuted order (contact columns, then object columns)."""
    for a in range(6):
        y[cdof + a] = 0.0
    for i in range(m):
        d = dims[i]
        co = colofs[i]
        for j in range(d):
            s = 0.0
            for t in range(6):
                s += Joc[6 * i + t, co + j] * b[6 * i + t]
            y[co - 6 + j] = s
        for a in range(6):
            s = 0.0
            for t in range(6):
                s += Joc[6 * i + t, a] * b[6 * i + t]
            y[cdof + a] += s


@njit(cache=True)
def joc_resid(Joc, m, dims, colofs, b, V, r):
    """``r ← b − J_oc V`` (V in J_oc's column order)."""
    for i in range(m):
        d = dims[i]
        co = colofs[i]
        for a in range(6):
            s = b[6 * i + a]
            for j in range(6):
                s -= Joc[6 * i + a, j] * V[j]
            for j in range(d):
                s -= Joc[6 * i + a, co + j] * V[co + j]
            r[6 * i + a] = s
