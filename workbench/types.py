"""Type aliases shared by the annotations of every layer.

Arrays are numpy arrays of float64 unless named otherwise; a sparse matrix
is any `scipy.sparse` array or matrix (scipy ships no stubs the checker
reads, so it types as ``Any``).
"""

from typing import Any, TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ArrayLike",
    "BoolArray",
    "ComplexArray",
    "FloatArray",
    "IntArray",
    "Matrix",
    "SparseMatrix",
]

#: A real array (float64).
FloatArray: TypeAlias = NDArray[np.float64]

#: A complex array (complex128): poles, eigenvalues, eigenvectors.
ComplexArray: TypeAlias = NDArray[np.complex128]

#: An integer array (indices, counts).
IntArray: TypeAlias = NDArray[np.intp]

#: A boolean array (masks).
BoolArray: TypeAlias = NDArray[np.bool_]

#: A `scipy.sparse` array or matrix.
SparseMatrix: TypeAlias = Any

#: A dense or sparse matrix, as the plants store `m`, `g` and `k`.
Matrix: TypeAlias = FloatArray | SparseMatrix
