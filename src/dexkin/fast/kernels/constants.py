"""Every constant of the compiled kernel, defined once (no Numba import).

Tolerances of the kernel's own numerical decisions (when its Gram/QR routes are trusted, when a
bound decides a test), the batch chunk, and the integer codes it dispatches on: the surface
charts it evaluates in closed form (:mod:`dexkin.fast.kernels.charts`) and the J_gc kinds of
the built-in contact models (eq. 1).  Numba freezes module globals into the compiled code, so
the kernel modules import them from here; :mod:`dexkin.fast.pipeline` uses the same codes to
build the kernel's layout.  The rank and feasibility tolerances the results are judged by are
not here: they are the library's (:data:`dexkin._numerics.RANK_RTOL`, ``FEASIBILITY_RTOL``),
passed in :class:`~dexkin.fast.kernels.arguments.KernelSettings`.
"""

from __future__ import annotations

from dexkin._numerics import EPS

__all__ = [
    "BOUND_MARGIN",
    "CHART_CODES",
    "CHUNK",
    "CYLINDER",
    "ELLIPSOID",
    "EPS",
    "FIXED",
    "GENERAL",
    "GRAM_SAFE",
    "JACOBI_TOL",
    "JACOBI_TOL2",
    "JGC_CODES",
    "PLANE",
    "PURE",
    "ROLL",
    "SV_MARGIN",
]

#: Gram eigenvalues are trusted when λ_min > GRAM_SAFE · λ_max (σ_min > 1e-4 σ₁): their
#: absolute error ~ n·eps·λ_max then is below ~1e-7 of λ_min, i.e. σ_min to ~1e-12 relative.
GRAM_SAFE = 1e-8

#: A J_f block whose smallest singular value is within this relative margin of the rank
#: threshold goes to LAPACK's SVD (the reference's routine), so that decisions at the
#: threshold are made on the same numbers as the reference path.
SV_MARGIN = 1e-6

#: Decisions taken from bounds (4.2) need the bound beyond the threshold by this factor.
BOUND_MARGIN = 1.01

#: States per chunk: the matrices of a chunk are computed, then its section 4 tests and solves
#: run while they are still in cache.
CHUNK = 32

#: Cyclic Jacobi rotates a pair while |a_pq| > JACOBI_TOL · sqrt(|a_pp a_qq|) (relative
#: accuracy of the eigenvalues of a scaled diagonally dominant matrix: a few eps).
JACOBI_TOL = EPS
JACOBI_TOL2 = JACOBI_TOL * JACOBI_TOL

# Surface charts evaluated in closed form (Surface.kernel_chart names them).
ELLIPSOID, PLANE, CYLINDER = 0, 1, 2

#: Chart name (as returned by :meth:`dexkin.surfaces.Surface.kernel_chart`) → kernel code.
CHART_CODES = {"ellipsoid": ELLIPSOID, "plane": PLANE, "cylinder": CYLINDER}

# J_gc kinds of the built-in contact models (eq. 1): PureRolling (and SoftFinger), Rolling (and
# PointWithFriction), GeneralContact (and Frictionless), FixedContact.
PURE, ROLL, GENERAL, FIXED = 0, 1, 2, 3

#: A contact model's :attr:`~dexkin.contact.ContactModel.jgc_kind` → kernel code (the kinds
#: the kernel evaluates; "montana" and "custom" models run on the NumPy path).
JGC_CODES = {"pure_rolling": PURE, "rolling": ROLL, "identity": GENERAL, "empty": FIXED}
