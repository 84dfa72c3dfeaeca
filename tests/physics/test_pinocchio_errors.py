"""The Pinocchio cross-check's argument errors are ValueErrors, unknown names LookupErrors."""

from __future__ import annotations

import pytest

from dexkin.exceptions import ArgumentError, NotFoundError
from dexkin.fingers import Joint, SerialChain


def test_a_finger_that_is_not_from_a_urdf_is_an_argument_error() -> None:
    from dexkin.physics.pinocchio import compare_with_pinocchio, pinocchio_kinematics

    chain = SerialChain([Joint.revolute([0, 0, 1], [0, 0, 0])], name="one")
    with pytest.raises(ValueError, match="pinocchio_kinematics needs a UrdfFinger; got "
                                         "SerialChain"):
        pinocchio_kinematics(chain, [0.0])  # type: ignore[arg-type]
    with pytest.raises(ArgumentError, match="compare_with_pinocchio needs UrdfFinger s"):
        compare_with_pinocchio([chain])  # type: ignore[list-item]


def test_unknown_frames_and_joints_are_lookup_errors() -> None:
    pytest.importorskip("yourdfpy", reason="URDF import needs yourdfpy")
    pytest.importorskip("pinocchio", reason="the Pinocchio cross-check needs Pinocchio")
    from dexkin.fingers import load_urdf
    from dexkin.physics.pinocchio import _PinHand

    hand = _PinHand(load_urdf("dexkin:three_finger"))
    with pytest.raises(LookupError, match=r"Pinocchio's model of .* has no frame 'nowhere'"):
        hand.frame("nowhere")
    with pytest.raises(NotFoundError, match=r"Pinocchio's model of .* has no joint 'nothing'"):
        hand.joint("nothing")
