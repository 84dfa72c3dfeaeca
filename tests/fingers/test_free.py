"""FreeFinger: a floating fingertip whose joint velocity is its body twist."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.exceptions import ChainDefinitionError, InvalidRotationError, ShapeError
from dexkin.fingers import Finger, FreeFinger
from dexkin.lie import se3


def random_poses(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    return se3.exp(rng.normal(size=shape + (6,)))


def test_interface() -> None:
    f = FreeFinger("ball")
    assert isinstance(f, Finger)
    assert f.dof == 6 and f.num_links == 2 and f.config_shape == (4, 4) and f.name == "ball"
    np.testing.assert_array_equal(f.base, np.eye(4))
    np.testing.assert_array_equal(f.joint_limits, np.tile([-np.inf, np.inf], (6, 1)))
    assert repr(f) == "FreeFinger(name='ball')"


@pytest.mark.parametrize("shape", [(), (1,), (3, 2)])
def test_pose_is_the_configuration_and_the_jacobian_is_the_identity(shape) -> None:
    rng = np.random.default_rng(30)
    f = FreeFinger()
    g = random_poses(rng, shape)
    np.testing.assert_array_equal(f.forward_kinematics(g), g)
    np.testing.assert_array_equal(f.forward_kinematics(g, 1), g)
    J = f.body_jacobian(g)
    assert J.shape == shape + (6, 6)
    np.testing.assert_array_equal(J, np.broadcast_to(np.eye(6), shape + (6, 6)))
    np.testing.assert_array_equal(f.forward_kinematics(g, 0),
                                  np.broadcast_to(np.eye(4), shape + (4, 4)))
    np.testing.assert_array_equal(f.body_jacobian(g, 0), np.zeros(shape + (6, 6)))
    np.testing.assert_allclose(f.spatial_jacobian(g), se3.adjoint(g), atol=1e-15)
    assert f.within_limits(g).shape == shape and np.all(f.within_limits(g))
    np.testing.assert_array_equal(f.check_limits(g), g)


def test_body_twist_moves_the_tip_by_finite_differences() -> None:
    rng = np.random.default_rng(31)
    f = FreeFinger()
    g = random_poses(rng, ())
    V = rng.normal(size=6)
    h = 1e-6
    plus = se3.log(se3.inverse(g) @ f.integrate(g, V, h))
    minus = se3.log(se3.inverse(g) @ f.integrate(g, V, -h))
    np.testing.assert_allclose((plus - minus) / (2 * h), f.body_jacobian(g) @ V, atol=1e-8)
    np.testing.assert_allclose(f.body_velocity(g, V), V)


def test_malformed() -> None:
    f = FreeFinger("ball")
    with pytest.raises(ShapeError,
                       match=r"pose must have shape \(\.\.\., 4, 4\); got shape \(6,\)"):
        f.forward_kinematics(np.zeros(6))
    with pytest.raises(InvalidRotationError, match="pose"):
        f.body_jacobian(2 * np.eye(4))
    with pytest.raises(ChainDefinitionError, match=r"link must be None or 1 \(the fingertip\) or 0 "
                                                   r"\(the palm\) for free finger 'ball'; got 2"):
        f.forward_kinematics(np.eye(4), 2)
