"""The compiled checks of a one-state call (dexkin.fast.kernels.checks).

:func:`state_valid` is compared with :meth:`CompiledGrasp.valid_single` (the Python test) on
the shipped states, random perturbations of them, states on and just beyond the chart-domain
bounds and the rotation tolerance, and non-finite ones; :func:`all_finite` with
``np.isfinite``; and the validated one-state call still refuses a non-finite result.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dexkin._numerics import ROTATION_TOL
from dexkin.app import build_scenario
from dexkin.exceptions import ShapeError
from dexkin.fast import CompiledGrasp
from dexkin.fast.pipeline import FastPipeline, numba_available
from dexkin.io import load_scenario

pytestmark = pytest.mark.skipif(not numba_available(), reason="needs Numba")

EXAMPLES = Path(__file__).resolve().parents[3] / "examples"
HANDS = ["hand_four_finger_ellipsoid.yaml", "hand_three_finger_sphere.yaml",
         "hand_four_finger_cylinder.yaml", "hand_three_finger_box.yaml"]


@pytest.fixture(scope="module", params=HANDS)
def cg_state(request):
    b = build_scenario(load_scenario(EXAMPLES / request.param))
    cg = CompiledGrasp(b.grasp)
    return cg, cg.state_arrays(b.state)


def _variants(cg: CompiledGrasp, th, g, eta, rng):
    """States around the shipped one: inside, on and beyond every bound the test checks."""
    yield th, g, eta
    for _ in range(20):
        yield (th + 0.3 * rng.standard_normal(th.shape), g,
               eta + 0.5 * rng.standard_normal(eta.shape))
    lo, hi = cg.domain_bounds
    for k, j in np.ndindex(lo.shape):
        for b in (lo[k, j], hi[k, j]):
            if np.isfinite(b):
                for x in (b, np.nextafter(b, -np.inf), np.nextafter(b, np.inf)):
                    e = np.array(eta)
                    e[k, j] = x
                    yield th, g, e
    for i, j in np.ndindex(4, 4):
        for d in (0.5 * ROTATION_TOL, 2 * ROTATION_TOL, np.nan, np.inf):
            h = np.array(g)
            h[i, j] += d
            yield th, h, eta
    flip = np.array(g)
    flip[:3, 0] *= -1  # a reflection: orthonormal, det -1
    yield th, flip, eta
    for a in (th, eta):
        for v in (np.nan, -np.inf, 1e308):
            b = np.array(a)
            b.flat[-1] = v
            yield (b, g, eta) if a is th else (th, g, b)


def test_state_valid_equals_valid_single(cg_state) -> None:
    from dexkin.fast.kernels.checks import state_valid

    cg, (th, g, eta) = cg_state
    th, g, eta = (np.ascontiguousarray(x, dtype=np.float64) for x in (th, g, eta))
    rng = np.random.default_rng(3)
    seen = set()
    for t, h, e in _variants(cg, th, g, eta, rng):
        want = cg.valid_single(t, h, e)
        assert state_valid(t, h, e, *cg.domain_bounds, ROTATION_TOL) == want
        seen.add(want)
    assert seen == {True, False}


def test_pipeline_single_check_equals_python_test(cg_state) -> None:
    cg, (th, g, eta) = cg_state
    pipe = FastPipeline(cg)
    if pipe.backend != "numba":
        pytest.skip("the grasp runs on the NumPy backend")
    th, g, eta = (np.ascontiguousarray(x, dtype=np.float64) for x in (th, g, eta))
    rng = np.random.default_rng(4)
    for t, h, e in _variants(cg, th, g, eta, rng):
        assert pipe._valid_single(t, h, e) == cg.valid_single(t, h, e)
    ro = np.array(g)
    ro.flags.writeable = False  # not the compiled test's signature: the Python test answers
    assert pipe._valid_single(th, ro, eta) == cg.valid_single(th, ro, eta)
    assert pipe._valid_single(th, np.asfortranarray(g), eta)


def test_all_finite_equals_isfinite() -> None:
    from dexkin.fast.kernels.checks import all_finite

    rng = np.random.default_rng(5)
    arrays = [rng.standard_normal(s) for s in ((2, 3, 4), (5,), (3, 2))]
    assert all_finite(*arrays)
    for a in arrays:
        for v in (np.nan, np.inf, -np.inf):
            b = np.array(a)
            b.flat[rng.integers(b.size)] = v
            got = all_finite(*(b if x is a else x for x in arrays))
            assert got == bool(np.isfinite(b).all()) and not got


def test_single_call_refuses_non_finite_results() -> None:
    b = build_scenario(load_scenario(EXAMPLES / HANDS[0]))
    cg = CompiledGrasp(b.grasp)
    pipe = FastPipeline(cg)
    th, g, eta = (np.ascontiguousarray(x, dtype=np.float64) for x in cg.state_arrays(b.state))
    c = 6 + cg.cdof
    td = np.zeros(cg.n)
    out = pipe(th, g, eta, np.ones(c), td)
    assert np.isfinite(out.inverse.theta_dot).all()
    for V in (np.full(c, np.inf), np.full(c, 1e308)):
        with pytest.raises(ShapeError, match="non-finite result"):
            pipe(th, g, eta, V, td)
    with pytest.raises(ShapeError, match="non-finite result"):
        pipe(th, g, eta, np.ones(c), np.full(cg.n, np.nan))
