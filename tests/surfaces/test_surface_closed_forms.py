"""Reference values: the closed forms of docs/references.md §1 (M, K, T), and a symbolic route.

Sphere, plane, cylinder, spheroid and torus are checked against the table to 1e-12.  The
triaxial ellipsoid (non-orthogonal chart, not in the table) and a non-orthogonal curved chart are
checked against the general definitions evaluated symbolically with SymPy, independently of the
library's own formulas.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexkin.surfaces import Cylinder, Ellipsoid, ParametricSurface, Plane, Sphere, Spheroid, Torus

from .surface_testkit import CURVED_EXPRESSIONS

ATOL = 1e-12


def _points(rng, n, u_range, v_range):
    return np.stack([rng.uniform(*u_range, n), rng.uniform(*v_range, n)], axis=-1)


def _check(surface, alpha, M_exp, K_exp, T_exp):
    geo = surface.geometry(alpha)
    np.testing.assert_allclose(geo.metric, M_exp, rtol=0, atol=ATOL)
    np.testing.assert_allclose(geo.curvature, K_exp, rtol=0, atol=ATOL)
    np.testing.assert_allclose(geo.torsion, T_exp, rtol=0, atol=ATOL)
    return geo


def _diag(a, b):
    a, b = np.broadcast_arrays(a, b)
    out = np.zeros(a.shape + (2, 2))
    out[..., 0, 0] = a
    out[..., 1, 1] = b
    return out


def _row(a, b):
    return np.stack(np.broadcast_arrays(a, b), axis=-1)


def test_sphere_closed_form():
    rho = 0.7
    alpha = _points(np.random.default_rng(1), 8, (-1.4, 1.4), (-math.pi, math.pi))
    u, v = alpha[:, 0], alpha[:, 1]
    geo = _check(Sphere(rho), alpha, _diag(rho, rho * np.cos(u)), _diag(1 / rho + 0 * u, 1 / rho),
                 _row(0 * u, -np.tan(u) / rho))
    c = rho * np.stack([np.cos(u) * np.cos(v), -np.cos(u) * np.sin(v), np.sin(u)], axis=-1)
    np.testing.assert_allclose(geo.point, c, atol=ATOL)
    # Normalised Gauss frame of the orthogonal chart: x = c_u/ρ, y = c_v/(ρ cos u), z = c/ρ.
    x = np.stack([-np.sin(u) * np.cos(v), np.sin(u) * np.sin(v), np.cos(u)], axis=-1)
    y = np.stack([-np.sin(v), -np.cos(v), 0 * u], axis=-1)
    np.testing.assert_allclose(geo.frame[..., 0], x, atol=ATOL)
    np.testing.assert_allclose(geo.frame[..., 1], y, atol=ATOL)
    np.testing.assert_allclose(geo.frame[..., 2], c / rho, atol=ATOL)


def test_plane_closed_form():
    alpha = _points(np.random.default_rng(2), 6, (-5, 5), (-5, 5))
    n = len(alpha)
    geo = _check(Plane(), alpha, np.broadcast_to(np.eye(2), (n, 2, 2)), np.zeros((n, 2, 2)),
                 np.zeros((n, 2)))
    np.testing.assert_allclose(geo.frame, np.broadcast_to(np.eye(3), (n, 3, 3)), atol=ATOL)
    np.testing.assert_allclose(geo.point[:, :2], alpha, atol=ATOL)
    np.testing.assert_allclose(geo.point[:, 2], 0.0, atol=ATOL)


@pytest.mark.parametrize("half_length", [None, 1.0])
def test_cylinder_closed_form(half_length):
    r = 0.4
    lim = 3.0 if half_length is None else 0.99
    alpha = _points(np.random.default_rng(3), 6, (-math.pi, math.pi), (-lim, lim))
    u, v = alpha[:, 0], alpha[:, 1]
    geo = _check(Cylinder(r, half_length=half_length), alpha, _diag(r + 0 * u, 1),
                 _diag(1 / r + 0 * u, 0), np.zeros((len(u), 2)))
    np.testing.assert_allclose(
        geo.point, np.stack([r * np.cos(u), r * np.sin(u), v], axis=-1), atol=ATOL)
    # Normal points away from the axis.
    np.testing.assert_allclose(
        geo.frame[..., 2], np.stack([np.cos(u), np.sin(u), 0 * u], axis=-1), atol=ATOL)


@pytest.mark.parametrize(("a", "c"), [(1.0, 0.6), (0.5, 1.2)])
def test_spheroid_closed_form(a, c):
    alpha = _points(np.random.default_rng(4), 8, (-1.4, 1.4), (-math.pi, math.pi))
    u = alpha[:, 0]
    w = np.sqrt(a**2 * np.sin(u) ** 2 + c**2 * np.cos(u) ** 2)
    _check(Spheroid(a, c), alpha, _diag(w, a * np.cos(u)),
           _diag(a * c / w**3, c / (a * w)), _row(0 * u, -np.tan(u) / w))


@pytest.mark.parametrize(("u_range", "label"), [((-1.5, 1.5), "outer"), ((1.7, 4.6), "inner")])
def test_torus_closed_form(u_range, label):
    R, r = 1.0, 0.3
    alpha = _points(np.random.default_rng(5), 8, u_range, (-math.pi, math.pi))
    u = alpha[:, 0]
    w = R + r * np.cos(u)
    _check(Torus(R, r), alpha, _diag(r + 0 * u, w), _diag(1 / r + 0 * u, np.cos(u) / w),
           _row(0 * u, -np.sin(u) / w))
    if label == "inner":
        assert np.all(np.cos(u) < 0)


def test_closed_forms_at_hand_picked_points():
    """A few exact values, written out by hand."""
    s = Sphere(2.0)
    _check(s, (math.pi / 4, 0.3), np.diag([2.0, math.sqrt(2)]), np.eye(2) / 2, [0.0, -0.5])
    t = Torus(1.0, 0.3)
    _check(t, (0.0, 1.0), np.diag([0.3, 1.3]), np.diag([1 / 0.3, 1 / 1.3]), [0.0, 0.0])
    _check(t, (math.pi, 1.0), np.diag([0.3, 0.7]), np.diag([1 / 0.3, -1 / 0.7]), [0.0, 0.0])
    _check(t, (math.pi / 2, 1.0), np.diag([0.3, 1.0]), np.diag([1 / 0.3, 0.0]), [0.0, -1.0])
    sp = Spheroid(1.0, 0.6)  # at the equator w = c, K = diag(a/c², 1/a)
    _check(sp, (0.0, 2.0), np.diag([0.6, 1.0]), np.diag([1 / 0.36, 1.0]), [0.0, 0.0])


# --------------------------------------------------------------------------- symbolic route
def _symbolic_geometry(exprs):
    """(M, K, T) of a chart from the general definitions, with SymPy's exact partials.

    SymPy differentiates the normalised x and z; the 2×2 algebra is then done numerically (a
    symbolic inverse of M would make the expressions, and the test, needlessly slow).
    """
    sp = pytest.importorskip("sympy")
    u, v = sp.symbols("u v", real=True)
    c = sp.Matrix(exprs(u, v, sp))
    c_u, c_v = c.diff(u), c.diff(v)
    x = c_u / sp.sqrt(c_u.dot(c_u))
    n = c_u.cross(c_v)
    z = n / sp.sqrt(n.dot(n))
    parts = sp.lambdify((u, v), [c_u, c_v, x, z, x.diff(u), x.diff(v), z.diff(u), z.diff(v)],
                        modules="numpy", cse=True)

    def geometry(uu, vv):
        cu, cv, xx, zz, xu, xv, zu, zv = (np.array(p, dtype=float).ravel() for p in parts(uu, vv))
        yy = np.cross(zz, xx)
        XY = np.stack([xx, yy], axis=-1)
        M = XY.T @ np.stack([cu, cv], axis=-1)
        Minv = np.linalg.inv(M)
        K = XY.T @ np.stack([zu, zv], axis=-1) @ Minv
        T = yy @ np.stack([xu, xv], axis=-1) @ Minv
        return M, K, T

    return geometry


def _ellipsoid_exprs(a, b, c):
    def exprs(u, v, sp):
        return [a * sp.cos(u) * sp.cos(v), -b * sp.cos(u) * sp.sin(v), c * sp.sin(u)]
    return exprs


def test_ellipsoid_against_symbolic_definitions():
    f = _symbolic_geometry(_ellipsoid_exprs(1.0, 0.8, 0.6))
    s = Ellipsoid(1.0, 0.8, 0.6)
    rng = np.random.default_rng(6)
    for alpha in _points(rng, 6, (-1.4, 1.4), (-math.pi, math.pi)):
        M, K, T = f(*alpha)
        geo = s.geometry(alpha)
        assert abs(M[1, 0]) < 1e-14
        np.testing.assert_allclose(geo.metric, M, atol=1e-12)
        np.testing.assert_allclose(geo.curvature, K, atol=1e-11)
        np.testing.assert_allclose(geo.torsion, T.ravel(), atol=1e-11)


def test_curved_chart_against_symbolic_definitions():
    import sympy

    def exprs(u, v, sp):
        return [sympy.sympify(e, locals={"u": u, "v": v}) for e in CURVED_EXPRESSIONS]

    f = _symbolic_geometry(exprs)
    surfaces = [ParametricSurface.from_expressions(CURVED_EXPRESSIONS),
                ParametricSurface(lambda u, v: (u + 0.3 * v, v,
                                                0.2 * u**2 + 0.1 * u * v - 0.15 * v**2))]
    rng = np.random.default_rng(7)
    for alpha in _points(rng, 5, (-0.8, 0.8), (-0.8, 0.8)):
        M, K, T = f(*alpha)
        assert abs(M[0, 1]) > 1e-3  # genuinely non-orthogonal
        for s in surfaces:
            geo = s.geometry(alpha)
            np.testing.assert_allclose(geo.metric, M, atol=1e-12)
            np.testing.assert_allclose(geo.curvature, K, atol=1e-10)
            np.testing.assert_allclose(geo.torsion, T.ravel(), atol=1e-10)
