"""SerialChain: forward kinematics and Jacobians.

Two independent checks of every Jacobian: central finite differences of the forward kinematics
stepped on SE(3) (``log(g(θ)⁻¹ g(θ ± h e_j)) / 2h`` for the body Jacobian,
``log(g(θ ± h e_j) g(θ)⁻¹) / 2h`` for the spatial one), and textbook closed forms (planar 2R
and 3R arms, the SCARA of Murray–Li–Sastry example 3.1 / 3.8).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dexkin.fingers import Finger, Joint, SerialChain
from dexkin.lie import se3

BATCH_SHAPES = [(), (1,), (3, 2)]
H = 1e-5


def random_pose(rng: np.random.Generator, scale: float = 1.0) -> np.ndarray:
    g = np.eye(4)
    g[:3, :3] = Rotation.random(random_state=int(rng.integers(1 << 31))).as_matrix()
    g[:3, 3] = rng.normal(size=3) * scale
    return g


def random_chain(rng: np.random.Generator, n: int, *, prismatic: float = 0.4,
                 base: bool = True) -> SerialChain:
    joints = []
    for _ in range(n):
        axis = rng.normal(size=3)
        if rng.random() < prismatic:
            joints.append(Joint.prismatic(axis))
        else:
            joints.append(Joint.revolute(axis, rng.normal(size=3)))
    return SerialChain(joints, tip=random_pose(rng), base=random_pose(rng) if base else None,
                       name=f"random{n}")


def fd_body_jacobian(f: Finger, theta: np.ndarray, link: int | None) -> np.ndarray:
    g = f.forward_kinematics(theta, link)
    gi = se3.inverse(g)
    cols = []
    for j in range(f.dof):
        d = np.zeros(f.dof)
        d[j] = H
        plus = se3.log(gi @ f.forward_kinematics(theta + d, link))
        minus = se3.log(gi @ f.forward_kinematics(theta - d, link))
        cols.append((plus - minus) / (2 * H))
    return np.stack(cols, axis=-1).reshape(6, f.dof)


def fd_spatial_jacobian(f: Finger, theta: np.ndarray, link: int | None) -> np.ndarray:
    gi = se3.inverse(f.forward_kinematics(theta, link))
    cols = []
    for j in range(f.dof):
        d = np.zeros(f.dof)
        d[j] = H
        plus = se3.log(f.forward_kinematics(theta + d, link) @ gi)
        minus = se3.log(f.forward_kinematics(theta - d, link) @ gi)
        cols.append((plus - minus) / (2 * H))
    return np.stack(cols, axis=-1).reshape(6, f.dof)


def all_links(chain: SerialChain) -> list[int | None]:
    return [None, *range(chain.num_links)]


# --------------------------------------------------------------------------- finite differences


@pytest.mark.parametrize("seed", range(6))
def test_jacobians_match_se3_finite_differences_on_every_link(seed: int) -> None:
    rng = np.random.default_rng(seed)
    chain = random_chain(rng, int(rng.integers(1, 8)))
    assert len(set(chain.joint_types)) >= 1
    theta = rng.uniform(-2.0, 2.0, size=chain.dof)
    for link in all_links(chain):
        Jb = chain.body_jacobian(theta, link)
        Js = chain.spatial_jacobian(theta, link)
        assert Jb.shape == Js.shape == (6, chain.dof)
        np.testing.assert_allclose(Jb, fd_body_jacobian(chain, theta, link), atol=1e-8)
        np.testing.assert_allclose(Js, fd_spatial_jacobian(chain, theta, link), atol=1e-8)
        # V^s = Ad_g V^b
        g = chain.forward_kinematics(theta, link)
        np.testing.assert_allclose(Js, se3.adjoint(g) @ Jb, atol=1e-12)


def test_mixed_chain_covers_both_joint_types() -> None:
    rng = np.random.default_rng(42)
    joints = [Joint.revolute(rng.normal(size=3), rng.normal(size=3)), Joint.prismatic([1, 2, 3]),
              Joint.revolute(rng.normal(size=3), rng.normal(size=3)), Joint.prismatic([0, 1, 0]),
              Joint.revolute([0, 0, 1], [0.2, 0.0, 0.1])]
    chain = SerialChain(joints, tip=random_pose(rng), base=random_pose(rng))
    assert chain.joint_types == ("revolute", "prismatic", "revolute", "prismatic", "revolute")
    theta = rng.uniform(-1.5, 1.5, size=5)
    for link in all_links(chain):
        np.testing.assert_allclose(chain.body_jacobian(theta, link),
                                   fd_body_jacobian(chain, theta, link), atol=1e-8)


def test_jacobian_columns_beyond_the_link_are_zero() -> None:
    rng = np.random.default_rng(7)
    chain = random_chain(rng, 5)
    theta = rng.normal(size=5)
    for k in range(6):
        np.testing.assert_array_equal(chain.body_jacobian(theta, k)[:, k:], 0.0)
        np.testing.assert_array_equal(chain.spatial_jacobian(theta, k)[:, k:], 0.0)
        assert np.all(np.abs(chain.body_jacobian(theta, k)[:, :k]).max(axis=0) > 0)


def test_link_zero_is_the_base_and_does_not_move() -> None:
    rng = np.random.default_rng(8)
    chain = random_chain(rng, 4)
    theta = rng.normal(size=(3, 4))
    np.testing.assert_allclose(chain.forward_kinematics(theta, 0),
                               np.broadcast_to(chain.base, (3, 4, 4)))
    np.testing.assert_array_equal(chain.body_jacobian(theta, 0), np.zeros((3, 6, 4)))


def test_link_frames_coincide_with_the_base_at_zero_and_tip_is_carried_by_link_n() -> None:
    rng = np.random.default_rng(9)
    chain = random_chain(rng, 4)
    zero = np.zeros(4)
    for k in range(5):
        np.testing.assert_allclose(chain.forward_kinematics(zero, k), chain.base, atol=1e-15)
        np.testing.assert_array_equal(chain.link_frame_at_zero(k), np.eye(4))
    np.testing.assert_allclose(chain.forward_kinematics(zero), chain.base @ chain.tip,
                               atol=1e-15)
    np.testing.assert_array_equal(chain.link_frame_at_zero(None), chain.tip)
    # The tip is rigidly attached to link n: g_tip = g_link_n · tip at every θ.
    theta = rng.normal(size=4)
    np.testing.assert_allclose(chain.forward_kinematics(theta),
                               chain.forward_kinematics(theta, 4) @ chain.tip, atol=1e-13)
    # A point given in base coordinates at θ = 0 moves with the link that carries it.
    p_base = rng.normal(size=3)
    p_link = se3.transform_points(se3.inverse(chain.link_frame_at_zero(None)), p_base)
    moved = se3.transform_points(chain.forward_kinematics(theta), p_link)
    g_n = chain.forward_kinematics(theta, 4)
    np.testing.assert_allclose(moved, se3.transform_points(g_n, p_base), atol=1e-13)


def test_zero_joint_chain_is_a_fixed_body() -> None:
    rng = np.random.default_rng(10)
    tip, base = random_pose(rng), random_pose(rng)
    chain = SerialChain([], tip=tip, base=base, name="thumbstub")
    assert chain.dof == 0 and chain.num_links == 1 and chain.joint_limits.shape == (0, 2)
    for shape in BATCH_SHAPES:
        theta = np.zeros(shape + (0,))
        np.testing.assert_allclose(chain.forward_kinematics(theta),
                                   np.broadcast_to(base @ tip, shape + (4, 4)))
        np.testing.assert_allclose(chain.forward_kinematics(theta, 0),
                                   np.broadcast_to(base, shape + (4, 4)))
        assert chain.body_jacobian(theta).shape == shape + (6, 0)
        assert chain.spatial_jacobian(theta, 0).shape == shape + (6, 0)
    assert bool(chain.within_limits(np.zeros(0)))


def test_base_moves_the_pose_but_not_the_body_jacobian() -> None:
    rng = np.random.default_rng(11)
    chain = random_chain(rng, 5, base=False)
    base = random_pose(rng)
    mounted = SerialChain(chain.joints, tip=chain.tip, base=base)
    theta = rng.normal(size=5)
    np.testing.assert_allclose(mounted.forward_kinematics(theta),
                               base @ chain.forward_kinematics(theta), atol=1e-14)
    np.testing.assert_allclose(mounted.body_jacobian(theta), chain.body_jacobian(theta),
                               atol=1e-14)
    np.testing.assert_allclose(mounted.spatial_jacobian(theta),
                               se3.adjoint(base) @ chain.spatial_jacobian(theta), atol=1e-13)


def test_body_velocity_and_integrate() -> None:
    rng = np.random.default_rng(12)
    chain = random_chain(rng, 4)
    theta, rate = rng.normal(size=4), rng.normal(size=4)
    V = chain.body_velocity(theta, rate)
    h = 1e-6
    g0 = chain.forward_kinematics(chain.integrate(theta, rate, -h))
    g1 = chain.forward_kinematics(chain.integrate(theta, rate, h))
    g = chain.forward_kinematics(theta)
    fd = (se3.log(se3.inverse(g) @ g1) - se3.log(se3.inverse(g) @ g0)) / (2 * h)
    np.testing.assert_allclose(V, fd, atol=1e-7)
    np.testing.assert_allclose(chain.integrate(theta, rate, 0.5), theta + 0.5 * rate)


# --------------------------------------------------------------------------- batches


@pytest.mark.parametrize("shape", BATCH_SHAPES)
def test_batched_results_equal_the_unbatched_ones(shape: tuple[int, ...]) -> None:
    rng = np.random.default_rng(13)
    chain = random_chain(rng, 5)
    theta = rng.normal(size=shape + (5,))
    flat = theta.reshape(-1, 5)
    for link in (None, 0, 2, 5):
        for method, core in ((chain.forward_kinematics, (4, 4)), (chain.body_jacobian, (6, 5)),
                             (chain.spatial_jacobian, (6, 5))):
            out = method(theta, link)
            assert out.shape == shape + core
            ref = np.stack([method(t, link) for t in flat]).reshape(shape + core)
            np.testing.assert_allclose(out, ref, atol=1e-14)
    assert chain.within_limits(theta).shape == shape


# --------------------------------------------------------------------------- closed forms


def planar_chain(lengths: list[float]) -> SerialChain:
    """Revolute joints about z at x = 0, l1, l1 + l2, ...; tip at the end of the last link."""
    x = np.concatenate([[0.0], np.cumsum(lengths)])
    joints = [Joint.revolute([0, 0, 1], [x[i], 0, 0]) for i in range(len(lengths))]
    tip = np.eye(4)
    tip[0, 3] = x[-1]
    return SerialChain(joints, tip=tip, name=f"planar{len(lengths)}R")


def planar_closed_form(lengths: list[float], theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tip position and positional Jacobian dp/dθ of a planar arm (textbook formulas)."""
    phi = np.cumsum(theta)  # θ1, θ1 + θ2, ...
    ls = np.asarray(lengths)
    p = np.array([np.sum(ls * np.cos(phi)), np.sum(ls * np.sin(phi)), 0.0])
    J = np.zeros((3, len(lengths)))
    for j in range(len(lengths)):
        J[0, j] = -np.sum(ls[j:] * np.sin(phi[j:]))
        J[1, j] = np.sum(ls[j:] * np.cos(phi[j:]))
    return p, J


@pytest.mark.parametrize("lengths", [[1.0, 0.7], [0.5, 0.4, 0.3]])
def test_planar_arm_against_textbook_formulas(lengths: list[float]) -> None:
    chain = planar_chain(lengths)
    rng = np.random.default_rng(14)
    for theta in rng.uniform(-math.pi, math.pi, size=(5, len(lengths))):
        g = chain.forward_kinematics(theta)
        p, Jp = planar_closed_form(lengths, theta)
        if len(lengths) == 2:  # spelled out: x = l1 cos θ1 + l2 cos(θ1 + θ2), ...
            l1, l2 = lengths
            t1, t2 = theta
            assert p[0] == pytest.approx(l1 * math.cos(t1) + l2 * math.cos(t1 + t2))
            assert p[1] == pytest.approx(l1 * math.sin(t1) + l2 * math.sin(t1 + t2))
        phi = float(np.sum(theta))
        Rz = np.array([[math.cos(phi), -math.sin(phi), 0], [math.sin(phi), math.cos(phi), 0],
                       [0, 0, 1]])
        np.testing.assert_allclose(g[:3, 3], p, atol=1e-14)
        np.testing.assert_allclose(g[:3, :3], Rz, atol=1e-14)
        Jb = chain.body_jacobian(theta)
        np.testing.assert_allclose(Jb[:3], Rz.T @ Jp, atol=1e-14)  # v^b = Rᵀ ṗ
        np.testing.assert_allclose(Jb[3:], [[0] * len(lengths), [0] * len(lengths),
                                            [1] * len(lengths)], atol=1e-15)
        Js = chain.spatial_jacobian(theta)
        # v^s = ṗ − ω × p
        ws = Js[3:]
        np.testing.assert_allclose(Js[:3], Jp - np.cross(ws.T, p).T, atol=1e-14)


def test_scara_against_murray_li_sastry() -> None:
    # MLS example 3.1 (forward kinematics) and 3.8 (spatial Jacobian), links along y.
    l0, l1, l2 = 0.4, 0.6, 0.5
    chain = SerialChain(
        [Joint.revolute([0, 0, 1], [0, 0, 0]), Joint.revolute([0, 0, 1], [0, l1, 0]),
         Joint.revolute([0, 0, 1], [0, l1 + l2, 0]), Joint.prismatic([0, 0, 1])],
        tip=se3.from_rotation_translation(np.eye(3), [0, l1 + l2, l0]), name="scara")
    rng = np.random.default_rng(15)
    for t1, t2, t3, t4 in rng.uniform(-2, 2, size=(5, 4)):
        g = chain.forward_kinematics([t1, t2, t3, t4])
        c1, s1, c12, s12 = math.cos(t1), math.sin(t1), math.cos(t1 + t2), math.sin(t1 + t2)
        phi = t1 + t2 + t3
        np.testing.assert_allclose(g[:3, :3], Rotation.from_rotvec([0, 0, phi]).as_matrix(),
                                   atol=1e-14)
        np.testing.assert_allclose(g[:3, 3], [-l1 * s1 - l2 * s12, l1 * c1 + l2 * c12, l0 + t4],
                                   atol=1e-14)
        Js_ref = np.array([
            [0, l1 * c1, l1 * c1 + l2 * c12, 0],
            [0, l1 * s1, l1 * s1 + l2 * s12, 0],
            [0, 0, 0, 1],
            [0, 0, 0, 0],
            [0, 0, 0, 0],
            [1, 1, 1, 0],
        ])
        np.testing.assert_allclose(chain.spatial_jacobian([t1, t2, t3, t4]), Js_ref, atol=1e-14)


def test_polar_arm_with_a_prismatic_joint() -> None:
    # Revolute about z, then prismatic along the rotated x axis: p = (r cos θ, r sin θ, 0).
    r0 = 0.3
    chain = SerialChain([Joint.revolute([0, 0, 1]), Joint.prismatic([1, 0, 0])],
                        tip=se3.from_rotation_translation(np.eye(3), [r0, 0, 0]))
    for th, d in [(0.3, 0.2), (-2.0, 1.5), (3.0, -0.1)]:
        r = r0 + d
        g = chain.forward_kinematics([th, d])
        np.testing.assert_allclose(g[:3, 3], [r * math.cos(th), r * math.sin(th), 0], atol=1e-15)
        Js = chain.spatial_jacobian([th, d])
        # spatial: column 1 = (0, 0, 0, 0, 0, 1), column 2 = (cos θ, sin θ, 0, 0, 0, 0)
        np.testing.assert_allclose(Js, [[0, math.cos(th)], [0, math.sin(th)], [0, 0], [0, 0],
                                        [0, 0], [1, 0]], atol=1e-15)
        # body: tip velocity in tip axes is (0, r θ̇, 0) + (ḋ, 0, 0)
        np.testing.assert_allclose(chain.body_jacobian([th, d]),
                                   [[0, 1], [r, 0], [0, 0], [0, 0], [0, 0], [1, 0]], atol=1e-15)


def test_screws_are_stored_struct_of_arrays() -> None:
    chain = planar_chain([1.0, 2.0])
    np.testing.assert_allclose(chain.screws, [[0, 0, 0, 0, 0, 1], [0, -1, 0, 0, 0, 1]])
    with pytest.raises(ValueError, match="read-only"):
        chain.screws[0, 0] = 1.0
    assert repr(chain) == "SerialChain(name='planar2R', joints=RR, dof=2)"
