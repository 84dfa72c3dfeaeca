"""Grasp optimization: move the contacts over the object's surface to increase a quality measure.

:func:`optimize_grasp` takes a built scenario whose contacts all have surfaces and friction data,
and

1. runs :func:`dexkin.stability.ascend` on the object's surface (placed in the object frame by
   the scenario's surface pose) from the contacts' α_o, with their ψ held fixed and the
   characteristic length L of the starting grasp held fixed (the default L of
   :func:`dexkin.stability.quality`: the largest distance of a contact point from the object's
   origin), so that the ascent's first value is the measure ``dexkin analyze`` reports;
2. rebuilds a consistent grasp state at every accepted step of the ascent, in order: the object
   pose, every α_f and ψ are kept; a free fingertip follows by closure (eq. 5); a chain finger
   whose θ the scenario gives follows by inverse kinematics started from its previous θ (one
   without θ is solved from θ = 0 as when the scenario is loaded); closure is then checked.  At
   the first step where a finger cannot follow (out of reach or past a joint limit, or a finger
   with several contacts that cannot keep them all) the optimization stops at the previous step
   and says so.  A finger with fewer than six joints can follow only the η its kinematics allows,
   so with α_f and ψ held it typically cannot follow at all;
3. evaluates the measure at the start and at the end exactly as ``dexkin analyze`` does
   (:func:`dexkin.stability.quality` on the grasp's own kinematics).

The improved scenario (:meth:`GraspOptimization.scenario_data`, :meth:`GraspOptimization.to_yaml`,
:meth:`GraspOptimization.write`) is the input scenario with every contact's ``eta`` set to the
improved η, the ``theta`` of chain fingers that gave one and the ``pose`` of free fingers that
gave one updated, and relative URDF and surface file names (meshes) rewritten for the folder it
is written to; everything else is copied.  A contact placed by ``object_point`` gets its improved
α_o (``eta.alpha_o`` replaces the point), or on a surface whose charts are anchored at points (a
mesh, ``chart_at``) the improved contact point as its ``object_point``.  It is validated and
built before it is returned.
"""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray

from dexkin._output import check_output, write_atomic
from dexkin.app._format import _dumps, _fmt, _list, _num, _table, _vec
from dexkin.app.scenario import BuiltScenario, build_scenario
from dexkin.exceptions import DexkinError, OptimizeError, ScenarioError, UnreachableError
from dexkin.fingers.ik import inverse_kinematics
from dexkin.grasp import Friction, Grasp, GraspState, SurfaceContact
from dexkin.io.scenario_file import scenario_from_dict
from dexkin.io.scenario_schema import FixedFingerSpec, MjcfFingerSpec, Scenario, UrdfFingerSpec
from dexkin.lie import se3, so3
from dexkin.stability import (
    CONE_METHODS,
    AscentPath,
    ConeKind,
    ContactFrictionModel,
    ContactSystem,
    QualityMeasure,
    ascend,
    friction_models,
    quality,
    quality_of_alpha,
)
from dexkin.surfaces.base import Derivatives, Surface

__all__ = [
    "MEASURE_ALIASES",
    "OPTIMIZE_MEASURES",
    "GraspOptimization",
    "OptimizeError",
    "measure_name",
    "optimize_grasp",
]

F = NDArray[np.float64]

#: Measures that :func:`optimize_grasp` can increase (those of :mod:`dexkin.stability` that depend
#: only on where the contacts are: not ``hand_manipulability``).
OPTIMIZE_MEASURES: tuple[str, ...] = ("epsilon_l1", "epsilon_linf", "wrench_volume", "sigma_min",
                                      "isotropy", "ellipsoid_volume", "margin")

#: Short names accepted for measures.
MEASURE_ALIASES: dict[str, str] = {"eps": "epsilon_l1", "epsilon": "epsilon_l1"}

#: Default first trial step of the ascent, as a fraction of the object surface's length scale.
DEFAULT_STEP_FRACTION = 0.1


def measure_name(name: str) -> QualityMeasure:
    """The canonical name of a measure (aliases: ``eps``, ``epsilon`` → ``epsilon_l1``).

    Raises:
        OptimizeError: an unknown measure; the message lists the valid names.
    """
    key = str(name).strip().lower()
    key = MEASURE_ALIASES.get(key, key)
    if key not in OPTIMIZE_MEASURES:
        options = ", ".join([*MEASURE_ALIASES, *OPTIMIZE_MEASURES])
        raise OptimizeError(f"unknown measure {name!r}; expected one of: {options}")
    return cast(QualityMeasure, key)  # one of OPTIMIZE_MEASURES, checked above


def _labels(grasp: Grasp, ks: list[int]) -> str:
    return ", ".join(f"{k} ({grasp.contacts[k].label})" for k in ks)


def _check_grasp(built: BuiltScenario) -> tuple[ContactFrictionModel, ...]:
    """Surfaces and friction data at every contact; returns the friction models."""
    g = built.grasp
    point = [k for k, c in enumerate(g.contacts) if not c.has_surface]
    if point or g.object_surface is None:
        raise OptimizeError(
            "optimize-grasp moves the contacts over the object's surface, so every contact "
            f"needs surfaces; contact{'s' if len(point) > 1 else ''} {_labels(g, point)} "
            f"{'are point contacts' if len(point) > 1 else 'is a point contact'}")
    charted = [k for k, c in enumerate(g.contacts)
               if isinstance(c, SurfaceContact) and c.object_chart is not None
               and c.object_chart.domain != g.object_surface.domain]
    if charted:
        raise OptimizeError(f"contacts {_labels(g, charted)} use another chart of the object's "
                            "surface with another domain; optimize-grasp needs the contacts' "
                            "charts to share one domain")
    missing = []
    for k, c in enumerate(g.contacts):
        kind = ContactFrictionModel.from_contact(c, Friction(0.0)).kind  # raises if unsupported
        if kind in ("point_with_friction", "soft_finger") and c.friction is None:
            missing.append(k)
    if missing:
        raise OptimizeError(
            "optimize-grasp needs the friction coefficient of every contact that transmits "
            f"tangential force; contact{'s' if len(missing) > 1 else ''} {_labels(g, missing)} "
            f"ha{'ve' if len(missing) > 1 else 's'} no friction (give contacts[k].friction: "
            "{mu, torsional})")
    return friction_models(g.contacts)


class _ContactCharts(Surface):
    """The object's surface through each contact's chart: contact k's α_o on ``charts[k]``.

    For contacts on charts of their own (anchored at their points: a mesh's ``chart_at``), so
    that the ascent moves each on its chart; every evaluation is the chart's own, batched over
    ``(..., m, 2)`` with contact k at index k of the second-to-last axis.  The charts share one
    domain (:func:`_check_grasp`).
    """

    def __init__(self, charts: tuple[Surface, ...], length_scale: float) -> None:
        self.charts = charts
        self.domain = charts[0].domain
        self._length = float(length_scale)

    @property
    def length_scale(self) -> float:
        """The object surface's length scale."""
        return self._length

    def _split(self, alpha: ArrayLike) -> F:
        a = np.asarray(alpha, dtype=np.float64)
        if a.ndim < 2 or a.shape[-2] != len(self.charts):
            raise OptimizeError(f"expected alpha of shape (..., {len(self.charts)}, 2) (one "
                                f"row per contact); got {a.shape}")
        return a

    def check_alpha(self, alpha: ArrayLike, name: str = "alpha") -> F:
        """Each contact's α checked on its chart."""
        a = self._split(alpha)
        for k, chart in enumerate(self.charts):
            chart.check_alpha(a[..., k, :], f"{name}[{k}]")
        return a

    def derivatives(self, alpha: ArrayLike) -> Derivatives:
        """Each contact's chart at its α, stacked on the contact axis."""
        a = self._split(alpha)
        parts = [chart.derivatives(a[..., k, :]) for k, chart in enumerate(self.charts)]
        return Derivatives(*(np.stack(xs, axis=-2) for xs in zip(*parts, strict=True)))

    def __repr__(self) -> str:
        return f"_ContactCharts({len(self.charts)} charts)"


def _theta_given(spec: Any) -> bool:
    return getattr(spec, "theta", None) is not None


def _rebuild(built: BuiltScenario, previous: GraspState, eta: F) -> GraspState:
    """The state with contact coordinates ``eta (m, 5)``, the fingers following (module doc).

    Raises:
        UnreachableError: a finger cannot follow (out of reach, or a fixed body).
        DexkinError: another failure to follow (ClosureError, JointLimitError, …).
    """
    g, scn = built.grasp, built.scenario
    tol = scn.tolerances.closure
    g_po = previous.object_pose
    configs: list[F | None] = []
    for i, (fin, spec) in enumerate(zip(g.fingers, scn.fingers, strict=True)):
        ks = [k for k, c in enumerate(g.contacts) if c.finger == fin.name]
        moved = [k for k in ks if not np.array_equal(eta[k], previous.eta[k])]
        if isinstance(spec, FixedFingerSpec) and moved:
            raise UnreachableError(f"contact {moved[0]} ({g.contacts[moved[0]].label}) is on "
                                   f"the fixed body {fin.name!r}, which cannot follow it")
        if not ks or isinstance(spec, FixedFingerSpec):
            configs.append(previous.finger_configs[i])  # nothing to follow, or cannot move
        elif fin.config_is_pose:  # a free fingertip
            configs.append(None)  # closure through its first contact
        elif (chain := fin.serial_chain) is not None and _theta_given(spec):
            k = ks[0]
            target = g_po @ se3.inverse(g._surface_g_lo(k, eta[k]))
            res = inverse_kinematics(chain, target, link=g.contacts[k].link,
                                     theta0=previous.finger_configs[i], tol=0.01 * tol)
            if not bool(res.converged):
                raise UnreachableError(
                    f"chain finger {fin.name!r} cannot reach contact {k} "
                    f"({g.contacts[k].label}) at its new position: inverse kinematics stopped "
                    f"at residual {float(res.residual):.3g} (translation "
                    f"{float(res.translation_residual):.3g}, rotation "
                    f"{float(res.rotation_residual):.3g} rad), tolerance {0.01 * tol:g}",
                    residual=res.residual, theta=res.theta)
            configs.append(res.theta)
        else:
            configs.append(None)  # inverse kinematics from theta = 0, as when loading
    return g.state(g_po, configs, eta, closure_tol=tol)


@dataclass(frozen=True, eq=False)
class GraspOptimization:
    """The result of :func:`optimize_grasp`.

    Attributes:
        original: the scenario as given.
        improved: the improved scenario, validated and built.
        measure: the measure increased (a name of :data:`OPTIMIZE_MEASURES`).
        before: the measure at the start, as ``dexkin analyze`` computes it.
        after: the measure at the improved state, likewise.
        steps: accepted ascent steps kept (the improved state is the ascent's iterate ``steps``).
        max_steps: the most steps allowed.
        step_size: length of the first trial move of the fastest contact, per step.
        path: the whole ascent (:class:`~dexkin.stability.AscentPath`; values at fixed L).
        message: why the optimization stopped.
        stopped_early: a finger could not follow the ascent beyond ``steps``.
        cone: cone treatment (for the margin).
        n_edges: edges of the linearized cones.
        length: the characteristic length L held fixed during the ascent.
        data: the improved scenario as a mapping (relative file names as in the input).
        base_dir: the folder that relative file names in ``data`` are relative to.
        source: where the scenario came from (a path, for reports), or None.
        notes: explanations.
    """

    original: BuiltScenario
    improved: BuiltScenario
    measure: QualityMeasure
    before: float
    after: float
    steps: int
    max_steps: int
    step_size: float
    path: AscentPath
    message: str
    stopped_early: bool
    cone: ConeKind
    n_edges: int
    length: float
    data: dict[str, Any]
    base_dir: Path
    source: str | None
    notes: tuple[str, ...]

    @property
    def alpha_before(self) -> F:
        """``(m, 2)`` the contacts' α_o at the start."""
        return np.array(self.original.state.eta[:, :2])

    @property
    def alpha_after(self) -> F:
        """``(m, 2)`` the contacts' α_o at the improved state, on the charts they started on.

        (A contact on a chart anchored at its point is written back on the chart anchored at
        its new point, where its α_o is (0, 0): :meth:`scenario_data`.)
        """
        return np.array(self.path.alphas[-1])

    # ------------------------------------------------------------------ the scenario out
    def scenario_data(self, relative_to: str | Path | None = None) -> dict[str, Any]:
        """The improved scenario as a mapping, relative file names valid from ``relative_to``.

        Relative URDF and MJCF files and surface files (a mesh's ``file``) are rewritten to name the
        same files from the new folder; absolute names and ``dexkin:`` hands are kept.

        Args:
            relative_to: the folder the scenario will be read from (default: the input's).
        """
        out = copy.deepcopy(self.data)
        if relative_to is None:
            return out
        new_dir = Path(relative_to).resolve()

        def moved(name: Any) -> Any:
            if not isinstance(name, str) or name.startswith("dexkin:") or Path(name).is_absolute():
                return name
            return Path(os.path.relpath((self.base_dir / name).resolve(), new_dir)).as_posix()

        scn = self.improved.scenario
        for spec, f in zip(scn.fingers, out["fingers"], strict=True):
            if isinstance(spec, UrdfFingerSpec | MjcfFingerSpec):
                for key in ("urdf", "mjcf"):  # the key that names the hand's file
                    if key in f:
                        f[key] = moved(f[key])
        # Surfaces' file parameters (meshes), wherever a surface is given.
        pairs = [(scn.object.surface, out["object"]),
                 *zip((f.surface for f in scn.fingers), out["fingers"], strict=True),
                 *zip((c.surface for c in scn.contacts), out["contacts"], strict=True)]
        for sspec, holder in pairs:
            surf = holder.get("surface") if isinstance(holder, dict) else None
            if sspec is None or not isinstance(surf, dict):
                continue
            for p in type(sspec).surface_type.params:
                if p.kind == "file" and p.name in surf:
                    value = surf[p.name]
                    surf[p.name] = ([moved(v) for v in value] if isinstance(value, list)
                                    else moved(value))
        return out

    def to_yaml(self, relative_to: str | Path | None = None) -> str:
        """The improved scenario as YAML text (a header comment, then the mapping)."""
        src = f" from {self.source}" if self.source else ""
        head = (f"# Improved by dexkin optimize-grasp{src}: {self.measure} "
                f"{_fmt(self.before)} -> {_fmt(self.after)} in {self.steps} steps.\n"
                "# The contacts' eta (and the theta / pose of fingers that gave one) are "
                "updated; the rest is copied.\n")
        body = yaml.safe_dump(self.scenario_data(relative_to), sort_keys=False,
                              default_flow_style=None, allow_unicode=True, width=100)
        return head + body

    def write(self, path: str | Path, *, overwrite: bool = False) -> Path:
        """Write :meth:`to_yaml` (relative file names adjusted to the file's folder).

        The file is written atomically (:mod:`dexkin._output`): a failed or interrupted write
        leaves nothing under ``path``.

        Raises:
            OutputError: the file exists and ``overwrite`` is False, it is a directory or not a
                regular file, or writing fails (disk full, no permission).
        """
        p = check_output(path, overwrite=overwrite)
        return write_atomic(p, self.to_yaml(p.resolve().parent), overwrite=overwrite)

    # ------------------------------------------------------------------ reports
    def _contact_entries(self) -> list[dict[str, Any]]:
        g = self.original.grasp
        a0, a1 = self.alpha_before, self.alpha_after
        return [{"index": k, "name": c.name, "finger": c.finger,
                 "alpha_o_before": _list(a0[k]), "alpha_o_after": _list(a1[k])}
                for k, c in enumerate(g.contacts)]

    def as_dict(self, out: str | Path | None = None) -> dict[str, Any]:
        """JSON-ready summary.

        Keys: ``measure``, ``before``, ``after``, ``improvement`` (after − before), ``steps``,
        ``max_steps``, ``step_size``, ``stopped_early``, ``converged``, ``message``, ``cone``,
        ``n_edges``, ``length``, ``ascent_values`` (the ascent's values at fixed L, up to
        ``steps``), ``contacts`` [{index, name, finger, alpha_o_before, alpha_o_after}],
        ``out`` (the file written, or None) and ``notes``.
        """
        return {
            "measure": self.measure, "before": _num(self.before), "after": _num(self.after),
            "improvement": _num(self.after - self.before),
            "steps": self.steps, "max_steps": self.max_steps, "step_size": self.step_size,
            "stopped_early": self.stopped_early, "converged": bool(self.path.converged)
            and not self.stopped_early, "message": self.message,
            "cone": self.cone, "n_edges": self.n_edges, "length": _num(self.length),
            "ascent_values": _list(self.path.values[:self.steps + 1]),
            "contacts": self._contact_entries(),
            "out": None if out is None else str(out),
            "notes": list(self.notes),
        }

    def as_json(self, out: str | Path | None = None, indent: int | None = 2) -> str:
        """:meth:`as_dict` as strict JSON (no NaN)."""
        return _dumps(self.as_dict(out), indent)

    def as_text(self, out: str | Path | None = None) -> str:
        """A readable summary (ASCII only)."""
        lines: list[str] = []
        if self.source:
            lines.append(f"scenario        {self.source}")
        cones = (f"{self.cone} cones, {self.n_edges} edges" if self.cone == "linearized"
                 else "exact cones")
        lines.append(f"measure         {self.measure} ({cones}; L = {_fmt(self.length)})")
        lines.append(f"before          {_fmt(self.before)}")
        change = _fmt(self.after - self.before)
        lines.append(f"after           {_fmt(self.after)}  (change {change})")
        lines.append(f"steps           {self.steps} of at most {self.max_steps}: "
                     f"{_ascii(self.message)}")
        if out is not None:
            lines.append(f"written         {out}")
        lines.append("")
        lines.append("contacts (alpha_o = (u_o, v_o) on the object's surface)")
        rows = [["#", "name", "finger", "alpha_o before", "alpha_o after"]]
        for c in self._contact_entries():
            rows.append([str(c["index"]), c["name"] or "-", c["finger"],
                         _vec(c["alpha_o_before"]), _vec(c["alpha_o_after"])])
        lines += _table(rows)
        if self.notes:
            lines.append("")
            lines += [f"note: {_ascii(n)}" for n in self.notes]
        return "\n".join(lines) + "\n"


def _ascii(text: str) -> str:
    table = {"α": "alpha", "η": "eta", "θ": "theta", "ψ": "psi", "∇": "grad", "≤": "<=",
             "≥": ">=", "−": "-", "‖": "|"}
    return "".join(table.get(ch, ch) for ch in text).encode("ascii", "replace").decode()


def _follow_note(built: BuiltScenario, last: int, exc: DexkinError) -> str:
    """Why the fingers stopped following, with a hint for chains with fewer than 6 joints."""
    text = (f"the fingers cannot follow the contacts beyond step {last}, so the improved scenario "
            f"is the state of step {last}")
    short = [f for f in built.grasp.fingers
             if f.serial_chain is not None and 0 < f.dof < 6 and repr(f.name) in str(exc)]
    if short:
        f = short[0]
        text += (f"; finger {f.name!r} has {f.dof} joints, and with the contacts' alpha_f and psi "
                 "held fixed (as optimize-grasp does) a finger with fewer than 6 joints can reach "
                 "only isolated contact positions")
    return text


def _anchored_point(grasp: Grasp, k: int, eta: F) -> tuple[list[float], float]:
    """Contact ``k`` on an anchored chart, as ``object_point`` (object frame) and its new ψ.

    The chart that :func:`~dexkin.app.scenario.place_object_point` anchors at the point has
    other tangent axes there than the contact's chart: ψ is turned by the angle φ from the old
    x axis to the new one about the outward normal (``x_f = cos ψ x_o − sin ψ y_o``, conventions
    §4), so that the finger's contact frame, and hence the grasp, is the same.
    """
    chart = grasp.pair(k).object_surface
    alpha = eta[0:2]
    p = chart.point(alpha)  # (3,) in the surface frame
    R = chart.frame(alpha)  # (3, 3) columns x, y, z
    anchored = cast(Any, grasp.object_surface).chart_at(p)  # as place_object_point does
    R_new = anchored.frame(anchored.project(p))
    phi = math.atan2(float(np.cross(R[:, 0], R_new[:, 0]) @ R[:, 2]),
                     float(R[:, 0] @ R_new[:, 0]))
    g = grasp.object_surface_pose
    x = g[:3, :3] @ p + g[:3, 3]
    return [float(v) + 0.0 for v in x], float(eta[4] + phi) + 0.0


def _improved_data(built: BuiltScenario, state: GraspState,
                   source: Mapping[str, Any] | str | None) -> dict[str, Any]:
    """The input mapping with eta, theta (where given) and free poses (where given) updated.

    A contact given by ``object_point`` gets its improved ``eta.alpha_o`` instead, or, on a
    chart anchored at its point (:func:`_anchored_point`), the improved contact point.
    """
    scn = built.scenario
    if isinstance(source, str):
        source = yaml.safe_load(source)  # validated already: it built ``built``
    if isinstance(source, Mapping):
        data = copy.deepcopy(dict(source))
    else:
        data = scn.model_dump(exclude_unset=True, mode="json", warnings=False)
    g = built.grasp
    for k, c in enumerate(data["contacts"]):
        e = np.array(state.eta[k])
        if c.pop("object_point", None) is not None and g.pair(k).object_surface is not \
                g.object_surface:
            # A chart anchored at the contact (a mesh): no file can name it, so the improved
            # contact is written as its point, which builds the chart anchored there.
            c["object_point"], e[4] = _anchored_point(g, k, e)
            c["eta"] = {"alpha_f": [float(x) + 0.0 for x in e[2:4]], "psi": float(e[4]) + 0.0}
            continue
        c["eta"] = {"alpha_o": [float(x) + 0.0 for x in e[0:2]],
                    "alpha_f": [float(x) + 0.0 for x in e[2:4]], "psi": float(e[4]) + 0.0}
    for i, (fin, f) in enumerate(zip(g.fingers, data["fingers"], strict=True)):
        cfg = state.finger_configs[i]
        if fin.config_is_pose and f.get("pose") is not None:
            f["pose"] = {"position": [float(x) + 0.0 for x in cfg[:3, 3]],
                         "rotation": {"quaternion_wxyz": [float(x) + 0.0 for x in
                                                          so3.as_quaternion(cfg[:3, :3])]}}
        elif f.get("theta") is not None:
            f["theta"] = [float(x) + 0.0 for x in cfg]
    return data


def optimize_grasp(built: BuiltScenario, measure: str, *, steps: int = 50,
                   step_size: float | None = None, n_edges: int = 8, cone: ConeKind = "linearized",
                   source: Mapping[str, Any] | str | None = None,
                   source_name: str | None = None) -> GraspOptimization:
    """Move the contacts over the object's surface by gradient ascent of a measure (module doc).

    Args:
        built: a built scenario whose contacts all have surfaces and friction data.
        measure: a name of :data:`OPTIMIZE_MEASURES` or an alias (``eps``).
        steps: the most ascent steps (≥ 0).
        step_size: length (object units) of the fastest contact's first trial move per step;
            default ``DEFAULT_STEP_FRACTION`` (0.1) × the object surface's length scale.
        n_edges: edges n ≥ 3 of the linearized cones.
        cone: ``"linearized"`` or ``"exact"`` (for the margin).
        source: the scenario's YAML text, or the mapping parsed from it, that ``built`` was
            built from: copied into the improved scenario with the state updated (default:
            ``built.scenario`` dumped, with the keys that were given).
        source_name: where the scenario came from (shown in reports).

    Raises:
        OptimizeError: point contacts, missing friction data, a contact on another chart, bad
            options.
        FrictionModelError: a contact model without a friction model (e.g. ``sliding``).
        ScenarioError: the improved scenario does not build (a bug: it is checked).
    """
    name = measure_name(measure)
    if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 0:
        raise OptimizeError(f"steps must be an integer >= 0; got {steps!r}")
    if step_size is not None and not (math.isfinite(step_size) and step_size > 0):
        raise OptimizeError(f"step_size must be a positive number; got {step_size!r}")
    if cone not in CONE_METHODS:
        raise OptimizeError(f"cone must be one of {list(CONE_METHODS)}; got {cone!r}")
    if isinstance(n_edges, bool) or not isinstance(n_edges, int | np.integer) or n_edges < 3:
        raise OptimizeError(f"n_edges must be an integer >= 3; got {n_edges!r}")
    models = _check_grasp(built)
    g, st = built.grasp, built.state
    assert g.object_surface is not None  # checked by _check_grasp
    placed = not np.array_equal(g.object_surface_pose, np.eye(4))
    surface: Surface = g.object_surface
    if placed:
        surface = surface.transformed(g.object_surface_pose)
    if any(getattr(c, "object_chart", None) is not None for c in g.contacts):
        charts = [g.pair(k).object_surface for k in range(len(g.contacts))]
        surface = _ContactCharts(tuple(c.transformed(g.object_surface_pose) if placed else c
                                       for c in charts), surface.length_scale)
    kin = built.kinematics()
    L = float(ContactSystem.from_kinematics(kin, list(models)).length)
    h = DEFAULT_STEP_FRACTION * surface.length_scale if step_size is None else float(step_size)
    before = float(quality(kin, (name,), n_edges=int(n_edges), cone=cone)[name])
    # One step of the ascent at a time, so that the fingers are checked as it goes: the ascent
    # keeps no state but α, so this is the path of one call with ``steps`` steps.
    alphas: list[F] = [np.array(st.eta[:, :2])]
    values: list[float] = []
    notes: list[str] = []
    state = st
    stopped, converged = False, False
    message = f"stopped after {int(steps)} steps (the most allowed)"
    for j in range(1, int(steps) + 1):
        p = ascend(surface, alphas[-1], list(models), name, steps=1, step_size=h,
                   n_edges=int(n_edges), cone=cone, length=L, psi=st.eta[:, 4])
        if not values:
            values.append(float(p.values[0]))
        if len(p.alphas) == 1:
            message, converged = p.message, bool(p.converged)
            break
        eta = np.array(st.eta)
        eta[:, :2] = p.alphas[1]
        try:
            state = _rebuild(built, state, eta)
        except DexkinError as exc:
            stopped = True
            message = (f"stopped at step {j - 1}: at step {j}, {' '.join(str(exc).split())}")
            notes.append(_follow_note(built, j - 1, exc))
            break
        alphas.append(np.array(p.alphas[1]))
        values.append(float(p.values[1]))
    if not values:  # steps = 0
        values.append(float(quality_of_alpha(surface, alphas[0], list(models), name,
                                             n_edges=int(n_edges), cone=cone, length=L,
                                             psi=st.eta[:, 4])))
    path = AscentPath(np.array(alphas), np.array(values), converged, message)
    kept = len(alphas) - 1
    data = _improved_data(built, state, source)
    try:
        improved_scn: Scenario = scenario_from_dict(data, source="<improved scenario>",
                                                    base_dir=built.scenario.base_dir)
        improved = build_scenario(improved_scn)
    except DexkinError as exc:  # pragma: no cover - the state was built with the same data
        raise ScenarioError(f"the improved scenario does not build: {exc}") from exc
    after = float(quality(improved.kinematics(), (name,), n_edges=int(n_edges), cone=cone)[name])
    if after < before:
        notes.append(f"the measure went down ({_fmt(before)} -> {_fmt(after)}): the ascent holds "
                     f"L = {_fmt(L)} fixed, while dexkin analyze uses the new grasp's L")
    if kept == 0 and not stopped:
        notes.append("no step increased the measure: the grasp is at a local maximum at the "
                     "resolution of the gradient")
    return GraspOptimization(
        original=built, improved=improved, measure=name, before=before, after=after,
        steps=kept, max_steps=int(steps), step_size=h, path=path, message=message,
        stopped_early=stopped, cone=cone, n_edges=int(n_edges), length=L, data=data,
        base_dir=built.scenario.base_dir, source=source_name, notes=tuple(notes))

