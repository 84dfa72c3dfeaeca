"""Analysis of grasps (sect. 4): ranks, manipulability, determinacy, bases, classification.

The tests and solves are written once, in :mod:`dexkin.analysis.core` (on arrays, batched);
these functions are its validated fronts, and :mod:`dexkin.fast.analysis` its batch front.
"""

from dexkin.analysis.classification import Classification, Manipulability, classify, manipulability
from dexkin.analysis.controllability import (
    ControllabilityReport,
    System,
    controllability,
    input_fields,
)
from dexkin.analysis.instantaneous import (
    ForwardSolution,
    InverseMode,
    InverseSolution,
    MotionReport,
    feasible_joint_projector,
    feasible_object_projector,
    motion_report,
    pinv,
    project_joint_velocity,
    project_object_velocity,
    solve_forward,
    solve_inverse,
)
from dexkin.analysis.kinematic import (
    DeterminacyTest,
    GeneralizedBases,
    ManipulabilityTest,
    generalized_bases,
    kinematically_determined,
    manipulable,
)
from dexkin.analysis.linalg import SVDRank, left_null_space, null_space, range_space, rank, svd_rank

__all__ = [
    "Classification",
    "ControllabilityReport",
    "DeterminacyTest",
    "ForwardSolution",
    "GeneralizedBases",
    "InverseMode",
    "InverseSolution",
    "Manipulability",
    "ManipulabilityTest",
    "MotionReport",
    "SVDRank",
    "System",
    "classify",
    "controllability",
    "feasible_joint_projector",
    "feasible_object_projector",
    "generalized_bases",
    "input_fields",
    "kinematically_determined",
    "left_null_space",
    "manipulability",
    "manipulable",
    "motion_report",
    "null_space",
    "pinv",
    "project_joint_velocity",
    "project_object_velocity",
    "range_space",
    "rank",
    "solve_forward",
    "solve_inverse",
    "svd_rank",
]
