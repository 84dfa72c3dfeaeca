"""Depth-correct pictures of grasps, trajectories and plans with MuJoCo's offscreen renderer.

``pip install 'dexkin[mujoco,viz]'`` (MP4 also needs ``imageio-ffmpeg``, in the ``video`` extra).
MuJoCo is imported when a picture is made; ``MUJOCO_GL`` is set to ``egl`` (headless, Mesa or
a GPU's EGL) only when it is not set already.

The solids are those of :func:`dexkin.viz.scene3d.build_scene` (object, finger surfaces, the
palm and links from the hand's URDF/MJCF collision geoms, or capsules between the joints of
other chains, planes as finite slabs, the goal ghost).  Drawn over them, with depth:

* the contact frames C_f (x red, y green, z blue, z into the object), :data:`FRAME_FRACTION`
  × the object's size long;
* the object's velocity at the contacts (black arrows, the longest :data:`VELOCITY_FRACTION`
  × the object's size), in animations;
* optional friction cones (``cones=True``): fans of translucent rays of half-angle atan μ about
  the contact normals, :data:`CONE_FRACTION` × the object's size long, opening out of the
  object;
* finger labels, placed at the projection (the camera's own matrices) of each finger's tip and
  drawn on the image — with Pillow in PNG/GIF/MP4, as vector text in SVG/PDF (the rendered
  image is embedded by matplotlib).

The camera (:class:`Camera`) looks at the centre of the scene's bounding sphere over all frames
from ``distance`` (default: the sphere fits the frame) along ``(elevation, azimuth)`` — the
convention of matplotlib's ``view_init`` (degrees).  Without a camera the view is chosen
(:func:`dexkin.viz._view.choose_view`): the default view of :mod:`dexkin.viz` (22°, −60°) when
every fingertip's contact shows from it, else the first of a fixed list of views from which
they all do (or the most of them), tested by casting rays at the contact points.
"""

from __future__ import annotations

import itertools
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._output import atomic_output
from dexkin.exceptions import ArgumentError, VizDependencyError
from dexkin.grasp import Grasp, GraspState
from dexkin.trajectory import Trajectory
from dexkin.viz._backend import check_output_path
from dexkin.viz._render_output import Writer, annotate, progress_callback, vector_still
from dexkin.viz._trajectory import as_trajectory, resolve_grasp
from dexkin.viz._view import choose_view
from dexkin.viz.animation import MAX_FPS, MAX_FRAMES, MIN_FPS, frame_indices
from dexkin.viz.geometry import contact_frames, friction_cone_rays, material_velocity
from dexkin.viz.scene import AXIS_RGB, FINGER_RGB, LINK_RGB, link_radius
from dexkin.viz.scene3d import Scene3D, build_scene, finger_configs

__all__ = ["Camera", "RenderResult", "render_grasp_image", "render_images", "render_scene",
           "render_trajectory_3d"]

F = NDArray[np.float64]

#: Formats: stills and animations.
STILLS = (".png", ".svg", ".pdf")
ANIMATIONS = (".gif", ".mp4")
#: Contact-frame arrows, the longest velocity arrow and friction cones, × the object's size.
FRAME_FRACTION = 0.7
VELOCITY_FRACTION = 1.0
CONE_FRACTION = 0.8
#: Finger labels sit this far (× the object's size) out of the object from the first contact.
LABEL_FRACTION = 0.6
#: The most pixels of a frame.
MAX_PIXELS = 16_000_000


@dataclass(frozen=True)
class Camera:
    """Where the picture is taken from.

    Attributes:
        elevation: degrees above the palm's xy plane (matplotlib's ``elev``).
        azimuth: degrees about the palm's z axis (matplotlib's ``azim``).
        distance: from the look-at point (None: the scene's bounding sphere fits the frame).
        lookat: ``(3,)`` the point looked at (None: the bounding sphere's centre).
    """

    elevation: float = 22.0
    azimuth: float = -60.0
    distance: float | None = None
    lookat: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        for name in ("elevation", "azimuth"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v)):
                raise ArgumentError(f"Camera.{name} must be a finite number of degrees; got {v!r}")
        if self.distance is not None and not (math.isfinite(self.distance) and self.distance > 0):
            raise ArgumentError(f"Camera.distance must be a positive length; got "
                                f"{self.distance!r}")
        if self.lookat is not None and (np.shape(self.lookat) != (3,)
                                        or not np.all(np.isfinite(self.lookat))):
            raise ArgumentError(f"Camera.lookat must be a finite point (x, y, z); got "
                                f"{self.lookat!r}")


@dataclass(frozen=True)
class RenderResult:
    """What a render wrote.

    Attributes:
        path: the file.
        frames: frames drawn.
        width: pixels.
        height: pixels.
        seconds: wall-clock time of the render (model, frames, encoding).
        renderer: ``"mujoco"``.
        camera: the camera used (the chosen view when none was given).
        captions: the caption written on each frame drawn (an animation's; not in
            :meth:`as_dict`).
    """

    path: Path
    frames: int
    width: int
    height: int
    seconds: float
    renderer: str = "mujoco"
    camera: Camera | None = None
    captions: tuple[str, ...] = ()

    def as_dict(self) -> dict[str, Any]:
        """JSON-able (the camera as ``{"elevation", "azimuth"}`` degrees)."""
        d: dict[str, Any] = {"path": str(self.path), "frames": self.frames, "width": self.width,
                             "height": self.height, "seconds": round(self.seconds, 3),
                             "renderer": self.renderer}
        if self.camera is not None:
            d["camera"] = {"elevation": self.camera.elevation, "azimuth": self.camera.azimuth}
        return d


@dataclass(frozen=True, eq=False)
class Frames:
    """N configurations of a scene (palm coordinates).

    Attributes:
        object_pose: ``(N, 4, 4)``.
        tip_pose: ``(N, m, 4, 4)`` pose of the link carrying each contact.
        configs: per finger, θ ``(N, dof)`` (None: not a chain).
        contact_frames: ``(N, m, 4, 4)`` C_f.
        velocities: ``(N, m, 3)`` arrows at the contact points, or None.
        times: ``(N,)`` times written on the frames, or None.
        residuals: ``(N,)`` closure residuals of trajectory samples, or None.
        active: ``(N, m)`` which contacts are drawn (a phased plan's lifted finger has none);
            None: all.
        captions: per frame, text written after its time (a phased plan's phase), or None.
    """

    object_pose: F
    tip_pose: F
    configs: list[F | None]
    contact_frames: F
    velocities: F | None = None
    times: F | None = None
    residuals: F | None = field(default=None)
    active: NDArray[np.bool_] | None = None
    captions: tuple[str, ...] | None = None

    def __len__(self) -> int:
        return int(self.object_pose.shape[0])


def _mujoco() -> Any:
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        import mujoco
    except ImportError:
        raise VizDependencyError("the 3-D renderer needs MuJoCo: pip install "
                                 "'dexkin[mujoco]'") from None
    return mujoco


def _check_size(width: int, height: int) -> tuple[int, int]:
    for name, v in (("width", width), ("height", height)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or not 16 <= v <= 8192:
            raise ArgumentError(f"{name} must be an integer number of pixels from 16 to 8192; "
                                f"got {v!r}")
    if width * height > MAX_PIXELS:
        raise ArgumentError(f"{width} x {height} pixels is more than {MAX_PIXELS}")
    return int(width), int(height)


class _Renderer:
    """The MuJoCo model, data and offscreen renderer of a scene."""

    def __init__(self, scene: Scene3D, frames: Frames, width: int, height: int,
                 camera: Camera | None, cones: bool) -> None:
        self.mj = mj = _mujoco()
        self.scene, self.frames, self.cones = scene, frames, cones
        self.poses = scene.geom_poses(frames.object_pose, frames.tip_pose, frames.configs,
                                      frames.contact_frames[..., :3, 3])
        self.skeletons = scene.skeletons(frames.configs)
        self.link_radius = link_radius(scene.grasp, 4 * scene.size)
        centre, radius = self._bounds()
        self.model = mj.MjModel.from_xml_string(scene.mjcf(width=width, height=height,
                                                           extent=radius))
        self.data = mj.MjData(self.model)
        try:
            self.renderer = mj.Renderer(self.model, height, width, max_geom=20000)
        except Exception as e:  # no OpenGL context (EGL missing, no display)
            raise VizDependencyError(
                f"MuJoCo could not open an offscreen OpenGL context (MUJOCO_GL="
                f"{os.environ.get('MUJOCO_GL')!r}): {e}; headless machines need EGL (libEGL, "
                "e.g. Mesa) or MUJOCO_GL=osmesa, set before mujoco is first imported") from None
        self.camera = mj.MjvCamera()
        self.camera.type = mj.mjtCamera.mjCAMERA_FREE
        fovy = math.radians(float(self.model.vis.global_.fovy))
        # the bounding sphere inside the narrower of the two angles of view
        half = min(0.5 * fovy, math.atan(math.tan(0.5 * fovy) * width / height))
        fit = radius / math.sin(half)
        if camera is None:  # the first view showing every fingertip (viz._view)
            el, az = choose_view(mj, self.model, self.data, scene, self.poses,
                                 frames.contact_frames, centre, fit, self.skeletons,
                                 self.link_radius)
            camera = Camera(elevation=el, azimuth=az)
        #: the camera used (the chosen default view, or the one given).
        self.view = camera
        look = centre if camera.lookat is None else np.asarray(camera.lookat, dtype=np.float64)
        self.camera.lookat[:] = look
        self.camera.distance = fit if camera.distance is None else camera.distance
        self.camera.azimuth = camera.azimuth + 180.0  # MuJoCo: the direction looked along
        self.camera.elevation = -camera.elevation
        self.width, self.height = width, height

    def _bounds(self) -> tuple[F, float]:
        """Centre and radius of a sphere holding every geom and capsule at every frame.

        The corners of each geom's box (:attr:`~dexkin.viz.scene3d.Geom3D.half_extents`,
        placed at every frame), the centre that of their bounding box.
        """
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)],
                         dtype=np.float64)
        pts = []
        for j, g in enumerate(self.scene.geoms):
            P = self.poses[:, j]  # (N, 4, 4)
            local = signs * g.half_extents  # (8, 3)
            pts.append((np.einsum("nij,cj->nci", P[:, :3, :3], local)
                        + P[:, None, :3, 3]).reshape(-1, 3))
        for s in self.skeletons:
            pts.append((s[..., None, :] + self.link_radius * signs).reshape(-1, 3))
        C = np.concatenate(pts) if pts else np.zeros((1, 3))
        centre = 0.5 * (C.min(axis=0) + C.max(axis=0))
        return centre, max(float(np.max(np.linalg.norm(C - centre, axis=1))), 1e-9)

    def draw(self, i: int) -> tuple[NDArray[np.uint8], list[tuple[float, float, str, str]]]:
        """The RGB image of frame i and its labels ``(x, y, text, colour)`` in pixels."""
        P = self.poses[i]
        # Static geoms of the world body: MuJoCo's kinematics leaves their frames alone, and
        # the scene update reads them from the data.
        self.data.geom_xpos[:] = P[:, :3, 3]
        self.data.geom_xmat[:] = P[:, :3, :3].reshape(-1, 9)
        r = self.renderer
        r.update_scene(self.data, camera=self.camera)
        scn = r.scene
        size = self.scene.size
        fr = self.frames
        for k in range(fr.contact_frames.shape[1]):
            if fr.active is not None and not fr.active[i, k]:
                continue
            C = fr.contact_frames[i, k]
            for a in range(3):
                self._arrow(scn, C[:3, 3], C[:3, 3] + FRAME_FRACTION * size * C[:3, a],
                            0.045 * size, _hex(AXIS_RGB[a]))
        if fr.velocities is not None:
            vmax = float(np.max(np.linalg.norm(fr.velocities, axis=-1), initial=0.0))
            if vmax > 0:
                for k, v in enumerate(fr.velocities[i]):
                    if fr.active is not None and not fr.active[i, k]:
                        continue
                    p = fr.contact_frames[i, k, :3, 3]
                    if np.linalg.norm(v) > 1e-3 * vmax:
                        self._arrow(scn, p, p + VELOCITY_FRACTION * size * v / vmax,
                                    0.05 * size, (0.07, 0.07, 0.07, 1.0))
        if self.cones:
            self._cones(scn, i)
        for s in self.skeletons:
            pts = s[i]
            for a, b in itertools.pairwise(pts):
                self._segment(scn, a, b, self.link_radius, (*LINK_RGB, 1.0))
        image = r.render().copy()
        return image, self._labels(i)

    def _add(self, scn: Any) -> Any | None:
        if scn.ngeom >= scn.maxgeom:
            return None
        g = scn.geoms[scn.ngeom]
        scn.ngeom += 1
        return g

    @staticmethod
    def _tag(g: Any, index: int) -> None:
        """A decoration's own segmentation id (mjv_initGeom leaves the model's geom 0's)."""
        g.segid = index
        g.objid = -1

    def _arrow(self, scn: Any, a: F, b: F, width: float,
               rgba: tuple[float, float, float, float]) -> None:
        g = self._add(scn)
        if g is None:
            return
        mj = self.mj
        mj.mjv_initGeom(g, mj.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3), np.eye(3).ravel(),
                        np.asarray(rgba, dtype=np.float32))
        mj.mjv_connector(g, mj.mjtGeom.mjGEOM_ARROW, width, np.asarray(a, dtype=np.float64),
                         np.asarray(b, dtype=np.float64))
        self._tag(g, scn.ngeom - 1)

    def _segment(self, scn: Any, a: F, b: F, radius: float,
                 rgba: tuple[float, float, float, float]) -> None:
        mj = self.mj
        kind = (mj.mjtGeom.mjGEOM_CAPSULE if np.linalg.norm(b - a) > 1e-12
                else mj.mjtGeom.mjGEOM_SPHERE)
        g = self._add(scn)
        if g is None:
            return
        mj.mjv_initGeom(g, kind, np.full(3, radius), np.asarray(a, dtype=np.float64),
                        np.eye(3).ravel(), np.asarray(rgba, dtype=np.float32))
        if kind == mj.mjtGeom.mjGEOM_CAPSULE:
            mj.mjv_connector(g, kind, radius, np.asarray(a, dtype=np.float64),
                             np.asarray(b, dtype=np.float64))
        self._tag(g, scn.ngeom - 1)

    def _cones(self, scn: Any, i: int) -> None:
        """Friction cones as fans of thin translucent capsules (MuJoCo has no cone geom).

        Apex at the contact, half-angle atan μ about the normal, opening out of the object (the
        forces' lines of action, drawn on the side where they are visible).
        """
        h = CONE_FRACTION * self.scene.size
        for k, c in enumerate(self.scene.grasp.contacts):
            fric = c.friction
            act = self.frames.active
            if fric is None or (act is not None and not act[i, k]):
                continue
            C = self.frames.contact_frames[i, k]
            p = C[:3, 3]
            mu = float(fric.mu)
            for d in friction_cone_rays(mu, 24) @ C[:3, :3].T:
                self._segment(scn, p, p + h * d, 0.012 * self.scene.size,
                              (0.95, 0.75, 0.1, 0.35))

    def project(self, points: ArrayLike) -> F:
        """``(p, 2)`` pixel coordinates (x right, y down) of palm points, after :meth:`draw`."""
        mj = self.mj
        scn = self.renderer.scene
        cam = mj.mjv_averageCamera(scn.camera[0], scn.camera[1])
        pos, fwd, up = (np.asarray(cam.pos, dtype=np.float64),
                        np.asarray(cam.forward, dtype=np.float64),
                        np.asarray(cam.up, dtype=np.float64))
        right = np.cross(fwd, up)
        d = np.asarray(points, dtype=np.float64).reshape(-1, 3) - pos
        x, y, z = d @ right, d @ up, d @ fwd
        near = float(cam.frustum_near)
        top, bottom = float(cam.frustum_top), float(cam.frustum_bottom)
        half_w = float(cam.frustum_width) or 0.5 * (self.width / self.height) * (top - bottom)
        xn = (near * x / z - float(cam.frustum_center)) / half_w
        yn = (near * y / z - 0.5 * (top + bottom)) / (0.5 * (top - bottom))
        return np.stack([(xn + 1) * 0.5 * self.width, (1 - yn) * 0.5 * self.height], axis=-1)

    def _labels(self, i: int) -> list[tuple[float, float, str, str]]:
        grasp = self.scene.grasp
        out = []
        for fi, fin in enumerate(grasp.fingers):
            ks = [k for k, c in enumerate(grasp.contacts) if c.finger == fin.name]
            if not ks:
                continue
            C = self.frames.contact_frames[i, ks[0]]  # beside the contact, out of the object
            p = C[:3, 3] - LABEL_FRACTION * self.scene.size * C[:3, 2]
            xy = self.project(p)[0]
            rgb = FINGER_RGB[fi % len(FINGER_RGB)]
            out.append((float(xy[0]), float(xy[1]), fin.name, _dark(rgb)))
        return out

    def segmentation(self, i: int) -> NDArray[np.int32]:
        """``(H, W)`` the geom id seen at each pixel of frame i (−1: background).

        Scene decorations (arrows, capsules) are not model geoms: they read as −1 too.
        """
        self.draw(i)
        r = self.renderer
        r.enable_segmentation_rendering()
        try:
            seg = r.render()
        finally:
            r.disable_segmentation_rendering()
        ids = seg[..., 0].astype(np.int32)
        objtype = seg[..., 1]
        ids[objtype != int(self.mj.mjtObj.mjOBJ_GEOM)] = -1
        return ids

    def close(self) -> None:
        self.renderer.close()


def _hex(colour: str) -> tuple[float, float, float, float]:
    c = colour.lstrip("#")
    return (int(c[0:2], 16) / 255, int(c[2:4], 16) / 255, int(c[4:6], 16) / 255, 1.0)


def _dark(rgb: tuple[float, float, float]) -> str:
    r, g, b = (int(255 * 0.55 * x) for x in rgb)
    return f"#{r:02x}{g:02x}{b:02x}"


# ---------------------------------------------------------------------------- frames
def frames_from_state(grasp: Grasp, state: GraspState,
                      velocities: ArrayLike | None = None) -> Frames:
    """The one-frame :class:`Frames` of an unbatched grasp state."""
    kin = grasp.kinematics(state)
    configs: list[F | None] = []
    for i, f in enumerate(grasp.fingers):
        configs.append(np.asarray(state.finger_configs[i], dtype=np.float64)[None]
                       if f.serial_chain is not None and f.num_joints else None)
    v = None if velocities is None else np.asarray(velocities, dtype=np.float64)[None]
    return Frames(np.asarray(state.object_pose)[None], np.asarray(kin.g_palm_link)[None],
                  configs, np.asarray(kin.g_palm_contact)[None], v)


def frames_from_trajectory(traj: Trajectory, grasp: Grasp, idx: ArrayLike,
                           velocities: bool = True) -> Frames:
    """The :class:`Frames` of samples ``idx`` of a trajectory."""
    ii = np.asarray(idx, dtype=np.int64)
    configs = finger_configs(grasp, traj.theta[ii])
    vel = material_velocity(traj, "object")[ii] if velocities and len(traj) > 1 else None
    return Frames(traj.object_pose[ii], traj.tip_pose[ii], configs,
                  contact_frames(traj, grasp)[ii], vel, traj.t[ii], traj.closure_residual[ii])


def render_scene(scene: Scene3D, frames: Frames, out: str | os.PathLike[str], *,
                 width: int = 1280, height: int = 960, camera: Camera | None = None,
                 fps: float = 20, labels: bool = True, cones: bool = False,
                 overwrite: bool = False,
                 progress: bool | Callable[[float], None] = False) -> RenderResult:
    """Render the frames of a scene to a still (PNG, SVG, PDF: the last frame) or an animation.

    Args:
        scene: :func:`~dexkin.viz.scene3d.build_scene`'s solids.
        frames: the configurations (:func:`frames_from_state`, :func:`frames_from_trajectory`).
        out: ``.png``, ``.svg``, ``.pdf`` (a still of the last frame), ``.gif`` or ``.mp4``.
        width: pixels (16 to 8192).
        height: pixels.
        camera: the view (default: the first view showing every fingertip's contact,
            :func:`dexkin.viz._view.choose_view`).
        fps: frames per second of an animation.
        labels: write the finger names.
        cones: draw friction cones.
        overwrite: replace an existing file.
        progress: True: a progress bar on stderr (tqdm if installed, else a counter); or a
            callback with the fraction done.

    Raises:
        ArgumentError: bad sizes, fps, suffix, an existing file without ``overwrite``.
        VizDependencyError: MuJoCo, Pillow (or imageio-ffmpeg for MP4) missing, or no OpenGL
            context.
    """
    t0 = time.perf_counter()
    path = check_output_path(out, overwrite=overwrite, suffixes=STILLS + ANIMATIONS)
    w, h = _check_size(width, height)
    if not (isinstance(fps, int | float) and math.isfinite(fps) and MIN_FPS <= fps <= MAX_FPS):
        raise ArgumentError(f"fps must be from {MIN_FPS:g} to {MAX_FPS:g}; got {fps!r}")
    suffix = path.suffix.lower()
    try:
        import PIL  # noqa: F401
    except ImportError:
        raise VizDependencyError("pictures need Pillow: pip install 'dexkin[viz]'") from None
    writer = Writer(path, float(fps), (w, h)) if suffix in ANIMATIONS else None
    idx = list(range(len(frames))) if writer is not None else [len(frames) - 1]
    tick = progress_callback(len(idx), progress)
    r = _Renderer(scene, frames, w, h, camera, cones)
    captions: list[str] = []
    try:
        with atomic_output(path, overwrite=overwrite) as tmp:
            if writer is not None:
                writer.tmp = tmp
            for n, i in enumerate(idx):
                image, labs = r.draw(i)
                labs = labs if labels else []
                caption = None
                if frames.times is not None and writer is not None:
                    caption = f"t = {frames.times[i]:.3f}"
                    if frames.captions is not None:
                        caption += f"  {frames.captions[i]}"
                    captions.append(caption)
                if suffix in (".svg", ".pdf"):
                    vector_still(image, labs, tmp, suffix[1:])
                else:
                    im = annotate(image, labs, caption)
                    if writer is None:
                        im.save(tmp, format="PNG")
                    else:
                        writer.add(im)
                tick(n + 1)
            if writer is not None:
                writer.finish()
    finally:
        r.close()
    return RenderResult(path, len(idx), w, h, time.perf_counter() - t0, camera=r.view,
                        captions=tuple(captions))


def render_images(scene: Scene3D, frames: Frames, *, width: int = 640, height: int = 480,
                  camera: Camera | None = None, labels: bool = False,
                  segmentation: bool = False) -> list[NDArray[Any]]:
    """The raw images (``(H, W, 3)`` uint8, or ``(H, W)`` geom ids with ``segmentation``)."""
    w, h = _check_size(width, height)
    r = _Renderer(scene, frames, w, h, camera, False)
    try:
        out: list[NDArray[Any]] = []
        for i in range(len(frames)):
            if segmentation:
                out.append(r.segmentation(i))
            else:
                image, labs = r.draw(i)
                out.append(np.asarray(annotate(image, labs, None)) if labels else image)
        return out
    finally:
        r.close()


def render_grasp_image(grasp: Grasp, state: GraspState, out: str | os.PathLike[str], *,
                       velocities: ArrayLike | None = None, goal_pose: ArrayLike | None = None,
                       **options: Any) -> RenderResult:
    """A still of one grasp state (PNG, SVG or PDF); ``options`` those of :func:`render_scene`."""
    frames = frames_from_state(grasp, state, velocities)
    scene = build_scene(grasp, object_points=_local(frames.object_pose, frames.contact_frames),
                        finger_points=_finger_local(frames), goal_pose=goal_pose)
    return render_scene(scene, frames, out, **options)


def _local(g_po: F, frames: F) -> F:
    from dexkin.lie import se3
    from dexkin.viz.geometry import transform

    return transform(se3.inverse(g_po)[:, None], frames[..., :3, 3]).reshape(-1, 3)


def _finger_local(frames: Frames) -> list[F]:
    from dexkin.lie import se3
    from dexkin.viz.geometry import transform

    m = frames.tip_pose.shape[1]
    return [transform(se3.inverse(frames.tip_pose[:, k]), frames.contact_frames[:, k, :3, 3])
            for k in range(m)]


def render_trajectory_3d(traj: Trajectory | str | os.PathLike[str],
                         out: str | os.PathLike[str], *, grasp: Grasp,
                         goal_pose: ArrayLike | None = None, max_frames: int = 120,
                         velocities: bool = True, sample: int = -1,
                         **options: Any) -> RenderResult:
    """Render a trajectory (or plan) with its grasp: an animation, or a still of its last sample.

    Args:
        traj: the trajectory, or a trajectory / plan file.
        out: see :func:`render_scene`.
        grasp: the grasp that made it (:func:`dexkin.app.render.trajectory_grasp` rebuilds it
            from a file).
        goal_pose: ``(4, 4)`` a plan's goal g_po, drawn as a ghost.
        max_frames: at most this many samples, evenly spaced, first and last included.
        velocities: draw the object's velocity at the contacts.
        sample: the sample a still shows (default the last; ``0`` the start, e.g. beside a
            plan's goal ghost).
        options: those of :func:`render_scene` (``width``, ``height``, ``camera``, ``fps``, …).
    """
    tr = as_trajectory(traj)
    g = resolve_grasp(tr, grasp)
    if g is None:
        raise ArgumentError("the 3-D renderer needs the grasp of the trajectory")
    if isinstance(max_frames, bool) or not isinstance(max_frames, int) or \
            not 1 <= max_frames <= MAX_FRAMES:
        raise ArgumentError(f"max_frames must be an integer from 1 to {MAX_FRAMES}; got "
                            f"{max_frames!r}")
    idx = frame_indices(len(tr), max_frames)
    still = Path(out).suffix.lower() in STILLS
    if still:
        if isinstance(sample, bool) or not isinstance(sample, int) or \
                not -len(tr) <= sample < len(tr):
            raise ArgumentError(f"sample must be an index of the trajectory's {len(tr)} "
                                f"samples; got {sample!r}")
        idx = np.array([sample % len(tr)])
    frames = frames_from_trajectory(tr, g, idx, velocities)
    # patches cover the contacts of the frames drawn (a still: the last; else every sample)
    everything = frames if still else frames_from_trajectory(tr, g, np.arange(len(tr)), False)
    scene = build_scene(g, object_points=_local(everything.object_pose,
                                                everything.contact_frames),
                        finger_points=_finger_local(everything), goal_pose=goal_pose)
    return render_scene(scene, frames, out, **options)
