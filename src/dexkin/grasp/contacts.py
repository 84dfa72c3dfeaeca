"""Contacts of a grasp: which finger link touches the object, how, and with what friction.

A contact (:class:`GraspContact`) is one of two types:

* a **surface contact** (:class:`SurfaceContact`): a finger surface attached to a link (with a
  constant offset ``g_link_surface``) touching the object's surface; its configuration is
  η = (α_o, α_f, ψ); or
* a **point contact** (:class:`PointContact`): a point and a normal fixed on a link, with no
  surface geometry — the classic grasp-analysis input.  The grasp map G and hand Jacobian J_h
  need only these; anything that needs curvature (J_c, J_oc, Montana's equations) raises
  :class:`MissingGeometryError`.

The contact frame C_f of a point contact has its origin at the point and z along the normal;
the normal points **into the object** (it is the finger's outward normal, the direction of the
normal force on the object).  Its x axis is the given ``tangent``, or else the unit vector of
``e × n`` with e the basis axis least aligned with n — n as given, in the frame the point and
normal are given in — and y = z × x.  The frame is then fixed to the link.  (Scenario files give
point contacts in the finger's base frame at θ = 0, or with ``frame: palm`` in the palm frame at
the stated θ; the loader applies the rule in the frame given and passes the resulting x axis as
``tangent``.)

Code that handles both asks ``isinstance(c, SurfaceContact)`` or the class constant
``c.has_surface`` (which type checkers narrow on); a point contact's ``surface`` is None.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import KW_ONLY, dataclass, field
from typing import ClassVar, Literal, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._validation import (
    as_float,
    as_float_array,
    broadcast_batch,
    cross,
    first_index,
    guard_numerics,
)
from dexkin.contact.models import ContactModel, get_contact_model
from dexkin.exceptions import ArgumentError, FrictionModelError, ShapeError
from dexkin.lie import se3
from dexkin.surfaces.base import Surface

__all__ = ["MIN_NORMAL_NORM", "TANGENT_TOL", "Friction", "GraspContact", "PointContact",
           "SurfaceContact", "frame_from_normal"]

F = NDArray[np.float64]

#: Normals shorter than this are refused (they have no reliable direction).
MIN_NORMAL_NORM: float = 1e-12

#: A point contact's tangent may deviate from perpendicular to its normal by this much (cosine of
#: their angle); the remaining component along the normal is then removed.
TANGENT_TOL: float = 1e-9


@dataclass(frozen=True)
class Friction:
    """Friction data of a contact.

    Attributes:
        mu: Coulomb coefficient (tangential force ≤ μ × normal force), ≥ 0.
        torsional: torsional coefficient γ of a soft finger (|τ_n| ≤ γ × normal force), in
            length units; None when the contact transmits no torsion.
    """

    mu: float
    torsional: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "mu", as_float(self.mu, "friction mu", nonnegative=True,
                                                error=FrictionModelError))
        if self.torsional is not None:
            object.__setattr__(self, "torsional", as_float(
                self.torsional, "torsional friction", nonnegative=True, error=FrictionModelError))


@guard_numerics
def frame_from_normal(point: ArrayLike, normal: ArrayLike) -> F:
    """Contact frame at ``point`` with z along ``normal`` (see module doc for x, y).

    Each normal is normalised on its own; point and normal broadcast over their batch axes.

    Args:
        point: ``(..., 3)`` origins of the frames.
        normal: ``(..., 3)`` non-zero normals (any length).

    Returns:
        ``(..., 4, 4)`` poses: columns x, y, z of the rotation, the point as translation.

    Raises:
        ShapeError: wrong shapes, NaN or inf, batch axes that do not broadcast, or a normal
            shorter than ``MIN_NORMAL_NORM`` (a zero normal has no direction).
    """
    p = as_float_array(point, (3,), "point")
    n = as_float_array(normal, (3,), "normal")
    batch = broadcast_batch((p, 1), (n, 1), names=("point", "normal"))
    p = np.broadcast_to(p, batch + (3,))
    n = np.broadcast_to(n, batch + (3,))
    s = np.max(np.abs(n), axis=-1, initial=0.0)  # scaled first: no overflow near 1e308
    nn = s * np.linalg.norm(n / np.where(s > 0, s, 1.0)[..., None], axis=-1)
    short = ~(nn >= MIN_NORMAL_NORM)
    if np.any(short):
        idx = first_index(short)
        raise ShapeError(f"normal must be non-zero (norm ≥ {MIN_NORMAL_NORM:g}); got "
                         f"{n[idx].tolist()} at batch index {idx}")
    z = (n / s[..., None]) / (nn / s)[..., None]
    e = np.eye(3)[np.argmin(np.abs(z), axis=-1)]
    x = cross(e, z)
    x = x / np.linalg.norm(x, axis=-1)[..., None]
    y = cross(z, x)
    return se3.from_rotation_translation(np.stack([x, y, z], axis=-1), p)


_ABSTRACT_MESSAGE = (
    "GraspContact is the common base of the two kinds of contact; construct a "
    "SurfaceContact(finger, model, surface, ...) (a finger surface touching the object) or a "
    "PointContact(finger, model, point, normal, ...) (a point and a normal fixed on a link)")


@dataclass(frozen=True, eq=False)
class GraspContact(ABC):
    """One contact of a grasp: the fields and behaviour both kinds share.

    The two kinds are :class:`SurfaceContact` and :class:`PointContact`; ``GraspContact`` itself
    is not constructed (calling it raises ``TypeError`` naming the two), but
    ``isinstance(c, GraspContact)`` holds for both.  Contacts compare by identity.

    Attributes:
        finger: name of the finger that makes it.
        model: contact model (or its name): its J_gc gives the contact's columns of J_oc and
            its constraint rows the transmitted wrenches of G.
        link: the finger link carrying the contact (None: the tip frame; see
            :class:`~dexkin.fingers.SerialChain` for link numbering).  Keyword only.
        friction: optional friction data.  Keyword only.
        name: optional label.  Keyword only.
        has_surface: True for a :class:`SurfaceContact` (η defined), False for a
            :class:`PointContact` (a class constant; read only).
    """

    finger: str
    model: ContactModel
    _: KW_ONLY
    link: int | None = None
    friction: Friction | None = None
    name: str | None = None

    has_surface: ClassVar[bool]

    def __new__(cls, *args: object, **kwargs: object) -> GraspContact:  # noqa: D102
        if cls is GraspContact:
            raise TypeError(_ABSTRACT_MESSAGE)
        return super().__new__(cls)

    def __post_init__(self) -> None:
        object.__setattr__(self, "model", get_contact_model(self.model))

    @property
    def label(self) -> str:
        """The name, or a description, for messages."""
        return self.name or f"contact on finger {self.finger!r}"

    @abstractmethod
    def frame_in_link(self, alpha_f: ArrayLike | None = None) -> F:
        """``g_{link c_f}`` ``(..., 4, 4)``: the contact frame C_f in the link frame.

        Args:
            alpha_f: ``(..., 2)`` finger-surface coordinates (surface contacts; ignored by a
                point contact, whose frame is fixed).
        """


@dataclass(frozen=True, eq=False)
class SurfaceContact(GraspContact):
    """A finger surface attached to a link, touching the object's surface; η = (α_o, α_f, ψ).

    Constructed as ``SurfaceContact(finger, model, surface, *, link=None, friction=None,
    name=None, surface_pose=I, object_chart=None)``.

    Attributes:
        surface: the finger's surface in its own frame.
        surface_pose: ``(4, 4)`` pose of the surface's frame in the link frame
            (``g_link_surface``).  Keyword only.
        object_chart: optional chart of the object's surface used for this contact's α_o (the
            same surface in the same frame, e.g. ``object_surface.second_chart()`` away from a
            pole); default: the grasp's object surface.  Keyword only.

    Raises:
        ArgumentError: ``surface`` is None or not a dexkin Surface.
        ShapeError, InvalidRotationError: ``surface_pose`` is not a rigid transform.
        NotFoundError: an unknown contact-model name.
    """

    surface: Surface
    _: KW_ONLY
    surface_pose: F = field(default_factory=lambda: np.eye(4))
    object_chart: Surface | None = None

    has_surface: ClassVar[Literal[True]] = True

    def __post_init__(self) -> None:
        super().__post_init__()
        label = self.label
        if self.surface is None:
            raise ArgumentError(f"{label}: needs a finger surface, or a point and a normal")
        if not isinstance(self.surface, Surface):
            raise ArgumentError(f"{label}: surface must be a dexkin Surface; got "
                                f"{type(self.surface).__name__}")
        object.__setattr__(self, "surface_pose",
                           se3.check_transform(self.surface_pose, f"{label}: surface_pose"))

    def frame_in_link(self, alpha_f: ArrayLike | None = None) -> F:
        """``g_{link c_f}`` ``(..., 4, 4)``: the Gauss frame at ``alpha_f (..., 2)``, in the link.

        Raises:
            ArgumentError: ``alpha_f`` is None (a surface contact's frame moves with α_f).
        """
        if alpha_f is None:
            raise ArgumentError(f"{self.label}: a surface contact's frame needs alpha_f")
        return self.surface_pose @ self.surface.contact_frame_pose(alpha_f)


@dataclass(frozen=True, eq=False)
class PointContact(GraspContact):
    """A point and a normal fixed on a link, with no surface geometry (see the module doc).

    Constructed as ``PointContact(finger, model, point, normal, *, link=None, friction=None,
    name=None, tangent=None)``.  The grasp map G and hand Jacobian J_h need only these; anything
    that needs curvature (J_c, J_oc, Montana's equations) raises :class:`MissingGeometryError`.

    Attributes:
        point: ``(3,)`` contact point in the link frame.
        normal: ``(3,)`` unit normal into the object, in the link frame (any non-zero length
            given; stored normalised).
        tangent: ``(3,)`` x axis of the contact frame in the link frame (perpendicular to the
            normal, any length; stored as a unit vector); default: the rule of
            :func:`frame_from_normal` applied to point and normal in the link frame.  Keyword
            only.
        surface: always None (a point contact has no finger surface); a class constant.
        object_chart: always None (no chart of the object either); a class constant.

    Raises:
        ArgumentError: a missing point or normal, a zero normal or tangent, a tangent not
            perpendicular to the normal.
        ShapeError: point, normal or tangent not ``(3,)`` finite reals.
        NotFoundError: an unknown contact-model name.
    """

    point: F
    normal: F
    _: KW_ONLY
    tangent: F | None = None

    has_surface: ClassVar[Literal[False]] = False
    surface: ClassVar[None] = None
    object_chart: ClassVar[None] = None

    def __post_init__(self) -> None:
        super().__post_init__()
        label = self.label
        if self.point is None or self.normal is None:
            raise ArgumentError(f"{label}: needs a finger surface, or a point and a normal")
        p = as_float_array(self.point, (3,), f"{label}: point", batch=False)
        n = as_float_array(self.normal, (3,), f"{label}: normal", batch=False)
        big = float(np.max(np.abs(n)))  # the norm as big·‖n/big‖: no overflow
        unit = n / big if big > 0 else n
        nn = big * float(np.linalg.norm(unit))
        if nn < MIN_NORMAL_NORM:
            raise ArgumentError(f"{label}: normal must be non-zero; got {n.tolist()}")
        object.__setattr__(self, "point", p)
        object.__setattr__(self, "normal", unit / np.linalg.norm(unit))
        if self.tangent is not None:
            object.__setattr__(self, "tangent", self._unit_tangent(label))

    def _unit_tangent(self, label: str) -> F:
        """The given tangent as a unit vector perpendicular to the (unit) normal."""
        t = as_float_array(cast(ArrayLike, self.tangent), (3,), f"{label}: tangent", batch=False)
        n = self.normal
        big = float(np.max(np.abs(t)))
        tt = t / big if big > 0 else t
        tn = float(np.linalg.norm(tt))
        if not big * tn >= MIN_NORMAL_NORM:
            raise ArgumentError(f"{label}: tangent must be non-zero; got {t.tolist()}")
        tt = tt / tn
        cos = float(tt @ n)
        if abs(cos) > TANGENT_TOL:
            raise ArgumentError(
                f"{label}: tangent must be perpendicular to the normal (|cos| ≤ {TANGENT_TOL:g});"
                f" got tangent {t.tolist()}, normal {n.tolist()}, cos = {cos:.3g}")
        x = tt - cos * n
        return x / np.linalg.norm(x)

    def frame_in_link(self, alpha_f: ArrayLike | None = None) -> F:
        """``g_{link c_f}`` ``(4, 4)``: the fixed contact frame (``alpha_f`` is ignored)."""
        if self.tangent is None:
            return frame_from_normal(self.point, self.normal)
        n, x = self.normal, self.tangent
        return se3.from_rotation_translation(np.stack([x, np.cross(n, x), n], axis=-1),
                                             self.point)
