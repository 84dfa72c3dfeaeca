# mypy: ignore-errors
"""The QR route of the shooting system's velocity, compiled: one loop over a batch of states.

:func:`projected_velocity_qr` is the QR route of
:func:`dexkin.planning.shooting_system.projected_velocity` state by state (Householder QR of
:mod:`~dexkin.fast.kernels.qr` instead of LAPACK's; the same certificate and the same
formulas): a state whose J_oc is not certified full rank is left to the caller's SVD route
(``done[b]`` False).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from dexkin.fast.kernels.qr import back_sub, house_cols, q_mat, qt_vec


@njit(cache=True)
def projected_velocity_qr(A, Bf, u, rank_rtol, margin, thd, V, done):
    """``θ̇ = P_θ u`` and ``Ṽ = J_oc⁺ J_f θ̇`` of every state whose J_oc is certified.

    ``A (B, r, c)`` J_oc, ``Bf (B, r, n)`` J_f, ``u (B, n)``; writes ``thd (B, n)``,
    ``V (B, c)`` and ``done (B,)`` (False: not certified, ``thd``/``V`` left).  Certified:
    ``1/‖R⁻¹‖_F > margin · rank_rtol · max(‖J_oc‖_F, 1)`` with R the QR factor of J_oc; then
    θ̇ = u minus its part along the kept right singular vectors of ``W₂ᵀ J_f`` (the last
    ``r − c`` rows of ``Qᵀ J_f``, cut at ``rank_rtol · max(σ₁, 1)``) and ``Ṽ = R⁻¹ (Qᵀ J_f θ̇)[:c]``.
    """
    B, r, c = A.shape
    n = Bf.shape[2]
    W = np.empty((r, c))
    beta = np.empty(c)
    X = np.empty((r, n))
    D = np.empty((r - c, n))
    e = np.zeros(c)
    x = np.empty(c)
    y = np.empty(r)
    th = np.empty(n)
    for b in range(B):
        done[b] = False
        fro = 0.0
        for i in range(r):
            for j in range(c):
                a = A[b, i, j]
                W[i, j] = a
                fro += a * a
        house_cols(W, r, c, c, beta)
        singular = False
        for k in range(c):
            if W[k, k] == 0.0:
                singular = True
        if singular:
            continue
        nrm = 0.0  # ‖R⁻¹‖_F², column by column
        for k in range(c):
            e[k] = 1.0
            back_sub(W, 0, 0, c, e, x, 0)
            e[k] = 0.0
            for i in range(c):
                nrm += x[i] * x[i]
        if not 1.0 > margin * rank_rtol * max(np.sqrt(fro), 1.0) * np.sqrt(nrm):
            continue
        for i in range(n):
            th[i] = u[b, i]
        if r > c:
            for i in range(r):
                for j in range(n):
                    X[i, j] = Bf[b, i, j]
            q_mat(W, beta, r, c, X, n, True)
            for i in range(r - c):
                for j in range(n):
                    D[i, j] = X[c + i, j]
            _, sd, Vd = np.linalg.svd(D, full_matrices=False)
            thr = rank_rtol * max(sd[0], 1.0)
            for k in range(sd.shape[0]):
                if sd[k] > thr:
                    w = 0.0
                    for j in range(n):
                        w += Vd[k, j] * u[b, j]
                    for i in range(n):
                        th[i] -= Vd[k, i] * w
        for i in range(r):
            s = 0.0
            for j in range(n):
                s += Bf[b, i, j] * th[j]
            y[i] = s
        qt_vec(W, beta, r, c, y, 0)
        back_sub(W, 0, 0, c, y, x, 0)
        for i in range(c):
            V[b, i] = x[i]
        for i in range(n):
            thd[b, i] = th[i]
        done[b] = True
