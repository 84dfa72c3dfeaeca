"""dexkin's forward kinematics and body Jacobians of URDF fingers against Pinocchio's.

Pinocchio reads the same URDF; poses are converted from its world (the URDF root) to dexkin's
palm frame and its LOCAL frame Jacobians (v, ω) are body Jacobians (dexkin.physics.pinocchio).
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("yourdfpy", reason="URDF import needs yourdfpy: pip install 'dexkin[urdf]'")
pytest.importorskip("pinocchio", reason="the Pinocchio cross-check needs Pinocchio: pip install "
                                        "'dexkin[pinocchio]'")

from dexkin.fingers import UrdfModel, hand_from_urdf, shipped_hand_path
from dexkin.lie import se3
from dexkin.physics import compare_with_pinocchio, pinocchio_kinematics

#: dexkin and Pinocchio must agree to this (both compute in double precision).
AGREEMENT_TOL = 1e-10

HANDS = {
    "three_finger": {f"f{i}": f"f{i}_tip" for i in (1, 2, 3)},
    "four_finger_16dof": {n: f"{n}_tip" for n in ("index", "middle", "ring", "thumb")},
}


@pytest.mark.parametrize("hand", sorted(HANDS))
def test_shipped_hands_agree_with_pinocchio(hand) -> None:
    """Every finger's tip frame and every URDF link on its path, 30 random configurations."""
    fingers = hand_from_urdf(shipped_hand_path(hand), "palm", HANDS[hand])
    cmp = compare_with_pinocchio(fingers, samples=30, seed=1)
    assert cmp.within(AGREEMENT_TOL), cmp
    assert len(cmp.frames) == sum(1 + len(f.link_names) for f in fingers)


def test_palm_offset_is_converted() -> None:
    """With the URDF palm placed anywhere in dexkin's palm frame the comparison still holds."""
    g = se3.exp(np.array([0.1, 0.2, -0.1, 0.3, -0.2, 0.5]))
    fingers = hand_from_urdf(shipped_hand_path("three_finger"), "palm", HANDS["three_finger"],
                             base=g)
    assert compare_with_pinocchio(fingers, samples=5).within(AGREEMENT_TOL)
    th = np.array([0.1, 0.5, 0.7])
    g_pin, J_pin = pinocchio_kinematics(fingers[1], th)
    np.testing.assert_allclose(g_pin, fingers[1].forward_kinematics(th), atol=AGREEMENT_TOL)
    np.testing.assert_allclose(J_pin, fingers[1].body_jacobian(th), atol=AGREEMENT_TOL)


CHAIN = """
<robot name="mixed">
  <link name="base"/><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0.01 0 0.02" rpy="0.2 0.1 -0.3"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="prismatic"><parent link="a"/><child link="b"/>
    <origin xyz="0 0.03 0" rpy="0 0.5 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.02" upper="0.03" effort="1" velocity="1"/></joint>
  <joint name="j3" type="continuous"><parent link="b"/><child link="c"/>
    <origin xyz="0 0 0.04" rpy="1 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="j4" type="revolute"><parent link="c"/><child link="d"/>
    <origin xyz="0.02 0 0.01"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="j1" multiplier="1.5" offset="0.2"/></joint>
  <joint name="tipj" type="fixed"><parent link="d"/><child link="tip"/>
    <origin xyz="0 0 0.03" rpy="0 0 0.4"/></joint>
</robot>
"""


def test_prismatic_continuous_and_mimic_joints_agree_with_pinocchio() -> None:
    """Continuous joints are (cos q, sin q) in Pinocchio's q; the mimic joint is an ordinary
    joint there, driven with q = b + A θ, and its Jacobian column folded in with A."""
    f = UrdfModel.from_string(CHAIN, source="mixed.urdf").finger("base", "tip")
    assert f.dof == 3 and f.has_mimic
    cmp = compare_with_pinocchio(f, samples=30, seed=3)
    assert cmp.within(AGREEMENT_TOL), cmp
