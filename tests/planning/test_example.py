"""examples/plan_ball_on_table.py runs (quick mode) and writes its plan."""

from __future__ import annotations

import runpy
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "plan_ball_on_table.py"


def test_example_plans_and_verifies(tmp_path, capsys) -> None:
    ns = runpy.run_path(str(EXAMPLE))
    assert ns["main"](["--quick", "--out", str(tmp_path / "p.npz")]) == 0
    out = capsys.readouterr().out
    assert "independent run: success" in out and (tmp_path / "p.npz").exists()
