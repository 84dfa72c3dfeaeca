"""simulate's argument errors are ValueErrors (ArgumentError / ShapeError), messages unchanged."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.exceptions import ArgumentError, ShapeError
from dexkin.trajectory import SimulationOptions, simulate
from trajectory.test_simulate import ball_on_table


def test_options_and_inputs_raise_value_errors() -> None:
    with pytest.raises(ValueError, match=r"^adaptive must be True or False; got 1$"):
        SimulationOptions(adaptive=1)  # type: ignore[arg-type]
    with pytest.raises(ArgumentError, match="stop_on must be a tuple of event kinds"):
        SimulationOptions(stop_on="domain")  # type: ignore[arg-type]
    g, st = ball_on_table(1.0, 0.3)
    with pytest.raises(ValueError, match="unknown simulation mode 'sideways'; modes: forward"):
        simulate(g, st, "sideways", np.zeros(6), 1.0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"simulate needs an input \(joint velocities"):
        simulate(g, st, "object", None, 1.0)  # type: ignore[arg-type]
    with pytest.raises(ArgumentError, match=r"piecewise inputs must be \(t0, value\) pairs"):
        simulate(g, st, "object", [(0.0, np.zeros(6)), (1.0,)], 1.0)  # type: ignore[list-item]


def test_a_batched_state_is_a_shape_error() -> None:
    g, st = ball_on_table(1.0, 0.3)
    batched = g.state(np.stack([st.object_pose] * 2), [np.zeros((2, 0))],
                      eta=np.stack([st.eta] * 2))
    with pytest.raises(ShapeError, match=r"simulate integrates one state; got batch shape \(2,\)"):
        simulate(g, batched, "object", np.zeros(6), 1.0)
    with pytest.raises(ValueError):
        simulate(g, batched, "object", np.zeros(6), 1.0)
