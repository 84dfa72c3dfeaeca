"""Section 4 on whole batches: manipulable, kinematically determined, and the solves.

Thin fronts of :mod:`dexkin.analysis.core`, the one implementation that
:mod:`dexkin.analysis` also calls: the same formulas, tolerances and decisions (a singular
value counts when ``σ > RANK_RTOL · max(σ₁, 1)`` or ``> tol``; a residual is zero when
``≤ RANK_RTOL · max(‖·‖₂, 1)``, or ``FEASIBILITY_RTOL`` for the solves), on the matrices of a
:class:`~dexkin.fast.CompiledGrasp` with light validation, by the ``"lean"`` route of
:mod:`dexkin.analysis.factored` (equal to the reference to rounding):

* **J_f by blocks.**  With one contact per finger J_f is block diagonal (eq. 10): row block i is
  non-zero only in its finger's columns.  Its SVD is the union of the blocks' SVDs, so one
  batched ``np.linalg.svd`` on the ``(..., m, 6, n_f)`` stack of blocks replaces an SVD of the
  ``(..., 6m, n)`` matrix (:class:`~dexkin.analysis.factored.Blocks`).
* **One factorization per matrix**, shared by the tests and the solves (:class:`Factors`):
  ``‖J_oc‖₂``, the determinacy test and the forward solve's pseudo-inverse use one thin SVD.
* **Spectral norms from Gram matrices** for the residual matrices and G.

Bases (internal motions, J_ocg, N(J_oc)) are not computed: the results equal the reference
functions called with ``bases=False`` (and ``breaking=False`` for :func:`solve_forward`).
"""

from __future__ import annotations

from typing import NamedTuple
from weakref import WeakKeyDictionary

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._validation import as_float_array, guard_numerics
from dexkin.analysis import core
from dexkin.analysis.core import (
    DeterminacyTest,
    ForwardSolution,
    InverseSolution,
    ManipulabilityTest,
)
from dexkin.analysis.factored import Blocks, Factored
from dexkin.analysis.linalg import check_tolerance, check_weights
from dexkin.exceptions import ArgumentError, ShapeError
from dexkin.fast.compiled import CompiledGrasp, FastKinematics

__all__ = ["Factors", "GraspAnalysis", "analyse", "factorize", "solve_forward", "solve_inverse"]

F = NDArray[np.float64]


class Factors(NamedTuple):
    """Factorizations shared by the tests and the solves (batch axes of the states).

    Attributes:
        J_f: J_f with its thin SVD (by blocks when block diagonal), ``"lean"`` route.
        J_oc: J_oc with its thin SVD.
    """

    J_f: Factored
    J_oc: Factored


_BLOCKS: WeakKeyDictionary[CompiledGrasp, tuple[Blocks | None]] = WeakKeyDictionary()


def _blocks(cg: CompiledGrasp) -> Blocks | None:
    """J_f's block structure: one contact per finger, every finger with as many joints.

    Kept per compiled grasp (it is a function of the grasp alone).
    """
    try:
        return _BLOCKS[cg][0]
    except KeyError:
        pass
    except TypeError:  # not weakly referenceable / hashable: compute each time
        return _block_structure(cg)
    got = _BLOCKS[cg] = (_block_structure(cg),)
    return got[0]


def _block_structure(cg: CompiledGrasp) -> Blocks | None:
    return Blocks.from_columns(cg.finger_columns, cg.n) if cg.block_diagonal else None


@guard_numerics
def factorize(cg: CompiledGrasp, kin: FastKinematics, tol: float | None = None) -> Factors:
    """The SVDs of J_f and J_oc (see the module docstring)."""
    tol = check_tolerance(tol)
    f_J_f = Factored(kin.J_f, tol, "lean", _blocks(cg))
    f_J_oc = Factored(kin.J_oc, tol, "lean")
    f_J_f.thin, f_J_oc.thin  # noqa: B018 - computed here, once, for every later step
    return Factors(f_J_f, f_J_oc)


class GraspAnalysis(NamedTuple):
    """Section 4 at a batch of states.

    Attributes:
        manipulability: :class:`~dexkin.analysis.ManipulabilityTest` (sect. 4.1).
        determinacy: :class:`~dexkin.analysis.DeterminacyTest` (sect. 4.2).
        factors: the factorizations, to pass on to the solves.
    """

    manipulability: ManipulabilityTest
    determinacy: DeterminacyTest
    factors: Factors


@guard_numerics
def analyse(cg: CompiledGrasp, kin: FastKinematics, tol: float | None = None,
            factors: Factors | None = None) -> GraspAnalysis:
    """Manipulable (R(J_oc) ⊆ R(J_f)) and kinematically determined (J_oc full column rank).

    Equal to ``dexkin.analysis.manipulable(J_oc, J_f, tol)`` and
    ``kinematically_determined(J_oc, J_f, tol)`` on each state.

    Args:
        cg: the compiled grasp.
        kin: its matrices, from :meth:`CompiledGrasp.evaluate`.
        tol: absolute rank tolerance (default ``RANK_RTOL · max(σ₁, 1)``).
        factors: reuse factorizations from an earlier call with the same ``kin`` and ``tol``.
    """
    tol = check_tolerance(tol)
    fac = factors if factors is not None else factorize(cg, kin, tol)
    return GraspAnalysis(core.manipulability_test(fac.J_oc, fac.J_f),
                         core.determinacy_test(fac.J_oc, fac.J_f), fac)


def _batch_vec(x: ArrayLike, k: int, name: str, batch: tuple[int, ...]) -> F:
    """``x (..., k)`` broadcast to the states' batch ``(*batch, k)``."""
    v = as_float_array(x, (k,), name)
    try:
        ok = np.broadcast_shapes(v.shape[:-1], batch) == batch
    except ValueError:
        ok = False
    if not ok:
        raise ShapeError(f"{name} has batch axes {v.shape[:-1]}, which do not broadcast to the "
                         f"batch {batch} of the states")
    return np.broadcast_to(v, batch + (k,))


@guard_numerics
def solve_inverse(cg: CompiledGrasp, kin: FastKinematics, object_twist: ArrayLike | None = None,
                  contact_rates: ArrayLike | None = None, *, weights: ArrayLike | None = None,
                  tol: float | None = None, factors: Factors | None = None) -> InverseSolution:
    """Batched :func:`dexkin.analysis.solve_inverse` (``bases=False``): joint velocities.

    Args:
        cg: the compiled grasp.
        kin: its matrices.
        object_twist: ``(..., 6)`` V^b_po.
        contact_rates: ``(..., CDOF)`` η̇_gc.
        weights: ``(n,)`` positive weights of the joint-velocity norm.
        tol: absolute rank tolerance.
        factors: from :func:`analyse` or :func:`factorize` (same ``kin`` and ``tol``).

    Raises:
        ArgumentError: when neither input is given, or a weight is not positive.
    """
    batch = kin.J_oc.shape[:-2]
    w = check_weights(weights, cg.n)
    tol = check_tolerance(tol)
    if object_twist is None and contact_rates is None:
        raise ArgumentError("give the object twist, the contact rates, or both")
    if contact_rates is None:  # object manipulation: J_h and G; J_oc only for the rates
        V = _batch_vec(object_twist, 6, "object_twist", batch)  # type: ignore[arg-type]
        J_oc = factors.J_oc if factors is not None else Factored(kin.J_oc, tol, "lean")
        return core.object_manipulation(kin.G, Factored(kin.J_h, tol, "lean"), kin.J_f, J_oc,
                                        V, cg.cdof, w, False)
    fac = factors if factors is not None else factorize(cg, kin, tol)
    rates = _batch_vec(contact_rates, cg.cdof, "contact_rates", batch)
    if object_twist is None:
        return core.grasp_adjustment(fac.J_oc, fac.J_f, rates, w, False)
    V = _batch_vec(object_twist, 6, "object_twist", batch)
    return core.dextrous_manipulation(fac.J_oc, fac.J_f, V, rates, w, False)


@guard_numerics
def solve_forward(cg: CompiledGrasp, kin: FastKinematics, joint_velocities: ArrayLike, *,
                  tol: float | None = None, factors: Factors | None = None) -> ForwardSolution:
    """Batched :func:`dexkin.analysis.solve_forward` (``breaking=False, bases=False``).

    ``violated`` names every contact of an infeasible state (no subset enumeration).
    """
    tol = check_tolerance(tol)
    fac = factors if factors is not None else factorize(cg, kin, tol)
    th = _batch_vec(joint_velocities, cg.n, "joint_velocities", kin.J_oc.shape[:-2])
    return core.solve_forward(fac.J_oc, fac.J_f, th, cg.m, breaking=False, bases=False)
