"""Malformed input to the contact functions raises dexkin's own errors with clear messages."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.contact import (
    ContactPair,
    contact_jacobian,
    integrate_contact,
    join_eta,
    montana,
    relative_velocity,
)
from dexkin.exceptions import ChartDomainError, DexkinError, ShapeError
from dexkin.surfaces import Plane, Sphere

PAIR = ContactPair(Sphere(1.0), Plane())
ETA = np.array([0.1, 0.2, 0.3, 0.4, 0.5])


def test_pair_needs_surfaces() -> None:
    with pytest.raises(DexkinError, match=r"object_surface must be a dexkin Surface.*got float"):
        ContactPair(1.0, Plane())  # type: ignore[arg-type]


@pytest.mark.parametrize("bad", [np.zeros(4), np.zeros((2, 6)), np.zeros((5, 2))])
def test_eta_shape(bad) -> None:
    with pytest.raises(ShapeError, match=r"eta must have shape \(\.\.\., 5\)"):
        contact_jacobian(PAIR, bad)


def test_velocity_shapes() -> None:
    with pytest.raises(ShapeError, match=r"V_c must have shape \(\.\.\., 6\); got shape \(5,\)"):
        montana(PAIR, ETA, np.zeros(5))
    with pytest.raises(ShapeError, match=r"eta_dot must have shape \(\.\.\., 5\)"):
        relative_velocity(PAIR, ETA, np.zeros(6))
    with pytest.raises(ShapeError, match="batch axes do not broadcast"):
        montana(PAIR, np.tile(ETA, (3, 1)), np.zeros((2, 6)))


def test_nan_is_refused() -> None:
    with pytest.raises(ShapeError, match="must be finite"):
        montana(PAIR, [np.nan, 0, 0, 0, 0], np.zeros(6))


def test_alpha_outside_the_chart_names_the_coordinate_and_the_domain() -> None:
    with pytest.raises(ChartDomainError,
                       match=r"alpha_o \(eta\[\.\.\., 0:2\]\) = \[1\.6, 0\.0\] at batch index "
                             r"\(1,\).*Sphere\(radius=1\).*u ≤ 1\.57"):
        contact_jacobian(PAIR, [ETA, [1.6, 0, 0, 0, 0]])


def test_integrator_input_dimension() -> None:
    with pytest.raises(ShapeError, match=r"eta_gc must have shape \(\.\.\., 2\)"):
        integrate_contact(PAIR, "pure_rolling", ETA, [1.0, 2.0, 3.0], 1.0)


def test_join_eta_shapes() -> None:
    with pytest.raises(ShapeError, match=r"alpha_f must have shape \(\.\.\., 2\)"):
        join_eta([0, 0], [0, 0, 0], 0.0)
