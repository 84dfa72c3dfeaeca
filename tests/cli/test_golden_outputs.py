"""The CLI's outputs on the shipped examples, byte for byte (tests/cli/golden_cases.py).

The default run diffs a few cases that cover every layer (scenario reading, the kinematics core,
the section 4 tests, stability, the solver, the integrator, file writing); all of them take ~3
minutes of one core, so the whole set runs with ``DEXKIN_GOLDEN=all`` (or ``python
tests/cli/golden_cases.py``), as it must before a change that moves code lands.
"""

from __future__ import annotations

import difflib
import importlib.util
import os
import sys
from pathlib import Path

import pytest


def _golden_module():  # type: ignore[no-untyped-def]
    """tests/cli/golden_cases.py (a script as well as the cases' module)."""
    path = Path(__file__).with_name("golden_cases.py")
    spec = importlib.util.spec_from_file_location("dexkin_golden_cases", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


_G = _golden_module()
CASES, GOLDEN, run_case, read_golden = _G.CASES, _G.GOLDEN, _G.run_case, _G.read_golden

DEFAULT_CASES = ("analyze_paper_section3", "analyze_hand_four_finger_ellipsoid_json",
                 "analyze_classic_point_contacts", "solve_twist_json", "simulate_csv")

SELECTED = tuple(CASES) if os.environ.get("DEXKIN_GOLDEN") == "all" else DEFAULT_CASES


def test_every_default_case_is_a_case() -> None:
    assert set(DEFAULT_CASES) <= set(CASES)
    assert all((GOLDEN / f"{name}.txt").exists() for name in CASES)


@pytest.mark.parametrize("name", SELECTED)
def test_output_unchanged(name: str, tmp_path: Path) -> None:
    got = run_case(name, tmp_path)
    want = read_golden(GOLDEN / f"{name}.txt")
    if got != want:
        diff = "\n".join(difflib.unified_diff(want.splitlines(), got.splitlines(), "golden",
                                              "now", lineterm="", n=1))
        pytest.fail(f"the output of `dexkin {' '.join(CASES[name])}` changed:\n{diff[:4000]}")
