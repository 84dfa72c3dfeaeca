"""The compiled kernel (Numba, optional): the whole pipeline for a batch of states.

Imported by :mod:`dexkin.fast.pipeline` only when Numba is installed (``pip install numba``)
and the grasp fits the kernel; it falls back to the batched NumPy path otherwise.  One call of
:func:`dexkin.fast.kernels.driver.pipeline_batch_flat` loops over the batch in compiled code;
for each state it computes forward kinematics and body Jacobians, the contact geometry in closed
form, J_c, J_gc, J_oc, J_f, G, J_h, the section 4 tests and the dextrous inverse and forward
solves — the same numbers as the NumPy path (tested equal to 1e-10, tests/fast).

Small-matrix linear algebra is written here (LAPACK's per-call overhead and Numba's small
allocations would dominate at these sizes; LAPACK's SVD is still used near rank tolerances,
so that those decisions are the reference path's).  Modules, in import order:

* :mod:`~dexkin.fast.kernels.constants` — every tolerance and integer code (no Numba);
* :mod:`~dexkin.fast.kernels.arguments` — the grouped arguments: :class:`KernelLayout` (the
  grasp's constant arrays), :class:`KernelInputs`, :class:`KernelSettings`,
  :class:`KernelOutputs` (no Numba);
* linear algebra: :mod:`~dexkin.fast.kernels.qr` (Householder QR, reflectors, back
  substitution), :mod:`~dexkin.fast.kernels.jacobi` (cyclic Jacobi eigenvalues),
  :mod:`~dexkin.fast.kernels.tridiag` (tridiagonalization, Sturm counts, Laguerre /
  bisection extremes), :mod:`~dexkin.fast.kernels.gram` (J_ocᵀ J_oc, its Cholesky factor and
  solves) — tested against LAPACK in tests/fast/kernels;
* :mod:`~dexkin.fast.kernels.charts` — surface chart geometry in closed form;
* :mod:`~dexkin.fast.kernels.matrices` — J_oc, J_f, G, J_h per state;
* :mod:`~dexkin.fast.kernels.joc` — J_oc's structured QR and products;
* :mod:`~dexkin.fast.kernels.driver` — ``pipeline_batch_flat``: the batch loop, the section 4
  tests and the inverse and forward solves of each state;
* :mod:`~dexkin.fast.kernels.checks` — the validated one-state call's input test
  (``state_valid``, :meth:`~dexkin.fast.compiled.CompiledGrasp.valid_single` compiled) and
  the finiteness test of the outputs (``all_finite``, run by the driver when asked);
* :mod:`~dexkin.fast.kernels.packed` — the layout cut from the two buffers of
  :func:`~dexkin.fast.kernels.arguments.pack_layout`.

Performance notes (each measured against the single-file kernel this package replaced, which
the package matches to within a few per cent):

* the scratch arrays of :func:`~dexkin.fast.kernels.matrices.matrices` are allocated by an
  ``inline="always"`` function, so that the compiler sees distinct fresh arrays where they
  are used (allocated behind a call, the matrices took 20 % longer);
* named tuples cost reference-count updates where their arrays are taken out, and a compiled
  function taking them costs more at each call: the per-state work of the driver and of
  :func:`~dexkin.fast.kernels.matrices.matrices` is one loop body each, over arrays unpacked
  once (a function per step of section 4 and the solves measured +30–40 % per state as
  separate functions, +8–20 % inlined);
* Python calls enter through ``driver.pipeline_batch_flat`` with the tuples' fields as positional
  arguments (four named tuples cost ~7 µs more per call to type); the batch loop is that
  function's own body. Each array argument still costs ~0.15 µs to type and unbox, so the
  layout's 21 arrays come packed in two (:class:`~dexkin.fast.kernels.arguments.PackedLayout`),
  and the results' flags and the outputs' finiteness are written by the kernel (7 NumPy
  comparisons and a second compiled call, ~7 µs).  (Cutting the ~80 scratch arrays out of
  buffers kept by the caller saved ~2.5 µs of a one-state call, but their reshapes made the
  first compile ~15 s longer.)

Compile time (the first call compiles everything; measured per function with Numba's
``numba:compile`` events):

* the small helpers (the reflectors and products of :mod:`~dexkin.fast.kernels.qr`, the
  3 × 3 products and the chart geometry of the matrices, the steps of
  :func:`~dexkin.fast.kernels.tridiag.extremes3`, J_ocᵀ J_oc, the sort) are
  ``forceinline=True``: compiled once each, then inlined by LLVM where they are called, the
  same machine code as Numba's own inlining (``inline="always"``), which copies the callee's
  IR into every call site (each block with a deep copy of the whole scope) and types it
  there again — that copying and typing was a third of the first compile;
* the functions called with literal arguments from several places (the QR routines,
  ``jacobi_eigs``, the tridiagonal routines) have one explicit signature (compiled at import):
  Numba would otherwise compile one specialisation per combination of literal values;
* the functions reached only from compiled code are compiled with
  ``no_cpython_wrapper=True`` (a wrapper unboxing tuples of ~90 arrays costs ~2 s of compile
  time each).  The linear algebra keeps its wrappers (tests/fast/kernels call it directly);
* LLVM's loop unrolling is off while the kernel compiles (:func:`compile_options`): with it,
  every fixed 6 × 6, 5 × 5 and 3 × 3 loop was unrolled in full, and optimising and generating
  the unrolled code was ~30 % of the first compile. Off: 46.6 against 67.9 s of CPU from the
  pipelines' construction to the first result (four-finger hand, fresh ``NUMBA_CACHE_DIR``,
  the two runs concurrent at load 4-6; 31.4 against 45.9 at load 1-3; 40.0 against 54.4 and
  45.3 against 65.1 s in two other such pairs), the 90 result arrays of three hands
  byte-equal, the batched pipeline and the single call no slower (min of 5 interleaved runs:
  13.8 against 14.8 µs/config at B = 1000, 41.9 against 44.6 µs). Not kept: Numba's
  optimisation level (``NUMBA_OPT``, also process-wide) 2 or 1 instead of 3, 48.0 and 45.7 s
  against 54.4 with unrolling, the batched pipeline ~10 % slower at 1; with unrolling off,
  level 2 or 1 or no loop vectorisation saved nothing more (45-47 s against 45.3), nor LLVM's
  ``-disable-lsr`` (25.5 s for the first call both ways, load 1.5);
* the first compile takes about :data:`FIRST_COMPILE_CPU_S` s of CPU (four-finger hand, fresh
  ``NUMBA_CACHE_DIR``); loading it from the cache, well under a second.

Numba's on-disk cache (``@njit(cache=True)``, files ``*.nbi``/``*.nbc`` in this package's
``__pycache__``) keys each function on its own source file only, not on those of the
functions it calls: after an edit of, say, qr.py, the driver's cached machine code would still
hold the old QR.  :func:`_drop_stale_cache` (run on import of this package) therefore deletes
every cache file of the package older than its newest source file, and the next call
recompiles.  A process that was already running during the edit can still write stale code;
with ``NUMBA_CACHE_DIR`` set the cache is in that directory (also checked).
"""

from __future__ import annotations

import hashlib
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TextIO

__all__ = ["FIRST_COMPILE_CPU_S", "announce_first_compile", "compile_options"]


def _cache_dirs(here: Path) -> list[Path]:
    """Where Numba keeps the cache of the sources in ``here``: in the tree, or elsewhere.

    With ``NUMBA_CACHE_DIR`` set, Numba's directory is ``<dir name>_<sha1 of its path>`` in it.
    """
    dirs = [here / "__pycache__"]
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        dirs.append(Path(user) / f"{here.name}_{hashlib.sha1(str(here).encode()).hexdigest()}")
    return dirs


def _drop_stale_cache(source_dir: str | None = None) -> None:
    """Delete the Numba cache files older than the newest source (the package docstring).

    Args:
        source_dir: the directory of the sources (default: this package's).

    Best effort: a file that cannot be read or removed is left (Numba then checks it as usual).
    """
    here = Path(os.path.abspath(source_dir or os.path.dirname(__file__)))
    try:
        newest = max(p.stat().st_mtime_ns for p in here.glob("*.py"))
    except (OSError, ValueError):
        return
    for d in _cache_dirs(here):
        try:
            files = [f for f in d.iterdir() if f.suffix in (".nbi", ".nbc")]
        except OSError:
            continue
        for f in files:
            try:
                if f.stat().st_mtime_ns < newest:
                    f.unlink()
            except OSError:
                pass


_drop_stale_cache()


@contextmanager
def compile_options() -> Iterator[None]:
    """Within: what Numba compiles is optimised without LLVM's loop unrolling.

    Wraps llvmlite's ``create_pass_builder`` (through which Numba's new-pass-manager code
    generation, e.g. 0.68's, builds every LLVM optimisation pipeline) so that its tuning
    options have ``loop_unrolling`` off, Numba's other settings kept; the compile-time reason
    is in the package docstring.  Numba's compiler lock is held throughout, so that no other
    thread compiles meanwhile.  Without that function, or with a Numba that does not use it
    (the legacy pass manager), nothing changes: the kernel then compiles as before.
    Unrolling does not change the arithmetic (no fast-math flags): the results are the same.
    """
    try:
        from llvmlite import binding as llvm  # type: ignore[import-untyped]
        from numba.core.compiler_lock import global_compiler_lock
    except ImportError:
        yield
        return
    original = getattr(llvm, "create_pass_builder", None)
    if original is None:
        yield
        return

    def no_unrolling(tm: Any, pto: Any) -> Any:
        pto.loop_unrolling = False
        return original(tm, pto)

    with global_compiler_lock:
        llvm.create_pass_builder = no_unrolling
        try:
            yield
        finally:
            llvm.create_pass_builder = original

#: CPU seconds of the kernel's first compile, as measured (four-finger hand, fresh
#: ``NUMBA_CACHE_DIR``, construction to first result: 46.6 s at load 4-6 against 67.9 s with loop
#: unrolling, the two runs concurrent; 40-47 s in three such runs at load 4-9, 30-31 s in two at
#: load 1-3); the estimate the first-use message gives.
FIRST_COMPILE_CPU_S = 45

_announced = False


def announce_first_compile(dispatcher: object, stream: TextIO | None = None) -> bool:
    """Say on stderr, once per process, that the kernel is about to be compiled.

    Called before the first call of the driver in a process: when no machine code for it is
    loaded yet and Numba's cache holds none either, one line tells the user that the wait
    ahead is a one-time compile.  Silent when the cache has the kernel (it only loads), and
    when the environment sets ``DEXKIN_COMPILE_NOTICE=0``.

    Args:
        dispatcher: the Numba dispatcher of ``driver.pipeline_batch_flat``.
        stream: where to write (default ``sys.stderr``).

    Returns:
        True when the line was written.
    """
    global _announced
    if (_announced or getattr(dispatcher, "signatures", None)
            or os.environ.get("DEXKIN_COMPILE_NOTICE") == "0"):
        return False
    _announced = True
    cache = getattr(dispatcher, "_cache", None)
    where = getattr(cache, "cache_path", None)
    fn = getattr(dispatcher, "py_func", None)
    name = getattr(fn, "__qualname__", "")
    stem = str(getattr(fn, "__module__", "")).rsplit(".", 1)[-1]
    if where and name and any(Path(where).glob(f"{stem}.{name}-*.nbi")):
        return False
    out = sys.stderr if stream is None else stream
    out.write(f"dexkin: compiling the fast kernel once, about {FIRST_COMPILE_CPU_S} s of CPU "
              f"(cached afterwards{' in ' + str(where) if where else ''})\n")
    out.flush()
    return True
