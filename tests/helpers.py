"""Helpers shared by several test folders (tests/ is on pytest's pythonpath)."""

from __future__ import annotations

import numpy as np

from dexkin.fingers import FreeFinger, Joint, SerialChain
from dexkin.grasp import Grasp, GraspState, SurfaceContact
from dexkin.lie import se3
from dexkin.surfaces import Ellipsoid, Sphere, Torus


def six_joint_finger(name: str, base_x: float) -> SerialChain:
    """A 6-joint arm (RRR wrist-like plus offsets, one prismatic joint) on the palm."""
    joints = [
        Joint("revolute", [0, 0, 1], [0, 0, 0]),
        Joint("revolute", [0, 1, 0], [0, 0, 0.05]),
        Joint("prismatic", [0, 0, 1]),
        Joint("revolute", [1, 0, 0], [0, 0, 0.25]),
        Joint("revolute", [0, 1, 0], [0, 0, 0.25]),
        Joint("revolute", [0, 0, 1], [0, 0, 0.25]),
    ]
    tip = se3.from_rotation_translation(np.eye(3), [0, 0, 0.3])
    base = se3.from_rotation_translation(np.eye(3), [base_x, 0, 0])
    return SerialChain(joints, tip=tip, base=base, name=name)


def articulated_grasp() -> tuple[Grasp, np.ndarray, np.ndarray]:
    """An ellipsoid held by a 6-joint finger with a toroidal tip (pure rolling) and a free
    spherical fingertip (rolling with spin); returns (grasp, object pose, eta)."""
    fingers = [six_joint_finger("arm", -0.2), FreeFinger("tip")]
    tip_pose = se3.from_rotation_translation(np.eye(3), [0, 0, 0.02])
    contacts = [
        SurfaceContact("arm", "pure_rolling", surface=Torus(0.05, 0.02), surface_pose=tip_pose),
        SurfaceContact("tip", "rolling", surface=Sphere(0.03)),
    ]
    obj_surf_pose = se3.exp(np.array([0.01, 0.0, -0.02, 0.1, 0.2, 0.0]))
    grasp = Grasp(fingers, contacts, object_surface=Ellipsoid(0.12, 0.1, 0.08),
                  object_surface_pose=obj_surf_pose)
    g_po = se3.exp(np.array([0.0, 0.05, 0.42, 0.2, -0.1, 0.3]))
    eta = np.array([[0.3, 2.8, 0.4, 0.3, 0.5], [-0.2, 0.3, 0.1, -0.4, 1.2]])
    return grasp, g_po, eta


def advance(grasp, state: GraspState, theta_dot: np.ndarray, V_tilde: np.ndarray, h: float):
    """Move every variable of the system for time h at the given velocities (first order on
    the manifolds): chain joints θ + h θ̇, free fingertips g exp(h V^b), the object
    g_po exp(h V^b_po), contact coordinates η + h J_gc η̇_gc."""
    kin = grasp.kinematics(state)
    configs = []
    for f in grasp.fingers:
        cfg = state.finger_configs[grasp.fingers.index(f)]
        td = theta_dot[grasp.columns(f.name)]
        configs.append(cfg @ se3.exp(h * td) if isinstance(f, FreeFinger) else cfg + h * td)
    g_po = state.object_pose @ se3.exp(h * V_tilde[:6])
    eta = state.eta.copy()
    col = 6
    for k, c in enumerate(grasp.contacts):
        d = c.model.dim
        eta[k] += h * kin.J_gc(k) @ V_tilde[col:col + d]
        col += d
    return GraspState(g_po, tuple(configs), eta)


def section3_grasp():
    """The paper's Section 3 grasp: a unit ball, two free spherical fingertips (radius 0.2),
    pure rolling, contacts at α_o = (0, 0) and (0, 2π/3); returns (grasp, state)."""
    fingers = [FreeFinger("left"), FreeFinger("right")]
    contacts = [SurfaceContact(f, "pure_rolling", surface=Sphere(0.2)) for f in ("left", "right")]
    g = Grasp(fingers, contacts, object_surface=Sphere(1.0))
    eta = np.array([[0, 0, 0, 0, 0], [0, 2 * np.pi / 3, 0, 0, 0]], float)
    return g, g.state(np.eye(4), eta=eta)


def three_joint_hand():
    """Two 3-joint fingers (x, y translation and a turn about z) with spherical tips touching a
    unit ball: not manipulable (rank J_f = 6 < 12); returns (grasp, state)."""
    fingers, contacts = [], []
    for i, x in enumerate((1.2, -1.2)):
        joints = [Joint("prismatic", [1, 0, 0]), Joint("prismatic", [0, 1, 0]),
                  Joint("revolute", [0, 0, 1], [0, 0, 0])]
        R = np.eye(3) if x < 0 else np.diag([-1.0, -1.0, 1.0])
        fingers.append(SerialChain(joints, base=se3.from_rotation_translation(R, [x, 0, 0]),
                                   name=f"f{i}"))
        contacts.append(SurfaceContact(f"f{i}", "pure_rolling", surface=Sphere(0.2)))
    g = Grasp(fingers, contacts, object_surface=Sphere(1.0))
    return g, g.state(np.eye(4), [np.zeros(3), np.zeros(3)])


def two_fingertip_ball():
    """A unit ball between two free spherical fingertips (radius 0.2), pure rolling, at a
    generic contact configuration; returns (grasp, state)."""
    fingers = [FreeFinger("left"), FreeFinger("right")]
    contacts = [SurfaceContact(f, "pure_rolling", surface=Sphere(0.2)) for f in ("left", "right")]
    g = Grasp(fingers, contacts, object_surface=Sphere(1.0))
    eta = np.array([[0.1, 0.0, 0.2, 0.3, 0.0], [-0.2, 2.5, 0.1, -0.4, 0.7]])
    return g, g.state(np.eye(4), eta=eta)


#: A two-fingertip scenario and a goal for it, as text (the planning CLI tests write them out).
PLAN_SCENARIO = """\
object:
  surface: {type: sphere, radius: 1.0}
fingers:
  - {name: left,  type: free, surface: {type: sphere, radius: 0.2}}
  - {name: right, type: free, surface: {type: sphere, radius: 0.2}}
contacts:
  - {finger: left,  model: pure_rolling, eta: {alpha_o: [0.1, 0], alpha_f: [0, 0], psi: 0}}
  - {finger: right, model: pure_rolling, eta: {alpha_o: [-0.1, 3.0], alpha_f: [0, 0], psi: 0.2}}
"""
PLAN_GOAL = """\
object_pose: {position: [0.1, 0.0, -0.2], rotation: {rpy: [0.0, 0.3, 0.2]}}
contacts:
  - {alpha_o: [0.3, 0.2]}
  - null
"""


def mujoco_body_error(model, fingers, thetas, q: np.ndarray) -> float:
    """Largest difference between dexkin's body poses and body Jacobians and MuJoCo's.

    ``model`` a :class:`dexkin.fingers.mjcf.MjcfModel`, ``fingers`` its hand, ``thetas`` one
    ``(N, dof)`` array per finger and ``q (N, nq)`` the same configurations as MuJoCo's qpos.
    MuJoCo's side: ``mj_kinematics`` poses and ``mj_jacBody`` spatial Jacobians rotated into the
    body frame (a body twist), times the finger's coupling A (``q = b + A θ``).
    """
    import mujoco

    m = model.model
    d = mujoco.MjData(m)
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    worst = 0.0
    for f, th in zip(fingers, thetas, strict=True):
        dofs = [int(m.joint(nm).dofadr[0]) for nm in f.moving_joint_names]
        A = np.asarray(f.coupling)
        bodies = [b for b in f.body_names if f.body_frame(b)[0] > 0]
        poses = {b: f.body_pose(th, b) for b in bodies}
        jacs = {b: f.body_jacobian_of(th, b) for b in bodies}
        for i in range(len(q)):
            d.qpos[:] = q[i]
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)  # mj_jacBody needs the com-based quantities
            for b in bodies:
                bid = model.body_id(b)
                g = np.eye(4)
                g[:3, :3], g[:3, 3] = d.xmat[bid].reshape(3, 3), d.xpos[bid]
                worst = max(worst, float(np.abs(poses[b][i] - g).max()))
                mujoco.mj_jacBody(m, d, jacp, jacr, bid)
                R = g[:3, :3]
                J_body = np.vstack([R.T @ jacp[:, dofs], R.T @ jacr[:, dofs]]) @ A
                worst = max(worst, float(np.abs(jacs[b][i] - J_body).max()))
    return worst


def rolled_object_twist(grasp: Grasp, V_wanted: np.ndarray):
    """An ``"object"``-mode input of :func:`dexkin.trajectory.simulate`: at each state, the
    projection of the object twist ``V_wanted`` onto the twists the hand can roll (those whose
    contact velocities G^T V lie in the range of J_h)."""
    from scipy.linalg import null_space, orth

    def rolled(t: float, state: GraspState) -> np.ndarray:
        k = grasp.kinematics(state)
        U = orth(k.J_h)
        N = null_space((np.eye(U.shape[0]) - U @ U.T) @ k.G.T)
        return N @ (N.T @ V_wanted)
    return rolled


def short_two_tip_roll():
    """Two free fingertips ``a``, ``b`` (radius 0.2, pure rolling) on a unit ball, rolled for
    0.1 s in two steps; returns (grasp, start state, trajectory)."""
    from dexkin.trajectory import SimulationOptions, simulate

    fingers = [FreeFinger("a"), FreeFinger("b")]
    contacts = [SurfaceContact(f, "pure_rolling", surface=Sphere(0.2)) for f in ("a", "b")]
    g = Grasp(fingers, contacts, object_surface=Sphere(1.0))
    st = g.state(np.eye(4), eta=np.array([[0.0, 0.0, 0, 0, 0], [0.0, 2.0, 0, 0, 0]]))
    tr = simulate(g, st, "dextrous", np.r_[np.zeros(5), 0.3, np.zeros(4)], 0.1,
                  options=SimulationOptions(steps=2))
    return g, st, tr


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free now (for a test server)."""
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def node_pose(viewer, name: str) -> np.ndarray:
    """``(4, 4)`` pose of the viser scene node ``name`` of a dexkin viewer (quaternion wxyz)."""
    from scipy.spatial.transform import Rotation

    h = viewer.server.scene.get_handle_by_name(name)
    assert h is not None, name
    w, x, y, z = np.asarray(h.wxyz, dtype=np.float64)
    g = np.eye(4)
    g[:3, :3] = Rotation.from_quat([x, y, z, w]).as_matrix()
    g[:3, 3] = h.position
    return g


def rolled_then_gait_step(gait_options=None):
    """examples/gait_four_finger_sphere.yaml rolled for 0.2 s (projected joint velocities, 4
    steps), then a gait step of the middle finger to the ball's point along (0.55, 0, 0.83) in
    the palm frame; returns (grasp, roll trajectory, state after the roll, the GaitStep, the
    PhasedPlan roll → lift → move → place)."""
    from pathlib import Path

    from dexkin.app import build_scenario
    from dexkin.io import load_scenario
    from dexkin.planning.gait import gait_step
    from dexkin.planning.phases import PhasedPlan, roll_phase
    from dexkin.trajectory import SimulationOptions, simulate

    path = Path(__file__).resolve().parents[1] / "examples" / "gait_four_finger_sphere.yaml"
    built = build_scenario(load_scenario(path))
    grasp = built.grasp
    tr = simulate(grasp, built.state, "projected_joint", np.tile([0.3, 0.2, 0.1, 0.1], 4), 0.2,
                  options=SimulationOptions(steps=4))
    state = grasp.state(tr.object_pose[-1], [tr.theta[-1, 4 * i:4 * i + 4] for i in range(4)])
    d = np.array([0.55, 0.0, 0.83]) / np.linalg.norm([0.55, 0.0, 0.83])
    target = grasp.object_surface.project(0.03 * state.object_pose[:3, :3].T @ d)
    step = gait_step(grasp, state, "middle", target, t_start=float(tr.t[-1]),
                     options=gait_options)
    phase, samples = roll_phase(tr)
    plan = PhasedPlan((phase,), (samples,), tuple(f.name for f in grasp.fingers),
                      tuple(c.finger for c in grasp.contacts)).then(step.plan)
    return grasp, tr, state, step, plan


def mesh_tip_scenario(tmp_path, subdivisions: int = 3):
    """examples/hand_three_finger_sphere.yaml with the fingertip spheres (radius 0.01) of the
    shipped three-finger URDF replaced by an icosphere mesh (collision origin turned 30° so that
    the mesh chart, anchored at its top z, faces the contact); returns the scenario's path."""
    import re
    from pathlib import Path

    import trimesh

    root = Path(__file__).resolve().parents[1]
    src = (root / "src/dexkin/data/hands/three_finger.urdf").read_text()
    text, n = re.subn(r'(<collision name="f\d_tip_pad">\s*)<origin[^>]*/>(\s*<geometry>)'
                      r'<sphere radius="0.01"/>',
                      r'\1<origin rpy="0 0.5235987755982988 0"/>\2<mesh filename="tip.stl"/>',
                      src)
    assert n == 3
    (tmp_path / "hand.urdf").write_text(text)
    trimesh.creation.icosphere(subdivisions=subdivisions, radius=0.01).export(
        tmp_path / "tip.stl")
    scn = (root / "examples/hand_three_finger_sphere.yaml").read_text()
    (tmp_path / "scn.yaml").write_text(
        scn.replace("../src/dexkin/data/hands/three_finger.urdf", "hand.urdf"))
    return tmp_path / "scn.yaml"


def assert_any_three_hold(grasp, state) -> None:
    """Every finger of a 4-contact grasp can be lifted: the other three contacts are force
    closure, and the gait step's holding margin equals force_closure called directly on their
    frames (object frame) with their friction models."""
    from dexkin.lie import se3
    from dexkin.planning.gait import holding_margin
    from dexkin.stability import ContactSystem, force_closure, friction_models

    kin = grasp.kinematics(state)
    models = friction_models(grasp.contacts)
    for k, fin in enumerate(grasp.fingers):
        keep = [j for j in range(grasp.m) if j != k]
        frames = se3.inverse(state.object_pose) @ kin.g_palm_contact[keep]
        direct = force_closure(ContactSystem.from_frames(frames, [models[j] for j in keep]))
        fc = holding_margin(grasp, state, fin.name)
        assert bool(fc.force_closure) and float(fc.margin) > 0
        np.testing.assert_allclose(float(fc.margin), float(direct.margin), rtol=1e-9)
