"""Scenario files: a grasp (object, fingers, contacts and the state) in YAML, validated and built.

A scenario is a YAML mapping with the keys ``object``, ``fingers`` and ``contacts`` (and the
optional ``version``, ``name``, ``description``, ``units``, ``tolerances``); docs/scenarios.md
describes every key.  Three steps, each reachable from Python:

* :func:`load_scenario` (a file), :func:`scenario_from_yaml` (text) or :func:`scenario_from_dict`
  (a mapping) parse and validate, returning a :class:`Scenario` (pydantic models, frozen).  Any
  problem raises :class:`ScenarioError` with a one-line message naming the key path
  (``contacts[1].model``), the value received and, for names, the valid options.
* :func:`build_scenario` turns a :class:`Scenario` into a :class:`~dexkin.grasp.Grasp` and a
  consistent :class:`~dexkin.grasp.GraspState`: a free finger without a ``pose`` gets it from
  closure (eq. 5), a chain finger without ``theta`` gets it by inverse kinematics, a surface
  contact without ``eta`` is located from the poses, and closure is checked (a violation beyond
  ``tolerances.closure`` raises :class:`~dexkin.exceptions.ClosureError` with the residual).
* :mod:`dexkin.io.report` analyses the result.

A finger of ``type: urdf`` is read from a URDF file (``urdf:`` a path relative to the scenario
file, or ``dexkin:<name>`` for a hand shipped with dexkin; needs ``pip install 'dexkin[urdf]'``):
the chain from ``base_link`` to ``tip_link`` (docs/hands.md).  Fingers naming the same file and
base link share a palm: together they are a hand.

Frames.  Point contacts and the surfaces of intermediate links are given in the finger's base
frame at θ = 0 (for a chain, every link frame coincides with the base frame there); a surface on
the fingertip (the default) is placed by its ``pose`` in the tip frame.  Rotations given as
``rpy: [roll, pitch, yaw]`` (radians) mean ``R = Rz(yaw) Ry(pitch) Rx(roll)``: roll about the
fixed x axis first, then pitch about the fixed y axis, then yaw about the fixed z axis.
"""

from __future__ import annotations

import contextlib
import difflib
import hashlib
import math
import reprlib
from collections.abc import Hashable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from numpy.typing import NDArray
from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    PrivateAttr,
    Tag,
    ValidationError,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from dexkin._files import MAX_YAML_FILE_BYTES, read_text_file
from dexkin._numerics import CLOSURE_TOL, QUATERNION_NORM_TOL, ROTATION_TOL
from dexkin.contact.models import CONTACT_MODELS, get_contact_model
from dexkin.exceptions import DexkinError, ScenarioError, SurfaceDefinitionError
from dexkin.fingers import Finger, FreeFinger, Joint, SerialChain
from dexkin.grasp import Friction, Grasp, GraspContact, GraspKinematics, GraspState
from dexkin.grasp.contacts import frame_from_normal
from dexkin.lie import se3, so3
from dexkin.surfaces import (
    ChartDomain,
    Cylinder,
    Ellipsoid,
    ParametricSurface,
    Plane,
    Sphere,
    Spheroid,
    Surface,
    Torus,
)
from dexkin.surfaces._expressions import check_chart_expression

__all__ = [
    "FINGER_TYPES",
    "SCHEMA_VERSION",
    "SURFACE_TYPES",
    "BuiltScenario",
    "ChainFingerSpec",
    "ContactSpec",
    "FixedFingerSpec",
    "FreeFingerSpec",
    "PoseSpec",
    "RotationSpec",
    "Scenario",
    "ScenarioError",
    "UrdfFingerSpec",
    "build_grasp",
    "build_scenario",
    "load_scenario",
    "rpy_to_matrix",
    "scenario_from_dict",
    "scenario_from_metadata",
    "scenario_from_yaml",
]

F = NDArray[np.float64]

#: The version of the scenario schema this module reads (the optional top-level ``version``).
SCHEMA_VERSION = 1

#: Surface types, by their ``type`` key.
SURFACE_TYPES: tuple[str, ...] = ("sphere", "plane", "cylinder", "ellipsoid", "spheroid", "torus",
                                  "parametric")

#: Finger types, by their ``type`` key.
FINGER_TYPES: tuple[str, ...] = ("free", "chain", "fixed", "urdf")


# ---------------------------------------------------------------------------- helpers

def _fail(message: str, subpath: str = "") -> PydanticCustomError:
    """A validation error with our own message, optionally below the current location."""
    return PydanticCustomError("dexkin", "{message}", {"message": message, "subpath": subpath})


def _suggest(word: str, options: list[str] | tuple[str, ...]) -> str:
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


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


def _short_key(key: Any, limit: int = 40) -> str:
    text = key if isinstance(key, str) else _short(key, limit)
    return text if len(text) <= limit else text[:limit - 3] + "..."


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


def _pose(p: PoseSpec | None) -> F:
    return np.eye(4) if p is None else p.as_matrix()


# ---------------------------------------------------------------------------- surfaces

class _SurfaceSpec(_Spec):
    pose: PoseSpec | None = None
    link: Link | None = None

    def build(self) -> Surface:  # pragma: no cover - every subclass overrides it
        """The :class:`~dexkin.surfaces.Surface`."""
        raise NotImplementedError


class SphereSpec(_SurfaceSpec):
    """``{type: sphere, radius}``."""

    type: Literal["sphere"]
    radius: PositiveFloat

    def build(self) -> Surface:
        """:class:`~dexkin.surfaces.Sphere`."""
        return Sphere(self.radius)


class PlaneSpec(_SurfaceSpec):
    """``{type: plane, length_scale?}``: the plane z = 0 of its frame, normal +z."""

    type: Literal["plane"]
    length_scale: PositiveFloat = 1.0

    def build(self) -> Surface:
        """:class:`~dexkin.surfaces.Plane`."""
        return Plane(self.length_scale)


class CylinderSpec(_SurfaceSpec):
    """``{type: cylinder, radius, half_length?}`` about the frame's z axis."""

    type: Literal["cylinder"]
    radius: PositiveFloat
    half_length: PositiveFloat | None = None

    def build(self) -> Surface:
        """:class:`~dexkin.surfaces.Cylinder`."""
        return Cylinder(self.radius, self.half_length)


class EllipsoidSpec(_SurfaceSpec):
    """``{type: ellipsoid, semi_axes: [a, b, c]}``."""

    type: Literal["ellipsoid"]
    semi_axes: Annotated[list[PositiveFloat], _length(3, "semi-axes")]

    def build(self) -> Surface:
        """:class:`~dexkin.surfaces.Ellipsoid`."""
        return Ellipsoid(*self.semi_axes)


class SpheroidSpec(_SurfaceSpec):
    """``{type: spheroid, a, c}``: semi-axes (a, a, c)."""

    type: Literal["spheroid"]
    a: PositiveFloat
    c: PositiveFloat

    def build(self) -> Surface:
        """:class:`~dexkin.surfaces.Spheroid`."""
        return Spheroid(self.a, self.c)


class TorusSpec(_SurfaceSpec):
    """``{type: torus, major, minor}`` with major > minor, about the frame's z axis."""

    type: Literal["torus"]
    major: PositiveFloat
    minor: PositiveFloat

    @model_validator(mode="after")
    def _ring(self) -> TorusSpec:
        if not self.major > self.minor:
            raise _fail(f"a ring torus needs major > minor; got major = {self.major:g}, "
                        f"minor = {self.minor:g}", "minor")
        return self

    def build(self) -> Surface:
        """:class:`~dexkin.surfaces.Torus`."""
        return Torus(self.major, self.minor)


class ChartDomainSpec(_Spec):
    """``{u: [lo, hi], v: [lo, hi], u_periodic, v_periodic, singular}`` (null = unbounded)."""

    u: Bounds = Field(default_factory=lambda: _unbounded())
    v: Bounds = Field(default_factory=lambda: _unbounded())
    u_periodic: bool = False
    v_periodic: bool = False
    singular: bool = False

    @model_validator(mode="after")
    def _check(self) -> ChartDomainSpec:
        for name, b, per in (("u", self.u, self.u_periodic), ("v", self.v, self.v_periodic)):
            lo, hi = _bounds(b)
            if not lo < hi:
                raise _fail(f"need low < high; got {b}", name)
            if per and not (math.isfinite(lo) and math.isfinite(hi)):
                raise _fail(f"a periodic coordinate needs finite bounds (one period); got {b}",
                            name)
        return self

    def build(self) -> ChartDomain:
        """The :class:`~dexkin.surfaces.ChartDomain`."""
        return ChartDomain(u_bounds=_bounds(self.u), v_bounds=_bounds(self.v),
                           u_periodic=self.u_periodic, v_periodic=self.v_periodic,
                           singular=self.singular)


class ParametricSpec(_SurfaceSpec):
    """``{type: parametric, expressions: [x, y, z], domain?, length_scale?}`` (needs SymPy)."""

    type: Literal["parametric"]
    expressions: Annotated[list[str | FiniteFloat], _length(3, "expressions (x, y, z)")]
    domain: ChartDomainSpec = Field(default_factory=lambda: ChartDomainSpec())
    length_scale: PositiveFloat = 1.0

    @field_validator("expressions")
    @classmethod
    def _whitelisted(cls, v: list[str | float]) -> list[str | float]:
        # The whitelist grammar (no SymPy needed): a validated scenario holds no expression
        # that the parser would refuse, whatever reads it (analyze, render of a trajectory).
        for i, e in enumerate(v):
            if isinstance(e, str):
                try:
                    check_chart_expression(e)
                except SurfaceDefinitionError as exc:
                    raise _fail(str(exc), f"[{i}]") from None
        return v

    def build(self) -> Surface:
        """:meth:`~dexkin.surfaces.ParametricSurface.from_expressions`."""
        return ParametricSurface.from_expressions([str(e) for e in self.expressions],
                                                  self.domain.build(),
                                                  length_scale=self.length_scale)


def _type_tag(v: Any) -> str | None:
    if isinstance(v, Mapping):
        t = v.get("type")
        return t if isinstance(t, str) else None
    return None


SurfaceSpec = Annotated[
    Annotated[SphereSpec, Tag("sphere")] | Annotated[PlaneSpec, Tag("plane")]
    | Annotated[CylinderSpec, Tag("cylinder")] | Annotated[EllipsoidSpec, Tag("ellipsoid")]
    | Annotated[SpheroidSpec, Tag("spheroid")] | Annotated[TorusSpec, Tag("torus")]
    | Annotated[ParametricSpec, Tag("parametric")],
    Discriminator(_type_tag, custom_error_type="dexkin_surface_type",
                  custom_error_message="unknown surface type"),
]


# ---------------------------------------------------------------------------- fingers

class JointSpec(_Spec):
    """``{type: revolute|prismatic, axis, point?, limits?, name?}`` in the base frame at θ = 0."""

    type: Literal["revolute", "prismatic"]
    axis: Vec3
    point: Vec3 | None = None
    limits: Bounds | None = None
    name: Label | None = None

    @model_validator(mode="after")
    def _check(self) -> JointSpec:
        if not float(np.linalg.norm(self.axis)) > 1e-12:
            raise _fail(f"the joint axis must be a non-zero vector; got {self.axis}", "axis")
        if self.type == "prismatic" and self.point is not None:
            raise _fail("a prismatic joint has no point (its axis is a direction)", "point")
        if self.limits is not None:
            lo, hi = _bounds(self.limits)
            if not lo < hi:
                raise _fail(f"need low < high; got {self.limits}", "limits")
        return self

    def build(self) -> Joint:
        """The :class:`~dexkin.fingers.Joint`."""
        lim = None if self.limits is None else _bounds(self.limits)
        if self.type == "revolute":
            return Joint.revolute(self.axis, self.point or [0.0, 0.0, 0.0], limits=lim,
                                  name=self.name)
        return Joint.prismatic(self.axis, limits=lim, name=self.name)


class DHSpec(_Spec):
    """``{convention: standard|modified, rows: [[d, theta_offset, a, alpha], ...], ...}``."""

    convention: Literal["standard", "modified"] = "standard"
    rows: Annotated[list[Vec4], Field(min_length=1)]
    joint_types: list[Literal["revolute", "prismatic"]] | None = None
    limits: list[Bounds | None] | None = None

    @model_validator(mode="after")
    def _check(self) -> DHSpec:
        n = len(self.rows)
        for key in ("joint_types", "limits"):
            v = getattr(self, key)
            if v is not None and len(v) != n:
                raise _fail(f"needs one entry per DH row ({n}); got {len(v)}", key)
        for j, b in enumerate(self.limits or []):
            if b is not None and not _bounds(b)[0] < _bounds(b)[1]:
                raise _fail(f"need low < high; got {b}", f"limits[{j}]")
        return self


class _FingerSpec(_Spec):
    name: Name
    surface: SurfaceSpec | None = None

    @property
    def dof(self) -> int:
        """Number of velocity inputs (columns of J_f)."""
        raise NotImplementedError  # pragma: no cover

    def link_range(self) -> tuple[int, ...]:
        """The integer links a contact may name."""
        return ()


class FreeFingerSpec(_FingerSpec):
    """``{type: free, name, surface?, pose?}``: a 6-DOF fingertip (its body twist)."""

    type: Literal["free"]
    pose: PoseSpec | None = None

    @property
    def dof(self) -> int:
        """6."""
        return 6

    def link_range(self) -> tuple[int, ...]:
        """A free fingertip has one body, link 1 (the same as no link)."""
        return (1,)


class ChainFingerSpec(_FingerSpec):
    """``{type: chain, name, joints | dh, base?, tip?, theta?, surface?}``."""

    type: Literal["chain"]
    base: PoseSpec | None = None
    tip: PoseSpec | None = None
    joints: list[JointSpec] | None = None
    dh: DHSpec | None = None
    theta: list[FiniteFloat] | None = None

    @model_validator(mode="after")
    def _check(self) -> ChainFingerSpec:
        if (self.joints is None) == (self.dh is None):
            raise _fail("give exactly one of joints (screw axes) and dh (a DH table)")
        if self.theta is not None and len(self.theta) != self.dof:
            raise _fail(f"needs one value per joint ({self.dof}); got {len(self.theta)}",
                        "theta")
        return self

    @property
    def dof(self) -> int:
        """Number of joints."""
        return len(self.joints) if self.joints is not None else len(self.dh.rows)  # type: ignore[union-attr]

    def link_range(self) -> tuple[int, ...]:
        """0 (the base) to n."""
        return tuple(range(self.dof + 1))

    def build(self) -> SerialChain:
        """The :class:`~dexkin.fingers.SerialChain`."""
        base, tip = _pose(self.base), _pose(self.tip)
        if self.dh is not None:
            lim = None if self.dh.limits is None else [
                None if b is None else _bounds(b) for b in self.dh.limits]
            return SerialChain.from_dh(np.array(self.dh.rows), convention=self.dh.convention,
                                       joint_types=self.dh.joint_types, limits=lim,
                                       base=base, tip=tip, name=self.name)
        return SerialChain([j.build() for j in self.joints or []], tip=tip, base=base,
                           name=self.name)


class FixedFingerSpec(_FingerSpec):
    """``{type: fixed, name, pose?, surface?}``: a body fixed in the palm (a table, a wall)."""

    type: Literal["fixed"]
    pose: PoseSpec | None = None

    @property
    def dof(self) -> int:
        """0."""
        return 0

    def build(self) -> SerialChain:
        """A zero-joint :class:`~dexkin.fingers.SerialChain` whose base is the pose."""
        return SerialChain([], base=_pose(self.pose), name=self.name)


_BOX_FACES = ("+x", "-x", "+y", "-y", "+z", "-z")


class CollisionSpec(_Spec):
    """``{link?, index?, face?, end?, rotation?}``: a URDF collision primitive as the surface.

    ``link`` is a URDF link name (default: the finger's tip link), ``index`` which of its
    ``<collision>`` elements (default 0); ``face`` picks a box face, ``end`` a capsule's end cap;
    ``rotation`` turns the surface frame (e.g. a sphere chart's poles away from the contacts).
    """

    link: Name | None = None
    index: Annotated[int, Field(strict=True, ge=0)] = 0
    face: Literal["+x", "-x", "+y", "-y", "+z", "-z"] = "+z"
    end: Literal["+z", "-z"] = "+z"
    rotation: RotationSpec | None = None


class UrdfFingerSpec(_FingerSpec):
    """``{type: urdf, name, urdf, base_link, tip_link, base?, tip?, theta?, surface?, collision?}``.

    The chain from ``base_link`` (fixed in the palm) to ``tip_link`` of a URDF file; ``urdf`` is
    a path relative to the scenario file or ``dexkin:<shipped hand>``.  ``base`` is the pose of
    ``base_link`` in the palm, ``tip`` an extra transform after the tip link frame.  The
    fingertip surface is ``surface`` (placed as for a chain finger) or, without it, the URDF
    collision primitive chosen by ``collision`` (default: the tip link's first one).
    """

    type: Literal["urdf"]
    urdf: Name
    base_link: Name
    tip_link: Name
    base: PoseSpec | None = None
    tip: PoseSpec | None = None
    theta: list[FiniteFloat] | None = None
    collision: CollisionSpec | None = None

    @field_validator("urdf")
    @classmethod
    def _file_name(cls, v: str) -> str:
        bad = next((c for c in v if ord(c) < 0x20 or c == "\x7f"), None)
        if bad is not None:
            raise _fail(f"a file name must not contain control characters; got {bad!r} in "
                        f"{_short(v)}")
        return v

    @model_validator(mode="after")
    def _check(self) -> UrdfFingerSpec:
        if self.surface is not None and self.collision is not None:
            raise _fail("give surface or collision (a URDF collision primitive), not both",
                        "collision")
        return self


FingerSpec = Annotated[
    Annotated[FreeFingerSpec, Tag("free")] | Annotated[ChainFingerSpec, Tag("chain")]
    | Annotated[FixedFingerSpec, Tag("fixed")] | Annotated[UrdfFingerSpec, Tag("urdf")],
    Discriminator(_type_tag, custom_error_type="dexkin_finger_type",
                  custom_error_message="unknown finger type"),
]


# ---------------------------------------------------------------------------- contacts

class EtaSpec(_Spec):
    """``{alpha_o: [u_o, v_o], alpha_f: [u_f, v_f], psi}``: η in the paper's section 2 order."""

    alpha_o: Vec2
    alpha_f: Vec2
    psi: FiniteFloat

    def as_array(self) -> F:
        """``(5,)`` ``(u_o, v_o, u_f, v_f, ψ)``."""
        return np.array([*self.alpha_o, *self.alpha_f, self.psi], dtype=np.float64)


class FrictionSpec(_Spec):
    """``{mu, torsional?}``."""

    mu: NonNegativeFloat
    torsional: NonNegativeFloat | None = None

    def build(self) -> Friction:
        """The :class:`~dexkin.grasp.Friction`."""
        return Friction(self.mu, self.torsional)


class ContactSpec(_Spec):
    """One contact: a surface contact (η) or a point contact (``point`` and ``normal``)."""

    finger: Name
    model: str
    name: Label | None = None
    link: Link | None = None
    surface: SurfaceSpec | None = None
    eta: EtaSpec | None = None
    point: Vec3 | None = None
    normal: Vec3 | None = None
    friction: FrictionSpec | None = None

    @field_validator("model")
    @classmethod
    def _known_model(cls, v: str) -> str:
        if v not in CONTACT_MODELS:
            known = sorted(CONTACT_MODELS)
            raise _fail(f"unknown contact model {_short(v)}{_suggest(v[:100], known)}; "
                        f"expected one of: {', '.join(known)}")
        return v

    @model_validator(mode="after")
    def _check(self) -> ContactSpec:
        if (self.point is None) != (self.normal is None):
            missing = "normal" if self.normal is None else "point"
            raise _fail("a point contact needs both point and normal", missing)
        if self.point is not None:
            for key in ("surface", "eta"):
                if getattr(self, key) is not None:
                    raise _fail(f"a point contact (point and normal) has no {key}; give either "
                                "point and normal, or a surface contact", key)
            if not float(np.linalg.norm(np.asarray(self.normal))) > 1e-12:
                raise _fail(f"the normal must be a non-zero vector; got {self.normal}", "normal")
        if (self.surface is not None and self.surface.link is not None
                and self.link is not None and self.surface.link != self.link):
            raise _fail(f"contradicts surface.link = {self.surface.link}; give the link once",
                        "link")
        return self

    @property
    def is_point_contact(self) -> bool:
        """True when the contact is given by point and normal."""
        return self.point is not None


class TolerancesSpec(_Spec):
    """``{closure, rank}``: closure tolerance (eq. 5) and absolute rank tolerance (or null)."""

    closure: PositiveFloat = CLOSURE_TOL
    rank: PositiveFloat | None = None


class ObjectSpec(_Spec):
    """``{surface?, pose?}``: the grasped object."""

    surface: SurfaceSpec | None = None
    pose: PoseSpec | None = None

    @model_validator(mode="after")
    def _check(self) -> ObjectSpec:
        if self.surface is not None and self.surface.link is not None:
            raise _fail("the object is a single body; remove link", "surface.link")
        return self


# ---------------------------------------------------------------------------- the scenario

class Scenario(_Spec):
    """A validated scenario (see docs/scenarios.md); build it with :func:`build_scenario`."""

    version: Literal[1] = 1
    name: str | None = None
    description: str | None = None
    units: str | None = None
    object: ObjectSpec
    fingers: Annotated[list[FingerSpec], Field(min_length=1)]
    contacts: Annotated[list[ContactSpec], Field(min_length=1)]
    tolerances: TolerancesSpec = Field(default_factory=lambda: TolerancesSpec())
    # The folder that relative file names (URDF files) are resolved against: the scenario file's
    # folder when read by load_scenario, else the base_dir given, else the working directory.
    _base_dir: Path | None = PrivateAttr(default=None)

    @property
    def base_dir(self) -> Path:
        """The folder that relative file names in the scenario are resolved against."""
        return self._base_dir if self._base_dir is not None else Path.cwd()

    @model_validator(mode="after")
    def _cross_check(self) -> Scenario:
        names: dict[str, int] = {}
        for i, f in enumerate(self.fingers):
            if f.name in names:
                raise _fail(f"duplicate finger name {f.name!r} (also fingers[{names[f.name]}])",
                            f"fingers[{i}].name")
            names[f.name] = i
        derivable: set[str] = set()
        for k, c in enumerate(self.contacts):
            at = f"contacts[{k}]"
            if c.finger not in names:
                raise _fail(f"no finger named {c.finger!r}{_suggest(c.finger, list(names))}; "
                            f"fingers: {', '.join(names)}", f"{at}.finger")
            fin = self.fingers[names[c.finger]]
            link = c.link if c.link is not None else (
                c.surface.link if c.surface is not None else None)
            # A URDF finger's links are known once its file is read (checked when building).
            if (link is not None and not isinstance(fin, UrdfFingerSpec)
                    and link not in fin.link_range()):
                links = fin.link_range()
                have = (f"links {links[0]}..{links[-1]} (0 the base, {links[-1]} the last "
                        "moving link; omit link for the tip)" if len(links) > 1 else
                        f"link {links[0]}" if links else "no numbered links (omit link)")
                raise _fail(f"finger {fin.name!r} ({fin.type}) has {have}; got {link}",
                            f"{at}.link")
            if c.is_point_contact:
                continue
            surf = c.surface if c.surface is not None else fin.surface
            if surf is None and not isinstance(fin, UrdfFingerSpec):
                raise _fail(f"finger {fin.name!r} has no surface: give fingers[{names[fin.name]}]"
                            f".surface or {at}.surface for a surface contact, or point and "
                            "normal for a point contact", at)
            if self.object.surface is None:
                raise _fail("a surface contact needs the object's surface (object.surface); "
                            "or give point and normal for a point contact", at)
            if (c.surface is None and c.link is not None and fin.surface is not None
                    and fin.surface.link is not None and fin.surface.link != c.link):
                raise _fail(f"the surface of finger {fin.name!r} is on link "
                            f"{fin.surface.link}; got link {c.link}", f"{at}.link")
            if c.eta is not None:
                derivable.add(fin.name)
        for i, f in enumerate(self.fingers):
            if isinstance(f, FreeFingerSpec) and f.pose is None and f.name not in derivable:
                raise _fail("a free finger needs a pose, or a surface contact with eta from "
                            "which closure gives the pose", f"fingers[{i}]")
            if (isinstance(f, ChainFingerSpec | UrdfFingerSpec) and f.theta is None
                    and f.name not in derivable):
                raise _fail("a chain finger needs theta, or a surface contact with eta from "
                            "which inverse kinematics finds theta", f"fingers[{i}]")
        return self


# ---------------------------------------------------------------------------- error messages

_REPR = reprlib.Repr()
_REPR.maxlevel = 3
_REPR.maxdict = _REPR.maxlist = _REPR.maxtuple = _REPR.maxset = 4
_REPR.maxstring = _REPR.maxlong = _REPR.maxother = 40


def _short(value: Any, limit: int = 60) -> str:
    """A bounded repr for messages: never walks a whole (possibly alias-expanded) tree."""
    try:
        text = _REPR.repr(value)
    except Exception:  # e.g. an int beyond Python's str conversion limit
        text = f"a value of type {type(value).__name__}"
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _clean_loc(loc: tuple[int | str, ...], data: Any) -> list[int | str]:
    """Drop the parts of a pydantic location that are not keys of the input (union tags)."""
    out: list[int | str] = []
    cur = data
    tag_skipped: object = None
    for i, part in enumerate(loc):
        last = i == len(loc) - 1
        if (isinstance(cur, Mapping) and cur is not tag_skipped and cur.get("type") == part
                and part in SURFACE_TYPES + FINGER_TYPES):
            # The tag pydantic puts after a discriminated union's location (a finger type
            # may also be a key of its mapping: {type: urdf, urdf: ...}).
            tag_skipped = cur
            continue
        if isinstance(cur, Mapping) and part in cur:
            cur = cur[part]
            out.append(part)
        elif isinstance(cur, list) and isinstance(part, int) and 0 <= part < len(cur):
            cur = cur[part]
            out.append(part)
        elif last and isinstance(part, str) and isinstance(cur, Mapping) and part not in (
                SURFACE_TYPES + FINGER_TYPES):
            out.append(part)  # a missing key
    return out


def _join(parts: list[int | str]) -> str:
    s = ""
    for p in parts:
        s += f"[{p}]" if isinstance(p, int) else (f".{p}" if s else str(p))
    return s


_TAGS = {"dexkin_surface_type": ("surface", SURFACE_TYPES),
         "dexkin_finger_type": ("finger", FINGER_TYPES)}


def _describe(err: Mapping[str, Any], data: Any) -> str:
    parts = _clean_loc(tuple(err["loc"]), data)
    ctx = err.get("ctx") or {}
    kind = err["type"]
    if kind == "dexkin_unknown_key":
        return f"{_join(parts + [ctx['key']])}: {ctx['message']}"
    if kind == "dexkin":
        sub = ctx.get("subpath", "")
        path = _join(parts)
        if sub:
            path = f"{path}.{sub}" if path and not sub.startswith("[") else path + sub
        return f"{path or '<top level>'}: {ctx['message']}"
    if kind in _TAGS:
        what, options = _TAGS[kind]
        inp = err.get("input")
        path = _join(parts)
        listed = ", ".join(options)
        if isinstance(inp, Mapping):
            if "type" not in inp:
                return f"{path}.type: missing; the {what} type must be one of: {listed}"
            t = inp["type"]
            return (f"{path}.type: unknown {what} type {_short(t)}{_suggest(str(t), options)}; "
                    f"expected one of: {listed}")
        return f"{path}: expected a mapping with a 'type' key ({listed}); got {_short(inp)}"
    path = _join(parts) or "<top level>"
    if kind == "missing":
        return f"{path}: missing (a required key)"
    msg = str(err["msg"])
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        msg = "expected a mapping (key: value pairs)"
    return f"{path}: {msg}; got {_short(err.get('input'))}"


def _validation_message(exc: ValidationError, data: Any) -> str:
    errs = exc.errors(include_url=False)
    lines = [_describe(e, data) for e in errs[:3]]
    more = f" (and {len(errs) - 3} more problems)" if len(errs) > 3 else ""
    return "; ".join(lines) + more


# ---------------------------------------------------------------------------- loading

#: Deepest nesting of YAML collections accepted (a scenario needs about 8).
MAX_YAML_DEPTH = 64
#: Most values (scalars, lists, mappings) a YAML document may hold after expanding its aliases
#: (a scenario of a four-finger hand has a few hundred; a 1.2 kB alias bomb has 9⁹).
MAX_YAML_NODES = 100_000
#: Longest integer accepted in YAML (digits); numbers in a scenario are float64 values.
MAX_YAML_INT_DIGITS = 100


class _UniqueKeyLoader(yaml.SafeLoader):
    """The YAML loader of dexkin's files: PyYAML's SafeLoader (no Python tags), bounded.

    * duplicate keys are refused (PyYAML silently keeps the last one), and so are keys that are
      lists or mappings;
    * collections nested deeper than :data:`MAX_YAML_DEPTH` are refused (no RecursionError);
    * a document that holds more than :data:`MAX_YAML_NODES` values once its aliases (``*a``)
      are expanded, or an alias inside its own anchor, is refused before it is constructed
      (an alias bomb is a few kB of text that expands to billions of values);
    * integers longer than :data:`MAX_YAML_INT_DIGITS` digits are refused.
    """

    def __init__(self, stream: Any) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        """Compose a node, refusing nesting beyond :data:`MAX_YAML_DEPTH`."""
        self._depth += 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                raise yaml.composer.ComposerError(
                    None, None, f"collections nested more than {MAX_YAML_DEPTH} levels deep",
                    self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def compose_document(self) -> Any:
        """Compose a document and check its size after alias expansion."""
        node = super().compose_document()
        if node is not None:
            _check_expansion(node)
        return node


def _check_expansion(root: yaml.Node) -> None:
    """Refuse a node graph that expands to more than MAX_YAML_NODES nodes or has a cycle."""
    sizes: dict[int, int] = {}
    open_: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]

    def children(n: yaml.Node) -> list[yaml.Node]:
        if isinstance(n, yaml.SequenceNode):
            return list(n.value)
        if isinstance(n, yaml.MappingNode):
            return [x for pair in n.value for x in pair]
        return []

    while stack:
        node, finished = stack.pop()
        k = id(node)
        if finished:
            open_.discard(k)
            sizes[k] = 1 + sum(sizes[id(c)] for c in children(node))
            if sizes[k] > MAX_YAML_NODES:
                raise yaml.composer.ComposerError(
                    None, None, f"the document holds more than {MAX_YAML_NODES:,} values once "
                    "its aliases (*name) are expanded; dexkin files need far fewer",
                    node.start_mark)
            continue
        if k in sizes:
            continue
        if k in open_:
            raise yaml.composer.ComposerError(
                None, None, "an alias refers to a collection that contains it (a recursive "
                "structure)", node.start_mark)
        open_.add(k)
        stack.append((node, True))
        stack.extend((c, False) for c in children(node) if id(c) not in sizes)


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode) -> dict[Any, Any]:
    loader.flatten_mapping(node)
    seen: set[Any] = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        if not isinstance(key, Hashable):
            raise yaml.constructor.ConstructorError(
                None, None, f"a mapping key must be a plain value (text or a number); got a "
                f"{type(key).__name__}", key_node.start_mark)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {_short(key)}", key_node.start_mark)
        seen.add(key)
    return loader.construct_mapping(node, deep=True)


def _construct_int(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> Any:
    text = str(loader.construct_scalar(node))
    digits = sum(c.isalnum() for c in text)
    if digits > MAX_YAML_INT_DIGITS:
        raise yaml.constructor.ConstructorError(
            None, None, f"an integer of {digits} digits (at most {MAX_YAML_INT_DIGITS})",
            node.start_mark)
    return yaml.constructor.SafeConstructor.construct_yaml_int(loader, node)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                                 _construct_mapping)
_UniqueKeyLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)


def load_yaml(text: str, source: str, error: type[Exception]) -> Any:
    """Parse the YAML of a dexkin file (scenario, goal) with the bounded loader.

    Args:
        text: the YAML text (at most :data:`~dexkin._files.MAX_YAML_FILE_BYTES` characters).
        source: names the text in messages.
        error: the exception class to raise.

    Raises:
        error: ``"<source>: invalid YAML at line L, column C: <problem>"``, or the text is
            too long.
    """
    if not isinstance(text, str):
        raise error(f"{source}: expected YAML text; got a {type(text).__name__}")
    if len(text) > MAX_YAML_FILE_BYTES:
        raise error(f"{source}: the YAML text has {len(text):,} characters, more than the "
                    f"{MAX_YAML_FILE_BYTES:,} allowed")
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.YAMLError as exc:
        raise error(f"{source}: {_yaml_message(exc)}") from None


def _yaml_message(exc: yaml.YAMLError) -> str:
    if isinstance(exc, yaml.MarkedYAMLError) and exc.problem_mark is not None:
        m = exc.problem_mark
        what = exc.problem or "syntax error"
        ctx = f" ({exc.context})" if exc.context else ""
        return f"invalid YAML at line {m.line + 1}, column {m.column + 1}: {what}{ctx}"
    return f"invalid YAML: {' '.join(str(exc).split())}"


def scenario_from_dict(data: Any, *, source: str = "<scenario>",
                       base_dir: str | Path | None = None) -> Scenario:
    """Validate a scenario given as a mapping (as parsed from YAML).

    ``base_dir`` is the folder that relative file names (``urdf:``) are resolved against
    (default: the working directory when the scenario is built).

    Raises:
        ScenarioError: ``"<source>: <key path>: <problem>"`` for the first problems found.
    """
    if not isinstance(data, Mapping):
        got = "an empty document" if data is None else f"a {type(data).__name__}"
        raise ScenarioError(f"{source}: a scenario must be a mapping with keys object, fingers, "
                            f"contacts; got {got}")
    try:
        scn = Scenario.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(f"{source}: {_validation_message(exc, data)}") from None
    if base_dir is not None:
        scn._base_dir = Path(base_dir)
    return scn


def scenario_from_yaml(text: str, *, source: str = "<string>",
                       base_dir: str | Path | None = None) -> Scenario:
    """Parse and validate a scenario from YAML text (``base_dir`` as in scenario_from_dict).

    Raises:
        ScenarioError: for invalid YAML (with line and column) or a schema violation.
    """
    data = load_yaml(text, source, ScenarioError)
    return scenario_from_dict(data, source=source, base_dir=base_dir)


def scenario_from_metadata(metadata: Mapping[str, Any], *, source: str) -> Scenario | None:
    """The scenario a trajectory file records, or None when it records none.

    ``metadata["scenario_yaml"]`` (the text the CLI stores; relative file paths in it, e.g.
    URDFs, resolved against the folder of ``metadata["scenario_path"]`` when recorded), else
    the file ``metadata["scenario_path"]``.

    The text goes through the same validated parser and bounds as a scenario file
    (:func:`scenario_from_yaml`: the bounded YAML loader, at most 1 MiB, chart expressions in
    the whitelisted grammar), so a downloaded trajectory runs no code (docs/security.md).

    Raises:
        ScenarioError: the recorded scenario does not parse (``source`` names it).
    """
    text, path = metadata.get("scenario_yaml"), metadata.get("scenario_path")
    if isinstance(text, str):
        base = Path(path).parent if isinstance(path, str) else None
        return scenario_from_yaml(text, source=source, base_dir=base)
    if isinstance(path, str):
        return load_scenario(path)
    return None


def load_scenario(path: str | Path) -> Scenario:
    """Read, parse and validate a scenario file.

    Raises:
        ScenarioError: when the file is missing or unreadable, is not valid YAML, or does not
            follow the schema; the message names the file.
    """
    p = Path(path)
    text = read_text_file(p, "scenario file", ScenarioError, max_bytes=MAX_YAML_FILE_BYTES)
    return scenario_from_yaml(text, source=str(p), base_dir=p.resolve().parent)


# ---------------------------------------------------------------------------- building

@contextlib.contextmanager
def _at(path: str) -> Iterator[None]:
    """Prefix DexkinErrors raised while building a part with its key path.

    A ScenarioError already names its key path and passes through unchanged.
    """
    try:
        yield
    except ScenarioError:
        raise
    except DexkinError as exc:
        raise ScenarioError(f"{path}: {' '.join(str(exc).split())}") from exc


@dataclass(frozen=True, eq=False)
class BuiltScenario:
    """A scenario turned into a grasp and a consistent state.

    Attributes:
        scenario: the validated scenario.
        grasp: the :class:`~dexkin.grasp.Grasp` (fingers, contacts, object surface in scenario
            order).
        state: the :class:`~dexkin.grasp.GraspState` (poses from closure, θ from IK and η from
            contact location filled in).
    """

    scenario: Scenario
    grasp: Grasp
    state: GraspState

    def kinematics(self) -> GraspKinematics:
        """The grasp's matrices at the state."""
        return self.grasp.kinematics(self.state)


def build_grasp(scenario: Scenario) -> Grasp:
    """The :class:`~dexkin.grasp.Grasp` of a validated scenario, without its state.

    Fingers, contacts and the object surface are in scenario order.

    Point contacts are converted from the finger's base frame at θ = 0 to the link frame.

    Raises:
        ScenarioError: when a part cannot be built (the message names its key path).
    """
    s = scenario
    obj_surface: Surface | None = None
    obj_surface_pose = np.eye(4)
    if s.object.surface is not None:
        with _at("object.surface"):
            obj_surface = s.object.surface.build()
            obj_surface_pose = _pose(s.object.surface.pose)
    fingers: list[Finger] = []
    models: dict[Path | str, Any] = {}
    owners: dict[tuple[Path | str, str], tuple[int, str]] = {}
    urdf_surfaces: dict[str, Any] = {}
    for i, f in enumerate(s.fingers):
        with _at(f"fingers[{i}]"):
            if isinstance(f, UrdfFingerSpec):
                fin, fs = _build_urdf_finger(f, s.base_dir, models, f"fingers[{i}]")
                _claim_joints(fin, f, owners, i)
                fingers.append(fin)
                urdf_surfaces[f.name] = fs
            else:
                fingers.append(FreeFinger(f.name) if isinstance(f, FreeFingerSpec)
                               else f.build())
    by_name = {f.name: (i, f) for i, f in enumerate(s.fingers)}
    contacts: list[GraspContact] = []
    for k, c in enumerate(s.contacts):
        i, fspec = by_name[c.finger]
        fin = fingers[i]
        with _at(f"contacts[{k}]"):
            friction = None if c.friction is None else c.friction.build()
            model = get_contact_model(c.model)
            if c.point is not None and c.normal is not None:
                g_link_base = (se3.inverse(fin.link_frame_at_zero(c.link))
                               if isinstance(fin, SerialChain) else np.eye(4))
                p = g_link_base[:3, :3] @ np.array(c.point) + g_link_base[:3, 3]
                n = g_link_base[:3, :3] @ np.array(c.normal)
                # The tangent axes follow the rule in the frame the file gives (base, θ = 0).
                x = g_link_base[:3, :3] @ frame_from_normal(c.point, c.normal)[:3, 0]
                contacts.append(GraspContact(c.finger, model, link=c.link, point=p, normal=n,
                                             friction=friction, name=c.name, tangent=x))
                continue
            sspec = c.surface if c.surface is not None else fspec.surface
            if sspec is None:  # a URDF finger: its collision primitive
                fs = urdf_surfaces.get(fspec.name)
                if fs is None:
                    raise ScenarioError(
                        f"contacts[{k}]: finger {fspec.name!r} has no surface: its tip link "
                        f"{getattr(fspec, 'tip_link', '?')!r} has no <collision> element; give "
                        f"fingers[{i}].surface, fingers[{i}].collision or contacts[{k}].surface")
                if c.link is not None and c.link != fs.link:
                    raise ScenarioError(
                        f"contacts[{k}].link: the surface of finger {fspec.name!r} ({fs.source}) "
                        f"is on link {fs.link if fs.link is not None else 'None (the tip)'}; "
                        f"got link {c.link}")
                contacts.append(GraspContact(c.finger, model, link=fs.link, surface=fs.surface,
                                             surface_pose=fs.pose, friction=friction,
                                             name=c.name))
                continue
            where = f"contacts[{k}].surface" if c.surface is not None else f"fingers[{i}].surface"
            with _at(where):
                surface = sspec.build()
            contacts.append(GraspContact(c.finger, model,
                                         link=c.link if c.link is not None else sspec.link,
                                         surface=surface, surface_pose=_pose(sspec.pose),
                                         friction=friction, name=c.name))
    with _at("contacts"):
        return Grasp(fingers, contacts, object_surface=obj_surface,
                     object_surface_pose=obj_surface_pose)


def _claim_joints(fin: Any, f: UrdfFingerSpec, owners: dict[tuple[Path | str, str],
                                                           tuple[int, str]], i: int) -> None:
    """Refuse two URDF fingers that move the same joint of one file (as hand_from_urdf does).

    Two fingers on one chain (e.g. the same tip link twice) would be analysed as independent
    joints where the hand has one set: 6 joints where it has 3.  Files are compared by content
    (SHA-256), so a file named two ways (a relative path and ``dexkin:<hand>``, which may be
    an installed copy) is one hand.
    """
    key: Path | str = f.urdf
    if fin.model.path is not None:
        try:
            key = hashlib.sha256(Path(fin.model.path).read_bytes()).hexdigest()
        except OSError:  # read a moment ago: fall back on the name
            key = Path(fin.model.path).resolve()
    for jn in fin.moving_joint_names:
        if (key, jn) in owners:
            k, other = owners[(key, jn)]
            raise ScenarioError(
                f"fingers[{i}]: fingers {other!r} (fingers[{k}]) and {f.name!r} share the moving "
                f"joint {jn!r} of {f.urdf}; a hand's fingers must branch at the palm (or a link "
                "fixed to it), each joint belongs to one finger")
        owners[(key, jn)] = (i, f.name)


def _build_urdf_finger(f: UrdfFingerSpec, base_dir: Path, models: dict[Path | str, Any],
                       at: str) -> tuple[Finger, Any]:
    """A URDF finger and its collision surface (or None), loading each file once."""
    from dexkin.fingers.urdf import load_urdf  # yourdfpy is imported only for URDF fingers

    if f.urdf.startswith("dexkin:"):
        key: Path | str = f.urdf
    else:
        try:
            key = (base_dir / f.urdf).resolve()
        except (OSError, ValueError, RuntimeError) as exc:  # a loop of symlinks, a bad name
            raise ScenarioError(f"{at}.urdf: cannot resolve the file name {_short(f.urdf)}: "
                                f"{exc}") from None
    if key not in models:
        with _at(f"{at}.urdf"):
            models[key] = load_urdf(key)
    model = models[key]
    with _at(at):
        fin = model.finger(f.base_link, f.tip_link, name=f.name,
                           base=None if f.base is None else f.base.as_matrix(),
                           tip_offset=None if f.tip is None else f.tip.as_matrix())
    fs = None
    if f.surface is None:
        col = f.collision or CollisionSpec()
        link = col.link if col.link is not None else f.tip_link
        has = len(model.collisions(link)) > 0 if link in model.link_names else True
        if f.collision is not None or has:
            with _at(f"{at}.collision"):
                fs = fin.collision_surface(
                    col.link, col.index, face=col.face, end=col.end,
                    rotation=None if col.rotation is None else col.rotation.as_matrix())
    return fin, fs


def build_scenario(scenario: Scenario) -> BuiltScenario:
    """Build the grasp and its state from a validated scenario.

    Free fingers without ``pose`` get it from closure, chain fingers without ``theta`` get it by
    inverse kinematics, surface contacts without ``eta`` are located from the poses, and the
    closure constraint (5) is checked with ``tolerances.closure`` (see
    :meth:`~dexkin.grasp.Grasp.state`).

    Raises:
        ScenarioError: when a part cannot be built or a given θ lies outside the joint limits
            (the message names the key path).
        ClosureError: when the closure constraint (5) is violated beyond ``tolerances.closure``
            or a contact located from the poses does not touch (the message gives the residual).
        UnreachableError: when inverse kinematics cannot place a chain finger.
    """
    s = scenario
    grasp = build_grasp(s)
    configs: dict[str, Any] = {}
    for i, (f, fin) in enumerate(zip(s.fingers, grasp.fingers, strict=True)):
        if isinstance(f, FreeFingerSpec):
            if f.pose is not None:
                configs[f.name] = f.pose.as_matrix()
        elif isinstance(f, FixedFingerSpec):
            configs[f.name] = np.zeros(0)
        elif f.theta is not None:
            if len(f.theta) != fin.dof:
                raise ScenarioError(
                    f"fingers[{i}].theta: needs one value per joint ({fin.dof}: "
                    f"{', '.join(getattr(fin, 'joint_names', ()))}); got {len(f.theta)}")
            with _at(f"fingers[{i}].theta"):
                configs[f.name] = fin.check_limits(np.array(f.theta, dtype=np.float64))
    eta = np.full((len(s.contacts), 5), np.nan)
    for k, c in enumerate(s.contacts):
        if c.eta is not None:
            eta[k] = c.eta.as_array()
    state = grasp.state(_pose(s.object.pose), configs, eta, closure_tol=s.tolerances.closure)
    return BuiltScenario(s, grasp, state)
