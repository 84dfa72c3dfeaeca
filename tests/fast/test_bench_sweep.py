"""The benchmark's baselines agree with the fast path; bench JSON shape; sweeps resume."""

from __future__ import annotations

import importlib.util
import io
import itertools
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from dexkin.app.baselines import (
    PinocchioKinematics,
    dexkin_link_kinematics,
    pinocchio_available,
    straightforward_pipeline,
)
from dexkin.app.bench import bench_hand, format_table, hand_grasp, random_batch
from dexkin.app.sweep import SweepConfig, read_sweep, run_sweep
from dexkin.cli import app
from dexkin.exceptions import DexkinError, SchedulerError
from dexkin.fast import CompiledGrasp
from dexkin.fast.pipeline import FastPipeline
from dexkin.fast.sampling import grid_offsets, grid_points_per_axis

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
runner = CliRunner()


def assert_one_error_line(stderr: str, *fragments: str) -> None:
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("error: "), stderr
    assert "Traceback" not in stderr
    for f in fragments:
        assert f in lines[0], (f, lines[0])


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
                "reference_us_per_config", "pinocchio_us_per_config",
                "per_config_numpy_us_per_config", "batched_numpy_us_per_config",
                "speedup_vs_per_config_numpy", "speedup_vs_batched_numpy"):
        assert key in h
    assert h["fingers"] == 3 and h["joints"] == 9
    assert h["batch_us_per_config"] > 0 and h["reference_us_per_config"] > 0
    assert (h["pinocchio_us_per_config"] is None) == (not pinocchio_available())
    full = h["batch_us_per_config"]
    assert h["speedup_vs_per_config_numpy"] == h["per_config_numpy_us_per_config"] / full
    assert h["speedup_vs_batched_numpy"] == h["batched_numpy_us_per_config"] / full
    assert h["batched_numpy_us_per_config"] == h["batched_numpy_stages_us_per_config"]["10"][
        "full"]
    assert (h["numpy_backend_us_per_config"] is None) == (h["backend"] != "numba")
    dev = h["baseline_deviation"]
    assert dev["decisions_equal"] and max(dev["per_config_numpy"], dev["batched_numpy"]) < 1e-9
    json.dumps(h)
    text = format_table({"hands": [h]})
    assert "three-finger" in text and "single call" in text
    assert "(a) µs" in text and "(c) µs" in text and "dexkin's reference path" in text


SCENARIO = EXAMPLES / "hand_three_finger_sphere.yaml"


def _cfg(tmp_path: Path, **kw) -> SweepConfig:
    return SweepConfig(**{"scenario": str(SCENARIO), "samples": 50, "chunk_size": 10, **kw})


def _assert_same_rows(a: dict[str, np.ndarray], b: dict[str, np.ndarray], n: int) -> None:
    np.testing.assert_array_equal(a["sample"], np.arange(n))  # every sample exactly once
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


@pytest.fixture
def dask_cluster():
    """A small in-process dask.distributed cluster (threads: starts in well under a second)."""
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                       dashboard_address=None, silence_logs=40)
    try:
        yield cluster
    finally:
        cluster.close()


def test_sweep_runs_and_resumes(tmp_path) -> None:
    out = tmp_path / "sw"
    s = run_sweep(_cfg(tmp_path), out, scheduler="inprocess", progress=False)
    assert (s.chunks, s.computed, s.skipped, s.scheduler) == (5, 5, 0, "inprocess")
    data = read_sweep(out)
    np.testing.assert_array_equal(data["sample"], np.arange(50))
    (out / "chunk-000002.npz").unlink()  # as if the sweep had been killed before chunk 2
    s2 = run_sweep(_cfg(tmp_path), out, scheduler="local", progress=False)  # the old name
    assert (s2.computed, s2.skipped) == (1, 4)
    again = read_sweep(out)
    for k, v in data.items():
        np.testing.assert_array_equal(again[k], v)  # chunks are reproducible on their own
    with pytest.raises(DexkinError, match=r"different sweep \(seed 0 there, 1 here\)"):
        run_sweep(_cfg(tmp_path, seed=1), out, scheduler="inprocess")
    with pytest.raises(DexkinError, match="different sweep"):
        run_sweep(_cfg(tmp_path, mode="grid"), out, scheduler="inprocess")
    with pytest.raises(DexkinError, match="different sweep"):
        run_sweep(_cfg(tmp_path, vary="joints,pose", pose_sigma=0.01), out,
                  scheduler="inprocess")
    with pytest.raises(DexkinError, match="format must be"):
        run_sweep(_cfg(tmp_path, format="csv"), tmp_path / "x")
    # explicit defaults describe the same sweep: resumed, nothing to do
    s3 = run_sweep(_cfg(tmp_path, vary="joints", theta_sigma=0.05, mode="random"), out,
                   scheduler="tcp://127.0.0.1:1")  # nothing to compute: never connects
    assert (s3.computed, s3.skipped, s3.scheduler) == (0, 5, "none")


def test_sweep_refuses_an_older_manifest(tmp_path) -> None:
    """A manifest of before the inputs' hashes (options only, chunks not projected onto
    closure) is refused: it cannot vouch for the scenario its chunks came from (issue 13 #9).
    """
    out = tmp_path / "old"
    run_sweep(_cfg(tmp_path), out, scheduler="inprocess", progress=False)
    old = {"scenario": str(SCENARIO.resolve()), "samples": 50, "chunk_size": 10, "seed": 0,
           "theta_sigma": 0.05, "pose_sigma": 0.0, "eta_sigma": 0.0, "format": "npz"}
    (out / "manifest.json").write_text(json.dumps(old))
    (out / "chunk-000004.npz").unlink()
    with pytest.raises(DexkinError, match="older dexkin"):
        run_sweep(_cfg(tmp_path), out, scheduler="inprocess", progress=False)


def test_sweep_parameters_are_checked(tmp_path) -> None:
    bad = [({"vary": "pose"}, "pose_sigma"),                       # pose needs its size
           ({"vary": "contacts", "theta_sigma": 0.1}, "do not vary"),  # would be ignored
           ({"vary": "fingers"}, "vary must name"),
           ({"mode": "sobol"}, "mode must be"),
           ({"theta_sigma": -1.0}, "theta_sigma"),
           ({"theta_sigma": 0.0}, "nothing varies"),
           ({"vary": "joints", "theta_sigma": 0.0}, "theta_sigma"),
           ({"samples": 0}, "samples")]
    for kw, msg in bad:
        with pytest.raises(DexkinError, match=msg):
            run_sweep(_cfg(tmp_path, **kw), tmp_path / "bad", scheduler="inprocess")
    with pytest.raises(SchedulerError, match="scheduler must be"):
        run_sweep(_cfg(tmp_path), tmp_path / "bad", scheduler="nonsense")


@pytest.mark.parametrize("scheduler", ["inprocess",
                                       pytest.param("auto", marks=pytest.mark.slow)])
def test_sweep_resumes_after_being_killed(tmp_path, scheduler) -> None:
    """A sweep process killed mid-run leaves whole chunks only; re-running completes it.

    ``auto`` is the default: a local dask.distributed cluster of worker processes, which write
    the chunks themselves (and die with the killed process).  The resumed run is in process
    (quicker to start; the distributed resume is tested with a thread cluster below).
    """
    out = tmp_path / "killed"
    code = ("import sys\nfrom dexkin.app.sweep import SweepConfig, run_sweep\n"
            f"cfg = SweepConfig(scenario={str(SCENARIO)!r}, samples=400, chunk_size=2)\n"
            f"run_sweep(cfg, {str(out)!r}, scheduler={scheduler!r}, "
            "progress=lambda d, n: print(d, flush=True))\n")
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, env=env, text=True)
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
    time.sleep(0.2)  # let the workers (if any) see their parent gone
    done = sorted(out.glob("chunk-*.npz"))
    assert 5 <= len(done) < 200
    s = run_sweep(SweepConfig(scenario=str(SCENARIO), samples=400, chunk_size=2), out,
                  scheduler="inprocess", progress=False)
    assert s.skipped >= len(done) and s.computed + s.skipped == 200
    data = read_sweep(out)
    np.testing.assert_array_equal(data["sample"], np.arange(400))  # none lost or duplicated
    ref = tmp_path / "ref"
    run_sweep(SweepConfig(scenario=str(SCENARIO), samples=400, chunk_size=2), ref,
              scheduler="inprocess", progress=False)
    _assert_same_rows(data, read_sweep(ref), 400)  # the same values, whoever wrote them
    # a temporary file of the chunk being written when killed may remain; it is never read
    assert all(".tmp" in p.name for p in out.iterdir() if not p.name.endswith(".npz")
               and p.name != "manifest.json")


def test_sweep_on_distributed_equals_inprocess_and_resumes(tmp_path, dask_cluster) -> None:
    """Chunks as futures on a dask.distributed cluster: the same rows as in process."""
    from distributed import Client

    cfg = _cfg(tmp_path, samples=45, vary="joints,contacts,pose", eta_sigma=0.002,
               pose_sigma=0.003)
    ref = run_sweep(cfg, tmp_path / "ref", scheduler="inprocess", progress=False)
    assert ref.vary == "joints,contacts,pose"
    out = tmp_path / "dk"
    with Client(dask_cluster) as client:
        s = run_sweep(cfg, out, client=client, progress=False)
        assert (s.chunks, s.computed, s.skipped) == (5, 5, 0)
        assert s.scheduler == "the given Dask client"
        data = read_sweep(out)
        _assert_same_rows(data, read_sweep(tmp_path / "ref"), 45)
        assert {"eta_2_4", "pose_xi_5", "theta_8"} <= data.keys()
        # interrupted: one chunk missing, a half-written temporary file of it left behind
        (out / "chunk-000003.npz").unlink()
        (out / "chunk-000003.npz.tmp999-1").write_bytes(b"PK\x03\x04 half a chunk")
        seen: list[tuple[int, int]] = []
        s2 = run_sweep(cfg, out, progress=lambda d, n: seen.append((d, n)))  # current client
        assert (s2.computed, s2.skipped, s2.scheduler) == (1, 4, "the current Dask client")
        assert seen == [(5, 5)]
        _assert_same_rows(read_sweep(out), data, 45)
    assert (s.manipulable_fraction, s.determined_fraction) == (ref.manipulable_fraction,
                                                               ref.determined_fraction)


def test_sweep_errors_of_a_chunk_reach_the_caller(tmp_path, dask_cluster) -> None:
    from distributed import Client

    with Client(dask_cluster) as client, pytest.raises(DexkinError, match=r"missing\.yaml"):
        run_sweep(_cfg(tmp_path, scenario=str(tmp_path / "missing.yaml")), tmp_path / "e",
                  client=client, progress=False)


def test_cli_sweep_on_a_scheduler_address(tmp_path, dask_cluster) -> None:
    out = tmp_path / "addr"
    r = runner.invoke(app, ["sweep", str(SCENARIO), "--samples", "30", "--chunk-size", "10",
                            "--out", str(out), "--scheduler", dask_cluster.scheduler_address,
                            "--json"])
    assert r.exit_code == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["scheduler"] == dask_cluster.scheduler_address
    assert (summary["chunks"], summary["computed"]) == (3, 3)
    run_sweep(_cfg(tmp_path, samples=30), tmp_path / "ref", scheduler="inprocess",
              progress=False)
    _assert_same_rows(read_sweep(out), read_sweep(tmp_path / "ref"), 30)


def test_cli_sweep_unreachable_scheduler_is_one_line(tmp_path) -> None:
    t0 = time.perf_counter()
    r = runner.invoke(app, ["sweep", str(SCENARIO), "--samples", "4", "--out",
                            str(tmp_path / "u"), "--scheduler", "tcp://127.0.0.1:1",
                            "--connect-timeout", "0.5"])
    elapsed = time.perf_counter() - t0
    if importlib.util.find_spec("distributed") is None:
        expected = "needs dask.distributed"
    else:
        expected = "cannot connect to the Dask scheduler at 'tcp://127.0.0.1:1' within 0.5 s"
    assert r.exit_code == 2
    assert_one_error_line(r.stderr, expected)
    assert elapsed < 10
    r = runner.invoke(app, ["sweep", str(SCENARIO), "--samples", "4", "--out",
                            str(tmp_path / "u"), "--scheduler", "no-such-thing"])
    assert r.exit_code == 2
    assert_one_error_line(r.stderr, "scheduler must be")


def test_sweep_without_dask(tmp_path, monkeypatch, capsys) -> None:
    """The default falls back to in-process with a note; an explicit Dask request fails."""
    monkeypatch.setitem(sys.modules, "distributed", None)  # `import distributed` fails
    s = run_sweep(_cfg(tmp_path, samples=20), tmp_path / "nd", progress=False)
    assert (s.computed, s.scheduler) == (2, "inprocess")
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not installed" in err
    for i, scheduler in enumerate(("dask", "tcp://127.0.0.1:8786")):
        with pytest.raises(SchedulerError, match=r"needs dask\.distributed"):
            run_sweep(_cfg(tmp_path, samples=30), tmp_path / f"nd{i}", scheduler=scheduler)


def _product(samples: int, widths: list[float]) -> np.ndarray:
    """The documented grid, written independently: ⌈N^(1/d)⌉ points per axis, C order."""
    d = len(widths)
    p = 1
    while p ** d < samples:
        p += 1
    axes = [np.linspace(-h, h, p) for h in widths]
    return np.array(list(itertools.islice(itertools.product(*axes), samples)))


def test_grid_points_per_axis_is_exact() -> None:
    cases = {(1000, 3): 10, (1001, 3): 11, (64, 6): 2, (65, 6): 3, (1, 5): 1, (7, 1): 7,
             (10**18, 2): 10**9, (10**18 + 1, 2): 10**9 + 1, (2, 60): 2}
    for (n, d), p in cases.items():
        assert grid_points_per_axis(n, d) == p, (n, d)


@pytest.mark.parametrize(("kw", "samples"), [
    ({"vary": "joints", "theta_sigma": 0.1}, 30),        # d = 9: p = 2
    ({"vary": "pose", "pose_sigma": 0.01}, 70),          # d = 6: p = 3 (64 < 70 ≤ 729)
    ({"vary": "contacts,joints", "eta_sigma": 0.004}, 25),  # d = 9 + 15, joints first
])
def test_grid_sweep_samples_the_documented_grid(tmp_path, kw, samples) -> None:
    out = tmp_path / "grid"
    s = run_sweep(_cfg(tmp_path, samples=samples, chunk_size=7, mode="grid", seed=3, **kw),
                  out, scheduler="inprocess", progress=False)
    assert s.mode == "grid" and s.chunks == -(-samples // 7)
    data = read_sweep(out)
    np.testing.assert_array_equal(data["sample"], np.arange(samples))
    from dexkin.app import build_scenario
    from dexkin.io import load_scenario

    built = build_scenario(load_scenario(SCENARIO))
    th0, _, eta0 = CompiledGrasp(built.grasp).state_arrays(built.state)
    n, m = th0.size, eta0.shape[0]
    assert data["closed"].all()  # the requested samples (sampled_*) are projected onto closure
    groups = s.vary.split(",")
    widths: list[float] = []
    for g in groups:
        widths += {"joints": [kw.get("theta_sigma", 0.05)] * n,
                   "contacts": [kw.get("eta_sigma", 0.0)] * (5 * m),
                   "pose": [kw.get("pose_sigma", 0.0)] * 6}[g]
    grid = _product(samples, widths)
    col = 0
    if "joints" in groups:
        theta = np.stack([data[f"sampled_theta_{j}"] for j in range(n)], axis=1)
        np.testing.assert_array_equal(theta, th0 + grid[:, col:col + n])
        col += n
    else:
        assert "sampled_theta_0" not in data
    if "contacts" in groups:
        eta = np.stack([data[f"sampled_eta_{i}_{j}"] for i in range(m) for j in range(5)],
                       axis=1)
        np.testing.assert_array_equal(eta, eta0.reshape(-1) + grid[:, col:col + 5 * m])
        col += 5 * m
    if "pose" in groups:
        xi = np.stack([data[f"sampled_pose_xi_{j}"] for j in range(6)], axis=1)
        np.testing.assert_array_equal(xi, grid[:, col:col + 6])
        col += 6
    else:
        assert "pose_xi_0" not in data
    assert col == len(widths)
    np.testing.assert_array_equal(grid_offsets(samples, widths, 0, samples), grid)
    assert len(np.unique(grid, axis=0)) == samples  # distinct points


def test_random_sweep_of_the_contacts_only(tmp_path) -> None:
    s = run_sweep(_cfg(tmp_path, samples=20, vary="contacts", eta_sigma=0.003), tmp_path / "c",
                  scheduler="inprocess", progress=False)
    assert (s.vary, s.mode) == ("contacts", "random")
    data = read_sweep(tmp_path / "c")
    assert "sampled_theta_0" not in data and "pose_xi_0" not in data  # not sampled
    eta = np.stack([data[f"sampled_eta_{i}_{j}"] for i in range(3) for j in range(5)], axis=1)
    assert 0.001 < np.std(eta - eta.mean(axis=0)) < 0.006
    # the sigmas alone select what varies: the same sweep
    s2 = run_sweep(_cfg(tmp_path, samples=20, theta_sigma=0.0, eta_sigma=0.003),
                   tmp_path / "c", scheduler="inprocess", progress=False)
    assert (s2.skipped, s2.vary) == (2, "contacts")


def test_cli_sweep_progress_on_stderr_json_on_stdout(tmp_path, dask_cluster) -> None:
    """Progress per chunk on stderr (lines: not a terminal); stdout is the JSON only.

    (The default scheduler, a local cluster of worker processes, is exercised by the
    kill-and-resume test and tests/cli/test_bench_sweep_cli.py.)
    """
    out = tmp_path / "cli"
    r = runner.invoke(app, ["sweep", str(SCENARIO), "--samples", "20", "--chunk-size", "10",
                            "--out", str(out), "--json", "--scheduler",
                            dask_cluster.scheduler_address])
    assert r.exit_code == 0, r.stderr
    summary = json.loads(r.stdout)  # stdout is the JSON document only
    assert (summary["chunks"], summary["computed"], summary["samples"]) == (2, 2, 20)
    assert r.stderr.splitlines() == ["sweep: 1/2 chunks (50%)", "sweep: 2/2 chunks (100%)"]
    (out / "chunk-000001.npz").unlink()
    r = runner.invoke(app, ["sweep", str(SCENARIO), "--samples", "20", "--chunk-size", "10",
                            "--out", str(out), "--json", "--no-progress", "--scheduler",
                            "inprocess"])
    assert r.exit_code == 0 and r.stderr == ""
    assert json.loads(r.stdout)["computed"] == 1
    r = runner.invoke(app, ["sweep", str(SCENARIO), "--samples", "20", "--chunk-size", "10",
                            "--out", str(out), "--mode", "grid"])
    assert r.exit_code == 2
    assert_one_error_line(r.stderr, "different sweep")


def test_progress_bar_on_a_terminal(tmp_path, monkeypatch) -> None:
    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    term = Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    run_sweep(_cfg(tmp_path, samples=30), tmp_path / "t", scheduler="inprocess")
    text = term.getvalue()
    if importlib.util.find_spec("rich") is not None:
        assert "3/3" in text and "chunks" in text
    else:
        assert "sweep: 3/3 chunks" in text


def test_cli_support_json(tmp_path) -> None:
    from dexkin.app.sweep import sweep_output

    out = json.loads(sweep_output(str(SCENARIO), samples=20, out=tmp_path / "c", chunk_size=10,
                                  scheduler="inprocess", progress=False, json_output=True))
    assert out["chunks"] == 2 and out["samples"] == 20
    assert (out["mode"], out["vary"], out["scheduler"]) == ("random", "joints", "inprocess")
    text = sweep_output(str(SCENARIO), samples=20, out=tmp_path / "c", chunk_size=10)
    assert "2 already done" in text
