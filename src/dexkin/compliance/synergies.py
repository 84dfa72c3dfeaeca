"""Manipulability of a synergy-actuated compliant hand, and SynGrasp's quality indices.

Kinematic manipulability (Prattichizzo, Malvezzi, Gabiccini & Bicchi, RAS 2012; SynGrasp's
``SGkinManipulability``): over the rigid-body motions Γ (reference motions Δz_r that move the
object without changing contact forces) the generalized eigenproblem
``(Γ_uᵀ W_u Γ_u) v = λ (Γ_zᵀ W_z Γ_z) v``: λ are the squared semi-axes of the ellipsoid of object
motions ``{Δu : ‖Δz_r‖_{W_z} ≤ 1}``.

Force manipulability (SynGrasp's ``SGforceManipulability``, the same pencil on (Δw, Δσ)): over
the solutions with the reference held (Δz_r = 0) and an external wrench Δw,
``(Γ_wᵀ W_w Γ_w) v = λ (Γ_σᵀ W_σ Γ_σ) v``: λ are the squared semi-axes of ``{Δw : ‖Δσ‖_{W_σ} ≤ 1}``,
on the wrenches that change the synergy forces (those that do not — ``dim_unloaded`` of them —
are balanced by the joint and contact springs alone).

Quality indices (SynGrasp's ``SGminSVG``, ``SGgraspIsotropyIndex``, ``SGdistSingularConfiguration``,
``SGunifTransf``, ``SGmanipEllipsoidVolume``) on ``H_O = (G Gᵀ)⁻¹ G J`` (or J S).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import RANK_RTOL
from dexkin._validation import as_float_array, as_matrix, guard_numerics
from dexkin.analysis.linalg import basis
from dexkin.compliance.quasistatic import quasistatic_maps, rigid_body_motions
from dexkin.compliance.stiffness import StiffnessModel
from dexkin.exceptions import ArgumentError, ShapeError

__all__ = [
    "Manipulability",
    "QualityIndices",
    "force_manipulability",
    "kinematic_manipulability",
    "quality_indices",
]

F = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Manipulability:
    """A manipulability ellipsoid: eigenvalues descending, zero-padded across a batch.

    Attributes:
        eigenvalues: ``(..., w)`` λ, the squared semi-axes (descending; zeros pad).
        dim: ``(...)`` how many eigenvalues each item has.
        axes: ``(..., 6, w)`` the semi-axes in object space (Δu or Δw; ‖axis‖²_W = λ).
        inputs: ``(..., k, w)`` the inputs producing them (Δz_r or Δσ; unit W-norm).
        dim_unloaded: ``(...)`` (force ellipsoid) wrenches balanced with Δσ = 0; 0 otherwise.
    """

    eigenvalues: F
    dim: NDArray[np.int64]
    axes: F
    inputs: F
    dim_unloaded: NDArray[np.int64]


def _weight(W: ArrayLike | None, k: int, name: str) -> F:
    if W is None:
        return np.eye(k)
    a = np.array(as_float_array(W, (k, k), name, batch=False))
    if not np.allclose(a, a.T) or np.linalg.eigvalsh(a)[0] <= 0:
        raise ArgumentError(f"{name} must be symmetric positive definite; got {a.tolist()}")
    return a


def _pencil(out: F, inp: F, Wo: F, Wi: F) -> tuple[F, F, F]:
    """Eigen-decomposition of (outᵀ Wo out, inpᵀ Wi inp) for one item (inp of full column rank)."""
    if out.shape[1] == 0:
        return np.zeros(0), out, inp
    A = out.T @ Wo @ out
    B = inp.T @ Wi @ inp
    lam, V = scipy.linalg.eigh(0.5 * (A + A.T), 0.5 * (B + B.T))
    order = np.argsort(lam)[::-1]
    lam, V = np.maximum(lam[order], 0.0), V[:, order]
    return lam, out @ V, inp @ V


def _stack(items: list[tuple[F, F, F]], batch: tuple[int, ...], ro: int, ri: int,
           unloaded: list[int]) -> Manipulability:
    w = max((it[0].shape[0] for it in items), default=0)
    lam = np.zeros((len(items), w))
    ax = np.zeros((len(items), ro, w))
    ins = np.zeros((len(items), ri, w))
    for i, (lv, a, b) in enumerate(items):
        k = lv.shape[0]
        lam[i, :k], ax[i, :, :k], ins[i, :, :k] = lv, a, b
    dims = np.array([it[0].shape[0] for it in items], dtype=np.int64).reshape(batch)
    return Manipulability(lam.reshape(batch + (w,)), dims, ax.reshape(batch + (ro, w)),
                          ins.reshape(batch + (ri, w)),
                          np.array(unloaded, dtype=np.int64).reshape(batch))


@guard_numerics
def kinematic_manipulability(G: ArrayLike, J: ArrayLike, model: StiffnessModel, *,
                             W_u: ArrayLike | None = None, W_z: ArrayLike | None = None,
                             tol: float | None = None) -> Manipulability:
    """Kinematic manipulability ellipsoid of the synergy-actuated hand (SGkinManipulability).

    Args:
        G: ``(..., 6, c)`` grasp map.
        J: ``(..., c, n)`` hand Jacobian.
        model: the springs.
        W_u: ``(6, 6)`` metric of object motions (default I).
        W_z: ``(n_z, n_z)`` metric of synergy references (default I).
        tol: rank tolerance of the rigid-body motions.
    """
    rb = rigid_body_motions(G, J, model, tol=tol)
    Wu, Wz = _weight(W_u, 6, "W_u"), _weight(W_z, model.n_z, "W_z")
    batch = rb.dim.shape
    nb = int(np.prod(batch, dtype=np.int64))
    Z = rb.reference.reshape((nb,) + rb.reference.shape[-2:])
    U = rb.object.reshape((nb,) + rb.object.shape[-2:])
    d = rb.dim.reshape(nb)
    items = [_pencil(U[i][:, :d[i]], Z[i][:, :d[i]], Wu, Wz) for i in range(len(d))]
    return _stack(items, batch, 6, model.n_z, [0] * len(d))


@guard_numerics
def force_manipulability(G: ArrayLike, J: ArrayLike, model: StiffnessModel, *,
                         W_w: ArrayLike | None = None, W_s: ArrayLike | None = None,
                         tol: float | None = None) -> Manipulability:
    """Force manipulability ellipsoid: wrenches per unit synergy-force change (Δz_r = 0).

    Args:
        G: ``(..., 6, c)`` grasp map.
        J: ``(..., c, n)`` hand Jacobian.
        model: the springs.
        W_w: ``(6, 6)`` metric of wrenches (default I).
        W_s: ``(n_z, n_z)`` metric of synergy forces (default I).
        tol: rank tolerance of the map Δw ↦ Δσ (default RANK_RTOL-relative).
    """
    maps = quasistatic_maps(G, J, model)
    Ww, Ws = _weight(W_w, 6, "W_w"), _weight(W_s, model.n_z, "W_s")
    Sig = maps.wrench.sigma
    batch = Sig.shape[:-2]
    flat = Sig.reshape((int(np.prod(batch, dtype=np.int64)),) + Sig.shape[-2:])
    items, unloaded = [], []
    for M in flat:
        R = basis(M.T, tol, "range")  # wrenches that change Δσ (orthogonal to those that don't)
        unloaded.append(6 - R.shape[1])
        items.append(_pencil(R, M @ R, Ww, Ws))
    return _stack(items, batch, 6, model.n_z, unloaded)


@dataclass(frozen=True, eq=False)
class QualityIndices:
    """SynGrasp's quality indices, each ``(...)``; H_O = (G Gᵀ)⁻¹ G J (J S with synergies).

    Attributes:
        min_singular_value: σ_min(G) (SGminSVG).
        isotropy: σ_min(G) / σ_max(G) (SGgraspIsotropyIndex).
        distance_to_singular: σ_min(H_O) (SGdistSingularConfiguration).
        uniformity: σ_max(H_O) / σ_min(H_O) (SGunifTransf); ``inf`` where ``singular``.
        ellipsoid_volume: ∏ σ_i(H_O) = √det(H_O H_Oᵀ) (SGmanipEllipsoidVolume).
        singular: where σ_min(H_O) ≤ RANK_RTOL · max(σ_max, 1).
        singular_values: ``(..., min(6, k))`` of H_O, descending (k its columns).
    """

    min_singular_value: F
    isotropy: F
    distance_to_singular: F
    uniformity: F
    ellipsoid_volume: F
    singular: NDArray[np.bool_]
    singular_values: F


def quality_indices(G: ArrayLike, J: ArrayLike, S: ArrayLike | None = None, *,
                    rtol: float = RANK_RTOL) -> QualityIndices:
    """The quality indices on J, or on J S when a synergy matrix is given.

    With fewer than 6 columns (k = n, or n_z with synergies) SynGrasp's indices of H_O H_Oᵀ are
    0 (and ∞); dexkin takes the k singular values of H_O instead (the ellipsoid in its range).

    Raises:
        ArgumentError: G not of rank 6 (G Gᵀ singular), naming the batch index.
    """
    g = as_matrix(G, "G")
    if g.ndim < 2 or g.shape[-2] != 6:
        raise ShapeError(f"G must have shape (..., 6, c); got shape {g.shape}")
    if g.shape[-1] < 6:
        raise ArgumentError(f"G must have rank 6; it has only {g.shape[-1]} columns")
    j = as_float_array(J, (g.shape[-1], np.shape(J)[-1] if np.ndim(J) else 0), "J")
    if S is not None:
        s = as_float_array(S, (j.shape[-1], np.shape(S)[-1] if np.ndim(S) else 0), "S")
        j = j @ s
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        try:
            sg = np.linalg.svd(g, compute_uv=False)
            bad = sg[..., -1] <= rtol * np.maximum(sg[..., 0], 1.0)
            if np.any(bad):
                idx = tuple(int(i) for i in np.argwhere(np.atleast_1d(bad))[0]) if bad.ndim else ()
                raise ArgumentError(f"G must have rank 6: σ(G) = {np.atleast_2d(sg)[idx[:1] or 0]}"
                                    f" at batch index {idx}")
            H = np.linalg.solve(g @ np.swapaxes(g, -1, -2), g @ j)
            sh = np.linalg.svd(H, compute_uv=False)
            vol = np.prod(sh, axis=-1)
        except FloatingPointError as exc:
            raise ShapeError(f"quality_indices: {exc} — an input is out of the range double "
                             "precision can handle") from None
    if not (np.isfinite(sg).all() and np.isfinite(sh).all() and np.isfinite(vol).all()):
        raise ShapeError("quality_indices: an input is out of the range double precision can "
                         "handle")
    if sh.shape[-1] == 0:
        raise ArgumentError("J (J S) has no columns")
    smin, smax = sh[..., -1], sh[..., 0]
    singular = smin <= rtol * np.maximum(smax, 1.0)
    with np.errstate(divide="ignore"):
        unif = np.where(singular, np.inf, smax / np.where(singular, 1.0, smin))
    return QualityIndices(np.asarray(sg[..., -1], dtype=np.float64),
                          np.asarray(sg[..., -1] / sg[..., 0], dtype=np.float64),
                          np.asarray(smin, dtype=np.float64), unif,
                          np.asarray(vol, dtype=np.float64), singular,
                          np.asarray(sh, dtype=np.float64))
