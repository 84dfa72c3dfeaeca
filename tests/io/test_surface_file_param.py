"""The ``file`` kind of scenario surface parameter (issue 16: meshes named by a scenario).

A surface type registered here, whose builder reads a radius from a small text file, stands in
for the mesh: the file name is resolved against the scenario file's folder, checked (an
existing regular file of at most MAX_SURFACE_FILE_BYTES bytes) when the scenario is read, and
the builder gets an absolute pathlib.Path.  Bad names give one-line ScenarioErrors (and from the
CLI one line on stderr, exit status 2).
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from dexkin.app import analyze, build_scenario
from dexkin.cli import app
from dexkin.exceptions import ArgumentError
from dexkin.io import ScenarioError, load_scenario, scenario_from_metadata, scenario_from_yaml
from dexkin.io.scenario_surfaces import MAX_SURFACE_FILE_BYTES
from dexkin.surfaces import Sphere
from dexkin.surfaces.registry import Param, surface_registered

#: The paths the builder was called with (a test's own record of what io passed on).
CALLS: list[Any] = []


class RadiusFileSphere(Sphere):
    """A sphere whose radius is the number in a text file (times ``scale``)."""

    @classmethod
    def from_file(cls, file: Path, scale: float = 1.0) -> RadiusFileSphere:
        CALLS.append(file)
        return cls(float(file.read_text()) * scale)


@pytest.fixture(autouse=True)
def radius_file_type() -> Iterator[None]:
    CALLS.clear()
    with surface_registered(RadiusFileSphere, "radius_file", Param("file", "file"),
                            Param("scale", "positive", 1.0), build=RadiusFileSphere.from_file):
        yield


SCENARIO = """\
object:
  surface: {{type: radius_file, file: {file}{extra}}}
fingers:
  - {{name: left, type: free, surface: {{type: sphere, radius: 0.2}}}}
  - {{name: right, type: free, surface: {{type: sphere, radius: 0.2}}}}
contacts:
  - {{finger: left, model: pure_rolling, eta: {{alpha_o: [0.1, 0.2], alpha_f: [0, 0], psi: 0}}}}
  - {{finger: right, model: pure_rolling, eta: {{alpha_o: [0, 2.1], alpha_f: [0, 0], psi: 0}}}}
"""


def scenario(file: str, extra: str = "") -> str:
    return SCENARIO.format(file=file, extra=extra)


def test_relative_to_the_scenario_file_and_passed_as_an_absolute_path(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "scn" / "meshes").mkdir(parents=True)
    (tmp_path / "scn" / "meshes" / "r.txt").write_text("0.75\n")
    (tmp_path / "scn" / "a.yaml").write_text(scenario("meshes/r.txt", ", scale: 2"))
    (tmp_path / "scn" / "b.yaml").write_text(scenario("meshes/r.txt").replace(
        "type: radius_file, file: meshes/r.txt", "type: sphere, radius: 1.5"))
    monkeypatch.chdir(tmp_path)  # not the scenario's folder
    scn = load_scenario("scn/a.yaml")
    got = analyze(build_scenario(scn))
    assert CALLS == [(tmp_path / "scn" / "meshes" / "r.txt").resolve()]
    assert isinstance(CALLS[0], Path) and CALLS[0].is_absolute()
    # the same grasp on the analytic sphere of radius 0.75 * 2
    ref = analyze(build_scenario(load_scenario("scn/b.yaml")))
    for name in ("J_oc", "J_f", "G", "J_h"):
        np.testing.assert_allclose(getattr(got, name), getattr(ref, name), atol=1e-13)


def test_base_dir_and_the_working_directory(tmp_path: Path,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "r.txt").write_text("1.0")
    scn = scenario_from_yaml(scenario("r.txt"), base_dir=tmp_path)
    assert scn.object.surface.parameters()["file"] == tmp_path.resolve() / "r.txt"  # type: ignore[union-attr]
    with pytest.raises(ScenarioError, match="file not found"):
        scenario_from_yaml(scenario("r.txt"))  # the working directory: not there
    monkeypatch.chdir(tmp_path)
    build_scenario(scenario_from_yaml(scenario("r.txt")))
    assert CALLS == [tmp_path.resolve() / "r.txt"]


def test_an_absolute_name(tmp_path: Path) -> None:
    (tmp_path / "r.txt").write_text("1.0")
    build_scenario(scenario_from_yaml(scenario(str(tmp_path / "r.txt")), base_dir="/"))
    assert CALLS == [(tmp_path / "r.txt").resolve()]


def test_a_trajectorys_recorded_scenario_resolves_against_its_recorded_folder(
        tmp_path: Path) -> None:
    (tmp_path / "r.txt").write_text("1.0")
    scn = scenario_from_metadata({"scenario_yaml": scenario("r.txt"),
                                  "scenario_path": str(tmp_path / "x.yaml")}, source="traj")
    assert scn is not None
    build_scenario(scn)
    assert CALLS == [(tmp_path / "r.txt").resolve()]


def error_of(tmp_path: Path, name: Any) -> str:
    text = scenario(name) if isinstance(name, str) else scenario("X").replace("X", str(name))
    with pytest.raises(ScenarioError) as info:
        scenario_from_yaml(text, source="bad.yaml", base_dir=tmp_path)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith("bad.yaml: object.surface.file: ")
    assert CALLS == []  # refused before any builder ran
    return msg


def test_missing_file(tmp_path: Path) -> None:
    msg = error_of(tmp_path, "nope.ply")
    assert f"file not found: 'nope.ply' (looked for {tmp_path.resolve() / 'nope.ply'})" in msg


def test_a_directory_and_a_fifo(tmp_path: Path) -> None:
    (tmp_path / "d").mkdir()
    assert "'d' is a directory; a surface file must be a regular file" in error_of(tmp_path, "d")
    os.mkfifo(tmp_path / "pipe")
    assert "'pipe' is a FIFO (named pipe)" in error_of(tmp_path, "pipe")


def test_a_file_above_the_size_bound(tmp_path: Path) -> None:
    with open(tmp_path / "big.ply", "wb") as f:  # sparse: no disk used
        f.truncate(MAX_SURFACE_FILE_BYTES + 1)
    msg = error_of(tmp_path, "big.ply")
    assert "more than the 128 MiB allowed for a surface file (MAX_SURFACE_FILE_BYTES)" in msg
    with open(tmp_path / "ok.txt", "wb") as f:
        f.write(b"1.0")
        f.truncate(MAX_SURFACE_FILE_BYTES)  # at the bound: accepted (the builder reads it)
    scenario_from_yaml(scenario("ok.txt"), base_dir=tmp_path)


def test_not_a_name(tmp_path: Path) -> None:
    assert "expected a file name (a non-empty string); got 3" in error_of(tmp_path, 3)
    assert "expected a file name" in error_of(tmp_path, "''")
    assert "control characters" in error_of(tmp_path, '"a\\tb"')
    assert "at most 256 characters" in error_of(tmp_path, "a" * 300)


def test_a_loop_of_symlinks(tmp_path: Path) -> None:
    os.symlink(tmp_path / "b", tmp_path / "a")
    os.symlink(tmp_path / "a", tmp_path / "b")
    assert "cannot read the file 'a'" in error_of(tmp_path, "a")


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root reads anything")
def test_an_unreadable_file(tmp_path: Path) -> None:
    (tmp_path / "r.txt").write_text("1.0")
    (tmp_path / "r.txt").chmod(0)
    assert "cannot read the file 'r.txt': permission denied" in error_of(tmp_path, "r.txt")


def test_the_cli_prints_one_line_and_exits_2(tmp_path: Path) -> None:
    (tmp_path / "scn.yaml").write_text(scenario("nope.ply"))
    r = CliRunner().invoke(app, ["analyze", str(tmp_path / "scn.yaml")])
    assert r.exit_code == 2, r.output
    assert len(r.stderr.splitlines()) == 1
    assert r.stderr.startswith("error: ") and "object.surface.file: file not found" in r.stderr
    (tmp_path / "nope.ply").write_text("0.5")
    r = CliRunner().invoke(app, ["analyze", str(tmp_path / "scn.yaml"), "--json"])
    assert r.exit_code == 0, r.output


def test_a_file_parameter_has_no_default_name() -> None:
    with pytest.raises(ArgumentError, match="a file parameter's default is REQUIRED or None"):
        Param("file", "file", "mesh.ply")
    assert Param("file", "file", None).default is None


def test_an_optional_file_parameter(tmp_path: Path) -> None:
    def build(radius: float, file: Path | None) -> Sphere:
        CALLS.append(file)
        return Sphere(radius if file is None else float(file.read_text()))

    with surface_registered(Sphere, "maybe_file", Param("radius", "positive"),
                            Param("file", "file", None), build=build):
        text = scenario("X").replace("type: radius_file, file: X", "type: maybe_file, radius: 2")
        build_scenario(scenario_from_yaml(text))
        (tmp_path / "r.txt").write_text("1.0")
        build_scenario(scenario_from_yaml(text.replace("radius: 2", "radius: 2, file: r.txt"),
                                          base_dir=tmp_path))
    assert CALLS == [None, (tmp_path / "r.txt").resolve()]


def test_the_scenario_lists_its_surface_files(tmp_path: Path) -> None:
    """Scenario.surface_files: every file a surface names (object, fingers, contacts), once."""
    for name in ("a.txt", "b.txt"):
        (tmp_path / name).write_text("0.5")
    text = scenario("a.txt").replace(
        "{name: right, type: free, surface: {type: sphere, radius: 0.2}}",
        "{name: right, type: free, surface: {type: radius_file, file: b.txt, scale: 0.4}}")
    text = text.replace("{finger: left, model: pure_rolling,",
                        "{finger: left, model: pure_rolling, surface: {type: radius_file, "
                        "file: ./a.txt, scale: 0.4},")
    scn = scenario_from_yaml(text, base_dir=tmp_path)
    root = tmp_path.resolve()
    assert scn.surface_files() == (root / "a.txt", root / "b.txt")
    plain = scenario_from_yaml(scenario("a.txt").replace("type: radius_file, file: a.txt",
                                                         "type: sphere, radius: 1"))
    assert plain.surface_files() == ()
