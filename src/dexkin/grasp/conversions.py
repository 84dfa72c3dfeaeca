"""G and J_h in the axes and orders other grasp tools use (SynGrasp, GraspIt!).

dexkin's G and J_h (eq. 12) are in the paper's frames: the object wrench (force, torque) in the
object frame O, each contact's wrench components in its contact frame C_f (z into the object),
contacts one after the other.  Tools such as SynGrasp instead use world (palm) axes: the object
wrench in palm axes at the object origin, contact forces in palm axes, and a *blockwise* order
with the force components of all contacts first and then all torque components.

:func:`to_palm_axes` re-expresses both sides: ``G_palm = W G T`` and ``J_h,palm = Tᵀ J_h`` with
``W = blockdiag(R_po, R_po)`` and ``T = blockdiag(T_i)``, where ``T_i`` rotates the contact's
force components into palm axes when the model transmits all three of them (otherwise the
single normal component is kept as a scalar along the normal), and likewise the torque
components.  Then ``G_palmᵀ V = J_h,palm θ̇`` holds with ``V = W V^b_po`` (the object's twist:
velocity of its origin and angular velocity, both in palm axes).  For point contacts with
friction this is SynGrasp's ``G = [[I, I, …], [S(c₁ − o), S(c₂ − o), …]]``.
:func:`to_blockwise` applies the force-first permutation.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from dexkin._validation import as_matrix
from dexkin.exceptions import ShapeError
from dexkin.grasp.grasp import GraspKinematics

__all__ = ["PalmAxes", "to_blockwise", "to_palm_axes"]

F = NDArray[np.float64]

#: The component kinds of :attr:`PalmAxes.kinds`: force, torque.
_KINDS: tuple[str, ...] = ("f", "t")


class PalmAxes(NamedTuple):
    """G and J_h in palm axes (see module doc).

    Attributes:
        G: ``(..., 6, Σk)``.
        J_h: ``(..., Σk, n)``.
        W: ``(..., 6, 6)`` blockdiag(R_po, R_po), object twist/wrench from O axes to palm axes.
        T: ``(..., Σk, Σk)`` contact components from palm axes to contact-frame axes.
        kinds: per wrench column, ``"f"`` (force) or ``"t"`` (torque).
    """

    G: F
    J_h: F
    W: F
    T: F
    kinds: tuple[str, ...]


def to_palm_axes(kin: GraspKinematics) -> PalmAxes:
    """G and J_h with the object wrench and the contact wrenches in palm axes."""
    grasp = kin.grasp
    batch = kin.state.batch_shape
    R_po = kin.state.object_pose[..., :3, :3]
    W = np.zeros(batch + (6, 6))
    W[..., :3, :3] = R_po
    W[..., 3:, 3:] = R_po
    k_tot = sum(grasp.wrench_dims)
    T = np.zeros(batch + (k_tot, k_tot))
    kinds: list[str] = []
    row = 0
    for k, c in enumerate(grasp.contacts):
        H = c.model.constraint_matrix()
        comps = [int(np.argmax(h)) for h in H]  # indices into (fx, fy, fz, tx, ty, tz)
        R_pc = kin.g_palm_contact[..., k, :3, :3]
        for group in ((0, 1, 2), (3, 4, 5)):
            idx = [i for i, comp in enumerate(comps) if comp in group]
            sl = [row + i for i in idx]
            if len(idx) == 3:
                T[..., sl[0]:sl[-1] + 1, sl[0]:sl[-1] + 1] = np.swapaxes(R_pc, -1, -2)
            else:
                for s in sl:
                    T[..., s, s] = 1.0
        kinds.extend("f" if comp < 3 else "t" for comp in comps)
        row += len(comps)
    G = W @ kin.G @ T
    J_h = np.swapaxes(T, -1, -2) @ kin.J_h
    return PalmAxes(G, J_h, W, T, tuple(kinds))


def to_blockwise(G: F | PalmAxes, J_h: F | None = None, kinds: Sequence[str] | None = None,
                 ) -> tuple[F, F, NDArray[np.int64]]:
    """Reorder contact wrench components force-first (SynGrasp's blockwise order).

    Call it with the :class:`PalmAxes` of :func:`to_palm_axes` (``to_blockwise(palm)``) or with
    ``(G, J_h, kinds)``.

    Args:
        G: ``(..., 6, Σk)`` grasp matrix, or a :class:`PalmAxes` (then give nothing else).
        J_h: ``(..., Σk, n)`` hand Jacobian.
        kinds: one ``"f"`` (force) or ``"t"`` (torque) per wrench column (``PalmAxes.kinds``;
            not contact model names).

    Returns:
        (G with permuted columns, J_h with permuted rows, the permutation: new position i holds
        old component ``perm[i]``).

    Raises:
        ShapeError: kinds with entries other than ``"f"``/``"t"`` or a length other than the
            number of wrench columns, or G and J_h whose wrench dimensions differ.
    """
    if isinstance(G, PalmAxes):
        if J_h is not None or kinds is not None:
            raise ShapeError("to_blockwise: give a PalmAxes alone, or (G, J_h, kinds)")
        palm = G
        G, J_h, kinds = palm.G, palm.J_h, palm.kinds
    if J_h is None or kinds is None:
        raise ShapeError("to_blockwise needs (G, J_h, kinds) or a PalmAxes")
    Gm = as_matrix(G, "G")
    Jm = as_matrix(J_h, "J_h")
    if Gm.ndim < 2 or Gm.shape[-2] != 6:
        raise ShapeError(f"G must have shape (..., 6, k); got shape {Gm.shape}")
    n_cols = Gm.shape[-1]
    if Jm.ndim < 2 or Jm.shape[-2] != n_cols:
        raise ShapeError(f"J_h must have shape (..., k, n) with k = {n_cols} (G has {n_cols} "
                         f"columns); got shape {Jm.shape}")
    if isinstance(kinds, str) or not isinstance(kinds, Sequence):
        raise ShapeError(f"kinds must be a sequence with one 'f' or 't' per wrench column "
                         f"(PalmAxes.kinds); got {kinds!r}")
    bad = [kd for kd in kinds if kd not in _KINDS]
    if bad:
        raise ShapeError(f"kinds must hold one of {list(_KINDS)} per wrench column "
                         f"('f' or 't', as in PalmAxes.kinds; not contact model names); got "
                         f"{bad[0]!r} in {tuple(kinds)!r}")
    if len(kinds) != n_cols:
        raise ShapeError(f"kinds has {len(kinds)} entries; G has {n_cols} wrench columns")
    perm = np.array([i for i, kd in enumerate(kinds) if kd == "f"]
                    + [i for i, kd in enumerate(kinds) if kd == "t"], dtype=np.int64)
    return Gm[..., :, perm], Jm[..., perm, :], perm
