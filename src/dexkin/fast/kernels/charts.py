# mypy: ignore-errors
"""Surface chart geometry in closed form: the charts of the ellipsoid family, plane, cylinder.

:func:`chart_derivatives` evaluates the chart ``c(u, v)`` and its first and second partials
for a chart code of :mod:`dexkin.fast.kernels.constants` (the same formulas as the surface
classes' ``derivatives``: dexkin.surfaces.ellipsoid, plane, cylinder); :func:`geometry_into`
turns them into the Gauss frame, metric M, curvature K and torsion T (conventions §3,
the formulas of :mod:`dexkin.surfaces.base`) without allocating.  A surface declares that the
kernel can evaluate it with :meth:`dexkin.surfaces.Surface.kernel_chart`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from dexkin.fast.kernels.constants import ELLIPSOID, PLANE


@njit(cache=True, fastmath=False)
def chart_derivatives(kind, par, u, v, d):
    """Chart derivatives into d (6, 3): c, c_u, c_v, c_uu, c_uv, c_vv."""
    d[:] = 0.0
    if kind == ELLIPSOID:
        a, b, c = par[0], par[1], par[2]
        cu, su, cv, sv = np.cos(u), np.sin(u), np.cos(v), np.sin(v)
        d[0, 0] = a * cu * cv
        d[0, 1] = -b * cu * sv
        d[0, 2] = c * su
        d[1, 0] = -a * su * cv
        d[1, 1] = b * su * sv
        d[1, 2] = c * cu
        d[2, 0] = -a * cu * sv
        d[2, 1] = -b * cu * cv
        d[3, 0] = -a * cu * cv
        d[3, 1] = b * cu * sv
        d[3, 2] = -c * su
        d[4, 0] = a * su * sv
        d[4, 1] = b * su * cv
        d[5, 0] = -a * cu * cv
        d[5, 1] = b * cu * sv
    elif kind == PLANE:
        d[0, 0] = u
        d[0, 1] = v
        d[1, 0] = 1.0
        d[2, 1] = 1.0
    else:  # cylinder
        r = par[0]
        cu, su = np.cos(u), np.sin(u)
        d[0, 0] = r * cu
        d[0, 1] = r * su
        d[0, 2] = v
        d[1, 0] = -r * su
        d[1, 1] = r * cu
        d[2, 2] = 1.0
        d[3, 0] = -r * cu
        d[3, 1] = -r * su


@njit(cache=True, forceinline=True)
def geometry_into(kind, par, u, v, d, point, frame, M, K, T):
    """Gauss frame, M, K, T without allocation (formulas of surfaces.base)."""
    chart_derivatives(kind, par, u, v, d)
    cu0, cu1, cu2 = d[1, 0], d[1, 1], d[1, 2]
    cv0, cv1, cv2 = d[2, 0], d[2, 1], d[2, 2]
    nu = np.sqrt(cu0 * cu0 + cu1 * cu1 + cu2 * cu2)
    n0 = cu1 * cv2 - cu2 * cv1
    n1 = cu2 * cv0 - cu0 * cv2
    n2 = cu0 * cv1 - cu1 * cv0
    nn = np.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    inu = 1.0 / nu
    inn = 1.0 / nn
    x0, x1, x2 = cu0 * inu, cu1 * inu, cu2 * inu
    z0, z1, z2 = n0 * inn, n1 * inn, n2 * inn
    y0 = z1 * x2 - z2 * x1
    y1 = z2 * x0 - z0 * x2
    y2 = z0 * x1 - z1 * x0
    m00 = nu
    m01 = x0 * cv0 + x1 * cv1 + x2 * cv2
    m11 = y0 * cv0 + y1 * cv1 + y2 * cv2
    i00 = inu
    i11 = 1.0 / m11
    i01 = -m01 * i00 * i11
    uu0, uu1, uu2 = d[3, 0], d[3, 1], d[3, 2]
    uv0, uv1, uv2 = d[4, 0], d[4, 1], d[4, 2]
    vv0, vv1, vv2 = d[5, 0], d[5, 1], d[5, 2]
    xuu = x0 * uu0 + x1 * uu1 + x2 * uu2
    xuv = x0 * uv0 + x1 * uv1 + x2 * uv2
    xu0, xu1, xu2 = (uu0 - x0 * xuu) * inu, (uu1 - x1 * xuu) * inu, (uu2 - x2 * xuu) * inu
    xv0, xv1, xv2 = (uv0 - x0 * xuv) * inu, (uv1 - x1 * xuv) * inu, (uv2 - x2 * xuv) * inu
    # n_u = c_uu × c_v + c_u × c_uv ; n_v = c_uv × c_v + c_u × c_vv
    nu0 = (uu1 * cv2 - uu2 * cv1) + (cu1 * uv2 - cu2 * uv1)
    nu1 = (uu2 * cv0 - uu0 * cv2) + (cu2 * uv0 - cu0 * uv2)
    nu2 = (uu0 * cv1 - uu1 * cv0) + (cu0 * uv1 - cu1 * uv0)
    nv0 = (uv1 * cv2 - uv2 * cv1) + (cu1 * vv2 - cu2 * vv1)
    nv1 = (uv2 * cv0 - uv0 * cv2) + (cu2 * vv0 - cu0 * vv2)
    nv2 = (uv0 * cv1 - uv1 * cv0) + (cu0 * vv1 - cu1 * vv0)
    znu = z0 * nu0 + z1 * nu1 + z2 * nu2
    znv = z0 * nv0 + z1 * nv1 + z2 * nv2
    zu0, zu1, zu2 = (nu0 - z0 * znu) * inn, (nu1 - z1 * znu) * inn, (nu2 - z2 * znu) * inn
    zv0, zv1, zv2 = (nv0 - z0 * znv) * inn, (nv1 - z1 * znv) * inn, (nv2 - z2 * znv) * inn
    a00 = x0 * zu0 + x1 * zu1 + x2 * zu2
    a01 = x0 * zv0 + x1 * zv1 + x2 * zv2
    a10 = y0 * zu0 + y1 * zu1 + y2 * zu2
    a11 = y0 * zv0 + y1 * zv1 + y2 * zv2
    k00 = a00 * i00
    k01 = a00 * i01 + a01 * i11
    k10 = a10 * i00
    k11 = a10 * i01 + a11 * i11
    K[0, 0] = k00
    K[1, 1] = k11
    K[0, 1] = 0.5 * (k01 + k10)
    K[1, 0] = K[0, 1]
    t_u = y0 * xu0 + y1 * xu1 + y2 * xu2
    t_v = y0 * xv0 + y1 * xv1 + y2 * xv2
    T[0] = t_u * i00
    T[1] = t_u * i01 + t_v * i11
    M[0, 0] = m00
    M[0, 1] = m01
    M[1, 0] = 0.0
    M[1, 1] = m11
    point[0], point[1], point[2] = d[0, 0], d[0, 1], d[0, 2]
    frame[0, 0], frame[1, 0], frame[2, 0] = x0, x1, x2
    frame[0, 1], frame[1, 1], frame[2, 1] = y0, y1, y2
    frame[0, 2], frame[1, 2], frame[2, 2] = z0, z1, z2
