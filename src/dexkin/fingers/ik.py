"""Inverse kinematics of serial chains: damped least squares (Levenberg–Marquardt) on SE(3).

The pose error of a link frame L at θ relative to the target pose T (both in the palm) is the
6-vector, in link axes,

``e(θ) = (e_p, e_ω) = (R_Lᵀ (p_T − p_L), log(R_Lᵀ R_T))``,

the translation and the rotation vector of ``g_L(θ)⁻¹ T``: ``e = 0`` exactly when
``log(g_L(θ)⁻¹ T) = 0``.  (The translation part is taken as is, not as the v part of the SE(3)
logarithm, so that ‖e_p‖ is the distance between the frame origins and weighting e_p alone asks
for position only.)  Its exact derivative is ``ė = −J_e θ̇`` with

``J_e = [[J_v − e_p^ J_ω], [J_l⁻¹(e_ω) J_ω]]``,

``(J_v; J_ω)`` the body Jacobian and ``J_l`` the left Jacobian of SO(3).  Each iteration solves
``(J_eᵀ W J_e + λ s I) Δθ = J_eᵀ W e`` (``W = diag(weights)``, ``s`` the mean diagonal of
``J_eᵀ W J_e``) for every batch item at once, accepts the step if it lowers ``eᵀ W e`` (then
λ ← λ/3) and rejects it otherwise (λ ← 4λ).  An item stops when ``√(eᵀ W e) ≤ tol`` (converged)
or when λ exceeds ``IK_MAX_DAMPING`` or an accepted step lowers the error by less than the
fraction ``IK_STALL_RTOL`` (both mean a local minimum of the error: typically a target outside
the workspace) or after ``maxiter`` iterations.  With ``respect_limits`` every iterate is
clamped into the joint limits.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import (
    EPS,
    IK_INITIAL_DAMPING,
    IK_MAX_DAMPING,
    IK_MAXITER,
    IK_MIN_DAMPING,
    IK_STALL_RTOL,
    IK_TOL,
)
from dexkin._validation import (
    as_float,
    as_float_array,
    as_int,
    broadcast_batch,
    first_index,
    guard_numerics,
)
from dexkin.exceptions import ArgumentError, ShapeError, UnreachableError
from dexkin.fingers.chain import SerialChain
from dexkin.fingers.finger import Finger
from dexkin.lie import se3, so3

__all__ = ["IKResult", "inverse_kinematics", "pose_error", "solve_ik"]

F = NDArray[np.float64]

#: The largest iteration cap :func:`inverse_kinematics` accepts.
_MAX_ITERATIONS = 1_000_000


class IKResult(NamedTuple):
    """The outcome of :func:`inverse_kinematics` (batch shape ``(...)`` of the targets).

    Attributes:
        theta: ``(..., n)`` the best joint values found.
        residual: ``(...)`` ``√(eᵀ W e)``, the weighted pose error at theta (for unit weights,
            ``√(‖Δp‖² + ‖Δφ‖²)``, mixing length units and radians).
        translation_residual: ``(...)`` ``‖p_target − p_link‖``, distance between the origins.
        rotation_residual: ``(...)`` angle (rad, in [0, π]) of ``R_linkᵀ R_target``.
        iterations: ``(...)`` iterations used (int).
        converged: ``(...)`` ``residual ≤ tol`` (bool).
    """

    theta: F
    residual: F
    translation_residual: F
    rotation_residual: F
    iterations: NDArray[np.int_]
    converged: NDArray[np.bool_]


@guard_numerics
def pose_error(g_palm_link: ArrayLike, target: ArrayLike) -> F:
    """``e = (R_Lᵀ (p_T − p_L), log(R_Lᵀ R_T))`` ``(..., 6)``: the link-axes pose error.

    Args:
        g_palm_link: ``(..., 4, 4)`` the link poses.
        target: ``(..., 4, 4)`` the target poses (batch axes broadcast).
    """
    g = as_float_array(g_palm_link, (4, 4), "g_palm_link")
    T = as_float_array(target, (4, 4), "target")
    broadcast_batch((g, 2), (T, 2), names=("g_palm_link", "target"))
    Rt = np.swapaxes(g[..., :3, :3], -1, -2)
    e_p = np.einsum("...ij,...j->...i", Rt, T[..., :3, 3] - g[..., :3, 3])
    e_w = so3.log(Rt @ T[..., :3, :3])
    return np.concatenate([e_p, e_w], axis=-1)


def _error_and_jacobian(chain: SerialChain, theta: F, target: F, link: int | None
                        ) -> tuple[F, F]:
    g, Jb = chain.pose_and_jacobian(theta, link)
    e = pose_error(g, target)
    Je = np.empty_like(Jb)
    Je[..., :3, :] = Jb[..., :3, :] - so3.hat(e[..., :3]) @ Jb[..., 3:, :]
    Je[..., 3:, :] = so3.left_jacobian_inverse(e[..., 3:]) @ Jb[..., 3:, :]
    return e, Je


def _check_weights(weights: ArrayLike | None) -> F:
    if weights is None:
        return np.ones(6)
    w = as_float_array(weights, (6,), "weights")
    if w.ndim != 1:
        raise ShapeError(f"weights must have shape (6,); got shape {w.shape}")
    if np.any(w < 0) or not np.any(w > 0):
        raise ArgumentError(
            f"weights must be non-negative with at least one positive entry; got {w.tolist()}")
    return w


@guard_numerics
def inverse_kinematics(
    chain: SerialChain,
    target: ArrayLike,
    *,
    link: int | None = None,
    theta0: ArrayLike | None = None,
    weights: ArrayLike | None = None,
    tol: float = IK_TOL,
    maxiter: int = IK_MAXITER,
    respect_limits: bool = True,
    raise_on_failure: bool = False,
) -> IKResult:
    """Joint values θ with ``g_palm_link(θ) = target``, by Levenberg–Marquardt (module docstring).

    Args:
        chain: the finger.
        target: ``(..., 4, 4)`` target poses ``g_palm_link`` of the link frame in the palm.
        link: the link whose frame is placed (None, the default, is the tip frame).
        theta0: ``(..., n)`` starting joint values (default zeros); batch axes broadcast with
            the target's.  Clamped into the limits when ``respect_limits``.
        weights: ``(6,)`` non-negative weights of the error components
            ``(e_px, e_py, e_pz, e_ωx, e_ωy, e_ωz)``, in link axes; default all ones.  For a
            chain with fewer than 6 joints, whose workspace has fewer than 6 dimensions, weight
            only what it can reach: ``(1, 1, 1, 0, 0, 0)`` places the link origin and ignores
            orientation (a boolean mask works too).  Scale the rotation weights by a length²
            to balance radians against length units.
        tol: convergence threshold on ``√(eᵀ W e)`` (default ``IK_TOL = 1e-10``).
        maxiter: iteration cap (default ``IK_MAXITER = 100``).
        respect_limits: clamp every iterate into the joint limits.
        raise_on_failure: raise :class:`~dexkin.exceptions.UnreachableError` when a target is
            not reached, instead of returning ``converged = False``.

    Returns:
        An :class:`IKResult` with batch shape that of target and theta0 broadcast.

    Raises:
        UnreachableError: with ``raise_on_failure``, when some target is not reached within tol
            (the message states the residual and the tolerance; the error carries the residuals
            and the closest θ found).  A target outside the workspace (or the joint limits) is
            never reached; a reachable one may be missed from a start in the basin of a local
            minimum.
        ShapeError: for target or theta0 of the wrong shape, or weights not ``(6,)``.
        InvalidRotationError: when target is not a rigid transform.
        ArgumentError: for a chain that is not a :class:`SerialChain`, or negative or all-zero
            weights.
        ShapeError: tol not a positive number, maxiter not an integer in [0, 10⁶].
    """
    as_chain = chain.serial_chain if isinstance(chain, Finger) else None
    if as_chain is None:  # a free fingertip (its configuration is the pose), or not a finger
        raise ArgumentError(
            f"inverse_kinematics needs a SerialChain; got {type(chain).__name__}")
    chain = as_chain
    tol = as_float(tol, "tol", positive=True)
    maxiter = as_int(maxiter, "maxiter", minimum=0, maximum=_MAX_ITERATIONS)
    T = se3.check_transform(target, "target")
    n = chain.dof
    th0 = np.zeros(n) if theta0 is None else chain._check_theta(theta0)
    batch = broadcast_batch((T, 2), (th0, 1), names=("target", "theta0"))
    w = _check_weights(weights)
    lo, hi = chain.joint_limits[:, 0], chain.joint_limits[:, 1]

    size = math.prod(batch)
    T = np.broadcast_to(T, batch + (4, 4)).reshape(size, 4, 4)
    th = np.broadcast_to(th0, batch + (n,)).reshape(size, n).copy()
    if respect_limits:
        th = np.clip(th, lo, hi)
    e, Je = _error_and_jacobian(chain, th, T, link)
    cost = np.einsum("...i,i,...i->...", e, w, e)
    lam = np.full(cost.shape, IK_INITIAL_DAMPING)
    iterations = np.zeros(cost.shape, dtype=np.int_)
    converged = np.sqrt(cost) <= tol
    active = ~converged if n else np.zeros(cost.shape, dtype=bool)
    eye = np.eye(n)

    for _ in range(int(maxiter)):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        Ja = Je[idx]
        JW = np.swapaxes(Ja, -1, -2) * w
        A = JW @ Ja
        b = np.einsum("...ij,...j->...i", JW, e[idx])
        scale = np.maximum(np.trace(A, axis1=-2, axis2=-1) / n, EPS)
        step = np.linalg.solve(A + (lam[idx] * scale)[:, None, None] * eye, b[..., None])[..., 0]
        th_new = th[idx] + step
        if respect_limits:
            th_new = np.clip(th_new, lo, hi)
        e_new, Je_new = _error_and_jacobian(chain, th_new, T[idx], link)
        cost_new = np.einsum("...i,i,...i->...", e_new, w, e_new)
        better = cost_new < cost[idx]
        stalled = better & (cost[idx] - cost_new <= IK_STALL_RTOL * cost[idx])
        acc = idx[better]
        th[acc], e[acc], Je[acc], cost[acc] = (th_new[better], e_new[better], Je_new[better],
                                               cost_new[better])
        lam[idx] = np.where(better, np.maximum(lam[idx] / 3.0, IK_MIN_DAMPING), lam[idx] * 4.0)
        iterations[idx] += 1
        converged[idx] = np.sqrt(cost[idx]) <= tol
        active[idx] = ~converged[idx] & ~stalled & (lam[idx] <= IK_MAX_DAMPING)

    result = IKResult(
        theta=th.reshape(batch + (n,)),
        residual=np.sqrt(cost).reshape(batch),
        translation_residual=np.linalg.norm(e[:, :3], axis=-1).reshape(batch),
        rotation_residual=np.linalg.norm(e[:, 3:], axis=-1).reshape(batch),
        iterations=iterations.reshape(batch),
        converged=converged.reshape(batch),
    )
    if raise_on_failure and not np.all(result.converged):
        bad = first_index(~result.converged)
        raise UnreachableError(
            f"inverse kinematics of finger {chain.name!r} did not reach the target at batch "
            f"index {bad}: residual {float(result.residual[bad]):.3g} > tolerance {tol:g} "
            f"after {int(result.iterations[bad])} iterations (translation "
            f"{float(result.translation_residual[bad]):.3g}, rotation "
            f"{float(result.rotation_residual[bad]):.3g} rad; closest theta = "
            f"{np.round(result.theta[bad], 6).tolist()}). The target may lie outside the "
            f"workspace or the joint limits, or theta0 may lead to a local minimum",
            residual=result.residual, theta=result.theta, index=bad)
    return result


@guard_numerics
def solve_ik(
    chain: SerialChain,
    target: ArrayLike,
    *,
    link: int | None = None,
    theta0: ArrayLike | None = None,
    weights: ArrayLike | None = None,
    tol: float = IK_TOL,
    maxiter: int = IK_MAXITER,
    respect_limits: bool = True,
) -> IKResult:
    """:func:`inverse_kinematics` that raises when a target is not reached.

    Arguments as for :func:`inverse_kinematics`.

    Raises:
        UnreachableError: when some target's residual stays above tol (message states both).
    """
    return inverse_kinematics(chain, target, link=link, theta0=theta0, weights=weights, tol=tol,
                              maxiter=maxiter, respect_limits=respect_limits,
                              raise_on_failure=True)
