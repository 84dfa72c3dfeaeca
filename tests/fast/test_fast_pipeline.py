"""dexkin.fast against the reference path: matrices, section 4 decisions, solves, backends."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dexkin import analysis as ref
from dexkin.app import build_scenario
from dexkin.exceptions import ChartDomainError, DexkinError, InvalidRotationError, ShapeError
from dexkin.fast import CompiledGrasp, UnsupportedGraspError
from dexkin.fast.analysis import analyse, solve_forward, solve_inverse
from dexkin.fast.pipeline import FastPipeline, numba_available
from dexkin.grasp import Grasp, GraspState, SurfaceContact
from dexkin.io import load_scenario
from dexkin.lie import se3
from dexkin.surfaces import Ellipsoid, Sphere, Torus
from helpers import articulated_grasp, six_joint_finger

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
HANDS = ["hand_four_finger_ellipsoid.yaml", "hand_three_finger_sphere.yaml",
         "hand_four_finger_cylinder.yaml"]


def _close(a, b, rtol: float = 1e-10) -> None:
    """Equal to 1e-10, relative to the larger of 1 and the reference's size."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape
    scale = max(1.0, float(np.max(np.abs(b)))) if b.size else 1.0
    np.testing.assert_allclose(a, b, rtol=0, atol=rtol * scale)


def _mixed_grasp() -> tuple[Grasp, GraspState]:
    """Two 6-joint arms on an ellipsoid: a torus tip (pure rolling) and a sphere tip
    (sliding, through Montana's equations) — non-uniform models, generic surfaces."""
    fingers = [six_joint_finger("a", -0.2), six_joint_finger("b", 0.2)]
    tip = se3.from_rotation_translation(np.eye(3), [0, 0, 0.02])
    contacts = [SurfaceContact("a", "pure_rolling", surface=Torus(0.05, 0.02), surface_pose=tip),
                SurfaceContact("b", "sliding", surface=Sphere(0.03))]
    g = Grasp(fingers, contacts, object_surface=Ellipsoid(0.12, 0.1, 0.08),
              object_surface_pose=se3.exp(np.array([0.01, 0.0, -0.02, 0.1, 0.2, 0.0])))
    th = np.array([0.1, 0.4, 0.05, 0.3, -0.2, 0.6])
    st = GraspState(se3.exp(np.array([0.0, 0.05, 0.42, 0.2, -0.1, 0.3])), (th, -th),
                    np.array([[0.3, 2.8, 0.4, 0.3, 0.5], [-0.2, 0.3, 0.1, -0.4, 1.2]]))
    return g, st


@pytest.fixture(scope="module", params=HANDS + ["mixed"])
def grasp_state(request):
    if request.param == "mixed":
        return _mixed_grasp()
    b = build_scenario(load_scenario(EXAMPLES / request.param))
    return b.grasp, b.state


def _random_states(grasp: Grasp, state: GraspState, shape: tuple[int, ...], seed: int = 0):
    """States near the scenario's (closure is not needed for the matrices)."""
    rng = np.random.default_rng(seed)
    th0 = np.concatenate(state.finger_configs)
    th = th0 + 0.2 * rng.standard_normal(shape + th0.shape)
    g = state.object_pose @ se3.exp(0.05 * rng.standard_normal(shape + (6,)))
    eta = state.eta + 0.01 * rng.standard_normal(shape + state.eta.shape)
    cols = [grasp.columns(f.name) for f in grasp.fingers]
    st = GraspState(g, tuple(th[..., c] for c in cols), eta)
    return th, g, eta, st


@pytest.mark.parametrize("shape", [(), (1,), (3, 2)])
def test_matrices_equal_reference(grasp_state, shape) -> None:
    grasp, state = grasp_state
    cg = CompiledGrasp(grasp)
    th, g, eta, st = _random_states(grasp, state, shape)
    kin = grasp.kinematics(st)
    for check in (True, False):
        fk = cg.evaluate(th, g, eta, check=check)
        for name in ("J_oc", "J_f", "G", "J_h", "g_palm_link", "g_link_obj", "g_palm_contact"):
            _close(getattr(fk, name), getattr(kin, name))
        assert fk.J_oc.shape == shape + (6 * grasp.m, 6 + grasp.cdof)
        for k in range(grasp.m):
            _close(fk.J_c[..., k, :, :], kin.J_c(k))
            _close(fk.J_gc[k], kin.J_gc(k))


def _compare_tests(cg, kin_fast, kin, tol=None) -> None:
    an = analyse(cg, kin_fast, tol)
    rm = ref.manipulable(kin.J_oc, kin.J_f, tol)
    rd = ref.kinematically_determined(kin.J_oc, kin.J_f, tol)
    np.testing.assert_array_equal(an.manipulability.manipulable, rm.manipulable)
    np.testing.assert_array_equal(an.manipulability.rank_J_f, rm.rank_J_f)
    np.testing.assert_array_equal(an.determinacy.determined, rd.determined)
    np.testing.assert_array_equal(an.determinacy.rank_J_oc, rd.rank_J_oc)
    np.testing.assert_array_equal(an.determinacy.any_theta_dot_feasible,
                                  rd.any_theta_dot_feasible)
    for a, b in zip(an.manipulability[1:], rm[1:], strict=True):
        _close(a, b)
    for a, b in zip(an.determinacy[3:5], rd[3:5], strict=True):
        _close(a, b)


def test_section4_tests_equal_reference(grasp_state) -> None:
    grasp, state = grasp_state
    cg = CompiledGrasp(grasp)
    th, g, eta, st = _random_states(grasp, state, (20,), seed=1)
    _compare_tests(cg, cg.evaluate(th, g, eta), grasp.kinematics(st))


def test_rank_decisions_at_the_tolerance(grasp_state) -> None:
    """An absolute tol just above / below a singular value flips the rank the same way."""
    grasp, state = grasp_state
    cg = CompiledGrasp(grasp)
    kin = grasp.kinematics(state)
    fk = cg.evaluate_state(state)
    s_f = np.linalg.svd(kin.J_f, compute_uv=False)
    s_oc = np.linalg.svd(kin.J_oc, compute_uv=False)
    for s in (s_f[-1], s_f[len(s_f) // 2], s_oc[-1], s_oc[1]):
        for f in (1 - 1e-7, 1 + 1e-7):
            _compare_tests(cg, fk, kin, tol=float(s * f))


def test_near_singular_fingers() -> None:
    """A finger straightened towards its singularity: ranks and margins as the reference."""
    b = build_scenario(load_scenario(EXAMPLES / "hand_four_finger_ellipsoid.yaml"))
    grasp, state = b.grasp, b.state
    cg = CompiledGrasp(grasp)
    th0 = np.concatenate(state.finger_configs)
    eps = np.array([0.0, 1e-12, 1e-10, 1e-9, 3e-9, 1e-8, 1e-6, 1e-3])
    th = np.repeat(th0[None], len(eps), 0)
    th[:, 1:4] = eps[:, None]  # the index finger's flexion joints
    th[:, 0] = 0.0
    cols = [grasp.columns(f.name) for f in grasp.fingers]
    g = np.broadcast_to(state.object_pose, (len(eps), 4, 4))
    eta = np.broadcast_to(state.eta, (len(eps),) + state.eta.shape)
    st = GraspState(g, tuple(th[..., c] for c in cols), eta)
    kin = grasp.kinematics(st)
    fk = cg.evaluate(th, g, eta)
    _compare_tests(cg, fk, kin)
    ranks = ref.manipulable(kin.J_oc, kin.J_f).rank_J_f
    assert len(set(ranks.tolist())) > 1  # the batch crosses the rank change
    if numba_available():
        r = FastPipeline(cg, "numba")(th, state.object_pose, state.eta, np.zeros(6 + grasp.cdof),
                                      np.ones(grasp.n))
        np.testing.assert_array_equal(r.manipulability.rank_J_f, ranks)
        _close(r.manipulability.sigma_J_f, ref.manipulable(kin.J_oc, kin.J_f).sigma_J_f)


@pytest.mark.parametrize("mode", ["dextrous", "object", "grasp_adjustment", "weighted"])
def test_inverse_equals_reference(grasp_state, mode) -> None:
    grasp, state = grasp_state
    cg = CompiledGrasp(grasp)
    th, g, eta, st = _random_states(grasp, state, (4,), seed=2)
    rng = np.random.default_rng(3)
    V, r = rng.standard_normal(6), rng.standard_normal(grasp.cdof)
    kw = {"dextrous": {"object_twist": V, "contact_rates": r}, "object": {"object_twist": V},
          "grasp_adjustment": {"contact_rates": r},
          "weighted": {"object_twist": V, "contact_rates": r,
                       "weights": rng.uniform(0.5, 2.0, grasp.n)}}[mode]
    a = solve_inverse(cg, cg.evaluate(th, g, eta), **kw)
    b = ref.solve_inverse(grasp.kinematics(st), bases=False, **kw)
    assert a.mode == b.mode
    for x, y in zip(a[1:7], b[1:7], strict=True):
        _close(x, y, 1e-9)  # θ̇ of a badly conditioned J_f amplifies rounding


def test_forward_equals_reference(grasp_state) -> None:
    grasp, state = grasp_state
    cg = CompiledGrasp(grasp)
    th, g, eta, st = _random_states(grasp, state, (4,), seed=4)
    td = np.random.default_rng(5).standard_normal(grasp.n)
    a = solve_forward(cg, cg.evaluate(th, g, eta), td)
    b = ref.solve_forward(grasp.kinematics(st), td, breaking=False, bases=False)
    for x, y in zip(a[:7], b[:7], strict=True):
        _close(x, y, 1e-9)



def test_matrices_of_both_backends_equal_the_batched_kinematics(grasp_state) -> None:
    """FastPipeline.matrices (the kernel's stage 1, J_gc included) = CompiledGrasp.evaluate."""
    grasp, state = grasp_state
    cg = CompiledGrasp(grasp)
    th, g, eta, _ = _random_states(grasp, state, (6,), seed=8)
    ref_kin = cg.evaluate(th, g, eta)
    backends = ["numpy"] + (["numba"] if FastPipeline(cg).backend == "numba" else [])
    for backend in backends:
        J_oc, J_f, J_gc = FastPipeline(cg, backend).matrices(th, g, eta)
        _close(J_oc, ref_kin.J_oc)
        _close(J_f, ref_kin.J_f)
        assert len(J_gc) == grasp.m
        for x, y in zip(J_gc, ref_kin.J_gc, strict=True):
            _close(x, y)

@pytest.mark.skipif(not numba_available(), reason="Numba not installed")
def test_numba_backend_equals_numpy_backend(grasp_state) -> None:
    grasp, state = grasp_state
    cg = CompiledGrasp(grasp)
    pipe = FastPipeline(cg)
    if pipe.backend != "numba":
        # Grasps outside the kernel (here a torus / sliding contact) fall back to NumPy, and
        # the reason is known; the NumPy path itself is compared with the reference above.
        assert pipe.backend == "numpy" and pipe._numba_unfit()
        return
    th, g, eta, _ = _random_states(grasp, state, (6,), seed=6)
    rng = np.random.default_rng(7)
    V, td = rng.standard_normal(6 + grasp.cdof), rng.standard_normal(grasp.n)
    a = pipe(th, g, eta, V, td)
    b = FastPipeline(cg, "numpy")(th, g, eta, V, td)
    assert a.backend == "numba" and b.backend == "numpy"
    for x, y in zip(a[:4], b[:4], strict=True):
        _close(x, y)
    for ta, tb in zip(a[4:8], b[4:8], strict=True):
        for x, y in zip(ta, tb, strict=True):
            if isinstance(x, str):
                assert x == y
            elif np.size(x):
                _close(x, y, 1e-9)
    single = pipe(th[0], g[0], eta[0], V, td)
    _close(single.J_oc, a.J_oc[0])
    assert single.determinacy.rank_J_oc.shape == ()


def test_unsupported_grasps_are_refused() -> None:
    grasp, _, _ = articulated_grasp()  # has a free fingertip
    with pytest.raises(UnsupportedGraspError, match="serial-chain fingers"):
        CompiledGrasp(grasp)


def test_malformed_inputs() -> None:
    b = build_scenario(load_scenario(EXAMPLES / "hand_three_finger_sphere.yaml"))
    cg = CompiledGrasp(b.grasp)
    th, g, eta = cg.state_arrays(b.state)
    with pytest.raises(ShapeError, match=r"theta"):
        cg.evaluate(th[:-1], g, eta)
    with pytest.raises(ShapeError, match=r"eta"):
        cg.evaluate(th, g, eta[:2])
    bad = np.array(eta)
    bad[0, 0] = 2.0  # latitude beyond the pole of the sphere chart
    with pytest.raises(ChartDomainError, match="alpha_o"):
        cg.evaluate(th, g, bad)
    pipe = FastPipeline(cg)
    V, td = np.zeros(6 + b.grasp.cdof), np.zeros(b.grasp.n)
    assert cg.valid_single(th, g, eta)
    assert not cg.valid_single(th, g, bad)
    with pytest.raises(ChartDomainError, match="alpha_o"):
        pipe(th, g, bad, V, td)
    skew = np.array(g)
    skew[0, 1] += 1e-3  # not a rotation
    assert not cg.valid_single(th, skew, eta)
    with pytest.raises(InvalidRotationError, match="rotation matrix"):
        pipe(th, skew, eta, V, td)
    nan = np.array(th)
    nan[0] = np.nan
    with pytest.raises(ShapeError, match="theta"):
        pipe(nan, g, eta, V, td)
    with pytest.raises(DexkinError, match="backend must be"):
        FastPipeline(cg, "fortran")
    with pytest.raises(DexkinError, match="object twist, the contact rates"):
        solve_inverse(cg, cg.evaluate(th, g, eta))


def test_numba_backend_refused_when_missing(monkeypatch) -> None:
    import dexkin.fast.pipeline as pl

    b = build_scenario(load_scenario(EXAMPLES / "hand_three_finger_sphere.yaml"))
    monkeypatch.setattr(pl, "numba_available", lambda: False)
    with pytest.raises(DexkinError, match="Numba is not installed"):
        pl.FastPipeline(CompiledGrasp(b.grasp), "numba")
    assert pl.FastPipeline(CompiledGrasp(b.grasp)).backend == "numpy"
