"""Grasps shared by the grasp tests."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.fingers import FreeFinger, Joint, SerialChain
from dexkin.grasp import Grasp, GraspContact
from dexkin.lie import se3
from dexkin.surfaces import Ellipsoid, Sphere, Torus


def six_joint_finger(name: str, base_x: float) -> SerialChain:
    """A 6-joint arm (RRR wrist-like plus offsets, one prismatic joint) on the palm."""
    joints = [
        Joint("revolute", [0, 0, 1], [0, 0, 0]),
        Joint("revolute", [0, 1, 0], [0, 0, 0.05]),
        Joint("prismatic", [0, 0, 1]),
        Joint("revolute", [1, 0, 0], [0, 0, 0.25]),
        Joint("revolute", [0, 1, 0], [0, 0, 0.25]),
        Joint("revolute", [0, 0, 1], [0, 0, 0.25]),
    ]
    tip = se3.from_rotation_translation(np.eye(3), [0, 0, 0.3])
    base = se3.from_rotation_translation(np.eye(3), [base_x, 0, 0])
    return SerialChain(joints, tip=tip, base=base, name=name)


def articulated_grasp() -> tuple[Grasp, np.ndarray, np.ndarray]:
    """An ellipsoid held by a 6-joint finger with a toroidal tip (pure rolling) and a free
    spherical fingertip (rolling with spin); returns (grasp, object pose, eta)."""
    fingers = [six_joint_finger("arm", -0.2), FreeFinger("tip")]
    tip_pose = se3.from_rotation_translation(np.eye(3), [0, 0, 0.02])
    contacts = [
        GraspContact("arm", "pure_rolling", surface=Torus(0.05, 0.02), surface_pose=tip_pose),
        GraspContact("tip", "rolling", surface=Sphere(0.03)),
    ]
    obj_surf_pose = se3.exp(np.array([0.01, 0.0, -0.02, 0.1, 0.2, 0.0]))
    grasp = Grasp(fingers, contacts, object_surface=Ellipsoid(0.12, 0.1, 0.08),
                  object_surface_pose=obj_surf_pose)
    g_po = se3.exp(np.array([0.0, 0.05, 0.42, 0.2, -0.1, 0.3]))
    eta = np.array([[0.3, 2.8, 0.4, 0.3, 0.5], [-0.2, 0.3, 0.1, -0.4, 1.2]])
    return grasp, g_po, eta


@pytest.fixture(scope="module")
def articulated():
    grasp, g_po, eta = articulated_grasp()
    state = grasp.state(g_po, eta=eta)
    return grasp, state
