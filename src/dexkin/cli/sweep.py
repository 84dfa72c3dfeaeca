"""``dexkin sweep SCENARIO --samples N --out DIR``: the analysis over sampled states.

Parses the options and runs :func:`dexkin.app.sweep.sweep_output` (chunked, resumable, on Dask
by default).  The bounds of ``--seed`` and ``--connect-timeout`` are the sweep's own
(:data:`dexkin.app.sweep.MAX_SEED`, :data:`~dexkin.app.sweep.MAX_CONNECT_TIMEOUT`).
"""

from __future__ import annotations

from typing import Annotated

import typer

from dexkin.cli._common import (
    EXIT_SCENARIO_ERROR,
    ScenarioArgument,
    TracebackOption,
    _choice,
    _echo,
    _fail,
    _guarded,
    _integer,
    _nonnegative,
    _real,
    _rethrow_or_fail,
)

__all__ = ["sweep_command"]


def sweep_command(
    scenario: ScenarioArgument,
    samples: Annotated[str | None, typer.Option(
        "--samples", metavar="N", help="Number of sampled states. Required.")] = None,
    out: Annotated[str | None, typer.Option(
        "--out", metavar="DIR", help="Output directory of chunk files; re-running the same "
                                     "command resumes. Required.")] = None,
    chunk_size: Annotated[str, typer.Option("--chunk-size", metavar="N",
                                            help="States per chunk file.")] = "10000",
    seed: Annotated[str, typer.Option("--seed", metavar="S",
                                      help="Random seed (chunk k uses S + k).")] = "0",
    mode: Annotated[str, typer.Option(
        "--mode", metavar="random|grid", help="Gaussian perturbations of size sigma, or a "
                                              "regular grid from -sigma to +sigma.")] = "random",
    vary: Annotated[str | None, typer.Option(
        "--vary", metavar="joints|contacts|pose", help="What varies (comma-separated, or all); "
                                                       "default: the groups with a sigma > 0 "
                                                       "(the joints).")] = None,
    theta_sigma: Annotated[str | None, typer.Option(
        "--theta-sigma", metavar="X", help="Size of the joint-angle samples (default 0.05 when "
                                           "the joints vary).")] = None,
    pose_sigma: Annotated[str | None, typer.Option(
        "--pose-sigma", metavar="X", help="Size of the object-pose twist samples.")] = None,
    eta_sigma: Annotated[str | None, typer.Option(
        "--eta-sigma", metavar="X", help="Size of the contact-coordinate samples.")] = None,
    fmt: Annotated[str, typer.Option("--format", metavar="npz|parquet")] = "npz",
    scheduler: Annotated[str, typer.Option(
        "--scheduler", metavar="auto|inprocess|dask|ADDRESS",
        help="auto: a local Dask cluster (in process without Dask); inprocess: no Dask; or a "
             "Dask scheduler address such as tcp://host:8786.")] = "auto",
    connect_timeout: Annotated[str, typer.Option(
        "--connect-timeout", metavar="SECONDS", help="How long to wait for a scheduler "
                                                     "address.")] = "5",
    no_progress: Annotated[bool, typer.Option("--no-progress", help="No progress display on "
                                                                    "stderr.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON summary.")] = False,
    traceback: TracebackOption = False,
) -> None:
    """Run the analysis over sampled states in chunks, on Dask by default (resumable)."""
    text = ""
    with _guarded(traceback, scenario):
        if samples is None:
            _fail("--samples is required (the number of sampled states)", EXIT_SCENARIO_ERROR)
        n = _integer(samples, "--samples", 1)
        if out is None:
            _fail("--out is required (the output directory)", EXIT_SCENARIO_ERROR)
        from dexkin.app.sweep import FORMATS, MAX_CONNECT_TIMEOUT, MAX_SEED, MODES, sweep_output
        from dexkin.exceptions import SchedulerError

        timeout = _real(connect_timeout, "--connect-timeout", 0.0, MAX_CONNECT_TIMEOUT)
        try:
            text = sweep_output(
                scenario, samples=n, out=out,
                chunk_size=_integer(chunk_size, "--chunk-size", 1),
                seed=_integer(seed, "--seed", 0, MAX_SEED),
                theta_sigma=None if theta_sigma is None else _nonnegative(theta_sigma,
                                                                          "--theta-sigma"),
                pose_sigma=None if pose_sigma is None else _nonnegative(pose_sigma,
                                                                        "--pose-sigma"),
                eta_sigma=None if eta_sigma is None else _nonnegative(eta_sigma, "--eta-sigma"),
                fmt=_choice(fmt, "--format", FORMATS), mode=_choice(mode, "--mode", MODES),
                vary=vary, scheduler=scheduler, connect_timeout=timeout,
                progress=not no_progress, json_output=as_json)
        except SchedulerError as exc:  # not about the scenario: printed as it is
            _rethrow_or_fail(exc, traceback)
    _echo(text)
