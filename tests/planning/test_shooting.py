"""The general shooting planner on the shipped three-finger hand (hard fingertips on a ball)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dexkin.app import build_scenario
from dexkin.fingers import FreeFinger
from dexkin.grasp import Grasp, SurfaceContact
from dexkin.io import load_scenario
from dexkin.planning import Goal, PlanningError, Tolerance, verify_plan
from dexkin.planning.plan import Plan, simulate_plan
from dexkin.planning.shooting import (
    ShootingOptions,
    ShootingSystem,
    is_shooting_grasp,
    plan_shooting,
    sample_reachable_goal,
)
from dexkin.surfaces import Sphere

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TOL = Tolerance(1e-5, 1e-5, 1e-5)


@pytest.fixture(scope="module")
def hand():
    b = build_scenario(load_scenario(EXAMPLES / "hand_three_finger_rolling.yaml"))
    return b.grasp, b.state


def test_batched_rollout_equals_the_reference_simulation(hand):
    grasp, state = hand
    sysm = ShootingSystem(grasp)
    th0, g0, e0 = sysm.cg.state_arrays(state)
    W = 0.3 * np.random.default_rng(1).standard_normal((1, 3, grasp.n))
    p = Plan("projected_joint", tuple((float(i), W[0, i]) for i in range(3)), 1.0, "native",
             "bump", 16, 0.3, Goal(object_pose=g0), "test")
    diffs = []
    for steps in (16, 32):
        r = sysm.rollout(th0, g0, e0, W, steps)
        tr = simulate_plan(grasp, state, p, refine=steps // 16)
        assert not tr.events
        diffs.append(max(np.abs(tr.object_pose[-1] - r.g[0, -1]).max(),
                         np.abs(tr.theta[-1] - r.th[0, -1]).max(),
                         np.abs(tr.eta[-1] - r.eta[0, -1]).max()))
    # Both are 4th-order integrations of one system: they meet as the steps shrink.
    assert diffs[1] < 1e-7
    assert diffs[1] < diffs[0] / 8


@pytest.mark.slow
def test_full_goal_is_reached_and_verified_independently(hand):
    grasp, state = hand
    goal = sample_reachable_goal(grasp, state, np.random.default_rng(0), kind="full",
                                 tolerance=TOL)
    assert goal.object_pose is not None and all(a is not None for a in goal.contacts)
    plan = plan_shooting(grasp, state, goal, segments=4, restarts=4)
    assert plan.planner == "shooting" and plan.mode == "projected_joint"
    v = verify_plan(grasp, state, plan)
    assert v.success, v.reason
    assert v.position_error <= TOL.position * v.length
    assert v.angle_error <= TOL.angle
    assert max(v.contact_errors) <= TOL.contact * v.length
    # Force closure was kept along the whole independent run, above the planner's bound.
    assert v.min_margin > plan.info["margin_bound"] > 0
    assert v.closure_residual < 1e-9


@pytest.mark.slow
def test_object_goal_keeps_the_grasp_with_the_free_contacts(hand):
    grasp, state = hand
    goal = sample_reachable_goal(grasp, state, np.random.default_rng(0), kind="object",
                                 tolerance=TOL, scale=0.4)
    moved = {}
    for cost in ("none", "keep"):
        # without the path-length cost, which also shortens the contacts' wandering (its own
        # test: test_the_path_cost_shortens_the_objects_path), so that "keep" alone is measured
        plan = plan_shooting(grasp, state, goal, segments=4, restarts=4, grasp_cost=cost,
                             grasp_iterations=3, path_cost=False)
        v = verify_plan(grasp, state, plan)
        assert v.success, v.reason
        tr = v.trajectory
        pts = [grasp.pair(k).object_surface.point(tr.eta[-1][k, :2]) for k in range(grasp.m)]
        pts0 = [grasp.pair(k).object_surface.point(state.eta[k, :2]) for k in range(grasp.m)]
        moved[cost] = max(np.linalg.norm(a - b) for a, b in zip(pts, pts0, strict=True))
    # Without the secondary objective the contacts wander; "keep" brings them back.
    assert moved["keep"] < 0.5 * moved["none"]


def test_a_goal_it_cannot_reach_is_reported_with_the_best_errors(hand):
    grasp, state = hand
    far = state.object_pose.copy()
    far[:3, 3] += [0.5, 0.0, 0.0]  # 20 object radii away: the fingers cannot follow
    with pytest.raises(PlanningError, match=r"did not converge.*best errors"):
        plan_shooting(grasp, state, Goal(object_pose=far, tolerance=TOL), restarts=1,
                      max_iterations=3)


def test_options_and_grasps_are_checked(hand):
    grasp, state = hand
    with pytest.raises(PlanningError, match="unknown shooting option"):
        plan_shooting(grasp, state, Goal(object_pose=state.object_pose), bogus=1)
    with pytest.raises(PlanningError, match="grasp_cost must be one of"):
        ShootingOptions(grasp_cost="better")
    with pytest.raises(PlanningError, match="segments must be a positive integer"):
        ShootingOptions(segments=0)
    with pytest.raises(PlanningError, match=r"need 0 < converge <= accept <= 0\.7"):
        ShootingOptions(converge=0.2, accept=0.1)
    free = Grasp([FreeFinger("a"), FreeFinger("b")],
                 [SurfaceContact(f, "pure_rolling", surface=Sphere(0.2)) for f in ("a", "b")],
                 object_surface=Sphere(1.0))
    assert is_shooting_grasp(grasp) and not is_shooting_grasp(free)
    with pytest.raises(PlanningError, match="serial-chain fingers"):
        ShootingSystem(free)


def test_plan_picks_shooting_and_reports_a_direction_beyond_the_bracket_depth(hand):
    """`plan` routes the articulated hand to the shooting planner; its reachability test grows
    the bracket depth and reports a goal outside the span at the deepest depth allowed as
    unreachable, with the ranks: at depth 2 the brackets span 11 of the 12 closure-compatible
    directions, and a sampled full goal has a component along the missing one."""
    from dexkin.planning import UnreachableGoalError, check_reachable, select_planner
    from dexkin.planning import plan as plan_goal

    grasp, state = hand
    assert select_planner(grasp, state) == "shooting"
    goal = sample_reachable_goal(grasp, state, np.random.default_rng(0), kind="full",
                                 tolerance=TOL)
    lines: list[str] = []
    with pytest.raises(UnreachableGoalError,
                       match=r"Lie-bracket rank 11 of 12.*depth 2.*outside the reachable span"):
        plan_goal(grasp, state, goal, reachability_depth=2, progress=lines.append)
    assert lines == [lines[0]] and "depth 2: rank 11 of 12, goal not in the span" in lines[0]
    with pytest.raises(PlanningError, match="reachability_depth must be a positive integer"):
        check_reachable(grasp, state, goal, depth=0)


def test_path_rows_are_the_objects_motion_over_each_step(hand):
    """Row blocks of ShootingProblem.path_rows against rotation angles from the trace and
    displacements of the rolled-out poses (√S times each)."""
    from dexkin.planning.shooting_solver import build_problem, evaluate

    grasp, state = hand
    pb = build_problem(grasp, state, Goal(object_pose=state.object_pose), ShootingOptions())
    W = 0.3 * np.random.default_rng(2).standard_normal((2, 3, grasp.n))
    ev = evaluate(pb, W, 4, fc=False)
    g = ev.roll.g
    S = g.shape[1] - 1
    rows = ev.path.reshape(2, S, 6) / np.sqrt(S)
    for b in range(2):
        for j in range(S):
            Rrel = g[b, j, :3, :3].T @ g[b, j + 1, :3, :3]
            angle = np.arccos(np.clip((np.trace(Rrel) - 1.0) / 2.0, -1.0, 1.0))
            assert abs(np.linalg.norm(rows[b, j, :3]) - angle) < 1e-9
            d = np.linalg.norm(g[b, j + 1, :3, 3] - g[b, j, :3, 3]) / pb.L
            assert abs(np.linalg.norm(rows[b, j, 3:]) - d) < 1e-12
    assert np.abs(rows).max() > 1e-3  # the object moved
    off = build_problem(grasp, state, Goal(object_pose=state.object_pose),
                        ShootingOptions(path_cost=False))
    assert evaluate(off, W, 4, fc=False).path is None
    with pytest.raises(PlanningError, match="path_cost must be True or False"):
        ShootingOptions(path_cost=1)  # type: ignore[arg-type]


@pytest.mark.slow
def test_the_path_cost_shortens_the_objects_path(hand):
    """The benchmark's second 3-finger goal: with the path cost the verified run turns the ball
    less on the way (4.8x its net rotation without the cost, 2.5x with it, when measured)."""
    grasp, state = hand
    rng = np.random.default_rng(0)
    sample_reachable_goal(grasp, state, rng, kind="full", tolerance=TOL)
    goal = sample_reachable_goal(grasp, state, rng, kind="full", tolerance=TOL)
    paths = []
    for on in (False, True):
        p = plan_shooting(grasp, state, goal, simulate=False, path_cost=on)
        v = verify_plan(grasp, state, p)
        assert v.success, v.reason
        paths.append(v.object_path)
    assert paths[1].rotation < 0.8 * paths[0].rotation
    assert paths[1].ratios()[0] < paths[0].ratios()[0]


def test_rollout_from_a_base_equals_the_full_rollout(hand):
    """Rows that start at a later segment from the base trajectory (the Jacobian's
    perturbations) give the samples of integrating them from the start."""
    grasp, state = hand
    sysm = ShootingSystem(grasp)
    th0, g0, e0 = sysm.cg.state_arrays(state)
    rng = np.random.default_rng(3)
    W0 = 0.3 * rng.standard_normal((1, 3, grasp.n))
    W = np.repeat(W0, 3, axis=0)
    W[1, 1:] += 0.05 * rng.standard_normal((2, grasp.n))
    W[2, 2] += 0.05 * rng.standard_normal(grasp.n)
    base = sysm.rollout(th0, g0, e0, W0, 4)
    part = sysm.rollout(th0, g0, e0, W, 4, base=base, first=np.array([0, 1, 2]))
    full = sysm.rollout(th0, g0, e0, W, 4)
    for a, b in zip(part, full, strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-13)
    assert np.abs(full.g[1, -1] - full.g[0, -1]).max() > 1e-3  # the rows differ
    with pytest.raises(PlanningError, match="base trajectory of the same steps"):
        sysm.rollout(th0, g0, e0, W, 5, base=base, first=np.array([0, 1, 2]))
