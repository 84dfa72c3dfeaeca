"""G and J_h in palm axes and SynGrasp's blockwise order."""

from __future__ import annotations

import numpy as np

from dexkin.grasp import to_blockwise, to_palm_axes
from dexkin.lie import se3, so3

from .test_point_contacts import fingertips_on_sphere


def test_hard_fingers_in_palm_axes_is_syngrasps_G() -> None:
    """For point contacts with friction, G in palm axes is [[I, I, …], [S(c_i − o), …]]."""
    dirs = [[1, 0.2, 0], [-0.5, 0.9, 0.1], [-0.3, -0.8, 0.5]]
    g, poses = fingertips_on_sphere(dirs, "point_with_friction")
    g_po = se3.exp(np.array([0.1, -0.2, 0.3, 0.4, 0.1, -0.7]))
    poses = [g_po @ p for p in poses]
    kin = g.kinematics(g.state(g_po, poses))
    pa = to_palm_axes(kin)
    o = g_po[:3, 3]
    expected = np.hstack([np.vstack([np.eye(3), so3.hat(c - o)]) for c in kin.contact_points])
    assert np.allclose(pa.G, expected, atol=1e-12)
    # J_h in palm axes: the finger's material-point velocity v + ω × c in palm axes (SynGrasp's J).
    for k, c in enumerate(kin.contact_points):
        Js = se3.adjoint(poses[k])  # spatial Jacobian of a free fingertip
        v_point = Js[:3] + np.cross(Js[3:].T, c).T
        assert np.allclose(pa.J_h[3 * k:3 * k + 3, 6 * k:6 * k + 6], v_point, atol=1e-12)


def test_blockwise_order_puts_forces_first() -> None:
    g, poses = fingertips_on_sphere([[1, 0, 0], [-1, 0, 0]], "soft_finger")
    kin = g.kinematics(g.state(np.eye(4), poses))
    pa = to_palm_axes(kin)
    assert pa.kinds == ("f", "f", "f", "t", "f", "f", "f", "t")
    G2, J2, perm = to_blockwise(pa.G, pa.J_h, pa.kinds)
    assert list(perm) == [0, 1, 2, 4, 5, 6, 3, 7]
    assert np.array_equal(G2[:, :6], pa.G[:, [0, 1, 2, 4, 5, 6]])
    assert np.array_equal(J2[6:], pa.J_h[[3, 7]])
    # A soft finger's torsional moment stays a scalar about the normal: its column is (0, n).
    n = kin.contact_normals[0]
    assert np.allclose(G2[:, 6], np.concatenate([np.zeros(3), -n]), atol=1e-12)
