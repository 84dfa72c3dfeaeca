"""The YAML of dexkin's files (scenarios, goals): PyYAML's safe loader, bounded.

:func:`load_yaml` parses with :class:`_UniqueKeyLoader`, which refuses duplicate keys, deep
nesting, alias bombs and huge integers (docs/security.md); a problem raises the caller's error
class with a one-line message giving the line and column.
"""

from __future__ import annotations

from collections.abc import Hashable
from typing import Any

import yaml

from dexkin._files import MAX_YAML_FILE_BYTES
from dexkin.io._messages import _short

__all__ = ["MAX_YAML_DEPTH", "MAX_YAML_INT_DIGITS", "MAX_YAML_NODES", "load_yaml"]

#: Deepest nesting of YAML collections accepted (a scenario needs about 8).
MAX_YAML_DEPTH = 64
#: Most values (scalars, lists, mappings) a YAML document may hold after expanding its aliases
#: (a scenario of a four-finger hand has a few hundred; a 1.2 kB alias bomb has 9⁹).
MAX_YAML_NODES = 100_000
#: Longest integer accepted in YAML (digits); numbers in a scenario are float64 values.
MAX_YAML_INT_DIGITS = 100


class _UniqueKeyLoader(yaml.SafeLoader):
    """The YAML loader of dexkin's files: PyYAML's SafeLoader (no Python tags), bounded.

    * duplicate keys are refused (PyYAML silently keeps the last one), and so are keys that are
      lists or mappings;
    * collections nested deeper than :data:`MAX_YAML_DEPTH` are refused (no RecursionError);
    * a document that holds more than :data:`MAX_YAML_NODES` values once its aliases (``*a``)
      are expanded, or an alias inside its own anchor, is refused before it is constructed
      (an alias bomb is a few kB of text that expands to billions of values);
    * integers longer than :data:`MAX_YAML_INT_DIGITS` digits are refused.
    """

    def __init__(self, stream: Any) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        """Compose a node, refusing nesting beyond :data:`MAX_YAML_DEPTH`."""
        self._depth += 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                raise yaml.composer.ComposerError(
                    None, None, f"collections nested more than {MAX_YAML_DEPTH} levels deep",
                    self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def compose_document(self) -> Any:
        """Compose a document and check its size after alias expansion."""
        node = super().compose_document()
        if node is not None:
            _check_expansion(node)
        return node


def _check_expansion(root: yaml.Node) -> None:
    """Refuse a node graph that expands to more than MAX_YAML_NODES nodes or has a cycle."""
    sizes: dict[int, int] = {}
    open_: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]

    def children(n: yaml.Node) -> list[yaml.Node]:
        if isinstance(n, yaml.SequenceNode):
            return list(n.value)
        if isinstance(n, yaml.MappingNode):
            return [x for pair in n.value for x in pair]
        return []

    while stack:
        node, finished = stack.pop()
        k = id(node)
        if finished:
            open_.discard(k)
            sizes[k] = 1 + sum(sizes[id(c)] for c in children(node))
            if sizes[k] > MAX_YAML_NODES:
                raise yaml.composer.ComposerError(
                    None, None, f"the document holds more than {MAX_YAML_NODES:,} values once "
                    "its aliases (*name) are expanded; dexkin files need far fewer",
                    node.start_mark)
            continue
        if k in sizes:
            continue
        if k in open_:
            raise yaml.composer.ComposerError(
                None, None, "an alias refers to a collection that contains it (a recursive "
                "structure)", node.start_mark)
        open_.add(k)
        stack.append((node, True))
        stack.extend((c, False) for c in children(node) if id(c) not in sizes)


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode) -> dict[Any, Any]:
    loader.flatten_mapping(node)
    seen: set[Any] = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        if not isinstance(key, Hashable):
            raise yaml.constructor.ConstructorError(
                None, None, f"a mapping key must be a plain value (text or a number); got a "
                f"{type(key).__name__}", key_node.start_mark)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {_short(key)}", key_node.start_mark)
        seen.add(key)
    return loader.construct_mapping(node, deep=True)


def _construct_int(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> Any:
    text = str(loader.construct_scalar(node))
    digits = sum(c.isalnum() for c in text)
    if digits > MAX_YAML_INT_DIGITS:
        raise yaml.constructor.ConstructorError(
            None, None, f"an integer of {digits} digits (at most {MAX_YAML_INT_DIGITS})",
            node.start_mark)
    return yaml.constructor.SafeConstructor.construct_yaml_int(loader, node)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                                 _construct_mapping)
_UniqueKeyLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)


def load_yaml(text: str, source: str, error: type[Exception]) -> Any:
    """Parse the YAML of a dexkin file (scenario, goal) with the bounded loader.

    Args:
        text: the YAML text (at most :data:`~dexkin._files.MAX_YAML_FILE_BYTES` characters).
        source: names the text in messages.
        error: the exception class to raise.

    Raises:
        error: ``"<source>: invalid YAML at line L, column C: <problem>"``, or the text is
            too long.
    """
    if not isinstance(text, str):
        raise error(f"{source}: expected YAML text; got a {type(text).__name__}")
    if len(text) > MAX_YAML_FILE_BYTES:
        raise error(f"{source}: the YAML text has {len(text):,} characters, more than the "
                    f"{MAX_YAML_FILE_BYTES:,} allowed")
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.YAMLError as exc:
        raise error(f"{source}: {_yaml_message(exc)}") from None


def _yaml_message(exc: yaml.YAMLError) -> str:
    if isinstance(exc, yaml.MarkedYAMLError) and exc.problem_mark is not None:
        m = exc.problem_mark
        what = exc.problem or "syntax error"
        ctx = f" ({exc.context})" if exc.context else ""
        return f"invalid YAML at line {m.line + 1}, column {m.column + 1}: {what}{ctx}"
    return f"invalid YAML: {' '.join(str(exc).split())}"
