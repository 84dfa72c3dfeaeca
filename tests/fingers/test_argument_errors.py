"""Argument errors of the fingers are ValueErrors (ArgumentError, ChainDefinitionError)."""

from __future__ import annotations

import numpy as np
import pytest

from dexkin.exceptions import ArgumentError
from dexkin.fingers import FreeFinger, Joint, SerialChain, inverse_kinematics


def test_inverse_kinematics_argument_errors_are_value_errors() -> None:
    chain = SerialChain([Joint.revolute([0, 0, 1], [0, 0, 0])], tip=np.eye(4), name="one")
    with pytest.raises(ValueError, match=r"weights must be non-negative with at least one "
                                         r"positive entry; got \[1\.0, -1\.0"):
        inverse_kinematics(chain, np.eye(4), weights=[1, -1, 1, 0, 0, 0])
    with pytest.raises(ArgumentError, match="needs a SerialChain; got FreeFinger"):
        inverse_kinematics(FreeFinger(), np.eye(4))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="needs a SerialChain; got str"):
        inverse_kinematics("finger", np.eye(4))  # type: ignore[arg-type]
