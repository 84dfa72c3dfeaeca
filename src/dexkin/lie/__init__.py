"""Rigid motions: SO(3) and SE(3) as batched array functions and as frozen value types.

Functions live in :mod:`dexkin.lie.so3` and :mod:`dexkin.lie.se3`; :class:`SO3` and
:class:`SE3` wrap one array each and compose with ``@``.
"""

from dexkin.lie import se3, so3
from dexkin.lie.groups import SE3, SO3

__all__ = ["SE3", "SO3", "se3", "so3"]
