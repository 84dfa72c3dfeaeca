"""Fingers: forward kinematics ``g_pf(θ)`` and body Jacobians ``J_pf(θ)`` (paper §2.2).

:class:`Finger` is the interface; :class:`SerialChain` is an open chain of revolute and
prismatic :class:`Joint` s (product of exponentials, or from a DH table with
:meth:`SerialChain.from_dh`); :class:`FreeFinger` is a free-floating fingertip whose joint
velocity is its body twist.  :func:`inverse_kinematics` places a link frame at a target pose.
"""

from dexkin.fingers.chain import Finger, SerialChain
from dexkin.fingers.dh import DH_CONVENTIONS, dh_joints, dh_transform
from dexkin.fingers.free import FreeFinger
from dexkin.fingers.ik import IKResult, inverse_kinematics, pose_error, solve_ik
from dexkin.fingers.joint import JOINT_TYPES, Joint

__all__ = [
    "DH_CONVENTIONS",
    "JOINT_TYPES",
    "Finger",
    "FreeFinger",
    "IKResult",
    "Joint",
    "SerialChain",
    "dh_joints",
    "dh_transform",
    "inverse_kinematics",
    "pose_error",
    "solve_ik",
]
