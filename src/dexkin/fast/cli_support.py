"""What ``dexkin bench`` and ``dexkin sweep`` print, as functions returning text or JSON.

The CLI stays thin (STYLE.md §9): its commands parse options, call one of these and print the
string.  The typer commands, for ``src/dexkin/cli.py`` (they use the module's ``app``,
``_guarded``/``_fail`` conventions and ``typer``/``Annotated`` imports)::

    @app.command("bench")
    def bench_command(
        json_out: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False,
        quick: Annotated[bool, typer.Option("--quick", help="Fewer repeats (< 1 min).")] = False,
    ) -> None:
        \"\"\"Benchmark the batched pipeline against per-config NumPy and Pinocchio loops.\"\"\"
        from dexkin.fast.cli_support import bench_output

        typer.echo(bench_output(json_output=json_out, quick=quick))

    @app.command("sweep")
    def sweep_command(
        scenario: Annotated[str, typer.Argument(help="Scenario YAML file.")],
        samples: Annotated[int, typer.Option("--samples", help="Number of states.")],
        out: Annotated[Path, typer.Option("--out", help="Output directory (resumable).")],
        chunk_size: Annotated[int, typer.Option("--chunk-size")] = 10_000,
        seed: Annotated[int, typer.Option("--seed")] = 0,
        theta_sigma: Annotated[float, typer.Option("--theta-sigma")] = 0.05,
        pose_sigma: Annotated[float, typer.Option("--pose-sigma")] = 0.0,
        eta_sigma: Annotated[float, typer.Option("--eta-sigma")] = 0.0,
        fmt: Annotated[str, typer.Option("--format", help="npz or parquet")] = "npz",
        scheduler: Annotated[str, typer.Option("--scheduler", help="local or dask")] = "local",
        json_out: Annotated[bool, typer.Option("--json")] = False,
        traceback: Annotated[bool, typer.Option("--traceback")] = False,
    ) -> None:
        \"\"\"Run the pipeline over sampled states in chunks; re-run to resume.\"\"\"
        from dexkin.fast.cli_support import sweep_output

        with _guarded(traceback, scenario):
            typer.echo(sweep_output(scenario, samples=samples, out=out, chunk_size=chunk_size,
                                    seed=seed, theta_sigma=theta_sigma, pose_sigma=pose_sigma,
                                    eta_sigma=eta_sigma, fmt=fmt, scheduler=scheduler,
                                    json_output=json_out))

Errors are :class:`~dexkin.exceptions.DexkinError` (``_guarded`` turns them into one line on
stderr and exit status 2).
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

from dexkin.fast.bench import format_table, run_benchmark
from dexkin.fast.sweep import SweepConfig, run_sweep

__all__ = ["bench_output", "sweep_output"]


def bench_output(*, json_output: bool = False, quick: bool = False) -> str:
    """``dexkin bench [--json] [--quick]``: the table, or the JSON document.

    JSON: ``{"hands": [{"name", "fingers", "joints", "batch_us_per_config", "single_call_us",
    "reference_us_per_config", "pinocchio_us_per_config", ...}], "machine": {...}}``.
    """
    res = run_benchmark(quick=quick)
    return json.dumps(res, indent=2) if json_output else format_table(res)


def sweep_output(scenario: str, *, samples: int, out: str | Path, chunk_size: int = 10_000,
                 seed: int = 0, theta_sigma: float = 0.05, pose_sigma: float = 0.0,
                 eta_sigma: float = 0.0, fmt: str = "npz", scheduler: str = "local",
                 json_output: bool = False) -> str:
    """``dexkin sweep SCENARIO --samples N --out DIR ...``: run or resume; a summary."""
    cfg = SweepConfig(scenario=str(scenario), samples=int(samples), chunk_size=int(chunk_size),
                      seed=int(seed), theta_sigma=float(theta_sigma),
                      pose_sigma=float(pose_sigma), eta_sigma=float(eta_sigma), format=fmt)
    s = run_sweep(cfg, out, scheduler=scheduler)
    if json_output:
        return json.dumps(asdict(s), indent=2)
    frac = ("—" if s.manipulable_fraction is None else f"{100 * s.manipulable_fraction:.1f}%")
    det = ("—" if s.determined_fraction is None else f"{100 * s.determined_fraction:.1f}%")
    return (f"sweep {s.out}: {s.samples} samples in {s.chunks} chunks ({s.computed} computed, "
            f"{s.skipped} already done); manipulable {frac}, kinematically determined {det}")
