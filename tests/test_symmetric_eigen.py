"""The blocked symmetric eigensolver of the dense modal analysis, against LAPACK syevd."""

import numpy as np
import pytest
import scipy.linalg

from workbench.numerics.eigen.symmetric_eigen import eigh_lower

EPS = np.finfo(float).eps


def random_symmetric(n, seed):
    x = np.random.default_rng(seed).standard_normal((n, n))
    return x + x.T


def check_decomposition(matrix, eigenvalues, vectors):
    """Residual and orthogonality relative to eps ||H|| and eps, per order."""
    n = matrix.shape[0]
    scale = max(np.linalg.norm(matrix, 2), np.finfo(float).tiny)
    residual = np.linalg.norm(matrix @ vectors - vectors * eigenvalues, 2) / scale
    orthogonality = np.linalg.norm(vectors.T @ vectors - np.eye(n), 2)
    reference = scipy.linalg.eigvalsh(matrix)
    assert np.all(np.diff(eigenvalues) >= 0)
    np.testing.assert_allclose(eigenvalues, reference, rtol=0, atol=50 * n * EPS * scale)
    assert residual < 10 * n * EPS
    assert orthogonality < 10 * n * EPS
    return residual, orthogonality


@pytest.mark.parametrize("n", [1, 2, 3, 127, 128, 129, 300])
def test_eigenpairs_of_random_matrices(n):
    matrix = random_symmetric(n, seed=n)
    h = np.asfortranarray(np.tril(matrix) + 7.0 * np.triu(matrix, 1))  # upper never read
    eigenvalues, vectors = eigh_lower(h)
    assert vectors.flags.f_contiguous and vectors.shape == (n, n)
    check_decomposition(matrix, eigenvalues, vectors)


@pytest.mark.parametrize("garbage", [np.nan, np.inf])
def test_upper_triangle_never_enters_the_result(garbage):
    """The modal analysis leaves the upper triangle unset (``np.empty``):
    NaN or infinity there must not reach the reflectors or the vectors."""
    matrix = random_symmetric(300, seed=4)
    h = np.asfortranarray(np.where(np.tri(300, dtype=bool), matrix, garbage))
    eigenvalues, vectors = eigh_lower(h, block=64)
    assert np.all(np.isfinite(vectors))
    check_decomposition(matrix, eigenvalues, vectors)


def test_as_accurate_as_syevd_on_doubled_eigenvalues():
    """``K^T K`` of a skew K (each eigenvalue twice), the modal analysis's case."""
    x = np.random.default_rng(5).standard_normal((400, 400))
    matrix = (x - x.T).T @ (x - x.T)
    eigenvalues, vectors = eigh_lower(np.asfortranarray(matrix))
    ours = check_decomposition(matrix, eigenvalues, vectors)
    theirs = check_decomposition(matrix, *scipy.linalg.eigh(matrix, driver="evd"))
    assert ours[0] < 4 * theirs[0] + 10 * EPS and ours[1] < 4 * theirs[1] + 10 * EPS


def test_identity_reflectors_of_a_reduced_matrix():
    """Zero columns below the diagonal give reflectors with tau = 0 (H_i = I)."""
    matrix = np.diag(np.arange(1.0, 201.0))
    matrix[150:, 150:] = random_symmetric(50, seed=2)  # a block needing reflectors
    eigenvalues, vectors = eigh_lower(np.asfortranarray(matrix), block=16)
    check_decomposition(matrix, eigenvalues, vectors)


@pytest.mark.parametrize("block", [1, 5, 64, 500])
def test_any_block_size_gives_the_same_vectors(block):
    matrix = random_symmetric(150, seed=9)
    reference = eigh_lower(np.asfortranarray(matrix))[1]
    vectors = eigh_lower(np.asfortranarray(matrix), block=block)[1]
    np.testing.assert_allclose(vectors, reference, rtol=0, atol=1e-12)
