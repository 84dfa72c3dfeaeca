"""The object's path length against its net motion (closed forms)."""

from __future__ import annotations

import numpy as np

from dexkin.lie import se3
from dexkin.planning.verify import object_path


def _poses(twists: list[list[float]]) -> np.ndarray:
    g = [np.eye(4)]
    for xi in twists:
        g.append(g[-1] @ se3.exp(np.array(xi, dtype=float)))
    return np.stack(g)


def test_a_steady_turn_has_path_equal_to_net() -> None:
    op = object_path(_poses([[0, 0, 0, 0, 0, 0.1]] * 12), 1.0)
    assert np.isclose(op.rotation, 1.2) and np.isclose(op.rotation_net, 1.2)
    assert op.translation == 0.0 and op.ratios() == (op.rotation / op.rotation_net, None)


def test_there_and_back_has_no_net_motion_and_no_ratio() -> None:
    op = object_path(_poses([[0.01, 0, 0, 0, 0.2, 0]] * 5 + [[-0.01, 0, 0, 0, -0.2, 0]] * 5),
                     0.05)
    assert np.isclose(op.rotation, 2.0) and op.rotation_net < 1e-12
    assert op.translation > 0.09 and op.translation_net < 1e-12
    assert op.ratios() == (None, None)
    s = op.summary()
    assert s["rotation_ratio"] is None and s["translation_ratio"] is None


def test_a_detour_shows_in_the_ratio() -> None:
    # a quarter turn about x, then a quarter turn about y, then back about x: net is the
    # y turn conjugated, 90°; path 270°.
    q = np.pi / 2
    op = object_path(_poses([[0, 0, 0, q, 0, 0], [0, 0, 0, 0, q, 0], [0, 0, 0, -q, 0, 0]]), 1.0)
    assert np.isclose(op.rotation, 3 * q) and np.isclose(op.rotation_net, q)
    rr, tr = op.ratios()
    assert rr is not None and np.isclose(rr, 3.0) and tr is None
