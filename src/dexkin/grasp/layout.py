"""A grasp compiled once into arrays: :class:`GraspLayout`, the input of the batched kinematics.

Everything about a :class:`~dexkin.grasp.Grasp` that does not depend on its state — sizes, the
contact-to-finger maps and column blocks, each contact's chain as padded screw arrays, the
surfaces grouped for batched evaluation, the fixed frames, the contact models' J_gc kinds and
wrench rows — is computed here once (``Grasp.layout`` caches it) and read by the one batched
implementation of the kinematics, :mod:`dexkin.grasp.batched`, behind both
:class:`~dexkin.grasp.GraspKinematics` (the validated reference front) and
:class:`~dexkin.fast.CompiledGrasp` (the lean batched front); the compiled kernel of
:mod:`dexkin.fast` is fed from the same arrays.

Sizes: m contacts, n finger velocity inputs (Σ dof), ``n_max`` the longest chain moving a
contact's link, CDOF = Σ dim η̇_gc (eq. 11), W = Σ k_i the wrench components (columns of G).
Frames as in docs/conventions.md: P the palm, l_i the link carrying contact i, b_i its finger's
base, s_i its finger surface's frame, O the object, S_o the object surface's frame, C_f the
contact frame on the finger (z into the object).  Every array is read-only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, cast

import numpy as np
from numpy.typing import NDArray

from dexkin._validation import short_repr
from dexkin.contact.models import JGC_KINDS, ContactModel, JgcKind
from dexkin.contact.pair import ContactPair
from dexkin.exceptions import ArgumentError
from dexkin.lie import se3
from dexkin.surfaces.base import Surface

if TYPE_CHECKING:
    from dexkin.fingers import Finger
    from dexkin.grasp.contacts import SurfaceContact
    from dexkin.grasp.grasp import Grasp

__all__ = ["FingerKind", "GraspLayout", "SurfaceGroup"]

F = NDArray[np.float64]
Ix = NDArray[np.intp]

#: How the batched kinematics moves a finger's contact links: ``"chain"`` by the product of
#: exponentials of :meth:`~dexkin.fingers.Finger.chain_arrays` (serial chains, URDF fingers),
#: ``"pose"`` when the configuration is the link's pose and the inputs its body twist
#: (:attr:`~dexkin.fingers.Finger.config_is_pose`: J = I₆; free fingertips), ``"method"``
#: through the finger's own ``forward_kinematics`` / ``body_jacobian`` (any other Finger).
FingerKind = Literal["chain", "pose", "method"]


@dataclass(frozen=True, eq=False)
class SurfaceGroup:
    """Contacts whose surfaces are equal (same class and parameters): one batched call.

    Attributes:
        surface: the surface (the first contact's).
        contacts: ``(k,)`` indices of the contacts in the group (into the grasp's contacts).
        positions: ``(k,)`` the same contacts' positions among the surface contacts
            (:attr:`GraspLayout.surface_contacts`).
        all_in_order: True when the group is every surface contact, in order (then no gather
            or scatter is needed).
    """

    surface: Surface
    contacts: Ix
    positions: Ix
    all_in_order: bool


def _read_only(a: object, dtype: type = np.float64) -> Any:
    out: NDArray[Any] = np.array(a, dtype=dtype)
    out.flags.writeable = False
    return out


def _value_key(v: object) -> object:
    """A hashable key equal for equal parameter values (TypeError for other kinds of value)."""
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    if isinstance(v, np.ndarray):
        return ("ndarray", v.dtype.str, v.shape, v.tobytes())
    if isinstance(v, (tuple, list)):
        return (type(v).__name__, tuple(_value_key(x) for x in v))
    raise TypeError(type(v).__name__)


def _surface_key(s: Surface) -> object:
    """Equal surfaces (same class and parameters) share a key; others fall back to identity."""
    try:
        return (type(s), tuple(sorted((k, _value_key(v)) for k, v in vars(s).items())))
    except TypeError:
        return (type(s), id(s))


def _group_surfaces(surfaces: list[Surface], contacts: list[int]) -> tuple[SurfaceGroup, ...]:
    keys: dict[object, list[int]] = {}
    first: dict[object, Surface] = {}
    for pos, s in enumerate(surfaces):
        key = _surface_key(s)
        keys.setdefault(key, []).append(pos)
        first.setdefault(key, s)
    n = len(surfaces)
    return tuple(SurfaceGroup(first[key], _read_only([contacts[p] for p in ix], np.intp),
                              _read_only(ix, np.intp), ix == list(range(n)))
                 for key, ix in keys.items())


def _jgc_stacks(kinds: list[JgcKind]) -> tuple[Ix, ...]:
    """Positions of the built-in J_gc kinds (not montana, custom), grouped in first-seen order."""
    stacks: dict[str, list[int]] = {}
    for j, kind in enumerate(kinds):
        if kind not in ("montana", "custom"):
            stacks.setdefault(kind, []).append(j)
    return tuple(_read_only(js, np.intp) for js in stacks.values())


def _finger_kind(fin: Finger, link: int | None) -> FingerKind:
    if fin.chain_arrays(link) is not None:
        return "chain"
    return "pose" if fin.config_is_pose else "method"


@dataclass(frozen=True, eq=False)
class GraspLayout:
    """The state-independent arrays of a grasp (module docstring).  Build with :meth:`from_grasp`.

    Sizes and column maps:

    Attributes:
        m: number of contacts.
        n: number of finger velocity inputs (columns of J_f and J_h; 6 per free fingertip).
        cdof: CDOF (eq. 11): columns of J_oc after the first 6.
        dims: ``(m,)`` dim η̇_gc of each contact's model.
        wrench_dims: ``(m,)`` k_i, the wrench components contact i transmits.
        gc_columns: per contact, its columns of J_oc and J_d (``6 + Σ_{j<i} d_j`` onwards).
        wrench_columns: per contact, its columns of G (= rows of J_h).
        fingers: the fingers, in the grasp's order.
        finger_names: their names.
        finger_dofs: ``dof`` of each finger.
        finger_kinds: :data:`FingerKind` of each finger (of its first contact's link).
        contact_finger: ``(m,)`` index of each contact's finger.
        finger_columns: per contact, its finger's columns of θ̇ (a slice of ``0..n``).
        column_indices: per contact, the same columns as an index array ``(dof_i,)``.
        links: per contact, the link carrying it (None: the fingertip).
        contact_kinds: :data:`FingerKind` per contact.
        block_diagonal: one contact per finger used, so J_f is block diagonal (the paper's
            case) and its SVD the union of the blocks'.
        uniform_blocks: every contact's finger has the same number of columns.

    Chains (contacts of ``"chain"`` kind; zeros and identities for the others):

    Attributes:
        chain_contacts: ``(m_c,)`` the contacts on chains, in order.
        n_max: the longest chain (joints moving a contact's link; 0 without chains).
        chain_joints: ``(m,)`` k_i, the joints moving contact i's link.
        screws: ``(m, n_max, 6)`` the joint screws ξ = (v, ω) of each contact's chain in its
            finger's base frame b_i at θ = 0, padded with zero screws (``exp(0) = I``).
        coupling: ``(m, n_max, n)`` joint value j of contact i's chain = ``coupling[i, j] · θ``
            (the finger's column block and, for URDF fingers, the mimic coupling).
        chain_coupling: per contact, the finger-local coupling ``(k_i, dof_i)`` when it is not
            the identity rows (mimic joints), else None.
        g0: ``(m, 4, 4)`` g_{b_i l_i}(0), the link's frame at θ = 0 in the base.
        base: ``(m, 4, 4)`` g_{P b_i}, the finger's base in the palm.
        chain_screws: ``(m_c, n_max, 6)``, chain_g0 and chain_base ``(m_c, 4, 4)``: the same
            for the chain contacts only; chain_live: ``(n_max, m_c)`` joint j moves chain c;
            chain_full: per joint j, whether it moves every chain; chain_uniform: every chain
            has the same number of joints and no coupling; chain_k, chain_finger and
            chain_dofs: per chain contact, k_i, its finger's index and that finger's dof
            (Python ints).

    Surfaces and frames:

    Attributes:
        has_surface: ``(m,)`` True for surface contacts (η defined).
        surface_contacts: ``(m_s,)`` the surface contacts, in order; the batched contact
            geometry is stacked over them.
        surface_index: ``(m,)`` each contact's position among the surface contacts (−1 for a
            point contact).
        point_contacts: ``(m − m_s,)`` the point contacts.
        object_charts: per contact, the chart of the object's surface its α_o is on (its
            ``object_chart`` or the grasp's object surface; None for point contacts).
        finger_surfaces: per contact, its finger surface (None for point contacts).
        object_groups: surface contacts grouped by equal object charts.
        finger_groups: surface contacts grouped by equal finger surfaces.
        pairs: per contact, its :class:`~dexkin.contact.ContactPair` (None for point contacts).
        surface_pose: ``(m, 4, 4)`` g_{l_i s_i}, the finger surface's frame in the link
            (identity for point contacts).
        object_surface_pose: ``(4, 4)`` g_{O S_o}, the object surface's frame in the object.
        Ad_object_surface: ``(6, 6)`` Ad_{g_{O S_o}}, which takes J_c to the object frame.
        point_frames: ``(m, 4, 4)`` g_{l_i C_f} of point contacts, fixed on the link
            (identity for surface contacts, whose frame moves with α_f).
        plain_geometry: every surface (object charts and finger surfaces) computes its
            geometry with :meth:`Surface.geometry <dexkin.surfaces.Surface.geometry>` itself
            (from its derivatives by :func:`~dexkin.surfaces.geometry.gauss_frame_geometry`),
            so the lean path may evaluate both sides of every contact in one call.

    Contact models:

    Attributes:
        models: per contact, its :class:`~dexkin.contact.ContactModel`.
        jgc_kinds: per contact, its model's :attr:`~dexkin.contact.ContactModel.jgc_kind`.
        jgc_codes: ``(m,)`` the kinds as codes (index in :data:`~dexkin.contact.JGC_KINDS`).
        constraint_matrices: per contact, ``H_i (k_i, 6)``: the V_c components the model
            holds at zero (rows of I₆; ``H_iᵀ`` is the wrench basis, eq. 12).
        wrench_rows: per contact, ``(k_i,)`` the indices of those components.
        jgc_singles: positions among the surface contacts of the contacts whose J_gc is
            evaluated one at a time (``montana`` and ``custom`` models), in order.
        jgc_stacks: the other surface contacts' positions grouped by J_gc kind
            (``(g,)`` each, in first-seen order): one stacked evaluation per group.
    """

    m: int
    n: int
    cdof: int
    dims: tuple[int, ...]
    wrench_dims: tuple[int, ...]
    gc_columns: tuple[slice, ...]
    wrench_columns: tuple[slice, ...]
    fingers: tuple[Finger, ...]
    finger_names: tuple[str, ...]
    finger_dofs: tuple[int, ...]
    finger_kinds: tuple[FingerKind, ...]
    contact_finger: Ix
    finger_columns: tuple[slice, ...]
    column_indices: tuple[Ix, ...]
    links: tuple[int | None, ...]
    contact_kinds: tuple[FingerKind, ...]
    block_diagonal: bool
    uniform_blocks: bool
    chain_contacts: Ix
    n_max: int
    chain_joints: Ix
    screws: F
    coupling: F
    chain_coupling: tuple[F | None, ...]
    g0: F
    base: F
    chain_screws: F
    chain_g0: F
    chain_base: F
    chain_live: NDArray[np.bool_]
    chain_full: tuple[bool, ...]
    chain_uniform: bool
    chain_k: tuple[int, ...]
    chain_finger: tuple[int, ...]
    chain_dofs: tuple[int, ...]
    has_surface: NDArray[np.bool_]
    surface_contacts: Ix
    surface_index: Ix
    point_contacts: Ix
    object_charts: tuple[Surface | None, ...]
    finger_surfaces: tuple[Surface | None, ...]
    object_groups: tuple[SurfaceGroup, ...]
    finger_groups: tuple[SurfaceGroup, ...]
    pairs: tuple[ContactPair | None, ...]
    surface_pose: F
    object_surface_pose: F
    Ad_object_surface: F
    point_frames: F
    models: tuple[ContactModel, ...]
    jgc_kinds: tuple[JgcKind, ...]
    jgc_codes: Ix
    constraint_matrices: tuple[F, ...]
    wrench_rows: tuple[Ix, ...]
    jgc_singles: tuple[int, ...]
    jgc_stacks: tuple[Ix, ...]
    plain_geometry: bool

    @classmethod
    def from_grasp(cls, grasp: Grasp) -> GraspLayout:
        """Compile ``grasp`` (its fingers, contacts and object surface; not its state).

        Raises:
            ArgumentError: ``grasp`` is not a :class:`~dexkin.grasp.Grasp`.
        """
        from dexkin.grasp.grasp import Grasp

        if not isinstance(grasp, Grasp):
            raise ArgumentError(f"GraspLayout.from_grasp needs a Grasp; got "
                                f"{type(grasp).__name__} {short_repr(grasp)}")
        fingers, contacts = grasp.fingers, grasp.contacts
        m, n = len(contacts), int(sum(f.dof for f in fingers))
        index = {f.name: i for i, f in enumerate(fingers)}
        offsets = np.cumsum([0] + [f.dof for f in fingers])
        fcols = [slice(int(offsets[i]), int(offsets[i + 1])) for i in range(len(fingers))]
        cf = [index[c.finger] for c in contacts]
        kinds = [_finger_kind(fingers[cf[k]], c.link) for k, c in enumerate(contacts)]
        first_kind: dict[int, FingerKind] = {}
        for k in range(m):
            first_kind.setdefault(cf[k], kinds[k])
        finger_kinds = tuple(first_kind.get(i, _finger_kind(f, None))
                             for i, f in enumerate(fingers))
        # Chains, padded to the longest one.
        arrays = [fingers[cf[k]].chain_arrays(c.link) if kinds[k] == "chain" else None
                  for k, c in enumerate(contacts)]
        n_max = max((a.screws.shape[0] for a in arrays if a is not None), default=0)
        screws = np.zeros((m, n_max, 6))
        coupling = np.zeros((m, n_max, n))
        g0 = np.broadcast_to(np.eye(4), (m, 4, 4)).copy()
        base = np.broadcast_to(np.eye(4), (m, 4, 4)).copy()
        joints = np.zeros(m, dtype=np.intp)
        local: list[F | None] = [None] * m
        for k, a in enumerate(arrays):
            if a is None:
                continue
            nk = a.screws.shape[0]
            joints[k] = nk
            screws[k, :nk] = a.screws
            coupling[k, :nk, fcols[cf[k]]] = a.coupling
            g0[k], base[k] = a.g0, a.base
            if not np.array_equal(a.coupling, np.eye(nk, a.coupling.shape[1])):
                local[k] = _read_only(a.coupling)
        chain = [k for k in range(m) if kinds[k] == "chain"]
        # Surfaces and frames.
        has = [c.has_surface for c in contacts]
        surf = [k for k in range(m) if has[k]]
        sc = [cast("SurfaceContact", c) for c in contacts]  # read only where has_surface
        ocharts = tuple((sc[k].object_chart or grasp.object_surface) if has[k] else None
                        for k in range(m))
        fsurfs = tuple(sc[k].surface if has[k] else None for k in range(m))
        sp = np.array([sc[k].surface_pose if has[k] else np.eye(4) for k in range(m)])
        pf = np.array([np.eye(4) if has[k] else c.frame_in_link()
                       for k, c in enumerate(contacts)])
        pairs = tuple(ContactPair(ocharts[k], fsurfs[k]) if has[k] else None  # type: ignore
                      for k in range(m))
        osp = np.array(grasp.object_surface_pose, dtype=np.float64)
        # Contact models.
        models = tuple(c.model for c in contacts)
        dims = tuple(md.dim for md in models)
        H = tuple(md.constraint_matrix() for md in models)
        wdims = tuple(h.shape[0] for h in H)
        gc_ofs = np.cumsum((6,) + dims)
        w_ofs = np.cumsum((0,) + wdims)
        names = [c.finger for c in contacts]
        col_idx = tuple(_read_only(np.arange(fcols[cf[k]].start, fcols[cf[k]].stop), np.intp)
                        for k in range(m))
        return cls(
            m=m, n=n, cdof=int(sum(dims)), dims=dims, wrench_dims=wdims,
            gc_columns=tuple(slice(int(gc_ofs[k]), int(gc_ofs[k + 1])) for k in range(m)),
            wrench_columns=tuple(slice(int(w_ofs[k]), int(w_ofs[k + 1])) for k in range(m)),
            fingers=tuple(fingers),
            finger_names=tuple(f.name for f in fingers),
            finger_dofs=tuple(f.dof for f in fingers),
            finger_kinds=finger_kinds,
            contact_finger=_read_only(cf, np.intp),
            finger_columns=tuple(fcols[cf[k]] for k in range(m)),
            column_indices=col_idx,
            links=tuple(c.link for c in contacts),
            contact_kinds=tuple(kinds),
            block_diagonal=len(set(names)) == len(names),
            uniform_blocks=len({len(c) for c in col_idx}) == 1,
            chain_contacts=_read_only(chain, np.intp),
            n_max=n_max,
            chain_joints=_read_only(joints, np.intp),
            screws=_read_only(screws), coupling=_read_only(coupling),
            chain_coupling=tuple(local),
            g0=_read_only(g0), base=_read_only(base),
            chain_screws=_read_only(screws[chain]),
            chain_g0=_read_only(g0[chain]), chain_base=_read_only(base[chain]),
            chain_live=_read_only(np.arange(n_max)[:, None] < joints[chain][None, :],
                                  np.bool_),
            chain_full=tuple(bool(np.all(joints[chain] > j)) for j in range(n_max)),
            chain_uniform=len({int(joints[k]) for k in chain}) <= 1
            and all(local[k] is None for k in chain),
            chain_k=tuple(int(joints[k]) for k in chain),
            chain_finger=tuple(cf[k] for k in chain),
            chain_dofs=tuple(fingers[cf[k]].dof for k in chain),
            has_surface=_read_only(has, np.bool_),
            surface_contacts=_read_only(surf, np.intp),
            surface_index=_read_only([surf.index(k) if has[k] else -1 for k in range(m)],
                                     np.intp),
            point_contacts=_read_only([k for k in range(m) if not has[k]], np.intp),
            object_charts=ocharts,
            finger_surfaces=fsurfs,
            object_groups=_group_surfaces([ocharts[k] for k in surf], surf),  # type: ignore
            finger_groups=_group_surfaces([fsurfs[k] for k in surf], surf),  # type: ignore
            pairs=pairs,
            surface_pose=_read_only(sp), object_surface_pose=_read_only(osp),
            Ad_object_surface=_read_only(se3.adjoint(osp)),
            point_frames=_read_only(pf),
            models=models,
            jgc_kinds=tuple(md.jgc_kind for md in models),
            jgc_codes=_read_only([JGC_KINDS.index(md.jgc_kind) for md in models], np.intp),
            constraint_matrices=tuple(_read_only(h) for h in H),
            wrench_rows=tuple(_read_only(np.flatnonzero(h.any(axis=0)), np.intp)
                              for h in H),
            jgc_singles=tuple(j for j, k in enumerate(surf)
                              if models[k].jgc_kind in ("montana", "custom")),
            jgc_stacks=_jgc_stacks([models[k].jgc_kind for k in surf]),
            plain_geometry=all(type(s).geometry is Surface.geometry
                               for s in (*ocharts, *fsurfs) if s is not None),
        )

