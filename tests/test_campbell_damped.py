"""The batched Campbell route of damped spinning plants (issue 32, Speed):
`damped_campbell_problem`, `damped_campbell_locus` and the routes of
`spin_rate_locus` and `stability_map` that take it."""

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

import workbench.analysis.locus as locus_module
from workbench import GyroscopicSystem
from workbench.analysis.campbell import damped_campbell_problem
from workbench.analysis.locus import (
    affine_spin_matrices,
    damped_campbell_locus,
    spin_rate_locus,
)
from workbench.analysis.stability_map import stability_map
from workbench.plant.spinning import SpinningMatrices

J = np.array([[0.0, 1.0], [-1.0, 0.0]])
M, K, C_E, C_I = 2.0, 800.0, 0.8, 0.5
ONSET = np.sqrt(K / M) * (1 + C_E / C_I)


def _jeffcott(rate: float) -> GyroscopicSystem:
    return GyroscopicSystem(
        M * np.eye(2), np.zeros((2, 2)), K * np.eye(2), c=(C_E + C_I) * np.eye(2), h=C_I * rate * J
    )


def _random_rotor(seed: int, n: int) -> SpinningMatrices:
    """A damped, gyroscopic and circulatory plant with parts per unit spin rate."""
    rng = np.random.default_rng(seed)

    def spd(scale: float) -> np.ndarray:
        a = rng.standard_normal((n, n))
        return scale * (a @ a.T / n + np.eye(n))

    def skew(scale: float) -> np.ndarray:
        a = rng.standard_normal((n, n))
        return scale * (a - a.T)

    return SpinningMatrices(
        spd(1.0),
        np.zeros((n, n)),
        spd(100.0),
        spin_rate=0.0,
        c=spd(0.05),
        h=skew(0.5),
        g_per_rate=skew(0.01),
        h_per_rate=skew(0.002),
    )


def _matched_gap(ours: np.ndarray, theirs: np.ndarray) -> float:
    """Largest distance of matched eigenvalues (least total distance)."""
    distance = np.abs(ours[:, None] - theirs[None, :])
    rows, cols = scipy.optimize.linear_sum_assignment(distance)
    return float(distance[rows, cols].max())


@pytest.mark.parametrize(("seed", "n"), [(0, 2), (1, 5), (2, 12), (3, 30)])
def test_batched_eigenvalues_agree_with_scipy_at_each_speed(seed, n):
    plant = _random_rotor(seed, n)
    rates = np.linspace(-40.0, 120.0, 23)
    problem = damped_campbell_problem(
        plant.m,
        np.asarray(plant.c),
        np.asarray(plant.k) + np.asarray(plant.h),
        d_per_rate=plant.g_per_rate,
        s_per_rate=plant.h_per_rate,
    )
    batched = problem.eigenvalues(rates)
    assert batched.shape == (rates.size, 2 * n)
    for rate, row in zip(rates, batched, strict=True):
        system = plant.system(float(rate))
        a = system.state_matrices("Q")[0]
        reference = scipy.linalg.eigvals(a)
        radius = np.abs(reference).max()
        assert _matched_gap(row, reference) <= 1e-10 * radius
        assert np.allclose(problem.state_matrix(rate), a, rtol=1e-13, atol=1e-13 * radius)


def test_the_affine_structure_is_recognized_and_refused_when_broken():
    plant = _random_rotor(4, 6)
    rates = np.linspace(0.0, 50.0, 6)
    systems = [plant.system(float(rate)) for rate in rates]
    m, d0, d1, s0, s1 = affine_spin_matrices(systems, rates)
    assert np.allclose(d1, plant.g_per_rate, atol=1e-12)
    assert np.allclose(s1, plant.h_per_rate, atol=1e-12)
    assert np.allclose(d0, plant.c, atol=1e-12)
    # a damping that grows with the square of the rate is not affine
    bent = [
        GyroscopicSystem(s.m, s.g, s.k, c=np.asarray(plant.c) * (1 + r**2), h=s.h)
        for s, r in zip(systems, rates, strict=True)
    ]
    assert affine_spin_matrices(bent, rates) is None
    # conservative plants keep their own route
    undamped = [GyroscopicSystem(s.m, s.g, s.k) for s in systems]
    assert affine_spin_matrices(undamped, rates) is None


def test_jeffcott_onset_closed_form_by_every_route(monkeypatch):
    rates = np.linspace(0.0, 61.0, 17)  # 52 is no grid point
    calls = []
    original = locus_module.damped_spin_problem

    def spy(systems, values):
        problem = original(systems, values)
        calls.append(problem is not None)
        return problem

    monkeypatch.setattr(locus_module, "damped_spin_problem", spy)
    locus = spin_rate_locus(_jeffcott, rates)
    assert calls == [True]  # the batched route
    assert locus.onset == pytest.approx(ONSET, rel=1e-8)
    assert stability_map(_jeffcott, rates).onset == pytest.approx(ONSET, rel=1e-8)
    direct = damped_campbell_locus(
        M * np.eye(2), (C_E + C_I) * np.eye(2), K * np.eye(2), rates, s_per_rate=C_I * J
    )
    assert direct.onset == pytest.approx(ONSET, rel=1e-8)
    assert direct.branches.shape == (rates.size, 4)
    assert spin_rate_locus(_jeffcott, np.linspace(0.0, 40.0, 5)).onset is None


@pytest.mark.parametrize("external", [0.0, 0.3, 2.5])
def test_onset_closed_form_over_damping_ratios(external):
    rates = np.linspace(0.0, 7.3 * np.sqrt(K / M), 50)
    expected = np.sqrt(K / M) * (1 + external / C_I)
    direct = damped_campbell_locus(
        M * np.eye(2), (external + C_I) * np.eye(2), K * np.eye(2), rates, s_per_rate=C_I * J
    )
    assert direct.onset == pytest.approx(expected, rel=1e-8)


def test_branches_are_the_eigenvalues_followed():
    plant = _random_rotor(5, 4)
    rates = np.linspace(0.0, 80.0, 30)
    parts = (plant.m, np.asarray(plant.c), np.asarray(plant.k) + np.asarray(plant.h))
    result = damped_campbell_locus(
        *parts, rates, d_per_rate=plant.g_per_rate, s_per_rate=plant.h_per_rate
    )
    problem = damped_campbell_problem(
        *parts, d_per_rate=plant.g_per_rate, s_per_rate=plant.h_per_rate
    )
    for row, reference in zip(result.branches, problem.eigenvalues(rates), strict=True):
        assert np.array_equal(np.sort_complex(row), np.sort_complex(reference))
    # followed: each branch moves little from one speed to the next
    steps = np.abs(np.diff(result.branches, axis=0)).max(axis=0)
    assert np.all(steps < 0.2 * np.abs(result.branches).max())
