"""dexkin render and dexkin replay from the command line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dexkin.cli import app

runner = CliRunner()
PAPER = Path(__file__).parents[2] / "examples" / "paper_section3.yaml"


@pytest.fixture(scope="module")
def traj(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("traj") / "roll.npz"
    r = runner.invoke(app, ["simulate", str(PAPER), "--object-twist", "0,1,0,0,0,-1",
                            "--duration", "0.1", "--steps", "10", "--out", str(out)])
    assert r.exit_code == 0, r.stderr
    return out


def one_error_line(r) -> str:
    assert r.exit_code == 2 and r.stdout == ""
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), r.stderr
    return lines[0]


def test_render_writes_a_gif_and_refuses_to_overwrite(traj: Path, tmp_path: Path) -> None:
    pytest.importorskip("matplotlib", reason="the viz extra is not installed")
    from PIL import Image

    gif = tmp_path / "roll.gif"
    r = runner.invoke(app, ["render", str(traj), "--out", str(gif), "--max-frames", "4"])
    assert r.exit_code == 0, r.stderr
    with Image.open(gif) as im:
        assert im.n_frames >= 2
        colours = im.convert("RGB").getcolors(1 << 20)
        assert colours is not None and len(colours) > 20  # not blank
    before = gif.read_bytes()
    msg = one_error_line(runner.invoke(app, ["render", str(traj), "--out", str(gif)]))
    assert "refusing to overwrite" in msg and gif.read_bytes() == before
    assert runner.invoke(app, ["render", str(traj), "--out", str(gif), "--force",
                               "--max-frames", "2"]).exit_code == 0


def test_render_errors(tmp_path: Path) -> None:
    msg = one_error_line(runner.invoke(app, ["render", str(tmp_path / "none.npz"), "--out",
                                             str(tmp_path / "x.gif")]))
    assert "none.npz" in msg
    assert "--out is required" in one_error_line(runner.invoke(app, ["render", "x.npz"]))


def test_replay_agrees_with_the_prediction(traj: Path) -> None:
    pytest.importorskip("mujoco", reason="the mujoco extra is not installed")
    r = runner.invoke(app, ["replay", str(traj), "--json"])
    assert r.exit_code == 0, r.stderr
    d = json.loads(r.stdout)
    text = json.dumps(d)
    assert "settings" in d and "condim" in text and "elliptic" in text
    assert d["relative_position_error"] < 0.01 and d["relative_rotation_error"] < 0.01  # 1 %
    assert d["contacts_lost"] == 0


def test_replay_errors(traj: Path) -> None:
    msg = one_error_line(runner.invoke(app, ["replay", str(traj), "--engine", "bullet"]))
    assert "unknown replay engine 'bullet'" in msg
