"""Instantaneous solves and simulations of a built scenario, as text reports and JSON.

The motion inputs are the paper's (sect. 3 and 4):

* ``object_twist``: V_po = V^b_po, the object's body twist (v, ω) in the object frame (6);
* ``contact_rates``: η̇_gc of all contacts concatenated in contact order (CDOF numbers; each
  contact model's ``parameter_names`` give the order, e.g. ``pure_rolling``: α̇_o = (u̇_o, v̇_o));
* ``joint_velocities``: θ̇, all n finger inputs in finger order (a free fingertip's six entries
  are its body twist, v then ω).

Which are given fixes the task (:data:`SOLVE_MODES`, the same names as
:data:`dexkin.trajectory.MODES`):

| given | mode | solved by |
|---|---|---|
| object twist | ``object`` | minimum-norm θ̇ of eq. (12); contact rates from eq. (10) |
| object twist, contact rates | ``dextrous`` | θ̇ = J_f⁺ J_oc Ṽ_oc (19); feasible iff (16) |
| contact rates | ``grasp_adjustment`` | minimum-norm θ̇ with some object twist solving (10) |
| joint velocities | ``forward`` | Ṽ_oc = J_oc⁺ J_f θ̇ (23); feasible iff (21) |

:func:`motion_input` checks the inputs against the grasp (counts, combinations, point contacts)
and raises :class:`MotionInputError`, whose messages name the input, the count received and
the count expected; :func:`solve_motion` solves and gives a :class:`MotionSolution` with a text
report (:meth:`MotionSolution.as_text`) and a JSON-ready dictionary
(:meth:`MotionSolution.as_dict`).  :func:`simulate_scenario` integrates the scenario with the
inputs held constant (:func:`dexkin.trajectory.simulate`) and stores the scenario's YAML in the
trajectory's metadata; :class:`SimulationSummary` reports the run.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin.analysis import MotionReport, motion_report, solve_forward, solve_inverse, svd_rank
from dexkin.exceptions import MotionInputError
from dexkin.fingers import FreeFinger
from dexkin.grasp import Grasp, GraspKinematics
from dexkin.io.report import _dumps, _list, _num, _table
from dexkin.io.scenario import BuiltScenario
from dexkin.trajectory import ARRAY_KEYS, SimulationOptions, Trajectory, simulate

__all__ = [
    "SOLVE_MODES",
    "MotionInput",
    "MotionInputError",
    "MotionSolution",
    "SimulationSummary",
    "motion_input",
    "simulate_scenario",
    "solve_motion",
]

F = NDArray[np.float64]

#: The tasks, named as the simulation modes of :mod:`dexkin.trajectory`.
SOLVE_MODES: tuple[str, ...] = ("object", "dextrous", "grasp_adjustment", "forward")

#: The names of the inputs in messages (the Python argument names); the CLI passes its options.
DEFAULT_LABELS: Mapping[str, str] = {
    "object_twist": "object_twist", "contact_rates": "contact_rates",
    "joint_velocities": "joint_velocities", "weights": "weights"}

_TWIST = "vx, vy, vz, wx, wy, wz"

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


class MotionInput(NamedTuple):
    """Checked motion inputs (from :func:`motion_input`).

    Attributes:
        mode: one of :data:`SOLVE_MODES`.
        object_twist: ``(6,)`` or None.
        contact_rates: ``(CDOF,)`` or None.
        joint_velocities: ``(n,)`` or None.
        value: the input of :func:`dexkin.trajectory.simulate` in that mode: V_po (object),
            (V_po, η̇_gc) (dextrous), η̇_gc (grasp adjustment) or θ̇ (forward).
    """

    mode: str
    object_twist: F | None
    contact_rates: F | None
    joint_velocities: F | None
    value: F

    def as_dict(self) -> dict[str, Any]:
        """The given inputs as lists (None for those not given)."""
        return {"object_twist": _opt_list(self.object_twist),
                "contact_rates": _opt_list(self.contact_rates),
                "joint_velocities": _opt_list(self.joint_velocities)}


def _vec(v: Any) -> str:
    """A vector with 6 decimals; values that round to zero are printed as 0 (never -0)."""
    return "(" + ", ".join(f"{round(float(x), 6) + 0.0:9.6f}" for x in v) + ")"


def _opt_list(a: F | None) -> Any:
    return None if a is None else _list(a)


def _plural(k: int) -> str:
    return f"{k} number" if k == 1 else f"{k} numbers"


def contact_rate_layout(grasp: Grasp) -> str:
    """The order of η̇_gc: each contact's model and parameter names (for messages and help)."""
    parts = []
    for k, c in enumerate(grasp.contacts):
        names = ", ".join(c.model.parameter_names) or "none"
        parts.append(f"contact {k} ({c.label}) {c.model.name}: {names}")
    return "; ".join(parts)


def joint_velocity_layout(grasp: Grasp) -> str:
    """The order of θ̇: each finger's inputs (for messages and help)."""
    parts = []
    for f in grasp.fingers:
        if isinstance(f, FreeFinger):
            parts.append(f"{f.name!r} free: 6 (body twist {_TWIST})")
        else:
            parts.append(f"{f.name!r}: {f.dof} joint{'s' if f.dof != 1 else ''}")
    return "; ".join(parts)


def _point_contacts(grasp: Grasp) -> list[int]:
    return [k for k, c in enumerate(grasp.contacts) if not c.has_surface]


def _vector(x: ArrayLike, label: str, expected: int, what: str) -> F:
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise MotionInputError(f"{label}: expected {_plural(expected)} ({what}); got "
                               f"{x!r} ({exc})", label) from None
    if a.ndim != 1:
        raise MotionInputError(f"{label}: expected a flat list of {_plural(expected)} ({what}); "
                               f"got an array of shape {a.shape}", label)
    if a.shape[0] != expected:
        raise MotionInputError(f"{label}: got {_plural(a.shape[0])}, expected {expected} "
                               f"({what})", label, int(a.shape[0]), expected)
    bad = [i for i, v in enumerate(a) if not math.isfinite(float(v))]
    if bad:
        raise MotionInputError(f"{label}: every number must be finite; got {float(a[bad[0]])} at "
                               f"position {bad[0] + 1} of {expected}", label)
    return a


def motion_input(grasp: Grasp, *, object_twist: ArrayLike | None = None,
                 contact_rates: ArrayLike | None = None,
                 joint_velocities: ArrayLike | None = None,
                 labels: Mapping[str, str] | None = None) -> MotionInput:
    """Check motion inputs against a grasp and decide the mode (see the module docstring).

    Args:
        grasp: the grasp.
        object_twist: ``(6,)`` V^b_po, (v, ω) in the object frame.
        contact_rates: ``(CDOF,)`` η̇_gc of all contacts in contact order.
        joint_velocities: ``(n,)`` θ̇ in finger order.
        labels: names of the inputs in messages (default: the argument names).

    Raises:
        MotionInputError: nothing given; joint velocities together with an object twist or
            contact rates; a wrong count (the message names the input, the count received and
            the count expected, and the layout); a non-finite number; contact rates, or joint
            velocities (eq. 23 needs J_oc), for a grasp with point contacts.
    """
    lab = {**DEFAULT_LABELS, **(labels or {})}
    L_V, L_r, L_q = lab["object_twist"], lab["contact_rates"], lab["joint_velocities"]
    if object_twist is None and contact_rates is None and joint_velocities is None:
        raise MotionInputError(f"{L_V}: give an object twist ({L_V}, optionally with {L_r}), "
                               f"contact rates ({L_r}) or joint velocities ({L_q})", L_V)
    if joint_velocities is not None and (object_twist is not None or contact_rates is not None):
        other = L_V if object_twist is not None else L_r
        raise MotionInputError(
            f"{L_q}: give either {L_q} (forward kinematics) or {L_V} / {L_r} (inverse "
            f"kinematics), not both; got {L_q} and {other}", L_q)
    point = _point_contacts(grasp)
    where = ", ".join(f"{k} ({grasp.contacts[k].label})" for k in point)
    V = r = q = None
    if object_twist is not None:
        V = _vector(object_twist, L_V, 6, f"{_TWIST}: the object's body twist V_po in the "
                                          "object frame")
    if contact_rates is not None:
        if point:
            got = np.size(contact_rates)
            raise MotionInputError(
                f"{L_r}: got {_plural(got)}, expected 0: contact rates are undefined for point "
                f"contacts (contacts {where} have no surfaces, so eta and J_oc are undefined); "
                f"give {L_V} alone (eq. 12 needs only G and J_h)", L_r, got, 0)
        r = _vector(contact_rates, L_r, grasp.cdof,
                    f"CDOF = {grasp.cdof}: {contact_rate_layout(grasp)}")
    if joint_velocities is not None:
        if point:
            raise MotionInputError(
                f"{L_q}: forward kinematics (eq. 23) needs J_oc, which is undefined because "
                f"contacts {where} are point contacts without surfaces; give {L_V} instead "
                "(eq. 12 needs only G and J_h)", L_q)
        q = _vector(joint_velocities, L_q, grasp.n,
                    f"n = {grasp.n} finger inputs: {joint_velocity_layout(grasp)}")
    if q is not None:
        return MotionInput("forward", None, None, q, q)
    if V is not None and r is not None:
        return MotionInput("dextrous", V, r, None, np.concatenate([V, r]))
    if V is not None:
        return MotionInput("object", V, None, None, V)
    assert r is not None
    return MotionInput("grasp_adjustment", None, r, None, r)


# ---------------------------------------------------------------------------- solve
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
        built: from :func:`~dexkin.io.build_scenario`.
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


# ---------------------------------------------------------------------------- simulate
def simulate_scenario(built: BuiltScenario, inputs: MotionInput, duration: float, *,
                      steps: int = 100, scenario_yaml: str | None = None,
                      scenario_path: str | Path | None = None,
                      progress: Callable[[float], None] | None = None) -> Trajectory:
    """Integrate a scenario from its state with the inputs held constant.

    Args:
        built: the built scenario.
        inputs: from :func:`motion_input`; its mode is the simulation mode.
        duration: final time (> 0).
        steps: number of fixed RKMK4 steps.
        scenario_yaml: the scenario's YAML text, stored as ``metadata["scenario_yaml"]`` so that
            the surfaces can be rebuilt from the trajectory file alone.
        scenario_path: stored (absolute) as ``metadata["scenario_path"]``.
        progress: called with the fraction done after each step.

    Returns:
        The trajectory; its metadata also holds ``mode``, ``duration``, ``steps``,
        ``closure_tol`` (from :func:`~dexkin.trajectory.simulate`) and ``inputs`` (the given
        inputs as lists).
    """
    traj = simulate(built.grasp, built.state, inputs.mode, inputs.value, duration,
                    options=SimulationOptions(steps=steps), progress=progress)
    meta = dict(traj.metadata)
    meta["inputs"] = inputs.as_dict()
    meta["scenario_yaml"] = scenario_yaml
    meta["scenario_path"] = None if scenario_path is None else str(Path(scenario_path).resolve())
    if built.scenario.name:
        meta["scenario_name"] = built.scenario.name
    return replace(traj, metadata=meta)


@dataclass(frozen=True)
class SimulationSummary:
    """What a simulation did: samples, final time, events, closure residuals, the file.

    Attributes:
        trajectory: the trajectory.
        out: where it was written (None: not written).
        fmt: the file format (npz, json, csv) or None.
    """

    trajectory: Trajectory
    out: Path | None = None
    fmt: str | None = None

    def as_dict(self) -> dict[str, Any]:
        """Plain-Python (JSON-ready) form.

        Keys: ``mode``, ``samples``, ``t_final``, ``duration``, ``steps``, ``stopped_early``,
        ``events`` ([{time, kind, detail, stopped}]), ``closure_residual_max``
        ({before_correction, after_correction}: the largest over the samples), ``out``,
        ``format``, ``arrays`` (the arrays in an npz or json file; None for csv).
        """
        tr = self.trajectory
        return {
            "mode": tr.metadata.get("mode"),
            "samples": len(tr),
            "t_final": _num(tr.t[-1]),
            "duration": tr.metadata.get("duration"),
            "steps": tr.metadata.get("steps"),
            "stopped_early": tr.stopped_early is not None,
            "events": [{"time": _num(e.time), "kind": e.kind, "detail": e.detail,
                        "stopped": e.stopped} for e in tr.events],
            "closure_residual_max": {
                "before_correction": _num(np.max(tr.residual_before_correction)),
                "after_correction": _num(np.max(tr.closure_residual))},
            "out": None if self.out is None else str(self.out),
            "format": self.fmt,
            "arrays": list(ARRAY_KEYS) if self.fmt in ("npz", "json") else None,
        }

    def as_json(self, indent: int | None = 2) -> str:
        """:meth:`as_dict` as strict JSON."""
        return _dumps(self.as_dict(), indent)

    def as_text(self, source: str | None = None) -> str:
        """A readable summary."""
        d = self.as_dict()
        lines = []
        if source:
            lines.append(f"scenario        {source}")
        lines.append(f"mode            {d['mode']}")
        lines.append(f"samples         {d['samples']} (steps {d['steps']}, duration "
                     f"{d['duration']:g})")
        lines.append(f"final time      {d['t_final']:.6g}"
                     + (" (stopped early)" if d["stopped_early"] else ""))
        cr = d["closure_residual_max"]
        lines.append(f"closure         max residual {cr['before_correction']:.3g} before "
                     f"correction, {cr['after_correction']:.3g} after")
        if d["out"] is not None:
            lines.append(f"written         {d['out']} ({d['format']})")
        lines.append("")
        if d["events"]:
            lines.append("events")
            rows = [["time", "kind", "stopped", "detail"]]
            for e in d["events"]:
                rows.append([f"{e['time']:.6g}", e["kind"], "yes" if e["stopped"] else "no",
                             e["detail"]])
            lines += _table(rows)
        else:
            lines.append("events          none")
        return "\n".join(lines) + "\n"
