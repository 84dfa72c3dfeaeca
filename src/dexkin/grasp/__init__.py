"""Hands and grasps: fingers on a palm, an object, contacts; states (θ, g_po, η); the matrices."""

from dexkin.grasp.contacts import Friction, GraspContact, frame_from_normal
from dexkin.grasp.grasp import Grasp, GraspKinematics, GraspState

__all__ = ["Friction", "Grasp", "GraspContact", "GraspKinematics", "GraspState",
           "frame_from_normal"]
