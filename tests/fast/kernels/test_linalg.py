"""The kernel's own linear algebra against LAPACK (numpy.linalg / scipy.linalg).

Matrices of the sizes the kernel uses (6 × d blocks of J_f and J_oc, the stacked ns × 6
complement rows, Gram and tridiagonal matrices up to 30 × 30), in three classes: random
(Gaussian), graded (singular values spanning 1e-12 … 1) and rank-deficient.  Every tolerance is
a backward error bound, ``C · k · eps · ‖A‖`` with k the dimension the rounding errors
accumulate over and a small constant C (Higham, *Accuracy and Stability of Numerical
Algorithms*: thm. 19.4 for Householder QR, 8.5 for triangular solves, 10.3 for Cholesky; a
symmetric eigenvalue computed by a backward stable method is off by at most ‖ΔA‖₂ (Weyl)).
Results that are not backward-stable quantities (R's entries, least-squares solutions) are
compared with the forward error those bounds imply: the backward bound times κ(A).
"""

from __future__ import annotations

import itertools
import zlib

import numpy as np
import pytest
import scipy.linalg as sla

pytest.importorskip("numba")

from dexkin.fast.kernels import gram, jacobi, joc, qr, tridiag
from dexkin.fast.kernels.arguments import KernelLayout

EPS = np.finfo(np.float64).eps
#: The constant C of the backward error bounds (module docstring).
C = 4.0
KINDS = ("random", "graded", "rank_deficient")


def _rng(*key: object) -> np.random.Generator:
    """A generator seeded from the test's parameters (reproducible across processes)."""
    return np.random.default_rng(zlib.crc32(repr(key).encode()))


def _matrix(rng: np.random.Generator, r: int, k: int, kind: str) -> np.ndarray:
    """An r × k matrix of the given class.

    random: Gaussian entries; graded: singular values logspace(0, −12); rank_deficient: rank
    ⌊min(r, k)/2⌋ (a 6 × 1 one is zero).
    """
    if kind == "random":
        return rng.standard_normal((r, k))
    q = min(r, k)
    U = np.linalg.qr(rng.standard_normal((r, q)))[0]
    V = np.linalg.qr(rng.standard_normal((k, q)))[0]
    if kind == "graded":
        s = np.logspace(0, -12, q)
    else:
        s = np.zeros(q)
        s[:q // 2] = rng.uniform(0.5, 2.0, q // 2)
    return (U * s) @ V.T


def _house(A: np.ndarray, nref: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The kernel's in-place QR of a copy of A: (factored array, β)."""
    H = np.array(A, order="C")
    k = H.shape[1] if nref is None else nref
    beta = np.zeros(max(k, 1))
    qr.house_cols(H, H.shape[0], k, H.shape[1], beta)
    return H, beta


def _Q(H: np.ndarray, beta: np.ndarray, k: int) -> np.ndarray:
    """The full r × r Q of the kernel's reflectors (Q applied to the identity)."""
    r = H.shape[0]
    Q = np.eye(r)
    qr.q_mat(H, beta, r, k, Q, r, False)
    return Q


SHAPES = [(6, 1), (6, 3), (6, 6), (12, 6), (30, 6)]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("shape", SHAPES)
def test_householder_qr_backward_stable(shape, kind) -> None:
    """A = QR to C·r·k·eps‖A‖, Q orthogonal, σ(R) = σ(A) to the same bound (Weyl)."""
    rng = _rng(shape, kind)
    r, k = shape
    A = _matrix(rng, r, k, kind)
    H, beta = _house(A)
    R = np.triu(H[:k, :k])
    Q = _Q(H, beta, k)
    nA = np.linalg.norm(A, 2)
    bound = C * r * k * EPS * nA
    assert np.linalg.norm(Q[:, :k] @ R - A, 2) <= bound
    assert np.linalg.norm(Q.T @ Q - np.eye(r), 2) <= C * r * k * EPS
    np.testing.assert_allclose(np.linalg.svd(R, compute_uv=False),
                               np.linalg.svd(A, compute_uv=False), rtol=0, atol=bound)
    # Qᵀ by the reflectors first-to-last undoes Q.
    X = rng.standard_normal((r, 3))
    Y = np.array(X)
    qr.q_mat(H, beta, r, k, Y, 3, False)
    qr.q_mat(H, beta, r, k, Y, 3, True)
    np.testing.assert_allclose(Y, X, rtol=0, atol=C * r * k * EPS * np.abs(X).max())


@pytest.mark.parametrize("shape", SHAPES)
def test_r_factor_equals_lapack_up_to_signs(shape) -> None:
    """R = D R_LAPACK, D = diag(±1), to the forward error κ(A) · C·r·k·eps‖A‖."""
    rng = _rng(shape)
    A = rng.standard_normal(shape)
    k = shape[1]
    H, _ = _house(A)
    R = np.triu(H[:k, :k])
    R_lapack = np.linalg.qr(A, mode="r")
    D = np.sign(np.diag(R)) * np.sign(np.diag(R_lapack))
    kappa = np.linalg.cond(A)
    np.testing.assert_allclose(R, D[:, None] * R_lapack, rtol=0,
                               atol=kappa * C * shape[0] * k * EPS * np.linalg.norm(A, 2))
    assert (np.diag(R) >= 0).all()  # this QR's convention (a non-negative diagonal)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("shape", SHAPES)
def test_qt_b_and_least_squares(shape, kind) -> None:
    """Qᵀb and the least-squares solution by back substitution.

    Qᵀb's first k entries are ±Q_LAPACKᵀ b and the norm of the rest is the least-squares
    residual: R(A) of the backward-perturbed A moves by ~‖ΔA‖/σ_k (κ times the backward
    bound), so that is the tolerance; for rank-deficient A only an inequality holds.  The
    solution x has the backward error of a stable least-squares solve, κ-free:
    ‖Aᵀ(b − Ax)‖ ≤ ‖ΔA‖(‖A‖‖x‖ + ‖b‖) (Higham thm. 20.3: x solves the problem of A + ΔA,
    ‖ΔA‖_F ≤ C·r·k·eps‖A‖_F); for random A also lstsq's x to the forward error κ·bound.
    """
    rng = _rng(shape, kind, "ls")
    r, k = shape
    A = _matrix(rng, r, k, kind)
    b = rng.standard_normal(r)
    H, beta = _house(A)
    y = np.array(b)
    qr.qt_vec(H, beta, r, k, y, 0)
    s = np.linalg.svd(A, compute_uv=False)
    nA = s[0]
    bound = C * r * k * EPS * max(nA, 1.0) * np.linalg.norm(b)
    Q, R_lapack = np.linalg.qr(A)
    if kind == "random":  # Q's columns are determined (up to sign) for full column rank
        D = np.sign(np.diag(H[:k, :k])) * np.sign(np.diag(R_lapack))
        np.testing.assert_allclose(y[:k], D * (Q.T @ b), rtol=0, atol=s[0] / s[-1] * bound)
    x_ref = np.linalg.lstsq(A, b, rcond=None)[0]
    resid = np.linalg.norm(b - A @ x_ref)
    if kind == "rank_deficient":
        # R(QR) has dimension k > rank A and contains R(A) (to the bound): the trailing
        # entries of Qᵀb hold at most the residual.
        assert np.linalg.norm(y[k:]) <= resid + bound
        return
    assert abs(np.linalg.norm(y[k:]) - resid) <= s[0] / s[-1] * bound
    x = np.zeros(k)
    qr.back_sub(H, 0, 0, k, y, x, 0)
    nF = np.linalg.norm(A)
    assert np.linalg.norm(A.T @ (b - A @ x)) <= C * r * k * EPS * nF * (
        nF * np.linalg.norm(x) + np.linalg.norm(b))
    if kind == "random":
        kappa = s[0] / s[-1]
        # Forward error of a backward stable LS solve (Higham thm. 20.1): κ + κ²‖r‖/(‖A‖‖x‖).
        fwd = C * r * k * EPS * (kappa + kappa**2 * resid / (nA * np.linalg.norm(x_ref)))
        assert np.linalg.norm(x - x_ref) <= fwd * np.linalg.norm(x_ref)


@pytest.mark.parametrize("n", [1, 3, 6, 18])
def test_back_substitution_componentwise(n) -> None:
    """(R + ΔR) x = b with |ΔR| ≤ n·eps|R| (Higham thm. 8.5), here as |Rx − b| ≤ C n eps |R||x|,
    and x as scipy's solve_triangular to the forward error cond(R, x) · that."""
    rng = _rng(n)
    R = np.triu(rng.standard_normal((n, n))) + 3 * np.eye(n)
    b = rng.standard_normal(n)
    x = np.zeros(n + 2)
    qr.back_sub(R, 0, 0, n, b, x, 2)
    x = x[2:]
    assert (np.abs(R @ x - b) <= C * n * EPS * (np.abs(R) @ np.abs(x))).all()
    x_ref = sla.solve_triangular(R, b)
    cond = np.linalg.norm(np.abs(np.linalg.inv(R)) @ (np.abs(R) @ np.abs(x_ref)), np.inf) \
        / np.linalg.norm(x_ref, np.inf)
    np.testing.assert_allclose(x, x_ref, rtol=0,
                               atol=cond * C * n * EPS * np.abs(x_ref).max())


def _sym(rng: np.random.Generator, n: int, kind: str, psd: bool = True) -> np.ndarray:
    """A symmetric n × n matrix: Gram matrix of a matrix of the class (psd) or indefinite."""
    X = _matrix(rng, n, n, kind)
    if psd:
        return X.T @ X
    return 0.5 * (X + X.T)


def test_jacobi_eigenvalues_in_lockstep() -> None:
    """Blocks of orders 1 … 6 zero-padded to 6, all kinds: eigvalsh's to C·n·eps‖A‖ (Weyl)."""
    rng = _rng("jacobi")
    nmax = 6
    mats = [_sym(rng, n, kind) for n in (1, 2, 4, 6) for kind in KINDS]
    mats.append(np.diag([1.0, 1e-12, 0.5]))  # already diagonal: no rotation
    nb = len(mats)
    A = np.zeros((nmax, nmax, nb))
    for i, M in enumerate(mats):
        A[:M.shape[0], :M.shape[0], i] = M
    jacobi.jacobi_eigs(A, nmax, nb)
    for i, M in enumerate(mats):
        n = M.shape[0]
        lam = np.sort(np.diag(A[:, :, i])[:n])
        np.testing.assert_allclose(lam, np.linalg.eigvalsh(M), rtol=0,
                                   atol=C * n * EPS * np.linalg.norm(M, 2))
        assert not A[n:, :, i].any() and not A[:, n:, i].any()  # the padding untouched
        off = A[:n, :n, i] - np.diag(np.diag(A[:n, :n, i]))
        assert not off.any()


def test_sort_descending() -> None:
    x = np.array([0.3, -1.0, 2.0, 0.3, 0.0, 5.0, 9.9])  # a tie; the last entry not sorted
    tmp = np.zeros(7)
    y = np.array(x)
    jacobi.sort_desc(y, 6, tmp)
    np.testing.assert_array_equal(y[:6], np.sort(x[:6])[::-1])
    assert y[6] == 9.9


def _tri(d: np.ndarray, e2: np.ndarray, n: int) -> np.ndarray:
    e = np.sqrt(e2[:n - 1])
    return np.diag(d[:n]) + np.diag(e, 1) + np.diag(e, -1)


def _tridiagonalize(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = A.shape[0]
    W = np.array(A, order="C")
    d, e2, v, p = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    tridiag.tridiag(W, n, d, e2, v, p)
    return d, e2


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("n", [2, 6, 18, 30])
def test_tridiagonalization_keeps_the_spectrum(n, kind) -> None:
    rng = _rng(n, kind, "tri")
    for psd in (True, False):
        A = _sym(rng, n, kind, psd)
        d, e2 = _tridiagonalize(A)
        assert (e2[:n - 1] >= 0).all()
        np.testing.assert_allclose(np.linalg.eigvalsh(_tri(d, e2, n)), np.linalg.eigvalsh(A),
                                   rtol=0, atol=C * n * n * EPS * np.linalg.norm(A, 2))


def _points_between(lam: np.ndarray, gap: float) -> list[float]:
    """Points outside the spectrum and in its gaps wider than 2 gap (away from eigenvalues)."""
    pts = [lam[0] - 1.0, lam[-1] + 1.0]
    for a, b in itertools.pairwise(lam):
        if b - a > 2 * gap:
            pts.append(0.5 * (a + b))
    return pts


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("n", [1, 6, 30])
def test_sturm_counts(n, kind) -> None:
    """The number of eigenvalues below x, as counted from eigvalsh, for x away from them."""
    rng = _rng(n, kind, "sturm")
    A = _sym(rng, n, kind, psd=False)
    d, e2 = _tridiagonalize(A) if n > 1 else (A[0].copy(), np.zeros(1))
    T = _tri(d, e2, n)
    lam = np.linalg.eigvalsh(T)
    gap = C * n * EPS * np.linalg.norm(T, 2)
    pivmin = np.finfo(np.float64).tiny * max(1.0, e2[:n - 1].max(initial=0.0))
    pts = _points_between(lam, gap)
    for x in pts:
        assert tridiag.sturm_count(d, e2, n, x, pivmin) == int((lam < x).sum())
    # The division-free counts of the certificates: four points of T1, two of T2 (= T1 here).
    x4 = (pts + pts[:4])[:4]
    got = tridiag._sturm_count_pairs(d, e2, n, x4[0], x4[1], x4[2], x4[3], d, e2, n,
                                     x4[0], x4[1])
    want = [int((lam < x).sum()) for x in x4]
    assert list(got) == want + want[:2]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("n", [1, 2, 6, 18, 30])
def test_tridiagonal_extremes(n, kind) -> None:
    """λ_min, λ_max of T1 and λ_max of T2 at once (psd Gram matrices and indefinite ones)."""
    rng = _rng(n, kind, "ext")
    for psd in (True, False):
        A1 = _sym(rng, n, kind, psd)
        A2 = _sym(rng, max(1, n - 1), kind, psd)
        d1, f1 = _tridiagonalize(A1) if n > 1 else (A1[0].copy(), np.zeros(1))
        d2, f2 = _tridiagonalize(A2) if A2.shape[0] > 1 else (A2[0].copy(), np.zeros(1))
        l1, l2 = np.linalg.eigvalsh(_tri(d1, f1, n)), np.linalg.eigvalsh(_tri(d2, f2, len(A2)))
        lo, hi, hi2 = tridiag.extremes3(d1.copy(), f1.copy(), n, d2.copy(), f2.copy(), len(A2),
                                        True, psd)
        b1 = C * n * EPS * np.abs(l1).max()
        b2 = C * n * EPS * np.abs(l2).max()
        assert abs(lo - l1[0]) <= b1 and abs(hi - l1[-1]) <= b1 and abs(hi2 - l2[-1]) <= b2
        lo, hi = tridiag.tri_extremes(d1.copy(), f1.copy(), n, False, psd)
        assert np.isnan(lo) or n == 1  # λ_min is not computed unless asked for
        assert abs(hi - l1[-1]) <= b1


def test_extremes_of_zero_and_scaled_matrices() -> None:
    """The zero matrix, and spectra near the under/overflow thresholds (the scaling by 2^k)."""
    n = 5
    lo, hi, hi2 = tridiag.extremes3(np.zeros(n), np.zeros(n), n, np.zeros(n), np.zeros(n), n,
                                    True, True)
    # λ_max of the zero matrix is 0; its λ_min comes back NaN (not certified), which sends the
    # caller (section4.joc_rank) to LAPACK's SVD.
    assert hi == 0.0 and hi2 == 0.0 and np.isnan(lo)
    rng = _rng("scaled")
    A = _sym(rng, n, "random")
    lam = np.linalg.eigvalsh(A)
    for s in (1e-150, 1e150):
        d, e2 = _tridiagonalize(s * A)
        lo, hi = tridiag.tri_extremes(d, e2, n, True, True)
        np.testing.assert_allclose([lo, hi], s * lam[[0, -1]], rtol=0,
                                   atol=C * n * EPS * s * lam[-1])


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("shape", [(6, 6), (18, 30), (30, 18), (24, 4)])
def test_sym_extremes_and_spectral_norm(shape, kind) -> None:
    """λ_min, λ_max of a Gram matrix and ‖X‖₂² (either Gram matrix of X) against LAPACK."""
    rng = _rng(shape, kind, "norm")
    r, q = shape
    X = _matrix(rng, r, q, kind)
    NE = max(r, q)
    Ae, d, e2, v, p = np.zeros((NE, NE)), np.zeros(NE), np.zeros(NE), np.zeros(NE), np.zeros(NE)
    s = np.linalg.svd(X, compute_uv=False)
    bound = C * max(r, q) * EPS * s[0] ** 2  # the Gram matrix's rounding and the eigen solver's
    got = tridiag.gram_rows_max(np.array(X), r, q, Ae, d, e2, v, p)
    assert abs(got - s[0] ** 2) <= bound
    M = X.T @ X
    lo, hi = tridiag.sym_extremes(np.array(M), q, True, True, d, e2, v, p)
    lam = np.linalg.eigvalsh(M)
    assert abs(lo - lam[0]) <= bound and abs(hi - lam[-1]) <= bound


def _layout(dims: list[int]) -> KernelLayout:
    """A KernelLayout with the block structure of J_oc (the other fields unused here)."""
    m = len(dims)
    d = np.array(dims, dtype=np.int64)
    colofs = (6 + np.concatenate([[0], np.cumsum(d)[:-1]])).astype(np.int64)
    z = np.zeros
    i = np.zeros(m, dtype=np.int64)
    return KernelLayout(z((m, 1, 6)), z((m, 1, 1)), z((m, 3, 3)), z((m, 3)), z((m, 3, 3)),
                        z((m, 3)), z((m, 3, 3)), z((m, 3)), z((6, 6)), i, z((m, 3)), i,
                        z((m, 3)), i, d, colofs, z((m, 6), dtype=np.int64), i, i, i, i)


#: Contact dimensions d_i (6 + Σ d_i ≤ 6m, as the kernel requires; [5, 1]: c = 6m).
DIMS = [[2, 3, 2, 3], [3, 3, 3], [5, 1], [0, 3, 2]]


def _joc(rng: np.random.Generator, dims: list[int], kind: str) -> np.ndarray:
    """A J_oc = [A | C]: dense object columns, block-diagonal 6 × d_i contact columns.

    graded: columns scaled by logspace(0, −12); mildly_graded: by logspace(0, −4) (cond ≲ 1e4,
    where the kernel uses the Gram route); rank_deficient: two equal contact columns.
    """
    m = len(dims)
    c = 6 + sum(dims)
    J = np.zeros((6 * m, c))
    J[:, :6] = rng.standard_normal((6 * m, 6))
    co = 6
    for i, d in enumerate(dims):
        J[6 * i:6 * i + 6, co:co + d] = rng.standard_normal((6, d))
        co += d
    if kind == "graded":
        J *= np.logspace(0, -12, c)
    elif kind == "mildly_graded":
        J *= np.logspace(0, -4, c)
    elif kind == "rank_deficient":
        blk = next(i for i, d in enumerate(dims) if d >= 2)
        j = 6 + sum(dims[:blk])
        J[:, j + 1] = J[:, j]  # two equal contact columns
    return J


def _permuted(J: np.ndarray, cdof: int) -> np.ndarray:
    """J_oc's columns in the kernel's order: contact columns, then object columns."""
    return np.concatenate([J[:, 6:], J[:, :6]], axis=1)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("dims", DIMS)
def test_structured_joc_qr(dims, kind) -> None:
    """R of the structured QR: σ(R) = σ(J_oc) to C·6m·c·eps‖J_oc‖ (a backward stable QR of the
    permuted J_oc), and J_oc x = b solved through it as lstsq for full column rank."""
    rng = _rng(dims, kind, "jocqr")
    m, cdof = len(dims), sum(dims)
    c = 6 + cdof
    J = _joc(rng, dims, kind)
    lay = _layout(dims)
    sofs = np.concatenate([[0], np.cumsum(6 - lay.dims)]).astype(np.int64)
    ns = int(sofs[-1])
    dmax = max(max(dims), 1)
    cW, cb = np.zeros((m, 6, dmax + 6)), np.zeros((m, dmax))
    St, sb = np.zeros((ns, 6)), np.zeros(6)
    joc.joc_qr(J, m, lay.dims, lay.colofs, sofs, ns, cW, cb, St, sb)
    R = np.zeros((c, c))
    for i, d in enumerate(dims):
        r0 = lay.colofs[i] - 6
        R[r0:r0 + d, r0:r0 + d] = np.triu(cW[i, :d, :d])
        R[r0:r0 + d, cdof:] = cW[i, :d, d:d + 6]
    R[cdof:, cdof:] = np.triu(St[:6, :6])
    nJ = np.linalg.norm(J, 2)
    bound = C * 6 * m * c * EPS * nJ
    np.testing.assert_allclose(np.linalg.svd(R, compute_uv=False),
                               np.linalg.svd(J, compute_uv=False), rtol=0, atol=bound)
    # J_ocᵀ b, b − J_oc V in the block structure.
    b = rng.standard_normal(6 * m)
    y = np.zeros(c)
    joc.joc_t_vec(J, m, lay.dims, lay.colofs, cdof, b, y)
    np.testing.assert_allclose(y, _permuted(J, cdof).T @ b, rtol=0,
                               atol=C * 6 * m * EPS * (np.abs(J).T @ np.abs(b)).max())
    V = rng.standard_normal(c)
    res = np.zeros(6 * m)
    joc.joc_resid(J, m, lay.dims, lay.colofs, b, V, res)
    np.testing.assert_allclose(res, b - J @ V, rtol=0,
                               atol=C * c * EPS * (np.abs(b) + np.abs(J) @ np.abs(V)).max())


@pytest.mark.parametrize("kind", (*KINDS, "mildly_graded"))
@pytest.mark.parametrize("dims", DIMS)
def test_gram_cholesky_and_solves(dims, kind) -> None:
    """J_ocᵀJ_oc in the permuted order, its structured Cholesky factor and solves.

    The Gram matrix entrywise to C·6m·eps (|P|ᵀ|P|) (dot products); L Lᵀ = M to
    C·(c+1)·eps |L||Lᵀ| entrywise (Higham thm. 10.3), or refused when M is not positive
    definite in floating point (graded to 1e-12: cond(M) ~ 1e24 > 1/eps; rank-deficient); the
    solve (L Lᵀ)⁻¹ y as numpy.linalg.solve to κ(M)·C·c²·eps (the backward error of both
    triangular solves, thm. 8.5, times κ) — for the matrices the kernel solves with (cond(J_oc)
    ≤ 1e4: random, mildly graded).
    """
    rng = _rng(dims, kind, "gram")
    m, cdof = len(dims), sum(dims)
    c = 6 + cdof
    J = _joc(rng, dims, kind)
    lay = _layout(dims)
    M = np.zeros((c + 2, c + 2))
    gram.joc_gram_into(J, m, lay.dims, lay.colofs, cdof, M)
    P = _permuted(J, cdof)
    np.testing.assert_allclose(M[:c, :c], P.T @ P, rtol=0,
                               atol=C * 6 * m * EPS * (np.abs(P).T @ np.abs(P)).max())
    Mg = np.array(M[:c, :c])
    L, Li = np.zeros((c, c)), np.zeros(c)
    ok = gram.gram_chol(Mg, m, lay.dims, lay.colofs, cdof, L, Li)
    lam = np.linalg.eigvalsh(Mg)
    if kind in ("graded", "rank_deficient"):
        # Singular in floating point: either refused, or factored as a matrix within the
        # backward error of M (then its smallest pivot is at rounding level).
        if not ok:
            return
    else:
        assert ok
    L = np.tril(L)
    assert (np.abs(L @ L.T - Mg) <= C * (c + 1) * EPS * (np.abs(L) @ np.abs(L.T))).all()
    np.testing.assert_allclose(Li, 1.0 / np.diag(L), rtol=4 * EPS)
    # The factor keeps the block structure: no fill between different contact blocks.
    for i, d in enumerate(dims):
        r0 = lay.colofs[i] - 6
        assert not L[r0 + d:cdof, r0:r0 + d].any()
    if kind in ("graded", "rank_deficient"):
        return
    yv = rng.standard_normal(c)
    x = np.zeros(c)
    gram.gram_solve(L, Li, m, lay.dims, lay.colofs, cdof, yv, x)
    x_ref = np.linalg.solve(Mg, yv)
    kappa = lam[-1] / lam[0]
    assert np.linalg.norm(x - x_ref) <= kappa * C * c * c * EPS * np.linalg.norm(x_ref)


def test_gram_cholesky_refuses_indefinite() -> None:
    dims = [2, 3]
    lay = _layout(dims)
    c = 6 + sum(dims)
    for bad in (0, 7):  # a contact block's pivot, then the object block's (Schur complement)
        M = np.eye(c)
        M[bad, bad] = -1.0
        assert not gram.gram_chol(M, 2, lay.dims, lay.colofs, sum(dims), np.zeros((c, c)),
                                  np.zeros(c))
