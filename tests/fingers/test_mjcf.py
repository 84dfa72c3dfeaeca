"""MJCF import: FK and Jacobians of imported fingers equal MuJoCo's own (mj_kinematics,
mj_jacBody, mj_jac) on random MJCF trees with couplings, the couplings satisfy MuJoCo's
equality constraints, and the shipped URDF hands converted to MJCF by MuJoCo give the same
kinematics as dexkin's URDF import."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="MJCF import needs MuJoCo: pip install "
                                               "'dexkin[mujoco]'")

from dexkin.fingers import SHIPPED_HANDS, shipped_hand_path  # noqa: E402
from dexkin.fingers.mjcf import MjcfFinger, MjcfModel, hand_from_mjcf  # noqa: E402
from dexkin.lie import se3, so3  # noqa: E402

TOL = 1e-12


def _vec(x: np.ndarray) -> str:
    return " ".join(repr(float(v)) for v in x)


def random_mjcf(seed: int) -> tuple[str, list[str]]:
    """A random MJCF finger: palm → mount → 4..6 bodies with 0..2 hinge/slide joints each
    (random axes, anchors, refs, ranges), a joint-less pad on a middle body, a jointed side
    branch, a joint equality (c0 + c1 x) and a fixed-tendon equality; the tip carries geoms.
    For odd seeds the palm floats (a free joint, set to random poses by mujoco_frames).

    Returns the text and the names of the bodies of the path below the palm.
    """
    rng = np.random.default_rng(seed)
    nb = int(rng.integers(4, 7))
    counts = rng.integers(0, 3, nb)
    counts[0] = max(counts[0], 1)
    while counts.sum() < 5:
        counts[rng.integers(nb)] += 1
    joints: list[str] = []

    def pose() -> str:
        q = rng.normal(size=4)
        return f'pos="{_vec(rng.uniform(-0.05, 0.05, 3))}" quat="{_vec(q / np.linalg.norm(q))}"'

    def joint_xml() -> str:
        name = f"j{len(joints)}"
        joints.append(name)
        kind = "hinge" if rng.random() < 0.7 else "slide"
        rng_attr = ""
        if rng.random() < 0.7:
            lo = float(rng.uniform(-1.5, -0.1))
            rng_attr = f' range="{lo!r} {float(rng.uniform(0.1, 1.5))!r}"'
        return (f'<joint name="{name}" type="{kind}" axis="{_vec(rng.normal(size=3))}" '
                f'pos="{_vec(rng.uniform(-0.03, 0.03, 3))}" ref="{float(rng.uniform(-0.3, 0.3))!r}"'
                f"{rng_attr}/>")

    bodies = [f"b{i}" for i in range(nb - 1)] + ["tip"]
    inner = ""
    for i in reversed(range(nb)):
        extra = ""
        if i == nb // 2:
            extra = (f'<body name="pad" {pose()}><geom type="sphere" size="0.004"/></body>'
                     f'<body name="side" {pose()}><joint name="side_j" axis="0 1 0"/>'
                     '<geom type="sphere" size="0.004"/></body>')
        if i == nb - 1:
            extra += ('<geom name="g_sphere" type="sphere" size="0.01" '
                      f'{pose()}/><geom type="capsule" size="0.008 0.02" {pose()}/>'
                      f'<geom type="box" size="0.01 0.015 0.02" {pose()}/>'
                      '<geom type="sphere" size="0.02" contype="0" conaffinity="0"/>')
        js = "".join(joint_xml() for _ in range(int(counts[i])))
        inner = (f'<body name="{bodies[i]}" {pose()}>{js}<geom type="sphere" size="0.005"/>'
                 f"{extra}{inner}</body>")
    # Joint names were made tip first; renumber them base first for readability.
    order = re.findall(r'<joint name="(j\d+)"', inner)
    mapping = {old: f"q{k}" for k, old in enumerate(order)}
    inner = re.sub(r'name="(j\d+)"', lambda mt: f'name="{mapping[mt.group(1)]}"', inner)
    names = [mapping[o] for o in order]
    # Couplings over distinct joints: a joint equality follower ← leader and a tendon on two
    # other joints (L − L0 = c0); at least one joint stays independent.
    pick = [names[i] for i in rng.permutation(len(names))[:4]]
    c0, c1 = float(rng.uniform(-0.2, 0.2)), float(rng.uniform(-1.5, 1.5))
    a0, a1 = rng.uniform(0.5, 2.0, 2) * rng.choice([-1, 1], 2)
    text = f"""<mujoco><compiler angle="radian"/><worldbody>
      <body name="palm" {pose()}>{"<freejoint/>" if seed % 2 else ""}
      <geom type="box" size="0.02 0.02 0.01"/>
      <body name="mount" {pose()}>{inner}</body></body></worldbody>
      <tendon><fixed name="ten"><joint joint="{pick[2]}" coef="{float(a0)!r}"/>
        <joint joint="{pick[3]}" coef="{float(a1)!r}"/></fixed></tendon>
      <equality><joint joint1="{pick[0]}" joint2="{pick[1]}" polycoef="{c0!r} {c1!r} 0 0 0"/>
        <tendon tendon1="ten" polycoef="{float(rng.uniform(-0.1, 0.1))!r} 1 0 0 0"/>
      </equality></mujoco>"""
    return text, bodies


def mujoco_frames(model: MjcfModel, finger: MjcfFinger, theta: np.ndarray,
                  bodies: list[str], points: np.ndarray):
    """MuJoCo's poses (in the base body frame) and body Jacobians of the bodies ``(N, B, …)``,
    the Jacobians of ``points`` (tip frame) on the tip body from mj_jac ``(N, 3, dof)``, and the
    equality residuals ``(N, n_eq)``, at q = b + A θ for each row of ``theta`` ``(N, dof)``."""
    m = model.model
    d = mujoco.MjData(m)
    jids = [m.joint(nm).id for nm in finger.moving_joint_names]
    adr, cols = m.jnt_qposadr[jids], m.jnt_dofadr[jids]
    bids = [model.body_id(bn) for bn in bodies]
    base, tip = model.body_id(finger.base_body), model.body_id(finger.tip_body)
    A = finger.coupling
    q = finger.full_configuration(theta)
    n = len(theta)
    G = np.zeros((n, len(bids), 4, 4))
    J = np.zeros((n, len(bids), 6, finger.dof))
    Jp = np.zeros((n, 3, finger.dof))
    eq = []
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    free = [int(m.jnt_qposadr[j]) for j in range(m.njnt) if m.jnt_type[j] == 0]
    rng = np.random.default_rng(0)
    for i in range(n):
        d.qpos[:] = m.qpos0
        for a in free:  # a floating palm: a random pose (the finger is relative to it)
            quat = rng.normal(size=4)
            d.qpos[a:a + 7] = [*rng.uniform(-1, 1, 3), *(quat / np.linalg.norm(quat))]
        d.qpos[adr] = q[i]
        mujoco.mj_fwdPosition(m, d)  # mj_kinematics, mj_comPos, tendons, constraints
        R0, p0 = d.xmat[base].reshape(3, 3), d.xpos[base]
        for k, bid in enumerate(bids):
            R = d.xmat[bid].reshape(3, 3)
            G[i, k, :3, :3] = R0.T @ R
            G[i, k, :3, 3] = R0.T @ (d.xpos[bid] - p0)
            G[i, k, 3, 3] = 1.0
            mujoco.mj_jacBody(m, d, jp, jr, bid)
            J[i, k, :3] = R.T @ jp[:, cols] @ A
            J[i, k, 3:] = R.T @ jr[:, cols] @ A
        Rt = d.xmat[tip].reshape(3, 3)
        mujoco.mj_jac(m, d, jp, None, d.xpos[tip] + Rt @ points[i], tip)
        Jp[i] = Rt.T @ jp[:, cols] @ A
        eq.append(d.efc_pos[d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY].copy())
    return G, J, Jp, np.array(eq)


N_SAMPLES = 1000


#: 6 random trees in the default run, 18 more with `-m slow`.
SEEDS = [*range(6), *(pytest.param(s, marks=pytest.mark.slow) for s in range(6, 24))]


@pytest.mark.parametrize("seed", SEEDS)
def test_random_trees_match_mujoco(seed):
    text, bodies = random_mjcf(seed)
    model = MjcfModel.from_string(text, source=f"random {seed}")
    finger = model.finger("palm", "tip", base=None)
    assert finger.is_coupled and finger.full_chain.dof == finger.dof + 2
    assert set(finger.body_names) >= set(bodies) | {"palm", "mount"}
    rng = np.random.default_rng(100 + seed)
    frames = [*bodies, "pad"]  # the tip is frames[-2]
    theta = rng.uniform(-1.0, 1.0, (N_SAMPLES, finger.dof))
    points = rng.uniform(-0.02, 0.02, (N_SAMPLES, 3))
    g_mj, J_mj, Jp_mj, eq = mujoco_frames(model, finger, theta, frames, points)
    assert eq.shape == (N_SAMPLES, 2) and np.abs(eq).max() < TOL  # q = b + Aθ satisfies them
    for i, bn in enumerate(frames):
        np.testing.assert_allclose(finger.body_pose(theta, bn), g_mj[:, i], rtol=0, atol=TOL)
        np.testing.assert_allclose(finger.body_jacobian_of(theta, bn), J_mj[:, i], rtol=0,
                                   atol=TOL)
    # The tip frame is the tip body's frame; a point fixed on it moves with v + ω × p.
    np.testing.assert_allclose(finger.forward_kinematics(theta), g_mj[:, -2], rtol=0, atol=TOL)
    Jb = finger.body_jacobian(theta)
    np.testing.assert_allclose(Jb[:, :3] - so3.hat(points) @ Jb[:, 3:], Jp_mj, rtol=0,
                               atol=TOL)
    # Batched evaluation equals the single one.
    np.testing.assert_allclose(finger.body_jacobian(theta[3]), Jb[3], rtol=0, atol=1e-15)


def test_limits_and_names_follow_the_model():
    text, _ = random_mjcf(4)
    model = MjcfModel.from_string(text)
    f = model.finger("palm", "tip")
    m = model.model
    for (lo, hi), nm in zip(f.joint_limits, f.joint_names, strict=True):
        j = m.joint(nm)
        if m.jnt_limited[j.id]:
            assert (lo, hi) == tuple(m.jnt_range[j.id])
        else:
            assert (lo, hi) == (-np.inf, np.inf)
    assert len(f.moving_joint_names) == m.njnt - 1  # every joint but the side branch's
    assert f.num_links == f.full_chain.dof + 1
    # θ read back from MuJoCo's qpos (joints off the path elsewhere).
    theta = np.random.default_rng(0).uniform(-1, 1, (4, f.dof))
    qpos = np.tile(np.asarray(m.qpos0) + 0.5, (4, 1))
    for nm, col in zip(f.moving_joint_names, f.full_configuration(theta).T, strict=True):
        qpos[:, m.joint(nm).qposadr[0]] = col
    np.testing.assert_array_equal(f.theta_from_qpos(qpos), theta)
    np.testing.assert_array_equal(f.qpos_addresses,
                                  [m.joint(nm).qposadr[0] for nm in f.moving_joint_names])
    # θ = 0 puts the independent joints at qpos 0 (not at their ref).
    q = f.full_configuration(np.zeros(f.dof))
    for nm, v in zip(f.moving_joint_names, q, strict=True):
        if nm in f.joint_names:
            assert v == 0.0


def _urdf_through_mujoco(name: str, folder: Path) -> tuple[object, Path]:
    """MuJoCo's compiled model of a shipped URDF hand (static bodies kept, not fused) and the
    MJCF file MuJoCo writes of it (mj_saveLastXML)."""
    text = shipped_hand_path(name).read_text()
    text = re.sub(r"(<robot[^>]*>)", r'\1<mujoco><compiler fusestatic="false"/></mujoco>',
                  text, count=1)
    m = mujoco.MjModel.from_xml_string(text)
    out = folder / f"{name}.xml"
    mujoco.mj_saveLastXML(str(out), m)
    return m, out


TIPS = {"three_finger": ["f1_tip", "f2_tip", "f3_tip"],
        "four_finger_16dof": ["index_tip", "middle_tip", "ring_tip", "thumb_tip"]}

#: MuJoCo writes MJCF numbers with 6 significant digits ("0.0606218", "0.707107"), so the
#: saved file describes the hand to ~1e-7 only; the compiled model is compared to 1e-12.
SAVED_XML_TOL = 1e-6


@pytest.mark.parametrize("hand", SHIPPED_HANDS)
def test_shipped_urdf_hands_through_mujoco(hand, tmp_path):
    pytest.importorskip("yourdfpy")
    from dexkin.fingers import hand_from_urdf

    compiled, path = _urdf_through_mujoco(hand, tmp_path)
    g_palm = se3.from_rotation_translation(so3.exp([0.1, -0.2, 0.3]), [0.01, 0.02, -0.03])
    ur = hand_from_urdf(f"dexkin:{hand}", "palm", TIPS[hand], base=g_palm)
    rng = np.random.default_rng(5)
    # The compiled model, the URDF file compiled by load_mjcf, MuJoCo's saved MJCF file.
    sources = ((compiled, TOL), (shipped_hand_path(hand), TOL), (path, SAVED_XML_TOL))
    for source, tol in sources:
        mj = hand_from_mjcf(source, "palm", TIPS[hand], base=g_palm)
        for fm, fu in zip(mj, ur, strict=True):
            assert fm.joint_names == fu.joint_names
            np.testing.assert_allclose(fm.joint_limits, fu.joint_limits, rtol=0, atol=tol)
            lo, hi = fu.joint_limits.T
            theta = rng.uniform(lo, hi, (200, fu.dof))
            np.testing.assert_allclose(fm.forward_kinematics(theta),
                                       fu.forward_kinematics(theta), rtol=0, atol=tol)
            np.testing.assert_allclose(fm.body_jacobian(theta), fu.body_jacobian(theta),
                                       rtol=0, atol=tol)
            for link in fu.link_names:
                np.testing.assert_allclose(fm.body_pose(theta, link),
                                           fu.urdf_link_pose(theta, link), rtol=0, atol=tol)
                np.testing.assert_allclose(fm.body_jacobian_of(theta, link),
                                           fu.urdf_link_jacobian(theta, link), rtol=0, atol=tol)
            sm, su = fm.collision_surface(), fu.collision_surface()
            assert type(sm.surface) is type(su.surface) and sm.link == su.link is None
            assert abs(sm.surface.radius - su.surface.radius) <= tol
            np.testing.assert_allclose(sm.pose, su.pose, rtol=0, atol=tol)
