# mypy: ignore-errors
"""The section 4 tests of one state: ranks of J_f and J_oc, 4.1's norm, 4.2's range test.

Each function works on one state's J_oc, J_f (written by :mod:`dexkin.fast.kernels.matrices`)
and the call's scratch (:class:`~dexkin.fast.kernels.driver.StateScratch`, ``sc``):

* :func:`jf_blocks` — each 6 × n_f block of J_f (J_f is block diagonal) gets a Householder QR;
  its singular values come from the eigenvalues of the small Gram matrix ``RᵀR`` (cyclic
  Jacobi, all blocks in lockstep), or from LAPACK's SVD when the block is near the rank
  tolerance;
* :func:`manipulability_gram` — 4.1's matrix U₂ᵀ J_oc from the blocks' complements, and its
  smaller Gram matrix;
* :func:`joc_rank` — the extreme eigenvalues of J_ocᵀ J_oc and of 4.1's Gram matrix at once
  (:mod:`dexkin.fast.kernels.tridiag`); LAPACK's SVD of J_oc when they do not decide the rank;
* :func:`range_test` — 4.2's ``R(J_f) ⊆ R(J_oc)``.

The Gram route is exact enough only away from the rank tolerance: it is used when
``λ_min > GRAM_SAFE · λ_max`` and σ_min is clearly above the threshold (then the matrix has
full column rank for certain and the singular values carry errors ≲ eps · σ₁² / σ_min ≤
1e-12 σ₁); otherwise the matrix goes to LAPACK's SVD exactly as in the reference path, so rank
decisions near the tolerance are the reference's.  4.2 is a decision only:
‖W₂ᵀ J_f‖₂ ≥ σ_{c+1}(J_f) (the complement of a c-dimensional range misses at most c
directions), so it is false outright when σ_{c+1}(J_f) is clearly above its threshold;
otherwise W₂ᵀ J_f is formed with the structured Qᵀ (:mod:`dexkin.fast.kernels.joc`) and the
decision taken from its Frobenius norm bounds, or its spectral norm when they straddle the
threshold.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from dexkin.fast.kernels.constants import BOUND_MARGIN, GRAM_SAFE, SV_MARGIN
from dexkin.fast.kernels.gram import joc_gram_into
from dexkin.fast.kernels.jacobi import jacobi_eigs, sort_desc
from dexkin.fast.kernels.joc import joc_qr
from dexkin.fast.kernels.qr import house_cols, q_mat
from dexkin.fast.kernels.tridiag import extremes3, gram_rows_max, tridiag


@njit(cache=True, no_cpython_wrapper=True)
def jf_blocks(lay, Jf, tol_in, rank_rtol, sc, sig_row):
    """J_f's singular values (descending, into ``sig_row``) and rank, block by block.

    Leaves each block's QR in ``sc.fH, sc.fb`` and, for blocks sent to the SVD
    (``sc.blksvd``), its factors in ``sc.blkU, sc.blks, sc.blkV``; ``sc.blkk`` the blocks'
    ranks.  Returns ``(σ₁, the rank tolerance, the rank, whether a block used the SVD)``.
    """
    fcol0 = lay.fcol0
    fcol1 = lay.fcol1
    m = fcol0.shape[0]
    fH, fb, Gj, blam, blks, blkU, blkV, blkk, blksvd, stmp = (
        sc.fH, sc.fb, sc.Gj, sc.blam, sc.blks, sc.blkU, sc.blkV, sc.blkk, sc.blksvd, sc.stmp)
    nfmax = Gj.shape[0]
    nsig = sig_row.shape[0]
    for i in range(m):
        nf = fcol1[i] - fcol0[i]
        f0 = fcol0[i]
        H = fH[i]
        for a in range(6):
            for j in range(nf):
                H[a, j] = Jf[6 * i + a, f0 + j]
        house_cols(H, 6, nf, nf, fb[i])
        for a in range(nfmax):
            for b in range(nfmax):
                Gj[a, b, i] = 0.0
        for a in range(nf):
            for b in range(a, nf):
                s_ = 0.0
                for k in range(a + 1):
                    s_ += H[k, a] * H[k, b]
                Gj[a, b, i] = s_
                Gj[b, a, i] = s_
    jacobi_eigs(Gj, nfmax, m)
    s1 = 0.0
    for i in range(m):
        nf = fcol1[i] - fcol0[i]
        for j in range(nf):
            blam[i, j] = Gj[j, j, i]
        sort_desc(blam[i], nf, stmp)
        if nf > 0:
            s1 = max(s1, np.sqrt(max(blam[i, 0], 0.0)))
    tf = tol_in if tol_in >= 0 else rank_rtol * max(s1, 1.0)
    ns_ = 0
    rk = 0
    any_svd = False
    for i in range(m):
        nf = fcol1[i] - fcol0[i]
        f0 = fcol0[i]
        if nf == 0:
            blksvd[i] = False
            blkk[i] = 0
            continue
        lmx = blam[i, 0]
        lmn = blam[i, nf - 1]
        if lmn > GRAM_SAFE * lmx and np.sqrt(lmn) > (1.0 + SV_MARGIN) * tf:
            blksvd[i] = False
            blkk[i] = nf
            for j in range(nf):
                blks[i, j] = np.sqrt(blam[i, j])
            ks = nf
        else:
            blksvd[i] = True
            any_svd = True
            U, s, Vh = np.linalg.svd(Jf[6 * i:6 * i + 6, f0:f0 + nf].copy(), True)
            blkU[i] = U
            k = 0
            ks = s.shape[0]
            for j in range(ks):
                blks[i, j] = s[j]
                if s[j] > tf:
                    k += 1
            blkk[i] = k
            blkV[i, :ks, :nf] = Vh[:ks]
        for j in range(ks):
            sig_row[ns_] = blks[i, j]
            ns_ += 1
        rk += blkk[i]
    for j in range(ns_, nsig):
        sig_row[j] = 0.0
    sort_desc(sig_row, nsig, stmp)
    return s1, tf, rk, any_svd


@njit(cache=True, no_cpython_wrapper=True)
def manipulability_gram(lay, Joc, c, sc):
    """4.1's matrix U₂ᵀ J_oc and its smaller Gram matrix into ``sc.A2``; returns its order.

    U₂ spans the complement of R(J_f): per block, the trailing columns of its SVD's U or of its
    QR's Q (:func:`jf_blocks` first).  Row block i of J_oc is non-zero in the object columns
    and the block's contact columns only, so the rows of X = U₂ᵀ J_oc are kept compact: Xo
    (object part), Xc (contact part), Xb (block).
    """
    fcol0 = lay.fcol0
    fcol1 = lay.fcol1
    dims = lay.dims
    colofs = lay.colofs
    m = fcol0.shape[0]
    fH, fb, blkU, blkk, blksvd = sc.fH, sc.fb, sc.blkU, sc.blkk, sc.blksvd
    Uc, Xo, Xc, Xb, A2 = sc.Uc, sc.Xo, sc.Xc, sc.Xb, sc.A2
    nr = 0
    for i in range(m):
        nf = fcol1[i] - fcol0[i]
        d = dims[i]
        co = colofs[i]
        k = blkk[i]
        nk = 6 - k
        if nk == 0:
            continue
        if blksvd[i]:
            for a in range(6):
                for t in range(nk):
                    Uc[a, t] = blkU[i, a, k + t]
        else:
            for a in range(6):
                for t in range(nk):
                    Uc[a, t] = 1.0 if a == k + t else 0.0
            q_mat(fH[i], fb[i], 6, nf, Uc, nk, False)
        for t in range(nk):
            for j in range(6):
                s_ = 0.0
                for a in range(6):
                    s_ += Uc[a, t] * Joc[6 * i + a, j]
                Xo[nr + t, j] = s_
            for j in range(d):
                s_ = 0.0
                for a in range(6):
                    s_ += Uc[a, t] * Joc[6 * i + a, co + j]
                Xc[nr + t, j] = s_
            Xb[nr + t] = i
        nr += nk
    # Its smaller Gram matrix → A2 (n2 × n2).
    if nr <= c:
        n2 = nr
        for r_ in range(nr):
            dr = dims[Xb[r_]]
            for t in range(r_, nr):
                s_ = 0.0
                for j in range(6):
                    s_ += Xo[r_, j] * Xo[t, j]
                if Xb[t] == Xb[r_]:
                    for j in range(dr):
                        s_ += Xc[r_, j] * Xc[t, j]
                A2[r_, t] = s_
                A2[t, r_] = s_
    else:
        n2 = c
        for a in range(c):
            for b in range(c):
                A2[a, b] = 0.0
        for r_ in range(nr):
            i = Xb[r_]
            co = colofs[i]
            d = dims[i]
            for a in range(6 + d):
                xa = Xo[r_, a] if a < 6 else Xc[r_, a - 6]
                ia = a if a < 6 else co + a - 6
                for b in range(6 + d):
                    xb = Xo[r_, b] if b < 6 else Xc[r_, b - 6]
                    A2[ia, b if b < 6 else co + b - 6] += xa * xb
    return n2


@njit(cache=True, no_cpython_wrapper=True)
def joc_rank(lay, Joc, c, n2, tol_in, rank_rtol, keep_gram, sc):
    """Rank, σ₁ and σ_min of J_oc, and 4.1's ‖U₂ᵀ J_oc‖₂² (``sc.A2`` of order ``n2``).

    The extreme eigenvalues of J_ocᵀ J_oc (:func:`~dexkin.fast.kernels.gram.joc_gram_into`,
    into ``sc.Ae``; copied to ``sc.Mg`` when ``keep_gram``, for the forward solve) and of
    ``sc.A2`` at once; when they do not certify full column rank, LAPACK's SVD of J_oc into
    ``sc.Uo, sc.so, sc.Vho``.  Returns ``(σ₁, tol, σ_min, rank, used the SVD, λ_max(A2))``.
    """
    cdof = c - 6
    Ae, A2, Mg = sc.Ae, sc.A2, sc.Mg
    de, e2e, de2, e2e2, ve, pe = sc.de, sc.e2e, sc.de2, sc.e2e2, sc.ve, sc.pe
    joc_gram_into(lay, Joc, cdof, Ae)
    if n2 > 0:
        tridiag(A2, n2, de2, e2e2, ve, pe)
    if keep_gram:
        for a in range(c):
            for b in range(c):
                Mg[a, b] = Ae[a, b]
    tridiag(Ae, c, de, e2e, ve, pe)
    lmin, lmax, lam2 = extremes3(de, e2e, c, de2, e2e2, n2, True, True)
    s1o = np.sqrt(max(lmax, 0.0))
    to = tol_in if tol_in >= 0 else rank_rtol * max(s1o, 1.0)
    smin = np.sqrt(max(lmin, 0.0))
    oc_svd = not (lmin > GRAM_SAFE * lmax and smin > 100.0 * to)
    if oc_svd:
        Uo, so, Vho = np.linalg.svd(Joc.copy(), True)
        sc.Uo[:, :] = Uo
        sc.so[:] = so
        sc.Vho[:, :] = Vho
        s1o = so[0]
        to = tol_in if tol_in >= 0 else rank_rtol * max(s1o, 1.0)
        ro = 0
        for j in range(so.shape[0]):
            if so[j] > to:
                ro += 1
        smin = so[c - 1] if c <= so.shape[0] else 0.0
    else:
        ro = c
    return s1o, to, smin, ro, oc_svd, lam2


@njit(cache=True, no_cpython_wrapper=True)
def range_test(lay, Joc, Jf, ro, oc_svd, s1, rank_rtol, sig_row, sc):
    """4.2: ``R(J_f) ⊆ R(J_oc)``, i.e. ‖W₂ᵀ J_f‖₂ ≤ RANK_RTOL · max(σ₁(J_f), 1) (a decision).

    ``ro``, ``oc_svd``: J_oc's rank and whether its SVD is in ``sc`` (:func:`joc_rank`).
    Returns ``(feasible, J_oc's structured QR is in sc)``.
    """
    fcol0 = lay.fcol0
    fcol1 = lay.fcol1
    dims = lay.dims
    m = fcol0.shape[0]
    n = Jf.shape[1]
    nsig = sig_row.shape[0]
    Ae, de, e2e, ve, pe = sc.Ae, sc.de, sc.e2e, sc.ve, sc.pe
    cW, cb, St, sb, sofs, T6, Z = sc.cW, sc.cb, sc.St, sc.sb, sc.sofs, sc.T6, sc.Z
    ns = St.shape[0]
    thrB = rank_rtol * max(s1, 1.0)
    if ro < nsig and sig_row[ro] > BOUND_MARGIN * thrB:
        return False, False
    if oc_svd:
        Uo = sc.Uo
        Y = np.ascontiguousarray(Uo[:, ro:].T) @ np.ascontiguousarray(Jf)
        return np.sqrt(max(gram_rows_max(Y, Y.shape[0], n, Ae, de, e2e, ve, pe),
                           0.0)) <= thrB, False
    joc_qr(Joc, m, dims, lay.colofs, sofs, ns, cW, cb, St, sb)
    for a in range(ns):
        for j in range(n):
            Z[a, j] = 0.0
    for i in range(m):
        d = dims[i]
        nf = fcol1[i] - fcol0[i]
        f0 = fcol0[i]
        for a in range(6):
            for j in range(nf):
                T6[a, j] = Jf[6 * i + a, f0 + j]
        q_mat(cW[i], cb[i], 6, d, T6, nf, True)
        for a in range(6 - d):
            for j in range(nf):
                Z[sofs[i] + a, f0 + j] = T6[d + a, j]
    q_mat(St, sb, ns, 6, Z, n, True)
    fro2 = 0.0
    for a in range(6, ns):
        for j in range(n):
            fro2 += Z[a, j] * Z[a, j]
    fro = np.sqrt(fro2)
    ny = ns - 6
    if fro * BOUND_MARGIN <= thrB:
        return True, True
    if fro > BOUND_MARGIN * thrB * np.sqrt(min(ny, n)):
        return False, True
    return np.sqrt(max(gram_rows_max(Z[6:], ny, n, Ae, de, e2e, ve, pe), 0.0)) <= thrB, True
