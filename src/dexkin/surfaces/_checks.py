"""Parameter validation shared by the built-in surfaces."""

from __future__ import annotations

import math

from dexkin.exceptions import SurfaceDefinitionError


def positive(value: float, name: str, kind: str) -> float:
    """Return ``value`` as a float if it is finite and > 0, else raise SurfaceDefinitionError."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise SurfaceDefinitionError(f"{kind}: {name} must be a positive number; got {value!r}") \
            from None
    if not (math.isfinite(v) and v > 0):
        raise SurfaceDefinitionError(f"{kind}: {name} must be a positive number; got {value!r}")
    return v
