"""A start state that already meets the goal is planned at once (no reachability, no search)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from dexkin.app.scenario import build_scenario
from dexkin.io import load_scenario
from dexkin.lie import se3
from dexkin.planning import Goal, plan
from dexkin.planning.goal import Tolerance
from dexkin.planning.planner import goal_met
from dexkin.planning.verify import length_scale, verify_plan

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def cylinder_hand():  # type: ignore[no-untyped-def]
    b = build_scenario(load_scenario(EXAMPLES / "hand_four_finger_cylinder.yaml"))
    return b.grasp, b.state


def test_the_start_pose_is_planned_at_once_and_verifies(cylinder_hand) -> None:
    grasp, state = cylinder_hand
    t0 = time.process_time()
    p = plan(grasp, state, Goal(object_pose=state.object_pose))
    assert time.process_time() - t0 < 5.0  # the search took ~8 minutes before
    assert p.planner == "none" and p.mode == "dextrous" and len(p.segments) == 1
    np.testing.assert_array_equal(p.segments[0][1], np.zeros(6 + grasp.cdof))
    assert p.trajectory is not None
    v = verify_plan(grasp, state, p)
    assert v.success, v.reason
    assert v.position_error is not None and v.position_error < 1e-9
    assert v.max_slip < 1e-2  # no motion: no order-1 ratio of rounding-level speeds


def test_the_start_contacts_are_met(cylinder_hand) -> None:
    grasp, state = cylinder_hand
    goal = Goal(contacts=[e[0:2] for e in state.eta])
    assert goal_met(grasp, state, goal)


def test_a_goal_just_beyond_the_tolerance_is_not_met(cylinder_hand) -> None:
    grasp, state = cylinder_hand
    tol = Tolerance(position=1e-5, angle=1e-5, contact=1e-5)
    L = length_scale(grasp)
    near = state.object_pose @ se3.exp(np.array([0.5e-5 * L, 0, 0, 0, 0, 0]))
    far = state.object_pose @ se3.exp(np.array([2e-5 * L, 0, 0, 0, 0, 0]))
    turned = state.object_pose @ se3.exp(np.array([0, 0, 0, 0, 0, 2e-5]))
    assert goal_met(grasp, state, Goal(object_pose=near, tolerance=tol))
    assert not goal_met(grasp, state, Goal(object_pose=far, tolerance=tol))
    assert not goal_met(grasp, state, Goal(object_pose=turned, tolerance=tol))


def test_a_grasp_with_point_contacts_gets_the_usual_refusal() -> None:
    from dexkin.planning import PlanningError

    b = build_scenario(load_scenario(EXAMPLES / "classic_point_contacts.yaml"))
    with pytest.raises(PlanningError, match="no planner for this grasp"):
        plan(b.grasp, b.state, Goal(object_pose=b.state.object_pose), check_reachability=False)
