"""Quasi-static response of a compliant grasp to a synergy reference and an external wrench.

The linearized equilibrium (Prattichizzo, Malvezzi & Bicchi, RSS 2010; SynGrasp's
``SGquasistatic``, ``SGquasistaticMaps``, ``SGquasistaticHsolution``), with Δw the external
wrench on the object (object frame) and Δu the object's body displacement (Δv, Δω)::

    Δw + G Δλ = 0                        object balance
    Δτ = Jᵀ Δλ,   Δσ = Sᵀ Δτ             joint torques, synergy forces
    Δλ = K_s (J Δq − Gᵀ Δu)             contact springs
    Δτ = K_q (S Δz − Δq)                joint springs about θ_r = S z
    Δσ = K_z (Δz_r − Δz)                synergy springs about the reference z_r

Eliminating the springs in series: ``Δλ = K_ceq (J S Δz_r − Gᵀ Δu)`` and
``Δu = K⁻¹ (Δw + G K_ceq J S Δz_r)`` with K the grasp stiffness.  SynGrasp eliminates the
other way (``Δq = X S Δz``, ``X = (U_q + K_q)⁻¹ K_q``, needing ``G K_s Gᵀ`` invertible); the
tests check both and the full block system agree.  The model's stiffnesses may have batch
axes, broadcast against those of G and J.

A loaded grasp (contact wrenches λ₀) adds the geometric terms of
:mod:`dexkin.compliance.geometric` (``geometric=``) to the same elimination: the balances
become ``Δw + G Δλ + K_Gu Δu + K_Gq Δq = 0`` and ``Δτ = Jᵀ Δλ + K_Ju Δu + K_Jq Δq`` (Δλ the
change of λ's contact-frame components, Δw of the external wrench's object-frame ones).  With
``C_h = K_q⁻¹ + S K_z⁻¹ Sᵀ`` the hand's compliance, the joints give
``Δq = M (S Δz_r − C_h (Jᵀ Δλ + K_Ju Δu))``, ``M = (I + C_h K_Jq)⁻¹``, so the springs in series
become::

    Δλ = K_ceq' (J M S Δz_r − (Gᵀ + J M C_h K_Ju) Δu),    K_ceq' = (K_s⁻¹ + J M C_h Jᵀ)⁻¹
    K' Δu = Δw + (G' K_ceq' J M S + K_Gq M S) Δz_r,        G' = G − K_Gq M C_h Jᵀ
    K' = G' K_ceq' (Gᵀ + J M C_h K_Ju) + K_Gq M C_h K_Ju − K_Gu

(K' is :func:`~dexkin.compliance.loaded_object_stiffness`'s total, computed the other way
round there: the tests check they agree).  With all terms zero, M = I and these are the
unloaded formulas above; the unloaded maps are computed without the terms (M is not formed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import RANK_RTOL
from dexkin._validation import as_float_array, guard_numerics
from dexkin.analysis.linalg import padded_bases
from dexkin.compliance.geometric import (
    GEOMETRIC_FD_STEP,
    GeometricTerms,
    checked_terms,
    geometric_terms,
)
from dexkin.compliance.stiffness import StiffnessModel, _compliance, check_grasp
from dexkin.exceptions import ArgumentError

__all__ = [
    "InternalForces",
    "LinearMaps",
    "QuasistaticMaps",
    "QuasistaticSolution",
    "RigidBodyMotions",
    "controllable_internal_forces",
    "loaded_quasistatic_maps",
    "quasistatic",
    "quasistatic_maps",
    "rigid_body_motions",
]

F = NDArray[np.float64]


def _t(a: F) -> F:
    return np.swapaxes(a, -1, -2)


@dataclass(frozen=True, eq=False)
class LinearMaps:
    """The response to one input (Δz_r or Δw): each ``(..., rows, inputs)``.

    Attributes:
        u: object displacement Δu (6 rows).  lam: contact force change Δλ (c rows).
        q: joint displacement Δq (n).  tau: joint torque change Δτ (n).
        z: actual synergy displacement Δz (n_z).  sigma: synergy force change Δσ (n_z).
    """

    u: F
    lam: F
    q: F
    tau: F
    z: F
    sigma: F


@dataclass(frozen=True, eq=False)
class QuasistaticMaps:
    """Linear maps of the quasi-static problem (SGquasistaticMaps' V, P, Q, T, Y).

    Attributes:
        reference: the response to the synergy reference Δz_r (inputs n_z).
        wrench: the response to the external wrench Δw (inputs 6).
        stiffness: ``(..., 6, 6)`` grasp stiffness K (with ``geometric``: the loaded grasp's
            K', not symmetric in general).
        contact_stiffness: ``(..., c, c)`` equivalent contact stiffness K_ceq (K_ceq').
    """

    reference: LinearMaps
    wrench: LinearMaps
    stiffness: F
    contact_stiffness: F


@dataclass(frozen=True, eq=False)
class _Loaded:
    """The geometric terms' part of the elimination (module docstring), each ``(..., r, k)``."""

    G_u: F
    G_q: F
    J_u: F
    J_q: F
    M: F  # (I + C_h K_Jq)⁻¹
    MC: F  # M C_h


def _loaded(geometric: GeometricTerms, model: StiffnessModel, rtol: float) -> _Loaded:
    _, _, G_u, G_q, J_u, J_q = checked_terms(geometric, model)
    S = model.S
    C_h = model.C_q + S @ model.C_z @ _t(S)
    A = np.eye(model.n) + C_h @ J_q
    sv = np.linalg.svd(A, compute_uv=False)
    bad = sv[..., -1] <= float(rtol) * sv[..., 0]
    if np.any(bad):
        low = np.atleast_1d(sv[..., -1])[np.atleast_1d(bad)][:4].tolist()
        raise ArgumentError("the loaded hand is at a buckling point: I + C_h K_Jq (the joint "
                            "and synergy springs with K_Jq, the contact forces held) is "
                            f"singular (smallest singular values {low})")
    M: F = np.asarray(np.linalg.inv(A), dtype=np.float64)
    return _Loaded(G_u, G_q, J_u, J_q, M, M @ C_h)


def _maps_for(j: F, model: StiffnessModel, Kc: F, lam_from_u: F, lam_direct: F | None,
              u: F, geo: _Loaded | None, z_direct: F | None) -> LinearMaps:
    """The response to an input whose object motion is ``u``; Δλ = K_ceq (direct − Gᵀ u).

    With the geometric terms, Δτ = Jᵀ Δλ + K_Ju Δu + K_Jq Δq and Δq = M (S Δz_r − C_h (Jᵀ Δλ +
    K_Ju Δu)) (``z_direct``: the Δz_r columns of the input).
    """
    lam = -Kc @ lam_from_u @ u if lam_direct is None else Kc @ (lam_direct - lam_from_u @ u)
    tau = _t(j) @ lam
    if geo is not None:
        tau = tau + geo.J_u @ u
        q = -geo.MC @ tau if z_direct is None else geo.M @ model.S @ z_direct - geo.MC @ tau
        tau = tau + geo.J_q @ q
    sigma = _t(model.S) @ tau
    return LinearMaps(u, lam, None, tau, None, sigma)  # type: ignore[arg-type]


def _finish(m: LinearMaps, model: StiffnessModel, z_direct: F | None) -> LinearMaps:
    z = -model.C_z @ m.sigma if z_direct is None else z_direct - model.C_z @ m.sigma
    q = model.S @ z - model.C_q @ m.tau
    return LinearMaps(m.u, m.lam, q, m.tau, z, m.sigma)


@guard_numerics
def quasistatic_maps(G: ArrayLike, J: ArrayLike, model: StiffnessModel, *,
                     geometric: GeometricTerms | None = None,
                     rtol: float = RANK_RTOL) -> QuasistaticMaps:
    """The linear maps from Δz_r and Δw to (Δu, Δλ, Δq, Δτ, Δz, Δσ).

    Args:
        G: ``(..., 6, c)`` grasp map (``GraspKinematics.G``).
        J: ``(..., c, n)`` hand Jacobian (``GraspKinematics.J_h``).
        model: the springs.
        geometric: the geometric terms of a loaded grasp at the state of G and J
            (:func:`~dexkin.compliance.geometric_terms`, whose ``G`` and ``J`` they are;
            :func:`loaded_quasistatic_maps` does both); None: unloaded.
        rtol: K counts as singular when its smallest eigenvalue (with ``geometric``: singular
            value) is ≤ rtol · max(its largest, 1).

    Raises:
        ArgumentError: the springs do not restrain the object (K singular: G not of rank 6);
            the message names the batch index and K's eigenvalues there.  With ``geometric``
            also a loaded hand at a buckling point (I + C_h K_Jq singular) and a loaded
            contact compliance K_s⁻¹ + J M C_h Jᵀ that is singular.
    """
    g, j = check_grasp(G, J, model)
    JS = j @ model.S
    Gt = _t(g)
    if geometric is None:
        geo, lam_u, JMS, Gw = None, Gt, JS, g
        C = _compliance(j, model)
    else:
        geo = _loaded(geometric, model, rtol)
        lam_u = Gt + j @ geo.MC @ geo.J_u  # contact deflection per Δu
        JMS = j @ geo.M @ model.S
        Gw = g - geo.G_q @ geo.MC @ _t(j)  # object wrench per Δλ
        C = model.C_s + j @ geo.MC @ _t(j)
        sc = np.linalg.svd(C, compute_uv=False)
        if np.any(sc[..., -1] <= float(rtol) * sc[..., 0]):
            raise ArgumentError("the loaded contacts' compliance K_s⁻¹ + J M C_h Jᵀ is singular "
                                "(the preload's K_Jq cancels the springs'); smallest singular "
                                f"values {np.atleast_1d(sc[..., -1])[:4].tolist()}")
    Kc: F = np.asarray(np.linalg.inv(C), dtype=np.float64)
    K: F = Gw @ Kc @ lam_u
    if geo is None:
        K = 0.5 * (K + _t(K))
        w = np.linalg.eigvalsh(K)
        what = "eigenvalues"
    else:
        K = K + geo.G_q @ geo.MC @ geo.J_u - geo.G_u
        w = np.linalg.svd(K, compute_uv=False)[..., ::-1]
        what = "singular values of K + K_geometric"
    bad = w[..., 0] <= float(rtol) * np.maximum(w[..., -1], 1.0)
    if np.any(bad):
        idx = tuple(int(i) for i in np.argwhere(np.atleast_1d(bad))[0]) if bad.ndim else ()
        ev = w[idx] if bad.ndim else w
        raise ArgumentError(f"the grasp does not restrain the object: the grasp stiffness K is "
                            f"singular at batch index {idx} ({what} {ev.tolist()}; G must "
                            "have rank 6)")
    Kinv: F = np.asarray(np.linalg.inv(K), dtype=np.float64)
    if geo is None:
        Kinv = 0.5 * (Kinv + _t(Kinv))
        u_z = Kinv @ g @ Kc @ JS
    else:
        u_z = Kinv @ (Gw @ Kc @ JMS + geo.G_q @ geo.M @ model.S)
    eye_z = np.broadcast_to(np.eye(model.n_z), u_z.shape[:-2] + (model.n_z,) * 2)
    ref = _finish(_maps_for(j, model, Kc, lam_u, JMS, u_z, geo, eye_z), model, eye_z)
    wr = _finish(_maps_for(j, model, Kc, lam_u, None, Kinv, geo, None), model, None)
    return QuasistaticMaps(ref, wr, K, Kc)


@guard_numerics
def loaded_quasistatic_maps(grasp: object, state: object, model: StiffnessModel,
                            contact_forces: ArrayLike, *, step: float = GEOMETRIC_FD_STEP,
                            rtol: float = RANK_RTOL) -> QuasistaticMaps:
    """:func:`quasistatic_maps` of a loaded grasp: with its geometric terms at λ₀.

    Args:
        grasp: the :class:`~dexkin.grasp.Grasp`.
        state: its :class:`~dexkin.grasp.GraspState` at the loaded equilibrium.
        model: the springs.
        contact_forces: ``(..., c)`` λ₀ (contact frames).
        step: the central-difference step of :func:`~dexkin.compliance.geometric_terms`.
        rtol: as :func:`quasistatic_maps`.

    Returns:
        The maps of Δz_r and Δw (object frame, following the object) to the changes of the
        loaded equilibrium; ``stiffness`` is the loaded K' (object frame at its origin).
    """
    terms = geometric_terms(grasp, state, contact_forces, step=step)  # type: ignore[arg-type]
    return quasistatic_maps(terms.G, terms.J, model, geometric=terms, rtol=rtol)


@dataclass(frozen=True, eq=False)
class QuasistaticSolution:
    """The response to Δz_r and Δw (SGquasistatic's variation), each ``(..., rows)``."""

    delta_u: F
    delta_lambda: F
    delta_q: F
    delta_tau: F
    delta_z: F
    delta_sigma: F


@guard_numerics
def quasistatic(G: ArrayLike, J: ArrayLike, model: StiffnessModel,
                delta_zr: ArrayLike | None = None, wrench: ArrayLike | None = None, *,
                geometric: GeometricTerms | None = None,
                rtol: float = RANK_RTOL) -> QuasistaticSolution:
    """Solve the linearized equilibrium for a synergy reference and/or an external wrench.

    Args:
        G: ``(..., 6, c)`` grasp map.
        J: ``(..., c, n)`` hand Jacobian.
        model: the springs.
        delta_zr: ``(..., n_z)`` change of the synergy reference (the joint reference
            ``S Δz_r``); zero when omitted.
        wrench: ``(..., 6)`` external wrench Δw on the object (force, torque; object frame);
            zero when omitted.
        geometric: the geometric terms of a loaded grasp (:func:`quasistatic_maps`).
        rtol: as :func:`quasistatic_maps`.

    Returns:
        Δu (6), Δλ (c), Δq (n), Δτ (n), Δz (n_z), Δσ (n_z), batched like the inputs.
    """
    maps = quasistatic_maps(G, J, model, geometric=geometric, rtol=rtol)
    zr = np.zeros(model.n_z) if delta_zr is None else as_float_array(delta_zr, (model.n_z,),
                                                                      "delta_zr")
    dw = np.zeros(6) if wrench is None else as_float_array(wrench, (6,), "wrench")

    def apply(name: str) -> F:
        a = getattr(maps.reference, name) @ zr[..., None]
        b = getattr(maps.wrench, name) @ dw[..., None]
        return np.asarray((a + b)[..., 0])

    return QuasistaticSolution(*(apply(k) for k in ("u", "lam", "q", "tau", "z", "sigma")))


@dataclass(frozen=True, eq=False)
class RigidBodyMotions:
    """Reference motions that move the object without changing contact forces (SGrbMotions).

    Attributes:
        dim: ``(...)`` their dimension, n_z − rank(P) (P: Δz_r ↦ Δλ).
        reference: ``(..., n_z, w)`` orthonormal basis of Δz_r (zero columns pad a batch).
        object: ``(..., 6, w)`` the object displacements Δu they produce.
        joints: ``(..., n, w)`` the joint displacements Δq.
    """

    dim: NDArray[np.int64]
    reference: F
    object: F
    joints: F


@dataclass(frozen=True, eq=False)
class InternalForces:
    """Contact force changes the synergy reference can produce (range of P: Δz_r ↦ Δλ).

    They balance among themselves (G Δλ = 0).  Attributes: ``dim (...)`` and ``basis
    (..., c, w)`` orthonormal, zero columns padding a batch.
    """

    dim: NDArray[np.int64]
    basis: F


def _dims(B: F) -> NDArray[np.int64]:
    return np.asarray(np.sum(np.any(B != 0, axis=-2), axis=-1), dtype=np.int64)


@guard_numerics
def rigid_body_motions(G: ArrayLike, J: ArrayLike, model: StiffnessModel, *,
                       tol: float | None = None) -> RigidBodyMotions:
    """Rigid-body motions: the null space of P = ∂Δλ/∂Δz_r, and what they move.

    Args:
        G: ``(..., 6, c)`` grasp map.
        J: ``(..., c, n)`` hand Jacobian.
        model: the springs.
        tol: absolute singular-value tolerance for the rank of P (default RANK_RTOL-relative,
            as in dexkin.analysis).
    """
    maps = quasistatic_maps(G, J, model)
    Z = padded_bases(maps.reference.lam, tol, "null")
    return RigidBodyMotions(_dims(Z), Z, maps.reference.u @ Z, maps.reference.q @ Z)


@guard_numerics
def controllable_internal_forces(G: ArrayLike, J: ArrayLike, model: StiffnessModel, *,
                                 tol: float | None = None) -> InternalForces:
    """The controllable internal forces: the range of P = ∂Δλ/∂Δz_r (SGquasistaticHsolution E)."""
    maps = quasistatic_maps(G, J, model)
    E = padded_bases(maps.reference.lam, tol, "range")
    return InternalForces(_dims(E), E)
