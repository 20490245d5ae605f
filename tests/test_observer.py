"""The decoupled observer: the paper's poles, infeasible requests, Eq. (28)."""

import json
import warnings

import control
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
from conftest import PAPER_DESIGN

from workbench import (
    DimensionError,
    ModalDamping,
    UnobservableError,
    closed_loop,
    design_observer,
    load_design,
    simulate,
)
from workbench.analysis import observer_figure
from workbench.cli import main
from workbench.laws import poles as observer_poles
from workbench.laws import sensor_matrix as observer_module_sensor_matrix

# Sec. VII.C: the printed eigenvalues of A0, each -1.0 -+ i w.
PAPER_OBSERVER_POLES = [1.8145, 3.4585, 4.1234, 6.2511, 8.8378, 14.4324, 15.2690, 19.6128]


def by_imag(values):
    values = np.asarray(values)
    return values[np.argsort(values.imag)]


@pytest.fixture(scope="module")
def paper():
    design = load_design(PAPER_DESIGN)
    modes = design.modes()
    return design, modes, design.design_observer(modes)


def test_paper_observer_poles_from_the_design_file(paper):
    _, _, observer = paper
    printed = np.array([complex(-1.0, s * w) for w in PAPER_OBSERVER_POLES for s in (1, -1)])
    np.testing.assert_allclose(by_imag(observer.requested), by_imag(printed), rtol=0, atol=1e-15)
    assert observer.max_pole_error <= 1e-8
    # the achieved poles are those of A0 itself, and A0 = (I - B0 C) A = A - B0 (C A)
    eigenvalues = np.linalg.eigvals(observer.A0)
    assert np.abs(by_imag(eigenvalues) - by_imag(printed)).max() <= 1e-8
    a = observer.modes.A
    np.testing.assert_allclose(observer.A0, a - observer.B0 @ (observer.C @ a), atol=1e-12)
    np.testing.assert_allclose(observer.N0, np.eye(16) - observer.B0 @ observer.C, atol=1e-15)
    table = observer.pole_table()
    assert list(table.columns) == [
        "requested re",
        "requested im",
        "achieved re",
        "achieved im",
        "|error|",
        "natural frequency [rad/s]",
        "damping ratio",
    ]
    np.testing.assert_allclose(table["achieved re"] + 1j * table["achieved im"], observer.achieved)
    assert table["|error|"].max() <= 1e-8
    np.testing.assert_allclose(
        table["damping ratio"] * table["natural frequency [rad/s]"], 1.0, rtol=1e-10
    )


def test_paper_sensors_are_the_velocities(paper):
    _, modes, observer = paper
    np.testing.assert_array_equal(observer.C, modes.P[8:])  # C = [0 | I] P
    x = np.random.default_rng(0).standard_normal(16)
    w = modes.to_modal(x)
    # z = C w = q, so z' = q'
    np.testing.assert_allclose(observer.C @ w, x[8:], atol=1e-12)


def test_estimation_error_obeys_eq28(paper):
    """Plant and observer simulated by python-control: e(t) = expm(A0 t) e(0)."""
    _, modes, observer = paper
    estimator = observer.to_statespace()
    assert estimator.input_labels[:2] == ["zdot_theta1", "zdot_theta2"]
    assert estimator.output_labels[0] == "xi1_hat" and "theta2_dot_hat" in estimator.output_labels
    loop = closed_loop(modes, None, observer=observer)  # no control: the forces are zero
    x0 = np.random.default_rng(1).standard_normal(16) * 1e-3
    w0 = modes.to_modal(x0)
    timepts = np.linspace(0, 6, 61)
    result = simulate(
        loop,
        x0,
        timepts,
        method="python-control",
        band=1e-3,
        solver={"method": "DOP853", "rtol": 1e-11, "atol": 1e-16},
    )
    error = result.w - result.estimate[:16]  # the estimate starts at 0
    expected = np.column_stack([scipy.linalg.expm(observer.A0 * t) @ w0 for t in timepts])
    np.testing.assert_allclose(error, expected, rtol=0, atol=1e-9 * np.abs(expected).max())
    np.testing.assert_allclose(result.x - result.estimate[16:], modes.P @ error, atol=1e-12)
    # and it decays at the rate of the poles: |e(t)| <= cond(V) exp(-t) |e(0)|
    _, vectors = np.linalg.eig(observer.A0)
    bound = np.linalg.cond(vectors) * np.exp(-timepts) * np.linalg.norm(w0)
    assert np.all(np.linalg.norm(error, axis=0) <= bound * (1 + 1e-9))
    assert np.linalg.norm(error[:, -1]) < 1e-2 * np.linalg.norm(w0)


@pytest.mark.parametrize("plant", ["modal", "coupled"])
def test_separation_principle(paper, plant):
    """Proportional damping through the observer: poles = law's and A0's."""
    _, modes, observer = paper
    law = ModalDamping([0.4, 0.3, 0.5, 0.2, 0.4, 0.6, 0.1, 0.3])
    through = closed_loop(modes, law, observer=observer, plant=plant)
    assert isinstance(through.system, control.StateSpace)
    expected = np.concatenate(
        [closed_loop(modes, law).system.poles(), np.linalg.eigvals(observer.A0)]
    )
    poles = through.system.poles()
    cost = np.abs(poles[:, None] - expected[None, :])
    rows, columns = scipy.optimize.linear_sum_assignment(cost)
    assert cost[rows, columns].max() <= 1e-8


def test_discrete_observer_is_the_exact_zero_order_hold(paper):
    _, _, observer = paper
    sampled = observer.to_statespace(dt=0.001)
    assert sampled.dt == 0.001
    np.testing.assert_allclose(
        sampled.A, scipy.linalg.expm(observer.A0 * 0.001), rtol=1e-12, atol=1e-15
    )
    b = np.hstack([observer.B0, observer.N0])
    block = np.zeros((16 + b.shape[1], 16 + b.shape[1]))
    block[:16, :16], block[:16, 16:] = observer.A0 * 0.001, b * 0.001
    np.testing.assert_allclose(
        sampled.B, scipy.linalg.expm(block)[:16, 16:], rtol=1e-10, atol=1e-15
    )
    with pytest.raises(ValueError, match="dt must be a positive sampling interval"):
        observer.to_statespace(dt=-1.0)


def poles_for(modes, real=-1.0):
    return [complex(real, s * w) for w in modes.frequencies for s in (1, -1)]


def test_infeasible_requests(paper):
    _, modes, _ = paper
    sensors = modes.system.coordinates
    poles = poles_for(modes)
    with pytest.raises(ValueError, match="conjugate pairs"):
        design_observer(modes, sensors, poles[:-1] + [complex(-1.0, 7.0)])
    with pytest.raises(DimensionError, match="poles has 15 entries; expected 2n = 16"):
        design_observer(modes, sensors, poles[:-1])
    with pytest.raises(ValueError, match=r"pole -2 is requested 16 times; 8 sensor\(s\) allow"):
        design_observer(modes, sensors, [-2.0] * 16)
    with pytest.raises(ValueError, match=r"requested 3 times; 2 sensor\(s\)"):
        design_observer(modes, ["theta1", "theta2"], [-2.0] * 3 + [-3.0 - k for k in range(13)])
    with pytest.raises(
        UnobservableError, match=r"leave unobservable: mode 2 \(3.31079 rad/s\); mode 6 \(14.3887"
    ):
        design_observer(modes, ["theta1", "theta2", "zeta1"], poles)
    with pytest.raises(ValueError, match="unknown coordinate"):
        design_observer(modes, ["theta3"], poles)
    with pytest.raises(ValueError, match="repeated: zeta1"):
        design_observer(modes, ["zeta1", "zeta1"], poles)
    with pytest.raises(ValueError, match="poles must be finite"):
        design_observer(modes, sensors, [np.nan] * 16)


def test_sylvester_placement_matches(paper):
    _, modes, observer = paper
    other = design_observer(modes, observer.sensors, observer.requested, method="sylvester")
    assert other.max_pole_error <= 1e-8
    with pytest.raises(
        ValueError, match="method must be one of 'auto', 'modal', 'place', 'sylvester'"
    ):
        design_observer(modes, observer.sensors, observer.requested, method="ackermann")


def test_fewer_sensors_still_place_every_pole(paper):
    """Four sensors see every mode but the in-plane ones need zeta2, zeta5."""
    _, modes, _ = paper
    observer = design_observer(
        modes, ["theta1", "theta2", "zeta2", "zeta5"], poles_for(modes, -0.5)
    )
    assert observer.max_pole_error <= 1e-8


def test_observe_cli(capsys):
    assert main(["observe", str(PAPER_DESIGN), "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["dt"] == 0.001 and len(record["achieved"]) == 16
    achieved = np.array([complex(*pair) for pair in record["achieved"]])
    printed = np.array([complex(-1.0, s * w) for w in PAPER_OBSERVER_POLES for s in (1, -1)])
    assert np.abs(by_imag(achieved) - by_imag(printed)).max() <= 1e-8
    assert main(["observe", str(PAPER_DESIGN)]) == 0
    assert "largest |achieved - requested|" in capsys.readouterr().out


@pytest.fixture(scope="module")
def sampled(paper):
    design, modes, observer = paper
    loop = closed_loop(modes, design.law("relay", modes), observer=observer, dt=0.001)
    return design, loop


def test_sampled_relay_loop_two_routes_agree(sampled):
    design, loop = sampled
    assert loop.system.dt == 0.001 and loop.dt == 0.001
    timepts = np.arange(1501) * 0.001
    exact = simulate(loop, design.simulation.initial_state, timepts)
    numeric = simulate(loop, design.simulation.initial_state, timepts, method="python-control")
    assert np.abs(numeric.w - exact.w).max() <= 1e-12 * np.abs(exact.w).max()
    assert np.abs(numeric.estimate - exact.estimate).max() <= 1e-12 * np.abs(exact.estimate).max()
    assert len(exact.events) == len(numeric.events) > 0
    np.testing.assert_allclose(exact.events["time"], numeric.events["time"], atol=1e-12)


def test_relay_through_the_observer_reaches_the_deadbands(sampled, paper):
    """Sec. VII.D: the first five modes end inside their deadbands.

    How soon depends on the observer's eigenvectors, which the poles leave
    free; YT's gain (the default at n = 8) is not even a function of the
    plant to rounding: its iteration stops at one of many near-optimal
    gains, 3.7 s or 7.6 s at the latest for modal bases differing by 1e-13
    (docs/observer.md). The bound holds for either, and for the modal
    placement's gain (7.7 s).
    """
    design, loop = sampled
    result = simulate(loop, design.simulation.initial_state, np.arange(30001) * 0.001)
    amplitude = np.hypot(result.w[0::2, -1], result.w[1::2, -1])
    assert np.all(amplitude[:5] <= 1e-3)
    assert np.all(result.metrics["time_in_band [s]"].iloc[:5] < 10.0)
    # the estimate has converged onto the plant by then
    assert np.abs(result.w[:, -1] - result.estimate[:16, -1]).max() < 1e-3 * np.abs(result.w).max()
    _, modes, observer = paper
    modal = design_observer(modes, observer.sensors, observer.requested, method="modal")
    loop = closed_loop(modes, design.law("relay", modes), observer=modal, dt=0.001)
    result = simulate(loop, design.simulation.initial_state, np.arange(30001) * 0.001)
    assert np.all(np.hypot(result.w[0:10:2, -1], result.w[1:10:2, -1]) <= 1e-3)
    assert np.all(result.metrics["time_in_band [s]"].iloc[:5] < 10.0)
    # the modal gain keeps the estimate of mode 2 (at rest, seen by zeta2, zeta5 only) at
    # rest too, to rounding (YT's gain moves it by 1e-3 before it converges)
    assert np.abs(result.estimate[2:4]).max() <= 1e-12


def test_sampled_loop_arguments(paper, sampled):
    design, modes, observer = paper
    _, loop = sampled
    with pytest.raises(ValueError, match="timepts of a sampled loop must step by its dt"):
        simulate(loop, design.simulation.initial_state, np.linspace(0, 1, 11))
    with pytest.raises(ValueError, match="dt makes a sampled-data loop: it needs an observer"):
        closed_loop(modes, ModalDamping(0.4), dt=0.001)
    with pytest.raises(ValueError, match="dt must be a positive sampling interval"):
        closed_loop(modes, ModalDamping(0.4), observer=observer, dt=0.0)


def test_observer_figures_and_cli(sampled, tmp_path, capsys):
    design, loop = sampled
    result = simulate(loop, design.simulation.initial_state, np.arange(1001) * 0.001)
    axes = observer_figure(result, "zeta1").axes[0]
    plant, estimate = axes.get_lines()
    np.testing.assert_array_equal(plant.get_ydata(), result.signal("zeta1"))
    np.testing.assert_array_equal(estimate.get_ydata(), result.signal("zeta1_hat"))
    assert estimate.get_linestyle() == "--" and axes.get_xlabel() == "time [s]"
    assert [t.get_text() for t in axes.get_legend().get_texts()] == ["plant", "observer"]
    status = main(
        [
            "simulate",
            str(PAPER_DESIGN),
            "--law",
            "relay",
            "--observer",
            "--out",
            str(tmp_path),
            "--json",
        ]
    )
    record = json.loads(capsys.readouterr().out)
    assert status == 0 and record["t_final"] == pytest.approx(30.0)
    assert all(m["time_in_band"] < 10.0 for m in record["modes"][:5])  # as above
    assert sorted(p.name for p in tmp_path.iterdir() if not p.name.startswith(".")) == [
        "relay_observer_events.csv",
        "relay_observer_metrics.csv",
        "relay_observer_theta2_dot.png",
        "relay_observer_zeta1.png",
    ]


def test_pole_table_as_markdown(paper):
    _, _, observer = paper
    text = observer.pole_table().to_markdown()
    assert text.splitlines()[0].startswith("|   pole |") and "natural frequency" in text
    assert len(text.splitlines()) == 18  # header, rule, 16 poles


def test_relay_through_the_continuous_observer(paper):
    """Sec. VII.D with the continuous observer: python-control's route."""
    design, modes, observer = paper
    loop = closed_loop(modes, design.law("relay", modes), observer=observer)
    assert isinstance(loop.system, control.InterconnectedSystem) and loop.dt is None
    result = simulate(
        loop, design.simulation.initial_state, np.linspace(0, 3, 301), method="python-control"
    )
    assert result.estimate.shape == (32, 301)
    with pytest.raises(ValueError, match="continuous loop through an observer"):
        simulate(loop, design.simulation.initial_state, np.linspace(0, 3, 301))


# -- the placement methods: the modal default, its check, the old routes --------------------


def relative_errors(achieved, requested):
    return np.abs(np.asarray(achieved) - requested) / np.abs(requested)


def eigvals_paired(observer):
    """The second route: `numpy.linalg.eigvals` of the computed A0, paired."""
    return observer_poles.matched(observer.requested, np.linalg.eigvals(observer.A0))


def scaled_paper_poles(paper_modes, modes):
    """The paper's pattern (real parts, imaginary parts / frequencies) on `modes`."""
    design = load_design(PAPER_DESIGN)
    printed = np.asarray(design.observer.poles)
    upper = printed[printed.imag > 0]
    upper = upper[np.argsort(upper.imag)]
    factor = upper.imag / paper_modes.frequencies
    k = np.arange(modes.n) % 8
    return np.array(
        [
            complex(upper.real[i], s * factor[i] * w)
            for w, i in zip(modes.frequencies, k, strict=True)
            for s in (1, -1)
        ]
    )


def test_placement_methods_checked_by_eigvals(paper):
    """'auto' is YT at the paper's n = 8; every method's poles are those
    of its A0, and the modal placement's certificate holds."""
    _, modes, observer = paper
    assert observer.method == "place" and observer.pole_error_bound is None
    for method in ("modal", "place", "sylvester"):
        placed = design_observer(modes, observer.sensors, observer.requested, method=method)
        assert placed.method == method
        again = eigvals_paired(placed)
        np.testing.assert_allclose(placed.achieved, again, rtol=1e-13, atol=0)
        assert relative_errors(placed.achieved, placed.requested).max() <= 1e-12
        if method == "modal":
            assert np.abs(again - placed.requested).max() <= placed.pole_error_bound <= 1e-10
        else:
            assert placed.pole_error_bound is None


@pytest.mark.parametrize("n", [30, 110])
def test_modal_placement_on_a_synthetic_plant_two_routes(paper, n):
    """Every velocity sensed, the paper's pattern scaled; 'auto' is the modal
    placement there. At n = 110 (220 states) the poles come from the
    similarity check, not from eigvals."""
    from workbench.plant import modal_analysis
    from workbench.plant.synthetic import random_system

    _, paper_modes, _ = paper
    modes = modal_analysis(random_system(n))
    poles = scaled_paper_poles(paper_modes, modes)
    observer = design_observer(modes, modes.system.coordinates, poles)
    assert observer.method == "modal"
    again = eigvals_paired(observer)
    assert relative_errors(observer.achieved, poles).max() <= 1e-12
    assert relative_errors(again, poles).max() <= 1e-12
    np.testing.assert_allclose(observer.achieved, again, rtol=1e-12, atol=0)
    assert np.abs(again - poles).max() <= observer.pole_error_bound
    assert observer.pole_error_bound <= 1e-8 * np.abs(poles).min()


def test_similarity_check_against_eigvals(paper, monkeypatch):
    """The check alone (eigvals skipped at every order) on a chain with five
    sensors, and its refusal to pair overlapping discs (repeated poles)."""
    from workbench.laws import observer as observer_module

    monkeypatch.setattr(observer_module, "EIGVALS_STATES", 0)
    design = load_design(PAPER_DESIGN.parent / "spinning_chain.toml")
    modes = design.modes()
    observer = design.design_observer(modes)
    again = eigvals_paired(observer)
    assert observer.method == "modal"
    np.testing.assert_allclose(observer.achieved, again, rtol=1e-12, atol=0)
    assert np.abs(again - observer.requested).max() <= observer.pole_error_bound <= 1e-8
    # real poles too (two on a mode, in real rows of Z)
    _, paper_modes, paper_observer = paper
    poles = list(paper_observer.requested[:8]) + [-0.5, -0.7, -1.5, -2.0, -2.5, -3.0, -4.0, -6.0]
    real = design_observer(paper_modes, paper_observer.sensors, poles, method="modal")
    again = eigvals_paired(real)
    np.testing.assert_allclose(real.achieved, again, rtol=1e-10, atol=0)
    assert np.abs(again - real.requested).max() <= real.pole_error_bound <= 1e-8
    # a pole requested twice: the discs overlap, eigvals gives the poles
    poles = np.array(paper_observer.requested)
    poles[2:4] = poles[0:2]
    twice = design_observer(paper_modes, paper_observer.sensors, poles, method="modal")
    assert twice.pole_error_bound is None
    assert relative_errors(twice.achieved, poles).max() <= 1e-10


def test_modal_placement_of_real_and_repeated_poles(paper):
    _, modes, observer = paper
    sensors = observer.sensors
    # four modes' pairs replaced by eight real poles, two of them equal
    poles = list(observer.requested[:8]) + [-0.5, -0.5, -1.5, -2.0, -2.5, -3.0, -4.0, -6.0]
    placed = design_observer(modes, sensors, poles, method="modal")
    assert relative_errors(placed.achieved, placed.requested).max() <= 1e-9
    np.testing.assert_allclose(placed.achieved, eigvals_paired(placed), rtol=1e-9, atol=0)
    # the same complex pair on two modes (two sensors suffice for multiplicity 2)
    poles = [complex(-1.0, s * 3.0) for s in (1, -1)] * 2 + list(observer.requested[4:])
    placed = design_observer(modes, sensors, poles, method="modal")
    assert relative_errors(placed.achieved, placed.requested).max() <= 1e-9


def test_modal_placement_falls_back_at_an_eigenvalue_of_a(paper):
    """A requested pole at +-i w_r (an unstable study) has no closed form:
    YT places it."""
    _, modes, observer = paper
    poles = np.array(observer.requested)
    poles[0:2] = [1j * modes.frequencies[0], -1j * modes.frequencies[0]]
    placed = design_observer(modes, observer.sensors, poles, allow_unstable=True, method="modal")
    assert placed.method == "place"
    assert np.abs(placed.achieved - placed.requested).max() <= 1e-8


def test_no_library_warning_reaches_the_user():
    """YT does not converge on this chain ('Convergence was not reached'):
    silenced, its poles checked; the default route does not call it."""
    from workbench.plant import modal_analysis
    from workbench.plant.structures import spinning_chain

    modes = modal_analysis(spinning_chain(masses=8))
    poles = [complex(-1.0, s * 1.05 * w) for w in modes.frequencies for s in (1, -1)]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for method in ("auto", "modal", "place", "sylvester"):
            placed = design_observer(modes, ["x2", "y3"], poles, method=method)
            assert relative_errors(placed.achieved, placed.requested).max() <= 1e-8
    # python-control itself does warn here
    c = observer_module_sensor_matrix(modes, ["x2", "y3"])
    with pytest.warns(UserWarning, match="Convergence was not reached"):
        control.place(modes.A.T, (c @ modes.A).T, poles)
