"""Lean batched SE(3) helpers on split (R, p) arrays, without validation.

Internal to :mod:`dexkin.fast`: every function takes rotations ``(..., 3, 3)`` and translations
``(..., 3)`` separately (no 4×4 homogeneous matrices in the hot path) and trusts its input.
They compute the same quantities as :mod:`dexkin.lie.se3` (conventions §1–2), which validates.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from dexkin._validation import cross

F = NDArray[np.float64]


def hat3(w: F) -> F:
    """``ŵ (..., 3, 3)`` of ``w (..., 3)``."""
    out = np.zeros(w.shape + (3,))
    out[..., 0, 1] = -w[..., 2]
    out[..., 0, 2] = w[..., 1]
    out[..., 1, 0] = w[..., 2]
    out[..., 1, 2] = -w[..., 0]
    out[..., 2, 0] = -w[..., 1]
    out[..., 2, 1] = w[..., 0]
    return out


def mv(R: F, p: F) -> F:
    """``R p`` for stacks ``(..., 3, 3)``, ``(..., 3)``."""
    return np.matmul(R, p[..., None])[..., 0]


def mtv(R: F, p: F) -> F:
    """``Rᵀ p``."""
    return np.matmul(np.swapaxes(R, -1, -2), p[..., None])[..., 0]


def screw_exp(screws: F, theta: F) -> tuple[F, F]:
    """``exp(ξ θ)`` for unit- or zero-ω screws: ``(..., 6), (...) -> R (..., 3, 3), p (..., 3)``.

    Revolute (``‖ω‖ = 1``): Rodrigues, ``p = (I − R)(ω × v) + ω ωᵀ v θ``; prismatic (ω = 0):
    ``R = I``, ``p = v θ``; a zero screw (padding) gives the identity.
    """
    v, w = screws[..., :3], screws[..., 3:]
    ww = np.sum(w * w, axis=-1)
    s, c = np.sin(theta), np.cos(theta)
    W = hat3(w)
    W2 = np.matmul(W, W)
    R = np.eye(3) + s[..., None, None] * W + (1.0 - c)[..., None, None] * W2
    wxv = cross(w, v)
    p = (wxv - mv(R, wxv) + w * (np.sum(w * v, axis=-1) * theta)[..., None]
         + v * ((1.0 - ww) * theta)[..., None])
    return R, p


def adjoint(R: F, p: F) -> F:
    """``Ad_g (..., 6, 6) = [[R, p̂R], [0, R]]``."""
    out = np.zeros(R.shape[:-2] + (6, 6))
    out[..., :3, :3] = R
    out[..., 3:, 3:] = R
    out[..., :3, 3:] = np.matmul(hat3(p), R)
    return out


def adjoint_inv(R: F, p: F) -> F:
    """``Ad_{g⁻¹} (..., 6, 6) = [[Rᵀ, −Rᵀp̂], [0, Rᵀ]]``."""
    Rt = np.swapaxes(R, -1, -2)
    out = np.zeros(R.shape[:-2] + (6, 6))
    out[..., :3, :3] = Rt
    out[..., 3:, 3:] = Rt
    out[..., :3, 3:] = -np.matmul(Rt, hat3(p))
    return out


def inverse(R: F, p: F) -> tuple[F, F]:
    """``g⁻¹ = (Rᵀ, −Rᵀp)``."""
    Rt = np.swapaxes(R, -1, -2)
    return Rt, -mv(Rt, p)


def compose(R1: F, p1: F, R2: F, p2: F) -> tuple[F, F]:
    """``g1 g2``."""
    return np.matmul(R1, R2), mv(R1, p2) + p1


def homogeneous(R: F, p: F) -> F:
    """``(..., 4, 4)`` from (R, p)."""
    out = np.zeros(R.shape[:-2] + (4, 4))
    out[..., :3, :3] = R
    out[..., :3, 3] = p
    out[..., 3, 3] = 1.0
    return out
