"""URDF ``<mesh>`` collision geometry as a fingertip MeshSurface: file resolution, scale, the
collision origin, and a hand with icosphere-mesh fingertips analysed like the same hand with
``<sphere>`` fingertips."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("yourdfpy", reason="URDF import needs yourdfpy: pip install 'dexkin[urdf]'")
pytest.importorskip("trimesh", reason="meshes need trimesh: pip install 'dexkin[mesh]'")

import trimesh

from dexkin.app import analyze, build_scenario
from dexkin.exceptions import UrdfError
from dexkin.fingers import load_urdf
from dexkin.io import load_scenario
from dexkin.lie import se3
from dexkin.surfaces.mesh import MeshSurface
from helpers import mesh_tip_scenario

ROOT = Path(__file__).resolve().parents[2]
R = 0.01

URDF = """
<robot name="mesh_finger">
  <link name="palm"/>
  <link name="l1"/>
  <link name="tip">
    <collision><origin xyz="0.001 0.002 0.003" rpy="0.3 -0.2 0.1"/>
      <geometry><mesh filename="%s"%s/></geometry></collision>
  </link>
  <joint name="j1" type="revolute"><parent link="palm"/><child link="l1"/>
    <origin xyz="0 0 0.01"/><axis xyz="0 1 0"/>
    <limit lower="-1.0" upper="1.0" effort="1" velocity="1"/></joint>
  <joint name="tip_fixed" type="fixed"><parent link="l1"/><child link="tip"/>
    <origin xyz="0 0 0.04"/></joint>
</robot>
"""


def _finger(tmp_path: Path, filename: str, scale: str = "", folder: str = "robot"):
    d = tmp_path / folder
    d.mkdir(parents=True, exist_ok=True)
    p = d / "finger.urdf"
    p.write_text(URDF % (filename, f' scale="{scale}"' if scale else ""))
    return load_urdf(p).finger("palm", "tip")


@pytest.mark.parametrize("suffix", ["stl", "obj"])
def test_mesh_collision_is_the_fitted_sphere_at_the_collision_origin(tmp_path, suffix) -> None:
    (tmp_path / "robot" / "meshes").mkdir(parents=True)
    trimesh.creation.icosphere(subdivisions=3, radius=R).export(
        tmp_path / "robot" / "meshes" / f"tip.{suffix}")
    f = _finger(tmp_path, f"meshes/tip.{suffix}")
    fs = f.collision_surface()
    s = fs.surface
    assert isinstance(s, MeshSurface) and fs.link is None and "mesh 'meshes/tip." in fs.source
    # The pose is the collision origin, as for the other primitives.
    col = f.model.collisions("tip")[0]
    np.testing.assert_allclose(fs.pose, col.origin, atol=1e-15)
    np.testing.assert_allclose(fs.pose[:3, 3], [0.001, 0.002, 0.003], atol=1e-15)
    # Points and normals of the chart are the analytic sphere's (centre at the surface frame's
    # origin), within the fit's error (its deviation from the mesh, and the normal's O(h^3)).
    u = np.linspace(-0.9, 0.9, 7)
    al = np.stack(np.meshgrid(u, u), axis=-1).reshape(-1, 2)
    p = s.point(al)
    n = s.normal(al)
    assert np.max(np.abs(np.linalg.norm(p, axis=1) - R)) < s.deviation + 1e-9
    np.testing.assert_allclose(n, p / np.linalg.norm(p, axis=1, keepdims=True), atol=1e-3)
    # The curvature is the sphere's 1/R within a few 1e-3 at 1280 faces.
    np.testing.assert_allclose(np.linalg.eigvalsh(s.curvature([0.0, 0.0])) * R, 1.0, atol=5e-3)


def test_mesh_scale_uniform_and_per_axis_and_package_names(tmp_path) -> None:
    mm = trimesh.creation.icosphere(subdivisions=3, radius=1000 * R)
    pkg = tmp_path / "my_pkg"
    (pkg / "meshes").mkdir(parents=True)
    mm.export(pkg / "meshes" / "tip_mm.stl")
    # package://my_pkg/... resolves against the URDF's ancestor folder named my_pkg.
    f = _finger(tmp_path, "package://my_pkg/meshes/tip_mm.stl", "0.001 0.001 0.001",
                folder="my_pkg/urdf")
    s = f.collision_surface().surface
    assert np.linalg.norm(s.point([0.3, -0.2])) == pytest.approx(R, abs=s.deviation + 1e-9)
    # A per-axis scale gives an ellipsoid (x/a)^2 + (y/b)^2 + (z/c)^2 = 1.
    abc = np.array([0.5, 0.7, 1.0]) * 1e-3
    f2 = _finger(tmp_path, "package://my_pkg/meshes/tip_mm.stl", " ".join(map(str, abc)),
                 folder="my_pkg/urdf")
    e = f2.collision_surface().surface
    u = np.linspace(-0.8, 0.8, 5)
    pts = e.point(np.stack(np.meshgrid(u, u), axis=-1).reshape(-1, 2))
    level = np.linalg.norm(pts / (abc * 1000 * R), axis=1)
    np.testing.assert_allclose(level, 1.0, atol=2e-3)
    assert np.isclose(e.point([0.0, 0.0])[2], 1000 * R * abc[2], rtol=2e-3)  # anchor: top z


@pytest.mark.parametrize(("filename", "scale", "match"), [
    ("package://other_pkg/meshes/tip.stl", "", "mesh 'package://other_pkg/meshes/tip.stl' not "
     "found relative to the URDF file .*no ROS package path"),
    ("http://example.com/tip.stl", "", "only file names, file:// and package://"),
    ("missing.stl", "", "collision 0 of link 'tip' is a mesh 'missing.stl': .*missing.stl"),
    ("tip.stl", "0.001 -0.001 0.001", r"scale must be positive; got \[0.001, -0.001, 0.001\]"),
])
def test_mesh_collision_errors(tmp_path, filename, scale, match) -> None:
    (tmp_path / "robot").mkdir()
    trimesh.creation.icosphere(subdivisions=2).export(tmp_path / "robot" / "tip.stl")
    f = _finger(tmp_path, filename, scale)
    with pytest.raises(UrdfError, match=match):
        f.collision_surface()


def test_hand_with_mesh_fingertips_analyses_like_the_sphere_hand(tmp_path) -> None:
    """The shipped sphere scenario, its fingertip spheres replaced by an icosphere mesh (the
    collision origin turned so that the mesh chart, anchored at its top z, faces the contact).
    G, J_h and J_f agree within 1e-4; J_oc carries the fitted curvature's error, so it agrees
    within that error (measured on the fingertip surface against 1/r)."""
    mesh_tip_scenario(tmp_path, 3)
    ref = analyze(build_scenario(load_scenario(ROOT / "examples/hand_three_finger_sphere.yaml")))
    built = build_scenario(load_scenario(tmp_path / "scn.yaml"))
    assert all(isinstance(c.surface, MeshSurface) for c in built.grasp.contacts)
    got = analyze(built).as_dict()
    want = ref.as_dict()
    for key in ("G", "J_h", "J_f"):
        np.testing.assert_allclose(got["singular_values"][key], want["singular_values"][key],
                                   atol=1e-4, err_msg=key)
    k_err = max(float(np.max(np.abs(np.linalg.eigvalsh(c.surface.curvature(
        got["contacts"][i]["eta"]["alpha_f"])) * R - 1.0)))
        for i, c in enumerate(built.grasp.contacts))
    sv, sv0 = (np.array(d["singular_values"]["J_oc"]) for d in (got, want))
    assert 1e-4 < k_err < 1e-2
    assert np.max(np.abs(sv - sv0) / sv0) < k_err
    assert got["force_closure_margin"] == pytest.approx(want["force_closure_margin"], rel=1e-4)


def test_mesh_collision_anchor_and_smoothing(tmp_path) -> None:
    """``anchor`` (link frame) and ``smoothing`` reach the MeshSurface; primitives refuse them."""
    (tmp_path / "robot" / "meshes").mkdir(parents=True)
    trimesh.creation.icosphere(subdivisions=3, radius=R).export(
        tmp_path / "robot" / "meshes" / "tip.stl")
    f = _finger(tmp_path, "meshes/tip.stl")
    col = f.model.collisions("tip")[0]
    # a point beside the sphere, in the link frame: the chart is anchored at the surface point
    # nearest to it, so its normal there points from the sphere's centre towards it
    side = se3.transform_points(col.origin, np.array([R, 0.0, 0.0]) * 1.5)
    fs = f.collision_surface(anchor=side, smoothing=0.004)
    s = fs.surface
    assert isinstance(s, MeshSurface)
    direction = se3.transform_points(se3.inverse(col.origin), side)
    np.testing.assert_allclose(s.normal([0.0, 0.0]), direction / np.linalg.norm(direction),
                               atol=1e-3)
    default = f.collision_surface().surface
    assert not np.allclose(default.normal([0.0, 0.0]), s.normal([0.0, 0.0]), atol=1e-2)
    ref = MeshSurface.from_file(tmp_path / "robot" / "meshes" / "tip.stl", smoothing=0.004,
                                anchor=direction)
    np.testing.assert_array_equal(s.anchor, ref.anchor)
    assert s.deviation == ref.deviation


def test_anchor_on_a_primitive_is_refused(tmp_path) -> None:
    p = tmp_path / "f.urdf"
    p.write_text(URDF.replace('<mesh filename="%s"%s/>', '<sphere radius="0.01"/>'))
    f = load_urdf(p).finger("palm", "tip")
    with pytest.raises(UrdfError, match="anchor and smoothing apply to mesh collisions only"):
        f.collision_surface(anchor=[0.0, 0.0, 0.01])
