"""The general planner: shooting over piecewise-constant joint-velocity commands (sect. 5).

For any grasp of serial-chain fingers with surface contacts (articulated fingers, curved
fingertips and objects, any built-in contact model) the generalized velocities of eq. (26)
drive a drift-free system on the closed configurations.  Its inputs here are *desired* joint
velocities ``u``: the system moves with the nearest feasible joint velocity
``θ̇ = P_θ u`` (:func:`~dexkin.analysis.project_joint_velocity`, the projector onto the θ̇ of
eq. 21) and ``Ṽ_oc = J_oc⁺ J_f θ̇``, the :func:`~dexkin.trajectory.simulate` mode
``"projected_joint"``.  Unlike the SVD basis J_fgf, the projector is smooth in the state, so the
final state is a smooth function of the commands.

**Parametrization.**  ``N`` segments of unit duration; segment i commands the joint
displacement ``w_i ∈ R^n`` with the ``bump`` profile (:mod:`dexkin.planning.plan`): the command
is ``w_i (π/2) sin(π τ)``, zero at the switches, so that the 4th-order integrator keeps its
order across segments.

**Problem.**  A Levenberg–Marquardt least-squares solve over ``W = (w_1, …, w_N)`` of

* the goal rows: object position error / L, orientation error ``log(R_goalᵀ R)``, and per contact
  with a goal the distance between the reached and the goal contact points (on the object, and on
  the finger for α_f goals) / L — chart-free, so a goal given in one chart is met in any;
* penalty rows (zero when satisfied), kept along the whole path: joint limits with a margin,
  chart domains (distance to a chart's singular curves or bounds), and with friction data on
  every contact the force-closure margin above a bound at every segment end;
* for goals that leave some contacts free (object-only goals, and contact-only goals that leave
  the object free): the section 5 expansion into "reach the goal and keep / improve the grasp":
  ``grasp_cost="keep"`` pulls free contacts back to their start points and a free object back to its
  start pose; ``grasp_cost="margin"`` raises the final force-closure margin.  These rows act in the
  null space of the goal rows (task priority): each step is the LM step of the goal and penalty
  rows plus the grasp step projected onto that step's null space, so they never stop the goal
  from being met exactly.

Jacobians are forward differences, all perturbed command sets integrated as one batch through
:class:`~dexkin.fast.CompiledGrasp` (no per-trajectory Python), with the same RKMK4 scheme as
:func:`~dexkin.trajectory.simulate` (without its closure correction: the fixed chart and the
step count are chosen so that the drift stays far below the goal tolerance).  Restarts from
seeded random commands run until one converges; the result is re-run with :func:`simulate`
(the plan's own trajectory) and, by :func:`~dexkin.planning.verify_plan`, independently.

**Order.**  The random commands are drawn finger by finger in the order of the finger names
(:func:`random_commands`), so the fingers and contacts may be listed in any order: the same
system gives the same plan, its joint commands permuted with the fingers (every other step is
equivariant under the permutation, up to rounding).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from dexkin._numerics import RANK_RTOL
from dexkin.fast.compiled import CompiledGrasp, UnsupportedGraspError
from dexkin.grasp.grasp import Grasp, GraspState
from dexkin.lie import se3, so3
from dexkin.planning.goal import Goal, PlanningError
from dexkin.planning.plan import Plan, simulate_plan
from dexkin.planning.verify import has_friction, length_scale

__all__ = ["GOAL_KINDS", "GRASP_COSTS", "ShootingOptions", "ShootingSystem", "is_shooting_grasp",
           "plan_shooting", "random_commands", "sample_reachable_goal"]

F = NDArray[np.float64]

#: Kinds of goals :func:`sample_reachable_goal` draws.
GOAL_KINDS: tuple[str, ...] = ("full", "object", "contacts")

#: Values of :attr:`ShootingOptions.grasp`.
GRASP_COSTS: tuple[str, ...] = ("keep", "margin", "none")

#: Relative cut-off of the singular values of the forward-difference Jacobians (the
#: Gauss–Newton step's ``rcond``, the rank of the goal rows in the grasp step).  Forward
#: differences with step h carry rounding noise of about eps/h relative (2e-10 at the default
#: h = 1e-6): directions the goal rows do not move in show singular values of that size, and a
#: cut-off near it lets the noise pick the step (a different one when the fingers or contacts
#: are listed in another order, or on another machine).  The cut-off is kept 10× above the
#: noise, and never below this.
FD_RCOND = 1e-8


def _fd_rcond(fd_step: float) -> float:
    return max(FD_RCOND, 10.0 * float(np.finfo(np.float64).eps) / fd_step)


@dataclass(frozen=True)
class ShootingOptions:
    """Settings of :func:`plan_shooting`.

    Attributes:
        segments: number N of piecewise-constant command segments.
        steps_per_segment: RKMK4 steps per segment while searching.
        final_steps_per_segment: steps per segment of the final polish and of the plan (its
            verification uses twice as many).
        restarts: random restarts tried before giving up.
        max_iterations: LM iterations per restart.
        init_scale: standard deviation of the random initial joint displacements (rad or
            length per segment).
        max_step: largest change of one command entry per LM step.
        fd_step: forward-difference step of the Jacobians.
        joint_margin: distance kept from joint limits.
        chart_margin: distance (chart units) kept from chart bounds and singular curves.
        margin_bound: force-closure margin kept at every segment end (friction data needed;
            None: 10 % of the start's margin).
        grasp_cost: ``"keep"``, ``"margin"`` or ``"none"``: the secondary objective for the
            contacts (and object) the goal leaves free (module doc).
        grasp_iterations: rounds of the secondary (null-space) improvement after the goal is
            met (0: none).
        penalty_weight: weight of the penalty rows.
        converge: stop iterating when every goal error is below this fraction of its
            tolerance.
        accept: a restart whose iterations end (``max_iterations``, or no step improves)
            with every goal error below this fraction of its tolerance is accepted (≥
            ``converge``; the polish and the verification's twice-the-steps run must then stay
            within the tolerance, which the polish checks).
        seed: seed of the restarts.
        switch_margin: ``switch_margin`` of the plan's simulation (chart switches near poles).
        verbose: print one line per restart to stderr.
    """

    segments: int = 4
    steps_per_segment: int = 6
    final_steps_per_segment: int = 16
    restarts: int = 8
    max_iterations: int = 40
    init_scale: float = 0.15
    max_step: float = 0.3
    fd_step: float = 1e-6
    joint_margin: float = 0.02
    chart_margin: float = 0.15
    margin_bound: float | None = None
    grasp_cost: str = "keep"
    grasp_iterations: int = 4
    penalty_weight: float = 10.0
    converge: float = 0.05
    accept: float = 0.5
    seed: int = 0
    switch_margin: float = 0.3
    verbose: bool = False

    def __post_init__(self) -> None:
        if self.grasp_cost not in GRASP_COSTS:
            raise PlanningError(f"grasp_cost must be one of {', '.join(GRASP_COSTS)}; got "
                                f"{self.grasp_cost!r}")
        for k in ("segments", "steps_per_segment", "final_steps_per_segment", "restarts",
                  "max_iterations"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise PlanningError(f"{k} must be a positive integer; got {v!r}")
        if not 0 < self.converge <= self.accept <= 0.7:
            raise PlanningError(f"need 0 < converge <= accept <= 0.7 (fractions of the goal "
                                f"tolerance; the polish adds up to 0.2 more); got converge "
                                f"{self.converge!r}, accept {self.accept!r}")


def is_shooting_grasp(grasp: Grasp) -> bool:
    """Can the shooting planner model this grasp (serial chains, surface contacts)?"""
    if not all(f.serial_chain is not None for f in grasp.fingers) or grasp.n == 0:
        return False
    if not all(c.has_surface for c in grasp.contacts):
        return False
    try:
        CompiledGrasp(grasp)
    except UnsupportedGraspError:
        return False
    return True


def random_commands(grasp: Grasp, rng: np.random.Generator, shape: tuple[int, ...],
                    scale: float) -> F:
    """Random joint displacements ``(*shape, n)``, independent of the order of the fingers.

    Standard normal draws times ``scale``, taken finger by finger in the order of the finger
    names (unique in a grasp) and put in the grasp's columns: listing the fingers in another
    order permutes the columns of the result and changes nothing else.
    """
    n = grasp.n
    cols = np.arange(n)
    order = np.concatenate([cols[grasp.columns(name)]
                            for name in sorted(f.name for f in grasp.fingers)]).astype(np.intp)
    out = np.empty((*shape, n))
    out[..., order] = scale * rng.standard_normal((*shape, n))
    return out


class _Roll(NamedTuple):
    """A batch of integrated command sets (B trajectories, S + 1 samples each)."""

    th: F  # (B, S+1, n)
    g: F  # (B, S+1, 4, 4)
    eta: F  # (B, S+1, m, 5)


class ShootingSystem:
    """Batched integration of the ``projected_joint`` system of a grasp (module doc).

    Args:
        grasp: serial-chain fingers, surface contacts (see :func:`is_shooting_grasp`).
    """

    def __init__(self, grasp: Grasp) -> None:
        if not is_shooting_grasp(grasp):
            raise PlanningError("the shooting planner needs serial-chain fingers with at least "
                                "one joint and surface contacts on every finger")
        self.grasp = grasp
        self.cg = CompiledGrasp(grasp)
        self.n, self.m = grasp.n, grasp.m
        cols, c0 = [], 6
        for c in grasp.contacts:
            cols.append(slice(c0, c0 + c.model.dim))
            c0 += c.model.dim
        self._cols = cols
        lim = np.full((self.n, 2), [-math.inf, math.inf])
        for f in grasp.fingers:
            if f.num_joints:
                lim[grasp.columns(f.name)] = f.joint_limits
        self.limits = lim

    # ------------------------------------------------------------------ dynamics
    def velocity(self, th: F, g: F, eta: F, u: F) -> tuple[F, F, F]:
        """``(θ̇ (B, n), V^b_po (B, 6), η̇ (B, m, 5))`` for desired joint velocities ``u``."""
        kin = self.cg.evaluate(th, g, eta, check=False)
        A, Bf = kin.J_oc, kin.J_f
        U, s, Vt = np.linalg.svd(A, full_matrices=False)
        keep = s > (RANK_RTOL * np.maximum(s[:, :1], 1.0))
        Uk = U * keep[:, None, :]
        C = Bf - Uk @ (np.swapaxes(Uk, -1, -2) @ Bf)
        _, sc, Vc = np.linalg.svd(C, full_matrices=False)
        kc = sc > (RANK_RTOL * np.maximum(sc[:, :1], 1.0))
        Vk = Vc * kc[:, :, None]
        thd = u - np.einsum("bki,bk->bi", Vk, np.einsum("bkj,bj->bk", Vk, u))
        b = np.einsum("bij,bj->bi", Bf, thd)
        inv = np.where(keep, 1.0 / np.where(keep, s, 1.0), 0.0)
        Vtil = np.einsum("bki,bk->bi", Vt, inv * np.einsum("bjk,bj->bk", U, b))
        eta_dot = np.zeros(eta.shape)
        for k, sl in enumerate(self._cols):
            if sl.stop > sl.start:
                eta_dot[:, k] = np.einsum("bij,bj->bi", kin.J_gc[k], Vtil[:, sl])
        return thd, Vtil[:, :6], eta_dot

    def rollout(self, th0: F, g0: F, eta0: F, W: F, steps: int) -> _Roll:
        """Integrate command sets ``W (B, N, n)`` from one start; samples at every step."""
        B, N, n = W.shape
        h = 1.0 / steps
        S = N * steps
        th = np.empty((B, S + 1, n))
        g = np.empty((B, S + 1, 4, 4))
        eta = np.empty((B, S + 1) + eta0.shape)
        th[:, 0], g[:, 0], eta[:, 0] = th0, g0, eta0
        y = (th[:, 0].copy(), g[:, 0].copy(), eta[:, 0].copy())
        for i in range(N):
            w = W[:, i]
            for j in range(steps):
                t = j * h
                y = self._rkmk4(y, w, t, h)
                idx = i * steps + j + 1
                th[:, idx], g[:, idx], eta[:, idx] = y
        return _Roll(th, g, eta)

    def _rkmk4(self, y: tuple[F, F, F], w: F, t: float, h: float) -> tuple[F, F, F]:
        def prof(tt: float) -> float:
            return 0.5 * math.pi * math.sin(math.pi * min(max(tt, 0.0), 1.0))

        def move(y0: tuple[F, F, F], d: tuple[F, F, F]) -> tuple[F, F, F]:
            return y0[0] + d[0], y0[1] @ se3.exp(d[1]), y0[2] + d[2]

        def stage(yy: tuple[F, F, F], tt: float, U_obj: F | None) -> tuple[F, F, F]:
            thd, Vo, ed = self.velocity(*yy, prof(tt) * w)
            if U_obj is not None:
                a = se3.ad(U_obj)
                bb = np.einsum("bij,bj->bi", a, Vo)
                Vo = Vo + 0.5 * bb + np.einsum("bij,bj->bi", a, bb) / 12.0
            return thd, Vo, ed

        k1 = stage(y, t, None)
        U1 = tuple(0.5 * h * k for k in k1)
        k2 = stage(move(y, U1), t + 0.5 * h, U1[1])  # type: ignore[arg-type]
        U2 = tuple(0.5 * h * k for k in k2)
        k3 = stage(move(y, U2), t + 0.5 * h, U2[1])  # type: ignore[arg-type]
        U3 = tuple(h * k for k in k3)
        k4 = stage(move(y, U3), t + h, U3[1])  # type: ignore[arg-type]
        inc = tuple(h / 6.0 * (a + 2.0 * b + 2.0 * c + d)
                    for a, b, c, d in zip(k1, k2, k3, k4, strict=True))
        return move(y, inc)  # type: ignore[arg-type]

    def state(self, th: F, g: F, eta: F) -> GraspState:
        """One sample as a :class:`GraspState`."""
        configs = tuple(th[self.grasp.columns(f.name)] for f in self.grasp.fingers)
        return GraspState(g, configs, eta)


# ---------------------------------------------------------------------------- the problem
@dataclass
class _Problem:
    sys: ShootingSystem
    start: tuple[F, F, F]
    goal: Goal
    opts: ShootingOptions
    L: float
    friction: bool
    margin_bound: float
    start_margin: float
    free_contacts: list[int] = field(default_factory=list)
    free_object: bool = False

    # -------------------------------------------------------------- goal rows
    def goal_rows(self, r: _Roll) -> F:
        """``(B, R_goal)`` goal errors at the final samples, relative (see module doc)."""
        g = self.goal
        gr = self.sys.grasp
        rows: list[F] = []
        gf = r.g[:, -1]
        if g.object_pose is not None:
            rows.append((gf[:, :3, 3] - g.object_pose[:3, 3]) / self.L)
            rows.append(so3.log(np.swapaxes(g.object_pose[:3, :3], -1, -2) @ gf[:, :3, :3]))
        e = r.eta[:, -1]
        for k in range(gr.m):
            pair = gr.pair(k)
            a_o, a_f = g.alpha_o(k), g.alpha_f(k)
            if a_o is not None:
                rows.append((_point(pair.object_surface, e[:, k, :2])
                             - _point(pair.object_surface, a_o[None])) / self.L)
            if a_f is not None:
                rows.append((_point(pair.finger_surface, e[:, k, 2:4])
                             - _point(pair.finger_surface, a_f[None])) / self.L)
        return np.concatenate(rows, axis=-1)

    def goal_errors(self, r: _Roll) -> tuple[float, float, float]:
        """Worst (position / L, angle, contact / L) of the first trajectory of ``r``."""
        rows = self.goal_rows(_Roll(r.th[:1], r.g[:1], r.eta[:1]))[0]
        pos = ang = con = 0.0
        i = 0
        if self.goal.object_pose is not None:
            pos, ang = float(np.linalg.norm(rows[:3])), float(np.linalg.norm(rows[3:6]))
            i = 6
        rest = rows[i:].reshape(-1, 3)
        if rest.size:
            con = float(np.max(np.linalg.norm(rest, axis=1)))
        return pos, ang, con

    def converged(self, r: _Roll, fraction: float | None = None) -> bool:
        """Every goal error below ``fraction`` (default ``converge``) of its tolerance."""
        tol = self.goal.tolerance
        pos, ang, con = self.goal_errors(r)
        c = self.opts.converge if fraction is None else fraction
        return pos <= c * tol.position and ang <= c * tol.angle and con <= c * tol.contact

    # -------------------------------------------------------------- penalties
    def penalty_rows(self, r: _Roll, fc_margins: F | None) -> F:
        """``(B, R_pen)`` hinge rows: joint limits, chart domains, force closure."""
        w = self.opts.penalty_weight
        lim = self.sys.limits
        jm = self.opts.joint_margin
        lo = np.where(np.isfinite(lim[:, 0]), lim[:, 0] + jm, -np.inf)
        hi = np.where(np.isfinite(lim[:, 1]), lim[:, 1] - jm, np.inf)
        viol = np.maximum(np.maximum(lo - r.th, r.th - hi), 0.0).max(axis=1)  # (B, n)
        rows = [w * viol]
        cm = self.opts.chart_margin
        gr = self.sys.grasp
        for k in range(gr.m):
            pair = gr.pair(k)
            for surf, sl in ((pair.object_surface, slice(0, 2)), (pair.finger_surface,
                                                                   slice(2, 4))):
                d = _bound_distance(surf, r.eta[:, :, k, sl])  # (B, S+1)
                if d is not None:
                    rows.append(w * np.maximum(cm - d, 0.0).max(axis=1, keepdims=True))
        if fc_margins is not None:
            scale = max(self.start_margin, 1e-12)
            rows.append(w * np.maximum(self.margin_bound - fc_margins, 0.0) / scale)
        return np.concatenate(rows, axis=-1)

    def fc_margins(self, r: _Roll, every: int) -> F:
        """``(B, N)`` force-closure margins at the segment ends."""
        from dexkin.stability import ContactSystem, force_closure, friction_models

        idx = np.arange(every, r.th.shape[1], every)
        B = r.th.shape[0]
        th = r.th[:, idx].reshape(-1, self.sys.n)
        g = r.g[:, idx].reshape(-1, 4, 4)
        eta = r.eta[:, idx].reshape((-1,) + r.eta.shape[2:])
        kin = self.sys.cg.evaluate(th, g, eta, check=False)
        frames = se3.inverse(g)[:, None] @ kin.g_palm_contact
        cs = ContactSystem.from_frames(frames, friction_models(self.sys.grasp.contacts))
        return np.asarray(force_closure(cs).margin, dtype=np.float64).reshape(B, len(idx))

    # -------------------------------------------------------------- grasp rows
    def grasp_rows(self, r: _Roll, final_margin: F | None) -> F | None:
        """``(B, R_q)`` secondary rows for the free contacts / object, or None."""
        gr = self.sys.grasp
        if self.opts.grasp_cost == "none" or not (self.free_contacts or self.free_object):
            return None
        if self.opts.grasp_cost == "margin":
            if final_margin is None:
                return None
            return (2.0 * self.start_margin - final_margin[:, None]) / max(self.start_margin,
                                                                            1e-12)
        rows: list[F] = []
        e, e0 = r.eta[:, -1], self.start[2]
        for k in self.free_contacts:
            s = gr.pair(k).object_surface
            rows.append((_point(s, e[:, k, :2]) - _point(s, e0[None, k, :2])) / self.L)
        if self.free_object:
            g0 = self.start[1]
            rows.append((r.g[:, -1, :3, 3] - g0[:3, 3]) / self.L)
            rows.append(so3.log(g0[:3, :3].T @ r.g[:, -1, :3, :3]))
        return np.concatenate(rows, axis=-1)


def _point(surface: Any, alpha: F) -> F:
    return np.asarray(surface.derivatives(alpha).c, dtype=np.float64)


def _bound_distance(surface: Any, a: F) -> F | None:
    """Distance of ``a (..., 2)`` to the chart's finite non-periodic bounds, or None."""
    dom = surface.domain
    d: F | None = None
    for i, b, per in ((0, dom.u_bounds, dom.u_periodic), (1, dom.v_bounds, dom.v_periodic)):
        if per:
            continue
        for lo_hi, sign in ((b[0], 1.0), (b[1], -1.0)):
            if not math.isfinite(lo_hi):
                continue
            di = sign * (a[..., i] - lo_hi)
            d = di if d is None else np.minimum(d, di)
    return d


# ---------------------------------------------------------------------------- solver
class _Eval(NamedTuple):
    roll: _Roll
    goal: F  # (B, Rg)
    pen: F  # (B, Rp)
    grasp: F | None  # (B, Rq)
    margins: F | None  # (B, N) force-closure margins at the segment ends


def _evaluate(pb: _Problem, W: F, steps: int, *, fc: bool) -> _Eval:
    """Roll out ``W (B, N, n)`` and its rows; ``fc=False`` puts zeros for the margin rows."""
    th0, g0, e0 = pb.start
    r = pb.sys.rollout(th0, g0, e0, W, steps)
    margins = None
    if pb.friction:
        margins = (pb.fc_margins(r, steps) if fc
                   else np.full((W.shape[0], W.shape[1]), math.inf))
    final = margins[:, -1] if margins is not None and fc else None
    return _Eval(r, pb.goal_rows(r), pb.penalty_rows(r, margins), pb.grasp_rows(r, final),
                 margins)


def _merit(ev: _Eval, i: int = 0) -> float:
    return float(np.sum(ev.goal[i] ** 2) + np.sum(ev.pen[i] ** 2))


def _pick(ev: _Eval, i: int) -> _Eval:
    sl = slice(i, i + 1)
    return _Eval(_Roll(ev.roll.th[sl], ev.roll.g[sl], ev.roll.eta[sl]), ev.goal[sl], ev.pen[sl],
                 None if ev.grasp is None else ev.grasp[sl],
                 None if ev.margins is None else ev.margins[sl])


def _jacobians(pb: _Problem, W: F, cur: _Eval, steps: int, *,
               fc: bool) -> tuple[F, F, F | None]:
    """Forward differences of the goal + penalty rows and of the grasp rows at ``W``."""
    N, n = W.shape
    P = N * n
    h = pb.opts.fd_step
    Wb = np.repeat(W.reshape(1, P), P, axis=0) + h * np.eye(P)
    pert = _evaluate(pb, Wb.reshape(P, N, n), steps, fc=fc)
    r0 = np.concatenate([cur.goal[0], cur.pen[0]])
    Jr = (np.concatenate([pert.goal, pert.pen], axis=1) - r0).T / h
    Jq = None
    if cur.grasp is not None and pert.grasp is not None:
        Jq = (pert.grasp - cur.grasp[0]).T / h
    return r0, Jr, Jq


def _grasp_cost(ev: _Eval) -> float:
    return math.inf if ev.grasp is None else float(np.sum(ev.grasp[0] ** 2))


def _improve(pb: _Problem, W: F, cur: _Eval, steps: int, iters: int,
             log: list[str]) -> tuple[F, _Eval]:
    """Lower the grasp rows in the null space of the goal (section 5's expansion of the task).

    Each round: a Gauss–Newton step of the grasp rows restricted to the null space of the goal
    and penalty Jacobian, then a restoration of the goal by :func:`_lm` (grasp rows unused);
    kept when the goal is still met and the grasp cost fell, else the step is halved.
    """
    if cur.grasp is None or iters <= 0:
        return W, cur
    N, n = W.shape
    weight = 1.0
    fc = pb.friction
    for rnd in range(iters):
        _, Jr, Jq = _jacobians(pb, W, cur, steps, fc=pb.opts.grasp_cost == "margin" or fc)
        if Jq is None:
            break
        _, sv, Vt = np.linalg.svd(Jr, full_matrices=True)
        rk = int(np.sum(sv > _fd_rcond(pb.opts.fd_step) * max(sv[0] if sv.size else 0.0,
                                                              1e-300)))
        Nb = Vt[rk:].T
        if not Nb.shape[1]:
            break
        A = Jq @ Nb
        assert cur.grasp is not None
        q0 = cur.grasp[0]
        # A damped Gauss–Newton step (weak null-space directions are second order: a full
        # step along them would leave the region where the goal can be restored).  The
        # damping is relative to ‖A‖₂², which, unlike A's column norms, does not depend on
        # the (arbitrary) basis Nb of the null space.
        mu = 1e-2 * float(np.linalg.norm(A, 2)) ** 2 + 1e-300
        dq = -np.linalg.solve(A.T @ A + mu * np.eye(A.shape[1]), A.T @ q0)
        improved = False
        while weight > 1e-3:
            W1 = W + _clamp(weight * (Nb @ dq), pb.opts.max_step).reshape(N, n)
            W2, ev2, ok = _lm(pb, W1, steps, 6, log)
            if ok and _grasp_cost(ev2) < _grasp_cost(cur) * (1 - 1e-3):
                log.append(f"  grasp round {rnd}: cost {_grasp_cost(cur):.3e} -> "
                           f"{_grasp_cost(ev2):.3e} (step {weight:.2g})")
                W, cur, improved = W2, ev2, True
                weight = min(1.0, 2 * weight)
                break
            weight *= 0.5
        if not improved:
            break
    return W, cur


def _clamp(d: F, max_step: float) -> F:
    mx = float(np.max(np.abs(d))) if d.size else 0.0
    return d * (max_step / mx) if mx > max_step else d


def _lm(pb: _Problem, W0: F, steps: int, iters: int, log: list[str]) -> tuple[F, _Eval, bool]:
    """Levenberg–Marquardt on the goal and penalty rows from ``W0 (N, n)``."""
    N, n = W0.shape
    P = N * n
    W = W0.copy()
    fc = pb.friction
    cur = _evaluate(pb, W[None], steps, fc=fc)
    lam = 1e-3
    for it in range(iters):
        if pb.converged(cur.roll) and not np.any(cur.pen[0] > 0):
            return W, cur, True
        # Forward-difference Jacobian: all perturbations in one batch.  The margin rows (LPs)
        # are differentiated only when the margin comes near the bound somewhere.
        near = (cur.margins is not None
                and float(np.min(cur.margins)) < 2.0 * pb.margin_bound)
        r0, Jr, _ = _jacobians(pb, W, cur, steps, fc=near)
        JtJ = Jr.T @ Jr
        g_ = Jr.T @ r0
        diag = np.maximum(np.diag(JtJ), 1e-12 * max(np.max(np.diag(JtJ)), 1e-300))
        # Gauss–Newton (minimum-norm) and three damped steps, tried in one batch.
        lams = np.array([0.0, 0.01 * lam, lam, 100.0 * lam])
        steps_: list[F] = []
        for lv in lams:
            if lv == 0.0:
                d = -np.linalg.lstsq(Jr, r0, rcond=_fd_rcond(pb.opts.fd_step))[0]
            else:
                d = -np.linalg.solve(JtJ + lv * np.diag(diag), g_)
            steps_.append(_clamp(np.asarray(d, dtype=np.float64), pb.opts.max_step))
        trial = W.reshape(1, P) + np.stack(steps_)
        ev = _evaluate(pb, trial.reshape(len(steps_), N, n), steps, fc=fc)
        merits = np.array([_merit(ev, i) for i in range(len(steps_))])
        best = int(np.argmin(merits))
        if merits[best] < _merit(cur):
            W = trial[best].reshape(N, n)
            cur = _pick(ev, best)
            lam = max(lams[best], 1e-14) if best else max(lam / 10.0, 1e-14)
        else:
            lam = lams[-1] * 10.0
            if lam > 1e8:
                break
        if it % 5 == 0:
            pos, ang, con = pb.goal_errors(cur.roll)
            log.append(f"  it {it}: merit {_merit(cur):.3e}, errors {pos:.2e} {ang:.2e} "
                       f"{con:.2e}, λ {lam:.1e}")
    ok = pb.converged(cur.roll, pb.opts.accept) and not np.any(cur.pen[0] > 0)
    return W, cur, ok


def plan_shooting(grasp: Grasp, state: GraspState, goal: Goal,
                  options: ShootingOptions | None = None, *,
                  progress: Callable[[str], None] | None = None, simulate: bool = True,
                  **kw: Any) -> Plan:
    """Plan with the general shooting planner (module doc).

    Args:
        grasp: serial-chain fingers with surface contacts.
        state: the (unbatched, closed) start.
        goal: the goal (object pose and/or contact points; free parts follow ``grasp``).
        options: :class:`ShootingOptions`.
        progress: called with one line per restart and per polish pass (``verbose`` prints
            the same lines to stderr).
        simulate: attach the plan's own :func:`simulate` run as ``trajectory`` (False skips
            it, e.g. when :func:`~dexkin.planning.verify_plan` follows anyway).
        **kw: fields of :class:`ShootingOptions` overriding ``options``.

    Returns:
        A :class:`Plan` (mode ``"projected_joint"``) with its own :func:`simulate` run.

    Raises:
        PlanningError: the grasp is not supported, or no restart converged (the message gives
            the best errors reached).
    """
    opts = options or ShootingOptions()
    if kw:
        fields = set(ShootingOptions.__dataclass_fields__)
        bad = sorted(set(kw) - fields)
        if bad:
            raise PlanningError(f"unknown shooting option(s) {bad}; expected some of "
                                f"{sorted(fields)}")
        opts = ShootingOptions(**{**opts.__dict__, **kw})
    if state.batch_shape:
        raise PlanningError("plan from one (unbatched) state")
    goal.check_for(grasp.m)
    t_start = time.perf_counter()
    say = progress if progress is not None else (
        (lambda line: print(line, file=sys.stderr)) if opts.verbose else None)
    pb = _problem(grasp, state, goal, opts)
    fric, bound, start_margin = pb.friction, pb.margin_bound, pb.start_margin
    rng = np.random.default_rng(opts.seed)
    N = opts.segments
    log: list[str] = []
    best: tuple[float, str] = (math.inf, "")
    found: F | None = None
    steps_final = opts.final_steps_per_segment
    rs = 0
    for rs in range(opts.restarts):
        W0 = random_commands(grasp, rng, (N,), opts.init_scale)
        W, ev, ok = _lm(pb, W0, opts.steps_per_segment, opts.max_iterations, log)
        errs = pb.goal_errors(ev.roll)
        if say is not None:
            say(f"restart {rs + 1}/{opts.restarts}: {'converged' if ok else 'not converged'}, "
                f"errors (pos/L, angle, contact/L) {errs[0]:.2e} {errs[1]:.2e} {errs[2]:.2e} "
                f"({time.perf_counter() - t_start:.1f} s)")
        if not ok:
            score = _merit(ev)
            if score < best[0]:
                best = (score, f"{errs[0]:.2e}, {errs[1]:.2e}, {errs[2]:.2e}")
            continue
        W, ev = _improve(pb, W, ev, opts.steps_per_segment, opts.grasp_iterations, log)
        # Polish with the final step count, doubled until a run with twice the steps agrees
        # to a fifth of the tolerance (the plan's verification uses twice the steps).
        while True:
            W2, ev2, ok2 = _lm(pb, W, steps_final, 8, log)
            if not ok2:
                break
            fine = _evaluate(pb, W2[None], 2 * steps_final, fc=False)
            d = np.abs(fine.goal[0] - ev2.goal[0])
            tol = pb.goal.tolerance
            if float(np.max(d, initial=0.0)) <= 0.2 * min(tol.position, tol.angle,
                                                        tol.contact) or steps_final >= 128:
                break
            steps_final *= 2
            if say is not None:
                say(f"polishing with {steps_final} steps per segment")
        if ok2:
            found = W2
            break
    if found is None:
        raise PlanningError(f"the shooting planner did not converge in {opts.restarts} restarts "
                            f"(best errors pos/L, angle, contact/L: {best[1] or 'none'}); try "
                            "more segments or restarts")
    t_plan = time.perf_counter() - t_start
    segs = tuple((float(i), found[i].copy()) for i in range(N))
    p = Plan(mode="projected_joint", segments=segs, segment_duration=1.0, input_kind="native",
             profile="bump", steps_per_segment=steps_final,
             switch_margin=opts.switch_margin, goal=goal, planner="shooting",
             info={"restarts_used": rs + 1, "segments": N, "planning_time_s": t_plan,
                   "grasp_cost": opts.grasp_cost, "margin_bound": bound if fric else None,
                   "start_margin": start_margin if fric else None})
    if not simulate:
        return p
    tr = simulate_plan(grasp, state, p)
    return Plan(**{**p.__dict__, "trajectory": tr})


def _problem(grasp: Grasp, state: GraspState, goal: Goal, opts: ShootingOptions) -> _Problem:
    sysm = ShootingSystem(grasp)
    th0, g0, e0 = sysm.cg.state_arrays(state)
    start = (np.asarray(th0, dtype=np.float64).copy(), np.asarray(g0, dtype=np.float64).copy(),
             np.asarray(e0, dtype=np.float64).copy())
    fric = has_friction(grasp)
    start_margin = 0.0
    if fric:
        from dexkin.stability import force_closure

        start_margin = float(force_closure(grasp.kinematics(state)).margin)
        if not start_margin > 0:
            raise PlanningError(f"the start is not force closure (margin {start_margin:.3g}); "
                                "the planner keeps force closure along the path")
    bound = (0.1 * start_margin if opts.margin_bound is None else float(opts.margin_bound))
    free = [k for k in range(grasp.m) if goal.alpha_o(k) is None]
    return _Problem(sysm, start, goal, opts, length_scale(grasp), fric, bound, start_margin,
                    free_contacts=free, free_object=goal.object_pose is None)


def sample_reachable_goal(grasp: Grasp, state: GraspState, rng: np.random.Generator, *,
                          kind: str = "full", segments: int = 2, scale: float = 0.3,
                          tolerance: Any = None, tries: int = 50,
                          options: ShootingOptions | None = None) -> Goal:
    """A goal reached by random commands that keep every path constraint (for benchmarks).

    Draws ``segments`` random joint-displacement commands (standard deviation ``scale``,
    :func:`random_commands`: the same goal whatever the order of the fingers and contacts),
    integrates them (``final_steps_per_segment`` steps) and keeps the first draw whose path
    keeps the joint-limit, chart and force-closure constraints of :class:`ShootingOptions`;
    its end state gives the goal: ``"full"`` the object pose and every α_o, ``"object"`` the
    pose only, ``"contacts"`` the α_o only.  The planner is not told the commands.

    Raises:
        PlanningError: no draw in ``tries`` kept the constraints, or a bad ``kind``.
    """
    from dexkin.planning.goal import Tolerance

    if kind not in GOAL_KINDS:
        raise PlanningError(f"kind must be one of {', '.join(GOAL_KINDS)}; got {kind!r}")
    opts = options or ShootingOptions()
    tol = tolerance if tolerance is not None else Tolerance()
    dummy = Goal(object_pose=state.object_pose, tolerance=tol)
    pb = _problem(grasp, state, dummy, opts)
    steps = opts.final_steps_per_segment
    for _ in range(tries):
        W = random_commands(grasp, rng, (1, segments), scale)
        ev = _evaluate(pb, W, steps, fc=True)
        if np.any(ev.pen > 0):
            continue
        gf, ef = ev.roll.g[0, -1], ev.roll.eta[0, -1]
        contacts = tuple(e[:2].copy() for e in ef)
        if kind == "full":
            return Goal(object_pose=gf, contacts=contacts, tolerance=tol)
        if kind == "object":
            return Goal(object_pose=gf, tolerance=tol)
        return Goal(contacts=contacts, tolerance=tol)
    raise PlanningError(f"no random command set of {tries} kept the path constraints; lower "
                        f"scale ({scale})")
