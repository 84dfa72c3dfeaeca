"""The simulation row of ``dexkin bench``: µs per state and step, reference and batched.

Two cases, both timed in one process, interleaved, CPU time, the minimum of the repeats:

* the paper's Section 3 grasp (``examples/paper_section3.yaml``: two free spherical fingertips
  on a ball), mode ``"object"`` with the object twist ``(0, 1, 0, 0, 0, −1)``;
* the 16-joint four-finger hand of the pipeline benchmark (:data:`~dexkin.app.bench.
  HAND_SCENARIOS`), mode ``"projected_joint"`` with θ̇ = 0.1 on every joint;

each by :func:`~dexkin.trajectory.simulate` (one state, its default fixed-step options) and by
:func:`~dexkin.trajectory.simulate_batch` with B copies of the start state (route
``"lean"``), as µs per state per step and the ratio.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from dexkin.app.bench_rows import Section
from dexkin.trajectory.integrator import SimulationMode

__all__ = ["SECTION3_SCENARIO", "SIMULATE_SECTION", "format_simulate", "measure_simulate"]

#: examples/paper_section3.yaml as a mapping (the installed package ships no examples;
#: tests/app/test_bench_simulate.py checks that the two agree).
SECTION3_SCENARIO: dict[str, Any] = {
    "object": {"surface": {"type": "sphere", "radius": 1.0},
               "pose": {"position": [0, 0, 0], "rotation": {"quaternion_wxyz": [1, 0, 0, 0]}}},
    "fingers": [{"name": "left", "type": "free", "surface": {"type": "sphere", "radius": 0.2}},
                {"name": "right", "type": "free", "surface": {"type": "sphere", "radius": 0.2}}],
    "contacts": [
        {"finger": "left", "model": "pure_rolling",
         "eta": {"alpha_o": [0, 0], "alpha_f": [0, 0], "psi": 0},
         "friction": {"mu": 0.5773502691896257, "torsional": 0.05}},
        {"finger": "right", "model": "pure_rolling",
         "eta": {"alpha_o": [0, 2.0943951], "alpha_f": [0, 0], "psi": 0},
         "friction": {"mu": 0.5773502691896257, "torsional": 0.05}}],
}


def _cases() -> tuple[tuple[str, dict[str, Any], SimulationMode, Any], ...]:
    """(key, scenario, mode, input) of the two cases."""
    from dexkin.app.bench import HAND_SCENARIOS

    return (("section3_object", SECTION3_SCENARIO, "object", [0, 1, 0, 0, 0, -1.0]),
            ("four_finger_16dof_projected_joint", HAND_SCENARIOS["four_finger_16dof"],
             "projected_joint", 0.1))


def measure_simulate(quick: bool = False) -> dict[str, dict[str, float]]:
    """``{case: {"reference", "batch", "batch_size", "steps", "speedup"}}`` (µs/state/step)."""
    from dexkin.app.scenario import build_scenario
    from dexkin.grasp import GraspState
    from dexkin.io import scenario_from_dict
    from dexkin.trajectory import SimulationOptions, simulate, simulate_batch

    B, steps, repeats = (100, 4, 1) if quick else (1000, 10, 3)
    out: dict[str, dict[str, float]] = {}
    for key, scenario, mode, u in _cases():
        built = build_scenario(scenario_from_dict(scenario, source=f"<bench:{key}>"))
        g, st = built.grasp, built.state
        u_arr = np.full(g.n, u) if np.isscalar(u) else np.asarray(u, dtype=np.float64)
        opts = SimulationOptions(steps=steps)
        batch = GraspState(np.stack([st.object_pose] * B),
                           tuple(np.stack([c] * B) for c in st.finger_configs),
                           np.stack([st.eta] * B))
        ref = bat = np.inf
        for _ in range(repeats):
            t0 = time.process_time()
            simulate(g, st, mode, u_arr, 0.1, options=opts)
            ref = min(ref, (time.process_time() - t0) / steps * 1e6)
            t0 = time.process_time()
            simulate_batch(g, batch, mode, u_arr, 0.1, options=opts)
            bat = min(bat, (time.process_time() - t0) / (steps * B) * 1e6)
        out[key] = {"reference": ref, "batch": bat, "batch_size": B, "steps": steps,
                    "speedup": ref / bat}
    return out


def format_simulate(value: dict[str, dict[str, float]]) -> str:
    """The table lines of :func:`measure_simulate`'s result."""
    lines = ["simulate, CPU µs per state and step (simulate one state / simulate_batch):"]
    for key, row in value.items():
        lines.append(f"  {key:<36}{row['reference']:>10.0f}{row['batch']:>10.1f}"
                     f"  at B = {int(row['batch_size'])}, ×{row['speedup']:.0f}")
    return "\n".join(lines)


#: The :class:`~dexkin.app.bench.Section` of this row.
SIMULATE_SECTION = Section("simulate_us_per_step", measure_simulate, format_simulate)
