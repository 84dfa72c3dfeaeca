"""The shipped example meshes (examples/meshes, issue 16 item 4): closed, oriented, small, and
what make_meshes.py makes.

Checked against the exact solids they tessellate (the rounded box's distance to its inner box,
the egg curve, closed-form and integrated volumes), and regenerated: the same faces and, to the
files' float32 rounding, the same vertices.  Needs trimesh (the ``mesh`` and ``test`` extras);
regenerating the mug also needs manifold3d (its boolean operations).
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest

trimesh = pytest.importorskip("trimesh")

FOLDER = Path(__file__).resolve().parents[1] / "examples" / "meshes"
FILES = ("rounded_box.ply", "egg.ply", "mug.ply")
#: Bounds of the shipped files: "a few thousand faces at most", "< ~300 kB each".
MAX_FACES = 5000
MAX_BYTES = 300_000
#: float32 rounding of coordinates of a few cm.
F32 = 1e-8


def generator() -> ModuleType:
    spec = importlib.util.spec_from_file_location("make_meshes", FOLDER / "make_meshes.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


GEN = generator()


def load(name: str) -> Any:
    return trimesh.load_mesh(FOLDER / name, process=False)


@pytest.mark.parametrize("name", FILES)
def test_shipped_mesh_is_closed_oriented_and_small(name: str) -> None:
    m = load(name)
    assert (FOLDER / name).stat().st_size < MAX_BYTES
    assert 0 < len(m.faces) <= MAX_FACES
    assert m.is_watertight and m.is_winding_consistent
    assert m.volume > 0  # outward normals
    assert np.all(m.area_faces > 0)
    assert len(m.vertices) == len(np.unique(m.vertices, axis=0))  # no duplicated vertices
    # genus: 0 for the box and the egg, 1 for the mug (its handle)
    assert m.euler_number == (0 if name == "mug.ply" else 2)


@pytest.mark.parametrize("name", FILES)
def test_regenerating_gives_the_same_mesh(name: str) -> None:
    if name == "mug.ply":
        pytest.importorskip("manifold3d")
    new = GEN.MESHES[name]()
    old = load(name)
    assert (len(new.vertices), len(new.faces)) == (len(old.vertices), len(old.faces))
    np.testing.assert_array_equal(new.faces, old.faces)
    np.testing.assert_allclose(new.vertices, old.vertices, rtol=0, atol=F32)


def test_rounded_box_is_the_minkowski_sum_of_a_box_and_a_ball() -> None:
    m = load("rounded_box.ply")
    half, r = np.array(GEN.BOX_HALF_EXTENTS), GEN.BOX_RADIUS
    inner = half - r
    # every vertex is at distance r from the inner box
    d = np.linalg.norm(m.vertices - np.clip(m.vertices, -inner, inner), axis=1)
    np.testing.assert_allclose(d, r, rtol=0, atol=F32)
    np.testing.assert_allclose(m.bounds, [-half, half], rtol=0, atol=F32)
    a, b, c = 2 * inner
    exact = a * b * c + 2 * r * (a * b + b * c + c * a) + math.pi * r**2 * (a + b + c) \
        + 4 / 3 * math.pi * r**3
    assert 0 < exact - m.volume < 0.01 * exact  # inscribed: a little less


def test_egg_lies_on_the_egg_curve() -> None:
    from scipy.integrate import quad

    m = load("egg.ply")
    x, y, z = m.vertices.T
    L, B, w = GEN.EGG_LENGTH, GEN.EGG_BREADTH, GEN.EGG_SHIFT
    r = np.hypot(x, y)
    # Hügelschäffer's curve, written out here: r² (L² − 8wz + 4w²) = (B/2)² (L² − 4z²)
    np.testing.assert_allclose(r**2 * (L**2 - 8 * w * z + 4 * w**2),
                               (B / 2) ** 2 * (L**2 - 4 * z**2), rtol=0, atol=1e-10)
    np.testing.assert_allclose(m.bounds[:, 2], [-L / 2, L / 2], atol=F32)
    assert r.max() <= B / 2 + F32
    exact = quad(lambda t: math.pi * float((B / 2) ** 2 * (L**2 - 4 * t**2)
                                           / (L**2 - 8 * w * t + 4 * w**2)), -L / 2, L / 2)[0]
    assert 0 < exact - m.volume < 0.01 * exact


def test_mug_size_and_cavity() -> None:
    m = load("mug.ply")
    lo, hi = m.bounds
    R, H = GEN.MUG_RADIUS, GEN.MUG_HEIGHT
    np.testing.assert_allclose([lo[2], hi[2]], [0.0, H], atol=F32)
    handle_out = R + GEN.MUG_HANDLE_OFFSET + GEN.MUG_HANDLE_MAJOR + GEN.MUG_HANDLE_MINOR
    np.testing.assert_allclose(hi[0], handle_out, atol=1e-4)  # the torus's outer circle
    # open at the top: a point inside the cup, above the bottom, is outside the solid, and
    # points in the wall, the bottom and the handle inside it (the winding number: 0 or 1)
    handle = [R + GEN.MUG_HANDLE_OFFSET + GEN.MUG_HANDLE_MAJOR, 0.0, GEN.MUG_HANDLE_HEIGHT]
    points = {(0.0, 0.0, 0.5 * H): 0, (0.0, 0.0, 2 * H): 0, tuple(handle): 1,
              (-(R - GEN.MUG_WALL / 2), 0.0, 0.5 * H): 1, (0.0, 0.0, 0.5 * GEN.MUG_BOTTOM): 1}
    for p, expected in points.items():
        assert winding_number(m, np.array(p)) == pytest.approx(expected, abs=1e-9), p


def winding_number(m: Any, p: np.ndarray) -> float:
    """Σ of the triangles' solid angles seen from p over 4π (Van Oosterom & Strackee 1983)."""
    a, b, c = (m.vertices[m.faces[:, i]] - p for i in range(3))
    la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    den = (la * lb * lc + np.einsum("ij,ij->i", a, b) * lc + np.einsum("ij,ij->i", a, c) * lb
           + np.einsum("ij,ij->i", b, c) * la)
    return float(np.sum(2 * np.arctan2(det, den)) / (4 * math.pi))
