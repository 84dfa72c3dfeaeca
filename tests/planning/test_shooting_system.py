"""The shooting system's velocity: its QR route against the SVD route and scipy."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from dexkin._numerics import RANK_RTOL
from dexkin.app import build_scenario
from dexkin.grasp import batched
from dexkin.io import load_scenario
from dexkin.planning.shooting_system import (
    ShootingSystem,
    _projected_velocity_svd,
    projected_velocity,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def hand_matrices():
    """J_oc, J_f and random u at 125 states along random rollouts of the 3-finger hand."""
    b = build_scenario(load_scenario(EXAMPLES / "hand_three_finger_rolling.yaml"))
    sysm = ShootingSystem(b.grasp)
    th0, g0, e0 = sysm.cg.state_arrays(b.state)
    rng = np.random.default_rng(3)
    r = sysm.rollout(th0, g0, e0, 0.3 * rng.standard_normal((5, 4, sysm.n)), 6)
    th, g, e = (r.th.reshape(-1, sysm.n), r.g.reshape(-1, 4, 4),
                r.eta.reshape(-1, sysm.m, 5))
    kin = batched.evaluate(sysm.cg.layout, sysm._configs(th), g, e, check=False)
    return kin.J_oc, kin.J_f, rng.standard_normal(th.shape)


def _reference(A, Bf, u):
    """θ̇ and Ṽ of one state from scipy: the null space of (I − P_oc) J_f and pinv(J_oc)."""
    s = np.linalg.svd(A, compute_uv=False)
    orth = scipy.linalg.orth(A, rcond=RANK_RTOL * max(s[0], 1.0) / s[0])
    C = Bf - orth @ (orth.T @ Bf)
    sc = np.linalg.svd(C, compute_uv=False)
    N = scipy.linalg.null_space(C, rcond=RANK_RTOL * max(sc[0], 1.0) / sc[0])
    thd = N @ (N.T @ u)
    return thd, scipy.linalg.pinv(A, atol=RANK_RTOL * max(s[0], 1.0), rtol=0.0) @ (Bf @ thd)


def test_qr_route_equals_the_svd_route_and_scipy_on_the_hand(hand_matrices):
    A, Bf, u = hand_matrices
    thd, V = projected_velocity(A, Bf, u)
    thd0, V0 = _projected_velocity_svd(A, Bf, u)
    scale = np.abs(V0).max()
    assert not np.array_equal(V, V0)  # the QR route was taken (its own roundings)
    assert np.abs(thd - thd0).max() < 1e-12 * np.abs(u).max()
    assert np.abs(V - V0).max() < 1e-12 * scale
    for i in range(0, A.shape[0], 17):
        t_ref, V_ref = _reference(A[i], Bf[i], u[i])
        assert np.abs(thd[i] - t_ref).max() < 1e-11 * np.abs(u[i]).max()
        assert np.abs(V[i] - V_ref).max() < 1e-11 * scale
    # The NumPy QR route (LAPACK's QR) = the compiled one (Householder QR), where Numba is.
    thd_n, V_n = projected_velocity(A, Bf, u, compiled=False)
    assert np.abs(thd_n - thd).max() < 1e-12 * np.abs(u).max()
    assert np.abs(V_n - V).max() < 1e-12 * scale
    assert not np.array_equal(V_n, V0)
    # θ̇ keeps the closure: J_f θ̇ lies in the range of J_oc.
    res = np.einsum("bij,bj->bi", Bf, thd) - np.einsum("bij,bj->bi", A, V)
    assert np.abs(res).max() < 1e-11 * np.abs(np.einsum("bij,bj->bi", Bf, thd)).max()


def test_a_rank_deficient_J_oc_takes_the_svd_route(hand_matrices):
    """Rows whose J_oc is (nearly) rank deficient give exactly the SVD route's numbers, in a
    batch mixed with full-rank rows (which keep the QR route's)."""
    A, Bf, u = (x[:6].copy() for x in hand_matrices)
    A[1, :, 7] = A[1, :, 2]  # exactly rank 14
    for i, rel in ((3, 1e-12), (4, 1e-8)):  # σ_min set below the tolerance, and just above
        U, s, Vt = np.linalg.svd(A[i], full_matrices=False)
        s[-1] = rel * s[0]
        A[i] = (U * s) @ Vt
    s = np.linalg.svd(A, compute_uv=False)
    assert np.sum(s[1] > RANK_RTOL * s[1, 0]) == 14 and np.sum(s[3] > RANK_RTOL * s[3, 0]) == 14
    assert np.sum(s[4] > RANK_RTOL * s[4, 0]) == 15
    for compiled in (True, False):
        _rank_deficient_rows(A, Bf, u, compiled)


def _rank_deficient_rows(A, Bf, u, compiled):
    thd, V = projected_velocity(A, Bf, u, compiled=compiled)
    for i in (1, 3, 4):
        t1, V1 = _projected_velocity_svd(A[i:i + 1], Bf[i:i + 1], u[i:i + 1])
        assert np.array_equal(thd[i], t1[0]) and np.array_equal(V[i], V1[0])
        t_ref, V_ref = _reference(A[i], Bf[i], u[i])
        assert np.abs(thd[i] - t_ref).max() < 1e-9 * np.abs(u[i]).max()
        assert np.abs(V[i] - V_ref).max() < 1e-6 * np.abs(V_ref).max()
    full = [0, 2, 5]
    t2, V2 = projected_velocity(A[full], Bf[full], u[full], compiled=compiled)
    assert np.array_equal(thd[full], t2) and np.array_equal(V[full], V2)
    # Every row rank deficient: the whole batch by the SVD route.
    t3, V3 = projected_velocity(A[[1, 3]], Bf[[1, 3]], u[[1, 3]], compiled=compiled)
    t4, V4 = _projected_velocity_svd(A[[1, 3]], Bf[[1, 3]], u[[1, 3]])
    assert np.array_equal(t3, t4) and np.array_equal(V3, V4)


def test_a_square_J_oc_keeps_every_joint_velocity():
    """J_oc square and invertible: every θ̇ keeps the closure, Ṽ = J_oc⁻¹ J_f u."""
    rng = np.random.default_rng(0)
    A = rng.standard_normal((3, 6, 6)) + 3 * np.eye(6)
    Bf = rng.standard_normal((3, 6, 4))
    u = rng.standard_normal((3, 4))
    for compiled in (True, False):
        thd, V = projected_velocity(A, Bf, u, compiled=compiled)
        assert np.array_equal(thd, u)
        ref = np.linalg.solve(A, np.einsum("bij,bj->bi", Bf, u)[..., None])[..., 0]
        assert np.abs(V - ref).max() < 1e-12 * np.abs(ref).max()


def test_velocity_of_the_kernel_matrices_equals_the_numpy_kinematics():
    """ShootingSystem.velocity on the compiled kernel's matrices (where Numba runs the hand)
    = on the batched NumPy kinematics (the fallback), to rounding."""
    b = build_scenario(load_scenario(EXAMPLES / "hand_three_finger_rolling.yaml"))
    fast, plain = ShootingSystem(b.grasp), ShootingSystem(b.grasp)
    plain._pipe = None
    th0, g0, e0 = plain.cg.state_arrays(b.state)
    rng = np.random.default_rng(4)
    r = plain.rollout(th0, g0, e0, 0.3 * rng.standard_normal((3, 2, plain.n)), 4)
    th, g, e = (r.th.reshape(-1, plain.n), r.g.reshape(-1, 4, 4), r.eta.reshape(-1, plain.m, 5))
    u = rng.standard_normal(th.shape)
    ref = plain.velocity(th, g, e, u)
    for x, y in zip(fast.velocity(th, g, e, u), ref, strict=True):
        assert x.shape == y.shape
        assert np.abs(x - y).max() < 1e-12 * max(1.0, np.abs(y).max())
    if fast._pipe is not None:  # the kernel's own roundings
        assert not all(np.array_equal(x, y) for x, y in
                       zip(fast.velocity(th, g, e, u), ref, strict=True))
