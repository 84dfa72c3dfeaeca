"""``dexkin optimize-grasp``: move the contacts to increase a quality measure.

Runs :func:`dexkin.app.optimize_grasp` and writes the improved scenario
(:class:`~dexkin.app.GraspOptimization`).
"""

from __future__ import annotations

from typing import Annotated

import typer

from dexkin.cli._common import (
    CONE_CHOICES,
    EXIT_SCENARIO_ERROR,
    MAX_CONE_EDGES,
    MAX_OPTIMIZE_STEPS,
    MEASURE_CHOICES,
    ConeOption,
    EdgesOption,
    ForceOption,
    ScenarioArgument,
    TracebackOption,
    _choice,
    _echo,
    _fail,
    _guarded,
    _integer,
    _load,
    _out_path,
    _read_text,
    _real,
)

__all__ = ["optimize_command"]

_MEASURES_HELP = ", ".join(MEASURE_CHOICES)


def optimize_command(
    scenario: ScenarioArgument,
    measure: Annotated[str | None, typer.Option(
        "--measure", metavar="M", help=f"The quality measure to increase: {_MEASURES_HELP} "
                                       "(eps = epsilon_l1). Required.")] = None,
    out: Annotated[str | None, typer.Option(
        "--out", metavar="IMPROVED.yaml", help="The improved scenario to write. Required; an "
                                               "existing file is kept unless --force.")] = None,
    steps: Annotated[str, typer.Option(
        "--steps", metavar="N", help=f"The most ascent steps (from 0 to {MAX_OPTIMIZE_STEPS})."
    )] = "50",
    step_size: Annotated[str | None, typer.Option(
        "--step-size", metavar="S", help="Length moved by the fastest contact in a step's "
                                         "first trial (default: 0.1 x the object surface's "
                                         "length scale).")] = None,
    cone: ConeOption = "linearized",
    edges: EdgesOption = "8",
    force: ForceOption = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON summary instead of the "
                                                         "text summary.")] = False,
    traceback: TracebackOption = False,
) -> None:
    """Move the contacts over the object's surface to increase a quality measure.

    Gradient ascent of the measure over the contacts' object coordinates alpha_o (psi and
    alpha_f kept); free fingertips follow by closure, chain fingers by inverse kinematics (the
    ascent stops where a finger cannot follow). Writes the improved scenario (the contacts'
    eta, and the theta / pose of fingers that gave one, updated) and prints the measure before
    and after, the steps taken and each contact's alpha_o before and after. Needs surfaces and
    friction data at every contact.
    """
    text = ""
    with _guarded(traceback, scenario):
        if measure is None:
            _fail(f"--measure is required (one of: {_MEASURES_HELP})", EXIT_SCENARIO_ERROR)
        from dexkin.app import OptimizeError, build_scenario, measure_name, optimize_grasp

        try:
            name = measure_name(measure)
        except OptimizeError as exc:
            _fail(f"--measure: {exc}", EXIT_SCENARIO_ERROR)
        n_steps = _integer(steps, "--steps", 0, MAX_OPTIMIZE_STEPS)
        h = None if step_size is None else _real(step_size, "--step-size")
        cone_ = _choice(cone, "--cone", CONE_CHOICES)
        n_edges = _integer(edges, "--edges", 3, MAX_CONE_EDGES)
        path = _out_path(out, force, "the improved scenario to write")
        scn = _load(scenario, traceback)
        yaml_text = _read_text(scenario)
        result = optimize_grasp(build_scenario(scn), name, steps=n_steps, step_size=h,
                                n_edges=n_edges, cone=cone_, source=yaml_text,
                                source_name=scenario)
        written = result.write(path, overwrite=force)
        text = result.as_json(written) if as_json else result.as_text(written)
    _echo(text)
