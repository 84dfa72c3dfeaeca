"""Pictures and the viewer of a phased plan (rolls and gait steps, issue 20 item 4).

A :class:`~dexkin.planning.phases.PhasedPlan` (``dexkin plan --modes rolling,gaiting``) holds
the samples of every phase; a lifted finger's contacts have no η (NaN rows) until it is placed.
:func:`phased_drawing` turns the plan into the arrays the renderers and the viewer draw, every
sample in time order:

* a :class:`~dexkin.trajectory.Trajectory` of the plan's own object poses and joint angles, the
  links posed by the grasp's forward kinematics (:meth:`Grasp.kinematics
  <dexkin.grasp.Grasp.kinematics>`, batched over the samples, each contact in the charts the
  plan records, as ``simulate`` switched them).  A contact while inactive keeps
  the finger-surface coordinates it last had (before that: the first it has), so its point
  rides on the lifted fingertip; its frame is not drawn.  ``closure_residual`` is the largest
  closure residual (5) of the *active* contacts at each sample; ``theta_dot`` is the
  difference quotient of θ within each phase (``np.gradient``);
* the phase of each sample as a label (``"roll"``, ``"lift middle"``, ``"move middle"``, …);
* the active-contact mask ``(N, m)``.

:func:`render_phased_plan` draws it with MuJoCo (:mod:`dexkin.viz.render3d`: the caption of
each frame is its time and phase; inactive contacts' frames and cones are not drawn);
:func:`view_phased_plan` serves it with the trajectory viewer's time slider over the whole
plan, the panel showing the sample's phase and the inactive contact frames hidden.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import zipfile
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin.exceptions import ArgumentError
from dexkin.grasp import Grasp, GraspState
from dexkin.planning.phases import PhasedPlan
from dexkin.trajectory import Trajectory
from dexkin.viz._trajectory import resolve_grasp

__all__ = ["PhasedDrawing", "is_phased_plan_file", "phase_label", "phased_drawing",
           "render_phased_plan", "view_phased_plan"]

F = NDArray[np.float64]


def is_phased_plan_file(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is an ``.npz`` holding a phased plan's phase arrays (not checked further).

    A plain trajectory or plan file is not; :meth:`PhasedPlan.load
    <dexkin.planning.phases.PhasedPlan.load>` checks a phased one.
    """
    p = Path(path)
    if p.suffix.lower() != ".npz" or not p.is_file():
        return False
    try:
        with zipfile.ZipFile(p) as z:
            names = set(z.namelist())
    except (zipfile.BadZipFile, OSError):
        return False
    return {"phase_kind.npy", "sample_phase.npy"} <= names


def phase_label(kind: str, finger: str | None) -> str:
    """``"roll"``, ``"lift middle"``: a phase's kind and its finger."""
    return kind if finger is None else f"{kind} {finger}"


class PhasedDrawing(NamedTuple):
    """What is drawn of a phased plan (module docstring), N samples, m contacts.

    Attributes:
        trajectory: the samples as a :class:`~dexkin.trajectory.Trajectory`.
        labels: ``(N,)`` the phase of each sample (:func:`phase_label`).
        phase: ``(N,)`` the index of each sample's phase.
        active: ``(N, m)`` which contacts are active.
    """

    trajectory: Trajectory
    labels: tuple[str, ...]
    phase: NDArray[np.int64]
    active: NDArray[np.bool_]


def _carried(eta: F, chart: NDArray[np.int64], active: NDArray[np.bool_]
             ) -> tuple[F, NDArray[np.int64]]:
    """η and charts, each inactive row the contact's last active one (before any: its first)."""
    out, charts = eta.copy(), chart.copy()
    N = eta.shape[0]
    for k in range(eta.shape[1]):
        on = np.flatnonzero(active[:, k])
        if on.size == 0:
            raise ArgumentError(f"contact {k} of the plan is never active; nothing to draw it "
                                "from")
        last = np.maximum.accumulate(np.where(active[:, k], np.arange(N), -1))
        src = np.where(last >= 0, last, on[0])
        out[:, k] = eta[src, k]
        charts[:, k] = chart[src, k]
    return out, charts


def _chart_groups(chart: NDArray[np.int64]) -> dict[tuple[int, ...], NDArray[np.int64]]:
    """The samples of each distinct chart assignment ``(m, 2)`` (flattened as the key)."""
    flat = chart.reshape(chart.shape[0], -1)
    keys, inverse = np.unique(flat, axis=0, return_inverse=True)
    return {tuple(int(x) for x in key): np.flatnonzero(inverse.reshape(-1) == j)
            for j, key in enumerate(keys)}


def _charted(grasp: Grasp, key: tuple[int, ...]) -> Grasp:
    """The grasp with each contact's object and finger charts those of ``key`` (simulate's)."""
    from dexkin.trajectory.simulate import chart_atlas

    g = grasp
    for k in range(grasp.m):
        co, cf = key[2 * k], key[2 * k + 1]
        if co == 0 and cf == 0:
            continue
        pair = grasp.pair(k)
        charts: dict[str, Any] = {}
        for name, c, surf in (("object_chart", co, pair.object_surface),
                              ("finger_chart", cf, pair.finger_surface)):
            if c:
                atlas = chart_atlas(surf)
                if not 0 <= c < len(atlas):
                    raise ArgumentError(f"contact {k} is in {name.split('_')[0]} chart {c}; "
                                        f"its surface has {len(atlas)}")
                charts[name] = atlas[c]
        g = g.with_charts(k, **charts)
    return g


def phased_drawing(plan: PhasedPlan, grasp: Grasp) -> PhasedDrawing:
    """The arrays drawn of a phased plan with its grasp (module docstring).

    Raises:
        ArgumentError: a grasp whose fingers or contacts are not the plan's, or that does not
            match its joint angles.
    """
    if not isinstance(plan, PhasedPlan):
        raise ArgumentError(f"expected a PhasedPlan; got {type(plan).__name__}")
    fingers = tuple(f.name for f in grasp.fingers)
    contacts = tuple(c.finger for c in grasp.contacts)
    if fingers != plan.finger_names or contacts != plan.contact_finger:
        raise ArgumentError(f"the grasp does not match the plan: the grasp's fingers "
                            f"{list(fingers)} and contact fingers {list(contacts)}, the plan's "
                            f"{list(plan.finger_names)} and {list(plan.contact_finger)}")
    S = plan.samples
    t = np.concatenate([s.t for s in S])
    theta = np.concatenate([s.theta for s in S])
    pose = np.concatenate([s.object_pose for s in S])
    active = np.concatenate([s.active for s in S])
    phase = np.concatenate([np.full(len(s), i, dtype=np.int64) for i, s in enumerate(S)])
    eta, chart = _carried(np.concatenate([s.eta for s in S]),
                          np.concatenate([s.chart for s in S]), active)
    dofs = [f.num_joints for f in grasp.fingers]
    if any(f.serial_chain is None for f in grasp.fingers) or sum(dofs) != theta.shape[1]:
        raise ArgumentError(f"the plan has {theta.shape[1]} joint angles; the grasp's chain "
                            f"fingers have {sum(dofs)} (free fingertips are not drawn here)")
    cols = np.cumsum([0] + dofs)
    configs = tuple(theta[:, cols[i]:cols[i + 1]] for i in range(len(dofs)))
    N, m = active.shape
    g_pl, g_pc, res = np.empty((N, m, 4, 4)), np.empty((N, m, 4, 4)), np.empty((N, m))
    for key, rows in _chart_groups(chart).items():  # η is in the charts the plan records
        gk = _charted(grasp, key)
        kin = gk.kinematics(GraspState(pose[rows], tuple(c[rows] for c in configs), eta[rows]))
        g_pl[rows], g_pc[rows], res[rows] = kin.g_palm_link, kin.g_palm_contact, \
            kin.closure_residual
    residual = np.where(active, res, 0.0).max(axis=1)
    theta_dot = np.concatenate([np.gradient(s.theta, s.t, axis=0) for s in S])
    tr = Trajectory(t, theta, pose, g_pl, g_pc[..., :3, 3], -g_pc[..., :3, 2], eta, chart,
                    residual, residual, theta_dot, finger_names=plan.finger_names,
                    metadata=dict(plan.metadata))
    labels = tuple(phase_label(plan.phases[int(i)].kind, plan.phases[int(i)].finger)
                   for i in phase)
    return PhasedDrawing(tr, labels, phase, active)


def render_phased_plan(plan: PhasedPlan, out: str | os.PathLike[str], *, grasp: Grasp,
                       goal_pose: ArrayLike | None = None, max_frames: int = 120,
                       sample: int = -1, **options: Any) -> Any:
    """Render a phased plan with MuJoCo: every sample in time order (at most ``max_frames``).

    Each animation frame's caption is its time and phase (``t = 0.240  lift middle``, in the
    result's ``captions``); inactive contacts' frames (and cones) are not drawn.

    Args:
        plan: the plan.
        out: see :func:`dexkin.viz.render3d.render_scene`.
        grasp: the grasp it was planned with.
        goal_pose: ``(4, 4)`` a goal g_po drawn as a ghost.
        max_frames: at most this many samples, evenly spaced, first and last included.
        sample: the sample a still shows (default the last).
        options: those of :func:`dexkin.viz.render3d.render_scene`.

    Returns:
        The :class:`~dexkin.viz.render3d.RenderResult`.
    """
    from dexkin.viz.animation import MAX_FRAMES, frame_indices
    from dexkin.viz.render3d import (
        STILLS,
        _finger_local,
        _local,
        frames_from_trajectory,
        render_scene,
    )
    from dexkin.viz.scene3d import build_scene

    d = phased_drawing(plan, grasp)
    tr = d.trajectory
    g = resolve_grasp(tr, grasp)
    assert g is not None
    if isinstance(max_frames, bool) or not isinstance(max_frames, int) or \
            not 1 <= max_frames <= MAX_FRAMES:
        raise ArgumentError(f"max_frames must be an integer from 1 to {MAX_FRAMES}; got "
                            f"{max_frames!r}")
    idx = frame_indices(len(tr), max_frames)
    if Path(out).suffix.lower() in STILLS:
        if isinstance(sample, bool) or not isinstance(sample, int) or \
                not -len(tr) <= sample < len(tr):
            raise ArgumentError(f"sample must be an index of the plan's {len(tr)} samples; "
                                f"got {sample!r}")
        idx = np.array([sample % len(tr)])
    frames = dataclasses.replace(frames_from_trajectory(tr, g, idx, False),
                                 active=d.active[idx], captions=tuple(d.labels[i] for i in idx))
    every = frames_from_trajectory(tr, g, np.arange(len(tr)), False)
    # the object's patches cover the active contacts only (a lifted fingertip is not on it)
    obj = _local(every.object_pose, every.contact_frames)[d.active.reshape(-1)]
    scene = build_scene(g, object_points=obj, finger_points=_finger_local(every),
                        goal_pose=goal_pose)
    return render_scene(scene, frames, out, **options)


@functools.cache
def _viewer_class() -> type:
    from dexkin.viz.viewer_trajectory import TrajectoryViewer

    class PhasedPlanViewer(TrajectoryViewer):
        """The trajectory viewer over a phased plan's samples, its panel naming the phase."""

        def __init__(self, server: Any, grasp: Grasp, traj: Trajectory, goal_pose: F | None,
                     fps: float, *, drawing: PhasedDrawing, plan: PhasedPlan) -> None:
            self.plan = plan
            self.drawing = drawing
            super().__init__(server, grasp, traj, goal_pose, fps)

        def set_sample(self, i: int) -> None:
            super().set_sample(i)
            with self._lock:
                act = self.drawing.active[self.sample]
                for k in range(self.grasp.m):
                    h = self.server.scene.get_handle_by_name(f"/contacts/c{k}")
                    if h is not None:
                        h.visible = bool(act[k])
                for k, h in self._cones:
                    h.visible = bool(self.cones.value) and bool(act[k])

        def _show_cones(self) -> None:
            act = self.drawing.active[self.sample]
            for k, h in self._cones:
                h.visible = bool(self.cones.value) and bool(act[k])

        def describe(self, i: int) -> str:
            """The panel at sample ``i``: t, the phase, the active contacts' closure residual."""
            d, tr = self.drawing, self.trajectory
            j = int(d.phase[i])
            p = self.plan.phases[j]
            off = [c.label for k, c in enumerate(self.grasp.contacts) if not d.active[i, k]]
            lines = [f"- sample **{i}** of {len(tr)}, t = **{float(tr.t[i]):.4g}**",
                     f"- phase {j + 1} of {len(self.plan.phases)}: **{d.labels[i]}** "
                     f"(t {p.t_start:.4g} .. {p.t_end:.4g})",
                     f"- closure residual (active contacts): "
                     f"{float(tr.closure_residual[i]):.3g}",
                     "- inactive contacts: " + (", ".join(off) if off else "none")]
            if self.goal_pose is not None:
                lines.append("- goal pose: the translucent ghost")
            return "\n".join(lines)

    return PhasedPlanViewer


def __getattr__(name: str) -> Any:
    """``PhasedPlanViewer``: the viewer class of :func:`view_phased_plan`, built when asked for."""
    if name == "PhasedPlanViewer":
        return _viewer_class()
    raise AttributeError(name)


def view_phased_plan(plan: PhasedPlan, grasp: Grasp, *, goal_pose: ArrayLike | None = None,
                     port: int = 8080, host: str = "127.0.0.1", fps: float = 20.0) -> Any:
    """Serve a phased plan: the time slider over every sample, the panel naming the phase.

    Arguments and errors as :func:`dexkin.viz.viewer_trajectory.view_trajectory`.
    """
    from dexkin.viz.viewer_trajectory import serve

    d = phased_drawing(plan, grasp)
    return serve(_viewer_class(), d.trajectory, grasp, goal_pose=goal_pose, port=port,
                 host=host, fps=fps, drawing=d, plan=plan)
