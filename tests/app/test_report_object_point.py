"""The report of a contact placed by ``object_point``: its source and the point's distance."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml

from dexkin.app import analyze, build_scenario
from dexkin.io import load_scenario, scenario_from_dict

PAPER = Path(__file__).resolve().parents[2] / "examples" / "paper_section3.yaml"
POINT = [-1.0, -1.7320508, 0.0]


def by_point() -> dict:
    data = yaml.safe_load(PAPER.read_text())
    del data["contacts"][1]["eta"]["alpha_o"]
    data["contacts"][1]["object_point"] = POINT
    return data


def test_json_and_text_name_the_point_and_its_distance() -> None:
    r = analyze(build_scenario(scenario_from_dict(by_point())))
    c0, c1 = r.as_dict()["contacts"]
    assert c0["eta_source"] == "given" and "object_point" not in c0
    assert c1["eta_source"] == "object_point" and c1["object_point"] == POINT
    # the unit sphere: the distance of a point from it is |p| - 1
    assert math.isclose(c1["object_point_distance"], float(np.linalg.norm(POINT)) - 1.0,
                        rel_tol=0, abs_tol=1e-15)
    line = next(s for s in r.as_text().splitlines() if s.lstrip().startswith("1  ("))
    assert "object_point (distance 1)" in line


def test_reports_without_object_point_keep_their_keys() -> None:
    c = analyze(build_scenario(load_scenario(PAPER))).as_dict()["contacts"]
    assert [set(x) for x in c] == [set(c[0])] * 2 and "object_point_distance" not in c[0]
    assert [x["eta_source"] for x in c] == ["given", "given"]
