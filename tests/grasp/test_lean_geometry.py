"""Issue 15: the lean path's one Gauss-frame evaluation of both sides of every contact
(:func:`dexkin.grasp.batched._both_sides`) gives the numbers of the checked path, which
evaluates each surface group on its own through :meth:`Surface.geometry` — bit for bit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dexkin.app import build_scenario
from dexkin.grasp import batched
from dexkin.grasp.layout import GraspLayout
from dexkin.io import load_scenario
from dexkin.surfaces import Sphere
from dexkin.surfaces.base import SurfaceGeometry

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _states(b, B: int) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    rng = np.random.default_rng(B)
    st = b.state
    cfg = [np.broadcast_to(c, (B,) + np.shape(c)).copy() for c in st.finger_configs]
    for c in cfg:
        if c.shape[-2:] != (4, 4):
            c += 0.01 * rng.standard_normal(c.shape)
    e = np.broadcast_to(st.eta, (B,) + st.eta.shape).copy()
    e[..., :4] += 1e-3 * rng.standard_normal(e[..., :4].shape)
    return cfg, np.broadcast_to(st.object_pose, (B, 4, 4)).copy(), e


@pytest.mark.parametrize("name", ["paper_section3", "hand_three_finger_rolling",
                                  "hand_three_finger_box", "plan_flat_finger"])
@pytest.mark.parametrize("B", [1, 4])
def test_lean_geometry_is_the_checked_geometry_bit_for_bit(name: str, B: int) -> None:
    b = build_scenario(load_scenario(EXAMPLES / f"{name}.yaml"))
    lay = b.grasp.layout
    assert lay.plain_geometry  # the shipped surfaces all use Surface.geometry
    cfg, g, e = _states(b, B)
    ref = batched.evaluate(lay, cfg, g, e, check=True)
    with batched.trusted():
        lean = batched.evaluate(lay, cfg, g, e, check=False)
    assert ref.geometry is not None and lean.geometry is not None
    for side in ("obj", "fin"):
        for x, y in zip(getattr(lean.geometry, side), getattr(ref.geometry, side), strict=True):
            assert np.array_equal(x, np.broadcast_to(y, x.shape))
    for attr in ("J_c", "J_oc", "J_f", "G", "J_h", "closure_twist"):
        assert np.array_equal(getattr(lean, attr), getattr(ref, attr)), attr


class _OwnGeometrySphere(Sphere):
    """A surface with its own ``geometry`` (here: the sphere's, frame axes negated in x)."""

    def geometry(self, alpha, name="alpha", *, check=True) -> SurfaceGeometry:  # type: ignore
        geo = super().geometry(alpha, name, check=check)
        frame = geo.frame.copy()
        frame[..., :, 0] *= -1.0
        return geo._replace(frame=frame)


def test_a_surface_with_its_own_geometry_is_evaluated_by_it() -> None:
    b = build_scenario(load_scenario(EXAMPLES / "paper_section3.yaml"))
    grasp = b.grasp
    own = _OwnGeometrySphere(grasp.layout.object_charts[0].radius)  # type: ignore[union-attr]
    lay = GraspLayout.from_grasp(grasp)
    lay = GraspLayout(**{**lay.__dict__, "plain_geometry": False,
                                 "object_groups": tuple(
                                     grp.__class__(own, grp.contacts, grp.positions,
                                                   grp.all_in_order)
                                     for grp in lay.object_groups)})
    cfg, g, e = _states(b, 2)
    with batched.trusted():
        kin = batched.evaluate(lay, cfg, g, e, check=False)
    assert kin.geometry is not None
    want = own.geometry(e[..., 0:2], check=False).frame
    assert np.array_equal(kin.geometry.obj.frame, want)
