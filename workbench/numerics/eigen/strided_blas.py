"""BLAS ``gemm``, ``syrk``, ``trmm`` and ``trsm`` on column-strided sub-blocks, in place.

scipy's f2py wrappers (`scipy.linalg.blas`) copy any array that is not
contiguous, such as a block of rows of an F-ordered matrix, and return the
result in a new array. The dense modal analysis updates blocks of rows of
its 2n x 2n eigenvector matrix (the Householder back transformation of
`workbench.numerics.eigen.symmetric_eigen`, the back transformation
``x = L^{-T} v``): through the wrappers each update is a copy in, a copy
out and a fresh allocation (whose pages are then touched for the first
time). These functions call the same
BLAS (the Fortran routines that `scipy.linalg.cython_blas` exports, through
`ctypes`) with the leading dimension of the view, and write in place.

Every array must be float64 with unit row stride (a column-strided view of
an F-ordered matrix, leading dimension ``strides[1] / 8``; `gemm` and
`syrk_lower` also take row-strided operands as transposes). Shapes, strides,
32-bit sizes and overlap of the output with the inputs are checked before
the call, since a wrong leading dimension would write outside the array,
and each routine's C signature is checked when the module is imported.
"""

import ctypes
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import scipy.linalg.cython_blas

from ...errors import ArgumentError, ArgumentTypeError, DimensionError, NumericalError
from ...types import FloatArray

#: A BLAS routine called through ctypes (it returns nothing: it writes in place).
_Routine = Callable[..., None]

_CHAR, _INT, _ADDRESS = ctypes.c_char_p, ctypes.POINTER(ctypes.c_int), ctypes.c_void_p

# private prototypes of the C API, not the shared ctypes.pythonapi attributes
_capsule_name = ctypes.PYFUNCTYPE(ctypes.c_char_p, ctypes.py_object)(
    ("PyCapsule_GetName", ctypes.pythonapi)
)
_capsule_pointer = ctypes.PYFUNCTYPE(ctypes.c_void_p, ctypes.py_object, ctypes.c_char_p)(
    ("PyCapsule_GetPointer", ctypes.pythonapi)
)

#: Largest dimension or leading dimension BLAS takes (32-bit ``int``).
_INT_MAX = 2**31 - 1


def _argument_kinds(signature: str) -> str:
    """``'c'``, ``'i'``, ``'d'`` for each ``char *``, ``int *``, ``double *`` of a C signature."""
    inside = signature[signature.index("(") + 1 : signature.rindex(")")]
    kinds = []
    for argument in inside.split(","):
        argument = argument.strip()
        kinds.append(
            "c" if argument.startswith("char") else "i" if argument.startswith("int") else "d"
        )
    return "".join(kinds)


def _routine(name: str, argument_types: Sequence[Any]) -> _Routine:
    """The function `name` of `scipy.linalg.cython_blas` as a ctypes function,
    its C signature checked against `argument_types`."""
    capsule = scipy.linalg.cython_blas.__pyx_capi__[name]
    signature = _capsule_name(capsule)
    expected = "".join({_CHAR: "c", _INT: "i"}.get(kind, "d") for kind in argument_types)
    if not signature.decode().startswith("void") or _argument_kinds(signature.decode()) != expected:
        raise NumericalError(f"scipy.linalg.cython_blas.{name} has the signature {signature!r}")
    return ctypes.CFUNCTYPE(None, *argument_types)(_capsule_pointer(capsule, signature))


# dgemm(transa, transb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc)
_DGEMM = _routine(
    "dgemm",
    [_CHAR, _CHAR, _INT, _INT, _INT]
    + [_ADDRESS, _ADDRESS, _INT, _ADDRESS, _INT]
    + [_ADDRESS, _ADDRESS, _INT],
)
# dsyrk(uplo, trans, n, k, alpha, a, lda, beta, c, ldc)
_DSYRK = _routine(
    "dsyrk", [_CHAR, _CHAR, _INT, _INT, _ADDRESS, _ADDRESS, _INT, _ADDRESS, _ADDRESS, _INT]
)
# dtrmm and dtrsm(side, uplo, transa, diag, m, n, alpha, a, lda, b, ldb)
_TRIANGULAR_ARGUMENTS = [_CHAR] * 4 + [_INT, _INT, _ADDRESS, _ADDRESS, _INT, _ADDRESS, _INT]
_DTRMM = _routine("dtrmm", _TRIANGULAR_ARGUMENTS)
_DTRSM = _routine("dtrsm", _TRIANGULAR_ARGUMENTS)


def _integer(value: int) -> object:
    if not 0 <= value <= _INT_MAX:  # c_int would wrap it silently
        raise DimensionError(f"BLAS takes sizes up to {_INT_MAX}; got {value}")
    return ctypes.byref(ctypes.c_int(value))


def _scalar(value: float) -> ctypes.c_void_p:
    return ctypes.cast(ctypes.pointer(ctypes.c_double(value)), ctypes.c_void_p)


def _leading_dimension(array: FloatArray, name: str) -> int:
    """The leading dimension of a column-strided float64 view, checked."""
    if array.dtype != np.float64 or array.ndim != 2:
        raise ArgumentTypeError(
            f"{name} must be a 2-D float64 array; got {array.dtype}, {array.ndim}-D"
        )
    rows, columns = array.shape
    if array.size == 0:  # never read: any layout
        return max(rows, 1)
    if rows > 1 and array.strides[0] != 8:
        raise ArgumentError(
            f"{name} must have unit row stride (column-strided); got strides {array.strides}"
        )
    leading = array.strides[1] // 8 if columns > 1 else rows
    if columns > 1 and (array.strides[1] % 8 or leading < rows):
        raise ArgumentError(
            f"{name} must have a column stride of a whole number of at least its {rows} rows "
            f"of 8 bytes; got {array.strides[1]} bytes"
        )
    leading = max(leading, rows, 1)
    if leading > _INT_MAX or columns > _INT_MAX:  # c_int would wrap them silently
        raise DimensionError(f"BLAS takes sizes up to {_INT_MAX}; {name} has {leading} x {columns}")
    return leading


def _writable(array: FloatArray, name: str, *operands: tuple[str, FloatArray]) -> None:
    """`array`, written in place, is writeable and shares no memory with the `operands`."""
    if not array.flags.writeable:
        raise ArgumentError(f"{name} is read-only")
    for operand_name, operand in operands:
        if np.may_share_memory(array, operand):
            raise ArgumentError(f"{name} overlaps {operand_name}: BLAS would read what it writes")


def _column_strided(array: FloatArray, transpose: bool) -> tuple[FloatArray, bool]:
    """`array` and its ``op`` flag, as the transpose of a row-strided one."""
    if array.ndim == 2 and array.shape[0] > 1 and array.strides[0] != 8 and array.strides[1] == 8:
        return array.T, not transpose
    return array, transpose


def gemm(
    alpha: float,
    a: FloatArray,
    b: FloatArray,
    beta: float,
    c: FloatArray,
    transpose_a: bool = False,
    transpose_b: bool = False,
) -> FloatArray:
    """``c = alpha op(a) @ op(b) + beta c`` in place in `c` (``op``: the
    transpose where `transpose_a`, `transpose_b`). `a` and `b` may also be
    row-strided (C-ordered blocks): they are passed as transposes.

    Parameters
    ----------
    alpha, beta : float
        Scales of the product and of `c`.
    a, b : ndarray
        2-D float64 operands, column- or row-strided.
    c : ndarray
        2-D float64, column-strided and writeable, sharing no memory with
        `a` or `b`; overwritten.
    transpose_a, transpose_b : bool
        Use the transposes of `a`, `b`.

    Returns
    -------
    ndarray
        `c`.
    """
    a, transpose_a = _column_strided(a, transpose_a)
    b, transpose_b = _column_strided(b, transpose_b)
    rows, columns = c.shape
    a_rows, inner = a.shape[::-1] if transpose_a else a.shape
    b_shape = b.shape[::-1] if transpose_b else b.shape
    if a_rows != rows or b_shape != (inner, columns):
        raise DimensionError(
            f"gemm shapes disagree: op(a) {a_rows}x{inner}, op(b) {b_shape}, c {c.shape}"
        )
    leading = [_leading_dimension(x, name) for x, name in ((a, "a"), (b, "b"), (c, "c"))]
    _writable(c, "c", ("a", a), ("b", b))
    if rows == 0 or columns == 0:
        return c
    if inner == 0:
        c *= beta
        return c
    _DGEMM(
        b"T" if transpose_a else b"N",
        b"T" if transpose_b else b"N",
        _integer(rows),
        _integer(columns),
        _integer(inner),
        _scalar(alpha),
        a.ctypes.data,
        _integer(leading[0]),
        b.ctypes.data,
        _integer(leading[1]),
        _scalar(beta),
        c.ctypes.data,
        _integer(leading[2]),
    )
    return c


def syrk_lower(
    alpha: float, a: FloatArray, beta: float, c: FloatArray, transpose: bool = False
) -> FloatArray:
    """The lower triangle of ``c = alpha a a^T + beta c`` (``alpha a^T a + beta c``
    with `transpose`) in place in `c`; the strict upper triangle is untouched.

    Parameters
    ----------
    alpha, beta : float
        Scales of the product and of `c`.
    a : ndarray
        2-D float64, column- or row-strided.
    c : ndarray
        Square float64, column-strided and writeable, sharing no memory
        with `a`; its lower triangle overwritten.
    transpose : bool
        ``a^T a`` instead of ``a a^T``.

    Returns
    -------
    ndarray
        `c`.
    """
    a, transpose = _column_strided(a, transpose)
    order, inner = a.shape[::-1] if transpose else a.shape
    if c.shape != (order, order):
        raise DimensionError(f"syrk shapes disagree: op(a) {order}x{inner}, c {c.shape}")
    leading = [_leading_dimension(x, name) for x, name in ((a, "a"), (c, "c"))]
    _writable(c, "c", ("a", a))
    if order == 0:
        return c
    _DSYRK(
        b"L",
        b"T" if transpose else b"N",
        _integer(order),
        _integer(inner),
        _scalar(alpha),
        a.ctypes.data,
        _integer(leading[0]),
        _scalar(beta),
        c.ctypes.data,
        _integer(leading[1]),
    )
    return c


def _triangular(
    routine: _Routine, name: str, lower: FloatArray, b: FloatArray, transpose: bool, alpha: float
) -> FloatArray:
    """`routine` (``dtrmm`` or ``dtrsm``) with the lower triangle on the left, in place in `b`."""
    rows, columns = b.shape
    if lower.shape != (rows, rows):
        raise DimensionError(f"{name} shapes disagree: triangle {lower.shape}, b {b.shape}")
    leading = [_leading_dimension(x, label) for x, label in ((lower, "lower"), (b, "b"))]
    _writable(b, "b", ("lower", lower))
    if rows == 0 or columns == 0:
        return b
    routine(
        b"L",
        b"L",
        b"T" if transpose else b"N",
        b"N",
        _integer(rows),
        _integer(columns),
        _scalar(alpha),
        lower.ctypes.data,
        _integer(leading[0]),
        b.ctypes.data,
        _integer(leading[1]),
    )
    return b


def lower_times(
    lower: FloatArray, b: FloatArray, transpose: bool = False, alpha: float = 1.0
) -> FloatArray:
    """``b = alpha op(lower) @ b`` in place, `lower` lower triangular (BLAS ``trmm``).

    Parameters
    ----------
    lower : ndarray, shape (k, k)
        Lower triangular (its strict upper triangle is not read),
        column-strided float64.
    b : ndarray, shape (k, j)
        Column-strided, writeable float64, sharing no memory with `lower`;
        overwritten.
    transpose : bool
        Use ``lower^T``.
    alpha : float
        Scale of the product.

    Returns
    -------
    ndarray
        `b`.
    """
    return _triangular(_DTRMM, "trmm", lower, b, transpose, alpha)


def lower_solve(
    lower: FloatArray, b: FloatArray, transpose: bool = False, alpha: float = 1.0
) -> FloatArray:
    """``b = alpha op(lower)^{-1} b`` in place, `lower` lower triangular and
    nonsingular (BLAS ``trsm``).

    Parameters
    ----------
    lower : ndarray, shape (k, k)
        Lower triangular and nonsingular (its strict upper triangle is not
        read), column-strided float64.
    b : ndarray, shape (k, j)
        Column-strided, writeable float64, sharing no memory with `lower`;
        overwritten.
    transpose : bool
        Solve with ``lower^T``.
    alpha : float
        Scale of the solution.

    Returns
    -------
    ndarray
        `b`.
    """
    return _triangular(_DTRSM, "trsm", lower, b, transpose, alpha)
