"""Sparse plants and their lowest modes (workbench.numerics.eigen.sparse_modes)."""

import numpy as np
import pytest
import scipy.sparse
import scipy.sparse.linalg

from workbench import GyroscopicSystem, modal_analysis
from workbench.errors import (
    ArgumentError,
    NotPositiveDefiniteError,
    NotSymmetricError,
    ResourceLimitError,
    SingularStiffnessError,
)
from workbench.numerics.eigen.sparse_modes import pair_residuals
from workbench.plant import gyroscopic
from workbench.plant.synthetic import spinning_lattice


@pytest.fixture(scope="module")
def lattice():
    return spinning_lattice(14, 17)  # n = 476


def _line(n, diagonal=2.0):
    return scipy.sparse.diags_array(
        [diagonal * np.ones(n), -np.ones(n - 1), -np.ones(n - 1)], offsets=[0, 1, -1], format="csr"
    )


def test_sparse_input_makes_a_sparse_system_with_sparse_block_matrices(lattice):
    assert lattice.is_sparse and lattice.is_gyroscopic
    assert scipy.sparse.issparse(lattice.M) and scipy.sparse.issparse(lattice.G)
    dense = lattice.dense()
    np.testing.assert_array_equal(lattice.G.toarray(), dense.G)
    np.testing.assert_array_equal(lattice.M.toarray(), dense.M)
    assert "sparse" in repr(lattice)


def test_sparse_checks_name_the_matrix_and_the_defect():
    n = 30
    m, g = scipy.sparse.eye_array(n, format="csr"), scipy.sparse.csr_array((n, n))
    with pytest.raises(NotPositiveDefiniteError, match=r"^k is not positive definite"):
        GyroscopicSystem(m, g, _line(n) - 3.0 * scipy.sparse.eye_array(n))
    free = _line(n).tolil()
    free[0, 0] = free[n - 1, n - 1] = 1.0  # a free-free chain: a rigid-body mode
    with pytest.raises(SingularStiffnessError, match="rigid-body"):
        GyroscopicSystem(m, g, free.tocsr())
    lopsided = _line(n).tolil()
    lopsided[0, 1] = -1.5
    with pytest.raises(NotSymmetricError, match=r"^k is not symmetric"):
        GyroscopicSystem(m, g, lopsided.tocsr())
    with pytest.raises(NotSymmetricError, match=r"^g is not skew-symmetric"):
        GyroscopicSystem(m, _line(n), _line(n))


def test_the_singularity_test_does_not_depend_on_the_coordinates_scales():
    # rotations and translations of an FE mesh differ in scale by many orders:
    # a diagonal scaling leaves a well-conditioned matrix acceptable
    n = 40
    scale = scipy.sparse.diags_array(np.where(np.arange(n) % 2, 1e-5, 1e4))
    k = scipy.sparse.csr_array(scale @ _line(n, 3.0) @ scale)
    system = GyroscopicSystem(scipy.sparse.eye_array(n, format="csr"), 0 * k, k)
    assert system.is_sparse


def test_dense_forms_of_a_large_sparse_system_are_refused(monkeypatch):
    monkeypatch.setattr(gyroscopic, "DENSE_LIMIT", 50)
    n = 60
    system = GyroscopicSystem(
        scipy.sparse.eye_array(n, format="csr"), scipy.sparse.csr_array((n, n)), _line(n)
    )
    with pytest.raises(ResourceLimitError, match=r"n = 60 .* count=r"):
        system.state_matrices()
    with pytest.raises(ResourceLimitError):
        modal_analysis(system)


def test_lowest_pairs_agree_with_the_dense_analysis(lattice):
    count = 8
    sparse = modal_analysis(lattice, count=count)
    dense = modal_analysis(lattice.dense())
    assert sparse.route == "sparse" and sparse.truncated
    assert sparse.P.shape == (2 * lattice.n, 2 * count)
    np.testing.assert_allclose(sparse.frequencies, dense.frequencies[:count], rtol=1e-11)
    # same phase convention: the same vectors (distinct frequencies)
    np.testing.assert_allclose(sparse.P, dense.P[:, : 2 * count], atol=1e-8 * np.abs(dense.P).max())
    residuals = sparse.residuals()
    assert residuals.orthonormality < 1e-11 and residuals.decoupling < 1e-11
    assert sparse.pair_residuals().max() < 1e-10


def test_lowest_pairs_agree_with_arpack_on_the_first_order_pencil():
    system = spinning_lattice(30, 40)  # n = 2400
    count = 10
    modes = modal_analysis(system, count=count)
    values = scipy.sparse.linalg.eigs(-system.G, k=2 * count, M=system.M, sigma=0.0)[0]
    reference = np.sort(values.imag[values.imag > 0])
    np.testing.assert_allclose(modes.frequencies, reference, rtol=1e-10)
    assert modes.pair_residuals().max() < 1e-10


def test_pair_residuals_tell_an_accurate_pair_from_a_perturbed_one(lattice):
    modes = modal_analysis(lattice, count=4)
    good = pair_residuals(lattice, modes.frequencies, modes.P)
    bad = pair_residuals(lattice, modes.frequencies * (1 + 1e-6), modes.P)
    assert good.max() < 1e-11 and bad.min() > 1e-7


def test_a_truncated_basis_projects_and_exports_its_pairs(lattice):
    count = 5
    modes = modal_analysis(lattice, count=count)
    plant = modes.to_statespace()
    assert plant.nstates == 2 * count and plant.ninputs == lattice.n
    assert plant.noutputs == 2 * lattice.n
    x = modes.P @ np.arange(1.0, 2 * count + 1)
    np.testing.assert_allclose(modes.to_modal(x), np.arange(1.0, 2 * count + 1), rtol=1e-10)
    shares = modes.energy_shares()
    assert shares.shape == (lattice.n, count)
    np.testing.assert_allclose(shares.sum(axis=0), 1.0, rtol=1e-12)
    assert "5 of n=476 pairs" in repr(modes)


def test_count_is_checked_and_a_dense_system_is_truncated(lattice):
    with pytest.raises(ArgumentError, match=r"count must be between 1 and n = 476"):
        modal_analysis(lattice, count=0)
    with pytest.raises(TypeError, match="count must be an integer"):
        modal_analysis(lattice, count=2.5)
    dense = lattice.dense()
    truncated = modal_analysis(dense, count=3)
    assert truncated.route == "gyroscopic" and truncated.n == 3
    np.testing.assert_array_equal(truncated.P, modal_analysis(dense).P[:, :6])


@pytest.mark.parametrize(
    ("arguments", "error", "message"),
    [
        ((0, 3), ArgumentError, r"^rows must be in 1\.\.2500000; got 0"),
        ((3, -1), ArgumentError, r"^cols must be in 1\.\.2500000; got -1"),
        ((2.5, 3), TypeError, r"^rows must be an integer; got float"),
        ((True, 3), TypeError, r"^rows must be an integer; got bool"),
        ((2000, 2000), ArgumentError, r"^rows \* cols must be at most 2500000 .* = 4000000"),
        ((3, 3, {"stiffness": -1.0}), ArgumentError, r"^stiffness must be positive"),
        ((3, 3, {"anisotropy": -2.0}), ArgumentError, r"^anisotropy must be above -1"),
        ((3, 3, {"spin_rate": float("nan")}), ArgumentError, r"^spin_rate must be finite"),
        ((3, 3, {"spin_rate": "fast"}), TypeError, r"^spin_rate must be a real number; got str"),
    ],
)
def test_spinning_lattice_names_a_bad_argument(arguments, error, message):
    *sizes, options = arguments if isinstance(arguments[-1], dict) else (*arguments, {})
    with pytest.raises(error, match=message):
        spinning_lattice(*sizes, **options)
