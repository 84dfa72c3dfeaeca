"""Checks of a phased plan from its samples alone: contacts, holding margin, limits, clearance.

:func:`verify_phased_plan` re-derives, at every sample of every phase of a
:class:`~dexkin.planning.phases.PhasedPlan` (or every ``every``-th, and always the last),
from the object pose and the joint angles only (never the plan's η or the planner's report):

* **the active contacts touch**: their η located afresh from the poses
  (:meth:`Grasp.state <dexkin.grasp.Grasp.state>` without η), the closure residual (5) of each
  active contact (a located contact that does not touch is reported as its separation);
* **the holding margin**: :func:`~dexkin.stability.force_closure` of the active contacts alone
  (the sub-grasp of the same fingers with only those contacts), the smallest over the phase;
* **joint limits** of every chain finger;
* **clearance** of the finger of a lift, move or place phase: its smallest signed distance to
  the object and to the other fingers (:mod:`dexkin.planning.collision`), the smallest over
  the phase.  The first sample of a lift and the last of a place touch the object by design
  and are left out.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dexkin._numerics import CLOSURE_TOL
from dexkin._validation import as_int
from dexkin.exceptions import ClosureError, PlanningError
from dexkin.grasp.grasp import Grasp
from dexkin.planning.phases import PhasedPlan
from dexkin.stability.closure import ConeKind, force_closure
from dexkin.stability.friction import FrictionSpec, friction_models

__all__ = ["PhaseCheck", "PhasedVerification", "verify_phased_plan"]

F = NDArray[np.float64]


@dataclass(frozen=True)
class PhaseCheck:
    """What :func:`verify_phased_plan` measured over one phase.

    Attributes:
        kind: the phase's kind.
        finger: its finger (None for roll and slide).
        samples: the samples checked.
        min_margin: the smallest force-closure margin of the active contacts.
        max_closure_residual: the largest closure residual (5) of an active contact, located
            afresh (its separation when it does not touch).
        within_limits: every joint of every chain finger within its limits at every sample.
        min_clearance: the smallest signed distance of the phase's finger (lift, move, place)
            to the object or another finger (inf for roll and slide).
    """

    kind: str
    finger: str | None
    samples: int
    min_margin: float
    max_closure_residual: float
    within_limits: bool
    min_clearance: float


@dataclass(frozen=True)
class PhasedVerification:
    """The checks of every phase, and the verdict.

    Attributes:
        phases: one :class:`PhaseCheck` per phase.
        closure_tol: the tolerance the residuals were held to.
        success: every margin > 0, every residual ≤ closure_tol, every joint within limits,
            every lifted finger's clearance > 0.
        reason: the first failed check, or ``""``.
    """

    phases: tuple[PhaseCheck, ...]
    closure_tol: float
    success: bool
    reason: str


def _configs(grasp: Grasp, theta: F) -> list[F]:
    """Per finger configuration from the plan's joint angles (chain fingers only)."""
    out, j = [], 0
    for fin in grasp.fingers:
        if fin.config_is_pose:
            raise PlanningError(f"verify_phased_plan checks chain fingers; {fin.name!r} is a "
                                "free fingertip")
        out.append(theta[j:j + fin.dof])
        j += fin.dof
    if j != theta.shape[-1]:
        raise PlanningError(f"the plan has {theta.shape[-1]} joint angles; the grasp {j}")
    return out


def _sample(grasp: Grasp, models: tuple[Any, ...], pose: F, theta: F, active: NDArray[np.bool_],
            n_edges: int, cone: ConeKind, tol: float) -> tuple[float, float]:
    """(margin, largest closure residual) of the active contacts at one sample."""
    keep = [k for k in range(grasp.m) if active[k]]
    if not keep:
        return -np.inf, 0.0
    sub = Grasp(grasp.fingers, [grasp.contacts[k] for k in keep], grasp.object_surface,
                grasp.object_surface_pose)
    try:
        state = sub.state(pose, _configs(grasp, theta), check_closure=False, closure_tol=tol)
    except ClosureError as exc:
        sep = np.inf if exc.residual is None else float(np.max(np.asarray(exc.residual)))
        return -np.inf, sep
    res = float(np.max(sub.closure_residual(state)))
    fc = force_closure(sub.kinematics(state), [models[k] for k in keep], n_edges=n_edges,
                       cone=cone)
    return float(fc.margin), res


def verify_phased_plan(grasp: Grasp, plan: PhasedPlan, *, every: int = 1,
                       friction: FrictionSpec = None, n_edges: int = 8,
                       cone: ConeKind = "linearized",
                       closure_tol: float = CLOSURE_TOL) -> PhasedVerification:
    """Check a phased plan from its samples alone (module docstring).

    Args:
        grasp: the grasp the plan was made for (its fingers and contacts in the plan's order).
        plan: the plan.
        every: check every ``every``-th sample of each phase (and always its last).
        friction: friction per contact (default each contact's own).
        n_edges: edges of the linearized cones.
        cone: ``"linearized"`` or ``"exact"``.
        closure_tol: the largest closure residual accepted, and the contact location's.

    Raises:
        PlanningError: a plan whose fingers or contacts are not the grasp's.
    """
    every = as_int(every, "every", minimum=1)
    if plan.finger_names != tuple(f.name for f in grasp.fingers) or plan.contact_finger != tuple(
            c.finger for c in grasp.contacts):
        raise PlanningError("the plan's fingers and contacts are not the grasp's")
    from dexkin.planning import collision

    caps = collision.finger_capsules(grasp)
    models = friction_models(grasp.contacts, friction)
    checks, reason = [], ""
    for phase, s in zip(plan.phases, plan.samples, strict=True):
        idx = sorted(set(range(0, len(s), every)) | {len(s) - 1})
        margin, residual, limits, clear = np.inf, 0.0, True, np.inf
        for i in idx:
            m, r = _sample(grasp, models, s.object_pose[i], s.theta[i], s.active[i], n_edges,
                           cone, closure_tol)
            margin, residual = min(margin, m), max(residual, r)
            cfg = _configs(grasp, s.theta[i])
            limits = limits and all(bool(f.within_limits(c)) for f, c in
                                    zip(grasp.fingers, cfg, strict=True))
            touching = (phase.kind == "lift" and i == 0) or (phase.kind == "place"
                                                              and i == len(s) - 1)
            lifted = ([] if phase.finger is None else
                      [j for j, f in enumerate(grasp.fingers) if f.name == phase.finger])
            if lifted and not touching:
                cl = collision.clearance(grasp, s.object_pose[i], tuple(cfg), fingers=caps)
                for j in lifted:
                    ff = np.delete(cl.fingers[j], j)
                    clear = min(clear, float(cl.object[j]), float(ff.min()) if ff.size
                                else np.inf)
        check = PhaseCheck(phase.kind, phase.finger, len(idx), float(margin), float(residual),
                           limits, float(clear))
        checks.append(check)
        if not reason:
            where = f"phase {len(checks) - 1} ({phase.kind})"
            if not check.min_margin > 0:
                reason = f"{where}: force-closure margin {check.min_margin:.3g} <= 0"
            elif not check.max_closure_residual <= closure_tol:
                reason = (f"{where}: closure residual {check.max_closure_residual:.3g} > "
                          f"{closure_tol:g}")
            elif not limits:
                reason = f"{where}: a joint leaves its limits"
            elif not check.min_clearance > 0:
                reason = f"{where}: a lifted finger's clearance {check.min_clearance:.3g} <= 0"
    return PhasedVerification(tuple(checks), float(closure_tol), not reason, reason)
