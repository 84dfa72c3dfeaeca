"""Issue 16: the paper's Section 3 grasp with mesh bodies has the analytic grasp's G and J_h.

The unit ball (and then the two fingertips, radius 0.2) replaced by sphere meshes (icosphere,
5120 faces), each contact on the chart anchored at its contact point: the singular values of the
grasp map G and the hand Jacobian J_h (invariant under the turn of a contact frame about its
normal, by which the mesh charts' frames differ from the analytic ones) equal the analytic
grasp's (tests/helpers.section3_grasp) within 1e-5; those of J_oc, whose contact-rate columns
depend on the chart, taken in unit-speed coordinates (``J_oc diag(I, M_1⁻¹, M_2⁻¹)``: the contact
point's velocity on the object in its contact frame), within 1e-3 relative (measured 4e-4: J_oc
holds the curvatures, whose error at this resolution is 6e-4).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import block_diag

from dexkin.fingers import FreeFinger
from dexkin.grasp import Grasp, SurfaceContact
from dexkin.surfaces import Sphere
from dexkin.surfaces.mesh import MeshSurface
from helpers import section3_grasp

trimesh = pytest.importorskip("trimesh")


@pytest.mark.parametrize("mesh_tips", [False, True], ids=["mesh-object", "mesh-object-and-tips"])
def test_section3_grasp_on_sphere_meshes_has_the_analytic_singular_values(mesh_tips) -> None:
    g, st = section3_grasp()
    ico = trimesh.creation.icosphere(subdivisions=4)
    obj = MeshSurface(ico.vertices, ico.faces)
    tip = MeshSurface(0.2 * ico.vertices, ico.faces)
    names = ("left", "right")
    contacts = [SurfaceContact(f, "pure_rolling", surface=tip if mesh_tips else Sphere(0.2))
                for f in names]
    gm = Grasp([FreeFinger(f) for f in names], contacts, object_surface=obj)
    eta = st.eta.copy()
    for k in range(2):
        po = g.pair(k).object_surface.point(st.eta[k, :2])
        chart = obj.chart_at(po)
        gm = gm.with_charts(k, object_chart=chart)
        eta[k, :2] = chart.project(po)
        if mesh_tips:
            pf = g.pair(k).finger_surface.point(st.eta[k, 2:4])
            fchart = tip.chart_at(pf)
            gm = gm.with_charts(k, finger_chart=fchart)
            eta[k, 2:4] = fchart.project(pf)
    kin, kin_m = g.kinematics(st), gm.kinematics(gm.state(np.eye(4), eta=eta))
    for name in ("G", "J_h"):
        sv = np.linalg.svd(getattr(kin, name), compute_uv=False)
        sv_m = np.linalg.svd(getattr(kin_m, name), compute_uv=False)
        np.testing.assert_allclose(sv_m, sv, atol=1e-5, err_msg=name)

    def unit_speed_J_oc(grasp, eta, J_oc):
        Minv = [np.linalg.inv(grasp.pair(k).object_surface.metric(eta[k, :2])) for k in range(2)]
        return J_oc @ block_diag(np.eye(6), *Minv)

    sv = np.linalg.svd(unit_speed_J_oc(g, st.eta, kin.J_oc), compute_uv=False)
    sv_m = np.linalg.svd(unit_speed_J_oc(gm, eta, kin_m.J_oc), compute_uv=False)
    np.testing.assert_allclose(sv_m, sv, rtol=1e-3)
    # The raw J_oc differs (the mesh charts' coordinates are not the angle chart's).
    assert not np.allclose(np.linalg.svd(kin_m.J_oc, compute_uv=False),
                           np.linalg.svd(kin.J_oc, compute_uv=False), rtol=1e-2)
