"""Contacts placed by a point: ``object_point`` instead of ``eta.alpha_o`` (issue 16, item 2).

The contact goes to the surface point nearest to the given point; the finger follows by closure
(free fingers) or inverse kinematics (chains) as for a given η.  Checked against the same
contact given by α_o, with the nearest points of the sphere, ellipsoid and plane in closed form.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from dexkin.app import build_scenario
from dexkin.app.scenario import OBJECT_POINT_FOCAL_MARGIN, place_object_point
from dexkin.exceptions import DexkinError
from dexkin.io import ScenarioError, scenario_from_dict, scenario_from_yaml
from dexkin.lie import se3
from dexkin.surfaces import Cylinder, Sphere

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def two_fingers(surface: dict[str, Any], etas: list[dict[str, Any]],
                points: list[list[float] | None], pose: dict[str, Any] | None = None
                ) -> dict[str, Any]:
    """Two free spherical fingertips on ``surface``; contact k by eta k, or by points[k]."""
    contacts = []
    for eta, p in zip(etas, points, strict=True):
        c: dict[str, Any] = {"finger": f"f{len(contacts)}", "model": "pure_rolling"}
        if p is None:
            c["eta"] = eta
        else:
            c["eta"] = {k: v for k, v in eta.items() if k != "alpha_o"}
            c["object_point"] = p
        contacts.append(c)
    obj: dict[str, Any] = {"surface": surface}
    if pose is not None:
        obj["pose"] = pose
    return {"object": obj,
            "fingers": [{"name": f"f{k}", "type": "free",
                         "surface": {"type": "sphere", "radius": 0.2}} for k in range(2)],
            "contacts": contacts}


def built(d: dict[str, Any]) -> Any:
    return build_scenario(scenario_from_dict(d))


def assert_same_state(a: Any, b: Any, atol: float = 1e-12) -> None:
    np.testing.assert_allclose(a.state.eta, b.state.eta, atol=atol)
    for ca, cb in zip(a.state.finger_configs, b.state.finger_configs, strict=True):
        np.testing.assert_allclose(ca, cb, atol=atol)
    np.testing.assert_allclose(a.kinematics().contact_points, b.kinematics().contact_points,
                               atol=atol)


ETAS = [{"alpha_o": [0.3, 0.5], "alpha_f": [0.1, -0.2], "psi": 0.4},
        {"alpha_o": [-0.4, 2.0], "alpha_f": [0.0, 0.3], "psi": -1.1}]


def sphere_point(rho: float, u: float, v: float) -> list[float]:
    # the sphere's chart, docs/scenarios.md §3: rho (cos u cos v, -cos u sin v, sin u)
    return [rho * math.cos(u) * math.cos(v), -rho * math.cos(u) * math.sin(v), rho * math.sin(u)]


# ---------------------------------------------------------------------------- closed forms

@pytest.mark.parametrize("t", [1.0, 0.25, 3.0, 100.0])
def test_sphere_point_on_the_ray_gives_the_alpha_of_its_direction(t: float) -> None:
    """The nearest point of a sphere to p is ρ p/|p|: any point on the ray of c(α) gives α."""
    rho = 1.5
    surface = {"type": "sphere", "radius": rho}
    ref = built(two_fingers(surface, ETAS, [None, None]))
    pts = [[t * x for x in sphere_point(rho, *e["alpha_o"])] for e in ETAS]
    got = built(two_fingers(surface, ETAS, pts))
    assert_same_state(ref, got)
    assert got.object_point_distances == pytest.approx([abs(t - 1) * rho] * 2, abs=1e-12)
    assert ref.object_point_distances == (None, None)


def ellipsoid_point_and_normal(abc: tuple[float, float, float], u: float, v: float
                               ) -> tuple[np.ndarray, np.ndarray]:
    a, b, c = abc
    q = np.array([a * math.cos(u) * math.cos(v), -b * math.cos(u) * math.sin(v),
                  c * math.sin(u)])
    n = q / np.array(abc) ** 2  # the gradient of x²/a² + y²/b² + z²/c²
    return q, n / np.linalg.norm(n)


@pytest.mark.parametrize("t", [0.0, 0.05, 0.7])
def test_ellipsoid_point_along_the_normal_gives_its_foot(t: float) -> None:
    """The nearest point of a convex surface to q + t n(q) (t ≥ 0) is q, at distance t."""
    abc = (1.0, 0.6, 0.4)
    surface = {"type": "ellipsoid", "semi_axes": list(abc)}
    ref = built(two_fingers(surface, ETAS, [None, None]))
    pts = []
    for e in ETAS:
        q, n = ellipsoid_point_and_normal(abc, *e["alpha_o"])
        pts.append((q + t * n).tolist())
    got = built(two_fingers(surface, ETAS, pts))
    assert_same_state(ref, got, atol=1e-10)
    assert got.object_point_distances == pytest.approx([t, t], abs=1e-10)


def test_ellipsoid_point_inside_within_the_curvature_radius() -> None:
    """Inside, q − t n(q) projects to q while t is below the smallest radius of curvature there."""
    abc = (1.0, 0.6, 0.4)
    u, v = 0.3, 0.5
    q, n = ellipsoid_point_and_normal(abc, u, v)
    from dexkin.surfaces import Ellipsoid

    e = Ellipsoid(*abc)
    K = e.geometry(np.array([u, v])).curvature  # in the orthonormal Gauss frame
    k_max = float(np.max(np.abs(np.linalg.eigvalsh(0.5 * (K + K.T)))))
    t = 0.5 / k_max
    _, alpha, d = place_object_point(e, np.eye(4), q - t * n)
    np.testing.assert_allclose(alpha, [u, v], atol=1e-10)
    assert d == pytest.approx(t, abs=1e-10)


def test_plane_with_a_surface_pose_and_an_object_pose() -> None:
    """A plane z = 0 turned and moved in the object frame: α is the point's in-plane coordinates
    in the plane's frame, whatever the object's pose in the palm."""
    g_os = se3.from_rotation_translation(
        np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), np.array([0.1, 0.2, 0.3]))
    surface = {"type": "plane", "pose": {"position": [0.1, 0.2, 0.3],
                                         "rotation": {"rpy": [0, 0, math.pi / 2]}}}
    opose = {"position": [1, 2, 3], "rotation": {"rpy": [0.2, -0.3, 0.4]}}
    ref = built(two_fingers(surface, ETAS, [None, None], pose=opose))
    pts = []
    for e, h in zip(ETAS, (0.5, -0.25), strict=True):
        x_s = np.array([*e["alpha_o"], h])  # in the plane's frame: (u, v, height)
        pts.append((g_os[:3, :3] @ x_s + g_os[:3, 3]).tolist())
    got = built(two_fingers(surface, ETAS, pts, pose=opose))
    assert_same_state(ref, got, atol=1e-12)
    assert got.object_point_distances == pytest.approx([0.5, 0.25], abs=1e-12)


def test_mixed_contacts_and_analysis_agree() -> None:
    """One contact by α_o, the other by a point: the same report as with both by α_o."""
    from dexkin.app import analyze

    surface = {"type": "sphere", "radius": 1.0}
    ref = analyze(built(two_fingers(surface, ETAS, [None, None])))
    got = analyze(built(two_fingers(surface, ETAS, [None, sphere_point(1.0, *ETAS[1]["alpha_o"])])))
    for name in ("J_oc", "J_f", "G", "J_h"):
        np.testing.assert_allclose(getattr(got, name), getattr(ref, name), atol=1e-12)


def test_chain_finger_ik_from_an_object_point() -> None:
    """three_finger_sphere.yaml with every α_o replaced by the chart point it names (object
    frame, full precision): inverse kinematics finds the same θ, closure holds."""
    d = yaml.safe_load((EXAMPLES / "three_finger_sphere.yaml").read_text())
    ref = build_scenario(scenario_from_dict(d))
    rho = d["object"]["surface"]["radius"]
    d2 = copy.deepcopy(d)
    for c in d2["contacts"]:
        c["object_point"] = sphere_point(rho, *c["eta"].pop("alpha_o"))
    got = build_scenario(scenario_from_dict(d2))
    assert_same_state(ref, got, atol=1e-9)
    assert max(got.object_point_distances) < 1e-15  # type: ignore[type-var]


# ---------------------------------------------------------------------------- refusals

def error(d: dict[str, Any]) -> str:
    with pytest.raises(DexkinError) as info:
        built(d)
    msg = str(info.value)
    assert "\n" not in msg
    return msg


def test_alpha_o_and_object_point_together_are_refused() -> None:
    d = two_fingers({"type": "sphere", "radius": 1.0}, ETAS, [None, [1.0, 0, 0]])
    d["contacts"][1]["eta"]["alpha_o"] = [0, 0]
    with pytest.raises(ScenarioError, match=r"contacts\[1\]\.object_point: give the contact's "
                                            r"place on the object once: eta\.alpha_o or "
                                            "object_point, not both"):
        built(d)


def test_neither_alpha_o_nor_object_point() -> None:
    d = two_fingers({"type": "sphere", "radius": 1.0}, ETAS, [None, [1.0, 0, 0]])
    del d["contacts"][1]["object_point"]
    assert "contacts[1].eta.alpha_o: missing (a required key" in error(d)


def test_object_point_needs_the_rest_of_eta() -> None:
    d = two_fingers({"type": "sphere", "radius": 1.0}, ETAS, [None, [1.0, 0, 0]])
    del d["contacts"][1]["eta"]
    assert "contacts[1].object_point: object_point places the contact" in error(d)


def test_a_point_contact_has_no_object_point() -> None:
    d = yaml.safe_load("""
object: {}
fingers: [{name: f, type: free, pose: {}}]
contacts:
  - {finger: f, model: point_with_friction, point: [0, 0, 0], normal: [0, 0, 1],
     object_point: [0, 0, 0]}
""")
    assert "contacts[0].object_point: a point contact (point and normal) has no object_point" \
        in error(d)


def test_object_point_needs_three_finite_numbers() -> None:
    d = two_fingers({"type": "sphere", "radius": 1.0}, ETAS, [None, [1.0, 0]])
    assert "contacts[1].object_point: expected 3 numbers" in error(d)
    d = two_fingers({"type": "sphere", "radius": 1.0}, ETAS, [None, [1.0, 0, math.nan]])
    assert "contacts[1].object_point[2]" in error(d)


@pytest.mark.parametrize(("surface", "point"), [
    ({"type": "sphere", "radius": 1.0}, [0, 0, 0]),
    ({"type": "cylinder", "radius": 0.5}, [0, 0, 0.3]),
])
def test_a_centre_of_curvature_is_refused(surface: dict[str, Any], point: list[float]) -> None:
    """Every surface point is nearest to the centre of a sphere (and a whole circle to a point
    of a cylinder's axis): refused, never an arbitrary one of them."""
    msg = error(two_fingers(surface, ETAS, [None, point]))
    assert "contacts[1].object_point:" in msg and "centre of curvature" in msg
    assert "not unique" in msg


def test_near_a_centre_of_curvature_is_accepted_with_its_margin() -> None:
    """Just off the centre the nearest point is unique again: 1 − dκ = |p|/ρ > margin."""
    s = Sphere(1.0)
    eps = 10 * OBJECT_POINT_FOCAL_MARGIN
    _, alpha, d = place_object_point(s, np.eye(4), [eps, 0, 0])
    np.testing.assert_allclose(alpha, [0, 0], atol=1e-15)
    assert d == pytest.approx(1 - eps, abs=1e-15)


def test_a_nearest_point_beyond_the_chart_is_refused() -> None:
    """A bounded cylinder's chart ends at |v| = half_length: for a point beyond its end the
    projection stops at the rim, off the normal — refused, not placed on the rim."""
    c = Cylinder(0.5, half_length=1.0)
    _, alpha, d = place_object_point(c, np.eye(4), [1.0, 0.0, 0.9])
    np.testing.assert_allclose(alpha, [0.0, 0.9], atol=1e-12)
    assert d == pytest.approx(0.5, abs=1e-12)
    with pytest.raises(DexkinError, match="outside its chart"):
        place_object_point(c, np.eye(4), [1.0, 0.0, 1.5])


def test_a_nearest_point_at_a_pole_is_refused() -> None:
    d = two_fingers({"type": "sphere", "radius": 1.0}, ETAS, [None, [0, 0, 2.0]])
    msg = error(d)
    assert "contacts[1].object_point:" in msg and "singular" in msg


def test_a_surface_type_without_closed_form_projects_by_newton() -> None:
    """A torus (Newton projection): the point 0.1 outside its outer equator at angle v lands on
    (u, v) = (0, v), 0.1 away."""
    scn = scenario_from_yaml("""
object: {surface: {type: torus, major: 1.0, minor: 0.3}}
fingers: [{name: f, type: free, surface: {type: sphere, radius: 0.1}}]
contacts:
  - {finger: f, model: pure_rolling, object_point: [1.4, 0, 0], eta: {alpha_f: [0, 0], psi: 0}}
""")
    b = build_scenario(scn)
    p = b.kinematics().contact_points[0]
    np.testing.assert_allclose(p, [1.3, 0, 0], atol=1e-10)
    assert b.object_point_distances[0] == pytest.approx(0.1, abs=1e-10)


class AnchoredSphere(Sphere):
    """A sphere whose charts are anchored at points (as a mesh's): chart_at(p) is its chart
    turned so that α = (0, 0) is the surface point in p's direction."""

    def chart_at(self, p: Any) -> Any:
        d = np.asarray(p, dtype=float) / np.linalg.norm(p)
        axis = np.cross([1.0, 0.0, 0.0], d)
        angle = math.atan2(np.linalg.norm(axis), d[0])
        from dexkin.lie import so3

        R = so3.exp(axis / np.linalg.norm(axis) * angle) if angle > 0 else np.eye(3)
        return self.rotated(R)  # c'(α) = R c(α): c'(0, 0) = ρ d


def test_a_surface_with_anchored_charts_gets_the_chart_at_the_point() -> None:
    """The contact is on the chart anchored at its point (α_o = (0, 0)), and the grasp is the
    one given by α_o on the sphere's own chart."""
    from dexkin.surfaces.registry import Param, surface_registered

    p = sphere_point(1.0, *ETAS[1]["alpha_o"])
    ref = built(two_fingers({"type": "sphere", "radius": 1.0}, ETAS, [None, None]))
    with surface_registered(AnchoredSphere, "anchored_sphere", Param("radius", "positive")):
        got = built(two_fingers({"type": "anchored_sphere", "radius": 1.0}, ETAS,
                                [None, [2 * x for x in p]]))
    np.testing.assert_allclose(got.state.eta[1, :2], [0, 0], atol=1e-12)
    assert got.grasp.pair(1).object_surface is not got.grasp.object_surface
    assert got.grasp.pair(0).object_surface is got.grasp.object_surface  # given by alpha_o
    np.testing.assert_allclose(got.kinematics().contact_points, ref.kinematics().contact_points,
                               atol=1e-12)
    np.testing.assert_allclose(got.kinematics().contact_normals,
                               ref.kinematics().contact_normals, atol=1e-12)
    assert got.object_point_distances[1] == pytest.approx(1.0, abs=1e-12)
