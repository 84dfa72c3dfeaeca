"""The value types of a scenario file: bounded numbers, vectors, names, rotations and poses.

Every model of the schema (:mod:`dexkin.io.scenario_schema`) derives from :class:`_Spec`:
frozen, no unknown keys (a did-you-mean hint names the closest allowed key).  Numbers are
finite and at most :data:`MAX_MAGNITUDE` in magnitude; names at most :data:`MAX_NAME_LENGTH`
characters.  Rotations given as ``rpy: [roll, pitch, yaw]`` (radians) mean
``R = Rz(yaw) Ry(pitch) Rx(roll)`` (:func:`rpy_to_matrix`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Annotated, Any

import numpy as np
from numpy.typing import NDArray
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, field_validator, model_validator
from pydantic_core import PydanticCustomError

from dexkin._numerics import QUATERNION_NORM_TOL, ROTATION_TOL
from dexkin.io._messages import _short_key, _suggest
from dexkin.lie import se3, so3

__all__ = [
    "MAX_MAGNITUDE",
    "MAX_NAME_LENGTH",
    "AxisAngleSpec",
    "PoseSpec",
    "RotationSpec",
    "rpy_to_matrix",
]

F = NDArray[np.float64]


def _fail(message: str, subpath: str = "") -> PydanticCustomError:
    """A validation error with our own message, optionally below the current location."""
    return PydanticCustomError("dexkin", "{message}", {"message": message, "subpath": subpath})


def _length(n: int, what: str = "numbers") -> Any:
    def check(v: list[Any]) -> list[Any]:
        if len(v) != n:
            raise ValueError(f"expected {n} {what}")
        return v
    return AfterValidator(check)


#: Largest magnitude of a number in a scenario.  Lengths, positions, angles, μ: dexkin computes
#: in float64, where 1e9 keeps 1e-7 of absolute resolution and its squares and fourth powers
#: (metrics, curvatures, Montana's equations) stay far from overflow; a radius of 1e308
#: overflowed to inf inside the contact kinematics.
MAX_MAGNITUDE = 1e9


def _magnitude(x: float) -> float:
    if abs(x) > MAX_MAGNITUDE:
        raise ValueError(f"numbers in a scenario must be at most {MAX_MAGNITUDE:g} in magnitude "
                         "(float64 arithmetic on larger values loses all precision or overflows)")
    return x


_Bounded = AfterValidator(_magnitude)
FiniteFloat = Annotated[float, Field(allow_inf_nan=False), _Bounded]
PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False), _Bounded]
NonNegativeFloat = Annotated[float, Field(ge=0, allow_inf_nan=False), _Bounded]
Vec2 = Annotated[list[FiniteFloat], _length(2)]
Vec3 = Annotated[list[FiniteFloat], _length(3)]
Vec4 = Annotated[list[FiniteFloat], _length(4)]
Mat3 = Annotated[list[Vec3], _length(3, "rows")]
Link = Annotated[int, Field(strict=True, ge=0)]
#: Longest name (of a finger, a link, a file) accepted: names are quoted in messages.
MAX_NAME_LENGTH = 256
Name = Annotated[str, Field(strict=True, min_length=1, max_length=MAX_NAME_LENGTH)]
Label = Annotated[str, Field(max_length=MAX_NAME_LENGTH)]
Bound = Annotated[FiniteFloat | None, Field(allow_inf_nan=False)]
Bounds = Annotated[list[Bound], _length(2, "bounds (low, high; null = unbounded)")]


def _unbounded() -> list[float | None]:
    return [None, None]


def _bounds(b: list[float | None]) -> tuple[float, float]:
    lo = -math.inf if b[0] is None else float(b[0])
    hi = math.inf if b[1] is None else float(b[1])
    return lo, hi


class _Spec(BaseModel):
    """Base of every scenario model: frozen, no unknown keys (with a did-you-mean hint)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data: Any) -> Any:
        if isinstance(data, Mapping):
            allowed = list(cls.model_fields)
            for key in data:
                if key not in cls.model_fields:
                    raise PydanticCustomError(
                        "dexkin_unknown_key", "{message}",
                        {"key": _short_key(key),
                         "message": f"unknown key{_suggest(str(key)[:100], allowed)}; allowed "
                                    f"keys: {', '.join(allowed)}"})
        return data


# ---------------------------------------------------------------------------- rotations, poses

def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> F:
    """``R = Rz(yaw) Ry(pitch) Rx(roll)`` ``(3, 3)`` (radians; extrinsic x, then y, then z)."""
    return (so3.exp(np.array([0.0, 0.0, yaw])) @ so3.exp(np.array([0.0, pitch, 0.0]))
            @ so3.exp(np.array([roll, 0.0, 0.0])))


class AxisAngleSpec(_Spec):
    """A rotation by ``angle`` (rad) about ``axis`` (any non-zero length)."""

    axis: Vec3
    angle: FiniteFloat

    @field_validator("axis")
    @classmethod
    def _nonzero(cls, v: list[float]) -> list[float]:
        if not float(np.linalg.norm(v)) > 1e-12:
            raise _fail(f"the rotation axis must be a non-zero vector; got {v}")
        return v


_ROTATION_KEYS = ("quaternion_wxyz", "matrix", "rpy", "axis_angle")


class RotationSpec(_Spec):
    """A rotation: exactly one of ``quaternion_wxyz``, ``matrix``, ``rpy``, ``axis_angle``."""

    quaternion_wxyz: Vec4 | None = None
    matrix: Mat3 | None = None
    rpy: Vec3 | None = None
    axis_angle: AxisAngleSpec | None = None

    @model_validator(mode="after")
    def _exactly_one(self) -> RotationSpec:
        given = [k for k in _ROTATION_KEYS if getattr(self, k) is not None]
        if len(given) != 1:
            raise _fail(f"give exactly one of {', '.join(_ROTATION_KEYS)}; got "
                        f"{', '.join(given) if given else 'none'}")
        if self.quaternion_wxyz is not None:
            nq = float(np.linalg.norm(self.quaternion_wxyz))
            if abs(nq - 1.0) > QUATERNION_NORM_TOL:
                raise _fail(f"not a unit quaternion: |q| = {nq:.9g} (allowed deviation from 1: "
                            f"{QUATERNION_NORM_TOL:g}); got {self.quaternion_wxyz}",
                            "quaternion_wxyz")
        if self.matrix is not None:
            R = np.array(self.matrix)
            err = float(np.abs(R.T @ R - np.eye(3)).max())
            det = float(np.linalg.det(R))
            if err > ROTATION_TOL or det <= 0:
                raise _fail(f"not a rotation matrix (need RᵀR = I within {ROTATION_TOL:g} and "
                            f"det = +1): max|RᵀR - I| = {err:.3g}, det = {det:.6g}", "matrix")
        return self

    def as_matrix(self) -> F:
        """``(3, 3)`` the rotation matrix."""
        if self.quaternion_wxyz is not None:
            return so3.from_quaternion(np.array(self.quaternion_wxyz))
        if self.matrix is not None:
            # Re-orthonormalise (polar factor): the matrix passed the ROTATION_TOL check.
            U, _, Vt = np.linalg.svd(np.array(self.matrix, dtype=np.float64))
            return np.asarray(U @ Vt)
        if self.rpy is not None:
            return rpy_to_matrix(*self.rpy)
        assert self.axis_angle is not None  # guaranteed by the validator
        ax = np.array(self.axis_angle.axis)
        return so3.exp(ax / np.linalg.norm(ax) * self.axis_angle.angle)


class PoseSpec(_Spec):
    """A rigid transform: ``position`` (default 0) and ``rotation`` (default identity)."""

    position: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    rotation: RotationSpec | None = None

    def as_matrix(self) -> F:
        """``(4, 4)`` homogeneous matrix."""
        R = np.eye(3) if self.rotation is None else self.rotation.as_matrix()
        return se3.from_rotation_translation(R, np.array(self.position, dtype=np.float64))
