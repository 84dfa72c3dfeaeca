"""A gait step on a mesh object (issue 20): the shipped 4-finger hand and the rounded box.

The scenario is examples/gait_four_finger_rounded_box.yaml: the 16-joint hand holds the shipped
rounded box (5 x 3.5 x 2.5 cm, edges rounded with radius 6 mm) on four faces, any three force
closure; each contact is on the mesh chart anchored at its point.  The index finger steps along
the box's +x face (its own frame), the thumb along its -y face (the bottom).  Expectations are
checked against the box's closed form (its flat faces are the planes x = ±2.5 cm, y = ±1.75 cm,
z = ±1.25 cm of its frame, its signed distance that of a box of half-extents minus 6 mm, minus
6 mm), against the
fitted surface's own projection, against the stability module called directly on the contact
frames, and against the arrays of the start state (bit-identical).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dexkin._numerics import CLOSURE_TOL
from dexkin.app import build_scenario
from dexkin.exceptions import ChartDomainError, PlanningError
from dexkin.grasp import Friction
from dexkin.io import load_scenario
from dexkin.lie import se3
from dexkin.planning.gait import GaitOptions, gait_step
from dexkin.stability import ContactSystem, force_closure, friction_models
from helpers import assert_any_three_hold

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
R_TIP = 0.012
#: The rounded box (its frame): half-extents and edge radius.
HALF, R_EDGE = np.array([0.025, 0.0175, 0.0125]), 0.006
#: How far the surface fitted to the mesh may be from the exact flat face at the points used
#: (measured: 1.3e-5 m; the fit's deviation is 0.18 mm at the edges, docs/meshes.md), and its
#: normal from the face's (measured: 1.8e-2 a few mm from where the 6 mm edges start: the fit's
#: smoothing, 7.3 mm, spans them).
FACE_TOL, NORMAL_TOL = 2e-5, 2e-2
#: The convex hull of the mesh's vertices (the clearances') lies inside the exact box by at most
#: its sagitta on the 6 mm edges.
HULL_TOL = 5e-5


def _box_distance(p_box: np.ndarray) -> np.ndarray:
    """``(S,)`` signed distance of points ``(S, 3)`` (box frame) from the exact rounded box."""
    q = np.abs(p_box) - (HALF - R_EDGE)
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
    return outside + np.minimum(q.max(axis=-1), 0.0) - R_EDGE


@pytest.fixture(scope="module")
def built():  # type: ignore[no-untyped-def]
    b = build_scenario(load_scenario(EXAMPLES / "gait_four_finger_rounded_box.yaml"))
    return b.grasp, b.state


def _to_box(state, p_palm):  # type: ignore[no-untyped-def]
    return (se3.inverse(state.object_pose) @ np.append(p_palm, 1.0))[:3]


def _to_palm(state, p_box):  # type: ignore[no-untyped-def]
    return (state.object_pose @ np.append(p_box, 1.0))[:3]


def _alpha(grasp, k, p_box):  # type: ignore[no-untyped-def]
    """α* on contact k's chart of the fitted surface's point nearest to ``p_box`` (box frame)."""
    p = (se3.inverse(grasp.object_surface_pose) @ np.append(p_box, 1.0))[:3]
    return grasp.pair(k).object_surface.project(p)


#: The index finger's target (box frame): on the +x face, 2 mm down and 4 mm aside from its
#: start (0.025, 0.011, 0); higher, the face's rounded edge begins.
INDEX_TARGET = np.array([0.025, 0.009, -0.004])


@pytest.fixture(scope="module")
def step(built):  # type: ignore[no-untyped-def]
    grasp, state = built
    return gait_step(grasp, state, "index", _alpha(grasp, 0, INDEX_TARGET))


def _tip_centres(grasp, name, k, theta):  # type: ignore[no-untyped-def]
    fin, c = grasp.finger(name), grasp.contacts[k]
    return (fin.forward_kinematics(theta, c.link) @ c.surface_pose)[:, :3, 3]


def test_contacts_on_anchored_mesh_charts(built) -> None:  # type: ignore[no-untyped-def]
    """α* means coordinates on the contact's own chart, not on the surface's default chart."""
    grasp, state = built
    kin = grasp.kinematics(state)
    for k in range(grasp.m):
        chart = grasp.pair(k).object_surface
        assert chart is not grasp.object_surface
        # the chart is anchored at the contact point: its α_o is near (0, 0)
        assert np.all(np.abs(state.eta[k, :2]) < 1e-6)
        np.testing.assert_allclose(_to_box(state, kin.contact_points[k]), chart.point([0, 0]),
                                   atol=1e-9)


def test_index_steps_along_a_face(built, step) -> None:  # type: ignore[no-untyped-def]
    grasp, state = built
    result = step
    r = result.report
    h = r.clearance
    assert h == 0.5 * R_TIP
    lift, move, place = result.plan.samples
    cols = slice(0, 4)
    face_normal = state.object_pose[:3, 0]  # the +x face's, in the palm
    # lift: straight out along the contact normal (the face's), by h
    p = _tip_centres(grasp, "index", 0, lift.theta[:, cols])
    n0 = grasp.kinematics(state).contact_normals[0]
    np.testing.assert_allclose(n0, face_normal, atol=NORMAL_TOL)
    out = (p - p[0]) @ n0
    np.testing.assert_allclose(p - p[0], out[:, None] * n0, atol=1e-9)
    np.testing.assert_allclose(out[-1], h, atol=1e-9)
    gap = _box_distance(np.array([_to_box(state, x) for x in p])) - R_TIP
    np.testing.assert_allclose(gap[[0, -1]], [0.0, h], atol=FACE_TOL)
    # place: from h above the target, down the normal, to contact at the target
    p = _tip_centres(grasp, "index", 0, place.theta[:, cols])
    gap = _box_distance(np.array([_to_box(state, x) for x in p])) - R_TIP
    np.testing.assert_allclose(gap[[0, -1]], [h, 0.0], atol=FACE_TOL)
    in_face = np.array([_to_box(state, x)[1:] for x in p])  # along the face, in the box frame
    np.testing.assert_allclose(in_face, np.broadcast_to(INDEX_TARGET[1:], in_face.shape),
                               atol=NORMAL_TOL * (R_TIP + h) + FACE_TOL)
    # the placed contact: the fitted surface's point at α*, on the flat face, closure
    kin = grasp.kinematics(result.state)
    alpha = _alpha(grasp, 0, INDEX_TARGET)
    g = state.object_pose @ grasp.object_surface_pose
    p_alpha = (g @ np.append(grasp.pair(0).object_surface.point(alpha), 1.0))[:3]
    np.testing.assert_allclose(kin.contact_points[0], p_alpha, atol=1e-9)
    np.testing.assert_allclose(kin.contact_points[0], _to_palm(state, INDEX_TARGET),
                               atol=FACE_TOL)
    np.testing.assert_allclose(kin.contact_normals[0], face_normal, atol=NORMAL_TOL)
    assert r.placement_error < 1e-9
    res = grasp.closure_residual(result.state)
    assert np.all(res <= CLOSURE_TOL)
    assert r.closure_residual == res[0]
    assert np.array_equal(place.eta[-1, 0], result.state.eta[0]) and place.active[-1, 0]
    # joint limits, IK, free space (coal's convex hull of the box: exact for a convex body)
    fin = grasp.finger("index")
    for s in (lift, move, place):
        assert np.all(fin.within_limits(s.theta[:, cols]))
    assert r.ik_residual <= GaitOptions().ik_tol
    assert r.min_clearance > 0 and r.min_clearance_lift_place > 0
    # the move's fingertip clears the exact box (its closed-form distance) by at least the
    # reported clearance (the hull's distance), less the hull's sagitta
    p = _tip_centres(grasp, "index", 0, move.theta[:, cols])
    gap = _box_distance(np.array([_to_box(state, x) for x in p])) - R_TIP
    assert gap.min() >= r.min_clearance - HULL_TOL


def test_object_and_other_fingers_bit_identical(built, step) -> None:  # type: ignore[no-untyped-def]
    _, state = built
    result = step
    theta0 = state.joint_angles()
    others = np.r_[4:16]  # the index finger's joints are 0..3
    keep = [1, 2, 3]
    for s in result.plan.samples:
        assert np.array_equal(s.object_pose,
                              np.broadcast_to(state.object_pose, s.object_pose.shape))
        assert np.array_equal(s.theta[:, others], np.broadcast_to(theta0[others],
                                                                 (len(s), others.size)))
        assert np.array_equal(s.eta[:, keep], np.broadcast_to(state.eta[keep],
                                                              (len(s), len(keep), 5)))
        assert s.active[:, keep].all()
    np.testing.assert_array_equal(result.state.object_pose, state.object_pose)
    for i in (1, 2, 3):
        np.testing.assert_array_equal(result.state.finger_configs[i], state.finger_configs[i])
    np.testing.assert_array_equal(result.state.eta[keep], state.eta[keep])


def test_any_three_contacts_hold_the_box(built) -> None:  # type: ignore[no-untyped-def]
    grasp, state = built
    assert_any_three_hold(grasp, state)


def test_thumb_steps_along_the_bottom_face(built) -> None:  # type: ignore[no-untyped-def]
    grasp, state = built
    target = np.array([0.008, -0.0175, 0.0])  # the -y face (box frame), 8 mm from its centre
    result = gait_step(grasp, state, "thumb", _alpha(grasp, 3, target))
    kin = grasp.kinematics(result.state)
    np.testing.assert_allclose(kin.contact_points[3], _to_palm(state, target), atol=FACE_TOL)
    np.testing.assert_allclose(kin.contact_normals[3], -state.object_pose[:3, 1],
                               atol=NORMAL_TOL)
    assert np.all(grasp.closure_residual(result.state) <= CLOSURE_TOL)
    assert result.report.min_clearance > 0
    assert result.report.holding_contacts == (0, 1, 2)


def test_target_off_the_contacts_chart_refused(built) -> None:  # type: ignore[no-untyped-def]
    """A mesh chart is a square of half-width a: α* beyond it is refused, with the value."""
    grasp, state = built
    with pytest.raises(ChartDomainError, match=r"target_alpha = \[1\.2, 0\.0\] .* outside the "
                                               r"chart domain"):
        gait_step(grasp, state, "index", [1.2, 0.0])


def test_holding_set_without_friction_refused(built) -> None:  # type: ignore[no-untyped-def]
    """Frictionless, three contacts on a box cannot hold it: the margin of the direct call."""
    grasp, state = built
    frictionless = Friction(mu=0.0, torsional=0.0)
    kin = grasp.kinematics(state)
    frames = se3.inverse(state.object_pose) @ kin.g_palm_contact[[1, 2, 3]]
    models = friction_models(grasp.contacts, frictionless)
    direct = float(force_closure(ContactSystem.from_frames(frames, list(models[1:]))).margin)
    assert not direct > 0
    with pytest.raises(PlanningError, match=rf"finger 'index' cannot be lifted: the other "
                                            rf"contacts \[1, 2, 3\] are not force closure by "
                                            rf"themselves \(margin {direct:.3g} <= 0"):
        gait_step(grasp, state, "index", [0.1, 0.1],
                  options=GaitOptions(friction=frictionless))


def test_two_gait_steps_chain(built, step) -> None:  # type: ignore[no-untyped-def]
    """The thumb steps from the index's end state: the index's new contact helps hold the box."""
    grasp, _ = built
    s1 = step.state
    target = np.array([-0.006, -0.0175, 0.003])
    second = gait_step(grasp, s1, "thumb", _alpha(grasp, 3, target), t_start=step.plan.t_end)
    plan = step.plan.then(second.plan)
    assert [(p.kind, p.finger) for p in plan.phases] == [
        ("lift", "index"), ("move", "index"), ("place", "index"),
        ("lift", "thumb"), ("move", "thumb"), ("place", "thumb")]
    assert second.report.holding_contacts == (0, 1, 2)
    kin = grasp.kinematics(s1)
    frames = se3.inverse(s1.object_pose) @ kin.g_palm_contact[[0, 1, 2]]
    models = friction_models(grasp.contacts)
    direct = force_closure(ContactSystem.from_frames(frames, list(models[:3])))
    np.testing.assert_allclose(second.report.holding_margin, float(direct.margin), rtol=1e-9)
    np.testing.assert_array_equal(plan.samples[3].eta[:, 0],
                                  np.broadcast_to(s1.eta[0], (len(plan.samples[3]), 5)))
    np.testing.assert_allclose(grasp.kinematics(second.state).contact_points[3],
                               _to_palm(s1, target), atol=FACE_TOL)
    assert np.all(grasp.closure_residual(second.state) <= CLOSURE_TOL)


@pytest.mark.slow
def test_step_verified_independently(built, step) -> None:  # type: ignore[no-untyped-def]
    """verify_phased_plan locates the active contacts afresh at the samples (~40 s: the mesh)."""
    from dexkin.planning.phased_verify import verify_phased_plan

    grasp, _ = built
    v = verify_phased_plan(grasp, step.plan, every=4)
    assert v.success
    assert all(p.max_closure_residual <= CLOSURE_TOL and p.within_limits for p in v.phases)
    np.testing.assert_allclose(v.phases[1].min_margin, step.report.holding_margin, rtol=1e-9)
    assert min(p.min_clearance for p in v.phases) > 0


def test_mujoco_replays_the_step(built, step) -> None:  # type: ignore[no-untyped-def]
    """MuJoCo (an independent contact model) replays the step with gravity: the box ends within
    the replay's tolerances (5 mm / 5°) of the plan, the contacts breaking and making as
    planned."""
    pytest.importorskip("mujoco")
    from dexkin.physics import replay_phased

    grasp, _ = built
    rep = replay_phased(step.plan, grasp, gravity=[0.0, 0.0, -9.81])
    assert rep.passed and rep.contacts_as_planned and rep.within_tolerance
    assert rep.end_position_error <= rep.position_tol
    assert rep.end_rotation_error <= rep.rotation_tol
