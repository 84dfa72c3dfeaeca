"""The ``dexkin`` command line (docs/cli.md).

Commands: analyze, solve, simulate, optimize-grasp, render, replay, plan, bench, sweep.


* ``dexkin analyze SCENARIO [--json] [--cone linearized|exact] [--edges N] [--controllability
  [--depth N] [--system eq25|eq26]]``: ranks, the section-4 tests, the classification, force
  closure and quality (with friction data), and the controllability test of section 5;
* ``dexkin solve SCENARIO --object-twist ... [--contact-rates ...] | --contact-rates ... |
  --joint-velocities ... [--weights ...] [--json]``: the instantaneous kinematics of sect. 3–4;
* ``dexkin simulate SCENARIO <inputs as for solve> --duration T [--steps N] --out FILE [--force]
  [--format npz|json|csv] [--json]``: integrate with the inputs held constant;
* ``dexkin optimize-grasp SCENARIO --measure M --out FILE [--steps N] [--step-size S] [--force]
  [--json]``: move the contacts over the object's surface to increase a quality measure and
  write the improved scenario;
* ``dexkin render TRAJ --out FILE`` (viz extra) and ``dexkin replay TRAJ --engine mujoco``
  (mujoco extra): pictures of a trajectory, and its replay in a physics engine;
* ``dexkin plan SCENARIO --goal GOAL.yaml --out PLAN``: plan, verify and write a motion to a goal;
* ``dexkin bench [--quick] [--json]`` and ``dexkin sweep SCENARIO --samples N --out DIR``: the
  batched pipeline's benchmark and resumable sweeps.

Thin by design: it parses the arguments, calls :mod:`dexkin.io` (load, build, analyse, solve,
simulate) and prints.  The library is imported when a command runs, not when this module is
imported, so that ``dexkin --help`` (``-h``) answers at once.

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

import json
import logging
import math
import signal
import sys
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Annotated, NoReturn

import typer

from dexkin import __version__
from dexkin._output import OutputError, check_output
from dexkin.exceptions import DexkinError

if TYPE_CHECKING:
    from dexkin.io import Scenario

__all__ = ["EXIT_INTERNAL_ERROR", "EXIT_SCENARIO_ERROR", "app", "main"]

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
#: Largest seed of sweep (NumPy seeds are unsigned 64-bit; chunk k uses seed + k).
MAX_SEED = 2**63 - 1
#: Longest --connect-timeout of sweep, seconds.
MAX_CONNECT_TIMEOUT = 86_400.0

#: The choices of --cone, --system and --measure.  They are the library's
#: (dexkin.stability.CONE_METHODS, dexkin.io.CONTROLLABILITY_SYSTEMS, dexkin.io.MEASURE_ALIASES
#: and OPTIMIZE_MEASURES; a test keeps them equal), written out here so that the help needs no
#: import of the library.
CONE_CHOICES: tuple[str, ...] = ("linearized", "exact")
SYSTEM_CHOICES: tuple[str, ...] = ("eq25", "eq26")
MEASURE_CHOICES: tuple[str, ...] = ("eps", "epsilon", "epsilon_l1", "epsilon_linf",
                                    "wrench_volume", "sigma_min", "isotropy", "ellipsoid_volume",
                                    "margin")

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
    """Kinematics of dextrous manipulation (Han & Trinkle): analyse, solve, simulate."""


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


def _choice(text: str, option: str, choices: tuple[str, ...]) -> str:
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
    solve_report = sys.modules.get("dexkin.io.solve_report")
    if isinstance(exc, OutputError):
        return _named("--out", str(exc))
    if solve_report is not None and isinstance(exc, solve_report.MotionInputError):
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


def _load(scenario: str, traceback: bool) -> Scenario:
    """Read and validate the scenario; its errors name the file (one line, status 2)."""
    from dexkin.io import load_scenario

    try:
        return load_scenario(scenario)
    except DexkinError as exc:
        if traceback:
            raise
        _fail(str(exc), EXIT_SCENARIO_ERROR)


def _read_text(path: str) -> str:
    """The scenario's text (stored in trajectories and improved scenarios), read once more.

    With the scenario reader's checks (a regular file of bounded size, UTF-8).
    """
    from dexkin._files import MAX_YAML_FILE_BYTES, read_text_file
    from dexkin.io import ScenarioError

    return read_text_file(path, "scenario file", ScenarioError, max_bytes=MAX_YAML_FILE_BYTES)


def _out_path(out: str | None, force: bool, what: str) -> Path:
    """--out checked before any work (exists, directory, folder, permission)."""
    if out is None:
        _fail(f"--out is required ({what})", EXIT_SCENARIO_ERROR)
    path = Path(out)
    try:
        return check_output(path, overwrite=force)
    except OutputError as exc:
        _fail(_named("--out", str(exc)), EXIT_SCENARIO_ERROR)


_CONE_HELP = ("Friction cones for the force-closure margin: linearized (inscribed pyramids) or "
              "exact.")
_EDGES_HELP = f"Edges of the linearized friction cones (an integer from 3 to {MAX_CONE_EDGES})."


@app.command("analyze")
def analyze_command(
    scenario: Annotated[str, typer.Argument(help="The scenario file (YAML; docs/scenarios.md).")],
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON object instead of the "
                                                         "text report.")] = False,
    rank_tol: Annotated[str | None, typer.Option(
        "--rank-tol", metavar="TOL",
        help="Absolute rank tolerance, a finite number > 0 (default: the scenario's "
             "tolerances.rank, else RANK_RTOL * max(sigma_1, 1)).")] = None,
    cone: Annotated[str, typer.Option("--cone", metavar="linearized|exact",
                                      help=_CONE_HELP)] = "linearized",
    edges: Annotated[str, typer.Option("--edges", metavar="N", help=_EDGES_HELP)] = "8",
    controllability: Annotated[bool, typer.Option(
        "--controllability", help="Add the Lie-algebra rank test of eqs. (25)/(26) (section 5; "
                                  "takes seconds).")] = False,
    depth: Annotated[str, typer.Option(
        "--depth", metavar="N", help="Longest Lie brackets of --controllability (from 1 to "
                                     f"{MAX_BRACKET_DEPTH}).")] = "3",
    system: Annotated[str, typer.Option(
        "--system", metavar="eq25|eq26", help="The system of --controllability: eq25 (inputs "
                                              "V~_ocg) or eq26 (inputs theta_dot_gf).")] = "eq25",
    traceback: Annotated[bool, typer.Option("--traceback", help="Show the Python traceback of "
                                                                "an error.")] = False,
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
        from dexkin.io import analyze, build_scenario

        scn = _load(scenario, traceback)  # its messages name the file
        result = analyze(build_scenario(scn), rank_tol=tol, cone=cone_, n_edges=n_edges,
                         controllability=controllability, depth=depth_, system=system_)
        out = result.as_json() if as_json else result.as_text(scenario)
    _echo(out)

# ---------------------------------------------------------------------------- solve, simulate
#: The CLI options that carry the motion inputs, by the argument names of dexkin.io.
_LABELS = {"object_twist": "--object-twist", "contact_rates": "--contact-rates",
           "joint_velocities": "--joint-velocities", "weights": "--weights"}

_TWIST_HELP = ("The object's body twist V_po = (vx,vy,vz,wx,wy,wz), v then w, in the object "
               "frame (comma-separated).")
_RATES_HELP = ("Generalized contact velocities eta_dot_gc of all contacts concatenated in contact "
               "order (CDOF numbers; per contact its model's parameters, e.g. pure_rolling: "
               "du_o,dv_o).")
_JOINTS_HELP = ("All n joint velocities in finger order (a free fingertip: its body twist "
                "vx,vy,vz,wx,wy,wz).")


def _numbers(text: str | None, option: str) -> list[float] | None:
    """Comma-separated numbers of an option (None when not given); exits 2 on a bad number.

    Counts and finiteness are checked by :func:`dexkin.io.motion_input`, which knows the grasp.
    """
    if text is None:
        return None
    items = [t.strip() for t in text.split(",")]
    if items == [""]:
        return []
    out = []
    for i, item in enumerate(items):
        where = f"item {i + 1} of {len(items)} in {text[:80]!r}"
        try:
            out.append(float(item))
        except ValueError:
            _fail(f"{option}: cannot read {item[:40]!r} ({where}) as a number; expected "
                  "comma-separated numbers, e.g. 0,-1,0,0,0,1", EXIT_SCENARIO_ERROR)
    return out


def _echo(out: str) -> None:
    """The command's output, then its warnings (stderr)."""
    typer.echo(out, nl=not out.endswith("\n"))
    for line in _PENDING_WARNINGS:
        typer.echo(f"warning: {_one_line(line)}", err=True)
    _PENDING_WARNINGS.clear()


def _progress_line(line: str) -> None:
    """One progress line on stderr (stdout stays the result, e.g. JSON)."""
    typer.echo(f"  {line}", err=True)


#: The motion inputs shared by solve and simulate.
_ObjectTwist = Annotated[str | None, typer.Option(
    "--object-twist", metavar="VX,VY,VZ,WX,WY,WZ", help=_TWIST_HELP)]
_ContactRates = Annotated[str | None, typer.Option(
    "--contact-rates", metavar="R1,R2,...", help=_RATES_HELP)]
_JointVelocities = Annotated[str | None, typer.Option(
    "--joint-velocities", metavar="Q1,...,QN", help=_JOINTS_HELP)]


@app.command("solve")
def solve_command(
    scenario: Annotated[str, typer.Argument(help="The scenario file (YAML; docs/scenarios.md).")],
    object_twist: _ObjectTwist = None,
    contact_rates: _ContactRates = None,
    joint_velocities: _JointVelocities = None,
    weights: Annotated[str | None, typer.Option(
        "--weights", metavar="W1,...,WN", help="Positive weights of the joint-velocity norm "
                                              "(weighted minimum norm; inverse modes).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON object instead of the "
                                                         "text report.")] = False,
    rank_tol: Annotated[str | None, typer.Option(
        "--rank-tol", metavar="TOL",
        help="Absolute rank tolerance, a finite number > 0 (default: the scenario's "
             "tolerances.rank, else RANK_RTOL * max(sigma_1, 1)).")] = None,
    traceback: Annotated[bool, typer.Option("--traceback", help="Show the Python traceback of "
                                                                "an error.")] = False,
) -> None:
    """Solve the instantaneous kinematics of a scenario at its state.

    --object-twist alone: object manipulation (minimum-norm joint velocities of eq. 12);
    with --contact-rates: dextrous manipulation (eq. 19); --contact-rates alone: grasp
    adjustment; --joint-velocities: forward kinematics (eq. 23). Prints the feasibility test,
    uniqueness, the joint velocities per finger, the object twist and per contact eta_dot,
    V_c and the velocity of the contact point.
    """
    out = ""
    with _guarded(traceback, scenario):
        tol = _rank_tol(rank_tol)
        V = _numbers(object_twist, "--object-twist")
        r = _numbers(contact_rates, "--contact-rates")
        q = _numbers(joint_velocities, "--joint-velocities")
        w = _numbers(weights, "--weights")
        if V is None and r is None and q is None:
            _fail("give --object-twist (optionally with --contact-rates), --contact-rates or "
                  "--joint-velocities", EXIT_SCENARIO_ERROR)
        from dexkin.io import build_scenario, solve_motion

        built = build_scenario(_load(scenario, traceback))
        sol = solve_motion(built, object_twist=V, contact_rates=r, joint_velocities=q,
                           weights=w, rank_tol=tol, labels=_LABELS)
        out = sol.as_json() if as_json else sol.as_text(scenario)
    _echo(out)


_FORMATS = ("npz", "json", "csv")
#: Runs of at least this many steps show a progress bar when stderr is a terminal.
PROGRESS_MIN_STEPS = 50


def _required(text: str | None, option: str) -> str:
    if text is None:
        _fail(f"{option} is required", EXIT_SCENARIO_ERROR)
    return text


def _output_format(out: Path, fmt: str | None) -> str:
    suffix = out.suffix.lstrip(".").lower()
    if fmt is not None:
        f = fmt.strip().lower()
        if f not in _FORMATS:
            _fail(f"--format: unknown trajectory format {fmt[:40]!r}; expected one of: "
                  f"{', '.join(_FORMATS)}", EXIT_SCENARIO_ERROR)
        if suffix in _FORMATS and suffix != f:
            _fail(f"--format {f} does not match the suffix of --out {out} (.{suffix}); "
                  "Trajectory.load reads a file by its suffix", EXIT_SCENARIO_ERROR)
        return f
    if suffix in ("", *_FORMATS):
        return suffix or "npz"
    _fail(f"--out: cannot tell the format of {out} from its suffix .{suffix}; use .npz, .json or "
          ".csv, or give --format", EXIT_SCENARIO_ERROR)


@app.command("simulate")
def simulate_command(
    scenario: Annotated[str, typer.Argument(help="The scenario file (YAML; docs/scenarios.md).")],
    object_twist: _ObjectTwist = None,
    contact_rates: _ContactRates = None,
    joint_velocities: _JointVelocities = None,
    duration: Annotated[str | None, typer.Option(
        "--duration", metavar="T", help="Final time (> 0). Required.")] = None,
    steps: Annotated[str, typer.Option(
        "--steps", metavar="N", help="Number of fixed RKMK4 steps (from 1 to "
                                     f"{MAX_SIMULATE_STEPS}).")] = "100",
    out: Annotated[str | None, typer.Option(
        "--out", metavar="FILE", help="The trajectory file to write (.npz, .json or .csv). "
                                      "Required; an existing file is kept unless --force.")] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing --out.")] = False,
    fmt: Annotated[str | None, typer.Option(
        "--format", metavar="npz|json|csv", help="File format (default: from the suffix of "
                                                  "--out, else npz).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON summary instead of the "
                                                         "text summary.")] = False,
    progress: Annotated[bool | None, typer.Option(
        "--progress/--no-progress", help="Show a progress bar on stderr (default: when stderr "
                                         f"is a terminal and N >= {PROGRESS_MIN_STEPS}).")] = None,
    traceback: Annotated[bool, typer.Option("--traceback", help="Show the Python traceback of "
                                                                "an error.")] = False,
) -> None:
    """Simulate a scenario with constant inputs; write the trajectory.

    The inputs are those of `dexkin solve`: --object-twist alone (mode object),
    --object-twist with --contact-rates (dextrous), --joint-velocities (forward),
    --contact-rates alone (grasp_adjustment). The scenario's YAML is stored in the
    trajectory's metadata. Prints the samples, the final time, the events, the largest
    closure residual before and after correction and the output path.
    """
    text = ""
    with _guarded(traceback, scenario):
        V = _numbers(object_twist, "--object-twist")
        r = _numbers(contact_rates, "--contact-rates")
        q = _numbers(joint_velocities, "--joint-velocities")
        if V is None and r is None and q is None:
            _fail("give --object-twist (optionally with --contact-rates), --contact-rates or "
                  "--joint-velocities", EXIT_SCENARIO_ERROR)
        T = _real(_required(duration, "--duration"), "--duration")
        n_steps = _count(steps, "--steps", MAX_SIMULATE_STEPS)
        if out is None:
            _fail("--out is required (the trajectory file to write)", EXIT_SCENARIO_ERROR)
        kind = _output_format(Path(out), fmt)
        path = _out_path(out, force, "the trajectory file to write")
        from dexkin.io import SimulationSummary, build_scenario, motion_input, simulate_scenario

        scn = _load(scenario, traceback)
        yaml_text = _read_text(scenario)
        built = build_scenario(scn)
        inputs = motion_input(built.grasp, object_twist=V, contact_rates=r, joint_velocities=q,
                              labels=_LABELS)
        show = progress if progress is not None else (
            sys.stderr.isatty() and n_steps >= PROGRESS_MIN_STEPS)
        if show:
            with typer.progressbar(length=n_steps, label="simulating", file=sys.stderr) as bar:
                done = [0]

                def tick(fraction: float) -> None:
                    k = min(n_steps, round(fraction * n_steps))
                    bar.update(k - done[0])
                    done[0] = k

                traj = simulate_scenario(built, inputs, T, steps=n_steps,
                                         scenario_yaml=yaml_text, scenario_path=scenario,
                                         progress=tick)
        else:
            traj = simulate_scenario(built, inputs, T, steps=n_steps, scenario_yaml=yaml_text,
                                     scenario_path=scenario)
        written = traj.save(path, overwrite=force, fmt=kind)
        summary = SimulationSummary(traj, written, kind)
        text = summary.as_json() if as_json else summary.as_text(scenario)
    _echo(text)


_MEASURES_HELP = ", ".join(MEASURE_CHOICES)


@app.command("optimize-grasp")
def optimize_command(
    scenario: Annotated[str, typer.Argument(help="The scenario file (YAML; docs/scenarios.md).")],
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
    cone: Annotated[str, typer.Option("--cone", metavar="linearized|exact",
                                      help=_CONE_HELP)] = "linearized",
    edges: Annotated[str, typer.Option("--edges", metavar="N", help=_EDGES_HELP)] = "8",
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing --out.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON summary instead of the "
                                                         "text summary.")] = False,
    traceback: Annotated[bool, typer.Option("--traceback", help="Show the Python traceback of "
                                                                "an error.")] = False,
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
        from dexkin.io import OptimizeError, build_scenario, measure_name, optimize_grasp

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


@app.command("render")
def render_command(
    trajectory: Annotated[str, typer.Argument(help="A trajectory file (.npz or .json) written by "
                                                   "dexkin simulate.")],
    out: Annotated[str | None, typer.Option(
        "--out", metavar="FILE", help="The picture to write: .gif, .mp4 (needs ffmpeg) or .png "
                                      "(a still of the last sample). Required.")] = None,
    fps: Annotated[str, typer.Option("--fps", metavar="F",
                                     help="Frames per second (from 0.01 to 100).")] = "20",
    max_frames: Annotated[str, typer.Option("--max-frames", metavar="N",
                                            help="The most frames drawn (from 1 to 1000).")
                          ] = "120",
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing --out.")] = False,
    traceback: Annotated[bool, typer.Option("--traceback", help="Show the Python traceback of "
                                                                "an error.")] = False,
) -> None:
    """Draw a trajectory: an animation of hand, object, contact frames and contact traces.

    The surfaces come from the scenario recorded in the trajectory by dexkin simulate. Needs the
    viz extra (pip install 'dexkin[viz]').
    """
    written = None
    with _guarded(traceback, trajectory):
        if out is None:
            _fail("--out is required (the picture to write: .gif, .mp4 or .png)",
                  EXIT_SCENARIO_ERROR)
        from dexkin.viz import render_trajectory
        from dexkin.viz.animation import MAX_FPS, MAX_FRAMES, MIN_FPS

        rate = _real(fps, "--fps", MIN_FPS, MAX_FPS, low_open=False)
        frames = _integer(max_frames, "--max-frames", 1, MAX_FRAMES)
        path = _out_path(out, force, "the picture to write: .gif, .mp4 or .png")
        written = render_trajectory(trajectory, path, fps=rate, max_frames=frames,
                                    overwrite=force)
    _echo(f"wrote {written}")


@app.command("replay")
def replay_command(
    trajectory: Annotated[str, typer.Argument(help="A trajectory file (.npz or .json).")],
    engine: Annotated[str, typer.Option("--engine", metavar="ENGINE",
                                        help="The physics engine: mujoco.")] = "mujoco",
    scenario: Annotated[str | None, typer.Option(
        "--scenario", metavar="FILE", help="The scenario it was simulated from (default: the one "
                                           "recorded in the trajectory).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON report.")] = False,
    traceback: Annotated[bool, typer.Option("--traceback", help="Show the Python traceback of "
                                                                "an error.")] = False,
) -> None:
    """Replay a trajectory in a physics engine and report how far it departs from dexkin.

    The fingers are driven along the trajectory's joint path; the object moves under the
    contact forces; the report gives the object's and the contacts' deviations relative to their
    travel, and the engine settings used (docs/hands.md). Needs the mujoco extra.
    """
    text = ""
    with _guarded(traceback, trajectory):
        from dexkin.physics import replay_file

        report = replay_file(trajectory, scenario, engine=engine)
        text = json.dumps(report.as_dict(), allow_nan=False) if as_json else report.as_text()
    _echo(text)


@app.command("plan")
def plan_command_cli(
    scenario: Annotated[str, typer.Argument(help="The scenario file (YAML; docs/scenarios.md).")],
    goal: Annotated[str | None, typer.Option(
        "--goal", metavar="GOAL.yaml", help="The goal file (docs/planning.md). Required.")] = None,
    out: Annotated[str | None, typer.Option(
        "--out", metavar="FILE", help="The plan file to write (.npz or .json). Required; an "
                                      "existing file is kept unless --force.")] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing --out.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON summary instead of the "
                                                         "text summary.")] = False,
    reachability_depth: Annotated[str, typer.Option(
        "--reachability-depth", metavar="N",
        help=f"Deepest Lie brackets of the reachability test, from 1 to {MAX_BRACKET_DEPTH} "
             "(tried from depth 2 up; default 3).")] = "3",
    progress: Annotated[bool | None, typer.Option(
        "--progress/--no-progress", help="Print progress lines on stderr (default: when stderr "
                                         "is a terminal).")] = None,
    traceback: Annotated[bool, typer.Option("--traceback", help="Show the Python traceback of "
                                                                "an error.")] = False,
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
    show = progress if progress is not None else sys.stderr.isatty()
    res = None
    with _guarded(traceback, scenario):
        from dexkin.planning.cli_support import GoalFileError, plan_command

        try:
            res = plan_command(scenario, goal, path, as_json=as_json, force=force,
                               reachability_depth=depth,
                               progress=_progress_line if show else None)
        except GoalFileError as exc:  # names the goal file already
            if traceback:
                raise
            _fail(str(exc), EXIT_SCENARIO_ERROR)
    assert res is not None
    _echo(res.text)
    if not res.success:
        raise typer.Exit(3)


@app.command("bench")
def bench_command(
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON object.")] = False,
    quick: Annotated[bool, typer.Option("--quick", help="Fewer repeats (under a minute).")] = False,
    traceback: Annotated[bool, typer.Option("--traceback", help="Show the Python traceback of "
                                                                "an error.")] = False,
) -> None:
    """Benchmark the batched pipeline (dexkin.fast) against per-config NumPy and Pinocchio loops.

    Prints µs/config and configs/s/core per stage and in total for the shipped 4- and 3-finger
    hands at batch sizes 1, 100 and 10^4, with the ratio to the flop limit (docs/performance.md).
    """
    text = ""
    with _guarded(traceback, "bench"):
        from dexkin.fast.cli_support import bench_output

        text = bench_output(json_output=as_json, quick=quick)
    _echo(text)


def _nonnegative(text: str, option: str) -> float:
    return _real(text, option, 0.0, low_open=False)


@app.command("sweep")
def sweep_command(
    scenario: Annotated[str, typer.Argument(help="The scenario file (YAML; docs/scenarios.md).")],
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
    traceback: Annotated[bool, typer.Option("--traceback", help="Show the Python traceback of "
                                                                "an error.")] = False,
) -> None:
    """Run the analysis over sampled states in chunks, on Dask by default (resumable)."""
    text = ""
    with _guarded(traceback, scenario):
        if samples is None:
            _fail("--samples is required (the number of sampled states)", EXIT_SCENARIO_ERROR)
        n = _integer(samples, "--samples", 1)
        if out is None:
            _fail("--out is required (the output directory)", EXIT_SCENARIO_ERROR)
        timeout = _real(connect_timeout, "--connect-timeout", 0.0, MAX_CONNECT_TIMEOUT)
        from dexkin.fast.cli_support import sweep_output
        from dexkin.fast.sweep import SchedulerError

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
                fmt=_choice(fmt, "--format", ("npz", "parquet")),
                mode=_choice(mode, "--mode", ("random", "grid")), vary=vary,
                scheduler=scheduler, connect_timeout=timeout, progress=not no_progress,
                json_output=as_json)
        except SchedulerError as exc:  # not about the scenario: printed as it is
            if traceback:
                raise
            _fail(str(exc), EXIT_SCENARIO_ERROR)
    _echo(text)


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
