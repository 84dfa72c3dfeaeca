"""Cross-checks against physics and robotics libraries (optional extras, imported lazily).

* :mod:`dexkin.physics.pinocchio` compares the forward kinematics and Jacobians of URDF fingers
  with Pinocchio's (``pip install 'dexkin[pinocchio]'``).
* :mod:`dexkin.physics.mujoco_replay` replays a trajectory in MuJoCo — fingers driven along the
  trajectory's joint path, the object free — and reports how far the simulated object and
  contacts depart from dexkin's prediction (``pip install 'dexkin[mujoco]'``); the MuJoCo
  model of a grasp is built by :mod:`dexkin.physics.mujoco_model`.  Replaying a trajectory
  *file* (``dexkin replay``) is the application layer's: :func:`dexkin.app.replay.replay_file`.
* :mod:`dexkin.physics.mujoco_phases` replays a phased plan (rolls and gait steps) in one MuJoCo
  run, contacts breaking and making where the plan says.

Importing this package imports neither library; each function imports what it needs and raises
a one-line :class:`~dexkin.exceptions.DexkinError` naming the extra to install when it is
missing.
"""

from dexkin.physics.mujoco_grasp import MujocoGrasp, grasp_from_mujoco
from dexkin.physics.mujoco_model import MujocoSettings, build_mjcf
from dexkin.physics.mujoco_phases import PhasedReplayReport, PhaseReplay, replay_phased
from dexkin.physics.mujoco_replay import ReplayReport, replay_mujoco
from dexkin.physics.pinocchio import (
    PinocchioComparison,
    compare_with_pinocchio,
    pinocchio_kinematics,
)

__all__ = [
    "MujocoGrasp",
    "MujocoSettings",
    "PhaseReplay",
    "PhasedReplayReport",
    "PinocchioComparison",
    "ReplayReport",
    "build_mjcf",
    "compare_with_pinocchio",
    "grasp_from_mujoco",
    "pinocchio_kinematics",
    "replay_mujoco",
    "replay_phased",
]
