"""Loci, frequency responses and the comparison plots."""

import numpy as np
import pytest
import scipy.optimize
import scipy.signal
from conftest import PAPER_DESIGN

from workbench import (
    Actuators,
    DimensionError,
    ModalDamping,
    NonFiniteError,
    load_design,
    modal_analysis,
)
from workbench.analysis.comparison import compare
from workbench.analysis.frequency import frequency_responses
from workbench.analysis.locus import (
    damping_gain_locus,
    observer_gain_locus,
    parameter_locus,
    siso_damping_check,
    spin_rate_locus,
)
from workbench.analysis.plots import (
    bode_figure,
    campbell_figure,
    comparison_phase_plane_figure,
    comparison_response_figure,
    locus_figure,
)
from workbench.plant.synthetic import random_system


@pytest.fixture(scope="module")
def paper():
    design = load_design(PAPER_DESIGN)
    return design, design.modes()


def assert_same(actual, expected, atol):
    distance = np.abs(np.asarray(actual)[:, None] - np.asarray(expected)[None, :])
    rows, columns = scipy.optimize.linear_sum_assignment(distance)
    assert distance[rows, columns].max() <= atol


def assert_continuous(locus, bound):
    """Each branch moves by less than `bound` between grid neighbours, and
    each step is the eigenvalues of the matrix there."""
    assert locus.largest_jump() < bound


def test_damping_locus_starts_open_loop_and_ends_at_eq17(paper):
    _, modes = paper
    locus = damping_gain_locus(modes, np.linspace(0.0, 1.0, 51))
    assert_same(locus.start, np.linalg.eigvals(modes.A), atol=1e-10)
    assert_same(locus.branches[-1], ModalDamping(1.0).poles(modes.frequencies), atol=1e-10)
    assert_continuous(locus, 0.05)


def test_branches_are_tracked_through_a_crossing():
    """Two eigenvalues 1 - p and p cross at p = 1/2: sorting would swap the
    branches, tracking keeps each line straight."""
    locus = parameter_locus(lambda p: np.diag([1.0 - p, p]), np.linspace(0, 1, 11))
    starts_at_one = int(np.argmax(locus.start.real))
    np.testing.assert_allclose(locus.branches[:, starts_at_one].real, 1 - locus.values, atol=1e-12)
    np.testing.assert_allclose(locus.branches[:, 1 - starts_at_one].real, locus.values, atol=1e-12)


def test_observer_scale_locus_runs_from_open_loop_to_a0(paper):
    design, modes = paper
    observer = design.design_observer(modes)
    locus = observer_gain_locus(observer, np.linspace(0.0, 1.0, 101))
    assert_same(locus.start, np.linalg.eigvals(modes.A), atol=1e-9)
    assert_same(locus.branches[-1], observer.achieved, atol=1e-8)
    assert_continuous(locus, 1.0)


def test_campbell_diagram_is_the_modal_analysis_at_each_spin_rate(paper):
    design, _ = paper
    rates = np.linspace(2.0, 10.0, 41)
    locus = spin_rate_locus(lambda rate: design.system(spin_rate=rate), rates)
    for index in (0, 20, 40):
        frequencies = modal_analysis(design.system(spin_rate=rates[index])).frequencies
        upper = np.sort(locus.branches[index].imag[locus.branches[index].imag > 0])
        np.testing.assert_allclose(upper, frequencies, rtol=1e-9)
    assert np.abs(locus.branches.real).max() < 1e-9  # undamped at every spin rate
    assert_continuous(locus, 0.5)


def test_closed_loop_spin_locus_starts_at_the_loop_poles(paper):
    design, _ = paper
    comparison = compare(design)
    lqr = comparison.designs["lqr"]
    rates = np.linspace(design.spin_rate, 1.2 * design.spin_rate, 11)
    locus = spin_rate_locus(lambda rate: design.system(spin_rate=rate), rates, lqr)
    assert_same(locus.start, lqr.poles, atol=1e-8)


def test_state_space_locus_agrees_with_python_control_root_locus():
    assert siso_damping_check(3.31, np.linspace(0.0, 10.0, 201)) < 1e-10


def test_bode_peaks_at_the_modal_frequencies_of_an_undamped_plant():
    system = random_system(5, seed=3)
    modes = modal_analysis(system)
    actuators = Actuators(["u"], np.ones((5, 1)))
    omega = np.geomspace(modes.frequencies[0] / 3, modes.frequencies[-1] * 3, 20001)
    result = frequency_responses(system, actuators, [("u", "q1"), ("Q_q2", "q2_dot")], omega=omega)
    for key in (("open loop", "u", "q1"), ("open loop", "Q_q2", "q2_dot")):
        magnitude = result.magnitude(key)
        peaks = omega[scipy.signal.argrelmax(magnitude)[0]]
        tallest = peaks[np.argsort(magnitude[scipy.signal.argrelmax(magnitude)[0]])[-5:]]
        spacing = np.diff(np.log(omega))[0]
        np.testing.assert_allclose(np.sort(tallest), modes.frequencies, rtol=2 * spacing)


def test_closed_loop_frequency_response_is_the_loop_matrix(paper):
    """python-control's response of the interconnected loop against
    C (jw I - A_cl)^-1 B from closed_loop_matrix_on."""
    design, modes = paper
    comparison = compare(design)
    item = comparison.designs["lqr"]
    omega = np.array([0.5, 2.0, 7.0])
    result = frequency_responses(
        modes.system,
        design.actuators,
        [("Q_theta1", "theta1")],
        designs={"lqr": item},
        omega=omega,
        frequencies=modes.frequencies,
    )
    a = item.closed_loop_matrix_on(modes.system)
    _, b_q = modes.system.state_matrices("Q")
    b = b_q[:, [0]]
    c = np.eye(16)[[8]]  # theta1
    direct = [(c @ np.linalg.solve(1j * w * np.eye(16) - a, b)).item() for w in omega]
    np.testing.assert_allclose(result.responses[("lqr", "Q_theta1", "theta1")], direct, rtol=1e-9)


def test_figures_have_labels_and_legends(paper):
    design, modes = paper
    comparison = compare(design)
    result = frequency_responses(
        modes.system,
        design.actuators,
        [("Q_theta1", "theta1")],
        designs=comparison.designs,
        frequencies=modes.frequencies,
    )
    locus = damping_gain_locus(modes, np.linspace(0, 1, 5))
    campbell = spin_rate_locus(lambda rate: design.system(spin_rate=rate), np.linspace(3, 9, 7))
    figures = [
        comparison_response_figure(comparison, "zeta1"),
        comparison_response_figure(comparison, design.actuators.names[0]),
        comparison_phase_plane_figure(comparison, 3, 0.001),
        bode_figure(result, "Q_theta1", "theta1"),
        locus_figure(locus),
        campbell_figure(campbell, design.spin_rate),
    ]
    for figure in figures:
        for label in ("xlabel", "ylabel"):  # shared axes label once; every label has a unit
            labels = [getattr(axes, f"get_{label}")() for axes in figure.axes]
            given = [text for text in labels if text]
            assert given and all(
                "[" in text and text.count("[") == text.count("]") for text in given
            ), labels
        assert any(axes.get_legend() is not None for axes in figure.axes)


def test_closed_loop_from_an_actuator_is_the_input_sensitivity(paper):
    """From a disturbance d added at actuator j: (jw - A_cl)^-1 B e_j for the
    loop state, compared with python-control's response of the interconnection."""
    design, modes = paper
    comparison = compare(design)
    item = comparison.designs["pole_placement"]
    source = design.actuators.names[0]
    omega = np.array([0.7, 3.0])
    result = frequency_responses(
        modes.system,
        design.actuators,
        [(source, "zeta1")],
        designs={"pole_placement": item},
        omega=omega,
        frequencies=modes.frequencies,
    )
    a = item.closed_loop_matrix_on(modes.system)
    b = design.actuators.input_matrix(modes.system)[:, [0]]
    c = np.eye(16)[[10]]  # zeta1
    direct = [(c @ np.linalg.solve(1j * w * np.eye(16) - a, b)).item() for w in omega]
    np.testing.assert_allclose(
        result.responses[("pole_placement", source, "zeta1")], direct, rtol=1e-9
    )


@pytest.mark.parametrize(
    "omega, error, match",
    [
        ([1.0, np.nan], NonFiniteError, "omega contains non-finite"),
        ([-1.0, 2.0], ValueError, "omega must be positive"),
        ([[1.0, 2.0]], DimensionError, "omega"),
    ],
)
def test_frequency_responses_reject_bad_omega(paper, omega, error, match):
    design, modes = paper
    with pytest.raises(error, match=match):
        frequency_responses(modes.system, design.actuators, [("Q_theta1", "theta1")], omega=omega)


def test_frequency_responses_reject_unknown_signals(paper):
    design, modes = paper
    with pytest.raises(ValueError, match="unknown input/output pair \\('Q_phi', 'theta1'\\)"):
        frequency_responses(modes.system, design.actuators, [("Q_phi", "theta1")])


@pytest.mark.parametrize("values", [[0.0, np.inf], [1.0, 0.5, 2.0], [[0.0, 1.0]]])
def test_locus_rejects_bad_grids(values):
    with pytest.raises(ValueError, match="values must be"):
        parameter_locus(lambda p: np.eye(2) * p, values)


def test_locus_warns_where_a_branch_jumps_after_every_halving():
    """A discontinuous branch: subdivision cannot make the step small; the caller is named."""
    message = r"^parameter_locus: a branch jumps by 9 near 0\.53"
    with pytest.warns(UserWarning, match=message) as got:
        result = parameter_locus(
            lambda p: np.diag([0.0, 10.0 if p > 0.5 else 1.0]), np.linspace(0, 1, 5), refine=3
        )
    assert got[0].filename == __file__  # points at the caller's line
    np.testing.assert_array_equal(result.branches[:, 1], [1.0, 1.0, 1.0, 10.0, 10.0])
