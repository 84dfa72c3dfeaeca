"""`dexkin analyze`: text and JSON reports; bad scenarios give one `error:` line and status 2."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from dexkin.cli import EXIT_SCENARIO_ERROR, app

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SCENARIOS = sorted(EXAMPLES.glob("*.yaml"))
PAPER = EXAMPLES / "paper_section3.yaml"
CLASSIC = EXAMPLES / "classic_point_contacts.yaml"
runner = CliRunner()


def run_module(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONIOENCODING="utf-8")
    return subprocess.run([sys.executable, "-m", "dexkin", *args], capture_output=True, text=True,
                          timeout=60, cwd=cwd, env=env, check=False)


def assert_one_error_line(stderr: str, *fragments: str) -> None:
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("error: "), stderr
    assert "Traceback" not in stderr
    for f in fragments:
        assert f in lines[0], (f, lines[0])


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_text_report_of_every_example(path: Path) -> None:
    r = runner.invoke(app, ["analyze", str(path)])
    assert r.exit_code == 0, r.stderr
    assert r.stderr == ""
    for word in ("dimensions", "ranks", "classification", "closure", "contacts"):
        assert word in r.stdout


def test_text_report_of_the_paper_example() -> None:
    out = runner.invoke(app, ["analyze", str(PAPER)]).stdout
    assert "m = 2 contacts, n = 12 finger inputs, CDOF = 4" in out
    assert "manipulable     yes" in out and "determined      yes" in out
    assert "sigma_min(J_oc)" in out and "||U2^T J_oc||" in out
    assert "(-0.500000, -0.866025,  0.000000)" in out
    out.encode("ascii")  # plain ASCII: safe on any terminal


def test_text_report_of_point_contacts_says_j_oc_is_undefined() -> None:
    out = runner.invoke(app, ["analyze", str(CLASSIC)]).stdout
    assert "section 4 tests not defined" in out
    assert "manipulable     " not in out


REQUIRED = ["dimensions", "matrices", "ranks", "manipulable", "kinematically_determined",
            "closure_residual", "contacts", "classification", "margins", "tolerances",
            "object_pose", "notes"]


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_json_of_every_example(path: Path) -> None:
    r = runner.invoke(app, ["analyze", str(path), "--json"])
    assert r.exit_code == 0, r.stderr
    d = json.loads(r.stdout)
    for key in REQUIRED:
        assert key in d
    assert set(d["dimensions"]) >= {"m", "n", "cdof"}
    assert set(d["matrices"]) >= {"J_oc", "J_f", "G", "J_h"}
    assert set(d["ranks"]) >= {"J_f", "J_oc"}
    m, n, cdof = d["dimensions"]["m"], d["dimensions"]["n"], d["dimensions"]["cdof"]
    assert np.array(d["matrices"]["J_f"]).shape == (6 * m, n) or n == 0
    if d["matrices"]["J_oc"] is not None:
        assert np.array(d["matrices"]["J_oc"]).shape == (6 * m, 6 + cdof)
        assert isinstance(d["manipulable"], bool)
    assert len(d["contacts"]) == m
    for c in d["contacts"]:
        assert len(c["point"]) == 3 and len(c["normal"]) == 3
        assert np.linalg.norm(c["normal"]) == pytest.approx(1.0)
    assert isinstance(d["closure_residual"], float)


def test_json_of_the_paper_example() -> None:
    d = json.loads(runner.invoke(app, ["analyze", str(PAPER), "--json"]).stdout)
    assert d["dimensions"] == {"m": 2, "n": 12, "cdof": 4, "rows": 12, "columns_J_oc": 10,
                               "wrench_dims": [4, 4]}
    np.testing.assert_array_equal(d["matrices"]["J_f"], np.eye(12))
    assert d["ranks"]["J_f"] == 12 and d["ranks"]["J_oc"] == 10
    assert d["manipulable"] is True and d["kinematically_determined"] is True
    pts = [c["point"] for c in d["contacts"]]
    np.testing.assert_allclose(pts, [[1, 0, 0], [-0.5, -np.sqrt(3) / 2, 0]], atol=1e-7)
    np.testing.assert_allclose([c["normal"] for c in d["contacts"]], pts, atol=1e-7)
    assert d["contacts"][1]["eta"] == {"alpha_o": [0.0, 2.0943951], "alpha_f": [0.0, 0.0],
                                       "psi": 0.0}
    assert d["margins"]["sigma_min_J_oc"] > d["margins"]["determinacy_threshold"]


def test_json_of_point_contacts() -> None:
    d = json.loads(runner.invoke(app, ["analyze", str(CLASSIC), "--json"]).stdout)
    assert d["matrices"]["J_oc"] is None and d["ranks"]["J_oc"] is None
    assert d["manipulable"] is None and d["kinematically_determined"] is None
    assert d["notes"] and "point contacts" in d["notes"][0]
    assert np.array(d["matrices"]["G"]).shape == (6, 7)


def test_rank_tol_option() -> None:
    d = json.loads(runner.invoke(app, ["analyze", str(PAPER), "--json",
                                       "--rank-tol", "0.99"]).stdout)
    assert d["tolerances"]["rank"] == 0.99
    assert d["ranks"]["J_oc"] == 9  # σ_min(J_oc) ≈ 0.977 now counts as zero
    r = runner.invoke(app, ["analyze", str(PAPER), "--rank-tol", "-1"])
    assert r.exit_code == EXIT_SCENARIO_ERROR
    assert_one_error_line(r.stderr, "--rank-tol must be positive")


def write(tmp_path: Path, text: str, name: str = "bad.yaml") -> str:
    p = tmp_path / name
    p.write_text(text)
    return str(p)


PAPER_TEXT = PAPER.read_text()
BAD = [
    ("misspelt key", PAPER_TEXT.replace("surface: {type: sphere, radius: 1.0}",
                                        "surfce: {type: sphere, radius: 1.0}"),
     ["object.surfce: unknown key"]),
    ("unknown surface type", PAPER_TEXT.replace("type: sphere, radius: 1.0", "type: cube"),
     ["object.surface.type: unknown surface type 'cube'", "sphere, plane"]),
    ("non-unit quaternion", PAPER_TEXT.replace("[1, 0, 0, 0]", "[0.5, 0, 0, 0]"),
     ["quaternion_wxyz: not a unit quaternion", "|q| = 0.5"]),
    ("unknown model", PAPER_TEXT.replace("model: pure_rolling", "model: glued", 1),
     ["contacts[0].model: unknown contact model 'glued'", "expected one of: ",
      "point_with_friction", "soft_finger"]),
    ("missing finger", PAPER_TEXT.replace("finger: right", "finger: thumb"),
     ["contacts[1].finger: no finger named 'thumb'"]),
    ("closure violated", PAPER_TEXT.replace(
        "{name: left,  type: free, surface: {type: sphere, radius: 0.2}}",
        "{name: left,  type: free, surface: {type: sphere, radius: 0.2}, "
        "pose: {position: [1.3, 0, 0], rotation: {quaternion_wxyz: [0, 0, 0, 1]}}}"),
     ["closure constraint (5) is violated at contact 0", "residual 0.1 > tolerance 1e-06"]),
    ("invalid YAML", "object: {surface: [\n", ["invalid YAML at line"]),
]


@pytest.mark.parametrize(("text", "fragments"), [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_scenarios_give_one_error_line(tmp_path: Path, text: str,
                                           fragments: list[str]) -> None:
    path = write(tmp_path, text)
    r = runner.invoke(app, ["analyze", path])
    assert r.exit_code == EXIT_SCENARIO_ERROR
    assert r.stdout == ""
    assert_one_error_line(r.stderr, path, *fragments)
    rj = runner.invoke(app, ["analyze", path, "--json"])
    assert rj.exit_code == EXIT_SCENARIO_ERROR and rj.stdout == ""


def test_missing_file_with_cli_runner(tmp_path: Path) -> None:
    r = runner.invoke(app, ["analyze", str(tmp_path / "nope.yaml")])
    assert r.exit_code == EXIT_SCENARIO_ERROR
    assert_one_error_line(r.stderr, "scenario file not found", "nope.yaml")


def test_traceback_option_reraises(tmp_path: Path) -> None:
    r = runner.invoke(app, ["analyze", str(tmp_path / "nope.yaml"), "--traceback"])
    assert r.exit_code != 0 and r.exception is not None


# ------------------------------------------------------------------ the real process

def test_python_m_dexkin_json() -> None:
    p = run_module("analyze", str(PAPER), "--json")
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["dimensions"]["m"] == 2


def test_python_m_dexkin_missing_file() -> None:
    p = run_module("analyze", "no/such/scenario.yaml")
    assert p.returncode == 2
    assert p.stdout == ""
    assert_one_error_line(p.stderr, "scenario file not found: no/such/scenario.yaml")


def test_python_m_dexkin_invalid_yaml_and_unknown_model(tmp_path: Path) -> None:
    p = run_module("analyze", write(tmp_path, "fingers: [1, 2\n"))
    assert p.returncode == 2
    assert_one_error_line(p.stderr, "invalid YAML")
    p = run_module("analyze", write(tmp_path, PAPER_TEXT.replace("model: pure_rolling",
                                                                 "model: rollin", 1), "m.yaml"))
    assert p.returncode == 2
    assert_one_error_line(p.stderr, "contacts[0].model", "'rollin'", "did you mean 'rolling'")


def test_analyze_writes_no_files(tmp_path: Path) -> None:
    scenario = write(tmp_path, PAPER_TEXT, "s.yaml")
    before = sorted(tmp_path.rglob("*"))
    assert run_module("analyze", scenario, "--json", cwd=tmp_path).returncode == 0
    assert run_module("analyze", scenario, cwd=tmp_path).returncode == 0
    assert sorted(tmp_path.rglob("*")) == before


def test_version_and_help() -> None:
    r = runner.invoke(app, ["--version"])
    assert r.exit_code == 0 and r.stdout.startswith("dexkin ")
    r = runner.invoke(app, ["analyze", "--help"])
    assert r.exit_code == 0 and "--json" in r.stdout
