"""Bounded quoting for the messages of dexkin's file readers (a value is never printed whole)."""

from __future__ import annotations

import difflib
import reprlib
from typing import Any

__all__: list[str] = []

_REPR = reprlib.Repr()
_REPR.maxlevel = 3
_REPR.maxdict = _REPR.maxlist = _REPR.maxtuple = _REPR.maxset = 4
_REPR.maxstring = _REPR.maxlong = _REPR.maxother = 40


def _short(value: Any, limit: int = 60) -> str:
    """A bounded repr for messages: never walks a whole (possibly alias-expanded) tree."""
    try:
        text = _REPR.repr(value)
    except Exception:  # e.g. an int beyond Python's str conversion limit
        text = f"a value of type {type(value).__name__}"
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _short_key(key: Any, limit: int = 40) -> str:
    text = key if isinstance(key, str) else _short(key, limit)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _suggest(word: str, options: list[str] | tuple[str, ...]) -> str:
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""
