"""Integer codes shared by dexkin.fast.pipeline and the Numba kernels (no Numba import)."""

ELLIPSOID, PLANE, CYLINDER = 0, 1, 2
