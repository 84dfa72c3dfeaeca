"""A ball between a table and a flat finger, and a ball between two flat fingertips (the two
experiments of the paper's companion): planned goals reached when re-integrated independently,
force closure kept, the finger kept above the ball, conflicting goal components reported."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexkin.contact import ContactPair
from dexkin.fingers import FreeFinger, SerialChain
from dexkin.grasp import Friction, Grasp, SurfaceContact
from dexkin.lie import se3, so3
from dexkin.planning import (
    Goal,
    Plan,
    PlanningError,
    Tolerance,
    UnreachableGoalError,
    plan,
    plan_inputs,
    reachability,
    select_planner,
)
from dexkin.planning.ball_plane import (
    FINGER_CAP,
    cap_loop,
    has_flat_finger,
    is_ball_on_plane,
    plan_ball_on_plane,
    roll,
)
from dexkin.planning.manipulable import plan_manipulable
from dexkin.planning.verify import verify_plan
from dexkin.surfaces import Plane, Sphere

RHO = 0.5
UP = np.array([0.0, 0.0, 1.0])


def sphere_alpha(b: np.ndarray) -> np.ndarray:
    """(u, v) of the unit vector b on the Sphere chart."""
    return np.array([math.asin(float(b[2])), math.atan2(-b[1], b[0])])


def ball_under_flat_finger(mu: float | None = 0.8, off_top: float = 0.35):
    """A ball (ρ = 0.5) on a table at the palm origin, a flat free finger on it whose contact
    normal is ``off_top`` rad from the vertical; pure rolling, friction μ (None: none)."""
    fr = None if mu is None else Friction(mu, torsional=0.02)
    g = Grasp([SerialChain([], name="table"), FreeFinger("finger")],
              [SurfaceContact("table", "pure_rolling", surface=Plane(), friction=fr),
               SurfaceContact("finger", "pure_rolling", surface=Plane(), friction=fr)],
              object_surface=Sphere(RHO))
    eta0 = np.array([0.3, -0.4, 0.0, 0.0, 0.2])
    g_po = ContactPair(Sphere(RHO), Plane()).g_fo(eta0)
    n1 = so3.exp(np.array([off_top, 0.0, 0.0])) @ UP
    eta1 = np.r_[sphere_alpha(g_po[:3, :3].T @ n1), 0.1, -0.2, 0.4]
    return g, g.state(g_po, [np.zeros(0), None], eta=np.array([eta0, eta1]))


def _finger_normals_along(grasp, state, plan_: Plan) -> list[float]:
    """World z of the finger's contact normal (outward from the ball) after every segment,
    replayed with the closed-form rolls (ball by D, ball relative to the finger by E)."""
    g_ps = state.object_pose @ grasp.object_surface_pose
    R_b = g_ps[:3, :3]  # the table is the palm here
    kin = grasp.kinematics(state)
    R_r = (se3.inverse(kin.g_palm_link[1] @ grasp.contacts[1].surface_pose) @ g_ps)[:3, :3]
    out = []
    for _, s in plan_.segments:
        R_b, _ = roll(R_b, np.zeros(2), s[:2], RHO)
        R_r, _ = roll(R_r, np.zeros(2), s[2:], RHO)
        out.append(float((R_b @ R_r.T @ -UP)[2]))
    return out


def test_dispatch_and_shape_predicates() -> None:
    g, st = ball_under_flat_finger()
    assert is_ball_on_plane(g) and has_flat_finger(g) and select_planner(g, st) == "ball_on_plane"
    # a round fingertip on the ball: no constructive planner, and the table makes it
    # non-manipulable
    g2 = Grasp([SerialChain([], name="table"), FreeFinger("finger")],
               [SurfaceContact("table", "pure_rolling", surface=Plane()),
                SurfaceContact("finger", "pure_rolling", surface=Sphere(0.1))],
               object_surface=Sphere(RHO))
    assert not is_ball_on_plane(g2)


@pytest.mark.parametrize("seed", range(12))
def test_closed_form_plans_meet_random_goals_with_the_finger_above(seed) -> None:
    """No simulation: the plan's own closed-form composition meets random goals (ball pose,
    finger point on the ball within 60° of the top, and for odd seeds the finger-plane point)
    to rounding, and the finger's normal never leaves the 60° cap around the vertical."""
    g, st = ball_under_flat_finger()
    rng = np.random.default_rng(seed)
    R = so3.exp(rng.normal(size=3))
    pose = se3.from_rotation_translation(R, [*rng.uniform(-1.5, 1.5, 2), RHO])
    while True:
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        if n[2] > math.cos(math.radians(55)):
            break
    a_f = [None, rng.uniform(-2.0, 2.0, 2)] if seed % 2 else None
    goal = Goal(object_pose=pose, contacts=[None, sphere_alpha(R.T @ n)], contacts_f=a_f)
    p = plan_ball_on_plane(g, st, goal, simulate=False)
    assert p.info["closed_form_error"] < 1e-12
    assert (p.info["finger"]["cap_loops"] > 0) == (seed % 2 == 1)
    assert min(_finger_normals_along(g, st, p)) > math.cos(FINGER_CAP) - 1e-12
    assert all(v.shape == (4,) for _, v in p.segments)


def test_a_cap_loop_returns_the_contact_and_moves_it_on_the_plane() -> None:
    """Cap loop (closed form): back on the same material point, the ball turned about n only,
    a finger-plane gap that rotates with the starting direction β."""
    R0 = so3.exp(np.array([0.3, -0.2, 0.5]))
    legs, R1, p1 = cap_loop(R0, np.zeros(2), 0.9, 0.0, RHO)
    _, _, p2 = cap_loop(R0, np.zeros(2), 0.9, 0.7, RHO)
    assert len(legs) == 10
    assert np.allclose(R1.T @ -UP, R0.T @ -UP, atol=1e-13)
    assert np.allclose((R1 @ R0.T)[:, 2], UP, atol=1e-13)
    c, s = math.cos(0.7), math.sin(0.7)
    assert np.allclose(p2, np.array([[c, -s], [s, c]]) @ p1, atol=1e-13)
    assert np.linalg.norm(p1) > 0.2 * RHO


def test_pose_and_finger_point_goal_reached_when_reintegrated() -> None:
    """Ball pose and the finger's point on the ball near the chart's pole (the run switches
    contact 1's chart), with friction: 1e-6 relative in an independent run with twice the
    steps, force closure kept throughout, the finger above the ball."""
    g, st = ball_under_flat_finger()
    R0, p0 = st.object_pose[:3, :3], st.object_pose[:2, 3]
    R_g, p_g = roll(R0, p0, RHO * 1.5 * np.array([math.cos(2.88), math.sin(2.88)]), RHO)
    goal = Goal(object_pose=se3.from_rotation_translation(R_g, [*p_g, RHO]),
                contacts=[None, np.array([1.45, 2.62])])
    p = plan(g, st, goal, simulate=False)
    assert p.planner == "ball_on_plane" and p.input_kind == "table_velocity"
    v = verify_plan(g, st, p)
    assert v.success, v.reason
    assert v.position_error < 1e-6 * RHO and v.angle_error < 1e-6
    assert v.contact_errors[1] < 1e-6 * RHO
    assert v.min_margin is not None and v.min_margin > 0
    assert v.closure_residual < 1e-10 and v.max_slip < 1e-2
    assert any(e.kind == "chart_switch" and e.detail.startswith("contact 1")
               for e in v.events)
    assert v.trajectory.contact_normal[:, 1, 2].min() > math.cos(FINGER_CAP)


def test_finger_plane_goal_by_cap_loops_when_reintegrated() -> None:
    """α_f of the flat finger is reachable (the system is controllable): cap loops around the
    top move the contact on the finger plane; coarse steps and a matching tolerance keep the
    test fast.  Force closure holds (μ = 0.8, the finger within 60° of the top)."""
    g, st = ball_under_flat_finger()
    assert reachability(g, st, Goal(contacts_f=[None, [0.4, 0.1]])).reachable
    n_goal = so3.exp(np.array([0.0, -0.5, 0.0])) @ UP  # the ball does not move
    goal = Goal(contacts=[None, sphere_alpha(st.object_pose[:3, :3].T @ n_goal)],
                contacts_f=[None, np.array([0.4, 0.1])], tolerance=Tolerance(1e-4, 1e-4, 1e-4))
    p = plan(g, st, goal, steps_per_segment=10, simulate=False)
    assert p.info["finger"]["cap_loops"] == 1
    v = verify_plan(g, st, p)
    assert v.success, v.reason
    assert v.finger_contact_errors[1] < 1e-4 * RHO and v.contact_errors[1] < 1e-4 * RHO
    assert v.min_margin is not None and v.min_margin > 0
    assert v.trajectory.contact_normal[:, 1, 2].min() > math.cos(FINGER_CAP) - 1e-6


def test_table_contact_fixed_by_the_goal_pose_is_reported_unreachable() -> None:
    """The table contact follows from the ball's pose: a goal that fixes both and disagrees,
    or a pose off the table, is unreachable, with the reason."""
    g, st = ball_under_flat_finger()
    R = so3.exp(np.array([0.4, 0.2, 0.1]))
    pose = se3.from_rotation_translation(R, [0.3, 0.2, RHO])
    good = Goal(object_pose=pose, contacts=[sphere_alpha(R.T @ -UP), None],
                contacts_f=[[0.3, 0.2], None])
    assert reachability(g, st, good).reachable
    bad = Goal(object_pose=pose, contacts_f=[[0.3, 0.25], None])
    r = reachability(g, st, bad)
    assert not r.reachable
    assert "contact 0 (on the fixed body 'table') is fixed by the goal object pose" in r.reason
    assert "alpha_f there is [0.3, 0.2], 0.05 away" in r.reason
    with pytest.raises(UnreachableGoalError, match=r"0\.05 away from the goal's alpha_f"):
        plan(g, st, bad)
    with pytest.raises(UnreachableGoalError, match=r"alpha_o .* is fixed by the goal object pose"):
        plan_ball_on_plane(g, st, Goal(object_pose=pose, contacts=[[-0.5, 0.0], None]))
    off = Goal(object_pose=se3.from_rotation_translation(R, [0.3, 0.2, 0.7]))
    assert "apart from that body by 0.2" in reachability(g, st, off).reason
    with pytest.raises(UnreachableGoalError, match="does not rest on the table"):
        plan_ball_on_plane(g, st, off)


def test_table_velocity_values_need_one_displacement_per_contact() -> None:
    g, _ = ball_under_flat_finger()
    p = Plan("grasp_adjustment", ((0.0, np.zeros(2)),), 1.0, "table_velocity", "bump", 4, 0.3,
             Goal(contacts=[None, [0.0, 0.0]]), "test")
    with pytest.raises(PlanningError, match=r"one plane displacement \(2 numbers\) per contact "
                                            r"\(4\); got shape \(2,\)"):
        plan_inputs(g, p)


# ---------------------------------------------------------------------------- two flat tips
def two_flat_fingertips():
    fr = Friction(0.5, torsional=0.02)
    g = Grasp([FreeFinger("left"), FreeFinger("right")],
              [SurfaceContact(f, "pure_rolling", surface=Plane(), friction=fr)
               for f in ("left", "right")], object_surface=Sphere(1.0))
    eta = np.array([[0.1, 0.0, 0.2, 0.3, 0.0], [-0.1, np.pi, 0.1, -0.4, 0.7]])
    return g, g.state(np.eye(4), eta=eta)


def test_two_flat_fingertips_reach_pose_and_contacts_keeping_force_closure() -> None:
    """Antipodal contacts moved to antipodal contacts between two flat tips: 1e-6 in the
    independent run, force closure at every checked sample."""
    g, st = two_flat_fingertips()
    assert select_planner(g, st) == "manipulable"
    goal = Goal(object_pose=se3.exp(np.array([0.3, -0.2, 0.1, 0.5, -0.4, 0.6])),
                contacts=[np.array([0.4, 1.0]), np.array([-0.4, 1.0 + np.pi])])
    p = plan(g, st, goal, simulate=False)
    v = verify_plan(g, st, p)
    assert v.success, v.reason
    assert v.position_error < 1e-6 and v.angle_error < 1e-6 and max(v.contact_errors) < 1e-6
    assert v.min_margin is not None and v.min_margin > 0 and v.closure_residual < 1e-10


def test_manipulable_planner_refuses_finger_surface_goals() -> None:
    g, st = two_flat_fingertips()
    with pytest.raises(PlanningError, match=r"fixes alpha_f of contact\(s\) \[1\]"):
        plan_manipulable(g, st, Goal(contacts_f=[None, [0.1, 0.1]]))


def test_the_shipped_flat_finger_example_goal_is_planned_in_closed_form() -> None:
    """examples/plan_flat_finger.yaml with examples/goals/plan_flat_finger.yaml (the command in
    docs/planning.md): auto picks the constructive planner, whose composed closed form meets
    the goal (the plan's verification is the CLI's and is tested on other goals above)."""
    from pathlib import Path

    from dexkin.app import build_scenario
    from dexkin.app.plan import load_goal
    from dexkin.io import load_scenario
    from dexkin.planning import plan

    ex = Path(__file__).resolve().parents[2] / "examples"
    b = build_scenario(load_scenario(ex / "plan_flat_finger.yaml"))
    goal = load_goal(ex / "goals" / "plan_flat_finger.yaml").build()
    p = plan(b.grasp, b.state, goal, simulate=False)
    assert p.planner == "ball_on_plane" and p.trajectory is None
    assert p.info["closed_form_error"] < 1e-12
