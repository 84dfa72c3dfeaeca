"""Inverse and forward instantaneous kinematics (sect. 4) in the three task modes."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.analysis import (
    generalized_bases,
    kinematically_determined,
    manipulable,
    motion_report,
    solve_forward,
    solve_inverse,
)
from dexkin.exceptions import DexkinError, ShapeError
from dexkin.fingers import Joint, SerialChain
from dexkin.grasp import Grasp, SurfaceContact
from dexkin.lie import se3
from dexkin.surfaces import Sphere
from helpers import advance, articulated_grasp, section3_grasp, three_joint_hand

ROT_ABOUT_X1 = np.array([0.0, -1.0, 0.0, 0.0, 0.0, 1.0])  # unit rotation about Z through (1,0,0)


def lstsq_residual(A: np.ndarray, b: np.ndarray) -> float:
    x = np.linalg.lstsq(A, b, rcond=None)[0]
    return float(np.linalg.norm(A @ x - b))


def test_section3_magnitudes_and_signs() -> None:
    """Object manipulation (eq. 12) of the paper's example: fingertip twists 0 and
    (0.8660, 1.4423, 0, 0, 0, 0.2885), rolling rates (ω_x, ω_y) of magnitude 1 and 1.2885.
    Our convention: counter-clockwise about +Z gives the paper's printed fingertip signs
    (−0.8660, −1.4423, 0, 0, 0, −0.2885) and rolling rates ω_x = −1, −1.2885."""
    g, st = section3_grasp()
    kin = g.kinematics(st)
    sol = solve_inverse(kin, ROT_ABOUT_X1)
    # Eq. (12) leaves the rolling of each fingertip free (N(J_h) has dimension 4): the paper's
    # answer is the minimum-norm one.
    assert sol.mode == "object" and sol.feasible and not sol.unique
    assert sol.internal_motions.shape == (12, 4)
    rep = motion_report(kin, sol.theta_dot, sol.V_tilde)
    assert np.allclose(rep.finger_theta_dot["left"], 0, atol=1e-12)
    assert np.allclose(rep.finger_theta_dot["right"],
                       [-np.sqrt(3) / 2, -75 / 52, 0, 0, 0, -15 / 52], atol=1e-4)
    assert np.allclose(rep.contact_velocity[:, 3:5], [[-1, 0], [-67 / 52, 0]], atol=1e-4)
    assert np.allclose(rep.contact_velocity[:, [0, 1, 2, 5]], 0, atol=1e-12)  # pure rolling


def _angle_between_contacts(grasp, state, V_tilde, h) -> float:
    alpha = []
    col = 6
    kin = grasp.kinematics(state)
    for k, c in enumerate(grasp.contacts):
        d = c.model.dim
        eta = state.eta[k] + h * kin.J_gc(k) @ V_tilde[col:col + d]
        col += d
        alpha.append(grasp.object_surface.point(eta[:2]))
    return float(np.arccos(np.clip(alpha[0] @ alpha[1], -1, 1)))


@pytest.mark.parametrize("sense", [1.0, -1.0])
def test_section3_sense_of_rotation(sense: float) -> None:
    """Clockwise about +Z (sense −1) brings the contacts together on the ball (the angle between
    them drops below 120°, where μ = tan 30° puts the grasp exactly on the force-closure
    boundary); counter-clockwise separates them."""
    g, st = section3_grasp()
    kin = g.kinematics(st)
    sol = solve_inverse(kin, sense * ROT_ABOUT_X1)
    a0 = _angle_between_contacts(g, st, sol.V_tilde, 0.0)
    a1 = _angle_between_contacts(g, st, sol.V_tilde, 1e-3)
    assert np.isclose(a0, 2 * np.pi / 3)
    assert (a1 < a0) == (sense < 0)


def test_inverse_then_forward_returns_the_input() -> None:
    g, st = section3_grasp()
    kin = g.kinematics(st)
    assert manipulable(kin.J_oc, kin.J_f).manipulable
    assert kinematically_determined(kin.J_oc, kin.J_f).determined
    rng = np.random.default_rng(70)
    Vt = rng.normal(size=6 + g.cdof)
    inv = solve_inverse(kin, Vt[:6], Vt[6:])
    assert inv.mode == "dextrous" and inv.feasible and inv.unique
    fw = solve_forward(kin, inv.theta_dot)
    assert fw.feasible and fw.unique
    assert np.allclose(fw.V_tilde, Vt, atol=1e-10)
    assert np.allclose(kin.J_oc @ Vt, kin.J_f @ inv.theta_dot, atol=1e-10)  # eq. (10)


def test_forward_infeasible_names_the_contacts() -> None:
    """A fingertip twist that pushes fingertip 2 into the ball cannot keep both contacts; with
    two contacts either may give way, so both are named."""
    g, st = section3_grasp()
    kin = g.kinematics(st)
    theta_dot = np.zeros(12)
    theta_dot[6:9] = [0.5, -0.866, 0.0]  # toward the ball centre (tip 2 at (−0.6, −1.04, 0))
    fw = solve_forward(kin, theta_dot)
    assert not fw.feasible
    assert np.isclose(fw.residual, lstsq_residual(kin.J_oc, kin.J_f @ theta_dot))
    assert list(fw.violated) == [True, True]
    assert solve_forward(kin, np.zeros(12)).feasible


def test_forward_names_the_one_breaking_contact() -> None:
    """Three fingertips, two of them welded (fixed contacts) and still: pushing the third into
    the ball breaks only the third contact."""
    from dexkin.fingers import FreeFinger

    names = ("a", "b", "c")
    models = ("fixed", "fixed", "pure_rolling")
    g = Grasp([FreeFinger(n) for n in names],
              [SurfaceContact(n, m, Sphere(0.2)) for n, m in zip(names, models, strict=True)],
              object_surface=Sphere(1.0))
    eta = np.array([[0, v, 0, 0, 0] for v in (0, 2 * np.pi / 3, 4 * np.pi / 3)], float)
    kin = g.kinematics(g.state(np.eye(4), eta=eta))
    theta_dot = np.zeros(18)
    centre_dir = -kin.contact_normals[2]
    R_pf = kin.g_palm_link[2][:3, :3]
    theta_dot[12:15] = R_pf.T @ centre_dir  # body twist: push toward the centre
    fw = solve_forward(kin, theta_dot)
    assert not fw.feasible
    assert list(fw.violated) == [False, False, True]


def test_non_manipulable_hand_feasibility_matches_least_squares() -> None:
    g, st = three_joint_hand()
    kin = g.kinematics(st)
    rng = np.random.default_rng(71)
    bases = generalized_bases(kin.J_oc, kin.J_f)
    good = bases.J_ocg @ rng.normal(size=bases.J_ocg.shape[1])
    bad = rng.normal(size=6 + g.cdof)
    for Vt, expected in ((good, True), (bad, False)):
        sol = solve_inverse(kin, Vt[:6], Vt[6:])
        assert bool(sol.feasible) is expected
        assert np.isclose(sol.residual, lstsq_residual(kin.J_f, kin.J_oc @ Vt), atol=1e-12)
    # In this hand the object can translate in the plane and turn about z: a twist along z
    # (out of the fingers' plane) is infeasible for object manipulation.
    assert solve_inverse(kin, [0, 0, 0, 0, 0, 1.0]).feasible
    assert not solve_inverse(kin, [0, 0, 1.0, 0, 0, 0]).feasible


def test_redundant_fingers_are_not_unique_and_give_internal_motions() -> None:
    """Seven joints per fingertip: θ̇ is not unique (eq. 18); the internal motions move nothing."""
    def finger(name, x):
        joints = [Joint("prismatic", [1, 0, 0]), Joint("prismatic", [0, 1, 0]),
                  Joint("prismatic", [0, 0, 1]), Joint("revolute", [1, 0, 0]),
                  Joint("revolute", [0, 1, 0]), Joint("revolute", [0, 0, 1]),
                  Joint("revolute", [0, 0, 1], [0.05, 0, 0])]
        R = np.eye(3) if x < 0 else np.diag([-1.0, -1.0, 1.0])
        return SerialChain(joints, base=se3.from_rotation_translation(R, [x, 0, 0]), name=name)
    g = Grasp([finger("a", 1.2), finger("b", -1.2)],
              [SurfaceContact(n, "pure_rolling", surface=Sphere(0.2)) for n in ("a", "b")],
              object_surface=Sphere(1.0))
    st = g.state(np.eye(4), [np.zeros(7), np.zeros(7)])
    kin = g.kinematics(st)
    sol = solve_inverse(kin, ROT_ABOUT_X1, np.zeros(g.cdof))
    assert sol.feasible and not sol.unique
    N = sol.internal_motions
    assert N.shape == (14, 2) and np.allclose(kin.J_f @ N, 0, atol=1e-12)
    # The minimum-norm solution is orthogonal to the internal motions; weights change it.
    assert np.allclose(N.T @ sol.theta_dot, 0, atol=1e-12)
    w = np.ones(14)
    w[5] = w[12] = 100.0
    sol_w = solve_inverse(kin, ROT_ABOUT_X1, np.zeros(g.cdof), weights=w)
    assert np.allclose(kin.J_f @ sol_w.theta_dot, kin.J_f @ sol.theta_dot, atol=1e-10)
    assert abs(sol_w.theta_dot[5]) < abs(sol.theta_dot[5]) or abs(sol.theta_dot[5]) < 1e-12
    assert sol_w.theta_dot @ (w * sol_w.theta_dot) <= sol.theta_dot @ (w * sol.theta_dot) + 1e-12


def test_grasp_adjustment() -> None:
    """Only contact rates: some object twist is chosen, and eq. (10) holds."""
    g, st = section3_grasp()
    kin = g.kinematics(st)
    rates = np.array([0.1, 0.0, 0.0, -0.2])
    sol = solve_inverse(kin, contact_rates=rates)
    assert sol.mode == "grasp_adjustment" and sol.feasible
    assert np.allclose(sol.V_tilde[6:], rates)
    assert np.allclose(kin.J_oc @ sol.V_tilde, kin.J_f @ sol.theta_dot, atol=1e-10)
    # Minimum norm: no other object twist gives a smaller ‖θ̇‖ (here J_f = I, θ̇ = J_oc Ṽ).
    rng = np.random.default_rng(72)
    for _ in range(5):
        V = sol.V_tilde[:6] + 0.1 * rng.normal(size=6)
        other = kin.J_oc @ np.concatenate([V, rates])
        assert np.linalg.norm(other) >= np.linalg.norm(sol.theta_dot) - 1e-12


def test_batched_solves_equal_unbatched() -> None:
    g, _ = section3_grasp()
    rng = np.random.default_rng(73)
    g_po = se3.exp(0.05 * rng.normal(size=(3, 6)))
    eta = np.array([[0, 0, 0, 0, 0], [0, 2 * np.pi / 3, 0, 0, 0]], float) + 0.05 * rng.normal(
        size=(3, 2, 5))
    st = g.state(g_po, eta=eta)
    kin = g.kinematics(st)
    Vt = rng.normal(size=(3, 6 + g.cdof))
    inv = solve_inverse(kin, Vt[:, :6], Vt[:, 6:])
    fw = solve_forward(kin, inv.theta_dot)
    for i in range(3):
        ki = g.kinematics(g.state(g_po[i], eta=eta[i]))
        si = solve_inverse(ki, Vt[i, :6], Vt[i, 6:])
        assert np.allclose(inv.theta_dot[i], si.theta_dot, atol=1e-10)
        assert np.allclose(fw.V_tilde[i], solve_forward(ki, si.theta_dot).V_tilde, atol=1e-10)


def test_bad_inputs() -> None:
    g, st = section3_grasp()
    kin = g.kinematics(st)
    with pytest.raises(DexkinError, match="give the object twist, the contact rates, or both"):
        solve_inverse(kin)
    with pytest.raises(ShapeError, match=r"contact_rates must have shape \(\.\.\., 4\)"):
        solve_inverse(kin, np.zeros(6), np.zeros(5))
    with pytest.raises(ShapeError, match=r"joint_velocities must have shape \(\.\.\., 12\)"):
        solve_forward(kin, np.zeros(11))
    with pytest.raises(DexkinError, match="weights must be positive"):
        solve_inverse(kin, np.zeros(6), weights=-np.ones(12))


@pytest.mark.parametrize("mode", ["dextrous", "object", "grasp_adjustment"])
def test_solutions_keep_closure_to_second_order(mode: str) -> None:
    """On an articulated grasp (6-joint arm + free fingertip), each mode's solution satisfies
    eq. (10) and keeps closure (5) to second order when followed for a short time."""
    grasp, g_po, eta = articulated_grasp()
    st = grasp.state(g_po, eta=eta)
    kin = grasp.kinematics(st)
    rng = np.random.default_rng(74)
    bases = generalized_bases(kin.J_oc, kin.J_f)
    Vt = bases.J_ocg @ rng.normal(size=bases.J_ocg.shape[1])
    if mode == "dextrous":
        sol = solve_inverse(kin, Vt[:6], Vt[6:])
    elif mode == "object":
        sol = solve_inverse(kin, Vt[:6])
    else:
        sol = solve_inverse(kin, contact_rates=Vt[6:])
    assert sol.feasible and sol.mode == mode
    assert np.allclose(kin.J_oc @ sol.V_tilde, kin.J_f @ sol.theta_dot, atol=1e-9)
    res = [grasp.closure_residual(advance(grasp, st, sol.theta_dot, sol.V_tilde, h)).max()
           for h in (1e-2, 5e-3)]
    assert res[0] / res[1] > 3.5, res
