"""``dexkin sweep`` can be trusted (issue 13, items 6, 9, 12 and 13).

* every sample is projected onto the closure constraint (5) before it is evaluated, and the
  stored state is closed: checked by rebuilding each stored state with the reference path
  (:meth:`Grasp.closure_residual` on a :class:`GraspState`, and the reference analysis);
* a resumed sweep refuses a manifest whose scenario text, URDF files, dexkin version or options
  differ from the current ones;
* the local Dask cluster listens on the loopback interface only, without a dashboard;
* the numeric options are bounded (one clear error instead of a MemoryError).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import dexkin
from dexkin.analysis import kinematically_determined, manipulable
from dexkin.app import build_scenario, sweep
from dexkin.app.sweep import SweepConfig, read_sweep, run_sweep
from dexkin.cli import app
from dexkin.exceptions import DexkinError, SchedulerError
from dexkin.fast import CompiledGrasp
from dexkin.grasp.grasp import GraspState
from dexkin.io import load_scenario
from dexkin.lie import se3

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "examples" / "hand_three_finger_sphere.yaml"
URDF = ROOT / "src" / "dexkin" / "data" / "hands" / "three_finger.urdf"
runner = CliRunner()


@pytest.fixture(scope="module")
def reference():
    """The scenario's grasp and state, built by the reference path, and its closure tolerance."""
    built = build_scenario(load_scenario(SCENARIO))
    return built.grasp, built.state, built.scenario.tolerances.closure


def _state_of_row(grasp, state0, data, i: int, *, prefix: str = "") -> GraspState:
    """The state stored in row i (``prefix="sampled_"``: the requested sample, before closure)."""
    th = np.array([data[f"{prefix}theta_{j}"][i] if f"{prefix}theta_{j}" in data
                   else data[f"theta_{j}"][i] for j in range(grasp.n)])
    if f"{prefix}pose_xi_0" in data:
        xi = np.array([data[f"{prefix}pose_xi_{j}"][i] for j in range(6)])
        g = state0.object_pose @ se3.exp(xi)
    else:
        g = state0.object_pose
    if prefix and f"{prefix}eta_0_0" not in data:
        eta = state0.eta  # the contacts were not sampled: the sample had the scenario's eta
    else:
        eta = np.array([[data[f"{prefix}eta_{k}_{j}"][i] for j in range(5)]
                        for k in range(grasp.m)])
    configs = [th[grasp.columns(f.name)] for f in grasp.fingers]
    return GraspState(g, tuple(configs), eta)


def _copy_scenario(tmp_path: Path) -> tuple[Path, Path]:
    """The example scenario and its URDF copied to tmp_path (the URDF named relative to it)."""
    urdf = tmp_path / "hand.urdf"
    shutil.copyfile(URDF, urdf)
    text = SCENARIO.read_text().replace("../src/dexkin/data/hands/three_finger.urdf", "hand.urdf")
    scn = tmp_path / "scenario.yaml"
    scn.write_text(text)
    return scn, urdf


# ----------------------------------------------------------------------------- item 6: closure


CASES = {
    "joints": {"theta_sigma": 0.05},
    "contacts": {"vary": "contacts", "eta_sigma": 0.01},
    "pose": {"vary": "pose", "pose_sigma": 0.004},
    "all-grid": {"vary": "all", "theta_sigma": 0.03, "eta_sigma": 0.01, "pose_sigma": 0.003,
                 "mode": "grid"},
}


@pytest.mark.parametrize("case", list(CASES))
def test_every_stored_sample_is_closed(tmp_path, reference, case) -> None:
    """Rebuilt from the stored θ, pose and η, every sample satisfies closure (5) to tolerance.

    The requested samples themselves violate it by ~1e-2 (the defect: they were evaluated as
    they were); the decisions stored are those of the reference analysis at the closed state.
    """
    grasp, state0, tol = reference
    out = tmp_path / case
    s = run_sweep(SweepConfig(scenario=str(SCENARIO), samples=12, chunk_size=5, **CASES[case]),
                  out, scheduler="inprocess", progress=False)
    data = read_sweep(out)
    np.testing.assert_array_equal(data["sample"], np.arange(12))
    assert data["closed"].dtype == bool and data["closed"].all()  # small σ: all can be closed
    assert s.closed_fraction == 1.0
    raw = []
    for i in range(12):
        st = _state_of_row(grasp, state0, data, i)
        res = float(np.max(grasp.closure_residual(st)))
        assert res <= tol, (i, res)
        np.testing.assert_allclose(data["closure_residual"][i], res, rtol=1e-6, atol=1e-14)
        kin = grasp.kinematics(st)
        assert manipulable(kin.J_oc, kin.J_f).manipulable == data["manipulable"][i]
        det = kinematically_determined(kin.J_oc, kin.J_f)
        assert det.rank_J_oc == data["rank_J_oc"][i] and det.determined == data["determined"][i]
        sampled = _state_of_row(grasp, state0, data, i, prefix="sampled_")
        raw.append(float(np.max(grasp.closure_residual(sampled))))
    # the samples as drawn are far from closed: the projection was needed
    assert np.median(raw) > 1e3 * tol, raw


def test_random_samples_are_the_documented_draws_moved_onto_closure(tmp_path, reference) -> None:
    """``sampled_*`` holds the documented Gaussian draws; the closed state lies near them.

    In the projection's metric the sampled coordinates are stiff: closing a joint sample moves
    the contacts (free) and the joints only as much as the constraint needs, less than the
    perturbation itself.
    """
    grasp, state0, _ = reference
    cfg = SweepConfig(scenario=str(SCENARIO), samples=10, chunk_size=10, seed=7,
                      theta_sigma=0.05)
    run_sweep(cfg, tmp_path / "r", scheduler="inprocess", progress=False)
    data = read_sweep(tmp_path / "r")
    th0, _, _ = CompiledGrasp(grasp).state_arrays(state0)
    rng = np.random.default_rng(7)  # chunk 0 uses seed + 0
    drawn = th0 + 0.05 * rng.standard_normal((10, grasp.n))
    sampled = np.stack([data[f"sampled_theta_{j}"] for j in range(grasp.n)], axis=1)
    np.testing.assert_array_equal(sampled, drawn)
    closed = np.stack([data[f"theta_{j}"] for j in range(grasp.n)], axis=1)
    move = np.linalg.norm(closed - sampled, axis=1)
    assert np.all(move > 0)  # closure needed a joint move (the normal direction) ...
    assert np.all(move < np.linalg.norm(sampled - th0, axis=1))  # ... smaller than the sample's
    assert "sampled_eta_0_0" not in data and "pose_xi_0" not in data  # pose held exactly


def test_samples_that_cannot_be_closed_are_flagged(tmp_path, reference) -> None:
    """Contact samples outside the charts' domains cannot be closed: flagged, not evaluated.

    (Before, such a sweep died with a ChartDomainError of the pipeline.)
    """
    grasp, state0, tol = reference
    out = tmp_path / "far"
    s = run_sweep(SweepConfig(scenario=str(SCENARIO), samples=40, chunk_size=20, seed=3,
                              vary="contacts", eta_sigma=0.7), out, scheduler="inprocess",
                  progress=False)
    data = read_sweep(out)
    closed = data["closed"]
    assert 0 < closed.sum() < 40, closed.sum()
    assert s.closed_fraction == closed.mean()
    bad = ~closed
    # flagged rows carry no decision: ranks -1, margins NaN, booleans False
    assert np.all(data["rank_J_oc"][bad] == -1) and np.all(data["rank_J_f"][bad] == -1)
    assert np.all(np.isnan(data["sigma_min_J_oc"][bad]))
    assert not data["manipulable"][bad].any() and not data["determined"][bad].any()
    assert s.manipulable_fraction == data["manipulable"][closed].mean()
    assert s.determined_fraction == data["determined"][closed].mean()
    for i in np.flatnonzero(bad):  # the reference agrees that they are not closed
        st = _state_of_row(grasp, state0, data, i)
        try:
            res = float(np.max(grasp.closure_residual(st)))
        except DexkinError:  # outside a chart's domain: no closure residual at all
            assert np.isnan(data["closure_residual"][i])
        else:
            assert res > tol and data["closure_residual"][i] == pytest.approx(res, rel=1e-6)
    for i in np.flatnonzero(closed):
        st = _state_of_row(grasp, state0, data, i)
        assert float(np.max(grasp.closure_residual(st))) <= tol


# ----------------------------------------------------------------------------- item 9: resume


def test_resume_refuses_changed_inputs(tmp_path, monkeypatch) -> None:
    scn, urdf = _copy_scenario(tmp_path)
    out = tmp_path / "sw"
    cfg = SweepConfig(scenario=str(scn), samples=4, chunk_size=2)
    assert run_sweep(cfg, out, scheduler="inprocess", progress=False).computed == 2
    man = json.loads((out / "manifest.json").read_text())
    assert man["dexkin_version"] == dexkin.__version__
    assert set(man["inputs"]) == {str(scn.resolve()), str(urdf.resolve())}
    import hashlib

    assert man["inputs"][str(urdf.resolve())] == hashlib.sha256(urdf.read_bytes()).hexdigest()
    (out / "chunk-000001.npz").unlink()
    # the same inputs: resumes
    s = run_sweep(cfg, out, scheduler="inprocess", progress=False)
    assert (s.computed, s.skipped) == (1, 1)

    text = scn.read_text()
    scn.write_text(text.replace("mu: 0.8", "mu: 0.6", 1))  # another grasp (friction of f1)
    (out / "chunk-000001.npz").unlink()
    with pytest.raises(DexkinError, match=r"different sweep \(the scenario file .*scenario\.yaml"
                                          r" changed"):
        run_sweep(cfg, out, scheduler="inprocess", progress=False)
    scn.write_text(text)

    u = urdf.read_text()
    urdf.write_text(u.replace('lower="-0.6" upper="0.6"', 'lower="-0.7" upper="0.6"', 1))
    with pytest.raises(DexkinError, match=r"the file .*hand\.urdf read by the scenario "
                                          r"changed"):
        run_sweep(cfg, out, scheduler="inprocess", progress=False)
    urdf.write_text(u)

    version = dexkin.__version__
    monkeypatch.setattr(dexkin, "__version__", "99.0")
    with pytest.raises(DexkinError, match=rf"dexkin version '{version}' there, '99\.0' here"):
        run_sweep(cfg, out, scheduler="inprocess", progress=False)
    monkeypatch.undo()

    s = run_sweep(cfg, out, scheduler="inprocess", progress=False)  # restored: resumes
    assert (s.computed, s.skipped) == (1, 1)


def test_resume_refuses_a_manifest_without_hashes(tmp_path) -> None:
    """A manifest of an older dexkin (options only) cannot vouch for its inputs: refused."""
    out = tmp_path / "old"
    cfg = SweepConfig(scenario=str(SCENARIO), samples=4, chunk_size=2)
    run_sweep(cfg, out, scheduler="inprocess", progress=False)
    old = {"scenario": str(SCENARIO.resolve()), "samples": 4, "chunk_size": 2, "seed": 0,
           "theta_sigma": 0.05, "pose_sigma": 0.0, "eta_sigma": 0.0, "format": "npz"}
    (out / "manifest.json").write_text(json.dumps(old))
    with pytest.raises(DexkinError, match="older dexkin"):
        run_sweep(cfg, out, scheduler="inprocess", progress=False)


def test_an_edited_scenario_is_read_again_in_the_same_process(tmp_path) -> None:
    """Two sweeps of one path, edited in between, in one process: the second sees the edit."""
    scn, _ = _copy_scenario(tmp_path)
    cfg = SweepConfig(scenario=str(scn), samples=6, chunk_size=6, theta_sigma=0.02)
    run_sweep(cfg, tmp_path / "a", scheduler="inprocess", progress=False)
    text = scn.read_text().replace("model: soft_finger", "model: point_with_friction", 1)
    scn.write_text(text)
    run_sweep(cfg, tmp_path / "b", scheduler="inprocess", progress=False)
    other = tmp_path / "copy"
    other.mkdir()
    shutil.copyfile(tmp_path / "hand.urdf", other / "hand.urdf")
    (other / "scenario.yaml").write_text(text)
    run_sweep(SweepConfig(scenario=str(other / "scenario.yaml"), samples=6, chunk_size=6,
                          theta_sigma=0.02), tmp_path / "c", scheduler="inprocess",
              progress=False)
    a, b, c = (read_sweep(tmp_path / d) for d in "abc")
    assert not np.array_equal(a["rank_J_oc"], b["rank_J_oc"])  # the edit shows
    for k in b:
        np.testing.assert_array_equal(b[k], c[k], err_msg=k)


def test_a_chunk_refuses_inputs_changed_during_the_sweep(tmp_path) -> None:
    from dexkin.app.sweep import _compute_chunk
    from dexkin.app.sweep_config import _resolve
    from dexkin.app.sweep_manifest import _input_hashes

    scn, _ = _copy_scenario(tmp_path)
    cfg = _resolve(SweepConfig(scenario=str(scn), samples=4, chunk_size=2))
    inputs = _input_hashes(cfg.scenario)
    scn.write_text(scn.read_text() + "\n# edited\n")
    (tmp_path / "o").mkdir()
    with pytest.raises(DexkinError, match=r"scenario\.yaml changed while the sweep ran"):
        _compute_chunk(cfg, 0, tmp_path / "o", inputs)
    assert not list((tmp_path / "o").iterdir())


# ----------------------------------------------------------------------------- item 13: cluster


def _http_status(url: str) -> int:
    import urllib.error
    import urllib.request

    try:
        with urllib.request.urlopen(url, timeout=10) as resp:
            return int(resp.status)
    except urllib.error.HTTPError as exc:
        return int(exc.code)


def _listening_hosts(server) -> set[str]:
    return {sock.getsockname()[0] for sock in server._sockets.values()}


def test_local_cluster_is_loopback_only_without_dashboard(tmp_path, monkeypatch) -> None:
    """The default cluster: scheduler and workers on 127.0.0.1, no dashboard, TLS if possible.

    The LocalCluster the sweep creates is recorded (and started with threads instead of
    processes, to be quick); its arguments and the started cluster are checked: every socket
    on the loopback interface, the scheduler's HTTP server without any route (no dashboard,
    no /json, /info or /health pages) on an ephemeral port rather than 8787, and, with
    ``cryptography`` installed, TLS that a client with other credentials cannot pass.
    """
    distributed = pytest.importorskip("distributed")
    created: list[tuple[dict, object]] = []
    real = distributed.LocalCluster

    def recording(*args, **kwargs):
        assert not args
        kw = {**kwargs, "processes": False}
        kw.setdefault("protocol", "tcp://")  # threads default to inproc://, which has no host
        cluster = real(**kw)
        created.append((kwargs, cluster))
        return cluster

    monkeypatch.setattr(distributed, "LocalCluster", recording)
    seen: list[dict] = []

    def during(done: int, total: int) -> None:  # inspect the cluster while it runs
        if seen:
            return
        (_, cluster), = created
        sched = cluster.scheduler
        http = sched.http_server
        port = next(iter(http._sockets.values())).getsockname()[1]
        seen.append({
            "hosts": _listening_hosts(http) | {a.split("://")[1].rsplit(":", 1)[0]
                                              for a in [sched.address]
                                              + [w.address for w in cluster.workers.values()]}
            | set().union(*(_listening_hosts(w.http_server) for w in cluster.workers.values())),
            "port": port,
            "status": {path: _http_status(f"http://127.0.0.1:{port}{path}")
                       for path in ("/status", "/json/identity.json", "/info/main/workers.html",
                                    "/health", "/metrics")},
            "address": sched.address})

    out = tmp_path / "lc"
    s = run_sweep(SweepConfig(scenario=str(SCENARIO), samples=4, chunk_size=2), out,
                  scheduler="dask", progress=during)
    assert s.computed == 2 and s.scheduler.startswith("local cluster")
    (kwargs, _), = created
    assert kwargs["host"] == "127.0.0.1"
    assert kwargs["dashboard_address"] is None and kwargs["worker_dashboard_address"] is None
    assert kwargs["scheduler_kwargs"]["dashboard"] is False
    info, = seen
    assert info["hosts"] == {"127.0.0.1"}, info
    assert info["port"] != 8787
    assert set(info["status"].values()) == {404}, info["status"]
    try:
        import cryptography  # noqa: F401
    except ImportError:
        assert kwargs.get("protocol") is None
    else:
        assert kwargs["protocol"] == "tls://" and kwargs["security"].require_encryption
        assert info["address"].startswith("tls://")


# ----------------------------------------------------------------------------- item 12: bounds


def _bound(name: str) -> int:
    """A bound of dexkin.app.sweep (a stand-in where the module had none: the test fails)."""
    return int(getattr(sweep, name, 100))


@pytest.mark.parametrize(("case", "frag"), [
    ("huge", "samples (--samples) must be an integer"),
    ("chunk", "chunk_size (--chunk-size)"),
    ("chunks", "at most {MAX_CHUNKS} chunks"),
    ("seed", "seed (--seed)"),
])
def test_numeric_options_are_bounded(tmp_path, case, frag) -> None:
    kw = {"huge": {"samples": 10**10, "chunk_size": 10**10},
          "chunk": {"samples": 100, "chunk_size": _bound("MAX_CHUNK_SIZE") + 1},
          "chunks": {"samples": _bound("MAX_SAMPLES"), "chunk_size": 1},
          "seed": {"samples": 10, "seed": 2**63}}[case]
    frag = frag.format(MAX_CHUNKS=_bound("MAX_CHUNKS"))
    with pytest.raises(DexkinError) as info:
        run_sweep(SweepConfig(scenario=str(SCENARIO), **kw), tmp_path / "b",
                  scheduler="inprocess", progress=False)
    assert frag in str(info.value)
    assert not (tmp_path / "b").exists()  # refused before anything was written
    with pytest.raises(SchedulerError, match="connect_timeout"):
        run_sweep(SweepConfig(scenario=str(SCENARIO), samples=4), tmp_path / "b",
                  scheduler="inprocess", connect_timeout=1e300)


def test_cli_huge_samples_is_one_line(tmp_path) -> None:
    r = runner.invoke(app, ["sweep", str(SCENARIO), "--samples", "10000000000",
                            "--chunk-size", "10000000000", "--out", str(tmp_path / "h"),
                            "--scheduler", "inprocess"])
    assert r.exit_code == 2, r.stderr
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "--samples" in lines[0]
    assert "10000000000" in lines[0]
