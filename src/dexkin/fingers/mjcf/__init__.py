"""Fingers and hands from MJCF files, compiled by MuJoCo (``pip install 'dexkin[mujoco]'``).

MuJoCo compiles the file (``mujoco.MjSpec.from_file``, with ``fusestatic`` off so that bodies
without joints are kept; a URDF file works too) and dexkin reads the compiled model: the body
tree (``body_parentid``, ``body_pos``, ``body_quat``), the joints of each body (``jnt_type``,
``jnt_pos``, ``jnt_axis``, ``jnt_range``, ``qpos0``), the equality constraints and fixed
tendons, and the geoms.  No XML is parsed by dexkin.

MuJoCo's kinematics (``mj_kinematics``): body b's frame is its parent's frame times the
constant ``(body_pos, body_quat)``, then each joint of b in order: a **hinge** rotates the frame
by ``q − q0`` about ``jnt_axis`` through ``jnt_pos`` (both in the body frame as moved by the
earlier joints of b), a **slide** translates it by ``q − q0`` along ``jnt_axis``; ``q0`` is
``qpos0`` (the joint's ``ref``).

dexkin's fingers are products of exponentials (docs/conventions.md §8).  Converting the path
``base_body → … → tip_body``:

* the **finger base** is the frame of the first body of the path that has joints, before its
  joints move; joint-less bodies before it are folded into
  ``base = g_palm_basebody · g_basebody_fingerbase``;
* θ holds the independent joints (their MuJoCo ``qpos`` values, path order); every moving joint
  has ``q = b + A θ`` (:mod:`dexkin.fingers.mjcf.coupling`; without couplings A = I, b = 0);
* at the reference θ = 0 (``q = b``, MuJoCo motion ``b − q0``) the walk gives each joint's
  axis ``ω = R_B axis`` and anchor ``p = g_B · jnt_pos`` in base coordinates: the screw
  ``(−ω × p, ω)`` (hinge) or ``(ω, 0)`` (slide);
* the **tip frame** is the tip body's frame (``xpos``, ``xmat``; not its inertial frame):
  ``forward_kinematics(θ)`` is ``g_palm_basebody · g_basebody_tipbody(q)``;
* **links**: integer links count moving joints (a body with two joints carries two links; the
  body frame is after its last joint).  :meth:`MjcfFinger.body_frame` gives, for a body
  rigidly attached to the chain, ``(k, g_{link_k, body})`` — its pose in the base frame at
  θ = 0.

Joints: ``hinge`` and ``slide``, with their ``range`` when ``limited`` (MuJoCo's ``limited="auto"``:
a range given); ``ball`` and ``free`` joints on the path are refused.  Couplings: active
``<equality><joint>`` (polycoef: linear part; non-zero ``c2..c4`` refused) and ``<equality>
<tendon>`` on fixed tendons; followers have no limits of their own.

**Collision geoms** (``contype`` or ``conaffinity`` non-zero) as fingertip surfaces
(:meth:`MjcfFinger.collision_surface`), with their pose in the body frame (``geom_pos``,
``geom_quat``; ``fromto`` already turned into a pose by MuJoCo, z along the segment):

| MJCF geom (``size``) | dexkin surface | pose |
|---|---|---|
| ``sphere`` (r) | ``Sphere(r)`` | the geom frame |
| ``capsule`` (r, h) | ``Sphere(r)`` of one end cap (``end="+z"`` or ``"-z"``) | geom · Tz(±h) |
| ``ellipsoid`` (a, b, c) | ``Ellipsoid(a, b, c)`` (``Sphere`` when a = b = c) | the geom frame |
| ``cylinder`` (r, h) | ``Cylinder(r, half_length=h)`` | the geom frame |
| ``box`` (hx, hy, hz) | ``Plane()`` on one face (``face="+z"`` …) | face centre, z out |
| ``mesh`` | ``MeshSurface`` of the compiled vertices (``anchor``, ``smoothing``) | the geom frame |
"""

from dexkin.fingers.mjcf.collision import GEOM_KINDS, MjcfGeom
from dexkin.fingers.mjcf.finger import MjcfFinger
from dexkin.fingers.mjcf.model import MjcfModel, finger_from_mjcf, hand_from_mjcf, load_mjcf

__all__ = [
    "GEOM_KINDS",
    "MjcfFinger",
    "MjcfGeom",
    "MjcfModel",
    "finger_from_mjcf",
    "hand_from_mjcf",
    "load_mjcf",
]
