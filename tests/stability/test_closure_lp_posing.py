"""How the force-closure LP is posed: G_s λ = 0, then the orthonormal row space (issue #18).

Two failures of the LP posed with ``G_s`` itself, both fixed by posing it again, when the first
is infeasible or fails, with ``Q λ = 0``, Q the orthonormal rows of G_s's row space
(``closure._posings``):

* a four-finger sphere grasp met by ``plan_shooting`` on examples/gait_four_finger_sphere.yaml
  (goal: the ball turned 0.1 rad about the palm's y axis) ended in HiGHS's simplex with
  "HiGHS Status 15: model_status is Unknown; primal_status is Infeasible" (scipy 1.17.1), a
  LinearProgramError that stopped the planner; its contact frames are stored below, to full
  precision (the torque rows' round-off entries of ~1e-8 matter);
* two hard fingers on a ball (rank G_s = 5, one dependent equality with round-off) were
  declared infeasible — depth −inf, "no internal force" — on every seed below (147 of 400
  random pairs with normal round-off of 1e-4 to 1e-12), although the squeeze along the chord
  is an internal force.

Each result is checked against an independent computation: a second LP (over a null-space
basis of G_s, HiGHS's interior point at its default tolerances) and the closed form of the
two-finger squeeze.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import null_space
from scipy.optimize import linprog

from dexkin.stability import ContactFrictionModel, ContactSystem, cone_distance, force_closure

#: g_{o c_i} (rows 0-2) of the failing state: index, middle, ring, thumb; L of that call.
_FRAMES = [
    [[0.7357627427156298, -0.6170895721671911, -0.2790226627965669, 0.008370678864985194],
     [-0.42432588066385524, -0.09894576134401352, -0.9000873753758005, 0.027002621292737543],
     [0.5278264235811025, 0.7806472931065388, -0.33464768090488256, 0.010039430180244002]],
    [[0.0004689854025811878, -0.9441489040079144, -0.329518781123847, 0.009885546223502593],
     [-0.9999989037988046, 1.9998047201058994e-05, -0.0014805408698166055,
      4.441618851396906e-05],
     [0.0014044407717148277, 0.3295191142570211, -0.9441478596519652, 0.028324440962033147]],
    [[-0.7485758565090033, -0.6012260942377664, -0.2795735514304101, 0.008387206157675083],
     [-0.4251751390396207, 0.1117143145692442, 0.898190410248831, -0.026945712412520063],
     [-0.5087831445659842, 0.7912313792614168, -0.33925302692477866, 0.010177590397433649]],
    [[0.35260967699293216, -0.8906935214394555, 0.28693460327524495, -0.008608039039472916],
     [0.929265904469239, 0.3693820942957343, 0.004663389825526348, -0.0001399012494064167],
     [-0.11014215578926859, 0.2649941872560218, 0.9579388217619185, -0.028738165517668963]],
]
_LENGTH = 0.03000000109642686
_SOFT = ContactFrictionModel("soft_finger", mu=0.7, torsional=0.005)
_HARD = ContactFrictionModel("point_with_friction", mu=0.7)


def _failing_system() -> ContactSystem:
    g = np.zeros((4, 4, 4))
    g[:, :3, :] = _FRAMES
    g[:, 3, 3] = 1.0
    return ContactSystem.from_frames(g, [_SOFT] * 4, _LENGTH)


def _pyramid_rows(mu: float, n: int) -> np.ndarray:
    """Facets a·(f_x, f_y, f_z) ≤ 0 of the inscribed n-edge pyramid, unit normals (paper §3)."""
    mu_in = mu * math.cos(math.pi / n)
    phi = 2 * math.pi * (np.arange(n) + 0.5) / n
    rows = np.stack([np.cos(phi), np.sin(phi), np.full(n, -mu_in)], axis=-1)
    return rows / np.linalg.norm(rows, axis=-1, keepdims=True)


def _null_space_lp_depth(system: ContactSystem, n: int = 8) -> float:
    """max d over λ = N y (N an orthonormal basis of N(G_s)), Σ f_z = 1, every slack ≥ d."""
    Gs = system.scaled_grasp_map()
    N = null_space(Gs)  # (Σk, q)
    rows, norm = [], np.zeros(Gs.shape[1])
    for f, sl in zip(system.friction, system.column_slices, strict=True):
        k = sl.stop - sl.start
        local = [np.eye(k)[2] * -1.0]  # f_z ≥ d
        for a in _pyramid_rows(f.mu, n):
            local.append(np.r_[a, np.zeros(k - 3)])
        if f.kind == "soft_finger":
            g = f.scaled_torsional(system.length)
            for s in (1.0, -1.0):
                local.append(np.array([0.0, 0.0, -g, s]) / math.hypot(1.0, g))
        for a in local:
            row = np.zeros(Gs.shape[1])
            row[sl] = a
            rows.append(row)
        norm[sl.start + 2] = 1.0
    A = np.array(rows) @ N  # slack_j = −A_j y ≥ d  ⇔  A_j y + d ≤ 0
    q = N.shape[1]
    res = linprog(np.r_[np.zeros(q), -1.0],
                  A_ub=np.concatenate([A, np.ones((A.shape[0], 1))], axis=-1),
                  b_ub=np.zeros(A.shape[0]), A_eq=np.r_[norm @ N, 0.0][None], b_eq=[1.0],
                  bounds=(None, None), method="highs-ipm")
    assert res.status == 0, res.message
    return float(res.x[-1])


def test_the_sphere_grasp_that_stopped_the_planner_is_solved() -> None:
    system = _failing_system()
    res = force_closure(system)
    assert res.force_closure and int(res.rank_G) == 6
    assert float(res.internal_force_depth) == pytest.approx(_null_space_lp_depth(system),
                                                            abs=1e-8)
    lam = res.internal_force / system.column_scale()  # scaled components
    assert np.max(np.abs(system.scaled_grasp_map() @ lam)) < 1e-9
    assert sum(lam[sl.start + 2] for sl in system.column_slices) == pytest.approx(1.0)


def test_the_sphere_grasp_exact_cone_margin_is_that_of_its_internal_force() -> None:
    system = _failing_system()
    lin, ex = force_closure(system), force_closure(system, cone="exact")
    lam = ex.internal_force / system.column_scale()
    d = min(float(cone_distance(lam[sl], f.mu, f.scaled_torsional(system.length)))
            for f, sl in zip(system.friction, system.column_slices, strict=True))
    assert float(ex.internal_force_depth) == pytest.approx(d, abs=1e-12)
    assert float(ex.internal_force_depth) >= float(lin.internal_force_depth) - 1e-9


def _squeeze(p: np.ndarray, n: np.ndarray) -> tuple[ContactSystem, list[np.ndarray] | None]:
    """Two hard fingers and the closed-form internal force: ±c·u along the chord, Σ f_z = 1."""
    system = ContactSystem.from_points(p, n, [_HARD, _HARD])
    R = system.frames[:, :3, :3]
    u = (p[1] - p[0]) / np.linalg.norm(p[1] - p[0])
    local = [R[0].T @ u, R[1].T @ -u]  # contact 0 pushes towards contact 1, and back
    total = local[0][2] + local[1][2]
    return system, None if total <= 0 else [w / total for w in local]


def _linearized_depth(w: np.ndarray, mu: float, n: int = 8) -> float:
    return float(min(w[2], np.min(-(_pyramid_rows(mu, n) @ w))))


@pytest.mark.parametrize("seed", range(6))
def test_two_hard_fingers_on_a_ball_have_the_closed_form_depth(seed: int) -> None:
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(2, 3))
    p = 0.03 * p / np.linalg.norm(p, axis=1, keepdims=True)
    n = -p / 0.03 + 1e-9 * rng.normal(size=(2, 3))  # normals through the centre, round-off
    system, w = _squeeze(p, n)
    assert w is not None
    lin, ex = force_closure(system), force_closure(system, cone="exact")
    assert int(lin.rank_G) == 5 and not lin.force_closure
    assert float(lin.internal_force_depth) == pytest.approx(
        min(_linearized_depth(x, _HARD.mu) for x in w), abs=1e-8)
    assert float(ex.internal_force_depth) == pytest.approx(
        min(float(cone_distance(x, _HARD.mu)) for x in w), abs=1e-8)
    assert float(lin.margin) == min(float(lin.internal_force_depth), 0.0)


def test_nearly_cancelling_normal_forces_give_a_large_negative_depth() -> None:
    """Per unit total normal force: f_z,0 + f_z,1 → 0⁺ makes the squeeze (and −d*) blow up."""
    a, b = math.radians(80.0), math.radians(80.5)
    p = np.array([[-0.03, 0.0, 0.0], [0.03, 0.0, 0.0]])
    n = np.array([[math.cos(a), math.sin(a), 0.0], [math.cos(b), math.sin(b), 0.0]])
    system, w = _squeeze(p, n)
    assert w is not None
    expected = min(float(cone_distance(x, _HARD.mu)) for x in w)
    assert expected < -100  # f_z,1 ≈ −19, |f_t| ≈ 115 per unit total normal force
    ex = force_closure(system, cone="exact")
    assert float(ex.internal_force_depth) == pytest.approx(expected, rel=1e-9)
    lin = force_closure(system)
    assert float(lin.internal_force_depth) == pytest.approx(
        min(_linearized_depth(x, _HARD.mu) for x in w), rel=1e-9)
