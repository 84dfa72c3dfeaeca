"""Fuzzing the command line with mutated scenarios (issue 13, "what it must show").

The shipped examples' YAML is mutated (keys deleted, duplicated or added; values replaced by
other types, huge, negative, NaN or infinite numbers, strings, nested containers, lists for
scalars; list items deleted or repeated; the text truncated or salted), seeded, and each
mutant is run in process through ``analyze``, ``solve``, ``simulate`` (a tiny duration) and
``optimize-grasp`` (one step).  Every run must either

* exit 2 with exactly one line on stderr, ``error: ...``, nothing on stdout and no output file
  left behind, or
* exit 0 with a JSON summary whose numbers are all finite (and, for the commands that write a
  file, a complete file whose numbers are finite too),

within a time limit per case: never a traceback or "a bug in dexkin" (exit 1), never NaN or
inf, never a hang.  A failure message lists every failing case by (command, seed) with the
mutations applied, so a case can be replayed with :func:`mutant`.
"""

from __future__ import annotations

import copy
import json
import math
import re
import signal
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from dexkin.cli import EXIT_SCENARIO_ERROR, app

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: The scenarios mutated: cheap ones covering free, fixed and chain fingers, surface and point
#: contacts, with and without friction.
BASES = ["paper_section3.yaml", "plan_flat_finger.yaml", "classic_point_contacts.yaml",
         "three_finger_sphere.yaml"]
#: Cases per command and the base seed (case i of command c uses the seed (SEED, c, i)).
CASES = {"analyze": 200, "solve": 200, "simulate": 120, "optimize-grasp": 100}
#: The default run takes the first 1/DEFAULT_PART of each command's mutants, the slow run the
#: rest (CI runs both: every mutant is run once).
DEFAULT_PART = 3
SEED = 20240613
#: Wall-clock seconds a single case may take (the machine may be loaded).
CASE_TIME_LIMIT = 30.0

runner = CliRunner()

#: Values put in place of others.
HOSTILE: list[Any] = [
    None, True, False, "", "abc", "1e5", "nan", "inf", [], {}, [1, 2, 3], {"a": 1},
    [[[[[[[[[[1.0]]]]]]]]]], 0, -1, 1, 2, 3, 1e308, -1e308, 5e-324, 1e-300, 10**30, -(10**30),
    2**64, math.nan, math.inf, -math.inf, "x" * 5000, "../../../../etc/passwd", "/dev/zero",
    "dexkin:nothing", "__import__('os').getcwd()", [math.nan] * 3, [1e308] * 4, [0, 0, 0],
    [0.0, 0.0, 0.0, 0.0], {"type": "sphere", "radius": -1}, {"mu": math.inf},
]
#: Text inserted into the YAML.
SALT = ["\t", ": :", "&anchor ", "*anchor", "!!python/object:os.system ", "{", "[", "]", "- ",
        "\x00", "\ufeff", "? ", "'", '"', "<<: *x\n", "%YAML 9.9\n", "---\n", "...\n"]


# ---------------------------------------------------------------- mutations
def _nodes(node: Any, path: tuple[Any, ...] = ()) -> Iterator[tuple[tuple[Any, ...], Any]]:
    yield path, node
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _nodes(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _nodes(v, (*path, i))


def _get(root: Any, path: tuple[Any, ...]) -> Any:
    for p in path:
        root = root[p]
    return root


def _set(root: Any, path: tuple[Any, ...], value: Any) -> None:
    _get(root, path[:-1])[path[-1]] = value


def _pick(rng: np.random.Generator, items: list[Any]) -> Any:
    return items[int(rng.integers(len(items)))]


def _number(v: float, rng: np.random.Generator) -> float:
    """A number in place of ``v``: a plausible change (the run may succeed) or a hostile one."""
    if rng.random() < 0.5:
        return _pick(rng, [v * (1 + 0.3 * rng.standard_normal()), v + 0.1 * rng.standard_normal(),
                           -v, 0, v * 1e3, v * 1e-3, v + 1e-9])
    return _pick(rng, [math.nan, math.inf, -math.inf, v * 1e300, 1e308, -1e308, 1e9, 1e-300,
                       5e-324, -1, int(v) if math.isfinite(v) else 0])


def _mutate_data(data: Any, rng: np.random.Generator, kind: str | None = None) -> str:
    """One structural mutation of ``data`` in place; returns what it did."""
    nodes = list(_nodes(data))
    inner = [(p, v) for p, v in nodes if p]
    kind = kind or _pick(rng, ["delete", "add", "replace", "number", "wrap", "listify", "list",
                               "swap"])
    if kind == "delete":
        maps = [(p, v) for p, v in nodes if isinstance(v, dict) and v]
        p, m = _pick(rng, maps)
        k = _pick(rng, list(m))
        del m[k]
        return f"delete {(*p, k)}"
    if kind == "add":
        maps = [(p, v) for p, v in nodes if isinstance(v, dict)]
        p, m = _pick(rng, maps)
        key = _pick(rng, ["zzz_unknown", "name", "type", "surface", "eta", "pose", "theta"])
        m[key] = copy.deepcopy(_pick(rng, HOSTILE))
        return f"add {(*p, key)} = {_short(m[key])}"
    p, v = _pick(rng, inner)
    if kind == "replace":
        new = copy.deepcopy(_pick(rng, HOSTILE))
    elif kind == "number":
        nums = [(q, w) for q, w in inner if isinstance(w, int | float) and not isinstance(w, bool)]
        if not nums:
            return "no number"
        p, v = _pick(rng, nums)
        new = _number(float(v), rng)
    elif kind == "wrap":
        new = _pick(rng, [[v], {"value": v}, [[[[[[v]]]]]], [v, v]])
    elif kind == "listify":
        new = [v] * int(rng.integers(0, 7))
    elif kind == "list":
        lists = [(q, w) for q, w in inner if isinstance(w, list) and w]
        if not lists:
            return "no list"
        p, w = _pick(rng, lists)
        j = int(rng.integers(len(w)))
        op = _pick(rng, ["drop", "repeat", "empty", "reverse"])
        new = {"drop": w[:j] + w[j + 1:], "repeat": w + [copy.deepcopy(w[j])], "empty": [],
               "reverse": w[::-1]}[op]
        _set(data, p, new)
        return f"{op} item {j} of {p}"
    else:  # swap two values
        q, w = _pick(rng, inner)
        if q[:len(p)] == p or p[:len(q)] == q:
            return "no swap"
        _set(data, p, copy.deepcopy(w))
        _set(data, q, copy.deepcopy(v))
        return f"swap {p} <-> {q}"
    _set(data, p, new)
    return f"{kind} {p} = {_short(new)}"


def _mutate_text(text: str, rng: np.random.Generator) -> tuple[str, str]:
    """One textual mutation (duplicate keys, huge integers, truncation, salt)."""
    lines = text.splitlines(keepends=True)
    kind = _pick(rng, ["duplicate", "huge_int", "truncate", "salt"])
    if kind == "duplicate":
        keyed = [i for i, x in enumerate(lines) if re.match(r"\s*[\w-]+:", x)]
        i = _pick(rng, keyed)
        lines.insert(i, lines[i])
        return "".join(lines), f"duplicate line {i + 1}"
    if kind == "huge_int":
        numbers = list(re.finditer(r"(?<![\w.])-?\d+(\.\d+)?(e[-+]?\d+)?", text))
        if not numbers:
            return text, "no number"
        m = _pick(rng, numbers)
        digits = "9" * int(_pick(rng, [400, 5000]))
        return text[:m.start()] + digits + text[m.end():], f"huge integer at {m.start()}"
    if kind == "truncate":
        n = int(rng.integers(len(text)))
        return text[:n], f"truncate at {n}"
    n = int(rng.integers(len(text) + 1))
    s = _pick(rng, SALT)
    return text[:n] + s + text[n:], f"salt {s!r} at {n}"


def _short(v: Any) -> str:
    r = repr(v)
    return r if len(r) < 40 else r[:37] + "..."


def mutant(command_index: int, case: int) -> tuple[str, str, list[str]]:
    """The base scenario's name, the mutated YAML text and the mutations of one case."""
    rng = np.random.default_rng([SEED, command_index, case])
    base = _pick(rng, BASES)
    data = yaml.safe_load((EXAMPLES / base).read_text())
    if rng.random() < 0.5:  # numbers only: the structure stays valid, the numerics are hit
        done = [_mutate_data(data, rng, "number") for _ in range(int(rng.integers(1, 3)))]
    else:
        done = [_mutate_data(data, rng) for _ in range(int(rng.integers(1, 4)))]
    text = yaml.safe_dump(data, sort_keys=False)
    if rng.random() < 0.2:
        text, what = _mutate_text(text, rng)
        done.append(what)
    return base, text, done


# ---------------------------------------------------------------- checks
class _Hang(BaseException):
    """A case ran past CASE_TIME_LIMIT (a BaseException: the CLI's handlers let it through)."""


def _alarm(signum: int, frame: Any) -> None:
    raise _Hang


def _non_finite(obj: Any, path: str = "") -> str | None:
    """The path of the first NaN or inf in parsed JSON / YAML (None when all are finite)."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return path or "(top)"
    if isinstance(obj, dict):
        for k, v in obj.items():
            if (bad := _non_finite(v, f"{path}.{k}")) is not None:
                return bad
    if isinstance(obj, list):
        for i, v in enumerate(obj):
            if (bad := _non_finite(v, f"{path}[{i}]")) is not None:
                return bad
    return None


def _strict_json(text: str) -> Any:
    def refuse(token: str) -> Any:
        raise ValueError(f"non-JSON number {token}")
    return json.loads(text, parse_constant=refuse)


def _arguments(command: str, scenario: Path, out: Path) -> list[str]:
    twist = "0,-1,0,0,0,1"
    if command == "analyze":
        return ["analyze", str(scenario), "--json"]
    if command == "solve":
        return ["solve", str(scenario), "--object-twist", twist, "--json"]
    if command == "simulate":
        return ["simulate", str(scenario), "--object-twist", twist, "--duration", "0.01",
                "--steps", "1", "--out", str(out), "--json"]
    return ["optimize-grasp", str(scenario), "--measure", "eps", "--steps", "1", "--out",
            str(out), "--json"]


def _check_output_file(command: str, out: Path) -> str | None:
    if command == "simulate":
        from dexkin.trajectory import ARRAY_KEYS, Trajectory

        tr = Trajectory.load(out)
        for key in ARRAY_KEYS:
            a = np.asarray(getattr(tr, key), dtype=float)
            if not np.all(np.isfinite(a)):
                return f"trajectory array {key} holds NaN or inf"
        return None
    bad = _non_finite(yaml.safe_load(out.read_text()))
    return None if bad is None else f"improved scenario: NaN or inf at {bad}"


def _run_case(command: str, command_index: int, case: int, folder: Path) -> str | None:
    """Run one case; None when it behaves, else what went wrong."""
    base, text, done = mutant(command_index, case)
    scenario = folder / f"case{case}.yaml"
    scenario.write_text(text, encoding="utf-8", errors="surrogatepass")
    out = folder / ("out.npz" if command == "simulate" else "out.yaml")
    out.unlink(missing_ok=True)
    args = _arguments(command, scenario, out)
    signal.setitimer(signal.ITIMER_REAL, CASE_TIME_LIMIT)
    try:
        r = runner.invoke(app, args, catch_exceptions=False)
    except _Hang:
        return f"{base} {done}: no answer within {CASE_TIME_LIMIT:g} s"
    except Exception as exc:
        return f"{base} {done}: raised {type(exc).__name__}: {exc}"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
    what = f"{base} {done}: exit {r.exit_code}"
    if r.exit_code == EXIT_SCENARIO_ERROR:
        lines = r.stderr.splitlines()
        if len(lines) != 1 or not lines[0].startswith("error: ") or r.stdout:
            return f"{what}, stderr {r.stderr[:300]!r}, stdout {r.stdout[:100]!r}"
        if "a bug in dexkin" in lines[0]:
            return f"{what}: {lines[0][:300]}"
        if out.exists() or any(p.name.startswith(".out") for p in folder.iterdir()):
            return f"{what}: an output file was left behind"
        return None
    if r.exit_code != 0:
        return f"{what}: {r.stderr[:300]!r}"
    if r.stderr:
        return f"{what}, but stderr {r.stderr[:300]!r}"
    try:
        bad = _non_finite(_strict_json(r.stdout))
    except ValueError as exc:
        return f"{what}, but the JSON does not parse: {exc}"
    if bad is not None:
        return f"{what}, but NaN or inf at {bad}"
    if command in ("simulate", "optimize-grasp"):
        problem = _check_output_file(command, out)
        if problem is not None:
            return f"{what}: {problem}"
    return None


@pytest.mark.parametrize("command", list(CASES))
def test_fuzz(command: str, tmp_path: Path) -> None:
    """The first DEFAULT_PART of each command's mutants (the rest: :func:`test_fuzz_rest`)."""
    _fuzz(command, range(CASES[command] // DEFAULT_PART), tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("command", list(CASES))
def test_fuzz_rest(command: str, tmp_path: Path) -> None:
    """The other mutants of each command (the default run's share is :func:`test_fuzz`)."""
    _fuzz(command, range(CASES[command] // DEFAULT_PART, CASES[command]), tmp_path)


def _fuzz(command: str, cases: range, tmp_path: Path) -> None:
    command_index = list(CASES).index(command)
    previous = signal.signal(signal.SIGALRM, _alarm)
    failures: list[str] = []
    start = time.process_time()
    try:
        for case in cases:
            problem = _run_case(command, command_index, case, tmp_path)
            if problem is not None:
                failures.append(f"  seed ({SEED}, {command_index}, {case}): {problem}")
    finally:
        signal.signal(signal.SIGALRM, previous)
    cpu = time.process_time() - start
    assert not failures, (f"{len(failures)} of {len(cases)} mutated scenarios misbehave in "
                          f"{command} ({cpu:.1f} s CPU):\n" + "\n".join(failures))


def test_mutants_are_reproducible_and_varied() -> None:
    a = [mutant(0, i) for i in range(30)]
    assert a == [mutant(0, i) for i in range(30)]
    assert len({text for _, text, _ in a}) == 30
    assert {base for base, _, _ in a} == set(BASES)
