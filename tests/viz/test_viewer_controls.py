"""The viewer's η sliders, friction cones, twist arrows and analysis panel (issue 19, item 2).

η moves are checked against the reference closure residual and the object surface's own
geometry (the contact point at the α_o asked); cones against their closed form (half-angle
atan μ about −z of C_f); twist arrows against the adjoint written out here (the object origin's
velocity R v, ω in the palm frame R ω); the panel against ``dexkin analyze`` at the same state.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

pytest.importorskip("viser")

from dexkin.app import build_scenario
from dexkin.app.report import analyze
from dexkin.exceptions import ArgumentError
from dexkin.io import load_scenario
from dexkin.viz.viewer import ETA_MATCH_TOL, eta_ranges, view
from dexkin.viz.viewer_overlays import ARROW_FRACTION, cone_mesh, twist_arrows
from helpers import free_port, node_pose

POSE_TOL = 1e-6


def unit(x) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    return x / np.linalg.norm(x)


@pytest.fixture(scope="module")
def built():
    return build_scenario(load_scenario("examples/three_finger_sphere.yaml"))


@pytest.fixture(scope="module")
def rolling():
    return build_scenario(load_scenario("examples/hand_three_finger_rolling.yaml"))


def test_an_eta_slider_moves_the_contact_over_the_object_and_closes(built) -> None:
    g = built.grasp
    with view(built, port=free_port()) as v:
        assert len(v.eta_sliders) == g.m and all(len(r) == 5 for r in v.eta_sliders)
        assert np.allclose([[s.value for s in r] for r in v.eta_sliders], built.state.eta)
        target = built.state.eta[0, 0] + 0.05
        v.eta_sliders[0][0].value = target  # what a browser's η slider does
        st = v.state
        assert "closed in" in v.status.content and "short" not in v.status.content
        assert float(np.max(g.closure_residual(st))) <= built.scenario.tolerances.closure
        assert abs(st.eta[0, 0] - target) <= ETA_MATCH_TOL
        assert np.allclose(st.object_pose, built.state.object_pose)  # held
        # the contact frame sits at the object's surface point of the α_o reached
        pair = g.pair(0)
        p_obj = pair.object_surface.geometry(st.eta[0, 0:2]).point
        p = (st.object_pose @ g.object_surface_pose @ np.append(p_obj, 1.0))[:3]
        C = node_pose(v, "/contacts/c0")
        assert np.allclose(C[:3, 3], p, atol=1e-6)
        assert not np.allclose(C[:3, 3], g.kinematics(built.state).g_palm_contact[0][:3, 3],
                               atol=1e-4)
        # the sliders show the closed state (θ and the η that rolled along)
        assert np.allclose([s.value for s in v.sliders], st.joint_angles(), atol=1e-12)
        assert np.allclose([[s.value for s in r] for r in v.eta_sliders], st.eta, atol=1e-12)
        assert v.panel.content == v.numbers.as_markdown()


def test_an_eta_the_fingers_cannot_reach_is_reported_not_drawn_wrong(built) -> None:
    g = built.grasp
    with view(built, port=free_port(), closure_tol=1e-300) as v:
        e = built.state.eta.copy()
        e[0, 0] += 0.05
        assert not v.set_eta(e)
        assert "**not closed**" in v.status.content and "residual" in v.status.content
        assert np.array_equal(v.state.eta, built.state.eta)
    with view(built, port=free_port()) as v:
        e = built.state.eta.copy()
        e[0, 0] += 1.2  # far beyond what finger 0 can follow
        ok = v.set_eta(e)
        st = v.state
        assert float(np.max(g.closure_residual(st))) <= built.scenario.tolerances.closure
        if ok:
            assert "short of the sliders" in v.status.content
            assert abs(st.eta[0, 0] - e[0, 0]) > ETA_MATCH_TOL
        else:
            assert "**not closed**" in v.status.content
        with pytest.raises(ArgumentError, match="eta must have shape"):
            v.set_eta(np.zeros(5))


def test_eta_slider_ranges_follow_the_chart_domains(built) -> None:
    g = built.grasp
    for k in range(g.m):
        r = eta_ranges(g, k, built.state.eta[k], 0.1)
        pair = g.pair(k)
        for dom, i in ((pair.object_surface.domain, 0), (pair.finger_surface.domain, 2)):
            for j, (b, per) in enumerate(((dom.u_bounds, dom.u_periodic),
                                          (dom.v_bounds, dom.v_periodic))):
                lo, hi = r[i + j]
                assert lo <= built.state.eta[k, i + j] <= hi
                if per:
                    assert hi - lo == pytest.approx(b[1] - b[0])
                elif math.isfinite(b[0]):
                    assert not dom.violation(np.array([lo, 0.0] if j == 0 else [0.0, lo]))
        assert r[4][1] - r[4][0] == pytest.approx(2 * math.pi)


def test_cone_mesh_is_the_friction_cone() -> None:
    mu, h = 0.4, 0.03
    V, Fi = cone_mesh(mu, h)
    assert np.array_equal(V[0], np.zeros(3))
    d = V[1:]
    assert np.allclose(np.linalg.norm(d, axis=-1), h)
    # half-angle atan μ about −z
    assert np.allclose(np.arccos(-d[:, 2] / h), math.atan(mu))
    assert Fi.shape == (len(d), 3) and set(np.unique(Fi)) == set(range(len(V)))
    with pytest.raises(ArgumentError, match="cone_mesh"):
        cone_mesh(-0.1, h)


def test_cones_are_posed_at_the_contact_frames_and_toggle(built) -> None:
    g = built.grasp
    with view(built, port=free_port()) as v:
        kin = g.kinematics(v.state)
        for k, c in enumerate(g.contacts):
            h = v.server.scene.get_handle_by_name(f"/cones/c{k}")
            assert h is not None and not h.visible
            assert np.allclose(node_pose(v, f"/cones/c{k}"), kin.g_palm_contact[k],
                               atol=POSE_TOL)
            # the mesh's rays open about −z at atan μ
            V = np.asarray(h.vertices, dtype=np.float64)[1:]
            ang = np.arccos(-V[:, 2] / np.linalg.norm(V, axis=-1))
            assert np.allclose(ang, math.atan(c.friction.mu), atol=1e-6)
        v.cones.value = True  # the toggle
        assert all(v.server.scene.get_handle_by_name(f"/cones/c{k}").visible
                   for k in range(g.m))
        th = v.state.joint_angles().copy()
        th[1] += 0.1
        assert v.set_theta(th)
        kin = g.kinematics(v.state)
        assert np.allclose(node_pose(v, "/cones/c0"), kin.g_palm_contact[0], atol=POSE_TOL)


def test_twist_arrows_show_the_object_twist_in_the_palm_frame(rolling) -> None:
    g = rolling.grasp
    V = np.array([0.01, -0.02, 0.005, 0.3, -0.1, 0.4])
    with view(rolling, port=free_port(), object_twist=V) as v:
        a = v.arrows
        assert a.feasible, a.note
        R, p_o = v.state.object_pose[:3, :3], v.state.object_pose[:3, 3]
        # written out: Ad_g (v, ω) = (R v + p × R ω, R ω); the origin moves with R v
        assert np.allclose(a.object_twist_palm, np.concatenate([R @ V[:3] + np.cross(
            p_o, R @ V[3:]), R @ V[3:]]), atol=1e-12)
        assert np.allclose(a.origin_velocity, R @ V[:3], atol=1e-12)
        seg = np.asarray(v.server.scene.get_handle_by_name("/twist/v").points)[0]
        assert np.allclose(seg[0], p_o, atol=1e-6)
        d = seg[1] - seg[0]
        assert np.allclose(unit(d), unit(R @ V[:3]), atol=1e-6)  # float32 points
        w = np.asarray(v.server.scene.get_handle_by_name("/twist/omega").points)[0]
        assert np.linalg.norm(w[1] - w[0]) == pytest.approx(ARROW_FRACTION * v._scale,
                                                            rel=1e-6)
        assert np.allclose(unit(w[1] - w[0]), unit(R @ V[3:]), atol=1e-6)
        # the contact arrows start at the contact points; the fastest one is the longest
        c = np.asarray(v.server.scene.get_handle_by_name("/twist/contacts").points)
        kin = g.kinematics(v.state)
        assert np.allclose(c[:, 0], kin.contact_points, atol=1e-6)
        assert "twist (palm frame)" in v.twist_panel.content
        # the hand makes the twist: J_h θ̇ = Gᵀ V (eq. 12)
        assert np.allclose(kin.J_h @ a.theta_dot, kin.G.T @ V, atol=1e-9)
        # another twist from the GUI redraws the arrows
        v.twist_omega.value = (0.0, 0.0, -1.0)
        assert np.allclose(v.arrows.object_twist_palm[3:], R @ np.array([0, 0, -1.0]))


def test_a_twist_the_hand_cannot_make_draws_no_arrows(built) -> None:
    kin = built.grasp.kinematics(built.state)
    a = twist_arrows(built.grasp, kin, [0, 0, 0, 0, 0, 1.0])
    G, J_h = kin.G, kin.J_h
    x = np.linalg.lstsq(J_h, G.T @ np.array([0, 0, 0, 0, 0, 1.0]), rcond=None)[0]
    solvable = np.allclose(J_h @ x, G.T @ np.array([0, 0, 0, 0, 0, 1.0]), atol=1e-8)
    assert a.feasible == solvable
    if not a.feasible:
        assert "cannot make" in a.as_markdown()
        with view(built, port=free_port()) as v:
            assert not v.server.scene.get_handle_by_name("/twist/v").visible
            assert "not drawn" in v.twist_panel.content
    with pytest.raises(ArgumentError, match="object_twist"):
        view(built, port=free_port(), object_twist=[0, 0, 1])


@pytest.mark.parametrize("example", ["three_finger_sphere", "hand_three_finger_rolling",
                                     "roll_egg_two_tips"])
def test_the_panel_shows_what_dexkin_analyze_reports(example) -> None:
    b = build_scenario(load_scenario(f"examples/{example}.yaml"))
    with view(b, port=free_port()) as v:
        states = [v.state]
        if v.sliders:
            th = v.state.joint_angles().copy()
            th[0] += 0.05
            assert v.set_theta(th)
            states.append(v.state)
        for st in states:
            from dexkin.viz.viewer_numbers import view_numbers

            num = view_numbers(b.grasp, st, b.scenario.tolerances.rank)
            rep = analyze(dataclasses.replace(b, state=st))
            assert num.rank_G == int(rep.rank_G.rank)
            assert num.rank_J_h == int(rep.rank_J_h.rank)
            assert num.rank_J_oc == (None if rep.rank_J_oc is None else int(rep.rank_J_oc.rank))
            assert num.manipulable == rep.manipulable
            assert num.kinematically_determined == rep.kinematically_determined
            if rep.force_closure is None:
                assert num.force_closure is None and num.margin is None
            else:
                assert num.force_closure == bool(rep.force_closure.force_closure)
                assert num.margin == pytest.approx(float(rep.force_closure.margin), rel=1e-9)
                assert num.epsilon == pytest.approx(float(rep.quality["epsilon_l1"]), rel=1e-9)
            assert num.closure_residual == pytest.approx(rep.closure_residual, rel=1e-9,
                                                         abs=1e-15)
        assert v.numbers == view_numbers(b.grasp, v.state, b.scenario.tolerances.rank)


def test_the_time_slider_poses_the_friction_cones_at_the_recorded_frames(rolling) -> None:
    from dexkin.app.motion import motion_input
    from dexkin.app.simulate import simulate_scenario
    from dexkin.viz.geometry import contact_frames
    from dexkin.viz.viewer import view_trajectory

    tr = simulate_scenario(rolling, motion_input(rolling.grasp,
                                                 object_twist=[0, 0, 0, 0, 0, 0.2]), 0.3, steps=4)
    C = contact_frames(tr, rolling.grasp)
    with view_trajectory(tr, rolling.grasp, port=free_port()) as v:
        h = v.server.scene.get_handle_by_name("/cones/c0")
        assert h is not None and not h.visible
        v.cones.value = True
        assert h.visible
        for i in (len(tr) - 1, 0):
            v.slider.value = i
            for k in range(rolling.grasp.m):
                assert np.allclose(node_pose(v, f"/cones/c{k}"), C[i, k], atol=POSE_TOL)
                # the cone opens out of the object: −z of C_f is the recorded outward normal
                assert np.allclose(-node_pose(v, f"/cones/c{k}")[:3, 2],
                                   tr.contact_normal[i, k], atol=POSE_TOL)
