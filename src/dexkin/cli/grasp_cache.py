"""``dexkin grasp-cache SCENARIO --count N --out grasps.npz``: N verified stable grasps, one file.

Runs :func:`dexkin.app.grasp_cache.grasp_cache_command` (candidates around the scenario's
grasp, closure, joint limits, force closure, no penetration; docs/grasp_cache.md) and prints
its summary.
"""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from dexkin.cli._common import (
    ForceOption,
    ScenarioArgument,
    TracebackOption,
    _echo,
    _guarded,
    _integer,
    _out_path,
    _progress_line,
    _real,
    _required,
)

__all__ = ["grasp_cache_command"]

#: Largest --count and --max-tries (the library's MAX_COUNT, written out so that the help
#: needs no import of the library; a test keeps them equal).
MAX_COUNT = 100_000
MAX_TRIES = 10_000_000


def grasp_cache_command(
    scenario: ScenarioArgument,
    count: Annotated[str | None, typer.Option(
        "--count", metavar="N", help=f"Grasps to write, from 1 to {MAX_COUNT}. Required.")] = None,
    out: Annotated[str | None, typer.Option(
        "--out", metavar="FILE", help="The .npz file to write. Required; an existing file is "
                                      "kept unless --force.")] = None,
    seed: Annotated[str, typer.Option(
        "--seed", metavar="S", help="Seed of the candidates (default 0).")] = "0",
    theta_sigma: Annotated[str, typer.Option(
        "--theta-sigma", metavar="RAD",
        help="Standard deviation of the joint-angle perturbations (default 0.15).")] = "0.15",
    max_tries: Annotated[str | None, typer.Option(
        "--max-tries", metavar="N",
        help="Most candidates tried (default 50 per grasp asked for).")] = None,
    force: ForceOption = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON summary instead of the "
                                                         "text summary.")] = False,
    progress: Annotated[bool | None, typer.Option(
        "--progress/--no-progress", help="Print a line per round of candidates on stderr "
                                         "(default: when stderr is a terminal).")] = None,
    traceback: TracebackOption = False,
) -> None:
    """Write N verified stable grasps of the scenario's hand and object (for initial states).

    Candidates are the scenario's joint angles perturbed at random and projected onto closure;
    kept are those closed within the scenario's tolerance, within the joint limits, in force
    closure (margin > 0) and without penetration (contact-free links and finger pairs). Prints
    how many were tried and why the others were rejected. Exit status 2 for a bad scenario or
    option, or when fewer than N grasps are found within --max-tries.
    """
    n = _integer(_required(count, "--count"), "--count", 1, MAX_COUNT)
    path = _out_path(out, force, "the grasp-cache file to write")
    s = _integer(seed, "--seed", 0, 2**63 - 1)
    sigma = _real(theta_sigma, "--theta-sigma")
    tries = None if max_tries is None else _integer(max_tries, "--max-tries", 1, MAX_TRIES)
    show = progress if progress is not None else sys.stderr.isatty()
    res = None
    with _guarded(traceback, scenario):
        from dexkin.app.grasp_cache import grasp_cache_command as run

        res = run(scenario, path, count=n, seed=s, force=force, as_json=as_json,
                  theta_sigma=sigma, max_tries=tries,
                  progress=_progress_line if show else None)
    assert res is not None
    _echo(res.text)
