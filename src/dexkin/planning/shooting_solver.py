"""The shooting planner's problem and solver (described in :mod:`dexkin.planning.shooting`).

:class:`ShootingOptions` are the settings; :class:`ShootingProblem` gives the rows (goal
errors, hinge penalties, the grasp rows of section 5's expansion, the path rows) of a
rolled-out batch of command sets; :func:`solve_lm` is the Levenberg–Marquardt solve of the goal
and penalty rows over forward-difference Jacobians (all perturbations one batch, each from the
segment it moves on), with the path cost's null-space steps, :func:`improve_grasp` the
null-space improvement of the grasp rows.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Literal, NamedTuple, get_args

import numpy as np
from numpy.typing import NDArray

from dexkin.grasp.grasp import Grasp, GraspState
from dexkin.lie import se3, so3
from dexkin.planning.goal import Goal, PlanningError
from dexkin.planning.shooting_system import Roll, ShootingSystem
from dexkin.planning.verify import has_friction, length_scale

__all__ = ["FD_RCOND", "GRASP_COSTS", "PATH_PHASE", "Evaluation", "GraspCost", "JacobianMemo",
           "ShootingOptions", "ShootingProblem", "build_problem", "evaluate", "improve_grasp",
           "merit", "solve_lm"]

F = NDArray[np.float64]

#: The secondary objective of :attr:`ShootingOptions.grasp_cost` (module doc of
#: :mod:`dexkin.planning.shooting`).
GraspCost = Literal["keep", "margin", "none"]

#: Values of :attr:`ShootingOptions.grasp_cost`.
GRASP_COSTS: tuple[str, ...] = get_args(GraspCost)

#: Relative cut-off of the singular values of the forward-difference Jacobians (the
#: Gauss–Newton step's ``rcond``, the rank of the goal rows in the grasp step).  Forward
#: differences with step h carry rounding noise of about eps/h relative (2e-10 at the default
#: h = 1e-6): directions the goal rows do not move in show singular values of that size, and a
#: cut-off near it lets the noise pick the step (a different one when the fingers or contacts
#: are listed in another order, or on another machine).  The cut-off is kept 10× above the
#: noise, and never below this.
FD_RCOND = 1e-8


#: The path cost acts while some goal error is above this many times its tolerance (far
#: from the goal, where the path is shaped; near it the plain Levenberg–Marquardt steps
#: converge at their own rate).
PATH_PHASE = 100.0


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
        path_cost: shorten the object's path while the goal is sought (module doc of
            :mod:`dexkin.planning.shooting`; False: off).
        penalty_weight: weight of the penalty rows.
        converge: stop iterating when every goal error is below this fraction of its
            tolerance.
        accept: a restart whose iterations end (``max_iterations``, or no step improves)
            with every goal error below this fraction of its tolerance is accepted (≥
            ``converge``; the polish and the verification's twice-the-steps run must then stay
            within the tolerance, which the polish checks).
        seed: seed of the restarts.
        time_limit: seconds of wall time after which no new restart starts and the running
            search stops at its next iteration (None: no limit); the polish of a converged
            restart still runs.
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
    grasp_cost: GraspCost = "keep"
    grasp_iterations: int = 4
    path_cost: bool = True
    penalty_weight: float = 10.0
    converge: float = 0.05
    accept: float = 0.5
    seed: int = 0
    time_limit: float | None = None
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
        if not isinstance(self.path_cost, bool | np.bool_):
            raise PlanningError(f"path_cost must be True or False; got {self.path_cost!r}")
        tl = self.time_limit
        if tl is not None and (isinstance(tl, bool) or not isinstance(tl, (int, float))
                               or not math.isfinite(tl) or tl <= 0):
            raise PlanningError(f"time_limit must be a positive number of seconds or None; got "
                                f"{tl!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise PlanningError(f"seed must be a non-negative integer; got {self.seed!r}")
        if not 0 < self.converge <= self.accept <= 0.7:
            raise PlanningError(f"need 0 < converge <= accept <= 0.7 (fractions of the goal "
                                f"tolerance; the polish adds up to 0.2 more); got converge "
                                f"{self.converge!r}, accept {self.accept!r}")


@dataclass
class ShootingProblem:
    """A planning problem: the system, its start ``(θ, g_po, η)``, the goal and the settings.

    Attributes:
        sys: the batched system.
        start: ``(θ (n,), g_po (4, 4), η (m, 5))`` the start arrays.
        goal: the goal.
        opts: the settings.
        L: the length scale of the goal rows.
        friction: every contact has friction data (the force-closure rows are used).
        margin_bound: the force-closure margin kept along the path.
        start_margin: the start's force-closure margin (0 without friction data).
        free_contacts: contacts whose α_o the goal leaves free.
        free_object: the goal leaves the object pose free.
    """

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
    def goal_rows(self, r: Roll) -> F:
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

    def goal_errors(self, r: Roll) -> tuple[float, float, float]:
        """Worst (position / L, angle, contact / L) of the first trajectory of ``r``."""
        rows = self.goal_rows(Roll(r.th[:1], r.g[:1], r.eta[:1]))[0]
        pos = ang = con = 0.0
        i = 0
        if self.goal.object_pose is not None:
            pos, ang = float(np.linalg.norm(rows[:3])), float(np.linalg.norm(rows[3:6]))
            i = 6
        rest = rows[i:].reshape(-1, 3)
        if rest.size:
            con = float(np.max(np.linalg.norm(rest, axis=1)))
        return pos, ang, con

    def converged(self, r: Roll, fraction: float | None = None) -> bool:
        """Every goal error below ``fraction`` (default ``converge``) of its tolerance."""
        tol = self.goal.tolerance
        pos, ang, con = self.goal_errors(r)
        c = self.opts.converge if fraction is None else fraction
        return pos <= c * tol.position and ang <= c * tol.angle and con <= c * tol.contact

    # -------------------------------------------------------------- penalties
    def penalty_rows(self, r: Roll, fc_margins: F | None) -> F:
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

    def fc_margins(self, r: Roll, every: int) -> F:
        """``(B, N)`` force-closure margins at the segment ends.

        One :func:`~dexkin.stability.force_closure_batch` call for all of them (equal to
        :func:`~dexkin.stability.force_closure` per state; the compiled kernel where it
        applies, the reference LP elsewhere).
        """
        from dexkin.stability import ContactSystem, force_closure_batch, friction_models

        idx = np.arange(every, r.th.shape[1], every)
        B = r.th.shape[0]
        th = r.th[:, idx].reshape(-1, self.sys.n)
        g = r.g[:, idx].reshape(-1, 4, 4)
        eta = r.eta[:, idx].reshape((-1,) + r.eta.shape[2:])
        kin = self.sys.cg.evaluate(th, g, eta, check=False)
        frames = se3.inverse(g)[:, None] @ kin.g_palm_contact
        cs = ContactSystem.from_frames(frames, friction_models(self.sys.grasp.contacts))
        return np.asarray(force_closure_batch(cs).margin, dtype=np.float64).reshape(B, len(idx))

    # -------------------------------------------------------------- path rows
    def path_rows(self, r: Roll) -> F:
        """``(B, 6S)`` the object's motion over each of the S integration steps.

        Rows ``√S (log(R_jᵀ R_{j+1}), (p_{j+1} − p_j) / L)``: their sum of squares is the
        path's energy ``∫ ‖(ω, v / L)‖² dt`` (unit total time), whose minimum over paths of a
        given length is reached at uniform speed, where it is the length squared.
        """
        g = r.g
        S = g.shape[1] - 1
        R = g[:, :, :3, :3]
        rot = so3.log(np.swapaxes(R[:, :-1], -1, -2) @ R[:, 1:])
        tra = np.diff(g[:, :, :3, 3], axis=1) / self.L
        return math.sqrt(S) * np.concatenate([rot, tra], axis=-1).reshape(g.shape[0], 6 * S)

    # -------------------------------------------------------------- grasp rows
    def grasp_rows(self, r: Roll, final_margin: F | None) -> F | None:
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


def build_problem(grasp: Grasp, state: GraspState, goal: Goal,
                  opts: ShootingOptions) -> ShootingProblem:
    """The :class:`ShootingProblem` of a start and goal (the start's margin checked).

    Raises:
        PlanningError: the grasp is not supported, or the start is not force closure.
    """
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
    return ShootingProblem(sysm, start, goal, opts, length_scale(grasp), fric, bound, start_margin,
                    free_contacts=free, free_object=goal.object_pose is None)


# ---------------------------------------------------------------------------- solver
class Evaluation(NamedTuple):
    """A rolled-out batch of command sets and its rows."""

    roll: Roll
    goal: F  # (B, Rg)
    pen: F  # (B, Rp)
    grasp: F | None  # (B, Rq)
    margins: F | None  # (B, N) force-closure margins at the segment ends
    path: F | None = None  # (B, 6S) path rows (ShootingOptions.path_cost)


def evaluate(pb: ShootingProblem, W: F, steps: int, *, fc: bool, base: Roll | None = None,
             first: NDArray[np.intp] | None = None) -> Evaluation:
    """Roll out ``W (B, N, n)`` and its rows; ``fc=False`` puts zeros for the margin rows.

    ``base``, ``first``: see :meth:`ShootingSystem.rollout`.
    """
    th0, g0, e0 = pb.start
    r = pb.sys.rollout(th0, g0, e0, W, steps, base=base, first=first)
    margins = None
    if pb.friction:
        margins = (pb.fc_margins(r, steps) if fc
                   else np.full((W.shape[0], W.shape[1]), math.inf))
    final = margins[:, -1] if margins is not None and fc else None
    return Evaluation(r, pb.goal_rows(r), pb.penalty_rows(r, margins), pb.grasp_rows(r, final),
                 margins, pb.path_rows(r) if pb.opts.path_cost else None)


def merit(ev: Evaluation, i: int = 0) -> float:
    """The sum of squares of the goal and penalty rows of batch item i."""
    return float(np.sum(ev.goal[i] ** 2) + np.sum(ev.pen[i] ** 2))


def _pick(ev: Evaluation, i: int) -> Evaluation:
    sl = slice(i, i + 1)
    return Evaluation(Roll(ev.roll.th[sl], ev.roll.g[sl], ev.roll.eta[sl]), ev.goal[sl], ev.pen[sl],
                 None if ev.grasp is None else ev.grasp[sl],
                 None if ev.margins is None else ev.margins[sl],
                 None if ev.path is None else ev.path[sl])


def _jacobians(pb: ShootingProblem, W: F, cur: Evaluation, steps: int, *,
               fc: bool) -> tuple[F, F, F | None, F | None]:
    """Forward differences at ``W`` of the goal + penalty, the grasp and the path rows."""
    N, n = W.shape
    P = N * n
    h = pb.opts.fd_step
    Wb = np.repeat(W.reshape(1, P), P, axis=0) + h * np.eye(P)
    # Perturbation p moves segment p // n: its run before that segment is cur's.
    pert = evaluate(pb, Wb.reshape(P, N, n), steps, fc=fc, base=cur.roll,
                    first=np.arange(P, dtype=np.intp) // n)
    r0 = np.concatenate([cur.goal[0], cur.pen[0]])
    Jr = (np.concatenate([pert.goal, pert.pen], axis=1) - r0).T / h
    Jq = None
    if cur.grasp is not None and pert.grasp is not None:
        Jq = (pert.grasp - cur.grasp[0]).T / h
    Jp = None
    if cur.path is not None and pert.path is not None:
        Jp = (pert.path - cur.path[0]).T / h
    return r0, Jr, Jq, Jp


def _null_space_step(pb: ShootingProblem, Jr: F, Jq: F, q0: F) -> F | None:
    """The damped Gauss–Newton step ``(P,)`` of rows ``q0`` in the null space of ``Jr``.

    ``Jq`` is the Jacobian of ``q0``, ``Jr`` that of the goal and penalty rows; None when the
    null space is empty.

    Weak null-space directions are second order: a full step along them would leave the
    region where the goal can be restored, so the step is damped, relative to ``‖A‖₂²``
    (``A = Jq N``), which unlike A's column norms does not depend on the (arbitrary) basis N
    of the null space.
    """
    _, sv, Vt = np.linalg.svd(Jr, full_matrices=True)
    top = sv[0] if sv.size else 0.0
    rk = int(np.sum(sv > _fd_rcond(pb.opts.fd_step) * max(top, 1e-300)))
    Nb = Vt[rk:].T
    if not Nb.shape[1]:
        return None
    A = Jq @ Nb
    mu = 1e-2 * float(np.linalg.norm(A, 2)) ** 2 + 1e-300
    return np.asarray(Nb @ -np.linalg.solve(A.T @ A + mu * np.eye(A.shape[1]), A.T @ q0))


def _grasp_cost(ev: Evaluation) -> float:
    return math.inf if ev.grasp is None else float(np.sum(ev.grasp[0] ** 2))


def improve_grasp(pb: ShootingProblem, W: F, cur: Evaluation, steps: int, iters: int,
             log: list[str]) -> tuple[F, Evaluation]:
    """Lower the grasp rows in the null space of the goal (section 5's expansion of the task).

    Each round: a Gauss–Newton step of the grasp rows restricted to the null space of the goal
    and penalty Jacobian, then a restoration of the goal by :func:`solve_lm` (grasp rows unused);
    kept when the goal is still met and the grasp cost fell, else the step is halved.
    """
    if cur.grasp is None or iters <= 0:
        return W, cur
    N, n = W.shape
    weight = 1.0
    fc = pb.friction
    for rnd in range(iters):
        _, Jr, Jq, _ = _jacobians(pb, W, cur, steps, fc=pb.opts.grasp_cost == "margin" or fc)
        if Jq is None:
            break
        assert cur.grasp is not None
        dq = _null_space_step(pb, Jr, Jq, cur.grasp[0])
        if dq is None:
            break
        improved = False
        while weight > 1e-3:
            W1 = W + _clamp(weight * dq, pb.opts.max_step).reshape(N, n)
            W2, ev2, ok = solve_lm(pb, W1, steps, 6, log)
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


def _path_energy(ev: Evaluation, i: int) -> float:
    return math.inf if ev.path is None else float(np.sum(ev.path[i] ** 2))


def _shorter(pb: ShootingProblem, ev: Evaluation, i: int, j: int, merits: F,
             current: float) -> bool:
    """Take trial j (trial i plus the path step) instead of trial i.

    Yes when it shortens the path, its merit is at most twice i's and below the current one,
    and it is converged whenever i is.
    """
    if not (merits[j] <= 2.0 * merits[i] and merits[j] < current
            and _path_energy(ev, j) < _path_energy(ev, i)):
        return False

    def done(t: int) -> bool:
        e = _pick(ev, t)
        return pb.converged(e.roll) and not np.any(e.pen[0] > 0)
    return done(j) or not done(i)


def _clamp(d: F, max_step: float) -> F:
    mx = float(np.max(np.abs(d))) if d.size else 0.0
    return d * (max_step / mx) if mx > max_step else d


@dataclass
class JacobianMemo:
    """The last forward-difference Jacobian of :func:`solve_lm` (``J`` ``(R, P)``, or None).

    A :func:`solve_lm` given a memo stores each Jacobian it computes there, and, when the memo
    holds one of the same shape on entry, takes its first step with it (a chord step: the
    polish that follows the search moves W only by the small change between the search's and
    the final step count, over which the Jacobian hardly changes); a chord step that does not
    lower the merit is dropped without changing the damping, and the next iteration
    differentiates afresh.
    """

    J: F | None = None


def solve_lm(pb: ShootingProblem, W0: F, steps: int, iters: int, log: list[str],
             deadline: float | None = None,
             memo: JacobianMemo | None = None) -> tuple[F, Evaluation, bool]:
    """Levenberg–Marquardt on the goal and penalty rows from ``W0 (N, n)``.

    ``deadline`` (a ``time.perf_counter()`` value) stops the iterations once passed; the
    result is then judged like any other (converged or not).  ``memo``: see
    :class:`JacobianMemo`.
    """
    N, n = W0.shape
    P = N * n
    W = W0.copy()
    fc = pb.friction
    cur = evaluate(pb, W[None], steps, fc=fc)
    lam = 1e-3
    for it in range(iters):
        if pb.converged(cur.roll) and not np.any(cur.pen[0] > 0):
            return W, cur, True
        if deadline is not None and time.perf_counter() > deadline:
            log.append(f"  it {it}: time limit reached")
            break
        r0 = np.concatenate([cur.goal[0], cur.pen[0]])
        chord = (it == 0 and memo is not None and memo.J is not None
                 and memo.J.shape == (r0.size, P))
        Jp = None
        if chord:
            assert memo is not None and memo.J is not None
            Jr = memo.J
        else:
            # Forward-difference Jacobian: all perturbations in one batch.  The margin rows
            # (LPs) are differentiated only when the margin comes near the bound somewhere.
            near = (cur.margins is not None
                    and float(np.min(cur.margins)) < 2.0 * pb.margin_bound)
            r0, Jr, _, Jp = _jacobians(pb, W, cur, steps, fc=near)
            if memo is not None:
                memo.J = Jr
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
        # With the path cost: each step again plus the null-space step of the path rows
        # (the same batch); module doc of dexkin.planning.shooting.
        k = len(steps_)
        dn = (None if Jp is None or cur.path is None or pb.converged(cur.roll, PATH_PHASE)
              else _null_space_step(pb, Jr, Jp, cur.path[0]))
        if dn is not None:
            dn = _clamp(dn, pb.opts.max_step)
            steps_ += [d + dn for d in steps_]
        trial = W.reshape(1, P) + np.stack(steps_)
        ev = evaluate(pb, trial.reshape(len(steps_), N, n), steps, fc=fc)
        merits = np.array([merit(ev, i) for i in range(len(steps_))])
        best = int(np.argmin(merits[:k]))
        if dn is not None and _shorter(pb, ev, best, best + k, merits, merit(cur)):
            best += k
        if merits[best] < merit(cur):
            W = trial[best].reshape(N, n)
            cur = _pick(ev, best)
            lam = max(lams[best % k], 1e-14) if best % k else max(lam / 10.0, 1e-14)
        elif not chord:
            lam = lams[-1] * 10.0
            if lam > 1e8:
                break
        if it % 5 == 0:
            pos, ang, con = pb.goal_errors(cur.roll)
            log.append(f"  it {it}: merit {merit(cur):.3e}, errors {pos:.2e} {ang:.2e} "
                       f"{con:.2e}, λ {lam:.1e}")
    ok = pb.converged(cur.roll, pb.opts.accept) and not np.any(cur.pen[0] > 0)
    return W, cur, ok
