"""``dexkin view`` (src/dexkin/cli/view.py), on a typer app of its own until it is registered."""

from __future__ import annotations

import json

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

pytest.importorskip("viser")

from dexkin.cli import view as view_cli


def app() -> typer.Typer:
    a = typer.Typer()
    a.command("view")(view_cli.view_command)
    a.command("other")(lambda: None)  # two commands: typer keeps the "view" name
    return a


def test_view_serves_until_ctrl_c_and_closes(monkeypatch) -> None:
    closed = []
    real_view = __import__("dexkin.viz.viewer", fromlist=["view"]).view

    def spy(*args, **kwargs):
        v = real_view(*args, **kwargs)
        orig = v.close
        v.close = lambda: (closed.append(v.server.get_port()), orig())[1]
        return v

    def interrupt(_seconds: float) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr("dexkin.viz.viewer.view", spy)
    monkeypatch.setattr(view_cli.time, "sleep", interrupt)
    res = CliRunner().invoke(app(), ["view", "examples/three_finger_sphere.yaml", "--port",
                                     "0", "--move-object"])
    assert res.exit_code == 0, res.output
    assert "viewing examples/three_finger_sphere.yaml on http://127.0.0.1:" in res.output
    assert "(9 joint sliders); Ctrl-C stops" in res.output
    assert len(closed) == 1 and f":{closed[0]} " in res.output


def test_view_of_a_missing_scenario_is_one_error_line() -> None:
    res = CliRunner().invoke(app(), ["view", "no_such_scenario.yaml", "--port", "0"])
    assert res.exit_code == 2
    assert res.output.strip().splitlines()[-1].startswith("error: ")


def _served(monkeypatch, fn_name: str) -> list:
    """Stop the serving loop at once; record the viewers built by ``dexkin.viz.viewer.<fn>``."""
    built = []
    real = getattr(__import__("dexkin.viz.viewer", fromlist=[fn_name]), fn_name)

    def spy(*args, **kwargs):
        v = real(*args, **kwargs)
        built.append(v)
        return v

    def interrupt(_seconds: float) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(f"dexkin.viz.viewer.{fn_name}", spy)
    monkeypatch.setattr(view_cli.time, "sleep", interrupt)
    return built


def _simulated(tmp_path):
    """A trajectory file written by ``dexkin simulate`` (it records its scenario)."""
    from dexkin.cli import app as main_app

    out = tmp_path / "roll.npz"
    res = CliRunner().invoke(main_app, [
        "simulate", "examples/hand_three_finger_rolling.yaml", "--object-twist",
        "0,0,0,0,0,0.2", "--duration", "0.3", "--steps", "4", "--out", str(out),
        "--no-progress"])
    assert res.exit_code == 0, res.output
    return out


def test_view_of_a_trajectory_file_has_a_time_slider(tmp_path, monkeypatch) -> None:
    from dexkin.trajectory import Trajectory

    npz = _simulated(tmp_path)
    tr = Trajectory.load(npz)
    built = _served(monkeypatch, "view_trajectory")
    res = CliRunner().invoke(app(), ["view", str(npz), "--port", "0"])
    assert res.exit_code == 0, res.output
    assert f"viewing {npz} on http://127.0.0.1:" in res.output
    assert f"({len(tr)} samples, time slider); Ctrl-C stops" in res.output
    (v,) = built
    assert v.goal_pose is None
    assert np.array_equal(v.trajectory.object_pose, tr.object_pose)
    assert v.grasp.m == tr.contact_point.shape[1]  # rebuilt from the recorded scenario


def test_view_of_a_plan_file_ghosts_its_goal(tmp_path, monkeypatch) -> None:
    from dataclasses import replace

    from dexkin.trajectory import Trajectory

    tr = Trajectory.load(_simulated(tmp_path))
    goal = tr.object_pose[-1]
    meta = dict(tr.metadata, plan=json.dumps({"goal": {"object_pose": goal.tolist()}}))
    plan = replace(tr, metadata=meta).save(tmp_path / "plan.npz")
    built = _served(monkeypatch, "view_trajectory")
    res = CliRunner().invoke(app(), ["view", str(plan), "--port", "0"])
    assert res.exit_code == 0, res.output
    assert "time slider, goal ghost); Ctrl-C stops" in res.output
    (v,) = built
    assert np.allclose(v.goal_pose, goal)


def test_view_of_bad_trajectory_files_is_one_error_line(tmp_path) -> None:
    from dataclasses import replace

    from dexkin.trajectory import Trajectory

    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"garbage")
    bare = tmp_path / "bare.npz"
    tr = Trajectory.load(_simulated(tmp_path))
    replace(tr, metadata={}).save(bare)
    for path, want in ((bad, "is not a dexkin trajectory file"),
                       (tmp_path / "missing.npz", "no such trajectory file"),
                       (bare, "records no scenario")):
        res = CliRunner().invoke(app(), ["view", str(path), "--port", "0"])
        assert res.exit_code == 2, res.output
        lines = res.output.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and want in lines[0], lines
    res = CliRunner().invoke(app(), ["view", str(bare), "--port", "0", "--move-object"])
    assert res.exit_code == 2 and "--move-object is for a scenario" in res.output


def test_view_cones_shows_the_friction_cones_of_a_scenario(tmp_path, monkeypatch) -> None:
    built = _served(monkeypatch, "view")
    res = CliRunner().invoke(app(), ["view", "examples/three_finger_sphere.yaml", "--port", "0",
                                     "--cones"])
    assert res.exit_code == 0, res.output
    (v,) = built
    assert v.cones.value is True
    assert all(v.server.scene.get_handle_by_name(f"/cones/c{k}").visible
               for k in range(v.grasp.m))
    built.clear()
    res = CliRunner().invoke(app(), ["view", "examples/three_finger_sphere.yaml", "--port", "0"])
    (v,) = built
    assert v.cones.value is False
    npz = _simulated(tmp_path)
    res = CliRunner().invoke(app(), ["view", str(npz), "--port", "0", "--cones"])
    assert res.exit_code == 2 and "--cones is for a scenario" in res.output
