"""Two free fingertips rolling a ball: object pose and contact points planned at once."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.fingers import FreeFinger
from dexkin.grasp import Friction, Grasp, SurfaceContact
from dexkin.lie import se3
from dexkin.planning.goal import Goal, PlanningError, Tolerance
from dexkin.planning.manipulable import plan_manipulable
from dexkin.planning.planner import plan, select_planner
from dexkin.planning.verify import state_at, verify_plan
from dexkin.stability import force_closure
from dexkin.surfaces import Sphere
from helpers import two_fingertip_ball


def test_object_pose_and_both_contacts_reach_their_goals() -> None:
    g, st = two_fingertip_ball()
    assert select_planner(g, st) == "manipulable"
    goal = Goal(object_pose=se3.exp(np.array([0.3, -0.2, 0.5, 0.8, -0.4, 1.1])),
                contacts=[np.array([0.6, -1.0]), np.array([-0.5, 2.0])])
    p = plan(g, st, goal, simulate=False)
    v = verify_plan(g, st, p)
    assert v.success, v.reason
    assert v.position_error < 1e-6 and v.angle_error < 1e-6
    assert max(v.contact_errors) < 1e-6
    assert v.max_slip < 1e-2 and v.closure_residual < 1e-10
    # the fingertips followed: contact points coincide on both bodies at the end (closure)
    assert v.trajectory.closure_residual[-1] < 1e-10


def test_contact_only_goal_keeps_the_object_still() -> None:
    g, st = two_fingertip_ball()
    goal = Goal(contacts=[None, np.array([0.3, 2.9])])
    p = plan_manipulable(g, st, goal, simulate=False)
    v = verify_plan(g, st, p, goal=Goal(object_pose=st.object_pose, contacts=goal.contacts))
    assert v.success, v.reason


def _friction_ball(eta):
    fr = Friction(0.5, torsional=0.02)
    fingers = [FreeFinger("left"), FreeFinger("right")]
    contacts = [SurfaceContact(f, "pure_rolling", surface=Sphere(0.2), friction=fr)
                for f in ("left", "right")]
    g = Grasp(fingers, contacts, object_surface=Sphere(1.0))
    return g, g.state(np.eye(4), eta=np.asarray(eta, float))


def test_force_closure_is_kept_along_a_plan_with_friction() -> None:
    """Antipodal contacts moved to antipodal contacts: force closure holds at every sample of
    the plan's run and of the independent run."""
    g, st = _friction_ball([[0.1, 0.0, 0.0, 0.0, 0.0], [-0.1, np.pi, 0.0, 0.0, 0.3]])
    goal = Goal(object_pose=se3.exp(np.array([0.2, 0.0, -0.1, 0.0, 0.3, 0.2])),
                contacts=[np.array([0.3, 0.4]), np.array([-0.3, np.pi + 0.4])],
                tolerance=Tolerance(1e-5, 1e-5, 1e-5))
    p = plan_manipulable(g, st, goal, steps_per_segment=30)
    tr = p.trajectory
    margins = [float(force_closure(gg.kinematics(s)).margin)
               for gg, s in (state_at(g, tr, i) for i in range(0, len(tr), 5))]
    assert min(margins) > 0
    v = verify_plan(g, st, p)
    assert v.success, v.reason
    assert v.min_margin is not None and v.min_margin > 0


def test_a_goal_that_loses_force_closure_is_refused() -> None:
    g, st = _friction_ball([[0.1, 0.0, 0.0, 0.0, 0.0], [-0.1, np.pi, 0.0, 0.0, 0.3]])
    goal = Goal(contacts=[np.array([0.0, 0.0]), np.array([0.0, 1.0])])  # not force closure
    with pytest.raises(PlanningError, match="force_closure_lost"):
        plan_manipulable(g, st, goal, steps_per_segment=10)


def test_batched_watch_gives_the_run_of_the_force_closure_event() -> None:
    """The plan's run (events off, margins of all samples batched) is the run with the event."""
    from dexkin.planning.plan import simulate_plan

    g, st = _friction_ball([[0.1, 0.0, 0.0, 0.0, 0.0], [-0.1, np.pi, 0.0, 0.0, 0.3]])
    goal = Goal(object_pose=se3.exp(np.array([0.2, 0.0, -0.1, 0.0, 0.3, 0.2])),
                contacts=[np.array([0.3, 0.4]), np.array([-0.3, np.pi + 0.4])])
    p = plan_manipulable(g, st, goal, steps_per_segment=12)
    assert p.info["ordering"] == "straight"
    ref = simulate_plan(g, st, p, check_force_closure=True)  # the run with the event
    assert ref.stopped_early is None and not ref.events
    for key in ("t", "object_pose", "tip_pose", "eta", "theta"):
        np.testing.assert_array_equal(getattr(p.trajectory, key), getattr(ref, key))


def test_sample_closure_equals_force_closure_per_state() -> None:
    from dexkin.planning.verify import sample_closure

    g, st = _friction_ball([[0.1, 0.0, 0.0, 0.0, 0.0], [-0.1, np.pi, 0.0, 0.0, 0.3]])
    from dexkin.planning.plan import Plan, simulate_plan

    goal = Goal(contacts=[np.array([0.0, 0.0]), np.array([0.0, 1.0])])  # loses closure
    rates = np.concatenate([goal.alpha_o(k) - st.eta[k, :2] for k in range(g.m)])
    p = Plan(mode="dextrous", segments=((0.0, np.concatenate([np.zeros(6), rates])),),
             segment_duration=1.0, input_kind="native", profile="constant",
             steps_per_segment=10, switch_margin=0.3, goal=goal, planner="manipulable")
    tr = simulate_plan(g, st, p)
    fc, margin = sample_closure(g, tr)
    ref = [force_closure(gg.kinematics(s)) for gg, s in (state_at(g, tr, i)
                                                         for i in range(len(tr)))]
    assert fc.tolist() == [bool(r.force_closure) for r in ref]
    assert not fc.all() and fc.any()  # both verdicts occur along the run
    np.testing.assert_allclose(margin, [float(r.margin) for r in ref], rtol=0, atol=1e-9)
