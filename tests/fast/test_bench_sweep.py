"""The benchmark's baselines agree with the fast path; bench JSON shape; sweeps resume."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from dexkin.exceptions import DexkinError
from dexkin.fast import CompiledGrasp
from dexkin.fast.baselines import (
    PinocchioKinematics,
    dexkin_link_kinematics,
    pinocchio_available,
    straightforward_pipeline,
)
from dexkin.fast.bench import bench_hand, format_table, hand_grasp, random_batch
from dexkin.fast.pipeline import FastPipeline
from dexkin.fast.sweep import SweepConfig, read_sweep, run_sweep

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize("hand", ["four_finger_16dof", "three_finger"])
def test_baselines_equal_fast_path(hand) -> None:
    grasp, state = hand_grasp(hand)
    th, g, eta, V, td = random_batch(grasp, state, 3, seed=1)
    fast = FastPipeline(CompiledGrasp(grasp))(th, g, eta, V, td)
    kins = [dexkin_link_kinematics(grasp)]
    if pinocchio_available():
        kins.append(PinocchioKinematics(grasp))
    for kin in kins:
        for b in range(3):
            r = straightforward_pipeline(grasp, kin, th[b], g[b], eta[b], V[b], td[b])
            for name in ("J_oc", "J_f", "G", "J_h"):
                np.testing.assert_allclose(getattr(r, name), getattr(fast, name)[b], atol=1e-10)
            assert r.manipulable == fast.manipulability.manipulable[b]
            assert r.rank_J_f == fast.manipulability.rank_J_f[b]
            assert r.rank_J_oc == fast.determinacy.rank_J_oc[b]
            np.testing.assert_allclose(r.sigma_min, fast.determinacy.sigma_min[b], atol=1e-10)
            np.testing.assert_allclose(r.theta_dot, fast.inverse.theta_dot[b],
                                       atol=1e-9 * max(1.0, np.abs(r.theta_dot).max()))
            np.testing.assert_allclose(r.V_tilde, fast.forward.V_tilde[b],
                                       atol=1e-9 * max(1.0, np.abs(r.V_tilde).max()))


def test_bench_reports_every_field() -> None:
    h = bench_hand("three_finger", (1, 10), quick=True, reference_samples=2)
    for key in ("name", "fingers", "joints", "batch_us_per_config", "single_call_us",
                "reference_us_per_config", "pinocchio_us_per_config"):
        assert key in h
    assert h["fingers"] == 3 and h["joints"] == 9
    assert h["batch_us_per_config"] > 0 and h["reference_us_per_config"] > 0
    assert (h["pinocchio_us_per_config"] is None) == (not pinocchio_available())
    json.dumps(h)
    text = format_table({"hands": [h]})
    assert "three-finger" in text and "single call" in text


def _cfg(tmp_path: Path, **kw) -> SweepConfig:
    return SweepConfig(scenario=str(EXAMPLES / "hand_three_finger_sphere.yaml"),
                       **{"samples": 50, "chunk_size": 10, **kw})


def test_sweep_runs_and_resumes(tmp_path) -> None:
    out = tmp_path / "sw"
    s = run_sweep(_cfg(tmp_path), out)
    assert (s.chunks, s.computed, s.skipped) == (5, 5, 0)
    data = read_sweep(out)
    np.testing.assert_array_equal(data["sample"], np.arange(50))
    (out / "chunk-000002.npz").unlink()  # as if the sweep had been killed before chunk 2
    s2 = run_sweep(_cfg(tmp_path), out)
    assert (s2.computed, s2.skipped) == (1, 4)
    again = read_sweep(out)
    for k, v in data.items():
        np.testing.assert_array_equal(again[k], v)  # chunks are reproducible on their own
    with pytest.raises(DexkinError, match="different sweep"):
        run_sweep(_cfg(tmp_path, seed=1), out)
    with pytest.raises(DexkinError, match="format must be"):
        run_sweep(_cfg(tmp_path, format="csv"), tmp_path / "x")


def test_sweep_resumes_after_being_killed(tmp_path) -> None:
    """A sweep process killed mid-run leaves whole chunks only; re-running completes it."""
    out = tmp_path / "killed"
    code = ("import sys\nfrom dexkin.fast.sweep import SweepConfig, run_sweep\n"
            f"cfg = SweepConfig(scenario={str(EXAMPLES / 'hand_three_finger_sphere.yaml')!r}, "
            "samples=400, chunk_size=2)\n"
            f"run_sweep(cfg, {str(out)!r}, progress=lambda d, n: print(d, flush=True))\n")
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, env=env,
                            text=True)
    try:
        assert proc.stdout is not None
        for _ in range(5):  # wait until a few chunks are done
            line = proc.stdout.readline()
            assert line, "the sweep process ended early"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        if proc.stdout is not None:
            proc.stdout.close()
    done = sorted(out.glob("chunk-*.npz"))
    assert 5 <= len(done) < 200
    time.sleep(0.1)
    s = run_sweep(SweepConfig(scenario=str(EXAMPLES / "hand_three_finger_sphere.yaml"),
                              samples=400, chunk_size=2), out)
    assert s.skipped >= len(done) and s.computed + s.skipped == 200
    data = read_sweep(out)
    np.testing.assert_array_equal(data["sample"], np.arange(400))
    # a temporary file of the chunk being written when killed may remain; it is never read
    assert all(".tmp" in p.name for p in out.iterdir() if not p.name.endswith(".npz")
               and p.name != "manifest.json")


def test_sweep_on_dask(tmp_path) -> None:
    pytest.importorskip("dask.distributed")
    s = run_sweep(_cfg(tmp_path, samples=30), tmp_path / "dk", scheduler="dask")
    assert s.computed == 3
    np.testing.assert_array_equal(read_sweep(tmp_path / "dk")["sample"], np.arange(30))


def test_cli_support_json(tmp_path) -> None:
    from dexkin.fast.cli_support import sweep_output

    out = json.loads(sweep_output(str(EXAMPLES / "hand_three_finger_sphere.yaml"), samples=20,
                                  out=tmp_path / "c", chunk_size=10, json_output=True))
    assert out["chunks"] == 2 and out["samples"] == 20
    text = sweep_output(str(EXAMPLES / "hand_three_finger_sphere.yaml"), samples=20,
                        out=tmp_path / "c", chunk_size=10)
    assert "2 already done" in text
