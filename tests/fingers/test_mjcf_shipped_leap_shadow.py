"""The shipped MJCF hands dexkin_leap_like.xml and dexkin_shadow_like.xml (issue 17, item 3).

Found by name (``dexkin:<hand>``), with the joints their layouts have (LEAP: 16 independent;
Shadow: 22 joints, the four distal joints coupled 1:1 to the middle ones by ``<equality joint>``)
and every finger's body poses and body Jacobians equal to MuJoCo's ``mj_kinematics`` /
``mj_jacBody`` (times the coupling) on 1,000 random joint vectors, to 1e-12.
"""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="MJCF import needs MuJoCo: pip install "
                                               "'dexkin[mujoco]'")

from dexkin.fingers import SHIPPED_MJCF_HANDS, hand_from_mjcf, load_mjcf, shipped_hand_path  # noqa: E402
from helpers import mujoco_body_error  # noqa: E402

TOL = 1e-12
HANDS = {
    "dexkin_leap_like": (["index_tip", "middle_tip", "ring_tip", "thumb_tip"], [4, 4, 4, 4],
                         [4, 4, 4, 4]),
    "dexkin_shadow_like": (["fftip", "mftip", "rftip", "lftip", "thtip"], [3, 3, 3, 4, 5],
                           [4, 4, 4, 5, 5]),
}


@pytest.mark.parametrize("hand", sorted(HANDS))
def test_found_by_name_with_its_joints(hand: str) -> None:
    tips, dofs, joints = HANDS[hand]
    assert hand in SHIPPED_MJCF_HANDS
    path = shipped_hand_path(hand)
    assert path.suffix == ".xml" and path.is_file()
    fingers = hand_from_mjcf(f"dexkin:{hand}", "palm", tips)
    assert [f.dof for f in fingers] == dofs
    assert [len(f.moving_joint_names) for f in fingers] == joints
    m = load_mjcf(path).model
    assert m.nq == sum(joints)  # every joint of the file is on a finger


def test_shadow_distal_joints_follow_the_middle_ones() -> None:
    tips = HANDS["dexkin_shadow_like"][0]
    *fingers, thumb = hand_from_mjcf("dexkin:dexkin_shadow_like", "palm", tips)
    for f in fingers:
        names, n = f.moving_joint_names, len(f.moving_joint_names)
        assert names[-2:] == (f"{f.name[:2]}j2", f"{f.name[:2]}j1")
        a = np.asarray(f.coupling)
        # j1 (the last joint) has j2's row (j1 = j2), every other joint is independent
        np.testing.assert_array_equal(a[n - 1], a[n - 2])
        np.testing.assert_array_equal(np.abs(a[: n - 1]), np.eye(n - 1))
        q = f.full_configuration(np.linspace(0.1, 0.5, f.dof))
        assert q[-1] == q[-2] == 0.5
    assert not thumb.is_coupled


@pytest.mark.parametrize("hand", sorted(HANDS))
def test_fk_and_body_jacobians_equal_mujoco_on_1000_joint_vectors(hand: str) -> None:
    tips = HANDS[hand][0]
    model = load_mjcf(shipped_hand_path(hand))
    m = model.model
    fingers = model.hand("palm", tips)
    rng = np.random.default_rng(1717)
    thetas = []
    q = np.zeros((1000, m.nq))
    for f in fingers:
        lo, hi = np.asarray(f.joint_limits).T
        th = rng.uniform(lo, hi, (1000, f.dof))
        thetas.append(th)
        q[:, f.qpos_addresses] = f.full_configuration(th)
    worst = mujoco_body_error(model, fingers, thetas, q)
    assert worst <= TOL, worst
    # the equality constraints hold at every sampled q (the coupling is MuJoCo's)
    if m.neq:
        d = mujoco.MjData(m)
        for i in range(0, len(q), 97):
            d.qpos[:] = q[i]
            mujoco.mj_forward(m, d)
            rows = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
            assert np.abs(d.efc_pos[rows]).max() <= TOL


@pytest.mark.parametrize("example", ["hand_leap_like_cylinder", "hand_shadow_like_ellipsoid"])
def test_example_grasp_closes_to_1e9_in_force_closure(example: str) -> None:
    """The example's θ (from IK of the fingertip-sphere centres) closes the grasp: each
    fingertip sphere touches the object where the header says, residual ≤ 1e-9."""
    from pathlib import Path

    from dexkin.app import build_scenario
    from dexkin.io import load_scenario
    from dexkin.stability import force_closure

    path = Path(__file__).resolve().parents[2] / "examples" / f"{example}.yaml"
    built = build_scenario(load_scenario(path))
    k = built.kinematics()
    assert float(np.abs(k.closure_residual).max()) <= 1e-9
    # the fingers touch from above, the thumb from below (the object's outward normals)
    n = k.contact_normals
    assert (n[:-1, 2] > 0.8).all() and n[-1, 2] < -0.8
    for f, th in zip(built.grasp.fingers, built.state.finger_configs, strict=True):
        assert f.within_limits(th)
    fc = force_closure(k)  # friction from the file: mu = 0.7
    assert bool(fc.force_closure)
