"""Sphere of radius ρ centred at the body origin.

Chart ``c(u, v) = ρ (cos u cos v, −cos u sin v, sin u)``, ``|u| < π/2`` (u latitude, v minus
the longitude), v periodic.  ``M = diag(ρ, ρ cos u)``, ``K = I/ρ``, ``T = [0, −tan u/ρ]``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._validation import as_float_array
from dexkin.surfaces.ellipsoid import Ellipsoid

__all__ = ["Sphere"]

F = NDArray[np.float64]


class Sphere(Ellipsoid):
    """Sphere of the given radius."""

    def __init__(self, radius: float) -> None:
        super().__init__(radius, radius, radius)
        self.radius = self.a

    def project(self, p: ArrayLike, *, tol: float = 1e-13, maxiter: int = 50) -> F:
        """Closed form: the angles of ``p``'s direction."""
        P = as_float_array(p, (3,), "p")
        return self.domain.wrap(self.angles(P))

    def __repr__(self) -> str:
        return f"Sphere(radius={self.radius:g})"
