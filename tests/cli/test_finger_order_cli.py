"""Every command that reads a scenario answers the same whatever the order of its fingers and
contacts (issue 13, item 7).

Each scenario is written as given and with its fingers, its contacts, or both listed in reverse;
the commands' outputs must agree up to that permutation: the same ranks, classification, margins
and quality (analyze), the same joint velocities per finger and rates per contact (solve), the
same trajectories (simulate), the same ascent (optimize-grasp), the same per-sample results
(sweep), the same plan and verification (plan, with the goal's contact list permuted alike: goal
files name contacts by their position in the scenario), and the same replay (replay; a
``--scenario`` listed in another order than the trajectory is refused, not misread).
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from dexkin.app import build_scenario
from dexkin.cli import EXIT_SCENARIO_ERROR, app
from dexkin.io import load_scenario
from dexkin.planning import Plan
from dexkin.trajectory import Trajectory

ROOT = Path(__file__).resolve().parents[2]
FLAT = ROOT / "examples" / "plan_flat_finger.yaml"
runner = CliRunner()

#: (name, finger order, contact order) of the permuted copies (two fingers, two contacts).
ORDERS = [("fingers", (1, 0), (0, 1)), ("contacts", (0, 1), (1, 0)), ("both", (1, 0), (1, 0))]
#: Agreement asked of two orders of the same scenario: rounding only.
SAME = 1e-9

#: A 3-joint chain finger (x, y slides, a turn about z) and a free fingertip, both round, on a
#: ball, with friction (force closure); contact 0 located, contact 1 given.
MIXED = """\
object:
  surface: {type: sphere, radius: 1.0}
fingers:
  - name: arm
    type: chain
    base: {position: [1.2, 0, 0], rotation: {rpy: [0, 0, 3.141592653589793]}}
    joints:
      - {type: prismatic, axis: [1, 0, 0]}
      - {type: prismatic, axis: [0, 1, 0]}
      - {type: revolute, axis: [0, 0, 1], point: [0, 0, 0]}
    theta: [0.0, 0.0, 0.0]
    surface: {type: sphere, radius: 0.2}
  - {name: tip, type: free, surface: {type: sphere, radius: 0.2}}
contacts:
  - {finger: arm, model: pure_rolling, friction: {mu: 0.8, torsional: 0.01}}
  - {finger: tip, model: rolling, friction: {mu: 0.8, torsional: 0.01},
     eta: {alpha_o: [0.1, 3.0], alpha_f: [0.0, 0.0], psi: 0.2}}
"""
#: Two free round fingertips with friction (optimize-grasp moves both).
FREE = """\
object:
  surface: {type: sphere, radius: 1.0}
fingers:
  - {name: left, type: free, surface: {type: sphere, radius: 0.2}}
  - {name: right, type: free, surface: {type: sphere, radius: 0.2}}
contacts:
  - {finger: left, model: pure_rolling, friction: {mu: 0.5, torsional: 0.01},
     eta: {alpha_o: [0.1, 0.0], alpha_f: [0.0, 0.0], psi: 0.0}}
  - {finger: right, model: rolling, friction: {mu: 0.5, torsional: 0.01},
     eta: {alpha_o: [-0.1, 2.6], alpha_f: [0.0, 0.0], psi: 0.2}}
"""
#: Two 3-joint chain fingers (sweep compiles chain fingers only).
CHAIN = MIXED.replace(
    "  - {name: tip, type: free, surface: {type: sphere, radius: 0.2}}\n",
    """  - name: tip
    type: chain
    base: {position: [-1.2, 0, 0]}
    joints:
      - {type: prismatic, axis: [1, 0, 0]}
      - {type: prismatic, axis: [0, 1, 0]}
      - {type: revolute, axis: [0, 0, 1], point: [0, 0, 0]}
    theta: [0.0, 0.0, 0.0]
    surface: {type: sphere, radius: 0.2}
""").replace("""  - {finger: tip, model: rolling, friction: {mu: 0.8, torsional: 0.01},
     eta: {alpha_o: [0.1, 3.0], alpha_f: [0.0, 0.0], psi: 0.2}}""",
             "  - {finger: tip, model: rolling, friction: {mu: 0.8, torsional: 0.01}}")


# ---------------------------------------------------------------------------- helpers
def write_orders(tmp_path: Path, text: str, stem: str) -> dict[str, Path]:
    """The scenario as given ("ref") and in every order of :data:`ORDERS`, as files."""
    data = yaml.safe_load(text)
    out = {"ref": tmp_path / f"{stem}.yaml"}
    out["ref"].write_text(text)
    for name, fo, co in ORDERS:
        d = copy.deepcopy(data)
        d["fingers"] = [data["fingers"][i] for i in fo]
        d["contacts"] = [data["contacts"][j] for j in co]
        out[name] = tmp_path / f"{stem}_{name}.yaml"
        out[name].write_text(yaml.safe_dump(d, sort_keys=False))
    return out


def run_json(*args: str) -> Any:
    r = runner.invoke(app, [*args, "--json"])
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout)


def blocks(sizes: list[int], order: tuple[int, ...]) -> np.ndarray:
    """Indices that list blocks of the given sizes in the given order."""
    start = np.cumsum([0, *sizes])
    return np.concatenate([np.arange(start[i], start[i + 1]) for i in order]).astype(int)


def close(a: Any, b: Any, tol: float = SAME) -> bool:
    return bool(np.allclose(np.asarray(a, float), np.asarray(b, float), rtol=tol, atol=tol))


def structure(text: str) -> tuple[list[int], list[int], list[int], list[int]]:
    """Per finger its dof, per contact its J_oc columns (model dim), wrench dims, and rows."""
    b = build_scenario(load_scenario_text(text))
    g = b.grasp
    return ([f.dof for f in g.fingers], [c.model.dim for c in g.contacts],
            list(g.wrench_dims), [6] * g.m)


def load_scenario_text(text: str) -> Any:
    from dexkin.io import scenario_from_yaml

    return scenario_from_yaml(text)


# ---------------------------------------------------------------------------- analyze
@pytest.mark.parametrize(("name", "fo", "co"), ORDERS, ids=[o[0] for o in ORDERS])
def test_analyze_gives_the_same_ranks_margins_and_quality(tmp_path, name, fo, co) -> None:
    files = write_orders(tmp_path, MIXED, "mixed")
    ref, got = run_json("analyze", str(files["ref"])), run_json("analyze", str(files[name]))
    for key in ("ranks", "manipulable", "kinematically_determined", "any_theta_dot_feasible",
                "classification", "force_closure", "stability", "controllability"):
        assert got[key] == ref[key], key
    for key in ("singular_values", "margins", "quality"):
        for k in ref[key]:
            assert close(got[key][k], ref[key][k]), (key, k)
    for key in ("force_closure_margin", "internal_force_depth"):
        assert close(got[key], ref[key]), key
    assert ref["force_closure"] is True and ref["force_closure_margin"] > 0
    dims = {k: v for k, v in ref["dimensions"].items() if k != "wrench_dims"}
    assert {k: v for k, v in got["dimensions"].items() if k != "wrench_dims"} == dims
    assert got["dimensions"]["wrench_dims"] == [ref["dimensions"]["wrench_dims"][j] for j in co]
    # the matrices: rows and columns in per-finger / per-contact blocks, permuted
    dof, dim, wdim, rows = structure(MIXED)
    r6, cf, cc, cw = (blocks(rows, co), blocks(dof, fo), np.r_[0:6, 6 + blocks(dim, co)],
                      blocks(wdim, co))
    M, Mp = ({k: np.asarray(v) for k, v in d["matrices"].items()} for d in (ref, got))
    assert close(Mp["J_oc"], M["J_oc"][r6][:, cc])
    assert close(Mp["J_f"], M["J_f"][r6][:, cf])
    assert close(Mp["G"], M["G"][:, cw])
    assert close(Mp["J_h"], M["J_h"][cw][:, cf])
    by_name = {f["name"]: {k: v for k, v in f.items() if k != "columns"} for f in ref["fingers"]}
    assert {f["name"]: {k: v for k, v in f.items() if k != "columns"}
            for f in got["fingers"]} == by_name
    for j, c in zip(co, got["contacts"], strict=True):
        want = ref["contacts"][j]
        assert c.keys() == want.keys()
        for k in set(want) - {"index"}:
            if isinstance(want[k], list | float):
                assert close(c[k], want[k]), k
            elif k == "eta":
                assert all(close(c[k][e], want[k][e]) for e in want[k]), k
            else:
                assert c[k] == want[k], k


def test_analyze_controllability_ranks_are_the_same(tmp_path) -> None:
    """The Lie-bracket rank test of section 5 (depth 2), contacts listed in reverse (the
    fingers' order is exercised by the planners' reachability tests)."""
    files = write_orders(tmp_path, CHAIN, "chain")
    args = ("--controllability", "--depth", "2")
    ref = run_json("analyze", str(files["ref"]), *args)["controllability"]
    assert ref is not None
    got = run_json("analyze", str(files["contacts"]), *args)["controllability"]
    for key in ("rank", "dimension", "controllable", "rank_by_depth"):
        assert got[key] == ref[key], key


# ---------------------------------------------------------------------------- solve, simulate
def test_solve_gives_the_same_motion_per_finger_and_contact(tmp_path) -> None:
    """Object manipulation (minimum-norm θ̇ of eq. 12), then forward kinematics with that θ̇
    (given in each order's finger order): the same object twist, θ̇ per finger, rates per
    contact."""
    files = write_orders(tmp_path, MIXED, "mixed")
    twist = "0.01,0.02,0,0,0,0.1"
    ref = run_json("solve", str(files["ref"]), "--object-twist", twist)
    assert ref["feasible"] is True
    dof, dim, _, _ = structure(MIXED)
    for name, fo, co in ORDERS:
        got = run_json("solve", str(files[name]), "--object-twist", twist)
        for key in ("feasible", "unique", "internal_motions_dim", "solution_set_dim"):
            assert got[key] == ref[key], key
        assert close(got["theta_dot"], np.asarray(ref["theta_dot"])[blocks(dof, fo)])
        assert close(got["V_tilde"], np.asarray(ref["V_tilde"])[np.r_[0:6, 6 + blocks(dim, co)]])
        for key in ("contact_rates", "contact_velocity", "contact_point_velocity"):
            assert close(got[key], np.asarray(ref[key])[list(co)]), key
        thd = ",".join(repr(float(x)) for x in np.asarray(ref["theta_dot"])[blocks(dof, fo)])
        fwd = run_json("solve", str(files[name]), "--joint-velocities", thd)
        assert fwd["feasible"] is True
        assert close(fwd["object_twist_body"], ref["object_twist_body"], 1e-8)
        assert close(fwd["contact_rates"], np.asarray(ref["contact_rates"])[list(co)], 1e-8)


def test_simulate_gives_the_same_trajectory(tmp_path) -> None:
    """Five steps of object manipulation: the same object path, contact coordinates and
    points per contact, tip poses, chain joints and θ̇ per finger."""
    files = write_orders(tmp_path, MIXED, "mixed")
    args = ("--object-twist", "0.01,0.02,0,0,0,0.1", "--duration", "0.5", "--steps", "5")
    run_json("simulate", str(files["ref"]), *args, "--out", str(tmp_path / "ref.npz"))
    ref = Trajectory.load(tmp_path / "ref.npz")
    dof, _, _, _ = structure(MIXED)
    for name, fo, co in ORDERS:
        out = tmp_path / f"{name}.npz"
        summary = run_json("simulate", str(files[name]), *args, "--out", str(out))
        assert summary["samples"] == len(ref) and summary["events"] == []
        tr = Trajectory.load(out)
        assert close(tr.object_pose, ref.object_pose)
        for key in ("eta", "tip_pose", "contact_point", "contact_normal", "chart"):
            assert close(getattr(tr, key), getattr(ref, key)[:, list(co)]), key
        assert close(tr.theta_dot, ref.theta_dot[:, blocks(dof, fo)])
        assert close(tr.theta, ref.theta)  # the one chain finger's joints
        assert float(np.max(tr.closure_residual)) < 1e-9


# ---------------------------------------------------------------------------- optimize-grasp
def test_optimize_grasp_takes_the_same_ascent(tmp_path) -> None:
    """Three ascent steps of ε_L1 with both fingertips free: the same values, the same moves
    of each contact, and an improved scenario that is the improved reference reordered."""
    files = write_orders(tmp_path, FREE, "free")
    args = ("--measure", "eps", "--steps", "3")
    ref = run_json("optimize-grasp", str(files["ref"]), *args, "--out", str(tmp_path / "o.yaml"))
    assert ref["steps"] == 3 and ref["after"] > ref["before"] > 0
    b0 = build_scenario(load_scenario(tmp_path / "o.yaml"))
    for name, _fo, co in (ORDERS[1], ORDERS[2]):
        out = tmp_path / f"o_{name}.yaml"
        got = run_json("optimize-grasp", str(files[name]), *args, "--out", str(out))
        assert got["steps"] == ref["steps"] and got["stopped_early"] == ref["stopped_early"]
        for key in ("before", "after", "ascent_values"):
            assert close(got[key], ref[key]), key
        for j, c in zip(co, got["contacts"], strict=True):
            assert c["finger"] == ref["contacts"][j]["finger"]
            assert close(c["alpha_o_after"], ref["contacts"][j]["alpha_o_after"])
        b = build_scenario(load_scenario(out))
        assert close(b.state.eta, b0.state.eta[list(co)])
        assert close(b.state.object_pose, b0.state.object_pose)


# ---------------------------------------------------------------------------- sweep
@pytest.mark.parametrize(("options", "orders"), [
    (("--vary", "all", "--theta-sigma", "0.02", "--eta-sigma", "0.02", "--pose-sigma", "0.01"),
     ORDERS),
    (("--mode", "grid", "--vary", "joints", "--theta-sigma", "0.02"), ORDERS[:2]),
], ids=["random-all", "grid-joints"])
def test_sweep_gives_the_same_samples(tmp_path, options, orders) -> None:
    """Seeded samples of two chain fingers (projected onto closure): every per-sample result
    the same, joint columns and contact coordinates permuted — the random draws and the grid
    are taken per finger by name and per contact by its finger's name, not in list order."""
    files = write_orders(tmp_path, CHAIN, "chain")
    dof, _, _, _ = structure(CHAIN)

    def sweep(path: Path, out: Path) -> dict[str, np.ndarray]:
        run_json("sweep", str(path), "--samples", "5", "--chunk-size", "5", "--out", str(out),
                 "--scheduler", "inprocess", *options, "--seed", "3", "--no-progress")
        (chunk,) = sorted(out.glob("chunk-*.npz"))
        with np.load(chunk) as z:
            return {k: z[k] for k in z.files}

    ref = sweep(files["ref"], tmp_path / "ref")
    assert ref["closed"].all()
    for name, fo, co in orders:
        got = sweep(files[name], tmp_path / name)
        assert got.keys() == ref.keys()
        for key in ref:
            if key.startswith(("theta_", "sampled_theta_")):
                head, j = key.rsplit("_", 1)
                want = ref[f"{head}_{blocks(dof, fo)[int(j)]}"]
            elif key.startswith(("eta_", "sampled_eta_")):
                head, i, j = key.rsplit("_", 2)
                want = ref[f"{head}_{co[int(i)]}_{j}"]
            else:
                want = ref[key]
            if want.dtype.kind in "biu":
                assert np.array_equal(got[key], want), key
            else:
                assert close(got[key], want, 1e-8), key


# ---------------------------------------------------------------------------- plan
def test_plan_the_flat_finger_example_with_the_free_finger_listed_first(tmp_path) -> None:
    """examples/plan_flat_finger.yaml with the free finger and its contact listed before the
    table (it gave "no planner for this grasp"), the goal's contact list reordered alike (a
    one-segment goal for the finger's point on the ball).  The plan is the reference order's
    closed-form plan with each segment's per-contact displacements swapped; its verification
    succeeds with force closure kept, the ball does not move (the table contact's displacement
    is zero) and the finger reaches its goal point."""
    from dexkin.planning import Goal, Tolerance, plan

    data = yaml.safe_load(FLAT.read_text())
    swapped = copy.deepcopy(data)
    swapped["fingers"], swapped["contacts"] = data["fingers"][::-1], data["contacts"][::-1]
    scn = tmp_path / "flat_swapped.yaml"
    scn.write_text(yaml.safe_dump(swapped, sort_keys=False))
    a_goal = [1.1, -0.2]
    tol = {"position": 1e-4, "angle": 1e-4, "contact": 1e-4}
    goal = tmp_path / "goal.yaml"
    goal.write_text(yaml.safe_dump({"contacts": [{"alpha_o": a_goal}, None], "tolerance": tol}))
    got = run_json("plan", str(scn), "--goal", str(goal), "--out", str(tmp_path / "p.npz"))
    assert got["planner"] == "ball_on_plane" and got["segments"] == 1
    v = got["verification"]
    assert v["success"] is True, v["reason"]
    assert v["contact_errors"][1] is None and v["contact_errors"][0] < 1e-4 * v["length"]
    assert v["min_margin"] > 0 and v["closure_residual"] < 1e-9
    b = build_scenario(load_scenario(FLAT))
    ref = plan(b.grasp, b.state, Goal(contacts=[None, a_goal], tolerance=Tolerance(**tol)),
               simulate=False, check_reachability=False)
    p = Plan.load(tmp_path / "p.npz")
    assert len(p.segments) == len(ref.segments)
    assert all(close(a[1].reshape(2, 2)[::-1].ravel(), c[1])
               for a, c in zip(ref.segments, p.segments, strict=True))
    tr = p.trajectory
    assert tr is not None
    assert close(tr.object_pose[-1], b.state.object_pose, 1e-10)


# ---------------------------------------------------------------------------- replay
def test_replay_is_the_same_and_refuses_a_scenario_in_another_order(tmp_path) -> None:
    """MuJoCo replays of the same motion simulated from two orders deviate alike: positions
    to rounding; the engine's contact solver takes its contacts in the other order, so the
    relative rotation and contact errors (about 2e-5 and 1.2e-4 here, differing by up to
    1.6e-5) agree to 1e-4, 1 % of the replay's documented tolerance (docs/hands.md).  A
    --scenario whose fingers or contacts are listed in another order than the trajectory's
    would drive the wrong joints (relative errors of 2 and 430 were reported) and is refused
    with one error line."""
    files = write_orders(tmp_path, CHAIN, "chain")
    args = ("--object-twist", "0.01,0.02,0,0,0,0.05", "--duration", "0.5", "--steps", "5")
    rep = {}
    for name in ("ref", "both"):
        run_json("simulate", str(files[name]), *args, "--out", str(tmp_path / f"{name}.npz"))
        rep[name] = run_json("replay", str(tmp_path / f"{name}.npz"))
    ref, got = rep["ref"], rep["both"]
    assert ref["contacts_lost"] == got["contacts_lost"] == 0
    assert close(got["contact_travel"], ref["contact_travel"][::-1])
    for key in ("travel", "rotation_travel", "max_position_error", "max_contact_error"):
        assert got[key] == pytest.approx(ref[key], rel=1e-6, abs=1e-12), key
    for key in ("relative_rotation_error", "relative_contact_error"):
        assert max(got[key], ref[key]) < 1e-3 and abs(got[key] - ref[key]) < 1e-4, key
    for name in ("fingers", "contacts"):
        r = runner.invoke(app, ["replay", str(tmp_path / "ref.npz"), "--scenario",
                                str(files[name]), "--json"])
        assert r.exit_code == EXIT_SCENARIO_ERROR, r.output
        (line,) = r.stderr.splitlines()
        assert line.startswith("error: ") and "order" in line
