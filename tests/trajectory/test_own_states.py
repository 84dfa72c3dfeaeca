"""System(own_states=True): the lean evaluation of the integrator's states equals the checked one.

The reference :func:`~dexkin.trajectory.simulate` evaluates the states it makes itself on the
lean path (no configuration checks) when they are clearly inside their charts; these tests
compare it with the checked evaluation (``check=True``, the reference): the same arrays bit for
bit inside the domains, and the same error (type and message) for states off a chart, near its
singular margin, or not finite.
"""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.exceptions import DexkinError
from dexkin.grasp import GraspState, batched
from dexkin.trajectory.integrator import System
from helpers import two_fingertip_ball


def _systems():
    g, st = two_fingertip_ball()
    def u(t, s):
        return np.zeros(6 + g.cdof)
    return g, st, System(g, "dextrous", u, own_states=True), System(g, "dextrous", u)


def _arrays(kin):
    return [kin.g_palm_link, kin.g_link_obj, kin.g_palm_contact, kin.J_oc, kin.J_f, kin.G,
            kin.closure_residual, *kin.J_link]


def test_states_inside_the_charts_give_the_checked_numbers() -> None:
    _, st, own, ref = _systems()
    rng = np.random.default_rng(3)
    for _ in range(5):
        eta = st.eta + 0.05 * rng.standard_normal(st.eta.shape)
        s = GraspState(st.object_pose, st.finger_configs, eta)
        a, b = own.kinematics(s), ref.kinematics(s)
        for x, y in zip(_arrays(a), _arrays(b), strict=True):
            assert np.array_equal(x, y)


def _error(fn):
    try:
        fn()
    except DexkinError as exc:
        return type(exc), str(exc)
    return None


@pytest.mark.parametrize("where", ["pole", "edge", "margin", "nan"])
def test_states_off_or_near_a_chart_edge_raise_the_checked_error(where) -> None:
    g, st, own, ref = _systems()
    dom = g.pair(0).object_surface.domain
    eta = st.eta.copy()
    if where == "pole":  # beyond the singular margin of the sphere's chart
        eta[0, 0] = dom.u_bounds[1] - 0.5 * dom.margin
    elif where == "edge":  # on the margin: inside the domain, refused as a singular point
        eta[0, 0] = dom.u_bounds[1] - dom.margin
    elif where == "margin":  # just inside: the lean test defers to the checked path, which
        eta[0, 0] = dom.u_bounds[1] - 1.5 * dom.margin  # accepts it
    else:
        eta[1, 3] = np.nan
    s = GraspState.__new__(GraspState)  # bypass the state's own validation (as the integrator's
    object.__setattr__(s, "object_pose", st.object_pose)  # states are not re-validated)
    object.__setattr__(s, "finger_configs", st.finger_configs)
    object.__setattr__(s, "eta", eta)
    want = _error(lambda: batched.evaluate(g.layout, s.finger_configs, s.object_pose, s.eta,
                                           check=True))
    got = _error(lambda: own.kinematics(s))
    assert got == want
    if where == "edge":
        assert want is not None and "singular" in want[1]
    elif where != "margin":
        assert want is not None  # the checked path refuses it, and so does the lean one
    else:
        assert np.array_equal(own.kinematics(s).J_oc, ref.kinematics(s).J_oc)


def test_checked_forces_the_full_validation() -> None:
    """``kinematics(checked=True)`` validates a state from outside (e.g. a non-rigid pose of a
    free fingertip, which the lean path would not look at)."""
    _, st, own, _ = _systems()
    bad = [np.array(c, dtype=float) for c in st.finger_configs]
    bad[0][:3, :3] *= 1.1  # not a rotation
    s = GraspState.__new__(GraspState)
    object.__setattr__(s, "object_pose", st.object_pose)
    object.__setattr__(s, "finger_configs", tuple(bad))
    object.__setattr__(s, "eta", st.eta)
    with pytest.raises(DexkinError, match=r"rotation|orthonormal|homogeneous"):
        own.kinematics(s, checked=True)
