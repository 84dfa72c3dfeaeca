"""One-degree-of-freedom joints and their screw axes (twists ordered (v, ω)).

A :class:`Joint` is given in the frame in which its axis and point are expressed (for a
:class:`~dexkin.fingers.SerialChain`, the finger's base frame with every joint at zero).  Its
unit screw is

* revolute about the unit axis ω through the point q: ``ξ = (−ω × q, ω)``;
* prismatic along the unit axis a: ``ξ = (a, 0)``;

so that ``exp(ξ^ θ)`` is a rotation by θ rad about the line, or a translation by θ length units
along a.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, get_args

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._validation import as_float_array, guard_numerics, short_repr
from dexkin.exceptions import ChainDefinitionError, ShapeError

__all__ = ["JOINT_TYPES", "Joint", "JointType"]

F = NDArray[np.float64]

#: A joint type.
JointType = Literal["revolute", "prismatic"]

#: The joint types, by name.
JOINT_TYPES: tuple[str, ...] = get_args(JointType)


def _vector3(x: ArrayLike, name: str) -> F:
    return as_float_array(x, (3,), name, batch=False)


@dataclass(frozen=True, eq=False)
class Joint:
    """A revolute or prismatic joint.

    Attributes:
        type: ``"revolute"`` or ``"prismatic"``.
        axis: ``(3,)`` unit direction of the joint axis (normalised at construction).
        point: ``(3,)`` a point on a revolute joint's axis (ignored for prismatic joints).
        limits: ``(low, high)`` with low < high (rad or length units; ±inf allowed), or None
            for an unlimited joint.
        name: an optional label.

    Raises:
        ChainDefinitionError: for an unknown type, a zero axis, or limits with low ≥ high.
        ShapeError: when axis or point is not a finite ``(3,)`` vector.
    """

    type: JointType
    axis: F
    point: F = field(default_factory=lambda: np.zeros(3))
    limits: tuple[float, float] | None = None
    name: str | None = None

    @guard_numerics
    def __post_init__(self) -> None:
        if not isinstance(self.type, str) or self.type not in JOINT_TYPES:
            raise ChainDefinitionError(
                f"joint type must be one of {', '.join(repr(t) for t in JOINT_TYPES)}; "
                f"got {self.type!r}")
        axis = _vector3(self.axis, "joint axis")
        # A zero (or denormal) axis has no direction; any finite non-zero length is rescaled
        # (by its largest entry first, so that lengths near the overflow limit are fine).
        big = float(np.max(np.abs(axis)))
        if not big > 1e-300:
            raise ChainDefinitionError(
                f"joint axis must be a non-zero vector; got {axis.tolist()}")
        axis = axis / big
        axis = axis / np.linalg.norm(axis)
        point = _vector3(self.point, "joint point").copy()
        for arr in (axis, point):
            arr.flags.writeable = False
        object.__setattr__(self, "axis", axis)
        object.__setattr__(self, "point", point)
        if self.limits is not None:
            object.__setattr__(self, "limits", _check_limits(self.limits))
        if self.name is not None and not isinstance(self.name, str):
            raise ChainDefinitionError(f"joint name must be a string or None; got {self.name!r}")

    @classmethod
    def revolute(cls, axis: ArrayLike, point: ArrayLike = (0.0, 0.0, 0.0), *,
                 limits: tuple[float, float] | None = None, name: str | None = None) -> Joint:
        """A revolute joint about ``axis`` through ``point``."""
        return cls("revolute", axis, point, limits, name)  # type: ignore[arg-type]

    @classmethod
    def prismatic(cls, axis: ArrayLike, *, limits: tuple[float, float] | None = None,
                  name: str | None = None) -> Joint:
        """A prismatic joint along ``axis``."""
        return cls("prismatic", axis, np.zeros(3), limits, name)  # type: ignore[arg-type]

    @property
    def screw(self) -> F:
        """``(6,)`` unit screw ``(v, ω)``: ``(−ω × q, ω)`` revolute, ``(axis, 0)`` prismatic."""
        if self.type == "revolute":
            return np.concatenate([-np.cross(self.axis, self.point), self.axis])
        return np.concatenate([self.axis, np.zeros(3)])

    @property
    def bounds(self) -> tuple[float, float]:
        """``(low, high)``, with ±inf for an unlimited joint."""
        return self.limits if self.limits is not None else (-math.inf, math.inf)

    def __repr__(self) -> str:
        extra = "" if self.type == "prismatic" else f", point={self.point.tolist()}"
        lim = "" if self.limits is None else f", limits={self.limits}"
        nm = "" if self.name is None else f", name={self.name!r}"
        return f"Joint({self.type!r}, axis={self.axis.tolist()}{extra}{lim}{nm})"


def _check_limits(limits: object) -> tuple[float, float]:
    try:
        lo, hi = as_float_array(limits, (2,), "joint limits", finite=False,  # type: ignore[arg-type]
                                batch=False).tolist()
    except ShapeError:
        raise ChainDefinitionError(
            f"joint limits must be a pair (low, high) of real numbers or None; got "
            f"{short_repr(limits)}") from None
    if math.isnan(lo) or math.isnan(hi) or not lo < hi:
        raise ChainDefinitionError(
            f"joint limits must satisfy low < high; got (low, high) = ({lo:g}, {hi:g})")
    return (lo, hi)
