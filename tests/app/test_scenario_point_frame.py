"""Point contacts given in the palm frame at the stated θ (``frame: palm``, issue 17, item 4).

The same contact given in the finger's base frame at θ = 0 (``frame: base_zero``, the default)
and in the palm frame builds the same grasp: the contact frames the grasp evaluates land on the
given palm-frame points and normals, the tangent axes follow the rule of ``frame_from_normal``
applied in the frame stated, and G, J_h equal the base-frame grasp's (1e-12) once its tangents
are the same — without any change where the two frames pick the same tangent.
"""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from dexkin.app import build_scenario
from dexkin.app.scenario import BuiltScenario
from dexkin.grasp import Grasp
from dexkin.grasp.contacts import frame_from_normal
from dexkin.io import ScenarioError, scenario_from_dict
from dexkin.lie import se3

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TOL = 1e-12


def classic(theta: list[float] | None = None) -> dict[str, Any]:
    data = yaml.safe_load((EXAMPLES / "classic_point_contacts.yaml").read_text())
    if theta is not None:
        data["fingers"][0]["theta"] = theta
    return data


def build(data: dict[str, Any]) -> BuiltScenario:
    return build_scenario(scenario_from_dict(data, base_dir=EXAMPLES))


def in_palm(b: BuiltScenario, data: dict[str, Any]) -> dict[str, Any]:
    """``data`` with every point contact restated in the palm frame at the finger's θ."""
    out = copy.deepcopy(data)
    for c in out["contacts"]:
        i = next(j for j, f in enumerate(data["fingers"]) if f["name"] == c["finger"])
        fin, link = b.grasp.fingers[i], c.get("link")
        chain = fin.serial_chain
        assert chain is not None
        g = (fin.forward_kinematics(b.state.finger_configs[i], link)
             @ se3.inverse(chain.link_frame_at_zero(link)))  # palm <- base frame at θ = 0
        c["point"] = (g[:3, :3] @ np.array(c["point"]) + g[:3, 3]).tolist()
        c["normal"] = (g[:3, :3] @ np.array(c["normal"])).tolist()
        c["frame"] = "palm"
    return out


def with_tangents(grasp: Grasp, like: BuiltScenario) -> Grasp:
    """``grasp`` with each contact's tangent set to the one ``like``'s grasp gives it."""
    contacts = [dataclasses.replace(c, tangent=c2.tangent)  # type: ignore[attr-defined]
                for c, c2 in zip(grasp.contacts, like.grasp.contacts, strict=True)]
    return Grasp(list(grasp.fingers), contacts, object_surface=grasp.object_surface,
                 object_surface_pose=grasp.object_surface_pose)


def test_palm_frame_contact_lands_where_given() -> None:
    base = build(classic())
    data = in_palm(base, classic())
    palm = build(data)
    kin = palm.kinematics()
    for k, c in enumerate(data["contacts"]):
        g_pc = kin.g_palm_contact[k]
        np.testing.assert_allclose(g_pc[:3, 3], c["point"], rtol=0, atol=TOL)
        n = np.array(c["normal"]) / np.linalg.norm(c["normal"])
        np.testing.assert_allclose(g_pc[:3, 2], n, rtol=0, atol=TOL)
        # the tangent axes are chosen in the frame stated (the palm), by frame_from_normal's rule
        np.testing.assert_allclose(g_pc[:3, :3], frame_from_normal(c["point"], n)[:3, :3],
                                   rtol=0, atol=TOL)
        # and the base-frame contact is the same point and normal
        g_b = base.kinematics().g_palm_contact[k]
        np.testing.assert_allclose(g_b[:3, 3], g_pc[:3, 3], rtol=0, atol=TOL)
        np.testing.assert_allclose(g_b[:3, 2], g_pc[:3, 2], rtol=0, atol=TOL)


@pytest.mark.parametrize("theta", [[0.1, -0.4, 0.01], [-1.2, 0.9, -0.03], [0.0, 0.0, 0.0]])
def test_same_contact_both_ways_same_grasp(theta: list[float]) -> None:
    base = build(classic(theta))
    palm = build(in_palm(base, classic(theta)))
    same = with_tangents(base.grasp, palm)  # the base-frame contacts with the palm's tangents
    kin_b = same.kinematics(base.state)
    kin_p = palm.kinematics()
    np.testing.assert_allclose(kin_p.G, kin_b.G, rtol=0, atol=TOL)
    np.testing.assert_allclose(kin_p.J_h, kin_b.J_h, rtol=0, atol=TOL)
    assert np.abs(kin_p.J_h).max() > 1e-3  # a grasp that moves


def test_same_frame_rule_same_grasp_unchanged() -> None:
    # Joints 1, 2 at 0 and a base without rotation: the palm frame is the base frame translated,
    # both pick the same tangents and the files build the same G and J_h as given.
    theta = [0.0, 0.0, 0.02]
    base = build(classic(theta))
    palm = build(in_palm(base, classic(theta)))
    np.testing.assert_allclose(palm.kinematics().G, base.kinematics().G, rtol=0, atol=TOL)
    np.testing.assert_allclose(palm.kinematics().J_h, base.kinematics().J_h, rtol=0, atol=TOL)


def test_default_is_base_zero() -> None:
    data = classic()
    explicit = copy.deepcopy(data)
    for c in explicit["contacts"]:
        c["frame"] = "base_zero"
    a, b = build(data), build(explicit)
    np.testing.assert_array_equal(a.kinematics().G, b.kinematics().G)
    np.testing.assert_array_equal(a.kinematics().J_h, b.kinematics().J_h)


def free_finger(frame: str, pose: bool = True) -> dict[str, Any]:
    f: dict[str, Any] = {"name": "f", "type": "free"}
    if pose:
        f["pose"] = {"position": [0.1, 0.2, 0.3], "rotation": {"rpy": [0.3, -0.2, 1.1]}}
    return {"object": {"pose": {"position": [0.0, 0.0, 0.1]}}, "fingers": [f],
            "contacts": [{"finger": "f", "model": "point_with_friction", "frame": frame,
                          "point": [0.01, 0.02, 0.0], "normal": [0.0, 0.3, 1.0]}]}


def test_free_finger_palm_frame() -> None:
    tip = build(free_finger("base_zero"))   # a free finger's base_zero is its fingertip frame
    g = free_finger("palm")
    g_pf = tip.kinematics().g_palm_contact[0]
    g["contacts"][0]["point"] = g_pf[:3, 3].tolist()
    g["contacts"][0]["normal"] = g_pf[:3, 2].tolist()
    palm = build(g)
    same = with_tangents(tip.grasp, palm)
    np.testing.assert_allclose(palm.kinematics().G, same.kinematics(tip.state).G, rtol=0, atol=TOL)
    np.testing.assert_allclose(palm.kinematics().J_h, same.kinematics(tip.state).J_h, rtol=0,
                               atol=TOL)


@pytest.mark.parametrize(("edit", "message"), [
    (lambda d: d["contacts"][0].update(frame="palmm"),
     "contacts[0].frame: Input should be 'base_zero' or 'palm'; got 'palmm'"),
    (lambda d: d["fingers"][0].pop("theta") and d["contacts"][0].update(frame="palm"),
     "fingers[0]: a chain finger needs theta"),  # refused by the schema already
    (lambda d: d["fingers"][0].update(theta=[0.1]) or d["contacts"][0].update(frame="palm"),
     "fingers[0].theta: needs one value per joint (3"),
])
def test_errors_one_line(edit: Any, message: str) -> None:
    data = classic()
    edit(data)
    with pytest.raises(ScenarioError) as info:
        build(data)
    text = str(info.value)
    assert "\n" not in text
    assert message in text


def test_frame_on_surface_contact_is_refused() -> None:
    data = yaml.safe_load((EXAMPLES / "three_finger_sphere.yaml").read_text())
    data["contacts"][0]["frame"] = "palm"
    with pytest.raises(ScenarioError) as info:
        build(data)
    assert "\n" not in str(info.value)
    assert "contacts[0].frame: frame says where a point contact's point and normal are given" \
        in str(info.value)


def test_palm_frame_needs_a_stated_pose() -> None:
    # the pose would follow by closure from the surface contact: not yet known for the point one
    data = free_finger("palm", pose=False)
    data["object"]["surface"] = {"type": "sphere", "radius": 0.05}
    data["fingers"][0]["surface"] = {"type": "sphere", "radius": 0.01}
    data["contacts"].insert(0, {"finger": "f", "model": "pure_rolling",
                                "eta": {"alpha_o": [0.3, 0.2], "alpha_f": [0.1, 0.0], "psi": 0}})
    with pytest.raises(ScenarioError) as info:
        build(data)
    assert str(info.value) == (
        "contacts[1].frame: a point contact in frame: palm is placed at the finger's stated "
        "pose; give fingers[0].pose, or the point and normal in frame: base_zero")


def test_mjcf_coupled_fingers_palm_frame() -> None:
    """The Shadow-like hand's coupled fingers: point contacts at the example's contact points,
    given in the palm frame, land there; given in the tip frames (base_zero of a link frame,
    restated), they build the same G and J_h with the same tangents."""
    pytest.importorskip("mujoco")
    data = yaml.safe_load((EXAMPLES / "hand_shadow_like_ellipsoid.yaml").read_text())
    located = build(data).kinematics()
    data.pop("object")
    data["object"] = {"pose": {"position": [0.04, 0.0, 0.02]}}
    for k, c in enumerate(data["contacts"]):
        c["point"] = located.contact_points[k].tolist()
        c["normal"] = (-located.contact_normals[k]).tolist()  # into the object
        c["frame"] = "palm"
    palm = build(data)
    kin = palm.kinematics()
    np.testing.assert_allclose(kin.contact_points, located.contact_points, rtol=0, atol=TOL)
    np.testing.assert_allclose(kin.contact_normals, located.contact_normals, rtol=0, atol=TOL)
    base = in_palm_inverse(palm, data)
    same = with_tangents(base.grasp, palm)
    np.testing.assert_allclose(kin.G, same.kinematics(base.state).G, rtol=0, atol=TOL)
    np.testing.assert_allclose(kin.J_h, same.kinematics(base.state).J_h, rtol=0, atol=TOL)
    assert kin.J_h.shape == (15, 18)  # the coupled joints' columns merged


def in_palm_inverse(b: BuiltScenario, data: dict[str, Any]) -> BuiltScenario:
    """``data``'s palm-frame point contacts restated in the base frame at θ = 0, built."""
    out = copy.deepcopy(data)
    for i, c in enumerate(out["contacts"]):
        fin = b.grasp.fingers[i]
        chain = fin.serial_chain
        assert chain is not None
        g = (chain.link_frame_at_zero(None)
             @ se3.inverse(fin.forward_kinematics(b.state.finger_configs[i], None)))
        c["point"] = (g[:3, :3] @ np.array(c["point"]) + g[:3, 3]).tolist()
        c["normal"] = (g[:3, :3] @ np.array(c["normal"])).tolist()
        c["frame"] = "base_zero"
    return build(out)
