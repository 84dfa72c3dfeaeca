"""Without the optional libraries, the physics helpers fail with a one-line install hint."""

from __future__ import annotations

import builtins

import numpy as np
import pytest

from dexkin.exceptions import MissingDependencyError
from dexkin.fingers import FreeFinger
from dexkin.grasp import Grasp, SurfaceContact
from dexkin.physics import compare_with_pinocchio, replay_mujoco
from dexkin.surfaces import Sphere
from dexkin.trajectory import Trajectory


@pytest.fixture
def without(monkeypatch):
    def hide(*names):
        real = builtins.__import__

        def fake(name, *args, **kwargs):
            if name.split(".")[0] in names:
                raise ImportError(f"No module named {name!r}")
            return real(name, *args, **kwargs)
        monkeypatch.setattr(builtins, "__import__", fake)
    return hide


def test_missing_mujoco(without) -> None:
    without("mujoco")
    g = Grasp([FreeFinger("f")], [SurfaceContact("f", "pure_rolling", surface=Sphere(0.01))],
              object_surface=Sphere(0.03))
    n = 2
    tr = Trajectory(t=np.arange(n, dtype=float), theta=np.zeros((n, 0)),
                    object_pose=np.tile(np.eye(4), (n, 1, 1)),
                    tip_pose=np.tile(np.eye(4), (n, 1, 1, 1)), contact_point=np.zeros((n, 1, 3)),
                    contact_normal=np.zeros((n, 1, 3)), eta=np.zeros((n, 1, 5)),
                    chart=np.zeros((n, 1, 2), dtype=np.int64), closure_residual=np.zeros(n),
                    residual_before_correction=np.zeros(n), theta_dot=np.zeros((n, 6)))
    with pytest.raises(MissingDependencyError, match=r"the MuJoCo replay needs MuJoCo: pip install "
                                          r"'dexkin\[mujoco\]'"):
        replay_mujoco(tr, g)


def test_missing_pinocchio(without) -> None:
    pytest.importorskip("yourdfpy", reason="URDF import needs yourdfpy")
    from dexkin.fingers import finger_from_urdf

    f = finger_from_urdf("dexkin:three_finger", "palm", "f1_tip")
    without("pinocchio")
    with pytest.raises(MissingDependencyError,
                       match=r"needs Pinocchio: pip install 'dexkin\[pinocchio\]'"):
        compare_with_pinocchio(f)
