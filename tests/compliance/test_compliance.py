"""dexkin.compliance against closed forms, the full block system and SynGrasp's elimination."""

from __future__ import annotations

import numpy as np
import pytest

import dexkin.compliance as dc
from dexkin.exceptions import ArgumentError, ShapeError
from dexkin.fingers import FreeFinger
from dexkin.grasp import Grasp, PointContact
from dexkin.lie import se3


def hat(p: np.ndarray) -> np.ndarray:
    return np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])


def point_grasp(points: list[np.ndarray], model: str = "rolling") -> Grasp:
    """Free fingertips at ``points`` (palm = object frame), each touching at its own origin."""
    fingers = [FreeFinger(f"f{i}") for i in range(len(points))]
    contacts = [PointContact(f"f{i}", model, np.zeros(3), -p / np.linalg.norm(p))
                for i, p in enumerate(points)]
    return Grasp(fingers, contacts)


def kinematics(grasp: Grasp, points: list[np.ndarray]):
    poses = {f"f{i}": se3.from_rotation_translation(np.eye(3), p) for i, p in enumerate(points)}
    return grasp.kinematics(grasp.state(np.eye(4), poses))


def random_problem(rng: np.random.Generator, c: int = 9, n: int = 8, nz: int = 3,
                   batch: tuple[int, ...] = ()) -> tuple[np.ndarray, np.ndarray, dc.StiffnessModel]:
    G = rng.normal(size=batch + (6, c))
    J = rng.normal(size=batch + (c, n))
    A = rng.normal(size=(c, c))
    B = rng.normal(size=(n, n))
    Cz = rng.normal(size=(nz, nz))
    model = dc.StiffnessModel.build(A @ A.T + c * np.eye(c), B @ B.T + n * np.eye(n),
                                    rng.normal(size=(n, nz)), Cz @ Cz.T + nz * np.eye(nz))
    return G, J, model


# ------------------------------------------------------------------------------ closed forms

def test_one_point_contact_on_a_sphere() -> None:
    """K = k_eff [[I, −p̂], [p̂, −p̂²]], k_eff the contact and joint springs in series."""
    p = np.array([0.3, -0.4, 1.2])
    p *= 0.7 / np.linalg.norm(p)  # a point of the sphere of radius 0.7
    g = point_grasp([p])
    kin = kinematics(g, [p])
    k, kq = 250.0, 40.0
    model = dc.StiffnessModel.build(dc.contact_stiffness(dc.contact_rows(g), k), kq * np.eye(6))
    K = dc.object_stiffness(kin.G, kin.J_h, model)
    keff = 1.0 / (1.0 / k + 1.0 / kq)
    P = hat(p)
    np.testing.assert_allclose(K, keff * np.block([[np.eye(3), -P], [P, -P @ P]]), atol=1e-10)


def test_symmetric_two_finger_grasp_by_hand() -> None:
    """Opposed hard fingers at ±r x: K = diag(2k, 2k, 2k, 0, 2kr², 2kr²)."""
    r, k = 0.05, 800.0
    pts = [np.array([r, 0, 0]), np.array([-r, 0, 0])]
    g = point_grasp(pts)
    kin = kinematics(g, pts)
    model = dc.StiffnessModel.build(dc.contact_stiffness(dc.contact_rows(g), [k, k]),
                                    1e12 * np.eye(12))
    K = dc.object_stiffness(kin.G, kin.J_h, model)
    np.testing.assert_allclose(K, np.diag([2 * k, 2 * k, 2 * k, 0, 2 * k * r**2, 2 * k * r**2]),
                               atol=1e-6)


def test_soft_fingers_carry_their_torsional_row() -> None:
    """Soft fingers (pure_rolling: rows v_x, v_y, v_z, ω_z) add 2 k_t about the grasp axis."""
    r, k, kt = 0.05, 800.0, 0.3
    pts = [np.array([r, 0, 0]), np.array([-r, 0, 0])]
    g = point_grasp(pts, "pure_rolling")
    assert dc.contact_rows(g) == ((0, 1, 2, 5), (0, 1, 2, 5))
    kin = kinematics(g, pts)
    Ks = dc.contact_stiffness(dc.contact_rows(g), k, torsional=kt)
    np.testing.assert_allclose(np.diag(Ks), [k, k, k, kt] * 2)
    model = dc.StiffnessModel.build(Ks, 1e12 * np.eye(12))
    K = dc.object_stiffness(kin.G, kin.J_h, model)
    np.testing.assert_allclose(K, np.diag([2 * k, 2 * k, 2 * k, 2 * kt, 2 * k * r**2,
                                           2 * k * r**2]), atol=1e-6)
    # now restrained: the response to a torque about x is a rotation 1 / (2 k_t)
    sol = dc.quasistatic(kin.G, kin.J_h, model, wrench=[0, 0, 0, 1.0, 0, 0])
    np.testing.assert_allclose(sol.delta_u, [0, 0, 0, 1 / (2 * kt), 0, 0], atol=1e-8)
    with pytest.raises(ArgumentError, match="torsional"):
        dc.contact_stiffness(dc.contact_rows(g), k)


def test_contact_frame_diagonal() -> None:
    Ks = dc.contact_stiffness([(0, 1, 2), (2,), (0, 1, 2, 5)],
                              [[1.0, 2.0, 3.0], 4.0, [5, 6, 7, 8, 9, 10]])
    np.testing.assert_array_equal(np.diag(Ks), [1, 2, 3, 4, 5, 6, 7, 10])
    with pytest.raises(ShapeError):
        dc.contact_stiffness([(0, 1, 2)], [[1.0, 2.0]])
    with pytest.raises(ArgumentError):
        dc.contact_stiffness([(0, 1, 2)], -1.0)


# ------------------------------------------------------------------ the full block system

def block_solution(G, J, model, dzr, dw):
    """Solve the six linearized equations as one square system (unknowns stacked)."""
    c, n, nz = model.c, model.n, model.n_z
    S, Ks, Kq = model.S, model.K_s, model.K_q
    Kz = model.K_z
    sizes = [6, c, n, nz, n, nz]  # Δu, Δλ, Δq, Δτ... ordered u, lam, q, tau, z, sigma
    sizes = [6, c, n, n, nz, nz]
    off = np.cumsum([0] + sizes)
    N = off[-1]
    M = np.zeros((N, N))
    rhs = np.zeros(N)
    U, L, Q, T, Z, Sg = (slice(off[i], off[i + 1]) for i in range(6))
    r = iter(range(6))
    rows = [slice(off[i], off[i + 1]) for i in range(6)]
    # balance (6): G Δλ = −Δw
    R = rows[next(r)]
    M[R, L] = G
    rhs[R] = -dw
    # springs at the contacts (c): Δλ − K_s J Δq + K_s Gᵀ Δu = 0
    R = slice(off[1], off[2])
    M[R, L] = np.eye(c)
    M[R, Q] = -Ks @ J
    M[R, U] = Ks @ G.T
    next(r)
    # joint torques (n): Δτ − Jᵀ Δλ = 0
    R = slice(off[2], off[3])
    M[R, T] = np.eye(n)
    M[R, L] = -J.T
    # joint springs (n): Δτ − K_q S Δz + K_q Δq = 0
    R = slice(off[3], off[4])
    M[R, T] = np.eye(n)
    M[R, Z] = -Kq @ S
    M[R, Q] = Kq
    # synergy forces (nz): Δσ − Sᵀ Δτ = 0
    R = slice(off[4], off[5])
    M[R, Sg] = np.eye(nz)
    M[R, T] = -S.T
    # synergy springs (nz): Δσ + K_z Δz = K_z Δz_r
    R = slice(off[5], off[6])
    M[R, Sg] = np.eye(nz)
    M[R, Z] = Kz
    rhs[R] = Kz @ dzr
    x = np.linalg.solve(M, rhs)
    return {k: x[s] for k, s in zip(("u", "lam", "q", "tau", "z", "sigma"), (U, L, Q, T, Z, Sg),
                                    strict=True)}


def test_quasistatic_equals_the_block_system() -> None:
    rng = np.random.default_rng(3)
    G, J, model = random_problem(rng)
    dzr, dw = rng.normal(size=model.n_z), rng.normal(size=6)
    sol = dc.quasistatic(G, J, model, dzr, dw)
    ref = block_solution(G, J, model, dzr, dw)
    for k, a in (("u", sol.delta_u), ("lam", sol.delta_lambda), ("q", sol.delta_q),
                 ("tau", sol.delta_tau), ("z", sol.delta_z), ("sigma", sol.delta_sigma)):
        np.testing.assert_allclose(a, ref[k], rtol=1e-10, atol=1e-10, err_msg=k)
    # and K is the stiffness: with Δz_r = 0, Δw = K Δu
    K = dc.object_stiffness(G, J, model)
    np.testing.assert_allclose(K @ dc.quasistatic(G, J, model, wrench=dw).delta_u, dw,
                               rtol=1e-10, atol=1e-10)


def test_synergy_response_matches_syngrasps_elimination() -> None:
    """SGquasistatic's route (P_q, V_q, U_q, X, Z, Y; no geometric terms), written again here."""
    rng = np.random.default_rng(11)
    G, J, model = random_problem(rng, c=12, n=10, nz=4)
    Ks, Kq, Kz, S = model.K_s, model.K_q, model.K_z, model.S
    GKG = G @ Ks @ G.T
    pinvGk = Ks @ G.T @ np.linalg.inv(GKG)
    Pq = (np.eye(model.c) - pinvGk @ G) @ Ks @ J
    Vq = np.linalg.inv(GKG) @ G @ Ks @ J
    Uq = J.T @ Pq
    X = np.linalg.inv(Uq + Kq) @ Kq
    Z = S.T @ Uq @ X @ S
    Y = np.linalg.inv(Z + Kz) @ Kz
    maps = dc.quasistatic_maps(G, J, model).reference
    for mine, theirs in ((maps.u, Vq @ X @ S @ Y), (maps.lam, Pq @ X @ S @ Y),
                         (maps.tau, Uq @ X @ S @ Y), (maps.q, X @ S @ Y), (maps.z, Y),
                         (maps.sigma, Z @ Y)):
        np.testing.assert_allclose(mine, theirs, rtol=1e-10, atol=1e-10)
    # SGgraspStiffness
    Kceq = np.linalg.inv(np.linalg.inv(Ks) + J @ np.linalg.inv(Kq) @ J.T
                         + J @ S @ np.linalg.inv(Kz) @ S.T @ J.T)
    np.testing.assert_allclose(dc.object_stiffness(G, J, model), G @ Kceq @ G.T, rtol=1e-10)


def test_batched_equals_one_by_one() -> None:
    rng = np.random.default_rng(5)
    G, J, model = random_problem(rng, batch=(2, 3))
    dzr = rng.normal(size=(2, 3, model.n_z))
    sol = dc.quasistatic(G, J, model, dzr)
    K = dc.object_stiffness(G, J, model)
    q = dc.quality_indices(G, J, model.S)
    for i in range(2):
        for j in range(3):
            one = dc.quasistatic(G[i, j], J[i, j], model, dzr[i, j])
            np.testing.assert_allclose(sol.delta_lambda[i, j], one.delta_lambda, rtol=1e-12,
                                       atol=1e-14)
            np.testing.assert_allclose(K[i, j], dc.object_stiffness(G[i, j], J[i, j], model),
                                       rtol=1e-12)
            qi = dc.quality_indices(G[i, j], J[i, j], model.S)
            np.testing.assert_allclose(q.singular_values[i, j], qi.singular_values, rtol=1e-12)


def test_an_unrestrained_object_is_reported() -> None:
    pts = [np.array([0.05, 0, 0]), np.array([-0.05, 0, 0])]
    g = point_grasp(pts)
    kin = kinematics(g, pts)
    model = dc.StiffnessModel.build(dc.contact_stiffness(dc.contact_rows(g), 1.0), np.eye(12))
    with pytest.raises(ArgumentError, match="does not restrain"):
        dc.quasistatic(kin.G, kin.J_h, model, wrench=[0, 0, 0, 1, 0, 0])


# ------------------------------------------------- rigid-body motions and internal forces

def test_rigid_body_motions_and_internal_forces() -> None:
    rng = np.random.default_rng(7)
    G, J, model = random_problem(rng, c=9, n=12, nz=10)  # more synergies than forces can use
    maps = dc.quasistatic_maps(G, J, model)
    rb = dc.rigid_body_motions(G, J, model)
    P = maps.reference.lam
    rank = np.linalg.matrix_rank(P, tol=1e-9 * np.linalg.norm(P, 2))
    assert rb.dim == model.n_z - rank == 10 - 3  # internal forces: c − 6 = 3
    Zr = rb.reference[:, :rb.dim]
    np.testing.assert_allclose(P @ Zr, 0, atol=1e-10)
    np.testing.assert_allclose(maps.reference.tau @ Zr, 0, atol=1e-10)  # SGrbMotions' Trb
    np.testing.assert_allclose(rb.object, maps.reference.u @ rb.reference, atol=1e-12)
    assert np.linalg.matrix_rank(rb.object) > 0  # they do move the object
    inf = dc.controllable_internal_forces(G, J, model)
    assert inf.dim == rank
    np.testing.assert_allclose(G @ inf.basis, 0, atol=1e-9)  # internal: self-balanced


def test_controllable_internal_forces_match_syngrasps_grasp_analysis() -> None:
    """SGgraspAnalysis' E = orth(A B₁), A = null(G), B = null([A, −J, Gᵀ]) (unit contact
    springs, rigid joints, S = I): dexkin's range of P with K_s = I, K_q → ∞; its V = null(J)
    and N = null(Jᵀ) are dexkin.analysis' null spaces."""
    import scipy.linalg as sl

    from dexkin.analysis.linalg import left_null_space, null_space

    rng = np.random.default_rng(21)
    G, J = rng.normal(size=(6, 9)), rng.normal(size=(9, 2))  # E: 3 + 8 − 9 = 2 of 3
    A = sl.null_space(G)
    B = sl.null_space(np.hstack([A, -J, G.T]))
    E = sl.orth(A @ B[:A.shape[1]])
    model = dc.StiffnessModel.build(np.eye(9), 1e12 * np.eye(2))
    inf = dc.controllable_internal_forces(G, J, model)
    assert inf.dim == E.shape[1] == 2
    np.testing.assert_allclose(inf.basis @ inf.basis.T, E @ E.T, atol=1e-9)
    J4 = rng.normal(size=(9, 4)) @ rng.normal(size=(4, 12))  # rank 4: V of 8, N of 5
    for mine, theirs, dim in ((null_space(J4), sl.null_space(J4), 8),
                              (left_null_space(J4), sl.null_space(J4.T), 5)):
        assert mine.shape[1] == theirs.shape[1] == dim
        np.testing.assert_allclose(mine @ mine.T, theirs @ theirs.T, atol=1e-10)


def test_friction_check_matches_syngrasps_check_friction() -> None:
    """SGcheckFriction (hard fingers, margin k = 0): contact i passes when
    λ_iᵀ n_i ≥ α ‖λ_i‖, α = cos(atan μ); dexkin.stability.friction.in_exact_cone the same on
    λ = −G⁺ w + E y with E = controllable_internal_forces' basis (contact frames: n = e_z)."""
    from dexkin.stability.friction import in_exact_cone

    rng = np.random.default_rng(13)
    G, J, model = random_problem(rng, c=9, n=12, nz=10)
    E = dc.controllable_internal_forces(G, J, model).basis
    mu = 0.6
    alpha = 1 / np.sqrt(1 + mu**2)
    outcomes = []
    for _ in range(50):
        lam = -np.linalg.pinv(G) @ rng.normal(size=6) + E @ rng.normal(size=E.shape[1])
        lam[[2, 5, 8]] += rng.uniform(0, 3, size=3)  # some squeezes pass
        li = lam.reshape(3, 3)
        theirs = li[:, 2] - alpha * np.linalg.norm(li, axis=1) >= 0
        np.testing.assert_array_equal(in_exact_cone(li, mu), theirs)
        outcomes += theirs.tolist()
    assert 10 < sum(outcomes) < len(outcomes) - 10  # both outcomes are tested


# ------------------------------------------------------------ manipulability and quality

def test_kinematic_manipulability_is_the_svd_of_the_rigid_body_map() -> None:
    rng = np.random.default_rng(8)
    G, J, model = random_problem(rng, c=9, n=12, nz=10)
    km = dc.kinematic_manipulability(G, J, model)
    rb = dc.rigid_body_motions(G, J, model)
    s = np.linalg.svd(rb.object[:, :rb.dim], compute_uv=False)
    want = np.concatenate([s**2, np.zeros(int(rb.dim) - s.size)])  # 7 motions, 6 object dims
    np.testing.assert_allclose(km.eigenvalues, want, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(km.axes, axis=0) ** 2, km.eigenvalues, rtol=1e-9,
                               atol=1e-12)


def test_force_manipulability_inverts_the_synergy_force_map() -> None:
    rng = np.random.default_rng(9)
    G, J, model = random_problem(rng, c=9, n=8, nz=3)
    fm = dc.force_manipulability(G, J, model)
    Sig = dc.quasistatic_maps(G, J, model).wrench.sigma  # (n_z, 6): Δw ↦ Δσ
    s = np.linalg.svd(Sig, compute_uv=False)
    assert fm.dim == 3 and fm.dim_unloaded == 3
    np.testing.assert_allclose(fm.eigenvalues, np.sort(1 / s**2)[::-1], rtol=1e-9)
    # each axis Δw produces a unit synergy force change
    np.testing.assert_allclose(np.linalg.norm(Sig @ fm.axes, axis=0), 1.0, rtol=1e-9)


def test_manipulability_in_weighted_metrics() -> None:
    """SynGrasp's metrics W_u, W_z (W_w, W_σ): the pencil's eigenvalues are the squared singular
    values of C_o Γ_o R⁻¹ (W_o = C_oᵀ C_o, C_i Γ_i = Q R), the axes have W-norms √λ and 1."""
    rng = np.random.default_rng(12)
    G, J, model = random_problem(rng, c=9, n=12, nz=10)

    def spd(k):
        A = rng.normal(size=(k, k))
        return A @ A.T + k * np.eye(k)

    def squared_sv(Wo, out, Wi, inp):
        R = np.linalg.qr(np.linalg.cholesky(Wi).T @ inp, mode="r")
        s = np.linalg.svd(np.linalg.cholesky(Wo).T @ out @ np.linalg.inv(R), compute_uv=False)
        return np.concatenate([s**2, np.zeros(inp.shape[1] - s.size)])

    Wu, Wz = spd(6), spd(model.n_z)
    km = dc.kinematic_manipulability(G, J, model, W_u=Wu, W_z=Wz)
    rb = dc.rigid_body_motions(G, J, model)
    d = int(rb.dim)
    want = squared_sv(Wu, rb.object[:, :d], Wz, rb.reference[:, :d])
    np.testing.assert_allclose(km.eigenvalues, want, rtol=1e-8, atol=1e-12 * want.max())
    assert not np.allclose(want, dc.kinematic_manipulability(G, J, model).eigenvalues)
    np.testing.assert_allclose(np.einsum("ik,ij,jk->k", km.axes, Wu, km.axes), km.eigenvalues,
                               rtol=1e-8, atol=1e-12 * want.max())
    np.testing.assert_allclose(np.einsum("ik,ij,jk->k", km.inputs, Wz, km.inputs), 1.0,
                               rtol=1e-8)
    G, J, model = random_problem(rng, c=9, n=8, nz=3)
    Ww, Ws = spd(6), spd(3)
    fm = dc.force_manipulability(G, J, model, W_w=Ww, W_s=Ws)
    Sig = dc.quasistatic_maps(G, J, model).wrench.sigma
    Rw = np.linalg.svd(Sig)[2][:3].T  # the wrenches that change Δσ (range of Σᵀ)
    np.testing.assert_allclose(fm.eigenvalues, squared_sv(Ww, Rw, Ws, Sig @ Rw), rtol=1e-8)
    np.testing.assert_allclose(np.einsum("ik,ij,jk->k", Sig @ fm.axes, Ws, Sig @ fm.axes), 1.0,
                               rtol=1e-8)


def test_quality_indices_against_numpy() -> None:
    rng = np.random.default_rng(10)
    G, J, model = random_problem(rng, c=9, n=8, nz=3)
    sG = np.linalg.svd(G, compute_uv=False)
    for JJ, k in ((J, 6), (J @ model.S, 3)):
        H = np.linalg.pinv(G).T @ JJ
        sH = np.linalg.svd(H, compute_uv=False)[:k]
        q = dc.quality_indices(G, J, None if JJ is J else model.S)
        np.testing.assert_allclose(q.min_singular_value, sG[-1], rtol=1e-10)
        np.testing.assert_allclose(q.isotropy, sG[-1] / sG[0], rtol=1e-10)
        np.testing.assert_allclose(q.distance_to_singular, sH[-1], rtol=1e-9)
        np.testing.assert_allclose(q.uniformity, sH[0] / sH[-1], rtol=1e-9)
        np.testing.assert_allclose(q.ellipsoid_volume, np.prod(sH), rtol=1e-9)
        if k == 6:
            np.testing.assert_allclose(q.ellipsoid_volume, np.sqrt(np.linalg.det(H @ H.T)),
                                       rtol=1e-9)
    with pytest.raises(ArgumentError, match="rank 6"):
        dc.quality_indices(G[:, :5], J[:5])


def test_the_solution_is_stationary_for_the_spring_energy() -> None:
    """Finite differences: V = ½‖J Δq − Gᵀ Δu‖²_{K_s} + ½‖S Δz − Δq‖²_{K_q} + ½‖Δz_r − Δz‖²_{K_z}
    − Δwᵀ Δu has a zero gradient at the quasi-static solution (and not next to it)."""
    rng = np.random.default_rng(12)
    G, J, model = random_problem(rng, c=9, n=7, nz=3)
    dzr, dw = rng.normal(size=3), rng.normal(size=6)
    sol = dc.quasistatic(G, J, model, dzr, dw)

    def energy(x: np.ndarray) -> float:
        u, q, z = x[:6], x[6:13], x[13:]
        es, eq, ez = J @ q - G.T @ u, model.S @ z - q, dzr - z
        return float(0.5 * es @ model.K_s @ es + 0.5 * eq @ model.K_q @ eq
                     + 0.5 * ez @ model.K_z @ ez - dw @ u)

    def grad(x: np.ndarray, h: float = 1e-6) -> np.ndarray:
        return np.array([(energy(x + h * e) - energy(x - h * e)) / (2 * h) for e in np.eye(x.size)])

    x = np.concatenate([sol.delta_u, sol.delta_q, sol.delta_z])
    assert np.abs(grad(x)).max() < 1e-6
    assert np.abs(grad(x + 1e-2 * rng.normal(size=x.size))).max() > 1e-3


def test_small_units_are_valid_and_the_floor_is_relative() -> None:
    # Stiffness in kN/mm-like small numbers: equal entries are well conditioned, however small.
    K = dc.joint_stiffness(1e-12, 3)
    np.testing.assert_array_equal(K, 1e-12 * np.eye(3))
    model = dc.StiffnessModel.build(1e-12 * np.eye(3), 1e-12 * np.eye(3))
    np.testing.assert_allclose(model.C_q, 1e12 * np.eye(3), rtol=1e-15)
    with pytest.raises(ArgumentError, match="joint stiffness must be positive definite"):
        dc.joint_stiffness([1.0, 1.0, 1e-17], 3)
    with pytest.raises(ArgumentError, match="joint stiffness must be positive definite"):
        dc.joint_stiffness([-1e-12, -1e-12], 2)


def test_a_bad_synergy_stiffness_is_named_as_such() -> None:
    with pytest.raises(ArgumentError, match="synergy stiffness must be positive definite"):
        dc.StiffnessModel.build(np.eye(3), np.eye(2), np.ones((2, 1)), [-1.0])


def test_a_compliance_beyond_double_precision_is_refused() -> None:
    # J S K_z⁻¹ Sᵀ Jᵀ ~ 1e18 next to K_s⁻¹ = 1: the inverse would have no correct digit.
    rng = np.random.default_rng(3)
    J = rng.normal(size=(3, 2))
    model = dc.StiffnessModel.build(np.eye(3), np.eye(2), 1e9 * np.ones((2, 1)), [1.0])
    with pytest.raises(ArgumentError, match="cannot be inverted in double precision"):
        dc.equivalent_contact_stiffness(J, model)
    # ... and the same springs with a sane S invert, equal to the explicit inverse.
    ok = dc.StiffnessModel.build(np.eye(3), np.eye(2), np.ones((2, 1)), [1.0])
    C = np.eye(3) + J @ J.T + J @ np.ones((2, 2)) @ J.T
    np.testing.assert_allclose(dc.equivalent_contact_stiffness(J, ok), np.linalg.inv(C),
                               rtol=1e-12, atol=1e-12)


def test_a_list_of_m_entries_is_read_per_contact() -> None:
    rows = [(0, 1, 2)] * 3
    K = dc.contact_stiffness(rows, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(np.diag(K), np.repeat([1.0, 2.0, 3.0], 3))
    K = dc.contact_stiffness(rows, [[1.0, 2.0, 3.0]] * 3)
    np.testing.assert_array_equal(np.diag(K), np.tile([1.0, 2.0, 3.0], 3))


def test_soft_fingers_side_by_side_with_syngrasps_formula() -> None:
    """SGquasistatic sizes the contact space ``nl = 3*size(object.cp,2)`` (three rows per
    contact): on soft fingers (four rows each) its formula fails as written, agrees with dexkin
    once nl is the number of rows, and the three-row model it presumes cannot restrain the
    rotation about the grasp axis that the torsional springs restrain (closed form)."""
    r, k, kt, kq = 0.05, 800.0, 0.3, 2000.0
    pts = [np.array([r, 0, 0]), np.array([-r, 0, 0])]
    S = np.zeros((12, 2))
    S[1, 0] = S[7, 0] = 1.0
    S[0, 1], S[6, 1] = -1.0, 1.0

    def syngrasp(G, J, model, nl):  # SGquasistatic's maps (no geometric terms), its nl
        Ks, Kq, Kz = model.K_s, model.K_q, model.K_z
        GKG = G @ Ks @ G.T
        Pq = (np.eye(nl) - Ks @ G.T @ np.linalg.inv(GKG) @ G) @ Ks @ J
        Vq = np.linalg.inv(GKG) @ G @ Ks @ J
        Uq = J.T @ Pq
        X = np.linalg.inv(Uq + Kq) @ Kq
        Y = np.linalg.inv(S.T @ Uq @ X @ S + Kz) @ Kz
        return Vq @ X @ S @ Y, Pq @ X @ S @ Y

    soft = point_grasp(pts, "pure_rolling")
    kin = kinematics(soft, pts)
    model = dc.StiffnessModel.build(dc.contact_stiffness(dc.contact_rows(soft), k, torsional=kt),
                                    kq, S=S, K_z=[50.0, 50.0])
    with pytest.raises(ValueError, match="broadcast"):  # eye(6) against the 8 x 8 rows
        syngrasp(kin.G, kin.J_h, model, 3 * len(pts))
    V, P = syngrasp(kin.G, kin.J_h, model, model.c)  # nl = the rows: the same maps
    maps = dc.quasistatic_maps(kin.G, kin.J_h, model)
    np.testing.assert_allclose(maps.reference.u, V, atol=1e-12)
    np.testing.assert_allclose(maps.reference.lam, P, atol=1e-10)
    # a torque about the grasp axis: the two torsional springs in series with the joints
    sol = dc.quasistatic(kin.G, kin.J_h, model, wrench=[0, 0, 0, 0.01, 0, 0])
    np.testing.assert_allclose(sol.delta_u, [0, 0, 0, 0.01 / (2 * kt * kq / (kt + kq)), 0, 0],
                               atol=1e-12)
    # SynGrasp's three rows per contact (hard fingers): G K_s Gᵀ is singular (its inverse in
    # SGquasistatic is of a rank-5 matrix) and nothing resists that torque
    hard = point_grasp(pts)
    kin3 = kinematics(hard, pts)
    model3 = dc.StiffnessModel.build(dc.contact_stiffness(dc.contact_rows(hard), k), kq, S=S,
                                     K_z=[50.0, 50.0])
    assert np.linalg.matrix_rank(kin3.G @ model3.K_s @ kin3.G.T) == 5
    with pytest.raises(ArgumentError, match="does not restrain"):
        dc.quasistatic(kin3.G, kin3.J_h, model3, wrench=[0, 0, 0, 0.01, 0, 0])
