"""The ``dexkin`` command line: ``dexkin analyze SCENARIO [--json]``.

Thin by design: it parses the arguments, calls :mod:`dexkin.io` (load, build, analyse) and
prints.  A bad scenario (missing file, invalid YAML, a schema violation, an inconsistent state)
prints one line ``error: ...`` on stderr and exits with status 2, never a traceback; an
unexpected internal error prints one line too and exits with status 1 (``--traceback`` shows it).
The command writes no files.
"""

from __future__ import annotations

from typing import Annotated, NoReturn

import typer

from dexkin import __version__
from dexkin.exceptions import DexkinError
from dexkin.io import analyze, build_scenario, load_scenario

__all__ = ["EXIT_INTERNAL_ERROR", "EXIT_SCENARIO_ERROR", "app", "main"]

#: Exit status for a bad scenario or an inconsistent grasp.
EXIT_SCENARIO_ERROR = 2
#: Exit status for an unexpected error (a bug in dexkin).
EXIT_INTERNAL_ERROR = 1

app = typer.Typer(
    name="dexkin",
    help="Kinematics of dextrous manipulation (Han & Trinkle): analyse grasp scenarios.",
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _fail(message: str, code: int) -> NoReturn:
    typer.echo(f"error: {_one_line(message)}", err=True)
    raise typer.Exit(code)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"dexkin {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                          help="Print the version and exit.")] = False,
) -> None:
    """Kinematics of dextrous manipulation (Han & Trinkle): analyse grasp scenarios."""


@app.command("analyze")
def analyze_command(
    scenario: Annotated[str, typer.Argument(help="The scenario file (YAML; docs/scenarios.md).")],
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON object instead of the "
                                                         "text report.")] = False,
    rank_tol: Annotated[float | None, typer.Option(
        "--rank-tol", help="Absolute rank tolerance (default: the scenario's tolerances.rank, "
                           "else RANK_RTOL * max(sigma_1, 1)).")] = None,
    traceback: Annotated[bool, typer.Option("--traceback", help="Show the Python traceback of "
                                                                "an error.")] = False,
) -> None:
    """Analyse a grasp scenario.

    Prints the dimensions, ranks, the manipulability and determinacy tests with their margins,
    the classification and the closure residual.
    """
    try:
        if rank_tol is not None and not rank_tol > 0:
            _fail(f"--rank-tol must be positive; got {rank_tol:g}", EXIT_SCENARIO_ERROR)
        try:
            scn = load_scenario(scenario)  # its messages name the file
        except DexkinError as exc:
            if traceback:
                raise
            _fail(str(exc), EXIT_SCENARIO_ERROR)
        try:
            result = analyze(build_scenario(scn), rank_tol=rank_tol)
            out = result.as_json() if as_json else result.as_text(scenario)
        except DexkinError as exc:
            if traceback:
                raise
            _fail(f"{scenario}: {exc}", EXIT_SCENARIO_ERROR)
    except (typer.Exit, KeyboardInterrupt):
        raise
    except Exception as exc:
        if traceback:
            raise
        _fail(f"unexpected {type(exc).__name__}: {exc} (a bug in dexkin; rerun with "
              "--traceback and report it)", EXIT_INTERNAL_ERROR)
    typer.echo(out, nl=not out.endswith("\n"))


def main() -> None:
    """Entry point of the ``dexkin`` script."""
    app(prog_name="dexkin")
