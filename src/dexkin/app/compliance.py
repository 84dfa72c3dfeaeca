"""The compliance analysis of a scenario with a ``compliance:`` block (``dexkin analyze``).

The block (docs/scenarios.md §11, validated by :mod:`dexkin.io.scenario_compliance`) gives the
springs of a compliant hand: per contact a stiffness (a number, k·I on the translational rows,
or the contact-frame diagonal of the rows it transmits), the joint stiffness, optionally the
synergy matrix S with the synergy stiffness K_z, a synergy reference Δz_r and an external
wrench Δw.  :func:`stiffness_model` turns it into a :class:`dexkin.compliance.StiffnessModel`;
:func:`compliance_analysis` evaluates :mod:`dexkin.compliance` on the grasp's G and J_h at the
scenario's state: the grasp stiffness K, the rigid-body motions, the responses to Δz_r and Δw,
and the kinematic and force manipulability; with a ``contact_preload`` λ₀ also the stiffness
with the geometric terms (:func:`dexkin.compliance.loaded_object_stiffness` at the scenario's
grasp and state) and the responses to Δz_r and Δw with them (:func:`dexkin.compliance.quasistatic`
with those geometric terms).  Nothing here is a formula of its own: every number is a
:mod:`dexkin.compliance` result (the report adds the eigenvalues of the loaded stiffness's
symmetric part).

Without ``synergies`` the hand is driven by its joint references: S = I (n × n) and the
synergy springs are rigid (K_z⁻¹ = 0), so ``synergy_reference`` is a change of the joint
references θ_r and the manipulability ellipsoids are those of the joint references and joint
torques.  With ``synergies`` but no ``stiffness`` the synergies are rigid too.
"""

from __future__ import annotations

import contextlib
import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

import dexkin.compliance as dc
from dexkin._numerics import RANK_RTOL
from dexkin.app._format import _fmt, _list
from dexkin.app.scenario import BuiltScenario
from dexkin.app.scenario import _at as _scenario_at
from dexkin.exceptions import ArgumentError, DexkinError, ScenarioError
from dexkin.io.scenario_compliance import ComplianceSpec, compliance_size_problem

__all__ = ["LOADED_PD_RTOL", "ComplianceAnalysis", "compliance_analysis", "stiffness_model"]

F = NDArray[np.float64]

#: The loaded stiffness's symmetric part is reported positive definite when its smallest
#: eigenvalue exceeds LOADED_PD_RTOL times its largest magnitude, not positive definite below
#: minus that, and undecided (null) between: the geometric terms are central differences,
#: accurate to ~1e-7 of a derivative for located surface contacts
#: (:data:`dexkin.compliance.GEOMETRIC_FD_STEP`).
LOADED_PD_RTOL: float = 1e-6


def _spec(built: BuiltScenario) -> ComplianceSpec:
    spec = built.scenario.compliance
    if spec is None:
        raise ArgumentError("the scenario has no compliance block")
    return spec


def stiffness_model(built: BuiltScenario) -> dc.StiffnessModel:
    """The springs the scenario's ``compliance:`` block describes, on the built grasp.

    Contact k's entry is a number (passed to :func:`dexkin.compliance.contact_stiffness` as
    k·I on the translational rows) or one number per row it transmits
    (:func:`dexkin.compliance.contact_rows`), placed on those rows of the contact-frame
    diagonal.  S is the block's synergy matrix, or I_n without one (then K_z is rigid).

    Raises:
        ScenarioError: a size that does not match the built grasp (joints of fingers read from
            URDF or MJCF files are known only now), or a stiffness that
            :class:`~dexkin.compliance.StiffnessModel` refuses (not numerically positive
            definite), with the key path under ``compliance``.
        ArgumentError: the scenario has no compliance block.
    """
    spec = _spec(built)
    grasp = built.grasp
    problem = compliance_size_problem(spec, [c.model for c in built.scenario.contacts], grasp.n)
    if problem is not None:
        raise ScenarioError(f"compliance.{problem[0]}: {problem[1]}")
    rows = dc.contact_rows(grasp)
    ks: list[Any] = []
    for r, v in zip(rows, spec.contact_stiffness, strict=True):
        if isinstance(v, list):  # the diagonal on the contact's rows (the other entries unused)
            full = np.ones(6)
            full[list(r)] = v
            ks.append(full)
        else:
            ks.append(float(v))
    syn = spec.synergies
    # The library's refusals (a stiffness matrix not numerically positive definite) at the key
    # they concern: the joint and synergy springs first, then the contacts'.
    with _at("joint_stiffness"):
        dc.joint_stiffness(spec.joint_stiffness, grasp.n)
    if syn is not None and syn.stiffness is not None:
        with _at("synergies.stiffness"):
            dc.joint_stiffness(syn.stiffness, syn.n_z)
    with _at("contact_stiffness"):
        K_s = dc.contact_stiffness(rows, ks)
        if syn is None:
            return dc.StiffnessModel.build(K_s, spec.joint_stiffness, S=np.eye(grasp.n))
        return dc.StiffnessModel.build(K_s, spec.joint_stiffness, S=np.array(syn.matrix),
                                       K_z=syn.stiffness)


def _at(key: str) -> contextlib.AbstractContextManager[None]:
    """A refusal of the block's values by dexkin.compliance, as a ScenarioError at the key."""
    return _scenario_at(f"compliance.{key}")


@dataclass(frozen=True, eq=False)
class ComplianceAnalysis:
    """The compliance results of a scenario (build with :func:`compliance_analysis`).

    Attributes:
        model: the springs.
        synergies_given: whether the block gives a synergy matrix (else S = I).
        object_stiffness: ``(6, 6)`` K, object frame at its origin, (Δv, Δω) ↦ (Δf, Δm).
        rigid_body_motions, kinematic, force: :func:`dexkin.compliance.rigid_body_motions`,
            :func:`~dexkin.compliance.kinematic_manipulability`,
            :func:`~dexkin.compliance.force_manipulability`; None when K is singular (the
            springs do not restrain the object: ``note`` says so).
        synergy_reference, external_wrench: the block's Δz_r ``(n_z,)`` and Δw ``(6,)``, or None.
        synergy_response, wrench_response: :func:`dexkin.compliance.quasistatic` for Δz_r
            alone and for Δw alone; None when not given (or K singular).
        note: why the maps are not reported, or None.
        contact_preload: the block's λ₀ ``(c,)``, or None.
        loaded: :func:`dexkin.compliance.loaded_object_stiffness` at λ₀; None without a
            preload or when it is refused (a buckling hand: ``loaded_note`` says why).
        loaded_note: why the loaded stiffness is not reported, or None.
        loaded_synergy_response, loaded_wrench_response: :func:`dexkin.compliance.quasistatic`
            with the geometric terms at λ₀ for Δz_r alone and Δw alone; None when the input
            is not given, or the loaded stiffness or the response is refused (a note says why).
    """

    model: dc.StiffnessModel
    synergies_given: bool
    object_stiffness: F
    rigid_body_motions: dc.RigidBodyMotions | None
    kinematic: dc.Manipulability | None
    force: dc.Manipulability | None
    synergy_reference: F | None
    external_wrench: F | None
    synergy_response: dc.QuasistaticSolution | None
    wrench_response: dc.QuasistaticSolution | None
    note: str | None
    contact_preload: F | None = None
    loaded: dc.LoadedStiffness | None = None
    loaded_note: str | None = None
    loaded_synergy_response: dc.QuasistaticSolution | None = None
    loaded_wrench_response: dc.QuasistaticSolution | None = None

    def loaded_eigenvalues(self) -> F | None:
        """``(6,)`` the eigenvalues of the loaded stiffness's symmetric part, descending."""
        if self.loaded is None:
            return None
        T = np.asarray(self.loaded.total)
        ev: F = np.asarray(np.linalg.eigvalsh(0.5 * (T + T.T))[::-1], dtype=np.float64)
        return ev

    def loaded_positive_definite(self) -> bool | None:
        """Whether the loaded stiffness's symmetric part is positive definite (stable).

        None when there is no loaded stiffness, or when its smallest eigenvalue is within
        :data:`LOADED_PD_RTOL` of its largest magnitude (undecided at the accuracy of the
        geometric terms).
        """
        ev = self.loaded_eigenvalues()
        if ev is None:
            return None
        cut = LOADED_PD_RTOL * float(np.max(np.abs(ev)))
        if ev[-1] > cut:
            return True
        return False if ev[-1] < -cut else None

    # ------------------------------------------------------------------ JSON
    def as_dict(self) -> dict[str, Any]:
        """The ``compliance`` and ``synergies`` keys of ``dexkin analyze --json``.

        ``compliance``: ``object_stiffness`` (6 × 6 nested list), ``synergy_matrix``
        (``given`` or ``identity``), ``rigid_body_motions`` {dim}, ``synergy_response``
        {object_displacement, contact_force_change, joint_displacement} and
        ``external_wrench_response`` {object_displacement} (null when their input is not given
        or K is singular).  ``synergies``: ``kinematic_manipulability`` {eigenvalues} and
        ``force_manipulability`` {eigenvalues, dim_unloaded}, eigenvalues descending (null when
        K is singular).  With a ``contact_preload``, ``compliance`` also has
        ``loaded_stiffness`` {geometric, total (6 × 6), symmetric_eigenvalues (descending),
        positive_definite (true, false, or null: undecided)}, null when refused, and
        ``loaded_response`` {synergy_response, external_wrench_response} (the keys of the
        unloaded responses, with the geometric terms; each null when its input is not given),
        null when the loaded stiffness or a response is refused.
        """
        rb, sz, sw = self.rigid_body_motions, self.synergy_response, self.wrench_response
        out: dict[str, Any] = {
            "compliance": {
                "object_stiffness": _list(self.object_stiffness),
                "synergy_matrix": "given" if self.synergies_given else "identity",
                "rigid_body_motions": None if rb is None else {"dim": int(rb.dim)},
                **_responses(sz, sw),
            },
            "synergies": None if self.kinematic is None or self.force is None else {
                "kinematic_manipulability": {"eigenvalues": _eigenvalues(self.kinematic)},
                "force_manipulability": {"eigenvalues": _eigenvalues(self.force),
                                         "dim_unloaded": int(self.force.dim_unloaded)}},
        }
        if self.contact_preload is not None:
            ld, ev = self.loaded, self.loaded_eigenvalues()
            out["compliance"]["loaded_stiffness"] = None if ld is None or ev is None else {
                "geometric": _list(ld.geometric), "total": _list(ld.total),
                "symmetric_eigenvalues": _list(ev),
                "positive_definite": self.loaded_positive_definite()}
            lz, lw = self.loaded_synergy_response, self.loaded_wrench_response
            refused = ld is None or (lz is None and self.synergy_reference is not None) or (
                lw is None and self.external_wrench is not None)
            out["compliance"]["loaded_response"] = None if refused else _responses(lz, lw)
        return out

    # ------------------------------------------------------------------ text
    def lines(self) -> list[str]:
        """The compliance section of the text report (ASCII; round-off printed as 0)."""
        m = self.model
        syn = (f"{m.n_z} synergies (S {m.n}x{m.n_z})" if self.synergies_given
               else f"no synergies (S = I, {m.n} joint references)")
        out = ["", f"compliance      {syn}; object frame, K: (v, w) -> (f, m)"]
        out.append("  stiffness K")
        K = np.array(_shown(self.object_stiffness)).reshape(6, 6)
        out += ["    " + "  ".join(f"{_fmt(float(x)):>10}" for x in row) for row in K]
        out += self._loaded_lines()
        if self.rigid_body_motions is None:
            out.append("  quasi-static maps not reported (see the notes)")
            return out + self._loaded_response_lines()
        out.append(f"  rigid-body motions      dim {int(self.rigid_body_motions.dim)}")
        km, fm = self.kinematic, self.force
        assert km is not None and fm is not None
        out.append(f"  kinematic ellipsoid     eigenvalues {_tuple(_eigenvalues(km))}")
        out.append(f"  force ellipsoid         eigenvalues {_tuple(_eigenvalues(fm))} "
                   f"({int(fm.dim_unloaded)} wrench directions unloaded)")
        sz, sw = self.synergy_response, self.wrench_response
        if sz is not None and self.synergy_reference is not None:
            out.append(f"  synergy reference dz_r  {_tuple(self.synergy_reference)}")
            out.append(f"    object displacement   {_tuple(sz.delta_u)}")
            out.append(f"    contact force change  {_tuple(sz.delta_lambda)}")
            out.append(f"    joint displacement    {_tuple(sz.delta_q)}")
        if sw is not None and self.external_wrench is not None:
            out.append(f"  external wrench dw      {_tuple(self.external_wrench)}")
            out.append(f"    object displacement   {_tuple(sw.delta_u)}")
        return out + self._loaded_response_lines()

    def _loaded_response_lines(self) -> list[str]:
        lz, lw = self.loaded_synergy_response, self.loaded_wrench_response
        if lz is None and lw is None:
            return []
        out = ["  with the contact preload (geometric terms)"]
        if lz is not None:
            out.append(f"    dz_r: object displacement   {_tuple(lz.delta_u)}")
            out.append(f"          contact force change  {_tuple(lz.delta_lambda)}")
            out.append(f"          joint displacement    {_tuple(lz.delta_q)}")
        if lw is not None:
            out.append(f"    dw:   object displacement   {_tuple(lw.delta_u)}")
        return out


    def _loaded_lines(self) -> list[str]:
        if self.contact_preload is None:
            return []
        out = [f"  contact preload        {_tuple(self.contact_preload)} (contact frames)"]
        ev = self.loaded_eigenvalues()
        if ev is None:
            out.append("    loaded stiffness not reported (see the notes)")
            return out
        pd = self.loaded_positive_definite()
        verdict = {True: "positive definite: stable under the preload",
                   False: "not positive definite: unstable under the preload",
                   None: "undecided: smallest eigenvalue within the accuracy of 0"}[pd]
        out.append(f"    K + K_geometric, symmetric part: eigenvalues {_tuple(ev)}")
        out.append(f"    {verdict}")
        return out


def _responses(sz: dc.QuasistaticSolution | None,
               sw: dc.QuasistaticSolution | None) -> dict[str, Any]:
    """The ``synergy_response`` and ``external_wrench_response`` keys (null: not given)."""
    return {
        "synergy_response": None if sz is None else {
            "object_displacement": _list(sz.delta_u),
            "contact_force_change": _list(sz.delta_lambda),
            "joint_displacement": _list(sz.delta_q)},
        "external_wrench_response": None if sw is None else {
            "object_displacement": _list(sw.delta_u)},
    }


def _eigenvalues(m: dc.Manipulability) -> list[float]:
    return [float(x) for x in np.asarray(m.eigenvalues)[: int(m.dim)]]


def _shown(v: Any) -> list[float]:
    """Entries as printed: those within RANK_RTOL of the largest magnitude are round-off, 0."""
    a = np.asarray(v, dtype=np.float64)
    cut = RANK_RTOL * float(np.max(np.abs(a), initial=0.0))
    return [0.0 if abs(x) <= cut else float(x) for x in a.ravel()]


def _tuple(v: Any) -> str:
    return "(" + ", ".join(_fmt(x) for x in _shown(v)) + ")"


def compliance_analysis(built: BuiltScenario, G: F, J_h: F,
                        notes: list[str]) -> ComplianceAnalysis:
    """Evaluate the scenario's compliance block on the grasp's G and J_h.

    Args:
        built: a scenario with a ``compliance:`` block.
        G: ``(6, c)`` the grasp map at the scenario's state.
        J_h: ``(c, n)`` the hand Jacobian there.
        notes: the report's notes; a note is appended when the springs do not restrain the
            object (K singular: only K is reported).

    Raises:
        ScenarioError: the block's sizes or stiffnesses refused (:func:`stiffness_model`), or
            springs whose compliance cannot be inverted in double precision.
    """
    spec = _spec(built)
    model = stiffness_model(built)
    try:
        result = _analysis(spec, model, G, J_h, notes)
    except np.linalg.LinAlgError as exc:
        raise ScenarioError(
            "compliance: the contact-space compliance K_s^-1 + J K_q^-1 J^T + J S K_z^-1 S^T "
            f"J^T cannot be inverted in double precision ({exc}): stiffnesses or synergy "
            "entries too many orders of magnitude apart") from None
    if spec.contact_preload is None:
        return result
    lam = np.array(spec.contact_preload, dtype=np.float64)
    try:
        loaded = dc.loaded_object_stiffness(built.grasp, built.state, model, lam)
    except (DexkinError, np.linalg.LinAlgError) as exc:
        note = ("the loaded stiffness (contact_preload) is not reported (null): "
                f"{' '.join(str(exc).split())}")
        notes.append(note)
        return dataclasses.replace(result, contact_preload=lam, loaded_note=note)
    result = dataclasses.replace(result, contact_preload=lam, loaded=loaded)
    T = loaded.terms
    try:
        lz = None if result.synergy_reference is None else dc.quasistatic(
            T.G, T.J, model, delta_zr=result.synergy_reference, geometric=T)
        lw = None if result.external_wrench is None else dc.quasistatic(
            T.G, T.J, model, wrench=result.external_wrench, geometric=T)
    except (DexkinError, np.linalg.LinAlgError) as exc:
        notes.append("the responses with the contact preload (loaded_response) are not "
                     f"reported (null): {' '.join(str(exc).split())}")
        return result
    return dataclasses.replace(result, loaded_synergy_response=lz, loaded_wrench_response=lw)


def _analysis(spec: ComplianceSpec, model: dc.StiffnessModel, G: F, J_h: F,
              notes: list[str]) -> ComplianceAnalysis:
    try:
        K = dc.object_stiffness(G, J_h, model)
    except ArgumentError as exc:  # e.g. a compliance beyond double precision
        raise ScenarioError(f"compliance: {' '.join(str(exc).split())}") from exc
    zr = None if spec.synergy_reference is None else np.array(spec.synergy_reference)
    dw = None if spec.external_wrench is None else np.array(spec.external_wrench)
    try:
        rb = dc.rigid_body_motions(G, J_h, model)
        km = dc.kinematic_manipulability(G, J_h, model)
        fm = dc.force_manipulability(G, J_h, model)
        sz = None if zr is None else dc.quasistatic(G, J_h, model, delta_zr=zr)
        sw = None if dw is None else dc.quasistatic(G, J_h, model, wrench=dw)
    except ArgumentError as exc:
        note = ("the compliance maps (rigid-body motions, responses, manipulability) are not "
                f"reported (null): {' '.join(str(exc).split())}")
        notes.append(note)
        return ComplianceAnalysis(model, spec.synergies is not None, K, None, None, None, zr,
                                  dw, None, None, note)
    return ComplianceAnalysis(model, spec.synergies is not None, K, rb, km, fm, zr, dw, sz, sw,
                              None)
