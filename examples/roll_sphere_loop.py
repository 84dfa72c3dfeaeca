"""Roll a ball purely on a plane so that its contact point runs once around a latitude circle.

The ball (radius ρ) is the object O, the plane is the "finger" F, and the contact is pure rolling
(eq. 2 of the paper: η̇ = [I; J_roll] α̇_o).  Driving α_o = (u₀, v) with v going from 0 to 2π,
the contact coordinates are integrated and printed; after the loop the ball has come back to the
same contact point but has turned about the normal by the holonomy Δψ = −2π sin u₀.

Run:  python examples/roll_sphere_loop.py [--radius 1.0] [--latitude 0.5] [--steps 400]
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from dexkin import DexkinError
from dexkin.contact import ContactPair, integrate_contact, relative_velocity
from dexkin.surfaces import Plane, Sphere


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--radius", type=float, default=1.0, help="ball radius ρ (default 1)")
    parser.add_argument("--latitude", type=float, default=0.5,
                        help="latitude u₀ of the loop on the ball, |u₀| < π/2 (default 0.5)")
    parser.add_argument("--steps", type=int, default=400, help="RK4 steps (default 400)")
    parser.add_argument("--rows", type=int, default=9, help="rows of the printed table")
    args = parser.parse_args(argv)
    try:
        pair = ContactPair(object_surface=Sphere(args.radius), finger_surface=Plane())
        eta0 = np.array([args.latitude, 0.0, 0.0, 0.0, 0.0])
        path = integrate_contact(pair, "pure_rolling", eta0, eta_gc=[0.0, 2 * np.pi],
                                 duration=1.0, steps=args.steps)
    except DexkinError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2

    print(f"Pure rolling of {pair.object_surface!r} on {pair.finger_surface!r}, "
          f"contact along latitude u0 = {args.latitude:g} on the ball")
    print("eta = (u_o, v_o, u_f, v_f, psi): ball chart (u_o, v_o), plane point (u_f, v_f), "
          "angle psi")
    print(f"{'t':>6} {'u_o':>9} {'v_o':>9} {'u_f':>9} {'v_f':>9} {'psi':>9}")
    for k in np.linspace(0, len(path.t) - 1, args.rows).round().astype(int):
        row = " ".join(f"{x:9.5f}" for x in path.eta[k])
        print(f"{path.t[k]:6.3f} {row}")

    # How well the motion is pure rolling: the relative velocity's slip and spin components.
    mid = path.eta[1:-1]
    eta_dot = (path.eta[2:] - path.eta[:-2]) / (2 * (path.t[1] - path.t[0]))
    V = relative_velocity(pair, mid, eta_dot)
    trace = np.linalg.norm(np.diff(path.eta[:, 2:4], axis=0), axis=-1).sum()
    dpsi = path.eta[-1, 4] - path.eta[0, 4]
    expected = -2 * np.pi * np.sin(args.latitude)
    print()
    print(f"contact trace on the plane: length {trace:.6f} "
          f"(= loop length on the ball 2*pi*rho*cos(u0) = "
          f"{2 * np.pi * args.radius * np.cos(args.latitude):.6f})")
    print(f"max |slip| (v_x, v_y) = {np.abs(V[:, :2]).max():.2e}, max |spin| w_z = "
          f"{np.abs(V[:, 5]).max():.2e}")
    print(f"holonomy: delta psi = {dpsi:.10f}   expected -2*pi*sin(u0) = {expected:.10f}   "
          f"error {abs(dpsi - expected):.1e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
