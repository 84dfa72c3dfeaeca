"""docs/conventions.md quotes named tolerances as ``NAME = value``; each must be the code's value.

(Issue 14, item 5: the page said ``SMALL_ANGLE = 1e-3`` while the code used 1e-2.)
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from dexkin import _numerics

DOC = Path(__file__).resolve().parents[1] / "docs" / "conventions.md"
QUOTED = re.findall(r"`([A-Z][A-Z0-9_]+) = ([^`]+)`", DOC.read_text(encoding="utf-8"))


def test_the_page_quotes_constants() -> None:
    names = {n for n, _ in QUOTED}
    assert {"SMALL_ANGLE", "NEAR_PI_ANGLE", "QUATERNION_NORM_TOL", "CLOSURE_TOL",
            "RANK_RTOL"} <= names


@pytest.mark.parametrize(("name", "value"), QUOTED, ids=[n for n, _ in QUOTED])
def test_each_quoted_constant_is_the_code_value(name: str, value: str) -> None:
    assert name in _numerics.__all__, f"{name} is not a named tolerance of dexkin._numerics"
    assert getattr(_numerics, name) == float(value)


def test_the_angle_branches_switch_where_the_page_says() -> None:
    """so3's Taylor branch is taken below SMALL_ANGLE and log's near-π branch within
    NEAR_PI_ANGLE of π: exp/log round trips hold to 1e-13 just below and at each switch."""
    import numpy as np

    from dexkin.lie import so3

    axis = np.array([0.36, -0.48, 0.8])
    for theta in (np.nextafter(_numerics.SMALL_ANGLE, 0), _numerics.SMALL_ANGLE,
                  np.pi - _numerics.NEAR_PI_ANGLE, np.nextafter(np.pi - _numerics.NEAR_PI_ANGLE,
                                                                np.pi)):
        w = theta * axis
        np.testing.assert_allclose(so3.log(so3.exp(w)), w, rtol=0, atol=1e-13)
