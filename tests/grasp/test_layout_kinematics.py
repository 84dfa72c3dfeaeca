"""The batched kinematics (dexkin.grasp.batched) against independent numbers — finite differences
on the manifold, each finger's own forward kinematics, each model's constraint rows — and its two
fronts (GraspKinematics, CompiledGrasp) against each other, to the last bit."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.exceptions import (
    ArgumentError,
    ChainDefinitionError,
    ChartDomainError,
    MissingGeometryError,
    NotFoundError,
)
from dexkin.fast import CompiledGrasp
from dexkin.fingers import FreeFinger
from dexkin.grasp import Grasp, GraspState, SurfaceContact, batched
from dexkin.lie import se3
from dexkin.surfaces import Ellipsoid, Sphere
from helpers import six_joint_finger

from .test_layout import mixed_grasp, mixed_state, point_grasp, point_state

#: Central differences with step H are accurate to ~H² (≈1e-10 here) plus rounding/H (≈1e-11).
H = 1e-5
FD_TOL = 1e-8


def _core(grasp: Grasp, state: GraspState, check: bool = True) -> batched.BatchedKinematics:
    return batched.evaluate(grasp.layout, state.finger_configs, state.object_pose, state.eta,
                            check=check)


def _bits(a: np.ndarray, b: np.ndarray) -> None:
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.fixture(scope="module")
def mixed():
    g = mixed_grasp()
    return g, mixed_state(g, (3,))


def test_links_equal_each_fingers_own_kinematics(mixed) -> None:
    """Padded, coupled chains, free fingertips and user fingers, all contacts at once: the poses
    and body Jacobians of the fingers' own forward_kinematics / body_jacobian."""
    g, st = mixed
    core = _core(g, st)
    for k, c in enumerate(g.contacts):
        i = g.fingers.index(g.finger(c.finger))
        fin, cfg = g.fingers[i], st.finger_configs[i]
        np.testing.assert_allclose(core.g_palm_link[:, k], fin.forward_kinematics(cfg, c.link),
                                   rtol=0, atol=1e-14)
        np.testing.assert_allclose(core.J_link[k], fin.body_jacobian(cfg, c.link), rtol=0,
                                   atol=1e-14)


def test_link_jacobians_are_derivatives_on_the_manifold(mixed) -> None:
    """``(g⁻¹(θ − h e_j) g(θ + h e_j))^∨ / 2h`` → column j of each link's body Jacobian (free
    fingertips moved by ``g exp(±h e_j)``, their inputs being the body twist)."""
    g, st = mixed
    lay = g.layout
    core = _core(g, st)
    for i, fin in enumerate(g.fingers):
        for j in range(fin.dof):
            moved = []
            for s in (-H, H):
                cfgs = list(st.finger_configs)
                if fin.config_is_pose:
                    cfgs[i] = cfgs[i] @ se3.exp(s * np.eye(6)[j])
                else:
                    cfgs[i] = cfgs[i] + s * np.eye(fin.dof)[j]
                moved.append(batched.link_kinematics(lay, cfgs, (3,), check=True)[0])
            fd = se3.log(se3.inverse(moved[0]) @ moved[1]) / (2 * H)  # (3, m, 6)
            for k in range(g.m):
                if lay.contact_finger[k] == i:
                    np.testing.assert_allclose(core.J_link[k][..., j], fd[:, k], atol=FD_TOL)


def test_contact_jacobian_is_the_derivative_of_eq3(mixed) -> None:
    """J_c η̇ is the body velocity of ``g_lo(η) = g_{l s} g_fo(η) g_{O S_o}⁻¹`` (eq. 3), by
    central differences of the batched contact geometry itself."""
    g, st = mixed
    lay = g.layout
    core = _core(g, st)

    def g_lo(eta):
        cg = batched.contact_geometries(lay, eta, check=True)
        return lay.surface_pose @ cg.g_fo @ se3.inverse(lay.object_surface_pose)

    for q in range(5):
        e = np.zeros(5)
        e[q] = H
        fd = se3.log(se3.inverse(g_lo(st.eta - e)) @ g_lo(st.eta + e)) / (2 * H)
        np.testing.assert_allclose(core.J_c[..., q], fd, atol=FD_TOL)


def test_model_constraints_annihilate_the_contact_motion(mixed) -> None:
    """``H_i Ad_{g_{c_i o}(η)} J_c J_gc = 0``: the motions a model admits move nothing it holds
    (its constraint rows are the wrench basis of G, eq. 12); ``g_{c o}(η)`` is the object in the
    contact frame by eq. (3), ``g_{c_f f}(α_f) g_fo(η) g_{O S_o}⁻¹``."""
    g, st = mixed
    lay = g.layout
    core = _core(g, st)
    g_lo_eta = lay.surface_pose @ core.geometry.g_fo @ se3.inverse(lay.object_surface_pose)
    g_co = se3.inverse(core.g_link_contact) @ g_lo_eta
    for k, c in enumerate(g.contacts):
        M = (c.model.constraint_matrix() @ se3.adjoint(g_co[:, k]) @ core.J_c_of(k)
             @ core.J_gc_of(k))
        np.testing.assert_allclose(M, 0.0, atol=1e-12)


def test_closure_residual_equals_the_per_contact_formula(mixed) -> None:
    """Eq. (5) per contact from each finger's own kinematics and each pair's g_fo."""
    g, st = mixed
    res = _core(g, st).closure_residual
    for k, c in enumerate(g.contacts):
        i = g.fingers.index(g.finger(c.finger))
        g_lo = se3.inverse(g.fingers[i].forward_kinematics(st.finger_configs[i], c.link)) \
            @ st.object_pose
        X = c.surface_pose @ g.pair(k).g_fo(st.eta[:, k]) @ se3.inverse(g.object_surface_pose)
        np.testing.assert_allclose(res[:, k], np.linalg.norm(se3.log(se3.inverse(X) @ g_lo),
                                                             axis=-1), rtol=0, atol=1e-13)


def test_point_contacts_give_G_and_J_h_from_their_fixed_frames() -> None:
    """G's columns ``(H Ad_{g_{c o}})ᵀ`` and J_h's rows ``H Ad_{g_{l c}}⁻¹ J`` built per contact
    from the fixed contact frames; J_c and J_oc refused as before."""
    g = point_grasp()
    st = point_state(g, (2,))
    kin = g.kinematics(st)
    cols, rows = [], []
    for k, c in enumerate(g.contacts):
        g_lc = kin.g_link_contact[:, k]
        H = c.model.constraint_matrix()
        cols.append(H @ se3.adjoint(se3.inverse(g_lc) @ kin.g_link_obj[:, k]))
        J = np.zeros((2, 6, g.n))
        J[..., g.columns(c.finger)] = kin.J_pf[k]
        rows.append(H @ se3.adjoint(se3.inverse(g_lc)) @ J)
        if not c.has_surface:
            np.testing.assert_allclose(g_lc, np.broadcast_to(c.frame_in_link(), (2, 4, 4)))
    np.testing.assert_allclose(kin.G, np.swapaxes(np.concatenate(cols, axis=-2), -1, -2),
                               atol=1e-14)
    np.testing.assert_allclose(kin.J_h, np.concatenate(rows, axis=-2), atol=1e-14)
    assert kin.J_c(1).shape == (2, 6, 5)
    for what in ("J_oc", "J_d"):
        with pytest.raises(MissingGeometryError, match=f"{what} needs the contact coordinates"):
            getattr(kin, what)
    with pytest.raises(MissingGeometryError, match="J_c needs"):
        kin.J_c(0)


@pytest.mark.parametrize("shape", [(), (1,), (3, 2)])
def test_batch_shapes_give_the_unbatched_numbers(mixed, shape) -> None:
    g, _ = mixed
    st = mixed_state(g, shape, seed=3)
    kin = g.kinematics(st)
    flat = [GraspState(st.object_pose[ix], tuple(c[ix] for c in st.finger_configs),
                       st.eta[ix]) for ix in np.ndindex(shape)]
    for ix, s in zip(np.ndindex(shape), flat, strict=True):
        one = g.kinematics(s)
        for name in ("J_oc", "J_f", "G", "J_h", "J_d", "g_palm_contact", "closure_residual"):
            np.testing.assert_allclose(getattr(kin, name)[ix], getattr(one, name), rtol=0,
                                       atol=1e-14)


# ---------------------------------------------------------------------------------- the fronts
def _chain_grasp() -> tuple[Grasp, GraspState]:
    """The chain fingers of the mixed grasp (CompiledGrasp takes serial chains only)."""
    full = mixed_grasp()
    keep = [k for k, c in enumerate(full.contacts) if c.finger in ("arm", "mim")]
    g = Grasp(full.fingers[:2], [full.contacts[k] for k in keep], full.object_surface,
              full.object_surface_pose)
    st = mixed_state(full, (5,), seed=7)
    return g, GraspState(st.object_pose, st.finger_configs[:2], st.eta[:, keep])


def test_compiled_and_reference_are_one_code() -> None:
    """The same numbers to the last bit, validated or lean, for a batch of states."""
    g, st = _chain_grasp()
    cg = CompiledGrasp(g)
    kin = g.kinematics(st)
    for check in (True, False):
        fk = cg.evaluate_state(st, check=check)
        for name in ("J_oc", "J_f", "G", "J_h", "g_palm_link", "g_link_obj", "g_palm_contact"):
            _bits(getattr(fk, name), getattr(kin, name))
        for k in range(g.m):
            _bits(fk.J_c[:, k], kin.J_c(k))
            _bits(fk.J_gc[k], kin.J_gc(k))
            J = np.zeros((5, 6, g.n))
            J[..., g.columns(g.contacts[k].finger)] = kin.J_pf[k]
            _bits(fk.J_pf[:, k], J)


def test_compiled_errors_name_the_contact_and_batch_index() -> None:
    """With check=True a chart-domain violation is the reference's message (the first contact
    in order, the object's chart first), at the index in the caller's batch."""
    g, st = _chain_grasp()
    cg = CompiledGrasp(g)
    th, g_po, eta = cg.state_arrays(st)
    bad = np.array(eta)
    bad[3, 1, 0] = 2.0  # beyond the pole of the object's chart, contact 1
    bad[4, 2, 2] = 2.0  # and of a finger's, contact 2
    first = r"^alpha_o \(eta\[\.\.\., 0:2\]\) = \[2\.0, .*at batch index \(3,\)"
    with pytest.raises(ChartDomainError, match=first):
        cg.evaluate(th, g_po, bad)
    with pytest.raises(ChartDomainError, match=r"alpha_o .* at batch index \(3,\)"):
        g.kinematics(GraspState(st.object_pose, st.finger_configs, bad))


def test_compiled_refuses_what_its_consumers_cannot_take() -> None:
    g = mixed_grasp()
    with pytest.raises(Exception, match="serial-chain fingers; contact 2") as err:
        CompiledGrasp(g)
    assert err.type.__name__ == "UnsupportedGraspError"


# ---------------------------------------------------------------------------------- grasp errors
def test_grasp_argument_errors_are_value_errors_and_lookups_lookup_errors() -> None:
    """The messages of before; the classes ArgumentError (a ValueError), NotFoundError (a
    LookupError) and ChainDefinitionError for a link a finger does not have."""
    arm, tip = six_joint_finger("arm", 0.0), FreeFinger("tip")
    c = SurfaceContact("arm", "rolling", Sphere(0.02))
    with pytest.raises(ValueError, match=r"finger names must be unique; got \['arm', 'arm'\]"):
        Grasp([arm, arm], [c], Sphere(1.0))
    with pytest.raises(ValueError, match="a grasp needs at least one contact"):
        Grasp([arm], [], Sphere(1.0))
    with pytest.raises(ValueError, match=r"contact 0 \(contact on finger 'arm'\) is a surface "
                                         "contact but the object has no surface"):
        Grasp([arm], [c], None)
    with pytest.raises(LookupError, match="names finger 'nope'; known fingers"):
        Grasp([arm], [SurfaceContact("nope", "rolling", Sphere(0.02))], Sphere(1.0))
    with pytest.raises(ChainDefinitionError, match=r"contact 0 \(contact on finger 'tip'\): a "
                                                   "free fingertip has one link"):
        Grasp([tip], [SurfaceContact("tip", "rolling", Sphere(0.02), link=2)], Sphere(1.0))
    g = Grasp([arm, tip], [c, SurfaceContact("tip", "rolling", Sphere(0.02))], Ellipsoid(1, 1, 1))
    with pytest.raises(NotFoundError, match="no finger named 'x'; known"):
        g.finger("x")
    with pytest.raises(ArgumentError, match="finger 'arm' has no configuration and no surface "
                                            "contact with a known eta"):
        g.state(np.eye(4), {"tip": np.eye(4)})
    assert issubclass(ArgumentError, ValueError) and issubclass(NotFoundError, LookupError)
