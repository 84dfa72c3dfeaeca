"""A grasp compiled once, evaluated over whole batches: J_oc, J_f, G, J_h as stacked arrays.

:class:`CompiledGrasp` is the lean batched front of the one implementation of the grasp
kinematics, :mod:`dexkin.grasp.batched`, over the grasp's
:class:`~dexkin.grasp.layout.GraspLayout` (``grasp.layout``: each contact's chain padded to the
longest with zero screws and driven by a coupling matrix from θ, the contacts grouped by equal
surfaces, the models' J_gc kinds and wrench rows).  :class:`~dexkin.grasp.GraspKinematics` is
the validated front of the same code, so the two agree to the last bit on the same states.

:meth:`CompiledGrasp.evaluate` takes ``theta (..., n)``, ``g_po (..., 4, 4)``,
``eta (..., m, 5)`` — the joint vector of all fingers instead of per-finger configurations —
and returns a :class:`FastKinematics` (same conventions, docs/conventions.md §8–9).
``check=False`` skips the validation of shapes, finiteness and chart domains (the lean path
for a controller that feeds states it built itself).

It handles grasps whose fingers are serial chains (URDF fingers with mimic joints included)
and whose contacts are surface contacts — what :mod:`dexkin.fast.analysis` and the kernel of
:mod:`dexkin.fast.kernels` take; others raise :class:`UnsupportedGraspError` (free fingertips,
other finger kinds) or MissingGeometryError (point contacts), and go through
:meth:`~dexkin.grasp.Grasp.kinematics`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import ROTATION_TOL
from dexkin._validation import as_float_array, call_guarded
from dexkin.contact.pair import ContactPair
from dexkin.exceptions import MissingGeometryError, ShapeError, UnsupportedGraspError
from dexkin.grasp import batched
from dexkin.grasp.grasp import Grasp, GraspState
from dexkin.grasp.layout import GraspLayout
from dexkin.lie import se3
from dexkin.surfaces.base import ChartDomain

__all__ = ["CompiledGrasp", "FastKinematics", "UnsupportedGraspError"]

F = NDArray[np.float64]

class FastKinematics(NamedTuple):
    """The grasp matrices at a batch of states (shapes with the caller's batch axes ``...``).

    Attributes:
        J_oc: ``(..., 6m, 6 + CDOF)`` eq. (10).
        J_f: ``(..., 6m, n)`` eq. (10).
        G: ``(..., 6, Σk_i)`` grasp map, eq. (12).
        J_h: ``(..., Σk_i, n)`` hand Jacobian, eq. (12).
        J_pf: ``(..., m, 6, n)`` the row blocks of J_f (body Jacobian of each contact's link,
            in the grasp's columns).
        g_palm_link: ``(..., m, 4, 4)`` each contact's link in the palm.
        g_link_obj: ``(..., m, 4, 4)`` the object in each contact's link frame.
        g_palm_contact: ``(..., m, 4, 4)`` each contact frame C_f in the palm.
        J_c: ``(..., m, 6, 5)`` J_c per contact (eq. 4), in the object frame.
        J_gc: per contact, ``(..., 5, dim_k)`` (eq. 1).
    """

    J_oc: F
    J_f: F
    G: F
    J_h: F
    J_pf: F
    g_palm_link: F
    g_link_obj: F
    g_palm_contact: F
    J_c: F
    J_gc: tuple[F, ...]


def _domain_bounds(dom: ChartDomain) -> tuple[tuple[float, float], tuple[float, float]]:
    """``((u_lo, u_hi), (v_lo, v_hi))``: the coordinates ``ChartDomain.violation`` accepts.

    A coordinate a is inside when ``lo <= a <= hi``; ∓inf for a periodic one.
    """
    m = dom.margin if dom.singular else 0.0
    return tuple((-math.inf, math.inf) if per else (b[0] + m, b[1] - m)  # type: ignore
                 for b, per in ((dom.u_bounds, dom.u_periodic), (dom.v_bounds, dom.v_periodic)))


class CompiledGrasp:
    """A :class:`~dexkin.grasp.Grasp` compiled for batched evaluation (module docstring).

    Args:
        grasp: serial-chain fingers, surface contacts only.

    Raises:
        UnsupportedGraspError: free fingertips or other finger kinds.
        MissingGeometryError: point contacts.

    Attributes:
        grasp: the grasp.
        layout: its :class:`~dexkin.grasp.layout.GraspLayout` (``grasp.layout``).
        m, n, cdof: contacts, finger velocity inputs, CDOF.
        n_max: the longest chain moving a contact's link.
        dims: dim η̇_gc per contact; wrench_dims: k_i per contact.
        finger_columns: per contact, its finger's columns of θ (slices).
        block_diagonal: one contact per finger (J_f block diagonal).
    """

    def __init__(self, grasp: Grasp) -> None:
        self.grasp = grasp
        lay = grasp.layout
        for k, c in enumerate(grasp.contacts):
            if lay.contact_kinds[k] != "chain":
                fin = grasp.finger(c.finger)
                raise UnsupportedGraspError(
                    f"CompiledGrasp handles serial-chain fingers; contact {k} ({c.label}) is on "
                    f"a {type(fin).__name__} — use Grasp.kinematics (the reference path)")
            if not c.has_surface:
                raise MissingGeometryError(
                    f"CompiledGrasp needs surface contacts (J_oc needs curvature); contact {k} "
                    f"({c.label}) is a point contact — use Grasp.kinematics for G and J_h")
        self.layout: GraspLayout = lay
        self.m, self.n, self.cdof = lay.m, lay.n, lay.cdof
        self.n_max = lay.n_max
        self.dims = lay.dims
        self.wrench_dims = lay.wrench_dims
        self.finger_columns = lay.finger_columns
        self.block_diagonal = lay.block_diagonal
        self._finger_slices = tuple(grasp.columns(f.name) for f in grasp.fingers)
        bounds = [_domain_bounds(p.object_surface.domain) + _domain_bounds(  # type: ignore
            p.finger_surface.domain) for p in lay.pairs]  # type: ignore
        self.domain_bounds: tuple[F, F] = (
            np.array([[b[0] for b in bk] for bk in bounds], dtype=np.float64).reshape(-1, 4),
            np.array([[b[1] for b in bk] for bk in bounds], dtype=np.float64).reshape(-1, 4))
        self._bounds = tuple(tuple(bk) for bk in bounds)

    @classmethod
    def from_grasp(cls, grasp: Grasp) -> CompiledGrasp:
        """Compile ``grasp`` (see the class docstring)."""
        return cls(grasp)

    # ------------------------------------------------------------------ inputs
    def state_arrays(self, state: GraspState) -> tuple[F, F, F]:
        """``(theta (..., n), g_po (..., 4, 4), eta (..., m, 5))`` of a :class:`GraspState`."""
        batch = state.batch_shape
        th = np.concatenate([np.broadcast_to(c, batch + c.shape[-1:])
                             for c in state.finger_configs], axis=-1)
        eta = np.broadcast_to(state.eta, batch + (self.m, 5))
        return th, state.object_pose, eta

    def valid_single(self, theta: ArrayLike, g_po: ArrayLike, eta: ArrayLike) -> bool:
        """Fast acceptance test of one state ``(n,), (4, 4), (m, 5)`` (Python scalars).

        True when the state passes every check of ``check=True`` (shapes, finiteness, rigid
        transform within ``ROTATION_TOL``, chart domains); False means "not known to be
        valid": the full validators then run and raise with their messages.
        """
        if not (isinstance(theta, np.ndarray) and isinstance(g_po, np.ndarray)
                and isinstance(eta, np.ndarray)):
            return False
        if theta.shape != (self.n,) or g_po.shape != (4, 4) or eta.shape != (self.m, 5) \
                or theta.dtype != np.float64 or g_po.dtype != np.float64 \
                or eta.dtype != np.float64:
            return False
        if not math.isfinite(float(theta.sum()) + float(g_po.sum()) + float(eta.sum())):
            return False
        G = g_po.tolist()
        r0, r1, r2 = G[0][:3], G[1][:3], G[2][:3]
        tol = ROTATION_TOL
        cols = [[r0[j], r1[j], r2[j]] for j in range(3)]
        for a in range(3):
            for b in range(a, 3):
                d = sum(cols[a][k] * cols[b][k] for k in range(3)) - (1.0 if a == b else 0.0)
                if abs(d) > tol:
                    return False
        det = (r0[0] * (r1[1] * r2[2] - r1[2] * r2[1]) - r0[1] * (r1[0] * r2[2] - r1[2] * r2[0])
               + r0[2] * (r1[0] * r2[1] - r1[1] * r2[0]))
        if det <= 0 or max(abs(G[3][0]), abs(G[3][1]), abs(G[3][2]), abs(G[3][3] - 1.0)) > tol:
            return False
        E = eta.tolist()
        for k, bk in enumerate(self._bounds):
            for a, (lo, hi) in zip(E[k], bk, strict=False):  # eta[k, :4] (of 5)
                if a < lo or a > hi:
                    return False
        return True

    def _inputs(self, theta: ArrayLike, g_po: ArrayLike, eta: ArrayLike,
                check: bool) -> tuple[F, F, F, tuple[int, ...]]:
        if check and self.valid_single(theta, g_po, eta):
            check = False
        if check:
            th = as_float_array(theta, (self.n,), "theta")
            g = se3.check_transform(g_po, "g_po")
            e = as_float_array(eta, (self.m, 5), "eta")
            try:
                batch = np.broadcast_shapes(th.shape[:-1], g.shape[:-2], e.shape[:-2])
            except ValueError:
                raise ShapeError(
                    f"batch axes of theta {th.shape[:-1]}, g_po {g.shape[:-2]} and eta "
                    f"{e.shape[:-2]} do not broadcast") from None
        else:
            th, g, e = (np.asarray(theta, dtype=np.float64), np.asarray(g_po, dtype=np.float64),
                        np.asarray(eta, dtype=np.float64))
            if th.ndim == 1 and g.ndim == 2 and e.ndim == 2:  # one state: the latency path
                return th[None], g[None], e[None], ()
            batch = np.broadcast_shapes(th.shape[:-1], g.shape[:-2], e.shape[:-2])
        B = int(np.prod(batch, dtype=np.int64))
        th = np.broadcast_to(th, batch + (self.n,)).reshape(B, self.n)
        g = np.broadcast_to(g, batch + (4, 4)).reshape(B, 4, 4)
        e = np.broadcast_to(e, batch + (self.m, 5)).reshape(B, self.m, 5)
        return th, g, e, batch

    def _configs(self, th: F) -> tuple[F, ...]:
        """Per finger, its joint values ``(B, dof)`` (views of ``th (B, n)``)."""
        return tuple(th[:, s] for s in self._finger_slices)

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, theta: ArrayLike, g_po: ArrayLike, eta: ArrayLike, *,
                 check: bool = True) -> FastKinematics:
        """J_oc, J_f, G, J_h (and the poses) at a batch of states (batch axes broadcast).

        Args:
            theta: ``(..., n)`` joint angles of all fingers, in finger order (``Grasp.columns``).
            g_po: ``(..., 4, 4)`` the object pose in the palm.
            eta: ``(..., m, 5)`` contact coordinates, in contact order.
            check: validate shapes, finiteness and chart domains (False: the lean path; bad
                input gives NaN, wrong numbers or an error instead of a validated message).

        Raises:
            ShapeError: wrong shapes or non-finite values, or a result beyond double precision
                (inputs near 1e300) (``check``).
            ChartDomainError: coordinates outside a chart's domain (``check``).
        """
        if check:
            return call_guarded("CompiledGrasp.evaluate", self._evaluate, theta, g_po, eta, True)
        with batched.trusted():
            return self._evaluate(theta, g_po, eta, False)

    def _evaluate(self, theta: ArrayLike, g_po: ArrayLike, eta: ArrayLike,
                  check: bool) -> FastKinematics:
        th, g, e, batch = self._inputs(theta, g_po, eta, check)
        out = self._evaluate_flat(th, g, e, check)
        if batch == (out.J_oc.shape[0],):
            return out
        return FastKinematics(*(  # type: ignore[arg-type]
            x.reshape(batch + x.shape[1:]) if isinstance(x, np.ndarray)
            else tuple(y.reshape(batch + y.shape[1:]) for y in x) for x in out))

    def evaluate_state(self, state: GraspState, *, check: bool = True) -> FastKinematics:
        """:meth:`evaluate` at a :class:`~dexkin.grasp.GraspState`."""
        return self.evaluate(*self.state_arrays(state), check=check)

    def forward_kinematics(self, th: F) -> tuple[F, F, F]:
        """Flat ``th (B, n)`` → ``(R_pl (B, m, 3, 3), p_pl (B, m, 3), J_pf (B, m, 6, n))``.

        Raises:
            ShapeError: th not a finite real ``(B, n)`` array.
        """
        return call_guarded("CompiledGrasp.forward_kinematics", self._forward_kinematics,
                            as_float_array(th, (self.n,), "th"))

    def _forward_kinematics(self, th: F) -> tuple[F, F, F]:
        if th.ndim != 2:
            raise ShapeError(f"th must be a flat batch of shape (B, {self.n}); got shape "
                             f"{th.shape}")
        g_pl, J_link = batched.link_kinematics(self.layout, self._configs(th), th.shape[:1],
                                               check=False)
        J_pf = batched.in_grasp_columns(self.layout, J_link, th.shape[:1])
        return (np.ascontiguousarray(g_pl[..., :3, :3]), np.ascontiguousarray(g_pl[..., :3, 3]),
                J_pf)

    def _evaluate_flat(self, th: F, g_po: F, eta: F, check: bool) -> FastKinematics:
        core = batched.evaluate(self.layout, self._configs(th), g_po, eta, check=check)
        return FastKinematics(core.J_oc, core.J_f, core.G, core.J_h, core.J_pf, core.g_palm_link,
                              core.g_link_obj, core.g_palm_contact, core.J_c, tuple(core.J_gc))

    def pair(self, k: int) -> ContactPair:
        """The reference ContactPair of contact k."""
        return self.layout.pairs[k]  # type: ignore[return-value]
