"""``dexkin analyze SCENARIO``: the report of a grasp scenario (:func:`dexkin.app.analyze`)."""

from __future__ import annotations

from typing import Annotated

import typer

from dexkin.cli._common import (
    CONE_CHOICES,
    MAX_BRACKET_DEPTH,
    MAX_CONE_EDGES,
    SYSTEM_CHOICES,
    ConeOption,
    EdgesOption,
    RankTolOption,
    ScenarioArgument,
    TracebackOption,
    _choice,
    _echo,
    _guarded,
    _integer,
    _load,
    _rank_tol,
)

__all__ = ["analyze_command"]


def analyze_command(
    scenario: ScenarioArgument,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON object instead of the "
                                                         "text report.")] = False,
    rank_tol: RankTolOption = None,
    cone: ConeOption = "linearized",
    edges: EdgesOption = "8",
    controllability: Annotated[bool, typer.Option(
        "--controllability", help="Add the Lie-algebra rank test of eqs. (25)/(26) (section 5; "
                                  "takes seconds).")] = False,
    depth: Annotated[str, typer.Option(
        "--depth", metavar="N", help="Longest Lie brackets of --controllability (from 1 to "
                                     f"{MAX_BRACKET_DEPTH}).")] = "3",
    system: Annotated[str, typer.Option(
        "--system", metavar="eq25|eq26", help="The system of --controllability: eq25 (inputs "
                                              "V~_ocg) or eq26 (inputs theta_dot_gf).")] = "eq25",
    traceback: TracebackOption = False,
) -> None:
    """Analyse a grasp scenario.

    Prints the dimensions, ranks, the manipulability and determinacy tests with their margins,
    the classification and the closure residual; with friction data at the contacts, force
    closure with its margin and the quality measures; with --controllability, the Lie-algebra
    rank test of section 5.
    """
    out = ""
    with _guarded(traceback, scenario):
        tol = _rank_tol(rank_tol)
        cone_ = _choice(cone, "--cone", CONE_CHOICES)
        n_edges = _integer(edges, "--edges", 3, MAX_CONE_EDGES)
        depth_ = _integer(depth, "--depth", 1, MAX_BRACKET_DEPTH)
        system_ = _choice(system, "--system", SYSTEM_CHOICES)
        from dexkin.app import analyze, build_scenario

        scn = _load(scenario, traceback)  # its messages name the file
        result = analyze(build_scenario(scn), rank_tol=tol, cone=cone_, n_edges=n_edges,
                         controllability=controllability, depth=depth_, system=system_)
        out = result.as_json() if as_json else result.as_text(scenario)
    _echo(out)
