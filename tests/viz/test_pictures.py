"""Pictures: every figure function and the renderer produce images that are not blank."""

from __future__ import annotations

import dataclasses
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from helpers import two_fingertip_ball

pytest.importorskip("matplotlib")
Image = pytest.importorskip("PIL.Image")

from dexkin.app import build_scenario  # noqa: E402
from dexkin.exceptions import DexkinError, ShapeError  # noqa: E402
from dexkin.grasp import Grasp, SurfaceContact  # noqa: E402
from dexkin.io import load_scenario  # noqa: E402
from dexkin.surfaces import Plane, Sphere  # noqa: E402
from dexkin.trajectory import SimulationOptions, Trajectory, simulate  # noqa: E402
from dexkin.viz import (  # noqa: E402
    draw_grasp,
    plot_grasp,
    plot_time_series,
    plot_traces,
    render_trajectory,
    save_figure,
)
from dexkin.viz._backend import new_figure  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


def assert_not_blank(path: Path, *, min_colours: int = 20, min_ink: float = 0.02) -> None:
    """The image has many colours and a fair share of pixels differs from the background."""
    with Image.open(path) as im:
        a = np.asarray(im.convert("RGB")).reshape(-1, 3)
    colours, counts = np.unique(a, axis=0, return_counts=True)
    assert len(colours) >= min_colours, f"{path.name}: only {len(colours)} colours"
    background = colours[np.argmax(counts)]
    ink = float(np.mean(np.any(a != background, axis=-1)))
    assert ink >= min_ink, f"{path.name}: {ink:.1%} of the pixels differ from the background"


@pytest.fixture(scope="module")
def rolled():
    g, st = two_fingertip_ball()
    V = np.array([0.1, -0.3, 0.2, 0.5, -0.4, 0.8, 0.3, -0.2, -0.1, 0.4])
    return g, simulate(g, st, "dextrous", V, 0.5, options=SimulationOptions(steps=10))


@pytest.fixture(scope="module")
def paper_trajectory():
    """A trajectory of the paper's Section 3 grasp carrying its scenario, as the CLI stores it."""
    text = (EXAMPLES / "paper_section3.yaml").read_text()
    built = build_scenario(load_scenario(EXAMPLES / "paper_section3.yaml"))
    V = np.array([0, 0, 0.1, 0, 0, 0.5, 0.2, 0.1, -0.1, 0.2])
    tr = simulate(built.grasp, built.state, "dextrous", V, 0.6,
                  options=SimulationOptions(steps=6))
    return dataclasses.replace(tr, metadata={**tr.metadata, "scenario_yaml": text})


# ---------------------------------------------------------------------------- figures
@pytest.mark.parametrize("name", ["paper_section3", "three_finger_sphere",
                                  "classic_point_contacts"])
def test_plot_grasp_draws_every_shipped_kind_of_grasp(name, tmp_path) -> None:
    built = build_scenario(load_scenario(EXAMPLES / f"{name}.yaml"))
    out = save_figure(plot_grasp(built.grasp, built.state), tmp_path / f"{name}.png")
    assert_not_blank(out)


def test_draw_grasp_into_a_users_axes_with_velocity_arrows(tmp_path) -> None:
    g, st = two_fingertip_ball()
    fig = new_figure((4, 4), 80)
    ax = fig.add_subplot(projection="3d")
    v = np.array([[0.0, 0.0, 1.0], [0.5, 0.0, 0.0]])
    assert draw_grasp(ax, g, st, velocities=v, frame_scale=0.3) is ax
    out = save_figure(fig, tmp_path / "grasp.png")
    assert_not_blank(out)
    lo, hi = ax.get_xlim()
    assert lo <= -1.0 and hi >= 1.2  # the ball and both fingertips are inside the view


def test_a_plane_is_drawn_over_a_window_around_the_contact(tmp_path) -> None:
    """A ball on a table: the table's plane (unbounded) is sampled around the contact."""
    from dexkin.contact import ContactPair
    from dexkin.fingers import SerialChain

    g = Grasp([SerialChain([], name="table")],
              [SurfaceContact("table", "pure_rolling", Plane())], object_surface=Sphere(0.5))
    eta = np.array([[0.4, 0.0, 3.0, -2.0, 0.0]])
    st = g.state(ContactPair(Sphere(0.5), Plane()).g_fo(eta[0]), [np.zeros(0)], eta=eta)
    fig = new_figure((4, 4), 80)
    ax = fig.add_subplot(projection="3d")
    draw_grasp(ax, g, st)
    assert_not_blank(save_figure(fig, tmp_path / "table.png"))
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert x0 < 3.0 < x1 and y0 < -2.0 < y1 and x1 - x0 < 6  # centred on the contact


def test_draw_grasp_rejects_bad_input() -> None:
    g, st = two_fingertip_ball()
    fig = new_figure((3, 3), 50)
    with pytest.raises(DexkinError, match=r"needs a matplotlib 3-D axes.*got Axes"):
        draw_grasp(fig.add_subplot(), g, st)
    ax = fig.add_subplot(projection="3d")
    with pytest.raises(ShapeError, match=r"velocities must be a finite \(2, 3\) array.*\(3,\)"):
        draw_grasp(ax, g, st, velocities=[1.0, 0.0, 0.0])
    batched = dataclasses.replace(st, object_pose=np.broadcast_to(st.object_pose, (2, 4, 4)))
    with pytest.raises(ShapeError, match=r"draws one state; got a state with batch shape \(2,\)"):
        draw_grasp(ax, g, batched)


def test_plot_traces_with_and_without_the_grasp(rolled, tmp_path) -> None:
    g, tr = rolled
    fig = plot_traces(g, tr)
    assert len(fig.axes) == 3  # the object and two fingertips
    assert_not_blank(save_figure(fig, tmp_path / "traces.png"))
    assert_not_blank(save_figure(plot_traces(None, tr), tmp_path / "bare.png"))


def test_plot_traces_puts_the_traces_in_the_bodies_frames(rolled) -> None:
    """The drawn object trace is g_po⁻¹ p: on the unit sphere; the finger traces on r = 0.2."""
    g, tr = rolled
    fig = plot_traces(g, tr)
    for ax, radius in zip(fig.axes, (1.0, 0.2, 0.2), strict=True):
        lines = [ln for ln in ax.get_lines() if len(ln.get_data_3d()[0]) == len(tr)]
        assert lines
        for ln in lines:
            xyz = np.array(ln.get_data_3d(), dtype=float).T
            xyz = xyz[np.all(np.isfinite(xyz), axis=1)]
            assert np.allclose(np.linalg.norm(xyz, axis=1), radius)


def test_plot_time_series(rolled, tmp_path) -> None:
    _, tr = rolled
    fig = plot_time_series(tr, quality={"margin": np.linspace(1, 0.5, len(tr))})
    titles = [ax.get_title() for ax in fig.axes if ax.get_visible()]
    assert titles[:2] == ["object position", "object rotation vector log R_po"]
    assert "closure residual" in titles and "margin" in titles
    assert sum(t.startswith("η, contact") for t in titles) == 2
    assert_not_blank(save_figure(fig, tmp_path / "series.png"))
    with pytest.raises(ShapeError, match=rf"quality 'quality' must have one value per sample, "
                                         rf"shape \({len(tr)},\); got shape \(3,\)"):
        plot_time_series(tr, quality=[1.0, 2.0, 3.0])


def test_save_figure_refuses_to_overwrite(tmp_path) -> None:
    fig = new_figure((2, 2), 50)
    p = tmp_path / "f.png"
    p.write_bytes(b"keep")
    with pytest.raises(DexkinError, match=r"f\.png exists; refusing to overwrite"):
        save_figure(fig, p)
    assert p.read_bytes() == b"keep"
    save_figure(fig, p, overwrite=True)
    assert p.read_bytes() != b"keep"


# ---------------------------------------------------------------------------- render
def test_render_gif_has_the_frames_and_the_size_asked_for(rolled, tmp_path) -> None:
    g, tr = rolled
    out = render_trajectory(tr, tmp_path / "roll.gif", grasp=g, max_frames=4, dpi=50,
                            figsize=(4.0, 3.0))
    with Image.open(out) as im:
        assert im.n_frames == 4 and im.size == (200, 150)
        frames = []
        for i in range(im.n_frames):
            im.seek(i)
            frames.append(np.asarray(im.convert("RGB")))
    assert not np.array_equal(frames[0], frames[-1])  # it moves
    first = tmp_path / "first.png"
    Image.fromarray(frames[0]).save(first)
    assert_not_blank(first)
    assert list(tmp_path.glob(".*partial*")) == []


def test_render_png_still_and_refusal_to_overwrite(rolled, tmp_path) -> None:
    g, tr = rolled
    out = render_trajectory(tr, tmp_path / "last.png", grasp=g, dpi=60)
    assert_not_blank(out)
    before = out.read_bytes()
    with pytest.raises(DexkinError, match=r"last\.png exists; refusing to overwrite"):
        render_trajectory(tr, out, grasp=g)
    assert out.read_bytes() == before
    render_trajectory(tr, out, grasp=g, dpi=60, overwrite=True, view=(10.0, 30.0))
    assert out.read_bytes() != before


def test_render_rebuilds_the_grasp_from_the_scenario_metadata(paper_trajectory, tmp_path) -> None:
    from dexkin.app.render import plot_traces, render_trajectory  # rebuilds the grasp

    out = render_trajectory(paper_trajectory, tmp_path / "paper.gif", max_frames=3, dpi=50)
    with Image.open(out) as im:
        assert im.n_frames == 3 and im.size == (320, 240)
    still = render_trajectory(paper_trajectory, tmp_path / "paper.png", dpi=60)
    assert_not_blank(still)
    assert_not_blank(save_figure(plot_traces(None, paper_trajectory), tmp_path / "t.png"))


def test_render_from_the_arrays_alone_and_from_a_file(rolled, tmp_path) -> None:
    _, tr = rolled
    assert not tr.metadata.get("scenario_yaml")
    path = tr.save(tmp_path / "traj.npz")
    out = render_trajectory(path, tmp_path / "bare.png", dpi=60, show_axes=True)
    assert_not_blank(out)


def test_render_rejects_bad_requests(rolled, paper_trajectory, tmp_path, monkeypatch) -> None:
    g, tr = rolled
    with pytest.raises(DexkinError, match=r"unknown picture format '\.avi'; expected one of "
                                          r"\.gif, \.mp4, \.png"):
        render_trajectory(tr, tmp_path / "x.avi", grasp=g)
    with pytest.raises(DexkinError, match=r"directory .*nowhere does not exist"):
        render_trajectory(tr, tmp_path / "nowhere" / "x.gif", grasp=g)
    with pytest.raises(DexkinError, match="fps must be a positive number; got 0"):
        render_trajectory(tr, tmp_path / "x.gif", grasp=g, fps=0)
    with pytest.raises(DexkinError, match="max_frames must be an integer ≥ 1; got 0"):
        render_trajectory(tr, tmp_path / "x.gif", grasp=g, max_frames=0)
    wrong = build_scenario(load_scenario(EXAMPLES / "three_finger_sphere.yaml")).grasp
    with pytest.raises(DexkinError, match="the grasp has 3 contacts and 9 chain joints, the "
                                          "trajectory 2 contacts and 0 joint angles"):
        render_trajectory(paper_trajectory, tmp_path / "x.gif", grasp=wrong)
    from matplotlib.animation import FFMpegWriter

    monkeypatch.setattr(FFMpegWriter, "isAvailable", classmethod(lambda cls: False))
    with pytest.raises(DexkinError, match="MP4 output needs the ffmpeg program on the PATH"):
        render_trajectory(tr, tmp_path / "x.mp4", grasp=g)
    assert sorted(p.name for p in tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------- the example
def test_the_animation_example_writes_its_pictures_and_refuses_to_overwrite(tmp_path,
                                                                             capsys) -> None:
    spec = importlib.util.spec_from_file_location("roll_ball_animation",
                                                  EXAMPLES / "roll_ball_animation.py")
    assert spec is not None and spec.loader is not None
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    gif, png = tmp_path / "roll.gif", tmp_path / "traces.png"
    args = ["--out", str(gif), "--traces", str(png), "--steps", "6", "--frames", "3"]
    assert example.main(args) == 0
    with Image.open(gif) as im:
        assert im.n_frames == 3
    assert_not_blank(png)
    assert example.main(args) == 2
    assert "exists; refusing to overwrite it (pass --force)" in capsys.readouterr().err
    assert example.main([*args, "--force"]) == 0
    # pure rolling: equal trace lengths on the ball and on each fingertip
    _, traj = example.run(steps=12)
    assert isinstance(traj, Trajectory) and not traj.events
    from dexkin.viz._trajectory import body_traces

    tr = body_traces(traj)
    for k in range(2):
        lo = np.linalg.norm(np.diff(tr.object_points[:, k], axis=0), axis=-1).sum()
        lf = np.linalg.norm(np.diff(tr.finger_points[:, k], axis=0), axis=-1).sum()
        assert lo > 0.1 and np.isclose(lo, lf, rtol=5e-3)  # chords of 12 steps
