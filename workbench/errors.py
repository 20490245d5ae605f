"""Exceptions raised by the workbench.

Every error the workbench raises on purpose subclasses `WorkbenchError`,
so that callers who know the workbench can catch all of them at once (the
command line turns each into one line on stderr and exit status 2), and a
built-in (`ValueError`, `TypeError`, `OSError`, `ArithmeticError`), so that
callers who do not can still catch it. Messages name the argument, what
was expected and what came.
"""

__all__ = [
    "WorkbenchError",
    "ArgumentError",
    "ArgumentTypeError",
    "DimensionError",
    "NonFiniteError",
    "NotSymmetricError",
    "NotPositiveDefiniteError",
    "SingularStiffnessError",
    "CalibrationError",
    "DesignFileError",
    "UncontrollableError",
    "UnobservableError",
    "UnstableDesignError",
    "NumericalError",
    "ResourceLimitError",
    "OutputError",
]


class WorkbenchError(Exception):
    """Base class of all workbench errors."""


class ArgumentError(WorkbenchError, ValueError):
    """An argument has a value outside what the function accepts."""


class ArgumentTypeError(WorkbenchError, TypeError):
    """An argument is of the wrong kind (a string where a number belongs)."""


class DimensionError(ArgumentError):
    """An array has the wrong number of dimensions or the wrong shape."""


class NonFiniteError(ArgumentError):
    """An array contains NaN or infinite entries."""


class NotSymmetricError(ArgumentError):
    """A matrix that must be symmetric (or skew-symmetric) is not."""


class NotPositiveDefiniteError(ArgumentError):
    """A matrix that must be positive definite is not."""


class SingularStiffnessError(NotPositiveDefiniteError):
    """The stiffness matrix is singular: the system has rigid-body modes."""


class CalibrationError(ArgumentError):
    """A parameter fit is ill-posed or did not converge."""


class DesignFileError(ArgumentError):
    """A design file cannot be read or does not follow the schema."""


class UncontrollableError(ArgumentError):
    """Some modes cannot be moved by the chosen actuators."""


class UnobservableError(ArgumentError):
    """Some modes cannot be seen by the chosen sensors."""


class UnstableDesignError(ArgumentError):
    """A design has closed-loop, observer or placed poles in the closed
    right half-plane (refused unless ``allow_unstable=True``)."""


class NumericalError(WorkbenchError, ArithmeticError):
    """A computation failed numerically (overflow, a singular factorization,
    a placement that did not reach its poles)."""


class ResourceLimitError(ArgumentError):
    """A computation would need more memory or steps than its limit allows."""


class OutputError(WorkbenchError, OSError):
    """Output cannot be written where asked (or would replace files the
    workbench did not write)."""
