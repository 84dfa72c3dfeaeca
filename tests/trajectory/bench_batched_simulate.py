"""Per-step timing of simulate_batch against the reference simulate, side by side in one process.

Run ``python tests/trajectory/bench_batched_simulate.py [B ...]``; :func:`benchmark` prints the
CPU time per state and step of the reference :func:`~dexkin.trajectory.simulate` (its default
options) and of :func:`~dexkin.trajectory.batched.simulate_batch` at each batch size (both
routes at the smallest), interleaved, the minimum of ``repeats``.  Not a test: timings depend
on the machine's load (state it with the numbers).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from dexkin.app import build_scenario
from dexkin.grasp import GraspState
from dexkin.io import load_scenario
from dexkin.trajectory import SimulationOptions, simulate
from dexkin.trajectory.batched import simulate_batch

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

#: (label, scenario, mode, input): the Section 3 grasp and the 16-joint four-finger hand.
CASES = (
    ("section3 object", "paper_section3.yaml", "object", np.array([0, 1, 0, 0, 0, -1.0])),
    ("hand4 projected_joint", "hand_four_finger_ellipsoid.yaml", "projected_joint",
     0.1 * np.ones(16)),
)


def stacked(state: GraspState, B: int) -> GraspState:
    """B copies of one state, as a batch ``(B,)``."""
    return GraspState(np.stack([state.object_pose] * B),
                      tuple(np.stack([c] * B) for c in state.finger_configs),
                      np.stack([state.eta] * B))


def benchmark(batch_sizes: tuple[int, ...] = (1, 100, 1000), steps: int = 10,
              repeats: int = 3, out=print) -> dict[str, dict[str, float]]:
    """Print and return µs per state and step: ``{case: {"reference": …, "batch B …": …}}``."""
    results: dict[str, dict[str, float]] = {}
    for label, name, mode, u in CASES:
        built = build_scenario(load_scenario(EXAMPLES / name))
        g, st = built.grasp, built.state
        opts = SimulationOptions(steps=steps)
        best: dict[str, float] = {}
        runs: list[tuple[str, object]] = [("reference", None)]
        runs += [(f"batch B={B} lean", (B, "lean")) for B in batch_sizes]
        runs.append((f"batch B={batch_sizes[0]} reference", (batch_sizes[0], "reference")))
        states = {B: stacked(st, B) for B in batch_sizes}
        for _ in range(repeats):
            for key, arg in runs:
                t0 = time.process_time()
                if arg is None:
                    simulate(g, st, mode, u, 0.1, options=opts)
                    per = 1
                else:
                    B, route = arg  # type: ignore[misc]
                    simulate_batch(g, states[B], mode, u, 0.1, options=opts, route=route)
                    per = B
                us = (time.process_time() - t0) / (steps * per) * 1e6
                best[key] = min(best.get(key, np.inf), us)
        ref = best["reference"]
        for key, us in best.items():
            out(f"{label:24s} {key:26s} {us:10.1f} µs/state/step   x{ref / us:7.1f}")
        results[label] = best
    return results


if __name__ == "__main__":
    sizes = tuple(int(a) for a in sys.argv[1:]) or (1, 100, 1000)
    with open("/proc/loadavg") as fh:
        print("load", fh.read().split()[:3])
    benchmark(sizes)
