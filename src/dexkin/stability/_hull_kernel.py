"""Compiled kernels: the distance from the origin to a wrench hull's boundary (expanding polytopes).

Size: ~860 lines, the expanding polytope (cold and warm) and the whole hull sharing one
beneath–beyond step.

Imported only by :mod:`dexkin.stability.batched` when Numba is installed (compiled once, cached
on disk: ``@njit(cache=True)``; this file calls no other compiled file, so its cache cannot go
stale behind an edit of another one).

**The method** (the expanding-polytope algorithm of collision detection, used for the
Ferrari–Canny ε by Zheng, IEEE T-RO 2013).  The hull ``P`` of a wrench set is reached only
through its support function ``h_P(u) = max_{w ∈ P} u·w`` and a support point; the kernel keeps
the convex hull ``Q ⊂ P`` of the support points found so far, as simplicial facets with their
neighbours.  Each round takes the facet of ``Q`` whose plane is nearest the origin (normal n,
offset b = signed distance of the origin to it, inside > 0) and asks for ``h_P(n)``:

* ``h_P(n) ≤ b + tol``: stop.  When b > 0 the origin is inside ``Q ⊂ P``, so every facet of P is
  at least as far as those of Q (``ε_P ≥ ε_Q = b``), and the plane ``n·w = h_P(n)`` supports P
  (``ε_P ≤ h_P(n) ≤ b + tol``): ``ε_P ∈ [b, b + tol]``.  When b ≤ 0 the origin is not inside
  P's interior (up to tol): the caller handles that case;
* otherwise the support point is added to Q (beneath–beyond: the facets that see it are removed
  and the horizon is coned to it; the new facets' planes from the pencil through each horizon
  ridge, as in the whole hull below, and at the stop the planes within ``_PENCIL_RTOL`` of the
  nearest one recomputed from their vertices, which give ε and its direction: 2× faster than
  an elimination per new facet, the same ε to ~1e-16).

Only the points that bound the nearest facets are ever added (about half of the 24–40 points of
3–5 contacts with 8-edge cones, and a few dozen of the ``9^m`` Minkowski sums of the L∞ hull,
which are never enumerated: the L∞ support function is ``Σ_i max(0, max_k u·w_ik)``).

**Warm starts** (:func:`_replay`, L1): the perturbed copies of one grasp in robust quality have
the same rows (contact i, edge j), so the expanding polytope of a copy may start from rows the
nominal's used (:func:`epa_vertices`: its first simplex and its nearest facet's points) instead
of searching a first simplex.  Q stays a hull of rows of W, grown and certified as from a cold
start, so ε does not depend on the rows chosen; a start that is too thin or fails falls back to
the cold one.  (Starting from the nominal's final polytope itself is rarely possible: under a
few degrees of perturbation its facets are no longer those of the copy's rows.)

**The whole hull** (:func:`full_hull_batch`, L1 only): when the origin is on or outside the
boundary, ε (the reference's value: the smallest offset over Qhull's facet list, its largest
facet violation) depends on every facet, which no partial hull bounds.  The same beneath–beyond
step (:func:`_cone_horizon`) then adds every wrench in Quickhull's order (the one farthest beyond
its facet first, each wrench's facet kept as in Quickhull's outside sets, the visible facets
found by walking from it); new planes come from the pencil of the two planes through each
horizon ridge (30 flops instead of an elimination), and the planes within ``_PENCIL_RTOL`` of
the smallest offset are recomputed from their vertices.  ~1 ms for 32 wrenches in 6-D (≈2,200
facets made, ≈1,100 left), 5–7× less than Qhull through SciPy, the same values to ~1e-15.

**Failure is reported, never guessed.**  A status code other than 0 means the kernel could not
certify its answer (the set is too thin for a well-conditioned first simplex, a facet through six
points is degenerate, the horizon does not close, a capacity is exceeded, or the final hull of Q
is not convex to within tolerance); the caller then uses the reference path (Qhull).
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Status codes of :func:`epa_batch` (0 = certified).
OK, THIN, DEGENERATE_FACET, OPEN_HORIZON, CAPACITY, NOT_CONVEX, NO_PROGRESS = range(7)

_DIM = 6
_MAX_FACETS = 8192
#: Facets of the second attempt of :func:`epa_batch` at a wrench set that exceeded _MAX_FACETS
#: (the L∞ hulls of symmetric grasps: up to ~20,000 facets for 4 contacts); its work arrays
#: (~19 MB) are made only when a set needs them.
_MAX_FACETS_RETRY = 65536
_MAX_POINTS = 400
_MAX_ROUNDS = 2000
#: How far (relative to the size of the wrenches) the pencil-built planes of
#: :func:`_full_hull_one` may be from the planes through their vertices: every facet within
#: this of the smallest offset has its plane recomputed from its vertices.
_PENCIL_RTOL = 1e-9


@njit(cache=True)
def _support(W, starts, linf, u, out):  # type: ignore[no-untyped-def]
    """h_P(u) and a support point (written to ``out``): P = conv(rows) (L1) or the L∞ sum."""
    if not linf:
        best = -np.inf
        j = 0
        for i in range(W.shape[0]):
            v = 0.0
            for c in range(_DIM):
                v += W[i, c] * u[c]
            if v > best:
                best = v
                j = i
        for c in range(_DIM):
            out[c] = W[j, c]
        return best
    total = 0.0
    for c in range(_DIM):
        out[c] = 0.0
    for k in range(starts.shape[0] - 1):
        best = 0.0
        j = -1
        for i in range(starts[k], starts[k + 1]):
            v = 0.0
            for c in range(_DIM):
                v += W[i, c] * u[c]
            if v > best:
                best = v
                j = i
        if j >= 0:
            total += best
            for c in range(_DIM):
                out[c] += W[j, c]
    return total


@njit(cache=True)
def _plane(P, verts, centre, normal, piv_tol, A, perm, x):  # type: ignore[no-untyped-def]
    """Unit normal (into ``normal``) and offset of the hyperplane through ``P[verts]`` (6 points).

    Gaussian elimination with complete pivoting on the five edge vectors; the normal points away
    from ``centre``.  Returns (offset, ok); not ok when the points span less than a 5-flat (the
    last pivot ≤ piv_tol).  ``A (5, 6)``, ``perm (6,)`` int and ``x (6,)`` are work arrays.
    """
    for r in range(_DIM - 1):
        for c in range(_DIM):
            A[r, c] = P[verts[r + 1], c] - P[verts[0], c]
    for c in range(_DIM):
        perm[c] = c
    for r in range(_DIM - 1):
        bi, bj, bv = r, r, -1.0
        for i in range(r, _DIM - 1):
            for j in range(r, _DIM):
                a = abs(A[i, j])
                if a > bv:
                    bv, bi, bj = a, i, j
        if bv <= piv_tol:
            return 0.0, False
        if bi != r:
            for c in range(_DIM):
                A[r, c], A[bi, c] = A[bi, c], A[r, c]
        if bj != r:
            for i in range(_DIM - 1):
                A[i, r], A[i, bj] = A[i, bj], A[i, r]
            perm[r], perm[bj] = perm[bj], perm[r]
        for i in range(r + 1, _DIM - 1):
            f = A[i, r] / A[r, r]
            for c in range(r, _DIM):
                A[i, c] -= f * A[r, c]
    x[_DIM - 1] = 1.0
    for r in range(_DIM - 2, -1, -1):
        s = 0.0
        for c in range(r + 1, _DIM):
            s += A[r, c] * x[c]
        x[r] = -s / A[r, r]
    nrm = 0.0
    for c in range(_DIM):
        nrm += x[c] * x[c]
    nrm = np.sqrt(nrm)
    for c in range(_DIM):
        normal[perm[c]] = x[c] / nrm
    b = 0.0
    for r in range(_DIM):
        for c in range(_DIM):
            b += normal[c] * P[verts[r], c]
    b /= _DIM
    side = 0.0
    for c in range(_DIM):
        side += normal[c] * centre[c]
    if side > b:
        for c in range(_DIM):
            normal[c] = -normal[c]
        b = -b
    return b, True


@njit(cache=True, inline="always")
def _orthogonalize(v, rows, n):  # type: ignore[no-untyped-def]
    """Remove from ``v`` (in place) its components along the orthonormal ``rows[:n]``.

    Modified Gram–Schmidt; returns the norm of what is left.
    """
    for q in range(n):
        d = 0.0
        for c in range(_DIM):
            d += rows[q, c] * v[c]
        for c in range(_DIM):
            v[c] -= d * rows[q, c]
    n2 = 0.0
    for c in range(_DIM):
        n2 += v[c] * v[c]
    return np.sqrt(n2)


@njit(cache=True)
def _first_simplex(W, starts, linf, P, thin_tol):  # type: ignore[no-untyped-def]
    """Seven support points spanning R⁶, written to P[0:7]; False when the set is too thin.

    Each new point is the support point, among ± every direction orthogonal to the span so
    far, farthest from that span; it must be farther than ``thin_tol``.
    """
    basis = np.zeros((_DIM, _DIM))
    comp = np.zeros((_DIM, _DIM))
    u = np.zeros(_DIM)
    p = np.zeros(_DIM)
    v = np.zeros(_DIM)
    best_p = np.zeros(_DIM)
    u[0] = 1.0
    _support(W, starts, linf, u, p)
    for c in range(_DIM):
        P[0, c] = p[c]
    for k in range(_DIM):
        # an orthonormal basis of the complement of span(basis[:k]), from the coordinate axes
        nc = 0
        for e in range(_DIM):
            for c in range(_DIM):
                v[c] = 0.0
            v[e] = 1.0
            for q in range(k):
                d = basis[q, e]
                for c in range(_DIM):
                    v[c] -= d * basis[q, c]
            n2 = _orthogonalize(v, comp, nc)
            if n2 > 1e-6 and nc < _DIM - k:
                for c in range(_DIM):
                    comp[nc, c] = v[c] / n2
                nc += 1
        best = -1.0
        for q in range(nc):
            for sgn in range(2):
                s = 1.0 if sgn == 0 else -1.0
                for c in range(_DIM):
                    u[c] = s * comp[q, c]
                _support(W, starts, linf, u, p)
                d = 0.0
                for c in range(_DIM):
                    d += u[c] * (p[c] - P[0, c])
                if d > best:
                    best = d
                    for c in range(_DIM):
                        best_p[c] = p[c]
        if best <= thin_tol:
            return False
        for c in range(_DIM):
            P[k + 1, c] = best_p[c]
            v[c] = best_p[c] - P[0, c]
        n2 = _orthogonalize(v, basis, k)
        for c in range(_DIM):
            basis[k, c] = v[c] / n2
    return True


@njit(cache=True)
def _start(W, starts, linf, scale, P, V, Nb, Nrm, Off, alive, centre, A, perm, x,  # type: ignore[no-untyped-def]
           given=False):
    """The first simplex of support points (P[0:7]) as seven facets, and its centre.

    Facet f omits vertex f; its neighbour across vertex position r is the facet omitting that
    vertex.  False when the set is too thin or a facet degenerate (status THIN).  With
    ``given`` the simplex is already in P[0:7] (:func:`_warm_simplex`).
    """
    if not given and not _first_simplex(W, starts, linf, P, 1e-8 * scale):
        return False
    for c in range(_DIM):
        centre[c] = 0.0
    for i in range(_DIM + 1):
        for c in range(_DIM):
            centre[c] += P[i, c]
    for c in range(_DIM):
        centre[c] /= _DIM + 1
    piv_tol = 1e-12 * scale
    for f in range(_DIM + 1):
        q = 0
        for v in range(_DIM + 1):
            if v != f:
                V[f, q] = v
                q += 1
        for r in range(_DIM):
            Nb[f, r] = V[f, r]
        b, ok = _plane(P, V[f], centre, Nrm[f], piv_tol, A, perm, x)
        if not ok:
            return False
        Off[f] = b
        alive[f] = True
    return True


@njit(cache=True)
def _warm_simplex(W, seq, P, thin_tol):  # type: ignore[no-untyped-def]
    """The rows ``W[seq[0:7]]`` as the first simplex (into P[0:7]); False when too thin.

    The test of :func:`_first_simplex`: each point farther than ``thin_tol`` from the affine
    span of those before it (Gram–Schmidt of ``P[k] − P[0]``).
    """
    basis = np.zeros((_DIM, _DIM))
    v = np.zeros(_DIM)
    for k in range(_DIM + 1):
        for c in range(_DIM):
            P[k, c] = W[seq[k], c]
    for k in range(1, _DIM + 1):
        for c in range(_DIM):
            v[c] = P[k, c] - P[0, c]
        n2 = _orthogonalize(v, basis, k - 1)
        if not n2 > thin_tol:
            return False
        for c in range(_DIM):
            basis[k - 1, c] = v[c] / n2
    return True


@njit(cache=True)
def _replay(W, seq, scale, tol, P, V, Nb, Nrm, Off, alive, vis, centre, A, perm, x, tmp, keys,  # type: ignore[no-untyped-def]
            kq, ks, newf):
    """The warm start of :func:`_epa_one`: the hull of the rows ``W[seq]`` (L1), in that order.

    ``seq`` is the order in which the expanding polytope of another wrench set with the same
    rows (the nominal grasp of a robust-quality batch: contact i, edge j) added its points
    (:func:`epa_vertices`).  The first seven make the first simplex, each later row beyond a
    facet of the hull so far (by more than ``0.5 tol``, as in :func:`_epa_one`) is added by
    the same beneath–beyond step, the others are skipped.  The hull Q so built lies in P (its
    points are rows of W): :func:`_epa_one` then goes on expanding and certifies as from a
    cold start, so ε does not depend on ``seq`` — only the number of rounds does (none when
    the perturbed grasp's nearest facet is already one of Q's).  Returns (points, facets), or
    (−1, −1) when the rows are too thin, an index is not a row of W or a step fails (then the
    caller starts cold).
    """
    for j in range(seq.shape[0]):
        if seq[j] < 0 or seq[j] >= W.shape[0]:
            return -1, -1
    if not _warm_simplex(W, seq, P, 1e-8 * scale):
        return -1, -1
    starts = np.zeros(2, dtype=np.int64)
    if not _start(W, starts, False, scale, P, V, Nb, Nrm, Off, alive, centre, A, perm, x, True):
        return -1, -1
    piv_tol = 1e-12 * scale
    npts = _DIM + 1
    nf = _DIM + 1
    for j in range(_DIM + 1, seq.shape[0]):
        if npts == _MAX_POINTS:
            break
        seen = False
        for f in range(nf):
            if alive[f]:
                d = -Off[f]
                for c in range(_DIM):
                    d += Nrm[f, c] * W[seq[j], c]
                vis[f] = d > 0.5 * tol
                seen = seen or vis[f]
            else:
                vis[f] = False
        if not seen:
            continue
        for c in range(_DIM):
            P[npts, c] = W[seq[j], c]
        npts += 1
        nf, st = _cone_horizon(P, npts - 1, vis, V, Nb, Nrm, Off, alive, nf, centre, piv_tol, A,
                               perm, x, tmp, keys, kq, ks, newf, True)
        if st != OK:
            return -1, -1
    return npts, nf


@njit(cache=True)
def _cone_horizon(P, k, vis, V, Nb, Nrm, Off, alive, nf, centre, piv_tol, A, perm, x, tmp,  # type: ignore[no-untyped-def]
                  keys, kq, ks, newf, pencil):
    """Beneath–beyond: the facets that see point ``P[k]`` (``vis``) become the horizon's cone.

    Each horizon ridge (a visible facet's ridge to a facet that does not see the point) and the
    point make a new facet, linked across the ridge; the new facets are linked to each other
    across their ridges through the point.  Returns (the new number of facets, status): OK, or
    CAPACITY, OPEN_HORIZON, DEGENERATE_FACET (the facet arrays are then not a closed hull).

    A new facet's plane is that through its six vertices (:func:`_plane`), or with ``pencil``
    the member of the pencil of the two planes through its ridge that passes through the point:
    ``n ∝ −d_g n_f + d_f n_g`` (``d = n·p − offset``; both planes hold the ridge, ``d_f > 0 ≥
    d_g`` up to tol, so the combination is outward) — 30 flops instead of an elimination, its
    rounding inherited from the two planes (:func:`_epa_one` and :func:`_full_hull_one`
    recompute the planes their answers rest on).
    """
    nnew = 0
    for f in range(nf):
        if not vis[f]:
            continue
        for r in range(_DIM):
            g = Nb[f, r]
            if vis[g]:
                continue
            if nf + nnew >= V.shape[0]:
                return nf, CAPACITY
            q = nf + nnew
            for c in range(_DIM):
                V[q, c] = V[f, c]
            V[q, r] = k
            Nb[q, r] = g
            found = False
            for r2 in range(_DIM):
                if Nb[g, r2] == f:
                    Nb[g, r2] = q
                    found = True
                    break
            if not found:
                return nf, OPEN_HORIZON
            if pencil:
                df = -Off[f]
                dg = -Off[g]
                for c in range(_DIM):
                    df += Nrm[f, c] * P[k, c]
                    dg += Nrm[g, c] * P[k, c]
                nrm = 0.0
                for c in range(_DIM):
                    x[c] = -dg * Nrm[f, c] + df * Nrm[g, c]
                    nrm += x[c] * x[c]
                nrm = np.sqrt(nrm)
                if nrm <= piv_tol:
                    return nf, DEGENERATE_FACET
                for c in range(_DIM):
                    Nrm[q, c] = x[c] / nrm
                b = (-dg * Off[f] + df * Off[g]) / nrm
            else:
                b, ok = _plane(P, V[q], centre, Nrm[q], piv_tol, A, perm, x)
                if not ok:
                    return nf, DEGENERATE_FACET
            Off[q] = b
            alive[q] = True
            vis[q] = False
            newf[nnew] = r  # position of the new vertex in facet q
            nnew += 1
    # link the new facets to each other across their ridges through the new point: the
    # ridge opposite position s (s ≠ the new vertex's) is keyed by its other four vertices,
    # and the two facets with a key are matched in an open-addressing table (in keys/kq/ks:
    # −1 empty, −2 matched; a key left unmatched, or met a third time, is an open horizon)
    size = 16
    while size < 2 * nnew * (_DIM - 1):
        size *= 2
    if size > keys.shape[0]:
        return nf, CAPACITY
    mask = size - 1
    for j in range(size):
        keys[j] = -1
    for t in range(nnew):
        q = nf + t
        for s in range(_DIM):
            if s == newf[t]:
                continue
            j = 0
            for c in range(_DIM):
                if c != s and c != newf[t]:
                    tmp[j] = V[q, c]
                    j += 1
            for a1 in range(1, _DIM - 2):  # insertion sort (ndarray.sort costs ~1 µs)
                x1 = tmp[a1]
                a2 = a1 - 1
                while a2 >= 0 and tmp[a2] > x1:
                    tmp[a2 + 1] = tmp[a2]
                    a2 -= 1
                tmp[a2 + 1] = x1
            key = 0
            for j in range(_DIM - 2):
                key = key * 65536 + tmp[j]
            h = (key ^ (key >> 21) ^ (key >> 42)) & mask
            while True:
                if keys[h] == -1:
                    keys[h] = key
                    kq[h] = q
                    ks[h] = s
                    break
                if keys[h] == key:
                    Nb[kq[h], ks[h]] = q
                    Nb[q, s] = kq[h]
                    keys[h] = -2
                    break
                h = (h + 1) & mask
    for j in range(size):
        if keys[j] >= 0:
            return nf, OPEN_HORIZON
    for f in range(nf):
        if vis[f]:
            alive[f] = False
    nf += nnew
    return nf, OK


@njit(cache=True)
def _epa_one(W, starts, linf, rel_tol, direction, ray, want_ray, P, V, Nb, Nrm, Off, alive,  # type: ignore[no-untyped-def]
             vis, keys, kq, ks, newf, seq):
    """(b, status, points of Q, t, facets made) for one wrench set; the facet normal into direction.

    ``seq (k,)`` int: row indices to start from (:func:`_replay`, L1 with k ≥ 7), else empty
    (the first simplex of :func:`_first_simplex`).

    With ``want_ray`` and a certified b > 0, the expansion goes on along the ray ``t · ray``
    from the origin (inside Q): each round takes the facet of Q the ray leaves through, until
    the support function in its direction equals its offset; then ``t`` is where the ray
    leaves P, within a relative ``tol / b`` (inf when the ray leaves through no facet, −1 when
    this second phase failed; ε stays certified).  P … newf are work arrays (their contents on
    entry do not matter).
    """
    scale = 0.0
    for i in range(W.shape[0]):
        for c in range(_DIM):
            scale = max(scale, abs(W[i, c]))
    if linf:
        scale *= starts.shape[0] - 1
    tol = rel_tol * scale
    npts = _DIM + 1
    centre = np.zeros(_DIM)
    piv_tol = 1e-12 * scale
    A = np.empty((_DIM - 1, _DIM))
    perm = np.empty(_DIM, dtype=np.int64)
    x = np.empty(_DIM)
    tmp = np.zeros(_DIM - 2, dtype=np.int64)
    nf = -1
    if seq.shape[0] > _DIM and not linf:
        npts, nf = _replay(W, seq, scale, tol, P, V, Nb, Nrm, Off, alive, vis, centre, A, perm,
                           x, tmp, keys, kq, ks, newf)
    if nf < 0:
        npts = _DIM + 1
        if not _start(W, starts, linf, scale, P, V, Nb, Nrm, Off, alive, centre, A, perm, x):
            return 0.0, THIN, npts, -1.0, nf
        nf = _DIM + 1
    p = np.zeros(_DIM)
    nrm6 = np.empty(_DIM)
    phase = 0  # 0: the nearest facet; 1: the facet the ray leaves through
    eps = 0.0
    bmin = 0.0
    t_ray = -1.0
    for _ in range(_MAX_ROUNDS):
        fmin = -1
        if phase == 0:
            bmin = np.inf
            for f in range(nf):
                if alive[f] and Off[f] < bmin:
                    bmin = Off[f]
                    fmin = f
        else:
            t_ray = np.inf
            for f in range(nf):
                if alive[f]:
                    sr = 0.0
                    for c in range(_DIM):
                        sr += Nrm[f, c] * ray[c]
                    if sr > 0.0 and Off[f] < t_ray * sr:
                        t_ray = Off[f] / sr
                        fmin = f
            if fmin < 0:
                return eps, OK, npts, np.inf, nf
            bmin = Off[fmin]
        h = _support(W, starts, linf, Nrm[fmin], p)
        if h - bmin <= tol:
            # certify: Q's facets are convex (every point of Q on the inner side)
            for f in range(nf):
                if alive[f]:
                    for i in range(npts):
                        d = -Off[f]
                        for c in range(_DIM):
                            d += Nrm[f, c] * P[i, c]
                        if d > 100.0 * tol:
                            return (bmin, NOT_CONVEX, npts, -1.0, nf) if phase == 0 else (
                                eps, OK, npts, -1.0, nf)
            if phase == 1:
                return eps, OK, npts, t_ray, nf
            # ε from the planes through the vertices of the facets that can hold the smallest
            # offset (the pencil planes are within rounding of those, far below _PENCIL_RTOL)
            low = bmin + _PENCIL_RTOL * scale
            bmin = np.inf
            for f in range(nf):
                if alive[f] and Off[f] <= low:
                    b, ok = _plane(P, V[f], centre, nrm6, piv_tol, A, perm, x)
                    if not ok:
                        return 0.0, DEGENERATE_FACET, npts, -1.0, nf
                    if b < bmin:
                        bmin = b
                        for c in range(_DIM):
                            direction[c] = nrm6[c]
            eps = bmin
            if not want_ray or bmin <= tol:
                return bmin, OK, npts, -1.0, nf
            phase = 1
            continue
        if phase == 1:  # a failure below leaves ε certified
            bmin = eps
        if npts == _MAX_POINTS:
            return bmin, CAPACITY if phase == 0 else OK, npts, -1.0, nf
        k = npts
        for c in range(_DIM):
            P[k, c] = p[c]
        npts += 1
        for f in range(nf):
            if alive[f]:
                d = -Off[f]
                for c in range(_DIM):
                    d += Nrm[f, c] * p[c]
                vis[f] = d > 0.5 * tol
            else:
                vis[f] = False
        if not vis[fmin]:
            return bmin, NO_PROGRESS if phase == 0 else OK, npts, -1.0, nf
        nf, st = _cone_horizon(P, k, vis, V, Nb, Nrm, Off, alive, nf, centre, piv_tol, A, perm,
                               x, tmp, keys, kq, ks, newf, True)
        if st != OK:
            return bmin, st if phase == 0 else OK, npts, -1.0, nf
    return bmin, NO_PROGRESS if phase == 0 else OK, npts, -1.0, nf


@njit(cache=True)
def _work_arrays(nf):  # type: ignore[no-untyped-def]
    """The hull's work arrays for ``nf`` facets, made once per batch.

    Points, facets' vertices, neighbours, normals, offsets, live and visible flags, the ridge
    table (keys, facet, position) and the new facets' positions.
    """
    return (np.zeros((_MAX_POINTS, _DIM)), np.zeros((nf, _DIM), dtype=np.int64),
            np.zeros((nf, _DIM), dtype=np.int64), np.zeros((nf, _DIM)), np.zeros(nf),
            np.zeros(nf, dtype=np.bool_), np.zeros(nf, dtype=np.bool_),
            np.zeros(nf * _DIM, dtype=np.int64), np.zeros(nf * _DIM, dtype=np.int64),
            np.zeros(nf * _DIM, dtype=np.int64), np.zeros(nf, dtype=np.int64))


@njit(cache=True)
def epa_batch(W, starts, linf, rel_tol, ray, want_ray, eps, direction, status, n_points,  # type: ignore[no-untyped-def]
              t_ray, seq, whole_below, whole):
    """:func:`_epa_one` over ``W (B, n, 6)`` (rows of contact i at ``starts[i]:starts[i+1]``).

    ``ray (B, 6)`` (read when ``want_ray``); ``seq (k,)`` int: every set's warm start
    (:func:`_replay`; empty: none).  Writes ``eps (B,)``, ``direction (B, 6)``,
    ``status (B,)``, ``n_points (B,)`` and ``t_ray (B,)``.  A set whose hull Q needs more than
    _MAX_FACETS facets is expanded again from the start with _MAX_FACETS_RETRY.

    ``whole (B,)`` int: −1, or (L1) where the certified b is ≤ ``whole_below`` the status of
    the whole hull (:func:`_full_hull_one`) grown on from Q; when that is OK, ``eps`` and
    ``direction`` are the whole hull's (its smallest facet offset, of any sign).
    """
    P, V, Nb, Nrm, Off, alive, vis, keys, kq, ks, newf = _work_arrays(_MAX_FACETS)
    big = _work_arrays(1)
    for b in range(W.shape[0]):
        e, s, n, t, nf = _epa_one(W[b], starts, linf, rel_tol, direction[b], ray[b], want_ray, P,
                                  V, Nb, Nrm, Off, alive, vis, keys, kq, ks, newf, seq)
        whole[b] = -1
        if s == CAPACITY and n < _MAX_POINTS:
            if big[1].shape[0] == 1:
                big = _work_arrays(_MAX_FACETS_RETRY)
            e, s, n, t, nf = _epa_one(W[b], starts, linf, rel_tol, direction[b], ray[b],
                                      want_ray, big[0], big[1], big[2], big[3], big[4], big[5],
                                      big[6], big[7], big[8], big[9], big[10], seq)
        elif s == OK and e <= whole_below and not linf:
            e2, s2 = _full_hull_one(W[b], rel_tol, direction[b], P, V, Nb, Nrm, Off, alive, vis,
                                    keys, kq, ks, newf, n, nf)
            whole[b] = s2
            if s2 == OK:
                e = e2
        t_ray[b] = t
        eps[b] = e
        status[b] = s
        n_points[b] = n


@njit(cache=True)
def epa_vertices(W, starts, rel_tol):  # type: ignore[no-untyped-def]
    """A warm start (:func:`_replay`) for perturbed copies of the wrench set ``W (n, 6)`` (L1).

    The rows of W its expanding polytope took as first simplex, then those of the points it
    added later that lie on its nearest facet's plane (within ``1e-9`` of the wrenches' size),
    in the order added; empty when its ε is not certified.  (Replaying every point added is
    slower under uncertainties of a few degrees: the copies' hulls need others.)
    """
    P, V, Nb, Nrm, Off, alive, vis, keys, kq, ks, newf = _work_arrays(_MAX_FACETS)
    none = np.zeros(0, dtype=np.int64)
    d = np.zeros(_DIM)
    e, s, n, _, _ = _epa_one(W, starts, False, rel_tol, d, np.zeros(_DIM), False, P, V, Nb, Nrm,
                             Off, alive, vis, keys, kq, ks, newf, none)
    if s != OK:
        return none
    scale = 0.0
    for i in range(W.shape[0]):
        for c in range(_DIM):
            scale = max(scale, abs(W[i, c]))
    seq = np.empty(n, dtype=np.int64)
    m = 0
    for k in range(n):
        h = 0.0
        for c in range(_DIM):
            h += d[c] * P[k, c]
        if k > _DIM and abs(h - e) > 1e-9 * scale:
            continue
        seq[m] = -1
        for i in range(W.shape[0]):
            same = True
            for c in range(_DIM):
                same = same and W[i, c] == P[k, c]
            if same:
                seq[m] = i
                break
        if seq[m] < 0:
            return none
        m += 1
    return seq[:m]


@njit(cache=True)
def _beyond(w, Nrm, Off, alive, f0, f1, tol):  # type: ignore[no-untyped-def]
    """The live facet among ``f0 … f1 − 1`` that ``w`` is farthest beyond (> 0.5 tol), or −1."""
    best = 0.5 * tol
    fb = -1
    for f in range(f0, f1):
        if alive[f]:
            d = -Off[f]
            for c in range(_DIM):
                d += Nrm[f, c] * w[c]
            if d > best:
                best = d
                fb = f
    return fb


@njit(cache=True)
def _full_hull_one(W, rel_tol, direction, P, V, Nb, Nrm, Off, alive, vis, keys, kq, ks, newf,  # type: ignore[no-untyped-def]
                   npts0=0, nf0=0):
    """(ε, status) of conv(rows of ``W (n, 6)``): the smallest facet offset of the whole hull.

    With ``nf0 > 0`` the hull grows on from the one in the work arrays (``npts0`` points, all
    rows of W, ``nf0`` facets made: the expanding polytope of :func:`_epa_one` on W, whose
    centre is that of its first simplex) instead of a first simplex: the same hull, fewer rows
    to add.

    The whole hull by beneath–beyond (every row in turn, after the first simplex), so that ε is
    the smallest offset over *all* its facets — what Qhull's facet list gives the reference,
    also when the origin is outside (ε < 0: the largest facet violation), where the nearest
    facets of a partial hull say nothing.  A row within ``0.5 tol`` of every plane it is beyond
    is not added (it moves no facet by more than that).  The answer is certified as
    :func:`_epa_one`'s is: every row of W on the inner side of every facet (within 100 tol).
    The normal of the facet with the smallest offset goes to ``direction``.
    """
    scale = 0.0
    for i in range(W.shape[0]):
        for c in range(_DIM):
            scale = max(scale, abs(W[i, c]))
    tol = rel_tol * scale
    starts = np.zeros(2, dtype=np.int64)
    starts[1] = W.shape[0]
    npts = _DIM + 1
    centre = np.zeros(_DIM)
    piv_tol = 1e-12 * scale
    A = np.empty((_DIM - 1, _DIM))
    perm = np.empty(_DIM, dtype=np.int64)
    x = np.empty(_DIM)
    if nf0 > 0:
        npts = npts0
        nf = nf0
        for i in range(_DIM + 1):
            for c in range(_DIM):
                centre[c] += P[i, c]
        for c in range(_DIM):
            centre[c] /= _DIM + 1
    else:
        if not _start(W, starts, False, scale, P, V, Nb, Nrm, Off, alive, centre, A, perm, x):
            return 0.0, THIN
        nf = _DIM + 1
    for f in range(nf):
        vis[f] = False  # (no visible flag left from an earlier set)
    tmp = np.zeros(_DIM - 2, dtype=np.int64)
    tmp6 = np.empty(_DIM)
    n = W.shape[0]
    owner = np.empty(n, dtype=np.int64)  # a facet the row is beyond (Quickhull's outside sets)
    for i in range(n):
        owner[i] = _beyond(W[i], Nrm, Off, alive, 0, nf, tol)
    stack = np.empty(_MAX_FACETS, dtype=np.int64)
    seen = np.full(_MAX_FACETS, -1, dtype=np.int64)
    for _ in range(n):
        # Quickhull's order: the row farthest beyond its facet next (fewer facets made on the way)
        i = -1
        far = 0.0
        for j in range(n):
            if owner[j] >= 0:
                d = -Off[owner[j]]
                for c in range(_DIM):
                    d += Nrm[owner[j], c] * W[j, c]
                if d > far:
                    far = d
                    i = j
        if i < 0:
            break
        # the facets the row is beyond form a connected patch around its owner: walk it
        ns, nvis = 1, 0
        stack[0] = owner[i]
        seen[owner[i]] = i
        vis[owner[i]] = True
        while ns:
            ns -= 1
            f = stack[ns]
            newf[nvis] = f
            nvis += 1
            for r in range(_DIM):
                g = Nb[f, r]
                if seen[g] == i:
                    continue
                seen[g] = i
                d = -Off[g]
                for c in range(_DIM):
                    d += Nrm[g, c] * W[i, c]
                if d > 0.5 * tol:
                    vis[g] = True
                    stack[ns] = g
                    ns += 1
        if npts == _MAX_POINTS:
            return 0.0, CAPACITY
        for c in range(_DIM):
            P[npts, c] = W[i, c]
        npts += 1
        for t in range(nvis):
            stack[t] = newf[t]  # the visible facets (newf is _cone_horizon's work array)
        nf0 = nf
        nf, st = _cone_horizon(P, npts - 1, vis, V, Nb, Nrm, Off, alive, nf, centre, piv_tol, A,
                               perm, x, tmp, keys, kq, ks, newf, True)
        if st != OK:
            return 0.0, st
        for t in range(nvis):
            vis[stack[t]] = False
        owner[i] = -1
        for j in range(n):
            if owner[j] >= 0 and not alive[owner[j]]:
                owner[j] = _beyond(W[j], Nrm, Off, alive, nf0, nf, tol)
    best = np.inf
    fmin = -1
    for f in range(nf):
        if alive[f]:
            for i in range(W.shape[0]):
                d = -Off[f]
                for c in range(_DIM):
                    d += Nrm[f, c] * W[i, c]
                if d > 100.0 * tol:
                    return 0.0, NOT_CONVEX
            if Off[f] < best:
                best = Off[f]
    # ε from the planes through the vertices of the facets that can hold the smallest offset
    # (the pencil planes are within rounding of those, far below _PENCIL_RTOL)
    low = best + _PENCIL_RTOL * scale
    best = np.inf
    fmin = -1
    for f in range(nf):
        if alive[f] and Off[f] <= low:
            b, ok = _plane(P, V[f], centre, x, piv_tol, A, perm, tmp6)
            if not ok:
                return 0.0, DEGENERATE_FACET
            if b < best:
                best = b
                fmin = f
                for c in range(_DIM):
                    direction[c] = x[c]
    if fmin < 0:
        return 0.0, NOT_CONVEX
    return best, OK


def full_hull_batch(W, rel_tol, eps, direction, status):  # type: ignore[no-untyped-def]
    """:func:`_full_hull_one` over ``W (B, n, 6)``.

    Writes ``eps (B,)``, ``direction (B, 6)`` and ``status (B,)``.
    """
    P, V, Nb, Nrm, Off, alive, vis, keys, kq, ks, newf = _work_arrays(_MAX_FACETS)
    for b in range(W.shape[0]):
        e, s = _full_hull_one(W[b], rel_tol, direction[b], P, V, Nb, Nrm, Off, alive, vis, keys,
                              kq, ks, newf)
        eps[b] = e
        status[b] = s
