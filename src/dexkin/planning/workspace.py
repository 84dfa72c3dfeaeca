"""The workspace check: a goal object pose out of the fingers' reach is refused at once.

For a serial chain of revolute and prismatic joints, every point x of the contact link's
surface satisfies, whatever the joint values (module :mod:`dexkin.fingers.chain`'s product of
exponentials ``exp(ξ_1 q_1) ··· exp(ξ_k q_k) g0``),

    ‖x(q) − a_1‖ ≤ D_1,   D_{k+1} = ρ_f,
    D_j = D_{j+1} + ‖a_{j+1} − a_j‖   (revolute j: a rotation about an axis through a_j keeps
                                       distances to a_j),
    D_j = D_{j+1} + d_j, a_j = a_{j+1} (prismatic j: a translation by at most d_j),

with a_j a point of joint j's axis at q = 0 (in the finger's base frame), a_{k+1} the finger
surface's origin at q = 0 and ρ_f the finger surface's :attr:`~dexkin.surfaces.Surface.
bounding_radius`.  Joint ranges are not used (the bound is conservative) except to bound the
travel d_j of a prismatic joint.  The contact point also lies within ``ρ_o`` of the object's
origin (the object surface's bounding radius plus the offset of its frame), so a goal pose whose
origin is farther than ``D_1 + ρ_o`` from ``a_1`` cannot keep that contact.  Contacts on
fingers that are not serial chains, on unbounded surfaces (planes, infinite cylinders,
parametric charts) or with an unbounded prismatic joint are not judged.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from dexkin.grasp.contacts import SurfaceContact
from dexkin.grasp.grasp import Grasp
from dexkin.planning.goal import Goal

__all__ = ["FingerReach", "contact_reach", "workspace_conflict"]

F = NDArray[np.float64]

#: A screw whose ‖ω‖ is below this is a prismatic joint.
PRISMATIC_OMEGA = 1e-12


class FingerReach(NamedTuple):
    """A bound on where one contact's finger-surface points can be.

    Attributes:
        anchor_palm: ``(3,)`` the point a_1 (palm frame).
        radius: D_1: every point of the contact's finger surface is within it of the anchor.
    """

    anchor_palm: F
    radius: float


def contact_reach(grasp: Grasp, k: int) -> FingerReach | None:
    """The reach bound of contact k (module docstring), or None where it is not judged."""
    c = grasp.contacts[k]
    if not isinstance(c, SurfaceContact):
        return None
    fin = grasp.finger(c.finger)
    chain = fin.chain_arrays(c.link)
    rho_f = c.surface.bounding_radius
    if chain is None or rho_f is None:
        return None
    g_surface = chain.g0 @ c.surface_pose  # the finger surface's frame at q = 0 (base frame)
    anchor = g_surface[:3, 3]
    D = float(rho_f)
    reach_theta = np.max(np.abs(np.asarray(fin.joint_limits, dtype=np.float64)), axis=-1)
    for j in range(chain.screws.shape[0] - 1, -1, -1):
        v, w = chain.screws[j, :3], chain.screws[j, 3:]
        nw = float(np.linalg.norm(w))
        if nw < PRISMATIC_OMEGA:
            used = chain.coupling[j] != 0  # the inputs this joint's value q_j moves with
            if not np.all(np.isfinite(reach_theta[used])):
                return None  # an unlimited prismatic joint: no bound
            D += float(np.linalg.norm(v)) * float(np.abs(chain.coupling[j, used])
                                                  @ reach_theta[used])
        else:
            a = np.cross(w, v) / nw**2  # the point of the axis nearest the base origin
            D += float(np.linalg.norm(anchor - a))
            anchor = a
    anchor_palm = chain.base[:3, :3] @ anchor + chain.base[:3, 3]
    return FingerReach(anchor_palm, D)


def workspace_conflict(grasp: Grasp, goal: Goal) -> str:
    """Why the goal object pose is out of some contact's reach ("" when none is known).

    Args:
        grasp: the grasp.
        goal: the goal (judged only when it has an object pose).
    """
    if goal.object_pose is None or grasp.object_surface is None:
        return ""
    rho = grasp.object_surface.bounding_radius
    if rho is None:
        return ""
    rho_o = float(rho) + float(np.linalg.norm(grasp.object_surface_pose[:3, 3]))
    p_goal = goal.object_pose[:3, 3]
    for k, c in enumerate(grasp.contacts):
        reach = contact_reach(grasp, k)
        if reach is None:
            continue
        dist = float(np.linalg.norm(p_goal - reach.anchor_palm))
        if dist > reach.radius + rho_o:
            return (f"the goal puts the object out of reach of finger {c.finger!r} (contact "
                    f"{k}): its origin would be {dist:.4g} from the finger's first joint "
                    f"axis, farther than the finger's reach {reach.radius:.4g} plus the object's "
                    f"radius {rho_o:.4g} (workspace check)")
    return ""
