"""Two spherical fingertips roll a ball: simulate the grasp and render the animation.

The grasp is the paper's Section 3 hand: a unit ball (the object) held by two free spherical
fingertips of radius 0.2 with pure-rolling contacts.  It is driven in the dextrous mode with a
constant Ṽ_oc = (V^b_po, α̇_o1, α̇_o2): the ball rises and tips over, away from the viewer,
while both contacts roll up it and towards the viewer.  Pure rolling moves each contact over
the fingertip five times as far (in angle) as over the ball — the ratio of the radii — which
the traces show: their lengths on the two bodies are equal.

Writes docs/images/roll_matplotlib.gif (matplotlib's drawing of the README's animation, whose
roll.gif docs/images/make_images.py draws with MuJoCo's renderer) and docs/images/roll_traces.png
(the contact traces on the ball and on each fingertip).  Existing files are kept unless --force.

Run:  python examples/roll_ball_animation.py [--force] [--steps 60] [--out FILE.gif]
Needs the viz extra: pip install 'dexkin[viz]'
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from dexkin import DexkinError
from dexkin.fingers import FreeFinger
from dexkin.grasp import Grasp, SurfaceContact
from dexkin.surfaces import Sphere
from dexkin.trajectory import SimulationOptions, Trajectory, simulate

IMAGES = Path(__file__).resolve().parents[1] / "docs" / "images"

#: Ṽ_oc: the ball's body twist (v, ω), then each contact's rate α̇_o on the ball.
V_TILDE = np.array([0.0, 0.0, 0.06,                       # v: rise slowly
                    -0.25 * np.cos(np.radians(30.0)),      # ω: tip the top of the ball away
                    -0.25 * np.sin(np.radians(30.0)), 0.0,  # from the viewer
                    0.2, 0.2,                              # both contacts climb and move
                    0.16, -0.2])                           # towards the viewer


def build_grasp() -> tuple[Grasp, object]:
    """The ball and the two fingertips; contacts 110° apart in longitude, facing the viewer."""
    fingers = [FreeFinger("left"), FreeFinger("right")]
    contacts = [SurfaceContact(f, "pure_rolling", surface=Sphere(0.2), name=f)
                for f in ("left", "right")]
    grasp = Grasp(fingers, contacts, object_surface=Sphere(1.0))
    # eta = (u_o, v_o, u_f, v_f, psi); v_o is minus the longitude on the ball.
    eta = np.array([[0.05, np.radians(5.0), 0.0, 0.0, 0.0],
                    [0.20, np.radians(115.0), 0.0, 0.0, 0.0]])
    return grasp, grasp.state(np.eye(4), eta=eta)


def run(steps: int = 60, duration: float = 2.4) -> tuple[Grasp, Trajectory]:
    """Simulate the grasp under the constant Ṽ_oc (steps of duration/steps)."""
    grasp, state = build_grasp()
    traj = simulate(grasp, state, "dextrous", V_TILDE, duration,
                    options=SimulationOptions(steps=steps))
    return grasp, traj


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=IMAGES / "roll_matplotlib.gif",
                        help="animation file, .gif or .mp4 (default "
                             "docs/images/roll_matplotlib.gif)")
    parser.add_argument("--traces", type=Path, default=IMAGES / "roll_traces.png",
                        help="still of the traces (default docs/images/roll_traces.png)")
    parser.add_argument("--steps", type=int, default=60, help="integration steps (default 60)")
    parser.add_argument("--duration", type=float, default=2.4, help="simulated time (2.4)")
    parser.add_argument("--frames", type=int, default=120, help="at most this many frames")
    parser.add_argument("--force", action="store_true", help="replace existing files")
    args = parser.parse_args(argv)
    try:
        from dexkin.viz import plot_traces, render_trajectory, save_figure

        for p in (args.out, args.traces):  # fail before simulating
            if p.exists() and not args.force:
                raise DexkinError(f"{p} exists; refusing to overwrite it (pass --force)")
            p.parent.mkdir(parents=True, exist_ok=True)
        grasp, traj = run(args.steps, args.duration)
        print(f"simulated {len(traj)} samples to t = {traj.t[-1]:g}: max closure residual "
              f"{traj.closure_residual.max():.1e}, events: "
              f"{', '.join(e.kind for e in traj.events) or 'none'}")
        out = render_trajectory(traj, args.out, grasp=grasp, max_frames=args.frames,
                                overwrite=args.force, view=(35.0, -60.0),
                                title="two fingertips roll a ball (pure rolling)")
        print(f"wrote {out} ({out.stat().st_size / 1024:.0f} KiB)")
        still = save_figure(plot_traces(grasp, traj), args.traces, overwrite=args.force)
        print(f"wrote {still}")
    except DexkinError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
