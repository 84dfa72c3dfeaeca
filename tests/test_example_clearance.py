"""The shipped hand examples are physically possible: no link without a contact inside the object.

For every ``examples/*.yaml`` whose hand has joints, the capsules of the hand's own collision
geometry (``planning.finger_capsules``: the URDF / MJCF geoms, else the chain's skeleton with the
contact surface's radius) are measured at the scenario's grasp state with
``planning.clearance``: every capsule on a link that carries no contact must clear the object
by at least :data:`MIN_OBJECT_CLEARANCE`, and no two fingers may overlap.  A failure names the
example, the finger, the capsule (its link or body) and the distance.  The check itself is
shown to fail on a grasp whose object is moved onto a phalanx.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dexkin.exceptions import ArgumentError
from dexkin.lie import se3
from dexkin.planning import clearance, finger_capsules

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SCENARIOS = sorted(p.stem for p in EXAMPLES.glob("*.yaml"))

#: Smallest distance (m) of a contact-free link to the object in a shipped example: a margin
#: above the hull's sagitta (≈ 0.2 % of the curvature radius, < 0.1 mm for these objects) and
#: the closure residual (< 1e-9 m), so that a link shown as clear is clear of the exact object.
MIN_OBJECT_CLEARANCE = 5e-4
#: Smallest finger–finger distance (m): fingers may touch, not overlap.
MIN_FINGER_CLEARANCE = 0.0


def _built(name: str):
    from dexkin.app import build_scenario
    from dexkin.io import load_scenario

    return build_scenario(load_scenario(EXAMPLES / f"{name}.yaml"))


def _violations(name: str, grasp, object_pose, configs, caps) -> list[str]:
    """One line per capsule of a contact-free link closer than the margin, and per finger pair
    that overlaps."""
    cl = clearance(grasp, object_pose, configs, fingers=caps)
    out = []
    for cap, d in zip(caps, cl.links, strict=True):
        for k in np.flatnonzero(~cap.contact & (d < MIN_OBJECT_CLEARANCE)):
            out.append(f"{name}: finger {cap.finger!r}, {cap.source[k]} (link {cap.link[k]}) is "
                       f"{1e3 * d[k]:+.2f} mm from the object (needs ≥ "
                       f"{1e3 * MIN_OBJECT_CLEARANCE:g} mm)")
    names = [f.name for f in grasp.fingers]
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            if cl.fingers[i, j] < MIN_FINGER_CLEARANCE:
                out.append(f"{name}: fingers {names[i]!r} and {names[j]!r} overlap by "
                           f"{-1e3 * cl.fingers[i, j]:.2f} mm")
    return out


def _hand(name: str):
    built = _built(name)
    if all(f.config_is_pose for f in built.grasp.fingers):
        pytest.skip(f"{name}: no joints (free fingertips)")
    try:
        caps = finger_capsules(built.grasp)
    except ArgumentError as e:  # point fingers: no geometry, no contact surface
        pytest.skip(f"{name}: no capsules ({e})")
    return built, caps


@pytest.mark.parametrize("name", SCENARIOS)
def test_no_contact_free_link_inside_the_object(name: str) -> None:
    built, caps = _hand(name)
    bad = _violations(name, built.grasp, built.state.object_pose, built.state.finger_configs,
                      caps)
    assert not bad, "\n".join(bad)
    # every finger with a contact-free capsule was measured (not an empty check)
    assert any((~c.contact).any() for c in caps)


def test_the_check_names_a_penetrating_link() -> None:
    """Moving the object's centre onto a contact-free phalanx is reported, with that link."""
    name = "hand_leap_like_cylinder"
    built, caps = _hand(name)
    g, st = built.grasp, built.state
    cap = caps[0]
    k = int(np.flatnonzero(~cap.contact)[-1])
    g_pl = g.fingers[0].forward_kinematics(st.finger_configs[0], int(cap.link[k]))
    mid = se3.transform_points(g_pl, 0.5 * (cap.p0[k] + cap.p1[k]))
    pose = np.array(st.object_pose)
    pose[:3, 3] = mid
    bad = _violations(name, g, pose, st.finger_configs, caps)
    assert any(f"finger {cap.finger!r}, {cap.source[k]}" in line for line in bad), bad
