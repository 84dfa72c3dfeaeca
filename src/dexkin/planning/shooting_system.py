"""The shooting planner's dynamics: the ``projected_joint`` system integrated in batches.

:class:`ShootingSystem` evaluates, for B states at once through
:class:`~dexkin.fast.CompiledGrasp`, the velocities of the system :mod:`dexkin.planning.shooting`
plans with (``θ̇ = P_θ u``, ``Ṽ_oc = J_oc⁺ J_f θ̇``) and integrates command sets with the RKMK4
scheme of :func:`~dexkin.trajectory.simulate`; :func:`random_commands` draws commands
independently of the order of the fingers.  The matrices come from the compiled kernel where
Numba runs the grasp (:meth:`~dexkin.fast.FastPipeline.matrices`, else the batched NumPy
kinematics), the velocities from :func:`projected_velocity` (a QR of J_oc where its full rank
is certified, its SVD otherwise).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from dexkin._numerics import RANK_RTOL
from dexkin.fast.compiled import CompiledGrasp, UnsupportedGraspError
from dexkin.fast.pipeline import FastPipeline
from dexkin.grasp import batched
from dexkin.grasp.grasp import Grasp, GraspState
from dexkin.lie import se3
from dexkin.planning.goal import PlanningError

__all__ = ["CERTIFY_MARGIN", "Roll", "ShootingSystem", "is_shooting_grasp", "projected_velocity",
           "random_commands"]

F = NDArray[np.float64]


def is_shooting_grasp(grasp: Grasp) -> bool:
    """Can the shooting planner model this grasp (serial chains, surface contacts)?"""
    if not all(f.serial_chain is not None for f in grasp.fingers) or grasp.n == 0:
        return False
    if not all(c.has_surface for c in grasp.contacts):
        return False
    try:
        CompiledGrasp(grasp)
    except UnsupportedGraspError:
        return False
    return True


def random_commands(grasp: Grasp, rng: np.random.Generator, shape: tuple[int, ...],
                    scale: float) -> F:
    """Random joint displacements ``(*shape, n)``, independent of the order of the fingers.

    Standard normal draws times ``scale``, taken finger by finger in the order of the finger
    names (unique in a grasp) and put in the grasp's columns: listing the fingers in another
    order permutes the columns of the result and changes nothing else.
    """
    n = grasp.n
    cols = np.arange(n)
    order = np.concatenate([cols[grasp.columns(name)]
                            for name in sorted(f.name for f in grasp.fingers)]).astype(np.intp)
    out = np.empty((*shape, n))
    out[..., order] = scale * rng.standard_normal((*shape, n))
    return out


#: The QR route of :func:`projected_velocity` takes a state when its lower bound of σ_min(J_oc)
#: is this many times above the rank threshold ``RANK_RTOL · max(σ₁, 1)`` (with σ₁'s upper
#: bound): the SVD would then keep every singular value too, by a margin far beyond its rounding.
CERTIFY_MARGIN = 10.0


def _projected_velocity_svd(A: F, Bf: F, u: F) -> tuple[F, F]:
    """:func:`projected_velocity` by two SVDs (any rank of ``A``)."""
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    keep = s > (RANK_RTOL * np.maximum(s[:, :1], 1.0))
    Uk = U * keep[:, None, :]
    C = Bf - Uk @ (np.swapaxes(Uk, -1, -2) @ Bf)
    _, sc, Vc = np.linalg.svd(C, full_matrices=False)
    kc = sc > (RANK_RTOL * np.maximum(sc[:, :1], 1.0))
    Vk = Vc * kc[:, :, None]
    thd = u - np.einsum("bki,bk->bi", Vk, np.einsum("bkj,bj->bk", Vk, u))
    b = np.einsum("bij,bj->bi", Bf, thd)
    inv = np.where(keep, 1.0 / np.where(keep, s, 1.0), 0.0)
    return thd, np.einsum("bki,bk->bi", Vt, inv * np.einsum("bjk,bj->bk", U, b))


_COMPILED: list[object] = []  # [the compiled QR route, or None without Numba], once loaded


def _compiled_qr() -> object:
    """:func:`dexkin.fast.kernels.closure.projected_velocity_qr`, or None without Numba."""
    if not _COMPILED:
        from dexkin.fast.pipeline import numba_available

        fn: Any = None
        if numba_available():
            from dexkin.fast.kernels.closure import projected_velocity_qr

            fn = projected_velocity_qr
        _COMPILED.append(fn)
    return _COMPILED[0]


def projected_velocity(A: F, Bf: F, u: F, *, compiled: bool = True) -> tuple[F, F]:
    """``θ̇ = P_θ u`` and ``Ṽ_oc = J_oc⁺ J_f θ̇`` (the ``projected_joint`` system, eq. 21).

    ``P_θ`` projects onto the joint velocities whose finger motion J_f θ̇ lies in the range of
    J_oc, i.e. the null space of ``C = (I − P_oc) J_f`` with ``P_oc`` the projector onto
    R(J_oc); ranks are decided as in dexkin.analysis (σ > ``RANK_RTOL · max(σ₁, 1)``).

    Two routes compute it.  A state whose J_oc has full column rank with a margin
    (:data:`CERTIFY_MARGIN`; certified from its QR: ``σ_min ≥ 1/‖R⁻¹‖_F``, ``σ₁ ≤ ‖J_oc‖_F``)
    takes the QR route: ``C = W₂ W₂ᵀ J_f`` with W₂ the orthonormal complement of R(J_oc)
    (the last columns of the complete Q), so C's singular values and right singular vectors are
    those of the small ``W₂ᵀ J_f`` (``(6m − c) × n``); ``Ṽ = R⁻¹ Q₁ᵀ J_f θ̇``.  Every other state
    (rank-deficient or nearly so) takes the two SVDs of J_oc and C, truncated at the rank
    tolerance.  Both are backward stable: they agree to rounding (~eps κ(J_oc)).

    With Numba the QR route runs compiled, state by state
    (:func:`dexkin.fast.kernels.closure.projected_velocity_qr`, Householder QR), else batched
    in NumPy (LAPACK's QR): the same certificate and formulas, equal to rounding.

    Args:
        A: ``(B, 6m, c)`` J_oc.
        Bf: ``(B, 6m, n)`` J_f.
        u: ``(B, n)`` desired joint velocities.
        compiled: False: the NumPy QR route even with Numba (for tests).

    Returns:
        ``(θ̇ (B, n), Ṽ_oc (B, c))``.
    """
    B, r, c = A.shape
    if B == 0 or r < c:
        return _projected_velocity_svd(A, Bf, u)
    fn: Any = _compiled_qr() if compiled else None
    if fn is not None:
        A, Bf, u = (np.ascontiguousarray(x, dtype=np.float64) for x in (A, Bf, u))
        thd, Vtil = np.empty(u.shape), np.empty((B, c))
        done = np.empty(B, dtype=np.bool_)
        fn(A, Bf, u, RANK_RTOL, CERTIFY_MARGIN, thd, Vtil, done)
        if not done.all():
            rest = np.flatnonzero(~done)
            thd[rest], Vtil[rest] = _projected_velocity_svd(A[rest], Bf[rest], u[rest])
        return thd, Vtil
    Q, R = np.linalg.qr(A, mode="complete")
    R1 = R[:, :c]
    try:
        Ri = np.linalg.inv(R1)
    except np.linalg.LinAlgError:  # an exactly singular R in the batch
        return _projected_velocity_svd(A, Bf, u)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        smin_lo = 1.0 / np.sqrt(np.einsum("bij,bij->b", Ri, Ri))
    s1_hi = np.sqrt(np.einsum("bij,bij->b", A, A))
    cert = smin_lo > CERTIFY_MARGIN * RANK_RTOL * np.maximum(s1_hi, 1.0)  # NaN: not certified
    thd = np.empty(u.shape)
    Vtil = np.empty((B, c))
    if not cert.all():
        rest = np.flatnonzero(~cert)
        thd[rest], Vtil[rest] = _projected_velocity_svd(A[rest], Bf[rest], u[rest])
        if not cert.any():
            return thd, Vtil
        Q, Ri, Bf, u = Q[cert], Ri[cert], Bf[cert], u[cert]
    if r > c:
        D = np.swapaxes(Q[:, :, c:], -1, -2) @ Bf  # W₂ᵀ J_f (b, r − c, n)
        _, sc, Vc = np.linalg.svd(D, full_matrices=False)
        kc = sc > (RANK_RTOL * np.maximum(sc[:, :1], 1.0))
        Vk = Vc * kc[:, :, None]
        th_c = u - np.einsum("bki,bk->bi", Vk, np.einsum("bkj,bj->bk", Vk, u))
    else:  # J_oc square and invertible: every θ̇ keeps the closure
        th_c = u.copy()
    b = np.einsum("bij,bj->bi", Bf, th_c)
    V_c = np.einsum("bij,bj->bi", Ri, np.einsum("bji,bj->bi", Q[:, :, :c], b))
    if cert.all():
        return th_c, V_c
    thd[cert], Vtil[cert] = th_c, V_c
    return thd, Vtil


class Roll(NamedTuple):
    """A batch of integrated command sets (B trajectories, S + 1 samples each)."""

    th: F  # (B, S+1, n)
    g: F  # (B, S+1, 4, 4)
    eta: F  # (B, S+1, m, 5)


class ShootingSystem:
    """Batched integration of the ``projected_joint`` system of a grasp (module doc).

    Args:
        grasp: serial-chain fingers, surface contacts (see :func:`is_shooting_grasp`).
    """

    def __init__(self, grasp: Grasp) -> None:
        if not is_shooting_grasp(grasp):
            raise PlanningError("the shooting planner needs serial-chain fingers with at least "
                                "one joint and surface contacts on every finger")
        self.grasp = grasp
        self.cg = CompiledGrasp(grasp)
        self.n, self.m = grasp.n, grasp.m
        cols, c0 = [], 6
        for c in grasp.contacts:
            cols.append(slice(c0, c0 + c.model.dim))
            c0 += c.model.dim
        self._cols = cols
        lim = np.full((self.n, 2), [-math.inf, math.inf])
        for f in grasp.fingers:
            if f.num_joints:
                lim[grasp.columns(f.name)] = f.joint_limits
        self.limits = lim
        self._slices = tuple(grasp.columns(f.name) for f in grasp.fingers)
        # The compiled kernel's matrices where Numba runs this grasp (FastPipeline.matrices; the
        # same numbers as the batched NumPy kinematics to rounding), else the latter.
        pipe = FastPipeline(self.cg)
        self._pipe = pipe if pipe.backend == "numba" else None

    def _configs(self, th: F) -> tuple[F, ...]:
        """Per finger, its joint values ``(B, dof)`` (views of ``th (B, n)``)."""
        return tuple(th[:, s] for s in self._slices)

    # ------------------------------------------------------------------ dynamics
    def matrices(self, th: F, g: F, eta: F) -> tuple[F, F, tuple[F, ...]]:
        """``(J_oc (B, 6m, c), J_f (B, 6m, n), J_gc per contact (B, 5, dim_k))`` of B states.

        The compiled kernel's (:meth:`~dexkin.fast.FastPipeline.matrices`) when Numba runs the
        grasp, else the lean batched kinematics of ``CompiledGrasp.evaluate(check=False)``
        without the matrices this system does not use (G, J_h): the same arrays.
        """
        if self._pipe is not None:
            return self._pipe.matrices(th, g, eta)
        with batched.trusted():
            kin = batched.evaluate(self.cg.layout, self._configs(th), g, eta, check=False)
            return kin.J_oc, kin.J_f, tuple(kin.J_gc)

    def velocity(self, th: F, g: F, eta: F, u: F) -> tuple[F, F, F]:
        """``(θ̇ (B, n), V^b_po (B, 6), η̇ (B, m, 5))`` for desired joint velocities ``u``."""
        A, Bf, J_gc = self.matrices(th, g, eta)
        thd, Vtil = projected_velocity(A, Bf, u)
        eta_dot = np.zeros(eta.shape)
        for k, sl in enumerate(self._cols):
            if sl.stop > sl.start:
                eta_dot[:, k] = np.einsum("bij,bj->bi", J_gc[k], Vtil[:, sl])
        return thd, Vtil[:, :6], eta_dot

    def rollout(self, th0: F, g0: F, eta0: F, W: F, steps: int, *, base: Roll | None = None,
                first: NDArray[np.intp] | None = None) -> Roll:
        """Integrate command sets ``W (B, N, n)`` from one start; samples at every step.

        ``base`` (one trajectory, of the same start and step count) and ``first (B,)``: row b
        shares the commands of ``base`` before segment ``first[b]``, so its samples up to that
        segment's start are taken from ``base`` and only the segments from ``first[b]`` on are
        integrated (the perturbations of a forward-difference Jacobian: a segment's command
        moves nothing before it).  Each segment integrates the rows that have started, as one
        batch.
        """
        B, N, n = W.shape
        h = 1.0 / steps
        S = N * steps
        th = np.empty((B, S + 1, n))
        g = np.empty((B, S + 1, 4, 4))
        eta = np.empty((B, S + 1) + eta0.shape)
        if first is None:
            first = np.zeros(B, dtype=np.intp)
            th[:, 0], g[:, 0], eta[:, 0] = th0, g0, eta0
        else:
            if base is None or base.th.shape[1] != S + 1:
                raise PlanningError("rollout: first needs the base trajectory of the same steps")
            for s0 in np.unique(first):
                rows, k = first == s0, int(s0) * steps + 1
                th[rows, :k], g[rows, :k], eta[rows, :k] = (base.th[0, :k], base.g[0, :k],
                                                            base.eta[0, :k])
        for i in range(N):
            act = np.flatnonzero(first <= i)
            if not act.size:
                continue
            k = i * steps
            y = (th[act, k], g[act, k], eta[act, k])
            w = W[act, i]
            for j in range(steps):
                y = self._rkmk4(y, w, j * h, h)
                th[act, k + j + 1], g[act, k + j + 1], eta[act, k + j + 1] = y
        return Roll(th, g, eta)

    def _rkmk4(self, y: tuple[F, F, F], w: F, t: float, h: float) -> tuple[F, F, F]:
        def prof(tt: float) -> float:
            return 0.5 * math.pi * math.sin(math.pi * min(max(tt, 0.0), 1.0))

        def move(y0: tuple[F, F, F], d: tuple[F, F, F]) -> tuple[F, F, F]:
            return y0[0] + d[0], y0[1] @ se3._exp(d[1]), y0[2] + d[2]

        def stage(yy: tuple[F, F, F], tt: float, U_obj: F | None) -> tuple[F, F, F]:
            thd, Vo, ed = self.velocity(*yy, prof(tt) * w)
            if U_obj is not None:
                a = se3._ad(U_obj)
                bb = np.einsum("bij,bj->bi", a, Vo)
                Vo = Vo + 0.5 * bb + np.einsum("bij,bj->bi", a, bb) / 12.0
            return thd, Vo, ed

        k1 = stage(y, t, None)
        U1 = tuple(0.5 * h * k for k in k1)
        k2 = stage(move(y, U1), t + 0.5 * h, U1[1])  # type: ignore[arg-type]
        U2 = tuple(0.5 * h * k for k in k2)
        k3 = stage(move(y, U2), t + 0.5 * h, U2[1])  # type: ignore[arg-type]
        U3 = tuple(h * k for k in k3)
        k4 = stage(move(y, U3), t + h, U3[1])  # type: ignore[arg-type]
        inc = tuple(h / 6.0 * (a + 2.0 * b + 2.0 * c + d)
                    for a, b, c, d in zip(k1, k2, k3, k4, strict=True))
        return move(y, inc)  # type: ignore[arg-type]

    def state(self, th: F, g: F, eta: F) -> GraspState:
        """One sample as a :class:`GraspState`."""
        configs = tuple(th[self.grasp.columns(f.name)] for f in self.grasp.fingers)
        return GraspState(g, configs, eta)
