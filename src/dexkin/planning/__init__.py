"""Dextrous manipulation planning (Han & Trinkle, sect. 5): goals, planners, verification."""

from dexkin.planning.ball_plane import is_ball_on_plane, plan_ball_on_plane
from dexkin.planning.goal import Goal, PlanningError, Tolerance, UnreachableGoalError
from dexkin.planning.manipulable import is_manipulable_rolling, plan_manipulable
from dexkin.planning.plan import Plan, plan_inputs, simulate_plan
from dexkin.planning.planner import PLANNERS, plan, plan_and_verify, select_planner
from dexkin.planning.reachability import Reachability, reachability
from dexkin.planning.verify import Verification, verify_plan

__all__ = [
    "PLANNERS",
    "Goal",
    "Plan",
    "PlanningError",
    "Reachability",
    "Tolerance",
    "UnreachableGoalError",
    "Verification",
    "is_ball_on_plane",
    "is_manipulable_rolling",
    "plan",
    "plan_and_verify",
    "plan_ball_on_plane",
    "plan_inputs",
    "plan_manipulable",
    "reachability",
    "select_planner",
    "simulate_plan",
    "verify_plan",
]
