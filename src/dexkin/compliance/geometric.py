"""Geometric stiffness: the change of G and J_h with the configuration of a loaded grasp.

Under a load the contact wrenches λ₀ (the preload, plus what balances an external wrench
w₀ = −G λ₀) turn with the contact frames when the object or the fingers move, so the grasp
stiffness has a term besides the springs' (Cutkosky & Kao, IEEE TRA 1989; Howard & Kumar,
IEEE TRA 1996; Prattichizzo & Trinkle, Springer Handbook of Robotics ch. 28, the terms
``K_{G,u}, K_{G,q}, K_{J,u}, K_{J,q}``; SynGrasp cannot compute them)::

    K_Gu = ∂(G λ₀)/∂u   (6, 6)      K_Gq = ∂(G λ₀)/∂q   (6, n)
    K_Ju = ∂(J_hᵀ λ₀)/∂u (n, 6)     K_Jq = ∂(J_hᵀ λ₀)/∂q (n, n)

at fixed λ₀ (its components in the contact frames C_f), with u the object's body displacement
(``g_po ← g_po exp(Δu^)``, object frame at its origin, (v, ω) ↔ (f, m) like
:func:`~dexkin.compliance.object_stiffness`) and q the finger inputs (joint values; a free
fingertip's body twist, ``g_pf ← g_pf exp(Δq^)``, like J_h's columns).  G(u, q) and J_h(u, q)
are dexkin's own (eq. 12): a point contact's frame is fixed on its link; a surface contact's
frame is where the two surfaces touch, located again (:func:`dexkin.contact.locate_contact`,
closest or deepest points) at the displaced configuration.  The derivatives are central
differences on the manifold (steps ``exp(±h ξ)``; every displaced state in one batched
:func:`dexkin.grasp.batched.evaluate` call): dexkin has no analytic second derivative of
J_h; the tests check the point-contact terms against their closed forms (``ad`` of the
contact frame's and the body Jacobian's motion), the curved case against Howard–Kumar's and
the whole stiffness against the derivative of the nonlinear equilibrium.

The linearized equilibrium of :mod:`dexkin.compliance.quasistatic` with these terms (Δw the
change of the external wrench that holds the object at Δu, the references z_r fixed)::

    Δw = −G Δλ − K_Gu Δu − K_Gq Δq            object balance, w = −G λ
    Δλ = K_s (J_h Δq − Gᵀ Δu)                contact springs
    J_hᵀ Δλ + K_Ju Δu + K_Jq Δq = K_q (S Δz − Δq)     joints, τ = J_hᵀ λ
    Sᵀ K_q (S Δz − Δq) = −K_z Δz              synergies (Δz = 0 for rigid synergies)

gives ``Δw = K Δu`` with ``K = K_structural + K_geometric``, K_structural =
:func:`~dexkin.compliance.object_stiffness` and (A the (q, z) block matrix of the last two
lines, A₀ it without K_Jq, b₀ = [Jᵀ K_s Gᵀ; 0], E = [K_Ju; 0], D = blockdiag(K_Jq, 0),
X₀ = A₀⁻¹ b₀, X = A⁻¹ (b₀ − E), ``[·]_q`` the Δq rows)::

    K_geometric = −K_Gu − K_Gq [X]_q + G K_s J_h [A⁻¹ (E + D X₀)]_q

which is exactly zero when λ₀ = 0.  With rigid fingers (K_q → ∞) it tends to −K_Gu.  K is not
symmetric in general (a loaded body's stiffness in body coordinates).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import RANK_RTOL
from dexkin._validation import as_float, as_float_array, guard_numerics
from dexkin.compliance.stiffness import StiffnessModel, check_grasp, object_stiffness
from dexkin.contact.location import locate_contact
from dexkin.exceptions import ArgumentError, ShapeError
from dexkin.grasp import Grasp, GraspState, batched
from dexkin.lie import se3

__all__ = [
    "GEOMETRIC_FD_STEP",
    "GeometricTerms",
    "LoadedStiffness",
    "geometric_stiffness",
    "geometric_terms",
    "loaded_object_stiffness",
]

F = NDArray[np.float64]

#: Relative step of the central differences of G λ and J_hᵀ λ: radians for rotations and
#: joint angles, a fraction of the grasp's size (the largest contact distance from the object
#: origin) for translations.  Truncation ~h² ≈ 1e-10 relative, rounding ~ε/h ≈ 1e-11; surface
#: contacts are located to CONTACT_NEWTON_TOL (1e-12), ~1e-7 of a derivative.
GEOMETRIC_FD_STEP: float = 1e-5


@dataclass(frozen=True, eq=False)
class GeometricTerms:
    """The derivatives of G λ₀ and J_hᵀ λ₀ at a loaded state (module docstring).

    Attributes:
        G: ``(..., 6, c)`` the grasp map at the state.
        J: ``(..., c, n)`` the hand Jacobian at the state.
        contact_forces: ``(..., c)`` λ₀.
        G_u: ``(..., 6, 6)`` K_Gu = ∂(G λ₀)/∂u.
        G_q: ``(..., 6, n)`` K_Gq = ∂(G λ₀)/∂q.
        J_u: ``(..., n, 6)`` K_Ju = ∂(J_hᵀ λ₀)/∂u.
        J_q: ``(..., n, n)`` K_Jq = ∂(J_hᵀ λ₀)/∂q.
    """

    G: F
    J: F
    contact_forces: F
    G_u: F
    G_q: F
    J_u: F
    J_q: F


@dataclass(frozen=True, eq=False)
class LoadedStiffness:
    """The object stiffness of a loaded grasp: ``total = structural + geometric``.

    Attributes:
        structural: ``(..., 6, 6)`` :func:`~dexkin.compliance.object_stiffness`.
        geometric: ``(..., 6, 6)`` :func:`geometric_stiffness`.
        total: ``(..., 6, 6)`` their sum: Δw = total · Δu (object frame at its origin).
        terms: the derivatives they come from.
    """

    structural: F
    geometric: F
    total: F
    terms: GeometricTerms


def _displaced(grasp: Grasp, state: GraspState,
               step: float) -> tuple[batched.BatchedKinematics, tuple[int, ...], F]:
    """The state and its 2(6 + n) displaced copies, evaluated in one batched call.

    Returns the batched kinematics (axis 0: the base state, then +h ξ_d and −h ξ_d for the 6
    object directions and the n finger inputs), the base batch shape and the steps ``(6 + n,)``.
    """
    if not isinstance(grasp, Grasp):
        raise ArgumentError(f"grasp must be a dexkin Grasp; got {type(grasp).__name__}")
    if not isinstance(state, GraspState):
        raise ArgumentError(f"state must be a GraspState; got {type(state).__name__}")
    if len(state.finger_configs) != len(grasp.fingers) or state.eta.shape[-2] != grasp.m:
        raise ShapeError(f"state does not belong to the grasp: {len(state.finger_configs)} "
                         f"finger configurations and {state.eta.shape[-2]} contacts for "
                         f"{len(grasp.fingers)} fingers and {grasp.m} contacts")
    base = batched.evaluate(grasp.layout, state.finger_configs, state.object_pose, state.eta,
                            check=True)
    batch = state.batch_shape
    nd = 6 + grasp.n
    pts = base.g_palm_contact[..., :3, 3] - state.object_pose[..., None, :3, 3]
    size = float(np.max(np.linalg.norm(pts, axis=-1), initial=0.0))
    h_len = step * (size if size > 0 else 1.0)
    steps = np.full(nd, step)
    steps[:3] = h_len
    for fin in grasp.fingers:  # a free fingertip's translation steps are lengths too
        if fin.config_shape == (4, 4):
            start = 6 + grasp.columns(fin.name).start
            steps[start:start + 3] = h_len
    # Row 0: the state itself; row 1 + s·nd + d: the displacement (+1, −1)[s] · steps[d] · e_d.
    disp = np.concatenate([np.zeros((1, nd)), np.diag(steps), -np.diag(steps)])
    P = disp.shape[0]
    lead = (P,) + (1,) * len(batch)

    def moved(g: F, xi: F) -> F:  # g exp(ξ^), a body displacement
        g_b = np.broadcast_to(g, batch + (4, 4))[None]
        moved_g: F = g_b @ se3.exp(xi).reshape(lead + (4, 4))
        return moved_g

    g_po = moved(state.object_pose, disp[:, :6])
    configs = []
    for fin, cfg in zip(grasp.fingers, state.finger_configs, strict=True):
        cols = grasp.columns(fin.name)
        d = disp[:, 6 + cols.start:6 + cols.stop]
        if fin.config_shape == (4, 4):
            configs.append(moved(cfg, d))
        else:
            c = np.broadcast_to(cfg, batch + fin.config_shape)
            configs.append(c[None] + d.reshape(lead + fin.config_shape))
    eta = np.array(np.broadcast_to(state.eta, (P,) + state.eta.shape))
    surf = [k for k, c in enumerate(grasp.contacts) if c.has_surface]
    if surf:
        g_pl, _ = batched.link_kinematics(grasp.layout, configs, (P,) + batch, check=True)
        for k in surf:
            contact = grasp.contacts[k]
            g_lo = se3.inverse(g_pl[..., k, :, :]) @ g_po
            g_sf_so = (se3.inverse(contact.surface_pose) @ g_lo  # type: ignore[attr-defined]
                       @ grasp.object_surface_pose)
            loc = locate_contact(grasp.pair(k), g_sf_so, initial=eta[..., k, :])
            eta[..., k, :] = loc.eta
    kin = batched.evaluate(grasp.layout, configs, g_po, eta, check=True)
    return kin, batch, steps


@guard_numerics
def geometric_terms(grasp: Grasp, state: GraspState, contact_forces: ArrayLike, *,
                    step: float = GEOMETRIC_FD_STEP) -> GeometricTerms:
    """K_Gu, K_Gq, K_Ju, K_Jq at a loaded state, by central differences on the manifold.

    Args:
        grasp: the :class:`~dexkin.grasp.Grasp`.
        state: its :class:`~dexkin.grasp.GraspState` (batched ``...``).
        contact_forces: ``(..., c)`` λ₀, the contact wrenches in the contact frames (G's
            columns), fixed while the configuration moves.
        step: the relative step (:data:`GEOMETRIC_FD_STEP`).

    Returns:
        The terms and G, J_h at the state.

    Raises:
        ArgumentError, ShapeError: not a grasp and its state, λ₀ of the wrong length.
        ContactLocationError, ChartDomainError: a surface contact cannot be located at a
            displaced configuration (a chart edge within a step).
    """
    h = as_float(step, "step", positive=True)
    if h > 1e-2:
        raise ArgumentError(f"step must be at most 1e-2 (a central-difference step); got {h}")
    kin, batch, steps = _displaced(grasp, state, h)
    c = int(kin.G.shape[-1])
    lam = as_float_array(contact_forces, (c,), "contact_forces")
    try:
        lb = np.broadcast_shapes(lam.shape[:-1], batch)
    except ValueError:
        raise ShapeError(f"contact_forces batch shape {lam.shape[:-1]} does not broadcast with "
                         f"the state's {batch}") from None
    extra = (1,) * (len(lb) - len(batch))  # λ with more batch axes than the state
    G_all = kin.G.reshape(kin.G.shape[:1] + extra + kin.G.shape[1:])
    J_all = kin.J_h.reshape(kin.J_h.shape[:1] + extra + kin.J_h.shape[1:])
    Gl = (G_all @ lam[..., None])[..., 0]  # (P, ..., 6)
    Jl = (np.swapaxes(J_all, -1, -2) @ lam[..., None])[..., 0]  # (P, ..., n)
    nd = steps.size

    def deriv(f: F) -> F:  # (P, ..., r) -> (..., r, nd)
        d = (f[1:nd + 1] - f[nd + 1:]) / (2.0 * steps.reshape((nd,) + (1,) * (f.ndim - 1)))
        return np.moveaxis(d, 0, -1)

    DG, DJ = deriv(Gl), deriv(Jl)
    G0 = np.broadcast_to(G_all[0], lb + G_all.shape[-2:])
    J0 = np.broadcast_to(J_all[0], lb + J_all.shape[-2:])
    out = [np.array(np.broadcast_to(a, lb + a.shape[-2:]))
           for a in (DG[..., :6], DG[..., 6:], DJ[..., :6], DJ[..., 6:])]
    return GeometricTerms(np.array(G0), np.array(J0), np.array(np.broadcast_to(lam, lb + (c,))),
                          *out)


def checked_terms(terms: GeometricTerms,
                  model: StiffnessModel) -> tuple[F, F, F, F, F, F]:
    """Validate the terms against the model; return ``(G, J, K_Gu, K_Gq, K_Ju, K_Jq)``.

    Raises:
        ArgumentError, ShapeError: not GeometricTerms; sizes that do not match the model's
            joints; batch shapes of the terms, their G, J and the model that do not broadcast.
    """
    if not isinstance(terms, GeometricTerms):
        raise ArgumentError(f"terms must be GeometricTerms; got {type(terms).__name__}")
    g, j = check_grasp(terms.G, terms.J, model)
    n = model.n
    G_u = as_float_array(terms.G_u, (6, 6), "terms.G_u")
    G_q = as_float_array(terms.G_q, (6, n), "terms.G_q")
    J_u = as_float_array(terms.J_u, (n, 6), "terms.J_u")
    J_q = as_float_array(terms.J_q, (n, n), "terms.J_q")
    try:
        np.broadcast_shapes(g.shape[:-2], j.shape[:-2], model.batch_shape,
                            *(a.shape[:-2] for a in (G_u, G_q, J_u, J_q)))
    except ValueError:
        raise ShapeError("the batch shapes of the terms "
                         f"{[a.shape[:-2] for a in (g, j, G_u, G_q, J_u, J_q)]} and the model's "
                         f"{model.batch_shape} do not broadcast") from None
    return g, j, G_u, G_q, J_u, J_q


def _blocks(top: F, z_rows: int) -> F:
    """Stack ``top (..., n, k)`` over zero synergy rows ``(..., z_rows, k)``."""
    if not z_rows:
        return top
    return np.concatenate([top, np.zeros(top.shape[:-2] + (z_rows, top.shape[-1]))], axis=-2)


@guard_numerics
def geometric_stiffness(terms: GeometricTerms, model: StiffnessModel, *,
                        rtol: float = RANK_RTOL) -> F:
    """``(..., 6, 6)`` K_geometric (module docstring): the load's part of the grasp stiffness.

    Args:
        terms: :func:`geometric_terms` at the state.
        model: the springs (batch axes broadcasting with the terms').
        rtol: the joint-space matrix A counts as singular when its smallest singular value is
            ≤ rtol · its largest.

    Raises:
        ArgumentError: A singular — the hand itself is at a buckling point under the preload
            (K_Jq cancels the joint and contact springs); the smallest singular values are
            named.
    """
    g, j, G_u, G_q, J_u, Dq = checked_terms(terms, model)
    Ks, Kq, S = model.K_s, model.K_q, model.S
    n, nz = model.n, (0 if model.K_z is None else model.n_z)
    jT = np.swapaxes(j, -1, -2)
    top = jT @ Ks @ j + Kq  # (..., n, n)
    if nz:
        KqS = Kq @ S
        upper = np.concatenate([top, np.broadcast_to(-KqS, top.shape[:-1] + (nz,))], axis=-1)
        low = np.concatenate([-np.swapaxes(KqS, -1, -2), np.swapaxes(S, -1, -2) @ KqS
                              + model.K_z], axis=-1)  # type: ignore[operator]
        low = np.broadcast_to(low, upper.shape[:-2] + low.shape[-2:])
        A0 = np.concatenate([upper, low], axis=-2)
    else:
        A0 = top
    A = A0 + _blocks(np.concatenate([Dq, np.zeros(Dq.shape[:-1] + (nz,))], axis=-1), nz)
    sv = np.linalg.svd(A, compute_uv=False)
    bad = sv[..., -1] <= float(rtol) * sv[..., 0]
    if np.any(bad):
        raise ArgumentError("the loaded hand is at a buckling point: the joint-space stiffness "
                            "with K_Jq is singular (smallest singular values "
                            f"{np.atleast_1d(sv[..., -1])[np.atleast_1d(bad)][:4].tolist()})")
    b0 = _blocks(jT @ Ks @ np.swapaxes(g, -1, -2), nz)
    E = _blocks(J_u, nz)
    X0 = np.linalg.solve(A0, b0)
    X = np.linalg.solve(A, b0 - E)
    Y = np.linalg.solve(A, E + _blocks(Dq @ X0[..., :n, :], nz))
    K: F = -G_u - G_q @ X[..., :n, :] + g @ Ks @ j @ Y[..., :n, :]
    return K


@guard_numerics
def loaded_object_stiffness(grasp: Grasp, state: GraspState, model: StiffnessModel,
                            contact_forces: ArrayLike, *,
                            step: float = GEOMETRIC_FD_STEP) -> LoadedStiffness:
    """The grasp stiffness with the geometric terms: ``K = object_stiffness + K_geometric``.

    Args:
        grasp: the :class:`~dexkin.grasp.Grasp`.
        state: its :class:`~dexkin.grasp.GraspState` at the loaded equilibrium.
        model: the springs.
        contact_forces: ``(..., c)`` λ₀ there (contact frames; e.g. a squeeze, an internal
            force).
        step: the central-difference step (:data:`GEOMETRIC_FD_STEP`).

    Returns:
        structural (:func:`~dexkin.compliance.object_stiffness`), geometric, total, each
        ``(..., 6, 6)`` (object frame at its origin, Δw = K Δu), and the terms.
    """
    terms = geometric_terms(grasp, state, contact_forces, step=step)
    Kg = geometric_stiffness(terms, model)
    Ks = object_stiffness(terms.G, terms.J, model)
    return LoadedStiffness(Ks, Kg, Ks + Kg, terms)
