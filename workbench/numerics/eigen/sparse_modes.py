r"""The lowest mode pairs of a sparse gyroscopic system, by shift-invert Arnoldi.

The second route (`modal_analysis(system, count=r)` takes
`workbench.numerics.eigen.quadratic_modes`); the tests and
``benchmarks/sparse_modes.py`` check one against the other. Here also
`pair_residuals`, the residual both are measured by.

For ``M x' + G x = 0`` (Eq. 2) the pairs satisfy ``G y_r = w_r M z_r`` and
``G z_r = -w_r M y_r`` (Eq. 10 column by column): the complex mode
``v_r = y_r + i z_r`` has ``G v_r = -i w_r M v_r``. Shift-invert about 0
turns the lowest frequencies into the largest eigenvalues ``+-i / w_r`` of

.. math:: T = G^{-1} M, \qquad
          T \begin{bmatrix} a \\ b \end{bmatrix}
          = \begin{bmatrix} -b \\ k^{-1} (m a + g b) \end{bmatrix}

(``G^{-1} = [[0, -k^{-1}], [k^{-1}, k^{-1} g k^{-1}]]`` and
``M = blockdiag(m, k)``: the ``k`` of ``M`` cancels one solve), so one
step costs one solve with the sparse Cholesky factor of ``k``
(`workbench.numerics.sparse.SparseCholesky`, factored once when the system is
built) and two sparse products; no 2n x 2n matrix is formed or factored.
ARPACK's Arnoldi iteration (`scipy.sparse.linalg.eigs`) runs on ``T`` in
the coordinates ``D x`` with ``D = diag(M)^{1/2}``, which makes its
Euclidean inner product close to the energy one (on a finely meshed beam,
whose rotations and translations differ in scale by 1e8, the residuals
drop from 1e-5 to 1e-8). The real and imaginary parts of the r
eigenvectors with ``1 / w > 0``, made M-orthonormal, span the pairs'
planes; the Rayleigh-Ritz projection of ``G`` on them is a small dense
skew matrix whose modal pairs (`workbench.numerics.eigen.skew_modes`) give the
frequencies from ``G`` itself and ``P`` exactly M-orthonormal to rounding.
See docs/theory.md, "Lowest modes of sparse models".
"""

from collections.abc import Callable
from typing import Protocol, cast

import numpy as np
import scipy.linalg
import scipy.sparse.linalg

from ...errors import NumericalError
from ...types import FloatArray, Matrix
from ..sparse import SparseCholesky
from .skew_modes import skew_pairs

__all__ = ["ACCEPTED_RESIDUAL", "GyroscopicPencil", "lowest_pairs", "pair_residuals"]

#: Largest relative residual (`pair_residuals`) of a returned pair: the
#: rounding floor of an ill-scaled model (a finely meshed beam: 1e-9 to
#: 1e-8 at n = 10^4 for python-control's and ARPACK's routes alike).
ACCEPTED_RESIDUAL = 1e-6

#: Gram eigenvalues below this fraction of the largest mark a direction of
#: ``[X, T X]`` that repeats others (a pair's plane found twice).
_RANK_RTOL = 1e-10


# Two classes, since a protocol's own constructor takes (*args, **kwargs),
# which tests/test_api_docs.py would count as arguments to document.
class _PencilMatrices(Protocol):
    """The matrices of ``m q'' + g q' + k q = 0`` and of Eq. (3)."""

    @property
    def n(self) -> int:
        """Number of coordinates."""
        ...

    @property
    def m(self) -> Matrix:
        """The mass matrix, n x n."""
        ...

    @property
    def g(self) -> Matrix:
        """The gyroscopic matrix, n x n."""
        ...

    @property
    def M(self) -> Matrix:
        """``blockdiag(m, k)``, 2n x 2n."""
        ...

    @property
    def G(self) -> Matrix:
        """``[[g, k], [-k, 0]]``, 2n x 2n."""
        ...


class GyroscopicPencil(_PencilMatrices, Protocol):
    """What the sparse eigen routes read of a gyroscopic system.

    The matrices ``n``, ``m``, ``g``, ``M``, ``G`` (as
    `workbench.plant.GyroscopicSystem` has them), whether they are
    sparse, and the Cholesky factor of ``k`` that the routes solve with.
    """

    @property
    def is_sparse(self) -> bool:
        """True if the matrices are `scipy.sparse` (then `k_factor` is a
        `SparseCholesky`)."""
        ...

    @property
    def k_factor(self) -> FloatArray | SparseCholesky | None:
        """The factor of ``k``: sparse (`SparseCholesky`) for a sparse
        system, else the dense lower Cholesky factor (None: k singular, a
        plant these routes do not take)."""
        ...


def _inverse_operator(system: GyroscopicPencil) -> Callable[[FloatArray], FloatArray]:
    """``x -> T x = G^{-1} M x`` (Eq. 3): with ``M = blockdiag(m, k)``,
    ``T [a; b] = [-b; k^{-1} (m a + g b)]``, one solve with `k`."""
    n, m, g, k_factor = system.n, system.m, system.g, system.k_factor
    solve: Callable[[FloatArray], FloatArray]
    if system.is_sparse:
        solve = cast(SparseCholesky, k_factor).solve
    else:

        def solve(rhs: FloatArray) -> FloatArray:
            return scipy.linalg.cho_solve((k_factor, True), rhs, check_finite=False)

    def apply(x: FloatArray) -> FloatArray:
        a, b = x[:n], x[n:]
        return np.concatenate([-b, solve(m @ a + g @ b)])

    return apply


def lowest_pairs(
    system: GyroscopicPencil, count: int, *, tol: float = 0.0, seed: int = 0
) -> tuple[FloatArray, FloatArray]:
    """Frequencies and modal vectors of the `count` lowest pairs of a sparse system.

    ARPACK's implicitly restarted Arnoldi iteration
    (`scipy.sparse.linalg.eigs`) for the 2r eigenvalues ``+-i / w`` of
    largest modulus of ``T = G^{-1} M`` (one sparse solve with `k` per
    step), in the coordinates ``D x``, ``D = diag(M)^{1/2}``, where the
    Euclidean inner product ARPACK uses approximates the energy one; then
    Rayleigh-Ritz on ``G`` (module docstring).

    Parameters
    ----------
    system : GyroscopicPencil
        A sparse system (``system.is_sparse``), ``0 < count < n``.
    count : int
        Number r of pairs.
    tol : float
        ARPACK's relative accuracy of the Ritz values (0: machine precision).
    seed : int
        Seed of the random starting vector.

    Returns
    -------
    frequencies : ndarray, shape (r,)
        Ascending ``w_r`` from the Rayleigh-Ritz projection of ``G``.
    p : ndarray, shape (2n, 2r)
        Columns ``y_1, z_1, ...`` with ``G y_r = w_r M z_r``, M-orthonormal.

    Raises
    ------
    NumericalError
        If ARPACK does not converge or the pairs' residuals
        (`pair_residuals`) exceed `ACCEPTED_RESIDUAL`.
    """
    size = 2 * system.n
    inverse_operator = _inverse_operator(system)
    scale = np.sqrt(system.M.diagonal())
    operator = scipy.sparse.linalg.LinearOperator(
        (size, size), matvec=lambda x: scale * inverse_operator(x / scale), dtype=float
    )
    start = np.random.default_rng(seed).standard_normal(size)
    try:
        values, vectors = scipy.sparse.linalg.eigs(
            operator, k=min(2 * count, size - 2), which="LM", v0=start, tol=tol
        )
    except scipy.sparse.linalg.ArpackNoConvergence as error:
        raise NumericalError(
            f"the Arnoldi iteration for the {count} lowest pairs did not converge "
            f"({len(error.eigenvalues)} of {2 * count} eigenvalues)"
        ) from None
    positive = values.imag > 0  # T v = (i / w) v: y = Re v, z = Im v (G y = w M z)
    modes = vectors[:, positive] / scale[:, None]
    ritz = np.empty((size, 2 * modes.shape[1]))
    ritz[:, 0::2], ritz[:, 1::2] = modes.real, modes.imag
    ritz, _, _ = _m_normalized(ritz, system.M @ ritz)
    projected = ritz.T @ (system.G @ ritz)
    frequencies, modal = skew_pairs(0.5 * (projected - projected.T))
    if frequencies.size < count:
        raise NumericalError(
            f"the Arnoldi iteration found {frequencies.size} pairs; {count} were asked for"
        )
    order = np.argsort(frequencies, kind="stable")[:count]
    columns = np.column_stack([2 * order, 2 * order + 1]).ravel()
    frequencies, p = frequencies[order], ritz @ modal[:, columns]
    worst = pair_residuals(system, frequencies, p).max()
    if not worst <= ACCEPTED_RESIDUAL:
        raise NumericalError(
            f"the {count} lowest pairs have a relative residual of {worst:.1e} "
            f"(accepted: {ACCEPTED_RESIDUAL:.0e}): the model is too ill-conditioned"
        )
    return frequencies, p


def _m_normalized(
    vectors: FloatArray, m_vectors: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(Q, M Q, R)`` with ``vectors = Q R`` M-orthonormal (rank-revealing:
    directions below `_RANK_RTOL` of the largest are dropped, R then has
    fewer rows)."""
    gram = vectors.T @ m_vectors
    values, rotation = scipy.linalg.eigh(0.5 * (gram + gram.T))
    keep = values > _RANK_RTOL * max(values[-1], np.finfo(float).tiny)
    scale = rotation[:, keep] / np.sqrt(values[keep])
    link = (rotation[:, keep] * np.sqrt(values[keep])).T
    return vectors @ scale, m_vectors @ scale, link


def pair_residuals(system: GyroscopicPencil, frequencies: FloatArray, p: FloatArray) -> FloatArray:
    r"""Relative residual of each pair as an eigenpair of ``T = G^{-1} M``.

    For the complex mode ``v_r = y_r + i z_r``, ``G v_r = -i w_r M v_r``,
    that is ``T v_r = (i / w_r) v_r``;

    .. math:: \rho_r = w_r \frac{\|T v_r - (i / w_r) v_r\|_M}{\|v_r\|_M},

    the residual shift-invert methods converge on, near ``eps`` for an
    accurate pair and well conditioned for the lowest pairs. (A residual of
    ``G v_r + i w_r M v_r`` is not: for the lowest modes of a fine FE mesh
    ``k q`` is a small difference of large stiffness terms, whose rounding
    alone can exceed 1e-8 of it.) ``T [a; b] = [-b; k^{-1} (m a + g b)]``
    costs one solve with `k` per column.

    Parameters
    ----------
    system : GyroscopicPencil
        The system (sparse or dense), e.g. a `GyroscopicSystem`.
    frequencies : ndarray, shape (r,)
        The ``w_r``, positive.
    p : ndarray, shape (2n, 2r)
        Columns ``y_1, z_1, ...``.

    Returns
    -------
    ndarray, shape (r,)
        ``rho_r``.
    """
    inverse_operator = _inverse_operator(system)
    big_m = system.M
    y, z = p[:, 0::2], p[:, 1::2]
    t_y, t_z = inverse_operator(y), inverse_operator(z)
    # T y = -z / w and T z = y / w
    real = t_y + z / frequencies
    imaginary = t_z - y / frequencies
    residual = np.sum(real * (big_m @ real) + imaginary * (big_m @ imaginary), axis=0)
    size = np.sum(y * (big_m @ y) + z * (big_m @ z), axis=0)
    return frequencies * np.sqrt(np.maximum(residual, 0.0) / size)
