"""``dexkin replay TRAJ --engine mujoco``: a trajectory replayed in a physics engine.

Runs :func:`dexkin.app.replay.replay_file` (the scenario recorded in the trajectory, or
``--scenario``) and prints its :class:`~dexkin.physics.ReplayReport`.
"""

from __future__ import annotations

import json
from typing import Annotated

import typer

from dexkin.cli._common import TracebackOption, _echo, _guarded

__all__ = ["replay_command"]


def replay_command(
    trajectory: Annotated[str, typer.Argument(help="A trajectory file (.npz or .json).")],
    engine: Annotated[str, typer.Option("--engine", metavar="ENGINE",
                                        help="The physics engine: mujoco.")] = "mujoco",
    scenario: Annotated[str | None, typer.Option(
        "--scenario", metavar="FILE", help="The scenario it was simulated from (default: the one "
                                           "recorded in the trajectory).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON report.")] = False,
    traceback: TracebackOption = False,
) -> None:
    """Replay a trajectory in a physics engine and report how far it departs from dexkin.

    The fingers are driven along the trajectory's joint path; the object moves under the
    contact forces; the report gives the object's and the contacts' deviations relative to their
    travel, and the engine settings used (docs/hands.md). Needs the mujoco extra.
    """
    text = ""
    with _guarded(traceback, trajectory):
        from dexkin.app.replay import replay_file

        report = replay_file(trajectory, scenario, engine=engine)
        text = json.dumps(report.as_dict(), allow_nan=False) if as_json else report.as_text()
    _echo(text)
