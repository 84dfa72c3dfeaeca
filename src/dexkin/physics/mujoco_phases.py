"""Replay a phased plan (rolls and gait steps) in MuJoCo, contacts made and broken by physics.

:func:`replay_phased` runs **one** MuJoCo simulation over all the phases of a
:class:`~dexkin.planning.phases.PhasedPlan` in order, on the model of
:func:`~dexkin.physics.mujoco_model.build_mjcf` (its docstring describes the model, the soft
contacts and the squeeze), and reports per phase how far MuJoCo's object is from the plan at
the phase's end and which contacts MuJoCo sees (:class:`PhasedReplayReport`).

* **driving**: every finger's joints follow the plan's θ(t) over the whole timeline as position
  targets, as in :func:`~dexkin.physics.mujoco_replay.replay_mujoco`: before every step a
  joint's velocity is set to ``(q_desired(t + dt) − q(t)) / dt`` (the driven joints carry an
  armature ``driven_inertia`` × the object's mass, so contact forces do not push them off
  their path).  θ is interpolated by a cubic spline **per phase** (phases meet with equal θ
  but not equal velocities, e.g. a roll ending in motion and a lift starting at rest).  Nothing
  but the joint targets says a finger is lifted: a lifted finger leaves the object, and a
  placed one touches it again, only because MuJoCo's collision finds (or no longer finds)
  the fingertip against the object.  The object is free; it starts with the plan's velocity.
* **gravity**: off by default, as in ``replay_mujoco`` (a plan does not say how the palm is
  posed in the world); ``gravity=(gx, gy, gz)`` (palm-frame components, length units / s²)
  sets MuJoCo's gravity after the model is built.  Without gravity a holding set that is not
  force closure still loses the object: the squeezed contacts' forces (each fingertip starts
  ``squeeze`` × its radius inside the object) no longer balance and push it away, slowly (the
  thumb alone lets the ball of docs/gaiting.md go by 0.25 mm in 0.3 s, within 5 mm: the lost
  contacts are what shows it).  The squeeze preloads each contact with about 50 N in that
  scenario, so a 0.05 kg object's weight changes the replay of a good plan by a few percent of
  its (sub-micrometre) error.
* **contacts**: MuJoCo's contacts between the object and fingertip geom k (explicit pairs,
  margin 0, so a MuJoCo contact means touching) at every recorded step.  Per phase, an
  **active** contact of the plan (held, or a roll's) must touch at every recorded step
  (``lost`` counts the misses); the lifted finger's contact must break during its ``lift``
  (``broken_at``, the first recorded time it no longer touches) and not touch again, must not
  touch at any recorded step of a ``move`` (``stray`` counts the touches), must not touch at
  the start of its ``place`` and must touch at its end (``made_at``, the first recorded time
  it touches again).
* **tolerance**: the end error (object position and rotation after the last phase, against the
  plan's last pose) is compared with ``position_tol`` (default :data:`END_POSITION_TOL`,
  5 mm in metres) and ``rotation_tol`` (:data:`END_ROTATION_TOL`, 5°):
  :attr:`PhasedReplayReport.within_tolerance`; :attr:`PhasedReplayReport.contacts_as_planned`
  says whether every contact event above held, and :attr:`PhasedReplayReport.passed` both.

Only chain fingers are replayed (a phased plan records joint angles, not free fingertip
poses), and only contact models MuJoCo can roll with
(:data:`~dexkin.physics.mujoco_model.ROLLING_CONDIM`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin.exceptions import ArgumentError, DexkinError
from dexkin.grasp.grasp import Grasp
from dexkin.lie import so3
from dexkin.physics.mujoco_model import MujocoSettings, build_mjcf, import_mujoco
from dexkin.physics.mujoco_replay import (
    PoseTrack,
    pose_errors,
    replay_settings,
    set_free_joint,
    tip_contacts,
)
from dexkin.planning.phases import PhasedPlan

__all__ = ["END_POSITION_TOL", "END_ROTATION_TOL", "PhaseReplay", "PhasedReplayReport",
           "replay_phased"]

F = NDArray[np.float64]
B = NDArray[np.bool_]

#: Largest end error of the object's position accepted by default (issue 20: 5 mm, in metres).
END_POSITION_TOL: float = 5e-3
#: Largest end error of the object's rotation accepted by default (5°, in radians).
END_ROTATION_TOL: float = math.radians(5.0)


@dataclass(frozen=True, eq=False)
class PhaseReplay:
    """What MuJoCo did in one phase (m contacts).

    Attributes:
        kind: the phase kind; ``finger`` the finger lifted, moved or placed (None for a roll).
        finger: see ``kind``.
        t_start: the phase's start time; ``t_end`` its end.
        t_end: see ``t_start``.
        position_error: ‖p_mujoco − p_plan‖ of the object origin at the phase's end.
        rotation_error: angle (rad) of ``R_planᵀ R_mujoco`` at the phase's end.
        planned_active: ``(m,)`` the plan's active contacts at the phase's last sample.
        touching_end: ``(m,)`` the contacts MuJoCo sees at the phase's end.
        lost: ``(m,)`` recorded steps where a contact the plan holds active through the phase
            had no MuJoCo contact.
        stray: ``(m,)`` recorded steps where the finger touched the object though it should
            not: in a ``lift`` after its contact broke, in a ``move`` at any step; in a
            ``place``, 1 when it touched already at the phase's start.
        broken_at: per contact of the finger, the first recorded time of a ``lift`` at which
            MuJoCo sees no contact (None: never, or not a lift).
        made_at: per contact of the finger, the first recorded time of a ``place`` at which
            MuJoCo sees the contact again (None: never, or not a place).
        problems: the broken expectations, as sentences (empty: as planned).
    """

    kind: str
    finger: str | None
    t_start: float
    t_end: float
    position_error: float
    rotation_error: float
    planned_active: B
    touching_end: B
    lost: NDArray[np.int64]
    stray: NDArray[np.int64]
    broken_at: dict[int, float | None]
    made_at: dict[int, float | None]
    problems: tuple[str, ...]

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        return {"kind": self.kind, "finger": self.finger, "t_start": self.t_start,
                "t_end": self.t_end, "position_error": self.position_error,
                "rotation_error_deg": math.degrees(self.rotation_error),
                "planned_active": self.planned_active.tolist(),
                "touching_end": self.touching_end.tolist(), "lost": self.lost.tolist(),
                "stray": self.stray.tolist(),
                "broken_at": {str(k): v for k, v in self.broken_at.items()},
                "made_at": {str(k): v for k, v in self.made_at.items()},
                "problems": list(self.problems)}


@dataclass(frozen=True, eq=False)
class PhasedReplayReport:
    """MuJoCo's replay of a phased plan (module docstring); M recorded steps, m contacts.

    Attributes:
        t: ``(M,)`` recorded times (every ``record_every`` steps and every phase's end).
        phase_index: ``(M,)`` the phase of each recorded time (a phase's end belongs to it).
        object_pose: ``(M, 4, 4)`` MuJoCo's object pose g_po.
        object_position_error: ``(M,)`` ‖p_mujoco − p_plan‖, the plan's pose interpolated
            geodesically between its samples.
        object_rotation_error: ``(M,)`` angle (rad) of ``R_planᵀ R_mujoco``.
        touching: ``(M, m)`` the contacts MuJoCo sees.
        normal_force: ``(M, m)`` MuJoCo's normal force of each contact (0 where none).
        phases: one :class:`PhaseReplay` per phase.
        end_position_error: position error after the last phase.
        end_rotation_error: rotation error (rad) after the last phase.
        position_tol: the accepted end position error; ``rotation_tol`` (rad) the rotation's.
        rotation_tol: see ``position_tol``.
        settings: the settings used (MuJoCo's, gravity, driving, version).
    """

    t: F
    phase_index: NDArray[np.int64]
    object_pose: F
    object_position_error: F
    object_rotation_error: F
    touching: B
    normal_force: F
    phases: tuple[PhaseReplay, ...]
    end_position_error: float
    end_rotation_error: float
    position_tol: float
    rotation_tol: float
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def within_tolerance(self) -> bool:
        """The end error within ``position_tol`` and ``rotation_tol`` (NaN: False)."""
        return bool(self.end_position_error <= self.position_tol
                    and self.end_rotation_error <= self.rotation_tol)

    @property
    def contacts_as_planned(self) -> bool:
        """Every phase's contacts made and broken where the plan says (no problems)."""
        return not any(p.problems for p in self.phases)

    @property
    def passed(self) -> bool:
        """Within tolerance and the contacts as planned."""
        return self.within_tolerance and self.contacts_as_planned

    @property
    def problems(self) -> tuple[str, ...]:
        """Every phase's problems, and the end error when it is out of tolerance."""
        out = tuple(f"phase {i} ({p.kind}{'' if p.finger is None else ' ' + p.finger}): {s}"
                    for i, p in enumerate(self.phases) for s in p.problems)
        if not self.within_tolerance:
            out += (f"end error {self.end_position_error:.3g} (tolerance "
                    f"{self.position_tol:.3g}), {math.degrees(self.end_rotation_error):.3g} deg "
                    f"(tolerance {math.degrees(self.rotation_tol):.3g} deg)",)
        return out

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        return {"engine": "mujoco", "samples": int(self.t.size),
                "end_position_error": self.end_position_error,
                "end_rotation_error_deg": math.degrees(self.end_rotation_error),
                "position_tol": self.position_tol,
                "rotation_tol_deg": math.degrees(self.rotation_tol),
                "within_tolerance": self.within_tolerance,
                "contacts_as_planned": self.contacts_as_planned, "passed": self.passed,
                "problems": list(self.problems),
                "phases": [p.as_dict() for p in self.phases], "settings": self.settings}

    def as_text(self) -> str:
        """A short human-readable report: one line per phase, then the verdict."""
        lines = [f"MuJoCo replay of {len(self.phases)} phases, t {self.t[0]:.4g}..{self.t[-1]:.4g}"
                 f" (dt = {self.settings.get('dt', float('nan')):g}, gravity "
                 f"{self.settings.get('gravity')})"]
        for i, p in enumerate(self.phases):
            name = p.kind if p.finger is None else f"{p.kind} {p.finger}"
            touch = "".join("x" if v else "." for v in p.touching_end)
            lines.append(f"  {i} {name:<14} end error {p.position_error:.3g}, "
                         f"{math.degrees(p.rotation_error):.3g} deg; contacts {touch}"
                         + ("" if not p.problems else "; " + "; ".join(p.problems)))
        lines.append(f"end error {self.end_position_error:.3g} / "
                     f"{math.degrees(self.end_rotation_error):.3g} deg: "
                     + ("within" if self.within_tolerance else "NOT within")
                     + f" {self.position_tol:.3g} / {math.degrees(self.rotation_tol):.3g} deg; "
                     + ("contacts as planned" if self.contacts_as_planned
                        else "contacts NOT as planned"))
        return "\n".join(lines) + "\n"


def _check(plan: PhasedPlan, grasp: Grasp) -> None:
    if not isinstance(plan, PhasedPlan):
        raise ArgumentError(f"replay_phased needs a PhasedPlan; got {type(plan).__name__}")
    names = tuple(f.name for f in grasp.fingers)
    if plan.finger_names != names or plan.contact_finger != tuple(c.finger
                                                                  for c in grasp.contacts):
        raise ArgumentError(f"the plan's fingers {list(plan.finger_names)} and contacts "
                            f"{list(plan.contact_finger)} are not the grasp's ({list(names)}, "
                            f"{[c.finger for c in grasp.contacts]})")
    for fin in grasp.fingers:
        if fin.config_is_pose or fin.serial_chain is None:
            raise ArgumentError(f"finger {fin.name!r} is not a serial chain: a phased plan "
                                "records joint angles, so replay_phased drives chain fingers only")
    n = sum(f.num_joints for f in grasp.fingers)
    if plan.samples[0].theta.shape[1] != n:
        raise ArgumentError(f"the plan has {plan.samples[0].theta.shape[1]} joint angles; the "
                            f"grasp's chains have {n}")


def _targets(plan: PhasedPlan, grasp: Grasp, times: F) -> F:
    """``(N, n_full)`` the full chains' joint targets A θ(t) at ``times``, splined per phase."""
    from scipy.interpolate import CubicSpline

    cols, col = [], 0
    for fin in grasp.fingers:
        serial = fin.serial_chain
        assert serial is not None  # _check
        cols.append((col, fin.dof, serial.coupling))
        col += fin.dof
    ph = np.clip(np.searchsorted([p.t_end for p in plan.phases], times, side="left"), 0,
                 len(plan.phases) - 1)
    out = []
    for i, s in enumerate(plan.samples):
        full = np.concatenate([s.theta[:, c:c + d] @ A.T for c, d, A in cols], axis=1)
        sel = times[ph == i]
        out.append(CubicSpline(s.t, full, axis=0)(np.clip(sel, s.t[0], s.t[-1])))
    return np.concatenate(out, axis=0)


def replay_phased(plan: PhasedPlan, grasp: Grasp, *, settings: MujocoSettings | None = None,
                  gravity: ArrayLike | None = None, position_tol: float = END_POSITION_TOL,
                  rotation_tol: float = END_ROTATION_TOL,
                  record_every: int = 20) -> PhasedReplayReport:
    """Replay all the phases of ``plan`` in one MuJoCo run and compare (module docstring).

    Args:
        plan: the phased plan (:mod:`dexkin.planning.phases`; e.g. rolls and
            :func:`~dexkin.planning.gait.gait_step` results joined with ``then``).
        grasp: the grasp it was planned with (chain fingers, one model contact per fingertip).
        settings: the MuJoCo settings (default :class:`MujocoSettings`).
        gravity: ``(3,)`` gravity in the palm frame; None: no gravity.
        position_tol: accepted end error of the object's position (length units).
        rotation_tol: accepted end error of the object's rotation (rad).
        record_every: record the object and the contacts every this many steps (and at every
            phase's end).

    Returns:
        the :class:`PhasedReplayReport`.

    Raises:
        ArgumentError: the plan does not fit the grasp, the grasp has parts MuJoCo cannot
            replay, or bad tolerances.
        DexkinError: MuJoCo is missing or refuses the model.
    """
    mujoco = import_mujoco()
    s = settings or MujocoSettings()
    _check(plan, grasp)
    for name, v in (("position_tol", position_tol), ("rotation_tol", rotation_tol)):
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise ArgumentError(f"replay_phased: {name} must be a positive number; got {v!r}")
    if not isinstance(record_every, int) or record_every < 1:
        raise ArgumentError(f"replay_phased: record_every must be an integer >= 1; got "
                            f"{record_every!r}")
    g_vec = np.zeros(3) if gravity is None else np.asarray(gravity, dtype=np.float64)
    if g_vec.shape != (3,) or not np.all(np.isfinite(g_vec)):
        raise ArgumentError(f"replay_phased: gravity must be 3 finite numbers; got {gravity!r}")

    dt, t0, m = s.dt, plan.t_start, grasp.m
    ends = [round((p.t_end - t0) / dt) for p in plan.phases]  # the step ending each phase
    if any(b <= a for a, b in zip([0, *ends[:-1]], ends, strict=True)):
        raise ArgumentError(f"a phase is shorter than the time step dt = {dt:g}")
    steps = ends[-1]
    times = t0 + dt * np.arange(steps + 1)
    q_des = _targets(plan, grasp, times)  # (steps + 1, n_full)

    first = plan.samples[0]
    configs, col = [], 0
    for fin in grasp.fingers:
        configs.append(first.theta[0, col:col + fin.dof])
        col += fin.dof
    xml = build_mjcf(grasp, first.object_pose[0], tuple(configs), s)
    try:
        model = mujoco.MjModel.from_xml_string(xml)
    except Exception as exc:  # pragma: no cover - build_mjcf writes valid MJCF
        raise DexkinError(f"MuJoCo refused the model: {exc}") from None
    model.opt.gravity[:] = g_vec
    data = mujoco.MjData(model)

    def jnt(name: str) -> tuple[int, int]:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        return int(model.jnt_qposadr[jid]), int(model.jnt_dofadr[jid])

    qa_list, va_list = [], []
    for i, fin in enumerate(grasp.fingers):
        serial = fin.serial_chain
        assert serial is not None
        for j in range(serial.full_chain.dof):
            qa, va = jnt(f"finger{i}_joint{j}")
            qa_list.append(qa)
            va_list.append(va)
    qa_idx, va_idx = np.array(qa_list, dtype=np.intp), np.array(va_list, dtype=np.intp)
    obj_q, obj_v = jnt("object_free")
    data.qpos[qa_idx] = q_des[0]
    obj_track = PoseTrack(np.concatenate([x.t for x in plan.samples]),
                          np.concatenate([x.object_pose for x in plan.samples]))
    set_free_joint(data, obj_q, first.object_pose[0], obj_v,
                   PoseTrack(first.t, first.object_pose).body_velocity(float(first.t[0])))
    mujoco.mj_forward(model, data)

    obj_geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "object_geom")
    tip_geom = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"contact{k}"): k
                for k in range(m)}
    wrench = np.zeros(6)
    rec_t: list[float] = []
    rec_ph: list[int] = []
    rec_pose: list[F] = []
    rec_touch: list[B] = []
    rec_force: list[F] = []

    def record(step: int, phase: int) -> None:
        mujoco.mj_forward(model, data)  # contacts and their forces at this state
        touch = np.zeros(m, dtype=bool)
        force = np.zeros(m)
        for ci, k in tip_contacts(data, obj_geom, tip_geom):
            con = data.contact[ci]
            touch[k] = True
            if con.efc_address >= 0:
                mujoco.mj_contactForce(model, data, ci, wrench)
                force[k] += abs(float(wrench[0]))
        g = np.eye(4)
        g[:3, 3] = data.qpos[obj_q:obj_q + 3]
        g[:3, :3] = so3.from_quaternion(np.array(data.qpos[obj_q + 3:obj_q + 7]))
        rec_t.append(float(times[step]))
        rec_ph.append(phase)
        rec_pose.append(g)
        rec_touch.append(touch)
        rec_force.append(force)

    record(0, 0)
    phase = 0
    for step in range(steps):
        data.qvel[va_idx] = (q_des[step + 1] - data.qpos[qa_idx]) / dt
        mujoco.mj_step(model, data)
        if step + 1 == ends[phase]:
            record(step + 1, phase)
            phase += 1
        elif (step + 1) % record_every == 0:
            record(step + 1, phase)

    T, PH = np.array(rec_t), np.array(rec_ph, dtype=np.int64)
    G = np.array(rec_pose)
    touching, normal_force = np.array(rec_touch), np.array(rec_force)
    G_plan = np.array([obj_track(float(x)) for x in T])
    # At a phase's end, compare with that phase's own last sample exactly.
    end_rows = [int(np.flatnonzero(PH == i)[-1]) for i in range(len(plan.phases))]
    for i, r in enumerate(end_rows):
        G_plan[r] = plan.samples[i].object_pose[-1]
    pos_err, rot_err = pose_errors(G_plan, G[:, :3, 3], G[:, :3, :3])

    phases = []
    for i, (p, smp) in enumerate(zip(plan.phases, plan.samples, strict=True)):
        # Rows of this phase: the previous phase's end (its start state) and its own.
        rows = np.flatnonzero(PH == i)
        start_row = end_rows[i - 1] if i else 0
        tch = touching[rows]
        mine = [k for k, c in enumerate(plan.contact_finger) if c == p.finger]
        held = np.all(smp.active, axis=0)  # active through the whole phase
        lost = np.where(held, np.sum(~tch, axis=0), 0).astype(np.int64)
        stray = np.zeros(m, dtype=np.int64)
        broken: dict[int, float | None] = {}
        made: dict[int, float | None] = {}
        problems = [f"contact {k} ({plan.contact_finger[k]}) held but not touching at "
                    f"{int(lost[k])} of {rows.size} recorded steps" for k in range(m) if lost[k]]
        for k in mine:
            if p.kind == "lift":
                off = np.flatnonzero(~tch[:, k])
                broken[k] = float(T[rows[off[0]]]) if off.size else None
                if off.size:
                    stray[k] = int(np.sum(tch[off[0]:, k]))
                if not off.size:
                    problems.append(f"contact {k} ({p.finger}) not broken by the lift's end")
                elif stray[k]:
                    problems.append(f"contact {k} ({p.finger}) touched the object again at "
                                    f"{int(stray[k])} recorded steps of the lift after breaking")
            elif p.kind == "move":
                stray[k] = int(np.sum(tch[:, k]))
                if stray[k]:
                    problems.append(f"contact {k} ({p.finger}) touched the object at "
                                    f"{int(stray[k])} recorded steps of the move")
            elif p.kind == "place":
                on = np.flatnonzero(tch[:, k])
                made[k] = float(T[rows[on[0]]]) if on.size else None
                if touching[start_row, k]:
                    stray[k] = 1
                    problems.append(f"contact {k} ({p.finger}) touching already at the "
                                    "place's start")
                if not tch[-1, k]:
                    problems.append(f"contact {k} ({p.finger}) not made by the place's end")
        r = end_rows[i]
        phases.append(PhaseReplay(
            kind=p.kind, finger=p.finger, t_start=p.t_start, t_end=p.t_end,
            position_error=float(pos_err[r]), rotation_error=float(rot_err[r]),
            planned_active=np.array(smp.active[-1]), touching_end=touching[r].copy(),
            lost=lost, stray=stray, broken_at=broken, made_at=made, problems=tuple(problems)))

    settings_used = replay_settings(
        s, grasp, mujoco, gravity=g_vec.tolist(), record_every=record_every,
        driving="prescribed velocities (q_desired(t + dt) - q(t)) / dt, theta splined per phase")
    return PhasedReplayReport(
        t=T, phase_index=PH, object_pose=G, object_position_error=pos_err,
        object_rotation_error=rot_err,
        touching=touching, normal_force=normal_force, phases=tuple(phases),
        end_position_error=float(pos_err[-1]), end_rotation_error=float(rot_err[-1]),
        position_tol=float(position_tol), rotation_tol=float(rotation_tol),
        settings=settings_used)
