"""A surface type is one class with its declaration: scenario files name it, app builds it.

The paraboloid below lives in this file only; registered (as its own module would register it
with ``@scenario_surface``), a scenario naming it loads, builds and analyses, and it agrees with
the same chart given as a ``parametric`` surface (SymPy's exact derivatives).  The fixture
removes it again, so no other test sees it.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import ArrayLike, NDArray

from dexkin._validation import as_float_array
from dexkin.app import analyze, build_scenario
from dexkin.exceptions import ArgumentError, NotFoundError, ScenarioError
from dexkin.grasp import SurfaceContact
from dexkin.io import SURFACE_TYPES, scenario_from_yaml
from dexkin.io.scenario_schema import surface_spec, surface_types
from dexkin.surfaces import ChartDomain, Derivatives, Param, Sphere, Surface, scenario_surface
from dexkin.surfaces.registry import (
    register_surface,
    registered_surface,
    surface_registered,
    unregister_surface,
)

F = NDArray[np.float64]
BUILT_IN = ("sphere", "plane", "cylinder", "ellipsoid", "spheroid", "torus", "parametric", "mesh")


class Paraboloid(Surface):
    """The cap z = −(u² + v²)/(2R), chart (u, v, z): curvature 1/R at the apex, normal ≈ +z."""

    domain = ChartDomain()

    def __init__(self, radius: float) -> None:
        self.radius = float(radius)

    @property
    def length_scale(self) -> float:
        """R."""
        return self.radius

    def derivatives(self, alpha: ArrayLike) -> Derivatives:
        """Chart and partials (closed form)."""
        al = as_float_array(alpha, (2,), "alpha")
        u, v = al[..., 0], al[..., 1]
        R, z0, o = self.radius, np.zeros_like(u), np.ones_like(u)
        s = lambda x, y, z: np.stack([x, y, z], axis=-1)  # noqa: E731
        return Derivatives(c=s(u, v, -(u * u + v * v) / (2 * R)), c_u=s(o, z0, -u / R),
                           c_v=s(z0, o, -v / R), c_uu=s(z0, z0, -o / R), c_uv=s(z0, z0, z0),
                           c_vv=s(z0, z0, -o / R))


@pytest.fixture
def paraboloid() -> Iterator[type[Surface]]:
    """Paraboloid as the scenario type ``paraboloid`` for one test."""
    cls = scenario_surface("paraboloid", Param("radius", "positive"))(Paraboloid)
    yield cls
    unregister_surface("paraboloid")


def scenario(fingertip: str) -> str:
    return f"""
object:
  surface: {{type: sphere, radius: 1.0}}
fingers:
  - {{name: left, type: free, surface: {fingertip}}}
  - {{name: right, type: free, surface: {fingertip}}}
contacts:
  - {{finger: left, model: soft_finger, friction: {{mu: 0.5, torsional: 0.1}},
     eta: {{alpha_o: [0.1, 0.2], alpha_f: [0.05, -0.1], psi: 0.5}}}}
  - {{finger: right, model: soft_finger, friction: {{mu: 0.5, torsional: 0.1}},
     eta: {{alpha_o: [-0.2, 3.0], alpha_f: [-0.1, 0.02], psi: -0.3}}}}
"""


def test_a_surface_declared_in_its_own_file_loads_builds_and_analyses(
        paraboloid: type[Surface]) -> None:
    pytest.importorskip("sympy")
    built = build_scenario(scenario_from_yaml(scenario("{type: paraboloid, radius: 0.3}")))
    contact = built.grasp.contacts[0]
    assert isinstance(contact, SurfaceContact)
    assert isinstance(contact.surface, Paraboloid) and contact.surface.radius == 0.3
    ours = analyze(built)
    # The same chart through the parametric type: SymPy differentiates the expressions.
    same = analyze(build_scenario(scenario_from_yaml(scenario(
        '{type: parametric, expressions: ["u", "v", "-(u**2 + v**2)/(2*0.3)"]}'))))
    for key in ("J_f", "G", "J_h", "J_oc"):
        np.testing.assert_allclose(getattr(ours, key), getattr(same, key), atol=1e-12,
                                   err_msg=key)
    assert ours.closure_residual < 1e-9
    assert ours.classification == same.classification
    assert ours.force_closure is not None and same.force_closure is not None
    assert ours.force_closure.force_closure == same.force_closure.force_closure


def test_the_new_type_is_listed_and_its_parameters_are_validated(
        paraboloid: type[Surface]) -> None:
    assert surface_types() == (*BUILT_IN, "paraboloid")
    assert list(surface_spec("paraboloid").model_fields) == ["pose", "link", "type", "radius"]
    with pytest.raises(ScenarioError, match=re.escape(
            "fingers[0].surface.radius: Input should be greater than 0; got -1")):
        scenario_from_yaml(scenario("{type: paraboloid, radius: -1}"))
    with pytest.raises(ScenarioError, match=re.escape(
            "fingers[0].surface.type: unknown surface type 'parabola' (did you mean "
            "'paraboloid'?); expected one of: " + ", ".join((*BUILT_IN, "paraboloid")))):
        scenario_from_yaml(scenario("{type: parabola, radius: 1}"))


def test_a_removed_type_is_refused_again() -> None:
    with surface_registered(Paraboloid, "paraboloid", Param("radius", "positive")):
        scenario_from_yaml(scenario("{type: paraboloid, radius: 0.3}"))
    assert surface_types() == BUILT_IN == SURFACE_TYPES
    with pytest.raises(ScenarioError, match=re.escape(
            "fingers[0].surface.type: unknown surface type 'paraboloid'; expected one of: "
            + ", ".join(BUILT_IN))):
        scenario_from_yaml(scenario("{type: paraboloid, radius: 0.3}"))
    with pytest.raises(NotFoundError, match="no surface type 'paraboloid'; registered: sphere"):
        registered_surface("paraboloid")


def test_a_declaration_is_checked() -> None:
    with pytest.raises(ArgumentError, match="'sphere' is already registered \\(Sphere\\)"):
        register_surface(Paraboloid, "sphere", Param("radius", "positive"))
    with pytest.raises(ArgumentError, match="unknown kind 'length'; expected one of: positive"):
        Param("radius", "length")  # type: ignore[arg-type]
    with pytest.raises(ArgumentError, match="other than type, pose and link; got 'pose'"):
        Param("pose", "real")
    with pytest.raises(ArgumentError, match="repeated parameters"):
        register_surface(Paraboloid, "paraboloid", Param("r", "real"), Param("r", "real"))
    with pytest.raises(ArgumentError, match="lower-case identifier; got 'Paraboloid'"):
        register_surface(Paraboloid, "Paraboloid")
    with pytest.raises(NotFoundError):
        unregister_surface("paraboloid")
    assert surface_types() == BUILT_IN


def test_built_in_types_are_their_classes() -> None:
    assert registered_surface("sphere").cls is Sphere
    built = registered_surface("sphere").build(radius=2.0)
    assert isinstance(built, Sphere) and built.radius == 2.0


def test_the_docs_table_lists_the_registered_types() -> None:
    text = (Path(__file__).parents[2] / "docs" / "scenarios.md").read_text(encoding="utf-8")
    start = text.index("| `type` | parameters |", text.index("## 3. Surfaces"))
    section = text[start:text.index("\n\n", start)]  # the table of surface types
    listed = tuple(re.findall(r"^\| `(\w+)` \|", section, flags=re.MULTILINE))[1:]
    assert listed == surface_types()
    for name in surface_types():  # every parameter named in its row
        row = next(line for line in section.splitlines() if line.startswith(f"| `{name}` |"))
        for p in registered_surface(name).params:
            assert re.search(rf"`{p.name}\b", row), (name, p.name)


def test_an_expression_parameter_is_whitelisted_when_read() -> None:
    with surface_registered(Paraboloid, "graph", Param("z", "expression"),
                            Param("domain", "chart_domain", default={"u": [-1, 1]})):
        spec = surface_spec("graph").model_validate({"type": "graph", "z": "u*v"})
        assert spec.parameters()["z"] == "u*v"
        assert spec.parameters()["domain"].u == [-1.0, 1.0]
        with pytest.raises(ScenarioError, match=re.escape("fingers[0].surface.z: ") + ".*import"):
            scenario_from_yaml(scenario("{type: graph, z: \"__import__('os')\"}"))
