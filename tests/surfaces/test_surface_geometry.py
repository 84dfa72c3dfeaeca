"""Gauss frame, M, K, T of every surface against finite differences of its chart alone.

Also the definitional properties that hold for any chart (orthonormal right-handed frame, M upper
triangular, K symmetric, dc = [x y] M dα) and the property Montana's equations rest on: the body
angular velocity of the Gauss frame moving at rate α̇ is (−(K M α̇)_y, (K M α̇)_x, T M α̇).
"""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.surfaces import Ellipsoid, Sphere, Spheroid

from .surface_testkit import (
    CASE_IDS,
    CASE_POINT_IDS,
    CASE_POINTS,
    CASES,
    central,
    fd_first,
    fd_geometry,
    fd_second,
    vee,
)


@pytest.fixture(scope="module")
def surfaces():
    """One instance per case (ParametricSurface caches its differentiation mode)."""
    return {c.name: c.make() for c in CASES}


# --------------------------------------------------------------------------- item 1: FD
@pytest.mark.parametrize(("case", "alpha"), CASE_POINTS, ids=CASE_POINT_IDS)
def test_geometry_matches_finite_differences_of_chart(surfaces, case, alpha):
    s = surfaces[case.name]
    fd = fd_geometry(s.point, np.array(alpha))
    geo = s.geometry(alpha)
    tol = case.tol
    np.testing.assert_allclose(geo.point, fd.point, rtol=0, atol=1e-14)
    np.testing.assert_allclose(geo.frame, fd.frame, rtol=0, atol=tol)
    np.testing.assert_allclose(geo.metric, fd.metric, rtol=0, atol=tol)
    np.testing.assert_allclose(geo.curvature, fd.curvature, rtol=0, atol=tol)
    assert geo.torsion.shape == (2,)
    np.testing.assert_allclose(geo.torsion, fd.torsion, rtol=0, atol=tol)
    if case.differentiation is not None:
        assert s.differentiation == case.differentiation


@pytest.mark.parametrize(("case", "alpha"), CASE_POINTS, ids=CASE_POINT_IDS)
def test_derivatives_match_finite_differences_of_chart(surfaces, case, alpha):
    s = surfaces[case.name]
    a = np.array(alpha)
    d = s.derivatives(a)
    c_u, c_v = fd_first(s.point, a)
    c_uu, c_uv, c_vv = fd_second(s.point, a)
    np.testing.assert_allclose(d.c, s.point(a), rtol=0, atol=0)
    np.testing.assert_allclose(d.c_u, c_u, rtol=0, atol=case.tol)
    np.testing.assert_allclose(d.c_v, c_v, rtol=0, atol=case.tol)
    np.testing.assert_allclose(d.c_uu, c_uu, rtol=0, atol=10 * case.tol)
    np.testing.assert_allclose(d.c_uv, c_uv, rtol=0, atol=10 * case.tol)
    np.testing.assert_allclose(d.c_vv, c_vv, rtol=0, atol=10 * case.tol)


def test_fd_geometry_can_detect_a_wrong_chart():
    """Sanity check of the oracle: two different spheres give different FD curvatures."""
    a = np.array([0.3, 0.5])
    k1 = fd_geometry(Sphere(0.7).point, a).curvature
    k2 = fd_geometry(Sphere(0.8).point, a).curvature
    assert np.max(np.abs(k1 - k2)) > 0.1
    np.testing.assert_allclose(k1, np.eye(2) / 0.7, atol=1e-8)


# --------------------------------------------------------------------------- item 2: definitions
@pytest.mark.parametrize(("case", "alpha"), CASE_POINTS, ids=CASE_POINT_IDS)
def test_definitional_properties(surfaces, case, alpha):
    s = surfaces[case.name]
    geo = s.geometry(alpha)
    R, M, K = geo.frame, geo.metric, geo.curvature
    # Orthonormal, right-handed.
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
    # z normal to the (FD) tangent vectors; x along c_u.
    c_u, c_v = fd_first(s.point, np.array(alpha))
    z = R[:, 2]
    assert abs(z @ c_u) < 1e-9 * np.linalg.norm(c_u)
    assert abs(z @ c_v) < 1e-9 * np.linalg.norm(c_v)
    np.testing.assert_allclose(R[:, 0], c_u / np.linalg.norm(c_u), atol=case.tol)
    # K symmetric (library) and the unsymmetrised FD curvature is symmetric too.
    np.testing.assert_allclose(K, K.T, atol=1e-12)
    K_fd = fd_geometry(s.point, np.array(alpha)).curvature
    np.testing.assert_allclose(K_fd, K_fd.T, atol=10 * case.tol)
    # M upper triangular with positive diagonal.
    assert M[1, 0] == 0.0
    assert M[0, 0] > 0 and M[1, 1] > 0
    np.testing.assert_allclose(M[0, 0], np.linalg.norm(c_u), atol=case.tol)
    if case.orthogonal:
        assert abs(M[0, 1]) < 1e-12
    else:
        assert abs(M[0, 1]) > 1e-3
    if case.closed_about_origin:
        assert z @ geo.point > 0


@pytest.mark.parametrize(("case", "alpha"), CASE_POINTS, ids=CASE_POINT_IDS)
def test_tangent_velocity_is_frame_times_metric(surfaces, case, alpha):
    """d c(α + t α̇)/dt = [x y] M α̇."""
    s = surfaces[case.name]
    a = np.array(alpha)
    geo = s.geometry(a)
    rng = np.random.default_rng(11)
    for _ in range(3):
        adot = rng.normal(size=2)
        dc = central(lambda t, adot=adot: s.point(a + t * adot), 1e-3)
        np.testing.assert_allclose(dc, geo.frame[:, :2] @ geo.metric @ adot, atol=case.tol)


@pytest.mark.parametrize(("case", "alpha"), CASE_POINTS, ids=CASE_POINT_IDS)
def test_gauss_frame_angular_velocity(surfaces, case, alpha):
    """vee(Rᵀ dR/dt) = (−(K M α̇)_2, (K M α̇)_1, T M α̇): what Montana's equations use."""
    s = surfaces[case.name]
    a = np.array(alpha)
    geo = s.geometry(a)
    rng = np.random.default_rng(12)
    for _ in range(3):
        adot = rng.normal(size=2)
        Rdot = central(lambda t, adot=adot: s.frame(a + t * adot), 1e-3)
        W = geo.frame.T @ Rdot
        np.testing.assert_allclose(W, -W.T, atol=10 * case.tol)
        kma = geo.curvature @ geo.metric @ adot
        expected = np.array([-kma[1], kma[0], geo.torsion @ geo.metric @ adot])
        np.testing.assert_allclose(vee(W), expected, atol=10 * case.tol)


def test_ellipsoid_metric_is_not_diagonal():
    e = Ellipsoid(1.0, 0.8, 0.6)
    u, v = 0.4, 0.7
    M = e.metric((u, v))
    # M_12 = x · c_v = (c_u · c_v)/‖c_u‖ with c_u · c_v = (a² − b²) sin u cos u sin v cos v.
    c_u = np.array([-np.sin(u) * np.cos(v), 0.8 * np.sin(u) * np.sin(v), 0.6 * np.cos(u)])
    expected = (1.0 - 0.64) * np.sin(u) * np.cos(u) * np.sin(v) * np.cos(v) / np.linalg.norm(c_u)
    assert abs(M[0, 1]) > 0.05
    assert M[0, 1] == pytest.approx(expected, rel=1e-12)


def _ellipsoid_gaussian_curvature(a, b, c, p):
    x, y, z = p
    return 1.0 / (a * a * b * b * c * c * (x**2 / a**4 + y**2 / b**4 + z**2 / c**4) ** 2)


@pytest.mark.parametrize(("a", "b", "c"), [(1.0, 0.8, 0.6), (1.0, 1.0, 0.6), (0.7, 0.7, 0.7),
                                           (0.5, 1.3, 0.9)])
def test_gaussian_curvature_of_ellipsoid(a, b, c):
    s = Ellipsoid(a, b, c)
    rng = np.random.default_rng(5)
    alpha = np.stack([rng.uniform(-1.4, 1.4, 20), rng.uniform(-np.pi, np.pi, 20)], axis=-1)
    geo = s.geometry(alpha)
    expected = [_ellipsoid_gaussian_curvature(a, b, c, p) for p in geo.point]
    np.testing.assert_allclose(np.linalg.det(geo.curvature), expected, rtol=1e-10)
    # Convex: K positive definite everywhere.
    assert np.all(np.linalg.eigvalsh(geo.curvature) > 0)


def test_sphere_and_spheroid_are_ellipsoids():
    a = np.array([[0.3, 0.5], [-1.1, 2.0]])
    for s, e in ((Sphere(0.7), Ellipsoid(0.7, 0.7, 0.7)),
                 (Spheroid(1.0, 0.6), Ellipsoid(1.0, 1.0, 0.6))):
        g1, g2 = s.geometry(a), e.geometry(a)
        for f1, f2 in zip(g1, g2, strict=True):
            np.testing.assert_allclose(f1, f2, atol=1e-15)


def test_torus_curvature_sign_outer_and_inner():
    from dexkin.surfaces import Torus

    t = Torus(1.0, 0.3)
    assert np.linalg.det(t.curvature((0.3, 0.5))) > 0  # outer half: elliptic
    assert np.linalg.det(t.curvature((2.5, 0.5))) < 0  # inner half: hyperbolic
    assert abs(np.linalg.det(t.curvature((np.pi / 2, 0.5)))) < 1e-12  # top circle: parabolic


@pytest.mark.parametrize("case", [c for c in CASES if c.name.startswith("rotated")],
                         ids=lambda c: c.name)
def test_rotated_chart_rotates_frame_only(surfaces, case):
    """c'(α) = A c(α) (A = R for a sphere, D R D⁻¹ for an ellipsoid: the same point set), so
    c'_u = A c_u and c'_u × c'_v = cof(A)(c_u × c_v); when A is a rotation the frame turns
    with it and M, K, T are unchanged."""
    s = surfaces[case.name]
    base = s.base
    a = np.array(case.points)
    g, gb = s.geometry(a), base.geometry(a)
    A = s.A
    np.testing.assert_allclose(g.point, gb.point @ A.T, atol=1e-14)
    x = gb.frame[..., :, 0] @ A.T
    z = gb.frame[..., :, 2] @ np.linalg.inv(A)
    np.testing.assert_allclose(g.frame[..., :, 0], x / np.linalg.norm(x, axis=-1)[..., None],
                               atol=1e-14)
    np.testing.assert_allclose(g.frame[..., :, 2], z / np.linalg.norm(z, axis=-1)[..., None],
                               atol=1e-14)
    if np.allclose(A.T @ A, np.eye(3), atol=1e-14):  # the sphere: A = R
        np.testing.assert_allclose(g.frame, s.R @ gb.frame, atol=1e-14)
        np.testing.assert_allclose(g.metric, gb.metric, atol=1e-14)
        np.testing.assert_allclose(g.curvature, gb.curvature, atol=1e-13)
        np.testing.assert_allclose(g.torsion, gb.torsion, atol=1e-13)


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_accessors_agree_with_geometry(surfaces, case):
    s = surfaces[case.name]
    a = np.array(case.points[0])
    geo = s.geometry(a)
    np.testing.assert_array_equal(s.frame(a), geo.frame)
    np.testing.assert_array_equal(s.normal(a), geo.frame[:, 2])
    np.testing.assert_array_equal(s.metric(a), geo.metric)
    np.testing.assert_array_equal(s.curvature(a), geo.curvature)
    np.testing.assert_array_equal(s.torsion(a), geo.torsion)
    g = s.contact_frame_pose(a)
    np.testing.assert_array_equal(g[:3, :3], geo.frame)
    np.testing.assert_array_equal(g[:3, 3], geo.point)
    np.testing.assert_array_equal(g[3], [0, 0, 0, 1])



# --------------------------------------------------------------------------- the check flag
@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_unchecked_geometry_is_the_same_formula(surfaces, case):
    """``geometry(α, check=False)`` (the lean path of the batched grasp kinematics) gives the
    numbers of the validated call to the last bit, over a batch of the case's points."""
    from dexkin.lie import se3
    from dexkin.surfaces.base import frame_pose

    s = surfaces[case.name]
    alpha = np.array([p for c, p in CASE_POINTS if c.name == case.name])
    checked, lean = s.geometry(alpha), s.geometry(alpha, check=False)
    for a, b in zip(checked, lean, strict=True):
        assert a.shape == b.shape and a.tobytes() == b.tobytes()
    assert frame_pose(lean.frame, lean.point).tobytes() == se3.from_rotation_translation(
        lean.frame, lean.point).tobytes()


def test_unchecked_geometry_skips_the_domain_check():
    from dexkin.exceptions import ChartDomainError

    s = Sphere(0.5)
    alpha = np.array([[1.5707963, 0.2], [0.3, 0.1]])  # the first inside the pole's margin
    with pytest.raises(ChartDomainError, match=r"alpha = \[1.5707963, 0.2\] at batch index \(0,\)"):
        s.geometry(alpha)
    geo = s.geometry(alpha, check=False)
    assert np.all(np.isfinite(geo.metric))
    np.testing.assert_allclose(geo.metric[1], s.geometry(alpha[1]).metric, rtol=0, atol=0)


def test_value_types_and_domain_are_importable_from_base():
    """surfaces.base re-exports what moved to surfaces.geometry and surfaces.domain."""
    from dexkin.surfaces import base, domain, geometry

    for name in ("Derivatives", "SurfaceGeometry", "frame_pose", "gauss_frame_geometry"):
        assert getattr(base, name) is getattr(geometry, name) and name in base.__all__
    assert base.ChartDomain is domain.ChartDomain and "ChartDomain" in base.__all__
