"""The driver of ``dexkin plan``: goal files, and plan → verify → write → summarise.

``dexkin plan SCENARIO --goal GOAL.yaml --out plan.npz [--json] [--force]`` calls
:func:`plan_command` and prints its text (:mod:`dexkin.cli.plan`).  :func:`load_goal` reads and
validates a goal file (:func:`goal_from_dict` a mapping) into a :class:`GoalSpec`, whose
:meth:`~GoalSpec.build` gives the :class:`~dexkin.planning.Goal` the planners take;
:func:`plan_command` plans (:func:`dexkin.planning.plan`), verifies the plan by an independent
run (:func:`dexkin.planning.verify_plan`), writes the plan file (a trajectory file with the
verdict, the final errors and the scenario's text) and summarises (:func:`summarize`).

Goal files:

```yaml
object_pose:                 # optional: the goal g_po (as a scenario pose)
  position: [0.5, -0.2, 0.5]
  rotation: {rpy: [0.0, 0.3, 1.0]}
contacts:                    # optional: one entry per scenario contact, null = free
  - {alpha_o: [0.2, 1.0]}    # goal point on the object (chart of the scenario), and/or
  - {alpha_f: [0.0, 0.1]}    # on the finger
tolerance: {position: 1.0e-6, angle: 1.0e-6, contact: 1.0e-6}   # optional
planner: auto                # optional: auto, ball_on_plane, manipulable, shooting
```

Errors are one line, ``<goal file>: <key path>: <problem>``, as for scenarios.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, NamedTuple

from pydantic import Field, ValidationError, field_validator, model_validator

from dexkin._files import MAX_YAML_FILE_BYTES, read_text_file
from dexkin.app.scenario import build_scenario
from dexkin.exceptions import GoalFileError, OutputError
from dexkin.io.scenario_file import ScenarioError, _validation_message, load_scenario
from dexkin.io.scenario_values import PoseSpec, PositiveFloat, Vec2, _fail, _Spec
from dexkin.io.yaml_file import load_yaml
from dexkin.planning.goal import GOAL_TOL, Goal, Tolerance
from dexkin.planning.plan import Plan
from dexkin.planning.planner import PLANNERS, REACHABILITY_DEPTH, plan
from dexkin.planning.verify import ObjectPath, Verification, verify_plan

__all__ = ["MODES", "GoalFileError", "PlanOutcome", "ReorientOutcome", "goal_from_dict",
           "load_goal", "parse_modes", "plan_command", "reorient_command", "summarize"]

#: The motion modes of ``dexkin plan --modes`` (issue 20); ``sliding`` is named but not planned.
MODES: tuple[str, ...] = ("rolling", "sliding", "gaiting")


class ContactGoalSpec(_Spec):
    """Goal of one contact: ``alpha_o`` and/or ``alpha_f``."""

    alpha_o: Vec2 | None = None
    alpha_f: Vec2 | None = None

    @model_validator(mode="after")
    def _some(self) -> ContactGoalSpec:
        if self.alpha_o is None and self.alpha_f is None:
            raise _fail("give alpha_o and/or alpha_f (or null for a free contact)")
        return self


class ToleranceSpec(_Spec):
    """Goal tolerances (positions and contact points relative to the object's length)."""

    position: PositiveFloat = GOAL_TOL
    angle: PositiveFloat = GOAL_TOL
    contact: PositiveFloat = GOAL_TOL


class GoalSpec(_Spec):
    """A goal file."""

    object_pose: PoseSpec | None = None
    contacts: list[ContactGoalSpec | None] | None = None
    tolerance: ToleranceSpec = Field(default_factory=ToleranceSpec)
    planner: str = "auto"

    @field_validator("planner")
    @classmethod
    def _known(cls, v: str) -> str:
        if v not in PLANNERS:
            raise _fail(f"unknown planner {v!r}; expected one of {', '.join(PLANNERS)}")
        return v

    @model_validator(mode="after")
    def _something(self) -> GoalSpec:
        if self.object_pose is None and not any(c is not None for c in self.contacts or []):
            raise _fail("a goal needs object_pose or at least one contacts entry")
        return self

    def build(self) -> Goal:
        """The :class:`Goal`."""
        cs = self.contacts
        return Goal(  # the lists are converted (and checked) by Goal
            object_pose=None if self.object_pose is None else self.object_pose.as_matrix(),
            contacts=None if cs is None else [None if c is None else c.alpha_o  # type: ignore[arg-type]
                                               for c in cs],
            contacts_f=None if cs is None else [None if c is None else c.alpha_f  # type: ignore[arg-type]
                                                 for c in cs],
            tolerance=Tolerance(self.tolerance.position, self.tolerance.angle,
                                self.tolerance.contact))


def goal_from_dict(data: Any, *, source: str = "<goal>") -> GoalSpec:
    """Validate a goal mapping.

    Raises:
        GoalFileError: ``"<source>: <key path>: <problem>"``.
    """
    if not isinstance(data, dict):
        got = "an empty document" if data is None else f"a {type(data).__name__}"
        raise GoalFileError(f"{source}: a goal must be a mapping with keys object_pose, "
                            f"contacts, tolerance, planner; got {got}")
    try:
        return GoalSpec.model_validate(data)
    except ValidationError as exc:
        raise GoalFileError(f"{source}: {_validation_message(exc, data)}") from None


def load_goal(path: str | Path) -> GoalSpec:
    """Read and validate a goal file.

    Raises:
        GoalFileError: missing file, not a regular file or over 1 MiB, invalid YAML (line and
            column), aliases expanding beyond 100,000 values, or a schema violation.
    """
    p = Path(path)
    # Regular files of at most 1 MiB, and the scenario files' bounded YAML loader (no alias
    # bombs, bounded nesting and integers): docs/security.md.
    text = read_text_file(p, "goal file", GoalFileError, max_bytes=MAX_YAML_FILE_BYTES)
    return goal_from_dict(load_yaml(text, str(p), GoalFileError), source=str(p))


class PlanOutcome(NamedTuple):
    """Result of :func:`plan_command`.

    Attributes:
        text: the summary to print (text or JSON).
        success: the independent verification succeeded (the CLI may exit non-zero if not).
        path: the plan file written.
        verification: the :class:`Verification`.
    """

    text: str
    success: bool
    path: Path
    verification: Verification


def plan_command(scenario: str | Path, goal: str | Path, out: str | Path, *,
                 as_json: bool = False, force: bool = False, refine: int = 2,
                 reachability_depth: int = REACHABILITY_DEPTH,
                 progress: Callable[[str], None] | None = None,
                 search: Mapping[str, Any] | None = None) -> PlanOutcome:
    """Parse the goal, plan, verify (independent run), write the plan file, summarise.

    ``progress`` gets one line per step (reachability depths, planner restarts, the
    verification); ``reachability_depth`` is the deepest Lie bracket of the reachability test;
    ``search`` holds the shooting planner's ``restarts``, ``seed``, ``time_limit``
    (:func:`dexkin.planning.plan`).

    Raises:
        GoalFileError: a bad goal file, or one whose contacts do not match the scenario.
        ScenarioError: a bad scenario.
        OutputError: ``out`` exists without ``force``, or its folder does not (checked before
            planning).
        PlanningError: the goal is unreachable (:class:`UnreachableGoalError`) or no plan was
            found.
    """
    path = Path(out)
    if path.exists() and not force:
        raise OutputError(f"--out: {path} exists; refusing to overwrite it (pass --force)")
    if not path.parent.is_dir():
        raise OutputError(f"--out: the directory {path.parent} does not exist")
    spec = load_goal(goal)
    built = build_scenario(load_scenario(scenario))
    m = built.grasp.m
    if spec.contacts is not None and len(spec.contacts) != m:
        raise GoalFileError(f"{goal}: contacts: needs one entry per scenario contact ({m}; null "
                            f"= free); got {len(spec.contacts)}")
    g = spec.build()
    p = plan(built.grasp, built.state, g, planner=spec.planner,
             reachability_depth=reachability_depth, progress=progress, search=search)
    if progress is not None:
        progress(f"verifying: independent run with {refine}x the steps")
    v = verify_plan(built.grasp, built.state, p, refine=refine)
    # The plan file is a trajectory file plus the verdict and final errors, and the scenario
    # (so that `dexkin render plan.npz` can draw the surfaces).
    if p.trajectory is not None:
        meta = dict(p.trajectory.metadata) | {
            "success": bool(v.success), "final_errors": json.dumps(v.summary()),
            "scenario_yaml": read_text_file(scenario, "scenario file", ScenarioError,
                                            max_bytes=MAX_YAML_FILE_BYTES),
            "scenario_path": str(Path(scenario).resolve())}
        p = dataclasses.replace(p, trajectory=dataclasses.replace(p.trajectory, metadata=meta))
    written = p.save(path, overwrite=force)
    return PlanOutcome(summarize(p, v, written, as_json=as_json, refine=refine), v.success,
                       written, v)


def _path_text(op: ObjectPath) -> str:
    """``rotation 1.84 rad for a net 0.26 rad (7.1x), translation …`` (ratios where net > 0)."""
    rr, tr = op.ratios()
    rot = f"rotation {op.rotation:.3g} rad for a net {op.rotation_net:.3g} rad"
    tra = f"translation {op.translation:.3g} for a net {op.translation_net:.3g}"
    return (rot + (f" ({rr:.3g}x)" if rr is not None else "") + ", "
            + tra + (f" ({tr:.3g}x)" if tr is not None else ""))


def summarize(p: Plan, v: Verification, written: Path, *, as_json: bool = False,
              refine: int = 2) -> str:
    """The text (or JSON) summary of a plan and its verification."""
    if as_json:
        text = json.dumps({"plan": str(written), "planner": p.planner, "mode": p.mode,
                           "segments": len(p.segments), "duration": p.duration,
                           "info": p.info, "verification": v.summary()}, indent=2)
    else:
        lines = [f"plan: {written} ({p.planner}, mode {p.mode}, {len(p.segments)} segments, "
                 f"duration {p.duration:g})",
                 f"verification ({refine}x steps, independent run): "
                 f"{'success' if v.success else 'FAILED: ' + v.reason}"]
        if v.position_error is not None:
            lines.append(f"  object position error {v.position_error:.3g}, orientation error "
                         f"{v.angle_error:.3g} rad")
        for k, (eo, ef) in enumerate(zip(v.contact_errors, v.finger_contact_errors,
                                         strict=True)):
            if eo is not None or ef is not None:
                parts = [f"alpha_o error {eo:.3g}" if eo is not None else "",
                         f"alpha_f error {ef:.3g}" if ef is not None else ""]
                lines.append(f"  contact {k}: " + ", ".join(x for x in parts if x))
        lines.append(f"  closure residual max {v.closure_residual:.3g}, max relative slip "
                     f"{v.max_slip:.3g}" + (f", min force-closure margin {v.min_margin:.3g}"
                                            if v.min_margin is not None else ""))
        if v.object_path is not None:
            lines.append("  object path: " + _path_text(v.object_path))
        text = "\n".join(lines)
    return text


# ------------------------------------------------------------------ --modes (issue 20)
def parse_modes(text: str) -> tuple[str, ...]:
    """The modes of ``--modes a,b`` in :data:`MODES` order.

    Raises:
        PlanningError: an unknown or empty mode, sliding (not planned yet), gaiting without
            rolling.
    """
    from dexkin.exceptions import PlanningError

    names = [t.strip() for t in text.split(",")]
    bad = [n for n in names if n not in MODES]
    if bad or not names:
        raise PlanningError(f"--modes: unknown mode(s) {bad}; expected a comma-separated list "
                            f"of {', '.join(MODES)}")
    if "sliding" in names:
        raise PlanningError("--modes: sliding is not planned yet; use rolling or "
                            "rolling,gaiting")
    if "gaiting" in names and "rolling" not in names:
        raise PlanningError("--modes: gaiting alternates with rolling; use rolling,gaiting")
    return tuple(m for m in MODES if m in names)


class ReorientOutcome(NamedTuple):
    """Result of :func:`reorient_command`.

    Attributes:
        text: the summary to print (text or JSON).
        path: the phased plan file written.
        report: the :class:`~dexkin.planning.reorient.ReorientReport`.
    """

    text: str
    path: Path
    report: Any


def reorient_command(scenario: str | Path, goal: str | Path, out: str | Path, *,
                     as_json: bool = False, force: bool = False,
                     time_limit: float | None = None,
                     progress: Callable[[str], None] | None = None) -> ReorientOutcome:
    """``dexkin plan --modes rolling,gaiting``: roll and gait to the goal orientation.

    The goal file's ``object_pose.rotation`` is the goal orientation and its ``tolerance.angle``
    the tolerance; a ``position``, if given, must be the start position (reorientation keeps
    it); contact goals and planners other than ``auto`` are refused.  The plan is a
    :class:`~dexkin.planning.phases.PhasedPlan` file (``.npz``) with the report in its
    metadata (:func:`dexkin.planning.reorient.plan_reorientation`).

    Raises:
        GoalFileError: a goal this mode cannot plan.
        ReorientationError: the goal was not reached (the error reached, the phases done).
        OutputError: ``out`` exists without ``force``, is not ``.npz``, or its folder does not
            exist.
    """
    import numpy as np

    from dexkin.planning.reorient import ReorientOptions, plan_reorientation

    path = Path(out)
    if path.suffix != ".npz":
        raise OutputError(f"--out: a phased plan is an .npz file; got {path}")
    if path.exists() and not force:
        raise OutputError(f"--out: {path} exists; refusing to overwrite it (pass --force)")
    if not path.parent.is_dir():
        raise OutputError(f"--out: the directory {path.parent} does not exist")
    spec = load_goal(goal)
    if spec.object_pose is None or spec.object_pose.rotation is None:
        raise GoalFileError(f"{goal}: object_pose: rotation: --modes gaiting needs the goal "
                            "orientation")
    if spec.contacts is not None and any(c is not None for c in spec.contacts):
        raise GoalFileError(f"{goal}: contacts: --modes gaiting plans an orientation; contact "
                            "goals are not planned with gait steps")
    if spec.planner != "auto":
        raise GoalFileError(f"{goal}: planner: --modes gaiting plans its own rolls; got "
                            f"{spec.planner!r}")
    built = build_scenario(load_scenario(scenario))
    start = built.state.object_pose[:3, 3]
    if "position" in spec.object_pose.model_fields_set:
        L = built.grasp.object_surface.length_scale if built.grasp.object_surface else 1.0
        d = float(np.linalg.norm(np.asarray(spec.object_pose.position) - start))
        if d > spec.tolerance.position * L:
            raise GoalFileError(f"{goal}: object_pose: position: reorientation keeps the "
                                f"object's position {start.tolist()}; the goal is {d:.3g} away")
    opts = ReorientOptions(tolerance=spec.tolerance.angle)
    if time_limit is not None:
        opts = dataclasses.replace(opts, time_limit=time_limit)
    if progress is not None:
        progress("planner: reorientation (rolling, gaiting)")
    plan_, rep = plan_reorientation(built.grasp, built.state, spec.object_pose.as_matrix()[:3, :3],
                                    options=opts)
    from dexkin.planning.phases import PhasedPlan, roll_phase
    from dexkin.trajectory import simulate

    if plan_ is None:  # the start meets the goal: one roll phase standing still
        tr = simulate(built.grasp, built.state, "object", np.zeros(6), 1.0)
        ph, smp = roll_phase(tr)
        plan_ = PhasedPlan((ph,), (smp,), tuple(f.name for f in built.grasp.fingers),
                           tuple(c.finger for c in built.grasp.contacts))
    plan_ = PhasedPlan(plan_.phases, plan_.samples, plan_.finger_names, plan_.contact_finger,
                       dict(plan_.metadata) | {
                           "report": rep.as_dict(),
                           "scenario_yaml": read_text_file(scenario, "scenario file",
                                                           ScenarioError,
                                                           max_bytes=MAX_YAML_FILE_BYTES),
                           "scenario_path": str(Path(scenario).resolve())})
    written = plan_.save(path, overwrite=force)
    if as_json:
        text = json.dumps({"plan": str(written), "planner": "reorientation",
                           "phases": [p.kind if p.finger is None else f"{p.kind} {p.finger}"
                                      for p in plan_.phases], "report": rep.as_dict()},
                          indent=2, default=float)
    else:
        kinds = ", ".join(p.kind if p.finger is None else f"{p.kind} {p.finger}"
                          for p in plan_.phases)
        text = "\n".join([
            f"plan: {written} (reorientation, {len(plan_.phases)} phases, duration "
            f"{plan_.t_end - plan_.t_start:g})",
            f"  phases: {kinds}",
            f"  orientation error {rep.final_error:.3g} rad (start {rep.start_error:.3g}), "
            f"{len(rep.gaits)} gait step(s)",
            f"  closure residual max {rep.closure_residual:.3g}"
            + (f", min force-closure margin {rep.min_margin:.3g}"
               if rep.min_margin is not None else "")])
    return ReorientOutcome(text, written, rep)
