"""Parametric chart expressions are parsed by a whitelist, never evaluated as Python (issue 13 #1).

Every hostile string below must be refused with a SurfaceDefinitionError, quickly, without side
effects (the strings that would write a canary file are checked for it); valid expressions must
give the same SymPy expressions as building them from SymPy objects (an independent route).
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from dexkin.exceptions import SurfaceDefinitionError
from dexkin.surfaces import ParametricSurface

sp = pytest.importorskip("sympy")

#: Strings that write the canary file ``{p}`` if anything evaluates them as Python.
WRITERS = [
    "__import__('os').system('touch {p}')",
    "__import__('os').system('touch {p}') * 0",
    "u + 0*__import__('os').system('touch {p}')",
    "open('{p}', 'w')",
    "exec(\"open('{p}', 'w')\")",
    "eval(\"open('{p}', 'w')\")",
    "(lambda: open('{p}', 'w'))()",
    "u.__class__.__init__.__globals__['__builtins__']['open']('{p}', 'w')",
    "().__class__.__base__.__subclasses__()[0]",
    "sin.__globals__['__builtins__']['open']('{p}', 'w')",
    "getattr(u, 'diff')",
    "u; open('{p}', 'w')",
    "u\nopen('{p}', 'w')",
    "[open('{p}', 'w') for u in (1,)]",
    "u if open('{p}', 'w') else v",
    # Fullwidth letters: Python folds identifiers to NFKC, so this is __import__ to compile().
    "\uff3f\uff3fimport\uff3f\uff3f('os').system('touch {p}')",
]

#: Other strings that are not a chart coordinate in the whitelisted syntax.
REFUSED = [
    "import os", "lambda u: u", "u.diff(u)", "u.__class__", "__builtins__", "__import__",
    "_", "u[0]", "{u: v}", "(u, v)", "[u]", "'u'", "b'u'", "f'{u}'", "u @ v", "u % v", "u // v",
    "u == v", "u < v", "u > v", "u != v", "~u", "u & v", "u | v", "u << 2", "not u", "u and v",
    "u := 1", "u = 1", "u += 1", "u: v", "...", "None", "True", "x", "w*u", "Symbol('x')",
    "Function('f')(u)", "S.One", "I*u", "1j*u", "oo", "nan", "zoo", "Integral(u, u)",
    "integrate(u, u)", "factorial(u)", "u!", "gamma(u)", "sympify('u')", "sin", "sin(u, v)",
    "atan2(u)", "sin()", "log(u, 2, 3)", "pi(u)", "E(u)", "u(1)", "2(u)", "sin(u=1)",
    "sin(*u)", "sin(**u)", "0x10*u", "0b11*u", "0o7*u", "1_000*u", "u\\\nv", "# comment",
    "", "   ", "\x00", "u\x00", "(", ")", "u +* v", "(u", "u)", "u,", ",u", "1e400*u", "1e-400*u",
    "u + 1" + "0" * 70, "sqrt(-1)", "log(0)", "1/0", "0**-1", "acos(2)", "(-8)**(1/3)",
    "exp(1000)", "u*exp(exp(exp(10)))", "ｕ", "sin\u200b(u)",
]

#: Exponent towers and other constants whose exact value is astronomically large.
TOWERS = [
    "9**9**9**9", "9**9**9", "u*9**9**9", "u**9**9**9", "(9**9)**9**9", "2**2**2**2**2**2",
    "10**10**10", "(1/2)**10**9", "u + (1/3)**100000000", "((3/2)**100)**100",
    "(((1000001/1000000)**64)**64)**64", "2^2^2^2^2^2", "sqrt(2)**1000000000",
    "E**(9**9**9)", "exp(9**9**9)", "sin(9**9**9)", "u*(7**7)**(7**7)",
]

#: Too long or too deeply nested (each would be slow or recurse deeply if accepted).
HUGE = [
    "u+" * 20000 + "u",
    "(" * 900 + "u" + ")" * 900,
    "-" * 5000 + "u",
    "sin(" * 200 + "u" + ")" * 200,
    "u" * 100000,
    "*".join(f"sin(u+{k})" for k in range(1, 40)),
    "sin(" * 29 + "u" + ")" * 29,
    "1" * 5001,
]


def _corpus(p: Path) -> list[str]:
    return [s.format(p=p) for s in WRITERS] + REFUSED + TOWERS + HUGE


@pytest.mark.parametrize("index", range(len(WRITERS)))
def test_writers_are_refused_without_side_effect(tmp_path: Path, index: int) -> None:
    canary = tmp_path / "pwned"
    hostile = WRITERS[index].format(p=canary)
    with pytest.raises(SurfaceDefinitionError, match="chart expression"):
        ParametricSurface.from_expressions(["u", "v", hostile])
    assert not canary.exists()


@pytest.mark.parametrize("hostile", REFUSED, ids=[repr(s)[:40] for s in REFUSED])
def test_non_whitelisted_syntax_is_refused(hostile: str) -> None:
    with pytest.raises(SurfaceDefinitionError, match="chart expression"):
        ParametricSurface.from_expressions([hostile, "v", "u"])


@pytest.mark.parametrize("hostile", TOWERS + HUGE, ids=[repr(s)[:40] for s in TOWERS + HUGE])
def test_towers_and_huge_strings_are_refused(hostile: str) -> None:
    with pytest.raises(SurfaceDefinitionError, match="chart expression"):
        ParametricSurface.from_expressions(["u", hostile, "v"])


def test_messages_are_one_bounded_line() -> None:
    for hostile in _corpus(Path("/nonexistent/pwned")):
        with pytest.raises(SurfaceDefinitionError) as info:
            ParametricSurface.from_expressions(["u", "v", hostile])
        msg = str(info.value)
        assert "\n" not in msg and len(msg) < 600, (hostile[:40], msg[:200])


def test_the_corpus_is_refused_quickly_in_a_fresh_process(tmp_path: Path) -> None:
    """A watchdog for hangs: exact SymPy arithmetic (9**9**9**9) cannot be interrupted in the
    test process, so the whole corpus runs in a child that must finish within the timeout."""
    script = textwrap.dedent("""
        import sys
        from dexkin.exceptions import SurfaceDefinitionError
        from dexkin.surfaces import ParametricSurface
        sys.path.insert(0, sys.argv[1])
        from test_expressions import _corpus
        from pathlib import Path
        for s in _corpus(Path(sys.argv[2]) / "pwned"):
            try:
                ParametricSurface.from_expressions(["u", s, "v"])
            except SurfaceDefinitionError:
                continue
            raise SystemExit(f"accepted: {s[:60]!r}")
        print("all refused")
    """)
    r = subprocess.run([sys.executable, "-c", script, str(Path(__file__).parent), str(tmp_path)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "all refused" in r.stdout, r.stderr[-2000:]
    assert not (tmp_path / "pwned").exists()


# --------------------------------------------------------------------------- valid expressions
u_, v_ = sp.symbols("u v", real=True)

#: (string, the same expression built from SymPy objects)
VALID = [
    ("u", u_),
    ("0.7*cos(u)*cos(v)", 0.7 * sp.cos(u_) * sp.cos(v_)),
    ("u^2 + v**3", u_**2 + v_**3),
    ("-0.5*(u**2 + v**2)", -0.5 * (u_**2 + v_**2)),
    ("sqrt(u**2 + 1)", sp.sqrt(u_**2 + 1)),
    ("atan2(u, v + 2)", sp.atan2(u_, v_ + 2)),
    ("abs(u) + Abs(v)", sp.Abs(u_) + sp.Abs(v_)),
    ("log(u + 2, 10) + log(v + 3)", sp.log(u_ + 2, 10) + sp.log(v_ + 3)),
    ("exp(-u**2) * sinh(v) / cosh(v) + tanh(u)", sp.exp(-u_**2) * sp.sinh(v_) / sp.cosh(v_)
     + sp.tanh(u_)),
    ("2*pi*u + E**v", 2 * sp.pi * u_ + sp.E**v_),
    ("1.5e-3*u - +v", sp.Float("1.5e-3") * u_ - v_),
    ("asin(u/2) + acos(v/2) + atan(u) + tan(v)", sp.asin(u_ / 2) + sp.acos(v_ / 2)
     + sp.atan(u_) + sp.tan(v_)),
    ("u**(3/2) + (1/3)*v + 2**10", u_**sp.Rational(3, 2) + sp.Rational(1, 3) * v_ + 1024),
    ("sin(sin(sin(u)))", sp.sin(sp.sin(sp.sin(u_)))),
    ("u**64 + 3**40", u_**64 + 3**40),
    ("12", sp.Integer(12)),
]


@pytest.mark.parametrize(("text", "expected"), VALID, ids=[t for t, _ in VALID])
def test_valid_expressions_parse_as_sympy_builds_them(text: str, expected) -> None:
    s = ParametricSurface.from_expressions([text, "v", "u"])
    assert s.expressions is not None
    assert sp.simplify(s.expressions[0] - expected) == 0
    assert s.expressions[0] == expected  # the same tree, not only the same value


def test_custom_symbols_are_whitelisted_and_others_not() -> None:
    s = ParametricSurface.from_expressions(["s", "t", "s*t"], symbols=("s", "t"))
    assert s.expressions is not None and str(s.expressions[2]) == "s*t"
    with pytest.raises(SurfaceDefinitionError, match=r"\['u'\]"):
        ParametricSurface.from_expressions(["s", "t", "u"], symbols=("s", "t"))


@pytest.mark.parametrize("symbols", [("u", "u"), ("sin", "v"), ("__import__", "v"),
                                     ("u", "lambda"), ("u.x", "v"), ("u", "")])
def test_bad_chart_variable_names_are_refused(symbols) -> None:
    with pytest.raises(SurfaceDefinitionError, match="variable"):
        ParametricSurface.from_expressions(["u", "v", "0"], symbols=symbols)


def test_non_string_non_sympy_inputs_are_refused() -> None:
    class Sneaky:
        def __str__(self) -> str:
            return "__import__('os')"

    for bad in (Sneaky(), [1], {"u": 1}, b"u", True, complex(1, 1), float("nan")):
        with pytest.raises(SurfaceDefinitionError, match="chart expression"):
            ParametricSurface.from_expressions(["u", "v", bad])
