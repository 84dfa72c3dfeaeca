"""The optional plotting dependencies, loaded only when a picture is made; output files.

matplotlib and Pillow are the ``viz`` extra (``pip install 'dexkin[viz]'``).  Nothing here imports
them at module level: :func:`require_matplotlib` and :func:`require_pillow` import them on first
use and turn a missing package into a one-line :class:`VizDependencyError`.

Figures are :class:`matplotlib.figure.Figure` objects with an Agg canvas attached
(:func:`new_figure`), never pyplot figures: no GUI backend is chosen, no global figure list is
touched, and everything works headless.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from dexkin.exceptions import ArgumentError, VizDependencyError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from matplotlib.figure import Figure

__all__ = [
    "INSTALL_HINT",
    "VizDependencyError",
    "check_output_path",
    "new_figure",
    "require_matplotlib",
    "require_pillow",
    "save_figure",
]

#: How to get the optional dependencies.
INSTALL_HINT = "pip install 'dexkin[viz]'"


def require_matplotlib() -> Any:
    """Import and return :mod:`matplotlib` (with its 3-D toolkit), or raise.

    Raises:
        VizDependencyError: when matplotlib (≥ 3.7) cannot be imported.
    """
    try:
        import matplotlib
        import mpl_toolkits.mplot3d  # noqa: F401  (registers the "3d" projection)
        from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: F401
    except ImportError as exc:
        raise VizDependencyError(
            f"dexkin.viz needs matplotlib, which is not installed ({exc}); "
            f"install it with: {INSTALL_HINT}") from None
    return matplotlib


def require_pillow() -> Any:
    """Import and return :mod:`PIL.Image`, or raise.

    Raises:
        VizDependencyError: when Pillow cannot be imported.
    """
    try:
        from PIL import Image
    except ImportError as exc:
        raise VizDependencyError(
            f"writing GIF animations needs Pillow, which is not installed ({exc}); "
            f"install it with: {INSTALL_HINT}") from None
    return Image


def new_figure(figsize: tuple[float, float], dpi: float = 100.0, *,
               layout: Literal["constrained", "tight"] | None = None) -> Figure:
    """A :class:`~matplotlib.figure.Figure` on an Agg canvas (no pyplot, no GUI backend).

    Args:
        figsize: (width, height) in inches.
        dpi: dots per inch; the canvas is ``int(width · dpi) × int(height · dpi)`` pixels.
        layout: matplotlib layout engine (``"constrained"``, ``"tight"``) or None.
    """
    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=dpi, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def check_output_path(out: str | os.PathLike[str], *, overwrite: bool,
                      suffixes: tuple[str, ...]) -> Path:
    """Validate an output file name before anything expensive is drawn.

    Args:
        out: the file to write.
        overwrite: allow replacing an existing file.
        suffixes: accepted suffixes (lower case, with the dot).

    Returns:
        The path.

    Raises:
        ArgumentError: unknown suffix, missing parent directory, or an existing file without
            ``overwrite``.
    """
    p = Path(out)
    if p.suffix.lower() not in suffixes:
        raise ArgumentError(f"cannot write {p}: unknown picture format {p.suffix or '(none)'!r}; "
                            f"expected one of {', '.join(suffixes)}")
    if not p.parent.is_dir():
        raise ArgumentError(f"cannot write {p}: directory {p.parent} does not exist")
    if p.exists() and not overwrite:
        raise ArgumentError(f"{p} exists; refusing to overwrite it (pass overwrite=True / --force)")
    if p.is_dir():
        raise ArgumentError(f"cannot write {p}: it is a directory")
    return p


def save_figure(fig: Figure, out: str | os.PathLike[str], *, overwrite: bool = False,
                dpi: float | None = None) -> Path:
    """Save a figure to PNG, SVG or PDF, refusing to replace an existing file.

    Args:
        fig: the figure (from :func:`~dexkin.viz.plot_traces` and friends).
        out: the file; its suffix chooses the format.
        overwrite: allow replacing an existing file.
        dpi: resolution (default: the figure's).

    Returns:
        The path written.

    Raises:
        ArgumentError: unknown suffix, missing directory, or an existing file without
            ``overwrite``.
    """
    from dexkin._output import atomic_output

    p = check_output_path(out, overwrite=overwrite, suffixes=(".png", ".svg", ".pdf"))
    with atomic_output(p, overwrite=overwrite) as tmp:  # never a partial file at ``p``
        fig.savefig(tmp, dpi=dpi if dpi is not None else fig.dpi, format=p.suffix[1:])
    return p
