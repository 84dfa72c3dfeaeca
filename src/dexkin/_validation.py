"""Input validation at the public boundary (shapes, finiteness)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin.exceptions import ShapeError

__all__ = ["as_float_array", "broadcast_batch", "cross", "first_index", "read_text_file"]


def _fmt_shape(shape: tuple[int, ...]) -> str:
    inner = ", ".join(str(s) for s in shape)
    return f"(..., {inner})" if shape else "(...)"


def as_float_array(
    x: ArrayLike, trailing: tuple[int, ...], name: str, *, finite: bool = True
) -> NDArray[np.float64]:
    """Return ``x`` as a float64 array whose last axes are ``trailing``.

    Raises:
        ShapeError: when the trailing axes differ, naming the shape received and expected, or
            when ``finite`` and the array holds NaN or inf.
    """
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name} must be a numeric array of shape {_fmt_shape(trailing)}; "
                         f"got {type(x).__name__} that cannot be converted ({exc})") from exc
    k = len(trailing)
    if arr.ndim < k or tuple(arr.shape[arr.ndim - k:]) != tuple(trailing):
        raise ShapeError(
            f"{name} must have shape {_fmt_shape(trailing)}; got shape {arr.shape}"
        )
    if finite and not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr.reshape(arr.shape[: arr.ndim - k] + (-1,))))
        raise ShapeError(f"{name} must be finite; got NaN or inf at batch index "
                         f"{tuple(int(i) for i in bad[0][:-1])}")
    return arr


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


def read_text_file(path: Path, what: str, error: type[Exception]) -> str:
    """Read a UTF-8 text file, turning every failure into one ``error`` naming the file.

    Args:
        path: the file.
        what: what it should be, for the messages ("scenario file", "URDF file").
        error: the DexkinError subclass to raise.
    """
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise error(f"{what} not found: {path}") from None
    except IsADirectoryError:
        raise error(f"{path}: is a directory, not a {what}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"{path}: cannot read the {what}: {exc}") from None
