"""The surface part of the scenario schema: one model per registered surface type.

Each surface class declares its scenario ``type`` and parameters in its own file
(:mod:`dexkin.surfaces.registry`); :func:`surface_spec` turns a declaration into a frozen model
(``pose``, ``link``, ``type``, then the parameters, each of the kind's bounded value type), and
:class:`SurfaceSpec` validates a surface of any registered type, told apart by ``type``.
:mod:`dexkin.io.scenario_schema` uses it wherever a scenario holds a surface.

A ``file`` parameter (a mesh) is resolved against the folder given as the validation context's
``base_dir`` (the scenario file's folder; the working directory without one) and checked when
the scenario is read: an existing, readable regular file of at most
:data:`MAX_SURFACE_FILE_BYTES` bytes.  Its value is then the absolute :class:`~pathlib.Path`.
"""

from __future__ import annotations

import copy
import functools
import math
import operator
import os
import stat
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, ClassVar, Literal

from pydantic import (
    AfterValidator,
    BeforeValidator,
    Discriminator,
    Field,
    GetCoreSchemaHandler,
    Tag,
    TypeAdapter,
    ValidationInfo,
    create_model,
    model_validator,
)

from dexkin._files import _kind, _size
from dexkin.exceptions import SurfaceDefinitionError
from dexkin.io._messages import _short
from dexkin.io.scenario_values import (
    MAX_NAME_LENGTH,
    Bounds,
    FiniteFloat,
    Link,
    NonNegativeFloat,
    PoseSpec,
    PositiveFloat,
    _bounds,
    _fail,
    _length,
    _Spec,
    _unbounded,
)
from dexkin.surfaces._expressions import check_chart_expression
from dexkin.surfaces.registry import Param, ScenarioSurface, registered_surface, scenario_surfaces

__all__ = ["MAX_SURFACE_FILE_BYTES", "ChartDomainSpec", "SurfaceFile", "SurfaceSpec",
           "surface_spec", "surface_types"]

#: Size bound of a file that a surface parameter names (a mesh): 128 MiB, a binary STL of
#: 2.6 million faces (the shipped meshes are below 300 kB).  Nothing read may expand without
#: bound; the builder (e.g. the mesh loader) bounds what the file holds.
MAX_SURFACE_FILE_BYTES = 128 * 1024 * 1024


class _SurfaceSpec(_Spec):
    """Base of the surface models: ``pose``, ``link``, then ``type`` and the type's parameters.

    One model per registered surface type (:mod:`dexkin.surfaces.registry`), made by
    :func:`surface_spec` from the declaration in the surface's own file.
    """

    pose: PoseSpec | None = None
    link: Link | None = None
    #: The registered type this model validates.
    surface_type: ClassVar[ScenarioSurface]

    @model_validator(mode="after")
    def _together(self) -> _SurfaceSpec:
        entry = type(self).surface_type
        if entry.check is not None:
            bad = entry.check(**self.parameters())
            if bad is not None:
                raise _fail(bad[1], bad[0])
        return self

    def parameters(self) -> dict[str, Any]:
        """The type's parameters as validated, by :attr:`~dexkin.surfaces.registry.Param.name`."""
        return {p.name: getattr(self, p.name) for p in type(self).surface_type.params}


class ChartDomainSpec(_Spec):
    """``{u: [lo, hi], v: [lo, hi], u_periodic, v_periodic, singular}`` (null = unbounded)."""

    u: Bounds = Field(default_factory=lambda: _unbounded())
    v: Bounds = Field(default_factory=lambda: _unbounded())
    u_periodic: bool = False
    v_periodic: bool = False
    singular: bool = False

    @model_validator(mode="after")
    def _check(self) -> ChartDomainSpec:
        for name, b, per in (("u", self.u, self.u_periodic), ("v", self.v, self.v_periodic)):
            lo, hi = _bounds(b)
            if not lo < hi:
                raise _fail(f"need low < high; got {b}", name)
            if per and not (math.isfinite(lo) and math.isfinite(hi)):
                raise _fail(f"a periodic coordinate needs finite bounds (one period); got {b}",
                            name)
        return self


def _whitelisted(v: Any) -> Any:
    # The whitelist grammar (no SymPy needed): a validated scenario holds no expression that
    # the parser would refuse, whatever reads it (analyze, render of a trajectory).
    for i, e in enumerate(v if isinstance(v, list) else [v]):
        if isinstance(e, str):
            try:
                check_chart_expression(e)
            except SurfaceDefinitionError as exc:
                raise _fail(str(exc), f"[{i}]" if isinstance(v, list) else "") from None
    return v


def _surface_file(v: Any, info: ValidationInfo) -> Path:
    """The absolute path of a ``file`` parameter: resolved, an existing regular file, bounded."""
    if not isinstance(v, str) or not v:
        raise _fail(f"expected a file name (a non-empty string); got {_short(v)}")
    if len(v) > MAX_NAME_LENGTH:
        raise _fail(f"a file name has at most {MAX_NAME_LENGTH} characters; got {len(v)}")
    bad = next((c for c in v if ord(c) < 0x20 or c == "\x7f"), None)
    if bad is not None:
        raise _fail(f"a file name must not contain control characters; got {bad!r} in "
                    f"{_short(v)}")
    base = (info.context or {}).get("base_dir")
    try:
        p = (Path.cwd() if base is None else Path(base)) / v
        p = p.resolve()
        st = os.stat(p)
    except FileNotFoundError:
        raise _fail(f"file not found: {_short(v)} (looked for {p})") from None
    except (OSError, ValueError, RuntimeError) as exc:  # a loop of symlinks, no permission
        reason = getattr(exc, "strerror", None) or exc
        raise _fail(f"cannot read the file {_short(v)}: {reason}") from None
    if not stat.S_ISREG(st.st_mode):
        raise _fail(f"{_short(v)} is {_kind(st.st_mode)}; a surface file must be a regular file")
    if st.st_size > MAX_SURFACE_FILE_BYTES:
        raise _fail(f"{_short(v)} has {_size(st.st_size)}, more than the "
                    f"{_size(MAX_SURFACE_FILE_BYTES)} allowed for a surface file "
                    "(MAX_SURFACE_FILE_BYTES)")
    if not os.access(p, os.R_OK):
        raise _fail(f"cannot read the file {_short(v)}: permission denied")
    return p


#: A ``file`` parameter's value: a file name as given (relative to the validation context's
#: ``base_dir``), validated into an absolute path to a bounded regular file.
SurfaceFile = Annotated[Path, BeforeValidator(_surface_file)]

#: The value type of each kind of surface parameter (see ParamKind).
_KIND_TYPES: dict[str, Any] = {
    "positive": PositiveFloat,
    "non_negative": NonNegativeFloat,
    "real": FiniteFloat,
    "expression": str | FiniteFloat,
    "chart_domain": ChartDomainSpec,
    "file": SurfaceFile,
}


def _field(p: Param) -> tuple[Any, Any]:
    """The annotation and default of a parameter's field."""
    t = _KIND_TYPES[p.kind]
    if p.size is not None:
        t = Annotated[list[t], _length(p.size, p.items)]  # type: ignore[valid-type]
    if p.kind == "expression":
        t = Annotated[t, AfterValidator(_whitelisted)]
    if p.required:
        return t, ...
    if p.default is None:
        return t | None, None
    if isinstance(p.default, Mapping | list):  # validated afresh for each spec
        adapter, given = TypeAdapter(t), copy.deepcopy(p.default)
        return t, Field(default_factory=lambda: adapter.validate_python(copy.deepcopy(given)))
    return t, p.default


_MODELS: dict[str, type[_SurfaceSpec]] = {}


def surface_spec(name: str) -> type[_SurfaceSpec]:
    """The model of the registered surface type ``name`` (``{type: name, ...}``).

    Raises:
        NotFoundError: no surface type of that name is registered.
    """
    entry = registered_surface(name)
    model = _MODELS.get(name)
    if model is None or model.surface_type is not entry:
        keys = ", ".join(p.name + ("" if p.required else "?") for p in entry.params)
        fields: dict[str, Any] = {"type": (Literal[name], ...)}
        fields.update((p.name, _field(p)) for p in entry.params)
        model = create_model(
            "".join(w.capitalize() for w in name.split("_")) + "Spec",
            __base__=_SurfaceSpec, __module__=__name__,
            __doc__=f"``{{type: {name}{', ' if keys else ''}{keys}}}``: {entry.summary}",
            **fields)
        model.surface_type = entry
        _MODELS[name] = model
    return model


def surface_types() -> tuple[str, ...]:
    """The ``type`` names of the registered surface types, in their listed order."""
    return tuple(e.name for e in scenario_surfaces())


def _type_tag(v: Any) -> str | None:
    if isinstance(v, Mapping):
        t = v.get("type")
        return t if isinstance(t, str) else None
    return None


if TYPE_CHECKING:
    SurfaceSpec = _SurfaceSpec
else:
    class SurfaceSpec:
        """A surface of any registered type, told apart by its ``type`` key.

        Its validator is the discriminated union of the registered types' models, made when
        a model holding a surface is built (and again when the registry changes).
        """

        @classmethod
        def __get_pydantic_core_schema__(cls, source: Any,
                                         handler: GetCoreSchemaHandler) -> Any:
            choices = [Annotated[surface_spec(t), Tag(t)] for t in surface_types()]
            union = functools.reduce(operator.or_, choices)
            return handler.generate_schema(Annotated[
                union, Discriminator(_type_tag, custom_error_type="dexkin_surface_type",
                                     custom_error_message="unknown surface type")])
