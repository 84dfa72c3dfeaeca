"""The analysis numbers beside the viewer's scene (issue 19, item 2).

:func:`view_numbers` computes, at one closed state, what ``dexkin analyze`` reports
(:func:`dexkin.app.report.analyze`, with its defaults), by the same library routines:

* the ranks of G and J_h (eq. 12, :func:`dexkin.analysis.classify`) and of J_oc (eq. 10,
  :func:`~dexkin.analysis.svd_rank`);
* the tests of section 4: manipulable (:func:`~dexkin.analysis.manipulable`) and
  kinematically determined (:func:`~dexkin.analysis.kinematically_determined`) — None with point
  contacts (J_oc undefined);
* force closure and its margin (:func:`dexkin.stability.force_closure`, linearized cones of 8
  edges) and the Ferrari–Canny ε (``epsilon_l1`` of :func:`dexkin.stability.quality`) — None
  with the error's name when they cannot be computed (e.g. no friction data);
* the largest per-contact closure residual (5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dexkin.exceptions import DexkinError
from dexkin.grasp import Grasp, GraspState

__all__ = ["N_EDGES", "ViewNumbers", "view_numbers"]

#: Edges of the linearized friction cones (``dexkin analyze``'s default ``--edges``).
N_EDGES = 8


@dataclass(frozen=True)
class ViewNumbers:
    """The analysis numbers the panel shows (one closed state).

    Attributes:
        rank_G: rank of the grasp map G (eq. 12).
        rank_J_h: rank of the hand Jacobian J_h (eq. 12).
        rank_J_oc: rank of J_oc (eq. 10), None with point contacts.
        manipulable: the test of section 4.1, None with point contacts.
        kinematically_determined: the test of section 4.2, None with point contacts.
        force_closure: None when it cannot be computed (``force_closure_note`` says why).
        margin: the force-closure margin, None likewise.
        epsilon: the Ferrari–Canny ε (L1), None likewise.
        force_closure_note: the reason force closure is not given, or "".
        closure_residual: the largest per-contact closure residual (5).
    """

    rank_G: int
    rank_J_h: int
    rank_J_oc: int | None
    manipulable: bool | None
    kinematically_determined: bool | None
    force_closure: bool | None
    margin: float | None
    epsilon: float | None
    force_closure_note: str
    closure_residual: float

    def as_markdown(self) -> str:
        """The panel's text."""
        def yn(b: bool | None) -> str:
            return "—" if b is None else ("yes" if b else "no")

        def num(x: float | None) -> str:
            return "—" if x is None else f"{x:.4g}"
        fc = (f"— ({self.force_closure_note})" if self.force_closure is None
              else yn(self.force_closure))
        return "\n".join([
            f"- rank G: **{self.rank_G}**, rank J_h: **{self.rank_J_h}**, rank J_oc: **"
            f"{'—' if self.rank_J_oc is None else self.rank_J_oc}**",
            f"- manipulable (4.1): **{yn(self.manipulable)}**",
            f"- kinematically determined (4.2): **{yn(self.kinematically_determined)}**",
            f"- force closure: **{fc}**, margin: **{num(self.margin)}**, ε: "
            f"**{num(self.epsilon)}**",
            f"- closure residual: {self.closure_residual:.3g}"])


def view_numbers(grasp: Grasp, state: GraspState, rank_tol: float | None = None) -> ViewNumbers:
    """The panel's numbers at an unbatched state, by the library's routines (module docstring).

    Args:
        grasp: the grasp.
        state: the state.
        rank_tol: absolute rank tolerance (None: the default of :mod:`dexkin.analysis.linalg`).
    """
    from dexkin.analysis import classify, kinematically_determined, manipulable, svd_rank
    from dexkin.stability import force_closure, quality

    kin = grasp.kinematics(state)
    c = classify(kin.G, kin.J_h, rank_tol)
    r_oc = man = det = None
    if not len(grasp.layout.point_contacts):
        J_oc = kin.J_oc
        r_oc = int(svd_rank(J_oc, rank_tol, name="J_oc").rank)
        man = bool(manipulable(J_oc, kin.J_f, rank_tol).manipulable)
        det = bool(kinematically_determined(J_oc, kin.J_f, rank_tol).determined)
    fc = margin = eps = None
    note = ""
    try:
        res = force_closure(kin, n_edges=N_EDGES)
        eps = float(quality(kin, ("epsilon_l1",), n_edges=N_EDGES)["epsilon_l1"])
        fc, margin = bool(res.force_closure), float(res.margin)
    except DexkinError as exc:
        note = type(exc).__name__
    return ViewNumbers(int(c.rank_G), int(c.rank_J_h), r_oc, man, det, fc, margin, eps, note,
                       float(np.max(kin.closure_residual, initial=0.0)))
