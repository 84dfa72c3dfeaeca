"""dexkin: kinematics of dextrous manipulation with multifingered hands.

Implements Han & Trinkle, "The Instantaneous Kinematics of Manipulation": contact coordinates on
Gauss-framed surfaces, Montana's contact kinematics, contact models, and (in later stages) the
manipulation kinematics of multifingered hands.  Conventions: docs/conventions.md.

The subpackages are imported when first used (``dexkin.contact``, ``from dexkin import lie``),
so that ``import dexkin`` (and the command line's ``dexkin --help``) does not load NumPy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from dexkin.exceptions import DexkinError

if TYPE_CHECKING:
    from dexkin import contact, lie, surfaces

__version__ = "0.1.0"

__all__ = ["DexkinError", "__version__", "contact", "lie", "surfaces"]

#: The subpackages reachable as attributes of ``dexkin`` without an import of their own.
_LAZY = ("contact", "lie", "surfaces")


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return importlib.import_module(f"dexkin.{name}")
    raise AttributeError(f"module 'dexkin' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
