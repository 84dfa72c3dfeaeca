"""Issue 13 (Trust), grasp items: batched ``frame_from_normal`` (11), ``to_blockwise`` input (8)
and the tangent axes of point contacts (5)."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.exceptions import DexkinError, ShapeError
from dexkin.grasp import frame_from_normal, to_blockwise, to_palm_axes

from .test_point_contacts import fingertips_on_sphere


def _rule_frame(p: np.ndarray, n: np.ndarray) -> np.ndarray:
    """The documented rule, written out for one point (independent of the library's code):
    z = n/‖n‖, x = unit(e × z) with e the basis axis least aligned with z, y = z × x."""
    z = n / np.sqrt(n[0] ** 2 + n[1] ** 2 + n[2] ** 2)
    e = np.zeros(3)
    e[int(np.argmin(np.abs(z)))] = 1.0
    x = np.array([e[1] * z[2] - e[2] * z[1], e[2] * z[0] - e[0] * z[2], e[0] * z[1] - e[1] * z[0]])
    x = x / np.sqrt(x @ x)
    y = np.array([z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]])
    g = np.eye(4)
    g[:3, 0], g[:3, 1], g[:3, 2], g[:3, 3] = x, y, z, p
    return g


# --------------------------------------------------------------------------- item 11
@pytest.mark.parametrize("shape", [(), (1,), (3, 2)])
def test_frame_from_normal_batched_matches_unbatched(shape) -> None:
    """Each row is normalised on its own (not by the norm of the whole batch)."""
    rng = np.random.default_rng(11)
    P = rng.normal(size=shape + (3,))
    N = rng.normal(size=shape + (3,)) * rng.uniform(0.1, 5.0, size=shape + (1,))
    g = frame_from_normal(P, N)
    assert g.shape == shape + (4, 4)
    for idx in np.ndindex(*shape):
        np.testing.assert_allclose(g[idx], _rule_frame(P[idx], N[idx]), atol=1e-14)
        np.testing.assert_allclose(g[idx], frame_from_normal(P[idx], N[idx]), atol=0)
    R = g[..., :3, :3]
    np.testing.assert_allclose(np.linalg.norm(R[..., :, 2], axis=-1), 1.0, atol=1e-14)
    np.testing.assert_allclose(np.swapaxes(R, -1, -2) @ R, np.broadcast_to(np.eye(3), R.shape),
                               atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-14)


def test_frame_from_normal_broadcasts_point_and_normal() -> None:
    N = np.array([[0.0, 0.0, 2.0], [1.0, 1.0, 0.0], [0.3, -0.2, 0.9]])
    g = frame_from_normal([1.0, 2.0, 3.0], N)
    assert g.shape == (3, 4, 4)
    for k in range(3):
        np.testing.assert_allclose(g[k], _rule_frame(np.array([1.0, 2.0, 3.0]), N[k]), atol=1e-14)


def test_frame_from_normal_refuses_zero_and_malformed_normals() -> None:
    with pytest.raises(ShapeError, match=r"normal must be non-zero.*batch index \(1,\)"):
        frame_from_normal(np.zeros((2, 3)), [[0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])
    with pytest.raises(ShapeError, match=r"normal must have shape \(\.\.\., 3\)"):
        frame_from_normal([0.0, 0.0, 0.0], [0.0, 1.0])
    with pytest.raises(ShapeError, match="normal must be finite"):
        frame_from_normal([0.0, 0.0, 0.0], [0.0, np.nan, 1.0])
    with pytest.raises(ShapeError, match="batch axes do not broadcast"):
        frame_from_normal(np.zeros((2, 3)), np.ones((3, 3)))


# --------------------------------------------------------------------------- item 8
def _soft_pair():
    g, poses = fingertips_on_sphere([[1, 0, 0], [-1, 0, 0]], "soft_finger")
    return to_palm_axes(g.kinematics(g.state(np.eye(4), poses)))


def test_to_blockwise_refuses_model_names() -> None:
    """Model names instead of the kind letters used to give a 6×0 grasp matrix."""
    pa = _soft_pair()
    with pytest.raises(ShapeError, match=r"kinds.*'f' or 't'.*'soft_finger'"):
        to_blockwise(pa.G, pa.J_h, ("soft_finger", "soft_finger"))
    with pytest.raises(ShapeError, match=r"kinds has 7 entries.*8 wrench columns"):
        to_blockwise(pa.G, pa.J_h, pa.kinds[:-1])
    with pytest.raises(ShapeError,
                       match=r"J_h must have shape .* with k = 8.*got shape \(7, 12\)"):
        to_blockwise(pa.G, pa.J_h[:-1], pa.kinds)
    with pytest.raises(DexkinError, match="kinds"):
        to_blockwise(pa.G, pa.J_h, "ffftffft")


def test_to_blockwise_takes_the_palm_axes_object() -> None:
    pa = _soft_pair()
    G1, J1, p1 = to_blockwise(pa.G, pa.J_h, pa.kinds)
    G2, J2, p2 = to_blockwise(pa)
    assert np.array_equal(p1, p2) and np.array_equal(G1, G2) and np.array_equal(J1, J2)
    # Every column kept, forces first (the kinds, not a hard-coded permutation).
    assert sorted(p2.tolist()) == list(range(pa.G.shape[-1]))
    kinds2 = [pa.kinds[i] for i in p2]
    assert kinds2 == sorted(kinds2)  # all 'f' before all 't'


# --------------------------------------------------------------------------- item 5
TIP_SCENARIO = """
object:
  pose: {position: [0.05, 0.01, 0.08], rotation: {rpy: [0.1, 0.2, -0.3]}}
fingers:
  - name: index
    type: chain
    base: {position: [0.03, 0, 0], rotation: {rpy: [0.0, 0.3, 0.5]}}
    joints:
      - {type: revolute, axis: [0, 0, 1], point: [0, 0, 0], limits: [-1.6, 1.6]}
      - {type: revolute, axis: [0, 1, 0], point: [0.02, 0, 0]}
      - {type: prismatic, axis: [1, 0, 0]}
    tip: {position: [0.06, 0, 0.01], rotation: {rpy: [0.4, -0.7, 1.1]}}
    theta: [0.3, -0.4, 0.01]
contacts:
  - {finger: index, model: point_with_friction, point: [0.06, 0.0, 0.01],
     normal: [0.2, 0.3, 0.9]}
  - {finger: index, link: 2, model: soft_finger, point: [0.03, 0.0, 0.0],
     normal: [0.9, -0.2, 0.3]}
"""


def test_point_contact_axes_are_chosen_in_the_frame_the_point_is_given_in() -> None:
    """Scenario point contacts are given in the finger's base frame at θ = 0; their tangent
    axes are the documented rule applied to those numbers, then carried by the link.  Checked
    in the palm frame at the grasp state, and through the columns of G."""
    from dexkin.app import build_scenario
    from dexkin.io import scenario_from_yaml
    from dexkin.lie import so3

    b = build_scenario(scenario_from_yaml(TIP_SCENARIO))
    kin = b.kinematics()
    fin = b.grasp.fingers[0]
    theta = b.state.finger_configs[0]
    given = [((0.06, 0.0, 0.01), (0.2, 0.3, 0.9), None), ((0.03, 0.0, 0.0), (0.9, -0.2, 0.3), 2)]
    col = 0
    for k, (p, n, link) in enumerate(given):
        F_base = _rule_frame(np.array(p), np.array(n))  # the rule, in the base frame at θ = 0
        g_link0 = fin.link_frame_at_zero(link)  # the link's frame at θ = 0, in the base frame
        g_palm_link = fin.forward_kinematics(theta, link)
        expected = g_palm_link @ np.linalg.inv(g_link0) @ F_base
        np.testing.assert_allclose(kin.g_palm_contact[k], expected, atol=1e-12)
        if link is None:
            # The other reading (the rule applied in the tip frame) differs here, so the
            # check can tell the two apart.
            q = np.linalg.inv(g_link0)
            F_tip = _rule_frame(q[:3, :3] @ p + q[:3, 3], q[:3, :3] @ n)
            other = g_palm_link @ F_tip
            assert np.max(np.abs(other[:3, :2] - expected[:3, :2])) > 1e-2
        # G's force columns: (R_oc, p̂_oc R_oc) with C in the object frame.
        g_oc = np.linalg.inv(b.state.object_pose) @ expected
        R_oc, p_oc = g_oc[:3, :3], g_oc[:3, 3]
        np.testing.assert_allclose(kin.G[:3, col:col + 3], R_oc, atol=1e-12)
        np.testing.assert_allclose(kin.G[3:, col:col + 3], so3.hat(p_oc) @ R_oc, atol=1e-12)
        col += len(b.grasp.contacts[k].model.constraint_matrix())


def test_point_contact_takes_an_explicit_tangent() -> None:
    from dexkin.grasp import PointContact, SurfaceContact

    c = PointContact("f", "point_with_friction", point=[0, 0, 0], normal=[0, 0, 2],
                     tangent=[0, 3, 0])
    R = c.frame_in_link()[:3, :3]
    np.testing.assert_allclose(R, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    with pytest.raises(DexkinError, match=r"tangent must be perpendicular to the normal"):
        PointContact("f", "point_with_friction", point=[0, 0, 0], normal=[0, 0, 1],
                     tangent=[1, 0, 0.1])
    # A tangent is for point contacts (a surface contact's axes are its Gauss frame): the
    # surface-contact type has no such field.
    with pytest.raises(TypeError, match=r"unexpected keyword argument 'tangent'"):
        from dexkin.surfaces import Sphere

        SurfaceContact("f", "rolling", surface=Sphere(0.1), tangent=[1, 0, 0])  # type: ignore[call-arg]
