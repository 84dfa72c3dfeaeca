"""Integrate the contact coordinates of one contact under a contact model: η̇ = J_gc(η) η̇_gc.

A small fixed-step fourth-order Runge–Kutta integrator for a single contact (the full system of
hand, object and contacts on SE(3) × charts × joints is the trajectory stage's business).  The
input η̇_gc may be a constant ``(..., dim)`` array or a callable ``f(t, eta) -> (..., dim)``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._validation import (
    as_float,
    as_float_array,
    as_int,
    broadcast_batch,
    guard_numerics,
)
from dexkin.contact.models import ContactModel, get_contact_model
from dexkin.contact.pair import ContactPair

__all__ = ["ContactPath", "integrate_contact"]

#: The most RK4 steps :func:`integrate_contact` accepts (the samples are kept in memory).
_MAX_STEPS = 10_000_000

F = NDArray[np.float64]
Input = ArrayLike | Callable[[float, F], ArrayLike]


class ContactPath(NamedTuple):
    """Samples of an integrated contact.

    Attributes:
        t: ``(N,)`` times.
        eta: ``(N, ..., 5)`` contact coordinates.
    """

    t: F
    eta: F


@guard_numerics
def integrate_contact(pair: ContactPair, model: ContactModel | str, eta0: ArrayLike,
                      eta_gc: Input, duration: float, steps: int = 200) -> ContactPath:
    """Integrate ``η̇ = J_gc(η) η̇_gc(t, η)`` from ``eta0 (..., 5)`` over ``[0, duration]`` (RK4).

    Args:
        pair: the two surfaces.
        model: a contact model or its name.
        eta0: ``(..., 5)`` initial contact coordinates.
        eta_gc: ``(..., dim)`` constant generalized contact velocity, or ``f(t, eta)``.
        duration: final time (> 0).
        steps: number of RK4 steps (≥ 1).

    Raises:
        ShapeError: for a duration that is not a positive number, or steps not an integer in
            [1, 10⁷].
        ChartDomainError: when the contact leaves a chart's domain.
    """
    m = get_contact_model(model)
    e0 = as_float_array(eta0, (5,), "eta0")
    duration = as_float(duration, "duration", positive=True)
    steps = as_int(steps, "steps", minimum=1, maximum=_MAX_STEPS)
    if callable(eta_gc):
        fn = eta_gc

        def u(t: float, e: F) -> F:
            return as_float_array(fn(t, e), (m.dim,), "eta_gc(t, eta)")
    else:
        const = as_float_array(eta_gc, (m.dim,), "eta_gc")
        batch = broadcast_batch((e0, 1), (const, 1), names=("eta0", "eta_gc"))
        e0 = np.broadcast_to(e0, batch + (5,))

        def u(t: float, e: F) -> F:
            return const

    def f(t: float, e: F) -> F:
        return m.eta_dot(pair, e, u(t, e))

    h = duration / steps
    ts = np.linspace(0.0, duration, steps + 1)
    out = np.empty((steps + 1,) + e0.shape)
    out[0] = e0
    e = e0
    for i in range(steps):
        t = ts[i]
        k1 = f(t, e)
        k2 = f(t + h / 2, e + h / 2 * k1)
        k3 = f(t + h / 2, e + h / 2 * k2)
        k4 = f(t + h, e + h * k3)
        e = e + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out[i + 1] = e
    return ContactPath(ts, out)
