"""Spheroid (ellipsoid of revolution about z) with equatorial radius a and polar semi-axis c.

Chart ``(a cos u cos v, −a cos u sin v, c sin u)``: orthogonal, with
``M = diag(w, a cos u)``, ``w = √(a² sin²u + c² cos²u)``, ``K = diag(ac/w³, c/(a w))``,
``T = [0, −tan u / w]`` (lines of curvature).
"""

from __future__ import annotations

from dexkin.surfaces._checks import positive
from dexkin.surfaces.ellipsoid import Ellipsoid
from dexkin.surfaces.registry import Param, scenario_surface

__all__ = ["Spheroid"]


@scenario_surface("spheroid", Param("a", "positive"), Param("c", "positive"), order=5)
class Spheroid(Ellipsoid):
    """Spheroid with semi-axes (a, a, c)."""

    def __init__(self, a: float, c: float) -> None:
        super().__init__(positive(a, "a", "Spheroid"), positive(a, "a", "Spheroid"),
                         positive(c, "c", "Spheroid"))

    def __repr__(self) -> str:
        return f"Spheroid(a={self.a:g}, c={self.c:g})"
