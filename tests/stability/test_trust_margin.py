"""Issue 13 items 4, 12 (μ = 0) and 14: the force-closure margin is > 0 exactly for force closure;
the internal-force depth is reported under its own name; the Section 3 example and its docs."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from dexkin.app import build_scenario
from dexkin.cli import app
from dexkin.io import load_scenario
from dexkin.stability import (
    ContactFrictionModel,
    ContactSystem,
    force_closure,
    form_closure,
    planar_force_closure,
    quality,
)

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "examples" / "paper_section3.yaml"
runner = CliRunner()
HARD = "point_with_friction"


def antipodal(model: ContactFrictionModel) -> ContactSystem:
    P = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    return ContactSystem.from_points(P, -P, model)


@pytest.mark.parametrize("mu", [0.3, 0.5, 2.0])
@pytest.mark.parametrize("cone", ["linearized", "exact"])
def test_two_hard_fingers_on_a_ball_have_no_positive_margin(mu: float, cone: str) -> None:
    """The squeeze (1/2, 1/2) keeps a depth min(1/2, (μ'/2)/√(1 + μ'²)) from the cones'
    boundaries (μ' = μ cos(π/8) for the inscribed 8-gon, μ for the exact cone), but two hard
    fingers never resist torque about their chord: not force closure, so the margin is 0."""
    r = force_closure(antipodal(ContactFrictionModel(HARD, mu)), cone=cone)
    mu_p = mu * math.cos(math.pi / 8) if cone == "linearized" else mu
    depth = min(0.5, 0.5 * mu_p / math.sqrt(1 + mu_p**2))
    assert not bool(r.force_closure) and int(r.rank_G) == 5
    assert float(r.internal_force_depth) == pytest.approx(depth, abs=1e-9)
    assert float(r.margin) == 0.0
    assert not bool(r.on_boundary)  # the rank fails: no small change of forces closes it
    assert float(quality(antipodal(ContactFrictionModel(HARD, mu)), ("margin",),
                         cone=cone)["margin"]) == 0.0


def random_system(rng: np.random.Generator) -> ContactSystem:
    if rng.uniform() < 0.25:  # two hard fingers roughly facing each other (rank 5)
        P = rng.normal(size=(2, 3))
        N = P[::-1] - P + 0.2 * rng.normal(size=(2, 3))
        return ContactSystem.from_points(P, N, ContactFrictionModel(HARD, 1.0))
    m = int(rng.integers(2, 5))
    ang = 2 * np.pi * np.arange(m) / m + 0.5 * rng.normal(size=m)
    P = np.stack([np.cos(ang), np.sin(ang), 0.4 * rng.normal(size=m)], axis=-1)
    N = -P + 0.5 * rng.normal(size=(m, 3))
    kinds = rng.choice([HARD, "soft_finger", "frictionless"], m)
    models = [ContactFrictionModel(str(k), float(rng.choice([0.0, rng.uniform(0.1, 1.5)])),
                                   float(rng.uniform(0, 0.2))) for k in kinds]
    return ContactSystem.from_points(P, N, models)


def test_the_margin_is_positive_exactly_for_force_closure() -> None:
    """On random grasps (hard, soft, frictionless contacts, μ = 0 among them): margin > tol iff
    force closure, margin = depth then, min(depth, 0) otherwise; on_boundary needs full rank
    and |depth| ≤ tol.  Checked against the LP depth and the rank, the two definitions."""
    rng = np.random.default_rng(4)
    seen = {"fc": 0, "rank": 0, "outside": 0}
    for _ in range(40):
        s = random_system(rng)
        for cone in ("linearized", "exact"):
            r = force_closure(s, cone=cone, n_edges=6)
            depth, margin = float(r.internal_force_depth), float(r.margin)
            full = int(r.rank_G) == 6
            assert bool(r.force_closure) is (full and depth > r.tol)
            assert (margin > r.tol) is bool(r.force_closure)
            assert margin == (depth if r.force_closure else min(depth, 0.0))
            assert bool(r.on_boundary) is (full and abs(depth) <= r.tol)
            seen["fc"] += bool(r.force_closure)
            seen["rank"] += (not full) and depth > 0
            seen["outside"] += full and depth < -r.tol
    assert min(seen.values()) > 0, seen


def test_planar_and_form_closure_margins_follow_the_same_rule() -> None:
    """Two frictionless fingers pinching a disc: the normal forces balance (depth 1/2) but
    rank G = 1 < 3; with friction (μ = 0.5) the pinch is planar force closure."""
    P = np.array([[1.0, 0.0], [-1.0, 0.0]])
    r0 = planar_force_closure(P, -P, 0.0)
    assert not bool(r0.force_closure) and int(r0.rank_G) == 1
    assert float(r0.internal_force_depth) == pytest.approx(0.5) and float(r0.margin) == 0.0
    r1 = planar_force_closure(P, -P, 0.5)
    assert bool(r1.force_closure) and float(r1.margin) == float(r1.internal_force_depth) > 0
    # Six frictionless contacts on a cube's faces balance (depth 1/6) but rank G = 3 < 6.
    C = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1.0]])
    rf = form_closure(ContactSystem.from_points(C, -C, ContactFrictionModel("frictionless")))
    assert float(rf.internal_force_depth) == pytest.approx(1 / 6) and float(rf.margin) == 0.0
    assert not bool(rf.force_closure)


def scenario(tmp_path: Path, name: str, edit) -> Path:
    data = yaml.safe_load(PAPER.read_text())
    edit(data)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def force_closure_line(path: Path) -> str:
    r = runner.invoke(app, ["analyze", str(path)])
    assert r.exit_code == 0, r.stderr
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("force closure")]
    assert len(lines) == 1
    return lines[0]


def test_mu_zero_is_not_reported_inside_the_cones(tmp_path: Path) -> None:
    """Issue 13 item 12: two frictionless-in-effect (μ = 0) rolling contacts squeezing the ball
    antipodally used to print "margin 0.5, inside the cones"."""
    def edit(d: dict) -> None:
        d["contacts"][1]["eta"]["alpha_o"] = [0.0, math.pi]
        for c in d["contacts"]:
            c["model"], c["friction"] = "rolling", {"mu": 0.0}

    path = scenario(tmp_path, "mu0", edit)
    line = force_closure_line(path)
    assert "inside the cones" not in line and "margin 0.5" not in line, line
    assert re.search(r"no +margin 0, rank G = 1 < 6 \(internal-force depth 0\.5\)", line), line
    d = json.loads(runner.invoke(app, ["analyze", str(path), "--json"]).stdout)
    assert d["force_closure"] is False and d["force_closure_margin"] == 0.0
    assert d["internal_force_depth"] == pytest.approx(0.5)
    assert d["quality"]["margin"] == 0.0 and d["quality"]["sigma_min"] == 0.0


def test_a_rank_deficient_report_names_the_depth(tmp_path: Path) -> None:
    """Two soft fingers without torsion (γ = 0) antipodal on the ball: deep inside the cones,
    rank G = 5: "no", margin 0, and the depth under its own name."""
    def edit(d: dict) -> None:
        d["contacts"][1]["eta"]["alpha_o"] = [0.0, math.pi]
        for c in d["contacts"]:
            c["friction"] = {"mu": 0.5, "torsional": 0.0}

    line = force_closure_line(scenario(tmp_path, "gamma0", edit))
    assert re.search(r"force closure +no +margin 0, rank G = 5 < 6 \(internal-force depth "
                     r"0\.2\d+\)", line), line


def test_the_shipped_section3_example_is_the_papers_boundary_grasp() -> None:
    """Issue 13 item 14: examples/paper_section3.yaml gives μ = tan 30° to double precision (it
    gave 0.5773503, 3e-8 more, which put the grasp inside the cones: "force closure yes") and
    the second contact's longitude 2π/3 to 7 decimals, so `dexkin analyze` shows the paper's
    grasp on the boundary (no force closure, |depth| ≤ 1e-9, depth of the order of the
    longitude's rounding), and docs/stability.md quotes that very line."""
    scn = load_scenario(PAPER)
    assert all(c.friction is not None and c.friction.mu == math.tan(math.pi / 6)
               for c in scn.contacts)
    eta = scn.contacts[1].eta
    assert eta is not None and abs(float(eta.alpha_o[1]) - 2 * math.pi / 3) < 5e-8
    fc = force_closure(build_scenario(scn).kinematics())
    assert bool(fc.on_boundary) and not bool(fc.force_closure) and int(fc.rank_G) == 6
    assert abs(float(fc.internal_force_depth)) < 1e-9
    line = force_closure_line(PAPER)
    assert "on the boundary" in line and line.startswith("force closure   no ")
    docs = (ROOT / "docs" / "stability.md").read_text()
    assert line in docs, line
