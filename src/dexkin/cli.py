"""The ``dexkin`` command line: ``analyze``, ``solve`` and ``simulate`` (docs/cli.md).

* ``dexkin analyze SCENARIO [--json]``: ranks, the section-4 tests and the classification;
* ``dexkin solve SCENARIO --object-twist ... [--contact-rates ...] | --contact-rates ... |
  --joint-velocities ... [--weights ...] [--json]``: the instantaneous kinematics of sect. 3–4;
* ``dexkin simulate SCENARIO <inputs as for solve> --duration T [--steps N] --out FILE [--force]
  [--format npz|json|csv] [--json]``: integrate with the inputs held constant.

Thin by design: it parses the arguments, calls :mod:`dexkin.io` (load, build, analyse, solve,
simulate) and prints.  A bad scenario (missing file, invalid YAML, a schema violation, an
inconsistent state) or a bad option value (a wrong count of numbers, an unparsable number, an
existing output file) prints one line ``error: ...`` on stderr and exits with status 2, never a
traceback; an unexpected internal error prints one line too and exits with status 1
(``--traceback`` shows it).  Only ``simulate`` writes a file (its ``--out``).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, NoReturn

import typer

from dexkin import __version__
from dexkin.exceptions import DexkinError
from dexkin.io import (
    MotionInputError,
    Scenario,
    SimulationSummary,
    analyze,
    build_scenario,
    load_scenario,
    motion_input,
    simulate_scenario,
    solve_motion,
)

__all__ = ["EXIT_INTERNAL_ERROR", "EXIT_SCENARIO_ERROR", "app", "main"]

#: Exit status for a bad scenario or an inconsistent grasp.
EXIT_SCENARIO_ERROR = 2
#: Exit status for an unexpected error (a bug in dexkin).
EXIT_INTERNAL_ERROR = 1

app = typer.Typer(
    name="dexkin",
    help="Kinematics of dextrous manipulation (Han & Trinkle): analyse grasp scenarios, solve "
         "and simulate their motions.",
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
    """Kinematics of dextrous manipulation (Han & Trinkle): analyse, solve, simulate."""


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
    """Comma-separated numbers of an option (None when not given); exits 2 on a bad number."""
    if text is None:
        return None
    items = [t.strip() for t in text.split(",")]
    if items == [""]:
        return []
    out = []
    for i, item in enumerate(items):
        try:
            out.append(float(item))
        except ValueError:
            _fail(f"{option}: cannot read {item!r} (item {i + 1} of {len(items)} in {text!r}) as "
                  "a number; expected comma-separated numbers, e.g. 0,-1,0,0,0,1",
                  EXIT_SCENARIO_ERROR)
    return out


@contextmanager
def _guarded(traceback: bool, scenario: str) -> Iterator[None]:
    """The error handling of ``analyze``: DexkinError → one line, status 2; others → status 1.

    Errors naming an option (MotionInputError) are printed as they are, other DexkinErrors with
    the scenario's name in front (the errors of reading it already name it: :func:`_load`).
    """
    try:
        yield
    except (typer.Exit, KeyboardInterrupt):
        raise
    except MotionInputError as exc:
        if traceback:
            raise
        _fail(str(exc), EXIT_SCENARIO_ERROR)
    except DexkinError as exc:
        if traceback:
            raise
        _fail(f"{scenario}: {exc}", EXIT_SCENARIO_ERROR)
    except Exception as exc:
        if traceback:
            raise
        _fail(f"unexpected {type(exc).__name__}: {exc} (a bug in dexkin; rerun with "
              "--traceback and report it)", EXIT_INTERNAL_ERROR)


def _load(scenario: str, traceback: bool) -> Scenario:
    """Read and validate the scenario; its errors name the file (one line, status 2)."""
    try:
        return load_scenario(scenario)
    except DexkinError as exc:
        if traceback:
            raise
        _fail(str(exc), EXIT_SCENARIO_ERROR)


def _echo(out: str) -> None:
    typer.echo(out, nl=not out.endswith("\n"))


@app.command("solve")
def solve_command(
    scenario: Annotated[str, typer.Argument(help="The scenario file (YAML; docs/scenarios.md).")],
    object_twist: Annotated[str | None, typer.Option(
        "--object-twist", metavar="VX,VY,VZ,WX,WY,WZ", help=_TWIST_HELP)] = None,
    contact_rates: Annotated[str | None, typer.Option(
        "--contact-rates", metavar="R1,R2,...", help=_RATES_HELP)] = None,
    joint_velocities: Annotated[str | None, typer.Option(
        "--joint-velocities", metavar="Q1,...,QN", help=_JOINTS_HELP)] = None,
    weights: Annotated[str | None, typer.Option(
        "--weights", metavar="W1,...,WN", help="Positive weights of the joint-velocity norm "
                                              "(weighted minimum norm; inverse modes).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON object instead of the "
                                                         "text report.")] = False,
    rank_tol: Annotated[float | None, typer.Option(
        "--rank-tol", help="Absolute rank tolerance (default: the scenario's tolerances.rank, "
                           "else RANK_RTOL * max(sigma_1, 1)).")] = None,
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
        if rank_tol is not None and not rank_tol > 0:
            _fail(f"--rank-tol must be positive; got {rank_tol:g}", EXIT_SCENARIO_ERROR)
        V = _numbers(object_twist, "--object-twist")
        r = _numbers(contact_rates, "--contact-rates")
        q = _numbers(joint_velocities, "--joint-velocities")
        w = _numbers(weights, "--weights")
        if V is None and r is None and q is None:
            _fail("give --object-twist (optionally with --contact-rates), --contact-rates or "
                  "--joint-velocities", EXIT_SCENARIO_ERROR)
        built = build_scenario(_load(scenario, traceback))
        sol = solve_motion(built, object_twist=V, contact_rates=r, joint_velocities=q,
                           weights=w, rank_tol=rank_tol, labels=_LABELS)
        out = sol.as_json() if as_json else sol.as_text(scenario)
    _echo(out)


_FORMATS = ("npz", "json", "csv")
#: Runs of at least this many steps show a progress bar when stderr is a terminal.
PROGRESS_MIN_STEPS = 50


def _positive(text: str | None, option: str, kind: Callable[[str], float]) -> float:
    if text is None:
        _fail(f"{option} is required", EXIT_SCENARIO_ERROR)
    try:
        value = kind(text.strip())
    except ValueError:
        what = "an integer" if kind is int else "a number"
        _fail(f"{option}: cannot read {text!r} as {what}", EXIT_SCENARIO_ERROR)
    if not (math.isfinite(value) and value > 0):
        _fail(f"{option} must be positive; got {text}", EXIT_SCENARIO_ERROR)
    return value


def _output_format(out: Path, fmt: str | None) -> str:
    suffix = out.suffix.lstrip(".").lower()
    if fmt is not None:
        f = fmt.strip().lower()
        if f not in _FORMATS:
            _fail(f"--format: unknown trajectory format {fmt!r}; expected one of: "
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
    object_twist: Annotated[str | None, typer.Option(
        "--object-twist", metavar="VX,VY,VZ,WX,WY,WZ", help=_TWIST_HELP)] = None,
    contact_rates: Annotated[str | None, typer.Option(
        "--contact-rates", metavar="R1,R2,...", help=_RATES_HELP)] = None,
    joint_velocities: Annotated[str | None, typer.Option(
        "--joint-velocities", metavar="Q1,...,QN", help=_JOINTS_HELP)] = None,
    duration: Annotated[str | None, typer.Option(
        "--duration", metavar="T", help="Final time (> 0). Required.")] = None,
    steps: Annotated[str, typer.Option(
        "--steps", metavar="N", help="Number of fixed RKMK4 steps.")] = "100",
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
        T = _positive(duration, "--duration", float)
        n_steps = int(_positive(steps, "--steps", int))
        if out is None:
            _fail("--out is required (the trajectory file to write)", EXIT_SCENARIO_ERROR)
        path = Path(out)
        kind = _output_format(path, fmt)
        if path.is_dir():
            _fail(f"--out: {path} is a directory", EXIT_SCENARIO_ERROR)
        if path.exists() and not force:
            _fail(f"--out: {path} exists; refusing to overwrite it (pass --force)",
                  EXIT_SCENARIO_ERROR)
        if not path.parent.is_dir():
            _fail(f"--out: the directory {path.parent} does not exist", EXIT_SCENARIO_ERROR)
        scn = _load(scenario, traceback)
        yaml_text = Path(scenario).read_text(encoding="utf-8")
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
        try:
            written = traj.save(path, overwrite=force, fmt=kind)
        except OSError as exc:
            _fail(f"--out: cannot write {path}: {exc.strerror or exc}", EXIT_SCENARIO_ERROR)
        summary = SimulationSummary(traj, written, kind)
        text = summary.as_json() if as_json else summary.as_text(scenario)
    _echo(text)


def main() -> None:
    """Entry point of the ``dexkin`` script."""
    app(prog_name="dexkin")
