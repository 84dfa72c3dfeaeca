"""dexkin plan from the command line (the planning itself is tested in tests/planning)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dexkin.cli import app
from dexkin.planning import Plan
from helpers import PLAN_GOAL as GOAL
from helpers import PLAN_SCENARIO as SCENARIO

runner = CliRunner()



def test_plan_writes_a_verified_plan_and_refuses_to_overwrite(tmp_path: Path) -> None:
    scn, goal, out = tmp_path / "s.yaml", tmp_path / "g.yaml", tmp_path / "plan.npz"
    scn.write_text(SCENARIO)
    goal.write_text(GOAL)
    args = ["plan", str(scn), "--goal", str(goal), "--out", str(out), "--json"]
    r = runner.invoke(app, args)
    assert r.exit_code == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["verification"]["success"] is True and d["planner"] == "manipulable"
    meta = Plan.load(out).trajectory.metadata
    assert meta["success"] is True and json.loads(meta["final_errors"])["position_error"] < 1e-6
    assert "sphere" in meta["scenario_yaml"]
    before = out.read_bytes()
    r2 = runner.invoke(app, args)
    assert r2.exit_code == 2 and "refusing to overwrite" in r2.stderr
    assert len(r2.stderr.splitlines()) == 1 and out.read_bytes() == before
    bad = tmp_path / "bad.yaml"
    bad.write_text(GOAL.replace("object_pose", "object_pos"))
    r3 = runner.invoke(app, ["plan", str(scn), "--goal", str(bad), "--out",
                             str(tmp_path / "x.npz")])
    assert r3.exit_code == 2 and len(r3.stderr.splitlines()) == 1 and "object_pos" in r3.stderr


@pytest.mark.slow
def test_plan_and_render_the_shipped_articulated_hand(tmp_path: Path) -> None:
    """The README's planning command: the 3-finger URDF hand goes to the general (shooting)
    planner, progress lines go to stderr, the plan verifies, and render finds the URDF of the
    recorded scenario (relative paths resolved against the scenario's folder)."""
    root = Path(__file__).resolve().parents[2]
    out = tmp_path / "plan.npz"
    ex = root / "examples"
    r = runner.invoke(app, ["plan", str(ex / "hand_three_finger_rolling.yaml"), "--goal",
                            str(ex / "goals" / "three_finger_rolling.yaml"), "--out", str(out),
                            "--json", "--progress"])
    assert r.exit_code == 0, r.stderr
    d = json.loads(r.stdout)  # stdout is the JSON alone
    assert d["planner"] == "shooting" and d["verification"]["success"] is True
    assert d["verification"]["min_margin"] > 0
    assert "reachability: Lie brackets to depth 3: rank 12 of 12" in r.stderr
    assert "restart 1/8" in r.stderr and "verifying" in r.stderr
    png = tmp_path / "plan.png"
    r2 = runner.invoke(app, ["render", str(out), "--out", str(png)])
    assert r2.exit_code == 0, r2.stderr
    assert png.stat().st_size > 10_000


def test_a_bad_reachability_depth_is_one_line(tmp_path: Path) -> None:
    scn, goal = tmp_path / "s.yaml", tmp_path / "g.yaml"
    scn.write_text(SCENARIO)
    goal.write_text(GOAL)
    for bad, msg in (("0", "must be an integer >= 1; got 0"), ("x", "cannot read 'x'")):
        r = runner.invoke(app, ["plan", str(scn), "--goal", str(goal), "--out",
                                str(tmp_path / "p.npz"), "--reachability-depth", bad])
        assert r.exit_code == 2 and len(r.stderr.splitlines()) == 1 and msg in r.stderr
        assert not (tmp_path / "p.npz").exists()


def test_plan_modes_rolling_gaiting_writes_a_phased_plan(tmp_path: Path) -> None:
    """--modes rolling,gaiting: the four-finger ball turned 0.1 rad about y (one roll phase);
    the phased plan file's last pose against scipy; bad modes and goals are one line."""
    import numpy as np
    from scipy.spatial.transform import Rotation

    from dexkin.planning.phases import PhasedPlan

    root = Path(__file__).resolve().parents[2]
    scn = root / "examples" / "gait_four_finger_sphere.yaml"
    goal, out = tmp_path / "g.yaml", tmp_path / "p.npz"
    goal.write_text("object_pose: {rotation: {rpy: [0.0, 0.1, 0.0]}}\n"
                    "tolerance: {angle: 1.0e-5}\n")
    r = runner.invoke(app, ["plan", str(scn), "--goal", str(goal), "--out", str(out),
                            "--modes", "rolling,gaiting", "--json"])
    assert r.exit_code == 0, r.stderr
    def strict(c: str) -> None:
        raise AssertionError(f"not JSON: {c}")

    d = json.loads(r.stdout, parse_constant=strict)
    assert d["phases"] == ["roll"] and d["report"]["final_error"] <= 1e-5
    plan = PhasedPlan.load(out)
    R = plan.samples[-1].object_pose[-1, :3, :3]
    assert (Rotation.from_euler("xyz", [0, 0.1, 0]).inv()
            * Rotation.from_matrix(R)).magnitude() <= 1e-5
    assert np.allclose(plan.samples[-1].object_pose[-1, :3, 3], [0.06, 0.0, 0.03], atol=1e-6)
    # the scenario's text is recorded, so that render/view draw the plan without the file
    assert plan.metadata["scenario_yaml"] == scn.read_text()
    for modes, msg in (("rolling,sliding", "sliding is not planned yet"),
                       ("gaiting", "use rolling,gaiting"), ("roll", "unknown mode")):
        r2 = runner.invoke(app, ["plan", str(scn), "--goal", str(goal), "--out",
                                 str(tmp_path / "x.npz"), "--modes", modes])
        assert r2.exit_code == 2 and len(r2.stderr.splitlines()) == 1 and msg in r2.stderr
    r4 = runner.invoke(app, ["plan", str(scn), "--goal", str(goal), "--out",
                             str(tmp_path / "t.npz"), "--modes", "rolling,gaiting",
                             "--time-limit", "1e-9"])
    assert r4.exit_code == 2 and len(r4.stderr.splitlines()) == 1
    assert "the time limit (1e-09 s) ran out" in r4.stderr and "0.1 rad" in r4.stderr
    moved = tmp_path / "moved.yaml"
    moved.write_text("object_pose: {position: [0.07, 0.0, 0.03], rotation: {rpy: [0, 0.1, 0]}}\n")
    r3 = runner.invoke(app, ["plan", str(scn), "--goal", str(moved), "--out",
                             str(tmp_path / "y.npz"), "--modes", "rolling,gaiting"])
    assert r3.exit_code == 2 and "keeps the object's position" in r3.stderr
    assert not any((tmp_path / f).exists() for f in ("x.npz", "y.npz", "t.npz"))
