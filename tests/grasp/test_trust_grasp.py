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
