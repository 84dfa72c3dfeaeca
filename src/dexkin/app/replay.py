"""The driver of ``dexkin replay``: a trajectory file replayed in a physics engine.

:func:`replay_file` reads the trajectory file and the scenario it was simulated from (the one
it records, or one given, which must list the fingers and contacts in the recorded order),
builds the grasp and replays it with :func:`dexkin.physics.replay_mujoco`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from dexkin.app.scenario import build_scenario
from dexkin.exceptions import ArgumentError, DexkinError, NotFoundError
from dexkin.io import load_scenario, scenario_from_metadata
from dexkin.physics.mujoco_replay import MujocoSettings, ReplayReport, replay_mujoco
from dexkin.trajectory.trajectory import Trajectory

__all__ = ["ENGINES", "replay_file"]

#: Replay engines, by name.
ENGINES: tuple[str, ...] = ("mujoco",)


def _check_same_order(given: Any, recorded: Any, scenario: object, trajectory: object) -> None:
    """Refuse a scenario listing the trajectory's fingers or contacts in another order.

    The trajectory's arrays are per finger (joint columns) and per contact in the order of the
    scenario it was simulated from; the same fingers and contacts in another order would be
    driven with each other's joints and contact coordinates.

    Raises:
        ArgumentError: the same fingers (names) or contacts (finger, model, link) in another
            order.
    """
    for what in ("fingers", "contacts"):
        def key(x: Any, what: str = what) -> str:
            return str(x.name) if what == "fingers" else f"{x.finger}/{x.model}/{x.link}"
        a = [key(x) for x in getattr(given, what)]
        b = [key(x) for x in getattr(recorded, what)]
        if a != b and sorted(a) == sorted(b):
            label = "finger names" if what == "fingers" else "contacts (finger/model/link)"
            raise ArgumentError(
                f"--scenario {scenario} lists its {what} in another order than the scenario "
                f"{trajectory} was simulated from ({label} {a} vs {b}); the trajectory's joint "
                f"columns and contact rows follow that order: give the scenario in its order")


def replay_file(trajectory: str | os.PathLike[str], scenario: str | os.PathLike[str] | None = None,
                *, engine: str = "mujoco", settings: MujocoSettings | None = None,
                options: Mapping[str, Any] | None = None) -> ReplayReport:
    """Replay a trajectory file: what ``dexkin replay TRAJ.npz --engine mujoco`` runs.

    Args:
        trajectory: a ``.npz`` / ``.json`` file written by :meth:`Trajectory.save`.
        scenario: the scenario it was simulated from.  Default: the trajectory's own record of
            it — ``metadata["scenario_yaml"]`` (the text, with relative URDF paths resolved
            against the folder of ``metadata["scenario_path"]``), else the file
            ``metadata["scenario_path"]`` (as written by
            :func:`dexkin.app.simulate_scenario`).  A scenario given must list the fingers
            and contacts in the recorded scenario's order (the arrays follow it).
        engine: one of :data:`ENGINES`.
        settings: the MuJoCo settings; or ``options``, a mapping of MujocoSettings fields.
        options: see settings.

    Raises:
        NotFoundError: for an unknown engine.
        ArgumentError: a trajectory that does not name its scenario and no scenario given, a
            scenario listing the recorded scenario's fingers or contacts in another order, or
            as :func:`~dexkin.physics.replay_mujoco`.
        DexkinError: a missing or invalid file or scenario (a ScenarioError, an error of
            :meth:`Trajectory.load`), or MuJoCo missing.
    """
    if engine not in ENGINES:
        raise NotFoundError(f"unknown replay engine {engine!r}; engines: {', '.join(ENGINES)}")
    traj = Trajectory.load(trajectory)
    meta = traj.metadata
    if scenario is not None:
        scn = load_scenario(Path(scenario))
        try:  # the recorded scenario, if it still reads, fixes the order of the arrays
            recorded = scenario_from_metadata(meta, source=f"{trajectory} (its scenario)")
        except DexkinError:  # e.g. a URDF moved since: the scenario given replaces it
            recorded = None
        if recorded is not None:
            _check_same_order(scn, recorded, scenario, trajectory)
    else:
        found = scenario_from_metadata(meta, source=f"{trajectory} (its scenario)")
        if found is None:
            raise ArgumentError(f"{trajectory}: the trajectory does not name its scenario; give "
                                "the scenario it was simulated from (--scenario FILE)")
        scn = found
    built = build_scenario(scn)
    if settings is None:
        settings = MujocoSettings(**dict(options or {}))
    return replay_mujoco(traj, built.grasp, settings=settings)
