"""The feasible velocities nearest desired ones (eqs. 16 and 21) from factored matrices.

:func:`~dexkin.analysis.instantaneous.project_joint_velocity` and
:func:`~dexkin.analysis.instantaneous.project_object_velocity` form the orthogonal projectors
``P = I − C⁺C`` (C the part of one side of eq. 10 outside the range of the other) and apply
them.  The functions here apply the same projectors through the steps of a
:class:`~dexkin.analysis.factored.Factored` matrix — ``C = (I − U₁U₁ᵀ) X`` by its
complement, ``P u = u − C⁺(C u)`` and the pseudo-inverse solves — so that the ``"lean"``
route computes them from one thin SVD per matrix (J_f by blocks) without forming any
pseudo-inverse; batched over leading axes, no validation (tested equal to the validated
functions, tests/analysis/test_batched_solves.py).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from dexkin.analysis.factored import Factored, matvec

__all__ = ["nearest_feasible_joint_velocity", "nearest_feasible_object_velocity"]

F = NDArray[np.float64]


def nearest_feasible_joint_velocity(J_oc: Factored, J_f: F, theta_dot: F) -> tuple[F, F]:
    """``θ̇ = P_θ θ̇_des`` (eq. 21) and ``Ṽ_oc = J_oc⁺ J_f θ̇`` (eq. 23).

    Args:
        J_oc: ``(..., 6m, 6 + CDOF)`` factored.
        J_f: ``(..., 6m, n)``.
        theta_dot: ``(..., n)`` the desired joint velocities.

    Returns:
        ``(θ̇ (..., n), Ṽ_oc (..., 6 + CDOF))``.
    """
    C = J_oc.complement(J_f)  # (I − J_oc J_oc⁺) J_f
    th = theta_dot - Factored(C, J_oc.tol, J_oc.route).solve(matvec(C, theta_dot))
    return th, J_oc.solve(matvec(J_f, th))


def nearest_feasible_object_velocity(J_oc: F, J_f: Factored, V_tilde: F) -> tuple[F, F]:
    """``Ṽ_oc = P_V Ṽ_des`` (eq. 16) and ``θ̇ = J_f⁺ J_oc Ṽ_oc`` (eq. 19).

    Args:
        J_oc: ``(..., 6m, 6 + CDOF)``.
        J_f: ``(..., 6m, n)`` factored.
        V_tilde: ``(..., 6 + CDOF)`` the desired Ṽ_oc.

    Returns:
        ``(θ̇ (..., n), Ṽ_oc (..., 6 + CDOF))``.
    """
    C = J_f.complement(J_oc)  # (I − J_f J_f⁺) J_oc
    Vt = V_tilde - Factored(C, J_f.tol, J_f.route).solve(matvec(C, V_tilde))
    return J_f.solve(matvec(J_oc, Vt)), Vt
