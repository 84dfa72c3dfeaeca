"""The depth-correct MuJoCo renderer: shipped examples rendered and checked pixel by pixel.

The checks read MuJoCo's own segmentation (the geom seen at each pixel) of the same camera, so
that "the object is visible" does not depend on shading.  MuJoCo and an offscreen OpenGL context
(EGL) are required, not optional: the test extra installs MuJoCo, and a machine without EGL
fails here with the renderer's message (``VizDependencyError: MuJoCo could not open an
offscreen OpenGL context ...``) instead of skipping the pictures the docs show.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from dexkin.app import build_scenario
from dexkin.cli import app
from dexkin.exceptions import ArgumentError, VizDependencyError
from dexkin.io import load_scenario
from dexkin.trajectory import SimulationOptions, simulate
from dexkin.viz.render3d import (
    Camera,
    _finger_local,
    _local,
    frames_from_state,
    frames_from_trajectory,
    render_grasp_image,
    render_images,
    render_trajectory_3d,
)
from dexkin.viz.scene3d import MOVING_PLANE_ALPHA, build_scene

EXAMPLES = Path(__file__).parents[2] / "examples"
#: The shipped examples of the issue: free fingertips on a ball, a URDF hand with its palm, a
#: ball between a table and a flat finger, the egg mesh in a URDF hand.
SHIPPED = ("paper_section3", "hand_four_finger_ellipsoid", "plan_flat_finger",
           "hand_three_finger_egg")
W, H = 160, 120


@functools.cache
def _built(name: str):
    return build_scenario(load_scenario(EXAMPLES / f"{name}.yaml"))


def _scene(name: str, goal_pose=None):
    b = _built(name)
    fr = frames_from_state(b.grasp, b.state)
    sc = build_scene(b.grasp, object_points=_local(fr.object_pose, fr.contact_frames),
                     finger_points=_finger_local(fr), goal_pose=goal_pose)
    return b, sc, fr


def _rgb_and_ids(scene, frames, camera=None):
    """The image and the segmentation of frame 0, from one renderer."""
    from dexkin.viz.render3d import _Renderer

    r = _Renderer(scene, frames, W, H, camera or Camera(), False)
    try:
        return r.draw(0)[0], r.segmentation(0)
    finally:
        r.close()


def _ids(scene, role: str) -> list[int]:
    return [j for j, g in enumerate(scene.geoms) if g.role == role]


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_examples_are_framed_and_visible(name: str) -> None:
    _, sc, fr = _scene(name)
    rgb, seg = _rgb_and_ids(sc, fr)
    on_object = np.isin(seg, _ids(sc, "object"))
    assert 0.01 < on_object.mean() < 0.6, on_object.mean()
    # nothing cut off: the border rows and columns are background (no geom, white sky)
    border = np.concatenate([seg[0], seg[-1], seg[:, 0], seg[:, -1]])
    assert np.all(border == -1), np.unique(border)
    edge = np.concatenate([rgb[0], rgb[-1], rgb[:, 0], rgb[:, -1]])
    assert np.all(edge >= 250), edge.min()
    assert np.isin(seg, _ids(sc, "finger")).mean() > 0.002
    if name == "hand_four_finger_ellipsoid":  # the URDF's box palm is drawn
        palm = _ids(sc, "palm")
        assert palm and all(sc.geoms[j].carrier[2] == "palm" for j in palm)
        assert np.isin(seg, palm).mean() > 0.005




def test_ball_visible_under_a_flat_finger() -> None:
    """The issue's complaint: the finger's plane hid the ball.  Patches are finite now."""
    _, sc, fr = _scene("plan_flat_finger")
    planes = [g for g in sc.geoms if 'type="box"' in g.shape]
    assert len(planes) == 2 and all(g.radius < 4 * sc.size for g in planes)
    for cam in (Camera(), Camera(elevation=-10.0, azimuth=30.0)):  # seen directly
        seg = render_images(sc, fr, width=W, height=H, camera=cam, segmentation=True)[0]
        assert np.isin(seg, _ids(sc, "object")).mean() > 0.01, cam
    # from high above, through the moving finger's translucent plane: the picture with the
    # ball differs from the one with the ball made invisible
    assert [g.rgba[3] for g in planes] == [1.0, MOVING_PLANE_ALPHA]  # the table is opaque
    hidden = dataclasses.replace(sc, geoms=tuple(
        dataclasses.replace(g, rgba=(*g.rgba[:3], 0.0)) if g.role == "object" else g
        for g in sc.geoms))
    top = Camera(elevation=60.0)
    a, seg = _rgb_and_ids(sc, fr, top)
    assert not np.isin(seg, _ids(sc, "object")).any()  # the plane is in front everywhere
    a, b = a.astype(int), render_images(hidden, fr, width=W, height=H, camera=top)[0].astype(int)
    assert (np.abs(a - b).sum(axis=-1) > 40).mean() > 0.01


def test_projection_matches_the_rasterised_geoms() -> None:
    """Label positions use the camera's matrices: the projected centre of each sphere lands on
    that sphere in MuJoCo's own segmentation."""
    from dexkin.viz.render3d import _Renderer

    _, sc, fr = _scene("paper_section3")
    r = _Renderer(sc, fr, W, H, Camera(), False)
    try:
        seg = r.segmentation(0)
        P = sc.geom_poses(fr.object_pose, fr.tip_pose, fr.configs,
                          fr.contact_frames[..., :3, 3])[0]
        xy = r.project(P[:, :3, 3])
    finally:
        r.close()
    for j, (x, y) in enumerate(xy):
        assert 0 <= x < W and 0 <= y < H
        assert seg[int(y), int(x)] == j, (j, x, y)


def test_trajectory_frames_differ_and_goal_ghost_is_drawn() -> None:
    b = _built("paper_section3")
    traj = simulate(b.grasp, b.state, "dextrous", [0, 0, 0.3, 0, 0, 0.5, 0.2, 0.1, -0.1, 0.2],
                    1.0, options=SimulationOptions(steps=6))
    fr = frames_from_trajectory(traj, b.grasp, [0, len(traj) - 1])
    sc = build_scene(b.grasp, goal_pose=traj.object_pose[-1])
    rgb = render_images(sc, fr, width=W, height=H)
    assert (np.abs(rgb[0].astype(int) - rgb[1].astype(int)).sum(-1) > 30).mean() > 0.005
    goal = _ids(sc, "goal")
    assert len(goal) == 1 and sc.geoms[goal[0]].rgba[3] < 1
    seg = render_images(sc, fr, width=W, height=H, segmentation=True)[0]
    assert np.isin(seg, goal).any()  # the ghost at the final pose shows beside the start pose


def test_files(tmp_path: Path) -> None:
    from PIL import Image

    b = _built("paper_section3")
    traj = simulate(b.grasp, b.state, "dextrous", [0, 0, 0.3, 0, 0, 0.5, 0.2, 0.1, -0.1, 0.2],
                    1.0, options=SimulationOptions(steps=4))
    r = render_grasp_image(b.grasp, b.state, tmp_path / "g.png", width=W, height=H)
    with Image.open(r.path) as im:
        assert im.size == (W, H) and r.frames == 1
    r = render_trajectory_3d(traj, tmp_path / "t.gif", grasp=b.grasp, width=W, height=H)
    with Image.open(r.path) as im:
        assert im.n_frames == len(traj) == r.frames and im.size == (W, H)
    with pytest.raises(ArgumentError, match="exists"):
        render_grasp_image(b.grasp, b.state, tmp_path / "g.png", width=W, height=H)
    with pytest.raises(ArgumentError, match="width"):
        render_grasp_image(b.grasp, b.state, tmp_path / "h.png", width=3, height=H)


@pytest.mark.slow
def test_vector_and_video_files(tmp_path: Path) -> None:
    b = _built("paper_section3")
    traj = simulate(b.grasp, b.state, "dextrous", [0, 0, 0.3, 0, 0, 0.5, 0.2, 0.1, -0.1, 0.2],
                    1.0, options=SimulationOptions(steps=4))
    for suffix in (".svg", ".pdf"):
        r = render_grasp_image(b.grasp, b.state, tmp_path / f"g{suffix}", width=W, height=H)
        head = r.path.read_bytes()[:5000]
        assert (b"<svg" in head and b"<image" in r.path.read_bytes()) if suffix == ".svg" \
            else head.startswith(b"%PDF")
    pytest.importorskip("imageio_ffmpeg", reason="the video extra is not installed")
    r = render_trajectory_3d(traj, tmp_path / "t.mp4", grasp=b.grasp, width=W, height=H,
                             max_frames=3)
    assert r.frames == 3 and r.path.stat().st_size > 1000


def test_mp4_without_imageio_ffmpeg(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    b = _built("paper_section3")
    traj = simulate(b.grasp, b.state, "dextrous", [0, 0, 0.3, 0, 0, 0.5, 0.2, 0.1, -0.1, 0.2],
                    1.0, options=SimulationOptions(steps=2))
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    with pytest.raises(VizDependencyError, match="imageio-ffmpeg"):
        render_trajectory_3d(traj, tmp_path / "t.mp4", grasp=b.grasp, width=W, height=H)
    assert list(tmp_path.iterdir()) == []


def test_cli_render_json_and_renderer(tmp_path: Path) -> None:
    runner = CliRunner()
    traj = tmp_path / "roll.npz"
    r = runner.invoke(app, ["simulate", str(EXAMPLES / "paper_section3.yaml"), "--object-twist",
                            "0,1,0,0,0,-1", "--duration", "0.1", "--steps", "3", "--out",
                            str(traj)])
    assert r.exit_code == 0, r.stderr
    png = tmp_path / "a.png"
    r = runner.invoke(app, ["render", str(traj), "--out", str(png), "--width", "96", "--height",
                            "64", "--json"])
    assert r.exit_code == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["renderer"] == "mujoco" and d["path"] == str(png) and d["frames"] == 1
    assert (d["width"], d["height"]) == (96, 64) and d["seconds"] > 0
    gif = tmp_path / "a.gif"
    r = runner.invoke(app, ["render", str(traj), "--out", str(gif), "--renderer", "matplotlib",
                            "--max-frames", "2"])
    assert r.exit_code == 0 and r.stdout == f"wrote {gif}\n", r.stderr
    r = runner.invoke(app, ["render", str(traj), "--out", str(tmp_path / "b.png"),
                            "--renderer", "povray"])
    assert r.exit_code == 2 and "--renderer" in r.stderr
    cam = d["camera"]  # the default camera chosen: the paper's two fingertips show from it
    assert set(cam) == {"elevation", "azimuth"}
    # a progress bar of the frames on stderr with --progress (not a terminal here), none with
    # --quiet (nor by default, stderr not being a terminal)
    for flag, shown in (("--progress", True), ("--quiet", False), (None, False)):
        out = tmp_path / f"p{flag}.gif"
        r = runner.invoke(app, ["render", str(traj), "--out", str(out), "--width", "48",
                                "--height", "32", *([flag] if flag else [])])
        assert r.exit_code == 0, r.stderr
        assert ("4/4" in r.stderr) is shown, (flag, r.stderr)  # the 3 steps' 4 samples
        assert r.stdout == f"wrote {out}\n"


def test_no_opengl_context_is_one_clear_error(tmp_path: Path,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    import mujoco

    def no_context(*args, **kwargs):
        raise mujoco.FatalError("gladLoadGL error")

    monkeypatch.setattr(mujoco, "Renderer", no_context)
    b = _built("paper_section3")
    with pytest.raises(VizDependencyError, match=r"offscreen OpenGL context.*EGL"):
        render_grasp_image(b.grasp, b.state, tmp_path / "g.png", width=W, height=H)
    assert list(tmp_path.iterdir()) == []


def test_labels_are_moved_apart() -> None:
    """Overlapping finger labels (the shadow hand's lf rf mf ff at the top) are moved by whole
    lines until no two boxes overlap; labels that do not overlap stay where they were."""
    from dexkin.viz._render_output import separate

    rng = np.random.default_rng(3)
    line, height = 12.0, 240.0
    boxes = [(float(x), float(y), 30.0) for x, y in zip(rng.uniform(100, 130, 6),
                                                         rng.uniform(40, 60, 6), strict=True)]
    placed = separate(boxes, line, height)
    for i, (x, y) in enumerate(placed):
        assert x == boxes[i][0] and line <= y <= height
        assert (y - boxes[i][1]) / line == pytest.approx(round((y - boxes[i][1]) / line))
        for j in range(i):
            xj, yj = placed[j]
            assert not (x < xj + 30 and xj < x + 30 and abs(y - yj) < line), (i, j)
    apart = [(10.0, 50.0, 30.0), (60.0, 50.0, 30.0), (10.0, 80.0, 30.0)]
    assert separate(apart, line, height) == [(x, y) for x, y, _ in apart]
