"""Choose a planner for a grasp, plan, and (optionally) verify.

``plan(grasp, state, goal)`` checks reachability (:mod:`dexkin.planning.reachability`), then
uses the constructive ball-on-plane planner (:mod:`dexkin.planning.ball_plane`: a ball on a
table, alone or under a flat free finger) or the manipulable rolling planner
(:mod:`dexkin.planning.manipulable`, e.g. two fingertips, round or flat, on a ball).  Other
grasps (non-manipulable hands) have no planner yet: :func:`plan` raises :class:`PlanningError`
for them.
"""

from __future__ import annotations

from typing import Any

from dexkin.grasp.grasp import Grasp, GraspState
from dexkin.planning.ball_plane import is_ball_on_plane, plan_ball_on_plane
from dexkin.planning.goal import Goal, PlanningError, UnreachableGoalError
from dexkin.planning.manipulable import is_manipulable_rolling, plan_manipulable
from dexkin.planning.plan import Plan
from dexkin.planning.reachability import reachability
from dexkin.planning.verify import Verification, verify_plan

__all__ = ["PLANNERS", "plan", "plan_and_verify", "select_planner"]

#: Planner names accepted by :func:`plan`.
PLANNERS: tuple[str, ...] = ("auto", "ball_on_plane", "manipulable")


def select_planner(grasp: Grasp, state: GraspState) -> str:
    """The planner ``"auto"`` picks for this grasp.

    Raises:
        PlanningError: no planner handles the grasp.
    """
    if is_ball_on_plane(grasp):
        return "ball_on_plane"
    if is_manipulable_rolling(grasp, state):
        return "manipulable"
    raise PlanningError("no planner for this grasp: planners exist for a ball rolled on a fixed "
                        "plane (alone or under one flat free finger) and for manipulable grasps "
                        "whose contacts all roll "
                        "(pure_rolling/rolling); a general planner for other grasps is not "
                        "available yet")


def plan(grasp: Grasp, state: GraspState, goal: Goal, *, planner: str = "auto",
         check_reachability: bool = True, **options: Any) -> Plan:
    """Plan from ``state`` to ``goal``; ``options`` go to the chosen planner.

    Raises:
        UnreachableGoalError: the goal leaves the reachable span (the reason says why).
        PlanningError: unknown planner, a malformed goal, or planning failed.
    """
    if planner not in PLANNERS:
        raise PlanningError(f"unknown planner {planner!r}; expected one of {', '.join(PLANNERS)}")
    goal.check_for(grasp.m)
    if check_reachability:
        r = reachability(grasp, state, goal)
        if not r.reachable:
            raise UnreachableGoalError(r.reason)
    name = select_planner(grasp, state) if planner == "auto" else planner
    if name == "ball_on_plane":
        return plan_ball_on_plane(grasp, state, goal, **options)
    return plan_manipulable(grasp, state, goal, **options)


def plan_and_verify(grasp: Grasp, state: GraspState, goal: Goal, *, refine: int = 2,
                    **options: Any) -> tuple[Plan, Verification]:
    """:func:`plan`, then :func:`verify_plan` (an independent run with ``refine``× the steps)."""
    p = plan(grasp, state, goal, **options)
    return p, verify_plan(grasp, state, p, refine=refine)
