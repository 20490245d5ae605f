"""The batched Campbell diagram against scipy.linalg.eig and closed forms."""

import numpy as np
import pytest
import scipy.linalg
import scipy.stats

import workbench.analysis.campbell as campbell
from workbench import ArgumentError, GyroscopicSystem
from workbench.analysis.campbell import (
    campbell_frequencies,
    campbell_problem,
    coordinate_planes,
)
from workbench.analysis.locus import campbell_locus, parameter_locus, spin_rate_locus


def state_matrix(m, g, k):
    n = m.shape[0]
    return np.block([[-np.linalg.solve(m, g), -np.linalg.solve(m, k)], [np.eye(n), 0 * m]])


def eig_frequencies(m, g_unit, k, rate):
    values = scipy.linalg.eig(state_matrix(m, rate * g_unit, k), right=False)
    return np.sort(values.imag[values.imag > 0])


def reference_frequencies(m, g_unit, k, rate):
    """To about long-double accuracy: scipy's eigenvectors, one inverse
    iteration, then the Rayleigh functional of the quadratic problem (the
    root of x^H (k - w^2 m + i w g) x = 0, stationary at the eigenvectors)
    in long double."""
    n, g = m.shape[0], rate * g_unit
    values, vectors = scipy.linalg.eig(state_matrix(m, g, k))
    upper = np.flatnonzero(values.imag > 0)
    x = vectors[n:, upper[np.argsort(values.imag[upper])]]

    def functional(x):
        xl = x.astype(np.clongdouble)
        a, b, c = (
            np.einsum("ij,ij->j", xl.conj(), matrix.astype(np.clongdouble) @ xl).real
            for matrix in (m, 1j * g, k)
        )
        return (b + np.sqrt(b * b + 4 * a * c)) / (2 * a)

    first = functional(x)
    for j in range(n):
        shift = float(first[j]) * (1 + 1e-9)
        x[:, j] = np.linalg.solve(k - shift**2 * m + 1j * shift * g, m @ x[:, j])
    return np.sort(functional(x)).astype(float)


def relative_error(values, reference):
    return float(np.max(np.abs(values / reference - 1)))


def random_spd(rng, n, spread=1.0):
    q = scipy.stats.ortho_group.rvs(n, random_state=rng)
    return (q * np.geomspace(1.0, spread, n)) @ q.T


def random_dense(seed, n=6):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((n, n))
    return random_spd(rng, n, 10.0), a - a.T, random_spd(rng, n, 100.0)


def plane_system(seed, half=4, spread=1.0, gyro=1.0):
    """Planes x (coordinates 0, 2, 4, ...) and y (1, 3, 5, ...), then permuted."""
    rng = np.random.default_rng(seed)
    n = 2 * half
    m, g, k = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    x, y = np.arange(0, n, 2), np.arange(1, n, 2)
    for plane in (x, y):
        m[np.ix_(plane, plane)] = random_spd(rng, half, 4.0)
        k[np.ix_(plane, plane)] = random_spd(rng, half, spread)
    coupling = gyro * rng.standard_normal((half, half))
    g[np.ix_(x, y)] = coupling
    g[np.ix_(y, x)] = -coupling.T
    order = rng.permutation(n)
    return m[np.ix_(order, order)], g[np.ix_(order, order)], k[np.ix_(order, order)], order


def chain_rotor(nodes=6):
    """A beam-like chain, 4 DOF per node (x, y, x', y'), disks with polar inertia."""
    n = 4 * nodes
    m, g, k = np.eye(n), np.zeros((n, n)), np.zeros((n, n))
    for node in range(nodes):
        x, y, xs, ys = range(4 * node, 4 * node + 4)
        m[xs, xs] = m[ys, ys] = 0.3
        g[xs, ys], g[ys, xs] = 0.5, -0.5  # polar inertia of a disk
        for dof, partner in ((x, xs), (y, ys)):
            k[dof, dof] += 2.0
            k[dof, partner] = k[partner, dof] = 0.4
            k[partner, partner] += 1.0
            if node + 1 < nodes:
                k[dof, dof + 4] = k[dof + 4, dof] = -1.0
                k[dof + 4, dof + 4] += 1.0
    k[0, 0] += 5.0  # anisotropic bearing
    k[1, 1] += 3.0
    return m, g, k


def test_isotropic_rotor_has_the_closed_form_whirl_frequencies():
    rates = np.linspace(-40.0, 40.0, 17)
    half = np.abs(rates) / 2
    root = np.sqrt(4 + half**2)
    exact = np.column_stack([4 / (root + half), root + half])  # backward without cancellation
    for method in ("planes", "general"):
        w = campbell_frequencies(np.eye(2), [[0, 1], [-1, 0]], 4 * np.eye(2), rates, method=method)
        np.testing.assert_allclose(w, exact, rtol=1e-14)


@pytest.mark.parametrize("seed", range(4))
def test_dense_systems_match_scipy_eig(seed):
    m, g, k = random_dense(seed)
    rates = np.linspace(0.0, 30.0, 7)
    problem = campbell_problem(m, g, k, max_spin_rate=30.0)
    assert problem.method == "general"  # a dense g couples everything
    w = problem.frequencies(rates)
    for rate, row in zip(rates, w, strict=True):
        assert relative_error(row, eig_frequencies(m, g, k, rate)) < 1e-11


@pytest.mark.parametrize("seed", range(4))
def test_plane_systems_are_split_and_match_scipy_eig(seed):
    m, g, k, order = plane_system(seed)
    problem = campbell_problem(m, g, k, max_spin_rate=20.0)
    assert problem.method == "planes"
    plane = order % 2 == 1  # which original plane each permuted coordinate came from
    assert np.array_equal(problem.second_plane, plane ^ plane[0])
    rates = np.linspace(-20.0, 20.0, 9)
    w = problem.frequencies(rates)
    general = campbell_frequencies(m, g, k, rates, method="general")
    np.testing.assert_allclose(w, general, rtol=1e-12)
    for rate, row in zip(rates, w, strict=True):
        assert relative_error(row, eig_frequencies(m, g, k, rate)) < 1e-11


def unsquared_bound(frequencies, factor=100.0):
    """The relative error bound of an unsquared backward-stable solver,
    ``factor eps w_max / w`` (the error of a frequency ~ eps w_max)."""
    return factor * np.finfo(float).eps * frequencies[-1] / frequencies


def squared_frequencies(m, g_unit, k, rate):
    """What squaring would give: sqrt of the eigenvalues of S^T S (each twice)."""
    lm, lk = np.linalg.cholesky(m), np.linalg.cholesky(k)
    b = scipy.linalg.solve_triangular(lm, lk, lower=True)
    s1 = scipy.linalg.solve_triangular(lm, g_unit, lower=True)
    s1 = scipy.linalg.solve_triangular(lm, s1.T, lower=True).T
    s = np.block([[rate * s1, b], [-b.T, 0 * b]])
    return np.sqrt(np.abs(np.linalg.eigvalsh(s.T @ s)[0::2]))


@pytest.mark.parametrize("method", ["planes", "general"])
def test_backward_whirls_towards_zero_keep_the_unsquared_accuracy(method):
    m, g, k = chain_rotor()
    rates = np.linspace(0.0, 400.0, 21)
    problem = campbell_problem(m, g, k, method=method, max_spin_rate=400.0)
    assert problem.method == method
    w = problem.frequencies(rates)
    assert w[-1, 0] < 0.005 * w[0, 0]  # a backward whirl heading for zero
    worst_squared = 0.0
    for index in (0, 10, 20):
        reference = reference_frequencies(m, g, k, rates[index])
        error = np.abs(w[index] / reference - 1)
        assert np.all(error <= unsquared_bound(reference)), error / unsquared_bound(reference)
        assert relative_error(w[index], eig_frequencies(m, g, k, rates[index])) < 1e-10
        squared = np.abs(squared_frequencies(m, g, k, rates[index]) / reference - 1)
        worst_squared = max(worst_squared, float(np.max(squared / unsquared_bound(reference))))
    assert worst_squared > 10  # squaring would break the bound checked above


def test_ross_like_rotor_agrees_with_scipy_eig():
    m, g, k = chain_rotor(7)
    rates = np.linspace(0.0, 30.0, 4)
    w = campbell_frequencies(m, g, k, rates)
    for rate, row in zip(rates, w, strict=True):
        reference = reference_frequencies(m, g, k, rate)
        assert np.all(np.abs(row / reference - 1) <= unsquared_bound(reference))
        assert relative_error(row, eig_frequencies(m, g, k, rate)) < 1e-12


def test_without_gyroscopic_coupling_the_frequencies_are_those_of_k_and_m():
    m, _, k = random_dense(5)
    w = campbell_frequencies(m, np.zeros_like(m), k, [0.0, 7.0])
    assert campbell_problem(m, np.zeros_like(m), k).method == "planes"  # one plane
    exact = np.sqrt(scipy.linalg.eigh(k, m, eigvals_only=True))
    np.testing.assert_allclose(w, [exact, exact], rtol=1e-12)


def test_batches_are_chunked_without_changing_the_result(monkeypatch):
    m, g, k, _ = plane_system(3)
    rates = np.linspace(0.0, 10.0, 23)
    whole = campbell_frequencies(m, g, k, rates)
    monkeypatch.setattr(campbell, "_BATCH_ENTRIES", 200)  # 3 speeds per batch
    np.testing.assert_array_equal(campbell_frequencies(m, g, k, rates), whole)


def test_coordinate_planes():
    m, g, k, _ = plane_system(2)
    second = coordinate_planes(m, g, k)
    assert second is not None and not second[0] and second.sum() == 4
    triangle = np.zeros((3, 3))
    triangle[0, 1] = triangle[1, 2] = triangle[2, 0] = 1.0  # an odd cycle of g
    assert coordinate_planes(np.eye(3), triangle - triangle.T, np.eye(3)) is None
    coupled = k.copy()
    i, j = np.flatnonzero(~second)[0], np.flatnonzero(second)[0]
    coupled[i, j] = coupled[j, i] = 1e-3  # k couples the planes
    assert coordinate_planes(m, g, coupled) is None
    coupled[i, j] = coupled[j, i] = 1e-18 * np.sqrt(k[i, i] * k[j, j])  # rounding: ignored
    assert np.array_equal(coordinate_planes(m, g, coupled), second)
    with pytest.raises(ArgumentError, match="split"):
        campbell_problem(m, g, k + 1e-3, method="planes")
    with pytest.raises(ArgumentError, match="method"):
        campbell_problem(m, g, k, method="qr")


def test_spin_rate_locus_takes_the_batched_route_and_tracks_like_parameter_locus():
    m, g, k = chain_rotor(3)
    rates = np.linspace(0.0, 60.0, 61)  # forward and backward whirls cross
    calls = []

    def system_at(rate):
        calls.append(rate)
        return GyroscopicSystem(m, rate * g, k)

    locus = spin_rate_locus(system_at, rates)
    assert len(calls) == rates.size  # each grid value once, no refinement needed
    assert np.all(locus.branches.real == 0)
    np.testing.assert_array_equal(campbell_locus(m, g, k, rates).branches, locus.branches)
    upper = locus.branches.imag[:, m.shape[0] :]
    assert np.any(np.diff(np.argsort(upper, axis=1), axis=0))  # branches cross: not sorted
    np.testing.assert_allclose(np.sort(upper, axis=1), campbell_frequencies(m, g, k, rates))
    n = m.shape[0]
    np.testing.assert_array_equal(locus.branches[:, :n], locus.branches[:, n:][:, ::-1].conj())
    # on a grid fine enough that the least-distance matching has no ties (where a
    # step exceeds the gap between branches, every matching of values that all
    # move the same way costs the same), parameter_locus follows the same branches
    fine = np.linspace(0.0, 60.0, 601)
    new = campbell_locus(m, g, k, fine)
    old = parameter_locus(
        lambda rate: GyroscopicSystem(m, rate * g, k).state_matrices("Q")[0], fine
    )
    np.testing.assert_allclose(new.branches[:, n:], old.branches[:, n:], rtol=0, atol=1e-9)
    assert np.any(np.diff(np.argsort(new.branches.imag[:, n:], axis=1), axis=0))


def test_spin_rate_locus_keeps_the_general_route_for_speed_dependent_stiffness():
    m, g, k = chain_rotor(2)
    rates = np.linspace(1.0, 5.0, 9)

    def system_at(rate):  # centrifugal softening: k depends on the spin rate
        return GyroscopicSystem(m, rate * g, k - 0.01 * rate**2 * np.eye(m.shape[0]))

    locus = spin_rate_locus(system_at, rates)
    assert np.abs(locus.branches.real).max() > 0  # eigvals' rounding: not the batched route
    for rate, row in zip(rates, locus.branches, strict=True):
        system = system_at(rate)
        upper = np.sort(row.imag[row.imag > 0])
        assert relative_error(upper, eig_frequencies(m, g, system.k, rate)) < 1e-10


def test_spin_rate_locus_checks_the_grid():
    m, g, k = chain_rotor(2)
    with pytest.raises(ArgumentError, match="monotonic"):
        spin_rate_locus(lambda rate: GyroscopicSystem(m, rate * g, k), [0.0, 2.0, 1.0])


def test_docstring_examples():
    import doctest

    result = doctest.testmod(campbell, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_sparse_plants_take_the_batched_route_too():
    import scipy.sparse

    m, g, k = chain_rotor(3)
    rates = np.linspace(0.0, 20.0, 11)
    dense = campbell_locus(m, g, k, rates)
    sparse = [scipy.sparse.csr_array(a) for a in (m, g, k)]
    np.testing.assert_allclose(
        campbell_frequencies(*sparse, rates), np.sort(dense.branches.imag[:, 12:], axis=1)
    )
    locus = spin_rate_locus(
        lambda rate: GyroscopicSystem(sparse[0], rate * sparse[1], sparse[2]), rates
    )
    assert np.all(locus.branches.real == 0)  # the batched route, not eigvals
    np.testing.assert_allclose(locus.branches, dense.branches, rtol=1e-13, atol=0)
