"""Exceptions raised by the workbench.

Every error subclasses a built-in (`ValueError` or `TypeError`) so that
callers who do not know the workbench can still catch it, and
`WorkbenchError` so that callers who do can catch all of them at once.
Messages name the argument, what was expected and what came.
"""

__all__ = [
    "WorkbenchError",
    "DimensionError",
    "NonFiniteError",
    "NotSymmetricError",
    "NotPositiveDefiniteError",
    "SingularStiffnessError",
    "CalibrationError",
    "DesignFileError",
]


class WorkbenchError(Exception):
    """Base class of all workbench errors."""


class DimensionError(WorkbenchError, ValueError):
    """An array has the wrong number of dimensions or the wrong shape."""


class NonFiniteError(WorkbenchError, ValueError):
    """An array contains NaN or infinite entries."""


class NotSymmetricError(WorkbenchError, ValueError):
    """A matrix that must be symmetric (or skew-symmetric) is not."""


class NotPositiveDefiniteError(WorkbenchError, ValueError):
    """A matrix that must be positive definite is not."""


class SingularStiffnessError(NotPositiveDefiniteError):
    """The stiffness matrix is singular: the system has rigid-body modes."""


class CalibrationError(WorkbenchError, ValueError):
    """A parameter fit is ill-posed or did not converge."""


class DesignFileError(WorkbenchError, ValueError):
    """A design file cannot be read or does not follow the schema."""
