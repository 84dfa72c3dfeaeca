"""Phased plans (issue 20): phase records, their rules, roll phases, the npz file format."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from dexkin.exceptions import OutputError, PlanningError
from dexkin.planning.phases import (
    PHASE_KINDS,
    Phase,
    PhasedPlan,
    PhaseSamples,
    roll_phase,
)
from dexkin.trajectory import SimulationOptions, simulate

FINGERS = ("a", "b")
CONTACTS = ("a", "b")  # one contact per finger


def samples(t0: float, t1: float, S: int = 3, *, lifted: str | None = None,
            placed: bool = False, seed: int = 0) -> PhaseSamples:
    """S samples over [t0, t1] of a 2-joint, 2-contact hand; ``lifted``'s contact inactive."""
    rng = np.random.default_rng(seed)
    t = np.linspace(t0, t1, S)
    t[0], t[-1] = t0, t1
    pose = np.repeat(np.eye(4)[None], S, axis=0)
    pose[:, :3, 3] = rng.normal(size=(S, 3))
    eta = rng.normal(size=(S, 2, 5))
    active = np.ones((S, 2), dtype=bool)
    if lifted is not None:
        k = CONTACTS.index(lifted)
        active[:, k] = False
        if placed:
            active[-1, k] = True
        eta[~active] = np.nan
    return PhaseSamples(t, pose, rng.normal(size=(S, 2)), eta, active)


def gait_plan(finger: str = "b") -> PhasedPlan:
    phases = (Phase("roll", None, 0.0, 1.0), Phase("lift", finger, 1.0, 2.0),
              Phase("move", finger, 2.0, 3.0), Phase("place", finger, 3.0, 4.0))
    smp = (samples(0, 1, seed=1), samples(1, 2, lifted=finger, seed=2),
           samples(2, 3, 5, lifted=finger, seed=3),
           samples(3, 4, lifted=finger, placed=True, seed=4))
    return PhasedPlan(phases, smp, FINGERS, CONTACTS, {"note": "test", "n": [1, 2]})


def assert_plans_equal(a: PhasedPlan, b: PhasedPlan) -> None:
    assert a.phases == b.phases
    assert (a.finger_names, a.contact_finger, dict(a.metadata)) == (
        b.finger_names, b.contact_finger, dict(b.metadata))
    for sa, sb in zip(a.samples, b.samples, strict=True):
        for name in ("t", "object_pose", "theta", "eta", "active", "chart"):
            np.testing.assert_array_equal(getattr(sa, name), getattr(sb, name))


# ------------------------------------------------------------------ phases


def test_phase_kinds_and_fields() -> None:
    assert PHASE_KINDS == ("roll", "slide", "lift", "move", "place")
    p = Phase("lift", "a", 1, 2)
    assert (p.t_start, p.t_end) == (1.0, 2.0) and isinstance(p.t_start, float)
    with pytest.raises(PlanningError, match="unknown phase kind 'hop'"):
        Phase("hop", None, 0, 1)  # type: ignore[arg-type]
    with pytest.raises(PlanningError, match="a roll phase names no finger; got 'a'"):
        Phase("roll", "a", 0, 1)
    with pytest.raises(PlanningError, match="a place phase names its finger; got None"):
        Phase("place", None, 0, 1)
    with pytest.raises(PlanningError, match="t_start < t_end; got 1, 1"):
        Phase("roll", None, 1, 1)
    with pytest.raises(PlanningError, match="t_start < t_end"):
        Phase("roll", None, 0, float("nan"))


def test_samples_checked() -> None:
    s = samples(0, 1)
    assert len(s) == 3 and s.chart.shape == (3, 2, 2) and not s.chart.any()
    with pytest.raises(ValueError):
        s.theta[0, 0] = 1.0  # read-only
    with pytest.raises(PlanningError, match="increase strictly"):
        PhaseSamples([0, 0, 1], s.object_pose, s.theta, s.eta, s.active)
    with pytest.raises(PlanningError, match="theta has shape \\(2, 2\\)"):
        PhaseSamples(s.t, s.object_pose, s.theta[:2], s.eta, s.active)
    bad = np.array(s.eta)
    bad[0, 1] = np.nan  # an active contact without η
    with pytest.raises(PlanningError, match="finite for active contacts and NaN for inactive"):
        PhaseSamples(s.t, s.object_pose, s.theta, bad, s.active)
    with pytest.raises(PlanningError, match="active must be bool of shape \\(3, 2\\)"):
        PhaseSamples(s.t, s.object_pose, s.theta, s.eta, s.active.astype(int))
    with pytest.raises(PlanningError, match="chart must be integers of shape \\(3, 2, 2\\)"):
        PhaseSamples(s.t, s.object_pose, s.theta, s.eta, s.active, np.zeros((3, 2)))


# ------------------------------------------------------------------ the rules


def test_a_gait_plan_is_accepted() -> None:
    p = gait_plan()
    assert (p.t_start, p.t_end) == (0.0, 4.0)
    assert repr(p) == ("<PhasedPlan: 4 phases (roll, lift b, move b, place b), t 0..4>")


def _replace(plan: PhasedPlan, i: int, phase: Phase | None = None,
             smp: PhaseSamples | None = None) -> tuple[tuple[Phase, ...], tuple[PhaseSamples, ...]]:
    ph, sm = list(plan.phases), list(plan.samples)
    if phase is not None:
        ph[i] = phase
    if smp is not None:
        sm[i] = smp
    return tuple(ph), tuple(sm)


@pytest.mark.parametrize(("i", "phase", "smp", "message"), [
    (2, Phase("roll", None, 2, 3), samples(2, 3),
     "phase 2 \\(roll, finger None\\) follows the lift of finger 'b'"),
    (2, Phase("move", "a", 2, 3), samples(2, 3, lifted="a"),
     "phase 2 \\(move, finger 'a'\\) follows the lift of finger 'b'"),
    (1, Phase("move", "b", 1, 2), None, "phase 1 \\(move of finger 'b'\\) is not preceded"),
    (3, Phase("place", "b", 3.5, 4), samples(3.5, 4, lifted="b", placed=True),
     "phase 3 \\(place\\) starts at 3.5, not where phase 2 ends \\(3.0\\)"),
    (3, None, samples(3, 4, lifted="b"), "a lifted finger has no active contact until placed"),
    (2, None, samples(2, 3), "phase 2 \\(move of finger 'b'\\): a lifted finger has no"),
    (1, None, samples(1, 2.5, lifted="b"), "phase 1 \\(lift\\) runs 1.0..2.0 but its samples "
                                           "run 1.0..2.5"),
    (1, Phase("lift", "c", 1, 2), None, "phase 1 \\(lift\\) names unknown finger 'c'"),
])
def test_rules_refused(i: int, phase: Phase | None, smp: PhaseSamples | None,
                       message: str) -> None:
    ph, sm = _replace(gait_plan(), i, phase, smp)
    with pytest.raises(PlanningError, match=message):
        PhasedPlan(ph, sm, FINGERS, CONTACTS)


def test_a_plan_may_not_end_lifted() -> None:
    p = gait_plan()
    with pytest.raises(PlanningError, match="ends with finger 'b' lifted"):
        PhasedPlan(p.phases[:3], p.samples[:3], FINGERS, CONTACTS)
    with pytest.raises(PlanningError, match="at least one phase"):
        PhasedPlan((), (), FINGERS, CONTACTS)
    with pytest.raises(PlanningError, match="2 joint angles and 2 contacts; the plan has 3"):
        bad = samples(1, 2, lifted="b")
        PhasedPlan(p.phases[:1] + (Phase("roll", None, 1, 2),),
                   (PhaseSamples(p.samples[0].t, p.samples[0].object_pose,
                                 np.zeros((3, 3)), p.samples[0].eta, p.samples[0].active),
                    PhaseSamples(bad.t, bad.object_pose, bad.theta, np.zeros((3, 2, 5)),
                                 np.ones((3, 2), dtype=bool))), FINGERS, CONTACTS)


def test_then_joins_and_checks() -> None:
    p = gait_plan()
    head = PhasedPlan(p.phases[:1], p.samples[:1], FINGERS, CONTACTS, {"x": 1})
    tail = PhasedPlan(p.phases[1:], p.samples[1:], FINGERS, CONTACTS, {"y": 2})
    joined = head.then(tail)
    assert joined.phases == p.phases and dict(joined.metadata) == {"x": 1, "y": 2}
    a = PhasedPlan(p.phases[:1], p.samples[:1], FINGERS, CONTACTS, {"gait": [1], "x": 1})
    b = PhasedPlan(p.phases[1:], p.samples[1:], FINGERS, CONTACTS, {"gait": [2], "x": 3})
    assert dict(a.then(b).metadata) == {"gait": [1, 2], "x": 3}
    with pytest.raises(PlanningError,
                       match=r"phase 3 \(roll\) starts at 0.0, not where phase 2 ends \(4.0\)"):
        tail.then(head)
    with pytest.raises(PlanningError, match="same fingers and contacts"):
        head.then(PhasedPlan(p.phases[1:], p.samples[1:], ("b", "a"), CONTACTS))


# ------------------------------------------------------------------ roll phases


def test_roll_phase_wraps_a_trajectory(ball_on_table) -> None:  # type: ignore[no-untyped-def]
    grasp, state = ball_on_table
    tr = simulate(grasp, state, "grasp_adjustment", [0.3, 0.1], 0.5,
                  options=SimulationOptions(steps=4))
    phase, smp = roll_phase(tr)
    assert phase == Phase("roll", None, 0.0, 0.5)
    for name in ("t", "object_pose", "theta", "eta", "chart"):
        np.testing.assert_array_equal(getattr(smp, name), getattr(tr, name))
    assert smp.active.all()
    assert roll_phase(tr, kind="slide")[0].kind == "slide"
    with pytest.raises(PlanningError, match="makes roll or slide phases; got 'lift'"):
        roll_phase(tr, kind="lift")

    class NoTrajectory:
        trajectory = None

    with pytest.raises(PlanningError, match="no trajectory to wrap"):
        roll_phase(NoTrajectory())


@pytest.fixture
def ball_on_table():  # type: ignore[no-untyped-def]
    from dexkin.fingers import FreeFinger
    from dexkin.grasp import Grasp, SurfaceContact
    from dexkin.surfaces import Sphere

    grasp = Grasp([FreeFinger("tip")], [SurfaceContact("tip", "pure_rolling",
                                                       surface=Sphere(0.5))],
                  object_surface=Sphere(1.0))
    return grasp, grasp.state(np.eye(4), eta=[[0.1, 0.2, 0.0, 0.0, 0.0]])


# ------------------------------------------------------------------ files


def test_save_load_round_trip(tmp_path) -> None:  # type: ignore[no-untyped-def]
    p = gait_plan()
    path = p.save(tmp_path / "plan.npz")
    q = PhasedPlan.load(path)
    assert_plans_equal(p, q)
    with np.load(path, allow_pickle=False) as z:  # plain arrays only
        assert z["phase_kind"].dtype == np.int8
        assert z["phase_kind"].tolist() == [0, 2, 3, 4]
        assert z["phase_finger"].tolist() == ["", "b", "b", "b"]
        assert z["sample_phase"].tolist() == [0] * 3 + [1] * 3 + [2] * 5 + [3] * 3
        assert json.loads(str(z["meta"]))["format"] == "dexkin.phased_plan"
    with pytest.raises(OutputError):
        p.save(path)
    odd = PhasedPlan(p.phases, p.samples, FINGERS, CONTACTS, {"f": object()})
    with pytest.raises(PlanningError, match="metadata is not JSON-able"):
        odd.save(tmp_path / "odd.npz")
    assert not (tmp_path / "odd.npz").exists()
    p.save(path, overwrite=True)
    assert_plans_equal(p, PhasedPlan.load(path))


def _rewrite(src, dst, **changes):  # type: ignore[no-untyped-def]
    with np.load(src, allow_pickle=False) as z:
        arrays = {k: np.array(z[k]) for k in z.files}
    arrays.update(changes)
    for k, v in list(arrays.items()):
        if v is None:
            del arrays[k]
    np.savez(dst, **arrays)
    return dst


def test_malformed_files_refused(tmp_path) -> None:  # type: ignore[no-untyped-def]
    good = gait_plan().save(tmp_path / "good.npz")
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"not a zip file at all")
    with pytest.raises(PlanningError, match=r"garbage\.npz is not a dexkin phased plan file"):
        PhasedPlan.load(garbage)
    npy = tmp_path / "array.npz"
    with open(npy, "wb") as fh:
        np.save(fh, np.zeros(3))
    with pytest.raises(PlanningError,
                       match=r"array\.npz is not a dexkin phased plan file: not an \.npz"):
        PhasedPlan.load(npy)
    with pytest.raises(PlanningError, match="no phased plan file"):
        PhasedPlan.load(tmp_path / "missing.npz")
    cases = {
        "no_meta": ({"meta": None}, "no meta array"),
        "code": ({"phase_kind": np.array([0, 2, 3, 9], dtype=np.int8)},
                 "phase_kind codes \\[0, 2, 3, 9\\] outside 0..4"),
        "pickled": ({"phase_finger": np.array(["", "b", "b", "b"], dtype=object)},
                    "ValueError"),
        "rule": ({"active": np.ones((14, 2), dtype=bool)}, "finite for active contacts"),
        "format": ({"meta": np.array(json.dumps({"format": "other", "version": 1}))},
                   "names no 'dexkin.phased_plan' format"),
        "phases": ({"phase_t0": np.zeros(3)}, "must have shape \\(4,\\)"),
    }
    for name, (changes, message) in cases.items():
        bad = _rewrite(good, tmp_path / f"{name}.npz", **changes)
        with pytest.raises(PlanningError, match=f"{name}.npz is not a dexkin phased plan file.*"
                                                f"{message}"):
            PhasedPlan.load(bad)
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(good.read_bytes()[:200])
    with pytest.raises(PlanningError, match=r"truncated\.npz is not a dexkin phased plan file"):
        PhasedPlan.load(truncated)
    assert zipfile.is_zipfile(good)
