"""Issue 16: bad meshes get one-line errors naming the offending value, or a documented repair.

Each case is built from a good mesh (trimesh's icosphere) by one defect; the repairs are checked
against the defect-free mesh (the same surface, the same normals).
"""

from __future__ import annotations

import struct

import numpy as np
import pytest

from dexkin.exceptions import SurfaceDefinitionError
from dexkin.surfaces import mesh_load
from dexkin.surfaces.mesh import MeshSurface
from dexkin.surfaces.mesh_load import MAX_MESH_FACES, clean_mesh, read_mesh_file

trimesh = pytest.importorskip("trimesh")


@pytest.fixture(scope="module")
def ball() -> tuple[np.ndarray, np.ndarray]:
    m = trimesh.creation.icosphere(subdivisions=2)
    return np.asarray(m.vertices), np.asarray(m.faces)


def test_a_clean_mesh_is_kept_as_it_is(ball) -> None:
    V, F = ball
    V2, _, info = clean_mesh(V, F)
    np.testing.assert_array_equal(np.sort(V2, axis=0), np.sort(V, axis=0))
    assert (info.vertices, info.faces, info.merged_vertices, info.dropped_faces) == (
        len(V), len(F), 0, 0)
    assert info.watertight and not info.flipped
    assert info.volume == pytest.approx(trimesh.Trimesh(V, F).volume, rel=1e-12)


@pytest.mark.parametrize("vertices, faces, message", [
    (np.zeros((0, 3)), np.zeros((0, 3), int), "the mesh is empty"),
    (np.random.default_rng(0).normal(size=(20, 3)), np.zeros((0, 3), int), "a point cloud"),
    (np.zeros((4, 2)), [[0, 1, 2]], r"vertices must have shape \(V, 3\); got \(4, 2\)"),
    (np.eye(3), [[0, 1]], r"faces must have shape \(F, 3\)"),
    (np.eye(3), [[0, 1, 3]], r"face 0 = \[0, 1, 3\] has an index outside 0..2"),
    ([[0, 0, 0], [1, 0, 0], [0, np.nan, 0]], [[0, 1, 2]], r"vertex 2 is not finite"),
    (np.eye(3), [[0, 1, 1]], "all 1 faces are degenerate"),
    (np.eye(3) * (1 + 1j), [[0, 1, 2]], "vertices must be real numbers; got dtype complex128"),
    (np.eye(3), [["0", "1", "2"]], "faces must be real numbers; got dtype <U1"),
    (np.eye(3), [[0, 1, 2e300]], r"face 0 = \[0.0, 1.0, 2e\+300\] has an index outside"),
    (np.eye(3) * 2e6, [[0, 1, 2]], r"vertex 0 = \[2000000.0, 0.0, 0.0\] is beyond "
     "MAX_MESH_COORDINATE = 1e\\+06"),
])
def test_malformed_arrays_are_refused(vertices, faces, message) -> None:
    with pytest.raises(SurfaceDefinitionError, match=message):
        clean_mesh(vertices, faces)


def test_an_open_mesh_is_refused_naming_a_boundary_edge(ball) -> None:
    V, F = ball
    with pytest.raises(SurfaceDefinitionError, match=r"not watertight: 3 boundary edges"):
        clean_mesh(V, F[1:])


def test_a_non_manifold_edge_is_refused() -> None:
    """Two tetrahedra sharing the edge (0, 1) (the second is the first turned by π about x):
    each is closed and outward, but that edge has four faces."""
    V = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0, -1, 0], [0, 0, -1]]
    tet = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    turned = np.select([tet == 2, tet == 3], [4, 5], tet)
    clean_mesh(V[:4], tet)  # one tetrahedron is fine
    with pytest.raises(SurfaceDefinitionError, match=r"non-manifold: the edge \[0\.0, 0\.0, 0\.0\]–"
                                                     r"\[1\.0, 0\.0, 0\.0\] is shared by 4 faces"):
        clean_mesh(V, np.concatenate([tet, turned]))


def test_inconsistent_orientation_is_refused(ball) -> None:
    V, F = ball
    F = F.copy()
    F[5] = F[5, ::-1]
    with pytest.raises(SurfaceDefinitionError, match="not consistently oriented"):
        clean_mesh(V, F)


def test_an_inward_mesh_is_flipped_and_gives_the_outward_surface(ball) -> None:
    V, F = ball
    good = MeshSurface(V, F)
    flipped = MeshSurface(V, F[:, ::-1])
    assert flipped.mesh_info.flipped and not good.mesh_info.flipped
    alpha = np.array([[0.1, -0.2], [0.5, 0.5]])
    np.testing.assert_allclose(flipped.geometry(alpha).frame, good.geometry(alpha).frame,
                               atol=1e-12)
    # Outward: the normal at the top points up.
    assert flipped.normal([0.0, 0.0])[2] > 0.99


def test_duplicate_vertices_are_merged_and_degenerate_faces_dropped(ball) -> None:
    V, F = ball
    soup = V[F].reshape(-1, 3)  # every face with its own three corners (an STL's layout)
    faces = np.arange(len(soup)).reshape(-1, 3)
    faces = np.concatenate([faces, [[0, 0, 1]]])  # plus a degenerate face
    V2, F2, info = clean_mesh(soup, faces)
    assert info.merged_vertices == len(soup) - len(V)
    assert info.dropped_faces == 1
    assert (len(V2), len(F2)) == (len(V), len(F))


def test_the_face_cap_is_checked_on_arrays(monkeypatch, ball) -> None:
    V, F = ball
    monkeypatch.setattr(mesh_load, "MAX_MESH_FACES", len(F) - 1)
    with pytest.raises(SurfaceDefinitionError, match=f"{len(F)} faces is more than "
                                                     f"MAX_MESH_FACES = {len(F) - 1}"):
        clean_mesh(V, F)


def test_a_file_announcing_1e7_faces_is_refused_before_reading(tmp_path) -> None:
    p = tmp_path / "huge.stl"
    p.write_bytes(b"\0" * 80 + struct.pack("<I", 10**7) + b"\0" * 50)
    with pytest.raises(SurfaceDefinitionError, match=f"announces 10000000 faces, more than "
                                                     f"MAX_MESH_FACES = {MAX_MESH_FACES}"):
        read_mesh_file(p)
    q = tmp_path / "huge.ply"
    q.write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                 "element face 10000000\nend_header\n")
    with pytest.raises(SurfaceDefinitionError, match="announces 10000000 faces"):
        read_mesh_file(q)


def test_missing_and_unknown_files(tmp_path) -> None:
    with pytest.raises(SurfaceDefinitionError, match=r"the file '.*nope\.stl' does not exist"):
        MeshSurface.from_file(tmp_path / "nope.stl")
    with pytest.raises(SurfaceDefinitionError, match="is not a file"):
        MeshSurface.from_file(tmp_path)
    (tmp_path / "x.txt").write_text("hello")
    with pytest.raises(SurfaceDefinitionError, match=r"unknown mesh format '\.txt'"):
        MeshSurface.from_file(tmp_path / "x.txt")
    (tmp_path / "bad.obj").write_text("this is no mesh\n")
    with pytest.raises(SurfaceDefinitionError, match="mesh:"):
        MeshSurface.from_file(tmp_path / "bad.obj")


def test_a_point_cloud_file_is_refused(tmp_path) -> None:
    p = tmp_path / "cloud.ply"
    trimesh.PointCloud(np.random.default_rng(1).normal(size=(30, 3))).export(p)
    with pytest.raises(SurfaceDefinitionError, match="a point cloud"):
        MeshSurface.from_file(p)


@pytest.mark.parametrize("suffix", [".stl", ".obj", ".ply", ".glb", ".off"])
def test_files_round_trip_with_scale(tmp_path, ball, suffix) -> None:
    V, F = ball
    p = tmp_path / f"ball{suffix}"
    trimesh.Trimesh(V, F, process=False).export(p)
    s = MeshSurface.from_file(p, scale=0.02)
    ref = MeshSurface(0.02 * V, F)
    assert s.mesh_info.faces == len(F) and s.mesh_info.source == str(p)
    alpha = np.array([[0.2, 0.1]])
    # STL and GLB store float32 coordinates (relative rounding 6e-8).
    np.testing.assert_allclose(s.geometry(alpha).point, ref.geometry(alpha).point, atol=1e-8)
    K = ref.geometry(alpha).curvature
    np.testing.assert_allclose(s.geometry(alpha).curvature, K, atol=1e-4 * np.abs(K).max())
    with pytest.raises(SurfaceDefinitionError, match="scale must be a finite number > 0"):
        MeshSurface.from_file(p, scale=-1.0)
