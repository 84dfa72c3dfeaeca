"""Joints: screw axes, normalisation, factories and malformed definitions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexkin.exceptions import ChainDefinitionError, DexkinError, ShapeError
from dexkin.fingers import JOINT_TYPES, Joint
from dexkin.lie import se3


def test_revolute_screw_is_minus_omega_cross_q_then_omega() -> None:
    j = Joint("revolute", np.array([0.0, 0.0, 2.0]), np.array([1.0, 2.0, 3.0]))
    np.testing.assert_allclose(j.axis, [0.0, 0.0, 1.0])
    # −ω × q = −(0, 0, 1) × (1, 2, 3) = (2, −1, 0)
    np.testing.assert_allclose(j.screw, [2.0, -1.0, 0.0, 0.0, 0.0, 1.0])


def test_prismatic_screw_is_axis_then_zero_and_ignores_the_point() -> None:
    j = Joint("prismatic", np.array([3.0, 0.0, 4.0]), np.array([5.0, 5.0, 5.0]))
    np.testing.assert_allclose(j.screw, [0.6, 0.0, 0.8, 0.0, 0.0, 0.0])


def test_revolute_exponential_rotates_about_the_line() -> None:
    # A point on the axis is fixed; a point off it turns by θ about the axis.
    q = np.array([1.0, -2.0, 0.5])
    j = Joint.revolute([1.0, 1.0, 0.0], q)
    g = se3.exp(j.screw * 0.7)
    np.testing.assert_allclose(se3.transform_points(g, q), q, atol=1e-14)
    x = q + np.array([0.0, 0.0, 1.0])
    y = se3.transform_points(g, x)
    np.testing.assert_allclose(np.linalg.norm(y - q), 1.0, atol=1e-14)
    np.testing.assert_allclose(np.dot(y - q, [0.0, 0.0, 1.0]), math.cos(0.7), atol=1e-14)


def test_factories_and_fields() -> None:
    r = Joint.revolute([0, 1, 0], [1, 0, 0], limits=(-1, 2), name="knuckle")
    assert r.type == "revolute" and r.limits == (-1.0, 2.0) and r.name == "knuckle"
    assert r.bounds == (-1.0, 2.0)
    p = Joint.prismatic([0, 0, 1])
    assert p.type == "prismatic" and p.limits is None and p.bounds == (-math.inf, math.inf)
    np.testing.assert_array_equal(p.point, np.zeros(3))
    assert "knuckle" in repr(r) and "prismatic" in repr(p)
    assert JOINT_TYPES == ("revolute", "prismatic")


def test_joint_is_frozen_and_its_arrays_read_only() -> None:
    j = Joint.revolute([0, 0, 1])
    with pytest.raises(AttributeError):
        j.type = "prismatic"  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        j.axis[0] = 1.0


def test_bad_joint_type_lists_the_valid_types() -> None:
    with pytest.raises(ChainDefinitionError,
                       match=r"joint type must be one of 'revolute', 'prismatic'; got 'hinge'"):
        Joint("hinge", np.array([0.0, 0.0, 1.0]))


def test_zero_axis() -> None:
    with pytest.raises(ChainDefinitionError,
                       match=r"joint axis must be a non-zero vector; got \[0\.0, 0\.0, 0\.0\]"):
        Joint.revolute([0, 0, 0])


@pytest.mark.parametrize("limits", [(1.0, -1.0), (0.5, 0.5), (float("nan"), 1.0)])
def test_limits_must_be_increasing(limits) -> None:
    with pytest.raises(ChainDefinitionError, match=r"joint limits must satisfy low < high; got"):
        Joint.revolute([0, 0, 1], limits=limits)


def test_limits_must_be_a_pair() -> None:
    with pytest.raises(ChainDefinitionError, match=r"must be a pair \(low, high\).*got 3"):
        Joint.revolute([0, 0, 1], limits=3)  # type: ignore[arg-type]
    with pytest.raises(ChainDefinitionError, match="must be a pair"):
        Joint.revolute([0, 0, 1], limits=(0, 1, 2))  # type: ignore[arg-type]


def test_axis_shape() -> None:
    with pytest.raises(ShapeError, match=r"joint axis must have shape \(\.\.\., 3\); got shape"):
        Joint.revolute([0, 1])
    with pytest.raises(ShapeError, match=r"joint point must have shape \(3,\); got shape \(2, 3\)"):
        Joint.revolute([0, 0, 1], np.zeros((2, 3)))
    with pytest.raises(ShapeError, match="must be finite"):
        Joint.prismatic([np.nan, 0, 1])


def test_errors_are_dexkin_errors() -> None:
    with pytest.raises(DexkinError):
        Joint.revolute([0, 0, 0])
    with pytest.raises(ValueError):
        Joint("slider", np.ones(3))
