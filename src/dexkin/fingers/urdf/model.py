"""URDF parsing: :class:`UrdfModel` (links, joints, collision primitives) and the loaders.

The text is parsed by lxml with entity expansion, DTDs and network access off, then read by
yourdfpy (both imported lazily: ``pip install 'dexkin[urdf]'``).  :meth:`UrdfModel.finger`
converts a path of the tree into a :class:`~dexkin.fingers.UrdfFinger` (the conversion and its
conventions: :mod:`dexkin.fingers.urdf`).
"""

from __future__ import annotations

import importlib.resources
import io
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._files import MAX_URDF_FILE_BYTES, read_text_file
from dexkin.exceptions import MissingDependencyError, UrdfError
from dexkin.fingers.urdf.collision import UrdfCollision
from dexkin.lie import se3, so3

if TYPE_CHECKING:
    from dexkin.fingers.urdf.finger import UrdfFinger

__all__ = [
    "SHIPPED_HANDS",
    "SHIPPED_MJCF_HANDS",
    "UrdfModel",
    "finger_from_urdf",
    "hand_from_urdf",
    "load_urdf",
    "shipped_hand_path",
]

F = NDArray[np.float64]

#: The hand models shipped with dexkin (``src/dexkin/data/hands/<name>.urdf``).
SHIPPED_HANDS: tuple[str, ...] = ("four_finger_16dof", "three_finger")

#: The MJCF hands shipped with dexkin (``data/hands/<name>.xml``; :mod:`dexkin.fingers.mjcf`).
SHIPPED_MJCF_HANDS: tuple[str, ...] = ("dexkin_allegro_like", "dexkin_leap_like",
                                       "dexkin_shadow_like")

#: Joint types dexkin converts; the others (floating, planar) are refused.
_MOVING = ("revolute", "continuous", "prismatic")

_INSTALL_HINT = "pip install 'dexkin[urdf]'"


def _yourdfpy() -> Any:
    """Import yourdfpy lazily (an optional dependency)."""
    try:
        import yourdfpy
    except ImportError:
        raise MissingDependencyError(
            f"URDF import needs the yourdfpy package: {_INSTALL_HINT}") from None
    return yourdfpy


def _etree() -> Any:
    try:
        from lxml import etree
    except ImportError:  # pragma: no cover - lxml is a dependency of yourdfpy
        raise MissingDependencyError(
            f"URDF import needs the lxml package: {_INSTALL_HINT}") from None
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
    """The path of a hand model shipped with dexkin.

    One of :data:`SHIPPED_HANDS` (URDF) or :data:`SHIPPED_MJCF_HANDS` (MJCF), with or without
    the ``.urdf``/``.xml`` suffix.

    Raises:
        UrdfError: for an unknown name (the message lists the shipped hands).
    """
    stem = name[:-5] if name.endswith(".urdf") else name[:-4] if name.endswith(".xml") else name
    if stem in SHIPPED_HANDS and not name.endswith(".xml"):
        suffix = "urdf"
    elif stem in SHIPPED_MJCF_HANDS and not name.endswith(".urdf"):
        suffix = "xml"
    else:
        raise UrdfError(f"no shipped hand named {name!r}; shipped hands: "
                        f"{', '.join(SHIPPED_HANDS + SHIPPED_MJCF_HANDS)}")
    ref = importlib.resources.files("dexkin").joinpath("data", "hands", f"{stem}.{suffix}")
    return Path(str(ref))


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
            elif geo.mesh is not None:
                sc = geo.mesh.scale
                out.append(UrdfCollision(
                    link, i, "mesh", origin, name=name, filename=str(geo.mesh.filename),
                    scale=None if sc is None else np.broadcast_to(
                        np.asarray(sc, dtype=np.float64), (3,)).copy(),
                    base_dir=None if self.path is None else Path(self.path).parent))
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
        """The finger on the path ``base_link → tip_link`` (:mod:`dexkin.fingers.urdf`).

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
        from dexkin.fingers.urdf.finger import convert_path  # the finger builds on the model

        return convert_path(self, base_link, tip_link, name=name or tip_link, base=base,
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
        MissingDependencyError: when yourdfpy is not installed (``pip install 'dexkin[urdf]'``).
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

