"""Trajectories: closed forms, slip and spin from material points, closure drift, events, files."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.contact import ContactPair
from dexkin.exceptions import DexkinError
from dexkin.fingers import FreeFinger, Joint, SerialChain
from dexkin.grasp import Grasp, SurfaceContact
from dexkin.lie import se3, so3
from dexkin.surfaces import Plane, Sphere
from dexkin.trajectory import SimulationOptions, Trajectory, simulate
from helpers import two_fingertip_ball


def ball_on_table(rho: float, u0: float):
    """A ball (the object) on a fixed table (a finger with no joints) at the palm origin, its
    contact at latitude u0 on the ball."""
    g = Grasp([SerialChain([], name="table")],
              [SurfaceContact("table", "pure_rolling", Plane())], object_surface=Sphere(rho))
    eta0 = np.array([[u0, 0.0, 0.0, 0.0, 0.0]])
    st = g.state(ContactPair(Sphere(rho), Plane()).g_fo(eta0[0]), [np.zeros(0)], eta=eta0)
    return g, st


@pytest.mark.parametrize(("rho", "u0"), [(0.5, 0.6), (1.0, -0.3)])
def test_ball_rolled_around_a_latitude_loop_ends_where_the_closed_form_says(rho, u0) -> None:
    """Contact along latitude u0 once around: the trace on the table is an arc of radius
    ρ cot u0 (geodesic curvature is kept by rolling) of length 2πρ cos u0, so the ball centre
    moves by 2ρ|cot u0 sin(π sin u0)|; the holonomy is Δψ = −2π sin u0."""
    g, st = ball_on_table(rho, u0)
    tr = simulate(g, st, "grasp_adjustment", [0.0, 2 * np.pi], 1.0,
                  options=SimulationOptions(steps=100))
    d = np.linalg.norm(tr.object_pose[-1][:3, 3] - tr.object_pose[0][:3, 3])
    assert np.isclose(d, 2 * rho * abs(np.sin(np.pi * np.sin(u0)) / np.tan(u0)), rtol=1e-7)
    assert np.isclose(tr.eta[-1, 0, 4] - tr.eta[0, 0, 4], -2 * np.pi * np.sin(u0), atol=1e-7)
    assert np.isclose(tr.object_pose[-1][2, 3], rho)  # still resting on the table
    assert tr.closure_residual.max() < 1e-12 and not tr.events


def test_ball_between_two_fingertips_has_no_slip_and_no_spin() -> None:
    """Measured from the material points of both bodies (the trajectory's poses), not from the
    integrator's variables."""
    g, st = two_fingertip_ball()
    V_tilde = np.array([0.1, -0.3, 0.2, 0.5, -0.4, 0.8, 0.3, -0.2, -0.1, 0.4])
    tr = simulate(g, st, "dextrous", V_tilde, 0.5, options=SimulationOptions(steps=100))
    assert len(tr) == 101 and not tr.events
    dt = tr.t[1] - tr.t[0]
    for i in range(1, len(tr) - 1):
        for k in range(2):
            p = tr.contact_point[i, k]
            n = tr.contact_normal[i, k]

            def vel(poses, p=p, i=i):
                local = se3.transform_points(se3.inverse(poses[i]), p)
                return (se3.transform_points(poses[i + 1], local)
                        - se3.transform_points(poses[i - 1], local)) / (2 * dt)

            def omega(poses, i=i):
                return so3.log(poses[i + 1][:3, :3] @ poses[i - 1][:3, :3].T) / (2 * dt)

            slip = vel(tr.object_pose) - vel(tr.tip_pose[:, k])
            spin = (omega(tr.object_pose) - omega(tr.tip_pose[:, k])) @ n
            assert np.linalg.norm(slip) < 1e-4 and abs(spin) < 1e-4, (i, k, slip, spin)


@pytest.mark.slow
def test_closure_over_two_thousand_steps() -> None:
    """With the Newton correction the closure residual stays below 1e-12 over 2·10³ steps;
    without it the integration error accumulates (5·10³ steps took over two minutes of the
    suite and showed the same)."""
    g, st = ball_on_table(0.5, 0.6)
    kw = {"steps": 2_000, "check_events": False, "record_every": 200}
    with_c = simulate(g, st, "grasp_adjustment", [0.0, 2 * np.pi], 20.0,
                      options=SimulationOptions(**kw))
    without = simulate(g, st, "grasp_adjustment", [0.0, 2 * np.pi], 20.0,
                       options=SimulationOptions(correct=False, **kw))
    assert with_c.closure_residual.max() < 1e-12
    assert without.closure_residual[-1] > 1e3 * with_c.closure_residual.max()
    assert without.closure_residual[-1] > without.closure_residual[1]  # it grows


def test_joint_limit_event_fires_at_the_right_time() -> None:
    """A 1-joint (prismatic) finger and a free fingertip hold a ball; the system is driven in
    the feasible joint directions (eq. 26) so that the slider moves at unit speed from 0 towards
    its limit 0.25: the event is at t = 0.25 (found by bisection inside a step of 0.025)."""
    slider = SerialChain([Joint("prismatic", [0, 1, 0], limits=(-1.0, 0.25))], name="slider",
                         base=se3.from_rotation_translation(np.diag([-1.0, -1.0, 1.0]),
                                                            [1.2, 0, 0]))
    g = Grasp([slider, FreeFinger("free")],
              [SurfaceContact("slider", "pure_rolling", surface=Sphere(0.2)),
               SurfaceContact("free", "pure_rolling", surface=Sphere(0.2))],
              object_surface=Sphere(1.0))
    st = g.state(np.eye(4), [np.zeros(1), None],
                 eta=np.array([[0, 0, 0, 0, 0], [0, np.pi, 0, 0, 0.3]], float))
    tr = simulate(g, st, "generalized_joint", _slider_input(g), 1.0,
                  options=SimulationOptions(steps=40))
    ev = [e for e in tr.events if e.kind == "joint_limit"]
    assert ev and ev[0].stopped
    assert abs(ev[0].time - 0.25) < 1e-6, ev[0]
    assert "finger 'slider' joint 0" in ev[0].detail
    assert tr.t[-1] == pytest.approx(ev[0].time)


def _slider_input(g):
    """θ̇_gf such that the slider's joint moves at unit speed (the first feasible direction
    with a non-zero slider component, normalised)."""
    from dexkin.analysis import generalized_bases

    def u(t, state):
        b = generalized_bases(g.kinematics(state).J_oc, g.kinematics(state).J_f)
        row = b.J_fgf[0]
        return row / (row @ row)
    return u


def test_infeasible_joint_velocities_stop_with_a_contact_mode_event() -> None:
    g, st = two_fingertip_ball()
    theta_dot = np.zeros(12)
    theta_dot[6:9] = -st.finger_configs[1][:3, :3].T @ st.finger_configs[1][:3, 3]  # push in
    tr = simulate(g, st, "forward", theta_dot, 1.0, options=SimulationOptions(steps=10))
    assert tr.events[0].kind == "contact_mode" and tr.events[0].time == 0.0
    assert tr.events[0].stopped and len(tr) == 1


def test_chart_switch_near_a_pole_keeps_the_motion() -> None:
    """Roll the ball so that its contact runs towards the pole of the ball's chart: the contact
    moves to the quarter-turned chart and the rolling goes on (chart-independent check: the
    contact traces on the ball and on the table keep equal lengths, and poses are continuous)."""
    g, st = ball_on_table(0.5, 1.2)
    tr = simulate(g, st, "grasp_adjustment", [1.0, 0.0], 1.0, options=SimulationOptions(steps=50))
    kinds = [e.kind for e in tr.events]
    assert "chart_switch" in kinds and "domain" not in kinds
    assert tr.chart[-1, 0, 0] == 1 and tr.chart[0, 0, 0] == 0
    assert tr.closure_residual.max() < 1e-10
    on_ball = np.array([se3.transform_points(se3.inverse(tr.object_pose[i]),
                                             tr.contact_point[i, 0]) for i in range(len(tr))])
    len_ball = np.linalg.norm(np.diff(on_ball, axis=0), axis=-1)
    len_table = np.linalg.norm(np.diff(tr.contact_point[:, 0], axis=0), axis=-1)
    assert np.allclose(len_ball, len_table, rtol=1e-3)
    assert len_table.max() < 3 * np.median(len_table)  # no jump at the switch


def test_trajectory_file_round_trip(tmp_path) -> None:
    g, st = two_fingertip_ball()
    tr = simulate(g, st, "object", [0.0, -1.0, 0.0, 0.0, 0.0, 1.0], 0.2,
                  options=SimulationOptions(steps=5))
    p = tr.save(tmp_path / "traj.npz")
    back = Trajectory.load(p)
    for key in ("t", "theta", "object_pose", "tip_pose", "contact_point", "contact_normal",
                "eta", "closure_residual"):
        assert np.array_equal(getattr(back, key), getattr(tr, key)), key
    assert back.events == tr.events and back.finger_names == ("left", "right")
    assert back.tip_pose.shape == (6, 2, 4, 4) and back.eta.shape == (6, 2, 5)
    with pytest.raises(DexkinError, match="refusing to overwrite"):
        tr.save(p)
    tr.save(p, overwrite=True)
    js = Trajectory.load(tr.save(tmp_path / "traj.json"))
    assert np.allclose(js.object_pose, tr.object_pose)
    csv_text = tr.save(tmp_path / "traj.csv").read_text().splitlines()
    assert csv_text[0].startswith("t,closure_residual") and len(csv_text) == 7


def test_bad_simulation_arguments() -> None:
    g, st = two_fingertip_ball()
    with pytest.raises(DexkinError, match="unknown simulation mode 'sideways'"):
        simulate(g, st, "sideways", np.zeros(6), 1.0)
    with pytest.raises(DexkinError, match="duration must be a positive number"):
        simulate(g, st, "object", np.zeros(6), 0.0)


def test_domain_event_fires_when_a_contact_reaches_the_edge_of_its_chart() -> None:
    """A ball whose chart covers only |u|, |v| < 1 (not periodic), rolled at v̇_o = 1 from
    v_o = 0: the contact leaves the chart at t = 1."""
    from dexkin.surfaces import ChartDomain, ParametricSurface

    cap = ParametricSurface.from_expressions(
        ["0.5*cos(u)*cos(v)", "-0.5*cos(u)*sin(v)", "0.5*sin(u)"],
        domain=ChartDomain(u_bounds=(-1.0, 1.0), v_bounds=(-1.0, 1.0)), length_scale=0.5)
    g = Grasp([SerialChain([], name="table")],
              [SurfaceContact("table", "pure_rolling", surface=Plane())], object_surface=cap)
    eta0 = np.array([[0.2, 0.0, 0.0, 0.0, 0.0]])
    st = g.state(ContactPair(cap, Plane()).g_fo(eta0[0]), [np.zeros(0)], eta=eta0)
    tr = simulate(g, st, "grasp_adjustment", [0.0, 1.0], 2.0, options=SimulationOptions(steps=20))
    ev = [e for e in tr.events if e.kind == "domain"]
    assert ev and ev[0].stopped and abs(ev[0].time - 1.0) < 1e-6, tr.events
    assert "outside the chart domain" in ev[0].detail


def test_force_closure_lost_event_at_the_boundary() -> None:
    """The Section 3 ball with the contacts 126° apart (force closure with μ = tan 30°), turned
    clockwise about the line through (1, 0, 0) so the contacts approach: force closure is lost
    when they are 120° apart on the ball (the two-soft-finger chord test)."""
    from dexkin.grasp import Friction

    fr = Friction(float(np.tan(np.pi / 6)), 0.05)
    g = Grasp([FreeFinger("left"), FreeFinger("right")],
              [SurfaceContact(f, "pure_rolling", surface=Sphere(0.2), friction=fr)
               for f in ("left", "right")], object_surface=Sphere(1.0))
    st = g.state(np.eye(4), eta=np.array([[0, 0, 0, 0, 0], [0, 2.2, 0, 0, 0]], float))
    tr = simulate(g, st, "object", [0.0, 1.0, 0.0, 0.0, 0.0, -1.0], 4.0,
                  options=SimulationOptions(steps=40, check_force_closure=True))
    ev = [e for e in tr.events if e.kind == "force_closure_lost"]
    assert ev and ev[0].stopped and 0 < ev[0].time < 4.0, tr.events
    on_ball = [se3.transform_points(se3.inverse(tr.object_pose[-1]), tr.contact_point[-1, k])
               for k in range(2)]
    angle = np.arccos(np.clip(on_ball[0] @ on_ball[1], -1, 1))
    assert abs(np.degrees(angle) - 120.0) < 1e-3, np.degrees(angle)


def test_singular_event_when_a_wrist_aligns_its_axes() -> None:
    """A z-y-z wrist is singular at θ₂ = 0 (axes 1 and 3 align); driven in the feasible joint
    directions with θ̇₂ = −1 from θ₂ = 0.3, σ_min(J_f) reaches singular_tol = 0.05 and the event
    is located there (checked with an independent SVD of J_f at the event state)."""
    from dexkin.analysis import generalized_bases

    wrist = SerialChain([Joint("revolute", [0, 0, 1]), Joint("revolute", [0, 1, 0]),
                         Joint("revolute", [0, 0, 1])],
                        tip=se3.from_rotation_translation(np.eye(3), [0, 0, 0.3]), name="wrist")
    th0 = np.array([0.0, 0.3, 0.0])
    c = wrist.forward_kinematics(th0)[:3, 3] + np.array([1.1, 0.0, 0.0])
    g = Grasp([wrist, FreeFinger("free")],
              [SurfaceContact("wrist", "pure_rolling", surface=Sphere(0.1)),
               SurfaceContact("free", "pure_rolling", surface=Sphere(0.2))],
              object_surface=Sphere(1.0))
    st = g.state(se3.from_rotation_translation(np.eye(3), c),
                 [th0, se3.from_rotation_translation(np.eye(3), c + [1.2, 0.0, 0.0])])

    def u(t, state):
        kin = g.kinematics(state)
        row = generalized_bases(kin.J_oc, kin.J_f).J_fgf[1]
        return -row / (row @ row)

    tr = simulate(g, st, "generalized_joint", u, 0.5,
                  options=SimulationOptions(steps=10, singular_tol=0.05))
    ev = [e for e in tr.events if e.kind == "singular"]
    assert ev and ev[0].stopped and "σ_min(J_f)" in ev[0].detail
    end = g.state(tr.object_pose[-1], [tr.theta[-1], None], eta=tr.eta[-1])
    s = np.linalg.svd(g.kinematics(end).J_f, compute_uv=False)
    assert abs(s[-1] - 0.05) < 1e-6 and np.isclose(tr.theta[-1][1], 0.3 - ev[0].time, atol=1e-6)


def test_force_closure_lost_event_when_the_rank_fails_inside_the_cones() -> None:
    """Two hard fingers (point contacts with friction) antipodal on a ball: inside their cones but
    rank G = 5 (no torque about the line through the contacts), so not force closure with margin
    0 (issue 13 #4); the event must still fire at the start, not pass as 'margin 0 >= 0'."""
    from dexkin.grasp import Friction
    from dexkin.stability import force_closure

    fr = Friction(0.8)
    g = Grasp([FreeFinger("left"), FreeFinger("right")],
              [SurfaceContact(f, "point_with_friction", surface=Sphere(0.2), friction=fr)
               for f in ("left", "right")], object_surface=Sphere(1.0))
    st = g.state(np.eye(4), eta=np.array([[0, 0, 0, 0, 0], [0, np.pi, 0, 0, 0]], float))
    res = force_closure(g.kinematics(st))
    assert not res.force_closure and res.margin == 0.0
    tr = simulate(g, st, "object", [0.0, 0.0, 0.0, 0.0, 0.0, 0.1], 0.1,
                  options=SimulationOptions(steps=2, check_force_closure=True,
                                            stop_on=("force_closure_lost",)))
    ev = [e for e in tr.events if e.kind == "force_closure_lost"]
    assert ev and ev[0].time == 0.0 and ev[0].stopped, tr.events
