"""The finger interface of section 2.2: forward kinematics ``g_pf(θ)``, body Jacobian ``J_pf(θ)``.

For finger i the paper writes ``g_{pf_i}(θ_i) ∈ SE(3)`` and ``V_{pf_i} = J_{pf_i}(θ_i) θ̇_i``,
``V_{pf_i}`` being the body velocity of the fingertip (link) frame relative to the palm P.
:class:`Finger` is the interface the grasp layer uses, with the behaviour that differs between
kinds of finger as methods; :class:`~dexkin.fingers.SerialChain` implements it for open chains
by the product of exponentials (:mod:`dexkin.fingers.chain`, whose :class:`ChainArrays` are
the chain as arrays), :class:`~dexkin.fingers.FreeFinger` for a free-floating fingertip.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, NamedTuple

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
from dexkin.exceptions import JointLimitError
from dexkin.lie import se3

if TYPE_CHECKING:
    from dexkin.fingers.chain import SerialChain

__all__ = ["ChainArrays", "Finger"]

F = NDArray[np.float64]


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

