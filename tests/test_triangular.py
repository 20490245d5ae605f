"""The triangular kernels of the dense modal analysis, against dense products."""

import numpy as np
import pytest

from workbench.numerics.eigen.skew_modes import _lower_solve as lower_solve
from workbench.numerics.eigen.triangular import lower_gram


def random_lower(n, seed):
    """A well-conditioned lower triangular matrix, F-ordered, zero above the diagonal."""
    rng = np.random.default_rng(seed)
    t = np.tril(rng.standard_normal((n, n))) / np.sqrt(n)
    t[np.diag_indices(n)] = 1.0 + rng.random(n)
    return np.asfortranarray(t)


SIZES = [1, 2, 100, 517]


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("transpose", [False, True])
def test_lower_gram_is_the_lower_triangle_of_the_product(n, transpose):
    t = random_lower(n, seed=n)
    expected = t.T @ t if transpose else t @ t.T
    t_before = t.copy()
    gram = lower_gram(t, transpose, alpha=-2.5)
    np.testing.assert_allclose(np.tril(gram), np.tril(-2.5 * expected), rtol=0, atol=1e-13 * n)
    np.testing.assert_array_equal(t, t_before)  # the input is not overwritten


def test_lower_solve_all_sides():
    a = random_lower(200, seed=3)
    b = np.random.default_rng(4).standard_normal((200, 200))
    np.testing.assert_allclose(a @ lower_solve(a, b), b, atol=1e-12)
    np.testing.assert_allclose(a.T @ lower_solve(a, b, transpose=True), b, atol=1e-12)
    np.testing.assert_allclose(lower_solve(a, b, transpose=True, right=True) @ a.T, b, atol=1e-12)
