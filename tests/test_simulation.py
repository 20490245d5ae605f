"""Simulation: the exact modal route against python-control and closed forms."""

import control
import numpy as np
import pytest
import scipy.linalg
from conftest import PAPER_DESIGN

from workbench import (
    DimensionError,
    ModalDamping,
    RelayControl,
    closed_loop,
    load_design,
    simulate,
)
from workbench.simulation import exact


@pytest.fixture(scope="module")
def paper():
    design = load_design(PAPER_DESIGN)
    return design, design.modes()


def relative_deviation(first, second):
    return np.abs(first - second).max() / np.abs(second).max()


@pytest.mark.parametrize("plant", ["modal", "coupled"])
def test_proportional_exact_against_python_control(paper, plant):
    design, modes = paper
    spec = design.simulation
    loop = design.closed_loop("proportional", plant=plant, modes=modes)
    timepts = spec.timepts()
    exact_result = simulate(loop, spec.initial_state, timepts, band=spec.band)
    numeric = simulate(loop, spec.initial_state, timepts, method="python-control", band=spec.band)
    assert relative_deviation(numeric.x, exact_result.x) <= 1e-8
    assert relative_deviation(numeric.w, exact_result.w) <= 1e-8
    assert relative_deviation(numeric.forces, exact_result.forces) <= 1e-8


def test_proportional_exact_against_the_matrix_exponential(paper):
    design, modes = paper
    loop = design.closed_loop("proportional", modes=modes)
    x0 = design.simulation.initial_state
    timepts = np.linspace(0, 10, 11)
    result = simulate(loop, x0, timepts, band=1e-3)
    a = loop.system.A
    w0 = modes.to_modal(x0)
    expected = np.column_stack([scipy.linalg.expm(a * t) @ w0 for t in timepts])
    assert relative_deviation(result.w, expected) <= 1e-12


def test_uncontrolled_response_is_the_sum_of_modal_oscillations(paper):
    """Sec. VII.A: x(t) = sum a_r cos w_r t + b_r sin w_r t, by python-control."""
    design, modes = paper
    x0 = design.simulation.initial_state
    timepts = np.linspace(0, 20, 401)
    result = simulate(design.closed_loop(None, modes=modes), x0, timepts, band=1e-3)
    response = control.initial_response(modes.system.to_statespace(), timepts, x0)
    assert relative_deviation(result.x, response.outputs) <= 1e-7
    assert result.law == "uncontrolled" and len(result.events) == 0


@pytest.mark.parametrize("rate", [0.0, 0.3, 4.0, 8.0 * (1 + 1e-13), 8.0, 20.0])
def test_damped_pair_for_every_damping_ratio(rate):
    """Underdamped, critically damped (c = 2 w) and overdamped pairs."""
    frequency = np.array([4.0])
    w0 = np.array([0.3, -0.7])
    timepts = np.linspace(0, 3, 7)
    solution = exact.damped_response(frequency, np.array([rate]), w0, timepts)
    a = np.array([[0.0, 4.0], [-4.0, -rate]])
    expected = np.column_stack([scipy.linalg.expm(a * t) @ w0 for t in timepts])
    np.testing.assert_allclose(solution, expected, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("rate, time", [(10.0, 150.0), (1000.0, 2.0)])
def test_heavily_damped_pairs_do_not_overflow(rate, time):
    solution = exact.damped_response(
        np.array([1.0]), np.array([rate]), np.array([1.0, 0.0]), np.array([time])
    )
    expected = scipy.linalg.expm(np.array([[0.0, 1.0], [-1.0, -rate]]) * time) @ [1.0, 0.0]
    np.testing.assert_allclose(solution[:, 0], expected, rtol=1e-9)


def test_relay_settles_the_first_five_modes_in_their_deadbands(paper):
    design, modes = paper
    spec = design.simulation
    result = simulate(design.closed_loop("relay", modes=modes), spec.initial_state, spec.timepts())
    amplitude = np.hypot(result.w[0::2, -1], result.w[1::2, -1])
    assert np.all(amplitude[:5] <= 1e-3 * (1 + 1e-9))
    settled = result.metrics["time_in_band [s]"]
    assert np.all(settled.iloc[:5] < 3.0)
    # the paper's relay case slides (Filippov) on the deadband edges
    assert len(result.sliding) >= 3 and set(result.sliding["mode"]) <= {1, 2, 3, 4, 5}
    assert result.metrics["switches"].iloc[5:].sum() == 0  # k6 = k7 = k8 = 0


def test_relay_events_are_on_the_deadband_edges(paper):
    design, modes = paper
    law = design.law("relay", modes)
    w0 = modes.to_modal(design.simulation.initial_state)
    w, d = modes.frequencies, 1e-3
    for r in range(5):
        segments = exact.relay_segments(
            w[r], law.gains_for(8)[r], d, w0[2 * r], w0[2 * r + 1], 30.0
        )
        for before, after in zip(segments, segments[1:], strict=False):
            # the end of one piece, by its own closed form, is the start of the next
            xi, eta, _ = exact.evaluate_segments(
                w[r], law.gains_for(8)[r], d, [before], np.array([after.start])
            )
            assert abs(abs(eta[0]) - d) <= 1e-15 + 1e-12 * d
            assert xi[0] == pytest.approx(after.xi, abs=1e-15 + 1e-12 * abs(after.xi))
            assert abs(after.eta) == d
        last = segments[-1]
        assert last.regime == "inside" and np.hypot(last.xi, last.eta) <= d * (1 + 1e-12)


def test_sliding_follows_filippov(paper):
    design, modes = paper
    spec = design.simulation
    result = simulate(
        design.closed_loop("relay", modes=modes), spec.initial_state, np.linspace(0, 3, 3001)
    )
    for _, slide in result.sliding.iterrows():
        r = int(slide["mode"])
        inside = (result.time > slide["start"]) & (result.time < slide["stop"])
        xi, eta = result.w[2 * r - 2, inside], result.w[2 * r - 1, inside]
        np.testing.assert_allclose(eta, slide["edge"] * 1e-3, rtol=1e-12)
        # xi' = w eta on the edge, and the equivalent force keeps eta' = 0
        slope = np.polyfit(result.time[inside], xi, 1)[0]
        assert slope == pytest.approx(modes.frequencies[r - 1] * slide["edge"] * 1e-3, rel=1e-9)
        z = result.forces[2 * r - 1, inside]
        np.testing.assert_allclose(z, modes.frequencies[r - 1] * xi, rtol=1e-12)


def test_relay_exact_against_python_control(paper):
    """Within the integrator's step: RK45 with max_step = 0.01 s."""
    design, modes = paper
    spec = design.simulation
    loop = design.closed_loop("relay", modes=modes)
    timepts = np.linspace(0, 4, 401)
    exact_result = simulate(loop, spec.initial_state, timepts)
    numeric = simulate(loop, spec.initial_state, timepts, method="python-control")
    assert np.abs(numeric.w - exact_result.w).max() <= 1e-4  # 10% of the deadband
    # every exact on/off switching is seen by python-control within two steps
    clean = exact_result.events[exact_result.events["event"].isin(["on", "off"])]
    for _, event in clean.iterrows():
        seen = numeric.events[
            (numeric.events["mode"] == event["mode"]) & (numeric.events["event"] == event["event"])
        ]
        assert np.min(np.abs(seen["time"] - event["time"])) <= 0.02


def test_relay_metrics_are_exact_integrals(paper):
    """Fuel of the Filippov force; energy of the chattering relay on slides."""
    design, modes = paper
    spec = design.simulation
    loop = design.closed_loop("relay", modes=modes)
    dense = simulate(loop, spec.initial_state, np.linspace(0, 5, 200001))
    z = dense.forces[1::2]
    level = loop.law.gains_for(8) / modes.frequencies  # k / w
    sliding = np.zeros_like(z, dtype=bool)
    for _, slide in dense.sliding.iterrows():
        r = int(slide["mode"]) - 1
        sliding[r] |= (dense.time >= slide["start"]) & (dense.time <= slide["stop"])
    np.testing.assert_allclose(
        dense.metrics["fuel"], np.trapezoid(np.abs(z), dense.time, axis=1), rtol=1e-4, atol=1e-12
    )
    chattering = np.where(sliding, level[:, None] * np.abs(z), z**2)
    np.testing.assert_allclose(
        dense.metrics["energy"], np.trapezoid(chattering, dense.time, axis=1), rtol=1e-4, atol=1e-14
    )
    fired = [0, 2, 3, 4]  # mode 2 starts at rest and never switches
    np.testing.assert_allclose(dense.metrics["peak"].iloc[fired], level[fired], rtol=1e-12)
    assert dense.metrics["peak"].iloc[1] == 0.0


@pytest.mark.parametrize(
    "xi0, eta0, gain, deadband",
    [
        (0.0, 0.001, 0.5, 0.001),  # on the upper edge with xi = 0: stays inside
        (-0.002, 0.001, 0.5, 0.001),  # on the upper edge, sliding at once
        (0.3, -0.4, 0.5, 0.0),  # no deadband: ends in a Filippov equilibrium
        (0.5, 0.5, 1e-6, 0.001),  # weak relay: many excursions
        (0.0005, 0.0, 0.5, 0.001),  # inside for good
        (0.25, 0.0, 1.0, 0.0),  # d = 0 and on the relay centre k / w^2: an equilibrium
        (-0.25, 0.5, 1.0, 0.0),  # d = 0, reaching that equilibrium from above the band
    ],
)
def test_relay_corner_cases_terminate(xi0, eta0, gain, deadband):
    segments = exact.relay_segments(2.0, gain, deadband, xi0, eta0, 1e4)
    assert segments[0].start == 0.0 and segments[-1].stop == 1e4
    assert all(a.stop == b.start for a, b in zip(segments, segments[1:], strict=False))


def test_simulate_a_design_by_law_name(paper):
    design, modes = paper
    by_name = simulate(design, law="relay")
    by_loop = simulate(
        design.closed_loop("relay", modes=modes),
        design.simulation.initial_state,
        design.simulation.timepts(),
    )
    np.testing.assert_array_equal(by_name.w, by_loop.w)
    free = simulate(design, law=None, timepts=np.linspace(0, 1, 3))
    assert free.law == "uncontrolled" and free.time.size == 3
    assert free.band.tolist() == [design.simulation.band] * 8


def test_result_tables_and_signals(paper):
    design, modes = paper
    spec = design.simulation
    result = simulate(design.closed_loop("relay", modes=modes), spec.initial_state, spec.timepts())
    frame = result.to_pandas()
    assert frame.shape == (result.time.size, 48)
    np.testing.assert_array_equal(frame["theta2_dot"], result.signal("theta2_dot"))
    np.testing.assert_array_equal(result.signal("eta3"), result.w[5])
    assert list(result.metrics.columns) == [
        "frequency [rad/s]",
        "band",
        "time_in_band [s]",
        "switches",
        "fuel",
        "energy",
        "peak",
        "unrealizable share",
    ]
    assert 0.0 < result.realizability < 1.0
    with pytest.raises(ValueError, match="no signal 'omega'"):
        result.signal("omega")


def test_bad_simulation_inputs(paper):
    design, modes = paper
    loop = design.closed_loop("relay", modes=modes)
    x0, timepts = design.simulation.initial_state, np.linspace(0, 1, 11)
    with pytest.raises(DimensionError, match=r"x0 has length 15; expected 16"):
        simulate(loop, x0[:15], timepts)
    with pytest.raises(ValueError, match="x0 contains non-finite"):
        simulate(loop, np.full(16, np.nan), timepts)
    with pytest.raises(ValueError, match="strictly increasing"):
        simulate(loop, x0, [0.0, 1.0, 0.5])
    with pytest.raises(ValueError, match="method must be one of 'exact', 'python-control'"):
        simulate(loop, x0, timepts, method="euler")
    with pytest.raises(ValueError, match="band must be positive"):
        simulate(loop, x0, timepts, band=-1.0)
    with pytest.raises(ValueError, match="band is needed for a linear law"):
        simulate(closed_loop(modes, ModalDamping(0.4)), x0, timepts)
    with pytest.raises(TypeError, match="loop must be a ClosedLoop or a Design"):
        simulate(modes, x0, timepts)
    with pytest.raises(TypeError, match="law names a design's law"):
        simulate(loop, x0, timepts, law="relay")
    assert RelayControl(0.1, 0.001).name == "relay"
