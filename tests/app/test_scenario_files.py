"""The files a scenario reads besides itself (URDFs, surface files such as meshes): a sweep's
manifest records and checks their content."""

from __future__ import annotations

import hashlib
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml

from dexkin.app.sweep_manifest import _check_inputs, _input_files, _input_hashes
from dexkin.exceptions import ScenarioError
from dexkin.surfaces import Sphere
from dexkin.surfaces.registry import Param, surface_registered

PAPER = Path(__file__).resolve().parents[2] / "examples" / "paper_section3.yaml"


@pytest.fixture
def file_sphere() -> Iterator[None]:
    """A surface type with a file parameter (as the mesh type): a sphere whose radius is read."""
    with surface_registered(Sphere, "file_sphere", Param("file", "file"),
                            build=lambda file: Sphere(float(Path(file).read_text()))):
        yield


def scenario(folder: Path) -> Path:
    (folder / "meshes").mkdir()
    (folder / "meshes" / "r.txt").write_text("1.0\n")
    data = yaml.safe_load(PAPER.read_text())
    data["object"]["surface"] = {"type": "file_sphere", "file": "meshes/r.txt"}
    data["fingers"][1]["surface"] = {"type": "file_sphere", "file": "meshes/../meshes/r.txt"}
    path = folder / "scn.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_the_manifest_records_surface_files_once(tmp_path: Path, file_sphere: None) -> None:
    path = scenario(tmp_path)
    mesh = (tmp_path / "meshes" / "r.txt").resolve()
    assert _input_files(str(path)) == [path.resolve(), mesh]
    hashes = _input_hashes(str(path))
    assert hashes[str(mesh)] == hashlib.sha256(mesh.read_bytes()).hexdigest()
    assert _input_files(str(PAPER)) == [PAPER.resolve()]  # a scenario without files


def test_a_surface_file_changed_while_a_sweep_runs_stops_it(tmp_path: Path,
                                                            file_sphere: None) -> None:
    path = scenario(tmp_path)
    hashes = _input_hashes(str(path))
    _check_inputs(hashes, str(path))
    (tmp_path / "meshes" / "r.txt").write_text("1.5\n")
    with pytest.raises(ScenarioError, match=r"r\.txt read by the scenario changed"):
        _check_inputs(hashes, str(path))
