"""Simulations of a built scenario: the inputs held constant, the trajectory and its summary.

:func:`simulate_scenario` integrates the scenario with the inputs held constant
(:func:`dexkin.trajectory.simulate`) and stores the scenario's YAML in the trajectory's
metadata, so that the surfaces can be rebuilt from the file alone; :class:`SimulationSummary`
reports the run (text and JSON).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from dexkin.app._format import _dumps, _num, _table
from dexkin.app.motion import MotionInput
from dexkin.app.scenario import BuiltScenario
from dexkin.trajectory import ARRAY_KEYS, SimulationOptions, Trajectory, simulate

__all__ = ["SimulationSummary", "simulate_scenario"]


def simulate_scenario(built: BuiltScenario, inputs: MotionInput, duration: float, *,
                      steps: int = 100, scenario_yaml: str | None = None,
                      scenario_path: str | Path | None = None,
                      progress: Callable[[float], None] | None = None) -> Trajectory:
    """Integrate a scenario from its state with the inputs held constant.

    Args:
        built: the built scenario.
        inputs: from :func:`motion_input`; its mode is the simulation mode.
        duration: final time (> 0).
        steps: number of fixed RKMK4 steps.
        scenario_yaml: the scenario's YAML text, stored as ``metadata["scenario_yaml"]`` so that
            the surfaces can be rebuilt from the trajectory file alone.
        scenario_path: stored (absolute) as ``metadata["scenario_path"]``.
        progress: called with the fraction done after each step.

    Returns:
        The trajectory; its metadata also holds ``mode``, ``duration``, ``steps``,
        ``closure_tol`` (from :func:`~dexkin.trajectory.simulate`) and ``inputs`` (the given
        inputs as lists).
    """
    traj = simulate(built.grasp, built.state, inputs.mode, inputs.value, duration,
                    options=SimulationOptions(steps=steps), progress=progress)
    meta = dict(traj.metadata)
    meta["inputs"] = inputs.as_dict()
    meta["scenario_yaml"] = scenario_yaml
    meta["scenario_path"] = None if scenario_path is None else str(Path(scenario_path).resolve())
    if built.scenario.name:
        meta["scenario_name"] = built.scenario.name
    return replace(traj, metadata=meta)


@dataclass(frozen=True)
class SimulationSummary:
    """What a simulation did: samples, final time, events, closure residuals, the file.

    Attributes:
        trajectory: the trajectory.
        out: where it was written (None: not written).
        fmt: the file format (npz, json, csv) or None.
    """

    trajectory: Trajectory
    out: Path | None = None
    fmt: str | None = None

    def as_dict(self) -> dict[str, Any]:
        """Plain-Python (JSON-ready) form.

        Keys: ``mode``, ``samples``, ``t_final``, ``duration``, ``steps``, ``stopped_early``,
        ``events`` ([{time, kind, detail, stopped}]), ``closure_residual_max``
        ({before_correction, after_correction}: the largest over the samples), ``out``,
        ``format``, ``arrays`` (the arrays in an npz or json file; None for csv).
        """
        tr = self.trajectory
        return {
            "mode": tr.metadata.get("mode"),
            "samples": len(tr),
            "t_final": _num(tr.t[-1]),
            "duration": tr.metadata.get("duration"),
            "steps": tr.metadata.get("steps"),
            "stopped_early": tr.stopped_early is not None,
            "events": [{"time": _num(e.time), "kind": e.kind, "detail": e.detail,
                        "stopped": e.stopped} for e in tr.events],
            "closure_residual_max": {
                "before_correction": _num(np.max(tr.residual_before_correction)),
                "after_correction": _num(np.max(tr.closure_residual))},
            "out": None if self.out is None else str(self.out),
            "format": self.fmt,
            "arrays": list(ARRAY_KEYS) if self.fmt in ("npz", "json") else None,
        }

    def as_json(self, indent: int | None = 2) -> str:
        """:meth:`as_dict` as strict JSON."""
        return _dumps(self.as_dict(), indent)

    def as_text(self, source: str | None = None) -> str:
        """A readable summary."""
        d = self.as_dict()
        lines = []
        if source:
            lines.append(f"scenario        {source}")
        lines.append(f"mode            {d['mode']}")
        lines.append(f"samples         {d['samples']} (steps {d['steps']}, duration "
                     f"{d['duration']:g})")
        lines.append(f"final time      {d['t_final']:.6g}"
                     + (" (stopped early)" if d["stopped_early"] else ""))
        cr = d["closure_residual_max"]
        lines.append(f"closure         max residual {cr['before_correction']:.3g} before "
                     f"correction, {cr['after_correction']:.3g} after")
        if d["out"] is not None:
            lines.append(f"written         {d['out']} ({d['format']})")
        lines.append("")
        if d["events"]:
            lines.append("events")
            rows = [["time", "kind", "stopped", "detail"]]
            for e in d["events"]:
                rows.append([f"{e['time']:.6g}", e["kind"], "yes" if e["stopped"] else "no",
                             e["detail"]])
            lines += _table(rows)
        else:
            lines.append("events          none")
        return "\n".join(lines) + "\n"
