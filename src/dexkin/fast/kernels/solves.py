# mypy: ignore-errors
"""The dextrous inverse and the forward solve of one state, from section 4's factors.

* :func:`inverse_dextrous` — θ̇ = J_f⁺ J_oc Ṽ (:func:`dexkin.analysis.solve_inverse`,
  ``mode="dextrous"``), block by block: each J_f block's QR (full rank) or SVD (near the
  tolerance, truncated as the reference's ``lstsq``);
* :func:`forward` — Ṽ = J_oc⁺ J_f θ̇ (:func:`dexkin.analysis.solve_forward`): J_oc's SVD when
  section 4 needed it, else corrected semi-normal equations on the structured Cholesky factor
  of J_ocᵀ J_oc (:mod:`dexkin.fast.kernels.gram`), else J_oc's structured QR
  (:mod:`dexkin.fast.kernels.joc`).

Both take the factors section 4 left in the scratch ``sc``
(:mod:`dexkin.fast.kernels.section4`) and return the residual and its feasibility threshold
``FEASIBILITY_RTOL · max(σ₁ ‖x‖, eps)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from dexkin.fast.kernels.constants import EPS
from dexkin.fast.kernels.gram import gram_chol, gram_solve
from dexkin.fast.kernels.joc import joc_qr, joc_resid, joc_t_vec
from dexkin.fast.kernels.qr import back_sub, qt_vec


@njit(cache=True, no_cpython_wrapper=True)
def inverse_dextrous(lay, Joc, Jf, Vt, tf, s1o, feas_rtol, sc, th_row):
    """``th_row (n,)`` ← J_f⁺ J_oc Ṽ; returns ``(‖J_f θ̇ − J_oc Ṽ‖, threshold)``.

    ``tf``: J_f's rank tolerance; ``s1o``: σ₁(J_oc) (the threshold's scale).
    """
    fcol0 = lay.fcol0
    fcol1 = lay.fcol1
    dims = lay.dims
    colofs = lay.colofs
    m = dims.shape[0]
    n = Jf.shape[1]
    c = Joc.shape[1]
    fH, fb, blks, blkU, blkV, blksvd = sc.fH, sc.fb, sc.blks, sc.blkU, sc.blkV, sc.blksvd
    bvec, y6, thd = sc.bvec, sc.y6, sc.thd
    for i in range(m):
        d = dims[i]
        co = colofs[i]
        for a in range(6):
            s_ = 0.0
            for j in range(6):
                s_ += Joc[6 * i + a, j] * Vt[j]
            for j in range(d):
                s_ += Joc[6 * i + a, co + j] * Vt[co + j]
            bvec[6 * i + a] = s_
    for i in range(m):
        nf = fcol1[i] - fcol0[i]
        f0 = fcol0[i]
        if blksvd[i]:
            for j in range(nf):
                thd[f0 + j] = 0.0
            for j in range(min(6, nf)):
                if blks[i, j] > tf:
                    y = 0.0
                    for a in range(6):
                        y += blkU[i, a, j] * bvec[6 * i + a]
                    y /= blks[i, j]
                    for t in range(nf):
                        thd[f0 + t] += blkV[i, j, t] * y
        else:
            for a in range(6):
                y6[a] = bvec[6 * i + a]
            qt_vec(fH[i], fb[i], 6, nf, y6, 0)
            back_sub(fH[i], 0, 0, nf, y6, thd, f0)
    rr2 = 0.0
    for i in range(m):
        nf = fcol1[i] - fcol0[i]
        f0 = fcol0[i]
        for a in range(6):
            s_ = bvec[6 * i + a]
            for j in range(nf):
                s_ -= Jf[6 * i + a, f0 + j] * thd[f0 + j]
            rr2 += s_ * s_
    for j in range(n):
        th_row[j] = thd[j]
    vv = 0.0
    for j in range(c):
        vv += Vt[j] * Vt[j]
    return np.sqrt(rr2), feas_rtol * max(s1o * np.sqrt(vv), EPS)


@njit(cache=True, no_cpython_wrapper=True)
def forward(lay, Joc, Jf, td, oc_svd, to, qr_done, s1, feas_rtol, sc, V_row, per_row):
    """``V_row (c,)`` ← J_oc⁺ J_f θ̇; ``per_row (m,)`` the residual per contact.

    ``oc_svd``: J_oc's SVD is in ``sc`` (rank tolerance ``to``); ``qr_done``: its structured
    QR is; ``s1``: σ₁(J_f) (the threshold's scale).  Returns ``(‖J_oc Ṽ − J_f θ̇‖, threshold)``.
    """
    fcol0 = lay.fcol0
    fcol1 = lay.fcol1
    dims = lay.dims
    colofs = lay.colofs
    m = dims.shape[0]
    n = Jf.shape[1]
    c = Joc.shape[1]
    cdof = c - 6
    R6 = 6 * m
    bvec, V, y6, x6, yC, zs = sc.bvec, sc.V, sc.y6, sc.x6, sc.yC, sc.zs
    Uo, so, Vho = sc.Uo, sc.so, sc.Vho
    Mg, Lf, Li, yv, xv, rv = sc.Mg, sc.Lf, sc.Li, sc.yv, sc.xv, sc.rv
    cW, cb, St, sb, sofs = sc.cW, sc.cb, sc.St, sc.sb, sc.sofs
    ns = St.shape[0]
    for i in range(m):
        nf = fcol1[i] - fcol0[i]
        f0 = fcol0[i]
        for a in range(6):
            s_ = 0.0
            for j in range(nf):
                s_ += Jf[6 * i + a, f0 + j] * td[f0 + j]
            bvec[6 * i + a] = s_
    if oc_svd:
        for j in range(c):
            V[j] = 0.0
        for j in range(min(so.shape[0], c)):
            if so[j] > to:
                y = 0.0
                for a in range(R6):
                    y += Uo[a, j] * bvec[a]
                y /= so[j]
                for t in range(c):
                    V[t] += Vho[j, t] * y
    elif gram_chol(Mg, m, dims, colofs, cdof, Lf, Li):
        # Corrected semi-normal equations: V = (J_ocᵀJ_oc)⁻¹ J_ocᵀ b from the Gram
        # matrix's Cholesky factor, plus one step of refinement on the residual; with
        # cond(J_oc) ≤ 1e4 (GRAM_SAFE) as accurate as a QR solve (Björck).
        for step in range(2):
            if step == 0:
                joc_t_vec(Joc, m, dims, colofs, cdof, bvec, yv)
            else:
                joc_resid(Joc, m, dims, colofs, bvec, V, rv)
                joc_t_vec(Joc, m, dims, colofs, cdof, rv, yv)
            gram_solve(Lf, Li, m, dims, colofs, cdof, yv, xv)
            for a in range(6):
                V[a] = xv[cdof + a] if step == 0 else V[a] + xv[cdof + a]
            for j in range(cdof):
                V[6 + j] = xv[j] if step == 0 else V[6 + j] + xv[j]
    else:
        if not qr_done:
            joc_qr(Joc, m, dims, colofs, sofs, ns, cW, cb, St, sb)
        for i in range(m):
            d = dims[i]
            for a in range(6):
                y6[a] = bvec[6 * i + a]
            qt_vec(cW[i], cb[i], 6, d, y6, 0)
            for a in range(d):
                yC[colofs[i] - 6 + a] = y6[a]
            for a in range(6 - d):
                zs[sofs[i] + a] = y6[d + a]
        qt_vec(St, sb, ns, 6, zs, 0)
        back_sub(St, 0, 0, 6, zs, V, 0)
        for i in range(m):
            d = dims[i]
            co = colofs[i]
            W = cW[i]
            for a in range(d):
                s_ = yC[co - 6 + a]
                for b in range(6):
                    s_ -= W[a, d + b] * V[b]
                x6[a] = s_
            back_sub(W, 0, 0, d, x6, V, co)
    for j in range(c):
        V_row[j] = V[j]
    rr2 = 0.0
    for i in range(m):
        d = dims[i]
        co = colofs[i]
        pr = 0.0
        for a in range(6):
            s_ = bvec[6 * i + a]
            for j in range(6):
                s_ -= Joc[6 * i + a, j] * V[j]
            for j in range(d):
                s_ -= Joc[6 * i + a, co + j] * V[co + j]
            pr += s_ * s_
        per_row[i] = np.sqrt(pr)
        rr2 += pr
    tt = 0.0
    for j in range(n):
        tt += td[j] * td[j]
    return np.sqrt(rr2), feas_rtol * max(s1 * np.sqrt(tt), EPS)
