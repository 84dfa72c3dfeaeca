"""Frozen value types for SO(3) and SE(3), each holding one batched array.

``a @ b`` composes, ``a.inverse()`` inverts, ``a @ points`` transforms ``(..., 3)`` points.
Factories are ``from_*``, accessors ``as_*``.  Batch axes broadcast in compositions.

These are the **user-facing object API** over the array functions of :mod:`dexkin.lie.se3` and
:mod:`dexkin.lie.so3`, which hold the one implementation: every method that has an array
function is one call of it (``SE3.exp`` is ``se3.exp``, ``SE3 @ SE3`` is ``se3.compose``,
``SE3 @ points`` is ``se3.transform_points``, ``SE3.inverse`` is ``se3.inverse``, ...;
tests/lie/test_groups.py checks each against its function).  Only what has no array function is
written here: the inverse of a rotation (its transpose), the product of two rotations and a
rotation acting on vectors.  The package itself works on the arrays (``(..., 4, 4)`` poses are
what its batched kernels take and return) and uses these types nowhere inside; wrap a result
with ``SE3(g)`` and unwrap with ``.matrix`` to mix the two.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dexkin._validation import as_float_array, as_int, broadcast_batch, guard_numerics
from dexkin.exceptions import ShapeError
from dexkin.lie import se3, so3

__all__ = ["SE3", "SO3"]

F = NDArray[np.float64]


def _batch_shape(batch_shape: object) -> tuple[int, ...]:
    """Validate a batch shape: a tuple of integers ≥ 0."""
    if not isinstance(batch_shape, tuple):
        raise ShapeError(f"batch_shape must be a tuple of integers ≥ 0; got {batch_shape!r}")
    return tuple(as_int(n, "batch_shape entries", minimum=0, maximum=2**31)
                 for n in batch_shape)


@dataclass(frozen=True, eq=False)
class SO3:
    """A (batch of) rotation(s).

    Attributes:
        matrix: ``(..., 3, 3)`` rotation matrices.
    """

    matrix: F

    def __post_init__(self) -> None:
        m = so3.check_rotation(self.matrix, "matrix")
        m = m.copy()
        m.flags.writeable = False
        object.__setattr__(self, "matrix", m)

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Leading batch axes."""
        return tuple(self.matrix.shape[:-2])

    @classmethod
    def identity(cls, batch_shape: tuple[int, ...] = ()) -> SO3:
        """Identity rotation(s)."""
        return cls(np.broadcast_to(np.eye(3), _batch_shape(batch_shape) + (3, 3)))

    @classmethod
    def from_matrix(cls, matrix: ArrayLike) -> SO3:
        """From ``(..., 3, 3)`` rotation matrices (validated)."""
        return cls(matrix)  # type: ignore[arg-type]

    @classmethod
    def exp(cls, omega: ArrayLike) -> SO3:
        """From rotation vectors ``(..., 3)``."""
        return cls(so3.exp(omega))

    @classmethod
    def from_quaternion(cls, q: ArrayLike) -> SO3:
        """From unit quaternions ``(..., 4)`` ordered (w, x, y, z)."""
        return cls(so3.from_quaternion(q))

    def as_matrix(self) -> F:
        """``(..., 3, 3)`` matrices."""
        return np.array(self.matrix)

    @guard_numerics
    def as_quaternion(self) -> F:
        """Unit quaternions ``(..., 4)`` ordered (w, x, y, z), with w ≥ 0."""
        return so3.as_quaternion(self.matrix)

    @guard_numerics
    def log(self) -> F:
        """Rotation vectors ``(..., 3)`` with norm in [0, π]."""
        return so3.log(self.matrix)

    def inverse(self) -> SO3:
        """Inverse rotation(s)."""
        return SO3(np.swapaxes(self.matrix, -1, -2))

    @overload
    def __matmul__(self, other: SO3) -> SO3: ...
    @overload
    def __matmul__(self, other: NDArray[np.float64]) -> F: ...
    @guard_numerics
    def __matmul__(self, other: SO3 | ArrayLike) -> SO3 | F:
        """Compose with another rotation, or rotate ``(..., 3)`` vectors."""
        if isinstance(other, SO3):
            return SO3(self.matrix @ other.matrix)
        v = as_float_array(other, (3,), "points")
        broadcast_batch((self.matrix, 2), (v, 1), names=("rotation", "points"))
        return np.einsum("...ij,...j->...i", self.matrix, v)

    def __repr__(self) -> str:
        return f"SO3(batch_shape={self.batch_shape})"


@dataclass(frozen=True, eq=False)
class SE3:
    """A (batch of) rigid transform(s) ``g_ab``: the pose of frame B relative to frame A.

    Attributes:
        matrix: ``(..., 4, 4)`` homogeneous transforms.
    """

    matrix: F

    def __post_init__(self) -> None:
        m = se3.check_transform(self.matrix, "matrix").copy()
        m.flags.writeable = False
        object.__setattr__(self, "matrix", m)

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Leading batch axes."""
        return tuple(self.matrix.shape[:-2])

    @classmethod
    def identity(cls, batch_shape: tuple[int, ...] = ()) -> SE3:
        """Identity transform(s)."""
        return cls(np.broadcast_to(np.eye(4), _batch_shape(batch_shape) + (4, 4)))

    @classmethod
    def from_matrix(cls, matrix: ArrayLike) -> SE3:
        """From ``(..., 4, 4)`` homogeneous transforms (validated)."""
        return cls(matrix)  # type: ignore[arg-type]

    @classmethod
    def from_rotation_translation(cls, rotation: SO3 | ArrayLike, translation: ArrayLike) -> SE3:
        """From a rotation (SO3 or ``(..., 3, 3)``) and ``(..., 3)`` translation."""
        R = rotation.matrix if isinstance(rotation, SO3) else rotation
        return cls(se3.from_rotation_translation(R, translation))

    @classmethod
    def from_quaternion_translation(cls, q: ArrayLike, translation: ArrayLike) -> SE3:
        """From unit quaternions ``(..., 4)`` (w, x, y, z) and ``(..., 3)`` translations."""
        return cls(se3.from_rotation_translation(so3.from_quaternion(q), translation))

    @classmethod
    def exp(cls, xi: ArrayLike) -> SE3:
        """From twists ``(..., 6)`` ordered (v, ω)."""
        return cls(se3.exp(xi))

    def as_matrix(self) -> F:
        """``(..., 4, 4)`` matrices."""
        return np.array(self.matrix)

    def rotation(self) -> SO3:
        """Rotation part."""
        return SO3(se3.rotation(self.matrix))

    def translation(self) -> F:
        """Translation ``(..., 3)``."""
        return np.array(se3.translation(self.matrix))

    @guard_numerics
    def as_quaternion_translation(self) -> tuple[F, F]:
        """(unit quaternions ``(..., 4)`` (w, x, y, z), translations ``(..., 3)``)."""
        return so3.as_quaternion(se3.rotation(self.matrix)), self.translation()

    @guard_numerics
    def log(self) -> F:
        """Twists ``(..., 6)`` ordered (v, ω)."""
        return se3.log(self.matrix)

    @guard_numerics
    def adjoint(self) -> F:
        """``(..., 6, 6)`` adjoint matrices for (v, ω) twists."""
        return se3.adjoint(self.matrix)

    def inverse(self) -> SE3:
        """Inverse transform(s)."""
        return SE3(se3.inverse(self.matrix))

    @overload
    def __matmul__(self, other: SE3) -> SE3: ...
    @overload
    def __matmul__(self, other: NDArray[np.float64]) -> F: ...
    @guard_numerics
    def __matmul__(self, other: SE3 | ArrayLike) -> SE3 | F:
        """Compose with another transform, or transform ``(..., 3)`` points."""
        if isinstance(other, SE3):
            return SE3(se3.compose(self.matrix, other.matrix))
        return se3.transform_points(self.matrix, other)

    def __repr__(self) -> str:
        return f"SE3(batch_shape={self.batch_shape})"
