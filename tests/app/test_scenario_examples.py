"""Every shipped example loads, builds and analyses; a few numbers checked independently."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from dexkin.app import analyze, analyze_file, build_scenario
from dexkin.io import load_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SCENARIOS = sorted(EXAMPLES.glob("*.yaml"))


def Rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def Ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def Rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_the_required_examples_are_shipped() -> None:
    names = {p.name for p in SCENARIOS}
    assert {"paper_section3.yaml", "classic_point_contacts.yaml", "three_finger_sphere.yaml",
            "four_finger_ellipsoid.yaml"} <= names


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_every_example_analyses(path: Path) -> None:
    result = analyze_file(path)
    d = result.as_dict()
    json.dumps(d, allow_nan=False)  # strict JSON
    assert d["closure_residual"] <= d["tolerances"]["closure"]
    assert len(d["contacts"]) == d["dimensions"]["m"]
    text = result.as_text(str(path))
    assert "classification" in text and "closure" in text


def test_paper_section3() -> None:
    r = analyze_file(EXAMPLES / "paper_section3.yaml")
    g = r.built.grasp
    assert (g.m, g.n, g.cdof) == (2, 12, 4)
    np.testing.assert_array_equal(r.J_f, np.eye(12))
    assert r.J_oc is not None and r.J_oc.shape == (12, 10)
    assert r.G.shape == (6, 8) and r.J_h.shape == (8, 12)
    # contact points on the unit ball, at v_o = 0 and v_o = 2π/3 (v is minus the longitude)
    expected = np.array([[1.0, 0.0, 0.0], [-0.5, -math.sqrt(3) / 2, 0.0]])
    k = r.kinematics
    np.testing.assert_allclose(k.contact_points, expected, atol=1e-7)
    np.testing.assert_allclose(k.contact_normals, expected, atol=1e-7)  # outward = radial
    # the free fingertips were placed by closure: centres 1.2 from the ball's centre
    for cfg in r.built.state.finger_configs:
        assert np.linalg.norm(cfg[:3, 3]) == pytest.approx(1.2)
    assert r.manipulable is True and r.kinematically_determined is True
    assert int(r.rank_J_f.rank) == 12 and r.rank_J_oc is not None and int(r.rank_J_oc.rank) == 10
    c0 = r.built.grasp.contacts[0]
    assert c0.friction is not None and c0.friction.mu == pytest.approx(math.tan(math.pi / 6))
    assert c0.friction.torsional == pytest.approx(0.05)


def test_classic_point_contacts_by_hand() -> None:
    r = analyze_file(EXAMPLES / "classic_point_contacts.yaml")
    th1, th2, th3 = 0.1, -0.4, 0.01
    base = np.array([0.03, 0.0, 0.0])
    R12 = Rz(th1) @ Ry(th2)  # joints 1 and 2 through the base origin; joint 3 slides along x
    # contact 1, on the tip: (0.06, 0, 0) in the base frame at θ = 0 is the tip origin
    p_tip = base + R12 @ np.array([0.06 + th3, 0.0, 0.0])
    # contact 0, on link 2 (moved by joints 1 and 2 only)
    p_link2 = base + R12 @ np.array([0.02, 0.0, 0.005])
    k = r.kinematics
    np.testing.assert_allclose(k.contact_points[1], p_tip, atol=1e-12)
    np.testing.assert_allclose(k.contact_points[0], p_link2, atol=1e-12)
    # the scenario's normals point into the object; reported normals are the object's outward ones
    np.testing.assert_allclose(k.contact_normals[0], -R12 @ [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(k.contact_normals[1], -R12 @ [1, 0, 0], atol=1e-12)
    # the object pose: rpy (0.1, 0, 0) is a rotation about x
    np.testing.assert_allclose(r.built.state.object_pose[:3, :3], Rx(0.1), atol=1e-15)
    # point contacts: J_oc and the section 4 tests are undefined, the rest is reported
    assert r.J_oc is None and r.manipulable is None and r.kinematically_determined is None
    assert r.notes and "point contacts" in r.notes[0]
    assert r.G.shape == (6, 3 + 4) and r.J_h.shape == (7, 3) and r.J_f.shape == (12, 3)
    d = r.as_dict()
    assert d["matrices"]["J_oc"] is None and d["ranks"]["J_oc"] is None
    assert d["classification"]["rank_G"] == 6


def test_three_finger_sphere() -> None:
    scn = load_scenario(EXAMPLES / "three_finger_sphere.yaml")
    assert all(f.type == "chain" and len(f.joints or []) == 3 for f in scn.fingers)
    assert all(f.theta is None for f in scn.fingers)  # θ found by IK from η
    r = analyze(build_scenario(scn))
    g = r.built.grasp
    assert (g.m, g.n, g.cdof) == (3, 9, 6)
    centre = np.array([0.0, 0.0, 0.075])
    p, n = r.kinematics.contact_points, r.kinematics.contact_normals
    np.testing.assert_allclose(np.linalg.norm(p - centre, axis=1), 0.04, atol=1e-9)
    np.testing.assert_allclose(n, (p - centre) / 0.04, atol=1e-7)
    # the joint angles found are within the limits and reproduce the given α_o
    for fin, th in zip(g.fingers, r.built.state.finger_configs, strict=True):
        np.testing.assert_array_equal(fin.within_limits(th), True)
    np.testing.assert_allclose(r.built.state.eta[:, 0], [-0.25, -0.2, -0.3])
    assert r.closure_residual < 1e-9


def test_four_finger_ellipsoid() -> None:
    r = analyze_file(EXAMPLES / "four_finger_ellipsoid.yaml")
    g, st = r.built.grasp, r.built.state
    assert (g.m, g.n) == (4, 12)
    abc = np.array([0.05, 0.035, 0.025])
    g_op = np.linalg.inv(st.object_pose)
    p_obj = (g_op[:3, :3] @ r.kinematics.contact_points.T).T + g_op[:3, 3]
    np.testing.assert_allclose(np.sum((p_obj / abc) ** 2, axis=1), 1.0, atol=1e-9)
    grad = p_obj / abc**2
    n_obj = (g_op[:3, :3] @ r.kinematics.contact_normals.T).T
    np.testing.assert_allclose(n_obj, grad / np.linalg.norm(grad, axis=1, keepdims=True),
                               atol=1e-7)
    src = [c["eta_source"] for c in r.as_dict()["contacts"]]
    assert src == ["given", "located", "located", "given"]
