"""Instantaneous inverse and forward kinematics (sect. 4) for the three kinds of task.

All solvers work on the matrices of eq. (10), ``J_oc Ṽ_oc = J_f θ̇`` with
``Ṽ_oc = (V^b_po, η̇_gc1, …, η̇_gcm)``, and are batched over leading axes.

* **Dextrous manipulation** (:func:`solve_inverse` with both the object twist and the contact
  rates): feasible iff ``U₂ᵀ J_oc Ṽ_oc = 0`` (eq. 16); ``θ̇ = J_f⁺ J_oc Ṽ_oc`` (eq. 19),
  unique iff ``rank J_f = n`` (eq. 18), otherwise up to the internal motions N(J_f).
* **Object manipulation** (object twist only): the minimum-norm ``θ̇ = J_h⁺ Gᵀ V_po`` of
  eq. (12) — the solution section 3 of the paper warns about — and the contact rates that
  result from eq. (10).
* **Grasp adjustment** (contact rates only): the minimum-norm θ̇ for which some object twist
  satisfies eq. (10), and that twist.
* **Forward** (:func:`solve_forward`): feasible iff ``J_f θ̇ ∈ R(J_oc)`` (eq. 21) — a violation
  means the contact mode would change, and the contacts whose rows carry the residual are named;
  ``Ṽ_oc = J_oc⁺ J_f θ̇`` (eq. 23), unique iff J_oc has full column rank, otherwise the
  solution set is that particular solution plus N(J_oc).

Minimum norms may be weighted: ``weights`` (n,) > 0 minimises ``Σ w_j θ̇_j²``.
Feasibility: a residual counts as zero when ``≤ FEASIBILITY_RTOL · max(‖J_oc‖‖Ṽ_oc‖, ε)``
(forward: ``‖J_f‖‖θ̇‖``), ``FEASIBILITY_RTOL = 1e-8``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import EPS, FEASIBILITY_RTOL
from dexkin._validation import as_float_array, as_matrix, broadcast_batch, guard_numerics
from dexkin.analysis.kinematic import _pair
from dexkin.analysis.linalg import check_tolerance, default_tolerance
from dexkin.exceptions import DexkinError
from dexkin.grasp.grasp import GraspKinematics
from dexkin.lie import se3

__all__ = [
    "ForwardSolution",
    "InverseSolution",
    "MotionReport",
    "feasible_joint_projector",
    "feasible_object_projector",
    "motion_report",
    "pinv",
    "project_joint_velocity",
    "project_object_velocity",
    "solve_forward",
    "solve_inverse",
]

F = NDArray[np.float64]
B = NDArray[np.bool_]


@guard_numerics
def pinv(A: ArrayLike, tol: float | None = None) -> F:
    """Batched Moore–Penrose inverse ``(..., c, r)`` of ``A (..., r, c)``.

    Singular values up to dexkin's rank tolerance (analysis.linalg) are dropped.

    Raises:
        ShapeError: A not a matrix of finite real numbers, or tol not a number ≥ 0.
    """
    a = as_matrix(A, "A")
    tol = check_tolerance(tol)
    U, s, Vt = np.linalg.svd(a, full_matrices=False)
    t = default_tolerance(s) if tol is None else np.full(a.shape[:-2], float(tol))
    inv = np.where(s > t[..., None], 1.0 / np.where(s > t[..., None], s, 1.0), 0.0)
    return np.swapaxes(Vt, -1, -2) @ (inv[..., :, None] * np.swapaxes(U, -1, -2))


@guard_numerics
def feasible_object_projector(J_oc: ArrayLike, J_f: ArrayLike, tol: float | None = None) -> F:
    """Orthogonal projector ``(..., 6+CDOF, 6+CDOF)`` onto the feasible Ṽ_oc (eq. 16).

    The feasible Ṽ_oc are those with ``J_oc Ṽ_oc ∈ R(J_f)``: the null space of
    ``(I − J_f J_f⁺) J_oc``.  Unlike the SVD basis J_ocg of eq. (17), the projector is a smooth
    function of the state where the ranks are constant (its columns span the distribution of
    eq. 25), so it serves as input vector fields and as a chart-free input: the feasible
    velocity nearest a desired one (:func:`project_object_velocity`).
    """
    A, Bm = _pair(J_oc, J_f)
    C = A - Bm @ (pinv(Bm, tol) @ A)
    return np.eye(A.shape[-1]) - pinv(C, tol) @ C


@guard_numerics
def feasible_joint_projector(J_oc: ArrayLike, J_f: ArrayLike, tol: float | None = None) -> F:
    """Orthogonal projector ``(..., n, n)`` onto the feasible θ̇ (eq. 21): ``J_f θ̇ ∈ R(J_oc)``.

    The null space of ``(I − J_oc J_oc⁺) J_f``; the smooth counterpart of J_fgf (eq. 22), as
    :func:`feasible_object_projector` is of J_ocg.
    """
    A, Bm = _pair(J_oc, J_f)
    C = Bm - A @ (pinv(A, tol) @ Bm)
    return np.eye(Bm.shape[-1]) - pinv(C, tol) @ C


@guard_numerics
def project_joint_velocity(J_oc: ArrayLike, J_f: ArrayLike, theta_dot: ArrayLike,
                           tol: float | None = None) -> tuple[F, F]:
    """The feasible joint velocity nearest ``theta_dot`` and its Ṽ_oc (eqs. 21–23).

    ``θ̇ = P_θ θ̇_des`` (:func:`feasible_joint_projector`) and ``Ṽ_oc = J_oc⁺ J_f θ̇``: with
    ``θ̇_des`` as the input, eq. (26) becomes a drift-free system whose fields are smooth.

    Returns:
        ``(θ̇ (..., n), Ṽ_oc (..., 6 + CDOF))``.
    """
    A, Bm = _pair(J_oc, J_f)
    u = as_float_array(theta_dot, Bm.shape[-1:], "theta_dot")
    broadcast_batch((A, 2), (Bm, 2), (u, 1), names=("J_oc", "J_f", "theta_dot"))
    th = np.einsum("...ij,...j->...i", feasible_joint_projector(A, Bm, tol), u)
    Vt = np.einsum("...ij,...j->...i", pinv(A, tol), np.einsum("...ij,...j->...i", Bm, th))
    return th, Vt


@guard_numerics
def project_object_velocity(J_oc: ArrayLike, J_f: ArrayLike, V_tilde: ArrayLike,
                            tol: float | None = None) -> tuple[F, F]:
    """The feasible Ṽ_oc nearest ``V_tilde`` and its minimum-norm θ̇ (eqs. 16–19).

    Returns:
        ``(θ̇ (..., n), Ṽ_oc (..., 6 + CDOF))``.
    """
    A, Bm = _pair(J_oc, J_f)
    v = as_float_array(V_tilde, A.shape[-1:], "V_tilde")
    broadcast_batch((A, 2), (Bm, 2), (v, 1), names=("J_oc", "J_f", "V_tilde"))
    Vt = np.einsum("...ij,...j->...i", feasible_object_projector(A, Bm, tol), v)
    th = np.einsum("...ij,...j->...i", pinv(Bm, tol), np.einsum("...ij,...j->...i", A, Vt))
    return th, Vt


def _null_basis(A: F, tol: float | None) -> F | list[F]:
    from dexkin.analysis.linalg import null_space

    return null_space(A, tol)


def _weighted_min_norm(J: F, b: F, weights: F | None, tol: float | None) -> F:
    """Argmin ‖x‖_W over the least-squares solutions of J x = b."""
    if weights is None:
        return np.einsum("...ij,...j->...i", pinv(J, tol), b)
    s = 1.0 / np.sqrt(weights)
    y = np.einsum("...ij,...j->...i", pinv(J * s, tol), b)
    return s * y


def _weights(weights: ArrayLike | None, n: int) -> F | None:
    if weights is None:
        return None
    w = as_float_array(weights, (n,), "weights", batch=False)
    if np.any(w <= 0):
        raise DexkinError(f"weights must be positive; got {w.tolist()}")
    return w


def _norm2(A: F) -> F:
    if A.shape[-1] == 0 or A.shape[-2] == 0:
        return np.zeros(A.shape[:-2])
    return np.linalg.norm(A, ord=2, axis=(-2, -1))


class InverseSolution(NamedTuple):
    """Result of :func:`solve_inverse` (each field batched over the state's axes).

    Attributes:
        mode: ``"dextrous"``, ``"object"`` or ``"grasp_adjustment"``.
        theta_dot: ``(..., n)`` joint velocities (minimum-norm where not unique).
        V_tilde: ``(..., 6 + CDOF)`` Ṽ_oc: the one given, or completed by the mode.
        feasible: ``(...)`` bool: eq. (16) (dextrous), eq. (12) solvable (object), eq. (10)
            solvable for some object twist (grasp adjustment).
        residual: ``(...)`` the residual that decided it (‖U₂ᵀ J_oc Ṽ_oc‖ for dextrous).
        threshold: ``(...)`` below which the residual counts as zero.
        unique: ``(...)`` bool, rank J_f = n (eq. 18).
        internal_motions: basis ``(n, n − rank J_f)`` of N(J_f) (a list when batched).
        J_ocg: basis of the feasible Ṽ_oc (eq. 17) (a list when batched).
    """

    mode: str
    theta_dot: F
    V_tilde: F
    feasible: B
    residual: F
    threshold: F
    unique: B
    internal_motions: F | list[F]
    J_ocg: F | list[F]


@guard_numerics
def solve_inverse(kin: GraspKinematics, object_twist: ArrayLike | None = None,
                  contact_rates: ArrayLike | None = None, *, weights: ArrayLike | None = None,
                  tol: float | None = None, bases: bool = True) -> InverseSolution:
    """Inverse instantaneous kinematics: joint velocities for a desired motion.

    Args:
        kin: the grasp's matrices at its state.
        object_twist: ``(..., 6)`` V^b_po, the object's body twist (v, ω) in the object frame.
        contact_rates: ``(..., CDOF)`` η̇_gc of all contacts, concatenated in contact order.
        weights: ``(n,)`` positive weights of the joint-velocity norm.
        tol: absolute rank tolerance (default: analysis.linalg's).
        bases: also compute the bases (internal motions, J_ocg); False leaves them empty,
            which is much faster inside integrators.

    Raises:
        DexkinError: when neither input is given.
        MissingGeometryError: contact rates for point contacts (no η).
    """
    g = kin.grasp
    w = _weights(weights, g.n)
    tol = check_tolerance(tol)
    J_f = kin.J_f
    if object_twist is None and contact_rates is None:
        raise DexkinError("give the object twist, the contact rates, or both")
    if contact_rates is None:
        assert object_twist is not None
        return _object_manipulation(kin, as_float_array(object_twist, (6,), "object_twist"), w,
                                    tol, bases)
    J_oc = kin.J_oc
    rates = as_float_array(contact_rates, (g.cdof,), "contact_rates")
    if object_twist is None:
        return _grasp_adjustment(kin, J_oc, J_f, rates, w, tol, bases)
    V = as_float_array(object_twist, (6,), "object_twist")
    batch = np.broadcast_shapes(V.shape[:-1], rates.shape[:-1], J_f.shape[:-2])
    Vt = np.concatenate([np.broadcast_to(V, batch + (6,)),
                         np.broadcast_to(rates, batch + (g.cdof,))], axis=-1)
    b = np.einsum("...ij,...j->...i", J_oc, Vt)
    theta_dot = _weighted_min_norm(J_f, b, w, tol)
    res = np.linalg.norm(b - np.einsum("...ij,...j->...i", J_f, theta_dot), axis=-1)
    thr = FEASIBILITY_RTOL * np.maximum(_norm2(J_oc) * np.linalg.norm(Vt, axis=-1), EPS)
    return InverseSolution("dextrous", theta_dot, Vt, res <= thr, res, thr,
                           *_uniqueness(J_oc, J_f, tol, bases))


def _uniqueness(J_oc: F, J_f: F, tol: float | None,
                want_bases: bool = True) -> tuple[B, F | list[F], F | list[F]]:
    from dexkin.analysis.kinematic import generalized_bases
    from dexkin.analysis.linalg import svd_rank

    unique = svd_rank(J_f, tol).rank == J_f.shape[-1]
    if not want_bases:
        return unique, np.zeros((J_f.shape[-1], 0)), np.zeros((J_oc.shape[-1], 0))
    bases = generalized_bases(J_oc, J_f, tol)
    if isinstance(bases, list):
        return unique, [b.internal for b in bases], [b.J_ocg for b in bases]
    return unique, bases.internal, bases.J_ocg


def _object_manipulation(kin: GraspKinematics, V: F, w: F | None,
                         tol: float | None, want_bases: bool = True) -> InverseSolution:
    from dexkin.analysis.linalg import null_space, svd_rank

    G, J_h, J_f = kin.G, kin.J_h, kin.J_f
    b = np.einsum("...ji,...j->...i", G, V)  # Gᵀ V
    theta_dot = _weighted_min_norm(J_h, b, w, tol)
    res = np.linalg.norm(b - np.einsum("...ij,...j->...i", J_h, theta_dot), axis=-1)
    thr = FEASIBILITY_RTOL * np.maximum(_norm2(G) * np.linalg.norm(V, axis=-1), EPS)
    unique = svd_rank(J_h, tol).rank == J_h.shape[-1]
    internal = null_space(J_h, tol) if want_bases else np.zeros((J_h.shape[-1], 0))
    if all(c.has_surface for c in kin.grasp.contacts):
        J_oc = kin.J_oc
        # The contact rates that result: J_oc[:, 6:] η̇_gc = J_f θ̇ − J_oc[:, :6] V.
        rhs = (np.einsum("...ij,...j->...i", J_f, theta_dot)
               - np.einsum("...ij,...j->...i", J_oc[..., :6], V))
        rates = np.einsum("...ij,...j->...i", pinv(J_oc[..., 6:], tol), rhs)
        batch = rates.shape[:-1]
        Vt = np.concatenate([np.broadcast_to(V, batch + (6,)), rates], axis=-1)
        J_ocg = _uniqueness(J_oc, J_f, tol, want_bases)[2]
    else:
        batch = theta_dot.shape[:-1]
        Vt = np.concatenate([np.broadcast_to(V, batch + (6,)),
                             np.full(batch + (kin.grasp.cdof,), 0.0)], axis=-1)
        J_ocg = np.zeros((6 + kin.grasp.cdof, 0))
    return InverseSolution("object", theta_dot, Vt, res <= thr, res, thr, unique, internal, J_ocg)


def _grasp_adjustment(kin: GraspKinematics, J_oc: F, J_f: F, rates: F, w: F | None,
                      tol: float | None, want_bases: bool = True) -> InverseSolution:
    A_obj, A_c = J_oc[..., :6], J_oc[..., 6:]
    c = np.einsum("...ij,...j->...i", A_c, rates)
    # Eliminate the (free) object twist: P projects onto R(A_obj)^⊥.
    P = np.eye(A_obj.shape[-2]) - A_obj @ pinv(A_obj, tol)
    theta_dot = _weighted_min_norm(P @ J_f, np.einsum("...ij,...j->...i", P, c), w, tol)
    V = np.einsum("...ij,...j->...i", pinv(A_obj, tol),
                  np.einsum("...ij,...j->...i", J_f, theta_dot) - c)
    batch = theta_dot.shape[:-1]
    Vt = np.concatenate([V, np.broadcast_to(rates, batch + rates.shape[-1:])], axis=-1)
    res = np.linalg.norm(np.einsum("...ij,...j->...i", J_oc, Vt)
                         - np.einsum("...ij,...j->...i", J_f, theta_dot), axis=-1)
    thr = FEASIBILITY_RTOL * np.maximum(_norm2(J_oc) * np.linalg.norm(rates, axis=-1), EPS)
    return InverseSolution("grasp_adjustment", theta_dot, Vt, res <= thr, res, thr,
                           *_uniqueness(J_oc, J_f, tol, want_bases))


class ForwardSolution(NamedTuple):
    """Result of :func:`solve_forward`.

    Attributes:
        V_tilde: ``(..., 6 + CDOF)`` the particular (minimum-norm) Ṽ_oc of eq. (23).
        feasible: ``(...)`` bool, eq. (21).
        residual: ``(...)`` ‖J_f θ̇ − J_oc Ṽ_oc‖, the part of J_f θ̇ outside R(J_oc).
        threshold: ``(...)``.
        contact_residuals: ``(..., m)`` that residual split into the contacts' row blocks (of
            the least-squares fit, which spreads it over the contacts).
        violated: ``(..., m)`` bool: the contacts in the smallest sets whose removal makes θ̇
            feasible — the contacts whose mode would change.  With two contacts on a free
            object both are named when removing either helps: kinematics alone cannot say
            which one gives way.
        unique: ``(...)`` bool, J_oc has full column rank.
        null_basis: basis of N(J_oc) (``(6 + CDOF, k)``; a list when batched): all solutions are
            ``V_tilde + null_basis @ c``.
    """

    V_tilde: F
    feasible: B
    residual: F
    threshold: F
    contact_residuals: F
    violated: B
    unique: B
    null_basis: F | list[F]


def _breaking_contacts(J_oc: F, b: F, m: int, thr: F, feasible: B, tol: float | None) -> B:
    """Union of the smallest sets of contacts whose removal makes J_oc Ṽ = J_f θ̇ solvable."""
    from itertools import combinations

    batch = b.shape[:-1]
    out = np.zeros(batch + (m,), dtype=bool)
    todo = ~feasible
    if not np.any(todo) or m > _MAX_ENUMERATED_CONTACTS:
        return out
    for size in range(1, m):
        found = np.zeros(batch, dtype=bool)
        for drop in combinations(range(m), size):
            keep_rows = np.array([6 * k + i for k in range(m) if k not in drop for i in range(6)])
            A = J_oc[..., keep_rows, :]
            rhs = b[..., keep_rows]
            x = np.einsum("...ij,...j->...i", pinv(A, tol), rhs)
            ok = todo & (np.linalg.norm(rhs - np.einsum("...ij,...j->...i", A, x), axis=-1) <= thr)
            for k in drop:
                out[..., k] |= ok
            found |= ok
        todo = todo & ~found
        if not np.any(todo):
            break
    out[todo] = True  # nothing short of dropping every contact helps
    return out


#: Forward kinematics names the breaking contacts by enumerating subsets up to this many contacts.
_MAX_ENUMERATED_CONTACTS = 10


@guard_numerics
def solve_forward(kin: GraspKinematics, joint_velocities: ArrayLike, *,
                  tol: float | None = None, breaking: bool = True,
                  bases: bool = True) -> ForwardSolution:
    """Forward instantaneous kinematics: the object and contact motion caused by θ̇ (eq. 21–23).

    Args:
        kin: the grasp's matrices at its state.
        joint_velocities: ``(..., n)`` θ̇ in finger order (a free fingertip's body twist included).
        tol: absolute rank tolerance.
        breaking: name the contacts whose mode would break (enumerates contact subsets).
        bases: compute the null basis of J_oc (False: empty, faster).
    """
    from dexkin.analysis.linalg import svd_rank

    g = kin.grasp
    tol = check_tolerance(tol)
    J_oc, J_f = kin.J_oc, kin.J_f
    th = as_float_array(joint_velocities, (g.n,), "joint_velocities")
    b = np.einsum("...ij,...j->...i", J_f, th)
    Vt = np.einsum("...ij,...j->...i", pinv(J_oc, tol), b)
    r = b - np.einsum("...ij,...j->...i", J_oc, Vt)
    res = np.linalg.norm(r, axis=-1)
    thr = FEASIBILITY_RTOL * np.maximum(_norm2(J_f) * np.linalg.norm(th, axis=-1), EPS)
    per = np.linalg.norm(r.reshape(r.shape[:-1] + (g.m, 6)), axis=-1)
    feasible = res <= thr
    violated = (_breaking_contacts(J_oc, b, g.m, thr, feasible, tol) if breaking
                else np.broadcast_to(~feasible[..., None], feasible.shape + (g.m,)).copy())
    unique = svd_rank(J_oc, tol).rank == J_oc.shape[-1]
    return ForwardSolution(Vt, feasible, res, thr, per, violated, unique,
                           _null_basis(J_oc, tol) if bases else np.zeros((J_oc.shape[-1], 0)))


class MotionReport(NamedTuple):
    """A motion of the grasp in the paper's terms and the user's.

    Attributes:
        theta_dot: ``(..., n)``.
        finger_theta_dot: ``{finger name: (..., n_i)}``.
        object_twist_body: ``(..., 6)`` V^b_po (the paper's V_po), object frame.
        object_twist_palm: ``(..., 6)`` the same twist in the palm frame, Ad_{g_po} V^b_po
            (the spatial velocity: v is the velocity of the palm point at the origin).
        contact_rates: ``(..., m, 5)`` η̇ = J_gc η̇_gc per contact (α̇_o, α̇_f, ψ̇); zero rows
            for point contacts.
        contact_velocity: ``(..., m, 6)`` V_c = V_of^{c_f} per contact (zero for point contacts).
        contact_point_velocity: ``(..., m, 3)`` velocity in palm coordinates of the contact point
            as it moves over the object's surface (the object's own motion plus the rolling).
    """

    theta_dot: F
    finger_theta_dot: dict[str, F]
    object_twist_body: F
    object_twist_palm: F
    contact_rates: F
    contact_velocity: F
    contact_point_velocity: F


@guard_numerics
def motion_report(kin: GraspKinematics, theta_dot: ArrayLike, V_tilde: ArrayLike) -> MotionReport:
    """Express a motion (θ̇, Ṽ_oc) in every form a user may want (see :class:`MotionReport`)."""
    from dexkin.contact.montana import relative_velocity

    g = kin.grasp
    th = as_float_array(theta_dot, (g.n,), "theta_dot")
    Vt = as_float_array(V_tilde, (6 + g.cdof,), "V_tilde")
    batch = np.broadcast_shapes(th.shape[:-1], Vt.shape[:-1], kin.state.batch_shape)
    th = np.broadcast_to(th, batch + th.shape[-1:])
    Vt = np.broadcast_to(Vt, batch + Vt.shape[-1:])
    V_b = Vt[..., :6]
    g_po = np.broadcast_to(kin.state.object_pose, batch + (4, 4))
    V_palm = np.einsum("...ij,...j->...i", se3.adjoint(g_po), V_b)
    rates = np.zeros(batch + (g.m, 5))
    V_c = np.zeros(batch + (g.m, 6))
    pdot = np.zeros(batch + (g.m, 3))
    col = 6
    for k, c in enumerate(g.contacts):
        p = kin.contact_points[..., k, :]
        # The object's material point at the contact moves with V^s = Ad_{g_po} V^b.
        v_mat = V_palm[..., :3] + np.cross(V_palm[..., 3:], p)
        if c.has_surface:
            d = c.model.dim
            eta_dot = np.einsum("...ij,...j->...i", kin.J_gc(k), Vt[..., col:col + d])
            col += d
            rates[..., k, :] = eta_dot
            V_c[..., k, :] = relative_velocity(g.pair(k), kin.state.eta[..., k, :], eta_dot)
            # Plus the motion of the contact over the object's surface: R_{p S_o} [c_u c_v] α̇_o.
            der = g.pair(k).object_surface.derivatives(kin.state.eta[..., k, 0:2])
            dc = der.c_u * eta_dot[..., 0:1] + der.c_v * eta_dot[..., 1:2]
            R_pS = (g_po @ g.object_surface_pose)[..., :3, :3]
            pdot[..., k, :] = v_mat + np.einsum("...ij,...j->...i", R_pS, dc)
        else:
            pdot[..., k, :] = v_mat
    fingers = {f.name: np.array(th[..., g.columns(f.name)]) for f in g.fingers}
    return MotionReport(np.array(th), fingers, np.array(V_b), V_palm, rates, V_c, pdot)

