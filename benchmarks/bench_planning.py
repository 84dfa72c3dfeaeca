"""Planning benchmark: random reachable goals with fixed seeds, per system.

    python benchmarks/bench_planning.py                  # 50 goals per system, every system
    python benchmarks/bench_planning.py --quick          # 5 goals per system
    python benchmarks/bench_planning.py --systems ball_on_plane --goals 20 --jobs 2
    python benchmarks/bench_planning.py --systems three_finger_hand --no-path-cost

Every plan is verified by an independent run (:func:`dexkin.planning.verify_plan`, twice the
planner's steps).  Printed per system: success rate, median and worst final errors (object
position relative to L, orientation in rad, contact points as arc length relative to L — the
largest over the contacts with a goal, α_o and α_f), the smallest force-closure margin along the
verification runs (systems with friction), planning time (the planner, including its
reachability test and — with friction — its own simulation that watches force closure) and
verification time (medians and worst; wall clock and CPU time, which depends less on the
machine's load), and the object's path length over its net motion along the verification run
(rotation and translation, :class:`~dexkin.planning.verify.ObjectPath`).

**Adding a system** (e.g. an articulated 3-finger hand): write a function that returns a
:class:`System` — the grasp, a start state and ``goal(rng) -> Goal`` drawing one random
*reachable* goal — and add it to :data:`SYSTEMS`.  Goals are drawn from
``numpy.random.default_rng(seed)`` in order, so a system's goals are fixed by the seed.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from typing import NamedTuple

import numpy as np

from dexkin.contact import ContactPair
from dexkin.fingers import FreeFinger, SerialChain
from dexkin.grasp import Friction, Grasp, GraspState, SurfaceContact
from dexkin.lie import se3, so3
from dexkin.planning import Goal, Tolerance, plan, sample_reachable_goal, verify_plan
from dexkin.surfaces import Plane, Sphere, Surface


class System(NamedTuple):
    """One benchmark system.

    Attributes:
        grasp: the grasp.
        state: the start state (every goal is planned from it).
        goal: draws one random reachable goal from a generator.
        about: one line describing the system and its goals.
    """

    grasp: Grasp
    state: GraspState
    goal: Callable[[np.random.Generator], Goal]
    about: str


def sphere_alpha(b: np.ndarray) -> np.ndarray:
    """α = (u, v) of the unit vector b on a Sphere's chart (u latitude, v minus longitude)."""
    return np.array([math.asin(float(np.clip(b[2], -1.0, 1.0))), math.atan2(-b[1], b[0])])


def _cap_direction(rng: np.random.Generator, max_angle: float) -> np.ndarray:
    """A unit vector uniformly distributed within max_angle of +z."""
    z = rng.uniform(math.cos(max_angle), 1.0)
    a = rng.uniform(-math.pi, math.pi)
    r = math.sqrt(1.0 - z * z)
    return np.array([r * math.cos(a), r * math.sin(a), z])


def _random_table_pose(rng: np.random.Generator, rho: float) -> np.ndarray:
    R = so3.exp(rng.normal(size=3))
    return se3.from_rotation_translation(R, [*rng.uniform(-3 * rho, 3 * rho, 2), rho])


# ---------------------------------------------------------------------------- systems
def ball_on_plane(rho: float = 0.5) -> System:
    """A ball on a table (one pure-rolling contact); goals: any pose on the table."""
    g = Grasp([SerialChain([], name="table")],
              [SurfaceContact("table", "pure_rolling", Plane())], object_surface=Sphere(rho))
    eta0 = np.array([[0.3, -0.4, 0.0, 0.0, 0.2]])
    st = g.state(ContactPair(Sphere(rho), Plane()).g_fo(eta0[0]), [np.zeros(0)], eta=eta0)

    def goal(rng: np.random.Generator) -> Goal:
        return Goal(object_pose=_random_table_pose(rng, rho))
    return System(g, st, goal, "ball on a table; goal: ball pose (position, orientation)")


def flat_finger_plane(rho: float = 0.5, mu: float = 0.8) -> System:
    """A ball between a table and a flat free finger above it (both pure rolling, friction);
    goals: any ball pose on the table and a finger contact point on the ball whose world
    normal is within 60° of the vertical at the goal."""
    fr = Friction(mu, torsional=0.02)
    g = Grasp([SerialChain([], name="table"), FreeFinger("finger")],
              [SurfaceContact("table", "pure_rolling", surface=Plane(), friction=fr),
               SurfaceContact("finger", "pure_rolling", surface=Plane(), friction=fr)],
              object_surface=Sphere(rho))
    eta0 = np.array([0.3, -0.4, 0.0, 0.0, 0.2])
    g_po = ContactPair(Sphere(rho), Plane()).g_fo(eta0)  # the table frame is the palm
    n1 = so3.exp(np.array([0.35, 0.0, 0.0])) @ np.array([0.0, 0.0, 1.0])  # 20° off the top
    eta1 = np.r_[sphere_alpha(g_po[:3, :3].T @ n1), 0.1, -0.2, 0.4]
    st = g.state(g_po, [np.zeros(0), None], eta=np.array([eta0, eta1]))

    def goal(rng: np.random.Generator) -> Goal:
        pose = _random_table_pose(rng, rho)
        n = _cap_direction(rng, math.radians(60))
        return Goal(object_pose=pose, contacts=[None, sphere_alpha(pose[:3, :3].T @ n)])
    return System(g, st, goal, f"ball between a table and a flat finger (mu {mu}); goal: ball "
                               "pose and the finger's point on the ball (within 60° of the top)")


def two_fingertips(friction: bool = False, tip: Surface | None = None) -> System:
    """A unit ball between two free fingertips (spherical, radius 0.2, unless ``tip``), pure
    rolling; goals: an object pose and both contact points on the ball (antipodal with
    friction, so that the straight plan keeps force closure)."""
    fr = Friction(0.5, torsional=0.02) if friction else None
    tip = tip or Sphere(0.2)
    fingers = [FreeFinger("left"), FreeFinger("right")]
    contacts = [SurfaceContact(f, "pure_rolling", surface=tip, friction=fr)
                for f in ("left", "right")]
    g = Grasp(fingers, contacts, object_surface=Sphere(1.0))
    eta = np.array([[0.1, 0.0, 0.2, 0.3, 0.0], [-0.1, np.pi, 0.1, -0.4, 0.7]])
    st = g.state(np.eye(4), eta=eta)

    def goal(rng: np.random.Generator) -> Goal:
        V = np.r_[rng.uniform(-0.5, 0.5, 3), rng.normal(size=3) * 0.6]
        a1 = np.array([rng.uniform(-0.6, 0.6), rng.uniform(-np.pi, np.pi)])
        if friction:  # antipodal goals: the straight path keeps force closure
            a2 = np.array([-a1[0], a1[1] + np.pi])
        else:
            a2 = np.array([rng.uniform(-0.6, 0.6), rng.uniform(-np.pi, np.pi)])
        return Goal(object_pose=se3.exp(V), contacts=[a1, a2])
    kind = "flat" if isinstance(tip, Plane) else "spherical"
    return System(g, st, goal, f"unit ball between two free {kind} fingertips"
                               f"{' with friction' if friction else ''}; goal: pose and both "
                               "contact points")


def three_finger_hand() -> System:
    """The shipped 3-finger URDF hand (3 revolute joints per finger, spherical tips, point
    contacts with friction) holding a ball (examples/hand_three_finger_rolling.yaml); goals:
    object pose and all three contact points at once, drawn by
    :func:`~dexkin.planning.sample_reachable_goal` (random commands whose path keeps joint
    limits, charts and force closure; the planner is not told them), tolerance 1e-5."""
    from pathlib import Path

    from dexkin.app import build_scenario
    from dexkin.io import load_scenario

    root = Path(__file__).resolve().parents[1]
    b = build_scenario(load_scenario(root / "examples" / "hand_three_finger_rolling.yaml"))
    tol = Tolerance(1e-5, 1e-5, 1e-5)

    def goal(rng: np.random.Generator) -> Goal:
        return sample_reachable_goal(b.grasp, b.state, rng, kind="full", tolerance=tol)
    return System(b.grasp, b.state, goal, "3-finger URDF hand (9 joints, spherical tips, "
                                          "point contacts mu 0.8) on a ball; goal: pose and all "
                                          "three contact points (general shooting planner)")


#: name → builder; add a system by adding a function here.
SYSTEMS: dict[str, Callable[[], System]] = {
    "ball_on_plane": ball_on_plane,
    "flat_finger_plane": flat_finger_plane,
    "two_flat_fingertips": lambda: two_fingertips(True, Plane()),
    "two_fingertips": two_fingertips,
    "two_fingertips_friction": lambda: two_fingertips(True),
    "three_finger_hand": three_finger_hand,
}


# ---------------------------------------------------------------------------- running
def run(name: str, n: int, seed: int, path_cost: bool = True) -> dict[str, str]:
    """Plan and verify n goals of one system; one row of the table (``path_cost``: the
    shooting planner's, :class:`~dexkin.planning.ShootingOptions`)."""
    sysm = SYSTEMS[name]()
    g, st = sysm.grasp, sysm.state
    rng = np.random.default_rng(seed)
    ok = 0
    pos: list[float] = []
    ang: list[float] = []
    con: list[float] = []
    marg: list[float] = []
    t_plan: list[float] = []
    t_ver: list[float] = []
    c_plan: list[float] = []
    c_ver: list[float] = []
    rot_ratio: list[float] = []
    tra_ratio: list[float] = []
    for i in range(n):
        goal = sysm.goal(rng)
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            p = plan(g, st, goal, simulate=False, search={"path_cost": path_cost})
        except Exception as exc:  # a failure is counted, reported and the benchmark goes on
            print(f"  {name} goal {i}: planning failed: {exc}", file=sys.stderr)
            continue
        t_plan.append(time.perf_counter() - t0)
        c_plan.append(time.process_time() - c0)
        t0, c0 = time.perf_counter(), time.process_time()
        v = verify_plan(g, st, p)
        t_ver.append(time.perf_counter() - t0)
        c_ver.append(time.process_time() - c0)
        rr, tr = v.object_path.ratios()
        if rr is not None:
            rot_ratio.append(rr)
        if tr is not None:
            tra_ratio.append(tr)
        ok += v.success
        if not v.success:
            print(f"  {name} goal {i}: verification failed: {v.reason}", file=sys.stderr)
        if v.position_error is not None and v.angle_error is not None:
            pos.append(v.position_error / v.length)
            ang.append(v.angle_error)
        ce = [e / v.length for e in (*v.contact_errors, *v.finger_contact_errors)
              if e is not None]
        if ce:
            con.append(max(ce))
        if v.min_margin is not None:
            marg.append(v.min_margin)

    def stat(x: list[float], fmt: str = ".2e") -> str:
        return f"{np.median(x):{fmt}} / {np.max(x):{fmt}}" if x else "-"
    return {"system": name, "success": f"{ok}/{n}", "position": stat(pos), "angle": stat(ang),
            "contact": stat(con), "min margin": f"{min(marg):.3g}" if marg else "-",
            "path/net rot": stat(rot_ratio, ".3g"), "path/net transl": stat(tra_ratio, ".3g"),
            "plan s": stat(t_plan, ".3g"), "plan cpu s": stat(c_plan, ".3g"),
            "verify s": stat(t_ver, ".3g"), "verify cpu s": stat(c_ver, ".3g")}


def _run(args: tuple[str, int, int, bool]) -> dict[str, str]:
    return run(*args)


def main(argv: list[str] | None = None) -> None:
    """Command line (module doc)."""
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="5 goals per system")
    ap.add_argument("--goals", type=int, default=50, help="goals per system (default 50)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--systems", nargs="*", default=list(SYSTEMS), choices=list(SYSTEMS))
    ap.add_argument("--jobs", type=int, default=1, help="systems run in parallel processes")
    ap.add_argument("--no-path-cost", action="store_true",
                    help="the shooting planner without its path cost (ShootingOptions.path_cost)")
    a = ap.parse_args(argv)
    n = 5 if a.quick else a.goals
    jobs = [(s, n, a.seed, not a.no_path_cost) for s in a.systems]
    if a.jobs > 1:
        with ProcessPoolExecutor(a.jobs) as ex:
            rows = list(ex.map(_run, jobs))
    else:
        rows = [_run(j) for j in jobs]
    keys = list(rows[0])
    widths = [max(len(k), *(len(str(r[k])) for r in rows)) for k in keys]
    print(" | ".join(k.ljust(w) for k, w in zip(keys, widths, strict=True)))
    print("-|-".join("-" * w for w in widths))
    for r in rows:
        print(" | ".join(str(r[k]).ljust(w) for k, w in zip(keys, widths, strict=True)))
    print(f"{n} goals per system, seed {a.seed}"
          f"{' (shooting without its path cost)' if a.no_path_cost else ''}; errors, path "
          "ratios, plan and verify times: median / worst; position and contact relative to L, "
          "angle in rad; min margin: "
          "smallest force-closure margin along the verification runs; path/net: the object's "
          "path length over its net motion in the verification run (rotation, translation); "
          "times wall clock (s) and CPU time of this process (cpu s)")
    for s in a.systems:
        print(f"  {s}: {SYSTEMS[s]().about}")


if __name__ == "__main__":
    main()
