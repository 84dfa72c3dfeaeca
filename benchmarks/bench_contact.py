"""Throughput of the contact-kinematics hot paths, batched.  Prints a table.

Run:  python benchmarks/bench_contact.py [--sizes 1 100 10000] [--repeat 5]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from dexkin.contact import ContactPair, PureRolling, contact_jacobian, locate_contact, montana
from dexkin.lie import se3
from dexkin.surfaces import Ellipsoid, Plane, Sphere, Torus


def best_time(fn: Callable[[], object], repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 100, 10_000])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    print(f"{'case':<34} {'batch':>7} {'total [ms]':>11} {'per item [us]':>14}")
    for n in args.sizes:
        for name, t in bench_size(n, args.repeat, rng).items():
            print(f"{name:<34} {n:>7} {1e3 * t:>11.3f} {1e6 * t / n:>14.3f}")


def bench_size(n: int, repeat: int, rng: np.random.Generator) -> dict[str, float]:
    pairs = {"sphere-plane": ContactPair(Sphere(1.0), Plane()),
             "ellipsoid-torus": ContactPair(Ellipsoid(1.0, 0.8, 0.6), Torus(0.5, 0.2))}
    eta = np.concatenate([rng.uniform(-1, 1, (n, 4)), rng.uniform(-3, 3, (n, 1))], -1)
    V = rng.normal(size=(n, 6))
    xi = rng.normal(size=(n, 6))
    cases: dict[str, Callable[[], object]] = {"se3.exp + log": lambda: se3.log(se3.exp(xi))}
    for name, pair in pairs.items():
        cases[f"{name}: g_fo"] = lambda p=pair: p.g_fo(eta)
        cases[f"{name}: J_c"] = lambda p=pair: contact_jacobian(p, eta)
        cases[f"{name}: montana"] = lambda p=pair: montana(p, eta, V)
        cases[f"{name}: J_gc pure rolling"] = lambda p=pair: PureRolling().jacobian(p, eta)
    g_sp = pairs["sphere-plane"].g_fo(eta)
    g_et = pairs["ellipsoid-torus"].g_fo(eta)
    cases["sphere-plane: locate (closed form)"] = lambda: locate_contact(
        pairs["sphere-plane"], g_sp)
    cases["ellipsoid-torus: locate (Newton)"] = lambda: locate_contact(
        pairs["ellipsoid-torus"], g_et, initial=eta + 0.01)
    return {name: best_time(fn, repeat) for name, fn in cases.items()}


if __name__ == "__main__":
    main()
