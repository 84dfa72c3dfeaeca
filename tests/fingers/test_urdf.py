"""URDF import: the same kinematics as the equivalent PoE chains, link frames, mimic joints,
collision primitives as surfaces, shipped hands, scenarios, and clear errors for bad files."""

from __future__ import annotations

import builtins
import math
import textwrap
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

pytest.importorskip("yourdfpy", reason="URDF import needs yourdfpy: pip install 'dexkin[urdf]'")

from dexkin.app import analyze, build_scenario
from dexkin.exceptions import MissingDependencyError, UrdfError
from dexkin.fingers import (
    SHIPPED_HANDS,
    Joint,
    SerialChain,
    UrdfFinger,
    UrdfModel,
    finger_from_urdf,
    hand_from_urdf,
    inverse_kinematics,
    load_urdf,
    shipped_hand_path,
)
from dexkin.io import ScenarioError, load_scenario
from dexkin.lie import se3
from dexkin.surfaces import Cylinder, Plane, Sphere

RNG = np.random.default_rng(7)
EXAMPLES_DIR = Path(__file__).resolve().parents[2] / "examples"

# A finger exercising every joint type: rotated origins, a non-unit axis, fixed joints before,
# inside and after the moving ones, a prismatic and a continuous joint.
TEST_URDF = """
<robot name="test_finger">
  <link name="palm"/>
  <link name="mount"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="l2b"/>
  <link name="l3"/>
  <link name="l4"/>
  <link name="tip">
    <collision name="pad"><origin xyz="0.001 0 0.002" rpy="0.3 0 0"/>
      <geometry><sphere radius="0.01"/></geometry></collision>
    <collision><origin xyz="0 0 -0.01"/>
      <geometry><capsule radius="0.008" length="0.03"/></geometry></collision>
    <collision><origin xyz="0 0.002 0" rpy="0 0.2 0"/>
      <geometry><cylinder radius="0.009" length="0.02"/></geometry></collision>
    <collision><origin xyz="0.001 0 0"/>
      <geometry><box size="0.02 0.03 0.04"/></geometry></collision>
    <collision><geometry><mesh filename="tip.stl"/></geometry></collision>
  </link>
  <link name="sensor"/>
  <joint name="mount_fixed" type="fixed"><parent link="palm"/><child link="mount"/>
    <origin xyz="0.05 0.01 0.002" rpy="0.1 -0.2 0.3"/></joint>
  <joint name="j1" type="revolute"><parent link="mount"/><child link="l1"/>
    <origin xyz="0 0 0.01" rpy="0 0 0.5"/><axis xyz="0 0 2"/>
    <limit lower="-1.0" upper="1.0" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.01 0 0.02" rpy="1.5707963267948966 0 0"/><axis xyz="0 1 1"/>
    <limit lower="-0.5" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="mid_fixed" type="fixed"><parent link="l2"/><child link="l2b"/>
    <origin xyz="0 0.03 0" rpy="0 0.4 0"/></joint>
  <joint name="j3" type="prismatic"><parent link="l2b"/><child link="l3"/>
    <origin xyz="0 0 0.01"/><axis xyz="1 0 0"/>
    <limit lower="-0.01" upper="0.02" effort="1" velocity="1"/></joint>
  <joint name="j4" type="continuous"><parent link="l3"/><child link="l4"/>
    <origin xyz="0.02 0.005 0" rpy="-0.3 0.2 0.1"/><axis xyz="1 0 0"/></joint>
  <joint name="tip_fixed" type="fixed"><parent link="l4"/><child link="tip"/>
    <origin xyz="0 0 0.025" rpy="0 0 0.7"/></joint>
  <joint name="sensor_fixed" type="fixed"><parent link="l2"/><child link="sensor"/>
    <origin xyz="0.002 0 0.01" rpy="0.5 0 0"/></joint>
</robot>
"""


def urdf_chain_pose(model: UrdfModel, top: str, link: str, q: dict[str, float]) -> np.ndarray:
    """The URDF definition applied literally, with SciPy rotations: g = Π origin · motion(q)."""
    chain = []
    cur = link
    parent = {j.child: j for j in model.urdf.robot.joints}
    while cur != top:
        j = parent[cur]
        chain.append(j)
        cur = j.parent
    g = np.eye(4)
    for j in reversed(chain):
        origin = np.eye(4) if j.origin is None else j.origin
        M = np.eye(4)
        axis = np.asarray(j.axis, float) / np.linalg.norm(j.axis)
        if j.type in ("revolute", "continuous"):
            M[:3, :3] = Rotation.from_rotvec(axis * q.get(j.name, 0.0)).as_matrix()
        elif j.type == "prismatic":
            M[:3, 3] = axis * q.get(j.name, 0.0)
        g = g @ origin @ M
    return g


def random_theta(f, n=None):
    lim = np.where(np.isfinite(f.joint_limits), f.joint_limits, [-np.pi, np.pi])
    size = (f.dof,) if n is None else (n, f.dof)
    return RNG.uniform(lim[:, 0], lim[:, 1], size=size)


def fd_body_jacobian(f, th, eps=1e-6):
    """Central differences on SE(3): column j = log(g⁻¹ g(θ + ε e_j)) − log(g⁻¹ g(θ − ε e_j))."""
    g = f.forward_kinematics(th)
    cols = []
    for j in range(f.dof):
        e = np.zeros(f.dof)
        e[j] = eps
        plus = se3.log(se3.inverse(g) @ f.forward_kinematics(th + e))
        minus = se3.log(se3.inverse(g) @ f.forward_kinematics(th - e))
        cols.append((plus - minus) / (2 * eps))
    return np.stack(cols, axis=-1)


@pytest.fixture(scope="module")
def model() -> UrdfModel:
    return UrdfModel.from_string(TEST_URDF, source="test.urdf")


@pytest.fixture(scope="module")
def finger(model) -> UrdfFinger:
    return model.finger("palm", "tip", name="test")


# ---------------------------------------------------------------------------- kinematics

def test_forward_kinematics_is_the_urdf_definition(model, finger) -> None:
    assert finger.dof == 4 and finger.joint_types == ("revolute", "revolute", "prismatic",
                                                      "revolute")
    assert finger.joint_names == ("j1", "j2", "j3", "j4")
    assert finger.joint_limits[3].tolist() == [-math.inf, math.inf]  # continuous
    assert finger.joint_limits[2].tolist() == [-0.01, 0.02]
    for th in random_theta(finger, 10):
        q = dict(zip(finger.joint_names, th, strict=True))
        expected = urdf_chain_pose(model, "palm", "tip", q)
        np.testing.assert_allclose(finger.forward_kinematics(th), expected, atol=1e-14)
        for ln in ("l1", "l2", "l2b", "l3", "l4", "sensor", "mount", "palm"):
            np.testing.assert_allclose(finger.urdf_link_pose(th, ln),
                                       urdf_chain_pose(model, "palm", ln, q), atol=1e-14)


def test_body_jacobian_matches_finite_differences_on_se3(finger) -> None:
    for th in random_theta(finger, 5):
        np.testing.assert_allclose(finger.body_jacobian(th), fd_body_jacobian(finger, th),
                                   atol=1e-8)


def test_urdf_finger_is_the_equivalent_poe_chain(finger) -> None:
    """Without mimic joints a UrdfFinger is exactly the SerialChain of its joints."""
    poe = SerialChain(finger.joints, tip=finger.tip, base=finger.base, name="poe")
    th = random_theta(finger, 8)
    for link in (None, 0, 1, 2, 3, 4):
        np.testing.assert_array_equal(finger.forward_kinematics(th, link),
                                      poe.forward_kinematics(th, link))
        np.testing.assert_array_equal(finger.body_jacobian(th, link), poe.body_jacobian(th, link))
    assert not finger.has_mimic and finger.num_links == 5


def test_shipped_three_finger_hand_is_the_hand_written_poe_hand() -> None:
    """The URDF hand against PoE fingers written from its description: bases 7 cm from the
    palm axis, 120° apart, x pointing at the axis; abduction about x at 1 cm, flexion about y
    at 2.5 cm and 7.5 cm; fingertip-sphere centre at 11.5 cm."""
    fingers = hand_from_urdf(shipped_hand_path("three_finger"), "palm",
                             {f"f{i}": f"f{i}_tip" for i in (1, 2, 3)})
    for i, f in enumerate(fingers):
        phi = 2 * np.pi * i / 3
        base = se3.from_rotation_translation(Rotation.from_euler("z", phi + np.pi).as_matrix(),
                                             [0.07 * np.cos(phi), 0.07 * np.sin(phi), 0])
        poe = SerialChain([Joint.revolute([1, 0, 0], [0, 0, 0.01], limits=(-0.6, 0.6)),
                           Joint.revolute([0, 1, 0], [0, 0, 0.025], limits=(-0.5, 1.6)),
                           Joint.revolute([0, 1, 0], [0, 0, 0.075], limits=(-0.3, 1.8))],
                          tip=se3.from_rotation_translation(np.eye(3), [0, 0, 0.115]),
                          base=base)
        th = random_theta(f, 20)
        np.testing.assert_allclose(f.forward_kinematics(th), poe.forward_kinematics(th),
                                   atol=1e-14)
        np.testing.assert_allclose(f.body_jacobian(th), poe.body_jacobian(th), atol=1e-14)
        np.testing.assert_array_equal(f.joint_limits, poe.joint_limits)


def test_shipped_hands() -> None:
    assert set(SHIPPED_HANDS) == {"three_finger", "four_finger_16dof"}
    hand = hand_from_urdf("dexkin:four_finger_16dof", "palm",
                          {n: f"{n}_tip" for n in ("index", "middle", "ring", "thumb")})
    assert [f.dof for f in hand] == [4, 4, 4, 4]
    for f in hand:
        fs = f.collision_surface()
        assert isinstance(fs.surface, Sphere) and fs.surface.radius == 0.012 and fs.link is None
        np.testing.assert_allclose(fs.pose[:3, 3], 0, atol=1e-15)   # centred on the tip frame
        np.testing.assert_allclose(fs.pose[:3, 2], [0, -1, 0], atol=1e-15)  # poles on ±y
    # Realistic size: the middle finger reaches 13.55 cm (sphere centre) when straight.
    assert hand[1].forward_kinematics(np.zeros(4))[2, 3] == pytest.approx(0.1355)
    # Finger length and fingertip radius of the three-finger hand.
    f1 = finger_from_urdf(shipped_hand_path("three_finger"), "palm", "f1_tip")
    assert f1.collision_surface().surface.radius == 0.01
    with pytest.raises(UrdfError, match="no shipped hand named 'five_finger'; shipped hands: "):
        shipped_hand_path("five_finger")


def test_batched_shapes_match_unbatched(finger) -> None:
    for shape in [(), (1,), (3, 2)]:
        th = random_theta(finger, int(np.prod(shape)) if shape else None)
        th = th.reshape(shape + (4,))
        g, J = finger.pose_and_jacobian(th)
        assert g.shape == shape + (4, 4) and J.shape == shape + (6, 4)
        flat = th.reshape(-1, 4)
        for i, t in enumerate(flat):
            np.testing.assert_allclose(g.reshape(-1, 4, 4)[i], finger.forward_kinematics(t))
        gl = finger.urdf_link_pose(th, "sensor")
        assert gl.shape == shape + (4, 4)


def test_link_frames_map_urdf_links_onto_dexkin_links(model, finger) -> None:
    """link_frame gives dexkin's link and the offset; the offset is the URDF link's pose in the
    base frame at θ = 0, and a link off the path (by a fixed joint) is found too."""
    for ln, k in [("palm", 0), ("mount", 0), ("l1", 1), ("l2", 2), ("l2b", 2), ("sensor", 2),
                  ("l3", 3), ("l4", 4), ("tip", 4)]:
        kk, off = finger.link_frame(ln)
        assert kk == k, ln
        g_base_l = se3.inverse(finger.base) @ urdf_chain_pose(model, "palm", ln, {})
        np.testing.assert_allclose(off, g_base_l, atol=1e-15)
    th = random_theta(finger)
    # Jacobian of a URDF link frame = Ad(offset)⁻¹ J_k, checked by finite differences.
    eps = 1e-6
    g = finger.urdf_link_pose(th, "sensor")
    fd = np.stack([(se3.log(se3.inverse(g) @ finger.urdf_link_pose(th + eps * e, "sensor"))
                    - se3.log(se3.inverse(g) @ finger.urdf_link_pose(th - eps * e, "sensor")))
                   / (2 * eps) for e in np.eye(4)], axis=-1)
    np.testing.assert_allclose(finger.urdf_link_jacobian(th, "sensor"), fd, atol=1e-8)
    with pytest.raises(UrdfError, match=r"no link named 'l22'.*did you mean 'l2'"):
        finger.link_frame("l22")


def test_base_pose_and_tip_offset(model) -> None:
    g_pb = se3.exp(np.array([0.1, -0.2, 0.3, 0.2, 0.1, -0.4]))
    off = se3.from_rotation_translation(np.eye(3), [0, 0, 0.005])
    f0 = model.finger("palm", "tip")
    f = model.finger("palm", "tip", base=g_pb, tip_offset=off)
    th = random_theta(f)
    np.testing.assert_allclose(f.forward_kinematics(th), g_pb @ f0.forward_kinematics(th) @ off,
                               atol=1e-14)
    np.testing.assert_allclose(f.urdf_link_pose(th, "tip"), g_pb @ f0.forward_kinematics(th),
                               atol=1e-14)
    assert f.name == "tip"  # default name: the tip link


def test_inverse_kinematics_works_on_urdf_fingers() -> None:
    f = finger_from_urdf("dexkin:three_finger", "palm", "f2_tip")
    th = np.array([0.2, 0.4, 0.9])
    res = inverse_kinematics(f, f.forward_kinematics(th), weights=[1, 1, 1, 0, 0, 0],
                             theta0=[0.1, 0.3, 0.7])
    assert res.converged
    np.testing.assert_allclose(f.forward_kinematics(res.theta)[:3, 3],
                               f.forward_kinematics(th)[:3, 3], atol=1e-10)


# ---------------------------------------------------------------------------- mimic joints

MIMIC_URDF = """
<robot name="mimic_finger">
  <link name="base"/><link name="a"/><link name="b"/><link name="c"/>
  <joint name="q1" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.02"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="q2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.05" rpy="0.2 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="2" effort="1" velocity="1"/>
    <mimic joint="q1" multiplier="0.8" offset="0.1"/></joint>
  <joint name="q3" type="revolute"><parent link="b"/><child link="c"/>
    <origin xyz="0 0 0.04"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="2" effort="1" velocity="1"/>
    <mimic joint="q2" multiplier="-0.5"/></joint>
</robot>
"""


def test_mimic_joints_follow_their_leader() -> None:
    """q2 = 0.8 q1 + 0.1 and q3 = −0.5 q2 (a mimic of a mimic): one independent joint; the
    Jacobian column carries the mimic contributions (checked by finite differences)."""
    m = UrdfModel.from_string(MIMIC_URDF, source="mimic.urdf")
    f = m.finger("base", "c")
    assert f.dof == 1 and f.num_links == 4 and f.has_mimic
    assert f.moving_joint_names == ("q1", "q2", "q3") and f.joint_names == ("q1",)
    np.testing.assert_allclose(f.mimic_matrix, [[1], [0.8], [-0.4]])
    np.testing.assert_allclose(f.mimic_offsets, [0, 0.1, -0.05])
    for q1 in (-0.7, 0.0, 0.4, 1.2):
        q = {"q1": q1, "q2": 0.8 * q1 + 0.1, "q3": -0.5 * (0.8 * q1 + 0.1)}
        np.testing.assert_allclose(f.forward_kinematics([q1]), urdf_chain_pose(m, "base", "c", q),
                                   atol=1e-14)
        np.testing.assert_allclose(f.urdf_link_pose([q1], "b"), urdf_chain_pose(m, "base", "b", q),
                                   atol=1e-14)
        np.testing.assert_allclose(f.body_jacobian([q1]), fd_body_jacobian(f, np.array([q1])),
                                   atol=1e-8)
        np.testing.assert_allclose(f.urdf_configuration([q1]), [q["q1"], q["q2"], q["q3"]])
    # dexkin's convention holds: at θ = 0 the link frames are the base frame.
    np.testing.assert_allclose(f.forward_kinematics([0.0], 2), np.eye(4), atol=1e-15)
    # Links count the moving joints, mimic joints included.
    assert f.link_frame("b")[0] == 2 and f.body_jacobian([0.3], 1).shape == (6, 1)


def test_mimic_of_a_joint_outside_the_finger_is_refused() -> None:
    text = MIMIC_URDF.replace('<mimic joint="q1" multiplier="0.8" offset="0.1"/>',
                              '<mimic joint="elsewhere" multiplier="0.8" offset="0.1"/>')
    with pytest.raises(UrdfError, match="joint 'q2' mimics 'elsewhere', which is not a moving "
                                        "joint on this finger's path"):
        UrdfModel.from_string(text).finger("base", "c")


# ---------------------------------------------------------------------------- surfaces

def test_collision_primitives_become_surfaces(finger) -> None:
    _, off = finger.link_frame("tip")
    g_tip_link = se3.inverse(finger.tip) @ off  # the identity: the tip frame is the tip link's
    np.testing.assert_allclose(g_tip_link, np.eye(4), atol=1e-15)
    s = finger.collision_surface()              # sphere, its origin
    assert isinstance(s.surface, Sphere) and s.link is None and "sphere r = 0.01" in s.source
    np.testing.assert_allclose(s.pose[:3, 3], [0.001, 0, 0.002], atol=1e-15)
    np.testing.assert_allclose(s.pose[:3, :3], Rotation.from_euler("x", 0.3).as_matrix(),
                               atol=1e-15)
    cap = finger.collision_surface(index=1)     # capsule → the sphere of its +z end cap
    assert isinstance(cap.surface, Sphere) and cap.surface.radius == 0.008
    np.testing.assert_allclose(cap.pose[:3, 3], [0, 0, -0.01 + 0.015], atol=1e-15)
    cap_low = finger.collision_surface(index=1, end="-z")
    np.testing.assert_allclose(cap_low.pose[:3, 3], [0, 0, -0.01 - 0.015], atol=1e-15)
    cyl = finger.collision_surface(index=2)
    assert isinstance(cyl.surface, Cylinder) and cyl.surface.half_length == 0.01
    np.testing.assert_allclose(cyl.pose[:3, 2], Rotation.from_euler("y", 0.2).as_matrix()[:, 2],
                               atol=1e-15)
    for face, normal, centre in [("+x", [1, 0, 0], [0.011, 0, 0]), ("-y", [0, -1, 0],
                                                                    [0.001, -0.015, 0]),
                                 ("+z", [0, 0, 1], [0.001, 0, 0.02]),
                                 ("-z", [0, 0, -1], [0.001, 0, -0.02])]:
        box = finger.collision_surface(index=3, face=face)
        assert isinstance(box.surface, Plane)
        np.testing.assert_allclose(box.pose[:3, 2], normal, atol=1e-15)
        np.testing.assert_allclose(box.pose[:3, 3], centre, atol=1e-15)
    # A mesh becomes a MeshSurface (tests/fingers/test_urdf_mesh.py); from text it has no file.
    with pytest.raises(UrdfError, match=r"mesh 'tip\.stl' is relative to the URDF file, but "
                       r"the URDF was given as text"):
        finger.collision_surface(index=4)
    with pytest.raises(UrdfError, match="has 5 <collision> elements; got index 7"):
        finger.collision_surface(index=7)
    with pytest.raises(UrdfError, match="unknown box face 'x'"):
        finger.collision_surface(index=3, face="x")
    R = Rotation.from_euler("x", np.pi / 2).as_matrix()
    turned = finger.collision_surface(rotation=R)
    np.testing.assert_allclose(turned.pose[:3, :3], s.pose[:3, :3] @ R, atol=1e-15)


def test_collision_surface_on_an_intermediate_link() -> None:
    text = TEST_URDF.replace('<link name="l3"/>', '<link name="l3"><collision><origin '
                             'xyz="0.003 0 0"/><geometry><sphere radius="0.005"/></geometry>'
                             '</collision></link>')
    f = UrdfModel.from_string(text).finger("palm", "tip")
    s = f.collision_surface("l3")
    assert s.link == 3
    th = random_theta(f)
    # The surface centre, carried by dexkin's link 3, is where the URDF puts it.
    g = f.forward_kinematics(th, 3) @ s.pose
    np.testing.assert_allclose(g[:3, 3], se3.transform_points(f.urdf_link_pose(th, "l3"),
                                                              [0.003, 0, 0]), atol=1e-15)


# ---------------------------------------------------------------------------- hands

def test_hand_fingers_share_the_palm() -> None:
    hand = hand_from_urdf("dexkin:three_finger", "palm", ["f1_tip", "f2_tip", "f3_tip"])
    assert [f.name for f in hand] == ["f1_tip", "f2_tip", "f3_tip"]
    # Each finger's base is its mount (the parent of its first moving joint) in the palm.
    for f in hand:
        assert np.isclose(np.linalg.norm(f.base[:2, 3]), 0.07)
    text = MIMIC_URDF.replace("</robot>", '<link name="d"/><joint name="q4" type="fixed">'
                              '<parent link="b"/><child link="d"/></joint></robot>')
    with pytest.raises(UrdfError, match="fingers 'c' and 'd' share the moving joint 'q1'"):
        hand_from_urdf(UrdfModel.from_string(text), "base", ["c", "d"])


# ---------------------------------------------------------------------------- errors

@pytest.mark.parametrize(("text", "match"), [
    ("<robot name='r'><link name='a'>", "not well-formed XML"),
    ("<model name='r'/>", "the root element must be <robot>; got <model>"),
    ("<robot><link name='a'/></robot>", "needs a name attribute"),
    ("<robot name='r'/>", "the URDF has no <link>"),
    ("<robot name='r'><link name='a'/><joint name='j' type='fixed'><parent link='a'/>"
     "<child link='bb'/></joint></robot>", "joint 'j' names child link 'bb', which is not a "
                                           "<link> of the URDF"),
    ("<robot name='r'><link name='a'/><link name='b'/><joint name='j' type='fixed'>"
     "<child link='b'/></joint></robot>", "yourdfpy cannot read the URDF"),
    ("<robot name='r'><link name='a'/><link name='b'/>"
     "<joint name='j1' type='fixed'><parent link='a'/><child link='b'/></joint>"
     "<joint name='j2' type='fixed'><parent link='b'/><child link='a'/></joint></robot>",
     "link 'a' is the child of two joints|cycle"),
    ("<robot name='r'><link name='a'><collision><geometry><capsule radius='x' length='1'/>"
     "</geometry></collision></link></robot>", "a <capsule> needs numeric radius and length"),
    ("<robot name='r'><link name='a'><collision><geometry><cone radius='1'/>"
     "</geometry></collision></link></robot>", "yourdfpy cannot read the URDF"),
])
def test_malformed_urdf_text(text, match) -> None:
    with pytest.raises(UrdfError, match=match):
        UrdfModel.from_string(text)


def _one_joint(joint: str) -> str:
    return (f"<robot name='r'><link name='a'/><link name='b'/>{joint}</robot>")


@pytest.mark.parametrize(("joint", "match"), [
    ("<joint name='j' type='revolute'><parent link='a'/><child link='b'/></joint>",
     "revolute joint 'j' has no <limit>; the URDF specification requires"),
    ("<joint name='j' type='prismatic'><parent link='a'/><child link='b'/>"
     "<limit effort='1' velocity='1'/></joint>", "has a <limit> without lower and upper"),
    ("<joint name='j' type='revolute'><parent link='a'/><child link='b'/>"
     "<limit lower='1' upper='1' effort='1' velocity='1'/></joint>",
     "limits lower = 1 ≥ upper = 1"),
    ("<joint name='j' type='floating'><parent link='a'/><child link='b'/></joint>",
     "joint 'j' has type 'floating'; supported: revolute, continuous, prismatic, fixed"),
    ("<joint name='j' type='continuous'><parent link='a'/><child link='b'/>"
     "<axis xyz='0 0 0'/></joint>", "joint 'j' has an invalid axis"),
    ("<joint name='j' type='fixed'><parent link='a'/><child link='b'/></joint>",
     "the path has no moving joint"),
])
def test_unconvertible_chains(joint, match) -> None:
    m = UrdfModel.from_string(_one_joint(joint))
    with pytest.raises(UrdfError, match=match):
        m.finger("a", "b")


def test_bad_links_and_files(tmp_path, model) -> None:
    with pytest.raises(UrdfError, match=r"no link named 'tipp' \(tip link\) \(did you mean "
                                        "'tip'"):
        model.finger("palm", "tipp")
    with pytest.raises(UrdfError, match="link 'palm' is not below link 'tip'"):
        model.finger("tip", "palm")
    with pytest.raises(UrdfError, match=r"URDF file not found: .*nope\.urdf"):
        load_urdf(tmp_path / "nope.urdf")
    with pytest.raises(UrdfError, match="is a directory, not a URDF file"):
        load_urdf(tmp_path)
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(UrdfError, match=r"bad.urdf: not well-formed XML"):
        load_urdf(bad)


def test_missing_yourdfpy_gives_a_one_line_install_hint(monkeypatch) -> None:
    real = builtins.__import__

    def fake(name, *args, **kwargs):
        if name == "yourdfpy":
            raise ImportError("no yourdfpy")
        return real(name, *args, **kwargs)
    monkeypatch.setattr(builtins, "__import__", fake)
    with pytest.raises(MissingDependencyError,
                       match=r"URDF import needs the yourdfpy package: pip install "
                             r"'dexkin\[urdf\]'"):
        UrdfModel.from_string(TEST_URDF)


# ---------------------------------------------------------------------------- scenarios

EXAMPLES = ["hand_three_finger_sphere.yaml", "hand_four_finger_cylinder.yaml",
            "hand_four_finger_ellipsoid.yaml"]


@pytest.mark.parametrize("name", EXAMPLES)
def test_hand_examples_load_and_analyze(name) -> None:
    built = build_scenario(load_scenario(EXAMPLES_DIR / name))
    result = analyze(built)
    assert float(np.max(built.kinematics().closure_residual)) < 1e-9
    data = result.as_dict()
    assert data["kinematically_determined"] is True
    assert all(f["type"] == "urdf" for f in data["fingers"])
    assert all(c["eta_source"] == "located" for c in data["contacts"])
    # The located contacts touch: fingertip centre at r from the contact point.
    kin = built.kinematics()
    for k, c in enumerate(built.grasp.contacts):
        centre = (kin.g_palm_link[k] @ c.surface_pose)[:3, 3]
        assert np.linalg.norm(centre - kin.contact_points[k]) == pytest.approx(
            c.surface.radius, rel=1e-9)


def _write(tmp_path, body: str, urdf_text: str = TEST_URDF):
    d = tmp_path / "models"
    d.mkdir(exist_ok=True)
    (d / "finger.urdf").write_text(urdf_text)
    p = tmp_path / "scn.yaml"
    p.write_text(textwrap.dedent(body))
    return p


SCN = """
object:
  surface: {type: sphere, radius: 0.02}
  pose: {position: [0.1, 0.0, 0.05]}
fingers:
  - {name: f, type: urdf, urdf: models/finger.urdf, base_link: palm, tip_link: tip,
     theta: [0.1, 0.2, 0.005, 0.3]%s}
contacts:
  - {finger: f, model: pure_rolling%s}
"""


def test_scenario_urdf_path_is_relative_to_the_scenario_and_the_collision_is_the_surface(
        tmp_path, monkeypatch) -> None:
    """A URDF finger whose object is placed on its fingertip sphere (so that it touches);
    the working directory is elsewhere, the path resolves against the scenario's folder."""
    f = load_urdf_text_finger()
    th = np.array([0.1, 0.2, 0.005, 0.3])
    s = f.collision_surface()
    g_pc = f.forward_kinematics(th) @ s.pose
    centre = g_pc[:3, 3] + 0.03 * g_pc[:3, 0]
    body = SCN.replace("position: [0.1, 0.0, 0.05]", f"position: {centre.tolist()}") % ("", "")
    p = _write(tmp_path, body)
    monkeypatch.chdir(tmp_path.parent)
    built = build_scenario(load_scenario(p))
    c = built.grasp.contacts[0]
    assert isinstance(c.surface, Sphere) and c.link is None
    np.testing.assert_allclose(c.surface_pose, s.pose)
    assert built.grasp.fingers[0].dof == 4


def load_urdf_text_finger() -> UrdfFinger:
    return UrdfModel.from_string(TEST_URDF).finger("palm", "tip")


@pytest.mark.parametrize(("finger_extra", "contact_extra", "match"), [
    ("", ", link: 2", "contacts\\[0\\].link: the surface of finger 'f' .* is on link None"),
    (", collision: {index: 4}", "", "fingers\\[0\\].collision: .*is a mesh"),
    (", collision: {index: 0}, surface: {type: sphere, radius: 0.01}", "",
     "give surface or collision"),
    (", collision: {link: l1}", "", "link 'l1' of finger 'f' has no <collision> element"),
])
def test_scenario_urdf_errors(tmp_path, finger_extra, contact_extra, match) -> None:
    p = _write(tmp_path, SCN % (finger_extra, contact_extra))
    with pytest.raises(ScenarioError, match=match):
        build_scenario(load_scenario(p))


def test_scenario_urdf_file_and_link_errors(tmp_path) -> None:
    p = _write(tmp_path, SCN.replace("models/finger.urdf", "models/nope.urdf") % ("", ""))
    with pytest.raises(ScenarioError, match=r"fingers\[0\].urdf: URDF file not found: .*nope.urdf"):
        build_scenario(load_scenario(p))
    p = _write(tmp_path, SCN.replace("tip_link: tip", "tip_link: tpi") % ("", ""))
    with pytest.raises(ScenarioError, match=r"fingers\[0\]: .*no link named 'tpi'"):
        build_scenario(load_scenario(p))
    p = _write(tmp_path, SCN.replace("theta: [0.1, 0.2, 0.005, 0.3]", "theta: [0.1]") % ("", ""))
    with pytest.raises(ScenarioError, match=r"fingers\[0\].theta: needs one value per joint "
                                            r"\(4: j1, j2, j3, j4\); got 1"):
        build_scenario(load_scenario(p))
    p = _write(tmp_path, SCN.replace("urdf: models/finger.urdf", "urdf: models/finger.urdf, "
                                     "bogus: 1") % ("", ""))
    with pytest.raises(ScenarioError, match=r"fingers\[0\]\.bogus: unknown key"):
        load_scenario(p)
    p = _write(tmp_path, SCN.replace("theta: [0.1, 0.2, 0.005, 0.3]", "theta: [9.0, 0.2, "
                                     "0.005, 0.3]") % ("", ""))
    with pytest.raises(ScenarioError, match=r"fingers\[0\].theta: joint 0 of finger 'f' is "
                                            "outside its limits"):
        build_scenario(load_scenario(p))
