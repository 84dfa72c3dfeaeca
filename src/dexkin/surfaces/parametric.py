"""A surface from the user's own chart: a Python callable or symbolic expressions.

* :meth:`ParametricSurface.from_expressions` takes three expressions in ``u`` and ``v`` (SymPy
  objects, numbers or strings such as ``"u"``, ``"v"``, ``"0.1*u**2"``); SymPy differentiates
  them exactly and they are compiled with ``lambdify`` (needs the ``symbolic`` extra: ``pip
  install dexkin[symbolic]``).  Strings are parsed by a whitelist, never evaluated as Python:
  numbers, the chart variables, ``pi``, ``E``, ``+ - * / ** ^``, parentheses and the elementary
  functions of :data:`dexkin.surfaces._expressions.FUNCTIONS`, within bounds on length, nesting
  and the size of exact numbers (docs/security.md).
* ``ParametricSurface(func, ...)`` takes ``func(u, v) -> (x, y, z)`` written with NumPy.  dexkin
  differentiates it itself: first derivatives by the complex step (exact to rounding; ``func``
  must then accept complex arrays, i.e. use NumPy functions and no ``abs``), second derivatives by
  a fourth-order central difference of those.  If ``func`` rejects complex input it falls back to
  fourth-order real central differences (about 1e-10 for first and 1e-7 for second derivatives);
  ``differentiation`` says which was used.

The normal is ``c_u × c_v``: order the coordinates so that it points out of the body.
"""

from __future__ import annotations

import math
import numbers
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._validation import as_float_array, guard_numerics
from dexkin.exceptions import SurfaceDefinitionError
from dexkin.surfaces._checks import positive
from dexkin.surfaces._expressions import check_variable_names, parse_chart_expression
from dexkin.surfaces.base import ChartDomain, Derivatives, Surface
from dexkin.surfaces.registry import Param, scenario_surface

__all__ = ["ParametricSurface"]

F = NDArray[np.float64]
ChartFunc = Callable[[Any, Any], Any]

_COMPLEX_STEP = 1e-30
#: Step of the central differences of complex-step first derivatives (truncation ~ h⁴,
#: rounding ~ eps/h: both below 1e-11 for charts of unit scale).
_STEP_SECOND = 2e-3
#: Steps of the real fallback (first and second derivatives).
_STEP_REAL_FIRST = 1e-3
_STEP_REAL_SECOND = 5e-3
#: Largest integer (in bits) of a chart coefficient: float64's range.
_MAX_COEFFICIENT_BITS = 1023


def _stack3(val: Any, shape: tuple[int, ...]) -> NDArray[Any]:
    """Normalise a chart's value to an array of shape ``shape + (3,)``."""
    if isinstance(val, (tuple, list)):
        if len(val) != 3:
            raise SurfaceDefinitionError(f"the chart must return 3 coordinates; got {len(val)}")
        return np.stack([np.broadcast_to(np.asarray(c), shape) for c in val], axis=-1)
    arr = np.asarray(val)
    if arr.shape[-1:] != (3,):
        raise SurfaceDefinitionError(
            f"the chart must return (x, y, z) or an array of shape (..., 3); got shape {arr.shape}")
    return np.broadcast_to(arr, shape + (3,))


def _to_sympy(e: Any, variables: dict[str, Any]) -> Any:
    """One chart coordinate as a SymPy expression.

    Strings go through the whitelisted parser (:mod:`dexkin.surfaces._expressions`: never
    ``sympify``, which evaluates Python); real numbers become SymPy numbers; SymPy expressions
    are taken as they are.
    """
    import sympy as sp

    if isinstance(e, str):
        return parse_chart_expression(e, variables)
    if isinstance(e, numbers.Real) and not isinstance(e, bool):
        if not math.isfinite(float(e)):
            raise SurfaceDefinitionError(f"chart expression {e!r} is not a finite number")
        return sp.Integer(int(e)) if isinstance(e, numbers.Integral) else sp.Float(float(e))
    if isinstance(e, sp.Basic):
        if not isinstance(e, sp.Expr):
            raise SurfaceDefinitionError(
                f"chart coordinate {e!r} is not an expression (a {type(e).__name__})")
        return e
    raise SurfaceDefinitionError(
        f"chart expression must be a string, a real number or a SymPy expression; got a "
        f"{type(e).__name__}")


def _check_coefficients(exprs: Sequence[Any]) -> None:
    """Refuse numbers that lambdify would print as integers float64 cannot hold."""
    import sympy as sp

    for e in exprs:
        for n in e.atoms(sp.Rational):
            if max(abs(int(n.p)).bit_length(), int(n.q).bit_length()) > _MAX_COEFFICIENT_BITS:
                raise SurfaceDefinitionError(
                    f"chart expression {str(e)[:60]!r}: a coefficient has "
                    f"{max(abs(int(n.p)), int(n.q)).bit_length()} bits, beyond float64")
        for n in e.atoms(sp.Float):
            if not math.isfinite(float(n)):
                raise SurfaceDefinitionError(
                    f"chart expression {str(e)[:60]!r}: the number {n} is beyond float64")


def _central(f: Callable[[float], NDArray[Any]], h: float) -> NDArray[Any]:
    """Fourth-order central first difference of f at 0 with step h."""
    return (-f(2 * h) + 8 * f(h) - 8 * f(-h) + f(-2 * h)) / (12 * h)


@scenario_surface(
    "parametric", Param("expressions", "expression", size=3, items="expressions (x, y, z)"),
    Param("domain", "chart_domain", default={}), Param("length_scale", "positive", default=1.0),
    build=lambda expressions, domain, length_scale: ParametricSurface.from_expressions(
        expressions, domain, length_scale=length_scale),
    order=7, summary="Your chart: three expressions in u and v (needs SymPy).")
class ParametricSurface(Surface):
    """A surface given by the user's chart ``c(u, v)``.

    Args:
        func: ``func(u, v)`` returning ``(x, y, z)`` (or an array ``(..., 3)``) for arrays u, v.
        domain: the chart's domain (default: all of R²).
        length_scale: characteristic length (tolerances, curvature scale).
        name: shown in messages.
    """

    def __init__(self, func: ChartFunc, domain: ChartDomain | None = None, *,
                 length_scale: float = 1.0, name: str = "ParametricSurface") -> None:
        if not callable(func):
            raise SurfaceDefinitionError(f"func must be callable; got {type(func).__name__}")
        self.func = func
        self.domain = domain if domain is not None else ChartDomain()
        self._scale = positive(length_scale, "length_scale", name)
        self.name = name
        self._exact: Callable[[F, F], Derivatives] | None = None
        self.differentiation = "complex-step"
        self._complex_ok: bool | None = None
        #: The SymPy expressions of the chart, when built by :meth:`from_expressions`.
        self.expressions: tuple[Any, ...] | None = None

    @classmethod
    def from_expressions(cls, expressions: Sequence[Any], domain: ChartDomain | None = None, *,
                         symbols: tuple[str, str] = ("u", "v"), length_scale: float = 1.0,
                         name: str | None = None) -> ParametricSurface:
        """From three symbolic expressions in ``symbols``, differentiated exactly by SymPy.

        Strings are parsed by the whitelisted grammar of :mod:`dexkin.surfaces._expressions`
        (never evaluated as Python); numbers and SymPy expressions are taken as they are.

        Raises:
            SurfaceDefinitionError: when SymPy is missing, an expression does not parse or falls
                outside the grammar or its bounds, or it uses symbols other than ``symbols``.
        """
        try:
            import sympy as sp
        except ImportError:  # pragma: no cover - exercised only without the extra
            raise SurfaceDefinitionError(
                "symbolic charts need SymPy: pip install 'dexkin[symbolic]'") from None
        if len(expressions) != 3:
            raise SurfaceDefinitionError(
                f"need 3 expressions (x, y, z) in {symbols}; got {len(expressions)}")
        from sympy.core.function import AppliedUndef

        check_variable_names(tuple(symbols))  # type: ignore[arg-type]
        u, v = sp.symbols(symbols, real=True)
        exprs = [_to_sympy(e, {symbols[0]: u, symbols[1]: v}) for e in expressions]
        # Symbols the user made themselves (possibly with other assumptions) count by name.
        by_name = {s: {symbols[0]: u, symbols[1]: v}[s.name] for e in exprs
                   for s in e.free_symbols if s.name in symbols}
        exprs = [e.xreplace(by_name) for e in exprs]
        extra = set().union(*(e.free_symbols for e in exprs)) - {u, v}
        if extra:
            raise SurfaceDefinitionError(
                f"chart expressions may only use {symbols}; found {sorted(map(str, extra))}")
        undefined = set().union(*(e.atoms(AppliedUndef) for e in exprs))
        if undefined:
            raise SurfaceDefinitionError(
                f"chart expressions use undefined functions {sorted(map(str, undefined))}")
        complex_parts = [str(e) for e in exprs if e.is_real is False or e.has(sp.I)]
        if complex_parts:
            raise SurfaceDefinitionError(
                f"chart coordinates must be real; got {complex_parts}")
        _check_coefficients(exprs)
        X = sp.Matrix(exprs)
        parts = [X, X.diff(u), X.diff(v), X.diff(u, 2), X.diff(u).diff(v), X.diff(v, 2)]
        fns = [sp.lambdify((u, v), list(p), modules="numpy") for p in parts]
        label = name or f"ParametricSurface({', '.join(map(str, exprs))})"

        def chart(uu: Any, vv: Any) -> Any:
            return fns[0](uu, vv)

        surf = cls(chart, domain, length_scale=length_scale, name=label)

        def exact(uu: F, vv: F) -> Derivatives:
            return Derivatives(*(_stack3(f(uu, vv), uu.shape).astype(np.float64) for f in fns))

        surf._exact = exact
        surf.differentiation = "symbolic"
        surf.expressions = tuple(exprs)
        return surf

    @property
    def length_scale(self) -> float:
        """Characteristic length given at construction."""
        return self._scale

    def _eval(self, u: NDArray[Any], v: NDArray[Any]) -> NDArray[Any]:
        return _stack3(self.func(u, v), np.broadcast_shapes(np.shape(u), np.shape(v)))

    def _supports_complex(self, u: F, v: F) -> bool:
        if self._complex_ok is None:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("error")
                    u0, v0 = u.ravel()[:1], v.ravel()[:1]
                val_u = self._eval(u0 + 1j * _COMPLEX_STEP, v0)
                val_v = self._eval(u0, v0 + 1j * _COMPLEX_STEP)
                self._complex_ok = bool(
                    np.iscomplexobj(val_u) and np.iscomplexobj(val_v)
                    and np.any(val_u.imag != 0) and np.any(val_v.imag != 0))
            except Exception:  # any failure on complex input means: use real differences
                self._complex_ok = False
            if not self._complex_ok:
                self.differentiation = "finite-difference"
        return self._complex_ok

    @guard_numerics
    def derivatives(self, alpha: ArrayLike) -> Derivatives:
        """Chart and partials: symbolic, complex-step, or real differences (see module doc).

        Raises:
            ShapeError: ``alpha`` is not real finite numbers of shape ``(..., 2)``, or the chart
                overflows or gives NaN there.
        """
        al = as_float_array(alpha, (2,), "alpha")
        u, v = al[..., 0], al[..., 1]
        if self._exact is not None:
            return self._exact(u, v)
        c = self._eval(u, v).astype(np.float64)
        if self._supports_complex(u, v):
            hc = _COMPLEX_STEP

            def du(uu: F, vv: F) -> F:
                return np.asarray(self._eval(uu + 1j * hc, vv).imag / hc, dtype=np.float64)

            def dv(uu: F, vv: F) -> F:
                return np.asarray(self._eval(uu, vv + 1j * hc).imag / hc, dtype=np.float64)

            h = _STEP_SECOND
            c_u, c_v = du(u, v), dv(u, v)
            c_uu = _central(lambda s: du(u + s, v), h)
            c_uv = _central(lambda s: du(u, v + s), h)
            c_vv = _central(lambda s: dv(u, v + s), h)
        else:
            h1, h2 = _STEP_REAL_FIRST, _STEP_REAL_SECOND

            def f(uu: F, vv: F) -> F:
                return np.asarray(self._eval(uu, vv), dtype=np.float64)

            c_u = _central(lambda s: f(u + s, v), h1)
            c_v = _central(lambda s: f(u, v + s), h1)
            c_uu = _central(lambda s: _central(lambda t: f(u + s + t, v), h2), h2)
            c_uv = _central(lambda s: _central(lambda t: f(u + s, v + t), h2), h2)
            c_vv = _central(lambda s: _central(lambda t: f(u, v + s + t), h2), h2)
        return Derivatives(c, c_u, c_v, c_uu, c_uv, c_vv)

    def __repr__(self) -> str:
        return self.name
