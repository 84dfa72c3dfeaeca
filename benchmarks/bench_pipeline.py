"""The full-pipeline benchmark (fast path vs per-config NumPy/SciPy and Pinocchio loops).

Run:  python benchmarks/bench_pipeline.py [--json] [--quick]
(the same as ``dexkin bench``; see docs/performance.md).
"""

from __future__ import annotations

from dexkin.app.bench import main

if __name__ == "__main__":
    main()
