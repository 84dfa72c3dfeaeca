"""Fingers and hands from URDF files (parsed by yourdfpy; ``pip install 'dexkin[urdf]'``).

A URDF describes a tree of links joined by joints.  Joint J between links ``parent`` and
``child`` has a fixed ``origin`` ``g_parent_J`` and an ``axis`` in J's frame, and

``g_parent_child(q) = origin · motion(q)``, motion = rotation by q about the axis (revolute,
continuous) or translation by q along it (prismatic), identity (fixed).

dexkin's fingers are products of exponentials (docs/conventions.md §8): screws in the finger
**base frame** at θ = 0, and link k's frame coincides with the base frame at θ = 0.  Converting
the path ``base_link → … → tip_link`` of a URDF:

* the **finger base** is the parent link of the first moving joint on the path; fixed joints
  before it are folded into ``base = g_palm_baselink · g_baselink_fingerbase``;
* the reference configuration is q = 0 for every independent joint (mimic joints at their
  offset, below); walking the path at that configuration gives each joint's frame
  ``g_B_J = g_B_parent · origin`` in base coordinates, and the unit screw
  ``ξ = (−ω × p, ω)`` with ``ω = R_B_J axis`` through ``p = p_B_J`` (revolute, continuous) or
  ``ξ = (R_B_J axis, 0)`` (prismatic);
* the **tip frame** is the URDF frame of ``tip_link`` at the reference configuration,
  ``tip = g_B_tiplink``; so ``forward_kinematics(θ)`` is the pose of the URDF tip link frame;
* **links**: the URDF link after the k-th moving joint of the path is carried by dexkin link k,
  but its URDF frame is not dexkin's link frame.  :meth:`UrdfFinger.link_frame` gives, for any
  URDF link rigidly attached to the chain, ``(k, g_{link_k, urdf_link})``, the constant offset
  from dexkin's link frame (which is the base frame at θ = 0) to the URDF link frame; it equals
  the URDF link's pose in the base frame at θ = 0.  Surfaces and contacts on a URDF link are
  placed with it (:meth:`UrdfFinger.collision_surface` does so).

Joint types: ``revolute`` and ``prismatic`` with their ``<limit lower upper>`` (required),
``continuous`` (an unlimited revolute joint), ``fixed`` (folded into the neighbouring
transforms).  ``floating`` and ``planar`` joints are refused.

**Mimic joints** (``<mimic joint multiplier offset>``, as yourdfpy reads them): joint j follows
``q_j = m q_i + o``.  The finger's configuration θ holds the independent joints only (in path
order), ``q = b + A θ`` with ``b`` the offsets and ``A`` the ``(n_moving, dof)`` coupling
matrix (mimics of mimics are resolved).  The screws are taken at ``q = b``, so dexkin's
conventions hold (θ = 0 is the reference, link frames coincide with the base frame there) and
``g(θ) = base · Π_j exp(ξ_j (A θ)_j) · g_k(0)``, body Jacobian ``J_full A`` — the coupled
contribution of every mimic joint is in the columns of its leader.  Integer links count the
**moving** joints of the path (mimic joints included): ``num_links = n_moving + 1``, while
``dof`` is the number of independent joints.  The mimicked joint must lie on the same path;
mimic joints have no limits of their own in dexkin (they follow their leader).

**Collision primitives** as fingertip surfaces (:meth:`UrdfFinger.collision_surface`):

| URDF | dexkin surface | pose |
|---|---|---|
| ``<sphere radius>`` | ``Sphere(radius)`` | the collision origin |
| ``<capsule radius length>`` | ``Sphere(radius)`` at one end cap | origin · Tz(±length/2) |
| ``<cylinder radius length>`` | ``Cylinder(radius, length/2)`` (about z) | the collision origin |
| ``<box size>`` | ``Plane()`` on one face (``face="+z"`` …) | origin · (face centre, z out) |
| ``<mesh>`` | refused: give the surface yourself | |

``<capsule>`` is not standard URDF (Drake and some exporters use it) and yourdfpy does not read
it: dexkin records each capsule and hands yourdfpy a cylinder of the same size in its place.
Only its end caps are spherical, so a capsule becomes the sphere of the chosen cap (``end``,
default ``"+z"``, the cap at ``+length/2`` on the capsule's axis), the usual fingertip pad.
Sphere charts have their poles on ±z of the surface frame: ``rotation`` turns the surface frame
(``pose = … · rotation``) so that the contacts lie away from them.
"""

from __future__ import annotations

import importlib.resources
import io
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._files import MAX_URDF_FILE_BYTES, read_text_file
from dexkin.exceptions import DexkinError, ShapeError, UrdfError
from dexkin.fingers.chain import SerialChain
from dexkin.fingers.joint import Joint
from dexkin.lie import se3, so3
from dexkin.surfaces import Cylinder, Plane, Sphere
from dexkin.surfaces.base import Surface

__all__ = [
    "BOX_FACES",
    "SHIPPED_HANDS",
    "FingerSurface",
    "UrdfCollision",
    "UrdfFinger",
    "UrdfModel",
    "finger_from_urdf",
    "hand_from_urdf",
    "load_urdf",
    "shipped_hand_path",
]

F = NDArray[np.float64]

#: The hand models shipped with dexkin (``src/dexkin/data/hands/<name>.urdf``).
SHIPPED_HANDS: tuple[str, ...] = ("four_finger_16dof", "three_finger")

#: Faces of a box, by the outward axis of the box frame.
BOX_FACES: tuple[str, ...] = ("+x", "-x", "+y", "-y", "+z", "-z")

#: Joint types dexkin converts; the others (floating, planar) are refused.
_MOVING = ("revolute", "continuous", "prismatic")

_INSTALL_HINT = "pip install 'dexkin[urdf]'"


def _yourdfpy() -> Any:
    """Import yourdfpy lazily (an optional dependency)."""
    try:
        import yourdfpy
    except ImportError:
        raise DexkinError(f"URDF import needs the yourdfpy package: {_INSTALL_HINT}") from None
    return yourdfpy


def _etree() -> Any:
    try:
        from lxml import etree
    except ImportError:  # pragma: no cover - lxml is a dependency of yourdfpy
        raise DexkinError(f"URDF import needs the lxml package: {_INSTALL_HINT}") from None
    return etree


def _xml_parser() -> Any:
    """The lxml parser for URDF text: no entity expansion, no DTD, no network, bounded tree.

    A URDF may come from anywhere (a scenario names it): external entities would read local
    files or URLs into the model (XXE), nested internal entities expand exponentially.  The
    options are given explicitly rather than relying on lxml's defaults, which differ between
    versions (before lxml 5, external entities were resolved).
    """
    etree = _etree()
    return etree.XMLParser(remove_blank_text=True, resolve_entities=False, no_network=True,
                           load_dtd=False, dtd_validation=False, huge_tree=False,
                           remove_pis=True)


def shipped_hand_path(name: str) -> Path:
    """The path of a hand model shipped with dexkin (one of :data:`SHIPPED_HANDS`).

    Raises:
        UrdfError: for an unknown name (the message lists the shipped hands).
    """
    stem = name[:-5] if name.endswith(".urdf") else name
    if stem not in SHIPPED_HANDS:
        raise UrdfError(f"no shipped hand named {name!r}; shipped hands: "
                        f"{', '.join(SHIPPED_HANDS)}")
    ref = importlib.resources.files("dexkin").joinpath("data", "hands", f"{stem}.urdf")
    return Path(str(ref))


# ---------------------------------------------------------------------------- collisions

@dataclass(frozen=True, eq=False)
class UrdfCollision:
    """One ``<collision>`` element of a link.

    Attributes:
        link: the URDF link's name.
        index: its position among the link's collision elements (0-based).
        kind: ``"sphere"``, ``"capsule"``, ``"cylinder"``, ``"box"`` or ``"mesh"``.
        origin: ``(4, 4)`` pose of the geometry in the URDF link frame.
        radius: sphere, capsule and cylinder radius (else None).
        length: capsule and cylinder length along the geometry's z axis (else None).
        size: ``(3,)`` box size (else None).
        name: the element's ``name`` attribute, if any.
    """

    link: str
    index: int
    kind: str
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


def _surface_of(col: UrdfCollision, *, face: str, end: str) -> tuple[Surface, F, str]:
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


# ---------------------------------------------------------------------------- the model

def _origin(jt: Any) -> F:
    return np.eye(4) if jt.origin is None else np.array(jt.origin, dtype=np.float64)


def _motion(jtype: str, axis: F, q: float) -> F:
    """The joint motion ``motion(q)`` in the joint frame."""
    if jtype in ("revolute", "continuous"):
        return se3.from_rotation_translation(so3.exp(axis * q), np.zeros(3))
    if jtype == "prismatic":
        return se3.from_rotation_translation(np.eye(3), axis * q)
    return np.eye(4)


class UrdfModel:
    """A parsed URDF: links, joints and collision primitives (read by yourdfpy).

    Build with :func:`load_urdf` (a file) or :meth:`from_string`; then :meth:`finger` and
    :meth:`hand` convert chains of it.

    Attributes:
        name: the robot's name.
        source: the file (or the label given to :meth:`from_string`), for messages.
        path: the file, or None.
        urdf: the ``yourdfpy.URDF`` object (no meshes loaded, no scene graph).
        xml: the URDF text as read (comments removed, capsules written as cylinders), for
            other libraries (Pinocchio) to read the same model.
    """

    def __init__(self, urdf: Any, source: str, path: Path | None,
                 capsules: Mapping[tuple[str, int], tuple[float, float]]) -> None:
        self.urdf = urdf
        self.source = source
        self.path = path
        self.xml = ""
        robot = urdf.robot
        self.name = str(robot.name)
        self._links = {lk.name: lk for lk in robot.links}
        self._joints = {jt.name: jt for jt in robot.joints}
        self._capsules = dict(capsules)
        self._parent_joint: dict[str, Any] = {}
        self._check_tree()

    # ------------------------------------------------------------------ loading
    @classmethod
    def from_string(cls, text: str, *, source: str = "<urdf>",
                    path: Path | None = None) -> UrdfModel:
        """Parse URDF text.

        Raises:
            UrdfError: for text that is not XML, not a ``<robot>``, or not a valid tree.
        """
        yourdfpy = _yourdfpy()
        etree = _etree()
        if not isinstance(text, str):
            raise UrdfError(f"{source}: URDF text must be a string; got {type(text).__name__}")
        if len(text) > MAX_URDF_FILE_BYTES:
            raise UrdfError(f"{source}: the URDF text has {len(text):,} characters, more than "
                            f"the {MAX_URDF_FILE_BYTES:,} allowed")
        try:
            root = etree.fromstring(text.encode("utf-8"), parser=_xml_parser())
        except etree.XMLSyntaxError as exc:
            raise UrdfError(f"{source}: not well-formed XML: {exc}") from None
        except (ValueError, UnicodeError) as exc:
            raise UrdfError(f"{source}: not well-formed XML: {exc}") from None
        docinfo = root.getroottree().docinfo
        if docinfo.doctype or docinfo.internalDTD is not None or docinfo.externalDTD is not None:
            raise UrdfError(f"{source}: a URDF must not have a <!DOCTYPE> (dexkin does not load "
                            "DTDs or expand entities)")
        if root.tag != "robot":
            raise UrdfError(f"{source}: the root element must be <robot>; got <{root.tag}>")
        if not root.get("name"):
            raise UrdfError(f"{source}: the <robot> element needs a name attribute")
        capsules = cls._replace_capsules(root, source)
        etree.strip_tags(root, etree.Comment)
        data = etree.tostring(root)
        try:
            urdf = yourdfpy.URDF.load(io.BytesIO(data), build_scene_graph=False,
                                      build_collision_scene_graph=False, load_meshes=False,
                                      load_collision_meshes=False)
        except Exception as exc:  # yourdfpy raises AttributeError, ValueError, KeyError, ...
            raise UrdfError(f"{source}: yourdfpy cannot read the URDF "
                            f"({type(exc).__name__}: {exc}); check that every <joint> has "
                            "name, type, <parent link> and <child link>, and every <geometry> "
                            "one of box, cylinder, sphere, mesh") from None
        out = cls(urdf, source, path, capsules)
        out.xml = data.decode("utf-8")
        return out

    @staticmethod
    def _replace_capsules(root: Any, source: str) -> dict[tuple[str, int], tuple[float, float]]:
        """Replace ``<capsule>`` geometries by cylinders of the same size; return them."""
        out: dict[tuple[str, int], tuple[float, float]] = {}
        for link in root.findall("link"):
            for i, col in enumerate(link.findall("collision")):
                geo = col.find("geometry")
                cap = None if geo is None else geo.find("capsule")
                if cap is None:
                    continue
                try:
                    r, ln = float(cap.get("radius")), float(cap.get("length"))
                except (TypeError, ValueError):
                    raise UrdfError(
                        f"{source}: link {link.get('name')!r} collision {i}: a <capsule> needs "
                        f"numeric radius and length; got radius={cap.get('radius')!r}, "
                        f"length={cap.get('length')!r}") from None
                out[(str(link.get("name")), i)] = (r, ln)
                cap.tag = "cylinder"
        return out

    def _check_tree(self) -> None:
        src = self.source
        if not self._links:
            raise UrdfError(f"{src}: the URDF has no <link>")
        names = [lk.name for lk in self.urdf.robot.links]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise UrdfError(f"{src}: duplicate link names {dup}")
        jnames = [jt.name for jt in self.urdf.robot.joints]
        dup = sorted({n for n in jnames if jnames.count(n) > 1})
        if dup:
            raise UrdfError(f"{src}: duplicate joint names {dup}")
        for jt in self.urdf.robot.joints:
            for role in ("parent", "child"):
                ln = getattr(jt, role)
                if ln not in self._links:
                    raise UrdfError(f"{src}: joint {jt.name!r} names {role} link {ln!r}, which "
                                    f"is not a <link> of the URDF{_close(ln, self._links)}")
            if jt.child in self._parent_joint:
                raise UrdfError(f"{src}: link {jt.child!r} is the child of two joints "
                                f"({self._parent_joint[jt.child].name!r} and {jt.name!r}); a "
                                "URDF must be a tree")
            self._parent_joint[jt.child] = jt
        for ln in self._links:  # cycles
            seen = {ln}
            cur = ln
            while cur in self._parent_joint:
                cur = self._parent_joint[cur].parent
                if cur in seen:
                    raise UrdfError(f"{src}: the joints form a cycle through link {cur!r}")
                seen.add(cur)

    # ------------------------------------------------------------------ queries
    @property
    def link_names(self) -> tuple[str, ...]:
        """The links, in file order."""
        return tuple(self._links)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The joints, in file order."""
        return tuple(self._joints)

    @property
    def root_link(self) -> str:
        """The link that is nobody's child (the first, if several)."""
        for ln in self._links:
            if ln not in self._parent_joint:
                return ln
        raise UrdfError(f"{self.source}: no root link")  # pragma: no cover - cycles refused

    def joint(self, name: str) -> Any:
        """The ``yourdfpy.Joint`` of that name."""
        try:
            return self._joints[name]
        except KeyError:
            raise UrdfError(f"{self.source}: no joint named {name!r}"
                            f"{_close(name, self._joints)}") from None

    def _check_link(self, name: str, what: str = "link") -> None:
        if name not in self._links:
            raise UrdfError(f"{self.source}: no link named {name!r} ({what})"
                            f"{_close(name, self._links)}; links: {', '.join(self._links)}")

    def joints_between(self, base_link: str, tip_link: str) -> list[Any]:
        """The joints on the path from ``base_link`` down to ``tip_link``, base first.

        Raises:
            UrdfError: for unknown links, or when ``tip_link`` is not below ``base_link``.
        """
        self._check_link(base_link, "base link")
        self._check_link(tip_link, "tip link")
        chain: list[Any] = []
        cur = tip_link
        while cur != base_link:
            jt = self._parent_joint.get(cur)
            if jt is None:
                raise UrdfError(f"{self.source}: link {tip_link!r} is not below link "
                                f"{base_link!r} in the URDF tree (its root is "
                                f"{self._ancestors(tip_link)[-1]!r})")
            chain.append(jt)
            cur = jt.parent
        return chain[::-1]

    def _ancestors(self, link: str) -> list[str]:
        out = [link]
        while out[-1] in self._parent_joint:
            out.append(self._parent_joint[out[-1]].parent)
        return out

    def collisions(self, link: str) -> tuple[UrdfCollision, ...]:
        """The collision primitives of a link, in file order."""
        self._check_link(link)
        out = []
        for i, col in enumerate(self._links[link].collisions):
            origin = np.eye(4) if col.origin is None else np.array(col.origin, dtype=np.float64)
            geo = col.geometry
            name = col.name
            if (link, i) in self._capsules:
                r, ln = self._capsules[(link, i)]
                out.append(UrdfCollision(link, i, "capsule", origin, radius=r, length=ln,
                                         name=name))
            elif geo is None:
                out.append(UrdfCollision(link, i, "none", origin, name=name))
            elif geo.sphere is not None:
                out.append(UrdfCollision(link, i, "sphere", origin,
                                         radius=float(geo.sphere.radius), name=name))
            elif geo.cylinder is not None:
                out.append(UrdfCollision(link, i, "cylinder", origin,
                                         radius=float(geo.cylinder.radius),
                                         length=float(geo.cylinder.length), name=name))
            elif geo.box is not None:
                out.append(UrdfCollision(link, i, "box", origin,
                                         size=np.array(geo.box.size, dtype=np.float64),
                                         name=name))
            else:
                out.append(UrdfCollision(link, i, "mesh", origin, name=name))
        return tuple(out)

    def link_pose(self, link: str, q: Mapping[str, float] | None = None,
                  *, relative_to: str | None = None) -> F:
        """``(4, 4)`` the URDF frame of ``link`` relative to ``relative_to`` (default: the root).

        ``q`` maps joint names to values (missing: 0; mimic joints follow their leaders).
        """
        top = self.root_link if relative_to is None else relative_to
        vals = dict(q or {})
        g = np.eye(4)
        for jt in self.joints_between(top, link):
            g = g @ _origin(jt) @ _motion(jt.type, self._axis(jt), self._value(jt, vals))
        return g

    def _value(self, jt: Any, vals: Mapping[str, float]) -> float:
        if jt.type == "fixed":
            return 0.0
        if jt.mimic is not None:
            leader = self.joint(jt.mimic.joint)
            m = 1.0 if jt.mimic.multiplier is None else float(jt.mimic.multiplier)
            o = 0.0 if jt.mimic.offset is None else float(jt.mimic.offset)
            return m * self._value(leader, vals) + o
        return float(vals.get(jt.name, 0.0))

    def _axis(self, jt: Any) -> F:
        if jt.type not in _MOVING:
            return np.zeros(3)
        a = np.array([1.0, 0.0, 0.0] if jt.axis is None else jt.axis, dtype=np.float64)
        n = float(np.linalg.norm(a))
        if a.shape != (3,) or not np.all(np.isfinite(a)) or not n > 1e-12:
            raise UrdfError(f"{self.source}: joint {jt.name!r} has an invalid axis "
                            f"{np.asarray(jt.axis).tolist()}; expected a non-zero 3-vector")
        return a / n

    # ------------------------------------------------------------------ conversion
    def finger(self, base_link: str, tip_link: str, *, name: str | None = None,
               base: ArrayLike | None = None, tip_offset: ArrayLike | None = None) -> UrdfFinger:
        """The finger on the path ``base_link → tip_link`` (see the module docstring).

        Args:
            base_link: the link fixed in the palm (the palm link of a hand).
            tip_link: the fingertip link; its URDF frame is the finger's tip frame.
            name: the finger's name (default: ``tip_link``).
            base: ``(4, 4)`` the pose of ``base_link`` in dexkin's palm frame (default I).
            tip_offset: ``(4, 4)`` extra transform after the tip link frame (default I).

        Raises:
            UrdfError: for unknown links, a path with unsupported joints, missing or
                inconsistent limits, or a mimic joint whose leader is not on the path.
        """
        return _convert(self, base_link, tip_link, name=name or tip_link, base=base,
                        tip_offset=tip_offset)

    def hand(self, palm_link: str, tip_links: Mapping[str, str] | Sequence[str], *,
             base: ArrayLike | None = None) -> list[UrdfFinger]:
        """Several fingers sharing a palm: one :class:`UrdfFinger` per tip link.

        Args:
            palm_link: the palm link (fixed in dexkin's palm frame).
            tip_links: ``{finger name: tip link}`` (or a list of tip links, named after them).
            base: ``(4, 4)`` the pose of ``palm_link`` in dexkin's palm frame (default I).

        Raises:
            UrdfError: as for :meth:`finger`, or when two fingers share a moving joint.
        """
        items = (list(tip_links.items()) if isinstance(tip_links, Mapping)
                 else [(t, t) for t in tip_links])
        if not items:
            raise UrdfError(f"{self.source}: a hand needs at least one tip link")
        fingers = [self.finger(palm_link, tip, name=nm, base=base) for nm, tip in items]
        owner: dict[str, str] = {}
        for f in fingers:
            for jn in f.moving_joint_names:
                if jn in owner:
                    raise UrdfError(f"{self.source}: fingers {owner[jn]!r} and {f.name!r} share "
                                    f"the moving joint {jn!r}; a hand's fingers must branch at "
                                    "the palm (or a link fixed to it)")
                owner[jn] = f.name
        return fingers


def _close(name: str, options: Mapping[str, Any] | Sequence[str]) -> str:
    import difflib

    m = difflib.get_close_matches(name, list(options), n=1, cutoff=0.6)
    return f" (did you mean {m[0]!r}?)" if m else ""


def load_urdf(source: str | Path | UrdfModel) -> UrdfModel:
    """Read a URDF file (or pass a :class:`UrdfModel` through).

    ``source`` may also be a shipped hand, ``"dexkin:three_finger"`` (see :data:`SHIPPED_HANDS`).

    Raises:
        UrdfError: when the file is missing or unreadable, or is not a valid URDF.
        DexkinError: when yourdfpy is not installed (``pip install 'dexkin[urdf]'``).
    """
    if isinstance(source, UrdfModel):
        return source
    if isinstance(source, str) and source.startswith("dexkin:"):
        p = shipped_hand_path(source[len("dexkin:"):].removeprefix("hands/"))
    elif isinstance(source, str | os.PathLike):
        p = Path(source)
    else:
        raise UrdfError(f"a URDF source must be a path, 'dexkin:<hand>' or a UrdfModel; got a "
                        f"{type(source).__name__}")
    _yourdfpy()
    text = read_text_file(p, "URDF file", UrdfError, max_bytes=MAX_URDF_FILE_BYTES)
    return UrdfModel.from_string(text, source=str(p), path=p)


def finger_from_urdf(source: str | Path | UrdfModel, base_link: str, tip_link: str, *,
                     name: str | None = None, base: ArrayLike | None = None,
                     tip_offset: ArrayLike | None = None) -> UrdfFinger:
    """One finger from a URDF: :meth:`UrdfModel.finger` of :func:`load_urdf`."""
    return load_urdf(source).finger(base_link, tip_link, name=name, base=base,
                                    tip_offset=tip_offset)


def hand_from_urdf(source: str | Path | UrdfModel, palm_link: str,
                   tip_links: Mapping[str, str] | Sequence[str], *,
                   base: ArrayLike | None = None) -> list[UrdfFinger]:
    """A hand from a URDF: :meth:`UrdfModel.hand` of :func:`load_urdf`.

    Returns one :class:`UrdfFinger` (a :class:`~dexkin.fingers.SerialChain`) per tip link, in
    the order given; each finger's base is the pose, in the palm, of the parent link of its
    first moving joint.
    """
    return load_urdf(source).hand(palm_link, tip_links, base=base)


def _convert(model: UrdfModel, base_link: str, tip_link: str, *, name: str,
             base: ArrayLike | None, tip_offset: ArrayLike | None) -> UrdfFinger:
    src = model.source
    path = model.joints_between(base_link, tip_link)
    where = f"{src}: finger {name!r} ({base_link} → {tip_link})"
    for jt in path:
        if jt.type not in _MOVING + ("fixed",):
            raise UrdfError(f"{where}: joint {jt.name!r} has type {jt.type!r}; supported: "
                            "revolute, continuous, prismatic, fixed")
    moving = [jt for jt in path if jt.type in _MOVING]
    if not moving:
        raise UrdfError(f"{where}: the path has no moving joint (only fixed joints); use a "
                        "fixed finger instead")
    names = [jt.name for jt in moving]
    # Mimic coupling: q_full = b + A θ over the moving joints of the path.
    independent = [jt for jt in moving if jt.mimic is None]
    if not independent:
        raise UrdfError(f"{where}: every moving joint is a mimic joint")
    ind_index = {jt.name: i for i, jt in enumerate(independent)}
    n_full, n = len(moving), len(independent)
    A = np.zeros((n_full, n))
    b = np.zeros(n_full)

    def resolve(jt: Any, depth: int = 0) -> tuple[F, float]:
        if depth > n_full:
            raise UrdfError(f"{where}: the mimic joints form a cycle at joint {jt.name!r}")
        if jt.mimic is None:
            row = np.zeros(n)
            row[ind_index[jt.name]] = 1.0
            return row, 0.0
        leader_name = jt.mimic.joint
        if leader_name not in names:
            raise UrdfError(f"{where}: joint {jt.name!r} mimics {leader_name!r}, which is not a "
                            "moving joint on this finger's path; dexkin couples joints within "
                            "one finger only")
        m = 1.0 if jt.mimic.multiplier is None else float(jt.mimic.multiplier)
        o = 0.0 if jt.mimic.offset is None else float(jt.mimic.offset)
        row, off = resolve(moving[names.index(leader_name)], depth + 1)
        return m * row, m * off + o

    for j, jt in enumerate(moving):
        A[j], b[j] = resolve(jt)

    # Walk the path at the reference configuration q = b.
    g_top_B = np.eye(4)       # finger base frame in the base link frame
    started = False
    g = np.eye(4)             # current link frame in the finger base frame
    joints_full: list[Joint] = []
    link_of: dict[str, tuple[int, F]] = {}
    pre: list[tuple[str, F]] = [(base_link, np.eye(4))]  # links before the first moving joint
    k = 0
    for jt in path:
        if not started:
            if jt.type == "fixed":
                g_top_B = g_top_B @ _origin(jt)
                pre.append((jt.child, g_top_B.copy()))
                continue
            started = True
        g_J = g @ _origin(jt)
        if jt.type in _MOVING:
            j = names.index(jt.name)
            axis = model._axis(jt)
            limits = None if jt.mimic is not None else _limits(jt, where)
            w = g_J[:3, :3] @ axis
            if jt.type == "prismatic":
                joints_full.append(Joint.prismatic(w, limits=limits, name=jt.name))
            else:
                joints_full.append(Joint.revolute(w, g_J[:3, 3], limits=limits, name=jt.name))
            g = g_J @ _motion(jt.type, axis, float(b[j]))
            k += 1
        else:
            g = g_J
        link_of[jt.child] = (k, g.copy())
    # Links before the finger base (the base link and fixed links up to the finger base).
    for ln, g_top_l in pre:
        link_of.setdefault(ln, (0, se3.inverse(g_top_B) @ g_top_l))
    g_palm_top = np.eye(4) if base is None else _transform(base, "base")
    tip = link_of[tip_link][1]
    if tip_offset is not None:
        tip = tip @ _transform(tip_offset, "tip_offset")
    independent_idx = [names.index(jt.name) for jt in independent]
    return UrdfFinger(joints_full, independent_idx, A, b, tip=tip, base=g_palm_top @ g_top_B,
                      base_link_pose=g_palm_top, name=name,
                      model=model, base_link=base_link, tip_link=tip_link,
                      link_frames=link_of, moving_joint_names=tuple(names))


def _transform(g: ArrayLike, name: str) -> F:
    out = se3.check_transform(g, name)
    if out.ndim != 2:
        raise ShapeError(f"{name} must be a single (4, 4) transform; got shape {out.shape}")
    return np.array(out)


def _limits(jt: Any, where: str) -> tuple[float, float] | None:
    if jt.type == "continuous":
        return None
    lim = jt.limit
    if lim is None or lim.lower is None or lim.upper is None:
        have = "no <limit>" if lim is None else "a <limit> without lower and upper"
        raise UrdfError(f"{where}: {jt.type} joint {jt.name!r} has {have}; the URDF "
                        "specification requires <limit lower=... upper=...> for revolute and "
                        "prismatic joints (use type=\"continuous\" for an unlimited revolute "
                        "joint)")
    lo, hi = float(lim.lower), float(lim.upper)
    if not lo < hi:
        raise UrdfError(f"{where}: joint {jt.name!r} has limits lower = {lo:g} ≥ upper = {hi:g};"
                        " expected lower < upper")
    return (lo, hi)


# ---------------------------------------------------------------------------- the finger

class UrdfFinger(SerialChain):
    """A :class:`~dexkin.fingers.SerialChain` converted from a URDF path (module docstring).

    θ holds the independent joints of the path, in path order (``joint_names``); without mimic
    joints it is exactly the serial chain of those joints (``A = I``).

    Attributes:
        model: the :class:`UrdfModel` it came from.
        base_link: the URDF link fixed in the palm.
        base_link_pose: ``(4, 4)`` the pose of ``base_link`` in dexkin's palm frame (the
            ``base`` given when converting; ``base`` itself is the finger base's pose).
        tip_link: the URDF fingertip link (its frame is the tip frame).
    """

    def __init__(self, joints_full: Sequence[Joint], independent: Sequence[int],
                 mimic_matrix: ArrayLike, mimic_offsets: ArrayLike, *, tip: ArrayLike,
                 base: ArrayLike, base_link_pose: ArrayLike, name: str,
                 model: UrdfModel, base_link: str, tip_link: str,
                 link_frames: Mapping[str, tuple[int, F]],
                 moving_joint_names: tuple[str, ...]) -> None:
        A = np.array(mimic_matrix, dtype=np.float64)
        super().__init__([joints_full[j] for j in independent], tip=tip, base=base, name=name)
        self._full = SerialChain(list(joints_full), tip=tip, base=base, name=name)
        A.flags.writeable = False
        self._A = A
        off = np.array(mimic_offsets, dtype=np.float64)
        off.flags.writeable = False
        self._b = off
        self._has_mimic = A.shape[0] != A.shape[1] or not np.array_equal(A, np.eye(A.shape[1]))
        self.model = model
        blp = np.array(base_link_pose, dtype=np.float64)
        blp.flags.writeable = False
        self.base_link_pose = blp
        self.base_link = base_link
        self.tip_link = tip_link
        frames = {}
        for ln, (k, g) in link_frames.items():
            g = np.array(g)
            g.flags.writeable = False
            frames[ln] = (k, g)
        self._link_frames = frames
        self._moving_names = moving_joint_names

    # ------------------------------------------------------------------ description
    @property
    def joint_names(self) -> tuple[str, ...]:
        """URDF names of the independent joints: the entries of θ, in order."""
        return tuple(str(j.name) for j in self.joints)

    @property
    def moving_joint_names(self) -> tuple[str, ...]:
        """URDF names of every moving joint on the path (mimic joints included), in order."""
        return self._moving_names

    @property
    def mimic_matrix(self) -> F:
        """``(n_moving, dof)`` A in ``q = b + A θ`` (the identity without mimic joints)."""
        return self._A

    @property
    def mimic_offsets(self) -> F:
        """``(n_moving,)`` b in ``q = b + A θ`` (the mimic offsets; zero elsewhere)."""
        return self._b

    @property
    def has_mimic(self) -> bool:
        """True when some moving joint of the path is a mimic joint."""
        return self._has_mimic

    @property
    def full_chain(self) -> SerialChain:
        """The serial chain of every moving joint (screws at ``q = b``), driven by ``A θ``."""
        return self._full

    @property
    def coupling(self) -> F:
        """``(n_moving, dof)`` the mimic matrix A, which drives :attr:`full_chain`.

        The offsets b are in the full chain's screws (see :class:`~dexkin.fingers.ChainArrays`).
        """
        return self._A

    @property
    def num_links(self) -> int:
        """``n_moving + 1``: the base and the body after each moving joint of the path."""
        return self._full.dof + 1

    @property
    def link_names(self) -> tuple[str, ...]:
        """The URDF links on the path (and the base link), base first."""
        return tuple(self._link_frames)

    def urdf_configuration(self, theta: ArrayLike) -> F:
        """``q = b + A θ`` ``(..., n_moving)``: the URDF values of every moving joint."""
        th = self._check_theta(theta)
        return self._b + th @ self._A.T

    def theta_from_urdf(self, q: Mapping[str, float]) -> F:
        """θ ``(dof,)`` from URDF joint values by name (missing independent joints: 0)."""
        unknown = sorted(set(q) - set(self._moving_names))
        if unknown:
            raise UrdfError(f"finger {self.name!r} has no moving joints {unknown}; its joints: "
                            f"{', '.join(self.joint_names)}")
        return np.array([float(q.get(nm, 0.0)) for nm in self.joint_names])

    # ------------------------------------------------------------------ URDF links
    def link_frame(self, link: str) -> tuple[int, F]:
        """``(k, g_{link_k, urdf_link})`` for a URDF link rigidly attached to the finger.

        ``k`` is dexkin's link carrying it (0 the base, k after the k-th moving joint) and the
        ``(4, 4)`` transform is the constant pose of the URDF link frame in dexkin's link-k
        frame — equal to the URDF link's pose in the finger base frame at θ = 0, because
        dexkin's link frames coincide with the base frame there.  Links hanging off the path
        by fixed joints are found too.

        Raises:
            UrdfError: for a link that is not rigidly attached to this finger.
        """
        if link in self._link_frames:
            return self._link_frames[link]
        self.model._check_link(link)
        # Walk up through fixed joints to a link of the path.
        g = np.eye(4)
        cur = link
        while cur not in self._link_frames:
            jt = self.model._parent_joint.get(cur)
            if jt is None or jt.type != "fixed":
                why = ("it is not below the finger's path" if jt is None else
                       f"joint {jt.name!r} ({jt.type}) lies between them")
                raise UrdfError(f"link {link!r} is not rigidly attached to finger {self.name!r} "
                                f"({self.base_link} → {self.tip_link}): {why}; links of the "
                                f"finger: {', '.join(self._link_frames)}")
            g = _origin(jt) @ g
            cur = jt.parent
        k, g0 = self._link_frames[cur]
        return k, g0 @ g

    def urdf_link_pose(self, theta: ArrayLike, link: str) -> F:
        """``(..., 4, 4)`` the palm pose of a URDF link's frame: ``g_palm_link_k(θ) · offset``."""
        k, off = self.link_frame(link)
        return self.forward_kinematics(theta, k) @ off

    def urdf_link_jacobian(self, theta: ArrayLike, link: str) -> F:
        """``(..., 6, dof)`` body Jacobian of a URDF link frame: ``Ad_{offset}⁻¹ J^b_k``."""
        k, off = self.link_frame(link)
        return se3.adjoint(se3.inverse(off)) @ self.body_jacobian(theta, k)

    def collision_surface(self, link: str | None = None, index: int = 0, *, face: str = "+z",
                          end: str = "+z", rotation: ArrayLike | None = None) -> FingerSurface:
        """A finger surface from a URDF collision primitive (table in the module docstring).

        Args:
            link: the URDF link (default: the tip link).
            index: which of its ``<collision>`` elements (default the first).
            face: the face of a box (:data:`BOX_FACES`).
            end: the end cap of a capsule, ``"+z"`` or ``"-z"``.
            rotation: ``(3, 3)`` extra rotation of the surface frame (e.g. to turn a sphere
                chart's poles away from the contacts).

        Returns:
            the surface, dexkin's link carrying it (None when it is on the tip link) and its
            pose in that link frame.

        Raises:
            UrdfError: for a link without that collision element, a mesh, or a bad face.
        """
        ln = self.tip_link if link is None else link
        k, off = self.link_frame(ln)
        cols = self.model.collisions(ln)
        if not 0 <= index < len(cols):
            have = f"{len(cols)} <collision> elements" if cols else "no <collision> element"
            raise UrdfError(f"link {ln!r} of finger {self.name!r} has {have}; got index {index}")
        surf, g_link_surf, desc = _surface_of(cols[index], face=face, end=end)
        if rotation is not None:
            R = so3.check_rotation(rotation, "rotation")
            g_link_surf = g_link_surf @ se3.from_rotation_translation(R, np.zeros(3))
        if ln == self.tip_link:
            # On the tip: place it in the tip frame (link=None), whose frame is the tip link's.
            g_tip_link = se3.inverse(self.tip) @ off
            return FingerSurface(surf, None, g_tip_link @ g_link_surf, desc)
        return FingerSurface(surf, k, off @ g_link_surf, desc)

    # ------------------------------------------------------------------ kinematics
    def _resolve_link(self, link: object) -> tuple[int, F]:
        return self._full._resolve_link(link)

    def _evaluate(self, theta: ArrayLike, link: int | None) -> tuple[F, F, int]:
        th = self._check_theta(theta)
        if not self._has_mimic:
            return self._full._evaluate(th, link)
        q = th @ self._A.T  # q − b, the motion away from the reference
        g, S_full, k = self._full._evaluate(q, link)
        return g, S_full @ self._A[:k], self.dof

    def __repr__(self) -> str:
        types = "".join("R" if t == "revolute" else "P" for t in self.joint_types)
        extra = f", mimic joints: {self._full.dof - self.dof}" if self._has_mimic else ""
        return (f"UrdfFinger(name={self.name!r}, {self.base_link} → {self.tip_link}, "
                f"joints={types}, dof={self.dof}{extra})")
