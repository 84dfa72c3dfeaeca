"""Scenario keys: rotations, surfaces, finger and contact kinds, how the state is completed."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

from dexkin.app import analyze, build_grasp, build_scenario
from dexkin.io import rpy_to_matrix, scenario_from_dict, scenario_from_yaml
from dexkin.io.scenario_values import PoseSpec, RotationSpec
from dexkin.lie import se3
from dexkin.surfaces import (
    Cylinder,
    Ellipsoid,
    ParametricSurface,
    Plane,
    Sphere,
    Spheroid,
    Torus,
)

# ------------------------------------------------------------------ rotations


@pytest.mark.parametrize("rpy", [(0.1, 0.0, 0.0), (0.0, 0.2, 0.0), (0.0, 0.0, 0.3),
                                 (0.3, -0.7, 2.1), (-1.2, 0.4, -2.9)])
def test_rpy_is_Rz_Ry_Rx_extrinsic_xyz(rpy: tuple[float, float, float]) -> None:
    R = RotationSpec(rpy=list(rpy)).as_matrix()
    np.testing.assert_allclose(R, Rotation.from_euler("xyz", rpy).as_matrix(), atol=1e-14)
    r, p, y = rpy
    Rx = Rotation.from_rotvec([r, 0, 0]).as_matrix()
    Ry = Rotation.from_rotvec([0, p, 0]).as_matrix()
    Rz = Rotation.from_rotvec([0, 0, y]).as_matrix()
    np.testing.assert_allclose(R, Rz @ Ry @ Rx, atol=1e-14)
    np.testing.assert_allclose(rpy_to_matrix(*rpy), R, atol=0)


def test_the_four_rotation_forms_agree() -> None:
    rot = Rotation.from_rotvec(np.array([0.3, -0.2, 0.9]))
    axis, angle = rot.as_rotvec() / np.linalg.norm(rot.as_rotvec()), np.linalg.norm(rot.as_rotvec())
    x, y, z, w = rot.as_quat()  # SciPy is scalar-last
    forms: list[dict[str, Any]] = [
        {"quaternion_wxyz": [w, x, y, z]},
        {"matrix": rot.as_matrix().tolist()},
        {"rpy": list(rot.as_euler("xyz"))},
        {"axis_angle": {"axis": list(3.0 * axis), "angle": float(angle)}},  # any axis length
    ]
    for f in forms:
        np.testing.assert_allclose(RotationSpec.model_validate(f).as_matrix(), rot.as_matrix(),
                                   atol=1e-12)


def test_pose_defaults() -> None:
    np.testing.assert_array_equal(PoseSpec().as_matrix(), np.eye(4))
    g = PoseSpec.model_validate({"position": [1, 2, 3]}).as_matrix()
    np.testing.assert_array_equal(g[:3, 3], [1, 2, 3])
    np.testing.assert_array_equal(g[:3, :3], np.eye(3))


# ------------------------------------------------------------------ surfaces

PAPER = """
object:
  surface: {type: sphere, radius: 1.0}
fingers:
  - {name: left, type: free, surface: {type: sphere, radius: 0.2}}
contacts:
  - {finger: left, model: pure_rolling, eta: {alpha_o: [0.1, 0.2], alpha_f: [0.3, 0.4], psi: 0.5}}
"""


def with_object_surface(surface: dict[str, Any], eta: list[float] | None = None) -> dict[str, Any]:
    d = yaml.safe_load(PAPER)
    d["object"]["surface"] = surface
    if eta is not None:
        e = d["contacts"][0]["eta"]
        e["alpha_o"], e["alpha_f"], e["psi"] = eta[:2], eta[2:4], eta[4]
    return d


@pytest.mark.parametrize(("spec", "cls", "attrs"), [
    ({"type": "sphere", "radius": 0.5}, Sphere, {"radius": 0.5}),
    ({"type": "plane"}, Plane, {"length_scale": 1.0}),
    ({"type": "cylinder", "radius": 0.3, "half_length": 2.0}, Cylinder,
     {"radius": 0.3, "half_length": 2.0}),
    ({"type": "ellipsoid", "semi_axes": [1.0, 0.8, 0.6]}, Ellipsoid,
     {"a": 1.0, "b": 0.8, "c": 0.6}),
    ({"type": "spheroid", "a": 1.0, "c": 0.6}, Spheroid, {"a": 1.0, "b": 1.0, "c": 0.6}),
    ({"type": "torus", "major": 0.5, "minor": 0.2}, Torus, {"R": 0.5, "r": 0.2}),
])
def test_surface_types_build_and_analyse(spec: dict[str, Any], cls: type,
                                         attrs: dict[str, float]) -> None:
    built = build_scenario(scenario_from_dict(with_object_surface(spec)))
    surf = built.grasp.object_surface
    assert type(surf) is cls
    for k, v in attrs.items():
        assert getattr(surf, k) == pytest.approx(v)
    r = analyze(built)
    assert r.J_oc is not None and r.closure_residual < 1e-9


def test_parametric_surface_from_expressions() -> None:
    pytest.importorskip("sympy")
    spec = {"type": "parametric", "expressions": ["u", "v", "-0.5*(u**2 + v**2)"],
            "domain": {"u": [-1, 1], "v": [-1, None]}, "length_scale": 2.0}
    built = build_scenario(scenario_from_dict(
        with_object_surface(spec, [0.2, -0.1, 0.3, 0.4, 0.5])))
    surf = built.grasp.object_surface
    assert isinstance(surf, ParametricSurface) and surf.differentiation == "symbolic"
    assert surf.domain.u_bounds == (-1.0, 1.0) and surf.domain.v_bounds == (-1.0, math.inf)
    assert surf.length_scale == 2.0
    # the contact lies on the paraboloid, with outward normal ∝ c_u × c_v = (u, v, 1)
    k = built.kinematics()
    np.testing.assert_allclose(k.contact_points[0], [0.2, -0.1, -0.025], atol=1e-12)
    n = np.array([0.2, -0.1, 1.0])
    np.testing.assert_allclose(k.contact_normals[0], n / np.linalg.norm(n), atol=1e-12)


def test_surface_pose_places_the_surface_in_its_body() -> None:
    d = with_object_surface({"type": "sphere", "radius": 1.0,
                             "pose": {"position": [0.5, 0, 0]}}, [0.0, 0.0, 0.0, 0.0, 0.0])
    d["object"]["pose"] = {"position": [0, 0, 2.0]}
    k = build_scenario(scenario_from_dict(d)).kinematics()
    np.testing.assert_allclose(k.contact_points[0], [1.5, 0, 2.0], atol=1e-12)


# ------------------------------------------------------------------ fingers and contacts

def test_chain_from_dh_matches_the_same_chain_from_screws() -> None:
    common = """
object: {pose: {position: [0.1, 0, 0]}}
contacts:
  - {finger: f, model: soft_finger, point: [0.02, 0.01, 0], normal: [0, 1, 0]}
"""
    screws = scenario_from_yaml(common + """
fingers:
  - name: f
    type: chain
    joints:
      - {type: revolute, axis: [0, 0, 1]}
      - {type: revolute, axis: [0, 0, 1], point: [0.05, 0, 0]}
    tip: {position: [0.08, 0, 0]}
    theta: [0.3, -0.5]
""")
    dh = scenario_from_yaml(common + """
fingers:
  - name: f
    type: chain
    dh: {rows: [[0, 0, 0.05, 0], [0, 0, 0.03, 0]]}
    theta: [0.3, -0.5]
""")
    a, b = analyze(build_scenario(screws)), analyze(build_scenario(dh))
    np.testing.assert_allclose(a.kinematics.contact_points, b.kinematics.contact_points,
                               atol=1e-14)
    np.testing.assert_allclose(a.J_h, b.J_h, atol=1e-13)


def test_fixed_finger_table_and_located_eta() -> None:
    d = yaml.safe_load("""
object:
  surface: {type: sphere, radius: 0.05, pose: {rotation: {rpy: [1.5707963267948966, 0, 0]}}}
  pose: {position: [0.01, 0.02, 0.05]}
fingers:
  - {name: table, type: fixed, pose: {position: [0, 0, 0]}, surface: {type: plane}}
contacts:
  - {finger: table, model: sliding}
""")
    r = analyze(build_scenario(scenario_from_dict(d)))
    assert r.built.grasp.n == 0 and r.J_f.shape == (6, 0)
    np.testing.assert_allclose(r.kinematics.contact_points[0], [0.01, 0.02, 0.0], atol=1e-12)
    np.testing.assert_allclose(r.kinematics.contact_normals[0], [0, 0, -1], atol=1e-12)
    assert r.as_dict()["contacts"][0]["eta_source"] == "located"


def test_free_finger_with_pose_and_a_point_contact() -> None:
    d = yaml.safe_load("""
object: {}
fingers:
  - {name: f, type: free, pose: {position: [1, 0, 0], rotation: {rpy: [0, 0, 1.5707963267948966]}}}
contacts:
  - {finger: f, model: point_with_friction, point: [0, 0.1, 0], normal: [0, 1, 0]}
""")
    k = build_scenario(scenario_from_dict(d)).kinematics()
    # the point (0, 0.1, 0) of the fingertip frame, turned by 90° about z, sits at (0.9, 0, 0)
    np.testing.assert_allclose(k.contact_points[0], [0.9, 0, 0], atol=1e-12)
    np.testing.assert_allclose(k.contact_normals[0], [1, 0, 0], atol=1e-12)


def test_contact_surface_overrides_the_finger_surface_and_links() -> None:
    d = yaml.safe_load("""
object:
  surface: {type: sphere, radius: 1.0}
fingers:
  - name: f
    type: chain
    joints: [{type: revolute, axis: [0, 0, 1]}, {type: revolute, axis: [0, 0, 1], point: [1, 0, 0]}]
    tip: {position: [2, 0, 0]}
    surface: {type: sphere, radius: 0.2}
contacts:
  - {finger: f, model: pure_rolling, eta: {alpha_o: [0, 0], alpha_f: [0, 0], psi: 0}}
  - {finger: f, model: pure_rolling, link: 1, surface: {type: sphere, radius: 0.1},
     eta: {alpha_o: [0, 0.3], alpha_f: [0, 0], psi: 0}}
""")
    g = build_grasp(scenario_from_dict(d))
    assert g.contacts[0].link is None and isinstance(g.contacts[0].surface, Sphere)
    assert g.contacts[0].surface.radius == 0.2
    assert g.contacts[1].link == 1 and g.contacts[1].surface.radius == 0.1  # type: ignore[union-attr]


def test_point_contacts_are_converted_from_base_at_zero_to_the_link_frame() -> None:
    d = yaml.safe_load("""
object: {}
fingers:
  - name: f
    type: chain
    joints: [{type: revolute, axis: [0, 0, 1]}]
    tip: {position: [0.1, 0, 0], rotation: {rpy: [0, 0, 1.5707963267948966]}}
    theta: [0.0]
contacts:
  - {finger: f, model: frictionless, point: [0.1, 0.02, 0], normal: [1, 0, 0]}
""")
    c = build_grasp(scenario_from_dict(d)).contacts[0]
    # tip frame: origin (0.1, 0, 0), axes turned 90° about z ⇒ base (0.1, 0.02, 0) is (0.02, 0, 0)
    np.testing.assert_allclose(c.point, [0.02, 0, 0], atol=1e-15)
    np.testing.assert_allclose(c.normal, [0, -1, 0], atol=1e-15)


def test_theta_given_with_eta_is_checked_and_without_eta_is_located() -> None:
    base = yaml.safe_load(PAPER)
    built = build_scenario(scenario_from_dict(base))
    g_pf = built.state.finger_configs[0]
    given = yaml.safe_load(PAPER)
    R = g_pf[:3, :3]
    given["fingers"][0]["pose"] = {"position": g_pf[:3, 3].tolist(),
                                   "rotation": {"matrix": R.tolist()}}
    again = build_scenario(scenario_from_dict(given))  # η and pose: closure checked, passes
    np.testing.assert_allclose(again.state.finger_configs[0], g_pf, atol=1e-14)
    del given["contacts"][0]["eta"]
    located = build_scenario(scenario_from_dict(given))
    np.testing.assert_allclose(located.state.eta, built.state.eta, atol=1e-9)


def test_theta_found_by_ik_reproduces_the_given_eta() -> None:
    d = yaml.safe_load("""
object:
  surface: {type: sphere, radius: 1.0}
fingers:
  - name: arm
    type: chain
    joints:
      - {type: prismatic, axis: [1, 0, 0]}
      - {type: prismatic, axis: [0, 1, 0]}
      - {type: prismatic, axis: [0, 0, 1]}
      - {type: revolute, axis: [1, 0, 0]}
      - {type: revolute, axis: [0, 1, 0]}
      - {type: revolute, axis: [0, 0, 1]}
    surface: {type: sphere, radius: 0.2}
contacts:
  - {finger: arm, model: rolling, eta: {alpha_o: [0.2, 0.4], alpha_f: [-0.3, 0.1], psi: 0.7}}
""")
    built = build_scenario(scenario_from_dict(d))
    assert built.grasp.closure_residual(built.state)[0] < 1e-9
    assert analyze(built).as_dict()["fingers"][0]["source"] == "inverse_kinematics"


def test_tolerances_are_used() -> None:
    d = yaml.safe_load(PAPER)
    d["tolerances"] = {"closure": 1e-3, "rank": 1e-6}
    r = analyze(build_scenario(scenario_from_dict(d)))
    assert r.rank_tol == 1e-6 and float(r.rank_J_f.tol) == 1e-6
    assert r.as_dict()["tolerances"]["closure"] == 1e-3
    assert analyze(r.built, rank_tol=1e-3).rank_tol == 1e-3


def test_scenario_models_are_frozen() -> None:
    scn = scenario_from_yaml(PAPER)
    with pytest.raises(ValueError, match="frozen"):
        scn.name = "x"  # type: ignore[misc]
    assert se3.check_transform(PoseSpec().as_matrix()).shape == (4, 4)
