"""Pictures of a trajectory file: the grasp rebuilt from the scenario it records, then drawn.

:mod:`dexkin.viz` draws a trajectory with the grasp it is given (or, without one, what the
arrays hold).  A trajectory written by ``dexkin simulate`` records its scenario
(``metadata["scenario_yaml"]``, and ``metadata["scenario_path"]`` for relative file names such
as URDFs); :func:`trajectory_grasp` rebuilds the grasp from it, through the same validated
parser and bounds as a scenario file (:func:`dexkin.io.scenario_from_metadata`: no code runs,
docs/security.md).  :func:`render_trajectory` and :func:`plot_traces` are those of
:mod:`dexkin.viz` with that grasp when none is given; ``dexkin render`` calls the former.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from dexkin import viz
from dexkin.app.scenario import build_scenario
from dexkin.exceptions import ArgumentError
from dexkin.grasp import Grasp
from dexkin.io.scenario_file import scenario_from_metadata
from dexkin.trajectory import Trajectory
from dexkin.viz._trajectory import as_trajectory

__all__ = ["SCENARIO_KEY", "plot_traces", "render_trajectory", "trajectory_grasp"]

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
