# mypy: ignore-errors
"""Compiled per-configuration kernels (Numba, optional): the whole pipeline for one state.

Imported only when Numba is installed (``pip install numba``); :mod:`dexkin.fast.pipeline`
falls back to the batched NumPy path otherwise.  One call of :func:`pipeline_batch` loops over
the batch in compiled code; for each state it computes forward kinematics and body Jacobians,
the contact geometry (ellipsoid-family, plane and cylinder charts in closed form), J_c, J_gc,
J_oc, J_f, G, J_h, the section 4 tests and the dextrous inverse and forward solves.

Small-matrix linear algebra (where LAPACK's per-call overhead dominates):

* each 6 × n_f block of J_f and J_oc itself get a Householder QR written here; singular values
  come from the eigenvalues of the small triangular factor's Gram matrix ``RᵀR``;
* that is exact enough only away from the rank tolerance: the Gram route is used when
  ``λ_min > GRAM_SAFE · σ₁²`` and ``σ_min > 100 · tol`` (then the matrix has full column
  rank for certain and the singular values carry errors ≲ eps · σ₁² / σ_min ≤ 1e-12 σ₁);
  otherwise the matrix goes to LAPACK's SVD exactly as in the reference path, so rank
  decisions near the tolerance are the reference's.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Gram eigenvalues are trusted when λ_min > GRAM_SAFE · λ_max (σ_min > 1e-4 σ₁): their
#: absolute error ~ n·eps·λ_max then is below ~1e-7 of λ_min, i.e. σ_min to ~1e-12 relative.
GRAM_SAFE = 1e-8

#: A J_f block whose smallest Jacobi singular value is within this relative margin of the
#: rank threshold goes to LAPACK's SVD (the reference's routine), so that decisions at the
#: threshold are made on the same numbers as the reference path.
SV_MARGIN = 1e-6

# Surface codes.
ELLIPSOID, PLANE, CYLINDER = 0, 1, 2
# J_gc kinds (as in compiled.py).
PURE, ROLL, GENERAL, FIXED = 0, 1, 2, 3


@njit(cache=True, fastmath=False)
def _deriv(kind, par, u, v, d):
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


@njit(cache=True)
def _dot(a, b):
    s = 0.0
    for i in range(a.shape[0]):
        s += a[i] * b[i]
    return s


@njit(cache=True)
def _mm(A, B):
    """A B with loops (BLAS calls cost more than the work for these sizes)."""
    r, k = A.shape
    c = B.shape[1]
    out = np.zeros((r, c))
    for i in range(r):
        for ll in range(k):
            a = A[i, ll]
            if a != 0.0:
                for j in range(c):
                    out[i, j] += a * B[ll, j]
    return out


@njit(cache=True)
def _mtm(A, B):
    """Aᵀ B."""
    k, r = A.shape
    c = B.shape[1]
    out = np.zeros((r, c))
    for ll in range(k):
        for i in range(r):
            a = A[ll, i]
            if a != 0.0:
                for j in range(c):
                    out[i, j] += a * B[ll, j]
    return out


@njit(cache=True)
def _mv(A, x):
    r, k = A.shape
    out = np.zeros(r)
    for i in range(r):
        s = 0.0
        for ll in range(k):
            s += A[i, ll] * x[ll]
        out[i] = s
    return out


@njit(cache=True)
def _mtv(A, x):
    k, r = A.shape
    out = np.zeros(r)
    for ll in range(k):
        xl = x[ll]
        for i in range(r):
            out[i] += A[ll, i] * xl
    return out


@njit(cache=True)
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True, inline="always")
def _adjoint(R, p, out):
    out[:] = 0.0
    for i in range(3):
        for j in range(3):
            out[i, j] = R[i, j]
            out[3 + i, 3 + j] = R[i, j]
    # p̂ R
    for j in range(3):
        out[0, 3 + j] = -p[2] * R[1, j] + p[1] * R[2, j]
        out[1, 3 + j] = p[2] * R[0, j] - p[0] * R[2, j]
        out[2, 3 + j] = -p[1] * R[0, j] + p[0] * R[1, j]


@njit(cache=True, inline="always")
def _gamma(M, K, T, out):
    """Γ (6, 2) of a Gauss frame: (M; 0; −(KM)_2; (KM)_1; T M)."""
    out[:] = 0.0
    KM = _mm(K, M)
    for j in range(2):
        out[0, j] = M[0, j]
        out[1, j] = M[1, j]
        out[3, j] = -KM[1, j]
        out[4, j] = KM[0, j]
        out[5, j] = T[0] * M[0, j] + T[1] * M[1, j]


@njit(cache=True)
def _house(A, beta):
    """In-place Householder QR of A (r, c), r ≥ c.

    R goes to the upper triangle, the reflectors' vectors (unit first entry implied) below,
    their β to ``beta``.  Loops ordered for row-major storage.
    """
    r, c = A.shape
    w = np.empty(c)
    for k in range(c):
        s = 0.0
        for i in range(k + 1, r):
            s += A[i, k] * A[i, k]
        x0 = A[k, k]
        if s == 0.0:
            beta[k] = 0.0
            continue
        mu = np.sqrt(x0 * x0 + s)
        v0 = x0 - mu if x0 <= 0.0 else -s / (x0 + mu)
        bk = 2.0 * v0 * v0 / (s + v0 * v0)
        beta[k] = bk
        for i in range(k + 1, r):
            A[i, k] /= v0
        A[k, k] = mu
        for j in range(k + 1, c):
            w[j] = A[k, j]
        for i in range(k + 1, r):
            vi = A[i, k]
            for j in range(k + 1, c):
                w[j] += vi * A[i, j]
        for j in range(k + 1, c):
            w[j] *= bk
            A[k, j] -= w[j]
        for i in range(k + 1, r):
            vi = A[i, k]
            for j in range(k + 1, c):
                A[i, j] -= w[j] * vi


@njit(cache=True)
def _apply_qt(H, beta, X):
    """X ← Qᵀ X for the reflectors of _house (H (r, c), X (r, q))."""
    r, c = H.shape
    q = X.shape[1]
    w = np.empty(q)
    for k in range(c):
        bk = beta[k]
        if bk == 0.0:
            continue
        for j in range(q):
            w[j] = X[k, j]
        for i in range(k + 1, r):
            vi = H[i, k]
            for j in range(q):
                w[j] += vi * X[i, j]
        for j in range(q):
            w[j] *= bk
            X[k, j] -= w[j]
        for i in range(k + 1, r):
            vi = H[i, k]
            for j in range(q):
                X[i, j] -= w[j] * vi


@njit(cache=True)
def _gram_eigs(H, c):
    """Eigenvalues (ascending) of RᵀR for the R in H's upper triangle (c × c)."""
    R = np.zeros((c, c))
    for i in range(c):
        for j in range(i, c):
            R[i, j] = H[i, j]
    return np.linalg.eigvalsh(_mtm(R, R))


@njit(cache=True)
def _jacobi_sv(H, k, W, out):
    """Singular values (descending) of the k × k upper triangle of H, one-sided Jacobi.

    Hestenes' method: rotate column pairs until orthogonal to working precision (high relative
    accuracy); values only.  W is (≥k, ≥k) scratch.
    """
    for i in range(k):
        for j in range(k):
            W[i, j] = H[i, j] if j >= i else 0.0
    for _sweep in range(60):
        rotated = False
        for pcol in range(k - 1):
            for qcol in range(pcol + 1, k):
                al = 0.0
                be = 0.0
                ga = 0.0
                for i in range(k):
                    a = W[i, pcol]
                    b = W[i, qcol]
                    al += a * a
                    be += b * b
                    ga += a * b
                if ga == 0.0 or abs(ga) <= 1e-17 * np.sqrt(al * be):
                    continue
                rotated = True
                zeta = (be - al) / (2.0 * ga)
                t = (1.0 if zeta >= 0 else -1.0) / (abs(zeta) + np.sqrt(1.0 + zeta * zeta))
                cs = 1.0 / np.sqrt(1.0 + t * t)
                sn = cs * t
                for i in range(k):
                    a = W[i, pcol]
                    b = W[i, qcol]
                    W[i, pcol] = cs * a - sn * b
                    W[i, qcol] = sn * a + cs * b
        if not rotated:
            break
    for j in range(k):
        sq = 0.0
        for i in range(k):
            sq += W[i, j] * W[i, j]
        out[j] = np.sqrt(sq)
    out[:k] = -np.sort(-out[:k])


@njit(cache=True)
def _solve_upper(H, c, b):
    x = b[:c].copy()
    for i in range(c - 1, -1, -1):
        s = x[i]
        for j in range(i + 1, c):
            s -= H[i, j] * x[j]
        x[i] = s / H[i, i]
    return x


@njit(cache=True)
def _norm2(X):
    """Spectral norm from the smaller Gram matrix."""
    r, c = X.shape
    if r == 0 or c == 0:
        return 0.0
    Gm = _mtm(X, X) if c <= r else _mm(X, X.T.copy())
    lam = np.linalg.eigvalsh(Gm)[-1]
    return np.sqrt(max(lam, 0.0))


@njit(cache=True)
def _Scratch(nmax):
    """Scratch arrays of one contact's rows (allocated once per kernel call)."""
    return (np.zeros((3, 3)), np.zeros(3), np.zeros((3, 3)), np.zeros(3), np.zeros((6, nmax)),
            np.zeros((6, nmax)), np.zeros((6, 3)), np.zeros((3, 3)), np.zeros(3),
            np.zeros((2, 2)), np.zeros((2, 2)), np.zeros(2), np.zeros((3, 3)), np.zeros(3),
            np.zeros((2, 2)), np.zeros((2, 2)), np.zeros(2), np.zeros((6, 6)), np.zeros((6, 6)),
            np.zeros((6, 2)), np.zeros((6, 2)), np.zeros((6, 5)), np.zeros((6, 5)),
            np.zeros((5, 5)), np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((3, 3)),
            np.zeros((6, 5)))


@njit(cache=True, inline="always")
def _copy33(src, dst):
    for a in range(3):
        for b in range(3):
            dst[a, b] = src[a, b]


@njit(cache=True, inline="always")
def _mm_into(A, B, out):
    r, k = A.shape
    c = B.shape[1]
    for i in range(r):
        for j in range(c):
            out[i, j] = 0.0
        for ll in range(k):
            a = A[i, ll]
            if a != 0.0:
                for j in range(c):
                    out[i, j] += a * B[ll, j]


@njit(cache=True, inline="always")
def _geometry_into(kind, par, u, v, d, point, frame, M, K, T):
    """Gauss frame, M, K, T without allocation (formulas of surfaces.base)."""
    _deriv(kind, par, u, v, d)
    cu0, cu1, cu2 = d[1, 0], d[1, 1], d[1, 2]
    cv0, cv1, cv2 = d[2, 0], d[2, 1], d[2, 2]
    nu = np.sqrt(cu0 * cu0 + cu1 * cu1 + cu2 * cu2)
    n0 = cu1 * cv2 - cu2 * cv1
    n1 = cu2 * cv0 - cu0 * cv2
    n2 = cu0 * cv1 - cu1 * cv0
    nn = np.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    x0, x1, x2 = cu0 / nu, cu1 / nu, cu2 / nu
    z0, z1, z2 = n0 / nn, n1 / nn, n2 / nn
    y0 = z1 * x2 - z2 * x1
    y1 = z2 * x0 - z0 * x2
    y2 = z0 * x1 - z1 * x0
    m00 = nu
    m01 = x0 * cv0 + x1 * cv1 + x2 * cv2
    m11 = y0 * cv0 + y1 * cv1 + y2 * cv2
    i00 = 1.0 / m00
    i11 = 1.0 / m11
    i01 = -m01 / (m00 * m11)
    uu0, uu1, uu2 = d[3, 0], d[3, 1], d[3, 2]
    uv0, uv1, uv2 = d[4, 0], d[4, 1], d[4, 2]
    vv0, vv1, vv2 = d[5, 0], d[5, 1], d[5, 2]
    xuu = x0 * uu0 + x1 * uu1 + x2 * uu2
    xuv = x0 * uv0 + x1 * uv1 + x2 * uv2
    xu0, xu1, xu2 = (uu0 - x0 * xuu) / nu, (uu1 - x1 * xuu) / nu, (uu2 - x2 * xuu) / nu
    xv0, xv1, xv2 = (uv0 - x0 * xuv) / nu, (uv1 - x1 * xuv) / nu, (uv2 - x2 * xuv) / nu
    # n_u = c_uu × c_v + c_u × c_uv ; n_v = c_uv × c_v + c_u × c_vv
    nu0 = (uu1 * cv2 - uu2 * cv1) + (cu1 * uv2 - cu2 * uv1)
    nu1 = (uu2 * cv0 - uu0 * cv2) + (cu2 * uv0 - cu0 * uv2)
    nu2 = (uu0 * cv1 - uu1 * cv0) + (cu0 * uv1 - cu1 * uv0)
    nv0 = (uv1 * cv2 - uv2 * cv1) + (cu1 * vv2 - cu2 * vv1)
    nv1 = (uv2 * cv0 - uv0 * cv2) + (cu2 * vv0 - cu0 * vv2)
    nv2 = (uv0 * cv1 - uv1 * cv0) + (cu0 * vv1 - cu1 * vv0)
    znu = z0 * nu0 + z1 * nu1 + z2 * nu2
    znv = z0 * nv0 + z1 * nv1 + z2 * nv2
    zu0, zu1, zu2 = (nu0 - z0 * znu) / nn, (nu1 - z1 * znu) / nn, (nu2 - z2 * znu) / nn
    zv0, zv1, zv2 = (nv0 - z0 * znv) / nn, (nv1 - z1 * znv) / nn, (nv2 - z2 * znv) / nn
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


@njit(cache=True)
def _matrices(theta, g_po, eta, screws, Amap, g0R, g0p, baseR, basep, spR, spp, Ad_os, okind,
              opar, fkind, fpar, jkind, dims, colofs, hrows, hcount, hofs, stage, J_oc_all,
              J_f_all, G_all, J_h_all):
    """Row blocks of J_oc, J_f, G, J_h of every contact and state.

    No allocation in the loop: scratch arrays are made once, and the loops over states and
    contacts are in here (passing arrays between compiled functions costs reference counts).
    """
    (R, p, Re, tmp3, S, Jch, d, Fo, po, Mo, Ko, To, Ff, pf, Mf, Kf, Tf, Ado, Adf, Gm_o, Gm_f,
     Jc, Jc2, Jgc, Adlc, Aco, R3, Jcg) = _Scratch(screws.shape[1])
    Jpf = np.zeros((6, theta.shape[1]))
    Ad_lo = np.zeros((6, 6))
    m = screws.shape[0]
    for bi in range(theta.shape[0]):
        th = theta[bi]
        Rpo = g_po[bi, :3, :3]
        ppo = g_po[bi, :3, 3]
        J_oc = J_oc_all[bi]
        J_f = J_f_all[bi]
        G = G_all[bi]
        J_h = J_h_all[bi]
        J_oc[:, :] = 0.0
        J_f[:, :] = 0.0
        G[:, :] = 0.0
        J_h[:, :] = 0.0
        for i in range(m):
            e = eta[bi, i]
            n = th.shape[0]
            nmax = screws.shape[1]
            for a in range(3):
                p[a] = 0.0
                for b in range(3):
                    R[a, b] = 1.0 if a == b else 0.0
            for j in range(nmax):
                q = 0.0
                for k in range(n):
                    q += Amap[i, j, k] * th[k]
                v0, v1, v2 = screws[i, j, 0], screws[i, j, 1], screws[i, j, 2]
                w0, w1, w2 = screws[i, j, 3], screws[i, j, 4], screws[i, j, 5]
                Rw0 = R[0, 0] * w0 + R[0, 1] * w1 + R[0, 2] * w2
                Rw1 = R[1, 0] * w0 + R[1, 1] * w1 + R[1, 2] * w2
                Rw2 = R[2, 0] * w0 + R[2, 1] * w1 + R[2, 2] * w2
                S[0, j] = R[0, 0] * v0 + R[0, 1] * v1 + R[0, 2] * v2 + p[1] * Rw2 - p[2] * Rw1
                S[1, j] = R[1, 0] * v0 + R[1, 1] * v1 + R[1, 2] * v2 + p[2] * Rw0 - p[0] * Rw2
                S[2, j] = R[2, 0] * v0 + R[2, 1] * v1 + R[2, 2] * v2 + p[0] * Rw1 - p[1] * Rw0
                S[3, j] = Rw0
                S[4, j] = Rw1
                S[5, j] = Rw2
                sq, cq = np.sin(q), np.cos(q)
                ww = w0 * w0 + w1 * w1 + w2 * w2
                oc = 1.0 - cq
                Re[0, 0] = 1.0 + oc * (w0 * w0 - ww)
                Re[1, 1] = 1.0 + oc * (w1 * w1 - ww)
                Re[2, 2] = 1.0 + oc * (w2 * w2 - ww)
                Re[0, 1] = -sq * w2 + oc * w0 * w1
                Re[1, 0] = sq * w2 + oc * w0 * w1
                Re[0, 2] = sq * w1 + oc * w0 * w2
                Re[2, 0] = -sq * w1 + oc * w0 * w2
                Re[1, 2] = -sq * w0 + oc * w1 * w2
                Re[2, 1] = sq * w0 + oc * w1 * w2
                c0 = w1 * v2 - w2 * v1
                c1 = w2 * v0 - w0 * v2
                c2 = w0 * v1 - w1 * v0
                wv = (w0 * v0 + w1 * v1 + w2 * v2) * q
                pr = (1.0 - ww) * q
                pe0 = c0 - (Re[0, 0] * c0 + Re[0, 1] * c1 + Re[0, 2] * c2) + w0 * wv + v0 * pr
                pe1 = c1 - (Re[1, 0] * c0 + Re[1, 1] * c1 + Re[1, 2] * c2) + w1 * wv + v1 * pr
                pe2 = c2 - (Re[2, 0] * c0 + Re[2, 1] * c1 + Re[2, 2] * c2) + w2 * wv + v2 * pr
                for a in range(3):
                    p[a] += R[a, 0] * pe0 + R[a, 1] * pe1 + R[a, 2] * pe2
                _mm_into(R, Re, R3)
                _copy33(R3, R)
            for a in range(3):
                p[a] += R[a, 0] * g0p[i, 0] + R[a, 1] * g0p[i, 1] + R[a, 2] * g0p[i, 2]
            _mm_into(R, g0R[i], R3)
            _copy33(R3, R)
            # Ad_{g⁻¹} S → chain Jacobian; J_pf = J_chain A_i.
            for j in range(nmax):
                s0, s1, s2, s3, s4, s5 = S[0, j], S[1, j], S[2, j], S[3, j], S[4, j], S[5, j]
                u0 = s0 - (p[1] * s5 - p[2] * s4)
                u1 = s1 - (p[2] * s3 - p[0] * s5)
                u2 = s2 - (p[0] * s4 - p[1] * s3)
                for a in range(3):
                    Jch[a, j] = R[0, a] * u0 + R[1, a] * u1 + R[2, a] * u2
                    Jch[3 + a, j] = R[0, a] * s3 + R[1, a] * s4 + R[2, a] * s5
            _mm_into(Jch, Amap[i], Jpf)
            if stage == 0:
                continue
            # Palm pose of the link, the object in the link frame and its adjoint.
            bR = baseR[i]
            for a in range(3):
                tmp3[a] = bR[a, 0] * p[0] + bR[a, 1] * p[1] + bR[a, 2] * p[2] + basep[i, a]
            _mm_into(bR, R, R3)  # R_pl
            for a in range(3):
                for b in range(3):
                    Ado[a, b] = R3[0, a] * Rpo[0, b] + R3[1, a] * Rpo[1, b] + R3[2, a] * Rpo[2, b]
            dp0, dp1, dp2 = ppo[0] - tmp3[0], ppo[1] - tmp3[1], ppo[2] - tmp3[2]
            for a in range(3):
                tmp3[a] = R3[0, a] * dp0 + R3[1, a] * dp1 + R3[2, a] * dp2
            _copy33(Ado, Re)
            _adjoint(Re, tmp3, Ad_lo)
            # Contact geometry.
            _geometry_into(okind[i], opar[i], e[0], e[1], d, po, Fo, Mo, Ko, To)
            _geometry_into(fkind[i], fpar[i], e[2], e[3], d, pf, Ff, Mf, Kf, Tf)
            cps, sps = np.cos(e[4]), np.sin(e[4])
            _adjoint(Fo, po, Ado)
            # Fo · R_{c_f c_o}: columns (cψ x − sψ y, −sψ x − cψ y, −z).
            for a in range(3):
                R3[a, 0] = cps * Fo[a, 0] - sps * Fo[a, 1]
                R3[a, 1] = -sps * Fo[a, 0] - cps * Fo[a, 1]
                R3[a, 2] = -Fo[a, 2]
            _adjoint(R3, po, Adf)
            _gamma(Mo, Ko, To, Gm_o)
            _gamma(Mf, Kf, Tf, Gm_f)
            for a in range(6):
                x0 = 0.0
                x1 = 0.0
                y0 = 0.0
                y1 = 0.0
                for b in range(6):
                    x0 += Ado[a, b] * Gm_o[b, 0]
                    x1 += Ado[a, b] * Gm_o[b, 1]
                    y0 += Adf[a, b] * Gm_f[b, 0]
                    y1 += Adf[a, b] * Gm_f[b, 1]
                Jc[a, 0] = -x0
                Jc[a, 1] = -x1
                Jc[a, 2] = y0
                Jc[a, 3] = y1
                Jc[a, 4] = Ado[a, 5]
            _mm_into(Ad_os, Jc, Jc2)
            # J_gc (eq. 1).
            dd = dims[i]
            kd = jkind[i]
            Jgc[:, :] = 0.0
            if kd == GENERAL:
                for r in range(5):
                    Jgc[r, r] = 1.0
            elif kd == PURE or kd == ROLL:
                Jgc[0, 0] = 1.0
                Jgc[1, 1] = 1.0
                for j in range(2):
                    X0 = cps * Mo[0, j] - sps * Mo[1, j]
                    X1 = -sps * Mo[0, j] - cps * Mo[1, j]
                    r1 = X1 / Mf[1, 1]
                    Jgc[3, j] = r1
                    Jgc[2, j] = (X0 - Mf[0, 1] * r1) / Mf[0, 0]
                row0 = Tf[0] * cps + Tf[1] * (-sps) + To[0]
                row1 = Tf[0] * (-sps) + Tf[1] * (-cps) + To[1]
                Jgc[4, 0] = row0 * Mo[0, 0] + row1 * Mo[1, 0]
                Jgc[4, 1] = row0 * Mo[0, 1] + row1 * Mo[1, 1]
                if kd == ROLL:
                    Jgc[4, 2] = 1.0
            r0 = 6 * i
            for a in range(6):
                for b in range(6):
                    J_oc[r0 + a, b] = Ad_lo[a, b]
            if dd > 0:
                # −Ad_lo (J_c J_gc)
                for a in range(6):
                    for j in range(dd):
                        s_ = 0.0
                        for b in range(5):
                            s_ += Jc2[a, b] * Jgc[b, j]
                        Jcg[a, j] = s_
                for a in range(6):
                    for j in range(dd):
                        s_ = 0.0
                        for b in range(6):
                            s_ += Ad_lo[a, b] * Jcg[b, j]
                        J_oc[r0 + a, colofs[i] + j] = -s_
            for a in range(6):
                for k in range(n):
                    J_f[r0 + a, k] = Jpf[a, k]
            # G, J_h rows: H Ad_{g_{c o}}, H Ad_{g_{l c}}⁻¹ J_pf; g_{l c} = g_{l s} g_{f c_f}.
            sR = spR[i]
            _mm_into(sR, Ff, R3)  # R_lc
            for a in range(3):
                tmp3[a] = sR[a, 0] * pf[0] + sR[a, 1] * pf[1] + sR[a, 2] * pf[2] + spp[i, a]
            # Ad of the inverse: (R_lcᵀ, −R_lcᵀ p_lc)
            Rt = Re
            for a in range(3):
                for b in range(3):
                    Rt[a, b] = R3[b, a]
            pinv0 = -(Rt[0, 0] * tmp3[0] + Rt[0, 1] * tmp3[1] + Rt[0, 2] * tmp3[2])
            pinv1 = -(Rt[1, 0] * tmp3[0] + Rt[1, 1] * tmp3[1] + Rt[1, 2] * tmp3[2])
            pinv2 = -(Rt[2, 0] * tmp3[0] + Rt[2, 1] * tmp3[1] + Rt[2, 2] * tmp3[2])
            tmp3[0], tmp3[1], tmp3[2] = pinv0, pinv1, pinv2
            _adjoint(Rt, tmp3, Adlc)
            _mm_into(Adlc, Ad_lo, Aco)
            for h in range(hcount[i]):
                rr = hrows[i, h]
                for b in range(6):
                    G[b, hofs[i] + h] = Aco[rr, b]
                for k in range(n):
                    s_ = 0.0
                    for b in range(6):
                        s_ += Adlc[rr, b] * Jpf[b, k]
                    J_h[hofs[i] + h, k] = s_


@njit(cache=True)
def pipeline_batch(theta, g_po, eta, Vt_in, td_in,
                   screws, Amap, g0R, g0p, baseR, basep, spR, spp, Ad_os,
                   okind, opar, fkind, fpar, jkind, dims, colofs, hrows, hcount, hofs,
                   fcol0, fcol1, tol_in, rank_rtol, feas_rtol, eps, stage,
                   J_oc, J_f, G, J_h, sig_f, rank_f, man_res, man_thr, rank_oc, smin_oc,
                   tol_oc, feasB, th_inv, res_inv, thr_inv, Vt_fwd, res_fwd, thr_fwd,
                   per_fwd, used_svd):
    """The full pipeline for every state of the flat batch (see the module docstring)."""
    B, n = theta.shape
    m = screws.shape[0]
    c = J_oc.shape[2]
    _matrices(theta, g_po, eta, screws, Amap, g0R, g0p, baseR, basep, spR, spp, Ad_os, okind,
              opar, fkind, fpar, jkind, dims, colofs, hrows, hcount, hofs, stage, J_oc, J_f, G,
              J_h)
    if stage < 2:
        return
    nfmax = 0
    for i in range(m):
        nfmax = max(nfmax, fcol1[i] - fcol0[i])
    blkH = np.zeros((m, 6, nfmax))
    blkb = np.zeros((m, nfmax))
    blkU = np.zeros((m, 6, 6))
    blks = np.zeros((m, 6))
    blkV = np.zeros((m, 6, nfmax))
    blkk = np.zeros(m, dtype=np.int64)
    blksvd = np.zeros(m, dtype=np.bool_)
    blklam = np.zeros((m, max(nfmax, 6)))
    Wj = np.zeros((max(nfmax, 1), max(nfmax, 1)))
    Hoc = np.zeros((6 * m, c))
    boc = np.zeros(c)
    for bi in range(B):
        # ================= section 4
        # ---- J_f by blocks (block diagonal) or whole
        s1 = 0.0
        for i in range(m):
            nf = fcol1[i] - fcol0[i]
            Hb = blkH[i, :, :nf]
            Hb[:] = J_f[bi, 6 * i:6 * i + 6, fcol0[i]:fcol1[i]]
            _house(Hb, blkb[i, :nf])
            _jacobi_sv(Hb, nf, Wj, blklam[i])
            s1 = max(s1, blklam[i, 0])
        tf = tol_in if tol_in >= 0 else rank_rtol * max(s1, 1.0)
        nsig = 0
        rk = 0
        sig_f[bi] = 0.0
        for i in range(m):
            nf = fcol1[i] - fcol0[i]
            smin_b = blklam[i, nf - 1]
            if smin_b > (1.0 + SV_MARGIN) * tf:
                blksvd[i] = False
                blkk[i] = nf
                for j in range(nf):
                    blks[i, j] = blklam[i, j]
            else:
                blksvd[i] = True
                U, s, Vh = np.linalg.svd(J_f[bi, 6 * i:6 * i + 6, fcol0[i]:fcol1[i]].copy(), True)
                blkU[i] = U
                k = 0
                for j in range(s.shape[0]):
                    blks[i, j] = s[j]
                    if s[j] > tf:
                        k += 1
                blkk[i] = k
                blkV[i, :s.shape[0], :nf] = Vh[:s.shape[0]]
            for j in range(min(6, nf)):
                sig_f[bi, nsig] = blks[i, j]
                nsig += 1
            rk += blkk[i]
        sig_f[bi] = -np.sort(-sig_f[bi])
        rank_f[bi] = rk
        # ---- J_oc: QR, Gram eigenvalues, SVD near the tolerance
        Hoc[:] = J_oc[bi]
        _house(Hoc, boc)
        lam = _gram_eigs(Hoc, c)
        s1o = np.sqrt(max(lam[c - 1], 0.0))
        to = tol_in if tol_in >= 0 else rank_rtol * max(s1o, 1.0)
        smin = np.sqrt(max(lam[0], 0.0))
        oc_svd = not (lam[0] > GRAM_SAFE * lam[c - 1] and smin > 100.0 * to)
        used_svd[bi] = oc_svd or np.any(blksvd)
        if oc_svd:
            Uo, so, Vho = np.linalg.svd(J_oc[bi].copy(), True)
            s1o = so[0]
            to = tol_in if tol_in >= 0 else rank_rtol * max(s1o, 1.0)
            ro = 0
            for j in range(so.shape[0]):
                if so[j] > to:
                    ro += 1
            smin = so[c - 1] if c <= so.shape[0] else 0.0
        else:
            ro = c
        rank_oc[bi] = ro
        smin_oc[bi] = smin if ro == c else 0.0
        tol_oc[bi] = to
        # ---- 4.1: ‖U₂ᵀ J_oc‖₂ from the blocks' complements
        nrows = 0
        for i in range(m):
            nrows += 6 - blkk[i]
        X = np.zeros((nrows, c))
        rr = 0
        for i in range(m):
            nf = fcol1[i] - fcol0[i]
            k = blkk[i]
            Ai = J_oc[bi, 6 * i:6 * i + 6, :].copy()
            if blksvd[i]:
                X[rr:rr + 6 - k] = _mtm(blkU[i, :, k:], Ai)
            else:
                _apply_qt(blkH[i, :, :nf], blkb[i, :nf], Ai)
                X[rr:rr + 6 - k] = Ai[k:]
            rr += 6 - k
        man_res[bi] = _norm2(X)
        man_thr[bi] = rank_rtol * max(s1o, 1.0)
        # ---- 4.2: R(J_f) ⊆ R(J_oc): ‖W₂ᵀ J_f‖₂
        if oc_svd:
            Y = _mtm(Uo[:, ro:], J_f[bi])
        else:
            Y = J_f[bi].copy()
            _apply_qt(Hoc, boc, Y)
            Y = Y[c:].copy()
        feasB[bi] = _norm2(Y) <= rank_rtol * max(s1, 1.0)
        if stage < 3:
            continue
        # ---- inverse (dextrous): θ̇ = J_f⁺ J_oc Ṽ
        Vt = Vt_in[bi]
        bvec = _mv(J_oc[bi], Vt)
        thd = np.zeros(n)
        for i in range(m):
            nf = fcol1[i] - fcol0[i]
            bb = bvec[6 * i:6 * i + 6].copy()
            if blksvd[i]:
                y = _mtv(blkU[i], bb)
                xs = np.zeros(nf)
                for j in range(min(6, nf)):
                    if blks[i, j] > tf:
                        xs += blkV[i, j, :nf] * (y[j] / blks[i, j])
            else:
                b2 = bb.reshape(6, 1)
                _apply_qt(blkH[i, :, :nf], blkb[i, :nf], b2)
                xs = _solve_upper(blkH[i, :, :nf], nf, b2[:, 0])
            thd[fcol0[i]:fcol1[i]] = xs
        th_inv[bi] = thd
        res_inv[bi] = np.sqrt(np.sum((bvec - _mv(J_f[bi], thd)) ** 2))
        thr_inv[bi] = feas_rtol * max(s1o * np.sqrt(_dot(Vt, Vt)), eps)
        # ---- forward: Ṽ = J_oc⁺ J_f θ̇
        td = td_in[bi]
        bf = _mv(J_f[bi], td)
        if oc_svd:
            y = _mtv(Uo, bf)
            V = np.zeros(c)
            for j in range(min(so.shape[0], c)):
                if so[j] > to:
                    V += Vho[j] * (y[j] / so[j])
        else:
            b2 = bf.copy().reshape(-1, 1)
            _apply_qt(Hoc, boc, b2)
            V = _solve_upper(Hoc, c, b2[:, 0])
        Vt_fwd[bi] = V
        r = bf - _mv(J_oc[bi], V)
        res_fwd[bi] = np.sqrt(_dot(r, r))
        thr_fwd[bi] = feas_rtol * max(s1 * np.sqrt(_dot(td, td)), eps)
        for i in range(m):
            per_fwd[bi, i] = np.sqrt(np.sum(r[6 * i:6 * i + 6] ** 2))
