"""Issue 13 item 3: ``simulate``'s chart switch near a pole keeps the contact on the same body.

An ellipsoid (and a spheroid) rolled on a fixed table towards the pole of its chart.  Checked
against the shapes themselves, not the chart code: the contact point, read in the object's
frame, satisfies the ellipsoid's implicit equation; the object's lowest point (its support
function) is on the table, z = 0; the traces on both bodies keep equal lengths (pure rolling);
and the closure residual stays at the correction's level at every sample, the switch included.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from dexkin.contact import ContactPair
from dexkin.exceptions import ClosureError
from dexkin.fingers import SerialChain
from dexkin.grasp import Grasp, SurfaceContact
from dexkin.lie import se3
from dexkin.surfaces import Ellipsoid, Plane, Spheroid, TransformedSurface
from dexkin.trajectory import SimulationOptions, simulate

#: The module (``dexkin.trajectory.simulate`` is also the name of the function).
simulate_module = importlib.import_module("dexkin.trajectory.simulate")

#: The closure correction runs to 1e-12 (SimulationOptions.correction_tol); the samples must
#: stay at that level, far below CLOSURE_TOL = 1e-6 (the switch used to leave 0.24 – 0.81).
RESIDUAL_LEVEL = 1e-9
QUARTER_TURN_X = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
ON_BODY_TOL = 1e-9


def ellipsoid_on_table(obj: Ellipsoid, u0: float = 1.0, v0: float = 0.3):
    g = Grasp([SerialChain([], name="table")],
              [SurfaceContact("table", "pure_rolling", surface=Plane())], object_surface=obj)
    eta0 = np.array([[u0, v0, 0.0, 0.0, 0.0]])
    st = g.state(ContactPair(obj, Plane()).g_fo(eta0[0]), [np.zeros(0)], eta=eta0)
    return g, st


def roll_to_the_pole(obj: Ellipsoid):
    g, st = ellipsoid_on_table(obj)
    return simulate(g, st, "grasp_adjustment", [1.0, 0.0], 1.0,
                    options=SimulationOptions(steps=30))


@pytest.mark.parametrize("obj", [Ellipsoid(0.5, 0.4, 0.3), Spheroid(0.5, 0.3)], ids=repr)
def test_switch_keeps_the_contact_on_the_ellipsoid_and_the_ellipsoid_on_the_table(obj) -> None:
    tr = roll_to_the_pole(obj)
    kinds = [e.kind for e in tr.events]
    assert "chart_switch" in kinds and "domain" not in kinds
    switch = np.flatnonzero(np.diff(tr.chart[:, 0, 0]) != 0) + 1
    assert switch.size >= 1, "the contact never changed chart"
    # The closure residual at every sample, the switch sample included.
    assert tr.closure_residual.max() <= RESIDUAL_LEVEL, tr.closure_residual.max()
    assert tr.closure_residual[switch].max() <= RESIDUAL_LEVEL
    axes = np.array([obj.a, obj.b, obj.c])
    for i in range(len(tr)):
        g_po = tr.object_pose[i]
        # The contact point on the object's implicit surface (not the chart's).
        p_obj = se3.transform_points(se3.inverse(g_po), tr.contact_point[i, 0])
        assert abs(np.sum((p_obj / axes) ** 2) - 1.0) <= ON_BODY_TOL, (i, p_obj)
        # The object touches the table z = 0 with its lowest point: support function along −z.
        R, p = g_po[:3, :3], g_po[:3, 3]
        lowest = p[2] - np.sqrt(np.sum((axes * R[2]) ** 2))
        assert abs(lowest) <= ON_BODY_TOL, (i, lowest)
        assert abs(tr.contact_point[i, 0, 2]) <= ON_BODY_TOL
    # Pure rolling: equal trace lengths on the object and on the table, no jump at the switch.
    on_obj = np.array([se3.transform_points(se3.inverse(tr.object_pose[i]),
                                            tr.contact_point[i, 0]) for i in range(len(tr))])
    len_obj = np.linalg.norm(np.diff(on_obj, axis=0), axis=-1)
    len_table = np.linalg.norm(np.diff(tr.contact_point[:, 0], axis=0), axis=-1)
    np.testing.assert_allclose(len_obj, len_table, rtol=1e-3)
    assert len_table.max() < 3 * np.median(len_table)


def test_a_switch_to_a_chart_of_another_body_raises_with_the_residual(monkeypatch) -> None:
    """The closure check after a switch: given a second "chart" that is another body (the old
    R_x(π/2) c(α), the ellipsoid (a, c, b)), simulate refuses instead of floating the contact."""
    def body_rotating_atlas(surface):
        if not surface.domain.singular:
            return [surface]
        return [surface, TransformedSurface(surface, QUARTER_TURN_X)]

    monkeypatch.setattr(simulate_module, "chart_atlas", body_rotating_atlas)
    with pytest.raises(ClosureError, match=r"chart switch.*contact 0.*residual"):
        roll_to_the_pole(Ellipsoid(0.5, 0.4, 0.3))
