"""Robust quality (dexkin.stability.robust) against the deterministic and per-sample reference."""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest
from scipy.stats import norm as normal_dist

from dexkin.exceptions import ArgumentError
from dexkin.lie import so3
from dexkin.stability import (
    ContactFrictionModel,
    ContactSystem,
    RobustQuality,
    Uncertainty,
    ferrari_canny,
    force_closure,
    quality,
    robust_quality,
)
from dexkin.stability.batched import epsilon_batch, random_systems
from dexkin.stability.robust import (
    MAX_ROBUST_SAMPLES,
    _quantile_interval,
    _wilson,
    sample_contacts,
)

PWF = ContactFrictionModel("point_with_friction", 0.5)
ALL = Uncertainty(position=0.002, position_3d=0.001, normal=0.08, friction=0.3,
                  pose_translation=0.002, pose_rotation=0.05)


def tetrahedron(r: float = 0.05) -> ContactSystem:
    """Four point contacts with friction at a regular tetrahedron's vertices (force closure)."""
    P = r * np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) / math.sqrt(3)
    return ContactSystem.from_points(P, -P, PWF)


def two_soft_fingers(tan_alpha: float, mu: float, r: float = 0.05) -> ContactSystem:
    """Two soft fingers at (0, 0, ∓r), normals tilted by α from the chord toward a cone edge.

    The chord seen from either contact points along the tangent axis −x (azimuth π, edge k = 4
    of an 8-edge pyramid, where the inscribed pyramid reaches μ): force closure iff tan α < μ
    at both contacts.
    """
    a = math.atan(tan_alpha)
    s, c = math.sin(a), math.cos(a)
    frames = np.zeros((2, 4, 4))
    for i, (z, x, pz) in enumerate([((s, 0, c), (c, 0, -s), -r), ((s, 0, -c), (c, 0, s), r)]):
        zz, xx = np.array(z), np.array(x)
        frames[i, :3, :3] = np.stack([xx, np.cross(zz, xx), zz], axis=-1)
        frames[i, :3, 3] = (0, 0, pz)
        frames[i, 3, 3] = 1
    return ContactSystem.from_frames(frames, ContactFrictionModel("soft_finger", mu, 0.01))


@pytest.mark.parametrize(("which", "norm"), [
    ("tetrahedron", "l1"), ("random_closed", "l1"), ("random_open", "l1"),
    ("tetrahedron", "linf"), ("random_closed", "linf"), ("random_open", "linf")])
def test_zero_uncertainty_is_the_deterministic_quality(which: str, norm: str) -> None:
    system = {"tetrahedron": tetrahedron(),
              "random_closed": random_systems(3, 4, seed=2, spread=0.1).item((0,)),
              "random_open": random_systems(3, 4, seed=1, spread=0.1).item((0,))}[which]
    # the L∞ reference (Qhull on Π(n_gen + 1) Minkowski sums) takes minutes: for L∞ the batched
    # core, tested equal to it in test_batched.py, is the reference
    ref = float((ferrari_canny if norm == "l1" else epsilon_batch)(system, norm=norm).epsilon)
    fc = bool(force_closure(system).force_closure)
    assert fc == (which != "random_open")
    r = robust_quality(system, None, Uncertainty(), n_samples=80, norm=norm)  # (> 2 x pilot)
    batch = float(epsilon_batch(system, norm=norm).epsilon)
    assert np.all(r.epsilon == batch)  # the same batched core, bit for bit
    np.testing.assert_allclose(r.epsilon, ref, rtol=0, atol=1e-12)
    assert np.all(r.force_closure == fc)
    assert r.force_closure_probability == float(fc)
    assert r.force_closure_probability_error == 0.0
    assert r.epsilon_mean == pytest.approx(ref, abs=1e-12)
    assert r.epsilon_p05 == pytest.approx(ref, abs=1e-12)
    assert r.epsilon_p05_interval == (pytest.approx(ref, abs=1e-12),) * 2
    assert r.epsilon_mean_error < 1e-15


def test_vanishing_uncertainty_tends_to_the_deterministic_value() -> None:
    system = tetrahedron()
    ref = float(ferrari_canny(system).epsilon)
    errs = []
    for scale in (1e-2, 1e-4, 1e-6):
        u = Uncertainty(position=0.05 * scale, normal=scale, friction=scale,
                        pose_translation=0.05 * scale, pose_rotation=scale)
        r = robust_quality(system, None, u, n_samples=50)
        errs.append(float(np.max(np.abs(r.epsilon - ref))))
        assert r.force_closure_probability == 1.0
    assert errs[2] < 1e-5 and errs[2] < errs[1] < errs[0]


@pytest.mark.parametrize("mode", ["relative", "absolute"])
def test_samples_equal_the_reference_built_one_by_one(mode: str) -> None:
    mixed = ContactSystem(tetrahedron().frames,
                          (PWF, ContactFrictionModel("soft_finger", 0.4, 0.01), PWF,
                           ContactFrictionModel("frictionless")), np.asarray(0.05))
    u = dataclasses.replace(ALL, friction=0.6 if mode == "relative" else 0.3, friction_mode=mode)
    for system in (tetrahedron(), mixed):
        n = 24
        r = robust_quality(system, None, u, n_samples=n, seed=3)
        s = sample_contacts(system, u, n, 3)
        assert np.any(s.mu[:, :3] == 0)  # the clip at 0 is exercised (σ large)
        for i in range(n):
            one = s.system(i)
            assert float(ferrari_canny(one).epsilon) == pytest.approx(r.epsilon[i], abs=1e-9)
            assert bool(force_closure(one).force_closure) == r.force_closure[i]
        assert r.force_closure_probability > 0


def test_perturbations_have_their_stated_geometry() -> None:
    system = tetrahedron()
    R0, p0 = system.frames[:, :3, :3], system.frames[:, :3, 3]
    n = 4000
    # 1. tangent-plane position: the displacement is ⟂ the normal, with σ per tangent axis
    s = sample_contacts(system, Uncertainty(position=0.003), n, 1)
    d = s.frames[..., :3, 3] - p0
    assert np.max(np.abs(np.einsum("...i,...i", d, R0[:, :, 2]))) < 1e-15
    assert np.std(d @ np.array([1.0, 0, 0])) > 0
    tangential = np.einsum("nmi,mij->nmj", d, R0)[..., :2]
    np.testing.assert_allclose(np.std(tangential, axis=(0, 1)), 0.003, rtol=0.05)
    np.testing.assert_array_equal(s.frames[..., :3, :3], np.broadcast_to(R0, (n, 4, 3, 3)))
    # 2. normal: turned by |θ| (half-normal, mean σ √(2/π)) about an axis ⟂ the nominal normal
    s = sample_contacts(system, Uncertainty(normal=0.1), n, 1)
    rel = np.swapaxes(R0, -1, -2) @ s.frames[..., :3, :3]
    w = so3.log(rel)
    assert np.max(np.abs(w[..., 2])) < 1e-12
    assert np.mean(np.linalg.norm(w, axis=-1)) == pytest.approx(0.1 * math.sqrt(2 / math.pi),
                                                                rel=0.05)
    np.testing.assert_array_equal(s.frames[..., :3, 3], np.broadcast_to(p0, (n, 4, 3)))
    # 3. pose: rigid, the same δ for every contact of a sample
    s = sample_contacts(system, Uncertainty(pose_translation=0.01, pose_rotation=0.2), n, 1)
    delta = s.frames[:, 0] @ np.linalg.inv(system.frames[0])
    np.testing.assert_allclose(s.frames, delta[:, None] @ system.frames, atol=1e-15)
    np.testing.assert_allclose(np.std(delta[:, :3, 3], axis=0), 0.01, rtol=0.1)
    # 4. friction: μ (1 + σ ξ) clipped at 0
    s = sample_contacts(system, Uncertainty(friction=0.5), n, 1)
    assert np.mean(s.mu == 0) == pytest.approx(normal_dist.cdf(-2.0), abs=0.01)
    assert np.mean(s.mu) == pytest.approx(0.5, rel=0.05)


def test_known_probability_of_two_soft_fingers() -> None:
    tan_alpha, mu0, sigma = 0.4, 0.45, 0.08
    # the threshold the closed form assumes, checked deterministically
    assert force_closure(two_soft_fingers(tan_alpha, tan_alpha + 1e-3)).force_closure
    assert not force_closure(two_soft_fingers(tan_alpha, tan_alpha - 1e-3)).force_closure
    system = two_soft_fingers(tan_alpha, mu0)
    n = 2000
    p_exact = normal_dist.cdf((mu0 - tan_alpha) / sigma) ** 2
    for mode, u in [("absolute", Uncertainty(friction=sigma, friction_mode="absolute")),
                    ("relative", Uncertainty(friction=sigma / mu0))]:
        r = robust_quality(system, None, u, n_samples=n, seed=7, positive_part=True)
        se = math.sqrt(p_exact * (1 - p_exact) / n)
        assert abs(r.force_closure_probability - p_exact) < 3 * se, mode
        assert r.force_closure_probability_error == pytest.approx(se, rel=0.1)
        lo, hi = r.force_closure_probability_interval
        assert lo < r.force_closure_probability < hi and hi - lo == pytest.approx(
            2 * 1.96 * se, rel=0.1)


def test_monte_carlo_errors_cover_the_truth() -> None:
    """The Wilson and order-statistic intervals cover at about their confidence level."""
    rng = np.random.default_rng(0)
    reps, n = 400, 200
    x = rng.uniform(size=(reps, n))
    cover_q = np.mean([lo <= 0.05 <= hi for lo, hi in (_quantile_interval(xi, 0.05) for xi in x)])
    k = np.sum(x < 0.3, axis=1)
    cover_p = np.mean([lo <= 0.3 <= hi for lo, hi in (_wilson(int(ki), n) for ki in k)])
    assert 0.92 <= cover_q <= 0.99 and 0.92 <= cover_p <= 0.98
    assert _wilson(0, n)[0] == 0.0 and _wilson(n, n)[1] == 1.0 and _wilson(0, n)[1] > 0


def test_quality_with_uncertainty_is_robust_quality() -> None:
    system = random_systems(3, 4, seed=2, spread=0.1).item((0,))
    q = quality(system, ["epsilon_l1", "epsilon_linf"], uncertainty=ALL, n_samples=40, seed=5)
    r1 = robust_quality(system, None, ALL, n_samples=40, seed=5)
    rinf = robust_quality(system, None, ALL, n_samples=40, seed=5, norm="linf")
    assert float(q["epsilon_l1_mean"]) == r1.epsilon_mean
    assert float(q["epsilon_l1_mean_error"]) == r1.epsilon_mean_error
    assert (float(q["epsilon_linf_p05_low"]), float(q["epsilon_linf_p05_high"])) == (
        rinf.epsilon_p05_interval)
    assert float(q["epsilon_linf_p05"]) == rinf.epsilon_p05
    assert float(q["force_closure_probability"]) == r1.force_closure_probability
    assert np.all(rinf.epsilon >= r1.epsilon - 1e-12)  # ε_∞ ≥ ε₁ sample by sample
    assert list(quality(system, uncertainty=ALL, n_samples=10)) == [
        "epsilon_l1_mean", "epsilon_l1_mean_error", "epsilon_l1_p05", "epsilon_l1_p05_low",
        "epsilon_l1_p05_high", "force_closure_probability", "force_closure_probability_error",
        "force_closure_probability_low", "force_closure_probability_high"]


def test_seeded_and_frozen() -> None:
    system = tetrahedron()
    a = robust_quality(system, None, ALL, n_samples=30, seed=11)
    b = robust_quality(system, None, ALL, n_samples=30, seed=11)
    c = robust_quality(system, None, ALL, n_samples=30, seed=12)
    assert np.array_equal(a.epsilon, b.epsilon) and a.epsilon_p05 == b.epsilon_p05
    assert not np.array_equal(a.epsilon, c.epsilon)
    assert (a.n_samples, a.seed, a.norm) == (30, 11, "l1")
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.epsilon_mean = 0.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        a.epsilon[0] = 0.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        ALL.normal = 1.0  # type: ignore[misc]
    assert isinstance(a, RobustQuality) and Uncertainty().is_zero and not ALL.is_zero


@pytest.mark.parametrize("field", ["position", "position_3d", "normal", "friction",
                                   "pose_translation", "pose_rotation"])
@pytest.mark.parametrize("value", [-0.1, math.nan, math.inf, True, "0.1", None])
def test_bad_sigmas_raise(field: str, value: object) -> None:
    msg = f"Uncertainty.{field} must be a finite number ≥ 0 (a standard deviation); got {value!r}"
    with pytest.raises(ArgumentError, match=re.escape(msg)):
        Uncertainty(**{field: value})  # type: ignore[arg-type]


def test_bad_arguments_raise() -> None:
    system = tetrahedron()
    with pytest.raises(ArgumentError, match="friction_mode must be 'relative' or 'absolute'; "
                                            "got 'percent'"):
        Uncertainty(friction_mode="percent")  # type: ignore[arg-type]
    for n in (1, 0, MAX_ROBUST_SAMPLES + 1, 2.0, True):
        with pytest.raises(ArgumentError, match=f"n_samples must be an integer ≥ 2 and ≤ "
                                                f"{MAX_ROBUST_SAMPLES}; got {n!r}"):
            robust_quality(system, None, ALL, n_samples=n)  # type: ignore[arg-type]
    with pytest.raises(ArgumentError, match="seed must be an integer ≥ 0; got -1"):
        robust_quality(system, None, ALL, seed=-1)
    with pytest.raises(ArgumentError, match=r"one grasp \(batch shape \(\)\); got batch shape "
                                            r"\(3,\)"):
        robust_quality(random_systems(3, 4), None, ALL)
    with pytest.raises(ArgumentError, match="uncertainty must be an Uncertainty; got dict"):
        robust_quality(system, None, {"normal": 0.1})  # type: ignore[arg-type]
    with pytest.raises(ArgumentError, match="norm must be 'l1' or 'linf'; got 'l2'"):
        robust_quality(system, None, ALL, norm="l2")  # type: ignore[arg-type]
    with pytest.raises(ArgumentError, match=r"with uncertainty=, quality computes \['epsilon_l1', "
                                            r"'epsilon_linf'\]; got \['margin'\]"):
        quality(system, ["epsilon_l1", "margin"], uncertainty=ALL)
    with pytest.raises(ArgumentError, match="do not pass friction= or length="):
        robust_quality(system, PWF, ALL)
