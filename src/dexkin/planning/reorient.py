"""Reorientation by rolling and finger gaiting (issue 20, Han & Trinkle ICRA 1998).

:func:`plan_reorientation` turns the grasped object to a goal orientation that one rolling
phase may not reach, by alternating roll phases and gait steps:

1. **Roll.**  With ``R`` the object's orientation (of g_po) and ``R*`` the goal, the body-frame
   axis-angle ``ω θ = log(Rᵀ R*)`` gives the geodesic; the intermediate goal is
   ``R exp(min(θ, max_step) ω^)`` with the object frame's origin kept.  The roll is the
   constructive plan of that geodesic: the :func:`~dexkin.trajectory.simulate` mode
   ``"object"`` with the constant body twist ``V^b_po = (0, ω · rate)`` (the minimum-norm θ̇
   of eq. (12), the contacts rolling by eq. (10)), a :class:`~dexkin.planning.Plan` of one
   segment.  A run that stops at an event (a joint limit, force closure lost, an infeasible
   twist) is cut to ``backoff`` times the event time and run again; the part kept is a phase
   only if it turns the object by at least ``min_roll``.  Each kept roll is verified by
   :func:`~dexkin.planning.verify_plan` (an independent run with ``refine``× the steps: its
   intermediate goal, the closure residual, the force-closure margin) and its joint angles are
   checked against the limits at every sample.
2. **Gait step** when a roll stalls: the fingers are tried in the order of their nearness to a
   joint limit (smallest distance relative to the joint's range first); a finger steps
   (:func:`~dexkin.planning.gait.gait_step`) to the object's surface point that is now where
   its contact was in the palm frame at the start of the reorientation (the object's
   position is kept, so that point is on the surface of a sphere whose centre is the object
   frame's origin; in general the nearest surface point), which brings the finger back to its
   start region of the workspace.  The first step that the gait step accepts (its holding set
   force closure, reachable, collision-free, closed) is taken.

The loop ends when the orientation error ``‖log(Rᵀ R*)‖`` is within ``tolerance`` (a start that
already meets it gives no phase and ``plan`` None), or raises :class:`ReorientationError` (a
:class:`~dexkin.exceptions.PlanningError`) with the error reached and the phases done when
the phase or time budget runs out or no roll and no gait step makes progress: never a silent
partial success.  A complete plan is checked once more from its samples alone
(:func:`~dexkin.planning.phased_verify.verify_phased_plan`: contacts located afresh, the
holding margin of the active contacts, joint limits, the lifted finger's clearance).

The gait steps prefer (``GaitOptions(prefer="centred")``) the pre-place configuration with the
largest smallest relative joint slack among the inverse-kinematics solutions, not the one
nearest the lifted configuration, which may sit on the joint limit the roll stopped at.  A
finger stepped since the last roll that moved is not stepped again (a step may still leave it
near a limit; the next roll would stall at once).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._validation import as_float, as_int
from dexkin.exceptions import PlanningError
from dexkin.grasp.grasp import Grasp, GraspState
from dexkin.lie import se3, so3
from dexkin.planning.gait import GaitOptions, gait_step, joint_slack
from dexkin.planning.goal import Goal, Tolerance
from dexkin.planning.phased_verify import verify_phased_plan
from dexkin.planning.phases import Phase, PhasedPlan, PhaseSamples
from dexkin.planning.plan import Plan, simulate_plan
from dexkin.planning.verify import has_friction, verify_plan

__all__ = ["ReorientOptions", "ReorientReport", "ReorientationError", "orientation_error",
           "plan_reorientation"]

F = NDArray[np.float64]


@dataclass(frozen=True)
class ReorientOptions:
    """Options of :func:`plan_reorientation`.

    Attributes:
        tolerance: the goal's orientation tolerance (rad).
        max_step: largest rotation of one roll phase (rad).
        rate: the roll's angular speed (rad per unit time).
        steps_per_rad: integration steps per radian rolled (at least 4 per roll).
        min_roll: a roll that turns the object less than this (rad) is a stall.
        backoff: fraction of an event-stopped roll's duration kept (0 < backoff < 1).
        leads: a gait step's candidate targets: the finger's start contact point turned back
            by each of these angles (rad) about the remaining rotation's axis (through the
            object frame's origin), in this order; the first the gait step accepts is taken.
        max_phases: the phase budget (a gait step is three phases).
        time_limit: the planning time budget (seconds; None: none).
        refine: step refinement of each roll's verification.
        intermediate_tol: position and angle tolerance of each roll's intermediate goal (the
            verification's :class:`~dexkin.planning.Tolerance`, relative position / rad).
        margin_samples: samples per roll on which the force-closure margin is evaluated.
        verify_every: the whole plan's check (:func:`~dexkin.planning.phased_verify.
            verify_phased_plan`, from its samples alone) looks at every this-many-th sample.
        gait: the :class:`~dexkin.planning.gait.GaitOptions` of the gait steps; by default
            ``prefer="centred"`` (the pre-place configuration farthest from the joint limits).
    """

    tolerance: float = 1e-5
    max_step: float = 0.5
    rate: float = 1.0
    steps_per_rad: int = 40
    min_roll: float = 1e-3
    backoff: float = 0.95
    leads: tuple[float, ...] = (0.0,)
    max_phases: int = 40
    time_limit: float | None = 120.0
    refine: int = 2
    intermediate_tol: float = 1e-5
    margin_samples: int = 8
    verify_every: int = 2
    gait: GaitOptions = field(default_factory=lambda: GaitOptions(prefer="centred"))

    def __post_init__(self) -> None:
        for name in ("tolerance", "max_step", "rate", "min_roll", "intermediate_tol"):
            object.__setattr__(self, name, as_float(getattr(self, name), name, positive=True))
        leads = tuple(as_float(a, "leads") for a in self.leads)
        if not leads:
            raise PlanningError("leads needs at least one angle")
        object.__setattr__(self, "leads", leads)
        b = as_float(self.backoff, "backoff", positive=True)
        if not b < 1:
            raise PlanningError(f"backoff must be in (0, 1); got {self.backoff!r}")
        object.__setattr__(self, "backoff", b)
        for name, lo in (("steps_per_rad", 1), ("max_phases", 1), ("refine", 1),
                         ("margin_samples", 2), ("verify_every", 1)):
            object.__setattr__(self, name, as_int(getattr(self, name), name, minimum=lo,
                                                  maximum=1_000_000))
        if self.time_limit is not None:
            object.__setattr__(self, "time_limit",
                               as_float(self.time_limit, "time_limit", positive=True))
        if not isinstance(self.gait, GaitOptions):
            raise PlanningError(f"gait must be GaitOptions; got {type(self.gait).__name__}")


@dataclass(frozen=True)
class ReorientReport:
    """What :func:`plan_reorientation` did and checked.

    Attributes:
        start_error: orientation error at the start (rad).
        final_error: orientation error at the end (rad).
        phases: the phase kinds (``"roll"``, ``"lift index"``, …).
        rolls: per roll phase: its rotation (rad), why it ended (``"goal"``, ``"step"`` or the
            event), the verification's closure residual and minimum force-closure margin, the
            smallest distance of a joint to its limits.
        gaits: per gait step the :class:`~dexkin.planning.gait.GaitReport` as a dict.
        closure_residual: the largest closure residual over the rolls' verifications, the
            placed contacts and the whole plan's check.
        min_margin: the smallest force-closure margin of the active contacts along the plan
            (the rolls' verified margins, the gait steps' holding margins, the whole plan's
            check); None without friction data and phases.
        planning_time_s: wall time.
        verification: per phase the :class:`~dexkin.planning.phased_verify.PhaseCheck` of
            the whole plan's check, as a dict (empty until the plan is complete).
    """

    start_error: float
    final_error: float
    phases: tuple[str, ...]
    rolls: tuple[dict[str, Any], ...]
    gaits: tuple[dict[str, Any], ...]
    closure_residual: float
    min_margin: float | None
    planning_time_s: float
    verification: tuple[dict[str, Any], ...] = ()

    def as_dict(self) -> dict[str, Any]:
        """JSON-able."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


class ReorientationError(PlanningError):
    """The reorientation did not reach its goal: the error reached and the phases done.

    Attributes:
        angle_error: orientation error reached (rad).
        plan: the phases done (a :class:`PhasedPlan`), None when none was.
        report: the :class:`ReorientReport` so far.
    """

    def __init__(self, message: str, angle_error: float, plan: PhasedPlan | None,
                 report: ReorientReport) -> None:
        super().__init__(message)
        self.angle_error = angle_error
        self.plan = plan
        self.report = report


def orientation_error(R: ArrayLike, R_goal: ArrayLike) -> F:
    """Body-frame rotation vector ``log(Rᵀ R*)`` ``(3,)`` from R to R* (its norm: the angle)."""
    return so3.log(np.asarray(R).T @ np.asarray(R_goal))


def _goal_rotation(goal: ArrayLike) -> F:
    g = np.asarray(goal, dtype=np.float64)
    if g.shape == (3,) and bool(np.all(np.isfinite(g))):
        return so3.exp(g)
    if g.shape == (3, 3):
        return se3.check_transform(se3.from_rotation_translation(g, np.zeros(3)),
                                   "goal_rotation")[:3, :3]
    raise PlanningError(f"goal_rotation must be a (3, 3) rotation or a (3,) rotation vector; "
                        f"got shape {g.shape}")


def _roll_plan(grasp: Grasp, omega: F, T: float, steps: int, goal: Goal) -> Plan:
    """One segment of mode ``"object"``: body twist ``(0, ω)`` for time T (``value = V T``)."""
    value = np.concatenate([np.zeros(3), omega * T])
    return Plan(mode="object", segments=((0.0, value),), segment_duration=T,
                input_kind="native", profile="constant", steps_per_segment=steps,
                switch_margin=0.3, goal=goal, planner="reorient_roll",
                info={"body_rotation": (omega * T).tolist()})


def _joint_slack(grasp: Grasp, theta: F) -> F:
    """``(S, n_chain_fingers)`` each finger's smallest joint distance to a limit / range."""
    out, col = [], 0
    for fin in grasp.fingers:
        if fin.config_is_pose:
            continue
        out.append(joint_slack(fin, theta[:, col:col + fin.dof]))
        col += fin.dof
    return np.stack(out, axis=-1)


class _Roll:
    """A verified roll phase (or the reason none was made)."""

    def __init__(self, samples: PhaseSamples | None, state: GraspState | None,
                 info: dict[str, Any], stop_slack: F | None) -> None:
        self.samples, self.state, self.info = samples, state, info
        self.stop_slack = stop_slack  # (n_fingers,) joint slack where the run stopped


def _roll(grasp: Grasp, state: GraspState, R_goal: F, t0: float,
          opts: ReorientOptions) -> _Roll:
    g = state.object_pose
    w = orientation_error(g[:3, :3], R_goal)
    theta = float(np.linalg.norm(w))
    step = min(theta, opts.max_step)
    omega = w / theta * opts.rate
    T = step / opts.rate
    fric = has_friction(grasp)
    ended = "goal" if step == theta else "step"
    stop_slack: F | None = None
    for attempt in range(2):
        steps = max(4, math.ceil(opts.steps_per_rad * T * opts.rate))
        target = g @ se3.from_rotation_translation(so3.exp(omega * T), np.zeros(3))
        tol = Tolerance(position=opts.intermediate_tol, angle=opts.intermediate_tol,
                        contact=opts.intermediate_tol)
        plan = _roll_plan(grasp, omega, T, steps, Goal(object_pose=target, tolerance=tol))
        tr = simulate_plan(grasp, state, plan, check_force_closure=fric)
        if tr.stopped_early is None:
            break
        ev = tr.stopped_early
        ended = f"{ev.kind}: {ev.detail}"
        T = opts.backoff * float(ev.time)
        stop_slack = _joint_slack(grasp, tr.theta[-1:])[0]  # at the event
        if attempt or T * opts.rate < opts.min_roll:
            return _Roll(None, None, {"ended": ended, "rotation": 0.0}, stop_slack)
    else:  # pragma: no cover - the loop breaks or returns
        raise AssertionError
    ver = verify_plan(grasp, state, plan, refine=opts.refine, margin_samples=opts.margin_samples)
    slack = _joint_slack(grasp, tr.theta)
    info = {"rotation": T * opts.rate, "ended": ended,
            "closure_residual": ver.closure_residual, "min_margin": ver.min_margin,
            "min_joint_slack": float(slack.min()), "verification": ver.reason or "success"}
    if not ver.success or slack.min() < 0:
        raise PlanningError(f"a roll phase of {T * opts.rate:.4g} rad failed its verification: "
                            f"{ver.reason or 'a joint leaves its limits'}")
    t = t0 + tr.t
    t[0] = t0
    samples = PhaseSamples(t, tr.object_pose, tr.theta, tr.eta,
                           np.ones(tr.eta.shape[:2], dtype=bool), tr.chart)
    offsets = np.cumsum([0] + [f.dof for f in grasp.fingers])
    configs = [tr.theta[-1, offsets[i]:offsets[i + 1]] for i in range(len(grasp.fingers))]
    return _Roll(samples, grasp.state(tr.object_pose[-1], configs), info,  # η located again
                 stop_slack)


def _target_alpha(grasp: Grasp, state: GraspState, p_palm: F) -> F:
    """α of the object surface's point nearest to the palm point ``p_palm (3,)`` now."""
    surf = grasp.object_surface
    if surf is None:
        raise PlanningError("a gait step needs an object surface")
    g_ps = state.object_pose @ grasp.object_surface_pose
    return surf.project(se3.transform_points(se3.inverse(g_ps), p_palm), strict=False)


def plan_reorientation(grasp: Grasp, state: GraspState, goal_rotation: ArrayLike, *,
                       options: ReorientOptions | None = None,
                       ) -> tuple[PhasedPlan | None, ReorientReport]:
    """Roll and gait the object from ``state`` to the goal orientation (module docstring).

    Args:
        grasp: the grasp (chain fingers, spherical fingertips for the gait steps).
        state: the unbatched, closed start.
        goal_rotation: the goal orientation of g_po: a ``(3, 3)`` rotation, or a ``(3,)``
            rotation vector r (the goal ``exp(r^)``), in the palm frame.
        options: :class:`ReorientOptions`.

    Returns:
        ``(plan, report)``: the :class:`PhasedPlan` (None when the start meets the goal) and
        the :class:`ReorientReport`.

    Raises:
        ReorientationError: the budget ran out, no roll and no gait step made progress, or a
            roll failed its verification (the error reached, the phases done).
        PlanningError: bad input; the complete plan failing :func:`~dexkin.planning.
            phased_verify.verify_phased_plan`.
    """
    opts = ReorientOptions() if options is None else options
    if state.batch_shape:
        raise PlanningError(f"plan from one (unbatched) state; got batch {state.batch_shape}")
    if any(f.config_is_pose for f in grasp.fingers):
        raise PlanningError("plan_reorientation moves serial-chain fingers; the grasp has a "
                            "free fingertip")
    R_goal = _goal_rotation(goal_rotation)
    clock = time.perf_counter()
    start_points = grasp.kinematics(state).contact_points.copy()
    phases: list[Phase] = []
    samples: list[PhaseSamples] = []
    rolls: list[dict[str, Any]] = []
    gaits: list[dict[str, Any]] = []
    names = tuple(f.name for f in grasp.fingers)
    contact_finger = tuple(c.finger for c in grasp.contacts)
    start_err = float(np.linalg.norm(orientation_error(state.object_pose[:3, :3], R_goal)))

    def report(err: float) -> ReorientReport:
        closure = [r["closure_residual"] for r in rolls] + [g["closure_residual"] for g in gaits]
        margins = ([r["min_margin"] for r in rolls if r.get("min_margin") is not None]
                   + [g["holding_margin"] for g in gaits])
        kinds = tuple(p.kind if p.finger is None else f"{p.kind} {p.finger}" for p in phases)
        return ReorientReport(start_err, err, kinds, tuple(rolls), tuple(gaits),
                              max(closure, default=0.0), min(margins, default=None),
                              time.perf_counter() - clock)

    def plan_so_far() -> PhasedPlan | None:
        if not phases:
            return None
        return PhasedPlan(tuple(phases), tuple(samples), names, contact_finger,
                          {"planner": "reorientation"})

    def fail(why: str, err: float) -> ReorientationError:
        return ReorientationError(
            f"reorientation failed: {why}; orientation error reached {err:.4g} rad (start "
            f"{start_err:.4g}, tolerance {opts.tolerance:g}) after {len(phases)} phase(s)",
            err, plan_so_far(), report(err))

    t0 = 0.0
    stuck: set[str] = set()  # fingers stepped since the last roll that moved
    while True:
        err = float(np.linalg.norm(orientation_error(state.object_pose[:3, :3], R_goal)))
        if err <= opts.tolerance:
            break
        if len(phases) >= opts.max_phases:
            raise fail(f"the phase budget ({opts.max_phases}) ran out", err)
        if opts.time_limit is not None and time.perf_counter() - clock > opts.time_limit:
            raise fail(f"the time limit ({opts.time_limit:g} s) ran out", err)
        try:
            roll = _roll(grasp, state, R_goal, t0, opts)
        except PlanningError as exc:  # a roll that fails its verification: the phases done
            raise fail(str(exc), err) from None
        if roll.samples is not None and roll.state is not None:
            phases.append(Phase("roll", None, float(roll.samples.t[0]),
                                float(roll.samples.t[-1])))
            samples.append(roll.samples)
            rolls.append(roll.info)
            state, t0 = roll.state, float(roll.samples.t[-1])
            if roll.info["ended"] in ("goal", "step"):
                continue
            err = float(np.linalg.norm(orientation_error(state.object_pose[:3, :3], R_goal)))
        if len(phases) + 3 > opts.max_phases:
            raise fail(f"the phase budget ({opts.max_phases}) ran out", err)
        step, why = None, []
        slack = (roll.stop_slack if roll.stop_slack is not None
                 else _joint_slack(grasp, state.joint_angles()[None])[0])
        if roll.samples is not None:
            stuck = set()  # the roll moved: every finger may step again
        axis = state.object_pose[:3, :3] @ orientation_error(state.object_pose[:3, :3], R_goal)
        axis = axis / np.linalg.norm(axis)
        centre = state.object_pose[:3, 3]
        for j in np.argsort(slack, kind="stable"):
            fin = grasp.fingers[int(j)]
            ks = [k for k, c in enumerate(grasp.contacts) if c.finger == fin.name]
            if len(ks) != 1 or fin.name in stuck:
                continue
            for lead in opts.leads:
                # the start contact point, turned back by `lead` about the roll's axis
                p = centre + so3.exp(-lead * axis) @ (start_points[ks[0]] - centre)
                try:
                    alpha = _target_alpha(grasp, state, p)
                    step = gait_step(grasp, state, fin.name, alpha, t_start=t0,
                                     options=opts.gait)
                    break
                except PlanningError as exc:
                    why.append(f"{fin.name} (lead {lead:g}): {exc}")
            if step is not None:
                stuck.add(fin.name)
                break
        if step is None:
            none = (f"every finger was stepped since the last roll that moved: "
                    f"{sorted(stuck)}" if stuck else "no finger with one contact")
            raise fail(f"the roll stalled ({roll.info['ended']}) and no gait step was "
                       f"possible ({'; '.join(why) or none})", err)
        phases.extend(step.plan.phases)
        samples.extend(step.plan.samples)
        gaits.append(step.report.as_dict())
        state, t0 = step.state, step.plan.t_end
    plan = plan_so_far()
    if plan is None:
        return None, report(err)
    ver = verify_phased_plan(grasp, plan, every=opts.verify_every,
                             friction=opts.gait.friction, n_edges=opts.gait.n_edges,
                             cone=opts.gait.cone)
    if not ver.success:
        raise PlanningError(f"the reorientation plan failed its verification "
                            f"(verify_phased_plan): {ver.reason}")
    rep = report(err)
    rep = dataclasses.replace(rep, min_margin=min(
        [m for m in (rep.min_margin,) if m is not None] + [c.min_margin for c in ver.phases]),
        closure_residual=max([rep.closure_residual]
                             + [c.max_closure_residual for c in ver.phases]),
        verification=tuple({k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                            for k, v in dataclasses.asdict(c).items()}  # JSON: inf -> null
                           for c in ver.phases))
    plan = PhasedPlan(plan.phases, plan.samples, names, contact_finger,
                      {"planner": "reorientation", "report": rep.as_dict()})
    return plan, rep
