"""Finger behaviour as methods (no isinstance dispatch): what a configuration is, validation
of configurations and contact links, the integrator's update and the configuration placing a
link at a pose — each checked against an independent route (scipy's expm, forward kinematics)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from dexkin.exceptions import ChainDefinitionError, ShapeError, UnreachableError
from dexkin.fingers import FreeFinger, Joint, SerialChain


def arm() -> SerialChain:
    return SerialChain([Joint.revolute([0, 0, 1], [0, 0, 0]),
                        Joint.revolute([0, 1, 0], [0, 0, 0.1]), Joint.prismatic([0, 0, 1])],
                       tip=np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.2], [0, 0, 0, 1.0]]),
                       name="arm")


def pose(seed: int) -> np.ndarray:
    g = np.eye(4)
    g[:3, :3] = Rotation.random(random_state=seed).as_matrix()
    g[:3, 3] = np.random.default_rng(seed).normal(size=3)
    return g


def hat(xi: np.ndarray) -> np.ndarray:
    v, w = xi[:3], xi[3:]
    return np.array([[0, -w[2], w[1], v[0]], [w[2], 0, -w[0], v[1]], [-w[1], w[0], 0, v[2]],
                     [0, 0, 0, 0.0]])


def test_what_a_configuration_is() -> None:
    chain, free, fixed = arm(), FreeFinger("tip"), SerialChain([], name="table")
    assert not chain.config_is_pose and chain.num_joints == 3 and chain.serial_chain is chain
    assert free.config_is_pose and free.num_joints == 0 and free.serial_chain is None
    assert fixed.num_joints == 0 and fixed.dof == 0 and fixed.serial_chain is fixed
    assert free.chain_arrays() is None and chain.full_chain is chain
    np.testing.assert_array_equal(chain.coupling, np.eye(3))


def test_advance_is_the_integrators_update() -> None:
    chain, free = arm(), FreeFinger()
    th, d = np.array([0.1, -0.2, 0.3]), np.array([0.01, 0.02, -0.03])
    np.testing.assert_array_equal(chain.advance(th, d), th + d)
    g, xi = pose(1), np.array([0.1, -0.2, 0.05, 0.3, 0.2, -0.1])
    np.testing.assert_allclose(free.advance(g, xi), g @ expm(hat(xi)), rtol=0, atol=1e-14)
    # The same as integrating for unit time.
    np.testing.assert_allclose(free.advance(g, xi), free.integrate(g, xi), rtol=0, atol=0)
    np.testing.assert_array_equal(chain.advance(th, d), chain.integrate(th, d))


def test_check_config_names_the_finger() -> None:
    chain, free = arm(), FreeFinger("f1")
    np.testing.assert_array_equal(chain.check_config([0.0, 1.0, 2.0]), [0.0, 1.0, 2.0])
    with pytest.raises(ShapeError, match="joint angles of finger 'arm'"):
        chain.check_config([0.0, 1.0])
    with pytest.raises(ShapeError, match="my label"):
        chain.check_config([0.0, 1.0], "my label")
    np.testing.assert_array_equal(free.check_config(pose(2)), pose(2))
    with pytest.raises(ValueError, match="pose of free finger 'f1'"):
        free.check_config(np.eye(3))


def test_check_contact_link() -> None:
    chain, free = arm(), FreeFinger("f1")
    for link in (None, 0, 1, 3):
        chain.check_contact_link(link)
    with pytest.raises(ChainDefinitionError, match=r"link must be None \(the tip\) or an integer "
                                                   r"in 0..3 for finger 'arm'"):
        chain.check_contact_link(4, "contact 0 (c)")
    free.check_contact_link(None)
    free.check_contact_link(1)
    with pytest.raises(ValueError, match=r"^contact 2 \(c2\): a free fingertip has one link "
                                         r"\(None or 1\); got link 0$"):
        free.check_contact_link(0, "contact 2 (c2)")


def test_config_for_link_pose() -> None:
    chain, free = arm(), FreeFinger()
    th = np.array([0.4, -0.3, 0.05])
    for link in (None, 2):
        target = chain.forward_kinematics(th, link)
        sol = chain.config_for_link_pose(target, link, tol=1e-12, theta0=th + 0.05)
        np.testing.assert_allclose(chain.forward_kinematics(sol, link), target, atol=1e-11)
    far = np.eye(4)
    far[:3, 3] = (50.0, 0.0, 0.0)  # outside the workspace (reach < 1)
    with pytest.raises(UnreachableError):
        chain.config_for_link_pose(far, tol=1e-10)
    g = pose(4)
    np.testing.assert_array_equal(free.config_for_link_pose(g), g)
    with pytest.raises(ChainDefinitionError, match="a free fingertip has one link"):
        free.config_for_link_pose(g, 0)
