"""Plan a ball rolled on a table to a goal position, contact point and turn (Li & Canny).

    python examples/plan_ball_on_table.py [--out plan.npz] [--quick]

The ball (radius 0.5) rests on a table (a finger without joints); the only inputs are the
contact rates α̇_o.  The goal fixes everything: where the ball stands on the table, which point
of the ball touches it and its turn about the vertical (the holonomy).  The plan — geodesic
triangle loops for the turn, a geodesic roll to the goal contact point, full great circles for
the translation — is verified by an independent run with twice the steps.  ``--quick`` plans a
contact-point goal only (one geodesic roll).
"""

from __future__ import annotations

import argparse

import numpy as np

from dexkin.contact import ContactPair
from dexkin.fingers import SerialChain
from dexkin.grasp import Grasp, SurfaceContact
from dexkin.lie import se3, so3
from dexkin.planning import Goal, plan, verify_plan
from dexkin.surfaces import Plane, Sphere


def ball_on_table(rho: float = 0.5):
    """The grasp and a start state: contact at α_o = (0.3, 0) on the ball, table origin."""
    g = Grasp([SerialChain([], name="table")],
              [SurfaceContact("table", "pure_rolling", Plane())], object_surface=Sphere(rho))
    eta0 = np.array([[0.3, 0.0, 0.0, 0.0, 0.0]])
    return g, g.state(ContactPair(Sphere(rho), Plane()).g_fo(eta0[0]), [np.zeros(0)], eta=eta0)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="write the plan (a trajectory file with the plan inside)")
    ap.add_argument("--quick", action="store_true", help="a contact-point goal only")
    a = ap.parse_args(argv)
    rho = 0.5
    g, st = ball_on_table(rho)
    if a.quick:
        goal = Goal(contacts=[np.array([-0.4, 1.0])])
    else:
        R = so3.exp(np.array([0.4, -1.2, 2.0]))
        goal = Goal(object_pose=se3.from_rotation_translation(R, [1.0, -0.6, rho]))
    p = plan(g, st, goal)
    print(f"planned {len(p.segments)} segments ({p.info['loops']} holonomy loops, "
          f"{p.info['circles']} full circles), turn about the normal {p.info['holonomy']:.4f} rad")
    v = verify_plan(g, st, p)
    print(f"independent run: {'success' if v.success else 'FAILED: ' + v.reason}")
    if v.position_error is not None:
        print(f"  position error {v.position_error:.2e}, orientation error {v.angle_error:.2e}")
    print(f"  contact error {v.contact_errors[0]}, closure residual {v.closure_residual:.1e}")
    if a.out:
        print(f"wrote {p.save(a.out)}")
    return 0 if v.success else 1


if __name__ == "__main__":
    raise SystemExit(main())
