"""The contacts of a grasp seen from the object: frames, friction models, characteristic length.

Everything in :mod:`dexkin.stability` works on a :class:`ContactSystem`: the contact frames C_f
in the object frame, ``g_{o c_i}`` (z into the object), a friction model per contact, and a
characteristic length L.  From them:

* the grasp map ``G`` ``(..., 6, Σk_i)`` — contact wrenches (components of each contact's basis,
  in C_f) to the object wrench (force, torque) in O at O's origin; column block i is
  ``[[R_i], [p_i^ R_i]]`` on the force components and ``[[0], [R_i]]`` on the torque
  components, i.e. ``Ad_{g_{c_i o}}ᵀ B_i`` — the same G as :attr:`GraspKinematics.G
  <dexkin.grasp.GraspKinematics.G>`;
* the **scaled** grasp map ``G_s = D G D_c⁻¹``, ``D = diag(I₃, I₃/L)`` on the object wrench and
  ``D_c`` dividing the contacts' torque components by L: it maps ``(f, τ_c/L)`` to ``(F, T/L)``,
  all in force units.  Every measure is computed from G_s (and γ/L), so scaling the scene and L
  by the same factor changes no verdict and no value.

The default L (:meth:`ContactSystem.from_kinematics`, :meth:`ContactSystem.from_frames`) is the
largest distance of a contact point from the object's origin; :meth:`ContactSystem.from_surface`
uses the surface's ``length_scale`` instead, so that L does not move with the contacts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._validation import as_float_array, broadcast_batch, scaled_norm
from dexkin.exceptions import ArgumentError, FrictionModelError, ShapeError
from dexkin.grasp.contacts import frame_from_normal
from dexkin.grasp.grasp import GraspKinematics
from dexkin.lie import se3, so3
from dexkin.stability.friction import (
    ContactFrictionModel,
    FrictionSpec,
    _check_n_edges,
    friction_models,
)
from dexkin.surfaces.base import Surface

__all__ = ["ContactSystem", "frames_from_normals"]

F = NDArray[np.float64]


def frames_from_normals(points: ArrayLike, inward_normals: ArrayLike) -> F:
    """Contact frames ``(..., 4, 4)`` at ``points (..., 3)`` with z along ``inward_normals``.

    The tangent axes follow :func:`dexkin.grasp.frame_from_normal` (x = unit ``e × n`` with e the
    basis axis least aligned with n, y = z × x), batched.
    """
    p = as_float_array(points, (3,), "points")
    n = as_float_array(inward_normals, (3,), "inward_normals")
    broadcast_batch((p, 1), (n, 1), names=("points", "inward_normals"))
    if np.any(scaled_norm(n) == 0):
        raise ArgumentError("inward_normals must be non-zero")
    return frame_from_normal(p, n)  # the one rule for tangent axes


@dataclass(frozen=True, eq=False)
class ContactSystem:
    """Contact frames, friction models and characteristic length of a (batched) grasp.

    Build with :meth:`from_kinematics`, :meth:`from_frames`, :meth:`from_points` or
    :meth:`from_surface`.

    Attributes:
        frames: ``(..., m, 4, 4)`` ``g_{o c_i}``: contact frame C_f of contact i in the object
            frame (z into the object).
        friction: one :class:`~dexkin.stability.ContactFrictionModel` per contact.
        length: ``(...)`` characteristic length L (> 0) dividing torques.
    """

    frames: F
    friction: tuple[ContactFrictionModel, ...]
    length: F

    def __post_init__(self) -> None:
        frames = as_float_array(self.frames, (4, 4), "frames")
        if frames.ndim < 3:
            raise ShapeError(f"frames must have shape (..., m, 4, 4); got {frames.shape}")
        if frames.shape[-3] == 0:
            raise ShapeError(f"a ContactSystem needs at least one contact; got frames of shape "
                             f"{frames.shape}")
        if isinstance(self.friction, ContactFrictionModel) or not isinstance(
                self.friction, tuple | list):
            raise FrictionModelError(f"friction must be a tuple of ContactFrictionModel (one per "
                                     f"contact); got {type(self.friction).__name__}")
        for f in self.friction:
            if not isinstance(f, ContactFrictionModel):
                raise FrictionModelError(f"friction must be ContactFrictionModel(s); got "
                                         f"{type(f).__name__}")
        if len(self.friction) != frames.shape[-3]:
            raise FrictionModelError(f"one friction model per contact: {frames.shape[-3]} "
                                     f"contacts, {len(self.friction)} models")
        L = _check_length(self.length, frames.shape[:-3])
        object.__setattr__(self, "frames", frames)
        object.__setattr__(self, "friction", tuple(self.friction))
        object.__setattr__(self, "length", L)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_frames(cls, frames: ArrayLike, friction: ContactFrictionModel
                    | list[ContactFrictionModel] | tuple[ContactFrictionModel, ...],
                    length: float | ArrayLike | None = None) -> ContactSystem:
        """From contact frames ``(..., m, 4, 4)`` in the object frame and friction models.

        Args:
            frames: ``g_{o c_i}``, z into the object.
            friction: one model for all contacts, or one per contact.
            length: L (scalar or ``(...)``); default the largest ‖p_i‖ per batch item.

        Raises:
            ArgumentError: the default L is 0 (every contact at the object origin): give length.
        """
        g = se3.check_transform(frames, "frames")
        if g.ndim < 3:
            raise ShapeError(f"frames must have shape (..., m, 4, 4); got {g.shape}")
        m = g.shape[-3]
        if isinstance(friction, ContactFrictionModel):
            models: tuple[ContactFrictionModel, ...] = tuple([friction] * m)
        elif isinstance(friction, tuple | list):
            models = tuple(friction)
        else:
            raise FrictionModelError(f"friction must be a ContactFrictionModel or one per "
                                     f"contact; got {type(friction).__name__}")
        for f in models:
            if not isinstance(f, ContactFrictionModel):
                raise FrictionModelError(f"friction must be ContactFrictionModel(s); got "
                                         f"{type(f).__name__}")
        return cls(g, models, _length(g, length))

    @classmethod
    def from_points(cls, points: ArrayLike, inward_normals: ArrayLike,
                    friction: ContactFrictionModel | list[ContactFrictionModel]
                    | tuple[ContactFrictionModel, ...],
                    length: float | ArrayLike | None = None) -> ContactSystem:
        """From contact points ``(..., m, 3)`` and normals into the object ``(..., m, 3)``.

        Both in the object frame; the tangent axes are those of :func:`frames_from_normals`.
        """
        return cls.from_frames(frames_from_normals(points, inward_normals), friction, length)

    @classmethod
    def from_kinematics(cls, kin: GraspKinematics, friction: FrictionSpec = None,
                        length: float | ArrayLike | None = None) -> ContactSystem:
        """The contacts of a grasp at its state (``g_{o c_i} = g_{l_i o}⁻¹ g_{l_i c_i}``).

        Args:
            kin: the grasp's matrices (possibly batched).
            friction: see :func:`~dexkin.stability.friction_models`.
            length: L; default the largest distance of a contact point from the object origin.
        """
        if not isinstance(kin, GraspKinematics):
            raise ArgumentError(f"expected GraspKinematics; got {type(kin).__name__}")
        models = friction_models(kin.grasp.contacts, friction)
        frames = se3.inverse(kin.g_link_obj) @ kin.g_link_contact
        return cls(frames, models, _length(frames, length))

    @classmethod
    def from_surface(cls, surface: Surface, alphas: ArrayLike,
                     friction: ContactFrictionModel | list[ContactFrictionModel]
                     | tuple[ContactFrictionModel, ...], *,
                     psi: ArrayLike | None = None, length: float | None = None,
                     surface_pose: ArrayLike | None = None) -> ContactSystem:
        """Contacts at chart coordinates ``alphas (..., m, 2)`` of the object's surface.

        The frame of contact i is the finger's contact frame of docs/conventions.md §4 at
        ``α_o = alphas[..., i, :]``: origin ``c(α_o)``, ``R = R_{o c_o}(α_o) blockdiag(R_ψ, −1)``
        (z = −z_o, into the object).

        Args:
            surface: the object's surface.
            alphas: ``(..., m, 2)`` chart coordinates α_o of the contacts.
            friction: one model for all, or one per contact.
            psi: ``(..., m)`` angles ψ of the tangent axes (default 0); symmetric cones make
                every exact measure independent of ψ.
            length: L; default ``surface.length_scale`` (independent of the contacts).
            surface_pose: ``(4, 4)`` pose of the surface's frame in the object frame.
        """
        if not isinstance(surface, Surface):
            raise ArgumentError(f"surface must be a dexkin Surface; got {type(surface).__name__}")
        a = as_float_array(alphas, (2,), "alphas")
        if a.ndim < 2:
            raise ShapeError(f"alphas must have shape (..., m, 2); got {a.shape}")
        geo = surface.geometry(a, "alphas")
        S = _psi_rotation(a.shape[:-1], psi)
        g = se3.from_rotation_translation(geo.frame @ S, geo.point)
        if surface_pose is not None:
            g = se3.check_transform(surface_pose, "surface_pose") @ g
        L = surface.length_scale if length is None else length
        return cls.from_frames(g, friction, L)

    # ------------------------------------------------------------------ structure
    @property
    def m(self) -> int:
        """Number of contacts."""
        return len(self.friction)

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Leading batch axes."""
        return tuple(self.frames.shape[:-3])

    @property
    def dims(self) -> tuple[int, ...]:
        """Wrench components per contact (columns of G)."""
        return tuple(f.dim for f in self.friction)

    @property
    def column_slices(self) -> tuple[slice, ...]:
        """Columns of G belonging to each contact."""
        off = np.cumsum((0,) + self.dims)
        return tuple(slice(int(off[i]), int(off[i + 1])) for i in range(self.m))

    @property
    def points(self) -> F:
        """``(..., m, 3)`` contact points in the object frame."""
        return np.array(self.frames[..., :3, 3])

    @property
    def inward_normals(self) -> F:
        """``(..., m, 3)`` contact normals into the object, in the object frame."""
        return np.array(self.frames[..., :3, 2])

    def item(self, index: tuple[int, ...]) -> ContactSystem:
        """The unbatched system of one batch item."""
        return ContactSystem(self.frames[index], self.friction,
                             np.asarray(np.broadcast_to(self.length, self.batch_shape)[index]))

    def frictionless(self) -> ContactSystem:
        """The same contacts, all frictionless (normal forces only): for form closure."""
        return ContactSystem(self.frames, tuple(ContactFrictionModel("frictionless")
                                                for _ in self.friction), self.length)

    # ------------------------------------------------------------------ matrices
    def grasp_map(self) -> F:
        """``(..., 6, Σk_i)`` G in physical units (module doc)."""
        return _grasp_map(self.frames, self.friction, None)

    def scaled_grasp_map(self) -> F:
        """``(..., 6, Σk_i)`` G_s: ``(f, τ_c/L) → (F, T/L)`` (module doc)."""
        return _grasp_map(self.frames, self.friction, np.asarray(self.length))

    def effective_columns(self) -> NDArray[np.bool_]:
        """``(Σk_i,)`` False at components a degenerate cone cannot transmit.

        The tangential forces of a contact with μ = 0 and the torsion of a soft finger with
        γ = 0: their columns are in G, but no force in the cone uses them, so force closure
        needs ``rank G = 6`` without them.
        """
        out = []
        for f in self.friction:
            keep = np.ones(f.dim, dtype=bool)
            if f.kind in ("point_with_friction", "soft_finger") and f.mu == 0:
                keep[:2] = False
            if f.kind == "soft_finger" and f.torsional == 0:
                keep[3] = False
            out.append(keep)
        return np.concatenate(out)

    def column_scale(self) -> F:
        """``(..., Σk_i)`` D_c⁻¹'s diagonal: 1 on force components, L on torque components.

        A contact wrench λ in physical units is ``column_scale() * λ_s`` for λ_s in scaled ones.
        """
        mask = np.concatenate([f.torque_mask for f in self.friction])
        L = np.asarray(self.length)[..., None]
        return np.where(mask, L, 1.0) * np.ones(self.batch_shape + mask.shape)

    def edge_wrenches(self, n_edges: int = 8, *, outer: bool = False) -> list[F]:
        """Per contact, ``(..., n_gen_i, 6)`` scaled object wrenches of its cone's generators.

        Each is ``G_s`` (contact i's block) times a generator of
        :meth:`ContactFrictionModel.edges` at unit normal force, with torsion γ/L.
        """
        n_edges = _check_n_edges(n_edges)
        if not isinstance(outer, bool | np.bool_):
            raise ArgumentError(f"outer must be True or False; got {outer!r}")
        Gs = self.scaled_grasp_map()
        out = []
        L = np.asarray(self.length)
        for f, sl in zip(self.friction, self.column_slices, strict=True):
            if f.kind == "soft_finger":
                # The generators depend on γ/L, which may differ between batch items.
                base = f.edges(n_edges, length=1.0, outer=outer)
                E = np.broadcast_to(base, L.shape + base.shape).copy()
                E[..., 3] = np.sign(base[:, 3]) * f.torsional / L[..., None]
                out.append(np.einsum("...ij,...kj->...ki", Gs[..., :, sl], E))
            else:
                E = f.edges(n_edges, outer=outer)
                out.append(np.einsum("...ij,kj->...ki", Gs[..., :, sl], E))
        return out


def _psi_rotation(shape: tuple[int, ...], psi: ArrayLike | None) -> F:
    """``blockdiag(R_ψ, −1)`` ``(*shape, 3, 3)``: C_o axes → C_f axes (docs/conventions.md §4).

    ``psi`` must broadcast to ``shape`` (the contacts' batch and count ``(..., m)``).
    """
    if psi is None:
        ps = np.zeros(shape)
    else:
        p = as_float_array(psi, (), "psi")
        try:
            if np.broadcast_shapes(p.shape, shape) != tuple(shape):
                raise ValueError
        except ValueError:
            raise ShapeError(f"psi must broadcast to the contacts' shape {tuple(shape)} (one "
                             f"angle per contact); got shape {p.shape}") from None
        ps = np.broadcast_to(p, shape)
    c, s = np.cos(ps), np.sin(ps)
    S = np.zeros(shape + (3, 3))
    S[..., 0, 0], S[..., 0, 1] = c, -s
    S[..., 1, 0], S[..., 1, 1] = -s, -c
    S[..., 2, 2] = -1.0
    return S


def _check_length(length: object, batch: tuple[int, ...]) -> F:
    """A characteristic length ``(...)``: real, finite, > 0, broadcasting to ``batch``."""
    if isinstance(length, bool | np.bool_ | str | bytes) or length is None:
        raise ShapeError(f"length must be a finite real number > 0 (or one per batch item); "
                         f"got {length!r}")
    L = as_float_array(length, (), "length")  # type: ignore[arg-type]
    try:
        if np.broadcast_shapes(L.shape, batch) != tuple(batch):
            raise ValueError
    except ValueError:
        raise ShapeError(f"length must be a scalar or broadcast to the batch shape {batch}; got "
                         f"shape {L.shape}") from None
    if not np.all(L > 0):
        raise ArgumentError(f"length must be finite and > 0; got {L.tolist()}")
    return np.array(np.broadcast_to(L, batch))


def _length(frames: F, length: float | ArrayLike | None) -> F:
    if length is not None:
        return _check_length(length, frames.shape[:-3])
    if frames.shape[-3] == 0:
        raise ShapeError(f"a ContactSystem needs at least one contact; got frames of shape "
                         f"{frames.shape}")
    L = np.max(scaled_norm(frames[..., :3, 3]), axis=-1)
    if not np.all(np.isfinite(L)):
        raise ArgumentError("the contact points' distances from the object origin overflow the "
                            "float range; give smaller coordinates (or a smaller unit)")
    if np.any(L <= 0):
        raise ArgumentError("every contact point is at the object origin, so the default "
                            "characteristic length (the largest distance of a contact point from "
                            "the origin) is 0; give length=")
    return np.asarray(L)


def _grasp_map(frames: F, models: tuple[ContactFrictionModel, ...], L: F | None) -> F:
    """G (L None) or G_s; see the module docstring."""
    R = frames[..., :3, :3]
    p = frames[..., :3, 3]
    blocks = []
    for i, f in enumerate(models):
        Ri = R[..., i, :, :]
        pi_hat = so3.hat(p[..., i, :])
        top = np.concatenate([Ri, np.zeros_like(Ri)], axis=-1)  # force rows
        bottom = np.concatenate([pi_hat @ Ri, Ri], axis=-1)  # torque rows
        if L is not None:
            bottom = np.concatenate([bottom[..., :3] / L[..., None, None], bottom[..., 3:]],
                                    axis=-1)
        full = np.concatenate([top, bottom], axis=-2)  # (..., 6, 6) = Ad_{g_co}ᵀ
        blocks.append(full[..., :, list(f.components)])
    return np.concatenate(blocks, axis=-1)
