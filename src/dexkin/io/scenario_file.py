"""Reading a scenario file: YAML text to a validated :class:`~dexkin.io.scenario_schema.Scenario`.

:func:`load_scenario` (a file), :func:`scenario_from_yaml` (text), :func:`scenario_from_dict`
(a mapping) and :func:`scenario_from_metadata` (the scenario a trajectory file records) parse
with the bounded YAML loader (:mod:`dexkin.io.yaml_file`) and validate with the schema.  Any
problem raises :class:`~dexkin.exceptions.ScenarioError` with a one-line message naming the
source, the key path (``contacts[1].model``), the value received and, for names, the valid
options.  :func:`dexkin.app.build_scenario` turns the result into a grasp and its state.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from dexkin._files import MAX_YAML_FILE_BYTES, read_text_file
from dexkin.exceptions import ScenarioError
from dexkin.io._messages import _short, _suggest
from dexkin.io.scenario_schema import FINGER_TYPES, Scenario, surface_types
from dexkin.io.yaml_file import load_yaml

__all__ = [
    "ScenarioError",
    "load_scenario",
    "scenario_from_dict",
    "scenario_from_metadata",
    "scenario_from_yaml",
]


# ---------------------------------------------------------------------------- error messages

def _clean_loc(loc: tuple[int | str, ...], data: Any) -> list[int | str]:
    """Drop the parts of a pydantic location that are not keys of the input (union tags)."""
    tags = surface_types() + FINGER_TYPES
    out: list[int | str] = []
    cur = data
    tag_skipped: object = None
    for i, part in enumerate(loc):
        last = i == len(loc) - 1
        if (isinstance(cur, Mapping) and cur is not tag_skipped and cur.get("type") == part
                and part in tags):
            # The tag pydantic puts after a discriminated union's location (a finger type
            # may also be a key of its mapping: {type: urdf, urdf: ...}).
            tag_skipped = cur
            continue
        if isinstance(cur, Mapping) and part in cur:
            cur = cur[part]
            out.append(part)
        elif isinstance(cur, list) and isinstance(part, int) and 0 <= part < len(cur):
            cur = cur[part]
            out.append(part)
        elif last and isinstance(part, str) and isinstance(cur, Mapping) and part not in tags:
            out.append(part)  # a missing key
    return out


def _join(parts: list[int | str]) -> str:
    s = ""
    for p in parts:
        s += f"[{p}]" if isinstance(p, int) else (f".{p}" if s else str(p))
    return s


#: The union tag errors: what is named, and the valid names (surfaces: those registered now).
_TAGS = {"dexkin_surface_type": ("surface", surface_types),
         "dexkin_finger_type": ("finger", lambda: FINGER_TYPES)}


def _describe(err: Mapping[str, Any], data: Any) -> str:
    parts = _clean_loc(tuple(err["loc"]), data)
    ctx = err.get("ctx") or {}
    kind = err["type"]
    if kind == "dexkin_unknown_key":
        return f"{_join(parts + [ctx['key']])}: {ctx['message']}"
    if kind == "dexkin":
        sub = ctx.get("subpath", "")
        path = _join(parts)
        if sub:
            path = f"{path}.{sub}" if path and not sub.startswith("[") else path + sub
        return f"{path or '<top level>'}: {ctx['message']}"
    if kind in _TAGS:
        what, listing = _TAGS[kind]
        options = listing()
        inp = err.get("input")
        path = _join(parts)
        listed = ", ".join(options)
        if isinstance(inp, Mapping):
            if "type" not in inp:
                return f"{path}.type: missing; the {what} type must be one of: {listed}"
            t = inp["type"]
            return (f"{path}.type: unknown {what} type {_short(t)}{_suggest(str(t), options)}; "
                    f"expected one of: {listed}")
        return f"{path}: expected a mapping with a 'type' key ({listed}); got {_short(inp)}"
    path = _join(parts) or "<top level>"
    if kind == "missing":
        return f"{path}: missing (a required key)"
    msg = str(err["msg"])
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        msg = "expected a mapping (key: value pairs)"
    return f"{path}: {msg}; got {_short(err.get('input'))}"


def _validation_message(exc: ValidationError, data: Any) -> str:
    errs = exc.errors(include_url=False)
    lines = [_describe(e, data) for e in errs[:3]]
    more = f" (and {len(errs) - 3} more problems)" if len(errs) > 3 else ""
    return "; ".join(lines) + more


# ---------------------------------------------------------------------------- reading

def scenario_from_dict(data: Any, *, source: str = "<scenario>",
                       base_dir: str | Path | None = None) -> Scenario:
    """Validate a scenario given as a mapping (as parsed from YAML).

    ``base_dir`` is the folder that relative file names are resolved against (default: the
    working directory): a surface's ``file`` (a mesh) now, when it is checked (it must be an
    existing regular file of bounded size), a finger's ``urdf:`` when the scenario is built.

    Raises:
        ScenarioError: ``"<source>: <key path>: <problem>"`` for the first problems found.
    """
    if not isinstance(data, Mapping):
        got = "an empty document" if data is None else f"a {type(data).__name__}"
        raise ScenarioError(f"{source}: a scenario must be a mapping with keys object, fingers, "
                            f"contacts; got {got}")
    try:
        scn = Scenario.model_validate(data, context={"base_dir": base_dir})
    except ValidationError as exc:
        raise ScenarioError(f"{source}: {_validation_message(exc, data)}") from None
    if base_dir is not None:
        scn._base_dir = Path(base_dir)
    return scn


def scenario_from_yaml(text: str, *, source: str = "<string>",
                       base_dir: str | Path | None = None) -> Scenario:
    """Parse and validate a scenario from YAML text (``base_dir`` as in scenario_from_dict).

    Raises:
        ScenarioError: for invalid YAML (with line and column) or a schema violation.
    """
    data = load_yaml(text, source, ScenarioError)
    return scenario_from_dict(data, source=source, base_dir=base_dir)


def scenario_from_metadata(metadata: Mapping[str, Any], *, source: str) -> Scenario | None:
    """The scenario a trajectory file records, or None when it records none.

    ``metadata["scenario_yaml"]`` (the text the CLI stores; relative file paths in it, e.g.
    URDFs, resolved against the folder of ``metadata["scenario_path"]`` when recorded), else
    the file ``metadata["scenario_path"]``.

    The text goes through the same validated parser and bounds as a scenario file
    (:func:`scenario_from_yaml`: the bounded YAML loader, at most 1 MiB, chart expressions in
    the whitelisted grammar), so a downloaded trajectory runs no code (docs/security.md).

    Raises:
        ScenarioError: the recorded scenario does not parse (``source`` names it).
    """
    text, path = metadata.get("scenario_yaml"), metadata.get("scenario_path")
    if isinstance(text, str):
        base = Path(path).parent if isinstance(path, str) else None
        return scenario_from_yaml(text, source=source, base_dir=base)
    if isinstance(path, str):
        return load_scenario(path)
    return None


def load_scenario(path: str | Path) -> Scenario:
    """Read, parse and validate a scenario file.

    Raises:
        ScenarioError: when the file is missing or unreadable, is not valid YAML, or does not
            follow the schema; the message names the file.
    """
    p = Path(path)
    text = read_text_file(p, "scenario file", ScenarioError, max_bytes=MAX_YAML_FILE_BYTES)
    return scenario_from_yaml(text, source=str(p), base_dir=p.resolve().parent)
