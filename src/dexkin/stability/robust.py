"""Robust grasp quality: force-closure probability and ε under contact and pose uncertainty.

:func:`robust_quality` draws ``n_samples`` perturbed copies of one grasp (:class:`Uncertainty`,
seeded), computes the Ferrari–Canny ε of every copy at once on the batched core
(:func:`~dexkin.stability.epsilon_batch`: one batched
:class:`~dexkin.stability.ContactSystem` of shape ``(n_samples,)``, no per-sample Python loop;
the L1 expanding polytopes may start warm from the nominal grasp's rows, the same ε: module doc
of :mod:`dexkin.stability.batched`) and reports, each with its Monte-Carlo error
(:class:`RobustQuality`):

* the **force-closure probability** ``P̂ = k / n``, k the samples with ``ε > FORCE_CLOSURE_TOL``
  (the origin strictly inside the linearized wrench hull: force closure with the linearized
  cones, the verdict of :func:`~dexkin.stability.force_closure` except within the tolerances of
  the boundary), with its binomial standard error ``√(P̂(1 − P̂)/n)`` and the Wilson score
  interval at :data:`CONFIDENCE` (which stays informative at ``P̂ = 0`` or 1);
* the **mean ε** with its standard error ``s/√n`` (s the sample standard deviation);
* the **5th-percentile ε** (``numpy.percentile``, linear interpolation) with the
  distribution-free **order-statistic interval** at :data:`CONFIDENCE`: ``[x_(l), x_(u)]`` of the
  sorted samples, l and u the ``(1 ∓ CONFIDENCE)/2`` quantiles of Binomial(n, 0.05) (plus one
  for u), because the number of samples below the true percentile is Binomial(n, 0.05).

ε is that of :func:`~dexkin.stability.ferrari_canny` (L1 by default, ``norm="linf"``), signed
(≤ 0 when not force closure), or ``max(ε, 0)`` with ``positive_part=True`` (faster on samples
that are not force closure: module doc of :mod:`dexkin.stability.batched`).

**The perturbation of a sample** (object frame O, contact frames C_i with z into the object; the
characteristic length L stays the nominal one, so every sample is measured in the same units):

1. contact point ``p_i += σ_p (ξ₁ x_i + ξ₂ y_i) + σ_3 ξ₃`` (``x_i, y_i`` the nominal tangent
   axes, ``ξ₃ ∈ R³``; all ξ standard normal);
2. contact frame ``R_i ← R_i exp(θ (cos φ, sin φ, 0)^)``, ``θ = σ_n ξ``, φ uniform on [0, 2π):
   the normal turns by |θ| about a random tangent axis (``|θ|`` is half-normal, the normal's
   tilt has mean σ_n √(2/π));
3. object pose: every frame ``g_{o c_i} ← δ g_{o c_i}`` with one ``δ = (exp(σ_r ξ_r^),
   σ_t ξ_t)`` per sample (``ξ_r, ξ_t ∈ R³``): the contacts move rigidly relative to the
   object's origin, as when the object sits at a pose off by δ⁻¹ under fixed fingertips;
4. friction, per contact: ``μ' = max(μ (1 + σ_μ ξ), 0)`` (``friction_mode="relative"``) or
   ``max(μ + σ_μ ξ, 0)`` (``"absolute"``): clipped at 0, so P(μ' = 0) = Φ(−1/σ_μ) (relative) is
   a point mass at a frictionless-like cone, not a negative μ.  Frictionless and fixed contacts
   have no μ to perturb; a soft finger's γ is kept.

All random numbers are drawn in that order with fixed shapes whatever σ are zero (so a seed
gives the same ξ for every uncertainty, and ``Uncertainty()`` reproduces the deterministic ε
exactly).

**How a sample's μ reaches the batched core.**  A ContactSystem holds one friction model per
contact for the whole batch.  The cone edges ``s_k = (μ cos 2πk/n, μ sin 2πk/n, 1)`` are linear
in their tangential part, so the edge wrenches of μ' equal those of a model with μ = 1 whose
frame's tangent columns are scaled by μ': ``G_s s_k(μ') = G_s diag(μ', μ', 1) s_k(1)``.  When
``σ_μ > 0`` the batched system is built that way (μ' capped at
:data:`~dexkin.stability.MU_SATURATION`); its "frames" are then not rotations, which only the edge
wrenches ever see.  :func:`sample_contacts` returns the honest frames and μ' per sample, from
which tests rebuild each sample's grasp one by one (tests/stability/test_robust.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import FORCE_CLOSURE_TOL
from dexkin._validation import as_strict_int
from dexkin.exceptions import ArgumentError
from dexkin.grasp.grasp import GraspKinematics
from dexkin.lie import se3, so3
from dexkin.stability.closure import _system
from dexkin.stability.friction import MU_SATURATION, ContactFrictionModel, FrictionSpec
from dexkin.stability.quality import HullNorm, _check_hull_arguments
from dexkin.stability.wrenches import ContactSystem

__all__ = ["CONFIDENCE", "MAX_ROBUST_SAMPLES", "FrictionMode", "RobustQuality", "SampledContacts",
           "Uncertainty", "robust_quality", "sample_contacts"]

F = NDArray[np.float64]

#: How the friction standard deviation applies: to μ/μ_nominal or to μ itself (module doc).
FrictionMode = Literal["relative", "absolute"]

#: Confidence level of every interval :func:`robust_quality` reports.
CONFIDENCE: float = 0.95

#: Most samples :func:`robust_quality` draws: the batched core holds ``n × Σ n_gen,i × 6``
#: wrenches (1e5 samples of 4 contacts with 8-edge cones: 150 MB).
MAX_ROBUST_SAMPLES: int = 100_000

#: The percentile of ε reported (``epsilon_p05``).
PERCENTILE: float = 5.0

_SIGMAS = ("position", "position_3d", "normal", "friction", "pose_translation", "pose_rotation")


def _sigma(value: object, name: str) -> float:
    """A standard deviation: a real, finite number ≥ 0 (else ArgumentError naming it)."""
    ok = (not isinstance(value, bool | np.bool_ | str | bytes) and value is not None
          and np.ndim(value) == 0 and np.isrealobj(value)  # type: ignore[arg-type]
          and np.asarray(value).dtype.kind in "iuf")
    x = float(value) if ok else math.nan  # type: ignore[arg-type]
    if not (ok and math.isfinite(x) and x >= 0):
        raise ArgumentError(f"Uncertainty.{name} must be a finite number ≥ 0 (a standard "
                            f"deviation); got {value!r}")
    return x


@dataclass(frozen=True)
class Uncertainty:
    """Standard deviations of a grasp's uncertain quantities (module doc, steps 1–4).

    Attributes:
        position: σ_p (m) of the contact point along each nominal tangent axis (isotropic in
            the tangent plane).
        position_3d: σ_3 (m) of an isotropic 3-D displacement of the contact point.
        normal: σ_n (rad) of the rotation of the contact frame about a random tangent axis.
        friction: σ_μ of μ, relative (a fraction of μ) or absolute (``friction_mode``); μ' is
            clipped at 0.
        friction_mode: ``"relative"`` (default) or ``"absolute"``.
        pose_translation: σ_t (m) per axis of the object's position error.
        pose_rotation: σ_r (rad) per axis of the object's rotation-vector error.
    """

    position: float = 0.0
    position_3d: float = 0.0
    normal: float = 0.0
    friction: float = 0.0
    friction_mode: FrictionMode = "relative"
    pose_translation: float = 0.0
    pose_rotation: float = 0.0

    def __post_init__(self) -> None:
        for name in _SIGMAS:
            object.__setattr__(self, name, _sigma(getattr(self, name), name))
        if not isinstance(self.friction_mode, str) or self.friction_mode not in ("relative",
                                                                                 "absolute"):
            raise ArgumentError(f"Uncertainty.friction_mode must be 'relative' or 'absolute'; "
                                f"got {self.friction_mode!r}")

    @property
    def is_zero(self) -> bool:
        """True when every standard deviation is 0 (every sample is the nominal grasp)."""
        return all(getattr(self, name) == 0 for name in _SIGMAS)


@dataclass(frozen=True, eq=False)
class SampledContacts:
    """The perturbed contacts of :func:`sample_contacts` (n samples, m contacts).

    Attributes:
        frames: ``(n, m, 4, 4)`` perturbed ``g_{o c_i}`` (rotations: steps 1–3 of the module doc).
        mu: ``(n, m)`` perturbed μ' ≥ 0 (step 4; the nominal μ for frictionless and fixed
            contacts, which ignore it).
        friction: the nominal friction models (kind and γ of each contact).
        length: the nominal characteristic length L (every sample's).
    """

    frames: F
    mu: F
    friction: tuple[ContactFrictionModel, ...]
    length: float

    def model(self, sample: int, contact: int) -> ContactFrictionModel:
        """Contact ``contact``'s friction model in sample ``sample`` (μ' and the nominal γ)."""
        f = self.friction[contact]
        if f.kind in ("frictionless", "fixed"):
            return f
        return ContactFrictionModel(f.kind, float(self.mu[sample, contact]), f.torsional)

    def system(self, sample: int) -> ContactSystem:
        """The unbatched ContactSystem of one sample (its own friction models)."""
        return ContactSystem(self.frames[sample],
                             tuple(self.model(sample, i) for i in range(len(self.friction))),
                             np.asarray(self.length))

    def batched_system(self, perturb_friction: bool) -> ContactSystem:
        """``(n,)`` batched ContactSystem whose edge wrenches are the samples' (module doc).

        Without ``perturb_friction`` the nominal models are used as they are.
        """
        n = self.mu.shape[0]
        length = np.full(n, self.length)
        if not perturb_friction:
            return ContactSystem(self.frames, self.friction, length)
        frames = self.frames.copy()
        models = []
        for i, f in enumerate(self.friction):
            if f.kind in ("point_with_friction", "soft_finger"):
                s = np.minimum(self.mu[:, i], MU_SATURATION)
                frames[:, i, :3, :2] *= s[:, None, None]
                models.append(ContactFrictionModel(f.kind, 1.0, f.torsional))
            else:
                models.append(f)
        return ContactSystem(frames, tuple(models), length)


def sample_contacts(system: ContactSystem, uncertainty: Uncertainty, n_samples: int,
                    seed: int) -> SampledContacts:
    """``n_samples`` perturbed copies of an unbatched ContactSystem (module doc, steps 1–4).

    Args:
        system: the nominal contacts (batch shape ``()``).
        uncertainty: the standard deviations.
        n_samples: number of samples, 2 to :data:`MAX_ROBUST_SAMPLES`.
        seed: seed of ``numpy.random.default_rng`` (an integer ≥ 0).
    """
    if not isinstance(system, ContactSystem):
        raise ArgumentError(f"expected a ContactSystem; got {type(system).__name__}")
    if system.batch_shape != ():
        raise ArgumentError(f"robust quality takes one grasp (batch shape ()); got batch shape "
                            f"{system.batch_shape}")
    if not isinstance(uncertainty, Uncertainty):
        raise ArgumentError(f"uncertainty must be an Uncertainty; got "
                            f"{type(uncertainty).__name__}")
    n = as_strict_int(n_samples, "n_samples", low=2, high=MAX_ROBUST_SAMPLES)
    sd = as_strict_int(seed, "seed", low=0)
    m = system.m
    rng = np.random.default_rng(sd)
    xi_t = rng.standard_normal((n, m, 2))
    xi_3 = rng.standard_normal((n, m, 3))
    phi = rng.uniform(0.0, 2.0 * np.pi, (n, m))
    xi_n = rng.standard_normal((n, m))
    xi_mu = rng.standard_normal((n, m))
    xi_pt = rng.standard_normal((n, 3))
    xi_pr = rng.standard_normal((n, 3))
    u = uncertainty
    R0 = system.frames[:, :3, :3]  # (m, 3, 3)
    p0 = system.frames[:, :3, 3]
    # 1. the point, in the tangent plane and in 3-D
    p = (p0 + u.position * (xi_t[..., :1] * R0[:, :, 0] + xi_t[..., 1:] * R0[:, :, 1])
         + u.position_3d * xi_3)
    # 2. the normal: a rotation by θ about the tangent axis (cos φ, sin φ, 0) of C_i
    axis = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=-1)
    R = R0 @ so3.exp((u.normal * xi_n)[..., None] * axis)
    g = se3.from_rotation_translation(R, p)  # (n, m, 4, 4)
    # 3. the object pose, one rigid δ per sample
    delta = se3.from_rotation_translation(so3.exp(u.pose_rotation * xi_pr),
                                          u.pose_translation * xi_pt)
    g = delta[:, None] @ g
    # 4. friction, clipped at 0
    mu0 = np.array([f.mu for f in system.friction])
    mu = mu0 * (1.0 + u.friction * xi_mu) if u.friction_mode == "relative" else mu0 + (
        u.friction * xi_mu)
    fixed = np.array([f.kind in ("frictionless", "fixed") for f in system.friction])
    mu = np.where(fixed, mu0, np.maximum(mu, 0.0))
    return SampledContacts(g, mu, system.friction, float(system.length))


@dataclass(frozen=True, eq=False)
class RobustQuality:
    """Result of :func:`robust_quality` (module doc for every estimate and its error).

    Attributes:
        force_closure_probability: P̂, the fraction of samples that are force closure.
        force_closure_probability_error: its binomial standard error ``√(P̂(1 − P̂)/n)``.
        force_closure_probability_interval: Wilson score interval at :data:`CONFIDENCE`.
        epsilon_mean: mean ε over the samples.
        epsilon_mean_error: its standard error ``s/√n``.
        epsilon_p05: 5th-percentile ε.
        epsilon_p05_interval: order-statistic interval of the 5th percentile at
            :data:`CONFIDENCE`.
        epsilon: ``(n,)`` the samples' ε (read-only).
        force_closure: ``(n,)`` bool, the samples' verdicts (read-only).
        by_reference: number of samples the batched core sent to the reference path.
        norm: ``"l1"`` or ``"linf"``.
        positive_part: ε is ``max(ε, 0)``.
        n_samples: number of samples.
        seed: the seed they were drawn with.
    """

    force_closure_probability: float
    force_closure_probability_error: float
    force_closure_probability_interval: tuple[float, float]
    epsilon_mean: float
    epsilon_mean_error: float
    epsilon_p05: float
    epsilon_p05_interval: tuple[float, float]
    epsilon: F
    force_closure: NDArray[np.bool_]
    by_reference: int
    norm: HullNorm
    positive_part: bool
    n_samples: int
    seed: int


def _wilson(k: int, n: int) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion k/n at :data:`CONFIDENCE`."""
    from scipy.stats import norm

    z = float(norm.ppf(0.5 + CONFIDENCE / 2))
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    lo = 0.0 if k == 0 else max(centre - half, 0.0)
    hi = 1.0 if k == n else min(centre + half, 1.0)
    return lo, hi


def _quantile_interval(x: F, q: float) -> tuple[float, float]:
    """Distribution-free interval ``[x_(l), x_(u)]`` of the q-quantile at :data:`CONFIDENCE`.

    The number of samples below the true q-quantile is Binomial(n, q): l and u (1-based order
    statistics) are its ``(1 ∓ CONFIDENCE)/2`` quantiles, u plus one, clipped to ``[1, n]``.
    """
    from scipy.stats import binom

    n = x.size
    xs = np.sort(x)
    a = (1 - CONFIDENCE) / 2
    lo = int(min(max(binom.ppf(a, n, q), 1), n))
    hi = int(min(max(binom.ppf(1 - a, n, q) + 1, 1), n))
    return float(xs[lo - 1]), float(xs[hi - 1])


def robust_quality(grasp: GraspKinematics | ContactSystem, friction: FrictionSpec,
                   uncertainty: Uncertainty, *, n_samples: int = 1000, seed: int = 0,
                   norm: HullNorm = "l1", n_edges: int = 8,
                   length: float | ArrayLike | None = None, positive_part: bool = False,
                   backend: Literal["auto", "numba", "numpy"] = "auto") -> RobustQuality:
    """Force-closure probability, mean and 5th-percentile ε of a grasp under uncertainty.

    Monte Carlo on the batched core (module doc).

    Args:
        grasp: one grasp's matrices (batch shape ``()``), or an unbatched ContactSystem.
        friction: friction per contact (None: the contacts' own; None with a ContactSystem).
        uncertainty: the standard deviations (:class:`Uncertainty`).
        n_samples: number of samples, 2 to :data:`MAX_ROBUST_SAMPLES`.
        seed: seed of the random draws (an integer ≥ 0): the same seed gives the same result.
        norm: ``"l1"`` (total normal force ≤ 1) or ``"linf"`` (each normal force ≤ 1).
        n_edges: edges of the linearized cones.
        length: characteristic length L (not with a ContactSystem), the same for every sample.
        positive_part: ε as ``max(ε, 0)`` (the fast path of :func:`epsilon_batch`).
        backend: of :func:`~dexkin.stability.epsilon_batch`.

    Raises:
        ArgumentError: a bad argument (n_samples out of range, a batched grasp, …).
        HullError: the reference path's Qhull failed on a sample (module doc of
            :mod:`dexkin.stability.quality`).
    """
    from dexkin.stability.batched import _check_backend, _epsilon
    from dexkin.stability.friction import _check_n_edges

    _check_hull_arguments(norm, False)
    if not isinstance(positive_part, bool | np.bool_):
        raise ArgumentError(f"positive_part must be True or False; got {positive_part!r}")
    system = _system(grasp, friction, length)
    sampled = sample_contacts(system, uncertainty, n_samples, seed)
    batched = sampled.batched_system(uncertainty.friction > 0)
    n_gen = _check_n_edges(n_edges)  # (checked where epsilon_batch checked them)
    chosen = _check_backend(backend)
    # the samples' expanding polytopes may start from the nominal's rows (exact either way;
    # not when every sample is the nominal: then bit for bit epsilon_batch's ε)
    res = _epsilon(batched, n_gen, False, norm, bool(positive_part), chosen, None,
                   None if uncertainty.is_zero else system)
    eps = np.asarray(res.epsilon, dtype=np.float64)
    fc = eps > FORCE_CLOSURE_TOL
    n = eps.size
    k = int(np.sum(fc))
    p = k / n
    eps.setflags(write=False)
    fc.setflags(write=False)
    return RobustQuality(
        force_closure_probability=p,
        force_closure_probability_error=math.sqrt(p * (1 - p) / n),
        force_closure_probability_interval=_wilson(k, n),
        epsilon_mean=float(np.mean(eps)),
        epsilon_mean_error=float(np.std(eps, ddof=1) / math.sqrt(n)),
        epsilon_p05=float(np.percentile(eps, PERCENTILE)),
        epsilon_p05_interval=_quantile_interval(eps, PERCENTILE / 100),
        epsilon=eps, force_closure=fc, by_reference=int(np.sum(res.by_reference)), norm=norm,
        positive_part=bool(positive_part), n_samples=n, seed=int(seed))
