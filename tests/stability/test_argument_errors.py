"""Bad arguments to dexkin.stability are ArgumentErrors (also ValueErrors), unknown measure names
NotFoundErrors (also LookupErrors); messages as before (issue 14, item 4)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from dexkin._validation import as_real_scalar, as_strict_int
from dexkin.exceptions import ArgumentError, DexkinError, NotFoundError
from dexkin.stability import (
    CONE_METHODS,
    DEFAULT_MEASURES,
    FRICTION_KINDS,
    MEASURES,
    SMOOTH_MEASURES,
    ClosureMethod,
    ConeKind,
    ContactFrictionModel,
    ContactSystem,
    FrictionKind,
    GradientMethod,
    HullNorm,
    QualityMeasure,
    ascend,
    ferrari_canny,
    force_closure,
    frames_from_normals,
    quality,
    quality_gradient,
    two_contact_force_closure,
)
from dexkin.surfaces import Sphere

ANG = np.array([0.3, 2.0, 4.1])
P = np.stack([np.cos(ANG), np.sin(ANG), 0.2 * np.ones(3)], axis=-1)
SOFT = ContactFrictionModel("soft_finger", 0.5, 0.05)
SYSTEM = ContactSystem.from_points(P, -P, SOFT)
A3 = np.array([[0.1, 0.3], [0.2, 2.4], [-0.1, 4.3]])

ARGUMENT: list[tuple[str, Callable[[], Any], str]] = [
    ("cone", lambda: force_closure(SYSTEM, cone="round"),  # type: ignore[arg-type]
     r"cone must be one of \['linearized', 'exact'\]; got 'round'"),
    ("norm", lambda: ferrari_canny(SYSTEM, norm="l2"),  # type: ignore[arg-type]
     r"norm must be 'l1' or 'linf'; got 'l2'"),
    ("outer", lambda: ferrari_canny(SYSTEM, outer=1),  # type: ignore[arg-type]
     r"outer must be True or False; got 1"),
    ("friction with a system", lambda: force_closure(SYSTEM, SOFT),
     r"a ContactSystem carries its own friction models and length"),
    ("three contacts for the chord test", lambda: two_contact_force_closure(SYSTEM),
     r"two_contact_force_closure needs exactly 2 contacts; got 3"),
    ("zero normals", lambda: frames_from_normals(P, np.zeros((3, 3))),
     r"normal"),
    ("gradient method", lambda: quality_gradient(Sphere(1.0), A3, SOFT, "sigma_min",
                                                 method="symbolic"),  # type: ignore[arg-type]
     r"method must be 'auto', 'analytic' or 'finite_difference'; got 'symbolic'"),
    ("analytic margin", lambda: quality_gradient(Sphere(1.0), A3, SOFT, "margin",
                                                 method="analytic"),
     r"'margin' has no analytic gradient"),
    ("armijo", lambda: ascend(Sphere(1.0), A3, SOFT, "sigma_min", armijo=1.5),
     r"armijo must lie in \(0, 1\); got 1.5"),
    ("tol", lambda: force_closure(SYSTEM, tol=-1.0), r"tol must be a finite number ≥ 0; got -1.0"),
]


@pytest.mark.parametrize(("label", "call", "match"), ARGUMENT, ids=[a[0] for a in ARGUMENT])
def test_bad_arguments_are_value_errors(label: str, call: Callable[[], Any], match: str) -> None:
    with pytest.raises(ValueError, match=match) as info:
        call()
    assert isinstance(info.value, DexkinError)


def test_unknown_measures_are_lookup_errors() -> None:
    with pytest.raises(LookupError, match=r"unknown quality measure\(s\) \['eps'\]") as info:
        quality(SYSTEM, ["eps"])  # type: ignore[list-item]
    assert isinstance(info.value, NotFoundError)
    with pytest.raises(NotFoundError, match=r"unknown quality measure 'eps' for contacts on a "):
        quality_gradient(Sphere(1.0), A3, SOFT, "eps")  # type: ignore[arg-type]


def test_the_shared_scalar_checks_raise_argument_errors() -> None:
    """dexkin._validation.as_real_scalar / as_strict_int (were stability._checks)."""
    with pytest.raises(ArgumentError, match=r"step must be a finite number > 0; got 0.0"):
        as_real_scalar(0.0, "step", low=0.0, strict=True)
    with pytest.raises(ArgumentError, match=r"n must be an integer ≥ 3 and ≤ 9; got 4.0"):
        as_strict_int(4.0, "n", low=3, high=9)
    assert as_real_scalar(np.float32(0.5), "x", low=0.0) == 0.5
    assert as_strict_int(np.int8(4), "n", low=3) == 4


def test_each_literal_alias_lists_the_values_accepted() -> None:
    """The Literal aliases and the tuples the code validates against hold the same strings."""
    from typing import get_args

    assert get_args(ConeKind) == CONE_METHODS
    assert set(get_args(ClosureMethod)) == {*CONE_METHODS, "planar", "form"}
    assert get_args(QualityMeasure) == MEASURES
    assert set(DEFAULT_MEASURES) <= set(MEASURES) and set(SMOOTH_MEASURES) <= set(MEASURES)
    assert get_args(FrictionKind) == FRICTION_KINDS
    assert get_args(HullNorm) == ("l1", "linf")
    assert get_args(GradientMethod) == ("auto", "analytic", "finite_difference")
    for m in get_args(GradientMethod):  # every value is accepted
        quality_gradient(Sphere(1.0), A3, SOFT, "sigma_min", method=m)
