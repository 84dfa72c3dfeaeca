"""Phased plans (issue 20 item 4) drawn by ``dexkin render`` and served by ``dexkin view``.

A two-phase-kind plan (a roll, then a gait step of the middle finger: lift, move, place) is made
with :func:`dexkin.planning.gait.gait_step` on ``examples/gait_four_finger_sphere.yaml``.  The
drawn contact points are checked against the object surface's own points at the plan's α_o; the
captions against the plan's phase arrays as written to the file; the hidden contact frames by
rendering one frame with and without the active mask; the viewer's panel by moving its slider.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from dexkin.cli import app
from dexkin.planning.phases import PhasedPlan
from dexkin.viz.animation import frame_indices
from dexkin.viz.phased import is_phased_plan_file, phased_drawing, render_phased_plan
from helpers import rolled_then_gait_step

SCENARIO = Path(__file__).parents[2] / "examples" / "gait_four_finger_sphere.yaml"
#: Drawn contact points against the object's surface points (the plan's closure tolerance).
POINT_TOL = 1e-6
SMALL = ["--width", "96", "--height", "72"]


@pytest.fixture(scope="module")
def made():
    g, _, _, _, plan = rolled_then_gait_step()
    return g, plan


@pytest.fixture(scope="module")
def files(made, tmp_path_factory):
    _, plan = made
    d = tmp_path_factory.mktemp("phased")
    bare = plan.save(d / "bare.npz")  # records no scenario
    recorded = PhasedPlan(plan.phases, plan.samples, plan.finger_names, plan.contact_finger,
                          {"scenario_path": str(SCENARIO.resolve())}).save(d / "rec.npz")
    return d, bare, recorded


def file_labels(path: Path) -> list[str]:
    """The phase of each sample, read from the file's own arrays."""
    with np.load(path, allow_pickle=False) as z:
        names = [str(x) for x in z["phase_kind_names"]]
        kinds = [names[int(c)] for c in z["phase_kind"]]
        fingers = [str(f) for f in z["phase_finger"]]
        return [kinds[p] + (f" {fingers[p]}" if fingers[p] else "") for p in z["sample_phase"]]


def test_files_are_recognised(files, tmp_path) -> None:
    d, bare, _ = files
    assert is_phased_plan_file(bare)
    simulate_file = tmp_path / "t.npz"
    np.savez(simulate_file, t=np.zeros(2))
    assert not is_phased_plan_file(simulate_file) and not is_phased_plan_file(d / "none.npz")


def test_drawing_labels_and_contact_points(made, files) -> None:
    g, plan = made
    dr = phased_drawing(plan, g)
    tr = dr.trajectory
    assert list(dr.labels) == file_labels(files[1])
    assert len(tr) == sum(len(s) for s in plan.samples)
    assert np.all(np.diff(tr.t) >= 0)  # time order
    middle = [k for k, c in enumerate(g.contacts) if c.finger == "middle"]
    move = np.array([lab.startswith("move") for lab in dr.labels])
    assert not dr.active[np.ix_(move, middle)].any() and dr.active[~move][:, 0].all()
    # an active contact in its first charts is drawn at the object's own surface point at α_o
    checked = 0
    for i in range(len(tr)):
        for k in range(g.m):
            if not dr.active[i, k] or np.any(tr.chart[i, k]):
                continue
            p_o = g.pair(k).object_surface.geometry(tr.eta[i, k, 0:2]).point
            p = (tr.object_pose[i] @ np.append(p_o, 1.0))[:3]
            assert np.linalg.norm(p - tr.contact_point[i, k]) < POINT_TOL
            checked += 1
    assert checked > len(tr)
    # the lifted fingertip moves while its contact is inactive
    k = middle[0]
    assert np.linalg.norm(np.ptp(tr.tip_pose[move, k, :3, 3], axis=0)) > 1e-3


def test_render_captions_every_frame_with_its_phase(made, files, tmp_path) -> None:
    from PIL import Image

    g, plan = made
    dr = phased_drawing(plan, g)
    res = render_phased_plan(plan, tmp_path / "p.gif", grasp=g, max_frames=7, width=96,
                             height=72)
    idx = frame_indices(len(dr.trajectory), 7)
    assert res.frames == len(idx) == 7
    labels = file_labels(files[1])
    assert list(res.captions) == [f"t = {dr.trajectory.t[i]:.3f}  {labels[i]}" for i in idx]
    assert {c.split("  ")[1] for c in res.captions} >= {"roll", "move middle"}
    with Image.open(res.path) as im:
        assert im.n_frames == 7


def test_an_inactive_contact_frame_is_not_drawn(made) -> None:
    from dexkin.viz.render3d import (
        Camera,
        _finger_local,
        _local,
        frames_from_trajectory,
        render_images,
    )
    from dexkin.viz.scene3d import build_scene

    g, plan = made
    dr = phased_drawing(plan, g)
    i = dr.labels.index("move middle") + 5
    fr = frames_from_trajectory(dr.trajectory, g, [i], False)
    scene = build_scene(g, object_points=_local(fr.object_pose, fr.contact_frames),
                        finger_points=_finger_local(fr))
    cam = Camera(elevation=22.0, azimuth=-60.0)

    def image(active):
        f = dataclasses.replace(fr, active=active)
        return render_images(scene, f, width=120, height=90, camera=cam)[0].astype(int)

    full, masked = image(None), image(dr.active[[i]])
    assert np.array_equal(image(np.ones_like(dr.active[[i]])), full)
    assert np.count_nonzero(np.any(full != masked, axis=-1)) > 10


def test_cli_render_needs_a_scenario_it_records_or_is_given(files, tmp_path) -> None:
    _, bare, recorded = files
    run = CliRunner().invoke
    r = run(app, ["render", str(bare), "--out", str(tmp_path / "a.gif"), *SMALL])
    assert r.exit_code == 2 and "--scenario FILE" in r.output and "records no scenario" in r.output
    r = run(app, ["render", str(bare), "--out", str(tmp_path / "a.gif"), "--max-frames", "3",
                  "--scenario", str(SCENARIO), "--json", *SMALL])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    assert out["frames"] == 3 and out["phases"] == ["roll", "lift middle", "move middle",
                                                    "place middle"]
    r = run(app, ["render", str(recorded), "--out", str(tmp_path / "b.png"), *SMALL])
    assert r.exit_code == 0, r.output
    r = run(app, ["render", str(recorded), "--out", str(tmp_path / "c.gif"),
                  "--renderer", "matplotlib"])
    assert r.exit_code == 2 and "MuJoCo renderer" in r.output


def test_viewer_slider_over_the_plan_and_phase_in_panel(made, files) -> None:
    pytest.importorskip("viser")
    from dexkin.cli.view import _trajectory_viewer
    from helpers import free_port

    g, plan = made
    dr = phased_drawing(plan, g)
    k = next(k for k, c in enumerate(g.contacts) if c.finger == "middle")
    with _trajectory_viewer(str(files[2]), free_port(), "127.0.0.1") as v:
        assert int(v.slider.max) == len(dr.trajectory) - 1
        node = v.server.scene.get_handle_by_name(f"/contacts/c{k}")
        for lab in ("move middle", "roll", "place middle"):
            i = dr.labels.index(lab) + 1
            v.slider.value = i  # what a browser's slider does
            assert v.sample == i
            assert f"**{lab}**" in v.panel.content
            assert node.visible == bool(dr.active[i, k]) == (lab == "roll")
        v.cones.value = True  # the friction-cone toggle: no cone at the lifted contact
        cone = v.server.scene.get_handle_by_name(f"/cones/c{k}")
        other = v.server.scene.get_handle_by_name(f"/cones/c{(k + 1) % g.m}")
        assert not cone.visible and other.visible
        v.slider.value = 0
        assert cone.visible and other.visible
