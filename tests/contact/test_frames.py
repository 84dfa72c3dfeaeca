"""g_fo(η) of eq. (3) and the contact Jacobian J_c(η) of eq. (4)."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.contact import (
    R_psi,
    contact_jacobian,
    join_eta,
    relative_velocity,
    rotation_cf_co,
    split_eta,
)
from dexkin.lie import se3


def test_R_psi_is_a_reflection() -> None:
    psi = np.linspace(-4, 4, 17)
    R = R_psi(psi)
    assert np.allclose(np.linalg.det(R), -1.0)
    assert np.allclose(R @ R, np.eye(2))
    R3 = rotation_cf_co(psi)
    assert np.allclose(np.linalg.det(R3), 1.0)
    assert np.allclose(R3 @ R3, np.eye(3))


def test_split_join_roundtrip() -> None:
    eta = np.random.default_rng(0).normal(size=(3, 2, 5))
    parts = split_eta(eta)
    assert np.array_equal(join_eta(*parts), eta)


def test_g_fo_puts_the_contact_frames_together(pair_eta) -> None:
    """Points coincide, normals oppose, x_f = cos ψ x_o − sin ψ y_o: the definition of η."""
    pair, eta = pair_eta
    g = pair.g_fo(eta)
    go = pair.object_surface.geometry(eta[:2])
    gf = pair.finger_surface.geometry(eta[2:4])
    assert np.allclose(se3.transform_points(g, go.point), gf.point, atol=1e-12)
    Ro_in_f = g[:3, :3] @ go.frame
    assert np.allclose(Ro_in_f[:, 2], -gf.frame[:, 2], atol=1e-12)
    psi = eta[4]
    x_f = np.cos(psi) * Ro_in_f[:, 0] - np.sin(psi) * Ro_in_f[:, 1]
    assert np.allclose(x_f, gf.frame[:, 0], atol=1e-12)


def _fd_jacobian(pair, eta: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Finite differences of g_fo(η) stepped on SE(3): log(g(η)⁻¹ g(η ± h e_k)) / 2h."""
    g_inv = se3.inverse(pair.g_fo(eta))
    cols = []
    for k in range(5):
        d = np.zeros(5)
        d[k] = h
        cols.append((se3.log(g_inv @ pair.g_fo(eta + d)) - se3.log(g_inv @ pair.g_fo(eta - d)))
                    / (2 * h))
    return np.stack(cols, axis=-1)


def test_contact_jacobian_matches_finite_differences_on_se3(pair_eta) -> None:
    pair, eta = pair_eta
    J = contact_jacobian(pair, eta)
    assert J.shape == (6, 5)
    assert np.allclose(J, _fd_jacobian(pair, eta), atol=2e-8)


@pytest.mark.parametrize("batch", [(), (1,), (3, 2)])
def test_contact_jacobian_batches(pair_eta, batch) -> None:
    pair, eta = pair_eta
    rng = np.random.default_rng(1)
    etas = eta + 0.05 * rng.normal(size=batch + (5,))
    J = contact_jacobian(pair, etas)
    assert J.shape == batch + (6, 5)
    for idx in np.ndindex(*batch):
        assert np.allclose(J[idx], contact_jacobian(pair, etas[idx]), atol=1e-14)


def test_relative_velocity_is_minus_the_object_velocity_in_cf(pair_eta) -> None:
    """Second route: V_c = −Ad_{g_{c_f o}} J_c η̇, with J_c checked by finite differences."""
    pair, eta = pair_eta
    eta_dot = np.random.default_rng(2).normal(size=5)
    cg = pair.geometry(eta)
    g_cf_o = se3.inverse(cg.g_f_cf) @ cg.g_fo
    expected = -se3.adjoint(g_cf_o) @ _fd_jacobian(pair, eta) @ eta_dot
    V_c = relative_velocity(pair, eta, eta_dot)
    assert np.allclose(V_c, expected, atol=1e-7)
    assert V_c[2] == 0.0
