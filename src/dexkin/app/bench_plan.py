"""The planning row of ``dexkin bench``: seconds per plan of the ball between two plates.

The system is the planning benchmark's ``two_flat_fingertips`` (benchmarks/bench_planning.py;
tests/app/test_bench_plan.py checks that the two agree): a unit ball between two free flat
fingertips, pure rolling with friction (μ 0.5, torsional 0.02), goals an object pose and both
contact points, antipodal (so that the straight plan keeps force closure), drawn from
``numpy.random.default_rng(0)`` in order.  Each goal is planned by :func:`dexkin.planning.plan`
(its reachability test included, ``simulate=False`` as in the planning benchmark: the planner's
own run that watches force closure still runs); reported are the median and the worst CPU time
of this process per plan (and the median wall clock), over 3 goals (``quick``) or 7.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from dexkin.app.bench_rows import Section

__all__ = ["PLAN_SECTION", "format_plan", "measure_plan", "two_plates"]


def two_plates() -> tuple[Any, Any, Callable[[np.random.Generator], Any]]:
    """``(grasp, start, goal(rng))`` of the ball between two plates (module doc)."""
    from dexkin.contact.models import get_contact_model
    from dexkin.fingers import FreeFinger
    from dexkin.grasp import Friction, Grasp, SurfaceContact
    from dexkin.lie import se3
    from dexkin.planning import Goal
    from dexkin.surfaces import Plane, Sphere

    fr = Friction(0.5, torsional=0.02)
    contacts = [SurfaceContact(f, get_contact_model("pure_rolling"), surface=Plane(), friction=fr)
                for f in ("left", "right")]
    g = Grasp([FreeFinger("left"), FreeFinger("right")], contacts, object_surface=Sphere(1.0))
    st = g.state(np.eye(4), eta=np.array([[0.1, 0.0, 0.2, 0.3, 0.0],
                                          [-0.1, np.pi, 0.1, -0.4, 0.7]]))

    def goal(rng: np.random.Generator) -> Goal:
        V = np.r_[rng.uniform(-0.5, 0.5, 3), rng.normal(size=3) * 0.6]
        a1 = np.array([rng.uniform(-0.6, 0.6), rng.uniform(-np.pi, np.pi)])
        a2 = np.array([-a1[0], a1[1] + np.pi], dtype=np.float64)
        return Goal(object_pose=se3.exp(V), contacts=(a1, a2))
    return g, st, goal


def measure_plan(quick: bool = False) -> dict[str, dict[str, float]]:
    """``{"two_plates": {"cpu_s_median", "cpu_s_max", "wall_s_median", "goals"}}``."""
    from dexkin.planning import plan

    g, st, goal = two_plates()
    rng = np.random.default_rng(0)
    n = 3 if quick else 7
    cpu: list[float] = []
    wall: list[float] = []
    for _ in range(n):
        gl = goal(rng)
        t0, c0 = time.perf_counter(), time.process_time()
        plan(g, st, gl, simulate=False)
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - t0)
    return {"two_plates": {"cpu_s_median": float(np.median(cpu)), "cpu_s_max": max(cpu),
                           "wall_s_median": float(np.median(wall)), "goals": n}}


def format_plan(value: dict[str, dict[str, float]]) -> str:
    """The table line of :func:`measure_plan`'s result."""
    r = value["two_plates"]
    return (f"plan, ball between two plates: {r['cpu_s_median']:.2f} s CPU median per plan "
            f"(worst {r['cpu_s_max']:.2f} s, wall median {r['wall_s_median']:.2f} s, "
            f"{int(r['goals'])} goals)")


#: The :class:`~dexkin.app.bench.Section` of this row (``plan_s_median``).
PLAN_SECTION = Section("plan_s_median", measure_plan, format_plan)
