"""Reorientation by rolling and gaiting (issue 20 item 2): small exact cases.

The scenario is examples/gait_four_finger_sphere.yaml (a ball held by four fingertips of the
16-joint hand, any three force closure).  About the palm's y axis the hand can roll the ball
(mode "object"); a full roll stops at the thumb's joint limit (found here with simulate
directly), so a goal 0.02 rad beyond it needs a gait step.  Orientations are checked with scipy's
Rotation, joint limits against the fingers' own limits, the gait phases against the arrays of
the roll's end (bit-identical).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dexkin._numerics import CLOSURE_TOL
from dexkin.app import build_scenario
from dexkin.exceptions import InvalidRotationError, PlanningError
from dexkin.io import load_scenario
from dexkin.planning.gait import GaitOptions
from dexkin.planning.phased_verify import verify_phased_plan
from dexkin.planning.phases import PhasedPlan
from dexkin.planning.reorient import (
    ReorientationError,
    ReorientOptions,
    orientation_error,
    plan_reorientation,
)
from dexkin.trajectory import SimulationOptions, simulate

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TOL = ReorientOptions().tolerance


@pytest.fixture(scope="module")
def scene():  # type: ignore[no-untyped-def]
    built = build_scenario(load_scenario(EXAMPLES / "gait_four_finger_sphere.yaml"))
    return built.grasp, built.state


def _angle_to(R: np.ndarray, rotvec: list[float]) -> float:
    """Independent orientation error (scipy): angle of R_goalᵀ R."""
    return float((Rotation.from_rotvec(rotvec).inv() * Rotation.from_matrix(R)).magnitude())


def _within_limits(grasp, theta: np.ndarray) -> bool:  # type: ignore[no-untyped-def]
    lim = np.concatenate([f.joint_limits for f in grasp.fingers])
    return bool(np.all((theta >= lim[:, 0]) & (theta <= lim[:, 1])))


def test_orientation_error_is_scipys() -> None:
    rng = np.random.default_rng(3)
    for _ in range(5):
        a, b = Rotation.random(random_state=rng), Rotation.random(random_state=rng)
        w = orientation_error(a.as_matrix(), b.as_matrix())
        assert np.allclose(Rotation.from_rotvec(w).as_matrix(), (a.inv() * b).as_matrix(),
                           atol=1e-12)


def test_start_meets_goal_no_phase(scene) -> None:  # type: ignore[no-untyped-def]
    grasp, state = scene
    R0 = state.object_pose[:3, :3]
    plan, rep = plan_reorientation(grasp, state, R0)
    assert plan is None and rep.phases == () and rep.final_error == rep.start_error == 0.0
    near = Rotation.from_matrix(R0).as_rotvec() + [0.0, 0.3 * TOL, 0.0]
    plan, rep = plan_reorientation(grasp, state, near)  # a rotation vector within tolerance
    assert plan is None and rep.start_error == pytest.approx(_angle_to(R0, list(near)))


def test_one_roll_phase(scene) -> None:  # type: ignore[no-untyped-def]
    grasp, state = scene
    goal = [0.0, 0.1, 0.0]
    plan, rep = plan_reorientation(grasp, state, goal)
    assert plan is not None and [p.kind for p in plan.phases] == ["roll"]
    s = plan.samples[-1]
    assert _angle_to(s.object_pose[-1, :3, :3], goal) <= TOL
    assert np.allclose(s.object_pose[:, :3, 3], state.object_pose[:3, 3], atol=1e-6)
    assert _within_limits(grasp, s.theta)
    assert rep.min_margin is not None and rep.min_margin > 0
    assert rep.closure_residual <= CLOSURE_TOL
    assert rep.rolls[0]["ended"] == "goal"


def _full_roll(grasp, state, angle: float):  # type: ignore[no-untyped-def]
    """One roll of ``angle`` about y at unit rate, as the planner's first attempt runs it."""
    return simulate(grasp, state, "object", np.array([0, 0, 0, 0, 1.0, 0]), angle,
                    options=SimulationOptions(steps=20, check_force_closure=True))


@pytest.fixture(scope="module")
def gaited(scene):  # type: ignore[no-untyped-def]
    """A goal 0.02 rad beyond what the first (cut) roll reaches."""
    grasp, state = scene
    tr = _full_roll(grasp, state, 0.5)  # max_step 0.5, 40 steps per rad
    assert tr.stopped_early is not None and tr.stopped_early.kind == "joint_limit"
    stall = ReorientOptions().backoff * float(tr.stopped_early.time)
    goal = [0.0, stall + 0.02, 0.0]
    return goal, stall, *plan_reorientation(grasp, state, goal)


def test_the_goal_needs_a_gait_step(scene, gaited) -> None:  # type: ignore[no-untyped-def]
    grasp, state = scene
    goal, stall, plan, rep = gaited
    # one roll of the whole rotation stops at a joint limit before the goal
    tr = _full_roll(grasp, state, goal[1])
    assert tr.stopped_early is not None and tr.stopped_early.kind == "joint_limit"
    assert tr.t[-1] < goal[1]
    kinds = [p.kind for p in plan.phases]
    assert kinds == ["roll", "lift", "move", "place", "roll"]
    assert rep.rolls[0]["ended"].startswith("joint_limit")
    assert rep.rolls[0]["rotation"] == pytest.approx(stall, abs=1e-6)  # event located
    assert _angle_to(plan.samples[0].object_pose[-1, :3, :3], [0, stall, 0]) < 1e-6
    assert _angle_to(plan.samples[-1].object_pose[-1, :3, :3], goal) <= TOL
    assert rep.final_error <= TOL and rep.min_margin is not None and rep.min_margin > 0
    for s in plan.samples:
        assert _within_limits(grasp, s.theta)
    ver = verify_phased_plan(grasp, plan, every=1)  # every sample, from the samples alone
    assert ver.success, ver.reason
    assert rep.min_margin == pytest.approx(min(c.min_margin for c in ver.phases), rel=1e-9)
    assert len(rep.verification) == 5


def test_gait_phases_keep_object_and_other_fingers(scene, gaited) -> None:  # type: ignore[no-untyped-def]
    grasp, _ = scene
    _, _, plan, _ = gaited
    end = plan.samples[0]
    finger = plan.phases[1].finger
    i = [f.name for f in grasp.fingers].index(finger)
    offsets = np.cumsum([0] + [f.dof for f in grasp.fingers])
    others = np.ones(offsets[-1], dtype=bool)
    others[offsets[i]:offsets[i + 1]] = False
    for s in plan.samples[1:4]:
        assert np.array_equal(s.object_pose, np.broadcast_to(end.object_pose[-1],
                                                             s.object_pose.shape))
        assert np.array_equal(s.theta[:, others],
                              np.broadcast_to(end.theta[-1, others], s.theta[:, others].shape))
    for a, b in zip(plan.phases, plan.phases[1:], strict=False):
        assert a.t_end == b.t_start


def test_plan_file_round_trip(gaited, tmp_path) -> None:  # type: ignore[no-untyped-def]
    _, _, plan, _ = gaited
    back = PhasedPlan.load(plan.save(tmp_path / "p.npz"))
    assert [p.kind for p in back.phases] == [p.kind for p in plan.phases]
    assert np.array_equal(back.samples[-1].object_pose, plan.samples[-1].object_pose)


def test_budget_exhausted_reports_error(scene) -> None:  # type: ignore[no-untyped-def]
    grasp, state = scene
    goal = [0.0, 0.5, 0.0]
    with pytest.raises(ReorientationError, match="phase budget") as ei:
        plan_reorientation(grasp, state, goal, options=ReorientOptions(max_phases=1))
    e = ei.value
    assert e.plan is not None and [p.kind for p in e.plan.phases] == ["roll"]
    reached = _angle_to(e.plan.samples[-1].object_pose[-1, :3, :3], goal)
    assert e.angle_error == pytest.approx(reached, abs=1e-9) and reached > 0.2
    assert f"{reached:.4g} rad" in str(e)


def test_bad_goal(scene) -> None:  # type: ignore[no-untyped-def]
    grasp, state = scene
    with pytest.raises(PlanningError, match="goal_rotation"):
        plan_reorientation(grasp, state, [1.0, 2.0])
    with pytest.raises(InvalidRotationError, match="det = -1"):
        plan_reorientation(grasp, state, np.diag([1.0, 1.0, -1.0]))


@pytest.mark.slow
def test_a_goal_beyond_the_gaits_reports_the_stall(scene) -> None:  # type: ignore[no-untyped-def]
    """0.5 rad about y with the gait steps' nearest pre-place solutions: rolls and gait steps
    until every finger has stepped without a roll moving; the error names the stall and the
    error reached (checked against the plan's last sample)."""
    grasp, state = scene
    goal = [0.0, 0.5, 0.0]
    nearest = ReorientOptions(gait=GaitOptions(prefer="nearest"))
    with pytest.raises(ReorientationError, match="no gait step was possible") as ei:
        plan_reorientation(grasp, state, goal, options=nearest)
    e = ei.value
    assert e.plan is not None and "lift" in [p.kind for p in e.plan.phases]
    assert e.angle_error == pytest.approx(
        _angle_to(e.plan.samples[-1].object_pose[-1, :3, :3], goal), abs=1e-9)
    assert e.angle_error > 0.1


@pytest.mark.slow
def test_centred_gait_steps_reach_what_nearest_cannot(scene) -> None:  # type: ignore[no-untyped-def]
    """The same 0.5 rad goal with the default (centred) gait steps: reached within the default
    budgets, checked against scipy and from the plan's samples alone (the option itself, the
    centred pre-place configuration against the nearest, in test_gait_prefer.py)."""
    grasp, state = scene
    goal = [0.0, 0.5, 0.0]
    assert ReorientOptions().gait.prefer == "centred"
    plan, rep = plan_reorientation(grasp, state, goal)
    assert plan is not None and len(rep.gaits) >= 1
    assert _angle_to(plan.samples[-1].object_pose[-1, :3, :3], goal) <= TOL
    for s in plan.samples:
        assert _within_limits(grasp, s.theta)
    ver = verify_phased_plan(grasp, plan, every=2)
    assert ver.success, ver.reason


def test_time_budget_exhausted(scene) -> None:  # type: ignore[no-untyped-def]
    grasp, state = scene
    with pytest.raises(ReorientationError, match="time limit") as ei:
        plan_reorientation(grasp, state, [0.0, 0.1, 0.0],
                           options=ReorientOptions(time_limit=1e-9))
    assert ei.value.plan is None
    assert ei.value.angle_error == pytest.approx(_angle_to(state.object_pose[:3, :3],
                                                           [0.0, 0.1, 0.0]), abs=1e-12)


def test_a_roll_failing_its_verification_is_reported(scene) -> None:  # type: ignore[no-untyped-def]
    """An intermediate tolerance below the integration's accuracy: the independent run's goal
    error exceeds it, and the failure names it (no phase accepted)."""
    grasp, state = scene
    with pytest.raises(ReorientationError, match="failed its verification") as ei:
        plan_reorientation(grasp, state, [0.0, 0.1, 0.0],
                           options=ReorientOptions(intermediate_tol=1e-15))
    assert ei.value.plan is None and "error" in str(ei.value)


@pytest.mark.slow
def test_many_gait_steps_reach_the_goal(scene) -> None:  # type: ignore[no-untyped-def]
    """-0.3 rad about y: the thumb limits every roll; rolls and thumb steps alternate until
    the goal is met (within tolerance, against scipy), the whole plan checked from its samples."""
    grasp, state = scene
    goal = [0.0, -0.3, 0.0]
    plan, rep = plan_reorientation(grasp, state, goal, options=ReorientOptions(max_phases=80))
    kinds = [p.kind for p in plan.phases]
    assert kinds[0] == kinds[-1] == "roll" and kinds.count("lift") == len(rep.gaits) >= 2
    for i, k in enumerate(kinds):
        if k == "lift":
            assert kinds[i:i + 3] == ["lift", "move", "place"]
            before = plan.samples[i - 1].object_pose[-1]
            for s in plan.samples[i:i + 3]:
                assert np.array_equal(s.object_pose, np.broadcast_to(before, s.object_pose.shape))
    assert _angle_to(plan.samples[-1].object_pose[-1, :3, :3], goal) <= TOL
    ver = verify_phased_plan(grasp, plan, every=4)
    assert ver.success, ver.reason
