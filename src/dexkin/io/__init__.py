"""Scenario files in, results out: validated YAML scenarios and analysis reports.

:func:`load_scenario` reads and validates a scenario (docs/scenarios.md), :func:`build_scenario`
turns it into a :class:`~dexkin.grasp.Grasp` and a consistent state, and :func:`analyze` runs the
section-4 tests and the classification, giving a :class:`GraspAnalysis` with a text report
(:meth:`GraspAnalysis.as_text`) and a JSON-ready dictionary (:meth:`GraspAnalysis.as_dict`).
"""

from dexkin.io.report import GraspAnalysis, analyze, analyze_file
from dexkin.io.scenario import (
    FINGER_TYPES,
    SCHEMA_VERSION,
    SURFACE_TYPES,
    BuiltScenario,
    Scenario,
    ScenarioError,
    build_grasp,
    build_scenario,
    load_scenario,
    rpy_to_matrix,
    scenario_from_dict,
    scenario_from_yaml,
)

__all__ = [
    "FINGER_TYPES",
    "SCHEMA_VERSION",
    "SURFACE_TYPES",
    "BuiltScenario",
    "GraspAnalysis",
    "Scenario",
    "ScenarioError",
    "analyze",
    "analyze_file",
    "build_grasp",
    "build_scenario",
    "load_scenario",
    "rpy_to_matrix",
    "scenario_from_dict",
    "scenario_from_yaml",
]
