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

**Path cost** (``path_cost=True``, the default).  The goal fixes where the object ends, not
how it gets there: a command set that turns the ball 1.8 rad on the way to a net 0.3 rad meets
the goal as well as a direct one.  The path rows (:meth:`ShootingProblem.path_rows
<dexkin.planning.shooting_solver.ShootingProblem.path_rows>`) hold the object's rotation and
translation (/ L) over every integration step; their sum of squares is the path's energy, which
at a given length is smallest at uniform speed, where it is the length squared.  While some
goal error is above ``PATH_PHASE`` (100) times its tolerance, every Levenberg–Marquardt trial
is tried twice in the same batch, plain and plus the damped Gauss–Newton step of the path rows
in the null space of the goal and penalty Jacobian (the step of the grasp rows); the path
variant of the best plain trial is taken when it shortens the path, its merit is at most twice
the plain trial's and below the current one, and it is converged whenever the plain one is.
Near the goal the plain steps converge at their own rate, so the goal is met exactly as without
the cost.  On the benchmark's 3-finger hand goals the object's rotation path over its net
rotation fell from 2.3 / 4.8 / 1.8 to 1.6 / 2.5 / 1.4 (benchmarks/bench_planning.py,
``--no-path-cost`` for the other column).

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
from typing import Any, Literal, get_args

import numpy as np
from numpy.typing import NDArray

from dexkin.grasp.grasp import Grasp, GraspState
from dexkin.planning.goal import Goal, PlanningError
from dexkin.planning.plan import Plan, simulate_plan
from dexkin.planning.shooting_solver import (
    GRASP_COSTS,
    GraspCost,
    JacobianMemo,
    ShootingOptions,
    build_problem,
    evaluate,
    improve_grasp,
    merit,
    solve_lm,
)
from dexkin.planning.shooting_system import ShootingSystem, is_shooting_grasp, random_commands

__all__ = ["GOAL_KINDS", "GRASP_COSTS", "GoalKind", "GraspCost", "ShootingOptions",
           "ShootingSystem", "is_shooting_grasp", "plan_shooting", "random_commands",
           "sample_reachable_goal"]

F = NDArray[np.float64]

#: A kind of goal :func:`sample_reachable_goal` draws (the object pose and every α_o, the
#: pose only, the α_o only).
GoalKind = Literal["full", "object", "contacts"]

#: Kinds of goals :func:`sample_reachable_goal` draws.
GOAL_KINDS: tuple[str, ...] = get_args(GoalKind)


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
    pb = build_problem(grasp, state, goal, opts)
    fric, bound, start_margin = pb.friction, pb.margin_bound, pb.start_margin
    rng = np.random.default_rng(opts.seed)
    N = opts.segments
    log: list[str] = []
    best: tuple[float, str] = (math.inf, "")
    found: F | None = None
    steps_final = opts.final_steps_per_segment
    rs = 0
    deadline = None if opts.time_limit is None else t_start + opts.time_limit
    timed_out = False
    for rs in range(opts.restarts):
        if deadline is not None and rs and time.perf_counter() > deadline:
            timed_out = True
            break
        W0 = random_commands(grasp, rng, (N,), opts.init_scale)
        memo = JacobianMemo()
        W, ev, ok = solve_lm(pb, W0, opts.steps_per_segment, opts.max_iterations, log,
                             deadline, memo)
        errs = pb.goal_errors(ev.roll)
        if say is not None:
            say(f"restart {rs + 1}/{opts.restarts}: {'converged' if ok else 'not converged'}, "
                f"errors (pos/L, angle, contact/L) {errs[0]:.2e} {errs[1]:.2e} {errs[2]:.2e} "
                f"({time.perf_counter() - t_start:.1f} s)")
        if not ok:
            score = merit(ev)
            if score < best[0]:
                best = (score, f"{errs[0]:.2e}, {errs[1]:.2e}, {errs[2]:.2e}")
            continue
        W, ev = improve_grasp(pb, W, ev, opts.steps_per_segment, opts.grasp_iterations, log)
        # Polish with the final step count, doubled until a run with twice the steps agrees
        # to a fifth of the tolerance (the plan's verification uses twice the steps).
        while True:
            W2, ev2, ok2 = solve_lm(pb, W, steps_final, 8, log, memo=memo)
            if not ok2:
                break
            fine = evaluate(pb, W2[None], 2 * steps_final, fc=False)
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
        best_s = f"best errors pos/L, angle, contact/L: {best[1] or 'none'}"
        if timed_out or (deadline is not None and time.perf_counter() > deadline):
            raise PlanningError(f"the shooting planner reached its time limit of "
                                f"{opts.time_limit:g} s after {rs + (0 if timed_out else 1)} "
                                f"restart(s) without converging ({best_s}); allow more time")
        raise PlanningError(f"the shooting planner did not converge in {opts.restarts} restarts "
                            f"({best_s}); try more segments or restarts")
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


def sample_reachable_goal(grasp: Grasp, state: GraspState, rng: np.random.Generator, *,
                          kind: GoalKind = "full", segments: int = 2, scale: float = 0.3,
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
    pb = build_problem(grasp, state, dummy, opts)
    steps = opts.final_steps_per_segment
    for _ in range(tries):
        W = random_commands(grasp, rng, (1, segments), scale)
        ev = evaluate(pb, W, steps, fc=True)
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

