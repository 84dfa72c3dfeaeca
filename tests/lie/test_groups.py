"""Tests of the frozen value types dexkin.lie.SO3 and dexkin.lie.SE3.

Group axioms (identity, inverse, associativity), the action on points, factories/accessors
against scipy, immutability, validation, batch shapes and broadcasting.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from dexkin.exceptions import InvalidQuaternionError, InvalidRotationError, ShapeError
from dexkin.lie import SE3, SO3

BATCH_SHAPES = [(), (1,), (3, 2)]


def random_rotations(seed: int, batch: tuple[int, ...]) -> np.ndarray:
    R = Rotation.random(math.prod(batch), random_state=seed).as_matrix()
    return R.reshape(*batch, 3, 3)


def random_transforms(seed: int, batch: tuple[int, ...]) -> np.ndarray:
    rng = np.random.default_rng(seed)
    g = np.zeros((*batch, 4, 4))
    g[..., :3, :3] = random_rotations(seed, batch)
    g[..., :3, 3] = rng.normal(size=(*batch, 3))
    g[..., 3, 3] = 1.0
    return g


def twist_matrix(xi: np.ndarray) -> np.ndarray:
    v, w = xi[:3], xi[3:]
    return np.array(
        [[0.0, -w[2], w[1], v[0]], [w[2], 0.0, -w[0], v[1]], [-w[1], w[0], 0.0, v[2]],
         [0.0, 0.0, 0.0, 0.0]]
    )


# --------------------------------------------------------------------------- SO3 axioms


@pytest.mark.parametrize("batch", BATCH_SHAPES, ids=str)
def test_so3_identity(batch):
    R = SO3.from_matrix(random_rotations(200, batch))
    eye = SO3.identity(batch)
    assert eye.batch_shape == batch
    np.testing.assert_array_equal(eye.matrix, np.broadcast_to(np.eye(3), (*batch, 3, 3)))
    np.testing.assert_allclose((eye @ R).matrix, R.matrix, rtol=0, atol=0)
    np.testing.assert_allclose((R @ SO3.identity()).matrix, R.matrix, rtol=0, atol=0)


@pytest.mark.parametrize("batch", BATCH_SHAPES, ids=str)
def test_so3_inverse(batch):
    R = SO3.from_matrix(random_rotations(201, batch))
    eye = np.broadcast_to(np.eye(3), (*batch, 3, 3))
    np.testing.assert_allclose((R @ R.inverse()).matrix, eye, rtol=0, atol=1e-15)
    np.testing.assert_allclose((R.inverse() @ R).matrix, eye, rtol=0, atol=1e-15)
    np.testing.assert_allclose(R.inverse().matrix, np.linalg.inv(R.matrix), rtol=0, atol=1e-14)


def test_so3_associativity_and_composition_is_matrix_product():
    a, b, c = (SO3.from_matrix(random_rotations(s, (10,))) for s in (202, 203, 204))
    np.testing.assert_allclose(((a @ b) @ c).matrix, (a @ (b @ c)).matrix, rtol=0, atol=1e-15)
    np.testing.assert_allclose((a @ b).matrix, np.einsum("nij,njk->nik", a.matrix, b.matrix),
                               rtol=0, atol=1e-15)


def test_so3_acts_on_points_like_scipy_apply():
    rotations = Rotation.random(20, random_state=205)
    p = np.random.default_rng(206).normal(size=(20, 3))
    R = SO3.from_matrix(rotations.as_matrix())
    np.testing.assert_allclose(R @ p, rotations.apply(p), rtol=0, atol=1e-14)
    # Action of a composition is composition of actions.
    S = SO3.from_matrix(Rotation.random(20, random_state=207).as_matrix())
    np.testing.assert_allclose((R @ S) @ p, R @ (S @ p), rtol=0, atol=1e-14)


def test_so3_points_broadcast():
    R = SO3.from_matrix(random_rotations(208, (3, 1)))
    p = np.random.default_rng(209).normal(size=(2, 3))
    out = R @ p
    assert out.shape == (3, 2, 3)
    for i, j in np.ndindex(3, 2):
        np.testing.assert_allclose(out[i, j], R.matrix[i, 0] @ p[j], rtol=0, atol=1e-15)


# --------------------------------------------------------------------------- SO3 factories


def test_so3_exp_and_log_match_scipy():
    rotations = Rotation.random(50, random_state=210)
    R = SO3.exp(rotations.as_rotvec())
    np.testing.assert_allclose(R.matrix, rotations.as_matrix(), rtol=0, atol=1e-14)
    np.testing.assert_allclose(R.log(), rotations.as_rotvec(), rtol=0, atol=1e-12)


def test_so3_quaternions_match_scipy():
    rotations = Rotation.random(50, random_state=211)
    xyzw = rotations.as_quat()
    q = np.concatenate([xyzw[:, 3:], xyzw[:, :3]], axis=-1)  # (w, x, y, z)
    R = SO3.from_quaternion(q)
    np.testing.assert_allclose(R.matrix, rotations.as_matrix(), rtol=0, atol=1e-14)
    got = R.as_quaternion()
    assert np.all(got[:, 0] >= 0)
    np.testing.assert_allclose(got, np.where(q[:, :1] < 0, -q, q), rtol=0, atol=1e-14)


def test_so3_from_quaternion_rejects_non_unit():
    with pytest.raises(InvalidQuaternionError, match=r"unit quaternion.*‖q‖ = 2"):
        SO3.from_quaternion([0.0, 2.0, 0.0, 0.0])


def test_so3_as_matrix_is_a_writable_copy():
    R = SO3.from_matrix(random_rotations(212, ()))
    m = R.as_matrix()
    m[0, 0] = 5.0
    assert R.matrix[0, 0] != 5.0


def test_so3_repr_states_batch_shape():
    assert repr(SO3.identity((3, 2))) == "SO3(batch_shape=(3, 2))"


# --------------------------------------------------------------------------- SO3 immutability


def test_so3_is_frozen():
    R = SO3.identity()
    with pytest.raises(dataclasses.FrozenInstanceError):
        R.matrix = np.eye(3)  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        R.matrix[0, 0] = 2.0


def test_so3_does_not_alias_its_input():
    m = random_rotations(213, ())
    R = SO3.from_matrix(m)
    expected = m.copy()
    m[:] = np.eye(3)
    np.testing.assert_array_equal(R.matrix, expected)


# --------------------------------------------------------------------------- SO3 validation


@pytest.mark.parametrize(
    ("matrix", "pattern"),
    [
        (2.0 * np.eye(3), r"matrix must be a rotation matrix.*max\|RᵀR − I\| = 3, det = 8"),
        (np.diag([1.0, 1.0, -1.0]), r"matrix must be a rotation matrix.*det = -1"),
        (np.ones((3, 3)), r"matrix must be a rotation matrix"),
        (np.stack([np.eye(3), np.diag([-1.0, 1.0, 1.0])]), r"at batch index \(1,\).*det = -1"),
    ],
)
def test_so3_from_matrix_rejects_non_rotations(matrix, pattern):
    with pytest.raises(InvalidRotationError, match=pattern):
        SO3.from_matrix(matrix)


@pytest.mark.parametrize(
    ("matrix", "pattern"),
    [
        (np.eye(4), r"matrix must have shape \(\.\.\., 3, 3\); got shape \(4, 4\)"),
        (np.full((3, 3), np.nan), r"matrix must be finite"),
    ],
)
def test_so3_from_matrix_rejects_malformed(matrix, pattern):
    with pytest.raises(ShapeError, match=pattern):
        SO3.from_matrix(matrix)


# SO3 @ points validates its operand like SE3 @ points does.
def test_so3_matmul_wrong_point_shape_raises_shape_error():
    with pytest.raises(ShapeError, match=r"must have shape \(\.\.\., 3\)"):
        SO3.identity() @ np.zeros(4)


def test_so3_matmul_nan_point_raises_shape_error():
    with pytest.raises(ShapeError, match=r"must be finite"):
        SO3.identity() @ np.array([np.nan, 0.0, 0.0])


# --------------------------------------------------------------------------- SE3 axioms


@pytest.mark.parametrize("batch", BATCH_SHAPES, ids=str)
def test_se3_identity(batch):
    g = SE3.from_matrix(random_transforms(220, batch))
    eye = SE3.identity(batch)
    assert eye.batch_shape == batch
    np.testing.assert_array_equal(eye.matrix, np.broadcast_to(np.eye(4), (*batch, 4, 4)))
    np.testing.assert_allclose((eye @ g).matrix, g.matrix, rtol=0, atol=0)
    np.testing.assert_allclose((g @ SE3.identity()).matrix, g.matrix, rtol=0, atol=0)


@pytest.mark.parametrize("batch", BATCH_SHAPES, ids=str)
def test_se3_inverse(batch):
    g = SE3.from_matrix(random_transforms(221, batch))
    eye = np.broadcast_to(np.eye(4), (*batch, 4, 4))
    np.testing.assert_allclose((g @ g.inverse()).matrix, eye, rtol=0, atol=1e-14)
    np.testing.assert_allclose((g.inverse() @ g).matrix, eye, rtol=0, atol=1e-14)
    np.testing.assert_allclose(g.inverse().matrix, np.linalg.inv(g.matrix), rtol=0, atol=1e-13)


def test_se3_associativity():
    a, b, c = (SE3.from_matrix(random_transforms(s, (10,))) for s in (222, 223, 224))
    np.testing.assert_allclose(((a @ b) @ c).matrix, (a @ (b @ c)).matrix, rtol=0, atol=1e-13)
    np.testing.assert_allclose((a @ b).matrix, np.einsum("nij,njk->nik", a.matrix, b.matrix),
                               rtol=0, atol=1e-14)


def test_se3_acts_on_points_as_rotation_plus_translation():
    rotations = Rotation.random(20, random_state=225)
    rng = np.random.default_rng(226)
    t = rng.normal(size=(20, 3))
    p = rng.normal(size=(20, 3))
    g = SE3.from_rotation_translation(rotations.as_matrix(), t)
    np.testing.assert_allclose(g @ p, rotations.apply(p) + t, rtol=0, atol=1e-14)
    h = SE3.from_matrix(random_transforms(227, (20,)))
    np.testing.assert_allclose((g @ h) @ p, g @ (h @ p), rtol=0, atol=1e-13)
    np.testing.assert_allclose(g.inverse() @ (g @ p), p, rtol=0, atol=1e-13)


def test_se3_composition_broadcasts():
    a = SE3.from_matrix(random_transforms(228, (3, 1)))
    b = SE3.from_matrix(random_transforms(229, (2,)))
    c = a @ b
    assert c.batch_shape == (3, 2)
    for i, j in np.ndindex(3, 2):
        np.testing.assert_allclose(c.matrix[i, j], a.matrix[i, 0] @ b.matrix[j], rtol=0,
                                   atol=1e-15)


# --------------------------------------------------------------------------- SE3 factories


def test_se3_exp_log_adjoint():
    rng = np.random.default_rng(230)
    xi = rng.normal(size=(20, 6))
    g = SE3.exp(xi)
    ref = np.stack([expm(twist_matrix(x)) for x in xi])
    np.testing.assert_allclose(g.matrix, ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(SE3.exp(g.log()).matrix, g.matrix, rtol=0, atol=1e-12)
    assert np.all(np.linalg.norm(g.log()[:, 3:], axis=-1) <= np.pi * (1 + 1e-15))
    eta = rng.normal(size=(20, 6))
    Ad_eta = np.einsum("nij,nj->ni", g.adjoint(), eta)
    for gi, a, e in zip(g.matrix, Ad_eta, eta, strict=True):
        np.testing.assert_allclose(twist_matrix(a), gi @ twist_matrix(e) @ np.linalg.inv(gi),
                                   rtol=0, atol=1e-12)


def test_se3_from_rotation_translation_with_so3_and_array():
    R = SO3.from_matrix(random_rotations(231, (4,)))
    t = np.random.default_rng(232).normal(size=(4, 3))
    for rot in (R, R.matrix):
        g = SE3.from_rotation_translation(rot, t)
        np.testing.assert_array_equal(g.rotation().matrix, R.matrix)
        np.testing.assert_array_equal(g.translation(), t)
        np.testing.assert_array_equal(g.matrix[:, 3], np.broadcast_to([0, 0, 0, 1.0], (4, 4)))
    assert isinstance(g.rotation(), SO3)


def test_se3_from_rotation_translation_broadcasts():
    R = SO3.from_matrix(random_rotations(233, ()))
    t = np.random.default_rng(234).normal(size=(3, 2, 3))
    g = SE3.from_rotation_translation(R, t)
    assert g.batch_shape == (3, 2)
    np.testing.assert_array_equal(g.matrix[..., :3, :3], np.broadcast_to(R.matrix, (3, 2, 3, 3)))
    np.testing.assert_array_equal(g.translation(), t)


def test_se3_quaternion_translation_round_trip_against_scipy():
    rotations = Rotation.random(20, random_state=235)
    xyzw = rotations.as_quat()
    q = np.concatenate([xyzw[:, 3:], xyzw[:, :3]], axis=-1)
    t = np.random.default_rng(236).normal(size=(20, 3))
    g = SE3.from_quaternion_translation(q, t)
    np.testing.assert_allclose(g.matrix[:, :3, :3], rotations.as_matrix(), rtol=0, atol=1e-14)
    q_back, t_back = g.as_quaternion_translation()
    assert np.all(q_back[:, 0] >= 0)
    np.testing.assert_allclose(q_back, np.where(q[:, :1] < 0, -q, q), rtol=0, atol=1e-14)
    np.testing.assert_array_equal(t_back, t)


def test_se3_accessors_return_copies():
    g = SE3.from_matrix(random_transforms(237, ()))
    m = g.as_matrix()
    m[0, 3] = 100.0
    t = g.translation()
    t[0] = 100.0
    assert g.matrix[0, 3] != 100.0


def test_se3_repr_states_batch_shape():
    assert repr(SE3.identity((1,))) == "SE3(batch_shape=(1,))"


# --------------------------------------------------------------------------- SE3 immutability


def test_se3_is_frozen():
    g = SE3.identity()
    with pytest.raises(dataclasses.FrozenInstanceError):
        g.matrix = np.eye(4)  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        g.matrix[0, 3] = 2.0


def test_se3_does_not_alias_its_input():
    m = random_transforms(238, ())
    g = SE3.from_matrix(m)
    expected = m.copy()
    m[:3, 3] = 0.0
    np.testing.assert_array_equal(g.matrix, expected)


# --------------------------------------------------------------------------- SE3 validation


@pytest.mark.parametrize(
    ("index", "value", "pattern"),
    [
        ((3, 0), 0.5, r"matrix must be a homogeneous transform with last row \(0, 0, 0, 1\)"),
        ((3, 3), 0.0, r"last row \(0, 0, 0, 1\).*got \[0\.0, 0\.0, 0\.0, 0\.0\]"),
        ((0, 0), 3.0, r"matrix\[\.\.\., :3, :3\] must be a rotation matrix"),
    ],
)
def test_se3_from_matrix_rejects_non_transforms(index, value, pattern):
    m = np.eye(4)
    m[index] = value
    with pytest.raises(InvalidRotationError, match=pattern):
        SE3.from_matrix(m)


def test_se3_from_matrix_rejects_reflection_block():
    m = np.diag([1.0, 1.0, -1.0, 1.0])
    with pytest.raises(InvalidRotationError, match=r"det = -1"):
        SE3.from_matrix(m)


@pytest.mark.parametrize(
    ("call", "pattern"),
    [
        (lambda: SE3.from_matrix(np.eye(3)), r"matrix must have shape \(\.\.\., 4, 4\)"),
        (lambda: SE3.exp(np.zeros((2, 3, 4))), r"xi must have shape \(\.\.\., 6\)"),
        (lambda: SE3.identity() @ np.zeros(4), r"p_b must have shape \(\.\.\., 3\)"),
        (lambda: SE3.identity() @ np.array([np.nan, 0.0, 0.0]), r"p_b must be finite"),
        (lambda: SO3.exp(np.zeros(4)), r"omega must have shape \(\.\.\., 3\)"),
        (lambda: SE3.from_rotation_translation(np.eye(3), np.zeros(4)),
         r"p must have shape \(\.\.\., 3\)"),
    ],
)
def test_malformed_input_raises_shape_error(call, pattern):
    with pytest.raises(ShapeError, match=pattern):
        call()


# --------------------------------------------------------------------------- batch shapes


@pytest.mark.parametrize("batch", BATCH_SHAPES, ids=str)
def test_so3_methods_batched_match_elementwise(batch):
    R = SO3.from_matrix(random_rotations(240, batch))
    S = SO3.from_matrix(random_rotations(241, batch))
    p = np.random.default_rng(242).normal(size=(*batch, 3))
    outs = {
        "log": (R.log(), (3,)),
        "quat": (R.as_quaternion(), (4,)),
        "inv": (R.inverse().matrix, (3, 3)),
        "compose": ((R @ S).matrix, (3, 3)),
        "act": (R @ p, (3,)),
    }
    assert R.batch_shape == batch
    for out, core in outs.values():
        assert out.shape == (*batch, *core)
    for idx in np.ndindex(*batch):
        Ri, Si = SO3.from_matrix(R.matrix[idx]), SO3.from_matrix(S.matrix[idx])
        np.testing.assert_allclose(outs["log"][0][idx], Ri.log(), rtol=0, atol=1e-15)
        np.testing.assert_allclose(outs["quat"][0][idx], Ri.as_quaternion(), rtol=0, atol=1e-15)
        np.testing.assert_allclose(outs["inv"][0][idx], Ri.inverse().matrix, rtol=0, atol=0)
        np.testing.assert_allclose(outs["compose"][0][idx], (Ri @ Si).matrix, rtol=0,
                                   atol=1e-15)
        np.testing.assert_allclose(outs["act"][0][idx], Ri @ p[idx], rtol=0, atol=1e-15)


@pytest.mark.parametrize("batch", BATCH_SHAPES, ids=str)
def test_se3_methods_batched_match_elementwise(batch):
    g = SE3.from_matrix(random_transforms(250, batch))
    h = SE3.from_matrix(random_transforms(251, batch))
    p = np.random.default_rng(252).normal(size=(*batch, 3))
    xi = np.random.default_rng(253).normal(size=(*batch, 6))
    outs = {
        "log": (g.log(), (6,)),
        "adjoint": (g.adjoint(), (6, 6)),
        "inv": (g.inverse().matrix, (4, 4)),
        "compose": ((g @ h).matrix, (4, 4)),
        "act": (g @ p, (3,)),
        "exp": (SE3.exp(xi).matrix, (4, 4)),
        "rotation": (g.rotation().matrix, (3, 3)),
        "translation": (g.translation(), (3,)),
    }
    assert g.batch_shape == batch
    for out, core in outs.values():
        assert out.shape == (*batch, *core)
    for idx in np.ndindex(*batch):
        gi, hi = SE3.from_matrix(g.matrix[idx]), SE3.from_matrix(h.matrix[idx])
        expected = {
            "log": gi.log(),
            "adjoint": gi.adjoint(),
            "inv": gi.inverse().matrix,
            "compose": (gi @ hi).matrix,
            "act": gi @ p[idx],
            "exp": SE3.exp(xi[idx]).matrix,
            "rotation": gi.rotation().matrix,
            "translation": gi.translation(),
        }
        for key, value in expected.items():
            np.testing.assert_allclose(outs[key][0][idx], value, rtol=0, atol=1e-14)


# --------------------------------------------------------------------------- one implementation


@pytest.mark.parametrize("batch", BATCH_SHAPES, ids=str)
def test_each_method_is_its_array_function(batch):
    """SO3/SE3 are the object API over dexkin.lie.so3/se3 (lie/groups.py docstring): each method
    with an array function returns exactly what that function returns."""
    from dexkin.lie import se3, so3

    rng = np.random.default_rng(230)
    g, h = random_transforms(231, batch), random_transforms(232, batch)
    R = random_rotations(233, batch)
    w, xi = rng.normal(size=(*batch, 3)), rng.normal(size=(*batch, 6))
    p = rng.normal(size=(*batch, 3))
    q = so3.as_quaternion(R)
    G, H, S = SE3(g), SE3(h), SO3(R)
    same = np.testing.assert_array_equal
    same(SO3.exp(w).matrix, so3.exp(w))
    same(S.log(), so3.log(R))
    same(SO3.from_quaternion(q).matrix, so3.from_quaternion(q))
    same(S.as_quaternion(), so3.as_quaternion(R))
    same(SE3.exp(xi).matrix, se3.exp(xi))
    same(G.log(), se3.log(g))
    same(G.adjoint(), se3.adjoint(g))
    same(G.inverse().matrix, se3.inverse(g))
    same((G @ H).matrix, se3.compose(g, h))
    same(G @ p, se3.transform_points(g, p))
    same(G.rotation().matrix, se3.rotation(g))
    same(G.translation(), se3.translation(g))
    same(SE3.from_rotation_translation(S, p).matrix, se3.from_rotation_translation(R, p))
    same(SE3.from_rotation_translation(R, p).matrix, se3.from_rotation_translation(R, p))
    same(SE3.from_quaternion_translation(q, p).matrix,
         se3.from_rotation_translation(so3.from_quaternion(q), p))
    qt = G.as_quaternion_translation()
    same(qt[0], so3.as_quaternion(se3.rotation(g)))
    same(qt[1], se3.translation(g))
    # What has no array function: the rotation's inverse is its transpose, products are matrix
    # products, the action is R v.
    same(S.inverse().matrix, np.swapaxes(R, -1, -2))
    same((S @ SO3(R)).matrix, R @ R)
    np.testing.assert_allclose(S @ p, np.einsum("...ij,...j->...i", R, p), rtol=0, atol=0)


def test_se3_composition_of_unbroadcastable_batches_is_a_shape_error():
    with pytest.raises(ShapeError, match="g_ab"):
        _ = SE3.identity((2,)) @ SE3.identity((3,))
