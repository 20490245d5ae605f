"""Checks and factorizations of sparse matrices at the public boundary.

The sparse counterparts of `workbench.checks`: a `scipy.sparse` matrix is
checked for shape, finiteness and (skew-)symmetry, and a symmetric one for
positive definiteness by a sparse Cholesky attempt (`SparseCholesky`).
"""

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from ..checks import (
    NEAR_SINGULAR_CAUSES,
    RIGID_BODY_ADVICE,
    SINGULARITY_RTOL,
    SYMMETRY_RTOL,
    definiteness_note,
    singular_error,
)
from ..errors import (
    ArgumentTypeError,
    DimensionError,
    NonFiniteError,
    NotPositiveDefiniteError,
    NotSymmetricError,
)
from ..types import ArrayLike, FloatArray, SparseMatrix

__all__ = ["SparseCholesky", "as_sparse_square", "is_sparse", "sparse_symmetrized"]


def is_sparse(value: object) -> bool:
    """True for a `scipy.sparse` matrix or array.

    Parameters
    ----------
    value : object
        Anything.

    Returns
    -------
    bool
    """
    return scipy.sparse.issparse(value)


def as_sparse_square(
    value: SparseMatrix, name: str, size: int | None = None, size_from: str | None = None
) -> SparseMatrix:
    """`value` (a scipy.sparse matrix) as a new finite, square float CSR matrix.

    Parameters
    ----------
    value : scipy.sparse matrix or array
        The matrix as given.
    name : str
        Argument name used in error messages.
    size : int, optional
        Required size n of an (n, n) matrix.
    size_from : str, optional
        Name of the argument that fixed `size`, for the message.

    Returns
    -------
    scipy.sparse.csr_array, shape (n, n)
        Without duplicate or explicitly stored zero entries.
    """
    if value.dtype.kind == "c":
        raise ArgumentTypeError(f"{name} must be real; got a complex sparse matrix")
    if value.dtype.kind not in "fiu":
        raise ArgumentTypeError(
            f"{name} must be a sparse matrix of real numbers; got dtype {value.dtype}"
        )
    if value.ndim != 2:
        raise DimensionError(f"{name} has shape {value.shape}; expected a 2-D matrix")
    matrix = scipy.sparse.csr_array(value, dtype=float, copy=True)
    matrix.sum_duplicates()
    rows, cols = matrix.shape
    if rows != cols:
        raise DimensionError(f"{name} has shape {matrix.shape}; expected a square (n, n) matrix")
    if size is not None and rows != size:
        origin = f" to match {size_from}" if size_from else ""
        raise DimensionError(f"{name} has shape {matrix.shape}; expected ({size}, {size}){origin}")
    if rows == 0:
        raise DimensionError(f"{name} is empty; expected at least a (1, 1) matrix")
    if not np.all(np.isfinite(matrix.data)):
        coo = matrix.tocoo()
        bad = np.flatnonzero(~np.isfinite(coo.data))[0]
        raise NonFiniteError(
            f"{name} contains non-finite entries ({coo.data[bad]} at "
            f"[{int(coo.row[bad])}, {int(coo.col[bad])}])"
        )
    matrix.eliminate_zeros()
    return matrix


def sparse_symmetrized(
    matrix: SparseMatrix, name: str, skew: bool = False, rtol: float = SYMMETRY_RTOL
) -> SparseMatrix:
    """The (skew-)symmetric part of a sparse `matrix`, rejecting far-off input.

    As `workbench.checks.symmetrized`: the relative asymmetry
    ``||a -+ a.T||_F / (2 ||a||_F)`` must not exceed `rtol`.

    Parameters
    ----------
    matrix : scipy.sparse array, shape (n, n)
        Square, as `as_sparse_square` returns it.
    name : str
        Argument name used in error messages.
    skew : bool
        Take the skew-symmetric part instead.
    rtol : float
        Largest relative asymmetry accepted.

    Returns
    -------
    scipy.sparse array, shape (n, n)
        `matrix` itself if it is exactly (skew-)symmetric, else a new CSR
        array.
    """
    partner = -matrix.T if skew else matrix.T
    scale = scipy.sparse.linalg.norm(matrix)
    if scale == 0.0:
        return matrix
    defect = scipy.sparse.linalg.norm(matrix - partner) / (2.0 * scale)
    if defect > rtol:
        kind = "skew-symmetric" if skew else "symmetric"
        raise NotSymmetricError(
            f"{name} is not {kind} (relative defect {defect:.1e}; tolerance {rtol:.0e})"
        )
    if defect == 0.0:
        return matrix
    result = scipy.sparse.csr_array(0.5 * (matrix + partner))
    result.eliminate_zeros()
    return result


class SparseCholesky:
    r"""Sparse factorization ``a = P^T L D L^T P`` of a symmetric positive
    definite matrix, and solves with it.

    SuperLU (`scipy.sparse.linalg.splu`) with a symmetric fill-reducing
    ordering and diagonal pivots only: for a symmetric matrix, elimination
    without pivoting succeeds with positive pivots ``D`` exactly when the
    matrix is positive definite, so the factorization is the definiteness
    check. A pivot below ``SINGULARITY_RTOL n eps`` of its own diagonal
    entry means the matrix is singular to working precision, whatever the
    scales of its coordinates: the pivots of the Jacobi-scaled matrix
    ``diag(a)^{-1/2} a diag(a)^{-1/2}`` are ``D_i / a_ii``, and its
    smallest eigenvalue is below the smallest of them (its largest is at
    least 1).

    Parameters
    ----------
    matrix : scipy.sparse array, shape (n, n)
        Symmetric (as `sparse_symmetrized` returns it).
    name : str
        Argument name for the messages.
    stiffness : bool
        If true, a singular matrix raises `SingularStiffnessError` with a
        message on rigid-body modes.

    Raises
    ------
    NotPositiveDefiniteError
        A zero, negative or off-diagonal pivot, or a pivot below the limit.
    """

    def __init__(self, matrix: SparseMatrix, name: str, stiffness: bool = False) -> None:
        n = matrix.shape[0]
        try:
            lu = scipy.sparse.linalg.splu(
                scipy.sparse.csc_array(matrix),
                permc_spec="MMD_AT_PLUS_A",
                diag_pivot_thresh=0.0,
                options={"SymmetricMode": True},
            )
        except RuntimeError:  # an exactly zero pivot
            raise singular_error(stiffness)(
                f"{name} is singular (a zero pivot in its sparse Cholesky factorization)"
                + (f": {RIGID_BODY_ADVICE}" if stiffness else "; expected positive definite")
            ) from None
        pivots = lu.U.diagonal()
        if not np.array_equal(lu.perm_r, lu.perm_c) or np.any(pivots <= 0.0):
            worst = float(pivots.min())
            raise NotPositiveDefiniteError(
                f"{name} is not positive definite (its sparse Cholesky factorization "
                f"meets the pivot {worst:.1e}){definiteness_note(stiffness)}"
            )
        diagonal = np.empty(n)  # each pivot's own diagonal entry (Pr a Pc = L U)
        diagonal[lu.perm_c] = matrix.diagonal()
        scaled = pivots / diagonal
        ratio = float(scaled.min())
        limit = SINGULARITY_RTOL * n * np.finfo(float).eps
        if ratio < limit:
            raise singular_error(stiffness)(
                f"{name} is singular to working precision: a pivot of its sparse Cholesky "
                f"factorization is {ratio:.1e} of its diagonal entry (below the limit "
                f"{limit:.1e}); {NEAR_SINGULAR_CAUSES}"
            )
        self._lu = lu
        self.n = n

    def solve(self, rhs: ArrayLike) -> FloatArray:
        """``a^{-1} rhs`` for a vector or a matrix of columns.

        Parameters
        ----------
        rhs : array_like, shape (n,) or (n, k)
            Right-hand side(s).

        Returns
        -------
        ndarray, shape of `rhs`
        """
        return self._lu.solve(np.asarray(rhs, dtype=float))

    @property
    def nnz(self) -> int:
        """Number of stored entries of the factors (the fill)."""
        return int(self._lu.L.nnz + self._lu.U.nnz)
