"""simulate_batch = the reference simulate, state by state (1e-9), on every shipped example.

The reference is :func:`dexkin.trajectory.simulate` run on each state alone (its own event
handling, one state at a time); the batch advances B states with different initial states and
inputs at once (the lean route: batched SVD solves).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dexkin.app import build_scenario
from dexkin.grasp import Grasp, GraspState
from dexkin.io import load_scenario
from dexkin.trajectory import SimulationOptions, Trajectory, simulate
from dexkin.trajectory.batched import simulate_batch

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SHIPPED = sorted(p.name for p in EXAMPLES.glob("*.yaml"))
COMPARED = ("object_pose", "eta", "theta", "theta_dot", "tip_pose", "contact_point",
            "contact_normal")
TOL = 1e-9


def built(name: str) -> tuple[Grasp, GraspState]:
    b = build_scenario(load_scenario(EXAMPLES / name))
    return b.grasp, b.state


def state_at(g: Grasp, tr: Trajectory, i: int) -> GraspState:
    """Sample i of a trajectory as a state (chain joints from theta, free tips from tip_pose)."""
    configs, col = [], 0
    for f in g.fingers:
        if f.config_is_pose:
            k = next(k for k, c in enumerate(g.contacts) if c.finger == f.name)
            configs.append(tr.tip_pose[i, k])
        else:
            configs.append(tr.theta[i, col:col + f.dof])
            col += f.dof
    return g.state(tr.object_pose[i], configs, eta=tr.eta[i])


def stack(states: list[GraspState]) -> GraspState:
    return GraspState(np.stack([s.object_pose for s in states]),
                      tuple(np.stack(c) for c in zip(*(s.finger_configs for s in states),
                                                      strict=True)),
                      np.stack([s.eta for s in states]))


def assert_same_runs(g: Grasp, states: list[GraspState], mode: str, inputs: np.ndarray,
                     duration: float, steps: int) -> list[Trajectory]:
    """The batch against the reference run of each state (up to the batch's stop)."""
    opts = SimulationOptions(steps=steps, event_bisections=6)  # events: compared to the step
    bt = simulate_batch(g, stack(states), mode, inputs, duration, options=opts)
    refs = []
    for b, st in enumerate(states):
        ref = simulate(g, st, mode, inputs[b], duration, options=opts)
        got = bt.trajectory(b)
        stopped = bool(got.events and got.events[-1].stopped)
        # A batched event is located to the step (the reference bisects inside it): compare
        # the samples before it; without events, every sample.
        n = len(got) - 1 if stopped and got.t[-1] > 0 else len(got)
        if not stopped:
            assert len(ref) == len(got) and not any(e.stopped for e in ref.events), b
        assert len(ref) >= n, (b, len(ref), n)
        for key in COMPARED:
            err = np.max(np.abs(getattr(ref, key)[:n] - getattr(got, key)[:n]), initial=0.0)
            assert err <= TOL, (b, key, err)
        assert np.array_equal(ref.t[:n], got.t[:n])
        if stopped:  # the same kind of event stops the reference, inside that step
            ev = got.events[-1]  # a chart switch: the reference switches and goes on
            first = next(e for e in ref.events if e.stopped or e.kind == "chart_switch")
            assert first.kind == ev.kind, (ref.events, got.events)
            assert abs(first.time - ev.time) <= duration / steps + 1e-12, (first, ev)
        refs.append(ref)
    return refs


def surface_only(g: Grasp) -> bool:
    return not g.layout.point_contacts.size


@pytest.mark.parametrize("name", SHIPPED)
def test_projected_joint_batches_equal_the_reference(name: str) -> None:
    """Three different initial states (the example's and two later samples of its own
    motion) with three different desired joint velocities."""
    g, st = built(name)
    if not surface_only(g):
        pytest.skip("point contacts: J_oc undefined (the object mode covers this example)")
    rng = np.random.default_rng(len(name))
    u = 0.2 * rng.standard_normal((3, g.n))
    first = simulate(g, st, "projected_joint", u[0], 0.04, options=SimulationOptions(steps=2))
    states = [st] + [state_at(g, first, i) for i in (1, 2) if i < len(first)]
    assert_same_runs(g, states, "projected_joint", u[:len(states)], 0.06, 3)


@pytest.mark.parametrize("name", SHIPPED)
def test_object_mode_batches_equal_the_reference(name: str) -> None:
    """Object twists per state; where the example cannot follow them (not manipulable) both
    stop at t = 0 with the same event."""
    g, st = built(name)
    twists = np.array([[0.0, 0.0, 0.01, 0.0, 0.0, 0.1], [0.0, 0.01, 0.0, 0.0, 0.0, -0.1],
                       [0.005, 0.0, 0.0, 0.1, 0.0, 0.0]])
    if name == "paper_section3.yaml":
        twists = np.array([[0, 1, 0, 0, 0, -1.0], [0, 0.5, 0, 0, 0, -0.5], [0, 1, 0, 0, 0, -2.0]])
    assert_same_runs(g, [st] * 3, "object", twists, 0.1, 3)


@pytest.mark.parametrize(("name", "mode"), [
    ("paper_section3.yaml", "forward"), ("hand_three_finger_rolling.yaml", "forward"),
    ("paper_section3.yaml", "dextrous"), ("paper_section3.yaml", "grasp_adjustment"),
    ("plan_flat_finger.yaml", "grasp_adjustment"), ("paper_section3.yaml", "projected"),
    pytest.param("hand_four_finger_cylinder.yaml", "projected", marks=pytest.mark.slow)])
def test_other_modes_batch_equal_the_reference(name: str, mode: str) -> None:
    """Forward from feasible joint velocities (the projected ones at the start: they drift out
    of the feasible set, a contact_mode event), the dextrous, grasp-adjustment and projected
    modes with different inputs per state."""
    g, st = built(name)
    rng = np.random.default_rng(3)
    if mode == "forward":
        from dexkin.analysis.instantaneous import project_joint_velocity

        kin = g.kinematics(st)
        u = np.stack([project_joint_velocity(kin.J_oc, kin.J_f, rng.standard_normal(g.n))[0]
                      for _ in range(3)])
    else:
        k = {"dextrous": 6 + g.cdof, "projected": 6 + g.cdof, "grasp_adjustment": g.cdof}[mode]
        u = 0.3 * rng.standard_normal((3, k))
        if mode == "dextrous":  # the feasible part, so that it runs
            from dexkin.analysis.instantaneous import project_object_velocity

            kin = g.kinematics(st)
            u = np.stack([project_object_velocity(kin.J_oc, kin.J_f, v)[1] for v in u])
    assert_same_runs(g, [st] * 3, mode, u, 0.1, 2)


def test_a_stopped_state_does_not_disturb_the_others() -> None:
    """State 1 is pushed into the object (infeasible forward input): it stops at t = 0 with a
    contact_mode event while states 0 and 2 run as they would alone (until their constant
    joint velocities drift out of the feasible set, as in the reference)."""
    g, st = built("paper_section3.yaml")
    from dexkin.analysis.instantaneous import project_joint_velocity

    kin = g.kinematics(st)
    rng = np.random.default_rng(5)
    good = [project_joint_velocity(kin.J_oc, kin.J_f, rng.standard_normal(g.n))[0]
            for _ in range(2)]
    bad = np.zeros(g.n)
    bad[6:9] = -st.finger_configs[1][:3, :3].T @ st.finger_configs[1][:3, 3]
    u = np.stack([good[0], bad, good[1]])
    refs = assert_same_runs(g, [st] * 3, "forward", u, 0.05, 2)
    assert refs[1].events[0].kind == "contact_mode" and len(refs[1]) == 1
    bt = simulate_batch(g, stack([st] * 3), "forward", u, 0.05,
                        options=SimulationOptions(steps=2))
    assert bt.stop_time[1] == 0.0 and not bt.valid[1:, 1].any()
    assert bt.valid[1, 0] and bt.valid[1, 2]  # the others ran on (their own checks above)
    # Sparse records keep every stop sample: the same last samples as the full record.
    sparse = simulate_batch(g, stack([st] * 3), "forward", u, 0.05,
                            options=SimulationOptions(steps=2, record_every=5))
    for b in range(3):
        full, few = bt.trajectory(b), sparse.trajectory(b)
        assert few.t[-1] == full.t[-1] and np.array_equal(few.eta[-1], full.eta[-1])
        assert few.events == full.events


def test_domain_and_chart_switch_events_stop_states_within_a_step() -> None:
    """A ball on a table, rolled towards the pole of its chart: the reference switches charts
    there; the batch stops that state (chart_switch) before, within a step.  A cap whose chart
    ends at |v| = 1: both report the domain event, the batch at the step before the exit."""
    from dexkin.contact import ContactPair
    from dexkin.fingers import SerialChain
    from dexkin.grasp import SurfaceContact
    from dexkin.surfaces import ChartDomain, ParametricSurface, Plane, Sphere

    g = Grasp([SerialChain([], name="table")],
              [SurfaceContact("table", "pure_rolling", Plane())], object_surface=Sphere(0.5))
    e0 = np.array([[1.2, 0.0, 0.0, 0.0, 0.0]])
    st = g.state(ContactPair(Sphere(0.5), Plane()).g_fo(e0[0]), [np.zeros(0)], eta=e0)
    bt = simulate_batch(g, stack([st, st]), "grasp_adjustment", np.array([[1.0, 0.0],
                                                                          [-1.0, 0.0]]), 0.2,
                        options=SimulationOptions(steps=10))
    ref = simulate(g, st, "grasp_adjustment", [1.0, 0.0], 0.2,
                   options=SimulationOptions(steps=10))
    switch = next(e for e in ref.events if e.kind == "chart_switch")
    ev = bt.events[0][-1]
    assert ev.kind == "chart_switch" and ev.stopped and ev.time == switch.time
    assert np.isnan(bt.stop_time[1]) and bt.valid[:, 1].all()  # rolled away from the pole

    cap = ParametricSurface.from_expressions(
        ["0.5*cos(u)*cos(v)", "-0.5*cos(u)*sin(v)", "0.5*sin(u)"],
        domain=ChartDomain(u_bounds=(-1.0, 1.0), v_bounds=(-1.0, 1.0)), length_scale=0.5)
    g = Grasp([SerialChain([], name="table")],
              [SurfaceContact("table", "pure_rolling", surface=Plane())], object_surface=cap)
    e0 = np.array([[0.2, 0.0, 0.0, 0.0, 0.0]])
    st = g.state(ContactPair(cap, Plane()).g_fo(e0[0]), [np.zeros(0)], eta=e0)
    u = np.array([[0.0, 1.0], [0.0, 0.3]])
    assert_same_runs(g, [st, st], "grasp_adjustment", u, 1.2, 6)
    bt = simulate_batch(g, stack([st, st]), "grasp_adjustment", u, 1.2,
                        options=SimulationOptions(steps=6))
    ev = bt.events[0][-1]  # the contact leaves the chart at t = 1, in the step from 0.8
    assert ev.kind == "domain" and abs(ev.time - 0.8) < 1e-12 and bt.stop_time[0] == ev.time
    assert not bt.events[1] and bt.valid[:, 1].all()


def test_the_benchmark_runs_both_paths_on_both_grasps() -> None:
    """The per-step timing script (bench_batched_simulate.py) at its smallest: no timing is
    asserted, only that every path ran and printed a positive time."""
    from trajectory.bench_batched_simulate import CASES, benchmark

    lines: list[str] = []
    res = benchmark((2,), steps=1, repeats=1, out=lines.append)
    assert set(res) == {c[0] for c in CASES} and len(lines) == 3 * len(CASES)
    for best in res.values():
        assert set(best) == {"reference", "batch B=2 lean", "batch B=2 reference"}
        assert all(v > 0 for v in best.values())
