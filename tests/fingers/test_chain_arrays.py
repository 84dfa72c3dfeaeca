"""Finger.chain_arrays: the product of exponentials rebuilt from the arrays (an independent
evaluation with scipy's matrix exponential) equals forward_kinematics / body_jacobian, and the
arrays equal what the fast path computed from the finger's attributes before."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from dexkin.exceptions import ChainDefinitionError
from dexkin.fingers import ChainArrays, Finger, FreeFinger, Joint, SerialChain

TOL = 1e-12


def random_pose(rng: np.random.Generator) -> np.ndarray:
    g = np.eye(4)
    g[:3, :3] = Rotation.random(random_state=int(rng.integers(1 << 31))).as_matrix()
    g[:3, 3] = rng.normal(size=3) * 0.1
    return g


def twist_hat(xi: np.ndarray) -> np.ndarray:
    v, w = xi[:3], xi[3:]
    X = np.zeros((4, 4))
    X[:3, :3] = [[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]
    X[:3, 3] = v
    return X


def adjoint(g: np.ndarray) -> np.ndarray:
    R, p = g[:3, :3], g[:3, 3]
    P = np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
    Ad = np.zeros((6, 6))
    Ad[:3, :3] = R
    Ad[3:, 3:] = R
    Ad[:3, 3:] = P @ R
    return Ad


def poe(arrays: ChainArrays, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(g_palm_link, J^b) from the arrays, by expm and the PoE body-Jacobian formula."""
    q = arrays.coupling @ theta
    E = [expm(twist_hat(xi) * qj) for xi, qj in zip(arrays.screws, q, strict=True)]
    g = arrays.base.copy()
    for e in E:
        g = g @ e
    g = g @ arrays.g0
    k = len(E)
    J_chain = np.zeros((6, k))
    for j in range(k):
        tail = np.eye(4)
        for e in E[j:]:
            tail = tail @ e
        J_chain[:, j] = adjoint(np.linalg.inv(tail @ arrays.g0)) @ arrays.screws[j]
    return g, J_chain @ arrays.coupling


def check_finger(f: Finger, rng: np.random.Generator, links: list[int | None]) -> None:
    for link in links:
        arrays = f.chain_arrays(link)
        assert isinstance(arrays, ChainArrays)
        k = arrays.screws.shape[0]
        assert arrays.screws.shape == (k, 6) and arrays.coupling.shape == (k, f.dof)
        assert arrays.g0.shape == arrays.base.shape == (4, 4)
        assert not arrays.screws.flags.writeable
        for _ in range(5):
            th = rng.uniform(-1.5, 1.5, size=f.dof)
            g, J = poe(arrays, th)
            np.testing.assert_allclose(g, f.forward_kinematics(th, link), rtol=0, atol=TOL)
            np.testing.assert_allclose(J, f.body_jacobian(th, link), rtol=0, atol=TOL)


@pytest.mark.parametrize("seed", range(4))
def test_serial_chain_arrays_reproduce_fk_and_jacobian(seed: int) -> None:
    rng = np.random.default_rng(seed)
    joints = [Joint.prismatic(rng.normal(size=3)) if rng.random() < 0.3
              else Joint.revolute(rng.normal(size=3), rng.normal(size=3) * 0.1)
              for _ in range(int(rng.integers(1, 6)))]
    chain = SerialChain(joints, tip=random_pose(rng), base=random_pose(rng))
    check_finger(chain, rng, [None, *range(chain.num_links)])
    arrays = chain.chain_arrays()
    np.testing.assert_array_equal(arrays.coupling, np.eye(chain.dof))
    np.testing.assert_array_equal(arrays.screws, chain.screws)
    np.testing.assert_array_equal(arrays.g0, chain.tip)
    np.testing.assert_array_equal(arrays.base, chain.base)


def test_dh_chain_arrays_reproduce_fk_and_jacobian() -> None:
    rng = np.random.default_rng(11)
    rows = [(0.1, 0.2, 0.05, 0.3), (0.0, -0.4, 0.07, -1.2), (0.02, 0.0, 0.04, 0.0)]
    for convention in ("standard", "modified"):
        chain = SerialChain.from_dh(rows, convention=convention,
                                    joint_types=["revolute", "prismatic", "revolute"],
                                    base=random_pose(rng), tip=random_pose(rng))
        check_finger(chain, rng, [None, *range(chain.num_links)])


MIMIC_URDF = """
<robot name="mimic_finger">
  <link name="base"/><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
  <joint name="q1" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.02"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="q2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.05" rpy="0.2 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="2" effort="1" velocity="1"/>
    <mimic joint="q1" multiplier="0.8" offset="0.1"/></joint>
  <joint name="q3" type="prismatic"><parent link="b"/><child link="c"/>
    <origin xyz="0 0.01 0.04" rpy="0 0.3 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="2" effort="1" velocity="1"/></joint>
  <joint name="q4" type="revolute"><parent link="c"/><child link="d"/>
    <origin xyz="0 0 0.03"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="2" effort="1" velocity="1"/>
    <mimic joint="q3" multiplier="-0.5" offset="0.2"/></joint>
</robot>
"""


def test_urdf_mimic_finger_arrays_use_the_full_chain() -> None:
    pytest.importorskip("yourdfpy", reason="URDF import needs yourdfpy")
    from dexkin.fingers import UrdfModel

    base = random_pose(np.random.default_rng(3))
    f = UrdfModel.from_string(MIMIC_URDF, source="mimic.urdf").finger("base", "d", base=base)
    assert f.has_mimic and f.dof == 2 and f.num_links == 5
    check_finger(f, np.random.default_rng(5), [None, *range(f.num_links)])
    # Exactly the arrays the fast path took from full_chain / mimic_matrix / base.
    for link in (None, 0, 2, 3):
        arrays = f.chain_arrays(link)
        nk = f.full_chain.dof if link is None else link
        np.testing.assert_array_equal(arrays.screws, f.full_chain.screws[:nk])
        np.testing.assert_array_equal(arrays.coupling, f.mimic_matrix[:nk])
        np.testing.assert_array_equal(arrays.g0, f.full_chain.link_frame_at_zero(link))
        np.testing.assert_array_equal(arrays.base, f.base)


def test_free_finger_is_not_a_chain_and_bad_links_raise() -> None:
    assert FreeFinger().chain_arrays(None) is None
    chain = SerialChain([Joint.revolute([0, 0, 1], [0, 0, 0])], name="one")
    with pytest.raises(ChainDefinitionError, match="link must be None"):
        chain.chain_arrays(2)
