"""MuJoCo replays with mesh geoms: a MeshSurface object or fingertip is an inline <mesh> asset
(MuJoCo collides its convex hull, the mesh moved out by its deviation: dexkin.physics.mujoco_model).

Measured (0.2 s of the rolled tilt of tests/physics/test_mujoco_replay.py, 20 steps, default
settings): the shipped egg mesh held by the three-finger hand, object position error 3.2e-6 m
over 9.7 mm (0.03 %), rotation 2.4e-4 rad over 0.12 rad (0.2 %), against 5.2e-7 m and 5.2e-6
rad for the analytic ball: the facets (deviation 5.5e-5 m) dominate.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco", reason="the MuJoCo replay needs MuJoCo: pip install "
                                     "'dexkin[mujoco]'")
pytest.importorskip("trimesh", reason="meshes need trimesh: pip install 'dexkin[mesh]'")
pytest.importorskip("yourdfpy", reason="URDF import needs yourdfpy: pip install 'dexkin[urdf]'")


from dexkin.app import build_scenario
from dexkin.io import load_scenario
from dexkin.physics import MujocoSettings, build_mjcf, replay_mujoco
from dexkin.surfaces.mesh import MeshSurface
from dexkin.trajectory import SimulationOptions, simulate
from helpers import mesh_tip_scenario, rolled_object_twist

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
REPLAY_RTOL = 0.01


def _rolled_replay(path: Path):
    """Simulate 0.2 s of the rolled tilt (the projection of a tilt about the palm's x axis onto
    the twists that can be rolled) and replay it; (grasp, report)."""
    built = build_scenario(load_scenario(path))
    g = built.grasp
    V_wanted = np.array([0, 0, 0, 0.6, 0, 0])
    rolled = rolled_object_twist(g, V_wanted)

    tr = simulate(g, built.state, "object", rolled, 0.2, options=SimulationOptions(steps=20))
    assert not tr.events
    return g, replay_mujoco(tr, g)


def _err(rep, what: str) -> float:
    return float(np.max(getattr(rep, f"object_{what}_error")))


@pytest.fixture(scope="module")
def sphere_replay():
    return _rolled_replay(EXAMPLES / "hand_three_finger_sphere.yaml")[1]


@pytest.mark.slow
def test_egg_mesh_object_replays_close_to_dexkin(sphere_replay) -> None:
    g, rep = _rolled_replay(EXAMPLES / "hand_three_finger_egg.yaml")
    print(rep.as_text())
    obj = g.object_surface
    assert isinstance(obj, MeshSurface)
    assert rep.contacts_lost == 0
    assert rep.rotation_travel == pytest.approx(sphere_replay.rotation_travel, rel=0.05)
    assert rep.relative_position_error < REPLAY_RTOL, rep.as_text()
    assert rep.relative_rotation_error < REPLAY_RTOL, rep.as_text()
    # The facets' error is bounded by the mesh's deviation (a displacement of the contact
    # points, about 2 cm from the axis), and larger than the analytic ball's.
    assert _err(rep, 'position') < obj.deviation
    assert _err(rep, 'rotation') < obj.deviation / 0.02
    assert _err(rep, 'rotation') > _err(sphere_replay, 'rotation')


@pytest.mark.slow
def test_mesh_fingertips_replay_like_sphere_fingertips(tmp_path, sphere_replay) -> None:
    """The sphere scenario with icosphere-mesh fingertips (URDF <mesh>): the replay follows
    dexkin as the sphere fingertips' does, with the facets' error on top."""
    g, rep = _rolled_replay(mesh_tip_scenario(tmp_path, 3))
    print(rep.as_text())
    dev = max(c.surface.deviation for c in g.contacts)
    assert rep.contacts_lost == 0
    assert rep.relative_position_error < REPLAY_RTOL, rep.as_text()
    assert rep.relative_rotation_error < REPLAY_RTOL, rep.as_text()
    assert _err(rep, 'position') < _err(sphere_replay, 'position') + dev
    assert _err(rep, 'rotation') < _err(sphere_replay, 'rotation') + dev / 0.025


def test_mesh_geoms_in_the_mjcf(tmp_path) -> None:
    """Mesh assets hold the surface's mesh moved out along the vertex normals by its deviation
    (+ the squeeze for fingertips); MuJoCo places the geoms where dexkin does."""
    import mujoco

    built = build_scenario(load_scenario(mesh_tip_scenario(tmp_path, 3)))
    g = built.grasp
    th = tuple(np.asarray(c) for c in built.state.finger_configs)
    s = MujocoSettings(squeeze=1e-3)
    xml = build_mjcf(g, built.state.object_pose, th, s)
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    for i, fin in enumerate(g.fingers):
        q = fin.serial_chain.coupling @ th[i]
        for j in range(len(q)):
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"finger{i}_joint{j}")
            data.qpos[model.jnt_qposadr[jid]] = q[j]
    mujoco.mj_kinematics(model, data)
    for k, c in enumerate(g.contacts):
        surf = c.surface
        assert isinstance(surf, MeshSurface)
        mid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_MESH, f"contact{k}_mesh")
        V, Fi = surf.mesh
        assert int(model.mesh_facenum[mid]) == len(Fi)
        gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"contact{k}")
        va, vn = int(model.mesh_vertadr[mid]), int(model.mesh_vertnum[mid])
        # MuJoCo stores the vertices in the mesh's inertial frame: back to the world.
        world = (data.geom_xmat[gid].reshape(3, 3) @ model.mesh_vert[va:va + vn].T).T \
            + data.geom_xpos[gid]
        i = [f.name for f in g.fingers].index(c.finger)
        g_pc = g.fingers[i].forward_kinematics(th[i]) @ c.surface_pose
        centre = g_pc[:3, 3]
        radii = np.linalg.norm(world - centre, axis=1)
        want = np.linalg.norm(V, axis=1) + surf.deviation + s.squeeze * surf.length_scale
        # (MuJoCo stores mesh vertices in float32: 1e-8 of 1 cm.)
        assert surf.deviation > 1e-6
        np.testing.assert_allclose(np.sort(radii), np.sort(want), atol=1e-8)
