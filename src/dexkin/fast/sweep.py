"""Sweeps: the full pipeline over many sampled states, in chunks, resumable, on Dask.

:func:`run_sweep` samples ``samples`` states around a scenario's state, runs
:class:`~dexkin.fast.pipeline.FastPipeline` on each chunk of ``chunk_size`` states and writes
one file per chunk into ``out``:

* ``chunk-000123.parquet`` (with pyarrow) or ``chunk-000123.npz``: one row per state (columns
  below);
* ``manifest.json``: the sweep's parameters, the SHA-256 of the scenario file and of every file
  it reads, and the dexkin version (written first; a resumed sweep must match all of them).

**What varies.**  Three groups of coordinates can be sampled: ``joints`` (the n joint angles
θ), ``contacts`` (the 5 contact coordinates η of every contact, contact by contact) and
``pose`` (a twist ξ = (v, ω) applied to the object pose: ``g = g₀ · exp(ξ)``).  ``vary`` names
the groups, comma-separated (``"joints"``, ``"contacts,pose"``, ``"all"``); the others are held
at the scenario's values.  Each varied group has a size σ: ``theta_sigma`` (default 0.05 for
the joints), ``eta_sigma``, ``pose_sigma`` (no default: they must be given, > 0).  Without
``vary``, the groups whose σ is > 0 vary (so by default the joints, σ = 0.05).  A σ > 0 given
for a group outside an explicit ``vary`` is refused (it would be ignored).

**Sampling modes.**

* ``mode="random"`` (default): every varied coordinate is perturbed by a Gaussian of standard
  deviation σ, from the generator ``numpy.random.default_rng(seed + k)`` for chunk k (draws in
  the order θ (B, n), ξ (B, 6), η (B, m, 5), scaled by the σ, 0 for the groups held fixed), so
  every chunk is reproducible on its own.
* ``mode="grid"``: a regular tensor grid.  With d varied coordinates (in the order: joints θ₀ …
  θₙ₋₁, contacts η (contact 0's 5 coordinates, then contact 1's, …), pose ξ₀ … ξ₅) and N
  samples, every axis has p = ⌈N^(1/d)⌉ points ``numpy.linspace(-σ, σ, p)`` (p = 1 only when
  N = 1: the scenario's state), and sample i is the i-th point of
  ``itertools.product(axis_0, …, axis_{d-1})`` (the last coordinate varies fastest: the digits
  of i in base p, most significant first, index the axes).  Only the first N of the p^d points
  are taken.  ``seed`` is unused (stored as 0).

Chunk k always covers the sample indices ``[k·chunk_size, min((k+1)·chunk_size, N))``.

**Closure.**  A perturbed state violates the position closure constraint (5): the fingertips
leave the object.  Every sample is therefore projected onto closure before it is evaluated
(:func:`project_onto_closure`): Gauss–Newton steps ``δx = −S (J S)⁺ r`` on the stacked
residuals ``r_i = log(g_lo(η_i)⁻¹ g_lo(θ, g_po))`` of all contacts (the quantity whose norm
:meth:`~dexkin.grasp.Grasp.closure_residual` is), with backtracking, over the joints θ and
the contact coordinates η — and the object pose when it varies; a pose that does not vary is
held exactly.  ``S`` scales the columns: 1 for the coordinates that were not sampled, and
``1 / SAMPLED_STIFFNESS`` for the sampled ones, so that the correction comes first from the
coordinates that were not sampled and changes the sampled ones only as much as closure needs
(a joint sample keeps its joints up to the motion normal to the object, and its contacts are
located again; a contact sample keeps as much of its η as the fingers can follow).  A sample
is *closed* when the reference closure residual of the projected state, its largest
per-contact value, is within the scenario's closure tolerance (``tolerances.closure``).
Samples that cannot be closed (the iteration stalls, or a contact leaves its chart's domain)
are kept but flagged, and not evaluated: their decisions are False, their ranks −1 and their
margins NaN.

**Columns** of a chunk: ``sample`` (the index), ``closed`` (bool), ``closure_residual`` (the
projected state's residual; NaN when a contact lies outside its chart's domain), the
decisions ``manipulable``, ``determined``, ``any_theta_dot_feasible``, the ranks ``rank_J_f``,
``rank_J_oc`` and the margins ``manipulability_residual``, ``sigma_min_J_f``,
``sigma_min_J_oc``; the evaluated (closed) state: ``theta_j``, ``eta_i_j`` (contact i,
coordinate j) and, when the pose varies, ``pose_xi_j`` with ``g_po = g₀ · exp(ξ)`` (otherwise
the pose is the scenario's); and the requested sample of each varied group before the
projection: ``sampled_theta_j``, ``sampled_eta_i_j``, ``sampled_pose_xi_j``.

**Resumable.**  A chunk file is written under a temporary name, flushed to disk and renamed
when complete (``os.replace``), so an interrupted sweep leaves only whole chunks (and perhaps a
temporary file, never read); running the same sweep again skips the chunks already there.  The
manifest records the resolved parameters (mode, varied groups, σ, seed, chunk size, ...), the
SHA-256 of the scenario's text and of every URDF file it reads, and the dexkin version; a sweep
in the same directory with other parameters, other file contents or another dexkin version is
refused, with what differs in the message (a manifest of an older dexkin, which recorded no
contents, is refused too).  Every chunk checks the files' hashes again before it is computed,
so a file edited while the sweep runs stops it.

**Bounds.**  ``samples`` ≤ :data:`MAX_SAMPLES`, ``chunk_size`` ≤ :data:`MAX_CHUNK_SIZE` (a
chunk's states are held in memory at once), at most :data:`MAX_CHUNKS` chunks, ``seed`` ≤
:data:`MAX_SEED`, ``connect_timeout`` ≤ :data:`MAX_CONNECT_TIMEOUT` seconds.

**Schedulers** (``scheduler=``):

* ``"auto"`` (default): the current ``dask.distributed`` client of this process if there is one,
  else a new local cluster (``distributed.LocalCluster``: min(CPU count, chunks to compute)
  single-threaded worker processes, each with the default share of memory), closed at the end.
  The local cluster listens on the loopback interface only (``host="127.0.0.1"``, scheduler
  and workers), has no dashboard, and, when ``cryptography`` is installed, speaks TLS with a
  temporary certificate held by this process (``distributed.security.Security.temporary``),
  so that other users of the machine cannot submit tasks to it; without ``cryptography`` it is
  plain TCP on 127.0.0.1, which every local user can reach.  Without ``dask[distributed]``
  installed the chunks run in this process, after a one-line note on stderr.
* ``"dask"``: as ``"auto"``, but Dask is required (an error without it).
* an address such as ``"tcp://host:8786"``: a ``distributed.Client`` connected to that
  scheduler (within ``connect_timeout`` seconds).  Its workers must have dexkin installed and
  see the scenario file and ``out`` at the same paths (a shared file system).  Whoever can
  reach a Dask scheduler can run any code on its workers: use an address on a trusted network
  or ``tls://`` with certificates (set in the Dask configuration, ``distributed.comm.tls``).
* ``"inprocess"`` (alias ``"local"``): the chunks one after the other in this process, no Dask.

On Dask every chunk is one task (:func:`_compute_chunk`, submitted with ``Client.map``); the
workers write the chunk files themselves, and this process collects the tasks as they finish
(``distributed.as_completed``), updating the progress display per chunk.  With ``processes``
workers (the default local cluster) a script calling :func:`run_sweep` must guard its entry
point with ``if __name__ == "__main__":`` (the worker processes are spawned).
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import operator
import os
import re
import sys
import threading
import uuid
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

import dexkin
from dexkin._files import read_text_file
from dexkin._numerics import CLOSURE_TOL, EPS
from dexkin.exceptions import DexkinError, SchedulerError
from dexkin.fast import _se3
from dexkin.fast.compiled import CompiledGrasp, _frame_velocity_map, _stacked_geometry
from dexkin.fast.pipeline import FastPipeline
from dexkin.grasp.grasp import Grasp, GraspState
from dexkin.lie import se3
from dexkin.surfaces.base import SurfaceGeometry

__all__ = [
    "CLOSE_BACKTRACKS",
    "CLOSE_DAMPING",
    "CLOSE_MAXITER",
    "CLOSE_TARGET",
    "DEFAULT_THETA_SIGMA",
    "MAX_CHUNKS",
    "MAX_CHUNK_SIZE",
    "MAX_CONNECT_TIMEOUT",
    "MAX_SAMPLES",
    "MAX_SEED",
    "MODES",
    "SAMPLED_STIFFNESS",
    "SCHEDULERS",
    "VARY_GROUPS",
    "ClosedSamples",
    "SchedulerError",
    "SweepConfig",
    "SweepSummary",
    "grid_offsets",
    "grid_points_per_axis",
    "project_onto_closure",
    "read_sweep",
    "run_sweep",
]

F = NDArray[np.float64]

#: The sampling modes.
MODES = ("random", "grid")
#: The groups of coordinates a sweep can vary, in the order of the grid's coordinates.
VARY_GROUPS = ("joints", "contacts", "pose")
#: The named schedulers (anything else is taken as a scheduler address).
SCHEDULERS = ("auto", "dask", "inprocess", "local")
#: The joints' σ when they vary and ``theta_sigma`` is not given.
DEFAULT_THETA_SIGMA = 0.05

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

#: Gauss–Newton iterations of the closure projection at most (a sample stops when closed).
CLOSE_MAXITER = 40
#: Step halvings tried when a Gauss–Newton step does not lower ‖r‖²; a sample whose step
#: cannot be made to lower it stops there (a stall: it is closed only if already within the
#: tolerance).
CLOSE_BACKTRACKS = 8
#: The projection iterates until the largest per-contact residual is below this fraction of
#: the closure tolerance (as :meth:`~dexkin.grasp.Grasp.state` asks its IK for 0.01 of it), so
#: that the recorded residual is well inside the tolerance.
CLOSE_TARGET = 0.01
#: How much stiffer the sampled coordinates are than the others in the projection's metric:
#: their columns of the closure Jacobian are scaled by 1 / SAMPLED_STIFFNESS, so the
#: minimum-norm correction changes them about SAMPLED_STIFFNESS² times less wherever the
#: coordinates that were not sampled can do the correction instead.
SAMPLED_STIFFNESS = 1e3
#: Damping of the projection's least-squares step, relative to the mean diagonal of
#: ``(J S)(J S)ᵀ``: the step is ``δx = −S (J S)ᵀ ((J S)(J S)ᵀ + λ I)⁻¹ r`` (the minimum-norm
#: step when ``J S`` has full row rank; directions no coordinate can move are left alone).
CLOSE_DAMPING = 1e-12

_SIGMA_OF = {"joints": "theta_sigma", "contacts": "eta_sigma", "pose": "pose_sigma"}
_OPTION_OF = {"theta_sigma": "--theta-sigma", "eta_sigma": "--eta-sigma",
              "pose_sigma": "--pose-sigma"}
_ADDRESS = re.compile(r"^([a-z][a-z0-9+.-]*://.+|[A-Za-z0-9_.\-\[\]:]+:\d+)$")


@dataclass(frozen=True)
class SweepConfig:
    """Parameters of a sweep (stored, resolved, in its manifest; module docstring).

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


def _parquet_available() -> bool:
    try:
        import pyarrow  # type: ignore[import-untyped,import-not-found,unused-ignore]  # noqa: F401
    except ImportError:
        return False
    return True


def _chunk_path(out: Path, k: int, fmt: str) -> Path:
    return out / f"chunk-{k:06d}.{fmt}"


# ----------------------------------------------------------------------------- parameters


def _bounded_integer(value: object, name: str, low: int, high: int) -> int:
    """``value`` as an integer in ``[low, high]``, else a DexkinError naming the option."""
    option = "--" + name.replace("_", "-")
    try:
        if isinstance(value, bool):
            raise TypeError
        v = operator.index(value)  # type: ignore[arg-type]
    except TypeError:
        v = None
    if v is None or not low <= v <= high:
        raise DexkinError(f"{name} ({option}) must be an integer in [{low}, {high}]; got "
                          f"{_bounded_repr(value)}")
    return int(v)


def _bounded_repr(value: object, limit: int = 80) -> str:
    """``repr(value)``, shortened to ``limit`` characters."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 1] + "…"


def _sigma_error(name: str, value: object, expected: str) -> DexkinError:
    return DexkinError(f"{name} ({_OPTION_OF[name]}) must be {expected}; got "
                       f"{_bounded_repr(value)}")


def _resolve(config: SweepConfig) -> SweepConfig:
    """``config`` with everything explicit: mode, the varied groups, every σ (0 when fixed).

    Raises:
        DexkinError: samples, chunk_size or seed not an integer within its bounds (module
            docstring), too many chunks, an unknown mode or group, a negative or non-finite σ,
            a varied group with σ = 0 (or pose/contacts without their σ), a σ > 0 for a group
            that does not vary.
    """
    samples = _bounded_integer(config.samples, "samples", 1, MAX_SAMPLES)
    chunk_size = _bounded_integer(config.chunk_size, "chunk_size", 1, MAX_CHUNK_SIZE)
    seed = _bounded_integer(config.seed, "seed", 0, MAX_SEED)
    n_chunks = -(-samples // chunk_size)
    if n_chunks > MAX_CHUNKS:
        raise DexkinError(f"samples {samples} in chunks of chunk_size {chunk_size} make "
                          f"{n_chunks} chunk files; a sweep has at most {MAX_CHUNKS} chunks "
                          f"(--chunk-size ≥ {-(-samples // MAX_CHUNKS)})")
    mode = str(config.mode).strip().lower()
    if mode not in MODES:
        raise DexkinError(f"mode must be one of {', '.join(MODES)}; got {config.mode!r}")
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
            raise DexkinError("nothing varies: every σ (theta_sigma, eta_sigma, pose_sigma) is 0;"
                              " give one > 0 or name the groups with vary")
    else:
        names = [v.strip().lower() for v in str(config.vary).split(",") if v.strip()]
        if names == ["all"]:
            names = list(VARY_GROUPS)
        unknown = [v for v in names if v not in VARY_GROUPS]
        if unknown or not names:
            raise DexkinError(f"vary must name groups among {', '.join(VARY_GROUPS)} (comma-"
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


# ----------------------------------------------------------------------------- inputs, manifest

#: Version of the manifest and chunk layout (2: inputs' hashes, dexkin version, closure columns).
MANIFEST_VERSION = 2


def _sha256(path: Path) -> str | None:
    """The SHA-256 (hex) of a regular file's bytes; None when it is missing.

    Raises:
        DexkinError: the path is not a regular file (a FIFO, a device: never read) or cannot
            be read.
    """
    try:
        if not path.exists():
            return None
        if not path.is_file():
            raise DexkinError(f"{path}: not a regular file")
        h = hashlib.sha256()
        with open(path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
    except OSError as exc:
        raise DexkinError(f"{path}: cannot read it to record its content ({exc})") from None
    return h.hexdigest()


def _input_files(scenario: str) -> list[Path]:
    """The scenario file and every file it reads (its URDFs), resolved, without repeats.

    Raises:
        ScenarioError: the scenario cannot be read or is invalid.
    """
    from dexkin.fingers.urdf import shipped_hand_path
    from dexkin.io import load_scenario
    from dexkin.io.scenario import UrdfFingerSpec

    path = Path(scenario).resolve()
    scn = load_scenario(path)
    files = [path]
    for f in scn.fingers:
        if isinstance(f, UrdfFingerSpec):
            if f.urdf.startswith("dexkin:"):  # as dexkin.fingers.urdf.load_urdf reads it
                p = shipped_hand_path(f.urdf[len("dexkin:"):].removeprefix("hands/")).resolve()
            else:
                p = (scn.base_dir / f.urdf).resolve()
            if p not in files:
                files.append(p)
    return files


def _input_hashes(scenario: str) -> dict[str, str]:
    """``{path: sha256}`` of the scenario file and of every file it reads (module docstring).

    Raises:
        DexkinError: the scenario is invalid, or one of the files is missing or unreadable.
    """
    out: dict[str, str] = {}
    for p in _input_files(scenario):
        digest = _sha256(p)
        if digest is None:
            raise DexkinError(f"{p} (read by the scenario {scenario}) not found")
        out[str(p)] = digest
    return out


def _describe_input(path: str, scenario: str) -> str:
    return f"the scenario file {path}" if path == scenario else \
        f"the file {path} read by the scenario"


def _manifest(cfg: SweepConfig, inputs: Mapping[str, str]) -> dict[str, Any]:
    """The manifest of the resolved sweep ``cfg`` with its inputs' hashes."""
    return {"manifest_version": MANIFEST_VERSION, "dexkin_version": str(dexkin.__version__),
            "options": asdict(cfg), "inputs": dict(inputs)}


def _option_differences(old: object, cfg: SweepConfig) -> list[str]:
    """The parameters in which a manifest's options differ from ``cfg``."""
    if not isinstance(old, dict) or not set(old) <= {f.name for f in fields(SweepConfig)}:
        return [f"unreadable options {_bounded_repr(old)}"]
    try:
        theirs = asdict(_resolve(SweepConfig(**old)))
    except (TypeError, DexkinError):
        theirs = old
    ours = asdict(cfg)
    return [f"{k} {theirs.get(k)!r} there, {v!r} here" for k, v in ours.items()
            if theirs.get(k) != v]


def _manifest_differences(old: object, cfg: SweepConfig, inputs: Mapping[str, str]) -> list[str]:
    """What differs between a manifest's content and this sweep (empty: the same sweep)."""
    if isinstance(old, dict) and "manifest_version" not in old \
            and set(old) <= {f.name for f in fields(SweepConfig)}:
        return ["written by an older dexkin: its manifest records neither the dexkin version "
                "nor the content of the scenario and the files it reads, and its chunks were "
                "not projected onto closure"]
    if not isinstance(old, dict):
        return [f"unreadable manifest {_bounded_repr(old)}"]
    if old.get("manifest_version") != MANIFEST_VERSION:
        return [f"manifest version {_bounded_repr(old.get('manifest_version'))} there, "
                f"{MANIFEST_VERSION} here"]
    diff = _option_differences(old.get("options"), cfg)
    theirs = old.get("inputs")
    if not isinstance(theirs, dict):
        diff.append(f"unreadable inputs {_bounded_repr(theirs)}")
    elif not any(d.startswith("scenario ") for d in diff):
        for p, h in inputs.items():
            if p not in theirs:
                diff.append(f"the scenario now reads {p}, which it did not there")
            elif theirs[p] != h:
                diff.append(f"{_describe_input(p, cfg.scenario)} changed (sha256 "
                            f"{str(theirs[p])[:12]}… there, {h[:12]}… here)")
        diff += [f"{_describe_input(str(p), cfg.scenario)} is no longer read" for p in theirs
                 if p not in inputs]
    if old.get("dexkin_version") != str(dexkin.__version__):
        diff.append(f"dexkin version {old.get('dexkin_version')!r} there, "
                    f"{str(dexkin.__version__)!r} here")
    return diff


def _check_inputs(inputs: Mapping[str, str], scenario: str) -> None:
    """Raise if a recorded input file no longer has its recorded content."""
    for p, h in inputs.items():
        now = _sha256(Path(p))
        if now != h:
            what = "was removed while the sweep ran" if now is None else \
                f"changed while the sweep ran (sha256 {h[:12]}… when it started, {now[:12]}… now)"
            raise DexkinError(f"{_describe_input(p, scenario)} {what}; its chunks would mix two "
                              "grasps: restore it, or run the sweep in another directory")


# ----------------------------------------------------------------------------- sampling


def grid_points_per_axis(samples: int, d: int) -> int:
    """The grid's points per axis p = ⌈samples^(1/d)⌉, exactly (integer arithmetic)."""
    if samples < 1 or d < 1:
        raise DexkinError(f"samples and d must be ≥ 1; got {samples}, {d}")
    p = max(1, round(samples ** (1.0 / d)))
    while p ** d < samples:
        p += 1
    while p > 1 and (p - 1) ** d >= samples:
        p -= 1
    return p


def grid_offsets(samples: int, half_widths: Sequence[float] | F, start: int, stop: int) -> F:
    """The offsets of grid samples ``start … stop−1`` of an N = ``samples`` point grid.

    Sample i is the i-th point of ``itertools.product(*[linspace(-h, h, p) for h in
    half_widths])`` with p = :func:`grid_points_per_axis` (N, d) (module docstring); p = 1
    gives zeros.  ``(stop − start, d)``.
    """
    h = np.asarray(half_widths, dtype=float).reshape(-1)
    d = h.size
    p = grid_points_per_axis(samples, d)
    rem = np.arange(start, stop, dtype=np.int64)
    out = np.zeros((rem.size, d))
    if p == 1:
        return out
    for j in range(d - 1, -1, -1):
        out[:, j] = np.linspace(-h[j], h[j], p)[rem % p]
        rem //= p
    return out


_LOCAL = threading.local()


class _Built(NamedTuple):
    grasp: Grasp
    state: GraspState
    compiled: CompiledGrasp
    pipeline: FastPipeline
    closure_tol: float


def _pipeline(scenario: str, inputs: Mapping[str, str]) -> _Built:
    """The scenario's grasp, state, compiled grasp, pipeline and closure tolerance.

    Built once per thread and per content: the cache is keyed by the inputs' hashes, which are
    checked against the files before (and, when building, after) every use.

    Raises:
        DexkinError: an input file differs from its recorded hash, or the scenario is invalid.
    """
    cache: dict[tuple[str, tuple[tuple[str, str], ...]], _Built] | None = getattr(
        _LOCAL, "pipelines", None)
    if cache is None:
        cache = _LOCAL.pipelines = {}
    _check_inputs(inputs, scenario)
    key = (scenario, tuple(sorted(inputs.items())))
    if key not in cache:
        from dexkin.io import build_scenario, load_scenario

        built = build_scenario(load_scenario(scenario))
        _check_inputs(inputs, scenario)  # not edited while it was being read
        cg = CompiledGrasp(built.grasp)
        cache[key] = _Built(built.grasp, built.state, cg, FastPipeline(cg),
                            float(built.scenario.tolerances.closure))
    return cache[key]


def _draw_order(grasp: Any) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Where the draws go: joint columns and contact rows in an order of names.

    Joint columns finger by finger in the order of the finger names, contact rows by their
    finger's name (then their order on it).  Listing the same fingers or contacts in another
    order then permutes the samples the same way: a sweep of the permuted scenario is the
    same sweep.
    """
    names = sorted(f.name for f in grasp.fingers)
    cols = np.arange(grasp.n)
    joints = np.concatenate([cols[grasp.columns(nm)] for nm in names]).astype(np.intp)
    rank = {nm: i for i, nm in enumerate(names)}
    rows = np.array(sorted(range(grasp.m), key=lambda k: rank[grasp.contacts[k].finger]),
                    dtype=np.intp)  # a stable sort: a finger's contacts keep their order
    return joints, rows


def _samples(cfg: SweepConfig, cg: CompiledGrasp, state: Any, k: int,
             B: int) -> tuple[F, F, F, F]:
    """θ (B, n), g (B, 4, 4), η (B, m, 5) and the pose twists ξ (B, 6) of chunk k (B states).

    Draws and grid axes are in :func:`_draw_order` (independent of the listing order).
    """
    th0, g0, e0 = cg.state_arrays(state)
    n, m = th0.shape[-1], e0.shape[-2]
    jo, co = _draw_order(cg.grasp)
    dth, deta = np.empty((B, n)), np.empty((B, m, 5))
    ts, ps, es = float(cfg.theta_sigma or 0), float(cfg.pose_sigma or 0), \
        float(cfg.eta_sigma or 0)
    if cfg.mode == "random":
        rng = np.random.default_rng(cfg.seed + k)
        dth[:, jo] = ts * rng.standard_normal((B, n))
        xi = ps * rng.standard_normal((B, 6))
        deta[:, co] = es * rng.standard_normal((B, m, 5))
    else:
        varied = str(cfg.vary).split(",")
        widths: list[float] = []
        sizes = {"joints": n, "contacts": 5 * m, "pose": 6}
        sig = {"joints": ts, "contacts": es, "pose": ps}
        for group in varied:
            widths += [sig[group]] * sizes[group]
        start = k * cfg.chunk_size
        off = grid_offsets(cfg.samples, widths, start, start + B)
        part: dict[str, F] = {}
        col = 0
        for group in varied:
            part[group] = off[:, col:col + sizes[group]]
            col += sizes[group]
        dth[:, jo] = part.get("joints", np.zeros((B, n)))
        deta[:, co] = part.get("contacts", np.zeros((B, 5 * m))).reshape(B, m, 5)
        xi = part.get("pose", np.zeros((B, 6)))
    return th0 + dth, g0 @ se3.exp(xi), e0 + deta, xi


# ----------------------------------------------------------------------------- closure


class ClosedSamples(NamedTuple):
    """States projected onto closure by :func:`project_onto_closure` (B states).

    Attributes:
        theta: ``(B, n)`` joint angles.
        g_po: ``(B, 4, 4)`` object poses.
        eta: ``(B, m, 5)`` contact coordinates.
        residual: ``(B,)`` the largest per-contact closure residual
            (:meth:`~dexkin.grasp.Grasp.closure_residual`) of the projected state; NaN where
            the state is not finite or a contact's coordinates lie outside its chart's domain.
        closed: ``(B,)`` ``residual ≤ tol``.
        iterations: ``(B,)`` Gauss–Newton steps taken.
    """

    theta: F
    g_po: F
    eta: F
    residual: F
    closed: NDArray[np.bool_]
    iterations: NDArray[np.int64]


def _in_domain(grasp: Grasp, th: F, g: F, eta: F) -> NDArray[np.bool_]:
    """``(B,)``: the state is finite and every contact's coordinates lie in their charts."""
    ok = np.all(np.isfinite(th), axis=-1) & np.all(np.isfinite(g), axis=(-2, -1)) \
        & np.all(np.isfinite(eta), axis=(-2, -1))
    e = np.where(ok[:, None, None], eta, 0.0)
    for k in range(grasp.m):
        pair = grasp.pair(k)
        ok &= ~pair.object_surface.domain.violation(e[:, k, 0:2])
        ok &= ~pair.finger_surface.domain.violation(e[:, k, 2:4])
    return ok


class _Closure(NamedTuple):
    """The closure residuals of a flat batch and what their Jacobian needs."""

    r: F  # (B, m, 6) r_i = log(g_lo(η_i)⁻¹ g_lo(θ, g_po))
    L: F  # (B, m, 4, 4) g_lo(θ, g_po), from the kinematics
    J_pf: F  # (B, m, 6, n) body Jacobians of the contacts' links
    obj: SurfaceGeometry  # (B, m, ...) object surface at α_o
    fin: SurfaceGeometry  # (B, m, ...) finger surface at α_f
    Rc: F  # (B, m, 3, 3) R_{c_f c_o}(ψ)

    def take(self, rows: NDArray[np.intp]) -> _Closure:
        return _Closure(self.r[rows], self.L[rows], self.J_pf[rows],
                        SurfaceGeometry(*(x[rows] for x in self.obj)),
                        SurfaceGeometry(*(x[rows] for x in self.fin)), self.Rc[rows])


def _closure_vectors(cg: CompiledGrasp, th: F, g: F, eta: F) -> _Closure:
    """The residuals ``r_i = log(g_lo(η_i)⁻¹ g_lo(θ, g_po))`` of a flat batch (B states).

    ``g_lo(θ, g_po)`` and ``J_pf`` come from the compiled forward kinematics, ``g_lo(η) =
    g_{l s_f} g_{s_f c_f}(α_f) R_{c_f c_o}(ψ) g_{s_o c_o}(α_o)⁻¹ g_{o s_o}⁻¹`` (eq. 3) from the
    compiled surface geometry, with the formulas of :meth:`CompiledGrasp.evaluate`; ``‖r_i‖``
    is :meth:`~dexkin.grasp.Grasp.closure_residual`.  Every state must lie in the charts'
    domains (not checked here).
    """
    B, m = th.shape[0], cg.m
    R_pl, p_pl, J_pf = cg.forward_kinematics(th)
    Ri, pi = _se3.inverse(R_pl, p_pl)
    R_lo, p_lo = _se3.compose(Ri, pi, g[:, None, :3, :3], g[:, None, :3, 3])
    obj = _stacked_geometry(cg._obj_groups, eta[..., 0:2], False, "alpha_o")
    fin = _stacked_geometry(cg._fin_groups, eta[..., 2:4], False, "alpha_f")
    c, s = np.cos(eta[..., 4]), np.sin(eta[..., 4])
    Rc = np.zeros((B, m, 3, 3))
    Rc[..., 0, 0], Rc[..., 0, 1], Rc[..., 1, 0], Rc[..., 1, 1] = c, -s, -s, -c
    Rc[..., 2, 2] = -1.0
    R, p = _se3.compose(cg._sp_R, cg._sp_p, fin.frame, fin.point)  # g_{l c_f}
    R, p = R @ Rc, p  # g_{l c_o}
    R, p = _se3.compose(R, p, *_se3.inverse(obj.frame, obj.point))  # g_{l s_o}
    osp = cg.grasp.object_surface_pose
    R_X, p_X = _se3.compose(R, p, *_se3.inverse(osp[:3, :3], osp[:3, 3]))  # g_lo(η)
    R_D, p_D = _se3.compose(*_se3.inverse(R_X, p_X), R_lo, p_lo)
    r = se3.log(_se3.homogeneous(R_D, p_D))
    return _Closure(r, _se3.homogeneous(R_lo, p_lo), J_pf, obj, fin, Rc)


def _closure_jacobian(cg: CompiledGrasp, cl: _Closure, use_pose: bool) -> F:
    """``(B, 6m, n [+ 6] + 5m)``: ∂r/∂(θ, [ξ,] η) at closure (first order in r).

    ``θ → −Ad_{g_lo}⁻¹ J_pf`` (the link moves), ``ξ → I`` (``g_po exp(ξ)``), ``η_i → −J_c``
    with ``J_c`` (eq. 4) in the object frame, as in :meth:`CompiledGrasp.evaluate`.
    """
    B, m, _, n = cl.J_pf.shape
    p = 6 if use_pose else 0
    J = np.zeros((B, m, 6, n + p + 5 * m))
    J[..., :n] = -(se3.adjoint(se3.inverse(cl.L)) @ cl.J_pf)
    if use_pose:
        J[..., n:n + 6] = np.eye(6)
    Ad_oco = _se3.adjoint(cl.obj.frame, cl.obj.point)
    Ad_ocf = _se3.adjoint(cl.obj.frame @ cl.Rc, cl.obj.point)
    J_c = np.empty((B, m, 6, 5))
    J_c[..., 0:2] = -(Ad_oco @ _frame_velocity_map(cl.obj))
    J_c[..., 2:4] = Ad_ocf @ _frame_velocity_map(cl.fin)
    J_c[..., 4] = Ad_oco[..., :, 5]
    J_c = cg._Ad_os @ J_c
    for k in range(m):
        J[:, k, :, n + p + 5 * k:n + p + 5 * k + 5] = -J_c[:, k]
    return J.reshape(B, 6 * m, n + p + 5 * m)


def project_onto_closure(grasp: Grasp, theta: F, g_po: F, eta: F, *,
                         sampled: Sequence[str] = ("joints",), tol: float = CLOSURE_TOL,
                         compiled: CompiledGrasp | None = None) -> ClosedSamples:
    """Project states onto the position closure constraint (5) (module docstring, **Closure**).

    Gauss–Newton on the stacked closure residuals, batched over the states (no loop over
    them), with columns scaled by 1 for the coordinates not sampled and 1 /
    :data:`SAMPLED_STIFFNESS` for those of the ``sampled`` groups; the object pose moves only
    when ``"pose"`` is sampled.  Each state stops when its largest per-contact residual is
    below ``CLOSE_TARGET · tol``, when no halving of its step (:data:`CLOSE_BACKTRACKS`)
    lowers ‖r‖², when a trial step would leave a chart's domain for every halving, or after
    :data:`CLOSE_MAXITER` steps.  The residual returned is the largest per-contact value of
    :meth:`~dexkin.grasp.Grasp.closure_residual` at the final state (computed with the
    compiled kinematics and surface geometry, equal to the reference path's to rounding).

    Args:
        grasp: the grasp (serial-chain fingers and surface contacts, as :class:`CompiledGrasp`).
        theta: ``(B, n)`` joint angles.
        g_po: ``(B, 4, 4)`` object poses.
        eta: ``(B, m, 5)`` contact coordinates.
        sampled: the groups, among :data:`VARY_GROUPS`, whose coordinates were sampled.
        tol: the closure tolerance (> 0; default ``CLOSURE_TOL`` = 1e-6, that of scenarios).
        compiled: ``grasp`` compiled (compiled here when None).

    Returns:
        The projected states, their residuals and whether they are closed.

    Raises:
        DexkinError: unknown groups, tol not > 0, shapes that do not fit the grasp.
    """
    from dexkin._validation import as_float_array

    cg = CompiledGrasp(grasp) if compiled is None else compiled
    groups = [str(v) for v in sampled]
    unknown = [v for v in groups if v not in VARY_GROUPS]
    if unknown:
        raise DexkinError(f"sampled must name groups among {', '.join(VARY_GROUPS)}; got "
                          f"{_bounded_repr(list(sampled))}")
    try:
        tol = float(tol)
    except (TypeError, ValueError):
        tol = math.nan
    if not (math.isfinite(tol) and tol > 0):
        raise DexkinError(f"tol must be a finite number > 0; got {_bounded_repr(tol)}")
    n, m = grasp.n, grasp.m
    th = np.array(as_float_array(theta, (n,), "theta", finite=False), dtype=np.float64)
    g = np.array(as_float_array(g_po, (4, 4), "g_po", finite=False), dtype=np.float64)
    e = np.array(as_float_array(eta, (m, 5), "eta", finite=False), dtype=np.float64)
    if th.ndim != 2 or g.shape[:-2] != th.shape[:1] or e.shape[:-2] != th.shape[:1]:
        raise DexkinError(f"theta, g_po and eta must be (B, {n}), (B, 4, 4), (B, {m}, 5); got "
                          f"{th.shape}, {g.shape}, {e.shape}")
    B = th.shape[0]
    use_pose = "pose" in groups
    scale = np.concatenate([
        np.full(n, 1 / SAMPLED_STIFFNESS if "joints" in groups else 1.0),
        np.full(6 if use_pose else 0, 1 / SAMPLED_STIFFNESS),
        np.full(5 * m, 1 / SAMPLED_STIFFNESS if "contacts" in groups else 1.0)])
    p = 6 if use_pose else 0
    target = CLOSE_TARGET * tol

    r = np.full((B, m, 6), np.nan)
    cost = np.full(B, np.inf)
    J = np.zeros((B, 6 * m, n + p + 5 * m))
    iterations = np.zeros(B, dtype=np.int64)
    ok = _in_domain(grasp, th, g, e)
    idx = np.flatnonzero(ok)
    if idx.size:
        c0 = _closure_vectors(cg, th[idx], g[idx], e[idx])
        r[idx], J[idx] = c0.r, _closure_jacobian(cg, c0, use_pose)
        cost[idx] = np.sum(r[idx] ** 2, axis=(-2, -1))
    ok &= np.isfinite(cost)
    worst = np.full(B, np.inf)
    worst[ok] = np.max(np.linalg.norm(r[ok], axis=-1), axis=-1)
    active = ok & (worst > target)

    for _ in range(CLOSE_MAXITER):
        a = np.flatnonzero(active)
        if a.size == 0:
            break
        A = J[a] * scale
        M = A @ np.swapaxes(A, -1, -2)  # (Ba, 6m, 6m)
        lam = CLOSE_DAMPING * np.maximum(np.trace(M, axis1=-2, axis2=-1) / (6 * m), EPS)
        M[:, range(6 * m), range(6 * m)] += lam[:, None]
        y = np.linalg.solve(M, r[a].reshape(a.size, 6 * m, 1))
        step = -scale * (np.swapaxes(A, -1, -2) @ y)[..., 0]
        accepted = np.zeros(a.size, dtype=bool)
        pending = np.flatnonzero(np.all(np.isfinite(step), axis=-1))
        t = 1.0
        for _ in range(CLOSE_BACKTRACKS + 1):
            if pending.size == 0:
                break
            rows = a[pending]
            d = t * step[pending]
            th_t = th[rows] + d[:, :n]
            g_t = g[rows] @ se3.exp(d[:, n:n + 6]) if use_pose else g[rows]
            e_t = e[rows] + d[:, n + p:].reshape(-1, m, 5)
            good = _in_domain(grasp, th_t, g_t, e_t)
            better = np.zeros(rows.size, dtype=bool)
            gi = np.flatnonzero(good)
            if gi.size:
                ct = _closure_vectors(cg, th_t[gi], g_t[gi], e_t[gi])
                c_t = np.sum(ct.r ** 2, axis=(-2, -1))
                win = np.flatnonzero(np.isfinite(c_t) & (c_t < cost[rows[gi]]))
                w, rw = gi[win], rows[gi[win]]
                th[rw], g[rw], e[rw] = th_t[w], g_t[w], e_t[w]
                r[rw], cost[rw] = ct.r[win], c_t[win]
                if rw.size:
                    J[rw] = _closure_jacobian(cg, ct.take(win), use_pose)
                better[w] = True
            accepted[pending[better]] = True
            pending = pending[~better]
            t *= 0.5
        iterations[a[accepted]] += 1
        worst[a] = np.max(np.linalg.norm(r[a], axis=-1), axis=-1)
        active[a] = accepted & (worst[a] > target)

    # r is current for every state in the domain (initial or last accepted step)
    residual = np.where(ok, np.max(np.linalg.norm(r, axis=-1), axis=-1), np.nan)
    closed = ok & (np.nan_to_num(residual, nan=np.inf) <= tol)
    return ClosedSamples(th, g, e, residual, closed, iterations)


def _decision_columns(pipe: FastPipeline, cl: ClosedSamples, n: int,
                      cdof: int) -> dict[str, np.ndarray]:
    """The pipeline's decisions at the closed states; −1 / NaN / False for the others."""
    B = cl.closed.shape[0]
    cols: dict[str, np.ndarray] = {
        "manipulable": np.zeros(B, dtype=bool),
        "manipulability_residual": np.full(B, np.nan),
        "rank_J_f": np.full(B, -1, dtype=np.int64),
        "sigma_min_J_f": np.full(B, np.nan),
        "determined": np.zeros(B, dtype=bool),
        "rank_J_oc": np.full(B, -1, dtype=np.int64),
        "sigma_min_J_oc": np.full(B, np.nan),
        "any_theta_dot_feasible": np.zeros(B, dtype=bool),
    }
    c = np.flatnonzero(cl.closed)
    if c.size:
        r = pipe(cl.theta[c], cl.g_po[c], cl.eta[c], np.zeros(6 + cdof), np.zeros(n))
        for name, value in (("manipulable", r.manipulability.manipulable),
                            ("manipulability_residual", r.manipulability.residual),
                            ("rank_J_f", r.manipulability.rank_J_f),
                            ("sigma_min_J_f", r.manipulability.sigma_J_f[:, -1]),
                            ("determined", r.determinacy.determined),
                            ("rank_J_oc", r.determinacy.rank_J_oc),
                            ("sigma_min_J_oc", r.determinacy.sigma_min),
                            ("any_theta_dot_feasible", r.determinacy.any_theta_dot_feasible)):
            cols[name][c] = value
    return cols


def _compute_chunk(cfg: SweepConfig, k: int, out: str | Path, inputs: Mapping[str, str]) -> str:
    """Compute and write chunk k of the resolved sweep ``cfg`` into ``out``; its path.

    Idempotent (returns at once if the chunk file exists).  Top-level and picklable: this is
    the Dask task.  ``inputs`` are the hashes recorded in the manifest, checked against the
    files first.  The file is written under a temporary name, flushed to disk and renamed when
    complete.
    """
    outp = Path(out)
    path = _chunk_path(outp, k, cfg.format)
    if path.exists():
        return str(path)
    b = _pipeline(cfg.scenario, inputs)
    grasp, cg = b.grasp, b.compiled
    start = k * cfg.chunk_size
    B = min(cfg.chunk_size, cfg.samples - start)
    th, g, eta, xi = _samples(cfg, cg, b.state, k, B)
    varied = str(cfg.vary).split(",")
    cl = project_onto_closure(grasp, th, g, eta, sampled=varied, tol=b.closure_tol,
                              compiled=cg)
    cols: dict[str, np.ndarray] = {"sample": np.arange(start, start + B),
                                   "closed": cl.closed, "closure_residual": cl.residual}
    cols.update(_decision_columns(b.pipeline, cl, grasp.n, grasp.cdof))
    for j in range(grasp.n):
        cols[f"theta_{j}"] = cl.theta[:, j]
    for i in range(grasp.m):
        for j in range(5):
            cols[f"eta_{i}_{j}"] = cl.eta[:, i, j]
    if "pose" in varied:
        g0 = b.state.object_pose
        fin = np.all(np.isfinite(cl.g_po), axis=(-2, -1))
        xi_c = np.full((B, 6), np.nan)
        if fin.any():
            xi_c[fin] = se3.log(se3.inverse(g0) @ cl.g_po[fin])
        for j in range(6):
            cols[f"pose_xi_{j}"] = xi_c[:, j]
    if "joints" in varied:
        for j in range(grasp.n):
            cols[f"sampled_theta_{j}"] = th[:, j]
    if "contacts" in varied:
        for i in range(grasp.m):
            for j in range(5):
                cols[f"sampled_eta_{i}_{j}"] = eta[:, i, j]
    if "pose" in varied:
        for j in range(6):
            cols[f"sampled_pose_xi_{j}"] = xi[:, j]
    tmp = path.with_name(path.name + f".tmp{os.getpid()}-{threading.get_ident()}")
    try:
        if cfg.format == "parquet":
            import pyarrow as pa  # type: ignore[import-untyped,import-not-found,unused-ignore]
            import pyarrow.parquet as pq  # type: ignore[import-untyped,import-not-found,unused-ignore]

            pq.write_table(pa.table(cols), tmp)
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
        else:
            with open(tmp, "wb") as fh:
                np.savez(fh, **cols)  # type: ignore[arg-type,unused-ignore]
                fh.flush()
                os.fsync(fh.fileno())
        os.replace(tmp, path)  # atomic: a killed sweep leaves no partial chunk under the name
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return str(path)


# ----------------------------------------------------------------------------- progress


class _Progress:
    """The progress display: a callable, a rich bar (stderr is a terminal), lines, or nothing."""

    def __init__(self, progress: bool | Callable[[int, int], None], total: int,
                 done: int) -> None:
        self.total, self.done = total, done
        self.callback = progress if callable(progress) else None
        self.enabled = progress is True
        self._bar: Any = None
        self._task: Any = None

    def start(self) -> None:
        if not self.enabled or self.done >= self.total:
            return
        isatty = getattr(sys.stderr, "isatty", None)
        if isatty is not None and isatty():
            try:
                from rich.console import Console
                from rich.progress import (
                    BarColumn,
                    MofNCompleteColumn,
                    Progress,
                    TextColumn,
                    TimeElapsedColumn,
                    TimeRemainingColumn,
                )
            except ImportError:
                pass
            else:
                self._bar = Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(),
                                     TextColumn("chunks"), TimeElapsedColumn(),
                                     TimeRemainingColumn(), console=Console(stderr=True))
                self._bar.start()
                self._task = self._bar.add_task("sweep", total=self.total,
                                                completed=self.done)
                return
        if self.done:
            self._line(f"sweep: resuming, {self.done}/{self.total} chunks already done")

    @staticmethod
    def _line(text: str) -> None:
        sys.stderr.write(text + "\n")
        sys.stderr.flush()

    def advance(self) -> None:
        self.done += 1
        if self.callback is not None:
            self.callback(self.done, self.total)
        elif self._bar is not None:
            self._bar.advance(self._task)
        elif self.enabled:
            self._line(f"sweep: {self.done}/{self.total} chunks "
                       f"({100 * self.done // self.total}%)")

    def stop(self) -> None:
        if self._bar is not None:
            self._bar.stop()
            self._bar = None


# ----------------------------------------------------------------------------- schedulers


def _scheduler_kind(scheduler: str) -> str:
    """``"inprocess"``, ``"auto"``, ``"dask"`` or ``"address"``; raises on anything else."""
    s = str(scheduler).strip()
    if s.lower() in ("inprocess", "local"):
        return "inprocess"
    if s.lower() in ("auto", "dask"):
        return s.lower()
    if _ADDRESS.match(s):
        return "address"
    raise SchedulerError(f"scheduler must be 'auto', 'dask', 'inprocess' (or 'local') or a Dask "
                         f"scheduler address such as tcp://host:8786; got {scheduler!r}")


@contextmanager
def _dask_client(kind: str, address: str, client: Any, n_tasks: int,
                 connect_timeout: float) -> Iterator[tuple[Any, str]]:
    """A ``distributed.Client`` and its description, or ``(None, "inprocess")`` (fallback)."""
    if client is not None:
        yield client, "the given Dask client"
        return
    try:
        import distributed
    except ImportError:
        if kind == "auto":
            sys.stderr.write('note: dask.distributed is not installed; running the sweep in '
                             'this process (pip install "dask[distributed]" for parallel '
                             'chunks)\n')
            sys.stderr.flush()
            yield None, "inprocess"
            return
        raise SchedulerError(f"scheduler {address!r} needs dask.distributed: pip install "
                             '"dask[distributed]" (or use --scheduler inprocess)') from None
    if kind == "address":
        try:
            cl = distributed.Client(address, timeout=connect_timeout)
        except Exception as exc:  # OSError (timeout, refused), ValueError (bad address), ...
            raise SchedulerError(f"cannot connect to the Dask scheduler at {address!r} within "
                                 f"{connect_timeout:g} s ({type(exc).__name__}: {exc})"
                                 ) from None
        try:
            yield cl, address
        finally:
            cl.close()
        return
    current: Any = None
    try:
        current = distributed.get_client()
    except ValueError:
        pass
    if current is not None:
        yield current, "the current Dask client"
        return
    n = max(1, min(os.cpu_count() or 1, n_tasks))
    security = _local_security()
    kwargs: dict[str, Any] = {
        "n_workers": n, "threads_per_worker": 1, "processes": True,
        "host": LOCAL_HOST,  # scheduler, nannies and workers listen on the loopback only
        "dashboard_address": None, "worker_dashboard_address": None,  # no dashboards ...
        # ... but the scheduler always runs an HTTP server (on 8787 unless told otherwise):
        # an ephemeral loopback port, and (below) no routes at all
        "scheduler_kwargs": {"dashboard": False, "dashboard_address": f"{LOCAL_HOST}:0"},
        "memory_limit": "auto", "silence_logs": logging.ERROR}
    if security is not None:
        kwargs.update(protocol="tls://", security=security)
    try:
        import dask

        with dask.config.set({"distributed.scheduler.http.routes": [],
                              "distributed.worker.http.routes": []}):
            cluster = distributed.LocalCluster(**kwargs)
    except Exception as exc:
        raise SchedulerError(f"cannot start a local Dask cluster: {exc} (use --scheduler "
                             "inprocess)") from None
    how = "TLS" if security is not None else "TCP"
    try:
        with distributed.Client(cluster, security=security) as cl:
            yield cl, f"local cluster ({n} workers, {how} on {LOCAL_HOST})"
    finally:
        cluster.close()


#: The interface the local cluster listens on.
LOCAL_HOST = "127.0.0.1"


def _local_security() -> Any:
    """Temporary TLS credentials for the local cluster (None without ``cryptography``)."""
    try:
        from distributed.security import Security

        return Security.temporary()
    except ImportError:
        return None


def _run_on_dask(client: Any, cfg: SweepConfig, todo: list[int], outp: Path,
                 bar: _Progress, inputs: Mapping[str, str]) -> None:
    """One task per chunk; the chunks are counted as they finish; errors cancel the rest."""
    from distributed import as_completed

    token = uuid.uuid4().hex[:8]
    futures = client.map(_compute_chunk, [cfg] * len(todo), todo, [str(outp)] * len(todo),
                         [dict(inputs)] * len(todo),
                         key=[f"dexkin-sweep-{token}-chunk-{k:06d}" for k in todo])
    try:
        for fut in as_completed(futures):
            fut.result()  # re-raises a task's error here
            bar.advance()
    finally:
        client.cancel(futures)


def run_sweep(config: SweepConfig, out: str | Path, *, scheduler: str = "auto",
              client: Any = None, progress: bool | Callable[[int, int], None] = True,
              connect_timeout: float = 5.0) -> SweepSummary:
    """Run (or resume) a sweep into the directory ``out`` (module docstring).

    Args:
        config: the sweep's parameters.
        out: output directory (created; a manifest there must match ``config``).
        scheduler: ``"auto"``, ``"dask"``, ``"inprocess"`` (alias ``"local"``) or a Dask
            scheduler address (``"tcp://host:8786"``).
        client: a ``distributed.Client`` to use (with ``"auto"`` or ``"dask"``).
        progress: True: a progress display on stderr (a rich bar on a terminal, else one line
            per chunk); False: none; a callable: called with (chunks done, chunks total) after
            each chunk.
        connect_timeout: seconds to wait for a scheduler address to answer (at most
            :data:`MAX_CONNECT_TIMEOUT`).

    Raises:
        DexkinError: bad parameters, an invalid scenario or a file it reads missing, a
            different sweep in ``out`` (other parameters, other contents of the scenario or
            its files, another dexkin version: the message says which), pyarrow missing for
            Parquet, an input file edited while the sweep runs, an error computing a chunk.
        SchedulerError: an unknown scheduler, Dask missing for ``"dask"`` or an address, an
            unreachable address, a connect_timeout out of bounds.
    """
    cfg = _resolve(config)
    if cfg.format not in ("parquet", "npz"):
        raise DexkinError(f"format must be 'parquet' or 'npz'; got {cfg.format!r}")
    if cfg.format == "parquet" and not _parquet_available():
        raise DexkinError("format 'parquet' needs pyarrow (pip install pyarrow); or use 'npz'")
    kind = _scheduler_kind(scheduler)
    if client is not None and kind not in ("auto", "dask"):
        raise SchedulerError(f"a client was given with scheduler {scheduler!r}; use 'auto' or "
                             "'dask' with a client")
    try:
        timeout = float(connect_timeout)
    except (TypeError, ValueError):
        timeout = math.nan
    if not (math.isfinite(timeout) and 0 < timeout <= MAX_CONNECT_TIMEOUT):
        raise SchedulerError(f"connect_timeout must be a number of seconds in (0, "
                             f"{MAX_CONNECT_TIMEOUT:g}]; got {_bounded_repr(connect_timeout)}")
    inputs = _input_hashes(cfg.scenario)
    outp = Path(out).resolve()
    outp.mkdir(parents=True, exist_ok=True)
    manifest = outp / "manifest.json"
    if manifest.exists():
        try:
            old = json.loads(read_text_file(manifest, "sweep manifest", DexkinError))
        except (ValueError, RecursionError, DexkinError):
            old = None
        diff = _manifest_differences(old, cfg, inputs)
        if diff:
            raise DexkinError(f"{outp} holds a different sweep ({'; '.join(diff)}); use another "
                              "directory, or the same parameters and inputs to resume it")
    else:
        tmp = manifest.with_name(f"manifest.json.tmp{os.getpid()}")
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(json.dumps(_manifest(cfg, inputs), indent=2))
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, manifest)
    n_chunks = -(-cfg.samples // cfg.chunk_size)
    todo = [k for k in range(n_chunks) if not _chunk_path(outp, k, cfg.format).exists()]
    used = "none"
    bar = _Progress(progress, n_chunks, n_chunks - len(todo))
    if todo:
        bar.start()
        try:
            if kind == "inprocess":
                used = "inprocess"
            else:
                with _dask_client(kind, str(scheduler).strip(), client, len(todo),
                                  timeout) as (cl, used):
                    if cl is not None:
                        _run_on_dask(cl, cfg, todo, outp, bar, inputs)
            if used == "inprocess":
                for k in todo:
                    _compute_chunk(cfg, k, outp, inputs)
                    bar.advance()
        finally:
            bar.stop()
    data = read_sweep(outp)
    closed = np.asarray(data["closed"], dtype=bool)
    frac = float(np.mean(closed)) if closed.size else None
    man = float(np.mean(data["manipulable"][closed])) if closed.any() else None
    det = float(np.mean(data["determined"][closed])) if closed.any() else None
    return SweepSummary(str(outp), n_chunks, len(todo), n_chunks - len(todo), cfg.samples,
                        man, det, used, cfg.mode, str(cfg.vary), frac)


def read_sweep(out: str | Path) -> dict[str, np.ndarray]:
    """All complete chunks of a sweep, concatenated column by column (sorted by sample)."""
    outp = Path(out)
    parts: list[dict[str, np.ndarray]] = []
    for path in sorted(outp.glob("chunk-*.npz")) + sorted(outp.glob("chunk-*.parquet")):
        if path.suffix == ".npz":
            with np.load(path, allow_pickle=False) as z:  # data only, never pickles
                parts.append({k: z[k] for k in z.files})
        else:
            import pyarrow.parquet as pq  # type: ignore[import-untyped,import-not-found,unused-ignore]

            t = pq.read_table(path)
            parts.append({k: t.column(k).to_numpy() for k in t.column_names})
    if not parts:
        return {"sample": np.zeros(0, dtype=np.int64), "closed": np.zeros(0, bool),
                "manipulable": np.zeros(0, bool), "determined": np.zeros(0, bool)}
    cols = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    order = np.argsort(cols["sample"], kind="stable")
    return {k: v[order] for k, v in cols.items()}
