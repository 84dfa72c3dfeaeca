"""Friction cones and twist arrows of the viser viewer (issue 19, item 2).

Drawn over the scene of :mod:`dexkin.viz.viewer`, in palm coordinates, sized by the scene's
size ``scale`` (:func:`dexkin.viz.geometry.scene_scale`, the length that sizes the contact
frames):

* **friction cones** (``/cones/c{k}``, a toggle): for each contact with friction data the cone
  of half-angle atan μ about the contact normal, apex at the contact, opening out of the object
  (as :mod:`dexkin.viz.render3d` draws them: the forces' lines of action on the side where they
  are visible), its rays :data:`CONE_FRACTION` × scale long.  The mesh (:func:`cone_mesh`) is
  built in the contact frame C_f and the node is posed by C_f.
* **twists** for a given object body twist V^b_po = (v, ω) (:func:`twist_arrows`): the
  minimum-norm joint velocities of eq. (12) (:func:`dexkin.analysis.solve_inverse`, object
  mode) and the motion in the palm frame (:func:`dexkin.analysis.motion_report`, as
  ``dexkin solve --object-twist``): the object's spatial twist as two arrows at the object's
  origin (``/twist/v``: the velocity of the object's origin, ``/twist/omega``: ω, in the
  palm frame) and, at each contact, the velocity of the contact point as it moves over the
  object's surface (``/twist/contacts``).  Linear velocities share one scale (the fastest
  arrow :data:`ARROW_FRACTION` × scale long); ω has its own (its arrow that long).  A twist the
  hand cannot make (eq. 12 not solvable) draws no arrows and says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin.exceptions import DexkinError
from dexkin.grasp import Grasp, GraspKinematics
from dexkin.viz.geometry import friction_cone_rays

if TYPE_CHECKING:  # pragma: no cover - typing only
    import viser

__all__ = ["ARROW_FRACTION", "CONE_FRACTION", "TwistArrows", "cone_mesh", "twist_arrows"]

F = NDArray[np.float64]

#: Friction-cone rays, × the scene size (the scene spans a few object sizes; render3d's cones
#: are 0.8 × the object's size).
CONE_FRACTION = 0.2
#: The longest velocity arrow (and the ω arrow), × the scene size.
ARROW_FRACTION = 0.3
#: Shaft radius of the arrows, × the scene size (heads: 2 × wider, 4 × as long).
ARROW_RADIUS = 0.008
#: Sides of a cone mesh.
CONE_SIDES = 24
#: Colours, 0-255: cones (translucent), linear velocities, ω.
CONE_RGB = (242, 191, 26)
CONE_OPACITY = 0.35
VELOCITY_RGB = (18, 18, 18)
OMEGA_RGB = (180, 40, 160)


def cone_mesh(mu: float, height: float, sides: int = CONE_SIDES) -> tuple[F, NDArray[np.uint32]]:
    """A friction cone in its contact frame: vertices ``(sides + 1, 3)``, faces ``(sides, 3)``.

    Apex at the origin; the rays ``d_a = −e_z + μ (cos a e_x + sin a e_y)``, ``a = 2π j / sides``,
    normalised and ``height`` long (the cone of half-angle atan μ about −z, the side out of the
    object when z points into it).  An open fan of triangles (apex, j, j + 1).

    Raises:
        ArgumentError: μ < 0, height ≤ 0 or sides < 3.
    """
    from dexkin.exceptions import ArgumentError

    if not (math.isfinite(mu) and mu >= 0 and math.isfinite(height) and height > 0
            and sides >= 3):
        raise ArgumentError(f"cone_mesh needs mu >= 0, height > 0, sides >= 3; got mu={mu!r}, "
                            f"height={height!r}, sides={sides!r}")
    ring = height * friction_cone_rays(mu, sides)
    V = np.concatenate([np.zeros((1, 3)), ring])
    j = np.arange(sides, dtype=np.uint32)
    Fi = np.stack([np.zeros(sides, dtype=np.uint32), 1 + j, 1 + (j + 1) % sides], axis=-1)
    return V, Fi


@dataclass(frozen=True)
class TwistArrows:
    """The arrows of one object twist at one state (module docstring), palm coordinates.

    Attributes:
        feasible: eq. (12) is solvable for the twist (else the arrows are not drawn).
        note: why there are no arrows ("" when feasible).
        object_origin: ``(3,)`` where the twist arrows start (the object's origin).
        object_twist_palm: ``(6,)`` (v, ω) in the palm frame (v: of the palm's origin).
        origin_velocity: ``(3,)`` the velocity of the object's origin, v + ω × p_o.
        contact_points: ``(m, 3)``.
        contact_point_velocity: ``(m, 3)`` of :func:`dexkin.analysis.motion_report`.
        theta_dot: ``(n,)`` the minimum-norm joint velocities.
    """

    feasible: bool
    note: str
    object_origin: F
    object_twist_palm: F
    origin_velocity: F
    contact_points: F
    contact_point_velocity: F
    theta_dot: F

    def segments(self, scale: float) -> tuple[F, F]:
        """``(1 + m, 2, 3)`` linear-velocity arrows and ``(1, 2, 3)`` the ω arrow (module doc).

        Zero velocities give zero-length arrows.
        """
        lin = np.concatenate([self.origin_velocity[None], self.contact_point_velocity])
        start = np.concatenate([self.object_origin[None], self.contact_points])
        vmax = float(np.max(np.linalg.norm(lin, axis=-1), initial=0.0))
        k = ARROW_FRACTION * scale / vmax if vmax > 0 else 0.0
        w = self.object_twist_palm[3:]
        wn = float(np.linalg.norm(w))
        kw = ARROW_FRACTION * scale / wn if wn > 0 else 0.0
        return (np.stack([start, start + k * lin], axis=1),
                np.stack([self.object_origin, self.object_origin + kw * w])[None])

    def as_markdown(self) -> str:
        """The panel's lines."""
        if not self.feasible:
            return f"- twist: **not drawn**: {self.note}"
        v, w = self.object_twist_palm[:3], self.object_twist_palm[3:]
        speeds = ", ".join(f"{s:.3g}" for s in np.linalg.norm(self.contact_point_velocity,
                                                               axis=-1))
        return "\n".join([
            f"- twist (palm frame): v = {np.array2string(v, precision=3)}, ω = "
            f"{np.array2string(w, precision=3)}",
            f"- contact speeds: {speeds}; ‖θ̇‖ = {float(np.linalg.norm(self.theta_dot)):.3g}"])


def twist_arrows(grasp: Grasp, kin: GraspKinematics, object_twist: ArrayLike,
                 rank_tol: float | None = None) -> TwistArrows:
    """The arrows of the body twist ``object_twist (6,)`` (v, ω) at ``kin``'s state.

    Raises:
        ArgumentError: the twist is not 6 finite numbers.
    """
    from dexkin._validation import as_float_array
    from dexkin.analysis import motion_report, solve_inverse

    V = np.asarray(as_float_array(object_twist, (6,), "object_twist", batch=False),
                   dtype=np.float64)
    p_o = np.asarray(kin.state.object_pose, dtype=np.float64)[:3, 3]
    pts = np.asarray(kin.contact_points, dtype=np.float64)
    z3, zm = np.zeros(3), np.zeros_like(pts)
    try:
        sol = solve_inverse(kin, V, tol=rank_tol, bases=False)
        feasible = bool(sol.feasible)
        mo = motion_report(kin, sol.theta_dot, sol.V_tilde)
    except DexkinError as exc:
        return TwistArrows(False, f"{type(exc).__name__}: {exc}", p_o, np.zeros(6), z3, pts,
                           zm, np.zeros(grasp.n))
    if not feasible:
        return TwistArrows(False, f"the hand cannot make this object twist (eq. 12: residual "
                           f"{float(sol.residual):.3g} > {float(sol.threshold):.3g})", p_o,
                           np.zeros(6), z3, pts, zm, np.zeros(grasp.n))
    Vp = np.asarray(mo.object_twist_palm, dtype=np.float64)
    return TwistArrows(True, "", p_o, Vp, Vp[:3] + np.cross(Vp[3:], p_o), pts,
                       np.asarray(mo.contact_point_velocity, dtype=np.float64),
                       np.asarray(mo.theta_dot, dtype=np.float64))


def add_cones(server: viser.ViserServer, grasp: Grasp, scale: float,
              visible: bool) -> list[tuple[int, Any]]:
    """Add the friction-cone nodes (posed later by C_f); ``(contact, handle)`` of each."""
    out = []
    for k, c in enumerate(grasp.contacts):
        if c.friction is None:
            continue
        V, Fi = cone_mesh(float(c.friction.mu), CONE_FRACTION * scale)
        h = server.scene.add_mesh_simple(f"/cones/c{k}", V.astype(np.float32), Fi,
                                         color=CONE_RGB, opacity=CONE_OPACITY, side="double",
                                         visible=visible)
        out.append((k, h))
    return out


def draw_twist(server: viser.ViserServer, arrows: TwistArrows, scale: float,
               visible: bool) -> None:
    """(Re)draw ``/twist/v``, ``/twist/omega`` and ``/twist/contacts`` (hidden when infeasible)."""
    lin, ang = arrows.segments(scale)
    show = visible and arrows.feasible
    sc = server.scene
    r = ARROW_RADIUS * scale
    for name, pts, rgb in (("/twist/contacts", lin[1:], VELOCITY_RGB),
                           ("/twist/v", lin[:1], VELOCITY_RGB), ("/twist/omega", ang, OMEGA_RGB)):
        sc.add_arrows(name, pts, rgb, shaft_radius=r, head_radius=2 * r, head_length=4 * r,
                      visible=show)
