"""Lowest pairs of sparse gyroscopic systems on n-size vectors (plant._quadratic_modes)."""

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse.linalg

from workbench.numerics.eigen.quadratic_modes import lowest_pairs_quadratic
from workbench.numerics.eigen.sparse_modes import pair_residuals
from workbench.plant.fe_rotor import fe_rotor
from workbench.plant.synthetic import spinning_lattice


def _dense_frequencies(system, count):
    """The `count` lowest w of the 2n pencil ``-G x = lambda M x``, dense."""
    values = scipy.linalg.eigvals(-system.G.toarray(), system.M.toarray())
    positive = np.sort(values.imag[values.imag > 0])
    return positive[:count]


def _check_pairs(system, frequencies, p, count):
    assert frequencies.shape == (count,) and p.shape == (2 * system.n, 2 * count)
    assert np.all(np.diff(frequencies) >= 0.0)
    np.testing.assert_allclose(p.T @ (system.M @ p), np.eye(2 * count), atol=1e-8)
    y, z = p[:, 0::2], p[:, 1::2]
    gy = system.G @ y
    mz = system.M @ z
    scale = np.linalg.norm(gy, axis=0)
    assert np.all(np.linalg.norm(gy - frequencies * mz, axis=0) <= 1e-6 * scale)


@pytest.mark.parametrize("shape", [(14, 17), (9, 31)])
def test_lattice_frequencies_match_the_dense_pencil(shape):
    system = spinning_lattice(*shape)
    frequencies, p = lowest_pairs_quadratic(system, 20)
    np.testing.assert_allclose(frequencies, _dense_frequencies(system, 20), rtol=1e-11)
    assert pair_residuals(system, frequencies, p).max() <= 1e-9
    _check_pairs(system, frequencies, p, 20)


def test_clustered_frequencies_of_a_square_isotropic_lattice_are_all_found():
    # square grid, no anisotropy: Laplacian eigenvalues (i, j) and (j, i)
    # coincide up to the random masses: nearly double frequencies
    system = spinning_lattice(16, 16, anisotropy=0.0)
    reference = _dense_frequencies(system, 26)
    assert np.min(np.diff(reference[:21]) / reference[:20]) < 3e-3  # a nearly double frequency
    frequencies, p = lowest_pairs_quadratic(system, 20)
    np.testing.assert_allclose(frequencies, reference[:20], rtol=1e-11)
    assert pair_residuals(system, frequencies, p).max() <= 1e-9
    _check_pairs(system, frequencies, p, 20)


def test_badly_scaled_rotor_agrees_with_arpack_on_the_pencil():
    system = fe_rotor(elements=249).system(spin_rate=500.0)  # n = 1000
    values = scipy.sparse.linalg.eigs(-system.G, k=40, M=system.M, sigma=0.0)[0]
    reference = np.sort(values.imag[values.imag > 0])
    frequencies, p = lowest_pairs_quadratic(system, 20)
    np.testing.assert_allclose(frequencies, reference, rtol=1e-9)
    assert pair_residuals(system, frequencies, p).max() <= 1e-8


def test_other_seeds_and_counts_give_the_same_lowest_frequencies():
    system = spinning_lattice(10, 13)
    reference = _dense_frequencies(system, 12)
    for seed in (1, 2):
        for count in (1, 5, 12):
            frequencies, _ = lowest_pairs_quadratic(system, count, seed=seed)
            np.testing.assert_allclose(frequencies, reference[:count], rtol=1e-11)
