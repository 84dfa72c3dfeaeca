"""Instantaneous solves of a built scenario, as text reports and JSON.

The motion inputs (:mod:`dexkin.app.motion`) fix the task:

| given | mode | solved by |
|---|---|---|
| object twist | ``object`` | minimum-norm θ̇ of eq. (12); contact rates from eq. (10) |
| object twist, contact rates | ``dextrous`` | θ̇ = J_f⁺ J_oc Ṽ_oc (19); feasible iff (16) |
| contact rates | ``grasp_adjustment`` | minimum-norm θ̇ with some object twist solving (10) |
| joint velocities | ``forward`` | Ṽ_oc = J_oc⁺ J_f θ̇ (23); feasible iff (21) |

:func:`solve_motion` checks the inputs (:func:`~dexkin.app.motion.motion_input`), solves and
gives a :class:`MotionSolution` with a text report (:meth:`MotionSolution.as_text`) and a
JSON-ready dictionary (:meth:`MotionSolution.as_dict`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin.analysis import MotionReport, motion_report, solve_forward, solve_inverse, svd_rank
from dexkin.app._format import _dumps, _list, _num, _opt_list, _table, _vec
from dexkin.app.motion import (
    DEFAULT_LABELS,
    MotionInput,
    _point_contacts,
    _vector,
    joint_velocity_layout,
    motion_input,
)
from dexkin.app.scenario import BuiltScenario
from dexkin.exceptions import MotionInputError
from dexkin.grasp import GraspKinematics

__all__ = ["MotionSolution", "solve_motion"]

F = NDArray[np.float64]

_MODE_TEXT = {
    "object": ("object manipulation (sect. 3), object twist given",
               "minimum-norm theta_dot of eq. (12) G^T V_po = J_h theta_dot; contact rates "
               "from eq. (10)"),
    "dextrous": ("dextrous manipulation (sect. 4), object twist and contact rates given",
                 "theta_dot = J_f^+ J_oc V~_oc (eq. 19), feasible iff eq. (16)"),
    "grasp_adjustment": ("grasp adjustment (sect. 3), contact rates given",
                         "minimum-norm theta_dot for which some object twist satisfies "
                         "eq. (10)"),
    "forward": ("forward kinematics (sect. 4), joint velocities given",
                "V~_oc = J_oc^+ J_f theta_dot (eq. 23), feasible iff eq. (21)"),
}


@dataclass(frozen=True, eq=False)
class MotionSolution:
    """An instantaneous solve of a scenario at its state (build with :func:`solve_motion`).

    Attributes:
        built: the built scenario.
        kinematics: the grasp's matrices at the state.
        inputs: the checked inputs (and the mode).
        theta_dot: ``(n,)`` joint velocities: the given ones (forward) or the (weighted)
            minimum-norm solution.
        V_tilde: ``(6 + CDOF,)`` Ṽ_oc = (V_po, η̇_gc…): given, completed, or the minimum-norm
            solution of eq. (23); None for object manipulation of a grasp with point contacts.
        feasible: the eq. (16) / (12) / (10) / (21) test of the mode.
        residual: the residual that decided it.
        threshold: the residual counts as zero up to this (``FEASIBILITY_RTOL`` times the size
            of the data).
        unique: inverse: rank J_f = n (object: rank J_h = n); forward: J_oc has full column rank.
        internal_motions_dim: inverse: dim N(J_f) (object: dim N(J_h)), the joint motions that
            may be added without changing the task; forward: dim N(J_f).
        solution_set_dim: the dimension of the (affine) set of solutions: of θ̇ for the inverse
            modes (= internal_motions_dim), of Ṽ_oc, dim N(J_oc), for forward.
        violated_contacts: forward: the contacts whose mode would change (empty when feasible);
            None for the inverse modes.
        motion: the motion in every form (:func:`dexkin.analysis.motion_report`).
        weights: the weights of the joint-velocity norm, or None.
        rank_tol: the absolute rank tolerance used (None: the default of dexkin.analysis).
        notes: explanations (undefined values, …).
    """

    built: BuiltScenario
    kinematics: GraspKinematics
    inputs: MotionInput
    theta_dot: F
    V_tilde: F | None
    feasible: bool
    residual: float
    threshold: float
    unique: bool
    internal_motions_dim: int
    solution_set_dim: int
    violated_contacts: tuple[int, ...] | None
    motion: MotionReport
    weights: F | None
    rank_tol: float | None
    notes: tuple[str, ...]

    @property
    def mode(self) -> str:
        """One of :data:`SOLVE_MODES`."""
        return self.inputs.mode

    def _rates_defined(self) -> list[bool]:
        """Per contact: are η̇ and V_c defined (from eq. (10): not when J_oc is undefined)."""
        ok = all(c.has_surface for c in self.built.grasp.contacts)
        return [ok] * self.built.grasp.m

    def as_dict(self) -> dict[str, Any]:
        """Plain-Python (JSON-ready) form; docs/cli.md lists the keys.

        Keys: ``mode``, ``inputs``, ``feasible``, ``residual``, ``threshold``, ``unique``,
        ``internal_motions_dim``, ``solution_set_dim``, ``violated_contacts`` (forward, else
        None), ``theta_dot`` (all n, finger order), ``fingers`` ([{name, columns, theta_dot}]),
        ``object_twist_body``, ``object_twist_palm``, ``V_tilde``, ``contact_rates`` (per
        contact the 5 numbers (α̇_o, α̇_f, ψ̇); None for every contact of a grasp with point
        contacts), ``contact_velocity`` (per contact V_c = (v_x, v_y, v_z, ω_x, ω_y, ω_z); None
        likewise),
        ``contact_point_velocity`` (per contact, palm coordinates), ``contacts`` (names and
        models), ``weights``, ``rank_tol``, ``notes``.
        """
        g, mo = self.built.grasp, self.motion
        surf = self._rates_defined()
        return {
            "mode": self.mode,
            "inputs": self.inputs.as_dict(),
            "feasible": self.feasible,
            "residual": _num(self.residual),
            "threshold": _num(self.threshold),
            "unique": self.unique,
            "internal_motions_dim": self.internal_motions_dim,
            "solution_set_dim": self.solution_set_dim,
            "violated_contacts": (None if self.violated_contacts is None
                                  else list(self.violated_contacts)),
            "theta_dot": _list(self.theta_dot),
            "fingers": [{"name": f.name, "columns": [g.columns(f.name).start,
                                                     g.columns(f.name).stop],
                         "theta_dot": _list(mo.finger_theta_dot[f.name])} for f in g.fingers],
            "object_twist_body": _list(mo.object_twist_body),
            "object_twist_palm": _list(mo.object_twist_palm),
            "V_tilde": _opt_list(self.V_tilde),
            "contact_rates": [_list(mo.contact_rates[k]) if s else None
                              for k, s in enumerate(surf)],
            "contact_velocity": [_list(mo.contact_velocity[k]) if s else None
                                 for k, s in enumerate(surf)],
            "contact_point_velocity": _list(mo.contact_point_velocity),
            "contacts": [{"index": k, "name": c.name, "finger": c.finger, "model": c.model.name,
                          "parameter_names": list(c.model.parameter_names),
                          "kind": "surface" if c.has_surface else "point"}
                         for k, c in enumerate(g.contacts)],
            "weights": _opt_list(self.weights),
            "rank_tol": self.rank_tol,
            "notes": list(self.notes),
        }

    def as_json(self, indent: int | None = 2) -> str:
        """:meth:`as_dict` as strict JSON (no NaN); lists of numbers on one line."""
        return _dumps(self.as_dict(), indent)

    def as_text(self, source: str | None = None) -> str:
        """A readable report (ASCII only).

        The mode, the tests, θ̇ per finger, the object twist, and per contact η̇, V_c and the
        velocity of the contact point.
        """
        g, scn, mo = self.built.grasp, self.built.scenario, self.motion
        yes = lambda b: "yes" if b else "no "  # noqa: E731
        lines: list[str] = []
        title = " - ".join(x for x in (source, scn.name) if x)
        if title:
            lines.append(f"scenario        {title}")
        what, how = _MODE_TEXT[self.mode]
        lines.append(f"mode            {self.mode}: {what}")
        lines.append(f"solved by       {how}")
        op = "<=" if self.feasible else ">"
        lines.append(f"feasible        {yes(self.feasible)}  residual {self.residual:.3g} {op} "
                     f"threshold {self.threshold:.3g}")
        if self.mode == "forward":
            viol = self.violated_contacts or ()
            text = ("none" if not viol else
                    ", ".join(f"{k} ({g.contacts[k].label})" for k in viol))
            lines.append(f"mode changes    {text}")
            what = ("V~_oc is unique (J_oc has full column rank)" if self.unique else
                    f"V~_oc is the minimum-norm solution; the solutions form a set of dimension "
                    f"{self.solution_set_dim} (N(J_oc))")
            lines.append(f"unique          {yes(self.unique)}  {what}")
        else:
            space = "N(J_h)" if self.mode == "object" else "N(J_f)"
            norm = "weighted minimum-norm" if self.weights is not None else "minimum-norm"
            what = (f"theta_dot is unique (rank = n = {g.n})" if self.unique else
                    f"theta_dot is the {norm} solution; add any internal motion")
            lines.append(f"unique          {yes(self.unique)}  {what}")
            lines.append(f"internal        {self.internal_motions_dim} internal motions "
                         f"(dim {space})")

        lines.append("")
        lines.append("joint velocities theta_dot (a free fingertip: its body twist (v, w) in the "
                     "fingertip frame)")
        rows = [["finger", "columns", "theta_dot"]]
        for f in g.fingers:
            cols = g.columns(f.name)
            rows.append([f.name, f"{cols.start}..{cols.stop - 1}" if f.dof else "-",
                         _vec(mo.finger_theta_dot[f.name]) if f.dof else "(no inputs)"])
        lines += _table(rows)

        lines.append("")
        lines.append("object twist V_po = (v_x, v_y, v_z, w_x, w_y, w_z)")
        lines += _table([["object frame (body)", _vec(mo.object_twist_body)],
                         ["palm frame (spatial)", _vec(mo.object_twist_palm)]])

        lines.append("")
        lines.append("contacts")
        defined = self._rates_defined()
        undefined = lambda c: "undefined (point contact)" if not c.has_surface \
            else "undefined (J_oc)"  # noqa: E731
        rows = [["#", "name", "model", "eta_dot = (du_o, dv_o, du_f, dv_f, dpsi)"]]
        for k, c in enumerate(g.contacts):
            rows.append([str(k), c.name or c.finger, c.model.name,
                         _vec(mo.contact_rates[k]) if defined[k] else undefined(c)])
        lines += _table(rows)
        rows = [["#", "V_c = (v_x, v_y, v_z, w_x, w_y, w_z)",
                 "contact point velocity (palm frame)"]]
        for k, c in enumerate(g.contacts):
            rows.append([str(k), _vec(mo.contact_velocity[k]) if defined[k] else undefined(c),
                         _vec(mo.contact_point_velocity[k])])
        lines += _table(rows)
        if self.notes:
            lines.append("")
            lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines) + "\n"


def solve_motion(built: BuiltScenario, *, object_twist: ArrayLike | None = None,
                 contact_rates: ArrayLike | None = None,
                 joint_velocities: ArrayLike | None = None, weights: ArrayLike | None = None,
                 rank_tol: float | None = None,
                 labels: Mapping[str, str] | None = None) -> MotionSolution:
    """Solve the instantaneous kinematics of a scenario at its state (modes: module docstring).

    Args:
        built: from :func:`~dexkin.app.build_scenario`.
        object_twist: ``(6,)`` V^b_po (v, ω), object frame.
        contact_rates: ``(CDOF,)`` η̇_gc in contact order.
        joint_velocities: ``(n,)`` θ̇ in finger order.
        weights: ``(n,)`` positive weights of the joint-velocity norm (inverse modes only).
        rank_tol: absolute rank tolerance (default: the scenario's ``tolerances.rank``, else
            the default of :mod:`dexkin.analysis`).
        labels: names of the inputs in messages.

    Raises:
        MotionInputError: see :func:`motion_input`; also weights of the wrong count, not
            positive, or given with joint velocities.
    """
    lab = {**DEFAULT_LABELS, **(labels or {})}
    g = built.grasp
    inp = motion_input(g, object_twist=object_twist, contact_rates=contact_rates,
                       joint_velocities=joint_velocities, labels=lab)
    L_w = lab["weights"]
    w = None
    if weights is not None:
        if inp.mode == "forward":
            raise MotionInputError(
                f"{L_w}: weights choose the minimum-norm joint velocities of the inverse "
                f"modes; they do not apply to {lab['joint_velocities']}", L_w)
        w = _vector(weights, L_w, g.n, f"n = {g.n}, one per finger input: "
                                       f"{joint_velocity_layout(g)}")
        if np.any(w <= 0):
            j = int(np.argmax(w <= 0))
            raise MotionInputError(f"{L_w}: every weight must be positive; got {w[j]:g} at "
                                   f"position {j + 1} of {g.n}", L_w)
    tol = rank_tol if rank_tol is not None else built.scenario.tolerances.rank
    kin = built.kinematics()
    notes: list[str] = []
    point = _point_contacts(g)
    violated: tuple[int, ...] | None = None
    if inp.mode == "forward":
        assert inp.joint_velocities is not None
        fw = solve_forward(kin, inp.joint_velocities, tol=tol)
        theta_dot, Vt = inp.joint_velocities, np.asarray(fw.V_tilde)
        feasible, residual, threshold = bool(fw.feasible), float(fw.residual), float(fw.threshold)
        unique = bool(fw.unique)
        null = fw.null_basis
        assert not isinstance(null, list)
        solution_dim = int(null.shape[-1])
        internal_dim = g.n - int(svd_rank(kin.J_f, tol).rank)
        violated = tuple(int(k) for k in np.flatnonzero(fw.violated))
        if not feasible:
            notes.append("the joint velocities cannot keep every contact in its mode (eq. 21): "
                         "V~_oc is the least-squares solution of eq. (10)")
    else:
        sol = solve_inverse(kin, inp.object_twist, inp.contact_rates, weights=w, tol=tol)
        theta_dot, Vt = np.asarray(sol.theta_dot), np.asarray(sol.V_tilde)
        feasible, residual, threshold = (bool(sol.feasible), float(sol.residual),
                                         float(sol.threshold))
        unique = bool(sol.unique)
        internal = sol.internal_motions
        assert not isinstance(internal, list)
        internal_dim = solution_dim = int(internal.shape[-1])
        if not feasible:
            notes.append("the task cannot be done with every contact kept in its mode: "
                         "theta_dot is the least-squares (minimum-norm) solution")
    motion = motion_report(kin, theta_dot, Vt)
    V_out: F | None = Vt
    if point:
        V_out = None
        notes.append(f"contacts {', '.join(str(k) for k in point)} are point contacts: J_oc "
                     "(eq. 10) is undefined, and so are V~_oc and the contact rates and V_c of "
                     "every contact; the joint velocities come from G and J_h (eq. 12)")
    return MotionSolution(built=built, kinematics=kin, inputs=inp, theta_dot=np.array(theta_dot),
                          V_tilde=V_out, feasible=feasible, residual=residual,
                          threshold=threshold, unique=unique, internal_motions_dim=internal_dim,
                          solution_set_dim=solution_dim, violated_contacts=violated,
                          motion=motion, weights=w, rank_tol=tol, notes=tuple(notes))
