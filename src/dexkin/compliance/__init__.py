"""Compliant and synergy-actuated grasps: stiffness, quasi-static maps, manipulability.

What SynGrasp (Malvezzi et al., IEEE RAM 2015) analyses, on dexkin's G and J_h (any contact
model: the rows of G and J_h are those each contact transmits, so soft fingers carry their
torsional row), with or without the geometric terms of a loaded grasp.  See docs/compliance.md.
"""

from dexkin.compliance.geometric import (
    GEOMETRIC_FD_STEP,
    GeometricTerms,
    LoadedStiffness,
    geometric_stiffness,
    geometric_terms,
    loaded_object_stiffness,
)
from dexkin.compliance.quasistatic import (
    InternalForces,
    LinearMaps,
    QuasistaticMaps,
    QuasistaticSolution,
    RigidBodyMotions,
    controllable_internal_forces,
    loaded_quasistatic_maps,
    quasistatic,
    quasistatic_maps,
    rigid_body_motions,
)
from dexkin.compliance.stiffness import (
    StiffnessModel,
    contact_rows,
    contact_stiffness,
    equivalent_contact_stiffness,
    joint_stiffness,
    object_stiffness,
)
from dexkin.compliance.synergies import (
    Manipulability,
    QualityIndices,
    force_manipulability,
    kinematic_manipulability,
    quality_indices,
)

__all__ = [
    "GEOMETRIC_FD_STEP",
    "GeometricTerms",
    "InternalForces",
    "LinearMaps",
    "LoadedStiffness",
    "Manipulability",
    "QualityIndices",
    "QuasistaticMaps",
    "QuasistaticSolution",
    "RigidBodyMotions",
    "StiffnessModel",
    "contact_rows",
    "contact_stiffness",
    "controllable_internal_forces",
    "equivalent_contact_stiffness",
    "force_manipulability",
    "geometric_stiffness",
    "geometric_terms",
    "joint_stiffness",
    "kinematic_manipulability",
    "loaded_object_stiffness",
    "loaded_quasistatic_maps",
    "object_stiffness",
    "quality_indices",
    "quasistatic",
    "quasistatic_maps",
    "rigid_body_motions",
]
