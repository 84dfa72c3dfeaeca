# mypy: ignore-errors
"""Eigenvalues of many small symmetric matrices at once (cyclic Jacobi), and a small sort.

The kernel's J_f blocks are 6 × n_f (n_f ≤ 6): their singular values are the square roots of
the eigenvalues of the n_f × n_f Gram matrices ``RᵀR`` of their QR factors, which
:func:`jacobi_eigs` diagonalises in lockstep (one block per trailing index).
"""

from __future__ import annotations

import numpy as np
from numba import njit, types

from dexkin.fast.kernels.constants import JACOBI_TOL2


@njit(types.void(types.float64[:, :, ::1], types.int64, types.int64), cache=True)
def jacobi_eigs(A, nmax, nb):
    """Eigenvalues of ``nb`` symmetric ``nmax × nmax`` matrices ``A[:, :, b]`` (cyclic Jacobi).

    The matrices are rotated in lockstep (independent work in the innermost loop, so their
    latencies overlap); zero padding rows/columns are never touched.  The eigenvalues end up on
    the diagonals; absolute accuracy ~eps ‖A‖ (as for any backward stable method).
    """
    for _sweep in range(40):
        rotated = False
        for p in range(nmax - 1):
            for q in range(p + 1, nmax):
                for b in range(nb):
                    apq = A[p, q, b]
                    if apq == 0.0:
                        continue
                    app = A[p, p, b]
                    aqq = A[q, q, b]
                    if apq * apq <= JACOBI_TOL2 * abs(app * aqq):
                        A[p, q, b] = 0.0
                        A[q, p, b] = 0.0
                        continue
                    rotated = True
                    zeta = (aqq - app) / (2.0 * apq)
                    if abs(zeta) > 1e150:
                        t = 0.5 / zeta
                    else:
                        t = 1.0 / (abs(zeta) + np.sqrt(1.0 + zeta * zeta))
                        if zeta < 0.0:
                            t = -t
                    cs = 1.0 / np.sqrt(1.0 + t * t)
                    sn = t * cs
                    A[p, p, b] = app - t * apq
                    A[q, q, b] = aqq + t * apq
                    A[p, q, b] = 0.0
                    A[q, p, b] = 0.0
                    for k in range(nmax):
                        if k != p and k != q:
                            akp = A[k, p, b]
                            akq = A[k, q, b]
                            x = cs * akp - sn * akq
                            y = sn * akp + cs * akq
                            A[k, p, b] = x
                            A[p, k, b] = x
                            A[k, q, b] = y
                            A[q, k, b] = y
        if not rotated:
            break


@njit(cache=True, forceinline=True)
def sort_desc(x, n, tmp):
    """Sort ``x[:n]`` descending (ranks by comparison counts: no data-dependent branches)."""
    for i in range(n):
        tmp[i] = x[i]
    for i in range(n):
        xi = tmp[i]
        r = 0
        for j in range(n):
            xj = tmp[j]
            r += (xj > xi) or (xj == xi and j < i)
        x[r] = xi
