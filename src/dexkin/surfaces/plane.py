"""Plane z = 0 of the body frame, chart ``c(u, v) = (u, v, 0)``: M = I, K = 0, T = 0.

The normal is +z.  ``length_scale`` (default 1) only sets relative tolerances.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._validation import as_float_array, guard_numerics
from dexkin.surfaces._checks import positive
from dexkin.surfaces.base import ChartDomain, Derivatives, Surface
from dexkin.surfaces.registry import Param, scenario_surface

__all__ = ["Plane"]

F = NDArray[np.float64]


@scenario_surface("plane", Param("length_scale", "positive", default=1.0), order=2)
class Plane(Surface):
    """The plane z = 0 with outward normal +z."""

    domain = ChartDomain()

    def __init__(self, length_scale: float = 1.0) -> None:
        self._scale = positive(length_scale, "length_scale", "Plane")

    @property
    def length_scale(self) -> float:
        """Characteristic length given at construction."""
        return self._scale

    @guard_numerics
    def derivatives(self, alpha: ArrayLike) -> Derivatives:
        """Chart and partials."""
        al = as_float_array(alpha, (2,), "alpha")
        z = np.zeros(al.shape[:-1] + (3,))
        c = z.copy()
        c[..., :2] = al
        cu, cv = z.copy(), z.copy()
        cu[..., 0] = 1.0
        cv[..., 1] = 1.0
        return Derivatives(c, cu, cv, z, z.copy(), z.copy())

    def kernel_chart(self) -> tuple[str, tuple[float, float, float]] | None:
        """``("plane", (0, 0, 0))``: the compiled kernel evaluates this chart in closed form.

        None for a subclass with its own ``derivatives``.
        """
        if type(self).derivatives is not Plane.derivatives:
            return None
        return "plane", (0.0, 0.0, 0.0)

    def _project_raw(self, P: F) -> F:
        """Closed form: (x, y)."""
        return np.array(P[..., :2])

    def __repr__(self) -> str:
        return "Plane()"
