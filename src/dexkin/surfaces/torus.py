"""Ring torus about the body's z axis: tube radius r, centre-line radius R > r.

Chart ``c(u, v) = ((R + r cos u) cos v, −(R + r cos u) sin v, r sin u)``, both periodic:
``M = diag(r, R + r cos u)``, ``K = diag(1/r, cos u/(R + r cos u))``,
``T = [0, −sin u/(R + r cos u)]``.  K is indefinite on the inner half (cos u < 0).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._validation import as_float_array, guard_numerics
from dexkin.exceptions import SurfaceDefinitionError
from dexkin.surfaces._checks import positive
from dexkin.surfaces.base import ChartDomain, Derivatives, Surface
from dexkin.surfaces.registry import Param, scenario_surface

__all__ = ["Torus"]

F = NDArray[np.float64]


def _ring(major: float, minor: float) -> tuple[str, str] | None:
    """A scenario torus needs major > minor (the message names the scenario's keys)."""
    if major > minor:
        return None
    return "minor", f"a ring torus needs major > minor; got major = {major:g}, minor = {minor:g}"


@scenario_surface("torus", Param("major", "positive"), Param("minor", "positive"),
                  build=lambda major, minor: Torus(major, minor), check=_ring, order=6)
class Torus(Surface):
    """Ring torus with ``R > r``."""

    domain = ChartDomain(u_bounds=(-math.pi, math.pi), v_bounds=(-math.pi, math.pi),
                         u_periodic=True, v_periodic=True)

    def __init__(self, R: float, r: float) -> None:
        self.R = positive(R, "R", "Torus")
        self.r = positive(r, "r", "Torus")
        if not self.R > self.r:
            raise SurfaceDefinitionError(
                f"Torus: need R > r (a ring torus); got R = {self.R:g}, r = {self.r:g}")

    @property
    def length_scale(self) -> float:
        """R + r."""
        return self.R + self.r

    @property
    def bounding_radius(self) -> float | None:
        """R + r (the outer equator)."""
        return self.R + self.r

    @guard_numerics
    def derivatives(self, alpha: ArrayLike) -> Derivatives:
        """Chart and partials (closed form)."""
        al = as_float_array(alpha, (2,), "alpha")
        u, v = al[..., 0], al[..., 1]
        R, r = self.R, self.r
        cu, su, cv, sv = np.cos(u), np.sin(u), np.cos(v), np.sin(v)
        w = R + r * cu
        z0 = np.zeros_like(u)
        s = lambda x, y, z: np.stack([x, y, z], axis=-1)  # noqa: E731
        return Derivatives(
            c=s(w * cv, -w * sv, r * su),
            c_u=s(-r * su * cv, r * su * sv, r * cu),
            c_v=s(-w * sv, -w * cv, z0),
            c_uu=s(-r * cu * cv, r * cu * sv, -r * su),
            c_uv=s(r * su * sv, r * su * cv, z0),
            c_vv=s(-w * cv, w * sv, z0),
        )

    def _project_raw(self, P: F) -> F:
        """Closed form (nearest point on the tube's centre circle, then the tube angle)."""
        rho = np.hypot(P[..., 0], P[..., 1])
        return np.stack([np.arctan2(P[..., 2], rho - self.R),
                         np.arctan2(-P[..., 1], P[..., 0])], axis=-1)

    def __repr__(self) -> str:
        return f"Torus(R={self.R:g}, r={self.r:g})"
