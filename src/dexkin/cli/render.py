"""``dexkin render TRAJ --out FILE``: pictures of a trajectory or plan (viz extra).

Runs :func:`dexkin.app.render.render_file`, which rebuilds the grasp from the scenario the
trajectory records and draws it with MuJoCo's depth-correct renderer
(:mod:`dexkin.viz.render3d`, ``--renderer mujoco``, the default when MuJoCo is installed) or
with matplotlib (``--renderer matplotlib``).
"""

from __future__ import annotations

import json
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
                                                   "dexkin simulate, or a plan file (a phased "
                                                   "plan: each frame captioned with its "
                                                   "phase).")],
    out: Annotated[str | None, typer.Option(
        "--out", metavar="FILE", help="The picture to write: .gif, .mp4 or .png (a still of the "
                                      "last sample); .svg and .pdf with the MuJoCo renderer. "
                                      "Required.")] = None,
    fps: Annotated[str, typer.Option("--fps", metavar="F",
                                     help="Frames per second (from 0.01 to 100).")] = "20",
    max_frames: Annotated[str, typer.Option("--max-frames", metavar="N",
                                            help="The most frames drawn (from 1 to 1000).")
                          ] = "120",
    renderer: Annotated[str | None, typer.Option(
        "--renderer", metavar="NAME",
        help="mujoco: depth-correct 3-D renderer (default when MuJoCo is installed; MP4 needs "
             "imageio-ffmpeg); matplotlib: the 2-D library's 3-D axes (MP4 needs ffmpeg).")
    ] = None,
    width: Annotated[str | None, typer.Option("--width", metavar="PX",
                                              help="Frame width in pixels (16 to 8192; default "
                                                   "1280, matplotlib 512).")] = None,
    height: Annotated[str | None, typer.Option("--height", metavar="PX",
                                               help="Frame height in pixels (default 960, "
                                                    "matplotlib 384).")] = None,
    cones: Annotated[bool, typer.Option("--cones", help="Draw friction cones (mujoco).")] = False,
    scenario: Annotated[str | None, typer.Option(
        "--scenario", metavar="FILE", help="The scenario to take the grasp from (default: the "
                                           "one the file records; needed by a file that "
                                           "records none).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print what was written (file, "
                                                         "renderer, frames, size, seconds, "
                                                         "camera) as JSON.")] = False,
    progress: Annotated[bool | None, typer.Option(
        "--progress/--quiet", help="A progress bar of the frames on stderr (tqdm when "
                                   "installed, else a one-line counter); default: when stderr "
                                   "is a terminal. --quiet: none.")] = None,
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
        import sys

        from dexkin.app.render import render_file
        from dexkin.viz.animation import MAX_FPS, MAX_FRAMES, MIN_FPS

        if renderer is not None and renderer not in ("mujoco", "matplotlib"):
            _fail(f"--renderer must be mujoco or matplotlib; got {renderer!r}",
                  EXIT_SCENARIO_ERROR)
        rate = _real(fps, "--fps", MIN_FPS, MAX_FPS, low_open=False)
        frames = _integer(max_frames, "--max-frames", 1, MAX_FRAMES)
        w = None if width is None else _integer(width, "--width", 16, 8192)
        h = None if height is None else _integer(height, "--height", 16, 8192)
        path = _out_path(out, force, "the picture to write: .gif, .mp4, .png, .svg or .pdf")
        written = render_file(trajectory, path, renderer=renderer, width=w, height=h, fps=rate,
                              max_frames=frames, overwrite=force, cones=cones,
                              scenario=scenario,
                              progress=sys.stderr.isatty() if progress is None else progress,
                              note=lambda line: typer.echo(line, err=True))
    assert written is not None
    _echo(json.dumps(written, indent=2) if as_json else f"wrote {written['path']}")
