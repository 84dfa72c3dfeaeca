"""Ball rolled purely on a fixed plane: closed-form rolls, holonomy of loops, planned goals."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from dexkin.lie import se3, so3
from dexkin.planning.ball_plane import plan_ball_on_plane, roll, triangle_loop
from dexkin.planning.goal import Goal, PlanningError, Tolerance
from dexkin.planning.plan import Plan, simulate_plan
from dexkin.planning.verify import verify_plan
from trajectory.test_simulate import ball_on_table


def _plan_of(moves, goal):
    return Plan("grasp_adjustment", tuple((float(i), np.asarray(m)) for i, m in enumerate(moves)),
                1.0, "table_velocity", "bump", 40, 0.3, goal, "test")


def test_a_straight_roll_turns_the_ball_by_d_over_rho_about_n_cross_e() -> None:
    """docs/references.md §5: rolling a distance d along e turns the ball by d/ρ about n × e;
    checked against simulate (contact rates from the state), not against roll() alone."""
    rho = 0.5
    g, st = ball_on_table(rho, 0.3)
    D = np.array([0.3, -0.4])
    tr = simulate_plan(g, st, _plan_of([D], Goal(object_pose=st.object_pose)))
    R0, p0 = st.object_pose[:3, :3], st.object_pose[:2, 3]
    expected = so3.exp(np.cross([0, 0, 1], [D[0], D[1], 0]) / np.linalg.norm(D) * 0.5 / rho)
    assert np.allclose(tr.object_pose[-1][:3, :3], expected @ R0, atol=1e-9)
    assert np.allclose(tr.object_pose[-1][:2, 3], p0 + D, atol=1e-9)
    R, p = roll(R0, p0, D, rho)
    assert np.allclose(R, expected @ R0) and np.allclose(p, p0 + D)


@pytest.mark.parametrize("theta", [0.3, 0.9, 1.4])
def test_a_closed_loop_on_the_ball_turns_it_by_area_over_rho_squared(theta) -> None:
    """Right isosceles geodesic triangle: the contact returns to the same material point and
    the ball turns about the normal by A/ρ², with A the enclosed area computed independently
    (Van Oosterom–Strackee solid angle of the three vertices); measured on simulate's run."""
    rho = 0.7
    g, st = ball_on_table(rho, 0.2)
    R0, p0 = st.object_pose[:3, :3], st.object_pose[:2, 3]
    legs, R1, _ = triangle_loop(R0, p0, theta, np.array([1.0, 0.0]), 1.0, rho)
    tr = simulate_plan(g, st, _plan_of(legs, Goal(object_pose=st.object_pose)))
    R_end = tr.object_pose[-1][:3, :3]
    assert np.allclose(R_end, R1, atol=1e-6)  # 40 RKMK4 steps per leg
    # contact back at the same material point of the ball
    down = np.array([0.0, 0.0, -1.0])
    assert np.allclose(R_end.T @ down, R0.T @ down, atol=1e-6)
    Rz = R_end @ R0.T
    assert np.allclose(Rz[:, 2], [0, 0, 1], atol=1e-6)  # a turn about the normal
    turn = math.atan2(Rz[1, 0], Rz[0, 0])
    # vertices (body points at the start of each leg), solid angle Ω = A/ρ²
    verts, R = [], R0
    for D in legs:
        verts.append(R.T @ down)
        R, _ = roll(R, np.zeros(2), D, rho)
    a, b, c = verts
    omega = 2 * math.atan2(abs(a @ np.cross(b, c)), 1 + a @ b + b @ c + c @ a)
    assert abs(turn) == pytest.approx(omega, abs=1e-6)
    assert abs(turn) == pytest.approx(2 * math.atan(math.tan(theta / 2) ** 2), abs=1e-6)  # Girard


def _random_pose(rng, rho):
    R = so3.exp(rng.normal(size=3) * 1.5)
    return se3.from_rotation_translation(R, [*rng.uniform(-2.5, 2.5, 2), rho])


@pytest.mark.slow
@pytest.mark.parametrize("seed", [2])
def test_planned_pose_goals_are_reached_when_reintegrated(seed) -> None:
    """Position, contact point and holonomy at once, to 1e-6 relative, verified by a fresh
    run with twice the steps."""
    rho = 0.5
    g, st = ball_on_table(rho, 0.4)
    goal = Goal(object_pose=_random_pose(np.random.default_rng(seed), rho))
    plan = plan_ball_on_plane(g, st, goal, simulate=False)
    assert plan.info["closed_form_error"] < 1e-12
    v = verify_plan(g, st, plan)
    assert v.success, v.reason
    assert v.position_error < 1e-6 * rho and v.angle_error < 1e-6
    assert v.closure_residual < 1e-10 and v.max_slip < 1e-2


def test_contact_goal_near_the_pole_of_the_ball_chart() -> None:
    """Goal α_o near the chart's pole: simulate switches charts on the way, the contact rates
    computed from the state do not care; the turn about the normal is left free."""
    rho = 0.5
    g, st = ball_on_table(rho, 0.0)
    goal = Goal(contacts=[np.array([1.45, 2.0])])
    plan = plan_ball_on_plane(g, st, goal)
    assert plan.info["loops"] == 0 and plan.info["circles"] == 0
    assert any(e.kind == "chart_switch" for e in plan.trajectory.events)
    v = verify_plan(g, st, plan)
    assert v.success, v.reason
    assert v.contact_errors[0] < 1e-6 * rho


def test_contact_goals_on_ball_and_table() -> None:
    """α_o on the ball and α_f on the table (full circles for the translation); coarse steps
    and a matching tolerance to keep the test fast."""
    rho = 0.5
    g, st = ball_on_table(rho, 0.0)
    goal = Goal(contacts=[np.array([0.7, 2.0])], contacts_f=[np.array([1.0, -0.7])],
                tolerance=Tolerance(1e-4, 1e-4, 1e-4))
    plan = plan_ball_on_plane(g, st, goal, steps_per_segment=12, simulate=False)
    assert plan.info["circles"] == 2
    v = verify_plan(g, st, plan)
    assert v.success, v.reason
    assert v.contact_errors[0] < 1e-4 * rho and v.finger_contact_errors[0] < 1e-4 * rho


def test_plan_file_round_trip_and_refusal(tmp_path) -> None:
    rho = 0.5
    g, st = ball_on_table(rho, 0.4)
    goal = Goal(contacts=[np.array([0.1, 0.3])])
    plan = plan_ball_on_plane(g, st, goal, steps_per_segment=8)
    path = plan.save(tmp_path / "plan.npz")
    back = Plan.load(path)
    assert back.planner == "ball_on_plane" and len(back.segments) == len(plan.segments)
    assert np.allclose(back.segments[0][1], plan.segments[0][1])
    assert np.allclose(back.goal.contacts[0], [0.1, 0.3])
    assert np.allclose(back.trajectory.object_pose, plan.trajectory.object_pose)
    with pytest.raises(Exception, match="refusing to overwrite"):
        plan.save(path)
    # A plan file whose mode is not a simulate mode is refused when read (file contents are data).
    bad = replace(plan, mode="teleport")  # type: ignore[arg-type]
    with pytest.raises(PlanningError, match=r"the plan's mode must be one of .*got 'teleport'"):
        Plan.load(bad.save(tmp_path / "bad.npz"))


def test_goal_off_the_table_is_refused() -> None:
    g, st = ball_on_table(0.5, 0.4)
    with pytest.raises(PlanningError, match="does not rest on the table"):
        plan_ball_on_plane(g, st, Goal(object_pose=se3.from_rotation_translation(
            np.eye(3), [0, 0, 0.7])))
