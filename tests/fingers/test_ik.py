"""Inverse kinematics: round trips, batches, limits, partial (weighted) targets, failures."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexkin.exceptions import DexkinError, ShapeError, UnreachableError
from dexkin.fingers import (
    FreeFinger,
    Joint,
    SerialChain,
    inverse_kinematics,
    pose_error,
    solve_ik,
)
from dexkin.lie import se3


def arm6(limits: tuple[float, float] | None = (-2.5, 2.5)) -> SerialChain:
    """A 6R arm with a spherical wrist (Murray–Li–Sastry's elbow manipulator)."""
    l1, l2, l0 = 0.5, 0.4, 0.3
    z, y = [0, 0, 1], [0, 1, 0]
    joints = [Joint.revolute(z, [0, 0, l0], limits=limits),
              Joint.revolute([-1, 0, 0], [0, 0, l0], limits=limits),
              Joint.revolute([-1, 0, 0], [0, l1, l0], limits=limits),
              Joint.revolute(z, [0, l1 + l2, l0], limits=limits),
              Joint.revolute([-1, 0, 0], [0, l1 + l2, l0], limits=limits),
              Joint.revolute(y, [0, l1 + l2, l0], limits=limits)]
    tip = se3.from_rotation_translation(np.eye(3), [0, l1 + l2 + 0.1, l0])
    base = se3.exp([0.1, -0.2, 0.05, 0.2, 0.1, -0.3])
    return SerialChain(joints, tip=tip, base=base, name="arm6")


def mixed5() -> SerialChain:
    rng = np.random.default_rng(50)
    joints = [Joint.revolute(rng.normal(size=3), rng.normal(size=3) * 0.3, limits=(-2, 2)),
              Joint.prismatic(rng.normal(size=3), limits=(-0.5, 0.5)),
              Joint.revolute(rng.normal(size=3), rng.normal(size=3) * 0.3, limits=(-2, 2)),
              Joint.revolute(rng.normal(size=3), rng.normal(size=3) * 0.3),
              Joint.revolute(rng.normal(size=3), rng.normal(size=3) * 0.3, limits=(-2, 2))]
    return SerialChain(joints, tip=se3.exp([0.3, 0.1, 0.2, 0.0, 0.5, 0.0]), name="mixed5")


def test_round_trip_from_a_perturbed_start() -> None:
    chain = arm6()
    rng = np.random.default_rng(51)
    for _ in range(8):
        theta_star = rng.uniform(-2.0, 2.0, size=6)
        target = chain.forward_kinematics(theta_star)
        start = theta_star + rng.normal(scale=0.3, size=6)
        res = inverse_kinematics(chain, target, theta0=start)
        assert bool(res.converged) and float(res.residual) < 1e-9
        assert res.theta.shape == (6,) and res.residual.shape == ()
        assert int(res.iterations) < 30
        np.testing.assert_allclose(chain.forward_kinematics(res.theta), target, atol=1e-9)
        assert bool(chain.within_limits(res.theta))
        assert float(res.translation_residual) < 1e-9 and float(res.rotation_residual) < 1e-9


@pytest.mark.parametrize("shape", [(), (1,), (3, 2)])
def test_batched_ik_equals_the_unbatched_solves(shape) -> None:
    chain = mixed5()
    rng = np.random.default_rng(52)
    theta_star = np.clip(rng.uniform(-1.5, 1.5, size=shape + (5,)), -0.4, 0.4)
    target = chain.forward_kinematics(theta_star)
    start = theta_star + rng.normal(scale=0.1, size=theta_star.shape)
    res = inverse_kinematics(chain, target, theta0=start)
    assert res.theta.shape == shape + (5,)
    for field in (res.residual, res.translation_residual, res.rotation_residual,
                  res.iterations, res.converged):
        assert field.shape == shape
    assert np.all(res.converged) and np.all(res.residual < 1e-9)
    np.testing.assert_allclose(chain.forward_kinematics(res.theta), target, atol=1e-9)
    flat_t, flat_s = target.reshape(-1, 4, 4), start.reshape(-1, 5)
    for i, (t, s) in enumerate(zip(flat_t, flat_s, strict=True)):
        one = inverse_kinematics(chain, t, theta0=s)
        np.testing.assert_allclose(one.theta, res.theta.reshape(-1, 5)[i], atol=1e-9)


def test_theta0_broadcasts_against_the_targets() -> None:
    chain = arm6()
    rng = np.random.default_rng(53)
    theta_star = rng.uniform(-0.5, 0.5, size=(4, 6))
    res = inverse_kinematics(chain, chain.forward_kinematics(theta_star),
                             theta0=np.full(6, 0.1))
    assert res.theta.shape == (4, 6) and np.all(res.converged)


def test_ik_on_an_intermediate_link() -> None:
    chain = arm6()
    theta_star = np.array([0.3, -0.4, 0.8, 0.1, 0.2, -0.3])
    # Link 3 is moved by joints 1..3 only: place its frame, position and orientation (3 dof
    # reach a 3-dim subset of SE(3), which contains the target).
    target = chain.forward_kinematics(theta_star, 3)
    res = inverse_kinematics(chain, target, link=3, theta0=theta_star + 0.1)
    assert bool(res.converged)
    np.testing.assert_allclose(chain.forward_kinematics(res.theta, 3), target, atol=1e-9)


def test_position_only_weights_for_a_short_chain() -> None:
    # A 3R spatial arm cannot reach arbitrary orientations; ask for the position only.
    chain = SerialChain([Joint.revolute([0, 0, 1]), Joint.revolute([0, 1, 0], [0, 0, 0.2]),
                         Joint.revolute([0, 1, 0], [0.5, 0, 0.2])],
                        tip=se3.from_rotation_translation(np.eye(3), [0.9, 0, 0.2]))
    goal = np.array([0.3, 0.4, 0.5])
    target = se3.from_rotation_translation(np.eye(3), goal)
    full = inverse_kinematics(chain, target, theta0=[0.5, -0.5, 0.5])
    assert not bool(full.converged)  # the orientation is out of reach
    res = inverse_kinematics(chain, target, theta0=[0.5, -0.5, 0.5],
                             weights=[1, 1, 1, 0, 0, 0])
    assert bool(res.converged) and float(res.translation_residual) < 1e-10
    np.testing.assert_allclose(chain.forward_kinematics(res.theta)[:3, 3], goal, atol=1e-10)
    assert float(res.rotation_residual) > 0.1  # orientation ignored
    # A boolean mask is the same thing.
    masked = inverse_kinematics(chain, target, theta0=[0.5, -0.5, 0.5],
                                weights=np.array([True, True, True, False, False, False]))
    np.testing.assert_allclose(masked.theta, res.theta)


def planar2() -> SerialChain:
    return SerialChain([Joint.revolute([0, 0, 1]), Joint.revolute([0, 0, 1], [1, 0, 0])],
                       tip=se3.from_rotation_translation(np.eye(3), [2, 0, 0]), name="planar")


def test_unreachable_target_raises_with_the_residual_and_the_tolerance() -> None:
    chain = planar2()
    target = se3.from_rotation_translation(np.eye(3), [5.0, 0.0, 0.0])  # reach is 2
    with pytest.raises(UnreachableError,
                       match=r"finger 'planar' did not reach the target at batch index \(\): "
                             r"residual 3 > tolerance 1e-10 after \d+ iterations") as info:
        inverse_kinematics(chain, target, theta0=[0.3, 0.2], weights=[1, 1, 1, 0, 0, 0],
                           raise_on_failure=True)
    err = info.value
    assert float(err.residual) == pytest.approx(3.0, abs=1e-6)
    assert np.shape(err.theta) == (2,)
    # The closest point is the outstretched arm pointing at the target.
    np.testing.assert_allclose(chain.forward_kinematics(err.theta)[:3, 3], [2, 0, 0], atol=1e-5)
    assert isinstance(err, DexkinError) and isinstance(err, ArithmeticError)
    with pytest.raises(UnreachableError, match=r"residual 3 > tolerance 1e-10"):
        solve_ik(chain, target, theta0=[0.3, 0.2], weights=[1, 1, 1, 0, 0, 0])


def test_unreached_targets_are_reported_without_raising() -> None:
    chain = planar2()
    targets = np.stack([chain.forward_kinematics([0.4, 0.9]),
                        se3.from_rotation_translation(np.eye(3), [0, 4.0, 0])])
    res = inverse_kinematics(chain, targets, theta0=[0.2, 0.5], weights=[1, 1, 1, 0, 0, 0])
    np.testing.assert_array_equal(res.converged, [True, False])
    assert res.residual[1] == pytest.approx(2.0, abs=1e-6)
    assert res.iterations[1] <= 100
    with pytest.raises(UnreachableError, match=r"at batch index \(1,\): residual 2 > tolerance"):
        solve_ik(chain, targets, theta0=[0.2, 0.5], weights=[1, 1, 1, 0, 0, 0])


def test_limits_are_respected() -> None:
    chain = SerialChain([Joint.revolute([0, 0, 1], limits=(-0.5, 0.5)),
                         Joint.revolute([0, 0, 1], [1, 0, 0], limits=(0.0, 2.0))],
                        tip=se3.from_rotation_translation(np.eye(3), [2, 0, 0]))
    outside = np.array([1.2, 0.5])  # joint 1 beyond its limit
    target = chain.forward_kinematics(outside)
    res = inverse_kinematics(chain, target, theta0=[0.4, 0.6])
    assert not bool(res.converged)
    assert bool(chain.within_limits(res.theta))
    free = inverse_kinematics(chain, target, theta0=[0.4, 0.6], respect_limits=False)
    assert bool(free.converged)
    np.testing.assert_allclose(chain.forward_kinematics(free.theta), target, atol=1e-9)
    # A start outside the limits is clamped first.
    inside = inverse_kinematics(chain, chain.forward_kinematics([0.2, 1.0]), theta0=[3.0, 0.5])
    assert bool(inside.converged) and bool(chain.within_limits(inside.theta))


def test_already_solved_takes_no_iterations_and_zero_joint_chain() -> None:
    chain = arm6()
    theta = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    res = inverse_kinematics(chain, chain.forward_kinematics(theta), theta0=theta)
    assert int(res.iterations) == 0 and bool(res.converged)
    fixed = SerialChain([], tip=se3.exp([0.1, 0, 0, 0, 0, 0.2]))
    ok = inverse_kinematics(fixed, fixed.forward_kinematics(np.zeros(0)))
    assert bool(ok.converged) and ok.theta.shape == (0,)
    with pytest.raises(UnreachableError, match="residual"):
        solve_ik(fixed, np.eye(4))


def test_pose_error_is_zero_only_at_the_target_and_matches_the_log() -> None:
    rng = np.random.default_rng(54)
    g = se3.exp(rng.normal(size=(5, 6)))
    T = se3.exp(rng.normal(size=(5, 6)))
    e = pose_error(g, T)
    D = se3.inverse(g) @ T
    np.testing.assert_allclose(e[:, :3], D[:, :3, 3], atol=1e-14)
    np.testing.assert_allclose(e[:, 3:], se3.log(D)[:, 3:], atol=1e-14)
    np.testing.assert_allclose(pose_error(g, g), 0.0, atol=1e-14)


def test_malformed_ik_arguments() -> None:
    chain = planar2()
    target = chain.forward_kinematics([0.1, 0.2])
    with pytest.raises(ShapeError, match=r"target must have shape \(\.\.\., 4, 4\)"):
        inverse_kinematics(chain, np.eye(3))
    with pytest.raises(ShapeError, match=r"theta must have shape \(\.\.\., 2\) for finger"):
        inverse_kinematics(chain, target, theta0=[0.0, 0.0, 0.0])
    with pytest.raises(ShapeError, match=r"weights must have shape \(\.\.\., 6\)"):
        inverse_kinematics(chain, target, weights=[1, 1, 1])
    with pytest.raises(DexkinError, match=r"weights must be non-negative with at least one "
                                          r"positive entry; got \[1\.0, -1\.0"):
        inverse_kinematics(chain, target, weights=[1, -1, 1, 0, 0, 0])
    with pytest.raises(DexkinError, match="at least one positive"):
        inverse_kinematics(chain, target, weights=np.zeros(6))
    with pytest.raises(DexkinError, match="tol must be a positive number; got 0"):
        inverse_kinematics(chain, target, tol=0)
    with pytest.raises(DexkinError,
                       match=r"maxiter must be a non-negative integer ≤ 1000000; got 2\.5"):
        inverse_kinematics(chain, target, maxiter=2.5)  # type: ignore[arg-type]
    with pytest.raises(DexkinError, match="needs a SerialChain; got FreeFinger"):
        inverse_kinematics(FreeFinger(), target)  # type: ignore[arg-type]
    with pytest.raises(ShapeError, match="batch axes do not broadcast"):
        inverse_kinematics(chain, np.broadcast_to(target, (3, 4, 4)), theta0=np.zeros((2, 2)))


def test_maxiter_caps_the_iterations() -> None:
    chain = arm6()
    target = chain.forward_kinematics([1.0, -1.0, 1.0, 0.5, 0.5, 0.5])
    res = inverse_kinematics(chain, target, maxiter=2)
    assert int(res.iterations) <= 2
    assert not bool(res.converged) or float(res.residual) < 1e-10
    assert math.isfinite(float(res.residual))


def test_the_error_jacobian_used_by_the_solver_matches_finite_differences() -> None:
    # ė = −J_e θ̇ with J_e = [[J_v − e_p^ J_ω], [J_l⁻¹(e_ω) J_ω]] (exact, far from the target).
    from dexkin.fingers.ik import _error_and_jacobian

    chain = mixed5()
    rng = np.random.default_rng(55)
    theta = rng.normal(size=(3, 5))
    target = se3.exp(rng.normal(size=(3, 6)) * 1.5)
    _, Je = _error_and_jacobian(chain, theta, target, None)
    h = 1e-6
    for j in range(5):
        d = np.zeros(5)
        d[j] = h
        fd = -(pose_error(chain.forward_kinematics(theta + d), target)
               - pose_error(chain.forward_kinematics(theta - d), target)) / (2 * h)
        np.testing.assert_allclose(Je[..., j], fd, atol=1e-7)
