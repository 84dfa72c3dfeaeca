"""Batched stability (dexkin.stability.batched) against the reference path, grasp by grasp."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.exceptions import ArgumentError, FrictionModelError, ShapeError
from dexkin.fast.pipeline import numba_available
from dexkin.stability import ContactFrictionModel, ContactSystem, ferrari_canny, force_closure
from dexkin.stability.batched import (
    benchmark,
    epsilon_batch,
    force_closure_batch,
    random_systems,
    stability_batch,
)
from dexkin.stability.quality import _svd_measures

from .test_closure import on_sphere

needs_numba = pytest.mark.skipif(not numba_available(), reason="Numba is not installed")
BACKENDS = ["numpy", pytest.param("numba", marks=needs_numba)]


def assert_same_as_reference(system: ContactSystem, norm: str = "l1", n_edges: int = 8,
                             backend: str = "auto") -> None:
    got = epsilon_batch(system, norm=norm, n_edges=n_edges, backend=backend)
    ref = ferrari_canny(system, norm=norm, n_edges=n_edges)
    assert got.epsilon.shape == ref.epsilon.shape
    # the exact ε lies in [ε − error, ε] for both: their brackets must meet (1e-9 slack)
    lo = np.maximum(got.epsilon - got.epsilon_error, ref.epsilon - ref.epsilon_error)
    hi = np.minimum(got.epsilon, ref.epsilon)
    assert np.all(lo <= hi + 1e-9)
    exact = ref.epsilon_error == 0
    np.testing.assert_allclose(got.epsilon[exact], ref.epsilon[exact], rtol=0, atol=1e-9)
    flat = np.isnan(ref.weakest_direction[..., 0])
    assert np.array_equal(np.isnan(got.weakest_direction[..., 0]), flat)
    # the direction: a unit normal whose support value is ε (checked on the kernel's grasps)
    kern = ~got.by_reference & ~flat
    if norm == "l1" and np.any(kern):  # also ε ≤ 0: the whole hull's facet supports P
        W = np.concatenate(system.edge_wrenches(n_edges), axis=-2)[kern]
        u = got.weakest_direction[kern]
        np.testing.assert_allclose(np.linalg.norm(u, axis=-1), 1.0, atol=1e-12)
        h = np.max(np.einsum("bij,bj->bi", W, u), axis=-1)
        np.testing.assert_allclose(h, got.epsilon[kern], atol=1e-9)


def assert_closure_as_reference(system: ContactSystem, n_edges: int = 8,
                                backend: str = "auto") -> None:
    got = force_closure_batch(system, n_edges=n_edges, backend=backend)
    ref = force_closure(system, n_edges=n_edges)
    np.testing.assert_array_equal(got.force_closure, ref.force_closure)
    np.testing.assert_array_equal(got.rank_G, ref.rank_G)
    np.testing.assert_allclose(got.margin, ref.margin, rtol=0, atol=1e-9)
    assert got.internal_force_depth is not None
    np.testing.assert_allclose(got.internal_force_depth, ref.internal_force_depth, rtol=0,
                               atol=1e-9)  # -inf where infeasible, on both
    pos = force_closure_batch(system, n_edges=n_edges, positive_part=True, backend=backend)
    np.testing.assert_array_equal(pos.force_closure, ref.force_closure)
    np.testing.assert_allclose(pos.margin, np.maximum(ref.margin, 0.0), rtol=0, atol=1e-9)
    assert pos.internal_force_depth is None


@pytest.mark.parametrize("m", [3, 4, 5])
def test_force_closure_margin_equals_the_reference_on_random_grasps(m: int) -> None:
    system = random_systems(40, m, seed=20 + m)
    assert_closure_as_reference(system)
    got = force_closure_batch(system)
    if numba_available():
        assert not np.any(got.by_reference & got.force_closure & (got.margin > 1e-6))


@pytest.mark.slow
@pytest.mark.parametrize(("m", "mu", "spread"), [(3, 1.5, 0.6), (4, 0.5, 0.3), (5, 0.2, 0.1)])
def test_force_closure_margin_equals_the_reference_on_thousands(m: int, mu: float,
                                                                spread: float) -> None:
    assert_closure_as_reference(random_systems(500, m, mu=mu, spread=spread, seed=m))


@pytest.mark.parametrize("backend", BACKENDS)
def test_force_closure_of_other_contact_kinds_uses_the_reference(backend: str) -> None:
    s = mixed_system(12, 4)  # soft fingers and μ = 0: no pyramid shift, the reference LP
    assert_closure_as_reference(s, n_edges=5, backend=backend)
    assert np.all(force_closure_batch(s, backend=backend).by_reference)
    frictionless = ContactSystem(random_systems(8, 7, seed=1).frames,
                                 (ContactFrictionModel("frictionless"),) * 7, np.ones(8))
    assert_closure_as_reference(frictionless, backend=backend)


@pytest.mark.parametrize("m", [3, 4, 5])
def test_epsilon_l1_equals_the_reference_on_random_grasps(m: int) -> None:
    system = random_systems(40, m, seed=10 + m)
    assert_same_as_reference(system)
    got = epsilon_batch(system)
    assert np.any(got.epsilon < -1e-3) and np.any(got.epsilon > 1e-3)
    if got.backend == "numba":  # the kernels settled every grasp (none is flat), also ε < 0
        assert not np.any(got.by_reference)


@needs_numba
@pytest.mark.parametrize("shift", [0.0, 0.8, 3.0])
def test_whole_hull_kernel_equals_qhull_on_point_clouds(shift: float) -> None:
    """The whole-hull kernel (the ε of grasps that are not force closure) against Qhull's facet
    list on clouds that are not wrench sets: Gaussian points with the origin inside, near the
    boundary and outside, and integer points (many coplanar facets, where the kernel may
    decline but, when it answers, answers Qhull's value)."""
    from scipy.spatial import ConvexHull

    from dexkin.stability._hull_kernel import full_hull_batch

    rng = np.random.default_rng(int(10 * shift))
    gauss = rng.normal(size=(60, 30, 6)) + shift * rng.normal(size=(60, 1, 6))
    lattice = rng.integers(-2, 3, size=(30, 30, 6)).astype(float) + shift
    for W in (gauss, lattice):
        eps = np.zeros(len(W))
        direction = np.zeros((len(W), 6))
        status = np.zeros(len(W), dtype=np.int64)
        full_hull_batch(W, 1e-12, eps, direction, status)
        ok = status == 0
        assert np.mean(ok) > (0.95 if W is gauss else 0.2)
        for b in np.flatnonzero(ok):
            hull = ConvexHull(W[b])
            assert eps[b] == pytest.approx(float(np.min(-hull.equations[:, -1])), abs=1e-12)
            assert np.max(W[b] @ direction[b]) == pytest.approx(eps[b], abs=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize(("m", "mu", "spread"), [(3, 1.5, 0.6), (4, 0.5, 0.3), (5, 0.2, 0.1)])
def test_epsilon_l1_equals_the_reference_on_thousands_of_grasps(m: int, mu: float,
                                                                spread: float) -> None:
    assert_same_as_reference(random_systems(500, m, mu=mu, spread=spread, seed=m))


@pytest.mark.parametrize("backend", BACKENDS)
def test_positive_part_is_the_reference_clipped_at_zero(backend: str) -> None:
    system = random_systems(50, 4, seed=3)
    got = epsilon_batch(system, positive_part=True, backend=backend)
    ref = ferrari_canny(system)
    np.testing.assert_allclose(got.epsilon, np.maximum(ref.epsilon, 0.0), rtol=0, atol=1e-9)
    assert np.any(ref.epsilon < -1e-3) and np.any(ref.epsilon > 1e-3)


@pytest.mark.parametrize("m", [2, 3])
def test_epsilon_linf_equals_the_reference(m: int) -> None:
    system = random_systems(12, m, mu=0.8, spread=0.2, seed=m)
    assert_same_as_reference(system, norm="linf", n_edges=4)


def mixed_system(n: int, seed: int) -> ContactSystem:
    """Soft fingers, point contacts and a frictionless one, per-item lengths."""
    rng = np.random.default_rng(seed)
    P = rng.normal(size=(n, 4, 3))
    P /= np.linalg.norm(P, axis=-1, keepdims=True)
    N = -P + 0.3 * rng.normal(size=P.shape)
    models = [ContactFrictionModel("soft_finger", 0.6, 0.05),
              ContactFrictionModel("point_with_friction", 0.4),
              ContactFrictionModel("soft_finger", 0.3, 0.0),
              ContactFrictionModel("frictionless")]
    return ContactSystem.from_points(P, N, models, length=rng.uniform(0.5, 2.0, n))


@pytest.mark.parametrize("backend", BACKENDS)
def test_mixed_contact_kinds_and_lengths(backend: str) -> None:
    assert_same_as_reference(mixed_system(24, 1), backend=backend)
    assert_same_as_reference(mixed_system(3, 2), norm="linf", n_edges=3, backend=backend)


def test_boundary_grasps_are_reported_as_the_reference() -> None:
    """μ bisected until the force-closure margin is within 1e-9 of 0 (the origin on the
    boundary of the hull of the linearized cones): ε = the reference's there."""
    rng = np.random.default_rng(7)
    found = 0
    for _ in range(4):
        P = rng.normal(size=(4, 3))
        P /= np.linalg.norm(P, axis=-1, keepdims=True)
        N = -P + 0.3 * rng.normal(size=P.shape)

        def margin(mu: float, P=P, N=N) -> float:
            s = ContactSystem.from_points(P, N, ContactFrictionModel("point_with_friction", mu))
            return float(force_closure(s).internal_force_depth)

        lo, hi = 0.0, 3.0
        if margin(hi) <= 0:
            continue
        for _ in range(42):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if margin(mid) > 0 else (mid, hi)
        for mu in (lo, hi):
            s = ContactSystem.from_points(P, N, ContactFrictionModel("point_with_friction", mu))
            fc = force_closure(s)
            assert abs(float(fc.internal_force_depth)) <= 1e-9
            assert_same_as_reference(s)
            assert_closure_as_reference(s)
            if found == 0:
                assert_same_as_reference(s, norm="linf", n_edges=3)
        found += 1
    assert found >= 2


def test_degenerate_wrench_sets() -> None:
    """Flat sets (two hard fingers: rank G = 5; one contact; coincident contacts) give ε = 0
    and a NaN direction, like the reference; a batch mixes them with ordinary grasps."""
    P2, N2 = on_sphere([0.0, np.pi])
    two = ContactSystem.from_points(P2, N2, ContactFrictionModel("point_with_friction", 0.5))
    one = ContactSystem.from_points(P2[:1], N2[:1],
                                    ContactFrictionModel("point_with_friction", 0.5))
    for s in (two, one):
        got = epsilon_batch(s)
        assert float(got.epsilon) == 0.0 and np.all(np.isnan(got.weakest_direction))
        assert bool(got.by_reference)
        assert_same_as_reference(s)
        assert_same_as_reference(s, norm="linf", n_edges=4)
        if s.m == 2:
            assert_closure_as_reference(s)  # rank 5, the fingers squeeze: depth > 0, margin 0
    base = random_systems(5, 3, seed=4)
    frames = np.array(base.frames)
    frames[2, 1] = frames[2, 0]
    frames[2, 2] = frames[2, 0]  # three coincident contacts: a 3-D wrench set
    frames[3, :, :3, 3] = 0.0  # every contact at the origin (length given): no torques
    s = ContactSystem(frames, base.friction, np.ones(5))
    got = epsilon_batch(s)
    assert got.epsilon[2] == 0.0 and got.epsilon[3] == 0.0
    assert_same_as_reference(s)
    assert_closure_as_reference(s)


@pytest.mark.parametrize("backend", BACKENDS)
def test_batch_shapes(backend: str) -> None:
    s = random_systems(6, 4, seed=5)
    grid = ContactSystem(s.frames.reshape(3, 2, 4, 4, 4), s.friction, np.ones((3, 2)))
    flat = ContactSystem(s.frames, s.friction, np.ones(6))
    g = epsilon_batch(grid, backend=backend)
    f = epsilon_batch(flat, backend=backend)
    assert g.epsilon.shape == (3, 2) and g.weakest_direction.shape == (3, 2, 6)
    np.testing.assert_array_equal(g.epsilon.reshape(6), f.epsilon)
    single = epsilon_batch(flat.item((0,)), backend=backend)
    assert single.epsilon.shape == () and single.weakest_direction.shape == (6,)
    assert float(single.epsilon) == f.epsilon[0]
    empty = ContactSystem(s.frames[:0], s.friction, np.ones(0))
    assert epsilon_batch(empty, backend=backend).epsilon.shape == (0,)
    assert force_closure_batch(empty, backend=backend).margin.shape == (0,)
    fg = force_closure_batch(grid, backend=backend)
    np.testing.assert_array_equal(fg.margin.reshape(6),
                                  force_closure_batch(flat, backend=backend).margin)


def test_stability_batch_equals_the_reference_functions() -> None:
    s = mixed_system(10, 3)
    s = ContactSystem(random_systems(10, 3, seed=9).frames, s.friction[:3], s.length)
    got = stability_batch(s, linf=True, n_edges=3)
    fc = force_closure(s, n_edges=3)
    np.testing.assert_array_equal(got.force_closure, fc.force_closure)
    np.testing.assert_allclose(got.margin, fc.margin, rtol=0, atol=1e-9)
    np.testing.assert_allclose(got.epsilon_l1, ferrari_canny(s, n_edges=3).epsilon, atol=1e-9)
    assert got.epsilon_linf is not None
    np.testing.assert_allclose(got.epsilon_linf, ferrari_canny(s, norm="linf", n_edges=3)
                               .epsilon, atol=1e-9)
    svd = _svd_measures(s.scaled_grasp_map()[..., s.effective_columns()])
    np.testing.assert_array_equal(got.sigma_min, svd["sigma_min"])
    assert stability_batch(s).epsilon_linf is None
    p = random_systems(40, 4, seed=12)  # point contacts: one kernel run gives margin and ε₁
    for pp in (False, True):
        got = stability_batch(p, positive_part=pp)
        fc = force_closure(p)
        eps = ferrari_canny(p).epsilon
        np.testing.assert_array_equal(got.force_closure, fc.force_closure)
        np.testing.assert_allclose(got.margin, np.maximum(fc.margin, 0) if pp else fc.margin,
                                   rtol=0, atol=1e-9)
        np.testing.assert_allclose(got.epsilon_l1, np.maximum(eps, 0) if pp else eps, rtol=0,
                                   atol=1e-9)


def test_benchmark_reports_both_paths() -> None:
    out = benchmark(3, n_grasps=20, n_reference=3, repeats=1)
    assert out["max_abs_difference"] <= 1e-9
    for key in ("batched_grasps_per_s", "batched_positive_part_grasps_per_s",
                "batched_force_closure_only_grasps_per_s",
                "reference_grasps_per_s", "force_closure_grasps_per_s",
                "force_closure_batch_grasps_per_s",
                "force_closure_batch_positive_part_grasps_per_s"):
        assert out[key] > 0


def test_bad_arguments_raise_with_the_value() -> None:
    s = random_systems(2, 3)
    with pytest.raises(ArgumentError, match="'l2'"):
        epsilon_batch(s, norm="l2")  # type: ignore[arg-type]
    with pytest.raises(ArgumentError, match="'gpu'"):
        epsilon_batch(s, backend="gpu")  # type: ignore[arg-type]
    with pytest.raises(ArgumentError, match="'yes'"):
        epsilon_batch(s, positive_part="yes")  # type: ignore[arg-type]
    with pytest.raises(ArgumentError, match="outer must be True or False; got 1"):
        epsilon_batch(s, outer=1)  # type: ignore[arg-type]
    with pytest.raises(FrictionModelError, match="n_edges"):
        epsilon_batch(s, n_edges=2)
    with pytest.raises(ArgumentError, match="friction= or length="):
        epsilon_batch(s, length=1.0)
    with pytest.raises(ArgumentError, match="positive_part must be True or False; got 2"):
        force_closure_batch(s, positive_part=2)  # type: ignore[arg-type]
    with pytest.raises(ArgumentError, match="tol"):
        force_closure_batch(s, tol=-1.0)
    with pytest.raises(ArgumentError, match="linf must be True or False; got 'no'"):
        stability_batch(s, linf="no")  # type: ignore[arg-type]
    with pytest.raises(ArgumentError, match="repeats"):
        benchmark(3, n_grasps=4, n_reference=2, repeats=0)
    with pytest.raises(ShapeError, match=r"\(2, 3, 4\)"):
        epsilon_batch(ContactSystem(np.zeros((2, 3, 4)), s.friction, np.ones(())))
    with pytest.raises(ArgumentError, match="expected GraspKinematics or ContactSystem; got int"):
        epsilon_batch(3)  # type: ignore[arg-type]


SYMMETRIC = {
    "tetrahedron": np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) / np.sqrt(3),
    "octahedron": np.concatenate([np.eye(3), -np.eye(3)]),
    "cube": np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) / np.sqrt(3),
}


@pytest.mark.parametrize("name", sorted(SYMMETRIC))
@pytest.mark.parametrize("kind", ["point_with_friction", "soft_finger"])
def test_symmetric_grasps_full_of_coplanar_wrenches(name: str, kind: str) -> None:
    """Regular arrangements with radial normals: many equally near facets and coplanar points
    (where the kernel may decline and the reference decides)."""
    P = SYMMETRIC[name]
    for mu in (0.5, 2.0):
        s = ContactSystem.from_points(P, -P, ContactFrictionModel(kind, mu, 0.2))
        assert_same_as_reference(s)
        assert_closure_as_reference(s)
