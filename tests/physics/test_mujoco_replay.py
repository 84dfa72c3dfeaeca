"""MuJoCo replays of rolling motions agree with dexkin's prediction.

Measured with the default settings (MujocoSettings: dt = 1e-4 s, condim 4, elliptic cones,
solref (2 dt, 1), noslip 20 iterations, squeeze 2e-4 of the fingertip radius):

* two free fingertips rolling a ball (helical motion, contacts kept antipodal): object position
  error 1.2e-7 m over a travel of 1.1 cm (0.001 %), rotation error 6.7e-5 rad over 0.5 rad
  (0.013 %), contact points 0.013 % of their travel over the ball;
* the shipped three-finger hand rolling a ball (a rolled tilt of 0.3 rad with 2.5 cm of
  travel): position 0.009 %, rotation 0.004 %, contact points 0.19 % of their travel over the
  ball.

The residual rotation error is geometric: it is proportional to the squeeze (the enlarged
fingertip rolls with a slightly larger radius).  The tests allow 1 % of the travel.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco", reason="the MuJoCo replay needs MuJoCo: pip install "
                                     "'dexkin[mujoco]'")

from dexkin.app import build_scenario
from dexkin.app.replay import replay_file
from dexkin.exceptions import DexkinError
from dexkin.fingers import FreeFinger
from dexkin.grasp import Grasp, SurfaceContact
from dexkin.io import load_scenario
from dexkin.physics import MujocoSettings, build_mjcf, replay_mujoco
from dexkin.surfaces import Plane, Sphere
from dexkin.trajectory import SimulationOptions, simulate
from helpers import rolled_object_twist

#: The agreement required: 1 % of the object's travel (translation and rotation separately)
#: and of each contact's travel over the object.
REPLAY_RTOL = 0.01
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def ball_between_fingertips(model="pure_rolling"):
    R, r = 0.03, 0.01
    g = Grasp([FreeFinger("left"), FreeFinger("right")],
              [SurfaceContact(f, model, surface=Sphere(r)) for f in ("left", "right")],
              object_surface=Sphere(R))
    st = g.state(np.eye(4), eta=np.array([[0, 0, 0, 0, 0], [0, np.pi, 0, 0, 0]], float))
    return g, st


@pytest.fixture(scope="module")
def ball_roll():
    """The ball turns about the vertical at 1 rad/s while moving 2 cm/s up and 1 cm/s sideways
    (body axes); both contacts run along the ball's equator so that they stay antipodal in the
    palm: η̇_gc = α̇_o = (0, ω) for both (v is minus the longitude)."""
    g, st = ball_between_fingertips()
    w = 1.0
    V = np.array([0, 0.01, 0.02, 0, 0, w, 0, w, 0, w])
    tr = simulate(g, st, "dextrous", V, 0.5, options=SimulationOptions(steps=100))
    assert not tr.events
    return g, tr


def test_two_fingertip_ball_roll_agrees_with_dexkin(ball_roll) -> None:
    g, tr = ball_roll
    rep = replay_mujoco(tr, g)
    print(rep.as_text())
    assert rep.travel > 0.01 and rep.rotation_travel == pytest.approx(0.5)
    assert rep.relative_position_error < REPLAY_RTOL, rep.as_text()
    assert rep.relative_rotation_error < REPLAY_RTOL, rep.as_text()
    assert rep.relative_contact_error < REPLAY_RTOL, rep.as_text()
    assert rep.contacts_lost == 0
    assert rep.settings["condim"] == [4, 4] and rep.settings["cone"] == "elliptic"
    assert rep.settings["solref"] == [2e-4, 1.0] and rep.settings["noslip_iterations"] >= 10
    assert "MuJoCo replay of 0.5 s" in rep.as_text()


def test_the_error_is_the_squeeze(ball_roll) -> None:
    """Five times the squeeze, five times the rotation error: the deviation is the geometric
    effect of the enlarged fingertips, not slip."""
    g, tr = ball_roll
    a = replay_mujoco(tr, g, settings=MujocoSettings(squeeze=2e-4))
    b = replay_mujoco(tr, g, settings=MujocoSettings(squeeze=1e-3))
    ratio = b.relative_rotation_error / a.relative_rotation_error
    assert 4 < ratio < 6, ratio


def test_shipped_hand_rolling_motion_agrees_with_dexkin(tmp_path) -> None:
    """The three-finger URDF hand tilts the ball about the palm's x axis while rolling it: the
    object twist is the projection of (0, 0, 0, 0.6, 0, 0) onto the twists that can be rolled
    ({V : Gᵀ V ∈ R(J_h)}) at each state.  Replayed from the saved trajectory file, as the
    command line does."""
    scn = tmp_path / "hand.yaml"   # the example, with the shipped hand named by dexkin:
    scn.write_text((EXAMPLES / "hand_three_finger_sphere.yaml").read_text().replace(
        "../src/dexkin/data/hands/three_finger.urdf", "dexkin:three_finger"))
    built = build_scenario(load_scenario(scn))
    g = built.grasp
    V_wanted = np.array([0, 0, 0, 0.6, 0, 0])
    rolled = rolled_object_twist(g, V_wanted)

    tr = simulate(g, built.state, "object", rolled, 0.5, options=SimulationOptions(steps=60))
    assert not tr.events
    # The trajectory file records its scenario as dexkin.app.simulate_scenario does.
    tr = replace(tr, metadata=tr.metadata | {"scenario_yaml": scn.read_text(),
                                             "scenario_path": str(scn)})
    path = tr.save(tmp_path / "roll.npz")
    rep = replay_file(path, engine="mujoco")
    print(rep.as_text())
    assert rep.travel > 0.02 and rep.rotation_travel > 0.25
    assert rep.relative_position_error < REPLAY_RTOL, rep.as_text()
    assert rep.relative_rotation_error < REPLAY_RTOL, rep.as_text()
    assert rep.relative_contact_error < REPLAY_RTOL, rep.as_text()
    assert rep.contacts_lost == 0
    d = rep.as_dict()
    assert d["engine"] == "mujoco" and d["settings"]["condim"] == [4, 4, 4]


def test_only_rolling_motions_are_replayed(ball_roll) -> None:
    _, tr = ball_roll
    g_slide, _ = ball_between_fingertips("sliding")
    with pytest.raises(DexkinError, match="uses the 'sliding' model, which is not a rolling "
                                          "motion"):
        replay_mujoco(tr, g_slide)
    # A trajectory stopped because its joint velocities break the contacts.
    g2, st = ball_between_fingertips()
    theta_dot = np.zeros(12)
    theta_dot[0] = 1.0  # push the left fingertip into the ball
    stopped = simulate(g2, st, "forward", theta_dot, 0.1, options=SimulationOptions(steps=5))
    with pytest.raises(DexkinError, match="only motions that can be rolled are replayed"):
        replay_mujoco(stopped, g2)


def test_bad_inputs(ball_roll, tmp_path) -> None:
    _, tr = ball_roll
    path = tr.save(tmp_path / "t.npz")
    with pytest.raises(DexkinError, match="unknown replay engine 'bullet'; engines: mujoco"):
        replay_file(path, None, engine="bullet")
    with pytest.raises(DexkinError, match="does not name its scenario; give the scenario"):
        replay_file(path)
    with pytest.raises(DexkinError, match=r"MujocoSettings\.dt must be a positive number"):
        MujocoSettings(dt=0)
    plane = Grasp([FreeFinger("f")], [SurfaceContact("f", "pure_rolling", surface=Plane())],
                  object_surface=Sphere(1.0))
    with pytest.raises(DexkinError, match="mesh and spherical finger surfaces only; got Plane"):
        build_mjcf(plane, np.eye(4), (np.eye(4),))


def test_mjcf_has_dexkin_kinematics() -> None:
    """The MJCF chain is dexkin's PoE: MuJoCo's fingertip pose equals forward_kinematics."""
    import mujoco

    built = build_scenario(load_scenario(EXAMPLES / "hand_four_finger_ellipsoid.yaml"))
    g = built.grasp
    th = [np.array([0.1, 0.3, 0.5, 0.2]) * (i + 1) for i in range(4)]
    xml = build_mjcf(g, built.state.object_pose, tuple(th), MujocoSettings(squeeze=0.0))
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    for i in range(len(g.fingers)):
        for j in range(4):
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"finger{i}_joint{j}")
            data.qpos[model.jnt_qposadr[jid]] = th[i][j]
    mujoco.mj_kinematics(model, data)
    for k, c in enumerate(g.contacts):
        gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"contact{k}")
        i = [f.name for f in g.fingers].index(c.finger)
        expected = g.fingers[i].forward_kinematics(th[i]) @ c.surface_pose
        np.testing.assert_allclose(data.geom_xpos[gid], expected[:3, 3], atol=1e-12)
        np.testing.assert_allclose(data.geom_xmat[gid].reshape(3, 3), expected[:3, :3],
                                   atol=1e-12)
