"""The ``dexkin`` command line (docs/cli.md): a typer app, one module per command group.

Commands, in the order ``dexkin --help`` lists them:

* ``dexkin analyze SCENARIO [--json] [--cone linearized|exact] [--edges N] [--controllability
  [--depth N] [--system eq25|eq26]]`` (:mod:`dexkin.cli.analyze`): ranks, the section-4 tests,
  the classification, force closure and quality (with friction data), and the controllability
  test of section 5;
* ``dexkin solve SCENARIO --object-twist ... [--contact-rates ...] | --contact-rates ... |
  --joint-velocities ... [--weights ...] [--json]`` and ``dexkin simulate SCENARIO <inputs as
  for solve> --duration T [--steps N] --out FILE [--force] [--format npz|json|csv] [--json]``
  (:mod:`dexkin.cli.solve`): the instantaneous kinematics of sect. 3–4, and their integration
  with the inputs held constant;
* ``dexkin optimize-grasp SCENARIO --measure M --out FILE [--steps N] [--step-size S] [--force]
  [--json]`` (:mod:`dexkin.cli.optimize`): move the contacts over the object's surface to
  increase a quality measure and write the improved scenario;
* ``dexkin render TRAJ --out FILE`` (:mod:`dexkin.cli.render`, viz extra) and ``dexkin replay
  TRAJ --engine mujoco`` (:mod:`dexkin.cli.replay`, mujoco extra): pictures of a trajectory,
  and its replay in a physics engine;
* ``dexkin plan SCENARIO --goal GOAL.yaml --out PLAN`` (:mod:`dexkin.cli.plan`): plan, verify
  and write a motion to a goal;
* ``dexkin bench [--quick] [--json]`` (:mod:`dexkin.cli.bench`) and ``dexkin sweep SCENARIO
  --samples N --out DIR`` (:mod:`dexkin.cli.sweep`): the batched pipeline's benchmark and
  resumable sweeps.
* ``dexkin view SCENARIO|TRAJ.npz [--port P] [--host H] [--move-object]``
  (:mod:`dexkin.cli.view`, viewer extra): the interactive 3-D viewer (viser) with joint sliders,
  or a time slider for a trajectory/plan.

Thin by design: each command parses its arguments (:mod:`dexkin.cli._common` holds the parsers
and the error handling), calls the application layer :mod:`dexkin.app` (which builds, analyses,
solves, simulates, optimises, plans, benchmarks and sweeps) and prints.  The application layer
and the library are imported when a command runs, not when this package is imported, so that
``dexkin --help`` (``-h``) answers at once, without NumPy.

A bad scenario (missing file, invalid YAML, a schema violation, an inconsistent state), a bad
option value (a wrong count of numbers, an unparsable, non-finite or out-of-range number, an
existing output file) or a file that cannot be read or written prints one line ``error: ...``
on stderr and exits with status 2, never a traceback; warnings raised on the way are not
printed then (after a successful run they follow the output as ``warning: ...`` lines).  An
unexpected internal error prints one line too and exits with status 1 (``--traceback`` shows
it).  ``simulate``, ``optimize-grasp``, ``render`` and ``plan`` write their ``--out``
atomically (:mod:`dexkin._output`): an interrupted or failed run never leaves a partial file
under that name, and an existing file is replaced only with ``--force``.
"""

from __future__ import annotations

import signal
from types import FrameType
from typing import Annotated

import typer

from dexkin import __version__
from dexkin.cli._common import (
    CONE_CHOICES,
    EXIT_INTERNAL_ERROR,
    EXIT_SCENARIO_ERROR,
    MEASURE_CHOICES,
    SYSTEM_CHOICES,
)
from dexkin.cli.analyze import analyze_command
from dexkin.cli.bench import bench_command
from dexkin.cli.grasp_cache import grasp_cache_command
from dexkin.cli.optimize import optimize_command
from dexkin.cli.plan import plan_command
from dexkin.cli.render import render_command
from dexkin.cli.replay import replay_command
from dexkin.cli.solve import simulate_command, solve_command
from dexkin.cli.sweep import sweep_command
from dexkin.cli.view import view_command

__all__ = ["CONE_CHOICES", "EXIT_INTERNAL_ERROR", "EXIT_SCENARIO_ERROR", "EXIT_TERMINATED",
           "MEASURE_CHOICES", "SYSTEM_CHOICES", "app", "main"]

app = typer.Typer(
    name="dexkin",
    help="Kinematics of dextrous manipulation (Han & Trinkle): analyse grasp scenarios, solve "
         "and simulate their motions.",
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"dexkin {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                          help="Print the version and exit.")] = False,
) -> None:
    """Kinematics of dextrous manipulation (Han & Trinkle): analyse, solve, simulate."""


# The commands, in the order of `dexkin --help`.
app.command("analyze")(analyze_command)
app.command("solve")(solve_command)
app.command("simulate")(simulate_command)
app.command("optimize-grasp")(optimize_command)
app.command("render")(render_command)
app.command("replay")(replay_command)
app.command("plan")(plan_command)
app.command("bench")(bench_command)
app.command("sweep")(sweep_command)
app.command("grasp-cache")(grasp_cache_command)
app.command("view")(view_command)

#: Exit status after SIGTERM (128 + the signal number, as a shell reports it).
EXIT_TERMINATED = 128 + signal.SIGTERM


def _terminate(signum: int, frame: FrameType | None) -> None:
    """SIGTERM unwinds like Ctrl-C (outputs being written are removed), then exits 143."""
    raise SystemExit(EXIT_TERMINATED)


def main() -> None:
    """Entry point of the ``dexkin`` script."""
    if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:
        signal.signal(signal.SIGTERM, _terminate)
    app(prog_name="dexkin")
