"""The rows of ``dexkin bench`` besides the pipeline's hands (a value type; no measurement).

Each row is a :class:`Section`: a JSON key, a function measuring it and one formatting it.
:data:`dexkin.app.bench.SECTIONS` lists the rows ``dexkin bench`` runs.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

__all__ = ["Section"]


class Section(NamedTuple):
    """A top-level entry of the benchmark besides the pipeline's hands.

    Attributes:
        key: its JSON key (e.g. ``"simulate_us_per_step"``).
        measure: ``measure(quick) -> JSON-ready value``, run by :func:`run_benchmark`.
        format: ``format(value) -> text`` for :func:`format_table` (lines, no trailing newline).
    """

    key: str
    measure: Callable[[bool], Any]
    format: Callable[[Any], str]
