"""Sphere of radius ρ centred at the body origin.

Chart ``c(u, v) = ρ (cos u cos v, −cos u sin v, sin u)``, ``|u| < π/2`` (u latitude, v minus
the longitude), v periodic.  ``M = diag(ρ, ρ cos u)``, ``K = I/ρ``, ``T = [0, −tan u/ρ]``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from dexkin.surfaces._checks import positive
from dexkin.surfaces.ellipsoid import Ellipsoid
from dexkin.surfaces.registry import Param, scenario_surface

__all__ = ["Sphere"]

F = NDArray[np.float64]


@scenario_surface("sphere", Param("radius", "positive"), order=1)
class Sphere(Ellipsoid):
    """Sphere of the given radius."""

    def __init__(self, radius: float) -> None:
        r = positive(radius, "radius", "Sphere")
        super().__init__(r, r, r)
        self.radius = self.a

    def _project_raw(self, P: F) -> F:
        """Closed form: the angles of ``p``'s direction."""
        return self.angles(P)

    def __repr__(self) -> str:
        return f"Sphere(radius={self.radius:g})"
