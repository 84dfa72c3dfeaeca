"""Surface.bounding_radius: every surface point within it, and the bound attained (sampled)."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.lie import se3
from dexkin.surfaces import Cylinder, Ellipsoid, ParametricSurface, Plane, Sphere, Spheroid, Torus

BOUNDED = [Sphere(0.7), Ellipsoid(0.5, 1.2, 0.8), Spheroid(0.4, 0.9), Torus(1.0, 0.3),
           Cylinder(0.2, 0.5), Ellipsoid(0.5, 1.2, 0.8).rotated(se3.exp(np.array(
               [0, 0, 0, 0.3, -0.5, 0.2]))[:3, :3]),
           Torus(1.0, 0.3).transformed(se3.exp(np.array([0.1, -0.2, 0.3, 0.4, 0.1, -0.7])))]


@pytest.mark.parametrize("surface", BOUNDED, ids=repr)
def test_points_lie_within_the_bound_and_reach_it(surface) -> None:  # type: ignore[no-untyped-def]
    r = surface.bounding_radius
    alphas = surface._sample_alphas(60)
    d = np.linalg.norm(surface.point(alphas), axis=-1)
    assert np.all(d <= r * (1 + 1e-12))
    # Attained for the untransformed surfaces; within ‖p‖ for a transformed one (the bound
    # adds the offset's length).
    slack = float(np.linalg.norm(getattr(surface, "p", np.zeros(3)))) * 2
    assert d.max() >= r - slack - 0.02 * r


@pytest.mark.parametrize("surface", [Plane(), Cylinder(0.2),
                                     ParametricSurface(lambda u, v: (u, v, u * v), name="saddle")],
                         ids=repr)
def test_unbounded_or_unknown_surfaces_have_no_bound(surface) -> None:  # type: ignore[no-untyped-def]
    assert surface.bounding_radius is None
