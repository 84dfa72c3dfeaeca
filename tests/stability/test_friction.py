"""Friction models: kinds from contact models, cone edges, exact cones and distances."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.contact.models import ContactModel
from dexkin.exceptions import FrictionModelError
from dexkin.grasp import Friction, GraspContact, SurfaceContact
from dexkin.stability import (
    ContactFrictionModel,
    cone_distance,
    cone_edges,
    friction_models,
    in_exact_cone,
)
from dexkin.surfaces import Sphere


def contact(model: str, friction: Friction | None = None) -> GraspContact:
    return SurfaceContact("f", model, surface=Sphere(0.1), friction=friction)


@pytest.mark.parametrize(("model", "kind", "dim"), [
    ("pure_rolling", "soft_finger", 4), ("soft_finger", "soft_finger", 4),
    ("rolling", "point_with_friction", 3), ("point_with_friction", "point_with_friction", 3),
    ("general", "frictionless", 1), ("frictionless", "frictionless", 1), ("fixed", "fixed", 6)])
def test_kinds_follow_the_wrench_basis(model: str, kind: str, dim: int) -> None:
    c = contact(model, Friction(0.5, 0.02))
    f = ContactFrictionModel.from_contact(c)
    assert f.kind == kind and f.dim == dim
    # The transmitted components are exactly the model's constraint rows (the columns of G).
    H = c.model.constraint_matrix()
    assert np.array_equal(np.eye(6)[list(f.components)], H)
    if kind == "soft_finger":
        assert (f.mu, f.torsional) == (0.5, 0.02)
    if kind == "point_with_friction":
        assert (f.mu, f.torsional) == (0.5, 0.0)  # γ of a hard finger is ignored


def test_soft_finger_without_torsion_data_transmits_no_torsion() -> None:
    f = ContactFrictionModel.from_contact(contact("pure_rolling", Friction(0.3)))
    assert f.kind == "soft_finger" and f.torsional == 0.0


def test_friction_argument_overrides_and_sequences() -> None:
    cs = [contact("pure_rolling", Friction(0.3, 0.01)), contact("general")]
    a = friction_models(cs)
    assert a[0].mu == 0.3 and a[1].kind == "frictionless"
    b = friction_models(cs, Friction(0.7, 0.05))
    assert b[0].mu == 0.7 and b[0].torsional == 0.05 and b[1].kind == "frictionless"
    c = friction_models(cs, [None, ContactFrictionModel("point_with_friction", 0.2)])
    assert c[0].mu == 0.3 and c[1] == ContactFrictionModel("point_with_friction", 0.2)
    with pytest.raises(FrictionModelError, match=r"one entry per contact \(2\); got 1"):
        friction_models(cs, [None])


def test_missing_and_unsupported_friction() -> None:
    with pytest.raises(FrictionModelError, match=r"needs a friction coefficient"):
        ContactFrictionModel.from_contact(contact("rolling"))
    with pytest.raises(FrictionModelError, match=r"transmits the wrench components \['fz', 'tx', "
                       r"'ty'\], which no friction model covers"):
        ContactFrictionModel.from_contact(contact("sliding", Friction(0.5)))
    custom = ContactModel.from_free_velocities("spin_only", ("wz",))
    with pytest.raises(FrictionModelError, match=r"no friction model covers"):
        ContactFrictionModel.from_contact(SurfaceContact("f", custom, surface=Sphere(0.1)))
    with pytest.raises(FrictionModelError, match=r"unknown friction kind 'sticky'; expected"):
        ContactFrictionModel("sticky")
    with pytest.raises(FrictionModelError, match=r"mu must be a finite number ≥ 0; got -0.1"):
        ContactFrictionModel("point_with_friction", -0.1)
    with pytest.raises(FrictionModelError,
                       match=r"n_edges must be an integer ≥ 3 and ≤ 10000; got 2"):
        cone_edges(0.5, 2)
    with pytest.raises(FrictionModelError,
                       match=r"n_edges must be an integer ≥ 3 and ≤ 10000; got 4.0"):
        cone_edges(0.5, 4.0)  # type: ignore[arg-type]


def test_cone_edges_translate_the_reference_order() -> None:
    """docs/references.md §4 writes s_k = (1, μ cos, μ sin) with the normal first; dexkin's
    contact frame has the normal (into the object) last: s_k = (μ cos 2πk/n, μ sin 2πk/n, 1)."""
    mu, n = 0.4, 6
    E = cone_edges(mu, n)
    k = np.arange(n)
    ref = np.stack([np.ones(n), mu * np.cos(2 * np.pi * k / n), mu * np.sin(2 * np.pi * k / n)], 1)
    assert E.shape == (n, 3)
    assert np.allclose(E, ref[:, [1, 2, 0]])
    # Every edge lies on the exact cone's surface; the outer pyramid's edges lie outside it.
    assert np.allclose(cone_distance(E, mu), 0.0, atol=1e-15)
    assert np.all(cone_distance(cone_edges(mu, n, outer=True), mu) < 0)
    assert np.all(in_exact_cone(E, mu, tol=1e-12))


def test_soft_finger_edges_are_a_prism() -> None:
    E = cone_edges(0.5, 8, 0.03)
    assert E.shape == (16, 4)
    assert np.allclose(E[:8, 3], 0.03) and np.allclose(E[8:, 3], -0.03)
    assert np.allclose(E[:8, :3], E[8:, :3])
    assert np.allclose(cone_distance(E, 0.5, 0.03), 0.0, atol=1e-15)


def test_cone_distance_is_the_euclidean_distance_to_the_boundary() -> None:
    """Inside the cone the distance equals the distance to the nearest of many boundary points
    sampled on the cone's surface (an independent brute force)."""
    rng = np.random.default_rng(3)
    mu = 0.6
    # Boundary samples: (μ t cos φ, μ t sin φ, t).
    t, phi = np.meshgrid(np.linspace(0, 3, 600), np.linspace(0, 2 * np.pi, 720))
    surf = np.stack([mu * t * np.cos(phi), mu * t * np.sin(phi), t], -1).reshape(-1, 3)
    for _ in range(10):
        fn = rng.uniform(0.5, 1.5)
        r = rng.uniform(0, mu * fn)
        a = rng.uniform(0, 2 * np.pi)
        w = np.array([r * np.cos(a), r * np.sin(a), fn])
        brute = np.min(np.linalg.norm(surf - w, axis=-1))
        assert cone_distance(w, mu) == pytest.approx(brute, abs=5e-3)
        assert cone_distance(w, mu) == pytest.approx((mu * fn - r) / np.sqrt(1 + mu**2))
    # Outside: negative; in the polar region, beyond the apex.
    assert cone_distance([1.0, 0, 0.5], mu) < 0
    assert not in_exact_cone([1.0, 0, 0.5], mu)
    assert cone_distance([0.0, 0, -1.0], mu) == pytest.approx(-1.0)


def test_cone_distance_of_a_soft_finger_is_the_smaller_slack() -> None:
    mu, g = 0.5, 0.1
    w = np.array([0.1, 0.0, 1.0, 0.05])
    fr = (mu * 1.0 - 0.1) / np.sqrt(1 + mu**2)
    tor = (g * 1.0 - 0.05) / np.sqrt(1 + g**2)
    assert cone_distance(w, mu, g) == pytest.approx(min(fr, tor))
    assert in_exact_cone(w, mu, g) and not in_exact_cone([0, 0, 1.0, 0.2], mu, g)


def test_degenerate_cones_are_measured_in_their_span() -> None:
    assert cone_distance([0.0, 0.0, 2.0], 0.0) == 2.0  # μ = 0: a frictionless contact
    assert cone_distance([0.1, 0.0, 2.0], 0.0) == pytest.approx(-0.1)
    assert cone_distance([0.0, 0.0, 2.0, 0.0], 0.5, 0.0) == pytest.approx(2 * 0.5 / np.sqrt(1.25))
    assert cone_distance([0.0, 0.0, 2.0, 0.01], 0.5, 0.0) == pytest.approx(-0.01)


def test_batched_shapes() -> None:
    W = np.random.default_rng(0).normal(size=(3, 2, 4))
    d = cone_distance(W, 0.5, 0.1)
    assert d.shape == (3, 2)
    assert np.allclose(d[1, 0], cone_distance(W[1, 0], 0.5, 0.1))
    assert in_exact_cone(W, 0.5, 0.1).shape == (3, 2)
    m = ContactFrictionModel("soft_finger", 0.5, 0.2)
    # The model scales torsion by the characteristic length: γ/L.
    assert np.allclose(m.distance(W, length=2.0), cone_distance(W, 0.5, 0.1))
    assert m.edges(4, length=2.0).shape == (8, 4) and np.allclose(
        np.abs(m.edges(4, length=2.0)[:, 3]), 0.1)
