"""The stiffness model of a compliant, synergy-actuated hand and the grasp stiffness.

The model (Malvezzi & Prattichizzo, ICRA 2014; SynGrasp's ``SGgraspStiffness``): springs in
series at the contacts (K_s), the joints (K_q, about θ_r = S z) and the synergies (K_z), so
the contact-space compliance is ``C = K_s⁻¹ + J K_q⁻¹ Jᵀ + J S K_z⁻¹ Sᵀ Jᵀ`` and the object
stiffness ``K = G C⁻¹ Gᵀ`` (6 × 6, object frame at its origin: (v, ω) ↔ (f, m)).  J is dexkin's
hand Jacobian J_h and G its grasp map (docs/conventions.md §9): their rows are the wrench
components each contact transmits, in its contact frame C_f (z into the object), ordered like
V_c.  The geometric terms (the change of G and J under load) are not included.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import RANK_RTOL
from dexkin._validation import as_float_array, as_matrix, as_strict_int, guard_numerics
from dexkin.exceptions import ArgumentError, ShapeError

__all__ = [
    "StiffnessModel",
    "contact_rows",
    "contact_stiffness",
    "equivalent_contact_stiffness",
    "joint_stiffness",
    "object_stiffness",
]

F = NDArray[np.float64]


def contact_rows(grasp: object) -> tuple[tuple[int, ...], ...]:
    """The V_c components (0–2: v_x, v_y, v_z; 3–5: ω_x, ω_y, ω_z) of each contact's rows of G.

    Args:
        grasp: a :class:`dexkin.grasp.Grasp` (or anything with ``contacts`` whose ``model`` has
            ``constraint_matrix()``).

    Returns:
        One tuple per contact, in the order of the columns of G and the rows of J_h:
        ``(0, 1, 2)`` for a hard finger (``rolling``), ``(0, 1, 2, 5)`` for a soft finger
        (``pure_rolling``), ``(2,)`` for a frictionless contact.
    """
    contacts = getattr(grasp, "contacts", None)
    if contacts is None:
        raise ArgumentError(f"contact_rows takes a Grasp; got {type(grasp).__name__}")
    return tuple(tuple(int(i) for i in np.flatnonzero(c.model.constraint_matrix().any(axis=0)))
                 for c in contacts)


def _rows(rows: Sequence[Sequence[int]]) -> list[tuple[int, ...]]:
    out = []
    for i, r in enumerate(rows):
        t = tuple(int(j) for j in r)
        if not t or len(set(t)) != len(t) or any(j < 0 or j > 5 for j in t) or list(t) != sorted(t):
            raise ArgumentError(f"rows[{i}] must be increasing V_c indices in 0..5; got {r!r}")
        out.append(t)
    if not out:
        raise ArgumentError("contact_stiffness needs at least one contact; got no rows")
    return out


@guard_numerics
def contact_stiffness(rows: Sequence[Sequence[int]], k: ArrayLike | Sequence[ArrayLike],
                      torsional: ArrayLike | Sequence[ArrayLike] | None = None) -> F:
    """The contact stiffness K_s ``(Σk_i, Σk_i)``: block diagonal, one block per contact.

    Args:
        rows: per contact, the V_c components of its rows (:func:`contact_rows`).
        k: per contact a number (``k·I`` on its translational rows, indices 0–2) or the
            contact-frame diagonal: 3 numbers (translational; rotational rows from
            ``torsional``) or 6 (all of V_c's components; those of its rows are used).  One
            number or one diagonal for all contacts is broadcast.
        torsional: per contact (or one for all) the stiffness of its rotational rows (3–5:
            the torsional row ω_z of a soft finger), a number or 3 numbers; needed exactly when
            a contact has rotational rows and its ``k`` has not 6 entries.

    Returns:
        The SPD matrix K_s (force/length on translational rows, torque/rad on rotational ones).

    Raises:
        ArgumentError: rows out of 0..5, a count of ``k`` that is not one or one per contact,
            a stiffness that is not positive, or rotational rows without a torsional stiffness.
    """
    rr = _rows(rows)
    m = len(rr)

    def per_contact(x: ArrayLike | Sequence[ArrayLike] | None, name: str) -> list[F | None]:
        if x is None:
            if name == "k":
                raise ArgumentError("k (the contact stiffness) is required; got None")
            return [None] * m
        if isinstance(x, np.ndarray):
            x = as_float_array(x, x.shape[-1:], name) if x.ndim else as_float_array(x, (), name)
        if not isinstance(x, (list, tuple)) and np.ndim(x) == 0:  # type: ignore[arg-type]
            items = [as_float_array(x, (), name)] * m  # type: ignore[arg-type]
        else:
            seq = list(x)  # type: ignore[arg-type]
            if len(seq) != m:
                raise ShapeError(f"{name} must be one number or one entry per contact ({m}); "
                                 f"got {len(seq)} entries")
            items = [as_float_array(v, np.shape(v), f"{name}[{i}]", batch=False)
                     for i, v in enumerate(seq)]
        for i, v in enumerate(items):
            if v.ndim > 1 or (v.ndim == 1 and v.shape[0] not in (3, 6)):
                raise ShapeError(f"{name}[{i}] must be a number, 3 or 6 numbers; got shape "
                                 f"{v.shape}")
            if np.any(v <= 0):
                raise ArgumentError(f"{name}[{i}] must be positive; got {v.tolist()}")
        return list(items)

    ks = per_contact(k, "k")
    kt = per_contact(torsional, "torsional")
    diag: list[float] = []
    for i, (r, ki, ti) in enumerate(zip(rr, ks, kt, strict=True)):
        full = np.empty(6)
        assert ki is not None
        if np.ndim(ki) == 1 and ki.shape[0] == 6:
            full[:] = ki
        else:
            full[:3] = ki if np.ndim(ki) == 0 else ki[:3]
            if any(j >= 3 for j in r):
                if ti is None:
                    raise ArgumentError(f"contact {i} transmits torques (rows {r}): give its "
                                        "torsional stiffness (torsional=)")
                if np.ndim(ti) == 1 and ti.shape[0] != 3:
                    raise ShapeError(f"torsional[{i}] must be a number or 3 numbers; got "
                                     f"{ti.shape[0]}")
                full[3:] = ti
            else:
                full[3:] = 1.0
        diag.extend(float(full[j]) for j in r)
    return np.diag(np.array(diag))


def _spd(K: F, name: str) -> F:
    """Check a symmetric positive definite matrix and return its inverse (a compliance)."""
    if K.ndim != 2 or K.shape[0] != K.shape[1]:
        raise ShapeError(f"{name} must be a square matrix; got shape {K.shape}")
    if not np.allclose(K, K.T, rtol=1e-12, atol=1e-12 * max(float(np.abs(K).max()), 1.0)):
        raise ArgumentError(f"{name} must be symmetric; got {K.tolist()}")
    w = np.linalg.eigvalsh(K)
    if w.min() <= RANK_RTOL * max(float(w.max()), 1.0):
        raise ArgumentError(f"{name} must be positive definite; its eigenvalues are {w.tolist()}")
    C = np.linalg.inv(K)
    return 0.5 * (C + C.T)


@guard_numerics
def joint_stiffness(k: ArrayLike, n: int) -> F:
    """Joint stiffness K_q ``(n, n)`` from one number, the diagonal ``(n,)`` or the full matrix.

    Raises:
        ShapeError, ArgumentError: a shape that is not (), (n,) or (n, n); not SPD.
    """
    n = as_strict_int(n, "n", low=1)
    a = np.asarray(k)
    if a.ndim == 0:
        K = float(as_float_array(k, (), "k")) * np.eye(n)
    elif a.ndim == 1:
        K = np.diag(as_float_array(k, (n,), "k", batch=False))
    else:
        K = np.array(as_float_array(k, (n, n), "k", batch=False))
    _spd(K, "joint stiffness")
    return K


@dataclass(frozen=True, eq=False)
class StiffnessModel:
    """Springs of a compliant hand: contacts, joints and (optionally) synergies, in series.

    Build with :meth:`build`.  Attributes:
        K_s: ``(c, c)`` contact stiffness (c = Σk_i, the columns of G).
        K_q: ``(n, n)`` joint stiffness.
        S: ``(n, n_z)`` synergy matrix (θ_r = S z); ``I_n`` when the hand has no synergies.
        K_z: ``(n_z, n_z)`` synergy stiffness, or None for rigid synergies (K_z⁻¹ = 0).
        C_s, C_q, C_z: the compliances K_s⁻¹, K_q⁻¹, K_z⁻¹ (C_z = 0 for rigid synergies).
    """

    K_s: F
    K_q: F
    S: F
    K_z: F | None
    C_s: F
    C_q: F
    C_z: F

    @classmethod
    def build(cls, K_s: ArrayLike, K_q: ArrayLike, S: ArrayLike | None = None,
              K_z: ArrayLike | None = None) -> StiffnessModel:
        """Validate and build.  ``K_q`` may be a number or a diagonal (:func:`joint_stiffness`).

        Raises:
            ShapeError, ArgumentError: non-SPD stiffness, or sizes that do not agree.
        """
        Ks = np.array(as_matrix(K_s, "K_s"))
        Cs = _spd(Ks, "K_s")
        if S is None:
            if np.ndim(K_q) < 2:
                raise ArgumentError("without S, give K_q as a matrix (the joint count is not "
                                    "known)")
            n = int(np.shape(K_q)[-1])
            Sm = np.eye(n)
        else:
            Sm = np.array(as_matrix(S, "S"))
            if Sm.ndim != 2:
                raise ShapeError(f"S must be one matrix (n, n_z); got shape {Sm.shape}")
            n = Sm.shape[0]
        Kq = joint_stiffness(K_q, n)
        Cq = _spd(Kq, "K_q")
        nz = Sm.shape[1]
        if K_z is None:
            Kz, Cz = None, np.zeros((nz, nz))
        else:
            Kz = joint_stiffness(K_z, nz)
            Cz = _spd(Kz, "K_z")
        for a in (Ks, Cs, Kq, Cq, Sm, Cz) + (() if Kz is None else (Kz,)):
            a.setflags(write=False)
        return cls(Ks, Kq, Sm, Kz, Cs, Cq, Cz)

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.S.shape[0])

    @property
    def n_z(self) -> int:
        """Number of synergies (columns of S)."""
        return int(self.S.shape[1])

    @property
    def c(self) -> int:
        """Number of contact wrench components (rows of K_s)."""
        return int(self.K_s.shape[0])


def check_grasp(G: ArrayLike, J: ArrayLike, model: StiffnessModel) -> tuple[F, F]:
    """Validate ``G (..., 6, c)`` and ``J (..., c, n)`` against the model; return them."""
    if not isinstance(model, StiffnessModel):
        raise ArgumentError(f"model must be a StiffnessModel; got {type(model).__name__}")
    g = as_float_array(G, (6, model.c), "G")
    j = as_float_array(J, (model.c, model.n), "J")
    try:
        np.broadcast_shapes(g.shape[:-2], j.shape[:-2])
    except ValueError:
        raise ShapeError(f"G and J batch shapes {g.shape[:-2]} and {j.shape[:-2]} do not "
                         "broadcast") from None
    return g, j


def _compliance(j: F, model: StiffnessModel) -> F:
    """``(..., c, c)`` C = K_s⁻¹ + J K_q⁻¹ Jᵀ + J S K_z⁻¹ Sᵀ Jᵀ."""
    JS = j @ model.S
    return model.C_s + j @ model.C_q @ np.swapaxes(j, -1, -2) \
        + JS @ model.C_z @ np.swapaxes(JS, -1, -2)


@guard_numerics
def equivalent_contact_stiffness(J: ArrayLike, model: StiffnessModel) -> F:
    """``(..., c, c)`` K_ceq = (K_s⁻¹ + J K_q⁻¹ Jᵀ + J S K_z⁻¹ Sᵀ Jᵀ)⁻¹ (SGgraspStiffness)."""
    if not isinstance(model, StiffnessModel):
        raise ArgumentError(f"model must be a StiffnessModel; got {type(model).__name__}")
    j = as_float_array(J, (model.c, model.n), "J")
    C = _compliance(j, model)
    Kc: F = np.asarray(np.linalg.inv(C), dtype=np.float64)  # C ⪰ K_s⁻¹ ≻ 0: always invertible
    return Kc


@guard_numerics
def object_stiffness(G: ArrayLike, J: ArrayLike, model: StiffnessModel) -> F:
    """``(..., 6, 6)`` grasp stiffness K = G K_ceq Gᵀ (SynGrasp ``SGgraspStiffness``).

    Args:
        G: ``(..., 6, c)`` grasp map (dexkin's ``GraspKinematics.G``).
        J: ``(..., c, n)`` hand Jacobian (``GraspKinematics.J_h``).
        model: the springs.

    Returns:
        K, symmetric positive semi-definite, object frame at its origin: ``Δw = K Δu`` for the
        wrench needed to hold the object displaced by the body twist Δu = (Δv, Δω) with the
        hand's references fixed (no geometric terms).
    """
    g, j = check_grasp(G, J, model)
    K = g @ equivalent_contact_stiffness(j, model) @ np.swapaxes(g, -1, -2)
    return 0.5 * (K + np.swapaxes(K, -1, -2))
