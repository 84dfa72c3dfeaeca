"""Fingers: the forward kinematics ``g_pf(θ)`` and body Jacobian ``J_pf(θ)`` of section 2.2.

For finger i the paper writes ``g_{pf_i}(θ_i) ∈ SE(3)`` and ``V_{pf_i} = J_{pf_i}(θ_i) θ̇_i``,
``V_{pf_i}`` being the body velocity of the fingertip (link) frame relative to the palm P.
:class:`Finger` is the interface the grasp layer uses; :class:`SerialChain` implements it for
open chains of revolute and prismatic joints by the product of exponentials, and
:class:`~dexkin.fingers.FreeFinger` for a free-floating fingertip.

Product of exponentials (Murray, Li & Sastry, ch. 3).  The screws ``ξ_j`` ``(n, 6)`` are given
in the finger's base frame with θ = 0, ``g_palm_base`` is the constant pose of the base in the
palm and ``g_k(0)`` the frame of link k at θ = 0 in base coordinates.  Then

* ``g_palm_link_k(θ) = g_palm_base · exp(ξ_1 θ_1) ··· exp(ξ_k θ_k) · g_k(0)``;
* body Jacobian, column ``j ≤ k``: ``Ad_{(exp(ξ_j θ_j) ··· exp(ξ_k θ_k) g_k(0))⁻¹} ξ_j``, and 0
  for ``j > k`` (joints beyond link k do not move it);
* spatial Jacobian (palm axes), column ``j ≤ k``:
  ``Ad_{g_palm_base exp(ξ_1 θ_1) ··· exp(ξ_{j-1} θ_{j-1})} ξ_j``;

so that ``V^b = J^b θ̇`` and ``V^s = J^s θ̇ = Ad_{g_palm_link} V^b`` (docs/conventions.md §2).

Links of a chain with n joints: link 0 is the base (fixed in the palm); link k, 1 ≤ k ≤ n, is
the body moved by joints 1..k, whose frame coincides with the base frame at θ = 0
(``g_k(0) = I``); ``link=None`` (the default everywhere) is the tip frame carried by link n,
``g_tip(0) = tip``.  A point given in base coordinates at θ = 0 has link-k coordinates
``link_frame_at_zero(k)⁻¹ p``.
"""

from __future__ import annotations

import operator
from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import IK_TOL
from dexkin._validation import (
    as_float,
    as_float_array,
    broadcast_batch,
    first_index,
    guard_numerics,
)
from dexkin.exceptions import ChainDefinitionError, JointLimitError, ShapeError
from dexkin.fingers.dh import dh_joints
from dexkin.fingers.joint import Joint
from dexkin.lie import se3

__all__ = ["ChainArrays", "Finger", "SerialChain"]

F = NDArray[np.float64]


def _fixed_transform(g: ArrayLike | None, name: str) -> F:
    """A single ``(4, 4)`` transform (identity for None), validated, read-only."""
    if g is None:
        out = np.eye(4)
    else:
        out = se3.check_transform(g, name).copy()
        if out.ndim != 2:
            raise ShapeError(f"{name} must be a single transform of shape (4, 4); got shape "
                             f"{out.shape}")
    out.flags.writeable = False
    return out


class ChainArrays(NamedTuple):
    """The product-of-exponentials data of the chain that moves one link (arrays read-only).

    With ``q = coupling · θ`` the k joint values of the chain from the base to the link,
    ``g_palm_link(θ) = base · exp(ξ_1 q_1) ··· exp(ξ_k q_k) · g0`` and the body Jacobian is
    ``J_chain(q) · coupling``, ``J_chain`` column j being
    ``Ad_{(exp(ξ_j q_j) ··· exp(ξ_k q_k) g0)⁻¹} ξ_j`` (module docstring).

    For a URDF finger with mimic joints the chain is its full chain (followers included) and
    ``coupling`` the first k rows of its mimic matrix A; the mimic offsets b of ``q = b + A θ``
    do not appear, because the full chain's screws and ``g0`` are already taken at ``q = b``
    (``θ = 0``), so ``A θ`` is the motion away from that reference — exactly as
    :class:`~dexkin.fingers.UrdfFinger` evaluates itself.

    Attributes:
        screws: ``(k, 6)`` the joint screws ``(v, ω)`` in the finger's base frame at θ = 0.
        coupling: ``(k, dof)`` the matrix from the finger's dof inputs θ to the k joint values
            (identity rows for a plain chain).
        g0: ``(4, 4)`` the link's frame at θ = 0 in the base frame (``link_frame_at_zero``).
        base: ``(4, 4)`` ``g_palm_base``, the base in the palm.
    """

    screws: F
    coupling: F
    g0: F
    base: F


def _read_only(a: ArrayLike) -> F:
    out = np.array(a, dtype=np.float64)
    out.flags.writeable = False
    return out


class Finger(ABC):
    """A finger: forward kinematics ``g_pf`` and body Jacobian ``J_pf`` of its links.

    A configuration has shape ``(..., *config_shape)``: joint values ``(..., dof)`` for a
    :class:`SerialChain`, a pose ``(..., 4, 4)`` for a free fingertip.  A joint velocity has
    shape ``(..., dof)``.  ``link=None`` always means the fingertip frame.

    What differs between kinds of finger is carried by methods, so that callers need no
    ``isinstance`` tests: :attr:`config_is_pose` and :attr:`num_joints` (what a configuration
    is), :meth:`check_config`, :meth:`check_contact_link`, :meth:`advance` (a configuration
    moved by an increment of the inputs), :meth:`config_for_link_pose` (the configuration
    that places a link at a pose) and, for serial chains, :attr:`serial_chain` and
    :meth:`chain_arrays`.  The defaults here are those of a finger whose configuration is a
    vector of ``dof`` joint values.

    Attributes:
        name: the finger's name.
    """

    name: str

    @property
    @abstractmethod
    def dof(self) -> int:
        """Number of velocity inputs (columns of the Jacobian)."""

    @property
    @abstractmethod
    def num_links(self) -> int:
        """Number of rigid bodies, the base included; integer links are ``0..num_links − 1``."""

    @property
    @abstractmethod
    def base(self) -> F:
        """``(4, 4)`` ``g_palm_base``: the pose of the finger's base in the palm."""

    @property
    @abstractmethod
    def config_shape(self) -> tuple[int, ...]:
        """The trailing shape of a configuration: ``(dof,)`` or ``(4, 4)``."""

    @property
    @abstractmethod
    def joint_limits(self) -> F:
        """``(dof, 2)`` rows ``(low, high)``, ±inf where a joint is unlimited."""

    @abstractmethod
    def forward_kinematics(self, theta: ArrayLike, link: int | None = None) -> F:
        """``g_palm_link(θ)``: ``(..., *config_shape) -> (..., 4, 4)``."""

    @abstractmethod
    def body_jacobian(self, theta: ArrayLike, link: int | None = None) -> F:
        """``J_pf(θ)`` with ``V^b_{palm,link} = J θ̇``: ``(..., *config_shape) -> (..., 6, dof)``."""

    @abstractmethod
    def integrate(self, theta: ArrayLike, theta_dot: ArrayLike, dt: float = 1.0) -> F:
        """The configuration reached from ``theta`` moving at constant ``theta_dot`` for dt."""

    @guard_numerics
    def pose_and_jacobian(self, theta: ArrayLike, link: int | None = None) -> tuple[F, F]:
        """``(g_palm_link (..., 4, 4), J^b (..., 6, dof))`` (one pass where possible)."""
        return self.forward_kinematics(theta, link), self.body_jacobian(theta, link)

    @guard_numerics
    def spatial_jacobian(self, theta: ArrayLike, link: int | None = None) -> F:
        """Spatial Jacobian in palm axes, ``V^s_{palm,link} = J^s θ̇``, ``(..., 6, dof)``.

        ``J^s = Ad_{g_palm_link} J^b``.
        """
        g, J = self.pose_and_jacobian(theta, link)
        return se3.adjoint(g) @ J

    @guard_numerics
    def body_velocity(self, theta: ArrayLike, theta_dot: ArrayLike,
                      link: int | None = None) -> F:
        """``V^b_{palm,link} = J^b(θ) θ̇``: ``(..., 6)`` (batch axes of θ and θ̇ broadcast)."""
        J = self.body_jacobian(theta, link)
        td = as_float_array(theta_dot, (self.dof,), "theta_dot")
        broadcast_batch((J, 2), (td, 1), names=("theta", "theta_dot"))
        return np.einsum("...ij,...j->...i", J, td)

    # ------------------------------------------------------------------ kind-specific behaviour

    @property
    def config_is_pose(self) -> bool:
        """True when a configuration is the fingertip's pose ``(..., 4, 4)`` (a free fingertip).

        Its velocity inputs are then the body twist and it moves by ``g · exp(ξ)``
        (:meth:`advance`); False (the default) for a vector of joint values.
        """
        return False

    @property
    def num_joints(self) -> int:
        """The number of joint values in a configuration: ``dof``, or 0 when it is a pose."""
        return 0 if self.config_is_pose else self.dof

    @property
    def serial_chain(self) -> SerialChain | None:
        """This finger as a :class:`SerialChain` (its joints, screws, tip), or None (default)."""
        return None

    def chain_arrays(self, link: int | None = None) -> ChainArrays | None:
        """The serial chain moving ``link`` as arrays (:class:`ChainArrays`).

        None for fingers that are not serial chains of screws (e.g. a free fingertip); serial
        chains override it.

        Raises:
            ChainDefinitionError: for a link the finger does not have.
        """
        return None

    @abstractmethod
    def check_contact_link(self, link: object, label: str | None = None) -> None:
        """Validate the link a contact is on (None is the fingertip).

        Args:
            link: the link number or None.
            label: what the message names (e.g. ``"contact 0 (c0)"``); default the finger.

        Raises:
            ChainDefinitionError: for a link the finger has no contacts on.
        """

    def check_config(self, config: ArrayLike, label: str | None = None) -> F:
        """A configuration ``(..., *config_shape)``, validated (shape, finiteness).

        Args:
            config: the configuration.
            label: its name in the messages (default ``"configuration of finger '<name>'"``).

        Raises:
            ShapeError: for the wrong trailing shape or non-finite entries.
        """
        name = f"configuration of finger {self.name!r}" if label is None else label
        return as_float_array(config, self.config_shape, name)

    def advance(self, config: F, increment: F) -> F:
        """The configuration moved by an input increment: ``config + increment`` (default).

        The state update of an integrator (no validation: the caller's own arrays).

        Args:
            config: ``(..., *config_shape)``.
            increment: ``(..., dof)`` the integrated inputs (joint displacements; a free
                fingertip's body twist ξ, moving it to ``g · exp(ξ)``).
        """
        return config + increment

    @abstractmethod
    def config_for_link_pose(self, g_palm_link: ArrayLike, link: int | None = None, *,
                             tol: float = IK_TOL, theta0: ArrayLike | None = None) -> F:
        """The configuration that places ``link`` at the palm pose ``g_palm_link``.

        Args:
            g_palm_link: ``(..., 4, 4)`` the target pose of the link frame in the palm.
            link: the link (None: the fingertip).
            tol: the tolerance of an iterative solution (inverse kinematics).
            theta0: ``(..., *config_shape)`` where an iterative solution starts (default
                the zero configuration).

        Returns:
            ``(..., *config_shape)``.

        Raises:
            UnreachableError: when no configuration reaches the pose within tol.
        """

    def _check_config(self, theta: ArrayLike) -> F:
        """Validate a configuration ``(..., *config_shape)``."""
        return as_float_array(theta, self.config_shape, "theta")

    @guard_numerics
    def within_limits(self, theta: ArrayLike, *, tol: float = 0.0) -> NDArray[np.bool_]:
        """``(...)`` True where every joint satisfies ``low − tol ≤ θ_j ≤ high + tol``."""
        th = self._check_config(theta)
        tol = as_float(tol, "tol", nonnegative=True)
        lim = self.joint_limits
        return np.all((th >= lim[:, 0] - tol) & (th <= lim[:, 1] + tol), axis=-1)

    @guard_numerics
    def check_limits(self, theta: ArrayLike, *, tol: float = 0.0) -> F:
        """Return ``theta`` (validated) if every joint is within its limits (± tol).

        Raises:
            JointLimitError: naming the first offending joint, its value, limits and batch index.
        """
        th = self._check_config(theta)
        tol = as_float(tol, "tol", nonnegative=True)
        lim = self.joint_limits
        bad = (th < lim[:, 0] - tol) | (th > lim[:, 1] + tol)
        if np.any(bad):
            where = first_index(bad)
            idx, j = where[:-1], where[-1]
            lo, hi = float(lim[j, 0]), float(lim[j, 1])
            v = float(th[where])
            raise JointLimitError(
                f"joint {j} of finger {self.name!r} is outside its limits: theta[..., {j}] = "
                f"{v:.6g} at batch index {idx}, expected within [{lo:g}, {hi:g}]"
                + (f" (tolerance {tol:g})" if tol else ""),
                joint=j, value=v, limits=(lo, hi), index=idx)
        return th


class SerialChain(Finger):
    """An open chain of revolute and prismatic joints (product of exponentials).

    Args:
        joints: the n joints, base to tip, with axes and points in the base frame at θ = 0.
        tip: ``(4, 4)`` ``g_base_tip(0)``, the tip frame at θ = 0 in the base frame (default I).
        base: ``(4, 4)`` ``g_palm_base``, the pose of the base in the palm (default I).
        name: the finger's name.

    Raises:
        ChainDefinitionError: when a joint is not a :class:`Joint`.
        InvalidRotationError: when tip or base is not a rigid transform.
        ShapeError: when tip or base is not a single ``(4, 4)`` matrix.
    """

    def __init__(self, joints: Sequence[Joint], tip: ArrayLike | None = None,
                 base: ArrayLike | None = None, name: str = "finger") -> None:
        if isinstance(joints, Joint) or not isinstance(joints, Sequence):
            raise ChainDefinitionError(
                f"joints must be a sequence of Joint; got {type(joints).__name__}")
        for i, jt in enumerate(joints):
            if not isinstance(jt, Joint):
                raise ChainDefinitionError(
                    f"joints[{i}] must be a dexkin.fingers.Joint; got {type(jt).__name__}")
        self._joints = tuple(joints)
        n = len(self._joints)
        screws = np.array([jt.screw for jt in self._joints]).reshape(n, 6)
        screws.flags.writeable = False
        self._screws = screws
        limits = np.array([jt.bounds for jt in self._joints], dtype=np.float64).reshape(n, 2)
        limits.flags.writeable = False
        self._limits = limits
        self._tip = _fixed_transform(tip, "tip")
        self._base = _fixed_transform(base, "base")
        self.name = str(name)

    @classmethod
    def from_dh(
        cls,
        rows: ArrayLike,
        *,
        convention: str = "standard",
        joint_types: Sequence[str] | None = None,
        limits: Sequence[tuple[float, float] | None] | None = None,
        base: ArrayLike | None = None,
        tip: ArrayLike | None = None,
        name: str = "finger",
    ) -> SerialChain:
        """A chain from a Denavit–Hartenberg table.

        Row i is ``(d_i, θ_offset_i, a_i, α_i)``; the joint variable is added to θ (revolute)
        or d (prismatic).  With ``"standard"`` (distal) DH,
        ``T_{i-1,i} = Rot_z(θ_i) Trans_z(d_i) Trans_x(a_i) Rot_x(α_i)``; with ``"modified"``
        (Craig's proximal) DH the row holds ``(d_i, θ_i, a_{i-1}, α_{i-1})`` and
        ``T_{i-1,i} = Rot_x(α_{i-1}) Trans_x(a_{i-1}) Rot_z(θ_i) Trans_z(d_i)``.  DH frame 0 is
        the base frame and the tip frame is the last DH frame times ``tip``, so that
        ``forward_kinematics(q) = base · T_01(q_1) ··· T_{n-1,n}(q_n) · tip`` for every q.
        (Intermediate DH frames are not link frames: link k's frame is the base frame at
        q = 0, as for every :class:`SerialChain`.)  See :mod:`dexkin.fingers.dh`.

        Args:
            rows: ``(n, 4)`` DH rows ``(d, θ_offset, a, α)``.
            convention: ``"standard"`` or ``"modified"``.
            joint_types: n joint types, ``"revolute"`` (default) or ``"prismatic"``.
            limits: n ``(low, high)`` limits on the joint variables, or None entries.
            base: ``(4, 4)`` ``g_palm_base`` (default I).
            tip: ``(4, 4)`` extra transform after the last DH frame (default I).
            name: the finger's name.

        Raises:
            ChainDefinitionError: for an unknown convention or joint type, or per-joint lists
                of the wrong length.
        """
        joints, g_0n = dh_joints(rows, convention=convention, joint_types=joint_types,
                                 limits=limits)
        return cls(joints, tip=g_0n @ _fixed_transform(tip, "tip"), base=base, name=name)

    # ------------------------------------------------------------------ description

    @property
    def joints(self) -> tuple[Joint, ...]:
        """The joints, base to tip."""
        return self._joints

    @property
    def screws(self) -> F:
        """``(n, 6)`` unit screws ``(v, ω)`` in the base frame at θ = 0 (read-only)."""
        return self._screws

    @property
    def tip(self) -> F:
        """``(4, 4)`` ``g_base_tip(0)`` (read-only)."""
        return self._tip

    @property
    def base(self) -> F:
        """``(4, 4)`` ``g_palm_base`` (read-only)."""
        return self._base

    @property
    def dof(self) -> int:
        """Number of joints n."""
        return len(self._joints)

    @property
    def num_links(self) -> int:
        """``n + 1``: the base (link 0) and the n moving links."""
        return self.dof + 1

    @property
    def config_shape(self) -> tuple[int, ...]:
        """``(n,)``."""
        return (self.dof,)

    @property
    def joint_limits(self) -> F:
        """``(n, 2)`` rows ``(low, high)``, ±inf for unlimited joints (read-only)."""
        return self._limits

    @property
    def joint_types(self) -> tuple[str, ...]:
        """The joint types, base to tip."""
        return tuple(jt.type for jt in self._joints)

    @guard_numerics
    def link_frame_at_zero(self, link: int | None = None) -> F:
        """``(4, 4)`` ``g_k(0)``: link k's frame at θ = 0 in base coordinates.

        The identity for integer links (their frames coincide with the base frame at θ = 0) and
        ``tip`` for ``link=None``.  A point ``p`` given in base coordinates at θ = 0 has link
        coordinates ``inverse(link_frame_at_zero(link)) p``.
        """
        return self._resolve_link(link)[1].copy()

    @property
    def full_chain(self) -> SerialChain:
        """The chain of every moving joint, driven by ``coupling · θ`` (itself here)."""
        return self

    @property
    def coupling(self) -> F:
        """``(full_chain.dof, dof)`` the map from θ to the full chain's joint values (I here)."""
        return np.eye(self.dof)

    @property
    def serial_chain(self) -> SerialChain:
        """Itself."""
        return self

    def chain_arrays(self, link: int | None = None) -> ChainArrays:
        """The chain from the base to ``link`` as :class:`ChainArrays`.

        The first k screws of :attr:`full_chain`, the first k rows of :attr:`coupling`,
        ``full_chain.link_frame_at_zero(link)`` and ``base`` (k = the full chain's dof for
        the tip, k = link otherwise).

        Raises:
            ChainDefinitionError: for a link the chain does not have.
        """
        full = self.full_chain
        g0 = full.link_frame_at_zero(link)  # validates the link number
        nk = full.dof if link is None else int(link)
        return ChainArrays(_read_only(full.screws[:nk]), _read_only(self.coupling[:nk]),
                           _read_only(g0), _read_only(self.base))

    def check_contact_link(self, link: object, label: str | None = None) -> None:
        """Validate a link number: None (the tip) or 0..num_links − 1 (``label`` unused).

        Raises:
            ChainDefinitionError: naming the valid links.
        """
        self._resolve_link(link)

    def check_config(self, config: ArrayLike, label: str | None = None) -> F:
        """Joint values ``(..., dof)``, validated.

        The default label is ``"joint angles of finger '<name>'"``.

        Raises:
            ShapeError: for the wrong trailing shape or non-finite entries.
        """
        name = f"joint angles of finger {self.name!r}" if label is None else label
        return as_float_array(config, (self.dof,), name)

    def config_for_link_pose(self, g_palm_link: ArrayLike, link: int | None = None, *,
                             tol: float = IK_TOL, theta0: ArrayLike | None = None) -> F:
        """θ ``(..., dof)`` placing ``link`` at ``g_palm_link``: inverse kinematics.

        :func:`~dexkin.fingers.inverse_kinematics` with ``raise_on_failure=True`` (joint limits
        respected, from ``theta0``, default zeros).

        Raises:
            UnreachableError: when the target is not reached within tol.
        """
        from dexkin.fingers.ik import inverse_kinematics  # ik builds on this module

        return inverse_kinematics(self, g_palm_link, link=link, theta0=theta0, tol=tol,
                                  raise_on_failure=True).theta

    # ------------------------------------------------------------------ kinematics

    def _resolve_link(self, link: object) -> tuple[int, F]:
        """(number of joints moving the link, g_k(0))."""
        n = self.dof
        if link is None:
            return n, self._tip
        try:
            if isinstance(link, bool):
                raise TypeError
            k = operator.index(link)  # type: ignore[arg-type]
        except TypeError:
            k = -1
        if not 0 <= k <= n:
            raise ChainDefinitionError(
                f"link must be None (the tip) or an integer in 0..{n} for finger {self.name!r} "
                f"with {n} joints; got {link!r}")
        return k, np.eye(4)

    def _check_config(self, theta: ArrayLike) -> F:
        return self._check_theta(theta)

    def _check_theta(self, theta: ArrayLike) -> F:
        n = self.dof
        try:
            shape = np.shape(theta)
        except (TypeError, ValueError):
            shape = None
        if shape is None or len(shape) < 1 or shape[-1] != n:
            raise ShapeError(
                f"theta must have shape (..., {n}) for finger {self.name!r} with {n} joints; "
                f"got shape {shape}")
        return as_float_array(theta, (n,), "theta")

    def _evaluate(self, theta: ArrayLike, link: int | None) -> tuple[F, F, int]:
        """``g_base_link (..., 4, 4)``, base-frame spatial columns ``(..., 6, k)`` and k."""
        th = self._check_theta(theta)
        k, g0 = self._resolve_link(link)
        batch = th.shape[:-1]
        g = np.broadcast_to(np.eye(4), batch + (4, 4)).copy()
        S = np.zeros(batch + (6, k))
        if k:
            E = se3.exp(self._screws[:k] * th[..., :k, None])  # (..., k, 4, 4)
            for j in range(k):
                # Ad_{exp(ξ_1θ_1)···exp(ξ_{j-1}θ_{j-1})} ξ_j
                S[..., :, j] = np.einsum("...ij,j->...i", se3.adjoint(g), self._screws[j])
                g = g @ E[..., j, :, :]
        return g @ g0, S, k

    @guard_numerics
    def forward_kinematics(self, theta: ArrayLike, link: int | None = None) -> F:
        """``g_palm_link(θ) = base · exp(ξ_1θ_1) ··· exp(ξ_kθ_k) · g_k(0)``.

        Args:
            theta: ``(..., n)`` joint values.
            link: None (the tip, default) or an integer link 0..n.

        Returns:
            ``(..., 4, 4)`` the pose of the link frame in the palm.

        Raises:
            ShapeError: when theta is not ``(..., n)``.
            ChainDefinitionError: for a link the chain does not have.
        """
        g, _, _ = self._evaluate(theta, link)
        return self._base @ g

    @guard_numerics
    def body_jacobian(self, theta: ArrayLike, link: int | None = None) -> F:
        """``J^b(θ)`` ``(..., 6, n)`` of the link relative to the palm, in link axes.

        Column ``j ≤ k`` is ``Ad_{(exp(ξ_jθ_j)···exp(ξ_kθ_k) g_k(0))⁻¹} ξ_j``; columns of joints
        beyond the link are zero.  ``V^b_{palm,link} = J^b θ̇``.  Arguments as in
        :meth:`forward_kinematics`.
        """
        return self.pose_and_jacobian(theta, link)[1]

    @guard_numerics
    def pose_and_jacobian(self, theta: ArrayLike, link: int | None = None) -> tuple[F, F]:
        """``(g_palm_link (..., 4, 4), J^b (..., 6, n))`` in one pass over the joints."""
        g, S, k = self._evaluate(theta, link)
        J = np.zeros(S.shape[:-1] + (self.dof,))
        J[..., :k] = se3.adjoint(se3.inverse(g)) @ S
        return self._base @ g, J

    @guard_numerics
    def spatial_jacobian(self, theta: ArrayLike, link: int | None = None) -> F:
        """``J^s(θ)`` ``(..., 6, n)`` in palm axes: ``V^s_{palm,link} = J^s θ̇``.

        Column ``j ≤ k`` is ``Ad_{base · exp(ξ_1θ_1)···exp(ξ_{j-1}θ_{j-1})} ξ_j`` (it does not
        depend on the link frame); zero beyond the link.
        """
        _, S, k = self._evaluate(theta, link)
        J = np.zeros(S.shape[:-1] + (self.dof,))
        J[..., :k] = se3.adjoint(self._base) @ S
        return J

    @guard_numerics
    def integrate(self, theta: ArrayLike, theta_dot: ArrayLike, dt: float = 1.0) -> F:
        """``θ + θ̇ dt`` ``(..., n)`` (batch axes broadcast)."""
        th = self._check_theta(theta)
        td = as_float_array(theta_dot, (self.dof,), "theta_dot")
        broadcast_batch((th, 1), (td, 1), names=("theta", "theta_dot"))
        return th + td * as_float(dt, "dt")

    @guard_numerics
    def clip_to_limits(self, theta: ArrayLike) -> F:
        """``theta`` ``(..., n)`` with every joint clamped into its limits."""
        th = self._check_theta(theta)
        return np.clip(th, self._limits[:, 0], self._limits[:, 1])

    def __repr__(self) -> str:
        types = "".join("R" if t == "revolute" else "P" for t in self.joint_types)
        return f"SerialChain(name={self.name!r}, joints={types or '()'}, dof={self.dof})"
