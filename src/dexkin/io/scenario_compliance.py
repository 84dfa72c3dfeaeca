"""The scenario's ``compliance:`` block: springs of a compliant, synergy-actuated hand.

:class:`ComplianceSpec` (with :class:`SynergiesSpec`) validates the block's values — positive
stiffnesses, finite numbers (``true`` is refused), rectangular
synergy matrices, no unknown keys — and :func:`compliance_size_problem` its sizes against the
scenario's contacts (each contact's transmitted rows), joints and synergies.
:class:`~dexkin.io.scenario_schema.Scenario` runs it when the joints are known from the file
(free, chain and fixed fingers); :mod:`dexkin.app.compliance` runs it again on the built grasp
(fingers read from URDF or MJCF files).  The values are data: :mod:`dexkin.app.compliance`
turns them into a :class:`dexkin.compliance.StiffnessModel`.  docs/scenarios.md §11 describes
the block.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Annotated, Any

import numpy as np
from pydantic import BeforeValidator, Discriminator, Field, Tag, model_validator

from dexkin.contact.models import VELOCITY_COMPONENTS, get_contact_model
from dexkin.io._messages import _short
from dexkin.io.scenario_values import FiniteFloat, PositiveFloat, _fail, _length, _Spec

__all__ = [
    "ComplianceSpec",
    "SynergiesSpec",
    "compliance_size_problem",
    "contact_rows_of",
]

def _number_or_list(v: Any) -> Any:
    """Refuse what is neither a number nor a list before the tagged union reads it."""
    if isinstance(v, Mapping) or v is None:
        raise _fail(f"expected a number or a list of numbers; got {_short(v)}")
    return v


def _kind(v: Any) -> str:
    return "list" if isinstance(v, list | tuple) else "number"


def _not_bool(v: Any) -> Any:
    """Refuse true/false where a number is meant (pydantic would read them as 1 and 0)."""
    if isinstance(v, bool):
        raise _fail(f"expected a number; got {v}")
    return v


#: The block's numbers: a boolean is refused (text such as YAML's 1e3, read as a string, is read
#: as its number, as everywhere in the schema).
_Positive = Annotated[PositiveFloat, BeforeValidator(_not_bool)]
_Finite = Annotated[FiniteFloat, BeforeValidator(_not_bool)]
#: A positive stiffness: one number, or a list of them (its length checked by the block).
Stiffness = Annotated[
    Annotated[_Positive, Tag("number")] | Annotated[list[_Positive], Tag("list")],
    Discriminator(_kind), BeforeValidator(_number_or_list)]
#: A wrench (force, torque) or any 6 numbers.
Vec6 = Annotated[list[_Finite], _length(6)]


class SynergiesSpec(_Spec):
    """``{matrix, stiffness?}``: the synergy matrix S (θ_r = S z; n rows, n_z columns) and K_z.

    ``stiffness`` is one number or one per synergy (the diagonal of K_z); without it the
    synergies are rigid (K_z⁻¹ = 0).
    """

    matrix: Annotated[list[Annotated[list[_Finite], Field(min_length=1)]],
                      Field(min_length=1)]
    stiffness: Stiffness | None = None

    @model_validator(mode="after")
    def _check(self) -> SynergiesSpec:
        nz = len(self.matrix[0])
        for i, row in enumerate(self.matrix):
            if len(row) != nz:
                raise _fail(f"every row needs the {nz} columns of row 0 (one per synergy); "
                            f"got {len(row)}: {_short(row)}", f"matrix[{i}]")
        if isinstance(self.stiffness, list) and len(self.stiffness) != nz:
            raise _fail(f"needs one number, or one per synergy ({nz}, the columns of matrix); "
                        f"got {len(self.stiffness)}: {_short(self.stiffness)}", "stiffness")
        return self

    @property
    def n_z(self) -> int:
        """Number of synergies (columns of the matrix)."""
        return len(self.matrix[0])


class ComplianceSpec(_Spec):
    """The ``compliance:`` block: springs of a compliant, synergy-actuated hand.

    ``contact_stiffness`` has one entry per contact: a number (k·I on its translational rows)
    or its contact-frame diagonal, one number per row it transmits (a soft finger: v_x, v_y,
    v_z, ω_z; a contact that transmits a torque needs the diagonal).  ``joint_stiffness`` is
    one number or one per joint (finger input).  ``synergies`` (optional) is
    :class:`SynergiesSpec`; without it S = I (the references are the joints').
    ``synergy_reference`` is a change Δz_r of the synergy (or joint) reference,
    ``external_wrench`` a wrench Δw on the object (force, torque; object frame).
    ``contact_preload`` is the contact wrenches λ₀ of a loaded grasp, one number per row of
    the grasp map (each contact's transmitted components in its contact frame, in contact
    order): with it the analysis adds the geometric stiffness, and the responses to
    ``synergy_reference`` and ``external_wrench`` with it.  Sizes are checked against the
    scenario by :func:`compliance_size_problem`.
    """

    contact_stiffness: Annotated[list[Stiffness], Field(min_length=1)]
    joint_stiffness: Stiffness
    synergies: SynergiesSpec | None = None
    synergy_reference: Annotated[list[_Finite], Field(min_length=1)] | None = None
    external_wrench: Vec6 | None = None
    contact_preload: Annotated[list[_Finite], Field(min_length=1)] | None = None


def contact_rows_of(model: str) -> tuple[str, ...]:
    """The V_c components (``vx`` … ``wz``) a contact of the named model transmits, in order."""
    keep = get_contact_model(model).constraint_matrix()
    return tuple(VELOCITY_COMPONENTS[int(np.argmax(r))] for r in keep)


def compliance_size_problem(spec: ComplianceSpec, models: Sequence[str],
                            n: int | None) -> tuple[str, str] | None:
    """The first size problem of a compliance block, or None.

    Args:
        spec: the block.
        models: the contact model of each contact, in scenario order.
        n: the number of joints (finger inputs), or None when not known yet (a finger read from
            a URDF or MJCF file: checked again when the scenario is built).

    Returns:
        ``(key path below compliance, message)``.
    """
    m = len(models)
    ks = spec.contact_stiffness
    if len(ks) != m:
        return "contact_stiffness", (f"needs one entry per contact ({m}); got {len(ks)}: "
                                     f"{_short(ks)}")
    for k, (model, v) in enumerate(zip(models, ks, strict=True)):
        rows = contact_rows_of(model)
        names = ", ".join(rows)
        torque = any(r.startswith("w") for r in rows)
        if isinstance(v, list) and len(v) != len(rows):
            either = "" if torque else "one number or "
            return f"contact_stiffness[{k}]", (
                f"contact {k} ({model}) transmits {len(rows)} wrench components ({names}, "
                f"contact frame): give {either}{len(rows)} stiffnesses; got {len(v)}: "
                f"{_short(v)}")
        if not isinstance(v, list) and torque:
            return f"contact_stiffness[{k}]", (
                f"contact {k} ({model}) transmits a torque: give its {len(rows)} contact-frame "
                f"stiffnesses ({names}; a number stiffens only the translational rows); got "
                f"{_short(v)}")
    lam = spec.contact_preload
    all_rows = [contact_rows_of(model) for model in models]
    c = sum(len(r) for r in all_rows)
    if lam is not None and len(lam) != c:
        per = "; ".join(f"{k}: {', '.join(r)}" for k, r in enumerate(all_rows))
        return "contact_preload", (f"needs one value per row of the grasp map ({c}: each "
                                   f"contact's transmitted components in its contact frame, "
                                   f"in contact order: {per}); got {len(lam)}: {_short(lam)}")
    syn, ref = spec.synergies, spec.synergy_reference
    if syn is not None and ref is not None and len(ref) != syn.n_z:
        return "synergy_reference", (f"needs one value per synergy ({syn.n_z}, the columns of "
                                     f"synergies.matrix); got {len(ref)}: {_short(ref)}")
    if n is None:
        return None
    kq = spec.joint_stiffness
    if isinstance(kq, list) and len(kq) != n:
        return "joint_stiffness", (f"needs one number, or one per joint ({n}); got {len(kq)}: "
                                   f"{_short(kq)}")
    if syn is not None and len(syn.matrix) != n:
        return "synergies.matrix", (f"needs one row per joint ({n}); got {len(syn.matrix)} "
                                    "rows")
    if syn is None and ref is not None and len(ref) != n:
        return "synergy_reference", (f"needs one value per joint ({n}: without synergies the "
                                     f"reference is the joints', S = I); got {len(ref)}: "
                                     f"{_short(ref)}")
    return None
