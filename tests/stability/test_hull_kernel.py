"""The expanding-polytope kernel on hulls beyond its first capacity (stability._hull_kernel)."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.stability import ferrari_canny
from dexkin.stability.batched import _stacked, epsilon_batch
from dexkin.stability.robust import sample_contacts

from .test_robust import ALL, tetrahedron

pytest.importorskip("numba")


def _samples(n: int):  # type: ignore[no-untyped-def]
    """Perturbed symmetric tetrahedron grasps and which of them overflow _MAX_FACETS (L∞)."""
    from dexkin.stability import _hull_kernel as hk

    s = sample_contacts(tetrahedron(), ALL, n, 0)  # (seed 0: 3 of 20 overflow)
    system = s.batched_system(True)
    W, starts = _stacked(system.edge_wrenches(8), n)
    arrays = hk._work_arrays(hk._MAX_FACETS)
    none = np.zeros(0, dtype=np.int64)
    over = np.array([hk._epa_one(W[i], starts, True, 1e-12, np.zeros(6), np.zeros(6), False,
                                 *arrays, none)[1] == hk.CAPACITY for i in range(n)])
    return s, system, over


def test_linf_hulls_beyond_the_first_capacity_are_expanded_again() -> None:
    s, system, over = _samples(20)
    assert np.any(over)  # the second attempt is exercised
    r = epsilon_batch(system, norm="linf")
    assert not np.any(r.by_reference)
    # the L1 hull conv(E) lies in the L∞ hull Σ conv({0} ∪ E_i), which lies in m conv(E) when
    # 0 ∈ conv(E): ε₁ ≤ ε_∞ ≤ m ε₁ (ε₁ from the Qhull reference)
    e1 = np.array([float(ferrari_canny(s.system(i)).epsilon) for i in range(20)])
    closed = e1 > 1e-9
    assert np.sum(closed) > 15
    assert np.all(e1[closed] <= r.epsilon[closed] + 1e-12)
    assert np.all(r.epsilon[closed] <= 4 * e1[closed] + 1e-12)


@pytest.mark.slow
def test_linf_hull_beyond_the_first_capacity_equals_qhull() -> None:
    s, system, over = _samples(20)
    i = int(np.flatnonzero(over)[0])
    r = epsilon_batch(system, norm="linf")
    ref = float(ferrari_canny(s.system(i), norm="linf").epsilon)  # Qhull on 9⁴ points, ~15 s
    assert r.epsilon[i] == pytest.approx(ref, abs=1e-9)


def test_near_flat_test_agrees_with_the_svd() -> None:
    from dexkin.stability.batched import NEAR_FLAT_RTOL, _near_flat

    rng = np.random.default_rng(5)
    B = 400
    W = rng.normal(size=(B, 32, 6))
    # the last direction squeezed to σ₆/σ₁ between 1e-9 and 1e-3 (around the 1e-6 threshold)
    W[:, :, 5] *= 10.0 ** rng.uniform(-9, -3, B)[:, None]
    for linf in (False, True):
        X = np.concatenate([np.zeros((B, 1, 6)), W], axis=1) if linf else W
        sv = np.linalg.svd(X - X.mean(axis=1, keepdims=True), compute_uv=False)
        ratio = sv[:, -1] / sv[:, 0]
        flat = _near_flat(W, linf)
        clear = np.abs(np.log(ratio / NEAR_FLAT_RTOL)) > 0.01  # not within 1 % of the threshold
        assert 50 < np.sum(flat & clear) and 50 < np.sum(~flat & clear)
        np.testing.assert_array_equal(flat[clear], ~(ratio[clear] > NEAR_FLAT_RTOL))
    assert np.all(_near_flat(W[:, :6], False))  # fewer points than 7: always flat
