"""dexkin.analysis.core and .factored: the one section 4 implementation and its two routes.

Checked against independent computations (NumPy's pinv / lstsq / SVD / norm), the two routes
against each other (equal to rounding), the block-diagonal shortcut against the whole-matrix SVD,
and the padded bases against the one-state bases.
"""

from __future__ import annotations

import typing

import numpy as np
import pytest

from dexkin.analysis import core, solve_inverse
from dexkin.analysis.controllability import System, controllability, input_fields
from dexkin.analysis.factored import Blocks, Factored, Route, spectral_norm, svd_factor
from dexkin.analysis.linalg import basis, padded_bases
from dexkin.exceptions import ArgumentError, ShapeError
from helpers import section3_grasp

ROUTES: tuple[Route, ...] = ("reference", "lean")


def _close(a, b, rtol: float = 1e-10) -> None:
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape
    scale = max(1.0, float(np.max(np.abs(b)))) if b.size else 1.0
    np.testing.assert_allclose(a, b, rtol=0, atol=rtol * scale)


def _low_rank(rng, shape, k):
    *batch, r, c = shape
    return rng.normal(size=(*batch, r, k)) @ rng.normal(size=(*batch, k, c))


def _block_diagonal(rng, batch, m, nf, ranks=None):
    """J_f (batch, 6m, m·nf) with contact k's rows in columns k·nf … k·nf+nf−1."""
    J = np.zeros(batch + (6 * m, m * nf))
    for k in range(m):
        blk = rng.normal(size=batch + (6, nf))
        if ranks is not None and ranks[k] < nf:
            blk = _low_rank(rng, batch + (6, nf), ranks[k])
        J[..., 6 * k:6 * k + 6, k * nf:(k + 1) * nf] = blk
    return J


# ---------------------------------------------------------------------------- Factored
@pytest.mark.parametrize("route", ROUTES)
@pytest.mark.parametrize("shape,k", [((12, 8), 8), ((12, 8), 5), ((3, 9, 14), 6),
                                     ((2, 1, 6, 6), 6)])
def test_factored_steps_equal_numpy(route, shape, k) -> None:
    """rank, ‖A‖₂, A⁺b, AA⁺ and (I − AA⁺)X against NumPy's own pinv / lstsq / norm."""
    rng = np.random.default_rng(11)
    A = _low_rank(rng, shape, k)
    f = Factored(A, None, route)
    b = rng.normal(size=shape[:-1])
    X = rng.normal(size=shape[:-1] + (3,))
    assert np.all(f.rank == k)
    _close(f.norm2, np.linalg.norm(A, 2, axis=(-2, -1)))
    P = np.linalg.pinv(A, rcond=1e-9)
    _close(f.solve(b), np.einsum("...ij,...j->...i", P, b))
    _close(f.range_projector(), A @ P)
    _close(f.complement(X), X - A @ (P @ X))
    flat = A.reshape((-1,) + shape[-2:])
    x = np.stack([np.linalg.lstsq(a, bb, rcond=None)[0] for a, bb in
                  zip(flat, b.reshape((-1, shape[-2])), strict=True)])
    _close(f.solve(b).reshape(x.shape), x)


@pytest.mark.parametrize("tol", [None, 1e-3])
def test_block_factor_equals_the_whole_matrix_svd(tol) -> None:
    """The block-diagonal shortcut: same singular values, rank, threshold, A⁺b, complement."""
    rng = np.random.default_rng(12)
    J = _block_diagonal(rng, (4,), 3, 4, ranks=(4, 2, 3))
    J[1, 6:12] *= 1e-5  # a block far below the others: the threshold is the whole matrix's
    blocks = Blocks.from_columns([slice(0, 4), slice(4, 8), slice(8, 12)], 12)
    assert blocks is not None
    whole, parts = Factored(J, tol, "lean"), Factored(J, tol, "lean", blocks)
    _close(parts.thin.sigma, whole.thin.sigma, 1e-12)
    assert np.array_equal(parts.rank, whole.rank) and parts.rank.tolist() != [12] * 4
    _close(parts.thin.tol, whole.thin.tol, 1e-15)
    b = rng.normal(size=(4, 18))
    X = rng.normal(size=(4, 18, 5))
    _close(parts.solve(b), whole.solve(b), 1e-9)
    _close(parts.complement(X), whole.complement(X), 1e-9)
    _close(parts.norm2, np.linalg.norm(J, 2, axis=(-2, -1)), 1e-12)


def test_blocks_need_disjoint_columns_of_one_width() -> None:
    assert Blocks.from_columns([slice(0, 3), slice(3, 6)], 6).cols.tolist() == [[0, 1, 2],
                                                                                [3, 4, 5]]
    assert Blocks.from_columns([slice(0, 3), slice(2, 5)], 6) is None  # shared column
    assert Blocks.from_columns([slice(0, 3), slice(3, 5)], 6) is None  # two widths
    assert Blocks.from_columns([], 6) is None


def test_reference_route_takes_no_blocks_and_block_pinv_is_not_formed() -> None:
    blocks = Blocks.from_columns([slice(0, 2)], 2)
    with pytest.raises(ValueError, match="reference route"):
        Factored(np.eye(6, 2), None, "reference", blocks)
    with pytest.raises(ValueError, match="not formed"):
        _ = Factored(np.eye(6, 2), None, "lean", blocks).pinv


@pytest.mark.parametrize("shape", [(5, 7), (7, 5), (3, 6, 4)])
def test_spectral_norms_of_both_routes_equal_lapack(shape) -> None:
    X = np.random.default_rng(13).normal(size=shape)
    want = np.linalg.norm(X, 2, axis=(-2, -1))
    for route in ROUTES:
        _close(spectral_norm(X, route), want, 1e-13)
    assert spectral_norm(np.zeros((2, 0, 3)), "lean").shape == (2,)


def test_full_factor_is_the_reference_complement() -> None:
    rng = np.random.default_rng(14)
    A = _low_rank(rng, (2, 10, 6), 4)
    f = svd_factor(A, None, full=True)
    assert f.U.shape == (2, 10, 10) and f.rank.tolist() == [4, 4]
    U2 = f.U[..., 4:]
    X = rng.normal(size=(2, 10, 3))
    _close(Factored(A, None, "reference").complement(X), U2 @ (np.swapaxes(U2, -1, -2) @ X))


# ---------------------------------------------------------------------------- section 4
def _pair(rng, batch=(3,)):
    J_oc = rng.normal(size=batch + (18, 10))
    J_oc[..., 6:] = _low_rank(rng, batch + (18, 4), 3)  # contact columns of rank 3
    return J_oc, _block_diagonal(rng, batch, 3, 4, ranks=(4, 3, 4))


@pytest.mark.parametrize("tol", [None, 1e-6])
def test_tests_and_solves_agree_between_routes_and_with_blocks(tol) -> None:
    """Every section 4 result of the lean route (whole and by blocks) equals the reference's."""
    rng = np.random.default_rng(15)
    J_oc, J_f = _pair(rng)
    G = rng.normal(size=(3, 6, 12))
    J_h = rng.normal(size=(3, 12, 12))
    V, rates = rng.normal(size=(3, 6)), rng.normal(size=(3, 4))
    th, w = rng.normal(size=(3, 12)), rng.uniform(0.5, 2.0, 12)
    blocks = Blocks.from_columns([slice(0, 4), slice(4, 8), slice(8, 12)], 12)

    def run(route, blk):
        oc, f = Factored(J_oc, tol, route), Factored(J_f, tol, route, blk)
        h = Factored(J_h, tol, route)
        return [core.manipulability_test(oc, f), core.determinacy_test(oc, f),
                core.dextrous_manipulation(oc, f, V, rates, w, False),
                core.dextrous_manipulation(oc, f, V, rates, None, False),
                core.object_manipulation(G, h, J_f, oc, V, 4, w, False),
                core.grasp_adjustment(oc, f, rates, None, False),
                core.solve_forward(oc, f, th, 3, breaking=False, bases=False)]

    ref = run("reference", None)
    for got in (run("lean", None), run("lean", blocks)):
        for a, b in zip(got, ref, strict=True):
            for name, x, y in zip(b._fields, a, b, strict=True):
                if isinstance(y, str | int):
                    assert x == y, name
                else:
                    _close(x, y, 1e-9)


def test_breaking_contacts_names_the_contact_whose_removal_helps() -> None:
    """Contact 1's rows inconsistent with the rest: only it is named, by both routes."""
    rng = np.random.default_rng(16)
    J_oc = rng.normal(size=(18, 4))
    V = rng.normal(size=4)
    b = J_oc @ V
    b[6:12] += 1.0
    for route in ROUTES:
        f = Factored(J_oc, None, route)
        out = core.breaking_contacts(f, b, 3, np.array(1e-8), np.array(False))
        assert out.tolist() == [False, True, False]


# ---------------------------------------------------------------------------- bases
def test_padded_bases_hold_each_items_basis_then_zeros() -> None:
    rng = np.random.default_rng(17)
    A = np.stack([_low_rank(rng, (6, 5), k) for k in (5, 3, 1, 4)]).reshape(2, 2, 6, 5)
    for which, rows in (("null", 5), ("range", 6), ("left_null", 6)):
        P = padded_bases(A, None, which)
        items = [basis(a, None, which) for a in A.reshape(4, 6, 5)]
        assert P.shape == (2, 2, rows, max(b.shape[1] for b in items))
        for p, b in zip(P.reshape((4,) + P.shape[-2:]), items, strict=True):
            k = b.shape[1]
            assert np.array_equal(p[:, :k], b) and not np.any(p[:, k:])
            _close(p @ p.T, b @ b.T, 1e-14)  # the padding keeps the projector
        assert np.array_equal(padded_bases(A[0, 1], None, which), items[1])
    assert padded_bases(np.zeros((0, 6, 5)), None, "null").shape == (0, 5, 0)


def test_batched_solution_bases_are_padded() -> None:
    g, st = section3_grasp()
    kin = g.kinematics(st)
    one = solve_inverse(kin, np.array([0, 0, 0, 0, 0, 1.0]), np.zeros(g.cdof))
    k3 = g.kinematics(g.state(np.broadcast_to(st.object_pose, (3, 4, 4)),
                              eta=np.broadcast_to(st.eta, (3,) + st.eta.shape)))
    three = solve_inverse(k3, np.array([0, 0, 0, 0, 0, 1.0]), np.zeros(g.cdof))
    for name in ("internal_motions", "J_ocg"):
        a, b = getattr(three, name), getattr(one, name)
        assert isinstance(a, np.ndarray) and a.shape == (3,) + b.shape
        _close(a, np.broadcast_to(b, a.shape), 1e-12)


def test_bases_of_one_matrix_refuse_a_batch() -> None:
    from dexkin.analysis import generalized_bases, left_null_space, null_space, range_space

    for fn in (null_space, range_space, left_null_space):
        with pytest.raises(ShapeError, match="takes one matrix") as info:
            fn(np.zeros((2, 6, 4)))
        assert isinstance(info.value, ValueError)
    with pytest.raises(ValueError, match="takes the matrices of one state"):
        generalized_bases(np.zeros((2, 6, 4)), np.zeros((6, 3)))


# ---------------------------------------------------------------------------- types, errors
def test_mode_aliases_name_the_modes() -> None:
    assert typing.get_args(core.InverseMode) == ("dextrous", "object", "grasp_adjustment")
    assert typing.get_args(System) == ("eq25", "eq26")
    g, st = section3_grasp()
    kin = g.kinematics(st)
    V, r = np.array([0, 0, 0, 0, 0, 1.0]), np.zeros(g.cdof)
    modes = [solve_inverse(kin, V, r).mode, solve_inverse(kin, V).mode,
             solve_inverse(kin, None, r).mode]
    assert modes == list(typing.get_args(core.InverseMode))


def test_argument_errors_are_value_errors() -> None:
    g, st = section3_grasp()
    kin = g.kinematics(st)
    with pytest.raises(ValueError, match="give the object twist, the contact rates, or both"):
        solve_inverse(kin)
    with pytest.raises(ArgumentError, match=r"weights must be positive; got \[-1.0"):
        solve_inverse(kin, np.zeros(6), weights=-np.ones(g.n))
    with pytest.raises(ValueError, match="system must be 'eq25' or 'eq26'; got 'eq27'"):
        input_fields(g, st, "eq27")  # type: ignore[arg-type]
    with pytest.raises(ArgumentError, match="system must be 'eq25' or 'eq26'"):
        controllability(g, st, system="x")  # type: ignore[arg-type]
    batched = g.state(np.broadcast_to(st.object_pose, (2, 4, 4)),
                      eta=np.broadcast_to(st.eta, (2,) + st.eta.shape))
    with pytest.raises(ValueError, match="controllability takes one"):
        controllability(g, batched)
