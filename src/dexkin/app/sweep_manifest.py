"""A sweep's manifest: its resolved parameters and the content of every file it reads.

``manifest.json`` in a sweep's directory records the resolved :class:`SweepConfig`, the SHA-256
of the scenario's text and of every file it reads (URDFs, surface files such as meshes;
:func:`_input_hashes`), and the dexkin version (:func:`_manifest`).  A sweep resumed in the
same directory must match all of them (:func:`_manifest_differences` says what differs), and
every chunk checks the files' hashes again before it is computed (:func:`_check_inputs`), so
that a file edited while the sweep runs stops it.  The input files are the scenario's inputs:
their errors are :class:`~dexkin.exceptions.ScenarioError`.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

import dexkin
from dexkin.app.sweep_config import SweepConfig, _resolve
from dexkin.exceptions import DexkinError, ScenarioError
from dexkin.fast.sampling import _bounded_repr

__all__ = ["MANIFEST_VERSION"]

#: Version of the manifest and chunk layout (2: inputs' hashes, dexkin version, closure columns).
MANIFEST_VERSION = 2


def _sha256(path: Path) -> str | None:
    """The SHA-256 (hex) of a regular file's bytes; None when it is missing.

    Raises:
        ScenarioError: the path is not a regular file (a FIFO, a device: never read) or cannot
            be read.
    """
    try:
        if not path.exists():
            return None
        if not path.is_file():
            raise ScenarioError(f"{path}: not a regular file")
        h = hashlib.sha256()
        with open(path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read it to record its content ({exc})") from None
    return h.hexdigest()


def _input_files(scenario: str) -> list[Path]:
    """The scenario file and every file it reads (URDF and MJCF hands, then meshes), once each.

    Resolved; an MJCF's own includes and meshes (read by MuJoCo) are not listed.

    Raises:
        ScenarioError: the scenario cannot be read or is invalid.
    """
    from dexkin.fingers.urdf import shipped_hand_path
    from dexkin.io import load_scenario
    from dexkin.io.scenario_schema import MjcfFingerSpec, UrdfFingerSpec

    path = Path(scenario).resolve()
    scn = load_scenario(path)
    files = [path]
    for f in scn.fingers:
        if isinstance(f, UrdfFingerSpec | MjcfFingerSpec):
            name = f.urdf if isinstance(f, UrdfFingerSpec) else f.mjcf
            if name.startswith("dexkin:"):  # as dexkin.fingers.urdf.load_urdf reads it
                p = shipped_hand_path(name[len("dexkin:"):].removeprefix("hands/")).resolve()
            else:
                p = (scn.base_dir / name).resolve()
            if p not in files:
                files.append(p)
    files += [p for p in scn.surface_files() if p not in files]  # meshes, resolved when read
    return files


def _input_hashes(scenario: str) -> dict[str, str]:
    """``{path: sha256}`` of the scenario file and of every file it reads (module docstring).

    Raises:
        ScenarioError: the scenario is invalid, or one of the files is missing or unreadable.
    """
    out: dict[str, str] = {}
    for p in _input_files(scenario):
        digest = _sha256(p)
        if digest is None:
            raise ScenarioError(f"{p} (read by the scenario {scenario}) not found")
        out[str(p)] = digest
    return out


def _describe_input(path: str, scenario: str) -> str:
    return f"the scenario file {path}" if path == scenario else \
        f"the file {path} read by the scenario"


def _manifest(cfg: SweepConfig, inputs: Mapping[str, str]) -> dict[str, Any]:
    """The manifest of the resolved sweep ``cfg`` with its inputs' hashes."""
    return {"manifest_version": MANIFEST_VERSION, "dexkin_version": str(dexkin.__version__),
            "options": asdict(cfg), "inputs": dict(inputs)}


def _option_differences(old: object, cfg: SweepConfig) -> list[str]:
    """The parameters in which a manifest's options differ from ``cfg``."""
    if not isinstance(old, dict) or not set(old) <= {f.name for f in fields(SweepConfig)}:
        return [f"unreadable options {_bounded_repr(old)}"]
    try:
        theirs = asdict(_resolve(SweepConfig(**old)))
    except (TypeError, DexkinError):
        theirs = old
    ours = asdict(cfg)
    return [f"{k} {theirs.get(k)!r} there, {v!r} here" for k, v in ours.items()
            if theirs.get(k) != v]


def _manifest_differences(old: object, cfg: SweepConfig, inputs: Mapping[str, str]) -> list[str]:
    """What differs between a manifest's content and this sweep (empty: the same sweep)."""
    if isinstance(old, dict) and "manifest_version" not in old \
            and set(old) <= {f.name for f in fields(SweepConfig)}:
        return ["written by an older dexkin: its manifest records neither the dexkin version "
                "nor the content of the scenario and the files it reads, and its chunks were "
                "not projected onto closure"]
    if not isinstance(old, dict):
        return [f"unreadable manifest {_bounded_repr(old)}"]
    if old.get("manifest_version") != MANIFEST_VERSION:
        return [f"manifest version {_bounded_repr(old.get('manifest_version'))} there, "
                f"{MANIFEST_VERSION} here"]
    diff = _option_differences(old.get("options"), cfg)
    theirs = old.get("inputs")
    if not isinstance(theirs, dict):
        diff.append(f"unreadable inputs {_bounded_repr(theirs)}")
    elif not any(d.startswith("scenario ") for d in diff):
        for p, h in inputs.items():
            if p not in theirs:
                diff.append(f"the scenario now reads {p}, which it did not there")
            elif theirs[p] != h:
                diff.append(f"{_describe_input(p, cfg.scenario)} changed (sha256 "
                            f"{str(theirs[p])[:12]}… there, {h[:12]}… here)")
        diff += [f"{_describe_input(str(p), cfg.scenario)} is no longer read" for p in theirs
                 if p not in inputs]
    if old.get("dexkin_version") != str(dexkin.__version__):
        diff.append(f"dexkin version {old.get('dexkin_version')!r} there, "
                    f"{str(dexkin.__version__)!r} here")
    return diff


def _check_inputs(inputs: Mapping[str, str], scenario: str) -> None:
    """Raise if a recorded input file no longer has its recorded content.

    Raises:
        ScenarioError: a file changed or was removed since the sweep started.
    """
    for p, h in inputs.items():
        now = _sha256(Path(p))
        if now != h:
            what = "was removed while the sweep ran" if now is None else \
                f"changed while the sweep ran (sha256 {h[:12]}… when it started, {now[:12]}… now)"
            raise ScenarioError(f"{_describe_input(p, scenario)} {what}; its chunks would mix two "
                                "grasps: restore it, or run the sweep in another directory")

