"""What the pictures draw, computed with NumPy only: meshes, skeletons, frames, scene sizes.

Nothing here imports matplotlib; the functions are public so that the same geometry can be fed
to another renderer.

* :func:`chart_window` and :func:`surface_mesh` sample a surface on its chart domain: periodic
  coordinates over one full period, bounded ones over their bounds (inset from singular curves
  such as a sphere's poles), unbounded ones (a plane, an infinite cylinder's axis) over a window
  around given points.  The mesh is one batched :meth:`Surface.point` call.  A
  :class:`~dexkin.surfaces.mesh.MeshSurface` is drawn as its triangle mesh instead
  (:func:`triangle_quads`), not a chart grid: a chart covers only part of it; a large mesh is
  first decimated by vertex clustering (:func:`decimate_mesh`).
* :func:`chain_skeleton` gives the polyline base → joints → tip of a serial chain.
* :func:`contact_frames` gives the contact frames C_f along a trajectory, :func:`material_velocity`
  the velocity of a body's material point at each contact.
* :func:`scene_scale` is the length that sizes frame arrows and windows.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._validation import as_float_array, cross
from dexkin.exceptions import ArgumentError, DexkinError, ShapeError
from dexkin.fingers import SerialChain
from dexkin.grasp import Grasp, SurfaceContact
from dexkin.lie import se3
from dexkin.surfaces.base import Surface
from dexkin.trajectory import Trajectory

__all__ = [
    "BOUNDED_SAMPLES",
    "PERIODIC_SAMPLES",
    "MaterialBody",
    "Window",
    "capsule_mesh",
    "chain_skeleton",
    "chart_window",
    "contact_frames",
    "decimate_mesh",
    "frames_from_normals",
    "friction_cone_rays",
    "material_velocity",
    "mesh_quads",
    "quad_normals",
    "scene_scale",
    "surface_mesh",
    "transform",
    "triangle_quads",
]

F = NDArray[np.float64]

#: Whose material point :func:`material_velocity` follows: the object's, or that of the body
#: carrying the contact (link, fingertip).
MaterialBody = Literal["object", "finger"]

#: A box in chart coordinates: ``((u_low, u_high), (v_low, v_high))``.
Window = tuple[tuple[float, float], tuple[float, float]]

#: Samples along a bounded or windowed chart coordinate.
BOUNDED_SAMPLES = 21
#: Samples over a full period of a periodic chart coordinate (the first and last coincide).
PERIODIC_SAMPLES = 41

#: Singular bounds (poles) are kept this many chart margins away, as ``ChartDomain.clamp`` does.
_SINGULAR_INSET = 10.0


def chart_window(surface: Surface, points: ArrayLike | None = None, *,
                 pad: float | None = None) -> Window:
    """The box of chart coordinates that a picture of ``surface`` samples.

    * a periodic coordinate: one full period;
    * a bounded coordinate: its bounds, kept 10 chart margins away from singular ones (poles);
    * an unbounded coordinate: from the smallest to the largest chart coordinate of ``points``,
      widened by ``pad`` on both sides (and clipped to a finite bound, if there is one).

    Args:
        surface: the surface.
        points: ``(..., 3)`` points in the surface's frame (e.g. contact points) around which
            unbounded coordinates are sampled; projected onto the surface.  None: the origin of
            the chart.
        pad: a length; converted to chart units with ``‖c_u‖``, ``‖c_v‖`` at the centre of the
            points.  Default: twice the surface's length scale.

    Returns:
        ``((u_low, u_high), (v_low, v_high))``.
    """
    dom = surface.domain
    pad_len = 2.0 * surface.length_scale if pad is None else float(pad)
    if not (math.isfinite(pad_len) and pad_len > 0):
        raise ArgumentError(f"pad must be a positive length; got {pad!r}")
    bounded = [(dom.u_bounds, dom.u_periodic), (dom.v_bounds, dom.v_periodic)]
    need_window = any(not per and not (math.isfinite(b[0]) and math.isfinite(b[1]))
                      for b, per in bounded)
    lo = np.zeros(2)
    hi = np.zeros(2)
    step = np.ones(2)
    if need_window:
        if points is not None:
            P = as_float_array(points, (3,), "points").reshape(-1, 3)
            try:
                alpha = surface.project(P, strict=False)
            except DexkinError:
                alpha = np.zeros((len(P), 2))
            lo, hi = alpha.min(axis=0), alpha.max(axis=0)
        centre = dom.clamp(0.5 * (lo + hi))
        d = surface.derivatives(centre)
        norms = np.array([np.linalg.norm(d.c_u), np.linalg.norm(d.c_v)])
        step = pad_len / np.maximum(norms, 1e-12 * surface.length_scale)
    out: list[tuple[float, float]] = []
    for k, (b, per) in enumerate(bounded):
        if per:
            out.append((float(b[0]), float(b[1])))
            continue
        inset = _SINGULAR_INSET * dom.margin if dom.singular else 0.0
        low = b[0] + inset if math.isfinite(b[0]) else -math.inf
        high = b[1] - inset if math.isfinite(b[1]) else math.inf
        if math.isinf(low) or math.isinf(high):
            low = max(low, float(lo[k] - step[k]))
            high = min(high, float(hi[k] + step[k]))
        out.append((float(low), float(high)))
    return out[0], out[1]


def surface_mesh(surface: Surface, window: Window | None = None, *,
                 samples: tuple[int, int] | None = None) -> F:
    """Points of a surface on a grid of chart coordinates, in the surface's frame.

    Args:
        surface: the surface.
        window: the chart box (default :func:`chart_window` without points).
        samples: grid size ``(n_u, n_v)``; default :data:`PERIODIC_SAMPLES` along periodic
            coordinates and :data:`BOUNDED_SAMPLES` along the others.

    Returns:
        ``(n_u, n_v, 3)`` points ``c(u_i, v_j)``.

    Raises:
        ArgumentError: a window that is empty or infinite, or fewer than 2 samples.
    """
    win = chart_window(surface) if window is None else window
    dom = surface.domain
    if samples is None:
        samples = (PERIODIC_SAMPLES if dom.u_periodic else BOUNDED_SAMPLES,
                   PERIODIC_SAMPLES if dom.v_periodic else BOUNDED_SAMPLES)
    axes = []
    for name, (low, high), n in zip("uv", win, samples, strict=True):
        if not (math.isfinite(low) and math.isfinite(high) and high > low):
            raise ArgumentError(f"the {name} range of a surface mesh must be a finite interval "
                                f"low < high; got ({low}, {high}) for {surface!r}")
        if int(n) < 2:
            raise ArgumentError(f"a surface mesh needs at least 2 samples along {name}; got {n}")
        axes.append(np.linspace(low, high, int(n)))
    alpha = np.stack(np.meshgrid(axes[0], axes[1], indexing="ij"), axis=-1)
    return surface.point(alpha)


def mesh_quads(mesh: F) -> F:
    """The quadrilaterals ``((n_u − 1)(n_v − 1), 4, 3)`` of a grid of points ``(n_u, n_v, 3)``."""
    q = np.stack([mesh[:-1, :-1], mesh[1:, :-1], mesh[1:, 1:], mesh[:-1, 1:]], axis=-2)
    return q.reshape(-1, 4, 3)


def triangle_quads(vertices: ArrayLike, faces: ArrayLike) -> F:
    """Triangles ``(F, 4, 3)`` as quadrilaterals with the last corner repeated.

    So that a triangle mesh ``vertices (V, 3)``, ``faces (F, 3)`` draws in the same polygon
    collection as grid quads; :func:`quad_normals` gives their normals ``(b − a) × (c − a)``.
    """
    V = as_float_array(vertices, (3,), "vertices")
    Fi = np.asarray(faces)
    if V.ndim != 2:
        raise ShapeError(f"vertices must be a (V, 3) array; got shape {V.shape}")
    if Fi.ndim != 2 or Fi.shape[1] != 3 or not np.issubdtype(Fi.dtype, np.integer):
        raise ShapeError(f"faces must be an (F, 3) integer array; got {Fi.dtype} {Fi.shape}")
    if Fi.size and (Fi.min() < 0 or Fi.max() >= len(V)):
        raise ArgumentError(f"faces index vertices 0..{len(V) - 1}; got "
                            f"{int(Fi.min())}..{int(Fi.max())}")
    return V[Fi[:, [0, 1, 2, 2]]]


#: Each pass of :func:`decimate_mesh` that still leaves too many faces widens its cells so.
_DECIMATE_GROWTH = 1.25
#: A face the merge turns by more than this (radians) from its original is dropped.
_DECIMATE_TURN = math.radians(75.0)


def decimate_mesh(vertices: ArrayLike, faces: ArrayLike,
                  max_faces: int) -> tuple[F, NDArray[np.intp]]:
    """A triangle mesh of at most ``max_faces`` faces that looks like ``(vertices, faces)``.

    Vertex clustering (Rossignac and Borrel 1993): the vertices in each cube of a grid merge
    into their mean; faces whose corners merge, or whose normal the merge turns by more than
    75° (slivers folded over or standing across their neighbours), are dropped, duplicates kept
    once.  The cube's side starts at ``sqrt(2 A / max_faces)`` (A the mesh's area: a surface cut
    into cells of side s has about 2 A / s² triangles) and grows by 25 % until the faces fit.
    Faces keep their orientation; the result is for drawing (it may have small holes, or be
    non-manifold where the mesh is thinner than a cell).  A mesh of at most ``max_faces`` faces
    is returned as it is.

    Args:
        vertices: ``(V, 3)`` positions.
        faces: ``(F, 3)`` vertex indices.
        max_faces: the cap (≥ 1).

    Returns:
        ``(vertices (V', 3), faces (F', 3))`` with ``F' ≤ max_faces``.

    Raises:
        ShapeError, ArgumentError: as :func:`triangle_quads`; a cap below 1.
    """
    quads = triangle_quads(vertices, faces)  # checks the arrays
    V = np.asarray(vertices, dtype=np.float64)
    Fi = np.asarray(faces).astype(np.intp)
    if isinstance(max_faces, bool) or not isinstance(max_faces, (int, np.integer)) \
            or max_faces < 1:
        raise ArgumentError(f"max_faces must be an integer ≥ 1; got {max_faces!r}")
    if len(Fi) <= max_faces:
        return V, Fi
    normals = np.cross(quads[:, 1] - quads[:, 0], quads[:, 2] - quads[:, 0])  # 2 × area
    area = 0.5 * float(np.linalg.norm(normals, axis=-1).sum())
    lo = V.min(axis=0)
    cell = math.sqrt(2.0 * area / max_faces) if area > 0 else float(np.ptp(V, axis=0).max())
    while True:
        key = np.floor((V - lo) / cell).astype(np.int64)
        _, inv = np.unique(key, axis=0, return_inverse=True)
        inv = inv.reshape(-1)
        n = int(inv.max()) + 1
        count = np.bincount(inv, minlength=n).astype(np.float64)
        W: F = np.stack([np.bincount(inv, V[:, k], minlength=n) for k in range(3)],
                        axis=1) / count[:, None]
        G = inv[Fi]
        a, b, c = (W[G[:, k]] for k in range(3))
        # dropped: faces whose corners merged, and faces folded over or stood up by the merge
        # (their normal turned more than _DECIMATE_TURN from the original face's: a sliver
        # lying on or across its neighbours)
        n_new = np.cross(b - a, c - a)
        keep = np.einsum("fi,fi->f", n_new, normals) > math.cos(_DECIMATE_TURN) * (
            np.linalg.norm(n_new, axis=-1) * np.linalg.norm(normals, axis=-1))
        G = G[keep & (G[:, 0] != G[:, 1]) & (G[:, 1] != G[:, 2]) & (G[:, 0] != G[:, 2])]
        _, first = np.unique(np.sort(G, axis=1), axis=0, return_index=True)
        G = G[np.sort(first)]
        if len(G) <= max_faces:
            used = np.unique(G)
            remap = np.full(n, -1, dtype=np.intp)
            remap[used] = np.arange(len(used))
            return W[used], remap[G]
        cell *= _DECIMATE_GROWTH


def quad_normals(quads: F) -> F:
    """Unit normals ``(..., 3)`` of quadrilaterals ``(..., 4, 3)`` (cross product of diagonals).

    Degenerate faces (at a pole) get a zero normal.
    """
    n = cross(quads[..., 2, :] - quads[..., 0, :], quads[..., 3, :] - quads[..., 1, :])
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    return np.where(norm > 0, n / np.where(norm > 0, norm, 1.0), 0.0)


def transform(g: ArrayLike, points: ArrayLike) -> F:
    """``R p + t`` for poses ``(..., 4, 4)`` and points ``(..., 3)`` (broadcast, no checks)."""
    G = np.asarray(g, dtype=np.float64)
    P = np.asarray(points, dtype=np.float64)
    return np.einsum("...ij,...j->...i", G[..., :3, :3], P) + G[..., :3, 3]


def chain_skeleton(chain: SerialChain, theta: ArrayLike) -> F:
    """The polyline base → joints → tip of a serial chain, in palm coordinates.

    Point 0 is the base origin, the last point the tip frame's origin.  Joint j contributes two
    points: its anchor on link j−1 and the same anchor carried by link j.  The anchor of a
    revolute joint is its point ``q`` (on the axis, so both points coincide); a prismatic joint's
    anchor is the previous anchor, so that its two points span the slider's extension.

    Args:
        chain: the chain.
        theta: ``(..., n)`` joint angles.

    Returns:
        ``(..., 2n + 2, 3)`` points.
    """
    th = np.asarray(theta, dtype=np.float64)
    n = chain.dof
    if th.shape[-1:] != (n,):
        raise ShapeError(f"theta of finger {chain.name!r} must have shape (..., {n}); got "
                         f"shape {th.shape}")
    batch = th.shape[:-1]
    links = np.stack([np.broadcast_to(chain.forward_kinematics(th, k), batch + (4, 4))
                      for k in range(n + 1)], axis=-3)  # (..., n+1, 4, 4)
    pts = [transform(links[..., 0, :, :], np.zeros(3))]
    anchor = np.zeros(3)
    for j, joint in enumerate(chain.joints, start=1):
        if joint.type == "revolute":
            anchor = np.asarray(joint.point, dtype=np.float64)
        pts.append(transform(links[..., j - 1, :, :], anchor))
        pts.append(transform(links[..., j, :, :], anchor))
    pts.append(chain.forward_kinematics(th, None)[..., :3, 3])
    return np.stack([np.broadcast_to(p, batch + (3,)) for p in pts], axis=-2)


def capsule_mesh(points: ArrayLike, radius: float, *, around: int = 10) -> F:
    """Faces of capsules along a polyline: a tube per segment and a ball at every vertex.

    Args:
        points: ``(p, 3)`` polyline vertices (repeated vertices are fine).
        radius: capsule radius.
        around: faces around a tube.

    Returns:
        ``(f, 4, 3)`` quadrilaterals (tubes split along their length into pieces about four
        radii long, so that depth sorting treats them like the surfaces around them).
    """
    P = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    r = float(radius)
    phi = np.linspace(0.0, 2 * math.pi, around + 1)
    out = []
    for a, b in itertools.pairwise(P):
        d = b - a
        length = float(np.linalg.norm(d))
        if length <= 1e-9 * r:
            continue
        axis = d / length
        e = np.eye(3)[int(np.argmin(np.abs(axis)))]
        e1 = np.cross(axis, e)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(axis, e1)
        ring = r * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)  # (around+1, 3)
        n_along = int(min(8, max(1, math.ceil(length / (4 * r)))))
        s = np.linspace(0.0, 1.0, n_along + 1)
        grid = a + s[:, None, None] * d + ring[None, :, :]  # (n_along+1, around+1, 3)
        out.append(mesh_quads(grid))
    keep: list[F] = []
    for p in P:
        if all(np.linalg.norm(p - q) > 1e-9 * r for q in keep):
            keep.append(p)
    if keep:
        u = np.linspace(-math.pi / 2, math.pi / 2, around // 2 + 1)
        ball = np.stack([np.cos(u)[:, None] * np.cos(phi)[None, :],
                         np.cos(u)[:, None] * np.sin(phi)[None, :],
                         np.broadcast_to(np.sin(u)[:, None], (len(u), len(phi)))], axis=-1)
        unit = mesh_quads(ball)
        out.append((np.asarray(keep)[:, None, None, :] + r * unit[None]).reshape(-1, 4, 3))
    return np.concatenate(out) if out else np.zeros((0, 4, 3))


def friction_cone_rays(mu: float, sides: int) -> F:
    """``(sides, 3)`` unit rays of a friction cone in its contact frame.

    ``d_a ∝ −e_z + μ (cos a e_x + sin a e_y)``, ``a = 2π j / sides``: the cone of half-angle
    atan μ about −z, the side out of the object when z points into it (conventions §9), where
    the lines of action of the contact forces are drawn.
    """
    a = 2 * np.pi * np.arange(sides) / sides
    d = np.stack([mu * np.cos(a), mu * np.sin(a), -np.ones(sides)], axis=-1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def frames_from_normals(points: ArrayLike, normals: ArrayLike) -> F:
    """Frames ``(..., 4, 4)`` at ``points`` with z along ``normals`` (batched).

    x is the unit vector of ``e × z`` with e the basis axis least aligned with z, and y = z × x
    (the rule of :func:`dexkin.grasp.frame_from_normal`).
    """
    p = as_float_array(points, (3,), "points")
    z = as_float_array(normals, (3,), "normals")
    z = z / np.linalg.norm(z, axis=-1, keepdims=True)
    e = np.eye(3)[np.argmin(np.abs(z), axis=-1)]
    x = cross(e, z)
    x /= np.linalg.norm(x, axis=-1, keepdims=True)
    y = cross(z, x)
    batch = np.broadcast_shapes(p.shape[:-1], z.shape[:-1])
    g = np.zeros(batch + (4, 4))
    g[..., :3, 0], g[..., :3, 1], g[..., :3, 2] = x, y, z
    g[..., :3, 3] = p
    g[..., 3, 3] = 1.0
    return g


def contact_frames(traj: Trajectory, grasp: Grasp | None = None) -> F:
    """The contact frames C_f (z into the object) along a trajectory, ``(N, k, 4, 4)`` in the palm.

    With the grasp, a surface contact's frame is the finger surface's Gauss frame at α_f (exact
    while the contact is on its original finger chart, ``traj.chart[..., 1] == 0``; after a chart
    switch the Gauss frame of the original chart at the contact point is used) and a point
    contact's frame is its fixed frame on the link.  Without the grasp the frame is built from
    the contact normal (:func:`frames_from_normals`): z is exact, x and y are a choice.

    Args:
        traj: a :class:`~dexkin.trajectory.Trajectory`.
        grasp: its :class:`~dexkin.grasp.Grasp`, or None.
    """
    out = frames_from_normals(traj.contact_point, -traj.contact_normal)
    if grasp is None:
        return out
    for k, c in enumerate(grasp.contacts):
        g_pl = traj.tip_pose[:, k]
        if not isinstance(c, SurfaceContact):
            out[:, k] = g_pl @ c.frame_in_link()
            continue
        alpha = traj.eta[:, k, 2:4].copy()
        switched = traj.chart[:, k, 1] != 0
        if np.any(switched):
            p_s = transform(se3.inverse(g_pl[switched] @ c.surface_pose),
                            traj.contact_point[switched, k])
            alpha[switched] = c.surface.project(p_s, strict=False)
        alpha = c.surface.domain.clamp(alpha)
        out[:, k] = g_pl @ c.surface_pose @ c.surface.contact_frame_pose(alpha)
    return out


def material_velocity(traj: Trajectory, body: MaterialBody = "object") -> F:
    """Velocity ``(N, k, 3)`` (palm axes) of a body's material point at each contact point.

    ``body="object"``: the object's point (from ``object_pose``); ``body="finger"``: the point
    of the body carrying the contact (from ``tip_pose``).  Under rolling without slip the two
    agree.  Computed by central differences in time (one-sided at the ends); zero for a
    trajectory of one sample.

    Raises:
        ArgumentError: for another ``body``.
    """
    if body not in ("object", "finger"):
        raise ArgumentError(f"body must be 'object' or 'finger'; got {body!r}")
    N, k = traj.contact_point.shape[:2]
    if N < 2:
        return np.zeros((N, k, 3))
    poses = (np.broadcast_to(traj.object_pose[:, None], (N, k, 4, 4)) if body == "object"
             else traj.tip_pose)
    g_dot = np.gradient(poses, traj.t, axis=0)
    xi = g_dot @ se3.inverse(poses)  # spatial velocity matrices (N, k, 4, 4)
    return transform(xi, traj.contact_point)


def scene_scale(points: ArrayLike, lengths: Sequence[float] = ()) -> float:
    """The size of a scene: the diagonal of the points' bounding box, at least the lengths.

    Args:
        points: ``(..., 3)`` key points (object origin, contact points, link origins).
        lengths: other lengths that the scene must accommodate (e.g. 2 × radii of bounded
            surfaces).

    Returns:
        A positive length (1 when everything is empty or zero).
    """
    P = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    P = P[np.all(np.isfinite(P), axis=-1)]
    diag = float(np.linalg.norm(P.max(axis=0) - P.min(axis=0))) if len(P) else 0.0
    s = max([diag, *[float(x) for x in lengths if math.isfinite(x)]])
    return s if s > 0 else 1.0
