"""The kernel's arguments, grouped: the grasp's layout, a batch of inputs, settings, outputs.

Named tuples of arrays (Numba compiles them as structs; no Numba import here, so that
:mod:`dexkin.fast.pipeline` can build them without it).  Every array is C-contiguous and
writeable, float64 unless said otherwise: Numba compiles one specialisation per array layout
and read-only flag, and each costs a full compile of the kernel.

Sizes: m contacts, n joints, ``nmax`` the longest chain (joints up to a contact's link),
``c = 6 + CDOF`` the columns of J_oc, ``W = Σ k_i`` the wrench dimensions.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = ["KernelInputs", "KernelLayout", "KernelOutputs", "KernelSettings", "PackedLayout",
           "pack_layout"]

F = NDArray[np.float64]
I64 = NDArray[np.int64]
B8 = NDArray[np.bool_]


class KernelLayout(NamedTuple):
    """The constant arrays of one compiled grasp (built once, by :mod:`dexkin.fast.pipeline`).

    Attributes:
        screws: ``(m, nmax, 6)`` joint screws ξ = (v, ω) of each contact's chain in its base
            frame, zero-padded (a zero screw is the identity).
        coupling: ``(m, nmax, n)`` joint value of chain joint j = ``coupling[i, j] @ θ``
            (the finger's columns, mimic joints included).
        g0_R: ``(m, 3, 3)``, g0_p: ``(m, 3)``: the contact link's frame at θ = 0 in the
            chain base, g_{b l}(0).
        base_R: ``(m, 3, 3)``, base_p: ``(m, 3)``: the finger base in the palm, g_{p b}.
        surface_R: ``(m, 3, 3)``, surface_p: ``(m, 3)``: the finger surface in its link,
            g_{l s} (the contact's surface_pose).
        Ad_os: ``(6, 6)`` the adjoint of the object surface's pose in the object, Ad_{g_os}.
        obj_chart: ``(m,)`` int64, obj_par: ``(m, 3)``: chart code
            (:mod:`~dexkin.fast.kernels.constants`) and parameters of each contact's object
            surface (its object_chart or the grasp's object surface).
        fin_chart: ``(m,)`` int64, fin_par: ``(m, 3)``: the same for the finger surfaces.
        jgc_kind: ``(m,)`` int64 J_gc kind of each contact model (PURE, ROLL, GENERAL, FIXED).
        dims: ``(m,)`` int64 d_i = dim η̇_gc of each contact (Σ d_i = CDOF).
        colofs: ``(m,)`` int64 first column of contact i's block in J_oc (``6 + Σ_{j<i} d_j``).
        h_rows: ``(m, 6)`` int64 the V_c components each model transmits (rows of H),
            zero-padded; h_count: ``(m,)`` their number k_i; h_ofs: ``(m,)`` the first row of
            contact i in J_h (first column in G).
        fcol0, fcol1: ``(m,)`` int64 the finger's columns ``fcol0[i]:fcol1[i]`` in θ.
    """

    screws: F
    coupling: F
    g0_R: F
    g0_p: F
    base_R: F
    base_p: F
    surface_R: F
    surface_p: F
    Ad_os: F
    obj_chart: I64
    obj_par: F
    fin_chart: I64
    fin_par: F
    jgc_kind: I64
    dims: I64
    colofs: I64
    h_rows: I64
    h_count: I64
    h_ofs: I64
    fcol0: I64
    fcol1: I64


class PackedLayout(NamedTuple):
    """A :class:`KernelLayout` in two buffers, as the kernel takes it (:func:`pack_layout`).

    Numba's dispatcher types and unboxes each array argument at every call (~0.15 µs each): the
    layout's 21 arrays were a third of a one-state call's arguments.  The kernel cuts them out
    again (:func:`dexkin.fast.kernels.packed.unpack_layout`), without copying.

    Attributes:
        f: the float64 fields, each raveled, in field order.
        i: the int64 fields, the same way.
        nmax: ``screws.shape[1]``, the longest chain (the other sizes are the inputs').
    """

    f: F
    i: I64
    nmax: int


def pack_layout(lay: KernelLayout) -> PackedLayout:
    """``lay``'s arrays in the two buffers of a :class:`PackedLayout`."""
    fl = [a.ravel() for a in lay if a.dtype == np.float64]
    il = [a.ravel() for a in lay if a.dtype == np.int64]
    return PackedLayout(np.concatenate(fl), np.concatenate(il), int(lay.screws.shape[1]))


class KernelInputs(NamedTuple):
    """A flat batch of B states and the motions to solve for.

    Attributes:
        theta: ``(B, n)`` joint angles.
        g_po: ``(B, 4, 4)`` object poses in the palm.
        eta: ``(B, m, 5)`` contact coordinates.
        V_tilde: ``(B, c)`` desired Ṽ_oc for the dextrous inverse solve.
        theta_dot: ``(B, n)`` joint velocities for the forward solve.
    """

    theta: F
    g_po: F
    eta: F
    V_tilde: F
    theta_dot: F


class KernelSettings(NamedTuple):
    """Scalars of one call.

    Attributes:
        tol: absolute rank tolerance, or −1 for the default ``rank_rtol · max(σ₁, 1)``.
        rank_rtol: :data:`dexkin._numerics.RANK_RTOL`.
        feas_rtol: :data:`dexkin._numerics.FEASIBILITY_RTOL`.
        stage: 0 stops after the forward kinematics and body Jacobians, 1 after the
            matrices, 2 after the section 4 tests; 3, everything.
        finite: 1: also write ``KernelOutputs.finite``; 0: leave it.
    """

    tol: float
    rank_rtol: float
    feas_rtol: float
    stage: int
    finite: int


class KernelOutputs(NamedTuple):
    """Everything the kernel writes (flat batch B; :class:`~dexkin.fast.pipeline.PipelineResult`).

    Attributes:
        J_oc: ``(B, 6m, c)``, J_f: ``(B, 6m, n)``, G: ``(B, 6, W)``, J_h: ``(B, W, n)``
            (every entry written at every stage).
        sig_f: ``(B, min(6m, n))`` singular values of J_f, descending; rank_f: ``(B,)`` int64.
        man_res, man_thr: ``(B,)`` 4.1's ‖U₂ᵀ J_oc‖₂ and its threshold.
        rank_oc: ``(B,)`` int64; smin_oc: σ_min(J_oc) (0 unless full column rank); tol_oc:
            its rank tolerance.
        feasB: ``(B,)`` bool, 4.2's R(J_f) ⊆ R(J_oc).
        th_inv: ``(B, n)`` the dextrous inverse θ̇; res_inv, thr_inv: ``(B,)`` its residual
            and feasibility threshold.
        Vt_fwd: ``(B, c)`` the forward Ṽ_oc; res_fwd, thr_fwd: ``(B,)``; per_fwd: ``(B, m)``
            the residual per contact.
        used_svd: ``(B,)`` bool: a state went to LAPACK's SVD.
        man_ok: ``(B,)`` bool ``man_res <= man_thr``; oc_full: ``rank_oc == c``; inv_ok:
            ``res_inv <= thr_inv``; f_full: ``rank_f == n``; fwd_ok: ``res_fwd <= thr_fwd``;
            breaking: ``(B, m)`` ``not fwd_ok`` at every contact (the results' flags, written
            at every stage from the fields above).
        finite: ``(1,)`` bool, written when ``KernelSettings.finite``: no NaN or inf in the
            float fields above (in field order), V_tilde and theta_dot.
        J_gc: ``(B, m, 5, 5)`` each contact's J_gc (eq. 1) in its first ``dim`` columns,
            zeros after (every entry written from stage 1 on; stage 0 leaves it).
    """

    J_oc: F
    J_f: F
    G: F
    J_h: F
    sig_f: F
    rank_f: I64
    man_res: F
    man_thr: F
    rank_oc: I64
    smin_oc: F
    tol_oc: F
    feasB: B8
    th_inv: F
    res_inv: F
    thr_inv: F
    Vt_fwd: F
    res_fwd: F
    thr_fwd: F
    per_fwd: F
    used_svd: B8
    man_ok: B8
    oc_full: B8
    inv_ok: B8
    f_full: B8
    fwd_ok: B8
    breaking: B8
    finite: B8
    J_gc: F

