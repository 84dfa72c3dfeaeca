"""Notebook display (issue 19, item 3): tables of the key figures, small pictures, short reprs.

The figures of the tables are checked against numbers computed here another way (ranks by
NumPy's ``matrix_rank``, path lengths by hand, rotation angles by SciPy); the pictures are
PNG bytes of the right size; every repr is one short line; IPython's own display formatter
shows the objects once :func:`dexkin.viz.notebook.register` ran.
"""

from __future__ import annotations

import io
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dexkin import analysis as an
from dexkin import stability as stab
from dexkin.app import analyze, build_scenario
from dexkin.exceptions import ArgumentError
from dexkin.grasp import GraspState
from dexkin.io import load_scenario
from dexkin.planning import Goal, Plan
from dexkin.planning.verify import ObjectPath, Verification
from dexkin.trajectory import SimulationOptions, simulate_batch
from dexkin.viz import notebook
from helpers import short_two_tip_roll

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
#: The longest repr accepted (one line of a notebook cell).
MAX_REPR = 120


def table(html: str) -> dict[str, str]:
    """The rows of a table made by :func:`notebook.to_html`, name → value."""
    rows = re.findall(r"<tr><th[^>]*>(.*?)</th><td[^>]*>(.*?)</td></tr>", html)
    assert rows, html
    return dict(rows)


@pytest.fixture(scope="module")
def paper():
    """The paper's grasp of section 3 (two soft fingers on a sphere), built and analysed."""
    built = build_scenario(load_scenario("examples/paper_section3.yaml"))
    return built, built.grasp.kinematics(built.state), analyze(built)


@pytest.fixture(scope="module")
def run():
    """A short rolling run of two free fingertips on a ball (the grasp and the trajectory)."""
    return short_two_tip_roll()


def a_plan(tr=None) -> Plan:
    return Plan(mode="dextrous", segments=((0.0, np.zeros(10)), (0.5, np.ones(10))),
                segment_duration=0.5, input_kind="native", profile="constant",
                steps_per_segment=3, switch_margin=0.1, goal=Goal(object_pose=np.eye(4)),
                planner="test", trajectory=tr)


def a_verification(tr) -> Verification:
    return Verification(success=False, position_error=1e-3, angle_error=None,
                        contact_errors=(None, None), finger_contact_errors=(None, None),
                        closure_residual=2e-12, min_margin=None, max_slip=0.0, length=1.0,
                        reached_end=True, events=(), reason="the object <stopped> short",
                        trajectory=tr, object_path=ObjectPath(0.3, 0.2, 1.5, 0.5, 1.0))


def test_import_dexkin_imports_neither_matplotlib_nor_the_notebook_module() -> None:
    code = ("import dexkin, sys; print('dexkin.viz.notebook' in sys.modules, "
            "'numpy' in sys.modules); "
            "import dexkin.grasp, dexkin.trajectory, dexkin.planning, dexkin.viz.notebook; "
            "print('matplotlib' in sys.modules, 'PIL' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.split() == ["False"] * 4


def test_the_grasp_tables_hold_ranks_computed_by_numpy(paper) -> None:
    built, kin, analysis = paper
    G, J_h = kin.G, kin.J_h
    rG, rJ = np.linalg.matrix_rank(G), np.linalg.matrix_rank(J_h)
    k, n = J_h.shape
    t = table(notebook.to_html(kin))
    assert t["contacts"] == str(len(built.grasp.contacts))
    assert t["joints (finger inputs n)"] == str(n)
    assert t["wrench components Σk_i"] == str(G.shape[1])
    assert t["rank G"] == str(rG) and t["rank J_h"] == str(rJ)
    assert t["dim N(J_h) (redundant motions)"] == str(n - rJ)
    assert t["dim N(G) (internal forces)"] == str(k - rG)
    assert t["dim N(Gᵀ) (indeterminate)"] == str(6 - rG)
    stacked = np.vstack([G, J_h.T])  # N(G) ∩ N(J_hᵀ) = N([G; J_hᵀ])
    assert t["dim N(G) ∩ N(J_hᵀ) (hyperstatic)"] == str(k - np.linalg.matrix_rank(stacked))
    J_oc, J_f = kin.J_oc, kin.J_f
    determined = np.linalg.matrix_rank(J_oc) == J_oc.shape[1]
    manip = np.linalg.matrix_rank(np.hstack([J_f, J_oc])) == np.linalg.matrix_rank(J_f)
    assert t["kinematically determined (4.2)"] == ("yes" if determined else "no")
    assert t["manipulable (4.1)"] == ("yes" if manip else "no")
    a = table(notebook.to_html(analysis))
    assert a["rank G"] == str(rG) and a["rank J_f"] == str(np.linalg.matrix_rank(J_f))
    assert a["rank J_oc"] == str(np.linalg.matrix_rank(J_oc))
    assert a["force closure"] == t["force closure"] == (
        "yes" if analysis.force_closure.force_closure else "no")
    for name, value in analysis.quality.items():  # the library's measures, to 4 digits
        if name != "margin":
            assert float(a[f"quality: {name}"]) == pytest.approx(float(value), rel=1e-3), name
    assert table(notebook.to_html(built.grasp))["fingers"].startswith(
        f"{len(built.grasp.fingers)} (")
    s = table(notebook.to_html(built.state))
    assert s["contacts"] == str(len(built.grasp.contacts))


def test_the_run_tables_hold_path_lengths_computed_by_hand(run) -> None:
    _, _, tr = run
    p = tr.object_pose[:, :3, 3]
    path = np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))
    R = Rotation.from_matrix(tr.object_pose[:, :3, :3])
    turned = np.sum((R[:-1].inv() * R[1:]).magnitude())
    net = (R[0].inv() * R[-1]).magnitude()
    t = table(notebook.to_html(tr))
    assert t["samples"] == str(tr.t.size) and t["steps"] == str(tr.t.size - 1)
    assert float(t["duration"]) == pytest.approx(tr.t[-1] - tr.t[0], rel=1e-3)
    assert t["events"] == str(len(tr.events))
    rot = [float(x) for x in t["object rotation (rad): path / net"].split(" / ")]
    assert rot == pytest.approx([turned, net], rel=1e-3) and net > 0
    tra = [float(x) for x in t["object translation: path / net"].split(" / ")]
    assert tra == pytest.approx([path, np.linalg.norm(p[-1] - p[0])], rel=1e-3, abs=1e-12)
    pl = a_plan(tr)
    t = table(notebook.to_html(pl))
    assert t["segments"] == "2" and float(t["duration"]) == pytest.approx(2 * 0.5)
    assert t["steps"] == str(tr.t.size - 1)
    assert table(notebook.to_html(a_plan()))["trajectory"] == "not simulated"
    v = notebook.to_html(a_verification(tr))
    t = table(v)
    assert t["success"] == "no" and "&lt;stopped&gt;" in t["reason"] and "<stopped>" not in v
    assert t["object translation: path / net"] == "1.5 / 0.5 (×3)"


def test_reprs_are_one_short_line(paper, run) -> None:
    built, kin, analysis = paper
    g, st, tr = run
    objects = [built.grasp, built.state, kin, analysis.force_closure, g, st, tr, a_plan(),
               a_plan(tr), a_verification(tr)]
    for obj in objects:
        r = repr(obj)
        assert "\n" not in r and len(r) <= MAX_REPR and " at 0x" not in r, r
    assert f"{built.grasp.m} contacts" in repr(built.grasp)
    assert f"n={built.grasp.n}" in repr(built.grasp)
    assert f"{tr.t.size} samples" in repr(tr) and f"{tr.t.size} samples" in repr(a_plan(tr))
    assert f"G (6, {kin.G.shape[1]})" in repr(kin)
    G, J_h, J_oc, J_f = kin.G, kin.J_h, kin.J_oc, kin.J_f
    results = [an.classify(G, J_h), an.manipulable(J_oc, J_f),
               an.kinematically_determined(J_oc, J_f), an.svd_rank(G), an.manipulability(J_h),
               an.generalized_bases(J_oc, J_f), an.solve_inverse(kin, np.full(6, 0.1)),
               an.solve_forward(kin, np.full(J_f.shape[1], 0.1)),
               an.motion_report(kin, np.full(J_f.shape[1], 0.1), np.zeros(J_oc.shape[1])),
               an.controllability(built.grasp, built.state), Goal(contacts=[None, np.zeros(2)]),
               simulate_batch(g, g.state(np.broadcast_to(np.eye(4), (2, 4, 4)), eta=st.eta),
                              "dextrous", np.r_[np.zeros(5), 0.3, np.zeros(4)], 0.1,
                              options=SimulationOptions(steps=2))]
    st3 = GraspState(np.stack([built.state.object_pose] * 3),
                     tuple(np.stack([c] * 3) for c in built.state.finger_configs),
                     np.stack([built.state.eta] * 3))
    kin3 = built.grasp.kinematics(st3)
    results += [stab.ferrari_canny(kin), stab.stability_batch(kin3, backend="numpy"),
                stab.force_closure_batch(kin3, backend="numpy"),
                stab.epsilon_batch(kin3, backend="numpy")]
    for obj in results:
        r = repr(obj)
        assert "\n" not in r and len(r) <= MAX_REPR and "array(" not in r, r
    assert f"rank G {np.linalg.matrix_rank(G)}, rank J_h {np.linalg.matrix_rank(J_h)}" in repr(
        results[0])
    assert f"rank J_oc {np.linalg.matrix_rank(J_oc)} of {J_oc.shape[1]} columns" in repr(results[2])
    closure = results[-2]
    assert f"force closure {int(np.sum(closure.force_closure))} of (3,)" in repr(closure)
    m = closure.margin
    assert f"margin (3,) in [{m.min():.3g}, {m.max():.3g}]" in repr(closure)
    batched = g.kinematics(g.state(np.broadcast_to(np.eye(4), (3, 4, 4)),
                                   eta=np.array([[0.0, 0.0, 0, 0, 0], [0.0, 2.0, 0, 0, 0]])))
    assert "batch (3,)" in repr(batched) and "batch (3,)" in repr(batched.state)
    assert table(notebook.to_html(batched))["batch shape"] == "(3,)"


def _image(png: bytes | None):
    Image = pytest.importorskip("PIL.Image")
    assert png is not None and png[:8] == PNG_MAGIC
    return Image.open(io.BytesIO(png))


def test_pictures_are_png_of_the_figure_size(paper, run) -> None:
    pytest.importorskip("matplotlib")
    from dexkin.viz import plot_time_series

    _, kin, analysis = paper
    img = _image(notebook.to_png(kin))
    w, h = notebook.GRASP_FIGSIZE
    assert img.size == (round(w * notebook.PICTURE_DPI), round(h * notebook.PICTURE_DPI))
    assert len(img.convert("RGB").getcolors(1 << 20)) > 10  # something is drawn
    assert _image(notebook.to_png(analysis)).size == img.size
    tr = run[2]
    expected = plot_time_series(tr, dpi=notebook.SERIES_DPI).canvas.get_width_height()
    assert _image(notebook.to_png(tr)).size == expected
    assert _image(notebook.to_png(a_plan(tr))).size == expected


def test_nothing_to_draw_or_no_matplotlib_gives_none(paper, run, monkeypatch) -> None:
    built, kin, _ = paper
    assert notebook.to_png(built.grasp) is None and notebook.to_png(built.state) is None
    assert notebook.to_png(a_plan()) is None
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # `import matplotlib` now fails
    assert notebook.to_png(kin) is None and notebook.to_png(run[2]) is None


def test_other_objects_are_refused() -> None:
    with pytest.raises(ArgumentError, match="got ndarray"):
        notebook.to_html(np.eye(3))
    with pytest.raises(ArgumentError, match="needs a running IPython shell"):
        notebook.register()  # no shell runs under pytest


def test_ipython_shows_the_tables_after_register(paper, run) -> None:
    formatters = pytest.importorskip("IPython.core.formatters")

    class Shell:
        display_formatter = formatters.DisplayFormatter()

    built, kin, _ = paper
    before, _ = Shell.display_formatter.format(built.grasp)
    assert "text/html" not in before
    names = notebook.register(Shell())
    assert set(names) == {name for _, name in notebook.DISPLAYED}
    data, _ = Shell.display_formatter.format(kin)
    assert data["text/html"] == notebook.to_html(kin)
    assert data["text/plain"] == repr(kin)
    assert data["image/png"][:8] == PNG_MAGIC
    data, _ = Shell.display_formatter.format(built.grasp)
    assert "text/html" in data and "image/png" not in data  # no state: the table alone


def test_import_inside_a_running_ipython_registers_the_display() -> None:
    """In a notebook ``import dexkin`` is enough (no %load_ext); outside one it imports neither
    IPython nor dexkin.viz."""
    pytest.importorskip("IPython")
    code = (
        "from IPython.core.interactiveshell import InteractiveShell\n"
        "shell = InteractiveShell.instance()\n"
        "import dexkin\n"
        "from helpers import two_fingertip_ball\n"
        "from dexkin.viz import notebook\n"
        "g, st = two_fingertip_ball()\n"
        "kin = g.kinematics(st)\n"
        "data, _ = shell.display_formatter.format(kin)\n"
        "print(sorted(data), data['text/html'] == notebook.to_html(kin))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=Path(__file__).resolve().parents[1])
    assert out.stdout.split() == ["['image/png',", "'text/html',", "'text/plain']", "True"]
    plain = subprocess.run(
        [sys.executable, "-c", "import sys, dexkin; print('IPython' in sys.modules, "
                               "'dexkin.viz' in sys.modules)"],
        capture_output=True, text=True, check=True)
    assert plain.stdout.split() == ["False", "False"]
