"""Goals (malformed input), unreachable goals (Lie-bracket rank), the planner dispatch."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.contact import ContactPair
from dexkin.fingers import SerialChain
from dexkin.grasp import Grasp, SurfaceContact
from dexkin.planning import (
    Goal,
    PlanningError,
    Tolerance,
    UnreachableGoalError,
    plan,
    reachability,
    select_planner,
)
from dexkin.surfaces import Sphere
from trajectory.test_simulate import ball_on_table


def ball_on_fixed_ball(r_obj: float, r_fixed: float):
    g = Grasp([SerialChain([], name="base")],
              [SurfaceContact("base", "pure_rolling", surface=Sphere(r_fixed))],
              object_surface=Sphere(r_obj))
    eta0 = np.array([[0.3, 0.2, 0.4, -0.1, 0.5]])
    st = g.state(ContactPair(Sphere(r_obj), Sphere(r_fixed)).g_fo(eta0[0]), [np.zeros(0)],
                 eta=eta0)
    return g, st


def test_goal_on_an_equal_fixed_ball_is_reported_unreachable_with_the_reason() -> None:
    """Li & Canny: a ball rolling on an equal ball is not controllable; asking for another
    contact point on the fixed ball with the same one on the rolling ball is refused."""
    g, st = ball_on_fixed_ball(1.0, 1.0)
    goal = Goal(contacts=[st.eta[0, :2]], contacts_f=[st.eta[0, 2:4] + [0.3, 0.0]])
    r = reachability(g, st, goal)
    assert not r.reachable and r.report.rank < r.report.dimension
    assert "not controllable" in r.reason and "contact 0 u_f" in r.reason
    with pytest.raises(UnreachableGoalError, match="Lie-bracket rank"):
        plan(g, st, goal)


def test_unequal_balls_are_controllable_so_the_goal_is_not_refused() -> None:
    g, st = ball_on_fixed_ball(1.0, 0.5)
    goal = Goal(contacts=[st.eta[0, :2]], contacts_f=[st.eta[0, 2:4] + [0.3, 0.0]])
    r = reachability(g, st, goal)
    assert r.reachable and r.report.controllable and r.reason == ""


def test_dispatch() -> None:
    g, st = ball_on_table(0.5, 0.2)
    assert select_planner(g, st) == "ball_on_plane"
    with pytest.raises(PlanningError, match="unknown planner 'fast'; expected one of auto"):
        plan(g, st, Goal(contacts=[[0.0, 0.0]]), planner="fast")


@pytest.mark.parametrize(("kwargs", "match"), [
    ({}, "needs an object_pose or at least one contact"),
    ({"contacts": [[0.0, 1.0, 2.0]]}, r"goal contacts\[0\] must be 2 finite numbers"),
    ({"contacts": [[0.0, np.nan]]}, r"goal contacts\[0\] must be 2 finite numbers"),
    ({"contacts": np.zeros((1, 2))}, "goal contacts must be a list"),
    ({"object_pose": np.eye(3)}, r"object_pose"),
])
def test_malformed_goals(kwargs, match) -> None:
    with pytest.raises(Exception, match=match):
        Goal(**kwargs)


def test_malformed_tolerance_and_contact_count() -> None:
    with pytest.raises(PlanningError, match=r"tolerance\.angle must be a positive number"):
        Tolerance(angle=0.0)
    g, st = ball_on_table(0.5, 0.2)
    with pytest.raises(PlanningError, match=r"one entry per contact \(1\); got 2"):
        plan(g, st, Goal(contacts=[[0.0, 0.0], None]))


def test_goal_dict_round_trip() -> None:
    goal = Goal(object_pose=np.eye(4), contacts=[None, [0.1, 0.2]], tolerance=Tolerance(1e-5))
    back = Goal.from_dict(goal.as_dict())
    assert np.allclose(back.object_pose, np.eye(4)) and back.contacts[0] is None
    assert np.allclose(back.contacts[1], [0.1, 0.2]) and back.tolerance.position == 1e-5
