"""Craig-Bampton reduced models of large plants (workbench.plant.reduction)."""

import numpy as np
import pytest

from workbench import modal_analysis
from workbench.errors import ArgumentError
from workbench.plant.fe_rotor import fe_rotor
from workbench.plant.reduction import craig_bampton
from workbench.plant.synthetic import spinning_lattice


@pytest.fixture(scope="module")
def rotor():
    return fe_rotor(elements=120)  # n = 484


def _retained(rotor):
    rows = np.flatnonzero(np.abs(rotor.columns.toarray()).sum(axis=1))
    return [rotor.coordinates[j] for j in rows]


def test_the_reduced_plant_is_the_congruence_with_the_basis(rotor):
    system = rotor.system(spin_rate=250.0)
    reduced = craig_bampton(system, _retained(rotor), 10)
    t = reduced.basis
    for name in "mgk":
        full = getattr(system, name)
        np.testing.assert_allclose(
            getattr(reduced.system, name), t.T @ (full @ t), rtol=0, atol=1e-12 * abs(full).max()
        )
    # retained coordinates are kept as they are; interior modes are m-orthonormal
    b = len(reduced.retained)
    np.testing.assert_array_equal(t[list(reduced.retained), :b], np.eye(b))
    np.testing.assert_allclose(reduced.system.m[b:, b:], np.eye(10), atol=1e-10)
    assert reduced.system.coordinates[:b] == tuple(_retained(rotor))
    assert reduced.system.coordinates[b:] == tuple(f"cb{r}" for r in range(1, 11))


def test_reduced_frequencies_approach_the_full_ones_from_above(rotor):
    system = rotor.system(spin_rate=250.0)
    exact = modal_analysis(system, count=8).frequencies
    differences = []
    for modes in (6, 12, 24):
        accuracy = craig_bampton(system, _retained(rotor), modes).accuracy(count=8)
        np.testing.assert_allclose(accuracy["full model [rad/s]"], exact, rtol=1e-12)
        assert (accuracy["relative difference"] > -1e-9).all()  # Rayleigh-Ritz: from above
        differences.append(accuracy["relative difference"].to_numpy())
    assert np.all(differences[2] <= differences[1]) and np.all(differences[1] <= differences[0])
    assert differences[2][:4].max() < 1e-4


def test_a_deflection_the_basis_holds_is_reduced_exactly(rotor):
    system = rotor.system(spin_rate=250.0)
    reduced = craig_bampton(system, _retained(rotor), 8)
    q_r = np.arange(1.0, reduced.n + 1)
    x = np.concatenate([reduced.basis @ (0.5 * q_r), reduced.basis @ q_r])
    np.testing.assert_allclose(reduced.reduce_state(x), np.concatenate([0.5 * q_r, q_r]), rtol=1e-9)


def test_another_spin_rate_changes_only_g(rotor):
    reduced = craig_bampton(rotor.system(spin_rate=250.0), _retained(rotor), 8)
    faster = reduced.reduce(rotor.system(spin_rate=500.0))
    np.testing.assert_allclose(faster.g, 2.0 * reduced.system.g, rtol=1e-12)
    np.testing.assert_array_equal(faster.k, reduced.system.k)
    other = spinning_lattice(10, 12)
    with pytest.raises(ArgumentError, match="another m"):
        craig_bampton(other, ["x1"], 4).reduce(spinning_lattice(10, 12, seed=1))


def test_bad_retained_sets_and_mode_counts_are_refused(rotor):
    system = rotor.system(spin_rate=250.0)
    with pytest.raises(ArgumentError, match="not in the plant: nowhere"):
        craig_bampton(system, ["nowhere"], 4)
    with pytest.raises(ArgumentError, match="modes must be an integer from 1 to"):
        craig_bampton(system, ["x1"], system.n)
