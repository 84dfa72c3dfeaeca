"""A dexkin grasp from the contacts of a running MuJoCo simulation (``dexkin[mujoco]``).

:func:`grasp_from_mujoco` reads one simulation step (``MjModel`` and ``MjData`` after
``mj_forward`` or ``mj_step``) and builds a :class:`~dexkin.grasp.Grasp` of point contacts and its
:class:`~dexkin.grasp.GraspState`, so that G, J_h, force closure, quality and the section 4
tests can be evaluated on any MuJoCo hand at any step.

* **Frames.** dexkin's palm frame is MuJoCo's world frame.  The fingers are the body paths
  ``palm_body → tip body`` of the model's kinematic tree (:mod:`dexkin.fingers.mjcf`), their
  base the palm body's current world pose (``xpos``, ``xmat``); θ is read from ``qpos``
  (:meth:`~dexkin.fingers.mjcf.MjcfFinger.theta_from_qpos`); the object frame is the
  object body's frame.
* **Contacts.** Every active contact of ``data.contact[:ncon]`` (``exclude == 0``) between a
  geom of the object (``object_body`` and the bodies below it without joints between) and a
  geom of a body carried by a finger's moving link becomes a
  :class:`~dexkin.grasp.PointContact` on that link: the point is MuJoCo's ``pos`` (midway
  between the surfaces), the normal MuJoCo's contact normal (``frame[0:3]``, from geom1 to
  geom2) turned to point into the object, the tangent x axis MuJoCo's first tangent
  ``frame[3:6]``; point and axes are fixed in the body as MuJoCo places it (``xpos``,
  ``xmat``) and moved into dexkin's link frame
  (:meth:`~dexkin.fingers.mjcf.MjcfFinger.body_frame`).  Other contacts of the object (with
  the palm, the floor, …) are not part of the grasp; their indices are in
  :attr:`MujocoGrasp.other_contacts`.
* **Contact models** from ``condim`` and the contact's ``friction`` (tangent1, tangent2, spin,
  roll1, roll2): condim 1 → ``frictionless``; condim 3 → ``point_with_friction`` with
  ``mu = min(tangent1, tangent2)`` (the isotropic cone inside an anisotropic one); condim 4 and
  6 → ``soft_finger`` with the same μ and the torsional coefficient ``spin`` (a length, as
  dexkin's γ).  Rolling friction (condim 6) has no dexkin counterpart and is not modelled.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dexkin.contact import ContactModel, get_contact_model
from dexkin.exceptions import ArgumentError, ChainDefinitionError
from dexkin.fingers.mjcf import MjcfFinger, load_mjcf
from dexkin.fingers.mjcf.model import MjcfModel, _mujoco
from dexkin.grasp import Friction, Grasp, GraspKinematics, GraspState, PointContact

__all__ = ["MujocoGrasp", "grasp_from_mujoco"]

F = NDArray[np.float64]

#: MuJoCo's ``condim`` → dexkin's contact model.
CONDIM_MODELS: dict[int, str] = {1: "frictionless", 3: "point_with_friction", 4: "soft_finger",
                                 6: "soft_finger"}


@dataclass(frozen=True)
class MujocoGrasp:
    """The grasp read from one MuJoCo step (:func:`grasp_from_mujoco`).

    Attributes:
        grasp: the :class:`~dexkin.grasp.Grasp` (point contacts, no object surface).
        state: its :class:`~dexkin.grasp.GraspState` at the step (palm frame = world frame).
        contact_ids: per grasp contact, the index of MuJoCo's contact in ``data.contact``.
        finger_bodies: per grasp contact, the MJCF body of the finger it touches.
        other_contacts: indices of the object's active contacts that are not on a finger's
            moving link (palm, environment), left out of the grasp.
    """

    grasp: Grasp
    state: GraspState
    contact_ids: tuple[int, ...]
    finger_bodies: tuple[str, ...]
    other_contacts: tuple[int, ...]

    def kinematics(self) -> GraspKinematics:
        """G, J_h and the other matrices at the step (:meth:`Grasp.kinematics`)."""
        return self.grasp.kinematics(self.state)


def _pose(data: Any, body: int) -> F:
    g = np.eye(4)
    g[:3, :3] = np.asarray(data.xmat[body], dtype=np.float64).reshape(3, 3)
    g[:3, 3] = data.xpos[body]
    return g


def _friction(condim: int, fr: F, where: str) -> tuple[ContactModel, Friction | None]:
    if condim not in CONDIM_MODELS:
        raise ArgumentError(f"{where}: condim {condim}; MuJoCo's contact dimensions are 1, 3, 4 "
                            "and 6")
    model = get_contact_model(CONDIM_MODELS[condim])
    if condim == 1:
        return model, None
    mu = float(min(fr[0], fr[1]))
    return model, Friction(mu, float(fr[2]) if condim >= 4 else None)


def grasp_from_mujoco(model: Any, data: Any, object_body: str,
                      finger_tips: Mapping[str, str] | Sequence[str], *,
                      palm_body: str | None = None) -> MujocoGrasp:
    """A dexkin grasp from MuJoCo's active contacts at the current step (module docstring).

    Args:
        model: the ``mujoco.MjModel`` (or a :class:`~dexkin.fingers.mjcf.MjcfModel` of it).
        data: its ``mujoco.MjData``, after ``mj_forward`` or ``mj_step`` (contacts and poses
            of the step).
        object_body: the object's body.
        finger_tips: ``{finger name: tip body}`` (or tip bodies, the fingers named after them).
        palm_body: the body the fingers branch from (default, for two or more fingers: the
            deepest common ancestor of their tip bodies; one finger needs it).

    Returns:
        the grasp, its state, and which MuJoCo contacts it holds.

    Raises:
        ChainDefinitionError: unknown bodies (the message lists them), fingers that are not
            hinge/slide paths below the palm, fingers sharing joints.
        ArgumentError: data of another model, one finger without ``palm_body``, an object that
            is a finger body or the palm, no active contact between the object and a finger, an
            unknown condim.
    """
    mujoco = _mujoco()
    mm: MjcfModel = load_mjcf(model)
    m = mm.model
    if not isinstance(data, mujoco.MjData) or int(data.qpos.shape[0]) != int(m.nq) \
            or int(data.xpos.shape[0]) != int(m.nbody):
        raise ArgumentError(f"data must be the mujoco.MjData of the model ({m.nq} qpos, "
                            f"{m.nbody} bodies); got {type(data).__name__}")
    tips = (dict(finger_tips) if isinstance(finger_tips, Mapping)
            else {str(t): str(t) for t in finger_tips})
    if not tips:
        raise ArgumentError("finger_tips must name at least one tip body")
    if palm_body is None and len(tips) < 2:
        raise ArgumentError(f"one finger ({', '.join(tips)}) needs palm_body: the body it hangs "
                            "from")
    palm = palm_body if palm_body is not None else _common_ancestor(mm, list(tips.values()))
    obj = mm.body_id(object_body, "object body")
    g_world_palm = _pose(data, mm.body_id(palm, "palm body"))
    fingers = mm.hand(palm, tips, base=g_world_palm)
    carried = _carried_bodies(mm, fingers)
    on_object = _rigid_subtree(mm, obj)
    if mm.body_id(palm) in on_object or on_object & set(carried):
        raise ArgumentError(f"object body {object_body!r} carries the palm or moves with a "
                            "finger; the object must be a body of its own")
    contacts: list[PointContact] = []
    ids: list[int] = []
    bodies: list[str] = []
    other: list[int] = []
    for i in range(int(data.ncon)):
        c = data.contact[i]
        if int(c.exclude) != 0:
            continue
        b1, b2 = (int(m.geom_bodyid[c.geom1]), int(m.geom_bodyid[c.geom2]))
        on1, on2 = b1 in on_object, b2 in on_object
        if on1 == on2:
            continue  # not the object's, or the object touching itself
        fb, sign = (b2, -1.0) if on1 else (b1, 1.0)  # the normal points from geom1 to geom2
        if fb not in carried:
            other.append(i)
            continue
        fin, k, g_link_body = carried[fb]
        where = f"MuJoCo contact {i} ({mm.body_name(fb)} on {object_body})"
        kind, friction = _friction(int(c.dim), np.asarray(c.friction, dtype=np.float64), where)
        frame = np.asarray(c.frame, dtype=np.float64).reshape(3, 3)
        g_body_world = np.linalg.inv(_pose(data, fb))
        R_link_world = g_link_body[:3, :3] @ g_body_world[:3, :3]
        point = g_link_body @ (g_body_world @ np.append(np.asarray(c.pos, dtype=np.float64), 1.0))
        contacts.append(PointContact(
            fin.name, kind, point[:3], R_link_world @ (sign * frame[0]), link=k,
            tangent=R_link_world @ frame[1], friction=friction,
            name=f"mujoco contact {i}: {mm.body_name(fb)}"))
        ids.append(i)
        bodies.append(mm.body_name(fb))
    if not contacts:
        raise ArgumentError(f"no active contact between object body {object_body!r} and the "
                            f"fingers' moving links at this step ({int(data.ncon)} contacts in "
                            f"data, {len(other)} of the object elsewhere)")
    grasp = Grasp(fingers, contacts)
    qpos = np.asarray(data.qpos, dtype=np.float64)
    state = grasp.state(_pose(data, obj), {f.name: f.theta_from_qpos(qpos) for f in fingers},
                        check_closure=False)
    return MujocoGrasp(grasp, state, tuple(ids), tuple(bodies), tuple(other))


def _common_ancestor(mm: MjcfModel, tips: list[str]) -> str:
    """The deepest body above every tip (a tip's own parent at least)."""
    chains = [mm._ancestors(mm.body_id(t, "tip body"))[1:] for t in tips]
    common = set(chains[0]).intersection(*chains[1:])
    return mm.body_name(next(b for b in chains[0] if b in common))


def _rigid_subtree(mm: MjcfModel, body: int) -> set[int]:
    """``body`` and the bodies below it with no joint in between (they move with it)."""
    out = {body}
    for b in range(body + 1, int(mm.model.nbody)):  # MuJoCo numbers parents before children
        if int(mm.model.body_parentid[b]) in out and not mm.body_joints(b):
            out.add(b)
    return out


def _carried_bodies(mm: MjcfModel, fingers: list[MjcfFinger]) -> dict[int, tuple[MjcfFinger, int,
                                                                                 F]]:
    """Every body on a finger's moving link: ``{body id: (finger, link k ≥ 1, g_link_body)}``."""
    out: dict[int, tuple[MjcfFinger, int, F]] = {}
    for b in range(1, int(mm.model.nbody)):
        for f in fingers:
            try:
                k, g = f.body_frame(mm.body_name(b))
            except ChainDefinitionError:
                continue
            if k > 0:
                out[b] = (f, k, np.array(g))
            break
    return out
