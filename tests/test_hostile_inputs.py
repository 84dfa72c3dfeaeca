"""Hostile inputs to every public function: a dexkin error, or finite real numbers, right shapes.

Issue 13, item 11.  A table of valid example calls (:func:`_cases`) covers the public functions
and classes of every subpackage's ``__all__`` (:func:`test_every_public_name_is_covered` keeps it
complete).  Each call is repeated with every numeric argument replaced in turn by a hostile
variant (:func:`_variants`): complex, NaN, ±inf, the value scaled by 1e300, the last axis one
longer, an empty batch ``(0, ...)``, an object array, a string and None.  Every call must either

* succeed with finite real outputs (non-finite only where the valid call's output has them) of
  the valid call's shapes — for an empty batch, the shapes of a batch of two with the batch axis
  0 (and a batch of two must work wherever the empty batch does) — or
* raise a :class:`~dexkin.exceptions.DexkinError` (a ``ValueError`` too for dtype problems:
  complex, object, strings),

never a foreign exception (NumPy, SciPy, a bare TypeError), a warning, a hang (each call runs
under a ``TIME_LIMIT`` alarm; a call stuck in C code is stopped by faulthandler) or a crash.
Object arguments (surfaces, grasps, fingers) are kept valid: only numbers, arrays and the
strings that select options are mutated.

The ``fast`` calls use the NumPy backend (the Numba kernel compiles for minutes on first use).
"""

from __future__ import annotations

import dataclasses
import faulthandler
import functools
import importlib
import importlib.util
import inspect
import signal
import typing
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest

from dexkin.exceptions import DexkinError

#: Seconds a single call may take (a Python-level alarm).
TIME_LIMIT = 10.0
#: Seconds after which a call stuck in C code (where the alarm cannot interrupt it) ends the
#: process with a traceback.
HANG_LIMIT = 60.0

SUBPACKAGES = ("lie", "surfaces", "contact", "fingers", "grasp", "analysis", "stability",
               "compliance", "trajectory", "fast")

#: Variants whose refusal must also be a ValueError (the value's dtype is wrong).
DTYPE_VARIANTS = ("complex", "object", "string")


class _Timeout(BaseException):
    """Raised by the alarm (a BaseException, so that no ``except Exception`` swallows it)."""


@dataclass
class Case:
    """One valid call: ``fn(*args, **kwargs)``.

    Attributes:
        name: ``subpackage.function`` (or ``subpackage.Class.method``); the part before the
            first dot names the subpackage, the next part the public name it covers.
        mutate: positions (int) and keyword names of the arguments to mutate; default every
            numeric argument (arrays, lists of numbers, floats, ints).
        resizable: arguments whose last axis may change length (matrices of any size).
        unbatched: arguments that take no batch axes (their empty batch must be refused or
            accepted as such; no batch-of-two comparison).
        nonfinite_ok: infinite outputs are legitimate (bounds of a domain); complex and object
            outputs are still refused.
        free_shapes: arguments whose value sets the output shapes (rank tolerances: the sizes
            of bases).
        predicate: the function answers a question (True/False) about its arguments rather
            than refusing them: any finite output is fine.
    """

    name: str
    fn: Callable[..., Any]
    args: tuple[Any, ...]
    kwargs: dict[str, Any] = field(default_factory=dict)
    mutate: tuple[int | str, ...] | None = None
    resizable: tuple[int | str, ...] = ()
    unbatched: tuple[int | str, ...] = ()
    nonfinite_ok: bool = False
    free_shapes: tuple[int | str, ...] = ()
    predicate: bool = False


def C(name: str, fn: Callable[..., Any], *args: Any, mutate: tuple[int | str, ...] | None = None,
      resizable: tuple[int | str, ...] = (), unbatched: tuple[int | str, ...] = (),
      nonfinite_ok: bool = False, free_shapes: tuple[int | str, ...] = (),
      predicate: bool = False, **kwargs: Any) -> Case:
    """Shorthand for :class:`Case`."""
    return Case(name, fn, args, kwargs, mutate, resizable, unbatched, nonfinite_ok, free_shapes,
                predicate)


# ---------------------------------------------------------------------------------- variants


def _is_numeric(x: Any) -> bool:
    if isinstance(x, bool) or x is None or isinstance(x, str):
        return False
    if isinstance(x, (int, float, np.integer, np.floating)):
        return True
    if isinstance(x, np.ndarray):
        return x.dtype.kind in "biuf"
    if isinstance(x, (list, tuple)) and x:
        try:
            a = np.asarray(x)
        except (ValueError, TypeError):
            return False
        return a.dtype.kind in "iuf"
    return False


def _variants(x: Any, rng: np.random.Generator) -> Iterator[tuple[str, Any]]:
    """Hostile versions of a valid value ``x`` (numeric, or an option string)."""
    if isinstance(x, str):
        yield "none", None
        yield "number", 1.5
        yield "unknown", "no-such-option"
        return
    if not _is_numeric(x):
        yield "none", None
        yield "string", "abc"
        return
    a = np.asarray(x, dtype=np.float64)
    yield "complex", a + 0.5j
    if a.size:
        k = int(rng.integers(a.size))
        for label, bad in (("nan", np.nan), ("inf", np.inf), ("-inf", -np.inf)):
            b = a.copy()
            b.flat[k] = bad
            yield label, b
    yield "huge", a * 1e300 if np.any(a != 0) else a + 1e300
    yield "object", a.astype(object)
    yield "string", "abc" if a.ndim == 0 else np.full(a.shape, "x")
    yield "none", None
    if a.ndim >= 1:
        yield "shape", np.concatenate([a, np.ones(a.shape[:-1] + (1,))], axis=-1)
    yield "empty", np.zeros((0,) + a.shape)
    yield "batch2", np.stack([a, a])


# ---------------------------------------------------------------------------------- checking


def _leaves(x: Any, path: str = "", depth: int = 0, seen: set[int] | None = None
            ) -> Iterator[tuple[str, Any]]:
    """Numeric leaves of an output (arrays, numbers), by path, through containers and the
    attributes of dexkin objects."""
    seen = set() if seen is None else seen
    if isinstance(x, (np.ndarray, np.generic, int, float, complex)) and not isinstance(x, bool):
        yield path, x
        return
    if x is None or isinstance(x, (str, bytes, bool)) or depth > 4 or id(x) in seen:
        return
    seen.add(id(x))
    if isinstance(x, (tuple, list)):
        for i, v in enumerate(x):
            yield from _leaves(v, f"{path}[{i}]", depth + 1, seen)
    elif isinstance(x, dict):
        for k, v in x.items():
            yield from _leaves(v, f"{path}[{k!r}]", depth + 1, seen)
    elif type(x).__module__.startswith("dexkin") and hasattr(x, "__dict__"):
        for k, v in vars(x).items():
            if not k.startswith("_") and not callable(v):
                yield from _leaves(v, f"{path}.{k}", depth + 1, seen)


def _problems(out: Any, ref: dict[str, Any] | None) -> list[str]:
    """Complex, object or non-finite leaves (non-finite only where ``ref``'s are finite; none
    when ``ref`` is None)."""
    bad = []
    for path, v in _leaves(out):
        a = np.asarray(v)
        if a.dtype.kind == "c":
            bad.append(f"complex output at {path or 'result'}")
        elif a.dtype.kind == "O":
            bad.append(f"object array output at {path or 'result'}")
        elif a.dtype.kind == "f" and ref is not None and not np.all(np.isfinite(a)):
            r = None if ref is None else ref.get(path)
            if r is None or np.all(np.isfinite(np.asarray(r))):
                bad.append(f"non-finite output at {path or 'result'}: {np.ravel(a)[:4]}")
    return bad


def _shapes(out: Any) -> dict[str, tuple[int, ...]]:
    return {p: np.shape(v) for p, v in _leaves(out)}


def _empty_shape(ref: tuple[int, ...], two: tuple[int, ...]) -> tuple[int, ...] | None:
    """The shape an empty batch should give, from the unbatched and batch-of-two shapes."""
    if two == ref:
        return ref
    for i in range(len(ref) + 1):
        if two == ref[:i] + (2,) + ref[i:]:
            return ref[:i] + (0,) + ref[i:]
    return None


def _call(fn: Callable[..., Any], args: tuple[Any, ...], kwargs: dict[str, Any]) -> Any:
    """Call under the time limits, with warnings as errors."""
    def alarm(signum: int, frame: object) -> None:
        raise _Timeout

    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, TIME_LIMIT)
    faulthandler.dump_traceback_later(HANG_LIMIT, exit=True)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            return fn(*args, **kwargs)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        faulthandler.cancel_dump_traceback_later()
        signal.signal(signal.SIGALRM, old)


def _outcome(fn: Callable[..., Any], args: tuple[Any, ...], kwargs: dict[str, Any]
             ) -> tuple[str, Any]:
    """("ok", output) | ("dexkin", error) | ("foreign", description)."""
    try:
        return "ok", _call(fn, args, kwargs)
    except _Timeout:
        return "foreign", f"no answer within {TIME_LIMIT:g} s"
    except DexkinError as exc:
        return "dexkin", exc
    except Exception as exc:
        return "foreign", f"{type(exc).__module__}.{type(exc).__name__}: {str(exc)[:160]}"


def _check_case(case: Case, rng: np.random.Generator) -> list[str]:
    """Every hostile variant of one case; the failures, described."""
    kind, ref_out = _outcome(case.fn, case.args, case.kwargs)
    if kind != "ok":
        return [f"{case.name}: the valid example call fails: {ref_out!r}"]
    ref_leaves = dict(_leaves(ref_out))
    ref_shapes = _shapes(ref_out)
    keys: list[int | str] = list(case.mutate) if case.mutate is not None else (
        [i for i, a in enumerate(case.args) if _is_numeric(a)]
        + [k for k, v in case.kwargs.items() if _is_numeric(v)])
    failures = []
    for key in keys:
        value = case.args[key] if isinstance(key, int) else case.kwargs[key]
        numeric = _is_numeric(value)
        results: dict[str, tuple[str, Any]] = {}
        for label, bad in _variants(value, rng):
            args, kwargs = list(case.args), dict(case.kwargs)
            if isinstance(key, int):
                args[key] = bad
            else:
                kwargs[key] = bad
            kind, out = _outcome(case.fn, tuple(args), kwargs)
            results[label] = (kind, out)
            where = f"{case.name} [{key!r} {label}]"
            if kind == "foreign":
                failures.append(f"{where}: {out}")
            elif kind == "dexkin":
                if label in DTYPE_VARIANTS and numeric and not isinstance(out, ValueError):
                    failures.append(f"{where}: {type(out).__name__} is not a ValueError")
            else:
                failures.extend(f"{where}: {p}" for p in _problems(
                    out, None if case.nonfinite_ok else ref_leaves))
                if label in ("empty", "batch2", "shape", "none") or case.predicate:
                    continue
                if label in DTYPE_VARIANTS:
                    failures.append(f"{where}: accepted")
                if key in case.free_shapes:
                    continue
                got = _shapes(out)
                diff = [p for p, s in ref_shapes.items() if p in got and got[p] != s]
                if diff:
                    failures.append(f"{where}: output shape {got[diff[0]]} at {diff[0] or 'result'}"
                                    f" instead of {ref_shapes[diff[0]]}")
        # The shape and batch variants, judged together.
        if "shape" in results and results["shape"][0] == "ok" and key not in case.resizable \
                and not case.predicate:
            failures.append(f"{case.name} [{key!r} shape]: a last axis one too long is accepted")
        if "empty" in results and key not in case.unbatched:
            two_kind, two = results["batch2"]
            e_kind, empty = results["empty"]
            if two_kind == "ok" and e_kind == "dexkin":
                failures.append(f"{case.name} [{key!r} empty]: an empty batch is refused "
                                f"({type(empty).__name__}: {str(empty)[:100]}) though a batch "
                                "of two works")
            elif two_kind == "ok" and e_kind == "ok":
                two_shapes, got = _shapes(two), _shapes(empty)
                for p, s in ref_shapes.items():
                    want = _empty_shape(s, two_shapes.get(p, s))
                    if want is not None and p in got and got[p] != want:
                        failures.append(f"{case.name} [{key!r} empty]: output shape {got[p]} at "
                                        f"{p or 'result'} instead of {want}")
                        break
    return failures


# ---------------------------------------------------------------------------------- the table


@functools.cache
def _cases(sub: str) -> list[Case]:
    """The valid example calls of one subpackage (built once per test session)."""
    return _BUILDERS[sub]()


def _lie_cases() -> list[Case]:
    from dexkin.lie import SE3, SO3, se3, so3

    w = np.array([0.1, -0.2, 0.3])
    R = so3.exp(w)
    q = so3.as_quaternion(R)
    p = np.array([0.3, -0.1, 0.2])
    xi = np.array([0.1, 0.2, -0.3, 0.4, -0.1, 0.2])
    g = se3.exp(xi)
    g2 = se3.exp(0.5 * xi[::-1])
    gdot = g @ se3.hat(xi)
    cases = [C(f"lie.so3.{f}", getattr(so3, f), w) for f in
             ("hat", "exp", "left_jacobian", "left_jacobian_inverse")]
    cases += [
        C("lie.so3.vee", so3.vee, so3.hat(w)), C("lie.so3.log", so3.log, R),
        C("lie.so3.check_rotation", so3.check_rotation, R, tol=1e-9),
        C("lie.so3.from_quaternion", so3.from_quaternion, q, tol=1e-9),
        C("lie.so3.as_quaternion", so3.as_quaternion, R),
        C("lie.se3.ad", se3.ad, xi), C("lie.se3.adjoint", se3.adjoint, g),
        C("lie.se3.body_velocity", se3.body_velocity, g, gdot),
        C("lie.se3.spatial_velocity", se3.spatial_velocity, g, gdot),
        C("lie.se3.check_transform", se3.check_transform, g, tol=1e-9),
        C("lie.se3.compose", se3.compose, g, g2), C("lie.se3.exp", se3.exp, xi),
        C("lie.se3.from_rotation_translation", se3.from_rotation_translation, R, p),
        C("lie.se3.hat", se3.hat, xi), C("lie.se3.vee", se3.vee, se3.hat(xi)),
        C("lie.se3.inverse", se3.inverse, g), C("lie.se3.log", se3.log, g),
        C("lie.se3.rotation", se3.rotation, g), C("lie.se3.translation", se3.translation, g),
        C("lie.se3.transform_points", se3.transform_points, g, p),
        C("lie.SO3", SO3, R), C("lie.SO3.from_matrix", SO3.from_matrix, R),
        C("lie.SO3.exp", SO3.exp, w), C("lie.SO3.from_quaternion", SO3.from_quaternion, q),
        C("lie.SO3.identity", SO3.identity, (2,)),
        C("lie.SO3.__matmul__", lambda v: SO3(R) @ v, p),
        C("lie.SO3.log", lambda m: SO3(m).log(), R),
        C("lie.SO3.as_quaternion", lambda m: SO3(m).as_quaternion(), R),
        C("lie.SE3", SE3, g), C("lie.SE3.from_matrix", SE3.from_matrix, g),
        C("lie.SE3.from_rotation_translation", SE3.from_rotation_translation, R, p),
        C("lie.SE3.from_quaternion_translation", SE3.from_quaternion_translation, q, p),
        C("lie.SE3.exp", SE3.exp, xi), C("lie.SE3.identity", SE3.identity, (2,)),
        C("lie.SE3.__matmul__", lambda v: SE3(g) @ v, p),
        C("lie.SE3.log", lambda m: SE3(m).log(), g),
        C("lie.SE3.adjoint", lambda m: SE3(m).adjoint(), g),
        C("lie.SE3.as_quaternion_translation", lambda m: SE3(m).as_quaternion_translation(), g),
    ]
    return cases


def _surfaces() -> dict[str, Any]:
    from dexkin.lie import so3
    from dexkin.surfaces import (
        Cylinder,
        Ellipsoid,
        ParametricSurface,
        Plane,
        RotatedChart,
        Sphere,
        Spheroid,
        Torus,
        TransformedSurface,
    )

    R = so3.exp([0.3, -0.2, 0.5])
    return {
        "Sphere": Sphere(1.0), "Ellipsoid": Ellipsoid(1.0, 0.8, 0.6),
        "Spheroid": Spheroid(1.0, 0.6), "Cylinder": Cylinder(0.3, 2.0), "Plane": Plane(),
        "Torus": Torus(0.5, 0.2),
        "ParametricSurface": ParametricSurface(
            lambda u, v: (u + 0.3 * v, v, -0.4 * u**2 - 0.3 * v**2), name="cap"),
        "ParametricSurface.from_expressions": ParametricSurface.from_expressions(
            ["u - 0.2*v", "v + 0.1*u", "-0.5*u**2 - 0.35*v**2"]),
        "TransformedSurface": TransformedSurface(Ellipsoid(1.0, 0.8, 0.6), R, [0.1, 0.2, 0.3]),
        "RotatedChart": RotatedChart(Sphere(1.0), R),
        "MeshSurface": _mesh_ball(),
    }


def _mesh_ball() -> Any:
    """A MeshSurface of an icosphere (1280 faces; the mesh made without trimesh)."""
    from dexkin.surfaces import MeshSurface

    V, F = _icosphere()
    return MeshSurface(V, F)


def _icosphere(levels: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """The unit icosphere subdivided ``levels`` times: vertices (V, 3), faces (F, 3)."""
    t = (1.0 + 5.0**0.5) / 2.0
    V = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t),
         (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    F = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    verts = [np.array(v, dtype=float) / np.linalg.norm(v) for v in V]
    mid: dict[tuple[int, int], int] = {}  # edge → its midpoint's index (edges of every level)

    def middle(a: int, b: int) -> int:
        key = (min(a, b), max(a, b))
        if key not in mid:
            m = verts[a] + verts[b]
            verts.append(m / np.linalg.norm(m))
            mid[key] = len(verts) - 1
        return mid[key]

    for _ in range(levels):
        F = [f for a, b, c in F for f in ((a, middle(a, b), middle(c, a)),
                                          (b, middle(b, c), middle(a, b)),
                                          (c, middle(c, a), middle(b, c)),
                                          (middle(a, b), middle(b, c), middle(c, a)))]
    return np.array(verts), np.array(F, dtype=np.int64)


def _surface_cases() -> list[Case]:
    from dexkin.lie import se3, so3
    from dexkin.surfaces import (
        ChartDomain,
        Cylinder,
        Ellipsoid,
        MeshSurface,
        ParametricSurface,
        Plane,
        RotatedChart,
        Sphere,
        Spheroid,
        Torus,
        TransformedSurface,
    )

    alpha = np.array([0.3, 0.4])
    R = so3.exp([0.1, 0.2, 0.3])
    pose = se3.exp([0.1, 0.0, 0.2, 0.3, -0.1, 0.2])
    dom = ChartDomain((-1.0, 1.0), (-2.0, 2.0), v_periodic=True)
    cases = [
        C("surfaces.Sphere", Sphere, 1.0), C("surfaces.Ellipsoid", Ellipsoid, 1.0, 0.8, 0.6),
        C("surfaces.Spheroid", Spheroid, 1.0, 0.6),
        C("surfaces.Cylinder", Cylinder, 0.3, 2.0, nonfinite_ok=True),
        C("surfaces.Plane", Plane, 2.0), C("surfaces.Torus", Torus, 0.5, 0.2),
        C("surfaces.ParametricSurface", ParametricSurface, lambda u, v: (u, v, u * v),
          length_scale=1.0),
        C("surfaces.ParametricSurface.from_expressions", ParametricSurface.from_expressions,
          ["u", "v", "u*v"], length_scale=1.0),
        C("surfaces.TransformedSurface", TransformedSurface, Sphere(1.0), R, [0.1, 0.2, 0.3]),
        C("surfaces.RotatedChart", RotatedChart, Sphere(1.0), R),
        C("surfaces.MeshSurface", MeshSurface, *_icosphere(2), unbatched=(0, 1),
          resizable=()),
        C("surfaces.ChartDomain", ChartDomain, (-1.0, 1.0), (-2.0, 2.0), margin=1e-6,
          nonfinite_ok=True),
        C("surfaces.ChartDomain#periodic", ChartDomain, (-1.0, 1.0), (-2.0, 2.0), True,
          mutate=(0, 2)),
        C("surfaces.ChartDomain.wrap", dom.wrap, alpha),
        C("surfaces.ChartDomain.clamp", dom.clamp, alpha),
        C("surfaces.ChartDomain.violation", dom.violation, alpha),
        C("surfaces.Derivatives", lambda a: Sphere(1.0).derivatives(a), alpha),
        C("surfaces.SurfaceGeometry", lambda a: Sphere(1.0).geometry(a), alpha),
        C("surfaces.Surface.rotated", lambda r: Sphere(1.0).rotated(r), R),
        C("surfaces.Surface.transformed", lambda g: Sphere(1.0).transformed(g), pose),
    ]
    for name, s in _surfaces().items():
        p = s.point(alpha) + 0.05 * s.normal(alpha)
        cases += [C(f"surfaces.{name}.{m}", getattr(s, m), alpha) for m in
                  ("derivatives", "check_alpha", "point", "geometry", "frame", "normal", "metric",
                   "curvature", "torsion", "contact_frame_pose")]
        cases += [C(f"surfaces.{name}.project", s.project, p),
                  C(f"surfaces.{name}.initial_alpha", s.initial_alpha, p)]
        if isinstance(s, Ellipsoid):
            cases.append(C(f"surfaces.{name}.angles", s.angles, p))
    return cases


def _pairs() -> list[tuple[Any, np.ndarray]]:
    from dexkin.contact import ContactPair
    from dexkin.surfaces import Ellipsoid, Sphere, Torus

    return [(ContactPair(Sphere(1.0), Sphere(0.2)), np.array([0.2, 2.0, -0.3, 0.4, -1.1])),
            (ContactPair(Ellipsoid(1.0, 0.8, 0.6), Torus(0.5, 0.2)),
             np.array([0.3, 0.4, 0.2, -0.5, 0.7]))]


def _contact_cases() -> list[Case]:
    from dexkin import contact as ct
    from dexkin.surfaces import Sphere

    psi = 0.7
    cases = [
        C("contact.R_psi", ct.R_psi, psi), C("contact.rotation_cf_co", ct.rotation_cf_co, psi),
        C("contact.pose_cf_co", ct.pose_cf_co, psi),
        C("contact.psi_from_rotation", ct.psi_from_rotation, ct.rotation_cf_co(psi)),
        C("contact.split_eta", ct.split_eta, np.array([0.1, 0.2, 0.3, 0.4, 0.5])),
        C("contact.EtaParts", lambda e: ct.split_eta(e).psi, np.array([0.1, 0.2, 0.3, 0.4, 0.5])),
        C("contact.join_eta", ct.join_eta, [0.1, 0.2], [0.3, 0.4], psi),
        C("contact.get_contact_model", ct.get_contact_model, "rolling"),
        C("contact.register_contact_model", ct.register_contact_model, ct.Rolling(),
          replace=True, mutate=(0,)),
        C("contact.VelocityConstraintModel", ct.VelocityConstraintModel, "mine", ("vx", "wz"),
          mutate=(0, 1)),
        C("contact.ContactModel.from_free_velocities", ct.ContactModel.from_free_velocities,
          "mine", ("vx", "wz"), mutate=(1,)),
        C("contact.ContactPair", ct.ContactPair, Sphere(1.0), Sphere(0.2), mutate=(0, 1)),
        C("contact.Sliding", lambda: ct.Sliding().constraint_matrix()),
        C("contact.CONTACT_MODELS", lambda name: ct.CONTACT_MODELS[name].dim, "rolling",
          mutate=()),
    ]
    for i, (pair, eta) in enumerate(_pairs()):
        gfo = pair.g_fo(eta)
        V = np.array([0.1, -0.2, 0.0, 0.3, 0.1, -0.2])
        eta_dot = np.array([0.1, 0.2, -0.1, 0.3, 0.2])
        cases += [
            C(f"contact.ContactPair.geometry#{i}", pair.geometry, eta),
            C(f"contact.ContactGeometry#{i}", lambda e, pair=pair: pair.geometry(e).g_fo, eta),
            C(f"contact.ContactPair.g_fo#{i}", pair.g_fo, eta),
            C(f"contact.ContactPair.jacobian#{i}", pair.jacobian, eta),
            C(f"contact.contact_jacobian#{i}", ct.contact_jacobian, pair, eta),
            C(f"contact.relative_velocity_matrix#{i}", ct.relative_velocity_matrix, pair, eta),
            C(f"contact.relative_velocity#{i}", ct.relative_velocity, pair, eta, eta_dot),
            C(f"contact.montana_matrix#{i}", ct.montana_matrix, pair, eta, singular_tol=1e-10),
            C(f"contact.montana#{i}", ct.montana, pair, eta, V),
            C(f"contact.MontanaSolution#{i}", lambda e, v, pair=pair: ct.montana(pair, e, v).det,
              eta, V),
            C(f"contact.contact_velocity#{i}", ct.contact_velocity, pair, eta, V),
            C(f"contact.locate_contact#{i}", ct.locate_contact, pair, gfo, initial=eta,
              tol=1e-12, maxiter=50),
            C(f"contact.ContactLocation#{i}", lambda g, pair=pair: ct.locate_contact(pair, g).eta,
              gfo),
            C(f"contact.check_consistency#{i}", ct.check_consistency, pair, eta, gfo, tol=1e-8),
            C(f"contact.ConsistencyCheck#{i}", lambda e, g, pair=pair:
              ct.check_consistency(pair, e, g).consistent, eta, gfo),
            C(f"contact.rechart#{i}", ct.rechart, pair, eta, pair),
            C(f"contact.integrate_contact#{i}", ct.integrate_contact, pair, "rolling", eta,
              [0.1, -0.1, 0.2], 0.1, 3, mutate=(1, 2, 3, 4, 5)),
            C(f"contact.ContactPath#{i}", lambda e, pair=pair: ct.integrate_contact(
                pair, "pure_rolling", e, [0.1, 0.0], 0.1, 2).eta, eta),
        ]
        for model in (ct.PureRolling(), ct.Rolling(), ct.Sliding(), ct.GeneralContact(),
                      ct.FixedContact(), ct.SoftFinger(), ct.PointWithFriction(),
                      ct.Frictionless(), ct.VelocityConstraintModel("wxwy", ("wx", "wy"))):
            nm = type(model).__name__
            cases += [C(f"contact.{nm}.jacobian#{i}", model.jacobian, pair, eta),
                      C(f"contact.{nm}.eta_dot#{i}", model.eta_dot, pair, eta,
                        np.full(model.dim, 0.1))]
    return cases


def _chain() -> Any:
    from helpers import six_joint_finger

    return six_joint_finger("arm", -0.2)


def _finger_cases() -> list[Case]:
    from dexkin import fingers as fg
    from dexkin.lie import se3

    chain = _chain()
    free = fg.FreeFinger("tip")
    th = np.array([0.1, -0.2, 0.05, 0.3, 0.2, -0.1])
    td = np.array([0.2, 0.1, -0.1, 0.3, -0.2, 0.1])
    pose = se3.exp([0.1, 0.0, 0.2, 0.3, -0.1, 0.2])
    target = chain.forward_kinematics(th)
    rows = np.array([[0.1, 0.0, 0.2, 0.3], [0.0, 0.5, 0.1, -0.2]])
    hand = fg.shipped_hand_path("three_finger")
    cases = [
        C("fingers.Joint", fg.Joint, "revolute", np.array([0.0, 0.0, 1.0]),
          np.array([0.1, 0.0, 0.0]), (-1.0, 1.0), mutate=(0, 1, 2, 3), unbatched=(1, 2, 3),
          nonfinite_ok=True),
        C("fingers.Joint.revolute", fg.Joint.revolute, [0.0, 1.0, 0.0], [0.0, 0.0, 0.1],
          limits=(-1.0, 1.0), unbatched=(0, 1, "limits"), nonfinite_ok=True),
        C("fingers.Joint.prismatic", fg.Joint.prismatic, [1.0, 0.0, 0.0], limits=(0.0, 0.1),
          unbatched=(0, "limits"), nonfinite_ok=True),
        C("fingers.SerialChain", fg.SerialChain, list(chain.joints), chain.tip, chain.base,
          unbatched=(1, 2)),
        C("fingers.SerialChain.from_dh", fg.SerialChain.from_dh, rows, convention="standard",
          base=pose, tip=pose, unbatched=(0, "base", "tip")),
        C("fingers.SerialChain.link_frame_at_zero", chain.link_frame_at_zero, 3, unbatched=(0,)),
        C("fingers.FreeFinger", fg.FreeFinger, "tip", mutate=(0,)),
        C("fingers.dh_transform", fg.dh_transform, 0.1, 0.2, 0.3, 0.4, convention="modified"),
        C("fingers.dh_joints", fg.dh_joints, rows, unbatched=(0,)),
        C("fingers.pose_error", fg.pose_error, pose, target),
        C("fingers.inverse_kinematics", fg.inverse_kinematics, chain, target, theta0=th + 0.05,
          weights=np.ones(6), tol=1e-10, maxiter=100, unbatched=("weights",)),
        C("fingers.IKResult", lambda t: fg.inverse_kinematics(chain, t).theta, target),
        C("fingers.solve_ik", fg.solve_ik, chain, target, theta0=th + 0.05, tol=1e-10,
          maxiter=100),
        C("fingers.shipped_hand_path", fg.shipped_hand_path, "three_finger"),
        C("fingers.load_urdf", fg.load_urdf, str(hand), mutate=(0,)),
        C("fingers.UrdfModel", lambda s: fg.load_urdf(s).link_pose("palm"), str(hand),
          mutate=()),
    ]
    for nm, f, cfg in (("SerialChain", chain, th), ("FreeFinger", free, pose),
                       ("Finger", chain, th)):
        cases += [
            C(f"fingers.{nm}.forward_kinematics", f.forward_kinematics, cfg),
            C(f"fingers.{nm}.body_jacobian", f.body_jacobian, cfg),
            C(f"fingers.{nm}.pose_and_jacobian", f.pose_and_jacobian, cfg),
            C(f"fingers.{nm}.spatial_jacobian", f.spatial_jacobian, cfg),
            C(f"fingers.{nm}.body_velocity", f.body_velocity, cfg, td),
            C(f"fingers.{nm}.integrate", f.integrate, cfg, td, 0.1),
            C(f"fingers.{nm}.within_limits", f.within_limits, cfg, tol=0.0),
            C(f"fingers.{nm}.check_limits", f.check_limits, cfg, tol=0.0),
        ]
    cases.append(C("fingers.SerialChain.clip_to_limits", chain.clip_to_limits, th))
    return cases


def _urdf_cases() -> list[Case]:
    from dexkin import fingers as fg
    from dexkin.lie import se3

    hand = fg.shipped_hand_path("three_finger")
    model = fg.load_urdf(hand)
    tips = {"f1": "f1_tip", "f2": "f2_tip", "f3": "f3_tip"}
    fingers = fg.hand_from_urdf(model, "palm", tips)
    f = fingers[0]
    th = np.full(f.dof, 0.1)
    pose = se3.exp([0.1, 0.0, 0.2, 0.3, -0.1, 0.2])
    return [
        C("fingers.hand_from_urdf", fg.hand_from_urdf, model, "palm", tips, base=pose,
          unbatched=("base",)),
        C("fingers.finger_from_urdf", fg.finger_from_urdf, model, "palm", "f1_tip", base=pose,
          tip_offset=pose, unbatched=("base", "tip_offset")),
        C("fingers.UrdfFinger", lambda t: f.forward_kinematics(t), th),
        C("fingers.UrdfFinger.urdf_configuration", f.urdf_configuration, th),
        C("fingers.FingerSurface", lambda: f.collision_surface()),
        C("fingers.UrdfCollision", lambda: model.collisions("f1_tip")),
    ]


def _mjcf_cases() -> list[Case]:
    import importlib.util

    if importlib.util.find_spec("mujoco") is None:
        return []  # MuJoCo is a test extra; the names are then listed in NOT_CALLED
    from dexkin import fingers as fg
    from dexkin.lie import se3

    hand = fg.shipped_hand_path("three_finger")  # MuJoCo compiles URDF files too
    model = fg.load_mjcf(hand)
    tips = {"f1": "f1_tip", "f2": "f2_tip", "f3": "f3_tip"}
    f = fg.hand_from_mjcf(model, "palm", tips)[0]
    th = np.full(f.dof, 0.1)
    pose = se3.exp([0.1, 0.0, 0.2, 0.3, -0.1, 0.2])
    return [
        C("fingers.hand_from_mjcf", fg.hand_from_mjcf, model, "palm", tips, base=pose,
          unbatched=("base",)),
        C("fingers.finger_from_mjcf", fg.finger_from_mjcf, model, "palm", "f1_tip", base=pose,
          tip_offset=pose, unbatched=("base", "tip_offset")),
        C("fingers.load_mjcf", fg.load_mjcf, str(hand), mutate=(0,)),
        C("fingers.MjcfModel", lambda s: fg.load_mjcf(s).body_offset(1), str(hand), mutate=()),
        C("fingers.MjcfFinger", lambda t: f.forward_kinematics(t), th),
        C("fingers.MjcfFinger.full_configuration", f.full_configuration, th),
        C("fingers.MjcfFinger.theta_from_qpos", f.theta_from_qpos, np.zeros(model.model.nq)),
        C("fingers.MjcfFinger.body_pose", f.body_pose, th, "f1_distal", mutate=(0,)),
        C("fingers.MjcfFinger.body_jacobian_of", f.body_jacobian_of, th, "f1_distal",
          mutate=(0,)),
    ]


def _grasps() -> dict[str, tuple[Any, Any]]:
    from helpers import articulated_grasp, section3_grasp, three_joint_hand

    g, g_po, eta = articulated_grasp()
    return {"section3": section3_grasp(), "articulated": (g, g.state(g_po, eta=eta)),
            "three_joint": three_joint_hand()}


def _grasp_cases() -> list[Case]:
    from dexkin import grasp as gr
    from dexkin.fingers import FreeFinger
    from dexkin.surfaces import Sphere

    cases = [
        C("grasp.Friction", gr.Friction, 0.5, 0.01),
        C("grasp.frame_from_normal", gr.frame_from_normal, [0.1, 0.2, 0.3], [0.0, 0.6, 0.8]),
        C("grasp.PointContact", gr.PointContact, "tip", "rolling",
          [0.1, 0.0, 0.0], [0.0, 0.0, 1.0], mutate=(1, 2, 3), unbatched=(2, 3)),
        C("grasp.SurfaceContact.surface_pose", lambda g: gr.SurfaceContact(
            "tip", "rolling", surface=Sphere(0.2), surface_pose=g), np.eye(4)),
        C("grasp.GraspContact.frame_in_link",
          gr.SurfaceContact("tip", "rolling", surface=Sphere(0.2)).frame_in_link, [0.1, 0.2]),
        C("grasp.Grasp", gr.Grasp, [FreeFinger("tip")],
          [gr.SurfaceContact("tip", "rolling", surface=Sphere(0.2))], Sphere(1.0), np.eye(4),
          unbatched=(3,)),
    ]
    for nm, (g, st) in _grasps().items():
        kin = g.kinematics(st)
        configs = list(st.finger_configs)
        cases += [
            C(f"grasp.GraspLayout#{nm}", lambda g=g: gr.GraspLayout.from_grasp(g).n_max),
            C(f"grasp.Grasp.state#{nm}", g.state, st.object_pose, configs, st.eta,
              closure_tol=1e-6, mutate=(0, 2, "closure_tol")),
            C(f"grasp.GraspState#{nm}", lambda gp, e, g=g, configs=configs:
              g.closure_residual(gr.GraspState(gp, tuple(configs), e)), st.object_pose, st.eta),
            C(f"grasp.Grasp.closure_residual#{nm}", g.closure_residual, st, mutate=()),
            C(f"grasp.GraspKinematics#{nm}", lambda e, g=g, st=st: g.kinematics(
                gr.GraspState(st.object_pose, st.finger_configs, e)).J_h, st.eta),
            C(f"grasp.GraspKinematics.J_c#{nm}", kin.J_c, 0, unbatched=(0,)),
            C(f"grasp.GraspKinematics.J_gc#{nm}", kin.J_gc, 0, unbatched=(0,)),
            C(f"grasp.GraspKinematics.extended_jacobian#{nm}", kin.extended_jacobian, 0,
              unbatched=(0,)),
            C(f"grasp.PalmAxes#{nm}", gr.to_palm_axes, kin, mutate=()),
            C(f"grasp.to_palm_axes#{nm}", lambda e, g=g, st=st: gr.to_palm_axes(g.kinematics(
                gr.GraspState(st.object_pose, st.finger_configs, e))).G, st.eta),
        ]
        pa = gr.to_palm_axes(kin)
        cases.append(C(f"grasp.to_blockwise#{nm}", gr.to_blockwise, pa.G, pa.J_h, pa.kinds,
                       mutate=(0, 1, 2), resizable=(1,)))
    return cases


def _field(result: Any, name: str) -> Any:
    """A field of a result, or of each result of a batched call (a list)."""
    return [getattr(r, name) for r in result] if isinstance(result, list) else getattr(result,
                                                                                        name)


def _analysis_cases() -> list[Case]:
    from dexkin import analysis as an

    g, st = _grasps()["section3"]
    kin = g.kinematics(st)
    ga, sa = _grasps()["articulated"]
    kina = ga.kinematics(sa)
    J_oc, J_f, G, J_h = kin.J_oc, kin.J_f, kin.G, kin.J_h
    th = np.linspace(-0.3, 0.4, g.n)
    Vt = np.linspace(0.2, -0.1, 6 + g.cdof)
    M = (0, 1)  # both matrices may change their column count
    cases = [
        C("analysis.rank", an.rank, J_oc, 1e-9, resizable=(0,)),
        C("analysis.svd_rank", an.svd_rank, J_f, 1e-9, resizable=(0,)),
        C("analysis.SVDRank", lambda A: an.svd_rank(A).singular_values, J_f, resizable=(0,)),
        C("analysis.null_space", an.null_space, J_oc, 1e-9, resizable=(0,), free_shapes=(1,)),
        C("analysis.range_space", an.range_space, J_oc, 1e-9, resizable=(0,), free_shapes=(1,)),
        C("analysis.left_null_space", an.left_null_space, J_oc, 1e-9, resizable=(0,),
          free_shapes=(1,)),
        C("analysis.pinv", an.pinv, J_oc, 1e-9, resizable=(0,)),
        C("analysis.manipulable", an.manipulable, J_oc, J_f, 1e-9, resizable=M),
        C("analysis.ManipulabilityTest", lambda a, b: an.manipulable(a, b).residual, J_oc, J_f,
          resizable=M),
        C("analysis.kinematically_determined", an.kinematically_determined, J_oc, J_f, 1e-9,
          resizable=M),
        C("analysis.DeterminacyTest", lambda a, b: an.kinematically_determined(a, b).sigma_min,
          J_oc, J_f, resizable=M),
        C("analysis.generalized_bases", an.generalized_bases, J_oc, J_f, 1e-9, resizable=M,
          free_shapes=(2,)),
        C("analysis.GeneralizedBases", lambda a, b: _field(an.generalized_bases(a, b), "J_ocg"),
          J_oc, J_f, resizable=M),
        C("analysis.classify", an.classify, G, J_h, 1e-9, resizable=(1,)),
        C("analysis.Classification", lambda a, b: an.classify(a, b).as_dict(), G, J_h,
          resizable=(1,)),
        C("analysis.manipulability", an.manipulability, J_h, resizable=(0,)),
        C("analysis.Manipulability", lambda a: an.manipulability(a).volume, J_f, resizable=(0,)),
        C("analysis.feasible_object_projector", an.feasible_object_projector, J_oc, J_f, 1e-9,
          resizable=M),
        C("analysis.feasible_joint_projector", an.feasible_joint_projector, J_oc, J_f, 1e-9,
          resizable=M),
        C("analysis.project_joint_velocity", an.project_joint_velocity, J_oc, J_f, th, 1e-9,
          resizable=(0,)),
        C("analysis.project_object_velocity", an.project_object_velocity, J_oc, J_f, Vt, 1e-9,
          resizable=(1,)),
        C("analysis.solve_inverse", an.solve_inverse, kin, Vt[:6], Vt[6:],
          weights=np.ones(g.n), tol=1e-9, unbatched=("weights",), free_shapes=("tol",)),
        C("analysis.InverseSolution", lambda v: an.solve_inverse(kin, v).theta_dot, Vt[:6]),
        C("analysis.solve_inverse#adjust", an.solve_inverse, kin, None, Vt[6:], tol=1e-9,
          free_shapes=("tol",)),
        C("analysis.solve_forward", an.solve_forward, kin, th, tol=1e-9, free_shapes=("tol",)),
        C("analysis.ForwardSolution", lambda t: an.solve_forward(kin, t).V_tilde, th),
        C("analysis.motion_report", an.motion_report, kin, th, Vt),
        C("analysis.MotionReport", lambda t: an.motion_report(kin, t, Vt).contact_rates, th),
        C("analysis.solve_forward#articulated", an.solve_forward, kina,
          np.linspace(-0.2, 0.3, ga.n)),
        C("analysis.input_fields", an.input_fields, g, st, "eq26", mutate=(2,)),
        C("analysis.controllability", an.controllability, g, st, depth=1, system="eq25",
          h=1e-4, rtol=1e-6, mutate=("depth", "system", "h", "rtol"),
          unbatched=("depth", "h", "rtol"), free_shapes=("depth", "h", "rtol")),
        C("analysis.ControllabilityReport", lambda d: an.controllability(g, st, depth=d).rank, 1,
          mutate=(), unbatched=(0,)),
    ]
    return cases


def _stability_cases() -> list[Case]:
    from dexkin import stability as sb
    from dexkin.grasp import Friction
    from dexkin.surfaces import Sphere

    ang = np.array([0.3, 2.0, 4.1])
    P = np.stack([np.cos(ang), np.sin(ang), 0.2 * np.ones(3)], axis=-1)
    N = -P / np.linalg.norm(P, axis=-1, keepdims=True)
    hard = sb.ContactFrictionModel("point_with_friction", 0.5)
    soft = sb.ContactFrictionModel("soft_finger", 0.5, 0.05)
    system = sb.ContactSystem.from_points(P, N, hard)
    frames = sb.frames_from_normals(P, N)
    A3 = np.array([[0.1, 0.3], [0.2, 2.4], [-0.1, 4.3]])
    w = np.array([0.1, 0.2, 1.0, 0.01])
    P2 = np.array([[1.0, 0.0], [-1.0, 0.1]])
    N2 = -P2 / np.linalg.norm(P2, axis=-1, keepdims=True)
    g, st = _grasps()["section3"]
    kin = g.kinematics(st)
    return [
        C("stability.cone_edges", sb.cone_edges, 0.5, 8, 0.05, unbatched=(0, 1, 2)),
        C("stability.cone_distance", sb.cone_distance, w, 0.5, 0.05, unbatched=(1, 2)),
        C("stability.in_exact_cone", sb.in_exact_cone, w, 0.5, 0.05, unbatched=(1, 2)),
        C("stability.frames_from_normals", sb.frames_from_normals, P, N),
        C("stability.ContactFrictionModel", sb.ContactFrictionModel, "soft_finger", 0.5, 0.05,
          mutate=(0, 1, 2), unbatched=(1, 2)),
        C("stability.ContactFrictionModel.edges", soft.edges, 8, length=1.0,
          unbatched=(0, "length")),
        C("stability.ContactFrictionModel.distance", soft.distance, w, length=1.0,
          unbatched=("length",)),
        C("stability.ContactFrictionModel.scaled_torsional", soft.scaled_torsional, 1.0,
          unbatched=(0,)),
        C("stability.ContactSystem", sb.ContactSystem.from_points, P, N, hard, 1.0,
          unbatched=(3,)),
        C("stability.ContactSystem.from_frames", sb.ContactSystem.from_frames, frames, hard),
        C("stability.ContactSystem.grasp_map",
          lambda f: sb.ContactSystem.from_frames(f, soft).scaled_grasp_map(), frames),
        C("stability.Uncertainty", sb.Uncertainty, 0.002, 0.001, 0.02, 0.1,
          unbatched=(0, 1, 2, 3)),
        C("stability.robust_quality", sb.robust_quality, system, None,
          sb.Uncertainty(0.002, normal=0.02, friction=0.1), n_samples=16, seed=3,
          mutate=("n_samples", "seed"), unbatched=("n_samples", "seed")),
        C("stability.RobustQuality", lambda p: sb.robust_quality(
            sb.ContactSystem.from_points(p, N, hard), None, sb.Uncertainty(0.002),
            n_samples=16).epsilon_mean, P),
        C("stability.force_closure", sb.force_closure, system, n_edges=8, tol=1e-9,
          unbatched=("n_edges", "tol")),
        C("stability.ForceClosureResult", lambda p: sb.force_closure(
            sb.ContactSystem.from_points(p, N, hard)).margin, P),
        C("stability.form_closure", sb.form_closure, system, tol=1e-9, unbatched=("tol",)),
        C("stability.form_closure#length", lambda p: sb.form_closure(sb.ContactSystem.from_points(
            p, N, sb.ContactFrictionModel("frictionless")), tol=1e-9), P),
        C("stability.planar_force_closure", sb.planar_force_closure, P2, N2, 0.5,
          unbatched=(2,)),
        C("stability.two_contact_force_closure", lambda p: sb.two_contact_force_closure(
            sb.ContactSystem.from_points(p, N[:2], hard)), P[:2]),
        C("stability.ChordTest", lambda p: sb.two_contact_force_closure(
            sb.ContactSystem.from_points(p, N[:2], hard)).angles, P[:2]),
        C("stability.quality", sb.quality, system, ("epsilon_l1", "sigma_min"), n_edges=8,
          mutate=(1, "n_edges"), unbatched=("n_edges",)),
        C("stability.quality#points", lambda p: sb.quality(sb.ContactSystem.from_points(
            p, N, hard)), P),
        C("stability.ferrari_canny", sb.ferrari_canny, system, n_edges=8, norm="l1",
          mutate=("n_edges", "norm"), unbatched=("n_edges",)),
        C("stability.epsilon_batch", lambda p: sb.epsilon_batch(
            sb.ContactSystem.from_points(p, N, hard)).epsilon, np.stack([P, 1.1 * P])),
        C("stability.BatchedEpsilon", lambda p: sb.epsilon_batch(
            sb.ContactSystem.from_points(p, N, hard), positive_part=True).by_reference,
          np.stack([P, P])),
        C("stability.force_closure_batch", lambda p: sb.force_closure_batch(
            sb.ContactSystem.from_points(p, N, hard)).margin, np.stack([P, 0.9 * P])),
        C("stability.BatchedClosure", lambda p: sb.force_closure_batch(
            sb.ContactSystem.from_points(p, N, hard), positive_part=True).force_closure,
          np.stack([P])),
        C("stability.stability_batch", lambda p: sb.stability_batch(
            sb.ContactSystem.from_points(p, N, hard)).epsilon_l1, np.stack([P, P])),
        C("stability.BatchedStability", lambda p: sb.stability_batch(
            sb.ContactSystem.from_points(p, N, soft), linf=True).sigma_min, np.stack([P])),
        C("stability.WrenchHull", lambda p: sb.ferrari_canny(
            sb.ContactSystem.from_points(p, N, hard)).epsilon, P),
        C("stability.grasp_map_measures", sb.grasp_map_measures, kin, Friction(0.5, 0.05),
          length=1.0,
          unbatched=("length",)),
        C("stability.friction_models", sb.friction_models, g.contacts, Friction(0.5, 0.01),
          mutate=()),
        C("stability.force_closure#grasp", sb.force_closure, kin, Friction(0.5, 0.05),
          mutate=()),
        C("stability.quality_of_alpha", sb.quality_of_alpha, Sphere(1.0), A3, soft,
          "sigma_min", psi=np.zeros(3), mutate=(1, 3, "psi")),
        C("stability.quality_gradient", sb.quality_gradient, Sphere(1.0), A3, soft,
          "sigma_min", step=1e-5, mutate=(1, 3, "step"), unbatched=("step",)),
        C("stability.scaled_grasp_map_derivative", sb.scaled_grasp_map_derivative, Sphere(1.0),
          A3, soft, length=1.0, mutate=(1, "length"), unbatched=("length",)),
        C("stability.ascend", sb.ascend, Sphere(1.0), A3, soft, "sigma_min", steps=2,
          step_size=0.1, mutate=(1, "steps", "step_size"),
          unbatched=(1, "steps", "step_size"), free_shapes=("steps", "step_size")),
        C("stability.AscentPath", lambda a: sb.ascend(Sphere(1.0), a, soft, "isotropy",
                                                       steps=1).values, A3, unbatched=(0,)),
    ]


def _trajectory_cases() -> list[Case]:
    from dexkin import trajectory as tj
    from dexkin.grasp import GraspState

    g, st = _grasps()["section3"]
    opts = tj.SimulationOptions(steps=3)
    Vt = np.linspace(0.2, -0.1, 6 + g.cdof)
    tr = tj.simulate(g, st, "dextrous", Vt, 0.1, options=opts)
    fields = {f: getattr(tr, f) for f in tj.ARRAY_KEYS if hasattr(tr, f)}
    sts = GraspState(np.stack([st.object_pose] * 2),
                     tuple(np.stack([c] * 2) for c in st.finger_configs), np.stack([st.eta] * 2))
    return [
        C("trajectory.simulate", tj.simulate, g, st, "dextrous", Vt, 0.1, options=opts,
          mutate=(2, 3, 4), unbatched=(3, 4)),
        C("trajectory.SimulationOptions", tj.SimulationOptions, 3, False, 1e-8,
          unbatched=(0, 2)),
        C("trajectory.SimulationOptions#run", lambda s, m: tj.simulate(
            g, st, "dextrous", Vt, 0.1, options=tj.SimulationOptions(steps=s, switch_margin=m)),
          3, 0.3, unbatched=(0, 1)),
        C("trajectory.simulate_batch", lambda V, T: tj.simulate_batch(
            g, sts, "dextrous", V, T, options=opts).theta, np.stack([Vt, 0.5 * Vt]), 0.1,
          unbatched=(1,)),
        C("trajectory.BatchTrajectory", lambda T: tj.simulate_batch(
            g, sts, "dextrous", Vt, T, options=opts).trajectory(1).theta, 0.1, unbatched=(0,)),
        C("trajectory.Event", tj.Event, 0.5, "domain", "left the chart", unbatched=(0,)),
        C("trajectory.Trajectory", lambda t: tj.Trajectory(**{**fields, "t": t}), tr.t,
          unbatched=(0,)),
    ]


def _fast_cases() -> list[Case]:
    from dexkin.fast import CompiledGrasp
    from dexkin.fast import analysis as fa
    from dexkin.fast.pipeline import FastPipeline

    g, st = _grasps()["three_joint"]
    cg = CompiledGrasp(g)
    th, g_po, eta = (np.array(x) for x in cg.state_arrays(st))
    kin = cg.evaluate(th, g_po, eta)
    pipe = FastPipeline(cg, backend="numpy")
    Vt = np.linspace(0.2, -0.1, 6 + g.cdof)
    td = np.linspace(-0.3, 0.4, g.n)
    return [
        C("fast.CompiledGrasp", CompiledGrasp, g, mutate=()),
        C("fast.CompiledGrasp.evaluate", cg.evaluate, th, g_po, eta),
        C("fast.FastKinematics", lambda e: cg.evaluate(th, g_po, e).J_oc, eta),
        C("fast.CompiledGrasp.evaluate_state", cg.evaluate_state, st, mutate=()),
        C("fast.CompiledGrasp.valid_single", cg.valid_single, th, g_po, eta, predicate=True),
        C("fast.CompiledGrasp.forward_kinematics", cg.forward_kinematics, th[None]),
        C("fast.FastPipeline", pipe, th, g_po, eta, Vt, td, tol=1e-9, unbatched=("tol",)),
        C("fast.UnsupportedGraspError", lambda: isinstance(CompiledGrasp(g), CompiledGrasp)),
        C("fast.analysis.analyse", fa.analyse, cg, kin, 1e-9, unbatched=(2,)),
        C("fast.analysis.solve_inverse", fa.solve_inverse, cg, kin, Vt[:6], Vt[6:],
          weights=np.ones(g.n), unbatched=("weights",)),
        C("fast.analysis.solve_forward", fa.solve_forward, cg, kin, td, tol=1e-9,
          unbatched=("tol",)),
    ]


def _compliance_cases() -> list[Case]:
    from dexkin import compliance as cp

    rng = np.random.default_rng(4)
    G = rng.normal(size=(6, 9))
    J = rng.normal(size=(9, 8))
    S = rng.normal(size=(8, 5))
    model = cp.StiffnessModel.build(np.diag(np.arange(1.0, 10.0)), np.arange(1.0, 9.0), S,
                                    [2.0, 3.0, 4.0, 5.0, 6.0])
    g, st = _grasps()["section3"]
    rows = [(0, 1, 2), (0, 1, 2, 5), (2,)]
    lam = np.linspace(0.5, 1.5, g.kinematics(st).G.shape[-1])
    lmodel = cp.StiffnessModel.build(cp.contact_stiffness(cp.contact_rows(g), 100.0, torsional=0.5),
                                     50.0 * np.eye(g.n))
    terms = cp.geometric_terms(g, st, lam)
    return [
        C("compliance.geometric_terms", cp.geometric_terms, g, st, lam, step=1e-5,
          mutate=(2, "step"), unbatched=("step",)),
        C("compliance.GeometricTerms", lambda a: cp.geometric_terms(g, st, a).G_u, lam),
        C("compliance.loaded_object_stiffness", cp.loaded_object_stiffness, g, st, lmodel, lam,
          mutate=(3,)),
        C("compliance.LoadedStiffness",
          lambda a: cp.loaded_object_stiffness(g, st, lmodel, a).total, lam),
        C("compliance.loaded_quasistatic_maps", cp.loaded_quasistatic_maps, g, st, lmodel, lam,
          step=1e-5, mutate=(3, "step"), unbatched=("step",)),
        C("compliance.geometric_stiffness",
          lambda a: cp.geometric_stiffness(dataclasses.replace(terms, G_u=a), lmodel), terms.G_u),
        C("compliance.geometric_stiffness#J_q",
          lambda a: cp.geometric_stiffness(dataclasses.replace(terms, J_q=a), lmodel), terms.J_q),
        C("compliance.contact_rows", cp.contact_rows, g, mutate=()),
        C("compliance.contact_stiffness", cp.contact_stiffness, rows,
          [100.0, [1.0, 2.0, 3.0], 5.0], torsional=0.5, mutate=("torsional",),
          unbatched=("torsional",)),
        C("compliance.contact_stiffness#scalar", cp.contact_stiffness, rows, 100.0,
          torsional=[1.0, 0.5, 1.0], unbatched=(1, "torsional")),
        C("compliance.joint_stiffness", cp.joint_stiffness, np.arange(1.0, 5.0), 4,
          unbatched=(0, 1)),
        C("compliance.StiffnessModel", cp.StiffnessModel.build, np.eye(9), np.arange(1.0, 9.0),
          S, [2.0, 3.0, 4.0, 5.0, 6.0], unbatched=(0, 1, 2, 3)),
        C("compliance.equivalent_contact_stiffness", cp.equivalent_contact_stiffness, J, model),
        C("compliance.object_stiffness", cp.object_stiffness, G, J, model),
        C("compliance.quasistatic_maps", cp.quasistatic_maps, G, J, model),
        C("compliance.QuasistaticMaps", lambda a: cp.quasistatic_maps(a, J, model).reference, G),
        C("compliance.LinearMaps", lambda a: cp.quasistatic_maps(G, a, model).wrench, J),
        C("compliance.quasistatic", cp.quasistatic, G, J, model, [0.1, -0.2, 0.3, 0.0, 0.1],
          [1.0, 0, 0, 0, 0.1, 0]),
        C("compliance.QuasistaticSolution", lambda w: cp.quasistatic(G, J, model, wrench=w),
          [1.0, 0, 0, 0, 0.1, 0]),
        C("compliance.rigid_body_motions", cp.rigid_body_motions, G, J, model,
          free_shapes=(0, 1), unbatched=(0, 1)),
        C("compliance.RigidBodyMotions", lambda a: cp.rigid_body_motions(a, J, model).object, G,
          free_shapes=(0,), unbatched=(0,)),
        C("compliance.controllable_internal_forces", cp.controllable_internal_forces, G, J,
          model, free_shapes=(0, 1), unbatched=(0, 1)),
        C("compliance.InternalForces",
          lambda a: cp.controllable_internal_forces(a, J, model).basis, G, free_shapes=(0,),
          unbatched=(0,)),
        C("compliance.kinematic_manipulability", cp.kinematic_manipulability, G, J, model,
          free_shapes=(0, 1), unbatched=(0, 1)),
        C("compliance.Manipulability", lambda a: cp.kinematic_manipulability(a, J, model),
          G, free_shapes=(0,), unbatched=(0,)),
        C("compliance.force_manipulability", cp.force_manipulability, G, J, model,
          W_w=np.eye(6), unbatched=(0, 1, "W_w"), free_shapes=(0, 1)),
        C("compliance.quality_indices", cp.quality_indices, G, J, S, resizable=(1, 2)),
        C("compliance.QualityIndices", lambda a: cp.quality_indices(a, J), G),
    ]


_BUILDERS: dict[str, Callable[[], list[Case]]] = {
    "lie": _lie_cases, "surfaces": _surface_cases, "contact": _contact_cases,
    "fingers": lambda: _finger_cases() + _urdf_cases() + _mjcf_cases(), "grasp": _grasp_cases,
    "analysis": _analysis_cases, "stability": _stability_cases,
    "compliance": _compliance_cases, "trajectory": _trajectory_cases, "fast": _fast_cases,
}

#: Public names with nothing to call with numbers (constants are skipped automatically).
NOT_CALLED = {
    "surfaces.Surface": "abstract; every concrete surface's methods are called",
    "fingers.Finger": "abstract; SerialChain's and FreeFinger's methods are called",
    "contact.ContactModel": "abstract; every built-in model's methods are called",
    "contact.ETA_SIZE": "a constant",
    "fingers.ChainArrays": "the value type Finger.chain_arrays returns (no validation of its "
                           "own; tests/fingers/test_chain_arrays.py)",
    "grasp.SurfaceGroup": "the value type of GraspLayout's surface groups (built by "
                          "GraspLayout.from_grasp, which its case calls; "
                          "tests/grasp/test_layout.py)",
    "surfaces.Param": "a scenario parameter's declaration (a name and a kind, no numbers); "
                      "refused declarations in tests/surfaces/test_registry.py",
    "surfaces.register_surface": "takes a surface class and names; tests/surfaces/test_registry.py",
    "surfaces.scenario_surface": "a class decorator (names, declarations); "
                                 "tests/surfaces/test_registry.py",
    "surfaces.unregister_surface": "takes a name; tests/surfaces/test_registry.py",
}
if importlib.util.find_spec("mujoco") is None:  # _mjcf_cases needs MuJoCo (a test extra)
    NOT_CALLED.update({f"fingers.{nm}": "needs MuJoCo (not installed); _mjcf_cases" for nm in (
        "MjcfFinger", "MjcfModel", "finger_from_mjcf", "hand_from_mjcf", "load_mjcf")})


# ---------------------------------------------------------------------------------- the tests


def test_every_public_name_is_covered() -> None:
    """Each public function and class of every subpackage has a valid example call."""
    missing = []
    for sub in SUBPACKAGES:
        mod = importlib.import_module(f"dexkin.{sub}")
        covered = {c.name.split(".")[1].split("#")[0] for c in _cases(sub)}
        for name in mod.__all__:
            obj = getattr(mod, name)
            if inspect.ismodule(obj):
                covered_fns = {c.name.split(".")[2].split("#")[0] for c in _cases(sub)
                               if c.name.split(".")[1] == name}
                missing += [f"{sub}.{name}.{f}" for f in obj.__all__ if f not in covered_fns]
            elif isinstance(obj, type) and issubclass(obj, BaseException):
                continue  # exception classes are raised, not called
            elif typing.get_origin(obj) is typing.Literal:
                continue  # a Literal alias of mode strings: a type, not called
            elif (callable(obj) or isinstance(obj, type)) and name not in covered \
                    and f"{sub}.{name}" not in NOT_CALLED:
                missing.append(f"{sub}.{name}")
    assert not missing, f"public names without a hostile-input case: {missing}"


@pytest.mark.parametrize("sub", SUBPACKAGES)
def test_hostile_inputs_are_refused_or_give_finite_numbers(sub: str) -> None:
    rng = np.random.default_rng(13)
    failures: list[str] = []
    for case in _cases(sub):
        failures += _check_case(case, rng)
    assert not failures, f"{len(failures)} bad outcomes:\n" + "\n".join(failures[:80])


# ---------------------------------------------------------------------------------- named cases


@pytest.mark.parametrize(("value", "dtype"), [
    (np.array([1.0 + 2.0j, 0.0, 0.0]), "complex128"),
    (np.array([1.0, 2.0, 3.0], dtype=object), "object"),
    (np.array(["1", "2", "3"]), "<U1"),
    ([b"a", b"b", b"c"], "|S1"),
])
def test_as_float_array_refuses_non_real_dtypes_naming_them(value: Any, dtype: str) -> None:
    from dexkin._validation import as_float_array
    from dexkin.exceptions import ShapeError

    with pytest.raises(ShapeError, match=rf"v must be .* got .* of dtype {dtype}") as info:
        as_float_array(value, (3,), "v")
    assert isinstance(info.value, ValueError)


def test_as_float_array_converts_integers_and_booleans_and_keeps_empty_batches() -> None:
    from dexkin._validation import as_float_array

    got = as_float_array(np.array([[1, 2, 3], [4, 5, 6]], dtype=np.int32), (3,), "v")
    assert got.dtype == np.float64 and got.tolist() == [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]
    assert as_float_array([True, False, True], (3,), "v").tolist() == [1.0, 0.0, 1.0]
    assert as_float_array(np.zeros((0, 4, 3)), (3,), "v").shape == (0, 4, 3)


def test_complex_surface_coordinates_are_refused() -> None:
    """`Sphere(1).geometry(alpha + 1j)` returned plausible numbers (the imaginary part was
    dropped with a warning)."""
    from dexkin.exceptions import ShapeError
    from dexkin.surfaces import Sphere

    with pytest.raises(ShapeError, match=r"alpha must be .* dtype complex128"):
        Sphere(1.0).geometry(np.array([0.3, 0.4]) + 1j)


def test_R_psi_of_nan_raises() -> None:
    from dexkin.contact import R_psi
    from dexkin.exceptions import ShapeError

    with pytest.raises(ShapeError, match="psi must be finite"):
        R_psi(np.nan)
    assert np.allclose(R_psi(0.0), [[1.0, 0.0], [0.0, -1.0]])


def test_pinv_of_a_matrix_with_inf_is_refused_at_once() -> None:
    """It hung inside LAPACK; now it is refused before any factorization."""
    import time

    from dexkin.analysis import pinv
    from dexkin.exceptions import ShapeError

    A = np.ones((6, 5))
    A[2, 3] = np.inf
    t0 = time.perf_counter()
    with pytest.raises(ShapeError, match="A must be finite"):
        _call(pinv, (A,), {})
    assert time.perf_counter() - t0 < 1.0


def test_overflow_raises_a_dexkin_error_instead_of_warnings_and_nan() -> None:
    """Inputs near 1e300 overflowed to inf/NaN with RuntimeWarnings (manipulability's volume,
    the rotation vector's norm); now the call is refused."""
    from dexkin.analysis import manipulability
    from dexkin.exceptions import ShapeError
    from dexkin.lie import so3

    with pytest.raises(ShapeError, match="overflow"):
        _call(so3.exp, (np.array([1e300, 2e300, 0.0]),), {})
    J = np.arange(12.0).reshape(3, 4) + np.eye(3, 4)
    with pytest.raises(ShapeError, match=r"non-finite result|overflow"):
        _call(manipulability, (1e300 * J,), {})
    assert np.isfinite(manipulability(J).volume)


def test_empty_batches_give_empty_results() -> None:
    """A batch of zero states gives results with a zero batch axis (FastPipeline crashed)."""
    from dexkin.analysis import pinv
    from dexkin.contact import contact_jacobian
    from dexkin.fast import CompiledGrasp
    from dexkin.fast.pipeline import FastPipeline
    from helpers import three_joint_hand

    assert pinv(np.zeros((0, 6, 4))).shape == (0, 4, 6)
    pair, _ = _pairs()[1]
    assert contact_jacobian(pair, np.zeros((0, 5))).shape == (0, 6, 5)
    g, st = three_joint_hand()
    cg = CompiledGrasp(g)
    _, g_po, eta = cg.state_arrays(st)
    r = FastPipeline(cg, backend="numpy")(np.zeros((0, g.n)), g_po, eta,
                                          np.zeros(6 + g.cdof), np.zeros(g.n))
    assert r.J_oc.shape == (0, 6 * g.m, 6 + g.cdof) and r.inverse.theta_dot.shape == (0, g.n)
