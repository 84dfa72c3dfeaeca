"""``dexkin plan SCENARIO --goal GOAL.yaml --out PLAN``: plan, verify and write a motion.

Runs :func:`dexkin.app.plan.plan_command` (goal file, planner, independent verification, plan
file) and prints its summary; exit status 3 when the plan was written but failed its
verification.
"""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from dexkin.cli._common import (
    EXIT_SCENARIO_ERROR,
    MAX_BRACKET_DEPTH,
    ForceOption,
    ScenarioArgument,
    TracebackOption,
    _echo,
    _fail,
    _guarded,
    _integer,
    _out_path,
    _progress_line,
    _real,
    _rethrow_or_fail,
)

__all__ = ["EXIT_VERIFICATION_FAILED", "plan_command"]

#: Exit status when the plan was written but failed its independent verification.
EXIT_VERIFICATION_FAILED = 3

#: Largest --restarts (each restart is a full search; more is a typo, not a plan).
MAX_RESTARTS = 10_000


def plan_command(
    scenario: ScenarioArgument,
    goal: Annotated[str | None, typer.Option(
        "--goal", metavar="GOAL.yaml", help="The goal file (docs/planning.md). Required.")] = None,
    out: Annotated[str | None, typer.Option(
        "--out", metavar="FILE", help="The plan file to write (.npz or .json). Required; an "
                                      "existing file is kept unless --force.")] = None,
    force: ForceOption = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON summary instead of the "
                                                         "text summary.")] = False,
    reachability_depth: Annotated[str, typer.Option(
        "--reachability-depth", metavar="N",
        help=f"Deepest Lie brackets of the reachability test, from 1 to {MAX_BRACKET_DEPTH} "
             "(tried from depth 2 up; default 3).")] = "3",
    restarts: Annotated[str | None, typer.Option(
        "--restarts", metavar="N", help="Random restarts of the shooting planner (default 8; "
                                        "the constructive planners do not search).")] = None,
    seed: Annotated[str | None, typer.Option(
        "--seed", metavar="N", help="Seed of the shooting planner's restarts (default 0).")] = None,
    time_limit: Annotated[str | None, typer.Option(
        "--time-limit", metavar="SECONDS",
        help="Wall-time limit of the shooting planner's search: no restart starts after it "
             "and the running one stops at its next iteration (default: none).")] = None,
    modes: Annotated[str | None, typer.Option(
        "--modes", metavar="MODES",
        help="Motion modes, comma-separated: rolling (today's planners, the default) or "
             "rolling,gaiting (roll and finger-gait to the goal orientation; a phased plan "
             ".npz, docs/gaiting.md).")] = None,
    progress: Annotated[bool | None, typer.Option(
        "--progress/--no-progress", help="Print progress lines on stderr (default: when stderr "
                                         "is a terminal).")] = None,
    traceback: TracebackOption = False,
) -> None:
    """Plan a motion to a goal object pose and/or goal contacts, verify it, write the plan.

    Progress (reachability by Lie-bracket depth, the planner's restarts, the verification) goes
    to stderr when it is a terminal (or with --progress).

    The plan is verified by an independent re-integration of its inputs. Exit status 0 when the
    verification succeeds, 3 when the plan was written but failed its verification, 2 for a bad
    scenario, goal or option, or an unreachable goal (with the reason).
    """
    if goal is None:
        _fail("--goal is required (the goal file)", EXIT_SCENARIO_ERROR)
    if out is None:
        _fail("--out is required (the plan file to write)", EXIT_SCENARIO_ERROR)
    path = _out_path(out, force, "the plan file to write")
    depth = _integer(reachability_depth, "--reachability-depth", 1, MAX_BRACKET_DEPTH)
    search: dict[str, int | float] = {}
    if restarts is not None:
        search["restarts"] = _integer(restarts, "--restarts", 1, MAX_RESTARTS)
    if seed is not None:
        search["seed"] = _integer(seed, "--seed", 0, 2**63 - 1)
    if time_limit is not None:
        search["time_limit"] = _real(time_limit, "--time-limit")
    show = progress if progress is not None else sys.stderr.isatty()
    if modes is not None:
        from dexkin.app.plan import parse_modes
        from dexkin.exceptions import PlanningError

        try:
            chosen = parse_modes(modes)
        except PlanningError as exc:
            _fail(str(exc), EXIT_SCENARIO_ERROR)
        if "gaiting" in chosen:
            if restarts is not None or seed is not None:
                _fail("--restarts and --seed belong to the shooting planner; --modes "
                      "rolling,gaiting does not search", EXIT_SCENARIO_ERROR)
            _reorient(scenario, goal, path, force, as_json, search.get("time_limit"),
                      show, traceback)
            return
    res = None
    with _guarded(traceback, scenario):
        from dexkin.app.plan import plan_command as run_plan
        from dexkin.exceptions import GoalFileError

        try:
            res = run_plan(scenario, goal, path, as_json=as_json, force=force,
                           reachability_depth=depth, progress=_progress_line if show else None,
                           search=search)
        except GoalFileError as exc:  # names the goal file already
            _rethrow_or_fail(exc, traceback)
    assert res is not None
    _echo(res.text)
    if not res.success:
        raise typer.Exit(EXIT_VERIFICATION_FAILED)


def _reorient(scenario: str, goal: str, path: object, force: bool, as_json: bool,
              time_limit: float | None, show: bool, traceback: bool) -> None:
    """``--modes rolling,gaiting``: :func:`dexkin.app.plan.reorient_command`."""
    res = None
    with _guarded(traceback, scenario):
        from dexkin.app.plan import reorient_command
        from dexkin.exceptions import GoalFileError

        try:
            res = reorient_command(scenario, goal, str(path), as_json=as_json, force=force,
                                   time_limit=time_limit,
                                   progress=_progress_line if show else None)
        except GoalFileError as exc:  # names the goal file already
            _rethrow_or_fail(exc, traceback)
    assert res is not None
    _echo(res.text)
