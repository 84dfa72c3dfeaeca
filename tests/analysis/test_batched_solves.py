"""The nearest feasible velocities from factored matrices = the validated projector functions."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.analysis.batched_solves import (
    nearest_feasible_joint_velocity,
    nearest_feasible_object_velocity,
)
from dexkin.analysis.factored import Blocks, Factored
from dexkin.analysis.instantaneous import project_joint_velocity, project_object_velocity


def matrices(rng, B, deficient):
    """J_oc (B, 12, 8) and a block-diagonal J_f (B, 12, 6) (2 contacts, 3 joints each),
    optionally rank deficient (a repeated column)."""
    A = rng.standard_normal((B, 12, 8))
    Jf = np.zeros((B, 12, 6))
    Jf[:, :6, :3] = rng.standard_normal((B, 6, 3))
    Jf[:, 6:, 3:] = rng.standard_normal((B, 6, 3))
    if deficient:
        A[..., 7] = A[..., 6]
        Jf[:, :6, 2] = Jf[:, :6, 1]
    return A, Jf


@pytest.mark.parametrize("deficient", [False, True])
@pytest.mark.parametrize("route", ["reference", "lean"])
def test_equal_to_the_projector_functions(route, deficient) -> None:
    rng = np.random.default_rng(7)
    A, Jf = matrices(rng, 5, deficient)
    u, v = rng.standard_normal((5, 6)), rng.standard_normal((5, 8))
    blocks = Blocks.from_columns([slice(0, 3), slice(3, 6)], 6) if route == "lean" else None
    th, Vt = nearest_feasible_joint_velocity(Factored(A, None, route), Jf, u)
    th2, Vt2 = nearest_feasible_object_velocity(A, Factored(Jf, None, route, blocks), v)
    for b in range(5):
        ref = project_joint_velocity(A[b], Jf[b], u[b])
        assert np.allclose(th[b], ref[0], atol=1e-12) and np.allclose(Vt[b], ref[1], atol=1e-12)
        ref = project_object_velocity(A[b], Jf[b], v[b])
        assert np.allclose(th2[b], ref[0], atol=1e-12)
        assert np.allclose(Vt2[b], ref[1], atol=1e-12)
    # Feasible: J_f θ̇ in R(J_oc) (eq. 21), J_oc Ṽ in R(J_f) (eq. 16); and projections (P² = P).
    r = Jf @ th[..., None] - A @ np.linalg.lstsq(A[0], (Jf[0] @ th[0]), rcond=None)[0][:, None]
    assert np.linalg.norm(r[0]) < 1e-12
    again = nearest_feasible_joint_velocity(Factored(A, None, route), Jf, th)[0]
    assert np.allclose(again, th, atol=1e-12)
