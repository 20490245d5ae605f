"""Modal laws, closed loops and the realizability of the modal forces."""

import control
import numpy as np
import pytest
from conftest import PAPER_DESIGN, random_gyroscopic, random_spd

from workbench import (
    DimensionError,
    GyroscopicSystem,
    ModalDamping,
    NonFiniteError,
    RelayControl,
    closed_loop,
    load_design,
    modal_analysis,
    realizability_residual,
    unrealizable_share,
)


@pytest.fixture(scope="module")
def paper():
    design = load_design(PAPER_DESIGN)
    return design, design.modes()


def test_modal_damping_values():
    assert ModalDamping(0.4).rates_for(3).tolist() == [0.4, 0.4, 0.4]
    assert ModalDamping([0.1, 0.0]).rates_for(2).tolist() == [0.1, 0.0]
    np.testing.assert_allclose(ModalDamping(0.4).damping_ratios([2.0, 4.0]), [0.1, 0.05])
    law, w = ModalDamping([0.1, 0.3]), np.arange(8.0).reshape(4, 2)
    np.testing.assert_array_equal(law.forces([1.0, 2.0], w), law.gain(2) @ w)  # Eq. (16)


@pytest.mark.parametrize(
    "make, error, message",
    [
        (lambda: ModalDamping(-0.1), ValueError, "rates must be nonnegative; got -0.1"),
        (
            lambda: ModalDamping([0.1, -0.2]),
            ValueError,
            r"rates must be nonnegative; got -0.2 \(mode 2\)",
        ),
        (lambda: ModalDamping(np.nan), NonFiniteError, "rates contains non-finite"),
        (lambda: ModalDamping(np.ones((2, 2))), DimensionError, "scalar or a 1-D array"),
        (lambda: ModalDamping("fast"), TypeError, "rates must be an array of real numbers"),
        (lambda: RelayControl(-1.0, 0.001), ValueError, "gains must be nonnegative"),
        (
            lambda: RelayControl(1.0, [0.001, -0.001]),
            ValueError,
            r"deadbands must be nonnegative; got -0.001 \(mode 2\)",
        ),
        (
            lambda: RelayControl([1.0, 2.0], [0.1, 0.1, 0.1]),
            DimensionError,
            "gains has 2 entries but deadbands 3",
        ),
        (lambda: RelayControl([1.0, np.inf], 0.1), NonFiniteError, "gains contains non-finite"),
    ],
)
def test_bad_law_parameters(make, error, message):
    with pytest.raises(error, match=message):
        make()


def test_wrong_number_of_modes_is_named(paper):
    _, modes = paper
    with pytest.raises(DimensionError, match="rates has 3 entries; the plant has 8 modes"):
        closed_loop(modes, ModalDamping([0.1, 0.2, 0.3]))
    with pytest.raises(DimensionError, match="gains has 2 entries; the plant has 8 modes"):
        closed_loop(modes, RelayControl([0.1, 0.2], 0.001))


def test_relay_levels_follow_eq19():
    law = RelayControl([2.0, 3.0], [0.1, 0.2])
    eta = np.array([[0.1, 0.11, -0.1, -0.11, 0.0], [0.2, 0.21, -0.2, -0.21, 0.0]])
    np.testing.assert_array_equal(law.relay_levels(eta, 2), [[0, -2, 0, 2, 0], [0, -3, 0, 3, 0]])
    forces = law.forces([4.0, 5.0], [9.0, 0.5, 9.0, -0.5])
    np.testing.assert_array_equal(forces, [0.0, -0.5, 0.0, 0.6])  # Z = u / w, Y = 0
    law = RelayControl.from_frequency_squared([0.002, 0.0], 0.001, [2.0, 3.0])
    np.testing.assert_allclose(law.gains_for(2), [0.008, 0.0])


def test_proportional_loop_poles_and_the_damped_frequency(paper):
    """Eq. (17): w_d = w sqrt(1 - zeta^2), not the printed w^2 sqrt(1 - zeta^2)."""
    _, modes = paper
    loop = closed_loop(modes, ModalDamping(0.4))
    assert isinstance(loop.system, control.StateSpace)
    poles = loop.system.poles()
    w = modes.frequencies
    zeta = 0.4 / (2 * w)
    expected = np.concatenate(
        [-zeta * w + 1j * w * np.sqrt(1 - zeta**2), -zeta * w - 1j * w * np.sqrt(1 - zeta**2)]
    )
    by_imag = lambda values: values[np.argsort(values.imag)]  # noqa: E731
    np.testing.assert_allclose(by_imag(poles), by_imag(expected), rtol=1e-12)
    misprinted = w**2 * np.sqrt(1 - zeta**2)
    assert np.min(np.abs(np.abs(poles.imag)[:, None] - misprinted[None, w > 1.1])) > 0.1


def test_coupled_and_modal_loops_agree(paper):
    _, modes = paper
    modal = closed_loop(modes, ModalDamping([0.4, 0.3, 0.2, 0.1, 0.0, 0.5, 0.6, 0.7]))
    coupled = closed_loop(
        modes, ModalDamping([0.4, 0.3, 0.2, 0.1, 0.0, 0.5, 0.6, 0.7]), plant="coupled"
    )
    by_imag = lambda values: values[np.argsort(values.imag)]  # noqa: E731
    np.testing.assert_allclose(
        by_imag(coupled.system.poles()), by_imag(modal.system.poles()), rtol=1e-9, atol=1e-12
    )
    assert coupled.system.state_labels[0] == "plant_theta1_dot"
    assert "theta2_dot" in modal.system.output_labels and "Z3" in coupled.system.output_labels


def test_relay_loop_is_nonlinear(paper):
    design, modes = paper
    loop = design.closed_loop("relay", modes=modes)
    assert isinstance(loop.system, control.InterconnectedSystem)
    assert not isinstance(loop.system, control.StateSpace)
    assert loop.name == "relay" and not loop.is_linear


def test_closed_loop_rejects_bad_arguments(paper):
    _, modes = paper
    with pytest.raises(TypeError, match="modes must be a ModalBasis"):
        closed_loop(np.eye(2), ModalDamping(0.1))
    with pytest.raises(TypeError, match="law must be a ModalDamping, a RelayControl or None"):
        closed_loop(modes, 0.4)
    with pytest.raises(ValueError, match="plant must be one of 'modal', 'coupled'; got 'x'"):
        closed_loop(modes, None, plant="x")


def test_realizability_by_its_definition(paper):
    """rho from U = M P Qhat directly, against the reduced formula."""
    _, modes = paper
    system = modes.system
    rng = np.random.default_rng(4)
    forces = np.zeros(16)
    forces[1::2] = rng.standard_normal(8)  # Y = 0, Z given
    u = system.M @ modes.P @ forces
    np.testing.assert_allclose(modes.P.T @ u, forces, atol=1e-14)
    lower = u[8:]
    expected = np.sqrt(
        lower @ np.linalg.solve(system.k, lower) / (u @ np.linalg.solve(system.M, u))
    )
    assert realizability_residual(modes, forces) == pytest.approx(expected, rel=1e-10)
    single = unrealizable_share(modes)
    for r in range(8):
        unit = np.zeros(16)
        unit[2 * r + 1] = 1.0
        assert realizability_residual(modes, unit) == pytest.approx(single[r], rel=1e-10, abs=1e-14)


def test_realizability_rejects_bad_forces(paper):
    _, modes = paper
    with pytest.raises(
        DimensionError, match=r"forces has shape \(15,\); expected \(16,\) or \(16, N\)"
    ):
        realizability_residual(modes, np.zeros(15))
    with pytest.raises(ValueError, match="forces contains non-finite"):
        realizability_residual(modes, np.full(16, np.nan))
    with pytest.raises(DimensionError, match="time has length 3; expected 4"):
        realizability_residual(modes, np.zeros((16, 4)), [0.0, 1.0, 2.0])
    with pytest.raises(ValueError, match="time is needed"):
        realizability_residual(modes, np.ones((16, 4)))


def test_nongyroscopic_modal_forces_are_realizable(rng):
    system = GyroscopicSystem(random_spd(rng, 5), np.zeros((5, 5)), random_spd(rng, 5))
    np.testing.assert_allclose(unrealizable_share(modal_analysis(system)), 0.0, atol=1e-15)


def test_paper_modal_forces_are_not_realizable(paper):
    _, modes = paper
    share = unrealizable_share(modes)
    assert share.max() > 0.5  # modes 3-5 mix nutation and panels strongly
    assert share[[1, 5]].max() < 1e-12  # the decoupled in-plane modes zeta2, zeta5


def test_realizable_phase_minimizes_the_unrealizable_share(rng):
    system = GyroscopicSystem(*random_gyroscopic(rng, 6))
    best = modal_analysis(system, phase="realizable")
    other = modal_analysis(system, phase="largest")
    p = best.P
    for angle in np.linspace(0.05, np.pi, 12):
        rotated = -np.sin(angle) * p[6:, 0::2] + np.cos(angle) * p[6:, 1::2]
        share = np.sqrt(np.einsum("ij,ij->j", rotated, system.k @ rotated))
        assert np.all(share >= unrealizable_share(best) * (1 - 1e-12) - 1e-15)
    assert np.all(unrealizable_share(other) >= unrealizable_share(best) - 1e-12)
    np.testing.assert_allclose(other.frequencies, best.frequencies, rtol=0, atol=0)
    # the two bases differ by a rotation of each pair only
    rotation = best.P.T @ system.M @ other.P
    for r in range(6):
        block = rotation[2 * r : 2 * r + 2, 2 * r : 2 * r + 2]
        np.testing.assert_allclose(block @ block.T, np.eye(2), atol=1e-10)
        assert block[0, 0] == pytest.approx(block[1, 1], abs=1e-10)
    off = rotation.copy()
    for r in range(6):
        off[2 * r : 2 * r + 2, 2 * r : 2 * r + 2] = 0
    assert np.abs(off).max() < 1e-10
