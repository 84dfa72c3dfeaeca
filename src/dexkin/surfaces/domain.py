"""Where a chart is defined: :class:`ChartDomain` (bounds, periodic coordinates, singular curves).

Importable from :mod:`dexkin.surfaces.base` as well.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dexkin._numerics import CHART_SINGULAR_MARGIN
from dexkin._validation import as_float, as_float_array

__all__ = ["ChartDomain"]

F = NDArray[np.float64]


@dataclass(frozen=True)
class ChartDomain:
    """Where a chart is defined.

    A periodic coordinate accepts any value (``bounds`` is then one period, used to wrap).  A
    non-periodic coordinate must lie in its bounds; an infinite bound is no bound.  Finite bounds
    flagged ``singular`` are singular curves of the chart (e.g. a sphere's poles): points closer
    than ``margin`` to them are refused.

    Attributes:
        u_bounds: (low, high) for u.
        v_bounds: (low, high) for v.
        u_periodic: u is an angle of period ``u_bounds[1] − u_bounds[0]``.
        v_periodic: likewise for v.
        singular: True when the finite non-periodic bounds are singular curves of the chart.
        margin: distance from a singular bound below which points are refused.
    """

    u_bounds: tuple[float, float] = (-math.inf, math.inf)
    v_bounds: tuple[float, float] = (-math.inf, math.inf)
    u_periodic: bool = False
    v_periodic: bool = False
    singular: bool = False
    margin: float = CHART_SINGULAR_MARGIN

    def __post_init__(self) -> None:
        from dexkin.exceptions import ShapeError, SurfaceDefinitionError

        for flag in ("u_periodic", "v_periodic", "singular"):
            if not isinstance(getattr(self, flag), (bool, np.bool_)):
                raise SurfaceDefinitionError(
                    f"ChartDomain: {flag} must be True or False; got {getattr(self, flag)!r}")
        for coord, per in (("u", self.u_periodic), ("v", self.v_periodic)):
            try:
                lo, hi = as_float_array(getattr(self, f"{coord}_bounds"), (2,),
                                        f"ChartDomain: {coord}_bounds", finite=False,
                                        batch=False).tolist()
            except ShapeError as exc:
                raise SurfaceDefinitionError(str(exc)) from None
            if not lo < hi or (per and not (math.isfinite(lo) and math.isfinite(hi))):
                raise SurfaceDefinitionError(
                    f"ChartDomain: {coord}_bounds must have low < high (finite for a periodic "
                    f"coordinate); got ({lo!r}, {hi!r})")
            object.__setattr__(self, f"{coord}_bounds", (lo, hi))
        object.__setattr__(self, "margin", as_float(self.margin, "ChartDomain: margin",
                                                    nonnegative=True,
                                                    error=SurfaceDefinitionError))

    def describe(self) -> str:
        """Human-readable description, used in error messages."""
        parts = []
        for name, b, per in (("u", self.u_bounds, self.u_periodic),
                             ("v", self.v_bounds, self.v_periodic)):
            if per:
                parts.append(f"{name} periodic (period {b[1] - b[0]:.6g})")
            elif math.isinf(b[0]) and math.isinf(b[1]):
                parts.append(f"{name} any real")
            else:
                m = self.margin if self.singular else 0.0
                parts.append(f"{b[0] + m:.9g} ≤ {name} ≤ {b[1] - m:.9g}")
        return ", ".join(parts)

    def wrap(self, alpha: F) -> F:
        """Wrap periodic coordinates of ``alpha (..., 2)`` into their canonical period."""
        out = np.array(as_float_array(alpha, (2,), "alpha"), copy=True)
        for k, b, per in ((0, self.u_bounds, self.u_periodic), (1, self.v_bounds, self.v_periodic)):
            if per:
                period = b[1] - b[0]
                out[..., k] = (out[..., k] - b[0]) % period + b[0]
        return out

    def clamp(self, alpha: F) -> F:
        """Clamp non-periodic coordinates into the domain (inside the margin of singular bounds)."""
        out = np.array(as_float_array(alpha, (2,), "alpha"), copy=True)
        m = 10 * self.margin if self.singular else 0.0
        for k, b, per in ((0, self.u_bounds, self.u_periodic), (1, self.v_bounds, self.v_periodic)):
            if not per:
                out[..., k] = np.clip(out[..., k], b[0] + m, b[1] - m)
        return out

    def violation(self, alpha: F) -> NDArray[np.bool_]:
        """Boolean mask ``(...)`` of points outside the domain (or inside the margin)."""
        alpha = as_float_array(alpha, (2,), "alpha")
        bad = np.zeros(alpha.shape[:-1], dtype=bool)
        m = self.margin if self.singular else 0.0
        for k, b, per in ((0, self.u_bounds, self.u_periodic), (1, self.v_bounds, self.v_periodic)):
            if per:
                continue
            bad |= (alpha[..., k] < b[0] + m) | (alpha[..., k] > b[1] - m)
        return bad
