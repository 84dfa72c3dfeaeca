"""The benchmark's honest baselines: eqs. (10)–(23) as a NumPy user writes them from the paper.

No dexkin object is used per configuration.  :meth:`PaperGrasp.from_grasp` extracts, once, the
grasp's constants as plain arrays — each contact's chain (joint screws ``(k, 6)`` in its
finger's base frame, the link's home pose g0 and the base pose), the semi-axes of the
ellipsoid-chart surfaces (ellipsoids, spheroids, spheres), the finger surfaces' frames in their
links, the contact models' kinds and wrench rows.  From there everything is written out with
NumPy and SciPy, batch-agnostic (leading axes ``...``):

* :func:`link_kinematics` — forward kinematics and body Jacobians by the product of
  exponentials (Rodrigues per joint, all contacts' joints at once; paper §2.2);
* :func:`grasp_matrices` — the Gauss frames, M, K and T of the ellipsoid charts (conventions
  §3), the contact frames and J_c (eq. 4), J_gc (eq. 2), then J_oc and J_f (eq. 10), G and J_h
  (eq. 12);
* section 4 and the solves (eqs. 15–23), two ways:

  - **(a)** :func:`per_config_pipeline`: one state at a time, the obvious linear algebra —
    ``np.linalg.svd`` for singular values, ``scipy.linalg.null_space`` for U₂ and W₂,
    ``np.linalg.norm(·, 2)`` for the residuals, ``np.linalg.pinv`` for the solves (8 SVDs per
    state); :func:`per_config_matrices` is its kinematics (the same functions on one state);
  - **(c)** :func:`batched_pipeline`: the whole batch at once, one stacked thin
    ``np.linalg.svd`` of J_f and one of J_oc, each reused by the tests and the solves (the
    complements ``X − U₁U₁ᵀX``, σ₁ as the norm, ``V Σ⁺ Uᵀ b``), and stacked ``np.linalg.norm(·,
    2)`` for the two residual matrices (4 stacked SVDs).  It does not use J_f's block structure
    (dexkin's kernel does).

Both take dexkin's rank and feasibility rules (``σ > RANK_RTOL · max(σ₁, 1)``; a residual is
zero when ``≤ RANK_RTOL · max(‖·‖₂, 1)``; ``FEASIBILITY_RTOL`` for the solves), so their
results equal dexkin's (tests/app/test_numpy_baselines.py, 1e-9).  The formulas here are a
deliberately independent transcription of the paper — a benchmark baseline and a check on
dexkin, never called by the library.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from dexkin._numerics import EPS, FEASIBILITY_RTOL, RANK_RTOL
from dexkin.exceptions import ArgumentError
from dexkin.grasp.grasp import Grasp

__all__ = ["PaperGrasp", "PaperResult", "batched_pipeline", "grasp_matrices", "link_kinematics",
           "per_config_matrices", "per_config_pipeline"]

F = NDArray[np.float64]

#: The contact models the baselines write out, by their J_gc formula (dexkin's ``jgc_kind``).
MODEL_KINDS = ("pure_rolling", "rolling", "identity", "empty")


@dataclass(frozen=True, eq=False)
class PaperGrasp:
    """A grasp's constants as plain arrays (m contacts, k = the longest chain).

    Attributes:
        m: contacts.
        n: joints (columns of J_f).
        cdof: CDOF, columns of J_oc after the first 6.
        screws: ``(m, k, 6)`` joint screws (v, ω) of each contact's chain in its finger's base
            frame at θ = 0, padded with zero screws.
        joints: ``(m, k)`` the column of θ each joint reads (``n``: a padded joint, θ = 0).
        g0: ``(m, 4, 4)`` the contact link's pose in its base at θ = 0.
        base: ``(m, 4, 4)`` the finger's base in the palm.
        columns: per contact, its finger's columns of J_f ``(start, stop)``.
        object_axes: ``(m, 3)`` semi-axes (a, b, c) of the object surface's chart.
        finger_axes: ``(m, 3)`` semi-axes of each finger surface.
        g_link_surface: ``(m, 4, 4)`` each finger surface's frame in its link.
        g_obj_surface: ``(4, 4)`` the object surface's frame in the object.
        models: per contact, its model's J_gc formula (:data:`MODEL_KINDS`).
        dims: per contact, dim η̇_gc.
        wrench_rows: per contact, the rows of I₆ its model holds at zero (H_i).
    """

    m: int
    n: int
    cdof: int
    screws: F
    joints: NDArray[np.intp]
    g0: F
    base: F
    columns: tuple[tuple[int, int], ...]
    object_axes: F
    finger_axes: F
    g_link_surface: F
    g_obj_surface: F
    models: tuple[str, ...]
    dims: tuple[int, ...]
    wrench_rows: tuple[NDArray[np.intp], ...]

    @classmethod
    def from_grasp(cls, grasp: Grasp) -> PaperGrasp:
        """Extract the constants (once, before any loop).

        Raises:
            ArgumentError: a finger that is not a serial chain (or has mimic joints), a point
                contact, a surface without an ellipsoid chart, or another contact model.
        """
        lay = grasp.layout
        if set(lay.contact_kinds) != {"chain"} or any(c is not None for c in lay.chain_coupling):
            raise ArgumentError("the NumPy baselines need serial-chain fingers without mimic "
                                f"joints; got finger kinds {sorted(set(lay.contact_kinds))}")
        if not bool(np.all(lay.has_surface)):
            raise ArgumentError("the NumPy baselines need surface contacts (no point contacts)")
        axes = []
        for s in (*lay.object_charts, *lay.finger_surfaces):
            chart = None if s is None else s.kernel_chart()
            if chart is None or chart[0] != "ellipsoid":
                raise ArgumentError(f"the NumPy baselines write out the ellipsoid chart only "
                                    f"(ellipsoid, spheroid, sphere); got {s!r}")
            axes.append(chart[1])
        bad = [k for k in lay.jgc_kinds if k not in MODEL_KINDS]
        if bad:
            raise ArgumentError(f"the NumPy baselines write out the models {MODEL_KINDS}; got "
                                f"{bad}")
        m, k = lay.m, lay.n_max
        joints = np.full((m, k), lay.n, dtype=np.intp)
        for i in range(m):
            ki = int(lay.chain_joints[i])
            joints[i, :ki] = lay.column_indices[i][:ki]
        ax = np.array(axes, dtype=np.float64)
        return cls(m=m, n=lay.n, cdof=lay.cdof, screws=np.array(lay.screws), joints=joints,
                   g0=np.array(lay.g0), base=np.array(lay.base),
                   columns=tuple((s.start, s.stop) for s in lay.finger_columns),
                   object_axes=ax[:m], finger_axes=ax[m:],
                   g_link_surface=np.array(lay.surface_pose),
                   g_obj_surface=np.array(lay.object_surface_pose),
                   models=tuple(lay.jgc_kinds), dims=tuple(lay.dims),
                   wrench_rows=tuple(np.array(r, dtype=np.intp) for r in lay.wrench_rows))


class PaperResult(NamedTuple):
    """The pipeline at one state (scalars) or a batch (leading axes ``...``).

    Attributes:
        J_oc: ``(..., 6m, 6 + CDOF)``; J_f ``(..., 6m, n)``; G ``(..., 6, W)``; J_h ``(..., W, n)``.
        manipulable, manipulability_residual, manipulability_threshold: sect. 4.1,
            ‖U₂ᵀ J_oc‖₂ against ``RANK_RTOL · max(‖J_oc‖₂, 1)``.
        rank_J_f: ``(...)``; sigma_J_f: ``(..., min(6m, n))``.
        determined, rank_J_oc, sigma_min, rank_threshold: sect. 4.2 (σ_min 0 when not
            determined); any_theta_dot_feasible: ‖W₂ᵀ J_f‖₂ ≤ ``RANK_RTOL · max(‖J_f‖₂, 1)``.
        theta_dot, inverse_feasible, inverse_residual: ``θ̇ = J_f⁺ J_oc Ṽ`` (eqs. 16, 19).
        V_tilde, forward_feasible, forward_residual, contact_residuals: ``Ṽ = J_oc⁺ J_f θ̇``
            (eqs. 21, 23), the residual split by contact ``(..., m)``.
    """

    J_oc: F
    J_f: F
    G: F
    J_h: F
    manipulable: NDArray[np.bool_]
    manipulability_residual: F
    manipulability_threshold: F
    rank_J_f: NDArray[np.int64]
    sigma_J_f: F
    determined: NDArray[np.bool_]
    rank_J_oc: NDArray[np.int64]
    sigma_min: F
    rank_threshold: F
    any_theta_dot_feasible: NDArray[np.bool_]
    theta_dot: F
    inverse_feasible: NDArray[np.bool_]
    inverse_residual: F
    V_tilde: F
    forward_feasible: NDArray[np.bool_]
    forward_residual: F
    contact_residuals: F


# ---------------------------------------------------------------------------- SE(3)
def _hat(w: F) -> F:
    """``ŵ (..., 3, 3)`` of ``w (..., 3)``."""
    W = np.zeros(w.shape[:-1] + (3, 3))
    W[..., 0, 1], W[..., 0, 2], W[..., 1, 2] = -w[..., 2], w[..., 1], -w[..., 0]
    W[..., 1, 0], W[..., 2, 0], W[..., 2, 1] = w[..., 2], -w[..., 1], w[..., 0]
    return W


_I, _J = [1, 2, 0], [2, 0, 1]


def _cross(a: F, b: F) -> F:
    """``a × b (..., 3)`` (np.cross spends most of its time moving axes)."""
    return a[..., _I] * b[..., _J] - a[..., _J] * b[..., _I]


def _pose(R: F, p: F) -> F:
    g = np.zeros(R.shape[:-2] + (4, 4))
    g[..., :3, :3], g[..., :3, 3], g[..., 3, 3] = R, p, 1.0
    return g


def _inv(g: F) -> F:
    """``g⁻¹ = (Rᵀ, −Rᵀp)``."""
    Rt = np.swapaxes(g[..., :3, :3], -1, -2)
    return _pose(Rt, -(Rt @ g[..., :3, 3:])[..., 0])


def _adjoint(g: F) -> F:
    """``Ad_g = [[R, p̂R], [0, R]]`` ``(..., 6, 6)`` for twists (v, ω)."""
    R = g[..., :3, :3]
    A = np.zeros(g.shape[:-2] + (6, 6))
    A[..., :3, :3] = A[..., 3:, 3:] = R
    A[..., :3, 3:] = _hat(g[..., :3, 3]) @ R
    return A


def _screw_exp(xi: F, q: F) -> F:
    """``exp(ξ̂ q) (..., 4, 4)`` of screws ``ξ (..., 6)`` (revolute: ‖ω‖ > 0; else prismatic)."""
    v, w = xi[..., :3], xi[..., 3:]
    nw = np.linalg.norm(w, axis=-1)
    rev = nw > 0
    s = np.where(rev, nw, 1.0)
    wn, vn, th = w / s[..., None], v / s[..., None], q * nw
    W = _hat(wn)
    st, ct = np.sin(th)[..., None, None], np.cos(th)[..., None, None]
    R = np.eye(3) + st * W + (1.0 - ct) * (W @ W)
    # Murray–Li–Sastry (2.36): p = (I − R)(ω × v) + ω ωᵀ v θ for a unit ω.
    p = ((np.eye(3) - R) @ _cross(wn, vn)[..., None])[..., 0] \
        + wn * (np.sum(wn * vn, axis=-1) * th)[..., None]
    return _pose(R, np.where(rev[..., None], p, v * q[..., None]))


def link_kinematics(P: PaperGrasp, theta: F) -> tuple[F, F]:
    """Contact links' poses and body Jacobians by the product of exponentials.

    ``g_{P l} = g_{P b} exp(ξ₁q₁)···exp(ξ_kq_k) g0`` and body Jacobian column j
    ``Ad_{g_{b l}}⁻¹ Ad_{exp(ξ₁q₁)···exp(ξ_{j−1}q_{j−1})} ξ_j``.

    Args:
        P: the grasp's constants.
        theta: ``(..., n)`` joint angles.

    Returns:
        ``g_palm_link (..., m, 4, 4)`` and ``J_link (..., m, 6, k)`` (column j: joint j of the
        contact's chain; padded joints give zero columns).
    """
    q = np.concatenate([theta, np.zeros(theta.shape[:-1] + (1,))], axis=-1)[..., P.joints]
    E = _screw_exp(P.screws, q)  # (..., m, k, 4, 4)
    k = P.screws.shape[1]
    g = np.broadcast_to(np.eye(4), q.shape[:-1] + (4, 4))
    cols = []
    for j in range(k):
        cols.append((_adjoint(g) @ P.screws[:, j, :, None])[..., 0])  # spatial, in the base
        g = g @ E[..., j, :, :]
    g_bl = g @ P.g0
    J = _adjoint(_inv(g_bl)) @ np.stack(cols, axis=-1)
    return P.base @ g_bl, J


# ---------------------------------------------------------------------------- surfaces
class _Surface(NamedTuple):
    point: F  # (..., 3)
    frame: F  # (..., 3, 3) columns x, y, z
    M: F  # (..., 2, 2)
    K: F  # (..., 2, 2)
    T: F  # (..., 2)


def _ellipsoid(axes: F, alpha: F) -> _Surface:
    """Gauss frame, M, K, T of ``c(u, v) = (a cos u cos v, −b cos u sin v, c sin u)``.

    ``x = c_u/‖c_u‖``, ``z = c_u × c_v/‖c_u × c_v‖``, ``y = z × x``; ``[x y]ᵀ dc = M dα``;
    ``K = [x y]ᵀ [z_u z_v] M⁻¹``; ``T = yᵀ [x_u x_v] M⁻¹`` (docs/conventions.md §3).
    """
    a, b, c = axes[..., 0], axes[..., 1], axes[..., 2]
    u, v = alpha[..., 0], alpha[..., 1]
    cu, su, cv, sv = np.cos(u), np.sin(u), np.cos(v), np.sin(v)
    z0 = np.zeros_like(u)
    st = lambda x, y, z: np.stack([x, y, z], axis=-1)  # noqa: E731
    pt = st(a * cu * cv, -b * cu * sv, c * su)
    cu_ = st(-a * su * cv, b * su * sv, c * cu)
    cv_ = st(-a * cu * sv, -b * cu * cv, z0)
    cuu, cuv, cvv = -pt, st(a * su * sv, b * su * cv, z0), st(-a * cu * cv, b * cu * sv, z0)
    dot = lambda p, q: np.sum(p * q, axis=-1)  # noqa: E731
    nu = np.linalg.norm(cu_, axis=-1)
    nvec = _cross(cu_, cv_)
    nn = np.linalg.norm(nvec, axis=-1)
    x, z = cu_ / nu[..., None], nvec / nn[..., None]
    y = _cross(z, x)
    M = np.zeros(u.shape + (2, 2))
    M[..., 0, 0], M[..., 0, 1], M[..., 1, 1] = nu, dot(x, cv_), dot(y, cv_)
    Minv = np.linalg.inv(M)
    # d(x)/dα and d(z)/dα: the derivative of w/‖w‖ is (w' − ŵ(ŵ·w'))/‖w‖.
    x_u = (cuu - x * dot(x, cuu)[..., None]) / nu[..., None]
    x_v = (cuv - x * dot(x, cuv)[..., None]) / nu[..., None]
    n_u = _cross(cuu, cv_) + _cross(cu_, cuv)
    n_v = _cross(cuv, cv_) + _cross(cu_, cvv)
    z_u = (n_u - z * dot(z, n_u)[..., None]) / nn[..., None]
    z_v = (n_v - z * dot(z, n_v)[..., None]) / nn[..., None]
    xy = np.stack([x, y], axis=-2)  # (..., 2, 3)
    K = xy @ np.stack([z_u, z_v], axis=-1) @ Minv
    T = np.stack([dot(y, x_u), dot(y, x_v)], axis=-1)[..., None, :] @ Minv
    return _Surface(pt, np.stack([x, y, z], axis=-1), M, K, T[..., 0, :])


def _frame_velocities(s: _Surface) -> F:
    """``(..., 6, 2)``: the Gauss frame's body twist per unit α̇.

    ``(v, ω) = (Mα̇, 0, −(KMα̇)_y, (KMα̇)_x, TMα̇)``.
    """
    KM = s.K @ s.M
    out = np.zeros(s.M.shape[:-2] + (6, 2))
    out[..., 0:2, :] = s.M
    out[..., 3, :], out[..., 4, :] = -KM[..., 1, :], KM[..., 0, :]
    out[..., 5, :] = (s.T[..., None, :] @ s.M)[..., 0, :]
    return out


# ---------------------------------------------------------------------------- matrices
def grasp_matrices(P: PaperGrasp, theta: F, g_po: F, eta: F) -> tuple[F, F, F, F]:
    """J_oc, J_f (eq. 10), G and J_h (eq. 12) at a state (or a batch of states).

    Args:
        P: the grasp's constants.
        theta: ``(..., n)`` joint angles.
        g_po: ``(..., 4, 4)`` the object in the palm.
        eta: ``(..., m, 5)`` contact coordinates.

    Returns:
        ``J_oc (..., 6m, 6 + CDOF)``, ``J_f (..., 6m, n)``, ``G (..., 6, W)``,
        ``J_h (..., W, n)``.
    """
    batch, m, n = theta.shape[:-1], P.m, P.n
    g_pl, J_link = link_kinematics(P, theta)
    g_lo = _inv(g_pl) @ g_po[..., None, :, :]
    # Both surfaces of every contact in one evaluation: (..., 2m) charts, then split.
    both = _ellipsoid(np.concatenate([P.object_axes, P.finger_axes]),
                      np.concatenate([eta[..., 0:2], eta[..., 2:4]], axis=-2))
    lead = (slice(None),) * len(batch)
    so = _Surface(*(x[lead + (slice(0, m),)] for x in both))
    sf = _Surface(*(x[lead + (slice(m, 2 * m),)] for x in both))
    c, s = np.cos(eta[..., 4]), np.sin(eta[..., 4])
    Rpsi = np.stack([np.stack([c, -s], -1), np.stack([-s, -c], -1)], -2)  # (..., m, 2, 2)
    g_cfco = np.zeros(batch + (m, 4, 4))
    g_cfco[..., :2, :2], g_cfco[..., 2, 2], g_cfco[..., 3, 3] = Rpsi, -1.0, 1.0
    g_oco = _pose(so.frame, so.point)
    Ad_oco = _adjoint(g_oco)
    # J_c (eq. 4): V^b_fo per unit η̇, in the object frame.
    J_c = np.concatenate([-Ad_oco @ _frame_velocities(so),
                          _adjoint(g_oco @ g_cfco) @ _frame_velocities(sf),
                          Ad_oco[..., :, 5:6]], axis=-1)
    J_c = _adjoint(P.g_obj_surface) @ J_c
    # Pure rolling (eq. 2): η̇ = [I; M_f⁻¹ R_ψ M_o; (T_f R_ψ + T_o) M_o] α̇_o.
    roll = np.concatenate([np.broadcast_to(np.eye(2), batch + (m, 2, 2)),
                           np.linalg.solve(sf.M, Rpsi @ so.M),
                           (sf.T[..., None, :] @ Rpsi + so.T[..., None, :]) @ so.M], axis=-2)
    Ad_lo = _adjoint(g_lo)
    g_lc = P.g_link_surface @ _pose(sf.frame, sf.point)  # the contact frame C_f in the link
    Ad_co = _adjoint(_inv(g_lc) @ g_lo)
    Ad_cl = _adjoint(_inv(g_lc))
    W = sum(len(r) for r in P.wrench_rows)
    J_oc = np.zeros(batch + (6 * m, 6 + P.cdof))
    J_f = np.zeros(batch + (6 * m, n))
    G = np.zeros(batch + (6, W))
    J_h = np.zeros(batch + (W, n))
    col, row = 6, 0
    for i in range(m):
        r6 = slice(6 * i, 6 * i + 6)
        f0, f1 = P.columns[i]
        ki = f1 - f0
        J_oc[..., r6, :6] = Ad_lo[..., i, :, :]
        J_gc = _model_jacobian(P.models[i], roll[..., i, :, :])
        d = J_gc.shape[-1]
        J_oc[..., r6, col:col + d] = -Ad_lo[..., i, :, :] @ J_c[..., i, :, :] @ J_gc
        col += d
        J_f[..., r6, f0:f1] = J_link[..., i, :, :ki]
        H = P.wrench_rows[i]
        G[..., :, row:row + len(H)] = np.swapaxes(Ad_co[..., i, H, :], -1, -2)
        J_h[..., row:row + len(H), f0:f1] = Ad_cl[..., i, H, :] @ J_link[..., i, :, :ki]
        row += len(H)
    return J_oc, J_f, G, J_h


def _model_jacobian(kind: str, roll: F) -> F:
    """J_gc ``(..., 5, d)`` of a model from the pure-rolling columns ``roll (..., 5, 2)``."""
    lead = roll.shape[:-2]
    if kind == "pure_rolling":
        return roll
    if kind == "rolling":
        spin = np.zeros(lead + (5, 1))
        spin[..., 4, 0] = 1.0
        return np.concatenate([roll, spin], axis=-1)
    if kind == "identity":
        return np.broadcast_to(np.eye(5), lead + (5, 5))
    return np.zeros(lead + (5, 0))


# ---------------------------------------------------------------------------- (a)
def per_config_matrices(P: PaperGrasp, theta: F, g_po: F, eta: F) -> tuple[F, F, F, F]:
    """(a)'s matrices for one state (:func:`grasp_matrices` on ``(n,)``, ``(4, 4)``, ``(m, 5)``)."""
    return grasp_matrices(P, theta, g_po, eta)


def _rcond(s: F, tol: float) -> float:
    """The cutoff relative to σ₁ (``null_space``, ``pinv``) that drops exactly the σ ≤ tol."""
    return tol / s[0] if s.size and s[0] > 0 else 1.0


def per_config_pipeline(P: PaperGrasp, theta: F, g_po: F, eta: F, V_tilde: F,
                        theta_dot: F) -> PaperResult:
    """(a): the whole pipeline for one state, the obvious way (module docstring)."""
    J_oc, J_f, G, J_h = grasp_matrices(P, theta, g_po, eta)
    c = J_oc.shape[1]
    s_f: F = np.linalg.svd(J_f, compute_uv=False).astype(np.float64, copy=False)
    tol_f = RANK_RTOL * max(float(s_f[0]), 1.0)
    rank_f = int(np.sum(s_f > tol_f))
    s_oc: F = np.linalg.svd(J_oc, compute_uv=False).astype(np.float64, copy=False)
    n_oc, n_f = float(s_oc[0]), float(s_f[0])
    tol_oc = RANK_RTOL * max(n_oc, 1.0)
    rank_oc = int(np.sum(s_oc > tol_oc))
    # 4.1: U₂ (left null space of J_f) and ‖U₂ᵀ J_oc‖₂.
    U2 = scipy.linalg.null_space(J_f.T, rcond=_rcond(s_f, tol_f))
    res = float(np.linalg.norm(U2.T @ J_oc, 2)) if U2.shape[1] else 0.0
    thr = RANK_RTOL * max(n_oc, 1.0)
    # 4.2: and R(J_f) ⊆ R(J_oc) from W₂ (left null space of J_oc).
    W2 = scipy.linalg.null_space(J_oc.T, rcond=_rcond(s_oc, tol_oc))
    resB = float(np.linalg.norm(W2.T @ J_f, 2)) if W2.shape[1] else 0.0
    # Inverse (eq. 19) and forward (eq. 23) by pseudo-inverses at the rank tolerances.
    b = J_oc @ V_tilde
    th = np.linalg.pinv(J_f, _rcond(s_f, tol_f)) @ b
    res_i = float(np.linalg.norm(b - J_f @ th))
    thr_i = FEASIBILITY_RTOL * max(n_oc * float(np.linalg.norm(V_tilde)), EPS)
    bf = J_f @ theta_dot
    Vf = np.linalg.pinv(J_oc, _rcond(s_oc, tol_oc)) @ bf
    r = bf - J_oc @ Vf
    res_f = float(np.linalg.norm(r))
    thr_f = FEASIBILITY_RTOL * max(n_f * float(np.linalg.norm(theta_dot)), EPS)
    z = np.asarray  # the scalars as 0-d arrays, the shape of one state's batch axes
    return PaperResult(
        J_oc, J_f, G, J_h, z(res <= thr), z(res), z(thr), z(rank_f), s_f, z(rank_oc == c),
        z(rank_oc), z(s_oc[c - 1] if rank_oc == c else 0.0), z(tol_oc),
        z(resB <= RANK_RTOL * max(n_f, 1.0)), th, z(res_i <= thr_i), z(res_i), Vf,
        z(res_f <= thr_f), z(res_f), np.linalg.norm(r.reshape(P.m, 6), axis=-1))


# ---------------------------------------------------------------------------- (c)
def _mv(A: F, x: F) -> F:
    return (A @ x[..., None])[..., 0]


def batched_pipeline(P: PaperGrasp, theta: F, g_po: F, eta: F, V_tilde: F,
                     theta_dot: F) -> PaperResult:
    """(c): the whole pipeline for a batch ``(B, …)`` at once, each SVD reused (module docstring).

    Args:
        P: the grasp's constants.
        theta: ``(B, n)`` joint angles.
        g_po: ``(B, 4, 4)`` object poses.
        eta: ``(B, m, 5)`` contact coordinates.
        V_tilde: ``(B, 6 + CDOF)`` Ṽ_oc for the inverse solve.
        theta_dot: ``(B, n)`` joint velocities for the forward solve.
    """
    J_oc, J_f, G, J_h = grasp_matrices(P, theta, g_po, eta)
    c = J_oc.shape[-1]
    Uf, sf, Vtf = np.linalg.svd(J_f, full_matrices=False)
    Uo, so, Vto = np.linalg.svd(J_oc, full_matrices=False)
    n_f, n_oc = sf[..., 0], so[..., 0]
    tol_f, tol_oc = RANK_RTOL * np.maximum(n_f, 1.0), RANK_RTOL * np.maximum(n_oc, 1.0)
    kf, ko = sf > tol_f[..., None], so > tol_oc[..., None]
    U1, W1 = Uf * kf[..., None, :], Uo * ko[..., None, :]
    T = np.swapaxes
    res = np.linalg.norm(J_oc - U1 @ (T(U1, -1, -2) @ J_oc), 2, axis=(-2, -1))
    resB = np.linalg.norm(J_f - W1 @ (T(W1, -1, -2) @ J_f), 2, axis=(-2, -1))
    inv_f = np.where(kf, 1.0 / np.where(kf, sf, 1.0), 0.0)
    inv_o = np.where(ko, 1.0 / np.where(ko, so, 1.0), 0.0)
    b = _mv(J_oc, V_tilde)
    th = _mv(T(Vtf, -1, -2), inv_f * _mv(T(Uf, -1, -2), b))
    res_i = np.linalg.norm(b - _mv(J_f, th), axis=-1)
    thr_i = FEASIBILITY_RTOL * np.maximum(n_oc * np.linalg.norm(V_tilde, axis=-1), EPS)
    bf = _mv(J_f, theta_dot)
    Vf = _mv(T(Vto, -1, -2), inv_o * _mv(T(Uo, -1, -2), bf))
    r = bf - _mv(J_oc, Vf)
    res_f = np.linalg.norm(r, axis=-1)
    thr_f = FEASIBILITY_RTOL * np.maximum(n_f * np.linalg.norm(theta_dot, axis=-1), EPS)
    rank_oc = np.sum(ko, axis=-1)
    thr = RANK_RTOL * np.maximum(n_oc, 1.0)
    return PaperResult(
        J_oc, J_f, G, J_h, res <= thr, res, thr, np.sum(kf, axis=-1), sf, rank_oc == c,
        rank_oc, np.where(rank_oc == c, so[..., c - 1], 0.0), tol_oc,
        resB <= RANK_RTOL * np.maximum(n_f, 1.0), th, res_i <= thr_i, res_i, Vf,
        res_f <= thr_f, res_f, np.linalg.norm(r.reshape(r.shape[:-1] + (P.m, 6)), axis=-1))
