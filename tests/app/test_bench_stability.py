"""The stability row of dexkin bench: a bench section formatting real measurements."""

from __future__ import annotations

from dexkin.app.bench import SECTIONS
from dexkin.app.bench_stability import STABILITY_SECTION, format_stability
from dexkin.stability.batched import benchmark


def test_the_row_is_a_section_and_formats_a_real_measurement() -> None:
    assert STABILITY_SECTION in SECTIONS and STABILITY_SECTION.key == "stability_grasps_per_s"
    r = benchmark(4, n_grasps=24, n_reference=3, repeats=1)
    assert r["max_abs_difference"] <= 1e-9  # batched ε equals the reference on those grasps
    for k in ("batched_grasps_per_s", "reference_grasps_per_s",
              "force_closure_batch_grasps_per_s", "force_closure_grasps_per_s"):
        assert r[k] > 0
    lines = format_stability({"4_contacts": r}).splitlines()
    assert lines[0].startswith("stability, grasps/s (8-edge cones)")
    assert lines[1].startswith("  4 contacts: eps ") and "vs" in lines[1]
