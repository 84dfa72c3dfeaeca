"""Reading and checking triangle meshes for :class:`~dexkin.surfaces.mesh.MeshSurface`.

:func:`read_mesh_file` reads OBJ, STL, PLY, GLB/GLTF, OFF through trimesh (the optional extra
``mesh``, imported only here), refusing files larger than :data:`MAX_MESH_FILE_BYTES` and
meshes of more than :data:`MAX_MESH_FACES` faces before they are expanded.  :func:`clean_mesh`
checks and repairs vertex and face arrays from any source:

* refused (``SurfaceDefinitionError`` with the offending value): no vertices, no faces (a
  point cloud), non-finite coordinates, face indices out of range, more than
  :data:`MAX_MESH_FACES` faces, an edge shared by more than two faces (non-manifold), an open
  mesh (boundary edges: dexkin rolls on closed surfaces), faces of inconsistent orientation,
  a mesh of zero volume;
* repaired (and reported in :class:`MeshInfo`): duplicate vertices are merged (STL stores each
  face's corners), degenerate faces (repeated vertices or area below
  :data:`DEGENERATE_AREA_RTOL` of the mesh's size squared) dropped, unreferenced vertices
  dropped, and a mesh oriented inwards (negative signed volume) flipped so that its normals
  point outwards.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin.exceptions import MissingDependencyError, SurfaceDefinitionError

__all__ = ["DEGENERATE_AREA_RTOL", "MAX_MESH_COORDINATE", "MAX_MESH_FACES", "MAX_MESH_FILE_BYTES",
           "MERGE_RTOL", "MeshInfo", "clean_mesh", "read_mesh_file"]

F = NDArray[np.float64]
Ix = NDArray[np.intp]

#: The most faces a mesh may have (a file announcing more is refused before it is read).
MAX_MESH_FACES: int = 2_000_000
#: The largest |coordinate| of a vertex (the fit's cubic terms must stay far from overflow; a
#: mesh in millimetres of a 1 km object is still accepted).
MAX_MESH_COORDINATE: float = 1e6
#: The largest mesh file read (a 2e6-face binary STL is 100 MB).
MAX_MESH_FILE_BYTES: int = 256 * 2**20
#: Vertices closer than this (relative to the mesh's bounding-box diagonal) are merged.
MERGE_RTOL: float = 1e-10
#: Faces of area below this times the squared bounding-box diagonal are degenerate (dropped).
DEGENERATE_AREA_RTOL: float = 1e-14

_SUFFIXES = (".obj", ".stl", ".ply", ".glb", ".gltf", ".off")


@dataclass(frozen=True)
class MeshInfo:
    """What loading found and repaired.

    Attributes:
        vertices: vertices kept.
        faces: faces kept.
        watertight: every edge shared by exactly two faces (always True for a kept mesh).
        volume: the enclosed volume (after any flip; > 0).
        merged_vertices: duplicate vertices merged.
        dropped_faces: degenerate faces dropped.
        flipped: the mesh was oriented inwards and was flipped.
        mean_edge: the mean edge length.
        source: the file read, or None for arrays.
    """

    vertices: int
    faces: int
    watertight: bool
    volume: float
    merged_vertices: int
    dropped_faces: int
    flipped: bool
    mean_edge: float
    source: str | None = None


def _fail(msg: str) -> SurfaceDefinitionError:
    return SurfaceDefinitionError(f"mesh: {msg}")


def clean_mesh(vertices: ArrayLike, faces: ArrayLike,
               source: str | None = None) -> tuple[F, Ix, MeshInfo]:
    """Check and repair a triangle mesh (module docstring); returns ``(V, F, info)``.

    Args:
        vertices: ``(V, 3)`` positions.
        faces: ``(F, 3)`` vertex indices.
        source: the file it came from (for messages and :class:`MeshInfo`).

    Raises:
        SurfaceDefinitionError: for the refused meshes listed in the module docstring.
    """
    where = f" ({source})" if source else ""
    try:
        V = np.asarray(vertices)
        Fa = np.asarray(faces)
    except (TypeError, ValueError) as exc:
        raise _fail(f"vertices and faces must be numeric arrays{where}: {exc}") from None
    for what, arr in (("vertices", V), ("faces", Fa)):
        if arr.size and arr.dtype.kind not in "iuf":
            raise _fail(f"{what} must be real numbers; got dtype {arr.dtype}{where}")
    V = V.astype(np.float64)
    if V.size == 0:
        raise _fail(f"the mesh is empty: no vertices{where}")
    if V.ndim != 2 or V.shape[1] != 3:
        raise _fail(f"vertices must have shape (V, 3); got {V.shape}{where}")
    if Fa.size == 0:
        raise _fail(f"no faces: {len(V)} vertices and no triangles (a point cloud){where}; "
                    "dexkin needs a closed triangle mesh")
    if Fa.ndim != 2 or Fa.shape[1] != 3:
        raise _fail(f"faces must have shape (F, 3) (triangles); got {Fa.shape}{where}")
    if len(Fa) > MAX_MESH_FACES:
        raise _fail(f"{len(Fa)} faces is more than MAX_MESH_FACES = {MAX_MESH_FACES}{where}")
    if not np.issubdtype(Fa.dtype, np.integer):
        if not np.all(np.isfinite(Fa)) or np.any(Fa != np.round(Fa)):
            raise _fail(f"face indices must be integers{where}")
    if Fa.min() < 0 or Fa.max() >= len(V):  # before the cast: huge floats do not fit an intp
        bad = int(np.argwhere((Fa < 0) | (Fa >= len(V)))[0, 0])
        raise _fail(f"face {bad} = {Fa[bad].tolist()} has an index outside 0..{len(V) - 1}"
                    f"{where}")
    Fi = Fa.astype(np.intp)
    if not np.all(np.isfinite(V)):
        bad = int(np.argwhere(~np.all(np.isfinite(V), axis=1))[0, 0])
        raise _fail(f"vertex {bad} is not finite: {V[bad].tolist()}{where}")
    if np.max(np.abs(V)) > MAX_MESH_COORDINATE:
        bad = int(np.argmax(np.max(np.abs(V), axis=1)))
        raise _fail(f"vertex {bad} = {V[bad].tolist()} is beyond MAX_MESH_COORDINATE = "
                    f"{MAX_MESH_COORDINATE:g} (in the mesh's units after scale){where}")
    diag = float(np.linalg.norm(V.max(axis=0) - V.min(axis=0)))
    if not diag > 0:
        raise _fail(f"all {len(V)} vertices coincide at {V[0].tolist()}{where}")
    # Merge duplicate vertices (quantized to MERGE_RTOL of the size).
    key = np.round((V - V.min(axis=0)) / (MERGE_RTOL * diag)).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    merged = len(V) - len(first)
    Fi = inverse.reshape(-1)[Fi]
    V = V[first]
    # Drop degenerate faces.
    a, b, c = (V[Fi[:, k]] for k in range(3))
    area2 = np.linalg.norm(np.cross(b - a, c - a), axis=-1)
    keep = ((Fi[:, 0] != Fi[:, 1]) & (Fi[:, 1] != Fi[:, 2]) & (Fi[:, 0] != Fi[:, 2])
            & (area2 > 2 * DEGENERATE_AREA_RTOL * diag**2))
    dropped = int(np.count_nonzero(~keep))
    Fi = Fi[keep]
    if len(Fi) == 0:
        raise _fail(f"all {dropped} faces are degenerate (zero area){where}")
    # Drop unreferenced vertices.
    used = np.unique(Fi)
    remap = np.full(len(V), -1, dtype=np.intp)
    remap[used] = np.arange(len(used))
    V, Fi = V[used], remap[Fi]
    _check_closed(V, Fi, where)
    a, b, c = (V[Fi[:, k]] for k in range(3))
    volume = float(np.einsum("fi,fi->f", a, np.cross(b, c)).sum() / 6.0)
    size = float(np.linalg.norm(V.max(axis=0) - V.min(axis=0)))
    if not abs(volume) > 1e-12 * size**3:
        raise _fail(f"the mesh encloses no volume (signed volume {volume:.3g}){where}")
    flipped = volume < 0
    if flipped:
        Fi = Fi[:, ::-1].copy()
        volume = -volume
    edges = np.concatenate([Fi[:, [0, 1]], Fi[:, [1, 2]], Fi[:, [2, 0]]])
    mean_edge = float(np.linalg.norm(V[edges[:, 0]] - V[edges[:, 1]], axis=-1).mean())
    info = MeshInfo(len(V), len(Fi), True, volume, merged, dropped, bool(flipped), mean_edge,
                    source)
    return V, Fi, info


def _check_closed(V: F, Fi: Ix, where: str) -> None:
    """Refuse non-manifold edges, boundary edges and inconsistently oriented faces.

    Edges are named by their end points (the vertex numbers change when duplicates merge).
    """
    directed = np.concatenate([Fi[:, [0, 1]], Fi[:, [1, 2]], Fi[:, [2, 0]]])
    und = np.sort(directed, axis=1)
    uniq, counts = np.unique(und, axis=0, return_counts=True)
    if np.any(counts > 2):
        e = uniq[np.argmax(counts > 2)]
        raise _fail(f"non-manifold: the edge {_edge(V, e)} is shared by "
                    f"{int(counts.max())} faces{where}")
    if np.any(counts < 2):
        e = uniq[np.argmax(counts < 2)]
        raise _fail(f"the mesh is not watertight: {int(np.count_nonzero(counts < 2))} boundary "
                    f"edges, e.g. {_edge(V, e)}{where}; dexkin needs a closed surface")
    _, dcounts = np.unique(directed, axis=0, return_counts=True)
    if np.any(dcounts > 1):
        raise _fail(f"faces are not consistently oriented ({int(np.count_nonzero(dcounts > 1))} "
                    f"edges run the same way in both of their faces){where}")


def _edge(V: F, e: Ix) -> str:
    return f"{np.round(V[e[0]], 9).tolist()}–{np.round(V[e[1]], 9).tolist()}"


def _announced_faces(path: Path) -> int | None:
    """The face count a binary STL or a PLY header announces (None when not cheap to tell)."""
    suffix = path.suffix.lower()
    with path.open("rb") as fh:
        head = fh.read(4096)
    if suffix == ".stl" and not head.lstrip().lower().startswith(b"solid"):
        if len(head) >= 84:
            return int(np.frombuffer(head[80:84], dtype="<u4")[0])
    if suffix == ".ply":
        for line in head.split(b"\n"):
            parts = line.split()
            if len(parts) == 3 and parts[0] == b"element" and parts[1] == b"face":
                try:
                    return int(parts[2])
                except ValueError:
                    return None
            if line.strip() == b"end_header":
                break
    return None


def read_mesh_file(path: str | os.PathLike[str], scale: float = 1.0) -> tuple[F, Ix, MeshInfo]:
    """Read a mesh file, scale it, and :func:`clean_mesh` it.

    Args:
        path: an OBJ, STL, PLY, GLB/GLTF or OFF file (a scene's meshes are concatenated in
            their scene poses).
        scale: factor on the coordinates (> 0; e.g. 0.001 for a file in millimetres).

    Raises:
        SurfaceDefinitionError: the file does not exist, is too large, cannot be read, or
            holds a mesh :func:`clean_mesh` refuses.
        MissingDependencyError: trimesh (the ``mesh`` extra) is not installed.
    """
    p = Path(path)
    if not p.is_file():
        raise _fail(f"the file {str(p)!r} does not exist" if not p.exists()
                    else f"{str(p)!r} is not a file")
    if p.suffix.lower() not in _SUFFIXES:
        raise _fail(f"{str(p)!r}: unknown mesh format {p.suffix!r}; expected one of "
                    f"{', '.join(_SUFFIXES)}")
    size = p.stat().st_size
    if size > MAX_MESH_FILE_BYTES:
        raise _fail(f"{str(p)!r} is {size} bytes, more than MAX_MESH_FILE_BYTES = "
                    f"{MAX_MESH_FILE_BYTES}")
    announced = _announced_faces(p)
    if announced is not None and announced > MAX_MESH_FACES:
        raise _fail(f"{str(p)!r} announces {announced} faces, more than MAX_MESH_FACES = "
                    f"{MAX_MESH_FACES}")
    if not (isinstance(scale, (int, float)) and np.isfinite(scale) and scale > 0):
        raise _fail(f"scale must be a finite number > 0; got {scale!r}")
    try:
        import trimesh
    except ImportError:
        raise MissingDependencyError(
            "reading mesh files needs trimesh: pip install 'dexkin[mesh]'") from None
    try:
        loaded = trimesh.load(str(p), process=False)
        if isinstance(loaded, trimesh.Scene):  # a scene's meshes, concatenated in place
            loaded = trimesh.load(str(p), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds
        raise _fail(f"cannot read {str(p)!r}: {type(exc).__name__}: {exc}") from None
    faces = getattr(loaded, "faces", None)
    verts = getattr(loaded, "vertices", None)
    if verts is None:
        raise _fail(f"{str(p)!r} holds no mesh")
    if faces is None:
        faces = np.zeros((0, 3), dtype=np.intp)
    return clean_mesh(np.asarray(verts, dtype=np.float64) * float(scale), np.asarray(faces),
                      source=str(p))
