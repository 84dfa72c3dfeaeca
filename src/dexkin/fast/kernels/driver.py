# mypy: ignore-errors
"""The batch driver: :func:`pipeline_batch`, the whole pipeline for a flat batch of states.

Chunks of ``CHUNK`` states: the matrices of a chunk (:mod:`dexkin.fast.kernels.matrices`),
then, state by state while they are in cache, the section 4 tests
(:mod:`dexkin.fast.kernels.section4`) and the solves (:mod:`dexkin.fast.kernels.solves`).
Every scratch array is made once per call (:class:`StateScratch`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from dexkin.fast.kernels.constants import CHUNK
from dexkin.fast.kernels.matrices import matrices
from dexkin.fast.kernels.section4 import jf_blocks, joc_rank, manipulability_gram, range_test
from dexkin.fast.kernels.solves import forward, inverse_dextrous


class StateScratch(NamedTuple):
    """Scratch of one state's section 4 and solves (m contacts, n joints, c = 6 + CDOF).

    ``nfmax``/``dmax``: the largest finger block / contact dimension (≥ 1), ``ns = 6m − CDOF``
    the stacked complement rows, ``NE = max(c, n, 1)``.
    """

    sofs: object  # (m + 1,) int64 first stacked complement row of each contact block
    fH: object  # (m, 6, nfmax) each J_f block's QR (R and reflectors)
    fb: object  # (m, nfmax) its reflectors' β
    Gj: object  # (nfmax, nfmax, m) the blocks' Gram matrices RᵀR, then their eigenvalues
    blam: object  # (m, nfmax) the blocks' Gram eigenvalues, descending
    blks: object  # (m, 6) the blocks' singular values
    blkU: object  # (m, 6, 6) U of the blocks sent to the SVD
    blkV: object  # (m, 6, nfmax) their Vᴴ
    blkk: object  # (m,) int64 the blocks' ranks
    blksvd: object  # (m,) bool: the block went to the SVD
    cW: object  # (m, 6, dmax + 6) J_oc's contact blocks' QR, applied to their object columns
    cb: object  # (m, dmax) their β
    St: object  # (ns, 6) the stacked complement rows and their QR
    sb: object  # (6,) its β
    Ae: object  # (NE, NE) J_ocᵀ J_oc (permuted), destroyed by its tridiagonalization
    A2: object  # (NE, NE) 4.1's Gram matrix
    Mg: object  # (c, c) a copy of J_ocᵀ J_oc for the forward solve
    Lf: object  # (c, c) its Cholesky factor
    Li: object  # (c,) the factor's reciprocal diagonal
    yv: object  # (c,)
    xv: object  # (c,)
    rv: object  # (6m,)
    de: object  # (NE,) tridiagonal of Ae: diagonal
    e2e: object  # (NE,) squared off-diagonal
    de2: object  # (NE,) tridiagonal of A2
    e2e2: object  # (NE,)
    ve: object  # (NE,) tridiagonalization scratch
    pe: object  # (NE,)
    T6: object  # (6, 6 + dmax)
    Uc: object  # (6, 6) a block's complement basis
    Xo: object  # (6m, 6) U₂ᵀ J_oc, object columns
    Xc: object  # (6m, dmax) U₂ᵀ J_oc, the block's contact columns
    Xb: object  # (6m,) int64 the block of each row of X
    Z: object  # (ns, n) Qᵀ J_f's complement rows (4.2)
    bvec: object  # (6m,) right-hand sides
    y6: object  # (6,)
    x6: object  # (6,)
    yC: object  # (max(CDOF, 1),)
    zs: object  # (ns,)
    V: object  # (c,) the forward solution
    thd: object  # (n,) the inverse solution
    stmp: object  # (max(nsig, nfmax),) sort scratch
    Uo: object  # (6m, 6m) J_oc's SVD, when section 4 needed it
    so: object  # (c,)
    Vho: object  # (c, c)


@njit(cache=True, no_cpython_wrapper=True)
def state_scratch(lay, n, c, nsig):
    """A :class:`StateScratch` for the layout ``lay``, n joints, c = 6 + CDOF columns."""
    fcol0 = lay.fcol0
    fcol1 = lay.fcol1
    dims = lay.dims
    m = dims.shape[0]
    cdof = c - 6
    R6 = 6 * m
    nfmax = 1
    dmax = 1
    for i in range(m):
        nfmax = max(nfmax, fcol1[i] - fcol0[i])
        dmax = max(dmax, dims[i])
    # Stacked complement rows of the contact blocks (the object columns' QR works on them).
    sofs = np.zeros(m + 1, dtype=np.int64)
    for i in range(m):
        sofs[i + 1] = sofs[i] + 6 - dims[i]
    ns = sofs[m]  # = 6m − CDOF ≥ 6
    NE = max(c, n, 1)
    return StateScratch(
        sofs, np.zeros((m, 6, nfmax)), np.zeros((m, nfmax)), np.zeros((nfmax, nfmax, m)),
        np.zeros((m, nfmax)), np.zeros((m, 6)), np.zeros((m, 6, 6)), np.zeros((m, 6, nfmax)),
        np.zeros(m, dtype=np.int64), np.zeros(m, dtype=np.bool_), np.zeros((m, 6, dmax + 6)),
        np.zeros((m, dmax)), np.zeros((ns, 6)), np.zeros(6), np.zeros((NE, NE)),
        np.zeros((NE, NE)), np.zeros((c, c)), np.zeros((c, c)), np.zeros(c), np.zeros(c),
        np.zeros(c), np.zeros(R6), np.zeros(NE), np.zeros(NE), np.zeros(NE), np.zeros(NE),
        np.zeros(NE), np.zeros(NE), np.zeros((6, 6 + dmax)), np.zeros((6, 6)),
        np.zeros((R6, 6)), np.zeros((R6, dmax)), np.zeros(R6, dtype=np.int64),
        np.zeros((ns, n)), np.zeros(R6), np.zeros(6), np.zeros(6), np.zeros(max(cdof, 1)),
        np.zeros(ns), np.zeros(c), np.zeros(n), np.zeros(max(nsig, nfmax)),
        np.zeros((R6, R6)), np.zeros(c), np.zeros((c, c)))


@njit(cache=True)
def pipeline_batch(lay, inp, st, out):
    """The full pipeline for every state of the flat batch (module docstring).

    Args:
        lay: :class:`~dexkin.fast.kernels.arguments.KernelLayout`.
        inp: :class:`~dexkin.fast.kernels.arguments.KernelInputs` (B states).
        st: :class:`~dexkin.fast.kernels.arguments.KernelSettings`.
        out: :class:`~dexkin.fast.kernels.arguments.KernelOutputs`, written.
    """
    B, n = inp.theta.shape
    c = out.J_oc.shape[2]
    stage = st.stage
    if stage < 2:
        # B − B: a 0 typed int64 like the chunk loop's b0 (a literal 0 would make Numba compile
        # a second specialisation of matrices).
        matrices(lay, inp, out, B - B, B, stage)
        return
    tol_in = st.tol
    rank_rtol = st.rank_rtol
    nsig = out.sig_f.shape[1]
    sc = state_scratch(lay, n, c, nsig)
    for b0 in range(0, B, CHUNK):
        # The matrices of a chunk of states, then section 4 on them while they are in cache.
        b1 = min(B, b0 + CHUNK)
        matrices(lay, inp, out, b0, b1, stage)
        for bi in range(b0, b1):
            Joc = out.J_oc[bi]
            Jf = out.J_f[bi]
            sig_row = out.sig_f[bi]
            # ---- J_f by blocks: QR, Gram eigenvalues, SVD near the tolerance
            s1, tf, rk, any_svd = jf_blocks(lay, Jf, tol_in, rank_rtol, sc, sig_row)
            out.rank_f[bi] = rk
            # ---- 4.1's matrix, the rank of J_oc and both extreme eigenvalues
            n2 = manipulability_gram(lay, Joc, c, sc)
            s1o, to, smin, ro, oc_svd, lam2 = joc_rank(lay, Joc, c, n2, tol_in, rank_rtol,
                                                        stage >= 3, sc)
            out.used_svd[bi] = oc_svd or any_svd
            out.rank_oc[bi] = ro
            out.smin_oc[bi] = smin if ro == c else 0.0
            out.tol_oc[bi] = to
            # ---- 4.1: ‖U₂ᵀ J_oc‖₂ ≤ RANK_RTOL · max(‖J_oc‖₂, 1)
            out.man_res[bi] = np.sqrt(max(lam2, 0.0))
            out.man_thr[bi] = rank_rtol * max(s1o, 1.0)
            # ---- 4.2: R(J_f) ⊆ R(J_oc)
            feas, qr_done = range_test(lay, Joc, Jf, ro, oc_svd, s1, rank_rtol, sig_row, sc)
            out.feasB[bi] = feas
            if stage < 3:
                continue
            # ---- inverse (dextrous): θ̇ = J_f⁺ J_oc Ṽ;  forward: Ṽ = J_oc⁺ J_f θ̇
            res, thr = inverse_dextrous(lay, Joc, Jf, inp.V_tilde[bi], tf, s1o, st.feas_rtol,
                                        sc, out.th_inv[bi])
            out.res_inv[bi] = res
            out.thr_inv[bi] = thr
            res, thr = forward(lay, Joc, Jf, inp.theta_dot[bi], oc_svd, to, qr_done, s1,
                               st.feas_rtol, sc, out.Vt_fwd[bi], out.per_fwd[bi])
            out.res_fwd[bi] = res
            out.thr_fwd[bi] = thr
