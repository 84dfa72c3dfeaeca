"""plan_command (what `dexkin plan` runs): goal files, the plan file, summaries, errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dexkin.app.plan import GoalFileError, load_goal, plan_command, summarize
from dexkin.exceptions import DexkinError
from dexkin.planning import Plan
from helpers import PLAN_GOAL as GOAL
from helpers import PLAN_SCENARIO as SCENARIO


@pytest.fixture
def files(tmp_path):
    s = tmp_path / "scn.yaml"
    s.write_text(SCENARIO)
    g = tmp_path / "goal.yaml"
    g.write_text(GOAL)
    return s, g, tmp_path / "plan.npz"


def test_plan_command_writes_a_verified_plan(files) -> None:
    s, g, out = files
    out.write_text("old")
    with pytest.raises(DexkinError, match="exists; refusing to overwrite it"):
        plan_command(s, g, out)  # refused before planning
    assert out.read_text() == "old"
    res = plan_command(s, g, out, as_json=True, force=True)
    assert res.success
    data = json.loads(res.text)
    assert data["verification"]["success"] and data["planner"] == "manipulable"
    assert data["verification"]["contact_errors"][1] is None
    back = Plan.load(out)
    assert back.planner == "manipulable" and np.allclose(back.goal.contacts[0], [0.3, 0.2])
    text = summarize(back, res.verification, res.path)
    assert "verification (2x steps, independent run): success" in text
    assert "contact 0: alpha_o error" in text and "contact 1" not in text


@pytest.mark.parametrize(("text", "match"), [
    ("contacts:\n  - {alpha_o: [0.3]}\n", r"goal.yaml: contacts\[0\]\.alpha_o: expected 2"),
    ("object_pose: {position: [0, 0, 0]}\ntolerence: {angle: 1}\n",
     r"tolerence: unknown key \(did you mean 'tolerance'\?\)"),
    ("contacts: [null]\n", "a goal needs object_pose or at least one contacts entry"),
    ("contacts:\n  - {}\n", r"contacts\[0\]: give alpha_o and/or alpha_f"),
    ("object_pose: {position: [0, 0, 0]}\nplanner: fastest\n",
     "planner: unknown planner 'fastest'; expected one of auto"),
    ("object_pose: {position: [0, 0, 0]}\ntolerance: {angle: -1}\n",
     r"tolerance\.angle: Input should be greater than 0"),
    ("object_pose: [1, 2\n", "invalid YAML at line"),
    ("- 1\n", "a goal must be a mapping"),
])
def test_goal_file_errors_are_one_line_naming_the_key(tmp_path, text, match) -> None:
    p = tmp_path / "goal.yaml"
    p.write_text(text)
    with pytest.raises(GoalFileError, match=match) as info:
        load_goal(p)
    assert "\n" not in str(info.value)


def test_goal_contact_count_must_match_the_scenario(files) -> None:
    s, g, out = files
    g.write_text("contacts:\n  - {alpha_o: [0.3, 0.2]}\n")
    with pytest.raises(GoalFileError, match=r"contacts: needs one entry per scenario contact "
                                            r"\(2; null = free\); got 1"):
        plan_command(s, g, out)
    assert not out.exists()


def test_missing_goal_file(tmp_path) -> None:
    with pytest.raises(GoalFileError, match="goal file not found"):
        load_goal(tmp_path / "nope.yaml")
