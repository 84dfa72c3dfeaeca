"""Integrate a grasp over time: (θ, g_po, η) driven by the paper's inputs, closure kept.

Inputs (``mode``), each a constant array, a piecewise-constant sequence ``[(t_start, value), …]``
or a callable ``f(t, state) -> value``:

* ``"forward"``: joint velocities θ̇ (all n = Σ dof entries, a free fingertip's body twist
  included); Ṽ_oc = J_oc⁺ J_f θ̇ (eq. 23); an infeasible θ̇ (eq. 21) is a ``contact_mode`` event.
* ``"dextrous"``: Ṽ_oc = (V^b_po, η̇_gc…) (6 + CDOF); θ̇ = J_f⁺ J_oc Ṽ_oc (eq. 19); an
  infeasible Ṽ_oc (eq. 16) is an ``infeasible`` event.
* ``"object"``: V^b_po only (6): the minimum-norm θ̇ of eq. (12), contact rates from eq. (10).
* ``"grasp_adjustment"``: η̇_gc only (CDOF): the object twist is chosen with the minimum-norm θ̇
  (a ball rolled on a fixed plane, whose "hand" has no joints, is driven this way).
* ``"generalized"``: Ṽ_ocg (eq. 25): Ṽ_oc = J_ocg Ṽ_ocg.  J_ocg is the SVD basis of each state
  (the identity when the system is manipulable); bases of non-manipulable systems may rotate
  between states, so Ṽ_ocg is then a coordinate in a moving basis.
* ``"generalized_joint"``: θ̇_gf (eq. 26): θ̇ = J_fgf θ̇_gf.
* ``"projected_joint"``: a desired θ̇ (n); the nearest feasible θ̇ = P_θ θ̇_des (the orthogonal
  projector onto the θ̇ of eq. 21) drives the system, Ṽ_oc = J_oc⁺ J_f θ̇.  The same
  distribution as ``"generalized_joint"`` with fields that are smooth in the state (no moving
  basis), so it is the input of the general planner (:mod:`dexkin.planning.shooting`).
* ``"projected"``: a desired Ṽ_oc (6 + CDOF); the nearest feasible Ṽ_oc (projector onto eq. 16)
  drives the system, θ̇ = J_f⁺ J_oc Ṽ_oc (the smooth counterpart of ``"generalized"``).

The state lives on SE(3) (object, free fingertips) × R^n (joints) × charts (η).  A step is the
Runge–Kutta–Munthe-Kaas method of order 4 (RKMK4): stages in the Lie algebra with
``dexp⁻¹_{−u}(ξ) ≈ ξ + ½[u, ξ] + 1/12 [u, [u, ξ]]``, composed with ``exp`` on SE(3) and added on
the vector parts.  ``adaptive=True`` controls the step by step doubling (local error ≤ ``rtol``).
After each step the closure constraint (5) is restored by Gauss–Newton (minimum-norm corrections
of the object pose, the finger configurations and η together), and the residual before and after
is recorded.  Contacts near a singular curve of a chart (a pole) move to another chart of the
same surface, :meth:`~dexkin.surfaces.Surface.second_chart` (``chart_switch`` events); the
closure residual is checked after every switch (``ClosureError`` if the switch broke it).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import CLOSURE_TOL
from dexkin._validation import as_float, as_float_array, as_int, guard_numerics
from dexkin.analysis.instantaneous import (
    pinv,
    project_joint_velocity,
    project_object_velocity,
    solve_forward,
    solve_inverse,
)
from dexkin.analysis.kinematic import generalized_bases
from dexkin.analysis.linalg import svd_rank
from dexkin.contact.location import rechart
from dexkin.exceptions import ChartDomainError, ClosureError, DexkinError
from dexkin.grasp.grasp import Grasp, GraspKinematics, GraspState
from dexkin.lie import se3
from dexkin.surfaces.base import Surface
from dexkin.trajectory.trajectory import Event, Trajectory

__all__ = ["MODES", "SimulationOptions", "simulate"]

F = NDArray[np.float64]
InputFn = Callable[[float, GraspState], ArrayLike]

#: The input modes.
MODES: tuple[str, ...] = ("forward", "dextrous", "object", "grasp_adjustment", "generalized",
                          "generalized_joint", "projected_joint", "projected")

#: Event kinds that stop the simulation by default.
STOPPING_EVENTS: tuple[str, ...] = (
    "joint_limit", "contact_mode", "infeasible", "domain", "singular", "force_closure_lost")


@dataclass(frozen=True)
class SimulationOptions:
    """Settings of :func:`simulate`.

    Attributes:
        steps: number of fixed steps (or the initial step count when adaptive).
        adaptive: control the step size by step doubling.
        rtol: local error target of the adaptive control.
        correct: restore the closure constraint after each step.
        correction_tol: stop correcting below this residual.
        switch_margin: distance (chart units) to a singular curve that triggers a chart switch.
        stop_on: event kinds that stop the simulation (others are only recorded).
        singular_tol: σ_min(J_f) or σ_min(J_oc) below this is a ``singular`` event.
        check_force_closure: monitor force closure (needs friction data on every contact).
        event_bisections: bisection steps used to locate an event inside a step.
        check_events: evaluate the event functions after every step (False: only chart
            switching, which is cheaper for long runs).
        record_every: keep every k-th sample (the last one is always kept).
    """

    steps: int = 100
    adaptive: bool = False
    rtol: float = 1e-8
    correct: bool = True
    correction_tol: float = 1e-12
    switch_margin: float = 0.3
    stop_on: tuple[str, ...] = STOPPING_EVENTS
    singular_tol: float = 1e-6
    check_force_closure: bool = False
    event_bisections: int = 30
    check_events: bool = True
    record_every: int = 1

    def __post_init__(self) -> None:
        # Every field validated with the shared validator (ShapeError, a ValueError).
        for name, top in (("steps", 10_000_000), ("record_every", 10_000_000)):
            object.__setattr__(self, name, as_int(getattr(self, name), name, minimum=1,
                                                  maximum=top))
        object.__setattr__(self, "event_bisections", as_int(
            self.event_bisections, "event_bisections", minimum=0, maximum=200))
        object.__setattr__(self, "rtol", as_float(self.rtol, "rtol", positive=True))
        for name in ("correction_tol", "switch_margin", "singular_tol"):
            object.__setattr__(self, name, as_float(getattr(self, name), name,
                                                    nonnegative=True))
        for name in ("adaptive", "correct", "check_force_closure", "check_events"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise DexkinError(f"{name} must be True or False; got {getattr(self, name)!r:.80}")
        if isinstance(self.stop_on, str) or not all(isinstance(k, str) for k in self.stop_on):
            raise DexkinError(f"stop_on must be a tuple of event kinds; got {self.stop_on!r:.80}")


# ---------------------------------------------------------------------------- inputs
def _make_input(u: ArrayLike | Sequence[tuple[float, ArrayLike]] | InputFn | None) -> InputFn:
    if u is None:
        raise DexkinError("simulate needs an input (joint velocities, object twist, ...)")
    if callable(u):
        return u
    if isinstance(u, Sequence) and len(u) > 0 and isinstance(u[0], tuple):
        seq = cast(Sequence[tuple[float, ArrayLike]], u)
        if not all(isinstance(p, tuple) and len(p) == 2 for p in seq):
            raise DexkinError("piecewise inputs must be (t0, value) pairs")
        pieces = sorted(((as_float(t0, "input start time t0"),
                          as_float_array(v, (), "input value")) for t0, v in seq),
                        key=lambda p: p[0])
        starts = np.array([p[0] for p in pieces])

        def piecewise(t: float, state: GraspState) -> ArrayLike:
            i = int(np.searchsorted(starts, t, side="right")) - 1
            return pieces[max(i, 0)][1]
        return piecewise
    const = as_float_array(cast(ArrayLike, u), (), "inputs")

    def constant(t: float, state: GraspState) -> ArrayLike:
        return const
    return constant


# ---------------------------------------------------------------------------- state algebra
class _System:
    """Evaluates velocities and moves states for one grasp (whose charts may change)."""

    def __init__(self, grasp: Grasp, mode: str, u: InputFn) -> None:
        if mode not in MODES:
            raise DexkinError(f"unknown simulation mode {mode!r}; modes: {', '.join(MODES)}")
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


def _rkmk4(sys: _System, t: float, y: GraspState, h: float) -> tuple[GraspState, dict[str, object]]:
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


# ---------------------------------------------------------------------------- closure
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


def _correct(sys: _System, state: GraspState, tol: float, iters: int = 4) -> GraspState:
    g = sys.grasp
    for _ in range(iters):
        r, J = _closure_rows(g, state)
        if r.size == 0 or np.linalg.norm(r) <= tol:
            break
        dx: F = -np.linalg.lstsq(J, r, rcond=None)[0].astype(np.float64)
        state = sys.move(state, dx[:g.n], dx[g.n:g.n + 6], dx[g.n + 6:].reshape(g.m, 5))
    return state


# ---------------------------------------------------------------------------- events
def _event_values(sys: _System, state: GraspState, opts: SimulationOptions,
                  info: dict[str, object] | None) -> dict[str, tuple[float, str]]:
    """Event functions (≥ 0 fine, < 0 triggered) with descriptions."""
    g = sys.grasp
    out: dict[str, tuple[float, str]] = {}
    worst, desc = math.inf, ""
    for i, f in enumerate(g.fingers):
        if f.num_joints:
            lim = f.joint_limits
            th = state.finger_configs[i]
            margin = np.minimum(th - lim[:, 0], lim[:, 1] - th)
            j = int(np.argmin(margin))
            if margin[j] < worst:
                worst = float(margin[j])
                desc = (f"finger {f.name!r} joint {j} at {th[j]:.6g}, limits "
                        f"[{lim[j, 0]:.6g}, {lim[j, 1]:.6g}]")
    out["joint_limit"] = (worst, desc)
    worst, desc = math.inf, ""
    for k, c in enumerate(g.contacts):
        if not c.has_surface:
            continue
        pair = g.pair(k)
        for name, surf, a in (("object", pair.object_surface, state.eta[k, :2]),
                              ("finger", pair.finger_surface, state.eta[k, 2:4])):
            dist = _domain_distance(surf, a, singular=False)
            if dist < worst:
                worst, desc = dist, (f"contact {k} ({c.label}) left the {name} surface's domain at "
                                  f"alpha = {np.round(a, 6).tolist()} ({surf.domain.describe()})")
    out["domain"] = (worst, desc)
    if info is not None and "threshold" in info:
        thr = float(info["threshold"])  # type: ignore[arg-type]
        resid = float(info["residual"])  # type: ignore[arg-type]
        kind = "contact_mode" if sys.mode == "forward" else "infeasible"
        why = "the input cannot be followed with the contact modes kept"
        if kind == "contact_mode" and "violated" in info:
            bad = [k for k, v in enumerate(np.asarray(info["violated"])) if v]
            why = f"joint velocities would change the contact mode of contacts {bad}"
        out[kind] = (thr - resid, f"{why} (residual {resid:.3g})")
    return out


def _domain_distance(surf: Surface, a: F, *, singular: bool) -> float:
    dom = surf.domain
    d = math.inf
    for k, b, per in ((0, dom.u_bounds, dom.u_periodic), (1, dom.v_bounds, dom.v_periodic)):
        if per or dom.singular != singular:
            continue
        d = min(d, float(a[k] - b[0]), float(b[1] - a[k]))
    return d


def _singular_event(grasp: Grasp, kin: GraspKinematics, tol: float) -> tuple[float, str]:
    sf = svd_rank(kin.J_f).singular_values
    smin_f = float(sf[min(grasp.n, 6 * grasp.m) - 1]) if sf.size else math.inf
    value, desc = smin_f - tol, f"the hand is singular: σ_min(J_f) = {smin_f:.3g}"
    if all(c.has_surface for c in grasp.contacts):
        so = svd_rank(kin.J_oc).singular_values
        smin_o = float(so[min(kin.J_oc.shape) - 1]) if so.size else math.inf
        if smin_o - tol < value:
            value, desc = smin_o - tol, f"the system is singular: σ_min(J_oc) = {smin_o:.3g}"
    return value, desc


# ---------------------------------------------------------------------------- charts
def _atlas(surface: Surface) -> list[Surface]:
    """Charts of one surface: the chart itself and, for singular charts, its second chart.

    The second chart (:meth:`Surface.second_chart`, the parameter domain turned by a quarter
    turn about x) parametrizes the same points; a singular chart without one (a parametric
    surface without that symmetry) has no second chart, and a contact stops at its pole.
    """
    second = surface.second_chart()
    return [surface] if second is None else [surface, second]


# ---------------------------------------------------------------------------- main loop
@guard_numerics
def simulate(grasp: Grasp, state: GraspState, mode: str,
             inputs: ArrayLike | Sequence[tuple[float, ArrayLike]] | InputFn,
             duration: float, *, options: SimulationOptions | None = None,
             progress: Callable[[float], None] | None = None) -> Trajectory:
    """Integrate the grasp from ``state`` for ``duration`` under ``inputs`` (see module doc).

    Args:
        grasp: the grasp.
        state: an unbatched, closed initial state (``grasp.state(...)``).
        mode: one of :data:`MODES`.
        inputs: constant, piecewise ``[(t0, value), …]`` or ``f(t, state)``.
        duration: final time (> 0).
        options: :class:`SimulationOptions`.
        progress: called with the fraction done after each step.

    Returns:
        The :class:`Trajectory` (ending early at a stopping event).
    """
    opts = options or SimulationOptions()
    duration = as_float(duration, "duration", positive=True)
    if opts.steps < 1 or opts.record_every < 1:
        raise DexkinError(f"steps and record_every must be ≥ 1; got {opts.steps}, "
                          f"{opts.record_every}")
    if state.batch_shape:
        raise DexkinError(f"simulate integrates one state; got batch shape {state.batch_shape}")
    sys = _System(grasp, mode, _make_input(inputs))
    atlases = [(_atlas(sys.grasp.pair(k).object_surface), _atlas(sys.grasp.pair(k).finger_surface))
               if c.has_surface else ([], []) for k, c in enumerate(grasp.contacts)]
    charts = np.zeros((grasp.m, 2), dtype=np.int64)
    events: list[Event] = []
    rec: dict[str, list[NDArray[Any]]] = {k: [] for k in (
        "t", "theta", "object_pose", "tip_pose", "contact_point", "contact_normal", "eta",
        "chart", "closure_residual", "residual_before_correction", "theta_dot")}

    def record(t: float, st: GraspState, before: float) -> None:
        kin = sys.grasp.kinematics(st)
        try:
            th = sys.velocity(t, st)[0]
        except DexkinError:
            th = np.zeros(sys.grasp.n)
        rec["t"].append(np.array(t))
        rec["theta"].append(st.joint_angles())
        rec["object_pose"].append(st.object_pose)
        rec["tip_pose"].append(kin.g_palm_link)
        rec["contact_point"].append(kin.contact_points)
        rec["contact_normal"].append(kin.contact_normals)
        rec["eta"].append(st.eta.copy())
        rec["chart"].append(charts.copy())
        rec["closure_residual"].append(np.array(float(np.max(kin.closure_residual, initial=0.0))))
        rec["residual_before_correction"].append(np.array(before))
        rec["theta_dot"].append(th)

    def check(t: float, st: GraspState,
              info: dict[str, object] | None) -> dict[str, tuple[float, str]]:
        vals = _event_values(sys, st, opts, info)
        vals["singular"] = _singular_event(sys.grasp, sys.grasp.kinematics(st), opts.singular_tol)
        if opts.check_force_closure:
            vals["force_closure_lost"] = _force_closure_value(sys.grasp, st)
        return vals

    t = 0.0
    y = state
    r0 = float(np.max(grasp.closure_residual(state), initial=0.0))
    record(t, y, r0)
    h = duration / opts.steps
    _, _, info0 = sys.velocity(t, y)
    prev = check(t, y, info0)
    for kind, (val, desc) in prev.items():
        if val < 0:
            stop = kind in opts.stop_on
            events.append(Event(0.0, kind, desc, stop))
            if stop:
                return _finish(rec, events, grasp, mode, duration, opts)
    step_no = 0
    while t < duration - 1e-12 * duration:
        h = min(h, duration - t)
        try:
            if opts.adaptive:
                y_new, _, h_used, h = _adaptive_step(sys, t, y, h, opts.rtol)
            else:
                y_new, _ = _rkmk4(sys, t, y, h)
                h_used = h
        except ChartDomainError as exc:
            # The step ran off a chart: locate where by bisection on the step length.
            tau, y_last = _domain_exit(sys, t, y, h, opts.event_bisections)
            events.append(Event(t + tau, "domain", str(exc), "domain" in opts.stop_on))
            if y_last is not None:
                record(t + tau, y_last, float(np.max(sys.grasp.closure_residual(y_last),
                                                     initial=0.0)))
            break
        before = float(np.max(sys.grasp.closure_residual(y_new), initial=0.0))
        if opts.correct:
            y_new = _correct(sys, y_new, opts.correction_tol)
        if opts.check_events:
            _, _, info_new = sys.velocity(t + h_used, y_new)
            cur = check(t + h_used, y_new, info_new)
        else:
            info_new, cur = None, {}
        fired = [k for k, (v, _) in cur.items() if v < 0 <= prev.get(k, (1.0, ""))[0]]
        if fired:
            # Locate the earliest event inside the step by bisection on the step length.
            lo, hi = 0.0, h_used
            kind = fired[0]
            detail = {k: cur[k][1] for k in fired}
            for _ in range(opts.event_bisections):
                mid = 0.5 * (lo + hi)
                ym, _ = _rkmk4(sys, t, y, mid)
                _, _, im = sys.velocity(t + mid, ym)
                vm = check(t + mid, ym, im)
                hits = [k for k in fired if vm[k][0] < 0]
                if hits:
                    hi, kind = mid, hits[0]
                    detail.update({k: vm[k][1] for k in hits})
                else:
                    lo = mid
            y_ev, _ = _rkmk4(sys, t, y, hi)
            stop = any(k in opts.stop_on for k in fired)
            for k in fired:
                events.append(Event(t + hi, k, detail[k], k in opts.stop_on))
            if stop:
                record(t + hi, y_ev, before)
                break
        t += h_used
        y = y_new
        y, switched = _switch_charts(sys, y, atlases, charts, opts.switch_margin)
        for msg in switched:
            events.append(Event(t, "chart_switch", msg, False))
        step_no += 1
        if step_no % opts.record_every == 0 or t >= duration - 1e-12 * duration:
            record(t, y, before)
        if opts.check_events:
            prev = check(t, y, info_new)
        if progress is not None:
            progress(min(t / duration, 1.0))
    return _finish(rec, events, sys.grasp, mode, duration, opts)


def _domain_exit(sys: _System, t: float, y: GraspState, h: float,
                 bisections: int) -> tuple[float, GraspState | None]:
    """Largest step τ ≤ h that stays inside every chart (bisection), and the state there."""
    lo, hi, y_lo = 0.0, h, None
    for _ in range(bisections):
        mid = 0.5 * (lo + hi)
        try:
            y_mid, _ = _rkmk4(sys, t, y, mid)
            sys.grasp.kinematics(y_mid)  # validates the charts at the end of the sub-step
        except ChartDomainError:
            hi = mid
            continue
        lo, y_lo = mid, y_mid
    return lo, y_lo


def _adaptive_step(sys: _System, t: float, y: GraspState, h: float,
                   rtol: float) -> tuple[GraspState, dict[str, object], float, float]:
    """Step doubling: accept when the two estimates agree to rtol; returns (y, info, h, h_next)."""
    while True:
        full, info = _rkmk4(sys, t, y, h)
        half, _ = _rkmk4(sys, t, y, h / 2)
        half2, _ = _rkmk4(sys, t + h / 2, half, h / 2)
        err = max(float(np.max(np.abs(full.object_pose - half2.object_pose))),
                  float(np.max(np.abs(full.eta - half2.eta))))
        scale = 1.0 + float(np.max(np.abs(half2.eta)))
        if err <= rtol * scale or h < 1e-12:
            factor = 2.0 if err < rtol * scale / 32 else 1.0
            return half2, info, h, h * factor
        h *= 0.5


def _switch_charts(sys: _System, y: GraspState, atlases: list[tuple[list[Surface], list[Surface]]],
                   charts: NDArray[np.int64], margin: float) -> tuple[GraspState, list[str]]:
    msgs = []
    eta = y.eta.copy()
    for k, c in enumerate(sys.grasp.contacts):
        if not c.has_surface:
            continue
        pair = sys.grasp.pair(k)
        for side, idx in (("object", 0), ("finger", 1)):
            surf = pair.object_surface if idx == 0 else pair.finger_surface
            a = eta[k, 2 * idx:2 * idx + 2]
            if len(atlases[k][idx]) < 2 or _domain_distance(surf, a, singular=True) >= margin:
                continue
            best, best_d, best_eta = None, -math.inf, None
            for j, chart in enumerate(atlases[k][idx]):
                if j == charts[k, idx]:
                    continue
                new = sys.grasp.with_charts(k, **({"object_chart": chart} if idx == 0 else
                                                  {"finger_chart": chart}))
                try:
                    e2 = rechart(pair, eta[k], new.pair(k))
                except ChartDomainError:
                    continue
                except ClosureError as exc:
                    raise ClosureError(
                        f"chart switch of contact {k} ({c.label}) to {side} chart {j}: {exc}",
                        residual=exc.residual) from None
                d = _domain_distance(chart, e2[2 * idx:2 * idx + 2], singular=True)
                if d > best_d:
                    best, best_d, best_eta = (j, new), d, e2
            if best is not None and best_eta is not None:
                j, new = best
                _check_switch(sys.grasp, new, y, k, eta, best_eta, side, j)
                sys.grasp = new
                charts[k, idx] = j
                eta[k] = best_eta
                pair = new.pair(k)
                gap = _domain_distance(surf, a, singular=True)
                msgs.append(f"contact {k} ({c.label}): {side} chart {j} (alpha "
                            f"{np.round(a, 4).tolist()} was {gap:.3g} from a singular curve)")
    return GraspState(y.object_pose, y.finger_configs, eta), msgs


def _check_switch(old: Grasp, new: Grasp, y: GraspState, k: int, eta: F, eta_k: F, side: str,
                  chart: int) -> None:
    """Closure after moving contact k to another chart: the residual must not grow.

    Raises:
        ClosureError: the new chart's η does not reproduce the contact (a chart of another
            body, or a failed projection), with both residuals.
    """
    before = float(old.closure_residual(GraspState(y.object_pose, y.finger_configs, eta))[k])
    trial = eta.copy()
    trial[k] = eta_k
    after = float(new.closure_residual(GraspState(y.object_pose, y.finger_configs, trial))[k])
    if not after <= max(CLOSURE_TOL, 10.0 * before):
        c = old.contacts[k]
        raise ClosureError(
            f"chart switch of contact {k} ({c.label}) to {side} chart {chart} breaks closure: "
            f"residual {after:.3g} after the switch, {before:.3g} before (tolerance "
            f"{CLOSURE_TOL:g}); the new chart does not parametrize the same surface there",
            residual=after)


#: The event value of a grasp that is not force closure although its margin is 0 (any
#: negative number: the event is a sign test).
_NOT_CLOSED = float(np.finfo(np.float64).tiny)


def _force_closure_value(grasp: Grasp, state: GraspState) -> tuple[float, str]:
    from dexkin.stability import force_closure  # lazy: a later stage of the pipeline

    res = force_closure(grasp.kinematics(state))
    margin = float(res.margin)
    if res.force_closure:
        return margin, f"force closure (margin {margin:.3g})"
    # Not force closure with margin 0 (a rank loss of G with the cones satisfied, or on the
    # boundary): the event value must still be negative for the sign test to see it.
    return min(margin, -_NOT_CLOSED), f"force closure lost (margin {margin:.3g})"


def _finish(rec: dict[str, list[NDArray[Any]]], events: list[Event], grasp: Grasp, mode: str,
            duration: float, opts: SimulationOptions) -> Trajectory:
    arrays = {k: np.stack(v) for k, v in rec.items()}
    return Trajectory(
        **arrays, events=tuple(events),
        finger_names=tuple(f.name for f in grasp.fingers),
        contact_names=tuple(c.label for c in grasp.contacts),
        metadata={"mode": mode, "duration": duration, "steps": opts.steps,
                  "closure_tol": CLOSURE_TOL})
