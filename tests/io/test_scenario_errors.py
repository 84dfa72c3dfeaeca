"""Malformed scenarios: one-line errors that name the key path, the value and the options."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from dexkin.app import build_scenario
from dexkin.exceptions import ClosureError, DexkinError, UnreachableError
from dexkin.io import ScenarioError, load_scenario, scenario_from_yaml

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PAPER = (EXAMPLES / "paper_section3.yaml").read_text()
CLASSIC = (EXAMPLES / "classic_point_contacts.yaml").read_text()


#: The built-in models (other tests may register more, so each is checked on its own).
MODELS = ["fixed", "frictionless", "general", "point_with_friction", "pure_rolling", "rolling",
          "sliding", "soft_finger"]


def edit(text: str, old: str, new: str, count: int = 1) -> str:
    assert old in text, old
    return text.replace(old, new, count)


def error_of(text: str) -> str:
    with pytest.raises(DexkinError) as info:
        build_scenario(scenario_from_yaml(text, source="bad.yaml"))
    msg = str(info.value)
    assert "\n" not in msg
    return msg


# (name, text, [fragments that must all appear in the message])
SCHEMA_CASES = [
    ("misspelt key", edit(PAPER, "surface: {type: sphere, radius: 1.0}",
                          "surfce: {type: sphere, radius: 1.0}"),
     ["bad.yaml: object.surfce: unknown key", "did you mean 'surface'",
      "allowed keys: surface, pose"]),
    ("misspelt contact key",
     edit(PAPER, "friction: {mu: 0.5773502691896257", "fricton: {mu: 0.5773502691896257"),
     ["contacts[0].fricton: unknown key", "'friction'"]),
    ("unknown surface type", edit(PAPER, "type: sphere, radius: 1.0", "type: cube, radius: 1.0"),
     ["object.surface.type: unknown surface type 'cube'", "sphere, plane, cylinder, ellipsoid, "
      "spheroid, torus, parametric"]),
    ("surface without type", edit(PAPER, "type: sphere, radius: 1.0", "radius: 1.0"),
     ["object.surface.type: missing"]),
    ("surface param of another type", edit(PAPER, "type: sphere, radius: 1.0",
                                           "type: sphere, semi_axes: [1, 1, 1]"),
     ["object.surface.semi_axes: unknown key", "allowed keys: pose, link, type, radius"]),
    ("negative radius", edit(PAPER, "radius: 1.0", "radius: -1"),
     ["object.surface.radius", "greater than 0", "-1"]),
    ("nan radius", edit(PAPER, "radius: 1.0", "radius: .nan"), ["object.surface.radius", "finite"]),
    ("non-unit quaternion", edit(PAPER, "[1, 0, 0, 0]", "[1, 1, 0, 0]"),
     ["object.pose.rotation.quaternion_wxyz: not a unit quaternion", "1.41421356",
      "[1.0, 1.0, 0.0, 0.0]"]),
    ("short quaternion", edit(PAPER, "[1, 0, 0, 0]", "[1, 0, 0]"),
     ["object.pose.rotation.quaternion_wxyz: expected 4 numbers", "[1, 0, 0]"]),
    ("two rotations", edit(PAPER, "{quaternion_wxyz: [1, 0, 0, 0]}",
                           "{quaternion_wxyz: [1, 0, 0, 0], rpy: [0, 0, 0]}"),
     ["object.pose.rotation: give exactly one of", "quaternion_wxyz, rpy"]),
    ("not a rotation matrix", edit(CLASSIC, "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]",
                                   "[[1, 0, 0], [0, 1, 0], [0, 0, -1]]"),
     ["fingers[0].base.rotation.matrix: not a rotation matrix", "det = -1"]),
    ("unknown model", edit(PAPER, "model: pure_rolling", "model: pure_roling"),
     ["contacts[0].model: unknown contact model 'pure_roling'", "did you mean 'pure_rolling'",
      "expected one of: ", *(f"{m}" for m in MODELS)]),
    ("missing finger", edit(PAPER, "finger: right", "finger: thumb"),
     ["contacts[1].finger: no finger named 'thumb'", "fingers: left, right"]),
    ("unknown finger type", edit(PAPER, "type: free", "type: flying"),
     ["fingers[0].type: unknown finger type 'flying'", "free, chain, fixed"]),
    ("duplicate finger", edit(PAPER, "name: right", "name: left"),
     ["fingers[1].name: duplicate finger name 'left'"]),
    ("eta incomplete", edit(PAPER, "alpha_f: [0, 0], psi: 0}", "alpha_f: [0, 0]}"),
     ["contacts[0].eta.psi: missing"]),
    ("theta length", edit(CLASSIC, "theta: [0.1, -0.4, 0.01]", "theta: [0.1, -0.4]"),
     ["fingers[0].theta: needs one value per joint (3); got 2"]),
    ("bad link", edit(CLASSIC, "link: 2", "link: 7"),
     ["contacts[0].link: finger 'index' (chain) has links 0..3", "got 7"]),
    ("joint type", edit(CLASSIC, "type: prismatic", "type: helical"),
     ["fingers[0].joints[2].type", "'revolute' or 'prismatic'", "'helical'"]),
    ("point without normal", edit(CLASSIC, ", normal: [1, 0, 0]", ""),
     ["contacts[1].normal: a point contact needs both point and normal"]),
    ("surface contact without surfaces", edit(CLASSIC, ", point: [0.06, 0, 0], normal: [1, 0, 0]",
                                              ""),
     ["contacts[1]: finger 'index' has no surface"]),
    ("torus", edit(PAPER, "type: sphere, radius: 1.0", "type: torus, major: 1, minor: 2"),
     ["object.surface.minor: a ring torus needs major > minor"]),
    ("version", "version: 2\n" + PAPER, ["version: Input should be 1", "got 2"]),
    ("no contacts", PAPER.split("contacts:")[0] + "contacts: []\n", ["contacts: List should have "
                                                                     "at least 1 item"]),
    ("free finger without pose or eta", edit(PAPER, "eta: {alpha_o: [0, 0], alpha_f: [0, 0], "
                                                    "psi: 0},\n", ""),
     ["fingers[0]: a free finger needs a pose, or a surface contact with eta"]),
    ("scalar document", "42\n", ["bad.yaml: a scenario must be a mapping", "got a int"]),
    ("empty document", "", ["got an empty document"]),
    ("invalid YAML", edit(PAPER, "alpha_f: [0, 0], psi: 0},", "alpha_f: [0, 0, psi: 0},"),
     ["bad.yaml: invalid YAML at line 14, column"]),
    ("duplicate key", edit(PAPER, "radius: 1.0", "radius: 1.0, radius: 2.0"),
     ["invalid YAML at line 8", "duplicate key 'radius'"]),
]


@pytest.mark.parametrize(("text", "fragments"), [c[1:] for c in SCHEMA_CASES],
                         ids=[c[0] for c in SCHEMA_CASES])
def test_schema_errors(text: str, fragments: list[str]) -> None:
    with pytest.raises(ScenarioError) as info:
        scenario_from_yaml(text, source="bad.yaml")
    msg = str(info.value)
    assert "\n" not in msg
    for f in fragments:
        assert f in msg, (f, msg)


def test_closure_violated_reports_the_residual() -> None:
    text = edit(PAPER, "  - {name: left,  type: free, surface: {type: sphere, radius: 0.2}}",
                "  - {name: left,  type: free, surface: {type: sphere, radius: 0.2},\n"
                "     pose: {position: [1.25, 0, 0], rotation: {quaternion_wxyz: [0, 0, 0, 1]}}}")
    with pytest.raises(ClosureError, match=r"contact 0 .*residual 0\.05 > tolerance 1e-06") as info:
        build_scenario(scenario_from_yaml(text))
    assert info.value.residual is not None


def test_chain_closure_violated() -> None:
    text = """
object: {surface: {type: sphere, radius: 1.0}}
fingers:
  - name: f
    type: chain
    joints: [{type: prismatic, axis: [1, 0, 0]}]
    surface: {type: sphere, radius: 0.2}
    theta: [1.3]
contacts:
  - {finger: f, model: rolling, eta: {alpha_o: [0, 3.141592653589793], alpha_f: [0, 0], psi: 0}}
"""
    with pytest.raises(ClosureError, match="residual"):
        build_scenario(scenario_from_yaml(text))


def test_theta_outside_the_limits() -> None:
    text = edit(CLASSIC, "theta: [0.1, -0.4, 0.01]", "theta: [2.0, -0.4, 0.01]")
    msg = error_of(text)
    assert "fingers[0].theta" in msg and "outside its limits" in msg and "2" in msg


def test_unreachable_eta() -> None:
    text = """
object: {surface: {type: sphere, radius: 1.0}}
fingers:
  - name: f
    type: chain
    joints: [{type: prismatic, axis: [1, 0, 0]}]
    surface: {type: sphere, radius: 0.2}
contacts:
  - {finger: f, model: rolling, eta: {alpha_o: [0.3, 1.0], alpha_f: [0, 0], psi: 0}}
"""
    with pytest.raises(UnreachableError, match="did not reach"):
        build_scenario(scenario_from_yaml(text))


def test_located_contact_that_does_not_touch() -> None:
    text = """
object: {surface: {type: sphere, radius: 1.0}}
fingers:
  - {name: f, type: free, pose: {position: [1.5, 0, 0]}, surface: {type: sphere, radius: 0.2}}
contacts:
  - {finger: f, model: rolling}
"""
    with pytest.raises(ClosureError, match="does not touch"):
        build_scenario(scenario_from_yaml(text))


def test_missing_and_unreadable_files(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match=r"scenario file not found: .*nope\.yaml"):
        load_scenario(tmp_path / "nope.yaml")
    with pytest.raises(ScenarioError, match="is a directory"):
        load_scenario(tmp_path)
    bad = tmp_path / "bad.yaml"
    bad.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario(bad)


def test_parametric_surface_without_sympy(monkeypatch: pytest.MonkeyPatch) -> None:
    text = edit(PAPER, "{type: sphere, radius: 1.0}",
                "{type: parametric, expressions: [u, v, '0.1*u**2']}")
    monkeypatch.setitem(sys.modules, "sympy", None)  # `import sympy` now raises ImportError
    msg = error_of(text)
    assert msg.startswith("object.surface: ") and "SymPy" in msg


def test_parametric_expression_that_does_not_parse() -> None:
    pytest.importorskip("sympy")
    text = edit(PAPER, "{type: sphere, radius: 1.0}",
                "{type: parametric, expressions: [u, v, 'w*u']}")
    msg = error_of(text)  # refused when the scenario is validated (the whitelist grammar)
    assert msg.startswith("bad.yaml: object.surface.expressions[2]: ") and "['w']" in msg
