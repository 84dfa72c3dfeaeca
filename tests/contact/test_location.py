"""Contact location (poses -> η, signed separation), consistency checks and re-charting."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.contact import ContactPair, check_consistency, locate_contact, rechart
from dexkin.exceptions import ChartDomainError, ContactLocationError, ShapeError
from dexkin.lie import se3
from dexkin.surfaces import Plane, Sphere


def wrap(d: np.ndarray) -> np.ndarray:
    return np.angle(np.exp(1j * d))


def same_contact(pair, a, b) -> bool:
    """Same contact up to chart periodicity: compare the poses they describe."""
    return bool(np.allclose(pair.g_fo(a), pair.g_fo(b), atol=1e-9))


def test_locate_recovers_eta_from_its_pose(pair_eta) -> None:
    pair, eta = pair_eta
    loc = locate_contact(pair, pair.g_fo(eta), initial=eta + 0.05)
    assert same_contact(pair, loc.eta, eta)
    assert abs(loc.separation) < 1e-10
    assert loc.residual < 1e-10


def test_locate_without_initial_guess(pair_eta) -> None:
    pair, eta = pair_eta
    loc = locate_contact(pair, pair.g_fo(eta))
    assert same_contact(pair, loc.eta, eta)


@pytest.mark.parametrize("s", [0.05, -0.02])
def test_signed_separation_along_the_normal(pair_eta, s: float) -> None:
    """Push the object away along its own normal by s: same η, separation s."""
    pair, eta = pair_eta
    g = pair.g_fo(eta)
    z_o = pair.object_surface.normal(eta[:2])
    shift = se3.from_rotation_translation(np.eye(3), -s * z_o)  # object moves by −s z_o ...
    # ... in its own frame, which moves the finger by +s z_o relative to it.
    loc = locate_contact(pair, g @ shift, initial=eta)
    assert np.isclose(loc.separation, s, atol=1e-10)
    assert same_contact(pair, loc.eta, eta)


@pytest.mark.parametrize(
    ("o", "f"), [(Sphere(1.0), Sphere(0.2)), (Plane(), Sphere(0.3)), (Sphere(0.8), Plane())],
    ids=["sphere-sphere", "plane-sphere", "sphere-plane"])
def test_closed_forms_agree_with_newton(o, f) -> None:
    pair = ContactPair(o, f)
    rng = np.random.default_rng(30)
    for _ in range(4):
        eta = np.array([*rng.uniform(-1, 1, 2), *rng.uniform(-1, 1, 2), rng.uniform(-3, 3)])
        sep = rng.uniform(-0.05, 0.2)
        g = pair.g_fo(eta)
        z_o = pair.object_surface.normal(eta[:2])
        g = g @ se3.from_rotation_translation(np.eye(3), -sep * z_o)
        closed = locate_contact(pair, g)
        newton = locate_contact(pair, g, initial=eta + 0.1)
        assert closed.iterations == 0 and newton.iterations > 0
        assert same_contact(pair, closed.eta, newton.eta)
        assert np.isclose(closed.separation, sep) and np.isclose(newton.separation, sep)


def test_locate_batches() -> None:
    pair = ContactPair(Sphere(1.0), Sphere(0.25))
    rng = np.random.default_rng(31)
    etas = np.concatenate([rng.uniform(-1, 1, (3, 2, 4)), rng.uniform(-3, 3, (3, 2, 1))], -1)
    g = pair.g_fo(etas)
    loc = locate_contact(pair, g)
    assert loc.eta.shape == (3, 2, 5) and loc.separation.shape == (3, 2)
    assert np.allclose(pair.g_fo(loc.eta), g, atol=1e-10)


def test_consistency_check() -> None:
    pair = ContactPair(Sphere(1.0), Sphere(0.2))
    eta = np.array([0.2, 0.3, -0.1, 0.5, 0.4])
    g = pair.g_fo(eta)
    ok = check_consistency(pair, eta, g)
    assert ok.consistent and ok.translation_residual < 1e-12 and ok.rotation_residual < 1e-12
    bad = check_consistency(pair, eta + np.array([0, 0, 0, 0, 1e-3]), g)
    assert not bad.consistent
    assert np.isclose(bad.rotation_residual, 1e-3, rtol=1e-6)


def test_rechart_away_from_a_pole() -> None:
    """A contact near the north pole of the standard chart, moved to a chart rotated by a
    quarter turn: the pose is unchanged, and the new chart is regular there."""
    ball = Sphere(1.0)
    R = se3.exp(np.array([0, 0, 0, np.pi / 2, 0, 0]))[:3, :3]
    ball2 = ball.rotated(R)
    tip = Sphere(0.2)
    eta = np.array([np.pi / 2 - 1e-3, 0.4, 0.1, 0.2, 0.3])
    old, new = ContactPair(ball, tip), ContactPair(ball2, tip)
    eta2 = rechart(old, eta, new)
    assert np.allclose(new.g_fo(eta2), old.g_fo(eta), atol=1e-10)
    assert abs(eta2[0]) < 0.1  # near the equator of the new chart
    with pytest.raises(ChartDomainError, match="singular"):
        old.g_fo([np.pi / 2, 0.4, 0.1, 0.2, 0.3])


def test_location_errors() -> None:
    with pytest.raises(ContactLocationError, match="both charts are unbounded"):
        locate_contact(ContactPair(Plane(), Plane()), np.eye(4))
    with pytest.raises(ShapeError, match=r"g_fo must have shape \(\.\.\., 4, 4\)"):
        locate_contact(ContactPair(Sphere(1.0), Plane()), np.eye(3))
    # The finger sphere is inside the object sphere: at the extremal pair the normals agree.
    pair = ContactPair(Sphere(1.0), Sphere(0.2))
    g = se3.from_rotation_translation(np.eye(3), [-0.5, 0.0, 0.0])
    with pytest.raises(ContactLocationError, match="not opposite"):
        locate_contact(pair, g, initial=[0.0, 0.0, 0.0, 0.0, 0.0])
