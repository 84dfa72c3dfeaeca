"""Throughput of the contact-kinematics hot paths, batched.  Prints a table.

Run:  python benchmarks/bench_contact.py [--sizes 1 100 10000] [--repeat 5]

Every repetition of a case gets fresh inputs — new arrays with new random values, and a new
``ContactPair`` — built before its clock starts, so no repetition is served from a cache that an
earlier one filled (``ContactPair.geometry`` caches its last results by value: timing the same
inputs again measures a dictionary look-up, ~0.02 µs/item, not the kinematics).  Each case reports
the fastest of its fresh repetitions, in CPU time of this process (``time.process_time``), so
that the numbers do not grow when other programs load the machine (wall time does).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from dexkin.contact import ContactPair, PureRolling, contact_jacobian, locate_contact, montana
from dexkin.lie import se3
from dexkin.surfaces import Ellipsoid, Plane, Sphere, Torus

#: A case: ``make(r)`` builds repetition r's inputs (untimed) and returns the call to time.
Make = Callable[[int], Callable[[], object]]


def time_fresh(make: Make, repeat: int) -> float:
    """CPU seconds of the fastest of ``repeat`` calls, each on inputs made fresh by ``make(r)``."""
    best = np.inf
    for r in range(repeat):
        fn = make(r)
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 100, 10_000])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    print("CPU time per call, fastest of --repeat calls on fresh inputs")
    print(f"{'case':<34} {'batch':>7} {'total [ms]':>11} {'per item [us]':>14}")
    for n in args.sizes:
        for name, t in bench_size(n, args.repeat, rng).items():
            print(f"{name:<34} {n:>7} {1e3 * t:>11.3f} {1e6 * t / n:>14.3f}")


def _pairs() -> dict[str, ContactPair]:
    """New pair instances (empty caches)."""
    return {"sphere-plane": ContactPair(Sphere(1.0), Plane()),
            "ellipsoid-torus": ContactPair(Ellipsoid(1.0, 0.8, 0.6), Torus(0.5, 0.2))}


def cases(n: int, rng: np.random.Generator) -> dict[str, Make]:
    """The benchmark cases for a batch of n; every ``make(r)`` draws new inputs from ``rng``."""

    def eta() -> np.ndarray:
        return np.concatenate([rng.uniform(-1, 1, (n, 4)), rng.uniform(-3, 3, (n, 1))], -1)

    out: dict[str, Make] = {}

    def exp_log(r: int) -> Callable[[], object]:
        xi = rng.normal(size=(n, 6))
        return lambda: se3.log(se3.exp(xi))

    out["se3.exp + log"] = exp_log
    for name in _pairs():
        def g_fo(r: int, name: str = name) -> Callable[[], object]:
            p, e = _pairs()[name], eta()
            return lambda: p.g_fo(e)

        def j_c(r: int, name: str = name) -> Callable[[], object]:
            p, e = _pairs()[name], eta()
            return lambda: contact_jacobian(p, e)

        def mont(r: int, name: str = name) -> Callable[[], object]:
            p, e, V = _pairs()[name], eta(), rng.normal(size=(n, 6))
            return lambda: montana(p, e, V)

        def j_gc(r: int, name: str = name) -> Callable[[], object]:
            p, e = _pairs()[name], eta()
            return lambda: PureRolling().jacobian(p, e)

        out[f"{name}: g_fo"] = g_fo
        out[f"{name}: J_c"] = j_c
        out[f"{name}: montana"] = mont
        out[f"{name}: J_gc pure rolling"] = j_gc

    def locate_sp(r: int) -> Callable[[], object]:
        e = eta()
        g = _pairs()["sphere-plane"].g_fo(e)         # on another instance: the timed one is cold
        p = _pairs()["sphere-plane"]
        return lambda: locate_contact(p, g)

    def locate_et(r: int) -> Callable[[], object]:
        e = eta()
        g = _pairs()["ellipsoid-torus"].g_fo(e)
        p, guess = _pairs()["ellipsoid-torus"], e + 0.01
        return lambda: locate_contact(p, g, initial=guess)

    out["sphere-plane: locate (closed form)"] = locate_sp
    out["ellipsoid-torus: locate (Newton)"] = locate_et
    return out


def bench_size(n: int, repeat: int, rng: np.random.Generator) -> dict[str, float]:
    """Seconds per call (fastest fresh repetition) of every case at batch size n."""
    return {name: time_fresh(make, repeat) for name, make in cases(n, rng).items()}


if __name__ == "__main__":
    main()
