"""Choose a planner for a grasp, plan, and (optionally) verify.

``plan(grasp, state, goal)`` checks reachability (:mod:`dexkin.planning.reachability`), then
uses the constructive ball-on-plane planner (:mod:`dexkin.planning.ball_plane`: a ball on a
table, alone or under a flat free finger) or the manipulable rolling planner
(:mod:`dexkin.planning.manipulable`, e.g. two fingertips, round or flat, on a ball); any other
grasp of serial-chain fingers with surface contacts (articulated hands, curved tips, any contact
model) goes to the general shooting planner (:mod:`dexkin.planning.shooting`).

Reachability is tested with Lie brackets of growing depth (2, then 3, up to
``reachability_depth``): the test stops at the first depth whose span holds the goal, so a
controllable grasp costs only the depth it needs (brackets of articulated hands cost seconds
per depth).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from dexkin.grasp.grasp import Grasp, GraspState
from dexkin.planning.ball_plane import is_ball_on_plane, plan_ball_on_plane
from dexkin.planning.goal import Goal, PlanningError, UnreachableGoalError
from dexkin.planning.manipulable import is_manipulable_rolling, plan_manipulable
from dexkin.planning.plan import Plan, simulate_plan
from dexkin.planning.reachability import Reachability, fixed_contact_conflict, reachability
from dexkin.planning.shooting import is_shooting_grasp, plan_shooting
from dexkin.planning.verify import Verification, goal_errors, verify_plan
from dexkin.planning.workspace import workspace_conflict
from dexkin.trajectory import SimulationOptions

__all__ = ["PLANNERS", "REACHABILITY_DEPTH", "check_reachable", "goal_met", "plan",
           "plan_and_verify", "select_planner", "stay_plan"]

#: Planner names accepted by :func:`plan`.
PLANNERS: tuple[str, ...] = ("auto", "ball_on_plane", "manipulable", "shooting")

#: Default deepest Lie brackets of the reachability test.
REACHABILITY_DEPTH = 3


def select_planner(grasp: Grasp, state: GraspState) -> str:
    """The planner ``"auto"`` picks for this grasp.

    Raises:
        PlanningError: no planner handles the grasp.
    """
    if is_ball_on_plane(grasp):
        return "ball_on_plane"
    if is_manipulable_rolling(grasp, state):
        return "manipulable"
    if is_shooting_grasp(grasp):
        return "shooting"
    raise PlanningError("no planner for this grasp: the planners handle a ball rolled on a fixed "
                        "plane (alone or under one flat free finger), manipulable grasps whose "
                        "contacts all roll, and (shooting) grasps of serial-chain fingers with "
                        "surface contacts; this grasp has a finger that is not a serial chain, "
                        "a contact without surfaces, or no joints")


def check_reachable(grasp: Grasp, state: GraspState, goal: Goal, *,
                    depth: int = REACHABILITY_DEPTH,
                    progress: Callable[[str], None] | None = None) -> Reachability:
    """Reachability with brackets of depth 2, then 3, … up to ``depth``.

    First the checks no bracket depth changes: the workspace check
    (:func:`~dexkin.planning.workspace.workspace_conflict`: the goal pose out of a finger's
    reach) and the contacts on fixed bodies.

    Runs :func:`~dexkin.planning.reachability.reachability` at each depth and stops at the
    first whose span holds the goal; ``progress`` gets one line per depth.

    Raises:
        UnreachableGoalError: the goal leaves the span at ``depth`` (the reason says why).
    """
    if isinstance(depth, bool) or not isinstance(depth, int) or depth < 1:
        raise PlanningError(f"reachability_depth must be a positive integer; got {depth!r}")
    conflict = workspace_conflict(grasp, goal) or fixed_contact_conflict(grasp, state, goal)
    if conflict:  # no bracket depth helps
        raise UnreachableGoalError(conflict)
    r: Reachability | None = None
    for d in range(min(2, depth), depth + 1):
        t0 = time.perf_counter()
        r = reachability(grasp, state, goal, depth=d, fixed_contacts=False)
        if progress is not None:
            rep = r.report
            progress(f"reachability: Lie brackets to depth {d}: rank {rep.rank} of "
                     f"{rep.dimension}, goal {'reachable' if r.reachable else 'not in the span'}"
                     f" ({time.perf_counter() - t0:.1f} s)")
        if r.reachable:
            break
    assert r is not None
    if not r.reachable:
        raise UnreachableGoalError(r.reason)
    return r


def plan(grasp: Grasp, state: GraspState, goal: Goal, *, planner: str = "auto",
         check_reachability: bool = True, reachability_depth: int = REACHABILITY_DEPTH,
         progress: Callable[[str], None] | None = None,
         search: Mapping[str, Any] | None = None, **options: Any) -> Plan:
    """Plan from ``state`` to ``goal``; ``options`` go to the chosen planner.

    Args:
        grasp: the system.
        state: the (unbatched, closed) start.
        goal: the goal.
        planner: one of :data:`PLANNERS` (``"auto"``: :func:`select_planner`).
        check_reachability: run :func:`check_reachable` first.
        reachability_depth: deepest Lie brackets of that test (a grasp controllable only with
            deeper brackets, e.g. pure rolling with 3 instantaneous DOF, needs 4).
        progress: called with one line per step (reachability depth, shooting restarts).
        search: options of the search-based (shooting) planner only — ``restarts``, ``seed``,
            ``time_limit`` and the other :class:`~dexkin.planning.ShootingOptions` fields;
            ignored by the constructive planners (which do not search).
        **options: keyword options of the planner.

    Raises:
        UnreachableGoalError: the goal leaves the reachable span (the reason says why).
        PlanningError: unknown planner, a malformed goal, or planning failed.
    """
    if planner not in PLANNERS:
        raise PlanningError(f"unknown planner {planner!r}; expected one of {', '.join(PLANNERS)}")
    goal.check_for(grasp.m)
    # (The stay plan integrates Ṽ_oc = 0, which needs J_oc: surface contacts only; grasps with
    # point contacts have no planner and get the usual refusals below.)
    if not grasp.layout.point_contacts.size and goal_met(grasp, state, goal):
        if progress is not None:
            progress("planner: none needed (the start state meets the goal)")
        stay = stay_plan(grasp, goal)
        return replace(stay, trajectory=simulate_plan(grasp, state, stay))
    if check_reachability:
        check_reachable(grasp, state, goal, depth=reachability_depth, progress=progress)
    name = select_planner(grasp, state) if planner == "auto" else planner
    if progress is not None:
        progress(f"planner: {name}")
    if name == "ball_on_plane":
        return plan_ball_on_plane(grasp, state, goal, **options)
    if name == "shooting":
        return plan_shooting(grasp, state, goal, progress=progress,
                             **{**dict(search or {}), **options})
    return plan_manipulable(grasp, state, goal, **options)


def goal_met(grasp: Grasp, state: GraspState, goal: Goal) -> bool:
    """True when ``state`` meets ``goal`` within its tolerances (the measures of verification)."""
    if state.batch_shape:
        raise PlanningError("plan from one (unbatched) state")
    kin = grasp.kinematics(state)
    errs = goal_errors(grasp, goal, state.object_pose, kin.g_palm_link, kin.contact_points)
    return not errs.reasons


def stay_plan(grasp: Grasp, goal: Goal) -> Plan:
    """The plan of a start state that already meets ``goal``: zero input for one unit of time.

    Mode ``"dextrous"`` with Ṽ_oc = 0 (always feasible; θ̇ = 0), planner ``"none"``; its
    verification re-integrates the zero input like any plan.
    """
    return Plan(mode="dextrous", segments=((0.0, np.zeros(6 + grasp.cdof)),), segment_duration=1.0,
                input_kind="native", profile="constant", steps_per_segment=1,
                switch_margin=SimulationOptions().switch_margin, goal=goal, planner="none",
                info={"reason": "the start state meets the goal"})


def plan_and_verify(grasp: Grasp, state: GraspState, goal: Goal, *, refine: int = 2,
                    **options: Any) -> tuple[Plan, Verification]:
    """:func:`plan`, then :func:`verify_plan` (an independent run with ``refine``× the steps)."""
    p = plan(grasp, state, goal, **options)
    return p, verify_plan(grasp, state, p, refine=refine)
