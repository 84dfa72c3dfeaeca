"""Grasp quality as a function of the contacts' coordinates α_o on the object's surface.

The contacts are placed on the object's surface alone (no fingers): contact i sits at
``c(α_i)`` with the frame of :meth:`ContactSystem.from_surface` — z into the object (−z_o),
tangent axes from the Gauss frame turned by ψ (default 0).  Cones are symmetric about the normal,
so the exact measures (σ's, exact margin) do not depend on ψ; linearized-cone measures do, by
less as the number of edges grows.  The characteristic length defaults to the surface's
``length_scale`` so that it does not move with the contacts.

**Gradients** ``∂q/∂α`` ``(..., m, 2)``:

* analytic for the smooth measures (:data:`SMOOTH_MEASURES`): σ_min, isotropy, ellipsoid volume,
  from ``∂G_s/∂α``: moving contact i at rate α̇ moves its point by ``[c_u c_v] α̇`` and turns
  its Gauss frame with body angular velocity ``ω = (−(K M α̇)₂, (K M α̇)₁, T M α̇)``
  (docs/conventions.md §3; K M α̇ is the Weingarten map of the displacement ``M α̇``), so
  ``Ṙ_f = R_o ω^ blockdiag(R_ψ, −1)``; then ``dσ_k = u_kᵀ dG_s v_k`` for a simple singular value
  and ``d log Π σ = Σ_k u_kᵀ dG_s v_k / σ_k`` (valid for repeated singular values too).
  σ_min and isotropy are not differentiable where σ₆ (σ₁) is repeated;
* central finite differences stepped on the chart (``QUALITY_FD_STEP = 1e-5``; one-sided at a
  bound of the chart's domain) for the others (ε, wrench volume, margin), which are only
  piecewise smooth.

**Ascent** (:func:`ascend`) moves the contacts along the Riemannian gradient on the surface,
``Δ_i = (M_iᵀ M_i)⁻¹ ∂q/∂α_i`` (steepest ascent per unit length moved on the surface, not per unit
chart coordinate), with a backtracking (Armijo) line search, so the measure increases
monotonically and every iterate stays inside the chart's domain.
"""

from __future__ import annotations

import math
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import QUALITY_FD_STEP
from dexkin._validation import as_float_array, as_real_scalar, as_strict_int
from dexkin.exceptions import ArgumentError, ChartDomainError, NotFoundError, ShapeError
from dexkin.lie import so3
from dexkin.stability.closure import ConeKind
from dexkin.stability.friction import ContactFrictionModel
from dexkin.stability.quality import MEASURES, QualityMeasure, quality
from dexkin.stability.wrenches import ContactSystem, _psi_rotation
from dexkin.surfaces.base import Surface

__all__ = [
    "SMOOTH_MEASURES",
    "AscentPath",
    "GradientMethod",
    "ascend",
    "quality_gradient",
    "quality_of_alpha",
    "scaled_grasp_map_derivative",
]

F = NDArray[np.float64]
Models = ContactFrictionModel | list[ContactFrictionModel] | tuple[ContactFrictionModel, ...]

#: How :func:`quality_gradient` differentiates: analytically (only :data:`SMOOTH_MEASURES`), by
#: central finite differences, or analytically where available.
GradientMethod = Literal["auto", "analytic", "finite_difference"]

#: Measures with an analytic gradient.
SMOOTH_MEASURES: tuple[QualityMeasure, ...] = ("sigma_min", "isotropy", "ellipsoid_volume")

_SURFACE_MEASURES = tuple(m for m in MEASURES if m != "hand_manipulability")


def _check_measure(measure: object) -> None:
    if not isinstance(measure, str) or measure not in _SURFACE_MEASURES:
        raise NotFoundError(f"unknown quality measure {measure!r} for contacts on a surface; "
                            f"expected one of {list(_SURFACE_MEASURES)}")


def quality_of_alpha(surface: Surface, alphas: ArrayLike, friction: Models,
                     measure: QualityMeasure, *, n_edges: int = 8, cone: ConeKind = "linearized",
                     length: float | None = None, psi: ArrayLike | None = None) -> F:
    """The quality ``(...)`` of contacts at ``alphas (..., m, 2)`` on ``surface``.

    Args:
        surface: the object's surface (its frame is the object frame).
        alphas: chart coordinates α_o of the m contacts.
        friction: one :class:`ContactFrictionModel` for all contacts, or one per contact.
        measure: a name from :data:`dexkin.stability.MEASURES` except ``hand_manipulability``.
        n_edges: edges of the linearized cones.
        cone: for the margin, ``"linearized"`` or ``"exact"``.
        length: characteristic length (default ``surface.length_scale``).
        psi: ``(..., m)`` angles of the tangent axes (default 0).
    """
    _check_measure(measure)
    system = ContactSystem.from_surface(surface, alphas, friction, psi=psi, length=length)
    return quality(system, (measure,), n_edges=n_edges, cone=cone)[measure]


def scaled_grasp_map_derivative(surface: Surface, alphas: ArrayLike, friction: Models, *,
                                length: float | None = None,
                                psi: ArrayLike | None = None) -> tuple[F, F]:
    """``G_s`` ``(..., 6, N)`` and ``∂G_s/∂α`` ``(..., m, 2, 6, N)`` (module doc).

    ``[..., i, l]`` is the derivative with respect to coordinate l of contact i; it is zero
    outside contact i's columns.
    """
    a = as_float_array(alphas, (2,), "alphas")
    system = ContactSystem.from_surface(surface, a, friction, psi=psi, length=length)
    Gs = system.scaled_grasp_map()
    geo = surface.geometry(a, "alphas")
    der = surface.derivatives(a)
    Ro = geo.frame  # (..., m, 3, 3)
    S = _psi_rotation(a.shape[:-1], psi)
    Rf = Ro @ S
    p = geo.point
    KM = geo.curvature @ geo.metric  # (..., m, 2, 2)
    TM = np.einsum("...i,...ij->...j", geo.torsion, geo.metric)  # (..., m, 2)
    L = np.asarray(system.length)[..., None, None, None]
    batch = a.shape[:-2]
    m = a.shape[-2]
    dG = np.zeros(batch + (m, 2) + Gs.shape[-2:])
    dp_all = np.stack([der.c_u, der.c_v], axis=-2)  # (..., m, 2, 3)
    for i, (f, sl) in enumerate(zip(system.friction, system.column_slices, strict=True)):
        for ll in range(2):
            omega = np.stack([-KM[..., i, 1, ll], KM[..., i, 0, ll], TM[..., i, ll]], axis=-1)
            dR = Ro[..., i, :, :] @ so3.hat(omega) @ S[..., i, :, :]
            dp = dp_all[..., i, ll, :]
            for c_idx, comp in enumerate(f.components):
                col = sl.start + c_idx
                if comp < 3:
                    e = Rf[..., i, :, comp]
                    de = dR[..., :, comp]
                    dG[..., i, ll, :3, col] = de
                    dG[..., i, ll, 3:, col] = (np.cross(dp, e) + np.cross(p[..., i, :], de)
                                               ) / L[..., 0, 0]
                else:
                    dG[..., i, ll, 3:, col] = dR[..., :, comp - 3]
    return Gs, dG


def _analytic_gradient(measure: QualityMeasure, Gs: F, dG: F) -> F:
    if Gs.shape[-1] < 6:
        return np.zeros(dG.shape[:-2])
    U, s, Vt = np.linalg.svd(Gs, full_matrices=False)
    if s.shape[-1] < 6:
        return np.zeros(dG.shape[:-2])
    # dσ_k = u_kᵀ dG v_k for every k ≤ 6, shape (..., m, 2, 6).
    U_ = U[..., None, None, :, :]
    V_ = np.swapaxes(Vt, -1, -2)[..., None, None, :, :]
    ds = np.einsum("...ik,...ij,...jk->...k", U_, dG, V_)[..., :6]
    s6 = s[..., None, None, :6]
    if measure == "sigma_min":
        return np.asarray(ds[..., 5])
    if measure == "isotropy":
        return np.asarray((ds[..., 5] * s6[..., 0] - s6[..., 5] * ds[..., 0]) / s6[..., 0] ** 2)
    vol = np.prod(s6, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        if np.all(s6 > 0):
            return np.asarray(vol * np.sum(ds / s6, axis=-1))
    # Π σ_j with one σ at 0: d Π = Σ_k dσ_k Π_{j≠k} σ_j.
    others = np.stack([np.prod(np.delete(s6, k, axis=-1), axis=-1) for k in range(6)], axis=-1)
    return np.asarray(np.sum(ds * others, axis=-1))


def quality_gradient(surface: Surface, alphas: ArrayLike, friction: Models,
                     measure: QualityMeasure, *, method: GradientMethod = "auto",
                     step: float = QUALITY_FD_STEP, n_edges: int = 8, cone: ConeKind = "linearized",
                     length: float | None = None, psi: ArrayLike | None = None) -> F:
    """``∂q/∂α`` ``(..., m, 2)`` of :func:`quality_of_alpha` (module doc).

    Args:
        surface: the object's surface.
        alphas: ``(..., m, 2)`` chart coordinates of the contacts.
        friction: one model for all contacts, or one per contact.
        measure: as in :func:`quality_of_alpha`.
        method: ``"analytic"`` (only :data:`SMOOTH_MEASURES`), ``"finite_difference"``, or
            ``"auto"`` (analytic where available).
        step: finite-difference step in chart coordinates.
        n_edges: edges of the linearized cones.
        cone: for the margin.
        length: characteristic length (default ``surface.length_scale``).
        psi: ``(..., m)`` angles of the tangent axes.

    Raises:
        ArgumentError: an analytic gradient asked of a measure that has none.
    """
    _check_measure(measure)
    if not isinstance(method, str) or method not in ("auto", "analytic", "finite_difference"):
        raise ArgumentError(f"method must be 'auto', 'analytic' or 'finite_difference'; got "
                            f"{method!r}")
    if method == "analytic" and measure not in SMOOTH_MEASURES:
        raise ArgumentError(f"{measure!r} has no analytic gradient (only {list(SMOOTH_MEASURES)}); "
                            "use method='finite_difference'")
    step = as_real_scalar(step, "step", low=0.0, strict=True)
    a = as_float_array(alphas, (2,), "alphas")
    if method != "finite_difference" and measure in SMOOTH_MEASURES:
        Gs, dG = scaled_grasp_map_derivative(surface, a, friction, length=length, psi=psi)
        # The measures use the columns the cones can use (dexkin.stability.quality).
        keep = ContactSystem.from_surface(surface, a, friction, psi=psi,
                                          length=length).effective_columns()
        return _analytic_gradient(measure, Gs[..., keep], dG[..., keep])
    dom = surface.domain
    surface.check_alpha(a, "alphas")
    grad = np.zeros(a.shape)

    def q(x: F) -> F:
        return quality_of_alpha(surface, x, friction, measure, n_edges=n_edges, cone=cone,
                                length=length, psi=psi)

    for i in range(a.shape[-2]):
        for ll in range(2):
            e = np.zeros(a.shape)
            e[..., i, ll] = step
            plus, minus = a + e, a - e
            ok_p = ~np.any(dom.violation(plus), axis=-1)  # (...)
            ok_m = ~np.any(dom.violation(minus), axis=-1)
            if not np.all(ok_p | ok_m):
                raise ChartDomainError(
                    f"the chart's domain is narrower than two finite-difference steps ({step}) "
                    f"at contact {i}, coordinate {ll}")
            qp = np.where(ok_p, q(np.where(ok_p[..., None, None], plus, a)), 0.0)
            qm = np.where(ok_m, q(np.where(ok_m[..., None, None], minus, a)), 0.0)
            q0 = q(a) if not (np.all(ok_p) and np.all(ok_m)) else 0.0
            both = ok_p & ok_m
            grad[..., i, ll] = np.where(both, (qp - qm) / (2 * step),
                                        np.where(ok_p, (qp - q0) / step, (q0 - qm) / step))
    return grad


def _count(value: object, name: str) -> int:
    """A non-negative integer; a number of another type is a ShapeError (a ValueError)."""
    if not isinstance(value, int | np.integer) or isinstance(value, bool | np.bool_):
        raise ShapeError(f"{name} must be an integer ≥ 0; got {value!r}")
    return as_strict_int(value, name, low=0)


class AscentPath(NamedTuple):
    """Result of :func:`ascend`.

    Attributes:
        alphas: ``(k + 1, m, 2)`` the contacts' chart coordinates, from the start.
        values: ``(k + 1,)`` the measure at each, strictly increasing.
        converged: the (relative) Riemannian gradient norm fell below ``gtol``.
        message: why the ascent stopped.
    """

    alphas: F
    values: F
    converged: bool
    message: str


def ascend(surface: Surface, alphas0: ArrayLike, friction: Models, measure: QualityMeasure, *,
           steps: int = 50, step_size: float = 0.1, n_edges: int = 8,
           cone: ConeKind = "linearized", length: float | None = None,
           psi: ArrayLike | None = None, gtol: float = 1e-6, method: GradientMethod = "auto",
           armijo: float = 1e-4, max_halvings: int = 30) -> AscentPath:
    """Move contacts on the surface to a local maximum of a quality measure (module doc).

    Args:
        surface: the object's surface.
        alphas0: ``(m, 2)`` starting chart coordinates (unbatched).
        friction: one model for all contacts, or one per contact.
        measure: the measure to increase.
        steps: maximum number of accepted steps.
        step_size: length (surface units) moved by the fastest contact in a step's first trial;
            halved until the Armijo condition ``q(α + tΔ) ≥ q(α) + armijo · t ∇qᵀΔ`` holds.
        n_edges: edges of the linearized cones.
        cone: for the margin.
        length: characteristic length (default ``surface.length_scale``).
        psi: ``(m,)`` angles of the tangent axes.
        gtol: stop when ``√(∇qᵀΔ) · L ≤ gtol · max(|q|, 1)``: the Riemannian gradient's norm
            (per unit length moved on the surface) times the length L, relative to the
            measure — the increase a move of L would bring, relative to q (smaller increases
            are lost in round-off near a maximum).
        method: gradient method (see :func:`quality_gradient`).
        armijo: sufficient-increase constant in (0, 1).
        max_halvings: give up a step after this many halvings.
    """
    a = as_float_array(alphas0, (2,), "alphas0")
    if a.ndim != 2 or a.shape[0] == 0:
        raise ArgumentError(f"alphas0 must have shape (m, 2) (one grasp); got {a.shape}"
                            + (" (no contacts)" if a.ndim == 2 else ""))
    steps = _count(steps, "steps")
    max_halvings = _count(max_halvings, "max_halvings")
    step_size = as_real_scalar(step_size, "step_size", low=0.0, strict=True)
    armijo = as_real_scalar(armijo, "armijo", low=0.0, strict=True)
    gtol = as_real_scalar(gtol, "gtol", low=0.0)
    if not armijo < 1:
        raise ArgumentError(f"armijo must lie in (0, 1); got {armijo!r}")
    surface.check_alpha(a, "alphas0")
    dom = surface.domain
    L = surface.length_scale if length is None else float(length)

    def q(x: F) -> float:
        return float(quality_of_alpha(surface, x, friction, measure, n_edges=n_edges, cone=cone,
                                      length=length, psi=psi))

    path, values = [a.copy()], [q(a)]
    message = f"stopped after {steps} steps"
    converged = False
    for _ in range(steps):
        g = quality_gradient(surface, a, friction, measure, method=method, n_edges=n_edges,
                             cone=cone, length=length, psi=psi)
        M = surface.metric(a)  # (m, 2, 2)
        delta = np.linalg.solve(np.swapaxes(M, -1, -2) @ M, g[..., None])[..., 0]
        slope = float(np.sum(g * delta))
        if not math.isfinite(slope):
            message = "the gradient is not finite"
            break
        if math.sqrt(max(slope, 0.0)) * L <= gtol * max(abs(values[-1]), 1.0):
            converged, message = True, "the Riemannian gradient vanished"
            break
        move = float(np.max(np.linalg.norm(np.einsum("...ij,...j->...i", M, delta), axis=-1)))
        t = step_size / move
        for _ in range(max_halvings):
            trial = dom.wrap(a + t * delta)
            if not np.any(dom.violation(trial)):
                qt = q(trial)
                if qt > values[-1] and qt >= values[-1] + armijo * t * slope:
                    break
            t *= 0.5
        else:
            message = ("the line search found no increase: a local maximum at the resolution "
                       "of the gradient (or a kink of a piecewise-smooth measure)")
            break
        a = trial
        path.append(a.copy())
        values.append(qt)
    return AscentPath(np.array(path), np.array(values), converged, message)
