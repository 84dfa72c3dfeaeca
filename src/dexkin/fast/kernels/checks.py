# mypy: ignore-errors
"""The checks of a one-state pipeline call, compiled: input acceptance and output finiteness.

A validated one-state call of :class:`~dexkin.fast.pipeline.FastPipeline` spent more time in
these two checks than in a third of the kernel (12.8 µs in
:meth:`~dexkin.fast.compiled.CompiledGrasp.valid_single`'s Python scalars, 8.5 µs in a NumPy
``isfinite`` over the concatenated outputs, 4-finger hand); compiled, they cost about a
microsecond each, most of it Numba's dispatch.

* :func:`state_valid` is :meth:`~dexkin.fast.compiled.CompiledGrasp.valid_single`'s test
  (finiteness, rigid transform within a tolerance, chart domains) on arrays, the same
  floating-point operations in the same order (tests/fast/kernels/test_checks.py: equal
  decisions on random, perturbed and boundary states);
* :func:`all_finite` — no NaN or inf in any of its arrays.
"""

from __future__ import annotations

import numpy as np
from numba import literal_unroll, njit

__all__ = ["all_finite", "state_valid"]


@njit(cache=True)
def state_valid(theta, g_po, eta, lo, hi, tol):
    """True when one state passes :meth:`CompiledGrasp.valid_single`'s test.

    Args:
        theta: ``(n,)`` joint angles.
        g_po: ``(4, 4)`` the object pose in the palm.
        eta: ``(m, 5)`` contact coordinates.
        lo: ``(m, 4)`` the lower bounds of ``eta[k, :4]`` (α_o then α_f; −inf for a periodic
            coordinate), ``CompiledGrasp.domain_bounds[0]``.
        hi: ``(m, 4)`` the upper bounds (+inf for a periodic coordinate).
        tol: the rotation tolerance (``ROTATION_TOL``).
    """
    for x in theta:
        if not np.isfinite(x):
            return False
    for i in range(4):
        for j in range(4):
            if not np.isfinite(g_po[i, j]):
                return False
    for k in range(eta.shape[0]):
        for j in range(5):
            if not np.isfinite(eta[k, j]):
                return False
    for a in range(3):  # columns a, b of the rotation block: R^T R = I
        for b in range(a, 3):
            d = 0.0
            for k in range(3):
                d += g_po[k, a] * g_po[k, b]
            d -= 1.0 if a == b else 0.0
            if abs(d) > tol:
                return False
    r0, r1, r2 = g_po[0], g_po[1], g_po[2]
    det = (r0[0] * (r1[1] * r2[2] - r1[2] * r2[1]) - r0[1] * (r1[0] * r2[2] - r1[2] * r2[0])
           + r0[2] * (r1[0] * r2[1] - r1[1] * r2[0]))
    if det <= 0 or max(abs(g_po[3, 0]), abs(g_po[3, 1]), abs(g_po[3, 2]),
                       abs(g_po[3, 3] - 1.0)) > tol:
        return False
    for k in range(eta.shape[0]):
        for j in range(4):
            if eta[k, j] < lo[k, j] or eta[k, j] > hi[k, j]:
                return False
    return True


@njit(cache=True)
def all_finite(*arrays):
    """True when no entry of any of the (C-contiguous) arrays is NaN or inf."""
    for a in literal_unroll(arrays):
        for x in a.ravel():
            if not np.isfinite(x):
                return False
    return True
