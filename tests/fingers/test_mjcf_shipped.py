"""The shipped MJCF hand dexkin_allegro_like.xml: found by name, its fingers' FK and body
Jacobians equal MuJoCo's mj_kinematics / mj_jacBody on 1,000 random joint vectors.  That it
follows Allegro's published kinematic chain is checked in test_mjcf_shipped_allegro.py."""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="MJCF import needs MuJoCo: pip install "
                                               "'dexkin[mujoco]'")

from dexkin.exceptions import UrdfError  # noqa: E402
from dexkin.fingers import SHIPPED_MJCF_HANDS, hand_from_mjcf, load_mjcf, shipped_hand_path  # noqa: E402
from helpers import mujoco_body_error  # noqa: E402

TOL = 1e-12
HAND = "dexkin_allegro_like"
TIPS = ["index_tip", "middle_tip", "ring_tip", "thumb_tip"]


def test_found_by_name_with_16_joints():
    assert HAND in SHIPPED_MJCF_HANDS
    path = shipped_hand_path(HAND)
    assert path == shipped_hand_path(f"{HAND}.xml") and path.suffix == ".xml" and path.is_file()
    with pytest.raises(UrdfError, match=f"shipped hands: .*{HAND}"):
        shipped_hand_path(f"{HAND}.urdf")
    fingers = hand_from_mjcf(path, "palm", TIPS)
    assert [f.dof for f in fingers] == [4, 4, 4, 4]
    assert not any(f.is_coupled for f in fingers)


def test_fk_and_body_jacobians_equal_mujoco_on_1000_joint_vectors():
    model = load_mjcf(shipped_hand_path(HAND))
    m = model.model
    fingers = model.hand("palm", TIPS)
    rng = np.random.default_rng(17)
    lo, hi = np.array(m.jnt_range).T
    q = rng.uniform(lo, hi, (1000, m.nq))
    worst = mujoco_body_error(model, fingers, [f.theta_from_qpos(q) for f in fingers], q)
    assert worst <= TOL, worst


def test_shipped_hands_by_their_dexkin_names():
    """``dexkin:<hand>`` as in scenario files: the MJCF hand, and a URDF one through MuJoCo."""
    by_name = hand_from_mjcf("dexkin:dexkin_allegro_like", "palm", ["index_tip", "thumb_tip"])
    by_path = hand_from_mjcf(shipped_hand_path("dexkin_allegro_like"), "palm",
                             ["index_tip", "thumb_tip"])
    theta = np.full(4, 0.3)
    for a, b in zip(by_name, by_path, strict=True):
        np.testing.assert_array_equal(a.forward_kinematics(theta), b.forward_kinematics(theta))
    assert "f1_tip" in load_mjcf("dexkin:three_finger").body_names
    with pytest.raises(UrdfError, match="no shipped hand named 'nope'"):
        load_mjcf("dexkin:nope")
