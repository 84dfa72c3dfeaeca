"""verify_phased_plan (issue 20): a roll and a gait step checked from their samples alone."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dexkin._numerics import CLOSURE_TOL
from dexkin.exceptions import PlanningError
from dexkin.planning import gait
from dexkin.planning.phased_verify import verify_phased_plan
from dexkin.planning.phases import PhasedPlan, PhaseSamples
from helpers import rolled_then_gait_step

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def two_phase():  # type: ignore[no-untyped-def]
    grasp, _, state, step, plan = rolled_then_gait_step()
    return grasp, state, step, plan


def test_a_gait_plan_verifies(two_phase) -> None:  # type: ignore[no-untyped-def]
    grasp, _, step, plan = two_phase
    v = verify_phased_plan(grasp, plan, every=2)
    assert v.success and v.reason == ""
    roll, lift, move, _ = v.phases
    assert [c.kind for c in v.phases] == ["roll", "lift", "move", "place"]
    # located afresh from the poses, the holding set's margin is the planner's
    for c in (lift, move):
        np.testing.assert_allclose(c.min_margin, step.report.holding_margin, rtol=1e-9)
    assert all(c.max_closure_residual <= CLOSURE_TOL for c in v.phases)
    assert roll.min_clearance == np.inf  # no finger lifted
    # the planner checked the move on a finer grid than the samples kept
    assert move.min_clearance >= step.report.min_clearance > 0
    assert move.samples == (len(plan.samples[2]) + 1) // 2


def _with(plan: PhasedPlan, i: int, **arrays: np.ndarray) -> PhasedPlan:
    s = plan.samples[i]
    fields = {n: getattr(s, n) for n in ("t", "object_pose", "theta", "eta", "active", "chart")}
    smp = list(plan.samples)
    smp[i] = PhaseSamples(**(fields | arrays))
    return PhasedPlan(plan.phases, tuple(smp), plan.finger_names, plan.contact_finger)


def test_a_move_through_the_ball_fails(two_phase) -> None:  # type: ignore[no-untyped-def]
    grasp, state, _, plan = two_phase
    fin, c = grasp.finger("middle"), grasp.contacts[1]
    n = grasp.kinematics(state).contact_normals[1]
    p = state.object_pose[:3, 3] + (0.03 + 0.012 - 0.004) * n  # 4 mm into the ball
    th, res = gait._reach_point(fin, c.link, np.zeros(3), np.array(state.finger_configs[1]), p,
                                tol=1e-12, maxiter=200)
    assert res < 1e-9
    theta = np.array(plan.samples[2].theta)
    theta[5, 4:8] = th
    v = verify_phased_plan(grasp, _with(plan, 2, theta=theta))
    assert not v.success
    np.testing.assert_allclose(v.phases[2].min_clearance, -0.004, atol=1e-6)
    assert v.reason.startswith("phase 2 (move): a lifted finger's clearance -0.004")


def test_a_roll_held_by_one_contact_fails(two_phase) -> None:  # type: ignore[no-untyped-def]
    grasp, _, _, plan = two_phase
    s = plan.samples[0]
    active = np.array(s.active)
    active[:, [0, 2, 3]] = False  # the middle finger alone cannot hold the ball
    eta = np.array(s.eta)
    eta[~active] = np.nan
    v = verify_phased_plan(grasp, _with(plan, 0, active=active, eta=eta), every=4)
    assert not v.success and v.reason.startswith("phase 0 (roll): force-closure margin")
    assert v.phases[0].min_margin <= 0


def test_other_grasps_refused(two_phase) -> None:  # type: ignore[no-untyped-def]
    grasp, _, _, plan = two_phase
    other = PhasedPlan(plan.phases, plan.samples, plan.finger_names[::-1], plan.contact_finger)
    with pytest.raises(PlanningError, match="not the grasp's"):
        verify_phased_plan(grasp, other)
