"""``dexkin render TRAJ --out FILE``: pictures of a trajectory (viz extra).

Runs :func:`dexkin.app.render.render_trajectory`, which rebuilds the grasp from the scenario
the trajectory records and draws it with :mod:`dexkin.viz`.
"""

from __future__ import annotations

from typing import Annotated

import typer

from dexkin.cli._common import (
    EXIT_SCENARIO_ERROR,
    ForceOption,
    TracebackOption,
    _echo,
    _fail,
    _guarded,
    _integer,
    _out_path,
    _real,
)

__all__ = ["render_command"]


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
    force: ForceOption = False,
    traceback: TracebackOption = False,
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
        from dexkin.app.render import render_trajectory
        from dexkin.viz.animation import MAX_FPS, MAX_FRAMES, MIN_FPS

        rate = _real(fps, "--fps", MIN_FPS, MAX_FPS, low_open=False)
        frames = _integer(max_frames, "--max-frames", 1, MAX_FRAMES)
        path = _out_path(out, force, "the picture to write: .gif, .mp4 or .png")
        written = render_trajectory(trajectory, path, fps=rate, max_frames=frames,
                                    overwrite=force)
    _echo(f"wrote {written}")
