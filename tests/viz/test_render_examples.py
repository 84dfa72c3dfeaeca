"""Every shipped example scenario rendered by MuJoCo's renderer at 160 × 120 and checked.

For each ``examples/*.yaml`` (all have a 3-D scene) with the default camera: the object covers a
reasonable fraction of the frame (MuJoCo's segmentation, and those pixels have the object's
colour), nothing is cut at the border (the corners of every solid's box, projected with the
camera's own matrices, lie inside the frame, and the border pixels are background), and every
contact with a fingertip solid shows (the rendered depth at its pixel is not in front of it:
the default view is chosen for that by casting rays, and this checks it with the rasteriser).
Trajectories and plans: their frames differ over time and the object shows in every frame.

A few examples of distinct kinds (point contacts, a URDF hand with its palm, planes) and the
README's roll run by default (tests/viz/test_render3d.py renders the egg mesh hand too); the rest
and the plans are ``slow``.
"""

from __future__ import annotations

import functools
import itertools
from pathlib import Path

import numpy as np
import pytest

from dexkin.app import build_scenario
from dexkin.io import load_scenario
from dexkin.viz._view import probes
from dexkin.viz.render3d import _finger_local, _local, _Renderer, frames_from_state
from dexkin.viz.scene import OBJECT_RGB
from dexkin.viz.scene3d import build_scene

EXAMPLES = Path(__file__).parents[2] / "examples"
W, H = 160, 120
ALL = sorted(p.stem for p in EXAMPLES.glob("*.yaml"))
FAST = ("classic_point_contacts", "hand_four_finger_ellipsoid", "plan_flat_finger")
#: Fingertips that no view tried shows (the thumb under the object, behind its own links).
HIDDEN = {"hand_four_finger_cylinder": ["thumb"], "hand_shadow_like_ellipsoid": ["th"]}
SIGNS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)


@functools.cache
def _built(name: str):
    return build_scenario(load_scenario(EXAMPLES / f"{name}.yaml"))


def _corners(r: _Renderer, i: int) -> np.ndarray:
    """``(p, 3)`` the corners of every geom's box and of every capsule's at frame i."""
    out = [P[:3, :3] @ (SIGNS * g.half_extents).T + P[:3, 3:4]
           for g, P in zip(r.scene.geoms, r.poses[i], strict=True)]
    out += [(s[i][:, None, :] + r.link_radius * SIGNS).reshape(-1, 3).T for s in r.skeletons]
    return np.concatenate(out, axis=1).T


def _depth(r: _Renderer, i: int) -> np.ndarray:
    """``(H, W)`` the rendered depth along the view axis of frame i: the solids and the
    capsules of chains without link geometry, not the arrows."""
    P = r.poses[i]
    r.data.geom_xpos[:] = P[:, :3, 3]
    r.data.geom_xmat[:] = P[:, :3, :3].reshape(-1, 9)
    r.renderer.update_scene(r.data, camera=r.camera)
    for s in r.skeletons:
        for a, b in itertools.pairwise(s[i]):
            r._segment(r.renderer.scene, a, b, r.link_radius, (0.5, 0.5, 0.5, 1.0))
    r.renderer.enable_depth_rendering()
    try:
        return r.renderer.render().copy()
    finally:
        r.renderer.disable_depth_rendering()


def hidden_fingertips(r: _Renderer, i: int, seg: np.ndarray, depth: np.ndarray) -> list[str]:
    """The fingers of the contacts whose fingertip does not show at frame i.

    A fingertip shows when, at the projection of a point inside it (:func:`probes`: halfway
    from the contact to the centre) or a pixel beside it, the segmentation is a solid of that
    finger — or, for a chain drawn as capsules (not geoms: background in the segmentation), a
    surface within twice the fingertip's size of that point's depth.
    """
    sc = r.scene
    tips, _, radius, own, chain = probes(sc, r.frames.contact_frames[i:i + 1],
                                         sc.skeleton_chains)
    cam = r.mj.mjv_averageCamera(r.renderer.scene.camera[0], r.renderer.scene.camera[1])
    eye, fwd = np.asarray(cam.pos), np.asarray(cam.forward)
    ks = sorted(g.carrier[1] for g in sc.geoms if g.carrier[0] == "contact" and g.follow is None)
    names = [sc.grasp.contacts[k].finger for k in ks]  # the order of probes
    out = []
    for q, p in enumerate(tips[0]):
        x, y = r.project(p)[0].astype(int)
        near = np.s_[max(y - 1, 0):y + 2, max(x - 1, 0):x + 2]
        ids = set(seg[near].ravel().tolist())
        capsule = chain[q] >= 0 and -1 in ids and bool(
            np.any(np.abs(depth[near] - (p - eye) @ fwd) <= 2 * radius[q]))
        if not (ids & own[q] or capsule):
            out.append(names[q])
    return out


def check_frame(r: _Renderer, i: int, hidden: list[str] | None = None) -> np.ndarray:
    """The checks of one frame (module docstring); returns its RGB image.

    ``hidden``: None, every fingertip must show; else the hidden ones are appended to it.
    """
    sc = r.scene
    depth = _depth(r, i)
    rgb, _ = r.draw(i)
    seg = r.segmentation(i)
    assert rgb.shape == (H, W, 3)
    obj = np.isin(seg, [j for j, g in enumerate(sc.geoms) if g.role == "object"])
    if sc.grasp.object_surface is not None:
        assert 0.003 < obj.mean() < 0.7, obj.mean()  # a 2.5 cm ball in a hand: 0.4 %
        # the object's pixels are its (shaded, checkered) colour: blue over red
        px = rgb[obj].astype(float)
        blue = px[:, 2] > px[:, 0] + 0.25 * 255 * (OBJECT_RGB[2] - OBJECT_RGB[0])
        assert blue.mean() > 0.9, blue.mean()
    # nothing cut at the border: every solid's box projects inside, the border is background
    xy = r.project(_corners(r, i))
    assert np.all((xy >= 0) & (xy <= [W, H])), (xy.min(axis=0), xy.max(axis=0))
    border = np.concatenate([seg[0], seg[-1], seg[:, 0], seg[:, -1]])
    assert np.all(border == -1), np.unique(border)
    out = hidden_fingertips(r, i, seg, depth)
    if hidden is None:
        assert out == []
    else:
        hidden.extend(out)
    return rgb


def _renderer(name: str) -> _Renderer:
    b = _built(name)
    fr = frames_from_state(b.grasp, b.state)
    sc = build_scene(b.grasp, object_points=_local(fr.object_pose, fr.contact_frames),
                     finger_points=_finger_local(fr))
    return _Renderer(sc, fr, W, H, None, False)


@pytest.mark.parametrize("name", [n if n in FAST else pytest.param(n, marks=pytest.mark.slow)
                                  for n in ALL])
def test_example_is_framed_and_every_fingertip_shows(name: str) -> None:
    r = _renderer(name)
    try:
        hidden: list[str] = []
        check_frame(r, 0, hidden)
        assert hidden == HIDDEN.get(name, []), hidden
    finally:
        r.close()


def test_the_default_view_unless_a_fingertip_hides() -> None:
    """The issue's picture: from matplotlib's default view the four-finger hand's thumb is
    hidden behind the ellipsoid (the rasteriser says so), and the chosen view shows it; a scene
    whose fingertips all show from the default view keeps it."""
    from dexkin.viz._view import DEFAULT_VIEW
    from dexkin.viz.render3d import Camera

    r = _renderer("paper_section3")
    try:
        assert (r.view.elevation, r.view.azimuth) == DEFAULT_VIEW
    finally:
        r.close()
    b = _built("hand_four_finger_ellipsoid")
    fr = frames_from_state(b.grasp, b.state)
    sc = build_scene(b.grasp, object_points=_local(fr.object_pose, fr.contact_frames),
                     finger_points=_finger_local(fr))
    for camera, hidden in ((Camera(*DEFAULT_VIEW), ["thumb"]), (None, [])):
        r = _Renderer(sc, fr, W, H, camera, False)
        try:
            depth = _depth(r, 0)
            assert hidden_fingertips(r, 0, r.segmentation(0), depth) == hidden, camera
        finally:
            r.close()


def _trajectory_renderer(traj, grasp, goal_pose=None, frames: int = 4) -> _Renderer:
    from dexkin.viz.animation import frame_indices
    from dexkin.viz.render3d import frames_from_trajectory

    idx = frame_indices(len(traj), frames)
    fr = frames_from_trajectory(traj, grasp, idx)
    every = frames_from_trajectory(traj, grasp, np.arange(len(traj)), False)
    sc = build_scene(grasp, object_points=_local(every.object_pose, every.contact_frames),
                     finger_points=_finger_local(every), goal_pose=goal_pose)
    return _Renderer(sc, fr, W, H, None, False)


def check_animation(r: _Renderer) -> None:
    """Every frame passes :func:`check_frame` and each differs from the one before.

    A moving hand may hide one fingertip in one frame from every view tried (the shipped
    three-finger plan does): at most one fingertip of one frame is hidden.
    """
    hidden: list[str] = []
    images = [check_frame(r, i, hidden).astype(int) for i in range(len(r.frames))]
    assert len(hidden) <= 1, hidden
    for a, b in itertools.pairwise(images):
        assert (np.abs(a - b).sum(axis=-1) > 30).mean() > 0.002


def test_readme_roll_is_framed_and_moves() -> None:
    """README's ``dexkin simulate examples/paper_section3.yaml --object-twist 0,1,0,0,0,-1
    --duration 0.5 --steps 20`` (the trajectory ``dexkin render roll.npz`` draws)."""
    from dexkin.trajectory import SimulationOptions, simulate

    b = _built("paper_section3")
    traj = simulate(b.grasp, b.state, "object", [0, 1, 0, 0, 0, -1], 0.5,
                    options=SimulationOptions(steps=20))
    r = _trajectory_renderer(traj, b.grasp)
    try:
        check_animation(r)
    finally:
        r.close()


@pytest.mark.slow
@pytest.mark.parametrize(("scenario", "goal"), [("plan_flat_finger", "plan_flat_finger"),
                                                ("hand_three_finger_rolling",
                                                 "three_finger_rolling")])
def test_shipped_plans_are_framed_and_move(scenario: str, goal: str, tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from dexkin.app.render import plan_goal_pose, trajectory_grasp
    from dexkin.cli import app
    from dexkin.viz._trajectory import as_trajectory

    out = tmp_path / "plan.npz"
    res = CliRunner().invoke(app, ["plan", str(EXAMPLES / f"{scenario}.yaml"), "--goal",
                                   str(EXAMPLES / "goals" / f"{goal}.yaml"), "--out", str(out)])
    assert res.exit_code == 0, res.stderr
    traj = as_trajectory(out)
    goal_pose = plan_goal_pose(traj)
    r = _trajectory_renderer(traj, trajectory_grasp(traj), goal_pose)
    try:
        assert [g.role for g in r.scene.geoms].count("goal") == 1
        check_animation(r)
    finally:
        r.close()
