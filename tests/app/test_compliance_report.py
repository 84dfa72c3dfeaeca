"""The compliance section of ``analyze``: its numbers are dexkin.compliance's on the built grasp."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

import dexkin.compliance as dc
from dexkin.app import analyze, build_scenario
from dexkin.app.compliance import stiffness_model
from dexkin.exceptions import ScenarioError
from dexkin.io import load_scenario, scenario_from_dict

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
EXAMPLE = EXAMPLES / "compliance_three_finger_sphere.yaml"


@pytest.fixture(scope="module")
def example() -> tuple[dict, object, object]:
    built = build_scenario(load_scenario(EXAMPLE))
    result = analyze(built)
    return json.loads(result.as_json()), result, built


def direct_model(built: object) -> dc.StiffnessModel:
    """The example's springs, built from its numbers by the library's own route."""
    grasp = built.grasp  # type: ignore[attr-defined]
    rows = dc.contact_rows(grasp)
    assert rows == ((0, 1, 2, 5),) * 3  # soft fingers: the torsional row w_z
    # k·I on the translational rows from 3 numbers, the torsional row from `torsional`
    K_s = dc.contact_stiffness(rows, [np.array([800.0, 800.0, 1500.0])] * 3, torsional=0.01)
    S = np.tile(np.array([[1.0, 0, 0], [0, 1, 0], [0, 1, 1]]), (3, 1))
    return dc.StiffnessModel.build(K_s, 2.0, S=S, K_z=[5.0, 5.0, 5.0])


def close(a: object, b: object) -> None:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * max(np.abs(b).max(), 1e-300))


def test_the_model_is_the_scenarios_springs(example: tuple) -> None:
    _, _, built = example
    m, ref = stiffness_model(built), direct_model(built)
    for name in ("K_s", "K_q", "S", "K_z"):
        np.testing.assert_array_equal(getattr(m, name), getattr(ref, name))


def test_json_values_are_the_library_functions_on_the_built_grasp(example: tuple) -> None:
    d, _, built = example
    kin = built.kinematics()
    G, J, model = kin.G, kin.J_h, direct_model(built)
    c, s = d["compliance"], d["synergies"]
    close(c["object_stiffness"], dc.object_stiffness(G, J, model))
    assert c["synergy_matrix"] == "given"
    assert c["rigid_body_motions"] == {"dim": int(dc.rigid_body_motions(G, J, model).dim)}
    sol = dc.quasistatic(G, J, model, delta_zr=[0.0, 0.02, 0.0])
    close(c["synergy_response"]["object_displacement"], sol.delta_u)
    close(c["synergy_response"]["contact_force_change"], sol.delta_lambda)
    close(c["synergy_response"]["joint_displacement"], sol.delta_q)
    sol = dc.quasistatic(G, J, model, wrench=[0, 0, -0.5, 0, 0, 0])
    close(c["external_wrench_response"]["object_displacement"], sol.delta_u)
    km, fm = dc.kinematic_manipulability(G, J, model), dc.force_manipulability(G, J, model)
    close(s["kinematic_manipulability"]["eigenvalues"], km.eigenvalues[: int(km.dim)])
    close(s["force_manipulability"]["eigenvalues"], fm.eigenvalues[: int(fm.dim)])
    assert s["force_manipulability"]["dim_unloaded"] == int(fm.dim_unloaded)
    for key in ("kinematic_manipulability", "force_manipulability"):
        ev = s[key]["eigenvalues"]
        assert ev and ev == sorted(ev, reverse=True)


def test_responses_satisfy_the_equilibrium(example: tuple) -> None:
    # independent of the maps: the object balances, and K u = w for an external wrench alone
    d, _, built = example
    kin = built.kinematics()
    c = d["compliance"]
    K = np.array(c["object_stiffness"])
    np.testing.assert_allclose(K, K.T, atol=1e-9)
    du = np.array(c["external_wrench_response"]["object_displacement"])
    np.testing.assert_allclose(K @ du, [0, 0, -0.5, 0, 0, 0], atol=1e-12)
    dlam = np.array(c["synergy_response"]["contact_force_change"])
    np.testing.assert_allclose(kin.G @ dlam, np.zeros(6), atol=1e-12)
    # symmetric hand closing symmetrically: equal normal-force changes, pushing inward (> 0)
    normals = dlam[[2, 6, 10]]
    assert normals.min() > 0 and np.ptp(normals) <= 1e-12 * normals.max()


def test_the_text_report_has_the_section(example: tuple) -> None:
    _, result, _ = example
    text = result.as_text()
    text.encode("ascii")
    assert "compliance      3 synergies (S 9x3)" in text
    assert "rigid-body motions      dim 1" in text
    assert "force ellipsoid         eigenvalues (" in text
    assert "external wrench dw      (0, 0, -0.5, 0, 0, 0)" in text


def paper_with(block: dict) -> dict:
    data = yaml.safe_load((EXAMPLES / "paper_section3.yaml").read_text())
    data["compliance"] = block
    return data


SOFT = [800.0, 800.0, 1500.0, 0.01]


def test_without_synergies_s_is_the_identity() -> None:
    ref = [0.001 * i for i in range(12)]
    built = build_scenario(scenario_from_dict(paper_with(
        {"contact_stiffness": [SOFT, SOFT], "joint_stiffness": 3.0, "synergy_reference": ref})))
    d = analyze(built).as_dict()
    kin = built.kinematics()
    rows = dc.contact_rows(built.grasp)
    model = dc.StiffnessModel.build(dc.contact_stiffness(rows, [np.array(SOFT[:3])] * 2,
                                                        torsional=SOFT[3]),
                                    3.0 * np.eye(12))  # S = I, rigid K_z
    assert d["compliance"]["synergy_matrix"] == "identity"
    close(d["compliance"]["object_stiffness"], dc.object_stiffness(kin.G, kin.J_h, model))
    sol = dc.quasistatic(kin.G, kin.J_h, model, delta_zr=ref)
    close(d["compliance"]["synergy_response"]["joint_displacement"], sol.delta_q)
    assert d["compliance"]["external_wrench_response"] is None  # no wrench given
    km = dc.kinematic_manipulability(kin.G, kin.J_h, model)
    close(d["synergies"]["kinematic_manipulability"]["eigenvalues"],
          km.eigenvalues[: int(km.dim)])


def test_scenarios_without_the_block_have_no_compliance_keys() -> None:
    result = analyze(build_scenario(load_scenario(EXAMPLES / "hand_three_finger_sphere.yaml")))
    d = result.as_dict()
    assert "compliance" not in d and "synergies" not in d and result.compliance is None
    assert "compliance" not in result.as_text()


def test_an_unrestrained_object_reports_k_and_a_note() -> None:
    # hard fingers at two points: nothing resists a rotation about the line through them
    data = paper_with({"contact_stiffness": [800.0, 800.0], "joint_stiffness": 3.0,
                       "external_wrench": [0, 0, 1, 0, 0, 0]})
    for c in data["contacts"]:
        c["model"] = "rolling"
    built = build_scenario(scenario_from_dict(data))
    result = analyze(built)
    d = result.as_dict()
    kin = built.kinematics()
    model = dc.StiffnessModel.build(dc.contact_stiffness(dc.contact_rows(built.grasp), 800.0),
                                    3.0 * np.eye(12))
    K = dc.object_stiffness(kin.G, kin.J_h, model)
    assert np.linalg.eigvalsh(K)[0] <= 1e-9 * np.linalg.eigvalsh(K)[-1]  # singular indeed
    close(d["compliance"]["object_stiffness"], K)
    for key in ("rigid_body_motions", "synergy_response", "external_wrench_response"):
        assert d["compliance"][key] is None
    assert d["synergies"] is None
    assert any("compliance maps" in n and "does not restrain the object" in n
               for n in d["notes"])
    assert "quasi-static maps not reported (see the notes)" in result.as_text()


def test_joint_count_of_urdf_fingers_is_checked_when_analysed() -> None:
    data = yaml.safe_load(EXAMPLE.read_text())
    data["compliance"]["joint_stiffness"] = [1.0, 2.0]
    built = build_scenario(scenario_from_dict(data, base_dir=EXAMPLES))
    with pytest.raises(ScenarioError, match=r"^compliance\.joint_stiffness: needs one number, "
                                            r"or one per joint \(9\); got 2: \[1\.0, 2\.0\]$"):
        analyze(built)


def with_preload(preload: object) -> object:
    """The example with ``contact_preload`` added, built."""
    data = yaml.safe_load(EXAMPLE.read_text())
    data["compliance"]["contact_preload"] = preload
    return build_scenario(scenario_from_dict(data, base_dir=EXAMPLES))


SQUEEZE = [0.0, 0.0, 1.0, 0.0] * 3  # 1 N normal force per soft finger (v_x, v_y, v_z, w_z)


def test_loaded_stiffness_is_the_library_function_on_the_built_grasp() -> None:
    built = with_preload(SQUEEZE)
    result = analyze(built)
    loaded = result.as_dict()["compliance"]["loaded_stiffness"]
    ref = dc.loaded_object_stiffness(built.grasp, built.state, direct_model(built),  # type: ignore[attr-defined]
                                     np.array(SQUEEZE))
    close(loaded["geometric"], ref.geometric)
    close(loaded["total"], ref.total)
    assert np.abs(ref.geometric).max() > 1.0  # the preload matters: the test can fail
    T = np.array(loaded["total"])
    sym = 0.5 * (T + T.T)
    ev = loaded["symmetric_eigenvalues"]
    assert ev == sorted(ev, reverse=True) and len(ev) == 6
    np.testing.assert_allclose(np.prod(ev), np.linalg.det(sym), rtol=1e-9)  # eigenvalues of sym
    np.linalg.cholesky(sym)  # positive definite indeed
    assert loaded["positive_definite"] is True
    text = result.as_text()
    assert "  contact preload        (0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0) (contact frames)" in text
    assert "    positive definite: stable under the preload" in text


def test_a_zero_preload_has_no_geometric_stiffness() -> None:
    built = with_preload([0.0] * 12)
    c = analyze(built).compliance
    assert c is not None and c.loaded is not None
    assert not np.any(c.loaded.geometric)  # exactly zero
    np.testing.assert_array_equal(c.loaded.total, c.loaded.structural)
    # structural is object_stiffness on the batched kinematics' G, J_h: the analysis' K up to
    # the round-off between the batched and the single-state kinematics
    close(c.loaded.total, c.object_stiffness)
    d = c.as_dict()["compliance"]["loaded_stiffness"]
    assert d["geometric"] == [[0.0] * 6] * 6 and d["total"] == _list_of(c.loaded.structural)


def _list_of(a: object) -> list:
    return np.asarray(a, dtype=float).tolist()


def test_a_large_squeeze_is_reported_unstable() -> None:
    # 50 N per finger: the geometric terms (-f/(R + rho) on the tangential axes, and the
    # joints' K_Jq) outweigh the springs
    built = with_preload([0.0, 0.0, 50.0, 0.0] * 3)
    result = analyze(built)
    loaded = result.as_dict()["compliance"]["loaded_stiffness"]
    T = np.array(loaded["total"])
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.cholesky(0.5 * (T + T.T))
    assert loaded["positive_definite"] is False
    assert "    not positive definite: unstable under the preload" in result.as_text()


def test_a_refused_loaded_stiffness_is_a_note_and_null(monkeypatch: pytest.MonkeyPatch) -> None:
    from dexkin.exceptions import ArgumentError

    def buckles(*args: object, **kwargs: object) -> None:
        raise ArgumentError("the loaded hand is at a buckling point")

    monkeypatch.setattr(dc, "loaded_object_stiffness", buckles)
    result = analyze(with_preload(SQUEEZE))
    d = result.as_dict()
    assert d["compliance"]["loaded_stiffness"] is None
    assert any(n.startswith("the loaded stiffness (contact_preload) is not reported (null): "
                            "the loaded hand is at a buckling point") for n in d["notes"])
    assert "    loaded stiffness not reported (see the notes)" in result.as_text()
    # the rest of the analysis is unchanged
    assert d["compliance"]["rigid_body_motions"] == {"dim": 1}


def test_without_a_preload_there_is_no_loaded_key(example: tuple) -> None:
    d, result, _ = example
    assert "loaded_stiffness" not in d["compliance"]
    assert "loaded_response" not in d["compliance"]
    assert "contact preload" not in result.as_text()


def test_loaded_responses_are_the_library_maps_on_the_built_grasp() -> None:
    built = with_preload(SQUEEZE)
    result = analyze(built)
    c = result.as_dict()["compliance"]
    maps = dc.loaded_quasistatic_maps(built.grasp, built.state, direct_model(built),  # type: ignore[attr-defined]
                                      np.array(SQUEEZE))
    zr, dw = np.array([0, 0.02, 0]), np.array([0, 0, -0.5, 0, 0, 0])
    lr = c["loaded_response"]
    lz, lw = lr["synergy_response"], lr["external_wrench_response"]
    close(lz["object_displacement"], maps.reference.u @ zr)
    close(lz["contact_force_change"], maps.reference.lam @ zr)
    close(lz["joint_displacement"], maps.reference.q @ zr)
    close(lw["object_displacement"], maps.wrench.u @ dw)
    # the loaded equilibrium: K' Δu = Δw with K' the reported loaded stiffness
    np.testing.assert_allclose(np.array(c["loaded_stiffness"]["total"])
                               @ lw["object_displacement"], dw, atol=1e-9)
    # the geometric terms change the responses (the test can fail)
    unloaded = np.array(c["synergy_response"]["contact_force_change"])
    assert np.abs(np.array(lz["contact_force_change"]) - unloaded).max() > 1e-3
    text = result.as_text()
    assert "  with the contact preload (geometric terms)" in text
    assert "    dz_r: object displacement   (" in text
    assert "    dw:   object displacement   (" in text


def test_a_zero_preload_gives_the_unloaded_responses() -> None:
    c = analyze(with_preload([0.0] * 12)).as_dict()["compliance"]
    for key in ("synergy_response", "external_wrench_response"):
        for name, value in c[key].items():
            np.testing.assert_allclose(c["loaded_response"][key][name], value, rtol=1e-9,
                                       atol=1e-9 * np.abs(value).max())


def test_a_refused_loaded_response_is_a_note_and_null(monkeypatch: pytest.MonkeyPatch) -> None:
    from dexkin.exceptions import ArgumentError

    plain = dc.quasistatic

    def refuses(*args: object, geometric: object = None, **kwargs: object) -> object:
        if geometric is not None:
            raise ArgumentError("the grasp does not restrain the object")
        return plain(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(dc, "quasistatic", refuses)
    result = analyze(with_preload(SQUEEZE))
    d = result.as_dict()
    assert d["compliance"]["loaded_response"] is None
    assert d["compliance"]["loaded_stiffness"] is not None
    assert d["compliance"]["synergy_response"] is not None
    assert any(n.startswith("the responses with the contact preload (loaded_response) are not "
                            "reported (null): the grasp does not restrain") for n in d["notes"])
    assert "with the contact preload (geometric terms)" not in result.as_text()


def test_a_preload_of_the_wrong_length_is_refused_on_the_built_grasp() -> None:
    with pytest.raises(ScenarioError, match=r"compliance\.contact_preload: needs one value per "
                                            r"row of the grasp map \(12: "):
        with_preload([0.0, 0.0, 1.0])
