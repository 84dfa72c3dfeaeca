"""The feasible-velocity projectors (eqs. 16, 21) and the ``projected*`` simulation modes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dexkin.analysis import (
    feasible_joint_projector,
    feasible_object_projector,
    generalized_bases,
    pinv,
    project_joint_velocity,
    project_object_velocity,
)
from dexkin.app import build_scenario
from dexkin.io import load_scenario
from dexkin.trajectory import SimulationOptions, simulate

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def hand():
    b = build_scenario(load_scenario(EXAMPLES / "hand_three_finger_sphere.yaml"))
    return b.grasp, b.state, b.grasp.kinematics(b.state)


def _is_projector(P: np.ndarray) -> None:
    np.testing.assert_allclose(P, P.T, atol=1e-12)
    np.testing.assert_allclose(P @ P, P, atol=1e-12)


def test_joint_projector_is_onto_the_feasible_joint_velocities(hand):
    _, _, kin = hand
    P = feasible_joint_projector(kin.J_oc, kin.J_f)
    _is_projector(P)
    # Its range: J_f θ̇ ∈ R(J_oc) (eq. 21) ...
    A = kin.J_oc
    comp = np.eye(A.shape[0]) - A @ pinv(A)
    assert np.abs(comp @ kin.J_f @ P).max() < 1e-12
    # ... and all of it: the span of J_fgf (eq. 22), found independently by SVD bases.
    Jfgf = generalized_bases(kin.J_oc, kin.J_f).J_fgf
    assert round(np.trace(P)) == Jfgf.shape[1] == 3
    np.testing.assert_allclose(P @ Jfgf, Jfgf, atol=1e-12)


def test_object_projector_is_onto_the_feasible_contact_velocities(hand):
    _, _, kin = hand
    P = feasible_object_projector(kin.J_oc, kin.J_f)
    _is_projector(P)
    Jocg = generalized_bases(kin.J_oc, kin.J_f).J_ocg
    assert round(np.trace(P)) == Jocg.shape[1]
    np.testing.assert_allclose(P @ Jocg, Jocg, atol=1e-12)


def test_projections_solve_the_velocity_closure_and_are_batched(hand):
    _, _, kin = hand
    rng = np.random.default_rng(3)
    u = rng.standard_normal((4, kin.J_f.shape[1]))
    th, Vt = project_joint_velocity(kin.J_oc, kin.J_f, u)
    assert th.shape == (4, 9) and Vt.shape == (4, 12)
    # J_oc Ṽ = J_f θ̇ (eq. 10) exactly, and the projection is the nearest feasible θ̇.
    np.testing.assert_allclose(Vt @ kin.J_oc.T, th @ kin.J_f.T, atol=1e-12)
    P = feasible_joint_projector(kin.J_oc, kin.J_f)
    np.testing.assert_allclose(th, u @ P.T, atol=1e-12)
    th2, _ = project_joint_velocity(kin.J_oc, kin.J_f, th)
    np.testing.assert_allclose(th2, th, atol=1e-12)
    v = rng.standard_normal(12)
    th_o, Vt_o = project_object_velocity(kin.J_oc, kin.J_f, v)
    np.testing.assert_allclose(kin.J_oc @ Vt_o, kin.J_f @ th_o, atol=1e-12)


def test_projected_joint_mode_keeps_closure_and_moves_feasibly(hand):
    grasp, state, kin = hand
    u = np.array([0.5, 0.2, -0.3, 0.1, 0.4, 0.2, -0.3, 0.1, 0.3])
    tr = simulate(grasp, state, "projected_joint", u, 0.3, options=SimulationOptions(steps=6))
    assert not tr.events
    assert tr.closure_residual.max() < 1e-9
    # The first joint velocity is the projection of the command at the start.
    P = feasible_joint_projector(kin.J_oc, kin.J_f)
    np.testing.assert_allclose(tr.theta_dot[0], P @ u, atol=1e-9)
    # The plain forward mode refuses this command (it would change the contact modes).
    tr2 = simulate(grasp, state, "forward", u, 0.3, options=SimulationOptions(steps=2))
    assert tr2.events and tr2.events[0].kind == "contact_mode"


def test_projected_mode_follows_the_nearest_feasible_contact_velocity(hand):
    grasp, state, kin = hand
    v = np.r_[0.01, 0, 0, 0, 0, 0.5, 0.3 * np.ones(6)]
    tr = simulate(grasp, state, "projected", v, 0.2, options=SimulationOptions(steps=4))
    assert not tr.events and tr.closure_residual.max() < 1e-9
    P = feasible_object_projector(kin.J_oc, kin.J_f)
    np.testing.assert_allclose(tr.theta_dot[0], pinv(kin.J_f) @ kin.J_oc @ P @ v, atol=1e-9)
    assert np.linalg.norm(tr.theta[-1] - tr.theta[0]) > 1e-3
