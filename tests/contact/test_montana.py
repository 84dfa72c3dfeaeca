"""Montana's equations against exact rigid-body motion, closed forms and singular cases."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.contact import (
    ContactPair,
    locate_contact,
    montana,
    montana_matrix,
    relative_velocity,
)
from dexkin.exceptions import SingularContactError
from dexkin.lie import se3
from dexkin.surfaces import Plane, Sphere


def exact_eta_dot(pair: ContactPair, eta: np.ndarray, V_c: np.ndarray, h: float = 1e-4):
    """Move the finger relative to the object by the twist V_c (in C_f) for ±h, re-locate the
    contact with the independent contact-location solve, and difference η."""
    cg = pair.geometry(eta)
    V_of_body = se3.adjoint(cg.g_f_cf) @ V_c  # the same twist, in finger-frame axes
    g_of = se3.inverse(cg.g_fo)

    def eta_at(t: float) -> np.ndarray:
        g_of_t = g_of @ se3.exp(t * V_of_body)
        return locate_contact(pair, se3.inverse(g_of_t), initial=eta).eta

    ep, em = eta_at(h), eta_at(-h)
    d = ep - em
    d[..., 4] = np.angle(np.exp(1j * d[..., 4]))
    return d / (2 * h)


def random_V_c(rng: np.random.Generator) -> np.ndarray:
    V = rng.normal(size=6)
    V[2] = 0.0
    return V


def test_montana_matches_exact_rigid_motion(pair_eta) -> None:
    pair, eta = pair_eta
    rng = np.random.default_rng(10)
    for _ in range(3):
        V_c = random_V_c(rng)
        sol = montana(pair, eta, V_c)
        assert np.allclose(sol.eta_dot, exact_eta_dot(pair, eta, V_c), atol=2e-6, rtol=1e-6)
        assert sol.v_z == 0.0
        assert abs(sol.det) > 0


def test_montana_and_relative_velocity_are_inverse(pair_eta) -> None:
    pair, eta = pair_eta
    rng = np.random.default_rng(11)
    eta_dot = rng.normal(size=5)
    V_c = relative_velocity(pair, eta, eta_dot)
    assert np.allclose(montana(pair, eta, V_c).eta_dot, eta_dot, atol=1e-10)
    V_c = random_V_c(rng)
    assert np.allclose(relative_velocity(pair, eta, montana(pair, eta, V_c).eta_dot), V_c,
                       atol=1e-10)


@pytest.mark.parametrize("batch", [(), (1,), (3, 2)])
def test_montana_batches(pair_eta, batch) -> None:
    pair, eta = pair_eta
    rng = np.random.default_rng(12)
    etas = eta + 0.05 * rng.normal(size=batch + (5,))
    V = rng.normal(size=batch + (6,))
    out = montana(pair, etas, V).eta_dot
    assert out.shape == batch + (5,)
    for idx in np.ndindex(*batch):
        assert np.allclose(out[idx], montana(pair, etas[idx], V[idx]).eta_dot, atol=1e-13)
    # eta broadcast against several velocities
    many = montana(pair, eta, V).eta_dot
    assert many.shape == batch + (5,)


@pytest.mark.parametrize("rho", [0.7, 1.0, 2.5])
def test_sphere_finger_rolling_on_plane_closed_form(rho: float) -> None:
    """docs/references.md §2: u̇_f = −ω_y, v̇_f = ω_x / cos u_f, ẋ = −ρ(ω_x sin ψ + ω_y cos ψ),
    ẏ = ρ(ω_y sin ψ − ω_x cos ψ), ψ̇ = −ω_x tan u_f."""
    pair = ContactPair(Plane(), Sphere(rho))
    rng = np.random.default_rng(13)
    for _ in range(5):
        x, y = rng.normal(size=2)
        uf, vf, psi = rng.uniform(-1.2, 1.2), rng.uniform(-3, 3), rng.uniform(-3, 3)
        wx, wy = rng.normal(size=2)
        eta = np.array([x, y, uf, vf, psi])
        got = montana(pair, eta, [0, 0, 0, wx, wy, 0]).eta_dot
        expected = [-rho * (wx * np.sin(psi) + wy * np.cos(psi)),
                    rho * (wy * np.sin(psi) - wx * np.cos(psi)),
                    -wy, wx / np.cos(uf), -wx * np.tan(uf)]
        assert np.allclose(got, expected, atol=1e-12)


def test_sphere_on_sphere_rolling_speeds() -> None:
    """Two spheres rolling purely: both contact points move at ρ_oρ_f/(ρ_o+ρ_f) |ω_t| (arc length)
    and the contact moves along the axis perpendicular to the rolling axis."""
    ro, rf = 1.3, 0.4
    pair = ContactPair(Sphere(ro), Sphere(rf))
    eta = np.array([0.3, -0.7, 0.2, 1.1, 0.9])
    w = np.array([0.6, -0.8])
    sol = montana(pair, eta, [0, 0, 0, w[0], w[1], 0]).eta_dot
    cg = pair.geometry(eta)
    speed_o = np.linalg.norm(cg.obj.metric @ sol[:2])
    speed_f = np.linalg.norm(cg.fin.metric @ sol[2:4])
    expected = ro * rf / (ro + rf) * np.linalg.norm(w)
    assert np.isclose(speed_o, expected) and np.isclose(speed_f, expected)
    # Finger-side direction: M_f α̇_f ∝ [−ω_y, ω_x] (perpendicular to the rolling axis).
    d = cg.fin.metric @ sol[2:4]
    assert np.isclose(d @ w, 0.0, atol=1e-12)


def test_plane_on_plane_is_singular_and_reported() -> None:
    pair = ContactPair(Plane(), Plane())
    eta = np.array([[0.1, 0.2, 0.3, 0.4, 0.5], [0.0, 0.0, 0.0, 0.0, 0.0]])
    with pytest.raises(SingularContactError, match=r"det\(K_f \+ K̃_o\) = 0") as info:
        montana(pair, eta, np.zeros(6))
    assert info.value.index == [(0,), (1,)]
    assert np.all(info.value.det == 0)
    with pytest.raises(SingularContactError):
        montana_matrix(pair, eta)
    # The backward direction is always defined: sliding one plane on the other.
    V = relative_velocity(pair, eta[0], [0.0, 0.0, 1.0, 0.0, 0.0])
    assert np.allclose(V, [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0])


def test_equal_and_opposite_curvature_is_singular() -> None:
    """Convex sphere inside a concave sphere of the same radius: K_f + K̃_o = 0."""
    from dexkin.surfaces import ParametricSurface

    inner = ParametricSurface.from_expressions(
        ["cos(u)*cos(v)", "cos(u)*sin(v)", "sin(u)"],  # sphere with inward normal
        name="concave_unit_sphere")
    pair = ContactPair(inner, Sphere(1.0))
    with pytest.raises(SingularContactError, match="singular"):
        montana(pair, [0.1, 0.2, 0.3, 0.4, 0.5], np.zeros(6))
