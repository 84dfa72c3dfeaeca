"""benchmarks/bench_contact.py times the kinematics, not cache hits (issue 13, item 17).

``ContactPair.geometry`` caches its last results by value; a benchmark that repeats the same
inputs measures the look-up (0.018 µs/item reported against ≈5 µs computed).  The check: during
the timed calls, no call reads a contact geometry that an earlier timed call asked for (same pair
instance and same η bytes), i.e. every timed call computes.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from dexkin.contact import ContactPair

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_contact.py"


@pytest.fixture(scope="module")
def bench() -> Any:
    spec = importlib.util.spec_from_file_location("bench_contact_under_test", BENCH)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def test_no_timed_call_reuses_an_earlier_calls_geometry(bench: Any,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    """The clock is read before and after each timed call: those reads delimit the calls."""
    seen: dict[tuple[int, bytes], int] = {}   # geometry key -> index of the timed call
    reused: list[int] = []
    state = {"call": -1, "timing": False}
    kept: list[ContactPair] = []              # alive, so that no id() is recycled
    original = ContactPair.geometry

    def geometry(self: ContactPair, eta: Any) -> Any:
        if state["timing"]:
            kept.append(self)
            key = (id(self), np.asarray(eta, dtype=float).tobytes())
            first = seen.setdefault(key, int(state["call"]))
            if first != state["call"]:
                reused.append(first)
        return original(self, eta)

    def clock() -> float:
        if not state["timing"]:
            state["call"] = int(state["call"]) + 1
        state["timing"] = not state["timing"]
        return float(state["call"])

    monkeypatch.setattr(ContactPair, "geometry", geometry)
    monkeypatch.setattr(bench, "time", SimpleNamespace(perf_counter=clock, process_time=clock))
    times = bench.bench_size(4, 3, np.random.default_rng(0))
    assert state["call"] + 1 == 3 * len(times)   # every case timed 3 times
    assert reused == [], f"{len(reused)} timed calls were served from an earlier call's cache"
    assert len(seen) >= 3 * 8, "the 8 pair cases evaluate contact geometry in every timed call"


def test_bench_size_runs_and_reports_every_case(bench: Any) -> None:
    times = bench.bench_size(3, 2, np.random.default_rng(1))
    assert len(times) == 11
    assert all(np.isfinite(t) and t > 0 for t in times.values())
