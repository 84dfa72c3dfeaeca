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
from dexkin.fingers import shipped_hand_path  # noqa: E402
from dexkin.fingers.mjcf import MjcfFinger, hand_from_mjcf  # noqa: E402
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


COUPLED_HAND = """
<mujoco><compiler angle="radian" boundmass="0.001" boundinertia="1e-9"/>
  <worldbody><body name="palm">
    <body name="a1" pos="0.03 0 0.01" euler="0 0 0.3">
      <joint name="a_abd" axis="1 0 0" range="-1 1"/>
      <body name="a2" pos="0 0 0.02"><joint name="a_flex" axis="0 1 0" pos="0 0 0.002"/>
        <body name="a3" pos="0 0.001 0.05"><joint name="a_dist" axis="0 1 0.1"/>
          <joint name="a_slide" type="slide" axis="0 0 1" range="0 0.005"/>
          <body name="a_tip" pos="0 0 0.03"><geom type="sphere" size="0.01" euler="1.57 0 0"/>
    </body></body></body></body>
    <body name="b1" pos="-0.03 0 0.01" euler="0 0 3.4"><joint name="b_abd" axis="1 0 0"/>
      <body name="b2" pos="0 0 0.02"><joint name="b_flex" axis="0 1 0"/>
        <body name="b3" pos="0 0 0.05"><joint name="b_dist" axis="0 1 0" ref="0.2"/>
          <body name="b_tip" pos="0 0 0.03"><geom type="capsule" size="0.01 0.01"/>
    </body></body></body></body>
  </body></worldbody>
  <tendon><fixed name="tb"><joint joint="b_flex" coef="1"/><joint joint="b_dist" coef="-1.3"/>
  </fixed></tendon>
  <equality><joint joint1="a_dist" joint2="a_flex" polycoef="0.05 0.7 0 0 0"/>
    <tendon tendon1="tb" polycoef="0.1 1 0 0 0"/></equality>
</mujoco>
"""


def test_coupled_mjcf_fingers_compiled_equal_reference():
    from dexkin.fast import CompiledGrasp
    from dexkin.fingers.mjcf import MjcfModel
    from dexkin.grasp import GraspState
    from dexkin.lie import se3, so3
    from dexkin.surfaces import Sphere

    fingers = MjcfModel.from_string(COUPLED_HAND).hand("palm", {"a": "a_tip", "b": "b_tip"})
    assert [f.is_coupled for f in fingers] == [True, True]
    contacts = []
    for f in fingers:
        fs = f.collision_surface()
        contacts.append(SurfaceContact(f.name, "soft_finger", link=fs.link, surface=fs.surface,
                                       surface_pose=fs.pose))
    grasp = Grasp(fingers, contacts, object_surface=Sphere(0.03))
    fast = CompiledGrasp(grasp)
    rng = np.random.default_rng(3)
    for _ in range(5):
        thetas = tuple(rng.uniform(-0.5, 0.5, f.dof) for f in fingers)
        g_po = se3.from_rotation_translation(so3.exp(rng.normal(size=3)), [0, 0, 0.1])
        eta = np.column_stack([rng.uniform(-1, 1, (2, 4)), rng.uniform(-3, 3, 2)])
        state = GraspState(g_po, thetas, eta)
        ref, got = grasp.kinematics(state), fast.evaluate_state(state)
        for name in ("J_f", "G", "J_h", "J_oc"):
            np.testing.assert_allclose(getattr(got, name), getattr(ref, name), rtol=0,
                                       atol=1e-12, err_msg=name)
        # The reference J_f is the fingers' own body Jacobians (coupled columns).
        np.testing.assert_allclose(ref.J_f[6:12, fingers[0].dof:],
                                   fingers[1].body_jacobian(thetas[1]), rtol=0, atol=1e-15)
