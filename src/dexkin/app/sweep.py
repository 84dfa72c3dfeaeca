"""Sweeps: the full pipeline over many sampled states, in chunks, resumable, on Dask.

The driver of ``dexkin sweep``.  :func:`run_sweep` samples ``samples`` states around a
scenario's state (:func:`dexkin.fast.sampling.sample_states`), projects them onto closure
(:func:`dexkin.fast.sampling.project_onto_closure`), runs
:class:`~dexkin.fast.pipeline.FastPipeline` on each chunk of ``chunk_size`` states and writes
one file per chunk into ``out``:

* ``chunk-000123.parquet`` (with pyarrow) or ``chunk-000123.npz``: one row per state (columns
  below);
* ``manifest.json``: the sweep's parameters, the SHA-256 of the scenario file and of every file
  it reads, and the dexkin version (written first; a resumed sweep must match all of them;
  :mod:`dexkin.app.sweep_manifest`).

:func:`sweep_output` is what ``dexkin sweep`` prints; the parameters and their bounds are in
:mod:`dexkin.app.sweep_config`, the schedulers in :mod:`dexkin.app.sweep_dask`.

**What varies.**  Three groups of coordinates can be sampled: ``joints`` (the n joint angles
θ), ``contacts`` (the 5 contact coordinates η of every contact, contact by contact) and
``pose`` (a twist ξ = (v, ω) applied to the object pose: ``g = g₀ · exp(ξ)``).  ``vary`` names
the groups, comma-separated (``"joints"``, ``"contacts,pose"``, ``"all"``); the others are held
at the scenario's values.  Each varied group has a size σ: ``theta_sigma`` (default 0.05 for
the joints), ``eta_sigma``, ``pose_sigma`` (no default: they must be given, > 0).  Without
``vary``, the groups whose σ is > 0 vary (so by default the joints, σ = 0.05).  A σ > 0 given
for a group outside an explicit ``vary`` is refused (it would be ignored).

**Sampling modes** (:mod:`dexkin.fast.sampling`).  ``mode="random"`` (default): Gaussian
perturbations of standard deviation σ, chunk k drawing from
``numpy.random.default_rng(seed + k)``, so that every chunk is reproducible on its own.
``mode="grid"``: the first N points of a regular tensor grid from −σ to σ on every varied
coordinate; ``seed`` is unused (stored as 0).  Chunk k always covers the sample indices
``[k·chunk_size, min((k+1)·chunk_size, N))``.  Listing the same fingers or contacts in another
order permutes the samples the same way: a sweep of the permuted scenario is the same sweep.

**Closure.**  Every sample is projected onto the position closure constraint (5) before it is
evaluated (:func:`~dexkin.fast.sampling.project_onto_closure`: Gauss–Newton over the joints
and contact coordinates, and the object pose when it varies, the sampled coordinates stiffer
than the others).  A sample is *closed* when the reference closure residual of the projected
state, its largest per-contact value, is within the scenario's closure tolerance
(``tolerances.closure``).  Samples that cannot be closed (the iteration stalls, or a contact
leaves its chart's domain) are kept but flagged, and not evaluated: their decisions are
False, their ranks −1 and their margins NaN.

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

import json
import math
import os
import threading
import uuid
from collections.abc import Callable, Mapping
from dataclasses import asdict
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from dexkin._files import read_text_file
from dexkin.app.sweep_config import (
    DEFAULT_THETA_SIGMA,
    FORMATS,
    MAX_CHUNK_SIZE,
    MAX_CHUNKS,
    MAX_CONNECT_TIMEOUT,
    MAX_SAMPLES,
    MAX_SEED,
    SweepConfig,
    SweepSummary,
    _resolve,
)
from dexkin.app.sweep_dask import SCHEDULERS, _dask_client, _Progress, _scheduler_kind
from dexkin.app.sweep_manifest import (
    _check_inputs,
    _input_hashes,
    _manifest,
    _manifest_differences,
)
from dexkin.exceptions import ArgumentError, DexkinError, SchedulerError
from dexkin.fast.compiled import CompiledGrasp
from dexkin.fast.pipeline import FastPipeline
from dexkin.fast.sampling import (
    MODES,
    VARY_GROUPS,
    ClosedSamples,
    _bounded_repr,
    project_onto_closure,
    sample_states,
)
from dexkin.grasp.grasp import Grasp, GraspState
from dexkin.lie import se3

__all__ = [
    "DEFAULT_THETA_SIGMA",
    "FORMATS",
    "MAX_CHUNKS",
    "MAX_CHUNK_SIZE",
    "MAX_CONNECT_TIMEOUT",
    "MAX_SAMPLES",
    "MAX_SEED",
    "MODES",
    "SCHEDULERS",
    "VARY_GROUPS",
    "SweepConfig",
    "SweepSummary",
    "read_sweep",
    "run_sweep",
    "sweep_output",
]


def _parquet_available() -> bool:
    try:
        import pyarrow  # type: ignore[import-untyped,import-not-found,unused-ignore]  # noqa: F401
    except ImportError:
        return False
    return True


def _chunk_path(out: Path, k: int, fmt: str) -> Path:
    return out / f"chunk-{k:06d}.{fmt}"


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
        ScenarioError: an input file differs from its recorded hash, or the scenario is invalid.
    """
    cache: dict[tuple[str, tuple[tuple[str, str], ...]], _Built] | None = getattr(
        _LOCAL, "pipelines", None)
    if cache is None:
        cache = _LOCAL.pipelines = {}
    _check_inputs(inputs, scenario)
    key = (scenario, tuple(sorted(inputs.items())))
    if key not in cache:
        from dexkin.app import build_scenario
        from dexkin.io import load_scenario

        built = build_scenario(load_scenario(scenario))
        _check_inputs(inputs, scenario)  # not edited while it was being read
        cg = CompiledGrasp(built.grasp)
        cache[key] = _Built(built.grasp, built.state, cg, FastPipeline(cg),
                            float(built.scenario.tolerances.closure))
    return cache[key]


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
    complete (:func:`_write_chunk`).
    """
    path = _chunk_path(Path(out), k, cfg.format)
    if path.exists():
        return str(path)
    _write_chunk(path, _chunk_columns(cfg, k, _pipeline(cfg.scenario, inputs)), cfg.format)
    return str(path)


def _chunk_columns(cfg: SweepConfig, k: int, b: _Built) -> dict[str, np.ndarray]:
    """The columns of chunk k (module docstring, **Columns**)."""
    grasp, cg = b.grasp, b.compiled
    start = k * cfg.chunk_size
    B = min(cfg.chunk_size, cfg.samples - start)
    varied = str(cfg.vary).split(",")
    th, g, eta, xi = sample_states(
        cg, b.state, B, mode=cfg.mode, vary=varied, seed=cfg.seed + k, samples=cfg.samples,
        start=start, sigma={"joints": float(cfg.theta_sigma or 0),
                            "contacts": float(cfg.eta_sigma or 0),
                            "pose": float(cfg.pose_sigma or 0)})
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
    return cols


def _write_chunk(path: Path, cols: dict[str, np.ndarray], fmt: str) -> None:
    """Write a chunk file atomically: a temporary file, flushed to disk, renamed."""
    tmp = path.with_name(path.name + f".tmp{os.getpid()}-{threading.get_ident()}")
    try:
        if fmt == "parquet":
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
        ArgumentError: bad parameters, a different sweep in ``out`` (other parameters, other
            contents of the scenario or its files, another dexkin version: the message says
            which), pyarrow missing for Parquet.
        ScenarioError: an invalid scenario or a file it reads missing, an input file edited
            while the sweep runs.
        DexkinError: an error computing a chunk.
        SchedulerError: an unknown scheduler, Dask missing for ``"dask"`` or an address, an
            unreachable address, a connect_timeout out of bounds.
    """
    cfg = _resolve(config)
    if cfg.format not in ("parquet", "npz"):
        raise ArgumentError(f"format must be 'parquet' or 'npz'; got {cfg.format!r}")
    if cfg.format == "parquet" and not _parquet_available():
        raise ArgumentError("format 'parquet' needs pyarrow (pip install pyarrow); or use 'npz'")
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
            old = json.loads(read_text_file(manifest, "sweep manifest", ArgumentError))
        except (ValueError, RecursionError, DexkinError):
            old = None
        diff = _manifest_differences(old, cfg, inputs)
        if diff:
            raise ArgumentError(f"{outp} holds a different sweep ({'; '.join(diff)}); use another "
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


def sweep_output(scenario: str, *, samples: int, out: str | Path, chunk_size: int = 10_000,
                 seed: int = 0, theta_sigma: float | None = None,
                 pose_sigma: float | None = None, eta_sigma: float | None = None,
                 fmt: str = "npz", mode: str = "random", vary: str | None = None,
                 scheduler: str = "auto", connect_timeout: float = 5.0, progress: bool = True,
                 json_output: bool = False) -> str:
    """``dexkin sweep SCENARIO --samples N --out DIR ...``: run or resume; a summary.

    The arguments are those of :class:`SweepConfig` and
    :func:`run_sweep`; the progress display (``progress``) goes to stderr,
    so the JSON summary (``json_output``: the fields of
    :class:`SweepSummary`) is all that is printed on stdout.
    """
    cfg = SweepConfig(scenario=str(scenario), samples=int(samples), chunk_size=int(chunk_size),
                      seed=int(seed), theta_sigma=theta_sigma, pose_sigma=pose_sigma,
                      eta_sigma=eta_sigma, format=fmt, mode=mode, vary=vary)
    s = run_sweep(cfg, out, scheduler=scheduler, progress=progress,
                  connect_timeout=connect_timeout)
    if json_output:
        return json.dumps(asdict(s), indent=2)
    frac = ("—" if s.manipulable_fraction is None else f"{100 * s.manipulable_fraction:.1f}%")
    det = ("—" if s.determined_fraction is None else f"{100 * s.determined_fraction:.1f}%")
    return (f"sweep {s.out}: {s.samples} samples ({s.mode}, varying {s.vary}) in {s.chunks} "
            f"chunks ({s.computed} computed, {s.skipped} already done; scheduler: "
            f"{s.scheduler}); manipulable {frac}, kinematically determined {det}")
