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

``dexkin sweep`` (``sweep_command`` in ``src/dexkin/cli.py``) parses its options
(docs/cli.md) and calls :func:`sweep_output`.

Errors are :class:`~dexkin.exceptions.DexkinError` (``_guarded`` turns them into one line on
stderr and exit status 2; a :class:`~dexkin.fast.sweep.SchedulerError` is printed without the
scenario's name in front, as it is not about the scenario).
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
                 seed: int = 0, theta_sigma: float | None = None,
                 pose_sigma: float | None = None, eta_sigma: float | None = None,
                 fmt: str = "npz", mode: str = "random", vary: str | None = None,
                 scheduler: str = "auto", connect_timeout: float = 5.0, progress: bool = True,
                 json_output: bool = False) -> str:
    """``dexkin sweep SCENARIO --samples N --out DIR ...``: run or resume; a summary.

    The arguments are those of :class:`~dexkin.fast.sweep.SweepConfig` and
    :func:`~dexkin.fast.sweep.run_sweep`; the progress display (``progress``) goes to stderr,
    so the JSON summary (``json_output``: the fields of
    :class:`~dexkin.fast.sweep.SweepSummary`) is all that is printed on stdout.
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
