"""Argument checks shared by the modules of dexkin.stability (scalars, integers, norms).

Wrong types (complex, booleans, strings, objects, arrays where a number is expected) raise
:class:`~dexkin.exceptions.ShapeError` (a ``ValueError``), like
:func:`dexkin._validation.as_float_array`; values out of range raise the error class the caller
names (default :class:`~dexkin.exceptions.DexkinError`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from dexkin._validation import as_float_array
from dexkin.exceptions import DexkinError, ShapeError

F = NDArray[np.float64]


def real_scalar(value: object, name: str, *, low: float | None = None, strict: bool = False,
                error: type[DexkinError] = DexkinError) -> float:
    """``value`` as a finite float, at least ``low`` (above it with ``strict``).

    Raises:
        ShapeError: not a single real number (complex, bool, str, None, an array of size ≠ 1),
            or NaN / inf.
        error: below ``low``.
    """
    if (value is None or isinstance(value, bool | np.bool_ | str | bytes)
            or np.ndim(value) != 0):  # type: ignore[arg-type]
        raise ShapeError(f"{name} must be a single finite real number; got {value!r}")
    x = float(as_float_array(value, (), name))  # type: ignore[arg-type]
    if low is not None and (x <= low if strict else x < low):
        raise error(f"{name} must be a finite number {'>' if strict else '≥'} {low:g}; got "
                    f"{value!r}")
    return x


def integer(value: object, name: str, *, low: int, high: int | None = None,
            error: type[DexkinError] = DexkinError) -> int:
    """``value`` as an int in ``[low, high]``.

    Raises:
        error: not an integer (floats, booleans, None, strings …) or out of range.
    """
    ok = (isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_)
          and value >= low and (high is None or value <= high))
    if not ok:
        rng = f"≥ {low}" + ("" if high is None else f" and ≤ {high}")
        raise error(f"{name} must be an integer {rng}; got {value!r}")
    return int(value)  # type: ignore[call-overload]


def norm(x: F, axis: int = -1, keepdims: bool = False) -> F:
    """Euclidean norm over ``axis`` without overflow or underflow of the squares.

    Scaled by the largest magnitude first, so that coordinates up to the largest float give a
    finite norm unless the norm itself exceeds it (then inf, without a warning).
    """
    a = np.abs(x)
    s = np.max(a, axis=axis, keepdims=True, initial=0.0)
    safe = np.where(s > 0, s, 1.0)
    with np.errstate(over="ignore"):
        out = s * np.sqrt(np.sum((a / safe) ** 2, axis=axis, keepdims=True))
    return out if keepdims else np.squeeze(out, axis=axis)
