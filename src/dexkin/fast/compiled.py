"""A grasp compiled once into stacked arrays: J_oc, J_f, G, J_h over a whole batch at once.

:class:`CompiledGrasp` takes a :class:`~dexkin.grasp.Grasp` whose fingers are serial chains
(URDF fingers with mimic joints included) and whose contacts are surface contacts, and
precomputes everything that does not depend on the state:

* per contact, the chain that moves its link, **padded** to the longest chain with zero screws
  (``exp(0) = I``) and a matrix ``A_i (n_max, n)`` from the grasp's joint vector θ to that
  chain's joint values (mimic coupling and the finger's column block in one), so that the row
  block ``J_{p l_i}`` of J_f (eq. 10) is ``J_chain,i A_i`` and all contacts' forward kinematics
  and body Jacobians are one loop over ``n_max`` joints, vectorised over batch × contacts;
* the contacts grouped by surface (equal surfaces share one group), so the Gauss frames, M, K,
  T of every contact on one kind of surface come from one batched call;
* the contact models' constant constraint rows H_i and the J_gc kind of each contact.

:meth:`CompiledGrasp.evaluate` then computes, for ``theta (..., n)``, ``g_po (..., 4, 4)``,
``eta (..., m, 5)``, the same matrices as :class:`~dexkin.grasp.GraspKinematics` (same
conventions, docs/conventions.md §8–9) with no Python loop over configurations; the result
equals the reference path to rounding (tests/fast).  ``check=False`` skips the validation of
shapes, finiteness and chart domains (the lean path for a controller that feeds states it
built itself).
"""

from __future__ import annotations

import math
import pickle
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import ROTATION_TOL
from dexkin._validation import as_float_array, call_guarded
from dexkin.contact.models import ContactModel
from dexkin.contact.pair import ContactPair
from dexkin.exceptions import MissingGeometryError, ShapeError, UnsupportedGraspError
from dexkin.fast import _se3
from dexkin.fingers import SerialChain
from dexkin.grasp.grasp import Grasp, GraspState
from dexkin.lie import se3
from dexkin.surfaces.base import ChartDomain, Surface, SurfaceGeometry

__all__ = ["CompiledGrasp", "FastKinematics", "UnsupportedGraspError"]

F = NDArray[np.float64]

#: ``J`` with ``J a = (−a_2, a_1)`` (as in dexkin.contact.montana).
_QUARTER = np.array([[0.0, -1.0], [1.0, 0.0]])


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


def _surface_key(s: Surface) -> object:
    """Equal surfaces (same class and parameters) share a key; others fall back to identity."""
    try:
        return (type(s), pickle.dumps(s.__dict__, protocol=4))
    except Exception:
        return (type(s), id(s))


@dataclass(frozen=True)
class _SurfaceGroup:
    surface: Surface
    contacts: NDArray[np.intp]  # indices into the contacts
    all_in_order: bool


def _group_surfaces(surfaces: list[Surface]) -> tuple[_SurfaceGroup, ...]:
    keys: dict[object, list[int]] = {}
    first: dict[object, Surface] = {}
    for k, s in enumerate(surfaces):
        key = _surface_key(s)
        keys.setdefault(key, []).append(k)
        first.setdefault(key, s)
    m = len(surfaces)
    return tuple(_SurfaceGroup(first[key], np.array(ix, dtype=np.intp),
                               ix == list(range(m))) for key, ix in keys.items())


def _lean_geometry(surface: Surface, alpha: F, check: bool, name: str) -> SurfaceGeometry:
    """Surface.geometry without the domain check when ``check`` is False (same formulas)."""
    if check:
        return surface.geometry(alpha, name)
    d = surface.derivatives(alpha)
    nu = np.sqrt(np.sum(d.c_u * d.c_u, axis=-1))
    n = _se3.cross(d.c_u, d.c_v)
    nn = np.sqrt(np.sum(n * n, axis=-1))
    x = d.c_u / nu[..., None]
    z = n / nn[..., None]
    y = _se3.cross(z, x)
    M = np.zeros(alpha.shape[:-1] + (2, 2))
    M[..., 0, 0] = nu
    M[..., 0, 1] = np.sum(x * d.c_v, axis=-1)
    M[..., 1, 1] = np.sum(y * d.c_v, axis=-1)
    Minv = np.zeros_like(M)
    Minv[..., 0, 0] = 1.0 / M[..., 0, 0]
    Minv[..., 1, 1] = 1.0 / M[..., 1, 1]
    Minv[..., 0, 1] = -M[..., 0, 1] / (M[..., 0, 0] * M[..., 1, 1])
    x_u = (d.c_uu - x * np.sum(x * d.c_uu, axis=-1)[..., None]) / nu[..., None]
    x_v = (d.c_uv - x * np.sum(x * d.c_uv, axis=-1)[..., None]) / nu[..., None]
    n_u = _se3.cross(d.c_uu, d.c_v) + _se3.cross(d.c_u, d.c_uv)
    n_v = _se3.cross(d.c_uv, d.c_v) + _se3.cross(d.c_u, d.c_vv)
    z_u = (n_u - z * np.sum(z * n_u, axis=-1)[..., None]) / nn[..., None]
    z_v = (n_v - z * np.sum(z * n_v, axis=-1)[..., None]) / nn[..., None]
    dz = np.stack([z_u, z_v], axis=-1)
    xy = np.stack([x, y], axis=-1)
    K = np.matmul(np.swapaxes(xy, -1, -2), dz) @ Minv
    K = 0.5 * (K + np.swapaxes(K, -1, -2))
    T = np.stack([np.sum(y * x_u, axis=-1), np.sum(y * x_v, axis=-1)], axis=-1)
    T = np.matmul(T[..., None, :], Minv)[..., 0, :]
    frame = np.stack([x, y, z], axis=-1)
    return SurfaceGeometry(point=d.c, frame=frame, metric=M, curvature=K, torsion=T)


def _stacked_geometry(groups: tuple[_SurfaceGroup, ...], alpha: F, check: bool,
                      name: str) -> SurfaceGeometry:
    """Geometry of every contact ``(B, m, ...)``, one batched call per surface group."""
    if len(groups) == 1 and groups[0].all_in_order:
        return _lean_geometry(groups[0].surface, alpha, check, name)
    B, m = alpha.shape[:2]
    out = SurfaceGeometry(np.zeros((B, m, 3)), np.zeros((B, m, 3, 3)), np.zeros((B, m, 2, 2)),
                          np.zeros((B, m, 2, 2)), np.zeros((B, m, 2)))
    for grp in groups:
        geo = _lean_geometry(grp.surface, alpha[:, grp.contacts], check, name)
        for dst, src in zip(out, geo, strict=True):
            dst[:, grp.contacts] = src
    return out


# J_gc kinds as codes: each model declares its formula (ContactModel.jgc_kind; a subclass with
# its own jacobian is "custom" and falls back to calling it).
_PURE, _ROLL, _GENERAL, _FIXED, _OTHER = range(5)
_KIND_CODES = {"pure_rolling": _PURE, "rolling": _ROLL, "identity": _GENERAL, "empty": _FIXED}


def _jgc_kind(model: ContactModel) -> int:
    return _KIND_CODES.get(model.jgc_kind, _OTHER)


def _in_domain(dom: ChartDomain, u: float, v: float) -> bool:
    """Scalar version of ``ChartDomain.violation`` (True: inside)."""
    m = dom.margin if dom.singular else 0.0
    for a, b, per in ((u, dom.u_bounds, dom.u_periodic), (v, dom.v_bounds, dom.v_periodic)):
        if not per and (a < b[0] + m or a > b[1] - m):
            return False
    return True


class CompiledGrasp:
    """A :class:`~dexkin.grasp.Grasp` compiled for batched evaluation (module docstring).

    Args:
        grasp: serial-chain fingers, surface contacts only.

    Raises:
        UnsupportedGraspError: free fingertips, point contacts, or other finger kinds.
    """

    def __init__(self, grasp: Grasp) -> None:
        self.grasp = grasp
        m, n = grasp.m, grasp.n
        self.m, self.n, self.cdof = m, n, grasp.cdof
        chains: list[tuple[F, F, F, F]] = []  # screws (k, 6), A (k, n), g0, base
        for k, c in enumerate(grasp.contacts):
            fin = grasp.finger(c.finger)
            if not isinstance(fin, SerialChain):
                raise UnsupportedGraspError(
                    f"CompiledGrasp handles serial-chain fingers; contact {k} ({c.label}) is on "
                    f"a {type(fin).__name__} — use Grasp.kinematics (the reference path)")
            if not c.has_surface:
                raise MissingGeometryError(
                    f"CompiledGrasp needs surface contacts (J_oc needs curvature); contact {k} "
                    f"({c.label}) is a point contact — use Grasp.kinematics for G and J_h")
            full = getattr(fin, "full_chain", fin)
            Amim = np.asarray(getattr(fin, "mimic_matrix", np.eye(fin.dof)), dtype=np.float64)
            nk = full.dof if c.link is None else int(c.link)
            g0 = full.link_frame_at_zero(c.link)
            A = np.zeros((nk, n))
            A[:, grasp.columns(c.finger)] = Amim[:nk]
            chains.append((np.array(full.screws[:nk]), A, g0, np.array(fin.base)))
        self.n_max = nmax = max((s.shape[0] for s, _, _, _ in chains), default=0)
        self._screws = np.zeros((m, nmax, 6))
        self._A = np.zeros((m, nmax, n))
        self._g0_R = np.zeros((m, 3, 3))
        self._g0_p = np.zeros((m, 3))
        self._base_R = np.zeros((m, 3, 3))
        self._base_p = np.zeros((m, 3))
        for k, (S, A, g0, base) in enumerate(chains):
            self._screws[k, :S.shape[0]] = S
            self._A[k, :S.shape[0]] = A
            self._g0_R[k], self._g0_p[k] = g0[:3, :3], g0[:3, 3]
            self._base_R[k], self._base_p[k] = base[:3, :3], base[:3, 3]
        # A screw column per (contact, joint); the matrix (m, nmax, n) → (m·nmax, n) lets J_f be
        # one matmul.  The finger columns of each contact, for the block structure.
        self.finger_columns = tuple(grasp.columns(c.finger) for c in grasp.contacts)
        # Surfaces.
        obj = [c.object_chart or grasp.object_surface for c in grasp.contacts]
        self._obj_groups = _group_surfaces(obj)  # type: ignore[arg-type]
        self._fin_groups = _group_surfaces([c.surface for c in grasp.contacts])  # type: ignore[misc]
        sp = np.array([c.surface_pose for c in grasp.contacts])
        self._sp_R, self._sp_p = sp[:, :3, :3], sp[:, :3, 3]
        self._Ad_os = se3.adjoint(grasp.object_surface_pose)  # (6, 6)
        self._pairs = tuple(grasp.pair(k) for k in range(m))
        self._domains = tuple((p.object_surface.domain, p.finger_surface.domain)
                              for p in self._pairs)
        # Contact models.
        models = [c.model for c in grasp.contacts]
        self._kinds = tuple(_jgc_kind(md) for md in models)
        self.dims = tuple(md.dim for md in models)
        self.wrench_dims = grasp.wrench_dims
        self._H_rows = tuple(np.array([i for i in range(6) if md.constraint_matrix()[:, i].any()],
                                      dtype=np.intp) for md in models)
        self._uniform = len(set(self._kinds)) == 1 and len(set(self.dims)) == 1 \
            and len({tuple(h) for h in self._H_rows}) == 1
        # Block structure of J_f: one contact per finger used ⇒ J_f is block diagonal (the
        # paper's case) and its SVD is the union of the per-contact blocks' SVDs.
        names = [c.finger for c in grasp.contacts]
        self.block_diagonal = len(set(names)) == len(names)
        self._cols_idx = tuple(np.arange(s.start, s.stop) for s in self.finger_columns)
        self._uniform_blocks = len({len(c) for c in self._cols_idx}) == 1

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
        for k, (do, df) in enumerate(self._domains):
            if not (_in_domain(do, E[k][0], E[k][1]) and _in_domain(df, E[k][2], E[k][3])):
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

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, theta: ArrayLike, g_po: ArrayLike, eta: ArrayLike, *,
                 check: bool = True) -> FastKinematics:
        """J_oc, J_f, G, J_h (and the poses) at a batch of states (batch axes broadcast).

        Args:
            theta: ``(..., n)`` joint angles of all fingers, in finger order (``Grasp.columns``).
            g_po: ``(..., 4, 4)`` the object pose in the palm.
            eta: ``(..., m, 5)`` contact coordinates, in contact order.
            check: validate shapes, finiteness and chart domains (False: the lean path; bad
                input gives NaN or wrong numbers instead of an error).

        Raises:
            ShapeError: wrong shapes or non-finite values, or a result beyond double precision
                (inputs near 1e300) (``check``).
            ChartDomainError: coordinates outside a chart's domain (``check``).
        """
        if check:
            return call_guarded("CompiledGrasp.evaluate", self._evaluate, theta, g_po, eta, True)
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
        B = th.shape[0]
        m, nmax = self.m, self.n_max
        q = np.einsum("bn,mjn->bmj", th, self._A)  # (B, m, nmax) joint values of each chain
        Re, pe = _se3.screw_exp(self._screws, q)  # (B, m, nmax, 3, 3), (B, m, nmax, 3)
        R = np.broadcast_to(np.eye(3), (B, m, 3, 3))
        p = np.zeros((B, m, 3))
        S = np.zeros((B, m, 6, nmax))  # spatial columns in the base frame
        v, w = self._screws[..., :3], self._screws[..., 3:]
        for j in range(nmax):
            Rw = _se3.mv(R, np.broadcast_to(w[:, j], (B, m, 3)))
            S[..., 0:3, j] = _se3.mv(R, np.broadcast_to(v[:, j], (B, m, 3))) + _se3.cross(p, Rw)
            S[..., 3:6, j] = Rw
            R, p = _se3.compose(R, p, Re[:, :, j], pe[:, :, j])
        R, p = _se3.compose(R, p, self._g0_R, self._g0_p)  # g_base_link
        J_chain = _se3.adjoint_inv(R, p) @ S  # (B, m, 6, nmax)
        J_pf = J_chain @ self._A  # (B, m, 6, n)
        R_pl, p_pl = _se3.compose(self._base_R, self._base_p, R, p)
        return R_pl, p_pl, J_pf

    def _evaluate_flat(self, th: F, g_po: F, eta: F, check: bool) -> FastKinematics:
        B, m, n = th.shape[0], self.m, self.n
        R_pl, p_pl, J_pf = self._forward_kinematics(th)
        # The object in each link frame, from the kinematics (not from η), as the reference.
        Ri, pi = _se3.inverse(R_pl, p_pl)
        R_po, p_po = g_po[:, None, :3, :3], g_po[:, None, :3, 3]
        R_lo, p_lo = _se3.compose(Ri, pi, R_po, p_po)  # (B, m, ...)
        # Contact geometry, batched per surface group.
        obj = _stacked_geometry(self._obj_groups, eta[..., 0:2], check, "alpha_o (eta[..., 0:2])")
        fin = _stacked_geometry(self._fin_groups, eta[..., 2:4], check, "alpha_f (eta[..., 2:4])")
        psi = eta[..., 4]
        cps, sps = np.cos(psi), np.sin(psi)
        Rp = np.empty((B, m, 2, 2))
        Rp[..., 0, 0] = cps
        Rp[..., 0, 1] = -sps
        Rp[..., 1, 0] = -sps
        Rp[..., 1, 1] = -cps
        Rc = np.zeros((B, m, 3, 3))  # R_{c_f c_o}
        Rc[..., :2, :2] = Rp
        Rc[..., 2, 2] = -1.0
        # J_c (eq. 4): [−Ad_{g_oco} Γ_o, Ad_{g_oco g_cfco} Γ_f, Ad_{g_oco} e_6], in the object
        # frame (Ad of the object surface's pose).
        Ad_oco = _se3.adjoint(obj.frame, obj.point)
        Ad_ocf = _se3.adjoint(obj.frame @ Rc, obj.point)
        J_c = np.empty((B, m, 6, 5))
        J_c[..., 0:2] = -(Ad_oco @ _frame_velocity_map(obj))
        J_c[..., 2:4] = Ad_ocf @ _frame_velocity_map(fin)
        J_c[..., 4] = Ad_oco[..., :, 5]
        J_c = self._Ad_os @ J_c
        J_gc = self._contact_jacobians(eta, obj, fin, Rp)
        # Contact frames in the link: g_{l c_f} = g_{l s} g_{f c_f}.
        R_lc, p_lc = _se3.compose(self._sp_R, self._sp_p, fin.frame, fin.point)
        Ad_lo = _se3.adjoint(R_lo, p_lo)  # (B, m, 6, 6)
        # J_oc.
        c = 6 + self.cdof
        if self._uniform:
            d = self.dims[0]
            J_oc = np.zeros((B, m, 6, c))
            J_oc[..., :6] = Ad_lo
            if d:
                blk = -(Ad_lo @ (J_c @ J_gc[0]))  # (B, m, 6, d) with J_gc stacked
                J_oc[..., 6:] = np.einsum("bmid,mk->bmikd", blk, np.eye(m)).reshape(B, m, 6,
                                                                                   m * d)
            J_gc_t = tuple(J_gc[0][:, k] for k in range(m))
        else:
            J_oc = np.zeros((B, m, 6, c))
            J_oc[..., :6] = Ad_lo
            col = 6
            for k in range(m):
                d = self.dims[k]
                if d:
                    J_oc[:, k, :, col:col + d] = -(Ad_lo[:, k] @ (J_c[:, k] @ J_gc[k]))
                col += d
            J_gc_t = tuple(J_gc)
        J_oc_flat = J_oc.reshape(B, 6 * m, c)
        J_f = J_pf.reshape(B, 6 * m, n)
        # G and J_h (eq. 12): Gᵀ rows H_i Ad_{g_{c_i o}}, J_h rows H_i Ad_{g_{l_i c_i}}⁻¹ J_{p l_i}.
        Ad_lc_inv = _se3.adjoint_inv(R_lc, p_lc)
        Ad_co = Ad_lc_inv @ Ad_lo
        AJ = Ad_lc_inv @ J_pf
        if self._uniform:
            H = self._H_rows[0]
            GT = Ad_co[:, :, H, :].reshape(B, m * len(H), 6)
            J_h = AJ[:, :, H, :].reshape(B, m * len(H), n)
        else:
            GT = np.concatenate([Ad_co[:, k, self._H_rows[k], :] for k in range(m)], axis=1)
            J_h = np.concatenate([AJ[:, k, self._H_rows[k], :] for k in range(m)], axis=1)
        G = np.swapaxes(GT, -1, -2)
        R_pc, p_pc = _se3.compose(R_pl, p_pl, R_lc, p_lc)
        return FastKinematics(J_oc_flat, J_f, G, J_h, J_pf, _se3.homogeneous(R_pl, p_pl),
                              _se3.homogeneous(R_lo, p_lo), _se3.homogeneous(R_pc, p_pc), J_c,
                              J_gc_t)

    def _contact_jacobians(self, eta: F, obj: SurfaceGeometry, fin: SurfaceGeometry,
                           Rp: F) -> list[F] | tuple[F, ...]:
        """J_gc (eq. 1) per contact; stacked ``[(B, m, 5, d)]`` when the models are uniform."""
        m = eta.shape[1]
        kinds = set(self._kinds)
        if self._uniform and kinds <= {_PURE, _ROLL, _GENERAL, _FIXED}:
            kind = self._kinds[0]
            return [_jgc_builtin(kind, obj, fin, Rp)]
        out: list[F] = []
        for k in range(m):
            kind = self._kinds[k]
            if kind == _OTHER:
                out.append(np.asarray(self.grasp.contacts[k].model.jacobian(
                    self._pairs[k], eta[:, k]), dtype=np.float64))
            else:
                sub = SurfaceGeometry(*(x[:, k] for x in obj))
                subf = SurfaceGeometry(*(x[:, k] for x in fin))
                out.append(_jgc_builtin(kind, sub, subf, Rp[:, k]))
        return out

    def pair(self, k: int) -> ContactPair:
        """The reference ContactPair of contact k."""
        return self._pairs[k]


def _frame_velocity_map(geo: SurfaceGeometry) -> F:
    """Γ(α) ``(..., 6, 2)``: body velocity of the Gauss frame per unit α̇."""
    KM = geo.curvature @ geo.metric
    G = np.zeros(geo.metric.shape[:-2] + (6, 2))
    G[..., 0:2, :] = geo.metric
    G[..., 3, :] = -KM[..., 1, :]
    G[..., 4, :] = KM[..., 0, :]
    G[..., 5, :] = np.matmul(geo.torsion[..., None, :], geo.metric)[..., 0, :]
    return G


def _jgc_builtin(kind: int, obj: SurfaceGeometry, fin: SurfaceGeometry, Rp: F) -> F:
    """J_gc of the built-in models (same formulas as dexkin.contact.models)."""
    batch = Rp.shape[:-2]
    if kind == _FIXED:
        return np.zeros(batch + (5, 0))
    if kind == _GENERAL:
        return np.broadcast_to(np.eye(5), batch + (5, 5))
    Mo, Mf = obj.metric, fin.metric
    d = 3 if kind == _ROLL else 2
    J = np.zeros(batch + (5, d))
    J[..., 0, 0] = 1.0
    J[..., 1, 1] = 1.0
    # M_f⁻¹ (R_ψ M_o), M_f upper triangular.
    X = Rp @ Mo
    a, b, c = Mf[..., 0, 0], Mf[..., 0, 1], Mf[..., 1, 1]
    r1 = X[..., 1, :] / c[..., None]
    J[..., 3, :2] = r1
    J[..., 2, :2] = (X[..., 0, :] - b[..., None] * r1) / a[..., None]
    row = np.matmul(fin.torsion[..., None, :], Rp)[..., 0, :] + obj.torsion
    J[..., 4, :2] = np.matmul(row[..., None, :], Mo)[..., 0, :]
    if kind == _ROLL:
        J[..., 4, 2] = 1.0
    return J
