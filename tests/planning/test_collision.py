"""planning.collision: capsules of the hand, signed distances to the object and between fingers.

References: closed forms (parallel, crossing, point segments), dense sampling of the segments,
scipy's bounded minimisation, trimesh's closest points on the same convex hull; batches are
checked equal to loops.
"""

from __future__ import annotations

import itertools
import sys

import numpy as np
import pytest
from scipy.optimize import minimize

from dexkin.exceptions import ArgumentError, MissingDependencyError, ShapeError
from dexkin.lie import se3
from dexkin.planning import collision
from dexkin.planning.collision import (
    Clearance,
    FingerCapsules,
    clearance,
    finger_capsules,
    segment_distance,
)


def _built(path: str):
    from dexkin.app import build_scenario
    from dexkin.io import load_scenario

    return build_scenario(load_scenario(path))


@pytest.fixture(scope="module")
def sphere_hand():
    return _built("examples/hand_three_finger_sphere.yaml")


@pytest.fixture(scope="module")
def cylinder_hand():
    return _built("examples/hand_four_finger_cylinder.yaml")


@pytest.fixture(scope="module")
def chain_hand():
    return _built("examples/three_finger_sphere.yaml")


def _seg_min(a0, a1, b0, b1) -> float:
    """min over (s, t) in [0, 1]² of |a(s) − b(t)|: a dense grid, then L-BFGS-B from its best."""
    s = np.linspace(0, 1, 41)
    A = a0 + s[:, None] * (a1 - a0)
    B = b0 + s[:, None] * (b1 - b0)
    D = np.linalg.norm(A[:, None] - B[None], axis=-1)
    i, j = np.unravel_index(np.argmin(D), D.shape)

    def f(x):
        return float(np.sum((a0 + x[0] * (a1 - a0) - b0 - x[1] * (b1 - b0)) ** 2))

    res = minimize(f, [s[i], s[j]], bounds=[(0, 1), (0, 1)], method="L-BFGS-B",
                   options={"ftol": 1e-16, "gtol": 1e-14})
    return float(min(np.sqrt(res.fun), D[i, j]))


# ----------------------------------------------------------------------------- closed forms


def test_parallel_segments() -> None:
    h = 0.3
    # overlapping: the offset
    assert segment_distance([0, 0, 0], [1, 0, 0], [0.5, h, 0], [2, h, 0]) == pytest.approx(h)
    # collinear-parallel but disjoint: end to end
    d = segment_distance([0, 0, 0], [1, 0, 0], [1.5, h, 0], [2, h, 0])
    assert d == pytest.approx(np.hypot(0.5, h))
    # anti-parallel, identical lines
    assert segment_distance([0, 0, 0], [1, 0, 0], [3, 0, 0], [2, 0, 0]) == pytest.approx(1.0)


def test_crossing_and_skew_segments() -> None:
    h = 0.25
    assert segment_distance([-1, 0, 0], [1, 0, 0], [0, -1, h], [0, 1, h]) == pytest.approx(h)
    # skew, closest points outside one segment: clamped to its end
    d = segment_distance([-1, 0, 0], [1, 0, 0], [2, -1, h], [2, 1, h])
    assert d == pytest.approx(np.hypot(1.0, h))
    # intersecting
    assert segment_distance([-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0]) == pytest.approx(0.0)


def test_points() -> None:
    p, q = np.array([0.2, 0.3, 0.4]), np.array([1.0, -1.0, 0.5])
    assert segment_distance(p, p, q, q) == pytest.approx(np.linalg.norm(p - q))
    # point against a segment: perpendicular foot, and the nearer end beyond it
    assert segment_distance([0, 0, 0], [2, 0, 0], [1, 1, 0], [1, 1, 0]) == pytest.approx(1.0)
    assert segment_distance([3, 1, 0], [3, 1, 0], [0, 0, 0], [2, 0, 0]) == pytest.approx(
        np.sqrt(2))


def test_random_segments_against_minimisation() -> None:
    rng = np.random.default_rng(3)
    P = rng.normal(size=(80, 4, 3))
    P[:10, 3] = P[:10, 2] + 1e-3 * rng.normal(size=(10, 3))      # short segments
    P[10:20, 1] = P[10:20, 0] + 0.5 * (P[10:20, 3] - P[10:20, 2])  # parallel ones
    d = segment_distance(P[:, 0], P[:, 1], P[:, 2], P[:, 3])
    ref = np.array([_seg_min(*p) for p in P])
    assert d == pytest.approx(ref, abs=1e-7)
    assert np.all(d <= ref + 1e-12)  # a true minimum is never above a sampled one


def test_segment_distance_broadcasts() -> None:
    rng = np.random.default_rng(4)
    a0, a1 = rng.normal(size=(3, 1, 3)), rng.normal(size=(3, 1, 3))
    b0, b1 = rng.normal(size=(1, 5, 3)), rng.normal(size=(1, 5, 3))
    d = segment_distance(a0, a1, b0, b1)
    assert d.shape == (3, 5)
    assert d[2, 4] == segment_distance(a0[2, 0], a1[2, 0], b0[0, 4], b1[0, 4])


# ----------------------------------------------------------------------------- bounding capsules


def _inside(p0, p1, r, pts) -> bool:
    return bool(np.all(segment_distance(p0, p1, pts, pts) <= r * (1 + 1e-12) + 1e-15))


def test_bounding_capsules_contain_their_shapes() -> None:
    rng = np.random.default_rng(5)
    pose = se3.exp(rng.normal(size=6))
    u = rng.normal(size=(4000, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    semi = np.array([0.02, 0.05, 0.03])
    ell = se3.transform_points(pose, u * semi)
    assert _inside(*collision._capsule_ellipsoid(pose, semi), ell)
    half = np.array([0.01, 0.04, 0.02])
    corners = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T * half
    box = se3.transform_points(pose, corners)
    cap = collision._capsule_axes(pose, half)
    assert _inside(*cap, box)
    assert cap[2] == pytest.approx(np.hypot(0.01, 0.02))  # the half-diagonal: tight
    V = rng.normal(size=(300, 3)) * [0.05, 0.01, 0.02]
    p0, p1, r = collision._capsule_points(pose, V)
    assert _inside(p0, p1, r, se3.transform_points(pose, V))
    # along the principal axis: thinner than the ball around the centre holding them all
    assert r < 0.7 * np.max(np.linalg.norm(V - V.mean(axis=0), axis=1))


def test_urdf_capsules_bound_the_collision_cylinders(cylinder_hand) -> None:
    caps = finger_capsules(cylinder_hand.grasp)
    assert [c.finger for c in caps] == [f.name for f in cylinder_hand.grasp.fingers]
    fin, cap = cylinder_hand.grasp.fingers[0], caps[0]
    assert "cylinder" in cap.source[0] and "sphere" in cap.source[-1]
    # the tip sphere is on the link carrying the contact; the proximal links carry none
    assert cap.contact.tolist() == [False, False, False, True, True]
    k, off = fin.link_frame("index_link1")
    col = fin.model.collisions("index_link1")[0]
    g = off @ col.origin
    ang = np.linspace(0, 2 * np.pi, 50)
    rim = np.stack([col.radius * np.cos(ang), col.radius * np.sin(ang), 0 * ang], -1)
    pts = np.concatenate([rim + [0, 0, z] for z in (-col.length / 2, col.length / 2)])
    i = cap.source.index("URDF cylinder 0 of link 'index_link1'")
    assert cap.link[i] == k
    assert _inside(cap.p0[i], cap.p1[i], cap.radius[i], se3.transform_points(g, pts))


def test_skeleton_capsules(chain_hand) -> None:
    caps = finger_capsules(chain_hand.grasp)
    fin = chain_hand.grasp.fingers[0]
    c = caps[0]
    assert c.source[0].startswith("contact surface (sphere")
    assert np.all(c.radius == 0.01)  # derived from the fingertip sphere
    # the skeleton's last segment ends at the tip frame's origin (the fingertip sphere's centre)
    th = chain_hand.state.finger_configs[0]
    end = se3.transform_points(fin.forward_kinematics(th, int(c.link[-1])), c.p1[-1])
    assert end == pytest.approx(fin.forward_kinematics(th)[:3, 3], abs=1e-12)
    given = finger_capsules(chain_hand.grasp, radius=0.004)
    assert np.all(given[0].radius[1:] == 0.004)


def test_skeleton_of_a_urdf_finger(sphere_hand) -> None:
    """radius given: the skeleton, link by link from the joint anchors to the tip frame."""
    caps = finger_capsules(sphere_hand.grasp, radius=0.005)
    fin, th = sphere_hand.grasp.fingers[1], sphere_hand.state.finger_configs[1]
    c = caps[1]
    assert c.source[0] == "contact surface (sphere r = 0.01)" and c.radius[0] == 0.01
    seg = [i for i, s in enumerate(c.source) if s.startswith("skeleton")]
    assert c.link[seg].tolist() == list(range(1, fin.dof + 1))
    palm = [(se3.transform_points(fin.forward_kinematics(th, int(c.link[i])), c.p0[i]),
             se3.transform_points(fin.forward_kinematics(th, int(c.link[i])), c.p1[i]))
            for i in seg]
    for (_, end), (start, _) in itertools.pairwise(palm):
        assert end == pytest.approx(start, abs=1e-12)  # a connected polyline
    assert palm[-1][1] == pytest.approx(fin.forward_kinematics(th)[:3, 3], abs=1e-12)
    assert c.contact[seg].tolist() == [False] * (fin.dof - 1) + [True]


# ----------------------------------------------------------------------------- distances


def _ref_object_sphere(built, caps, cfgs, g_po):
    """Each capsule's signed distance to the sphere: dense + bounded 1-D minimisation."""
    grasp = built.grasp
    R = grasp.object_surface.radius
    c = se3.transform_points(g_po @ grasp.object_surface_pose, np.zeros(3))
    out = []
    for fin, cap, cfg in zip(grasp.fingers, caps, cfgs, strict=True):
        row = []
        for k, p0, p1, r in zip(cap.link, cap.p0, cap.p1, cap.radius, strict=True):
            g = fin.forward_kinematics(cfg, int(k))
            a, b = se3.transform_points(g, p0), se3.transform_points(g, p1)
            row.append(_seg_min(a, b, c, c) - r - R)
        out.append(np.array(row))
    return out


def _ref_fingers(built, caps, cfgs) -> np.ndarray:
    grasp = built.grasp
    segs = []
    for fin, cap, cfg in zip(grasp.fingers, caps, cfgs, strict=True):
        segs.append([(se3.transform_points(fin.forward_kinematics(cfg, int(k)), p0),
                      se3.transform_points(fin.forward_kinematics(cfg, int(k)), p1), r)
                     for k, p0, p1, r in zip(cap.link, cap.p0, cap.p1, cap.radius,
                                             strict=True)])
    n = len(segs)
    D = np.full((n, n), np.inf)
    for i in range(n):
        for j in range(n):
            if i != j:
                D[i, j] = min(_seg_min(a0, a1, b0, b1) - ra - rb
                              for a0, a1, ra in segs[i] for b0, b1, rb in segs[j])
    return D


@pytest.mark.parametrize("hand", ["sphere_hand", "chain_hand"])
def test_sphere_object_closed_form(hand, request) -> None:
    built = request.getfixturevalue(hand)
    rng = np.random.default_rng(6)
    caps = finger_capsules(built.grasp)
    cfgs = tuple(c + 0.3 * rng.normal(size=c.shape) for c in built.state.finger_configs)
    g_po = built.state.object_pose @ se3.exp(0.01 * rng.normal(size=6))
    cl = clearance(built.grasp, g_po, cfgs, fingers=caps)
    ref = _ref_object_sphere(built, caps, cfgs, g_po)
    for d, r in zip(cl.links, ref, strict=True):
        assert d == pytest.approx(r, abs=1e-9)
    assert cl.object == pytest.approx([r.min() for r in ref], abs=1e-9)
    assert cl.fingers == pytest.approx(_ref_fingers(built, caps, cfgs), abs=1e-9)
    assert np.array_equal(cl.fingers, cl.fingers.T)
    assert np.all(np.isinf(np.diag(cl.fingers)))


def test_contacting_tips_are_at_zero(sphere_hand) -> None:
    cl = clearance(sphere_hand.grasp, sphere_hand.state.object_pose,
                   sphere_hand.state.finger_configs)
    # the tip spheres are the contact surfaces: |d| within the closure residual
    res = sphere_hand.grasp.closure_residual(sphere_hand.state)
    assert np.all(np.abs(cl.object) <= np.max(res) + 1e-12)
    assert np.all(cl.object_free > 0.01)
    assert cl.minimum(free=True) == pytest.approx(min(cl.object_free.min(), cl.fingers.min()))


def test_penetration_is_negative(sphere_hand) -> None:
    """Moving the ball 5 mm towards finger 1 pushes its tip in by ~5 mm cos(angle)."""
    g = sphere_hand.grasp
    st = sphere_hand.state
    fin = g.fingers[0]
    tip = fin.forward_kinematics(st.finger_configs[0])[:3, 3]
    centre = st.object_pose[:3, 3]
    u = (tip - centre) / np.linalg.norm(tip - centre)
    shift = np.eye(4)
    shift[:3, 3] = 0.005 * u
    cl = clearance(g, shift @ st.object_pose, st.finger_configs)
    assert cl.object[0] == pytest.approx(-0.005, abs=1e-6)


def _trimesh():
    return pytest.importorskip("trimesh")


def test_hull_object_against_trimesh(cylinder_hand) -> None:
    pytest.importorskip("coal")
    trimesh = _trimesh()
    grasp, st = cylinder_hand.grasp, cylinder_hand.state
    pts = collision._hull_points(grasp.object_surface)
    # the sampled hull lies on the cylinder (radius 3 cm, |z| ≤ 8 cm)
    assert np.hypot(pts[:, 0], pts[:, 1]) == pytest.approx(0.03, abs=1e-12)
    hull = trimesh.convex.convex_hull(pts)
    caps = finger_capsules(grasp)
    rng = np.random.default_rng(7)
    cfgs = tuple(c + 0.2 * rng.normal(size=c.shape) for c in st.finger_configs)
    cl = clearance(grasp, st.object_pose, cfgs, fingers=caps)
    g_surf_palm = se3.inverse(st.object_pose @ grasp.object_surface_pose)
    s = np.linspace(0, 1, 401)
    checked = 0
    for fin, cap, cfg, d in zip(grasp.fingers, caps, cfgs, cl.links, strict=True):
        for i, (k, p0, p1, r) in enumerate(zip(cap.link, cap.p0, cap.p1, cap.radius,
                                               strict=True)):
            g = g_surf_palm @ fin.forward_kinematics(cfg, int(k))
            a, b = se3.transform_points(g, p0), se3.transform_points(g, p1)
            line = a + s[:, None] * (b - a)
            inside = hull.contains(line)
            if inside.any():
                continue  # penetrating segment: see the sphere test below
            dist = trimesh.proximity.closest_point(hull, line)[1]
            # sampling the segment every 1/400 of its length: within ℓ²/(8·400²·dist)
            assert d[i] == pytest.approx(dist.min() - r, abs=2e-7)
            checked += 1
    assert checked >= 10


def test_hull_penetration_of_a_sphere(cylinder_hand) -> None:
    """A tip sphere pushed into the cylinder: depth = r + distance of its centre inside."""
    pytest.importorskip("coal")
    trimesh = _trimesh()
    grasp, st = cylinder_hand.grasp, cylinder_hand.state
    hull = trimesh.convex.convex_hull(collision._hull_points(grasp.object_surface))
    caps = finger_capsules(grasp)
    fin, cap = grasp.fingers[0], caps[0]
    i = len(cap) - 1  # the tip sphere
    g_obj = st.object_pose @ grasp.object_surface_pose
    centre = se3.transform_points(fin.forward_kinematics(st.finger_configs[0], int(cap.link[i])),
                                  cap.p0[i])
    for depth in (0.004, 0.015):  # centre outside, then inside the hull
        into = (g_obj[:3, 3] - centre)
        into[1] = 0.0  # towards the axis (the palm's y is the cylinder's axis)
        into /= np.linalg.norm(into)
        shift = np.eye(4)
        shift[:3, 3] = -depth * into
        g_po = shift @ st.object_pose
        cl = clearance(grasp, g_po, st.finger_configs, fingers=caps)
        c_surf = se3.transform_points(se3.inverse(g_po @ grasp.object_surface_pose), centre)
        sd = trimesh.proximity.signed_distance(hull, c_surf[None])[0]  # > 0 inside
        assert cl.links[0][i] == pytest.approx(-sd - cap.radius[i], abs=1e-7)
        assert cl.links[0][i] < 0


@pytest.mark.parametrize("hand", ["sphere_hand", "cylinder_hand"])
@pytest.mark.parametrize("batch", [(1,), (3, 2)])
def test_batches_equal_loops(hand, batch, request) -> None:
    if hand == "cylinder_hand":
        pytest.importorskip("coal")
    built = request.getfixturevalue(hand)
    rng = np.random.default_rng(8)
    st = built.state
    cfgs = tuple(c + 0.2 * rng.normal(size=batch + c.shape) for c in st.finger_configs)
    g_po = st.object_pose @ se3.exp(0.005 * rng.normal(size=batch + (6,)))
    caps = finger_capsules(built.grasp)
    cl = clearance(built.grasp, g_po, cfgs, fingers=caps)
    assert isinstance(cl, Clearance) and cl.batch_shape == batch
    nf = len(caps)
    assert cl.object.shape == batch + (nf,) and cl.fingers.shape == batch + (nf, nf)
    for idx in np.ndindex(*batch):
        one = clearance(built.grasp, g_po[idx], tuple(c[idx] for c in cfgs), fingers=caps)
        assert np.array_equal(cl.object[idx], one.object)
        assert np.array_equal(cl.object_free[idx], one.object_free)
        assert np.array_equal(cl.fingers[idx], one.fingers)
    # a single pose broadcasts against batched configurations
    cl2 = clearance(built.grasp, g_po.reshape(-1, 4, 4)[0], cfgs, fingers=caps)
    assert cl2.batch_shape == batch
    assert cl2.object.flags.writeable is False


# ----------------------------------------------------------------------------- hostile inputs


def test_hostile_inputs(sphere_hand) -> None:
    g, st = sphere_hand.grasp, sphere_hand.state
    cfgs = st.finger_configs
    with pytest.raises(ShapeError, match="tuple of 3 configurations"):
        clearance(g, st.object_pose, cfgs[:2])
    with pytest.raises(ShapeError, match="tuple of 3 configurations"):
        clearance(g, st.object_pose, np.zeros((3, 3)))  # type: ignore[arg-type]
    with pytest.raises(ShapeError, match=r"configs\[1\]"):
        clearance(g, st.object_pose, (cfgs[0], np.zeros(5), cfgs[2]))
    with pytest.raises(ShapeError, match="finite"):
        clearance(g, np.full((4, 4), np.nan), cfgs)
    with pytest.raises(ShapeError, match="broadcast"):
        clearance(g, st.object_pose, (np.zeros((2, 3)), np.zeros((3, 3)), cfgs[2]))
    with pytest.raises(ArgumentError, match="one FingerCapsules per finger"):
        clearance(g, st.object_pose, cfgs, fingers=finger_capsules(g)[::-1])
    with pytest.raises(ArgumentError, match="one FingerCapsules per finger"):
        clearance(g, st.object_pose, cfgs, fingers=finger_capsules(g)[:2])
    with pytest.raises(ArgumentError, match="radius must be a positive number"):
        finger_capsules(g, radius=0.0)
    with pytest.raises(ArgumentError, match="radius must be a positive number"):
        finger_capsules(g, radius=float("nan"))
    with pytest.raises(ArgumentError, match=r"radii .* must be > 0"):
        FingerCapsules("f", np.array([1]), np.zeros((1, 3)), np.zeros((1, 3)),
                       np.array([0.0]), np.array([False]), ("x",))
    with pytest.raises(ShapeError, match="one entry per capsule"):
        FingerCapsules("f", np.array([1, 2]), np.zeros((1, 3)), np.zeros((1, 3)),
                       np.array([1.0]), np.array([False]), ("x",))


def test_unbounded_object_is_refused() -> None:
    from dexkin.surfaces import Plane

    with pytest.raises(ArgumentError, match="needs a closed object"):
        collision._hull_points(Plane(1.0))


def test_missing_coal_names_the_extra(cylinder_hand, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "coal", None)
    monkeypatch.setattr(collision, "_HULLS", {})
    st = cylinder_hand.state
    with pytest.raises(MissingDependencyError, match=r"dexkin\[pinocchio\]"):
        clearance(cylinder_hand.grasp, st.object_pose, st.finger_configs)
