"""Sweeps: the full pipeline over many sampled states, in chunks, resumable, optionally on Dask.

:func:`run_sweep` samples ``samples`` states around a scenario's state (joint angles, object
pose and contact coordinates perturbed by Gaussians of the given sizes, from a seeded generator
per chunk so that every chunk is reproducible on its own), runs
:class:`~dexkin.fast.pipeline.FastPipeline` on each chunk and writes one file per chunk into
``out``:

* ``chunk-000123.parquet`` (with pyarrow) or ``chunk-000123.npz``: one row per state — the
  sample index, θ, the decisions (manipulable, determined, ranks) and margins;
* ``manifest.json``: the sweep's parameters (written first; a resumed sweep must match them).

A chunk file is written under a temporary name and renamed when complete, so a killed sweep
leaves only whole chunks; running the same command again skips them (**resumable**).  With
``scheduler="dask"`` (``pip install "dask[distributed]"``) the chunks are Dask delayed tasks run
on the given (or a local) cluster; otherwise they run in this process, one after the other.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dexkin.exceptions import DexkinError
from dexkin.fast.compiled import CompiledGrasp
from dexkin.fast.pipeline import FastPipeline
from dexkin.lie import se3

__all__ = ["SweepConfig", "SweepSummary", "read_sweep", "run_sweep"]


@dataclass(frozen=True)
class SweepConfig:
    """Parameters of a sweep (stored in its manifest).

    Attributes:
        scenario: path of the scenario file.
        samples: number of sampled states.
        chunk_size: states per chunk (and file).
        seed: base random seed (chunk k uses ``seed + k``).
        theta_sigma: standard deviation of the joint-angle perturbation (rad or length).
        pose_sigma: standard deviation of the object-pose twist perturbation.
        eta_sigma: standard deviation of the contact-coordinate perturbation.
        format: ``"parquet"`` or ``"npz"``.
    """

    scenario: str
    samples: int
    chunk_size: int = 10_000
    seed: int = 0
    theta_sigma: float = 0.05
    pose_sigma: float = 0.0
    eta_sigma: float = 0.0
    format: str = "npz"


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep call did."""

    out: str
    chunks: int
    computed: int
    skipped: int
    samples: int
    manipulable_fraction: float | None
    determined_fraction: float | None


def _parquet_available() -> bool:
    try:
        import pyarrow  # type: ignore[import-untyped,import-not-found,unused-ignore]  # noqa: F401
    except ImportError:
        return False
    return True


def _chunk_path(out: Path, k: int, fmt: str) -> Path:
    return out / f"chunk-{k:06d}.{fmt}"


_PIPELINES: dict[str, tuple[Any, Any, CompiledGrasp, FastPipeline]] = {}


def _pipeline(scenario: str) -> tuple[Any, Any, CompiledGrasp, FastPipeline]:
    """The scenario's grasp, state, compiled grasp and pipeline (built once per process)."""
    if scenario not in _PIPELINES:
        from dexkin.io import build_scenario, load_scenario

        built = build_scenario(load_scenario(scenario))
        cg = CompiledGrasp(built.grasp)
        _PIPELINES[scenario] = (built.grasp, built.state, cg, FastPipeline(cg))
    return _PIPELINES[scenario]


def _compute_chunk(cfg: SweepConfig, k: int, out: Path) -> str:
    """Compute and write chunk k (idempotent: returns at once if the file exists)."""
    path = _chunk_path(out, k, cfg.format)
    if path.exists():
        return str(path)
    grasp, state, cg, pipe = _pipeline(cfg.scenario)
    start = k * cfg.chunk_size
    B = min(cfg.chunk_size, cfg.samples - start)
    rng = np.random.default_rng(cfg.seed + k)
    th0, g0, e0 = cg.state_arrays(state)
    th = th0 + cfg.theta_sigma * rng.standard_normal((B, grasp.n))
    g = g0 @ se3.exp(cfg.pose_sigma * rng.standard_normal((B, 6)))
    eta = e0 + cfg.eta_sigma * rng.standard_normal((B,) + e0.shape)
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
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    if cfg.format == "parquet":
        import pyarrow as pa  # type: ignore[import-untyped,import-not-found,unused-ignore]
        import pyarrow.parquet as pq  # type: ignore[import-untyped,import-not-found,unused-ignore]

        pq.write_table(pa.table(cols), tmp)
    else:
        with open(tmp, "wb") as fh:
            np.savez(fh, **cols)  # type: ignore[arg-type,unused-ignore]
    os.replace(tmp, path)  # atomic: a killed sweep leaves no partial chunk under the name
    return str(path)


def run_sweep(config: SweepConfig, out: str | Path, *, scheduler: str = "local",
              client: Any = None,
              progress: Callable[[int, int], None] | None = None) -> SweepSummary:
    """Run (or resume) a sweep into the directory ``out`` (module docstring).

    Args:
        config: the sweep's parameters.
        out: output directory (created; a manifest there must match ``config``).
        scheduler: ``"local"`` (in process) or ``"dask"``.
        client: a ``dask.distributed.Client`` (default: the current one, or a local cluster).
        progress: called with (chunks done, chunks total) after each local chunk.

    Raises:
        DexkinError: a different sweep in ``out``, a bad format or scheduler, Dask or pyarrow
            missing.
    """
    if config.samples < 1 or config.chunk_size < 1:
        raise DexkinError(f"samples and chunk_size must be ≥ 1; got {config.samples}, "
                          f"{config.chunk_size}")
    if config.format not in ("parquet", "npz"):
        raise DexkinError(f"format must be 'parquet' or 'npz'; got {config.format!r}")
    if config.format == "parquet" and not _parquet_available():
        raise DexkinError("format 'parquet' needs pyarrow (pip install pyarrow); or use 'npz'")
    if scheduler not in ("local", "dask"):
        raise DexkinError(f"scheduler must be 'local' or 'dask'; got {scheduler!r}")
    outp = Path(out)
    outp.mkdir(parents=True, exist_ok=True)
    cfg = SweepConfig(**{**asdict(config), "scenario": str(Path(config.scenario).resolve())})
    manifest = outp / "manifest.json"
    if manifest.exists():
        old = json.loads(manifest.read_text())
        if old != asdict(cfg):
            raise DexkinError(f"{outp} holds a different sweep (manifest {old}); use another "
                              "directory or the same parameters to resume it")
    else:
        manifest.write_text(json.dumps(asdict(cfg), indent=2))
    n_chunks = -(-cfg.samples // cfg.chunk_size)
    todo = [k for k in range(n_chunks) if not _chunk_path(outp, k, cfg.format).exists()]
    if scheduler == "dask" and todo:
        try:
            import dask
            from dask.distributed import Client, get_client
        except ImportError:
            raise DexkinError('scheduler "dask" needs Dask: pip install "dask[distributed]"'
                              ) from None
        own = None
        if client is None:
            try:
                client = get_client()
            except ValueError:
                client = own = Client(processes=False)
        try:
            tasks = [dask.delayed(_compute_chunk)(cfg, k, outp) for k in todo]
            client.compute(tasks, sync=True)
        finally:
            if own is not None:
                own.close()
    else:
        for i, k in enumerate(todo):
            _compute_chunk(cfg, k, outp)
            if progress is not None:
                progress(n_chunks - len(todo) + i + 1, n_chunks)
    data = read_sweep(outp)
    man = float(np.mean(data["manipulable"])) if len(data["sample"]) else None
    det = float(np.mean(data["determined"])) if len(data["sample"]) else None
    return SweepSummary(str(outp), n_chunks, len(todo), n_chunks - len(todo), cfg.samples,
                        man, det)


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
