"""Issue 13 item 11 (dexkin.stability): real floating inputs only, finite, right shapes, empty
batches; NumPy/SciPy exceptions and warnings never leak; overflow-safe at extreme magnitudes."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from dexkin.exceptions import DexkinError, FrictionModelError, ShapeError
from dexkin.stability import (
    MU_SATURATION,
    ContactFrictionModel,
    ContactSystem,
    cone_distance,
    cone_edges,
    ferrari_canny,
    force_closure,
    form_closure,
    frames_from_normals,
    friction_models,
    grasp_map_measures,
    in_exact_cone,
    planar_force_closure,
    quality,
    quality_of_alpha,
    two_contact_force_closure,
)
from dexkin.surfaces import Sphere

ANG = np.array([0.3, 2.0, 4.1])
P = np.stack([np.cos(ANG), np.sin(ANG), 0.2 * np.ones(3)], axis=-1)
N = -P
HARD = ContactFrictionModel("point_with_friction", 0.5)
SOFT = ContactFrictionModel("soft_finger", 0.5, 0.05)
SYSTEM = ContactSystem.from_points(P, N, SOFT)
W = np.array([0.1, 0.2, 1.0])
A3 = np.array([[0.1, 0.3], [0.2, 2.4], [-0.1, 4.3]])

#: (label, call, regex the message must match): complex values are refused, not cast.
COMPLEX: list[tuple[str, Callable[[], Any], str]] = [
    ("cone_edges mu", lambda: cone_edges(0.5 + 1j, 8), r"mu must be a finite number ≥ 0; "
     r"got \(0\.5\+1j\)"),
    ("cone_distance w", lambda: cone_distance(W + 0.5j, 0.5), r"w must .*complex"),
    ("in_exact_cone tol", lambda: in_exact_cone(W, 0.5, tol=1e-9 + 1j), r"tol must"),
    ("ContactFrictionModel mu", lambda: ContactFrictionModel("soft_finger", 0.5j),
     r"mu must be a finite number ≥ 0; got 0\.5j"),
    ("from_points points", lambda: ContactSystem.from_points(P + 0j, N, HARD),
     r"points must .*complex"),
    ("from_points length", lambda: ContactSystem.from_points(P, N, HARD, 1 + 1j),
     r"length must"),
    ("force_closure tol", lambda: force_closure(SYSTEM, tol=1e-9 + 0j), r"tol must"),
    ("planar mu", lambda: planar_force_closure(P[:, :2], N[:, :2], 0.5 + 1j), r"mu must"),
    ("quality_of_alpha psi", lambda: quality_of_alpha(Sphere(1.0), A3, SOFT, "sigma_min",
                                                      psi=np.zeros(3) + 1j), r"psi must"),
]


@pytest.mark.parametrize(("label", "call", "match"), COMPLEX, ids=[c[0] for c in COMPLEX])
def test_complex_inputs_are_refused(label: str, call: Callable[[], Any], match: str) -> None:
    with pytest.raises(DexkinError, match=match) as info:
        call()
    assert isinstance(info.value, ValueError)


#: Calls that used to raise NumPy/SciPy/Python errors (TypeError, ValueError from broadcasting,
#: AttributeError) or to be accepted: now one dexkin error naming the argument.
FOREIGN: list[tuple[str, Callable[[], Any], type[Exception], str]] = [
    ("cone_edges n_edges None", lambda: cone_edges(0.5, None),  # type: ignore[arg-type]
     FrictionModelError, r"n_edges must be an integer ≥ 3 and ≤ 10000; got None"),
    ("force_closure n_edges None", lambda: force_closure(SYSTEM, n_edges=None),  # type: ignore[arg-type]
     FrictionModelError, r"n_edges must be an integer"),
    ("quality measures 5", lambda: quality(SYSTEM, 5),  # type: ignore[arg-type]
     DexkinError, r"measures must be a measure name or a sequence of them; got int"),
    ("length string", lambda: ContactSystem.from_points(P, N, HARD, "abc"), ShapeError,
     r"length must .*'abc'"),
    ("length batch", lambda: ContactSystem.from_points(P, N, HARD, [1.0, 2.0]), ShapeError,
     r"length must be a scalar or broadcast to the batch shape \(\); got shape \(2,\)"),
    ("psi shape", lambda: quality_of_alpha(Sphere(1.0), A3, SOFT, "sigma_min",
                                           psi=np.zeros(4)), ShapeError,
     r"psi must broadcast to the contacts' shape \(3,\) .*got shape \(4,\)"),
    ("friction 3", lambda: friction_models([], 3),  # type: ignore[arg-type]
     FrictionModelError, r"friction must be None, a Friction, .*got int"),
    ("batches", lambda: frames_from_normals(np.zeros((2, 3)), np.ones((3, 3))), ShapeError,
     r"batch axes do not broadcast"),
    ("tol string", lambda: form_closure(SYSTEM, tol="x"),  # type: ignore[arg-type]
     ShapeError, r"tol must be a single finite real number; got 'x'"),
    ("grasp type", lambda: grasp_map_measures(SYSTEM.frames, length=math.nan),  # type: ignore[arg-type]
     DexkinError, r"expected GraspKinematics or ContactSystem"),
    ("no contacts", lambda: ContactSystem.from_frames(np.zeros((0, 4, 4)), []), ShapeError,
     r"needs at least one contact"),
    ("planar zero normal", lambda: planar_force_closure(P[:2, :2], np.zeros((2, 2)), 0.5),
     ShapeError, r"inward_normals must be non-zero"),
]


@pytest.mark.parametrize(("label", "call", "error", "match"), FOREIGN,
                         ids=[c[0] for c in FOREIGN])
def test_no_foreign_exception(label: str, call: Callable[[], Any], error: type[Exception],
                              match: str) -> None:
    with pytest.raises(error, match=match):
        call()


def test_empty_batches_give_empty_results() -> None:
    """(0, m, 4, 4) frames: every measure and verdict is a (0,) array (shape of the batch)."""
    frames = np.zeros((0, 3, 4, 4))
    empty = ContactSystem.from_frames(frames, SOFT, length=1.0)
    assert empty.batch_shape == (0,)
    fc = force_closure(empty)
    assert fc.margin.shape == fc.force_closure.shape == fc.internal_force_depth.shape == (0,)
    assert fc.internal_force.shape == (0, 12)
    q = quality(empty)
    assert all(v.shape == (0,) for v in q.values())
    h = ferrari_canny(empty)
    assert h.epsilon.shape == (0,) and h.weakest_direction.shape == (0, 6)
    pts = ContactSystem.from_points(np.zeros((0, 3, 3)), np.ones((0, 3, 3)), HARD, 1.0)
    assert force_closure(pts, cone="exact").margin.shape == (0,)


def test_huge_coordinates_give_the_verdict_of_the_scaled_scene() -> None:
    """Contact points 1e300 from the origin: L, G_s and every verdict are those of the unit
    scene (scale invariance, docs/stability.md §1), computed without overflow."""
    big = ContactSystem.from_points(P * 1e300, N * 1e300, SOFT, length=None)
    one = ContactSystem.from_points(P, N, ContactFrictionModel("soft_finger", 0.5, 0.05))
    # γ is a length: scale it too, else the torsion cone of the big scene is 1e300 narrower.
    big = ContactSystem(big.frames, tuple(ContactFrictionModel("soft_finger", 0.5, 0.05e300)
                                          for _ in range(3)), big.length)
    assert np.allclose(big.scaled_grasp_map(), one.scaled_grasp_map(), atol=1e-12)
    for cone in ("linearized", "exact"):
        a, b = force_closure(big, cone=cone), force_closure(one, cone=cone)
        assert bool(a.force_closure) == bool(b.force_closure)
        assert float(a.margin) == pytest.approx(float(b.margin), abs=1e-9)
    pair = ContactSystem.from_points(P[:2] * 1e300, N[:2], HARD)
    assert not bool(two_contact_force_closure(pair).force_closure)
    P2 = P[:, :2] * 1e300
    assert bool(planar_force_closure(P2, -P[:, :2] * 1e300, 0.5).force_closure) == bool(
        planar_force_closure(P[:, :2], -P[:, :2], 0.5).force_closure)


def test_cone_functions_take_any_finite_mu_without_overflow() -> None:
    """cone_distance / in_exact_cone use μ as given: at μ = 1e300 the Coulomb slack tends to
    f_z (the half-space), computed as (f_z − ‖f_t‖/μ)/√(1 + μ⁻²); the models saturate μ."""
    w = np.array([[3.0, 4.0, 2.0], [1e200, 0.0, 1.0]])
    d = cone_distance(w, 1e300)
    assert np.all(np.isfinite(d))
    assert d[0] == pytest.approx(2.0 - 5.0 / 1e300)
    assert d[1] == pytest.approx(1.0 - 1e200 / 1e300)
    assert in_exact_cone(w, 1e300).all() and not in_exact_cone(w, 1e199)[1]
    assert cone_distance(w[:1], 0.5)[0] == pytest.approx((0.5 * 2 - 5) / math.sqrt(1.25))
    m = ContactFrictionModel("point_with_friction", 1e300)
    assert m.mu == 1e300 and m.effective_mu == MU_SATURATION
    assert np.all(np.isfinite(m.edges(8))) and float(np.max(m.edges(8))) == MU_SATURATION
    with pytest.raises(FrictionModelError, match=r"circumscribed radius .* overflows"):
        cone_edges(1.7e308, 3, outer=True)
