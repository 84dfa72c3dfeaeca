"""``dexkin.io`` reads file formats only: it builds nothing and loads no analysis.

Reading a scenario needs the value types it names (rotations from ``dexkin.lie``, the chart
grammar of ``dexkin.surfaces``, the contact-model names of ``dexkin.contact``), nothing above
them: building a grasp, analysing, solving and simulating are ``dexkin.app``'s.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

#: Packages a reader of the scenario file has no use for.
ABOVE_THE_FORMAT = ("dexkin.app", "dexkin.cli", "dexkin.fingers", "dexkin.grasp",
                    "dexkin.analysis", "dexkin.fast", "dexkin.stability", "dexkin.trajectory",
                    "dexkin.planning", "dexkin.physics", "dexkin.viz")


def _loaded_after(code: str) -> list[str]:
    out = subprocess.run(
        [sys.executable, "-c", f"{code}\nimport json, sys\n"
         "print(json.dumps(sorted(m for m in sys.modules if m.startswith('dexkin'))))"],
        capture_output=True, text=True, check=True).stdout
    return list(json.loads(out))


def test_reading_a_scenario_loads_no_package_above_the_file_format() -> None:
    loaded = _loaded_after("from dexkin.io import load_scenario\n"
                           f"load_scenario({str(EXAMPLES / 'paper_section3.yaml')!r})")
    assert "dexkin.io.scenario_file" in loaded
    above = [m for m in loaded if m.startswith(ABOVE_THE_FORMAT)]
    assert not above, above


def test_building_is_the_application_layers() -> None:
    import dexkin.app
    import dexkin.io

    assert not hasattr(dexkin.io, "build_scenario") and hasattr(dexkin.app, "build_scenario")
    for name in ("analyze", "solve_motion", "simulate_scenario", "optimize_grasp"):
        assert not hasattr(dexkin.io, name) and hasattr(dexkin.app, name), name
