"""Trajectories for pictures: loading, the grasp behind them, traces in the bodies' frames."""

from __future__ import annotations

import os
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from dexkin.exceptions import ArgumentError
from dexkin.grasp import Grasp
from dexkin.lie import se3
from dexkin.trajectory import Trajectory
from dexkin.viz.geometry import transform
from dexkin.viz.scene import n_chain_joints

__all__ = ["Traces", "as_trajectory", "body_traces", "resolve_grasp"]

F = NDArray[np.float64]


def as_trajectory(traj: Trajectory | str | os.PathLike[str]) -> Trajectory:
    """The trajectory itself, or the one in a ``.npz`` / ``.json`` file; at least one sample."""
    t = traj if isinstance(traj, Trajectory) else Trajectory.load(Path(traj))
    if len(t) < 1:
        raise ArgumentError("the trajectory has no samples; nothing to draw")
    return t


def resolve_grasp(traj: Trajectory, grasp: Grasp | None) -> Grasp | None:
    """The grasp to draw a trajectory with: the given one, checked against the trajectory.

    None draws only what the arrays hold (points, frames, paths).  The grasp a trajectory file
    records as its scenario (``traj.metadata["scenario_yaml"]``) is rebuilt by the application
    layer (:func:`dexkin.app.render.trajectory_grasp`), which then calls the functions here.

    Raises:
        ArgumentError: when the grasp does not match the trajectory (number of contacts, of
            chain joints).
    """
    if grasp is None:
        return None
    k = traj.contact_point.shape[1]
    n = traj.theta.shape[1]
    if grasp.m != k or n_chain_joints(grasp) != n:
        raise ArgumentError(
            f"the grasp does not match the trajectory: the grasp has {grasp.m} contacts and "
            f"{n_chain_joints(grasp)} chain joints, the trajectory {k} contacts and {n} joint "
            "angles")
    return grasp


class Traces(NamedTuple):
    """Contact traces in the frames of the bodies, ``(N, k, 3)`` each.

    Attributes:
        object_points: contact points in the object frame (``g_po⁻¹ p``).
        object_normals: the object's outward normals there (object axes).
        finger_points: contact points in the frame of the link carrying each contact.
        finger_normals: the finger's outward normals there (link axes; minus the object's).
    """

    object_points: F
    object_normals: F
    finger_points: F
    finger_normals: F


def body_traces(traj: Trajectory) -> Traces:
    """Where the contacts went on each body (see :class:`Traces`)."""
    g_op = se3.inverse(traj.object_pose)[:, None]  # (N, 1, 4, 4)
    g_lp = se3.inverse(traj.tip_pose)  # (N, k, 4, 4)
    n = traj.contact_normal
    return Traces(
        transform(g_op, traj.contact_point),
        np.einsum("...ij,...j->...i", g_op[..., :3, :3], n),
        transform(g_lp, traj.contact_point),
        -np.einsum("...ij,...j->...i", g_lp[..., :3, :3], n),
    )
