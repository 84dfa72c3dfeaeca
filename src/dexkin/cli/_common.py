"""What every command of the ``dexkin`` command line shares: option parsing, errors, output.

* the exit statuses and the bounds of the numeric options (:data:`MAX_CONE_EDGES`, ...);
* the parsers of option values given as text (:func:`_integer`, :func:`_count`, :func:`_real`,
  :func:`_choice`, :func:`_rank_tol`, :func:`_out_path`): a bad value prints one line
  ``error: ...`` on stderr and exits with status 2 (:func:`_fail`);
* :func:`_guarded`, the context every command runs in: a :class:`~dexkin.exceptions.DexkinError`,
  an ``OSError`` or a ``MemoryError`` becomes one ``error:`` line and status 2, anything else
  (a bug) one line and status 1; warnings and log records are collected, and printed after the
  command's output by :func:`_echo` only when it succeeded;
* the options several commands have (:data:`ScenarioArgument`, :data:`TracebackOption`, ...).

Nothing here imports NumPy or the library at import time (``dexkin --help`` stays fast): the
commands import :mod:`dexkin.app` when they run.
"""

from __future__ import annotations

import logging
import math
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, NoReturn, TypeVar

import typer

from dexkin._output import OutputError, check_output
from dexkin.exceptions import DexkinError, MotionInputError

if TYPE_CHECKING:
    from dexkin.analysis.controllability import System
    from dexkin.io import Scenario
    from dexkin.stability.closure import ConeKind

#: Exit status for a bad scenario or an inconsistent grasp.
EXIT_SCENARIO_ERROR = 2
#: Exit status for an unexpected error (a bug in dexkin).
EXIT_INTERNAL_ERROR = 1

#: Bounds of the numeric options (a value outside is refused with one line, status 2).
#: Edges of the linearized friction cones: 64 edges inscribe the cone to within
#: 1 - cos(pi/64) = 0.12 %; closer needs --cone exact.  (The hulls grow with the edges.)
MAX_CONE_EDGES = 64
#: Longest Lie brackets (--depth, --reachability-depth): each level nests finite differences.
MAX_BRACKET_DEPTH = 8
#: Most integration steps of simulate (the trajectory holds every sample in memory).
MAX_SIMULATE_STEPS = 1_000_000
#: Most ascent steps of optimize-grasp.
MAX_OPTIMIZE_STEPS = 100_000
# The bounds of sweep's --seed and --connect-timeout are the sweep's own
# (dexkin.app.sweep.MAX_SEED, MAX_CONNECT_TIMEOUT), read when the command runs.

#: The choices of --cone, --system and --measure.  They are the library's
#: (dexkin.stability.CONE_METHODS, dexkin.app.CONTROLLABILITY_SYSTEMS, dexkin.app.MEASURE_ALIASES
#: and OPTIMIZE_MEASURES; a test keeps them equal), written out here so that the help needs no
#: import of the library.
CONE_CHOICES: tuple[ConeKind, ...] = ("linearized", "exact")
SYSTEM_CHOICES: tuple[System, ...] = ("eq25", "eq26")
MEASURE_CHOICES: tuple[str, ...] = ("eps", "epsilon", "epsilon_l1", "epsilon_linf",
                                    "wrench_volume", "sigma_min", "isotropy", "ellipsoid_volume",
                                    "margin")

# ---------------------------------------------------------------------------- shared options
#: The scenario file, the first argument of most commands.
ScenarioArgument = Annotated[str, typer.Argument(
    help="The scenario file (YAML; docs/scenarios.md).")]
#: --traceback, on every command.
TracebackOption = Annotated[bool, typer.Option(
    "--traceback", help="Show the Python traceback of an error.")]
#: --force, on the commands that write an --out file.
ForceOption = Annotated[bool, typer.Option("--force", help="Overwrite an existing --out.")]
#: --rank-tol of analyze and solve.
RankTolOption = Annotated[str | None, typer.Option(
    "--rank-tol", metavar="TOL",
    help="Absolute rank tolerance, a finite number > 0 (default: the scenario's "
         "tolerances.rank, else RANK_RTOL * max(sigma_1, 1)).")]

#: --cone and --edges of analyze and optimize-grasp.
ConeOption = Annotated[str, typer.Option(
    "--cone", metavar="linearized|exact",
    help="Friction cones for the force-closure margin: linearized (inscribed pyramids) or "
         "exact.")]
EdgesOption = Annotated[str, typer.Option(
    "--edges", metavar="N",
    help=f"Edges of the linearized friction cones (an integer from 3 to {MAX_CONE_EDGES}).")]


# ---------------------------------------------------------------------------- option values
def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _fail(message: str, code: int) -> NoReturn:
    """Print ``error: <message>`` (one line) on stderr and exit with ``code``."""
    typer.echo(f"error: {_one_line(message)}", err=True)
    raise typer.Exit(code)


def _integer(text: str, option: str, minimum: int, maximum: int | None = None) -> int:
    """An integer option given as text; exits 2 (one line) when it is not one or out of range."""
    try:
        value = int(text.strip())
    except ValueError:
        _fail(f"{option}: cannot read {text[:40]!r} as an integer", EXIT_SCENARIO_ERROR)
    if value < minimum:
        _fail(f"{option} must be an integer >= {minimum}; got {text[:40]}", EXIT_SCENARIO_ERROR)
    if maximum is not None and value > maximum:
        _fail(f"{option} must be an integer <= {maximum}; got {text[:40]}", EXIT_SCENARIO_ERROR)
    return value


def _count(text: str, option: str, maximum: int) -> int:
    """A positive integer option, at most ``maximum``."""
    try:
        value = int(text.strip())
    except ValueError:
        _fail(f"{option}: cannot read {text[:40]!r} as an integer", EXIT_SCENARIO_ERROR)
    if value < 1:
        _fail(f"{option} must be positive; got {text[:40]}", EXIT_SCENARIO_ERROR)
    return _integer(text, option, 1, maximum)


def _real(text: str, option: str, low: float = 0.0, high: float = math.inf, *,
          low_open: bool = True) -> float:
    """A finite number in (low, high] (or [low, high]); exits 2 (one line) otherwise."""
    try:
        value = float(text.strip())
    except ValueError:
        _fail(f"{option}: cannot read {text[:40]!r} as a number", EXIT_SCENARIO_ERROR)
    if not math.isfinite(value):
        _fail(f"{option} must be a finite number; got {text[:40]}", EXIT_SCENARIO_ERROR)
    if not (value > low if low_open else value >= low) or value > high:
        if (low, low_open, high) == (0.0, True, math.inf):
            span = "positive"
        else:
            lo = f"> {low:g}" if low_open else f">= {low:g}"
            span = f"a number {lo}" + ("" if high == math.inf else f" and <= {high:g}")
        _fail(f"{option} must be {span}; got {text[:40]}", EXIT_SCENARIO_ERROR)
    return value


def _nonnegative(text: str, option: str) -> float:
    """A finite number >= 0."""
    return _real(text, option, 0.0, low_open=False)


_Choice = TypeVar("_Choice", bound=str)


def _choice(text: str, option: str, choices: tuple[_Choice, ...]) -> _Choice:
    """One of ``choices`` (case-insensitive); exits 2 (one line) listing them otherwise."""
    value = text.strip().lower()
    if value not in choices:
        _fail(f"{option}: unknown value {text[:40]!r}; expected one of: {', '.join(choices)}",
              EXIT_SCENARIO_ERROR)
    return value


def _rank_tol(text: str | None) -> float | None:
    """--rank-tol: None, or a finite positive number."""
    if text is None:
        return None
    try:
        value = float(text.strip())
    except ValueError:
        _fail(f"--rank-tol: cannot read {text[:40]!r} as a number", EXIT_SCENARIO_ERROR)
    if not (math.isfinite(value) and value > 0):
        _fail(f"--rank-tol must be positive and finite; got {text[:40]}", EXIT_SCENARIO_ERROR)
    return value


def _required(text: str | None, option: str) -> str:
    """The value of an option without a default; exits 2 (one line) when it is missing."""
    if text is None:
        _fail(f"{option} is required", EXIT_SCENARIO_ERROR)
    return text


def _out_path(out: str | None, force: bool, what: str) -> Path:
    """--out checked before any work (exists, directory, folder, permission)."""
    if out is None:
        _fail(f"--out is required ({what})", EXIT_SCENARIO_ERROR)
    path = Path(out)
    try:
        return check_output(path, overwrite=force)
    except OutputError as exc:
        _fail(_named("--out", str(exc)), EXIT_SCENARIO_ERROR)


# ---------------------------------------------------------------------------- errors
class _Collected(logging.Handler):
    """Log records of WARNING and above (trimesh, yourdfpy, …), kept until the command ends."""

    def __init__(self, into: list[str]) -> None:
        super().__init__(logging.WARNING)
        self.into = into

    def emit(self, record: logging.LogRecord) -> None:
        try:
            self.into.append(f"{record.name}: {record.getMessage()}")
        except Exception:  # pragma: no cover - a broken log call must not break the command
            pass


@contextmanager
def _diagnostics() -> Iterator[list[str]]:
    """Warnings and log records of a command, collected instead of printed.

    After a successful command they are printed as ``warning: ...`` lines; after an error they
    are dropped, so that the ``error:`` line is the only one.
    """
    found: list[str] = []
    handler = _Collected(found)
    root = logging.getLogger()
    root.addHandler(handler)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                yield found
            finally:
                found[:0] = [f"{w.category.__name__}: {w.message}" for w in caught]
    finally:
        root.removeHandler(handler)


def _named(name: str, message: str) -> str:
    """``name: message``, unless the message names it already."""
    return message if message.startswith(name) else f"{name}: {message}"


@contextmanager
def _guarded(traceback: bool, scenario: str) -> Iterator[None]:
    """One ``error:`` line and status 2 for bad input, status 1 for a bug.

    DexkinErrors get the scenario's name in front (unless they name it already); errors naming
    an option (MotionInputError) and OutputErrors (``--out: ...``) are printed as they are; an
    OSError (a file that cannot be read or written) and a MemoryError (inputs too large) are
    bad input too.  Anything else is a bug (status 1).  Warnings are printed only after success.
    """
    _PENDING_WARNINGS.clear()
    with _diagnostics() as found:
        try:
            yield
        except (typer.Exit, KeyboardInterrupt, SystemExit):
            raise
        except Exception as exc:
            if traceback:
                raise
            _fail(_error_message(exc, scenario), _error_status(exc))
    _PENDING_WARNINGS.extend(dict.fromkeys(found))  # in order, once each; printed by _echo


#: Warnings of the command that succeeded, printed after its output (:func:`_echo`).
_PENDING_WARNINGS: list[str] = []


def _error_status(exc: Exception) -> int:
    return EXIT_SCENARIO_ERROR if isinstance(exc, DexkinError | OSError | MemoryError) \
        else EXIT_INTERNAL_ERROR


def _error_message(exc: Exception, scenario: str) -> str:
    if isinstance(exc, OutputError):
        return _named("--out", str(exc))
    if isinstance(exc, MotionInputError):
        return str(exc)
    if isinstance(exc, DexkinError):
        return _named(scenario, str(exc))
    if isinstance(exc, OSError):
        where = exc.filename if exc.filename is not None else scenario
        return f"{where}: {exc.strerror or exc}"
    if isinstance(exc, MemoryError):
        return (f"{scenario}: not enough memory for this computation (an option or a scenario "
                "value too large?)")
    return (f"unexpected {type(exc).__name__}: {exc} (a bug in dexkin; rerun with --traceback "
            "and report it)")


def _rethrow_or_fail(exc: DexkinError, traceback: bool) -> NoReturn:
    """An error whose message names its file or option already: raised, or printed as it is."""
    if traceback:
        raise exc
    _fail(str(exc), EXIT_SCENARIO_ERROR)


# ---------------------------------------------------------------------------- input, output
def _load(scenario: str, traceback: bool) -> Scenario:
    """Read and validate the scenario; its errors name the file (one line, status 2)."""
    from dexkin.io import load_scenario

    try:
        return load_scenario(scenario)
    except DexkinError as exc:
        _rethrow_or_fail(exc, traceback)


def _read_text(path: str) -> str:
    """The scenario's text (stored in trajectories and improved scenarios), read once more.

    With the scenario reader's checks (a regular file of bounded size, UTF-8).
    """
    from dexkin._files import MAX_YAML_FILE_BYTES, read_text_file
    from dexkin.exceptions import ScenarioError

    return read_text_file(path, "scenario file", ScenarioError, max_bytes=MAX_YAML_FILE_BYTES)


def _echo(out: str) -> None:
    """The command's output, then its warnings (stderr)."""
    typer.echo(out, nl=not out.endswith("\n"))
    for line in _PENDING_WARNINGS:
        typer.echo(f"warning: {_one_line(line)}", err=True)
    _PENDING_WARNINGS.clear()


def _progress_line(line: str) -> None:
    """One progress line on stderr (stdout stays the result, e.g. JSON)."""
    typer.echo(f"  {line}", err=True)
