"""dexkin's reference path per configuration, a baseline of the benchmark (and Pinocchio's).

:func:`straightforward_pipeline` is eqs. (10)–(23) for one state through dexkin's reference
objects: a loop over the contacts building J_oc, J_f, G and J_h block by block from each
contact's link pose and body Jacobian and the pair's geometry (``ContactPair.geometry``,
``contact_jacobian``, ``ContactModel.jacobian``), then ``scipy.linalg.svd`` for the tests of
section 4 and ``scipy.linalg.pinv``-style solves.  ``dexkin bench`` reports it as "dexkin's
reference path" (the honest NumPy baselines, with no dexkin object per configuration, are
:mod:`dexkin.app.numpy_baselines`).  Its kinematics come from a callable, so the same code
measures

* dexkin's SerialChain forward kinematics and Jacobians (:func:`dexkin_link_kinematics`);
* (b) Pinocchio's (:class:`PinocchioKinematics`), when Pinocchio is installed.

Rank tolerances and feasibility thresholds are dexkin's (``RANK_RTOL``, ``FEASIBILITY_RTOL``),
so the results equal the fast path's (tests/fast/test_bench_sweep.py).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple, cast

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from dexkin._numerics import EPS, FEASIBILITY_RTOL, RANK_RTOL
from dexkin.contact.montana import contact_jacobian
from dexkin.exceptions import ArgumentError
from dexkin.fingers.urdf import UrdfFinger
from dexkin.grasp.contacts import SurfaceContact
from dexkin.grasp.grasp import Grasp
from dexkin.lie import se3

__all__ = ["BaselineResult", "PinocchioKinematics", "dexkin_link_kinematics",
           "pinocchio_available", "straightforward_pipeline"]

F = NDArray[np.float64]
#: ``(theta (n,)) -> [(g_palm_link (4, 4), J_pf (6, n_i)) per contact]``.
LinkKinematics = Callable[[F], list[tuple[F, F]]]


class BaselineResult(NamedTuple):
    """One state's pipeline: matrices, decisions, solves."""

    J_oc: F
    J_f: F
    G: F
    J_h: F
    manipulable: bool
    manip_residual: float
    rank_J_f: int
    determined: bool
    rank_J_oc: int
    sigma_min: float
    theta_dot: F
    V_tilde: F
    feasible_inverse: bool
    feasible_forward: bool


def dexkin_link_kinematics(grasp: Grasp) -> LinkKinematics:
    """Per-contact link poses and body Jacobians from dexkin's fingers, one state."""
    fins = [(grasp.finger(c.finger), grasp.columns(c.finger), c.link) for c in grasp.contacts]

    def kin(theta: F) -> list[tuple[F, F]]:
        return [f.pose_and_jacobian(theta[cols], link) for f, cols, link in fins]

    return kin


def pinocchio_available() -> bool:
    """True when ``import pinocchio`` works."""
    try:
        import pinocchio  # noqa: F401
    except ImportError:
        return False
    return True


class PinocchioKinematics:
    """Per-contact link poses and body Jacobians from Pinocchio (URDF fingers of one model).

    Uses :mod:`dexkin.physics.pinocchio`'s conversions (frames, columns, the tip offset).

    Raises:
        ArgumentError: non-URDF fingers, or contacts on links other than tips.
        DexkinError: Pinocchio missing (from :mod:`dexkin.physics.pinocchio`).
    """

    def __init__(self, grasp: Grasp) -> None:
        from dexkin.physics.pinocchio import _PinHand

        fingers = list(grasp.fingers)
        if not all(isinstance(f, UrdfFinger) for f in fingers):
            raise ArgumentError("the Pinocchio baseline needs URDF fingers")
        if any(c.link is not None for c in grasp.contacts):
            raise ArgumentError("the Pinocchio baseline handles fingertip contacts (link None)")
        self._hand = _PinHand(fingers[0].model)  # type: ignore[attr-defined]
        self._fingers = cast(list[UrdfFinger], fingers)
        self._cols = [grasp.columns(f.name) for f in fingers]
        self._of = [grasp._index[c.finger] for c in grasp.contacts]

    def __call__(self, theta: F) -> list[tuple[F, F]]:
        """``[(g_palm_link, J_pf)]`` per contact at ``theta (n,)``."""
        h = self._hand
        h.update(h.configuration(self._fingers, [theta[c] for c in self._cols]))
        per = [h.link(f, None) for f in self._fingers]
        return [per[i] for i in self._of]


def straightforward_pipeline(grasp: Grasp, link_kinematics: LinkKinematics, theta: F, g_po: F,
                             eta: F, V_tilde: F, theta_dot: F) -> BaselineResult:
    """Eqs. (10)–(23) for one state, the straightforward way (module docstring)."""
    m, n, cdof = grasp.m, grasp.n, grasp.cdof
    links = link_kinematics(theta)
    J_oc = np.zeros((6 * m, 6 + cdof))
    J_f = np.zeros((6 * m, n))
    GT_rows, Jh_rows = [], []
    col = 6
    Ad_os = se3.adjoint(grasp.object_surface_pose)
    for k, c in enumerate(grasp.contacts):
        g_pl, J_pf = links[k]
        cols = grasp.columns(c.finger)
        g_lo = se3.inverse(g_pl) @ g_po
        pair = grasp.pair(k)
        e = eta[k]
        cg = pair.geometry(e)
        J_c = Ad_os @ contact_jacobian(pair, e)
        J_gc = c.model.jacobian(pair, e)
        Ad_lo = se3.adjoint(g_lo)
        d = c.model.dim
        J_oc[6 * k:6 * k + 6, :6] = Ad_lo
        J_oc[6 * k:6 * k + 6, col:col + d] = -Ad_lo @ J_c @ J_gc
        col += d
        J_f[6 * k:6 * k + 6, cols] = J_pf
        g_lc = cast(SurfaceContact, c).surface_pose @ cg.g_f_cf  # grasp.pair(k) needs surfaces
        H = c.model.constraint_matrix()
        GT_rows.append(H @ se3.adjoint(se3.inverse(g_lc) @ g_lo))
        row = np.zeros((H.shape[0], n))
        row[:, cols] = H @ se3.adjoint(se3.inverse(g_lc)) @ J_pf
        Jh_rows.append(row)
    G = np.concatenate(GT_rows, axis=0).T
    J_h = np.concatenate(Jh_rows, axis=0)
    # Section 4: SVD of J_f (eq. 15), U₂ᵀ J_oc; rank of J_oc; the solves (19), (23).
    U, s, Vt = scipy.linalg.svd(J_f, lapack_driver="gesdd")
    t = RANK_RTOL * max(s[0] if s.size else 0.0, 1.0)
    r = int(np.sum(s > t))
    U2 = U[:, r:]
    nA = float(scipy.linalg.norm(J_oc, 2))
    res = float(scipy.linalg.norm(U2.T @ J_oc, 2)) if U2.shape[1] else 0.0
    man = res <= RANK_RTOL * max(nA, 1.0)
    Uo, so, Vto = scipy.linalg.svd(J_oc, full_matrices=False, lapack_driver="gesdd")
    to = RANK_RTOL * max(so[0], 1.0)
    ro = int(np.sum(so > to))
    c_ = J_oc.shape[1]
    smin = float(so[c_ - 1]) if ro == c_ else 0.0
    b = J_oc @ V_tilde
    inv = np.where(s > t, 1.0 / np.where(s > t, s, 1.0), 0.0)
    th = Vt[:len(s)].T @ (inv * (U[:, :len(s)].T @ b))
    bf = J_f @ theta_dot
    invo = np.where(so > to, 1.0 / np.where(so > to, so, 1.0), 0.0)
    Vf = Vto.T @ (invo * (Uo.T @ bf))
    feas_inv = float(np.linalg.norm(b - J_f @ th)) <= FEASIBILITY_RTOL * max(
        nA * float(np.linalg.norm(V_tilde)), EPS)  # eq. (16)
    feas_fwd = float(np.linalg.norm(bf - J_oc @ Vf)) <= FEASIBILITY_RTOL * max(
        (s[0] if s.size else 0.0) * float(np.linalg.norm(theta_dot)), EPS)  # eq. (21)
    return BaselineResult(J_oc, J_f, G, J_h, bool(man), res, r, ro == c_, ro, smin, th, Vf,
                          feas_inv, feas_fwd)
