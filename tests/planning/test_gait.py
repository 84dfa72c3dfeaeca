"""A gait step (issue 20): a roll phase of today's simulate, then lift, move and place a finger.

The scenario is examples/gait_four_finger_sphere.yaml: the shipped 16-joint hand holds a ball
(radius 3 cm) with four spherical fingertips (radius 1.2 cm), any three force closure.
Expectations are checked against closed forms of the ball (distances of the fingertip centre
from the ball's centre), against the stability module called directly on the contact frames,
and against the arrays of the start state (bit-identical).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dexkin._numerics import CLOSURE_TOL
from dexkin.app import build_scenario
from dexkin.exceptions import PlanningError
from dexkin.io import load_scenario
from dexkin.lie import se3
from dexkin.planning import gait
from dexkin.planning.gait import GaitOptions, gait_step, holding_margin
from dexkin.planning.phases import PhasedPlan, roll_phase
from dexkin.stability import ContactSystem, force_closure, friction_models
from dexkin.trajectory import SimulationOptions, simulate
from helpers import assert_any_three_hold

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
R_BALL, R_TIP = 0.03, 0.012


def _unit(d: list[float]) -> np.ndarray:
    v = np.asarray(d, dtype=float)
    return v / np.linalg.norm(v)


@pytest.fixture(scope="module")
def rolled():  # type: ignore[no-untyped-def]
    """The scenario after a short roll (today's simulate, projected joint velocities)."""
    built = build_scenario(load_scenario(EXAMPLES / "gait_four_finger_sphere.yaml"))
    grasp = built.grasp
    tr = simulate(grasp, built.state, "projected_joint", np.tile([0.3, 0.2, 0.1, 0.1], 4), 0.2,
                  options=SimulationOptions(steps=4))
    assert tr.stopped_early is None
    configs = [tr.theta[-1, 4 * i:4 * i + 4] for i in range(4)]
    state = grasp.state(tr.object_pose[-1], configs)  # η located again, in chart 0
    return grasp, built.state, tr, state


def _alpha(grasp, state, d):  # type: ignore[no-untyped-def]
    """α* of the ball's point in palm direction d from its centre."""
    R = state.object_pose[:3, :3]
    return grasp.object_surface.project(R_BALL * (R.T @ d))


@pytest.fixture(scope="module")
def step(rolled):  # type: ignore[no-untyped-def]
    grasp, _, tr, state = rolled
    d = _unit([0.55, 0.0, 0.83])
    return gait_step(grasp, state, "middle", _alpha(grasp, state, d),
                     t_start=float(tr.t[-1])), d


def test_two_phase_plan(rolled, step, tmp_path) -> None:  # type: ignore[no-untyped-def]
    grasp, _, tr, _ = rolled
    result, _ = step
    phase, samples = roll_phase(tr)
    head = PhasedPlan((phase,), (samples,), tuple(f.name for f in grasp.fingers),
                      tuple(c.finger for c in grasp.contacts))
    plan = head.then(result.plan)
    assert [(p.kind, p.finger) for p in plan.phases] == [
        ("roll", None), ("lift", "middle"), ("move", "middle"), ("place", "middle")]
    assert plan.phases[1].t_start == tr.t[-1]
    assert plan.t_end == tr.t[-1] + 3 * GaitOptions().phase_duration
    back = PhasedPlan.load(plan.save(tmp_path / "gait.npz"))
    assert back.phases == plan.phases and back.metadata == plan.metadata
    for a, b in zip(back.samples, plan.samples, strict=True):
        for name in ("t", "object_pose", "theta", "eta", "active", "chart"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_two_gait_steps_chain(rolled, step) -> None:  # type: ignore[no-untyped-def]
    """A second step (the thumb) from the first's end state: one plan, both reports."""
    grasp, _, _, _ = rolled
    first, _ = step
    s1 = first.state
    d = _unit([-0.45, 0.1, -0.89])
    second = gait_step(grasp, s1, "thumb", _alpha(grasp, s1, d), t_start=first.plan.t_end)
    plan = first.plan.then(second.plan)
    assert [(p.kind, p.finger) for p in plan.phases] == [
        ("lift", "middle"), ("move", "middle"), ("place", "middle"),
        ("lift", "thumb"), ("move", "thumb"), ("place", "thumb")]
    assert [g["finger"] for g in plan.metadata["gait"]] == ["middle", "thumb"]
    # the middle finger's new contact holds during the thumb's step: it is in the holding set
    assert second.report.holding_contacts == (0, 1, 2)
    np.testing.assert_array_equal(plan.samples[3].eta[:, 1],
                                  np.broadcast_to(s1.eta[1], (len(plan.samples[3]), 5)))
    kin = grasp.kinematics(second.state)
    np.testing.assert_allclose(kin.contact_points[3], s1.object_pose[:3, 3] + R_BALL * d,
                               atol=1e-9)


def test_object_and_other_fingers_bit_identical(rolled, step) -> None:  # type: ignore[no-untyped-def]
    grasp, _, _, state = rolled
    result, _ = step
    k = result.report.contact
    theta0 = state.joint_angles()
    others = np.r_[0:4, 8:16]  # the middle finger's joints are 4..7
    for s in result.plan.samples:
        assert np.array_equal(s.object_pose,
                              np.broadcast_to(state.object_pose, s.object_pose.shape))
        assert np.array_equal(s.theta[:, others], np.broadcast_to(theta0[others],
                                                                 (len(s), others.size)))
        keep = [j for j in range(grasp.m) if j != k]
        assert np.array_equal(s.eta[:, keep], np.broadcast_to(state.eta[keep],
                                                              (len(s), len(keep), 5)))
        assert s.active[:, keep].all()
    np.testing.assert_array_equal(result.state.object_pose, state.object_pose)
    for i in (0, 2, 3):
        np.testing.assert_array_equal(result.state.finger_configs[i], state.finger_configs[i])


def test_phases_join_exactly(rolled, step) -> None:  # type: ignore[no-untyped-def]
    """Each phase starts where the previous ended: the roll's end, lift, move, place."""
    _, _, tr, state = rolled
    result, _ = step
    lift, move, place = result.plan.samples
    np.testing.assert_array_equal(lift.theta[0], state.joint_angles())
    np.testing.assert_array_equal(lift.theta[0], tr.theta[-1])
    np.testing.assert_array_equal(lift.object_pose[0], tr.object_pose[-1])
    for a, b in ((lift, move), (move, place)):
        np.testing.assert_array_equal(a.theta[-1], b.theta[0])
        assert a.t[-1] == b.t[0]
    assert len(move) == GaitOptions().move_samples


def test_move_through_a_via_point(rolled) -> None:  # type: ignore[no-untyped-def]
    """The thumb under the ball to its far side: the straight joint path would cut the ball."""
    grasp, _, _, state = rolled
    target = _alpha(grasp, state, _unit([-0.17, 0.95, -0.26]))
    result = gait_step(grasp, state, "thumb", target)
    assert result.report.path == "via" and result.report.min_clearance > 0
    move = result.plan.samples[1]
    # the straight path between the same ends does collide
    from dexkin.planning.gait import _clearance_fn, _distances

    clear = _clearance_fn(grasp)
    a, b = move.theta[0, 12:16], move.theta[-1, 12:16]
    straight = a + np.linspace(0, 1, 33)[:, None] * (b - a)
    assert _distances(grasp, state, 3, straight, clear).min() <= 0
    assert _distances(grasp, state, 3, move.theta[:, 12:16], clear).min() > 0
    kin = grasp.kinematics(result.state)
    centre = state.object_pose[:3, 3]
    np.testing.assert_allclose(kin.contact_points[3], centre + R_BALL * _unit([-0.17, 0.95, -0.26]),
                               atol=1e-9)


def _tip_centres(grasp, theta):  # type: ignore[no-untyped-def]
    """``(S, 3)`` the middle fingertip sphere's centre (palm), from forward kinematics."""
    fin, c = grasp.finger("middle"), grasp.contacts[1]
    return (fin.forward_kinematics(theta[:, 4:8], c.link) @ c.surface_pose)[:, :3, 3]


def test_lift_and_place_against_the_ball(rolled, step) -> None:  # type: ignore[no-untyped-def]
    grasp, _, _, state = rolled
    result, d = step
    h = result.report.clearance
    assert h == 0.5 * R_TIP
    centre = state.object_pose[:3, 3]
    lift, move, place = result.plan.samples
    # lift: straight out along the old contact's normal, by h at the end
    n0 = grasp.kinematics(state).contact_normals[1]
    p = _tip_centres(grasp, lift.theta)
    out = (p - p[0]) @ n0
    np.testing.assert_allclose(p - p[0], out[:, None] * n0, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(p[-1] - centre) - R_BALL - R_TIP, h, atol=1e-9)
    assert np.all(np.diff(out) >= 0)
    # place: along the target normal, from h above it to contact at the target point
    p = _tip_centres(grasp, place.theta)
    gap = np.linalg.norm(p - centre, axis=-1) - R_BALL - R_TIP
    np.testing.assert_allclose(gap[[0, -1]], [h, 0.0], atol=1e-9)
    np.testing.assert_allclose((p - centre) / np.linalg.norm(p - centre, axis=-1)[:, None],
                               np.broadcast_to(d, p.shape), atol=1e-9)
    # the placed contact: at the target, closure within the library's tolerance
    kin = grasp.kinematics(result.state)
    np.testing.assert_allclose(kin.contact_points[1], centre + R_BALL * d, atol=1e-9)
    assert result.report.placement_error < 1e-9
    res = grasp.closure_residual(result.state)
    assert np.all(res <= CLOSURE_TOL)
    assert result.report.closure_residual == res[1]
    assert np.array_equal(place.eta[-1, 1], result.state.eta[1]) and place.active[-1, 1]
    # joint limits along the whole step
    fin = grasp.finger("middle")
    for s in (lift, move, place):
        assert np.all(fin.within_limits(s.theta[:, 4:8]))
    assert result.report.ik_residual <= GaitOptions().ik_tol
    # free space: the move keeps F away from the ball (and the other fingers)
    assert result.report.min_clearance > 0
    assert result.report.min_clearance_lift_place > 0


def test_holding_margin_is_the_stability_functions(rolled, step) -> None:  # type: ignore[no-untyped-def]
    grasp, _, _, state = rolled
    result, _ = step
    keep = [0, 2, 3]
    kin = grasp.kinematics(state)
    frames = se3.inverse(state.object_pose) @ kin.g_palm_contact[keep]
    models = friction_models(grasp.contacts)
    direct = force_closure(ContactSystem.from_frames(frames, [models[k] for k in keep]))
    assert bool(direct.force_closure)
    np.testing.assert_allclose(result.report.holding_margin, float(direct.margin), rtol=1e-9)
    assert result.report.holding_contacts == tuple(keep)
    assert float(holding_margin(grasp, state, "middle").margin) == result.report.holding_margin


def test_any_three_contacts_hold_the_ball(rolled) -> None:  # type: ignore[no-untyped-def]
    """The scenario's promise: every finger can be lifted (at the start and after the roll)."""
    grasp, start, _, state = rolled
    for s in (start, state):
        assert_any_three_hold(grasp, s)


def test_holding_set_not_force_closure_refused() -> None:
    built = build_scenario(load_scenario(EXAMPLES / "hand_four_finger_ellipsoid.yaml"))
    grasp, state = built.grasp, built.state  # index, middle, ring above; thumb below
    keep = [0, 1, 2]
    kin = grasp.kinematics(state)
    frames = se3.inverse(state.object_pose) @ kin.g_palm_contact[keep]
    models = friction_models(grasp.contacts)
    direct = float(force_closure(ContactSystem.from_frames(frames, models[:3])).margin)
    assert direct < 0
    with pytest.raises(PlanningError, match=rf"finger 'thumb' cannot be lifted: the other "
                                            rf"contacts \[0, 1, 2\] are not force closure by "
                                            rf"themselves \(margin {direct:.3g} <= 0"):
        gait_step(grasp, state, "thumb", [0.1, 0.2])


def test_target_out_of_reach_refused(rolled) -> None:  # type: ignore[no-untyped-def]
    grasp, _, _, state = rolled
    # the index finger to the ring finger's side of the ball: beyond its abduction
    with pytest.raises(PlanningError, match=r"the target of finger 'index' is out of reach: IK "
                                            r"residual of the pre-place point 0\.0\d+ > 1e-09"):
        gait_step(grasp, state, "index", _alpha(grasp, state, _unit([0.2, -0.95, 0.2])))


def test_target_behind_the_object_refused(rolled) -> None:  # type: ignore[no-untyped-def]
    grasp, _, _, state = rolled
    # the middle finger, above the ball, to the point underneath it (next to the thumb): its
    # fingertip can get there only through the ball
    with pytest.raises(PlanningError, match=r"no free-space move for finger 'middle': its "
                                            r"clearance falls to -0\.0\d+"):
        gait_step(grasp, state, "middle", _alpha(grasp, state, _unit([-0.3, 0.0, -0.95])))


def test_bad_arguments_refused(rolled) -> None:  # type: ignore[no-untyped-def]
    grasp, _, _, state = rolled
    with pytest.raises(PlanningError, match="target_alpha must have shape"):
        gait_step(grasp, state, "middle", [[0.1, 0.2]])
    with pytest.raises(PlanningError, match="starts from one state; got batch"):
        batched = grasp.state(np.broadcast_to(state.object_pose, (2, 4, 4)),
                              [np.broadcast_to(c, (2, 4)) for c in state.finger_configs])
        gait_step(grasp, batched, "middle", [0.1, 0.2])
    with pytest.raises(ValueError, match="clearance"):
        GaitOptions(clearance=-1.0)


def test_point_jacobian_and_reach(rolled) -> None:  # type: ignore[no-untyped-def]
    """J_q of the IK against finite differences and the spatial-Jacobian route; the IK lands
    on its target like the library's pose IK (position weights) does."""
    grasp, _, _, state = rolled
    fin = grasp.finger("index")
    theta = np.array(state.finger_configs[0])
    q = np.array([0.003, -0.002, 0.011])  # a point fixed in the fingertip link

    def point(th):  # type: ignore[no-untyped-def]
        g = fin.forward_kinematics(th)
        return g[:3, :3] @ q + g[:3, 3]

    J = gait._point_jacobian(fin, None, q, theta)
    eps = 1e-6
    fd = np.stack([(point(theta + eps * e) - point(theta - eps * e)) / (2 * eps)
                   for e in np.eye(4)], axis=-1)
    np.testing.assert_allclose(J, fd, atol=1e-8)
    Js = fin.spatial_jacobian(theta)  # (v_s; ω_s): ṗ = v_s + ω_s × p
    np.testing.assert_allclose(J, Js[:3] + np.cross(Js[3:].T, point(theta)).T, atol=1e-12)
    target = point(theta) + np.array([0.004, -0.003, 0.002])
    th, res = gait._reach_point(fin, None, q, theta, target, tol=1e-12, maxiter=200)
    assert res <= 1e-12 and np.linalg.norm(point(th) - target) <= 1e-12
    assert bool(fin.within_limits(th))
    # the library's pose IK (link origin, position only) reaches the origin's target too
    from dexkin.fingers.ik import inverse_kinematics

    T = np.eye(4)
    T[:3, 3] = fin.forward_kinematics(th)[:3, 3]
    ik = inverse_kinematics(fin.serial_chain, T, theta0=theta, weights=[1, 1, 1, 0, 0, 0])
    th0, res0 = gait._reach_point(fin, None, np.zeros(3), theta, T[:3, 3], tol=1e-12,
                                  maxiter=200)
    assert bool(ik.converged) and res0 <= 1e-12
    np.testing.assert_allclose(fin.forward_kinematics(th0)[:3, 3],
                               fin.forward_kinematics(ik.theta)[:3, 3], atol=1e-10)


def test_unsupported_fingers_refused() -> None:
    from dexkin.fingers import FreeFinger
    from dexkin.grasp import Grasp, SurfaceContact
    from dexkin.surfaces import Ellipsoid, Sphere

    fingers = [FreeFinger("left"), FreeFinger("right")]
    contacts = [SurfaceContact("left", "pure_rolling", surface=Sphere(0.2)),
                SurfaceContact("right", "pure_rolling", surface=Ellipsoid(0.2, 0.3, 0.4))]
    grasp = Grasp(fingers, contacts, object_surface=Sphere(1.0))
    state = grasp.state(np.eye(4), eta=[[0, 0, 0, 0, 0], [0, 2 * np.pi / 3, 0, 0, 0]])
    with pytest.raises(PlanningError, match="'left' is a free fingertip; a gait step moves a "
                                            "chain"):
        gait_step(grasp, state, "left", [0.1, 0.2])
    with pytest.raises(PlanningError, match="needs a spherical fingertip; finger 'right''s "
                                            "contact is of type Ellipsoid"):
        gait_step(grasp, state, "right", [0.1, 0.2])
    one = Grasp(fingers[:1], contacts[:1], object_surface=Sphere(1.0))
    with pytest.raises(PlanningError, match="'left' holds every contact; none would be left"):
        holding_margin(one, one.state(np.eye(4), eta=[[0, 0, 0, 0, 0]]), "left")
