"""J_gc from the contact geometry (ContactModel.jacobian_from_geometry), the one formula behind
``model.jacobian(pair, eta)`` and the batched grasp kinematics; the contact geometry and J_c from
stacked surface geometry; argument errors."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.contact import (
    CONTACT_MODELS,
    ContactModel,
    ContactPair,
    GeneralContact,
    PureRolling,
    VelocityConstraintModel,
    contact_jacobian,
    get_contact_model,
    pose_cf_co,
    register_contact_model,
)
from dexkin.contact.coordinates import R_psi
from dexkin.contact.montana import contact_jacobian_from_geometry
from dexkin.contact.pair import contact_geometry, g_cf_co
from dexkin.exceptions import ArgumentError, NotFoundError
from dexkin.surfaces import Ellipsoid, Sphere, Torus

PAIR = ContactPair(Ellipsoid(0.12, 0.1, 0.08), Torus(0.05, 0.02))
ETA = np.array([[0.3, 2.8, 0.4, 0.3, 0.5], [-0.2, 0.3, 0.1, -0.4, 1.2], [0.1, -1.0, 0.2, 2.0, 3.0]])


def _bits(a, b) -> None:
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("name", sorted(CONTACT_MODELS))
def test_jacobian_is_the_geometry_formula(name) -> None:
    model = get_contact_model(name)
    cg = PAIR.geometry(ETA)
    _bits(model.jacobian_from_geometry(cg, PAIR), model.jacobian(PAIR, ETA))
    if model.jgc_kind not in ("montana", "custom"):
        _bits(model.jacobian_from_geometry(cg, None), model.jacobian(PAIR, ETA))


def test_montana_and_custom_models_need_the_pair() -> None:
    cg = PAIR.geometry(ETA)
    with pytest.raises(ArgumentError, match="Montana's J_gc needs the contact pair"):
        get_contact_model("sliding").jacobian_from_geometry(cg, None)

    class Custom(ContactModel):
        name, parameter_names = "custom_one", ("a",)

        def jacobian(self, pair, eta):
            return np.ones(np.shape(eta)[:-1] + (5, 1))

    assert Custom.jgc_kind == "custom"
    _bits(Custom().jacobian_from_geometry(cg, PAIR), np.ones((3, 5, 1)))
    with pytest.raises(ValueError, match="a custom contact model's J_gc needs the contact pair"):
        Custom().jacobian_from_geometry(cg, None)


def test_contact_geometry_and_jc_from_surface_geometry() -> None:
    """The pair's geometry is contact_geometry of its surfaces' geometry; J_c likewise."""
    cg = PAIR.geometry(ETA)
    obj = PAIR.object_surface.geometry(ETA[:, 0:2])
    fin = PAIR.finger_surface.geometry(ETA[:, 2:4])
    again = contact_geometry(ETA, obj, fin)
    for a, b in zip(cg, again, strict=True):
        for x, y in zip(a if isinstance(a, tuple) else (a,), b if isinstance(b, tuple) else (b,),
                        strict=True):
            _bits(x, y)
    _bits(contact_jacobian_from_geometry(cg), contact_jacobian(PAIR, ETA))
    psi = np.linspace(-4.0, 4.0, 9)
    _bits(g_cf_co(R_psi(psi)), pose_cf_co(psi))


def test_model_argument_errors_are_value_errors_and_unknown_names_lookup_errors() -> None:
    with pytest.raises(ValueError, match="a contact model's name must be a non-empty string"):
        VelocityConstraintModel("", ("vx",))
    with pytest.raises(ValueError, match="free velocity components must be a tuple of names"):
        VelocityConstraintModel("m", "vx")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="free velocity components must be distinct names"):
        VelocityConstraintModel("m", ("vx", "vx"))
    with pytest.raises(ValueError, match="register_contact_model needs a ContactModel; got int"):
        register_contact_model(3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="a contact model named 'rolling' exists"):
        register_contact_model(PureRolling.__new__(type("R", (PureRolling,), {"name": "rolling"})))
    with pytest.raises(LookupError, match="unknown contact model 'nope'; known models"):
        get_contact_model("nope")
    with pytest.raises(ValueError, match="a contact model is a ContactModel or one of the names"):
        get_contact_model(3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"ContactPair\.finger_surface must be a dexkin Surface"):
        ContactPair(Sphere(1.0), "sphere")  # type: ignore[arg-type]
    assert issubclass(NotFoundError, LookupError) and isinstance(GeneralContact(), ContactModel)
