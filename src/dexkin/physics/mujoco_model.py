"""The MuJoCo model of a grasp (:func:`build_mjcf`) and the settings of a replay.

Used by :func:`dexkin.physics.replay_mujoco` (see :mod:`dexkin.physics.mujoco_replay`; ``pip
install 'dexkin[mujoco]'``).  The model is built from dexkin's own description of the grasp,
not from the URDF, so that it has exactly dexkin's kinematics:

* **object**: one free body with the object's surface as a geom (sphere, ellipsoid — spheroids
  included — cylinder, or a :class:`~dexkin.surfaces.mesh.MeshSurface`'s triangle mesh; a
  cylinder without a half-length gets 20 radii); mass ``object_mass``, the inertia of a solid
  of that shape (MuJoCo's, computed from the mesh, for a mesh); gravity off.
* **serial chains**: a body per moving joint, nested, every body frame at the base frame at
  θ = 0 (dexkin's link frames), with a hinge or slide joint on dexkin's screw axis; so MuJoCo's
  forward kinematics is dexkin's product of exponentials.  Mimic joints of a URDF finger are
  joints of their own (the finger's :attr:`~dexkin.fingers.SerialChain.full_chain`), driven
  with ``A θ`` (its :attr:`~dexkin.fingers.SerialChain.coupling`).  **Free fingertips** (whose
  configuration is a pose) are free bodies.  Every finger surface of a contact is a sphere or
  mesh geom on the body carrying it (other finger surfaces are not supported).
* **meshes**: a :class:`~dexkin.surfaces.mesh.MeshSurface` (object or fingertip) is written as
  an inline ``<mesh>`` asset of its triangle mesh (:attr:`~dexkin.surfaces.mesh.MeshSurface.mesh`,
  in the surface frame).  MuJoCo collides a mesh as its **convex hull**, and the faceted mesh,
  not the smooth surface dexkin rolls on (docs/meshes.md): a replay of a non-convex object is
  a replay of its hull.  The faces lie inside the smooth surface by up to its
  :attr:`~dexkin.surfaces.mesh.MeshSurface.deviation` (a contact on a face would be lost), so
  the mesh's vertices are moved out along their normals by that deviation (its face centroids
  then lie on the smooth surface, its vertices that far outside): the facets add an error of
  the order of the deviation.  The driven fingers get an
  armature (chains) or a mass (free fingertips) ``driven_inertia`` times the object's, so large
  that contact forces do not disturb them.
* **contacts** (explicit pairs object–fingertip only; nothing else collides): MuJoCo's contacts
  are soft, so pure rolling is approximated by ``condim = 4`` (tangential and torsional friction,
  no rolling friction) for the no-spin models (``pure_rolling``, ``soft_finger``) and
  ``condim = 3`` for the models that allow spin (``rolling``, ``point_with_friction``);
  ``cone = "elliptic"``, ``impratio``, normal and friction ``solref = (solref_factor · dt,
  dampratio)`` (time constant twice the step by default, the smallest MuJoCo keeps stable),
  ``solimp``, ``noslip_iterations`` of the no-slip solver, and a squeeze: each fingertip sphere
  is enlarged by ``squeeze`` × its radius (a fingertip mesh: its vertices moved out along their
  normals by ``squeeze`` × its length scale, besides its deviation: below), so that every
  contact starts with that small interpenetration and carries a normal force for friction to act on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dexkin.exceptions import ArgumentError, MissingDependencyError
from dexkin.grasp.contacts import SurfaceContact
from dexkin.grasp.grasp import Grasp
from dexkin.lie import so3
from dexkin.surfaces import Cylinder, Ellipsoid, Sphere
from dexkin.surfaces.base import Surface
from dexkin.surfaces.mesh import MeshSurface

__all__ = ["ROLLING_CONDIM", "MujocoSettings", "build_mjcf", "contact_condims", "import_mujoco",
           "mesh_asset", "mjcf_numbers", "object_geom"]

F = NDArray[np.float64]

#: Contact models MuJoCo can approximate, with the condim used: no spin (4) or spin allowed (3).
ROLLING_CONDIM: dict[str, int] = {"pure_rolling": 4, "soft_finger": 4, "rolling": 3,
                                  "point_with_friction": 3}


def import_mujoco() -> Any:
    """The ``mujoco`` module (MissingDependencyError when it is not installed)."""
    try:
        import mujoco
    except ImportError:
        raise MissingDependencyError(
            "the MuJoCo replay needs MuJoCo: pip install 'dexkin[mujoco]'") from None
    return mujoco


@dataclass(frozen=True)
class MujocoSettings:
    """The MuJoCo settings of a replay (module docstring); all are reported.

    Attributes:
        dt: time step (s).
        friction: sliding friction coefficient μ of every contact.
        torsional_friction: torsional coefficient (length units) of condim-4 contacts.
        solref_factor: the constraint time constant in steps (solref = (factor · dt, dampratio)).
        dampratio: the constraint damping ratio.
        solimp: MuJoCo's ``(d0, d_width, width)`` impedance (width in length units).
        impratio: friction-to-normal impedance ratio (elliptic cones).
        noslip_iterations: iterations of the no-slip post-processing.
        iterations: main solver iterations; ``tolerance`` its tolerance.
        tolerance: main solver tolerance.
        squeeze: interpenetration at the start, as a fraction of each fingertip radius.
        object_mass: the object's mass (a solid of its shape).
        driven_inertia: armature / mass of the driven fingers relative to the object's mass.
    """

    dt: float = 1e-4
    friction: float = 1.0
    torsional_friction: float = 0.01
    solref_factor: float = 2.0
    dampratio: float = 1.0
    solimp: tuple[float, float, float] = (0.95, 0.99, 0.001)
    impratio: float = 10.0
    noslip_iterations: int = 20
    iterations: int = 100
    tolerance: float = 1e-10
    squeeze: float = 2e-4
    object_mass: float = 0.05
    driven_inertia: float = 1e4

    def __post_init__(self) -> None:
        for name in ("dt", "friction", "solref_factor", "dampratio", "object_mass",
                     "driven_inertia", "impratio"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ArgumentError(f"MujocoSettings.{name} must be a positive number; got {v!r}")
        if not 0 <= self.squeeze < 0.5:
            raise ArgumentError(f"MujocoSettings.squeeze must be in [0, 0.5); got {self.squeeze!r}")
        if self.noslip_iterations < 0 or self.iterations < 1:
            raise ArgumentError("MujocoSettings: iterations must be ≥ 1 and noslip_iterations ≥ 0;"
                                f" got {self.iterations}, {self.noslip_iterations}")

    @property
    def solref(self) -> tuple[float, float]:
        """``(time constant, damping ratio)``."""
        return (self.solref_factor * self.dt, self.dampratio)


# ---------------------------------------------------------------------------- the model

def mjcf_numbers(x: Any) -> str:
    """Numbers as an MJCF attribute value: space-separated ``repr`` floats (exact round trip)."""
    return " ".join(repr(float(v)) for v in np.ravel(x))


def _pos_quat(g: F) -> str:
    q = so3.as_quaternion(g[:3, :3])
    return f'pos="{mjcf_numbers(g[:3, 3])}" quat="{mjcf_numbers(q)}"'


def _vertex_normals(V: F, Fi: NDArray[np.intp]) -> F:
    """``(V, 3)`` unit area-weighted vertex normals of a closed, outward-oriented mesh."""
    fn = np.cross(V[Fi[:, 1]] - V[Fi[:, 0]], V[Fi[:, 2]] - V[Fi[:, 0]])
    n = np.zeros_like(V)
    for j in range(3):
        np.add.at(n, Fi[:, j], fn)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def mesh_asset(name: str, surface: MeshSurface, offset: float = 0.0) -> str:
    """An inline MJCF ``<mesh>`` of the surface's triangle mesh (surface frame).

    Its vertices are moved out along their normals by ``offset`` (a length).
    """
    V, Fi = surface.mesh
    if offset:
        V = V + offset * _vertex_normals(V, Fi)
    faces = " ".join(map(str, np.ravel(Fi)))
    return f'    <mesh name="{name}" vertex="{mjcf_numbers(V)}" face="{faces}"/>'


def object_geom(surface: Surface) -> tuple[str, float, F | None]:
    """(MJCF geom attributes, volume, diagonal inertia per unit mass) of the object's surface.

    A mesh: volume NaN and inertia None (MuJoCo computes them from the asset ``object_mesh``).
    """
    if isinstance(surface, MeshSurface):
        return 'type="mesh" mesh="object_mesh"', float("nan"), None
    if isinstance(surface, Sphere):
        r = float(surface.radius)
        return f'type="sphere" size="{r!r}"', 4 / 3 * math.pi * r**3, np.full(3, 0.4 * r * r)
    if isinstance(surface, Ellipsoid):
        a, b, c = float(surface.a), float(surface.b), float(surface.c)
        inertia = np.array([b * b + c * c, a * a + c * c, a * a + b * b]) / 5
        return (f'type="ellipsoid" size="{mjcf_numbers([a, b, c])}"',
                4 / 3 * math.pi * a * b * c, inertia)
    if isinstance(surface, Cylinder):
        r = float(surface.radius)
        h = 20 * r if surface.half_length is None else float(surface.half_length)
        inertia = np.array([(3 * r * r + 4 * h * h) / 12, (3 * r * r + 4 * h * h) / 12, r * r / 2])
        return f'type="cylinder" size="{mjcf_numbers([r, h])}"', 2 * math.pi * r * r * h, inertia
    raise ArgumentError(f"the MuJoCo replay supports sphere, ellipsoid, spheroid, cylinder "
                        f"and mesh objects; got {type(surface).__name__}")


def contact_condims(grasp: Grasp) -> list[int]:
    """Per contact, the MuJoCo ``condim`` of its model (ArgumentError: not replayable)."""
    out = []
    for k, c in enumerate(grasp.contacts):
        if not isinstance(c, SurfaceContact):
            raise ArgumentError(f"contact {k} ({c.label}) is a point contact: the MuJoCo replay "
                                "needs a spherical finger surface at every contact")
        if c.model.name not in ROLLING_CONDIM:
            raise ArgumentError(
                f"contact {k} ({c.label}) uses the {c.model.name!r} model, which is not a "
                f"rolling motion; the MuJoCo replay reports only motions that can be rolled "
                f"(models: {', '.join(ROLLING_CONDIM)})")
        if not isinstance(c.surface, Sphere | MeshSurface):
            raise ArgumentError(f"contact {k} ({c.label}): the MuJoCo replay supports mesh and "
                                f"spherical finger surfaces only; got {type(c.surface).__name__}")
    for c in grasp.contacts:
        out.append(ROLLING_CONDIM[c.model.name])
    return out


def build_mjcf(grasp: Grasp, object_pose: F, finger_configs: tuple[F, ...],
               settings: MujocoSettings | None = None) -> str:
    """The MJCF text of a grasp at a configuration (module docstring).

    Args:
        grasp: the grasp (fingers: serial chains and free fingertips).
        object_pose: ``(4, 4)`` g_po at the start.
        finger_configs: per finger, θ ``(dof,)`` or a free fingertip's pose ``(4, 4)``.
        settings: the MuJoCo settings (default :class:`MujocoSettings`).

    Raises:
        ArgumentError: for unsupported surfaces, contact models or fingers.
    """
    s = settings or MujocoSettings()
    condim = contact_condims(grasp)
    if grasp.object_surface is None:
        raise ArgumentError("the MuJoCo replay needs the object's surface")
    geom, _, inertia = object_geom(grasp.object_surface)
    m_obj = s.object_mass
    driven = s.driven_inertia * m_obj
    scale = grasp.object_surface.length_scale
    g_os = grasp.object_surface_pose
    assets = []
    if inertia is None:  # a mesh: MuJoCo's inertia of the solid mesh, of mass m_obj
        assert isinstance(grasp.object_surface, MeshSurface)
        assets.append(mesh_asset("object_mesh", grasp.object_surface,
                                  grasp.object_surface.deviation))
        body_mass = [f'      <geom name="object_geom" {geom} {_pos_quat(g_os)} '
                     f'mass="{m_obj!r}"/>']
    else:
        body_mass = [f'      <inertial {_pos_quat(g_os)} mass="{m_obj!r}" diaginertia='
                     f'"{mjcf_numbers(m_obj * inertia)}"/>',
                     f'      <geom name="object_geom" {geom} {_pos_quat(g_os)}/>']
    for k, c in enumerate(grasp.contacts):
        if isinstance(c, SurfaceContact) and isinstance(c.surface, MeshSurface):
            assets.append(mesh_asset(f"contact{k}_mesh", c.surface, c.surface.deviation
                                      + s.squeeze * c.surface.length_scale))
    lines = [
        '<mujoco model="dexkin_replay">',
        f'  <option timestep="{s.dt!r}" gravity="0 0 0" cone="elliptic" impratio='
        f'"{s.impratio!r}" noslip_iterations="{s.noslip_iterations}" iterations='
        f'"{s.iterations}" tolerance="{s.tolerance!r}" integrator="Euler"/>',
        '  <default><geom contype="0" conaffinity="0"/></default>',
        *(["  <asset>", *assets, "  </asset>"] if assets else []),
        "  <worldbody>",
        f'    <body name="object" {_pos_quat(object_pose)}>',
        "      <freejoint name=\"object_free\"/>",
        *body_mass,
        "    </body>",
    ]
    by_finger: dict[str, list[int]] = {}
    for k, c in enumerate(grasp.contacts):
        by_finger.setdefault(c.finger, []).append(k)

    def tip_geoms(indent: str, ks: list[int], g_pre: F | None) -> list[str]:
        out = []
        for k in ks:
            c = grasp.contacts[k]
            assert isinstance(c, SurfaceContact)  # contact_condims: a sphere or a mesh
            g = c.surface_pose if g_pre is None else g_pre @ c.surface_pose
            if isinstance(c.surface, MeshSurface):
                shape = f'type="mesh" mesh="contact{k}_mesh"'
            else:
                assert isinstance(c.surface, Sphere)
                shape = f'type="sphere" size="{float(c.surface.radius) * (1 + s.squeeze)!r}"'
            out.append(f'{indent}<geom name="contact{k}" {shape} {_pos_quat(g)}/>')
        return out

    for i, fin in enumerate(grasp.fingers):
        ks = by_finger.get(fin.name, [])
        tag = f"finger{i}"
        if fin.config_is_pose:  # a free fingertip: a free body
            inertia_f = [driven * scale * scale] * 3
            lines += [f'    <body name="{tag}" {_pos_quat(np.asarray(finger_configs[i]))}>',
                      f'      <freejoint name="{tag}_free"/>',
                      f'      <inertial pos="0 0 0" mass="{driven!r}" '
                      f'diaginertia="{mjcf_numbers(inertia_f)}"/>']
            lines += tip_geoms("      ", ks, None)
            lines.append("    </body>")
            continue
        serial = fin.serial_chain
        if serial is None:
            raise ArgumentError(f"finger {fin.name!r}: the MuJoCo replay supports serial chains "
                                f"and free fingertips; got {type(fin).__name__}")
        chain = serial.full_chain  # every moving joint (mimic joints too), driven by coupling θ
        n = chain.dof
        lines.append(f'    <body name="{tag}_base" {_pos_quat(np.asarray(fin.base))}>')
        on_link: dict[int, list[int]] = {}
        for k in ks:
            lk = grasp.contacts[k].link
            on_link.setdefault(n if lk is None else int(lk), []).append(k)
        # Link 0: the base (fixed).  Tip contacts (link None) are on link n, placed via tip.
        zero = on_link.get(0, [])
        lines += tip_geoms("      ", [k for k in zero if grasp.contacts[k].link is not None], None)
        lines += tip_geoms("      ", [k for k in zero if grasp.contacts[k].link is None],
                           np.asarray(chain.tip))
        indent = "      "
        for j, jt in enumerate(chain.joints):
            kind = "hinge" if jt.type == "revolute" else "slide"
            pos = jt.point if jt.type == "revolute" else np.zeros(3)
            lines += [f'{indent}<body name="{tag}_link{j + 1}" pos="0 0 0">',
                      f'{indent}  <joint name="{tag}_joint{j}" type="{kind}" '
                      f'pos="{mjcf_numbers(pos)}" '
                      f'axis="{mjcf_numbers(jt.axis)}" armature="{driven * scale * scale!r}" '
                      'limited="false"/>',
                      f'{indent}  <inertial pos="0 0 0" mass="{m_obj!r}" diaginertia='
                      f'"{mjcf_numbers([m_obj * scale * scale] * 3)}"/>']
            here = on_link.get(j + 1, [])
            tips = [k for k in here if grasp.contacts[k].link is None]
            others = [k for k in here if grasp.contacts[k].link is not None]
            lines += tip_geoms(indent + "  ", others, None)
            lines += tip_geoms(indent + "  ", tips, np.asarray(chain.tip))
            indent += "  "
        for _ in range(n):
            indent = indent[:-2]
            lines.append(f"{indent}</body>")
        lines.append("    </body>")
    lines.append("  </worldbody>")
    lines.append("  <contact>")
    tc, dr = s.solref
    for k in range(grasp.m):
        mu, tor = s.friction, s.torsional_friction
        lines.append(
            f'    <pair geom1="object_geom" geom2="contact{k}" condim="{condim[k]}" '
            f'friction="{mjcf_numbers([mu, mu, tor, 0.0, 0.0])}" solref="{mjcf_numbers([tc, dr])}" '
            f'solreffriction="{mjcf_numbers([tc, dr])}" solimp="{mjcf_numbers(s.solimp)}"/>')
    lines += ["  </contact>", "</mujoco>"]
    return "\n".join(lines) + "\n"

