"""The viser viewer of a trajectory or plan: a time slider over its samples (issue 19, item 2).

:func:`view_trajectory` serves the scene of :mod:`dexkin.viz.viewer` (the same nodes, drawn by
:func:`~dexkin.viz.viewer.draw_scene` and posed by :func:`~dexkin.viz.viewer.pose_scene`) at
the samples of a :class:`~dexkin.trajectory.Trajectory`, and returns a
:class:`TrajectoryViewer`:

* a **time slider** (``sample``, 0 … N−1): at sample i the object node is posed by the
  recorded g_po (``object_pose[i]``), each fingertip surface by the recorded pose of the body
  carrying its contact (``tip_pose[i]``), the links by the recorded joint angles
  (``theta[i]``, :func:`dexkin.viz.scene3d.finger_configs`) and the contact frames C_f by
  :func:`dexkin.viz.geometry.contact_frames` — nothing is re-solved, the file's numbers are
  drawn;
* a **play** button that steps the slider through the samples (``fps`` a second) and a
  **pause** button;
* a panel with the sample's t, its closure residual (5) as recorded
  (``closure_residual[i]``) and the events up to t;
* friction cones (a toggle, :func:`dexkin.viz.viewer_overlays.add_cones`) at the sample's
  contact frames;
* for a plan, its goal pose as a ghost (``/goal``: the object's mesh, translucent,
  :data:`dexkin.viz.scene3d.GHOST_ALPHA`).

The grasp is given: a trajectory file records its scenario and the application layer rebuilds
it (:func:`dexkin.app.render.trajectory_grasp`; the goal with
:func:`dexkin.app.render.plan_goal_pose`), as ``dexkin view TRAJ.npz`` does.  Chart windows of
unbounded surfaces cover the contacts of every sample.
"""

from __future__ import annotations

import os
import threading
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin.exceptions import ArgumentError
from dexkin.grasp import Grasp
from dexkin.lie import se3
from dexkin.trajectory import Trajectory
from dexkin.viz._trajectory import as_trajectory, resolve_grasp
from dexkin.viz.geometry import contact_frames, scene_scale, transform
from dexkin.viz.scene import link_radius, surface_lengths
from dexkin.viz.scene3d import GHOST_ALPHA, finger_configs
from dexkin.viz.viewer import (
    _palm_geoms,
    _pose,
    _rgb255,
    _triangles,
    _viser,
    draw_scene,
    pose_scene,
)

if TYPE_CHECKING:  # pragma: no cover - typing only
    import viser

__all__ = ["DEFAULT_FPS", "TrajectoryViewer", "serve", "view_trajectory"]

F = NDArray[np.float64]

#: Samples a second of the play button.
DEFAULT_FPS = 20.0
#: The most events the panel lists (the last ones up to t).
MAX_EVENTS_SHOWN = 8


class TrajectoryViewer:
    """A running viewer of a trajectory (built by :func:`view_trajectory`).

    Attributes:
        server: the ``viser.ViserServer``.
        grasp: the grasp of the trajectory.
        trajectory: the trajectory shown.
        goal_pose: ``(4, 4)`` the ghosted goal g_po, or None.
        sample: the sample shown.
        slider: the time slider (its value: the sample index).
        play: the play button; ``pause``: the pause button.
        cones: the friction-cone toggle (cones at the recorded contact frames).
        panel: the GUI markdown with t, the closure residual and the events so far.
    """

    def __init__(self, server: viser.ViserServer, grasp: Grasp, traj: Trajectory,
                 goal_pose: F | None, fps: float) -> None:
        self.server = server
        self.grasp = grasp
        self.trajectory = traj
        self.goal_pose = goal_pose
        self._fps = fps
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._player: threading.Thread | None = None
        N = len(traj)
        self._C = contact_frames(traj, grasp)  # (N, m, 4, 4)
        self._configs = finger_configs(grasp, traj.theta)
        pts = np.concatenate([traj.object_pose[:, :3, 3], traj.tip_pose[:, :, :3, 3].reshape(
            -1, 3), traj.contact_point.reshape(-1, 3)])
        self._scale = scene_scale(pts, surface_lengths(grasp))
        self._link_radius = link_radius(grasp, self._scale)
        self._palm = _palm_geoms(grasp)
        obj_local = transform(se3.inverse(traj.object_pose)[:, None],
                              traj.contact_point).reshape(-1, 3)
        fin_local = [transform(se3.inverse(traj.tip_pose[:, k]), traj.contact_point[:, k])
                     for k in range(grasp.m)]
        self._bodies = draw_scene(server, grasp, obj_local, fin_local, self._scale, self._palm)
        if goal_pose is not None:
            self._draw_goal(goal_pose)
        from dexkin.viz.viewer_overlays import add_cones

        self._cones = add_cones(server, grasp, self._scale, False)
        gui = server.gui
        self.slider: Any = gui.add_slider("sample", min=0, max=max(N - 1, 1), step=1,
                                     initial_value=0, disabled=N == 1)
        self.play = gui.add_button("play")
        self.pause = gui.add_button("pause")
        self.panel = gui.add_markdown("")
        self.cones = gui.add_checkbox("friction cones", False, disabled=not self._cones)
        self.cones.on_update(lambda _event: self._show_cones())
        self.sample = 0
        self.set_sample(0)
        self.slider.on_update(lambda _event: self._on_slider())
        self.play.on_click(lambda _event: self.start_playing())
        self.pause.on_click(lambda _event: self.stop_playing())

    def _show_cones(self) -> None:
        for _, h in self._cones:
            h.visible = bool(self.cones.value)

    def _draw_goal(self, goal_pose: F) -> None:
        obj = [b for name, b in self._bodies if name == "/object"]
        if obj:
            V, Fi = _triangles(obj[0])
            self.server.scene.add_mesh_simple("/goal", V.astype(np.float32), Fi,
                                              color=_rgb255(obj[0].rgb), opacity=GHOST_ALPHA,
                                              side="double")
        else:  # no object surface: the goal frame
            self.server.scene.add_frame("/goal", axes_length=self._scale / 4,
                                        axes_radius=self._scale / 200)
        _pose(self.server, "/goal", goal_pose)

    # ------------------------------------------------------------------ time
    def _on_slider(self) -> None:
        i = round(float(self.slider.value))
        if 0 <= i < len(self.trajectory) and i != self.sample:
            self.set_sample(i)

    def set_sample(self, i: int) -> None:
        """Show sample ``i`` (what moving the time slider to i does; negative: from the end).

        Raises:
            ArgumentError: ``i`` is not an index of the samples.
        """
        N = len(self.trajectory)
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not -N <= i < N:
            raise ArgumentError(f"sample must be an index of the trajectory's {N} samples; "
                                f"got {i!r}")
        with self._lock:
            i = int(i) % N
            tr = self.trajectory
            pose_scene(self.server, self.grasp, self._bodies, self._palm, self._scale,
                       self._link_radius, tr.object_pose[i], tr.tip_pose[i], self._C[i],
                       [None if c is None else c[i:i + 1] for c in self._configs])
            for k, _ in self._cones:
                _pose(self.server, f"/cones/c{k}", self._C[i, k])
            self.sample = i
            self.panel.content = self.describe(i)
            if round(float(self.slider.value)) != i:
                self.slider.value = i

    def describe(self, i: int) -> str:
        """The panel's text at sample ``i``: t, the recorded closure residual, events up to t."""
        tr = self.trajectory
        t = float(tr.t[i])
        lines = [f"- sample **{i}** of {len(tr)}, t = **{t:.4g}**",
                 f"- closure residual: {float(tr.closure_residual[i]):.3g}"]
        past = [e for e in tr.events if e.time <= t]
        lines.append(f"- events so far: {len(past)}" + (" (the last "
                     f"{MAX_EVENTS_SHOWN})" if len(past) > MAX_EVENTS_SHOWN else ""))
        lines += [f"  - t = {e.time:.4g}: {e.kind}" + (" (stopped)" if e.stopped else "")
                  + (f": {e.detail}" if e.detail else "") for e in past[-MAX_EVENTS_SHOWN:]]
        if self.goal_pose is not None:
            lines.append("- goal pose: the translucent ghost")
        return "\n".join(lines)

    def start_playing(self) -> None:
        """Step the slider from the current sample to the last, ``fps`` samples a second."""
        with self._lock:
            if self._player is not None and self._player.is_alive():
                return
            self._stop.clear()
            if self.sample == len(self.trajectory) - 1:
                self.set_sample(0)
            self._player = threading.Thread(target=self._play, daemon=True,
                                            name="dexkin-viewer-play")
            self._player.start()

    def _play(self) -> None:
        while not self._stop.wait(1.0 / self._fps):
            with self._lock:
                if self.sample >= len(self.trajectory) - 1:
                    return
                self.set_sample(self.sample + 1)

    def stop_playing(self) -> None:
        """Stop the play button's stepping (waits for it)."""
        self._stop.set()
        player = self._player
        if player is not None and player is not threading.current_thread():
            player.join()

    def close(self) -> None:
        """Stop playing and the server."""
        self.stop_playing()
        self.server.stop()

    def __enter__(self) -> TrajectoryViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return (f"<TrajectoryViewer on http://{self.server.get_host()}:"
                f"{self.server.get_port()}: {len(self.trajectory)} samples, sample "
                f"{self.sample}>")


def view_trajectory(traj: Trajectory | str | os.PathLike[str], grasp: Grasp | None, *,
                    goal_pose: ArrayLike | None = None, port: int = 8080,
                    host: str = "127.0.0.1", fps: float = DEFAULT_FPS) -> TrajectoryViewer:
    """Serve a trajectory or plan with a time slider (module docstring).

    Args:
        traj: the trajectory, or a trajectory / plan file (``.npz`` / ``.json``).
        grasp: the grasp that made it (a file's: :func:`dexkin.app.render.trajectory_grasp`).
        goal_pose: ``(4, 4)`` a plan's goal g_po, ghosted (a file's:
            :func:`dexkin.app.render.plan_goal_pose`).
        port: the TCP port.
        host: the interface.
        fps: samples a second of the play button.

    Raises:
        VizDependencyError: viser is not installed.
        NotFoundError: the file is missing.
        ArgumentError: not a trajectory file, no samples, no grasp or one that does not match
            the trajectory, a goal pose that is not a finite ``(4, 4)`` pose, fps not > 0.
    """
    tr = as_trajectory(traj)
    g = resolve_grasp(tr, grasp)
    if g is None:
        raise ArgumentError("view_trajectory needs the grasp of the trajectory "
                            "(dexkin.app.render.trajectory_grasp rebuilds it from the scenario "
                            "a file records)")
    return serve(TrajectoryViewer, tr, g, goal_pose=goal_pose, port=port, host=host, fps=fps)


def serve(cls: type[TrajectoryViewer], traj: Trajectory, grasp: Grasp, *,
          goal_pose: ArrayLike | None, port: int, host: str, fps: float,
          **extra: Any) -> Any:
    """A viewer of class ``cls`` (:class:`TrajectoryViewer` or a subclass) on a new server.

    The checks of :func:`view_trajectory` on the grasp, the goal pose and fps; ``extra`` goes
    to ``cls``.
    """
    g = resolve_grasp(traj, grasp)
    assert g is not None
    goal = None
    if goal_pose is not None:
        goal = np.asarray(goal_pose, dtype=np.float64)
        if goal.shape != (4, 4) or not np.all(np.isfinite(goal)):
            raise ArgumentError(f"goal_pose must be a finite (4, 4) pose; got shape "
                                f"{goal.shape}")
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not 0 < fps < 1e4:
        raise ArgumentError(f"fps must be a number of samples a second in (0, 1e4); got "
                            f"{fps!r}")
    server = _viser().ViserServer(host=host, port=int(port), verbose=False)
    try:
        return cls(server, g, traj, goal, float(fps), **extra)
    except BaseException:
        server.stop()
        raise
