"""Number formatting shared by the reports (text and JSON) of :mod:`dexkin.app`.

JSON numbers are Python floats with −0 printed as 0 and NaN / inf as null; text reports print
vectors with 6 decimals (never −0) and other numbers with 3 or 4 significant digits.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__: list[str] = []


def _num(x: Any) -> float | None:
    """A JSON number: a Python float (−0 as 0), None for NaN or inf."""
    v = float(x)
    return v + 0.0 if math.isfinite(v) else None


def _list(a: ArrayLike) -> Any:
    """Nested lists of JSON numbers."""
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim == 0:
        return _num(arr)
    return [_list(x) for x in arr]


def _opt_list(a: ArrayLike | None) -> Any:
    """:func:`_list`, or None for None."""
    return None if a is None else _list(a)


def _fmt3(x: float | None) -> str:
    """3 significant digits (as the other margins of the report), -0 as 0."""
    return "-" if x is None else f"{x + 0.0:.3g}"


def _fmt(x: float) -> str:
    """A number in a text report: 4 significant digits, inf as 'inf', -0 as 0."""
    return f"{x + 0.0:.4g}" if math.isfinite(x) else ("inf" if x > 0 else "-inf")


def _dumps(obj: Any, indent: int | None, level: int = 0) -> str:
    """JSON with nested containers indented, but lists of scalars kept on one line."""
    if indent is None:
        return json.dumps(obj, allow_nan=False, ensure_ascii=False)
    pad, inner = " " * (indent * level), " " * (indent * (level + 1))
    if isinstance(obj, dict) and obj:
        items = [f"{inner}{json.dumps(str(k))}: {_dumps(v, indent, level + 1)}"
                 for k, v in obj.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(obj, list) and any(isinstance(x, dict | list) for x in obj):
        items = [f"{inner}{_dumps(v, indent, level + 1)}" for v in obj]
        return "[\n" + ",\n".join(items) + "\n" + pad + "]"
    return json.dumps(obj, allow_nan=False, ensure_ascii=False)


def _vec(v: Any) -> str:
    """A vector with 6 decimals; values that round to zero are printed as 0 (never -0)."""
    return "(" + ", ".join(f"{round(float(x), 6) + 0.0:9.6f}" for x in v) + ")"


def _table(rows: list[list[str]]) -> list[str]:
    """Rows of cells as left-aligned columns, each line indented by two spaces."""
    widths = [max(len(r[j]) for r in rows) for j in range(len(rows[0]))]
    return ["  " + "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()
            for r in rows]
