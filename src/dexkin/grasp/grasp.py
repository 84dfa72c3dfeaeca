"""A grasp: fingers on a palm, an object, contacts; its state (θ, g_po, η) and its matrices.

The matrices of sections 2.2–2.3 of the paper, for m contacts and n finger velocity inputs
(free fingertips count 6, their body twist):

* ``J_f`` ``(6m, n)`` (eq. 10): row block i is the body Jacobian ``J_{p l_i}`` of the link l_i
  that carries contact i, in that finger's columns.  (The paper has one contact per finger, so
  J_f is block diagonal there; with several contacts on one finger the finger's columns repeat.)
* ``J_oc`` ``(6m, 6 + CDOF)`` (eq. 10): row block i is
  ``[Ad_{g_{l_i o}}, …, −Ad_{g_{l_i o}} J̃_{c_i}, …]`` with ``J̃_c = J_c J_gc`` (eq. 7), so
  that ``J_oc Ṽ_oc = J_f θ̇`` with ``Ṽ_oc = (V^b_po, η̇_gc1, …, η̇_gcm)``.
* ``G`` ``(6, Σk_i)`` and ``J_h`` ``(Σk_i, n)`` (eq. 12): with ``H_i`` the constraint rows of
  contact i's model (``ContactModel.constraint_matrix``, the transposed wrench basis),
  ``Gᵀ`` rows ``H_i Ad_{g_{c_i o}}`` and ``J_h`` rows ``H_i Ad_{g_{l_i c_i}}⁻¹ J_{p l_i}``.
  Multiplying row block i of eq. (10) by ``H_i Ad_{g_{c_i l_i}}`` removes the contact
  velocities (``H_i V_c = 0`` is the model) and gives ``Gᵀ V^b_po = J_h θ̇``.
  G maps contact wrenches, in the contact frames C_f (z into the object), to the object wrench
  in the object frame, ordered (force, torque) like twists.
* ``J_d`` ``(6 + 5m, 6 + CDOF)`` (eq. 24): ``blockdiag(I₆, J_gc1, …, J_gcm)``.

Row and column order follows the order of fingers, joints and contacts given to :class:`Grasp`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import CLOSURE_TOL
from dexkin._validation import (
    as_float,
    as_float_array,
    as_int,
    broadcast_batch,
    guard_numerics,
)
from dexkin.contact.location import locate_contact
from dexkin.contact.montana import contact_jacobian
from dexkin.contact.pair import ContactPair
from dexkin.exceptions import ClosureError, DexkinError, MissingGeometryError, ShapeError
from dexkin.fingers import Finger, FreeFinger, SerialChain
from dexkin.fingers.ik import inverse_kinematics
from dexkin.grasp.contacts import GraspContact
from dexkin.lie import se3
from dexkin.surfaces.base import Surface

__all__ = ["Grasp", "GraspKinematics", "GraspState"]

F = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class GraspState:
    """A configuration (θ, g_po, η) of a grasp, batched over leading axes.

    Attributes:
        object_pose: ``(..., 4, 4)`` g_po, the object in the palm frame.
        finger_configs: one array per finger, in the grasp's finger order: joint angles
            ``(..., n_i)`` of a chain, the pose ``(..., 4, 4)`` g_pf of a free fingertip.
        eta: ``(..., m, 5)`` contact coordinates, in contact order (rows of point contacts are
            not used and are zero).
    """

    object_pose: F
    finger_configs: tuple[F, ...]
    eta: F

    def __post_init__(self) -> None:
        # Real finite arrays; object_pose and eta broadcast to one batch.
        g = as_float_array(self.object_pose, (4, 4), "object_pose")
        e = as_float_array(self.eta, (5,), "eta")
        if e.ndim < 2:
            raise ShapeError(f"eta must have shape (..., m, 5); got shape {e.shape}")
        if not isinstance(self.finger_configs, (tuple, list)):
            raise ShapeError(f"finger_configs must be a tuple of arrays (one per finger); got "
                             f"{type(self.finger_configs).__name__}")
        configs = tuple(as_float_array(c, (), f"finger_configs[{i}]")
                        for i, c in enumerate(self.finger_configs))
        batch = broadcast_batch((g, 2), (e, 2), names=("object_pose", "eta"))
        object.__setattr__(self, "object_pose",
                           g if g.shape[:-2] == batch else np.broadcast_to(g, batch + (4, 4)))
        object.__setattr__(self, "eta",
                           e if e.shape[:-2] == batch else np.broadcast_to(e, batch + e.shape[-2:]))
        object.__setattr__(self, "finger_configs", configs)

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Leading batch axes."""
        return tuple(self.object_pose.shape[:-2])

    def joint_angles(self) -> F:
        """All chain fingers' joint angles concatenated, ``(..., Σ n_chain)``."""
        parts = [c for c in self.finger_configs if c.shape[-2:] != (4, 4) or c.ndim == 1]
        if not parts:
            return np.zeros(self.batch_shape + (0,))
        return np.concatenate([np.broadcast_to(p, self.batch_shape + p.shape[-1:])
                               for p in parts], axis=-1)


class Grasp:
    """Fingers mounted on a palm, an object, and the contacts between them.

    Args:
        fingers: the fingers, in order (names must be unique).
        contacts: the contacts, in order.
        object_surface: the object's surface (in the object frame, after ``object_surface_pose``);
            needed by surface contacts.
        object_surface_pose: ``(4, 4)`` pose of the surface's frame in the object frame.

    Raises:
        DexkinError: unknown finger names, bad links, surface contacts without an object surface.
    """

    def __init__(self, fingers: Sequence[Finger], contacts: Sequence[GraspContact],
                 object_surface: Surface | None = None,
                 object_surface_pose: ArrayLike | None = None) -> None:
        self.fingers = tuple(fingers)
        self.contacts = tuple(contacts)
        names = [f.name for f in self.fingers]
        if len(set(names)) != len(names):
            raise DexkinError(f"finger names must be unique; got {names}")
        self._index = {n: i for i, n in enumerate(names)}
        if not self.contacts:
            raise DexkinError("a grasp needs at least one contact")
        self.object_surface = object_surface
        self.object_surface_pose = se3.check_transform(
            np.eye(4) if object_surface_pose is None else object_surface_pose,
            "object_surface_pose")
        offsets = np.cumsum([0] + [f.dof for f in self.fingers])
        self._cols = {f.name: slice(int(offsets[i]), int(offsets[i + 1]))
                      for i, f in enumerate(self.fingers)}
        for k, c in enumerate(self.contacts):
            if c.finger not in self._index:
                raise DexkinError(f"contact {k} ({c.label}) names finger {c.finger!r}; known "
                                  f"fingers: {names}")
            fin = self.fingers[self._index[c.finger]]
            if isinstance(fin, SerialChain):
                fin.link_frame_at_zero(c.link)  # validates the link number
            elif c.link not in (None, 1):
                raise DexkinError(f"contact {k} ({c.label}): a free fingertip has one link "
                                  f"(None or 1); got link {c.link!r}")
            if c.has_surface and object_surface is None:
                raise DexkinError(f"contact {k} ({c.label}) is a surface contact but the object "
                                  "has no surface")

    # ------------------------------------------------------------------ sizes
    @property
    def m(self) -> int:
        """Number of contacts."""
        return len(self.contacts)

    @property
    def n(self) -> int:
        """Number of finger velocity inputs (joints; 6 per free fingertip)."""
        return int(sum(f.dof for f in self.fingers))

    @property
    def cdof(self) -> int:
        """CDOF of eq. (11): Σ dim η̇_gc over the contacts."""
        return int(sum(c.model.dim for c in self.contacts))

    @property
    def wrench_dims(self) -> tuple[int, ...]:
        """Number of wrench components each contact transmits (columns of G)."""
        return tuple(6 - len(c.model.free_velocities) for c in self.contacts)

    def finger(self, name: str) -> Finger:
        """The finger of that name."""
        try:
            return self.fingers[self._index[name]]
        except KeyError:
            raise DexkinError(f"no finger named {name!r}; known: {list(self._index)}") from None

    def columns(self, name: str) -> slice:
        """Columns of J_f / J_h (entries of θ̇) belonging to a finger."""
        self.finger(name)
        return self._cols[name]

    def pair(self, k: int) -> ContactPair:
        """The ContactPair (object surface, finger surface) of surface contact k."""
        c = self.contacts[as_int(k, "contact index k", minimum=0, maximum=self.m - 1)]
        if c.surface is None or self.object_surface is None:
            raise MissingGeometryError(
                f"contact {k} ({c.label}) is a point contact: it has no surface geometry")
        return ContactPair(c.object_chart or self.object_surface, c.surface)

    def with_charts(self, k: int, *, object_chart: Surface | None = None,
                    finger_chart: Surface | None = None) -> Grasp:
        """The same grasp with contact k's coordinates on other charts of the same surfaces.

        Use :func:`dexkin.contact.rechart` to convert that contact's η.
        """
        import dataclasses

        c = self.contacts[k]
        new = dataclasses.replace(c, object_chart=object_chart or c.object_chart,
                                  surface=finger_chart or c.surface)
        contacts = self.contacts[:k] + (new,) + self.contacts[k + 1:]
        return Grasp(self.fingers, contacts, self.object_surface, self.object_surface_pose)

    # ------------------------------------------------------------------ states
    def _surface_g_lo(self, k: int, eta_k: F) -> F:
        """g_{l o}(η) ``(..., 4, 4)``: the object in the link frame predicted by η (eq. 3)."""
        c = self.contacts[k]
        return c.surface_pose @ self.pair(k).g_fo(eta_k) @ se3.inverse(self.object_surface_pose)

    @guard_numerics
    def state(self, object_pose: ArrayLike,
              finger_configs: Mapping[str, ArrayLike] | Sequence[ArrayLike | None] | None = None,
              eta: ArrayLike | None = None, *, check_closure: bool = True,
              closure_tol: float = CLOSURE_TOL) -> GraspState:
        """Build a consistent state from partial data.

        * a free fingertip without a pose gets it from closure (eq. 5) through its first
          surface contact: ``g_pf = g_po g_fo(η)⁻¹``;
        * a chain finger without joint angles gets them by position IK on its first surface
          contact's link (``UnreachableError`` if it cannot reach);
        * surface contacts without η (``eta`` None, or a row of NaN) get η by contact location
          from the fingers' and object's poses (``ClosureError`` if the bodies do not touch);
        * with ``check_closure``, a closure residual above ``closure_tol`` raises ClosureError.

        Args:
            object_pose: ``(..., 4, 4)`` g_po.
            finger_configs: per finger (by name, or in order; None = unknown).
            eta: ``(..., m, 5)`` contact coordinates (NaN rows = unknown).
            check_closure: verify the position closure constraint (5) at the end.
            closure_tol: tolerance on the closure residual.
        """
        g_po = se3.check_transform(object_pose, "object_pose")
        closure_tol = as_float(closure_tol, "closure_tol", positive=True)
        batch = g_po.shape[:-2]
        configs: list[F | None] = [None] * len(self.fingers)
        if isinstance(finger_configs, Mapping):
            for name, cfg in finger_configs.items():
                self.finger(name)
                configs[self._index[name]] = cfg  # type: ignore[call-overload]
        elif finger_configs is not None:
            if len(finger_configs) != len(self.fingers):
                raise ShapeError(f"finger_configs needs {len(self.fingers)} entries (one per "
                                 f"finger); got {len(finger_configs)}")
            configs = list(finger_configs)  # type: ignore[arg-type]
        if eta is None:
            E = np.full(batch + (self.m, 5), np.nan)
        else:
            E0 = as_float_array(eta, (self.m, 5), "eta", finite=False)
            if np.any(np.isinf(E0)):
                raise ShapeError("eta must hold finite numbers, or NaN rows for unknown contact "
                                 "coordinates; got inf")
            batch = broadcast_batch((g_po, 2), (E0, 2), names=("object_pose", "eta"))
            g_po = np.broadcast_to(g_po, batch + (4, 4))
            E = np.array(np.broadcast_to(E0, batch + (self.m, 5)))
        known_eta = np.all(np.isfinite(E), axis=-1)  # (..., m)

        # Fingers whose configuration follows from η.
        for i, fin in enumerate(self.fingers):
            given = configs[i]
            if given is not None:
                configs[i] = self._check_config(fin, given, batch)
                continue
            ks = [k for k, c in enumerate(self.contacts) if c.finger == fin.name and c.has_surface]
            usable = [k for k in ks if np.all(known_eta[..., k])]
            if not usable:
                raise DexkinError(
                    f"finger {fin.name!r} has no configuration and no surface contact with a "
                    "known eta to derive it from")
            k = usable[0]
            g_lo = self._surface_g_lo(k, E[..., k, :])
            target = g_po @ se3.inverse(g_lo)  # g_p,link
            if isinstance(fin, FreeFinger):
                configs[i] = target
            elif isinstance(fin, SerialChain):
                # IK to well inside the closure tolerance (η given to ~10 digits must do).
                configs[i] = inverse_kinematics(fin, target, link=self.contacts[k].link,
                                                tol=0.01 * closure_tol,
                                                raise_on_failure=True).theta
            else:  # pragma: no cover - other finger kinds
                raise DexkinError(f"cannot solve the configuration of finger {fin.name!r}")

        cfg_t = tuple(c for c in configs if c is not None)
        # Surface contacts whose η follows from the poses.
        for k, c in enumerate(self.contacts):
            if not c.has_surface:
                E[..., k, :] = 0.0
                continue
            if np.all(known_eta[..., k]):
                continue
            fin = self.fingers[self._index[c.finger]]
            g_pl = fin.forward_kinematics(cfg_t[self._index[c.finger]], c.link)
            g_lo = se3.inverse(g_pl) @ g_po
            g_sf_so = se3.inverse(c.surface_pose) @ g_lo @ self.object_surface_pose
            loc = locate_contact(self.pair(k), g_sf_so)
            scale = self.pair(k).object_surface.length_scale
            if np.any(np.abs(loc.separation) > closure_tol * scale):
                s = float(np.max(np.abs(loc.separation)))
                raise ClosureError(
                    f"contact {k} ({c.label}): the finger surface does not touch the object "
                    f"(signed separation {s:.3g}, tolerance {closure_tol:g})", residual=s)
            E[..., k, :] = np.where(known_eta[..., k, None], E[..., k, :], loc.eta)
        state = GraspState(g_po, cfg_t, E)
        if check_closure:
            res = self.closure_residual(state)
            if np.any(res > closure_tol):
                k = int(np.argmax(np.max(res.reshape(-1, self.m), axis=0)))
                raise ClosureError(
                    f"the position closure constraint (5) is violated at contact {k} "
                    f"({self.contacts[k].label}): residual {float(np.max(res[..., k])):.3g} > "
                    f"tolerance {closure_tol:g} (‖log(g_lo(η)⁻¹ g_lo(θ, g_po))‖)",
                    residual=res)
        return state

    def _check_config(self, fin: Finger, cfg: F, batch: tuple[int, ...]) -> F:
        if isinstance(fin, FreeFinger):
            g = se3.check_transform(cfg, f"pose of free finger {fin.name!r}")
            broadcast_batch((g, 2), (np.zeros(batch + (4, 4)), 2), names=(fin.name, "object_pose"))
            return g
        th = as_float_array(cfg, (fin.dof,), f"joint angles of finger {fin.name!r}")
        broadcast_batch((th, 1), (np.zeros(batch + (1,)), 1), names=(fin.name, "object_pose"))
        return th

    @guard_numerics
    def closure_residual(self, state: GraspState) -> F:
        """Residual of the position closure constraint (5) per contact, ``(..., m)``.

        ``‖log(g_lo(η)⁻¹ g_lo(θ, g_po))‖`` (translation and rotation parts together) for surface
        contacts; 0 for point contacts, whose location is part of the finger.
        """
        out = np.zeros(state.batch_shape + (self.m,))
        for k, c in enumerate(self.contacts):
            if not c.has_surface:
                continue
            fin = self.fingers[self._index[c.finger]]
            g_pl = fin.forward_kinematics(state.finger_configs[self._index[c.finger]], c.link)
            g_lo = se3.inverse(g_pl) @ state.object_pose
            D = se3.inverse(self._surface_g_lo(k, state.eta[..., k, :])) @ g_lo
            out[..., k] = np.linalg.norm(se3.log(D), axis=-1)
        return out

    @guard_numerics
    def kinematics(self, state: GraspState) -> GraspKinematics:
        """All matrices of the grasp at ``state`` (see the module docstring)."""
        return GraspKinematics(self, state)


class GraspKinematics:
    """The matrices of a grasp at one (batched) state.  Build with :meth:`Grasp.kinematics`.

    Attributes:
        grasp: the grasp.
        state: the state.
        g_palm_link: ``(..., m, 4, 4)`` pose of each contact's link in the palm.
        g_link_obj: ``(..., m, 4, 4)`` the object in each contact's link frame.
        g_palm_contact: ``(..., m, 4, 4)`` each contact frame C_f in the palm (z into the object).
        J_pf: per contact, ``(..., 6, n_i)`` body Jacobian of its link.
    """

    def __init__(self, grasp: Grasp, state: GraspState) -> None:
        self.grasp = grasp
        self.state = state
        g, st = grasp, state
        batch = st.batch_shape
        m = g.m
        self.g_palm_link = np.zeros(batch + (m, 4, 4))
        self.g_link_contact = np.zeros(batch + (m, 4, 4))
        self.J_pf: list[F] = []
        self._J_c: list[F | None] = []
        self._J_gc: list[F | None] = []
        for k, c in enumerate(g.contacts):
            i = g._index[c.finger]
            fin = g.fingers[i]
            cfg = st.finger_configs[i]
            self.g_palm_link[..., k, :, :] = fin.forward_kinematics(cfg, c.link)
            J = fin.body_jacobian(cfg, c.link)
            self.J_pf.append(np.broadcast_to(J, batch + J.shape[-2:]))
            if c.has_surface:
                eta_k = st.eta[..., k, :]
                pair = g.pair(k)
                cg = pair.geometry(eta_k)
                self.g_link_contact[..., k, :, :] = c.surface_pose @ cg.g_f_cf
                # J_c of the pair maps η̇ to V^b of the object surface frame relative to the
                # finger surface frame; in the object frame it is Ad_{g_{O S_o}} J_c.
                Jc = se3.adjoint(g.object_surface_pose) @ contact_jacobian(pair, eta_k)
                self._J_c.append(Jc)
                self._J_gc.append(c.model.jacobian(pair, eta_k))
            else:
                self.g_link_contact[..., k, :, :] = c.frame_in_link()
                self._J_c.append(None)
                self._J_gc.append(None)
        self.g_link_obj = se3.inverse(self.g_palm_link) @ st.object_pose[..., None, :, :]
        self.g_palm_contact = self.g_palm_link @ self.g_link_contact
        self._closure: F | None = None

    @property
    def closure_residual(self) -> F:
        """``(..., m)`` closure residual (5) per contact (computed on first use)."""
        if self._closure is None:
            self._closure = self.grasp.closure_residual(self.state)
        return self._closure

    # ------------------------------------------------------------------ contacts
    @property
    def contact_points(self) -> F:
        """``(..., m, 3)`` contact points in palm coordinates."""
        return np.array(self.g_palm_contact[..., :3, 3])

    @property
    def contact_normals(self) -> F:
        """``(..., m, 3)`` the object's outward normals at the contacts, in palm axes."""
        return -np.array(self.g_palm_contact[..., :3, 2])

    def _missing(self, what: str) -> None:
        bad = [k for k, c in enumerate(self.grasp.contacts) if not c.has_surface]
        if bad:
            labels = ", ".join(f"{k} ({self.grasp.contacts[k].label})" for k in bad)
            raise MissingGeometryError(
                f"{what} needs the contact coordinates and curvature of every contact, but "
                f"contacts {labels} are point contacts without surface geometry; give the finger "
                "and object surfaces, or use G and J_h")

    # ------------------------------------------------------------------ matrices
    @property
    def J_f(self) -> F:
        """``(..., 6m, n)`` eq. (10)."""
        g = self.grasp
        out = np.zeros(self.state.batch_shape + (6 * g.m, g.n))
        for k, c in enumerate(g.contacts):
            out[..., 6 * k:6 * k + 6, g._cols[c.finger]] = self.J_pf[k]
        return out

    def _k(self, k: object) -> int:
        """Validate a contact index."""
        return as_int(k, "contact index k", minimum=0, maximum=self.grasp.m - 1)

    def J_c(self, k: int) -> F:
        """``(..., 6, 5)`` J_c of contact k (eq. 4).

        It maps η̇_k to V^b of the object relative to the link, in the object frame.
        """
        Jc = self._J_c[self._k(k)]
        if Jc is None:
            self._missing("J_c")
        return Jc  # type: ignore[return-value]

    def J_gc(self, k: int) -> F:
        """``(..., 5, dim_k)`` J_gc of contact k (eq. 1)."""
        J = self._J_gc[self._k(k)]
        if J is None:
            self._missing("J_gc")
        return J  # type: ignore[return-value]

    def extended_jacobian(self, k: int) -> F:
        """J_k of eq. (4): ``[Ad_{g_{l o}}⁻¹ J_pl, J_c]``, ``(..., 6, n_k + 5)``."""
        k = self._k(k)
        Ad_inv = se3.adjoint(se3.inverse(self.g_link_obj[..., k, :, :]))
        return np.concatenate([Ad_inv @ self.J_pf[k], self.J_c(k)], axis=-1)

    def extended_jacobian_generalized(self, k: int) -> F:
        """J̃_k of eq. (7): ``[Ad_{g_{l o}}⁻¹ J_pl, J_c J_gc]``, ``(..., 6, n_k + dim_k)``."""
        k = self._k(k)
        Ad_inv = se3.adjoint(se3.inverse(self.g_link_obj[..., k, :, :]))
        return np.concatenate([Ad_inv @ self.J_pf[k], self.J_c(k) @ self.J_gc(k)], axis=-1)

    @property
    def J_oc(self) -> F:
        """``(..., 6m, 6 + CDOF)`` eq. (10).

        Raises:
            MissingGeometryError: when a contact is a point contact.
        """
        self._missing("J_oc")
        g = self.grasp
        out = np.zeros(self.state.batch_shape + (6 * g.m, 6 + g.cdof))
        Ad = se3.adjoint(self.g_link_obj)  # (..., m, 6, 6)
        col = 6
        for k, c in enumerate(g.contacts):
            d = c.model.dim
            out[..., 6 * k:6 * k + 6, 0:6] = Ad[..., k, :, :]
            out[..., 6 * k:6 * k + 6, col:col + d] = -Ad[..., k, :, :] @ self.J_c(k) @ self.J_gc(k)
            col += d
        return out

    @property
    def J_d(self) -> F:
        """``(..., 6 + 5m, 6 + CDOF)`` eq. (24): ``blockdiag(I₆, J_gc1, …)``."""
        self._missing("J_d")
        g = self.grasp
        out = np.zeros(self.state.batch_shape + (6 + 5 * g.m, 6 + g.cdof))
        out[..., :6, :6] = np.eye(6)
        col = 6
        for k, c in enumerate(g.contacts):
            d = c.model.dim
            out[..., 6 + 5 * k:11 + 5 * k, col:col + d] = self.J_gc(k)
            col += d
        return out

    @property
    def G(self) -> F:
        """``(..., 6, Σk_i)`` grasp map (eq. 12): contact wrenches in C_f → object wrench in O."""
        rows = self._GT_rows()
        return np.swapaxes(np.concatenate(rows, axis=-2), -1, -2)

    def _GT_rows(self) -> list[F]:
        g_contact_obj = se3.inverse(self.g_link_contact) @ self.g_link_obj
        Ad = se3.adjoint(g_contact_obj)
        return [c.model.constraint_matrix() @ Ad[..., k, :, :]
                for k, c in enumerate(self.grasp.contacts)]

    @property
    def J_h(self) -> F:
        """``(..., Σk_i, n)`` hand Jacobian (eq. 12): ``Gᵀ V^b_po = J_h θ̇``."""
        g = self.grasp
        dims = g.wrench_dims
        out = np.zeros(self.state.batch_shape + (sum(dims), g.n))
        Ad = se3.adjoint(se3.inverse(self.g_link_contact))
        row = 0
        for k, c in enumerate(g.contacts):
            H = c.model.constraint_matrix()
            out[..., row:row + dims[k], g._cols[c.finger]] = H @ Ad[..., k, :, :] @ self.J_pf[k]
            row += dims[k]
        return out
