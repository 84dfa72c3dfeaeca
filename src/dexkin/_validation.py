"""Input validation at the public boundary: dtypes, shapes, finiteness, ranges.

Every public function of dexkin validates its numeric arguments with the functions here, so that
bad input is refused the same way everywhere, with a :class:`~dexkin.exceptions.ShapeError`
(a ``ValueError``) naming the argument and what was received:

* :func:`as_float_array` — a real array with the given trailing (core) shape, as float64.
  Integer and boolean arrays are converted; complex, object, string, bytes and datetime arrays
  are refused (naming the dtype), as are ragged lists, non-finite values (unless
  ``finite=False``) and the wrong trailing axes.  Leading batch axes may be empty (``(0, …)``).
* :func:`as_matrix` — a real ``(..., rows, cols)`` array of any size.
* :func:`as_float` and :func:`as_int` — one real number (optionally within bounds), one integer;
  :func:`as_real_scalar` and :func:`as_strict_int` — the stricter forms of the options of
  dexkin.stability (no booleans of any kind, no integral floats; "a finite number ≥ low").
* :func:`scaled_norm` — a Euclidean norm that neither overflows nor underflows.
* :func:`guard_numerics` — a decorator for public functions: floating-point overflow, invalid
  operations and division by zero inside the call raise a ShapeError instead of warning (inputs
  of magnitude ~1e300 overflow double precision), and a result with NaN or inf is refused
  rather than returned.
"""

from __future__ import annotations

import functools
import math
import reprlib
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin.exceptions import ArgumentError, DexkinError, ShapeError

__all__ = ["as_float", "as_float_array", "as_int", "as_matrix", "as_real_scalar", "as_strict_int",
           "broadcast_batch", "call_guarded", "check_finite_result", "cross", "first_index",
           "guard_numerics", "read_text_file", "scaled_norm", "short_repr"]

#: Kinds of NumPy dtypes converted to float64: boolean, signed and unsigned integer, floating.
_REAL_KINDS = "biuf"

_repr = reprlib.Repr()
_repr.maxstring = 60
_repr.maxother = 60
_repr.maxlist = _repr.maxtuple = 8


def short_repr(x: object) -> str:
    """``repr(x)``, bounded to a few dozen characters (for error messages)."""
    if isinstance(x, np.ndarray):
        if x.size > 8:
            return f"array of shape {x.shape} and dtype {x.dtype}"
        try:
            return _repr.repr(x.tolist())
        except Exception:
            return f"array of shape {x.shape}"
    try:
        return _repr.repr(x)
    except Exception:
        return f"a {type(x).__name__}"


def _fmt_shape(shape: tuple[int, ...]) -> str:
    inner = ", ".join(str(s) for s in shape)
    return f"(..., {inner})" if shape else "(...)"


def _real_array(x: ArrayLike, name: str, expected: str) -> NDArray[np.float64]:
    """``x`` as float64, refusing what is not real numbers."""
    if isinstance(x, np.ndarray):
        arr = x
    else:
        try:
            arr = np.asarray(x)
        except (TypeError, ValueError, OverflowError):
            raise ShapeError(f"{name} must be {expected}; got {type(x).__name__} "
                             f"{short_repr(x)}, which is not an array of numbers (ragged "
                             "or mixed nesting)") from None
    if arr.dtype.kind not in _REAL_KINDS:
        why = " (dexkin works in real arithmetic)" if arr.dtype.kind == "c" else ""
        raise ShapeError(f"{name} must be {expected}; got {type(x).__name__} "
                         f"{short_repr(x)} of dtype {arr.dtype}{why}")
    if arr.dtype != np.float64:
        arr = arr.astype(np.float64)
    return arr


def as_float_array(
    x: ArrayLike, trailing: tuple[int, ...], name: str, *, finite: bool = True,
    batch: bool = True,
) -> NDArray[np.float64]:
    """Return ``x`` as a float64 array whose last axes are ``trailing``.

    Args:
        x: array-like of real numbers (integer and boolean arrays are converted).
        trailing: the core shape, e.g. ``(3,)`` or ``(4, 4)``; ``()`` for batches of scalars.
        name: the argument's name, for the messages.
        finite: refuse NaN and inf.
        batch: allow leading batch axes (False: the shape must be ``trailing`` exactly).

    Raises:
        ShapeError: for complex, object, string or other non-real dtypes (naming the dtype),
            input that is not an array of numbers, trailing axes that differ (naming the shape
            received and expected), batch axes when ``batch`` is False, or, when ``finite``,
            NaN or inf (naming the batch index).
    """
    # This runs at every public entry, also on calls made inside the library: the common case
    # (a float64 array of the right shape) is kept to a few microseconds, and messages are built
    # only when they are raised.
    if type(x) is np.ndarray and x.dtype == np.float64:
        arr = x
    else:
        arr = _real_array(x, name,
                          f"a numeric array of shape {_fmt_shape(trailing)} (real numbers)")
    k = len(trailing)
    if arr.ndim < k or arr.shape[arr.ndim - k:] != tuple(trailing):
        raise ShapeError(
            f"{name} must have shape {_fmt_shape(trailing)}; got shape {arr.shape}"
        )
    if not batch and arr.ndim != k:
        raise ShapeError(f"{name} must have shape {tuple(trailing)}; got shape {arr.shape} (no "
                         "batch axes allowed)")
    if finite and not np.isfinite(arr).all():
        bad = np.argwhere(~np.isfinite(arr.reshape(arr.shape[: arr.ndim - k] + (-1,))))
        raise ShapeError(f"{name} must be finite; got NaN or inf at batch index "
                         f"{tuple(int(i) for i in bad[0][:-1])}")
    return arr


def as_matrix(x: ArrayLike, name: str, *, finite: bool = True) -> NDArray[np.float64]:
    """Return ``x`` as a float64 array of matrices ``(..., rows, cols)`` (any sizes).

    Raises:
        ShapeError: as :func:`as_float_array`, and for fewer than two axes.
    """
    arr = _real_array(x, name, "a matrix (..., rows, cols) of real numbers")
    if arr.ndim < 2:
        raise ShapeError(f"{name} must be a matrix (..., rows, cols); got shape {arr.shape}")
    return as_float_array(arr, arr.shape[-2:], name, finite=finite)


def as_float(x: object, name: str, *, finite: bool = True, positive: bool = False,
             nonnegative: bool = False, maximum: float | None = None,
             error: type[DexkinError] = ShapeError) -> float:
    """One real number as a Python float (a 0-d array or NumPy scalar is accepted).

    Args:
        x: the value.
        name: its name, for the messages.
        finite: refuse NaN and ±inf.
        positive: require ``x > 0``.
        nonnegative: require ``x ≥ 0``.
        maximum: require ``x ≤ maximum``.
        error: the DexkinError subclass raised (a ValueError subclass; ShapeError by default).

    Raises:
        error: for anything else than one real number, or a value out of range.
    """
    want = ("a positive number" if positive else "a number ≥ 0" if nonnegative
            else "a real number")
    if isinstance(x, (float, int)) and not isinstance(x, bool):
        v = float(x) if not isinstance(x, int) or abs(x) < 2**1023 else math.inf
    else:
        if x is None or isinstance(x, (str, bytes)):
            raise error(f"{name} must be {want}; got {short_repr(x)}")
        try:
            arr = _real_array(x, name, want)  # type: ignore[arg-type]
        except ShapeError as exc:
            raise error(str(exc)) from None
        if arr.ndim != 0:
            raise error(f"{name} must be {want} (a scalar); got an array of shape {arr.shape}")
        v = float(arr)
    if ((finite or positive or nonnegative) and math.isnan(v)) or (finite and math.isinf(v)):
        raise error(f"{name} must be {want} and finite; got {v!r}")
    if (positive and not v > 0) or (nonnegative and not v >= 0):
        raise error(f"{name} must be {want}; got {v!r}")
    if maximum is not None and not v <= maximum:
        raise error(f"{name} must be at most {maximum:g}; got {v!r}")
    return v


def as_int(x: object, name: str, *, minimum: int | None = None, maximum: int | None = None,
           error: type[DexkinError] = ShapeError) -> int:
    """One integer (a Python or NumPy integer, or an integral float) within bounds.

    Booleans are refused (``True`` is rarely meant as a count).

    Raises:
        error: for anything else, or a value outside ``[minimum, maximum]``.
    """
    def refuse() -> DexkinError:
        kind = ("a positive integer" if minimum == 1 else "a non-negative integer"
                if minimum == 0 else f"an integer ≥ {minimum}" if minimum is not None
                else "an integer")
        return error(f"{name} must be {kind}{'' if maximum is None else f' ≤ {maximum}'}; "
                     f"got {short_repr(x)}")

    if isinstance(x, (bool, np.bool_)):
        raise refuse()
    if isinstance(x, (int, np.integer)):
        v = int(x)
    elif isinstance(x, (float, np.floating)) and math.isfinite(float(x)) \
            and float(x) == math.floor(float(x)):
        v = int(x)
    elif isinstance(x, np.ndarray) and x.ndim == 0 and x.dtype.kind in "iuf":
        return as_int(x[()], name, minimum=minimum, maximum=maximum, error=error)
    else:
        raise refuse()
    if (minimum is not None and v < minimum) or (maximum is not None and v > maximum):
        raise refuse()
    return v


def as_real_scalar(value: object, name: str, *, low: float | None = None, strict: bool = False,
                   error: type[DexkinError] = ArgumentError) -> float:
    """``value`` as a finite float, at least ``low`` (above it with ``strict``).

    The stricter sibling of :func:`as_float` that dexkin.stability's options use: NumPy booleans
    are refused too, the conversion is :func:`as_float_array`'s (its messages for complex or
    non-finite values), and a value out of range is reported as "a finite number ≥ low".

    Raises:
        ShapeError: not a single real number (complex, bool, str, None, an array of size ≠ 1),
            or NaN / inf.
        error: below ``low`` (an :class:`~dexkin.exceptions.ArgumentError` by default).
    """
    if (value is None or isinstance(value, bool | np.bool_ | str | bytes)
            or np.ndim(value) != 0):  # type: ignore[arg-type]
        raise ShapeError(f"{name} must be a single finite real number; got {value!r}")
    x = float(as_float_array(value, (), name))  # type: ignore[arg-type]
    if low is not None and (x <= low if strict else x < low):
        raise error(f"{name} must be a finite number {'>' if strict else '≥'} {low:g}; got "
                    f"{value!r}")
    return x


def as_strict_int(value: object, name: str, *, low: int, high: int | None = None,
                  error: type[DexkinError] = ArgumentError) -> int:
    """``value`` as an int in ``[low, high]``: the stricter sibling of :func:`as_int`.

    Only Python and NumPy integers are accepted (not integral floats such as ``4.0``, not
    booleans), as dexkin.stability's counts (cone edges, steps) require.

    Raises:
        error: not an integer (floats, booleans, None, strings …) or out of range (an
            :class:`~dexkin.exceptions.ArgumentError` by default).
    """
    ok = (isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_)
          and value >= low and (high is None or value <= high))
    if not ok:
        rng = f"≥ {low}" + ("" if high is None else f" and ≤ {high}")
        raise error(f"{name} must be an integer {rng}; got {value!r}")
    return int(value)  # type: ignore[call-overload]


def scaled_norm(x: NDArray[np.float64], axis: int = -1,
                keepdims: bool = False) -> NDArray[np.float64]:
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


def broadcast_batch(*pairs: tuple[NDArray[Any], int], names: tuple[str, ...]) -> tuple[int, ...]:
    """Broadcast the leading (batch) axes of arrays whose last ``k`` axes are core axes.

    Args:
        pairs: (array, number of core trailing axes) for each argument.
        names: argument names, for the error message.

    Returns:
        The broadcast batch shape.

    Raises:
        ShapeError: when the batch shapes do not broadcast.
    """
    shapes = [a.shape[: a.ndim - k] for a, k in pairs]
    try:
        return tuple(np.broadcast_shapes(*shapes))
    except ValueError:
        desc = ", ".join(f"{n} batch {s}" for n, s in zip(names, shapes, strict=True))
        raise ShapeError(f"batch axes do not broadcast: {desc}") from None


def first_index(mask: NDArray[np.bool_]) -> tuple[int, ...]:
    """Batch index (a tuple, ``()`` for a scalar mask) of the first True entry of ``mask``."""
    if mask.ndim == 0:
        return ()
    return tuple(int(i) for i in np.argwhere(mask)[0])


def cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a × b`` over the last axis (size 3), broadcasting.

    Several times faster than ``np.cross`` on small batches.
    """
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


_F = TypeVar("_F", bound=Callable[..., Any])

#: Set while a guarded call runs (guarded calls inside it are not checked again).
_guard = threading.local()


def _nonfinite_leaf(x: object, depth: int = 0) -> str | None:
    """Where a NaN or inf sits in a result (arrays, numbers, tuples, lists, dicts), or None."""
    if isinstance(x, np.ndarray):
        if x.dtype.kind in "fc" and not np.all(np.isfinite(x)):
            return f"an array of shape {x.shape}"
        return None
    if isinstance(x, (float, np.floating)):
        return None if math.isfinite(float(x)) else repr(float(x))
    if depth < 3 and isinstance(x, (tuple, list)):
        for i, v in enumerate(x):
            where = _nonfinite_leaf(v, depth + 1)
            if where is not None:
                field = getattr(x, "_fields", None)
                return f"{field[i] if field else f'item {i}'}: {where}"
    if depth < 3 and isinstance(x, dict):
        for k, v in x.items():
            where = _nonfinite_leaf(v, depth + 1)
            if where is not None:
                return f"{k!r}: {where}"
    return None


def check_finite_result(result: object, what: str) -> None:
    """Refuse a result holding NaN or inf (arrays and numbers, inside tuples, lists, dicts).

    Raises:
        ShapeError: naming ``what`` and where the non-finite value is.
    """
    where = _nonfinite_leaf(result)
    if where is not None:
        raise ShapeError(
            f"{what} gives a non-finite result ({where} holds NaN or inf): its inputs are out "
            "of the range double precision can handle (magnitudes near 1e300?)")


def guard_numerics(fn: _F) -> _F:
    """Decorate a public function: no floating-point warnings, no NaN or inf in its result.

    Inside the call, overflow, invalid operations and division by zero raise (a
    :class:`~dexkin.exceptions.ShapeError` naming the function) instead of warning and going on
    with inf or NaN; the result is then checked with :func:`check_finite_result`.  Guarded calls
    made from inside a guarded call are not checked again (the outer call covers them).
    """
    what = fn.__qualname__

    @functools.wraps(fn)
    def guarded(*args: Any, **kwargs: Any) -> Any:
        return call_guarded(what, fn, *args, **kwargs)

    return guarded  # type: ignore[return-value]


def call_guarded(what: str, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """``fn(*args, **kwargs)`` under the checks of :func:`guard_numerics` (``what`` names it)."""
    if getattr(_guard, "active", False):
        return fn(*args, **kwargs)
    _guard.active = True
    try:
        with np.errstate(over="raise", invalid="raise", divide="raise"):
            result = fn(*args, **kwargs)
    except FloatingPointError as exc:
        raise ShapeError(
            f"{what}: {exc} — an input is out of the range double precision can handle "
            "(magnitudes near 1e300?)") from None
    finally:
        _guard.active = False
    check_finite_result(result, what)
    return result


def read_text_file(path: Path, what: str, error: type[Exception]) -> str:
    """Read a UTF-8 text file (kept for compatibility): :func:`dexkin._files.read_text_file`.

    Only regular files of at most 16 MiB are read; every failure is one ``error`` naming the
    file.

    Args:
        path: the file.
        what: what it should be, for the messages ("scenario file", "URDF file").
        error: the DexkinError subclass to raise.
    """
    from dexkin._files import read_text_file as _read  # the safe reader lives there

    return _read(path, what, error)
