"""The simulation row of dexkin bench: its scenario is the shipped example, its numbers real."""

from __future__ import annotations

from pathlib import Path

import yaml

from dexkin.app.bench import SECTIONS, format_table, run_benchmark
from dexkin.app.bench_simulate import SECTION3_SCENARIO, SIMULATE_SECTION, measure_simulate

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_the_section3_case_is_the_shipped_example() -> None:
    with open(EXAMPLES / "paper_section3.yaml", encoding="utf-8") as f:
        assert yaml.safe_load(f) == SECTION3_SCENARIO


def test_the_row_measures_both_paths_and_is_a_bench_section() -> None:
    assert SIMULATE_SECTION in SECTIONS
    r = measure_simulate(quick=True)
    assert set(r) == {"section3_object", "four_finger_16dof_projected_joint"}
    for row in r.values():
        assert row["reference"] > 0 and row["batch"] > 0 and row["batch_size"] == 100
        assert row["speedup"] == row["reference"] / row["batch"]
    text = SIMULATE_SECTION.format(r)
    assert text.splitlines()[0].startswith("simulate, CPU µs per state and step")
    assert len(text.splitlines()) == 3


def test_run_benchmark_reports_the_row() -> None:
    res = run_benchmark(quick=True, sizes=(1,), hands=(), sections=(SIMULATE_SECTION,))
    assert set(res["simulate_us_per_step"]) == {"section3_object",
                                                "four_finger_16dof_projected_joint"}
    assert "simulate, CPU µs per state and step" in format_table(res, sections=(SIMULATE_SECTION,))
