"""The surface types a scenario file may name, each declared by its class in the class's own file.

A surface class becomes a scenario type with :func:`scenario_surface` (a class decorator) or
:func:`register_surface` (the same at runtime, e.g. for a user's own class)::

    @scenario_surface("sphere", Param("radius", "positive"))
    class Sphere(Ellipsoid): ...

The declaration is plain data: the ``type`` name, the parameters (:class:`Param`: a key, a kind
of value, a default) and how to build the surface from them (default ``cls(**parameters)``).
The scenario schema (:mod:`dexkin.io.scenario_schema`) turns each declaration into a validated
model, and :func:`dexkin.app.surface_from_spec` builds the surface from one; neither holds code
for a particular type, so a new surface type is its own file (and its test).  This module
imports nothing of io, app or pydantic: the kinds of value are names that io interprets.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, TypeVar, get_args

from dexkin.exceptions import ArgumentError, NotFoundError

if TYPE_CHECKING:
    from dexkin.surfaces.base import Surface

__all__ = [
    "REQUIRED",
    "Param",
    "ParamKind",
    "ScenarioSurface",
    "on_registry_change",
    "register_surface",
    "registered_surface",
    "scenario_surface",
    "scenario_surfaces",
    "surface_registered",
    "unregister_surface",
]

#: The kinds of parameter value, as a scenario file gives them:
#:
#: * ``"positive"``, ``"non_negative"``, ``"real"``: a finite number (> 0, ≥ 0, any) of
#:   magnitude at most :data:`dexkin.io.scenario_values.MAX_MAGNITUDE`;
#: * ``"expression"``: a chart expression in ``u`` and ``v`` (a string in the whitelisted grammar
#:   of :mod:`dexkin.surfaces._expressions`, checked when the file is read, or a number), passed
#:   to the builder as a string;
#: * ``"chart_domain"``: a ``{u, v, u_periodic, v_periodic, singular}`` mapping
#:   (docs/scenarios.md §3), passed to the builder as a :class:`~dexkin.surfaces.ChartDomain`;
#: * ``"file"``: a file name, relative to the scenario file's folder (or absolute), resolved and
#:   checked when the file is read (it must be an existing regular file of at most
#:   :data:`dexkin.io.scenario_surfaces.MAX_SURFACE_FILE_BYTES` bytes), passed to the builder
#:   as an absolute :class:`pathlib.Path`; the builder reads it.  Its default is REQUIRED or
#:   None.
ParamKind = Literal["positive", "non_negative", "real", "expression", "chart_domain", "file"]
_KINDS: tuple[str, ...] = get_args(ParamKind)


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


#: The default of a parameter that a scenario must give.
REQUIRED: Any = _Required()


@dataclass(frozen=True)
class Param:
    """One parameter of a scenario surface type.

    Attributes:
        name: its key in the scenario file, and the builder's keyword argument.
        kind: the kind of value (:data:`ParamKind`).
        default: the value when the key is absent (as a scenario file would give it: a number,
            None, a mapping); :data:`REQUIRED` (the default) when the key must be given.
        size: None for one value, n for a list of exactly n values.
        items: what the n values are, for the message ``expected n <items>``.
    """

    name: str
    kind: ParamKind
    default: Any = REQUIRED
    size: int | None = None
    items: str = "numbers"

    def __post_init__(self) -> None:
        if not self.name.isidentifier() or self.name in ("type", "pose", "link"):
            raise ArgumentError(f"Param: the name must be an identifier other than type, pose "
                                f"and link; got {self.name!r}")
        if self.kind not in _KINDS:
            raise ArgumentError(f"Param {self.name!r}: unknown kind {self.kind!r}; expected one "
                                f"of: {', '.join(_KINDS)}")
        if self.size is not None and not self.size >= 1:
            raise ArgumentError(f"Param {self.name!r}: size must be at least 1; got {self.size}")
        if self.kind == "file" and not (self.required or self.default is None):
            raise ArgumentError(f"Param {self.name!r}: a file parameter's default is REQUIRED "
                                f"or None (a default file name would not be resolved); got "
                                f"{self.default!r}")

    @property
    def required(self) -> bool:
        """True when a scenario must give the key."""
        return self.default is REQUIRED


#: A check of the parameters together: ``check(**values)`` returns None, or the key it blames
#: and the message.
Check = Callable[..., "tuple[str, str] | None"]


@dataclass(frozen=True)
class ScenarioSurface:
    """A registered surface type: its ``type`` name, class, parameters, builder and check.

    ``build(**values)`` makes the surface from the parameter values (keyed by
    :attr:`Param.name`; an ``expression`` as a string, a ``chart_domain`` as a
    :class:`~dexkin.surfaces.ChartDomain`, a ``file`` as an absolute :class:`pathlib.Path`).
    ``check(**values)``, when given, runs on the values as the schema validated them and returns
    None or ``(key, message)`` for values valid one by one but not together (a torus's
    major > minor).  Types are listed by ``order`` and then by registration.
    """

    name: str
    cls: type[Surface]
    params: tuple[Param, ...]
    build: Callable[..., Surface]
    check: Check | None = None
    order: float = float("inf")
    summary: str = ""


_REGISTRY: dict[str, ScenarioSurface] = {}
_LISTENERS: list[Callable[[], None]] = []

S = TypeVar("S", bound="type[Surface]")


def register_surface(cls: type[Surface], name: str, *params: Param,
                     build: Callable[..., Surface] | None = None, check: Check | None = None,
                     order: float | None = None, summary: str = "") -> ScenarioSurface:
    """Make ``cls`` the scenario surface type ``name`` (see :class:`ScenarioSurface`).

    ``build`` defaults to ``cls(**values)``; ``summary`` is one line for the schema's
    description (default: the first line of the class docstring).  Types without ``order``
    follow the numbered ones.

    Raises:
        ArgumentError: ``name`` is not a lower-case identifier, is already registered, or two
            parameters share a name.
    """
    if not (name.isidentifier() and name == name.lower()):
        raise ArgumentError(f"register_surface: the type name must be a lower-case identifier; "
                            f"got {name!r}")
    if name in _REGISTRY:
        raise ArgumentError(f"register_surface: the surface type {name!r} is already "
                            f"registered ({_REGISTRY[name].cls.__name__})")
    names = [p.name for p in params]
    if len(set(names)) != len(names):
        raise ArgumentError(f"register_surface: {name!r} has repeated parameters: {names}")
    doc = (cls.__doc__ or "").strip().splitlines()
    entry = ScenarioSurface(name, cls, tuple(params), build if build is not None else cls,
                            check, float("inf") if order is None else order,
                            summary or (doc[0] if doc else ""))
    _REGISTRY[name] = entry
    _changed()
    return entry


def scenario_surface(name: str, *params: Param, build: Callable[..., Surface] | None = None,
                     check: Check | None = None, order: float | None = None,
                     summary: str = "") -> Callable[[S], S]:
    """Class decorator: :func:`register_surface` of the decorated class."""
    def register(cls: S) -> S:
        register_surface(cls, name, *params, build=build, check=check, order=order,
                         summary=summary)
        return cls
    return register


def unregister_surface(name: str) -> ScenarioSurface:
    """Remove the surface type ``name``; returns its entry.

    Raises:
        NotFoundError: no surface type of that name is registered.
    """
    entry = registered_surface(name)
    del _REGISTRY[name]
    _changed()
    return entry


@contextmanager
def surface_registered(cls: type[Surface], name: str, *params: Param,
                       **options: Any) -> Iterator[ScenarioSurface]:
    """:func:`register_surface` for the duration of a ``with`` block (tests, scripts)."""
    entry = register_surface(cls, name, *params, **options)
    try:
        yield entry
    finally:
        if _REGISTRY.get(name) is entry:
            unregister_surface(name)


def registered_surface(name: str) -> ScenarioSurface:
    """The entry of surface type ``name``.

    Raises:
        NotFoundError: no surface type of that name is registered.
    """
    try:
        return _REGISTRY[name]
    except KeyError:
        raise NotFoundError(f"no surface type {name!r}; registered: "
                            f"{', '.join(e.name for e in scenario_surfaces())}") from None


def scenario_surfaces() -> tuple[ScenarioSurface, ...]:
    """The registered surface types, by ``order`` and then in registration order."""
    return tuple(sorted(_REGISTRY.values(), key=lambda e: e.order))


def on_registry_change(callback: Callable[[], None]) -> None:
    """Call ``callback()`` after every registration and removal (the schema rebuilds itself)."""
    _LISTENERS.append(callback)


def _changed() -> None:
    for callback in _LISTENERS:
        callback()

