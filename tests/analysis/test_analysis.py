"""Section 4 tests (manipulable, kinematically determined, bases) and the linear algebra."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.analysis import (
    GeneralizedBases,
    classify,
    core,
    generalized_bases,
    kinematically_determined,
    left_null_space,
    manipulability,
    manipulable,
    null_space,
    rank,
    svd_rank,
)
from dexkin.exceptions import ShapeError
from helpers import section3_grasp, three_joint_hand


def low_rank(rng, r, c, k):
    return rng.normal(size=(r, k)) @ rng.normal(size=(k, c))


def test_rank_and_tolerance() -> None:
    rng = np.random.default_rng(50)
    for k in range(5):
        A = low_rank(rng, 6, 5, k)
        assert rank(A) == np.linalg.matrix_rank(A) == k
    A = np.diag([1.0, 1e-6, 1e-12])
    assert rank(A) == 2
    assert rank(A, tol=1e-5) == 1
    r = svd_rank(A)
    assert np.allclose(r.singular_values, [1.0, 1e-6, 1e-12]) and r.tol == pytest.approx(1e-9)
    assert rank(1e-12 * np.eye(3)) == 0  # absolute floor: tiny matrices are not full rank
    batch = np.stack([low_rank(rng, 4, 4, k) for k in (1, 2, 3)])
    assert list(rank(batch)) == [1, 2, 3]


def test_subspaces() -> None:
    rng = np.random.default_rng(51)
    A = low_rank(rng, 6, 4, 2)
    N = null_space(A)
    L = left_null_space(A)
    assert N.shape == (4, 2) and np.allclose(A @ N, 0, atol=1e-12)
    assert L.shape == (6, 4) and np.allclose(L.T @ A, 0, atol=1e-12)
    assert np.allclose(N.T @ N, np.eye(2))
    with pytest.raises(ShapeError, match=r"must be a matrix"):
        rank(np.zeros(3))


def test_classification_matches_numpy_ranks() -> None:
    rng = np.random.default_rng(52)
    G = low_rank(rng, 6, 8, 5)
    Jh = low_rank(rng, 8, 7, 4)
    c = classify(G, Jh)
    rG, rJ = np.linalg.matrix_rank(G), np.linalg.matrix_rank(Jh)
    assert (c.rank_G, c.rank_J_h) == (rG, rJ)
    assert c.dim_null_G == 8 - rG and c.dim_null_G_T == 6 - rG
    assert c.dim_null_J_h == 7 - rJ and c.dim_null_J_h_T == 8 - rJ
    assert c.dim_hyperstatic == 8 - np.linalg.matrix_rank(np.vstack([G, Jh.T]))


def test_manipulability_measures() -> None:
    rng = np.random.default_rng(53)
    J = rng.normal(size=(3, 5))
    m = manipulability(J)
    assert np.isclose(m.volume, np.sqrt(np.linalg.det(J @ J.T)))
    s = np.linalg.svd(J, compute_uv=False)
    assert np.isclose(m.sigma_min, s[-1]) and np.isclose(m.isotropy, s[-1] / s[0])
    R = np.linalg.qr(rng.normal(size=(4, 4)))[0]
    assert np.isclose(manipulability(2 * R).isotropy, 1.0)


def test_section3_is_manipulable_and_determined() -> None:
    """Free fingertips: J_f = I₁₂ (the paper's sufficient condition for manipulability), and
    with pure rolling J_oc (12 × 10) has full column rank."""
    g, st = section3_grasp()
    kin = g.kinematics(st)
    assert np.array_equal(kin.J_f, np.eye(12))
    m = manipulable(kin.J_oc, kin.J_f)
    assert m.manipulable and m.residual == 0 and m.rank_J_f == 12
    d = kinematically_determined(kin.J_oc, kin.J_f)
    assert d.determined and d.rank_J_oc == 10 and d.columns == 10 and d.sigma_min > 0.5
    assert not d.any_theta_dot_feasible  # 12 fingertip twists, only 10 keep pure rolling


def test_section3_minimum_norm_fingertip_twists() -> None:
    """pinv(J_h) Gᵀ V_po for the object turning at unit rate about the line parallel to Z through
    (1, 0, 0): fingertip 1 still, fingertip 2 (0.8660, 1.4423, 0, 0, 0, 0.2885) in magnitude,
    the last two exactly 75/52 and 15/52 (docs/references.md §6)."""
    g, st = section3_grasp()
    kin = g.kinematics(st)
    w, q = np.array([0, 0, 1.0]), np.array([1.0, 0, 0])
    V_po = np.concatenate([-np.cross(w, q), w])  # g_po = I: body = spatial
    theta_dot = np.linalg.pinv(kin.J_h) @ kin.G.T @ V_po
    assert np.allclose(theta_dot[:6], 0, atol=1e-12)
    assert np.allclose(np.abs(theta_dot[6:]), [np.sqrt(3) / 2, 75 / 52, 0, 0, 0, 15 / 52],
                       atol=1e-12)


def test_underactuated_fingers_are_not_manipulable() -> None:
    """Two fingertips driven by 3 joints each cannot produce every Ṽ_oc: the residual says by
    how much; generalized_bases gives the feasible ones (eq. 17) and they are feasible."""
    g, st = three_joint_hand()
    kin = g.kinematics(st)
    m = manipulable(kin.J_oc, kin.J_f)
    assert not m.manipulable and m.residual > 0.1 and m.rank_J_f == 6
    b = generalized_bases(kin.J_oc, kin.J_f)
    U2 = left_null_space(kin.J_f)
    assert np.allclose(U2.T @ kin.J_oc @ b.J_ocg, 0, atol=1e-10)  # eq. (16)
    theta_dot = np.linalg.pinv(kin.J_f) @ kin.J_oc @ b.J_ocg  # eq. (20)
    assert np.allclose(kin.J_f @ theta_dot, kin.J_oc @ b.J_ocg, atol=1e-10)
    assert np.allclose(kin.J_oc @ b.J_ocgf, kin.J_f @ b.J_fgf, atol=1e-10)  # eq. (23)
    assert b.internal.shape == (6, 0)


def test_analysis_batches() -> None:
    rng = np.random.default_rng(54)
    Joc = rng.normal(size=(3, 12, 8))
    Jf = np.stack([low_rank(rng, 12, 9, k) for k in (9, 6, 3)])
    mb = manipulable(Joc, Jf)
    db = kinematically_determined(Joc, Jf)
    for i in range(3):
        ms = manipulable(Joc[i], Jf[i])
        ds = kinematically_determined(Joc[i], Jf[i])
        assert mb.manipulable[i] == ms.manipulable and np.isclose(mb.residual[i], ms.residual)
        assert db.rank_J_oc[i] == ds.rank_J_oc
    # A batch of bases (sizes differ between items) is padded with zero columns to one width;
    # the public generalized_bases takes one state (one return type, no list).
    bases = core.generalized_bases(Joc, Jf, None)
    for field in GeneralizedBases._fields:
        padded = getattr(bases, field)
        assert padded.shape[0] == 3
        for i in range(3):
            one = getattr(generalized_bases(Joc[i], Jf[i]), field)
            k = one.shape[1]
            assert np.array_equal(padded[i, :, :k], one) and not np.any(padded[i, :, k:])
        assert padded.shape[2] == max(getattr(generalized_bases(a, b), field).shape[1]
                                      for a, b in zip(Joc, Jf, strict=True))
    with pytest.raises(ShapeError, match="takes the matrices of one state"):
        generalized_bases(Joc, Jf)
    with pytest.raises(ShapeError, match="same number of rows"):
        manipulable(np.zeros((12, 8)), np.zeros((6, 3)))
