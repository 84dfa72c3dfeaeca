"""Constructive planner for a ball rolled on a fixed plane, optionally under a flat finger.

Han & Trinkle sect. 5, in the spirit of Li & Canny 1990.

The system: a ball (the object, a :class:`~dexkin.surfaces.Sphere` of radius ρ) on a table (a
finger without joints carrying a :class:`~dexkin.surfaces.Plane`), one ``pure_rolling``
contact, driven by its contact rates α̇_o (mode ``"grasp_adjustment"``).  Its configuration
(α_o, α_f, ψ) is, in Cartesian terms, the ball's orientation R (table axes) and its contact
point p on the table.  Rolling the contact point by a displacement D on the table turns the
ball by ``|D|/ρ`` about ``n × D̂`` (n the table normal): straight lines on the table are great
circles on the ball.

The plan for the ball (all moves exact in closed form, composed on SO(3) × R²):

1. **Holonomy loops.**  A right isosceles geodesic triangle on the ball with legs θ (roll θρ
   along e, then θρ along n × e or −n × e, then the geodesic back to the starting point of the
   ball) returns the contact to the same material point and turns the ball about n by the
   enclosed area over ρ² (Girard: the spherical excess E, tan(E/2) = tan²(θ/2)).  θ is solved
   for (1-D root finding on the exact composition) to produce the needed turn φ about n in
   ``n_loops`` equal loops of at most 0.45π each.
2. **Geodesic roll** to the goal contact point on the ball (the minimal rotation carrying n to
   R_rel n, whose axis is horizontal).
3. **Translation** by full great circles: rolling 2πρ along any direction turns the ball by 2π
   (the identity) and moves it by 2πρ; an even number 2k of such rolls at directions β ± γ
   gives any displacement of length ≤ 4kπρ with the orientation unchanged.

**A flat finger on the ball** (a second ``pure_rolling`` contact, a Plane on a
:class:`~dexkin.fingers.FreeFinger`; the two-contact experiment of the paper's companion).
Fingers and contacts may be listed in any order: :func:`table_and_finger` finds which contact
is the table's and which the finger's.  With the table fixed, the table contact's rates fix
the ball's twist; the free finger follows its own contact rates.  The finger contact's
coordinates (α_o, α_f, ψ) therefore evolve on their own, by its own α̇_o alone: relative to
the finger, the ball is again a sphere rolling on a plane (ball orientation R_r in the finger
plane's axes, contact point p_r = α_f on that plane), and the same closed-form rolls apply.
The system is controllable (Lie-bracket rank 10 of 10), so the ball pose, the finger's
contact point on the ball (its α_o) *and* on the finger (its α_f) are all reachable; its ψ
(the finger's turn about its normal) is left free.  The finger is kept above the ball:

F1. **To the top** (when the ball moves or the finger contact's α_f is a goal).  With the
    ball still, the finger rolls on the ball (a geodesic) until it touches the ball's top
    (world normal +n): ``R_rᵀ(−z) = Rᵀ n``.
F2. **Carried along.**  The ball's plan runs with the finger at the top: a finger there does
    not turn (the ball's angular velocity is horizontal, the finger's must be vertical), so
    each table displacement D comes with the finger-plane displacement ``E = −A D`` (A the
    fixed rotation from table to finger-plane axes), which keeps the contact at the top.
F3. **α_f loops** (only for an α_f goal of the finger contact).  With the ball still, k equal "cap
    loops" around the top: a geodesic out by δ, an inscribed geodesic ``CAP_SIDES``-gon on the
    circle at angular distance δ from the top, and back.  Each returns the contact to the same
    point of the ball, turns the finger about its normal by φ(δ) and moves the contact on the
    finger plane by a gap G(δ) (≈ 1.2ρ at δ = 60°) whose direction turns with the loop's
    starting direction β.  k and δ ≤ ``FINGER_CAP`` (π/3: the finger stays within 60° of the
    vertical) are solved for (1-D root finding on the exact composition) together with the
    final roll F4, which the loops' turn φ rotates.
F4. **To the goal point.**  A geodesic roll of the finger to its goal point on the ball.

Every roll is cut into segments turning the ball by at most ``max_turn`` and driven with the
``bump`` profile (:mod:`dexkin.planning.plan`), the contact rates computed from the current
state (``input_kind="table_velocity"``: per contact a displacement on its plane), so that
chart switches near the ball's poles (done by :func:`simulate`) do not matter.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from dexkin.grasp.contacts import SurfaceContact
from dexkin.grasp.grasp import Grasp, GraspState
from dexkin.lie import se3, so3
from dexkin.planning.goal import Goal, PlanningError, UnreachableGoalError
from dexkin.planning.plan import Plan, simulate_plan
from dexkin.surfaces import Plane, Sphere

__all__ = ["CAP_SIDES", "FINGER_CAP", "MAX_TURN", "cap_loop", "has_flat_finger",
           "is_ball_on_plane", "plan_ball_on_plane", "roll", "table_and_finger",
           "triangle_loop"]

F = NDArray[np.float64]
Z = np.array([0.0, 0.0, 1.0])
DOWN = -Z

#: Largest turn (rad) of the ball in one segment.
MAX_TURN = math.pi / 2
#: Largest angle (rad) between the flat finger's contact and the top of the ball in α_f loops.
FINGER_CAP = math.pi / 3
#: Sides of the geodesic polygon of a cap loop.
CAP_SIDES = 8


def _rolling_plane(grasp: Grasp, k: int) -> bool:
    c = grasp.contacts[k]
    return (isinstance(c, SurfaceContact) and isinstance(c.surface, Plane)
            and c.object_chart is None and c.model.name == "pure_rolling")


def _plane_contact(grasp: Grasp, k: int) -> SurfaceContact:
    """Contact k of a ball on a plane (a surface contact: :func:`table_and_finger`)."""
    c = grasp.contacts[k]
    assert isinstance(c, SurfaceContact)
    return c


def table_and_finger(grasp: Grasp) -> tuple[int, int | None] | None:
    """(table contact, flat-finger contact or None) of a ball on a plane, else None.

    A ball on a plane: one pure-rolling sphere–plane contact on a finger without joints (the
    table), optionally a second pure-rolling contact with a plane on a free fingertip, each on
    its own finger.  Fingers and contacts may be listed in any order; the indices are the
    contacts' positions in ``grasp.contacts``.
    """
    if grasp.m not in (1, 2) or len(grasp.fingers) != grasp.m:
        return None
    if not isinstance(grasp.object_surface, Sphere):
        return None
    if len({c.finger for c in grasp.contacts}) != grasp.m:
        return None
    tables, fingers = [], []
    for k, c in enumerate(grasp.contacts):
        if not _rolling_plane(grasp, k):
            return None
        f = grasp.finger(c.finger)
        if f.dof == 0:  # a fixed body (a chain without joints)
            tables.append(k)
        elif f.config_is_pose:
            fingers.append(k)
    if len(tables) != 1 or len(fingers) != grasp.m - 1:
        return None
    return tables[0], (fingers[0] if fingers else None)


def is_ball_on_plane(grasp: Grasp) -> bool:
    """Is this a ball on a plane, with at most one flat free finger on it?

    See :func:`table_and_finger` (fingers and contacts in any order).
    """
    return table_and_finger(grasp) is not None


def has_flat_finger(grasp: Grasp) -> bool:
    """A ball on a plane (:func:`is_ball_on_plane`) with a flat free finger on it."""
    roles = table_and_finger(grasp)
    return roles is not None and roles[1] is not None


def _roles(grasp: Grasp) -> tuple[int, int | None]:
    roles = table_and_finger(grasp)
    if roles is None:
        raise PlanningError("plan_ball_on_plane needs one pure-rolling contact between a "
                            "spherical object and a plane on a finger without joints, and "
                            "optionally a second one with a plane on a free fingertip")
    return roles


def roll(R: F, p: F, D: F, rho: float) -> tuple[F, F]:
    """Roll the ball by the table displacement D ``(2,)``: ``(R, p)`` after (table axes)."""
    d = float(np.linalg.norm(D))
    if d == 0.0:
        return R, p
    axis = np.cross(Z, np.array([D[0], D[1], 0.0]) / d)
    return so3.exp(axis * (d / rho)) @ R, p + D


def _geodesic_to(w: F, rho: float, fallback: F) -> F:
    """Table displacement of the roll that carries the unit vector w to n (axis w × n)."""
    ax = np.cross(w, Z)
    s, c = float(np.linalg.norm(ax)), float(w @ Z)
    ang = math.atan2(s, c)
    if ang < 1e-15:
        return np.zeros(2)
    axis = ax / s if s > 1e-12 else np.array([-fallback[1], fallback[0], 0.0])
    D = np.cross(axis, Z) * ang * rho  # n × D̂ = axis
    return D[:2]


def _roll_to_point(R: F, b: F, rho: float) -> F:
    """Displacement of the geodesic roll bringing the ball's point b (unit) to the contact."""
    return _geodesic_to(-(R @ b), rho, np.array([1.0, 0.0]))


def triangle_loop(R: F, p: F, theta: float, e: F, turn: float,
                  rho: float) -> tuple[list[F], F, F]:
    """Right isosceles geodesic triangle with legs θ: ``(displacements, R, p)`` after.

    The loop starts along e (unit ``(2,)``) and turns left (``turn`` = +1) or right (−1).
    """
    R0 = R
    e2 = turn * np.array([-e[1], e[0]])
    legs = [rho * theta * e, rho * theta * e2]
    for D in legs:
        R, p = roll(R, p, D, rho)
    # back to the starting material point: the roll carrying R R0ᵀ n to n.
    w = R @ R0.T @ Z
    D3 = _geodesic_to(w, rho, e)
    R, p = roll(R, p, D3, rho)
    return [*legs, D3], R, p


def cap_loop(R: F, p: F, delta: float, beta: float, rho: float,
             sides: int = CAP_SIDES) -> tuple[list[F], F, F]:
    """Cap loop: out by δ towards β, a geodesic ``sides``-gon at angular distance δ, back.

    The polygon's vertices are the points of the ball at angular distance δ from the starting
    contact point, at azimuths β + 2πj/sides (counter-clockwise, plane axes at the start); the
    loop ends on the starting material point, the ball turned about n.  Every leg is shorter
    than δ + π/sides radians.  Returns ``(displacements, R, p)`` after.
    """
    R0 = R
    sd, cd = math.sin(delta), math.cos(delta)
    points = [R0.T @ np.array([sd * math.cos(a), sd * math.sin(a), -cd])
              for a in (beta + 2 * math.pi * j / sides for j in range(sides + 1))]
    points.append(R0.T @ DOWN)
    legs: list[F] = []
    for b in points:
        legs.append(_roll_to_point(R, b, rho))
        R, p = roll(R, p, legs[-1], rho)
    return legs, R, p


def _turn_about_n(R_from: F, R_to: F) -> float:
    Rz = R_to @ R_from.T
    return math.atan2(Rz[1, 0] - Rz[0, 1], Rz[0, 0] + Rz[1, 1])


def _split(D: F, rho: float, max_turn: float) -> list[F]:
    d = float(np.linalg.norm(D))
    k = max(1, math.ceil(d / (rho * max_turn) - 1e-12))
    return [D / k] * k if d > 0 else []


def _rot2(a: float) -> F:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s], [s, c]])


def table_frame(grasp: Grasp, state: GraspState) -> tuple[F, F]:
    """(g_palm_table, g_os): the table surface's frame in the palm; the sphere in the object.

    Raises:
        PlanningError: not a ball on a plane (:func:`table_and_finger`).
    """
    t, _ = _roles(grasp)
    kin = grasp.kinematics(state)
    return kin.g_palm_link[t] @ _plane_contact(grasp, t).surface_pose, grasp.object_surface_pose


def plane_frames(grasp: Grasp, state: GraspState) -> list[F]:
    """Per contact, the pose of the sphere's frame in that contact's plane frame."""
    kin = grasp.kinematics(state)
    g_ps = state.object_pose @ grasp.object_surface_pose
    return [se3.inverse(kin.g_palm_link[k] @ _plane_contact(grasp, k).surface_pose) @ g_ps
            for k in range(grasp.m)]


def _ball_moves(R0: F, p0: F, R_g: F, p_g: F, turn_goal: bool,
                rho: float) -> tuple[list[F], F, F, dict[str, Any]]:
    """Ball moves (table displacements): holonomy loops, geodesic roll, full circles."""
    R_rel = R_g @ R0.T
    D_geo = -_geodesic_to(R_rel @ Z, rho, np.array([1.0, 0.0]))  # carries n to R_rel n
    R_h, _ = roll(np.eye(3), np.zeros(2), D_geo, rho)
    phi = _turn_about_n(np.eye(3), R_h.T @ R_rel) if turn_goal else 0.0
    moves: list[F] = []
    R, p = R0, p0
    loops = 0
    if abs(phi) > 1e-14:
        loops = max(1, math.ceil(abs(phi) / (0.45 * math.pi)))
        target = phi / loops
        e = np.array([1.0, 0.0])

        def excess(theta: float, turn: float) -> float:
            _, R1, _ = triangle_loop(R, p, theta, e, turn, rho)
            return _turn_about_n(R, R1)
        turn = 1.0 if excess(math.pi / 4, 1.0) * target > 0 else -1.0
        theta = brentq(lambda th: abs(excess(th, turn)) - abs(target), 1e-9, math.pi / 2,
                       xtol=1e-15, rtol=1e-15)
        for _ in range(loops):
            legs, R, p = triangle_loop(R, p, theta, e, turn, rho)
            moves.extend(legs)
    if float(np.linalg.norm(D_geo)) > 0:
        R, p = roll(R, p, D_geo, rho)
        moves.append(D_geo)
    D = p_g - p
    dist = float(np.linalg.norm(D))
    circles = 0
    if dist > 1e-14 * max(rho, 1.0):
        circles = 2 * math.ceil(dist / (4 * math.pi * rho))
        gamma = math.acos(min(1.0, dist / (2 * math.pi * rho * circles)))
        beta = math.atan2(D[1], D[0])
        for j in range(circles):
            b = beta + (gamma if j % 2 == 0 else -gamma)
            Dj = 2 * math.pi * rho * np.array([math.cos(b), math.sin(b)])
            R, p = roll(R, p, Dj, rho)
            moves.append(Dj)
    return moves, R, p, {"holonomy": phi, "loops": loops, "circles": circles}


def _cap_loops(target: F, E_final: F, rho: float, cap: float,
               sides: int) -> tuple[int, float, float]:
    """(k, δ, β) of k equal cap loops that, with the final roll E_final, move p_r by target.

    The loops turn the ball about n by k φ(δ), which turns the final roll's displacement.
    """
    def gap(delta: float) -> tuple[F, float]:
        _, R1, p1 = cap_loop(np.eye(3), np.zeros(2), delta, 0.0, rho, sides)
        return p1, _turn_about_n(np.eye(3), R1)

    def rest(delta: float, k: int) -> F:
        return np.asarray(target - _rot2(k * gap(delta)[1]) @ E_final)

    def f(delta: float, k: int) -> float:
        return k * float(np.linalg.norm(gap(delta)[0])) - float(np.linalg.norm(rest(delta, k)))
    # the fewest loops whose largest gap suffices (f(cap) > 0; f(0⁺) = −|target − E_final| < 0)
    g_max = float(np.linalg.norm(gap(cap)[0]))
    k_max = int((float(np.linalg.norm(target)) + float(np.linalg.norm(E_final))) // g_max) + 1
    k = next(k for k in range(1, k_max + 1) if k == k_max or f(cap, k) > 0)
    lo = 1e-6
    if f(lo, k) >= 0:  # pragma: no cover - the target is (almost) met by the final roll alone
        delta = lo
    else:
        delta = float(brentq(f, lo, cap, args=(k,), xtol=1e-15, rtol=4 * np.finfo(float).eps))
    G = gap(delta)[0]
    r = rest(delta, k)
    beta = math.atan2(r[1], r[0]) - math.atan2(G[1], G[0])
    return k, delta, beta


def _finger_segments(grasp: Grasp, state: GraspState, goal: Goal, ball_segments: list[F],
                     R_t0: F, rho: float, max_turn: float, cap: float, sides: int, t: int,
                     f: int) -> tuple[list[F], F, F, dict[str, Any]]:
    """Segments ``(4,)`` of the ball and the flat finger (module doc, F1–F4).

    ``t`` and ``f`` are the table's and the finger's contact indices: a segment holds the
    table displacement D at ``[2t, 2t + 2)`` and the finger-plane displacement E at
    ``[2f, 2f + 2)``.  Returns the segments, the finger's final (R_r, p_r) and info.
    """
    g_fs = plane_frames(grasp, state)[f]
    R_r, p_r = g_fs[:3, :3], g_fs[:2, 3]
    segs: list[F] = []
    zero = np.zeros(2)

    def seg(D: F, E: F) -> F:
        out = np.empty(4)
        out[2 * t:2 * t + 2], out[2 * f:2 * f + 2] = D, E
        return out

    def finger_roll(E: F) -> None:
        nonlocal R_r, p_r
        for piece in _split(E, rho, max_turn):
            segs.append(seg(zero, piece))
        R_r, p_r = roll(R_r, p_r, E, rho)

    info: dict[str, Any] = {"to_top": 0.0, "cap_loops": 0, "cap_angle": 0.0}
    a_o, a_f = goal.alpha_o(f), goal.alpha_f(f)
    if ball_segments or a_f is not None:
        # F1: the finger to the top of the ball (the point R_t0ᵀ n), the ball still
        E1 = _roll_to_point(R_r, R_t0.T @ Z, rho)
        info["to_top"] = float(np.linalg.norm(E1)) / rho
        finger_roll(E1)
        # F2: carried along at the top: E = −A D, A the table-to-finger-plane rotation
        A = R_r @ R_t0.T
        for D in ball_segments:
            E = -(A @ np.array([D[0], D[1], 0.0]))[:2]
            segs.append(seg(D, E))
            R_r, p_r = roll(R_r, p_r, E, rho)
    b_goal = None if a_o is None else grasp.object_surface.point(a_o) / rho  # type: ignore[union-attr]
    E4 = zero if b_goal is None else _roll_to_point(R_r, b_goal, rho)
    if a_f is not None:
        target = a_f - p_r
        if float(np.linalg.norm(target - E4)) > 1e-14 * max(rho, 1.0):
            # F3: cap loops around the top, the ball still
            k, delta, beta = _cap_loops(target, E4, rho, cap, sides)
            info.update(cap_loops=k, cap_angle=delta)
            for _ in range(k):
                legs, _, _ = cap_loop(R_r, p_r, delta, beta, rho, sides)
                for E in legs:
                    finger_roll(E)
            if b_goal is not None:
                E4 = _roll_to_point(R_r, b_goal, rho)
    finger_roll(E4)  # F4 (nothing without an α_o goal)
    return segs, R_r, p_r, info


def plan_ball_on_plane(grasp: Grasp, state: GraspState, goal: Goal, *,
                       steps_per_segment: int = 40, max_turn: float = MAX_TURN,
                       finger_cap: float = FINGER_CAP, cap_sides: int = CAP_SIDES,
                       simulate: bool = True) -> Plan:
    """Plan rolls that bring the ball (and the flat finger on it) to ``goal`` (module doc).

    Fingers and contacts may be listed in any order (:func:`table_and_finger`).  Goals for the
    ball (the table contact): an object pose (position on the table and orientation, holonomy
    included), or a contact point α_o on the ball and/or α_f on the table (then the turn about
    the normal is free and no loop is made).  For a flat finger (its contact): its contact
    point α_o on the ball and/or α_f on the finger plane; when the ball moves the finger ends
    at the top of the ball unless its α_o is given.

    Raises:
        PlanningError: not a ball on a plane.
        UnreachableGoalError: a goal pose that does not rest on the table, or a table contact
            point (α_o or α_f of the table contact) that disagrees with the goal pose.
    """
    t, f = _roles(grasp)
    goal.check_for(grasp.m)
    rho = float(grasp.object_surface.radius)  # type: ignore[union-attr]
    g_ts = plane_frames(grasp, state)[t]
    R0, p0 = g_ts[:3, :3], g_ts[:2, 3]
    g_pt, g_os = table_frame(grasp, state)
    if goal.object_pose is not None:
        g_goal = se3.inverse(g_pt) @ goal.object_pose @ g_os
        _check_pose_goal(grasp, goal, g_goal, rho, t)
        R_g, p_g = g_goal[:3, :3], g_goal[:2, 3]
        turn_goal = True
    else:
        a_o, a_f = goal.alpha_o(t), goal.alpha_f(t)
        D = np.zeros(2)
        if a_o is not None:
            b = grasp.object_surface.point(a_o) / rho  # type: ignore[union-attr]
            D = _roll_to_point(R0, b, rho)
        R_g, _ = roll(R0, p0, D, rho)
        p_g = a_f if a_f is not None else p0 + D
        turn_goal = False
    moves, R, p, info = _ball_moves(R0, p0, R_g, p_g, turn_goal, rho)
    ball_segments: list[F] = []
    for D in moves:
        ball_segments.extend(_split(D, rho, max_turn))
    pred_err = float(np.linalg.norm(p - p_g)) + float(np.linalg.norm(so3.log(R_g.T @ R)))
    segments: list[F] = ball_segments
    if f is not None:
        segments, R_r, p_r, finfo = _finger_segments(
            grasp, state, goal, ball_segments, R0, rho, max_turn, finger_cap, cap_sides, t, f)
        a_o, a_f = goal.alpha_o(f), goal.alpha_f(f)
        if a_o is not None:
            b = grasp.object_surface.point(a_o) / rho  # type: ignore[union-attr]
            pred_err += rho * float(np.linalg.norm(R_r.T @ DOWN - b))
        if a_f is not None:
            pred_err += float(np.linalg.norm(p_r - a_f))
        info["finger"] = finfo
    if not segments:
        segments = [np.zeros(2 * grasp.m)]
    plan = Plan(mode="grasp_adjustment",
                segments=tuple((float(i), s) for i, s in enumerate(segments)),
                segment_duration=1.0, input_kind="table_velocity", profile="bump",
                steps_per_segment=steps_per_segment, switch_margin=0.3, goal=goal,
                planner="ball_on_plane",
                info=info | {"closed_form_error": pred_err,
                             "path_length": float(sum(np.linalg.norm(s[2 * t:2 * t + 2])
                                                      for s in segments))})
    if simulate:
        plan = replace(plan, trajectory=simulate_plan(grasp, state, plan))
    return plan


def _check_pose_goal(grasp: Grasp, goal: Goal, g_goal: F, rho: float, t: int) -> None:
    """A goal pose must rest on the table; goals of the table contact ``t`` must agree."""
    h = float(g_goal[2, 3])
    if abs(h - rho) > 1e-9 * max(rho, 1.0):
        raise UnreachableGoalError(
            f"goal unreachable: the goal object pose does not rest on the table: its centre is "
            f"at height {h:.9g} above the table, the radius is {rho:.9g}")
    tol = goal.tolerance.contact * rho
    a_o, a_f = goal.alpha_o(t), goal.alpha_f(t)
    if a_o is not None:
        b = grasp.object_surface.point(a_o) / rho  # type: ignore[union-attr]
        err = rho * float(np.linalg.norm(g_goal[:3, :3] @ b - DOWN))
        if err > tol:
            raise UnreachableGoalError(
                f"goal unreachable: contact {t} alpha_o {a_o.tolist()} is fixed by the goal "
                f"object pose (the ball's lowest point); the pose puts that point {err:.3g} "
                f"from the table")
    if a_f is not None:
        err = float(np.linalg.norm(g_goal[:2, 3] - a_f))
        if err > tol:
            raise UnreachableGoalError(
                f"goal unreachable: contact {t} alpha_f {a_f.tolist()} is fixed by the goal "
                f"object pose (the point of the table under the ball's centre, "
                f"{g_goal[:2, 3].tolist()}); they are {err:.3g} apart")
