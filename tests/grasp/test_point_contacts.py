"""Classic grasp analysis with point contacts: G, J_h, classification on textbook cases."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.analysis import classify
from dexkin.exceptions import ClosureError, DexkinError, MissingGeometryError
from dexkin.fingers import FreeFinger, Joint, SerialChain
from dexkin.grasp import Grasp, PointContact, SurfaceContact
from dexkin.grasp.contacts import frame_from_normal
from dexkin.lie import se3
from dexkin.surfaces import Sphere


def fingertips_on_sphere(directions, model: str):
    """Free fingertips touching a unit sphere at the given directions, each with its contact
    at its own origin and normal along its z axis (into the object)."""
    fingers, contacts, poses = [], [], []
    for i, d in enumerate(directions):
        d = np.asarray(d, float) / np.linalg.norm(d)
        fingers.append(FreeFinger(f"f{i}"))
        contacts.append(PointContact(f"f{i}", model, point=[0, 0, 0], normal=[0, 0, 1]))
        poses.append(frame_from_normal(d, -d))  # at the surface point, z pointing inward
    return Grasp(fingers, contacts), poses


def test_two_hard_fingers_antipodal_rank_5() -> None:
    """Two point contacts with friction: nothing resists torque about the line joining them."""
    g, poses = fingertips_on_sphere([[1, 0, 0], [-1, 0, 0]], "point_with_friction")
    kin = g.kinematics(g.state(np.eye(4), poses))
    cls = classify(kin.G, kin.J_h)
    assert int(cls.rank_G) == 5
    assert cls.indeterminate and int(cls.dim_null_G_T) == 1
    # The unresisted twist is rotation about the x axis (the line of the contacts).
    _, _, Vt = np.linalg.svd(kin.G.T)
    assert np.allclose(abs(Vt[-1] @ [0, 0, 0, 1, 0, 0]), 1.0)
    assert int(cls.dim_null_G) == 1  # the squeezing internal force


def test_two_soft_fingers_antipodal_full_rank() -> None:
    g, poses = fingertips_on_sphere([[1, 0, 0], [-1, 0, 0]], "soft_finger")
    kin = g.kinematics(g.state(np.eye(4), poses))
    cls = classify(kin.G, kin.J_h)
    assert int(cls.rank_G) == 6 and int(cls.dim_null_G) == 2
    assert not cls.indeterminate and cls.graspable and cls.redundant


def test_three_hard_fingers() -> None:
    dirs = [[np.cos(a), np.sin(a), 0.0] for a in (0, 2 * np.pi / 3, 4 * np.pi / 3)]
    g, poses = fingertips_on_sphere(dirs, "point_with_friction")
    kin = g.kinematics(g.state(np.eye(4), poses))
    cls = classify(kin.G, kin.J_h)
    assert int(cls.rank_G) == 6 and int(cls.dim_null_G) == 3  # 9 − 6 internal forces
    assert not cls.defective and not cls.hyperstatic


def test_frictionless_single_contact() -> None:
    g, poses = fingertips_on_sphere([[0, 0, 1]], "frictionless")
    kin = g.kinematics(g.state(np.eye(4), poses))
    assert kin.G.shape == (6, 1)
    assert np.allclose(kin.G[:, 0], [0, 0, -1, 0, 0, 0])  # pushes the object down, no torque


@pytest.mark.parametrize(("axis", "hyperstatic"), [([0, 1, 0], True), ([1, 0, 0], False)])
def test_hyperstatic_with_underactuated_fingers(axis, hyperstatic) -> None:
    """Two hard contacts on one-joint fingers that slide sideways: the squeeze along the line of
    the contacts is an internal force (N(G)) the joints cannot feel (N(J_hᵀ)): hyperstatic.
    With the joints along the line instead, the squeeze loads them: not hyperstatic."""
    fingers, contacts = [], []
    for i, x in enumerate((1.0, -1.0)):
        base = se3.from_rotation_translation(np.eye(3), [2 * x, 0, 0])
        fingers.append(SerialChain([Joint("prismatic", axis)], name=f"f{i}", base=base,
                                   tip=se3.from_rotation_translation(np.eye(3), [-x, 0, 0])))
        contacts.append(PointContact(f"f{i}", "point_with_friction", point=[0, 0, 0],
                                     normal=[-x, 0, 0]))
    g = Grasp(fingers, contacts)
    kin = g.kinematics(g.state(np.eye(4), [np.zeros(1), np.zeros(1)]))
    cls = classify(kin.G, kin.J_h)
    assert cls.defective and cls.graspable and int(cls.dim_null_G) == 1
    assert bool(cls.hyperstatic) is hyperstatic


def test_point_contacts_have_no_J_oc() -> None:
    g, poses = fingertips_on_sphere([[1, 0, 0]], "soft_finger")
    kin = g.kinematics(g.state(np.eye(4), poses))
    with pytest.raises(MissingGeometryError, match=r"J_oc needs .* point contacts"):
        _ = kin.J_oc
    with pytest.raises(MissingGeometryError):
        _ = kin.J_d


def test_grasp_definition_errors() -> None:
    with pytest.raises(DexkinError, match=r"names finger 'nope'; known fingers: \['a'\]"):
        Grasp([FreeFinger("a")], [PointContact("nope", "soft_finger", point=[0, 0, 0],
                                               normal=[0, 0, 1])])
    with pytest.raises(DexkinError, match="object has no surface"):
        Grasp([FreeFinger("a")], [SurfaceContact("a", "pure_rolling", surface=Sphere(0.1))])
    with pytest.raises(DexkinError, match="normal must be non-zero"):
        PointContact("a", "soft_finger", point=[0, 0, 0], normal=[0, 0, 0])
    with pytest.raises(DexkinError, match="unknown contact model 'sticky'"):
        PointContact("a", "sticky", point=[0, 0, 0], normal=[0, 0, 1])


def test_closure_violation_is_reported_with_its_residual() -> None:
    g = Grasp([FreeFinger("a")], [SurfaceContact("a", "pure_rolling", surface=Sphere(0.2))],
              object_surface=Sphere(1.0))
    wrong_pose = se3.from_rotation_translation(np.eye(3), [1.5, 0, 0])  # 0.3 too far
    with pytest.raises(ClosureError, match=r"closure constraint \(5\) is violated .* residual"):
        g.state(np.eye(4), [wrong_pose], eta=np.zeros((1, 5)))
    # Without η the contact is located from the poses, and a gap is reported as such.
    with pytest.raises(ClosureError, match=r"does not touch the object \(signed separation 0.3"):
        g.state(np.eye(4), [wrong_pose])
    ok = se3.from_rotation_translation(np.diag([-1.0, -1.0, 1.0]), [1.2, 0, 0])
    st = g.state(np.eye(4), [ok])
    assert np.allclose(g.pair(0).g_fo(st.eta[0]), se3.inverse(ok), atol=1e-10)
