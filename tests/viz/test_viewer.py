"""The viser viewer (issue 19, item 2): scene nodes, joint sliders that re-solve closure, panel.

A server is started on a free port (viser serves from its own thread), driven through its
GUI handles, and its scene nodes read back.  Poses are checked against the finger's own
forward kinematics and the reference kinematics of the state reached; that state against the
reference closure residual; the panel's numbers against the analysis routines called here.
"""

from __future__ import annotations

import socket
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("viser")

from dexkin import analysis as an
from dexkin import stability as stab
from dexkin.app import build_scenario
from dexkin.exceptions import ArgumentError
from dexkin.io import load_scenario
from dexkin.viz.geometry import chain_skeleton
from dexkin.viz.viewer import view
from helpers import free_port, node_pose

#: Pose agreement of a scene node (float32 quaternions in viser: ~1e-7).
POSE_TOL = 1e-6


@pytest.fixture(scope="module")
def built():
    return build_scenario(load_scenario("examples/three_finger_sphere.yaml"))


@pytest.fixture
def viewer(built):
    v = view(built, port=free_port())
    yield v
    v.close()


def nodes(viewer) -> set[str]:
    return set(viewer.server.scene._handle_from_node_name)


def test_scene_has_the_bodies_links_frames_and_palm(viewer, built) -> None:
    g = built.grasp
    want = {"/object", "/palm", *(f"/tip{k}" for k in range(g.m)),
            *(f"/contacts/c{k}" for k in range(g.m)),
            *(f"/links/finger{i}" for i in range(len(g.fingers)))}
    assert want <= nodes(viewer)
    assert len(viewer.sliders) == g.n
    assert np.allclose([s.value for s in viewer.sliders], built.state.joint_angles(),
                       atol=1e-12)
    kin = g.kinematics(built.state)
    for k in range(g.m):
        assert np.allclose(node_pose(viewer, f"/contacts/c{k}"), kin.g_palm_contact[k],
                           atol=POSE_TOL)
    assert np.allclose(node_pose(viewer, "/object"), built.state.object_pose, atol=POSE_TOL)


def test_a_slider_move_re_solves_closure_and_updates_scene_and_panel(viewer, built) -> None:
    g = built.grasp
    before = {k: node_pose(viewer, f"/tip{k}") for k in range(g.m)}
    panel_before = viewer.panel.content
    th0 = built.state.joint_angles()
    target = th0[1] + 0.15
    viewer.sliders[1].value = target  # what a browser's slider does: the handle's value
    st = viewer.state
    assert "closed in" in viewer.status.content
    # the state reached is closed (reference residual) and the moved joint went the slider's way
    assert float(np.max(g.closure_residual(st))) <= built.scenario.tolerances.closure
    th = st.joint_angles()
    assert th[1] > th0[1] + 1e-3  # (closure takes back the part of the move into the object)
    assert np.allclose([s.value for s in viewer.sliders], th, atol=1e-12)  # sliders show it
    assert np.allclose(st.object_pose, built.state.object_pose)  # hold_object
    kin = g.kinematics(st)
    for k, c in enumerate(g.contacts):
        i = [f.name for f in g.fingers].index(c.finger)
        fk = g.fingers[i].forward_kinematics(st.finger_configs[i], c.link)
        assert np.allclose(node_pose(viewer, f"/tip{k}"), fk, atol=POSE_TOL)
        assert np.allclose(node_pose(viewer, f"/contacts/c{k}"), kin.g_palm_contact[k],
                           atol=POSE_TOL)
    moved = [k for k in range(g.m) if not np.allclose(node_pose(viewer, f"/tip{k}"),
                                                       before[k], atol=1e-9)]
    assert moved  # the finger of joint 1 moved
    # links: the segments run along the chain from its base to its tip
    seg = viewer.server.scene.get_handle_by_name("/links/finger0").points
    tip = g.fingers[0].serial_chain.forward_kinematics(st.finger_configs[0], None)[:3, 3]
    assert np.allclose(seg[-1, 1], tip, atol=1e-6)
    assert np.allclose(seg.reshape(-1, 3)[1:-1:2],
                       chain_skeleton(g.fingers[0].serial_chain, st.finger_configs[0])[1:-1],
                       atol=1e-6)
    # the panel: the library's numbers at the state reached
    c = an.classify(kin.G, kin.J_h)
    fc = stab.force_closure(kin)
    num = viewer.numbers
    assert (num.rank_G, num.rank_J_h) == (int(c.rank_G), int(c.rank_J_h))
    assert num.rank_J_oc == int(np.linalg.matrix_rank(kin.J_oc))
    assert num.manipulable == bool(an.manipulable(kin.J_oc, kin.J_f).manipulable)
    assert num.force_closure == bool(fc.force_closure)
    assert num.margin == pytest.approx(float(fc.margin), rel=1e-12)
    assert num.closure_residual == pytest.approx(float(np.max(g.closure_residual(st))),
                                                 rel=1e-9, abs=1e-15)
    assert viewer.panel.content == num.as_markdown() != panel_before
    assert f"{num.margin:.4g}" in viewer.panel.content


def test_the_object_follows_without_hold_object(built) -> None:
    with view(built, port=free_port(), hold_object=False) as v:
        th = built.state.joint_angles().copy()
        th[1] += 0.15
        assert v.set_theta(th)
        assert float(np.max(built.grasp.closure_residual(v.state))) <= 1e-6
        assert not np.allclose(v.state.object_pose, built.state.object_pose, atol=1e-9)
        assert np.allclose(node_pose(v, "/object"), v.state.object_pose, atol=POSE_TOL)


def test_a_theta_that_is_not_closed_is_reported_and_not_drawn(built) -> None:
    # a tolerance no Gauss-Newton step reaches: every projection fails
    with view(built, port=free_port(), closure_tol=1e-300) as v:
        before = node_pose(v, "/tip0")
        th = built.state.joint_angles().copy()
        th[0] += 0.1
        assert not v.set_theta(th)
        assert "cannot be closed" in v.status.content
        assert v.state is not None and np.array_equal(v.state.joint_angles(),
                                                      built.state.joint_angles())
        assert np.array_equal(node_pose(v, "/tip0"), before)


def test_urdf_hand_shows_its_palm_and_free_fingertips_have_no_sliders() -> None:
    hand = build_scenario(load_scenario("examples/hand_three_finger_sphere.yaml"))
    with view(hand, port=free_port()) as v:
        palm = [n for n in nodes(v) if n.startswith("/palm/")]
        assert palm
        assert len(v.sliders) == hand.grasp.n
    tips = build_scenario(load_scenario("examples/roll_egg_two_tips.yaml"))
    with view(tips, port=free_port()) as v:
        assert v.sliders == ()
        assert "no joint sliders" in v.status.content
        with pytest.raises(ArgumentError, match="no joint sliders"):
            v.set_theta(np.zeros(tips.grasp.n))


def test_bad_arguments(built) -> None:
    with pytest.raises(ArgumentError, match="GraspState"):
        view(built.grasp)
    with pytest.raises(ArgumentError, match="BuiltScenario"):
        view(42)
    with view(built, port=free_port()) as v, pytest.raises(ArgumentError, match="shape"):
        v.set_theta(np.zeros(built.grasp.n + 1))


def test_close_frees_the_port(built) -> None:
    port = free_port()
    v = view(built, port=port)
    v.close()
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", port))


def test_importing_dexkin_does_not_import_viser() -> None:
    code = "import dexkin, dexkin.viz, sys; print('viser' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.split() == ["False"]


# ---------------------------------------------------------------------------- trajectories
@pytest.fixture(scope="module")
def rolling():
    """A URDF hand rolling a sphere: chain joints, a palm, samples that move."""
    from dexkin.app.motion import motion_input
    from dexkin.app.simulate import simulate_scenario

    b = build_scenario(load_scenario("examples/hand_three_finger_rolling.yaml"))
    tr = simulate_scenario(b, motion_input(b.grasp, object_twist=[0, 0, 0, 0, 0, 0.2]), 0.3,
                           steps=4)
    assert len(tr) == 5
    return b, tr


def test_the_time_slider_poses_the_nodes_at_the_recorded_samples(rolling) -> None:
    from dexkin.viz.viewer import view_trajectory

    b, tr = rolling
    g = b.grasp
    with view_trajectory(tr, g, port=free_port()) as v:
        assert {"/object", *(f"/contacts/c{k}" for k in range(g.m))} <= nodes(v)
        assert any(n.startswith("/palm/") for n in nodes(v))
        assert any(n.startswith("/tip") for n in nodes(v))
        assert v.slider.max == len(tr) - 1 and v.sample == 0
        seen = {}
        for i in (len(tr) - 1, 2, 0):
            v.slider.value = i  # what a browser's time slider does
            assert v.sample == i
            assert np.allclose(node_pose(v, "/object"), tr.object_pose[i], atol=POSE_TOL)
            for name in nodes(v):
                if name.startswith("/tip"):
                    k = int(name[4:])
                    assert np.allclose(node_pose(v, name), tr.tip_pose[i, k], atol=POSE_TOL)
            for k in range(g.m):  # C_f: at the recorded point, z into the object
                C = node_pose(v, f"/contacts/c{k}")
                assert np.allclose(C[:3, 3], tr.contact_point[i, k], atol=POSE_TOL)
                assert np.allclose(C[:3, 2], -tr.contact_normal[i, k], atol=POSE_TOL)
            # the links end at the chain's tip for the recorded joint angles
            seg = v.server.scene.get_handle_by_name("/links/finger0").points
            n0 = g.fingers[0].num_joints
            tip = g.fingers[0].serial_chain.forward_kinematics(tr.theta[i, :n0], None)
            assert np.allclose(seg[-1, 1], tip[:3, 3], atol=1e-6)
            assert f"t = **{tr.t[i]:.4g}**" in v.panel.content
            assert f"closure residual: {tr.closure_residual[i]:.3g}" in v.panel.content
            seen[i] = {n: node_pose(v, n) for n in ("/object", "/contacts/c0")}
        last = len(tr) - 1
        assert not np.allclose(seen[0]["/object"], seen[last]["/object"], atol=1e-6)
        assert not np.allclose(seen[0]["/contacts/c0"], seen[last]["/contacts/c0"], atol=1e-6)
        v.set_sample(-1)
        assert v.sample == last and v.slider.value == last
        with pytest.raises(ArgumentError, match="sample must be an index"):
            v.set_sample(len(tr))


def test_play_steps_to_the_last_sample_and_the_goal_is_ghosted(rolling) -> None:
    import time

    from dexkin.viz.viewer import view_trajectory

    b, tr = rolling
    goal = tr.object_pose[-1]
    with view_trajectory(tr, b.grasp, port=free_port(), goal_pose=goal, fps=200) as v:
        h = v.server.scene.get_handle_by_name("/goal")
        assert h is not None and h.opacity is not None and h.opacity < 1
        assert np.allclose(node_pose(v, "/goal"), goal, atol=POSE_TOL)
        assert "goal pose" in v.panel.content
        v.start_playing()
        deadline = time.monotonic() + 10
        while v.sample < len(tr) - 1 and time.monotonic() < deadline:
            time.sleep(0.01)
        v.stop_playing()
        assert v.sample == len(tr) - 1 == v.slider.value
        assert np.allclose(node_pose(v, "/object"), tr.object_pose[-1], atol=POSE_TOL)


def test_the_panel_lists_the_events_so_far() -> None:
    from dexkin.app.motion import motion_input
    from dexkin.app.simulate import simulate_scenario
    from dexkin.viz.viewer import view_trajectory

    b = build_scenario(load_scenario("examples/hand_three_finger_rolling.yaml"))
    tr = simulate_scenario(b, motion_input(b.grasp, joint_velocities=0.1 * np.ones(b.grasp.n)),
                           0.3, steps=4)  # stops at once: one sample, one event
    assert len(tr) == 1 and len(tr.events) == 1
    e = tr.events[0]
    with view_trajectory(tr, b.grasp, port=free_port()) as v:
        assert "events so far: 1" in v.panel.content
        assert f"t = {e.time:.4g}: {e.kind} (stopped): {e.detail}" in v.panel.content


def test_bad_trajectories_give_one_clear_error(rolling, built, tmp_path) -> None:
    from dexkin.exceptions import NotFoundError
    from dexkin.viz.viewer import view_trajectory

    b, tr = rolling
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip archive")
    with pytest.raises(ArgumentError, match=r"bad\.npz is not a dexkin trajectory file"):
        view_trajectory(bad, b.grasp, port=free_port())
    with pytest.raises(NotFoundError, match="no such trajectory file"):
        view_trajectory(tmp_path / "missing.npz", b.grasp, port=free_port())
    with pytest.raises(ArgumentError, match="needs the grasp"):
        view_trajectory(tr, None, port=free_port())
    paper = build_scenario(load_scenario("examples/paper_section3.yaml"))
    with pytest.raises(ArgumentError, match="does not match the trajectory"):
        view_trajectory(tr, paper.grasp, port=free_port())
    with pytest.raises(ArgumentError, match="goal_pose"):
        view_trajectory(tr, b.grasp, goal_pose=np.eye(3), port=free_port())
