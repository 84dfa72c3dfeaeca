"""`dexkin optimize-grasp`: gradient ascent of a quality measure over the object's surface."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from dexkin.app import OptimizeError, analyze, build_scenario, measure_name, optimize_grasp
from dexkin.cli import EXIT_SCENARIO_ERROR, app
from dexkin.exceptions import DexkinError
from dexkin.io import load_scenario, scenario_from_dict
from dexkin.stability import quality

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PAPER = EXAMPLES / "paper_section3.yaml"
CLASSIC = EXAMPLES / "classic_point_contacts.yaml"
runner = CliRunner()


def assert_one_error_line(result, *fragments: str) -> None:
    assert result.exit_code == EXIT_SCENARIO_ERROR, (result.stdout, result.stderr)
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    for f in fragments:
        assert f in lines[0], (f, lines[0])


def optimize(*args: str) -> dict:
    r = runner.invoke(app, ["optimize-grasp", *args, "--json"])
    assert r.exit_code == 0, r.stderr
    return json.loads(r.stdout)


def analyze_json(path: Path) -> dict:
    r = runner.invoke(app, ["analyze", str(path), "--json"])
    assert r.exit_code == 0, r.stderr
    return json.loads(r.stdout)


@pytest.mark.parametrize(("measure", "key"), [("eps", "epsilon_l1"), ("margin", "margin")])
def test_the_boundary_grasp_becomes_force_closure(tmp_path: Path, measure: str,
                                                  key: str) -> None:
    out = tmp_path / "improved.yaml"
    d = optimize(str(PAPER), "--measure", measure, "--out", str(out))
    assert d["measure"] == key and d["out"] == str(out)
    assert d["after"] > d["before"] + 1e-3 and d["steps"] >= 1
    original, improved = analyze_json(PAPER), analyze_json(out)
    assert abs(original["force_closure_margin"]) < 1e-7  # on the boundary to the file's digits
    assert improved["force_closure"] is True and improved["force_closure_margin"] > 1e-3
    assert improved["quality"][key] >= original["quality"][key]
    # the summary's values are those that dexkin analyze reports
    assert d["before"] == original["quality"][key]
    assert d["after"] == pytest.approx(improved["quality"][key], rel=1e-9, abs=1e-12)
    # per-contact alpha_o before/after; the contacts move apart on the equator
    assert [c["alpha_o_before"] for c in d["contacts"]] == [
        c["eta"]["alpha_o"] for c in original["contacts"]]
    for c, c_new in zip(d["contacts"], improved["contacts"], strict=True):
        np.testing.assert_allclose(c["alpha_o_after"], c_new["eta"]["alpha_o"], atol=1e-12)
    v0 = [c["alpha_o_after"][1] for c in d["contacts"]]
    assert v0[1] - v0[0] > 2.0943951 + 1e-3


def test_the_written_file_keeps_everything_but_the_state(tmp_path: Path) -> None:
    out = tmp_path / "improved.yaml"
    optimize(str(PAPER), "--measure", "sigma_min", "--out", str(out), "--steps", "3")
    before, after = yaml.safe_load(PAPER.read_text()), yaml.safe_load(out.read_text())
    assert out.read_text().startswith("# Improved by dexkin optimize-grasp")
    assert after["object"] == before["object"] and after["fingers"] == before["fingers"]
    for c0, c1 in zip(before["contacts"], after["contacts"], strict=True):
        assert c1["eta"]["alpha_f"] == [float(x) for x in c0["eta"]["alpha_f"]]
        assert c1["eta"]["psi"] == c0["eta"]["psi"]
        assert {k: v for k, v in c1.items() if k != "eta"} == \
            {k: v for k, v in c0.items() if k != "eta"}
    load_scenario(out)


def test_text_summary(tmp_path: Path) -> None:
    out = tmp_path / "improved.yaml"
    r = runner.invoke(app, ["optimize-grasp", str(PAPER), "--measure", "margin", "--out",
                            str(out)])
    assert r.exit_code == 0, r.stderr
    for word in ("measure         margin", "before", "after", "steps", "alpha_o before",
                 "alpha_o after", f"written         {out}"):
        assert word in r.stdout
    r.stdout.encode("ascii")


def test_refuses_to_overwrite_unless_forced(tmp_path: Path) -> None:
    out = tmp_path / "improved.yaml"
    out.write_text("keep me\n")
    args = ["optimize-grasp", str(PAPER), "--measure", "margin", "--out", str(out)]
    assert_one_error_line(runner.invoke(app, args), "--out", "exists", "--force")
    assert out.read_text() == "keep me\n"
    r = runner.invoke(app, [*args, "--force"])
    assert r.exit_code == 0, r.stderr
    assert out.read_text() != "keep me\n"
    load_scenario(out)


@pytest.mark.parametrize(("args", "fragments"), [
    (["--measure", "beauty"], ["--measure: unknown measure 'beauty'", "eps", "sigma_min"]),
    ([], ["--measure is required"]),
    (["--measure", "eps", "--steps", "-1"], ["--steps must be an integer >= 0"]),
    (["--measure", "eps", "--steps", "ten"], ["--steps: cannot read 'ten'"]),
    (["--measure", "eps", "--step-size", "0"], ["--step-size must be positive"]),
    (["--measure", "eps", "--step-size", "big"], ["--step-size: cannot read 'big'"]),
    (["--measure", "eps", "--edges", "2"], ["--edges must be an integer >= 3"]),
    (["--measure", "eps", "--cone", "round"], ["--cone: unknown value 'round'"]),
])
def test_malformed_options_give_one_line(tmp_path: Path, args: list[str],
                                         fragments: list[str]) -> None:
    out = tmp_path / "x.yaml"
    r = runner.invoke(app, ["optimize-grasp", str(PAPER), "--out", str(out), *args])
    assert_one_error_line(r, *fragments)
    assert not out.exists()


def test_out_is_required_and_its_folder_must_exist(tmp_path: Path) -> None:
    base = ["optimize-grasp", str(PAPER), "--measure", "eps"]
    assert_one_error_line(runner.invoke(app, base), "--out is required")
    assert_one_error_line(runner.invoke(app, [*base, "--out", str(tmp_path / "no" / "x.yaml")]),
                          "does not exist")
    assert_one_error_line(runner.invoke(app, [*base, "--out", str(tmp_path)]), "directory")


def test_point_contacts_or_missing_friction_are_refused(tmp_path: Path) -> None:
    out = tmp_path / "x.yaml"
    r = runner.invoke(app, ["optimize-grasp", str(CLASSIC), "--measure", "eps", "--out",
                            str(out)])
    assert_one_error_line(r, "point contact")
    data = yaml.safe_load(PAPER.read_text())
    del data["contacts"][0]["friction"]
    bare = tmp_path / "bare.yaml"
    bare.write_text(yaml.safe_dump(data))
    r = runner.invoke(app, ["optimize-grasp", str(bare), "--measure", "eps", "--out", str(out)])
    assert_one_error_line(r, "no friction", "contact 0")
    assert not out.exists()


# ---------------------------------------------------------------------------- the library

def test_measure_names() -> None:
    assert measure_name("eps") == measure_name("epsilon") == "epsilon_l1"
    assert measure_name("Sigma_Min") == "sigma_min"
    with pytest.raises(OptimizeError, match="expected one of: eps, epsilon, epsilon_l1"):
        measure_name("hand_manipulability")


def test_library_result_is_consistent() -> None:
    built = build_scenario(load_scenario(PAPER))
    r = optimize_grasp(built, "isotropy", steps=5)
    assert r.steps == 5 and not r.stopped_early
    assert np.all(np.diff(r.path.values) > 0)
    assert r.before == float(quality(built.kinematics(), ["isotropy"])["isotropy"])
    assert r.after == pytest.approx(float(r.path.values[-1]), rel=1e-12)
    assert float(analyze(r.improved).quality["isotropy"]) == pytest.approx(r.after, rel=1e-12)
    np.testing.assert_array_equal(r.alpha_after, r.path.alphas[-1])
    # alpha_f and psi are kept; the free fingertips moved by closure
    np.testing.assert_array_equal(r.improved.state.eta[:, 2:], built.state.eta[:, 2:])
    assert r.improved.kinematics().closure_residual.max() < 1e-9
    with pytest.raises(DexkinError, match="steps must be"):
        optimize_grasp(built, "eps", steps=-1)


def test_a_chain_finger_that_cannot_follow_stops_the_ascent(tmp_path: Path) -> None:
    built = build_scenario(load_scenario(EXAMPLES / "three_finger_sphere.yaml"))
    r = optimize_grasp(built, "sigma_min", steps=3)
    assert r.stopped_early and r.steps == 0
    assert "stopped at step 0" in r.message and "'f1'" in r.message
    assert any("3 joints" in n for n in r.notes)
    assert r.after == r.before
    # the file is still written, and loads
    out = r.write(tmp_path / "same.yaml")
    build_scenario(load_scenario(out))


def test_free_finger_poses_given_in_the_input_are_updated(tmp_path: Path) -> None:
    built = build_scenario(load_scenario(PAPER))
    data = yaml.safe_load(PAPER.read_text())
    for i, f in enumerate(data["fingers"]):  # give the poses the paper's eta implies
        g = built.state.finger_configs[i]
        f["pose"] = {"position": g[:3, 3].tolist(), "rotation": {"matrix": g[:3, :3].tolist()}}
    with_poses = build_scenario(scenario_from_dict(data))
    r = optimize_grasp(with_poses, "margin", source=data)
    assert r.steps >= 1
    moved = r.scenario_data()["fingers"][1]["pose"]
    assert "quaternion_wxyz" in moved["rotation"]
    out = r.write(tmp_path / "posed.yaml")
    again = build_scenario(load_scenario(out))
    assert analyze(again).force_closure is not None
    assert bool(analyze(again).force_closure.force_closure)


def test_relative_urdf_paths_are_rewritten(tmp_path: Path) -> None:
    """A relative `urdf:` is rewritten so that it names the same file from the new folder.

    Only a missing URDF extra (yourdfpy) skips; any build error fails.
    """
    pytest.importorskip("yourdfpy")
    path = EXAMPLES / "hand_three_finger_sphere.yaml"
    built = build_scenario(load_scenario(path))
    r = optimize_grasp(built, "margin", steps=1, source=path.read_text())
    out = r.write(tmp_path / "hand.yaml")
    before = [f["urdf"] for f in yaml.safe_load(path.read_text())["fingers"]]
    after = [f["urdf"] for f in yaml.safe_load(out.read_text())["fingers"]]
    assert all(not Path(u).is_absolute() for u in before)  # the example uses relative paths
    assert [(tmp_path / u).resolve() for u in after] == [(EXAMPLES / u).resolve() for u in before]
    build_scenario(load_scenario(out))  # the URDF is found from tmp_path


# ---------------------------------------------------------------------------- object_point

def paper_with_object_point(tmp_path: Path) -> tuple[Path, dict]:
    """examples/paper_section3.yaml with contact 1 given by a point twice as far out."""
    data = yaml.safe_load(PAPER.read_text())
    c = data["contacts"][1]
    del c["eta"]["alpha_o"]
    c["object_point"] = [-1.0, -1.7320508, 0.0]
    path = tmp_path / "by_point.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path, data


def test_a_contact_given_by_object_point_is_written_with_its_improved_alpha_o(
        tmp_path: Path) -> None:
    """The improved file gives the contact by eta.alpha_o (its object_point dropped), and the
    ascent is the one from the same alpha_o given directly (the same floats: the same path)."""
    path, data = paper_with_object_point(tmp_path)
    out = tmp_path / "improved.yaml"
    d = optimize(str(path), "--measure", "margin", "--out", str(out))
    written = yaml.safe_load(out.read_text())
    assert all("object_point" not in c for c in written["contacts"])
    by_point = build_scenario(load_scenario(path))
    direct = copy.deepcopy(data)
    direct["contacts"][1].pop("object_point")
    direct["contacts"][1]["eta"]["alpha_o"] = by_point.state.eta[1, :2].tolist()
    ref = optimize_grasp(build_scenario(scenario_from_dict(direct)), "margin")
    assert d["steps"] == ref.steps >= 1
    np.testing.assert_allclose(d["ascent_values"], ref.path.values, rtol=0, atol=1e-15)
    np.testing.assert_allclose([c["eta"]["alpha_o"] for c in written["contacts"]],
                               ref.path.alphas[-1], rtol=0, atol=1e-15)
    assert analyze_json(out)["quality"]["margin"] == pytest.approx(d["after"], rel=1e-12)


def test_contacts_on_anchored_charts_are_written_as_their_improved_points() -> None:
    """On a surface whose charts are anchored at points (as a mesh's, chart_at), each contact
    moves on its own chart, and the improved scenario gives it by its improved point, ψ turned
    onto the chart anchored there: the rebuilt grasp is the ascent's last state."""
    from app.test_scenario_object_point import ETAS, AnchoredSphere, sphere_point
    from dexkin.surfaces.registry import Param, surface_registered

    mu = {"mu": 0.5773502691896257, "torsional": 0.05}
    data = {"object": {"surface": {"type": "anchored_sphere", "radius": 1.0}},
            "fingers": [{"name": f"f{k}", "type": "free",
                         "surface": {"type": "sphere", "radius": 0.2}} for k in range(2)],
            "contacts": [{"finger": f"f{k}", "model": "pure_rolling", "friction": mu,
                          "object_point": sphere_point(1.5, *e["alpha_o"]),
                          "eta": {"alpha_f": e["alpha_f"], "psi": e["psi"]}}
                         for k, e in enumerate(ETAS)]}
    with surface_registered(AnchoredSphere, "anchored_sphere", Param("radius", "positive")):
        built = build_scenario(scenario_from_dict(data))
        r = optimize_grasp(built, "margin", steps=3, source=data)
        assert r.steps == 3 and r.before == pytest.approx(r.path.values[0], rel=1e-12)
        eta = np.array(built.state.eta)
        eta[:, :2] = r.path.alphas[-1]
        last = built.grasp.state(built.state.object_pose, [None, None], eta)
        written = r.scenario_data()["contacts"]
        points = built.grasp.kinematics(last).contact_points
        for k, c in enumerate(written):
            assert "alpha_o" not in c["eta"]
            np.testing.assert_allclose(c["object_point"], points[k], rtol=0, atol=1e-12)
            assert np.linalg.norm(points[k]) == pytest.approx(1.0, abs=1e-12)
        turned = [c["eta"]["psi"] - e["psi"] for c, e in zip(written, ETAS, strict=True)]
        assert max(map(abs, turned)) > 1e-3  # the charts' axes differ: ψ is turned
        for a, b in zip(last.finger_configs, r.improved.state.finger_configs, strict=True):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
        np.testing.assert_allclose(r.improved.state.eta[:, :2], 0.0, atol=1e-12)
        assert r.after == pytest.approx(r.path.values[-1], rel=1e-9)


def test_relative_surface_files_are_rewritten(tmp_path: Path) -> None:
    """A surface's relative `file` (a mesh's) is rewritten to name the same file from the
    folder the improved scenario is written to; the written scenario builds from there."""
    from dexkin.surfaces import Sphere
    from dexkin.surfaces.registry import Param, surface_registered

    (tmp_path / "in").mkdir()
    (tmp_path / "out").mkdir()
    (tmp_path / "in" / "radius.txt").write_text("1.0\n")
    data = yaml.safe_load(PAPER.read_text())
    data["object"]["surface"] = {"type": "file_sphere", "file": "radius.txt"}
    src = tmp_path / "in" / "scn.yaml"
    src.write_text(yaml.safe_dump(data, sort_keys=False))
    with surface_registered(Sphere, "file_sphere", Param("file", "file"),
                            build=lambda file: Sphere(float(Path(file).read_text()))):
        r = optimize_grasp(build_scenario(load_scenario(src)), "margin", steps=1,
                           source=src.read_text())
        out = r.write(tmp_path / "out" / "improved.yaml")
        assert r.scenario_data()["object"]["surface"]["file"] == "radius.txt"  # as given
        assert yaml.safe_load(out.read_text())["object"]["surface"]["file"] == "../in/radius.txt"
        again = load_scenario(out)
        assert again.surface_files() == ((tmp_path / "in" / "radius.txt").resolve(),)
        assert analyze(build_scenario(again)).quality["margin"] == pytest.approx(r.after,
                                                                                 rel=1e-12)
