"""The shooting planner's search options: time limit, restarts and seed (API and CLI)."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dexkin.app.plan import load_goal
from dexkin.app.scenario import build_scenario
from dexkin.cli import app
from dexkin.io import load_scenario
from dexkin.planning import PlanningError, ShootingOptions, plan

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def rolling():  # type: ignore[no-untyped-def]
    b = build_scenario(load_scenario(EXAMPLES / "hand_three_finger_rolling.yaml"))
    goal = load_goal(EXAMPLES / "goals" / "three_finger_rolling.yaml").build()
    return b.grasp, b.state, goal


def test_a_time_limit_stops_the_search_with_the_reason(rolling) -> None:
    grasp, state, goal = rolling
    t0 = time.perf_counter()
    with pytest.raises(PlanningError, match=r"reached its time limit of 0\.001 s after 1 "
                                            r"restart\(s\) without converging \(best errors"):
        plan(grasp, state, goal, check_reachability=False,
             search={"time_limit": 1e-3, "restarts": 50})
    assert time.perf_counter() - t0 < 60.0  # one evaluation, not 50 restarts


@pytest.mark.parametrize("field, value", [("time_limit", 0.0), ("time_limit", -1.0),
                                          ("time_limit", float("nan")), ("time_limit", True),
                                          ("seed", -1), ("seed", 1.5), ("restarts", 0)])
def test_bad_search_options_are_refused(field: str, value: object) -> None:
    with pytest.raises(PlanningError, match=field):
        ShootingOptions(**{field: value})  # type: ignore[arg-type]


@pytest.mark.parametrize("args, message", [
    (["--restarts", "0"], "error: --restarts must be an integer >= 1; got 0"),
    (["--restarts", "many"], "error: --restarts: cannot read 'many' as an integer"),
    (["--seed", "-3"], "error: --seed must be an integer >= 0; got -3"),
    (["--time-limit", "0"], "error: --time-limit must be positive; got 0"),
    (["--time-limit", "inf"], "error: --time-limit must be a finite number; got inf"),
])
def test_cli_refuses_bad_search_options_in_one_line(tmp_path: Path, args: list[str],
                                                    message: str) -> None:
    r = CliRunner().invoke(app, ["plan", str(EXAMPLES / "hand_three_finger_rolling.yaml"),
                                 "--goal", str(EXAMPLES / "goals" / "three_finger_rolling.yaml"),
                                 "--out", str(tmp_path / "p.npz"), *args])
    assert r.exit_code == 2
    assert r.stderr.splitlines() == [message]
    assert not (tmp_path / "p.npz").exists()


def test_cli_time_limit_reaches_the_planner(tmp_path: Path) -> None:
    r = CliRunner().invoke(app, ["plan", str(EXAMPLES / "hand_three_finger_rolling.yaml"),
                                 "--goal", str(EXAMPLES / "goals" / "three_finger_rolling.yaml"),
                                 "--out", str(tmp_path / "p.npz"), "--time-limit", "0.001",
                                 "--restarts", "3", "--seed", "5"])
    assert r.exit_code == 2, r.output
    assert "time limit of 0.001 s" in r.stderr and len(r.stderr.splitlines()) == 1
