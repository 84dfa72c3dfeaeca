"""`dexkin analyze` with a compliance block: the JSON keys, and bad blocks as one line, status 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from dexkin.cli import EXIT_SCENARIO_ERROR, app

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
EXAMPLE = EXAMPLES / "compliance_three_finger_sphere.yaml"
URDF = (EXAMPLES.parent / "src" / "dexkin" / "data" / "hands" / "three_finger.urdf").as_posix()
runner = CliRunner()


def assert_one_error_line(stderr: str, *fragments: str) -> None:
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("error: "), stderr
    for f in fragments:
        assert f in lines[0], (f, lines[0])


def test_json_has_the_compliance_and_synergies_keys() -> None:
    r = runner.invoke(app, ["analyze", str(EXAMPLE), "--json"])
    assert r.exit_code == 0, r.stderr
    d = json.loads(r.stdout)
    assert set(d["compliance"]) == {"object_stiffness", "synergy_matrix", "rigid_body_motions",
                                    "synergy_response", "external_wrench_response"}
    assert set(d["synergies"]) == {"kinematic_manipulability", "force_manipulability"}
    assert len(d["compliance"]["object_stiffness"]) == 6
    assert all(len(row) == 6 for row in d["compliance"]["object_stiffness"])


def test_json_has_the_loaded_stiffness_with_a_preload(tmp_path: Path) -> None:
    text = EXAMPLE.read_text().replace("../src/dexkin/data/hands/three_finger.urdf", URDF)
    path = tmp_path / "preload.yaml"
    path.write_text(text + "  contact_preload: [0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0]\n")
    r = runner.invoke(app, ["analyze", str(path), "--json"])
    assert r.exit_code == 0, r.stderr
    loaded = json.loads(r.stdout)["compliance"]["loaded_stiffness"]
    assert set(loaded) == {"geometric", "total", "symmetric_eigenvalues", "positive_definite"}
    for key in ("geometric", "total"):
        assert len(loaded[key]) == 6 and all(len(row) == 6 for row in loaded[key])
    assert loaded["positive_definite"] is True
    response = json.loads(r.stdout)["compliance"]["loaded_response"]
    assert set(response) == {"synergy_response", "external_wrench_response"}
    assert set(response["synergy_response"]) == {"object_displacement", "contact_force_change",
                                                 "joint_displacement"}
    assert set(response["external_wrench_response"]) == {"object_displacement"}
    r = runner.invoke(app, ["analyze", str(path)])
    assert r.exit_code == 0, r.stderr
    assert "    positive definite: stable under the preload" in r.stdout


# (replaced text of the example, fragments of the error line)
BAD = [
    ("joint_stiffness: 2.0", "joint_stiffness: [2.0, 2.0]",
     ["compliance.joint_stiffness: needs one number, or one per joint (9); got 2"]),
    ("joint_stiffness: 2.0", "joint_stiffness: -2.0",
     ["compliance.joint_stiffness: Input should be greater than 0; got -2.0"]),
    ("joint_stiffness: 2.0", "joint_stiffness: soft",
     ["compliance.joint_stiffness: Input should be a valid number"]),
    ("joint_stiffness: 2.0", "joint_stifness: 2.0",
     ["compliance.joint_stifness: unknown key (did you mean 'joint_stiffness'?)"]),
    ("    - [800, 800, 1500, 0.01]\n", "    - [800, 800, 1500]\n",
     ["compliance.contact_stiffness[0]: contact 0 (soft_finger) transmits 4 wrench components"]),
    ("      - [0, 1, 1]\n", "      - [0, 1]\n",
     ["compliance.synergies.matrix[2]: every row needs the 3 columns of row 0 (one per "
      "synergy); got 2"]),
    ("      - [1, 0, 0]\n", "", ["compliance.synergies.matrix: needs one row per joint (9); "
                                 "got 8 rows"]),
    ("stiffness: [5.0, 5.0, 5.0]", "stiffness: [5.0, 5.0]",
     ["compliance.synergies.stiffness: needs one number, or one per synergy (3"]),
    ("synergy_reference: [0, 0.02, 0]", "synergy_reference: [0, 0.02]",
     ["compliance.synergy_reference: needs one value per synergy (3"]),
    ("external_wrench: [0, 0, -0.5, 0, 0, 0]",
     "external_wrench: [0, 0, -0.5, 0, 0, 0]\n  contact_preload: [0, 0, 1, 0]",
     ["compliance.contact_preload: needs one value per row of the grasp map (12: ", "got 4"]),
    ("external_wrench: [0, 0, -0.5, 0, 0, 0]",
     "external_wrench: [0, 0, -0.5, 0, 0, 0]\n  contact_preload: [0, 0, 1, 0, 0, 0, one, 0, "
     "0, 0, 1, 0]", ["compliance.contact_preload[6]: Input should be a valid number"]),
]


@pytest.mark.parametrize(("old", "new", "fragments"), BAD, ids=[b[1][:30] for b in BAD])
def test_a_bad_block_is_one_error_line_and_status_2(tmp_path: Path, old: str, new: str,
                                                     fragments: list[str]) -> None:
    text = EXAMPLE.read_text().replace("../src/dexkin/data/hands/three_finger.urdf", URDF)
    assert old in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace(old, new, 1))
    for args in (["analyze", str(bad)], ["analyze", str(bad), "--json"]):
        r = runner.invoke(app, args)
        assert r.exit_code == EXIT_SCENARIO_ERROR, (r.stdout, r.stderr)
        assert r.stdout == ""
        assert_one_error_line(r.stderr, f"{bad}: ", *fragments)


SOFT = [800.0, 800.0, 1500.0, 0.01]
#: Extreme but schema-valid blocks for the paper's grasp (12 finger inputs): each analyses, or is
#: refused in one line with status 2 (never a traceback or status 1).
EXTREME = [
    {"contact_stiffness": [SOFT, SOFT], "joint_stiffness": 1e-300},
    {"contact_stiffness": [[5e-324] * 4, SOFT], "joint_stiffness": 1.0},
    {"contact_stiffness": [[1e9, 1e9, 1e9, 1e-9], SOFT], "joint_stiffness": 1e9},
    {"contact_stiffness": [SOFT, SOFT], "joint_stiffness": 1.0,
     "synergies": {"matrix": [[1e9]] * 12, "stiffness": 1.0}, "synergy_reference": [1e9]},
    {"contact_stiffness": [SOFT, SOFT], "joint_stiffness": 1.0,
     "synergies": {"matrix": [[1.0]] * 12, "stiffness": 1e-300}},
    {"contact_stiffness": [SOFT, SOFT], "joint_stiffness": 1.0,
     "synergies": {"matrix": [[0.0, 0.0]] * 12}, "synergy_reference": [1.0, 1.0],
     "external_wrench": [1e9] * 6},
    {"contact_stiffness": [SOFT, SOFT], "joint_stiffness": [1e-9] * 6 + [1e9] * 6},
]


@pytest.mark.parametrize("block", EXTREME, ids=[str(i) for i in range(len(EXTREME))])
def test_extreme_values_analyse_or_give_one_line(tmp_path: Path, block: dict) -> None:
    data = yaml.safe_load((EXAMPLES / "paper_section3.yaml").read_text())
    data["compliance"] = block
    path = tmp_path / "extreme.yaml"
    path.write_text(yaml.safe_dump(data))
    r = runner.invoke(app, ["analyze", str(path), "--json"])
    assert r.exit_code in (0, EXIT_SCENARIO_ERROR), (r.exit_code, r.stderr, r.exception)
    if r.exit_code == 0:
        json.loads(r.stdout, parse_constant=lambda c: pytest.fail(f"non-finite {c}"))
    else:
        assert_one_error_line(r.stderr, f"{path}: compliance")


def test_library_refusals_name_the_key(tmp_path: Path) -> None:
    data = yaml.safe_load((EXAMPLES / "paper_section3.yaml").read_text())
    data["compliance"] = {"contact_stiffness": [SOFT, SOFT], "joint_stiffness": 1.0,
                          "synergies": {"matrix": [[1.0, 0.0]] * 12,
                                        "stiffness": [1.0, 1e-300]}}
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(data))
    r = runner.invoke(app, ["analyze", str(path)])
    assert r.exit_code == EXIT_SCENARIO_ERROR
    assert_one_error_line(r.stderr, f"{path}: compliance.synergies.stiffness: ",
                          "positive definite")
    # One tiny synergy spring is a valid stiffness (its floor is relative), but its compliance
    # 1e300 next to the others' 1 leaves no digit of the inverse: refused with the reason.
    data["compliance"]["synergies"] = {"matrix": [[1.0]] * 12, "stiffness": 1e-300}
    path.write_text(yaml.safe_dump(data))
    r = runner.invoke(app, ["analyze", str(path)])
    assert r.exit_code == EXIT_SCENARIO_ERROR
    assert_one_error_line(r.stderr, f"{path}: compliance: ",
                          "cannot be inverted in double precision")
