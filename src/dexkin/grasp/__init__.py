"""Hands and grasps: fingers on a palm, an object, contacts; states (θ, g_po, η); the matrices."""

from dexkin.grasp.contacts import (
    Friction,
    GraspContact,
    PointContact,
    SurfaceContact,
    frame_from_normal,
)
from dexkin.grasp.conversions import PalmAxes, to_blockwise, to_palm_axes
from dexkin.grasp.grasp import Grasp, GraspKinematics, GraspState
from dexkin.grasp.layout import GraspLayout, SurfaceGroup

__all__ = ["Friction", "Grasp", "GraspContact", "GraspKinematics", "GraspLayout", "GraspState",
           "PalmAxes", "PointContact", "SurfaceContact", "SurfaceGroup", "frame_from_normal",
           "to_blockwise", "to_palm_axes"]
