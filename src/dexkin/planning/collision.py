"""Collision geometry of a hand and the distances a planner checks, batched over leading axes.

A hand is modelled by **capsules**: per link a segment ``p0 → p1`` (in that link's frame) and a
radius, i.e. the set of points within the radius of the segment (a sphere is a segment of
length 0).  :func:`finger_capsules` builds them

* from the hand's own collision geometry where it has it — the ``<collision>`` elements of a
  URDF finger (:mod:`dexkin.fingers.urdf`) and the collision geoms of an MJCF finger
  (:mod:`dexkin.fingers.mjcf`), each turned into the capsule that bounds it: a sphere is
  itself; a capsule is itself; a cylinder (radius r, length ℓ) is the capsule on its axis
  segment with radius r (larger by at most r at each end); a box is the capsule on its longest
  axis with the radius of its cross-section's half-diagonal; an ellipsoid (semi-axes
  a ≤ b ≤ c) is the capsule of radius b on the segment ±(c − b) along c's axis; an MJCF mesh
  is the capsule along its vertices' principal axis that contains them all.  Geometry that
  gives no capsule (a URDF mesh, a plane, a height field) is skipped.  The palm (link 0, fixed
  in the palm frame and shared by every finger) is not part of a finger;
* else from the chain's skeleton (the polyline base → joints → tip of
  ``viz.geometry.chain_skeleton``): link k carries the segment from joint k's anchor to joint
  k + 1's (the last link: to the tip frame's origin), with a radius given, or derived from
  the finger's contact surface (a sphere's or a cylinder's radius, an ellipsoid's smallest
  semi-axis); a sphere contact surface is added as a capsule of its own.

:func:`clearance` gives the signed distances (negative: penetration depth) of every capsule
to the object and between the fingers.  The object is

* a :class:`~dexkin.surfaces.Sphere`: closed forms — the distance of a segment to the centre,
  less the two radii;
* anything else closed (a mesh, an ellipsoid, a finite cylinder, ...): its convex hull — the
  :class:`~dexkin.surfaces.mesh.MeshSurface`'s vertices, else the surface sampled on an
  :data:`HULL_SAMPLES` × :data:`HULL_SAMPLES` grid of its chart (the surface's own
  ``_sample_alphas``) — and the capsule-to-convex signed distance of coal (GJK, EPA for
  penetration; ``pip install dexkin[pinocchio]``, which brings coal).  For a non-convex object
  the hull's distances are lower bounds of the true ones (conservative); a sampled hull lies
  inside a convex surface by at most its sagitta (≈ R (1 − cos(π / HULL_SAMPLES)) for a
  curvature radius R, 0.2 % of R).

**The tip link.**  Every capsule is measured, including those of the links that carry a
contact (the fingertip).  At a closed grasp state the contact surface touches the object, so
the capsule that is the contact surface (the tip sphere of the shipped hands) is at distance
≈ 0 — to the closure residual, and the hull's sagitta for a non-sphere — and so is
:attr:`Clearance.object` of a contacting finger.  :attr:`Clearance.object_free` leaves out the
capsules of contact-carrying links (:attr:`FingerCapsules.contact`): it is the penetration
test of a grasp; :attr:`Clearance.object` is that of a finger moving in free space (a lifted
finger must keep it > 0).  Finger–finger distances use every capsule.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import EPS
from dexkin._validation import as_float, as_float_array, broadcast_batch
from dexkin.exceptions import ArgumentError, MissingDependencyError, ShapeError
from dexkin.lie import se3

__all__ = ["HULL_SAMPLES", "Clearance", "FingerCapsules", "clearance", "finger_capsules",
           "segment_distance"]

F = NDArray[np.float64]

#: Grid size per chart coordinate of the sampled convex hull of a non-mesh object.
HULL_SAMPLES: int = 48


@dataclass(frozen=True, eq=False)
class FingerCapsules:
    """The capsules of one finger (``c`` of them), each on one of its links.

    Attributes:
        finger: the finger's name.
        link: ``(c,)`` dexkin's link carrying each capsule (``Finger.forward_kinematics`` link
            numbers, ≥ 1).
        p0: ``(c, 3)`` the segment's first end, in that link's frame.
        p1: ``(c, 3)`` its second end (equal to ``p0`` for a sphere).
        radius: ``(c,)`` radii (> 0).
        contact: ``(c,)`` bool: the capsule's link carries a contact of the grasp.
        source: ``c`` descriptions (where each capsule came from).
    """

    finger: str
    link: NDArray[np.intp]
    p0: F
    p1: F
    radius: F
    contact: NDArray[np.bool_]
    source: tuple[str, ...]

    def __post_init__(self) -> None:
        c = len(self.source)
        p0 = np.array(as_float_array(self.p0, (3,), "p0"), dtype=np.float64).reshape(-1, 3)
        p1 = np.array(as_float_array(self.p1, (3,), "p1"), dtype=np.float64).reshape(-1, 3)
        r = np.array(as_float_array(self.radius, (), "radius"), dtype=np.float64).reshape(-1)
        link = np.asarray(self.link).reshape(-1).astype(np.intp)
        contact = np.asarray(self.contact, dtype=bool).reshape(-1)
        if not (p0.shape[0] == p1.shape[0] == r.shape[0] == link.shape[0] == contact.shape[0]
                == c):
            raise ShapeError(f"capsules of finger {self.finger!r}: p0, p1, radius, link, "
                             f"contact and source must have one entry per capsule; got "
                             f"{p0.shape[0]}, {p1.shape[0]}, {r.shape[0]}, {link.shape[0]}, "
                             f"{contact.shape[0]}, {c}")
        if np.any(r <= 0):
            raise ArgumentError(f"capsule radii of finger {self.finger!r} must be > 0; got "
                                f"{r.tolist()}")
        for name, a in (("link", link), ("p0", p0), ("p1", p1), ("radius", r),
                        ("contact", contact)):
            a.flags.writeable = False
            object.__setattr__(self, name, a)

    def __len__(self) -> int:
        return len(self.source)


@dataclass(frozen=True, eq=False)
class Clearance:
    """Signed distances of a hand's capsules (negative: penetration depth), batch ``...``.

    Attributes:
        object: ``(..., n_fingers)`` each finger's smallest distance to the object, over all
            its capsules (≈ 0 for a finger in contact: module doc, **The tip link**).
        object_free: ``(..., n_fingers)`` the same over the capsules whose links carry no
            contact (inf for a finger without such capsules).
        fingers: ``(..., n_fingers, n_fingers)`` the smallest distance between two fingers'
            capsules (symmetric; inf on the diagonal).
        links: one ``(..., c_f)`` array per finger: each capsule's distance to the object.
    """

    object: F
    object_free: F
    fingers: F
    links: tuple[F, ...]

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Leading batch axes."""
        return tuple(self.object.shape[:-1])

    def minimum(self, *, free: bool = True) -> F:
        """``(...)`` the smallest distance to the object and between fingers.

        Args:
            free: take the object distance of the contact-free links (:attr:`object_free`);
                False: of every link (:attr:`object`).
        """
        obj = self.object_free if free else self.object
        ff = self.fingers.min(axis=(-2, -1)) if self.fingers.shape[-1] else np.inf
        return np.minimum(obj.min(axis=-1), ff)


# ----------------------------------------------------------------------------- closed forms


def segment_distance(a0: ArrayLike, a1: ArrayLike, b0: ArrayLike, b1: ArrayLike) -> F:
    """``(...)`` the distance between segments ``a0 a1`` and ``b0 b1`` (each ``(..., 3)``).

    The closest points ``a0 + s (a1 − a0)``, ``b0 + t (b1 − b0)`` with s, t in [0, 1]
    (Ericson, *Real-Time Collision Detection*, 5.1.9): the unconstrained minimiser clamped to
    the square, then the other parameter re-solved and clamped.  Zero-length segments (points)
    and parallel segments (s = 0, then t, then s) are handled.  Batch axes broadcast.
    """
    p1, q1, p2, q2 = (np.asarray(x, dtype=np.float64) for x in (a0, a1, b0, b1))
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a = np.einsum("...i,...i->...", d1, d1)
    e = np.einsum("...i,...i->...", d2, d2)
    b = np.einsum("...i,...i->...", d1, d2)
    c = np.einsum("...i,...i->...", d1, r)
    f = np.einsum("...i,...i->...", d2, r)
    pa, pe = a <= 0.0, e <= 0.0  # zero-length segments (exactly: spheres)
    sa, se = np.where(pa, 1.0, a), np.where(pe, 1.0, e)
    denom = a * e - b * b
    # Parallel (or degenerate) when the determinant vanishes to rounding: s = 0.
    par = denom <= 4.0 * EPS * a * e
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        s = np.where(par, 0.0, np.clip((b * f - c * e) / np.where(par, 1.0, denom), 0.0, 1.0))
        t = (b * s + f) / se
        s = np.where(t < 0.0, np.clip(-c / sa, 0.0, 1.0),
                     np.where(t > 1.0, np.clip((b - c) / sa, 0.0, 1.0), s))
        t = np.clip(t, 0.0, 1.0)
    # Points: a point segment has s = 0; against it, t minimises |p1 − b(t)|.
    s = np.where(pa, 0.0, np.where(pe, np.clip(-c / sa, 0.0, 1.0), s))
    t = np.where(pe, 0.0, np.where(pa, np.clip(f / se, 0.0, 1.0), t))
    gap = (p1 + s[..., None] * d1) - (p2 + t[..., None] * d2)
    return np.sqrt(np.einsum("...i,...i->...", gap, gap))


# ----------------------------------------------------------------------------- capsules


def _capsule_z(pose: F, half: float, r: float) -> tuple[F, F, float]:
    """The capsule on the z axis of ``pose`` from −half to +half, radius r."""
    z = pose[:3, 2] * half
    return pose[:3, 3] - z, pose[:3, 3] + z, r


def _capsule_axes(pose: F, half: F) -> tuple[F, F, float]:
    """The capsule that bounds a box of half-sizes ``half`` (3,): its longest axis."""
    k = int(np.argmax(half))
    rest = np.delete(half, k)
    axis = pose[:3, k] * half[k]
    return pose[:3, 3] - axis, pose[:3, 3] + axis, float(np.hypot(*rest))


def _capsule_ellipsoid(pose: F, semi: F) -> tuple[F, F, float]:
    """The capsule that bounds an ellipsoid: radius b (the middle semi-axis), segment ±(c − b)."""
    order = np.argsort(semi)
    b, c = float(semi[order[1]]), float(semi[order[2]])
    axis = pose[:3, order[2]] * (c - b)
    return pose[:3, 3] - axis, pose[:3, 3] + axis, b


def _capsule_points(pose: F, V: F) -> tuple[F, F, float]:
    """The capsule along the principal axis of points V (in ``pose``'s frame) containing them."""
    centre = V.mean(axis=0)
    X = V - centre
    u = np.linalg.svd(X, full_matrices=False)[2][0]
    t = X @ u
    perp = X - t[:, None] * u
    r = float(np.max(np.linalg.norm(perp, axis=1)))
    lo, hi = float(t.min()), float(t.max())
    # Shorten the segment by r at each end where that keeps every point inside.
    lo_s, hi_s = min(lo + r, 0.5 * (lo + hi)), max(hi - r, 0.5 * (lo + hi))
    a, b = centre + lo_s * u, centre + hi_s * u
    r = float(np.max(segment_distance(a, b, V, V)))
    return se3.transform_points(pose, a), se3.transform_points(pose, b), max(r, EPS)


def _urdf_capsules(fin: Any) -> list[tuple[int, F, F, float, str]]:
    out: list[tuple[int, F, F, float, str]] = []
    for ln in fin.link_names:
        k, off = fin.link_frame(ln)
        if k == 0:
            continue
        for col in fin.model.collisions(ln):
            pose = off @ col.origin
            where = f"URDF {col.kind} {col.index} of link {ln!r}"
            if col.kind == "sphere":
                cap = (pose[:3, 3], pose[:3, 3], float(col.radius))
            elif col.kind in ("capsule", "cylinder"):
                cap = _capsule_z(pose, 0.5 * float(col.length), float(col.radius))
            elif col.kind == "box":
                cap = _capsule_axes(pose, 0.5 * np.asarray(col.size, dtype=np.float64))
            else:
                continue
            out.append((k, *cap, where))
    return out


def _mjcf_capsules(fin: Any) -> list[tuple[int, F, F, float, str]]:
    out: list[tuple[int, F, F, float, str]] = []
    for bn in fin.body_names:
        k, off = fin.body_frame(bn)
        if k == 0:
            continue
        for geom in fin.collision_geoms(bn):
            pose, s = off @ geom.pose, np.asarray(geom.size, dtype=np.float64)
            where = f"MJCF {geom.kind} {geom.index} of body {bn!r}"
            if geom.kind == "sphere":
                cap = (pose[:3, 3], pose[:3, 3], float(s[0]))
            elif geom.kind in ("capsule", "cylinder"):
                cap = _capsule_z(pose, float(s[1]), float(s[0]))
            elif geom.kind == "box":
                cap = _capsule_axes(pose, s)
            elif geom.kind == "ellipsoid":
                cap = _capsule_ellipsoid(pose, s)
            elif geom.kind == "mesh" and geom.vertices is not None and len(geom.vertices) > 1:
                cap = _capsule_points(pose, np.asarray(geom.vertices, dtype=np.float64))
            else:
                continue
            out.append((k, *cap, where))
    return out


def _surface_radius(surface: Any) -> float | None:
    from dexkin.surfaces import Cylinder, Ellipsoid

    if isinstance(surface, Ellipsoid):
        return float(min(surface.a, surface.b, surface.c))
    if isinstance(surface, Cylinder):
        return float(surface.radius)
    return None


def _skeleton_capsules(grasp: Any, fin: Any, radius: float | None
                       ) -> list[tuple[int, F, F, float, str]]:
    from dexkin.surfaces import Sphere

    contacts = [c for c in grasp.contacts if c.finger == fin.name]
    out: list[tuple[int, F, F, float, str]] = []
    for c in contacts:  # a sphere contact surface is a capsule of its own
        if c.has_surface and isinstance(c.surface, Sphere):
            k, g_k_l = _link_in(fin, c.link)
            centre = se3.transform_points(g_k_l @ c.surface_pose, np.zeros(3))
            out.append((k, centre, centre, float(c.surface.radius),
                        f"contact surface (sphere r = {c.surface.radius:g})"))
    if radius is None:
        derived = [r for c in contacts if c.has_surface
                   for r in [_surface_radius(c.surface)] if r is not None]
        if not derived:
            raise ArgumentError(
                f"finger {fin.name!r} has no collision geometry and no contact surface to "
                "derive a capsule radius from (a sphere, cylinder or ellipsoid); give radius")
        radius = min(derived)
    chain = getattr(fin, "full_chain", None)
    if chain is None:  # a free fingertip: its contact surfaces only
        return out
    joints = chain.joints
    anchors = []
    anchor = np.zeros(3)
    for jt in joints:  # in the base frame at the reference configuration
        if jt.type == "revolute":
            anchor = np.asarray(jt.point, dtype=np.float64)
        anchors.append(anchor)
    tip = chain.link_frame_at_zero(None)[:3, 3]
    ends = anchors[1:] + [tip]
    for k, (a, b) in enumerate(zip(anchors, ends, strict=True), start=1):
        g0_inv = se3.inverse(chain.link_frame_at_zero(k))
        out.append((k, se3.transform_points(g0_inv, a), se3.transform_points(g0_inv, b),
                    float(radius), f"skeleton segment of link {k}"))
    return out


def _link_in(fin: Any, link: int | None) -> tuple[int, F]:
    """``(k, g_{link_k, link})``: the integer link carrying ``link`` and its frame there."""
    if link is not None:
        return int(link), np.eye(4)
    if fin.config_is_pose:
        return 1, np.eye(4)
    n = fin.num_links - 1
    chain = fin.full_chain
    return n, se3.inverse(chain.link_frame_at_zero(n)) @ chain.link_frame_at_zero(None)


def finger_capsules(grasp: Any, *, radius: float | None = None) -> tuple[FingerCapsules, ...]:
    """The capsules of every finger of a grasp, in ``grasp.fingers`` order (module doc).

    Args:
        grasp: the :class:`~dexkin.grasp.Grasp`.
        radius: None: each finger's own collision geometry where it has some, else its
            skeleton with a radius derived from its contact surface.  A length > 0: the
            skeleton of every finger with this radius (plus its sphere contact surfaces).

    Returns:
        One :class:`FingerCapsules` per finger.

    Raises:
        ArgumentError: a radius that is not > 0, or a finger without geometry and without a
            contact surface to derive the radius from.
    """
    r = None if radius is None else as_float(radius, "radius", positive=True,
                                             error=ArgumentError)
    contact_links: dict[str, set[int]] = {}
    for c in grasp.contacts:
        fin = grasp.finger(c.finger)
        contact_links.setdefault(c.finger, set()).add(_link_in(fin, c.link)[0])
    out = []
    for fin in grasp.fingers:
        caps: list[tuple[int, F, F, float, str]] = []
        if r is None and hasattr(fin, "link_names") and hasattr(fin.model, "collisions"):
            caps = _urdf_capsules(fin)
        elif r is None and hasattr(fin, "body_names") and hasattr(fin, "collision_geoms"):
            caps = _mjcf_capsules(fin)
        if not caps:
            caps = _skeleton_capsules(grasp, fin, r)
        if not caps:
            raise ArgumentError(f"finger {fin.name!r} has no capsule (no geometry, no chain "
                                "and no sphere contact surface)")
        touched = contact_links.get(fin.name, set())
        out.append(FingerCapsules(
            fin.name, np.array([c[0] for c in caps], dtype=np.intp),
            np.array([c[1] for c in caps]), np.array([c[2] for c in caps]),
            np.array([c[3] for c in caps]), np.array([c[0] in touched for c in caps]),
            tuple(c[4] for c in caps)))
    return tuple(out)


# ----------------------------------------------------------------------------- distances


def _segments(grasp: Any, caps: Sequence[FingerCapsules], configs: Sequence[F],
              batch: tuple[int, ...]) -> list[tuple[F, F]]:
    """Per finger ``(q0, q1)`` ``(..., c_f, 3)``: the capsules' segments in the palm frame."""
    out = []
    for fin, cap, cfg in zip(grasp.fingers, caps, configs, strict=True):
        q0 = np.empty(batch + (len(cap), 3))
        q1 = np.empty(batch + (len(cap), 3))
        for k in np.unique(cap.link):
            sel = np.flatnonzero(cap.link == k)
            g = np.broadcast_to(fin.forward_kinematics(cfg, int(k)), batch + (4, 4))
            q0[..., sel, :] = se3.transform_points(g[..., None, :, :], cap.p0[sel])
            q1[..., sel, :] = se3.transform_points(g[..., None, :, :], cap.p1[sel])
        out.append((q0, q1))
    return out


def _hull_points(surface: Any) -> F:
    """Points whose convex hull is the object (in the surface's frame)."""
    from dexkin.surfaces.base import TransformedSurface
    from dexkin.surfaces.mesh import MeshSurface

    if isinstance(surface, TransformedSurface):
        return _hull_points(surface.base) @ surface.R.T + surface.p
    if isinstance(surface, MeshSurface):
        return np.asarray(surface.mesh[0], dtype=np.float64)
    dom = surface.domain
    for b, per in ((dom.u_bounds, dom.u_periodic), (dom.v_bounds, dom.v_periodic)):
        if not per and not (math.isfinite(b[0]) and math.isfinite(b[1])):
            raise ArgumentError(f"clearance needs a closed object; {surface!r} is unbounded "
                                f"(chart domain {dom.describe()})")
    return np.asarray(surface.point(surface._sample_alphas(HULL_SAMPLES)), dtype=np.float64)


def _coal() -> Any:
    try:
        import coal  # type: ignore[import-untyped]
    except ImportError:
        raise MissingDependencyError(
            "distances to an object other than a sphere need coal (the collision library of "
            "Pinocchio): pip install 'dexkin[pinocchio]'") from None
    return coal


#: coal hulls of recent object surfaces, by id (with the surface, so that an id reused by a
#: new object is not mistaken for the old one); at most _HULL_CACHE_SIZE.
_HULLS: dict[int, tuple[Any, Any]] = {}
_HULL_CACHE_SIZE = 16


def _hull(surface: Any) -> Any:
    """The coal convex hull of the object surface (cached per surface object)."""
    hit = _HULLS.get(id(surface))
    if hit is not None and hit[0] is surface:
        return hit[1]
    coal = _coal()
    pts = coal.StdVec_Vec3s()
    pts.extend(list(_hull_points(surface)))
    hull = coal.Convex.convexHull(pts, False, None)
    while len(_HULLS) >= _HULL_CACHE_SIZE:
        del _HULLS[next(iter(_HULLS))]
    _HULLS[id(surface)] = (surface, hull)
    return hull


def _hull_distance(hull: Any, q0: F, q1: F, cap: FingerCapsules) -> F:
    """``(B, c)`` signed distances of one finger's capsules to a coal convex hull (at the identity).

    Segments ``q0, q1`` ``(B, c, 3)`` in the hull's frame.  A capsule is rigid: its coal shape
    (a ``Capsule`` on z, a ``Sphere`` for a point segment) is made once from its link-frame
    length and placed at each segment's midpoint with z along it.
    """
    coal = _coal()
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    req.gjk_tolerance = 1e-10
    req.epa_tolerance = 1e-10
    ident = coal.Transform3s()
    B, c = q0.shape[:2]
    lengths = np.linalg.norm(cap.p1 - cap.p0, axis=-1)
    shapes = [coal.Capsule(float(r), float(ell)) if ell > 0 else coal.Sphere(float(r))
              for r, ell in zip(cap.radius, lengths, strict=True)]
    d = q1 - q0
    norm = np.linalg.norm(d, axis=-1, keepdims=True)
    u = np.where(norm > 0, d / np.where(norm > 0, norm, 1.0), [0.0, 0.0, 1.0])
    R = _rotation_z_to(u)  # (B, c, 3, 3)
    mid = 0.5 * (q0 + q1)
    out = np.empty((B, c))
    for j in range(c):
        shape = shapes[j]
        for i in range(B):
            res.clear()
            out[i, j] = coal.distance(shape, coal.Transform3s(R[i, j], mid[i, j]), hull, ident,
                                      req, res)
    return out


def _rotation_z_to(u: F) -> F:
    """``(..., 3, 3)`` rotations taking e_z to the unit vectors ``u`` ``(..., 3)``."""
    x = np.where(np.abs(u[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    x = x - np.einsum("...i,...i->...", x, u)[..., None] * u
    x /= np.linalg.norm(x, axis=-1, keepdims=True)
    return np.stack([x, np.cross(u, x), u], axis=-1)


def _object_distances(grasp: Any, g_po: F, segs: list[tuple[F, F]],
                      caps: Sequence[FingerCapsules]) -> list[F]:
    from dexkin.surfaces import Sphere
    from dexkin.surfaces.base import TransformedSurface

    surf = grasp.object_surface
    if surf is None:
        raise ArgumentError("clearance needs the object's surface; the grasp has none")
    g_obj_surf = grasp.object_surface_pose
    g_palm_surf = g_po @ g_obj_surf
    base, p_off = surf, np.zeros(3)
    if isinstance(surf, TransformedSurface) and isinstance(surf.base, Sphere):
        base, p_off = surf.base, surf.p
    if isinstance(base, Sphere):
        centre = se3.transform_points(g_palm_surf, p_off)[..., None, :]  # (..., 1, 3)
        return [segment_distance(q0, q1, centre, centre) - cap.radius - base.radius
                for (q0, q1), cap in zip(segs, caps, strict=True)]
    hull = _hull(surf)
    g_surf_palm = se3.inverse(g_palm_surf)[..., None, :, :]
    batch = g_po.shape[:-2]
    out = []
    for (q0, q1), cap in zip(segs, caps, strict=True):
        a = se3.transform_points(g_surf_palm, q0).reshape(-1, len(cap), 3)
        b = se3.transform_points(g_surf_palm, q1).reshape(-1, len(cap), 3)
        out.append(_hull_distance(hull, a, b, cap).reshape(batch + (len(cap),)))
    return out


def clearance(grasp: Any, object_pose: ArrayLike, configs: Sequence[ArrayLike], *,
              fingers: Sequence[FingerCapsules] | None = None) -> Clearance:
    """Signed distances of the hand's capsules to the object and between fingers (module doc).

    Args:
        grasp: the :class:`~dexkin.grasp.Grasp` (its fingers and object surface).
        object_pose: ``(..., 4, 4)`` g_po.
        configs: one configuration per finger, in grasp order: ``(..., dof_f)`` joint angles
            (``(..., 4, 4)`` for a free fingertip).  Batch axes broadcast with the pose's.
        fingers: the capsules, one :class:`FingerCapsules` per finger in grasp order
            (default :func:`finger_capsules` ``(grasp)``; pass them to avoid rebuilding).

    Returns:
        The :class:`Clearance` (batch: the broadcast batch of the arguments).

    Raises:
        ShapeError: a pose or configuration of the wrong shape, or batches that do not
            broadcast; a number of configurations other than the number of fingers.
        ArgumentError: capsules that do not match the fingers, an object without a surface or
            an unbounded one.
        MissingDependencyError: a non-sphere object without coal installed.
    """
    caps = finger_capsules(grasp) if fingers is None else tuple(fingers)
    nf = len(grasp.fingers)
    if not isinstance(configs, (tuple, list)) or len(configs) != nf:
        got = len(configs) if isinstance(configs, (tuple, list)) else type(configs).__name__
        raise ShapeError(f"configs must be a tuple of {nf} configurations (one per finger); "
                         f"got {got}")
    if len(caps) != nf or any(not isinstance(c, FingerCapsules) or c.finger != f.name
                              for c, f in zip(caps, grasp.fingers, strict=False)):
        raise ArgumentError(f"fingers must be one FingerCapsules per finger of the grasp, in "
                            f"order {[f.name for f in grasp.fingers]}; got "
                            f"{[getattr(c, 'finger', type(c).__name__) for c in caps]}")
    g = se3.check_transform(object_pose, "object_pose")
    cfgs = [fin.check_config(c, f"configs[{i}]")
            for i, (fin, c) in enumerate(zip(grasp.fingers, configs, strict=True))]
    cores = [2 if fin.config_is_pose else 1 for fin in grasp.fingers]
    batch = broadcast_batch((g, 2), *zip(cfgs, cores, strict=True),
                            names=("object_pose",) + tuple(f"configs[{i}]" for i in range(nf)))
    g = np.broadcast_to(g, batch + (4, 4))
    segs = _segments(grasp, caps, cfgs, batch)
    links = _object_distances(grasp, g, segs, caps)
    obj = np.stack([d.min(axis=-1) for d in links], axis=-1)
    free = np.stack([np.where(c.contact, np.inf, d).min(axis=-1)
                     for d, c in zip(links, caps, strict=True)], axis=-1)
    ff = np.full(batch + (nf, nf), np.inf)
    for i in range(nf):
        for j in range(i + 1, nf):
            (a0, a1), (b0, b1) = segs[i], segs[j]
            d = (segment_distance(a0[..., :, None, :], a1[..., :, None, :],
                                  b0[..., None, :, :], b1[..., None, :, :])
                 - caps[i].radius[:, None] - caps[j].radius[None, :])
            ff[..., i, j] = ff[..., j, i] = d.min(axis=(-2, -1))
    for a in (obj, free, ff, *links):
        a.flags.writeable = False
    return Clearance(obj, free, ff, tuple(links))
