"""MJCF collision geoms as finger surfaces (the table in :mod:`dexkin.fingers.mjcf`).

:class:`MjcfGeom` is one compiled geom of a body (its pose in the body frame and MuJoCo's
``size``); :func:`geom_surface` turns a sphere, capsule (an end cap), ellipsoid, cylinder or
box face into a dexkin surface and its pose in the body frame.  A geom is a collision geom
when it can collide (``contype`` or ``conaffinity`` non-zero).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from dexkin.exceptions import ChainDefinitionError
from dexkin.fingers.urdf.collision import BOX_FACES, BoxFace, CapsuleEnd, _face_transform
from dexkin.lie import se3
from dexkin.surfaces import Cylinder, Ellipsoid, Plane, Sphere
from dexkin.surfaces.base import Surface

if TYPE_CHECKING:
    from dexkin.fingers.mjcf.model import MjcfModel

__all__ = ["GEOM_KINDS", "MjcfGeom", "collision_geoms", "geom_surface"]

F = NDArray[np.float64]

#: MuJoCo's geom types (``mjtGeom``), by value.
GEOM_KINDS: dict[int, str] = {0: "plane", 1: "hfield", 2: "sphere", 3: "capsule",
                              4: "ellipsoid", 5: "cylinder", 6: "box", 7: "mesh", 8: "sdf"}


@dataclass(frozen=True, eq=False)
class MjcfGeom:
    """One collision geom of a body, as MuJoCo compiled it.

    Attributes:
        body: the body's name.
        index: its position among the body's collision geoms (0-based).
        geom_id: MuJoCo's geom id.
        kind: ``"sphere"``, ``"capsule"``, ``"ellipsoid"``, ``"cylinder"``, ``"box"``,
            ``"mesh"``, … (:data:`GEOM_KINDS`).
        pose: ``(4, 4)`` the geom frame in the body frame (``geom_pos``, ``geom_quat``).
        size: ``(3,)`` MuJoCo's ``geom_size``: radius (sphere); radius and half-length
            (capsule, cylinder); semi-axes (ellipsoid); half-sizes (box).
        name: the geom's name, or None.
    """

    body: str
    index: int
    geom_id: int
    kind: str
    pose: F
    size: F
    name: str | None = None


def collision_geoms(model: MjcfModel, body: str) -> tuple[MjcfGeom, ...]:
    """The collision geoms of a body, in MuJoCo's order."""
    m = model.model
    mj = model._mj
    bid = model.body_id(body)
    adr, num = int(m.body_geomadr[bid]), int(m.body_geomnum[bid])
    out: list[MjcfGeom] = []
    for gid in range(adr, adr + num) if num > 0 else ():
        if not (int(m.geom_contype[gid]) or int(m.geom_conaffinity[gid])):
            continue
        R = np.zeros(9)
        mj.mju_quat2Mat(R, np.asarray(m.geom_quat[gid], dtype=np.float64))
        pose = se3.from_rotation_translation(R.reshape(3, 3), m.geom_pos[gid])
        size = np.array(m.geom_size[gid], dtype=np.float64)
        pose.flags.writeable = False
        size.flags.writeable = False
        kind = GEOM_KINDS.get(int(m.geom_type[gid]), str(int(m.geom_type[gid])))
        out.append(MjcfGeom(body, len(out), gid, kind, pose, size,
                            mj.mj_id2name(m, mj.mjtObj.mjOBJ_GEOM, gid)))
    return tuple(out)


def geom_surface(geom: MjcfGeom, *, face: BoxFace, end: CapsuleEnd) -> tuple[Surface, F, str]:
    """(surface, pose of the surface frame in the body frame, description)."""
    nm = f" {geom.name!r}" if geom.name else ""
    where = f"collision geom {geom.index}{nm} of body {geom.body!r}"
    s = geom.size
    if geom.kind == "sphere":
        return Sphere(float(s[0])), geom.pose, f"{where} (sphere r = {s[0]:g})"
    if geom.kind == "capsule":
        if end not in ("+z", "-z"):
            raise ChainDefinitionError(f"capsule end must be '+z' or '-z'; got {end!r}")
        shift = se3.from_rotation_translation(
            np.eye(3), [0.0, 0.0, (1.0 if end == "+z" else -1.0) * float(s[1])])
        return (Sphere(float(s[0])), geom.pose @ shift,
                f"{where} (capsule r = {s[0]:g}, its {end} end cap)")
    if geom.kind == "ellipsoid":
        surf = (Sphere(float(s[0])) if s[0] == s[1] == s[2]
                else Ellipsoid(float(s[0]), float(s[1]), float(s[2])))
        return surf, geom.pose, f"{where} (ellipsoid {s[0]:g} × {s[1]:g} × {s[2]:g})"
    if geom.kind == "cylinder":
        return (Cylinder(float(s[0]), float(s[1])), geom.pose,
                f"{where} (cylinder r = {s[0]:g}, half-length {s[1]:g})")
    if geom.kind == "box":
        if face not in BOX_FACES:
            raise ChainDefinitionError(f"unknown box face {face!r}; faces: "
                                       f"{', '.join(BOX_FACES)}")
        return (Plane(float(2.0 * np.min(s))), geom.pose @ _face_transform(face, 2.0 * s),
                f"{where} (box face {face})")
    if geom.kind == "mesh":
        raise ChainDefinitionError(
            f"{where} is a mesh: mesh fingertip surfaces are not supported yet; give the "
            "surface yourself (a scenario's surface key, or a GraspContact surface)")
    raise ChainDefinitionError(
        f"{where} is a {geom.kind}: only sphere, capsule, ellipsoid, cylinder and box geoms "
        "give a dexkin surface; give the surface yourself")
