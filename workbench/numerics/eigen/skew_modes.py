r"""Dense eigensolvers of Meirovitch's real-symmetric modal analysis.

The numerical core of `workbench.plant.modal` (whose docstring and
docs/theory.md describe the method): the modal pairs of the real
skew-symmetric ``S = L^{-1} G L^{-T}`` from one symmetric eigenproblem of
order 2n (``g != 0``) or from the singular value decomposition of
``B = L_m^{-1} L_k`` (``g = 0``).

The symmetric problem is ``S^T S`` (eigenvalues ``w^2``, each twice) when
the ``w^2`` span less than `WIDE_SPREAD` (the largest from the diagonal of
``S^T S``, the smallest by a few power iterations with ``S^{-1}``). For a
wider spectrum (strongly
gyroscopic systems: slow precession modes far below the nutation modes) it
is ``F = S^T S / L - l (S^T S)^{-1}`` with ``L`` and ``l`` the estimates of
the largest and smallest ``w^2``: the same eigenvectors, eigenvalues
``phi = w^2 / L - l / w^2`` (each twice) increasing with ``w``, so that the
low ``w^2`` are resolved relative to themselves (``S^T S`` alone resolves
them only to ``eps L``) and the high ones as before. The inverse is
structured like ``S``:

.. math:: S^{-1} = \begin{bmatrix} 0 & -B^{-T} \\ B^{-1} & L_k^{-1} g L_k^{-T}
          \end{bmatrix}, \qquad B^{-1} = L_k^{-1} L_m .

A cluster of eigenvalues (close or repeated frequencies) is resolved on the
projections of ``S`` (and ``S^{-1}``) on its basis: directly when all its
frequencies are equal (`_repeated_pairs`, no eigensolver), else recursively,
down to the Hermitian eigenproblem of ``i K``.

Units do not matter: every threshold of the solver is relative, so that
scaling ``m``, ``g`` and ``k`` (a change of units) scales the frequencies
and leaves the modes, up to rounding (the plant's matrices are bounded,
`workbench.plant.gyroscopic`, so that their products stay within float64).
What is left is the spread of the frequencies themselves: beyond
`MAX_SPREAD` (``w_max / w_min``) the squared problem leaves float64, and
the analysis is refused (`NumericalError`) before its eigenproblem is
solved; a floating-point overflow, invalid operation or division by zero
anywhere in it is an error too, never a result of zeros and infinities.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, TypeAlias

import numpy as np
import scipy.linalg

from ...errors import NumericalError
from ...types import BoolArray, FloatArray, IntArray
from .strided_blas import gemm, lower_times, syrk_lower
from .symmetric_eigen import eigh_lower
from .triangular import lower_gram

#: Eigenvalues of the symmetric problem closer than this fraction of the
#: largest are resolved together (a cluster), by a projected problem;
#: pairs farther apart are accurate to ``eps / CLUSTER_RTOL``.
CLUSTER_RTOL = 1e-5

#: Largest cluster (columns) that `_merge_near_clusters` makes from clusters
#: at most one pair apart.
MERGED_CLUSTER_MAX = 64

#: Isolated pairs whose frequency the eigenvalue gives only to more than
#: ``eps / _RAYLEIGH_RTOL`` relative take it from a Rayleigh quotient of
#: ``S`` (or of ``S^{-1}`` for the low branch of ``F``) instead.
_RAYLEIGH_RTOL = 1e-2

#: Estimated ratio of the largest to the smallest ``w^2`` above which the
#: symmetric problem includes the inverse (see the module docstring).
WIDE_SPREAD = 1e4

#: A cluster is a repeated frequency (resolved without an eigensolver) when
#: ``K^T K x = w^2 x`` to this relative residual for probe vectors ``x``
#: (about 2e-15 for 250 identical rotors).
_DEGENERATE_RTOL = 3e-14

_BLAS, _LAPACK = scipy.linalg.blas, scipy.linalg.lapack

#: Block columns of the triangular products on strided views.
_BLOCK = 128

#: Steps and block size of the power iterations that estimate the extremes.
_POWER_STEPS, _POWER_BLOCK = 3, 2

#: Largest spread ``w_max / w_min`` of a plant's frequencies the dense
#: gyroscopic route resolves: its squared problem holds ``(w_max / w_min)^2``.
MAX_SPREAD = 1e150


def _triangular_blas(
    routine: Callable[..., Any],
    lower: FloatArray,
    matrix: FloatArray,
    transpose: bool,
    right: bool,
    alpha: float,
    overwrite: bool,
) -> FloatArray:
    """scipy's f2py ``trmm`` or ``trsm`` (`routine`) with the lower triangle `lower`."""
    return routine(
        alpha,
        lower,
        matrix,
        side=int(right),
        lower=1,
        trans_a=int(transpose),
        overwrite_b=int(overwrite),
    )


def _lower_times(
    lower: FloatArray,
    matrix: FloatArray,
    transpose: bool = False,
    right: bool = False,
    alpha: float = 1.0,
    overwrite: bool = False,
) -> FloatArray:
    """``alpha op(lower) @ matrix`` (or ``alpha matrix @ op(lower)``), BLAS ``trmm``,
    a new array unless `overwrite` lets BLAS work in `matrix` (F-ordered)
    (`workbench.numerics.eigen.strided_blas.lower_times` works in place on strided views)."""
    return _triangular_blas(_BLAS.dtrmm, lower, matrix, transpose, right, alpha, overwrite)


def skew_congruence(lower: FloatArray, g: FloatArray, solve: bool = False) -> FloatArray:
    """``T g T^T`` (with `solve`: ``T^{-1} g T^{-T}``) of a lower triangular
    ``T`` (`lower`, zero above its diagonal) and the skew `g`: exactly skew.

    Two triangular products (``trmm``; with `solve`, ``trsm``), the second
    in place in the first, then the skew part ``(X - X^T) / 2``. A
    C-ordered `g` is read as its transpose, the F-ordered ``-g``. (Computing
    only the lower triangle of the second product saves a third of its
    flops, but not time, and is less accurate.)

    Parameters
    ----------
    lower : ndarray, shape (n, n)
        ``T``, lower triangular (nonsingular with `solve`).
    g : ndarray, shape (n, n)
        Skew-symmetric.
    solve : bool
        Congruence with ``T^{-1}`` instead of ``T``.

    Returns
    -------
    ndarray, shape (n, n)
        Exactly skew-symmetric.
    """
    product = _lower_solve if solve else _lower_times
    if g.flags.c_contiguous and not g.flags.f_contiguous:
        left = product(lower, g.T, alpha=-1.0)
    else:
        left = product(lower, g)
    both = product(lower, left, transpose=True, right=True, overwrite=True)
    result = both - both.T
    result *= 0.5
    return result


def _lower_product(lower: FloatArray, other: FloatArray, block: int = _BLOCK) -> FloatArray:
    """``T L`` of two lower triangular matrices (zero above their diagonals):
    lower triangular, in n^3 / 3 flops (``trmm`` of the trailing triangle of
    ``T`` on each block column of ``L``, in place)."""
    result = np.array(other, order="F")
    n = result.shape[0]
    for start in range(0, n, block):
        stop = min(start + block, n)
        lower_times(lower[start:, start:], result[start:, start:stop])
    return result


def _lower_solve(
    lower: FloatArray,
    matrix: FloatArray,
    transpose: bool = False,
    right: bool = False,
    alpha: float = 1.0,
    overwrite: bool = False,
) -> FloatArray:
    """``alpha op(lower)^{-1} matrix`` (or ``alpha matrix op(lower)^{-1}``), BLAS
    ``trsm``, a new array unless `overwrite` (as `_lower_times`)."""
    return _triangular_blas(_BLAS.dtrsm, lower, matrix, transpose, right, alpha, overwrite)


def blas_product(
    a: FloatArray, b: FloatArray, alpha: float = 1.0, transpose_a: bool = False
) -> FloatArray:
    """``alpha op(a) @ b`` by scipy's BLAS ``gemm``, F-ordered.

    All products of the solver go to scipy's BLAS, which also runs the
    eigensolver: numpy's ``@`` calls numpy's own OpenBLAS, whose threads
    then compete with scipy's (still spinning after the previous call) for
    the cores.

    Parameters
    ----------
    a, b : ndarray
        2-D float64 operands (C- or F-ordered; others are copied).
    alpha : float
        Scale of the product.
    transpose_a : bool
        Use ``a^T`` (``op``).

    Returns
    -------
    ndarray
        A new F-ordered array.
    """
    if not a.flags.f_contiguous and a.flags.c_contiguous:
        a, transpose_a = a.T, not transpose_a
    transpose_b = False
    if not b.flags.f_contiguous and b.flags.c_contiguous:
        b, transpose_b = b.T, True
    return _BLAS.dgemm(alpha, a, b, trans_a=int(transpose_a), trans_b=int(transpose_b))


def _syrk(
    alpha: float, matrix: FloatArray, transpose: int, accumulated: FloatArray | None = None
) -> FloatArray:
    """``alpha A^T A`` (`transpose`) or ``alpha A A^T``, lower triangle, plus
    `accumulated` (overwritten) if given."""
    if accumulated is None:
        return _BLAS.dsyrk(alpha, matrix, trans=transpose, lower=1)
    return _BLAS.dsyrk(
        alpha, matrix, trans=transpose, beta=1.0, c=accumulated, lower=1, overwrite_c=1
    )


def lower_inverse(factor: FloatArray) -> FloatArray:
    """Inverse of a lower triangular Cholesky factor (LAPACK ``trtri``).

    For ``L_m``: ``S`` and the back transformation ``x_1 = L_m^{-T} v_1``
    use the same computed inverse, so that their rounding errors cancel in
    ``P^T G P``: with triangular solves instead, ``P^T G P + A`` is 3 to 5
    times larger (measured at n = 600). ``L_k`` enters
    ``S`` itself (``B = L_m^{-1} L_k``), so its half of the back
    transformation is a triangular solve with ``L_k^T`` and ``L_k^{-1}`` is
    never formed. Also ``B^{-1}``, for ``S^{-1}``.

    Parameters
    ----------
    factor : ndarray, shape (n, n)
        Lower triangular and nonsingular (zero above its diagonal).

    Returns
    -------
    ndarray, shape (n, n)
        Lower triangular.
    """
    inverse, info = _LAPACK.dtrtri(factor, lower=1)
    if info != 0:  # cannot happen for a factor that passed the checks
        raise NumericalError(f"triangular inverse failed (info={info})")
    return inverse


def _skew_blocks(
    m_inverse: FloatArray, k_factor: FloatArray, g: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The blocks ``S_g = L_m^{-1} g L_m^{-T}`` and ``B = L_m^{-1} L_k`` (lower triangular)."""
    return skew_congruence(m_inverse, g), _lower_product(m_inverse, k_factor)


def _power_estimate(apply: Callable[[FloatArray], FloatArray], size: int) -> float:
    """Estimate (from below, within a small factor) of ``||K||_2^2``.

    `apply(v)` returns ``K v`` for a block of vectors; a few steps of block
    power iteration on ``K^T K = -K K`` from fixed start vectors.
    """
    vectors = np.cos(np.outer(np.arange(size) + 0.5, np.arange(1, _POWER_BLOCK + 1)))
    estimate = 0.0
    for step in range(_POWER_STEPS):
        vectors /= np.linalg.norm(vectors, axis=0)
        image = apply(vectors)
        estimate = max(estimate, float(np.max(np.einsum("ij,ij->j", image, image))))
        if step + 1 < _POWER_STEPS:  # the last step's next iterate would not be used
            # K K v scaled by a power of two (exactly: the direction is unchanged), so
            # that its squares do not overflow where ||K||^2 alone would not
            largest = float(np.max(np.abs(image)))
            scale = math.ldexp(1.0, -math.frexp(largest)[1]) if largest > 0.0 else 1.0
            vectors = apply(image * scale)
    return estimate


class _SkewBlocks:
    """``K = [[X, Y], [-Y^T, Z]]`` applied through its n x n blocks.

    ``X`` and ``Z`` are skew (``None`` for zero); ``Y = sign op(T)`` with
    ``T`` lower triangular and ``op`` the transpose if `transposed`.
    ``S`` is ``(S_g, B, None)``, ``S^{-1}`` is ``(None, -B^{-T}, S_g')``.
    """

    def __init__(
        self,
        x: FloatArray | None,
        t: FloatArray,
        z: FloatArray | None,
        transposed: bool = False,
        sign: float = 1.0,
    ) -> None:
        self.x, self.t, self.z = x, t, z
        self.transposed, self.sign = transposed, sign
        self.n = t.shape[0]

    def _y(
        self, vectors: FloatArray, transpose: bool = False, right: bool = False, alpha: float = 1.0
    ) -> FloatArray:
        """``Y v``, ``Y^T v`` (`transpose`) or ``v Y`` / ``v Y^T`` (`right`)."""
        return _lower_times(
            self.t,
            vectors,
            transpose=self.transposed != transpose,
            right=right,
            alpha=alpha * self.sign,
        )

    def __matmul__(self, vectors: FloatArray) -> FloatArray:
        """``K @ vectors``, F-ordered: the products with ``Y`` in place in
        the result (`workbench.numerics.eigen.strided_blas`), those with ``X``, ``Z``
        accumulated into it."""
        n = self.n
        if not (vectors.flags.f_contiguous or vectors.flags.c_contiguous):
            vectors = np.asfortranarray(vectors)  # the strided products take either layout
        top, bottom = vectors[:n], vectors[n:]
        result = np.empty((2 * n, vectors.shape[1]), order="F")
        upper, lower = result[:n], result[n:]
        upper[...], lower[...] = bottom, top
        lower_times(self.t, upper, self.transposed, self.sign)  # Y v_2
        lower_times(self.t, lower, not self.transposed, -self.sign)  # -Y^T v_1
        if self.x is not None:
            gemm(1.0, self.x, top, 1.0, upper)
        if self.z is not None:
            gemm(1.0, self.z, bottom, 1.0, lower)
        return result

    def _y_column(self, index: IntArray) -> FloatArray:
        """``Y[:, index]``."""
        t = self.t[index] if self.transposed else self.t[:, index].T
        return self.sign * t.T

    def _y_row(self, index: IntArray) -> FloatArray:
        """``Y[index, :]`` as columns: ``Y^T[:, index]``."""
        t = self.t[:, index].T if self.transposed else self.t[index]
        return self.sign * t.T

    def column_dots(self, index: IntArray, vectors: FloatArray) -> FloatArray:
        """``K[:, index[j]] . vectors[:, j]`` for each j, without forming the columns."""
        n = self.n
        top, bottom = vectors[:n], vectors[n:]
        result = np.empty(index.size)
        upper = index < n
        first, second = np.flatnonzero(upper), np.flatnonzero(~upper)
        if first.size:  # K[:, i] = [X[:, i]; -Y^T[:, i]]
            rows = index[first]
            dots = -np.einsum("ij,ij->j", self._y_row(rows), bottom[:, first])
            if self.x is not None:
                dots += np.einsum("ij,ij->j", self.x[:, rows], top[:, first])
            result[first] = dots
        if second.size:  # K[:, n + i] = [Y[:, i]; Z[:, i]]
            rows = index[second] - n
            dots = np.einsum("ij,ij->j", self._y_column(rows), top[:, second])
            if self.z is not None:
                dots += np.einsum("ij,ij->j", self.z[:, rows], bottom[:, second])
            result[second] = dots
        return result

    def squared_blocks(
        self,
        alpha: float,
        blocks: list[FloatArray],
        written: Sequence[bool] = (False, False, False),
    ) -> tuple[bool, ...]:
        """Add the blocks of ``alpha K^T K`` (lower triangles) to `blocks`.

        ``K^T K = [[X^T X + Y Y^T, .], [Y^T X + Z Y^T, Y^T Y + Z^T Z]]``
        by ``syrk`` (accumulating in place), ``trmm`` (products with
        ``Y``) and, for ``Y Y^T`` and ``Y^T Y``, the triangular Gram matrix
        of `workbench.numerics.eigen.triangular` (``lauum``: a third of
        ``syrk``'s work).
        `blocks` are the views ``[top_left, bottom_left, bottom_right]`` of
        the symmetric problem's matrix, written in place; `written` says
        which of them hold a value to add to (the others are overwritten,
        the Gram matrices first so that both triangles are defined).
        Returns the new `written` (all true).
        """
        written = list(written)

        def add(index: int, value: FloatArray) -> None:
            if written[index]:
                blocks[index] += value
            else:
                blocks[index][...] = value
                written[index] = True

        t = self.t
        top = [(t, self.transposed)] + ([(self.x, True)] if self.x is not None else [])
        bottom = [(t, not self.transposed)] + ([(self.z, True)] if self.z is not None else [])
        for index, terms in ((0, top), (2, bottom)):
            for matrix, transpose in terms:  # A^T A (transpose) or A A^T
                if matrix is t:  # triangular: a third of the work
                    add(index, lower_gram(t, transpose, alpha))
                else:
                    beta = 1.0 if written[index] else 0.0
                    syrk_lower(alpha, matrix, beta, blocks[index], transpose=transpose)
                    written[index] = True
        if self.x is not None and not written[1]:  # Y^T X, in place in its block
            blocks[1][...] = self.x
            lower_times(self.t, blocks[1], not self.transposed, alpha * self.sign)
            written[1] = True
        elif self.x is not None:
            add(1, self._y(self.x, transpose=True, alpha=alpha))
        if self.z is not None:  # Z Y^T
            add(1, self._y(self.z, transpose=True, right=True, alpha=alpha))
        return tuple(written)

    def project(self, basis: FloatArray) -> FloatArray:
        """``U^T K U`` (exactly skew) for an orthonormal basis ``U``.

        ``U^T K U`` is the skew part of ``U_1^T (X U_1 + 2 Y U_2) - (Z U_2)^T U_2``.
        """
        n = self.n
        top, bottom = basis[:n], basis[n:]
        left = self._y(bottom, alpha=2.0)
        if self.x is not None:
            left += blas_product(self.x, top)
        product = blas_product(top, left, transpose_a=True)
        if self.z is not None:
            product -= blas_product(blas_product(self.z, bottom), bottom, transpose_a=True)
        return 0.5 * (product - product.T)


class _DenseSkew:
    """A dense skew matrix with the interface of `_SkewBlocks`."""

    def __init__(self, matrix: FloatArray) -> None:
        self.matrix = 0.5 * (matrix - matrix.T)

    def __matmul__(self, vectors: FloatArray) -> FloatArray:
        return blas_product(self.matrix, vectors)

    def column_dots(self, index: IntArray, vectors: FloatArray) -> FloatArray:
        return np.einsum("ij,ij->j", self.matrix[:, index], vectors)

    def squared(self, alpha: float, h: FloatArray | None = None) -> FloatArray:
        """``alpha K^T K (+ h)``, lower triangle (``syrk``)."""
        return _syrk(alpha, self.matrix, 1, h)

    def project(self, basis: FloatArray) -> FloatArray:
        product = blas_product(basis, blas_product(self.matrix, basis), transpose_a=True)
        return 0.5 * (product - product.T)

    def norm_estimate(self) -> float:
        """Estimate of ``||K||_2^2``, the largest eigenvalue of ``K^T K``."""
        return _power_estimate(self.__matmul__, self.matrix.shape[0])


class _Weights:
    """The symmetric problem ``F = a K^T K - beta K^{-T} K^{-1}``.

    Its eigenvalues ``phi = a w^2 - beta / w^2`` increase with ``w``;
    ``beta = 0`` is the plain squared problem.
    """

    def __init__(self, a: float = 1.0, beta: float = 0.0) -> None:
        self.a, self.beta = a, beta

    def squares(self, phi: FloatArray) -> FloatArray:
        """The root ``w^2 > 0`` of ``a w^2 - beta / w^2 = phi``."""
        if self.beta == 0.0:
            return np.maximum(phi, 0.0) / self.a
        root = np.sqrt(phi * phi + 4.0 * self.a * self.beta)
        # (phi + root) / 2a for phi > 0 and 2 beta / (root - phi) otherwise: no cancellation
        return np.where(
            phi > 0, (np.abs(phi) + root) / (2.0 * self.a), 2.0 * self.beta / (root + np.abs(phi))
        )

    def condition(self, squares: FloatArray, largest: float) -> FloatArray:
        """Relative sensitivity of ``w^2`` to an error ``eps largest`` in ``phi``."""
        slope = self.a * squares + self.beta / np.maximum(squares, np.finfo(float).tiny)
        return largest / np.maximum(slope, np.finfo(float).tiny)

    @property
    def middle(self) -> float:
        """``w^2`` below which ``beta / w^2`` dominates ``phi`` (the low branch)."""
        return np.sqrt(self.beta / self.a)


#: A skew matrix ``K`` as the solver applies it: by its n x n blocks or dense.
_Skew: TypeAlias = _SkewBlocks | _DenseSkew


def _weights(skew: _DenseSkew, inverse: _DenseSkew | None) -> _Weights:
    """The `_Weights` for `skew` and its `inverse` (None: the plain problem)."""
    if inverse is None:
        return _Weights()
    largest = skew.norm_estimate()
    if largest == 0.0:
        return _Weights()
    inverse_largest = inverse.norm_estimate()
    if largest * inverse_largest <= WIDE_SPREAD:
        return _Weights()
    return _Weights(1.0 / largest, 1.0 / inverse_largest)


def _clusters(eigenvalues: FloatArray) -> list[tuple[int, int]]:
    """Index ranges of clusters of the doubled eigenvalues.

    A gap wider than `CLUSTER_RTOL` of the largest magnitude separates
    clusters; a cluster of odd size is merged with the next, so that the
    ranges end at the gaps at even indices (and at the last eigenvalue).
    """
    scale = max(eigenvalues[-1], -eigenvalues[0], np.finfo(float).tiny)
    tolerance = CLUSTER_RTOL * scale
    cuts = np.flatnonzero(np.diff(eigenvalues) > tolerance) + 1
    bounds = [0, *cuts[cuts % 2 == 0].tolist(), eigenvalues.size]
    return list(zip(bounds[:-1], bounds[1:], strict=True))


def _merge_near_clusters(
    ranges: list[tuple[int, int]], limit: int = MERGED_CLUSTER_MAX
) -> list[tuple[int, int]]:
    """`ranges` with clusters at most one pair apart merged (the pair with
    them), up to `limit` columns: one projected problem instead of several
    (each projection reads the n x n blocks of ``K`` once)."""
    merged: list[tuple[int, int]] = []
    for start, stop in ranges:
        if stop - start > 2 and merged:
            first, last = merged[-1]
            if last - first == 2 and len(merged) > 1:  # cluster, pair, this cluster?
                before_first, before_last = merged[-2]
                if before_last - before_first > 2 and stop - before_first <= limit:
                    merged[-2:] = [(before_first, stop)]
                    continue
            elif last - first > 2 and stop - first <= limit:  # cluster, this cluster
                merged[-1] = (first, stop)
                continue
        merged.append((start, stop))
    return merged


def _columns(vectors: FloatArray, columns: IntArray) -> FloatArray:
    """``vectors[:, columns]``: a view where `columns` step by 2, else a copy.

    `columns` is ascending with steps of at least 2 (pair starts), so a span
    of ``2 (size - 1)`` means every step is 2.
    """
    if columns.size > 1 and columns[-1] - columns[0] == 2 * (columns.size - 1):
        return vectors[:, columns[0] : columns[-1] + 1 : 2]
    return vectors[:, columns]


def _flip_where(vectors: FloatArray, columns: IntArray, negative: BoolArray) -> None:
    flip = columns[negative]
    if flip.size:
        vectors[:, flip] = -vectors[:, flip]


def _orient_pairs(
    eigenvalues: FloatArray,
    vectors: FloatArray,
    pairs: IntArray,
    skew: _Skew,
    inverse: _Skew | None,
    weights: _Weights,
) -> FloatArray:
    """Orient isolated pairs in place so that ``z^T K y > 0``; frequencies.

    For a pair ``(y, z)`` of eigenvectors of the symmetric problem,
    ``K y = +-w z``. Where the root ``w^2`` of the eigenvalue ``phi`` is
    accurate to better than ``eps / _RAYLEIGH_RTOL`` relative, ``w`` is the
    root and the sign that of one row of ``K y`` (where ``z`` is largest)
    or, on the low branch (``beta / w^2 > a w^2``), of ``K^{-1} z = y / w``
    (where ``y`` is largest). Other pairs take ``w`` and the sign from the
    Rayleigh quotient ``z^T K y``, or ``y^T K^{-1} z = 1 / w`` on the low
    branch.
    """
    phi = 0.5 * (eigenvalues[pairs] + eigenvalues[pairs + 1])
    largest = max(eigenvalues[-1], -eigenvalues[0], np.finfo(float).tiny)
    squares = weights.squares(phi)
    frequencies = np.sqrt(squares)
    low = squares < weights.middle if weights.beta > 0.0 else np.zeros(pairs.size, dtype=bool)
    rayleigh = weights.condition(squares, largest) > 1.0 / _RAYLEIGH_RTOL
    high_sign = np.flatnonzero(~low & ~rayleigh)
    if high_sign.size:
        columns = pairs[high_sign]
        rows = np.argmax(np.abs(_columns(vectors, columns + 1)), axis=0)
        # (K y)_i = e_i^T K y = -(K e_i)^T y for skew K
        component = -skew.column_dots(rows, _columns(vectors, columns))
        _flip_where(vectors, columns + 1, component * vectors[rows, columns + 1] < 0)
    low_sign = np.flatnonzero(low & ~rayleigh)
    if low_sign.size:
        assert inverse is not None  # a low branch needs beta > 0, which comes with K^{-1}
        columns = pairs[low_sign]
        inverse_rows = np.argmax(np.abs(_columns(vectors, columns)), axis=0)
        # (K^{-1} z)_i = -(K^{-1} e_i)^T z should have the sign of y_i
        inverse_component = -inverse.column_dots(inverse_rows, _columns(vectors, columns + 1))
        negative = inverse_component * vectors[inverse_rows, columns] < 0
        _flip_where(vectors, columns + 1, negative)
    for branch, operator in ((~low, skew), (low, inverse)):
        chosen = np.flatnonzero(branch & rayleigh)
        if not chosen.size:
            continue
        columns = pairs[chosen]
        y, z = vectors[:, columns], vectors[:, columns + 1]
        if operator is skew:
            kappa = np.einsum("ij,ij->j", z, skew @ y)
            frequencies[chosen] = np.abs(kappa)
        else:
            assert inverse is not None  # a low branch needs beta > 0, which comes with K^{-1}
            kappa = np.einsum("ij,ij->j", y, inverse @ z)
            frequencies[chosen] = 1.0 / np.maximum(np.abs(kappa), np.finfo(float).tiny)
        _flip_where(vectors, columns + 1, kappa < 0)
    return frequencies


def _pairs_from_squared(
    eigenvalues: FloatArray,
    vectors: FloatArray,
    skew: _Skew,
    inverse: _Skew | None = None,
    weights: _Weights | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Modal pairs of a skew matrix ``K`` from the eigenpairs of ``F``.

    Parameters
    ----------
    eigenvalues, vectors : ndarray
        Ascending eigenvalues (each twice) and orthonormal eigenvectors of
        ``F = a K^T K - beta K^{-T} K^{-1}`` (`weights`; default ``K^T K``).
    skew : _SkewBlocks or _DenseSkew
        The matrix ``K``.
    inverse : _SkewBlocks or _DenseSkew, optional
        ``K^{-1}`` (needed when ``beta > 0``).

    Returns
    -------
    frequencies : ndarray
        The ``w_r``, from the roots of ``phi`` or Rayleigh quotients of
        ``K`` or ``K^{-1}`` (not of their squares).
    modal : ndarray
        Columns ``y_1, z_1, ...`` with ``K y_r = w_r z_r``.
    """
    weights = weights or _Weights()
    size = eigenvalues.size
    ranges = _clusters(eigenvalues)
    clusters = [(start, stop) for start, stop in ranges if stop - start > 2]
    # large problems only (never one range for the whole), and only clusters merge
    if size > 4 * MERGED_CLUSTER_MAX and len(clusters) > 1:
        ranges = _merge_near_clusters(ranges)
        clusters = [(start, stop) for start, stop in ranges if stop - start > 2]
    if len(ranges) == 1 and size > 2:
        low = weights.beta > 0.0 and weights.squares(eigenvalues[-1:])[0] < weights.middle
        return _hermitian_pairs(skew, inverse, vectors, low)
    starts = np.array([start for start, _ in ranges], dtype=int)
    pairs = starts[np.diff(starts, append=size) == 2]
    frequencies = np.empty(size // 2)
    modal = vectors  # oriented in place
    if pairs.size:
        frequencies[pairs // 2] = _orient_pairs(eigenvalues, vectors, pairs, skew, inverse, weights)
    for start, stop in clusters:
        basis = vectors[:, start:stop]
        projected_inverse = None
        if weights.beta != 0.0:
            assert inverse is not None  # beta > 0 comes with K^{-1}
            projected_inverse = inverse.project(basis)
        inner_frequencies, inner_modal = skew_pairs(skew.project(basis), projected_inverse)
        modal[:, start:stop] = _BLAS.dgemm(1.0, basis, inner_modal)  # F-ordered, as `modal`
        frequencies[start // 2 : stop // 2] = inner_frequencies
    return frequencies, modal


def skew_pairs(
    skew: FloatArray, inverse: FloatArray | None = None
) -> tuple[FloatArray, FloatArray]:
    """Modal pairs of a small dense skew matrix (a projected cluster).

    `inverse`, if given, is the projection of the full problem's inverse
    on the same basis, used when the cluster's frequencies spread widely.

    Parameters
    ----------
    skew : ndarray, shape (s, s)
        The matrix ``K`` (its skew part is taken).
    inverse : ndarray, shape (s, s), optional
        The projection of ``K^{-1}`` of the full problem.

    Returns
    -------
    frequencies : ndarray, shape (s // 2,)
        The ``w_r`` (not sorted).
    modal : ndarray, shape (s, s)
        Columns ``y_1, z_1, ...`` with ``K y_r = w_r z_r``, orthonormal.
    """
    repeated = _repeated_pairs(0.5 * (skew - skew.T))
    if repeated is None and inverse is not None:  # a low repeated frequency
        repeated = _repeated_pairs(0.5 * (inverse - inverse.T))
        if repeated is not None:  # K^{-1} y' = mu z' gives K z' = y' / mu
            values, swapped = repeated
            modal = np.empty_like(swapped)
            modal[:, 0::2], modal[:, 1::2] = swapped[:, 1::2], swapped[:, 0::2]
            repeated = 1.0 / values, modal
    if repeated is not None:
        return repeated
    dense = _DenseSkew(skew)
    dense_inverse = None if inverse is None else _DenseSkew(inverse)
    weights = _weights(dense, dense_inverse)
    h = dense.squared(weights.a)
    if weights.beta > 0.0:
        assert dense_inverse is not None  # `_weights` gives beta > 0 only with an inverse
        h = dense_inverse.squared(-weights.beta, h)
    eigenvalues, vectors = scipy.linalg.eigh(
        h, lower=True, overwrite_a=True, check_finite=False, driver="evd"
    )
    return _pairs_from_squared(eigenvalues, vectors, dense, dense_inverse, weights)


def _repeated_pairs(skew: FloatArray) -> tuple[FloatArray, FloatArray] | None:
    """Pairs of a skew ``K`` whose frequencies are all equal, or None.

    If ``K^T K = w^2 I`` (checked on two probe vectors), ``J = K / w`` is a
    complex structure (``J^2 = -I``) and any orthonormal ``y_r``,
    ``z_r = J y_r`` are pairs. The pivoted Cholesky factorization (LAPACK
    ``pstrf``) of the projector ``(I - i J) / 2`` on the eigenspace ``J q = i q``
    gives an orthonormal basis ``q_r = a_r + i b_r`` of it (``J b = a``,
    ``J a = -b``), so ``y_r = sqrt 2 b_r``, ``z_r = sqrt 2 a_r``; one
    Newton-Schulz step ``W (3 I - W^T W) / 2``, which keeps the pairing,
    makes the real columns orthonormal to rounding.
    """
    size = skew.shape[0]
    if size < 4 or size % 2:
        return None
    probes = np.cos(np.outer(np.arange(size) + 0.5, [1.0, np.sqrt(2.0)]))
    images = blas_product(skew, probes)
    square = np.sum(images * images) / np.sum(probes * probes)
    if square == 0.0:
        return None
    residual = blas_product(skew, images, transpose_a=True) - square * probes
    if np.sqrt(np.sum(residual * residual)) > _DEGENERATE_RTOL * square * np.sqrt(
        np.sum(probes * probes)
    ):
        return None
    frequency = np.sqrt(np.sum(skew * skew) / size)
    half = size // 2
    projector = skew * (-0.5j / frequency)
    projector[np.diag_indices(size)] = 0.5
    factor, pivots, rank, _ = _LAPACK.zpstrf(projector, lower=1, overwrite_a=1)
    if rank != half:
        return None
    basis = np.empty((size, half), dtype=complex)
    basis[pivots - 1] = np.tril(factor[:, :half])
    modal = np.empty((size, size), order="F")
    modal[:, 0::2] = np.sqrt(2.0) * basis.imag
    modal[:, 1::2] = np.sqrt(2.0) * basis.real
    gram = _BLAS.dsyrk(1.0, modal, trans=1, lower=1)  # W^T W - I, lower triangle
    gram[np.diag_indices(size)] -= 1.0
    correction = _BLAS.dsymm(-0.5, gram, modal, side=1, lower=1)  # - W (W^T W - I) / 2
    return np.full(half, frequency), modal + correction


def _hermitian_pairs(
    skew: _Skew, inverse: _Skew | None, basis: FloatArray, low: bool = False
) -> tuple[FloatArray, FloatArray]:
    """Pairs of one cluster from the Hermitian eigenproblem of ``i K``.

    An eigenvector ``a + i b`` of ``i K`` for ``w > 0`` has ``K a = w b``,
    ``K b = -w a`` and ``|a| = |b| = 1/sqrt 2``. With `low`, from ``i K^{-1}``
    instead (eigenvalue ``1 / w``, ``y = b``, ``z = a`` swapped).
    """
    operator = inverse if low else skew
    assert operator is not None  # `low` comes with K^{-1}
    projected = operator.project(basis)
    values, vectors = scipy.linalg.eigh(1j * projected, check_finite=False)
    half = values.size // 2
    positive = vectors[:, half:] * np.sqrt(2.0)
    modal = np.empty((basis.shape[0], 2 * half))
    first, second = (positive.imag, positive.real) if low else (positive.real, positive.imag)
    modal[:, 0::2] = blas_product(basis, first)
    modal[:, 1::2] = blas_product(basis, second)
    frequencies = 1.0 / values[half:] if low else values[half:]
    return frequencies, modal


def _inverse_blocks(b: FloatArray, k_factor: FloatArray, g: FloatArray) -> _SkewBlocks:
    """``S^{-1}`` as `_SkewBlocks`: ``B^{-1}`` (``trtri``) and ``L_k^{-1} g L_k^{-T}``
    (by solves: ``L_k^{-1}`` is never formed)."""
    s_k = skew_congruence(k_factor, g, solve=True)
    return _SkewBlocks(None, lower_inverse(b), s_k, transposed=True, sign=-1.0)


def _inverse_norm_estimate(s_g: FloatArray, b: FloatArray) -> float:
    """Estimate of ``||S^{-1}||_2^2`` through solves with the triangular ``B``.

    ``S^{-1} v = [-B^{-T} v_2; B^{-1} (v_1 + S_g B^{-T} v_2)]``.
    """
    n = b.shape[0]

    def apply(vectors: FloatArray) -> FloatArray:
        top, bottom = vectors[:n], vectors[n:]
        w = _lower_solve(b, bottom, transpose=True)
        result = np.empty_like(vectors)
        result[:n] = -w
        result[n:] = _lower_solve(b, top + blas_product(s_g, w))
        return result

    return _power_estimate(apply, 2 * n)


def gyroscopic_modes(
    m_inverse: FloatArray, k_factor: FloatArray, g: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Frequencies and modal vectors ``V`` in ``v = L^T x`` (``g != 0``).

    `m_inverse` is the ``L_m^{-1}`` of the back transformation
    (`lower_inverse`).

    Parameters
    ----------
    m_inverse : ndarray, shape (n, n)
        ``L_m^{-1}``, lower triangular.
    k_factor : ndarray, shape (n, n)
        ``L_k``, the lower Cholesky factor of ``k``.
    g : ndarray, shape (n, n)
        The skew-symmetric gyroscopic matrix.

    Returns
    -------
    frequencies : ndarray, shape (n,)
        The ``w_r`` (not sorted).
    modal : ndarray, shape (2n, 2n)
        Columns ``y_1, z_1, ...`` with ``S y_r = w_r z_r``, orthonormal.
    """
    try:
        with np.errstate(over="raise", invalid="raise", divide="raise"):
            return _gyroscopic_modes(m_inverse, k_factor, g)
    except FloatingPointError as error:
        raise NumericalError(
            f"the modal analysis failed in floating point ({error}): the plant's frequencies "
            f"spread too widely for float64 (more than {MAX_SPREAD:.0e} from the lowest to "
            "the highest)"
        ) from None


def _gyroscopic_modes(
    m_inverse: FloatArray, k_factor: FloatArray, g: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """`gyroscopic_modes`, floating-point exceptions raised."""
    n = g.shape[0]
    s_g, b = _skew_blocks(m_inverse, k_factor, g)
    skew = _SkewBlocks(s_g, b, None)
    h = np.empty((2 * n, 2 * n), order="F")  # F, lower triangle only
    blocks = [h[:n, :n], h[n:, :n], h[n:, n:]]
    written = skew.squared_blocks(1.0, blocks)
    # the largest column norm of S (diagonal of S^T S) for w_max^2
    largest = max(np.max(np.diagonal(blocks[0])), np.max(np.diagonal(blocks[2])))
    inverse_largest = _inverse_norm_estimate(s_g, b)
    if not float(largest) * inverse_largest < MAX_SPREAD**2:  # (w_max / w_min)^2, or inf
        raise NumericalError(
            f"the plant's frequencies spread over more than {MAX_SPREAD:.0e} from the lowest "
            "to the highest (w_max / w_min): beyond what float64 resolves in the modal "
            "analysis; check the units and the matrices' entries"
        )
    inverse, weights = None, _Weights()
    if largest * inverse_largest > WIDE_SPREAD:
        inverse = _inverse_blocks(b, k_factor, g)
        weights = _Weights(1.0, largest / inverse_largest)  # S^T S / L - l (S^T S)^{-1}, times L
        inverse.squared_blocks(-weights.beta, blocks, written)
    del blocks
    eigenvalues, vectors = eigh_lower(h)
    del h
    return _pairs_from_squared(eigenvalues, vectors, skew, inverse, weights)


def nongyroscopic_modes(
    m_inverse: FloatArray, k_factor: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The ``g = 0`` route: singular values of ``B = L_m^{-1} L_k``.

    Parameters
    ----------
    m_inverse : ndarray, shape (n, n)
        ``L_m^{-1}``, lower triangular.
    k_factor : ndarray, shape (n, n)
        ``L_k``, the lower Cholesky factor of ``k``.

    Returns
    -------
    frequencies : ndarray, shape (n,)
        The ``w_r``, ascending.
    modal : ndarray, shape (2n, 2n)
        Columns ``y_r = [0; w_r]``, ``z_r = [u_r; 0]`` in ``v = L^T x``.
    """
    n = m_inverse.shape[0]
    b = _lower_product(m_inverse, k_factor)
    u, sigma, wt = scipy.linalg.svd(b, check_finite=False, lapack_driver="gesdd")
    order = np.argsort(sigma, kind="stable")
    modal = np.zeros((2 * n, 2 * n))
    modal[n:, 0::2] = wt[order].T  # y_r = [0; w_r]
    modal[:n, 1::2] = u[:, order]  # z_r = [u_r; 0]
    return sigma[order], modal
