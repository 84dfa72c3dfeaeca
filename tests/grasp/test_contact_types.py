"""Surface contacts and point contacts are two types over one base (issue 14, item 4)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from dexkin.exceptions import ArgumentError, DexkinError, ShapeError
from dexkin.fingers import FreeFinger
from dexkin.grasp import Grasp, GraspContact, PointContact, SurfaceContact, frame_from_normal
from dexkin.lie import se3
from dexkin.surfaces import Sphere, Torus


def test_the_base_is_not_constructed_and_names_the_two_types() -> None:
    with pytest.raises(TypeError, match=r"construct a SurfaceContact\(.*PointContact\("):
        GraspContact("f", "rolling", surface=Sphere(0.1))  # type: ignore[abstract, call-arg]
    with pytest.raises(TypeError, match="SurfaceContact"):
        GraspContact("f", "point_with_friction")  # type: ignore[abstract]


def test_each_type_says_what_it_is() -> None:
    s = SurfaceContact("f", "rolling", Sphere(0.1))
    p = PointContact("f", "point_with_friction", [0, 0, 0], [0, 0, 1])
    assert isinstance(s, GraspContact) and isinstance(p, GraspContact)
    assert s.has_surface is True and p.has_surface is False
    assert SurfaceContact.has_surface is True and PointContact.has_surface is False
    assert p.surface is None and p.object_chart is None
    assert not hasattr(p, "surface_pose") and not hasattr(s, "point")
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.has_surface = True  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.surface = Sphere(0.2)  # type: ignore[misc]
    # Both kinds in one grasp, fields beyond the first ones keyword only.
    g = Grasp([FreeFinger("f"), FreeFinger("g")],
              [s, PointContact("g", "soft_finger", [0, 0, 0], [0, 0, 1], link=1, name="pc")],
              object_surface=Sphere(1.0))
    assert [c.has_surface for c in g.contacts] == [True, False]
    assert g.contacts[1].label == "pc" and s.label == "contact on finger 'f'"
    with pytest.raises(TypeError):
        PointContact("f", "soft_finger", [0, 0, 0], [0, 0, 1], None)  # type: ignore[misc]
    # Identity equality (a contact is a thing in a grasp, not a value).
    assert s != SurfaceContact("f", "rolling", s.surface) and s == s


def test_frames_in_the_link() -> None:
    """A point contact's frame is frame_from_normal's (or its tangent's); a surface contact's is
    the surface's Gauss frame carried by surface_pose."""
    p = PointContact("f", "soft_finger", [0.1, 0.2, 0.3], [0, 2, 0])
    np.testing.assert_array_equal(p.frame_in_link(), frame_from_normal([0.1, 0.2, 0.3], [0, 1, 0]))
    np.testing.assert_array_equal(p.frame_in_link([0.3, 0.4]), p.frame_in_link())
    pose = se3.exp([0.1, -0.2, 0.3, 0.4, 0.5, -0.6])
    t = Torus(0.05, 0.02)
    s = SurfaceContact("f", "rolling", t, surface_pose=pose)
    a = np.array([[0.3, -0.2], [1.0, 2.0]])
    np.testing.assert_allclose(s.frame_in_link(a), pose @ t.contact_frame_pose(a), atol=0)
    with pytest.raises(ArgumentError, match="a surface contact's frame needs alpha_f"):
        s.frame_in_link()


@pytest.mark.parametrize(("make", "error", "match"), [
    (lambda: SurfaceContact("f", "rolling", None), ArgumentError,  # type: ignore[arg-type]
     "needs a finger surface, or a point and a normal"),
    (lambda: SurfaceContact("f", "rolling", "sphere"), ArgumentError,  # type: ignore[arg-type]
     "surface must be a dexkin Surface; got str"),
    (lambda: SurfaceContact("f", "rolling", Sphere(0.1), surface_pose=np.eye(3)), ShapeError,
     "surface_pose"),
    (lambda: PointContact("f", "soft_finger", None, [0, 0, 1]), ArgumentError,  # type: ignore[arg-type]
     "needs a finger surface, or a point and a normal"),
    (lambda: PointContact("f", "soft_finger", [0, 0, 0], [0, 0, 0]), ArgumentError,
     r"normal must be non-zero; got \[0.0, 0.0, 0.0\]"),
    (lambda: PointContact("f", "soft_finger", [0, 0, 0], [0, 0, 1], tangent=[0, 0, 0]),
     ArgumentError, "tangent must be non-zero"),
    (lambda: PointContact("f", "soft_finger", [0, 0, 0], [0, 0, 1], tangent=[1, 0, 1]),
     ArgumentError, "tangent must be perpendicular to the normal"),
    (lambda: PointContact("f", "soft_finger", [0, 0], [0, 0, 1]), ShapeError, "point"),
])
def test_bad_contacts_raise_value_or_lookup_errors(make, error, match) -> None:
    """Argument errors are ValueErrors, and DexkinErrors."""
    with pytest.raises(error, match=match) as info:
        make()
    assert isinstance(info.value, DexkinError) and isinstance(info.value, ValueError)
