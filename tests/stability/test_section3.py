"""The paper's Section 3 argument, and the example script that shows it."""

from __future__ import annotations

import builtins
import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from dexkin.analysis import solve_inverse
from dexkin.stability import force_closure, two_contact_force_closure

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "section3_force_closure.py"


@pytest.fixture(scope="module")
def example():
    spec = importlib.util.spec_from_file_location("section3_force_closure", EXAMPLE)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses / NamedTuples look their module up
    spec.loader.exec_module(mod)
    yield mod
    sys.modules.pop(spec.name, None)


def chord_margin_from_positions(alpha_o: np.ndarray) -> np.ndarray:
    """Independent of the library's closure code: on the unit ball the chord between contacts
    a central angle Δ apart meets each normal at (π − Δ)/2; the margin angle is atan μ − that."""
    v = alpha_o[..., 1]  # both contacts stay on the equator (u = 0): positions from v alone
    u = alpha_o[..., 0]
    assert np.allclose(u, 0, atol=1e-9)
    delta = np.abs(v[..., 1] - v[..., 0])
    return np.pi / 6 - (np.pi - delta) / 2


def test_the_grasp_is_exactly_on_the_boundary(example) -> None:
    grasp, state = example.section3_grasp()
    kin = grasp.kinematics(state)
    exact = force_closure(kin, cone="exact")
    assert abs(float(exact.margin)) <= exact.tol and exact.on_boundary and not exact.force_closure
    assert exact.rank_G == 6 and exact.dim_hyperstatic == 0
    chord = two_contact_force_closure(kin)
    assert chord.on_boundary and not chord.force_closure
    assert np.allclose(chord.angles, np.pi / 6) and np.allclose(chord.half_angles, np.pi / 6)
    # With 8 (or any multiple of 4) edges the chord's tangential direction is an edge of each
    # pyramid: also exactly on the boundary.  With 6 it falls between edges: outside.
    assert abs(float(force_closure(kin, n_edges=8).margin)) <= 1e-9
    assert float(force_closure(kin, n_edges=6).margin) < -0.01


def test_minimum_norm_object_manipulation_brings_the_contacts_together(example) -> None:
    """The paper's claim, at the first instant: the contact rates of the minimum-norm solution
    of eq. (12) decrease the angle between the contacts.  Their sizes are the paper's rolling
    rates 1 and 67/52 (docs/references.md §6) divided by ρ_o (1/ρ_f + 1/ρ_o) = 6, the ratio of the
    rolling rate to α̇_o for a ball of radius 0.2 rolling on the unit ball."""
    grasp, state = example.section3_grasp()
    kin = grasp.kinematics(state)
    sol = solve_inverse(kin, example.V_PO)
    rates = sol.V_tilde[6:].reshape(2, 2)  # pure rolling: η̇_gc = α̇_o
    assert np.allclose(rates[:, 0], 0, atol=1e-12)  # along the equator
    assert np.allclose(rates[:, 1], [-1 / 6, -67 / 52 / 6], atol=1e-12)
    assert rates[1, 1] - rates[0, 1] < 0  # Δ = v_2 − v_1 shrinks


def test_object_manipulation_loses_force_closure(example) -> None:
    run = example.simulate("minimum_norm", duration=0.1, steps=10)
    assert abs(run.margin[0]) <= 1e-9
    assert np.all(run.margin[1:] < -1e-5) and not np.any(run.force_closure)
    assert np.all(np.diff(run.margin) < 0)
    assert np.allclose(run.angle_margin, chord_margin_from_positions(run.alpha_o), atol=1e-9)
    assert np.all(run.angle_margin[1:] < 0)


def test_dextrous_manipulation_keeps_force_closure_and_improves_the_margin(example) -> None:
    run = example.simulate("dextrous", duration=0.12, steps=12)
    assert abs(run.margin[0]) <= 1e-9
    assert np.all(run.force_closure[1:]) and np.all(run.margin[1:] > 1e-3)
    assert np.all(np.diff(run.margin) > -1e-12) and run.margin[-1] > run.margin[1]
    assert np.allclose(run.angle_margin, chord_margin_from_positions(run.alpha_o), atol=1e-9)
    assert np.all(run.angle_margin[1:] > 0)
    # The margin stops at the torsion limit γ f_n/√(1 + γ²), f_n = 1/2, L = 1.
    limit = 0.05 / 2 / np.sqrt(1 + 0.05**2)
    assert run.margin[-1] == pytest.approx(limit, abs=1e-9)
    assert np.all(run.margin <= limit + 1e-9)


def test_example_prints_the_table_and_skips_the_plot_without_matplotlib(
        example, tmp_path, monkeypatch, capsys) -> None:
    real_import = builtins.__import__

    def no_matplotlib(name, *args, **kwargs):
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ImportError("No module named 'matplotlib'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_matplotlib)
    out = tmp_path / "margin.png"
    assert example.main(["--steps", "3", "--duration", "0.03", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "min-norm margin" in text and "dextrous margin" in text
    assert "matplotlib is not installed: plot skipped" in text
    assert not out.exists()


def test_example_writes_the_plot_and_never_overwrites(example, tmp_path, capsys) -> None:
    pytest.importorskip("matplotlib")
    out = tmp_path / "margin.png"
    assert example.main(["--steps", "2", "--duration", "0.02", "--out", str(out)]) == 0
    assert out.exists() and out.stat().st_size > 1000
    out.write_bytes(b"keep me")
    assert example.main(["--steps", "2", "--duration", "0.02", "--out", str(out)]) == 2
    assert "exists; pass --force" in capsys.readouterr().err
    assert out.read_bytes() == b"keep me"
    assert example.main(["--steps", "2", "--duration", "0.02", "--out", str(out),
                         "--force"]) == 0
    assert out.read_bytes() != b"keep me"


def test_example_rejects_unknown_strategies(example) -> None:
    with pytest.raises(example.DexkinError, match=r"strategy must be one of"):
        example.simulate("telekinesis")
