"""`dexkin simulate`: every input mode, trajectory files (refusing to overwrite), the summary,
every shipped example, malformed inputs (one `error:` line, status 2).  Runs are a few steps
long: a step costs ~10-40 ms."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from dexkin.app import build_scenario
from dexkin.cli import EXIT_SCENARIO_ERROR, app
from dexkin.io import load_scenario, scenario_from_yaml
from dexkin.trajectory import ARRAY_KEYS, SimulationOptions, Trajectory, simulate

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
SCENARIOS = sorted(EXAMPLES.glob("*.yaml"))
PAPER = EXAMPLES / "paper_section3.yaml"
CLASSIC = EXAMPLES / "classic_point_contacts.yaml"
runner = CliRunner()

CCW = "0,-1,0,0,0,1"  # unit rotation about Z through (1, 0, 0)
SUMMARY_KEYS = ["samples", "t_final", "events", "closure_residual_max", "out", "mode", "format",
                "stopped_early"]


def sim(path: Path, out: Path, *args: str, json_out: bool = True) -> Any:
    r = runner.invoke(app, ["simulate", str(path), *args, "--out", str(out),
                            *(["--json"] if json_out else [])])
    assert r.exit_code == 0, r.output
    assert r.stderr == ""  # no progress bar unless asked
    return json.loads(r.stdout) if json_out else r.stdout


def assert_one_error_line(stderr: str, *fragments: str) -> None:
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("error: "), stderr
    assert "Traceback" not in stderr
    for f in fragments:
        assert f in lines[0], (f, lines[0])


def check_trajectory(path: Path, samples: int, m: int) -> Trajectory:
    tr = Trajectory.load(path)
    assert len(tr) == samples
    for key in ARRAY_KEYS:
        assert getattr(tr, key).shape[0] == samples, key
    assert tr.object_pose.shape == (samples, 4, 4)
    assert tr.eta.shape == (samples, m, 5) and tr.contact_point.shape == (samples, m, 3)
    assert tr.metadata["scenario_path"] is not None
    text = Path(tr.metadata["scenario_path"]).read_text()  # type: ignore[arg-type]
    assert tr.metadata["scenario_yaml"] == text
    # The stored YAML rebuilds the scenario (for `dexkin render`).
    scn = scenario_from_yaml(str(tr.metadata["scenario_yaml"]))
    assert len(scn.contacts) == m
    return tr


# ------------------------------------------------------------------ the four modes

def test_object_mode_matches_the_library_and_the_exact_rotation(tmp_path: Path) -> None:
    out = tmp_path / "traj.npz"
    d = sim(PAPER, out, "--object-twist", CCW, "--duration", "0.3", "--steps", "3")
    for k in SUMMARY_KEYS:
        assert k in d, k
    assert d["mode"] == "object" and d["samples"] == 4 and d["t_final"] == pytest.approx(0.3)
    assert d["events"] == [] and d["stopped_early"] is False
    assert d["out"] == str(out) and d["format"] == "npz"
    assert set(d["closure_residual_max"]) == {"before_correction", "after_correction"}
    assert d["closure_residual_max"]["after_correction"] < 1e-9
    tr = check_trajectory(out, 4, 2)
    assert tr.metadata["mode"] == "object"
    assert tr.metadata["inputs"]["object_twist"] == [0.0, -1.0, 0.0, 0.0, 0.0, 1.0]
    assert tr.metadata["scenario_path"] == str(PAPER.resolve())
    # The library, called directly, gives the same trajectory.
    b = build_scenario(load_scenario(PAPER))
    lib = simulate(b.grasp, b.state, "object", [0, -1, 0, 0, 0, 1], 0.3,
                   options=SimulationOptions(steps=3))
    for key in ARRAY_KEYS:
        np.testing.assert_allclose(getattr(tr, key), getattr(lib, key), atol=1e-12, err_msg=key)
    # Independently: a constant body twist turns the ball by t about Z through a = (1, 0, 0).
    # The integration of the object is exact; the closure correction after each step moves it
    # by at most about the residual before correction (RK4 error of the rolling fingertips).
    t = 0.3
    R = np.array([[np.cos(t), -np.sin(t), 0], [np.sin(t), np.cos(t), 0], [0, 0, 1]])
    a = np.array([1.0, 0, 0])
    tol = 3 * 3 * d["closure_residual_max"]["before_correction"]
    assert 1e-9 < tol < 1e-5
    np.testing.assert_allclose(tr.object_pose[-1, :3, :3], R, atol=tol)
    np.testing.assert_allclose(tr.object_pose[-1, :3, 3], a - R @ a, atol=tol)
    # The contact points start to move as `dexkin solve` says (contact_point_velocity).
    r = runner.invoke(app, ["solve", str(PAPER), "--object-twist", CCW, "--json"])
    pdot = np.array(json.loads(r.stdout)["contact_point_velocity"])
    sim(PAPER, tmp_path / "short.npz", "--object-twist", CCW, "--duration", "1e-3", "--steps",
        "1")
    p = Trajectory.load(tmp_path / "short.npz").contact_point
    np.testing.assert_allclose((p[1] - p[0]) / 1e-3, pdot, atol=2e-3)


def test_dextrous_mode(tmp_path: Path) -> None:
    d = sim(PAPER, tmp_path / "d.npz", "--object-twist", "0,0,0,0,0,0.5", "--contact-rates",
            "0,0.2,0,-0.2", "--duration", "0.1", "--steps", "2")
    assert d["mode"] == "dextrous" and d["samples"] == 3 and d["events"] == []
    tr = check_trajectory(tmp_path / "d.npz", 3, 2)
    # Pure rolling with η̇_gc = α̇_o held constant: α_o moves at the given rates (the object's
    # chart is never switched here).
    np.testing.assert_allclose(tr.eta[-1, 0, :2] - tr.eta[0, 0, :2], [0, 0.02], atol=1e-6)
    np.testing.assert_allclose(tr.eta[-1, 1, :2] - tr.eta[0, 1, :2], [0, -0.02], atol=1e-6)


def test_forward_mode_and_the_inverse_agree(tmp_path: Path) -> None:
    """θ̇ of a dextrous solve, simulated forward, moves the object as the object twist says."""
    r = runner.invoke(app, ["solve", str(PAPER), "--object-twist", "0.1,0,0,0,0,0.2",
                            "--contact-rates", "0,0,0,0", "--json"])
    theta_dot = json.loads(r.stdout)["theta_dot"]
    d = sim(PAPER, tmp_path / "f.npz", "--joint-velocities", ",".join(map(repr, theta_dot)),
            "--duration", "0.01", "--steps", "2")
    assert d["mode"] == "forward" and d["events"] == []
    tr = check_trajectory(tmp_path / "f.npz", 3, 2)
    V = np.array([0.1, 0, 0, 0, 0, 0.2])
    from dexkin.lie import se3

    np.testing.assert_allclose(tr.object_pose[-1], se3.exp(0.01 * V), atol=1e-5)


def test_grasp_adjustment_mode(tmp_path: Path) -> None:
    d = sim(PAPER, tmp_path / "g.json", "--contact-rates", "0,0.1,0,0.1", "--duration", "0.02",
            "--steps", "2")
    assert d["mode"] == "grasp_adjustment" and d["format"] == "json"
    tr = check_trajectory(tmp_path / "g.json", 3, 2)
    np.testing.assert_allclose(tr.eta[-1, :, 1] - tr.eta[0, :, 1], [0.002, 0.002], atol=1e-6)


def test_infeasible_input_stops_with_an_event(tmp_path: Path) -> None:
    th = ",".join(["0"] * 6 + ["0.5", "-0.866", "0", "0", "0", "0"])  # into the ball
    d = sim(PAPER, tmp_path / "x.npz", "--joint-velocities", th, "--duration", "0.1")
    assert d["stopped_early"] and d["samples"] == 1 and d["t_final"] == 0.0
    (ev,) = d["events"]
    assert ev["kind"] == "contact_mode" and ev["stopped"] is True and ev["time"] == 0.0
    assert "contacts [0, 1]" in ev["detail"]
    text = runner.invoke(app, ["simulate", str(PAPER), "--joint-velocities", th, "--duration",
                               "0.1", "--out", str(tmp_path / "y.npz")]).stdout
    assert "contact_mode" in text and "(stopped early)" in text and "yes" in text


def test_text_summary(tmp_path: Path) -> None:
    out = tmp_path / "t.npz"
    text = sim(PAPER, out, "--object-twist", CCW, "--duration", "0.1", "--steps", "2",
               json_out=False)
    for frag in ("mode            object", "samples         3 (steps 2, duration 0.1)",
                 "final time      0.1", "before correction", "after", f"written         {out}",
                 "events          none"):
        assert frag in text, frag


# ------------------------------------------------------------------ files

def test_refuses_to_overwrite_and_force_overwrites(tmp_path: Path) -> None:
    out = tmp_path / "traj.npz"
    out.write_bytes(b"precious")
    args = ["simulate", str(PAPER), "--object-twist", CCW, "--duration", "0.01", "--steps", "1",
            "--out", str(out)]
    r = runner.invoke(app, args)
    assert r.exit_code == EXIT_SCENARIO_ERROR and r.stdout == ""
    assert_one_error_line(r.stderr, f"--out: {out} exists; refusing to overwrite it",
                          "--force")
    assert out.read_bytes() == b"precious"
    r = runner.invoke(app, [*args, "--force"])
    assert r.exit_code == 0, r.output
    assert out.read_bytes() != b"precious"
    assert len(Trajectory.load(out)) == 2


@pytest.mark.parametrize("fmt", ["npz", "json", "csv"])
def test_formats(tmp_path: Path, fmt: str) -> None:
    out = tmp_path / f"traj.{fmt}"
    d = sim(PAPER, out, "--object-twist", CCW, "--duration", "0.01", "--steps", "1",
            "--format", fmt)
    assert d["format"] == fmt and out.exists()
    if fmt == "csv":
        header = out.read_text().splitlines()[0].split(",")
        assert header[:2] == ["t", "closure_residual"] and "c1_psi" in header
        assert len(out.read_text().splitlines()) == 1 + d["samples"]
    else:
        check_trajectory(out, d["samples"], 2)


def test_format_from_suffix_and_default(tmp_path: Path) -> None:
    d = sim(PAPER, tmp_path / "noext", "--object-twist", CCW, "--duration", "0.01",
            "--steps", "1")
    assert d["format"] == "npz"
    with np.load(tmp_path / "noext") as z:
        assert set(ARRAY_KEYS) <= set(z.files)


# ------------------------------------------------------------------ every shipped example

def _inputs(path: Path) -> list[list[str]]:
    b = build_scenario(load_scenario(path))
    if not all(c.has_surface for c in b.grasp.contacts):
        return [["--object-twist", "0,0,0.001,0,0,0"]]  # eq. (12) needs only G and J_h
    zeros = ",".join(["0"] * b.grasp.n)
    return [["--joint-velocities", zeros], ["--object-twist", "0.001,0,0,0,0,0.002"]]


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_every_example_simulates(tmp_path: Path, path: Path) -> None:
    """A short run on every example exits 0 and reports its events (an infeasible object twist
    of a non-manipulable hand is an event, not a crash)."""
    for i, args in enumerate(_inputs(path)):
        out = tmp_path / f"{i}.npz"
        d = sim(path, out, *args, "--duration", "0.01", "--steps", "2")
        assert d["samples"] >= 1 and isinstance(d["events"], list)
        for e in d["events"]:
            assert set(e) == {"time", "kind", "detail", "stopped"}
        tr = Trajectory.load(out)
        assert len(tr) == d["samples"]
        assert tr.metadata["scenario_yaml"] == path.read_text()
        if args[0] == "--joint-velocities":  # standing still is always feasible
            assert d["events"] == [] and d["samples"] == 3
            np.testing.assert_allclose(tr.eta[-1], tr.eta[0], atol=1e-9)


# ------------------------------------------------------------------ malformed input

OK = ["--object-twist", CCW, "--duration", "0.01", "--steps", "1"]
BAD: list[tuple[str, Path, list[str], list[str]]] = [
    ("no duration", PAPER, ["--object-twist", CCW], ["--duration is required"]),
    ("negative duration", PAPER, ["--object-twist", CCW, "--duration", "-1"],
     ["--duration must be positive; got -1"]),
    ("unparsable duration", PAPER, ["--object-twist", CCW, "--duration", "soon"],
     ["--duration: cannot read 'soon' as a number"]),
    ("zero steps", PAPER, [*OK[:4], "--steps", "0"], ["--steps must be positive; got 0"]),
    ("fractional steps", PAPER, [*OK[:4], "--steps", "2.5"],
     ["--steps: cannot read '2.5' as an integer"]),
    ("short twist", PAPER, ["--object-twist", "1,2", *OK[2:]],
     ["--object-twist: got 2 numbers, expected 6"]),
    ("unparsable rate", PAPER, [*OK, "--contact-rates", "0,a,0,0"],
     ["--contact-rates: cannot read 'a' (item 2 of 4"]),
    ("wrong joint count", PAPER, ["--joint-velocities", "0,0", *OK[2:]],
     ["--joint-velocities: got 2 numbers, expected 12"]),
    ("twist and joints", PAPER, [*OK, "--joint-velocities", ",".join(["0"] * 12)],
     ["not both"]),
    ("no inputs", PAPER, OK[2:], ["give --object-twist"]),
    ("point contacts with rates", CLASSIC, ["--contact-rates", "1,2,3,4,5", *OK[2:]],
     ["--contact-rates: got 5 numbers, expected 0", "point contacts"]),
    ("unknown format", PAPER, [*OK, "--format", "hdf5"],
     ["--format: unknown trajectory format 'hdf5'", "npz, json, csv"]),
    ("missing scenario", EXAMPLES / "nope.yaml", OK, ["scenario file not found"]),
]


@pytest.mark.parametrize(("path", "args", "fragments"), [b[1:] for b in BAD],
                         ids=[b[0] for b in BAD])
def test_malformed_input_gives_one_error_line(tmp_path: Path, path: Path, args: list[str],
                                              fragments: list[str]) -> None:
    out = tmp_path / "traj.npz"
    r = runner.invoke(app, ["simulate", str(path), *args, "--out", str(out)])
    assert r.exit_code == EXIT_SCENARIO_ERROR, r.output
    assert r.stdout == ""
    assert_one_error_line(r.stderr, *fragments)
    assert not out.exists()


@pytest.mark.parametrize(("out", "extra", "fragment"), [
    (None, [], "--out is required"),
    ("traj.txt", [], "--out: cannot tell the format"),
    ("traj.npz", ["--format", "json"], "--format json does not match the suffix of --out"),
    ("no/such/dir/traj.npz", [], "--out: the directory"),
    (".", [], "is a directory"),
])
def test_bad_output_path(tmp_path: Path, out: str | None, extra: list[str],
                         fragment: str) -> None:
    args = ["simulate", str(PAPER), *OK, *extra]
    if out is not None:
        args += ["--out", str(tmp_path / out)]
    r = runner.invoke(app, args)
    assert r.exit_code == EXIT_SCENARIO_ERROR and r.stdout == ""
    assert_one_error_line(r.stderr, fragment)


# ------------------------------------------------------------------ progress, real process

def test_progress_bar_only_when_asked(tmp_path: Path) -> None:
    r = runner.invoke(app, ["simulate", str(PAPER), *OK, "--out", str(tmp_path / "a.npz"),
                            "--progress", "--json"])
    assert r.exit_code == 0
    assert "simulating" in r.stderr  # not a terminal: click prints the label only
    json.loads(r.stdout)  # stdout stays clean JSON


def test_python_m_dexkin_simulate(tmp_path: Path) -> None:
    env = dict(os.environ, PYTHONIOENCODING="utf-8")
    out = tmp_path / "traj.npz"
    cmd = [sys.executable, "-m", "dexkin", "simulate", str(PAPER), *OK, "--out", str(out),
           "--json"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=60, env=env, check=False)
    assert p.returncode == 0, p.stderr
    assert p.stderr == ""  # stderr is a pipe: no progress bar
    assert json.loads(p.stdout)["samples"] == 2
    before = out.read_bytes()
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=60, env=env, check=False)
    assert p.returncode == 2 and p.stdout == ""
    assert_one_error_line(p.stderr, "exists; refusing to overwrite it")
    assert out.read_bytes() == before
