"""The application layer: what the commands do, each step reachable from Python.

Between the library (``lie`` … ``viz``: the mathematics, no files) with the file formats of
:mod:`dexkin.io` below it, and the command line (:mod:`dexkin.cli`) above it.  Imports flow one
way: ``app`` imports ``io`` and the library; nothing in the library or in ``io`` imports
``app``; the CLI parses its arguments, calls ``app`` and prints.

* :mod:`dexkin.app.scenario`: :func:`build_scenario` turns a :class:`~dexkin.io.Scenario`
  (from :func:`dexkin.io.load_scenario`) into a :class:`~dexkin.grasp.Grasp` and a consistent
  state (:class:`BuiltScenario`); :func:`build_grasp` the grasp alone.
* :mod:`dexkin.app.report`: :func:`analyze` runs the section-4 tests, the classification, force
  closure and quality measures (and, on request, the controllability test of section 5),
  giving a :class:`GraspAnalysis` with a text report and a JSON-ready dictionary.
* :mod:`dexkin.app.motion`, :mod:`dexkin.app.solve`: :func:`motion_input` checks the motion
  inputs, :func:`solve_motion` solves the instantaneous kinematics (:class:`MotionSolution`).
* :mod:`dexkin.app.simulate`: :func:`simulate_scenario` integrates with constant inputs;
  :class:`SimulationSummary` reports the run.
* :mod:`dexkin.app.optimize`: :func:`optimize_grasp` moves the contacts over the object's
  surface to increase a quality measure (:class:`GraspOptimization` writes the improved
  scenario).
* :mod:`dexkin.app.render`: pictures of a trajectory whose grasp is rebuilt from the scenario
  it records.
* the drivers of ``dexkin plan``, ``bench``, ``sweep`` and ``replay`` (:mod:`dexkin.app.plan`,
  …).
"""

from dexkin.app.motion import SOLVE_MODES, MotionInput, MotionInputError, motion_input
from dexkin.app.optimize import (
    MEASURE_ALIASES,
    OPTIMIZE_MEASURES,
    GraspOptimization,
    OptimizeError,
    measure_name,
    optimize_grasp,
)
from dexkin.app.report import CONTROLLABILITY_SYSTEMS, GraspAnalysis, analyze, analyze_file
from dexkin.app.scenario import BuiltScenario, build_grasp, build_scenario
from dexkin.app.simulate import SimulationSummary, simulate_scenario
from dexkin.app.solve import MotionSolution, solve_motion

__all__ = [
    "CONTROLLABILITY_SYSTEMS",
    "MEASURE_ALIASES",
    "OPTIMIZE_MEASURES",
    "SOLVE_MODES",
    "BuiltScenario",
    "GraspAnalysis",
    "GraspOptimization",
    "MotionInput",
    "MotionInputError",
    "MotionSolution",
    "OptimizeError",
    "SimulationSummary",
    "analyze",
    "analyze_file",
    "build_grasp",
    "build_scenario",
    "measure_name",
    "motion_input",
    "optimize_grasp",
    "simulate_scenario",
    "solve_motion",
]
