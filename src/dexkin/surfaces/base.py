"""The Surface base class: a chart c(α) on a body, with its Gauss frame, M, K and T.

A surface is one chart ``c : U ⊂ R² → R³``, ``α = (u, v)``, in the frame of the body that
carries it.  Subclasses give ``c`` and its first and second partials (:meth:`Surface.derivatives`)
and the chart's :class:`~dexkin.surfaces.domain.ChartDomain`; :class:`Surface` computes the rest —
the normalized Gauss frame, the metric M, the curvature form K and the torsion form T by the
general (non-orthogonal) formulas of :mod:`dexkin.surfaces.geometry`, the contact frame poses,
the nearest-point projection and other charts of the same surface (:meth:`Surface.rotated`,
:meth:`Surface.second_chart`).  :class:`TransformedSurface` carries a surface by a fixed pose;
:class:`RotatedChart` is another chart of the same point set.

The value types and the domain live in :mod:`dexkin.surfaces.geometry` and
:mod:`dexkin.surfaces.domain` and are importable from here.
"""

from __future__ import annotations

import math
import weakref
from abc import ABC, abstractmethod

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import CONTACT_NEWTON_MAXITER
from dexkin._validation import as_float_array, call_guarded, first_index, guard_numerics
from dexkin.exceptions import ChartDomainError, ContactLocationError
from dexkin.surfaces.domain import ChartDomain
from dexkin.surfaces.geometry import (
    Derivatives,
    SurfaceGeometry,
    frame_pose,
    gauss_frame_geometry,
    regular_geometry,
)

__all__ = ["QUARTER_TURN_X", "SYMMETRY_TOL", "ChartDomain", "Derivatives", "RotatedChart",
           "Surface", "SurfaceGeometry", "TransformedSurface", "frame_pose",
           "gauss_frame_geometry"]

F = NDArray[np.float64]

#: The turn of :meth:`Surface.second_chart`: a quarter turn about x, which moves the poles
#: u = ±π/2 of a polar chart onto its equator.
QUARTER_TURN_X: F = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])

#: How far (relative to the length scale, and in 1 − cos of the normals' angle) the sampled
#: points of a surface may move under a rotation that :meth:`Surface.rotated` accepts as a
#: symmetry: rounding level, so that the turned chart's points lie on the surface to ~1e-12.
SYMMETRY_TOL: float = 1e-12

#: Samples per coordinate of the symmetry check, and the range sampled for unbounded coordinates.
_SYMMETRY_SAMPLES = 9
_SYMMETRY_EXTENT = 3.0
#: Samples per coordinate of the default starting guess of :meth:`Surface.project`, the points
#: compared at a time, and the grids' chart points per surface (computed once).
_START_GRID = 17
_START_CHUNK = 4096
_START_CACHE: weakref.WeakKeyDictionary[Surface, tuple[F, F]] = weakref.WeakKeyDictionary()


class Surface(ABC):
    """A chart of a smooth surface on a rigid body, in that body's frame.

    Subclasses implement :meth:`derivatives` (the chart and its first and second partials) and
    set :attr:`domain`; they may override :meth:`project` with a closed form.  Everything else —
    Gauss frame, M, K, T, poses of the contact frame — is computed here, batched over α.
    """

    #: Where the chart is defined; subclasses set it.
    domain: ChartDomain = ChartDomain()

    # ----------------------------------------------------------------- to implement
    @abstractmethod
    def derivatives(self, alpha: ArrayLike) -> Derivatives:
        """Chart and partial derivatives at ``alpha (..., 2)`` (no domain check)."""

    @property
    @abstractmethod
    def length_scale(self) -> float:
        """A characteristic length (for relative tolerances and curvature scales)."""

    @property
    def bounding_radius(self) -> float | None:
        """The largest distance of a point of the surface from its frame's origin.

        None (this default) when the surface is unbounded or no bound is known; the planners'
        workspace check then does not judge contacts on it.
        """
        return None

    def kernel_chart(self) -> tuple[str, tuple[float, float, float]] | None:
        """The closed-form chart the compiled kernel evaluates for this surface, if any.

        ``(name, params)`` with a chart name of ``dexkin.fast.kernels.constants.CHART_CODES``
        and its three parameters; None (this default) when the kernel has no closed form for
        the surface: a grasp with it then runs on the NumPy path of :mod:`dexkin.fast`.
        """
        return None

    # ----------------------------------------------------------------- validation
    def check_alpha(self, alpha: ArrayLike, name: str = "alpha") -> F:
        """Validate surface coordinates: shape ``(..., 2)``, finite, inside :attr:`domain`.

        Raises:
            ShapeError: wrong shape or non-finite values.
            ChartDomainError: a point outside the chart's domain or too near a singular curve.
        """
        a = as_float_array(alpha, (2,), name)
        bad = self.domain.violation(a)
        if np.any(bad):
            idx = first_index(bad)
            hint = (" (the chart is singular there; switch to another chart of the surface "
                    "with Surface.second_chart and contact.rechart)"
                    ) if self.domain.singular else ""
            raise ChartDomainError(
                f"{name} = {a[idx].tolist()} at batch index {idx} is outside the chart domain of "
                f"{self!r}: expected {self.domain.describe()}{hint}"
            )
        return a

    # ----------------------------------------------------------------- geometry
    @guard_numerics
    def point(self, alpha: ArrayLike) -> F:
        """``c(α)``, ``(..., 2) -> (..., 3)``."""
        return self.derivatives(self.check_alpha(alpha)).c

    def geometry(self, alpha: ArrayLike, name: str = "alpha", *,
                 check: bool = True) -> SurfaceGeometry:
        """Gauss frame, M, K, T at ``alpha (..., 2)`` (see module docstring for definitions).

        Args:
            alpha: ``(..., 2)`` chart coordinates.
            name: how ``alpha`` is called in error messages.
            check: validate ``alpha`` (shape, finiteness, the chart's domain) and refuse points
                where the chart is singular, under the numeric guard of the public API.  False
                is the lean path for callers that built ``alpha`` themselves (a float64
                ``(..., 2)`` array): the same formulas, no checks (a bad point gives NaN or inf).

        Raises:
            ChartDomainError: (check) outside the domain, or where ``c_u × c_v`` vanishes.
        """
        if not check:
            a = np.asarray(alpha, dtype=np.float64)
            return gauss_frame_geometry(self.derivatives(a), a.shape[:-1])
        return call_guarded("Surface.geometry", self._checked_geometry, alpha, name)

    def _checked_geometry(self, alpha: ArrayLike, name: str) -> SurfaceGeometry:
        a = self.check_alpha(alpha, name)
        d = self.derivatives(a)
        return regular_geometry(d, self, a)

    @guard_numerics
    def frame(self, alpha: ArrayLike) -> F:
        """Normalized Gauss frame ``(..., 3, 3)`` (columns x, y, z)."""
        return self.geometry(alpha).frame

    @guard_numerics
    def normal(self, alpha: ArrayLike) -> F:
        """Unit normal z ``(..., 3)``."""
        return self.geometry(alpha).frame[..., :, 2]

    @guard_numerics
    def metric(self, alpha: ArrayLike) -> F:
        """Metric M ``(..., 2, 2)``."""
        return self.geometry(alpha).metric

    @guard_numerics
    def curvature(self, alpha: ArrayLike) -> F:
        """Curvature form K ``(..., 2, 2)``."""
        return self.geometry(alpha).curvature

    @guard_numerics
    def torsion(self, alpha: ArrayLike) -> F:
        """Torsion form T ``(..., 2)``."""
        return self.geometry(alpha).torsion

    @guard_numerics
    def contact_frame_pose(self, alpha: ArrayLike) -> F:
        """Pose ``g_{b c}(α) = ([x y z](α), c(α))`` of the Gauss frame in the body.

        ``(..., 2) -> (..., 4, 4)``.
        """
        geo = self.geometry(alpha)
        return frame_pose(geo.frame, geo.point)

    # ----------------------------------------------------------------- inverse chart
    @guard_numerics
    def initial_alpha(self, p: F) -> F:
        """A starting guess ``(..., 2)`` for :meth:`project`; subclasses improve on it.

        Default: the nearest point of a 17 × 17 grid over the domain (unbounded coordinates
        sampled in ±3), so that Newton starts on the right part of a closed surface.
        """
        p = as_float_array(p, (3,), "p")
        grid = _START_CACHE.get(self)
        if grid is None:
            starts = self._sample_alphas(_START_GRID)
            grid = (starts, self.derivatives(starts).c)
            _START_CACHE[self] = grid
        starts, pts = grid
        flat = p.reshape(-1, 3)
        best = np.empty(len(flat), dtype=np.intp)
        for i in range(0, len(flat), _START_CHUNK):  # bounded memory for large batches
            diff = flat[i:i + _START_CHUNK, None, :] - pts[None, :, :]
            d2 = np.einsum("ijk,ijk->ij", diff, diff)
            best[i:i + _START_CHUNK] = np.argmin(np.where(np.isfinite(d2), d2, np.inf), axis=1)
        return starts[best].reshape(p.shape[:-1] + (2,))

    @guard_numerics
    def project(self, p: ArrayLike, *, strict: bool = True) -> F:
        """Chart coordinates ``(..., 2)`` of the point of the surface nearest to ``p (..., 3)``.

        ``p`` is in the body frame.  Closed forms where a subclass has one, otherwise damped
        Newton on ½‖c(α) − p‖² from :meth:`initial_alpha` (a local minimiser; exact for points on
        the surface).  Periodic coordinates are wrapped, bounded ones clamped to the domain.

        Args:
            p: ``(..., 3)`` points.
            strict: when the nearest point lies on or too near a singular curve of the chart
                (a pole), raise (True) or return the nearest regular α (False).

        Raises:
            ChartDomainError: (strict) the nearest point is at a singular point of the chart.
            ContactLocationError: Newton did not converge.
        """
        P = as_float_array(p, (3,), "p")
        return self._finish_projection(self._project_raw(P), strict=strict)

    def _finish_projection(self, alpha: F, *, strict: bool) -> F:
        dom = self.domain
        out = dom.wrap(alpha)
        if strict and dom.singular and np.any(dom.violation(out)):
            idx = first_index(dom.violation(out))
            raise ChartDomainError(
                f"the point nearest to p is at alpha = {out[idx].tolist()} (batch index {idx}), "
                f"on or next to a singular curve of the chart of {self!r} (expected "
                f"{dom.describe()}); use another chart there (Surface.second_chart)")
        return dom.clamp(out)

    def _project_raw(self, P: F) -> F:
        """Nearest-point chart coordinates (unwrapped, unclamped); damped Newton by default."""
        return self._newton_project(P, self.domain.clamp(self.initial_alpha(P)))

    def _newton_project(self, P: F, alpha: F) -> F:
        """Damped Newton on ½‖c(α) − P‖² from ``alpha`` (inside the domain)."""
        scale = self.length_scale

        def cost(a: F) -> F:
            r = self.derivatives(a).c - P
            return 0.5 * np.einsum("...k,...k->...", r, r)

        step_norm = np.full(P.shape[:-1], np.inf)
        f0 = cost(alpha)
        for _ in range(CONTACT_NEWTON_MAXITER):
            d = self.derivatives(alpha)
            r = d.c - P
            J = np.stack([d.c_u, d.c_v], axis=-1)  # (..., 3, 2)
            g = np.einsum("...ki,...k->...i", J, r)
            JtJ = np.einsum("...ki,...kj->...ij", J, J)
            H = JtJ.copy()
            H[..., 0, 0] += np.einsum("...k,...k->...", r, d.c_uu)
            H[..., 0, 1] += np.einsum("...k,...k->...", r, d.c_uv)
            H[..., 1, 0] += np.einsum("...k,...k->...", r, d.c_uv)
            H[..., 1, 1] += np.einsum("...k,...k->...", r, d.c_vv)
            # Gauss–Newton where the Hessian is not positive definite.
            detH = H[..., 0, 0] * H[..., 1, 1] - H[..., 0, 1] ** 2
            gn = (detH <= 0) | (H[..., 0, 0] <= 0)
            H = np.where(gn[..., None, None], JtJ + 1e-12 * scale**2 * np.eye(2), H)
            step = -np.linalg.solve(H, g[..., None])[..., 0]
            # Backtracking on the distance, staying inside the domain.
            t = np.ones(P.shape[:-1])
            for _ in range(40):
                trial = self.domain.clamp(alpha + t[..., None] * step)
                f1 = cost(trial)
                ok = f1 <= f0 + 1e-30 * scale**2
                if np.all(ok):
                    break
                t = np.where(ok, t, 0.5 * t)
            new = self.domain.clamp(alpha + t[..., None] * step)
            step_norm = np.linalg.norm(new - alpha, axis=-1)
            alpha, f0 = new, cost(new)
            if np.all(step_norm < 1e-13 * max(1.0, scale)):
                break
        else:
            if np.any(step_norm > 1e-8 * max(1.0, scale)):
                raise ContactLocationError(
                    f"projection onto {self!r} did not converge in {CONTACT_NEWTON_MAXITER} "
                    f"iterations (last step {float(np.max(step_norm)):.3g})", residual=step_norm)
        return alpha

    def transformed(self, pose: ArrayLike) -> TransformedSurface:
        """The surface carried by a fixed pose ``(4, 4)``: ``c'(α) = R c(α) + p``."""
        from dexkin.lie import se3

        g = se3.check_transform(pose, "pose")
        if g.shape != (4, 4):
            from dexkin.exceptions import ShapeError

            raise ShapeError(f"pose must be one transform of shape (4, 4); got shape {g.shape}")
        return TransformedSurface(self, g[:3, :3], g[:3, 3])

    def rotated(self, R: ArrayLike) -> Surface:
        """Another chart of the same surface (same points, same body frame, outward normal).

        The chart's parameter domain is turned by the rotation ``R (3, 3)``, not the body:

        * for the ellipsoid family (sphere, spheroid, ellipsoid), whose chart is ``D s(α)`` with
          ``s`` the unit sphere's angle chart and ``D = diag(a, b, c)``, the new chart is
          ``c'(α) = D R s(α) = (D R D⁻¹) c(α)`` — for a sphere ``R c(α)`` — with its poles at
          ``D R (0, 0, ±1)``;
        * for other surfaces ``c'(α) = R c(α)``, which is the same surface only when R is a
          symmetry of it (a rotation about the axis of a plane, cylinder or torus, a half turn
          that flips the axis of a cylinder or torus): that is checked on a grid of the chart's
          points (each mapped point must lie on the surface with the same normal, to
          :data:`SYMMETRY_TOL`; unbounded coordinates are sampled in ±3).

        To move a body use :meth:`transformed` instead.

        Raises:
            InvalidRotationError: R is not a rotation matrix.
            SurfaceDefinitionError: R is not a symmetry of a surface outside the ellipsoid
                family (``R c(α)`` would be another body).
        """
        return RotatedChart(self, as_float_array(R, (3, 3), "R", batch=False))

    def second_chart(self) -> Surface | None:
        """A chart of the same surface that is regular on this chart's singular curves.

        It is ``self.rotated(QUARTER_TURN_X)``, for charts that have singular curves (the poles
        u = ±π/2 of the polar charts: its poles lie on this chart's equator), and None for
        charts without singular curves (none is needed) or when the turn is not a chart of the
        same surface (a parametric surface without that symmetry: a contact then stops at the
        pole).  :func:`dexkin.trajectory.simulate` switches to it near a pole.
        """
        if not self.domain.singular:
            return None
        from dexkin.exceptions import SurfaceDefinitionError

        try:
            return self.rotated(QUARTER_TURN_X)
        except SurfaceDefinitionError:
            return None

    def _turn_map(self, R: F) -> F:
        """The linear map A ``(3, 3)`` with ``A(S) = S`` of the chart turned by R (see rotated).

        Raises:
            SurfaceDefinitionError: R is not a symmetry of the surface.
        """
        from dexkin.exceptions import SurfaceDefinitionError

        axes = _ellipsoid_axes(self)
        if axes is not None:
            return axes[:, None] * R / axes[None, :]  # D R D⁻¹
        defect = self._symmetry_defect(R)
        if not defect <= SYMMETRY_TOL:
            raise SurfaceDefinitionError(
                f"{self!r}: the turn R = {np.round(R, 6).tolist()} is not a symmetry of the "
                f"surface (sampled points move {defect:.3g} off it, relative to its length "
                "scale), so R c(α) would be another body, not another chart of this one; use "
                "Surface.transformed(pose) to move a body")
        return R

    def _symmetry_defect(self, R: F) -> float:
        """How far R moves sampled points of the surface off it (the check of :meth:`rotated`).

        The larger of the distance (relative to the length scale) from ``R c(α)`` to the
        surface and ``1 − n(α')·R n(α)`` (normals), over a grid of α; inf when a sampled point
        cannot be projected back.
        """
        from dexkin.exceptions import ContactLocationError

        alpha = self._sample_alphas(_SYMMETRY_SAMPLES)
        d = self.derivatives(alpha)
        try:
            geo = regular_geometry(d, self, alpha)
        except ChartDomainError:
            return math.inf
        q = geo.point @ R.T
        nq = geo.frame[..., :, 2] @ R.T
        if not np.all(np.isfinite(q)):
            return math.inf
        try:
            back = self._project_raw(q)
        except ContactLocationError:
            return math.inf
        back = self.domain.clamp(self.domain.wrap(back))
        try:
            geo2 = self.geometry(back)
        except ChartDomainError:
            return math.inf
        dist = np.linalg.norm(geo2.point - q, axis=-1) / self.length_scale
        turn = 1.0 - np.einsum("ik,ik->i", geo2.frame[..., :, 2], nq)
        worst = float(np.max(np.maximum(dist, turn)))
        return worst if math.isfinite(worst) else math.inf

    def _sample_alphas(self, n: int) -> F:
        """An n × n grid ``(n², 2)`` over the domain (inside singular margins, ±3 if unbounded)."""
        axes = []
        dom = self.domain
        m = 10 * dom.margin if dom.singular else 0.0
        for b, per in ((dom.u_bounds, dom.u_periodic), (dom.v_bounds, dom.v_periodic)):
            if per:
                axes.append(np.linspace(b[0], b[1], n + 1)[:-1])
            else:
                lo = b[0] + m if math.isfinite(b[0]) else -_SYMMETRY_EXTENT
                hi = b[1] - m if math.isfinite(b[1]) else _SYMMETRY_EXTENT
                axes.append(np.linspace(lo, hi, n))
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 2)


class TransformedSurface(Surface):
    """``c'(α) = R c(α) + p``: a base surface carried by a fixed rigid transform (R, p).

    It places a surface given in its own frame into a body frame: the same shape, moved — a
    different point set unless (R, p) is a symmetry of the surface.  (Another chart of the same
    point set is :meth:`Surface.rotated`.)
    """

    def __init__(self, base: Surface, R: F, p: ArrayLike | None = None) -> None:
        from dexkin.lie import so3

        self.base = base
        self.R = so3.check_rotation(as_float_array(R, (3, 3), "R", batch=False), "R").copy()
        self.p = np.zeros(3) if p is None else as_float_array(p, (3,), "p", batch=False).copy()
        self.domain = base.domain

    @property
    def length_scale(self) -> float:
        """The base surface's length scale."""
        return self.base.length_scale

    @property
    def bounding_radius(self) -> float | None:
        """The base's bound plus ‖p‖ (the rotation keeps distances to the origin)."""
        r = self.base.bounding_radius
        return None if r is None else r + float(np.linalg.norm(self.p))

    def derivatives(self, alpha: ArrayLike) -> Derivatives:
        """Transformed chart and derivatives."""
        d = self.base.derivatives(alpha)
        moved = [np.einsum("ij,...j->...i", self.R, x) for x in d]
        return Derivatives(moved[0] + self.p, *moved[1:])

    def _project_raw(self, P: F) -> F:
        """Project through the base surface's (possibly closed-form) projection."""
        return self.base._project_raw(np.einsum("ji,...j->...i", self.R, P - self.p))

    def rotated(self, R: ArrayLike) -> Surface:
        """Another chart of this placed surface, turned by ``R`` about this surface's frame.

        The base surface's chart turned by ``R₀ᵀ R R₀`` (its own frame), carried by (R₀, p).
        """
        from dexkin.lie import so3

        Rm = so3.check_rotation(as_float_array(R, (3, 3), "R", batch=False), "R")
        return TransformedSurface(self.base.rotated(self.R.T @ Rm @ self.R), self.R, self.p)

    def __repr__(self) -> str:
        return (f"{type(self).__name__}({self.base!r}, R={np.round(self.R, 6).tolist()}, "
                f"p={np.round(self.p, 6).tolist()})")


class RotatedChart(Surface):
    """Another chart of a base surface: ``c'(α) = A c(α)``, the parameter domain turned by R.

    Made by :meth:`Surface.rotated`.  ``A`` carries the surface onto itself: ``D R D⁻¹`` for the
    ellipsoid family (chart ``D s(α)``, s the unit sphere's), R itself (a symmetry) for other
    surfaces.  Same domain and length scale as the base; Gauss frame, M, K, T from the base
    class's general formulas.

    Attributes:
        base: the surface whose chart is turned.
        R: ``(3, 3)`` the turn.
        A: ``(3, 3)`` the linear map ``c'(α) = A c(α)`` (a rotation unless the base is a
            non-spherical ellipsoid or spheroid).
    """

    def __init__(self, base: Surface, R: F) -> None:
        from dexkin.lie import so3

        self.base = base
        self.R = so3.check_rotation(as_float_array(R, (3, 3), "R", batch=False), "R").copy()
        self.A = base._turn_map(self.R)
        self._A_inv = np.linalg.inv(self.A)
        self._isometry = bool(np.max(np.abs(self.A.T @ self.A - np.eye(3))) <= 1e-14)
        self.domain = base.domain

    @property
    def length_scale(self) -> float:
        """The base surface's length scale."""
        return self.base.length_scale

    @property
    def bounding_radius(self) -> float | None:
        """The base's (the same point set)."""
        return self.base.bounding_radius

    def derivatives(self, alpha: ArrayLike) -> Derivatives:
        """``A`` times the base chart and its partials."""
        d = self.base.derivatives(alpha)
        return Derivatives(*(np.einsum("ij,...j->...i", self.A, x) for x in d))

    def _project_raw(self, P: F) -> F:
        """Nearest-point coordinates through the base's projection.

        Exact when A is a rotation (a symmetry); otherwise the base's projection of ``A⁻¹ P``
        (exact for points on the surface) starts Newton for the nearest point.
        """
        if self._isometry:
            return self.base._project_raw(np.einsum("ji,...j->...i", self.A, P))
        start = self.base._project_raw(np.einsum("ij,...j->...i", self._A_inv, P))
        return self._newton_project(P, self.domain.clamp(self.domain.wrap(start)))

    def rotated(self, R: ArrayLike) -> Surface:
        """The base's chart turned by ``R`` after this chart's turn (``R · self.R``)."""
        from dexkin.lie import so3

        Rm = so3.check_rotation(as_float_array(R, (3, 3), "R", batch=False), "R")
        return RotatedChart(self.base, Rm @ self.R)

    def __repr__(self) -> str:
        return f"RotatedChart({self.base!r}, R={np.round(self.R, 6).tolist()})"


def _ellipsoid_axes(surface: Surface) -> F | None:
    """The semi-axes ``(a, b, c)`` of a built-in ellipsoid chart, else None.

    That is, when the chart is ``diag(a, b, c) s(α)`` (Sphere, Spheroid, Ellipsoid and
    subclasses that keep its chart).
    """
    from dexkin.surfaces.ellipsoid import Ellipsoid  # lazy: ellipsoid imports this module

    if isinstance(surface, Ellipsoid) and type(surface).derivatives is Ellipsoid.derivatives:
        return np.array([surface.a, surface.b, surface.c], dtype=np.float64)
    return None
