"""Serial chains: the forward kinematics ``g_pf(θ)`` and body Jacobian ``J_pf(θ)`` of section 2.2.

:class:`SerialChain` implements the :class:`~dexkin.fingers.Finger` interface
(:mod:`dexkin.fingers.finger`) for open chains of revolute and prismatic joints by the product
of exponentials; :meth:`SerialChain.chain_arrays` gives the chain as
:class:`~dexkin.fingers.ChainArrays`.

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
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import IK_TOL
from dexkin._validation import as_float, as_float_array, broadcast_batch, guard_numerics
from dexkin.exceptions import ChainDefinitionError, ShapeError
from dexkin.fingers.dh import DHConvention, dh_joints
from dexkin.fingers.finger import ChainArrays, Finger, _read_only
from dexkin.fingers.joint import Joint, JointType
from dexkin.lie import se3

__all__ = ["ChainArrays", "Finger", "SerialChain"]  # ChainArrays, Finger: re-exported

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
        convention: DHConvention = "standard",
        joint_types: Sequence[JointType] | None = None,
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
    def joint_types(self) -> tuple[JointType, ...]:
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

