"""The paper's Section 3 example: the minimum-norm solution of eq. (12) for a ball in two fingers.

A unit ball is held by two free spherical fingertips of radius 0.2 with pure rolling contacts at
α_o = (0, 0) and (0, 2π/3), i.e. at (1, 0, 0) and (−0.5, −0.866, 0): 120° apart on the ball
(examples/paper_section3.yaml).  The ball turns at unit rate about the line parallel to Z through
(1, 0, 0).  Object manipulation (sect. 3) takes the minimum-norm fingertip twists of eq. (12),
θ̇ = J_h⁺ Gᵀ V_po (each the body twist of the fingertip, in the fingertip frame at its centre), and
the rolling rates then follow from eq. (10).  The paper prints the fingertip twists 0 and
(−0.8660, −1.4423, 0, 0, 0, −0.2885) and the rolling rates (ω_x, ω_y) = (1, 0) and (1.2885, 0).

dexkin reproduces the magnitudes exactly (75/52, 15/52, 67/52).  The printed signs are not
consistent with one sense of rotation: counter-clockwise about +Z gives the printed fingertip
signs but rolling rates ω_x = −1, −1.2885 (and the contacts separate); clockwise gives the
printed rolling-rate signs and brings the contacts together on the ball — the paper's point: with
μ = tan 30° the grasp is on the force-closure boundary at 120°, and eq. (12) moves it off.
(The force-closure half is examples/section3_force_closure.py.)

Run:  python examples/paper_section3.py [--scenario examples/paper_section3.yaml]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from dexkin import DexkinError
from dexkin.analysis import MotionReport, motion_report, solve_inverse
from dexkin.app import build_scenario
from dexkin.grasp import Grasp, GraspState
from dexkin.io import load_scenario

HERE = Path(__file__).resolve().parent

#: V_po of a unit-rate rotation about the line parallel to Z through a = (1, 0, 0), counter-
#: clockwise (ω = +Z): the object's origin moves with v = ω × (0 − a) = (0, −1, 0).
V_CCW = np.array([0.0, -1.0, 0.0, 0.0, 0.0, 1.0])


def vec(v: np.ndarray, digits: int = 4) -> str:
    return "(" + ", ".join(f"{round(float(x), digits) + 0.0:.{digits}f}" for x in v) + ")"


def contact_angle_and_rate(grasp: Grasp, state: GraspState, rep: MotionReport) -> tuple[float,
                                                                                         float]:
    """The angle between c_o(α_o1) and c_o(α_o2), seen from the origin of the object's surface
    frame (the ball's centre), and its rate of change from η̇ (α̇_o of both contacts)."""
    surf = grasp.object_surface
    assert surf is not None
    p, pdot = [], []
    for k in range(2):
        alpha = state.eta[k, :2]
        d = surf.derivatives(alpha)
        p.append(surf.point(alpha))
        pdot.append(d.c_u * rep.contact_rates[k, 0] + d.c_v * rep.contact_rates[k, 1])
    n1, n2 = np.linalg.norm(p[0]), np.linalg.norm(p[1])
    cos = float(p[0] @ p[1]) / (n1 * n2)
    dcos = (float(pdot[0] @ p[1] + p[0] @ pdot[1]) / (n1 * n2)
            - cos * (float(p[0] @ pdot[0]) / n1**2 + float(p[1] @ pdot[1]) / n2**2))
    angle = float(np.arccos(np.clip(cos, -1.0, 1.0)))
    return angle, -dcos / np.sin(angle)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=str(HERE / "paper_section3.yaml"),
                        help="the scenario (default: examples/paper_section3.yaml)")
    args = parser.parse_args(argv)
    try:
        built = build_scenario(load_scenario(args.scenario))
        g, st = built.grasp, built.state
        kin = built.kinematics()
        results = {}
        for sense, V in (("counter-clockwise", V_CCW), ("clockwise", -V_CCW)):
            sol = solve_inverse(kin, V)  # object manipulation: minimum-norm θ̇ of eq. (12)
            rep = motion_report(kin, sol.theta_dot, sol.V_tilde)
            results[sense] = (V, sol, rep, *contact_angle_and_rate(g, st, rep))
    except DexkinError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2

    names = [f.name for f in g.fingers]
    print("Han & Trinkle, Section 3: a unit ball between two spherical fingertips (radius 0.2), "
          "pure rolling,")
    print("contacts at alpha_o = (0, 0) and (0, 2pi/3); the ball turns at unit rate about the "
          "line parallel to Z")
    print("through (1, 0, 0). Object manipulation, eq. (12): minimum-norm fingertip twists "
          "theta_dot = J_h^+ G^T V_po")
    print("(each fingertip's body twist (v, w) in its frame at the fingertip centre); rolling "
          "rates V_c from eq. (10).")
    print()
    _, sol, rep, angle0, _ = results["counter-clockwise"]
    print("Magnitudes (the paper's numbers; the same for both senses of rotation)")
    for k, name in enumerate(names):
        label = f"fingertip {k + 1} ({name}) |twist|"
        print(f"  {label:<29}{vec(np.abs(rep.finger_theta_dot[name]))}")
    print(f"  exact: 75/52 = {75 / 52:.4f}, 15/52 = {15 / 52:.4f}, sqrt(3)/2 = "
          f"{np.sqrt(3) / 2:.4f}")
    rates = np.abs(rep.contact_velocity[:, 3])
    print(f"  {'rolling rates |w_x|':<29}{rates[0]:.4f}, {rates[1]:.4f}   (67/52 = "
          f"{67 / 52:.4f}; w_y = 0, and v = 0, w_z = 0: pure rolling)")
    print(f"  eq. (12) leaves {sol.internal_motions.shape[-1]} internal motions (dim N(J_h)); "
          "this is the minimum-norm solution")
    print(f"  angle between the contacts on the ball: {np.degrees(angle0):.4f} deg")
    print()
    dt = 0.01
    for sense, (V, _, rep, angle, rate) in results.items():
        print(f"{sense} about +Z: V_po = {vec(V, 0)}")
        for k, name in enumerate(names):
            print(f"  fingertip {k + 1} twist   {vec(rep.finger_theta_dot[name])}")
        for k in range(g.m):
            print(f"  contact {k + 1}  eta_dot = (du_o, dv_o, du_f, dv_f, dpsi) = "
                  f"{vec(rep.contact_rates[k])}")
            print(f"             V_c = (v_x, v_y, v_z, w_x, w_y, w_z) = "
                  f"{vec(rep.contact_velocity[k])}")
        print(f"  rolling rates w_x          {rep.contact_velocity[0, 3]:+.4f}, "
              f"{rep.contact_velocity[1, 3]:+.4f}")
        move = "approach (the angle falls below 120 deg)" if rate < 0 else \
            "separate (the angle grows beyond 120 deg)"
        print(f"  d/dt angle between the contacts = {rate:+.6f} rad/s (5/104 = {5 / 104:.6f}): "
              f"the contacts {move}")
        print(f"  angle after {dt:g} s (first order): {np.degrees(angle + dt * rate):.4f} deg")
        print()
    print("Sign convention (dexkin): counter-clockwise about +Z, V_po = (0, -1, 0, 0, 0, 1), "
          "gives the paper's")
    print("printed fingertip signs (-0.8660, -1.4423, 0, 0, 0, -0.2885) but rolling rates "
          "w_x = -1, -1.2885")
    print("(the paper prints +1, +1.2885); clockwise, V_po = (0, 1, 0, 0, 0, -1), gives the "
          "printed rolling-rate")
    print("signs and brings the contacts together on the ball, which is the paper's point: at "
          "120 deg with")
    print("mu = tan 30 deg the grasp is on the force-closure boundary, and the minimum-norm "
          "solution of eq. (12)")
    print("moves it off (examples/section3_force_closure.py).")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
