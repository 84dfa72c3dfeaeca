"""Hostile YAML in scenario and goal files (issue 13 #1b, #12): one-line errors, quickly.

Alias bombs, recursive aliases, deep nesting, unhashable keys, huge integers, Python tags.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest
import yaml

from dexkin.app import build_scenario
from dexkin.app.plan import GoalFileError, load_goal
from dexkin.io import ScenarioError, scenario_from_yaml
from dexkin.io.yaml_file import MAX_YAML_DEPTH, MAX_YAML_NODES

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

#: A valid scenario (written here, independent of the examples' exact numbers).
BASE = """\
object:
  surface: {type: sphere, radius: 1.0}
fingers:
  - {name: left, type: free, surface: {type: sphere, radius: 0.2}}
  - {name: right, type: free, surface: {type: sphere, radius: 0.2}}
contacts:
  - {finger: left, model: pure_rolling, eta: {alpha_o: [0, 0], alpha_f: [0, 0], psi: 0},
     friction: {mu: 0.5, torsional: 0.05}}
  - {finger: right, model: pure_rolling, eta: {alpha_o: [0, 2.0], alpha_f: [0, 0], psi: 0},
     friction: {mu: 0.5, torsional: 0.05}}
"""


def bomb(levels: int, fan: int = 9) -> str:
    """The classic alias bomb: level k is a list of ``fan`` aliases of level k-1."""
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    for k in range(1, levels + 1):
        lines.append(f"a{k}: &a{k} [{', '.join([f'*a{k - 1}'] * fan)}]")
    return "\n".join(lines) + "\n"


def scenario_error(text: str) -> str:
    with pytest.raises(ScenarioError) as info:
        build_scenario(scenario_from_yaml(text, source="bad.yaml"))
    msg = str(info.value)
    assert "\n" not in msg and len(msg) < 400, msg[:400]
    assert msg.startswith("bad.yaml: ")
    return msg


def test_the_alias_bomb_of_the_issue_is_refused_before_expansion() -> None:
    """9 levels of 9 aliases: 1.2 kB that expand to 9⁹ ≈ 3.9e8 values (44 s and 4.3 GB)."""
    text = BASE + bomb(9) + "name: *a9\n"
    assert len(text) < 2000
    t0 = time.process_time()
    msg = scenario_error(text)
    assert time.process_time() - t0 < 5.0
    assert f"more than {MAX_YAML_NODES:,} values" in msg and "aliases" in msg


def test_a_small_bomb_is_refused_by_the_count_not_the_schema() -> None:
    """5 levels (9⁵ · 9 ≈ 5.3e5 values): the old code expanded it and complained about the
    schema with a repr of the whole tree; the count refuses it with its line."""
    msg = scenario_error(BASE + bomb(5))
    assert f"more than {MAX_YAML_NODES:,} values" in msg and "line " in msg


def test_modest_aliases_still_work() -> None:
    text = BASE.replace("friction: {mu: 0.5, torsional: 0.05}}\n  - ",
                        "friction: &f {mu: 0.5, torsional: 0.05}}\n  - ", 1)
    text = text.replace("friction: {mu: 0.5, torsional: 0.05}}", "friction: *f}")
    assert "*f" in text and "&f" in text
    scn = scenario_from_yaml(text)
    assert [c.friction.mu for c in scn.contacts] == [0.5, 0.5]


def test_a_recursive_alias_is_refused() -> None:
    msg = scenario_error(BASE + "name: &r [1, *r]\n")
    assert "recursive" in msg


@pytest.mark.parametrize("depth", [MAX_YAML_DEPTH + 1, 900])
def test_deep_nesting_is_refused_without_recursion_error(depth: int) -> None:
    msg = scenario_error(BASE + "name: " + "[" * depth + "]" * depth + "\n")
    assert f"more than {MAX_YAML_DEPTH} levels" in msg


def test_nesting_below_the_bound_reaches_the_schema() -> None:
    depth = MAX_YAML_DEPTH - 2
    msg = scenario_error(BASE + "name: " + "[" * depth + "]" * depth + "\n")
    assert "name:" in msg and "levels" not in msg


@pytest.mark.parametrize("key", ["[1, 2]", "{a: 1}", "!!set {a, b}"])
def test_unhashable_keys_are_refused(key: str) -> None:
    msg = scenario_error(BASE + f"? {key}\n: 3\n")
    assert "a mapping key must be a plain value" in msg


def test_a_5001_digit_integer_is_refused() -> None:
    msg = scenario_error(BASE.replace("radius: 1.0}", "radius: " + "7" * 5001 + "}", 1))
    assert "an integer of 5001 digits" in msg


def test_a_long_but_bounded_integer_reaches_the_magnitude_check() -> None:
    msg = scenario_error(BASE.replace("radius: 1.0}", "radius: " + "7" * 90 + "}", 1))
    assert "object.surface.radius" in msg and "at most 1e+09" in msg


@pytest.mark.parametrize("tagged", [
    "!!python/object/apply:os.system ['touch {p}']",
    "!!python/object/new:os.system ['touch {p}']",
    "!!python/name:os.system",
    "!!python/module:os",
    "!custom {{a: 1}}",
])
def test_python_and_unknown_tags_are_refused(tmp_path: Path, tagged: str) -> None:
    canary = tmp_path / "pwned"
    msg = scenario_error(BASE + "name: " + tagged.format(p=canary) + "\n")
    assert "invalid YAML" in msg and "tag" in msg
    assert not canary.exists()


def test_error_messages_use_a_bounded_repr() -> None:
    """The message quotes a few dozen characters of a bad value, without walking all of it: a
    value sharing its lists (what aliases build) of 9⁸ ≈ 4.3e7 leaves is quoted at once."""
    from dexkin.io._messages import _short

    value: object = ["x"] * 9
    for _ in range(7):
        value = [value] * 9
    t0 = time.process_time()
    text = _short(value)
    assert time.process_time() - t0 < 0.5
    assert len(text) <= 60 and text.startswith("[[[")
    assert "int" in _short(10**5000)  # beyond Python's int-to-str limit: no ValueError
    nested = "[" + ", ".join(["[1, 2, [3, [4]]]"] * 300) + "]"
    msg = scenario_error(BASE.replace("radius: 1.0}", f"radius: {nested}}}", 1))
    assert "object.surface.radius" in msg


def test_scenario_text_longer_than_the_bound_is_refused() -> None:
    text = BASE + "# " + "x" * (1024 * 1024) + "\n"
    msg = scenario_error(text)
    assert "more than the 1,048,576 allowed" in msg


# --------------------------------------------------------------------------- goal files
GOAL = "object_pose: {position: [0.1, 0.0, 0.0]}\n"


def goal_error(tmp_path: Path, text: str) -> str:
    p = tmp_path / "goal.yaml"
    p.write_text(text)
    with pytest.raises(GoalFileError) as info:
        load_goal(p)
    msg = str(info.value)
    assert "\n" not in msg and len(msg) < 400 and msg.startswith(str(p))
    return msg


def test_goal_files_refuse_bombs_nesting_keys_and_tags(tmp_path: Path) -> None:
    t0 = time.process_time()
    assert "aliases" in goal_error(tmp_path, GOAL + bomb(9) + "planner: *a9\n")
    assert time.process_time() - t0 < 5.0
    assert "levels" in goal_error(tmp_path, GOAL + "planner: " + "[" * 900 + "]" * 900 + "\n")
    assert "plain value" in goal_error(tmp_path, GOAL + "? [1]\n: 2\n")
    assert "digits" in goal_error(tmp_path, GOAL + "planner: " + "1" * 5001 + "\n")
    assert "tag" in goal_error(tmp_path, GOAL + "planner: !!python/name:os.system\n")


def test_the_loader_is_a_safe_loader() -> None:
    from dexkin.io.yaml_file import _UniqueKeyLoader

    assert issubclass(_UniqueKeyLoader, yaml.SafeLoader)
    with pytest.raises(yaml.YAMLError):
        yaml.load("!!python/object/apply:os.getcwd []", Loader=_UniqueKeyLoader)


@pytest.mark.parametrize(("old", "new"), [
    ("name: left, type", "name: " + "L" * 100_000 + ", type"),      # a finger name
    ("model: pure_rolling", "model: " + "m" * 100_000),             # a contact model
    ("object:\n", "object:\n  " + "k" * 100_000 + ": 1\n"),          # an unknown key
])
def test_long_names_are_quoted_briefly(old: str, new: str) -> None:
    msg = scenario_error(BASE.replace(old, new, 1))
    assert len(msg) < 400
