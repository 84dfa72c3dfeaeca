"""The solid bodies of a grasp for the depth-correct renderer (:mod:`dexkin.viz.render3d`).

:func:`build_scene` turns a :class:`~dexkin.grasp.Grasp` into a :class:`Scene3D`: rigid geoms,
each fixed in a *carrier* (the object, the goal ghost, the link carrying a contact, a URDF/MJCF
link of a chain finger), written as one static MuJoCo model (:meth:`Scene3D.mjcf`) whose geom
poses are set per frame from :meth:`Scene3D.geom_poses`.  The MJCF pieces are those of the
MuJoCo replay (:mod:`dexkin.physics.mujoco_model`: ``object_geom`` for spheres, ellipsoids
and finite cylinders, ``mesh_asset`` for meshes, ``mjcf_numbers``), so the two pictures of a
surface are the same code.

* **object** and **finger surfaces**: spheres, ellipsoids (spheroids), cylinders and meshes as
  MuJoCo geoms; a finger's plane as a finite slab (a thin box behind the surface) of half-width
  :data:`PATCH_FRACTION` × the object's size centred on its contact at every frame (the plane
  is unbounded and uniform: the slab slides over it with the contact); an object plane as a
  slab covering the contacts and that much around them; an infinite cylinder cut to
  that half-length; any other surface (torus, parametric) as the triangle mesh of
  :func:`~dexkin.viz.geometry.surface_mesh` on its chart window.
* **links and palm**: a :class:`~dexkin.fingers.urdf.UrdfFinger`'s collision spheres, capsules,
  cylinders, boxes and meshes (their triangles as the file has them, scaled) of every link of
  its path and of its base link (the palm), an
  :class:`~dexkin.fingers.mjcf.MjcfFinger`'s collision geoms of its bodies (meshes included);
  links shared by fingers of one hand are drawn once.  Other serial chains have no geometry:
  :meth:`Scene3D.skeletons` gives their base → joints → tip polylines, drawn as capsules.
* **goal ghost**: the object's geoms again, carried by a fixed goal pose, translucent.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin.exceptions import ShapeError
from dexkin.fingers.mjcf import MjcfFinger
from dexkin.fingers.urdf import UrdfFinger
from dexkin.grasp import Grasp
from dexkin.lie import se3
from dexkin.physics.mujoco_model import mesh_asset, mjcf_numbers, object_geom
from dexkin.surfaces import Cylinder, Ellipsoid, Plane, Sphere
from dexkin.surfaces.base import Surface
from dexkin.surfaces.mesh import MeshSurface
from dexkin.viz.geometry import chain_skeleton, chart_window, surface_mesh, transform
from dexkin.viz.scene import FINGER_RGB, OBJECT_RGB, distinct_surface_contacts

__all__ = ["Geom3D", "Scene3D", "build_scene", "finger_configs", "surface_geom"]

F = NDArray[np.float64]

#: Half-width of a plane's patch and half-length of an infinite cylinder, × the object's size.
PATCH_FRACTION = 1.5
#: Thickness of a plane's slab, × the object's size.
SLAB_FRACTION = 0.04
#: Opacity of the goal ghost, of planes carried by moving fingers, of the object.
GHOST_ALPHA = 0.28
MOVING_PLANE_ALPHA = 0.45
#: Palm colour (the base links of the fingers).
PALM_RGB = (0.62, 0.62, 0.66)


@dataclass(frozen=True, eq=False)
class Geom3D:
    """One rigid geom of a scene.

    Attributes:
        name: the MJCF geom name.
        shape: MJCF attributes of its shape (``type="sphere" size="…"``).
        local: ``(4, 4)`` the geom frame in its carrier's frame.
        carrier: ``("object",)``, ``("goal",)``, ``("contact", k)`` (the link carrying contact
            k), ``("urdf", finger i, link)`` or ``("mjcf", finger i, body)``.
        rgba: colour and opacity.
        radius: a bounding radius about the geom's origin (for framing).
        asset: the MJCF ``<mesh>`` asset line it needs, or None.
        role: ``"object"``, ``"goal"``, ``"finger"`` or ``"palm"``.
        follow: a plane's slab: the contact it is centred on at every frame (the plane is
            unbounded and uniform, so the slab may slide over it), or None.
        surface_pose: ``(4, 4)`` the plane's frame in the carrier's (with ``follow``).
    """

    name: str
    shape: str
    local: F
    carrier: tuple[Any, ...]
    rgba: tuple[float, float, float, float]
    radius: float
    asset: str | None
    role: str
    follow: int | None = None
    surface_pose: F | None = None

    @property
    def half_extents(self) -> F:
        """``(3,)`` half-sizes of a box around the geom in its own frame (framing)."""
        kind = re.search(r'type="(\w+)"', self.shape)
        size = re.search(r'size="([^"]*)"', self.shape)
        if kind is None or size is None:  # a mesh: its bounding radius
            return np.full(3, self.radius)
        v = [float(x) for x in size.group(1).split()]
        shape = kind.group(1)
        if shape == "sphere":
            return np.full(3, v[0])
        if shape in ("cylinder", "capsule"):
            return np.array([v[0], v[0], v[1] + (v[0] if shape == "capsule" else 0.0)])
        return np.array(v[:3])  # box, ellipsoid


@dataclass(frozen=True, eq=False)
class Scene3D:
    """The solids of a grasp (module docstring); built by :func:`build_scene`.

    Attributes:
        grasp: the grasp.
        geoms: the rigid geoms.
        size: the object's size (its bounding radius; arrows and patches scale with it).
        goal_pose: ``(4, 4)`` the goal pose of the ghost, or None.
        skeleton_chains: indices of the fingers drawn as capsules (no collision geometry).
    """

    grasp: Grasp
    geoms: tuple[Geom3D, ...]
    size: float
    goal_pose: F | None
    skeleton_chains: tuple[int, ...]

    def mjcf(self, *, width: int, height: int, extent: float) -> str:
        """A static MJCF model of the geoms (all in the world body, no collisions)."""
        assets = [g.asset for g in self.geoms if g.asset is not None]
        lines = [
            '<mujoco model="dexkin_render">',
            '  <compiler inertiafromgeom="false"/>',
            f'  <statistic extent="{extent!r}" center="0 0 0"/>',
            '  <visual>',
            f'    <global offwidth="{width}" offheight="{height}" fovy="30"/>',
            '    <quality shadowsize="4096" offsamples="8"/>',
            '    <headlight ambient="0.38 0.38 0.38" diffuse="0.45 0.45 0.45" '
            'specular="0.05 0.05 0.05"/>',
            '    <map znear="0.005" zfar="40"/>',
            '  </visual>',
            '  <asset>',
            '    <texture type="skybox" builtin="flat" rgb1="1 1 1" rgb2="1 1 1" width="16" '
            'height="16"/>',
            '    <texture name="dexkin_checker" type="cube" builtin="checker" rgb1="1 1 1" '
            'rgb2="0.78 0.78 0.78" width="256" height="256"/>',
            '    <material name="dexkin_checker" texture="dexkin_checker" texrepeat="4 4"/>',
            *assets,
            '  </asset>',
            '  <worldbody>',
            '    <light directional="true" pos="0 0 1" dir="0.3 0.2 -1" diffuse="0.35 0.35 0.35"'
            ' specular="0.1 0.1 0.1" castshadow="false"/>',
        ]
        for g in self.geoms:
            # a checkerboard on the analytic object (and its ghost), so that rotations show
            mat = (' material="dexkin_checker"' if g.role in ("object", "goal")
                   and 'type="mesh"' not in g.shape else "")
            # translucent solids in group 1: the default camera's rays see through them
            group = ' group="1"' if g.rgba[3] < 1 else ""
            lines.append(f'    <geom name="{g.name}" {g.shape} rgba="{mjcf_numbers(g.rgba)}"{mat}'
                         f'{group} contype="0" conaffinity="0"/>')
        lines += ['  </worldbody>', '</mujoco>']
        return "\n".join(lines) + "\n"

    def geom_poses(self, object_pose: ArrayLike, tip_pose: ArrayLike,
                   finger_configs: list[F | None], contact_points: ArrayLike | None = None
                   ) -> F:
        """``(N, G, 4, 4)`` palm poses of every geom at N configurations.

        Args:
            object_pose: ``(N, 4, 4)`` g_po.
            tip_pose: ``(N, m, 4, 4)`` pose of the link carrying each contact.
            finger_configs: per finger, θ ``(N, dof)`` of a chain (None for other fingers).
            contact_points: ``(N, m, 3)`` the contact points (palm): planes' slabs are centred
                on them (:attr:`Geom3D.follow`); None: slabs stay where they were built.
        """
        g_po = np.asarray(object_pose, dtype=np.float64)
        tips = np.asarray(tip_pose, dtype=np.float64)
        N = g_po.shape[0]
        if g_po.shape != (N, 4, 4) or tips.shape != (N, self.grasp.m, 4, 4):
            raise ShapeError(f"object_pose (N, 4, 4) and tip_pose (N, {self.grasp.m}, 4, 4) "
                             f"expected; got {g_po.shape} and {tips.shape}")
        cache: dict[tuple[Any, ...], F] = {}
        out = np.empty((N, len(self.geoms), 4, 4))
        for j, g in enumerate(self.geoms):
            c = g.carrier
            if c not in cache:
                if c[0] == "object":
                    cache[c] = g_po
                elif c[0] == "goal":
                    assert self.goal_pose is not None
                    cache[c] = np.broadcast_to(self.goal_pose, (N, 4, 4))
                elif c[0] == "contact":
                    cache[c] = tips[:, c[1]]
                else:
                    fin = self.grasp.fingers[c[1]]
                    th = finger_configs[c[1]]
                    assert th is not None
                    if isinstance(fin, UrdfFinger):
                        cache[c] = fin.urdf_link_pose(th, c[2])
                    else:
                        assert isinstance(fin, MjcfFinger)
                        cache[c] = fin.body_pose(th, c[2])
            out[:, j] = cache[c] @ g.local
            if g.follow is not None and contact_points is not None:
                assert g.surface_pose is not None
                S = cache[c] @ g.surface_pose  # (N, 4, 4) the plane's frame
                q = transform(se3.inverse(S), np.asarray(contact_points)[:, g.follow])
                shift = np.zeros((N, 4, 4))
                shift[:] = np.eye(4)
                shift[:, 0, 3], shift[:, 1, 3] = q[:, 0], q[:, 1]
                shift[:, 2, 3] = -self.size * SLAB_FRACTION
                out[:, j] = S @ shift
        return out

    def skeletons(self, finger_configs: list[F | None]) -> list[F]:
        """Per chain in :attr:`skeleton_chains`, its ``(N, p, 3)`` polyline (capsules)."""
        out = []
        for i in self.skeleton_chains:
            chain = self.grasp.fingers[i].serial_chain
            th = finger_configs[i]
            assert chain is not None and th is not None
            out.append(chain_skeleton(chain, th))
        return out


# ---------------------------------------------------------------------------- builders
def _rgba(rgb: tuple[float, float, float], alpha: float = 1.0) -> tuple[float, float, float,
                                                                         float]:
    return (float(rgb[0]), float(rgb[1]), float(rgb[2]), float(alpha))


def _shade(rgb: tuple[float, float, float], f: float) -> tuple[float, float, float]:
    return (f * rgb[0], f * rgb[1], f * rgb[2])


def _translation(p: ArrayLike) -> F:
    g = np.eye(4)
    g[:3, 3] = p
    return g


def _mesh_lines(name: str, V: F, Fi: NDArray[np.intp]) -> str:
    """An inline ``<mesh>`` asset of any triangle mesh (``shell`` inertia: open patches too)."""
    return (f'    <mesh name="{name}" inertia="shell" vertex="{mjcf_numbers(V)}" '
            f'face="{" ".join(map(str, np.ravel(Fi)))}"/>')


def _grid_triangles(mesh: F) -> tuple[F, NDArray[np.intp]]:
    """Vertices and triangles of a ``(nu, nv, 3)`` grid of surface points."""
    nu, nv = mesh.shape[:2]
    idx = np.arange(nu * nv).reshape(nu, nv)
    a, b, c, d = idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]
    tris = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3),
                           np.stack([a, c, d], -1).reshape(-1, 3)])
    return mesh.reshape(-1, 3), tris.astype(np.intp)


def surface_geom(surface: Surface, name: str, points: F, size: float
                 ) -> tuple[str, F, float, str | None]:
    """(MJCF shape, geom pose in the surface frame, bounding radius, asset) of a surface.

    Args:
        surface: the surface.
        name: the geom's name (mesh assets are named after it).
        points: ``(p, 3)`` contact points in the surface frame (where patches are centred).
        size: the object's size (patches and cut cylinders scale with it).
    """
    half = PATCH_FRACTION * size
    if isinstance(surface, MeshSurface):
        V = surface.mesh[0]
        return (f'type="mesh" mesh="{name}_mesh"', np.eye(4),
                float(np.linalg.norm(V, axis=1).max()), mesh_asset(f"{name}_mesh", surface))
    if isinstance(surface, Plane):  # a slab under the contacts' bounding box, widened by half
        t = SLAB_FRACTION * size
        lo, hi = ((points.min(axis=0), points.max(axis=0)) if len(points)
                  else (np.zeros(3), np.zeros(3)))
        c, hx, hy = 0.5 * (lo + hi), half + 0.5 * (hi[0] - lo[0]), half + 0.5 * (hi[1] - lo[1])
        return (f'type="box" size="{mjcf_numbers([hx, hy, t])}"', _translation([c[0], c[1], -t]),
                float(np.linalg.norm([hx, hy, t])), None)
    if isinstance(surface, Cylinder) and surface.half_length is None:
        r = float(surface.radius)
        zc = float(points[:, 2].mean()) if len(points) else 0.0
        return (f'type="cylinder" size="{mjcf_numbers([r, half])}"', _translation([0, 0, zc]),
                math.hypot(r, half), None)
    if isinstance(surface, Sphere | Ellipsoid | Cylinder):
        shape, _, _ = object_geom(surface)
        if isinstance(surface, Sphere):
            rad = float(surface.radius)
        elif isinstance(surface, Ellipsoid):
            rad = max(float(surface.a), float(surface.b), float(surface.c))
        else:
            assert surface.half_length is not None
            rad = math.hypot(float(surface.radius), float(surface.half_length))
        return shape, np.eye(4), rad, None
    grid = surface_mesh(surface, chart_window(surface, points if len(points) else None,
                                              pad=half))
    V, Fi = _grid_triangles(grid)
    return (f'type="mesh" mesh="{name}_mesh"', np.eye(4), float(np.linalg.norm(V, axis=1).max()),
            _mesh_lines(f"{name}_mesh", V, Fi))


def _object_size(surface: Surface | None) -> float:
    if surface is None:
        return 1.0
    if isinstance(surface, MeshSurface):
        return float(surface.length_scale)
    if isinstance(surface, Sphere):
        return float(surface.radius)
    if isinstance(surface, Ellipsoid):
        return max(float(surface.a), float(surface.b), float(surface.c))
    if isinstance(surface, Cylinder):
        return float(surface.radius) if surface.half_length is None else max(
            float(surface.radius), float(surface.half_length))
    return float(surface.length_scale)


def _link_geoms(grasp: Grasp, i: int, rgb: tuple[float, float, float],
                seen: set[tuple[int, str]]) -> list[Geom3D] | None:
    """Collision geoms of a URDF / MJCF finger's links (None: the finger has no such model)."""
    fin = grasp.fingers[i]
    out: list[Geom3D] = []
    if isinstance(fin, UrdfFinger):
        model = fin.model
        base = fin.base_link
        for link in fin.link_names:
            if (id(model), link) in seen:
                continue
            seen.add((id(model), link))
            role = "palm" if link == base else "finger"
            colour = PALM_RGB if role == "palm" else _shade(rgb, 0.82)
            for col in model.collisions(link):
                name = f"f{i}_{link}_{col.index}"
                shape, rad, asset = _urdf_shape(col, name)
                if shape is None:
                    continue
                out.append(Geom3D(name, shape, np.asarray(col.origin), ("urdf", i, link),
                                  _rgba(colour), rad, asset, role))
        return out
    if isinstance(fin, MjcfFinger):
        for b, body in enumerate(fin.body_names):
            if (id(fin.model), body) in seen:
                continue
            seen.add((id(fin.model), body))
            role = "palm" if b == 0 else "finger"
            colour = PALM_RGB if role == "palm" else _shade(rgb, 0.82)
            for geom in fin.collision_geoms(body):
                name = f"f{i}_{body}_{geom.index}"
                shape, rad, asset = _mjcf_shape(geom, name)
                if shape is None:
                    continue
                out.append(Geom3D(name, shape, np.asarray(geom.pose), ("mjcf", i, body),
                                  _rgba(colour), rad, asset, role))
        return out
    return None


def _urdf_shape(col: Any, name: str) -> tuple[str | None, float, str | None]:
    if col.kind == "sphere":
        return f'type="sphere" size="{float(col.radius)!r}"', float(col.radius), None
    if col.kind in ("capsule", "cylinder"):
        h = 0.5 * float(col.length)
        return (f'type="{col.kind}" size="{mjcf_numbers([col.radius, h])}"',
                float(col.radius) + h, None)
    if col.kind == "box":
        hs = 0.5 * np.asarray(col.size, dtype=np.float64)
        return f'type="box" size="{mjcf_numbers(hs)}"', float(np.linalg.norm(hs)), None
    if col.kind == "mesh":  # its triangles as written (scaled), not the fitted smooth surface
        from dexkin.fingers.urdf.collision import resolve_mesh_file
        from dexkin.surfaces.mesh_load import read_mesh_file

        path = resolve_mesh_file(str(col.filename), col.base_dir,
                                 f"collision {col.index} of link {col.link!r}")
        V, Fi, _ = read_mesh_file(path)
        if col.scale is not None:
            V = V * np.asarray(col.scale, dtype=np.float64)
        return (f'type="mesh" mesh="{name}_mesh"', float(np.linalg.norm(V, axis=1).max()),
                _mesh_lines(f"{name}_mesh", V, Fi))
    return None, 0.0, None  # no geometry


def _mjcf_shape(geom: Any, name: str) -> tuple[str | None, float, str | None]:
    s = np.asarray(geom.size, dtype=np.float64)
    if geom.kind == "sphere":
        return f'type="sphere" size="{float(s[0])!r}"', float(s[0]), None
    if geom.kind in ("capsule", "cylinder"):
        return f'type="{geom.kind}" size="{mjcf_numbers(s[:2])}"', float(s[0] + s[1]), None
    if geom.kind in ("ellipsoid", "box"):
        return f'type="{geom.kind}" size="{mjcf_numbers(s)}"', float(np.linalg.norm(s)), None
    if geom.kind == "mesh" and geom.vertices is not None:
        V = np.asarray(geom.vertices, dtype=np.float64)
        return (f'type="mesh" mesh="{name}_mesh"', float(np.linalg.norm(V, axis=1).max()),
                _mesh_lines(f"{name}_mesh", V, np.asarray(geom.faces, dtype=np.intp)))
    return None, 0.0, None


def build_scene(grasp: Grasp, *, object_points: ArrayLike | None = None,
                finger_points: list[F] | None = None, goal_pose: ArrayLike | None = None
                ) -> Scene3D:
    """The solids of a grasp (module docstring).

    Args:
        grasp: the grasp.
        object_points: ``(..., 3)`` contact points in the object frame (planes' patches and
            other unbounded surfaces are centred on them).
        finger_points: per contact, ``(..., 3)`` contact points in its link frame.
        goal_pose: ``(4, 4)`` the goal g_po drawn as a ghost, or None.
    """
    size = _object_size(grasp.object_surface)
    if grasp.object_surface is None and object_points is not None:  # point contacts only
        far = float(np.max(np.linalg.norm(np.asarray(object_points, dtype=np.float64)
                                          .reshape(-1, 3), axis=-1), initial=0.0))
        size = 0.5 * far if far > 0 else size
    geoms: list[Geom3D] = []
    s = grasp.object_surface
    if s is not None:
        g_os = np.asarray(grasp.object_surface_pose)
        pts = np.zeros((0, 3)) if object_points is None else transform(
            se3.inverse(g_os), np.asarray(object_points, dtype=np.float64).reshape(-1, 3))
        shape, local, rad, asset = surface_geom(s, "object", pts, size)
        geoms.append(Geom3D("object", shape, g_os @ local, ("object",), _rgba(OBJECT_RGB),
                            rad, asset, "object"))
        if goal_pose is not None:
            geoms.append(Geom3D("goal", shape, g_os @ local, ("goal",),
                                _rgba(OBJECT_RGB, GHOST_ALPHA), geoms[-1].radius, None, "goal"))
    finger_index = {f.name: i for i, f in enumerate(grasp.fingers)}
    seen_links: set[tuple[int, str]] = set()
    skeleton: list[int] = []
    for i, fin in enumerate(grasp.fingers):
        chain = fin.serial_chain
        if chain is None or (not chain.dof and not isinstance(fin, UrdfFinger | MjcfFinger)):
            continue
        links = _link_geoms(grasp, i, FINGER_RGB[i % len(FINGER_RGB)], seen_links)
        if links is not None:
            geoms.extend(links)
        if links is None or sum(g.role == "finger" for g in links) < 2:
            skeleton.append(i)  # no link geometry: capsules between the joints
    for k, c in distinct_surface_contacts(grasp):
        fi = finger_index[c.finger]
        g_ls = np.asarray(c.surface_pose)
        pts = np.zeros((0, 3)) if finger_points is None else transform(
            se3.inverse(g_ls), np.asarray(finger_points[k], dtype=np.float64).reshape(-1, 3))
        plane = isinstance(c.surface, Plane)
        shape, local, rad, asset = surface_geom(c.surface, f"contact{k}",
                                                pts[-1:] if plane else pts, size)
        moving = not (grasp.fingers[fi].dof == 0 and not grasp.fingers[fi].config_is_pose)
        alpha = MOVING_PLANE_ALPHA if plane and moving else 1.0
        geoms.append(Geom3D(f"contact{k}", shape, g_ls @ local, ("contact", k),
                            _rgba(FINGER_RGB[fi % len(FINGER_RGB)], alpha), rad, asset,
                            "finger", k if plane else None, g_ls if plane else None))
    return Scene3D(grasp, tuple(geoms), size,
                   None if goal_pose is None else np.asarray(goal_pose, dtype=np.float64),
                   tuple(skeleton))


def finger_configs(grasp: Grasp, theta: ArrayLike) -> list[F | None]:
    """Per finger, its columns ``(N, dof)`` of a trajectory's θ ``(N, n)`` (None: no chain)."""
    th = np.asarray(theta, dtype=np.float64)
    out: list[F | None] = [None] * len(grasp.fingers)
    col = 0
    for i, f in enumerate(grasp.fingers):  # the column order of chain_columns
        if f.serial_chain is not None and f.num_joints:
            out[i] = th[:, col:col + f.num_joints]
        col += f.num_joints
    return out
