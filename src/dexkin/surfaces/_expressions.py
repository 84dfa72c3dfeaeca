"""Whitelisted parsing of chart expressions: strings from files are never evaluated as Python.

``sympy.sympify`` evaluates its string as Python, so a scenario file could run any code through a
``parametric`` surface (issue 13 #1).  :func:`parse_chart_expression` accepts only this grammar:

* the chart variables (``u``, ``v`` by default), decimal numbers (``2``, ``0.5``, ``1.5e-3``), the
  constants ``pi`` and ``E``;
* the operators ``+ - * / **`` (``^`` means ``**``, as in SymPy) and parentheses;
* calls of the functions in :data:`FUNCTIONS` (``sin(u)``, ``atan2(u, v)``, ``log(u, 10)``).

Nothing else: no attribute access, indexing, strings, keywords, lambdas, comparisons, other names
or other functions.  The text is checked first with Python's ``tokenize`` (every token) and
``ast`` (the structure; ``ast.parse`` only parses), then rebuilt from its tokens and given to
``sympy.parsing.sympy_parser.parse_expr`` with a namespace holding only the whitelisted names
and no builtins.

Bounds, so that parsing, SymPy's exact arithmetic and differentiation stay cheap:

* at most :data:`MAX_EXPRESSION_LENGTH` characters, parentheses nested at most
  :data:`MAX_NESTING` deep, numbers of at most :data:`MAX_NUMBER_LENGTH` characters;
* every constant sub-expression (no chart variable in it) must have a finite, real value in
  float64 (``1/0``, ``sqrt(-1)``, ``exp(1000)`` and ``9**9**9`` are refused);
* SymPy computes integer powers of exact numbers exactly (``(1/2)**10**9`` would need a
  billion digits): an estimate of the digits that exact arithmetic needs (the digits of the
  integers, times the constant exponents they are raised to) must stay below
  :data:`MAX_EXACT_DIGITS`.
"""

from __future__ import annotations

import ast
import io
import keyword
import math
import re
import tokenize
from collections.abc import Callable
from typing import Any

from dexkin.exceptions import SurfaceDefinitionError

__all__ = [
    "CONSTANTS",
    "FUNCTIONS",
    "MAX_DERIVATIVE_SIZE",
    "MAX_EXACT_DIGITS",
    "MAX_EXPRESSION_LENGTH",
    "MAX_NESTING",
    "MAX_NUMBER_LENGTH",
    "check_chart_expression",
    "check_variable_names",
    "parse_chart_expression",
]

#: Longest expression accepted (characters).
MAX_EXPRESSION_LENGTH = 1000
#: Deepest nesting of parentheses accepted.
MAX_NESTING = 30
#: Longest number literal accepted (characters; float64 holds 17 significant digits).
MAX_NUMBER_LENGTH = 64
#: Bound on the estimated digits of SymPy's exact arithmetic on the expression's numbers.
MAX_EXACT_DIGITS = 10_000
#: Bound on the estimated size (nodes) of a second derivative of the expression: symbolic
#: differentiation of a product of n factors grows like n³ (a product of 69 sines took 8
#: minutes to differentiate and compile).
MAX_DERIVATIVE_SIZE = 3_000

#: The functions an expression may call, with their numbers of arguments.
FUNCTIONS: dict[str, tuple[int, ...]] = {
    "sin": (1,), "cos": (1,), "tan": (1,), "asin": (1,), "acos": (1,), "atan": (1,),
    "atan2": (2,), "sinh": (1,), "cosh": (1,), "tanh": (1,), "asinh": (1,), "acosh": (1,),
    "atanh": (1,), "exp": (1,), "log": (1, 2), "sqrt": (1,), "abs": (1,), "Abs": (1,),
}
#: The named constants an expression may use.
CONSTANTS: tuple[str, ...] = ("pi", "E")

_OPERATORS = frozenset({"+", "-", "*", "/", "**", "^", "(", ")", ","})
_DECIMAL = re.compile(r"(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_ALLOWED_CHARS = re.compile(r"[\x20-\x7e\t]*")
_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")

# Float values of the whitelisted functions (for the range checks of constants).
_FLOAT_FUNCTIONS: dict[str, Callable[..., float]] = {
    "sin": math.sin, "cos": math.cos, "tan": math.tan, "asin": math.asin, "acos": math.acos,
    "atan": math.atan, "atan2": math.atan2, "sinh": math.sinh, "cosh": math.cosh,
    "tanh": math.tanh, "asinh": math.asinh, "acosh": math.acosh, "atanh": math.atanh,
    "exp": math.exp, "log": math.log, "sqrt": math.sqrt, "abs": abs, "Abs": abs,
}
_FLOAT_CONSTANTS = {"pi": math.pi, "E": math.e}


def _short(text: str, limit: int = 60) -> str:
    r = repr(text)
    return r if len(r) <= limit else r[:limit - 4] + "...'"


def check_variable_names(symbols: tuple[str, str]) -> None:
    """Refuse chart variable names that are not plain, distinct, non-reserved identifiers.

    Raises:
        SurfaceDefinitionError: naming the offending variable.
    """
    if (not isinstance(symbols, tuple | list) or len(symbols) != 2
            or not all(isinstance(s, str) for s in symbols)):
        raise SurfaceDefinitionError(f"the chart variables must be two names; got {symbols!r}")
    for s in symbols:
        if (not _IDENTIFIER.fullmatch(s) or s.startswith("_") or keyword.iskeyword(s)
                or s in FUNCTIONS or s in CONSTANTS):
            raise SurfaceDefinitionError(
                f"chart variable {_short(s)} must be a plain name (letters, digits, _; not "
                f"starting with _), not a keyword, function or constant")
    if symbols[0] == symbols[1]:
        raise SurfaceDefinitionError(f"the two chart variables must differ; got {symbols!r}")


def _tokens(text: str, variables: tuple[str, str]) -> list[str]:
    """The token strings of ``text`` after the whitelist check (``^`` turned into ``**``)."""
    if len(text) > MAX_EXPRESSION_LENGTH:
        raise SurfaceDefinitionError(
            f"chart expression {_short(text)} is too long: {len(text)} characters (at most "
            f"{MAX_EXPRESSION_LENGTH})")
    if not _ALLOWED_CHARS.fullmatch(text):
        bad = next(c for c in text if not _ALLOWED_CHARS.fullmatch(c))
        raise SurfaceDefinitionError(
            f"chart expression {_short(text)} contains the character {bad!r}; only printable "
            "ASCII on one line is allowed")
    stripped = text.strip()
    if not stripped:
        raise SurfaceDefinitionError(f"chart expression {_short(text)} is empty")
    try:
        toks = list(tokenize.generate_tokens(io.StringIO(stripped).readline))
    except (tokenize.TokenError, SyntaxError) as exc:
        raise SurfaceDefinitionError(
            f"cannot parse chart expression {_short(text)}: {exc.args[0]}") from None
    out: list[str] = []
    unknown: list[str] = []
    depth = 0
    names = set(variables) | set(FUNCTIONS) | set(CONSTANTS)
    for tok in toks:
        kind, s = tok.type, tok.string
        if kind in (tokenize.NEWLINE, tokenize.NL, tokenize.ENDMARKER):
            continue
        if kind == tokenize.NAME:
            if s not in names:
                if s not in unknown:
                    unknown.append(s)
                continue
        elif kind == tokenize.NUMBER:
            if not _DECIMAL.fullmatch(s):
                raise SurfaceDefinitionError(
                    f"chart expression {_short(text)}: {_short(s)} is not a decimal number")
            if len(s) > MAX_NUMBER_LENGTH:
                raise SurfaceDefinitionError(
                    f"chart expression {_short(text)}: a number of {len(s)} characters (at "
                    f"most {MAX_NUMBER_LENGTH})")
            x = float(s)
            mantissa = re.split("[eE]", s)[0]
            if not math.isfinite(x) or (x == 0.0 and mantissa.strip("0.")):
                raise SurfaceDefinitionError(
                    f"chart expression {_short(text)}: the number {s} is outside the float64 "
                    "range")
        elif kind == tokenize.OP and s in _OPERATORS:
            if s == "(":
                depth += 1
                if depth > MAX_NESTING:
                    raise SurfaceDefinitionError(
                        f"chart expression {_short(text)} nests parentheses deeper than "
                        f"{MAX_NESTING}")
            elif s == ")":
                depth -= 1
            elif s == "^":
                s = "**"
        else:
            if unknown:  # report the names first: they come before it
                raise _unknown_names(text, variables, unknown)
            what = "string" if kind == tokenize.STRING else "operator or character"
            raise SurfaceDefinitionError(
                f"cannot parse chart expression {_short(text)}: the {what} {_short(s, 20)} is "
                "not allowed (allowed: numbers, + - * / ** ^, parentheses, the chart variables "
                "and whitelisted functions)")
        out.append(s)
    if unknown:
        raise _unknown_names(text, variables, unknown)
    return out


def _unknown_names(text: str, variables: tuple[str, str],
                   unknown: list[str]) -> SurfaceDefinitionError:
    return SurfaceDefinitionError(
        f"chart expressions may only use the variables {tuple(variables)}, the constants "
        f"{', '.join(CONSTANTS)} and the functions {', '.join(FUNCTIONS)}; found "
        f"[{', '.join(_short(n, 30) for n in sorted(unknown))}] in {_short(text)}")


class _Value:
    """What the checks know of a sub-expression.

    Attributes:
        value: its float value (None: it depends on the variables).
        digits: estimated digits of SymPy's exact arithmetic on its numbers.
        size: its number of nodes; ``d1``, ``d2``: estimated node counts of its first and
            second derivatives (product and chain rules applied to the tree, no sharing).
    """

    __slots__ = ("d1", "d2", "digits", "size", "value")

    def __init__(self, value: float | None, digits: float, size: float = 1.0, d1: float = 0.0,
                 d2: float = 0.0) -> None:
        self.value = value
        self.digits = digits
        self.size = size
        self.d1 = d1
        self.d2 = d2


def _derivative_sizes(node: ast.AST, parts: list[_Value], variables: tuple[str, str]
                      ) -> tuple[float, float, float]:
    """(size, d1, d2) of a node from those of its children (see :class:`_Value`)."""
    if isinstance(node, ast.Name):
        return 1.0, float(node.id in variables), 0.0
    if not parts:
        return 1.0, 0.0, 0.0
    size = 1.0 + sum(p.size for p in parts)
    if all(p.value is not None for p in parts):  # a constant: derivatives vanish
        return size, 0.0, 0.0
    s = [p.size for p in parts]
    d1 = [p.d1 for p in parts]
    d2 = [p.d2 for p in parts]
    if isinstance(node, ast.UnaryOp):
        return size, d1[0] + 1, d2[0] + 1
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add | ast.Sub):
        return size, d1[0] + d1[1] + 1, d2[0] + d2[1] + 1
    const = [p.value is not None for p in parts]
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult | ast.Div):
        # (ab)' = a'b + ab', (ab)'' = a''b + 2a'b' + ab'' (a/b: the same with b⁻¹, larger).
        k = 2.0 if isinstance(node.op, ast.Div) else 1.0
        if const[1]:
            return size, s[1] + d1[0] + 1, s[1] + d2[0] + 1
        if const[0]:
            return size, s[0] + k * (s[1] + d1[1]) + 1, s[0] + k * (s[1] + d2[1]) + 1
        first = d1[0] + s[1] + s[0] + k * d1[1] + 3
        second = d2[0] + s[1] + 2 * (d1[0] + k * d1[1]) + s[0] + k * d2[1] + 5
        return size, first, second
    if isinstance(node, ast.BinOp):
        if const[1]:  # (a^c)' = c a^(c-1) a'
            return (size, s[0] + 2 * s[1] + d1[0] + 4,
                    2 * (s[0] + s[1]) + 2 * d1[0] + d2[0] + 8)
        # (a^b)' = a^b (b' log a + b a'/a)
        first = 3 * s[0] + 2 * s[1] + d1[0] + d1[1] + 6
        second = 3 * (s[0] + s[1]) + 3 * (d1[0] + d1[1]) + d2[0] + d2[1] + 10
        return size, first, second
    # f(a): f'(a) a', f''(a) a'^2 + f'(a) a''
    first = sum(s) + sum(d1) + 3
    second = 2 * sum(s) + 2 * sum(d1) + sum(d2) + 8
    return size, first, second


def _check_structure(tree: ast.Expression, text: str, variables: tuple[str, str]) -> None:
    """Walk the AST (iteratively, post-order): allowed nodes, arities and the numeric bounds."""
    done: dict[int, _Value] = {}
    stack: list[tuple[ast.AST, bool]] = [(tree.body, False)]
    where = f"chart expression {_short(text)}"

    def fail(reason: str) -> SurfaceDefinitionError:
        return SurfaceDefinitionError(f"{where}: {reason}")

    while stack:
        node, expanded = stack.pop()
        if not expanded:
            stack.append((node, True))
            if isinstance(node, ast.BinOp):
                if not isinstance(node.op, ast.Add | ast.Sub | ast.Mult | ast.Div | ast.Pow):
                    raise fail(f"the operator {type(node.op).__name__} is not allowed")
                stack += [(node.left, False), (node.right, False)]
            elif isinstance(node, ast.UnaryOp):
                if not isinstance(node.op, ast.UAdd | ast.USub):
                    raise fail(f"the operator {type(node.op).__name__} is not allowed")
                stack.append((node.operand, False))
            elif isinstance(node, ast.Call):
                if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
                    raise fail("only the whitelisted functions may be called "
                               f"({', '.join(FUNCTIONS)})")
                if node.keywords or any(isinstance(a, ast.Starred) for a in node.args):
                    raise fail(f"{node.func.id}() takes plain arguments only")
                if len(node.args) not in FUNCTIONS[node.func.id]:
                    n = " or ".join(map(str, FUNCTIONS[node.func.id]))
                    raise fail(f"{node.func.id}() takes {n} arguments; got {len(node.args)}")
                stack += [(a, False) for a in node.args]
            elif isinstance(node, ast.Name):
                if node.id in FUNCTIONS:
                    raise fail(f"the function {node.id} must be called, as in {node.id}(u)")
                if node.id not in variables and node.id not in CONSTANTS:  # pragma: no cover
                    raise fail(f"unknown name {node.id!r}")  # the tokens were checked
            elif isinstance(node, ast.Constant):
                if type(node.value) not in (int, float):
                    raise fail(f"{node.value!r} is not a real number")
            else:
                raise fail(f"{type(node).__name__} is not allowed (only arithmetic on numbers, "
                           "the chart variables and whitelisted functions)")
            continue
        res = _evaluate(node, done, fail, variables)
        children = [done[id(c)] for c in ast.iter_child_nodes(node) if id(c) in done]
        res.size, res.d1, res.d2 = _derivative_sizes(node, children, variables)
        done[id(node)] = res
        if res.d2 > MAX_DERIVATIVE_SIZE:
            raise fail(f"its second derivatives would have about {res.d2:.3g} terms (at most "
                       f"{MAX_DERIVATIVE_SIZE}); SymPy would take too long to build them")
        if res.digits > MAX_EXACT_DIGITS:
            raise fail(f"exact arithmetic on its numbers would need about {res.digits:.3g} "
                       f"digits (at most {MAX_EXACT_DIGITS}); use smaller constant exponents "
                       "or decimal numbers")


def _evaluate(node: ast.AST, done: dict[int, _Value],
              fail: Callable[[str], SurfaceDefinitionError],
              variables: tuple[str, str]) -> _Value:
    """The :class:`_Value` of a node whose children are in ``done``."""
    if isinstance(node, ast.Constant):
        x = node.value
        if isinstance(x, int):
            return _Value(float(x), float(len(str(x).lstrip("0")) or 1))
        if not isinstance(x, float) or not math.isfinite(x):
            raise fail(f"the number {x!r} is outside the float64 range")
        return _Value(float(x), 0.0)
    if isinstance(node, ast.Name):
        if node.id in variables:
            return _Value(None, 0.0)
        return _Value(_FLOAT_CONSTANTS[node.id], 0.0)
    if isinstance(node, ast.UnaryOp):
        a = done[id(node.operand)]
        return _Value(None if a.value is None else
                      (-a.value if isinstance(node.op, ast.USub) else a.value), a.digits)
    if isinstance(node, ast.Call):
        assert isinstance(node.func, ast.Name)
        func = _FLOAT_FUNCTIONS[node.func.id]
        args = [done[id(a)] for a in node.args]
        digits = sum(a.digits for a in args)
        vals = [a.value for a in args]
        if any(v is None for v in vals):
            return _Value(None, digits)
        return _Value(_real(lambda: func(*vals), fail,
                            f"{node.func.id}({', '.join(map(repr, vals))})"), digits)
    assert isinstance(node, ast.BinOp)
    a, b = done[id(node.left)], done[id(node.right)]
    if isinstance(node.op, ast.Pow):
        if b.value is None:
            digits = a.digits + b.digits
        else:
            digits = a.digits * max(1.0, abs(b.value)) + b.digits
        if a.value is None or b.value is None:
            return _Value(None, digits)
        av, bv = a.value, b.value
        return _Value(_real(lambda: math.pow(av, bv), fail, f"{av!r}**{bv!r}"), digits)
    digits = a.digits + b.digits
    if a.value is None or b.value is None:
        return _Value(None, digits)
    av, bv = a.value, b.value
    ops: dict[type, Callable[[], float]] = {
        ast.Add: lambda: av + bv, ast.Sub: lambda: av - bv, ast.Mult: lambda: av * bv,
        ast.Div: lambda: av / bv}
    return _Value(_real(ops[type(node.op)], fail, "a constant"), digits)


def _real(compute: Callable[[], Any], fail: Callable[[str], SurfaceDefinitionError],
          what: str) -> float:
    """A constant's value, which must be a finite real float64."""
    try:
        x = compute()
    except ZeroDivisionError:
        raise fail(f"{what} divides by zero") from None
    except OverflowError:
        raise fail(f"the constant {what} overflows float64") from None
    except ValueError:
        raise fail(f"the constant {what} is not a real number") from None
    if not isinstance(x, float | int) or not math.isfinite(x):
        raise fail(f"the constant {what} is not a finite real number (got {x!r})")
    return float(x)


def check_chart_expression(text: str, variables: tuple[str, str] = ("u", "v")) -> str:
    """Check one chart coordinate against the grammar and bounds (module docstring).

    Needs no SymPy: scenario validation uses it, so a validated scenario holds no expression
    outside the grammar.

    Args:
        text: the expression.
        variables: the names of the two chart variables.

    Returns:
        The expression rebuilt from its checked tokens (what SymPy is given to parse).

    Raises:
        SurfaceDefinitionError: for anything outside the grammar or the bounds.
    """
    if not isinstance(text, str):
        raise SurfaceDefinitionError(
            f"chart expression must be a string; got a {type(text).__name__}")
    check_variable_names(variables)
    source = " ".join(_tokens(text, variables))
    try:
        tree = ast.parse(source, mode="eval")
    except (SyntaxError, ValueError, MemoryError, RecursionError) as exc:
        reason = exc.msg if isinstance(exc, SyntaxError) else type(exc).__name__
        raise SurfaceDefinitionError(
            f"cannot parse chart expression {_short(text)}: {reason}") from None
    _check_structure(tree, text, variables)
    return source


def parse_chart_expression(text: str, variables: dict[str, Any]) -> Any:
    """Parse one chart coordinate with the whitelisted grammar (module docstring).

    Args:
        text: the expression, e.g. ``"0.7*cos(u)*cos(v)"``.
        variables: the two chart variables, ``{name: sympy.Symbol}``.

    Returns:
        The SymPy expression.

    Raises:
        SurfaceDefinitionError: for anything outside the grammar or the bounds; the message
            quotes (the start of) the text.
    """
    import sympy as sp
    from sympy.parsing.sympy_parser import auto_number, parse_expr

    source = check_chart_expression(text, tuple(variables))  # type: ignore[arg-type]
    local: dict[str, Any] = {
        "sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "asin": sp.asin, "acos": sp.acos,
        "atan": sp.atan, "atan2": sp.atan2, "sinh": sp.sinh, "cosh": sp.cosh, "tanh": sp.tanh,
        "asinh": sp.asinh, "acosh": sp.acosh, "atanh": sp.atanh, "exp": sp.exp, "log": sp.log,
        "sqrt": sp.sqrt, "abs": sp.Abs, "Abs": sp.Abs, "pi": sp.pi, "E": sp.E, **variables}
    glob: dict[str, Any] = {"__builtins__": {}, "Integer": sp.Integer, "Float": sp.Float}
    try:
        expr = parse_expr(source, local_dict=local, global_dict=glob,
                          transformations=(auto_number,), evaluate=True)
    except (sp.SympifyError, TypeError, ValueError, SyntaxError, ArithmeticError,
            NameError) as exc:
        raise SurfaceDefinitionError(
            f"cannot parse chart expression {_short(text)}: {type(exc).__name__}") from None
    return expr
