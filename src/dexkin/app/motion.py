"""Motion inputs of a scenario: the object twist, contact rates or joint velocities, checked.

The motion inputs are the paper's (sect. 3 and 4):

* ``object_twist``: V_po = V^b_po, the object's body twist (v, ω) in the object frame (6);
* ``contact_rates``: η̇_gc of all contacts concatenated in contact order (CDOF numbers; each
  contact model's ``parameter_names`` give the order, e.g. ``pure_rolling``: α̇_o = (u̇_o, v̇_o));
* ``joint_velocities``: θ̇, all n finger inputs in finger order (a free fingertip's six entries
  are its body twist, v then ω).

Which are given fixes the task (:data:`SOLVE_MODES`, the same names as
:data:`dexkin.trajectory.MODES`; :mod:`dexkin.app.solve` lists how each is solved).
:func:`motion_input` checks the inputs against the grasp (counts, combinations, point contacts)
and raises :class:`MotionInputError`, whose messages name the input, the count received and
the count expected.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin.app._format import _opt_list
from dexkin.exceptions import MotionInputError
from dexkin.grasp import Grasp

__all__ = [
    "SOLVE_MODES",
    "MotionInput",
    "MotionInputError",
    "SolveMode",
    "contact_rate_layout",
    "joint_velocity_layout",
    "motion_input",
]

F = NDArray[np.float64]

#: The tasks, named as the simulation modes of :mod:`dexkin.trajectory`.
#: A task of :func:`motion_input` (:data:`SOLVE_MODES`).
SolveMode = Literal["object", "dextrous", "grasp_adjustment", "forward"]

#: The tasks, in the order of the table of :mod:`dexkin.app.solve`.
SOLVE_MODES: tuple[SolveMode, ...] = ("object", "dextrous", "grasp_adjustment", "forward")

#: The names of the inputs in messages (the Python argument names); the CLI passes its options.
DEFAULT_LABELS: Mapping[str, str] = {
    "object_twist": "object_twist", "contact_rates": "contact_rates",
    "joint_velocities": "joint_velocities", "weights": "weights"}

_TWIST = "vx, vy, vz, wx, wy, wz"


class MotionInput(NamedTuple):
    """Checked motion inputs (from :func:`motion_input`).

    Attributes:
        mode: one of :data:`SOLVE_MODES`.
        object_twist: ``(6,)`` or None.
        contact_rates: ``(CDOF,)`` or None.
        joint_velocities: ``(n,)`` or None.
        value: the input of :func:`dexkin.trajectory.simulate` in that mode: V_po (object),
            (V_po, η̇_gc) (dextrous), η̇_gc (grasp adjustment) or θ̇ (forward).
    """

    mode: SolveMode
    object_twist: F | None
    contact_rates: F | None
    joint_velocities: F | None
    value: F

    def as_dict(self) -> dict[str, Any]:
        """The given inputs as lists (None for those not given)."""
        return {"object_twist": _opt_list(self.object_twist),
                "contact_rates": _opt_list(self.contact_rates),
                "joint_velocities": _opt_list(self.joint_velocities)}


def _plural(k: int) -> str:
    return f"{k} number" if k == 1 else f"{k} numbers"


def contact_rate_layout(grasp: Grasp) -> str:
    """The order of η̇_gc: each contact's model and parameter names (for messages and help)."""
    parts = []
    for k, c in enumerate(grasp.contacts):
        names = ", ".join(c.model.parameter_names) or "none"
        parts.append(f"contact {k} ({c.label}) {c.model.name}: {names}")
    return "; ".join(parts)


def joint_velocity_layout(grasp: Grasp) -> str:
    """The order of θ̇: each finger's inputs (for messages and help)."""
    parts = []
    for f in grasp.fingers:
        if f.config_is_pose:  # a free fingertip: its body twist
            parts.append(f"{f.name!r} free: 6 (body twist {_TWIST})")
        else:
            parts.append(f"{f.name!r}: {f.dof} joint{'s' if f.dof != 1 else ''}")
    return "; ".join(parts)


def _point_contacts(grasp: Grasp) -> list[int]:
    return [k for k, c in enumerate(grasp.contacts) if not c.has_surface]


def _vector(x: ArrayLike, label: str, expected: int, what: str) -> F:
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise MotionInputError(f"{label}: expected {_plural(expected)} ({what}); got "
                               f"{x!r} ({exc})", label) from None
    if a.ndim != 1:
        raise MotionInputError(f"{label}: expected a flat list of {_plural(expected)} ({what}); "
                               f"got an array of shape {a.shape}", label)
    if a.shape[0] != expected:
        raise MotionInputError(f"{label}: got {_plural(a.shape[0])}, expected {expected} "
                               f"({what})", label, int(a.shape[0]), expected)
    bad = [i for i, v in enumerate(a) if not math.isfinite(float(v))]
    if bad:
        raise MotionInputError(f"{label}: every number must be finite; got {float(a[bad[0]])} at "
                               f"position {bad[0] + 1} of {expected}", label)
    return a


def motion_input(grasp: Grasp, *, object_twist: ArrayLike | None = None,
                 contact_rates: ArrayLike | None = None,
                 joint_velocities: ArrayLike | None = None,
                 labels: Mapping[str, str] | None = None) -> MotionInput:
    """Check motion inputs against a grasp and decide the mode (see the module docstring).

    Args:
        grasp: the grasp.
        object_twist: ``(6,)`` V^b_po, (v, ω) in the object frame.
        contact_rates: ``(CDOF,)`` η̇_gc of all contacts in contact order.
        joint_velocities: ``(n,)`` θ̇ in finger order.
        labels: names of the inputs in messages (default: the argument names).

    Raises:
        MotionInputError: nothing given; joint velocities together with an object twist or
            contact rates; a wrong count (the message names the input, the count received and
            the count expected, and the layout); a non-finite number; contact rates, or joint
            velocities (eq. 23 needs J_oc), for a grasp with point contacts.
    """
    lab = {**DEFAULT_LABELS, **(labels or {})}
    L_V, L_r, L_q = lab["object_twist"], lab["contact_rates"], lab["joint_velocities"]
    if object_twist is None and contact_rates is None and joint_velocities is None:
        raise MotionInputError(f"{L_V}: give an object twist ({L_V}, optionally with {L_r}), "
                               f"contact rates ({L_r}) or joint velocities ({L_q})", L_V)
    if joint_velocities is not None and (object_twist is not None or contact_rates is not None):
        other = L_V if object_twist is not None else L_r
        raise MotionInputError(
            f"{L_q}: give either {L_q} (forward kinematics) or {L_V} / {L_r} (inverse "
            f"kinematics), not both; got {L_q} and {other}", L_q)
    point = _point_contacts(grasp)
    where = ", ".join(f"{k} ({grasp.contacts[k].label})" for k in point)
    V = r = q = None
    if object_twist is not None:
        V = _vector(object_twist, L_V, 6, f"{_TWIST}: the object's body twist V_po in the "
                                          "object frame")
    if contact_rates is not None:
        if point:
            got = np.size(contact_rates)
            raise MotionInputError(
                f"{L_r}: got {_plural(got)}, expected 0: contact rates are undefined for point "
                f"contacts (contacts {where} have no surfaces, so eta and J_oc are undefined); "
                f"give {L_V} alone (eq. 12 needs only G and J_h)", L_r, got, 0)
        r = _vector(contact_rates, L_r, grasp.cdof,
                    f"CDOF = {grasp.cdof}: {contact_rate_layout(grasp)}")
    if joint_velocities is not None:
        if point:
            raise MotionInputError(
                f"{L_q}: forward kinematics (eq. 23) needs J_oc, which is undefined because "
                f"contacts {where} are point contacts without surfaces; give {L_V} instead "
                "(eq. 12 needs only G and J_h)", L_q)
        q = _vector(joint_velocities, L_q, grasp.n,
                    f"n = {grasp.n} finger inputs: {joint_velocity_layout(grasp)}")
    if q is not None:
        return MotionInput("forward", None, None, q, q)
    if V is not None and r is not None:
        return MotionInput("dextrous", V, r, None, np.concatenate([V, r]))
    if V is not None:
        return MotionInput("object", V, None, None, V)
    assert r is not None
    return MotionInput("grasp_adjustment", None, r, None, r)
