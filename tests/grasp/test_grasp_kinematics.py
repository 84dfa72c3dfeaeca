"""J_oc Ṽ_oc = J_f θ̇ (eq. 10) against motion of the whole system; G, J_h against an independent
construction; batching."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.analysis import generalized_bases
from dexkin.fingers import FreeFinger
from dexkin.lie import se3, so3
from helpers import advance, articulated_grasp


@pytest.fixture(scope="module")
def feasible(articulated):
    grasp, state = articulated
    kin = grasp.kinematics(state)
    J_oc, J_f = kin.J_oc, kin.J_f
    bases = generalized_bases(J_oc, J_f)
    rng = np.random.default_rng(40)
    V_tilde = bases.J_ocg @ rng.normal(size=bases.J_ocg.shape[1])
    theta_dot = np.linalg.pinv(J_f) @ J_oc @ V_tilde  # eq. (19)
    assert np.allclose(J_oc @ V_tilde, J_f @ theta_dot, atol=1e-10)
    return grasp, state, V_tilde, theta_dot


def test_closure_is_kept_to_second_order(feasible) -> None:
    grasp, state, V_tilde, theta_dot = feasible
    res = [grasp.closure_residual(advance(grasp, state, theta_dot, V_tilde, h)).max()
           for h in (1e-2, 5e-3, 2.5e-3)]
    # O(h²): halving h quarters the residual.
    assert res[0] / res[1] > 3.5 and res[1] / res[2] > 3.5, res
    assert res[2] < 2e-4


def test_velocities_violating_eq10_break_closure_to_first_order(feasible) -> None:
    """The same check fails when θ̇ is perturbed: the test can tell."""
    grasp, state, V_tilde, theta_dot = feasible
    bad = theta_dot + 0.1 * np.random.default_rng(41).normal(size=theta_dot.shape)
    res = [grasp.closure_residual(advance(grasp, state, bad, V_tilde, h)).max()
           for h in (1e-2, 5e-3)]
    assert 1.7 < res[0] / res[1] < 2.3, res


def test_contact_model_is_respected_on_material_points(feasible) -> None:
    """Velocities of the material points in contact (object's and finger's) agree — no slip —
    and, for the pure-rolling contact, their angular velocities agree about the normal — no spin."""
    grasp, state, V_tilde, theta_dot = feasible
    h = 1e-5
    kin0 = grasp.kinematics(state)
    plus = grasp.kinematics(advance(grasp, state, theta_dot, V_tilde, h))
    minus = grasp.kinematics(advance(grasp, state, theta_dot, V_tilde, -h))
    g_obj = (plus.state.object_pose, minus.state.object_pose)
    for k, c in enumerate(grasp.contacts):
        p = kin0.contact_points[k]
        n = kin0.contact_normals[k]
        # material point of the object and of the finger link at the contact at t = 0
        p_o = se3.transform_points(se3.inverse(state.object_pose), p)
        p_l = se3.transform_points(se3.inverse(kin0.g_palm_link[k]), p)
        v_obj = (se3.transform_points(g_obj[0], p_o)
                 - se3.transform_points(g_obj[1], p_o)) / (2 * h)
        v_fin = (se3.transform_points(plus.g_palm_link[k], p_l)
                 - se3.transform_points(minus.g_palm_link[k], p_l)) / (2 * h)
        assert np.allclose(v_obj, v_fin, atol=1e-7), (c.model.name, v_obj - v_fin)

        def omega(g_plus, g_minus):
            return so3.log(g_plus[:3, :3] @ g_minus[:3, :3].T) / (2 * h)  # spatial, palm axes

        w_rel = omega(g_obj[0], g_obj[1]) - omega(plus.g_palm_link[k], minus.g_palm_link[k])
        if c.model.name == "pure_rolling":
            assert abs(w_rel @ n) < 1e-7
        assert np.linalg.norm(w_rel) > 1e-3  # it does roll


def test_G_and_J_h_from_contact_points_and_normals(articulated) -> None:
    """Independent construction: G_i = [[R, 0], [p^ R, R]] Bᵀ with (R, p) the contact frame in
    the object frame; J_h rows = Bᵀ (contact-frame components of the finger's material-point
    velocity and angular velocity, from the spatial Jacobian)."""
    grasp, state = articulated
    kin = grasp.kinematics(state)
    Gi, Jh = [], []
    for k, c in enumerate(grasp.contacts):
        B = c.model.constraint_matrix().T
        g_oc = se3.inverse(state.object_pose) @ kin.g_palm_contact[k]
        R, p = g_oc[:3, :3], g_oc[:3, 3]
        W = np.block([[R, np.zeros((3, 3))], [so3.hat(p) @ R, R]])
        Gi.append(W @ B)
        fin = grasp.finger(c.finger)
        cfg = state.finger_configs[grasp.fingers.index(fin)]
        if isinstance(fin, FreeFinger):
            Js = se3.adjoint(cfg) @ np.eye(6)
        else:
            Js = fin.spatial_jacobian(cfg, c.link)
        pc = kin.contact_points[k]
        v_point = Js[:3] + np.cross(Js[3:].T, pc).T  # v + ω × p  (ω × p = −p × ω)
        Rpc = kin.g_palm_contact[k][:3, :3]
        rows = np.zeros((B.shape[1], grasp.n))
        rows[:, grasp.columns(c.finger)] = B.T @ np.vstack([Rpc.T @ v_point, Rpc.T @ Js[3:]])
        Jh.append(rows)
    assert np.allclose(kin.G, np.hstack(Gi), atol=1e-12)
    assert np.allclose(kin.J_h, np.vstack(Jh), atol=1e-12)


def test_eq12_follows_from_eq10(feasible) -> None:
    grasp, state, V_tilde, theta_dot = feasible
    kin = grasp.kinematics(state)
    assert np.allclose(kin.G.T @ V_tilde[:6], kin.J_h @ theta_dot, atol=1e-10)


def test_J_d_and_extended_jacobians(articulated) -> None:
    grasp, state = articulated
    kin = grasp.kinematics(state)
    J_d = kin.J_d
    assert J_d.shape == (6 + 5 * grasp.m, 6 + grasp.cdof)
    assert np.array_equal(J_d[:6, :6], np.eye(6))
    assert np.allclose(J_d[6:11, 6:8], kin.J_gc(0))
    # eq. (7) and (9): J̃_k [θ̇_k; η̇_gc] = V_po rearranged is row block k of eq. (10).
    for k, c in enumerate(grasp.contacts):
        Jt = kin.extended_jacobian_generalized(k)
        Je = kin.extended_jacobian(k)
        assert np.allclose(Je[:, -5:] @ kin.J_gc(k), Jt[:, -c.model.dim:])
        Ad = se3.adjoint(kin.g_link_obj[k])
        assert np.allclose(Ad @ Jt[:, -c.model.dim:],
                           -kin.J_oc[6 * k:6 * k + 6, 6 + sum(x.model.dim for x in
                                                             grasp.contacts[:k]):][:, :c.model.dim])


def test_batched_states_equal_unbatched() -> None:
    grasp, g_po, eta = articulated_grasp()
    rng = np.random.default_rng(42)
    g_b = g_po @ se3.exp(0.01 * rng.normal(size=(3, 2, 6)))
    eta_b = eta + 0.02 * rng.normal(size=(3, 2) + eta.shape)
    batched = grasp.state(g_b, eta=eta_b)
    kb = grasp.kinematics(batched)
    for idx in np.ndindex(3, 2):
        single = grasp.state(g_b[idx], eta=eta_b[idx])
        ks = grasp.kinematics(single)
        for name in ("J_oc", "J_f", "G", "J_h", "J_d", "contact_points", "contact_normals"):
            assert np.allclose(getattr(kb, name)[idx], getattr(ks, name), atol=1e-9), name
