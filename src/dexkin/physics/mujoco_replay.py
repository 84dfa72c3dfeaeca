"""Replay a trajectory in MuJoCo and measure how far physics departs from dexkin's prediction.

``dexkin replay TRAJ.npz --engine mujoco`` (``pip install 'dexkin[mujoco]'``;
:func:`dexkin.app.replay.replay_file` reads the files) builds a MuJoCo model of the hand and
the object (:func:`~dexkin.physics.mujoco_model.build_mjcf`, whose docstring describes the
model and its contacts), drives the fingers along the trajectory's joint path, lets MuJoCo move
the object through the contacts alone, and compares the simulated object pose and contact
points with the trajectory (:class:`ReplayReport`; :func:`replay_mujoco`).

* **driving**: the fingers are driven by prescribed velocities, not mocap: before every step
  their velocities are set to ``(q_desired(t + dt) − q(t)) / dt`` (joint values, or the
  twist taking a free fingertip's pose to the desired one).  The trajectory is interpolated
  with cubic splines (joints) and geodesically (poses); the object starts with the
  trajectory's initial velocity.
* **comparison**: MuJoCo's contact point lies halfway into the interpenetration; the report
  moves it to the object's surface (half the penetration depth along the contact normal)
  before comparing.

Only motions that can be rolled are replayed: every contact model must be one of the rolling
models of :data:`~dexkin.physics.mujoco_model.ROLLING_CONDIM`, and a trajectory stopped by an
``infeasible`` or ``contact_mode`` event is refused.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dexkin.exceptions import ArgumentError, DexkinError
from dexkin.fingers import SerialChain
from dexkin.grasp.grasp import Grasp
from dexkin.lie import se3, so3
from dexkin.physics.mujoco_model import (
    MujocoSettings,
    build_mjcf,
    contact_condims,
    import_mujoco,
)
from dexkin.trajectory.trajectory import Trajectory

__all__ = ["MujocoSettings", "PoseTrack", "ReplayReport", "build_mjcf", "pose_errors",
           "replay_mujoco", "replay_settings", "set_free_joint", "tip_contacts"]

F = NDArray[np.float64]

@dataclass(frozen=True, eq=False)
class ReplayReport:
    """How far MuJoCo's replay departs from the trajectory.

    Errors are sampled every ``record_every`` steps, at times ``t`` (M,); k is the number of
    contacts.  Travels are path lengths of dexkin's prediction over the replayed interval.

    Attributes:
        t: ``(M,)`` sample times.
        object_position_error: ``(M,)`` ‖p_mujoco − p_dexkin‖ of the object origin.
        object_rotation_error: ``(M,)`` angle (rad) of ``R_dexkinᵀ R_mujoco``.
        contact_error: ``(M, k)`` distance of MuJoCo's contact point (on the object's surface)
            from dexkin's, palm frame (NaN where MuJoCo had no contact).
        contact_error_on_object: ``(M, k)`` the same in each simulation's own object frame —
            where on the object the contact is, independent of the object's pose error.
        travel: path length of the object origin.
        rotation_travel: total rotation angle of the object (rad).
        contact_travel: ``(k,)`` path length of each contact over the object's surface.
        contacts_lost: samples × contacts where MuJoCo had no contact.
        settings: the settings used (and the condim of each contact).
    """

    t: F
    object_position_error: F
    object_rotation_error: F
    contact_error: F
    contact_error_on_object: F
    travel: float
    rotation_travel: float
    contact_travel: F
    contacts_lost: int
    settings: dict[str, Any] = field(default_factory=dict)

    @staticmethod
    def _ratio(err: float, travel: float) -> float:
        return err / travel if travel > 0 else math.nan

    @property
    def relative_position_error(self) -> float:
        """Max ‖Δp‖ / travel (NaN for no translation)."""
        return self._ratio(float(np.max(self.object_position_error)), self.travel)

    @property
    def relative_rotation_error(self) -> float:
        """Max rotation error / rotation travel (NaN for no rotation)."""
        return self._ratio(float(np.max(self.object_rotation_error)), self.rotation_travel)

    @property
    def relative_contact_error(self) -> float:
        """Max over contacts of (max error on the object) / (its travel on the object)."""
        out = [self._ratio(float(np.nanmax(self.contact_error_on_object[:, k])),
                           float(self.contact_travel[k]))
               for k in range(self.contact_travel.shape[0])
               if np.any(np.isfinite(self.contact_error_on_object[:, k]))]
        return max(out) if out else math.nan

    def as_dict(self) -> dict[str, Any]:
        """The summary numbers and settings (JSON-ready; NaN as None)."""
        def num(x: float) -> float | None:
            return None if not math.isfinite(x) else float(x)
        return {
            "engine": "mujoco",
            "duration": float(self.t[-1] - self.t[0]) if self.t.size else 0.0,
            "samples": int(self.t.size),
            "travel": num(self.travel), "rotation_travel": num(self.rotation_travel),
            "max_position_error": num(float(np.max(self.object_position_error))),
            "max_rotation_error": num(float(np.max(self.object_rotation_error))),
            "relative_position_error": num(self.relative_position_error),
            "relative_rotation_error": num(self.relative_rotation_error),
            "max_contact_error": num(float(np.nanmax(self.contact_error)))
            if np.any(np.isfinite(self.contact_error)) else None,
            "relative_contact_error": num(self.relative_contact_error),
            "contact_travel": [num(float(x)) for x in self.contact_travel],
            "contacts_lost": int(self.contacts_lost),
            "settings": self.settings,
        }

    def as_text(self) -> str:
        """A short human-readable report."""
        d = self.as_dict()

        def pct(x: float | None) -> str:
            return "n/a" if x is None else f"{100 * x:.3g} %"

        def g(x: float | None) -> str:
            return "n/a" if x is None else f"{x:.3g}"
        s = self.settings
        lines = [
            f"MuJoCo replay of {d['duration']:.4g} s ({d['samples']} samples, dt = {s['dt']:g} s)",
            f"object position  max error {g(d['max_position_error'])} over travel "
            f"{g(d['travel'])}: {pct(d['relative_position_error'])}",
            f"object rotation  max error {g(d['max_rotation_error'])} rad over "
            f"{g(d['rotation_travel'])} rad: {pct(d['relative_rotation_error'])}",
            f"contacts         max error {g(d['max_contact_error'])} (palm frame); on the "
            f"object {pct(d['relative_contact_error'])} of the contacts' travel; lost "
            f"{d['contacts_lost']} times",
            "settings         " + ", ".join(
                f"{k} = {v}" for k, v in s.items() if k not in ("dt",)),
        ]
        return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------- interpolation

class PoseTrack:
    """Geodesic interpolation of poses ``(N, 4, 4)`` sampled at increasing times.

    ``track(tau)`` is the pose at ``tau``; ``body_velocity(tau)`` the body twist ``(6,)`` of
    the segment holding ``tau`` (constant along a segment).
    """

    def __init__(self, t: F, g: F) -> None:
        self.t, self.g = t, g
        self.xi = se3.log(se3.inverse(g[:-1]) @ g[1:])  # (N-1, 6)

    def __call__(self, tau: float) -> F:
        """The pose ``(4, 4)`` at ``tau`` (clamped to the first and last segments)."""
        i = int(np.clip(np.searchsorted(self.t, tau, side="right") - 1, 0, len(self.t) - 2))
        s = (tau - self.t[i]) / (self.t[i + 1] - self.t[i])
        return np.asarray(self.g[i] @ se3.exp(s * self.xi[i]))

    def body_velocity(self, tau: float) -> F:
        """The body twist ``(6,)`` of the segment holding ``tau``."""
        i = int(np.clip(np.searchsorted(self.t, tau, side="right") - 1, 0, len(self.t) - 2))
        return np.asarray(self.xi[i] / (self.t[i + 1] - self.t[i]))


def set_free_joint(data: Any, qadr: int, g: F, vadr: int | None = None,
                   body_velocity: F | None = None) -> None:
    """Set a MuJoCo free joint's pose ``g (4, 4)`` and, given ``vadr``, its velocity.

    ``body_velocity`` ``(6,)`` is the body twist (v, ω); MuJoCo's free joint takes the world
    linear velocity ``R v`` and the body angular velocity ω.
    """
    data.qpos[qadr:qadr + 3] = g[:3, 3]
    data.qpos[qadr + 3:qadr + 7] = so3.as_quaternion(g[:3, :3])
    if vadr is not None and body_velocity is not None:
        data.qvel[vadr:vadr + 3] = g[:3, :3] @ body_velocity[:3]
        data.qvel[vadr + 3:vadr + 6] = body_velocity[3:]


def pose_errors(g_ref: F, p: F, R: F) -> tuple[F, F]:
    """Position and rotation errors of poses ``p (N, 3)``, ``R (N, 3, 3)`` against ``g_ref``.

    Returns ``(‖p − p_ref‖, angle of R_refᵀ R)``, each ``(N,)``, the angle in radians;
    ``g_ref`` is ``(N, 4, 4)``.
    """
    pos = np.linalg.norm(p - g_ref[:, :3, 3], axis=-1)
    rot = np.linalg.norm(so3.log(np.swapaxes(g_ref[:, :3, :3], -1, -2) @ R), axis=-1)
    return pos, rot


def replay_settings(s: MujocoSettings, grasp: Grasp, mujoco: Any, **extra: Any) -> dict[str, Any]:
    """The settings a replay reports: ``s``'s, the model's fixed ones, and ``extra``."""
    return asdict(s) | {
        "solref": list(s.solref), "solimp": list(s.solimp), "cone": "elliptic",
        "condim": contact_condims(grasp), "gravity": [0.0, 0.0, 0.0], "integrator": "Euler",
        "driving": "prescribed velocities (q_desired(t + dt) - q(t)) / dt",
        "mujoco_version": str(mujoco.__version__)} | extra


def tip_contacts(data: Any, obj_geom: int,
                 tip_geom: Mapping[int, int]) -> Iterator[tuple[int, int]]:
    """``(ci, k)`` for each object–fingertip contact of MuJoCo's ``data.contact``.

    ``data.contact[ci]`` is between the object's geom and the fingertip geom of dexkin contact k
    (``tip_geom``: geom id → contact index).
    """
    for ci in range(data.ncon):
        con = data.contact[ci]
        g1, g2 = int(con.geom1), int(con.geom2)
        if obj_geom not in (g1, g2):
            continue
        k = tip_geom.get(g2 if g1 == obj_geom else g1)
        if k is not None:
            yield ci, k


def _path_length(p: F) -> float:
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=-1)))


def _rotation_length(R: F) -> float:
    return float(np.sum(np.linalg.norm(so3.log(np.swapaxes(R[:-1], -1, -2) @ R[1:]), axis=-1)))


# ---------------------------------------------------------------------------- replay

def replay_mujoco(traj: Trajectory, grasp: Grasp, *, settings: MujocoSettings | None = None,
                  record_every: int = 20) -> ReplayReport:
    """Replay a trajectory of ``grasp`` in MuJoCo and compare (module docstring).

    Args:
        traj: the trajectory (from :func:`dexkin.trajectory.simulate`).
        grasp: the grasp it was simulated with.
        settings: the MuJoCo settings (default :class:`MujocoSettings`).
        record_every: compare every this many MuJoCo steps.

    Returns:
        the :class:`ReplayReport`.

    Raises:
        ArgumentError: the trajectory does not fit the grasp or stopped at a motion that
            cannot be rolled, or the grasp has unsupported parts.
        DexkinError: MuJoCo is missing.
    """
    mujoco = import_mujoco()
    s = settings or MujocoSettings()
    ev = traj.stopped_early
    if ev is not None and ev.kind in ("infeasible", "contact_mode"):
        raise ArgumentError(f"the trajectory stopped at t = {ev.time:.6g} because its motion "
                            f"cannot be followed with the contacts kept ({ev.detail}); only "
                            "motions that can be rolled are replayed")
    if len(traj) < 2:
        raise ArgumentError(f"the trajectory has {len(traj)} sample; a replay needs at least 2")
    if traj.eta.shape[1] != grasp.m:
        raise ArgumentError(f"the trajectory has {traj.eta.shape[1]} contacts; the grasp has "
                            f"{grasp.m}")
    n_chain = sum(f.num_joints for f in grasp.fingers)
    if traj.theta.shape[1] != n_chain:
        raise ArgumentError(f"the trajectory has {traj.theta.shape[1]} joint angles; the grasp's "
                            f"chains have {n_chain}")
    t = np.asarray(traj.t, dtype=np.float64)
    if np.any(np.diff(t) <= 0):
        raise ArgumentError("the trajectory's times must increase strictly")
    from scipy.interpolate import CubicSpline

    # Driven coordinates of each finger.
    configs0: list[F] = []
    chains: list[tuple[int, SerialChain, F, Any] | None] = []
    free_tracks: list[PoseTrack | None] = []
    col = 0
    for fin in grasp.fingers:
        if fin.config_is_pose:  # a free fingertip: driven along its recorded pose
            ks = [k for k, c in enumerate(grasp.contacts) if c.finger == fin.name]
            if not ks:
                raise ArgumentError(f"free finger {fin.name!r} has no contact, so the trajectory "
                                    "does not record its pose")
            track = PoseTrack(t, traj.tip_pose[:, ks[0]])
            free_tracks.append(track)
            chains.append(None)
            configs0.append(track(t[0]))
            continue
        serial = fin.serial_chain
        assert serial is not None  # build_mjcf refuses other fingers
        th = traj.theta[:, col:col + fin.dof]
        col += fin.dof
        chain, A = serial.full_chain, serial.coupling
        spline = CubicSpline(t, th @ A.T, axis=0) if chain.dof else None
        chains.append((0, chain, A, spline))
        free_tracks.append(None)
        configs0.append(th[0])
    xml = build_mjcf(grasp, traj.object_pose[0], tuple(configs0), s)
    try:
        model = mujoco.MjModel.from_xml_string(xml)
    except Exception as exc:  # pragma: no cover - build_mjcf writes valid MJCF
        raise DexkinError(f"MuJoCo refused the model: {exc}") from None
    data = mujoco.MjData(model)

    def jnt(name: str) -> tuple[int, int]:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        return int(model.jnt_qposadr[jid]), int(model.jnt_dofadr[jid])

    obj_q, obj_v = jnt("object_free")
    drive: list[tuple[str, Any, int, int]] = []  # (kind, source, qadr, vadr)
    for i in range(len(grasp.fingers)):
        tr = free_tracks[i]
        if tr is not None:
            qa, va = jnt(f"finger{i}_free")
            set_free_joint(data, qa, tr(t[0]))
            drive.append(("free", tr, qa, va))
        else:
            entry = chains[i]
            assert entry is not None
            _, chain, _, spline = entry
            for j in range(chain.dof):
                qa, va = jnt(f"finger{i}_joint{j}")
                data.qpos[qa] = float(spline(t[0])[j])
                drive.append(("joint", (spline, j), qa, va))
    obj_track = PoseTrack(t, traj.object_pose)
    set_free_joint(data, obj_q, traj.object_pose[0], obj_v, obj_track.body_velocity(t[0]))
    mujoco.mj_forward(model, data)

    obj_geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "object_geom")
    tip_geom = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"contact{k}"): k
                for k in range(grasp.m)}
    m = grasp.m
    dt = s.dt
    steps = math.floor((t[-1] - t[0]) / dt + 1e-9)
    rec_t, rec_pos, rec_rot, rec_c, rec_co = [], [], [], [], []
    pred_pose, pred_contact = [], []
    # dexkin's contact points, interpolated in the object frame along the object's geodesic.
    c_obj = np.einsum("nij,nkj->nki", se3.inverse(traj.object_pose)[:, :3, :3],
                      traj.contact_point - traj.object_pose[:, None, :3, 3])
    c_spline = CubicSpline(t, c_obj, axis=0)

    def record(tau: float) -> None:
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
        p = np.array(data.qpos[obj_q:obj_q + 3])
        R = so3.from_quaternion(np.array(data.qpos[obj_q + 3:obj_q + 7]))
        g_pred = obj_track(tau)
        cp_pred = se3.transform_points(g_pred, c_spline(tau))
        pts = np.full((m, 3), np.nan)
        for ci, k in tip_contacts(data, obj_geom, tip_geom):
            if np.isfinite(pts[k, 0]):
                continue
            con = data.contact[ci]
            n = np.array(con.frame[:3])  # normal, from geom1 to geom2
            half = 0.5 * float(con.dist)
            # Move the midpoint to the object's surface (half the penetration along n).
            pts[k] = np.array(con.pos) + (-half * n if int(con.geom1) == obj_geom else half * n)
        rec_t.append(tau)
        rec_pos.append(p)
        rec_rot.append(R)
        rec_c.append(pts)
        rec_co.append(np.einsum("ji,kj->ki", R, pts - p))
        pred_pose.append(g_pred)
        pred_contact.append(cp_pred)

    record(t[0])
    for step in range(steps):
        tau = t[0] + step * dt
        nxt = tau + dt
        for kind, src, qa, va in drive:
            if kind == "joint":
                spline, j = src
                data.qvel[va] = (float(spline(nxt)[j]) - data.qpos[qa]) / dt
            else:
                g_des = src(nxt)
                p = data.qpos[qa:qa + 3]
                R = so3.from_quaternion(np.array(data.qpos[qa + 3:qa + 7]))
                data.qvel[va:va + 3] = (g_des[:3, 3] - p) / dt
                data.qvel[va + 3:va + 6] = so3.log(R.T @ g_des[:3, :3]) / dt
        mujoco.mj_step(model, data)
        if (step + 1) % record_every == 0 or step == steps - 1:
            record(nxt)

    T = np.array(rec_t)
    P = np.array(rec_pos)
    Rm = np.array(rec_rot)
    G = np.array(pred_pose)
    C = np.array(rec_c)
    pc = np.array(pred_contact)
    pos_err, rot_err = pose_errors(G, P, Rm)
    c_err = np.linalg.norm(C - pc, axis=-1)
    c_pred_obj = np.einsum("nji,nkj->nki", G[:, :3, :3], pc - G[:, None, :3, 3])
    c_err_obj = np.linalg.norm(np.array(rec_co) - c_pred_obj, axis=-1)
    settings_used = replay_settings(s, grasp, mujoco)
    return ReplayReport(
        t=T, object_position_error=pos_err, object_rotation_error=rot_err, contact_error=c_err,
        contact_error_on_object=c_err_obj, travel=_path_length(G[:, :3, 3]),
        rotation_travel=_rotation_length(G[:, :3, :3]),
        contact_travel=np.array([_path_length(c_pred_obj[:, k]) for k in range(m)]),
        contacts_lost=int(np.sum(~np.isfinite(C[..., 0]))), settings=settings_used)


