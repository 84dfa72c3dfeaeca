"""simulate_batch's bad input: ArgumentError (a ValueError) naming the value received."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.exceptions import ArgumentError, ChartDomainError
from dexkin.trajectory import SimulationOptions
from dexkin.trajectory.batched import BatchTrajectory, simulate_batch
from trajectory.test_simulate import ball_on_table
from trajectory.test_simulate_batch import stack


@pytest.fixture
def ball():
    g, st = ball_on_table(1.0, 0.3)
    return g, st, stack([st, st])


def test_inputs_of_the_wrong_shape_name_the_value(ball) -> None:
    g, _, sts = ball
    with pytest.raises(ArgumentError, match=r"inputs must be finite numbers of shape \(2,\) or "
                                            r"\(2, 2\); got \[1\.0, 2\.0, 3\.0\]"):
        simulate_batch(g, sts, "grasp_adjustment", np.array([1.0, 2.0, 3.0]), 1.0)
    with pytest.raises(ArgumentError, match=r"got \[\[1, 2\], \[3, 4\], \[5, 6\]\]"):
        simulate_batch(g, sts, "grasp_adjustment", [[1, 2], [3, 4], [5, 6]], 1.0)
    with pytest.raises(ArgumentError, match=r"got \[nan, 0\.0\]"):
        simulate_batch(g, sts, "grasp_adjustment", [np.nan, 0.0], 1.0)
    with pytest.raises(ArgumentError, match="piecewise inputs must be"):
        simulate_batch(g, sts, "grasp_adjustment", [(0.0, [1.0, 0.0]), (1.0,)], 1.0)
    with pytest.raises(ArgumentError, match="simulate_batch needs an input"):
        simulate_batch(g, sts, "grasp_adjustment", None, 1.0)  # type: ignore[arg-type]
    with pytest.raises(ArgumentError, match=r"the input function's value must be .* got 7"):
        simulate_batch(g, sts, "grasp_adjustment", lambda t, s: 7, 1.0)


def test_modes_options_states_and_indices(ball) -> None:
    g, st, sts = ball
    with pytest.raises(ArgumentError, match=r"one of forward, .*; got 'generalized' \(use "
                                            r"simulate for the generalized modes\)"):
        simulate_batch(g, sts, "generalized", np.zeros(2), 1.0)
    with pytest.raises(ArgumentError, match="got 'sideways'"):
        simulate_batch(g, sts, "sideways", np.zeros(2), 1.0)  # type: ignore[arg-type]
    with pytest.raises(ArgumentError, match="got adaptive=True, check_force_closure=False"):
        simulate_batch(g, sts, "grasp_adjustment", np.zeros(2), 1.0,
                       options=SimulationOptions(adaptive=True))
    with pytest.raises(ArgumentError, match=r"one batch axis \(B,\), B ≥ 1; got batch shape \(\)"):
        simulate_batch(g, st, "grasp_adjustment", np.zeros(2), 1.0)
    with pytest.raises(ArgumentError, match="route must be 'reference' or 'lean'; got 'fast'"):
        simulate_batch(g, sts, "grasp_adjustment", np.zeros(2), 1.0,
                       route="fast")  # type: ignore[arg-type]
    with pytest.raises(ArgumentError, match="duration must be a positive number"):
        simulate_batch(g, sts, "grasp_adjustment", np.zeros(2), -1.0)
    with pytest.raises(ArgumentError, match="simulate_batch needs a Grasp; got 'grasp'"):
        simulate_batch("grasp", sts, "grasp_adjustment", np.zeros(2), 1.0)  # type: ignore
    bt = simulate_batch(g, sts, "grasp_adjustment", np.zeros(2), 0.1,
                        options=SimulationOptions(steps=1))
    assert isinstance(bt, BatchTrajectory) and bt.batch_size == 2
    for bad in (2, -1, 1.0, True):
        with pytest.raises(ArgumentError, match=rf"in \[0, 2\); got {bad!r}"):
            bt.trajectory(bad)  # type: ignore[arg-type]


def test_an_initial_state_off_its_chart_raises_the_reference_message(ball) -> None:
    """A sphere chart's pole (u = π/2 is inside the singular margin)."""
    g, st, _ = ball
    eta = np.stack([st.eta, st.eta])
    eta[1, 0, 0] = np.pi / 2
    from dexkin.grasp import GraspState

    sts = GraspState(np.stack([st.object_pose] * 2), (np.zeros((2, 0)),), eta)
    with pytest.raises(ChartDomainError, match="outside the chart domain"):
        simulate_batch(g, sts, "grasp_adjustment", np.zeros(2), 1.0)
