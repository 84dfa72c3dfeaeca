"""The architecture of src/dexkin, read from its source: one-way imports, no monoliths.

The layers (docs/architecture.md), lowest first:

* the base modules ``exceptions``, ``_numerics``, ``_validation``, ``_files``, ``_output``: they
  import only one another;
* the library, in this order: lie < surfaces < contact < fingers < grasp < analysis < fast <
  stability < trajectory < planning < physics < viz; a package imports only the base modules,
  itself and the packages before it;
* ``io`` (file formats): the base modules and the library;
* ``app`` (reports, optimisation, drivers, scenario building): also ``io``;
* ``cli`` (and ``__main__``): everything.

The package root ``dexkin`` (the version and lazy attributes) may be imported by anyone and
imports no ``io``, ``app`` or ``cli``.

Every import counts: at module level, inside functions, under ``if TYPE_CHECKING:``, and
``importlib.import_module("dexkin...")`` with a literal name.  A violation is printed as
``a -> b (file:line)``.

Modules are at most :data:`MAX_MODULE_LINES` lines, unless the first docstring has a line
starting ``Size:`` that says why.
"""

from __future__ import annotations

import ast
import textwrap
from pathlib import Path
from typing import NamedTuple

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
PACKAGE = SRC / "dexkin"

BASE = ("exceptions", "_numerics", "_validation", "_files", "_output")
LIBRARY = ("lie", "surfaces", "contact", "fingers", "grasp", "analysis", "fast", "stability",
           "compliance", "trajectory", "planning", "physics", "viz")
#: The layers above the library, lowest first (``__main__`` is the command line's).
UPPER = ("io", "app", "cli")
#: The longest module without a ``Size:`` line in its docstring.
MAX_MODULE_LINES = 600


class Edge(NamedTuple):
    """An import of module ``target`` by module ``source`` at ``path:line``."""

    source: str
    target: str
    path: Path
    line: int

    def __str__(self) -> str:
        return f"{self.source} -> {self.target} ({self.path.relative_to(ROOT)}:{self.line})"


def module_name(path: Path) -> str:
    """``src/dexkin/fast/sweep.py`` -> ``dexkin.fast.sweep`` (a package: its ``__init__``)."""
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def modules() -> dict[str, Path]:
    """Every module of the package, by name."""
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _resolve(node: ast.ImportFrom, source: str, is_package: bool) -> str:
    """The absolute module of a ``from X import ...`` (relative imports resolved)."""
    if not node.level:
        return node.module or ""
    base = source.split(".")
    if not is_package:
        base = base[:-1]
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _literal_import(node: ast.Call) -> str | None:
    """The module of ``importlib.import_module("dexkin...")`` / ``__import__("dexkin...")``."""
    f = node.func
    name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else None
    if name not in ("import_module", "__import__") or not node.args:
        return None
    arg = node.args[0]
    if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
        return arg.value
    return None


def imports(name: str, path: Path, known: dict[str, Path]) -> list[Edge]:
    """The imports of dexkin modules in one file (``from pkg import sub``: the submodule)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    is_package = path.name == "__init__.py"
    out: list[Edge] = []
    for node in ast.walk(tree):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            mod = _resolve(node, name, is_package)
            targets = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in known else mod
                       for a in node.names]
        elif isinstance(node, ast.Call):
            lit = _literal_import(node)
            targets = [] if lit is None else [lit]
        for t in targets:
            e = Edge(name, t, path, node.lineno)
            if (t == "dexkin" or t.startswith("dexkin.")) and e not in out:
                out.append(e)
    return out


def layer(module: str) -> str:
    """The layer of a module: a base module, a library package, io, app, cli or the root."""
    parts = module.split(".")
    if len(parts) == 1:
        return "root"
    top = parts[1]
    return "cli" if top == "__main__" else top


def allowed(source: str, target: str) -> bool:
    """Whether a module of layer ``source`` may import one of layer ``target``."""
    if source in BASE:
        return target in BASE
    if target == "root":
        return True  # the version and the lazy attributes, for everyone above the base
    if source == "root":
        return target in BASE or target in LIBRARY
    if target in BASE or source == target:
        return True
    order = LIBRARY + UPPER
    return source in order and target in order and order.index(target) < order.index(source)


def violations() -> list[Edge]:
    """Every import against the layers (module docstring)."""
    known = modules()
    found = []
    for name, path in known.items():
        for e in imports(name, path, known):
            if not allowed(layer(e.source), layer(e.target)):
                found.append(e)
    return found


def test_every_module_is_in_a_layer() -> None:
    unknown = sorted({layer(m) for m in modules()} - set(BASE + LIBRARY + UPPER + ("root",)))
    assert not unknown, f"modules outside the layers of tests/test_architecture.py: {unknown}"


def test_the_layer_rules_themselves() -> None:
    """The rules on a few pairs (so that a broken rule cannot pass every module)."""
    assert allowed("lie", "exceptions") and allowed("viz", "lie") and allowed("fast", "fast")
    assert not allowed("lie", "surfaces") and not allowed("fast", "planning")
    assert not allowed("planning", "io") and not allowed("viz", "app")
    assert allowed("io", "viz") and not allowed("io", "app") and not allowed("io", "cli")
    assert allowed("app", "io") and not allowed("app", "cli") and allowed("cli", "app")
    assert not allowed("exceptions", "lie") and allowed("_validation", "_files")
    assert not allowed("_output", "io") and allowed("grasp", "root")


def test_the_reader_sees_every_kind_of_import(tmp_path: Path) -> None:
    """Module level, in a function, under TYPE_CHECKING, importlib literals, relative imports."""
    pkg = tmp_path / "lie"
    pkg.mkdir()
    path = pkg / "fake.py"
    path.write_text(textwrap.dedent("""\
        import importlib
        from typing import TYPE_CHECKING

        import dexkin.grasp
        from dexkin.fast import sampling
        from . import so3

        if TYPE_CHECKING:
            from dexkin.io import Scenario

        def f():
            from dexkin.app.plan import load_goal
            return importlib.import_module("dexkin.cli"), __import__("numpy")
        """))
    known = modules()
    got = {e.target: e.line for e in imports("dexkin.lie.fake", path, known)}
    assert got == {"dexkin.grasp": 4, "dexkin.fast.sampling": 5, "dexkin.lie.so3": 6,
                   "dexkin.io": 9, "dexkin.app.plan": 12, "dexkin.cli": 13}, got
    assert [allowed("lie", layer(t)) for t in got] == [False, False, True, False, False, False]


def test_the_import_graph_is_found() -> None:
    known = modules()
    edges = {(e.source, e.target) for n, p in known.items() for e in imports(n, p, known)}
    assert ("dexkin", "dexkin.exceptions") in edges
    assert ("dexkin.cli.analyze", "dexkin.app") in edges  # an import inside the command
    assert len(edges) > 200, len(edges)


def test_imports_flow_one_way() -> None:
    bad = violations()
    for e in bad:
        print(e)
    assert not bad, "imports against the layers:\n" + "\n".join(map(str, bad))


def _first_docstring(path: Path) -> str:
    return ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""


def test_no_module_over_600_lines_without_a_reason() -> None:
    big = []
    for name, path in modules().items():
        n = len(path.read_text(encoding="utf-8").splitlines())
        if n > MAX_MODULE_LINES and not any(
                line.lstrip().startswith("Size:") for line in _first_docstring(path).splitlines()):
            big.append(f"{name} ({path.relative_to(ROOT)}): {n} lines")
    for b in big:
        print(b)
    assert not big, (f"modules over {MAX_MODULE_LINES} lines without a 'Size:' line in their "
                     "docstring:\n" + "\n".join(big))
