"""The stability row of ``dexkin bench``: grasps per second, batched and reference, one run.

:func:`dexkin.stability.batched.benchmark` on random grasps with 8-edge cones (4 contacts;
5 as well in the full run): the exact Ferrari–Canny ε₁ of :func:`~dexkin.stability.batched.
epsilon_batch` on the whole batch (grasps that are not force closure go to the reference
Qhull path, as their exact negative ε needs the full hull), the same on the force-closure
grasps alone, with ``positive_part=True`` (max(ε, 0), which the kernel settles for every grasp),
and the reference :func:`~dexkin.stability.ferrari_canny` one grasp at a time; likewise the
force-closure margin (batched ray through the hull against the reference LP).
"""

from __future__ import annotations

from typing import Any

from dexkin.app.bench_rows import Section

__all__ = ["STABILITY_SECTION", "format_stability", "measure_stability"]


def measure_stability(quick: bool = False) -> dict[str, dict[str, float]]:
    """``{"4_contacts": {...grasps/s keys of stability.batched.benchmark...}, ...}``."""
    from dexkin.stability.batched import benchmark

    if quick:
        return {"4_contacts": benchmark(4, n_grasps=300, n_reference=10, repeats=1)}
    return {f"{m}_contacts": benchmark(m, n_grasps=2000, n_reference=40, repeats=3)
            for m in (4, 5)}


def format_stability(value: dict[str, dict[str, Any]]) -> str:
    """The table lines of :func:`measure_stability`'s result."""
    lines = ["stability, grasps/s (8-edge cones): exact eps_1 batched (mix / force-closure "
             "only / positive part) vs reference; margin batched (exact / positive part) vs "
             "reference LP:"]
    for key, r in value.items():
        lines.append(
            f"  {key.replace('_', ' ')}: eps {r['batched_grasps_per_s']:.0f} / "
            f"{r['batched_force_closure_only_grasps_per_s']:.0f} / "
            f"{r['batched_positive_part_grasps_per_s']:.0f} vs {r['reference_grasps_per_s']:.0f};"
            f" margin {r['force_closure_batch_grasps_per_s']:.0f} / "
            f"{r['force_closure_batch_positive_part_grasps_per_s']:.0f} vs "
            f"{r['force_closure_grasps_per_s']:.0f}  (force closure "
            f"{100 * r['fraction_force_closure']:.0f} %, max |Δε| {r['max_abs_difference']:.1e})")
    return "\n".join(lines)


#: The :class:`~dexkin.app.bench.Section` of this row.
STABILITY_SECTION = Section("stability_grasps_per_s", measure_stability, format_stability)
