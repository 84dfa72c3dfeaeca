"""Scenario files in, results out: validated YAML scenarios and analysis reports.

:func:`load_scenario` reads and validates a scenario (docs/scenarios.md), :func:`build_scenario`
turns it into a :class:`~dexkin.grasp.Grasp` and a consistent state, and :func:`analyze` runs the
section-4 tests and the classification, giving a :class:`GraspAnalysis` with a text report
(:meth:`GraspAnalysis.as_text`) and a JSON-ready dictionary (:meth:`GraspAnalysis.as_dict`).
:func:`solve_motion` solves the instantaneous kinematics for given motion inputs (object twist,
contact rates, joint velocities; checked by :func:`motion_input`) and gives a
:class:`MotionSolution` reported the same ways; :func:`simulate_scenario` integrates a scenario
with constant inputs and :class:`SimulationSummary` reports the run.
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
from dexkin.io.solve_report import (
    SOLVE_MODES,
    MotionInput,
    MotionInputError,
    MotionSolution,
    SimulationSummary,
    motion_input,
    simulate_scenario,
    solve_motion,
)

__all__ = [
    "FINGER_TYPES",
    "SCHEMA_VERSION",
    "SOLVE_MODES",
    "SURFACE_TYPES",
    "BuiltScenario",
    "GraspAnalysis",
    "MotionInput",
    "MotionInputError",
    "MotionSolution",
    "Scenario",
    "ScenarioError",
    "SimulationSummary",
    "analyze",
    "analyze_file",
    "build_grasp",
    "build_scenario",
    "load_scenario",
    "motion_input",
    "rpy_to_matrix",
    "scenario_from_dict",
    "scenario_from_yaml",
    "simulate_scenario",
    "solve_motion",
]
