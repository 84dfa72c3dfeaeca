"""Animations of a trajectory: GIF (Pillow), MP4 (ffmpeg) or a PNG still of the last sample.

:func:`render_trajectory` draws each chosen sample with the 3-D scene of
:mod:`dexkin.viz.scene`, plus the contact traces so far painted on the moving bodies (solid on
the object, dashed on the finger) and the object's velocity at the contacts.  Without a grasp it
draws what the arrays hold: contact points and their paths, contact frames from the normals, the
object frame and the link frames (:mod:`dexkin.app.render` rebuilds the grasp a trajectory file
records).

Frames are drawn on an Agg canvas and written by Pillow (GIF, one shared palette so that the
file stays small) or piped to ffmpeg (MP4).  The output file is written atomically
(:mod:`dexkin._output`: a temporary file in the same folder, synced, then renamed; errors name
the target); an existing file is never replaced unless ``overwrite=True``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from dexkin._output import atomic_output, check_output
from dexkin.exceptions import ArgumentError, VizDependencyError
from dexkin.fingers import SerialChain
from dexkin.grasp import Grasp
from dexkin.trajectory import Trajectory
from dexkin.viz._backend import (
    check_output_path,
    new_figure,
    require_matplotlib,
    require_pillow,
)
from dexkin.viz._trajectory import Traces, as_trajectory, body_traces, resolve_grasp
from dexkin.viz.geometry import (
    chain_skeleton,
    contact_frames,
    material_velocity,
    scene_scale,
    transform,
)
from dexkin.viz.scene import (
    AXIS_RGB,
    CONTACT_RGB,
    DEFAULT_VIEW,
    FRAME_FRACTION,
    VELOCITY_FRACTION,
    VELOCITY_RGB,
    Body,
    Snapshot,
    chain_columns,
    describe_grasp,
    draw_snapshot,
    legend_handles,
    link_radius,
    make_bodies,
    set_cube_limits,
    style_axes,
    surface_lengths,
)

__all__ = ["FORMATS", "GIF_COLORS", "MAX_FPS", "MAX_FRAMES", "MIN_FPS", "frame_indices",
           "render_trajectory"]

F = NDArray[np.float64]

#: Output formats by suffix.
FORMATS = (".gif", ".mp4", ".png")
#: How much larger the bodies are drawn when the axes are hidden (``set_box_aspect(zoom=)``).
BARE_ZOOM = 1.3
#: Colours of the shared GIF palette.
GIF_COLORS = 128
#: Frame rates accepted (frames per second): a GIF stores each frame's duration in hundredths
#: of a second, from 1 (100 fps) to 65535 (0.0015 fps); 0.01 fps is 100 s a frame.
MIN_FPS = 0.01
MAX_FPS = 100.0
#: Largest resolution (dots per inch), figure side (inches) and pixels per frame accepted.
MAX_DPI = 1000.0
MAX_FIGSIZE = 100.0
MAX_PIXELS = 5e7
#: Most frames drawn (a GIF keeps every frame in memory: 0.9 MB each at the default size).
MAX_FRAMES = 1000


def frame_indices(n_samples: int, max_frames: int) -> NDArray[np.int64]:
    """Samples to draw: ``min(n_samples, max_frames)`` evenly spaced, first and last included."""
    if n_samples < 1:
        raise ArgumentError(f"a trajectory to animate needs samples; got {n_samples}")
    n = min(n_samples, max_frames)
    return np.unique(np.round(np.linspace(0, n_samples - 1, n)).astype(np.int64))


class _Scene:
    """Everything a frame needs, computed once for the whole trajectory."""

    def __init__(self, tr: Trajectory, grasp: Grasp | None) -> None:
        self.tr = tr
        self.grasp = grasp
        self.traces: Traces = body_traces(tr)
        self.frames = contact_frames(tr, grasp)
        self.skeletons: list[F] = []
        chains: list[tuple[SerialChain, slice]] = [] if grasp is None else chain_columns(grasp)
        for chain, cols in chains:
            self.skeletons.append(chain_skeleton(chain, tr.theta[:, cols]))
        key = [tr.object_pose[:, :3, 3], tr.contact_point.reshape(-1, 3),
               tr.tip_pose[:, :, :3, 3].reshape(-1, 3), *[s.reshape(-1, 3) for s in self.skeletons]]
        self.scale = scene_scale(np.concatenate(key),
                                 surface_lengths(grasp) if grasp is not None else [])
        self.bodies: list[Body] = [] if grasp is None else make_bodies(
            grasp, self.traces.object_points.reshape(-1, 3),
            [self.traces.finger_points[:, k] for k in range(grasp.m)], self.scale)
        self.link_radius = 0.0 if grasp is None else link_radius(grasp, self.scale)
        self.frame_scale = FRAME_FRACTION * self.scale
        self.velocity = material_velocity(tr, "object")
        vmax = float(np.max(np.linalg.norm(self.velocity, axis=-1), initial=0.0))
        self.velocity_scale = VELOCITY_FRACTION * self.scale / vmax if vmax > 0 else 0.0
        self.limits = self._limits(np.concatenate(key))

    def _limits(self, key: F) -> F:
        """Palm points covering every frame (bodies at all their poses, key points, arrows)."""
        tr = self.tr
        pts = [key, (tr.contact_point + self.velocity * self.velocity_scale).reshape(-1, 3)]
        for b in self.bodies:
            v = np.unique(b.quads.reshape(-1, 3), axis=0)
            v = v[::max(1, len(v) // 400)]
            g = tr.object_pose if b.contact is None else tr.tip_pose[:, b.contact]
            pts.append(transform(g[:, None], v).reshape(-1, 3))
        return np.concatenate(pts)

    def snapshot(self, i: int) -> Snapshot:
        tr = self.tr
        return Snapshot(tr.object_pose[i], tr.tip_pose[i], self.frames[i],
                        tuple(s[i] for s in self.skeletons))

    def trace_lines(self, i: int) -> list[tuple[F, F | None, str, str]]:
        """Traces up to sample i: painted on the bodies, or palm paths without a grasp."""
        tr, T = self.tr, self.traces
        out: list[tuple[F, F | None, str, str]] = []
        for k in range(tr.contact_point.shape[1]):
            colour = CONTACT_RGB[k % len(CONTACT_RGB)]
            if self.grasp is None:
                p = tr.contact_point[:i + 1, k]
                out.append((p, None, colour, "-"))
                continue
            g_o = tr.object_pose[i]
            out.append((transform(g_o, T.object_points[:i + 1, k]),
                        T.object_normals[:i + 1, k] @ g_o[:3, :3].T, colour, "-"))
            if self.grasp.contacts[k].has_surface:
                g_l = tr.tip_pose[i, k]
                out.append((transform(g_l, T.finger_points[:i + 1, k]),
                            T.finger_normals[:i + 1, k] @ g_l[:3, :3].T, colour, "--"))
        return out


# ---------------------------------------------------------------------------- writers
class _Sink:
    def __init__(self, path: Path, fig: Any, fps: float, dpi: float) -> None:
        self.path = path
        self.fig = fig
        self.fps = fps
        self.dpi = dpi

    def add(self) -> None:
        raise NotImplementedError

    def finish(self) -> None:
        """Write whatever is buffered (the file is complete afterwards)."""

    def abort(self) -> None:
        """Release resources after a failure."""


class _GifSink(_Sink):
    def __init__(self, path: Path, fig: Any, fps: float, dpi: float) -> None:
        super().__init__(path, fig, fps, dpi)
        self.Image = require_pillow()
        self.frames: list[NDArray[np.uint8]] = []

    def add(self) -> None:
        self.fig.canvas.draw()
        self.frames.append(np.array(self.fig.canvas.buffer_rgba())[..., :3])

    def finish(self) -> None:
        Image = self.Image
        none = Image.Dither.NONE if hasattr(Image, "Dither") else Image.NONE
        median = Image.Quantize.MEDIANCUT if hasattr(Image, "Quantize") else Image.MEDIANCUT
        pick = np.unique(np.linspace(0, len(self.frames) - 1, min(6, len(self.frames)))
                         .round().astype(int))
        sample = Image.fromarray(np.concatenate([self.frames[i] for i in pick], axis=0))
        fixed = np.array([_rgb255(c) for c in _RESERVED], dtype=np.uint8)
        shades = sample.quantize(colors=GIF_COLORS - len(fixed), method=median, dither=none)
        pal = np.array(shades.getpalette()[:3 * (GIF_COLORS - len(fixed))], dtype=np.uint8)
        palette = Image.new("P", (1, 1))
        palette.putpalette(np.concatenate([fixed.ravel(), pal]).tolist())
        images = [Image.fromarray(a).quantize(palette=palette, dither=none) for a in self.frames]
        images[0].save(self.path, format="GIF", save_all=True, append_images=images[1:],
                       duration=round(1000 / self.fps), loop=0, disposal=1)


def _rgb255(colour: str | tuple[float, float, float]) -> tuple[int, int, int]:
    from matplotlib.colors import to_rgb

    r, g, b = to_rgb(colour)
    return round(255 * r), round(255 * g), round(255 * b)


#: Colours kept exactly in the GIF palette (lines and text), the rest is shared by shading.
_RESERVED = ("#ffffff", "#000000", "#111111", "#333333", "#808080", "#d9d9d9", *AXIS_RGB,
             *CONTACT_RGB, VELOCITY_RGB)


class _Mp4Sink(_Sink):
    def __init__(self, path: Path, fig: Any, fps: float, dpi: float) -> None:
        super().__init__(path, fig, fps, dpi)
        from matplotlib.animation import FFMpegWriter

        self.writer = FFMpegWriter(
            fps=cast(Any, fps), codec="libx264",
            extra_args=["-pix_fmt", "yuv420p", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
        self.writer.setup(fig, str(path), dpi=dpi)

    def add(self) -> None:
        self.writer.grab_frame()

    def finish(self) -> None:
        self.writer.finish()

    def abort(self) -> None:
        try:
            self.writer.finish()
        except Exception:  # pragma: no cover - best effort after another error
            pass


def _require_ffmpeg(path: Path) -> None:
    """MP4 output needs ffmpeg: checked before anything is drawn."""
    require_matplotlib()
    from matplotlib.animation import FFMpegWriter

    if not FFMpegWriter.isAvailable():
        raise VizDependencyError(f"cannot write {path}: MP4 output needs the ffmpeg program on the "
                                 "PATH, which was not found; install ffmpeg or write a .gif")


class _PngSink(_Sink):
    def add(self) -> None:
        self.fig.savefig(self.path, format="png", dpi=self.dpi)


_SINKS: dict[str, type[_Sink]] = {".gif": _GifSink, ".mp4": _Mp4Sink, ".png": _PngSink}


# ---------------------------------------------------------------------------- public
def render_trajectory(traj: Trajectory | str | os.PathLike[str], out: str | os.PathLike[str], *,
                      grasp: Grasp | None = None, fps: float = 20, max_frames: int = 120,
                      overwrite: bool = False, dpi: float = 80,
                      figsize: tuple[float, float] = (6.4, 4.8),
                      view: tuple[float, float] | None = None, title: str | None = None,
                      show_velocities: bool = True, show_axes: bool = False,
                      progress: Callable[[float], None] | None = None) -> Path:
    """Animate a trajectory into a GIF or MP4 file, or draw its last sample into a PNG.

    Args:
        traj: the trajectory, or a trajectory file (``.npz`` / ``.json``).
        out: output file; the suffix chooses the format: ``.gif`` (Pillow), ``.mp4`` (ffmpeg
            through matplotlib), ``.png`` (a still of the last sample).
        grasp: the grasp that made the trajectory.  None: only what the arrays hold is drawn
            (points, frames, paths); :func:`dexkin.app.render.render_trajectory` passes the
            grasp rebuilt from ``traj.metadata["scenario_yaml"]`` (where the CLI stores the
            scenario).
        fps: frames per second of the animation (each frame is one drawn sample), from
            :data:`MIN_FPS` to :data:`MAX_FPS`.
        max_frames: at most this many samples are drawn (1 to :data:`MAX_FRAMES`), evenly
            spaced, first and last included.
        overwrite: replace an existing ``out``.
        dpi: dots per inch, at most :data:`MAX_DPI`; frames are ``figsize · dpi`` pixels
            (at most :data:`MAX_PIXELS`).
        figsize: (width, height) in inches.
        view: ``(elev, azim)`` in degrees (default :data:`~dexkin.viz.scene.DEFAULT_VIEW`).
        title: the title (default: a description of the grasp and the simulation mode).
        show_velocities: draw the object's velocity at the contact points (black arrows).
        show_axes: draw the palm's axes, ticks and grid (off: the bodies alone, larger).
        progress: called with the fraction of frames drawn.

    Returns:
        The path written.

    Raises:
        ArgumentError: an unknown suffix, an existing file without ``overwrite``, a missing
            directory, bad ``fps`` / ``max_frames`` / ``dpi`` / ``figsize``.
        VizDependencyError: matplotlib missing, or ffmpeg missing for MP4.
        DexkinError: a grasp that does not match the trajectory.
        OutputError: the file cannot be written (not a regular file, no permission, disk
            full); nothing is left under ``out``.
        VizDependencyError: matplotlib (or, for GIF, Pillow) is not installed.
    """
    path = check_output_path(out, overwrite=overwrite, suffixes=FORMATS)
    check_output(path, overwrite=overwrite)
    suffix = path.suffix.lower()
    for name, value, low, high in (("fps", fps, MIN_FPS, MAX_FPS), ("dpi", dpi, 1.0, MAX_DPI)):
        if not (isinstance(value, int | float) and not isinstance(value, bool)
                and math.isfinite(value) and value > 0):
            raise ArgumentError(f"{name} must be a positive number; got {value!r}")
        if not low <= value <= high:
            raise ArgumentError(f"{name} must be from {low:g} to {high:g}; got {value!r}")
    if not (len(figsize) == 2 and all(isinstance(x, int | float) and math.isfinite(x)
                                      and 0 < x <= MAX_FIGSIZE for x in figsize)):
        raise ArgumentError(f"figsize must be (width, height) in inches, each in (0, "
                            f"{MAX_FIGSIZE:g}]; got {figsize!r}")
    if figsize[0] * figsize[1] * dpi * dpi > MAX_PIXELS:
        raise ArgumentError(f"frames of {figsize[0]:g} x {figsize[1]:g} in at {dpi:g} dpi have "
                            f"more than {MAX_PIXELS:g} pixels; lower dpi or figsize")
    if isinstance(max_frames, bool) or not (isinstance(max_frames, int) and max_frames >= 1):
        raise ArgumentError(f"max_frames must be an integer ≥ 1; got {max_frames!r}")
    if max_frames > MAX_FRAMES:
        raise ArgumentError(f"max_frames must be at most {MAX_FRAMES}; got {max_frames!r}")
    if suffix == ".mp4":
        _require_ffmpeg(path)
    tr = as_trajectory(traj)
    require_matplotlib()
    if suffix == ".gif":
        require_pillow()
    g = resolve_grasp(tr, grasp)
    scene = _Scene(tr, g)
    idx = frame_indices(len(tr), max_frames)[-1:] if suffix == ".png" else \
        frame_indices(len(tr), max_frames)
    elev, azim = DEFAULT_VIEW if view is None else view

    fig = new_figure(figsize, dpi)
    ax: Any = fig.add_axes((0.0, 0.0, 1.0, 0.93), projection="3d")
    mode = tr.metadata.get("mode")
    head = title if title is not None else (
        (describe_grasp(g) if g is not None else f"{tr.contact_point.shape[1]} contacts "
         "(points and frames only)") + (f" — {mode} mode" if mode else ""))
    fig.suptitle(head, fontsize=9)
    clock = fig.text(0.02, 0.02, "", fontsize=8, family="monospace")
    handles = legend_handles(velocities=show_velocities and scene.velocity_scale > 0,
                             traces=g is not None, chains=bool(scene.skeletons),
                             paths=g is None)
    fig.legend(handles=handles, loc="upper right", bbox_to_anchor=(0.995, 0.93), fontsize=6.5,
               framealpha=0.8)

    with atomic_output(path, overwrite=overwrite) as tmp:
        sink = _SINKS[suffix](tmp, fig, float(fps), float(dpi))
        try:
            for n, i in enumerate(idx):
                ax.cla()
                ax.view_init(elev=elev, azim=azim)
                style_axes(ax)
                draw_snapshot(ax, scene.bodies, scene.snapshot(int(i)),
                              frame_scale=scene.frame_scale,
                              velocities=scene.velocity[i] if show_velocities else None,
                              velocity_scale=scene.velocity_scale,
                              traces=scene.trace_lines(int(i)),
                              link_radius=scene.link_radius, point_frames=g is None)
                set_cube_limits(ax, scene.limits, zoom=1.0 if show_axes else BARE_ZOOM)
                if not show_axes:
                    ax.set_axis_off()
                clock.set_text(f"t = {tr.t[i]:8.4f}   closure residual "
                               f"{tr.closure_residual[i]:.1e}")
                sink.add()
                if progress is not None:
                    progress((n + 1) / len(idx))
            sink.finish()
        except BaseException:
            sink.abort()
            raise
    return path
