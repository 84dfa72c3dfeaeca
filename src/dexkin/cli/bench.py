"""``dexkin bench``: the batched pipeline's benchmark (:func:`dexkin.app.bench.bench_output`)."""

from __future__ import annotations

from typing import Annotated

import typer

from dexkin.cli._common import TracebackOption, _echo, _guarded

__all__ = ["bench_command"]


def bench_command(
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON object.")] = False,
    quick: Annotated[bool, typer.Option("--quick", help="Fewer repeats (under a minute).")] = False,
    traceback: TracebackOption = False,
) -> None:
    """Benchmark the batched pipeline (dexkin.fast) against per-config and batched NumPy code.

    Prints µs/config and configs/s/core per stage and in total for the shipped 4- and 3-finger
    hands at batch sizes 1, 100 and 10^4, against (a) per-config NumPy/SciPy and (c) batched
    NumPy written from the paper, dexkin's reference path and Pinocchio, with the ratio to the
    flop limit (docs/performance.md).  CPU time; run with OPENBLAS_NUM_THREADS=1.
    """
    text = ""
    with _guarded(traceback, "bench"):
        from dexkin.app.bench import bench_output

        text = bench_output(json_output=as_json, quick=quick)
    _echo(text)
