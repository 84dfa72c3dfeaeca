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


from dexkin.fingers.urdf.collision import (
    BOX_FACES,
    BoxFace,
    CapsuleEnd,
    CollisionKind,
    FingerSurface,
    UrdfCollision,
)
from dexkin.fingers.urdf.finger import UrdfFinger
from dexkin.fingers.urdf.model import (
    SHIPPED_HANDS,
    SHIPPED_MJCF_HANDS,
    UrdfModel,
    finger_from_urdf,
    hand_from_urdf,
    load_urdf,
    shipped_hand_path,
)

__all__ = [
    "BOX_FACES",
    "SHIPPED_HANDS",
    "SHIPPED_MJCF_HANDS",
    "BoxFace",
    "CapsuleEnd",
    "CollisionKind",
    "FingerSurface",
    "UrdfCollision",
    "UrdfFinger",
    "UrdfModel",
    "finger_from_urdf",
    "hand_from_urdf",
    "load_urdf",
    "shipped_hand_path",
]
