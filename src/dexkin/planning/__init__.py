"""Dextrous manipulation planning (Han & Trinkle, sect. 5): goals, planners, verification."""

from dexkin.planning.ball_plane import is_ball_on_plane, plan_ball_on_plane
from dexkin.planning.collision import (
    Clearance,
    FingerCapsules,
    clearance,
    finger_capsules,
    segment_distance,
)
from dexkin.planning.gait import GaitOptions, GaitReport, GaitStep, gait_step, holding_margin
from dexkin.planning.goal import Goal, PlanningError, Tolerance, UnreachableGoalError
from dexkin.planning.manipulable import is_manipulable_rolling, plan_manipulable
from dexkin.planning.phased_verify import PhaseCheck, PhasedVerification, verify_phased_plan
from dexkin.planning.phases import (
    PHASE_KINDS,
    Phase,
    PhasedPlan,
    PhaseKind,
    PhaseSamples,
    roll_phase,
)
from dexkin.planning.plan import Plan, plan_inputs, simulate_plan
from dexkin.planning.planner import (
    PLANNERS,
    REACHABILITY_DEPTH,
    check_reachable,
    plan,
    plan_and_verify,
    select_planner,
)
from dexkin.planning.reachability import Reachability, reachability
from dexkin.planning.reorient import (
    ReorientationError,
    ReorientOptions,
    ReorientReport,
    orientation_error,
    plan_reorientation,
)
from dexkin.planning.shooting import (
    ShootingOptions,
    is_shooting_grasp,
    plan_shooting,
    sample_reachable_goal,
)
from dexkin.planning.verify import Verification, verify_plan

__all__ = [
    "PHASE_KINDS",
    "PLANNERS",
    "REACHABILITY_DEPTH",
    "Clearance",
    "FingerCapsules",
    "GaitOptions",
    "GaitReport",
    "GaitStep",
    "Goal",
    "Phase",
    "PhaseCheck",
    "PhaseKind",
    "PhaseSamples",
    "PhasedPlan",
    "PhasedVerification",
    "Plan",
    "PlanningError",
    "Reachability",
    "ReorientOptions",
    "ReorientReport",
    "ReorientationError",
    "ShootingOptions",
    "Tolerance",
    "UnreachableGoalError",
    "Verification",
    "check_reachable",
    "clearance",
    "finger_capsules",
    "gait_step",
    "holding_margin",
    "is_ball_on_plane",
    "is_manipulable_rolling",
    "is_shooting_grasp",
    "orientation_error",
    "plan",
    "plan_and_verify",
    "plan_ball_on_plane",
    "plan_inputs",
    "plan_manipulable",
    "plan_reorientation",
    "plan_shooting",
    "reachability",
    "roll_phase",
    "sample_reachable_goal",
    "segment_distance",
    "select_planner",
    "simulate_plan",
    "verify_phased_plan",
    "verify_plan",
]
