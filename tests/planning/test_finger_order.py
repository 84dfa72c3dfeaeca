"""Finger and contact order must not matter to any planner (issue 13, item 7).

Every planner is run on the same physical system listed in the four orders of its two fingers
and two contacts.  The reference is the system as first listed; the other orders must give the
same plan up to the permutation (segment values with their per-contact / per-joint blocks
reordered, the same planner and closed-form error), the same independent verification (success,
final object pose, final contact coordinates and errors permuted, the same force-closure
margin), and the same reachability verdict (ranks, the conflicting contact named by its index in
that order).  Plans are short (one to three segments, few steps) with a matching tolerance.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexkin.contact import ContactPair
from dexkin.fingers import FreeFinger, SerialChain
from dexkin.grasp import Friction, Grasp, GraspState, SurfaceContact
from dexkin.lie import se3, so3
from dexkin.planning import (
    Goal,
    Plan,
    Tolerance,
    UnreachableGoalError,
    plan,
    reachability,
    select_planner,
    verify_plan,
)
from dexkin.planning.ball_plane import has_flat_finger, is_ball_on_plane, plan_ball_on_plane
from dexkin.planning.manipulable import plan_manipulable
from dexkin.planning.reachability import fixed_contact_conflict
from dexkin.planning.shooting import plan_shooting, sample_reachable_goal
from dexkin.planning.verify import Verification
from dexkin.surfaces import Plane, Sphere
from helpers import three_joint_hand

#: (finger order, contact order) of a two-finger, two-contact system; the first is the reference.
ORDERS = [((0, 1), (0, 1)), ((1, 0), (0, 1)), ((0, 1), (1, 0)), ((1, 0), (1, 0))]
ORDER_IDS = ["as-listed", "fingers-swapped", "contacts-swapped", "both-swapped"]
#: The order the (costlier) independent runs are compared in: both lists reversed.
SWAPPED = ORDERS[3]
#: Agreement asked of two orders: rounding only (far below every goal tolerance used here).
SAME = 1e-9
RHO = 0.5
UP = np.array([0.0, 0.0, 1.0])
TOL = Tolerance(1e-4, 1e-4, 1e-4)


# ---------------------------------------------------------------------------- permutations
def permuted(grasp: Grasp, state: GraspState, fingers: tuple[int, ...],
             contacts: tuple[int, ...]) -> tuple[Grasp, GraspState]:
    """The same system with its fingers and contacts listed in the given orders."""
    g = Grasp([grasp.fingers[i] for i in fingers], [grasp.contacts[j] for j in contacts],
              grasp.object_surface, grasp.object_surface_pose)
    st = GraspState(state.object_pose, tuple(state.finger_configs[i] for i in fingers),
                    state.eta[list(contacts)])
    return g, st


def permuted_goal(goal: Goal, contacts: tuple[int, ...]) -> Goal:
    """The goal with its per-contact entries in the given contact order."""
    def pick(lst: tuple[np.ndarray | None, ...] | None) -> list[np.ndarray | None] | None:
        return None if lst is None else [lst[j] for j in contacts]
    return Goal(goal.object_pose, pick(goal.contacts), pick(goal.contacts_f), goal.tolerance)


def joint_index(grasp: Grasp, other: Grasp) -> np.ndarray:
    """Indices with ``θ_other = θ[idx]`` (the joints of ``other``'s fingers, by name)."""
    cols = np.arange(grasp.n)
    return np.concatenate([cols[grasp.columns(f.name)] for f in other.fingers]).astype(int)


def rate_index(grasp: Grasp, contacts: tuple[int, ...]) -> np.ndarray:
    """Indices with ``Ṽ_oc,perm = Ṽ_oc[idx]`` (object twist, then η̇_gc per contact)."""
    start = 6 + np.cumsum([0] + [c.model.dim for c in grasp.contacts])
    return np.concatenate([np.arange(6)] + [np.arange(start[j], start[j] + grasp.contacts[j]
                                                      .model.dim) for j in contacts])


def assert_same_verification(v: Verification, vp: Verification, contacts: tuple[int, ...],
                             joints: np.ndarray | None = None) -> None:
    """Two independent runs of permuted systems agree up to the permutation."""
    assert v.success, v.reason
    assert vp.success, vp.reason
    tr, tp = v.trajectory, vp.trajectory
    assert len(tr) == len(tp)
    assert np.allclose(tp.object_pose[-1], tr.object_pose[-1], atol=SAME)
    assert np.allclose(tp.eta[-1], tr.eta[-1][list(contacts)], atol=SAME)
    assert np.array_equal(tp.chart, tr.chart[:, list(contacts)])
    assert np.allclose(tp.contact_point, tr.contact_point[:, list(contacts)], atol=SAME)
    if joints is not None:
        assert np.allclose(tp.theta, tr.theta[:, joints], atol=SAME)
    for a, b in ((v.contact_errors, vp.contact_errors),
                 (v.finger_contact_errors, vp.finger_contact_errors)):
        perm = [a[j] for j in contacts]
        assert [x is None for x in perm] == [x is None for x in b]
        assert all(x is None or abs(x - y) < SAME for x, y in zip(perm, b, strict=True))
    for a, b in ((v.position_error, vp.position_error), (v.angle_error, vp.angle_error),
                 (v.min_margin, vp.min_margin)):
        assert (a is None) == (b is None)
        assert a is None or abs(a - b) < SAME


# ---------------------------------------------------------------------------- ball on a table
def sphere_alpha(b: np.ndarray) -> np.ndarray:
    """(u, v) of the unit vector b on the Sphere chart."""
    return np.array([math.asin(float(b[2])), math.atan2(-b[1], b[0])])


def ball_under_flat_finger(mu: float | None = None) -> tuple[Grasp, GraspState]:
    """A ball (ρ = 0.5) on a fixed table, a flat free finger on it 0.35 rad off the top, pure
    rolling; listed table first (the order the constructive planner used to need)."""
    fr = None if mu is None else Friction(mu, torsional=0.02)
    g = Grasp([SerialChain([], name="table"), FreeFinger("finger")],
              [SurfaceContact("table", "pure_rolling", surface=Plane(), friction=fr),
               SurfaceContact("finger", "pure_rolling", surface=Plane(), friction=fr)],
              object_surface=Sphere(RHO))
    eta0 = np.array([0.3, -0.4, 0.0, 0.0, 0.2])
    g_po = ContactPair(Sphere(RHO), Plane()).g_fo(eta0)
    n1 = so3.exp(np.array([0.35, 0.0, 0.0])) @ UP
    eta1 = np.r_[sphere_alpha(g_po[:3, :3].T @ n1), 0.1, -0.2, 0.4]
    return g, g.state(g_po, [np.zeros(0), None], eta=np.array([eta0, eta1]))


def _table_plane_segments(p: Plan, contacts: tuple[int, ...]) -> list[np.ndarray]:
    return [v.reshape(-1, 2)[list(contacts)].ravel() for _, v in p.segments]


def _ball_goals(state: GraspState) -> list[Goal]:
    """Goals in the reference order (table contact 0, finger contact 1)."""
    R0 = state.object_pose[:3, :3]
    R_g = so3.exp(np.array([0.2, -0.3, 0.9])) @ R0
    pose = se3.from_rotation_translation(R_g, [0.4, -0.3, RHO])
    n_goal = so3.exp(np.array([0.0, -0.4, 0.2])) @ UP
    return [
        # ball pose (holonomy loops, a geodesic, full circles) and the finger's point on it
        Goal(object_pose=pose, contacts=[None, sphere_alpha(R_g.T @ n_goal)]),
        # the table contact on the ball and on the table, the finger on its plane (cap loops)
        Goal(contacts=[sphere_alpha(so3.exp(np.array([0.3, 0.2, 0.0])) @ -UP), None],
             contacts_f=[np.array([0.2, 0.1]), np.array([0.3, -0.1])]),
    ]


@pytest.mark.parametrize(("fingers", "contacts"), ORDERS, ids=ORDER_IDS)
def test_ball_under_a_flat_finger_is_recognised_in_every_order(fingers, contacts) -> None:
    """The constructive planner is chosen whatever the order (it was refused — "no planner
    for this grasp" — when the table was not contact 0)."""
    g, st = permuted(*ball_under_flat_finger(), fingers, contacts)
    assert is_ball_on_plane(g) and has_flat_finger(g)
    assert select_planner(g, st) == "ball_on_plane"


def test_ball_on_a_plane_needs_one_table_and_one_flat_free_finger_in_any_order() -> None:
    """What is refused stays refused in every order: two tables, two free fingers."""
    g, _ = ball_under_flat_finger()
    table, free = g.contacts
    table2 = SurfaceContact("t2", "pure_rolling", surface=Plane())
    free2 = SurfaceContact("f2", "pure_rolling", surface=Plane())
    for contacts, fingers in (([table, table2], [g.fingers[0], SerialChain([], name="t2")]),
                              ([free, free2], [g.fingers[1], FreeFinger("f2")])):
        for order in ((0, 1), (1, 0)):
            gg = Grasp([fingers[i] for i in order], [contacts[i] for i in order],
                       object_surface=Sphere(RHO))
            assert not is_ball_on_plane(gg)


@pytest.mark.parametrize("which", [0, 1], ids=["pose-goal", "contact-goals"])
def test_ball_plane_plans_are_the_same_up_to_the_permutation(which) -> None:
    """Closed form (no simulation): per-contact displacements reordered, same info."""
    g0, st0 = ball_under_flat_finger()
    goal0 = _ball_goals(st0)[which]
    ref = plan_ball_on_plane(g0, st0, goal0, simulate=False)
    assert ref.info["closed_form_error"] < 1e-12
    for fingers, contacts in ORDERS[1:]:
        g, st = permuted(g0, st0, fingers, contacts)
        p = plan_ball_on_plane(g, st, permuted_goal(goal0, contacts), simulate=False)
        assert len(p.segments) == len(ref.segments)
        for a, b in zip(_table_plane_segments(ref, contacts), (v for _, v in p.segments),
                        strict=True):
            assert np.allclose(a, b, atol=1e-12)
        assert p.info["finger"] == ref.info["finger"]
        assert p.info["path_length"] == pytest.approx(ref.info["path_length"], abs=1e-12)
        assert p.info["closed_form_error"] < 1e-12


def test_ball_plane_plans_verify_the_same_with_fingers_and_contacts_reversed() -> None:
    """A short plan (the table contact and the finger moved on the ball, three segments) made
    through :func:`plan` (auto: the constructive planner in every order) and run
    independently with both lists reversed: the same success, final pose and contact
    coordinates (the plans themselves are compared in every order above)."""
    g0, st0 = ball_under_flat_finger()
    R0 = st0.object_pose[:3, :3]
    goal0 = Goal(contacts=[sphere_alpha(R0.T @ so3.exp(np.array([0.4, 0.2, 0.0])) @ -UP),
                           sphere_alpha(R0.T @ so3.exp(np.array([0.0, -0.3, 0.0])) @ UP)],
                 tolerance=TOL)
    opts = {"steps_per_segment": 6, "simulate": False, "check_reachability": False}
    ref = plan(g0, st0, goal0, **opts)
    v_ref = verify_plan(g0, st0, ref, refine=1)
    for fingers, contacts in ORDERS[1:]:
        g, st = permuted(g0, st0, fingers, contacts)
        p = plan(g, st, permuted_goal(goal0, contacts), **opts)
        assert p.planner == "ball_on_plane"
        if (fingers, contacts) == SWAPPED:
            assert_same_verification(v_ref, verify_plan(g, st, p, refine=1), contacts)


@pytest.mark.parametrize(("fingers", "contacts"), ORDERS, ids=ORDER_IDS)
def test_a_table_goal_the_pose_contradicts_names_the_table_contact(fingers, contacts) -> None:
    """The table contact is fixed by the goal pose: the reachability test and the planner's
    own check report it under its index in that order."""
    g, st = permuted(*ball_under_flat_finger(), fingers, contacts)
    t = contacts.index(0)  # where the table contact is listed
    R = so3.exp(np.array([0.4, 0.2, 0.1]))
    pose = se3.from_rotation_translation(R, [0.3, 0.2, RHO])
    on_table: list[np.ndarray | None] = [None, None]
    on_table[t] = np.array([0.3, 0.2])
    assert fixed_contact_conflict(g, st, Goal(object_pose=pose, contacts_f=on_table)) == ""
    on_table[t] = np.array([0.3, 0.25])
    why = fixed_contact_conflict(g, st, Goal(object_pose=pose, contacts_f=on_table))
    assert f"contact {t} (on the fixed body 'table') is fixed by the goal object pose" in why
    assert "alpha_f there is [0.3, 0.2], 0.05 away" in why
    ball: list[np.ndarray | None] = [None, None]
    ball[t] = np.array([-0.5, 0.0])
    with pytest.raises(UnreachableGoalError, match=rf"contact {t} alpha_o .* is fixed by the "
                                                   r"goal object pose"):
        plan_ball_on_plane(g, st, Goal(object_pose=pose, contacts=ball))
    with pytest.raises(UnreachableGoalError, match=rf"contact {t} alpha_f .* 0\.05 apart"):
        plan_ball_on_plane(g, st, Goal(object_pose=pose, contacts_f=on_table))


def test_reachability_ranks_are_the_same_in_every_order() -> None:
    """Lie-bracket ranks (depth 2) and the verdict on a goal: order-free."""
    g0, st0 = ball_under_flat_finger()
    goal0 = Goal(contacts_f=[None, np.array([0.4, 0.1])])
    ref = reachability(g0, st0, goal0, depth=2)
    for fingers, contacts in (ORDERS[2], SWAPPED):
        g, st = permuted(g0, st0, fingers, contacts)
        r = reachability(g, st, permuted_goal(goal0, contacts), depth=2)
        assert (r.reachable, r.report.rank, r.report.dimension, r.report.rank_by_depth) == (
            ref.reachable, ref.report.rank, ref.report.dimension, ref.report.rank_by_depth)


# ---------------------------------------------------------------------------- two fingertips
def friction_ball() -> tuple[Grasp, GraspState]:
    """A unit ball between two free spherical fingertips (ρ 0.2), nearly antipodal, pure
    rolling with friction (force closure)."""
    fr = Friction(0.5, torsional=0.02)
    g = Grasp([FreeFinger("left"), FreeFinger("right")],
              [SurfaceContact(f, "pure_rolling", surface=Sphere(0.2), friction=fr)
               for f in ("left", "right")], object_surface=Sphere(1.0))
    eta = np.array([[0.1, 0.0, 0.2, 0.3, 0.0], [-0.1, np.pi, 0.1, -0.4, 0.3]])
    return g, g.state(np.eye(4), eta=eta)


def test_manipulable_plans_are_the_same_up_to_the_permutation() -> None:
    """Ṽ_oc segments with the η̇ blocks reordered (the plan's own runs watch force closure);
    with both lists reversed the same independent run (final pose, contact coordinates,
    errors, the force-closure margin)."""
    g0, st0 = friction_ball()
    goal0 = Goal(object_pose=se3.exp(np.array([0.1, 0.0, -0.05, 0.0, 0.2, 0.1])),
                 contacts=[np.array([0.25, 0.3]), None], tolerance=TOL)
    ref = plan_manipulable(g0, st0, goal0, steps_per_segment=6, simulate=False)
    v_ref = verify_plan(g0, st0, ref, refine=1)
    assert v_ref.min_margin is not None and v_ref.min_margin > 0
    for fingers, contacts in (ORDERS[2], SWAPPED):
        g, st = permuted(g0, st0, fingers, contacts)
        assert select_planner(g, st) == "manipulable"
        p = plan_manipulable(g, st, permuted_goal(goal0, contacts), steps_per_segment=6,
                             simulate=False)
        assert p.info == ref.info and len(p.segments) == len(ref.segments)
        idx = rate_index(g0, contacts)
        for (_, a), (_, b) in zip(ref.segments, p.segments, strict=True):
            assert np.allclose(a[idx], b, atol=1e-14)
        if (fingers, contacts) == SWAPPED:
            assert_same_verification(v_ref, verify_plan(g, st, p, refine=1), contacts)


# ---------------------------------------------------------------------------- shooting
def test_shooting_goals_and_plans_are_the_same_up_to_the_permutation() -> None:
    """Two 3-joint fingers on a ball (not manipulable: the shooting planner).  The random
    goal drawn and the random restarts are the same in every order (drawn per finger, by
    name), and the solver's steps do not depend on the order (nor on the rounding noise of
    its difference Jacobians), so the plan's joint commands are the reference's with the
    columns permuted; with both lists reversed the independent runs agree (joint paths
    permuted)."""
    g0, st0 = three_joint_hand()
    assert select_planner(g0, st0) == "shooting"
    tol = Tolerance(1e-3, 1e-3, 1e-3)
    goal0 = sample_reachable_goal(g0, st0, np.random.default_rng(3), kind="object",
                                  segments=2, scale=0.2, tolerance=tol)
    opts = {"segments": 2, "restarts": 2, "max_iterations": 10, "steps_per_segment": 4,
            "final_steps_per_segment": 4, "grasp_iterations": 1, "simulate": False}
    ref = plan_shooting(g0, st0, goal0, **opts)
    v_ref = verify_plan(g0, st0, ref, refine=1)
    for fingers, contacts in (ORDERS[1], SWAPPED):
        g, st = permuted(g0, st0, fingers, contacts)
        assert select_planner(g, st) == "shooting"
        idx = joint_index(g0, g)
        goal = sample_reachable_goal(g, st, np.random.default_rng(3), kind="object",
                                     segments=2, scale=0.2, tolerance=tol)
        assert goal.object_pose is not None and goal0.object_pose is not None
        assert np.allclose(goal.object_pose, goal0.object_pose, atol=1e-12)
        p = plan_shooting(g, st, permuted_goal(goal0, contacts), **opts)
        assert p.info["restarts_used"] == ref.info["restarts_used"]
        for (_, a), (_, b) in zip(ref.segments, p.segments, strict=True):
            assert np.allclose(a[idx], b, atol=1e-7)
        if (fingers, contacts) == SWAPPED:
            assert_same_verification(v_ref, verify_plan(g, st, p, refine=1), contacts, idx)
