"""One gait step (Han & Trinkle, ICRA 1998): lift a finger, move it, place it at a new contact.

From a grasp state, finger F (one surface contact, a spherical fingertip) makes a step to a
target point of the object's surface, given by its chart coordinates α* on the chart F's contact
is on (``grasp.pair(k).object_surface``: the contact's ``object_chart``, else the object
surface; one rule for analytic surfaces and meshes, whose contacts are on charts anchored at
their points, docs/meshes.md):

1. **Holding set.**  The other contacts alone must be force closure, with margin > 0
   (:func:`holding_margin`: :func:`~dexkin.stability.force_closure`, the LP margin with the
   contacts' friction, of the grasp without F's contact).  The object and the other fingers
   stay where they are, exactly (their arrays are copied, never recomputed), so the holding
   set, and its margin, is the same at every sample of the step.
2. **Lift.**  F's fingertip centre (the fingertip sphere's centre, a point fixed in its link)
   moves along the object's outward normal n₀ at the old contact by the clearance h:
   ``p(s) = p₀ + s h n₀``.
3. **Move.**  A joint path of F alone from the end of the lift to the pre-place configuration,
   whose fingertip centre is at ``p* + (r + h) n*`` (p*, n* the target point and the outward
   normal there, r the fingertip radius): the straight joint-space path, or, if that comes
   closer to the object or another finger than ``min_clearance``, the path through a via
   point farther from the object.  Clearances are those of :mod:`dexkin.planning.collision`
   (the hand's capsules; a sphere object in closed form, a mesh object by coal's distance to
   its convex hull, exact for a convex body such as the shipped rounded box).  The pre-place
   configuration is an inverse-kinematics solution from several starts: the one nearest the
   lift's end, or (``GaitOptions.prefer="centred"``) the one farthest from the joint limits
   (largest :func:`joint_slack`); if its approach fails, the next is tried.
4. **Place.**  The fingertip centre approaches along −n*: ``p(s) = p* + (r + (1 − s) h) n*``;
   at s = 1 the fingertip touches the object at p*.  The new contact's η is located by
   :meth:`Grasp.state <dexkin.grasp.Grasp.state>`, which checks the closure residual (5)
   against ``closure_tol``.

Lift and place are tracked by differential inverse kinematics of F alone, position only
(:func:`_reach_point`: damped least squares on the fingertip centre, warm-started at the
previous sample, every iterate clamped into the joint limits); every sample's joint angles are
checked against the limits.  Sample times follow ``s = (1 − cos πτ)/2`` in each phase, so the
fingertip starts and stops at rest.

Every refusal is a :class:`~dexkin.exceptions.PlanningError` stating the offending number.

Size: the step's four parts (holding set, lift, move, place), their checks and the IK of the
pre-place point read as one sequence; split, each would need the others' private state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal, NamedTuple, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import (
    CLOSURE_TOL,
    IK_INITIAL_DAMPING,
    IK_MAX_DAMPING,
    IK_MIN_DAMPING,
    IK_STALL_RTOL,
)
from dexkin._validation import as_float, as_float_array, as_int
from dexkin.exceptions import ArgumentError, ClosureError, PlanningError
from dexkin.fingers import Finger
from dexkin.grasp.contacts import SurfaceContact
from dexkin.grasp.grasp import Grasp, GraspState
from dexkin.lie import se3, so3
from dexkin.planning.phases import Phase, PhasedPlan, PhaseKind, PhaseSamples
from dexkin.stability.closure import ConeKind, ForceClosureResult, force_closure
from dexkin.stability.friction import FrictionSpec, friction_models
from dexkin.surfaces import Sphere

__all__ = ["GaitOptions", "GaitReport", "GaitStep", "gait_step", "holding_margin", "joint_slack"]

F = NDArray[np.float64]

#: Largest IK residual (length units) accepted at a tracked sample: far below the closure
#: tolerance times a hand's length scale, far above the IK's own convergence (IK_TOL).
GAIT_IK_TOL: float = 1e-9


@dataclass(frozen=True)
class GaitOptions:
    """Options of :func:`gait_step`.

    Attributes:
        clearance: h, how far the fingertip retreats from the object (length units); None:
            half the fingertip radius.
        lift_samples / move_samples / place_samples: samples per phase (≥ 2, endpoints
            included).
        phase_duration: duration of each of the three phases.
        min_clearance: the move's signed distances (F to the object and to the other fingers)
            must exceed this at every sample.
        check_refine: the move's clearances are checked on this many times as many samples
            as are kept (the path between kept samples).
        friction, n_edges, cone: the holding set's force closure
            (:func:`~dexkin.stability.force_closure`).
        ik_tol: largest accepted IK residual of a tracked sample (GAIT_IK_TOL).
        ik_maxiter: iteration cap per tracked sample.
        closure_tol: closure tolerance of the placed contact (CLOSURE_TOL).
        prefer: which converged pre-place IK solution is tried first: ``"nearest"`` the one
            nearest (Euclidean, joint space) to the lift's end, ``"centred"`` the one with the
            largest smallest relative joint slack (:func:`joint_slack`), so that a finger
            lifted off a joint limit is not placed on it again (ties: the nearer first).
    """

    clearance: float | None = None
    lift_samples: int = 9
    move_samples: int = 33
    place_samples: int = 9
    phase_duration: float = 1.0
    min_clearance: float = 0.0
    check_refine: int = 4
    friction: FrictionSpec = None
    n_edges: int = 8
    cone: ConeKind = "linearized"
    ik_tol: float = GAIT_IK_TOL
    ik_maxiter: int = 500
    closure_tol: float = CLOSURE_TOL
    prefer: Literal["nearest", "centred"] = "nearest"

    def __post_init__(self) -> None:
        if self.prefer not in ("nearest", "centred"):
            raise ArgumentError(f"prefer must be 'nearest' or 'centred'; got {self.prefer!r}")
        if self.clearance is not None:
            object.__setattr__(self, "clearance",
                               as_float(self.clearance, "clearance", positive=True))
        for name in ("lift_samples", "move_samples", "place_samples"):
            object.__setattr__(self, name, as_int(getattr(self, name), name, minimum=2,
                                                  maximum=100_000))
        object.__setattr__(self, "phase_duration",
                           as_float(self.phase_duration, "phase_duration", positive=True))
        object.__setattr__(self, "min_clearance", as_float(self.min_clearance, "min_clearance"))
        object.__setattr__(self, "check_refine", as_int(self.check_refine, "check_refine",
                                                        minimum=1, maximum=1000))
        object.__setattr__(self, "ik_tol", as_float(self.ik_tol, "ik_tol", positive=True))
        object.__setattr__(self, "ik_maxiter", as_int(self.ik_maxiter, "ik_maxiter", minimum=1,
                                                      maximum=1_000_000))
        object.__setattr__(self, "closure_tol",
                           as_float(self.closure_tol, "closure_tol", positive=True))


@dataclass(frozen=True)
class GaitReport:
    """What a gait step checked (see :func:`gait_step`).

    Attributes:
        finger: the finger stepped.
        contact: its contact's index.
        holding_contacts: the contacts holding the object during the step.
        holding_margin: their force-closure margin (the same at every sample: nothing of theirs
            moves), > 0.
        clearance: h.
        min_clearance: smallest signed distance of F to the object and to the other fingers
            over the move phase.
        min_clearance_lift_place: the same over the lift and place samples between the
            contact instants (the fingertip is h s from the object there).
        ik_residual: largest IK residual of a tracked sample (lift, pre-place, place).
        closure_residual: the closure residual (5) of the placed contact.
        placement_error: distance of the placed contact point from the target (palm).
        path: ``"direct"`` or ``"via"`` (the move's joint path).
    """

    finger: str
    contact: int
    holding_contacts: tuple[int, ...]
    holding_margin: float
    clearance: float
    min_clearance: float
    min_clearance_lift_place: float
    ik_residual: float
    closure_residual: float
    placement_error: float
    path: str

    def as_dict(self) -> dict[str, Any]:
        """JSON-able."""
        return dict(self.__dict__) | {"holding_contacts": list(self.holding_contacts)}


@dataclass(frozen=True, eq=False)
class GaitStep:
    """The result of :func:`gait_step`.

    Attributes:
        plan: the lift, move and place phases with their samples.
        state: the grasp state after the step (F's new contact located).
        report: the checks.
    """

    plan: PhasedPlan
    state: GraspState
    report: GaitReport


def _finger_contact(grasp: Grasp, finger: str) -> tuple[int, SurfaceContact, Finger]:
    fin = grasp.finger(finger)
    ks = [k for k, c in enumerate(grasp.contacts) if c.finger == finger]
    if len(ks) != 1:
        raise PlanningError(f"a gait step moves a finger with one contact; finger {finger!r} "
                            f"has {len(ks)}")
    c = grasp.contacts[ks[0]]
    if not isinstance(c, SurfaceContact) or not isinstance(c.surface, Sphere):
        kind = type(c.surface).__name__ if isinstance(c, SurfaceContact) else type(c).__name__
        raise PlanningError(f"a gait step needs a spherical fingertip; finger {finger!r}'s "
                            f"contact is of type {kind}")
    if fin.config_is_pose:
        raise PlanningError(f"finger {finger!r} is a free fingertip; a gait step moves a chain")
    return ks[0], c, fin


def holding_margin(grasp: Grasp, state: GraspState, finger: str, *,
                   friction: FrictionSpec = None, n_edges: int = 8,
                   cone: ConeKind = "linearized") -> ForceClosureResult:
    """Force closure of the grasp's contacts without finger ``finger``'s (its holding set).

    The sub-grasp of the same fingers (``finger`` keeps no contact) and the other contacts, at
    the same state, given to :func:`~dexkin.stability.force_closure`.

    Args:
        grasp: the grasp.
        state: its (unbatched or batched) state.
        finger: the finger to lift.
        friction: friction per contact of the whole grasp (see
            :func:`~dexkin.stability.friction_models`); default each contact's own.
        n_edges: edges of the linearized cones (:func:`~dexkin.stability.force_closure`).
        cone: ``"linearized"`` or ``"exact"`` (:func:`~dexkin.stability.force_closure`).

    Raises:
        PlanningError: no contact would be left.
    """
    grasp.finger(finger)
    keep = [k for k, c in enumerate(grasp.contacts) if c.finger != finger]
    if not keep:
        raise PlanningError(f"finger {finger!r} holds every contact; none would be left")
    models = friction_models(grasp.contacts, friction)
    sub = Grasp(grasp.fingers, [grasp.contacts[k] for k in keep], grasp.object_surface,
                grasp.object_surface_pose)
    sub_state = GraspState(state.object_pose, state.finger_configs, state.eta[..., keep, :])
    return force_closure(sub.kinematics(sub_state), [models[k] for k in keep],
                         n_edges=n_edges, cone=cone)


def joint_slack(finger: Finger, theta: ArrayLike) -> F:
    """``(...)`` the smallest relative joint slack of ``theta (..., n)``.

    ``min_j min(θ_j − lo_j, hi_j − θ_j) / (hi_j − lo_j)``: 0.5 at the middle of every range,
    0 on a limit, negative outside.
    """
    lim = finger.joint_limits
    th = np.asarray(theta, dtype=np.float64)
    rng = np.maximum(lim[:, 1] - lim[:, 0], np.finfo(float).tiny)
    return np.asarray(np.min(np.minimum(th - lim[:, 0], lim[:, 1] - th) / rng, axis=-1))


def _point_jacobian(finger: Finger, link: int | None, q_link: F, theta: F,
                    g_palm_link: F | None = None) -> F:
    """``(3, n)`` ``J_q = R_pl (J_v − q^ J_ω)``: ṗ of the link-fixed point q (palm axes).

    From the body Jacobian ``(J_v; J_ω)``: the point's velocity is ``R_pl (v_b + ω_b × q)``.
    """
    g = finger.forward_kinematics(theta, link) if g_palm_link is None else g_palm_link
    J = finger.body_jacobian(theta, link)
    return np.asarray(g[:3, :3] @ (J[:3] - so3.hat(q_link) @ J[3:]))


def _reach_point(finger: Finger, link: int | None, q_link: F, theta0: F, target: F, *,
                 tol: float, maxiter: int) -> tuple[F, float]:
    """θ placing the link-fixed point ``q_link (3,)`` at ``target (3,)`` (palm), from θ₀.

    Levenberg–Marquardt on ``e = target − (R_pl q + p_pl)`` with the point's Jacobian
    ``J_q = R_pl (J_v − q^ J_ω)`` (body Jacobian (J_v; J_ω)), damping relative to the mean
    diagonal of ``J_qᵀ J_q`` and the stopping rules (tol, damping cap, stall) as in
    :mod:`dexkin.fingers.ik`; iterates clamped into the limits.

    Returns:
        ``(θ (n,), ‖e‖)``.
    """
    lim = finger.joint_limits
    th = np.clip(theta0, lim[:, 0], lim[:, 1])

    def error(th: F) -> tuple[F, F]:
        g = finger.forward_kinematics(th, link)
        return target - (g[:3, :3] @ q_link + g[:3, 3]), g

    e, g = error(th)
    lam, it, stalled = IK_INITIAL_DAMPING, 0, False
    while (float(np.linalg.norm(e)) > tol and it < maxiter and lam < IK_MAX_DAMPING
           and not stalled):
        it += 1
        Jq = _point_jacobian(finger, link, q_link, th, g)
        A = Jq.T @ Jq
        s = max(float(np.trace(A)) / A.shape[0], np.finfo(float).tiny)
        step = np.linalg.solve(A + lam * s * np.eye(A.shape[0]), Jq.T @ e)
        tn = np.clip(th + step, lim[:, 0], lim[:, 1])
        en, gn = error(tn)
        if np.linalg.norm(en) < np.linalg.norm(e):
            stalled = np.linalg.norm(e) - np.linalg.norm(en) < IK_STALL_RTOL * np.linalg.norm(e)
            th, e, g, lam = tn, en, gn, max(lam / 3, IK_MIN_DAMPING)
        else:
            lam *= 4
    return th, float(np.linalg.norm(e))


def _profile(S: int) -> F:
    """``s = (1 − cos πτ)/2`` at S equally spaced τ in [0, 1] (endpoints exact)."""
    s = 0.5 * (1.0 - np.cos(np.pi * np.linspace(0.0, 1.0, S)))
    s[0], s[-1] = 0.0, 1.0
    return s


def _track(fin: Finger, link: int | None, q: F, theta0: F, points: F, opts: GaitOptions,
           what: str) -> tuple[F, float]:
    """Joint angles ``(S, n)`` tracking ``points (S, 3)``; refuses above ``ik_tol``."""
    out, worst, th = [], 0.0, theta0
    for i, p in enumerate(points):
        th, res = _reach_point(fin, link, q, th, p, tol=0.01 * opts.ik_tol,
                               maxiter=opts.ik_maxiter)
        if res > opts.ik_tol:
            raise PlanningError(f"the {what} of finger {fin.name!r} is out of reach at sample "
                                f"{i}: IK residual {res:.3g} > {opts.ik_tol:g}")
        worst = max(worst, res)
        out.append(th)
    return np.array(out), worst


def _clearance_fn(grasp: Grasp) -> Any:
    """``clear(grasp, poses (S, 4, 4), configs) -> Clearance`` with the capsules built once."""
    from dexkin.planning import collision

    caps = collision.finger_capsules(grasp)
    return lambda g, pose, cfg: collision.clearance(g, pose, cfg, fingers=caps)


def _finger_distance(clear: Any, i: int) -> F:
    """``(S,)`` smallest signed distance of finger i to the object and to the other fingers."""
    obj = np.asarray(clear.object)[:, i]
    ff = np.delete(np.asarray(clear.fingers)[:, i, :], i, axis=-1)
    return np.minimum(obj, ff.min(axis=-1)) if ff.shape[-1] else obj


def gait_step(grasp: Grasp, state: GraspState, finger: str, target_alpha: ArrayLike, *,
              t_start: float = 0.0, options: GaitOptions | None = None) -> GaitStep:
    """One gait step of ``finger`` to the object's surface point at chart coordinates α*.

    Args:
        grasp: the grasp (each finger a chain; ``finger`` with one spherical-fingertip surface
            contact).
        state: its current, unbatched state.
        finger: the finger to step.
        target_alpha: ``(2,)`` α* on the chart contact k of ``finger`` is on,
            ``grasp.pair(k).object_surface``: for an analytic object its chart; for a mesh
            object (:class:`~dexkin.surfaces.mesh.MeshSurface`) the contact's anchored chart
            (``Grasp.with_charts``; ``build_scenario`` and
            :func:`~dexkin.contact.location.locate_anchored` put a contact on the chart anchored
            at its point), the height field ``c(u, v) = p0 + a (u t1 + v t2) + s(u, v) n0`` over
            the tangent plane at its anchor p0, ``|u|, |v| < 1``, a its half-width: α* = (u, v)
            is a point about ``a (u t1 + v t2)`` from the anchor, and the placed contact keeps
            that chart.  A target off the square is refused (ChartDomainError): to reach
            another part of a mesh, re-chart the contact first.
        t_start: the time the step starts (the end of the previous phase).
        options: :class:`GaitOptions`.

    Returns:
        :class:`GaitStep`: the phases lift, move, place with their samples, the state after
        the step, the report.

    Raises:
        PlanningError: the holding set is not force closure (its margin), a sample out of
            reach (the IK residual), a joint limit (the joint and its value), a move that
            comes too close (the clearance), a placed contact that does not close (the
            residual).
        ChartDomainError: α* outside its chart's domain (a mesh chart's square).
    """
    opts = GaitOptions() if options is None else options
    if state.batch_shape:
        raise PlanningError(f"a gait step starts from one state; got batch {state.batch_shape}")
    k, c, fin = _finger_contact(grasp, finger)
    i_f = grasp.fingers.index(fin)
    t0 = as_float(t_start, "t_start")
    alpha = as_float_array(target_alpha, (2,), "target_alpha")
    if alpha.shape != (2,):
        raise PlanningError(f"target_alpha must have shape (2,); got {alpha.shape}")

    # 1. the holding set
    fc = holding_margin(grasp, state, finger, friction=opts.friction, n_edges=opts.n_edges,
                        cone=opts.cone)
    margin = float(fc.margin)
    keep = tuple(j for j in range(grasp.m) if j != k)
    if not margin > 0:
        raise PlanningError(f"finger {finger!r} cannot be lifted: the other contacts {list(keep)} "
                            f"are not force closure by themselves (margin {margin:.3g} <= 0, "
                            f"rank G {int(fc.rank_G)})")

    # geometry: fingertip centre q (link frame), radius r, old and new contact
    surf = cast(Sphere, c.surface)
    q, r = np.array(c.surface_pose[:3, 3]), float(surf.radius)
    h = 0.5 * r if opts.clearance is None else float(opts.clearance)
    kin = grasp.kinematics(state)
    n0 = kin.contact_normals[k]
    theta0 = np.array(state.finger_configs[i_f])
    g0 = fin.forward_kinematics(theta0, c.link)
    p0 = g0[:3, :3] @ q + g0[:3, 3]
    # α* is on the chart contact k's α_o is on (its object_chart, e.g. a mesh chart anchored
    # at the old contact, else the object surface): one rule for every surface
    geo = grasp.pair(k).object_surface.geometry(alpha, "target_alpha")
    g_target = state.object_pose @ grasp.object_surface_pose @ se3.from_rotation_translation(
        geo.frame, geo.point)
    p_star, n_star = g_target[:3, 3], g_target[:3, 2]

    # 2. lift, 3. pre-place, 4. place
    s_l = _profile(opts.lift_samples)
    if not bool(fin.within_limits(theta0)):
        raise PlanningError(f"finger {finger!r} starts outside its joint limits: "
                            f"{np.round(theta0, 6).tolist()}")
    th_lift, res_l = _track(fin, c.link, q, theta0, p0 + s_l[:, None] * h * n0, opts, "lift")
    th_lift[0] = theta0  # continuity with the previous phase, exactly
    clear = _clearance_fn(grasp)
    d_lift = _distances(grasp, state, i_f, th_lift[1:], clear)
    pres = _pre_place(fin, c.link, q, (th_lift[-1], theta0), p_star + (r + h) * n_star, opts)
    if not pres.solutions:
        raise PlanningError(f"the target of finger {finger!r} is out of reach: IK residual of "
                            f"the pre-place point {pres.best:.3g} > {opts.ik_tol:g} (from "
                            f"{pres.starts} starts)")
    errors: list[PlanningError] = []
    for th_pre, res_pre in pres.solutions:  # noqa: B007 (prefer's first; res_pre kept)
        try:
            th_place, th_move, path, d_move, d_lp, res_p = _approach(
                grasp, state, i_f, c, q, r, h, th_lift[-1], th_pre, p_star, n_star, opts,
                clear, d_lift)
            break
        except PlanningError as exc:
            errors.append(exc)
    else:
        raise errors[0]  # that of the preferred pre-place configuration

    for name, th in (("lift", th_lift), ("move", th_move), ("place", th_place)):
        ok = fin.within_limits(th)
        if not np.all(ok):
            j = int(np.argmin(ok))
            lim = fin.joint_limits
            bad = int(np.argmax((th[j] < lim[:, 0]) | (th[j] > lim[:, 1])))
            raise PlanningError(f"the {name} of finger {finger!r} leaves joint {bad}'s limits at "
                                f"sample {j}: {th[j, bad]:.6g} not in [{lim[bad, 0]:g}, "
                                f"{lim[bad, 1]:g}]")

    # the new contact
    configs = list(state.finger_configs)
    configs[i_f] = th_place[-1]
    eta = np.array(state.eta)
    eta[k] = np.nan
    try:
        new_state = grasp.state(state.object_pose, configs, eta,
                                closure_tol=opts.closure_tol)
    except ClosureError as exc:
        raise PlanningError(f"the placed contact of finger {finger!r} does not close: "
                            f"{exc}") from None
    closure = float(grasp.closure_residual(new_state)[k])
    placed = grasp.kinematics(new_state).contact_points[k]

    plan = _phased(grasp, state, new_state, i_f, k, t0, opts, th_lift, th_move, th_place)
    report = GaitReport(finger, k, keep, margin, h, float(d_move.min()), float(d_lp.min()),
                        max(res_l, res_pre, res_p), closure,
                        float(np.linalg.norm(placed - p_star)), path)
    plan = PhasedPlan(plan.phases, plan.samples, plan.finger_names, plan.contact_finger,
                      {"gait": [report.as_dict()]})
    return GaitStep(plan, new_state, report)


class _PrePlace(NamedTuple):
    """Converged pre-place configurations (θ, residual), in the order ``prefer`` asks."""

    solutions: list[tuple[F, float]]
    best: float  # the smallest residual found
    starts: int  # the starts tried


def _pre_place(fin: Finger, link: int | None, q: F, near: tuple[F, F], target: F,
               opts: GaitOptions) -> _PrePlace:
    """IK of the pre-place point from several starts.

    The starts: the lift's end, the start θ, the middle of the joint ranges and four points
    around it; duplicate solutions (within 1e-6 rad) are dropped.  Ordered nearest to the
    lift's end first, or (``prefer="centred"``) largest :func:`joint_slack` first, ties nearest
    first.
    """
    lim = fin.joint_limits
    mid, half = lim.mean(axis=1), 0.5 * (lim[:, 1] - lim[:, 0])
    n = lim.shape[0]
    signs = [np.ones(n), -np.ones(n), (-1.0) ** np.arange(n), -((-1.0) ** np.arange(n))]
    starts = [near[0], near[1], mid] + [mid + 0.5 * sg * half for sg in signs]
    out: list[tuple[F, float]] = []
    best = math.inf
    for th0 in starts:
        th, res = _reach_point(fin, link, q, th0, target, tol=0.01 * opts.ik_tol,
                               maxiter=opts.ik_maxiter)
        best = min(best, res)
        if res <= opts.ik_tol and all(np.max(np.abs(th - t)) > 1e-6 for t, _ in out):
            out.append((th, res))
    out.sort(key=lambda item: float(np.linalg.norm(item[0] - near[0])))
    if opts.prefer == "centred":  # a stable sort: ties keep the nearest first
        out.sort(key=lambda item: -float(joint_slack(fin, item[0])))
    return _PrePlace(out, best, len(starts))


def _approach(grasp: Grasp, state: GraspState, i_f: int, c: SurfaceContact, q: F, r: float,
              h: float, th_lift_end: F, th_pre: F, p_star: F, n_star: F, opts: GaitOptions,
              clear: Any, d_lift: F) -> tuple[F, F, str, F, F, float]:
    """The place (tracked) and the move (checked) to one pre-place configuration."""
    fin = grasp.fingers[i_f]
    s_p = _profile(opts.place_samples)
    th_place, res_p = _track(fin, c.link, q, th_pre, p_star + (r + (1 - s_p)[:, None] * h)
                             * n_star, opts, "place")
    th_place[0] = th_pre
    th_move, path, d_move = _move_path(grasp, state, i_f, th_lift_end, th_pre, opts, clear,
                                       c, q, h)
    d_lp = np.concatenate([d_lift, _distances(grasp, state, i_f, th_place[:-1], clear)])
    length = 1.0 if grasp.object_surface is None else grasp.object_surface.length_scale
    if d_lp.min() < -opts.closure_tol * length:
        raise PlanningError(f"finger {fin.name!r} penetrates the object or a finger during its "
                            f"lift or place: signed distance {d_lp.min():.3g}")
    return th_place, th_move, path, d_move, d_lp, res_p


def _distances(grasp: Grasp, state: GraspState, i_f: int, th: F, clear: Any) -> F:
    """``(S,)`` finger i_f's smallest signed distance at joint angles ``th (S, n_f)``."""
    S = th.shape[0]
    configs = tuple(th if j == i_f else np.broadcast_to(cfg, (S,) + cfg.shape)
                    for j, cfg in enumerate(state.finger_configs))
    pose = np.broadcast_to(state.object_pose, (S, 4, 4))
    return _finger_distance(clear(grasp, pose, configs), i_f)


def _move_path(grasp: Grasp, state: GraspState, i_f: int, th_a: F, th_b: F, opts: GaitOptions,
               clear: Any, c: SurfaceContact, q: F, h: float) -> tuple[F, str, F]:
    """The move's joint path ``(S, n_f)``: straight in joint space, else through a via point.

    Clearances are checked on ``check_refine`` times as many samples as are kept.
    """
    S, k = opts.move_samples, opts.check_refine
    fine = (S - 1) * k + 1

    def segment(a: F, b: F, n: int) -> F:
        out = a + _profile(n)[:, None] * (b - a)
        out[0], out[-1] = a, b  # the ends exactly
        return out

    direct = segment(th_a, th_b, fine)
    d = _distances(grasp, state, i_f, direct, clear)
    if d.min() > opts.min_clearance:
        return direct[::k], "direct", d
    # via point: the fingertip centre above the midpoint of the two ends, as far from the
    # object's origin as the farther end plus h
    fin = grasp.fingers[i_f]
    o = (state.object_pose @ grasp.object_surface_pose)[:3, 3]
    ends = []
    for th in (th_a, th_b):
        g = fin.forward_kinematics(th, c.link)
        ends.append(g[:3, :3] @ q + g[:3, 3])
    mid = 0.5 * (ends[0] + ends[1]) - o
    norm = float(np.linalg.norm(mid))
    radius = max(float(np.linalg.norm(e - o)) for e in ends) + h
    if norm > 0:
        # a waypoint only: the best effort of a short solve will do (the path is checked)
        th_v, _ = _reach_point(fin, c.link, q, th_a, o + radius * mid / norm,
                               tol=0.01 * opts.ik_tol, maxiter=min(100, opts.ik_maxiter))
        half = (S // 2) * k + 1  # the via point is a kept sample
        via = np.concatenate([segment(th_a, th_v, half),
                              segment(th_v, th_b, fine - half + 1)[1:]])
        dv = _distances(grasp, state, i_f, via, clear)
        if dv.min() > opts.min_clearance:
            return via[::k], "via", dv
        d = dv if dv.min() > d.min() else d
    raise PlanningError(f"no free-space move for finger {grasp.fingers[i_f].name!r}: its "
                        f"clearance falls to {d.min():.3g} (<= min_clearance "
                        f"{opts.min_clearance:g}) on the direct and the via path")


def _phased(grasp: Grasp, state: GraspState, new_state: GraspState, i_f: int, k: int,
            t0: float, opts: GaitOptions, th_lift: F, th_move: F, th_place: F) -> PhasedPlan:
    """The three phases and their samples (other fingers and the object copied exactly)."""
    full0 = state.joint_angles()
    chain = [j for j, f in enumerate(grasp.fingers) if not f.config_is_pose]
    offsets = np.cumsum([0] + [grasp.fingers[j].dof for j in chain])
    col = chain.index(i_f)
    cols = slice(int(offsets[col]), int(offsets[col + 1]))
    T = opts.phase_duration
    phases, samples = [], []
    steps: tuple[tuple[PhaseKind, F], ...] = (("lift", th_lift), ("move", th_move),
                                              ("place", th_place))
    for n, (kind, th) in enumerate(steps):
        S = th.shape[0]
        t = t0 + n * T + T * np.linspace(0.0, 1.0, S)
        t[0], t[-1] = t0 + n * T, t0 + (n + 1) * T
        theta = np.repeat(full0[None], S, axis=0)
        theta[:, cols] = th
        eta = np.repeat(np.array(state.eta)[None], S, axis=0)
        eta[:, k] = np.nan
        active = np.ones((S, grasp.m), dtype=bool)
        active[:, k] = False
        if kind == "place":
            eta[-1, k] = new_state.eta[k]
            active[-1, k] = True
        pose = np.repeat(np.array(state.object_pose)[None], S, axis=0)
        phases.append(Phase(kind, grasp.fingers[i_f].name, float(t[0]), float(t[-1])))
        samples.append(PhaseSamples(t, pose, theta, eta, active))
    return PhasedPlan(tuple(phases), tuple(samples), tuple(f.name for f in grasp.fingers),
                      tuple(c.finger for c in grasp.contacts))

