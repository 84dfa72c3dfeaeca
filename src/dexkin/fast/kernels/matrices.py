# mypy: ignore-errors
"""The per-state matrices J_oc, J_f, G, J_h (eqs. 9–12), row block by row block.

For each state and contact i (:func:`matrices`): (1–2) the forward kinematics of the
contact's chain (product of exponentials) and its body Jacobian J_pf = J_chain A_i; (3) the
object in the link frame; (4) the contact geometry of both surfaces in closed form
(:mod:`dexkin.fast.kernels.charts`); (5) ``Ad_lo Ad_os J_c`` (eq. 9); (6) J_gc (eq. 1);
(7) the row blocks of J_oc and J_f (eq. 10); (8) the rows of G and J_h through the constraint
matrix H (eq. 12).  The formulas are those of the reference path (dexkin.fingers,
dexkin.contact, dexkin.grasp), written out on 3 × 3 blocks.

No allocation in the loop: :class:`RowScratch` is made once per call (inlined, see
:mod:`dexkin.fast.kernels`) and unpacked once, and the eight steps are one loop body, marked
by comments.  Reason: a version with a helper function per step (taking the tuples, or their
arrays) measured 12–30 % slower per state on the 4-finger hand (reference-count updates at
each call); only the branch-free 3 × 3 helpers below are separate.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from dexkin.fast.kernels.charts import geometry_into
from dexkin.fast.kernels.constants import GENERAL, PURE, ROLL


class RowScratch(NamedTuple):
    """Scratch of one contact's rows (names as in the formulas; l link, o object, c contact)."""

    R: object  # (3, 3) R_{b l}, the link in the chain base
    p: object  # (3,) p_{b l}
    Re: object  # (3, 3) one joint's exp; reused as R_lcᵀ
    tmp3: object  # (3,)
    S: object  # (6, nmax) spatial screws of the chain
    Jch: object  # (6, nmax) body Jacobian of the chain
    d: object  # (6, 3) chart derivatives
    Fo: object  # (3, 3) Gauss frame of the object surface
    po: object  # (3,) its point
    Mo: object  # (2, 2) M_o
    Ko: object  # (2, 2) K_o
    To: object  # (2,) T_o
    Ff: object  # finger surface: frame, point, M_f, K_f, T_f
    pf: object
    Mf: object
    Kf: object
    Tf: object
    Jc2: object  # (6, 5) Ad_lo Ad_os J_c
    Jgc: object  # (5, 5) J_gc
    Adlc: object  # (6, 6) Ad_{g_lc}⁻¹
    Aco: object  # (6, 6) Ad_{g_lc}⁻¹ Ad_lo
    R3: object  # (3, 3)
    Jpf: object  # (6, n) J_pf of the contact
    Ad_lo: object  # (6, 6)
    Rlo: object  # (3, 3) the object in the link
    plo: object  # (3,)
    Rc: object  # (3, 3) the contact frame (object side) in the link
    Rcf: object  # (3, 3) the finger side's contact frame in the link
    pc: object  # (3,)
    Ros: object  # (3, 3) the object surface in the object, g_os
    pos: object  # (3,)


@njit(cache=True, inline="always")
def row_scratch(nmax, n):
    """A :class:`RowScratch` for chains of ``nmax`` joints and ``n`` joints in all."""
    return RowScratch(
        np.zeros((3, 3)), np.zeros(3), np.zeros((3, 3)), np.zeros(3), np.zeros((6, nmax)),
        np.zeros((6, nmax)), np.zeros((6, 3)), np.zeros((3, 3)), np.zeros(3),
        np.zeros((2, 2)), np.zeros((2, 2)), np.zeros(2), np.zeros((3, 3)), np.zeros(3),
        np.zeros((2, 2)), np.zeros((2, 2)), np.zeros(2),
        np.zeros((6, 5)), np.zeros((5, 5)), np.zeros((6, 6)), np.zeros((6, 6)),
        np.zeros((3, 3)), np.zeros((6, n)), np.zeros((6, 6)), np.zeros((3, 3)), np.zeros(3),
        np.zeros((3, 3)), np.zeros((3, 3)), np.zeros(3), np.zeros((3, 3)), np.zeros(3))


@njit(cache=True, forceinline=True)
def adjoint_into(R, p, out):
    """``out (6, 6) ← Ad_(R, p) = [[R, p̂R], [0, R]]``."""
    out[:] = 0.0
    for i in range(3):
        for j in range(3):
            out[i, j] = R[i, j]
            out[3 + i, 3 + j] = R[i, j]
    # p̂ R
    for j in range(3):
        out[0, 3 + j] = -p[2] * R[1, j] + p[1] * R[2, j]
        out[1, 3 + j] = p[2] * R[0, j] - p[0] * R[2, j]
        out[2, 3 + j] = -p[1] * R[0, j] + p[0] * R[1, j]


@njit(cache=True, forceinline=True)
def copy33(src, dst):
    """``dst ← src`` (3 × 3)."""
    for a in range(3):
        for b in range(3):
            dst[a, b] = src[a, b]


@njit(cache=True, forceinline=True)
def mm33_into(A, B, out):
    """``out ← A B`` for 3 × 3 matrices (no branches; out must not alias A or B)."""
    for i in range(3):
        a0, a1, a2 = A[i, 0], A[i, 1], A[i, 2]
        for j in range(3):
            out[i, j] = a0 * B[0, j] + a1 * B[1, j] + a2 * B[2, j]


@njit(cache=True, forceinline=True)
def _object_surface_pose(Ad_os, Ros, pos):
    """g_os from its adjoint (R, p̂R; 0, R): R, and p from p̂ = (p̂R) Rᵀ."""
    for a in range(3):
        for b in range(3):
            Ros[a, b] = Ad_os[3 + a, 3 + b]
    ph = np.zeros((3, 3))
    for a in range(3):
        for b in range(3):
            ph[a, b] = (Ad_os[a, 3] * Ros[b, 0] + Ad_os[a, 4] * Ros[b, 1]
                        + Ad_os[a, 5] * Ros[b, 2])
    pos[0] = 0.5 * (ph[2, 1] - ph[1, 2])
    pos[1] = 0.5 * (ph[0, 2] - ph[2, 0])
    pos[2] = 0.5 * (ph[1, 0] - ph[0, 1])


@njit(cache=True, no_cpython_wrapper=True)
def matrices(lay, inp, out, b0, b1, stage):
    """J_oc, J_f, G, J_h and J_gc of states ``b0 … b1 − 1`` into ``out`` (every entry written).

    ``lay``: :class:`~dexkin.fast.kernels.arguments.KernelLayout`; ``inp``:
    :class:`~dexkin.fast.kernels.arguments.KernelInputs`; ``out``:
    :class:`~dexkin.fast.kernels.arguments.KernelOutputs`.  ``stage`` 0 stops after each
    chain's forward kinematics and body Jacobian (the four matrices are then zeros).  The
    steps for each state and contact are the module docstring's, in one loop body (why: the
    module docstring).
    """
    (screws, Amap, g0R, g0p, baseR, basep, spR, spp, Ad_os, okind, opar, fkind, fpar, jkind,
     dims, colofs, hrows, hcount, hofs, fcol0, fcol1) = lay
    theta, g_po, eta = inp.theta, inp.g_po, inp.eta
    J_oc_all, J_f_all, G_all, J_h_all, J_gc_all = out.J_oc, out.J_f, out.G, out.J_h, out.J_gc
    (R, p, Re, tmp3, S, Jch, d, Fo, po, Mo, Ko, To, Ff, pf, Mf, Kf, Tf, Jc2, Jgc, Adlc, Aco, R3,
     Jpf, Ad_lo, Rlo, plo, Rc, Rcf, pc, Ros, pos) = row_scratch(screws.shape[1], theta.shape[1])
    _object_surface_pose(Ad_os, Ros, pos)
    m = screws.shape[0]
    for bi in range(b0, b1):
        th = theta[bi]
        Rpo = g_po[bi, :3, :3]
        ppo = g_po[bi, :3, 3]
        J_oc = J_oc_all[bi]
        J_f = J_f_all[bi]
        G = G_all[bi]
        J_h = J_h_all[bi]
        J_oc[:, :] = 0.0
        J_f[:, :] = 0.0
        G[:, :] = 0.0
        J_h[:, :] = 0.0
        for i in range(m):
            e = eta[bi, i]
            nmax = screws.shape[1]
            k0 = fcol0[i]  # the finger's columns: A_i and J_pf are zero elsewhere
            k1 = fcol1[i]
            # ---- 1. the chain: g_{b l} = exp(ξ₁q₁) ⋯ exp(ξ_k q_k) g_{b l}(0), q = A_i θ, and the
            # spatial screws S of the joints
            for a in range(3):
                p[a] = 0.0
                for b in range(3):
                    R[a, b] = 1.0 if a == b else 0.0
            for j in range(nmax):
                q = 0.0
                for k in range(k0, k1):
                    q += Amap[i, j, k] * th[k]
                v0, v1, v2 = screws[i, j, 0], screws[i, j, 1], screws[i, j, 2]
                w0, w1, w2 = screws[i, j, 3], screws[i, j, 4], screws[i, j, 5]
                Rw0 = R[0, 0] * w0 + R[0, 1] * w1 + R[0, 2] * w2
                Rw1 = R[1, 0] * w0 + R[1, 1] * w1 + R[1, 2] * w2
                Rw2 = R[2, 0] * w0 + R[2, 1] * w1 + R[2, 2] * w2
                S[0, j] = R[0, 0] * v0 + R[0, 1] * v1 + R[0, 2] * v2 + p[1] * Rw2 - p[2] * Rw1
                S[1, j] = R[1, 0] * v0 + R[1, 1] * v1 + R[1, 2] * v2 + p[2] * Rw0 - p[0] * Rw2
                S[2, j] = R[2, 0] * v0 + R[2, 1] * v1 + R[2, 2] * v2 + p[0] * Rw1 - p[1] * Rw0
                S[3, j] = Rw0
                S[4, j] = Rw1
                S[5, j] = Rw2
                sq, cq = np.sin(q), np.cos(q)
                ww = w0 * w0 + w1 * w1 + w2 * w2
                oc = 1.0 - cq
                Re[0, 0] = 1.0 + oc * (w0 * w0 - ww)
                Re[1, 1] = 1.0 + oc * (w1 * w1 - ww)
                Re[2, 2] = 1.0 + oc * (w2 * w2 - ww)
                Re[0, 1] = -sq * w2 + oc * w0 * w1
                Re[1, 0] = sq * w2 + oc * w0 * w1
                Re[0, 2] = sq * w1 + oc * w0 * w2
                Re[2, 0] = -sq * w1 + oc * w0 * w2
                Re[1, 2] = -sq * w0 + oc * w1 * w2
                Re[2, 1] = sq * w0 + oc * w1 * w2
                c0 = w1 * v2 - w2 * v1
                c1 = w2 * v0 - w0 * v2
                c2 = w0 * v1 - w1 * v0
                wv = (w0 * v0 + w1 * v1 + w2 * v2) * q
                pr = (1.0 - ww) * q
                pe0 = c0 - (Re[0, 0] * c0 + Re[0, 1] * c1 + Re[0, 2] * c2) + w0 * wv + v0 * pr
                pe1 = c1 - (Re[1, 0] * c0 + Re[1, 1] * c1 + Re[1, 2] * c2) + w1 * wv + v1 * pr
                pe2 = c2 - (Re[2, 0] * c0 + Re[2, 1] * c1 + Re[2, 2] * c2) + w2 * wv + v2 * pr
                for a in range(3):
                    p[a] += R[a, 0] * pe0 + R[a, 1] * pe1 + R[a, 2] * pe2
                mm33_into(R, Re, R3)
                copy33(R3, R)
            for a in range(3):
                p[a] += R[a, 0] * g0p[i, 0] + R[a, 1] * g0p[i, 1] + R[a, 2] * g0p[i, 2]
            mm33_into(R, g0R[i], R3)
            copy33(R3, R)
            # ---- 2. Ad_{g⁻¹} S → the chain's body Jacobian; J_pf = J_chain A_i.
            for j in range(nmax):
                s0, s1, s2, s3, s4, s5 = S[0, j], S[1, j], S[2, j], S[3, j], S[4, j], S[5, j]
                u0 = s0 - (p[1] * s5 - p[2] * s4)
                u1 = s1 - (p[2] * s3 - p[0] * s5)
                u2 = s2 - (p[0] * s4 - p[1] * s3)
                for a in range(3):
                    Jch[a, j] = R[0, a] * u0 + R[1, a] * u1 + R[2, a] * u2
                    Jch[3 + a, j] = R[0, a] * s3 + R[1, a] * s4 + R[2, a] * s5
            for a in range(6):
                for k in range(k0, k1):
                    s_ = 0.0
                    for j in range(nmax):
                        s_ += Jch[a, j] * Amap[i, j, k]
                    Jpf[a, k] = s_
            if stage == 0:
                continue
            # ---- 3. palm pose of the link, the object in the link frame g_{l o} and its adjoint
            bR = baseR[i]
            for a in range(3):
                tmp3[a] = bR[a, 0] * p[0] + bR[a, 1] * p[1] + bR[a, 2] * p[2] + basep[i, a]
            mm33_into(bR, R, R3)  # R_pl
            for a in range(3):
                for b in range(3):
                    Rlo[a, b] = R3[0, a] * Rpo[0, b] + R3[1, a] * Rpo[1, b] + R3[2, a] * Rpo[2, b]
            dp0, dp1, dp2 = ppo[0] - tmp3[0], ppo[1] - tmp3[1], ppo[2] - tmp3[2]
            for a in range(3):
                tmp3[a] = R3[0, a] * dp0 + R3[1, a] * dp1 + R3[2, a] * dp2
            for a in range(3):
                plo[a] = tmp3[a]
            adjoint_into(Rlo, plo, Ad_lo)
            # ---- 4. contact geometry of both surfaces (charts in closed form)
            geometry_into(okind[i], opar[i], e[0], e[1], d, po, Fo, Mo, Ko, To)
            geometry_into(fkind[i], fpar[i], e[2], e[3], d, pf, Ff, Mf, Kf, Tf)
            cps, sps = np.cos(e[4]), np.sin(e[4])
            # ---- 5. Ad_lo Ad_os J_c (eq. 9 in the link frame) from composed frames:
            # Ad_lo Ad_os Ad(F_o, p_o) = Ad(R_c, p_c), and the finger side's frame is
            # F_o · R_{c_f c_o}, columns (cψ x − sψ y, −sψ x − cψ y, −z); Ad(R, p) (v; w) =
            # (R v + p × R w; R w).
            mm33_into(Rlo, Ros, R3)
            mm33_into(R3, Fo, Rc)
            for a in range(3):
                tmp3[a] = Ros[a, 0] * po[0] + Ros[a, 1] * po[1] + Ros[a, 2] * po[2] + pos[a]
            for a in range(3):
                pc[a] = (Rlo[a, 0] * tmp3[0] + Rlo[a, 1] * tmp3[1] + Rlo[a, 2] * tmp3[2]
                         + plo[a])
            for a in range(3):
                Rcf[a, 0] = cps * Rc[a, 0] - sps * Rc[a, 1]
                Rcf[a, 1] = -sps * Rc[a, 0] - cps * Rc[a, 1]
                Rcf[a, 2] = -Rc[a, 2]
            for side in range(2):
                Rs = Rc if side == 0 else Rcf
                Ms = Mo if side == 0 else Mf
                Ks = Ko if side == 0 else Kf
                Ts = To if side == 0 else Tf
                sg = -1.0 if side == 0 else 1.0
                for j in range(2):
                    # Γ's column: top (M_0j, M_1j, 0), bottom (−(KM)_1j, (KM)_0j, (TM)_j).
                    t0 = Ms[0, j]
                    t1 = Ms[1, j]
                    b0 = -(Ks[1, 0] * t0 + Ks[1, 1] * t1)
                    b1 = Ks[0, 0] * t0 + Ks[0, 1] * t1
                    b2 = Ts[0] * t0 + Ts[1] * t1
                    w0 = Rs[0, 0] * b0 + Rs[0, 1] * b1 + Rs[0, 2] * b2
                    w1 = Rs[1, 0] * b0 + Rs[1, 1] * b1 + Rs[1, 2] * b2
                    w2 = Rs[2, 0] * b0 + Rs[2, 1] * b1 + Rs[2, 2] * b2
                    col = 2 * side + j
                    Jc2[0, col] = sg * (Rs[0, 0] * t0 + Rs[0, 1] * t1 + pc[1] * w2 - pc[2] * w1)
                    Jc2[1, col] = sg * (Rs[1, 0] * t0 + Rs[1, 1] * t1 + pc[2] * w0 - pc[0] * w2)
                    Jc2[2, col] = sg * (Rs[2, 0] * t0 + Rs[2, 1] * t1 + pc[0] * w1 - pc[1] * w0)
                    Jc2[3, col] = sg * w0
                    Jc2[4, col] = sg * w1
                    Jc2[5, col] = sg * w2
            w0, w1, w2 = Rc[0, 2], Rc[1, 2], Rc[2, 2]
            Jc2[0, 4] = pc[1] * w2 - pc[2] * w1
            Jc2[1, 4] = pc[2] * w0 - pc[0] * w2
            Jc2[2, 4] = pc[0] * w1 - pc[1] * w0
            Jc2[3, 4] = w0
            Jc2[4, 4] = w1
            Jc2[5, 4] = w2
            # ---- 6. J_gc (eq. 1) of the built-in model kinds
            dd = dims[i]
            kd = jkind[i]
            Jgc[:, :] = 0.0
            if kd == GENERAL:
                for r in range(5):
                    Jgc[r, r] = 1.0
            elif kd == PURE or kd == ROLL:
                Jgc[0, 0] = 1.0
                Jgc[1, 1] = 1.0
                for j in range(2):
                    X0 = cps * Mo[0, j] - sps * Mo[1, j]
                    X1 = -sps * Mo[0, j] - cps * Mo[1, j]
                    r1 = X1 / Mf[1, 1]
                    Jgc[3, j] = r1
                    Jgc[2, j] = (X0 - Mf[0, 1] * r1) / Mf[0, 0]
                row0 = Tf[0] * cps + Tf[1] * (-sps) + To[0]
                row1 = Tf[0] * (-sps) + Tf[1] * (-cps) + To[1]
                Jgc[4, 0] = row0 * Mo[0, 0] + row1 * Mo[1, 0]
                Jgc[4, 1] = row0 * Mo[0, 1] + row1 * Mo[1, 1]
                if kd == ROLL:
                    Jgc[4, 2] = 1.0
            for r in range(5):
                for j in range(5):
                    J_gc_all[bi, i, r, j] = Jgc[r, j]
            # ---- 7. the row block of J_oc (eq. 10): [Ad_lo | −Ad_lo Ad_os J_c J_gc], and of J_f
            r0 = 6 * i
            for a in range(6):
                for b in range(6):
                    J_oc[r0 + a, b] = Ad_lo[a, b]
            if dd > 0:
                # −(Ad_lo Ad_os J_c) J_gc
                for a in range(6):
                    for j in range(dd):
                        s_ = 0.0
                        for b in range(5):
                            s_ += Jc2[a, b] * Jgc[b, j]
                        J_oc[r0 + a, colofs[i] + j] = -s_
            for a in range(6):
                for k in range(k0, k1):
                    J_f[r0 + a, k] = Jpf[a, k]
            # ---- 8. G, J_h rows (eq. 12): H Ad_{g_{c o}}, H Ad_{g_{l c}}⁻¹ J_pf;
            # g_{l c} = g_{l s} g_{s c_f}.
            sR = spR[i]
            mm33_into(sR, Ff, R3)  # R_lc
            for a in range(3):
                tmp3[a] = sR[a, 0] * pf[0] + sR[a, 1] * pf[1] + sR[a, 2] * pf[2] + spp[i, a]
            # Ad of the inverse: (R_lcᵀ, −R_lcᵀ p_lc)
            Rt = Re
            for a in range(3):
                for b in range(3):
                    Rt[a, b] = R3[b, a]
            pinv0 = -(Rt[0, 0] * tmp3[0] + Rt[0, 1] * tmp3[1] + Rt[0, 2] * tmp3[2])
            pinv1 = -(Rt[1, 0] * tmp3[0] + Rt[1, 1] * tmp3[1] + Rt[1, 2] * tmp3[2])
            pinv2 = -(Rt[2, 0] * tmp3[0] + Rt[2, 1] * tmp3[1] + Rt[2, 2] * tmp3[2])
            tmp3[0], tmp3[1], tmp3[2] = pinv0, pinv1, pinv2
            adjoint_into(Rt, tmp3, Adlc)
            # Ad_{g_lc}⁻¹ Ad_lo = Ad(R_lcᵀ R_lo, R_lcᵀ p_lo − R_lcᵀ p_lc)
            mm33_into(Rt, Rlo, R3)
            for a in range(3):
                pc[a] = Rt[a, 0] * plo[0] + Rt[a, 1] * plo[1] + Rt[a, 2] * plo[2] + tmp3[a]
            adjoint_into(R3, pc, Aco)
            for h in range(hcount[i]):
                rr = hrows[i, h]
                for b in range(6):
                    G[b, hofs[i] + h] = Aco[rr, b]
                for k in range(k0, k1):
                    s_ = 0.0
                    for b in range(6):
                        s_ += Adlc[rr, b] * Jpf[b, k]
                    J_h[hofs[i] + h, k] = s_
