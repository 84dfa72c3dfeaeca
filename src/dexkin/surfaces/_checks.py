"""Parameter validation shared by the built-in surfaces."""

from __future__ import annotations

from dexkin._validation import as_float
from dexkin.exceptions import SurfaceDefinitionError


def positive(value: object, name: str, kind: str) -> float:
    """Return ``value`` as a float if it is one finite real number > 0.

    Raises:
        SurfaceDefinitionError: for anything else (complex, NaN, inf, arrays, strings, ≤ 0),
            naming the surface kind, the parameter and the value.
    """
    return as_float(value, f"{kind}: {name}", positive=True, error=SurfaceDefinitionError)
