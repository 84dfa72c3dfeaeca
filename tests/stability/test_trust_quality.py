"""Issue 13 item 2: hull-based quality never turns a Qhull failure into a value; ε_L∞ ≥ ε_L1 on
random grasps; ε, wrench volume and margin are monotone non-decreasing in μ (up to μ = 1e300)."""

from __future__ import annotations

import importlib
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.spatial import QhullError

from dexkin.app import build_scenario
from dexkin.io import scenario_from_dict
from dexkin.stability import (
    MU_SATURATION,
    ContactFrictionModel,
    ContactSystem,
    HullError,
    ferrari_canny,
    force_closure,
    quality,
)

# The module, not the function dexkin.stability.quality that shadows it as a package attribute.
quality_module = importlib.import_module("dexkin.stability.quality")
PAPER = Path(__file__).resolve().parents[2] / "examples" / "paper_section3.yaml"
KINDS = ("point_with_friction", "soft_finger", "frictionless", "fixed")


def support_l1(W: np.ndarray, U: np.ndarray) -> np.ndarray:
    """h(u) = max_j u·w_j of W₁ = conv{w_j}: no Qhull."""
    return np.max(U @ W.T, axis=-1)


def support_linf(edges: list[np.ndarray], U: np.ndarray) -> np.ndarray:
    """h(u) = Σ_i max(0, max_j u·w_ij) of W_∞ = ⊕_i conv({0} ∪ E_i): no Qhull."""
    return sum(np.maximum(0.0, np.max(U @ E.T, axis=-1)) for E in edges)


def spread_system(rng: np.random.Generator, kinds: list[str], mu: tuple[float, float] = (0.3, 1.0),
                  spread: float = 0.3) -> ContactSystem:
    """Contacts on a unit sphere near a circle, roughly evenly spaced, normals roughly inward."""
    m = len(kinds)
    ang = 2 * np.pi * np.arange(m) / m + spread * rng.normal(size=m)
    P = np.stack([np.cos(ang), np.sin(ang), 0.4 * rng.normal(size=m)], axis=-1)
    P /= np.linalg.norm(P, axis=-1, keepdims=True)
    N = -P + spread * rng.normal(size=(m, 3))
    models = [ContactFrictionModel(k, float(rng.uniform(*mu)),
                                   float(rng.uniform(0.0, 0.3)) if k == "soft_finger" else 0.0)
              for k in kinds]
    return ContactSystem.from_points(P, N, models)


def test_linf_epsilon_of_force_closure_grasps_starting_with_two_hard_fingers() -> None:
    """Three hard fingers, 8 edges: the first two contacts' Minkowski sum is flat (5-D), and the
    full one makes Qhull report a topology error.  ε_∞ was 0 for these force-closure grasps; it
    must be the minimum of W_∞'s support function (checked without Qhull)."""
    rng = np.random.default_rng(1)
    system = spread_system(rng, ["point_with_friction"] * 3, mu=(0.8, 0.8), spread=0.3)
    assert bool(force_closure(system).force_closure)
    h1 = ferrari_canny(system, n_edges=8)
    hinf = ferrari_canny(system, norm="linf", n_edges=8)
    assert float(h1.epsilon) > 0.1
    assert float(hinf.epsilon) >= float(h1.epsilon)
    edges = system.edge_wrenches(8)
    u = hinf.weakest_direction
    assert np.linalg.norm(u) == pytest.approx(1.0)
    # ε is the support value in the weakest direction (an upper bound of the exact ε) and the
    # exact ε is at least ε − epsilon_error (the bracket of a joggled hull; 0 for an exact one).
    assert float(support_linf(edges, u[None])[0]) == pytest.approx(float(hinf.epsilon),
                                                                   abs=1e-12)
    U = rng.normal(size=(20000, 6))
    U /= np.linalg.norm(U, axis=-1, keepdims=True)
    assert np.min(support_linf(edges, U)) >= float(hinf.epsilon) - float(hinf.epsilon_error)
    assert 0 <= float(hinf.epsilon_error) < 1e-8


def test_a_qhull_failure_is_an_error_not_a_quality(monkeypatch: pytest.MonkeyPatch) -> None:
    """When Qhull fails on a full-dimensional set (even after joggling), ε is not reported as 0:
    ferrari_canny and quality raise HullError (a DexkinError)."""
    system = spread_system(np.random.default_rng(3), ["soft_finger"] * 3)
    assert float(ferrari_canny(system, n_edges=4).epsilon) > 0

    def broken(*args: object, **kwargs: object) -> None:
        raise QhullError("QH6271 qhull topology error (simulated)")

    monkeypatch.setattr(quality_module, "ConvexHull", broken)
    with pytest.raises(HullError,
                       match=r"Qhull failed on the 24 wrenches .*joggles.*\(simulated\)"):
        ferrari_canny(system, n_edges=4)
    with pytest.raises(HullError, match=r"Qhull failed"):
        quality(system, ("wrench_volume",), n_edges=4)


def test_a_flat_hull_is_found_by_its_rank_without_qhull(monkeypatch: pytest.MonkeyPatch) -> None:
    """Two hard fingers: rank G_s = 5, so W is flat: ε = volume = 0 from the SVD rank alone."""
    P = np.array([[1.0, 0, 0], [-1.0, 0, 0]])
    system = ContactSystem.from_points(P, -P, ContactFrictionModel("point_with_friction", 0.5))

    def broken(*args: object, **kwargs: object) -> None:
        raise AssertionError("Qhull must not be needed for a flat set")

    monkeypatch.setattr(quality_module, "ConvexHull", broken)
    for norm in ("l1", "linf"):
        h = ferrari_canny(system, norm=norm, n_edges=5)
        assert float(h.epsilon) == 0.0 and float(h.volume) == 0.0
        assert np.all(np.isnan(h.weakest_direction))


def batch_system(rng: np.random.Generator, kinds: list[str], batch: int) -> ContactSystem:
    """``batch`` random grasps (one ContactSystem) with the contacts of :func:`spread_system`."""
    m = len(kinds)
    ang = 2 * np.pi * np.arange(m) / m + 0.3 * rng.normal(size=(batch, m))
    P = np.stack([np.cos(ang), np.sin(ang), 0.4 * rng.normal(size=(batch, m))], axis=-1)
    P /= np.linalg.norm(P, axis=-1, keepdims=True)
    N = -P + 0.3 * rng.normal(size=(batch, m, 3))
    models = [ContactFrictionModel(k, float(rng.uniform(0.3, 1.0)),
                                   float(rng.uniform(0.0, 0.3)) if k == "soft_finger" else 0.0)
              for k in kinds]
    return ContactSystem.from_points(P, N, models)


HARD = "point_with_friction"
#: (contact kinds, number of random grasps): 1,000 grasps, 720 of them starting with two hard
#: fingers; sized so that the whole test takes a few seconds of CPU (the L∞ hull of three hard
#: fingers with 3 edges has 64 points and takes ~12 ms, that of two hard fingers and a soft one
#: ~50 ms).
FAMILIES = (([HARD, HARD], 400), ([HARD, "soft_finger"], 250), ([HARD, "fixed"], 30),
            ([HARD, HARD, "frictionless"], 250), ([HARD, HARD, HARD], 60),
            ([HARD, HARD, "soft_finger"], 10))


def test_linf_is_at_least_l1_on_a_thousand_random_grasps(monkeypatch: pytest.MonkeyPatch) -> None:
    """W₁ ⊆ W_∞, so ε_∞ ≥ ε₁ (docs/stability.md §4), on 1,000 seeded random grasps, 720 of
    them starting with two hard fingers (3 edges per cone so that the hulls are small; the L∞
    partial sums are pruned at every step, so the flat partial sum of the first two contacts,
    which spans 5 dimensions, is pruned too).  Each ε is also the support function of its own
    point set in its weakest direction (no Qhull), and ε_∞ ≥ 0."""
    monkeypatch.setattr(quality_module, "_PRUNE_ABOVE", 4)
    rng = np.random.default_rng(13)
    n_grasps = n_pos = 0
    for kinds, batch in FAMILIES:
        system = batch_system(rng, kinds, batch)
        edges = system.edge_wrenches(3)
        h1 = ferrari_canny(system, n_edges=3)
        hi = ferrari_canny(system, norm="linf", n_edges=3)
        assert np.all(hi.epsilon >= h1.epsilon - 1e-12), kinds
        assert np.all(hi.epsilon >= -1e-12), kinds
        assert np.all(h1.epsilon_error == 0) and np.all(hi.epsilon_error < 1e-8)
        for b in range(batch):
            if not np.isnan(h1.weakest_direction[b, 0]):
                W = np.concatenate([E[b] for E in edges])
                assert float(support_l1(W, h1.weakest_direction[b][None])[0]) == pytest.approx(
                    float(h1.epsilon[b]), abs=1e-12)
            if not np.isnan(hi.weakest_direction[b, 0]):
                assert float(support_linf([E[b] for E in edges],
                                          hi.weakest_direction[b][None])[0]) == pytest.approx(
                    float(hi.epsilon[b]), abs=1e-12)
        n_grasps += batch
        n_pos += int(np.sum(h1.epsilon > 1e-6))
    assert n_grasps >= 1000
    assert n_pos > 50  # the sample holds force-closure grasps, not only flat ones


def section3_with_mu0(mu: float) -> ContactSystem:
    """The Section 3 grasp (examples/paper_section3.yaml) with the second contact moved to
    v_o = 2.2 (its chord angle 26.9° is inside its cone, atan μ = 30°) and contact 0's μ
    replaced: force closure exactly when atan μ₀ > 26.9°."""
    data = yaml.safe_load(PAPER.read_text())
    data["contacts"][1]["eta"]["alpha_o"] = [0.0, 2.2]
    kin = build_scenario(scenario_from_dict(data)).kinematics()
    base = ContactSystem.from_kinematics(kin)
    f = list(base.friction)
    f[0] = ContactFrictionModel(f[0].kind, mu, f[0].torsional)
    return ContactSystem(base.frames, tuple(f), base.length)


def test_quality_is_monotone_in_mu_up_to_1e300() -> None:
    """Raising one contact's μ only enlarges its cone, so ε₁, the wrench volume and the margin
    (linearized and exact) cannot decrease, and force closure cannot be lost.  Above
    MU_SATURATION every measure takes its value at MU_SATURATION (docs/stability.md §2)."""
    mus = np.concatenate([[0.5, 0.6, 0.8], np.logspace(0, 300, 31)])
    rows = []
    for mu in mus:
        s = section3_with_mu0(float(mu))
        q = quality(s, ("epsilon_l1", "wrench_volume", "margin"))
        rows.append((float(q["epsilon_l1"]), float(q["wrench_volume"]), float(q["margin"]),
                     float(force_closure(s, cone="exact").margin),
                     bool(force_closure(s).force_closure)))
    R = np.array(rows)
    assert np.all(np.isfinite(R))
    # ε is exact to round-off of the largest point (|w| ≈ MU_SATURATION): 1e-16 · 1e6 · 10.
    assert np.all(np.diff(R[:, 0]) >= -1e-9), R[:, 0]
    assert np.all(np.diff(R[:, 1]) >= -1e-9 * R[1:, 1]), R[:, 1]
    assert np.all(np.diff(R[:, 2]) >= -1e-12), R[:, 2]
    assert np.all(np.diff(R[:, 3]) >= -1e-12), R[:, 3]
    assert not R[0, 4] and np.all(R[1:, 4])  # atan 0.5 = 26.6° < 26.9°: outside; μ ≥ 0.6 inside
    assert R[-1, 1] > 1e9  # the volume grows like μ² up to the saturation, it is not 0
    sat = section3_with_mu0(MU_SATURATION)
    assert float(quality(sat, ("wrench_volume",))["wrench_volume"]) == R[-1, 1]


def test_dexkin_analyze_reports_a_hull_failure_as_a_note(monkeypatch: pytest.MonkeyPatch) -> None:
    """A HullError reaches `dexkin analyze` as null stability values and a note naming it, not
    as ε = 0 (nor as a traceback)."""
    from typer.testing import CliRunner

    from dexkin.cli import app

    def broken(*args: object, **kwargs: object) -> None:
        raise QhullError("QH6271 qhull topology error (simulated)")

    monkeypatch.setattr(quality_module, "ConvexHull", broken)
    r = CliRunner().invoke(app, ["analyze", str(PAPER), "--json"])
    assert r.exit_code == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["quality"] is None and d["force_closure_margin"] is None
    assert any("Qhull failed" in n and "simulated" in n for n in d["notes"]), d["notes"]
