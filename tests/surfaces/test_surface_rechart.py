"""Issue 13 item 3: a turned chart (``Surface.rotated``, ``Surface.second_chart``) parametrizes
the same point set as the surface it comes from, on every surface type.

Checked against each shape's implicit equation ``f(p) = 0`` (written here, independent of the
chart code), its outward gradient ∇f, and, where both charts are regular, the chart-change
relations of the Gauss frame, M, K and T (independent of how the new chart computes them):

* the new frame is the old one turned about the shared normal by an angle θ:
  ``[x' y'] = [x y] Q(θ)``;
* ``dc = [x y] M dα = [x' y'] M' dα'`` gives ``M' J = Qᵀ M`` with ``J = ∂α'/∂α`` (finite
  differences of the transition map);
* the shape operator is chart-free: ``K' = Qᵀ K Q`` (so det K, the Gaussian curvature, and
  tr K / 2, the mean curvature, agree);
* the frame's rotation rate about the normal gains θ̇: ``T' M' J = T M + ∇θ``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pytest

from dexkin.exceptions import SurfaceDefinitionError
from dexkin.lie import se3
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

PI = math.pi
#: The turn simulate uses (built the way simulate builds it, not as an exact matrix).
QX = se3.exp(np.array([0, 0, 0, PI / 2, 0, 0]))[:3, :3]
ON_SURFACE_TOL = 1e-12
GEOMETRY_TOL = 1e-9
FD_TOL = 1e-6


def rz(a: float) -> np.ndarray:
    return se3.exp(np.array([0, 0, 0, 0, 0, a]))[:3, :3]


def rx(a: float) -> np.ndarray:
    return se3.exp(np.array([0, 0, 0, a, 0, 0]))[:3, :3]


def random_rotation(seed: int) -> np.ndarray:
    w = np.random.default_rng(seed).normal(size=3)
    return se3.exp(np.concatenate([np.zeros(3), w]))[:3, :3]


# --------------------------------------------------------------------------- implicit shapes
def f_ellipsoid(a: float, b: float, c: float) -> tuple[Callable, Callable]:
    s = np.array([a, b, c])
    return (lambda p: float(np.sum((p / s) ** 2) - 1.0),
            lambda p: 2 * p / s**2)


def f_sphere(r: float) -> tuple[Callable, Callable]:
    return (lambda p: float(np.sqrt(p @ p) - r), lambda p: p / np.sqrt(p @ p))


def f_cylinder(r: float) -> tuple[Callable, Callable]:
    return (lambda p: float(np.hypot(p[0], p[1]) - r),
            lambda p: np.array([p[0], p[1], 0.0]) / np.hypot(p[0], p[1]))


def f_torus(R: float, r: float) -> tuple[Callable, Callable]:
    def f(p):
        return float((np.hypot(p[0], p[1]) - R) ** 2 + p[2] ** 2 - r**2)

    def grad(p):
        rho = np.hypot(p[0], p[1])
        return np.array([2 * (rho - R) * p[0] / rho, 2 * (rho - R) * p[1] / rho, 2 * p[2]])
    return f, grad


F_PLANE = (lambda p: float(p[2]), lambda p: np.array([0.0, 0.0, 1.0]))
F_PARABOLOID = (lambda p: float(p[2] - 0.5 * (p[0] ** 2 + p[1] ** 2)),
                lambda p: np.array([-p[0], -p[1], 1.0]))

POLAR = ChartDomain(u_bounds=(-PI / 2, PI / 2), v_bounds=(-PI, PI), v_periodic=True,
                    singular=True)


def param_sphere() -> Surface:
    return ParametricSurface.from_expressions(
        ["0.7*cos(u)*cos(v)", "-0.7*cos(u)*sin(v)", "0.7*sin(u)"], POLAR, length_scale=0.7)


def param_ellipsoid() -> Surface:
    return ParametricSurface.from_expressions(
        ["1.0*cos(u)*cos(v)", "-0.8*cos(u)*sin(v)", "0.6*sin(u)"], POLAR, length_scale=1.0)


def param_paraboloid() -> Surface:
    return ParametricSurface.from_expressions(["u", "v", "(u**2 + v**2)/2"])


@dataclass
class Shape:
    name: str
    make: Callable[[], Surface]
    implicit: tuple[Callable, Callable]
    turns: list[np.ndarray]  # turns that give another chart of the same surface
    u: tuple[float, float]
    v: tuple[float, float]
    bounded_z: float | None = None


POLAR_UV = ((-1.3, 1.3), (-PI, PI))
SHAPES = [
    Shape("sphere", lambda: Sphere(0.7), f_sphere(0.7), [QX, random_rotation(1)], *POLAR_UV),
    Shape("spheroid", lambda: Spheroid(1.0, 0.6), f_ellipsoid(1.0, 1.0, 0.6),
          [QX, random_rotation(2)], *POLAR_UV),
    Shape("ellipsoid", lambda: Ellipsoid(1.0, 0.8, 0.6), f_ellipsoid(1.0, 0.8, 0.6),
          [QX, random_rotation(3)], *POLAR_UV),
    Shape("plane", lambda: Plane(), F_PLANE, [rz(0.7)], (-3, 3), (-3, 3)),
    Shape("cylinder", lambda: Cylinder(0.4), f_cylinder(0.4), [rz(1.1), rx(PI)],
          (-PI, PI), (-3, 3)),
    Shape("cylinder_finite", lambda: Cylinder(0.4, half_length=1.0), f_cylinder(0.4),
          [rx(PI) @ rz(0.3)], (-PI, PI), (-0.9, 0.9), bounded_z=1.0),
    Shape("torus", lambda: Torus(1.0, 0.3), f_torus(1.0, 0.3), [rz(0.9), rx(PI)],
          (-PI, PI), (-PI, PI)),
    Shape("parametric_sphere", param_sphere, f_sphere(0.7), [QX], *POLAR_UV),
    Shape("parametric_paraboloid", param_paraboloid, F_PARABOLOID, [rz(0.8)], (-1, 1), (-1, 1)),
]
IDS = [s.name for s in SHAPES]


def grid(shape: Shape, n: int = 7) -> np.ndarray:
    u = np.linspace(*shape.u, n)
    v = np.linspace(*shape.v, n + 1)[:-1] if shape.v == (-PI, PI) else np.linspace(*shape.v, n)
    return np.stack(np.meshgrid(u, v, indexing="ij"), axis=-1).reshape(-1, 2)


def turned_charts(shape: Shape) -> list[tuple[str, Surface]]:
    s = shape.make()
    out = [(f"rotated[{i}]", s.rotated(R)) for i, R in enumerate(shape.turns)]
    if len(shape.turns) > 1:
        out.append(("rotated twice", s.rotated(shape.turns[0]).rotated(shape.turns[1])))
    second = s.second_chart()
    if second is not None:
        out.append(("second_chart", second))
    return out


# --------------------------------------------------------------------------- the point set
@pytest.mark.parametrize("shape", SHAPES, ids=IDS)
def test_turned_chart_points_lie_on_the_original_implicit_surface(shape: Shape) -> None:
    f, grad = shape.implicit
    for label, s2 in turned_charts(shape):
        alpha = s2.domain.clamp(grid(shape))
        geo = s2.geometry(alpha)
        for p, z in zip(geo.point, geo.frame[..., :, 2], strict=True):
            assert abs(f(p)) <= ON_SURFACE_TOL, f"{label}: f(c'(α)) = {f(p):.3g} at {p}"
            if shape.bounded_z is not None:
                assert abs(p[2]) <= shape.bounded_z + ON_SURFACE_TOL
            n = grad(p) / np.linalg.norm(grad(p))
            assert z @ n >= 1 - ON_SURFACE_TOL, f"{label}: normal {z} is not outward ({n})"


@pytest.mark.parametrize("shape", SHAPES, ids=IDS)
def test_turned_chart_describes_the_same_geometry(shape: Shape) -> None:
    """Frame, M, K, T of the new chart against the old chart's at the same points."""
    s = shape.make()
    a = s.domain.clamp(grid(shape, 5))
    if s.domain.singular:
        a = a[np.abs(a[:, 0]) <= 1.2]  # away from the old chart's poles (the poor chart there)
    p = s.point(a)
    g1 = s.geometry(a)
    h = 1e-5
    steps = np.array([[h, 0.0], [-h, 0.0], [0.0, h], [0.0, -h]])
    a_fd = a[None] + steps[:, None]  # (4, N, 2)
    for label, s2 in turned_charts(shape):
        a2 = s2.project(p)
        np.testing.assert_allclose(s2.point(a2), p, atol=ON_SURFACE_TOL, err_msg=label)
        g2 = s2.geometry(a2)
        x, y, z = (g1.frame[..., :, i] for i in range(3))
        x2, y2, z2 = (g2.frame[..., :, i] for i in range(3))
        assert np.all(np.einsum("nk,nk->n", z2, z) >= 1 - GEOMETRY_TOL), label
        th = np.arctan2(np.einsum("nk,nk->n", x2, y), np.einsum("nk,nk->n", x2, x))
        Q = np.stack([np.stack([np.cos(th), -np.sin(th)], -1),
                      np.stack([np.sin(th), np.cos(th)], -1)], -2)  # (N, 2, 2)
        Qt = np.swapaxes(Q, -1, -2)
        np.testing.assert_allclose(np.stack([x2, y2], -1), np.stack([x, y], -1) @ Q,
                                   atol=GEOMETRY_TOL, err_msg=label)
        K1, K2 = g1.curvature, g2.curvature
        np.testing.assert_allclose(np.linalg.det(K2), np.linalg.det(K1), rtol=GEOMETRY_TOL,
                                   atol=GEOMETRY_TOL, err_msg=f"{label}: Gaussian curvature")
        np.testing.assert_allclose(np.trace(K2, axis1=-2, axis2=-1) / 2,
                                   np.trace(K1, axis1=-2, axis2=-1) / 2, rtol=GEOMETRY_TOL,
                                   atol=GEOMETRY_TOL, err_msg=f"{label}: mean curvature")
        np.testing.assert_allclose(K2, Qt @ K1 @ Q, atol=GEOMETRY_TOL, err_msg=label)

        # Transition map α ↦ α' and the angle θ(α) by central differences.
        b2 = s2.project(s.point(a_fd))  # (4, N, 2)
        fr1, fr2 = s.frame(a_fd), s2.frame(b2)
        th_fd = np.arctan2(np.einsum("...k,...k->...", fr2[..., :, 0], fr1[..., :, 1]),
                           np.einsum("...k,...k->...", fr2[..., :, 0], fr1[..., :, 0]))
        J = np.stack([_unwrap(b2[0] - b2[1]), _unwrap(b2[2] - b2[3])], axis=-1) / (2 * h)
        dth = np.stack([_unwrap(th_fd[0] - th_fd[1]), _unwrap(th_fd[2] - th_fd[3])],
                       axis=-1) / (2 * h)
        np.testing.assert_allclose(g2.metric @ J, Qt @ g1.metric, atol=FD_TOL, err_msg=label)
        lhs = np.einsum("ni,nij,njk->nk", g2.torsion, g2.metric, J)
        rhs = np.einsum("ni,nij->nj", g1.torsion, g1.metric) + dth
        np.testing.assert_allclose(lhs, rhs, atol=FD_TOL, err_msg=label)


def _unwrap(d: np.ndarray) -> np.ndarray:
    return (d + PI) % (2 * PI) - PI


@pytest.mark.parametrize("shape", [s for s in SHAPES if s.make().domain.singular],
                         ids=[s.name for s in SHAPES if s.make().domain.singular])
def test_second_chart_is_regular_at_the_old_poles(shape: Shape) -> None:
    s = shape.make()
    s2 = s.second_chart()
    assert s2 is not None
    f, _ = shape.implicit
    for u_pole in (PI / 2, -PI / 2):
        pole = s.derivatives(np.array([u_pole, 0.0])).c
        a2 = s2.project(pole)
        assert abs(a2[0]) < 1e-9, f"the old pole {pole} is at {a2} in the second chart"
        np.testing.assert_allclose(s2.point(a2), pole, atol=ON_SURFACE_TOL)
        assert abs(f(s2.point(a2))) <= ON_SURFACE_TOL


def test_nearest_point_is_chart_independent_for_the_turned_ellipsoid() -> None:
    """``project`` of points off the surface: the same nearest point in both charts."""
    e = Ellipsoid(1.0, 0.8, 0.6)
    e2 = e.rotated(QX)
    rng = np.random.default_rng(5)
    q = rng.normal(size=(20, 3))
    q = q[np.abs(q[:, 2]) < 0.8 * np.linalg.norm(q, axis=-1)]  # away from e's poles
    np.testing.assert_allclose(e2.point(e2.project(q)), e.point(e.project(q)), atol=1e-10)


def test_transformed_surface_turns_about_its_own_frame() -> None:
    pose = se3.exp(np.array([0.3, -0.2, 0.5, 0.4, -0.7, 0.2]))
    e = Ellipsoid(1.0, 0.8, 0.6)
    moved = e.transformed(pose)
    f, _ = f_ellipsoid(1.0, 0.8, 0.6)
    for s2 in (moved.rotated(QX), moved.second_chart()):
        assert s2 is not None
        for p in s2.point(grid(SHAPES[2])):
            q = pose[:3, :3].T @ (p - pose[:3, 3])
            assert abs(f(q)) <= ON_SURFACE_TOL


# --------------------------------------------------------------------------- refusals
@pytest.mark.parametrize("make", [Plane, lambda: Cylinder(0.4), lambda: Torus(1.0, 0.3),
                                  param_ellipsoid, param_paraboloid],
                         ids=["plane", "cylinder", "torus", "parametric_ellipsoid",
                              "parametric_paraboloid"])
def test_rotated_refuses_a_turn_that_would_move_the_body(make) -> None:
    """The quarter turn about x is no symmetry of these: rotating them would give another
    body, so ``rotated`` refuses (it used to return ``R c(α)``)."""
    s = make()
    with pytest.raises(SurfaceDefinitionError, match=r"not a symmetry.*transformed"):
        s.rotated(QX)


def test_second_chart_exists_only_where_it_is_needed() -> None:
    assert Plane().second_chart() is None
    assert Cylinder(0.4).second_chart() is None
    assert Torus(1.0, 0.3).second_chart() is None
    assert param_paraboloid().second_chart() is None
    # A singular parametric chart with no known second chart: none (simulate then stops at the
    # pole with a domain event instead of moving the contact onto another body).
    assert param_ellipsoid().second_chart() is None
