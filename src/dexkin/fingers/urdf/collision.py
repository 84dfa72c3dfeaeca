"""URDF collision primitives as finger surfaces (the table in :mod:`dexkin.fingers.urdf`).

:class:`UrdfCollision` is one ``<collision>`` element as read; :func:`surface_of` turns a
sphere, capsule (an end cap), cylinder or box face into a dexkin surface and its pose in the
URDF link frame; :class:`FingerSurface` is that surface placed on a dexkin link.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np
from numpy.typing import NDArray

from dexkin.exceptions import UrdfError
from dexkin.lie import se3, so3
from dexkin.surfaces import Cylinder, Plane, Sphere
from dexkin.surfaces.base import Surface

__all__ = ["BOX_FACES", "BoxFace", "CapsuleEnd", "CollisionKind", "FingerSurface", "UrdfCollision",
           "surface_of"]

F = NDArray[np.float64]

#: A face of a box, by the outward axis of the box frame.
BoxFace = Literal["+x", "-x", "+y", "-y", "+z", "-z"]

#: An end cap of a capsule, on its axis (z of the geometry).
CapsuleEnd = Literal["+z", "-z"]

#: What a ``<collision>`` element holds (``"none"``: no geometry).
CollisionKind = Literal["sphere", "capsule", "cylinder", "box", "mesh", "none"]

#: Faces of a box, by the outward axis of the box frame.
BOX_FACES: tuple[str, ...] = get_args(BoxFace)


@dataclass(frozen=True, eq=False)
class UrdfCollision:
    """One ``<collision>`` element of a link.

    Attributes:
        link: the URDF link's name.
        index: its position among the link's collision elements (0-based).
        kind: ``"sphere"``, ``"capsule"``, ``"cylinder"``, ``"box"``, ``"mesh"`` or ``"none"``
            (no geometry).
        origin: ``(4, 4)`` pose of the geometry in the URDF link frame.
        radius: sphere, capsule and cylinder radius (else None).
        length: capsule and cylinder length along the geometry's z axis (else None).
        size: ``(3,)`` box size (else None).
        name: the element's ``name`` attribute, if any.
    """

    link: str
    index: int
    kind: CollisionKind
    origin: F
    radius: float | None = None
    length: float | None = None
    size: F | None = None
    name: str | None = None


@dataclass(frozen=True, eq=False)
class FingerSurface:
    """A finger surface placed on a dexkin link (what a :class:`~dexkin.grasp.GraspContact` needs).

    Attributes:
        surface: the surface, in its own frame.
        link: dexkin's link carrying it (None: the tip frame).
        pose: ``(4, 4)`` the surface frame in that link frame (``surface_pose``).
        source: a description of where it came from (for messages and reports).
    """

    surface: Surface
    link: int | None
    pose: F
    source: str


def _face_transform(face: str, size: F) -> F:
    """The frame on a box face: origin at the face centre, z along the outward normal."""
    if face not in BOX_FACES:
        raise UrdfError(f"unknown box face {face!r}; faces: {', '.join(BOX_FACES)}")
    sign = 1.0 if face[0] == "+" else -1.0
    axis = "xyz".index(face[1])
    half = 0.5 * float(size[axis])
    rot = {"+z": np.zeros(3), "-z": np.array([math.pi, 0, 0]),
           "+x": np.array([0, math.pi / 2, 0]), "-x": np.array([0, -math.pi / 2, 0]),
           "+y": np.array([-math.pi / 2, 0, 0]), "-y": np.array([math.pi / 2, 0, 0])}[face]
    p = np.zeros(3)
    p[axis] = sign * half
    return se3.from_rotation_translation(so3.exp(rot), p)


def surface_of(col: UrdfCollision, *, face: BoxFace,
               end: CapsuleEnd) -> tuple[Surface, F, str]:
    """(surface, pose of the surface frame in the URDF link frame, description)."""
    where = f"collision {col.index} of link {col.link!r}"
    if col.kind == "sphere":
        assert col.radius is not None
        return Sphere(col.radius), col.origin, f"{where} (sphere r = {col.radius:g})"
    if col.kind == "capsule":
        assert col.radius is not None and col.length is not None
        if end not in ("+z", "-z"):
            raise UrdfError(f"capsule end must be '+z' or '-z'; got {end!r}")
        shift = se3.from_rotation_translation(
            np.eye(3), [0.0, 0.0, (0.5 if end == "+z" else -0.5) * col.length])
        return (Sphere(col.radius), col.origin @ shift,
                f"{where} (capsule r = {col.radius:g}, its {end} end cap)")
    if col.kind == "cylinder":
        assert col.radius is not None and col.length is not None
        return (Cylinder(col.radius, 0.5 * col.length), col.origin,
                f"{where} (cylinder r = {col.radius:g}, length {col.length:g})")
    if col.kind == "box":
        assert col.size is not None
        return (Plane(float(np.min(col.size))), col.origin @ _face_transform(face, col.size),
                f"{where} (box face {face})")
    raise UrdfError(f"{where} is a {col.kind}: only sphere, capsule, cylinder and box "
                    "collision primitives give a dexkin surface; give the surface yourself "
                    "(a scenario's surface key, or a GraspContact surface)")

