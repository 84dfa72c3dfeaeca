"""Pictures of grasps and trajectories (the optional ``viz`` extra: matplotlib and Pillow).

``import dexkin.viz`` needs neither package; they are imported when a picture is made, and a
missing one raises :class:`VizDependencyError` (``pip install 'dexkin[viz]'``).  Figures are
drawn on Agg canvases (no pyplot, no GUI backend), so everything works headless.
"""

from dexkin.viz._backend import INSTALL_HINT, VizDependencyError, save_figure
from dexkin.viz.animation import FORMATS, render_trajectory
from dexkin.viz.geometry import (
    chain_skeleton,
    chart_window,
    contact_frames,
    material_velocity,
    surface_mesh,
)
from dexkin.viz.plots import plot_time_series, plot_traces
from dexkin.viz.scene import draw_grasp, plot_grasp

__all__ = [
    "FORMATS",
    "INSTALL_HINT",
    "VizDependencyError",
    "chain_skeleton",
    "chart_window",
    "contact_frames",
    "draw_grasp",
    "material_velocity",
    "plot_grasp",
    "plot_time_series",
    "plot_traces",
    "render_trajectory",
    "save_figure",
    "surface_mesh",
]
