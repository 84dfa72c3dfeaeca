"""Surfaces: charts with their normalized Gauss frames, metric M, curvature K and torsion T.

Each surface type is one module, whose class also declares its scenario ``type`` and parameters
(:mod:`dexkin.surfaces.registry`); importing the package registers the built-in types.
"""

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
from dexkin.surfaces.mesh import MeshSurface
from dexkin.surfaces.parametric import ParametricSurface
from dexkin.surfaces.plane import Plane
from dexkin.surfaces.registry import Param, register_surface, scenario_surface, unregister_surface
from dexkin.surfaces.sphere import Sphere
from dexkin.surfaces.spheroid import Spheroid
from dexkin.surfaces.torus import Torus

__all__ = [
    "ChartDomain",
    "Cylinder",
    "Derivatives",
    "Ellipsoid",
    "MeshSurface",
    "Param",
    "ParametricSurface",
    "Plane",
    "RotatedChart",
    "Sphere",
    "Spheroid",
    "Surface",
    "SurfaceGeometry",
    "Torus",
    "TransformedSurface",
    "register_surface",
    "scenario_surface",
    "unregister_surface",
]
