"""The workspace check: the reach bound holds for every configuration, and far goals are refused."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from dexkin.app.plan import load_goal
from dexkin.app.scenario import build_scenario
from dexkin.io import load_scenario
from dexkin.lie import se3
from dexkin.planning import Goal, UnreachableGoalError, plan
from dexkin.planning.workspace import contact_reach, workspace_conflict

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
HANDS = ["hand_three_finger_sphere", "four_finger_ellipsoid", "hand_three_finger_rolling",
         "hand_four_finger_cylinder", "hand_four_finger_ellipsoid"]


def _built(name: str):  # type: ignore[no-untyped-def]
    return build_scenario(load_scenario(EXAMPLES / f"{name}.yaml"))


@pytest.mark.parametrize("name", HANDS)
def test_every_configuration_stays_within_the_reach_bound(name: str) -> None:
    """Sampled points of each contact's finger surface, over random configurations."""
    grasp = _built(name).grasp
    rng = np.random.default_rng(3)
    judged = 0
    for k, c in enumerate(grasp.contacts):
        reach = contact_reach(grasp, k)
        if reach is None:
            continue
        judged += 1
        fin = grasp.finger(c.finger)
        lim = np.clip(np.asarray(fin.joint_limits), -np.pi, np.pi)
        th = rng.uniform(lim[:, 0], lim[:, 1], (200, fin.dof))
        th[:20] = rng.uniform(-2 * np.pi, 2 * np.pi, (20, fin.dof))  # beyond the limits too
        g_pl = fin.forward_kinematics(th, c.link)  # (200, 4, 4)
        pts_s = c.surface.point(c.surface._sample_alphas(12))  # surface frame
        pts_l = se3.transform_points(c.surface_pose, pts_s)
        pts = se3.transform_points(g_pl[:, None], pts_l[None])  # (200, P, 3) palm frame
        d = np.linalg.norm(pts - reach.anchor_palm, axis=-1)
        assert d.max() <= reach.radius * (1 + 1e-12)
        assert d.max() >= 0.5 * reach.radius  # a bound of the right size, not a vacuous one
    assert judged == grasp.m  # every contact of these hands is judged


def test_a_goal_above_the_hand_is_refused_at_once() -> None:
    b = _built("hand_three_finger_rolling")
    goal = Goal(object_pose=se3.from_rotation_translation(np.eye(3), [0.0, 0.0, 0.20]))
    t0 = time.process_time()
    with pytest.raises(UnreachableGoalError, match=r"out of reach of finger 'f1' \(contact 0\): "
                                                   r"its origin would be 0\.2025 from .*"
                                                   r"\(workspace check\)"):
        plan(b.grasp, b.state, goal)
    assert time.process_time() - t0 < 1.0


@pytest.mark.parametrize("scenario, goal", [("hand_three_finger_rolling", "three_finger_rolling"),
                                            ("plan_flat_finger", "plan_flat_finger")])
def test_the_shipped_goals_and_start_states_are_within_reach(scenario: str, goal: str) -> None:
    b = _built(scenario)
    assert workspace_conflict(b.grasp, load_goal(EXAMPLES / "goals" / f"{goal}.yaml").build()) == ""
    assert workspace_conflict(b.grasp, Goal(object_pose=b.state.object_pose)) == ""


def test_unlimited_joints_revolute_bounded_prismatic_not_judged() -> None:
    """Continuous revolute joints need no limits for the bound; an unlimited slide has none."""
    import warnings

    from dexkin.fingers import Joint, SerialChain
    from dexkin.grasp import Grasp, SurfaceContact
    from dexkin.surfaces import Sphere

    tip = se3.from_rotation_translation(np.eye(3), [0, 0, 0.3])
    arm = SerialChain([Joint("revolute", [0, 0, 1], [0, 0, 0]),
                       Joint("revolute", [0, 1, 0], [0, 0, 0.1])], tip=tip, name="arm")
    slide = SerialChain([Joint("revolute", [0, 0, 1], [0, 0, 0]), Joint("prismatic", [0, 0, 1])],
                        tip=tip, name="slide")
    contacts = [SurfaceContact("arm", "rolling", surface=Sphere(0.02)),
                SurfaceContact("slide", "rolling", surface=Sphere(0.02))]
    grasp = Grasp([arm, slide], contacts, object_surface=Sphere(0.05))
    assert np.all(np.isinf(arm.joint_limits))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no 0·inf on the way
        reach = contact_reach(grasp, 0)
        assert contact_reach(grasp, 1) is None
    # a_1 = origin; D = |a_2 − a_1| + |tip − a_2| + ρ_f = 0.1 + 0.2 + 0.02 (closed form)
    assert reach is not None
    np.testing.assert_allclose(reach.anchor_palm, 0.0, atol=1e-15)
    assert np.isclose(reach.radius, 0.32)
    far = Goal(object_pose=se3.from_rotation_translation(np.eye(3), [0, 0, 0.38]))
    near = Goal(object_pose=se3.from_rotation_translation(np.eye(3), [0, 0, 0.36]))
    assert "out of reach of finger 'arm'" in workspace_conflict(grasp, far)
    assert workspace_conflict(grasp, near) == ""
