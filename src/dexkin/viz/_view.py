"""The default camera of the 3-D renderer: the first view from which every fingertip shows.

Used by :class:`dexkin.viz.render3d._Renderer` when no :class:`~dexkin.viz.render3d.Camera` is
given.  Two things are probed at each contact with a finger solid (not a plane, not a point
contact), by casting rays from the camera's eye (MuJoCo's ``mj_ray`` on the scene's own geoms,
``mju_rayGeom`` on the capsules drawn between the joints of chains without link geometry;
translucent solids — the goal ghost, planes of moving fingers — are in geom group 1, which the
rays skip, since what is behind them shows):

* **the fingertip**: the ray to a point inside it, ``p − δ z`` (p the contact point, z the
  contact normal into the object, δ = :data:`PROBE_FRACTION` × the fingertip's size, at most
  that × the object's), and to 4 points :data:`SPREAD_FRACTION` × its size beside it (as seen),
  first hit the fingertip — the finger surface of a contact, a solid of the URDF tip link / MJCF
  tip body, or a chain's last capsule — for 3 of the 5 rays;
* **the contact**: the ray to p first hits a solid (the fingertip or the object) within
  :data:`SEAM_FRACTION` × the fingertip's size of p — the seam where they meet shows.

A view scores the fingertips seen, then the contacts seen (compared in that order), summed
over up to :data:`PROBE_FRAMES` frames.  The views tried, in order: :data:`DEFAULT_VIEW`, then
azimuths :data:`AZIMUTH_STEPS` away from it at each elevation of :data:`ELEVATIONS`; the first
from which every fingertip and contact shows is taken, else the first with the best score.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["DEFAULT_VIEW", "candidate_views", "choose_view", "eye_position", "probes", "score"]

F = NDArray[np.float64]

#: (elevation, azimuth) in degrees, matplotlib's ``view_init`` convention.
DEFAULT_VIEW = (22.0, -60.0)
#: Elevations tried (degrees), and azimuth offsets from the default (degrees), in order.
ELEVATIONS = (22.0, 40.0, 5.0, 60.0, -20.0, 75.0, -45.0)
AZIMUTH_STEPS = (0.0, 30.0, -30.0, 60.0, -60.0, 90.0, -90.0, 120.0, -120.0, 150.0, -150.0,
                 180.0)
#: Depth of the probe point inside the fingertip, × the fingertip's (or the object's) size.
PROBE_FRACTION = 0.5
#: A contact shows when the first solid hit is this close to it, × the fingertip's size.
SEAM_FRACTION = 1.0
#: Rays to the fingertip: at the probe point and this far (× the fingertip's size) beside it,
#: right, left, up and down as seen; the fingertip shows when 3 of the 5 reach it.
SPREAD_FRACTION = 0.3
#: Frames probed in an animation (evenly spaced, first and last included).
PROBE_FRAMES = 5
#: Geom group of translucent solids (not probed).
TRANSLUCENT_GROUP = 1


def candidate_views() -> list[tuple[float, float]]:
    """The (elevation, azimuth) views tried, in order (module docstring)."""
    out = [DEFAULT_VIEW]
    for el in ELEVATIONS:
        for da in AZIMUTH_STEPS:
            v = (el, DEFAULT_VIEW[1] + da)
            if v not in out:
                out.append(v)
    return out


def eye_position(lookat: F, distance: float, elevation: float, azimuth: float) -> F:
    """``(3,)`` the camera's eye looking at ``lookat`` from (elevation, azimuth) in degrees."""
    el, az = math.radians(elevation), math.radians(azimuth)
    return np.asarray(lookat, dtype=np.float64) + distance * np.array(
        [math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])


def probes(scene: Any, contact_frames: F, skeleton_chains: tuple[int, ...] = ()
           ) -> tuple[F, F, F, list[set[int]], list[int]]:
    """What is probed at each contact with a finger solid (module docstring).

    Args:
        scene: the :class:`~dexkin.viz.scene3d.Scene3D`.
        contact_frames: ``(N, m, 4, 4)`` C_f of the frames.
        skeleton_chains: the fingers drawn as capsules, in the order of the capsule polylines.

    Returns:
        ``(N, q, 3)`` fingertip points, ``(N, q, 3)`` contact points, ``(q,)`` seam radii, per
        probe the geom indices of its fingertip, per probe the index of its finger's polyline
        in ``skeleton_chains`` (−1: none).
    """
    grasp = scene.grasp
    finger_of = {f.name: i for i, f in enumerate(grasp.fingers)}
    own: dict[int, set[int]] = {}
    tip_size: dict[int, float] = {}
    for j, g in enumerate(scene.geoms):
        c = g.carrier
        if c[0] == "contact":
            fi = finger_of[grasp.contacts[c[1]].finger]
            if g.follow is None:  # a finger solid, not a plane's slab
                tip_size[c[1]] = g.radius
        elif c[0] in ("urdf", "mjcf") and c[2] == getattr(
                grasp.fingers[c[1]], "tip_link" if c[0] == "urdf" else "tip_body", None):
            fi = c[1]  # the fingertip link's own solids (they hold the fingertip)
        else:
            continue
        own.setdefault(fi, set()).add(j)
    ks = sorted(tip_size)
    size = np.array([min(tip_size[k], scene.size) for k in ks])
    C = contact_frames[:, ks]
    seam = C[..., :3, 3]
    tips = seam - PROBE_FRACTION * size[:, None] * C[..., :3, 2]
    fingers = [finger_of[grasp.contacts[k].finger] for k in ks]
    chain = [skeleton_chains.index(f) if f in skeleton_chains else -1 for f in fingers]
    return tips, seam, SEAM_FRACTION * size, [own.get(f, set()) for f in fingers], chain


def _capsules(polylines: list[F], radius: float, i: int) -> list[list[tuple[F, F, F]]]:
    """Per polyline, (centre, frame as 9 numbers, size) of its capsules at frame i."""
    out = []
    for line in polylines:
        caps = []
        for a, b in zip(line[i, :-1], line[i, 1:], strict=True):
            d = b - a
            h = float(np.linalg.norm(d))
            if h < 1e-12:
                continue
            z = d / h
            x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
            x /= np.linalg.norm(x)
            R = np.stack([x, np.cross(z, x), z], axis=1)
            caps.append((0.5 * (a + b), R.ravel(), np.array([radius, 0.5 * h, 0.0])))
        out.append(caps)  # the last is the fingertip's
    return out


def _first_hit(mj: Any, model: Any, data: Any, eye: F, target: F,
               capsules: list[list[tuple[F, F, F]]]) -> tuple[float, float, int, int]:
    """Distances to the target and to the first solid hit, the geom hit, the capsule hit.

    The geom: its index, or −1; the capsule: the number of the polyline whose last capsule (the
    fingertip's) is hit, −2 another capsule, −1 none.
    """
    group = np.ones(6, dtype=np.uint8)
    group[TRANSLUCENT_GROUP] = 0
    geomid = np.full(1, -1, dtype=np.int32)
    d = target - eye
    far = float(np.linalg.norm(d))
    vec = d / far
    hit = mj.mj_ray(model, data, eye, vec, group, 1, -1, geomid)
    near, gid, line = (hit if hit >= 0 else math.inf), int(geomid[0]), -1
    kind = int(mj.mjtGeom.mjGEOM_CAPSULE)
    for n, caps in enumerate(capsules):
        for j, (c, R, size) in enumerate(caps):
            h = mj.mju_rayGeom(c, R, size, eye, vec, kind)
            if 0 <= h < near:  # a fingertip's capsule: its polyline's number, else −2
                near, gid, line = h, -1, n if j == len(caps) - 1 else -2
    return far, near, gid, line


def score(mj: Any, model: Any, data: Any, eye: F, tips: F, seam: F, radius: F,
          own: list[set[int]], chain: list[int],
          capsules: list[list[tuple[F, F, F]]]) -> tuple[int, int]:
    """(fingertips seen, contacts seen) from ``eye`` (module docstring).

    Args:
        mj: the ``mujoco`` module.
        model: the scene's MuJoCo model.
        data: its data, the geoms placed at the frame.
        eye: ``(3,)`` the camera's eye.
        tips: ``(q, 3)`` fingertip points (:func:`probes`).
        seam: ``(q, 3)`` contact points.
        radius: ``(q,)`` seam radii.
        own: per probe, the geoms of its fingertip.
        chain: per probe, its finger's polyline (−1: none).
        capsules: of the frame, per polyline.
    """
    n_tips = n_seams = 0
    for q in range(len(radius)):
        d = tips[q] - eye
        d /= np.linalg.norm(d)
        right = np.cross(d, [0.0, 0.0, 1.0] if abs(d[2]) < 0.9 else [1.0, 0.0, 0.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, d)
        hits = 0
        for off in ((0, 0), (1, 0), (-1, 0), (0, 1), (0, -1)):
            target = tips[q] + SPREAD_FRACTION * radius[q] * (off[0] * right + off[1] * up)
            far, near, gid, line = _first_hit(mj, model, data, eye, target, capsules)
            hits += int(near >= far or gid in own[q] or (line >= 0 and line == chain[q]))
        n_tips += int(hits >= 3)
        far, near, _, _ = _first_hit(mj, model, data, eye, seam[q], capsules)
        n_seams += int(near >= far - radius[q])
    return n_tips, n_seams


def choose_view(mj: Any, model: Any, data: Any, scene: Any, poses: F, contact_frames: F,
                lookat: F, distance: float, skeletons: list[F] | None = None,
                link_radius: float = 0.0) -> tuple[float, float]:
    """(elevation, azimuth) of the first view with the best score (module docstring).

    Args:
        mj: the ``mujoco`` module.
        model: the scene's static MuJoCo model (geom j is ``scene.geoms[j]``).
        data: its data (geom frames overwritten here).
        scene: the :class:`~dexkin.viz.scene3d.Scene3D`.
        poses: ``(N, G, 4, 4)`` the geoms' poses at the frames.
        contact_frames: ``(N, m, 4, 4)`` C_f.
        lookat: ``(3,)`` the point looked at.
        distance: the camera's distance from it.
        skeletons: per chain of ``scene.skeleton_chains``, its ``(N, p, 3)`` polyline.
        link_radius: the capsules' radius.
    """
    tips, seam, radius, own, chain = probes(scene, contact_frames, scene.skeleton_chains)
    if not len(radius):
        return DEFAULT_VIEW
    N = poses.shape[0]
    frames = sorted(set(np.linspace(0, N - 1, min(N, PROBE_FRAMES)).round().astype(int)))
    caps = {i: _capsules(skeletons or [], link_radius, i) for i in frames}
    full = len(frames) * len(radius)
    views = candidate_views()
    best, best_score = DEFAULT_VIEW, (-1, -1)
    for el, az in views:
        eye = eye_position(lookat, distance, el, az)
        n = np.zeros(2, dtype=np.int64)
        for i in frames:
            data.geom_xpos[:] = poses[i, :, :3, 3]
            data.geom_xmat[:] = poses[i, :, :3, :3].reshape(-1, 9)
            n += score(mj, model, data, eye, tips[i], seam[i], radius, own, chain, caps[i])
        if n[0] == n[1] == full:
            return (el, az)
        if (int(n[0]), int(n[1])) > best_score:  # fingertips first, then contacts
            best, best_score = (el, az), (int(n[0]), int(n[1]))
    return best
