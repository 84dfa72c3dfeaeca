"""Surfaces: charts with their normalized Gauss frames, metric M, curvature K and torsion T."""

from dexkin.surfaces.base import (
    ChartDomain,
    Derivatives,
    RotatedChart,
    Surface,
    SurfaceGeometry,
    TransformedSurface,
)
from dexkin.surfaces.cylinder import Cylinder
from dexkin.surfaces.ellipsoid import Ellipsoid
from dexkin.surfaces.parametric import ParametricSurface
from dexkin.surfaces.plane import Plane
from dexkin.surfaces.sphere import Sphere
from dexkin.surfaces.spheroid import Spheroid
from dexkin.surfaces.torus import Torus

__all__ = [
    "ChartDomain",
    "Cylinder",
    "Derivatives",
    "Ellipsoid",
    "ParametricSurface",
    "Plane",
    "RotatedChart",
    "Sphere",
    "Spheroid",
    "Surface",
    "SurfaceGeometry",
    "Torus",
    "TransformedSurface",
]
