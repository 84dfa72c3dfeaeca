"""Grasps shared by the grasp tests."""

from __future__ import annotations

import pytest

from helpers import articulated_grasp


@pytest.fixture(scope="module")
def articulated():
    grasp, g_po, eta = articulated_grasp()
    state = grasp.state(g_po, eta=eta)
    return grasp, state
