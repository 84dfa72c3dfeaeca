"""Shared cases and independent finite-difference geometry for the surfaces tests.

Everything here is computed from the chart ``c(α)`` alone (``surface.point``), never from the
library's derivatives or geometry, so that comparisons against ``surface.geometry`` can fail.

Definitions (general, non-orthogonal chart; see ``dexkin.surfaces.base``):
    x = c_u/‖c_u‖, z = c_u × c_v/‖c_u × c_v‖, y = z × x,
    M = [x y]ᵀ [c_u c_v], K = [x y]ᵀ [z_u z_v] M⁻¹, T = yᵀ [x_u x_v] M⁻¹.

Steps: fourth-order central differences, truncation ~h⁴ and rounding ~eps/h per level.  With
h = 1e-3 for the first level (chart → frame) and 1e-3 for the second (frame → its partials) the
error is ~1e-10 relative, far below the 1e-6 the tests ask for.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from dexkin.surfaces import (
    ChartDomain,
    Cylinder,
    Ellipsoid,
    ParametricSurface,
    Plane,
    Sphere,
    Spheroid,
    Surface,
    Torus,
)

H_FIRST = 1e-3
H_SECOND = 1e-3
H_CHART_SECOND = 1e-2

E_U = np.array([1.0, 0.0])
E_V = np.array([0.0, 1.0])


# --------------------------------------------------------------------------- finite differences
def central(f: Callable[[float], np.ndarray], h: float) -> np.ndarray:
    """Fourth-order central first difference of ``f`` at 0."""
    return (-f(2 * h) + 8 * f(h) - 8 * f(-h) + f(-2 * h)) / (12 * h)


def central2(f: Callable[[float], np.ndarray], h: float) -> np.ndarray:
    """Fourth-order central second difference of ``f`` at 0."""
    return (-f(2 * h) + 16 * f(h) - 30 * f(0.0) + 16 * f(-h) - f(-2 * h)) / (12 * h * h)


def fd_first(point: Callable, alpha: np.ndarray, h: float = H_FIRST) -> tuple[np.ndarray, ...]:
    """c_u, c_v by central differences of the chart."""
    a = np.asarray(alpha, dtype=float)
    c_u = central(lambda s: point(a + s * E_U), h)
    c_v = central(lambda s: point(a + s * E_V), h)
    return c_u, c_v


def fd_second(point: Callable, alpha: np.ndarray,
              h: float = H_CHART_SECOND) -> tuple[np.ndarray, ...]:
    """c_uu, c_uv, c_vv by central differences of the chart."""
    a = np.asarray(alpha, dtype=float)
    c_uu = central2(lambda s: point(a + s * E_U), h)
    c_vv = central2(lambda s: point(a + s * E_V), h)
    c_uv = central(lambda s: central(lambda t: point(a + s * E_U + t * E_V), h), h)
    return c_uu, c_uv, c_vv


def fd_frame(point: Callable, alpha: np.ndarray, h: float = H_FIRST) -> np.ndarray:
    """Gauss frame (3, 3), columns x, y, z, from FD partials of the chart."""
    c_u, c_v = fd_first(point, alpha, h)
    x = c_u / np.linalg.norm(c_u)
    n = np.cross(c_u, c_v)
    z = n / np.linalg.norm(n)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=-1)


@dataclass
class FDGeometry:
    point: np.ndarray
    c_u: np.ndarray
    c_v: np.ndarray
    frame: np.ndarray
    metric: np.ndarray
    curvature: np.ndarray
    torsion: np.ndarray


def fd_geometry(point: Callable, alpha: np.ndarray, h1: float = H_FIRST,
                h2: float = H_SECOND) -> FDGeometry:
    """Frame, M, K (not symmetrised), T from the chart alone."""
    a = np.asarray(alpha, dtype=float)
    c_u, c_v = fd_first(point, a, h1)
    frame = fd_frame(point, a, h1)
    y = frame[:, 1]
    xy = frame[:, :2]
    M = xy.T @ np.stack([c_u, c_v], axis=-1)
    F_u = central(lambda s: fd_frame(point, a + s * E_U, h1), h2)
    F_v = central(lambda s: fd_frame(point, a + s * E_V, h1), h2)
    Minv = np.linalg.inv(M)
    K = xy.T @ np.stack([F_u[:, 2], F_v[:, 2]], axis=-1) @ Minv
    T = y @ np.stack([F_u[:, 0], F_v[:, 0]], axis=-1) @ Minv
    return FDGeometry(point(a), c_u, c_v, frame, M, K, T)


# --------------------------------------------------------------------------- rotations
def vee(W: np.ndarray) -> np.ndarray:
    """(3, 3) skew matrix -> (3,) vector (W = hat(w))."""
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' formula, written out here so the tests do not depend on dexkin.lie."""
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    Kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * Kx + (1 - math.cos(angle)) * Kx @ Kx


def fixed_rotation(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rotation(rng.normal(size=3), rng.uniform(0.5, 2.5))


# --------------------------------------------------------------------------- charts
def elementwise(fn: Callable[[float], float], a: object) -> np.ndarray:
    """Apply a ``math`` function element by element.

    ``tolist()`` turns complex entries into Python complex numbers, on which ``math.cos``
    raises TypeError: the chart below rejects complex input, as intended.
    """
    arr = np.asarray(a)
    return np.array([fn(t) for t in arr.ravel().tolist()], dtype=np.float64).reshape(arr.shape)


SPHERE_DOMAIN = ChartDomain(u_bounds=(-math.pi / 2, math.pi / 2), v_bounds=(-math.pi, math.pi),
                            v_periodic=True, singular=True)

#: A non-orthogonal curved chart (c_u · c_v ≠ 0, K ≠ 0, T ≠ 0).
CURVED_EXPRESSIONS = ("u + 0.3*v", "v", "0.2*u**2 + 0.1*u*v - 0.15*v**2")


def curved_numpy(u, v):
    return (u + 0.3 * v, v, 0.2 * u**2 + 0.1 * u * v - 0.15 * v**2)


def sphere_chart_numpy(rho: float):
    def chart(u, v):
        return (rho * np.cos(u) * np.cos(v), -rho * np.cos(u) * np.sin(v), rho * np.sin(u))
    return chart


def sphere_chart_math(rho: float):
    """The sphere chart written with math.cos/math.sin: rejects complex input."""
    def chart(u, v):
        cu, su = elementwise(math.cos, u), elementwise(math.sin, u)
        cv, sv = elementwise(math.cos, v), elementwise(math.sin, v)
        return (rho * cu * cv, -rho * cu * sv, rho * su)
    return chart


def wavy_math(u, v):
    """A non-orthogonal wavy chart with math functions (rejects complex input)."""
    u, v = np.asarray(u), np.asarray(v)
    bump = 0.2 * elementwise(math.cos, 2 * u) * elementwise(math.sin, v)
    return (u + 0.3 * v, v, bump + 0.1 * u * v)


def real_part_chart(u, v):
    """Curved chart that silently drops imaginary parts (np.real everywhere)."""
    u, v = np.real(u), np.real(v)
    return curved_numpy(u, v)


# --------------------------------------------------------------------------- cases
@dataclass
class Case:
    """A surface with test points and a sampler of points well inside its domain."""

    name: str
    make: Callable[[], Surface]
    points: list[tuple[float, float]]
    u_range: tuple[float, float]
    v_range: tuple[float, float]
    orthogonal: bool
    closed_about_origin: bool = False
    tol: float = 1e-8
    differentiation: str | None = None

    def sample(self, rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
        u = rng.uniform(*self.u_range, size=shape)
        v = rng.uniform(*self.v_range, size=shape)
        return np.stack([u, v], axis=-1)


PI = math.pi

CASES: list[Case] = [
    Case("sphere", lambda: Sphere(0.7), [(0.3, 0.5), (-1.2, 2.8), (1.4, -3.0), (0.0, 0.0)],
         (-1.4, 1.4), (-PI, PI), orthogonal=True, closed_about_origin=True),
    Case("plane", lambda: Plane(), [(0.3, -0.7), (5.0, 2.0)], (-3, 3), (-3, 3), orthogonal=True),
    Case("cylinder", lambda: Cylinder(0.4), [(0.3, 0.5), (3.0, -2.0), (-2.0, 7.0)],
         (-PI, PI), (-3, 3), orthogonal=True),
    Case("cylinder_finite", lambda: Cylinder(0.4, half_length=1.0), [(0.3, 0.5), (-1.0, -0.8)],
         (-PI, PI), (-0.9, 0.9), orthogonal=True),
    Case("spheroid", lambda: Spheroid(1.0, 0.6), [(0.4, 0.7), (-1.0, 2.0), (1.3, -0.3)],
         (-1.4, 1.4), (-PI, PI), orthogonal=True, closed_about_origin=True),
    Case("ellipsoid", lambda: Ellipsoid(1.0, 0.8, 0.6),
         [(0.4, 0.7), (-0.9, 2.2), (1.2, -2.5), (-0.3, -0.4)],
         (-1.4, 1.4), (-PI, PI), orthogonal=False, closed_about_origin=True),
    Case("torus_outer", lambda: Torus(1.0, 0.3), [(0.3, 0.5), (-1.0, 2.0), (0.0, -2.5)],
         (-1.4, 1.4), (-PI, PI), orthogonal=True),
    Case("torus_inner", lambda: Torus(1.0, 0.3), [(2.5, -1.0), (-2.2, 0.4), (PI, 1.0)],
         (1.8, 4.4), (-PI, PI), orthogonal=True),
    Case("rotated_sphere", lambda: Sphere(0.7).rotated(fixed_rotation(1)),
         [(0.3, 0.5), (-1.2, 2.8)], (-1.4, 1.4), (-PI, PI), orthogonal=True,
         closed_about_origin=True),
    Case("rotated_ellipsoid", lambda: Ellipsoid(1.0, 0.8, 0.6).rotated(fixed_rotation(2)),
         [(0.4, 0.7), (-0.9, 2.2)], (-1.4, 1.4), (-PI, PI), orthogonal=False,
         closed_about_origin=True),
    Case("param_sphere_complex", lambda: ParametricSurface(sphere_chart_numpy(0.7), SPHERE_DOMAIN,
                                                           length_scale=0.7),
         [(0.3, 0.5), (-1.2, 2.8)], (-1.4, 1.4), (-PI, PI), orthogonal=True,
         closed_about_origin=True, differentiation="complex-step"),
    Case("param_curved_complex", lambda: ParametricSurface(curved_numpy),
         [(0.3, -0.2), (-0.6, 0.5), (0.0, 0.0)], (-0.8, 0.8), (-0.8, 0.8), orthogonal=False,
         differentiation="complex-step"),
    Case("param_curved_symbolic", lambda: ParametricSurface.from_expressions(CURVED_EXPRESSIONS),
         [(0.3, -0.2), (-0.6, 0.5)], (-0.8, 0.8), (-0.8, 0.8), orthogonal=False,
         differentiation="symbolic"),
    Case("param_sphere_fd", lambda: ParametricSurface(sphere_chart_math(0.7), SPHERE_DOMAIN,
                                                      length_scale=0.7),
         [(0.3, 0.5), (-1.2, 2.8)], (-1.4, 1.4), (-PI, PI), orthogonal=True,
         closed_about_origin=True, tol=1e-6, differentiation="finite-difference"),
    Case("param_wavy_fd", lambda: ParametricSurface(wavy_math),
         [(0.3, -0.2), (-0.6, 0.5)], (-0.8, 0.8), (-0.8, 0.8), orthogonal=False, tol=1e-6,
         differentiation="finite-difference"),
    Case("param_curved_realpart_fd", lambda: ParametricSurface(real_part_chart),
         [(0.3, -0.2)], (-0.8, 0.8), (-0.8, 0.8), orthogonal=False, tol=1e-6,
         differentiation="finite-difference"),
]

CASE_IDS = [c.name for c in CASES]

#: (case, point) pairs for parametrising per-point tests.
CASE_POINTS = [(c, p) for c in CASES for p in c.points]
CASE_POINT_IDS = [f"{c.name}-{p[0]:g},{p[1]:g}" for c, p in CASE_POINTS]


def periodic_diff(surface: Surface, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a − b with periodic coordinates of ``surface``'s domain reduced to (−period/2, period/2]."""
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    dom = surface.domain
    for k, bounds, per in ((0, dom.u_bounds, dom.u_periodic), (1, dom.v_bounds, dom.v_periodic)):
        if per:
            period = bounds[1] - bounds[0]
            d[..., k] = d[..., k] - period * np.round(d[..., k] / period)
    return d
