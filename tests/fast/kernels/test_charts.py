"""Kernel support declared by the surface classes, and the kernel's closed-form charts.

:meth:`Surface.kernel_chart` names the chart the kernel evaluates; the kernel's geometry
(:func:`dexkin.fast.kernels.charts.geometry_into`) is compared with the surface's own
:meth:`Surface.geometry` (the reference path) at random points of the chart domain.
"""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.fast.kernels.constants import CHART_CODES
from dexkin.fast.pipeline import _kernel_chart
from dexkin.surfaces import Cylinder, Ellipsoid, Plane, Sphere, Spheroid, Torus
from dexkin.surfaces.base import Derivatives

SUPPORTED = [Ellipsoid(0.12, 0.1, 0.08), Sphere(0.03), Spheroid(0.05, 0.02), Plane(),
             Cylinder(0.04), Cylinder(0.04, half_length=0.1)]


class _BumpySphere(Sphere):
    """A subclass with its own chart: the kernel's ellipsoid formulas do not apply."""

    def derivatives(self, alpha) -> Derivatives:  # type: ignore[no-untyped-def]
        return super().derivatives(alpha)


def test_declared_kernel_charts() -> None:
    assert Ellipsoid(1, 2, 3).kernel_chart() == ("ellipsoid", (1.0, 2.0, 3.0))
    assert Sphere(0.5).kernel_chart() == ("ellipsoid", (0.5, 0.5, 0.5))
    assert Spheroid(0.5, 0.2).kernel_chart() == ("ellipsoid", (0.5, 0.5, 0.2))
    assert Plane(3.0).kernel_chart() == ("plane", (0.0, 0.0, 0.0))
    assert Cylinder(0.2, 1.0).kernel_chart() == ("cylinder", (0.2, 0.0, 0.0))
    for s in SUPPORTED:
        assert s.kernel_chart()[0] in CHART_CODES
    # No closed form in the kernel: the NumPy path (code −1 in the kernel's layout).
    for s in (Torus(0.05, 0.02), _BumpySphere(0.1), Sphere(0.1).transformed(np.eye(4))):
        assert s.kernel_chart() is None
        assert _kernel_chart(s)[0] == -1


@pytest.mark.parametrize("surface", SUPPORTED, ids=repr)
def test_kernel_geometry_equals_the_surface_classes(surface) -> None:
    """Point, Gauss frame, M, K, T of the kernel's chart as Surface.geometry, to 1e-13."""
    pytest.importorskip("numba")
    from dexkin.fast.kernels.charts import geometry_into

    code, par = _kernel_chart(surface)
    rng = np.random.default_rng(len(repr(surface)))
    alpha = np.stack([rng.uniform(-1.4, 1.4, 20), rng.uniform(-3.0, 3.0, 20)], axis=-1)
    if isinstance(surface, Cylinder) and surface.half_length is not None:
        alpha[:, 1] *= surface.half_length / 3.0
    ref = surface.geometry(alpha)
    scale = surface.length_scale
    for k, (u, v) in enumerate(alpha):
        d = np.zeros((6, 3))
        point, frame, M, K, T = (np.zeros(3), np.zeros((3, 3)), np.zeros((2, 2)),
                                 np.zeros((2, 2)), np.zeros(2))
        geometry_into(code, np.array(par), u, v, d, point, frame, M, K, T)
        np.testing.assert_allclose(point, ref.point[k], rtol=0, atol=1e-13 * scale)
        np.testing.assert_allclose(frame, ref.frame[k], rtol=0, atol=1e-13)
        np.testing.assert_allclose(M, ref.metric[k], rtol=0, atol=1e-13 * scale)
        np.testing.assert_allclose(K, ref.curvature[k], rtol=0, atol=1e-13 / scale)
        np.testing.assert_allclose(T, ref.torsion[k], rtol=0, atol=1e-13 / scale)
