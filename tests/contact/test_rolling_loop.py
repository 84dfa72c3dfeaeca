"""Pure rolling of a sphere along a closed loop on a plane: the holonomy Δψ = −2π sin u₀."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.contact import ContactPair, integrate_contact, relative_velocity
from dexkin.exceptions import DexkinError
from dexkin.lie import se3
from dexkin.surfaces import Plane, Sphere


@pytest.mark.parametrize("u0", [-0.9, -0.3, 0.0, 0.45, 1.2])
@pytest.mark.parametrize("rho", [1.0, 0.35])
def test_latitude_loop_holonomy(u0: float, rho: float) -> None:
    pair = ContactPair(Sphere(rho), Plane())  # the ball is the object, the plane the "finger"
    eta0 = np.array([u0, 0.0, 0.2, -0.1, 0.3])
    path = integrate_contact(pair, "pure_rolling", eta0, [0.0, 2 * np.pi], 1.0, steps=200)
    end = path.eta[-1]
    assert np.isclose(end[0], u0) and np.isclose(end[1], 2 * np.pi)
    dpsi = end[4] - eta0[4]
    assert np.isclose(dpsi, -2 * np.pi * np.sin(u0), atol=1e-9)
    # The contact on the plane runs a closed circle of radius ρ cos u₀ ... only when u₀ = 0;
    # in general the trace has length 2πρ cos u₀ (pure rolling: equal arc lengths).
    steps = np.diff(path.eta[:, 2:4], axis=0)
    assert np.isclose(np.linalg.norm(steps, axis=-1).sum(), 2 * np.pi * rho * np.cos(u0),
                      rtol=1e-4)
    # Along the way the relative motion is pure rolling: v = 0 and ω_z = 0.
    eta_dot = (path.eta[2:] - path.eta[:-2]) / (2 * (path.t[1] - path.t[0]))
    V = relative_velocity(pair, path.eta[1:-1], eta_dot)
    # (central differences of 200 RK4 samples: O(h²) ≈ 1e-3 error; a spin or slip would be O(1))
    assert np.allclose(V[:, [0, 1, 2, 5]], 0.0, atol=2e-3 * rho)


def test_rolling_loop_pose_matches_integrated_rigid_motion() -> None:
    """Integrate the ball's pose on SE(3) from J_c η̇ (the object velocity relative to the plane)
    and compare with g_fo(η) at the end: η, including the holonomy in ψ, describes the pose."""
    pair = ContactPair(Sphere(0.6), Plane())
    u0 = 0.5
    eta0 = np.array([u0, 0.0, 0.0, 0.0, 0.0])
    path = integrate_contact(pair, "pure_rolling", eta0, [0.0, 2 * np.pi], 1.0, steps=400)
    dt = path.t[1] - path.t[0]
    mid = 0.5 * (path.eta[1:] + path.eta[:-1])
    eta_dot = np.diff(path.eta, axis=0) / dt
    steps = se3.exp(dt * np.einsum("kij,kj->ki", pair.jacobian(mid), eta_dot))  # batched
    g = pair.g_fo(eta0)
    for step in steps:
        g = g @ step
    assert np.allclose(g, pair.g_fo(path.eta[-1]), atol=1e-4)  # a 1e-3 error in ψ shows as 1e-3


def test_integrate_contact_rejects_bad_arguments() -> None:
    pair = ContactPair(Sphere(1.0), Plane())
    with pytest.raises(DexkinError, match="duration must be a positive number"):
        integrate_contact(pair, "pure_rolling", np.zeros(5), [0, 1], -1.0)
    with pytest.raises(DexkinError, match="steps must be a positive integer"):
        integrate_contact(pair, "pure_rolling", np.zeros(5), [0, 1], 1.0, steps=0)
