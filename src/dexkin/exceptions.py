"""dexkin's exceptions.

Every error dexkin raises on purpose is a :class:`DexkinError`.  The subclasses also inherit
from the matching built-in (``ValueError``, ``ArithmeticError``) so that generic handlers keep
working.  Messages state what was received and what was expected.
"""

from __future__ import annotations

__all__ = [
    "ChartDomainError",
    "ContactLocationError",
    "DexkinError",
    "InvalidQuaternionError",
    "InvalidRotationError",
    "ShapeError",
    "SingularContactError",
    "SurfaceDefinitionError",
]


class DexkinError(Exception):
    """Base class of every error raised by dexkin."""


class ShapeError(DexkinError, ValueError):
    """An array has the wrong shape (or cannot be broadcast)."""


class InvalidQuaternionError(DexkinError, ValueError):
    """A quaternion is not of unit norm (or is zero)."""


class InvalidRotationError(DexkinError, ValueError):
    """A matrix is not a rotation matrix (not orthonormal or det != +1)."""


class ChartDomainError(DexkinError, ValueError):
    """Surface coordinates lie outside a chart's domain or too near its singular points."""


class SurfaceDefinitionError(DexkinError, ValueError):
    """A surface or chart was defined with invalid parameters or expressions."""


class SingularContactError(DexkinError, ArithmeticError):
    """Montana's equations are singular: det(K_f + K̃_o) = 0.

    Attributes:
        det: the determinant(s) of ``K_f + K̃_o`` at the offending contacts.
        index: batch indices (tuples) of the offending contacts.
    """

    def __init__(self, message: str, det: object = None, index: object = None) -> None:
        super().__init__(message)
        self.det = det
        self.index = index


class ContactLocationError(DexkinError, ArithmeticError):
    """The contact-location solve did not converge.

    Attributes:
        residual: the residual norm(s) reached.
    """

    def __init__(self, message: str, residual: object = None) -> None:
        super().__init__(message)
        self.residual = residual
