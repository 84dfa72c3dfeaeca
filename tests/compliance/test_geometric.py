"""Geometric stiffness: zero preload, a second route, the nonlinear equilibrium, closed forms."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import dexkin.compliance as dc
from dexkin.exceptions import ArgumentError, ShapeError
from dexkin.fingers import FreeFinger, Joint, SerialChain
from dexkin.grasp import Grasp, PointContact, SurfaceContact
from dexkin.lie import se3
from dexkin.surfaces import Plane, Sphere


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


# ------------------------------------------------------------------ a mixed point-contact grasp

def mixed_grasp():
    """A 3R chain (hard finger) and a free fingertip (soft finger) holding a body at the origin."""
    chain = SerialChain([Joint.revolute([0, 0, 1], [0.0, 0.12, 0.0]),
                         Joint.revolute([1, 0, 0], [0.0, 0.12, 0.0]),
                         Joint.revolute([1, 0, 0], [0.0, 0.12, 0.06])],
                        tip=se3.from_rotation_translation(np.eye(3), [0.0, 0.12, 0.11]),
                        name="chain")
    theta = np.array([0.2, 0.5, 0.4])
    p_tip = se3.translation(chain.forward_kinematics(theta))
    n_a = -p_tip / np.linalg.norm(p_tip)  # into the body (centre at the origin)
    R_tip = se3.rotation(chain.forward_kinematics(theta))
    free = FreeFinger("free")
    p_b = -0.8 * p_tip + np.array([0.0, 0.01, -0.005])
    g_b = se3.from_rotation_translation(rot_x(0.3), p_b)
    n_b = se3.rotation(g_b).T @ (-p_b / np.linalg.norm(p_b))
    grasp = Grasp([chain, free], [PointContact("chain", "rolling", np.zeros(3), R_tip.T @ n_a),
                                  PointContact("free", "pure_rolling", np.zeros(3), n_b)])
    state = grasp.state(se3.exp([0.01, -0.02, 0.005, 0.1, -0.2, 0.05]),
                        {"chain": theta, "free": g_b})
    return grasp, state


def mixed_model(grasp: Grasp, synergies: bool) -> dc.StiffnessModel:
    Ks = dc.contact_stiffness(dc.contact_rows(grasp), [[900.0, 700.0, 1200.0], 800.0],
                              torsional=[1.0, 0.4])
    Kq = np.diag([3.0, 2.0, 1.5, 400.0, 500.0, 600.0, 0.8, 0.9, 1.1])
    if not synergies:
        return dc.StiffnessModel.build(Ks, Kq)
    rng = np.random.default_rng(4)
    return dc.StiffnessModel.build(Ks, Kq, S=rng.normal(size=(9, 2)), K_z=[5.0, 7.0])


LAM0 = np.array([0.3, -0.2, 4.0, -0.1, 0.25, 3.0, 0.002])  # squeeze plus an external load


def test_zero_preload_gives_the_structural_stiffness_exactly() -> None:
    grasp, state = mixed_grasp()
    for syn in (False, True):
        model = mixed_model(grasp, syn)
        L = dc.loaded_object_stiffness(grasp, state, model, np.zeros(7))
        kin = grasp.kinematics(state)
        np.testing.assert_array_equal(L.geometric, 0.0)
        np.testing.assert_array_equal(L.total, dc.object_stiffness(kin.G, kin.J_h, model))
        np.testing.assert_array_equal(L.structural, L.total)
    # and a preload does change it
    L = dc.loaded_object_stiffness(grasp, state, mixed_model(grasp, False), LAM0)
    assert np.abs(L.geometric).max() > 1e-2


def test_point_contact_object_term_is_the_coadjoint_action() -> None:
    """Point contacts: G(u) λ₀ = Ad_{exp u}ᵀ (G λ₀), so K_Gu ξ = ad_ξᵀ w₀ (closed form)."""
    grasp, state = mixed_grasp()
    T = dc.geometric_terms(grasp, state, LAM0)
    w0 = T.G @ LAM0
    want = np.stack([se3.ad(e).T @ w0 for e in np.eye(6)], axis=-1)
    np.testing.assert_allclose(T.G_u, want, atol=1e-8 * np.abs(want).max())
    # J_h of a point contact does not depend on the object pose
    np.testing.assert_allclose(T.J_u, 0.0, atol=1e-9)


def _springs(grasp, state, model, lam0, g_oc0, rows, g_po, dq):
    """(kinematics, λ) with the object at g_po and the fingers moved by δq: chain fingers
    θ = θ⁰ + δq, free fingertips g = g⁰ exp(δq^); λ = λ₀ − K_s H log(g_pc⁻¹ g_po g_oc⁰)."""
    cfgs, i = [], 0
    for fin, cfg in zip(grasp.fingers, state.finger_configs, strict=True):
        d = dq[i:i + fin.dof]
        i += fin.dof
        cfgs.append(cfg @ se3.exp(d) if fin.config_shape == (4, 4) else cfg + d)
    kin = grasp.kinematics(grasp.state(g_po, cfgs, state.eta, check_closure=False))
    rel = se3.inverse(kin.g_palm_contact) @ g_po[None] @ g_oc0
    defl = np.concatenate([se3.log(rel[k])[list(r)] for k, r in enumerate(rows)])
    return kin, lam0 - model.K_s @ defl


def _equilibrium_wrench(grasp, state, model, lam0, u):
    """w(u) = −G(u, q) λ(u, q) at the nonlinear equilibrium of the fingers (and synergies).

    Springs: λ = λ₀ − K_s H log(g_pc(q)⁻¹ g_po(u) g_oc⁰) per contact (H: its rows), joints
    J_h(u, q)ᵀ λ = τ₀ + K_q (S z − δq), synergies Sᵀ K_q (S z − δq) = −K_z z; chain fingers
    θ = θ⁰ + δq, free fingertips g = g⁰ exp(δq^).
    """
    kin0 = grasp.kinematics(state)
    g_oc0 = se3.inverse(state.object_pose)[None] @ kin0.g_palm_contact
    rows = dc.contact_rows(grasp)
    tau0 = kin0.J_h.T @ lam0
    n, nz = model.n, (0 if model.K_z is None else model.n_z)
    g_po = state.object_pose @ se3.exp(u)

    def at(x):
        dq, z = x[:n], x[n:]
        kin, lam = _springs(grasp, state, model, lam0, g_oc0, rows, g_po, dq)
        return kin, lam, dq, z

    def residual(x):
        kin, lam, dq, z = at(x)
        ref = model.S @ z if nz else 0.0
        r = kin.J_h.T @ lam - tau0 - model.K_q @ (ref - dq)
        if not nz:
            return r
        return np.concatenate([r, model.S.T @ model.K_q @ (model.S @ z - dq) + model.K_z @ z])

    x = np.zeros(n + nz)  # Newton, its Jacobian by central differences
    for _ in range(8):
        r = residual(x)
        if np.abs(r).max() < 1e-13:
            break
        D = np.stack([(residual(x + 1e-7 * e) - residual(x - 1e-7 * e)) / 2e-7
                      for e in np.eye(x.size)], axis=-1)
        x = x - np.linalg.solve(D, r)
    assert np.abs(residual(x)).max() < 1e-12
    kin, lam, _, _ = at(x)
    return -kin.G @ lam


@pytest.mark.parametrize("synergies", [False, True])
def test_full_stiffness_is_the_derivative_of_the_equilibrium_wrench(synergies: bool) -> None:
    grasp, state = mixed_grasp()
    model = mixed_model(grasp, synergies)
    L = dc.loaded_object_stiffness(grasp, state, model, LAM0)
    h = 1e-6
    K_fd = np.stack([(_equilibrium_wrench(grasp, state, model, LAM0, h * e)
                      - _equilibrium_wrench(grasp, state, model, LAM0, -h * e)) / (2 * h)
                     for e in np.eye(6)], axis=-1)
    scale = np.abs(L.total).max()
    np.testing.assert_allclose(L.total, K_fd, atol=1e-6 * scale)
    # the geometric part matters here: without it the derivative is not matched
    assert np.abs(L.structural - K_fd).max() > 1e3 * 1e-6 * scale


# ------------------------------------------------------- two fingertips squeezing a sphere

def sphere_grasp(R: float, finger: str, rho: float = 0.0, model: str = "rolling"):
    """Free fingertips at ±y touching the object sphere of radius R: spheres of radius rho, or
    planes (``finger='plane'``), squeezing along y."""
    if finger == "sphere":
        surfaces = [Sphere(rho), Sphere(rho)]
        poses = [se3.from_rotation_translation(np.eye(3), [0, s * (R + rho), 0]) for s in (1, -1)]
    else:
        surfaces = [Plane(R), Plane(R)]
        poses = [se3.from_rotation_translation(rot_x(s * np.pi / 2), [0, s * R, 0])
                 for s in (1, -1)]
    grasp = Grasp([FreeFinger("a"), FreeFinger("b")],
                  [SurfaceContact(f, model, s) for f, s in zip("ab", surfaces, strict=True)],
                  object_surface=Sphere(R))
    return grasp, grasp.state(np.eye(4), dict(zip("ab", poses, strict=True)))


def sphere_model(grasp: Grasp, k: float, kq: float) -> dc.StiffnessModel:
    return dc.StiffnessModel.build(dc.contact_stiffness(dc.contact_rows(grasp), k),
                                   kq * np.eye(12))


@pytest.mark.parametrize("rho", [0.002, 0.01, 0.05])
def test_squeezed_sphere_closed_form(rho: float) -> None:
    """Normal forces f along the lines of centres: a tangential shift δ of the object turns
    both by δ/(R + ρ) towards it, K_geom = −2f/(R + ρ) on the two tangential axes (Howard &
    Kumar's destabilising term), nothing on rotations (the forces pass through the centre)."""
    R, f, k = 0.05, 3.0, 800.0
    grasp, state = sphere_grasp(R, "sphere", rho)
    lam = np.array([0, 0, f, 0, 0, f])
    L = dc.loaded_object_stiffness(grasp, state, sphere_model(grasp, k, 1e12), lam)
    want = np.diag([-2 * f / (R + rho), 0, -2 * f / (R + rho), 0, 0, 0])
    np.testing.assert_allclose(L.geometric, want, atol=1e-6 * f / R)
    # the squeeze axis keeps its spring stiffness; the tangential ones lose 2f/(R + ρ)
    np.testing.assert_allclose(np.diag(L.total)[:3], [2 * k - 2 * f / (R + rho), 2 * k,
                                                      2 * k - 2 * f / (R + rho)], rtol=1e-6)


@pytest.mark.parametrize("kq", [1e2, 1e3, 1e4])
def test_squeezed_sphere_with_compliant_fingertips(kq: float) -> None:
    """Free fingertips on springs k_q (translations and rotations): along x each fingertip
    shifts by a and turns by β about z; with c = f/(R + ρ) the contact's tangential spring
    carries T = k(a + ρβ − δ), the fingertip balances T + c(δ − a) − fβ + k_q a = 0 (−fβ: the
    normal force seen in the turned fingertip frame) and ρT + k_q β = 0, the object
    Δw_x = Σ −T − c(δ − a).  So T = k′(a − δ), k′ = k/(1 + kρ²/k_q), α = k′(1 + fρ/k_q) − c,
    a = αδ/(α + k_q) and K_xx = 2(k′ − c) k_q/(α + k_q) (structural: 2 k′k_q/(k′ + k_q))."""
    R, rho, f, k = 0.05, 0.01, 3.0, 800.0
    grasp, state = sphere_grasp(R, "sphere", rho)
    L = dc.loaded_object_stiffness(grasp, state, sphere_model(grasp, k, kq),
                                   np.array([0, 0, f, 0, 0, f]))
    c = f / (R + rho)
    k1 = k / (1 + k * rho**2 / kq)
    alpha = k1 * (1 + f * rho / kq) - c
    np.testing.assert_allclose(L.structural[0, 0], 2 * k1 * kq / (k1 + kq), rtol=1e-9)
    np.testing.assert_allclose(L.total[0, 0], 2 * (k1 - c) * kq / (alpha + kq), rtol=1e-7)
    np.testing.assert_allclose(L.total[2, 2], L.total[0, 0], rtol=1e-9)  # z like x
    np.testing.assert_allclose(L.geometric[1, 1], 0.0, atol=1e-6 * c)  # the squeeze axis


def test_limit_cases() -> None:
    R, f = 0.05, 3.0
    lam = np.array([0, 0, f, 0, 0, f])
    grasp, state = sphere_grasp(R, "sphere", 0.01)
    # rigid fingers: K_geom = −K_Gu whatever the contact springs (rigid contacts: k → ∞)
    Kg = [dc.loaded_object_stiffness(grasp, state, sphere_model(grasp, k, 1e14), lam).geometric
          for k in (10.0, 1e3, 1e6)]
    T = dc.geometric_terms(grasp, state, lam)
    for K in Kg:
        np.testing.assert_allclose(K, -T.G_u, atol=1e-6 * f / R)
    # compliant fingers: the geometric term tends to −K_Gu as the joints stiffen, like 1/k_q
    err = [np.abs(dc.loaded_object_stiffness(grasp, state, sphere_model(grasp, 800.0, kq),
                                             lam).geometric + T.G_u).max()
           for kq in (1e5, 1e6, 1e7)]
    assert err[0] > 1e-3 * f / R
    np.testing.assert_allclose([err[0] / err[1], err[1] / err[2]], 10.0, rtol=0.02)
    # flat fingertips: the force keeps its direction, no geometric term (ρ → ∞ of −2f/(R + ρ))
    grasp, state = sphere_grasp(R, "plane")
    L = dc.loaded_object_stiffness(grasp, state, sphere_model(grasp, 800.0, 1e12), lam)
    np.testing.assert_allclose(L.geometric, 0.0, atol=1e-6 * f / R)


def test_batched_states_equal_one_by_one() -> None:
    R, f = 0.05, 3.0
    grasp, state = sphere_grasp(R, "sphere", 0.01)
    # rotations about the centre keep the contacts
    g_po = np.stack([se3.exp([0, 0, 0, 0.1 * i, 0.0, 0.05 * i]) for i in range(3)])
    states = grasp.state(g_po, dict(zip("ab", state.finger_configs, strict=True)),
                         check_closure=False)
    lam = np.array([[0, 0, f, 0, 0, f], [0.1, 0, f, 0, -0.1, f], [0, 0, 2 * f, 0, 0, 2 * f]])
    model = sphere_model(grasp, 800.0, 500.0)
    L = dc.loaded_object_stiffness(grasp, states, model, lam)
    assert L.total.shape == (3, 6, 6)
    for i in range(3):
        one = grasp.state(g_po[i], list(state.finger_configs), states.eta[i],
                          check_closure=False)
        Li = dc.loaded_object_stiffness(grasp, one, model, lam[i])
        np.testing.assert_allclose(L.total[i], Li.total, rtol=1e-9, atol=1e-9)
    # contact forces with more batch axes than the state
    Lf = dc.loaded_object_stiffness(grasp, state, model, lam[:, None, :])
    assert Lf.total.shape == (3, 1, 6, 6)
    for i in range(3):
        np.testing.assert_allclose(Lf.total[i, 0], dc.loaded_object_stiffness(
            grasp, state, model, lam[i]).total, rtol=1e-9, atol=1e-9)


def test_bad_input() -> None:
    grasp, state = mixed_grasp()
    model = mixed_model(grasp, False)
    with pytest.raises(ShapeError, match="contact_forces"):
        dc.loaded_object_stiffness(grasp, state, model, np.zeros(6))
    with pytest.raises(ArgumentError, match="GraspState"):
        dc.geometric_terms(grasp, "state", np.zeros(7))
    with pytest.raises(ArgumentError, match="step"):
        dc.geometric_terms(grasp, state, np.zeros(7), step=0.5)
    with pytest.raises(ArgumentError, match="GeometricTerms"):
        dc.geometric_stiffness(None, model)  # type: ignore[arg-type]
    T = dc.geometric_terms(grasp, state, LAM0)
    with pytest.raises(ShapeError, match=r"terms\.J_q"):
        dc.geometric_stiffness(dataclasses.replace(T, J_q=T.J_q[:-1]), model)
    # a preload whose K_Jq cancels the joint and contact springs: the hand buckles
    A0 = T.J.T @ model.K_s @ T.J + model.K_q
    with pytest.raises(ArgumentError, match="buckling"):
        dc.geometric_stiffness(dataclasses.replace(T, J_q=-A0), model)


def test_point_contact_finger_terms_in_closed_form() -> None:
    """Point contacts, a second route: the contact frame moves with its link by
    V_c = Ad_{g_cl} J_pl Δq, so K_Gq Δq = −Ad_{g_co}ᵀ ad_{V_c}ᵀ F_c (F_c = H_iᵀ λ_i); the joint
    torques J_plᵀ W_l (W_l = Ad_{g_cl}ᵀ F_c fixed) change through the body Jacobian,
    ∂J_i/∂θ_k = ad_{J_i} J_k for i < k (Lynch & Park, Modern Robotics §5.1); a free
    fingertip's J_pl = I does not change."""
    grasp, state = mixed_grasp()
    T = dc.geometric_terms(grasp, state, LAM0)
    kin = grasp.kinematics(state)
    rows = dc.contact_rows(grasp)
    G_q = np.zeros((6, grasp.n))
    J_q = np.zeros((grasp.n, grasp.n))
    off = 0
    for k, (c, r) in enumerate(zip(grasp.contacts, rows, strict=True)):
        F_c = np.zeros(6)
        F_c[list(r)] = LAM0[off:off + len(r)]
        off += len(r)
        cols = grasp.columns(c.finger)
        g_cl = se3.inverse(kin.g_link_contact[k])
        g_co = se3.inverse(kin.g_palm_contact[k]) @ state.object_pose
        J_pl = kin.J_pf[k]
        for j in range(J_pl.shape[1]):
            V_c = se3.adjoint(g_cl) @ J_pl[:, j]
            G_q[:, cols.start + j] = -se3.adjoint(g_co).T @ se3.ad(V_c).T @ F_c
        W = se3.adjoint(g_cl).T @ F_c
        if grasp.finger(c.finger).config_shape != (4, 4):
            for i in range(J_pl.shape[1]):
                for kk in range(i + 1, J_pl.shape[1]):
                    J_q[cols.start + i, cols.start + kk] = (se3.ad(J_pl[:, i]) @ J_pl[:, kk]) @ W
    np.testing.assert_allclose(T.G_q, G_q, atol=1e-8 * np.abs(G_q).max())
    np.testing.assert_allclose(T.J_q, J_q, atol=1e-8 * np.abs(J_q).max())
    assert np.abs(J_q).max() > 1e-3  # the chain's torques do change


# ------------------------------------------- the loaded grasp's quasi-static responses

def _loaded_equilibrium(grasp, state, model, lam0, zr, dw, jac=None):
    """The nonlinear equilibrium under the synergy reference zr and the wrench change dw.

    Unknowns the object's displacement u (g_po = g_po⁰ exp(u^)), δq and z (z = zr for rigid
    synergies); equations: the object balance (w₀ + dw) + G(u, q) λ(u, q) = 0 with w₀ = −G λ₀
    (object-frame components), the joints J_hᵀ λ = τ₀ + K_q (S z − δq) and the synergies
    Sᵀ K_q (S z − δq) = K_z (zr − z); the springs as :func:`_equilibrium_wrench`.  Returns
    (Δu, Δλ, Δq, Δτ, Δz, Δσ) and the Newton matrix (central differences at the start,
    reused: a chord method, the answer set by the residual alone).
    """
    kin0 = grasp.kinematics(state)
    g_oc0 = se3.inverse(state.object_pose)[None] @ kin0.g_palm_contact
    rows = dc.contact_rows(grasp)
    tau0 = kin0.J_h.T @ lam0
    w0 = -kin0.G @ lam0
    n, rigid = model.n, model.K_z is None
    nz = 0 if rigid else model.n_z

    def at(x):
        u, dq = x[:6], x[6:6 + n]
        z = zr if rigid else x[6 + n:]
        g_po = state.object_pose @ se3.exp(u)
        kin, lam = _springs(grasp, state, model, lam0, g_oc0, rows, g_po, dq)
        return kin, lam, u, dq, z

    def residual(x):
        kin, lam, _, dq, z = at(x)
        tau = model.K_q @ (model.S @ z - dq)
        r = [w0 + dw + kin.G @ lam, kin.J_h.T @ lam - tau0 - tau]
        if not rigid:
            r.append(model.S.T @ tau - model.K_z @ (zr - z))
        return np.concatenate(r)

    x = np.zeros(6 + n + nz)
    if jac is None:
        jac = np.stack([(residual(x + 1e-7 * e) - residual(x - 1e-7 * e)) / 2e-7
                        for e in np.eye(x.size)], axis=-1)
    for _ in range(30):
        r = residual(x)
        if np.abs(r).max() < 1e-13:
            break
        x = x - np.linalg.solve(jac, r)
    assert np.abs(residual(x)).max() < 1e-12
    _, lam, u, dq, z = at(x)
    tau = model.K_q @ (model.S @ z - dq)
    return (u, lam - lam0, dq, tau, z, model.S.T @ tau), jac


@pytest.mark.parametrize("synergies", [False, True])
def test_loaded_responses_are_the_derivatives_of_the_equilibrium(synergies: bool) -> None:
    """Each column of the loaded maps (Δz_r and Δw inputs) against central differences of the
    nonlinear equilibrium; without the geometric terms they are not matched."""
    grasp, state = mixed_grasp()
    model = mixed_model(grasp, synergies)
    maps = dc.loaded_quasistatic_maps(grasp, state, model, LAM0)
    kin = grasp.kinematics(state)
    plain = dc.quasistatic_maps(kin.G, kin.J_h, model)
    names = ("u", "lam", "q", "tau", "z", "sigma")
    jac, worst_plain = None, 0.0
    for inp, size in (("reference", model.n_z), ("wrench", 6)):
        for col in range(size):
            e = np.eye(size)[col]
            lin = getattr(maps, inp)  # a step moving the object and the joints by ~1e-6
            h = 1e-6 / max(np.abs(lin.u[:, col]).max(), np.abs(lin.q[:, col]).max())
            args = [(h * e, np.zeros(6)), (-h * e, np.zeros(6))] if inp == "reference" \
                else [(np.zeros(model.n_z), h * e), (np.zeros(model.n_z), -h * e)]
            (plus, jac), (minus, _) = [_loaded_equilibrium(grasp, state, model, LAM0, zr, dw,
                                                           jac) for zr, dw in args]
            for k, a, b in zip(names, plus, minus, strict=True):
                fd = (a - b) / (2 * h)
                mine = getattr(getattr(maps, inp), k)[:, col]
                scale = np.abs(getattr(getattr(maps, inp), k)).max()
                np.testing.assert_allclose(mine, fd, atol=1e-6 * scale, err_msg=f"{inp} {k}")
                if scale > 0:  # (rigid synergies: Δz of a wrench is 0, exactly)
                    other = getattr(getattr(plain, inp), k)[:, col]
                    worst_plain = max(worst_plain, np.abs(other - fd).max() / scale)
    assert worst_plain > 1e-3  # the geometric terms matter here


@pytest.mark.parametrize("synergies", [False, True])
def test_loaded_maps_zero_preload_and_second_route(synergies: bool) -> None:
    """λ₀ = 0: the unloaded maps (all terms vanish, M = I); a preload: the loaded K' is
    loaded_object_stiffness's total (the block elimination), and the response tends to the
    unloaded one linearly as the preload shrinks."""
    grasp, state = mixed_grasp()
    model = mixed_model(grasp, synergies)
    kin = grasp.kinematics(state)
    plain = dc.quasistatic_maps(kin.G, kin.J_h, model)
    names = ("u", "lam", "q", "tau", "z", "sigma")

    def diff(maps):
        return max(np.abs(getattr(getattr(maps, i), k) - getattr(getattr(plain, i), k)).max()
                   / max(np.abs(getattr(getattr(plain, i), k)).max(), 1e-300)
                   for i in ("reference", "wrench") for k in names)  # (rigid Δz of Δw: 0)

    assert diff(dc.loaded_quasistatic_maps(grasp, state, model, np.zeros(7))) < 1e-12
    d = [diff(dc.loaded_quasistatic_maps(grasp, state, model, s * LAM0))
         for s in (1e-3, 1e-4, 1e-5)]
    np.testing.assert_allclose([d[0] / d[1], d[1] / d[2]], 10.0, rtol=0.05)
    maps = dc.loaded_quasistatic_maps(grasp, state, model, LAM0)
    L = dc.loaded_object_stiffness(grasp, state, model, LAM0)
    np.testing.assert_allclose(maps.stiffness, L.total, atol=1e-12 * np.abs(L.total).max())
    # Δw = K' Δu for the wrench input; quasistatic with the terms applies the same maps
    np.testing.assert_allclose(maps.stiffness @ maps.wrench.u, np.eye(6), atol=1e-10)
    zr = np.linspace(-0.01, 0.02, model.n_z)
    dw = np.array([0.1, -0.2, 0.3, 0.01, 0.02, -0.01])
    sol = dc.quasistatic(L.terms.G, L.terms.J, model, zr, dw, geometric=L.terms)
    np.testing.assert_allclose(sol.delta_q, maps.reference.q @ zr + maps.wrench.q @ dw,
                               rtol=1e-12, atol=1e-15)


def test_loaded_response_matches_syngrasps_joint_terms() -> None:
    """SGquasistatic takes K_Ju and K_Jq (hand.Kju, hand.Kjq; it cannot compute them, and has
    no K_Gu, K_Gq): with K_Gu = K_Gq = 0 its route U_q = Jᵀ P_q + K_Jq + K_Ju V_q agrees."""
    grasp, state = mixed_grasp()
    model = mixed_model(grasp, True)
    T = dc.geometric_terms(grasp, state, LAM0)
    T = dataclasses.replace(T, G_u=np.zeros((6, 6)), G_q=np.zeros((6, grasp.n)))
    G, J, Ks, Kq, Kz, S = T.G, T.J, model.K_s, model.K_q, model.K_z, model.S
    GKG = G @ Ks @ G.T
    Pq = (np.eye(G.shape[1]) - Ks @ G.T @ np.linalg.inv(GKG) @ G) @ Ks @ J
    Vq = np.linalg.inv(GKG) @ G @ Ks @ J
    Uq = J.T @ Pq + T.J_q + T.J_u @ Vq
    X = np.linalg.inv(Uq + Kq) @ Kq
    Z = S.T @ Uq @ X @ S
    Y = np.linalg.inv(Z + Kz) @ Kz
    ref = dc.quasistatic_maps(G, J, model, geometric=T).reference
    for mine, theirs in ((ref.u, Vq @ X @ S @ Y), (ref.lam, Pq @ X @ S @ Y),
                         (ref.tau, Uq @ X @ S @ Y), (ref.q, X @ S @ Y), (ref.z, Y),
                         (ref.sigma, Z @ Y)):
        np.testing.assert_allclose(mine, theirs, rtol=1e-9, atol=1e-9 * np.abs(theirs).max())


@pytest.mark.parametrize("kq", [1e2, 1e4])
def test_squeezed_sphere_wrench_response_closed_form(kq: float) -> None:
    """Surface contacts: a tangential force on the squeezed sphere moves it by F / K_xx, K_xx
    the closed form of test_squeezed_sphere_with_compliant_fingertips (softer than the
    springs' 2 k′ k_q/(k′ + k_q)); along the squeeze the springs in series, 2 k k_q/(k + k_q).
    Soft fingers: their torsional springs restrain the rotation about the squeeze axis."""
    R, rho, f, k = 0.05, 0.01, 3.0, 800.0
    grasp, state = sphere_grasp(R, "sphere", rho, "pure_rolling")  # (restrained about y)
    model = dc.StiffnessModel.build(dc.contact_stiffness(dc.contact_rows(grasp), k,
                                                         torsional=0.5), kq * np.eye(12))
    maps = dc.loaded_quasistatic_maps(grasp, state, model, np.array([0, 0, f, 0, 0, 0, f, 0]))
    c = f / (R + rho)
    k1 = k / (1 + k * rho**2 / kq)
    alpha = k1 * (1 + f * rho / kq) - c
    Kxx = 2 * (k1 - c) * kq / (alpha + kq)
    np.testing.assert_allclose(maps.wrench.u[0, 0], 1 / Kxx, rtol=1e-7)
    np.testing.assert_allclose(maps.wrench.u[2, 2], 1 / Kxx, rtol=1e-7)
    np.testing.assert_allclose(maps.wrench.u[1, 1], (k + kq) / (2 * k * kq), rtol=1e-7)


def test_loaded_maps_bad_input() -> None:
    grasp, state = mixed_grasp()
    model = mixed_model(grasp, False)
    kin = grasp.kinematics(state)
    with pytest.raises(ArgumentError, match="GeometricTerms"):
        dc.quasistatic_maps(kin.G, kin.J_h, model, geometric="terms")  # type: ignore[arg-type]
    T = dc.geometric_terms(grasp, state, LAM0)
    # K_Jq cancelling the joint springs: the loaded hand buckles
    with pytest.raises(ArgumentError, match="buckling"):
        dc.quasistatic_maps(T.G, T.J, model, geometric=dataclasses.replace(T, J_q=-model.K_q))
    # K_Gu cancelling the springs' stiffness: the object is not restrained
    K = dc.object_stiffness(T.G, T.J, model)
    zero = dataclasses.replace(T, G_q=0 * T.G_q, J_u=0 * T.J_u, J_q=0 * T.J_q, G_u=K)
    with pytest.raises(ArgumentError, match="singular values of K \\+ K_geometric"):
        dc.quasistatic_maps(T.G, T.J, model, geometric=zero)


def test_loaded_maps_of_batched_states_equal_one_by_one() -> None:
    R, f = 0.05, 3.0
    grasp, state = sphere_grasp(R, "sphere", 0.01, "pure_rolling")
    g_po = np.stack([se3.exp([0, 0, 0, 0.1 * i, 0.0, 0.05 * i]) for i in range(3)])
    states = grasp.state(g_po, dict(zip("ab", state.finger_configs, strict=True)),
                         check_closure=False)
    lam = np.array([[0, 0, f, 0, 0, 0, f, 0], [0.1, 0, f, 0.01, -0.1, 0, f, 0],
                    [0, 0, 2 * f, 0, 0, 0, 2 * f, 0]])
    model = dc.StiffnessModel.build(dc.contact_stiffness(dc.contact_rows(grasp), 800.0,
                                                         torsional=0.5), 500.0 * np.eye(12))
    maps = dc.loaded_quasistatic_maps(grasp, states, model, lam)
    assert maps.reference.q.shape == (3, 12, 12) and maps.wrench.u.shape == (3, 6, 6)
    for i in range(3):
        one = grasp.state(g_po[i], list(state.finger_configs), states.eta[i],
                          check_closure=False)
        mi = dc.loaded_quasistatic_maps(grasp, one, model, lam[i])
        for inp in ("reference", "wrench"):
            for k in ("u", "lam", "q", "tau", "z", "sigma"):
                b = getattr(getattr(mi, inp), k)
                np.testing.assert_allclose(getattr(getattr(maps, inp), k)[i], b, rtol=1e-9,
                                           atol=1e-9 * np.abs(b).max())


def test_loaded_contact_compliance_singular_is_refused() -> None:
    """K_Jq making J M C_h Jᵀ cancel K_s⁻¹ along a contact row: refused, not inverted."""
    grasp, state = mixed_grasp()
    model = mixed_model(grasp, False)
    T = dc.geometric_terms(grasp, state, LAM0)
    J, Ch, Cs = T.J, model.C_q, model.C_s
    # K_Jq with M C_h = (K_q + K_Jq)⁻¹ = X = C_h − μ J⁺ v vᵀ J⁺ᵀ, (μ, v) the smallest
    # eigenpair of the unloaded C₀ = C_s + J C_h Jᵀ: then C = C₀ − μ v vᵀ, singular along v
    w, V = np.linalg.eigh(Cs + J @ Ch @ J.T)
    Jp = np.linalg.pinv(J)
    X = Ch - w[0] * Jp @ np.outer(V[:, 0], V[:, 0]) @ Jp.T
    lo = dataclasses.replace(T, J_q=np.linalg.inv(X) - model.K_q)
    sv = np.linalg.svd(Cs + J @ X @ J.T, compute_uv=False)
    assert sv[-1] < 1e-12 * sv[0] and sv[-2] > 1e-6 * sv[0]  # singular on one direction
    with pytest.raises(ArgumentError, match="loaded contacts' compliance"):
        dc.quasistatic_maps(T.G, T.J, model, geometric=lo)
