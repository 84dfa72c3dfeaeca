"""planning.collision on MJCF geoms and on a mesh object (the shipped rounded box).

The MJCF capsules are checked to contain points of MuJoCo's own geoms; the distances to the
box are checked against trimesh's closest points on the mesh file itself (not on dexkin's hull).
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from dexkin.lie import se3
from dexkin.planning import collision
from dexkin.planning.collision import clearance, finger_capsules, segment_distance


def _geom_points(kind: str, size: np.ndarray) -> np.ndarray:
    """Points of a geom's boundary in its frame (MuJoCo's size conventions)."""
    a = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    if kind in ("cylinder", "capsule"):
        rim = np.stack([size[0] * np.cos(a), size[0] * np.sin(a), 0 * a], -1)
        pts = np.concatenate([rim + [0, 0, z] for z in (-size[1], size[1])])
        if kind == "capsule":
            pts = np.concatenate([pts, [[0, 0, size[1] + size[0]], [0, 0, -size[1] - size[0]]]])
        return pts
    if kind == "sphere":
        return np.stack([size[0] * np.cos(a), size[0] * np.sin(a), 0 * a], -1)
    if kind == "box":
        return np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T * size
    raise AssertionError(kind)


def test_mjcf_capsules_contain_the_geoms() -> None:
    pytest.importorskip("mujoco")
    from dexkin.fingers.mjcf import load_mjcf

    model = load_mjcf("dexkin:dexkin_shadow_like")
    fins = (model.finger("palm", "lftip", name="lf"), model.finger("palm", "thtip", name="th"))
    grasp = SimpleNamespace(fingers=fins, contacts=())
    caps = finger_capsules(grasp)  # type: ignore[arg-type]
    checked = set()
    for fin, cap in zip(fins, caps, strict=True):
        assert not cap.contact.any()  # no contacts in this grasp
        i = 0
        for body in fin.body_names:
            k, off = fin.body_frame(body)
            if k == 0:
                continue
            for geom in fin.collision_geoms(body):
                if geom.kind not in ("cylinder", "capsule", "sphere", "box"):
                    continue
                assert cap.source[i] == f"MJCF {geom.kind} {geom.index} of body {body!r}"
                assert cap.link[i] == k
                pts = se3.transform_points(off @ geom.pose, _geom_points(geom.kind, geom.size))
                d = segment_distance(cap.p0[i], cap.p1[i], pts, pts)
                assert np.all(d <= cap.radius[i] + 1e-12)
                checked.add(geom.kind)
                i += 1
        assert i == len(cap)
    assert {"cylinder", "sphere", "box"} <= checked


@pytest.fixture(scope="module")
def box_hand():
    from dexkin.app import build_scenario
    from dexkin.io import load_scenario

    return build_scenario(load_scenario("examples/hand_three_finger_box.yaml"))


def test_mesh_object_against_trimesh(box_hand) -> None:
    pytest.importorskip("coal")
    trimesh = pytest.importorskip("trimesh")
    grasp, st = box_hand.grasp, box_hand.state
    V, _ = grasp.object_surface.mesh
    assert np.array_equal(collision._hull_points(grasp.object_surface), V)
    mesh = trimesh.load(Path("examples/meshes/rounded_box.ply"), force="mesh")
    # the scenario's mesh is the file's, as loaded (same vertices up to order)
    assert np.allclose(np.sort(mesh.vertices, axis=0), np.sort(V, axis=0), atol=1e-12)
    caps = finger_capsules(grasp)
    rng = np.random.default_rng(9)
    cfgs = tuple(c + 0.15 * rng.normal(size=(3,) + c.shape) for c in st.finger_configs)
    cl = clearance(grasp, st.object_pose, cfgs, fingers=caps)
    g_surf_palm = se3.inverse(st.object_pose @ grasp.object_surface_pose)
    s = np.linspace(0, 1, 41)
    checked = 0
    for b in range(3):
        for f, (fin, cap) in enumerate(zip(grasp.fingers, caps, strict=True)):
            for i, (k, p0, p1, r) in enumerate(zip(cap.link, cap.p0, cap.p1, cap.radius,
                                                   strict=True)):
                if cl.links[f][b, i] + r <= 1e-4:
                    continue  # the segment touches or enters the box: not a distance to check
                g = g_surf_palm @ fin.forward_kinematics(cfgs[f][b], int(k))
                a, e = se3.transform_points(g, p0), se3.transform_points(g, p1)
                d = trimesh.proximity.closest_point(mesh, a + s[:, None] * (e - a))[1]
                j = int(np.argmin(d))  # then finely around the best sample
                t = np.linspace(s[max(j - 1, 0)], s[min(j + 1, 40)], 81)
                dist = trimesh.proximity.closest_point(mesh, a + t[:, None] * (e - a))[1].min()
                assert cl.links[f][b, i] == pytest.approx(dist - r, abs=1e-6)
                checked += 1
    assert checked >= 20
    # contacting tips: at zero to the fitted surface's deviation from the mesh (~µm)
    one = clearance(grasp, st.object_pose, st.finger_configs, fingers=caps)
    assert np.all(np.abs(one.object) < 1e-5)
