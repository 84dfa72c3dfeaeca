"""Force closure and form closure: exact tests, LP tests with a margin, rank conditions.

A grasp is **force closure** when its contacts can balance every object wrench:
``G(FC) = R⁶`` with FC the product of the contacts' friction cones.  Equivalently (Murray, Li &
Sastry, Prop. 5.2) ``rank G = 6`` and some internal force λ (``G λ = 0``) lies in the interior
of every cone.

**The margin.**  :func:`force_closure` solves the linear program ::

    maximise d   over λ (the contacts' wrench components, torques as τ/L) and d
    subject to   G_s λ = 0,   Σ_i f_z,i = 1   (over the unilateral contacts),
                 dist_i(λ_i) ≥ d   for every contact i,

where ``dist_i`` is the signed distance of contact i's wrench to the boundary of its cone
(:func:`~dexkin.stability.cone_distance`: the minimum of the normal, Coulomb and torsion slacks).
So the **internal-force depth d*** is the largest distance from the cone boundaries that an
internal force can keep at every contact, per unit total normal force: it is dimensionless
(force per force, torques measured as τ/L); positive strictly inside, 0 on the boundary, negative
when every internal force leaves some cone (−inf when no internal force with positive total
normal force exists at all).

The **force-closure margin** is d* when the grasp is force closure (``rank G = 6`` and
``d* > tol``, ``FORCE_CLOSURE_TOL = 1e-9``) and ``min(d*, 0)`` otherwise, so that a positive
margin always means "force closure, with that much room".  ``|d*| ≤ tol`` with ``rank G = 6``
is "on the boundary".  A grasp whose rank fails has margin 0 (or d* if negative) whatever its
depth: two hard fingers squeezing a ball keep their internal force deep inside both cones
(d* > 0), yet nothing resists torque about the line between them.

* ``cone="linearized"`` uses the inscribed n-edge pyramids of :mod:`dexkin.stability.friction`
  (an inner approximation; the margin is the distance to the pyramids' facets, which converges
  to the exact one from below as n grows);
* ``cone="exact"`` uses the exact cones, by cutting planes: the pyramid circumscribed about each
  Coulomb cone, refined with the tangent plane at the current tangential force until the LP's
  bound and the exact distance of its solution agree to ``EXACT_CONE_TOL`` (the value returned
  is the exact one, of the internal force returned).

A positive *depth* does **not** alone mean force closure: two hard fingers can squeeze inside
their cones (d* > 0) yet not resist torque about the line between them (``rank G = 5``); their
margin is 0.  :attr:`ForceClosureResult.force_closure` checks both.

**Enormous μ** is saturated at :data:`~dexkin.stability.MU_SATURATION` (1e6,
:attr:`ContactFrictionModel.effective_mu <dexkin.stability.ContactFrictionModel.effective_mu>`):
the margin and the verdict are monotone non-decreasing in μ and constant above it.

**Exact tests.**  :func:`two_contact_force_closure`: two contacts with friction, at least one a
soft finger (γ > 0), are force closure iff the segment joining them lies strictly inside both
Coulomb cones (the angle between the chord and each inward normal is below atan μ); two hard
fingers never are in 3-D.  :func:`planar_force_closure`: planar friction cones are exactly
two-edged, so the LP is exact there.

**Form closure** (:func:`form_closure`): frictionless contacts, i.e. the normal wrenches
positively span R⁶ (rank 6 and an internal force with every normal force > 0); it needs at
least 7 contacts.

**Kinematic conditions** (from :class:`~dexkin.grasp.GraspKinematics` only): ``rank G = 6`` and
the dimension of ``N(G) ∩ N(J_hᵀ)`` (internal forces the joints cannot control; 0 for a grasp
whose internal forces the hand can actively regulate) are reported with every result.

Size: ~640 lines — the closure LP, its two posings and cutting planes, and the exact tests
share the cone rows and the result type; splitting them would export private helpers.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linprog

from dexkin._numerics import (
    CHORD_ANGLE_TOL,
    EXACT_CONE_TOL,
    FORCE_CLOSURE_TOL,
    LP_FEASIBILITY_TOL,
)
from dexkin._validation import as_float_array, as_real_scalar, scaled_norm
from dexkin.analysis.classification import classify
from dexkin.analysis.linalg import svd_rank
from dexkin.exceptions import ArgumentError, FrictionModelError, LinearProgramError, ShapeError
from dexkin.grasp.grasp import GraspKinematics
from dexkin.stability.friction import (
    MU_SATURATION,
    ContactFrictionModel,
    FrictionSpec,
    _check_n_edges,
    cone_distance,
)
from dexkin.stability.wrenches import ContactSystem

__all__ = [
    "CONE_METHODS",
    "ChordTest",
    "ClosureMethod",
    "ConeKind",
    "ForceClosureResult",
    "force_closure",
    "form_closure",
    "planar_force_closure",
    "two_contact_force_closure",
]

F = NDArray[np.float64]
B = NDArray[np.bool_]
I64 = NDArray[np.int64]

#: A friction-cone treatment (``cone=`` of :func:`force_closure` and the quality measures):
#: the inscribed n-edge pyramids, or the exact cones by cutting planes (module doc).
ConeKind = Literal["linearized", "exact"]

#: How a :class:`ForceClosureResult` was computed: a :data:`ConeKind`, the planar test or form
#: closure.
ClosureMethod = Literal["linearized", "exact", "planar", "form"]

#: Cone treatments accepted by :func:`force_closure` (the values of :data:`ConeKind`).
CONE_METHODS: tuple[ConeKind, ...] = ("linearized", "exact")

#: Rounds of cutting planes before the exact-cone LP gives up (each adds ≤ m cuts; convergence
#: is fast because the error of a tangent cut is quadratic in its angular distance).
_MAX_CUT_ROUNDS = 200


class ForceClosureResult(NamedTuple):
    """Result of :func:`force_closure` / :func:`form_closure` / :func:`planar_force_closure`.

    Attributes:
        force_closure: ``(...)`` bool: ``rank G`` full and ``internal_force_depth > tol``.
        margin: ``(...)`` the force-closure margin (module doc): ``internal_force_depth`` where
            ``force_closure``, else ``min(internal_force_depth, 0)``; so > 0 exactly for force
            closure, −inf when no internal force has positive total normal force, +inf when
            every contact is fixed (bilateral).  Dimensionless.
        on_boundary: ``(...)`` bool: ``rank G`` full and ``|internal_force_depth| ≤ tol``.
        rank_G: ``(...)`` rank of the scaled grasp map on the components the cones can
            transmit (without the tangential columns of μ = 0 contacts and the torsion columns
            of γ = 0 soft fingers).
        internal_force: ``(..., Σk_i)`` the maximising internal force λ in physical units
            (contact frames, torques in force × length), with ``Σ f_z = 1``; NaN when none.
        length: ``(...)`` the characteristic length L used.
        method: ``"linearized"``, ``"exact"``, ``"planar"`` or ``"form"``.
        n_edges: edges of the linearized cones (initial cuts for ``"exact"``); None otherwise.
        dim_hyperstatic: ``(...)`` dim N(G) ∩ N(J_hᵀ) (None unless built from GraspKinematics).
        tol: the tolerance on the depth.
        internal_force_depth: ``(...)`` the LP optimum d* (module doc): how far from every cone's
            boundary the best internal force stays, per unit total normal force, whatever the
            rank of G (> 0 does not alone mean force closure).  Dimensionless.
    """

    force_closure: B
    margin: F
    on_boundary: B
    rank_G: I64
    internal_force: F
    length: F
    method: ClosureMethod
    n_edges: int | None
    dim_hyperstatic: I64 | None
    tol: float
    internal_force_depth: F

    def __repr__(self) -> str:
        fc = np.asarray(self.force_closure)
        if fc.ndim:
            return (f"<ForceClosureResult ({self.method}): batch {fc.shape}, {int(fc.sum())} in "
                    "force closure>")
        return (f"<ForceClosureResult ({self.method}): force closure {'yes' if fc else 'no'}, "
                f"margin {float(self.margin):.4g}, rank G {int(self.rank_G)}>")

    @property
    def full_rank(self) -> B:
        """``rank G`` equals the wrench-space dimension (6, or 3 for planar grasps)."""
        return np.asarray(self.rank_G == (3 if self.method == "planar" else 6))

    @property
    def internal_forces_controllable(self) -> B | None:
        """``N(G) ∩ N(J_hᵀ) = 0`` (None unless built from GraspKinematics)."""
        return None if self.dim_hyperstatic is None else np.asarray(self.dim_hyperstatic == 0)


class _Cone(NamedTuple):
    """One contact's constraints in the LP, in scaled components (local column indices)."""

    normal: int | None  # index of f_z, None for a bilateral (fixed) contact
    zero: tuple[int, ...]  # components that a degenerate cone cannot transmit
    facets: F  # (r, k) unit-norm rows a: the slack −a·x must be ≥ d
    circle: tuple[int, int, int, float] | None  # (i_x, i_y, i_z, μ) for exact cuts


def _friction_facets(mu: float, n: int, exact: bool) -> F:
    """Rows (cos φ_k, sin φ_k, −μ') over (f_x, f_y, f_z), φ_k = 2π(k + ½)/n, normalized.

    Divided by ``hypot(1, μ')`` (not the norm of the row, whose square overflows for
    μ' > 1e154).
    """
    phi = 2 * np.pi * (np.arange(n) + 0.5) / n
    mu_eff = mu if exact else mu * math.cos(math.pi / n)  # circumscribed : inscribed n-gon
    return np.stack([np.cos(phi), np.sin(phi), np.full(n, -mu_eff)], axis=-1) / math.hypot(
        1.0, mu_eff)


@functools.lru_cache(maxsize=256)
def _cone(model: ContactFrictionModel, length: float, n_edges: int, exact: bool) -> _Cone:
    """One contact's LP constraints (cached: a function of its arguments only; read-only)."""
    cone = _cone_rows(model, length, n_edges, exact)
    cone.facets.flags.writeable = False
    return cone


def _cone_rows(model: ContactFrictionModel, length: float, n_edges: int, exact: bool) -> _Cone:
    k = model.dim
    if model.kind == "fixed":
        return _Cone(None, (), np.zeros((0, k)), None)
    if model.kind == "frictionless":
        return _Cone(0, (), np.array([[-1.0]]), None)
    rows = [np.eye(k)[2] * -1.0]
    zero: list[int] = []
    circle = None
    mu = model.effective_mu
    if mu > 0:
        fac = np.zeros((n_edges, k))
        fac[:, :3] = _friction_facets(mu, n_edges, exact)
        rows.extend(fac)
        circle = (0, 1, 2, mu) if exact else None
    else:
        zero += [0, 1]
    if model.kind == "soft_finger":
        g = model.scaled_torsional(length)
        if g > 0:
            for s in (1.0, -1.0):
                r = np.zeros(k)
                r[2], r[3] = -g, s
                rows.append(r / math.sqrt(1 + g * g))
        else:
            zero.append(3)
    return _Cone(2, tuple(zero), np.array(rows), circle)


def _exact_distance(model: ContactFrictionModel, x: F, length: float) -> float:
    if model.kind == "fixed":
        return math.inf
    if model.kind == "frictionless":
        return float(x[0])
    gamma = model.scaled_torsional(length) if model.kind == "soft_finger" else None
    return float(cone_distance(x, model.effective_mu, gamma))


def _row_space(Gs: F) -> tuple[F, F]:
    """Orthonormal rows ``Q (q, N)`` spanning the row space of ``G_s (r, N)``; its singular values.

    ``Q λ = 0`` has the null space of ``G_s λ = 0`` (directions of singular value at most
    ``LP_FEASIBILITY_TOL``, which the LP cannot tell from 0 anyway, count as null), but its rows
    are orthonormal and never linearly dependent, so the LP's equalities are conditioned as
    well as they can be.  Posed with ``G_s`` itself (:func:`_posings` tries that first), the
    LP of a four-finger sphere grasp (torque rows with round-off entries ~1e-8 in the
    normal-force columns) ended in HiGHS's simplex with status 15 ("model_status is Unknown;
    primal_status is Infeasible") at the 1e-10 tolerances, while HiGHS's interior point, its
    default tolerances or those entries set to 0 all gave the same optimum; and two hard fingers
    on a ball (rank 5: a dependent row with round-off) came out infeasible although the squeeze
    along the chord is an internal force (tests/stability/test_closure_lp_posing.py).
    """
    _, sv, Vt = np.linalg.svd(Gs)
    return Vt[:int(np.count_nonzero(sv > LP_FEASIBILITY_TOL))], sv


def _posings(Gs: F) -> Iterator[F]:
    """The equality rows the LP is posed with, in turn (lazily): ``G_s``, then its row space's.

    The first posing fixes the answers of the grasps it solves to the last bit (the shipped
    outputs); the second (:func:`_row_space`, the same feasible set) is used when the first
    reports infeasibility or fails, and its answer stands.
    """
    yield Gs
    yield _row_space(Gs)[0]


def _solve_lp(E: F, cones: list[_Cone], slices: tuple[slice, ...], extra: list[list[F]],
              ) -> tuple[float, F] | None:
    """Maximise d (module doc) with the equalities ``E λ = 0`` (:func:`_posings`).

    Returns (d, x) or None when infeasible.
    """
    N = E.shape[1]
    blocks = []
    bounds: list[tuple[float | None, float | None]] = [(None, None)] * (N + 1)
    norm_row = np.zeros(N + 1)
    for cone, sl, more in zip(cones, slices, extra, strict=True):
        fac = np.concatenate([cone.facets] + [f[None] for f in more]) if more else cone.facets
        rows = np.zeros((fac.shape[0], N + 1))
        rows[:, sl] = fac
        rows[:, -1] = 1.0
        blocks.append(rows)
        for j in cone.zero:
            bounds[sl.start + j] = (0.0, 0.0)
        if cone.normal is not None:
            norm_row[sl.start + cone.normal] = 1.0
    A_eq = np.vstack([np.concatenate([E, np.zeros((E.shape[0], 1))], axis=-1), norm_row])
    b_eq = np.zeros(E.shape[0] + 1)
    b_eq[-1] = 1.0
    c = np.zeros(N + 1)
    c[-1] = -1.0
    A_ub = np.concatenate(blocks) if blocks else np.zeros((0, N + 1))
    res = linprog(c, A_ub=A_ub, b_ub=np.zeros(A_ub.shape[0]), A_eq=A_eq, b_eq=b_eq,
                  bounds=bounds, method="highs",
                  options={"primal_feasibility_tolerance": LP_FEASIBILITY_TOL,
                           "dual_feasibility_tolerance": LP_FEASIBILITY_TOL})
    if res.status == 2:
        return None
    if res.status != 0:
        sv = np.linalg.svd(E, compute_uv=False)
        raise LinearProgramError(
            f"the force-closure LP failed: {res.message} (status {res.status}); it was given "
            f"{E.shape[0]} equality rows over {N} components (singular values "
            f"{np.array2string(sv, precision=3)}), {A_ub.shape[0]} cone rows",
            status=int(res.status), solver_message=str(res.message))
    return float(res.x[-1]), np.asarray(res.x[:-1])


def _margin(Gs: F, models: tuple[ContactFrictionModel, ...], slices: tuple[slice, ...],
            length: float, n_edges: int, exact: bool) -> tuple[float, F]:
    """The margin d* and the internal force (scaled units) of one unbatched system.

    Posed with ``G_s``; again with its row space's orthonormal rows (:func:`_posings`) when
    that is infeasible or fails (the LP or the cutting planes), whose answer or error stands.
    """
    N = Gs.shape[1]
    if not any(f.unilateral for f in models):
        return math.inf, np.zeros(N)
    d, x = -math.inf, np.full(N, np.nan)
    for k, E in enumerate(_posings(Gs)):
        try:
            d, x = _cut_loop(E, models, slices, length, n_edges, exact)
        except LinearProgramError:
            if k:
                raise
            continue
        if d != -math.inf:
            break
    return d, x


def _cut_loop(E: F, models: tuple[ContactFrictionModel, ...], slices: tuple[slice, ...],
              length: float, n_edges: int, exact: bool) -> tuple[float, F]:
    """:func:`_margin` with one posing ``E`` (cutting planes for the exact cones)."""
    N = E.shape[1]
    cones = [_cone(f, length, n_edges, exact) for f in models]
    extra: list[list[F]] = [[] for _ in models]
    for _ in range(_MAX_CUT_ROUNDS):
        sol = _solve_lp(E, cones, slices, extra)
        if sol is None:
            return -math.inf, np.full(N, np.nan)
        d_ub, x = sol
        if not exact:
            return d_ub, x
        d = min(_exact_distance(f, x[sl], length) for f, sl in zip(models, slices, strict=True))
        if d_ub - d <= EXACT_CONE_TOL:
            return d, x
        for i, (cone, sl) in enumerate(zip(cones, slices, strict=True)):
            if cone.circle is None:
                continue
            ix, iy, iz, mu = cone.circle
            ft = x[sl][[ix, iy]]
            nft = float(np.linalg.norm(ft))
            slack = (mu * x[sl][iz] - nft) / math.hypot(1.0, mu)
            if nft > 0 and slack < d_ub - 0.5 * EXACT_CONE_TOL:
                a = np.zeros(sl.stop - sl.start)
                a[ix], a[iy], a[iz] = ft[0] / nft, ft[1] / nft, -mu
                extra[i].append(a / math.hypot(1.0, mu))
    raise LinearProgramError(f"the exact-cone margin did not converge in {_MAX_CUT_ROUNDS} "
                             f"rounds of cutting planes (gap {d_ub - d:.3g})")


def _system(grasp: GraspKinematics | ContactSystem, friction: FrictionSpec,
            length: float | ArrayLike | None) -> ContactSystem:
    if isinstance(grasp, ContactSystem):
        if friction is not None or length is not None:
            raise ArgumentError("a ContactSystem carries its own friction models and length; do "
                                "not pass friction= or length= with it")
        return grasp
    if isinstance(grasp, GraspKinematics):
        return ContactSystem.from_kinematics(grasp, friction, length)
    raise ArgumentError(f"expected GraspKinematics or ContactSystem; got {type(grasp).__name__}")


def _check_tol(tol: object) -> float:
    """A decision tolerance: a real, finite number ≥ 0."""
    return as_real_scalar(tol, "tol", low=0.0)


def _check_cone(cone: object) -> ConeKind:
    if not isinstance(cone, str) or cone not in CONE_METHODS:
        raise ArgumentError(f"cone must be one of {list(CONE_METHODS)}; got {cone!r}")
    return cone


def _result(depth: F, rank: I64, full: int, lam: F, L: F, method: ClosureMethod,
            n_edges: int | None, dim_hyperstatic: I64 | None, tol: float) -> ForceClosureResult:
    """Verdict, margin and boundary flag from the depth and the rank (module doc)."""
    depth = np.asarray(depth, dtype=np.float64)
    full_rank = np.asarray(rank) == full
    fc = full_rank & (depth > tol)
    margin = np.where(fc, depth, np.minimum(depth, 0.0))
    on_boundary = full_rank & (np.abs(depth) <= tol)
    return ForceClosureResult(np.asarray(fc), np.asarray(margin, dtype=np.float64),
                              np.asarray(on_boundary), np.asarray(rank), lam, L, method,
                              n_edges, dim_hyperstatic, tol, depth)


def _run(system: ContactSystem, method: ClosureMethod, n_edges: int, tol: float,
         dim_hyperstatic: I64 | None) -> ForceClosureResult:
    batch = system.batch_shape
    Gs = system.scaled_grasp_map()
    rank = svd_rank(Gs[..., system.effective_columns()]).rank
    N = Gs.shape[-1]
    margin = np.zeros(batch)
    lam = np.zeros(batch + (N,))
    L = np.broadcast_to(system.length, batch)
    exact = method == "exact"
    for idx in np.ndindex(*batch):
        d, x = _margin(Gs[idx], system.friction, system.column_slices, float(L[idx]), n_edges,
                       exact)
        margin[idx] = d
        lam[idx] = x
    lam = lam * system.column_scale()
    return _result(margin, np.asarray(rank), 6, lam, np.array(L), method,
                   None if method == "form" else n_edges, dim_hyperstatic, tol)


def force_closure(grasp: GraspKinematics | ContactSystem, friction: FrictionSpec = None, *,
                  n_edges: int = 8, cone: ConeKind = "linearized",
                  length: float | ArrayLike | None = None,
                  tol: float = FORCE_CLOSURE_TOL) -> ForceClosureResult:
    """Force closure of a grasp by linear programming, with its margin (module doc).

    Args:
        grasp: the grasp's matrices at a (batched) state, or a :class:`ContactSystem`.
        friction: friction per contact (see :func:`~dexkin.stability.friction_models`); not
            with a ContactSystem.
        n_edges: edges n ≥ 3 of the linearized cones (the first cuts of ``"exact"``).
        cone: ``"linearized"`` or ``"exact"``.
        length: characteristic length L; default the largest distance of a contact point from
            the object's origin.  Not with a ContactSystem.
        tol: depth above which a full-rank grasp is force closure (``FORCE_CLOSURE_TOL`` =
            1e-9).

    Returns:
        A :class:`ForceClosureResult`; batch items are solved one at a time (an empty batch
        gives empty arrays).

    Raises:
        FrictionModelError: missing friction data, unsupported contact models, bad n_edges.
        LinearProgramError: the LP solver failed (not infeasibility, which gives −inf).
        ArgumentError: a bad ``cone``, ``tol`` or ``length``.
    """
    _check_cone(cone)
    n = _check_n_edges(n_edges)
    tol = _check_tol(tol)
    system = _system(grasp, friction, length)
    dh = _hyperstatic(grasp)
    return _run(system, cone, n, tol, dh)


def _hyperstatic(grasp: GraspKinematics | ContactSystem) -> I64 | None:
    if isinstance(grasp, GraspKinematics):
        return np.asarray(classify(grasp.G, grasp.J_h).dim_hyperstatic)
    return None


def form_closure(grasp: GraspKinematics | ContactSystem, *,
                 length: float | ArrayLike | None = None,
                 tol: float = FORCE_CLOSURE_TOL) -> ForceClosureResult:
    """Form closure: force closure with every contact frictionless (normal forces only).

    The depth is the largest smallest normal force of an internal force with unit total
    normal force (so at most 1/m); the margin is the depth when form closure, else
    ``min(depth, 0)``.  Friction data of the contacts are ignored.

    Args:
        grasp: the grasp's matrices, or a ContactSystem (its friction models are ignored).
        length: characteristic length L (the margin does not depend on it; the rank decision is
            made on the scaled G).
        tol: depth above which a full-rank grasp is form closure.
    """
    tol = _check_tol(tol)
    if isinstance(grasp, ContactSystem):
        if length is not None:
            raise ArgumentError("a ContactSystem carries its own length; do not pass length=")
        system = grasp.frictionless()
    elif isinstance(grasp, GraspKinematics):
        system = ContactSystem.from_kinematics(
            grasp, [ContactFrictionModel("frictionless")] * grasp.grasp.m, length)
    else:
        raise ArgumentError(
            f"expected GraspKinematics or ContactSystem; got {type(grasp).__name__}")
    return _run(system, "form", 3, tol, None)


class ChordTest(NamedTuple):
    """Result of :func:`two_contact_force_closure`.

    Attributes:
        force_closure: ``(...)`` bool.
        on_boundary: ``(...)`` bool, ``|angle_margin| ≤ tol`` (chord on a cone's surface).
        angle_margin: ``(...)`` ``min_i (atan μ_i − angle_i)`` in radians: > 0 when the chord
            lies inside both Coulomb cones.
        angles: ``(..., 2)`` angle between the chord (towards the other contact) and each
            inward normal, radians.
        half_angles: ``(2,)`` atan μ_i.
        resists_torsion: some contact transmits torsion about its normal (a soft finger with
            γ > 0, or a fixed contact); without it two contacts are never force closure.
    """

    force_closure: B
    on_boundary: B
    angle_margin: F
    angles: F
    half_angles: F
    resists_torsion: bool


def two_contact_force_closure(grasp: GraspKinematics | ContactSystem,
                              friction: FrictionSpec = None, *,
                              tol: float = CHORD_ANGLE_TOL) -> ChordTest:
    """Exact force-closure test of a two-contact grasp (module doc; docs/references.md §4).

    Force closure iff the chord lies strictly inside both Coulomb cones **and** some contact
    resists torsion (γ > 0).  A fixed contact alone makes any grasp force closure.

    Args:
        grasp: a two-contact grasp's matrices, or a two-contact ContactSystem.
        friction: friction per contact (not with a ContactSystem).
        tol: angle tolerance (radians) of the boundary.

    Raises:
        ArgumentError: not exactly two contacts, or coincident contact points.
    """
    tol = _check_tol(tol)
    system = _system(grasp, friction, None)
    if system.m != 2:
        raise ArgumentError(f"two_contact_force_closure needs exactly 2 contacts; got {system.m}")
    p = system.points
    n = system.inward_normals
    with np.errstate(over="ignore"):
        chord = p[..., 1, :] - p[..., 0, :]
    if not np.all(np.isfinite(chord)):
        raise ArgumentError("the chord between the contact points overflows the float range")
    cn = scaled_norm(chord)
    if np.any(cn == 0):
        raise ArgumentError("the two contact points coincide: the chord test is undefined")
    u = chord / cn[..., None]
    c0 = np.clip(np.einsum("...k,...k->...", n[..., 0, :], u), -1.0, 1.0)
    c1 = np.clip(np.einsum("...k,...k->...", n[..., 1, :], -u), -1.0, 1.0)
    angles = np.stack([np.arccos(c0), np.arccos(c1)], axis=-1)
    half = np.array([math.atan(f.mu) if f.kind in ("point_with_friction", "soft_finger") else 0.0
                     for f in system.friction])
    margin = np.min(half - angles, axis=-1)
    fixed = any(f.kind == "fixed" for f in system.friction)
    torsion = fixed or any(f.kind == "soft_finger" and f.torsional > 0 for f in system.friction)
    fc = (margin > tol) & torsion
    if fixed:
        fc = np.ones(margin.shape, dtype=bool)
        margin = np.full(margin.shape, np.inf)
    return ChordTest(np.asarray(fc), np.asarray(np.abs(margin) <= tol), np.asarray(margin),
                     angles, half, torsion)


def planar_force_closure(points: ArrayLike, inward_normals: ArrayLike, mu: float | ArrayLike, *,
                         length: float | None = None,
                         tol: float = FORCE_CLOSURE_TOL) -> ForceClosureResult:
    """Force closure of a planar grasp (wrenches (f_x, f_y, τ_z)), exactly.

    Planar friction cones are polyhedral (two edges), so the LP is exact here.
    Each contact transmits ``(f_t, f_n)`` along ``t = (−n_y, n_x)`` and its inward normal n,
    with ``|f_t| ≤ μ f_n``; μ = 0 is a frictionless contact.  The margin is that of the module
    doc with the planar slacks ``f_n`` and ``(μ f_n − |f_t|)/√(1 + μ²)``.

    Args:
        points: ``(m, 2)`` contact points in the object's plane frame.
        inward_normals: ``(m, 2)`` normals into the object.
        mu: μ for all contacts, or ``(m,)`` (saturated at MU_SATURATION, like the 3-D tests).
        length: L; default the largest ‖p_i‖.
        tol: depth tolerance.

    Raises:
        ShapeError: points or normals not ``(m, 2)`` with m ≥ 1, not real or not finite; a
            zero normal.
        FrictionModelError: μ not real, finite and ≥ 0, or not one per contact.
        ArgumentError: a bad length or tol.
    """
    tol = _check_tol(tol)
    P = as_float_array(points, (2,), "points")
    Nn = as_float_array(inward_normals, (2,), "inward_normals")
    if P.ndim != 2 or Nn.shape != P.shape or P.shape[0] == 0:
        raise ShapeError(f"points and inward_normals must both have shape (m, 2) with m ≥ 1; "
                         f"got {P.shape} and {Nn.shape}")
    m = P.shape[0]
    try:
        mus = np.broadcast_to(as_float_array(mu, (), "mu"), (m,))
    except (ShapeError, ValueError) as exc:
        raise FrictionModelError(f"mu must be one finite real number ≥ 0 or one per contact "
                                 f"({m}); got {mu!r} ({exc})") from None
    if np.any(mus < 0):
        raise FrictionModelError(f"mu must be finite and ≥ 0; got {mus.tolist()}")
    mus = np.minimum(mus, MU_SATURATION)
    nn = scaled_norm(Nn, keepdims=True)
    if np.any(nn == 0):
        raise ShapeError(f"inward_normals must be non-zero; got {Nn.tolist()}")
    n = Nn / nn
    t = np.stack([-n[:, 1], n[:, 0]], axis=-1)
    if length is None:
        L = float(np.max(scaled_norm(P)))
    else:
        L = as_real_scalar(length, "length", low=0.0, strict=True)
    if not (math.isfinite(L) and L > 0):
        raise ArgumentError(f"the characteristic length must be finite and > 0; got {L}; give "
                            "length=")

    def cross(a: F, b: F) -> F:
        return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]

    Gs = np.zeros((3, 2 * m))
    Gs[:2, 0::2], Gs[:2, 1::2] = t.T, n.T
    Gs[2, 0::2], Gs[2, 1::2] = cross(P, t) / L, cross(P, n) / L
    cones, slices = [], []
    for i in range(m):
        rows = [np.array([0.0, -1.0])]
        zero: tuple[int, ...] = ()
        if mus[i] > 0:
            rows += list(np.array([[1.0, -mus[i]], [-1.0, -mus[i]]]) / math.hypot(1.0, mus[i]))
        else:
            zero = (0,)
        cones.append(_Cone(1, zero, np.array(rows), None))
        slices.append(slice(2 * i, 2 * i + 2))
    sol = None
    for k, E in enumerate(_posings(Gs)):  # the second when the first is infeasible or fails
        try:
            sol = _solve_lp(E, cones, tuple(slices), [[] for _ in range(m)])
        except LinearProgramError:
            if k:
                raise
        else:
            if sol is not None:
                break
    d, x = (-math.inf, np.full(2 * m, np.nan)) if sol is None else sol
    rank = svd_rank(Gs[:, np.repeat(mus > 0, 2) | (np.arange(2 * m) % 2 == 1)]).rank
    return _result(np.asarray(d), np.asarray(rank), 3, x, np.asarray(L), "planar", None, None,
                   tol)
