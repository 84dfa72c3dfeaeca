"""GaitOptions.prefer (issue 20): the pre-place configuration farthest from the joint limits.

The scenario is examples/gait_four_finger_sphere.yaml rolled about the palm's y axis to 95 % of
where the roll stops at the thumb's joint limit (the planner's stall).  The thumb steps back
to the palm point of its start contact.  The joint slack is recomputed here from the fingers'
joint limits; the pre-place configurations are checked by forward kinematics (the fingertip
centre at p* + (r + h) n*) and against each other (same set, other order).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dexkin.app import build_scenario
from dexkin.exceptions import ArgumentError
from dexkin.io import load_scenario
from dexkin.planning import gait
from dexkin.planning.gait import GaitOptions, gait_step, joint_slack
from dexkin.trajectory import SimulationOptions, simulate

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _slack(lim: np.ndarray, th: np.ndarray) -> float:
    """Smallest relative joint slack, joint by joint (independent of gait.joint_slack)."""
    return min(min(t - lo, hi - t) / (hi - lo) for t, (lo, hi) in zip(th, lim, strict=True))


@pytest.fixture(scope="module")
def stalled():  # type: ignore[no-untyped-def]
    built = build_scenario(load_scenario(EXAMPLES / "gait_four_finger_sphere.yaml"))
    grasp, state = built.grasp, built.state
    twist = np.array([0, 0, 0, 0, 1.0, 0])
    opts = SimulationOptions(steps=20, check_force_closure=True)
    tr = simulate(grasp, state, "object", twist, 0.5, options=opts)
    assert tr.stopped_early is not None and tr.stopped_early.kind == "joint_limit"
    T = 0.95 * float(tr.stopped_early.time)
    tr = simulate(grasp, state, "object", twist, T, options=opts)
    assert tr.stopped_early is None
    configs = [tr.theta[-1, 4 * i:4 * i + 4] for i in range(4)]
    rolled = grasp.state(tr.object_pose[-1], configs)
    k = [c.finger for c in grasp.contacts].index("thumb")
    p_start = grasp.kinematics(state).contact_points[k]
    g_ps = rolled.object_pose @ grasp.object_surface_pose
    local = np.linalg.solve(g_ps, np.append(p_start, 1.0))[:3]
    alpha = grasp.object_surface.project(local, strict=False)
    return grasp, rolled, alpha


def test_joint_slack_closed_form(stalled) -> None:  # type: ignore[no-untyped-def]
    grasp, _, _ = stalled
    fin = grasp.finger("thumb")
    lim = fin.joint_limits
    rng = np.random.default_rng(0)
    th = lim[:, 0] + rng.uniform(-0.1, 1.1, (5, 4)) * (lim[:, 1] - lim[:, 0])
    assert np.allclose(joint_slack(fin, th), [_slack(lim, t) for t in th], atol=1e-15)
    assert joint_slack(fin, lim.mean(axis=1)) == pytest.approx(0.5)
    assert joint_slack(fin, lim[:, 1]) == 0.0


def test_centred_pre_place_has_the_largest_slack(stalled) -> None:  # type: ignore[no-untyped-def]
    grasp, state, alpha = stalled
    fin = grasp.finger("thumb")
    i = grasp.fingers.index(fin)
    lim = fin.joint_limits
    steps = {p: gait_step(grasp, state, "thumb", alpha, options=GaitOptions(prefer=p))
             for p in ("nearest", "centred")}
    pre = {p: s.plan.samples[1].theta[-1, 4 * i:4 * i + 4] for p, s in steps.items()}  # move's end
    assert _slack(lim, pre["centred"]) >= _slack(lim, pre["nearest"])
    # the thumb stalled near a limit; the centred solution is clearly farther from the limits
    assert _slack(lim, state.finger_configs[i]) < 0.01
    assert _slack(lim, pre["centred"]) > _slack(lim, pre["nearest"]) + 0.01
    # both reach the same pre-place point (forward kinematics), both place within the limits
    k = [c.finger for c in grasp.contacts].index("thumb")
    c = grasp.contacts[k]
    tips = [fin.forward_kinematics(pre[p], c.link) @ np.append(c.surface_pose[:3, 3], 1.0)
            for p in pre]
    assert np.allclose(tips[0], tips[1], atol=1e-8)
    for s in steps.values():
        th = s.plan.samples[2].theta[:, 4 * i:4 * i + 4]
        assert np.all((th >= lim[:, 0]) & (th <= lim[:, 1]))
        assert s.report.placement_error < 1e-6


def test_pre_place_orders(stalled) -> None:  # type: ignore[no-untyped-def]
    """The same solutions; "centred" sorted by slack (descending), "nearest" by distance."""
    grasp, state, _ = stalled
    fin = grasp.finger("thumb")
    i = grasp.fingers.index(fin)
    k = [c.finger for c in grasp.contacts].index("thumb")
    c = grasp.contacts[k]
    q = np.array(c.surface_pose[:3, 3])
    th0 = np.array(state.finger_configs[i])
    g = fin.forward_kinematics(th0, c.link)
    target = g[:3, :3] @ q + g[:3, 3] + [0.0, 0.0, 0.01]  # 1 cm above the fingertip centre
    sols = {p: gait._pre_place(fin, c.link, q, (th0, th0), target, GaitOptions(prefer=p))
            for p in ("nearest", "centred")}
    near, cent = ([s for s, _ in sols[p].solutions] for p in ("nearest", "centred"))
    assert len(near) == len(cent) >= 2
    assert sorted(map(tuple, near)) == sorted(map(tuple, cent))
    d = [np.linalg.norm(s - th0) for s in near]
    assert d == sorted(d)
    sl = [_slack(fin.joint_limits, s) for s in cent]
    assert sl == sorted(sl, reverse=True)


def test_bad_prefer() -> None:
    with pytest.raises(ArgumentError, match="prefer must be 'nearest' or 'centred'; got 'far'"):
        GaitOptions(prefer="far")  # type: ignore[arg-type]
    assert GaitOptions() == GaitOptions(prefer="nearest")
