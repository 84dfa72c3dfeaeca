"""Quality measures: ε against independent hull computations, convergence, units, SVD measures."""

from __future__ import annotations

from itertools import combinations, pairwise

import numpy as np
import pytest
from scipy.optimize import minimize

from dexkin.exceptions import DexkinError
from dexkin.grasp import Friction
from dexkin.stability import (
    DEFAULT_MEASURES,
    MEASURES,
    ContactFrictionModel,
    ContactSystem,
    ferrari_canny,
    force_closure,
    grasp_map_measures,
    quality,
)

from .test_closure import on_sphere, point_grasp


def three_finger_system(n_lat=(0.1, -0.2, 0.25), kind="point_with_friction", mu=0.5,
                        gamma=0.0, scale=1.0) -> ContactSystem:
    """Three contacts near a sphere's equator, roughly 120° apart (force closure)."""
    P = np.array([[np.cos(b) * np.cos(a), np.cos(b) * np.sin(a), np.sin(b)]
                  for a, b in zip((0.0, 2.1, 4.3), n_lat, strict=True)])
    N = -P + 0.1 * np.array([[0, 0.3, 0.1], [0.2, 0, -0.1], [0, -0.2, 0.2]])
    return ContactSystem.from_points(scale * P, N, ContactFrictionModel(kind, mu, gamma * scale))


def brute_force_epsilon(points: np.ndarray) -> float:
    """ε by enumerating every hyperplane through 6 of the points and keeping the supporting
    ones (all points on one side): no Qhull, no facet structure — an independent convex hull."""
    n, dim = points.shape
    combos = np.array(list(combinations(range(n), dim)))
    M = np.concatenate([points[combos], -np.ones(combos.shape + (1,))], axis=-1)  # a·x − b = 0
    _, s, Vt = np.linalg.svd(M)
    v = Vt[:, -1, :]
    ok = s[:, dim - 1] > 1e-9  # the 6 points are affinely independent
    a, b = v[ok, :dim], v[ok, dim]
    nrm = np.linalg.norm(a, axis=-1)
    a, b = a / nrm[:, None], b / nrm
    side = points @ a.T - b  # (n, k)
    up = np.all(side <= 1e-9, axis=0)
    down = np.all(side >= -1e-9, axis=0)
    offsets = np.concatenate([b[up], -b[down]])  # distance of the origin to the plane (inside +)
    return float(np.min(offsets))


def support_l1(W: np.ndarray, u: np.ndarray) -> np.ndarray:
    return np.max(u @ W.T, axis=-1)


def support_linf(edges: list[np.ndarray], u: np.ndarray) -> np.ndarray:
    return sum(np.maximum(0.0, np.max(u @ E.T, axis=-1)) for E in edges)


def test_epsilon_l1_against_a_brute_force_hull() -> None:
    system = three_finger_system()
    hull = ferrari_canny(system, n_edges=6)
    W = np.concatenate(system.edge_wrenches(6))
    assert W.shape == (18, 6) and hull.n_points == 18
    assert hull.epsilon > 0.01
    assert float(hull.epsilon) == pytest.approx(brute_force_epsilon(W), abs=1e-10)


@pytest.mark.parametrize("norm", ["l1", "linf"])
def test_epsilon_is_the_minimum_of_the_support_function(norm: str) -> None:
    """ε = min over unit u of the hull's support function h(u) (the origin inside): check h at
    the reported weakest direction, at many random directions, and at local minima found by an
    optimiser from random starts."""
    system = three_finger_system()
    hull = ferrari_canny(system, norm=norm, n_edges=5)
    edges = system.edge_wrenches(5)
    W = np.concatenate(edges)

    def h(u: np.ndarray) -> np.ndarray:
        return support_l1(W, u) if norm == "l1" else support_linf(edges, u)

    eps = float(hull.epsilon)
    u_star = hull.weakest_direction
    assert np.linalg.norm(u_star) == pytest.approx(1.0)
    assert float(h(u_star)) == pytest.approx(eps, abs=1e-10)
    rng = np.random.default_rng(7)
    U = rng.normal(size=(20000, 6))
    U /= np.linalg.norm(U, axis=-1, keepdims=True)
    assert np.min(h(U)) >= eps - 1e-12
    for u0 in U[:15]:
        res = minimize(lambda x: float(h(x / np.linalg.norm(x))), u0, method="Nelder-Mead",
                       options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 4000})
        assert res.fun >= eps - 1e-9


def test_linf_contains_l1() -> None:
    system = three_finger_system()
    e1 = ferrari_canny(system, norm="l1", n_edges=6).epsilon
    einf = ferrari_canny(system, norm="linf", n_edges=6).epsilon
    assert einf >= e1 > 0


def test_epsilon_converges_as_cone_edges_increase() -> None:
    """Inscribed pyramids nest as n doubles, so ε grows; circumscribed ones bound it from above;
    the gap closes like 1/n²."""
    system = three_finger_system(kind="soft_finger", gamma=0.05)
    ns = (4, 8, 16, 32)
    inner = [float(ferrari_canny(system, n_edges=n).epsilon) for n in ns]
    outer = [float(ferrari_canny(system, n_edges=n, outer=True).epsilon) for n in ns]
    assert all(b >= a - 1e-12 for a, b in pairwise(inner))
    assert all(i <= o + 1e-12 for i, o in zip(inner, outer, strict=True))
    gaps = [o - i for i, o in zip(inner, outer, strict=True)]
    assert gaps[-1] < 1e-2 * inner[-1]
    assert gaps[-1] < gaps[0] / 30
    assert abs(inner[-1] - inner[-2]) < abs(inner[1] - inner[0]) / 3  # O(1/n²)


def test_not_force_closure_gives_epsilon_at_most_zero() -> None:
    P, N = on_sphere([0.0, np.pi])  # two hard fingers: flat hull (rank 5)
    kin = point_grasp(P, N, "point_with_friction", Friction(1.0))
    q = quality(kin, MEASURES)
    assert q["epsilon_l1"] == 0.0 and q["wrench_volume"] == 0.0 and q["epsilon_linf"] == 0.0
    assert q["sigma_min"] < 1e-12 and q["ellipsoid_volume"] < 1e-12
    # The squeeze is inside the cones, but the rank fails: not force closure, so the margin is 0
    # (issue 13 item 4: it used to be the positive depth of the squeeze).
    assert q["margin"] == 0.0 and force_closure(kin).internal_force_depth > 0
    # Three contacts bunched on one side: the origin is outside the hull: ε < 0, but ε_∞ = 0.
    P3, N3 = on_sphere([0.0, 0.4, 0.8], lat=0.2)
    P3[1, 2] = -0.3
    kin3 = point_grasp(P3, N3, "soft_finger", Friction(0.3, 0.02))
    q3 = quality(kin3, ("epsilon_l1", "epsilon_linf", "margin"), n_edges=4)
    assert q3["epsilon_l1"] < 0 and q3["epsilon_linf"] == pytest.approx(0.0, abs=1e-12)
    assert q3["margin"] < 0 and not force_closure(kin3).force_closure


def test_units_leave_every_measure_unchanged() -> None:
    """Scaling the scene (points, γ) and L together; L∞ on hard fingers, whose hull is small."""
    measures = [m for m in MEASURES if m not in ("epsilon_linf", "hand_manipulability")]
    for kind, names, n in (("soft_finger", measures, 8), ("point_with_friction",
                                                          ("epsilon_linf",), 4)):
        base = quality(three_finger_system(kind=kind, gamma=0.04), names, n_edges=n)
        for scale in (1e-3, 7.5):
            scaled = quality(three_finger_system(kind=kind, gamma=0.04, scale=scale), names,
                             n_edges=n)
            for name, val in base.items():
                assert float(scaled[name]) == pytest.approx(float(val), rel=1e-8,
                                                            abs=1e-12), name
    # Without the characteristic length (L = 1 in the scene's units) ε depends on the units.
    s = three_finger_system(scale=1e-3)
    raw = ContactSystem(s.frames, s.friction, np.asarray(1.0))
    assert abs(float(ferrari_canny(raw).epsilon) - float(ferrari_canny(s).epsilon)) > 1e-2


def test_singular_value_measures() -> None:
    system = three_finger_system(kind="soft_finger", gamma=0.05)
    m = grasp_map_measures(system)
    s = np.linalg.svd(system.scaled_grasp_map(), compute_uv=False)
    assert m["sigma_min"] == pytest.approx(s[5])
    assert m["isotropy"] == pytest.approx(s[5] / s[0])
    assert m["ellipsoid_volume"] == pytest.approx(
        np.sqrt(np.linalg.det(system.scaled_grasp_map() @ system.scaled_grasp_map().T)))
    assert m["sigma_min"] > 0


def test_hand_manipulability_against_least_squares() -> None:
    """H maps joint rates to the object twist (v, L ω) solving G_sᵀ V_s = D_c⁻¹ J_h θ̇ in the
    least-squares sense; compare its singular-value product with one built column by column
    from np.linalg.lstsq."""
    P, N = on_sphere([0.2, 2.0, 4.3], radius=2.0, lat=0.1)
    kin = point_grasp(P, N, "soft_finger", Friction(0.5, 0.05))
    q = quality(kin, ("hand_manipulability",))["hand_manipulability"]
    L = 2.0
    row = np.array([1, 1, 1, 1 / L, 1 / L, 1 / L])
    col = np.tile([1, 1, 1, L], 3)
    Gs = row[:, None] * kin.G * col[None, :]
    Jhs = col[:, None] * kin.J_h
    H = np.column_stack([np.linalg.lstsq(Gs.T, Jhs[:, j], rcond=None)[0]
                         for j in range(kin.J_h.shape[1])])
    assert float(q) == pytest.approx(np.sqrt(np.linalg.det(H @ H.T)), rel=1e-9)
    P2, N2 = on_sphere([0.0, np.pi])
    two = point_grasp(P2, N2, "point_with_friction", Friction(0.5))
    assert quality(two, ("hand_manipulability",))["hand_manipulability"] == 0.0


def test_quality_api_and_batches() -> None:
    s1 = three_finger_system()
    s2 = three_finger_system(n_lat=(0.3, 0.0, -0.1))
    batch = ContactSystem.from_frames(np.stack([s1.frames, s2.frames]), s1.friction)
    q = quality(batch)
    assert list(q) == list(DEFAULT_MEASURES)
    for name, val in q.items():
        assert val.shape == (2,)
        for i, s in enumerate((s1, s2)):
            assert val[i] == pytest.approx(float(quality(s, (name,))[name]), abs=1e-12)
    assert ferrari_canny(batch).weakest_direction.shape == (2, 6)
    with pytest.raises(DexkinError, match=r"unknown quality measure\(s\) \['grip'\]; expected "
                       r"some of \['epsilon_l1'"):
        quality(s1, ("grip",))
    with pytest.raises(DexkinError, match=r"hand_manipulability needs the hand Jacobian"):
        quality(s1, ("hand_manipulability",))
    with pytest.raises(DexkinError, match=r"norm must be 'l1' or 'linf'; got 'l2'"):
        ferrari_canny(s1, norm="l2")
