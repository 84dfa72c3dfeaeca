"""project() round trips (on and off the surface), RotatedChart, and batch shapes."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.exceptions import DexkinError, ShapeError
from dexkin.surfaces import Cylinder, Ellipsoid, ParametricSurface, Sphere, Torus

from .surface_testkit import (
    CASE_IDS,
    CASE_POINT_IDS,
    CASE_POINTS,
    CASES,
    SPHERE_DOMAIN,
    fixed_rotation,
    periodic_diff,
    sphere_chart_numpy,
)


# --------------------------------------------------------------------------- project
@pytest.mark.parametrize(("case", "alpha"), CASE_POINTS, ids=CASE_POINT_IDS)
def test_project_on_surface_round_trip(case, alpha):
    s = case.make()
    a = np.array(alpha)
    back = s.project(s.point(a))
    assert back.shape == (2,)
    np.testing.assert_allclose(periodic_diff(s, back, a), 0.0, atol=1e-9)


@pytest.mark.parametrize(("case", "alpha"), CASE_POINTS, ids=CASE_POINT_IDS)
@pytest.mark.parametrize("d", [0.02, -0.02])
def test_project_off_surface_along_normal(case, alpha, d):
    """p = c(α) + d·z(α) with |d| below the radii of curvature projects back to α."""
    s = case.make()
    a = np.array(alpha)
    geo = s.geometry(a)
    p = geo.point + d * s.length_scale * geo.frame[:, 2]
    back = s.project(p)
    np.testing.assert_allclose(periodic_diff(s, back, a), 0.0, atol=1e-9)


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_project_batched(case):
    s = case.make()
    rng = np.random.default_rng(41)
    a = case.sample(rng, (3, 2))
    n = s.normal(a)
    p = s.point(a) + 0.01 * s.length_scale * n
    back = s.project(p)
    assert back.shape == (3, 2, 2)
    np.testing.assert_allclose(periodic_diff(s, back, a), 0.0, atol=1e-8)


@pytest.mark.parametrize("surface", [Sphere(1.0), Ellipsoid(1.0, 0.8, 0.6), Torus(1.0, 0.3)],
                         ids=repr)
def test_project_wraps_into_domain(surface):
    a = np.array([0.3, 10.0])
    back = surface.project(surface.point(a))
    lo, hi = surface.domain.v_bounds
    assert lo <= back[1] <= hi
    np.testing.assert_allclose(back, [0.3, 10.0 - 4 * np.pi], atol=1e-10)


def test_generic_project_returns_alpha_inside_the_domain():
    """Regression: Surface.project (the generic damped Newton in base.py) only wraps the periodic
    coordinates; a non-periodic one can come back outside the domain.  For a ParametricSurface
    of the sphere chart on |u| < π/2, p = c(−0.5, 1.5) projects to α ≈ (−6.7832, 1.5)
    (= u − 2π: the same point of R³, but a u that check_alpha rejects), although the docstring
    says "Returns α wrapped into the domain" and the chart is one-to-one there."""
    s = ParametricSurface(sphere_chart_numpy(0.7), SPHERE_DOMAIN, length_scale=0.7)
    a = np.array([-0.5, 1.5])
    p = s.point(a)
    back = s.project(p)
    np.testing.assert_allclose(s.derivatives(back).c, p, atol=1e-12)  # same point of R³ ...
    assert not s.domain.violation(back), f"project returned {back}, outside the domain"
    s.geometry(back)  # ... so that it can be used as surface coordinates
    np.testing.assert_allclose(back, a, atol=1e-10)


@pytest.mark.parametrize(
    ("surface", "p"),
    [
        (Sphere(1.0), [0.0, 0.0, 1.0]),  # the pole: returns u = π/2 exactly
        (Ellipsoid(1.0, 0.8, 0.6), [0.0, 0.0, 0.7]),  # above the pole: u = π/2
        (Cylinder(0.4, half_length=1.0), [0.4, 0.0, 5.0]),  # beyond the end: v = 5
    ],
    ids=["sphere-pole", "ellipsoid-pole", "finite-cylinder-end"],
)
def test_project_never_returns_alpha_outside_the_domain(surface, p):
    """Regression (same family): project must not return coordinates that the surface's own
    check_alpha rejects; it returns an α inside the domain or raises a DexkinError
    (ChartDomainError pointing to Surface.rotated, as geometry() does near a pole)."""
    try:
        back = surface.project(p)
    except DexkinError:
        return
    assert not surface.domain.violation(back), f"project returned {back}, outside the domain"


def test_project_rejects_wrong_shape():
    with pytest.raises(ShapeError, match=r"p must have shape \(\.\.\., 3\)"):
        Sphere(1.0).project(np.zeros(2))


# --------------------------------------------------------------------------- RotatedChart
@pytest.mark.parametrize("base", [Sphere(0.7), Ellipsoid(1.0, 0.8, 0.6)], ids=repr)
def test_rotated_chart_point_is_rotated(base):
    """c'(α) = A c(α): A = R for the sphere, D R D⁻¹ for the ellipsoid (its parameter sphere
    turned, not the body; a torus refuses a turn that is not a symmetry: test_surface_rechart)."""
    R = fixed_rotation(7)
    s = base.rotated(R)
    d = np.array([base.a, base.b, base.c])
    A = d[:, None] * R / d[None, :]
    rng = np.random.default_rng(42)
    a = np.stack([rng.uniform(-1.3, 1.3, 10), rng.uniform(-np.pi, np.pi, 10)], axis=-1)
    pts = s.point(a)
    for i in range(len(a)):
        np.testing.assert_allclose(pts[i], A @ base.point(a[i]), atol=1e-14)
    np.testing.assert_allclose(s.project(pts), base.project(base.point(a)), atol=1e-10)
    assert s.domain == base.domain
    assert s.length_scale == base.length_scale


def test_quarter_turn_chart_covers_the_pole():
    """The documented use: a quarter turn about x moves the old poles onto the new equator."""
    s = Sphere(0.7)
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    s2 = s.rotated(Rx)
    north = np.array([0.0, 0.0, 0.7])
    a2 = s2.project(north)
    np.testing.assert_allclose(s2.point(a2), north, atol=1e-12)
    assert abs(a2[0]) < 1e-12  # on the new chart's equator
    np.testing.assert_allclose(s2.normal(a2), [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(s2.curvature(a2), np.eye(2) / 0.7, atol=1e-12)


# --------------------------------------------------------------------------- batch shapes
@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
@pytest.mark.parametrize("shape", [(), (1,), (3, 2)])
def test_geometry_batch_shapes(case, shape):
    s = case.make()
    rng = np.random.default_rng(43)
    a = case.sample(rng, shape)
    geo = s.geometry(a)
    expected_shapes = {"point": (3,), "frame": (3, 3), "metric": (2, 2), "curvature": (2, 2),
                       "torsion": (2,)}
    for name, core in expected_shapes.items():
        assert getattr(geo, name).shape == shape + core, name
    d = s.derivatives(a)
    for f in d:
        assert f.shape == shape + (3,)
    for idx in np.ndindex(*shape):
        single = case.make().geometry(a[idx].tolist())
        for name in expected_shapes:
            np.testing.assert_allclose(getattr(geo, name)[idx], getattr(single, name),
                                       rtol=0, atol=1e-12, err_msg=f"{name} at {idx}")
