"""Planning benchmark: random reachable goals with fixed seeds per system.

    python benchmarks/bench_planning.py            # 50 goals per system
    python benchmarks/bench_planning.py --quick    # 5 goals per system
    python benchmarks/bench_planning.py --systems ball_on_plane --goals 20

Every plan is verified by an independent run (:func:`dexkin.planning.verify_plan`, twice the
planner's steps).  Printed per system: success rate, median and worst final errors (object
position relative to L, orientation in rad, contact arc length relative to L), the smallest
force-closure margin (systems with friction), planning time (the planner's closed-form/
optimisation part, without its own simulation) and verification time.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from dexkin.contact import ContactPair
from dexkin.fingers import FreeFinger, SerialChain
from dexkin.grasp import Friction, Grasp, GraspContact
from dexkin.lie import se3, so3
from dexkin.planning import Goal, plan, verify_plan
from dexkin.surfaces import Plane, Sphere


def ball_on_plane(rho: float = 0.5):
    g = Grasp([SerialChain([], name="table")],
              [GraspContact("table", "pure_rolling", surface=Plane())], object_surface=Sphere(rho))
    eta0 = np.array([[0.3, -0.4, 0.0, 0.0, 0.2]])
    st = g.state(ContactPair(Sphere(rho), Plane()).g_fo(eta0[0]), [np.zeros(0)], eta=eta0)

    def goal(rng):
        R = so3.exp(rng.normal(size=3))
        p = [*rng.uniform(-3 * rho, 3 * rho, 2), rho]
        return Goal(object_pose=se3.from_rotation_translation(R, p))
    return g, st, goal


def two_fingertips(friction: bool = False):
    fr = Friction(0.5, torsional=0.02) if friction else None
    fingers = [FreeFinger("left"), FreeFinger("right")]
    contacts = [GraspContact(f, "pure_rolling", surface=Sphere(0.2), friction=fr)
                for f in ("left", "right")]
    g = Grasp(fingers, contacts, object_surface=Sphere(1.0))
    eta = np.array([[0.1, 0.0, 0.2, 0.3, 0.0], [-0.1, np.pi, 0.1, -0.4, 0.7]])
    st = g.state(np.eye(4), eta=eta)

    def goal(rng):
        V = np.r_[rng.uniform(-0.5, 0.5, 3), rng.normal(size=3) * 0.6]
        a1 = np.array([rng.uniform(-0.6, 0.6), rng.uniform(-np.pi, np.pi)])
        if friction:  # antipodal goals: the straight path keeps force closure
            a2 = np.array([-a1[0], a1[1] + np.pi])
        else:
            a2 = np.array([rng.uniform(-0.6, 0.6), rng.uniform(-np.pi, np.pi)])
        return Goal(object_pose=se3.exp(V), contacts=[a1, a2])
    return g, st, goal


SYSTEMS = {"ball_on_plane": ball_on_plane,
           "two_fingertips": two_fingertips,
           "two_fingertips_friction": lambda: two_fingertips(True)}


def run(name: str, n: int, seed: int) -> dict[str, object]:
    g, st, make_goal = SYSTEMS[name]()
    rng = np.random.default_rng(seed)
    ok, pos, ang, con, marg, t_plan, t_ver = 0, [], [], [], [], [], []
    for _ in range(n):
        goal = make_goal(rng)
        t0 = time.perf_counter()
        try:
            p = plan(g, st, goal, simulate=False)
        except Exception as exc:
            print(f"  {name}: planning failed: {exc}", file=sys.stderr)
            continue
        t_plan.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        v = verify_plan(g, st, p)
        t_ver.append(time.perf_counter() - t0)
        ok += v.success
        if v.position_error is not None:
            pos.append(v.position_error / v.length)
            ang.append(v.angle_error)
        ce = [e / v.length for e in v.contact_errors if e is not None]
        if ce:
            con.append(max(ce))
        if v.min_margin is not None:
            marg.append(v.min_margin)
    def stat(x):
        return (f"{np.median(x):.2e} / {np.max(x):.2e}" if x else "-")
    return {"system": name, "goals": n, "success": f"{ok}/{n}", "position": stat(pos),
            "angle": stat(ang), "contact": stat(con),
            "min margin": f"{min(marg):.3g}" if marg else "-",
            "plan s (med)": f"{np.median(t_plan):.3g}" if t_plan else "-",
            "verify s (med)": f"{np.median(t_ver):.3g}" if t_ver else "-"}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="5 goals per system")
    ap.add_argument("--goals", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--systems", nargs="*", default=list(SYSTEMS), choices=list(SYSTEMS))
    a = ap.parse_args()
    n = 5 if a.quick else a.goals
    rows = [run(s, n, a.seed) for s in a.systems]
    keys = list(rows[0])
    widths = [max(len(k), *(len(str(r[k])) for r in rows)) for k in keys]
    print(" | ".join(k.ljust(w) for k, w in zip(keys, widths, strict=True)))
    print("-|-".join("-" * w for w in widths))
    for r in rows:
        print(" | ".join(str(r[k]).ljust(w) for k, w in zip(keys, widths, strict=True)))
    print("errors: median / worst; position and contact relative to L, angle in rad")


if __name__ == "__main__":
    main()
