"""ParametricSurface: the three differentiation routes, reference charts, malformed definitions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexkin.exceptions import ChartDomainError, SurfaceDefinitionError
from dexkin.surfaces import ChartDomain, ParametricSurface, Sphere

from .surface_testkit import (
    CURVED_EXPRESSIONS,
    SPHERE_DOMAIN,
    curved_numpy,
    elementwise,
    fd_geometry,
    real_part_chart,
    sphere_chart_math,
    sphere_chart_numpy,
)

sympy = pytest.importorskip("sympy")

ALPHAS_SPHERE = [(0.3, 0.5), (-1.2, 2.8), (1.0, -2.0)]
ALPHAS_LOCAL = [(0.3, -0.2), (-0.6, 0.5), (0.7, 0.7)]


def _assert_geometry_close(g1, g2, atol):
    for name in ("point", "frame", "metric", "curvature", "torsion"):
        np.testing.assert_allclose(getattr(g1, name), getattr(g2, name), rtol=0, atol=atol,
                                   err_msg=name)


# --------------------------------------------------------------------------- differentiation
def test_numpy_callable_uses_complex_step():
    s = ParametricSurface(curved_numpy)
    s.geometry((0.1, 0.2))
    assert s.differentiation == "complex-step"


def test_expressions_are_symbolic():
    s = ParametricSurface.from_expressions(CURVED_EXPRESSIONS)
    assert s.differentiation == "symbolic"
    u, v = sympy.symbols("u v")
    s2 = ParametricSurface.from_expressions([u + 0.3 * v, v, 0.2 * u**2 + 0.1 * u * v
                                             - 0.15 * v**2])
    assert s2.differentiation == "symbolic"
    a = np.array(ALPHAS_LOCAL)
    _assert_geometry_close(s.geometry(a), s2.geometry(a), 1e-15)


def test_mixed_strings_numbers_and_sympy():
    u = sympy.Symbol("u")
    s = ParametricSurface.from_expressions([u, "v", 0])
    geo = s.geometry((0.3, -0.4))
    np.testing.assert_allclose(geo.point, [0.3, -0.4, 0.0])
    np.testing.assert_allclose(geo.metric, np.eye(2))
    np.testing.assert_allclose(geo.curvature, 0.0)


def test_custom_symbol_names():
    s = ParametricSurface.from_expressions(["s + 0.3*t", "t", "0.2*s**2 + 0.1*s*t - 0.15*t**2"],
                                           symbols=("s", "t"))
    ref = ParametricSurface.from_expressions(CURVED_EXPRESSIONS)
    a = np.array(ALPHAS_LOCAL)
    _assert_geometry_close(s.geometry(a), ref.geometry(a), 1e-15)


def test_math_callable_rejecting_complex_falls_back_to_finite_differences():
    chart = sphere_chart_math(0.7)
    with pytest.raises(TypeError):  # the chart does reject complex input ...
        chart(np.array([0.1 + 1e-30j]), np.array([0.2]))
    np.testing.assert_allclose(np.stack(chart(np.array([[0.1, 0.2]]), np.array([[0.3, 0.4]])),
                                        axis=-1).shape, (1, 2, 3))  # ... and works on arrays
    s = ParametricSurface(chart, SPHERE_DOMAIN, length_scale=0.7)
    ref = Sphere(0.7)
    for a in ALPHAS_SPHERE:
        _assert_geometry_close(s.geometry(a), ref.geometry(a), 1e-6)
    assert s.differentiation == "finite-difference"


def test_real_part_chart_falls_back_to_finite_differences():
    s = ParametricSurface(real_part_chart)
    ref = ParametricSurface.from_expressions(CURVED_EXPRESSIONS)
    for a in ALPHAS_LOCAL:
        _assert_geometry_close(s.geometry(a), ref.geometry(a), 1e-6)
    assert s.differentiation == "finite-difference"


@pytest.mark.parametrize("route", ["complex-step", "symbolic", "finite-difference"])
def test_sphere_chart_reproduces_sphere(route):
    if route == "complex-step":
        s = ParametricSurface(sphere_chart_numpy(0.7), SPHERE_DOMAIN, length_scale=0.7)
        atol = 1e-9
    elif route == "symbolic":
        s = ParametricSurface.from_expressions(
            ["0.7*cos(u)*cos(v)", "-0.7*cos(u)*sin(v)", "0.7*sin(u)"], SPHERE_DOMAIN,
            length_scale=0.7)
        atol = 1e-12
    else:
        s = ParametricSurface(sphere_chart_math(0.7), SPHERE_DOMAIN, length_scale=0.7)
        atol = 1e-6
    ref = Sphere(0.7)
    a = np.array(ALPHAS_SPHERE)
    _assert_geometry_close(s.geometry(a), ref.geometry(a), atol)
    assert s.differentiation == route
    # Derivatives, too.
    for d1, d2 in zip(s.derivatives(a), ref.derivatives(a), strict=True):
        np.testing.assert_allclose(d1, d2, atol=atol)


@pytest.mark.parametrize("route", ["complex-step", "symbolic", "finite-difference"])
def test_sheared_plane(route):
    """c = (u + 0.5 v, v, 0): c_u = e₁, c_v = (0.5, 1, 0), so x = e₁, z = e₃, y = e₂ and
    M = [x y]ᵀ[c_u c_v] = [[1, 0.5], [0, 1]]; flat, so K = 0 and T = 0."""
    if route == "complex-step":
        s = ParametricSurface(lambda u, v: (u + 0.5 * v, v, 0 * u))
    elif route == "symbolic":
        s = ParametricSurface.from_expressions(["u + 0.5*v", "v", "0"])
    else:
        s = ParametricSurface(lambda u, v: (u + 0.5 * v, v, 0 * elementwise(math.cos, u)))
    rng = np.random.default_rng(21)
    a = rng.uniform(-3, 3, size=(4, 2))
    geo = s.geometry(a)
    assert s.differentiation == route
    np.testing.assert_allclose(geo.metric, np.broadcast_to([[1.0, 0.5], [0.0, 1.0]], (4, 2, 2)),
                               atol=1e-12)
    np.testing.assert_allclose(geo.frame, np.broadcast_to(np.eye(3), (4, 3, 3)), atol=1e-12)
    np.testing.assert_allclose(geo.curvature, 0.0, atol=1e-9)
    np.testing.assert_allclose(geo.torsion, 0.0, atol=1e-9)
    np.testing.assert_allclose(geo.point, np.stack([a[:, 0] + 0.5 * a[:, 1], a[:, 1], 0 * a[:, 0]],
                                                   axis=-1), atol=1e-14)


@pytest.mark.parametrize("route", ["complex-step", "symbolic", "finite-difference"])
def test_curved_non_orthogonal_chart_against_finite_differences(route):
    if route == "complex-step":
        s, tol = ParametricSurface(curved_numpy), 1e-8
    elif route == "symbolic":
        s, tol = ParametricSurface.from_expressions(CURVED_EXPRESSIONS), 1e-8
    else:
        s, tol = ParametricSurface(real_part_chart), 1e-6
    for a in ALPHAS_LOCAL:
        fd = fd_geometry(s.point, np.array(a))
        geo = s.geometry(a)
        assert abs(geo.metric[0, 1]) > 1e-3
        np.testing.assert_allclose(geo.frame, fd.frame, atol=tol)
        np.testing.assert_allclose(geo.metric, fd.metric, atol=tol)
        np.testing.assert_allclose(geo.curvature, fd.curvature, atol=tol)
        np.testing.assert_allclose(geo.torsion, fd.torsion, atol=tol)
    assert s.differentiation == route


def test_callable_returning_array_of_shape_3():
    s = ParametricSurface(lambda u, v: np.stack(curved_numpy(u, v), axis=-1))
    ref = ParametricSurface(curved_numpy)
    a = np.array(ALPHAS_LOCAL)
    _assert_geometry_close(s.geometry(a), ref.geometry(a), 1e-14)


def test_callable_returning_constant_coordinate_broadcasts():
    s = ParametricSurface(lambda u, v: (u, v, 0.0))
    geo = s.geometry(np.zeros((3, 2, 2)))
    assert geo.point.shape == (3, 2, 3)
    np.testing.assert_allclose(geo.metric, np.broadcast_to(np.eye(2), (3, 2, 2, 2)))


def test_degenerate_chart_raises_instead_of_nan():
    s = ParametricSurface(lambda u, v: (u, u, 0 * v))  # c_v = 0 everywhere
    with pytest.raises(ChartDomainError, match="singular"):
        s.geometry((0.1, 0.2))
    s = ParametricSurface.from_expressions(["u**2", "v", "0"])  # c_u = 0 at u = 0
    with pytest.raises(ChartDomainError, match="singular"):
        s.geometry((0.0, 0.2))
    assert np.all(np.isfinite(s.geometry((0.5, 0.2)).curvature))


def test_parametric_domain_is_enforced():
    dom = ChartDomain(u_bounds=(-1.0, 1.0), v_bounds=(0.0, 2.0))
    s = ParametricSurface.from_expressions(CURVED_EXPRESSIONS, dom)
    s.geometry((0.5, 1.0))
    with pytest.raises(ChartDomainError, match=r"-1 ≤ u ≤ 1, 0 ≤ v ≤ 2"):
        s.geometry((1.5, 1.0))


# --------------------------------------------------------------------------- malformed input
@pytest.mark.parametrize(
    ("expressions", "match"),
    [
        (["u", "v"], r"need 3 expressions .* got 2"),
        (["u", "v", "0", "1"], r"need 3 expressions .* got 4"),
        (["u", "v", "w*u"], r"may only use .*\['w'\]"),
        (["u", "v", "x + y"], r"may only use .*\['x', 'y'\]"),
        (["u +* v", "v", "0"], r"cannot parse"),
        (["u", "v", "(u"], r"cannot parse"),
    ],
)
def test_bad_expressions(expressions, match):
    with pytest.raises(SurfaceDefinitionError, match=match):
        ParametricSurface.from_expressions(expressions)


@pytest.mark.parametrize(
    "expressions",
    [["u", "v", "f(u)"], ["u", "v", "u > v"], ["u", "v", "I*u"]],
    ids=["undefined-function", "relation", "complex-valued"],
)
def test_malformed_expressions_raise_surface_definition_error(expressions):
    """Regression: expressions that parse but are not real chart coordinates escape validation.
    "f(u)" (an undefined function) raises SymPy's PrintMethodNotImplementedError from
    lambdify; "u > v" raises AttributeError ('StrictGreaterThan' object has no attribute
    'diff') after a SymPyDeprecationWarning; "I*u" is accepted, and its imaginary part is later
    dropped with a ComplexWarning (geometry of the plane z = 0).  STYLE.md §4 asks for a
    DexkinError at the public boundary; from_expressions should raise SurfaceDefinitionError."""
    with pytest.raises(SurfaceDefinitionError):
        ParametricSurface.from_expressions(expressions)


def test_callable_returning_two_coordinates():
    s = ParametricSurface(lambda u, v: (u, v))
    with pytest.raises(SurfaceDefinitionError, match="must return 3 coordinates; got 2"):
        s.geometry((0.1, 0.2))


def test_callable_returning_wrong_array_shape():
    s = ParametricSurface(lambda u, v: np.stack([u, v], axis=-1))
    with pytest.raises(SurfaceDefinitionError, match=r"shape \(\.\.\., 3\); got shape \(2,\)"):
        s.geometry((0.1, 0.2))


@pytest.mark.parametrize("func", [3, "u, v, 0", None, (np.sin, np.cos, np.tan)])
def test_non_callable(func):
    with pytest.raises(SurfaceDefinitionError, match="func must be callable"):
        ParametricSurface(func)


@pytest.mark.parametrize("length_scale", [0.0, -1.0, math.nan, "big"])
def test_bad_length_scale(length_scale):
    with pytest.raises(SurfaceDefinitionError, match="length_scale must be a positive number"):
        ParametricSurface(curved_numpy, length_scale=length_scale)


def _v_only_math_cylinder(u, v):
    """Cylinder of radius 0.4, axis along u (the z axis), with math.cos/math.sin on v.

    c = (0.4 cos v, −0.4 sin v, u): rejects complex v (math.sin raises TypeError), accepts
    complex u.  c_u × c_v points away from the axis.
    """
    return (0.4 * elementwise(math.cos, v), -0.4 * elementwise(math.sin, v), u)


def test_chart_rejecting_complex_only_in_v_falls_back():
    """Regression: ParametricSurface._supports_complex once probed complex input in u only
    (``self._eval(u + 1j*h, v)``).  A chart that rejects complex input only through its
    v-dependence passes the probe, the complex-step path is taken, and the v-derivative then
    raises ``TypeError: must be real number, not complex`` out of geometry() instead of falling
    back to finite differences as the module docstring promises ("If func rejects complex input
    it falls back to fourth-order real central differences")."""
    s = ParametricSurface(_v_only_math_cylinder, length_scale=0.4)
    a = np.array([0.1, 0.2])
    geo = s.geometry(a)  # raises TypeError in dexkin 0.1.0
    assert s.differentiation == "finite-difference"
    np.testing.assert_allclose(geo.metric, np.diag([1.0, 0.4]), atol=1e-9)
    np.testing.assert_allclose(geo.curvature, np.diag([0.0, 1 / 0.4]), atol=1e-6)
    np.testing.assert_allclose(geo.torsion, [0.0, 0.0], atol=1e-6)
    fd = fd_geometry(s.point, a)
    np.testing.assert_allclose(geo.curvature, fd.curvature, atol=1e-6)


def test_chart_rejecting_complex_only_in_u_falls_back():
    """The mirror image of the test above, which works: the probe does perturb u."""
    s = ParametricSurface(lambda u, v: (0.4 * elementwise(math.cos, u),
                                        0.4 * elementwise(math.sin, u), v), length_scale=0.4)
    geo = s.geometry((0.2, 0.1))
    assert s.differentiation == "finite-difference"
    np.testing.assert_allclose(geo.metric, np.diag([0.4, 1.0]), atol=1e-9)
    np.testing.assert_allclose(geo.curvature, np.diag([1 / 0.4, 0.0]), atol=1e-6)


def test_sympy_symbols_with_assumptions_are_accepted():
    """Regression: symbols named u, v but created with assumptions (``real=True``, the usual SymPy
    idiom) are rejected with the self-contradictory message "chart expressions may only use
    ('u', 'v'); found ['u', 'v']".  from_expressions compares symbols by identity (name *and*
    assumptions) with the plain ``sympy.symbols(("u", "v"))`` it creates."""
    u, v = sympy.symbols("u v", real=True)
    s = ParametricSurface.from_expressions([u + 0.3 * v, v, 0.2 * u**2 + 0.1 * u * v
                                            - 0.15 * v**2])
    ref = ParametricSurface.from_expressions(CURVED_EXPRESSIONS)
    a = np.array(ALPHAS_LOCAL)
    _assert_geometry_close(s.geometry(a), ref.geometry(a), 1e-14)
