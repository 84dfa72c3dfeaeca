"""Is a goal reachable?  A local test with the Lie-bracket rank of :func:`controllability`.

By Chow's theorem the directions a drift-free system (eq. 25) can move in are spanned by its
input fields and their brackets.  When that span has full dimension (the system is
controllable at the start) every nearby goal is reachable and :func:`reachability` says so.
Otherwise the goal's displacement from the start — the object's body displacement
``log(g_po⁻¹ g_goal)`` and the changes of the contact coordinates the goal fixes (α_o, α_f;
free components are left free) — is tested against the reachable span: when no reachable
direction matches the fixed components (relative residual above ``rtol``), the goal is reported
unreachable, with the ranks and the components that cannot be matched.  This is a first-order
(local) test: it detects goals that ask for a direction the system cannot move in at all
(e.g. a ball rolling on an equal fixed ball, whose brackets close up, Li & Canny 1990); it is
not a proof that a goal inside the span can be reached from far away.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from dexkin.analysis.controllability import ControllabilityReport, controllability
from dexkin.grasp.grasp import Grasp, GraspState
from dexkin.lie import se3
from dexkin.planning.goal import Goal

__all__ = ["Reachability", "goal_displacement", "reachability"]

F = NDArray[np.float64]

_OBJ = ("v_x", "v_y", "v_z", "w_x", "w_y", "w_z")


def _wrap(surface: object, d: F) -> F:
    dom = surface.domain  # type: ignore[attr-defined]
    d = d.copy()
    for i, (per, b) in enumerate(((dom.u_periodic, dom.u_bounds), (dom.v_periodic, dom.v_bounds))):
        if per:
            P = b[1] - b[0]
            d[i] = (d[i] + P / 2) % P - P / 2
    return d


def goal_displacement(grasp: Grasp, state: GraspState, goal: Goal) -> tuple[F, F, list[str]]:
    """(δ ``(6 + 5m,)``, mask of the components the goal fixes, their names)."""
    m = grasp.m
    delta = np.zeros(6 + 5 * m)
    mask = np.zeros(6 + 5 * m, dtype=bool)
    names = [f"object {n}" for n in _OBJ]
    for k in range(m):
        names += [f"contact {k} {n}" for n in ("u_o", "v_o", "u_f", "v_f", "psi")]
    if goal.object_pose is not None:
        delta[:6] = se3.log(se3.inverse(state.object_pose) @ goal.object_pose)
        mask[:6] = True
    for k in range(m):
        pair = grasp.pair(k)
        a_o, a_f = goal.alpha_o(k), goal.alpha_f(k)
        if a_o is not None:
            delta[6 + 5 * k:8 + 5 * k] = _wrap(pair.object_surface, a_o - state.eta[k, :2])
            mask[6 + 5 * k:8 + 5 * k] = True
        if a_f is not None:
            delta[8 + 5 * k:10 + 5 * k] = _wrap(pair.finger_surface, a_f - state.eta[k, 2:4])
            mask[8 + 5 * k:10 + 5 * k] = True
    return delta, mask, names


class Reachability(NamedTuple):
    """Result of :func:`reachability`.

    Attributes:
        reachable: False when the goal asks for a direction outside the reachable span.
        reason: one line (ranks, residual, the worst components); "" when reachable.
        residual: part of the fixed goal components no reachable direction matches, relative.
        report: the :class:`ControllabilityReport` at the start.
    """

    reachable: bool
    reason: str
    residual: float
    report: ControllabilityReport


def reachability(grasp: Grasp, state: GraspState, goal: Goal, *, depth: int = 3,
                 rtol: float = 1e-3) -> Reachability:
    """Local reachability of ``goal`` from ``state`` (module doc)."""
    rep = controllability(grasp, state, depth=depth)
    if rep.controllable:
        return Reachability(True, "", 0.0, rep)
    delta, mask, names = goal_displacement(grasp, state, goal)
    target = delta[mask]
    size = float(np.linalg.norm(target))
    if size == 0.0:
        return Reachability(True, "", 0.0, rep)
    A = rep.reachable[mask]
    c = np.linalg.lstsq(A, target, rcond=None)[0] if A.size else np.zeros(0)
    miss = target - (A @ c if A.size else 0.0)
    rel = float(np.linalg.norm(miss)) / size
    if rel <= rtol:
        return Reachability(True, "", rel, rep)
    fixed = [n for n, k in zip(names, mask, strict=True) if k]
    worst = [fixed[i] for i in np.argsort(-np.abs(miss))[:3] if abs(miss[i]) > rtol * size]
    reason = (f"goal unreachable: the system is not controllable here (Lie-bracket rank "
              f"{rep.rank} of {rep.dimension} closure-compatible directions, brackets to depth "
              f"{depth}, ranks by depth {list(rep.rank_by_depth)}), and {rel:.0%} of the goal "
              f"displacement lies outside the reachable span (worst: {', '.join(worst)})")
    return Reachability(False, reason, rel, rep)
