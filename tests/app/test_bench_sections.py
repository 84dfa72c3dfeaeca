"""``dexkin bench``'s other rows: each a Section measured in the same run (issue 15, item 6)."""

from __future__ import annotations

import json

from dexkin.app.bench import SECTIONS, Section, format_table, loadavg, run_benchmark


def test_a_section_is_measured_and_formatted_in_the_same_run() -> None:
    calls: list[bool] = []

    def measure(quick: bool) -> dict[str, float]:
        calls.append(quick)
        return {"demo_us_per_step": 1.5}

    demo = Section("demo_row", measure, lambda v: f"demo row: {v['demo_us_per_step']} µs/step")
    res = run_benchmark(quick=True, sizes=(1, 4), hands=(), sections=(demo,))
    assert calls == [True] and res["demo_row"] == {"demo_us_per_step": 1.5}
    json.dumps(res)
    text = format_table(res, sections=(demo,))
    assert "demo row: 1.5 µs/step" in text and "Machine: " in text
    assert "demo row" not in format_table(res, sections=())
    assert all(isinstance(s, Section) for s in SECTIONS)


def test_loadavg_reads_proc() -> None:
    load = loadavg()
    assert load is None or (len(load) == 3 and all(x >= 0 for x in load))
