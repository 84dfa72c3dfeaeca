"""Contact models as the physical constraints of eq. (1): ``η̇ = J_gc(η) η̇_gc``.

A contact model says which components of the relative velocity
``V_c = (v_x, v_y, v_z, ω_x, ω_y, ω_z)`` may be non-zero (v_z is always 0: contact is kept) and
chooses free parameters η̇_gc for the admissible contact coordinate velocities.

| model | free V_c components | η̇_gc | dim |
|---|---|---|---|
| ``pure_rolling`` | ω_x, ω_y | α̇_o | 2 |
| ``rolling`` (rolling with spin) | ω_x, ω_y, ω_z | (α̇_o, ω_z) | 3 |
| ``sliding`` (sliding without rolling) | v_x, v_y, ω_z | (v_x, v_y, ω_z) | 3 |
| ``general`` | v_x, v_y, ω_x, ω_y, ω_z | η̇ | 5 |
| ``fixed`` | none | () | 0 |

The classic grasp-analysis names are the same constraints seen from the wrenches a contact
transmits (the rows of :meth:`ContactModel.constraint_matrix` are the wrench basis Bᵀ):
``frictionless`` = ``general`` (transmits f_z), ``point_with_friction`` = ``rolling``
(f_x, f_y, f_z), ``soft_finger`` = ``pure_rolling`` (f_x, f_y, f_z, τ_z).

Pure rolling is eq. (2): ``η̇ = [I; J_roll] α̇_o`` with
``J_roll = [M_f⁻¹ R_ψ M_o; (T_f R_ψ + T_o) M_o]``, which needs no curvature and so is never
singular.  ``sliding`` and user models built with
:meth:`ContactModel.from_free_velocities` go through Montana's equations and raise
:class:`~dexkin.exceptions.SingularContactError` where those are singular.

Add a model by subclassing :class:`ContactModel` or with :meth:`ContactModel.from_free_velocities`,
and make it known by name with :func:`register_contact_model`.

Each model computes J_gc from the contact geometry in one place,
:meth:`ContactModel.jacobian_from_geometry` (batched over any leading axes);
:meth:`ContactModel.jacobian` evaluates the pair's geometry and calls it, and the batched grasp
kinematics (:mod:`dexkin.grasp.batched`) calls it on many contacts at once.  The class attribute
:attr:`ContactModel.jgc_kind` names the formula (the compiled kernel of :mod:`dexkin.fast`
evaluates the built-in ones); a subclass that overrides ``jacobian`` or
``jacobian_from_geometry`` without declaring its own ``jgc_kind`` is ``"custom"``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._validation import as_float_array, broadcast_batch, guard_numerics
from dexkin.contact.montana import montana_matrix, montana_matrix_from_geometry
from dexkin.contact.pair import ContactGeometry, ContactPair
from dexkin.exceptions import ArgumentError, NotFoundError

__all__ = [
    "CONTACT_MODELS",
    "JGC_KINDS",
    "VELOCITY_COMPONENTS",
    "ContactModel",
    "FixedContact",
    "Frictionless",
    "GeneralContact",
    "JgcKind",
    "PointWithFriction",
    "PureRolling",
    "Rolling",
    "Sliding",
    "SoftFinger",
    "VelocityConstraintModel",
    "get_contact_model",
    "register_contact_model",
]

F = NDArray[np.float64]

#: Names of the components of V_c, in order.
VELOCITY_COMPONENTS: tuple[str, ...] = ("vx", "vy", "vz", "wx", "wy", "wz")

#: How a model computes J_gc (:attr:`ContactModel.jgc_kind`): ``pure_rolling`` (eq. 2),
#: ``rolling`` (eq. 2 and the spin column), ``identity`` (I₅), ``empty`` (no columns),
#: ``montana`` (columns of Montana's matrix) or ``custom`` (the model's own ``jacobian``).
JgcKind = Literal["pure_rolling", "rolling", "identity", "empty", "montana", "custom"]

#: The J_gc kinds in code order (a kind's code is its index; dexkin.grasp.layout).
JGC_KINDS: tuple[JgcKind, ...] = ("pure_rolling", "rolling", "identity", "empty", "montana",
                                  "custom")


class ContactModel(ABC):
    """A contact model: the map ``J_gc(η)`` ``(..., 5, dim)`` of eq. (1).

    Attributes:
        name: the model's name (used in scenario files).
        parameter_names: names of the η̇_gc components, ``len == dim``.
        free_velocities: the V_c components the model leaves free (all others are 0).
    """

    name: str = ""
    parameter_names: tuple[str, ...] = ()
    free_velocities: tuple[str, ...] = ()
    #: The formula of J_gc (:data:`JgcKind`); ``"custom"`` for a model with its own jacobian.
    jgc_kind: ClassVar[JgcKind] = "custom"

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        # A subclass with its own J_gc is "custom" unless it says which formula it is.
        overrides = "jacobian" in cls.__dict__ or "jacobian_from_geometry" in cls.__dict__
        if overrides and "jgc_kind" not in cls.__dict__:
            cls.jgc_kind = "custom"

    @property
    def dim(self) -> int:
        """The dimension of η̇_gc: the model's contribution to CDOF (eq. 11)."""
        return len(self.parameter_names)

    @abstractmethod
    def jacobian(self, pair: ContactPair, eta: ArrayLike) -> F:
        """``J_gc(η)`` ``(..., 5, dim)``."""

    def jacobian_from_geometry(self, cg: ContactGeometry, pair: ContactPair | None) -> F:
        """``J_gc`` ``(..., 5, dim)`` from the contact geometry ``cg`` (at ``cg.eta``).

        The built-in models compute it from ``cg`` alone (``pair`` may be None, except for
        ``montana`` models, whose singularity test uses the pair's length scales); this
        default, for models with their own :meth:`jacobian`, calls ``jacobian(pair, cg.eta)``.
        """
        if pair is None:
            raise ArgumentError(f"{self!r}: a custom contact model's J_gc needs the contact "
                                "pair")
        return self.jacobian(pair, cg.eta)

    @guard_numerics
    def eta_dot(self, pair: ContactPair, eta: ArrayLike, eta_gc: ArrayLike) -> F:
        """``η̇ = J_gc(η) η̇_gc`` ``(..., 5)``."""
        e = as_float_array(eta, (5,), "eta")
        g = as_float_array(eta_gc, (self.dim,), "eta_gc")
        broadcast_batch((e, 1), (g, 1), names=("eta", "eta_gc"))
        return np.einsum("...ij,...j->...i", self.jacobian(pair, e), g)

    def constraint_matrix(self) -> F:
        """Rows ``(6 − len(free), 6)`` selecting the V_c components the model holds at zero.

        Its transpose is the wrench basis B_c of the contact (Murray–Li–Sastry): the wrenches
        the contact transmits are exactly those that do no work on the free motions.
        """
        keep = [i for i, n in enumerate(VELOCITY_COMPONENTS) if n not in self.free_velocities]
        return np.eye(6)[keep]

    @staticmethod
    def from_free_velocities(name: str, free: tuple[str, ...]) -> VelocityConstraintModel:
        """A model whose η̇_gc are the listed V_c components, through Montana's equations."""
        return VelocityConstraintModel(name, free)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, dim={self.dim})"


class PureRolling(ContactModel):
    """Pure rolling (eq. 2): v = 0, ω_z = 0; η̇_gc = α̇_o."""

    name = "pure_rolling"
    parameter_names: tuple[str, ...] = ("du_o", "dv_o")
    free_velocities: tuple[str, ...] = ("wx", "wy")
    jgc_kind: ClassVar[JgcKind] = "pure_rolling"

    @guard_numerics
    def jacobian(self, pair: ContactPair, eta: ArrayLike) -> F:
        """``[I; M_f⁻¹ R_ψ M_o; (T_f R_ψ + T_o) M_o]`` (:meth:`jacobian_from_geometry`)."""
        return self.jacobian_from_geometry(pair.geometry(eta), pair)

    def jacobian_from_geometry(self, cg: ContactGeometry, pair: ContactPair | None = None) -> F:
        """``[I; M_f⁻¹ R_ψ M_o; (T_f R_ψ + T_o) M_o]`` ``(..., 5, 2)`` (eq. 2)."""
        Mo = cg.obj.metric
        J = np.zeros(cg.eta.shape[:-1] + (5, 2))
        J[..., 0:2, :] = np.eye(2)
        J[..., 2:4, :] = np.linalg.solve(cg.fin.metric, cg.R_psi @ Mo)
        row = (np.einsum("...i,...ij->...j", cg.fin.torsion, cg.R_psi) + cg.obj.torsion)
        J[..., 4, :] = np.einsum("...i,...ij->...j", row, Mo)
        return J


class Rolling(PureRolling):
    """Rolling with spin: v = 0, ω_z free; η̇_gc = (α̇_o, ω_z)."""

    name = "rolling"
    parameter_names: tuple[str, ...] = ("du_o", "dv_o", "wz")
    free_velocities: tuple[str, ...] = ("wx", "wy", "wz")
    jgc_kind: ClassVar[JgcKind] = "rolling"

    def jacobian_from_geometry(self, cg: ContactGeometry, pair: ContactPair | None = None) -> F:
        """Pure rolling's columns plus ``e_5`` for the spin, ``(..., 5, 3)``."""
        Jp = super().jacobian_from_geometry(cg, pair)
        J = np.zeros(Jp.shape[:-1] + (3,))
        J[..., :2] = Jp
        J[..., 4, 2] = 1.0
        return J


class SoftFinger(PureRolling):
    """Soft finger: transmits f_x, f_y, f_z, τ_z; kinematically, pure rolling."""

    name = "soft_finger"


class PointWithFriction(Rolling):
    """Point contact with friction: transmits f_x, f_y, f_z; kinematically, rolling with spin."""

    name = "point_with_friction"


class GeneralContact(ContactModel):
    """General contact: every η̇ admissible, ``J_gc = I₅``."""

    name = "general"
    parameter_names = ("du_o", "dv_o", "du_f", "dv_f", "dpsi")
    free_velocities = ("vx", "vy", "wx", "wy", "wz")
    jgc_kind: ClassVar[JgcKind] = "identity"

    @guard_numerics
    def jacobian(self, pair: ContactPair, eta: ArrayLike) -> F:
        """``I₅`` broadcast over the batch (the coordinates validated against the charts)."""
        e = as_float_array(eta, (5,), "eta")
        return self.jacobian_from_geometry(pair.geometry(e), pair)

    def jacobian_from_geometry(self, cg: ContactGeometry, pair: ContactPair | None = None) -> F:
        """``I₅`` ``(..., 5, 5)``."""
        return np.broadcast_to(np.eye(5), cg.eta.shape[:-1] + (5, 5)).copy()


class Frictionless(GeneralContact):
    """Frictionless point contact: transmits f_z only; kinematically, a general contact."""

    name = "frictionless"


class FixedContact(ContactModel):
    """Fixed (welded) contact: ``η̇ = 0``; J_gc is ``(..., 5, 0)``."""

    name = "fixed"
    parameter_names = ()
    free_velocities = ()
    jgc_kind: ClassVar[JgcKind] = "empty"

    @guard_numerics
    def jacobian(self, pair: ContactPair, eta: ArrayLike) -> F:
        """An empty ``(..., 5, 0)`` array (η needs no geometry here: only its shape is checked)."""
        e = as_float_array(eta, (5,), "eta")
        return np.zeros(e.shape[:-1] + (5, 0))

    def jacobian_from_geometry(self, cg: ContactGeometry, pair: ContactPair | None = None) -> F:
        """An empty ``(..., 5, 0)`` array."""
        return np.zeros(cg.eta.shape[:-1] + (5, 0))


class VelocityConstraintModel(ContactModel):
    """A model whose η̇_gc are chosen components of V_c, mapped by Montana's equations.

    Args:
        name: the model's name.
        free: V_c components left free, a subset of ``("vx", "vy", "wx", "wy", "wz")``.
    """

    jgc_kind: ClassVar[JgcKind] = "montana"

    def __init__(self, name: str, free: tuple[str, ...]) -> None:
        allowed = ("vx", "vy", "wx", "wy", "wz")
        if not isinstance(name, str) or not name:
            raise ArgumentError(f"a contact model's name must be a non-empty string; got {name!r}")
        if isinstance(free, str) or not isinstance(free, (tuple, list)):
            raise ArgumentError(f"free velocity components must be a tuple of names from "
                              f"{allowed}; got {free!r:.80}")
        bad = [f for f in free if not isinstance(f, str) or f not in allowed]
        if bad or len(set(free)) != len(free):
            raise ArgumentError(
                f"free velocity components must be distinct names from {allowed}; got {free!r}")
        self.name = str(name)
        self.free_velocities = tuple(free)
        self.parameter_names = tuple(free)
        self._cols = [VELOCITY_COMPONENTS.index(f) for f in free]

    @guard_numerics
    def jacobian(self, pair: ContactPair, eta: ArrayLike) -> F:
        """Columns of Montana's matrix for the free components."""
        return montana_matrix(pair, eta)[..., :, self._cols]

    def jacobian_from_geometry(self, cg: ContactGeometry, pair: ContactPair | None) -> F:
        """Columns of Montana's matrix (from ``cg``) for the free components.

        Raises:
            ArgumentError: ``pair`` is None (the singularity test needs its length scales).
            SingularContactError: where Montana's equations are singular.
        """
        if pair is None:
            raise ArgumentError(f"{self!r}: Montana's J_gc needs the contact pair (its length "
                                "scales set the singularity test)")
        return montana_matrix_from_geometry(pair, cg)[..., :, self._cols]


class Sliding(VelocityConstraintModel):
    """Sliding without rolling: ω_x = ω_y = 0; η̇_gc = (v_x, v_y, ω_z)."""

    def __init__(self) -> None:
        super().__init__("sliding", ("vx", "vy", "wz"))


#: The models known by name.
CONTACT_MODELS: dict[str, ContactModel] = {}


def register_contact_model(model: ContactModel, *, replace: bool = False) -> None:
    """Make ``model`` known to :func:`get_contact_model` by its name.

    Raises:
        ArgumentError: when the name is taken and ``replace`` is False, or ``model`` is not a
            ContactModel.
    """
    if not isinstance(model, ContactModel):
        raise ArgumentError(f"register_contact_model needs a ContactModel; got "
                          f"{type(model).__name__}")
    if model.name in CONTACT_MODELS and not replace:
        raise ArgumentError(f"a contact model named {model.name!r} exists; pass replace=True")
    CONTACT_MODELS[model.name] = model


def get_contact_model(name: str | ContactModel) -> ContactModel:
    """The model of that name (a model is returned as is).

    Raises:
        NotFoundError: for an unknown name, listing the known ones.
        ArgumentError: for something that is neither a name nor a model.
    """
    if isinstance(name, ContactModel):
        return name
    if not isinstance(name, str):
        raise ArgumentError(f"a contact model is a ContactModel or one of the names "
                          f"{', '.join(sorted(CONTACT_MODELS))}; got {type(name).__name__} "
                          f"{name!r:.80}")
    try:
        return CONTACT_MODELS[name]
    except KeyError:
        raise NotFoundError(
            f"unknown contact model {name!r}; known models: {', '.join(sorted(CONTACT_MODELS))}"
        ) from None


for _m in (PureRolling(), Rolling(), Sliding(), GeneralContact(), FixedContact(), SoftFinger(),
           PointWithFriction(), Frictionless()):
    register_contact_model(_m)
