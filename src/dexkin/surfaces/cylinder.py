"""Circular cylinder of radius r about the body's z axis.

Chart ``c(u, v) = (r cos u, r sin u, v)``, u periodic: ``M = diag(r, 1)``, ``K = diag(1/r, 0)``,
``T = 0``; the normal points away from the axis.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._validation import as_float_array, guard_numerics
from dexkin.surfaces._checks import positive
from dexkin.surfaces.base import ChartDomain, Derivatives, Surface
from dexkin.surfaces.registry import Param, scenario_surface

__all__ = ["Cylinder"]

F = NDArray[np.float64]


@scenario_surface("cylinder", Param("radius", "positive"),
                  Param("half_length", "positive", default=None), order=3)
class Cylinder(Surface):
    """Cylinder of radius ``radius``; optionally limited to ``|z| ≤ half_length``."""

    def __init__(self, radius: float, half_length: float | None = None) -> None:
        self.radius = positive(radius, "radius", "Cylinder")
        self.half_length = None if half_length is None else positive(
            half_length, "half_length", "Cylinder")
        h = math.inf if self.half_length is None else self.half_length
        self.domain = ChartDomain(u_bounds=(-math.pi, math.pi), v_bounds=(-h, h), u_periodic=True)

    @property
    def length_scale(self) -> float:
        """The radius."""
        return self.radius

    @property
    def bounding_radius(self) -> float | None:
        """``√(r² + h²)`` for a finite cylinder (None: infinite)."""
        return None if self.half_length is None else math.hypot(self.radius, self.half_length)

    @guard_numerics
    def derivatives(self, alpha: ArrayLike) -> Derivatives:
        """Chart and partials (closed form)."""
        al = as_float_array(alpha, (2,), "alpha")
        u, v = al[..., 0], al[..., 1]
        r = self.radius
        cu, su = np.cos(u), np.sin(u)
        z0 = np.zeros_like(u)
        o = np.ones_like(u)
        s = lambda x, y, z: np.stack([x, y, z], axis=-1)  # noqa: E731
        zero = s(z0, z0, z0)
        return Derivatives(
            c=s(r * cu, r * su, v),
            c_u=s(-r * su, r * cu, z0),
            c_v=s(z0, z0, o),
            c_uu=s(-r * cu, -r * su, z0),
            c_uv=zero,
            c_vv=zero.copy(),
        )

    def kernel_chart(self) -> tuple[str, tuple[float, float, float]] | None:
        """``("cylinder", (radius, 0, 0))``: the compiled kernel evaluates this chart (closed form).

        None for a subclass with its own ``derivatives``.
        """
        if type(self).derivatives is not Cylinder.derivatives:
            return None
        return "cylinder", (self.radius, 0.0, 0.0)

    def _project_raw(self, P: F) -> F:
        """Closed form: (atan2(y, x), z)."""
        return np.stack([np.arctan2(P[..., 1], P[..., 0]), P[..., 2]], axis=-1)

    def __repr__(self) -> str:
        hl = "" if self.half_length is None else f", half_length={self.half_length:g}"
        return f"Cylinder(radius={self.radius:g}{hl})"
