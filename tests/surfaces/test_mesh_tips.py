"""Issue 16: mesh fingertips in a simulation (chart switches on the finger side).

Sphere-mesh fingertips rolling an analytic ellipsoid follow the run with analytic fingertips.
"""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.fingers import FreeFinger
from dexkin.grasp import Grasp, SurfaceContact
from dexkin.surfaces import Ellipsoid, Sphere
from dexkin.surfaces.mesh import MeshSurface
from dexkin.trajectory import SimulationOptions, simulate

trimesh = pytest.importorskip("trimesh")


def test_mesh_fingertips_rolling_an_ellipsoid_switch_charts_and_follow_analytic_tips() -> None:
    """Sphere-mesh fingertips (radius 0.2) on the analytic ellipsoid, the object turned by two
    radians: the contacts cross the tips' charts (``chart_switch`` on the finger side) and the
    contact points and tip centres follow the run with analytic tips (measured ~2e-6)."""
    exact = Ellipsoid(1.0, 0.8, 0.6)
    ico = trimesh.creation.icosphere(subdivisions=4)
    tip = MeshSurface(0.2 * ico.vertices, ico.faces)
    names = ("left", "right")

    def grasp(tip_surface):
        return Grasp([FreeFinger(f) for f in names],
                     [SurfaceContact(f, "pure_rolling", surface=tip_surface) for f in names],
                     object_surface=exact)

    g = grasp(Sphere(0.2))
    eta = np.array([[0.3, 0.2, 0.1, 0.2, 0.0], [-0.2, 2.8, -0.1, 0.3, 0.0]])
    gm, eta_m = grasp(tip), eta.copy()
    for k in range(2):
        pf = g.pair(k).finger_surface.point(eta[k, 2:4])
        chart = tip.chart_at(pf)
        gm = gm.with_charts(k, finger_chart=chart)
        eta_m[k, 2:4] = chart.project(pf)
    V = np.array([0.05, -0.02, 0.03, 0.2, 0.5, 0.8])
    V *= 2.0 / np.linalg.norm(V[3:])
    opts = SimulationOptions(steps=40)
    tr = simulate(g, g.state(np.eye(4), eta=eta), "object", V, 1.0, options=opts)
    tr_m = simulate(gm, gm.state(np.eye(4), eta=eta_m), "object", V, 1.0, options=opts)
    kinds = [e.kind for e in tr_m.events]
    assert kinds.count("chart_switch") >= 2 and set(kinds) == {"chart_switch"}, tr_m.events
    assert np.any(tr_m.chart[:, :, 1] > 0)  # finger-side switches
    assert tr_m.closure_residual.max() < 1e-9
    for k in range(2):
        np.testing.assert_allclose(tr_m.contact_point[:, k], tr.contact_point[:, k], atol=1e-4)
        np.testing.assert_allclose(tr_m.tip_pose[:, k, :3, 3], tr.tip_pose[:, k, :3, 3],
                                   atol=1e-4)
