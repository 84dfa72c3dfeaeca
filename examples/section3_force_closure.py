"""The paper's Section 3 argument: object manipulation can lose force closure, dextrous keeps it.

A unit ball is held by two free-floating spherical fingertips (radius 0.2) rolling purely on it
(soft-finger contacts: μ = tan 30°, torsional friction γ = 0.05) at α_o = (0, 0) and (0, 2π/3).
The chord between the contacts meets each inward normal at 30° = atan μ, so the grasp is exactly
on the force-closure boundary.  The ball turns at unit rate about the line parallel to Z through
(1, 0, 0), clockwise: V_po = (0, 1, 0, 0, 0, −1), the sense that rolls the contacts together in
dexkin's conventions (docs/conventions.md; tests/analysis/test_instantaneous.py).

* object manipulation — the minimum-norm fingertip twists θ̇ = J_h⁺ Gᵀ V_po of eq. (12): the
  contact velocities are whatever follows, the contacts approach, and force closure is lost (the
  margin turns negative at once);
* dextrous manipulation — the same V_po with contact velocities chosen (eq. 10, solved by
  dexkin.analysis.solve_inverse): each contact moves over the ball along the gradient of the
  exact force-closure margin with respect to the contacts' α_o (dexkin.stability.quality_gradient),
  at speed ``--speed``.  The contacts move apart and the margin grows until the torsion limit
  binds (then γ f_n / √(1 + γ²) with f_n = 1/2 ≈ 0.025, and the gradient, hence the contacts'
  motion, stops).

The margin is that of dexkin.stability.force_closure with exact cones: the distance of the best
internal force to the friction-cone boundaries per unit total normal force.  The states are
integrated by Euler steps of η̇ = J_gc η̇_gc and g_po ← g_po exp(h V_po); the free fingertips
follow from closure (Grasp.state).

Run:  python examples/section3_force_closure.py [--duration 0.3] [--steps 30] [--speed 0.5]
          [--out section3_margin.png] [--force] [--no-plot]
The plot needs matplotlib (not a dexkin dependency): without it the table is printed and the plot
is skipped.  An existing --out file is never overwritten without --force.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from dexkin import DexkinError
from dexkin.analysis import solve_inverse
from dexkin.fingers import FreeFinger
from dexkin.grasp import Friction, Grasp, GraspState, SurfaceContact
from dexkin.lie import se3
from dexkin.stability import (
    ContactFrictionModel,
    force_closure,
    quality_gradient,
    two_contact_force_closure,
)
from dexkin.surfaces import Sphere

MU = float(np.tan(np.pi / 6))
GAMMA = 0.05
FRICTION = Friction(MU, GAMMA)
#: Clockwise unit rotation about the line parallel to Z through (1, 0, 0): body twist at g_po = I.
V_PO = np.array([0.0, 1.0, 0.0, 0.0, 0.0, -1.0])
STRATEGIES = ("minimum_norm", "dextrous")


def section3_grasp() -> tuple[Grasp, GraspState]:
    """The paper's grasp: two free spherical fingertips on a unit ball, pure rolling."""
    fingers = [FreeFinger("left"), FreeFinger("right")]
    contacts = [SurfaceContact(f, "pure_rolling", surface=Sphere(0.2), friction=FRICTION)
                for f in ("left", "right")]
    grasp = Grasp(fingers, contacts, object_surface=Sphere(1.0))
    eta = np.array([[0, 0, 0, 0, 0], [0, 2 * np.pi / 3, 0, 0, 0]], float)
    return grasp, grasp.state(np.eye(4), eta=eta)


class Trajectory(NamedTuple):
    """Margins along an integrated motion (one row per time)."""

    t: np.ndarray  # (k,)
    margin: np.ndarray  # (k,) exact-cone force-closure margin
    force_closure: np.ndarray  # (k,) bool
    angle_margin: np.ndarray  # (k,) chord test: min_i (atan μ − angle_i), radians
    alpha_o: np.ndarray  # (k, 2, 2) contact coordinates on the ball


def margin_ascent_rates(grasp: Grasp, state: GraspState, speed: float) -> np.ndarray:
    """α̇_o of both contacts along the Riemannian gradient of the exact margin, the fastest
    contact moving at ``speed`` over the ball (zero where the gradient vanishes)."""
    surface = grasp.object_surface
    assert surface is not None
    alphas = state.eta[:, :2]
    model = ContactFrictionModel("soft_finger", MU, GAMMA)
    g = quality_gradient(surface, alphas, model, "margin", cone="exact")
    M = surface.metric(alphas)
    delta = np.linalg.solve(np.swapaxes(M, -1, -2) @ M, g[..., None])[..., 0]
    move = float(np.max(np.linalg.norm(np.einsum("kij,kj->ki", M, delta), axis=-1)))
    if move < 1e-9:
        return np.zeros(4)
    return (speed / move * delta).reshape(-1)


def simulate(strategy: str, duration: float = 0.3, steps: int = 30,
             speed: float = 0.5) -> Trajectory:
    """Integrate the grasp under one strategy and record the margin at each step."""
    if strategy not in STRATEGIES:
        raise DexkinError(f"strategy must be one of {list(STRATEGIES)}; got {strategy!r}")
    grasp, state = section3_grasp()
    h = duration / steps
    rows: list[tuple[float, float, bool, float, np.ndarray]] = []
    for k in range(steps + 1):
        kin = grasp.kinematics(state)
        fc = force_closure(kin, cone="exact")
        chord = two_contact_force_closure(kin)
        rows.append((k * h, float(fc.margin), bool(fc.force_closure), float(chord.angle_margin),
                     state.eta[:, :2].copy()))
        if k == steps:
            break
        if strategy == "minimum_norm":
            sol = solve_inverse(kin, V_PO)
        else:
            sol = solve_inverse(kin, V_PO, margin_ascent_rates(grasp, state, speed))
        if not sol.feasible:
            raise DexkinError(f"step {k}: the {strategy} solution is infeasible")
        eta = state.eta.copy()
        col = 6
        for i, c in enumerate(grasp.contacts):
            d = c.model.dim
            eta[i] += h * kin.J_gc(i) @ sol.V_tilde[col:col + d]
            col += d
        state = grasp.state(state.object_pose @ se3.exp(h * sol.V_tilde[:6]), eta=eta)
    t, m, f, a, al = zip(*rows, strict=True)
    return Trajectory(np.array(t), np.array(m), np.array(f), np.array(a), np.array(al))


def _pyplot() -> Any:
    """matplotlib.pyplot with a non-interactive backend, or None when it is not installed."""
    try:
        import matplotlib
    except ImportError:
        return None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=0.3, help="time simulated (default 0.3)")
    parser.add_argument("--steps", type=int, default=30, help="Euler steps (default 30)")
    parser.add_argument("--speed", type=float, default=0.5,
                        help="speed of the fastest contact over the ball, dextrous (default 0.5)")
    parser.add_argument("--out", type=Path, default=Path("section3_margin.png"),
                        help="PNG file of the plot (default section3_margin.png)")
    parser.add_argument("--force", action="store_true", help="overwrite an existing --out")
    parser.add_argument("--no-plot", action="store_true", help="print the table only")
    args = parser.parse_args(argv)
    plt = None if args.no_plot else _pyplot()
    if plt is not None and args.out.exists() and not args.force:
        print(f"error: {args.out} exists; pass --force to overwrite it", file=sys.stderr)
        return 2
    try:
        runs = {s: simulate(s, args.duration, args.steps, args.speed) for s in STRATEGIES}
    except DexkinError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2

    print("Section 3: a unit ball held by two soft fingertips, mu = tan 30 deg, gamma = 0.05,")
    print("turning clockwise about the line parallel to Z through (1, 0, 0).")
    print("margin: distance of the best internal force to the friction-cone boundaries per unit")
    print("total normal force (> 0: force closure); chord: min(atan mu - chord angle) in degrees.")
    print(f"{'t':>6} | {'min-norm margin':>15} {'FC':>3} {'chord':>8} | "
          f"{'dextrous margin':>15} {'FC':>3} {'chord':>8}")
    a, b = runs["minimum_norm"], runs["dextrous"]
    for k in range(len(a.t)):
        print(f"{a.t[k]:6.3f} | {a.margin[k]:15.6f} {'yes' if a.force_closure[k] else 'no':>3} "
              f"{np.degrees(a.angle_margin[k]):8.3f} | {b.margin[k]:15.6f} "
              f"{'yes' if b.force_closure[k] else 'no':>3} {np.degrees(b.angle_margin[k]):8.3f}")
    if args.no_plot:
        return 0
    if plt is None:
        print("matplotlib is not installed: plot skipped")
        return 0
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.plot(a.t, a.margin, label="object manipulation (min-norm, eq. 12)")
    ax.plot(b.t, b.margin, label="dextrous (contact velocities chosen, eq. 10)")
    ax.set_xlabel("time")
    ax.set_ylabel("force-closure margin")
    ax.set_title("Section 3: force closure along the motion")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    plt.close(fig)
    print(f"plot written to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
