# mypy: ignore-errors
"""Compiled per-configuration kernels (Numba, optional): the whole pipeline for one state.

Imported only when Numba is installed (``pip install numba``); :mod:`dexkin.fast.pipeline`
falls back to the batched NumPy path otherwise.  One call of :func:`pipeline_batch` loops over
the batch in compiled code; for each state it computes forward kinematics and body Jacobians,
the contact geometry (ellipsoid-family, plane and cylinder charts in closed form), J_c, J_gc,
J_oc, J_f, G, J_h, the section 4 tests and the dextrous inverse and forward solves.

Small-matrix linear algebra is written here (LAPACK's per-call overhead and Numba's small
allocations would dominate at these sizes); every scratch array is made once per call:

* each 6 × n_f block of J_f gets a Householder QR; its singular values come from the
  eigenvalues of the small Gram matrix ``RᵀR`` (cyclic Jacobi, all blocks in lockstep);
* J_oc = [A | C] (object columns A dense, contact columns C block diagonal with 6 × d_i blocks)
  gets a structured Householder QR: each contact block first (its reflectors touch its six
  rows only), then the object columns on the stacked complement rows.  The factor R is that of
  J_oc with the columns permuted (same singular values, same range, same least-squares
  solution);
* the extreme eigenvalues of a symmetric Gram matrix (σ₁ and σ_min of J_oc from ``RᵀR``, the
  spectral norm in 4.1) come from a Householder tridiagonalization and Laguerre's iteration on
  the characteristic polynomial through the Sturm (LDLᵀ) recurrence, certified by Sturm counts
  with a bisection fallback — backward stable, the accuracy class of LAPACK's dsyevd;
* the Gram route is exact enough only away from the rank tolerance: it is used when
  ``λ_min > GRAM_SAFE · λ_max`` and σ_min is clearly above the threshold (then the matrix has
  full column rank for certain and the singular values carry errors ≲ eps · σ₁² / σ_min ≤
  1e-12 σ₁); otherwise the matrix goes to LAPACK's SVD exactly as in the reference path, so
  rank decisions near the tolerance are the reference's;
* 4.2's ``R(J_f) ⊆ R(J_oc)`` is a decision only: ‖W₂ᵀ J_f‖₂ ≥ σ_{c+1}(J_f) (the complement of a
  c-dimensional range misses at most c directions), so it is false outright when σ_{c+1}(J_f)
  is clearly above its threshold; otherwise W₂ᵀ J_f is formed with the structured Qᵀ and the
  decision taken from its Frobenius norm bounds, or its spectral norm when they straddle the
  threshold.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Gram eigenvalues are trusted when λ_min > GRAM_SAFE · λ_max (σ_min > 1e-4 σ₁): their
#: absolute error ~ n·eps·λ_max then is below ~1e-7 of λ_min, i.e. σ_min to ~1e-12 relative.
GRAM_SAFE = 1e-8

#: A J_f block whose smallest singular value is within this relative margin of the rank
#: threshold goes to LAPACK's SVD (the reference's routine), so that decisions at the
#: threshold are made on the same numbers as the reference path.
SV_MARGIN = 1e-6

#: Decisions taken from bounds (4.2) need the bound beyond the threshold by this factor.
BOUND_MARGIN = 1.01

EPS = 2.220446049250313e-16

#: States per chunk: the matrices of a chunk are computed, then its section 4 tests and solves
#: run while they are still in cache.
CHUNK = 32

#: Cyclic Jacobi rotates a pair while |a_pq| > JACOBI_TOL · sqrt(|a_pp a_qq|).
JACOBI_TOL = EPS
JACOBI_TOL2 = JACOBI_TOL * JACOBI_TOL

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
def _reflect(H, k, bk, r, X, j0, j1):
    """``X[k:r, j0:j1] ← (I − β v vᵀ) X[k:r, j0:j1]``.

    Reflector k of :func:`_house_cols` (v = (1, H[k+1:r, k]), β = ``bk``) applied to columns
    j0 … j1 − 1 of X.
    """
    for j in range(j0, j1):
        w = X[k, j]
        for i in range(k + 1, r):
            w += H[i, k] * X[i, j]
        w *= bk
        X[k, j] -= w
        for i in range(k + 1, r):
            X[i, j] -= w * H[i, k]


@njit(cache=True, inline="always")
def _house_cols(A, r, nref, ncol, beta):
    """Householder QR of the first ``nref`` columns of ``A[:r, :ncol]``, in place.

    R goes to the upper triangle of those columns, the reflectors' vectors (unit first entry
    implied) below it, their β to ``beta``; the reflectors are applied to all ``ncol`` columns
    (so ``A[:nref, nref:ncol]`` and ``A[nref:r, nref:ncol]`` hold the rows of ``Qᵀ A``).
    """
    for k in range(nref):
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
        _reflect(A, k, bk, r, A, k + 1, ncol)


@njit(cache=True, inline="always")
def _q_mat(H, beta, r, nref, X, q, transpose):
    """``X[:r, :q] ← Q X[:r, :q]``, or ``Qᵀ X[:r, :q]`` when ``transpose``.

    For the reflectors of :func:`_house_cols`: Q = H_0 ⋯ H_{nref-1}, so Q applies them last
    first and Qᵀ first first.
    """
    for kk in range(nref):
        k = kk if transpose else nref - 1 - kk
        bk = beta[k]
        if bk == 0.0:
            continue
        _reflect(H, k, bk, r, X, 0, q)


@njit(cache=True, inline="always")
def _qt_vec(H, beta, r, nref, x, x0):
    """``x[x0:x0+r] ← Qᵀ x[x0:x0+r]`` for the reflectors of :func:`_house_cols`."""
    for k in range(nref):
        bk = beta[k]
        if bk == 0.0:
            continue
        w = x[x0 + k]
        for i in range(k + 1, r):
            w += H[i, k] * x[x0 + i]
        w *= bk
        x[x0 + k] -= w
        for i in range(k + 1, r):
            x[x0 + i] -= w * H[i, k]


@njit(cache=True, inline="always")
def _back_sub(R, r0, c0, k, b, x, x0):
    """Solve ``R[r0:r0+k, c0:c0+k] x[x0:x0+k] = b[:k]`` (upper triangular)."""
    for i in range(k - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, k):
            s -= R[r0 + i, c0 + j] * x[x0 + j]
        x[x0 + i] = s / R[r0 + i, c0 + i]


@njit(cache=True)
def _jacobi_eigs(A, nmax, nb):
    """Eigenvalues of ``nb`` symmetric ``nmax × nmax`` matrices ``A[:, :, b]`` (cyclic Jacobi).

    The matrices are rotated in lockstep (independent work in the innermost loop, so their
    latencies overlap); zero padding rows/columns are never touched.  The eigenvalues end up on
    the diagonals; absolute accuracy ~eps ‖A‖ (as for any backward stable method).
    """
    for _sweep in range(40):
        rotated = False
        for p in range(nmax - 1):
            for q in range(p + 1, nmax):
                for b in range(nb):
                    apq = A[p, q, b]
                    if apq == 0.0:
                        continue
                    app = A[p, p, b]
                    aqq = A[q, q, b]
                    if apq * apq <= JACOBI_TOL2 * abs(app * aqq):
                        A[p, q, b] = 0.0
                        A[q, p, b] = 0.0
                        continue
                    rotated = True
                    zeta = (aqq - app) / (2.0 * apq)
                    if abs(zeta) > 1e150:
                        t = 0.5 / zeta
                    else:
                        t = 1.0 / (abs(zeta) + np.sqrt(1.0 + zeta * zeta))
                        if zeta < 0.0:
                            t = -t
                    cs = 1.0 / np.sqrt(1.0 + t * t)
                    sn = t * cs
                    A[p, p, b] = app - t * apq
                    A[q, q, b] = aqq + t * apq
                    A[p, q, b] = 0.0
                    A[q, p, b] = 0.0
                    for k in range(nmax):
                        if k != p and k != q:
                            akp = A[k, p, b]
                            akq = A[k, q, b]
                            x = cs * akp - sn * akq
                            y = sn * akp + cs * akq
                            A[k, p, b] = x
                            A[p, k, b] = x
                            A[k, q, b] = y
                            A[q, k, b] = y
        if not rotated:
            break


@njit(cache=True, error_model="numpy")
def _tridiag(A, n, d, e2, v, p):
    """Householder tridiagonalization of the symmetric ``A[:n, :n]`` (full storage, destroyed).

    Diagonal to ``d``, squared off-diagonal to ``e2`` (what the Sturm recurrences need); ``v``,
    ``p`` are scratch of length ≥ n.
    """
    for k in range(n - 2):
        k1 = k + 1
        L = n - k1
        rk = A[k, k1:n]
        vv = v[:L]
        pp = p[:L]
        s = 0.0
        for i in range(1, L):
            s += rk[i] * rk[i]
        x0 = rk[0]
        d[k] = A[k, k]
        if s == 0.0:
            e2[k] = x0 * x0
            continue
        mu = np.sqrt(x0 * x0 + s)
        v0 = x0 - mu if x0 <= 0.0 else -s / (x0 + mu)
        beta = 2.0 * v0 * v0 / (s + v0 * v0)
        e2[k] = mu * mu
        iv0 = 1.0 / v0
        vv[0] = 1.0
        for i in range(1, L):
            vv[i] = rk[i] * iv0
        for i in range(L):
            pp[i] = 0.0
        for j in range(L):
            bv = beta * vv[j]
            row = A[k1 + j, k1:n]
            for i in range(L):
                pp[i] += bv * row[i]
        kk = 0.0
        for i in range(L):
            kk += pp[i] * vv[i]
        kk *= 0.5 * beta
        for i in range(L):
            pp[i] -= kk * vv[i]
        for i in range(L):
            vi = vv[i]
            pi = pp[i]
            row = A[k1 + i, k1:n]
            for j in range(L):
                row[j] -= vi * pp[j] + pi * vv[j]
    if n >= 2:
        d[n - 2] = A[n - 2, n - 2]
        e2[n - 2] = A[n - 2, n - 1] * A[n - 2, n - 1]
    d[n - 1] = A[n - 1, n - 1]


@njit(cache=True, inline="always", error_model="numpy")
def _tri_scale(d, e2, n):
    """Scale a tridiagonal matrix (d, e2) in place by a power of two to ‖T‖ ~ 1.

    Returns ``(sc, glo, ghi, fro, tol, pivmin)``: the factor, Gershgorin's bounds and the
    Frobenius norm (scaled), the convergence tolerance 4 eps ‖T‖ and LAPACK's pivmin.  ``sc``
    is 0 for the zero matrix.
    """
    glo = np.inf
    ghi = -np.inf
    fro2 = 0.0
    eprev = 0.0
    for i in range(n):
        enext = np.sqrt(e2[i]) if i < n - 1 else 0.0
        r = eprev + enext
        fro2 += d[i] * d[i] + 2.0 * enext * enext
        glo = min(glo, d[i] - r)
        ghi = max(ghi, d[i] + r)
        eprev = enext
    tn = max(abs(glo), abs(ghi))
    if tn == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    sc = math.ldexp(1.0, 1 - math.frexp(tn)[1])  # tn · sc ∈ [1, 2)
    sc2 = sc * sc
    emax = 0.0
    for i in range(n):
        d[i] *= sc
        if i < n - 1:
            e2[i] *= sc2
            emax = max(emax, e2[i])
    tn *= sc
    return (sc, glo * sc, ghi * sc, np.sqrt(fro2) * sc, 4.0 * EPS * tn,
            1e-300 * max(1.0, emax))


@njit(cache=True, inline="always", error_model="numpy")
def _lag3_eval(d1, f1, n1, d2, f2, n2, xa, xb, xc):
    """Laguerre quantities at three points at once (independent recurrences, one loop).

    Chain a: T1 = (d1, f1) at xa, expected below its spectrum; chain b: T1 at xb, above;
    chain c: T2 = (d2, f2) at xc, above.  For each: whether a pivot of T − xI has the wrong
    sign (x is not strictly outside the spectrum on its side), G = p'/p and H = −G' of the
    characteristic polynomial p.  The leading principal minors p_i and their first two
    derivatives come from the three-term (Sturm) recurrence p_i = (d_i − x) p_{i−1} −
    e²_{i−1} p_{i−2} (division-free, so the chains run at FMA latency); the pivots are
    p_i / p_{i−1}, all positive below the spectrum (p_i > 0), all negative above
    ((−1)^i p_i > 0).  Like the LDLᵀ form, the computed minors are exact for a T perturbed by a
    few ulps per entry.  With ‖T‖ ~ 1 (see :func:`_tri_scale`) they cannot overflow; an
    underflow shows as a zero minor, i.e. as a wrong sign (the caller then falls back to
    bisection).
    """
    a2 = 0.0
    a1 = 1.0
    da2 = 0.0
    da1 = 0.0
    ha2 = 0.0
    ha1 = 0.0
    b2 = 0.0
    b1 = 1.0
    db2 = 0.0
    db1 = 0.0
    hb2 = 0.0
    hb1 = 0.0
    c2 = 0.0
    c1 = 1.0
    dc2 = 0.0
    dc1 = 0.0
    hc2 = 0.0
    hc1 = 0.0
    mina = 1.0
    minb = 1.0
    minc = 1.0
    sg = 1.0
    for i in range(max(n1, n2)):
        sg = -sg
        if i < n1:
            ee = f1[i - 1] if i > 0 else 0.0
            ta = d1[i] - xa
            tb = d1[i] - xb
            pa = ta * a1 - ee * a2
            pb = tb * b1 - ee * b2
            qa = ta * da1 - ee * da2 - a1
            qb = tb * db1 - ee * db2 - b1
            ra = ta * ha1 - ee * ha2 - 2.0 * da1
            rb = tb * hb1 - ee * hb2 - 2.0 * db1
            mina = min(mina, pa)
            minb = min(minb, sg * pb)
            a2, a1, da2, da1, ha2, ha1 = a1, pa, da1, qa, ha1, ra
            b2, b1, db2, db1, hb2, hb1 = b1, pb, db1, qb, hb1, rb
        if i < n2:
            ee = f2[i - 1] if i > 0 else 0.0
            tc = d2[i] - xc
            pc = tc * c1 - ee * c2
            qc = tc * dc1 - ee * dc2 - c1
            rc = tc * hc1 - ee * hc2 - 2.0 * dc1
            minc = min(minc, sg * pc)
            c2, c1, dc2, dc1, hc2, hc1 = c1, pc, dc1, qc, hc1, rc
    Ga = da1 / a1
    Gb = db1 / b1
    Gc = dc1 / c1
    return (not mina > 0.0, Ga, Ga * Ga - ha1 / a1, not minb > 0.0, Gb, Gb * Gb - hb1 / b1,
            not minc > 0.0, Gc, Gc * Gc - hc1 / c1)


@njit(cache=True, inline="always", error_model="numpy")
def _lag_step(n, G, H, x, prev, tol):
    """One Laguerre step from x: ``(x_new, correction, done)``.

    The correction a (x_new = x − a) points to the nearest root on G's side.  ``done`` when
    |a| ≤ tol, or when the cubic convergence visibly predicts the next correction to be
    (|a| ≤ 1e-3 |a_prev| and a⁴ ≤ tol |a_prev|³); a non-finite correction gives NaN.
    """
    disc = (n - 1.0) * (n * H - G * G)
    sq = np.sqrt(disc) if disc > 0.0 else 0.0
    den = G + sq if G >= 0.0 else G - sq
    if den == 0.0 or not np.isfinite(den):
        return np.nan, 0.0, True
    a = n / den
    aa = abs(a)
    ap = abs(prev)
    done = aa <= tol or (aa <= 1e-3 * ap and (aa * aa) * (aa * aa) <= tol * (ap * ap) * ap)
    return x - a, a, done


@njit(cache=True, error_model="numpy")
def _sturm_count(d, e2, n, x, pivmin):
    """Number of eigenvalues below ``x`` (negative pivots of T − xI, LAPACK's pivmin guard)."""
    cnt = 0
    q = 1.0
    for i in range(n):
        q = d[i] - x if i == 0 else d[i] - x - e2[i - 1] / q
        if abs(q) < pivmin:
            q = -pivmin
        if q < 0.0:
            cnt += 1
    return cnt


@njit(cache=True, inline="always", error_model="numpy")
def _minor_step(t, ee, p1, p2, s1):
    """One step of the minor recurrence for a Sturm count: (p_i, p_{i−1}, sign_i, negative)."""
    p = t * p1 - ee * p2
    s = 1 if p > 0.0 else (-1 if p < 0.0 else -s1)  # a zero minor: a negative pivot
    return p, p1, s, s != s1


@njit(cache=True, inline="always")
def _minors_ok(p1, p2):
    """False when the last two minors vanish (underflow) or are not finite: no reliable count."""
    return np.isfinite(p1) and np.isfinite(p2) and (p1 != 0.0 or p2 != 0.0)


@njit(cache=True, inline="always", error_model="numpy")
def _sturm_count_pairs(d1, f1, n1, x0, x1, x2, x3, d2, f2, n2, y0, y1):
    """Sturm counts (eigenvalues below x) of T1 at four points and of T2 at two, in one loop.

    Division-free: the signs of the leading principal minors (as in :func:`_lag3_eval`); a
    zero minor counts as a negative pivot, as LAPACK's pivmin replacement does.  A count is
    −1 where the minors underflowed (the caller then bisects with the LDLᵀ counts).
    """
    c0 = 0
    c1 = 0
    c2 = 0
    c3 = 0
    k0 = 0
    k1 = 0
    p0 = 1.0
    p1 = 1.0
    p2 = 1.0
    p3 = 1.0
    o0 = 0.0
    o1 = 0.0
    o2 = 0.0
    o3 = 0.0
    s0 = 1
    s1 = 1
    s2 = 1
    s3 = 1
    r0 = 1.0
    r1 = 1.0
    u0 = 0.0
    u1 = 0.0
    t0 = 1
    t1 = 1
    for i in range(max(n1, n2)):
        if i < n1:
            ee = f1[i - 1] if i > 0 else 0.0
            p0, o0, s0, ng0 = _minor_step(d1[i] - x0, ee, p0, o0, s0)
            p1, o1, s1, ng1 = _minor_step(d1[i] - x1, ee, p1, o1, s1)
            p2, o2, s2, ng2 = _minor_step(d1[i] - x2, ee, p2, o2, s2)
            p3, o3, s3, ng3 = _minor_step(d1[i] - x3, ee, p3, o3, s3)
            c0 += ng0
            c1 += ng1
            c2 += ng2
            c3 += ng3
        if i < n2:
            ee = f2[i - 1] if i > 0 else 0.0
            r0, u0, t0, nh0 = _minor_step(d2[i] - y0, ee, r0, u0, t0)
            r1, u1, t1, nh1 = _minor_step(d2[i] - y1, ee, r1, u1, t1)
            k0 += nh0
            k1 += nh1
    if not _minors_ok(p0, o0):
        c0 = -1
    if not _minors_ok(p1, o1):
        c1 = -1
    if not _minors_ok(p2, o2):
        c2 = -1
    if not _minors_ok(p3, o3):
        c3 = -1
    if not _minors_ok(r0, u0):
        k0 = -1
    if not _minors_ok(r1, u1):
        k1 = -1
    return c0, c1, c2, c3, k0, k1


@njit(cache=True, error_model="numpy")
def _bisect(d, e2, n, k, lo, hi, tol, pivmin):
    """The (k+1)-th smallest eigenvalue by bisection in [lo, hi] (Sturm counts)."""
    for _ in range(200):
        if hi - lo <= tol:
            break
        mid = 0.5 * (lo + hi)
        if _sturm_count(d, e2, n, mid, pivmin) > k:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


@njit(cache=True, error_model="numpy")
def _extremes3(d1, f1, n1, d2, f2, n2, want_min, psd):
    """(λ_min(T1), λ_max(T1), λ_max(T2)) of two symmetric tridiagonal matrices at once.

    T = (d, f): diagonal and squared off-diagonal.  Laguerre's iteration on the characteristic
    polynomial from outside the spectrum (it converges monotonically and cubically to the
    extreme root), evaluated through the pivots of T − xI and their derivatives (the LDLᵀ /
    Sturm recurrence); the three iterations run in one loop, so their latencies overlap.  Each
    result is certified by Sturm counts (backward stable: exact counts of a T perturbed by
    ~eps ‖T‖, the accuracy class of LAPACK's dsterf / dstebz): no eigenvalue below
    λ_min − 2 tol and one below λ_min + 2 tol (λ_max alike), tol = 4 eps ‖T‖; bisection on
    Sturm counts (LAPACK's pivmin safeguard) takes over where the certificate fails.  ``psd``:
    the matrices are positive semi-definite up to rounding (the λ_min iteration starts just
    below 0).  d, f are scaled in place.  λ_min is NaN unless ``want_min``; n2 = 0 skips T2.
    """
    r1a = np.nan
    r1b = 0.0
    r2 = 0.0
    sc1 = 0.0
    sc2 = 0.0
    if n1 == 1:
        r1a = d1[0]
        r1b = d1[0]
    elif n1 > 1:
        sc1, glo1, ghi1, fro1, tol1, pv1 = _tri_scale(d1, f1, n1)
    if n2 == 1:
        r2 = d2[0]
    elif n2 > 1:
        sc2, glo2, ghi2, fro2, tol2, pv2 = _tri_scale(d2, f2, n2)
    m1 = n1 if sc1 > 0.0 else 0  # the tridiagonals still to iterate on
    m2 = n2 if sc2 > 0.0 else 0
    if m1 == 0 and m2 == 0:
        return r1a, r1b, r2
    if m1 == 0:
        glo1 = ghi1 = fro1 = tol1 = 0.0
        pv1 = 1.0
    if m2 == 0:
        glo2 = ghi2 = fro2 = tol2 = 0.0
        pv2 = 1.0
    xa = (max(glo1, -4.0 * n1 * EPS) if psd else max(glo1, -fro1)) - tol1
    xb = min(ghi1, fro1) + tol1
    xc = min(ghi2, fro2) + tol2
    done_a = m1 == 0 or not want_min
    done_b = m1 == 0
    done_c = m2 == 0
    ra = np.nan
    rb = np.nan
    rc = np.nan
    pa = 0.0  # the previous corrections (0: none yet)
    pb = 0.0
    pc = 0.0
    for it in range(60):
        if done_a and done_b and done_c:
            break
        bada, Ga, Ha, badb, Gb, Hb, badc, Gc, Hc = _lag3_eval(
            d1, f1, m1, d2, f2, m2, xa, xb, xc)
        if not done_a:
            if bada and it == 0 and xa != glo1 - tol1:
                xa = glo1 - tol1  # the start was not below the spectrum: Gershgorin's bound
            else:
                xa, pa, done_a = _lag_step(n1, Ga, Ha, xa, pa, tol1)
                ra = xa
        if not done_b:
            if badb and it == 0 and xb != ghi1 + tol1:
                xb = ghi1 + tol1
            else:
                xb, pb, done_b = _lag_step(n1, Gb, Hb, xb, pb, tol1)
                rb = xb
        if not done_c:
            if badc and it == 0 and xc != ghi2 + tol2:
                xc = ghi2 + tol2
            else:
                xc, pc, done_c = _lag_step(n2, Gc, Hc, xc, pc, tol2)
                rc = xc
    # Certificates (NaN or unconverged results fail them).
    ca = ra if (done_a and m1 > 0 and want_min) else 0.0
    cb = rb if (done_b and m1 > 0) else 0.0
    cc = rc if (done_c and m2 > 0) else 0.0
    c0, c1, c2, c3, k0, k1 = _sturm_count_pairs(
        d1, f1, m1, ca - 2.0 * tol1, ca + 2.0 * tol1, cb - 2.0 * tol1, cb + 2.0 * tol1,
        d2, f2, m2, cc - 2.0 * tol2, cc + 2.0 * tol2)
    if m1 > 0:
        if want_min:
            if not (done_a and c0 == 0 and c1 >= 1):  # (−1: no reliable count)
                ra = _bisect(d1, f1, m1, 0, glo1 - tol1, ghi1 + tol1, tol1, pv1)
            r1a = ra / sc1
        if not (done_b and 0 <= c2 <= m1 - 1 and c3 == m1):
            rb = _bisect(d1, f1, m1, m1 - 1, glo1 - tol1, ghi1 + tol1, tol1, pv1)
        r1b = rb / sc1
    if m2 > 0:
        if not (done_c and 0 <= k0 <= m2 - 1 and k1 == m2):
            rc = _bisect(d2, f2, m2, m2 - 1, glo2 - tol2, ghi2 + tol2, tol2, pv2)
        r2 = rc / sc2
    return r1a, r1b, r2


@njit(cache=True, error_model="numpy")
def _tri_extremes(d, e2, n, want_min, psd):
    """(λ_min, λ_max) of one symmetric tridiagonal matrix (see :func:`_extremes3`)."""
    lo, hi, _ = _extremes3(d, e2, n, d, e2, 0, want_min, psd)
    return lo, hi


@njit(cache=True, error_model="numpy")
def _sym_extremes(A, n, want_min, psd, d, e2, v, p):
    """(λ_min, λ_max) of the symmetric ``A[:n, :n]`` (destroyed); d, e2, v, p: scratch (≥ n)."""
    if n == 0:
        return 0.0, 0.0
    _tridiag(A, n, d, e2, v, p)
    return _tri_extremes(d, e2, n, want_min, psd)


@njit(cache=True)
def _Scratch(nmax):
    """Scratch arrays of one contact's rows (allocated once per kernel call)."""
    return (np.zeros((3, 3)), np.zeros(3), np.zeros((3, 3)), np.zeros(3), np.zeros((6, nmax)),
            np.zeros((6, nmax)), np.zeros((6, 3)), np.zeros((3, 3)), np.zeros(3),
            np.zeros((2, 2)), np.zeros((2, 2)), np.zeros(2), np.zeros((3, 3)), np.zeros(3),
            np.zeros((2, 2)), np.zeros((2, 2)), np.zeros(2),
            np.zeros((6, 5)), np.zeros((5, 5)), np.zeros((6, 6)), np.zeros((6, 6)),
            np.zeros((3, 3)))


@njit(cache=True, inline="always")
def _copy33(src, dst):
    for a in range(3):
        for b in range(3):
            dst[a, b] = src[a, b]


@njit(cache=True, inline="always")
def _mm_into(A, B, out):
    """``out ← A B`` for 3 × 3 matrices (no branches; out must not alias A or B)."""
    for i in range(3):
        a0, a1, a2 = A[i, 0], A[i, 1], A[i, 2]
        for j in range(3):
            out[i, j] = a0 * B[0, j] + a1 * B[1, j] + a2 * B[2, j]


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


@njit(cache=True)
def _matrices(theta, g_po, eta, screws, Amap, g0R, g0p, baseR, basep, spR, spp, Ad_os, okind,
              opar, fkind, fpar, jkind, dims, colofs, hrows, hcount, hofs, fcol0, fcol1, stage,
              J_oc_all, J_f_all, G_all, J_h_all):
    """Row blocks of J_oc, J_f, G, J_h of every contact and state.

    No allocation in the loop: scratch arrays are made once, and the loops over states and
    contacts are in here (passing arrays between compiled functions costs reference counts).
    """
    (R, p, Re, tmp3, S, Jch, d, Fo, po, Mo, Ko, To, Ff, pf, Mf, Kf, Tf, Jc2, Jgc, Adlc, Aco,
     R3) = _Scratch(screws.shape[1])
    Jpf = np.zeros((6, theta.shape[1]))
    Ad_lo = np.zeros((6, 6))
    Rlo = np.zeros((3, 3))
    plo = np.zeros(3)
    Rc = np.zeros((3, 3))
    Rcf = np.zeros((3, 3))
    pc = np.zeros(3)
    # g_os from its adjoint (R, p̂R; 0, R): R, and p from p̂ = (p̂R) Rᵀ.
    Ros = np.zeros((3, 3))
    pos = np.zeros(3)
    for a in range(3):
        for b in range(3):
            Ros[a, b] = Ad_os[3 + a, 3 + b]
    ph = np.zeros((3, 3))
    for a in range(3):
        for b in range(3):
            ph[a, b] = (Ad_os[a, 3] * Ros[b, 0] + Ad_os[a, 4] * Ros[b, 1]
                        + Ad_os[a, 5] * Ros[b, 2])
    pos[0] = 0.5 * (ph[2, 1] - ph[1, 2])
    pos[1] = 0.5 * (ph[0, 2] - ph[2, 0])
    pos[2] = 0.5 * (ph[1, 0] - ph[0, 1])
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
            nmax = screws.shape[1]
            k0 = fcol0[i]  # the finger's columns: A_i and J_pf are zero elsewhere
            k1 = fcol1[i]
            for a in range(3):
                p[a] = 0.0
                for b in range(3):
                    R[a, b] = 1.0 if a == b else 0.0
            for j in range(nmax):
                q = 0.0
                for k in range(k0, k1):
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
            for a in range(6):
                for k in range(k0, k1):
                    s_ = 0.0
                    for j in range(nmax):
                        s_ += Jch[a, j] * Amap[i, j, k]
                    Jpf[a, k] = s_
            if stage == 0:
                continue
            # Palm pose of the link, the object in the link frame and its adjoint.
            bR = baseR[i]
            for a in range(3):
                tmp3[a] = bR[a, 0] * p[0] + bR[a, 1] * p[1] + bR[a, 2] * p[2] + basep[i, a]
            _mm_into(bR, R, R3)  # R_pl
            for a in range(3):
                for b in range(3):
                    Rlo[a, b] = R3[0, a] * Rpo[0, b] + R3[1, a] * Rpo[1, b] + R3[2, a] * Rpo[2, b]
            dp0, dp1, dp2 = ppo[0] - tmp3[0], ppo[1] - tmp3[1], ppo[2] - tmp3[2]
            for a in range(3):
                tmp3[a] = R3[0, a] * dp0 + R3[1, a] * dp1 + R3[2, a] * dp2
            for a in range(3):
                plo[a] = tmp3[a]
            _adjoint(Rlo, plo, Ad_lo)
            # Contact geometry.
            _geometry_into(okind[i], opar[i], e[0], e[1], d, po, Fo, Mo, Ko, To)
            _geometry_into(fkind[i], fpar[i], e[2], e[3], d, pf, Ff, Mf, Kf, Tf)
            cps, sps = np.cos(e[4]), np.sin(e[4])
            # Ad_lo Ad_os J_c (eq. 9 in the link frame) from composed frames:
            # Ad_lo Ad_os Ad(F_o, p_o) = Ad(R_c, p_c), and the finger side's frame is
            # F_o · R_{c_f c_o}, columns (cψ x − sψ y, −sψ x − cψ y, −z); Ad(R, p) (v; w) =
            # (R v + p × R w; R w).
            _mm_into(Rlo, Ros, R3)
            _mm_into(R3, Fo, Rc)
            for a in range(3):
                tmp3[a] = Ros[a, 0] * po[0] + Ros[a, 1] * po[1] + Ros[a, 2] * po[2] + pos[a]
            for a in range(3):
                pc[a] = (Rlo[a, 0] * tmp3[0] + Rlo[a, 1] * tmp3[1] + Rlo[a, 2] * tmp3[2]
                         + plo[a])
            for a in range(3):
                Rcf[a, 0] = cps * Rc[a, 0] - sps * Rc[a, 1]
                Rcf[a, 1] = -sps * Rc[a, 0] - cps * Rc[a, 1]
                Rcf[a, 2] = -Rc[a, 2]
            for side in range(2):
                Rs = Rc if side == 0 else Rcf
                Ms = Mo if side == 0 else Mf
                Ks = Ko if side == 0 else Kf
                Ts = To if side == 0 else Tf
                sg = -1.0 if side == 0 else 1.0
                for j in range(2):
                    # Γ's column: top (M_0j, M_1j, 0), bottom (−(KM)_1j, (KM)_0j, (TM)_j).
                    t0 = Ms[0, j]
                    t1 = Ms[1, j]
                    b0 = -(Ks[1, 0] * t0 + Ks[1, 1] * t1)
                    b1 = Ks[0, 0] * t0 + Ks[0, 1] * t1
                    b2 = Ts[0] * t0 + Ts[1] * t1
                    w0 = Rs[0, 0] * b0 + Rs[0, 1] * b1 + Rs[0, 2] * b2
                    w1 = Rs[1, 0] * b0 + Rs[1, 1] * b1 + Rs[1, 2] * b2
                    w2 = Rs[2, 0] * b0 + Rs[2, 1] * b1 + Rs[2, 2] * b2
                    col = 2 * side + j
                    Jc2[0, col] = sg * (Rs[0, 0] * t0 + Rs[0, 1] * t1 + pc[1] * w2 - pc[2] * w1)
                    Jc2[1, col] = sg * (Rs[1, 0] * t0 + Rs[1, 1] * t1 + pc[2] * w0 - pc[0] * w2)
                    Jc2[2, col] = sg * (Rs[2, 0] * t0 + Rs[2, 1] * t1 + pc[0] * w1 - pc[1] * w0)
                    Jc2[3, col] = sg * w0
                    Jc2[4, col] = sg * w1
                    Jc2[5, col] = sg * w2
            w0, w1, w2 = Rc[0, 2], Rc[1, 2], Rc[2, 2]
            Jc2[0, 4] = pc[1] * w2 - pc[2] * w1
            Jc2[1, 4] = pc[2] * w0 - pc[0] * w2
            Jc2[2, 4] = pc[0] * w1 - pc[1] * w0
            Jc2[3, 4] = w0
            Jc2[4, 4] = w1
            Jc2[5, 4] = w2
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
                # −(Ad_lo Ad_os J_c) J_gc
                for a in range(6):
                    for j in range(dd):
                        s_ = 0.0
                        for b in range(5):
                            s_ += Jc2[a, b] * Jgc[b, j]
                        J_oc[r0 + a, colofs[i] + j] = -s_
            for a in range(6):
                for k in range(k0, k1):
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
            # Ad_{g_lc}⁻¹ Ad_lo = Ad(R_lcᵀ R_lo, R_lcᵀ p_lo − R_lcᵀ p_lc)
            _mm_into(Rt, Rlo, R3)
            for a in range(3):
                pc[a] = Rt[a, 0] * plo[0] + Rt[a, 1] * plo[1] + Rt[a, 2] * plo[2] + tmp3[a]
            _adjoint(R3, pc, Aco)
            for h in range(hcount[i]):
                rr = hrows[i, h]
                for b in range(6):
                    G[b, hofs[i] + h] = Aco[rr, b]
                for k in range(k0, k1):
                    s_ = 0.0
                    for b in range(6):
                        s_ += Adlc[rr, b] * Jpf[b, k]
                    J_h[hofs[i] + h, k] = s_



@njit(cache=True)
def _gram_chol(Mg, m, dims, colofs, cdof, Lf, Li):
    """Cholesky factor L (lower) of J_ocᵀ J_oc in the permuted order; False if not positive.

    The contact blocks are decoupled, so L = [[blkdiag(L_i), 0], [K, L_S]]: a small Cholesky
    per block, its object rows K_i, and the Cholesky of the 6 × 6 Schur complement
    S = F − K Kᵀ (formed first: independent dot products, short dependency chains).  ``Li``
    gets the reciprocals of L's diagonal.
    """
    c = cdof + 6
    for i in range(m):
        d = dims[i]
        r0 = colofs[i] - 6
        for j in range(d):
            s = Mg[r0 + j, r0 + j]
            for k in range(j):
                s -= Lf[r0 + j, r0 + k] * Lf[r0 + j, r0 + k]
            if not s > 0.0:
                return False
            ljj = np.sqrt(s)
            Lf[r0 + j, r0 + j] = ljj
            inv = 1.0 / ljj
            Li[r0 + j] = inv
            for a in range(j + 1, d):
                t = Mg[r0 + a, r0 + j]
                for k in range(j):
                    t -= Lf[r0 + a, r0 + k] * Lf[r0 + j, r0 + k]
                Lf[r0 + a, r0 + j] = t * inv
            for a in range(6):
                t = Mg[cdof + a, r0 + j]
                for k in range(j):
                    t -= Lf[cdof + a, r0 + k] * Lf[r0 + j, r0 + k]
                Lf[cdof + a, r0 + j] = t * inv
    # S = F − K Kᵀ into the lower triangle of L's object block, then its Cholesky in place.
    for a in range(6):
        for b in range(a + 1):
            t = Mg[cdof + a, cdof + b]
            for k in range(cdof):
                t -= Lf[cdof + a, k] * Lf[cdof + b, k]
            Lf[cdof + a, cdof + b] = t
    for j in range(6):
        jj = cdof + j
        s = Lf[jj, jj]
        for k in range(cdof, jj):
            s -= Lf[jj, k] * Lf[jj, k]
        if not s > 0.0:
            return False
        ljj = np.sqrt(s)
        Lf[jj, jj] = ljj
        inv = 1.0 / ljj
        Li[jj] = inv
        for a in range(j + 1, 6):
            t = Lf[cdof + a, jj]
            for k in range(cdof, jj):
                t -= Lf[cdof + a, k] * Lf[jj, k]
            Lf[cdof + a, jj] = t * inv
    return c > 0


@njit(cache=True)
def _gram_solve(Lf, Li, m, dims, colofs, cdof, y, x):
    """``x ← (L Lᵀ)⁻¹ y`` for the factor of :func:`_gram_chol` (permuted order)."""
    for i in range(m):
        d = dims[i]
        r0 = colofs[i] - 6
        for j in range(d):
            s = y[r0 + j]
            for k in range(j):
                s -= Lf[r0 + j, r0 + k] * x[r0 + k]
            x[r0 + j] = s * Li[r0 + j]
    for j in range(6):
        jj = cdof + j
        s = y[jj]
        for k in range(cdof):
            s -= Lf[jj, k] * x[k]
        x[jj] = s
    for j in range(6):
        jj = cdof + j
        s = x[jj]
        for k in range(cdof, jj):
            s -= Lf[jj, k] * x[k]
        x[jj] = s * Li[jj]
    for j in range(5, -1, -1):
        jj = cdof + j
        s = x[jj]
        for a in range(j + 1, 6):
            s -= Lf[cdof + a, jj] * x[cdof + a]
        x[jj] = s * Li[jj]
    for i in range(m):
        d = dims[i]
        r0 = colofs[i] - 6
        for j in range(d):
            s = x[r0 + j]
            for a in range(6):
                s -= Lf[cdof + a, r0 + j] * x[cdof + a]
            x[r0 + j] = s
        for j in range(d - 1, -1, -1):
            s = x[r0 + j]
            for a in range(j + 1, d):
                s -= Lf[r0 + a, r0 + j] * x[r0 + a]
            x[r0 + j] = s * Li[r0 + j]


@njit(cache=True)
def _joc_t_vec(Joc, m, dims, colofs, cdof, b, y):
    """``y ← J_ocᵀ b`` in the permuted order (contact columns, then object columns)."""
    for a in range(6):
        y[cdof + a] = 0.0
    for i in range(m):
        d = dims[i]
        co = colofs[i]
        for j in range(d):
            s = 0.0
            for t in range(6):
                s += Joc[6 * i + t, co + j] * b[6 * i + t]
            y[co - 6 + j] = s
        for a in range(6):
            s = 0.0
            for t in range(6):
                s += Joc[6 * i + t, a] * b[6 * i + t]
            y[cdof + a] += s


@njit(cache=True)
def _joc_resid(Joc, m, dims, colofs, b, V, r):
    """``r ← b − J_oc V`` (V in J_oc's column order)."""
    for i in range(m):
        d = dims[i]
        co = colofs[i]
        for a in range(6):
            s = b[6 * i + a]
            for j in range(6):
                s -= Joc[6 * i + a, j] * V[j]
            for j in range(d):
                s -= Joc[6 * i + a, co + j] * V[co + j]
            r[6 * i + a] = s


@njit(cache=True)
def _joc_qr(Joc, m, dims, colofs, sofs, ns, cW, cb, St, sb):
    """Structured Householder QR of J_oc = [A | C] (module docstring).

    Contact block i: the QR of its 6 × d_i columns C_i, applied to the block's object columns
    A_i, in ``cW[i]`` (6 × (d_i + 6)): R_i and S_i in its first d_i rows, the complement rows
    below.  The stacked complement rows of all blocks, ``St`` (ns × 6, ns = 6m − CDOF), then get
    their own QR: R_A in its upper triangle.
    """
    for i in range(m):
        d = dims[i]
        co = colofs[i]
        W = cW[i]
        for a in range(6):
            for j in range(d):
                W[a, j] = Joc[6 * i + a, co + j]
            for j in range(6):
                W[a, d + j] = Joc[6 * i + a, j]
        _house_cols(W, 6, d, d + 6, cb[i])
        for a in range(6 - d):
            for j in range(6):
                St[sofs[i] + a, j] = W[d + a, d + j]
    _house_cols(St, ns, 6, 6, sb)


@njit(cache=True)
def _gram_rows_max(X, r, q, Ae, d, e2, v, p):
    """λ_max of the smaller Gram matrix of ``X[:r, :q]`` (‖X‖₂²)."""
    if r == 0 or q == 0:
        return 0.0
    if r <= q:
        k = r
        for i in range(r):
            for j in range(i, r):
                s = 0.0
                for t in range(q):
                    s += X[i, t] * X[j, t]
                Ae[i, j] = s
                Ae[j, i] = s
    else:
        k = q
        for i in range(q):
            for j in range(q):
                Ae[i, j] = 0.0
        for t in range(r):
            for i in range(q):
                a = X[t, i]
                if a != 0.0:
                    for j in range(q):
                        Ae[i, j] += a * X[t, j]
    if k == 1:
        return Ae[0, 0]
    return _sym_extremes(Ae, k, False, True, d, e2, v, p)[1]


@njit(cache=True, inline="always")
def _sort_desc(x, n, tmp):
    """Sort ``x[:n]`` descending (ranks by comparison counts: no data-dependent branches)."""
    for i in range(n):
        tmp[i] = x[i]
    for i in range(n):
        xi = tmp[i]
        r = 0
        for j in range(n):
            xj = tmp[j]
            r += (xj > xi) or (xj == xi and j < i)
        x[r] = xi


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
    if stage < 2:
        _matrices(theta, g_po, eta, screws, Amap, g0R, g0p, baseR, basep, spR, spp, Ad_os,
                  okind, opar, fkind, fpar, jkind, dims, colofs, hrows, hcount, hofs, fcol0,
                  fcol1, stage, J_oc, J_f, G, J_h)
        return
    cdof = c - 6
    R6 = 6 * m
    nfmax = 1
    dmax = 1
    for i in range(m):
        nfmax = max(nfmax, fcol1[i] - fcol0[i])
        dmax = max(dmax, dims[i])
    # Stacked complement rows of the contact blocks (the object columns' QR works on them).
    sofs = np.zeros(m + 1, dtype=np.int64)
    for i in range(m):
        sofs[i + 1] = sofs[i] + 6 - dims[i]
    ns = sofs[m]  # = 6m − CDOF ≥ 6
    nsig = sig_f.shape[1]
    NE = max(c, n, 1)
    # ---- scratch (once per call)
    fH = np.zeros((m, 6, nfmax))
    fb = np.zeros((m, nfmax))
    Gj = np.zeros((nfmax, nfmax, m))
    blam = np.zeros((m, nfmax))
    blks = np.zeros((m, 6))
    blkU = np.zeros((m, 6, 6))
    blkV = np.zeros((m, 6, nfmax))
    blkk = np.zeros(m, dtype=np.int64)
    blksvd = np.zeros(m, dtype=np.bool_)
    cW = np.zeros((m, 6, dmax + 6))
    cb = np.zeros((m, dmax))
    St = np.zeros((ns, 6))
    sb = np.zeros(6)
    Ae = np.zeros((NE, NE))
    A2 = np.zeros((NE, NE))
    Mg = np.zeros((c, c))
    Lf = np.zeros((c, c))
    Li = np.zeros(c)
    yv = np.zeros(c)
    xv = np.zeros(c)
    rv = np.zeros(R6)
    de = np.zeros(NE)
    e2e = np.zeros(NE)
    de2 = np.zeros(NE)
    e2e2 = np.zeros(NE)
    ve = np.zeros(NE)
    pe = np.zeros(NE)
    T6 = np.zeros((6, 6 + dmax))
    Uc = np.zeros((6, 6))
    Xo = np.zeros((R6, 6))
    Xc = np.zeros((R6, dmax))
    Xb = np.zeros(R6, dtype=np.int64)
    Z = np.zeros((ns, n))
    bvec = np.zeros(R6)
    y6 = np.zeros(6)
    x6 = np.zeros(6)
    yC = np.zeros(max(cdof, 1))
    zs = np.zeros(ns)
    V = np.zeros(c)
    thd = np.zeros(n)
    stmp = np.zeros(max(nsig, nfmax))
    for b0 in range(0, B, CHUNK):
        # The matrices of a chunk of states, then section 4 on them while they are in cache.
        b1 = min(B, b0 + CHUNK)
        _matrices(theta[b0:b1], g_po[b0:b1], eta[b0:b1], screws, Amap, g0R, g0p, baseR, basep,
                  spR, spp, Ad_os, okind, opar, fkind, fpar, jkind, dims, colofs, hrows, hcount,
                  hofs, fcol0, fcol1, stage, J_oc[b0:b1], J_f[b0:b1], G[b0:b1], J_h[b0:b1])
        for bi in range(b0, b1):
            Joc = J_oc[bi]
            Jf = J_f[bi]
            qr_done = False  # J_oc's QR is made when needed (4.2's fallback, the forward solve)
            # ================= section 4
            # ---- J_f by blocks (block diagonal): QR, Gram eigenvalues, SVD near the tolerance
            for i in range(m):
                nf = fcol1[i] - fcol0[i]
                f0 = fcol0[i]
                H = fH[i]
                for a in range(6):
                    for j in range(nf):
                        H[a, j] = Jf[6 * i + a, f0 + j]
                _house_cols(H, 6, nf, nf, fb[i])
                for a in range(nfmax):
                    for b in range(nfmax):
                        Gj[a, b, i] = 0.0
                for a in range(nf):
                    for b in range(a, nf):
                        s_ = 0.0
                        for k in range(a + 1):
                            s_ += H[k, a] * H[k, b]
                        Gj[a, b, i] = s_
                        Gj[b, a, i] = s_
            _jacobi_eigs(Gj, nfmax, m)
            s1 = 0.0
            for i in range(m):
                nf = fcol1[i] - fcol0[i]
                for j in range(nf):
                    blam[i, j] = Gj[j, j, i]
                _sort_desc(blam[i], nf, stmp)
                if nf > 0:
                    s1 = max(s1, np.sqrt(max(blam[i, 0], 0.0)))
            tf = tol_in if tol_in >= 0 else rank_rtol * max(s1, 1.0)
            ns_ = 0
            rk = 0
            any_svd = False
            for i in range(m):
                nf = fcol1[i] - fcol0[i]
                f0 = fcol0[i]
                if nf == 0:
                    blksvd[i] = False
                    blkk[i] = 0
                    continue
                lmx = blam[i, 0]
                lmn = blam[i, nf - 1]
                if lmn > GRAM_SAFE * lmx and np.sqrt(lmn) > (1.0 + SV_MARGIN) * tf:
                    blksvd[i] = False
                    blkk[i] = nf
                    for j in range(nf):
                        blks[i, j] = np.sqrt(blam[i, j])
                    ks = nf
                else:
                    blksvd[i] = True
                    any_svd = True
                    U, s, Vh = np.linalg.svd(Jf[6 * i:6 * i + 6, f0:f0 + nf].copy(), True)
                    blkU[i] = U
                    k = 0
                    ks = s.shape[0]
                    for j in range(ks):
                        blks[i, j] = s[j]
                        if s[j] > tf:
                            k += 1
                    blkk[i] = k
                    blkV[i, :ks, :nf] = Vh[:ks]
                for j in range(ks):
                    sig_f[bi, ns_] = blks[i, j]
                    ns_ += 1
                rk += blkk[i]
            for j in range(ns_, nsig):
                sig_f[bi, j] = 0.0
            _sort_desc(sig_f[bi], nsig, stmp)
            rank_f[bi] = rk
            # ---- 4.1 (its matrix): U₂ᵀ J_oc from the blocks' complements.  Row block i of J_oc
            # is non-zero in the object columns and the block's contact columns only, so the rows
            # of X are kept compact: Xo (object part), Xc (contact part), Xb (block).
            nr = 0
            for i in range(m):
                nf = fcol1[i] - fcol0[i]
                d = dims[i]
                co = colofs[i]
                k = blkk[i]
                nk = 6 - k
                if nk == 0:
                    continue
                if blksvd[i]:
                    for a in range(6):
                        for t in range(nk):
                            Uc[a, t] = blkU[i, a, k + t]
                else:
                    for a in range(6):
                        for t in range(nk):
                            Uc[a, t] = 1.0 if a == k + t else 0.0
                    _q_mat(fH[i], fb[i], 6, nf, Uc, nk, False)
                for t in range(nk):
                    for j in range(6):
                        s_ = 0.0
                        for a in range(6):
                            s_ += Uc[a, t] * Joc[6 * i + a, j]
                        Xo[nr + t, j] = s_
                    for j in range(d):
                        s_ = 0.0
                        for a in range(6):
                            s_ += Uc[a, t] * Joc[6 * i + a, co + j]
                        Xc[nr + t, j] = s_
                    Xb[nr + t] = i
                nr += nk
            # Its smaller Gram matrix → A2 (n2 × n2).
            if nr <= c:
                n2 = nr
                for r_ in range(nr):
                    dr = dims[Xb[r_]]
                    for t in range(r_, nr):
                        s_ = 0.0
                        for j in range(6):
                            s_ += Xo[r_, j] * Xo[t, j]
                        if Xb[t] == Xb[r_]:
                            for j in range(dr):
                                s_ += Xc[r_, j] * Xc[t, j]
                        A2[r_, t] = s_
                        A2[t, r_] = s_
            else:
                n2 = c
                for a in range(c):
                    for b in range(c):
                        A2[a, b] = 0.0
                for r_ in range(nr):
                    i = Xb[r_]
                    co = colofs[i]
                    d = dims[i]
                    for a in range(6 + d):
                        xa = Xo[r_, a] if a < 6 else Xc[r_, a - 6]
                        ia = a if a < 6 else co + a - 6
                        for b in range(6 + d):
                            xb = Xo[r_, b] if b < 6 else Xc[r_, b - 6]
                            A2[ia, b if b < 6 else co + b - 6] += xa * xb
            # Gram matrix J_ocᵀ J_oc → Ae (columns permuted: contact columns, then object columns):
            # C_iᵀ C_i blocks on the diagonal, C_iᵀ A_i beside them, Σ A_iᵀ A_i in the corner.
            for a in range(c):
                for b in range(c):
                    Ae[a, b] = 0.0
            for i in range(m):
                d = dims[i]
                co = colofs[i]
                r0 = co - 6
                for a in range(d):
                    for b in range(a, d):
                        s_ = 0.0
                        for t in range(6):
                            s_ += Joc[6 * i + t, co + a] * Joc[6 * i + t, co + b]
                        Ae[r0 + a, r0 + b] = s_
                        Ae[r0 + b, r0 + a] = s_
                    for b in range(6):
                        s_ = 0.0
                        for t in range(6):
                            s_ += Joc[6 * i + t, co + a] * Joc[6 * i + t, b]
                        Ae[r0 + a, cdof + b] = s_
                        Ae[cdof + b, r0 + a] = s_
            for a in range(6):
                for b in range(a, 6):
                    s_ = 0.0
                    for t in range(R6):
                        s_ += Joc[t, a] * Joc[t, b]
                    Ae[cdof + a, cdof + b] = s_
                    Ae[cdof + b, cdof + a] = s_
            # ---- extreme eigenvalues of both Gram matrices at once
            if n2 > 0:
                _tridiag(A2, n2, de2, e2e2, ve, pe)
            if stage >= 3:
                for a in range(c):
                    for b in range(c):
                        Mg[a, b] = Ae[a, b]
            _tridiag(Ae, c, de, e2e, ve, pe)
            lmin, lmax, lam2 = _extremes3(de, e2e, c, de2, e2e2, n2, True, True)
            s1o = np.sqrt(max(lmax, 0.0))
            to = tol_in if tol_in >= 0 else rank_rtol * max(s1o, 1.0)
            smin = np.sqrt(max(lmin, 0.0))
            oc_svd = not (lmin > GRAM_SAFE * lmax and smin > 100.0 * to)
            used_svd[bi] = oc_svd or any_svd
            if oc_svd:
                Uo, so, Vho = np.linalg.svd(Joc.copy(), True)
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
            # ---- 4.1: ‖U₂ᵀ J_oc‖₂ ≤ RANK_RTOL · max(‖J_oc‖₂, 1)
            man_res[bi] = np.sqrt(max(lam2, 0.0))
            man_thr[bi] = rank_rtol * max(s1o, 1.0)
            # ---- 4.2: R(J_f) ⊆ R(J_oc), i.e. ‖W₂ᵀ J_f‖₂ ≤ thr (a decision)
            thrB = rank_rtol * max(s1, 1.0)
            if ro < nsig and sig_f[bi, ro] > BOUND_MARGIN * thrB:
                feasB[bi] = False
            elif oc_svd:
                Y = np.ascontiguousarray(Uo[:, ro:].T) @ np.ascontiguousarray(Jf)
                feasB[bi] = np.sqrt(max(_gram_rows_max(Y, Y.shape[0], n, Ae, de, e2e, ve, pe),
                                        0.0)) <= thrB
            else:
                if not qr_done:
                    _joc_qr(Joc, m, dims, colofs, sofs, ns, cW, cb, St, sb)
                    qr_done = True
                for a in range(ns):
                    for j in range(n):
                        Z[a, j] = 0.0
                for i in range(m):
                    d = dims[i]
                    nf = fcol1[i] - fcol0[i]
                    f0 = fcol0[i]
                    for a in range(6):
                        for j in range(nf):
                            T6[a, j] = Jf[6 * i + a, f0 + j]
                    _q_mat(cW[i], cb[i], 6, d, T6, nf, True)
                    for a in range(6 - d):
                        for j in range(nf):
                            Z[sofs[i] + a, f0 + j] = T6[d + a, j]
                _q_mat(St, sb, ns, 6, Z, n, True)
                fro2 = 0.0
                for a in range(6, ns):
                    for j in range(n):
                        fro2 += Z[a, j] * Z[a, j]
                fro = np.sqrt(fro2)
                ny = ns - 6
                if fro * BOUND_MARGIN <= thrB:
                    feasB[bi] = True
                elif fro > BOUND_MARGIN * thrB * np.sqrt(min(ny, n)):
                    feasB[bi] = False
                else:
                    feasB[bi] = np.sqrt(max(_gram_rows_max(Z[6:], ny, n, Ae, de, e2e, ve, pe),
                                            0.0)) <= thrB
            if stage < 3:
                continue
            # ---- inverse (dextrous): θ̇ = J_f⁺ J_oc Ṽ
            Vt = Vt_in[bi]
            for i in range(m):
                d = dims[i]
                co = colofs[i]
                for a in range(6):
                    s_ = 0.0
                    for j in range(6):
                        s_ += Joc[6 * i + a, j] * Vt[j]
                    for j in range(d):
                        s_ += Joc[6 * i + a, co + j] * Vt[co + j]
                    bvec[6 * i + a] = s_
            for i in range(m):
                nf = fcol1[i] - fcol0[i]
                f0 = fcol0[i]
                if blksvd[i]:
                    for j in range(nf):
                        thd[f0 + j] = 0.0
                    for j in range(min(6, nf)):
                        if blks[i, j] > tf:
                            y = 0.0
                            for a in range(6):
                                y += blkU[i, a, j] * bvec[6 * i + a]
                            y /= blks[i, j]
                            for t in range(nf):
                                thd[f0 + t] += blkV[i, j, t] * y
                else:
                    for a in range(6):
                        y6[a] = bvec[6 * i + a]
                    _qt_vec(fH[i], fb[i], 6, nf, y6, 0)
                    _back_sub(fH[i], 0, 0, nf, y6, thd, f0)
            rr2 = 0.0
            for i in range(m):
                nf = fcol1[i] - fcol0[i]
                f0 = fcol0[i]
                for a in range(6):
                    s_ = bvec[6 * i + a]
                    for j in range(nf):
                        s_ -= Jf[6 * i + a, f0 + j] * thd[f0 + j]
                    rr2 += s_ * s_
            for j in range(n):
                th_inv[bi, j] = thd[j]
            res_inv[bi] = np.sqrt(rr2)
            vv = 0.0
            for j in range(c):
                vv += Vt[j] * Vt[j]
            thr_inv[bi] = feas_rtol * max(s1o * np.sqrt(vv), eps)
            # ---- forward: Ṽ = J_oc⁺ J_f θ̇
            td = td_in[bi]
            for i in range(m):
                nf = fcol1[i] - fcol0[i]
                f0 = fcol0[i]
                for a in range(6):
                    s_ = 0.0
                    for j in range(nf):
                        s_ += Jf[6 * i + a, f0 + j] * td[f0 + j]
                    bvec[6 * i + a] = s_
            if oc_svd:
                for j in range(c):
                    V[j] = 0.0
                for j in range(min(so.shape[0], c)):
                    if so[j] > to:
                        y = 0.0
                        for a in range(R6):
                            y += Uo[a, j] * bvec[a]
                        y /= so[j]
                        for t in range(c):
                            V[t] += Vho[j, t] * y
            elif _gram_chol(Mg, m, dims, colofs, cdof, Lf, Li):
                # Corrected semi-normal equations: V = (J_ocᵀJ_oc)⁻¹ J_ocᵀ b from the Gram
                # matrix's Cholesky factor, plus one step of refinement on the residual; with
                # cond(J_oc) ≤ 1e4 (GRAM_SAFE) as accurate as a QR solve (Björck).
                for step in range(2):
                    if step == 0:
                        _joc_t_vec(Joc, m, dims, colofs, cdof, bvec, yv)
                    else:
                        _joc_resid(Joc, m, dims, colofs, bvec, V, rv)
                        _joc_t_vec(Joc, m, dims, colofs, cdof, rv, yv)
                    _gram_solve(Lf, Li, m, dims, colofs, cdof, yv, xv)
                    for a in range(6):
                        V[a] = xv[cdof + a] if step == 0 else V[a] + xv[cdof + a]
                    for j in range(cdof):
                        V[6 + j] = xv[j] if step == 0 else V[6 + j] + xv[j]
            else:
                if not qr_done:
                    _joc_qr(Joc, m, dims, colofs, sofs, ns, cW, cb, St, sb)
                for i in range(m):
                    d = dims[i]
                    for a in range(6):
                        y6[a] = bvec[6 * i + a]
                    _qt_vec(cW[i], cb[i], 6, d, y6, 0)
                    for a in range(d):
                        yC[colofs[i] - 6 + a] = y6[a]
                    for a in range(6 - d):
                        zs[sofs[i] + a] = y6[d + a]
                _qt_vec(St, sb, ns, 6, zs, 0)
                _back_sub(St, 0, 0, 6, zs, V, 0)
                for i in range(m):
                    d = dims[i]
                    co = colofs[i]
                    W = cW[i]
                    for a in range(d):
                        s_ = yC[co - 6 + a]
                        for b in range(6):
                            s_ -= W[a, d + b] * V[b]
                        x6[a] = s_
                    _back_sub(W, 0, 0, d, x6, V, co)
            for j in range(c):
                Vt_fwd[bi, j] = V[j]
            rr2 = 0.0
            for i in range(m):
                d = dims[i]
                co = colofs[i]
                pr = 0.0
                for a in range(6):
                    s_ = bvec[6 * i + a]
                    for j in range(6):
                        s_ -= Joc[6 * i + a, j] * V[j]
                    for j in range(d):
                        s_ -= Joc[6 * i + a, co + j] * V[co + j]
                    pr += s_ * s_
                per_fwd[bi, i] = np.sqrt(pr)
                rr2 += pr
            res_fwd[bi] = np.sqrt(rr2)
            tt = 0.0
            for j in range(n):
                tt += td[j] * td[j]
            thr_fwd[bi] = feas_rtol * max(s1 * np.sqrt(tt), eps)
