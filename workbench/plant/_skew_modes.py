r"""Dense eigensolvers of Meirovitch's real-symmetric modal analysis.

The numerical core of `workbench.plant.modal` (whose docstring and
docs/theory.md describe the method): the modal pairs of the real
skew-symmetric ``S = L^{-1} G L^{-T}`` from the symmetric ``S^T S``
(``g != 0``) or from the singular value decomposition of
``B = L_m^{-1} L_k`` (``g = 0``).
"""

import numpy as np
import scipy.linalg

from ..errors import NumericalError

#: Eigenvalues ``w^2`` of ``S^T S`` closer than this fraction of the
#: largest are resolved together (a cluster), by a projected Hermitian
#: eigenproblem; pairs farther apart are accurate to ``eps / CLUSTER_RTOL``.
CLUSTER_RTOL = 1e-5

#: Isolated pairs with ``w^2`` below this fraction of the largest take the
#: frequency from a Rayleigh quotient of ``S`` instead of the eigenvalue.
_RAYLEIGH_RTOL = 1e-2


def _lower_inverse(factor):
    """Inverse of a lower triangular Cholesky factor (LAPACK ``trtri``)."""
    inverse, info = scipy.linalg.lapack.dtrtri(factor, lower=1)
    if info != 0:  # cannot happen for a factor that passed the checks
        raise NumericalError(f"triangular inverse failed (info={info})")
    return inverse


def _lower_times(lower, matrix, transpose=False, right=False):
    """``op(lower) @ matrix`` (or ``matrix @ op(lower)``), BLAS ``trmm``."""
    return scipy.linalg.blas.dtrmm(
        1.0, lower, matrix, side=int(right), lower=1, trans_a=int(transpose)
    )


def _skew_blocks(m_inverse, k_factor, g):
    """The blocks ``S_g = L_m^{-1} g L_m^{-T}`` and ``B = L_m^{-1} L_k``."""
    s_g = _lower_times(m_inverse, _lower_times(m_inverse, g), transpose=True, right=True)
    return s_g, _lower_times(m_inverse, k_factor)  # s_g is skew to rounding; H uses syrk


class _StructuredSkew:
    """``S = [[S_g, B], [-B^T, 0]]`` applied through its blocks."""

    def __init__(self, s_g, b):
        self.s_g, self.b = s_g, b

    def __matmul__(self, vectors):
        n = self.b.shape[0]
        top, bottom = vectors[:n], vectors[n:]
        return np.vstack([self.s_g @ top + self.b @ bottom, -(self.b.T @ top)])

    def columns(self, index):
        """``S[:, index]``."""
        n = self.b.shape[0]
        upper = index < n
        result = np.zeros((2 * n, index.size))
        first, second = np.flatnonzero(upper), np.flatnonzero(~upper)
        result[:n, first] = self.s_g[:, index[first]]
        result[n:, first] = -self.b[index[first]].T
        result[:n, second] = self.b[:, index[second] - n]
        return result


class _DenseSkew:
    """A dense skew matrix with the interface of `_StructuredSkew`."""

    def __init__(self, matrix):
        self.matrix = 0.5 * (matrix - matrix.T)

    def __matmul__(self, vectors):
        return self.matrix @ vectors

    def columns(self, index):
        return self.matrix[:, index]


def _clusters(eigenvalues):
    """Index ranges of clusters of the doubled eigenvalues ``w^2``."""
    tolerance = CLUSTER_RTOL * max(eigenvalues[-1], np.finfo(float).tiny)
    cuts = np.flatnonzero(np.diff(eigenvalues) > tolerance) + 1
    bounds = [0, *cuts.tolist(), eigenvalues.size]
    ranges, start = [], 0
    for stop in bounds[1:]:
        if (stop - start) % 2 == 0:  # an odd count is merged with the next
            ranges.append((start, stop))
            start = stop
    if start != eigenvalues.size:
        ranges.append((start, eigenvalues.size))
    return ranges


def _orient_pairs(eigenvalues, vectors, pairs, skew):
    """Orient isolated pairs in place so that ``z^T K y > 0``; frequencies.

    For a pair ``(y, z)`` of eigenvectors of ``K^T K``, ``K y = +-w z``.
    Pairs with ``w^2`` at least `_RAYLEIGH_RTOL` of the largest take ``w``
    from the eigenvalue and the sign from one row of ``K y`` (where ``z``
    is largest); lower pairs, whose ``w`` the squared problem resolves
    only to ``eps w_max^2 / w``, take ``w`` and the sign from the full
    Rayleigh quotient ``z^T K y``.
    """
    frequencies = np.sqrt(np.maximum(eigenvalues[pairs + 1], 0.0))
    low = eigenvalues[pairs + 1] < _RAYLEIGH_RTOL * eigenvalues[-1]
    signs = np.ones(pairs.size)
    if np.any(low):
        first = pairs[low]
        kappa = np.einsum("ij,ij->j", vectors[:, first + 1], skew @ vectors[:, first])
        signs[low] = np.sign(kappa + (kappa == 0))
        frequencies[low] = np.abs(kappa)
    high = np.flatnonzero(~low)
    if high.size:
        first = pairs[high]
        rows = np.argmax(np.abs(vectors[:, first + 1]), axis=0)
        # (K y)_i = e_i^T K y = -(K e_i)^T y for skew K
        component = -np.einsum("ij,ij->j", skew.columns(rows), vectors[:, first])
        signs[high] = np.sign(component * vectors[rows, first + 1])
    flip = pairs[signs < 0] + 1
    if flip.size:
        vectors[:, flip] = -vectors[:, flip]
    return frequencies


def _pairs_from_squared(eigenvalues, vectors, skew):
    """Modal pairs of a skew matrix ``K`` from the eigenpairs of ``K^T K``.

    Parameters
    ----------
    eigenvalues, vectors : ndarray
        Ascending eigenvalues (each ``w^2`` twice) and orthonormal
        eigenvectors of ``K^T K``.
    skew : _StructuredSkew or _DenseSkew
        The matrix ``K``.

    Returns
    -------
    frequencies : ndarray
        The ``w_r``, from Rayleigh quotients of ``K`` (not of its square).
    modal : ndarray
        Columns ``y_1, z_1, ...`` with ``K y_r = w_r z_r``.
    """
    size = eigenvalues.size
    ranges = _clusters(eigenvalues)
    if len(ranges) == 1 and size > 2:
        return _hermitian_pairs(skew @ vectors, vectors)
    pairs = np.array([start for start, stop in ranges if stop - start == 2], dtype=int)
    frequencies = np.empty(size // 2)
    modal = vectors  # oriented in place
    if pairs.size:
        frequencies[pairs // 2] = _orient_pairs(eigenvalues, vectors, pairs, skew)
    for start, stop in ranges:
        if stop - start == 2:
            continue
        basis = vectors[:, start:stop]
        inner_frequencies, inner_modal = _skew_modes(basis.T @ (skew @ basis))
        modal[:, start:stop] = basis @ inner_modal
        frequencies[start // 2 : stop // 2] = inner_frequencies
    return frequencies, modal


def _skew_modes(skew):
    """Modal pairs of a small dense skew matrix (a projected cluster)."""
    skew = _DenseSkew(skew)
    eigenvalues, vectors = scipy.linalg.eigh(
        skew.matrix.T @ skew.matrix, overwrite_a=True, check_finite=False, driver="evd"
    )
    return _pairs_from_squared(eigenvalues, vectors, skew)


def _hermitian_pairs(images, basis):
    """Pairs of one cluster from the Hermitian eigenproblem of ``i K``.

    ``images = K @ basis``. An eigenvector ``a + i b`` of ``i K`` for
    ``w > 0`` has ``K a = w b``, ``K b = -w a`` and ``|a| = |b| = 1/sqrt 2``.
    """
    projected = basis.T @ images
    projected = 0.5 * (projected - projected.T)
    values, vectors = scipy.linalg.eigh(1j * projected, check_finite=False)
    half = values.size // 2
    positive = vectors[:, half:] * np.sqrt(2.0)
    modal = np.empty((basis.shape[0], 2 * half))
    modal[:, 0::2] = basis @ positive.real
    modal[:, 1::2] = basis @ positive.imag
    return values[half:], modal


def _gyroscopic_modes(m_inverse, k_factor, g):
    """Frequencies and modal vectors ``V`` in ``v = L^T x`` (``g != 0``)."""
    n = g.shape[0]
    s_g, b = _skew_blocks(m_inverse, k_factor, g)
    syrk = scipy.linalg.blas.dsyrk
    h = np.empty((2 * n, 2 * n), order="F")  # S^T S, lower triangle only
    h[:n, :n] = syrk(1.0, s_g, trans=1, beta=1.0, c=syrk(1.0, b, lower=1), lower=1)
    h[n:, :n] = b.T @ s_g
    h[n:, n:] = syrk(1.0, b, trans=1, lower=1)
    eigenvalues, vectors = scipy.linalg.eigh(
        h, lower=True, overwrite_a=True, check_finite=False, driver="evd"
    )
    del h
    return _pairs_from_squared(eigenvalues, vectors, _StructuredSkew(s_g, b))


def _nongyroscopic_modes(m_inverse, k_factor):
    """The ``g = 0`` route: singular values of ``B = L_m^{-1} L_k``."""
    n = m_inverse.shape[0]
    b = _lower_times(m_inverse, k_factor)
    u, sigma, wt = scipy.linalg.svd(b, check_finite=False, lapack_driver="gesdd")
    order = np.argsort(sigma, kind="stable")
    modal = np.zeros((2 * n, 2 * n))
    modal[n:, 0::2] = wt[order].T  # y_r = [0; w_r]
    modal[:n, 1::2] = u[:, order]  # z_r = [u_r; 0]
    return sigma[order], modal
