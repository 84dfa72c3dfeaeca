"""MJCF fingers in grasps: the shipped hand scenarios rebuilt with fingers and fingertip
surfaces imported from MuJoCo's compilation of the same URDF give the same analysis (every
number of ``analyze(...).as_dict()``, and G, J_h) as the URDF scenario."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="MJCF import needs MuJoCo: pip install "
                                               "'dexkin[mujoco]'")
pytest.importorskip("yourdfpy", reason="the URDF scenarios need yourdfpy")

from dexkin.app import analyze, build_scenario  # noqa: E402
from dexkin.app.scenario import BuiltScenario  # noqa: E402
from dexkin.fingers import MjcfFinger, hand_from_mjcf, shipped_hand_path  # noqa: E402
from dexkin.grasp import Grasp, SurfaceContact  # noqa: E402
from dexkin.io import load_scenario  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
CASES = [("hand_three_finger_sphere.yaml", "three_finger"),
         ("hand_four_finger_cylinder.yaml", "four_finger_16dof"),
         ("hand_four_finger_ellipsoid.yaml", "four_finger_16dof")]


def _compiled(hand: str):
    text = shipped_hand_path(hand).read_text()
    text = re.sub(r"(<robot[^>]*>)", r'\1<mujoco><compiler fusestatic="false"/></mujoco>',
                  text, count=1)
    return mujoco.MjModel.from_xml_string(text)


def _numbers(x, path=""):
    """Every number of a nested dict/list, by its key path (strings and None kept as is)."""
    if isinstance(x, dict):
        return {k: v for key, val in x.items() for k, v in _numbers(val, f"{path}.{key}").items()}
    if isinstance(x, list | tuple):
        return {k: v for i, val in enumerate(x) for k, v in _numbers(val, f"{path}[{i}]").items()}
    if isinstance(x, np.ndarray):
        return _numbers(x.tolist(), path)
    return {path: x}


@pytest.mark.parametrize(("example", "hand"), CASES)
def test_mjcf_hand_gives_the_same_analysis(example, hand):
    built = build_scenario(load_scenario(EXAMPLES / example))
    g = built.grasp
    fingers = hand_from_mjcf(_compiled(hand), "palm",
                             {f.name: f.tip_link for f in g.fingers},  # type: ignore[attr-defined]
                             base=g.fingers[0].base_link_pose)  # type: ignore[attr-defined]
    assert all(isinstance(f, MjcfFinger) for f in fingers)
    by_name = {f.name: f for f in fingers}
    contacts = []
    for c in g.contacts:
        fs = by_name[c.finger].collision_surface()
        contacts.append(SurfaceContact(c.finger, c.model, link=fs.link, surface=fs.surface,
                                       surface_pose=fs.pose, friction=c.friction, name=c.name))
    mj = Grasp(fingers, contacts, object_surface=g.object_surface,
               object_surface_pose=g.object_surface_pose)
    ref = analyze(built).as_dict()
    got = analyze(BuiltScenario(built.scenario, mj, built.state)).as_dict()
    a, b = _numbers(ref), _numbers(got)
    assert a.keys() == b.keys()
    n_float = 0
    for key, va in a.items():
        vb = b[key]
        if isinstance(va, float) and not isinstance(va, bool):
            n_float += 1
            assert vb == pytest.approx(va, rel=0, abs=1e-12), key
        else:
            assert va == vb, key
    assert n_float > 50
    ka, kb = built.kinematics(), BuiltScenario(built.scenario, mj, built.state).kinematics()
    np.testing.assert_allclose(kb.G, ka.G, rtol=0, atol=1e-12)
    np.testing.assert_allclose(kb.J_h, ka.J_h, rtol=0, atol=1e-12)
