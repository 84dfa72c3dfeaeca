"""Sweeps: the full pipeline over many sampled states, in chunks, resumable, on Dask.

:func:`run_sweep` samples ``samples`` states around a scenario's state, runs
:class:`~dexkin.fast.pipeline.FastPipeline` on each chunk of ``chunk_size`` states and writes
one file per chunk into ``out``:

* ``chunk-000123.parquet`` (with pyarrow) or ``chunk-000123.npz``: one row per state — the
  sample index, θ, the sampled contact coordinates and pose twist when they vary, the decisions
  (manipulable, determined, ranks) and margins;
* ``manifest.json``: the sweep's parameters (written first; a resumed sweep must match them).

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

**Resumable.**  A chunk file is written under a temporary name and renamed when complete
(``os.replace``), so an interrupted sweep leaves only whole chunks (and perhaps a temporary
file, never read); running the same sweep again skips the chunks already there.  The manifest
records the resolved parameters (mode, varied groups, σ, seed, chunk size, ...); a sweep with
other parameters in the same directory is refused.

**Schedulers** (``scheduler=``):

* ``"auto"`` (default): the current ``dask.distributed`` client of this process if there is one,
  else a new local cluster (``distributed.LocalCluster``: min(CPU count, chunks to compute)
  single-threaded worker processes, each with the default share of memory, no dashboard),
  closed at the end.  Without ``dask[distributed]`` installed the chunks run in this process,
  after a one-line note on stderr.
* ``"dask"``: as ``"auto"``, but Dask is required (an error without it).
* an address such as ``"tcp://host:8786"``: a ``distributed.Client`` connected to that
  scheduler (within ``connect_timeout`` seconds).  Its workers must have dexkin installed and
  see the scenario file and ``out`` at the same paths (a shared file system).
* ``"inprocess"`` (alias ``"local"``): the chunks one after the other in this process, no Dask.

On Dask every chunk is one task (:func:`_compute_chunk`, submitted with ``Client.map``); the
workers write the chunk files themselves, and this process collects the tasks as they finish
(``distributed.as_completed``), updating the progress display per chunk.  With ``processes``
workers (the default local cluster) a script calling :func:`run_sweep` must guard its entry
point with ``if __name__ == "__main__":`` (the worker processes are spawned).
"""

from __future__ import annotations

import json
import logging
import math
import operator
import os
import re
import sys
import threading
import uuid
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dexkin.exceptions import DexkinError
from dexkin.fast.compiled import CompiledGrasp
from dexkin.fast.pipeline import FastPipeline
from dexkin.lie import se3

__all__ = [
    "DEFAULT_THETA_SIGMA",
    "MODES",
    "SCHEDULERS",
    "VARY_GROUPS",
    "SchedulerError",
    "SweepConfig",
    "SweepSummary",
    "grid_offsets",
    "grid_points_per_axis",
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

_SIGMA_OF = {"joints": "theta_sigma", "contacts": "eta_sigma", "pose": "pose_sigma"}
_OPTION_OF = {"theta_sigma": "--theta-sigma", "eta_sigma": "--eta-sigma",
              "pose_sigma": "--pose-sigma"}
_ADDRESS = re.compile(r"^([a-z][a-z0-9+.-]*://.+|[A-Za-z0-9_.\-\[\]:]+:\d+)$")


class SchedulerError(DexkinError):
    """The scheduler cannot be used: unknown name, Dask missing, unreachable address."""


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
        scheduler: what ran the chunks (``"inprocess"``, ``"local cluster (N workers)"``, an
            address, ...; ``"none"`` when there was nothing to compute).
        mode: the sampling mode.
        vary: the varied groups, comma-separated.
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


def _parquet_available() -> bool:
    try:
        import pyarrow  # type: ignore[import-untyped,import-not-found,unused-ignore]  # noqa: F401
    except ImportError:
        return False
    return True


def _chunk_path(out: Path, k: int, fmt: str) -> Path:
    return out / f"chunk-{k:06d}.{fmt}"


# ----------------------------------------------------------------------------- parameters


def _sigma_error(name: str, value: object, expected: str) -> DexkinError:
    return DexkinError(f"{name} ({_OPTION_OF[name]}) must be {expected}; got {value!r}")


def _resolve(config: SweepConfig) -> SweepConfig:
    """``config`` with everything explicit: mode, the varied groups, every σ (0 when fixed).

    Raises:
        DexkinError: an unknown mode or group, a negative or non-finite σ, a varied group with
            σ = 0 (or pose/contacts without their σ), a σ > 0 for a group that does not vary.
    """
    try:
        samples, chunk_size = operator.index(config.samples), operator.index(config.chunk_size)
        seed = operator.index(config.seed)
    except TypeError:
        samples = chunk_size = seed = 0
    if samples < 1 or chunk_size < 1 or seed < 0:
        raise DexkinError(f"samples and chunk_size must be integers ≥ 1 and seed an integer "
                          f"≥ 0; got {config.samples!r}, {config.chunk_size!r}, "
                          f"{config.seed!r}")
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


def _same_sweep(old: object, cfg: SweepConfig) -> bool:
    """Whether a manifest's content describes the resolved sweep ``cfg`` (older ones too)."""
    if not isinstance(old, dict) or not set(old) <= {f.name for f in fields(SweepConfig)}:
        return False
    try:
        return _resolve(SweepConfig(**old)) == cfg
    except (TypeError, DexkinError):
        return False


def _differences(old: object, cfg: SweepConfig) -> str:
    """The parameters in which a manifest's sweep differs from ``cfg``, for the error."""
    if not isinstance(old, dict):
        return f"unreadable manifest: {old!r}"
    try:
        theirs = asdict(_resolve(SweepConfig(**old)))
    except (TypeError, DexkinError):
        theirs = old
    ours = asdict(cfg)
    diff = [f"{k} {theirs.get(k)!r} there, {v!r} here" for k, v in ours.items()
            if theirs.get(k) != v]
    diff += [f"unknown {k} {v!r} there" for k, v in theirs.items() if k not in ours]
    return "; ".join(diff) or "manifest differs"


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


def _pipeline(scenario: str) -> tuple[Any, Any, CompiledGrasp, FastPipeline]:
    """The scenario's grasp, state, compiled grasp and pipeline (built once per thread)."""
    cache: dict[str, tuple[Any, Any, CompiledGrasp, FastPipeline]] | None = getattr(
        _LOCAL, "pipelines", None)
    if cache is None:
        cache = _LOCAL.pipelines = {}
    if scenario not in cache:
        from dexkin.io import build_scenario, load_scenario

        built = build_scenario(load_scenario(scenario))
        cg = CompiledGrasp(built.grasp)
        cache[scenario] = (built.grasp, built.state, cg, FastPipeline(cg))
    return cache[scenario]


def _samples(cfg: SweepConfig, cg: CompiledGrasp, state: Any, k: int,
             B: int) -> tuple[F, F, F, F]:
    """θ (B, n), g (B, 4, 4), η (B, m, 5) and the pose twists ξ (B, 6) of chunk k (B states)."""
    th0, g0, e0 = cg.state_arrays(state)
    n, m = th0.shape[-1], e0.shape[-2]
    ts, ps, es = float(cfg.theta_sigma or 0), float(cfg.pose_sigma or 0), \
        float(cfg.eta_sigma or 0)
    if cfg.mode == "random":
        rng = np.random.default_rng(cfg.seed + k)
        dth = ts * rng.standard_normal((B, n))
        xi = ps * rng.standard_normal((B, 6))
        deta = es * rng.standard_normal((B, m, 5))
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
        dth = part.get("joints", np.zeros((B, n)))
        deta = part.get("contacts", np.zeros((B, 5 * m))).reshape(B, m, 5)
        xi = part.get("pose", np.zeros((B, 6)))
    return th0 + dth, g0 @ se3.exp(xi), e0 + deta, xi


def _compute_chunk(cfg: SweepConfig, k: int, out: str | Path) -> str:
    """Compute and write chunk k of the resolved sweep ``cfg`` into ``out``; its path.

    Idempotent (returns at once if the chunk file exists).  Top-level and picklable: this is
    the Dask task.  The file is written under a temporary name and renamed when complete.
    """
    outp = Path(out)
    path = _chunk_path(outp, k, cfg.format)
    if path.exists():
        return str(path)
    grasp, state, cg, pipe = _pipeline(cfg.scenario)
    start = k * cfg.chunk_size
    B = min(cfg.chunk_size, cfg.samples - start)
    th, g, eta, xi = _samples(cfg, cg, state, k, B)
    r = pipe(th, g, eta, np.zeros(6 + grasp.cdof), np.zeros(grasp.n))
    cols: dict[str, np.ndarray] = {
        "sample": np.arange(start, start + B),
        "manipulable": r.manipulability.manipulable,
        "manipulability_residual": r.manipulability.residual,
        "rank_J_f": r.manipulability.rank_J_f,
        "sigma_min_J_f": r.manipulability.sigma_J_f[:, -1],
        "determined": r.determinacy.determined,
        "rank_J_oc": r.determinacy.rank_J_oc,
        "sigma_min_J_oc": r.determinacy.sigma_min,
        "any_theta_dot_feasible": r.determinacy.any_theta_dot_feasible,
    }
    for j in range(grasp.n):
        cols[f"theta_{j}"] = th[:, j]
    varied = str(cfg.vary).split(",")
    if "contacts" in varied:
        for i in range(eta.shape[1]):
            for j in range(5):
                cols[f"eta_{i}_{j}"] = eta[:, i, j]
    if "pose" in varied:
        for j in range(6):
            cols[f"pose_xi_{j}"] = xi[:, j]
    tmp = path.with_name(path.name + f".tmp{os.getpid()}-{threading.get_ident()}")
    if cfg.format == "parquet":
        import pyarrow as pa  # type: ignore[import-untyped,import-not-found,unused-ignore]
        import pyarrow.parquet as pq  # type: ignore[import-untyped,import-not-found,unused-ignore]

        pq.write_table(pa.table(cols), tmp)
    else:
        with open(tmp, "wb") as fh:
            np.savez(fh, **cols)  # type: ignore[arg-type,unused-ignore]
    os.replace(tmp, path)  # atomic: a killed sweep leaves no partial chunk under the name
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
    try:
        cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                           dashboard_address=None, memory_limit="auto",
                                           silence_logs=logging.ERROR)
    except Exception as exc:
        raise SchedulerError(f"cannot start a local Dask cluster: {exc} (use --scheduler "
                             "inprocess)") from None
    try:
        with distributed.Client(cluster) as cl:
            yield cl, f"local cluster ({n} workers)"
    finally:
        cluster.close()


def _run_on_dask(client: Any, cfg: SweepConfig, todo: list[int], outp: Path,
                 bar: _Progress) -> None:
    """One task per chunk; the chunks are counted as they finish; errors cancel the rest."""
    from distributed import as_completed

    token = uuid.uuid4().hex[:8]
    futures = client.map(_compute_chunk, [cfg] * len(todo), todo, [str(outp)] * len(todo),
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
        connect_timeout: seconds to wait for a scheduler address to answer.

    Raises:
        DexkinError: bad parameters, a different sweep in ``out``, pyarrow missing for
            Parquet, an error computing a chunk.
        SchedulerError: an unknown scheduler, Dask missing for ``"dask"`` or an address, an
            unreachable address.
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
    if not (math.isfinite(connect_timeout) and connect_timeout > 0):
        raise SchedulerError(f"connect_timeout must be a number of seconds > 0; got "
                             f"{connect_timeout!r}")
    outp = Path(out).resolve()
    outp.mkdir(parents=True, exist_ok=True)
    manifest = outp / "manifest.json"
    if manifest.exists():
        try:
            old = json.loads(manifest.read_text())
        except ValueError:
            old = None
        if not _same_sweep(old, cfg):
            raise DexkinError(f"{outp} holds a different sweep ({_differences(old, cfg)}); use "
                              "another directory, or the same parameters to resume it")
    else:
        tmp = manifest.with_name(f"manifest.json.tmp{os.getpid()}")
        tmp.write_text(json.dumps(asdict(cfg), indent=2))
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
                                  connect_timeout) as (cl, used):
                    if cl is not None:
                        _run_on_dask(cl, cfg, todo, outp, bar)
            if used == "inprocess":
                for k in todo:
                    _compute_chunk(cfg, k, outp)
                    bar.advance()
        finally:
            bar.stop()
    data = read_sweep(outp)
    man = float(np.mean(data["manipulable"])) if len(data["sample"]) else None
    det = float(np.mean(data["determined"])) if len(data["sample"]) else None
    return SweepSummary(str(outp), n_chunks, len(todo), n_chunks - len(todo), cfg.samples,
                        man, det, used, cfg.mode, str(cfg.vary))


def read_sweep(out: str | Path) -> dict[str, np.ndarray]:
    """All complete chunks of a sweep, concatenated column by column (sorted by sample)."""
    outp = Path(out)
    parts: list[dict[str, np.ndarray]] = []
    for path in sorted(outp.glob("chunk-*.npz")) + sorted(outp.glob("chunk-*.parquet")):
        if path.suffix == ".npz":
            with np.load(path) as z:
                parts.append({k: z[k] for k in z.files})
        else:
            import pyarrow.parquet as pq  # type: ignore[import-untyped,import-not-found,unused-ignore]

            t = pq.read_table(path)
            parts.append({k: t.column(k).to_numpy() for k in t.column_names})
    if not parts:
        return {"sample": np.zeros(0, dtype=np.int64), "manipulable": np.zeros(0, bool),
                "determined": np.zeros(0, bool)}
    cols = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    order = np.argsort(cols["sample"], kind="stable")
    return {k: v[order] for k, v in cols.items()}
