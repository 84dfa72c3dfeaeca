"""Tests of dexkin.lie.se3: hat/vee, exp/log, inverse, composition, adjoints, velocities.

Twists are ordered (v, ω) (linear part first).  Independent references: scipy.linalg.expm and
logm of the 4x4 hat matrix, numpy.linalg.inv, scipy.spatial.transform.Rotation, central finite
differences and textbook screw motions.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from scipy.linalg import expm, logm
from scipy.spatial.transform import Rotation

from dexkin.exceptions import InvalidRotationError, ShapeError
from dexkin.lie import se3

BATCH_SHAPES = [(), (1,), (3, 2)]

# Rotation angles of the twists: both sides of SMALL_ANGLE = 1e-2, regular, near π.
ANGLES = [0.0, 1e-9, 1e-5, 5e-4, 2e-3, 9e-3, 1.1e-2, 0.05, 0.5, 1.0, 2.0, 3.0,
          np.pi - 1e-4, np.pi - 1e-7]


def skew(w: np.ndarray) -> np.ndarray:
    """Skew matrix built here, independently of dexkin."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def twist_matrix(xi: np.ndarray) -> np.ndarray:
    """[[ω^, v], [0, 0]] for ξ = (v, ω), built here, independently of dexkin."""
    X = np.zeros((4, 4))
    X[:3, :3] = skew(xi[3:])
    X[:3, 3] = xi[:3]
    return X


def random_twists(rng: np.random.Generator, n: int, theta: float | None = None) -> np.ndarray:
    v = rng.normal(size=(n, 3))
    w = rng.normal(size=(n, 3))
    if theta is not None:
        w = theta * w / np.linalg.norm(w, axis=-1, keepdims=True)
    return np.concatenate([v, w], axis=-1)


def random_transforms(rng: np.random.Generator, n: int) -> np.ndarray:
    g = np.zeros((n, 4, 4))
    g[:, :3, :3] = Rotation.random(n, random_state=rng.integers(1 << 31)).as_matrix()
    g[:, :3, 3] = rng.normal(size=(n, 3)) * 2.0
    g[:, 3, 3] = 1.0
    return g


def expm_batch(xi: np.ndarray) -> np.ndarray:
    return np.stack([expm(twist_matrix(x)) for x in np.reshape(xi, (-1, 6))]).reshape(
        (*np.shape(xi)[:-1], 4, 4)
    )


# --------------------------------------------------------------------------- hat / vee


def test_hat_reference_value():
    expected = np.array(
        [[0.0, -6.0, 5.0, 1.0], [6.0, 0.0, -4.0, 2.0], [-5.0, 4.0, 0.0, 3.0], [0.0, 0.0, 0.0, 0.0]]
    )
    np.testing.assert_array_equal(se3.hat([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]), expected)


def test_hat_matches_independent_construction():
    rng = np.random.default_rng(100)
    for xi in rng.normal(size=(20, 6)):
        np.testing.assert_array_equal(se3.hat(xi), twist_matrix(xi))


def test_hat_vee_round_trips():
    rng = np.random.default_rng(101)
    xi = rng.normal(size=(50, 6))
    np.testing.assert_allclose(se3.vee(se3.hat(xi)), xi, rtol=0, atol=1e-15)
    X = np.stack([twist_matrix(x) for x in rng.normal(size=(50, 6))])
    np.testing.assert_allclose(se3.hat(se3.vee(X)), X, rtol=0, atol=1e-15)


def test_hat_acts_on_homogeneous_points():
    rng = np.random.default_rng(102)
    xi = rng.normal(size=6)
    p = rng.normal(size=3)
    got = se3.hat(xi) @ np.append(p, 1.0)
    np.testing.assert_allclose(got[:3], np.cross(xi[3:], p) + xi[:3], rtol=0, atol=1e-15)
    assert got[3] == 0.0


# --------------------------------------------------------------------------- exp


@pytest.mark.parametrize("theta", [*ANGLES, np.pi, 4.0, 7.0])
def test_exp_matches_expm(theta):
    rng = np.random.default_rng(103)
    xi = random_twists(rng, 10, theta)
    np.testing.assert_allclose(se3.exp(xi), expm_batch(xi), rtol=0, atol=1e-12)


def test_exp_of_pure_translation():
    v = np.array([1.0, -2.0, 0.5])
    expected = np.eye(4)
    expected[:3, 3] = v
    np.testing.assert_allclose(se3.exp(np.concatenate([v, np.zeros(3)])), expected, rtol=0,
                               atol=1e-15)


def test_exp_of_pure_rotation_matches_scipy():
    rng = np.random.default_rng(104)
    w = rng.normal(size=(20, 3))
    g = se3.exp(np.concatenate([np.zeros((20, 3)), w], axis=-1))
    np.testing.assert_allclose(g[:, :3, :3], Rotation.from_rotvec(w).as_matrix(), rtol=0,
                               atol=1e-14)
    np.testing.assert_allclose(g[:, :3, 3], 0.0, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(g[:, 3], np.broadcast_to([0.0, 0.0, 0.0, 1.0], (20, 4)))


@pytest.mark.parametrize("theta", [1e-4, 0.7, 2.5, np.pi])
def test_exp_of_screw_motion_textbook(theta):
    # Murray-Li-Sastry (2.36): the screw with unit axis ω through q and pitch h has twist
    # ξ = (−ω × q + h ω, ω); exp(ξ^ θ) = [[R, (I − R) q + h θ ω], [0, 1]].
    rng = np.random.default_rng(105)
    w = rng.normal(size=3)
    w /= np.linalg.norm(w)
    q = rng.normal(size=3)
    h = 0.3
    xi = np.concatenate([-np.cross(w, q) + h * w, w]) * theta
    R = Rotation.from_rotvec(theta * w).as_matrix()
    expected = np.eye(4)
    expected[:3, :3] = R
    expected[:3, 3] = (np.eye(3) - R) @ q + h * theta * w
    np.testing.assert_allclose(se3.exp(xi), expected, rtol=0, atol=1e-13)


# --------------------------------------------------------------------------- log


# log uses so3.left_jacobian_inverse: the small angles check its series/closed-form switch.
@pytest.mark.parametrize("theta", ANGLES)
def test_log_round_trip(theta):
    rng = np.random.default_rng(106)
    xi = random_twists(rng, 20, theta)
    g = expm_batch(xi)
    got = se3.log(g)
    assert got.shape == (20, 6)
    np.testing.assert_allclose(got, xi, rtol=0, atol=1e-12)
    np.testing.assert_allclose(expm_batch(got), g, rtol=0, atol=1e-12)
    assert np.all(np.linalg.norm(got[:, 3:], axis=-1) <= np.pi * (1 + 1e-15))


def test_log_matches_scipy_logm():
    rng = np.random.default_rng(107)
    for xi in random_twists(rng, 20, 1.3):
        g = expm(twist_matrix(xi))
        X = np.real(logm(g))
        np.testing.assert_allclose(se3.log(g), [*X[:3, 3], X[2, 1], X[0, 2], X[1, 0]],
                                   rtol=0, atol=1e-10)


def test_log_of_half_turn_transforms():
    rng = np.random.default_rng(108)
    for R in (np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])):
        g = np.eye(4)
        g[:3, :3] = R
        g[:3, 3] = rng.normal(size=3)
        xi = se3.log(g)
        np.testing.assert_allclose(np.linalg.norm(xi[3:]), np.pi, rtol=0, atol=1e-15)
        np.testing.assert_allclose(expm(twist_matrix(xi)), g, rtol=0, atol=1e-12)


def test_log_of_identity_is_zero():
    np.testing.assert_array_equal(se3.log(np.eye(4)), np.zeros(6))


# --------------------------------------------------------------------------- group operations


def test_inverse_matches_numpy_inv():
    rng = np.random.default_rng(109)
    g = random_transforms(rng, 30)
    inv = se3.inverse(g)
    np.testing.assert_allclose(inv, np.linalg.inv(g), rtol=0, atol=1e-13)
    np.testing.assert_allclose(inv @ g, np.broadcast_to(np.eye(4), g.shape), rtol=0, atol=1e-14)


def test_compose_is_matrix_product_and_associative():
    rng = np.random.default_rng(110)
    a, b, c = (random_transforms(rng, 10) for _ in range(3))
    np.testing.assert_allclose(se3.compose(a, b), np.einsum("nij,njk->nik", a, b), rtol=0,
                               atol=1e-14)
    left = se3.compose(se3.compose(a, b), c)
    right = se3.compose(a, se3.compose(b, c))
    np.testing.assert_allclose(left, right, rtol=0, atol=1e-13)


def test_compose_with_inverse_is_identity():
    rng = np.random.default_rng(111)
    g = random_transforms(rng, 10)
    eye = np.broadcast_to(np.eye(4), g.shape)
    np.testing.assert_allclose(se3.compose(g, se3.inverse(g)), eye, rtol=0, atol=1e-14)
    np.testing.assert_allclose(se3.compose(se3.inverse(g), g), eye, rtol=0, atol=1e-14)


def test_compose_broadcasts_batch_axes():
    rng = np.random.default_rng(112)
    a = random_transforms(rng, 3).reshape(3, 1, 4, 4)
    b = random_transforms(rng, 2)
    out = se3.compose(a, b)
    assert out.shape == (3, 2, 4, 4)
    for i, j in np.ndindex(3, 2):
        np.testing.assert_allclose(out[i, j], a[i, 0] @ b[j], rtol=0, atol=1e-15)
    np.testing.assert_allclose(se3.compose(np.eye(4), b), b, rtol=0, atol=0)


def test_transform_points_matches_homogeneous_product():
    rng = np.random.default_rng(113)
    g = random_transforms(rng, 15)
    p = rng.normal(size=(15, 3))
    expected = np.einsum("nij,nj->ni", g, np.concatenate([p, np.ones((15, 1))], axis=-1))[:, :3]
    np.testing.assert_allclose(se3.transform_points(g, p), expected, rtol=0, atol=1e-14)


def test_transform_points_broadcasts():
    rng = np.random.default_rng(114)
    g = random_transforms(rng, 1)[0]
    p = rng.normal(size=(3, 2, 3))
    out = se3.transform_points(g, p)
    assert out.shape == (3, 2, 3)
    for idx in np.ndindex(3, 2):
        np.testing.assert_allclose(out[idx], g[:3, :3] @ p[idx] + g[:3, 3], rtol=0, atol=1e-15)


def test_from_rotation_translation_and_accessors():
    rng = np.random.default_rng(115)
    R = Rotation.random(5, random_state=116).as_matrix()
    p = rng.normal(size=(5, 3))
    g = se3.from_rotation_translation(R, p)
    assert g.shape == (5, 4, 4)
    np.testing.assert_array_equal(g[:, :3, :3], R)
    np.testing.assert_array_equal(g[:, :3, 3], p)
    np.testing.assert_array_equal(g[:, 3], np.broadcast_to([0.0, 0.0, 0.0, 1.0], (5, 4)))
    np.testing.assert_array_equal(se3.rotation(g), R)
    np.testing.assert_array_equal(se3.translation(g), p)


def test_from_rotation_translation_broadcasts():
    rng = np.random.default_rng(117)
    R = Rotation.random(2, random_state=118).as_matrix().reshape(2, 1, 3, 3)
    p = rng.normal(size=(4, 3))
    g = se3.from_rotation_translation(R, p)
    assert g.shape == (2, 4, 4, 4)
    for i, j in np.ndindex(2, 4):
        np.testing.assert_array_equal(g[i, j, :3, :3], R[i, 0])
        np.testing.assert_array_equal(g[i, j, :3, 3], p[j])
        np.testing.assert_array_equal(g[i, j, 3], [0.0, 0.0, 0.0, 1.0])
    # A single rotation with a (3, 2) batch of translations.
    g2 = se3.from_rotation_translation(R[0, 0], rng.normal(size=(3, 2, 3)))
    assert g2.shape == (3, 2, 4, 4)
    np.testing.assert_array_equal(g2[..., :3, :3], np.broadcast_to(R[0, 0], (3, 2, 3, 3)))


def test_check_transform_accepts_transforms():
    g = random_transforms(np.random.default_rng(119), 4)
    np.testing.assert_array_equal(se3.check_transform(g), g)


@pytest.mark.parametrize(
    ("modify", "pattern"),
    [
        (lambda g: g.__setitem__((3, 0), 0.5),
         r"g must be a homogeneous transform with last row \(0, 0, 0, 1\)"
         r".*got \[0\.5, 0\.0, 0\.0, 1\.0\]"),
        (lambda g: g.__setitem__((3, 3), 2.0), r"last row \(0, 0, 0, 1\)"),
        (lambda g: g.__setitem__((slice(0, 3), slice(0, 3)), 2.0 * np.eye(3)),
         r"g\[\.\.\., :3, :3\] must be a rotation matrix"),
        (lambda g: g.__setitem__((slice(0, 3), slice(0, 3)), np.diag([1.0, 1.0, -1.0])),
         r"g\[\.\.\., :3, :3\] must be a rotation matrix.*det = -1"),
    ],
)
def test_check_transform_rejects_non_transforms(modify, pattern):
    g = np.eye(4)
    modify(g)
    with pytest.raises(InvalidRotationError, match=pattern):
        se3.check_transform(g)


def test_check_transform_names_the_batch_index():
    g = np.broadcast_to(np.eye(4), (3, 4, 4)).copy()
    g[1, 3, 2] = 1.0
    with pytest.raises(InvalidRotationError, match=r"at batch index \(1,\)"):
        se3.check_transform(g)


# --------------------------------------------------------------------------- adjoints


def test_adjoint_conjugates_twists():
    rng = np.random.default_rng(120)
    g = random_transforms(rng, 20)
    xi = rng.normal(size=(20, 6))
    Ad = se3.adjoint(g)
    assert Ad.shape == (20, 6, 6)
    for gi, Adi, xii in zip(g, Ad, xi, strict=True):
        expected = gi @ twist_matrix(xii) @ np.linalg.inv(gi)
        np.testing.assert_allclose(twist_matrix(Adi @ xii), expected, rtol=0, atol=1e-13)
        # Ad_g ξ is the twist of the conjugated one-parameter subgroup.
        np.testing.assert_allclose(expm(twist_matrix(Adi @ xii)),
                                   gi @ expm(twist_matrix(xii)) @ np.linalg.inv(gi),
                                   rtol=0, atol=1e-11)


def test_adjoint_reference_value():
    g = np.eye(4)
    g[:3, 3] = [1.0, 2.0, 3.0]  # pure translation: Ad = [[I, p^], [0, I]]
    expected = np.eye(6)
    expected[:3, 3:] = skew(np.array([1.0, 2.0, 3.0]))
    np.testing.assert_array_equal(se3.adjoint(g), expected)


def test_adjoint_is_a_homomorphism():
    rng = np.random.default_rng(121)
    a = random_transforms(rng, 20)
    b = random_transforms(rng, 20)
    np.testing.assert_allclose(se3.adjoint(a @ b), se3.adjoint(a) @ se3.adjoint(b), rtol=0,
                               atol=1e-13)


def test_adjoint_of_inverse_is_inverse_of_adjoint():
    rng = np.random.default_rng(122)
    g = random_transforms(rng, 20)
    np.testing.assert_allclose(se3.adjoint(np.linalg.inv(g)), np.linalg.inv(se3.adjoint(g)),
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(se3.adjoint(se3.inverse(g)), np.linalg.inv(se3.adjoint(g)),
                               rtol=0, atol=1e-12)


def test_adjoint_of_identity_is_identity():
    np.testing.assert_array_equal(se3.adjoint(np.eye(4)), np.eye(6))


def test_small_adjoint_is_the_lie_bracket():
    rng = np.random.default_rng(123)
    xi = rng.normal(size=(20, 6))
    eta = rng.normal(size=(20, 6))
    got = np.einsum("nij,nj->ni", se3.ad(xi), eta)
    for g, x, e in zip(got, xi, eta, strict=True):
        X, E = twist_matrix(x), twist_matrix(e)
        np.testing.assert_allclose(twist_matrix(g), X @ E - E @ X, rtol=0, atol=1e-13)


def test_small_adjoint_is_derivative_of_adjoint():
    # d/dt Ad(exp(t ξ)) at t = 0 equals ad(ξ), by central differences with scipy's expm.
    rng = np.random.default_rng(124)
    h = 1e-6
    for xi in rng.normal(size=(5, 6)):
        fd = (se3.adjoint(expm(h * twist_matrix(xi))) - se3.adjoint(expm(-h * twist_matrix(xi))))
        np.testing.assert_allclose(fd / (2 * h), se3.ad(xi), rtol=0, atol=1e-8)


def test_small_adjoint_reference_value():
    xi = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    expected = np.zeros((6, 6))
    expected[:3, :3] = expected[3:, 3:] = skew(xi[3:])
    expected[:3, 3:] = skew(xi[:3])
    np.testing.assert_array_equal(se3.ad(xi), expected)


# --------------------------------------------------------------------------- velocities


def test_body_and_spatial_velocity_of_right_perturbed_curve():
    # g(t) = g0 exp(t ξ): body velocity ξ, spatial velocity Ad_{g0} ξ at t = 0.
    rng = np.random.default_rng(125)
    h = 1e-6
    g0 = random_transforms(rng, 10)
    xi = rng.normal(size=(10, 6))
    for g, x in zip(g0, xi, strict=True):
        g_dot = (g @ expm(h * twist_matrix(x)) - g @ expm(-h * twist_matrix(x))) / (2 * h)
        np.testing.assert_allclose(se3.body_velocity(g, g_dot), x, rtol=0, atol=1e-8)
        expected_spatial = se3.vee(g @ twist_matrix(x) @ np.linalg.inv(g))
        np.testing.assert_allclose(se3.spatial_velocity(g, g_dot), expected_spatial, rtol=0,
                                   atol=1e-8)
        np.testing.assert_allclose(se3.spatial_velocity(g, g_dot), se3.adjoint(g) @ x, rtol=0,
                                   atol=1e-8)


def test_spatial_velocity_of_left_perturbed_curve():
    # g(t) = exp(t ξ) g0: spatial velocity ξ, body velocity Ad_{g0}⁻¹ ξ.
    rng = np.random.default_rng(126)
    h = 1e-6
    for g, x in zip(random_transforms(rng, 10), rng.normal(size=(10, 6)), strict=True):
        g_dot = (expm(h * twist_matrix(x)) @ g - expm(-h * twist_matrix(x)) @ g) / (2 * h)
        np.testing.assert_allclose(se3.spatial_velocity(g, g_dot), x, rtol=0, atol=1e-8)
        np.testing.assert_allclose(se3.body_velocity(g, g_dot),
                                   np.linalg.solve(se3.adjoint(g), x), rtol=0, atol=1e-8)


def test_velocities_batched():
    rng = np.random.default_rng(127)
    h = 1e-6
    g = random_transforms(rng, 6).reshape(3, 2, 4, 4)
    xi = rng.normal(size=(3, 2, 6))
    g_dot = (g @ expm_batch(h * xi) - g @ expm_batch(-h * xi)) / (2 * h)
    np.testing.assert_allclose(se3.body_velocity(g, g_dot), xi, rtol=0, atol=1e-8)
    spatial = np.einsum("...ij,...j->...i", se3.adjoint(g), xi)
    np.testing.assert_allclose(se3.spatial_velocity(g, g_dot), spatial, rtol=0, atol=1e-8)


# --------------------------------------------------------------------------- batch shapes


def _inputs(kind: str, batch: tuple[int, ...], rng: np.random.Generator) -> np.ndarray:
    n = math.prod(batch)
    if kind == "twist":
        x = rng.normal(size=(n, 6))
    elif kind == "mat4":
        x = rng.normal(size=(n, 4, 4))
    elif kind == "transform":
        x = random_transforms(rng, n)
    elif kind == "rot":
        x = Rotation.random(n, random_state=rng.integers(1 << 31)).as_matrix()
    elif kind == "vec3":
        x = rng.normal(size=(n, 3))
    else:  # pragma: no cover
        raise AssertionError(kind)
    return x.reshape(*batch, *x.shape[1:])


BATCHED_FUNCTIONS = [
    (se3.hat, ("twist",), (4, 4)),
    (se3.vee, ("mat4",), (6,)),
    (se3.exp, ("twist",), (4, 4)),
    (se3.log, ("transform",), (6,)),
    (se3.inverse, ("transform",), (4, 4)),
    (se3.adjoint, ("transform",), (6, 6)),
    (se3.ad, ("twist",), (6, 6)),
    (se3.rotation, ("transform",), (3, 3)),
    (se3.translation, ("transform",), (3,)),
    (se3.check_transform, ("transform",), (4, 4)),
    (se3.compose, ("transform", "transform"), (4, 4)),
    (se3.transform_points, ("transform", "vec3"), (3,)),
    (se3.from_rotation_translation, ("rot", "vec3"), (4, 4)),
    (se3.body_velocity, ("transform", "mat4"), (6,)),
    (se3.spatial_velocity, ("transform", "mat4"), (6,)),
]


@pytest.mark.parametrize("batch", BATCH_SHAPES, ids=str)
@pytest.mark.parametrize(("func", "kinds", "core"), BATCHED_FUNCTIONS,
                         ids=[f.__name__ for f, _, _ in BATCHED_FUNCTIONS])
def test_batch_shapes_match_elementwise(func, kinds, core, batch):
    rng = np.random.default_rng(128)
    args = [_inputs(k, batch, rng) for k in kinds]
    out = func(*args)
    assert isinstance(out, np.ndarray)
    assert out.dtype == np.float64
    assert out.shape == (*batch, *core)
    for idx in np.ndindex(*batch):
        np.testing.assert_allclose(out[idx], func(*(a[idx] for a in args)), rtol=0, atol=1e-14)


# --------------------------------------------------------------------------- malformed input


def shape_msg(name: str, core: str, got: str | None = None) -> str:
    """Regex for as_float_array's message: "<name> must have shape (..., <core>); got ..."."""
    msg = f"{name} must have shape (..., {core})"
    return re.escape(msg if got is None else f"{msg}; got shape {got}")


@pytest.mark.parametrize(
    ("func", "args", "pattern"),
    [
        (se3.exp, (np.zeros((2, 3, 4)),), shape_msg("xi", "6", "(2, 3, 4)")),
        (se3.exp, (np.zeros(3),), shape_msg("xi", "6", "(3,)")),
        (se3.hat, (np.zeros(5),), shape_msg("xi", "6", "(5,)")),
        (se3.vee, (np.zeros((3, 3)),), shape_msg("xi_hat", "4, 4", "(3, 3)")),
        (se3.log, (np.eye(3),), shape_msg("g", "4, 4", "(3, 3)")),
        (se3.inverse, (np.zeros((4, 3)),), shape_msg("g", "4, 4", "(4, 3)")),
        (se3.adjoint, (np.zeros(16),), shape_msg("g", "4, 4", "(16,)")),
        (se3.ad, (np.zeros((2, 3)),), shape_msg("xi", "6", "(2, 3)")),
        (se3.rotation, (np.eye(3),), shape_msg("g", "4, 4")),
        (se3.translation, (np.eye(3),), shape_msg("g", "4, 4")),
        (se3.check_transform, (np.eye(3),), shape_msg("g", "4, 4")),
        (se3.compose, (np.eye(4), np.eye(3)), shape_msg("g_bc", "4, 4")),
        (se3.compose, (np.eye(3), np.eye(4)), shape_msg("g_ab", "4, 4")),
        (se3.transform_points, (np.eye(4), np.zeros(4)), shape_msg("p_b", "3", "(4,)")),
        (se3.from_rotation_translation, (np.eye(3), np.zeros(2)), shape_msg("p", "3", "(2,)")),
        (se3.from_rotation_translation, (np.eye(4), np.zeros(3)), shape_msg("R", "3, 3")),
        (se3.body_velocity, (np.eye(4), np.zeros((3, 3))), shape_msg("g_dot", "4, 4")),
        (se3.spatial_velocity, (np.eye(3), np.zeros((4, 4))), shape_msg("g", "4, 4")),
    ],
)
def test_wrong_trailing_shape_raises_shape_error(func, args, pattern):
    with pytest.raises(ShapeError, match=pattern):
        func(*args)


@pytest.mark.parametrize(
    ("func", "args", "pattern"),
    [
        (se3.exp, ([0.0, 0.0, np.nan, 0.0, 0.0, 0.0],), r"xi must be finite"),
        (se3.hat, (np.array([[0.0] * 6, [np.inf] * 6]),), r"xi must be finite.*\(1,\)"),
        (se3.log, (np.full((4, 4), np.nan),), r"g must be finite"),
        (se3.inverse, (np.full((4, 4), np.inf),), r"g must be finite"),
        (se3.adjoint, (np.full((4, 4), np.nan),), r"g must be finite"),
        (se3.transform_points, (np.eye(4), [np.nan, 0.0, 0.0]), r"p_b must be finite"),
        (se3.body_velocity, (np.eye(4), np.full((4, 4), np.nan)), r"g_dot must be finite"),
    ],
)
def test_non_finite_input_raises_shape_error(func, args, pattern):
    with pytest.raises(ShapeError, match=pattern):
        func(*args)


# Batches that do not broadcast raise ShapeError naming both shapes, not numpy's ValueError.
@pytest.mark.parametrize(
    ("func", "args"),
    [
        (se3.compose, (np.zeros((2, 4, 4)), np.zeros((3, 4, 4)))),
        (se3.from_rotation_translation, (np.zeros((2, 3, 3)), np.zeros((3, 3)))),
        (se3.transform_points, (np.zeros((2, 4, 4)), np.zeros((3, 3)))),
    ],
    ids=["compose", "from_rotation_translation", "transform_points"],
)
def test_non_broadcastable_batches_raise_shape_error(func, args):
    with pytest.raises(ShapeError, match=r"broadcast"):
        func(*args)
