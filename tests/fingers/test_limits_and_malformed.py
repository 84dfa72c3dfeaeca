"""Joint limits, and malformed input to chains raising dexkin's errors with clear messages."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexkin.exceptions import (
    ChainDefinitionError,
    DexkinError,
    InvalidRotationError,
    JointLimitError,
    ShapeError,
)
from dexkin.fingers import Joint, SerialChain

CHAIN = SerialChain(
    [Joint.revolute([0, 0, 1], limits=(-1.0, 1.0)), Joint.prismatic([1, 0, 0], limits=(0.0, 0.5)),
     Joint.revolute([0, 1, 0], [0.2, 0, 0])],
    name="index")


def test_joint_limits_array() -> None:
    np.testing.assert_array_equal(CHAIN.joint_limits,
                                  [[-1.0, 1.0], [0.0, 0.5], [-math.inf, math.inf]])
    assert CHAIN.joint_limits.shape == (CHAIN.dof, 2)


def test_within_limits_is_batched() -> None:
    theta = np.array([[[0.0, 0.1, 5.0], [1.5, 0.1, 0.0]],
                      [[0.0, 0.6, 0.0], [-1.0, 0.5, -9.0]],
                      [[0.99, 0.0, 0.0], [0.0, -0.01, 0.0]]])
    np.testing.assert_array_equal(CHAIN.within_limits(theta),
                                  [[True, False], [False, True], [True, False]])
    assert CHAIN.within_limits(theta[0, 0]).shape == ()
    assert bool(CHAIN.within_limits([0.0, -0.01, 0.0], tol=0.02))


def test_check_limits_names_the_joint_value_limits_and_batch_index() -> None:
    ok = CHAIN.check_limits([0.5, 0.2, 3.0])
    np.testing.assert_array_equal(ok, [0.5, 0.2, 3.0])
    with pytest.raises(JointLimitError,
                       match=r"joint 1 of finger 'index' is outside its limits: theta\[\.\.\., 1\] "
                             r"= 0\.7 at batch index \(1,\), expected within \[0, 0\.5\]") as info:
        CHAIN.check_limits([[0.0, 0.1, 0.0], [0.0, 0.7, 0.0]])
    err = info.value
    assert err.joint == 1 and err.value == pytest.approx(0.7) and err.limits == (0.0, 0.5)
    assert err.index == (1,)
    assert isinstance(err, DexkinError) and isinstance(err, ValueError)
    CHAIN.check_limits([1.05, 0.0, 0.0], tol=0.1)
    with pytest.raises(JointLimitError, match=r"\(tolerance 0\.01\)"):
        CHAIN.check_limits([1.05, 0.0, 0.0], tol=0.01)


def test_clip_to_limits() -> None:
    np.testing.assert_array_equal(CHAIN.clip_to_limits([[2.0, -1.0, 7.0]]), [[1.0, 0.0, 7.0]])


@pytest.mark.parametrize("bad", [np.zeros(2), np.zeros((4, 2)), np.zeros((2, 4)), 0.5])
def test_wrong_theta_length_names_the_expected_shape(bad) -> None:
    for method in (CHAIN.forward_kinematics, CHAIN.body_jacobian, CHAIN.spatial_jacobian):
        with pytest.raises(ShapeError,
                           match=r"theta must have shape \(\.\.\., 3\) for finger 'index' with 3 "
                                 r"joints; got shape"):
            method(bad)
    with pytest.raises(ShapeError, match=r"theta must have shape \(\.\.\., 3\)"):
        CHAIN.within_limits(bad)


def test_non_finite_theta() -> None:
    with pytest.raises(ShapeError, match="theta must be finite"):
        CHAIN.forward_kinematics([0.0, np.nan, 0.0])


@pytest.mark.parametrize("link", [-1, 4, 1.5, "tip", True])
def test_bad_link(link) -> None:
    with pytest.raises(ChainDefinitionError,
                       match=r"link must be None \(the tip\) or an integer in 0\.\.3 for finger "
                             r"'index' with 3 joints; got"):
        CHAIN.forward_kinematics(np.zeros(3), link)
    with pytest.raises(ChainDefinitionError, match="link must be None"):
        CHAIN.link_frame_at_zero(link)


def test_numpy_integer_links_are_accepted() -> None:
    np.testing.assert_array_equal(CHAIN.body_jacobian(np.zeros(3), np.int64(2)),
                                  CHAIN.body_jacobian(np.zeros(3), 2))


def test_bad_joints_argument() -> None:
    with pytest.raises(ChainDefinitionError, match=r"joints\[1\] must be a dexkin\.fingers\.Joint; "
                                                   r"got str"):
        SerialChain([Joint.revolute([0, 0, 1]), "revolute"])  # type: ignore[list-item]
    with pytest.raises(ChainDefinitionError, match="joints must be a sequence of Joint; got Joint"):
        SerialChain(Joint.revolute([0, 0, 1]))  # type: ignore[arg-type]


def test_bad_tip_and_base() -> None:
    with pytest.raises(ShapeError, match=r"tip must be a single transform of shape \(4, 4\); got "
                                         r"shape \(2, 4, 4\)"):
        SerialChain([], tip=np.broadcast_to(np.eye(4), (2, 4, 4)))
    with pytest.raises(InvalidRotationError, match="base"):
        SerialChain([], base=2 * np.eye(4))
    with pytest.raises(ShapeError, match=r"tip must have shape \(\.\.\., 4, 4\)"):
        SerialChain([], tip=np.eye(3))
