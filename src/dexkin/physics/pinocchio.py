"""Cross-check URDF fingers against Pinocchio (``pip install 'dexkin[pinocchio]'``).

Pinocchio reads the same URDF text (:attr:`dexkin.fingers.UrdfModel.xml`) with
``pinocchio.buildModelFromXML`` — a fixed-base model whose world frame is the URDF's root link.
For a URDF link L of a finger the conversions are explicit:

* **poses**: Pinocchio gives ``oMf[L] = g_world_L``; dexkin's palm frame P holds the finger's
  base link B at ``finger.base_link_pose = g_PB``, so ``g_PL = g_PB · g_world_B⁻¹ · g_world_L``.
  dexkin's side is :meth:`~dexkin.fingers.UrdfFinger.urdf_link_pose` (link k's pose times the
  constant offset from dexkin's link frame to the URDF link frame);
* **Jacobians**: ``getFrameJacobian(..., LOCAL)`` maps joint velocities to the frame's velocity
  ``(v, ω)`` in the frame's own axes — the body velocity, in dexkin's (v, ω) order; the palm is
  fixed in the world, so it is also the body velocity relative to the palm.  Columns are
  selected by joint name (Pinocchio orders joints depth first, dexkin in path order);
* **configurations**: θ gives the URDF values of every moving joint of the path,
  ``q = b + A θ`` (:meth:`~dexkin.fingers.UrdfFinger.urdf_configuration`).  Pinocchio's model
  is built without mimic coupling, so mimic joints are ordinary joints there and dexkin's
  Jacobian is compared with ``J_pin[:, moving joints] · A``; continuous joints have two entries
  ``(cos q, sin q)`` in Pinocchio's q;
* the tip frame (``link=None``) is the tip link frame times the finger's tip offset.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin.exceptions import ArgumentError, MissingDependencyError, NotFoundError
from dexkin.fingers.urdf import UrdfFinger, UrdfModel
from dexkin.lie import se3

__all__ = ["PinocchioComparison", "compare_with_pinocchio", "pinocchio_kinematics"]

F = NDArray[np.float64]


def _pin() -> Any:
    try:
        import pinocchio
    except ImportError:
        raise MissingDependencyError("the Pinocchio cross-check needs Pinocchio: pip install "
                          "'dexkin[pinocchio]' (the PyPI package is named pin)") from None
    return pinocchio


class _PinHand:
    """A Pinocchio model of one URDF, with the joint indices of some fingers."""

    def __init__(self, model: UrdfModel) -> None:
        pin = _pin()
        if not model.xml:
            raise ArgumentError(f"{model.source}: the URDF text is not available to Pinocchio")
        self.pin = pin
        self.urdf = model
        self.model = pin.buildModelFromXML(model.xml)
        self.data = self.model.createData()

    def joint(self, name: str) -> Any:
        jid = self.model.getJointId(name)
        if jid >= self.model.njoints:
            raise NotFoundError(f"Pinocchio's model of {self.urdf.source} has no joint {name!r}")
        return self.model.joints[jid]

    def frame(self, name: str) -> int:
        fid = self.model.getFrameId(name)
        if fid >= self.model.nframes:
            raise NotFoundError(f"Pinocchio's model of {self.urdf.source} has no frame {name!r}")
        return int(fid)

    def configuration(self, fingers: Sequence[UrdfFinger], thetas: Sequence[F]) -> F:
        q = np.array(self.pin.neutral(self.model))
        for f, th in zip(fingers, thetas, strict=True):
            for name, v in zip(f.moving_joint_names, f.urdf_configuration(th), strict=True):
                jm = self.joint(name)
                if jm.nq == 2:  # continuous joint (unbounded revolute): (cos q, sin q)
                    q[jm.idx_q:jm.idx_q + 2] = (np.cos(v), np.sin(v))
                else:
                    q[jm.idx_q] = v
        return q

    def columns(self, finger: UrdfFinger) -> list[int]:
        return [int(self.joint(n).idx_v) for n in finger.moving_joint_names]

    def update(self, q: F) -> None:
        pin = self.pin
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        pin.computeJointJacobians(self.model, self.data, q)

    def link(self, finger: UrdfFinger, link: str | None) -> tuple[F, F]:
        """(g_palm_frame (4, 4), J^b (6, dof)) of a URDF link (None: the tip frame)."""
        pin = self.pin
        name = finger.tip_link if link is None else link
        fid = self.frame(name)
        g_world_l = np.array(self.data.oMf[fid].homogeneous)
        g_world_b = np.array(self.data.oMf[self.frame(finger.base_link)].homogeneous)
        g = finger.base_link_pose @ se3.inverse(g_world_b) @ g_world_l
        J = np.array(pin.getFrameJacobian(self.model, self.data, fid, pin.LOCAL))
        J = J[:, self.columns(finger)] @ finger.mimic_matrix
        if link is None:  # the tip frame: the tip link frame times the tip offset
            _, off = finger.link_frame(finger.tip_link)
            g_l_tip = se3.inverse(off) @ finger.tip
            g = g @ g_l_tip
            J = se3.adjoint(se3.inverse(g_l_tip)) @ J
        return g, J


def pinocchio_kinematics(finger: UrdfFinger, theta: ArrayLike,
                         link: str | None = None) -> tuple[F, F]:
    """Pinocchio's ``(g_palm_link (4, 4), J^b (6, dof))`` for a URDF link of a finger.

    Args:
        finger: a finger converted from a URDF.
        theta: ``(dof,)`` its joint values (other fingers of the URDF at zero).
        link: a URDF link name, or None for the tip frame.

    Raises:
        MissingDependencyError: when Pinocchio is not installed.
        ArgumentError: when the finger is not a UrdfFinger.
    """
    if not isinstance(finger, UrdfFinger):
        raise ArgumentError(f"pinocchio_kinematics needs a UrdfFinger; got "
                          f"{type(finger).__name__}")
    hand = _PinHand(finger.model)
    hand.update(hand.configuration([finger], [np.asarray(theta, dtype=np.float64)]))
    return hand.link(finger, link)


@dataclass(frozen=True)
class PinocchioComparison:
    """How far dexkin's kinematics of URDF fingers are from Pinocchio's.

    Attributes:
        pose_error: the largest entry-wise difference of the ``(4, 4)`` poses, over every
            sample and frame (length units for the translation part).
        jacobian_error: the largest entry-wise difference of the body Jacobians.
        samples: the number of random configurations.
        frames: the frames compared, ``"finger/link"`` (``finger/<tip>`` for the tip frame).
    """

    pose_error: float
    jacobian_error: float
    samples: int
    frames: tuple[str, ...]

    def within(self, tol: float) -> bool:
        """Both errors at most ``tol``."""
        return self.pose_error <= tol and self.jacobian_error <= tol


def compare_with_pinocchio(fingers: UrdfFinger | Sequence[UrdfFinger], *, samples: int = 20,
                           seed: int = 0, links: bool = True) -> PinocchioComparison:
    """Compare forward kinematics and body Jacobians with Pinocchio at random configurations.

    Joint values are drawn uniformly within the limits (continuous joints in [−π, π]) for all
    fingers at once (they must come from one URDF).

    Args:
        fingers: one finger or the fingers of a hand.
        samples: the number of random configurations.
        seed: the random seed.
        links: also compare every URDF link on each finger's path (not only the tip frame).

    Raises:
        MissingDependencyError: when Pinocchio is missing.
        ArgumentError: when the fingers are not UrdfFingers from one URDF model.
    """
    fs = [fingers] if isinstance(fingers, UrdfFinger) else list(fingers)
    if not fs or not all(isinstance(f, UrdfFinger) for f in fs):
        raise ArgumentError("compare_with_pinocchio needs UrdfFinger s (from finger_from_urdf or "
                          "hand_from_urdf)")
    if len({id(f.model) for f in fs}) != 1:
        raise ArgumentError("compare_with_pinocchio: the fingers must come from one UrdfModel "
                          "(use hand_from_urdf)")
    hand = _PinHand(fs[0].model)
    rng = np.random.default_rng(seed)
    frames: list[tuple[UrdfFinger, str | None]] = []
    for f in fs:
        frames.append((f, None))
        if links:
            frames += [(f, ln) for ln in f.link_names]
    e_pose = e_jac = 0.0
    for _ in range(int(samples)):
        thetas = []
        for f in fs:
            lim = np.where(np.isfinite(f.joint_limits), f.joint_limits, [-np.pi, np.pi])
            thetas.append(rng.uniform(lim[:, 0], lim[:, 1]))
        hand.update(hand.configuration(fs, thetas))
        th_of = {id(f): th for f, th in zip(fs, thetas, strict=True)}
        for f, ln in frames:
            th = th_of[id(f)]
            g_pin, J_pin = hand.link(f, ln)
            if ln is None:
                g_dk, J_dk = f.pose_and_jacobian(th)
            else:
                g_dk, J_dk = f.urdf_link_pose(th, ln), f.urdf_link_jacobian(th, ln)
            e_pose = max(e_pose, float(np.max(np.abs(g_dk - g_pin))))
            e_jac = max(e_jac, float(np.max(np.abs(J_dk - J_pin))))
    names = tuple(f"{f.name}/{ln if ln is not None else '<tip>'}" for f, ln in frames)
    return PinocchioComparison(e_pose, e_jac, int(samples), names)
