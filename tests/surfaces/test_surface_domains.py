"""Chart domains, singular curves, periodicity and malformed input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexkin.exceptions import ChartDomainError, DexkinError, ShapeError, SurfaceDefinitionError
from dexkin.surfaces import Cylinder, Ellipsoid, Plane, Sphere, Spheroid, Torus

from .surface_testkit import CASE_IDS, CASES


@pytest.mark.parametrize("alpha", [(math.pi / 2, 0.3), (-math.pi / 2, 0.3), (2.0, 0.0),
                                   (-2.0, 1.0), (math.pi / 2 - 1e-7, 0.0)])
def test_sphere_pole_and_beyond_raise(alpha):
    s = Sphere(0.7)
    with pytest.raises(ChartDomainError) as info:
        s.geometry(alpha)
    msg = str(info.value)
    assert repr(float(alpha[0])) in msg  # the offending value ...
    assert s.domain.describe() in msg  # ... and the domain
    assert "u ≤ 1.5707953" in msg
    assert "Sphere(radius=0.7)" in msg
    with pytest.raises(ChartDomainError):
        s.point(alpha)


def test_domain_error_names_batch_index():
    s = Sphere(0.7)
    a = np.zeros((2, 3, 2))
    a[1, 2] = (2.0, 0.0)
    with pytest.raises(ChartDomainError, match=r"\[2\.0, 0\.0\] at batch index \(1, 2\)"):
        s.geometry(a)


def test_domain_errors_are_value_errors():
    with pytest.raises(ValueError, match="outside the chart domain"):
        Sphere(1.0).geometry((2.0, 0.0))
    assert issubclass(ChartDomainError, DexkinError)


@pytest.mark.parametrize("surface", [Sphere(0.7), Ellipsoid(1.0, 0.8, 0.6), Spheroid(1.0, 0.6),
                                     Sphere(0.7).rotated(np.diag([1.0, -1.0, -1.0]))],
                         ids=repr)
def test_v_is_periodic(surface):
    u = 0.4
    for v in (10.0, -10.0, 3 * math.pi + 0.1, 100.0):
        g1 = surface.geometry((u, v))
        g2 = surface.geometry((u, v - 2 * math.pi * round(v / (2 * math.pi))))
        for f1, f2 in zip(g1, g2, strict=True):
            np.testing.assert_allclose(f1, f2, atol=1e-12)


def test_cylinder_u_periodic_and_v_bounded():
    c = Cylinder(0.4, half_length=1.0)
    for f1, f2 in zip(c.geometry((10.0, 0.5)), c.geometry((10.0 - 4 * math.pi, 0.5)),
                      strict=True):
        np.testing.assert_allclose(f1, f2, atol=1e-12)
    c.geometry((0.3, 1.0))  # the boundary itself is part of the domain
    c.geometry((0.3, -1.0))
    for v in (2.0, -1.0001, 1.0 + 1e-9):
        with pytest.raises(ChartDomainError, match=r"-1 ≤ v ≤ 1") as info:
            c.geometry((0.3, v))
        assert repr(v) in str(info.value)
    # Without half_length any v is fine.
    assert np.all(np.isfinite(Cylinder(0.4).geometry((0.3, 1e6)).frame))


def test_torus_accepts_any_angles():
    t = Torus(1.0, 0.3)
    rng = np.random.default_rng(31)
    a = rng.uniform(-50, 50, size=(200, 2))
    geo = t.geometry(a)
    ref = t.geometry(np.mod(a + math.pi, 2 * math.pi) - math.pi)
    for f1, f2 in zip(geo, ref, strict=True):
        assert np.all(np.isfinite(f1))
        np.testing.assert_allclose(f1, f2, atol=1e-11)


def test_plane_accepts_any_coordinates():
    geo = Plane().geometry([[1e8, -1e8], [0.0, 0.0]])
    assert np.all(np.isfinite(geo.frame))


def test_sphere_sweep_never_returns_nan():
    """Every u in [−π/2, π/2] either raises ChartDomainError or gives finite geometry."""
    s = Sphere(0.7)
    us = np.concatenate([np.linspace(-math.pi / 2, math.pi / 2, 2001),
                         math.pi / 2 - np.logspace(-12, -3, 40),
                         -math.pi / 2 + np.logspace(-12, -3, 40)])
    refused = []
    for u in us:
        try:
            geo = s.geometry((u, 0.7))
        except ChartDomainError:
            refused.append(u)
            continue
        for f in geo:
            assert np.all(np.isfinite(f)), f"non-finite geometry at u = {u!r}"
    refused = np.array(refused)
    # Only points within (about) the margin of the poles are refused.
    assert np.all(math.pi / 2 - np.abs(refused) < 1.1e-6)
    assert np.any(refused == math.pi / 2) and np.any(refused == -math.pi / 2)
    # The interior of the linspace is all accepted.
    assert len(refused) < 2 + 2 * 40


@pytest.mark.parametrize("surface", [Ellipsoid(1.0, 0.8, 0.6), Spheroid(1.0, 0.6)], ids=repr)
def test_ellipsoid_sweep_never_returns_nan(surface):
    for u in math.pi / 2 - np.logspace(-12, -1, 60):
        for sign in (1, -1):
            try:
                geo = surface.geometry((sign * u, 1.1))
            except ChartDomainError:
                continue
            for f in geo:
                assert np.all(np.isfinite(f))


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
@pytest.mark.parametrize("bad", [(math.nan, 0.0), (0.0, math.inf), (-math.inf, 0.0)])
def test_non_finite_alpha_raises_shape_error(case, bad):
    s = case.make()
    with pytest.raises(ShapeError, match="alpha must be finite"):
        s.geometry(bad)
    with pytest.raises(ShapeError, match="alpha must be finite"):
        s.point(np.array([[0.1, 0.2], bad]))


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
@pytest.mark.parametrize("shape", [(3,), (4, 3), (1,), (2, 1), ()])
def test_wrong_trailing_shape_raises_shape_error(case, shape):
    s = case.make()
    with pytest.raises(ShapeError, match=r"alpha must have shape \(\.\.\., 2\); got shape"):
        s.geometry(np.zeros(shape))


def test_non_numeric_alpha_raises_shape_error():
    with pytest.raises(ShapeError, match="numeric array"):
        Sphere(1.0).geometry(["a", "b"])


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: Sphere(-1), r"Sphere: .* must be a positive number; got -1"),
        (lambda: Sphere(0), r"Sphere: .* must be a positive number; got 0"),
        (lambda: Sphere(math.nan), r"Sphere: .* must be a positive number"),
        (lambda: Sphere("one"), r"Sphere: .* must be a positive number; got 'one'"),
        (lambda: Torus(1, 2), r"Torus: need R > r .* got R = 1, r = 2"),
        (lambda: Torus(1, 1), r"Torus: need R > r"),
        (lambda: Torus(1, -0.2), r"Torus: r must be a positive number"),
        (lambda: Cylinder(0), r"Cylinder: radius must be a positive number; got 0"),
        (lambda: Cylinder(0.4, half_length=-1.0), r"Cylinder: half_length must be a positive"),
        (lambda: Ellipsoid(1.0, 0.0, 0.5), r"Ellipsoid: b must be a positive number; got 0"),
        (lambda: Spheroid(1.0, math.inf), r"Spheroid: c must be a positive number"),
        (lambda: Plane(length_scale=-2.0), r"Plane: length_scale must be a positive number"),
    ],
)
def test_invalid_constructor_parameters(make, match):
    with pytest.raises(SurfaceDefinitionError, match=match):
        make()


def test_rotated_requires_a_rotation():
    from dexkin.exceptions import InvalidRotationError

    with pytest.raises(InvalidRotationError):
        Sphere(1.0).rotated(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(DexkinError):
        Sphere(1.0).rotated(2 * np.eye(3))
