r"""Symmetric eigendecomposition with a blocked back transformation.

LAPACK ``syevd`` reduces ``H`` to tridiagonal form ``T = Q^T H Q``
(``sytrd``), finds the eigenvectors ``Z`` of ``T`` by divide and conquer
(``stedc``) and forms ``V = Q Z`` with ``ormtr``, which applies the
Householder reflectors of ``Q`` 32 at a time, in a workspace of ``2 N^2``
numbers allocated afresh at each call. `eigh_lower` makes the same three
steps (``stedc`` through ``stevd``, whose workspace is half as large), the
last one with blocks of `BLOCK` reflectors in the compact WY form
``Q_b = I - W T_b W^T``, whose triangular factor comes from the UT
transform (Joffrain, Low, Quintana-Orti, van de Geijn, van Zee,
"Accumulating Householder transformations, revisited", ACM TOMS 32, 2006):

.. math:: T_b^{-1} = \operatorname{striu}(W^T W) + \operatorname{diag}(1 / \tau_i).

The blocks are applied to ``stevd``'s F-ordered ``Z`` in place, a block of
rows at a time, through `workbench.numerics.eigen.strided_blas` (the f2py wrappers
would copy each block of rows in and out).
`benchmarks/symmetric_eigen.py` prints both, stage by stage. Eigenvalues
are those of ``stedc``; the residual
``||H V - V diag(w)||`` and ``||V^T V - I||`` are ``syevd``'s to a few
percent (the benchmark; tests/test_symmetric_eigen.py).
"""

import numpy as np
import scipy.linalg

from ...errors import NumericalError
from ...types import FloatArray
from .strided_blas import gemm

_BLAS, _LAPACK = scipy.linalg.blas, scipy.linalg.lapack

#: Householder reflectors applied together in the back transformation (a
#: tuning constant: large blocks make the updates BLAS-3, small ones keep
#: the triangular factor ``T_b`` and the workspace small).
BLOCK = 128


def _apply_reflectors(
    reduced: FloatArray, tau: FloatArray, vectors: FloatArray, block: int = BLOCK
) -> FloatArray:
    """``V = Q Z`` in place in `vectors` (``Z``, F-ordered).

    `reduced` and `tau` are ``sytrd``'s (lower): reflector ``i`` is
    ``H_i = I - tau_i w_i w_i^T`` with ``w_i = [0_{i+1}; 1; reduced[i+2:, i]]``
    and ``Q = H_0 H_1 ... H_{N-2}``: the last block first, each changing the
    rows below its first reflector's (a column-strided block of `vectors`,
    updated in place by `workbench.numerics.eigen.strided_blas`).
    """
    size = reduced.shape[0]
    count = size - 1
    for start in reversed(range(0, count, block)):
        stop = min(start + block, count)
        width = stop - start
        diagonal = np.arange(width)
        w = np.array(reduced[start + 1 :, start:stop], order="F")  # rows start + 1 ..
        top = w[:width]  # unit lower triangular: only this square holds other entries
        top[...] = np.tril(top, -1)  # a selection, not a product: the rest may be NaN
        top[diagonal, diagonal] = 1.0
        taus = tau[start:stop]
        identity = taus == 0.0  # H_i = I: its column of W is zero
        if identity.any():
            w[:, identity] = 0.0
        t_inverse = np.triu(_BLAS.dsyrk(1.0, w, trans=1), 1)  # upper triangle of W^T W
        t_inverse[diagonal, diagonal] = 1.0 / np.where(identity, 1.0, taus)
        w_t = _BLAS.dtrsm(1.0, t_inverse, w, side=1, lower=0)  # W T_b
        rows = vectors[start + 1 :]  # V <- Q_b V = V - (W T_b) (W^T V) in these rows
        product = gemm(1.0, w, rows, 0.0, np.empty((width, size), order="F"), transpose_a=True)
        gemm(-1.0, w_t, product, 1.0, rows)
    return vectors


def eigh_lower(h: FloatArray, block: int = BLOCK) -> tuple[FloatArray, FloatArray]:
    """Eigenvalues (ascending) and eigenvectors of a symmetric `h`.

    Parameters
    ----------
    h : ndarray
        F-ordered square matrix whose lower triangle holds the symmetric
        matrix; overwritten.
    block : int
        Householder reflectors applied together in the back transformation.

    Returns
    -------
    eigenvalues : ndarray
    vectors : ndarray
        The eigenvectors as columns, F-ordered: ``stevd``'s array, changed
        in place.
    """
    size = h.shape[0]
    if size == 1:
        return h[0].copy(), np.ones((1, 1), order="F")
    lwork = int(_LAPACK.dsytrd_lwork(size, lower=1)[0])
    reduced, diagonal, off_diagonal, tau, info = _LAPACK.dsytrd(
        h, lower=1, lwork=lwork, overwrite_a=1
    )
    if info != 0:  # only an illegal argument: cannot happen here
        raise NumericalError(f"tridiagonal reduction failed (info={info})")
    eigenvalues, z, info = _LAPACK.dstevd(
        diagonal, off_diagonal, compute_v=1, overwrite_d=1, overwrite_e=1
    )
    if info != 0:
        raise NumericalError(f"tridiagonal eigensolver failed to converge (info={info})")
    return eigenvalues, _apply_reflectors(reduced, tau, z, block)
