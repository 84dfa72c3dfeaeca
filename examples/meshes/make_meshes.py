"""Generate the shipped example meshes: a rounded box, an egg and a mug (metres; README.md here).

    python examples/meshes/make_meshes.py            # writes rounded_box.ply, egg.ply, mug.ply
    python examples/meshes/make_meshes.py --check    # regenerates in memory, compares the files

Each mesh is closed (watertight), consistently oriented (outward normals, positive volume),
at most a few thousand faces, and the same on every run: the construction is pure NumPy plus
trimesh's ``revolve`` and, for the mug's handle only, one boolean union and one difference by
manifold3d (``pip install trimesh manifold3d``; the rounded box and the egg need trimesh only).
Files are binary little-endian PLY (float32 vertex coordinates, as trimesh writes them).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import trimesh

HERE = Path(__file__).resolve().parent

# ---------------------------------------------------------------------------- the rounded box

#: Rounded box: half-extents of its bounding box and the radius of its edges and corners (m).
BOX_HALF_EXTENTS = (0.025, 0.0175, 0.0125)
BOX_RADIUS = 0.006
#: Subdivisions of each box face (each one splits every triangle into four).
BOX_SUBDIVISIONS = 4


def rounded_box() -> trimesh.Trimesh:
    """The Minkowski sum of a box and a ball: 5 x 3.5 x 2.5 cm, edges and corners of radius 6 mm.

    A box of the outer half-extents, its faces subdivided into a uniform grid (12 · 4^4 = 3072
    triangles), every vertex x moved to ``q + r (x − q) / |x − q|`` with q the nearest point of
    the inner box (half-extents minus r): points of the flat faces stay, points within r of an
    edge go onto its quarter cylinder, of a corner onto its eighth of a sphere.  The topology
    of the subdivided box is kept, so the mesh stays closed.
    """
    half = np.array(BOX_HALF_EXTENTS)
    mesh = trimesh.creation.box(extents=2 * half)
    v, f = mesh.vertices, mesh.faces
    for _ in range(BOX_SUBDIVISIONS):
        v, f = trimesh.remesh.subdivide(v, f)
    inner = half - BOX_RADIUS
    q = np.clip(v, -inner, inner)
    d = v - q
    v = q + BOX_RADIUS * d / np.linalg.norm(d, axis=1, keepdims=True)
    return _finish(v, f)


# ---------------------------------------------------------------------------- the egg

#: Hügelschäffer's egg: length L, breadth B (m) and the shift w of its widest section.
EGG_LENGTH = 0.056
EGG_BREADTH = 0.042
EGG_SHIFT = 0.004
EGG_PROFILE_POINTS = 41
EGG_SECTIONS = 48


def egg_radius(z: np.ndarray) -> np.ndarray:
    """Hügelschäffer's egg curve: the radius at height z, |z| ≤ L/2 (the blunt end at z > 0).

    ``r(z) = (B/2) sqrt((L² − 4z²) / (L² − 8wz + 4w²))`` (Narushin et al. 2021, eq. 2, with
    the axis along z): an ellipse-like oval whose widest section is shifted by about w towards
    the blunt end.
    """
    L, B, w = EGG_LENGTH, EGG_BREADTH, EGG_SHIFT
    return 0.5 * B * np.sqrt(np.clip(L**2 - 4 * z**2, 0.0, None) / (L**2 - 8 * w * z + 4 * w**2))


def egg() -> trimesh.Trimesh:
    """A body of revolution of Hügelschäffer's egg curve: 5.6 cm long, 4.2 cm across.

    The profile (r(z), z) is sampled at z = −(L/2) cos t, t uniform in [0, π] (denser at the
    ends, where the curve turns fastest), from the pointed end on the axis to the blunt end on
    the axis, and revolved about z in 48 sections (trimesh.creation.revolve).
    """
    t = np.linspace(0.0, math.pi, EGG_PROFILE_POINTS)
    z = -0.5 * EGG_LENGTH * np.cos(t)
    r = egg_radius(z)
    r[0] = r[-1] = 0.0
    return _revolve(np.column_stack([r, z]), EGG_SECTIONS)


# ---------------------------------------------------------------------------- the mug

#: Mug: outer radius, height, wall and bottom thickness, the fillet of the bottom edge (m).
MUG_RADIUS = 0.024
MUG_HEIGHT = 0.062
MUG_WALL = 0.004
MUG_BOTTOM = 0.005
MUG_FILLET = 0.004
#: Departures from straight lines (see mug_profile): wall bulge, bottom recess, inner dish (m).
MUG_BULGE = 0.001
MUG_RECESS = 0.0008
MUG_DISH = 0.0006
#: Handle: a torus about the y axis through (MUG_RADIUS + offset, 0, centre height).
MUG_HANDLE_MAJOR = 0.016
MUG_HANDLE_MINOR = 0.0035
MUG_HANDLE_OFFSET = 0.006
MUG_HANDLE_HEIGHT = 0.034
MUG_SECTIONS = 40


def _arc(cx: float, cz: float, r: float, a0: float, a1: float, n: int) -> list[tuple[float, float]]:
    return [(cx + r * math.cos(a), cz + r * math.sin(a))
            for a in np.linspace(a0, a1, n)]


def mug_profile() -> np.ndarray:
    """``(n, 2)`` (radius, z) of the mug's wall, from the axis under the bottom around the rim to
    the axis on the inside bottom: the bottom, a fillet of radius 4 mm, the outer wall, a
    semicircular rim (the wall's thickness across), the inner wall, an inner fillet, the inside
    bottom.

    No part of it is straight (a straight segment revolves into coplanar trapezoids, which the
    boolean's clean-up merges into long slivers): the walls bulge by ``c sin²(π s)``
    (c = 1 mm, s the wall's fraction of its height: no kink where they meet the fillets), the
    bottom is recessed by 0.8 mm at the centre (the mug stands on its ring), the inside bottom
    dished by 0.6 mm.
    """
    R, H, t, b, rf = MUG_RADIUS, MUG_HEIGHT, MUG_WALL, MUG_BOTTOM, MUG_FILLET
    ri = R - t  # inner radius
    rb, rib = R - rf, ri - rf / 2  # where the flat parts meet the fillets
    pts: list[tuple[float, float]] = [
        (r, MUG_RECESS * (1 - (r / rb) ** 2)) for r in np.linspace(0.0, rb, 6)[:-1]]
    pts += _arc(rb, rf, rf, -math.pi / 2, 0.0, 7)                     # outer bottom fillet
    z0, z1 = rf, H - t / 2
    pts += [(R + MUG_BULGE * math.sin(math.pi * (z - z0) / (z1 - z0)) ** 2, z)
            for z in np.linspace(z0, z1, 12)[1:-1]]                    # outer wall
    pts += _arc(R - t / 2, H - t / 2, t / 2, 0.0, math.pi, 9)         # rounded rim
    z0, z1 = H - t / 2, b + rf / 2
    pts += [(ri + MUG_BULGE * math.sin(math.pi * (z - z0) / (z1 - z0)) ** 2, z)
            for z in np.linspace(z0, z1, 12)[1:-1]]                    # inner wall
    pts += _arc(rib, b + rf / 2, rf / 2, 0.0, -math.pi / 2, 5)        # inner bottom fillet
    pts += [(r, b - MUG_DISH * (1 - (r / rib) ** 2)) for r in np.linspace(rib, 0.0, 5)[1:]]
    return np.array(pts)


def mug() -> trimesh.Trimesh:
    """A mug: a body of revolution (its wall profile revolved) with a handle (a torus) joined on.

    The handle is a torus of radii 16 and 3.5 mm about the y axis, its centre 6 mm outside the
    wall at a height of 34 mm; the part of it inside the wall's mid-surface (radius
    R − wall/2) is cut off (boolean difference with a cylinder), and the rest is joined to the
    body (boolean union), both by manifold3d through trimesh.boolean.
    """
    body = _revolve(mug_profile(), MUG_SECTIONS)
    turn = trimesh.transformations.rotation_matrix(math.pi / 2, [1.0, 0.0, 0.0])
    turn[:3, 3] = [MUG_RADIUS + MUG_HANDLE_OFFSET, 0.0, MUG_HANDLE_HEIGHT]
    handle = trimesh.creation.torus(MUG_HANDLE_MAJOR, MUG_HANDLE_MINOR, major_sections=40,
                                    minor_sections=12, transform=turn)
    core = trimesh.creation.cylinder(radius=MUG_RADIUS - MUG_WALL / 2, height=2 * MUG_HEIGHT,
                                     sections=MUG_SECTIONS)
    handle = trimesh.boolean.difference([handle, core], engine="manifold")
    out = trimesh.boolean.union([body, handle], engine="manifold")
    return _finish(out.vertices, out.faces)


# ---------------------------------------------------------------------------- common

def _revolve(profile: np.ndarray, sections: int) -> trimesh.Trimesh:
    m = trimesh.creation.revolve(profile, sections=sections)
    return _finish(m.vertices, m.faces)


def _finish(vertices: np.ndarray, faces: np.ndarray) -> trimesh.Trimesh:
    """Merge coincident vertices, orient outwards, check closed and not degenerate."""
    m = trimesh.Trimesh(np.asarray(vertices, dtype=np.float64), np.asarray(faces), process=True)
    m.merge_vertices()
    m.update_faces(m.nondegenerate_faces())
    m.remove_unreferenced_vertices()
    if m.volume < 0:
        m.invert()
    if not (m.is_watertight and m.is_winding_consistent and m.volume > 0):
        raise RuntimeError("the generated mesh is not closed and consistently oriented")
    return m


#: How far (m) a regenerated vertex may be from the file's: the files hold float32 coordinates
#: (a rounding of at most 2e-9 m at these sizes).
VERTEX_TOL = 1e-8

#: The meshes and their files.
MESHES = {"rounded_box.ply": rounded_box, "egg.ply": egg, "mug.ply": mug}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true",
                        help="compare the regenerated meshes with the files; write nothing")
    parser.add_argument("--out", type=Path, default=HERE, help="folder to write to")
    args = parser.parse_args(argv)
    bad = 0
    for name, make in MESHES.items():
        m = make()
        path = args.out / name
        ext = m.bounds[1] - m.bounds[0]
        line = (f"{name}: {len(m.vertices)} vertices, {len(m.faces)} faces, "
                f"{' x '.join(f'{100 * e:.2f}' for e in ext)} cm, volume {1e6 * m.volume:.2f} cm^3")
        if args.check:
            old = trimesh.load_mesh(path, process=False)
            same = (old.vertices.shape == m.vertices.shape and old.faces.shape == m.faces.shape
                    and np.array_equal(old.faces, m.faces)
                    and np.allclose(old.vertices, m.vertices, rtol=0, atol=VERTEX_TOL))
            bad += not same
            print(line, "same" if same else "DIFFERENT")
        else:
            path.write_bytes(trimesh.exchange.ply.export_ply(m, encoding="binary"))
            print(line, f"-> {path.name} ({path.stat().st_size} bytes)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
