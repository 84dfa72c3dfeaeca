"""Every fenced block of README.md and docs/*.md is executed or checked (issue 13, item 15).

Each block is one test item (``README.md:23``), run in a temporary folder per page that holds
links to the repository's ``examples/``, ``src/`` and ``benchmarks/``; blocks of one page build on
the earlier blocks of the same page (one Python namespace and one folder per page; running one
block alone runs the blocks before it first).

* ````python```: executed.  An expression statement whose comment quotes a value — a comment that
  starts with ``True``/``False``, a number, or a bracketed list of numbers, on the statement's
  line or on the comment lines right after it (NumPy's printed matrices) — is compared with the
  value: booleans exactly, numbers to half a unit of the last decimal printed.
* ````console``` / ````bash```: the commands (``$ ...`` lines, or every line of a block without
  prompts; ``&&`` chains are split, ``#`` comments dropped) are run: ``dexkin ...`` (and
  ``python -m dexkin ...``) in this process through typer's ``CliRunner``, ``python ...``
  in a subprocess, ``pip install SPEC`` is checked (not run: every extra named exists in
  pyproject.toml).  The lines after a command up to the next ``$`` are its expected output
  (stdout and stderr together): compared line by line with the real output, whitespace
  normalised; a line ``...`` stands for any number of omitted lines, ``…`` inside a line for
  omitted text.  The expected exit status is 2 when the quoted output starts with ``error:``,
  else 0.
* ````yaml```: parsed with the scenario loader (duplicate keys refused); a document with
  ``object``, ``fingers`` and ``contacts`` is built as a scenario (relative files resolved from
  ``examples/``), one with ``object_pose``, ``tolerance`` or ``planner`` is validated as a goal
  file of ``dexkin plan``, any other document is validated key by key (``pose``, ``surface``,
  ``object``, ``fingers``, ``contacts``) with the scenario schema.
* ````text```: must say where it comes from, with a marker (below): ``output-of COMMAND`` (the
  block is a contiguous excerpt of that command's output) or ``errors-of CASES`` (line i is the
  one-line error of the i-th ``NN-*.yaml`` of ``tests/docs_cases/CASES/``: each is copied, with
  the folder's other files, to a folder of its own under the name the block's messages use
  (``bad.yaml``, ``scn.yaml``) and analysed with ``dexkin analyze``).
* Commands that write nothing (``analyze``, ``solve``) are run once per session and command line
  when they read only shipped examples: their output cannot change in between.
* a block without a language: a formula or pseudo-code, not code; listed below.

Markers are HTML comments on the lines right before the fence::

    <!-- docs-test: skip REASON -->              the block is not run (listed, counted)
    <!-- docs-test: skip-command PREFIX; REASON --> commands starting with PREFIX are not run
    <!-- docs-test: synopsis -->                 a usage synopsis: every --option it names must
                                                 be an option of the command it names
    <!-- docs-test: output-of COMMAND -->        see ```text above
    <!-- docs-test: errors-of CASES -->          see ```text above

Every block that is not run is listed in ``NOT_RUN`` with its reason, so that none is silent:
a new skip marker (or formula block) makes ``test_every_block_not_run_is_listed`` fail until it
is added there.  Skips are used only for blocks that need minutes (benchmarks, full plans), a
display, or an installation.
"""

from __future__ import annotations

import ast
import io
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import tokenize
import tomllib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from dexkin.cli import app

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
CASES = Path(__file__).resolve().parent / "docs_cases"
LINKED = ("examples", "src", "benchmarks")

#: Blocks that are not run, per page: the reasons of their skip markers, and "formula" for
#: blocks without a language.  Keep in step with the markdown (test_every_block_not_run_is_listed).
NOT_RUN: dict[str, list[str]] = {
    "README.md": [
        "skip-command python -m pytest; the whole test suite takes minutes",
        "skip: a full plan and its verification, ~20 s of CPU time",
    ],
    "docs/performance.md": [
        "skip: a benchmark's output measured on the development machine (timings)",
    ],
    "docs/stability.md": ["formula", "formula"],
}

_FENCE = re.compile(r"^(?P<indent>\s*)```(?P<lang>[\w+-]*)\s*$")
_MARKER = re.compile(r"^\s*<!--\s*docs-test:\s*(?P<kind>[\w-]+)\s*(?P<arg>.*?)\s*-->\s*$")
_MARKER_KINDS = ("skip", "skip-command", "synopsis", "output-of", "errors-of")
_SHELL_LANGS = ("console", "bash", "sh", "shell")


@dataclass(frozen=True)
class Block:
    """One fenced block: page, 1-based line of the opening fence, language, text, markers."""

    page: str
    line: int
    lang: str
    text: str
    markers: tuple[tuple[str, str], ...]

    @property
    def id(self) -> str:
        return f"{self.page}:{self.line}"

    def marker(self, kind: str) -> str | None:
        for k, arg in self.markers:
            if k == kind:
                return arg
        return None


def parse_blocks(path: Path) -> list[Block]:
    """The fenced blocks of a markdown file, with the docs-test markers right before each."""
    page = path.relative_to(ROOT).as_posix()
    lines = path.read_text(encoding="utf-8").splitlines()
    blocks: list[Block] = []
    i = 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, start = len(m.group("indent")), i
        j = i + 1
        while j < len(lines) and not re.match(r"^\s*```\s*$", lines[j]):
            j += 1
        assert j < len(lines), f"{page}:{start + 1}: unclosed code fence"
        body = "\n".join(line[indent:] if not line[:indent].strip() else line.lstrip()
                         for line in lines[start + 1:j])
        markers: list[tuple[str, str]] = []
        k = start - 1
        while k >= 0 and (mm := _MARKER.match(lines[k])):
            assert mm.group("kind") in _MARKER_KINDS, (
                f"{page}:{k + 1}: unknown docs-test marker {mm.group('kind')!r}; expected one "
                f"of {_MARKER_KINDS}")
            markers.insert(0, (mm.group("kind"), mm.group("arg")))
            k -= 1
        blocks.append(Block(page, start + 1, m.group("lang"), body, tuple(markers)))
        i = j + 1
    return blocks


BLOCKS = [b for p in PAGES for b in parse_blocks(p)]


# --- per-page context -------------------------------------------------------------------------


@dataclass
class Page:
    """The folder and Python namespace that the blocks of one page share."""

    folder: Path
    namespace: dict[str, Any] = field(default_factory=dict)
    done: set[int] = field(default_factory=set)


_PAGES: dict[str, Page] = {}


@pytest.fixture(scope="module")
def pages_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("docs")


def page_context(page: str, root: Path) -> Page:
    if page not in _PAGES:
        folder = root / page.replace("/", "_").replace(".md", "")
        folder.mkdir()
        for name in LINKED:
            (folder / name).symlink_to(ROOT / name, target_is_directory=True)
        _PAGES[page] = Page(folder, {"__name__": "__main__"})
    return _PAGES[page]


@pytest.fixture(autouse=True)
def _close_figures() -> Iterator[None]:
    yield
    if "matplotlib.pyplot" in sys.modules:  # pragma: no cover - blocks use Agg figures only
        sys.modules["matplotlib.pyplot"].close("all")


def run_block(block: Block, ctx: Page) -> None:
    """Run or check one block in the page's folder (the caller has changed into it)."""
    if block.marker("skip") is not None:
        return
    if block.lang == "python":
        run_python(block, ctx.namespace)
    elif block.lang in _SHELL_LANGS:
        if block.marker("synopsis") is not None:
            check_synopsis(block)
        else:
            run_shell_block(block)
    elif block.lang == "yaml":
        check_yaml(block)
    elif block.lang == "text":
        if (cmd := block.marker("output-of")) is not None:
            problem = None
            try:
                out = run_command(cmd, expected_status=0, where=block.id)
                compare_output(["...", *block.text.splitlines(), "..."], out, f"{block.id}: {cmd}")
            except DocsMismatchError as exc:
                problem = str(exc)
            if problem:
                pytest.fail(problem, pytrace=False)
        elif (cases := block.marker("errors-of")) is not None:
            check_error_cases(block, cases, ctx.folder)
        else:
            pytest.fail(f"{block.id}: a ```text block needs <!-- docs-test: output-of COMMAND -->, "
                        "errors-of CASES or skip REASON before it")
    elif block.lang == "":
        return  # a formula (listed in NOT_RUN)
    else:
        pytest.fail(f"{block.id}: no rule for blocks of language {block.lang!r}")


@pytest.mark.parametrize("block", BLOCKS, ids=[b.id for b in BLOCKS])
def test_block(block: Block, pages_root: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    if (reason := block.marker("skip")) is not None:
        pytest.skip(f"docs-test marker: {reason}")
    if block.lang == "" and not block.markers:
        pytest.skip("a formula or pseudo-code, not code")
    ctx = page_context(block.page, pages_root)
    monkeypatch.chdir(ctx.folder)
    monkeypatch.setenv("COLUMNS", "100")
    for earlier in BLOCKS:  # the blocks this one may build on (when run alone, e.g. with -k)
        if (earlier.page == block.page and earlier.line < block.line
                and earlier.line not in ctx.done):
            ctx.done.add(earlier.line)
            try:
                run_block(earlier, ctx)
            except BaseException:
                pass
    ctx.done.add(block.line)
    run_block(block, ctx)


def test_every_block_not_run_is_listed() -> None:
    found: dict[str, list[str]] = {}
    for b in BLOCKS:
        if (reason := b.marker("skip")) is not None:
            found.setdefault(b.page, []).append(f"skip: {reason}")
        elif b.lang == "" and not b.markers:
            found.setdefault(b.page, []).append("formula")
        if (sc := b.marker("skip-command")) is not None:
            found.setdefault(b.page, []).append(f"skip-command {sc}")
    assert {k: sorted(v) for k, v in found.items()} == {k: sorted(v) for k, v in NOT_RUN.items()}


def test_pages_have_blocks_and_the_parser_finds_them() -> None:
    """The parser sees the fences the pages hold (an unclosed or unrecognised fence fails)."""
    for p in PAGES:
        text = p.read_text(encoding="utf-8")
        fences = sum(1 for line in text.splitlines() if line.strip().startswith("```"))
        assert fences == 2 * sum(1 for b in BLOCKS if b.page == p.relative_to(ROOT).as_posix()), p


# --- python ----------------------------------------------------------------------------------

_VALUE_START = re.compile(r"^(True|False|[\[(]|[-−]?\d)")
_NUMBER = re.compile(r"[-−]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+−]?\d+)?")


def _comments(src: str) -> dict[int, str]:
    """1-based line -> comment text (without '#') of the block."""
    out: dict[int, str] = {}
    for tok in tokenize.generate_tokens(io.StringIO(src).readline):
        if tok.type == tokenize.COMMENT:
            out[tok.start[0]] = tok.string[1:].strip()
    return out


def _quoted_value(stmt: ast.stmt, lines: list[str], comments: dict[int, str]) -> str | None:
    """The value quoted in the comment of an expression statement, or None."""
    end = stmt.end_lineno or stmt.lineno
    trailing = comments.get(end, "")
    if _VALUE_START.match(trailing):
        text = trailing
        k = end + 1
    else:
        text, k = "", end + 1
    # comment-only lines right after the statement continue (or hold) the value
    while k <= len(lines) and lines[k - 1].lstrip().startswith("#"):
        more = comments.get(k, "")
        if not text and not _VALUE_START.match(more):
            break
        if text and _balanced(text):
            break
        text = f"{text} {more}".strip()
        k += 1
    return text if text and _is_value(text) else None


def _is_value(text: str) -> bool:
    """Does the comment start with a literal: a boolean, a number, or brackets of numbers?"""
    lit = _value_prefix(text)
    if lit in ("True", "False"):
        return True
    if not lit:
        return False
    rest = _NUMBER.sub(" ", lit)
    return bool(_NUMBER.search(lit)) and re.fullmatch(r"[\s\[\](),]*", rest) is not None


def _balanced(text: str) -> bool:
    depth = 0
    for ch in text:
        depth += ch in "[("
        depth -= ch in "])"
        if depth == 0 and ch in "])":
            return True
    return not text.startswith(("[", "("))


def _value_prefix(text: str) -> str:
    """The leading literal of a quoted value: a bracketed group, a boolean, or a number."""
    if text.startswith(("True", "False")):
        return text.split()[0].rstrip(",.:;")
    if text[:1] in ("[", "("):
        depth = 0
        for i, ch in enumerate(text):
            depth += ch in "[("
            depth -= ch in "])"
            if depth == 0:
                return text[: i + 1]
        return text
    m = _NUMBER.match(text)
    if m is None or text[m.end():m.end() + 1] not in ("", " ", ",", ":", ";"):
        return ""
    return m.group(0)


def _flat(value: Any) -> np.ndarray:
    if isinstance(value, tuple | list):
        return np.concatenate([_flat(v) for v in value]) if value else np.zeros(0)
    return np.asarray(value, dtype=float).ravel()


def check_quoted_value(value: Any, quoted: str, where: str) -> None:
    lit = _value_prefix(quoted)
    if lit in ("True", "False"):
        assert isinstance(value, bool | np.bool_), f"{where}: quoted {lit}, got {value!r}"
        assert bool(value) == (lit == "True"), f"{where}: quoted {lit}, got {value!r}"
        return
    nums = _NUMBER.findall(lit)
    expected = np.array([float(n.replace("−", "-")) for n in nums])
    decimals = max((len(n.split(".")[1].split("e")[0].split("E")[0]) if "." in n else 0)
                   for n in nums)
    tol = 0.5 * 10.0 ** (-decimals) + 1e-12
    got = _flat(value)
    assert got.shape == expected.shape, (
        f"{where}: quoted {lit} ({expected.size} numbers), got {got.size}: {value!r}")
    assert np.allclose(got, expected, rtol=0, atol=tol), (
        f"{where}: quoted {lit}, got {np.array2string(got, precision=6)}")


def run_python(block: Block, ns: dict[str, Any]) -> None:
    src = block.text
    tree = ast.parse(src, filename=block.id)
    lines = src.splitlines()
    comments = _comments(src)
    for stmt in tree.body:
        where = f"{block.page}:{block.line + stmt.lineno}"
        if isinstance(stmt, ast.Expr):
            code = compile(ast.Expression(stmt.value), where, "eval")
            value = eval(code, ns)
            quoted = _quoted_value(stmt, lines, comments)
            if quoted is not None:
                check_quoted_value(value, quoted, where)
        else:
            exec(compile(ast.Module([stmt], []), where, "exec"), ns)


# --- shell -----------------------------------------------------------------------------------

runner = CliRunner()
_OUTPUTS: dict[tuple[str, tuple[str, ...], int], str] = {}


def _norm(line: str) -> str:
    return " ".join(line.split())


def _line_matches(expected: str, actual: str) -> bool:
    e, a = _norm(expected), _norm(actual)
    if "…" not in e:
        return e == a
    parts = [re.escape(_norm(p)) for p in e.split("…")]
    return re.fullmatch(r"\s*(.*?)\s*".join(parts), a) is not None


def _match(expected: list[str], actual: list[str]) -> bool:
    """Does ``actual`` match ``expected`` where a '...' line stands for any lines?"""
    memo: dict[tuple[int, int], bool] = {}

    def go(i: int, j: int) -> bool:
        if (i, j) in memo:
            return memo[i, j]
        if i == len(expected):
            r = j == len(actual)
        elif _norm(expected[i]) == "...":
            r = any(go(i + 1, k) for k in range(j, len(actual) + 1))
        else:
            r = j < len(actual) and _line_matches(expected[i], actual[j]) and go(i + 1, j + 1)
        memo[i, j] = r
        return r

    return go(0, 0)


def _trim(lines: list[str]) -> list[str]:
    while lines and not lines[0].strip():
        lines = lines[1:]
    while lines and not lines[-1].strip():
        lines = lines[:-1]
    return lines


class DocsMismatchError(AssertionError):
    """A command's status or output differs from what the page says."""


def compare_output(expected: list[str], actual: str, where: str) -> None:
    exp = _trim(list(expected))
    act = _trim(actual.splitlines())
    if not _match(exp, act):
        raise DocsMismatchError(f"{where}: the output differs from the documentation\n"
                                "--- documented\n" + "\n".join(exp) + "\n--- real\n"
                                + "\n".join(act))


def _pyproject_extras() -> set[str]:
    data = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    return set(data["project"]["optional-dependencies"])


def check_pip(args: list[str], where: str) -> str:
    """``pip install SPEC``: not run; the extras named must exist and the package be installed."""
    assert args[:2] == ["pip", "install"], f"{where}: only 'pip install' is understood: {args}"
    extras = _pyproject_extras()
    for spec in args[2:]:
        m = re.fullmatch(r"(?:\.|-e|dexkin|\.\[(?P<a>[\w,-]+)\]|dexkin\[(?P<b>[\w,-]+)\])", spec)
        assert m, f"{where}: unexpected pip argument {spec!r}"
        for extra in filter(None, (m.group("a") or m.group("b") or "").split(",")):
            assert extra in extras, f"{where}: no extra {extra!r} in pyproject.toml ({extras})"
    import dexkin  # noqa: F401 - the package the page installs is importable

    return ""


def run_command(command: str, *, expected_status: int, where: str,
                skipped: tuple[str, ...] = ()) -> str:
    """Run one command line of a block; return its output (stdout and stderr together)."""
    command, _, jq = command.partition(" | ")
    jq = jq or None
    args = shlex.split(command, comments=True)
    if not args:
        return ""
    if any(command.strip().startswith(p) for p in skipped):
        return ""
    if args[0] == "pip":
        return check_pip(args, where)
    if args[:3] == ["python", "-m", "dexkin"]:
        args = ["dexkin", *args[3:]]
    if args[0] == "dexkin":
        # Commands that write nothing give the same output every time: run each once (per
        # folder, unless every file it reads is a shipped example).
        shipped = all(a.startswith("examples/") or not Path(a).exists() for a in args[2:])
        key = ("" if shipped else str(Path.cwd()), tuple(args), expected_status)
        pure = args[1] in ("analyze", "solve") and jq is None
        if pure and key in _OUTPUTS:
            return _OUTPUTS[key]
        r = runner.invoke(app, args[1:], prog_name="dexkin")
        if r.exit_code != expected_status:
            detail = "".join(__import__("traceback").format_exception(r.exc_info[1])) if (
                r.exc_info and not isinstance(r.exc_info[1], SystemExit)) else ""
            raise DocsMismatchError(f"{where}: `{command}` exited with {r.exit_code} (expected "
                               f"{expected_status})\n{r.output}{detail}")
        if expected_status == 2 and r.stdout.strip():
            raise DocsMismatchError(f"{where}: `{command}` failed but printed on stdout (errors "
                                    f"go to stderr, nothing to stdout):\n{r.stdout}")
        if pure:
            _OUTPUTS[key] = r.output
        return r.output if jq is None else run_jq(jq, r.output, where)
    if args[0] == "python":
        env = dict(os.environ, PYTHONIOENCODING="utf-8", MPLBACKEND="Agg")
        p = subprocess.run([sys.executable, *args[1:]], capture_output=True, text=True,
                           timeout=120, env=env, check=False)
        if p.returncode != expected_status:
            raise DocsMismatchError(f"{where}: `{command}` exited with {p.returncode}\n{p.stdout}"
                               f"{p.stderr}")
        return p.stdout + p.stderr
    pytest.fail(f"{where}: no rule to run {args[0]!r} (dexkin, python -m dexkin, python, pip)")


def run_jq(jq: str, output: str, where: str) -> str:
    """``| jq -c PATH`` for a PATH of keys and indices (``.fingers[1].theta_dot``)."""
    args = shlex.split(jq, comments=True)
    assert args[:2] == ["jq", "-c"] and len(args) == 3, f"{where}: only `jq -c PATH` is understood"
    assert re.fullmatch(r"(\.\w+|\[\d+\])+", args[2]), f"{where}: unsupported jq path {args[2]}"
    value: Any = json.loads(output)
    for key, idx in re.findall(r"\.(\w+)|\[(\d+)\]", args[2]):
        value = value[key] if key else value[int(idx)]
    return json.dumps(value, separators=(",", ":"))


def shell_commands(block: Block) -> list[tuple[int, str, list[str]]]:
    """(line, command, expected output lines) of a console/bash block."""
    lines = block.text.splitlines()
    out: list[tuple[int, str, list[str]]] = []
    if not any(line.startswith("$ ") for line in lines):
        for k, line in enumerate(lines):
            if line.strip() and not line.lstrip().startswith("#"):
                out.extend((k, c.strip(), []) for c in line.split("&&"))
        return out
    for k, line in enumerate(lines):
        if line.startswith("$ "):
            out.append((k, line[2:], []))
        else:
            assert out, f"{block.id}: output before the first command"
            out[-1][2].append(line)
    return out


def run_shell_block(block: Block) -> None:
    """Run every command of the block; report all mismatches together."""
    skipped = tuple(a.split(";")[0].strip() for k, a in block.markers if k == "skip-command")
    problems: list[str] = []
    for k, command, expected in shell_commands(block):
        where = f"{block.page}:{block.line + 1 + k}"
        parts = [c.strip() for c in command.split(" && ")]
        exp = _trim(expected)
        status = 2 if exp and exp[0].startswith("error:") else 0
        try:
            for n, part in enumerate(parts):
                last = n == len(parts) - 1
                out = run_command(part, expected_status=status if last else 0, where=where,
                                  skipped=skipped)
                if last and exp:
                    compare_output(exp, out, f"{where}: {command}")
                elif last and status == 0 and "--json" in shlex.split(part, comments=True):
                    try:
                        json.loads(out)
                    except ValueError as exc:
                        raise DocsMismatchError(f"{where}: `{command}` printed no JSON object "
                                           f"({exc}):\n{out}") from None
        except DocsMismatchError as exc:
            problems.append(str(exc))
    if problems:
        pytest.fail("\n\n".join(problems), pytrace=False)


def _click_command(name: str) -> Any:
    import typer.main

    group = typer.main.get_command(app)
    cmd = group.commands.get(name)  # type: ignore[attr-defined]
    assert cmd is not None, f"no command {name!r}; commands: {sorted(group.commands)}"  # type: ignore[attr-defined]
    return cmd


def check_synopsis(block: Block) -> None:
    """Every ``--option`` of a synopsis line is an option of the command it names."""
    current = None
    for line in block.text.splitlines():
        if line.startswith("$ "):
            words = line[2:].split()
            assert words[0] == "dexkin", f"{block.id}: a synopsis of {words[0]!r}"
            current = _click_command(words[1])
        assert current is not None, f"{block.id}: synopsis text before '$ dexkin CMD'"
        known = {o for p in current.params for o in (*p.opts, *p.secondary_opts)}
        for opt in re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", line.split("#")[0]):
            assert opt in known, (
                f"{block.id}: `{current.name}` has no option {opt}; it has {sorted(known)}")


# --- yaml ------------------------------------------------------------------------------------

def check_yaml(block: Block) -> None:
    from pydantic import TypeAdapter

    from dexkin.app.scenario import build_scenario, surface_from_spec
    from dexkin.io import Scenario, scenario_from_dict
    from dexkin.io.scenario_schema import ContactSpec, ObjectSpec
    from dexkin.io.scenario_values import PoseSpec
    from dexkin.io.yaml_file import _UniqueKeyLoader

    docs = list(yaml.load_all(block.text, Loader=_UniqueKeyLoader))
    assert docs, f"{block.id}: an empty YAML block"
    for doc in docs:
        assert isinstance(doc, dict), f"{block.id}: a YAML block must hold mappings"
        if {"object", "fingers", "contacts"} <= set(doc):
            build_scenario(scenario_from_dict(doc, source=block.id, base_dir=Path("examples")))
            continue
        if set(doc) & {"object_pose", "planner", "tolerance"}:  # a goal file (dexkin plan)
            from dexkin.app.plan import goal_from_dict

            goal_from_dict(doc, source=block.id).build()
            continue
        fingers = TypeAdapter(Scenario.model_fields["fingers"].annotation)
        for key, value in doc.items():
            if key == "pose":
                PoseSpec.model_validate(value)
            elif key == "surface":
                surface_from_spec(ObjectSpec.model_validate({"surface": value}).surface)
            elif key == "object":
                ObjectSpec.model_validate(value)
            elif key == "fingers":
                for f in fingers.validate_python(value):
                    if getattr(f, "type", None) == "urdf" and not str(f.urdf).startswith("dexkin:"):
                        assert (Path("examples") / f.urdf).is_file(), (
                            f"{block.id}: {f.urdf} is not a file relative to examples/")
            elif key == "contacts":
                TypeAdapter(list[ContactSpec]).validate_python(value)
            else:
                pytest.fail(f"{block.id}: no rule to check the YAML key {key!r}")


# --- error cases -----------------------------------------------------------------------------

def check_error_cases(block: Block, cases: str, folder: Path) -> None:
    src = CASES / cases
    files = sorted(src.glob("[0-9][0-9]-*.yaml"))
    lines = [line for line in block.text.splitlines() if line.strip()]
    assert len(files) == len(lines), (
        f"{block.id}: {len(lines)} messages, {len(files)} cases in {src}")
    m = re.match(r"error: (\S+?):", lines[0])
    name = m.group(1) if m else "bad.yaml"
    problems: list[str] = []
    for case, expected in zip(files, lines, strict=True):
        work = folder / f"case-{cases}-{case.stem}"
        work.mkdir(parents=True, exist_ok=True)
        for other in src.iterdir():
            if not re.match(r"\d\d-", other.name):
                dst = work / other.name
                if other.is_dir():
                    shutil.copytree(other, dst, dirs_exist_ok=True)
                else:
                    shutil.copy(other, dst)
        shutil.copy(case, work / name)
        cwd = Path.cwd()
        os.chdir(work)
        try:
            out = run_command(f"dexkin analyze {name}", expected_status=2,
                              where=f"{block.id} ({case.name})")
            compare_output([expected], out, f"{block.id} ({case.name})")
        except DocsMismatchError as exc:
            problems.append(str(exc))
        finally:
            os.chdir(cwd)
    if problems:
        pytest.fail("\n\n".join(problems), pytrace=False)


def test_value_comments_are_checked() -> None:
    """The quoted-value rule itself: it reads the values and catches a wrong one."""
    ns: dict[str, Any] = {}
    ok = Block("t.md", 1, "python", "import numpy as np\nnp.eye(2)\n# [[1. 0.]\n#  [0. 1.]]\n"
               "1 + 1 == 2   # True\n(0.5, -1)   # (0.50, −1.00): a tuple\n", ())
    run_python(ok, ns)
    bad = Block("t.md", 1, "python", "0.12345   # 0.1236\n", ())
    with pytest.raises(AssertionError, match=r"quoted 0\.1236"):
        run_python(bad, ns)
    with pytest.raises(AssertionError, match="quoted True"):
        run_python(Block("t.md", 1, "python", "1 == 2   # True\n", ()), ns)


def test_output_matching_rules() -> None:
    assert _match(["a  b", "...", "z"], ["a b", "x", "y", "z"])
    assert _match(["a", "...", "b"], ["a", "b"])
    assert not _match(["a", "b"], ["a", "c"])
    assert not _match(["a"], ["a", "extra"])
    assert _line_matches("error: x…: y", "error: x long text: y")
    assert not _line_matches("error: x…: y", "error: x long text: z")


def _options() -> dict[str, set[str]]:
    import typer.main

    group = typer.main.get_command(app)
    return {name: {o for p in cmd.params for o in (*p.opts, *p.secondary_opts)}
            for name, cmd in group.commands.items()}  # type: ignore[attr-defined]


def test_what_the_prose_says_about_the_commands() -> None:
    """README: every command but view has --json; cli.md: the commands, each in its table, and
    --traceback on every command."""
    opts = _options()
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    cli = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    assert "Every command but `view` (an interactive server) has `--json`" in readme
    assert {n for n, o in opts.items() if "--json" not in o} == {"view"}
    words = {4: "Four", 5: "Five", 6: "Six", 7: "Seven", 8: "Eight", 9: "Nine", 10: "Ten",
             11: "Eleven", 12: "Twelve"}
    assert f"\n{words[len(opts)]} commands (`dexkin --help` lists them)" in cli
    for name in opts:
        assert f"| `dexkin {name}" in cli, f"docs/cli.md's table has no row for {name}"
    assert "`--traceback` (every command)" in cli
    assert all("--traceback" in o for o in opts.values())


def test_reference_citations_resolve() -> None:
    """Citations of the reference page name docs/references.md and one of its sections (the
    tests used to cite a REFERENCE.md that is not in the repository)."""
    ref = (ROOT / "docs" / "references.md").read_text(encoding="utf-8")
    sections = {int(n) for n in re.findall(r"^## (\d+)\. ", ref, flags=re.MULTILINE)}
    files = [*PAGES, *sorted((ROOT / "src").rglob("*.py")), *sorted((ROOT / "tests").rglob("*.py"))]
    stale, unknown = [], []
    for f in files:
        if f == Path(__file__).resolve():
            continue
        text = f.read_text(encoding="utf-8")
        rel = f.relative_to(ROOT).as_posix()
        for m in re.finditer(r"\bREFERENCE(?:\.md)?\b", text):
            stale.append(f"{rel}:{text.count(chr(10), 0, m.start()) + 1}")
        for m in re.finditer(r"references\.md\)?\s*§\s*(\d+)", text):
            if int(m.group(1)) not in sections:
                unknown.append(f"{rel}: §{m.group(1)}")
    assert stale == [], f"cite docs/references.md instead of REFERENCE.md: {stale}"
    assert unknown == [], f"docs/references.md has no such section: {unknown}"
