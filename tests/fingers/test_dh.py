"""Denavit–Hartenberg chains: FK equals the explicit DH product for both conventions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexkin.exceptions import ChainDefinitionError, ShapeError
from dexkin.fingers import DH_CONVENTIONS, SerialChain, dh_joints, dh_transform
from dexkin.lie import se3


def standard_dh(d: float, theta: float, a: float, alpha: float) -> np.ndarray:
    """Rot_z(θ) Trans_z(d) Trans_x(a) Rot_x(α), built as a product of elementary matrices."""
    return rot_z(theta) @ trans(0, 0, d) @ trans(a, 0, 0) @ rot_x(alpha)


def modified_dh(d: float, theta: float, a: float, alpha: float) -> np.ndarray:
    """Rot_x(α) Trans_x(a) Rot_z(θ) Trans_z(d) (Craig)."""
    return rot_x(alpha) @ trans(a, 0, 0) @ rot_z(theta) @ trans(0, 0, d)


def rot_z(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def rot_x(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[1.0, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def trans(x: float, y: float, z: float) -> np.ndarray:
    g = np.eye(4)
    g[:3, 3] = (x, y, z)
    return g


EXPLICIT = {"standard": standard_dh, "modified": modified_dh}


def dh_product(rows: np.ndarray, types: list[str], q: np.ndarray, convention: str) -> np.ndarray:
    g = np.eye(4)
    for (d, off, a, alpha), t, qi in zip(rows, types, q, strict=True):
        if t == "revolute":
            g = g @ EXPLICIT[convention](d, off + qi, a, alpha)
        else:
            g = g @ EXPLICIT[convention](d + qi, off, a, alpha)
    return g


def random_pose(rng: np.random.Generator) -> np.ndarray:
    w = rng.normal(size=3)
    return se3.exp(np.concatenate([rng.normal(size=3), w]))


@pytest.mark.parametrize("convention", DH_CONVENTIONS)
def test_dh_transform_matches_the_elementary_product(convention: str) -> None:
    rng = np.random.default_rng(20)
    rows = rng.normal(size=(10, 4))
    out = dh_transform(rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3], convention=convention)
    assert out.shape == (10, 4, 4)
    for row, T in zip(rows, out, strict=True):
        np.testing.assert_allclose(T, EXPLICIT[convention](*row), atol=1e-14)
    # broadcasting: one θ per batch item, shared d, a, α
    th = rng.normal(size=(3, 2))
    out = dh_transform(0.1, th, 0.2, 0.3, convention=convention)
    assert out.shape == (3, 2, 4, 4)
    np.testing.assert_allclose(out[1, 0], EXPLICIT[convention](0.1, th[1, 0], 0.2, 0.3),
                               atol=1e-14)


@pytest.mark.parametrize("convention", DH_CONVENTIONS)
@pytest.mark.parametrize("seed", range(4))
def test_from_dh_forward_kinematics_is_the_dh_product(convention: str, seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(1, 7))
    rows = rng.normal(size=(n, 4))
    types = ["prismatic" if rng.random() < 0.4 else "revolute" for _ in range(n)]
    if seed == 0:
        types = ["revolute"] * n
    if seed == 1:
        types = ["prismatic"] * n
    base, tip = random_pose(rng), random_pose(rng)
    chain = SerialChain.from_dh(rows, convention=convention, joint_types=types, base=base,
                                tip=tip, name="dh")
    assert chain.joint_types == tuple(types)
    plain = SerialChain.from_dh(rows, convention=convention, joint_types=types)
    for q in rng.uniform(-3, 3, size=(6, n)):
        ref = dh_product(rows, types, q, convention)
        np.testing.assert_allclose(plain.forward_kinematics(q), ref, atol=1e-12)
        np.testing.assert_allclose(chain.forward_kinematics(q), base @ ref @ tip, atol=1e-12)
    # Batched evaluation agrees too.
    q = rng.normal(size=(3, 2, n))
    ref = np.stack([dh_product(rows, types, qq, convention) for qq in q.reshape(-1, n)])
    np.testing.assert_allclose(plain.forward_kinematics(q), ref.reshape(3, 2, 4, 4), atol=1e-12)


def test_dh_planar_arm_reference() -> None:
    # Two rows (0, 0, l, 0) in standard DH: the planar 2R arm.
    l1, l2 = 1.0, 0.7
    chain = SerialChain.from_dh([[0, 0, l1, 0], [0, 0, l2, 0]])
    t1, t2 = 0.4, -1.1
    g = chain.forward_kinematics([t1, t2])
    np.testing.assert_allclose(g[:3, 3], [l1 * math.cos(t1) + l2 * math.cos(t1 + t2),
                                          l1 * math.sin(t1) + l2 * math.sin(t1 + t2), 0],
                               atol=1e-15)
    # In modified DH the same arm is rows (0, 0, 0, 0), (0, 0, l1, 0) plus a tip offset l2.
    mod = SerialChain.from_dh([[0, 0, 0, 0], [0, 0, l1, 0]], convention="modified",
                              tip=se3.from_rotation_translation(np.eye(3), [l2, 0, 0]))
    np.testing.assert_allclose(mod.forward_kinematics([t1, t2]), g, atol=1e-15)


def test_dh_joints_axes_are_the_dh_z_axes() -> None:
    rows = np.array([[0.1, 0.2, 0.3, 0.4], [0.5, -0.6, 0.7, -0.8], [0.9, 1.0, -1.1, 1.2]])
    joints, g_0n = dh_joints(rows, convention="standard")
    # Standard: joint i about z of frame i − 1 (frame 0 = base).
    g = np.eye(4)
    for i, jt in enumerate(joints):
        np.testing.assert_allclose(jt.axis, g[:3, 2], atol=1e-15)
        np.testing.assert_allclose(jt.point, g[:3, 3], atol=1e-15)
        g = g @ standard_dh(*rows[i])
    np.testing.assert_allclose(g_0n, g, atol=1e-14)
    joints, _ = dh_joints(rows, convention="modified", joint_types=["revolute", "prismatic",
                                                                    "revolute"])
    g = modified_dh(*rows[0]) @ modified_dh(*rows[1])
    assert joints[1].type == "prismatic"
    np.testing.assert_allclose(joints[1].axis, g[:3, 2], atol=1e-15)


def test_dh_limits_are_passed_to_the_joints() -> None:
    chain = SerialChain.from_dh([[0, 0, 1, 0], [0, 0, 1, 0]], limits=[(-1.0, 1.0), None])
    np.testing.assert_array_equal(chain.joint_limits, [[-1.0, 1.0], [-np.inf, np.inf]])


def test_bad_dh_convention_lists_the_valid_ones() -> None:
    with pytest.raises(ChainDefinitionError,
                       match=r"DH convention must be one of 'standard', 'modified'; got 'craig'"):
        SerialChain.from_dh([[0, 0, 1, 0]], convention="craig")
    with pytest.raises(ChainDefinitionError, match="DH convention must be one of"):
        dh_transform(0, 0, 0, 0, convention="distal")


def test_bad_dh_rows_and_lists() -> None:
    with pytest.raises(ShapeError, match=r"DH rows must have shape \(\.\.\., 4\); got shape"):
        SerialChain.from_dh([[0, 0, 1]])
    with pytest.raises(ShapeError, match=r"DH rows must have shape \(n, 4\).*got shape \(4,\)"):
        SerialChain.from_dh([0, 0, 1, 0])
    with pytest.raises(ChainDefinitionError,
                       match=r"joint_types must have one entry per DH row \(2\); got 1"):
        SerialChain.from_dh([[0, 0, 1, 0], [0, 0, 1, 0]], joint_types=["revolute"])
    with pytest.raises(ChainDefinitionError, match=r"joint_types must be a sequence"):
        SerialChain.from_dh([[0, 0, 1, 0]], joint_types="revolute")
    with pytest.raises(ChainDefinitionError, match=r"joint type must be one of.*got 'R'"):
        SerialChain.from_dh([[0, 0, 1, 0]], joint_types=["R"])
