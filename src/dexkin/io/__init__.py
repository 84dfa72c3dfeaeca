"""Scenario files in, results out: validated YAML scenarios and analysis reports.

:func:`load_scenario` reads and validates a scenario (docs/scenarios.md), :func:`build_scenario`
turns it into a :class:`~dexkin.grasp.Grasp` and a consistent state, and :func:`analyze` runs the
section-4 tests and the classification, giving a :class:`GraspAnalysis` with a text report
(:meth:`GraspAnalysis.as_text`) and a JSON-ready dictionary (:meth:`GraspAnalysis.as_dict`).
:func:`solve_motion` solves the instantaneous kinematics for given motion inputs (object twist,
contact rates, joint velocities; checked by :func:`motion_input`) and gives a
:class:`MotionSolution` reported the same ways; :func:`simulate_scenario` integrates a scenario
with constant inputs and :class:`SimulationSummary` reports the run.  :func:`analyze` also
reports force closure, its margin and quality measures (and, on request, the controllability
test of section 5); :func:`optimize_grasp` moves the contacts over the object's surface to
increase a quality measure and gives a :class:`GraspOptimization` that writes the improved
scenario.
"""

from dexkin.io.optimize import (
    MEASURE_ALIASES,
    OPTIMIZE_MEASURES,
    GraspOptimization,
    OptimizeError,
    measure_name,
    optimize_grasp,
)
from dexkin.io.report import CONTROLLABILITY_SYSTEMS, GraspAnalysis, analyze, analyze_file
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
    scenario_from_metadata,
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
    "CONTROLLABILITY_SYSTEMS",
    "FINGER_TYPES",
    "MEASURE_ALIASES",
    "OPTIMIZE_MEASURES",
    "SCHEMA_VERSION",
    "SOLVE_MODES",
    "SURFACE_TYPES",
    "BuiltScenario",
    "GraspAnalysis",
    "GraspOptimization",
    "MotionInput",
    "MotionInputError",
    "MotionSolution",
    "OptimizeError",
    "Scenario",
    "ScenarioError",
    "SimulationSummary",
    "analyze",
    "analyze_file",
    "build_grasp",
    "build_scenario",
    "load_scenario",
    "measure_name",
    "motion_input",
    "optimize_grasp",
    "rpy_to_matrix",
    "scenario_from_dict",
    "scenario_from_metadata",
    "scenario_from_yaml",
    "simulate_scenario",
    "solve_motion",
]
