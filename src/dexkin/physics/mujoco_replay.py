"""Replay a trajectory in MuJoCo and measure how far physics departs from dexkin's prediction.

``dexkin replay TRAJ.npz --engine mujoco`` (``pip install 'dexkin[mujoco]'``) builds a MuJoCo
model of the hand and the object (:func:`build_mjcf`), drives the fingers along the
trajectory's joint path, lets MuJoCo move the object through the contacts alone, and compares
the simulated object pose and contact points with the trajectory (:class:`ReplayReport`).

The model (built from dexkin's own description of the grasp, not from the URDF, so that it has
exactly dexkin's kinematics):

* **object**: one free body with the object's surface as a geom (sphere, ellipsoid — spheroids
  included — or cylinder; a cylinder without a half-length gets 20 radii); mass
  ``object_mass``, the inertia of a solid of that shape; gravity off.
* **serial chains**: a body per moving joint, nested, every body frame at the base frame at
  θ = 0 (dexkin's link frames), with a hinge or slide joint on dexkin's screw axis; so MuJoCo's
  forward kinematics is dexkin's product of exponentials.  Mimic joints of a URDF finger are
  joints of their own, driven with ``A θ``.  **Free fingertips** are free bodies.  Every finger
  surface of a contact is a sphere geom on the body carrying it (other finger surfaces are not
  supported).
* **driving**: the fingers are driven by prescribed velocities, not mocap: before every step
  their velocities are set to ``(q_desired(t + dt) − q(t)) / dt`` (joint values, or the
  twist taking a free fingertip's pose to the desired one), with an armature (chains) or a mass
  (free fingertips) ``driven_inertia`` times the object's so large that contact forces do not
  disturb them.  The trajectory is interpolated with cubic splines (joints) and geodesically
  (poses); the object starts with the trajectory's initial velocity.
* **contacts** (explicit pairs object–fingertip only; nothing else collides): MuJoCo's contacts
  are soft, so pure rolling is approximated by ``condim = 4`` (tangential and torsional friction,
  no rolling friction) for the no-spin models (``pure_rolling``, ``soft_finger``) and
  ``condim = 3`` for the models that allow spin (``rolling``, ``point_with_friction``);
  ``cone = "elliptic"``, ``impratio``, normal and friction ``solref = (solref_factor · dt,
  dampratio)`` (time constant twice the step by default, the smallest MuJoCo keeps stable),
  ``solimp``, ``noslip_iterations`` of the no-slip solver, and a squeeze: each fingertip sphere
  is enlarged by ``squeeze`` × its radius, so that every contact starts with that small
  interpenetration and carries a normal force for friction to act on.

Only motions that can be rolled are replayed: every contact model must be one of the rolling
models above, and a trajectory stopped by an ``infeasible`` or ``contact_mode`` event is
refused.  MuJoCo's contact point lies halfway into the interpenetration; the report moves it to
the object's surface (half the penetration depth along the contact normal) before comparing.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dexkin.exceptions import DexkinError
from dexkin.fingers import FreeFinger, SerialChain
from dexkin.grasp.grasp import Grasp
from dexkin.lie import se3, so3
from dexkin.surfaces import Cylinder, Ellipsoid, Sphere
from dexkin.surfaces.base import Surface
from dexkin.trajectory.trajectory import Trajectory

__all__ = ["ENGINES", "MujocoSettings", "ReplayReport", "build_mjcf", "replay_file",
           "replay_mujoco"]

F = NDArray[np.float64]

#: Replay engines, by name.
ENGINES: tuple[str, ...] = ("mujoco",)

#: Contact models MuJoCo can approximate, with the condim used: no spin (4) or spin allowed (3).
ROLLING_CONDIM: dict[str, int] = {"pure_rolling": 4, "soft_finger": 4, "rolling": 3,
                                  "point_with_friction": 3}


def _mujoco() -> Any:
    try:
        import mujoco
    except ImportError:
        raise DexkinError("the MuJoCo replay needs MuJoCo: pip install 'dexkin[mujoco]'") \
            from None
    return mujoco


@dataclass(frozen=True)
class MujocoSettings:
    """The MuJoCo settings of a replay (module docstring); all are reported.

    Attributes:
        dt: time step (s).
        friction: sliding friction coefficient μ of every contact.
        torsional_friction: torsional coefficient (length units) of condim-4 contacts.
        solref_factor: the constraint time constant in steps (solref = (factor · dt, dampratio)).
        dampratio: the constraint damping ratio.
        solimp: MuJoCo's ``(d0, d_width, width)`` impedance (width in length units).
        impratio: friction-to-normal impedance ratio (elliptic cones).
        noslip_iterations: iterations of the no-slip post-processing.
        iterations: main solver iterations; ``tolerance`` its tolerance.
        tolerance: main solver tolerance.
        squeeze: interpenetration at the start, as a fraction of each fingertip radius.
        object_mass: the object's mass (a solid of its shape).
        driven_inertia: armature / mass of the driven fingers relative to the object's mass.
    """

    dt: float = 1e-4
    friction: float = 1.0
    torsional_friction: float = 0.01
    solref_factor: float = 2.0
    dampratio: float = 1.0
    solimp: tuple[float, float, float] = (0.95, 0.99, 0.001)
    impratio: float = 10.0
    noslip_iterations: int = 20
    iterations: int = 100
    tolerance: float = 1e-10
    squeeze: float = 2e-4
    object_mass: float = 0.05
    driven_inertia: float = 1e4

    def __post_init__(self) -> None:
        for name in ("dt", "friction", "solref_factor", "dampratio", "object_mass",
                     "driven_inertia", "impratio"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise DexkinError(f"MujocoSettings.{name} must be a positive number; got {v!r}")
        if not 0 <= self.squeeze < 0.5:
            raise DexkinError(f"MujocoSettings.squeeze must be in [0, 0.5); got {self.squeeze!r}")
        if self.noslip_iterations < 0 or self.iterations < 1:
            raise DexkinError("MujocoSettings: iterations must be ≥ 1 and noslip_iterations ≥ 0;"
                              f" got {self.iterations}, {self.noslip_iterations}")

    @property
    def solref(self) -> tuple[float, float]:
        """``(time constant, damping ratio)``."""
        return (self.solref_factor * self.dt, self.dampratio)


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


# ---------------------------------------------------------------------------- the model

def _fmt(x: Any) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(x))


def _pos_quat(g: F) -> str:
    q = so3.as_quaternion(g[:3, :3])
    return f'pos="{_fmt(g[:3, 3])}" quat="{_fmt(q)}"'


def _object_geom(surface: Surface) -> tuple[str, float, F]:
    """(MJCF geom attributes, volume, diagonal inertia per unit mass) of the object's surface."""
    if isinstance(surface, Sphere):
        r = float(surface.radius)
        return f'type="sphere" size="{r!r}"', 4 / 3 * math.pi * r**3, np.full(3, 0.4 * r * r)
    if isinstance(surface, Ellipsoid):
        a, b, c = float(surface.a), float(surface.b), float(surface.c)
        inertia = np.array([b * b + c * c, a * a + c * c, a * a + b * b]) / 5
        return f'type="ellipsoid" size="{_fmt([a, b, c])}"', 4 / 3 * math.pi * a * b * c, inertia
    if isinstance(surface, Cylinder):
        r = float(surface.radius)
        h = 20 * r if surface.half_length is None else float(surface.half_length)
        inertia = np.array([(3 * r * r + 4 * h * h) / 12, (3 * r * r + 4 * h * h) / 12, r * r / 2])
        return f'type="cylinder" size="{_fmt([r, h])}"', 2 * math.pi * r * r * h, inertia
    raise DexkinError(f"the MuJoCo replay supports sphere, ellipsoid, spheroid and cylinder "
                      f"objects; got {type(surface).__name__}")


def _condims(grasp: Grasp) -> list[int]:
    out = []
    for k, c in enumerate(grasp.contacts):
        if not c.has_surface:
            raise DexkinError(f"contact {k} ({c.label}) is a point contact: the MuJoCo replay "
                              "needs a spherical finger surface at every contact")
        if c.model.name not in ROLLING_CONDIM:
            raise DexkinError(
                f"contact {k} ({c.label}) uses the {c.model.name!r} model, which is not a "
                f"rolling motion; the MuJoCo replay reports only motions that can be rolled "
                f"(models: {', '.join(ROLLING_CONDIM)})")
        if not isinstance(c.surface, Sphere):
            raise DexkinError(f"contact {k} ({c.label}): the MuJoCo replay supports spherical "
                              f"finger surfaces only; got {type(c.surface).__name__}")
    for c in grasp.contacts:
        out.append(ROLLING_CONDIM[c.model.name])
    return out


def _chain_of(fin: SerialChain) -> tuple[SerialChain, F]:
    """(the chain of every moving joint, A) — A maps θ to its joint values (mimic joints)."""
    full = getattr(fin, "full_chain", None)
    if isinstance(full, SerialChain):
        return full, np.asarray(fin.mimic_matrix)  # type: ignore[attr-defined]
    return fin, np.eye(fin.dof)


def build_mjcf(grasp: Grasp, object_pose: F, finger_configs: tuple[F, ...],
               settings: MujocoSettings | None = None) -> str:
    """The MJCF text of a grasp at a configuration (module docstring).

    Args:
        grasp: the grasp (fingers: serial chains and free fingertips).
        object_pose: ``(4, 4)`` g_po at the start.
        finger_configs: per finger, θ ``(dof,)`` or a free fingertip's pose ``(4, 4)``.
        settings: the MuJoCo settings (default :class:`MujocoSettings`).

    Raises:
        DexkinError: for unsupported surfaces or contact models.
    """
    s = settings or MujocoSettings()
    condim = _condims(grasp)
    if grasp.object_surface is None:
        raise DexkinError("the MuJoCo replay needs the object's surface")
    geom, _, inertia = _object_geom(grasp.object_surface)
    m_obj = s.object_mass
    driven = s.driven_inertia * m_obj
    scale = grasp.object_surface.length_scale
    g_os = grasp.object_surface_pose
    lines = [
        '<mujoco model="dexkin_replay">',
        f'  <option timestep="{s.dt!r}" gravity="0 0 0" cone="elliptic" impratio='
        f'"{s.impratio!r}" noslip_iterations="{s.noslip_iterations}" iterations='
        f'"{s.iterations}" tolerance="{s.tolerance!r}" integrator="Euler"/>',
        '  <default><geom contype="0" conaffinity="0"/></default>',
        "  <worldbody>",
        f'    <body name="object" {_pos_quat(object_pose)}>',
        "      <freejoint name=\"object_free\"/>",
        f'      <inertial {_pos_quat(g_os)} mass="{m_obj!r}" diaginertia='
        f'"{_fmt(m_obj * inertia)}"/>',
        f'      <geom name="object_geom" {geom} {_pos_quat(g_os)}/>',
        "    </body>",
    ]
    by_finger: dict[str, list[int]] = {}
    for k, c in enumerate(grasp.contacts):
        by_finger.setdefault(c.finger, []).append(k)

    def tip_geoms(indent: str, ks: list[int], g_pre: F | None) -> list[str]:
        out = []
        for k in ks:
            c = grasp.contacts[k]
            r = float(c.surface.radius) * (1 + s.squeeze)  # type: ignore[union-attr]
            g = c.surface_pose if g_pre is None else g_pre @ c.surface_pose
            out.append(f'{indent}<geom name="contact{k}" type="sphere" size="{r!r}" '
                       f'{_pos_quat(g)}/>')
        return out

    for i, fin in enumerate(grasp.fingers):
        ks = by_finger.get(fin.name, [])
        tag = f"finger{i}"
        if isinstance(fin, FreeFinger):
            inertia_f = [driven * scale * scale] * 3
            lines += [f'    <body name="{tag}" {_pos_quat(np.asarray(finger_configs[i]))}>',
                      f'      <freejoint name="{tag}_free"/>',
                      f'      <inertial pos="0 0 0" mass="{driven!r}" '
                      f'diaginertia="{_fmt(inertia_f)}"/>']
            lines += tip_geoms("      ", ks, None)
            lines.append("    </body>")
            continue
        if not isinstance(fin, SerialChain):
            raise DexkinError(f"finger {fin.name!r}: the MuJoCo replay supports serial chains "
                              f"and free fingertips; got {type(fin).__name__}")
        chain, _ = _chain_of(fin)
        n = chain.dof
        lines.append(f'    <body name="{tag}_base" {_pos_quat(np.asarray(fin.base))}>')
        on_link: dict[int, list[int]] = {}
        for k in ks:
            lk = grasp.contacts[k].link
            on_link.setdefault(n if lk is None else int(lk), []).append(k)
        # Link 0: the base (fixed).  Tip contacts (link None) are on link n, placed via tip.
        zero = on_link.get(0, [])
        lines += tip_geoms("      ", [k for k in zero if grasp.contacts[k].link is not None], None)
        lines += tip_geoms("      ", [k for k in zero if grasp.contacts[k].link is None],
                           np.asarray(chain.tip))
        indent = "      "
        for j, jt in enumerate(chain.joints):
            kind = "hinge" if jt.type == "revolute" else "slide"
            pos = jt.point if jt.type == "revolute" else np.zeros(3)
            lines += [f'{indent}<body name="{tag}_link{j + 1}" pos="0 0 0">',
                      f'{indent}  <joint name="{tag}_joint{j}" type="{kind}" pos="{_fmt(pos)}" '
                      f'axis="{_fmt(jt.axis)}" armature="{driven * scale * scale!r}" '
                      'limited="false"/>',
                      f'{indent}  <inertial pos="0 0 0" mass="{m_obj!r}" diaginertia='
                      f'"{_fmt([m_obj * scale * scale] * 3)}"/>']
            here = on_link.get(j + 1, [])
            tips = [k for k in here if grasp.contacts[k].link is None]
            others = [k for k in here if grasp.contacts[k].link is not None]
            lines += tip_geoms(indent + "  ", others, None)
            lines += tip_geoms(indent + "  ", tips, np.asarray(chain.tip))
            indent += "  "
        for _ in range(n):
            indent = indent[:-2]
            lines.append(f"{indent}</body>")
        lines.append("    </body>")
    lines.append("  </worldbody>")
    lines.append("  <contact>")
    tc, dr = s.solref
    for k in range(grasp.m):
        mu, tor = s.friction, s.torsional_friction
        lines.append(
            f'    <pair geom1="object_geom" geom2="contact{k}" condim="{condim[k]}" '
            f'friction="{_fmt([mu, mu, tor, 0.0, 0.0])}" solref="{_fmt([tc, dr])}" '
            f'solreffriction="{_fmt([tc, dr])}" solimp="{_fmt(s.solimp)}"/>')
    lines += ["  </contact>", "</mujoco>"]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------- interpolation

class _PoseTrack:
    """Geodesic interpolation of poses ``(N, 4, 4)`` sampled at increasing times."""

    def __init__(self, t: F, g: F) -> None:
        self.t, self.g = t, g
        self.xi = se3.log(se3.inverse(g[:-1]) @ g[1:])  # (N-1, 6)

    def __call__(self, tau: float) -> F:
        i = int(np.clip(np.searchsorted(self.t, tau, side="right") - 1, 0, len(self.t) - 2))
        s = (tau - self.t[i]) / (self.t[i + 1] - self.t[i])
        return np.asarray(self.g[i] @ se3.exp(s * self.xi[i]))

    def body_velocity(self, tau: float) -> F:
        i = int(np.clip(np.searchsorted(self.t, tau, side="right") - 1, 0, len(self.t) - 2))
        return np.asarray(self.xi[i] / (self.t[i + 1] - self.t[i]))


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
        DexkinError: when MuJoCo is missing, the trajectory does not fit the grasp or stopped
            at a motion that cannot be rolled, or the grasp has unsupported parts.
    """
    mujoco = _mujoco()
    s = settings or MujocoSettings()
    ev = traj.stopped_early
    if ev is not None and ev.kind in ("infeasible", "contact_mode"):
        raise DexkinError(f"the trajectory stopped at t = {ev.time:.6g} because its motion "
                          f"cannot be followed with the contacts kept ({ev.detail}); only "
                          "motions that can be rolled are replayed")
    if len(traj) < 2:
        raise DexkinError(f"the trajectory has {len(traj)} sample; a replay needs at least 2")
    if traj.eta.shape[1] != grasp.m:
        raise DexkinError(f"the trajectory has {traj.eta.shape[1]} contacts; the grasp has "
                          f"{grasp.m}")
    n_chain = sum(f.dof for f in grasp.fingers if isinstance(f, SerialChain))
    if traj.theta.shape[1] != n_chain:
        raise DexkinError(f"the trajectory has {traj.theta.shape[1]} joint angles; the grasp's "
                          f"chains have {n_chain}")
    t = np.asarray(traj.t, dtype=np.float64)
    if np.any(np.diff(t) <= 0):
        raise DexkinError("the trajectory's times must increase strictly")
    from scipy.interpolate import CubicSpline

    # Driven coordinates of each finger.
    configs0: list[F] = []
    chains: list[tuple[int, SerialChain, F, Any] | None] = []
    free_tracks: list[_PoseTrack | None] = []
    col = 0
    for fin in grasp.fingers:
        if isinstance(fin, FreeFinger):
            ks = [k for k, c in enumerate(grasp.contacts) if c.finger == fin.name]
            if not ks:
                raise DexkinError(f"free finger {fin.name!r} has no contact, so the trajectory "
                                  "does not record its pose")
            track = _PoseTrack(t, traj.tip_pose[:, ks[0]])
            free_tracks.append(track)
            chains.append(None)
            configs0.append(track(t[0]))
            continue
        assert isinstance(fin, SerialChain)
        th = traj.theta[:, col:col + fin.dof]
        col += fin.dof
        chain, A = _chain_of(fin)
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
            g0 = tr(t[0])
            data.qpos[qa:qa + 3] = g0[:3, 3]
            data.qpos[qa + 3:qa + 7] = so3.as_quaternion(g0[:3, :3])
            drive.append(("free", tr, qa, va))
        else:
            entry = chains[i]
            assert entry is not None
            _, chain, _, spline = entry
            for j in range(chain.dof):
                qa, va = jnt(f"finger{i}_joint{j}")
                data.qpos[qa] = float(spline(t[0])[j])
                drive.append(("joint", (spline, j), qa, va))
    obj_track = _PoseTrack(t, traj.object_pose)
    g0 = traj.object_pose[0]
    data.qpos[obj_q:obj_q + 3] = g0[:3, 3]
    data.qpos[obj_q + 3:obj_q + 7] = so3.as_quaternion(g0[:3, :3])
    V0 = obj_track.body_velocity(t[0])
    data.qvel[obj_v:obj_v + 3] = g0[:3, :3] @ V0[:3]   # free joint: world linear velocity,
    data.qvel[obj_v + 3:obj_v + 6] = V0[3:]            # then body angular velocity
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
        for ci in range(data.ncon):
            con = data.contact[ci]
            g1, g2 = int(con.geom1), int(con.geom2)
            if obj_geom not in (g1, g2):
                continue
            k = tip_geom.get(g2 if g1 == obj_geom else g1)
            if k is None or np.isfinite(pts[k, 0]):
                continue
            n = np.array(con.frame[:3])  # normal, from geom1 to geom2
            half = 0.5 * float(con.dist)
            # Move the midpoint to the object's surface (half the penetration along n).
            pts[k] = np.array(con.pos) + (-half * n if g1 == obj_geom else half * n)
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
    pos_err = np.linalg.norm(P - G[:, :3, 3], axis=-1)
    rot_err = np.linalg.norm(so3.log(np.swapaxes(G[:, :3, :3], -1, -2) @ Rm), axis=-1)
    c_err = np.linalg.norm(C - pc, axis=-1)
    c_pred_obj = np.einsum("nji,nkj->nki", G[:, :3, :3], pc - G[:, None, :3, 3])
    c_err_obj = np.linalg.norm(np.array(rec_co) - c_pred_obj, axis=-1)
    settings_used: dict[str, Any] = asdict(s) | {
        "solref": list(s.solref), "solimp": list(s.solimp), "cone": "elliptic",
        "condim": _condims(grasp), "gravity": [0.0, 0.0, 0.0], "integrator": "Euler",
        "driving": "prescribed velocities (q_desired(t + dt) - q(t)) / dt",
        "mujoco_version": str(mujoco.__version__)}
    return ReplayReport(
        t=T, object_position_error=pos_err, object_rotation_error=rot_err, contact_error=c_err,
        contact_error_on_object=c_err_obj, travel=_path_length(G[:, :3, 3]),
        rotation_travel=_rotation_length(G[:, :3, :3]),
        contact_travel=np.array([_path_length(c_pred_obj[:, k]) for k in range(m)]),
        contacts_lost=int(np.sum(~np.isfinite(C[..., 0]))), settings=settings_used)


def _check_same_order(given: Any, recorded: Any, scenario: object, trajectory: object) -> None:
    """Refuse a scenario listing the trajectory's fingers or contacts in another order.

    The trajectory's arrays are per finger (joint columns) and per contact in the order of the
    scenario it was simulated from; the same fingers and contacts in another order would be
    driven with each other's joints and contact coordinates.

    Raises:
        DexkinError: the same fingers (names) or contacts (finger, model, link) in another
            order.
    """
    for what in ("fingers", "contacts"):
        def key(x: Any, what: str = what) -> str:
            return str(x.name) if what == "fingers" else f"{x.finger}/{x.model}/{x.link}"
        a = [key(x) for x in getattr(given, what)]
        b = [key(x) for x in getattr(recorded, what)]
        if a != b and sorted(a) == sorted(b):
            label = "finger names" if what == "fingers" else "contacts (finger/model/link)"
            raise DexkinError(
                f"--scenario {scenario} lists its {what} in another order than the scenario "
                f"{trajectory} was simulated from ({label} {a} vs {b}); the trajectory's joint "
                f"columns and contact rows follow that order: give the scenario in its order")


def replay_file(trajectory: str | os.PathLike[str], scenario: str | os.PathLike[str] | None = None,
                *, engine: str = "mujoco", settings: MujocoSettings | None = None,
                options: Mapping[str, Any] | None = None) -> ReplayReport:
    """Replay a trajectory file: what ``dexkin replay TRAJ.npz --engine mujoco`` runs.

    Args:
        trajectory: a ``.npz`` / ``.json`` file written by :meth:`Trajectory.save`.
        scenario: the scenario it was simulated from.  Default: the trajectory's own record of
            it — ``metadata["scenario_yaml"]`` (the text, with relative URDF paths resolved
            against the folder of ``metadata["scenario_path"]``), else the file
            ``metadata["scenario_path"]`` (as written by
            :func:`dexkin.io.simulate_scenario`).  A scenario given must list the fingers
            and contacts in the recorded scenario's order (the arrays follow it).
        engine: one of :data:`ENGINES`.
        settings: the MuJoCo settings; or ``options``, a mapping of MujocoSettings fields.
        options: see settings.

    Raises:
        DexkinError: for an unknown engine, a missing file or scenario, a scenario listing the
            recorded scenario's fingers or contacts in another order, or as
            :func:`replay_mujoco`.
    """
    from dexkin.io.scenario import build_scenario, load_scenario, scenario_from_metadata

    if engine not in ENGINES:
        raise DexkinError(f"unknown replay engine {engine!r}; engines: {', '.join(ENGINES)}")
    traj = Trajectory.load(trajectory)
    meta = traj.metadata
    if scenario is not None:
        scn = load_scenario(Path(scenario))
        try:  # the recorded scenario, if it still reads, fixes the order of the arrays
            recorded = scenario_from_metadata(meta, source=f"{trajectory} (its scenario)")
        except DexkinError:  # e.g. a URDF moved since: the scenario given replaces it
            recorded = None
        if recorded is not None:
            _check_same_order(scn, recorded, scenario, trajectory)
    else:
        found = scenario_from_metadata(meta, source=f"{trajectory} (its scenario)")
        if found is None:
            raise DexkinError(f"{trajectory}: the trajectory does not name its scenario; give "
                              "the scenario it was simulated from (--scenario FILE)")
        scn = found
    built = build_scenario(scn)
    if settings is None:
        settings = MujocoSettings(**dict(options or {}))
    return replay_mujoco(traj, built.grasp, settings=settings)
