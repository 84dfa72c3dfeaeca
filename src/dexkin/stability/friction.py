"""Friction models of contacts: which wrenches a contact can apply, exactly and linearized.

A contact applies a wrench ``w`` to the object in its contact frame C_f (z **into** the object,
docs/conventions.md §9), with components ordered like ``V_c``: ``(f_x, f_y, f_z, τ_x, τ_y, τ_z)``;
``f_z`` is the normal force (positive pushes on the object) and ``f_t = (f_x, f_y)`` the
tangential force.  A model keeps some of these components (its *wrench basis*, the rows of
:meth:`~dexkin.contact.ContactModel.constraint_matrix`) and bounds them:

=======================  =====================  ============================================
kind                     components             friction cone
=======================  =====================  ============================================
``frictionless``         f_z                    ``f_z ≥ 0``
``point_with_friction``  f_x, f_y, f_z          ``‖f_t‖ ≤ μ f_z`` (Coulomb)
``soft_finger``          f_x, f_y, f_z, τ_z     ``‖f_t‖ ≤ μ f_z`` and ``|τ_z| ≤ γ f_z``
``fixed``                all six                none: a weld transmits any wrench (bilateral)
=======================  =====================  ============================================

μ is dimensionless, γ (the torsional coefficient) a length.  The soft-finger cone is the
decoupled one of Murray, Li & Sastry (§5.2), the product of a Coulomb cone and a torsion cone.
Kinematic contact models map to kinds by the wrenches they transmit: ``pure_rolling`` and
``soft_finger`` → soft finger; ``rolling`` and ``point_with_friction`` → point with friction;
``general`` and ``frictionless`` → frictionless; ``fixed`` → fixed.  Any other wrench basis
(``sliding`` transmits f_z, τ_x, τ_y) has no friction model here and raises
:class:`~dexkin.exceptions.FrictionModelError`.

**Units.**  Torques are compared with forces through a characteristic length L: every function
of :mod:`dexkin.stability` works on ``(f, τ/L)``, so a torsional coefficient enters as γ/L.  The
functions of this module take the torque components and γ in whatever (consistent) unit the
caller uses.

**Linearized cones.**  The Coulomb cone is replaced by the pyramid over a regular n-gon
*inscribed* in the circle ``‖f_t‖ = μ f_z`` (an inner approximation: a grasp that is force
closure with it is force closure with the exact cone), with generators ("edges") at unit
normal force ::

    s_k = (μ cos 2πk/n, μ sin 2πk/n, 1),   k = 0, …, n − 1           (x, y, z = normal)

(the literature often writes ``(1, μ cos, μ sin)`` with the normal first; dexkin's contact frame
has the normal last).  A soft finger's pyramid is the prism over it, with the 2n generators
``(s_k, ±γ)``.  ``outer=True`` gives the circumscribed n-gon instead (μ / cos(π/n)), an outer
approximation, so that exact quantities can be bracketed.

**Enormous μ.**  As μ grows the Coulomb cone tends to the half-space ``f_z ≥ 0``; past
:data:`MU_SATURATION` (1e6, a cone within atan(1/μ) ≈ 1e-6 rad of that half-space) no
measurement of friction tells them apart, but the floating-point hulls and LPs of
:mod:`dexkin.stability` lose their accuracy (points of size μ beside points of size 1).  So every
measure of the package (force closure and its margin, ε, wrench volume; through
:attr:`ContactFrictionModel.effective_mu`) uses ``min(μ, MU_SATURATION)``: it is monotone
non-decreasing in μ and constant above the saturation.  :func:`cone_edges`,
:func:`cone_distance` and :func:`in_exact_cone` use μ as given (they are overflow-safe up to the
largest float).

**Distance to the cone boundary.**  :func:`cone_distance` is, for a wrench inside its cone, its
Euclidean distance to the cone's boundary (in the space of the transmitted components); it is the
minimum of the concave slacks ::

    normal:     f_z
    Coulomb:    (μ f_z − ‖f_t‖) / √(1 + μ²)
    torsion:    (γ f_z − |τ_z|) / √(1 + γ²)

positive strictly inside, 0 on the boundary, negative outside (where its magnitude is the
largest violation of a supporting half-space, a lower bound of the distance to the cone).  A
degenerate cone (μ = 0, or γ = 0 for a soft finger) is measured in its span: it cannot transmit
f_t (τ_z), and a non-zero f_t (τ_z) counts as a violation of size ‖f_t‖ (|τ_z|).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._validation import as_float_array, as_real_scalar, as_strict_int
from dexkin.exceptions import FrictionModelError, ShapeError
from dexkin.grasp.contacts import Friction, GraspContact

__all__ = [
    "FRICTION_KINDS",
    "MAX_CONE_EDGES",
    "MU_SATURATION",
    "WRENCH_COMPONENTS",
    "ContactFrictionModel",
    "FrictionKind",
    "FrictionSpec",
    "cone_distance",
    "cone_edges",
    "friction_models",
    "in_exact_cone",
]

F = NDArray[np.float64]

#: A friction-model kind (module doc): what a contact transmits.
FrictionKind = Literal["frictionless", "point_with_friction", "soft_finger", "fixed"]

#: The friction-model kinds, in increasing order of what they transmit.
FRICTION_KINDS: tuple[FrictionKind, ...] = ("frictionless", "point_with_friction", "soft_finger",
                                            "fixed")

#: μ above which the measures of dexkin.stability treat a contact's μ as this value (module doc):
#: the cone is then within atan(1e-6) ≈ 1e-6 rad of the half-space f_z ≥ 0, and the hulls of
#: edge wrenches of size ≤ 1e6 stay accurate to ~1e-10 in ε.
MU_SATURATION: float = 1e6

#: Most edges a linearized cone may have (a bound on the memory a request can take).
MAX_CONE_EDGES: int = 10_000

#: Names of the wrench components in the contact frame, in order (like V_c).
WRENCH_COMPONENTS: tuple[str, ...] = ("fx", "fy", "fz", "tx", "ty", "tz")

_COMPONENTS: dict[FrictionKind, tuple[int, ...]] = {
    "frictionless": (2,),
    "point_with_friction": (0, 1, 2),
    "soft_finger": (0, 1, 2, 5),
    "fixed": (0, 1, 2, 3, 4, 5),
}
_KIND_OF_COMPONENTS = {v: k for k, v in _COMPONENTS.items()}


@dataclass(frozen=True)
class ContactFrictionModel:
    """The friction model of one contact: its kind, μ and γ.

    Attributes:
        kind: one of :data:`FRICTION_KINDS`.
        mu: Coulomb coefficient μ ≥ 0 (ignored by ``frictionless`` and ``fixed``).
        torsional: torsional coefficient γ ≥ 0 of a soft finger, in length units (ignored by the
            other kinds); 0 means no torsion can be transmitted.
    """

    kind: FrictionKind
    mu: float = 0.0
    torsional: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.kind, str) or self.kind not in FRICTION_KINDS:
            raise FrictionModelError(f"unknown friction kind {self.kind!r}; expected one of "
                                     f"{list(FRICTION_KINDS)}")
        for name in ("mu", "torsional"):
            object.__setattr__(self, name, _coefficient(getattr(self, name), name))

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_contact(cls, contact: GraspContact,
                     friction: Friction | None = None) -> ContactFrictionModel:
        """The model of a grasp contact: the kind from its wrench basis, μ and γ from friction.

        Args:
            contact: the contact; its model's constraint rows give the kind (module doc).
            friction: friction data; default ``contact.friction``.  A soft finger whose
                ``torsional`` is None transmits no torsion (γ = 0).

        Raises:
            FrictionModelError: a wrench basis without a friction model, or a contact with
                friction whose friction data are missing.
        """
        H = contact.model.constraint_matrix()
        comps = tuple(int(np.argmax(row)) for row in H)
        kind = _KIND_OF_COMPONENTS.get(comps)
        if kind is None:
            names = [WRENCH_COMPONENTS[i] for i in comps]
            raise FrictionModelError(
                f"{contact.label}: contact model {contact.model.name!r} transmits the wrench "
                f"components {names}, which no friction model covers; stability analysis "
                "supports frictionless (fz), point_with_friction (fx, fy, fz), soft_finger "
                "(fx, fy, fz, tz) and fixed (all six)")
        fr = contact.friction if friction is None else friction
        if kind in ("frictionless", "fixed"):
            return cls(kind)
        if fr is None:
            raise FrictionModelError(
                f"{contact.label}: a {kind} contact (model {contact.model.name!r}) needs a "
                "friction coefficient; set GraspContact.friction or pass friction=")
        if not isinstance(fr, Friction):
            raise FrictionModelError(f"{contact.label}: friction must be a Friction; got "
                                     f"{type(fr).__name__}")
        gamma = 0.0 if (kind != "soft_finger" or fr.torsional is None) else fr.torsional
        return cls(kind, fr.mu, gamma)

    # ------------------------------------------------------------------ structure
    @property
    def components(self) -> tuple[int, ...]:
        """Indices of the transmitted components in ``(f_x, f_y, f_z, τ_x, τ_y, τ_z)``."""
        return _COMPONENTS[self.kind]

    @property
    def dim(self) -> int:
        """Number of transmitted wrench components (this contact's columns of G)."""
        return len(self.components)

    @property
    def unilateral(self) -> bool:
        """True when the contact can only push (all kinds except ``fixed``)."""
        return self.kind != "fixed"

    @property
    def torque_mask(self) -> NDArray[np.bool_]:
        """``(dim,)`` True at the torque components."""
        return np.array([c >= 3 for c in self.components])

    @property
    def effective_mu(self) -> float:
        """``min(μ, MU_SATURATION)``: the μ every measure of dexkin.stability uses (module doc)."""
        return min(self.mu, MU_SATURATION)

    def scaled_torsional(self, length: float) -> float:
        """γ / L: the torsional coefficient when torques are measured as τ / L."""
        return self.torsional / _length_value(length)

    # ------------------------------------------------------------------ cones
    def edges(self, n_edges: int = 8, *, length: float = 1.0, outer: bool = False) -> F:
        """Generators of the linearized cone, ``(n_gen, dim)``, at unit normal force.

        Torque components are in units of τ / ``length``; μ is :attr:`effective_mu`.
        ``frictionless``: the single generator (1); ``fixed``: ±e_k for the six components
        (unit force, unit scaled torque), the cone being all of R⁶.
        """
        _check_n_edges(n_edges)
        length = _length_value(length)
        if not isinstance(outer, bool | np.bool_):
            raise FrictionModelError(f"outer must be True or False; got {outer!r}")
        if self.kind == "frictionless":
            return np.ones((1, 1))
        if self.kind == "fixed":
            return np.concatenate([np.eye(6), -np.eye(6)])
        gamma = self.scaled_torsional(length) if self.kind == "soft_finger" else None
        return cone_edges(self.effective_mu, n_edges, gamma, outer=bool(outer))

    def distance(self, w: ArrayLike, *, length: float = 1.0) -> F:
        """Signed distance ``(...)`` of wrenches ``w (..., dim)`` to the exact cone's boundary.

        Torque components of ``w`` are in units of τ / ``length`` (see :func:`cone_distance`);
        μ is :attr:`effective_mu`; a ``fixed`` contact's cone is all of R⁶: +inf.
        """
        W = as_float_array(w, (self.dim,), "w")
        length = _length_value(length)
        if self.kind == "fixed":
            return np.full(W.shape[:-1], np.inf)
        if self.kind == "frictionless":
            return np.array(W[..., 0])
        gamma = self.scaled_torsional(length) if self.kind == "soft_finger" else None
        return cone_distance(W, self.effective_mu, gamma)


#: What a caller may give as friction: one Friction / ContactFrictionModel for every contact,
#: one per contact (None: the contact's own), or None (every contact's own friction).
FrictionSpec = (Friction | ContactFrictionModel | Sequence[Friction | ContactFrictionModel | None]
                | None)


def friction_models(contacts: Sequence[GraspContact],
                    friction: FrictionSpec = None) -> tuple[ContactFrictionModel, ...]:
    """Friction models of a grasp's contacts (see :meth:`ContactFrictionModel.from_contact`).

    Args:
        contacts: the contacts, in order.
        friction: None (each contact's ``friction``), a single :class:`~dexkin.grasp.Friction`
            applied to every contact (frictionless and fixed contacts ignore it), a single
            :class:`ContactFrictionModel` used for every contact as it is, or a sequence with one
            entry per contact (None: that contact's own).

    Raises:
        FrictionModelError: a sequence of the wrong length, or see ``from_contact``.
    """
    m = len(contacts)
    items: Sequence[Friction | ContactFrictionModel | None]
    if friction is None or isinstance(friction, Friction | ContactFrictionModel):
        items = [friction] * m
    elif isinstance(friction, str | bytes) or not isinstance(friction, Sequence):
        raise FrictionModelError(f"friction must be None, a Friction, a ContactFrictionModel or "
                                 f"a sequence of them (one per contact); got "
                                 f"{type(friction).__name__}")
    else:
        items = list(friction)
        if len(items) != m:
            raise FrictionModelError(f"friction needs one entry per contact ({m}); got "
                                     f"{len(items)}")
    out = []
    for c, fr in zip(contacts, items, strict=True):
        if isinstance(fr, ContactFrictionModel):
            out.append(fr)
        else:
            out.append(ContactFrictionModel.from_contact(c, fr))
    return tuple(out)


def _coefficient(value: object, name: str) -> float:
    """``value`` as a float, refusing anything but a real, finite number ≥ 0."""
    try:
        return as_real_scalar(value, name, low=0.0, error=FrictionModelError)
    except ShapeError as exc:
        raise FrictionModelError(f"{name} must be a finite number ≥ 0; got {value!r} ({exc})"
                                 ) from None


def _length_value(length: object) -> float:
    """A characteristic length: a real, finite number > 0."""
    return as_real_scalar(length, "length", low=0.0, strict=True, error=FrictionModelError)


def _check_n_edges(n_edges: object) -> int:
    """``n_edges`` as an int from 3 to :data:`MAX_CONE_EDGES`."""
    return as_strict_int(n_edges, "n_edges", low=3, high=MAX_CONE_EDGES, error=FrictionModelError)


def _check_coefficients(mu: object, torsional: object) -> tuple[float, float | None]:
    """Validated (μ, γ or None)."""
    m = _coefficient(mu, "mu")
    return m, None if torsional is None else _coefficient(torsional, "torsional")


def cone_edges(mu: float, n_edges: int, torsional: float | None = None, *,
               outer: bool = False) -> F:
    """Generators of the linearized friction cone at unit normal force (module doc).

    Args:
        mu: Coulomb coefficient μ ≥ 0.
        n_edges: number n ≥ 3 of edges of the pyramid.
        torsional: γ ≥ 0 of a soft finger (same unit as the torque components), or None for a
            point contact with friction.
        outer: the circumscribed pyramid (μ / cos(π/n)) instead of the inscribed one.

    Returns:
        ``(n, 3)`` rows ``(μ cos 2πk/n, μ sin 2πk/n, 1)``, or with ``torsional`` ``(2n, 4)`` rows
        ``(…, +γ)`` for k = 0..n−1 followed by ``(…, −γ)``.

    Raises:
        FrictionModelError: μ or γ negative, not finite or not real, n not an integer from 3 to
            :data:`MAX_CONE_EDGES`, the circumscribed radius not a finite float.
    """
    mu, torsional = _check_coefficients(mu, torsional)
    n = _check_n_edges(n_edges)
    if not isinstance(outer, bool | np.bool_):
        raise FrictionModelError(f"outer must be True or False; got {outer!r}")
    r = mu / math.cos(math.pi / n) if outer else mu
    if not math.isfinite(r):
        raise FrictionModelError(f"the circumscribed radius μ / cos(π/n) overflows for mu = "
                                 f"{mu!r}")
    th = 2 * np.pi * np.arange(n) / n
    s = np.stack([r * np.cos(th), r * np.sin(th), np.ones(n)], axis=-1)
    if torsional is None:
        return s
    tor = np.full((n, 1), float(torsional))
    return np.concatenate([np.concatenate([s, tor], axis=-1),
                           np.concatenate([s, -tor], axis=-1)])


def _slack(a: F, b: F, coef: float) -> F:
    """``(coef b − |a|)/√(1 + coef²)``, with the degenerate ``coef = 0`` measured in its span.

    For coef ≥ 1 it is evaluated as ``(b − |a|/coef)/√(1 + coef⁻²)``, which cannot overflow.
    """
    if coef >= 1:
        return (b - a / coef) / math.sqrt(1.0 + 1.0 / (coef * coef))
    if coef > 0:
        return (coef * b - a) / math.sqrt(1.0 + coef * coef)
    return np.where(a > 0, -a, np.inf)


def cone_distance(w: ArrayLike, mu: float, torsional: float | None = None) -> F:
    """Signed distance of contact wrenches to the boundary of the exact friction cone.

    Args:
        w: ``(..., 3)`` ``(f_x, f_y, f_z)``, or with ``torsional`` ``(..., 4)``
            ``(f_x, f_y, f_z, τ_z)`` (τ_z in the unit of γ).
        mu: Coulomb coefficient μ ≥ 0.
        torsional: γ ≥ 0 of a soft finger, or None (point contact with friction).

    Returns:
        ``(...)`` the minimum of the slacks of the module doc: the Euclidean distance to the
        boundary inside the cone, 0 on it, negative outside.
    """
    mu, torsional = _check_coefficients(mu, torsional)
    W = as_float_array(w, (3 if torsional is None else 4,), "w")
    fn = W[..., 2]
    d = np.minimum(fn, _slack(np.hypot(W[..., 0], W[..., 1]), fn, mu))
    if torsional is not None:
        d = np.minimum(d, _slack(np.abs(W[..., 3]), fn, torsional))
    return np.asarray(d, dtype=np.float64)


def in_exact_cone(w: ArrayLike, mu: float, torsional: float | None = None, *,
                  tol: float = 0.0) -> NDArray[np.bool_]:
    """Whether contact wrenches lie in the (closed) exact friction cone.

    ``‖f_t‖ ≤ μ f_z + tol`` and (soft finger) ``|τ_z| ≤ γ f_z + tol`` and ``f_z ≥ −tol``.

    Args:
        w: ``(..., 3)`` or, with ``torsional``, ``(..., 4)`` (see :func:`cone_distance`).
        mu: μ ≥ 0.
        torsional: γ ≥ 0, or None.
        tol: absolute tolerance (force units), ≥ 0.
    """
    mu, torsional = _check_coefficients(mu, torsional)
    tol = _coefficient(tol, "tol")
    W = as_float_array(w, (3 if torsional is None else 4,), "w")
    fn = W[..., 2]
    with np.errstate(over="ignore"):  # μ f_z may overflow to inf: then the test is true
        ok = (fn >= -tol) & (np.hypot(W[..., 0], W[..., 1]) <= mu * fn + tol)
        if torsional is not None:
            ok &= np.abs(W[..., 3]) <= torsional * fn + tol
    return np.asarray(ok)
