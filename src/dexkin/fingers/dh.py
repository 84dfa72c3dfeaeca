"""Denavit–Hartenberg parameters: link transforms and their conversion to screw axes.

A DH table has one row ``(d, θ_offset, a, α)`` per joint.  Joint i's variable ``q_i`` adds to
``θ_i = θ_offset + q_i`` for a revolute joint, or to ``d_i = d + q_i`` for a prismatic one.
Two conventions are supported:

* ``"standard"`` (classic, "distal" DH; Paul, Spong): frame i sits on axis i + 1 and
  ``T_{i-1,i} = Rot_z(θ_i) Trans_z(d_i) Trans_x(a_i) Rot_x(α_i)``
  ``= [[cθ, −sθ cα, sθ sα, a cθ], [sθ, cθ cα, −cθ sα, a sθ], [0, sα, cα, d], [0, 0, 0, 1]]``;
  joint i moves about (or along) the z axis of frame i − 1.
* ``"modified"`` (Craig's "proximal" DH): frame i sits on axis i, the row of joint i holds
  ``(d_i, θ_i, a_{i-1}, α_{i-1})`` and
  ``T_{i-1,i} = Rot_x(α_{i-1}) Trans_x(a_{i-1}) Rot_z(θ_i) Trans_z(d_i)``
  ``= [[cθ, −sθ, 0, a], [sθ cα, cθ cα, −sα, −d sα], [sθ sα, cθ sα, cα, d cα], [0, 0, 0, 1]]``;
  joint i moves about (or along) the z axis of frame i.

In both, frame 0 is the finger's base frame and the forward kinematics is the product
``g_0n(q) = T_01(q_1) T_12(q_2) ··· T_{n-1,n}(q_n)``.

Conversion to a product of exponentials (:func:`dh_joints`).  With ``M_i = T_{i-1,i}(0)``:
standard rows factor as ``T_{i-1,i}(q) = exp(ẑ q) M_i`` and modified rows as
``T_{i-1,i}(q) = M_i exp(ẑ q)``, ẑ the unit screw about (revolute) or along (prismatic) the z axis
through the origin.  Moving every exponential to the left gives
``g_0n(q) = exp(ξ_1 q_1) ··· exp(ξ_n q_n) M_1 ··· M_n`` with ``ξ_i = Ad_{M_1···M_{i-1}} ẑ``
(standard) or ``ξ_i = Ad_{M_1···M_i} ẑ`` (modified), i.e. the z axis of frame i − 1 (standard) or
of frame i (modified) at q = 0.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal, cast, get_args

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._validation import as_float_array, broadcast_batch, guard_numerics
from dexkin.exceptions import ChainDefinitionError, ShapeError
from dexkin.fingers.joint import Joint, JointType

__all__ = ["DH_CONVENTIONS", "DHConvention", "dh_joints", "dh_transform"]

F = NDArray[np.float64]

#: A Denavit–Hartenberg convention: standard (distal) or modified (Craig's proximal).
DHConvention = Literal["standard", "modified"]

#: The DH conventions, by name.
DH_CONVENTIONS: tuple[str, ...] = get_args(DHConvention)


def _check_convention(convention: object) -> DHConvention:
    if not isinstance(convention, str) or convention not in DH_CONVENTIONS:
        raise ChainDefinitionError(
            f"DH convention must be one of {', '.join(repr(c) for c in DH_CONVENTIONS)}; "
            f"got {convention!r}")
    return cast(DHConvention, convention)


@guard_numerics
def dh_transform(d: ArrayLike, theta: ArrayLike, a: ArrayLike, alpha: ArrayLike, *,
                 convention: DHConvention = "standard") -> F:
    """The link transform ``T_{i-1,i}`` of one DH row (see the module docstring).

    Args:
        d: ``(...)`` offset along z (along the previous z for ``"standard"``).
        theta: ``(...)`` angle about z (rad).
        a: ``(...)`` link length along x.
        alpha: ``(...)`` link twist about x (rad).
        convention: ``"standard"`` or ``"modified"``.

    Returns:
        ``(...)`` (broadcast) ``+ (4, 4)`` homogeneous transforms.

    Raises:
        ChainDefinitionError: for an unknown convention.
        ShapeError: when the arguments do not broadcast or are not finite.
    """
    conv = _check_convention(convention)
    arrs = [as_float_array(x, (), nm) for x, nm in
            zip((d, theta, a, alpha), ("d", "theta", "a", "alpha"), strict=True)]
    batch = broadcast_batch(*((x, 0) for x in arrs), names=("d", "theta", "a", "alpha"))
    dd, th, aa, al = (np.broadcast_to(x, batch) for x in arrs)
    ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(al), np.sin(al)
    T = np.zeros(batch + (4, 4))
    if conv == "standard":
        T[..., 0, :] = np.stack([ct, -st * ca, st * sa, aa * ct], axis=-1)
        T[..., 1, :] = np.stack([st, ct * ca, -ct * sa, aa * st], axis=-1)
        T[..., 2, 1], T[..., 2, 2], T[..., 2, 3] = sa, ca, dd
    else:
        T[..., 0, 0], T[..., 0, 1], T[..., 0, 3] = ct, -st, aa
        T[..., 1, :] = np.stack([st * ca, ct * ca, -sa, -dd * sa], axis=-1)
        T[..., 2, :] = np.stack([st * sa, ct * sa, ca, dd * ca], axis=-1)
    T[..., 3, 3] = 1.0
    return T


def _check_rows(rows: ArrayLike) -> F:
    r = as_float_array(rows, (4,), "DH rows")
    if r.ndim != 2:
        raise ShapeError(f"DH rows must have shape (n, 4), one row (d, θ_offset, a, α) per "
                         f"joint; got shape {r.shape}")
    return r


@guard_numerics
def dh_joints(
    rows: ArrayLike,
    *,
    convention: DHConvention = "standard",
    joint_types: Sequence[JointType] | None = None,
    limits: Sequence[tuple[float, float] | None] | None = None,
) -> tuple[tuple[Joint, ...], F]:
    """Screw-axis joints (in frame 0) and the last DH frame, from a DH table.

    Args:
        rows: ``(n, 4)`` rows ``(d, θ_offset, a, α)``.
        convention: ``"standard"`` or ``"modified"``.
        joint_types: ``n`` joint types (``"revolute"``, the default, or ``"prismatic"``).
        limits: ``n`` limits ``(low, high)`` or None, on the joint variables q.

    Returns:
        ``(joints, g_0n)``: the joints with axes in frame 0 at q = 0, and ``(4, 4)`` the pose of
        the last DH frame in frame 0 at q = 0.

    Raises:
        ChainDefinitionError: for an unknown convention or joint type, or lists whose lengths
            differ from the number of rows.
        ShapeError: when rows is not ``(n, 4)``.
    """
    conv = _check_convention(convention)
    r = _check_rows(rows)
    n = r.shape[0]
    types = _per_joint(joint_types, n, "joint_types", "revolute")
    lims = _per_joint(limits, n, "limits", None)
    M = dh_transform(r[:, 0], r[:, 1], r[:, 2], r[:, 3], convention=conv)
    g = np.eye(4)
    joints = []
    for i in range(n):
        if conv == "modified":
            g = g @ M[i]
        z, o = g[:3, 2].copy(), g[:3, 3].copy()
        if types[i] == "prismatic":
            joints.append(Joint("prismatic", z, np.zeros(3), lims[i], f"joint{i + 1}"))
        else:
            # str(): a non-string type is refused by Joint with its str in the message.
            joints.append(Joint(cast(JointType, str(types[i])), z, o, lims[i], f"joint{i + 1}"))
        if conv == "standard":
            g = g @ M[i]
    return tuple(joints), g


def _per_joint(values: object, n: int, name: str, default: object) -> list[Any]:
    if values is None:
        return [default] * n
    if isinstance(values, str) or not isinstance(values, Sequence):
        raise ChainDefinitionError(
            f"{name} must be a sequence with one entry per DH row ({n}); got {values!r}")
    if len(values) != n:
        raise ChainDefinitionError(
            f"{name} must have one entry per DH row ({n}); got {len(values)}: {list(values)!r}")
    return list(values)
