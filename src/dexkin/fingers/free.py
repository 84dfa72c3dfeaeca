"""A free-floating fingertip: six velocity inputs, the fingertip's own body twist.

In the paper's Section 3 example the fingertips are spheres moved freely: the "joint velocity"
of finger i is its body twist ``V_{pf_i}``, so ``J_{pf_i} = I₆``.  The configuration is the pose
``g_palm_tip`` itself, not a vector of joint angles.
"""

from __future__ import annotations

import operator

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._numerics import IK_TOL
from dexkin._validation import as_float, as_float_array, broadcast_batch, guard_numerics
from dexkin.exceptions import ChainDefinitionError
from dexkin.fingers.finger import Finger
from dexkin.lie import se3

__all__ = ["FreeFinger"]

F = NDArray[np.float64]


class FreeFinger(Finger):
    """A 6-DOF floating fingertip whose joint velocity is its body twist ``(v, ω)``.

    Configurations are poses ``g_palm_tip`` ``(..., 4, 4)``; ``dof = 6``; the joints are
    unlimited.  Links: 0 is the palm itself (constant identity pose, zero Jacobian); 1 and None
    are the fingertip.

    Args:
        name: the finger's name.
    """

    def __init__(self, name: str = "free_finger") -> None:
        self.name = str(name)
        base = np.eye(4)
        base.flags.writeable = False
        self._base = base
        limits = np.tile([-np.inf, np.inf], (6, 1))
        limits.flags.writeable = False
        self._limits = limits

    @property
    def dof(self) -> int:
        """6: the components of the body twist."""
        return 6

    @property
    def num_links(self) -> int:
        """2: the palm (link 0) and the fingertip (link 1)."""
        return 2

    @property
    def base(self) -> F:
        """``(4, 4)`` identity: the finger's base is the palm."""
        return self._base

    @property
    def config_shape(self) -> tuple[int, ...]:
        """``(4, 4)``: a configuration is the fingertip pose."""
        return (4, 4)

    @property
    def joint_limits(self) -> F:
        """``(6, 2)`` all ``(−inf, inf)``."""
        return self._limits

    def _link(self, link: object) -> int:
        if link is None:
            return 1
        try:
            if isinstance(link, bool):
                raise TypeError
            k = operator.index(link)  # type: ignore[arg-type]
        except TypeError:
            k = -1
        if k not in (0, 1):
            raise ChainDefinitionError(
                f"link must be None or 1 (the fingertip) or 0 (the palm) for free finger "
                f"{self.name!r}; got {link!r}")
        return k

    def _check_config(self, theta: ArrayLike) -> F:
        return se3.check_transform(theta, "pose")

    # ------------------------------------------------------------------ kind-specific behaviour

    @property
    def config_is_pose(self) -> bool:
        """True: a configuration is the fingertip pose ``g_palm_tip``."""
        return True

    def check_contact_link(self, link: object, label: str | None = None) -> None:
        """A contact on a free fingertip is on its one link: None or 1.

        Raises:
            ChainDefinitionError: for any other link (message prefixed by ``label``, default
                the finger).
        """
        if link not in (None, 1):
            where = f"free finger {self.name!r}" if label is None else label
            raise ChainDefinitionError(f"{where}: a free fingertip has one link (None or 1); "
                                       f"got link {link!r}")

    def check_config(self, config: ArrayLike, label: str | None = None) -> F:
        """A pose ``(..., 4, 4)``, validated (default label ``"pose of free finger '<name>'"``).

        Raises:
            InvalidRotationError: when it is not a rigid transform.
            ShapeError: when it is not ``(..., 4, 4)``.
        """
        return se3.check_transform(config, f"pose of free finger {self.name!r}"
                                   if label is None else label)

    def advance(self, config: F, increment: F) -> F:
        """``g · exp(ξ)``: the pose moved by the body twist increment ξ ``(..., 6)``."""
        return config @ se3.exp(increment)

    def config_for_link_pose(self, g_palm_link: ArrayLike, link: int | None = None, *,
                             tol: float = IK_TOL, theta0: ArrayLike | None = None) -> F:
        """The pose itself (the configuration is the fingertip pose; tol and theta0 unused).

        Raises:
            ChainDefinitionError: for a link other than None or 1.
        """
        self.check_contact_link(link)
        return np.asarray(g_palm_link, dtype=np.float64)

    @guard_numerics
    def forward_kinematics(self, theta: ArrayLike, link: int | None = None) -> F:
        """The pose itself: ``(..., 4, 4) -> (..., 4, 4)`` (identity for link 0).

        Raises:
            InvalidRotationError: when the pose is not a rigid transform.
            ShapeError: when it is not ``(..., 4, 4)``.
        """
        g = self._check_config(theta)
        if self._link(link) == 0:
            return np.broadcast_to(np.eye(4), g.shape).copy()
        return g.copy()

    @guard_numerics
    def body_jacobian(self, theta: ArrayLike, link: int | None = None) -> F:
        """``I₆`` broadcast to ``(..., 6, 6)`` (zeros for link 0)."""
        g = self._check_config(theta)
        eye = np.eye(6) if self._link(link) == 1 else np.zeros((6, 6))
        return np.broadcast_to(eye, g.shape[:-2] + (6, 6)).copy()

    @guard_numerics
    def integrate(self, theta: ArrayLike, theta_dot: ArrayLike, dt: float = 1.0) -> F:
        """``g · exp(V dt)``: the pose reached moving at constant body twist V for dt."""
        g = self._check_config(theta)
        V = as_float_array(theta_dot, (6,), "theta_dot")
        broadcast_batch((g, 2), (V, 1), names=("pose", "theta_dot"))
        return g @ se3.exp(V * as_float(dt, "dt"))

    @guard_numerics
    def within_limits(self, theta: ArrayLike, *, tol: float = 0.0) -> NDArray[np.bool_]:
        """All True ``(...)``: a free fingertip has no limits (the pose is validated)."""
        g = self._check_config(theta)
        as_float(tol, "tol", nonnegative=True)
        return np.ones(g.shape[:-2], dtype=bool)

    @guard_numerics
    def check_limits(self, theta: ArrayLike, *, tol: float = 0.0) -> F:
        """Validate the pose and return it (there are no limits to violate)."""
        as_float(tol, "tol", nonnegative=True)
        return self._check_config(theta)

    def __repr__(self) -> str:
        return f"FreeFinger(name={self.name!r})"
