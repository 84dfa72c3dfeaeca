"""dexkin: kinematics of dextrous manipulation with multifingered hands.

Implements Han & Trinkle, "The Instantaneous Kinematics of Manipulation", and what is built on
it: contact coordinates on Gauss-framed surfaces and Montana's contact kinematics
(:mod:`~dexkin.lie`, :mod:`~dexkin.surfaces`, :mod:`~dexkin.contact`); serial-chain, free and URDF
fingers (:mod:`~dexkin.fingers`); grasps and their matrices J_oc, J_f, G, J_h
(:mod:`~dexkin.grasp`); the section 4 analysis — manipulable, kinematically determined,
classification, controllability (:mod:`~dexkin.analysis`, batched in :mod:`~dexkin.fast`);
force closure and quality measures (:mod:`~dexkin.stability`); simulation of rolling and sliding
motions (:mod:`~dexkin.trajectory`), planning (:mod:`~dexkin.planning`), physics replay
(:mod:`~dexkin.physics`) and pictures (:mod:`~dexkin.viz`).  Above this library, :mod:`dexkin.io`
reads and writes the file formats (scenarios, trajectories), :mod:`dexkin.app` builds scenarios
and drives reports, optimisation and the commands, and :mod:`dexkin.cli` is the ``dexkin``
command.  Conventions: docs/conventions.md.

The subpackages are imported when first used (``dexkin.contact``, ``from dexkin import lie``),
so that ``import dexkin`` (and the command line's ``dexkin --help``) does not load NumPy.
Imported inside a running IPython shell (a notebook), it registers the notebook display of its
objects (:func:`dexkin.viz.notebook.register`: tables and small pictures); elsewhere it imports
nothing of IPython.
"""

from __future__ import annotations

import importlib
import sys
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


def _register_notebook_display() -> None:
    """Register the notebook display when ``dexkin`` is imported inside a running IPython.

    Only an IPython that is already imported is asked for its shell (``import dexkin`` never
    imports IPython); outside a shell, or a shell without display formatters, nothing happens.
    """
    ipython = sys.modules.get("IPython")
    get_ipython = getattr(ipython, "get_ipython", None)
    shell = get_ipython() if callable(get_ipython) else None
    if shell is None or getattr(shell, "display_formatter", None) is None:
        return
    from dexkin.viz.notebook import register

    register(shell)


_register_notebook_display()
