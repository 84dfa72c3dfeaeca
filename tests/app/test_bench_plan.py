"""The planning row of dexkin bench: its system is the planning benchmark's, its numbers real."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from dexkin.app.bench import SECTIONS, format_table, run_benchmark
from dexkin.app.bench_plan import PLAN_SECTION, two_plates

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_planning.py"


def _bench_planning():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("bench_planning", BENCH)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("bench_planning", mod)
    spec.loader.exec_module(mod)
    return mod


def test_the_system_is_the_planning_benchmarks_two_flat_fingertips() -> None:
    ref = _bench_planning().SYSTEMS["two_flat_fingertips"]()
    g, st, goal = two_plates()
    assert [c.model.name for c in g.contacts] == [c.model.name for c in ref.grasp.contacts]
    assert [c.friction for c in g.contacts] == [c.friction for c in ref.grasp.contacts]
    assert [type(c.surface) for c in g.contacts] == [type(c.surface) for c in ref.grasp.contacts]
    assert repr(g.object_surface) == repr(ref.grasp.object_surface)
    assert [repr(c.surface) for c in g.contacts] == [repr(c.surface) for c in ref.grasp.contacts]
    np.testing.assert_array_equal(st.eta, ref.state.eta)
    np.testing.assert_array_equal(st.object_pose, ref.state.object_pose)
    r1, r2 = np.random.default_rng(0), np.random.default_rng(0)
    for _ in range(3):
        a, b = goal(r1), ref.goal(r2)
        np.testing.assert_array_equal(a.object_pose, b.object_pose)
        for k in range(2):
            np.testing.assert_array_equal(a.alpha_o(k), b.alpha_o(k))


def test_the_row_is_a_bench_section_and_formats_its_numbers() -> None:
    assert PLAN_SECTION in SECTIONS and PLAN_SECTION.key == "plan_s_median"
    line = PLAN_SECTION.format({"two_plates": {"cpu_s_median": 0.5, "cpu_s_max": 0.75,
                                               "wall_s_median": 0.625, "goals": 3}})
    assert line == ("plan, ball between two plates: 0.50 s CPU median per plan (worst 0.75 s, "
                    "wall median 0.62 s, 3 goals)")


@pytest.mark.slow
def test_run_benchmark_reports_plan_s_median() -> None:
    """The row times real plans (quick: 3 goals, ~1 s each)."""
    assert PLAN_SECTION in SECTIONS and PLAN_SECTION.key == "plan_s_median"
    res = run_benchmark(quick=True, sizes=(1,), hands=(), sections=(PLAN_SECTION,))
    row = res["plan_s_median"]["two_plates"]
    assert row["goals"] == 3
    assert 0 < row["cpu_s_median"] <= row["cpu_s_max"] and row["wall_s_median"] > 0
    text = format_table(res, sections=(PLAN_SECTION,))
    assert "plan, ball between two plates:" in text and "3 goals" in text
