"""The benchmark's NumPy baselines (a) and (c) compute dexkin's numbers (issue 15, item 6).

Checked against the reference path (``Grasp.kinematics`` and :mod:`dexkin.analysis`, one state
at a time) on the benchmark's states of the shipped hands and on other shipped grasps with
ellipsoid-chart surfaces; the bench's own deviation check is shown to catch a wrong result.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from dexkin import analysis
from dexkin.app import build_scenario
from dexkin.app.bench import baseline_deviation, hand_grasp, random_batch
from dexkin.app.numpy_baselines import (
    PaperGrasp,
    batched_pipeline,
    link_kinematics,
    per_config_pipeline,
)
from dexkin.exceptions import ArgumentError
from dexkin.fast import CompiledGrasp
from dexkin.fast.pipeline import FastPipeline
from dexkin.grasp.grasp import GraspState
from dexkin.io import load_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TOL = 1e-9


def _grasp(name: str):
    if name.endswith(".yaml"):
        b = build_scenario(load_scenario(EXAMPLES / name))
        return b.grasp, b.state
    return hand_grasp(name)


def _reference(grasp, th, g, eta, V, td) -> dict[str, object]:
    """The reference path's numbers at one state."""
    cfg = tuple(th[grasp.columns(f.name)] for f in grasp.fingers)
    kin = grasp.kinematics(GraspState(g, cfg, eta))
    man = analysis.manipulable(kin.J_oc, kin.J_f)
    det = analysis.kinematically_determined(kin.J_oc, kin.J_f)
    inv = analysis.solve_inverse(kin, V[:6], V[6:], bases=False)
    fwd = analysis.solve_forward(kin, td, breaking=False, bases=False)
    return {
        "J_oc": kin.J_oc, "J_f": kin.J_f, "G": kin.G, "J_h": kin.J_h,
        "manipulable": man.manipulable, "manipulability_residual": man.residual,
        "manipulability_threshold": man.threshold, "rank_J_f": man.rank_J_f,
        "sigma_J_f": man.sigma_J_f, "determined": det.determined, "rank_J_oc": det.rank_J_oc,
        "sigma_min": det.sigma_min, "rank_threshold": det.threshold,
        "any_theta_dot_feasible": det.any_theta_dot_feasible, "theta_dot": inv.theta_dot,
        "inverse_feasible": inv.feasible, "inverse_residual": inv.residual,
        "V_tilde": fwd.V_tilde, "forward_feasible": fwd.feasible,
        "forward_residual": fwd.residual, "contact_residuals": fwd.contact_residuals}


DECISIONS = ("manipulable", "rank_J_f", "determined", "rank_J_oc", "any_theta_dot_feasible",
             "inverse_feasible", "forward_feasible")


def _assert_equal(got, ref: dict[str, object], where: str) -> None:
    for field, r in ref.items():
        v = getattr(got, field)
        if field in DECISIONS:
            assert np.array_equal(v, r), (where, field, v, r)
        else:
            r = np.asarray(r, dtype=float)
            assert np.shape(v) == r.shape, (where, field)
            scale = np.maximum(1.0, np.abs(r))
            assert np.all(np.abs(np.asarray(v) - r) <= TOL * scale), (where, field, v, r)


CASES = ["four_finger_16dof", "three_finger", "hand_three_finger_rolling.yaml",
         "four_finger_ellipsoid.yaml"]


@pytest.mark.parametrize("case", CASES)
def test_baselines_equal_the_reference_path(case: str) -> None:
    grasp, state = _grasp(case)
    P = PaperGrasp.from_grasp(grasp)
    th, g, eta, V, td = random_batch(grasp, state, 4, seed=3)
    # The grasp's own (closed) state first, then the benchmark's perturbed states.
    th[0], g[0], eta[0] = np.concatenate(state.finger_configs), state.object_pose, state.eta
    # State 1 gets a feasible motion (the bench's random ones are not): Ṽ with U₂ᵀ J_oc Ṽ = 0
    # (eq. 16, U₂ by scipy) and the θ̇ that realises it (so J_f θ̇ ∈ R(J_oc), eq. 21).
    kin = grasp.kinematics(GraspState(g[1], tuple(th[1][grasp.columns(f.name)]
                                                  for f in grasp.fingers), eta[1]))
    U2 = scipy.linalg.null_space(kin.J_f.T)
    V[1] = scipy.linalg.null_space(U2.T @ kin.J_oc) @ np.random.default_rng(1).standard_normal(
        kin.J_oc.shape[1] - np.linalg.matrix_rank(U2.T @ kin.J_oc))
    td[1] = np.linalg.lstsq(kin.J_f, kin.J_oc @ V[1], rcond=None)[0]
    c = batched_pipeline(P, th, g, eta, V, td)
    decided = set()
    for b in range(th.shape[0]):
        ref = _reference(grasp, th[b], g[b], eta[b], V[b], td[b])
        decided |= {(f, bool(ref[f])) for f in ("inverse_feasible", "forward_feasible")}
        _assert_equal(per_config_pipeline(P, th[b], g[b], eta[b], V[b], td[b]), ref,
                      f"(a) state {b}")
        one = type(c)(*(x[b] for x in c))
        _assert_equal(one, ref, f"(c) state {b}")
    # Both outcomes of both solves' decisions were compared.
    assert decided == {(f, v) for f in ("inverse_feasible", "forward_feasible")
                       for v in (True, False)}


def test_link_kinematics_batch_shapes_and_fast_path() -> None:
    """One state and a batch give the same numbers; the batch equals dexkin's NumPy backend."""
    grasp, state = hand_grasp("three_finger")
    P = PaperGrasp.from_grasp(grasp)
    th, g, eta, V, td = random_batch(grasp, state, 3, seed=5)
    g_pl, J = link_kinematics(P, th)
    assert g_pl.shape == (3, 3, 4, 4) and J.shape == (3, 3, 6, 3)
    for b in range(3):
        g1, J1 = link_kinematics(P, th[b])
        np.testing.assert_allclose(g1, g_pl[b], rtol=0, atol=1e-15)
        np.testing.assert_allclose(J1, J[b], rtol=0, atol=1e-15)
    fast = FastPipeline(CompiledGrasp(grasp), "numpy")(th, g, eta, V, td)
    c = batched_pipeline(P, th, g, eta, V, td)
    for f in ("J_oc", "J_f", "G", "J_h"):
        np.testing.assert_allclose(getattr(c, f), getattr(fast, f), rtol=0, atol=TOL)
    dev = baseline_deviation(grasp, (th, g, eta, V, td), fast)
    assert dev["decisions_equal"] and max(dev["per_config_numpy"], dev["batched_numpy"]) < TOL


def test_deviation_check_catches_a_wrong_result() -> None:
    grasp, state = hand_grasp("three_finger")
    batch = random_batch(grasp, state, 2, seed=6)
    fast = FastPipeline(CompiledGrasp(grasp), "numpy")(*batch)
    wrong = fast._replace(J_oc=fast.J_oc * (1 + 1e-6))
    assert baseline_deviation(grasp, batch, wrong)["batched_numpy"] > 1e-8
    man = fast.manipulability
    flipped = fast._replace(manipulability=man._replace(rank_J_f=man.rank_J_f - 1))
    assert not baseline_deviation(grasp, batch, flipped)["decisions_equal"]


@pytest.mark.parametrize(("example", "fragment"), [
    ("hand_four_finger_cylinder.yaml", "ellipsoid chart only"),
    ("paper_section3.yaml", "serial-chain fingers"),
    ("classic_point_contacts.yaml", "no point contacts"),
])
def test_unsupported_grasps_are_refused(example: str, fragment: str) -> None:
    grasp, _ = _grasp(example)
    with pytest.raises(ArgumentError, match=fragment):
        PaperGrasp.from_grasp(grasp)
