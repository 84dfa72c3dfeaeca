# mypy: ignore-errors
"""Extreme eigenvalues of symmetric matrices: tridiagonalization, Sturm counts, Laguerre.

:func:`tridiag` reduces a symmetric matrix to tridiagonal form (Householder, as LAPACK's
dsytrd); :func:`extremes3` finds λ_min and λ_max of one tridiagonal matrix and λ_max of a
second one at once — Laguerre's iteration on the characteristic polynomial from outside the
spectrum, evaluated through the Sturm (minor) recurrence, certified by Sturm counts, with a
bisection fallback (:func:`sturm_count`, LAPACK's pivmin guard) where a certificate fails.
Backward stable: the results are eigenvalues of T + ΔT with ‖ΔT‖ ~ eps ‖T‖, the accuracy class
of LAPACK's dsterf / dstebz.  :func:`sym_extremes` and :func:`gram_rows_max` (‖X‖₂²) put the
two steps together for the section 4 tests' spectral norms and σ₁, σ_min of J_oc.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types

from dexkin.fast.kernels.constants import EPS

#: The type of d and e² (float64, C-contiguous).  The functions called with literal arguments
#: from several places (extremes3, sturm_count, _bisect) are compiled for one explicit
#: signature, at import: Numba would otherwise compile one specialisation per combination of
#: literal values (two of extremes3, ~10 s of compile time).
_VEC = types.float64[::1]


@njit(cache=True, error_model="numpy")
def tridiag(A, n, d, e2, v, p):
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


@njit(cache=True, forceinline=True, error_model="numpy")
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


@njit(cache=True, forceinline=True, error_model="numpy")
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


@njit(cache=True, forceinline=True, error_model="numpy")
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


@njit(types.int64(_VEC, _VEC, types.int64, types.float64, types.float64), cache=True,
      error_model="numpy")
def sturm_count(d, e2, n, x, pivmin):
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


@njit(types.Tuple((types.float64, types.float64, types.int64, types.boolean))(
    types.float64, types.float64, types.float64, types.float64, types.int64),
    cache=True, forceinline=True, error_model="numpy")
def _minor_step(t, ee, p1, p2, s1):
    """One step of the minor recurrence for a Sturm count: (p_i, p_{i−1}, sign_i, negative)."""
    p = t * p1 - ee * p2
    s = 1 if p > 0.0 else (-1 if p < 0.0 else -s1)  # a zero minor: a negative pivot
    return p, p1, s, s != s1


@njit(cache=True, forceinline=True)
def _minors_ok(p1, p2):
    """False when the last two minors vanish (underflow) or are not finite: no reliable count."""
    return np.isfinite(p1) and np.isfinite(p2) and (p1 != 0.0 or p2 != 0.0)


@njit(cache=True, forceinline=True, error_model="numpy")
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


@njit(types.float64(_VEC, _VEC, types.int64, types.int64, types.float64, types.float64,
                    types.float64, types.float64), cache=True, error_model="numpy")
def _bisect(d, e2, n, k, lo, hi, tol, pivmin):
    """The (k+1)-th smallest eigenvalue by bisection in [lo, hi] (Sturm counts)."""
    for _ in range(200):
        if hi - lo <= tol:
            break
        mid = 0.5 * (lo + hi)
        if sturm_count(d, e2, n, mid, pivmin) > k:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


@njit(types.UniTuple(types.float64, 3)(_VEC, _VEC, types.int64, _VEC, _VEC, types.int64,
                                       types.boolean, types.boolean),
      cache=True, error_model="numpy")
def extremes3(d1, f1, n1, d2, f2, n2, want_min, psd):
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
def tri_extremes(d, e2, n, want_min, psd):
    """(λ_min, λ_max) of one symmetric tridiagonal matrix (see :func:`extremes3`)."""
    lo, hi, _ = extremes3(d, e2, n, d, e2, 0, want_min, psd)
    return lo, hi


@njit(cache=True, error_model="numpy")
def sym_extremes(A, n, want_min, psd, d, e2, v, p):
    """(λ_min, λ_max) of the symmetric ``A[:n, :n]`` (destroyed); d, e2, v, p: scratch (≥ n)."""
    if n == 0:
        return 0.0, 0.0
    tridiag(A, n, d, e2, v, p)
    return tri_extremes(d, e2, n, want_min, psd)


@njit(cache=True)
def gram_rows_max(X, r, q, Ae, d, e2, v, p):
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
    return sym_extremes(Ae, k, False, True, d, e2, v, p)[1]
