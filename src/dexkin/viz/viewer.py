"""An interactive 3-D viewer of a grasp on viser (the optional ``viewer`` extra).

:func:`view` starts a `viser <https://viser.studio>`_ server (a web page served on a port; it
runs headless) showing one grasp state, in palm coordinates, and returns a :class:`Viewer`:

* the object's surface (``/object``, posed by g_po) and each fingertip surface
  (``/tip{k}``, posed by the link carrying contact k): the triangles of
  :func:`dexkin.viz.scene.make_bodies` (chart sampling by
  :func:`~dexkin.viz.geometry.surface_mesh`, mesh surfaces as their triangles) — the meshes
  the matplotlib pictures draw;
* the links of each serial chain (``/links/finger{i}``): line segments along
  :func:`~dexkin.viz.geometry.chain_skeleton` (base → joints → tip);
* the palm: its frame (``/palm``) and the base-link collision boxes, spheres and cylinders of
  URDF/MJCF fingers (``/palm/{geom}``, from :func:`dexkin.viz.scene3d.build_scene`);
* the contact frames C_f (``/contacts/c{k}``, z into the object);
* friction cones (``/cones/c{k}``, a toggle) and the arrows of an object twist (``/twist/...``:
  the object's v and ω, the contact points' velocities), :mod:`dexkin.viz.viewer_overlays`;
* a GUI slider per joint θ_i (serial-chain fingers), five per contact for η = (α_o, α_f, ψ),
  and a panel with the analysis numbers (:mod:`dexkin.viz.viewer_numbers`).

The initial camera looks at the scene's key points from :data:`CAMERA_DIRECTION`
(:func:`frame_camera`).

A trajectory or plan is served by :func:`view_trajectory` (:mod:`dexkin.viz.viewer_trajectory`:
the same nodes, a time slider over the recorded samples).

**Moving a slider** sets θ and re-solves the position closure constraint (5) with
:func:`dexkin.fast.sampling.project_onto_closure` — the projection of ``dexkin sweep``:
Gauss–Newton on the stacked closure residuals, the joints stiff (``sampled=("joints",)``),
the contacts located again; the object pose is held (``hold_object=True``) or moves as
stiffly as the joints (``hold_object=False``, ``sampled=("joints", "pose")``).  Closure takes
back the part of a joint's motion into or out of the object: the sliders are then set to the
closed θ.  **Moving an η slider** (:meth:`Viewer.set_eta`) re-solves closure with the contact
coordinates stiff (``sampled=("contacts",)``): the joints follow, and the moved coordinate's
input is corrected by secant steps until the closed state has it at the slider's value (the
other coordinates of the contact roll along); where the fingers cannot follow that far, the
nearest closed state is shown and the status says how far short it is.  A θ or η that cannot
be closed is reported in the status line (**not closed**, with the residual, or the chart
domain left) and the scene keeps the last closed state (no unclosed state is drawn).  The
panel's numbers are those ``dexkin analyze`` reports at the closed state
(:func:`~dexkin.viz.viewer_numbers.view_numbers`): ranks of G, J_h and J_oc, the tests of
section 4, force closure, its margin and ε, the closure residual.  The twist arrows are
recomputed at every closed state.

Sliders need a grasp of serial-chain fingers and surface contacts (what
:class:`~dexkin.fast.CompiledGrasp` takes); another grasp is shown without sliders, the panel
says why.  ``import dexkin`` and ``import dexkin.viz`` do not import this module or viser.

Size: ~690 lines: the :class:`Viewer` (its scene, θ and η closure and GUI) stays together.
"""

from __future__ import annotations

import math
import re
import threading
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import CLOSURE_TOL
from dexkin.exceptions import ArgumentError, DexkinError, VizDependencyError
from dexkin.grasp import Grasp, GraspState
from dexkin.lie import se3
from dexkin.viz.geometry import chain_skeleton, scene_scale, transform
from dexkin.viz.scene import (
    FRAME_FRACTION,
    Body,
    chain_columns,
    link_radius,
    make_bodies,
    snapshot_from_state,
    surface_lengths,
)
from dexkin.viz.viewer_numbers import ViewNumbers, view_numbers

if TYPE_CHECKING:  # pragma: no cover - typing only
    import viser

__all__ = ["INSTALL_HINT", "ViewNumbers", "Viewer", "eta_ranges", "frame_camera", "view",
           "view_numbers", "view_trajectory"]

F = NDArray[np.float64]

#: How to get viser.
INSTALL_HINT = "pip install 'dexkin[viewer]'"
#: Slider half-range around the start θ of a joint without finite limits (radians / metres).
UNLIMITED_HALF_RANGE = math.pi
#: Slider steps per slider range.
SLIDER_STEPS = 400
#: The 5 contact coordinates η of a contact (eq. 4: α_o = (u_o, v_o), α_f = (u_f, v_f), ψ).
ETA_NAMES = ("u_o", "v_o", "u_f", "v_f", "ψ")
#: Secant rounds of an η slider move at most, and how close the closed η must come to it.
ETA_ROUNDS = 8
ETA_MATCH_TOL = 1e-8
#: The default object body twist V^b_po = (v, ω) of the twist arrows: a turn about its z axis.
DEFAULT_TWIST = (0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
#: The initial camera: from this direction (palm frame), this many scene sizes away.
CAMERA_DIRECTION = (1.0, -1.3, 0.8)
CAMERA_DISTANCE = 1.0
#: Colours, 0-255.
_LINK_RGB = (107, 107, 117)
_PALM_RGB = (158, 158, 168)


def _viser() -> Any:
    try:
        import viser
    except ImportError as exc:
        raise VizDependencyError(f"the viewer needs viser ({INSTALL_HINT})") from exc
    return viser


def _rgb255(rgb: tuple[float, float, float]) -> tuple[int, int, int]:
    return (round(255 * rgb[0]), round(255 * rgb[1]), round(255 * rgb[2]))


def _wxyz_position(g: ArrayLike) -> tuple[F, F]:
    """``(4,)`` unit quaternion (w, x, y, z) and ``(3,)`` translation of a pose ``(4, 4)``."""
    from scipy.spatial.transform import Rotation

    G = np.asarray(g, dtype=np.float64)
    x, y, z, w = Rotation.from_matrix(G[:3, :3]).as_quat()
    return np.array([w, x, y, z]), np.array(G[:3, 3])


def _triangles(body: Body) -> tuple[F, NDArray[np.uint32]]:
    """Vertices ``(4f, 3)`` and faces ``(f', 3)`` of a body's quads (each quad: 2 triangles).

    A triangle stored as a quad with its last corner repeated gives one degenerate triangle,
    dropped.
    """
    q = body.quads
    V = q.reshape(-1, 3)
    base = 4 * np.arange(len(q), dtype=np.uint32)[:, None]
    tri = np.concatenate([base + np.array([0, 1, 2], dtype=np.uint32),
                          base + np.array([0, 2, 3], dtype=np.uint32)])
    a, b, c = V[tri[:, 0]], V[tri[:, 1]], V[tri[:, 2]]
    keep = np.linalg.norm(np.cross(b - a, c - a), axis=-1) > 0
    return V, tri[keep]


def _palm_geoms(grasp: Grasp) -> list[tuple[str, str, F, Any]]:
    """``(name, type, half extents (3,), geom)`` of the palm geoms with a viser primitive."""
    from dexkin.viz.scene3d import build_scene

    out = []
    for g in build_scene(grasp).geoms:
        kind = re.search(r'type="(\w+)"', g.shape)
        if g.role != "palm" or kind is None or kind.group(1) not in (
                "box", "sphere", "cylinder", "capsule", "ellipsoid"):
            continue
        out.append((g.name, kind.group(1), g.half_extents, g))
    return out


def draw_scene(server: viser.ViserServer, grasp: Grasp, object_points: F,
               finger_points: list[F], scale: float,
               palm: list[tuple[str, str, F, Any]]) -> list[tuple[str, Body]]:
    """Add the scene's nodes (module docstring), not yet posed; the bodies' ``(node, Body)``.

    Args:
        server: the viser server.
        grasp: the grasp.
        object_points: ``(..., 3)`` contact points in the object frame (chart windows).
        finger_points: per contact, ``(..., 3)`` contact points in its link frame.
        scale: the scene size.
        palm: :func:`_palm_geoms` of the grasp.
    """
    sc = server.scene
    bodies: list[tuple[str, Body]] = []
    for b in make_bodies(grasp, object_points, finger_points, scale):
        name = "/object" if b.contact is None else f"/tip{b.contact}"
        V, Fi = _triangles(b)
        sc.add_mesh_simple(name, V.astype(np.float32), Fi, color=_rgb255(b.rgb),
                           opacity=None if b.alpha >= 1 else float(b.alpha), side="double")
        bodies.append((name, b))
    fs = FRAME_FRACTION * scale
    sc.add_frame("/palm", axes_length=1.6 * fs, axes_radius=0.04 * fs)
    for name, kind, h, _ in palm:
        node = f"/palm/{name}"
        if kind == "box":
            sc.add_box(node, color=_PALM_RGB, dimensions=tuple(2 * h))
        elif kind in ("sphere", "ellipsoid"):
            sc.add_icosphere(node, radius=1.0, color=_PALM_RGB, scale=tuple(h))
        else:
            sc.add_cylinder(node, radius=float(h[0]), height=float(2 * h[2]), color=_PALM_RGB)
    for k in range(grasp.m):
        sc.add_frame(f"/contacts/c{k}", axes_length=fs, axes_radius=0.05 * fs)
    return bodies


def pose_scene(server: viser.ViserServer, grasp: Grasp, bodies: list[tuple[str, Body]],
               palm: list[tuple[str, str, F, Any]], scale: float, link_radius: float,
               object_pose: F, link_poses: F, contact_frames: F,
               configs: list[F | None]) -> None:
    """Pose the nodes of :func:`draw_scene` at one configuration (palm coordinates).

    Args:
        server: the viser server.
        grasp: the grasp.
        bodies: what :func:`draw_scene` returned.
        palm: :func:`_palm_geoms` of the grasp.
        scale: the scene size.
        link_radius: half the links' line thickness.
        object_pose: ``(4, 4)`` g_po.
        link_poses: ``(m, 4, 4)`` pose of the body carrying each contact.
        contact_frames: ``(m, 4, 4)`` C_f.
        configs: per finger, θ ``(1, dof)`` of a chain, None otherwise.
    """
    for name, b in bodies:
        _pose(server, name, object_pose if b.contact is None else link_poses[b.contact])
    for k in range(grasp.m):
        _pose(server, f"/contacts/c{k}", contact_frames[k])
    if palm:
        from dexkin.viz.scene3d import Scene3D

        geoms = tuple(p[3] for p in palm)
        poses = Scene3D(grasp, geoms, scale, None, ()).geom_poses(
            np.asarray(object_pose)[None], np.asarray(link_poses)[None], configs)[0]
        for (name, *_), pose in zip(palm, poses, strict=True):
            _pose(server, f"/palm/{name}", pose)
    for i, f in enumerate(grasp.fingers):
        chain = f.serial_chain
        cfg = configs[i]
        if chain is None or not chain.dof or cfg is None:
            continue
        P = chain_skeleton(chain, cfg[0])
        server.scene.add_line_segments(f"/links/finger{i}", np.stack([P[:-1], P[1:]], axis=1),
                                       colors=_LINK_RGB, thickness=2 * link_radius)


def _pose(server: viser.ViserServer, name: str, g: ArrayLike) -> None:
    handle = server.scene.get_handle_by_name(name)
    assert handle is not None
    handle.wxyz, handle.position = _wxyz_position(g)


class Viewer:
    """A running viewer (built by :func:`view`).

    Attributes:
        server: the ``viser.ViserServer``.
        grasp: the grasp shown.
        state: the state shown (the last closed one).
        sliders: one GUI slider per joint θ_i (empty without serial chains or when the grasp
            has fingers :class:`~dexkin.fast.CompiledGrasp` does not take).
        eta_sliders: per contact, its 5 sliders η = (α_o, α_f, ψ) (empty likewise).
        panel: the GUI markdown with the analysis numbers.
        status: the GUI markdown saying whether the last θ or η was closed.
        twist_panel: the GUI markdown with the twist of the arrows.
        cones: the friction-cone toggle; ``show_twist``: the twist arrows' toggle.
        twist_v, twist_omega: the object body twist V^b_po = (v, ω) the arrows show.
        numbers: the :class:`ViewNumbers` of :attr:`state`.
        arrows: the :class:`~dexkin.viz.viewer_overlays.TwistArrows` of :attr:`state`.
    """

    def __init__(self, server: viser.ViserServer, grasp: Grasp, state: GraspState, *,
                 hold_object: bool, rank_tol: float | None, closure_tol: float,
                 object_twist: ArrayLike = DEFAULT_TWIST, cones: bool = False) -> None:
        from dexkin.viz.viewer_overlays import add_cones

        self.server = server
        self.grasp = grasp
        self.state = state
        self._hold = hold_object
        self._rank_tol = rank_tol
        self._closure_tol = closure_tol
        self._updating = False
        self._lock = threading.RLock()  # slider callbacks of several browsers run concurrently
        snap = snapshot_from_state(grasp, state)
        key = np.concatenate([snap.object_pose[None, :3, 3], snap.contact_points,
                              snap.link_poses[:, :3, 3], *snap.skeletons])
        self._scale = scene_scale(key, surface_lengths(grasp))
        self._link_radius = link_radius(grasp, self._scale)
        self._chains = chain_columns(grasp)
        self._palm = _palm_geoms(grasp)
        self._draw_static(snap)
        frame_camera(server, key, self._scale)
        self._cones = add_cones(server, grasp, self._scale, cones)
        self.numbers = view_numbers(grasp, state, rank_tol)
        gui = server.gui
        self.status = gui.add_markdown("closed")
        self.panel = gui.add_markdown(self.numbers.as_markdown())
        self.twist_panel = gui.add_markdown("")
        tw = np.asarray(object_twist, dtype=np.float64)
        with gui.add_folder("cones and twist"):
            self.cones = gui.add_checkbox("friction cones", cones,
                                          disabled=not self._cones)
            self.show_twist = gui.add_checkbox("twist arrows", True)
            self.twist_v = gui.add_vector3("object v (body)", tuple(tw[:3]), step=1e-3)
            self.twist_omega = gui.add_vector3("object ω (body)", tuple(tw[3:]), step=1e-3)
        self.cones.on_update(lambda _event: self._show_cones())
        for h in (self.show_twist, self.twist_v, self.twist_omega):
            h.on_update(lambda _event: self._on_twist())
        self._compiled: Any = None
        note = ""
        if self._chains:
            from dexkin.fast import CompiledGrasp

            try:
                self._compiled = CompiledGrasp(grasp)
            except DexkinError as exc:
                note = f"no joint sliders and no η sliders: {type(exc).__name__}: {exc}"
        else:
            note = "no joint sliders and no η sliders: the grasp has no serial-chain joints"
        self.sliders: tuple[Any, ...] = ()
        self.eta_sliders: tuple[tuple[Any, ...], ...] = ()
        if self._compiled is not None:
            with gui.add_folder("joints θ"):
                self.sliders = tuple(self._add_sliders())
            self.eta_sliders = tuple(self._add_eta_sliders())
        if note:
            self.status.content = note
        self._redraw()

    # ------------------------------------------------------------------ scene
    def _draw_static(self, snap: Any) -> None:
        obj_local = transform(se3.inverse(snap.object_pose), snap.contact_points)
        fin_local = [transform(se3.inverse(snap.link_poses[k]), snap.contact_points[k])
                     for k in range(self.grasp.m)]
        self._bodies = draw_scene(self.server, self.grasp, obj_local, fin_local, self._scale,
                                  self._palm)

    def _redraw(self) -> None:
        """Pose every node at :attr:`state`, and redraw the twist arrows."""
        st = self.state
        kin = self.grasp.kinematics(st)
        pose_scene(self.server, self.grasp, self._bodies, self._palm, self._scale,
                   self._link_radius, st.object_pose, kin.g_palm_link, kin.g_palm_contact,
                   _palm_configs(self.grasp, st))
        for k, _ in self._cones:
            _pose(self.server, f"/cones/c{k}", kin.g_palm_contact[k])
        self._draw_twist(kin)

    def _show_cones(self) -> None:
        for _, h in self._cones:
            h.visible = bool(self.cones.value)

    def _on_twist(self) -> None:
        with self._lock:
            self._draw_twist(self.grasp.kinematics(self.state))

    def _draw_twist(self, kin: Any) -> None:
        from dexkin.viz.viewer_overlays import draw_twist, twist_arrows

        V = np.concatenate([np.asarray(self.twist_v.value, dtype=np.float64),
                            np.asarray(self.twist_omega.value, dtype=np.float64)])
        if not np.all(np.isfinite(V)):
            V = np.zeros(6)
        self.arrows = twist_arrows(self.grasp, kin, V, self._rank_tol)
        draw_twist(self.server, self.arrows, self._scale, bool(self.show_twist.value))
        self.twist_panel.content = self.arrows.as_markdown()

    # ------------------------------------------------------------------ θ, η
    def _add_sliders(self) -> list[Any]:
        out = []
        theta = self.state.joint_angles()
        for chain, cols in self._chains:
            lim = (np.asarray(chain.joint_limits) if chain.dof == cols.stop - cols.start
                   else np.full((cols.stop - cols.start, 2), np.nan))
            for j, col in enumerate(range(cols.start, cols.stop)):
                t0 = float(theta[col])
                lo, hi = (float(x) for x in lim[j])
                if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
                    lo, hi = t0 - UNLIMITED_HALF_RANGE, t0 + UNLIMITED_HALF_RANGE
                s = self.server.gui.add_slider(
                    f"θ{col} ({chain.name} {j})", min=lo, max=hi, step=(hi - lo) / SLIDER_STEPS,
                    initial_value=min(max(t0, lo), hi))
                s.on_update(lambda _event: self._on_slider())
                out.append(s)
        return out

    def _add_eta_sliders(self) -> list[tuple[Any, ...]]:
        out = []
        for k in range(self.grasp.m):
            ranges = eta_ranges(self.grasp, k, self.state.eta[k], self._scale)
            row = []
            with self.server.gui.add_folder(f"contact {k} η ({self.grasp.contacts[k].label})",
                                            expand_by_default=False):
                for name, e0, (lo, hi) in zip(ETA_NAMES, self.state.eta[k], ranges,
                                              strict=True):
                    s = self.server.gui.add_slider(
                        f"{name} (c{k})", min=lo, max=hi, step=(hi - lo) / SLIDER_STEPS,
                        initial_value=min(max(float(e0), lo), hi))
                    s.on_update(lambda _event: self._on_eta_slider())
                    row.append(s)
            out.append(tuple(row))
        return out

    def _on_slider(self) -> None:
        if self._updating:
            return
        self.set_theta([float(s.value) for s in self.sliders])

    def _on_eta_slider(self) -> None:
        if self._updating:
            return
        self.set_eta([[float(s.value) for s in row] for row in self.eta_sliders])

    def set_theta(self, theta: ArrayLike) -> bool:
        """Set θ ``(n,)`` and re-solve closure (module docstring); what a θ slider move does.

        The closure moves the joints too (the part of a joint's motion into or out of the
        object): the sliders are then set to the closed θ.

        Returns:
            Whether θ was closed (else the scene keeps the last closed state and the status
            says so).

        Raises:
            ArgumentError: without sliders, or θ not ``(n,)``.
        """
        th = self._check(theta, (self.grasp.n,), "theta")
        with self._lock:
            st = self.state
            return self._close(th, st.eta, ("joints",), f"θ = {np.array2string(th, precision=4)}")

    def set_eta(self, eta: ArrayLike) -> bool:
        """Set η ``(m, 5)`` and re-solve closure (module docstring); what an η slider does.

        The coordinates that differ from the state's are *moved*: closure is solved by
        :func:`~dexkin.fast.sampling.project_onto_closure` with the contact coordinates stiff
        (``sampled=("contacts",)``; the object held, or as stiff without ``hold_object``),
        and the moved coordinates' inputs are corrected by safeguarded secant steps
        (:data:`ETA_ROUNDS` at most) until the closed state has them at the values asked
        (within :data:`ETA_MATCH_TOL`); the other coordinates and θ follow.  Where the fingers
        cannot follow that far the closed state nearest to it is shown and the status says
        how far it got.

        Returns:
            Whether a closed state was reached (else the scene keeps the last closed state and
            the status says so, with the residual).

        Raises:
            ArgumentError: without sliders, or η not ``(m, 5)``.
        """
        e = self._check(eta, (self.grasp.m, 5), "eta")
        with self._lock:
            st = self.state
            moved = np.abs(e - st.eta) > 0
            what = f"η = {np.array2string(e[np.any(moved, axis=-1)], precision=4)}"
            if not np.any(moved):
                return self._close(st.joint_angles(), e, ("contacts",), what)
            target = e[moved]
            res = self._project(st.joint_angles(), e, ("contacts",))
            prev_x, prev_c = st.eta[moved], st.eta[moved]
            x = target
            good = None
            for _ in range(ETA_ROUNDS):
                if bool(res.closed[0]):
                    c = res.eta[0][moved]
                    if good is None or np.max(np.abs(c - target)) < np.max(
                            np.abs(good.eta[0][moved] - target)):
                        good = res
                    if np.max(np.abs(c - target)) <= ETA_MATCH_TOL:
                        break
                    dx, dc = x - prev_x, c - prev_c
                    slope = np.where(np.abs(dc) > 1e-12 * (1 + np.abs(dx)), dc / np.where(
                        dx == 0, 1.0, dx), 1.0)
                    prev_x, prev_c = x, c
                    x = x + (target - c) / np.where(np.abs(slope) > 1e-3, slope, 1e-3)
                else:  # a trial the projection could not close: halfway back to the last one
                    x = 0.5 * (x + prev_x)
                trial = st.eta.copy()
                trial[moved] = x
                res = self._project(st.joint_angles(), trial, ("contacts",))
            if good is None:
                return self._fail(what, res)
            short = float(np.max(np.abs(good.eta[0][moved] - target)))
            self._accept(good)
            if short > ETA_MATCH_TOL:
                self.status.content += (f"; **η short of the sliders by {short:.3g}**: the "
                                        "fingers cannot follow further (the sliders show the "
                                        "closed η)")
            return True

    def _project(self, th: F, eta: F, sampled: tuple[str, ...]) -> Any:
        from dexkin.fast.sampling import project_onto_closure

        st = self.state
        return project_onto_closure(self.grasp, th[None], st.object_pose[None], eta[None],
                                    sampled=sampled if self._hold else (*sampled, "pose"),
                                    tol=self._closure_tol, compiled=self._compiled)

    def _fail(self, what: str, res: Any) -> bool:
        r = float(res.residual[0])
        why = ("a contact leaves its chart's domain" if not math.isfinite(r)
               else f"residual {r:.3g} > {self._closure_tol:g}")
        self.status.content = (f"**not closed**: {what} cannot be closed ({why}); showing "
                               "the last closed state")
        return False

    def _check(self, x: ArrayLike, shape: tuple[int, ...], name: str) -> F:
        if self._compiled is None:
            raise ArgumentError(f"this viewer has no joint sliders and no η sliders "
                                f"({self.status.content})")
        a = np.asarray(x, dtype=np.float64)
        if a.shape != shape:
            raise ArgumentError(f"{name} must have shape {shape}; got {a.shape}")
        return a

    def _close(self, th: F, eta: F, sampled: tuple[str, ...], what: str) -> bool:
        """Project (θ, g_po, η) onto closure, ``sampled`` stiff (and the pose unless held)."""
        res = self._project(th, eta, sampled)
        if not bool(res.closed[0]):
            return self._fail(what, res)
        self._accept(res)
        return True

    def _accept(self, res: Any) -> None:
        """Show the closed state ``res`` (a one-state ``ClosedSamples``): scene, panel, sliders."""
        st = self.state
        self.state = GraspState(res.g_po[0], _split(self.grasp, res.theta[0], st), res.eta[0])
        self.numbers = view_numbers(self.grasp, self.state, self._rank_tol)
        self.panel.content = self.numbers.as_markdown()
        self.status.content = (f"closed in {int(res.iterations[0])} Gauss–Newton steps "
                               f"(residual {float(res.residual[0]):.3g})")
        self._redraw()
        self._updating = True  # the sliders show the closed state (their callbacks do nothing)
        try:
            for s, t in zip(self.sliders, res.theta[0], strict=True):
                s.value = min(max(float(t), s.min), s.max)
            for row, e in zip(self.eta_sliders, res.eta[0], strict=True):
                for s, t in zip(row, e, strict=True):
                    s.value = min(max(float(t), s.min), s.max)
        finally:
            self._updating = False

    def close(self) -> None:
        """Stop the server."""
        self.server.stop()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return (f"<Viewer on http://{self.server.get_host()}:{self.server.get_port()}: "
                f"{self.grasp.m} contacts, {len(self.sliders)} sliders>")


def eta_ranges(grasp: Grasp, k: int, eta_k: ArrayLike, scale: float) -> list[tuple[float, float]]:
    """The 5 slider ranges of contact k's η = (α_o, α_f, ψ) around ``eta_k (5,)``.

    A chart coordinate with finite bounds: the bounds (inside 10 × the margin of singular
    ones); a periodic one: one period centred on the value; an unbounded one: the value ± the
    scene size ``scale``; ψ: the value ± π.
    """
    pair = grasp.pair(k)
    e = np.asarray(eta_k, dtype=np.float64)
    out = []
    for d, i in ((pair.object_surface.domain, 0), (pair.finger_surface.domain, 2)):
        m = 10 * d.margin if d.singular else 0.0
        for j, (b, per) in enumerate(((d.u_bounds, d.u_periodic), (d.v_bounds, d.v_periodic))):
            x = float(e[i + j])
            if per:
                out.append((x - (b[1] - b[0]) / 2, x + (b[1] - b[0]) / 2))
            else:
                lo = b[0] + m if math.isfinite(b[0]) else x - scale
                hi = b[1] - m if math.isfinite(b[1]) else x + scale
                out.append((lo, hi))
    out.append((float(e[4]) - math.pi, float(e[4]) + math.pi))
    return out


def frame_camera(server: viser.ViserServer, points: F, scale: float) -> None:
    """Point the initial camera (and "Reset View") at the scene's key points ``(p, 3)``.

    From the default view direction of :mod:`dexkin.viz` (:data:`CAMERA_DIRECTION`), at
    :data:`CAMERA_DISTANCE` × the scene size from the points' bounding-box centre, z up.
    """
    P = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    P = P[np.all(np.isfinite(P), axis=-1)]
    c = 0.5 * (P.min(axis=0) + P.max(axis=0)) if len(P) else np.zeros(3)
    d = np.asarray(CAMERA_DIRECTION, dtype=np.float64)
    cam = server.initial_camera
    cam.look_at = c
    cam.position = c + CAMERA_DISTANCE * scale * d / np.linalg.norm(d)
    cam.up = (0.0, 0.0, 1.0)
    cam.near = scale / 100
    cam.far = 100 * scale


def _split(grasp: Grasp, theta: F, like: GraspState) -> tuple[F, ...]:
    """Per-finger configurations of the joint vector θ ``(n,)`` (the fingers of ``like``)."""
    out = []
    col = 0
    for f, cfg in zip(grasp.fingers, like.finger_configs, strict=True):
        n = f.num_joints
        out.append(np.array(theta[col:col + n]) if f.serial_chain is not None else cfg)
        col += n
    return tuple(out)


def _palm_configs(grasp: Grasp, state: GraspState) -> list[F | None]:
    """Per finger, θ ``(1, dof)`` of a chain, None otherwise (:meth:`Scene3D.geom_poses`)."""
    return [np.asarray(state.finger_configs[i], dtype=np.float64)[None]
            if f.serial_chain is not None and f.num_joints else None
            for i, f in enumerate(grasp.fingers)]


def view(scenario_or_built: Any, state: GraspState | None = None, *, port: int = 8080,
         host: str = "127.0.0.1", hold_object: bool = True, rank_tol: float | None = None,
         closure_tol: float | None = None, object_twist: ArrayLike = DEFAULT_TWIST,
         cones: bool = False) -> Viewer:
    """Start a viser server showing a grasp (module docstring); returns the :class:`Viewer`.

    Args:
        scenario_or_built: a :class:`~dexkin.app.BuiltScenario` (its grasp, state and
            tolerances), or a :class:`~dexkin.grasp.Grasp` with ``state``.
        state: the state of a Grasp (not with a BuiltScenario).
        port: the TCP port.
        host: the interface ("0.0.0.0": every one).
        hold_object: a slider move keeps the object pose (False: the object moves too).
        rank_tol: absolute rank tolerance (default: a scenario's ``tolerances.rank``).
        closure_tol: closure tolerance (default: a scenario's ``tolerances.closure``, else
            ``CLOSURE_TOL``).
        object_twist: ``(6,)`` the object body twist (v, ω) of the twist arrows (the GUI can
            change it).
        cones: show the friction cones at first (a GUI toggle).

    Raises:
        VizDependencyError: viser is not installed.
        ArgumentError: neither a BuiltScenario nor a Grasp with its unbatched state, a twist
            that is not 6 finite numbers.
    """
    if isinstance(scenario_or_built, Grasp):
        if not isinstance(state, GraspState):
            raise ArgumentError(f"view(grasp, state): a Grasp needs its GraspState; got "
                                f"{type(state).__name__}")
        grasp = scenario_or_built
    else:  # a BuiltScenario (duck-typed: viz may not import dexkin.app)
        found = getattr(scenario_or_built, "grasp", None)
        if not isinstance(found, Grasp) or state is not None:
            raise ArgumentError(f"view() takes a BuiltScenario, or a Grasp and its state; got "
                                f"{type(scenario_or_built).__name__}"
                                + (" and a state" if state is not None else ""))
        grasp = found
        state = scenario_or_built.state
        tols = getattr(getattr(scenario_or_built, "scenario", None), "tolerances", None)
        if tols is not None:
            rank_tol = tols.rank if rank_tol is None else rank_tol
            closure_tol = tols.closure if closure_tol is None else closure_tol
    assert isinstance(state, GraspState)
    if state.batch_shape:
        raise ArgumentError(f"view() shows one state; got batch shape {state.batch_shape}")
    tol = CLOSURE_TOL if closure_tol is None else float(closure_tol)
    twist = np.asarray(object_twist, dtype=np.float64)
    if twist.shape != (6,) or not np.all(np.isfinite(twist)):
        raise ArgumentError(f"object_twist must be 6 finite numbers (v, ω); got "
                            f"{np.array2string(twist.ravel()[:8], precision=4)} of shape "
                            f"{twist.shape}")
    server = _viser().ViserServer(host=host, port=int(port), verbose=False)
    try:
        return Viewer(server, grasp, state, hold_object=hold_object, rank_tol=rank_tol,
                      closure_tol=tol, object_twist=twist, cones=bool(cones))
    except BaseException:
        server.stop()
        raise


def view_trajectory(traj: Any, grasp: Grasp | None, **options: Any) -> Any:
    """Serve a trajectory or plan with a time slider (:mod:`dexkin.viz.viewer_trajectory`).

    The arguments and the returned ``TrajectoryViewer`` of
    :func:`dexkin.viz.viewer_trajectory.view_trajectory`.
    """
    from dexkin.viz.viewer_trajectory import view_trajectory as serve

    return serve(traj, grasp, **options)
