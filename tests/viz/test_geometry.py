"""The geometry behind the pictures (NumPy only: these tests do not need matplotlib)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexkin.exceptions import DexkinError, ShapeError
from dexkin.fingers import Joint, SerialChain
from dexkin.lie import se3
from dexkin.surfaces import Cylinder, ParametricSurface, Plane, Sphere, Torus
from dexkin.trajectory import SimulationOptions, simulate
from dexkin.viz import (
    chain_skeleton,
    chart_window,
    contact_frames,
    material_velocity,
    surface_mesh,
)
from dexkin.viz.geometry import BOUNDED_SAMPLES, PERIODIC_SAMPLES, capsule_mesh, scene_scale
from helpers import two_fingertip_ball


@pytest.fixture(scope="module")
def rolled():
    g, st = two_fingertip_ball()
    V = np.array([0.1, -0.3, 0.2, 0.5, -0.4, 0.8, 0.3, -0.2, -0.1, 0.4])
    return g, simulate(g, st, "dextrous", V, 0.5, options=SimulationOptions(steps=12))


# ---------------------------------------------------------------------------- meshes
def test_sphere_mesh_covers_the_whole_sphere_without_touching_the_poles() -> None:
    mesh = surface_mesh(Sphere(0.7))
    assert mesh.shape == (BOUNDED_SAMPLES, PERIODIC_SAMPLES, 3)
    assert np.allclose(np.linalg.norm(mesh, axis=-1), 0.7)
    assert np.allclose(mesh[:, 0], mesh[:, -1])  # v runs over one full period: a closed mesh
    z = mesh[..., 2] / 0.7
    assert z.max() < 1 and z.min() > -1 and z.max() > 1 - 1e-6  # up to (not onto) the poles


def test_periodic_coordinates_span_one_period_bounded_ones_their_bounds() -> None:
    assert chart_window(Torus(1.0, 0.3)) == ((-math.pi, math.pi), (-math.pi, math.pi))
    (u, v) = chart_window(Cylinder(0.5, half_length=2.0))
    assert u == (-math.pi, math.pi) and v == (-2.0, 2.0)


def test_unbounded_coordinates_are_windowed_around_the_points() -> None:
    pts = np.array([[3.0, -1.0, 0.0], [4.0, 0.5, 0.2]])
    (u, v) = chart_window(Plane(), pts, pad=0.5)
    assert np.allclose(u, (2.5, 4.5)) and np.allclose(v, (-1.5, 1.0))
    # an infinite cylinder: u is periodic, v (the axis, unit speed) is windowed
    (u, v) = chart_window(Cylinder(0.5), np.array([[0.5, 0.0, 7.0]]), pad=1.0)
    assert u == (-math.pi, math.pi) and np.allclose(v, (6.0, 8.0))
    # no points: centred at the chart origin, twice the length scale wide on each side
    (u, v) = chart_window(Plane(length_scale=2.0))
    assert np.allclose(u, (-4.0, 4.0)) and np.allclose(v, (-4.0, 4.0))
    # the pad is a length: chart units follow from ‖c_u‖, ‖c_v‖
    stretched = ParametricSurface(lambda u, v: (2 * u, 3 * v, 0 * u), name="stretched")
    (u, v) = chart_window(stretched, np.array([[2.0, 3.0, 0.0]]), pad=1.0)
    assert np.allclose(u, (0.5, 1.5)) and np.allclose(v, (1 - 1 / 3, 1 + 1 / 3))
    mesh = surface_mesh(Plane(), ((0.0, 1.0), (0.0, 2.0)), samples=(3, 5))
    assert mesh.shape == (3, 5, 3) and np.allclose(mesh[-1, -1], [1.0, 2.0, 0.0])


def test_malformed_mesh_requests() -> None:
    with pytest.raises(DexkinError, match="at least 2 samples along v"):
        surface_mesh(Sphere(1.0), samples=(5, 1))
    with pytest.raises(DexkinError, match="finite interval"):
        surface_mesh(Plane(), ((0.0, math.inf), (0.0, 1.0)))
    with pytest.raises(DexkinError, match="pad must be a positive length"):
        chart_window(Plane(), pad=-1.0)


def test_capsules_surround_the_polyline() -> None:
    pts = np.array([[0.0, 0, 0], [0, 0, 1.0], [0, 0, 1.0], [1.0, 0, 1.0]])
    q = capsule_mesh(pts, 0.1).reshape(-1, 3)
    # every vertex lies on one of the pieces (two tubes, three balls) and within 0.1 of the line
    for p in q:
        d = [np.hypot(p[0], p[1]) if -1e-12 <= p[2] <= 1 + 1e-12 else np.inf,
             np.hypot(p[1], p[2] - 1) if -1e-12 <= p[0] <= 1 + 1e-12 else np.inf,
             *(np.linalg.norm(p - c) for c in pts)]
        assert np.isclose(d, 0.1).any() and min(d) <= 0.1 + 1e-12


# ---------------------------------------------------------------------------- chains
def planar_arm() -> SerialChain:
    """Two revolute joints about z at x = 0 and x = 1, then a slider along x, tip at x = 2.5."""
    return SerialChain([Joint.revolute([0, 0, 1], [0, 0, 0]), Joint.revolute([0, 0, 1], [1, 0, 0]),
                        Joint.prismatic([1, 0, 0])],
                       tip=se3.from_rotation_translation(np.eye(3), [2.5, 0, 0]),
                       base=se3.from_rotation_translation(np.eye(3), [0, 0, 0.5]), name="arm")


def test_skeleton_goes_from_the_base_through_the_joints_to_the_tip() -> None:
    arm = planar_arm()
    th = np.array([math.pi / 2, -math.pi / 2, 0.25])
    pts = chain_skeleton(arm, th)
    assert pts.shape == (8, 3)
    expected = [[0, 0, .5], [0, 0, .5], [0, 0, .5], [0, 1, .5], [0, 1, .5],  # base, joints 1, 2
                [0, 1, .5], [0.25, 1, .5],  # the slider starts at joint 2 and extends by 0.25
                [1.5 + 0.25, 1, .5]]  # tip: joint 2 at (0, 1) plus 1.5 along x, plus the slide
    assert np.allclose(pts, expected)
    assert np.allclose(pts[-1], arm.forward_kinematics(th)[:3, 3])


@pytest.mark.parametrize("batch", [(), (1,), (3, 2)])
def test_skeleton_is_batched(batch) -> None:
    arm = planar_arm()
    rng = np.random.default_rng(0)
    th = rng.normal(size=batch + (3,))
    pts = chain_skeleton(arm, th)
    assert pts.shape == batch + (8, 3)
    flat = th.reshape(-1, 3)
    ref = np.stack([chain_skeleton(arm, t) for t in flat]).reshape(pts.shape)
    assert np.allclose(pts, ref)


def test_skeleton_rejects_wrong_joint_count() -> None:
    with pytest.raises(ShapeError, match=r"theta of finger 'arm' must have shape \(\.\.\., 3\)"):
        chain_skeleton(planar_arm(), np.zeros(2))


# ---------------------------------------------------------------------------- trajectories
def test_contact_frames_sit_at_the_contacts_with_z_into_the_object(rolled) -> None:
    g, tr = rolled
    for frames in (contact_frames(tr, g), contact_frames(tr)):
        assert frames.shape == (len(tr), 2, 4, 4)
        assert np.allclose(frames[..., :3, 3], tr.contact_point)
        assert np.allclose(frames[..., :3, 2], -tr.contact_normal)
        R = frames[..., :3, :3]
        assert np.allclose(R.swapaxes(-1, -2) @ R, np.eye(3))
        assert np.allclose(np.linalg.det(R), 1.0)
    # with the grasp, the frame is the fingertip's Gauss frame at α_f
    k = 1
    gauss = g.contacts[k].surface.contact_frame_pose(tr.eta[:, k, 2:4])
    assert np.allclose(contact_frames(tr, g)[:, k], tr.tip_pose[:, k] @ gauss)


def test_material_velocities_of_object_and_finger_agree_under_rolling(rolled) -> None:
    _, tr = rolled
    v_obj = material_velocity(tr, "object")
    v_fin = material_velocity(tr, "finger")
    assert v_obj.shape == (len(tr), 2, 3)
    assert np.abs(v_obj).max() > 0.1
    assert np.allclose(v_obj[1:-1], v_fin[1:-1], atol=5e-3)  # central differences, no slip
    with pytest.raises(DexkinError, match="body must be 'object' or 'finger'; got 'palm'"):
        material_velocity(tr, "palm")


def test_scene_scale() -> None:
    assert scene_scale(np.array([[0, 0, 0], [3.0, 4.0, 0]])) == pytest.approx(5.0)
    assert scene_scale(np.zeros((2, 3)), [2.0]) == 2.0
    assert scene_scale(np.zeros((0, 3))) == 1.0


# ---------------------------------------------------------------------------- argument errors
def test_bad_arguments_are_value_errors(rolled, tmp_path) -> None:
    """viz's argument errors are ArgumentErrors (ValueErrors too), messages as before."""
    from dexkin.exceptions import ArgumentError
    from dexkin.viz._backend import check_output_path

    _, tr = rolled
    with pytest.raises(ValueError, match=r"body must be 'object' or 'finger'; got 'palm'") as e:
        material_velocity(tr, "palm")  # type: ignore[arg-type]
    assert isinstance(e.value, ArgumentError)
    with pytest.raises(ValueError, match=r"pad must be a positive length"):
        chart_window(Plane(), np.zeros((1, 3)), pad=-1.0)
    with pytest.raises(ValueError, match=r"unknown picture format '.txt'"):
        check_output_path(tmp_path / "a.txt", overwrite=False, suffixes=(".png",))
    with pytest.raises(ValueError, match=r"does not exist"):
        check_output_path(tmp_path / "no" / "a.png", overwrite=False, suffixes=(".png",))
