"""Named numerical tolerances.

Each tolerance is explained where it is defined.  Functions that make a decision with one of
these take a keyword argument whose default is the constant below, so callers can change it.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "CHART_SINGULAR_MARGIN",
    "CHORD_ANGLE_TOL",
    "CLOSURE_TOL",
    "CONTACT_NEWTON_MAXITER",
    "CONTACT_NEWTON_TOL",
    "EPS",
    "EXACT_CONE_TOL",
    "FEASIBILITY_RTOL",
    "FORCE_CLOSURE_TOL",
    "IK_INITIAL_DAMPING",
    "IK_MAXITER",
    "IK_MAX_DAMPING",
    "IK_MIN_DAMPING",
    "IK_STALL_RTOL",
    "IK_TOL",
    "LP_FEASIBILITY_TOL",
    "MONTANA_SINGULAR_TOL",
    "NEAR_PI_ANGLE",
    "POSE_CONSISTENCY_TOL",
    "QUALITY_FD_STEP",
    "QUATERNION_NORM_TOL",
    "RANK_RTOL",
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

#: so3.log reads the rotation axis from the symmetric part of R when the angle is within this
#: (rad) of π: there θ/sin θ, the scale of the axis read from R − Rᵀ, has a relative error
#: ~ eps/(π − θ), while (R + Rᵀ)/2 − cos θ I = (1 − cos θ) a aᵀ with 1 − cos θ ≈ 2 is well
#: conditioned; at 1e-2 rad the first route still loses only ~2e-14.
NEAR_PI_ANGLE: float = 1e-2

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


#: A grasp state is closed (eq. 5) when ‖log(g_lo(η)⁻¹ g_lo(θ, g_po))‖ (translation in the
#: scenario's length unit and rotation in radians, combined) is at most this, and a contact
#: located from poses touches when its |separation| is at most this times the object's scale.
CLOSURE_TOL: float = 1e-6

#: Floor of the (relative) Levenberg–Marquardt damping: keeps JᵀWJ + λ s I invertible at a
#: singular configuration while biasing a Gauss–Newton step by only ~1e-9 of itself.
IK_MIN_DAMPING: float = 1e-9

#: Relative rank tolerance of dexkin.analysis: σ_i > RANK_RTOL · max(σ_1, 1) counts as non-zero.
#: Jacobians built from poses and contact geometry carry errors near 1e-12 relative; 1e-9 keeps
#: those out of the rank while a genuinely small singular value (a near-singular finger) is kept.
RANK_RTOL: float = 1e-9

#: Inverse kinematics abandons a target when an accepted step lowers the error eᵀWe by less than
#: this fraction of it: the iterate creeps towards a local minimum with non-zero error (a target
#: out of reach), where Gauss–Newton converges only linearly.  Steps towards a reachable target
#: lower the error by large fractions until it is below tolerance.
IK_STALL_RTOL: float = 1e-12

#: Instantaneous kinematics: a residual of eq. (10), (16) or (21) counts as zero when at most
#: FEASIBILITY_RTOL times the size of the data (‖J_oc‖‖Ṽ_oc‖ or ‖J_f‖‖θ̇‖).
FEASIBILITY_RTOL: float = 1e-8

#: Stability LPs (dexkin.stability) ask HiGHS for primal and dual feasibility to this
#: tolerance (its default is 1e-7).  The data are scaled to order 1 (forces per unit total
#: normal force, torques divided by the characteristic length), so this is an absolute error.
LP_FEASIBILITY_TOL: float = 1e-10

#: A grasp is force closure when its margin (the distance of the best internal force to the
#: friction-cone boundaries, per unit total normal force — dimensionless) exceeds this; a margin
#: within ±FORCE_CLOSURE_TOL is "on the boundary".  Ten times the LP's feasibility tolerance,
#: so a grasp exactly on the boundary never counts as force closure by round-off.
FORCE_CLOSURE_TOL: float = 1e-9

#: The exact-cone margin is found by cutting planes; they stop when the LP's upper bound and the
#: exact value at the LP's solution differ by at most this (same units as the margin).
EXACT_CONE_TOL: float = 1e-10

#: The two-contact test of force closure compares the angle between the chord and each inward
#: normal with atan μ; a difference within this (radians) is "on the boundary".
CHORD_ANGLE_TOL: float = 1e-9

#: Step (in chart coordinates, usually radians) of the central finite differences that
#: dexkin.stability.gradient uses for quality measures without an analytic gradient.  The LP
#: and convex-hull measures are accurate to ~1e-10, so the step balances that noise (~1e-5
#: relative) against the O(h²) truncation error (~1e-10).
QUALITY_FD_STEP: float = 1e-5
