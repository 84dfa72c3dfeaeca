"""The integrator of :func:`~dexkin.trajectory.simulate` (RKMK4, closure correction).

The velocity of each input mode, RKMK4 steps on SE(3) × joints × charts, step doubling and
the closure correction.

:class:`System` evaluates (θ̇, Ṽ_oc) for the input modes of :data:`MODES` (the module
docstring of :mod:`dexkin.trajectory.simulate` defines them) and moves states
(:meth:`~dexkin.fingers.Finger.advance`: joints added, free fingertips and the object moved by
``exp`` on the right); :func:`rkmk4` is one Runge–Kutta–Munthe-Kaas step of order 4 with
``dexp⁻¹_{−u}(ξ) ≈ ξ + ½[u, ξ] + 1/12 [u, [u, ξ]]``; :func:`correct` restores the closure
constraint (5) by Gauss–Newton.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal, get_args

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin.analysis.instantaneous import (
    pinv,
    project_joint_velocity,
    project_object_velocity,
    solve_forward,
    solve_inverse,
)
from dexkin.analysis.kinematic import generalized_bases
from dexkin.exceptions import ArgumentError, ChartDomainError
from dexkin.grasp.grasp import Grasp, GraspKinematics, GraspState
from dexkin.lie import se3

__all__ = ["MODES", "InputFn", "SimulationMode", "System", "adaptive_step", "correct",
           "domain_exit", "rkmk4"]

F = NDArray[np.float64]
InputFn = Callable[[float, GraspState], ArrayLike]

#: An input mode of :func:`~dexkin.trajectory.simulate` (module docstring there).
SimulationMode = Literal["forward", "dextrous", "object", "grasp_adjustment", "generalized",
                         "generalized_joint", "projected_joint", "projected"]

#: The input modes, in the order messages list them.
MODES: tuple[str, ...] = get_args(SimulationMode)


class System:
    """Evaluates velocities and moves states for one grasp (whose charts may change)."""

    def __init__(self, grasp: Grasp, mode: SimulationMode, u: InputFn) -> None:
        if mode not in MODES:
            raise ArgumentError(f"unknown simulation mode {mode!r}; modes: {', '.join(MODES)}")
        self.grasp = grasp
        self.mode = mode
        self.u = u
        self._last_kin: GraspKinematics | None = None
        self.lie_cols = np.zeros(grasp.n, dtype=bool)
        for f in grasp.fingers:
            if f.config_is_pose:
                self.lie_cols[grasp.columns(f.name)] = True

    def velocity(self, t: float, state: GraspState) -> tuple[F, F, dict[str, object]]:
        """(θ̇, Ṽ_oc, info) at a state; info carries feasibility and the kinematics."""
        th, Vt, info = self._velocity(t, state)
        return th, Vt, info

    def _velocity(self, t: float, state: GraspState) -> tuple[F, F, dict[str, object]]:
        g = self.grasp
        kin = g.kinematics(state)
        self._last_kin = kin
        val = np.asarray(self.u(t, state), dtype=np.float64)
        info: dict[str, object] = {}
        if self.mode == "forward":
            fw = solve_forward(kin, val, breaking=False, bases=False)
            info = {"feasible": bool(fw.feasible), "residual": float(fw.residual),
                    "threshold": float(fw.threshold), "violated": np.asarray(fw.violated)}
            return val, fw.V_tilde, info
        if self.mode == "generalized_joint":
            b = generalized_bases(kin.J_oc, kin.J_f)
            assert not isinstance(b, list)
            theta_dot = b.J_fgf @ val
            return theta_dot, b.J_ocgf @ val, {"feasible": True}
        if self.mode == "projected_joint":
            theta_dot, Vt = project_joint_velocity(kin.J_oc, kin.J_f, val)
            return theta_dot, Vt, {"feasible": True}
        if self.mode == "projected":
            theta_dot, Vt = project_object_velocity(kin.J_oc, kin.J_f, val)
            return theta_dot, Vt, {"feasible": True}
        if self.mode == "generalized":
            b = generalized_bases(kin.J_oc, kin.J_f)
            assert not isinstance(b, list)
            Vt = b.J_ocg @ val
            theta_dot = pinv(kin.J_f) @ kin.J_oc @ Vt
            return theta_dot, Vt, {"feasible": True}
        if self.mode == "object":
            sol = solve_inverse(kin, val, bases=False)
        elif self.mode == "grasp_adjustment":
            sol = solve_inverse(kin, contact_rates=val, bases=False)
        else:
            sol = solve_inverse(kin, val[:6], val[6:], bases=False)
        info = {"feasible": bool(sol.feasible), "residual": float(sol.residual),
                "threshold": float(sol.threshold)}
        return sol.theta_dot, sol.V_tilde, info

    def rates(self, state: GraspState, V_tilde: F) -> F:
        """η̇ ``(m, 5)`` from the generalized contact velocities in Ṽ_oc (at the last state)."""
        kin = self._last_kin
        if kin is None or kin.state is not state:
            kin = self.grasp.kinematics(state)
        out = np.zeros((self.grasp.m, 5))
        col = 6
        for k, c in enumerate(self.grasp.contacts):
            if c.has_surface:
                d = c.model.dim
                out[k] = kin.J_gc(k) @ V_tilde[col:col + d]
                col += d
        return out

    def move(self, state: GraspState, d_theta: F, u_obj: F, d_eta: F) -> GraspState:
        """State ⊕ increment: joints and η added, SE(3) parts multiplied by exp on the right."""
        g = self.grasp
        configs = []
        for i, f in enumerate(g.fingers):
            cfg = state.finger_configs[i]
            inc = d_theta[g.columns(f.name)]
            configs.append(f.advance(cfg, inc))
        return GraspState(state.object_pose @ se3.exp(u_obj), tuple(configs), state.eta + d_eta)


def _dexpinv(u: F, xi: F) -> F:
    """dexp⁻¹_{−u}(ξ) to third order: ξ + ½[u, ξ] + 1/12 [u, [u, ξ]] (twists (v, ω))."""
    a = se3.ad(u)
    b = a @ xi
    return xi + 0.5 * b + (a @ b) / 12.0


def rkmk4(sys: System, t: float, y: GraspState, h: float) -> tuple[GraspState, dict[str, object]]:
    """One RKMK4 step; returns the new state and the info of the first stage."""
    lie = sys.lie_cols
    n_free = int(lie.sum() // 6)

    def stage_velocity(tt: float, state: GraspState, U_th: F,
                       U_obj: F) -> tuple[F, F, F, dict[str, object]]:
        th, Vt, info = sys.velocity(tt, state)
        th = th.copy()
        # Lie corrections for the free fingertips' twists and the object twist.
        if n_free:
            blocks = th[lie].reshape(-1, 6)
            ub = U_th[lie].reshape(-1, 6)
            th[lie] = np.concatenate([_dexpinv(ub[i], blocks[i]) for i in range(len(blocks))])
        return th, _dexpinv(U_obj, Vt[:6]), sys.rates(state, Vt), info

    zeros_th = np.zeros(sys.grasp.n)
    k1 = stage_velocity(t, y, zeros_th, np.zeros(6))
    info = k1[3]
    U = [h / 2 * k1[0], h / 2 * k1[1], h / 2 * k1[2]]
    k2 = stage_velocity(t + h / 2, sys.move(y, *U), U[0], U[1])
    U = [h / 2 * k2[0], h / 2 * k2[1], h / 2 * k2[2]]
    k3 = stage_velocity(t + h / 2, sys.move(y, *U), U[0], U[1])
    U = [h * k3[0], h * k3[1], h * k3[2]]
    k4 = stage_velocity(t + h, sys.move(y, *U), U[0], U[1])
    inc = [h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i])  # type: ignore[operator]
           for i in range(3)]
    return sys.move(y, inc[0], inc[1], inc[2]), info  # type: ignore[arg-type]


def _closure_rows(grasp: Grasp, state: GraspState) -> tuple[F, F]:
    """Residuals r (6 per surface contact) and their Jacobian in (δθ, δv_obj, δη)."""
    kin = grasp.kinematics(state)
    rows, res = [], []
    m = grasp.m
    for k, c in enumerate(grasp.contacts):
        if not c.has_surface:
            continue
        D = se3.inverse(grasp._surface_g_lo(k, state.eta[k])) @ kin.g_link_obj[k]
        res.append(se3.log(D))
        J = np.zeros((6, grasp.n + 6 + 5 * m))
        J[:, grasp.columns(c.finger)] = -se3.adjoint(se3.inverse(kin.g_link_obj[k])) @ kin.J_pf[k]
        J[:, grasp.n:grasp.n + 6] = np.eye(6)
        J[:, grasp.n + 6 + 5 * k:grasp.n + 11 + 5 * k] = -kin.J_c(k)
        rows.append(J)
    if not rows:
        return np.zeros(0), np.zeros((0, grasp.n + 6 + 5 * m))
    return np.concatenate(res), np.vstack(rows)


def correct(sys: System, state: GraspState, tol: float, iters: int = 4) -> GraspState:
    """Restore the closure constraint (5): minimum-norm Gauss–Newton steps in (θ, g_po, η)."""
    g = sys.grasp
    for _ in range(iters):
        r, J = _closure_rows(g, state)
        if r.size == 0 or np.linalg.norm(r) <= tol:
            break
        dx: F = -np.linalg.lstsq(J, r, rcond=None)[0].astype(np.float64)
        state = sys.move(state, dx[:g.n], dx[g.n:g.n + 6], dx[g.n + 6:].reshape(g.m, 5))
    return state


def domain_exit(sys: System, t: float, y: GraspState, h: float,
                 bisections: int) -> tuple[float, GraspState | None]:
    """Largest step τ ≤ h that stays inside every chart (bisection), and the state there."""
    lo, hi, y_lo = 0.0, h, None
    for _ in range(bisections):
        mid = 0.5 * (lo + hi)
        try:
            y_mid, _ = rkmk4(sys, t, y, mid)
            sys.grasp.kinematics(y_mid)  # validates the charts at the end of the sub-step
        except ChartDomainError:
            hi = mid
            continue
        lo, y_lo = mid, y_mid
    return lo, y_lo


def adaptive_step(sys: System, t: float, y: GraspState, h: float,
                   rtol: float) -> tuple[GraspState, dict[str, object], float, float]:
    """Step doubling: accept when the two estimates agree to rtol; returns (y, info, h, h_next)."""
    while True:
        full, info = rkmk4(sys, t, y, h)
        half, _ = rkmk4(sys, t, y, h / 2)
        half2, _ = rkmk4(sys, t + h / 2, half, h / 2)
        err = max(float(np.max(np.abs(full.object_pose - half2.object_pose))),
                  float(np.max(np.abs(full.eta - half2.eta))))
        scale = 1.0 + float(np.max(np.abs(half2.eta)))
        if err <= rtol * scale or h < 1e-12:
            factor = 2.0 if err < rtol * scale / 32 else 1.0
            return half2, info, h, h * factor
        h *= 0.5
