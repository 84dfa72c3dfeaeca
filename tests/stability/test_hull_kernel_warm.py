"""Warm starts of the expanding-polytope kernel (robust quality) against Qhull and a cold start."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from dexkin._numerics import FORCE_CLOSURE_TOL
from dexkin.stability import Uncertainty, ferrari_canny, robust_quality
from dexkin.stability.batched import (
    EPA_RTOL,
    _near_flat,
    _run_kernel,
    _stacked,
    _warm_rows,
    epsilon_batch,
    random_systems,
)
from dexkin.stability.robust import sample_contacts

from .test_robust import ALL, tetrahedron

pytest.importorskip("numba")

SMALL = Uncertainty(position=0.001, normal=0.02)
#: ALL with the normals turned 4x more: the nominal's polytope is far from every sample's
LARGE = dataclasses.replace(ALL, normal=0.3)


def _kernel(W, starts, seq):  # type: ignore[no-untyped-def]
    """epa_batch on ``W (B, n, 6)`` (L1) from ``seq`` (empty: cold): (eps, direction, status)."""
    from dexkin.stability._hull_kernel import epa_batch

    b = W.shape[0]
    eps, d, st = np.zeros(b), np.zeros((b, 6)), np.zeros(b, dtype=np.int64)
    epa_batch(W, starts, False, EPA_RTOL, np.zeros((b, 6)), False, eps, d, st,
              np.zeros(b, dtype=np.int64), np.zeros(b), np.ascontiguousarray(seq, dtype=np.int64),
              -np.inf, np.zeros(b, dtype=np.int64))
    return eps, d, st


def _on_facet(W, d, e):  # type: ignore[no-untyped-def]
    """The rows of ``W (n, 6)`` on the plane ``d · w = e``."""
    return frozenset(np.flatnonzero(np.abs(W @ d - e) < 1e-9).tolist())


@pytest.mark.parametrize(("which", "unc"), [
    ("random_closed", SMALL), ("random_closed", ALL), ("random_closed", LARGE),
    ("tetrahedron", ALL), ("random_open", SMALL)])
def test_warm_start_equals_qhull_on_perturbed_grasps(which: str, unc: Uncertainty) -> None:
    nominal = {"tetrahedron": tetrahedron(),
               "random_closed": random_systems(3, 4, seed=2, spread=0.1).item((0,)),
               "random_open": random_systems(3, 4, seed=1, spread=0.1).item((0,))}[which]
    n = 60
    s = sample_contacts(nominal, unc, n, 4)
    W, starts = _stacked(s.batched_system(unc.friction > 0).edge_wrenches(8), n)
    seq = _warm_rows(nominal, 8, False, starts)
    assert seq is not None and seq.size >= 7
    W0 = _stacked(nominal.edge_wrenches(8), 1)[0][0]
    e_w, d_w, st_w = _kernel(W, starts, seq)
    e_c, _, st_c = _kernel(W, starts, [])
    assert np.all(st_w == 0)
    np.testing.assert_array_equal(st_c, 0)
    closed = e_w > FORCE_CLOSURE_TOL
    # (where b ≤ 0 only its sign is certified: those samples take the whole hull)
    np.testing.assert_array_equal(e_c > FORCE_CLOSURE_TOL, closed)
    np.testing.assert_allclose(e_w[closed], e_c[closed], rtol=0, atol=1e-12)
    ref = np.array([float(ferrari_canny(s.system(i)).epsilon) for i in range(n)])
    np.testing.assert_allclose(e_w[closed], ref[closed], rtol=0, atol=1e-9)
    assert np.all(ref[~closed] <= 1e-9)  # certified not interior: the reference agrees
    assert np.any(closed) == (which != "random_open")
    # the nominal's nearest facet is not every sample's, and under the larger perturbations
    # the nominal's polytope is not a hull of the sample's rows (its facets, as sets of rows,
    # are not those of the hull of the same rows: Qhull)
    if which != "random_open":
        r0 = epsilon_batch(nominal)
        nom = _on_facet(W0, r0.weakest_direction, float(r0.epsilon))
        same = [_on_facet(W[i], d_w[i], e_w[i]) == nom for i in np.flatnonzero(closed)]
        assert not all(same)
    if which == "random_closed" and unc is not SMALL:
        facets0 = {frozenset(f) for f in ConvexHull(W0[seq]).simplices}
        changed = [{frozenset(f) for f in ConvexHull(W[i][seq]).simplices} != facets0
                   for i in range(n)]
        assert sum(changed) >= 5


def test_bad_warm_starts_fall_back_to_a_cold_start() -> None:
    nominal = random_systems(3, 4, seed=2, spread=0.1).item((0,))
    s = sample_contacts(nominal, ALL, 30, 1)
    W, starts = _stacked(s.batched_system(True).edge_wrenches(8), 30)
    cold = _kernel(W, starts, [])
    rows = W.shape[1]
    # not rows of W, or a first simplex too thin: exactly the cold start
    for seq in ([0, 1, 2, 3, 4, 5, rows], [-1, 1, 2, 3, 4, 5, 6, 7], [3] * 9,
                [0, 1, 2, 3, 4, 5, 6][:6]):
        got = _kernel(W, starts, seq)
        for a, b in zip(got, cold, strict=True):
            np.testing.assert_array_equal(a, b)
    # any rows at all: the same ε
    rng = np.random.default_rng(0)
    for seq in (rng.permutation(rows), rng.integers(0, rows, 40), np.arange(rows)[::-1]):
        e, _, st = _kernel(W, starts, seq)
        np.testing.assert_array_equal(st, 0)
        np.testing.assert_allclose(e, cold[0], rtol=0, atol=1e-12)


def test_robust_quality_starts_warm_when_it_pays(monkeypatch: pytest.MonkeyPatch) -> None:
    from dexkin.stability import _hull_kernel as hk

    calls: list[tuple[int, int]] = []
    real = hk.epa_batch

    def spy(W, *args):  # type: ignore[no-untyped-def]
        calls.append((W.shape[0], args[10].size))  # (seq)
        return real(W, *args)

    monkeypatch.setattr(hk, "epa_batch", spy)
    nominal = random_systems(3, 4, seed=2, spread=0.1).item((0,))
    for unc in (SMALL, LARGE, Uncertainty()):
        calls.clear()
        r = robust_quality(nominal, None, unc, n_samples=400, seed=3)
        s = sample_contacts(nominal, unc, 400, 3)
        if unc.is_zero:  # every sample the nominal: a cold start (bit for bit epsilon_batch)
            assert calls == [(400, 0)]
        else:  # the pilot (32 samples, warm then cold), then the rest the way that added
            # fewer points: warm under the small uncertainty
            assert [c[0] for c in calls] == [32, 32, 368] and calls[0][1] > 0 == calls[1][1]
            assert (calls[2][1] > 0) == (unc is SMALL)
        calls.clear()
        cold = epsilon_batch(s.batched_system(unc.friction > 0)).epsilon
        assert all(c[1] == 0 for c in calls)
        if unc.is_zero:
            np.testing.assert_array_equal(r.epsilon, cold)
        np.testing.assert_allclose(r.epsilon, cold, rtol=0, atol=1e-12)
        for i in range(0, 400, 40):
            assert r.epsilon[i] == pytest.approx(float(ferrari_canny(s.system(i)).epsilon),
                                                 abs=1e-9)


@pytest.mark.parametrize("linf", [False, True])
def test_near_flat_test_is_skipped_only_where_it_cannot_fire(linf: bool) -> None:
    """The kernel's grasps are those the near-flat test lets through (_run_kernel's bound)."""
    rng = np.random.default_rng(9)
    B = 300
    W = rng.normal(size=(B, 32, 6))
    W[:, :, 5] *= 10.0 ** rng.uniform(-9, -3, B)[:, None]  # σ₆/σ₁ around NEAR_FLAT_RTOL
    W[:100] += rng.normal(size=(100, 1, 6))  # some with the origin outside
    starts = np.arange(0, 33, 8, dtype=np.int64)
    flat = _near_flat(W, linf)
    assert 50 < np.sum(flat) < B - 50
    np.testing.assert_array_equal(_run_kernel(W, starts, linf, None).todo,
                                  np.flatnonzero(~flat))


def test_whole_hull_grown_on_from_the_expanding_polytope() -> None:
    """Samples that are not force closure: the whole hull grown from Q in the same kernel call
    equals the whole-hull kernel from a first simplex and Qhull (ε < 0: the largest facet
    violation)."""
    from dexkin.stability.batched import _run_full_hull

    nominal = random_systems(1, 4, seed=11, spread=0.1).item((0,))
    s = sample_contacts(nominal, ALL, 300, 0)
    W, starts = _stacked(s.batched_system(True).edge_wrenches(8), 300)
    k = _run_kernel(W, starts, False, None, whole_below=FORCE_CLOSURE_TOL)
    grown = k.whole >= 0
    assert np.sum(grown) >= 5 and np.all(k.whole[grown] == 0)
    assert np.all(k.eps[~grown] > FORCE_CLOSURE_TOL)  # the others are force closure
    rows = k.todo[grown]
    e, _, ok = _run_full_hull(W[rows])
    assert np.all(ok)
    np.testing.assert_allclose(k.eps[grown], e, rtol=0, atol=1e-12)
    ref = np.array([float(ferrari_canny(s.system(int(i))).epsilon) for i in rows])
    np.testing.assert_allclose(k.eps[grown], ref, rtol=0, atol=1e-9)
    assert np.any(ref < -1e-3)
    # each direction is the normal of a facet with that offset: its support value is ε
    h = np.max(np.einsum("bij,bj->bi", W[rows], k.direction[grown]), axis=-1)
    np.testing.assert_allclose(h, k.eps[grown], rtol=0, atol=1e-9)
