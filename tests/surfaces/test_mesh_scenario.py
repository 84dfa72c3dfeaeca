"""Issue 16: a scenario names a mesh file (``surface: {type: mesh, file: PATH}``).

The type is registered by dexkin.surfaces.mesh, with the registry's ``file`` parameter kind
(resolved against the scenario's folder).  The
two-fingertip grasp of the paper's Section 3 on a sphere mesh, its contacts placed by
``object_point``, is analysed like the same scenario on the analytic sphere: the same ranks and
classes, the singular values of G, J_h and J_f and the contact points within 1e-5, and the
analysis is fast (under 1 s) once the mesh is loaded.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from dexkin.app import analyze, build_scenario
from dexkin.io import load_scenario
from dexkin.surfaces.mesh import MeshSurface

trimesh = pytest.importorskip("trimesh")

SCENARIO = """\
object:
  surface: {surface}
fingers:
  - {{name: left, type: free, surface: {{type: sphere, radius: 0.2}}}}
  - {{name: right, type: free, surface: {{type: sphere, radius: 0.2}}}}
contacts:
  - {{finger: left, model: pure_rolling, object_point: [1.0, 0.0, 0.0],
     eta: {{alpha_f: [0, 0], psi: 0}}}}
  - {{finger: right, model: pure_rolling, object_point: [-0.5, -0.8660254037844386, 0.0],
     eta: {{alpha_f: [0, 0], psi: 0}}}}
"""


def test_a_mesh_scenario_analyses_like_the_analytic_sphere(tmp_path) -> None:
    ico = trimesh.creation.icosphere(subdivisions=4)
    (tmp_path / "meshes").mkdir()
    trimesh.Trimesh(2.0 * ico.vertices, ico.faces).export(tmp_path / "meshes" / "ball.obj")
    (tmp_path / "mesh.yaml").write_text(
        SCENARIO.format(surface="{type: mesh, file: meshes/ball.obj, scale: 0.5}"))
    (tmp_path / "sphere.yaml").write_text(SCENARIO.format(surface="{type: sphere, radius: 1.0}"))
    built = build_scenario(load_scenario(tmp_path / "mesh.yaml"))
    t0 = time.perf_counter()
    result = analyze(built)
    seconds = time.perf_counter() - t0
    ref_built = build_scenario(load_scenario(tmp_path / "sphere.yaml"))
    ref = analyze(ref_built)
    assert isinstance(built.grasp.object_surface, MeshSurface)
    assert seconds < 1.0
    mine, theirs = result.as_dict(), ref.as_dict()
    for key in ("dimensions", "ranks", "manipulable", "kinematically_determined",
                "classification"):
        assert mine[key] == theirs[key], key
    for key in ("G", "J_h", "J_f"):
        np.testing.assert_allclose(mine["singular_values"][key], theirs["singular_values"][key],
                                   atol=1e-5, err_msg=key)
    np.testing.assert_allclose([c["point"] for c in mine["contacts"]],
                               [c["point"] for c in theirs["contacts"]], atol=1e-5)
