"""`analyze` reports force closure, its margin and quality (with friction), and controllability."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from dexkin.app import analyze, build_scenario
from dexkin.exceptions import DexkinError
from dexkin.io import load_scenario, scenario_from_dict
from dexkin.stability import DEFAULT_MEASURES, force_closure, quality

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PAPER = EXAMPLES / "paper_section3.yaml"


def paper_data(v_o: float | None = None) -> dict:
    """The Section 3 scenario as a mapping, the second contact's longitude optionally moved."""
    data = yaml.safe_load(PAPER.read_text())
    if v_o is not None:
        data["contacts"][1]["eta"]["alpha_o"] = [0.0, v_o]
    return data


def built_of(data: dict):
    return build_scenario(scenario_from_dict(data))


def test_paper_example_is_as_the_issue_wrote_it() -> None:
    """μ = tan 30° to double precision (issue 13 item 14: it was 0.5773503, 3e-8 above) and
    the second contact at 2.0943951 (2π/3 to 7 digits)."""
    scn = load_scenario(PAPER)
    assert all(c.friction is not None and c.friction.mu == math.tan(math.pi / 6)
               for c in scn.contacts)
    eta = scn.contacts[1].eta
    assert eta is not None and eta.alpha_o[1] == 2.0943951


def test_values_equal_the_library_called_directly() -> None:
    built = build_scenario(load_scenario(PAPER))
    r = analyze(built)
    kin = built.kinematics()
    fc = force_closure(kin)
    q = quality(kin)
    d = r.as_dict()
    assert d["force_closure"] is bool(fc.force_closure)
    assert d["force_closure_margin"] == float(fc.margin)
    assert list(d["quality"]) == ["epsilon", *DEFAULT_MEASURES]
    for name in DEFAULT_MEASURES:
        assert d["quality"][name] == float(q[name]), name
    assert d["quality"]["epsilon"] == d["quality"]["epsilon_l1"]
    assert d["stability"] == {"on_boundary": bool(fc.on_boundary), "rank_G": int(fc.rank_G),
                              "dim_hyperstatic": int(fc.dim_hyperstatic), "cone": "linearized",
                              "n_edges": 8, "length": float(fc.length), "method": "linearized",
                              "tol": fc.tol}
    assert d["controllability"] is None
    json.dumps(d, allow_nan=False)


def test_exact_cones_and_edge_count_are_passed_on() -> None:
    built = build_scenario(load_scenario(PAPER))
    kin = built.kinematics()
    for cone, n in (("exact", 8), ("linearized", 6)):
        d = analyze(built, cone=cone, n_edges=n).as_dict()
        assert d["force_closure_margin"] == float(force_closure(kin, cone=cone, n_edges=n).margin)
        assert d["quality"]["epsilon_l1"] == float(quality(kin, n_edges=n)["epsilon_l1"])
        assert d["stability"]["cone"] == d["stability"]["method"] == cone
        assert d["stability"]["n_edges"] == n
    # docs/stability.md §6: with 6 edges the chord's direction is no edge, and the margin < 0
    assert analyze(built, n_edges=6).as_dict()["force_closure_margin"] == pytest.approx(
        -0.035, abs=1e-3)


def test_the_paper_grasp_is_on_the_boundary() -> None:
    data = paper_data(2 * np.pi / 3)
    for c in data["contacts"]:
        c["friction"]["mu"] = float(np.tan(np.pi / 6))
    d = analyze(built_of(data)).as_dict()
    assert abs(d["force_closure_margin"]) <= 1e-9
    assert d["stability"]["on_boundary"] is True
    assert d["force_closure"] is False  # the boundary is not force closure
    assert d["stability"]["rank_G"] == 6


@pytest.mark.parametrize(("v_o", "sign"), [(2.2, 1), (1.9, -1)])
def test_moving_the_second_contact_crosses_the_boundary(v_o: float, sign: int) -> None:
    d = analyze(built_of(paper_data(v_o))).as_dict()
    assert sign * d["force_closure_margin"] > 1e-3
    assert d["force_closure"] is (sign > 0)
    assert d["stability"]["on_boundary"] is False
    # quality agrees: epsilon is positive exactly for force closure
    assert sign * d["quality"]["epsilon"] > 0


@pytest.mark.parametrize("name", ["three_finger_sphere.yaml", "four_finger_ellipsoid.yaml"])
def test_examples_with_friction_report_stability(name: str) -> None:
    built = build_scenario(load_scenario(EXAMPLES / name))
    assert all(c.friction is not None for c in built.grasp.contacts)
    r = analyze(built)
    kin = built.kinematics()
    assert r.force_closure is not None and r.quality is not None
    assert float(r.force_closure.margin) == float(force_closure(kin).margin)
    q = quality(kin)
    assert {k: float(v) for k, v in r.quality.items()} == {k: float(v) for k, v in q.items()}
    assert not any("friction" in n for n in r.notes)
    text = r.as_text()
    assert "force closure   " in text and "quality         epsilon_l1 " in text


def test_missing_friction_gives_one_note_and_nulls() -> None:
    data = paper_data()
    del data["contacts"][1]["friction"]
    r = analyze(built_of(data))
    d = r.as_dict()
    for key in ("force_closure", "force_closure_margin", "quality", "stability"):
        assert d[key] is None, key
    notes = [n for n in d["notes"] if "friction" in n]
    assert len(notes) == 1 and "contact 1 " in notes[0] and "has no friction" in notes[0]
    assert "force closure   not reported" in r.as_text()


def test_classic_point_contacts_without_friction_say_so() -> None:
    d = analyze(build_scenario(load_scenario(EXAMPLES / "classic_point_contacts.yaml"))).as_dict()
    assert d["force_closure"] is None and d["quality"] is None
    assert "point contacts" in d["notes"][0]  # the J_oc note stays first
    assert any("contacts 0 " in n and "have no friction" in n for n in d["notes"])


def test_point_contacts_with_friction_work() -> None:
    data = yaml.safe_load((EXAMPLES / "classic_point_contacts.yaml").read_text())
    for c in data["contacts"]:
        c["friction"] = {"mu": 0.5, "torsional": 0.01}
    built = built_of(data)
    d = analyze(built).as_dict()
    assert d["matrices"]["J_oc"] is None
    assert d["force_closure_margin"] == float(force_closure(built.kinematics()).margin)
    assert d["quality"]["sigma_min"] == float(quality(built.kinematics())["sigma_min"])


def test_a_contact_model_without_friction_model_is_a_note() -> None:
    data = paper_data()
    data["contacts"][1]["model"] = "sliding"  # transmits f_z, t_x, t_y: no friction model
    r = analyze(built_of(data))
    assert r.force_closure is None and r.quality is None
    assert any("not reported" in n and "sliding" in n for n in r.notes)


def test_an_infinite_margin_is_null_with_a_note() -> None:
    data = paper_data()
    del data["contacts"][1]
    del data["fingers"][1]
    d = analyze(built_of(data)).as_dict()  # one contact: no internal force
    assert d["force_closure"] is False and d["force_closure_margin"] is None
    assert d["quality"]["margin"] is None
    assert any("-inf" in n for n in d["notes"])
    json.dumps(d, allow_nan=False)


def test_bad_options_raise() -> None:
    built = build_scenario(load_scenario(PAPER))
    for kwargs, match in (({"cone": "round"}, "cone must be one of"),
                          ({"n_edges": 2}, "n_edges must be an integer >= 3"),
                          ({"depth": 0}, "depth must be an integer >= 1"),
                          ({"system": "eq27"}, "system must be one of")):
        with pytest.raises(DexkinError, match=match):
            analyze(built, **kwargs)


def test_controllability_of_the_paper_grasp() -> None:
    built = build_scenario(load_scenario(PAPER))
    r = analyze(built, controllability=True)
    c = r.as_dict()["controllability"]
    assert c["rank"] == 16 == c["dimension"] == c["ambient"]
    assert c["controllable"] is True and c["system"] == "eq25" and c["depth"] == 3
    assert c["rank_by_depth"][-1] == 16 and len(c["rank_by_depth"]) == 3
    assert c["unreachable_directions"] == []
    line = [ln for ln in r.as_text().splitlines() if ln.startswith("controllable")]
    assert len(line) == 1 and "rank 16 = dimension 16" in line[0]


def test_controllability_with_a_shallow_depth_lists_unreachable_directions() -> None:
    built = build_scenario(load_scenario(PAPER))
    c = analyze(built, controllability=True, depth=2, system="eq26").as_dict()["controllability"]
    assert c["system"] == "eq26" and c["controllable"] is False
    assert c["rank"] < c["dimension"]
    U = np.array(c["unreachable_directions"])
    assert U.shape == (c["dimension"] - c["rank"], 6 + 5 * 2)
    np.testing.assert_allclose(U @ U.T, np.eye(len(U)), atol=1e-9)  # orthonormal directions


def test_controllability_of_point_contacts_is_a_note() -> None:
    r = analyze(build_scenario(load_scenario(EXAMPLES / "classic_point_contacts.yaml")),
                controllability=True)
    assert r.controllability is None and r.as_dict()["controllability"] is None
    assert any(n.startswith("controllability") and "point contacts" in n for n in r.notes)
    assert "controllable    not reported" in r.as_text()
