"""Figures of a trajectory: contact traces on the surfaces, and time plots.

* :func:`plot_traces`: where each contact went on the object's surface (object coordinates,
  ``g_po⁻¹ p``) and on each finger surface (link coordinates, ``g_pl⁻¹ p``), drawn on meshes of
  the surfaces.  Under pure rolling the two traces of a contact have equal length.
* :func:`plot_time_series`: θ(t), object position and rotation vector, η(t) per contact, the
  closure residual (log scale) and, when given, grasp quality.  Events are vertical lines.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin.exceptions import ShapeError
from dexkin.grasp import Grasp, SurfaceContact
from dexkin.lie import so3
from dexkin.trajectory import Trajectory
from dexkin.viz._backend import new_figure
from dexkin.viz._trajectory import as_trajectory, body_traces, resolve_grasp
from dexkin.viz.scene import (
    CONTACT_RGB,
    Body,
    Snapshot,
    draw_bodies,
    draw_frames,
    draw_traces,
    eye_direction,
    make_bodies,
    scene_scale,
    set_cube_limits,
    style_axes,
    view_towards,
)

if TYPE_CHECKING:  # pragma: no cover - typing only
    from matplotlib.figure import Figure

__all__ = ["RESIDUAL_FLOOR", "plot_time_series", "plot_traces"]

F = NDArray[np.float64]

#: Closure residuals below this (exact zeros included) are drawn at it on the log axis.
RESIDUAL_FLOOR = 1e-17

_ETA_LABELS = ("u_o", "v_o", "u_f", "v_f", "ψ")


# ---------------------------------------------------------------------------- traces
def plot_traces(grasp: Grasp | None, traj: Trajectory | str | os.PathLike[str], *,
                dpi: float = 100.0, surface_alpha: float = 0.55) -> Figure:
    """The contact traces on the object's surface and on each finger surface.

    One 3-D panel shows the object surface in the object frame with every contact's trace
    ``g_po⁻¹(t) p(t)``; one panel per surface contact shows the finger surface in its link
    frame with the trace ``g_pl⁻¹(t) p(t)``.  Each panel looks along the mean normal of its
    traces; parts of a trace on the far side of a surface are faint.  Start: hollow circle,
    end: filled circle.

    Args:
        grasp: the grasp (None: the traces are drawn without surfaces;
            :func:`dexkin.app.render.plot_traces` passes the grasp rebuilt from
            ``traj.metadata["scenario_yaml"]``).
        traj: the trajectory (or a trajectory file).
        dpi: dots per inch.
        surface_alpha: opacity of the surfaces.

    Returns:
        A :class:`matplotlib.figure.Figure`.

    Raises:
        VizDependencyError: when matplotlib is not installed.
        DexkinError: when the grasp does not match the trajectory.
    """
    tr = as_trajectory(traj)
    g = resolve_grasp(tr, grasp)
    k = tr.contact_point.shape[1]
    traces = body_traces(tr)
    finger_panels = [i for i in range(k) if g is None or g.contacts[i].has_surface]
    n = 1 + len(finger_panels)
    ncols = min(n, 3)
    nrows = math.ceil(n / ncols)
    fig = new_figure((4.3 * ncols, 3.9 * nrows + 0.6), dpi)
    scale = scene_scale(tr.contact_point, [2 * s for s in _lengths(g)])
    bodies: list[Body] = []
    if g is not None:
        bodies = [dataclasses.replace(b, alpha=min(b.alpha, surface_alpha)) for b in make_bodies(
            g, traces.object_points.reshape(-1, 3),
            [traces.finger_points[:, i] for i in range(k)], scale)]
    eye4 = np.broadcast_to(np.eye(4), (k, 4, 4))
    ident = Snapshot(np.eye(4), np.array(eye4), np.array(eye4), ())
    names = _contact_names(tr, g)

    ax = fig.add_subplot(nrows, ncols, 1, projection="3d")
    own = [b for b in bodies if b.contact is None]
    _trace_panel(ax, own, ident,
                 [(traces.object_points[:, i], traces.object_normals[:, i], i) for i in range(k)],
                 frame_scale=0.0 if own else 0.15 * scale)
    ax.set_title("object surface, object frame O" if own else "object frame O (no surface)",
                 fontsize=9)
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=CONTACT_RGB[i % len(CONTACT_RGB)], linewidth=2,
                      label=f"{names[i]}: length {_length(traces.object_points[:, i]):.3g} on "
                            f"the object, {_length(traces.finger_points[:, i]):.3g} on the "
                            "finger") for i in range(k)]
    handles += [Line2D([], [], color="#444444", marker="o", markerfacecolor="white",
                       linestyle="none", label="start"),
                Line2D([], [], color="#444444", marker="o", linestyle="none", label="end")]
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 4), fontsize=8,
               frameon=False)
    for j, i in enumerate(finger_panels, start=2):
        ax = fig.add_subplot(nrows, ncols, j, projection="3d")
        own = [b for b in bodies if b.contact is not None and _same_body(g, b.contact, i)]
        fin = traces.finger_points[:, i]
        _trace_panel(ax, own, ident, [(fin, traces.finger_normals[:, i], i)],
                     frame_scale=0.0 if own else 0.3 * _extent(fin))
        ax.set_title(f"{names[i]}: finger surface, link frame" if own else
                     f"{names[i]}: link frame (no surface)", fontsize=9)
    fig.suptitle("contact traces" + (f" ({tr.metadata['mode']} mode)" if "mode" in tr.metadata
                                     else ""), fontsize=11)
    return fig


def _lengths(g: Grasp | None) -> list[float]:
    if g is None:
        return []
    surfaces = [c.surface for c in g.contacts if isinstance(c, SurfaceContact)]
    return [s.length_scale for s in [g.object_surface, *surfaces] if s is not None]


def _same_body(g: Grasp | None, a: int, b: int) -> bool:
    """Whether contacts a and b are on the same finger surface (drawn once)."""
    if g is None:
        return a == b
    ca, cb = g.contacts[a], g.contacts[b]
    if a == b:
        return True
    if not (isinstance(ca, SurfaceContact) and isinstance(cb, SurfaceContact)):
        return False  # (the bodies drawn are surface contacts' only)
    return (ca.finger == cb.finger and ca.link == cb.link and ca.surface is cb.surface
            and np.array_equal(ca.surface_pose, cb.surface_pose))


def _contact_names(tr: Trajectory, g: Grasp | None) -> list[str]:
    """"contact i (name)" for each contact."""
    out = []
    for i in range(tr.contact_point.shape[1]):
        label = g.contacts[i].label if g is not None else (
            tr.contact_names[i] if i < len(tr.contact_names) else "")
        label = label.removeprefix("contact on ")
        out.append(f"contact {i}" + (f" ({label})" if label else ""))
    return out


def _length(p: F) -> float:
    """Length of a polyline ``(p, 3)``."""
    return float(np.linalg.norm(np.diff(p, axis=0), axis=-1).sum())


def _extent(p: F) -> float:
    P = np.asarray(p).reshape(-1, 3)
    d = float(np.linalg.norm(P.max(axis=0) - P.min(axis=0))) if len(P) else 0.0
    return d if d > 0 else 1.0


def _trace_panel(ax: Any, bodies: list[Body], ident: Snapshot,
                 traces: list[tuple[F, F, int]], *, frame_scale: float = 0.0) -> None:
    normals = np.concatenate([n for _, n, _ in traces]) if traces else np.zeros((0, 3))
    elev, azim = view_towards(normals)
    ax.view_init(elev=elev, azim=azim)
    style_axes(ax)
    pts = [draw_bodies(ax, bodies, ident)]
    eye = eye_direction(ax)
    draw_traces(ax, [(p, n, CONTACT_RGB[i % len(CONTACT_RGB)], "-") for p, n, i in traces], eye)
    for p, _, i in traces:
        c = CONTACT_RGB[i % len(CONTACT_RGB)]
        ax.plot(p[:1, 0], p[:1, 1], p[:1, 2], marker="o", markersize=6, color=c,
                markerfacecolor="white", linestyle="none")
        ax.plot(p[-1:, 0], p[-1:, 1], p[-1:, 2], marker="o", markersize=6, color=c,
                linestyle="none")
        pts.append(p)
    if frame_scale > 0:
        draw_frames(ax, np.eye(4), frame_scale)
        pts.append(np.zeros((1, 3)))
    set_cube_limits(ax, np.concatenate([np.asarray(x).reshape(-1, 3) for x in pts]))
    from matplotlib.ticker import MaxNLocator

    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(4))


# ---------------------------------------------------------------------------- time series
def _quality_series(quality: ArrayLike | Mapping[str, ArrayLike] | None,
                    N: int) -> dict[str, F]:
    if quality is None:
        return {}
    items = quality.items() if isinstance(quality, Mapping) else [("quality", quality)]
    out = {}
    for name, q in items:
        a = np.asarray(q, dtype=np.float64)
        if a.shape != (N,):
            raise ShapeError(f"quality {name!r} must have one value per sample, shape ({N},); "
                             f"got shape {a.shape}")
        out[str(name)] = a
    return out


def plot_time_series(traj: Trajectory | str | os.PathLike[str],
                     quality: ArrayLike | Mapping[str, ArrayLike] | None = None, *,
                     dpi: float = 100.0) -> Figure:
    """Time plots of a trajectory.

    Panels: joint angles θ(t) of the chain fingers (omitted when there are none), object
    position, object rotation vector ``log(R_po)`` (‖·‖ ≤ π, so it can jump where the angle
    passes π), η(t) of each contact, the closure residual after and before each step's correction
    (log scale; the tolerance dotted) and, if given, grasp quality.  Events are vertical lines
    (red: stopped the simulation; grey: chart switches and other recorded events).

    Args:
        traj: the trajectory (or a trajectory file).
        quality: ``(N,)`` quality values, or a mapping name → ``(N,)`` for several measures.
        dpi: dots per inch.

    Returns:
        A :class:`matplotlib.figure.Figure`.

    Raises:
        VizDependencyError: when matplotlib is not installed.
        ShapeError: when a quality array does not have one value per sample.
    """
    tr = as_trajectory(traj)
    N = len(tr)
    q = _quality_series(quality, N)
    t = tr.t
    k = tr.eta.shape[1]
    panels: list[tuple[str, Any]] = []
    if tr.theta.shape[1]:
        panels.append(("joint angles θ", lambda ax: _lines(
            ax, t, tr.theta, [f"θ{j + 1}" for j in range(tr.theta.shape[1])], "rad")))
    panels.append(("object position", lambda ax: _lines(
        ax, t, tr.object_pose[:, :3, 3], ["x", "y", "z"], "length")))
    panels.append(("object rotation vector log R_po", lambda ax: _lines(
        ax, t, so3.log(tr.object_pose[:, :3, :3]), ["ω_x", "ω_y", "ω_z"], "rad")))
    names = _contact_names(tr, None)
    for i in range(k):
        panels.append((f"η, {names[i]}", lambda ax, i=i: _lines(
            ax, t, tr.eta[:, i], list(_ETA_LABELS), "chart units")))
    panels.append(("closure residual", lambda ax: _residual(ax, tr)))
    for name, values in q.items():
        panels.append((name, lambda ax, v=values, n=name: _lines(ax, t, v[:, None], [n], "")))
    ncols = 2 if len(panels) > 2 else 1
    nrows = math.ceil(len(panels) / ncols)
    fig = new_figure((5.6 * ncols, 2.1 * nrows + 0.7), dpi, layout="constrained")
    axes = fig.subplots(nrows, ncols, sharex=True, squeeze=False)
    flat = axes.ravel()
    for ax, (title, draw) in zip(flat, panels, strict=False):
        draw(ax)
        ax.set_title(title, fontsize=9)
        _events(ax, tr)
        ax.tick_params(labelsize=7)
        ax.grid(True, linewidth=0.4, alpha=0.5)
    for ax in flat[len(panels):]:
        ax.set_visible(False)
    for c in range(ncols):
        last = [i for i in range(nrows) if i * ncols + c < len(panels)]
        if last:
            axes[last[-1], c].set_xlabel("t", fontsize=8)
            axes[last[-1], c].xaxis.set_tick_params(labelbottom=True)
    mode = tr.metadata.get("mode")
    head = f"trajectory: {N} samples, t ∈ [{t[0]:.3g}, {t[-1]:.3g}]"
    if mode:
        head += f", {mode} mode"
    if not tr.theta.shape[1]:
        head += " (no chain joints)"
    fig.suptitle(head, fontsize=10)
    return fig


def _lines(ax: Any, t: F, Y: F, labels: list[str], unit: str) -> None:
    for j in range(Y.shape[1]):
        ax.plot(t, Y[:, j], linewidth=1.3, label=labels[j])
    ax.legend(fontsize=6, loc="best", ncol=min(5, Y.shape[1]), framealpha=0.7)
    if unit:
        ax.set_ylabel(unit, fontsize=7)


def _residual(ax: Any, tr: Trajectory) -> None:
    after = np.maximum(tr.closure_residual, RESIDUAL_FLOOR)
    before = np.maximum(tr.residual_before_correction, RESIDUAL_FLOOR)
    ax.semilogy(tr.t, before, linewidth=1.0, linestyle="--", color="#999999",
                label="before correction")
    ax.semilogy(tr.t, after, linewidth=1.4, color="#1f77b4", label="after correction")
    tol = tr.metadata.get("closure_tol")
    if isinstance(tol, (int, float)) and tol > 0:
        ax.axhline(float(tol), color="#d62728", linestyle=":", linewidth=1.0, label="tolerance")
    ax.legend(fontsize=6, loc="best", framealpha=0.7)
    ax.set_ylabel("‖log(g_lo(η)⁻¹ g_lo)‖", fontsize=7)


def _events(ax: Any, tr: Trajectory) -> None:
    for e in tr.events:
        ax.axvline(e.time, color="#d62728" if e.stopped else "#aaaaaa",
                   linestyle="-" if e.stopped else ":", linewidth=1.0)
