"""Constructive planner for a ball rolled purely on a fixed plane (Li & Canny 1990, sect. 5).

The system: a ball (the object, a :class:`~dexkin.surfaces.Sphere` of radius ρ) on a table (a
finger without joints carrying a :class:`~dexkin.surfaces.Plane`), one ``pure_rolling``
contact, driven by its contact rates α̇_o (mode ``"grasp_adjustment"``).  Its configuration
(α_o, α_f, ψ) is, in Cartesian terms, the ball's orientation R (table axes) and its contact
point p on the table.  Rolling the contact point by a displacement D on the table turns the
ball by ``|D|/ρ`` about ``n × D̂`` (n the table normal): straight lines on the table are great
circles on the ball.

The plan (all moves exact in closed form, composed on SO(3) × R²):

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

Every roll is cut into segments turning the ball by at most ``max_turn`` and driven with the
``bump`` profile (:mod:`dexkin.planning.plan`), the contact rates computed from the current
state (``input_kind="table_velocity"``), so that chart switches near the ball's poles
(done by :func:`simulate`) do not matter.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from dexkin.fingers import SerialChain
from dexkin.grasp.grasp import Grasp, GraspState
from dexkin.lie import se3, so3
from dexkin.planning.goal import Goal, PlanningError
from dexkin.planning.plan import Plan, simulate_plan
from dexkin.surfaces import Plane, Sphere

__all__ = ["is_ball_on_plane", "plan_ball_on_plane", "roll", "triangle_loop"]

F = NDArray[np.float64]
Z = np.array([0.0, 0.0, 1.0])

#: Largest turn (rad) of the ball in one segment.
MAX_TURN = math.pi / 2


def is_ball_on_plane(grasp: Grasp) -> bool:
    """Is this a ball on a plane: one pure-rolling sphere–plane contact, a jointless finger?"""
    if grasp.m != 1 or len(grasp.fingers) != 1:
        return False
    f, c = grasp.fingers[0], grasp.contacts[0]
    return (isinstance(f, SerialChain) and f.dof == 0 and isinstance(c.surface, Plane)
            and isinstance(grasp.object_surface, Sphere) and c.object_chart is None
            and c.model.name == "pure_rolling")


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


def _turn_about_n(R_from: F, R_to: F) -> float:
    Rz = R_to @ R_from.T
    return math.atan2(Rz[1, 0] - Rz[0, 1], Rz[0, 0] + Rz[1, 1])


def _split(D: F, rho: float, max_turn: float) -> list[F]:
    d = float(np.linalg.norm(D))
    k = max(1, math.ceil(d / (rho * max_turn) - 1e-12))
    return [D / k] * k if d > 0 else []


def table_frame(grasp: Grasp, state: GraspState) -> tuple[F, F]:
    """(g_palm_table, g_os): the table surface's frame in the palm; the sphere in the object."""
    kin = grasp.kinematics(state)
    return kin.g_palm_link[0] @ grasp.contacts[0].surface_pose, grasp.object_surface_pose


def plan_ball_on_plane(grasp: Grasp, state: GraspState, goal: Goal, *,
                       steps_per_segment: int = 40, max_turn: float = MAX_TURN,
                       simulate: bool = True) -> Plan:
    """Plan rolls that bring the ball to ``goal`` (module doc).

    Goals: an object pose (position on the table and orientation, holonomy included), or a
    contact point α_o on the ball and/or α_f on the table (then the turn about the normal is
    free and no loop is made).

    Raises:
        PlanningError: not a ball on a plane, or a goal pose that does not rest on the table.
    """
    if not is_ball_on_plane(grasp):
        raise PlanningError("plan_ball_on_plane needs one pure-rolling contact between a "
                            "spherical object and a plane on a finger without joints")
    goal.check_for(1)
    rho = float(grasp.object_surface.radius)  # type: ignore[union-attr]
    g_pt, g_os = table_frame(grasp, state)
    g_ts = se3.inverse(g_pt) @ state.object_pose @ g_os
    R0, p0 = g_ts[:3, :3], g_ts[:2, 3]
    if goal.object_pose is not None:
        g_goal = se3.inverse(g_pt) @ goal.object_pose @ g_os
        h = float(g_goal[2, 3])
        if abs(h - rho) > 1e-9 * max(rho, 1.0):
            raise PlanningError(f"the goal object pose does not rest on the table: its centre is "
                                f"at height {h:.9g} above the table, the radius is {rho:.9g}")
        R_g, p_g = g_goal[:3, :3], g_goal[:2, 3]
        turn_goal = True
    else:
        a_o, a_f = goal.alpha_o(0), goal.alpha_f(0)
        D = np.zeros(2)
        if a_o is not None:
            b = grasp.object_surface.point(a_o) / rho  # type: ignore[union-attr]
            D = _geodesic_to(-(R0 @ b), rho, np.array([1.0, 0.0]))
        R_g, _ = roll(R0, p0, D, rho)
        p_g = a_f if a_f is not None else p0 + D
        turn_goal = False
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
    segments: list[F] = []
    for D in moves:
        segments.extend(_split(D, rho, max_turn))
    if not segments:
        segments = [np.zeros(2)]
    pred_err = float(np.linalg.norm(p - p_g)) + float(np.linalg.norm(so3.log(R_g.T @ R)))
    plan = Plan(mode="grasp_adjustment",
                segments=tuple((float(i), s) for i, s in enumerate(segments)),
                segment_duration=1.0, input_kind="table_velocity", profile="bump",
                steps_per_segment=steps_per_segment, switch_margin=0.3, goal=goal,
                planner="ball_on_plane",
                info={"holonomy": phi, "loops": loops, "circles": circles,
                      "closed_form_error": pred_err,
                      "path_length": float(sum(np.linalg.norm(s) for s in segments))})
    if simulate:
        plan = _with_trajectory(grasp, state, plan)
    return plan


def _with_trajectory(grasp: Grasp, state: GraspState, plan: Plan) -> Plan:
    from dataclasses import replace
    return replace(plan, trajectory=simulate_plan(grasp, state, plan))
