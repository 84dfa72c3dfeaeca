"""Issue 16: a sphere-mesh ball rolled on a table (MeshSurface charts in the simulation).

Checked against closed forms and the bodies themselves, not the chart code: the holonomy of a
latitude loop is −2π sin u0 (mod 2π: Gauss–Bonnet) and the centre moves by
2ρ|cot u0 sin(π sin u0)| (tests/trajectory/test_simulate.py's closed form for the analytic ball);
on a long roll across many charts (``chart_switch`` events among MeshSurface.atlas) the contact
stays on the fitted surface and on the unit sphere, the ball on the table, the closure residual
at the correction's level, and the traces on ball and table have equal lengths (pure rolling).
Two spherical fingertips rolling an ellipsoid mesh, the object turned by one radian (object
mode: the same body twist for both), follow the analytic ellipsoid's trajectory.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexkin.contact import ContactPair
from dexkin.exceptions import ChartDomainError
from dexkin.fingers import FreeFinger, SerialChain
from dexkin.grasp import Grasp, SurfaceContact
from dexkin.lie import se3
from dexkin.planning.verify import state_at
from dexkin.surfaces import Ellipsoid, Plane, Sphere
from dexkin.surfaces.mesh import MeshSurface
from dexkin.trajectory import SimulationOptions, simulate

trimesh = pytest.importorskip("trimesh")

#: Position error of the fit on this mesh (subdivision 4: ~4e-7), with room.
ON_SPHERE_TOL = 5e-6


@pytest.fixture(scope="module")
def ball() -> MeshSurface:
    m = trimesh.creation.icosphere(subdivisions=4)
    return MeshSurface(m.vertices, m.faces, anchor=[0.0, 0.0, 1.0])


def on_table(obj: MeshSurface, alpha0: np.ndarray):
    g = Grasp([SerialChain([], name="table")],
              [SurfaceContact("table", "pure_rolling", surface=Plane())], object_surface=obj)
    eta0 = np.array([[*alpha0, 0.0, 0.0, 0.0]])
    st = g.state(ContactPair(obj, Plane()).g_fo(eta0[0]), [np.zeros(0)], eta=eta0)
    return g, st


def test_latitude_loop_gives_the_holonomy_and_the_displacement_of_the_closed_form(ball) -> None:
    u0, phi0 = math.radians(70.0), 0.4
    t1, t2 = ball.chart_frame[:, 0], ball.chart_frame[:, 1]
    a = ball.half_width

    def chart_alpha(phi: float) -> np.ndarray:
        p = np.array([math.cos(u0) * math.cos(phi), math.cos(u0) * math.sin(phi), math.sin(u0)])
        return np.array([(p - ball.anchor) @ t1, (p - ball.anchor) @ t2]) / a

    def rate(t: float, state: object) -> np.ndarray:
        # Longitude decreasing at 2π per unit time (the analytic chart's v̇ = 2π).
        phi = phi0 - 2 * math.pi * t
        dp = -2 * math.pi * math.cos(u0) * np.array([-math.sin(phi), math.cos(phi), 0.0])
        return np.array([dp @ t1, dp @ t2]) / a

    g, st = on_table(ball, chart_alpha(phi0))
    tr = simulate(g, st, "grasp_adjustment", rate, 1.0, options=SimulationOptions(steps=60))
    assert not tr.events, tr.events
    np.testing.assert_allclose(tr.eta[-1, 0, :2], tr.eta[0, 0, :2], atol=1e-9)  # loop closed
    dpsi = tr.eta[-1, 0, 4] - tr.eta[0, 0, 4]
    expected = -2 * math.pi * math.sin(u0)
    assert abs(math.remainder(dpsi - expected, 2 * math.pi)) < 1e-3, (dpsi, expected)
    d = np.linalg.norm(tr.object_pose[-1][:3, 3] - tr.object_pose[0][:3, 3])
    assert d == pytest.approx(2 * abs(math.sin(math.pi * math.sin(u0)) / math.tan(u0)),
                              rel=1e-4)
    assert np.abs(tr.object_pose[:, 2, 3] - 1.0).max() < ON_SPHERE_TOL
    assert tr.closure_residual.max() < 1e-9


def test_a_long_roll_switches_among_the_atlas_and_stays_on_both_bodies(ball) -> None:
    g, st = on_table(ball, np.zeros(2))
    tr = simulate(g, st, "grasp_adjustment", [1.0, 0.3], 2.5,
                  options=SimulationOptions(steps=50))
    kinds = [e.kind for e in tr.events]
    assert kinds.count("chart_switch") >= 2 and "domain" not in kinds, tr.events
    assert len(set(tr.chart[:, 0, 0].tolist())) >= 3
    assert tr.closure_residual.max() <= 1e-9
    on_obj = np.array([se3.transform_points(se3.inverse(tr.object_pose[i]),
                                            tr.contact_point[i, 0]) for i in range(len(tr))])
    f = ball.implicit(on_obj)[0]
    assert np.abs(f).max() < 1e-9  # on the fitted surface
    assert np.abs(np.linalg.norm(on_obj, axis=1) - 1.0).max() < ON_SPHERE_TOL  # on the sphere
    assert np.abs(tr.contact_point[:, 0, 2]).max() < 1e-12  # on the table
    assert np.abs(tr.object_pose[:, 2, 3] - 1.0).max() < ON_SPHERE_TOL
    len_obj = np.linalg.norm(np.diff(on_obj, axis=0), axis=-1)
    len_table = np.linalg.norm(np.diff(tr.contact_point[:, 0], axis=0), axis=-1)
    np.testing.assert_allclose(len_obj, len_table, rtol=1e-3)
    assert len_table.max() < 3 * np.median(len_table)  # no jump at a switch
    # each sample rebuilt on its recorded atlas chart (planning.verify.state_at) is the closed
    # state it recorded: the same contact point
    for i in (0, len(tr) // 2, len(tr) - 1):
        gi, si = state_at(g, tr, i)
        np.testing.assert_allclose(gi.kinematics(si).contact_points[0], tr.contact_point[i, 0],
                                   atol=1e-12)


def test_two_fingertips_rolling_an_ellipsoid_mesh_follow_the_analytic_ellipsoid() -> None:
    """Within 1e-3 of the ellipsoid's size over one radian (measured: ~5e-6 at 5120 faces)."""
    axes = np.array([1.0, 0.8, 0.6])
    exact = Ellipsoid(*axes)
    ico = trimesh.creation.icosphere(subdivisions=4)
    mesh = MeshSurface(ico.vertices * axes, ico.faces)
    names = ("left", "right")

    def grasp(obj):
        return Grasp([FreeFinger(f) for f in names],
                     [SurfaceContact(f, "pure_rolling", surface=Sphere(0.2)) for f in names],
                     object_surface=obj)

    g = grasp(exact)
    eta = np.array([[0.3, 0.2, 0.0, 0.0, 0.0], [-0.2, 2.8, 0.0, 0.0, 0.0]])
    gm, eta_m = grasp(mesh), eta.copy()
    for k in range(2):
        p = exact.point(eta[k, :2])
        chart = mesh.chart_at(p)
        gm = gm.with_charts(k, object_chart=chart)
        eta_m[k, :2] = chart.project(p)
    V = np.array([0.05, -0.02, 0.03, 0.2, 0.5, 0.8])
    V /= np.linalg.norm(V[3:])  # one radian per unit time
    opts = SimulationOptions(steps=30)
    tr = simulate(g, g.state(np.eye(4), eta=eta), "object", V, 1.0, options=opts)
    tr_m = simulate(gm, gm.state(np.eye(4), eta=eta_m), "object", V, 1.0, options=opts)
    assert not tr.events and not tr_m.events
    size = axes.max()
    for k in range(2):
        np.testing.assert_allclose(tr_m.contact_point[:, k], tr.contact_point[:, k],
                                   atol=1e-3 * size)
        # Tip centres (the tips' orientations differ by the charts' turn about the normal).
        np.testing.assert_allclose(tr_m.tip_pose[:, k, :3, 3], tr.tip_pose[:, k, :3, 3],
                                   atol=1e-3 * size)
    # The object's pose is the input's, up to the closure correction's small moves.
    np.testing.assert_allclose(tr_m.object_pose, tr.object_pose, atol=1e-6)


def test_the_simulations_atlas_of_a_placed_mesh_is_the_placed_atlas(ball) -> None:
    """A mesh fingertip carried by a pose (TransformedSurface): the simulation's charts are the
    mesh's atlas carried by the same pose, the surface itself first; each parametrizes the same
    placed points (a point of one chart projects onto another with the same position)."""
    import importlib

    simulate_module = importlib.import_module("dexkin.trajectory.simulate")
    pose = se3.from_rotation_translation(np.eye(3)[[1, 2, 0]], [0.1, -0.2, 0.3])
    placed = ball.transformed(pose)
    charts = simulate_module.chart_atlas(placed)
    assert charts[0] is placed and len(charts) == len(ball.atlas())
    p = placed.point([0.3, -0.2])
    hits = 0
    for chart in charts[1:]:
        try:
            alpha = chart.project(p)
        except ChartDomainError:  # the point is outside this chart
            continue
        np.testing.assert_allclose(chart.point(alpha), p, atol=1e-10)
        hits += 1
    assert hits >= 1

