"""``dexkin grasp-cache`` through a local typer app (the command's registration is the CLI's)."""

from __future__ import annotations

import json

import pytest
import typer
from typer.testing import CliRunner

from dexkin.app.grasp_cache import MAX_COUNT, load_grasp_cache
from dexkin.cli import grasp_cache as cli_module
from dexkin.cli.grasp_cache import grasp_cache_command

SCENARIO = "examples/hand_three_finger_sphere.yaml"

app = typer.Typer()
app.command()(grasp_cache_command)
runner = CliRunner()


def _run(*args: str):
    return runner.invoke(app, [SCENARIO, *args])


def test_writes_the_cache_and_reports_the_tries(tmp_path) -> None:
    out = tmp_path / "grasps.npz"
    r = _run("--count", "4", "--out", str(out), "--seed", "2")
    assert r.exit_code == 0, r.output
    cache = load_grasp_cache(out)
    assert len(cache) == 4
    meta = cache.metadata
    assert f"grasp cache: 4 verified stable grasps of {meta['name']!r}" in r.stdout
    assert f"tried       {meta['tried']} candidates (seed 2)" in r.stdout
    # never over an existing file without --force (before any sampling)
    again = _run("--count", "4", "--out", str(out))
    assert again.exit_code == 2
    assert again.stderr.count("\n") == 1 and "exists" in again.stderr
    forced = _run("--count", "3", "--out", str(out), "--force", "--json")
    assert forced.exit_code == 0, forced.output
    data = json.loads(forced.stdout)
    assert data["count"] == 3 and data["tried"] >= 3 and data["out"] == str(out)
    assert len(load_grasp_cache(out)) == 3


@pytest.mark.parametrize(("args", "message"), [
    (("--count", "0"), "--count must be an integer >= 1; got 0"),
    (("--count", str(MAX_COUNT + 1)), f"--count must be an integer <= {MAX_COUNT}"),
    (("--count", "many"), "--count: cannot read 'many' as an integer"),
    ((), "--count is required"),
    (("--count", "2", "--seed", "-1"), "--seed must be an integer >= 0"),
    (("--count", "2", "--theta-sigma", "0"), "--theta-sigma must be positive"),
    (("--count", "50", "--max-tries", "5"), "fewer than the 50 asked for"),
])
def test_impossible_requests_are_one_line_errors(tmp_path, args, message) -> None:
    out = tmp_path / "g.npz"
    r = _run(*args, "--out", str(out))
    assert r.exit_code == 2, r.output
    assert r.stderr.startswith("error: ") and r.stderr.count("\n") == 1
    assert message in r.stderr
    assert not out.exists()


def test_count_bound_matches_the_library() -> None:
    assert cli_module.MAX_COUNT == MAX_COUNT
