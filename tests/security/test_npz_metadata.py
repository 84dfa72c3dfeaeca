"""The issue's exploit, from a scenario file and from a trajectory's metadata (issue 13 #1).

``metadata["scenario_yaml"]`` of a downloaded trajectory is parsed by ``dexkin render`` and
``dexkin replay``: it goes through the same validated parser and bounds as a scenario file.
Trajectory files are read without pickles (object arrays are refused).
"""

from __future__ import annotations

import dataclasses
import json
import os
import threading
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from dexkin.cli import app
from dexkin.exceptions import DexkinError
from dexkin.io import ScenarioError, scenario_from_metadata
from dexkin.trajectory import Trajectory

runner = CliRunner()

SCENARIO = """\
object:
  surface: {surface}
fingers:
  - {{name: left, type: free, surface: {{type: sphere, radius: 0.2}}}}
  - {{name: right, type: free, surface: {{type: sphere, radius: 0.2}}}}
contacts:
  - {{finger: left, model: pure_rolling, eta: {{alpha_o: [0, 0], alpha_f: [0, 0], psi: 0}},
     friction: {{mu: 0.5, torsional: 0.05}}}}
  - {{finger: right, model: pure_rolling, eta: {{alpha_o: [0, 2.0], alpha_f: [0, 0], psi: 0}},
     friction: {{mu: 0.5, torsional: 0.05}}}}
"""
SPHERE = "{type: sphere, radius: 1.0}"


def exploit(canary: Path) -> str:
    """The issue's scenario: a parametric surface whose third coordinate runs a command."""
    expr = f"__import__('os').system('touch {canary}') * 0"
    return SCENARIO.format(surface='{type: parametric, expressions: ["u", "v", "' + expr + '"]}')


def one_error_line(r) -> str:
    assert r.exit_code == 2, (r.exit_code, r.output)
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), r.stderr
    return lines[0]


def test_analyze_refuses_the_exploit_with_one_line_and_runs_nothing(tmp_path: Path) -> None:
    canary = tmp_path / "pwned"
    scn = tmp_path / "exploit.yaml"
    scn.write_text(exploit(canary))
    msg = one_error_line(runner.invoke(app, ["analyze", str(scn)]))
    assert "object.surface.expressions[2]" in msg and "__import__" in msg
    assert not canary.exists()


@pytest.fixture(scope="module")
def trajectory(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("traj")
    scn = d / "ball.yaml"
    scn.write_text(SCENARIO.format(surface=SPHERE))
    out = d / "roll.npz"
    r = runner.invoke(app, ["simulate", str(scn), "--object-twist", "0,1,0,0,0,-1",
                            "--duration", "0.05", "--steps", "5", "--out", str(out)])
    assert r.exit_code == 0, r.output
    return out


def with_metadata(trajectory: Path, tmp_path: Path, **meta: object) -> Path:
    tr = Trajectory.load(trajectory)
    tr = dataclasses.replace(tr, metadata=tr.metadata | meta)
    return tr.save(tmp_path / "hostile.npz")


def test_scenario_from_metadata_refuses_the_exploit(tmp_path: Path) -> None:
    canary = tmp_path / "pwned"
    with pytest.raises(ScenarioError) as info:
        scenario_from_metadata({"scenario_yaml": exploit(canary)}, source="traj.npz")
    assert str(info.value).startswith("traj.npz: object.surface.expressions[2]: ")
    assert not canary.exists()


def test_render_of_a_trajectory_carrying_the_exploit(trajectory: Path, tmp_path: Path) -> None:
    pytest.importorskip("matplotlib", reason="the viz extra is not installed")
    canary = tmp_path / "pwned"
    bad = with_metadata(trajectory, tmp_path, scenario_yaml=exploit(canary))
    msg = one_error_line(runner.invoke(app, ["render", str(bad), "--out",
                                             str(tmp_path / "x.gif"), "--max-frames", "2"]))
    assert "expressions[2]" in msg and not canary.exists()
    assert not (tmp_path / "x.gif").exists()


def test_replay_of_a_trajectory_carrying_the_exploit(trajectory: Path, tmp_path: Path) -> None:
    pytest.importorskip("mujoco", reason="the mujoco extra is not installed")
    canary = tmp_path / "pwned"
    bad = with_metadata(trajectory, tmp_path, scenario_yaml=exploit(canary))
    msg = one_error_line(runner.invoke(app, ["replay", str(bad)]))
    assert "expressions[2]" in msg and not canary.exists()


def test_metadata_bombs_and_oversize_text_are_refused(tmp_path: Path) -> None:
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"] + [
        f"a{k}: &a{k} [{', '.join([f'*a{k - 1}'] * 9)}]" for k in range(1, 10)]
    bomb = SCENARIO.format(surface=SPHERE) + "\n".join(lines) + "\nname: *a9\n"
    t0 = time.process_time()
    with pytest.raises(ScenarioError, match="aliases"):
        scenario_from_metadata({"scenario_yaml": bomb}, source="traj.npz")
    assert time.process_time() - t0 < 5.0
    with pytest.raises(ScenarioError, match="more than the 1,048,576 allowed"):
        scenario_from_metadata({"scenario_yaml": "#" * (1 << 21)}, source="traj.npz")


def test_a_metadata_scenario_path_naming_a_fifo_does_not_block(tmp_path: Path) -> None:
    if not hasattr(os, "mkfifo"):
        pytest.skip("no FIFOs")
    fifo = tmp_path / "s.yaml"
    os.mkfifo(fifo)
    done = threading.Event()

    def unblock() -> None:  # if the reader blocks in open() after 5 s, let it see EOF
        if not done.wait(5.0):
            os.close(os.open(fifo, os.O_WRONLY))

    threading.Thread(target=unblock, daemon=True).start()
    try:
        with pytest.raises(ScenarioError, match="FIFO"):
            scenario_from_metadata({"scenario_path": str(fifo)}, source="traj.npz")
    finally:
        done.set()


class _Payload:
    """Unpickling this object writes the canary file."""

    def __init__(self, canary: Path) -> None:
        self.canary = canary

    def __reduce__(self):
        return (open, (str(self.canary), "w"))


@pytest.mark.parametrize("key", ["t", "meta"])
def test_pickled_object_arrays_are_not_unpickled(trajectory: Path, tmp_path: Path,
                                                 key: str) -> None:
    canary = tmp_path / "pwned"
    with np.load(trajectory, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    hostile = np.empty(1, dtype=object)
    hostile[0] = _Payload(canary)
    arrays[key] = hostile
    bad = tmp_path / "pickled.npz"
    np.savez(bad, **arrays)  # object arrays are pickled by np.save
    with zipfile.ZipFile(bad) as zf:
        assert b"pwned" in zf.read(f"{key}.npy")  # the payload is in the file
    with pytest.raises(DexkinError) as info:
        Trajectory.load(bad)
    assert "\n" not in str(info.value)
    assert not canary.exists()
    msg = one_error_line(runner.invoke(app, ["render", str(bad), "--out",
                                             str(tmp_path / "x.gif")]))
    assert str(bad) in msg and not canary.exists()


def test_json_trajectories_hold_no_code(trajectory: Path, tmp_path: Path) -> None:
    """A .json trajectory is parsed with json (data only); its scenario goes through the
    validated parser like the npz's."""
    canary = tmp_path / "pwned"
    tr = Trajectory.load(trajectory)
    path = dataclasses.replace(tr, metadata=tr.metadata | {
        "scenario_yaml": exploit(canary)}).save(tmp_path / "t.json")
    assert json.loads(path.read_text())["metadata"]["scenario_yaml"].startswith("object:")
    with pytest.raises(ScenarioError, match=r"expressions\[2\]"):
        scenario_from_metadata(Trajectory.load(path).metadata, source=str(path))
    assert not canary.exists()
