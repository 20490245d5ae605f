"""Metrics on the solution itself (workbench.numerics.metrics): closed forms,
an independent fine-grid route, and independence from the output step."""

import math

import control
import numpy as np
import pytest
import scipy.integrate
import scipy.linalg
from conftest import PAPER_DESIGN

import workbench as wb
from workbench.analysis.comparison import compare
from workbench.laws.poles import unstable_poles
from workbench.laws.realizability import realizability_residual
from workbench.numerics.metrics import (
    _propagate,
    _transition_powers,
    held_run,
    hermite_abs_integral,
    hermite_extremes,
    internal_grid,
    linear_run,
)
from workbench.simulation import exact
from workbench.simulation.exact import relay_settling


def test_hermite_abs_integral_of_cubics_is_exact():
    """|t^3 - t/2| on [0, 1] (closed form 1/8) and a cubic with two sign changes."""

    def integral(p, dp):  # one interval of length 1
        return hermite_abs_integral(
            np.array([[p(0.0)]]),
            np.array([[p(1.0)]]),
            np.array([[dp(0.0)]]),
            np.array([[dp(1.0)]]),
            1.0,
        )[0]

    # t^3 - t/2 changes sign at 1/sqrt(2); F = t^4/4 - t^2/4 is -1/16 there, 0 at 0 and 1
    assert integral(lambda x: x**3 - x / 2, lambda x: 3 * x**2 - 0.5) == pytest.approx(
        1 / 8, rel=1e-12
    )
    # two sign changes: (t - 0.2)(t - 0.7) times t
    poly = np.polynomial.Polynomial.fromroots([0.0, 0.2, 0.7])
    fine = np.linspace(0, 1, 2_000_001)
    reference = scipy.integrate.trapezoid(np.abs(poly(fine)), fine)
    assert integral(poly, poly.deriv()) == pytest.approx(reference, rel=1e-9)


def test_hermite_extremes_against_dense_sampling(rng):
    """The extremes of random cubics (and where they are) against 20001 samples
    of each; the ends' own values where an end is the extreme."""
    y0, y1, d0, d1 = (rng.standard_normal((3, 400)) for _ in range(4))
    high, high_at, low, low_at = hermite_extremes(y0, y1, d0, d1, 0.7)
    t = np.linspace(0.0, 1.0, 20001)[:, None, None]
    c0, c1 = y0, 0.7 * d0
    c2, c3 = 3 * (y1 - y0) - 0.7 * (2 * d0 + d1), 2 * (y0 - y1) + 0.7 * (d0 + d1)
    samples = c0 + t * (c1 + t * (c2 + t * c3))
    np.testing.assert_allclose(high, samples.max(axis=0), rtol=0, atol=1e-7)
    np.testing.assert_allclose(low, samples.min(axis=0), rtol=0, atol=1e-7)
    at = lambda tau: c0 + tau * (c1 + tau * (c2 + tau * c3))  # noqa: E731
    np.testing.assert_allclose(at(high_at), high, rtol=0, atol=1e-14)
    np.testing.assert_allclose(at(low_at), low, rtol=0, atol=1e-14)
    ends = high_at == 1.0
    assert ends.any() and np.array_equal(high[ends], y1[ends])  # the given value, not the cubic's


@pytest.mark.parametrize("count", [5, 127, 128, 1000])
def test_propagation_by_stacked_powers_is_the_stepwise_one(rng, count):
    """States from T^b steps and the stacked powers between them equal the
    step-by-step ones to rounding (any count, whole blocks or not)."""
    a = _random_stable(rng, 6)
    transition = scipy.linalg.expm(0.01 * a)
    state = rng.standard_normal(12)
    stepwise = _propagate(transition, state, count)
    blocked = _propagate(transition, state, count, _transition_powers(transition))
    assert blocked.shape == (12, count + 1)
    scale = np.abs(stepwise).max(axis=0)
    np.testing.assert_allclose(blocked / scale, stepwise / scale, rtol=0, atol=1e-12)


def _random_stable(rng, n):
    a = rng.standard_normal((2 * n, 2 * n))
    return a - (np.linalg.eigvals(a).real.max() + 0.3) * np.eye(2 * n)


def test_linear_run_against_a_fine_python_control_simulation(rng):
    """Energy (exact), fuel, peak and settling against control.initial_response
    on a grid a hundred times finer than the internal one."""
    a = _random_stable(rng, 3)
    c_f = rng.standard_normal((2, 6))
    s0 = rng.standard_normal(6)
    run = linear_run(a, s0, np.eye(6), c_f, 15.0, 0.05)
    times = np.linspace(0.0, 15.0, run.steps * 100 + 1)
    response = control.initial_response(
        control.ss(a, np.zeros((6, 1)), np.vstack([c_f, np.eye(6)]), 0), times, s0
    )
    forces, states = response.outputs[:2], response.outputs[2:]
    assert run.energy == pytest.approx(
        scipy.integrate.trapezoid((forces**2).sum(0), times), rel=1e-8
    )
    np.testing.assert_allclose(
        run.fuel, scipy.integrate.trapezoid(np.abs(forces), times, axis=1), rtol=1e-7
    )
    np.testing.assert_allclose(run.peak_force, np.abs(forces).max(axis=1), rtol=1e-8)
    amplitude = np.hypot(states[0::2], states[1::2])
    for mode in range(3):
        outside = np.flatnonzero(amplitude[mode] > 0.05)
        assert run.settling[mode] == pytest.approx(times[outside[-1]], abs=2 * times[1])


def test_a_long_horizon_stops_early_with_the_same_numbers(rng):
    """A stable loop over 1e9 s: the run stops once the Lyapunov bound says
    nothing more can happen; the numbers are those of a horizon long enough."""
    a = _random_stable(rng, 2)
    c_f, s0 = rng.standard_normal((1, 4)), rng.standard_normal(4)
    long = linear_run(a, s0, np.eye(4), c_f, 1e9, 0.01)
    enough = linear_run(a, s0, np.eye(4), c_f, 400.0, 0.01)
    assert long.steps < 100_000 and long.fuel_tail_bound < 1e-10 * long.fuel.sum()
    assert long.energy == pytest.approx(enough.energy, rel=1e-12)
    np.testing.assert_allclose(long.fuel, enough.fuel, rtol=1e-6)
    np.testing.assert_allclose(long.settling, enough.settling, rtol=1e-9)


def test_unstable_loop_over_a_long_horizon_is_refused(rng):
    a = np.array([[0.1, 1.0], [-1.0, 0.1]])
    with pytest.raises(wb.errors.WorkbenchError, match="overflows|internal steps"):
        linear_run(a, np.ones(2), np.eye(2), np.eye(2)[:1], 1e9, 0.01)
    with pytest.raises(wb.errors.ResourceLimitError, match="internal steps"):
        internal_grid(1e9, 20.0)


def test_held_run_sums_and_settles_on_the_exact_solution():
    """A pair under forces held over coarse samples: energy and fuel are the
    sums, settling is found between the samples, on the exact solution."""
    w, dt = 3.0, 0.4
    a = np.array([[0.0, w], [-w, 0.0]])
    b = np.eye(2)
    steps = 40
    states = np.empty((2, steps + 1))
    forces = np.zeros((2, steps + 1))
    states[:, 0] = [1.0, 0.0]
    block = np.zeros((4, 4))
    block[:2, :2], block[:2, 2:] = a, b
    step = scipy.linalg.expm(block * dt)
    for k in range(steps):  # a damping force held from each sample
        forces[1, k] = -0.6 * states[1, k]
        states[:, k + 1] = step[:2, :2] @ states[:, k] + step[:2, 2:] @ forces[:, k]
    run = held_run(a, b, states, forces, np.eye(2), dt, 0.2)
    assert run.energy == pytest.approx(dt * (forces[:, :-1] ** 2).sum(), rel=1e-14)
    assert run.fuel[1] == pytest.approx(dt * np.abs(forces[1, :-1]).sum(), rel=1e-14)
    # brute force: the exact solution on a fine grid inside every interval
    fine_t, fine_amplitude = [], []
    for k in range(steps):
        for tau in np.linspace(0.0, dt, 2001)[:-1]:
            sub = scipy.linalg.expm(block * tau)
            state = sub[:2, :2] @ states[:, k] + sub[:2, 2:] @ forces[:, k]
            fine_t.append(k * dt + tau)
            fine_amplitude.append(np.hypot(*state))
    fine_t, fine_amplitude = np.array(fine_t), np.array(fine_amplitude)
    last = fine_t[np.flatnonzero(fine_amplitude > 0.2)[-1]]
    assert run.settling[0] == pytest.approx(last, abs=dt / 2000)
    assert run.steps > steps  # dt w = 1.2 rad: each interval is split for the search


def test_relay_settling_is_exact():
    """Against the exact segments evaluated on a very fine grid."""
    w, k, d = 2.0, 0.4, 0.01
    segments = exact.relay_segments(w, k, d, 0.3, 0.1, 60.0)
    times = np.linspace(0.0, 60.0, 3_000_001)
    xi, eta, _ = exact.evaluate_segments(w, k, d, segments, times)
    for band in (d, 2 * d, 0.05):
        amplitude = np.hypot(xi, eta)
        outside = np.flatnonzero(amplitude > band * (1 + 1e-9))
        expected = 0.0 if outside.size == 0 else times[outside[-1]]
        assert relay_settling(w, k, d, segments, band) == pytest.approx(expected, abs=2 * times[1])


@pytest.mark.parametrize("step", [0.05, 0.5])
def test_comparison_rows_do_not_depend_on_the_output_step(tmp_path, step):
    """The paper's comparison at time_step 0.05 and 0.5 against 0.01, to 1e-6."""
    reference = compare(wb.load_design(PAPER_DESIGN)).to_pandas()
    text = PAPER_DESIGN.read_text().replace("time_step = 0.01 ", f"time_step = {step} ", 1)
    file = tmp_path / "design.toml"
    file.write_text(text)
    table = compare(wb.load_design(file)).to_pandas()
    numbers = [
        c for c in reference.columns if reference[c].dtype.kind == "f" and c != "design time [s]"
    ]
    left, right = table[numbers].to_numpy(), reference[numbers].to_numpy()
    both = np.isfinite(right)
    assert (np.isfinite(left) == both).all()
    np.testing.assert_allclose(left[both], right[both], rtol=1e-6, atol=1e-300)
    assert (table["switches"] == reference["switches"]).all()


@pytest.mark.parametrize("law", ["proportional", "relay"])
def test_simulate_metrics_do_not_depend_on_the_output_step(law):
    """Per-mode time in band, fuel, energy, peak and the realizability: the
    same at output steps 0.01 s and 0.5 s (exact route), and the python-control
    route's agree with them to its stated accuracy."""
    design = wb.load_design(PAPER_DESIGN)
    modes = design.modes()
    loop = design.closed_loop(law, modes=modes)
    x0 = design.simulation.initial_state
    band = None if law == "relay" else 1e-3
    fine = wb.simulate(loop, x0, np.linspace(0.0, 30.0, 3001), band=band)
    coarse = wb.simulate(loop, x0, np.linspace(0.0, 30.0, 61), band=band)
    columns = ["time_in_band [s]", "fuel", "energy", "peak"]
    np.testing.assert_allclose(
        coarse.metrics[columns].to_numpy(), fine.metrics[columns].to_numpy(), rtol=1e-9, atol=1e-15
    )
    assert coarse.realizability == pytest.approx(fine.realizability, rel=1e-9)
    if law == "proportional":  # the other route (its relay loop takes minutes)
        other = wb.simulate(
            loop, x0, np.linspace(0.0, 30.0, 61), band=band, method="python-control"
        )
        np.testing.assert_allclose(
            other.metrics[columns].to_numpy(),
            fine.metrics[columns].to_numpy(),
            rtol=2e-4,
            atol=1e-12,
        )
        assert other.realizability == pytest.approx(fine.realizability, rel=1e-4)


def test_a_marginal_loop_with_damped_modes_over_a_long_horizon():
    """An undamped pair beside a damped one over 3000 s: bounded, so no
    overflow; the energy is the undamped pair's closed form plus the damped
    pair's (review finding: a Van Loan exponential over the whole horizon
    overflowed)."""
    a = scipy.linalg.block_diag([[0.0, 2.0], [-2.0, 0.0]], [[0.0, 1.0], [-1.0, -0.5]])
    c_f = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    s0 = np.array([1.0, 0.0, 1.0, 0.0])
    run = linear_run(a, s0, np.eye(4), c_f, 3000.0, 10.0)
    # undamped: eta = -sin(2t), int_0^T sin^2 = T/2 - sin(4T)/8
    undamped = 1500.0 - math.sin(12000.0) / 8
    damped = linear_run(a[2:, 2:], s0[2:], np.eye(2), c_f[1:, 2:], 3000.0, 10.0).energy
    assert run.energy == pytest.approx(undamped + damped, rel=1e-9)


def test_nearly_undamped_realizability_is_accurate():
    """Rates of 1e-12: the realizability from exact step integrals, against a
    fine trapezoid of the forces (review finding: the Lyapunov route lost
    precision)."""
    design = wb.load_design(PAPER_DESIGN)
    modes = design.modes()
    loop = wb.closed_loop(modes, wb.ModalDamping(1e-12))
    times = np.linspace(0.0, 30.0, 300_001)
    result = wb.simulate(loop, design.simulation.initial_state, times, band=1e-3)
    reference = realizability_residual(modes, np.asarray(result.forces), times)
    assert result.realizability == pytest.approx(reference, rel=1e-6)


def test_stability_tolerance_is_per_pole():
    """A very fast pole does not make slow stable poles count as undamped."""
    poles = np.array([-1e29 + 9j, -1e29 - 9j, -2 + 14j, -2 - 14j, 3j, -3j])
    assert set(unstable_poles(poles)) == {3j, -3j}


@pytest.mark.parametrize("held", [False, True])
def test_settling_on_the_eigendecomposition_equals_the_exponential_route(rng, held, monkeypatch):
    """The band exit root-found on ``A = V diag(lambda) V^-1`` (no expm per
    evaluation) is the one found with an exponential per evaluation, and a
    defective ``A`` (a rigid-body Jordan block) takes the exponential."""
    import workbench.numerics.metrics as metrics

    a = scipy.linalg.block_diag([[-0.3, 2.0], [-2.0, -0.3]], [[-0.15, 7.0], [-7.0, -0.15]])
    s0 = np.array([1.0, 0.0, 0.2, -0.1])
    if held:
        b, dt, steps = np.eye(4)[:, [1, 3]], 0.05, 400
        step_a, step_b = exact_zoh(a, b, dt)
        states, forces = np.empty((4, steps + 1)), np.zeros((2, steps + 1))
        states[:, 0] = s0
        for k in range(steps):
            forces[:, k] = -0.3 * states[[1, 3], k]
            states[:, k + 1] = step_a @ states[:, k] + step_b @ forces[:, k]

        def run():
            return held_run(a, b, states, forces, np.eye(4), dt, 0.05)
    else:

        def run():
            return linear_run(a, s0, np.eye(4), np.zeros((1, 4)), 40.0, 0.02)

    fast = run()
    monkeypatch.setattr(metrics, "_FLOW_CONDITION", 0.0)  # every evaluation by expm
    slow = run()
    assert np.all(fast.settling > 0)
    assert fast.settling == pytest.approx(slow.settling, rel=1e-12)
    jordan = np.array([[0.0, 1.0], [0.0, 0.0]])
    assert metrics._Flow(jordan, None).modal is None  # defective: the exponential route


def exact_zoh(a, b, dt):
    block = np.zeros((a.shape[0] + b.shape[1],) * 2)
    block[: a.shape[0], : a.shape[0]], block[: a.shape[0], a.shape[0] :] = a, b
    step = scipy.linalg.expm(block * dt)
    return step[: a.shape[0], : a.shape[0]], step[: a.shape[0], a.shape[0] :]
