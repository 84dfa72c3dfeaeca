"""The parameters of a sweep: :class:`SweepConfig`, their bounds, and their resolution.

:func:`_resolve` makes a :class:`SweepConfig` explicit (mode, the varied groups, every σ; 0
for a group held fixed) and checks it against the bounds below; the resolved configuration is
what a sweep's manifest records (:mod:`dexkin.app.sweep_manifest`) and what its chunks are
computed from (:mod:`dexkin.app.sweep`, whose docstring describes the parameters).
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass, replace
from pathlib import Path

from dexkin.exceptions import ArgumentError
from dexkin.fast.sampling import MODES, VARY_GROUPS, _bounded_repr

__all__ = ["DEFAULT_THETA_SIGMA", "FORMATS", "MAX_CHUNKS", "MAX_CHUNK_SIZE",
           "MAX_CONNECT_TIMEOUT", "MAX_SAMPLES", "MAX_SEED", "SweepConfig", "SweepSummary"]

#: The joints' σ when they vary and ``theta_sigma`` is not given.
DEFAULT_THETA_SIGMA = 0.05
#: The chunk file formats.
FORMATS = ("npz", "parquet")

#: Most samples in one sweep.
MAX_SAMPLES = 10**9
#: Most states in one chunk: they are held in memory at once, with their matrices and the
#: closure projection's (some 20–50 kB per state for the shipped hands).
MAX_CHUNK_SIZE = 100_000
#: Most chunk files in one sweep (⌈samples / chunk_size⌉).
MAX_CHUNKS = 100_000
#: Largest seed (chunk k draws from ``numpy.random.default_rng(seed + k)``).
MAX_SEED = 2**63 - 1
#: Longest wait for a scheduler address, seconds (one day).
MAX_CONNECT_TIMEOUT = 86_400.0

_SIGMA_OF = {"joints": "theta_sigma", "contacts": "eta_sigma", "pose": "pose_sigma"}
_OPTION_OF = {"theta_sigma": "--theta-sigma", "eta_sigma": "--eta-sigma",
              "pose_sigma": "--pose-sigma"}


@dataclass(frozen=True)
class SweepConfig:
    """Parameters of a sweep (stored, resolved, in its manifest; :mod:`dexkin.app.sweep`).

    Attributes:
        scenario: path of the scenario file.
        samples: number of sampled states N.
        chunk_size: states per chunk (and file).
        seed: base random seed (chunk k uses ``seed + k``; random mode only, else 0).
        theta_sigma: σ of the joint angles (rad or length): the standard deviation of the
            random perturbation, the half-width of the grid.  None: 0.05 when the joints vary.
        pose_sigma: σ of the object-pose twist coordinates (v, ω).
        eta_sigma: σ of the contact coordinates.
        format: ``"parquet"`` or ``"npz"``.
        mode: ``"random"`` (Gaussian perturbations) or ``"grid"`` (a regular grid).
        vary: the groups that vary, comma-separated among ``joints``, ``contacts``, ``pose`` (or
            ``all``); None: those whose σ is > 0.
    """

    scenario: str
    samples: int
    chunk_size: int = 10_000
    seed: int = 0
    theta_sigma: float | None = None
    pose_sigma: float | None = None
    eta_sigma: float | None = None
    format: str = "npz"
    mode: str = "random"
    vary: str | None = None


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep call did.

    Attributes:
        out: the output directory.
        chunks: chunks of the sweep.
        computed: chunks computed by this call.
        skipped: chunks already complete (resumed).
        samples: samples of the sweep.
        manipulable_fraction: fraction of the samples that are manipulable (None: no sample).
        determined_fraction: fraction kinematically determined (None: no sample).
        scheduler: what ran the chunks (``"inprocess"``, ``"local cluster (N workers, TLS on
            127.0.0.1)"``, an address, ...; ``"none"`` when there was nothing to compute).
        mode: the sampling mode.
        vary: the varied groups, comma-separated.
        closed_fraction: fraction of the samples projected onto closure (None: no sample).
            The manipulable and determined fractions are fractions of the closed samples
            (None when none is closed).
    """

    out: str
    chunks: int
    computed: int
    skipped: int
    samples: int
    manipulable_fraction: float | None
    determined_fraction: float | None
    scheduler: str = "inprocess"
    mode: str = "random"
    vary: str = "joints"
    closed_fraction: float | None = None


def _bounded_integer(value: object, name: str, low: int, high: int) -> int:
    """``value`` as an integer in ``[low, high]``, else an ArgumentError naming the option."""
    option = "--" + name.replace("_", "-")
    try:
        if isinstance(value, bool):
            raise TypeError
        v = operator.index(value)  # type: ignore[arg-type]
    except TypeError:
        v = None
    if v is None or not low <= v <= high:
        raise ArgumentError(f"{name} ({option}) must be an integer in [{low}, {high}]; got "
                            f"{_bounded_repr(value)}")
    return int(v)


def _sigma_error(name: str, value: object, expected: str) -> ArgumentError:
    return ArgumentError(f"{name} ({_OPTION_OF[name]}) must be {expected}; got "
                         f"{_bounded_repr(value)}")


def _resolve(config: SweepConfig) -> SweepConfig:
    """``config`` with everything explicit: mode, the varied groups, every σ (0 when fixed).

    Raises:
        ArgumentError: samples, chunk_size or seed not an integer within its bounds (module
            docstring), too many chunks, an unknown mode or group, a negative or non-finite σ,
            a varied group with σ = 0 (or pose/contacts without their σ), a σ > 0 for a group
            that does not vary.
    """
    samples = _bounded_integer(config.samples, "samples", 1, MAX_SAMPLES)
    chunk_size = _bounded_integer(config.chunk_size, "chunk_size", 1, MAX_CHUNK_SIZE)
    seed = _bounded_integer(config.seed, "seed", 0, MAX_SEED)
    n_chunks = -(-samples // chunk_size)
    if n_chunks > MAX_CHUNKS:
        raise ArgumentError(f"samples {samples} in chunks of chunk_size {chunk_size} make "
                            f"{n_chunks} chunk files; a sweep has at most {MAX_CHUNKS} chunks "
                            f"(--chunk-size ≥ {-(-samples // MAX_CHUNKS)})")
    mode = str(config.mode).strip().lower()
    if mode not in MODES:
        raise ArgumentError(f"mode must be one of {', '.join(MODES)}; got {config.mode!r}")
    given: dict[str, float | None] = {}
    for group, name in _SIGMA_OF.items():
        value = getattr(config, name)
        if value is not None:
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise _sigma_error(name, value, "a number ≥ 0") from None
            if not (math.isfinite(value) and value >= 0):
                raise _sigma_error(name, value, "a number ≥ 0")
        given[group] = value
    sigma: dict[str, float] = {}
    if config.vary is None:
        for group in VARY_GROUPS:
            value = given[group]
            sigma[group] = (DEFAULT_THETA_SIGMA if group == "joints" else 0.0) if value is None \
                else value
        varied = [g for g in VARY_GROUPS if sigma[g] > 0]
        if not varied:
            raise ArgumentError("nothing varies: every σ (theta_sigma, eta_sigma, pose_sigma) is 0;"
                                " give one > 0 or name the groups with vary")
    else:
        names = [v.strip().lower() for v in str(config.vary).split(",") if v.strip()]
        if names == ["all"]:
            names = list(VARY_GROUPS)
        unknown = [v for v in names if v not in VARY_GROUPS]
        if unknown or not names:
            raise ArgumentError(f"vary must name groups among {', '.join(VARY_GROUPS)} (comma-"
                                f"separated) or 'all'; got {config.vary!r}")
        varied = [g for g in VARY_GROUPS if g in names]
        for group in VARY_GROUPS:
            name, value = _SIGMA_OF[group], given[group]
            if group in varied:
                if value is None and group == "joints":
                    value = DEFAULT_THETA_SIGMA
                if not value:
                    raise _sigma_error(name, value, f"> 0 when {group} vary (the size of the "
                                                    "samples)")
                sigma[group] = value
            else:
                if value:
                    raise _sigma_error(name, value, f"0 or not given, as {group} do not vary "
                                                    f"(vary={config.vary!r}); add {group!r} to "
                                                    "vary")
                sigma[group] = 0.0
    return replace(config, scenario=str(Path(config.scenario).resolve()), mode=mode,
                   samples=samples, chunk_size=chunk_size, seed=seed if mode == "random" else 0,
                   vary=",".join(varied), theta_sigma=sigma["joints"],
                   pose_sigma=sigma["pose"], eta_sigma=sigma["contacts"])

