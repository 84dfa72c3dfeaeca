"""The performance layer: a grasp compiled once, evaluated and analysed over whole batches.

* :class:`CompiledGrasp` — J_oc, J_f, G, J_h (eqs. 10–12) for a batch of states at once;
* :func:`analyse`, :func:`solve_inverse`, :func:`solve_forward` — the section 4 tests and
  solves on those batches, using the block structure of J_f;
* :mod:`dexkin.fast.bench` — the benchmark behind ``dexkin bench``;
* :mod:`dexkin.fast.sweep` — chunked, resumable sweeps (optionally on Dask).

See docs/performance.md.
"""

from dexkin.fast.compiled import CompiledGrasp, FastKinematics, UnsupportedGraspError

__all__ = ["CompiledGrasp", "FastKinematics", "UnsupportedGraspError"]
