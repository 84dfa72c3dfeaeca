"""Batched sampling of grasp states around a state, and their projection onto closure.

The sampling behind :mod:`dexkin.app.sweep` (``dexkin sweep``), as library functions over a
:class:`~dexkin.fast.CompiledGrasp`:

**What varies.**  Three groups of coordinates (:data:`VARY_GROUPS`) can be sampled: ``joints``
(the n joint angles θ), ``contacts`` (the 5 contact coordinates η of every contact, contact by
contact) and ``pose`` (a twist ξ = (v, ω) applied to the object pose: ``g = g₀ · exp(ξ)``);
the others are held at the state's values.  Each varied group has a size σ > 0.

**Sampling modes** (:func:`sample_states`).

* ``mode="random"``: every varied coordinate is perturbed by a Gaussian of standard deviation
  σ, from the generator ``numpy.random.default_rng(seed)`` (draws in the order θ (B, n),
  ξ (B, 6), η (B, m, 5), scaled by the σ, 0 for the groups held fixed).
* ``mode="grid"``: a regular tensor grid.  With d varied coordinates (in the order: joints θ₀ …
  θₙ₋₁, contacts η (contact 0's 5 coordinates, then contact 1's, …), pose ξ₀ … ξ₅) and N
  samples, every axis has p = ⌈N^(1/d)⌉ points ``numpy.linspace(-σ, σ, p)`` (p = 1 only when
  N = 1: the scenario's state), and sample i is the i-th point of
  ``itertools.product(axis_0, …, axis_{d-1})`` (the last coordinate varies fastest: the digits
  of i in base p, most significant first, index the axes).  Only the first N of the p^d points
  are taken (:func:`grid_points_per_axis`, :func:`grid_offsets`).

Draws and grid axes go to the joints finger by finger in the order of the finger names, and to
the contacts by their finger's name: listing the same fingers or contacts in another order
permutes the samples the same way.

**Closure** (:func:`project_onto_closure`).  A perturbed state violates the position closure
constraint (5): the fingertips leave the object.  Gauss–Newton steps ``δx = −S (J S)⁺ r`` on
the stacked residuals ``r_i = log(g_lo(η_i)⁻¹ g_lo(θ, g_po))`` of all contacts (the quantity
whose norm :meth:`~dexkin.grasp.Grasp.closure_residual` is), with backtracking, over the
joints θ and the contact coordinates η — and the object pose when it varies; a pose that does
not vary is held exactly.  ``S`` scales the columns: 1 for the coordinates that were not
sampled, and ``1 / SAMPLED_STIFFNESS`` for the sampled ones, so that the correction comes first
from the coordinates that were not sampled and changes the sampled ones only as much as
closure needs (a joint sample keeps its joints up to the motion normal to the object, and its
contacts are located again; a contact sample keeps as much of its η as the fingers can
follow).  A sample is *closed* when the reference closure residual of the projected state, its
largest per-contact value, is within the closure tolerance.  Samples that cannot be closed
(the iteration stalls, or a contact leaves its chart's domain) are flagged.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from dexkin._numerics import CLOSURE_TOL, EPS
from dexkin.exceptions import ArgumentError, ShapeError
from dexkin.fast.compiled import CompiledGrasp
from dexkin.grasp import batched
from dexkin.grasp.grasp import Grasp, GraspState
from dexkin.lie import se3

__all__ = [
    "CLOSE_BACKTRACKS",
    "CLOSE_DAMPING",
    "CLOSE_MAXITER",
    "CLOSE_TARGET",
    "MODES",
    "SAMPLED_STIFFNESS",
    "VARY_GROUPS",
    "ClosedSamples",
    "grid_offsets",
    "grid_points_per_axis",
    "project_onto_closure",
    "sample_states",
]

F = NDArray[np.float64]

#: The sampling modes.
MODES = ("random", "grid")
#: The groups of coordinates that can vary, in the order of the grid's coordinates.
VARY_GROUPS = ("joints", "contacts", "pose")

#: Gauss–Newton iterations of the closure projection at most (a sample stops when closed).
CLOSE_MAXITER = 40
#: Step halvings tried when a Gauss–Newton step does not lower ‖r‖²; a sample whose step
#: cannot be made to lower it stops there (a stall: it is closed only if already within the
#: tolerance).
CLOSE_BACKTRACKS = 8
#: The projection iterates until the largest per-contact residual is below this fraction of
#: the closure tolerance (as :meth:`~dexkin.grasp.Grasp.state` asks its IK for 0.01 of it), so
#: that the recorded residual is well inside the tolerance.
CLOSE_TARGET = 0.01
#: How much stiffer the sampled coordinates are than the others in the projection's metric:
#: their columns of the closure Jacobian are scaled by 1 / SAMPLED_STIFFNESS, so the
#: minimum-norm correction changes them about SAMPLED_STIFFNESS² times less wherever the
#: coordinates that were not sampled can do the correction instead.
SAMPLED_STIFFNESS = 1e3
#: Damping of the projection's least-squares step, relative to the mean diagonal of
#: ``(J S)(J S)ᵀ``: the step is ``δx = −S (J S)ᵀ ((J S)(J S)ᵀ + λ I)⁻¹ r`` (the minimum-norm
#: step when ``J S`` has full row rank; directions no coordinate can move are left alone).
CLOSE_DAMPING = 1e-12


def _bounded_repr(value: object, limit: int = 80) -> str:
    """``repr(value)``, shortened to ``limit`` characters."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 1] + "…"


# ----------------------------------------------------------------------------- sampling


def grid_points_per_axis(samples: int, d: int) -> int:
    """The grid's points per axis p = ⌈samples^(1/d)⌉, exactly (integer arithmetic)."""
    if samples < 1 or d < 1:
        raise ArgumentError(f"samples and d must be ≥ 1; got {samples}, {d}")
    p = max(1, round(samples ** (1.0 / d)))
    while p ** d < samples:
        p += 1
    while p > 1 and (p - 1) ** d >= samples:
        p -= 1
    return p


def grid_offsets(samples: int, half_widths: Sequence[float] | F, start: int, stop: int) -> F:
    """The offsets of grid samples ``start … stop−1`` of an N = ``samples`` point grid.

    Sample i is the i-th point of ``itertools.product(*[linspace(-h, h, p) for h in
    half_widths])`` with p = :func:`grid_points_per_axis` (N, d) (module docstring); p = 1
    gives zeros.  ``(stop − start, d)``.
    """
    h = np.asarray(half_widths, dtype=float).reshape(-1)
    d = h.size
    p = grid_points_per_axis(samples, d)
    rem = np.arange(start, stop, dtype=np.int64)
    out = np.zeros((rem.size, d))
    if p == 1:
        return out
    for j in range(d - 1, -1, -1):
        out[:, j] = np.linspace(-h[j], h[j], p)[rem % p]
        rem //= p
    return out


def _draw_order(grasp: Grasp) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Where the draws go: joint columns and contact rows in an order of names.

    Joint columns finger by finger in the order of the finger names, contact rows by their
    finger's name (then their order on it).  Listing the same fingers or contacts in another
    order then permutes the samples the same way: a sweep of the permuted scenario is the
    same sweep.
    """
    names = sorted(f.name for f in grasp.fingers)
    cols = np.arange(grasp.n)
    joints = np.concatenate([cols[grasp.columns(nm)] for nm in names]).astype(np.intp)
    rank = {nm: i for i, nm in enumerate(names)}
    rows = np.array(sorted(range(grasp.m), key=lambda k: rank[grasp.contacts[k].finger]),
                    dtype=np.intp)  # a stable sort: a finger's contacts keep their order
    return joints, rows


def sample_states(compiled: CompiledGrasp, state: GraspState, count: int, *, mode: str,
                  vary: Sequence[str], sigma: Mapping[str, float], seed: int = 0,
                  samples: int | None = None, start: int = 0) -> tuple[F, F, F, F]:
    """``count`` states sampled around ``state`` (module docstring, **Sampling modes**).

    Args:
        compiled: the grasp, compiled.
        state: the state sampled around.
        count: B, the number of states.
        mode: ``"random"`` or ``"grid"``.
        vary: the groups that vary (among :data:`VARY_GROUPS`, in that order).
        sigma: σ of each group (``"joints"``, ``"contacts"``, ``"pose"``; 0 or missing for a
            group held fixed).
        seed: the random generator's seed (``mode="random"``).
        samples: N, the size of the whole grid (``mode="grid"``).
        start: the index of the first grid point (``mode="grid"``): the states are grid
            samples ``start … start + count − 1``.

    Returns:
        θ ``(B, n)``, g ``(B, 4, 4)``, η ``(B, m, 5)`` and the pose twists ξ ``(B, 6)``
        (``g = g₀ · exp(ξ)``), before any projection onto closure.

    Raises:
        ArgumentError: an unknown mode or group, or a grid without ``samples``.
    """
    groups = [str(v) for v in vary]
    if mode not in MODES or any(v not in VARY_GROUPS for v in groups):
        raise ArgumentError(f"mode must be one of {', '.join(MODES)} and vary name groups among "
                            f"{', '.join(VARY_GROUPS)}; got {mode!r}, {_bounded_repr(groups)}")
    cg, B = compiled, count
    th0, g0, e0 = cg.state_arrays(state)
    n, m = th0.shape[-1], e0.shape[-2]
    jo, co = _draw_order(cg.grasp)
    dth, deta = np.empty((B, n)), np.empty((B, m, 5))
    ts, ps, es = (float(sigma.get(g) or 0) for g in ("joints", "pose", "contacts"))
    if mode == "random":
        rng = np.random.default_rng(seed)
        dth[:, jo] = ts * rng.standard_normal((B, n))
        xi = ps * rng.standard_normal((B, 6))
        deta[:, co] = es * rng.standard_normal((B, m, 5))
    else:
        if samples is None:
            raise ArgumentError("a grid needs samples, the number of grid points taken")
        widths: list[float] = []
        sizes = {"joints": n, "contacts": 5 * m, "pose": 6}
        sig = {"joints": ts, "contacts": es, "pose": ps}
        for group in groups:
            widths += [sig[group]] * sizes[group]
        off = grid_offsets(samples, widths, start, start + B)
        part: dict[str, F] = {}
        col = 0
        for group in groups:
            part[group] = off[:, col:col + sizes[group]]
            col += sizes[group]
        dth[:, jo] = part.get("joints", np.zeros((B, n)))
        deta[:, co] = part.get("contacts", np.zeros((B, 5 * m))).reshape(B, m, 5)
        xi = part.get("pose", np.zeros((B, 6)))
    return th0 + dth, g0 @ se3.exp(xi), e0 + deta, xi


# ----------------------------------------------------------------------------- closure


class ClosedSamples(NamedTuple):
    """States projected onto closure by :func:`project_onto_closure` (B states).

    Attributes:
        theta: ``(B, n)`` joint angles.
        g_po: ``(B, 4, 4)`` object poses.
        eta: ``(B, m, 5)`` contact coordinates.
        residual: ``(B,)`` the largest per-contact closure residual
            (:meth:`~dexkin.grasp.Grasp.closure_residual`) of the projected state; NaN where
            the state is not finite or a contact's coordinates lie outside its chart's domain.
        closed: ``(B,)`` ``residual ≤ tol``.
        iterations: ``(B,)`` Gauss–Newton steps taken.
    """

    theta: F
    g_po: F
    eta: F
    residual: F
    closed: NDArray[np.bool_]
    iterations: NDArray[np.int64]


def _in_domain(grasp: Grasp, th: F, g: F, eta: F) -> NDArray[np.bool_]:
    """``(B,)``: the state is finite and every contact's coordinates lie in their charts."""
    ok = np.all(np.isfinite(th), axis=-1) & np.all(np.isfinite(g), axis=(-2, -1)) \
        & np.all(np.isfinite(eta), axis=(-2, -1))
    e = np.where(ok[:, None, None], eta, 0.0)
    for k in range(grasp.m):
        pair = grasp.pair(k)
        ok &= ~pair.object_surface.domain.violation(e[:, k, 0:2])
        ok &= ~pair.finger_surface.domain.violation(e[:, k, 2:4])
    return ok


class _Closure(NamedTuple):
    """The closure residuals of a flat batch and what their Jacobian needs."""

    r: F  # (B, m, 6) r_i = log(g_lo(η_i)⁻¹ g_lo(θ, g_po))
    L: F  # (B, m, 4, 4) g_lo(θ, g_po), from the kinematics
    J_pf: F  # (B, m, 6, n) body Jacobians of the contacts' links
    J_c: F  # (B, m, 6, 5) J_c (eq. 4) in the object frame

    def take(self, rows: NDArray[np.intp]) -> _Closure:
        return _Closure(self.r[rows], self.L[rows], self.J_pf[rows], self.J_c[rows])


def _closure_vectors(cg: CompiledGrasp, th: F, g: F, eta: F) -> _Closure:
    """The residuals ``r_i = log(g_lo(η_i)⁻¹ g_lo(θ, g_po))`` of a flat batch (B states).

    From the batched core (:attr:`~dexkin.grasp.batched.BatchedKinematics.closure_twist`, the
    twists whose norms are :meth:`~dexkin.grasp.Grasp.closure_residual`).  Every state must lie
    in the charts' domains (not checked here).
    """
    with batched.trusted():
        core = batched.evaluate(cg.layout, cg._configs(th), g, eta, check=False)
        return _Closure(core.closure_twist, core.g_link_obj, core.J_pf, core.J_c)


def _closure_jacobian(cg: CompiledGrasp, cl: _Closure, use_pose: bool) -> F:
    """``(B, 6m, n [+ 6] + 5m)``: ∂r/∂(θ, [ξ,] η) at closure (first order in r).

    ``θ → −Ad_{g_lo}⁻¹ J_pf`` (the link moves), ``ξ → I`` (``g_po exp(ξ)``), ``η_i → −J_c``
    with ``J_c`` (eq. 4) in the object frame.
    """
    B, m, _, n = cl.J_pf.shape
    p = 6 if use_pose else 0
    J = np.zeros((B, m, 6, n + p + 5 * m))
    J[..., :n] = -(se3.adjoint(se3.inverse(cl.L)) @ cl.J_pf)
    if use_pose:
        J[..., n:n + 6] = np.eye(6)
    for k in range(m):
        J[:, k, :, n + p + 5 * k:n + p + 5 * k + 5] = -cl.J_c[:, k]
    return J.reshape(B, 6 * m, n + p + 5 * m)


def project_onto_closure(grasp: Grasp, theta: F, g_po: F, eta: F, *,
                         sampled: Sequence[str] = ("joints",), tol: float = CLOSURE_TOL,
                         compiled: CompiledGrasp | None = None) -> ClosedSamples:
    """Project states onto the position closure constraint (5) (module docstring, **Closure**).

    Gauss–Newton on the stacked closure residuals, batched over the states (no loop over
    them), with columns scaled by 1 for the coordinates not sampled and 1 /
    :data:`SAMPLED_STIFFNESS` for those of the ``sampled`` groups; the object pose moves only
    when ``"pose"`` is sampled.  Each state stops when its largest per-contact residual is
    below ``CLOSE_TARGET · tol``, when no halving of its step (:data:`CLOSE_BACKTRACKS`)
    lowers ‖r‖², when a trial step would leave a chart's domain for every halving, or after
    :data:`CLOSE_MAXITER` steps.  The residual returned is the largest per-contact value of
    :meth:`~dexkin.grasp.Grasp.closure_residual` at the final state (computed with the
    compiled kinematics and surface geometry, equal to the reference path's to rounding).

    Args:
        grasp: the grasp (serial-chain fingers and surface contacts, as :class:`CompiledGrasp`).
        theta: ``(B, n)`` joint angles.
        g_po: ``(B, 4, 4)`` object poses.
        eta: ``(B, m, 5)`` contact coordinates.
        sampled: the groups, among :data:`VARY_GROUPS`, whose coordinates were sampled.
        tol: the closure tolerance (> 0; default ``CLOSURE_TOL`` = 1e-6, that of scenarios).
        compiled: ``grasp`` compiled (compiled here when None).

    Returns:
        The projected states, their residuals and whether they are closed.

    Raises:
        ArgumentError: unknown groups, tol not > 0.
        ShapeError: shapes that do not fit the grasp.
    """
    from dexkin._validation import as_float_array

    cg = CompiledGrasp(grasp) if compiled is None else compiled
    groups = [str(v) for v in sampled]
    unknown = [v for v in groups if v not in VARY_GROUPS]
    if unknown:
        raise ArgumentError(f"sampled must name groups among {', '.join(VARY_GROUPS)}; got "
                            f"{_bounded_repr(list(sampled))}")
    try:
        tol = float(tol)
    except (TypeError, ValueError):
        tol = math.nan
    if not (math.isfinite(tol) and tol > 0):
        raise ArgumentError(f"tol must be a finite number > 0; got {_bounded_repr(tol)}")
    n, m = grasp.n, grasp.m
    th = np.array(as_float_array(theta, (n,), "theta", finite=False), dtype=np.float64)
    g = np.array(as_float_array(g_po, (4, 4), "g_po", finite=False), dtype=np.float64)
    e = np.array(as_float_array(eta, (m, 5), "eta", finite=False), dtype=np.float64)
    if th.ndim != 2 or g.shape[:-2] != th.shape[:1] or e.shape[:-2] != th.shape[:1]:
        raise ShapeError(f"theta, g_po and eta must be (B, {n}), (B, 4, 4), (B, {m}, 5); got "
                         f"{th.shape}, {g.shape}, {e.shape}")
    B = th.shape[0]
    use_pose = "pose" in groups
    scale = np.concatenate([
        np.full(n, 1 / SAMPLED_STIFFNESS if "joints" in groups else 1.0),
        np.full(6 if use_pose else 0, 1 / SAMPLED_STIFFNESS),
        np.full(5 * m, 1 / SAMPLED_STIFFNESS if "contacts" in groups else 1.0)])
    p = 6 if use_pose else 0
    target = CLOSE_TARGET * tol

    r = np.full((B, m, 6), np.nan)
    cost = np.full(B, np.inf)
    J = np.zeros((B, 6 * m, n + p + 5 * m))
    iterations = np.zeros(B, dtype=np.int64)
    ok = _in_domain(grasp, th, g, e)
    idx = np.flatnonzero(ok)
    if idx.size:
        c0 = _closure_vectors(cg, th[idx], g[idx], e[idx])
        r[idx], J[idx] = c0.r, _closure_jacobian(cg, c0, use_pose)
        cost[idx] = np.sum(r[idx] ** 2, axis=(-2, -1))
    ok &= np.isfinite(cost)
    worst = np.full(B, np.inf)
    worst[ok] = np.max(np.linalg.norm(r[ok], axis=-1), axis=-1)
    active = ok & (worst > target)

    for _ in range(CLOSE_MAXITER):
        a = np.flatnonzero(active)
        if a.size == 0:
            break
        A = J[a] * scale
        M = A @ np.swapaxes(A, -1, -2)  # (Ba, 6m, 6m)
        lam = CLOSE_DAMPING * np.maximum(np.trace(M, axis1=-2, axis2=-1) / (6 * m), EPS)
        M[:, range(6 * m), range(6 * m)] += lam[:, None]
        y = np.linalg.solve(M, r[a].reshape(a.size, 6 * m, 1))
        step = -scale * (np.swapaxes(A, -1, -2) @ y)[..., 0]
        accepted = np.zeros(a.size, dtype=bool)
        pending = np.flatnonzero(np.all(np.isfinite(step), axis=-1))
        t = 1.0
        for _ in range(CLOSE_BACKTRACKS + 1):
            if pending.size == 0:
                break
            rows = a[pending]
            d = t * step[pending]
            th_t = th[rows] + d[:, :n]
            g_t = g[rows] @ se3.exp(d[:, n:n + 6]) if use_pose else g[rows]
            e_t = e[rows] + d[:, n + p:].reshape(-1, m, 5)
            good = _in_domain(grasp, th_t, g_t, e_t)
            better = np.zeros(rows.size, dtype=bool)
            gi = np.flatnonzero(good)
            if gi.size:
                ct = _closure_vectors(cg, th_t[gi], g_t[gi], e_t[gi])
                c_t = np.sum(ct.r ** 2, axis=(-2, -1))
                win = np.flatnonzero(np.isfinite(c_t) & (c_t < cost[rows[gi]]))
                w, rw = gi[win], rows[gi[win]]
                th[rw], g[rw], e[rw] = th_t[w], g_t[w], e_t[w]
                r[rw], cost[rw] = ct.r[win], c_t[win]
                if rw.size:
                    J[rw] = _closure_jacobian(cg, ct.take(win), use_pose)
                better[w] = True
            accepted[pending[better]] = True
            pending = pending[~better]
            t *= 0.5
        iterations[a[accepted]] += 1
        worst[a] = np.max(np.linalg.norm(r[a], axis=-1), axis=-1)
        active[a] = accepted & (worst[a] > target)

    # r is current for every state in the domain (initial or last accepted step)
    residual = np.where(ok, np.max(np.linalg.norm(r, axis=-1), axis=-1), np.nan)
    closed = ok & (np.nan_to_num(residual, nan=np.inf) <= tol)
    return ClosedSamples(th, g, e, residual, closed, iterations)

