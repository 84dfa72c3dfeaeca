"""Analysis of grasps (sect. 4): ranks, manipulability, determinacy, bases, classification."""

from dexkin.analysis.classification import Classification, Manipulability, classify, manipulability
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
    "DeterminacyTest",
    "GeneralizedBases",
    "Manipulability",
    "ManipulabilityTest",
    "SVDRank",
    "classify",
    "generalized_bases",
    "kinematically_determined",
    "left_null_space",
    "manipulability",
    "manipulable",
    "null_space",
    "range_space",
    "rank",
    "svd_rank",
]
