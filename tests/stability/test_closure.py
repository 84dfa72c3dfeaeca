"""Force and form closure: textbook cases against hand-built G and closed forms."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest
from scipy.optimize import linprog

from dexkin.exceptions import DexkinError, FrictionModelError, LinearProgramError
from dexkin.fingers import FreeFinger, Joint, SerialChain
from dexkin.grasp import Friction, Grasp, PointContact, frame_from_normal
from dexkin.lie import se3
from dexkin.stability import (
    ContactFrictionModel,
    ContactSystem,
    cone_distance,
    force_closure,
    form_closure,
    planar_force_closure,
    two_contact_force_closure,
)

MU30 = float(np.tan(np.pi / 6))


def point_grasp(points, inward_normals, model: str, friction: Friction | None = None):
    """Free fingertips touching an object (at the palm origin) at the given points; each contact
    frame is exactly ``frame_from_normal(p, n)``."""
    fingers, contacts, poses = [], [], []
    tip = se3.inverse(frame_from_normal([0, 0, 0], [0, 0, 1]))
    for i, (p, n) in enumerate(zip(points, inward_normals, strict=True)):
        fingers.append(FreeFinger(f"f{i}"))
        contacts.append(PointContact(f"f{i}", model, point=[0, 0, 0], normal=[0, 0, 1],
                                     friction=friction))
        poses.append(frame_from_normal(p, n) @ tip)
    g = Grasp(fingers, contacts)
    return g.kinematics(g.state(np.eye(4), poses))


def on_sphere(angles, radius: float = 1.0, lat: float = 0.0):
    """Points on a sphere's circle of latitude ``lat`` at the given longitudes; inward normals."""
    P = radius * np.array([[np.cos(lat) * np.cos(a), np.cos(lat) * np.sin(a), np.sin(lat)]
                           for a in angles])
    return P, -P / radius


def hand_built_G(points, inward_normals, kind: str):
    """G from first principles: columns (t1, t2, n; p × t1, p × t2, p × n) [, (0; n)]."""
    cols = []
    for p, n in zip(points, inward_normals, strict=True):
        R = frame_from_normal(p, n)[:3, :3]
        forces = {"frictionless": [R[:, 2]], "point_with_friction": list(R.T)}.get(
            kind, list(R.T))
        for f in forces:
            cols.append(np.concatenate([f, np.cross(p, f)]))
        if kind == "soft_finger":
            cols.append(np.concatenate([np.zeros(3), R[:, 2]]))
    return np.array(cols).T


@pytest.mark.parametrize("kind", ["frictionless", "point_with_friction", "soft_finger"])
def test_grasp_map_matches_hand_built_and_grasp_kinematics(kind: str) -> None:
    P, N = on_sphere([0.3, 2.0, 4.1], lat=0.2)
    kin = point_grasp(P, N, kind, Friction(0.4, 0.02))
    system = ContactSystem.from_kinematics(kin)
    assert np.allclose(system.grasp_map(), kin.G, atol=1e-14)
    assert np.allclose(system.grasp_map(), hand_built_G(P, N, kind), atol=1e-14)
    # Scaled: object torques / L, contact torques / L (so their columns are unchanged).
    L = system.length
    Gs = system.scaled_grasp_map()
    D = np.diag([1, 1, 1, 1 / L, 1 / L, 1 / L])
    Dc = np.diag(np.where(np.concatenate([f.torque_mask for f in system.friction]), L, 1.0))
    assert np.allclose(Gs, D @ kin.G @ Dc)
    assert L == pytest.approx(1.0)  # the largest distance of a contact from the origin


def test_three_hard_fingers_on_the_equator() -> None:
    """120° apart on a sphere's equator: force closure for any μ > 0 (the three normal pushes
    balance, friction resists the rest); with μ = 0 only three normal forces, coplanar and
    through the centre: rank 2."""
    P, N = on_sphere([0, 2 * np.pi / 3, 4 * np.pi / 3])
    for mu in (0.05, 0.3, 1.0):
        kin = point_grasp(P, N, "point_with_friction", Friction(mu))
        for cone in ("linearized", "exact"):
            r = force_closure(kin, cone=cone)
            assert r.force_closure and r.rank_G == 6 and r.margin > 0
        # The best internal force is the balanced squeeze (1/3 each, no friction): its margin
        # is the Coulomb slack μ f_n / √(1 + μ²) with f_n = 1/3 (exact cone).
        assert force_closure(kin, cone="exact").margin == pytest.approx(
            mu / 3 / np.sqrt(1 + mu**2), abs=1e-9)
    r0 = force_closure(point_grasp(P, N, "point_with_friction", Friction(0.0)))
    assert not r0.force_closure and r0.rank_G == 2
    # The normal forces alone are balanced (depth 1/3), but the rank fails: margin 0 (issue 13
    # item 4: a positive margin used to be reported for this grasp, which is not force closure).
    assert r0.internal_force_depth == pytest.approx(1 / 3) and r0.margin == 0.0


@pytest.mark.parametrize("seed", range(5))
def test_two_hard_fingers_are_never_force_closure(seed: int) -> None:
    rng = np.random.default_rng(seed)
    if seed == 0:  # antipodal, huge friction: the squeeze is deep inside both cones
        P, N = on_sphere([0, np.pi])
    else:
        P = rng.normal(size=(2, 3))
        N = (P[::-1] - P) + 0.2 * rng.normal(size=(2, 3))
    kin = point_grasp(P, N, "point_with_friction", Friction(2.0))
    r = force_closure(kin, cone="exact")
    assert not r.force_closure and r.rank_G == 5
    assert not two_contact_force_closure(kin).force_closure
    if seed == 0:
        # Inside the cones (depth > 0.3): the rank condition is what fails, so the margin is 0.
        assert r.internal_force_depth > 0.3 and r.margin == 0.0


def sphere_pair_margin(delta: float, mu: float, gamma: float) -> float:
    """Exact margin of two soft fingers on a unit sphere, ``delta`` apart (central angle): the
    squeeze along the chord, which meets each normal at θ = (π − Δ)/2, with f_n = 1/2 each:
    min(Coulomb slack, torsion slack) = min((μ − tan θ)/2, γ/2 / ... ) (closed form)."""
    th = (np.pi - delta) / 2
    coulomb = (mu - np.tan(th)) / (2 * np.sqrt(1 + mu**2))
    torsion = gamma / (2 * np.sqrt(1 + gamma**2))
    return float(min(coulomb, torsion, 0.5))


@pytest.mark.parametrize("delta_deg", [100.0, 115.0, 120.0, 125.0, 140.0, 179.0])
def test_two_soft_fingers_inside_and_outside_their_cones(delta_deg: float) -> None:
    """The chord test (exact, closed form) and the exact-cone LP agree, and the LP's margin equals
    the closed-form margin; the inscribed-pyramid margin converges to it from below."""
    delta = np.radians(delta_deg)
    P, N = on_sphere([0.0, delta], lat=0.0)
    kin = point_grasp(P, N, "soft_finger", Friction(MU30, 0.05))
    chord = two_contact_force_closure(kin)
    exact = force_closure(kin, cone="exact")
    inside = delta_deg > 120.0
    assert bool(chord.force_closure) == inside == bool(exact.force_closure)
    assert bool(chord.on_boundary) == (delta_deg == 120.0) == bool(exact.on_boundary)
    assert chord.angle_margin == pytest.approx(np.pi / 6 - (np.pi - delta) / 2, abs=1e-12)
    assert exact.margin == pytest.approx(sphere_pair_margin(delta, MU30, 0.05), abs=1e-9)
    lin = [float(force_closure(kin, n_edges=n).margin) for n in (5, 10, 20, 40, 80, 160)]
    if exact.margin > 0:  # inside, the inscribed pyramids give lower bounds, nested as n doubles
        assert all(x <= exact.margin + 1e-9 for x in lin)
        assert all(b >= a - 1e-12 for a, b in pairwise(lin))
    assert abs(lin[-1] - exact.margin) < 1e-3 and abs(lin[-1] - exact.margin) < abs(
        lin[0] - exact.margin) / 10 + 1e-12


def test_two_contacts_chord_test_agrees_with_the_lp_on_random_pairs() -> None:
    """Random points and normals (not on a sphere): chord test and exact LP agree."""
    rng = np.random.default_rng(11)
    agree = seen_fc = 0
    for _ in range(40):
        P = rng.normal(size=(2, 3))
        chord = P[1] - P[0]
        N = np.array([chord, -chord]) / np.linalg.norm(chord) + 0.35 * rng.normal(size=(2, 3))
        kin = point_grasp(P, N, "soft_finger", Friction(0.5, 0.03))
        c = two_contact_force_closure(kin)
        if abs(float(c.angle_margin)) < 1e-4:
            continue
        r = force_closure(kin, cone="exact")
        agree += bool(c.force_closure) == bool(r.force_closure)
        seen_fc += bool(c.force_closure)
        assert bool(c.force_closure) == bool(r.force_closure), (P, N, c, r.margin)
    assert agree >= 30 and 5 <= seen_fc <= 35


def test_soft_fingers_without_torsion_are_hard_fingers() -> None:
    P, N = on_sphere([0, np.pi])
    kin = point_grasp(P, N, "soft_finger", Friction(0.5, None))
    r = force_closure(kin)
    assert not r.force_closure and r.rank_G == 5  # the torsion columns cannot be used
    c = two_contact_force_closure(kin)
    assert not c.force_closure and not c.resists_torsion and c.angle_margin > 0


def box_contacts():
    """Seven frictionless contacts on a box (half sizes 1, 0.8, 0.6), normals into the box."""
    P = np.array([[1.0, 0.4, 0.3], [-1.0, -0.4, -0.3], [0.5, 0.8, 0.3], [-0.5, -0.8, -0.3],
                  [0.5, -0.4, 0.6], [-0.5, -0.4, -0.6], [-0.5, 0.4, 0.6]])
    N = np.array([[-1.0, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], [0, 0, -1], [0, 0, 1],
                  [0, 0, -1]])
    return P, N


def null_vector_test(P, N):
    """Independent closed form for m = 7 in 3-D: the normal wrenches positively span R⁶ iff they
    have rank 6 and the 1-D null space has a vector with every entry > 0; the LP margin is then
    min(v)/Σv."""
    W = np.vstack([N.T, np.cross(P, N).T])
    if np.linalg.matrix_rank(W) < 6:
        return False, None
    v = np.linalg.svd(W)[2][-1]
    v = v if v.sum() > 0 else -v
    return bool(np.all(v > 1e-12)), float(v.min() / v.sum())


def test_box_with_frictionless_contacts_is_form_closure() -> None:
    P, N = box_contacts()
    ok, margin = null_vector_test(P, N)
    assert ok
    kin = point_grasp(P, N, "frictionless")
    r = form_closure(kin)
    assert r.force_closure and r.rank_G == 6 and r.margin == pytest.approx(margin, abs=1e-10)
    assert r.margin == pytest.approx(0.1, abs=1e-10)
    assert np.allclose(kin.G @ r.internal_force, 0, atol=1e-9)
    # The same verdict through force_closure with frictionless contacts.
    assert force_closure(kin).margin == pytest.approx(margin, abs=1e-10)
    # Drop any one contact: six normal wrenches never positively span R⁶.
    for k in range(7):
        keep = [i for i in range(7) if i != k]
        assert not form_closure(point_grasp(P[keep], N[keep], "frictionless")).force_closure


def test_form_closure_matches_the_null_vector_test_on_random_boxes() -> None:
    """Contacts slid at random over their faces from the form-closure box: some stay form
    closure, some do not."""
    rng = np.random.default_rng(5)
    P0, N = box_contacts()
    h = np.array([1.0, 0.8, 0.6])
    verdicts = []
    for _ in range(40):
        P = np.clip(P0 + rng.uniform(-0.6, 0.6, size=P0.shape) * (N == 0), -h, h)
        ok, margin = null_vector_test(P, N)
        r = form_closure(ContactSystem.from_points(P, N, ContactFrictionModel("frictionless")))
        assert bool(r.force_closure) == ok
        if ok:
            assert r.margin == pytest.approx(margin, abs=1e-9)
        verdicts.append(ok)
    assert 3 <= sum(verdicts) <= 37  # both kinds occur


def positively_spanning_by_unit_wrenches(W: np.ndarray) -> bool:
    """Another route: a cone is all of R⁶ iff it contains ±e_k for every k (12 feasibility
    LPs, no margin, no normalization)."""
    for k in range(6):
        for s in (1.0, -1.0):
            b = np.zeros(6)
            b[k] = s
            res = linprog(np.zeros(W.shape[1]), A_eq=W, b_eq=b, bounds=[(0, None)] * W.shape[1],
                          method="highs")
            if res.status != 0:
                return False
    return True


def test_form_closure_with_twelve_contacts_against_unit_wrench_lps() -> None:
    rng = np.random.default_rng(8)
    P0, N0 = box_contacts()
    for trial in range(6):
        P = np.concatenate([P0, P0[:5] * np.array([1, -1, 1]) * (1 if trial % 2 else 0.5)])
        N = np.concatenate([N0, N0[:5]])
        P = P + 0.05 * rng.normal(size=P.shape) * (N == 0)
        W = np.vstack([N.T, np.cross(P, N).T])
        r = form_closure(ContactSystem.from_points(P, N, ContactFrictionModel("frictionless")))
        assert bool(r.force_closure) == positively_spanning_by_unit_wrenches(W)


def test_exact_margin_is_the_cone_distance_of_its_internal_force() -> None:
    P, N = on_sphere([0.1, 2.2, 4.0], lat=0.15)
    kin = point_grasp(P, N, "soft_finger", Friction(0.4, 0.03))
    r = force_closure(kin, cone="exact")
    lam = r.internal_force
    assert np.allclose(kin.G @ lam, 0, atol=1e-9)
    L = float(r.length)
    fn = lam[2::4]
    assert fn.sum() == pytest.approx(1.0)
    dist = [float(cone_distance(np.concatenate([lam[4 * i:4 * i + 3], [lam[4 * i + 3] / L]]),
                                0.4, 0.03 / L)) for i in range(3)]
    assert min(dist) == pytest.approx(float(r.margin), abs=1e-9)
    # The linearized margin is a lower bound.
    assert force_closure(kin, n_edges=8).margin <= r.margin + 1e-12


def test_units_never_change_a_verdict() -> None:
    """Scaling the scene (points, γ) and L together leaves margins and verdicts unchanged."""
    P, N = on_sphere([0.0, 2.3], lat=0.0)
    P3, N3 = on_sphere([0.2, 2.0, 4.3], lat=0.3)
    for scale in (1e-3, 0.37, 25.0):
        for (Pp, Nn, kind) in ((P, N, "soft_finger"), (P3, N3, "point_with_friction")):
            base = point_grasp(Pp, Nn, kind, Friction(0.5, 0.04))
            scaled = point_grasp(scale * Pp, Nn, kind, Friction(0.5, 0.04 * scale))
            for cone in ("linearized", "exact"):
                a = force_closure(base, cone=cone)
                b = force_closure(scaled, cone=cone)
                c = force_closure(scaled, cone=cone, length=2.0 * scale)
                d = force_closure(base, cone=cone, length=2.0)
                assert bool(a.force_closure) == bool(b.force_closure)
                assert float(b.margin) == pytest.approx(float(a.margin), abs=1e-9)
                assert float(c.margin) == pytest.approx(float(d.margin), abs=1e-9)


def test_planar_force_closure_against_the_two_finger_chord_test() -> None:
    """Planar cones are exact with two edges: two planar contacts are force closure iff the chord
    lies strictly inside both cones (Nguyen), checked independently here."""
    rng = np.random.default_rng(2)
    both = []
    for _ in range(60):
        P = rng.normal(size=(2, 2))
        c = P[1] - P[0]
        N = np.array([c, -c]) / np.linalg.norm(c) + 0.8 * rng.normal(size=(2, 2))
        mu = 0.4
        u = c / np.linalg.norm(c)
        n = N / np.linalg.norm(N, axis=-1, keepdims=True)
        ang = np.arccos(np.clip([n[0] @ u, -(n[1] @ u)], -1, 1))
        if np.min(np.abs(ang - np.arctan(mu))) < 1e-6:
            continue
        expect = bool(np.all(ang < np.arctan(mu)))
        r = planar_force_closure(P, N, mu)
        assert bool(r.force_closure) == expect and r.rank_G == 3
        both.append(expect)
    assert 5 <= sum(both) <= len(both) - 5


def test_planar_frictionless_needs_four_contacts() -> None:
    """A square held by four frictionless contacts: the x pair turns it one way, the y pair the
    other, and the null vector of the planar normal wrenches is positive (closed form)."""
    P = np.array([[1.0, 0.5], [-1.0, -0.2], [0.5, 1.0], [-0.3, -1.0]])
    N = np.array([[-1.0, 0], [1, 0], [0, -1], [0, 1]])
    W = np.vstack([N.T, P[:, 0] * N[:, 1] - P[:, 1] * N[:, 0]])
    v = np.linalg.svd(W)[2][-1]
    v = v if v.sum() > 0 else -v
    assert np.linalg.matrix_rank(W) == 3 and np.all(v > 0)
    r = planar_force_closure(P, N, 0.0)
    assert r.force_closure and r.margin == pytest.approx(v.min() / v.sum())
    assert not planar_force_closure(P[:3], N[:3], 0.0).force_closure
    # With the contacts at the face centres no contact resists rotation: not closure.
    r = planar_force_closure(np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1]]), N, 0.0)
    assert not r.force_closure and r.rank_G == 2


def test_batched_results_equal_unbatched() -> None:
    P, N = on_sphere([0.0, 2.0, 4.2], lat=0.1)
    frames = np.stack([np.stack([frame_from_normal(p, n) for p, n in zip(P, N, strict=True)]),
                       np.stack([frame_from_normal(p, n) for p, n in
                                 zip(P * [1, 1, 0.5], N, strict=True)])])
    frames = np.stack([frames, frames[::-1]])  # batch (2, 2)
    system = ContactSystem.from_frames(frames, ContactFrictionModel("soft_finger", 0.3, 0.02))
    r = force_closure(system, cone="exact")
    assert r.margin.shape == (2, 2) and r.internal_force.shape == (2, 2, 12)
    for idx in np.ndindex(2, 2):
        ri = force_closure(system.item(idx), cone="exact")
        assert r.margin[idx] == pytest.approx(float(ri.margin), abs=1e-12)
        assert r.force_closure[idx] == ri.force_closure


def test_fixed_and_frictionless_edge_cases() -> None:
    P, N = on_sphere([0.0, 2.0])
    one = point_grasp(P[:1], N[:1], "frictionless")
    r = force_closure(one)
    assert r.margin == -np.inf and not r.force_closure and np.all(np.isnan(r.internal_force))
    fixed = ContactSystem.from_points(P[:1], N[:1], ContactFrictionModel("fixed"))
    rf = force_closure(fixed)
    assert rf.force_closure and rf.margin == np.inf and rf.rank_G == 6
    mixed = ContactSystem.from_points(P, N, [ContactFrictionModel("fixed"),
                                             ContactFrictionModel("frictionless")])
    rm = force_closure(mixed)
    assert rm.force_closure and rm.margin == pytest.approx(1.0)  # the push alone, fixed balances
    assert two_contact_force_closure(mixed).force_closure


def test_rank_and_null_space_conditions_are_reported() -> None:
    """Two hard contacts on one-joint fingers sliding sideways: the squeeze is an internal force
    the joints cannot feel: N(G) ∩ N(J_hᵀ) ≠ 0 (tests/grasp/test_point_contacts.py)."""
    fingers, contacts = [], []
    for i, x in enumerate((1.0, -1.0)):
        base = se3.from_rotation_translation(np.eye(3), [2 * x, 0, 0])
        fingers.append(SerialChain([Joint("prismatic", [0, 1, 0])], name=f"f{i}", base=base,
                                   tip=se3.from_rotation_translation(np.eye(3), [-x, 0, 0])))
        contacts.append(PointContact(f"f{i}", "point_with_friction", point=[0, 0, 0],
                                     normal=[-x, 0, 0], friction=Friction(0.5)))
    g = Grasp(fingers, contacts)
    kin = g.kinematics(g.state(np.eye(4), [np.zeros(1), np.zeros(1)]))
    r = force_closure(kin)
    assert r.dim_hyperstatic == 1 and not r.internal_forces_controllable
    assert r.rank_G == 5 and not r.full_rank
    P, N = on_sphere([0, 2 * np.pi / 3, 4 * np.pi / 3])
    r3 = force_closure(point_grasp(P, N, "point_with_friction", Friction(0.5)))
    assert r3.dim_hyperstatic == 0 and r3.internal_forces_controllable and r3.full_rank
    assert force_closure(ContactSystem.from_kinematics(
        point_grasp(P, N, "point_with_friction", Friction(0.5)))).dim_hyperstatic is None


def test_bad_inputs() -> None:
    P, N = on_sphere([0, 2 * np.pi / 3, 4 * np.pi / 3])
    kin = point_grasp(P, N, "point_with_friction", Friction(0.5))
    with pytest.raises(DexkinError, match=r"cone must be one of \['linearized', 'exact'\]; got "
                       r"'fuzzy'"):
        force_closure(kin, cone="fuzzy")
    with pytest.raises(FrictionModelError,
                       match=r"n_edges must be an integer ≥ 3 and ≤ 10000; got 2"):
        force_closure(kin, n_edges=2)
    system = ContactSystem.from_kinematics(kin)
    with pytest.raises(DexkinError, match=r"carries its own friction models and length"):
        force_closure(system, Friction(0.3))
    with pytest.raises(DexkinError, match=r"needs exactly 2 contacts; got 3"):
        two_contact_force_closure(kin)
    with pytest.raises(FrictionModelError, match=r"needs a friction coefficient"):
        force_closure(point_grasp(P, N, "point_with_friction"))
    with pytest.raises(DexkinError, match=r"expected GraspKinematics or ContactSystem; got list"):
        force_closure([1, 2])  # type: ignore[arg-type]
    with pytest.raises(DexkinError, match=r"every contact point is at the object origin"):
        ContactSystem.from_points(np.zeros((2, 3)), N[:2], ContactFrictionModel("frictionless"))
    with pytest.raises(DexkinError, match=r"length must be finite and > 0; got -1.0"):
        force_closure(kin, length=-1.0)
    assert issubclass(LinearProgramError, DexkinError)
