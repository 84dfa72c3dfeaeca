"""Named numerical tolerances.

Each tolerance is explained where it is defined.  Functions that make a decision with one of
these take a keyword argument whose default is the constant below, so callers can change it.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "CHART_SINGULAR_MARGIN",
    "CONTACT_NEWTON_MAXITER",
    "CONTACT_NEWTON_TOL",
    "EPS",
    "IK_INITIAL_DAMPING",
    "IK_MAXITER",
    "IK_MAX_DAMPING",
    "IK_TOL",
    "MONTANA_SINGULAR_TOL",
    "POSE_CONSISTENCY_TOL",
    "QUATERNION_NORM_TOL",
    "ROTATION_TOL",
    "SMALL_ANGLE",
]

#: Machine epsilon of float64.
EPS: float = float(np.finfo(np.float64).eps)

#: Below this rotation angle (rad) exp/log/Jacobians use Taylor series instead of the closed
#: forms, whose coefficients ((θ − sin θ)/θ³, (1 − (θ/2) cot(θ/2))/θ², ...) lose precision to
#: cancellation (relative error ~ eps/θ²).  The series keep terms up to θ⁶, so at 1e-2 rad their
#: truncation error is below 1e-17; the closed forms above it lose at most ~1e-11 relative on
#: coefficients that multiply (ω^)² ~ θ², i.e. ~1e-15 absolute.
SMALL_ANGLE: float = 1e-2

#: Allowed deviation of ‖q‖ from 1 for a quaternion given as a rotation.  Inputs off by more
#: are rejected (they are almost certainly not rotations); inputs within are renormalised.
QUATERNION_NORM_TOL: float = 1e-6

#: Allowed ‖RᵀR − I‖_max for a matrix given as a rotation.
ROTATION_TOL: float = 1e-6

#: Charts refuse points whose distance (in chart coordinates) to a singular curve of the chart
#: (a pole of a sphere chart, say) is below this margin: the Gauss frame there is ill-conditioned
#: (cond ~ 1/margin) and exactly at the pole it does not exist.
CHART_SINGULAR_MARGIN: float = 1e-6

#: |det(K_f + K̃_o)| below this (relative to the curvature scale, see contact.montana) means
#: Montana's equations are singular: the contact point is not determined by the motion.
MONTANA_SINGULAR_TOL: float = 1e-10

#: Convergence tolerance (length units, and radians for normals) of the contact-location
#: Newton iteration, and its iteration cap.
CONTACT_NEWTON_TOL: float = 1e-12
CONTACT_NEWTON_MAXITER: int = 50

#: A given η is consistent with given poses when ‖log(g_fo(η)⁻¹ g_fo)‖ is below this.
POSE_CONSISTENCY_TOL: float = 1e-8

#: Inverse kinematics stops when the (weighted) pose error ‖e‖, e = (position error in link
#: axes, rotation vector of R_linkᵀ R_target), is below this.  Positions of order 1 are
#: represented to ~1e-16, so 1e-10 is reached in a few Gauss–Newton steps yet is far below any
#: physical tolerance.
IK_TOL: float = 1e-10

#: Iteration cap of the inverse-kinematics Levenberg–Marquardt loop (each iteration is one
#: forward-kinematics and Jacobian evaluation of the whole batch).
IK_MAXITER: int = 100

#: Initial Levenberg–Marquardt damping, relative to the mean diagonal of JᵀWJ: small enough that
#: the first step is almost a Gauss–Newton step, large enough to regularise a singular JᵀWJ
#: (an outstretched arm).
IK_INITIAL_DAMPING: float = 1e-3

#: A target whose damping has grown past this (relative) value is abandoned: every step of size
#: above ~1e-10 of the gradient step increased the error, i.e. θ is a local minimum of the error.
IK_MAX_DAMPING: float = 1e10
