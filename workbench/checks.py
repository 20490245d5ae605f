"""Shared checkers for arguments at the public boundary.

Each checker converts what it can, and raises a workbench error whose
message names the argument, what was expected and what came.
"""

import math
from collections.abc import Callable, Iterable
from typing import Any, TypeVar

import numpy as np
import scipy.linalg

from .display import quoted, shortened
from .errors import (
    ArgumentError,
    ArgumentTypeError,
    DimensionError,
    NonFiniteError,
    NotPositiveDefiniteError,
    NotSymmetricError,
    SingularStiffnessError,
)
from .types import ArrayLike, FloatArray

#: Any numpy array (`read_only` returns the array it is given).
_ArrayT = TypeVar("_ArrayT", bound=np.ndarray[Any, Any])

#: Relative asymmetry ``||a - a.T||_F / ||a||_F`` below which a matrix is
#: taken as symmetric (and symmetrized); above it, it is rejected.
SYMMETRY_RTOL = 1e-8

#: A positive definite matrix whose smallest eigenvalue is below
#: ``SINGULARITY_RTOL * n * eps * largest eigenvalue`` is singular to
#: working precision.
SINGULARITY_RTOL = 100.0


def described(value: object) -> str:
    """What came, for "...; got ..." in a message: a string quoted
    (``"'no'"``), a number or a flag with its type (``"int 1"``), None as
    ``"None"``, anything else by its type's name.

    Parameters
    ----------
    value : object
        The argument as given.

    Returns
    -------
    str
        At most a short line (`display.quoted`).
    """
    if value is None:
        return "None"
    kind = type(value).__name__
    if isinstance(value, str):
        return quoted(value)
    if isinstance(value, bytes):
        return f"bytes {shortened(repr(value))}"
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        return f"{kind} of {value.bit_length()} bits"
    if isinstance(value, (bool, int, float, complex, np.number, np.bool_)):
        return f"{kind} {value}"
    return kind


def check_flag(value: object, name: str) -> bool:
    """`value` as a bool, checked to be one (`bool` or `numpy.bool_`).

    A flag given as a string (``'no'``, ``'false'``) or a number is refused,
    not read by its truth value: ``bool('no')`` is True.

    Parameters
    ----------
    value : object
        The argument as given.
    name : str
        Argument name used in error messages.

    Returns
    -------
    bool

    Raises
    ------
    ArgumentTypeError
        If `value` is not a bool.
    """
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ArgumentTypeError(f"{name} must be True or False (a bool); got {described(value)}")


def optional_flag(value: object, name: str) -> bool | None:
    """`value` as a bool, or None: `check_flag` that lets None through.

    Parameters
    ----------
    value : object
        The argument as given.
    name : str
        Argument name used in error messages.

    Returns
    -------
    bool or None
    """
    return None if value is None else check_flag(value, name)


def instance_of(value: object, name: str, kind: type[Any], expected: str | None = None) -> Any:
    """`value`, checked to be an instance of `kind`.

    Parameters
    ----------
    value : object
        The argument as given.
    name : str
        Argument name used in error messages.
    kind : type
        The class it must be an instance of.
    expected : str, optional
        What is expected, for the message (default ``"a <kind>"``).

    Returns
    -------
    object
        `value` itself.

    Raises
    ------
    ArgumentTypeError
        If `value` is not a `kind`.
    """
    if not isinstance(value, kind):
        raise ArgumentTypeError(
            f"{name} must be {expected or _article(kind)}; got {described(value)}"
        )
    return value


def _article(kind: type[Any]) -> str:
    """``"a ModalBasis"``, ``"an Actuators"``."""
    return f"{'an' if kind.__name__[:1] in 'AEIOU' else 'a'} {kind.__name__}"


def optional_instance_of(
    value: object, name: str, kind: type[Any], expected: str | None = None
) -> Any:
    """`value`, checked to be None or an instance of `kind`.

    Parameters
    ----------
    value : object
        The argument as given.
    name : str
        Argument name used in error messages.
    kind : type
        The class it must be an instance of, if not None.
    expected : str, optional
        What is expected, for the message (default ``"a <kind> or None"``).

    Returns
    -------
    object or None
        `value` itself.
    """
    if value is None:
        return None
    return instance_of(value, name, kind, expected or f"{_article(kind)} or None")


def check_callable(value: object, name: str, expected: str = "a function") -> Callable[..., Any]:
    """`value`, checked to be callable.

    Parameters
    ----------
    value : object
        The argument as given.
    name : str
        Argument name used in error messages.
    expected : str
        What is expected, for the message.

    Returns
    -------
    callable
        `value` itself.
    """
    if not callable(value):
        raise ArgumentTypeError(f"{name} must be {expected}; got {described(value)}")
    return value


def check_names(value: object, name: str, what: str = "names") -> tuple[str, ...]:
    """`value` as a tuple of strings: a sequence or other iterable of `str`
    (not one string, whose characters would be taken as names).

    Parameters
    ----------
    value : object
        The argument as given.
    name : str
        Argument name used in error messages.
    what : str
        What the strings name, for the message (``"coordinate names"``).

    Returns
    -------
    tuple of str
    """
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
        raise ArgumentTypeError(
            f"{name} must be a sequence of {what} (a list of str); got {described(value)}"
        )
    names = tuple(value)
    for index, item in enumerate(names):
        if not isinstance(item, str):
            raise ArgumentTypeError(
                f"{name}[{index}] must be a str (one of the {what}); got {described(item)}"
            )
    return names


def positive_number(value: object, name: str) -> float:
    """`value` as a float, checked to be a real number, positive and finite.

    Parameters
    ----------
    value : object
        The argument as given.
    name : str
        Argument name used in error messages.

    Returns
    -------
    float
    """
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        raise ArgumentTypeError(f"{name} must be a real number; got {type(value).__name__}")
    if not math.isfinite(value) or value <= 0:
        raise ArgumentError(f"{name} must be positive and finite; got {value!r}")
    return float(value)


def integer_in_range(value: object, name: str, low: int, high: int) -> int:
    """`value` as an int, checked to be an integer (not a bool) from `low` to `high`.

    Parameters
    ----------
    value : object
        The argument as given.
    name : str
        Argument name used in error messages.
    low, high : int
        Smallest and largest accepted value.

    Returns
    -------
    int
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ArgumentTypeError(f"{name} must be an integer; got {type(value).__name__}")
    if not low <= value <= high:
        raise ArgumentError(f"{name} must be in {low}..{high}; got {value}")
    return int(value)


def integers_in_range(value: object, name: str, low: int, high: int) -> tuple[int, ...]:
    """`value` as a tuple of ints: an iterable of integers from `low` to `high`
    (`integer_in_range` each).

    Parameters
    ----------
    value : object
        The argument as given.
    name : str
        Argument name used in error messages.
    low, high : int
        Smallest and largest accepted value.

    Returns
    -------
    tuple of int
    """
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
        raise ArgumentTypeError(f"{name} must be a sequence of integers; got {described(value)}")
    return tuple(
        integer_in_range(item, f"{name}[{index}]", low, high) for index, item in enumerate(value)
    )


def real_number(value: object, name: str) -> float:
    """`value` as a float, checked to be a finite real number.

    Parameters
    ----------
    value : object
        The argument as given.
    name : str
        Argument name used in error messages.

    Returns
    -------
    float
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ArgumentTypeError(f"{name} must be a real number; got {type(value).__name__}")
    if not math.isfinite(value):
        raise ArgumentError(f"{name} must be finite; got {value!r}")
    return float(value)


def as_real_array(value: ArrayLike, name: str, ndim: int) -> FloatArray:
    """Return `value` as a new float array with `ndim` dimensions.

    Parameters
    ----------
    value : array_like
        Real numbers (not strings or booleans), finite.
    name : str
        Argument name used in error messages.
    ndim : int
        Required number of dimensions.

    Returns
    -------
    ndarray
        A new float64 array.
    """
    if np.iscomplexobj(value):
        raise ArgumentTypeError(f"{name} must be real; got a complex array")
    kind = type(value).__name__
    try:
        raw = np.asarray(value)
        if raw.dtype.kind in "bUSV" or (
            raw.dtype.kind == "O" and any(isinstance(v, (str, bytes, bool)) for v in raw.flat)
        ):
            raise TypeError
        array = np.array(raw, dtype=float, copy=True)
    except OverflowError:
        raise NonFiniteError(
            f"{name} holds a number too large for a float: {value!r:.60}"
        ) from None
    except (TypeError, ValueError):
        raise ArgumentTypeError(
            f"{name} must be an array of real numbers (not strings or booleans); "
            f"got {kind} {value!r:.60}"
        ) from None
    if array.ndim != ndim:
        expected = {1: "a 1-D vector", 2: "a 2-D matrix"}.get(ndim, f"{ndim}-D")
        raise DimensionError(
            f"{name} has {array.ndim} dimension(s) (shape {array.shape}); expected {expected}"
        )
    if not np.all(np.isfinite(array)):
        index = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
        raise NonFiniteError(
            f"{name} contains non-finite entries ({array[index]} at {list(index)})"
        )
    return array


def as_square_matrix(
    value: ArrayLike, name: str, size: int | None = None, size_from: str | None = None
) -> FloatArray:
    """Return `value` as a finite, square float matrix (a new array).

    Parameters
    ----------
    value : array_like
        The matrix as given.
    name : str
        Argument name used in error messages.
    size : int, optional
        Required size n of an (n, n) matrix.
    size_from : str, optional
        Name of the argument that fixed `size`, for the message.

    Returns
    -------
    ndarray, shape (n, n)
    """
    matrix = as_real_array(value, name, ndim=2)
    rows, cols = matrix.shape
    if rows != cols:
        raise DimensionError(f"{name} has shape {matrix.shape}; expected a square (n, n) matrix")
    if size is not None and rows != size:
        origin = f" to match {size_from}" if size_from else ""
        raise DimensionError(f"{name} has shape {matrix.shape}; expected ({size}, {size}){origin}")
    if rows == 0:
        raise DimensionError(f"{name} is empty; expected at least a (1, 1) matrix")
    return matrix


def as_vector(value: ArrayLike, name: str, length: int | None = None) -> FloatArray:
    """Return `value` as a finite 1-D float array, optionally of `length`.

    Parameters
    ----------
    value : array_like
        The vector as given.
    name : str
        Argument name used in error messages.
    length : int, optional
        Required length.

    Returns
    -------
    ndarray, shape (length,)
    """
    vector = as_real_array(value, name, ndim=1)
    if length is not None and vector.shape != (length,):
        raise DimensionError(f"{name} has length {vector.shape[0]}; expected {length}")
    return vector


def _equals_transpose(matrix: FloatArray, sign: float, strip: int = 128) -> bool:
    """Whether ``matrix == sign * matrix.T`` exactly, a strip of rows at a time
    (no temporary of the matrix's size)."""
    for start in range(0, matrix.shape[0], strip):
        rows = matrix[start : start + strip]
        columns = matrix[:, start : start + strip].T
        if not np.array_equal(rows, columns if sign > 0 else -columns):
            return False
    return True


def symmetrized(
    matrix: FloatArray, name: str, skew: bool = False, rtol: float = SYMMETRY_RTOL
) -> FloatArray:
    """Return the (skew-)symmetric part of `matrix`, rejecting far-off input.

    The relative asymmetry ``||a -+ a.T||_F / (2 ||a||_F)`` must not
    exceed `rtol`; within it, the input is symmetrized.

    Parameters
    ----------
    matrix : ndarray, shape (n, n)
        Square matrix.
    name : str
        Argument name used in error messages.
    skew : bool
        Take the skew-symmetric part instead.
    rtol : float
        Largest relative asymmetry accepted.

    Returns
    -------
    ndarray, shape (n, n)
        `matrix` itself if it is exactly (skew-)symmetric, else a new array.
    """
    if _equals_transpose(matrix, -1.0 if skew else 1.0):
        return matrix
    partner = -matrix.T if skew else matrix.T
    scale = np.linalg.norm(matrix)
    if scale == 0.0:
        return matrix
    defect = np.linalg.norm(matrix - partner) / (2.0 * scale)
    if defect > rtol:
        kind = "skew-symmetric" if skew else "symmetric"
        raise NotSymmetricError(
            f"{name} is not {kind} (relative defect {defect:.1e}; tolerance {rtol:.0e})"
        )
    return 0.5 * (matrix + partner)


#: Appended to "not positive definite" for the stiffness matrix.
_STIFFNESS_NOTE = "; the undamped gyroscopic modal analysis needs k positive definite"

#: Why a matrix can be singular to working precision (both factorizations).
NEAR_SINGULAR_CAUSES = (
    "either the system has (nearly) rigid-body, zero-frequency modes, or its scales differ too "
    "much for double precision"
)

#: What to do with an exactly singular stiffness matrix.
RIGID_BODY_ADVICE = (
    "the system has rigid-body, zero-frequency modes, which the sparse modal analysis cannot "
    "represent (it needs k positive definite); give the matrices dense for the general modal "
    "analysis, or remove the rigid-body coordinates (constrain them or eliminate ignorable ones)"
)


def definiteness_note(stiffness: bool) -> str:
    """The note after "is not positive definite (...)" (`stiffness`: the matrix is k).

    Parameters
    ----------
    stiffness : bool
        Whether the matrix is the stiffness matrix k.

    Returns
    -------
    str
        Empty unless `stiffness`.
    """
    return _STIFFNESS_NOTE if stiffness else ""


def singular_error(stiffness: bool) -> type[NotPositiveDefiniteError]:
    """The error type for a singular matrix: `SingularStiffnessError` for k.

    Parameters
    ----------
    stiffness : bool
        Whether the matrix is the stiffness matrix k.

    Returns
    -------
    type
        `SingularStiffnessError` or `NotPositiveDefiniteError`.
    """
    return SingularStiffnessError if stiffness else NotPositiveDefiniteError


def cholesky_factor(matrix: FloatArray, name: str, stiffness: bool = False) -> FloatArray:
    """Lower Cholesky factor of a symmetric positive definite `matrix`.

    Parameters
    ----------
    matrix : ndarray
        Symmetric matrix.
    name : str
        Argument name for the messages.
    stiffness : bool
        If true, a singular matrix raises `SingularStiffnessError` with a
        message on rigid-body modes.

    Returns
    -------
    ndarray, shape (n, n)
        Lower triangular ``L`` with ``matrix = L L^T`` (zero above the
        diagonal).

    Raises
    ------
    NotPositiveDefiniteError
        If the matrix has a negative eigenvalue, or is singular to working
        precision.
    """
    n = matrix.shape[0]
    # matrix.T is Fortran-ordered and, the matrix being symmetric, equal to it
    factor, info = scipy.linalg.lapack.dpotrf(matrix.T, lower=1, clean=1)
    if info == 0:
        anorm = scipy.linalg.lapack.dlange("1", matrix.T)  # = the 1-norm of the symmetric matrix
        rcond, info = scipy.linalg.lapack.dpocon(factor, anorm, uplo="L")
        if info == 0 and rcond > SINGULARITY_RTOL * n * np.finfo(float).eps:
            return factor
    eigenvalues = scipy.linalg.eigvalsh(matrix, check_finite=False)
    smallest, largest = eigenvalues[0], eigenvalues[-1]
    threshold = SINGULARITY_RTOL * n * np.finfo(float).eps * max(abs(largest), 1e-300)
    if smallest < -threshold or largest <= 0.0:
        raise NotPositiveDefiniteError(
            f"{name} is not positive definite (smallest eigenvalue {smallest:.1e})"
            + definiteness_note(stiffness)
        )
    if smallest > 0:
        raise singular_error(stiffness)(
            f"{name} is singular to working precision: its eigenvalues range from "
            f"{smallest:.2g} to {largest:.2g} (ratio {smallest / largest:.1e}, below the limit "
            f"{threshold / largest:.1e}); {NEAR_SINGULAR_CAUSES}"
        )
    if stiffness:
        raise SingularStiffnessError(
            f"{name} is singular (smallest eigenvalue {smallest:.1e}, largest "
            f"{largest:.1e}): {RIGID_BODY_ADVICE}"
        )
    raise NotPositiveDefiniteError(
        f"{name} is singular (smallest eigenvalue {smallest:.1e}, largest "
        f"{largest:.1e}); expected positive definite"
    )


def read_only(array: _ArrayT) -> _ArrayT:
    """Mark `array` read-only and return it.

    Parameters
    ----------
    array : ndarray
        Changed in place.

    Returns
    -------
    ndarray
        `array` itself.
    """
    array.setflags(write=False)
    return array
