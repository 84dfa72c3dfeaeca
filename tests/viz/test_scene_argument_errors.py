"""viz.scene's argument errors are ValueErrors (ArgumentError), messages unchanged."""

from __future__ import annotations

import pytest

from dexkin.exceptions import ArgumentError
from dexkin.viz import scene


def test_scene_argument_errors_are_value_errors() -> None:
    with pytest.raises(ValueError, match=r"draw_grasp needs a matplotlib 3-D axes "
                                         r"\(fig\.add_subplot\(projection='3d'\)\); got object"):
        scene.check_axes3d(object())
    with pytest.raises(ArgumentError, match="frame_scale must be a positive number; got 0"):
        scene._positive(0, "frame_scale")
    with pytest.raises(ValueError, match="velocity_scale must be a positive number; got nan"):
        scene._positive(float("nan"), "velocity_scale")
