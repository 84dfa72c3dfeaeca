"""``dexkin solve`` and ``dexkin simulate``: the motion of a scenario under given inputs.

Both take the motion inputs (``--object-twist``, ``--contact-rates``, ``--joint-velocities``) as
comma-separated numbers; :func:`dexkin.app.motion_input` checks them against the grasp.  ``solve``
prints the instantaneous kinematics (:func:`dexkin.app.solve_motion`), ``simulate`` integrates
with the inputs held constant and writes the trajectory (:func:`dexkin.app.simulate_scenario`).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, NoReturn, cast

import typer

from dexkin.cli._common import (
    EXIT_SCENARIO_ERROR,
    MAX_SIMULATE_STEPS,
    ForceOption,
    RankTolOption,
    ScenarioArgument,
    TracebackOption,
    _count,
    _echo,
    _fail,
    _guarded,
    _load,
    _out_path,
    _rank_tol,
    _read_text,
    _real,
    _required,
)

if TYPE_CHECKING:
    from dexkin.trajectory.trajectory import TrajectoryFormat

__all__ = ["PROGRESS_MIN_STEPS", "simulate_command", "solve_command"]

#: The CLI options that carry the motion inputs, by the argument names of dexkin.app.
_LABELS = {"object_twist": "--object-twist", "contact_rates": "--contact-rates",
           "joint_velocities": "--joint-velocities", "weights": "--weights"}

_TWIST_HELP = ("The object's body twist V_po = (vx,vy,vz,wx,wy,wz), v then w, in the object "
               "frame (comma-separated).")
_RATES_HELP = ("Generalized contact velocities eta_dot_gc of all contacts concatenated in contact "
               "order (CDOF numbers; per contact its model's parameters, e.g. pure_rolling: "
               "du_o,dv_o).")
_JOINTS_HELP = ("All n joint velocities in finger order (a free fingertip: its body twist "
                "vx,vy,vz,wx,wy,wz).")

#: The motion inputs shared by solve and simulate.
_ObjectTwist = Annotated[str | None, typer.Option(
    "--object-twist", metavar="VX,VY,VZ,WX,WY,WZ", help=_TWIST_HELP)]
_ContactRates = Annotated[str | None, typer.Option(
    "--contact-rates", metavar="R1,R2,...", help=_RATES_HELP)]
_JointVelocities = Annotated[str | None, typer.Option(
    "--joint-velocities", metavar="Q1,...,QN", help=_JOINTS_HELP)]

#: The trajectory formats (dexkin.trajectory.TRAJECTORY_FORMATS, written out: no import for the
#: help; a test keeps them equal).
_FORMATS: tuple[str, ...] = ("npz", "json", "csv")
#: Runs of at least this many steps show a progress bar when stderr is a terminal.
PROGRESS_MIN_STEPS = 50


def _numbers(text: str | None, option: str) -> list[float] | None:
    """Comma-separated numbers of an option (None when not given); exits 2 on a bad number.

    Counts and finiteness are checked by :func:`dexkin.app.motion_input`, which knows the grasp.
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


def _no_inputs() -> NoReturn:
    _fail("give --object-twist (optionally with --contact-rates), --contact-rates or "
          "--joint-velocities", EXIT_SCENARIO_ERROR)


def solve_command(
    scenario: ScenarioArgument,
    object_twist: _ObjectTwist = None,
    contact_rates: _ContactRates = None,
    joint_velocities: _JointVelocities = None,
    weights: Annotated[str | None, typer.Option(
        "--weights", metavar="W1,...,WN", help="Positive weights of the joint-velocity norm "
                                              "(weighted minimum norm; inverse modes).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON object instead of the "
                                                         "text report.")] = False,
    rank_tol: RankTolOption = None,
    traceback: TracebackOption = False,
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
            _no_inputs()
        from dexkin.app import build_scenario, solve_motion

        built = build_scenario(_load(scenario, traceback))
        sol = solve_motion(built, object_twist=V, contact_rates=r, joint_velocities=q,
                           weights=w, rank_tol=tol, labels=_LABELS)
        out = sol.as_json() if as_json else sol.as_text(scenario)
    _echo(out)


def _output_format(out: Path, fmt: str | None) -> TrajectoryFormat:
    """The format of --out: --format, else its suffix (npz without one); exits 2 otherwise."""
    suffix = out.suffix.lstrip(".").lower()
    if fmt is not None:
        f = fmt.strip().lower()
        if f not in _FORMATS:
            _fail(f"--format: unknown trajectory format {fmt[:40]!r}; expected one of: "
                  f"{', '.join(_FORMATS)}", EXIT_SCENARIO_ERROR)
        if suffix in _FORMATS and suffix != f:
            _fail(f"--format {f} does not match the suffix of --out {out} (.{suffix}); "
                  "Trajectory.load reads a file by its suffix", EXIT_SCENARIO_ERROR)
        return cast("TrajectoryFormat", f)
    if suffix in ("", *_FORMATS):
        return cast("TrajectoryFormat", suffix or "npz")
    _fail(f"--out: cannot tell the format of {out} from its suffix .{suffix}; use .npz, .json or "
          ".csv, or give --format", EXIT_SCENARIO_ERROR)


def simulate_command(
    scenario: ScenarioArgument,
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
    force: ForceOption = False,
    fmt: Annotated[str | None, typer.Option(
        "--format", metavar="npz|json|csv", help="File format (default: from the suffix of "
                                                  "--out, else npz).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON summary instead of the "
                                                         "text summary.")] = False,
    progress: Annotated[bool | None, typer.Option(
        "--progress/--no-progress", help="Show a progress bar on stderr (default: when stderr "
                                         f"is a terminal and N >= {PROGRESS_MIN_STEPS}).")] = None,
    traceback: TracebackOption = False,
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
            _no_inputs()
        T = _real(_required(duration, "--duration"), "--duration")
        n_steps = _count(steps, "--steps", MAX_SIMULATE_STEPS)
        if out is None:
            _fail("--out is required (the trajectory file to write)", EXIT_SCENARIO_ERROR)
        kind = _output_format(Path(out), fmt)
        path = _out_path(out, force, "the trajectory file to write")
        from dexkin.app import SimulationSummary, build_scenario, motion_input, simulate_scenario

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
