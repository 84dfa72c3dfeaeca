"""Two URDF fingers on one chain are refused by the scenario loader, as hand_from_urdf does
(issue 13 #9b): the same tip link twice was analysed as 6 joints where the hand has 3."""

from __future__ import annotations

from pathlib import Path

import pytest

from dexkin.app import build_scenario
from dexkin.exceptions import UrdfError
from dexkin.io import ScenarioError, load_scenario, scenario_from_yaml

pytest.importorskip("yourdfpy")

from dexkin.fingers.urdf import hand_from_urdf, shipped_hand_path

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "hand_three_finger_sphere.yaml"


def with_f2(tip: str, base: str = "palm", urdf: str | None = None) -> str:
    text = EXAMPLE.read_text()
    old = "base_link: palm,\n     tip_link: f2_tip"
    assert old in text
    text = text.replace(old, f"base_link: {base},\n     tip_link: {tip}")
    if urdf is not None:
        lines = text.splitlines(keepends=True)
        k = next(i for i, ln in enumerate(lines) if "name: f2," in ln)
        lines[k] = lines[k].replace("../src/dexkin/data/hands/three_finger.urdf", urdf)
        text = "".join(lines)
    return text


def refused(text: str) -> str:
    with pytest.raises(ScenarioError) as info:
        build_scenario(scenario_from_yaml(text, base_dir=EXAMPLE.parent))
    msg = str(info.value)
    assert "\n" not in msg
    return msg


def test_the_example_builds_with_three_fingers_of_three_joints() -> None:
    built = build_scenario(load_scenario(EXAMPLE))
    assert [f.dof for f in built.grasp.fingers] == [3, 3, 3]


def test_the_same_tip_link_twice_is_refused() -> None:
    msg = refused(with_f2("f1_tip"))
    assert msg.startswith("fingers[1]: ")
    assert "'f1'" in msg and "'f2'" in msg and "share the moving joint 'f1_abduction'" in msg
    with pytest.raises(UrdfError, match="share the moving joint 'f1_abduction'"):
        hand_from_urdf(shipped_hand_path("three_finger"), "palm",
                       {"f1": "f1_tip", "f2": "f1_tip"})


def test_a_sub_chain_of_another_finger_is_refused() -> None:
    """f2 from f1's proximal link to f1's tip moves f1's two flexion joints again."""
    msg = refused(with_f2("f1_tip", base="f1_proximal"))
    assert "share the moving joint 'f1_distal_flex'" in msg


def test_the_same_file_named_two_ways_is_one_hand() -> None:
    """``dexkin:three_finger`` and the relative path are the same file."""
    msg = refused(with_f2("f1_tip", urdf="dexkin:three_finger"))
    assert "share the moving joint" in msg


def test_distinct_chains_of_the_same_file_are_accepted() -> None:
    built = build_scenario(scenario_from_yaml(with_f2("f2_tip", urdf="dexkin:three_finger"),
                                              base_dir=EXAMPLE.parent))
    assert [f.dof for f in built.grasp.fingers] == [3, 3, 3]
