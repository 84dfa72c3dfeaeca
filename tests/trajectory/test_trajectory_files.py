"""Trajectory files are data: bounded reads, no recursion blow-ups, no zip bombs (issue 13)."""

from __future__ import annotations

import zipfile

import numpy as np
import pytest

from dexkin.exceptions import DexkinError, ShapeError
from dexkin.trajectory import Event, Trajectory
from dexkin.trajectory import trajectory as trajectory_module


def test_deeply_nested_json_is_a_dexkin_error(tmp_path):
    p = tmp_path / "deep.json"
    p.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(DexkinError, match="not a dexkin trajectory file"):
        Trajectory.load(p)


def test_npz_expanding_beyond_the_bound_is_refused_before_decompression(tmp_path, monkeypatch):
    p = tmp_path / "bomb.npz"
    with zipfile.ZipFile(p, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("t.npy", b"\0" * 2_000_000)  # compresses to ~2 kB
    monkeypatch.setattr(trajectory_module, "MAX_TRAJECTORY_BYTES", 1_000_000)
    with pytest.raises(DexkinError, match="would expand to 2000000 bytes"):
        Trajectory.load(p)


def test_oversize_json_is_refused(tmp_path, monkeypatch):
    p = tmp_path / "big.json"
    p.write_text("{" + " " * 2000 + "}")
    monkeypatch.setattr(trajectory_module, "MAX_TRAJECTORY_BYTES", 1000)
    with pytest.raises(DexkinError, match=r"big\.json"):
        Trajectory.load(p)


def _arrays(n: int) -> dict[str, np.ndarray]:
    eye = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    return dict(t=np.linspace(0, 1, n), theta=np.zeros((n, 2)), object_pose=eye,
                tip_pose=eye[:, None], contact_point=np.zeros((n, 1, 3)),
                contact_normal=np.zeros((n, 1, 3)), eta=np.zeros((n, 1, 5)),
                chart=np.zeros((n, 1, 2), dtype=np.int64), closure_residual=np.zeros(n),
                residual_before_correction=np.zeros(n), theta_dot=np.zeros((n, 2)))


def test_trajectory_fields_are_validated():
    Trajectory(**_arrays(3))  # valid
    for key, bad in (("t", np.array([0, 1j, 2])), ("theta", np.full((3, 2), np.nan)),
                     ("eta", np.zeros((2, 1, 5))), ("chart", np.zeros((3, 1, 2)))):
        kw = _arrays(3)
        kw[key] = bad
        with pytest.raises(ShapeError, match=rf"Trajectory\.{key}"):
            Trajectory(**kw)


def test_event_fields_are_validated():
    assert Event(time=1, kind="joint_limit", detail="x").time == 1.0
    for t in (1j, float("nan"), "soon", None):
        with pytest.raises(ShapeError, match=r"Event\.time"):
            Event(time=t, kind="k", detail="d")  # type: ignore[arg-type]
