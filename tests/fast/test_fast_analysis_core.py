"""dexkin.fast.analysis as a front of dexkin.analysis.core: the block-diagonal shortcut, shared
factors, and the fronts' argument errors.

The block SVD of J_f cannot share the reference's digits (it factors the blocks, not the
matrix), so it is kept as an option of the lean route and checked here against the same route
without it, and against the reference, to 1e-10.
"""

from __future__ import annotations

import numpy as np
import pytest

from dexkin import analysis as ref
from dexkin.analysis import core
from dexkin.analysis.factored import Factored
from dexkin.exceptions import ArgumentError
from dexkin.fast import CompiledGrasp
from dexkin.fast import analysis as fa
from dexkin.fingers import Joint, SerialChain
from dexkin.grasp import Grasp, GraspState, SurfaceContact
from dexkin.lie import se3
from dexkin.surfaces import Ellipsoid, Sphere
from helpers import six_joint_finger, three_joint_hand


def _close(a, b, rtol: float = 1e-10) -> None:
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape
    scale = max(1.0, float(np.max(np.abs(b)))) if b.size else 1.0
    np.testing.assert_allclose(a, b, rtol=0, atol=rtol * scale)


def _two_arms():
    """Two 6-joint arms on an ellipsoid, one contact each: J_f block diagonal (6 × 6 blocks)."""
    fingers = [six_joint_finger("a", -0.2), six_joint_finger("b", 0.2)]
    contacts = [SurfaceContact("a", "pure_rolling", surface=Sphere(0.03)),
                SurfaceContact("b", "rolling", surface=Sphere(0.03))]
    g = Grasp(fingers, contacts, object_surface=Ellipsoid(0.12, 0.1, 0.08))
    th = np.array([0.1, 0.4, 0.05, 0.3, -0.2, 0.6])
    st = GraspState(se3.exp(np.array([0.0, 0.05, 0.42, 0.2, -0.1, 0.3])), (th, -th),
                    np.array([[0.3, 2.8, 0.4, 0.3, 0.5], [-0.2, 0.3, 0.1, -0.4, 1.2]]))
    return g, st


def _one_finger_two_contacts():
    """A 6-joint arm touching with link 4 and its tip, and a 3-joint finger: J_f not block
    diagonal (two row blocks share the arm's columns)."""
    arm = six_joint_finger("a", -0.2)
    small = SerialChain([Joint("prismatic", [1, 0, 0]), Joint("prismatic", [0, 1, 0]),
                         Joint("revolute", [0, 0, 1], [0, 0, 0])], name="b")
    contacts = [SurfaceContact("a", "pure_rolling", surface=Sphere(0.03)),
                SurfaceContact("a", "pure_rolling", surface=Sphere(0.03), link=4),
                SurfaceContact("b", "pure_rolling", surface=Sphere(0.2))]
    g = Grasp([arm, small], contacts, object_surface=Sphere(1.0))
    th = np.array([0.1, 0.4, 0.05, 0.3, -0.2, 0.6])
    st = GraspState(np.eye(4), (th, np.array([0.1, -0.2, 0.3])),
                    np.array([[0.3, 2.8, 0.4, 0.3, 0.5], [-0.2, 0.3, 0.1, -0.4, 1.2],
                              [1.0, 0.2, 0.1, 0.0, 0.3]]))
    return g, st


def _batch(g, st, shape, seed):
    rng = np.random.default_rng(seed)
    th0 = np.concatenate(st.finger_configs)
    th = th0 + 0.2 * rng.standard_normal(shape + th0.shape)
    g_po = st.object_pose @ se3.exp(0.05 * rng.standard_normal(shape + (6,)))
    eta = st.eta + 0.01 * rng.standard_normal(shape + st.eta.shape)
    return th, g_po, eta


def test_block_structure_is_used_exactly_when_J_f_is_block_diagonal() -> None:
    g, _ = _two_arms()
    blocks = fa._blocks(CompiledGrasp(g))
    assert blocks is not None and blocks.cols.tolist() == [list(range(6)), list(range(6, 12))]
    g2, _ = _one_finger_two_contacts()
    assert fa._blocks(CompiledGrasp(g2)) is None
    g3, _ = three_joint_hand()
    assert fa._blocks(CompiledGrasp(g3)) is not None


@pytest.mark.parametrize("tol", [None, 1e-4])
def test_block_shortcut_equals_the_whole_matrix_and_the_reference(tol) -> None:
    g, st = _two_arms()
    cg = CompiledGrasp(g)
    kin = cg.evaluate(*_batch(g, st, (4, 3), 21))
    blocks = fa._blocks(cg)
    rng = np.random.default_rng(22)
    V, r = rng.normal(size=6), rng.normal(size=cg.cdof)
    w, td = rng.uniform(0.5, 2.0, cg.n), rng.normal(size=cg.n)

    def run(route, blk):
        oc, f = Factored(kin.J_oc, tol, route), Factored(kin.J_f, tol, route, blk)
        return [core.manipulability_test(oc, f), core.determinacy_test(oc, f),
                core.dextrous_manipulation(oc, f, V, r, None, False),
                core.dextrous_manipulation(oc, f, V, r, w, False),
                core.grasp_adjustment(oc, f, r, w, False),
                core.solve_forward(oc, f, td, cg.m, breaking=False, bases=False)]

    want = run("reference", None)
    for got in (run("lean", blocks), run("lean", None)):
        for a, b in zip(got, want, strict=True):
            for x, y in zip(a, b, strict=True):
                if isinstance(y, str | int):
                    assert x == y
                else:
                    _close(x, y)


@pytest.mark.parametrize("grasp_state", [_two_arms, _one_finger_two_contacts])
def test_fronts_equal_reference_per_state(grasp_state) -> None:
    """fast.analysis (lean, with or without blocks) against dexkin.analysis state by state."""
    g, st = grasp_state()
    cg = CompiledGrasp(g)
    th, g_po, eta = _batch(g, st, (3,), 23)
    kin = cg.evaluate(th, g_po, eta)
    rng = np.random.default_rng(24)
    V, r, td = rng.normal(size=6), rng.normal(size=cg.cdof), rng.normal(size=cg.n)
    an = fa.analyse(cg, kin)
    got = [an.manipulability, an.determinacy,
           fa.solve_inverse(cg, kin, V, r, factors=an.factors),
           fa.solve_inverse(cg, kin, V), fa.solve_inverse(cg, kin, None, r),
           fa.solve_forward(cg, kin, td, factors=an.factors)]
    cols = [g.columns(f.name) for f in g.fingers]
    for i in range(3):
        k = g.kinematics(GraspState(g_po[i], tuple(th[i][c] for c in cols), eta[i]))
        want = [ref.manipulable(k.J_oc, k.J_f), ref.kinematically_determined(k.J_oc, k.J_f),
                ref.solve_inverse(k, V, r, bases=False), ref.solve_inverse(k, V, bases=False),
                ref.solve_inverse(k, None, r, bases=False),
                ref.solve_forward(k, td, breaking=False, bases=False)]
        for a, b in zip(got, want, strict=True):
            for name, x, y in zip(b._fields, a, b, strict=True):
                if isinstance(y, str | int):
                    assert x == y, name
                elif name in ("internal_motions", "J_ocg", "null_basis"):
                    assert np.shape(x) == np.shape(y) and not np.size(x), name
                else:
                    _close(np.asarray(x)[i], y)


def test_shared_factors_give_the_same_numbers() -> None:
    g, st = _two_arms()
    cg = CompiledGrasp(g)
    kin = cg.evaluate(*_batch(g, st, (5,), 25))
    fac = fa.factorize(cg, kin)
    V, r = np.ones(6), np.full(cg.cdof, 0.1)
    for a, b in ((fa.analyse(cg, kin, factors=fac), fa.analyse(cg, kin)),
                 (fa.solve_inverse(cg, kin, V, r, factors=fac), fa.solve_inverse(cg, kin, V, r)),
                 (fa.solve_forward(cg, kin, np.ones(cg.n), factors=fac),
                  fa.solve_forward(cg, kin, np.ones(cg.n)))):
        for x, y in zip(a, b, strict=True):
            if isinstance(y, tuple) and hasattr(y, "_fields") and not isinstance(y, fa.Factors):
                for u, v in zip(x, y, strict=True):
                    assert np.array_equal(u, v)
            elif isinstance(y, np.ndarray):
                assert np.array_equal(x, y)


def test_front_argument_errors_are_value_errors() -> None:
    g, st = _two_arms()
    cg = CompiledGrasp(g)
    kin = cg.evaluate_state(st)
    with pytest.raises(ValueError, match="give the object twist, the contact rates, or both"):
        fa.solve_inverse(cg, kin)
    with pytest.raises(ArgumentError, match="weights must be positive"):
        fa.solve_inverse(cg, kin, np.zeros(6), weights=np.zeros(cg.n))

