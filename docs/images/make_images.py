"""Regenerate the pictures of the docs drawn by the MuJoCo renderer (dexkin.viz.render3d).

Writes, in this folder (existing files are kept unless --force):

* ``hand_four_finger_3d.png``: ``examples/hand_four_finger_ellipsoid.yaml`` (the default camera:
  the first view from which every fingertip and contact shows, dexkin.viz._view);
* ``roll.gif``: ``examples/roll_ball_animation.py``'s two fingertips rolling a ball;
* ``plan_flat_finger.gif``: the plan of ``examples/plan_flat_finger.yaml`` to its goal;
* ``plan_three_finger_goal.png``: the plan of ``examples/hand_three_finger_rolling.yaml`` to
  ``examples/goals/three_finger_rolling.yaml`` at its first sample, beside the goal ghost.

Run:  python docs/images/make_images.py [--force] [NAME ...]   (needs the mujoco and viz extras)
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
EXAMPLES = ROOT / "examples"
NAMES = ("hand_four_finger_3d.png", "roll.gif", "plan_flat_finger.gif",
         "plan_three_finger_goal.png")


def _plan(scenario: str, goal: str, out: Path) -> None:
    subprocess.run([sys.executable, "-m", "dexkin", "plan", str(EXAMPLES / scenario), "--goal",
                    str(EXAMPLES / "goals" / goal), "--out", str(out), "--force"], check=True,
                   stdout=subprocess.DEVNULL)


def make(name: str, force: bool) -> Path:
    """Write one picture; returns its path."""
    from dexkin.app import build_scenario
    from dexkin.app.render import plan_goal_pose, trajectory_grasp
    from dexkin.io import load_scenario
    from dexkin.viz._trajectory import as_trajectory
    from dexkin.viz.render3d import render_grasp_image, render_trajectory_3d

    out = HERE / name
    if name == "hand_four_finger_3d.png":
        hand = build_scenario(load_scenario(EXAMPLES / "hand_four_finger_ellipsoid.yaml"))
        return render_grasp_image(hand.grasp, hand.state, out, overwrite=force).path
    if name == "roll.gif":
        spec = importlib.util.spec_from_file_location("roll", EXAMPLES / "roll_ball_animation.py")
        assert spec is not None and spec.loader is not None
        roll = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(roll)
        grasp, traj = roll.run()
        return render_trajectory_3d(traj, out, grasp=grasp, width=512, height=384,
                                    overwrite=force, progress=True).path
    with tempfile.TemporaryDirectory() as tmp:
        plan = Path(tmp) / "plan.npz"
        if name == "plan_flat_finger.gif":
            _plan("plan_flat_finger.yaml", "plan_flat_finger.yaml", plan)
            width, height, sample, frames = 640, 480, -1, 40
        else:
            _plan("hand_three_finger_rolling.yaml", "three_finger_rolling.yaml", plan)
            width, height, sample, frames = 1280, 960, 0, 120
        traj = as_trajectory(plan)
        return render_trajectory_3d(traj, out, grasp=trajectory_grasp(traj),
                                    goal_pose=plan_goal_pose(traj), width=width, height=height,
                                    sample=sample, max_frames=frames, overwrite=force,
                                    progress=True).path


def main(argv: list[str] | None = None) -> int:
    """The command line (module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help=f"of {', '.join(NAMES)} (default all)")
    parser.add_argument("--force", action="store_true", help="replace existing files")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.names) - set(NAMES))
    if unknown:
        parser.error(f"unknown pictures {unknown}; choose from {', '.join(NAMES)}")
    for name in args.names or NAMES:
        print(f"wrote {make(name, args.force)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
