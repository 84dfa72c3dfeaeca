"""Writing rendered frames: labels drawn on them, PNG / SVG / PDF stills, GIF / MP4 animations.

Used by :func:`dexkin.viz.render3d.render_scene`.  Labels are drawn with Pillow on raster
outputs and as matplotlib text (vector) over the embedded image in SVG and PDF.  GIFs get one
adaptive 256-colour palette per frame, without dithering; MP4s are H.264 (yuv420p) through
``imageio-ffmpeg``, a pip-installable ffmpeg (``pip install 'dexkin[video]'``).  The progress
bar is tqdm's when tqdm is installed, else a one-line counter on stderr.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dexkin.exceptions import VizDependencyError

__all__ = ["Writer", "annotate", "progress_callback", "separate", "vector_still"]


def _font(size: int) -> Any:
    from PIL import ImageFont

    return ImageFont.load_default(size=size)


def annotate(image: NDArray[np.uint8], labels: Sequence[tuple[float, float, str, str]],
              corner: str | None) -> Any:
    """A Pillow image with the labels (and a caption in the top-left corner) drawn on it."""
    from PIL import Image, ImageDraw

    im = Image.fromarray(image)
    draw = ImageDraw.Draw(im)
    h = image.shape[0]
    font = _font(max(10, round(h / 34)))
    off = 0.012 * h
    w = image.shape[1]
    boxes = []
    for x, y, text, _ in labels:  # kept inside the frame
        tw = draw.textlength(text, font=font) + 2 * off
        boxes.append((min(max(x, 0.0), w - tw), max(y, 2.5 * off + font.size), tw))
    placed = separate(boxes, font.size + off, h)
    for (x, y), (_, _, text, colour) in zip(placed, labels, strict=True):
        draw.text((x + off, y - off), text, fill=colour, font=font, anchor="ld",
                  stroke_width=max(1, round(h / 320)), stroke_fill="white")
    if corner:
        draw.text((0.015 * h, 0.015 * h), corner, fill="#333333", font=_font(max(9, round(h / 45))))
    return im


def separate(boxes: Sequence[tuple[float, float, float]], line: float, height: float
             ) -> list[tuple[float, float]]:
    """Label positions moved apart: no two label boxes overlap.

    Args:
        boxes: per label, ``(x, y, width)``: its left and baseline in pixels (y down), its width.
        line: the height of a label (and the step by which one is moved).
        height: the image's height (a label is moved up instead when down leaves the frame).

    Returns:
        Per label, ``(x, y)``: the first placed as given, each next one moved by whole lines
        (up one, down one, up two, …) from where it was given until it overlaps none placed
        before (as given when every place tried does).
    """
    placed: list[tuple[float, float, float]] = []
    out = []
    for x, y, width in boxes:
        def clash(yy: float, x: float = x, width: float = width) -> bool:
            return any(x < px + pw and px < x + width and abs(yy - py) < line
                       for px, py, pw in placed)
        for k in range(1, 2 * len(boxes) + 2):  # 0, +1, -1, +2, -2, ... lines
            step = (k // 2) * (1 if k % 2 else -1)
            yy = y + step * line
            if line <= yy <= height and not clash(yy):
                break
        else:
            yy = y
        placed.append((x, yy, width))
        out.append((x, yy))
    return out


def vector_still(image: NDArray[np.uint8], labels: Sequence[tuple[float, float, str, str]],
                  path: Path, fmt: str) -> None:
    """An SVG or PDF: the raster image embedded by matplotlib, the labels as vector text."""
    from matplotlib import patheffects

    from dexkin.viz._backend import new_figure

    h, w = image.shape[:2]
    fig = new_figure((w / 100, h / 100), 100.0)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.imshow(image, interpolation="none")
    ax.set_axis_off()
    off = 0.012 * h
    size = h / 34  # pixels, as the raster labels (text about 0.6 of it wide per character)
    placed = separate([(x, y, 0.6 * size * len(text) + 2 * off) for x, y, text, _ in labels],
                      size + off, h)
    for (x, y), (_, _, text, colour) in zip(placed, labels, strict=True):
        ax.text(x + off, y - off, text, color=colour, fontsize=size * 0.72, va="bottom",
                path_effects=[patheffects.withStroke(linewidth=3, foreground="white")])
    fig.savefig(path, format=fmt, dpi=100)


def progress_callback(total: int, enabled: bool | Callable[[float], None]) -> Callable[[int], None]:
    """A callback ``(frames done)``: the user's, tqdm's bar, a one-line stderr counter, or none."""
    if callable(enabled):
        return lambda n: enabled(n / total)
    if not enabled or total < 2:
        return lambda n: None
    try:
        from tqdm import tqdm  # type: ignore[import-untyped, unused-ignore]
    except ImportError:
        def counter(n: int) -> None:
            sys.stderr.write(f"\rrendering frame {n}/{total}" + ("\n" if n == total else ""))
            sys.stderr.flush()
        return counter
    bar = tqdm(total=total, unit="frame", desc="rendering", file=sys.stderr)

    def tick(n: int) -> None:
        bar.update(n - bar.n)
        if n == total:
            bar.close()
    return tick


class Writer:
    """Frames into a GIF (Pillow) or an MP4 (imageio-ffmpeg), written to :attr:`tmp`."""

    def __init__(self, path: Path, fps: float, size: tuple[int, int]) -> None:
        self.path, self.fps, self.size = path, fps, size
        self.tmp = path  # the temporary file written (set by render_scene)
        self.images: list[Any] = []
        self.mp4: Any = None
        if path.suffix.lower() == ".mp4":
            try:
                import imageio_ffmpeg  # type: ignore[import-untyped, unused-ignore]
            except ImportError:
                raise VizDependencyError(
                    f"cannot write {path}: MP4 needs imageio-ffmpeg (a pip-installable "
                    "ffmpeg): pip install 'dexkin[video]' (or pip install imageio-ffmpeg)"
                ) from None
            self._ffmpeg = imageio_ffmpeg

    def add(self, im: Any) -> None:
        if self.path.suffix.lower() == ".gif":
            from PIL import Image

            self.images.append(im.quantize(colors=256, method=Image.Quantize.MEDIANCUT,
                                           dither=Image.Dither.NONE))
            return
        if self.mp4 is None:
            self.mp4 = self._ffmpeg.write_frames(
                str(self.tmp), self.size, fps=self.fps, codec="libx264", pix_fmt_out="yuv420p",
                quality=8, macro_block_size=2, output_params=["-f", "mp4"])
            self.mp4.send(None)
        self.mp4.send(np.ascontiguousarray(np.asarray(im)))

    def finish(self) -> None:
        if self.path.suffix.lower() == ".gif":
            self.images[0].save(self.tmp, format="GIF", save_all=True,
                                append_images=self.images[1:], duration=round(1000 / self.fps),
                                loop=0, optimize=False)
        elif self.mp4 is not None:
            self.mp4.close()
