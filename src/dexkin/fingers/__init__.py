"""Fingers: forward kinematics ``g_pf(θ)`` and body Jacobians ``J_pf(θ)`` (paper §2.2).

:class:`Finger` is the interface (:meth:`Finger.chain_arrays` gives a serial chain's
screws, coupling and frames as :class:`ChainArrays`); :class:`SerialChain` is an open chain of
revolute and prismatic :class:`Joint` s (product of exponentials, or from a DH table with
:meth:`SerialChain.from_dh`); :class:`FreeFinger` is a free-floating fingertip whose joint
velocity is its body twist.  :func:`inverse_kinematics` places a link frame at a target pose.
:func:`finger_from_urdf` and :func:`hand_from_urdf` convert URDF chains into
:class:`UrdfFinger` s (serial chains that know their URDF link frames and collision
primitives; needs yourdfpy, imported lazily); :func:`finger_from_mjcf` and
:func:`hand_from_mjcf` convert MJCF body paths, compiled by MuJoCo, into :class:`MjcfFinger` s
(:mod:`dexkin.fingers.mjcf`; needs MuJoCo, imported lazily).
"""

from dexkin.fingers.chain import SerialChain
from dexkin.fingers.dh import DH_CONVENTIONS, DHConvention, dh_joints, dh_transform
from dexkin.fingers.finger import ChainArrays, Finger
from dexkin.fingers.free import FreeFinger
from dexkin.fingers.ik import IKResult, inverse_kinematics, pose_error, solve_ik
from dexkin.fingers.joint import JOINT_TYPES, Joint, JointType
from dexkin.fingers.mjcf import MjcfFinger, MjcfModel, finger_from_mjcf, hand_from_mjcf, load_mjcf
from dexkin.fingers.urdf import (
    BOX_FACES,
    SHIPPED_HANDS,
    SHIPPED_MJCF_HANDS,
    BoxFace,
    CapsuleEnd,
    FingerSurface,
    UrdfCollision,
    UrdfFinger,
    UrdfModel,
    finger_from_urdf,
    hand_from_urdf,
    load_urdf,
    shipped_hand_path,
)

__all__ = [
    "BOX_FACES",
    "DH_CONVENTIONS",
    "JOINT_TYPES",
    "SHIPPED_HANDS",
    "SHIPPED_MJCF_HANDS",
    "BoxFace",
    "CapsuleEnd",
    "ChainArrays",
    "DHConvention",
    "Finger",
    "FingerSurface",
    "FreeFinger",
    "IKResult",
    "Joint",
    "JointType",
    "MjcfFinger",
    "MjcfModel",
    "SerialChain",
    "UrdfCollision",
    "UrdfFinger",
    "UrdfModel",
    "dh_joints",
    "dh_transform",
    "finger_from_mjcf",
    "finger_from_urdf",
    "hand_from_mjcf",
    "hand_from_urdf",
    "inverse_kinematics",
    "load_mjcf",
    "load_urdf",
    "pose_error",
    "shipped_hand_path",
    "solve_ik",
]
