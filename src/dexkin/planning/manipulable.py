"""Planner for manipulable grasps whose contacts roll (the two-fingertip ball, sect. 5).

When the system is manipulable (R(J_oc) ⊆ R(J_f), sect. 4.1; two free fingertips on a ball
are), every Ṽ_oc = (V^b_po, η̇_gc1, …) is feasible (eq. 16), so the object twist and the contact
rates are independent inputs: the fingers follow by eq. (19).  The planner therefore moves

* the object straight to its goal, ``V^b_po = log(g_po⁻¹ g_goal) / T`` (a one-parameter
  subgroup: exact for the integrator), and
* every contact with a goal α_o along the straight line in the object's chart (v wrapped to
  the shorter way on periodic charts), ``α̇_o = Δα_o / T`` (spin ω_z = 0 for ``rolling``
  contacts; contacts without a goal keep α_o).

The finger-side coordinates (α_f, ψ) evolve as ball-on-ball rolling does and are not goals:
a goal α_f is refused with a :class:`PlanningError` (it is not unreachable — for two free
fingertips each contact's coordinates form a controllable rolling system of their own — but
this planner does not plan it).
With friction data on every contact the plan's own run watches force closure; when the straight
plan loses it, two two-segment orderings (contacts first, then the object; and the reverse) are
tried, and the planner raises rather than return a plan that loses closure.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from dexkin.analysis.kinematic import manipulable
from dexkin.grasp.grasp import Grasp, GraspState
from dexkin.lie import se3
from dexkin.planning.goal import Goal, PlanningError
from dexkin.planning.plan import Plan, simulate_plan
from dexkin.planning.verify import has_friction, sample_closure

__all__ = ["ROLLING_MODELS", "is_manipulable_rolling", "plan_manipulable"]

F = NDArray[np.float64]

#: Contact models whose η̇_gc starts with α̇_o.
ROLLING_MODELS: tuple[str, ...] = ("pure_rolling", "rolling")


def is_manipulable_rolling(grasp: Grasp, state: GraspState) -> bool:
    """Every contact rolls (pure or with spin) on a surface and the grasp is manipulable."""
    if not all(c.has_surface and c.model.name in ROLLING_MODELS for c in grasp.contacts):
        return False
    kin = grasp.kinematics(state)
    return bool(manipulable(kin.J_oc, kin.J_f).manipulable)


def _delta_alpha(grasp: Grasp, k: int, a0: F, a1: F) -> F:
    d = a1 - a0
    dom = grasp.pair(k).object_surface.domain
    for i, per in ((0, dom.u_periodic), (1, dom.v_periodic)):
        if per:
            b = dom.u_bounds if i == 0 else dom.v_bounds
            P = b[1] - b[0]
            d[i] = (d[i] + P / 2) % P - P / 2
    return d


def plan_manipulable(grasp: Grasp, state: GraspState, goal: Goal, *,
                     steps_per_segment: int = 50, simulate: bool = True) -> Plan:
    """Plan a manipulable rolling grasp to ``goal`` (module doc).

    Raises:
        PlanningError: the grasp is not manipulable or not rolling, or (with friction) every
            candidate plan loses force closure.
    """
    if not is_manipulable_rolling(grasp, state):
        raise PlanningError("plan_manipulable needs a manipulable grasp whose contacts are all "
                            f"{' or '.join(ROLLING_MODELS)} on surfaces")
    goal.check_for(grasp.m)
    fixed_f = [k for k in range(grasp.m) if goal.alpha_f(k) is not None]
    if fixed_f:
        raise PlanningError(f"the manipulable planner plans object poses and object contact "
                            f"points (alpha_o) only; the goal fixes alpha_f of contact(s) "
                            f"{fixed_f}: leave it free")
    V = np.zeros(6)
    if goal.object_pose is not None:
        V = se3.log(se3.inverse(state.object_pose) @ goal.object_pose)
    rates: list[F] = []
    near_pole = math.inf
    for k, c in enumerate(grasp.contacts):
        a0 = state.eta[k, :2]
        a1 = goal.alpha_o(k)
        d = np.zeros(2) if a1 is None else _delta_alpha(grasp, k, a0, a1)
        rates.append(np.concatenate([d, np.zeros(c.model.dim - 2)]))
        dom = grasp.pair(k).object_surface.domain
        if dom.singular:
            for a in (a0, a0 + d):
                near_pole = min(near_pole, dom.u_bounds[1] - abs(float(a[0])))
    # Keep the object's chart: no switch on a straight path between points off the margin.
    margin = min(0.3, 0.5 * near_pole) if math.isfinite(near_pole) else 0.3
    if margin <= 1e-3:
        raise PlanningError(f"a contact goal or start is within {near_pole:.3g} of the object "
                            "chart's pole; give it in a chart away from the pole")
    eta_rates = np.concatenate(rates)
    zero_eta = np.zeros_like(eta_rates)
    candidates = [
        ("straight", [np.concatenate([V, eta_rates])], "constant"),
        ("contacts_first", [np.concatenate([np.zeros(6), eta_rates]),
                            np.concatenate([V, zero_eta])], "bump"),
        ("object_first", [np.concatenate([V, zero_eta]),
                          np.concatenate([np.zeros(6), eta_rates])], "bump"),
    ]
    fric = has_friction(grasp)
    last = ""
    for name, vals, profile in candidates:
        plan = Plan(mode="dextrous", segments=tuple((float(i), v) for i, v in enumerate(vals)),
                    segment_duration=1.0, input_kind="native", profile=profile,
                    steps_per_segment=steps_per_segment, switch_margin=margin, goal=goal,
                    planner="manipulable", info={"ordering": name})
        if not (simulate or fric):
            return plan
        # The run without force-closure events, then the margins of all its samples in one
        # batch: the same states the run's force_closure_lost event would test.  A run that
        # keeps closure to its end is the one that event would give; any other is run again
        # with the event, for its exact stop.
        tr = simulate_plan(grasp, state, plan)
        if tr.stopped_early is None and (not fric or bool(np.all(sample_closure(grasp, tr)[0]))):
            return replace(plan, trajectory=tr)
        if fric:
            tr = simulate_plan(grasp, state, plan, check_force_closure=True)
        stop = tr.stopped_early
        if stop is None:
            return replace(plan, trajectory=tr)
        last = f"{name}: {stop.kind} at t = {stop.time:.4g} ({stop.detail})"
        if stop.kind != "force_closure_lost":
            break
    raise PlanningError(f"no plan found for this goal; {last}")
