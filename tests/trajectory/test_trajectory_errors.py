"""Trajectory file errors: bad arguments are ValueErrors, a missing file a LookupError
(issue 14, item 4); messages as before."""

from __future__ import annotations

from typing import get_args

import numpy as np
import pytest

from dexkin.exceptions import ArgumentError, DexkinError, NotFoundError
from dexkin.trajectory import Trajectory
from dexkin.trajectory.trajectory import TRAJECTORY_FORMATS, TrajectoryFormat


def _one_sample() -> Trajectory:
    z = np.zeros((1, 0))
    return Trajectory(np.zeros(1), z, np.eye(4)[None], np.eye(4)[None, None], np.zeros((1, 1, 3)),
                      np.zeros((1, 1, 3)), np.zeros((1, 1, 5)), np.zeros((1, 1, 2), int),
                      np.zeros(1), np.zeros(1), z)


def test_the_format_alias_is_the_formats_accepted(tmp_path) -> None:
    assert get_args(TrajectoryFormat) == TRAJECTORY_FORMATS
    tr = _one_sample()
    for fmt in get_args(TrajectoryFormat):
        assert tr.save(tmp_path / f"t.{fmt}", fmt=fmt).exists()
    with pytest.raises(ValueError, match=r"unknown trajectory format 'xml'; use npz, json or csv"
                       ) as info:
        tr.save(tmp_path / "t.xml")
    assert isinstance(info.value, ArgumentError)


def test_reading_errors(tmp_path) -> None:
    with pytest.raises(LookupError, match="no such trajectory file") as info:
        Trajectory.load(tmp_path / "missing.npz")
    assert isinstance(info.value, NotFoundError) and isinstance(info.value, DexkinError)
    with pytest.raises(ValueError, match="is not a regular file"):
        Trajectory.load(tmp_path)
    (tmp_path / "t.csv").write_text("t\n0\n")
    with pytest.raises(ValueError, match="CSV trajectories are for spreadsheets"):
        Trajectory.load(tmp_path / "t.csv")
    (tmp_path / "g.npz").write_bytes(b"garbage")
    with pytest.raises(ValueError, match="is not a dexkin trajectory file"):
        Trajectory.load(tmp_path / "g.npz")
