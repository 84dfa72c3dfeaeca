"""Building a scenario: the grasp and a consistent state from a validated scenario file.

:func:`build_scenario` turns a :class:`~dexkin.io.Scenario` (read and validated by
:mod:`dexkin.io`) into a :class:`~dexkin.grasp.Grasp` and a consistent
:class:`~dexkin.grasp.GraspState`: a free finger without a ``pose`` gets it from closure
(eq. 5), a chain finger without ``theta`` gets it by inverse kinematics, a surface contact
without ``eta`` is located from the poses, and closure is checked (a violation beyond
``tolerances.closure`` raises :class:`~dexkin.exceptions.ClosureError` with the residual).
:func:`build_grasp` builds the grasp alone; :func:`surface_from_spec` and
:func:`finger_from_spec` the parts.  :mod:`dexkin.app.report` analyses the result.

A contact may give ``object_point`` (object frame) instead of ``eta.alpha_o``: it is placed at
the point of the object's surface nearest to it (:func:`place_object_point`; the distance is
kept in :attr:`BuiltScenario.object_point_distances`), and the finger follows by closure or IK
as for a given η.

A finger of ``type: urdf`` is read from its URDF file (needs ``pip install 'dexkin[urdf]'``):
the chain from ``base_link`` to ``tip_link`` (docs/hands.md).  Fingers naming the same file and
base link share a palm: together they are a hand.  A finger of ``type: mjcf`` is the chain from
``base_body`` to ``tip_body`` of an MJCF file compiled by MuJoCo (``pip install
'dexkin[mujoco]'``; :func:`_build_mjcf_finger`).  Point contacts are converted from the
finger's base frame at θ = 0 (the scenario's default frame for them, ``frame: base_zero``), or
from the palm frame at the finger's stated θ (``frame: palm``), to the link frame; the contact's
tangent axes are chosen in the frame stated.
"""

from __future__ import annotations

import contextlib
import hashlib
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dexkin.contact.location import anchored_chart, has_anchored_charts, locate_anchored
from dexkin.contact.models import get_contact_model
from dexkin.exceptions import (
    ChainDefinitionError,
    ContactLocationError,
    DexkinError,
    ScenarioError,
)
from dexkin.fingers import Finger, FreeFinger, Joint, SerialChain
from dexkin.grasp import (
    Friction,
    Grasp,
    GraspContact,
    GraspKinematics,
    GraspState,
    PointContact,
    SurfaceContact,
)
from dexkin.grasp.contacts import frame_from_normal
from dexkin.io._messages import _short
from dexkin.io.scenario_schema import (
    ChainFingerSpec,
    ChartDomainSpec,
    CollisionSpec,
    FixedFingerSpec,
    FreeFingerSpec,
    FrictionSpec,
    JointSpec,
    MjcfCollisionSpec,
    MjcfFingerSpec,
    Scenario,
    SurfaceSpec,
    UrdfFingerSpec,
)
from dexkin.io.scenario_values import PoseSpec, _bounds
from dexkin.lie import se3
from dexkin.surfaces import ChartDomain, Surface

__all__ = [
    "OBJECT_POINT_FOCAL_MARGIN",
    "OBJECT_POINT_TOL",
    "BuiltScenario",
    "build_grasp",
    "build_scenario",
    "finger_from_spec",
    "place_object_point",
    "surface_from_spec",
]

F = NDArray[np.float64]

#: How far from normal (relative to max(length scale, distance)) the offset from the nearest
#: surface point to an ``object_point`` may be: beyond it the projection stopped at the chart's
#: bound, not at the nearest point (the surface's nearest point lies outside the chart).
OBJECT_POINT_TOL = 1e-7
#: Smallest eigenvalue of M⁻¹H (H the Hessian of ½‖c(α) − p‖², M the metric) accepted at the
#: nearest point: 1 − d κ for a point at depth d inside a surface of curvature κ, 0 at a centre
#: of curvature (the centre of a sphere, the axis of a cylinder), where the nearest point is not
#: unique.
OBJECT_POINT_FOCAL_MARGIN = 1e-6


# ---------------------------------------------------------------------------- parts

def _pose(p: PoseSpec | None) -> F:
    return np.eye(4) if p is None else p.as_matrix()


def _chart_domain(spec: ChartDomainSpec) -> ChartDomain:
    return ChartDomain(u_bounds=_bounds(spec.u), v_bounds=_bounds(spec.v),
                       u_periodic=spec.u_periodic, v_periodic=spec.v_periodic,
                       singular=spec.singular)


#: A parameter value as the surface's builder takes it, by the parameter's kind (the others as
#: validated: numbers, lists of numbers).
_ARGUMENTS: dict[str, Callable[[Any], Any]] = {
    "expression": lambda v: [str(e) for e in v] if isinstance(v, list) else str(v),
    "chart_domain": _chart_domain,
    "file": lambda v: ([Path(e) for e in v] if isinstance(v, list)
                       else None if v is None else Path(v)),
}


def surface_from_spec(spec: SurfaceSpec) -> Surface:
    """The :class:`~dexkin.surfaces.Surface` a surface spec of the schema describes.

    The builder its type registered (:mod:`dexkin.surfaces.registry`) called with its
    parameters.  Its ``pose`` and ``link`` place it (:func:`build_grasp`); they are not part of
    the surface.  A ``parametric`` surface needs SymPy.
    """
    entry = type(spec).surface_type
    values = spec.parameters()
    return entry.build(**{p.name: _ARGUMENTS.get(p.kind, _same)(values[p.name])
                          for p in entry.params})


def _same(v: Any) -> Any:
    return v


def _joint(spec: JointSpec) -> Joint:
    lim = None if spec.limits is None else _bounds(spec.limits)
    if spec.type == "revolute":
        return Joint.revolute(spec.axis, spec.point or [0.0, 0.0, 0.0], limits=lim,
                              name=spec.name)
    return Joint.prismatic(spec.axis, limits=lim, name=spec.name)


def _chain(spec: ChainFingerSpec) -> SerialChain:
    base, tip = _pose(spec.base), _pose(spec.tip)
    if spec.dh is not None:
        lim = None if spec.dh.limits is None else [
            None if b is None else _bounds(b) for b in spec.dh.limits]
        return SerialChain.from_dh(np.array(spec.dh.rows), convention=spec.dh.convention,
                                   joint_types=spec.dh.joint_types, limits=lim,
                                   base=base, tip=tip, name=spec.name)
    return SerialChain([_joint(j) for j in spec.joints or []], tip=tip, base=base,
                       name=spec.name)


#: The finger each finger spec describes, by the spec's class (URDF fingers: _build_urdf_finger).
_FINGERS: dict[type, Callable[[Any], Finger]] = {
    FreeFingerSpec: lambda s: FreeFinger(s.name),
    ChainFingerSpec: _chain,
    # a body fixed in the palm: a zero-joint chain whose base is the pose
    FixedFingerSpec: lambda s: SerialChain([], base=_pose(s.pose), name=s.name),
}


def finger_from_spec(spec: FreeFingerSpec | ChainFingerSpec | FixedFingerSpec) -> Finger:
    """The :class:`~dexkin.fingers.Finger` of a free, chain or fixed finger spec.

    A free finger is a 6-DOF fingertip, a chain a :class:`~dexkin.fingers.SerialChain` (screw
    axes or a DH table), a fixed body a zero-joint chain whose base is its pose.  A URDF
    finger needs its file: :func:`build_grasp` reads it.
    """
    return _FINGERS[type(spec)](spec)


def _friction(spec: FrictionSpec | None) -> Friction | None:
    return None if spec is None else Friction(spec.mu, spec.torsional)


# ---------------------------------------------------------------------------- building


@contextlib.contextmanager
def _at(path: str) -> Iterator[None]:
    """Prefix DexkinErrors raised while building a part with its key path.

    A ScenarioError already names its key path and passes through unchanged.
    """
    try:
        yield
    except ScenarioError:
        raise
    except DexkinError as exc:
        raise ScenarioError(f"{path}: {' '.join(str(exc).split())}") from exc


@dataclass(frozen=True, eq=False)
class BuiltScenario:
    """A scenario turned into a grasp and a consistent state.

    Attributes:
        scenario: the validated scenario.
        grasp: the :class:`~dexkin.grasp.Grasp` (fingers, contacts, object surface in scenario
            order).
        state: the :class:`~dexkin.grasp.GraspState` (poses from closure, θ from IK and η from
            contact location filled in).
        object_point_distances: see the attribute.
    """

    scenario: Scenario
    grasp: Grasp
    state: GraspState
    #: Per contact, the distance from its ``object_point`` to the surface point it was placed
    #: at (None for a contact without object_point); empty for a BuiltScenario made by hand.
    object_point_distances: tuple[float | None, ...] = ()

    def kinematics(self) -> GraspKinematics:
        """The grasp's matrices at the state."""
        return self.grasp.kinematics(self.state)

    def __repr__(self) -> str:
        name = self.scenario.name or "(unnamed)"
        return f"<BuiltScenario {name}: {self.grasp.m} contacts, n={self.grasp.n}>"


def build_grasp(scenario: Scenario) -> Grasp:
    """The :class:`~dexkin.grasp.Grasp` of a validated scenario, without its state.

    Fingers, contacts and the object surface are in scenario order.

    Point contacts are converted from the finger's base frame at θ = 0 (``frame: base_zero``)
    or from the palm frame at the finger's stated θ or pose (``frame: palm``) to the link frame.
    Contacts placed by ``object_point`` on a surface with anchored charts (a mesh) get their
    own object chart in :func:`build_scenario` (:func:`place_object_point`), not here.

    Raises:
        ScenarioError: when a part cannot be built (the message names its key path).
    """
    s = scenario
    obj_surface: Surface | None = None
    obj_surface_pose = np.eye(4)
    if s.object.surface is not None:
        with _at("object.surface"):
            obj_surface = surface_from_spec(s.object.surface)
            obj_surface_pose = _pose(s.object.surface.pose)
    fingers: list[Finger] = []
    models: dict[Path | str, Any] = {}
    owners: dict[tuple[Path | str, str], tuple[int, str]] = {}
    urdf_surfaces: dict[str, Any] = {}
    for i, f in enumerate(s.fingers):
        with _at(f"fingers[{i}]"):
            if isinstance(f, UrdfFingerSpec | MjcfFingerSpec):
                fin, fs = (_build_urdf_finger(f, s.base_dir, models, f"fingers[{i}]")
                           if isinstance(f, UrdfFingerSpec) else
                           _build_mjcf_finger(f, s.base_dir, models, f"fingers[{i}]"))
                _claim_joints(fin, f, owners, i)
                fingers.append(fin)
                urdf_surfaces[f.name] = fs
            else:
                fingers.append(finger_from_spec(f))
    by_name = {f.name: (i, f) for i, f in enumerate(s.fingers)}
    contacts: list[GraspContact] = []
    for k, c in enumerate(s.contacts):
        i, fspec = by_name[c.finger]
        fin = fingers[i]
        with _at(f"contacts[{k}]"):
            friction = _friction(c.friction)
            model = get_contact_model(c.model)
            if c.point is not None and c.normal is not None:
                if c.point_frame == "palm":
                    with _at(f"contacts[{k}].frame"):
                        config = _stated_config(i, fspec, fin, f"contacts[{k}].frame")
                        g_link_given = se3.inverse(fin.forward_kinematics(config, c.link))
                else:
                    chain = fin.serial_chain
                    g_link_given = (se3.inverse(chain.link_frame_at_zero(c.link))
                                    if chain is not None else np.eye(4))
                p = g_link_given[:3, :3] @ np.array(c.point) + g_link_given[:3, 3]
                n = g_link_given[:3, :3] @ np.array(c.normal)
                # The tangent axes follow the rule in the frame the file gives (c.point_frame).
                x = g_link_given[:3, :3] @ frame_from_normal(c.point, c.normal)[:3, 0]
                contacts.append(PointContact(c.finger, model, link=c.link, point=p, normal=n,
                                             friction=friction, name=c.name, tangent=x))
                continue
            sspec = c.surface if c.surface is not None else fspec.surface
            if sspec is None:  # a URDF finger: its collision primitive
                fs = urdf_surfaces.get(fspec.name)
                if fs is None:
                    tip = (f"tip body {getattr(fspec, 'tip_body', '?')!r} has no collision geom"
                           if isinstance(fspec, MjcfFingerSpec) else
                           f"tip link {getattr(fspec, 'tip_link', '?')!r} has no <collision> "
                           "element")
                    raise ScenarioError(
                        f"contacts[{k}]: finger {fspec.name!r} has no surface: its {tip}; give "
                        f"fingers[{i}].surface, fingers[{i}].collision or contacts[{k}].surface")
                if c.link is not None and c.link != fs.link:
                    raise ScenarioError(
                        f"contacts[{k}].link: the surface of finger {fspec.name!r} ({fs.source}) "
                        f"is on link {fs.link if fs.link is not None else 'None (the tip)'}; "
                        f"got link {c.link}")
                contacts.append(SurfaceContact(c.finger, model, link=fs.link, surface=fs.surface,
                                               surface_pose=fs.pose, friction=friction,
                                               name=c.name))
                continue
            where = f"contacts[{k}].surface" if c.surface is not None else f"fingers[{i}].surface"
            with _at(where):
                surface = surface_from_spec(sspec)
            contacts.append(SurfaceContact(c.finger, model,
                                           link=c.link if c.link is not None else sspec.link,
                                           surface=surface, surface_pose=_pose(sspec.pose),
                                           friction=friction, name=c.name))
    with _at("contacts"):
        return Grasp(fingers, contacts, object_surface=obj_surface,
                     object_surface_pose=obj_surface_pose)


def _stated_config(i: int, f: Any, fin: Finger, at: str) -> Any:
    """The configuration fingers[i] states (θ within limits, a pose, or none for a fixed body).

    Raises:
        ScenarioError: (at ``at``) the finger states none: its θ or pose would come from closure
            or IK, which needs the contact first; or (at ``fingers[i].theta``) a θ of the wrong
            length or outside the joint limits.
    """
    if isinstance(f, FixedFingerSpec):
        return np.zeros(0)
    given = f.pose if isinstance(f, FreeFingerSpec) else f.theta
    if given is None:
        key = "pose" if isinstance(f, FreeFingerSpec) else "theta"
        raise ScenarioError(
            f"{at}: a point contact in frame: palm is placed at the finger's stated {key}; "
            f"give fingers[{i}].{key}, or the point and normal in frame: base_zero")
    if isinstance(f, FreeFingerSpec):
        return f.pose.as_matrix()  # type: ignore[union-attr]
    if len(f.theta) != fin.dof:
        raise ScenarioError(
            f"fingers[{i}].theta: needs one value per joint ({fin.dof}: "
            f"{', '.join(getattr(fin, 'joint_names', ()))}); got {len(f.theta)}")
    with _at(f"fingers[{i}].theta"):
        return fin.check_limits(np.array(f.theta, dtype=np.float64))


def _claim_joints(fin: Any, f: UrdfFingerSpec | MjcfFingerSpec,
                  owners: dict[tuple[Path | str, str], tuple[int, str]], i: int) -> None:
    """Refuse two URDF fingers that move the same joint of one file (as hand_from_urdf does).

    Two fingers on one chain (e.g. the same tip link twice) would be analysed as independent
    joints where the hand has one set: 6 joints where it has 3.  Files are compared by content
    (SHA-256), so a file named two ways (a relative path and ``dexkin:<hand>``, which may be
    an installed copy) is one hand.
    """
    key: Path | str = f.urdf if isinstance(f, UrdfFingerSpec) else f.mjcf
    if fin.model.path is not None:
        try:
            key = hashlib.sha256(Path(fin.model.path).read_bytes()).hexdigest()
        except OSError:  # read a moment ago: fall back on the name
            key = Path(fin.model.path).resolve()
    for jn in fin.moving_joint_names:
        if (key, jn) in owners:
            k, other = owners[(key, jn)]
            raise ScenarioError(
                f"fingers[{i}]: fingers {other!r} (fingers[{k}]) and {f.name!r} share the moving "
                f"joint {jn!r} of {f.urdf if isinstance(f, UrdfFingerSpec) else f.mjcf}; a "
                "hand's fingers must branch at the palm (or a link fixed to it), each joint "
                "belongs to one finger")
        owners[(key, jn)] = (i, f.name)


def _resolved(base_dir: Path, name: str, at: str) -> Path:
    """A hand file's name, relative to the scenario's folder, as an absolute path."""
    try:
        return (base_dir / name).resolve()
    except (OSError, ValueError, RuntimeError) as exc:  # a loop of symlinks, a bad name
        raise ScenarioError(f"{at}: cannot resolve the file name {_short(name)}: {exc}") from None


def _build_urdf_finger(f: UrdfFingerSpec, base_dir: Path, models: dict[Path | str, Any],
                       at: str) -> tuple[Finger, Any]:
    """A URDF finger and its collision surface (or None), loading each file once."""
    from dexkin.fingers.urdf import load_urdf  # yourdfpy is imported only for URDF fingers

    key: Path | str = (f.urdf if f.urdf.startswith("dexkin:")
                       else _resolved(base_dir, f.urdf, f"{at}.urdf"))
    if key not in models:
        with _at(f"{at}.urdf"):
            models[key] = load_urdf(key)
    model = models[key]
    fin = _model_finger(model, f.base_link, f.tip_link, f, at)
    if f.surface is not None:
        return fin, None
    col = f.collision or CollisionSpec()
    link = col.link if col.link is not None else f.tip_link
    has = len(model.collisions(link)) > 0 if link in model.link_names else True
    return fin, _collision_surface(fin, col, col.link, f.collision is not None or has, at)


def _model_finger(model: Any, base_name: str, tip_name: str, f: Any, at: str) -> Any:
    """A loaded URDF/MJCF model's finger from ``base_name`` to ``tip_name``.

    With the spec's name, base pose and tip offset; errors reported at the key ``at``.
    """
    with _at(at):
        return model.finger(base_name, tip_name, name=f.name,
                            base=None if f.base is None else f.base.as_matrix(),
                            tip_offset=None if f.tip is None else f.tip.as_matrix())


def _collision_surface(fin: Any, col: CollisionSpec | MjcfCollisionSpec, where: str | None,
                       wanted: bool, at: str) -> Any:
    """A URDF/MJCF finger's surface from its collision shape ``col``, or None.

    ``where`` is the link/body (None: the tip); None when the shape is neither asked for nor
    there.
    """
    if not wanted:
        return None
    with _at(f"{at}.collision"):
        return fin.collision_surface(
            where, col.index, face=col.face, end=col.end,
            rotation=None if col.rotation is None else col.rotation.as_matrix(),
            anchor=col.anchor, smoothing=col.smoothing)


def _build_mjcf_finger(f: MjcfFingerSpec, base_dir: Path, models: dict[Path | str, Any],
                       at: str) -> tuple[Finger, Any]:
    """An MJCF finger and its collision surface (or None), compiling each file once.

    The file (relative to ``base_dir``, or ``dexkin:<shipped hand>``) must be a regular file of
    at most ``MAX_URDF_FILE_BYTES`` (checked before MuJoCo reads it); MuJoCo compiles it.
    """
    from dexkin._files import MAX_URDF_FILE_BYTES, read_text_file
    from dexkin.fingers.mjcf import load_mjcf  # MuJoCo is imported only for MJCF fingers
    from dexkin.fingers.urdf import shipped_hand_path

    with _at(f"{at}.mjcf"):
        key = (shipped_hand_path(f.mjcf[len("dexkin:"):].removeprefix("hands/"))
               if f.mjcf.startswith("dexkin:") else _resolved(base_dir, f.mjcf, f"{at}.mjcf"))
        # A file read both ways (type: urdf and type: mjcf) is held once per reader.
        cached = f"mjcf:{key}"
        if cached not in models:
            read_text_file(key, "MJCF file", ChainDefinitionError, max_bytes=MAX_URDF_FILE_BYTES)
            models[cached] = load_mjcf(key)
    model = models[cached]
    fin = _model_finger(model, f.base_body, f.tip_body, f, at)
    if f.surface is not None:
        return fin, None
    col = f.collision or MjcfCollisionSpec()
    body = col.body if col.body is not None else f.tip_body
    has = len(fin.collision_geoms(body)) > 0 if body in model.body_names else True
    return fin, _collision_surface(fin, col, col.body, f.collision is not None or has, at)


def build_scenario(scenario: Scenario) -> BuiltScenario:
    """Build the grasp and its state from a validated scenario.

    Free fingers without ``pose`` get it from closure, chain fingers without ``theta`` get it by
    inverse kinematics, surface contacts without ``eta`` are located from the poses, and the
    closure constraint (5) is checked with ``tolerances.closure`` (see
    :meth:`~dexkin.grasp.Grasp.state`).

    Raises:
        ScenarioError: when a part cannot be built or a given θ lies outside the joint limits
            (the message names the key path).
        ClosureError: when the closure constraint (5) is violated beyond ``tolerances.closure``
            or a contact located from the poses does not touch (the message gives the residual).
        UnreachableError: when inverse kinematics cannot place a chain finger.
    """
    s = scenario
    grasp = build_grasp(s)
    configs: dict[str, Any] = {}
    for i, (f, fin) in enumerate(zip(s.fingers, grasp.fingers, strict=True)):
        if isinstance(f, FreeFingerSpec):
            if f.pose is not None:
                configs[f.name] = f.pose.as_matrix()
        elif isinstance(f, FixedFingerSpec):
            configs[f.name] = np.zeros(0)
        elif f.theta is not None:
            configs[f.name] = _stated_config(i, f, fin, f"fingers[{i}].theta")
    eta = np.full((len(s.contacts), 5), np.nan)
    distances: list[float | None] = [None] * len(s.contacts)
    for k, c in enumerate(s.contacts):
        if c.eta is None:
            continue
        if c.object_point is None:
            eta[k] = c.eta.as_array()
            continue
        with _at(f"contacts[{k}].object_point"):
            chart, alpha, distances[k] = place_object_point(
                grasp.pair(k).object_surface, grasp.object_surface_pose, c.object_point)
        if chart is not grasp.pair(k).object_surface:
            grasp = grasp.with_charts(k, object_chart=chart)
        eta[k] = c.eta.as_array(alpha.tolist())
    grasp = _anchored_charts(grasp, s, configs, eta)
    state = grasp.state(_pose(s.object.pose), configs, eta, closure_tol=s.tolerances.closure)
    return BuiltScenario(s, grasp, state, tuple(distances))


def _anchored_charts(grasp: Grasp, s: Scenario, configs: dict[str, Any], eta: F) -> Grasp:
    """The grasp with each contact located from the poses on the charts anchored there.

    A surface contact without ``eta`` whose finger's configuration is given, on an object or
    finger surface whose charts are anchored at points (a mesh: its default chart covers only
    the part around its top vertex), gets the charts anchored at the located points
    (:func:`~dexkin.contact.location.locate_anchored`, the charts a contact placed there by
    ``object_point`` gets), and its η there in ``eta`` (row k) if the bodies touch (else
    :meth:`~dexkin.grasp.Grasp.state` locates it again and reports the separation).  Other
    contacts keep the grasp's charts.
    """
    g_po = _pose(s.object.pose)
    for k, c in enumerate(s.contacts):
        if c.eta is not None or not grasp.contacts[k].has_surface or c.finger not in configs:
            continue
        pair = grasp.pair(k)
        if not (has_anchored_charts(pair.object_surface)
                or has_anchored_charts(pair.finger_surface)):
            continue  # one chart each: located by Grasp.state
        with _at(f"contacts[{k}]"):
            located, loc = locate_anchored(pair, grasp.g_fo(k, g_po, configs[c.finger]))
        grasp = grasp.with_charts(k, object_chart=located.object_surface,
                                  finger_chart=located.finger_surface)
        if abs(float(loc.separation)) <= s.tolerances.closure * pair.object_surface.length_scale:
            eta[k] = loc.eta
    return grasp


def place_object_point(surface: Surface, surface_pose: Any,
                       point: Any) -> tuple[Surface, F, float]:
    """The chart, α_o of the point of ``surface`` nearest to ``point``, and their distance.

    The rule of a contact's ``object_point``: the contact is placed at the surface point nearest
    to the given point, whatever its distance (:meth:`~dexkin.surfaces.Surface.project`: a
    closed form where the surface has one, else Newton from the nearest of a grid of chart
    points — for a point on or near the surface, the nearest point).  A surface whose charts
    are anchored at points (it has a ``chart_at(point)`` method: a
    :class:`~dexkin.surfaces.mesh.MeshSurface`) gives the chart anchored at the nearest point,
    and the contact uses that chart.  Checked: the offset ``p − c(α)`` is normal to the surface
    (else the projection stopped at the chart's bound, :data:`OBJECT_POINT_TOL`), and the
    nearest point is isolated (``p`` is not at a centre of curvature,
    :data:`OBJECT_POINT_FOCAL_MARGIN`).

    Args:
        surface: the object surface (in its own frame).
        surface_pose: ``(4, 4)`` the surface frame in the object frame.
        point: ``(3,)`` the point, in the object frame.

    Returns:
        The chart (``surface`` itself, or its chart anchored at the point), ``(2,)`` α_o on it,
        and the distance ``‖c(α_o) − p‖`` (object units).

    Raises:
        ChartDomainError: the nearest point is at a singular point of the chart (a pole).
        ContactLocationError: the nearest point is outside the chart's domain, or not unique.
    """
    g = se3.inverse(np.asarray(surface_pose, dtype=np.float64))
    p = g[:3, :3] @ np.asarray(point, dtype=np.float64) + g[:3, 3]
    surface = anchored_chart(surface, p) or surface
    alpha = np.asarray(surface.project(p), dtype=np.float64)
    d = surface.derivatives(alpha)
    r = d.c - p
    J = np.stack([d.c_u, d.c_v], axis=-1)  # (3, 2)
    M = J.T @ J
    grad = J.T @ r
    distance = float(np.linalg.norm(r))
    tangential = math.sqrt(max(float(grad @ np.linalg.solve(M, grad)), 0.0))
    where = f"{_short(list(map(float, point)))} (object frame)"
    if not tangential <= OBJECT_POINT_TOL * max(surface.length_scale, distance):
        raise ContactLocationError(
            f"the point of {surface!r} nearest to {where} is outside its chart: the projection "
            f"stops at alpha = {_short(alpha.tolist())} on the bound of the domain "
            f"({surface.domain.describe()}), {tangential:.3g} off the normal; give a point "
            "nearer to the chart's part of the surface", residual=tangential)
    H = M + np.array([[r @ d.c_uu, r @ d.c_uv], [r @ d.c_uv, r @ d.c_vv]])
    L = np.linalg.cholesky(M)
    A = np.linalg.solve(L, np.linalg.solve(L, H).T)  # L⁻¹ H L⁻ᵀ (H symmetric)
    lam = float(np.linalg.eigvalsh(0.5 * (A + A.T))[0])
    if not lam > OBJECT_POINT_FOCAL_MARGIN:
        raise ContactLocationError(
            f"{where} is at a centre of curvature of {surface!r} (distance {distance:.6g} to "
            f"the surface, curvature factor 1 - d*kappa = {lam:.3g}): its nearest surface point "
            "is not unique (the centre of a sphere, the axis of a cylinder); give a point on "
            "or near the surface", residual=lam)
    return surface, alpha, distance
