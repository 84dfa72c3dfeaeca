"""Mesh objects in scenario files: ``surface: {type: mesh, file: PATH, scale: S}`` and contacts
placed on them by ``object_point`` (issue 16, items 2-3), on the shipped egg mesh.

The egg (examples/meshes/egg.ply) tessellates Hügelschäffer's egg curve exactly at its
vertices, so the contacts are checked against the exact egg: the point (on its widest circle)
and the outward normal (the gradient of its implicit equation).  Needs trimesh.
"""

from __future__ import annotations

import math
import shutil
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("trimesh")

from dexkin.app import analyze, build_scenario
from dexkin.exceptions import DexkinError
from dexkin.io import ScenarioError, load_scenario
from dexkin.surfaces.mesh import MeshSurface
from dexkin.surfaces.registry import scenario_surfaces, surface_registered

MESHES = Path(__file__).resolve().parents[2] / "examples" / "meshes"
#: The egg's dimensions (examples/meshes/README.md): length, breadth, shift of the widest section.
L, B, W = 0.056, 0.042, 0.004


@pytest.fixture(autouse=True)
def mesh_type() -> Iterator[None]:
    """The scenario type ``mesh``: registered by dexkin.surfaces.mesh, or here until it is."""
    if any(e.name == "mesh" for e in scenario_surfaces()):
        yield
        return
    from dexkin.surfaces.mesh import SCENARIO_PARAMS, mesh_from_scenario

    with surface_registered(MeshSurface, "mesh", *SCENARIO_PARAMS, build=mesh_from_scenario):
        yield


def egg_normal(p: np.ndarray) -> np.ndarray:
    """The exact egg's outward normal at p: ∇ of r²(L² − 8wz + 4w²) − (B/2)²(L² − 4z²)."""
    x, y, z = p
    q = L**2 - 8 * W * z + 4 * W**2
    g = np.array([2 * x * q, 2 * y * q, -8 * W * (x * x + y * y) + (B / 2) ** 2 * 8 * z])
    return g / np.linalg.norm(g)


def write(folder: Path, points: list[list[float]], extra: str = "") -> Path:
    shutil.copy(MESHES / "egg.ply", folder / "egg.ply")
    contacts = "".join(
        f"  - {{finger: f{k}, model: pure_rolling, object_point: {p}, "
        f"eta: {{alpha_f: [0, 0], psi: 0}}}}\n" for k, p in enumerate(points))
    fingers = "".join(f"  - {{name: f{k}, type: free, surface: {{type: sphere, radius: 0.008}}}}\n"
                      for k in range(len(points)))
    path = folder / "egg.yaml"
    path.write_text(f"object:\n  surface: {{type: mesh, file: egg.ply{extra}}}\n"
                    f"fingers:\n{fingers}contacts:\n{contacts}")
    return path


def test_contacts_placed_on_the_egg_mesh_by_points(tmp_path: Path) -> None:
    """Three points of the exact egg (its widest circle, a point of the pointed half): the
    contacts are placed there, on the chart anchored at each, with the exact normals."""
    t = 0.7
    z = -0.5 * L * math.cos(t)
    r = 0.5 * B * math.sqrt((L**2 - 4 * z**2) / (L**2 - 8 * W * z + 4 * W**2))
    pts = [[B / 2, 0.0, W], [-B / 2 * math.cos(1.0), B / 2 * math.sin(1.0), W],
           [0.0, -r, z]]
    built = build_scenario(load_scenario(write(tmp_path, pts)))
    k = built.kinematics()
    dist = np.array(built.object_point_distances, dtype=float)
    assert np.all(dist < 1e-5 * L)  # the fitted surface passes within this of the vertices
    np.testing.assert_allclose(k.contact_points, pts, rtol=0, atol=1e-5 * L)
    for n, p in zip(k.contact_normals, pts, strict=True):
        assert math.degrees(math.acos(min(1.0, float(n @ egg_normal(np.array(p)))))) < 0.5
    # each contact on its own chart, anchored at its point: alpha_o = (0, 0) there
    for j in range(3):
        chart = built.grasp.pair(j).object_surface
        assert isinstance(chart, MeshSurface) and chart is not built.grasp.object_surface
        np.testing.assert_allclose(built.state.eta[j, :2], [0, 0], atol=1e-9)
    assert float(np.max(k.closure_residual)) < 1e-9
    res = analyze(built)
    assert res.as_dict()["ranks"]["G"] == 6


def test_scale_and_a_far_point(tmp_path: Path) -> None:
    """scale: 2 doubles the egg; a point 1 cm outside its widest circle lands on it, 1 cm away."""
    p = [B + 0.01, 0.0, 2 * W]  # B/2 · 2 + 1 cm, at the doubled egg's widest height
    built = build_scenario(load_scenario(write(tmp_path, [p], ", scale: 2")))
    np.testing.assert_allclose(built.kinematics().contact_points[0], [B, 0, 2 * W],
                               atol=2e-5 * L)
    assert built.object_point_distances[0] == pytest.approx(0.01, abs=2e-5 * L)


def errors(path: Path) -> str:
    with pytest.raises(DexkinError) as info:
        build_scenario(load_scenario(path))
    msg = str(info.value)
    assert "\n" not in msg
    return msg


def test_a_missing_mesh_and_a_file_that_is_not_a_mesh(tmp_path: Path) -> None:
    path = write(tmp_path, [[B / 2, 0, W]])
    path.write_text(path.read_text().replace("file: egg.ply", "file: meshes/egg.ply"))
    msg = errors(path)
    assert "object.surface.file: file not found: 'meshes/egg.ply'" in msg
    (tmp_path / "egg.ply").write_text("not a mesh\n")
    path.write_text(path.read_text().replace("file: meshes/egg.ply", "file: egg.ply"))
    with pytest.raises(ScenarioError, match=r"^object\.surface: "):
        build_scenario(load_scenario(path))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["rounded_box.ply", "egg.ply"])
def test_the_fitted_surface_of_a_shipped_mesh_is_near_its_vertices(name: str) -> None:
    """The rounded box and the egg: MeshSurface.deviation (the fitted surface's largest
    distance from the mesh) under 1% of the size (~5 s each)."""
    s = MeshSurface.from_file(MESHES / name)
    assert s.mesh_info.watertight
    assert s.deviation < 0.01 * s.length_scale, (name, s.deviation)


def test_optimize_grasp_on_the_egg_writes_the_improved_points(tmp_path: Path) -> None:
    """optimize-grasp moves each contact on its own chart of the egg; the improved scenario
    gives the contacts by their improved points (on the fitted surface, relative mesh file
    kept), and rebuilding it gives the ascent's measure and grasp."""
    from dexkin.app import optimize_grasp

    pts = [[B / 2, 0.0, W], [-B / 4, B / 2 * math.sin(2.0), W], [-B / 4, -0.01, 0.3 * L]]
    path = write(tmp_path, pts)
    text = path.read_text().replace("model: pure_rolling", "model: soft_finger, friction: "
                                    "{mu: 0.5, torsional: 0.002}")
    path.write_text(text)
    built = build_scenario(load_scenario(path))
    r = optimize_grasp(built, "isotropy", steps=2, source=text)
    assert r.steps == 2 and r.after > r.before
    eta = np.array(built.state.eta)
    eta[:, :2] = r.alpha_after
    last = built.grasp.state(built.state.object_pose, [None] * 3, eta)
    out = r.write(tmp_path / "out.yaml")
    again = build_scenario(load_scenario(out))
    written = load_scenario(out).contacts
    np.testing.assert_allclose([c.object_point for c in written],
                               built.grasp.kinematics(last).contact_points, rtol=0, atol=1e-12)
    assert max(again.object_point_distances) < 1e-9 * L  # the points are on the surface
    np.testing.assert_allclose(again.kinematics().contact_points,
                               built.grasp.kinematics(last).contact_points, atol=1e-9 * L)
    for a, b in zip(again.state.finger_configs, last.finger_configs, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-9)
    assert float(analyze(again).quality["isotropy"]) == pytest.approx(r.after, rel=1e-9)
    assert "file: egg.ply" in out.read_text()


#: The hand examples on the shipped meshes: the exact object's outward normal at a point of it
#: (object frame): the egg's, and the rounded box's on its flat faces (the largest coordinate
#: relative to the half-size, 2.5 x 1.75 x 1.25 cm).
EXACT_NORMALS = {
    "hand_three_finger_egg": egg_normal,
    "hand_three_finger_box": lambda p: np.eye(3)[int(np.argmax(np.abs(p) / [0.025, 0.0175,
                                                                            0.0125]))]
    * np.sign(p[int(np.argmax(np.abs(p) / [0.025, 0.0175, 0.0125]))]),
}


@pytest.mark.parametrize("name", sorted(EXACT_NORMALS))
def test_the_hand_examples_on_meshes(name: str) -> None:
    """examples/hand_three_finger_{egg,box}.yaml: the shipped hand holds the mesh in force
    closure, each contact at its object_point of the exact object (within the fit's deviation)
    with the exact outward normal, and each fingertip sphere touching it there from outside."""
    path = MESHES.parent / f"{name}.yaml"
    built = build_scenario(load_scenario(path))
    res = analyze(built)
    assert res.force_closure is not None and bool(res.force_closure.force_closure)
    k = built.kinematics()
    assert float(np.max(k.closure_residual)) < 1e-12
    g_po = built.state.object_pose
    for j, c in enumerate(built.scenario.contacts):
        q = np.array(c.object_point)
        # the fitted surface is 3.4e-6 m (1.2e-4 of the size) from the box's flat faces
        np.testing.assert_allclose(k.contact_points[j], g_po[:3, :3] @ q + g_po[:3, 3],
                                   rtol=0, atol=2e-4 * built.grasp.object_surface.length_scale)
        n = g_po[:3, :3] @ EXACT_NORMALS[name](q)
        assert math.degrees(math.acos(min(1.0, float(k.contact_normals[j] @ n)))) < 0.5
        # the fingertip sphere (radius 1 cm) is centred 1 cm out along the normal
        fin = built.grasp.fingers[j]
        fs = fin.collision_surface()
        centre = (fin.forward_kinematics(built.state.finger_configs[j]) @ fs.pose)[:3, 3]
        np.testing.assert_allclose(centre, k.contact_points[j] + 0.01 * k.contact_normals[j],
                                   rtol=0, atol=1e-12)
