"""GraspLayout: the arrays a grasp compiles into, checked against the fingers, contacts and models
they come from; the models' J_gc kinds."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.contact import (
    ContactModel,
    FixedContact,
    Frictionless,
    GeneralContact,
    PointWithFriction,
    PureRolling,
    Rolling,
    Sliding,
    SoftFinger,
)
from dexkin.contact.models import JGC_KINDS
from dexkin.fingers import Finger, FreeFinger, SerialChain, UrdfModel
from dexkin.grasp import Grasp, GraspState, PointContact, SurfaceContact
from dexkin.grasp.layout import GraspLayout
from dexkin.lie import se3
from dexkin.surfaces import Cylinder, Ellipsoid, Sphere, Torus
from helpers import six_joint_finger

#: A finger with a mimic joint of a mimic (URDF): three moving joints, two inputs.
MIMIC_URDF = """
<robot name="mimic_finger">
  <link name="base"/><link name="a"/><link name="b"/><link name="c"/>
  <joint name="q1" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.02"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="q0" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.05" rpy="0.2 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="2" effort="1" velocity="1"/></joint>
  <joint name="q2" type="revolute"><parent link="b"/><child link="c"/>
    <origin xyz="0 0 0.04"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="2" effort="1" velocity="1"/>
    <mimic joint="q1" multiplier="-0.5" offset="0.1"/></joint>
</robot>
"""


class WrappedFinger(Finger):
    """A user Finger (not a chain, not a pose) delegating to a chain: the "method" kind."""

    def __init__(self, chain: SerialChain) -> None:
        self._c, self.name = chain, chain.name

    dof = property(lambda self: self._c.dof)
    num_links = property(lambda self: self._c.num_links)
    base = property(lambda self: self._c.base)
    config_shape = property(lambda self: self._c.config_shape)
    joint_limits = property(lambda self: self._c.joint_limits)

    def forward_kinematics(self, theta, link=None):
        return self._c.forward_kinematics(theta, link)

    def body_jacobian(self, theta, link=None):
        return self._c.body_jacobian(theta, link)

    def integrate(self, theta, theta_dot, dt=1.0):
        return self._c.integrate(theta, theta_dot, dt)

    def check_contact_link(self, link, label=None):
        self._c.check_contact_link(link, label)

    def config_for_link_pose(self, g_palm_link, link=None, **kw):
        return self._c.config_for_link_pose(g_palm_link, link, **kw)


class DoubledRolling(PureRolling):
    """A user model with its own jacobian (so its J_gc kind is custom)."""

    name = "doubled_rolling"

    def jacobian(self, pair, eta):
        return 2.0 * super().jacobian(pair, eta)


def mixed_grasp() -> Grasp:
    """Every branch of the layout: a 6-joint chain with a contact on the tip and one on link 3,
    a URDF finger with a mimic joint (tip and link 2), a user finger, a free fingertip with two
    contacts; torus, sphere and cylinder fingertips; pure rolling, sliding (Montana), rolling,
    a custom model, general, fixed and soft-finger contacts; one contact on a second chart of
    the object; an object surface frame away from the object frame."""
    mim = UrdfModel.from_string(MIMIC_URDF, source="mimic.urdf").finger("base", "c", name="mim")
    fingers = [six_joint_finger("arm", -0.2), mim,
               WrappedFinger(six_joint_finger("wrap", 0.2)), FreeFinger("tip")]
    tip = se3.from_rotation_translation(np.eye(3), [0, 0, 0.02])
    obj = Ellipsoid(0.12, 0.1, 0.08)
    contacts = [
        SurfaceContact("arm", "pure_rolling", Torus(0.05, 0.02), surface_pose=tip),
        SurfaceContact("mim", "sliding", Sphere(0.03)),
        SurfaceContact("wrap", "rolling", Sphere(0.03), link=4),
        SurfaceContact("tip", DoubledRolling(), Cylinder(0.02)),
        SurfaceContact("arm", "general", Sphere(0.03), link=3, object_chart=obj.second_chart()),
        SurfaceContact("mim", "fixed", Sphere(0.03), link=2),
        SurfaceContact("tip", "soft_finger", Sphere(0.03)),
    ]
    return Grasp(fingers, contacts, object_surface=obj,
                 object_surface_pose=se3.exp(np.array([0.01, 0.0, -0.02, 0.1, 0.2, 0.0])))


def mixed_state(grasp: Grasp, shape: tuple[int, ...], seed: int = 0) -> GraspState:
    """Random states (closure is not needed for the matrices) inside every chart's domain."""
    rng = np.random.default_rng(seed)
    configs = tuple(se3.exp(0.3 * rng.standard_normal(shape + (6,))) if f.config_is_pose
                    else 0.3 * rng.standard_normal(shape + (f.dof,)) for f in grasp.fingers)
    eta = np.tile([0.3, 1.0, 0.2, 0.3, 0.5], shape + (grasp.m, 1))
    eta = eta + 0.1 * rng.standard_normal(shape + (grasp.m, 5))
    return GraspState(se3.exp(0.2 * rng.standard_normal(shape + (6,))), configs, eta)


def point_grasp() -> Grasp:
    """Point contacts (on a chain link and a free fingertip) mixed with a surface contact."""
    fingers = [six_joint_finger("a", -0.2), FreeFinger("t")]
    contacts = [PointContact("a", "point_with_friction", [0.0, 0.01, 0.0], [0.0, 0.0, 1.0]),
                SurfaceContact("t", "rolling", Sphere(0.03)),
                PointContact("a", "soft_finger", [0.01, 0.0, 0.0], [0.0, 1.0, 1.0], link=5),
                PointContact("t", "frictionless", [0.0, 0.0, 0.01], [1.0, 0.0, 0.0])]
    return Grasp(fingers, contacts, object_surface=Sphere(0.1))


def point_state(grasp: Grasp, shape: tuple[int, ...], seed: int = 0) -> GraspState:
    rng = np.random.default_rng(seed)
    eta = np.zeros(shape + (grasp.m, 5))
    eta[..., 1, :] = [0.2, 0.3, 0.1, -0.4, 1.0]
    return GraspState(se3.exp(0.2 * rng.standard_normal(shape + (6,))),
                      (0.3 * rng.standard_normal(shape + (6,)),
                       se3.exp(0.3 * rng.standard_normal(shape + (6,)))), eta)


# ---------------------------------------------------------------------------------- the layout
def test_layout_is_compiled_once_and_read_only() -> None:
    g = mixed_grasp()
    lay = g.layout
    assert g.layout is lay and isinstance(lay, GraspLayout)
    for name, value in vars(lay).items():
        values = value if isinstance(value, tuple) else (value,)
        for v in values:
            if isinstance(v, np.ndarray):
                assert not v.flags.writeable, name
    with pytest.raises(AttributeError):
        lay.m = 3  # type: ignore[misc]


def test_sizes_and_columns_follow_the_grasp() -> None:
    g = mixed_grasp()
    lay = g.layout
    assert (lay.m, lay.n, lay.cdof) == (g.m, g.n, g.cdof)
    assert lay.wrench_dims == g.wrench_dims
    assert lay.dims == tuple(c.model.dim for c in g.contacts)
    assert lay.contact_kinds == ("chain", "chain", "method", "pose", "chain", "chain", "pose")
    assert lay.finger_kinds == ("chain", "chain", "method", "pose")
    col = 6
    for k, c in enumerate(g.contacts):
        assert lay.finger_columns[k] == g.columns(c.finger)
        np.testing.assert_array_equal(lay.column_indices[k],
                                      np.arange(g.n)[g.columns(c.finger)])
        assert lay.gc_columns[k] == slice(col, col + c.model.dim)
        col += c.model.dim
        assert lay.fingers[lay.contact_finger[k]].name == c.finger
    assert not lay.block_diagonal  # several contacts on one finger
    assert [s.stop - s.start for s in lay.wrench_columns] == list(g.wrench_dims)


def test_chains_are_the_fingers_chain_arrays_padded() -> None:
    """Row i holds contact i's chain (Finger.chain_arrays), zero screws and coupling rows
    beyond its joints, the finger's coupling in its own columns of θ."""
    g = mixed_grasp()
    lay = g.layout
    assert lay.n_max == 6
    for k, c in enumerate(g.contacts):
        fin = g.finger(c.finger)
        arr = fin.chain_arrays(c.link)
        if arr is None:
            assert lay.chain_joints[k] == 0 and not lay.screws[k].any()
            assert not lay.coupling[k].any()
            continue
        nk = arr.screws.shape[0]
        assert lay.chain_joints[k] == nk
        np.testing.assert_array_equal(lay.screws[k, :nk], arr.screws)
        assert not lay.screws[k, nk:].any()
        np.testing.assert_array_equal(lay.coupling[k, :nk, g.columns(c.finger)], arr.coupling)
        others = np.ones(g.n, bool)
        others[g.columns(c.finger)] = False
        assert not lay.coupling[k][:, others].any() and not lay.coupling[k, nk:].any()
        np.testing.assert_array_equal(lay.g0[k], arr.g0)
        np.testing.assert_array_equal(lay.base[k], arr.base)
        identity = np.array_equal(arr.coupling, np.eye(nk, fin.dof))
        assert (lay.chain_coupling[k] is None) == identity
    assert lay.chain_coupling[1] is not None  # the mimic finger's tip
    np.testing.assert_array_equal(lay.chain_contacts, [0, 1, 4, 5])
    np.testing.assert_array_equal(lay.chain_screws, lay.screws[lay.chain_contacts])


def test_surfaces_frames_and_groups() -> None:
    g = mixed_grasp()
    lay = g.layout
    assert lay.has_surface.all() and lay.surface_contacts.tolist() == list(range(g.m))
    for k, c in enumerate(g.contacts):
        assert lay.object_charts[k] is (c.object_chart or g.object_surface)
        assert lay.finger_surfaces[k] is c.surface
        np.testing.assert_array_equal(lay.surface_pose[k], c.surface_pose)
        assert lay.pairs[k].object_surface is lay.object_charts[k]
    # Equal surfaces (four separate Sphere(0.03) objects) share one batched call.
    sizes = sorted(grp.contacts.size for grp in lay.finger_groups)
    assert sizes == [1, 1, 5]
    assert sorted(grp.contacts.size for grp in lay.object_groups) == [1, 6]
    for grp in lay.object_groups + lay.finger_groups:
        np.testing.assert_array_equal(lay.surface_contacts[grp.positions], grp.contacts)
    np.testing.assert_array_equal(lay.object_surface_pose, g.object_surface_pose)
    np.testing.assert_array_equal(lay.Ad_object_surface, se3.adjoint(g.object_surface_pose))


def test_point_contacts_keep_their_fixed_frames() -> None:
    g = point_grasp()
    lay = g.layout
    np.testing.assert_array_equal(lay.point_contacts, [0, 2, 3])
    np.testing.assert_array_equal(lay.surface_contacts, [1])
    np.testing.assert_array_equal(lay.surface_index, [-1, 0, -1, -1])
    for k in (0, 2, 3):
        np.testing.assert_array_equal(lay.point_frames[k], g.contacts[k].frame_in_link())
        assert lay.pairs[k] is None and lay.object_charts[k] is None
    np.testing.assert_array_equal(lay.point_frames[1], np.eye(4))


def test_model_codes_and_wrench_rows() -> None:
    g = mixed_grasp()
    lay = g.layout
    assert lay.jgc_kinds == ("pure_rolling", "montana", "rolling", "custom", "identity", "empty",
                             "pure_rolling")
    assert [JGC_KINDS[c] for c in lay.jgc_codes] == list(lay.jgc_kinds)
    for k, c in enumerate(g.contacts):
        H = c.model.constraint_matrix()
        np.testing.assert_array_equal(lay.constraint_matrices[k], H)
        np.testing.assert_array_equal(np.eye(6)[lay.wrench_rows[k]], H)


# ---------------------------------------------------------------------------------- J_gc kinds
def test_builtin_models_declare_their_jgc_kind() -> None:
    expected = {PureRolling: "pure_rolling", SoftFinger: "pure_rolling", Rolling: "rolling",
                PointWithFriction: "rolling", GeneralContact: "identity",
                Frictionless: "identity", FixedContact: "empty", Sliding: "montana"}
    for cls, kind in expected.items():
        assert cls.jgc_kind == kind, cls
    assert ContactModel.from_free_velocities("mine", ("vx", "wz")).jgc_kind == "montana"


def test_a_subclass_with_its_own_jacobian_is_custom() -> None:
    class OwnJacobian(Rolling):
        def jacobian(self, pair, eta):
            return super().jacobian(pair, eta)

    class OwnGeometryJacobian(PureRolling):
        def jacobian_from_geometry(self, cg, pair=None):
            return super().jacobian_from_geometry(cg, pair)

    class Declared(PureRolling):
        jgc_kind = "pure_rolling"

        def jacobian(self, pair, eta):
            return super().jacobian(pair, eta)

    class Renamed(Rolling):
        name = "renamed"

    assert OwnJacobian.jgc_kind == "custom"
    assert OwnGeometryJacobian.jgc_kind == "custom"
    assert Declared.jgc_kind == "pure_rolling"  # it says which formula it is
    assert Renamed.jgc_kind == "rolling"
    assert DoubledRolling.jgc_kind == "custom"


def test_surfaces_group_by_class_and_parameter_values() -> None:
    from dexkin.grasp.layout import _surface_key

    assert _surface_key(Sphere(0.03)) == _surface_key(Sphere(0.03))
    assert _surface_key(Sphere(0.03)) != _surface_key(Sphere(0.0300001))
    assert _surface_key(Ellipsoid(1, 2, 3)) != _surface_key(Ellipsoid(1, 3, 2))
    assert _surface_key(Sphere(0.03)) != _surface_key(Ellipsoid(0.03, 0.03, 0.03))


def test_from_grasp_refuses_what_is_not_a_grasp() -> None:
    import dexkin.grasp
    from dexkin.exceptions import ArgumentError

    assert dexkin.grasp.GraspLayout is GraspLayout
    for bad in (None, "grasp", object()):
        with pytest.raises(ArgumentError, match="needs a Grasp; got"):
            GraspLayout.from_grasp(bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        GraspLayout.from_grasp(3)  # type: ignore[arg-type]
