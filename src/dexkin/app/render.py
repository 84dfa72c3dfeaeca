"""Pictures of a trajectory file: the grasp rebuilt from the scenario it records, then drawn.

:mod:`dexkin.viz` draws a trajectory with the grasp it is given (or, without one, what the
arrays hold).  A trajectory written by ``dexkin simulate`` records its scenario
(``metadata["scenario_yaml"]``, and ``metadata["scenario_path"]`` for relative file names such
as URDFs); :func:`trajectory_grasp` rebuilds the grasp from it, through the same validated
parser and bounds as a scenario file (:func:`dexkin.io.scenario_from_metadata`: no code runs,
docs/security.md).  :func:`render_trajectory` and :func:`plot_traces` are those of
:mod:`dexkin.viz` with that grasp when none is given; ``dexkin render`` calls the former.

A phased plan file (``dexkin plan --modes rolling,gaiting``,
:class:`~dexkin.planning.phases.PhasedPlan`) is recognised by its phase arrays
(:func:`dexkin.viz.phased.is_phased_plan_file`) and drawn by
:func:`dexkin.viz.phased.render_phased_plan` (MuJoCo; each frame captioned with its phase),
its grasp from the scenario it records (:func:`phased_plan_grasp`) or the one given
(``--scenario``).
"""

from __future__ import annotations

import importlib.util
import json
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from dexkin import viz
from dexkin.app.scenario import build_scenario
from dexkin.exceptions import ArgumentError
from dexkin.grasp import Grasp
from dexkin.io.scenario_file import scenario_from_metadata
from dexkin.trajectory import Trajectory
from dexkin.viz._trajectory import as_trajectory

__all__ = ["RENDERERS", "SCENARIO_KEY", "default_renderer", "phased_plan_grasp", "plan_goal_pose",
           "plot_traces", "render_file", "render_trajectory", "scenario_grasp",
           "trajectory_grasp"]

#: ``dexkin render --renderer`` choices.
RENDERERS = ("mujoco", "matplotlib")
#: The note printed when MuJoCo is missing and the matplotlib renderer is used instead.
FALLBACK_NOTE = ("note: MuJoCo is not installed; drawing with matplotlib (pip install "
                 "'dexkin[mujoco]' for the depth-correct 3-D renderer)")
#: dpi of the matplotlib renderer (its frames are figsize × dpi pixels).
MATPLOTLIB_DPI = 80

#: Key of ``Trajectory.metadata`` holding the scenario's YAML text (written by the CLI).
SCENARIO_KEY = "scenario_yaml"


def trajectory_grasp(traj: Trajectory, grasp: Grasp | None = None) -> Grasp | None:
    """The grasp to draw a trajectory with.

    The given one, else the one rebuilt from ``traj.metadata["scenario_yaml"]`` (with
    :func:`dexkin.io.scenario_from_metadata` and :func:`dexkin.app.build_scenario`; relative
    file paths in it, e.g. URDFs, are resolved against the folder of
    ``traj.metadata["scenario_path"]`` when it is recorded), else None.  :mod:`dexkin.viz`
    checks that it matches the trajectory.

    Raises:
        ArgumentError: the recorded scenario is not text.
        ScenarioError: the recorded scenario does not parse or build.
    """
    if grasp is not None:
        return grasp
    text = traj.metadata.get(SCENARIO_KEY)
    if text is None:
        return None
    if not isinstance(text, str):
        raise ArgumentError(f"trajectory metadata {SCENARIO_KEY!r} must be the scenario's "
                            f"YAML text; got {type(text).__name__}")
    scn = scenario_from_metadata(traj.metadata, source=f"trajectory metadata {SCENARIO_KEY!r}")
    assert scn is not None  # the text is there
    return build_scenario(scn).grasp


def scenario_grasp(scenario: str | os.PathLike[str]) -> Grasp:
    """The grasp of a scenario file (``--scenario FILE``)."""
    from dexkin.io import load_scenario

    return build_scenario(load_scenario(Path(scenario))).grasp


def phased_plan_grasp(plan: Any, path: str | os.PathLike[str],
                      scenario: str | os.PathLike[str] | None = None) -> Grasp:
    """The grasp to draw a phased plan (read from ``path``) with.

    The scenario file given, else the scenario the plan's metadata records (its
    ``scenario_yaml`` text, else its ``scenario_path`` file, as :func:`trajectory_grasp`).

    Raises:
        ArgumentError: the plan records no scenario and none is given (pass ``--scenario``).
        ScenarioError: the scenario does not parse or build.
    """
    if scenario is not None:
        return scenario_grasp(scenario)
    scn = scenario_from_metadata(plan.metadata, source=f"{path}: the plan's metadata")
    if scn is None:
        raise ArgumentError(f"{path} records no scenario (metadata {SCENARIO_KEY!r} or "
                            "'scenario_path'); pass the scenario it was planned in with "
                            "--scenario FILE")
    return build_scenario(scn).grasp


def render_trajectory(traj: Trajectory | str | os.PathLike[str], out: str | os.PathLike[str], *,
                      grasp: Grasp | None = None, **options: Any) -> Path:
    """:func:`dexkin.viz.render_trajectory` with the grasp rebuilt when none is given.

    Args:
        traj: the trajectory, or a trajectory file (``.npz`` / ``.json``).
        out: the picture to write (``.gif``, ``.mp4`` or ``.png``).
        grasp: the grasp that made the trajectory; None: :func:`trajectory_grasp`.
        options: the other options of :func:`dexkin.viz.render_trajectory` (``fps``,
            ``max_frames``, ``overwrite``, ``dpi``, …).

    Returns:
        The path written.

    Raises:
        The errors of :func:`dexkin.viz.render_trajectory` and of :func:`trajectory_grasp`.
    """
    tr = as_trajectory(traj)
    return viz.render_trajectory(tr, out, grasp=trajectory_grasp(tr, grasp), **options)


def plot_traces(grasp: Grasp | None, traj: Trajectory | str | os.PathLike[str],
                **options: Any) -> Any:
    """:func:`dexkin.viz.plot_traces` with the grasp rebuilt when none is given.

    Returns:
        A :class:`matplotlib.figure.Figure`.
    """
    tr = as_trajectory(traj)
    return viz.plot_traces(trajectory_grasp(tr, grasp), tr, **options)


def default_renderer() -> str:
    """``"mujoco"`` when MuJoCo is importable, else ``"matplotlib"``."""
    return "mujoco" if importlib.util.find_spec("mujoco") is not None else "matplotlib"


def plan_goal_pose(traj: Trajectory) -> Any:
    """The goal g_po ``(4, 4)`` of a plan file (``metadata["plan"]``), or None.

    Raises:
        ArgumentError: the recorded plan is not JSON, or its goal pose is not a (4, 4) array.
    """
    text = traj.metadata.get("plan")
    if text is None:
        return None
    try:
        goal = json.loads(str(text)).get("goal") or {}
    except (ValueError, AttributeError):
        raise ArgumentError("trajectory metadata 'plan' is not a plan's JSON description") \
            from None
    pose = goal.get("object_pose") if isinstance(goal, dict) else None
    if pose is None:
        return None
    g = np.asarray(pose, dtype=np.float64)
    if g.shape != (4, 4) or not np.all(np.isfinite(g)):
        raise ArgumentError(f"the plan's goal object_pose must be a finite (4, 4) pose; got "
                            f"shape {g.shape}")
    return g


def render_file(trajectory: str | os.PathLike[str], out: str | os.PathLike[str], *,
                renderer: str | None = None, width: int | None = None,
                height: int | None = None, fps: float = 20, max_frames: int = 120,
                overwrite: bool = False, cones: bool = False,
                progress: bool | Callable[[float], None] = False,
                note: Callable[[str], None] | None = None,
                scenario: str | os.PathLike[str] | None = None) -> dict[str, Any]:
    """Render a trajectory or plan file (``dexkin render``); what was written, JSON-able.

    Args:
        trajectory: a trajectory or plan file (``.npz`` / ``.json``) recording its scenario.
        out: the picture: ``.png``, ``.gif``, ``.mp4`` (both renderers), ``.svg``, ``.pdf``
            (MuJoCo's).
        renderer: ``"mujoco"`` (:func:`dexkin.viz.render3d.render_trajectory_3d`),
            ``"matplotlib"`` (:func:`dexkin.viz.render_trajectory`), or None:
            :func:`default_renderer`, calling ``note`` with :data:`FALLBACK_NOTE` when that is
            matplotlib.
        width: pixels (default 1280 for MuJoCo; matplotlib: 512).
        height: pixels (default 960; matplotlib: 384).
        fps: frames per second of an animation.
        max_frames: the most samples drawn.
        overwrite: replace ``out``.
        cones: friction cones (MuJoCo renderer).
        progress: a progress bar on stderr (True) or a callback with the fraction done.
        note: receives one-line notes.
        scenario: the scenario file to take the grasp from (None: the one the file records).

    Returns:
        ``{"path", "renderer", "frames", "width", "height", "seconds"}``, and the MuJoCo
        renderer's ``"camera"`` ``{"elevation", "azimuth"}`` (the view chosen so that every
        fingertip shows, :func:`dexkin.viz._view.choose_view`); for a phased plan also
        ``"phases"``, the plan's phases (``"roll"``, ``"lift middle"``, …).
    """
    if renderer is None:
        renderer = default_renderer()
        if renderer == "matplotlib" and note is not None:
            note(FALLBACK_NOTE)
    if renderer not in RENDERERS:
        raise ArgumentError(f"renderer must be one of {', '.join(RENDERERS)}; got {renderer!r}")
    t0 = time.perf_counter()
    from dexkin.viz.phased import is_phased_plan_file

    if is_phased_plan_file(trajectory):
        return _render_phased(trajectory, out, renderer, t0, scenario=scenario,
                              width=1280 if width is None else width,
                              height=960 if height is None else height, fps=fps,
                              max_frames=max_frames, overwrite=overwrite, cones=cones,
                              progress=progress)
    tr = as_trajectory(trajectory)
    given = None if scenario is None else scenario_grasp(scenario)
    if renderer == "mujoco":
        # headless by default (as the renderer does), before an MJCF hand's grasp imports MuJoCo
        os.environ.setdefault("MUJOCO_GL", "egl")
        from dexkin.viz.render3d import render_trajectory_3d

        grasp = trajectory_grasp(tr, given)
        if grasp is None:
            raise ArgumentError(f"{trajectory} records no scenario (metadata "
                                f"{SCENARIO_KEY!r}); the MuJoCo renderer needs the surfaces "
                                "(pass --renderer matplotlib to draw the arrays)")
        res = render_trajectory_3d(tr, out, grasp=grasp, goal_pose=plan_goal_pose(tr),
                                   max_frames=max_frames, fps=fps, overwrite=overwrite,
                                   width=1280 if width is None else width,
                                   height=960 if height is None else height, cones=cones,
                                   progress=progress)
        d = res.as_dict()
        d["seconds"] = round(time.perf_counter() - t0, 3)
        return d
    w = 512 if width is None else width
    h = 384 if height is None else height
    for name, v in (("width", w), ("height", h)):
        if isinstance(v, bool) or not isinstance(v, int) or not 16 <= v <= 8192:
            raise ArgumentError(f"{name} must be an integer number of pixels from 16 to 8192; "
                                f"got {v!r}")
    fraction = _percent if progress is True else (None if progress is False else progress)
    path = render_trajectory(tr, out, grasp=given, fps=fps, max_frames=max_frames,
                             overwrite=overwrite,
                             dpi=MATPLOTLIB_DPI, figsize=(w / MATPLOTLIB_DPI,
                                                          h / MATPLOTLIB_DPI),
                             progress=fraction)
    from dexkin.viz.animation import frame_indices

    n = 1 if path.suffix.lower() == ".png" else len(frame_indices(len(tr), max_frames))
    return {"path": str(path), "frames": n, "width": w, "height": h,
            "seconds": round(time.perf_counter() - t0, 3), "renderer": "matplotlib"}


def _render_phased(path: str | os.PathLike[str], out: str | os.PathLike[str], renderer: str,
                   t0: float, *, scenario: str | os.PathLike[str] | None,
                   **options: Any) -> dict[str, Any]:
    """:func:`render_file` of a phased plan file (MuJoCo's renderer)."""
    if renderer != "mujoco":
        raise ArgumentError(f"{path} is a phased plan; it is drawn by the MuJoCo renderer "
                            "(--renderer mujoco, pip install 'dexkin[mujoco]')")
    os.environ.setdefault("MUJOCO_GL", "egl")
    from dexkin.planning.phases import PhasedPlan
    from dexkin.viz.phased import phase_label, render_phased_plan

    plan = PhasedPlan.load(path)
    res = render_phased_plan(plan, out, grasp=phased_plan_grasp(plan, path, scenario),
                             **options)
    d = res.as_dict()
    d["phases"] = [phase_label(p.kind, p.finger) for p in plan.phases]
    d["seconds"] = round(time.perf_counter() - t0, 3)
    return d


def _percent(fraction: float) -> None:
    """A one-line stderr counter of the matplotlib renderer's progress."""
    sys.stderr.write(f"\rrendering {100 * fraction:3.0f} %" + ("\n" if fraction >= 1 else ""))
    sys.stderr.flush()
