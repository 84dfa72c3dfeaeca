"""MuJoCo replays of phased plans: a roll and a gait step, contacts made and broken by physics.

The plan is the one of docs/gaiting.md (examples/gait_four_finger_sphere.yaml): a short roll of
the ball with four contacts, then a gait step of the middle finger (lift, move, place; each
phase 0.1 s).  Checked against things the replay does not compute itself:

* the end of the roll equals :func:`replay_mujoco`'s replay of the same trajectory (same model,
  same driving);
* the lifted contact breaks, and the placed one is made, when the fingertip's planned path
  (``s = (1 − cos πτ)/2`` of the clearance h along the normal) crosses the squeeze
  interpenetration ``squeeze · r``: closed form ``τ = acos(1 − 2 squeeze r / h) / π``;
* a holding set that :func:`~dexkin.planning.gait.holding_margin` says is not force closure
  (the thumb alone) loses the ball: NOT within tolerance, and with gravity on it falls with
  acceleration g while nothing touches it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("mujoco", reason="the MuJoCo replay needs MuJoCo: pip install "
                                     "'dexkin[mujoco]'")

from dexkin.exceptions import ArgumentError
from dexkin.grasp import Grasp
from dexkin.physics import MujocoSettings, replay_mujoco
from dexkin.physics.mujoco_phases import END_POSITION_TOL, END_ROTATION_TOL, replay_phased
from dexkin.planning.gait import GaitOptions, holding_margin
from dexkin.planning.phases import PhasedPlan, PhaseSamples
from helpers import rolled_then_gait_step

GRAVITY = np.array([0.0, 0.0, -9.81])  # palm frame: fingers pointing up
DURATION = 0.1                         # of each gait phase
RECORD = 5                             # record every 5 steps (0.5 ms)


@pytest.fixture(scope="module")
def case():
    return rolled_then_gait_step(GaitOptions(phase_duration=DURATION))


@pytest.fixture(scope="module")
def replayed(case):
    grasp, _, _, _, plan = case
    return replay_phased(plan, grasp, gravity=GRAVITY, record_every=RECORD)


def test_roll_then_gait_step_within_tolerance(case, replayed):
    plan = case[4]
    rep = replayed
    assert [p.kind for p in rep.phases] == ["roll", "lift", "move", "place"]
    assert rep.within_tolerance and rep.contacts_as_planned and rep.passed, rep.as_text()
    assert rep.problems == ()
    assert rep.end_position_error < END_POSITION_TOL
    assert rep.end_rotation_error < END_ROTATION_TOL
    assert rep.settings["gravity"] == GRAVITY.tolist()
    for p, s in zip(rep.phases, plan.samples, strict=True):
        # MuJoCo's contacts at each phase's end are the plan's active ones.
        np.testing.assert_array_equal(p.touching_end, s.active[-1])
        assert not np.any(p.lost) and not np.any(p.stray)
    # The holders carry a normal force all along; contacts not touching carry none.
    assert np.all(rep.normal_force[:, [0, 2, 3]] > 0)
    assert np.all(rep.normal_force[~rep.touching] == 0)
    # The middle finger (contact 1) is off the ball from just after the lift's start to just
    # before the place's end, and on it at every recorded step of the other phases' holders.
    mid = rep.touching[:, 1]
    lift, place = plan.phases[1], plan.phases[3]
    inside = (rep.t > lift.t_start + 0.05 * DURATION) & (rep.t < place.t_end - 0.05 * DURATION)
    assert not np.any(mid[inside])
    assert np.all(rep.touching[:, [0, 2, 3]])


def test_contacts_break_and_make_when_the_fingertip_crosses_the_squeeze(case, replayed):
    grasp, _, _, step, plan = case
    s = MujocoSettings()
    r = grasp.contacts[1].surface.radius
    h = step.report.clearance
    tau = DURATION * math.acos(1 - 2 * s.squeeze * r / h) / math.pi
    lift, place = replayed.phases[1], replayed.phases[3]
    # Within 1 ms (1 % of the phase): the object shifts by microns when the lifted finger's
    # preload goes, which moves the crossing by a fraction of a millisecond.
    assert lift.broken_at[1] == pytest.approx(plan.phases[1].t_start + tau, abs=1e-3)
    assert place.made_at[1] == pytest.approx(plan.phases[3].t_end - tau, abs=1e-3)
    assert lift.made_at == {} and place.broken_at == {}


def test_roll_phase_matches_replay_mujoco(case):
    grasp, tr, _, _, plan = case
    rep = replay_phased(PhasedPlan(plan.phases[:1], plan.samples[:1], plan.finger_names,
                                   plan.contact_finger), grasp, record_every=RECORD)
    ref = replay_mujoco(tr, grasp, record_every=RECORD)
    assert rep.phases[0].position_error == pytest.approx(ref.object_position_error[-1],
                                                         rel=1e-9, abs=1e-15)
    assert rep.phases[0].rotation_error == pytest.approx(ref.object_rotation_error[-1],
                                                         rel=1e-9, abs=1e-15)
    np.testing.assert_allclose(rep.object_position_error, ref.object_position_error,
                               rtol=1e-9, atol=1e-15)


def _thumb_alone(case):
    """The gait step's phases with only the middle finger's and the thumb's contacts."""
    grasp, _, state, step, _ = case
    keep = [1, 3]
    sub = Grasp(grasp.fingers, [grasp.contacts[k] for k in keep], grasp.object_surface,
                grasp.object_surface_pose)
    sp = step.plan
    plan = PhasedPlan(sp.phases, tuple(PhaseSamples(s.t, s.object_pose, s.theta,
                                                    s.eta[:, keep], s.active[:, keep],
                                                    s.chart[:, keep]) for s in sp.samples),
                      sp.finger_names, tuple(sp.contact_finger[k] for k in keep))
    assert not bool(holding_margin(sub, state, "middle").force_closure)
    return sub, plan


def test_a_holding_set_that_cannot_hold_is_not_within_tolerance(case):
    sub, plan = _thumb_alone(case)
    rep = replay_phased(plan, sub, gravity=GRAVITY, record_every=1)
    assert not rep.within_tolerance and not rep.passed
    assert rep.end_position_error > END_POSITION_TOL
    assert rep.phases[0].lost[1] > 0               # the thumb, held in the plan, lets go
    assert any("NOT within" in line for line in rep.as_text().splitlines())
    # Whenever nothing touches the ball it falls freely.  MuJoCo's semi-implicit Euler step
    # makes p[i+2] - 2 p[i+1] + p[i] = a(state i+1) dt², so those second differences are g dt²
    # at every recorded step i+1 without a contact (every step is recorded).
    dt = MujocoSettings().dt
    assert np.allclose(np.diff(rep.t), dt)
    p = rep.object_pose[:, :3, 3]
    acc = (p[2:] - 2 * p[1:-1] + p[:-2]) / dt**2
    free = ~np.any(rep.touching[1:-1], axis=1)
    assert free.sum() > 500
    np.testing.assert_allclose(acc[free], np.broadcast_to(GRAVITY, acc[free].shape), atol=0.05)
    assert np.max(np.abs(acc[~free] - GRAVITY)) > 1.0   # and the contacts do act


def test_without_gravity_a_lost_holding_set_is_reported(case):
    sub, plan = _thumb_alone(case)
    rep = replay_phased(plan, sub, record_every=RECORD)
    assert not rep.contacts_as_planned and not rep.passed
    assert any("thumb" in p and "not touching" in p for p in rep.problems)


def test_a_move_that_touches_the_object_is_reported(case):
    grasp, _, _, step, _ = case
    sp = step.plan
    lift, move = sp.samples[0], sp.samples[1]
    theta = np.array(move.theta)
    S = theta.shape[0]
    theta[S // 3:2 * S // 3, 4:8] = lift.theta[0, 4:8]  # back on the contact mid-move
    bad = PhasedPlan(sp.phases, (lift, PhaseSamples(move.t, move.object_pose, theta, move.eta,
                                                    move.active, move.chart), sp.samples[2]),
                     sp.finger_names, sp.contact_finger)
    rep = replay_phased(bad, grasp, record_every=RECORD)
    assert rep.phases[1].stray[1] > 0 and not rep.contacts_as_planned and not rep.passed
    assert any("touched the object" in p for p in rep.problems)
    # The good step: no stray touch.
    good = replay_phased(sp, grasp, record_every=RECORD)
    assert good.passed and not np.any(good.phases[1].stray)


def test_refusals(case):
    plan = case[4]
    sub, small = _thumb_alone(case)
    with pytest.raises(ArgumentError, match="not the grasp's"):
        replay_phased(plan, sub)
    with pytest.raises(ArgumentError, match="gravity"):
        replay_phased(small, sub, gravity=[0.0, -9.81])
    with pytest.raises(ArgumentError, match="position_tol"):
        replay_phased(small, sub, position_tol=0.0)
    with pytest.raises(ArgumentError, match="record_every"):
        replay_phased(small, sub, record_every=0)
    with pytest.raises(ArgumentError, match="PhasedPlan"):
        replay_phased(object(), sub)  # type: ignore[arg-type]
