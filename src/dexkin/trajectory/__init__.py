"""Trajectories: integrate (θ, g_po, η) over time with closure kept; events; files.

One state (:func:`simulate`) or B at once (:func:`dexkin.trajectory.batched.simulate_batch`).
"""

from dexkin.trajectory.batched import BATCH_MODES, BatchTrajectory, simulate_batch
from dexkin.trajectory.simulate import MODES, SimulationOptions, simulate
from dexkin.trajectory.trajectory import ARRAY_KEYS, Event, Trajectory

__all__ = ["ARRAY_KEYS", "BATCH_MODES", "MODES", "BatchTrajectory", "Event", "SimulationOptions",
           "Trajectory", "simulate", "simulate_batch"]
