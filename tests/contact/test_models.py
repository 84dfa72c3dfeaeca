"""Contact models (eq. 1): each J_gc against Montana and exact rigid motion."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.contact import (
    CONTACT_MODELS,
    VELOCITY_COMPONENTS,
    ContactModel,
    GeneralContact,
    PureRolling,
    VelocityConstraintModel,
    get_contact_model,
    register_contact_model,
    relative_velocity,
)
from dexkin.exceptions import DexkinError, ShapeError

from .test_montana import exact_eta_dot

MODELS = ["pure_rolling", "rolling", "sliding", "general", "fixed"]
EXPECTED_DIM = {"pure_rolling": 2, "rolling": 3, "sliding": 3, "general": 5, "fixed": 0}


def test_registry_has_every_model_with_its_dimension() -> None:
    for name, dim in EXPECTED_DIM.items():
        m = get_contact_model(name)
        assert m.name == name and m.dim == dim
        assert len(m.parameter_names) == dim
    assert set(MODELS) <= set(CONTACT_MODELS)


@pytest.mark.parametrize("name", MODELS)
def test_model_velocity_satisfies_its_constraints_and_rigid_motion(pair_eta, name) -> None:
    """η̇ = J_gc η̇_gc gives a relative velocity with the model's constrained components zero, and
    moving the bodies by that relative velocity reproduces η̇ (exact re-location)."""
    pair, eta = pair_eta
    m = get_contact_model(name)
    J = m.jacobian(pair, eta)
    assert J.shape == (5, m.dim)
    rng = np.random.default_rng(20)
    g = rng.normal(size=m.dim)
    eta_dot = m.eta_dot(pair, eta, g)
    V_c = relative_velocity(pair, eta, eta_dot)
    constrained = [i for i, c in enumerate(VELOCITY_COMPONENTS) if c not in m.free_velocities]
    assert np.allclose(V_c[constrained], 0.0, atol=1e-12), V_c
    assert np.allclose(m.constraint_matrix() @ V_c, 0.0, atol=1e-12)
    if m.dim:
        assert np.allclose(exact_eta_dot(pair, eta, V_c), eta_dot, atol=2e-6, rtol=1e-6)


def test_pure_rolling_is_eq2_and_uses_no_curvature(pair_eta) -> None:
    """J_gc = [I; J_roll] with J_roll = [M_f⁻¹ R_ψ M_o; (T_f R_ψ + T_o) M_o] (eq. 2): built here by
    hand from the surfaces, and equal to Montana's matrix restricted to (ω_x, ω_y)."""
    pair, eta = pair_eta
    cg = pair.geometry(eta)
    Rp, Mo, Mf = cg.R_psi, cg.obj.metric, cg.fin.metric
    J_roll = np.vstack([np.linalg.inv(Mf) @ Rp @ Mo, (cg.fin.torsion @ Rp + cg.obj.torsion) @ Mo])
    J = PureRolling().jacobian(pair, eta)
    assert np.allclose(J, np.vstack([np.eye(2), J_roll]), atol=1e-12)
    # Same column space as Montana's map of (ω_x, ω_y).
    via_montana = VelocityConstraintModel("w", ("wx", "wy")).jacobian(pair, eta)
    P = J @ np.linalg.pinv(J)
    assert np.allclose(P @ via_montana, via_montana, atol=1e-10)


def test_rolling_spans_montana_with_spin(pair_eta) -> None:
    pair, eta = pair_eta
    J = get_contact_model("rolling").jacobian(pair, eta)
    ref = VelocityConstraintModel("r", ("wx", "wy", "wz")).jacobian(pair, eta)
    assert np.linalg.matrix_rank(np.hstack([J, ref]), tol=1e-8) == 3


def test_general_and_fixed(pair_eta) -> None:
    pair, eta = pair_eta
    assert np.array_equal(GeneralContact().jacobian(pair, eta), np.eye(5))
    J0 = get_contact_model("fixed").jacobian(pair, np.stack([eta, eta]))
    assert J0.shape == (2, 5, 0)


@pytest.mark.parametrize("batch", [(), (1,), (3, 2)])
@pytest.mark.parametrize("name", MODELS)
def test_models_batch(pair_eta, name, batch) -> None:
    pair, eta = pair_eta
    m = get_contact_model(name)
    etas = eta + 0.03 * np.random.default_rng(21).normal(size=batch + (5,))
    J = m.jacobian(pair, etas)
    assert J.shape == batch + (5, m.dim)
    for idx in np.ndindex(*batch):
        assert np.allclose(J[idx], m.jacobian(pair, etas[idx]), atol=1e-13)


def test_user_model_from_free_velocities(pair_eta, monkeypatch) -> None:
    from dexkin.contact import models

    # the registry is global: register into a copy, so later tests see the shipped models only
    monkeypatch.setattr(models, "CONTACT_MODELS", dict(models.CONTACT_MODELS))
    pair, eta = pair_eta
    m = ContactModel.from_free_velocities("slide_x_roll_y", ("vx", "wy"))
    eta_dot = m.eta_dot(pair, eta, [0.3, -0.2])
    V = relative_velocity(pair, eta, eta_dot)
    assert np.allclose(V, [0.3, 0, 0, 0, -0.2, 0], atol=1e-12)
    register_contact_model(m, replace=True)
    assert get_contact_model("slide_x_roll_y") is m
    with pytest.raises(DexkinError, match="exists"):
        register_contact_model(m)


def test_bad_model_inputs() -> None:
    with pytest.raises(DexkinError, match=r"unknown contact model 'rollin'.*pure_rolling"):
        get_contact_model("rollin")
    with pytest.raises(DexkinError, match="free velocity components"):
        VelocityConstraintModel("bad", ("vz",))
    with pytest.raises(DexkinError, match="free velocity components"):
        VelocityConstraintModel("bad", ("wx", "wx"))


def test_eta_gc_shape_is_checked(pair_eta) -> None:
    pair, eta = pair_eta
    with pytest.raises(ShapeError, match=r"eta_gc must have shape \(\.\.\., 2\); got shape \(3,\)"):
        PureRolling().eta_dot(pair, eta, [1.0, 2.0, 3.0])
