"""dexkin bench and dexkin sweep from the command line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dexkin.cli import app

runner = CliRunner()
HAND = Path(__file__).parents[2] / "examples" / "hand_three_finger_sphere.yaml"


@pytest.mark.slow  # a local Dask cluster whose worker processes each load (or compile) the kernel
def test_sweep_runs_and_resumes(tmp_path: Path) -> None:
    args = ["sweep", str(HAND), "--samples", "300", "--chunk-size", "100", "--out",
            str(tmp_path / "sw"), "--json"]
    first = json.loads(runner.invoke(app, args).stdout)
    assert first["samples"] == 300 and first["chunks"] == 3 and first["computed"] == 3
    again = json.loads(runner.invoke(app, args).stdout)
    assert again["computed"] == 0 and again["skipped"] == 3


def test_sweep_bad_options_are_one_line(tmp_path: Path) -> None:
    for extra, frag in ((["--samples", "x"], "--samples: cannot read 'x'"),
                        (["--samples", "10", "--format", "csv"], "--format: unknown value"),
                        ([], "--samples is required")):
        r = runner.invoke(app, ["sweep", str(HAND), "--out", str(tmp_path / "o"), *extra])
        assert r.exit_code == 2 and len(r.stderr.splitlines()) == 1 and frag in r.stderr, r.stderr


def _assert_bench_json(stdout: str) -> None:
    d = json.loads(stdout)
    for h in d["hands"]:
        assert {"name", "fingers", "joints", "batch_us_per_config", "single_call_us",
                "reference_us_per_config", "pinocchio_us_per_config",
                "per_config_numpy_us_per_config", "batched_numpy_us_per_config",
                "speedup_vs_per_config_numpy", "speedup_vs_batched_numpy"} <= set(h)
        assert h["batch_us_per_config"] > 0 and h["single_call_us"] > 0
        assert h["per_config_numpy_us_per_config"] > 0 and h["batched_numpy_us_per_config"] > 0
        assert h["baseline_deviation"]["decisions_equal"]
    assert d["machine"]["cpu_count"] >= 1 and "loadavg_start" in d["machine"]


def test_bench_json_keys_small_run(monkeypatch: pytest.MonkeyPatch) -> None:
    """The CLI prints the benchmark's JSON (one hand, batches of 1 and 8: a few seconds)."""
    import dexkin.app.bench as bench

    real = bench.run_benchmark
    monkeypatch.setattr(bench, "run_benchmark", lambda **kw: real(
        sizes=(1, 8), hands=("three_finger",), **kw))
    r = runner.invoke(app, ["bench", "--quick", "--json"])
    assert r.exit_code == 0, r.stderr
    _assert_bench_json(r.stdout)


@pytest.mark.slow
def test_bench_json_keys() -> None:
    """The JSON the issue asks for (a real --quick run: ~25 s on a loaded 2-core machine)."""
    r = runner.invoke(app, ["bench", "--quick", "--json"])
    assert r.exit_code == 0, r.stderr
    _assert_bench_json(r.stdout)
