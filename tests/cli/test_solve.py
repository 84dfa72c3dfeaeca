"""`dexkin solve`: every mode, checked against the library and against eqs. (10) and (12) with
the matrices of `dexkin analyze --json`; malformed inputs give one `error:` line and status 2;
the Section 3 example script."""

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

from dexkin.analysis import motion_report, solve_forward, solve_inverse
from dexkin.app import MotionInputError, build_scenario, solve_motion
from dexkin.cli import EXIT_SCENARIO_ERROR, app
from dexkin.io import load_scenario

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
PAPER = EXAMPLES / "paper_section3.yaml"
CLASSIC = EXAMPLES / "classic_point_contacts.yaml"
THREE = EXAMPLES / "three_finger_sphere.yaml"
runner = CliRunner()

CCW = [0.0, -1.0, 0.0, 0.0, 0.0, 1.0]  # unit rotation about Z through (1, 0, 0)


def csv(v: Any) -> str:
    return ",".join(repr(float(x)) for x in v)


def solve_json(path: Path, *args: str) -> dict[str, Any]:
    r = runner.invoke(app, ["solve", str(path), *args, "--json"])
    assert r.exit_code == 0, r.stderr
    assert r.stderr == ""
    return json.loads(r.stdout)


def matrices(path: Path) -> dict[str, np.ndarray | None]:
    r = runner.invoke(app, ["analyze", str(path), "--json"])
    assert r.exit_code == 0, r.stderr
    m = json.loads(r.stdout)["matrices"]
    return {k: None if v is None else np.array(v, dtype=float) for k, v in m.items()}


def assert_one_error_line(stderr: str, *fragments: str) -> None:
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("error: "), stderr
    assert "Traceback" not in stderr
    for f in fragments:
        assert f in lines[0], (f, lines[0])


KEYS = ["mode", "theta_dot", "fingers", "object_twist_body", "object_twist_palm",
        "contact_rates", "contact_velocity", "contact_point_velocity", "feasible", "residual",
        "threshold", "unique", "V_tilde", "violated_contacts", "internal_motions_dim",
        "solution_set_dim", "inputs", "contacts", "notes"]


def check_keys(d: dict[str, Any], m: int, n: int) -> None:
    for k in KEYS:
        assert k in d, k
    assert len(d["theta_dot"]) == n
    assert np.concatenate([f["theta_dot"] for f in d["fingers"]]).tolist() == d["theta_dot"]
    assert len(d["object_twist_body"]) == 6 and len(d["object_twist_palm"]) == 6
    assert len(d["contact_rates"]) == m and len(d["contact_velocity"]) == m
    for rates, vc in zip(d["contact_rates"], d["contact_velocity"], strict=True):
        assert rates is None or len(rates) == 5
        assert vc is None or len(vc) == 6
    assert np.array(d["contact_point_velocity"]).shape == (m, 3)
    assert isinstance(d["feasible"], bool) and isinstance(d["unique"], bool)
    assert isinstance(d["residual"], float) and isinstance(d["threshold"], float)
    assert isinstance(d["internal_motions_dim"], int)
    assert isinstance(d["solution_set_dim"], int)


# ------------------------------------------------------------------ the four modes

def test_object_mode_against_the_library_and_eq_12() -> None:
    d = solve_json(PAPER, "--object-twist", csv(CCW))
    check_keys(d, 2, 12)
    assert d["mode"] == "object" and d["feasible"] and not d["unique"]
    assert d["internal_motions_dim"] == 4 and d["solution_set_dim"] == 4
    assert d["violated_contacts"] is None
    # The library, called directly.
    b = build_scenario(load_scenario(PAPER))
    kin = b.kinematics()
    sol = solve_inverse(kin, CCW)
    rep = motion_report(kin, sol.theta_dot, sol.V_tilde)
    np.testing.assert_allclose(d["theta_dot"], sol.theta_dot, atol=1e-12)
    np.testing.assert_allclose(d["V_tilde"], sol.V_tilde, atol=1e-12)
    np.testing.assert_allclose(d["contact_rates"], rep.contact_rates, atol=1e-12)
    np.testing.assert_allclose(d["contact_velocity"], rep.contact_velocity, atol=1e-12)
    np.testing.assert_allclose(d["contact_point_velocity"], rep.contact_point_velocity,
                               atol=1e-12)
    # Independently: numpy's pseudo-inverse of J_h on eq. (12), and eq. (10) with J_oc, J_f.
    M = matrices(PAPER)
    G, J_h, J_oc, J_f = M["G"], M["J_h"], M["J_oc"], M["J_f"]
    assert G is not None and J_h is not None and J_oc is not None and J_f is not None
    np.testing.assert_allclose(d["theta_dot"], np.linalg.pinv(J_h) @ G.T @ np.array(CCW),
                               atol=1e-9)
    np.testing.assert_allclose(J_oc @ np.array(d["V_tilde"]), J_f @ np.array(d["theta_dot"]),
                               atol=1e-9)
    np.testing.assert_allclose(d["V_tilde"][:6], CCW)
    np.testing.assert_allclose(d["object_twist_body"], CCW)
    np.testing.assert_allclose(d["object_twist_palm"], CCW)  # g_po = I


def test_dextrous_mode_against_the_library_and_eq_10() -> None:
    rng = np.random.default_rng(3)
    V, r = rng.normal(size=6), rng.normal(size=4)
    d = solve_json(PAPER, "--object-twist", csv(V), "--contact-rates", csv(r))
    check_keys(d, 2, 12)
    assert d["mode"] == "dextrous" and d["feasible"] and d["unique"]
    assert d["internal_motions_dim"] == 0
    kin = build_scenario(load_scenario(PAPER)).kinematics()
    sol = solve_inverse(kin, V, r)
    np.testing.assert_allclose(d["theta_dot"], sol.theta_dot, atol=1e-12)
    M = matrices(PAPER)
    J_oc, J_f = M["J_oc"], M["J_f"]
    assert J_oc is not None and J_f is not None
    Vt = np.concatenate([V, r])
    np.testing.assert_allclose(d["V_tilde"], Vt, atol=1e-12)
    np.testing.assert_allclose(J_f @ np.array(d["theta_dot"]), J_oc @ Vt, atol=1e-9)  # eq. (10)
    # The contact rates per contact are J_gc η̇_gc: pure rolling moves α_o at the given rates.
    rates = np.array(d["contact_rates"])
    np.testing.assert_allclose(rates[:, 0:2], r.reshape(2, 2), atol=1e-12)
    vc = np.array(d["contact_velocity"])
    np.testing.assert_allclose(vc[:, [0, 1, 2, 5]], 0, atol=1e-9)  # pure rolling: only ω_x, ω_y


def test_grasp_adjustment_against_the_library_and_eq_10() -> None:
    r = [0.1, -0.2, 0.3, 0.05]
    d = solve_json(PAPER, "--contact-rates", csv(r))
    check_keys(d, 2, 12)
    assert d["mode"] == "grasp_adjustment" and d["feasible"]
    kin = build_scenario(load_scenario(PAPER)).kinematics()
    sol = solve_inverse(kin, contact_rates=r)
    np.testing.assert_allclose(d["theta_dot"], sol.theta_dot, atol=1e-12)
    np.testing.assert_allclose(d["V_tilde"], sol.V_tilde, atol=1e-12)
    M = matrices(PAPER)
    J_oc, J_f = M["J_oc"], M["J_f"]
    assert J_oc is not None and J_f is not None
    Vt, th = np.array(d["V_tilde"]), np.array(d["theta_dot"])
    np.testing.assert_allclose(Vt[6:], r)
    np.testing.assert_allclose(J_f @ th, J_oc @ Vt, atol=1e-9)
    # Minimum norm over the free object twist: with J_f = I, θ̇ ⊥ R(J_oc[:, :6]).
    np.testing.assert_allclose(J_oc[:, :6].T @ th, 0, atol=1e-9)


def test_forward_mode_against_the_library_and_least_squares() -> None:
    rng = np.random.default_rng(4)
    M = matrices(PAPER)
    J_oc, J_f = M["J_oc"], M["J_f"]
    assert J_oc is not None and J_f is not None
    th = J_f.T @ J_oc @ rng.normal(size=10)  # feasible: J_f θ̇ ∈ R(J_oc) (J_f = I)
    d = solve_json(PAPER, "--joint-velocities", csv(th))
    check_keys(d, 2, 12)
    assert d["mode"] == "forward" and d["feasible"] and d["unique"]
    assert d["violated_contacts"] == [] and d["solution_set_dim"] == 0
    assert d["internal_motions_dim"] == 0
    kin = build_scenario(load_scenario(PAPER)).kinematics()
    fw = solve_forward(kin, th)
    np.testing.assert_allclose(d["V_tilde"], fw.V_tilde, atol=1e-12)
    np.testing.assert_allclose(d["V_tilde"], np.linalg.lstsq(J_oc, J_f @ th, rcond=None)[0],
                               atol=1e-9)
    np.testing.assert_allclose(d["theta_dot"], th)


def test_forward_infeasible_names_the_contacts_and_text() -> None:
    th = np.zeros(12)
    th[6:9] = [0.5, -0.866, 0.0]  # fingertip 2 pushed into the ball
    d = solve_json(PAPER, "--joint-velocities", csv(th))
    assert d["feasible"] is False and d["violated_contacts"] == [0, 1]
    assert d["residual"] > d["threshold"]
    r = runner.invoke(app, ["solve", str(PAPER), "--joint-velocities", csv(th)])
    assert r.exit_code == 0
    assert "feasible        no" in r.stdout and "mode changes    0 (" in r.stdout


def test_inverse_then_forward_round_trip_through_the_cli() -> None:
    rng = np.random.default_rng(5)
    V, rates = rng.normal(size=6), rng.normal(size=4)
    inv = solve_json(PAPER, "--object-twist", csv(V), "--contact-rates", csv(rates))
    fw = solve_json(PAPER, "--joint-velocities", csv(inv["theta_dot"]))
    assert fw["feasible"] and fw["unique"]
    np.testing.assert_allclose(fw["V_tilde"], np.concatenate([V, rates]), atol=1e-9)
    np.testing.assert_allclose(fw["contact_velocity"], inv["contact_velocity"], atol=1e-9)
    # Object manipulation too: its contact rates are what the forward solve finds.
    obj = solve_json(PAPER, "--object-twist", csv(CCW))
    fw = solve_json(PAPER, "--joint-velocities", csv(obj["theta_dot"]))
    np.testing.assert_allclose(fw["V_tilde"], obj["V_tilde"], atol=1e-9)


def test_weighted_minimum_norm() -> None:
    w = np.linspace(1.0, 3.0, 12)
    d = solve_json(PAPER, "--object-twist", csv(CCW), "--weights", csv(w))
    kin = build_scenario(load_scenario(PAPER)).kinematics()
    np.testing.assert_allclose(d["theta_dot"], solve_inverse(kin, CCW, weights=w).theta_dot,
                               atol=1e-12)
    M = matrices(PAPER)
    G, J_h = M["G"], M["J_h"]
    assert G is not None and J_h is not None
    s = 1 / np.sqrt(w)
    np.testing.assert_allclose(d["theta_dot"], s * (np.linalg.pinv(J_h * s) @ G.T @ CCW),
                               atol=1e-9)
    np.testing.assert_allclose(d["weights"], w)
    unweighted = solve_json(PAPER, "--object-twist", csv(CCW))["theta_dot"]
    assert not np.allclose(d["theta_dot"], unweighted)


def test_non_manipulable_hand_feasibility_matches_least_squares() -> None:
    """Three RRR fingers (n = 9 < 6 + CDOF = 12): an object twist is infeasible in general."""
    V = [0.01, 0, 0, 0, 0, 0]
    d = solve_json(THREE, "--object-twist", csv(V))
    M = matrices(THREE)
    G, J_h = M["G"], M["J_h"]
    assert G is not None and J_h is not None
    b = G.T @ np.array(V)
    x = np.linalg.lstsq(J_h, b, rcond=None)[0]
    assert d["residual"] == pytest.approx(np.linalg.norm(J_h @ x - b), rel=1e-6)
    assert d["feasible"] is (d["residual"] <= d["threshold"])
    np.testing.assert_allclose(d["theta_dot"], x, atol=1e-9)
    zero = solve_json(THREE, "--joint-velocities", csv(np.zeros(9)))
    assert zero["feasible"] and zero["violated_contacts"] == []


def test_point_contacts_object_mode() -> None:
    d = solve_json(CLASSIC, "--object-twist", "0,0,0.01,0,0,0")
    check_keys(d, 2, 3)
    assert d["mode"] == "object"
    assert d["contact_rates"] == [None, None] and d["contact_velocity"] == [None, None]
    assert d["V_tilde"] is None and any("point contacts" in n for n in d["notes"])
    M = matrices(CLASSIC)
    G, J_h = M["G"], M["J_h"]
    assert G is not None and J_h is not None
    np.testing.assert_allclose(d["theta_dot"], np.linalg.pinv(J_h) @ G.T @ [0, 0, 0.01, 0, 0, 0],
                               atol=1e-9)


def test_text_report() -> None:
    r = runner.invoke(app, ["solve", str(PAPER), "--object-twist", csv(CCW)])
    assert r.exit_code == 0 and r.stderr == ""
    out = r.stdout
    out.encode("ascii")
    for text in ("mode            object", "feasible        yes", "unique          no",
                 "4 internal motions", "right   6..11    (-0.866025, -1.442308,  0.000000,  "
                 "0.000000,  0.000000, -0.288462)", "object frame (body)", "palm frame",
                 "eta_dot = (du_o, dv_o, du_f, dv_f, dpsi)", "V_c = (v_x, v_y, v_z, w_x, w_y, w_z)",
                 "( 0.000000,  0.000000,  0.000000, -1.288462,  0.000000,  0.000000)",
                 "contact point velocity (palm frame)"):
        assert text in out, text
    fw = runner.invoke(app, ["solve", str(PAPER), "--joint-velocities", csv(np.zeros(12))])
    assert "mode            forward" in fw.stdout and "mode changes    none" in fw.stdout
    assert "V~_oc is unique" in fw.stdout


def test_python_api_names_its_arguments() -> None:
    b = build_scenario(load_scenario(PAPER))
    with pytest.raises(MotionInputError, match=r"object_twist: got 2 numbers, expected 6") as e:
        solve_motion(b, object_twist=[1, 2])
    assert (e.value.received, e.value.expected) == (2, 6)
    assert solve_motion(b, object_twist=CCW).mode == "object"


# ------------------------------------------------------------------ malformed input

TWELVE = ",".join(["0"] * 12)
BAD: list[tuple[str, Path, list[str], list[str]]] = [
    ("short twist", PAPER, ["--object-twist", "1,2,3"],
     ["--object-twist: got 3 numbers, expected 6"]),
    ("long twist", PAPER, ["--object-twist", "1,2,3,4,5,6,7"],
     ["--object-twist: got 7 numbers, expected 6"]),
    ("empty twist", PAPER, ["--object-twist", ""], ["--object-twist: got 0 numbers, expected 6"]),
    ("unparsable twist", PAPER, ["--object-twist", "0,-1,zero,0,0,1"],
     ["--object-twist: cannot read 'zero' (item 3 of 6"]),
    ("trailing comma", PAPER, ["--object-twist", "0,-1,0,0,0,1,"],
     ["--object-twist: cannot read '' (item 7 of 7"]),
    ("not finite", PAPER, ["--object-twist", "0,-1,0,0,0,inf"],
     ["--object-twist: every number must be finite", "inf"]),
    ("wrong rate count", PAPER, ["--object-twist", csv(CCW), "--contact-rates", "1,2,3"],
     ["--contact-rates: got 3 numbers, expected 4", "pure_rolling: du_o, dv_o"]),
    ("rates alone, wrong count", PAPER, ["--contact-rates", "1"],
     ["--contact-rates: got 1 number, expected 4"]),
    ("wrong joint count", PAPER, ["--joint-velocities", "1,2,3"],
     ["--joint-velocities: got 3 numbers, expected 12", "'left' free: 6"]),
    ("twist and joints", PAPER, ["--object-twist", csv(CCW), "--joint-velocities", TWELVE],
     ["--joint-velocities", "not both", "--object-twist"]),
    ("rates and joints", PAPER, ["--contact-rates", "0,0,0,0", "--joint-velocities", TWELVE],
     ["--joint-velocities", "not both", "--contact-rates"]),
    ("nothing", PAPER, [], ["give --object-twist"]),
    ("point contacts with rates", CLASSIC, ["--contact-rates", "1,2,3,4,5"],
     ["--contact-rates: got 5 numbers, expected 0", "point contacts"]),
    ("point contacts forward", CLASSIC, ["--joint-velocities", "0,0,0"],
     ["--joint-velocities", "needs J_oc", "point contacts"]),
    ("wrong weight count", PAPER, ["--object-twist", csv(CCW), "--weights", "1,2"],
     ["--weights: got 2 numbers, expected 12"]),
    ("zero weight", PAPER, ["--object-twist", csv(CCW), "--weights", ",".join(["1"] * 11 + ["0"])],
     ["--weights: every weight must be positive", "position 12 of 12"]),
    ("weights in forward", PAPER, ["--joint-velocities", TWELVE, "--weights", TWELVE],
     ["--weights", "do not apply to --joint-velocities"]),
    ("bad rank tol", PAPER, ["--object-twist", csv(CCW), "--rank-tol", "0"],
     ["--rank-tol must be positive"]),
    ("missing scenario", EXAMPLES / "nope.yaml", ["--object-twist", csv(CCW)],
     ["scenario file not found", "nope.yaml"]),
]


@pytest.mark.parametrize(("path", "args", "fragments"), [b[1:] for b in BAD],
                         ids=[b[0] for b in BAD])
def test_malformed_input_gives_one_error_line(path: Path, args: list[str],
                                              fragments: list[str]) -> None:
    for extra in ([], ["--json"]):
        r = runner.invoke(app, ["solve", str(path), *args, *extra])
        assert r.exit_code == EXIT_SCENARIO_ERROR, r.output
        assert r.stdout == ""
        assert_one_error_line(r.stderr, *fragments)


def test_bad_scenario_names_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(PAPER.read_text().replace("model: pure_rolling", "model: glued", 1))
    r = runner.invoke(app, ["solve", str(bad), "--object-twist", csv(CCW)])
    assert r.exit_code == EXIT_SCENARIO_ERROR
    assert_one_error_line(r.stderr, str(bad), "unknown contact model 'glued'")


def test_traceback_option_reraises() -> None:
    r = runner.invoke(app, ["solve", str(PAPER), "--object-twist", "1,2", "--traceback"])
    assert r.exit_code != 0 and isinstance(r.exception, MotionInputError)


# ------------------------------------------------------------------ real processes

def run(*args: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONIOENCODING="utf-8")
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=60,
                          cwd=ROOT, env=env, check=False)


def test_python_m_dexkin_solve_paper_signs() -> None:
    """The paper's printed fingertip twist with counter-clockwise rotation (docs/cli.md)."""
    p = run("-m", "dexkin", "solve", "examples/paper_section3.yaml", "--object-twist",
            "0,-1,0,0,0,1", "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["fingers"][1]["name"] == "right"
    np.testing.assert_allclose(d["fingers"][1]["theta_dot"],
                               [-0.8660, -1.4423, 0, 0, 0, -0.2885], atol=1e-4)
    np.testing.assert_allclose(d["fingers"][0]["theta_dot"], 0, atol=1e-12)
    np.testing.assert_allclose([c[3] for c in d["contact_velocity"]], [-1, -1.2885], atol=1e-4)
    p = run("-m", "dexkin", "solve", "examples/paper_section3.yaml", "--object-twist", "1,2")
    assert p.returncode == 2 and p.stdout == ""
    assert_one_error_line(p.stderr, "--object-twist: got 2 numbers, expected 6")


def _numbers_after(out: str, label: str) -> list[float]:
    line = next(ln for ln in out.splitlines() if label in ln)
    tail = line.split(label, 1)[1]
    return [float(x) for x in tail.replace("(", " ").replace(")", " ").replace(",", " ").split()
            if x.lstrip("+-").replace(".", "", 1).isdigit()]


def test_paper_section3_script() -> None:
    p = run(str(EXAMPLES / "paper_section3.py"))
    assert p.returncode == 0, p.stderr
    out = p.stdout
    np.testing.assert_allclose(_numbers_after(out, "fingertip 1 (left) |twist|"), [0] * 6)
    np.testing.assert_allclose(_numbers_after(out, "fingertip 2 (right) |twist|"),
                               [0.8660, 1.4423, 0, 0, 0, 0.2885], atol=1e-4)
    np.testing.assert_allclose(_numbers_after(out, "rolling rates |w_x|")[:2], [1, 1.2885],
                               atol=1e-4)
    assert "75/52 = 1.4423, 15/52 = 0.2885" in out and "67/52 = 1.2885" in out
    ccw, cw = out.split("counter-clockwise about +Z:")[1].split("clockwise about +Z:")
    np.testing.assert_allclose(_numbers_after(ccw, "fingertip 2 twist"),
                               [-0.8660, -1.4423, 0, 0, 0, -0.2885], atol=1e-4)
    np.testing.assert_allclose(_numbers_after(cw, "fingertip 2 twist"),
                               [0.8660, 1.4423, 0, 0, 0, 0.2885], atol=1e-4)
    np.testing.assert_allclose(_numbers_after(ccw, "rolling rates w_x"), [-1, -1.2885], atol=1e-4)
    np.testing.assert_allclose(_numbers_after(cw, "rolling rates w_x"), [1, 1.2885], atol=1e-4)
    # The angle between the contacts: d/dt = ±5/104; clockwise brings them together.
    rate_ccw = _numbers_after(ccw, "d/dt angle between the contacts =")[0]
    rate_cw = _numbers_after(cw, "d/dt angle between the contacts =")[0]
    assert rate_ccw == pytest.approx(5 / 104, abs=1e-6)
    assert rate_cw == pytest.approx(-5 / 104, abs=1e-6)
    assert "the contacts approach" in cw and "the contacts separate" in ccw
    assert _numbers_after(cw, "(first order):")[0] < 120 < _numbers_after(ccw, "(first order):")[0]
    assert "the paper prints +1, +1.2885" in out


def test_paper_section3_angle_rate_by_finite_differences() -> None:
    """The script's d/dt of the angle, checked by stepping α_o along η̇ on the sphere."""
    d = solve_json(PAPER, "--object-twist", csv([-x for x in CCW]))
    b = build_scenario(load_scenario(PAPER))
    eta, rates = b.state.eta, np.array(d["contact_rates"])
    surf = b.grasp.object_surface
    assert surf is not None

    def angle(h: float) -> float:
        p = [surf.point(eta[k, :2] + h * rates[k, :2]) for k in range(2)]
        return float(np.arccos(p[0] @ p[1] / np.linalg.norm(p[0]) / np.linalg.norm(p[1])))

    h = 1e-6
    assert (angle(h) - angle(-h)) / (2 * h) == pytest.approx(-5 / 104, rel=1e-6)


def test_help_lists_the_commands_and_options() -> None:
    r = runner.invoke(app, ["--help"])
    assert r.exit_code == 0
    for cmd in ("analyze", "solve", "simulate"):
        assert cmd in r.stdout
    r = runner.invoke(app, ["solve", "--help"])
    for opt in ("--object-twist", "--contact-rates", "--joint-velocities", "--weights", "--json"):
        assert opt in r.stdout
    r = runner.invoke(app, ["simulate", "--help"])
    for opt in ("--duration", "--steps", "--out", "--force", "--format", "--progress"):
        assert opt in r.stdout


def test_point_contacts_text_report() -> None:
    r = runner.invoke(app, ["solve", str(CLASSIC), "--object-twist", "0,0,0.01,0,0,0"])
    assert r.exit_code == 0
    assert "undefined (point contact)" in r.stdout and "note: contacts 0, 1 are point" in r.stdout
    r.stdout.encode("ascii")
