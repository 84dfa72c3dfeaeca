"""`dexkin analyze`: force closure, margin, quality; --cone, --edges; --controllability."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from dexkin.app import build_scenario
from dexkin.cli import EXIT_SCENARIO_ERROR, app
from dexkin.io import load_scenario
from dexkin.stability import DEFAULT_MEASURES, force_closure, quality

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PAPER = EXAMPLES / "paper_section3.yaml"
CLASSIC = EXAMPLES / "classic_point_contacts.yaml"
runner = CliRunner()


def analyze_json(*args: str) -> dict:
    r = runner.invoke(app, ["analyze", *args, "--json"])
    assert r.exit_code == 0, r.stderr
    return json.loads(r.stdout)


def assert_one_error_line(result, *fragments: str) -> None:
    assert result.exit_code == EXIT_SCENARIO_ERROR
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    for f in fragments:
        assert f in lines[0], (f, lines[0])


def moved_copy(tmp_path: Path, v_o: float) -> Path:
    """paper_section3.yaml with the second contact at alpha_o = (0, v_o)."""
    data = yaml.safe_load(PAPER.read_text())
    data["contacts"][1]["eta"]["alpha_o"] = [0.0, v_o]
    path = tmp_path / f"moved_{v_o}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_json_equals_the_library() -> None:
    d = analyze_json(str(PAPER))
    kin = build_scenario(load_scenario(PAPER)).kinematics()
    fc, q = force_closure(kin), quality(kin)
    assert d["force_closure"] is bool(fc.force_closure)
    assert d["force_closure_margin"] == float(fc.margin)
    assert {k: d["quality"][k] for k in DEFAULT_MEASURES} == {k: float(q[k]) for k in q}
    assert d["quality"]["epsilon"] == float(q["epsilon_l1"])
    assert set(d["stability"]) >= {"on_boundary", "rank_G", "dim_hyperstatic", "cone",
                                   "n_edges", "length", "method"}
    assert d["stability"]["dim_hyperstatic"] == int(fc.dim_hyperstatic)


def exact_copy(tmp_path: Path) -> Path:
    """paper_section3.yaml with μ = tan 30° and the second contact at 2π/3 to full precision
    (the shipped file gives them to 7 digits, as the issue wrote it)."""
    data = yaml.safe_load(PAPER.read_text())
    data["contacts"][1]["eta"]["alpha_o"] = [0.0, 2 * np.pi / 3]
    for c in data["contacts"]:
        c["friction"]["mu"] = float(np.tan(np.pi / 6))
    path = tmp_path / "exact.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_the_shipped_paper_grasp_is_within_its_rounding_of_the_boundary() -> None:
    """μ = tan 30° to double precision, the second longitude 2π/3 to 7 digits (2.4e-9 short):
    on the boundary within the tolerance, not force closure (issue 13 item 14; the file used to
    give μ = 0.5773503, 3e-8 above tan 30°, which made it force closure by ~1e-8)."""
    d = analyze_json(str(PAPER))
    assert abs(d["internal_force_depth"]) < 1e-9 and d["force_closure_margin"] <= 0
    assert d["stability"]["on_boundary"] is True and d["force_closure"] is False


def test_the_paper_grasp_is_on_the_boundary(tmp_path: Path) -> None:
    exact = exact_copy(tmp_path)
    d = analyze_json(str(exact))
    assert abs(d["force_closure_margin"]) <= 1e-9
    assert d["stability"]["on_boundary"] is True
    text = runner.invoke(app, ["analyze", str(exact)]).stdout
    fc = [ln for ln in text.splitlines() if ln.startswith("force closure")]
    assert len(fc) == 1 and "on the boundary" in fc[0] and "margin" in fc[0]
    ql = [ln for ln in text.splitlines() if ln.startswith("quality")]
    assert len(ql) == 1 and all(m in ql[0] for m in ("epsilon_l1", "sigma_min", "margin"))
    text.encode("ascii")


@pytest.mark.parametrize(("v_o", "inside"), [(2.2, True), (1.9, False)])
def test_contacts_further_apart_are_force_closure(tmp_path: Path, v_o: float,
                                                  inside: bool) -> None:
    d = analyze_json(str(moved_copy(tmp_path, v_o)))
    assert (d["force_closure_margin"] > 0) is inside
    assert d["force_closure"] is inside
    assert d["stability"]["on_boundary"] is False


def test_cone_and_edges_options() -> None:
    kin = build_scenario(load_scenario(PAPER)).kinematics()
    d = analyze_json(str(PAPER), "--cone", "exact", "--edges", "12")
    assert d["stability"]["cone"] == "exact" and d["stability"]["n_edges"] == 12
    assert d["force_closure_margin"] == float(force_closure(kin, cone="exact",
                                                            n_edges=12).margin)
    assert d["quality"]["epsilon_l1"] == float(quality(kin, n_edges=12)["epsilon_l1"])


@pytest.mark.parametrize("name", ["three_finger_sphere.yaml", "four_finger_ellipsoid.yaml"])
def test_examples_report_stability_when_they_have_friction(name: str) -> None:
    scn = load_scenario(EXAMPLES / name)
    d = analyze_json(str(EXAMPLES / name))
    if all(c.friction is not None for c in scn.contacts):
        assert isinstance(d["force_closure"], bool)
        assert d["quality"]["sigma_min"] > 0
    else:
        assert d["force_closure"] is None
        assert any("no friction" in n for n in d["notes"])


def test_point_contacts_without_friction_report_null() -> None:
    d = analyze_json(str(CLASSIC))
    assert d["force_closure"] is d["force_closure_margin"] is d["quality"] is None
    assert sum("no friction" in n for n in d["notes"]) == 1


def test_controllability_of_the_paper_grasp() -> None:
    d = analyze_json(str(PAPER), "--controllability")
    c = d["controllability"]
    assert c["rank"] == 16 and c["dimension"] == 16 and c["controllable"] is True
    assert set(c) >= {"system", "rank", "dimension", "ambient", "controllable",
                      "rank_by_depth", "unreachable_directions"}
    assert c["system"] == "eq25" and c["unreachable_directions"] == []


def test_controllability_of_point_contacts_is_a_note() -> None:
    r = runner.invoke(app, ["analyze", str(CLASSIC), "--controllability"])
    assert r.exit_code == 0, r.stderr
    assert "controllable    not reported" in r.stdout


@pytest.mark.parametrize(("args", "fragments"), [
    (["--cone", "round"], ["--cone: unknown value 'round'", "linearized, exact"]),
    (["--edges", "2"], ["--edges must be an integer >= 3; got 2"]),
    (["--edges", "many"], ["--edges: cannot read 'many' as an integer"]),
    (["--controllability", "--depth", "0"], ["--depth must be an integer >= 1"]),
    (["--controllability", "--depth", "1.5"], ["--depth: cannot read '1.5'"]),
    (["--controllability", "--system", "eq27"], ["--system: unknown value 'eq27'", "eq25, eq26"]),
])
def test_malformed_options_give_one_line(args: list[str], fragments: list[str]) -> None:
    assert_one_error_line(runner.invoke(app, ["analyze", str(PAPER), *args]), *fragments)


def test_a_bad_scenario_still_exits_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(PAPER.read_text().replace("radius: 1.0", "radius: -1"))
    assert_one_error_line(runner.invoke(app, ["analyze", str(bad)]), "object.surface.radius")
