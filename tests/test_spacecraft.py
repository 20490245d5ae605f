"""The paper's dual-spin spacecraft: Table 1, the eight frequencies, Eq. (67)."""

import numpy as np
import pytest

from workbench import DualSpinSpacecraft, modal_analysis
from workbench.plant import paper_1979

# Sec. VII: the spacecraft natural frequencies printed in the paper [rad/s].
PAPER_FREQUENCIES = [1.66942, 3.31079, 4.02791, 5.91252, 8.52519, 14.38875, 15.20954, 19.58347]

# Table 1, upper triangle of m (1-based row, column; every other entry 0).
PAPER_TABLE_1 = {
    (1, 1): 2500.0,
    (1, 5): 5.290291,
    (1, 8): -0.634023,
    (2, 2): 8000.0,
    (2, 3): -54.714107,
    (2, 6): 1.313164,
    (3, 3): 0.497918,
    (4, 4): 0.182460,
    (5, 5): 0.064995,
    (6, 6): 0.009814,
    (7, 7): 0.009660,
    (8, 8): 0.005443,
}


@pytest.fixture(scope="module")
def craft():
    return DualSpinSpacecraft.paper_1979()


def test_table_1_to_its_printed_six_decimals(craft):
    m = craft.system().m
    for row in range(8):
        for column in range(row, 8):
            printed = PAPER_TABLE_1.get((row + 1, column + 1), 0.0)
            if (row + 1, column + 1) == (4, 7):
                continue  # printed as 0.000000000088 with an illegible sign
            assert round(m[row, column], 6) == pytest.approx(printed, abs=1e-12), (
                row + 1,
                column + 1,
            )
    assert abs(m[3, 6]) == pytest.approx(8.8e-11, rel=1e-12)
    np.testing.assert_array_equal(m, m.T)


def test_the_eight_printed_frequencies_to_their_precision(craft):
    frequencies = modal_analysis(craft.system()).frequencies
    np.testing.assert_allclose(frequencies, PAPER_FREQUENCIES, rtol=1e-5)
    # in fact to about a unit in the printed sixth figure
    assert np.max(np.abs(frequencies / PAPER_FREQUENCIES - 1)) < 2e-6


def test_eq67_gyroscopic_and_stiffness_matrices(craft):
    system = craft.system()
    omega = craft.spin_rate
    expected_g = np.zeros((8, 8))
    expected_g[0, 1], expected_g[1, 0] = omega * (2000 - 800), -omega * (2000 - 800)
    np.testing.assert_array_equal(system.g, expected_g)
    np.testing.assert_allclose(np.diag(system.k)[:2], omega**2 * 1600, rtol=1e-15)
    # stiffness normalization: m_i Lambda_i^2 = 2, so k_zeta_zeta = 2 I
    np.testing.assert_allclose(system.k[2:, 2:], 2 * np.eye(6), rtol=1e-14)
    assert system.coordinates == ("theta1", "theta2", *(f"zeta{i}" for i in range(1, 7)))


def test_refined_panel_frequencies_round_to_both_prints():
    frequencies = paper_1979.reconciled_frequencies()
    printed = np.array(paper_1979.PRINTED_APPENDAGE_FREQUENCIES)
    np.testing.assert_array_equal(np.round(frequencies, 5), printed)
    masses = 2.0 / frequencies**2
    for index, entry in {0: (3, 3), 2: (5, 5), 3: (6, 6), 5: (8, 8)}.items():
        assert round(masses[index], 6) == pytest.approx(PAPER_TABLE_1[entry], abs=1e-12)
    # the printed Lambda_1 and Lambda_3 alone would not reproduce Table 1
    assert round(2.0 / printed[0] ** 2, 6) != PAPER_TABLE_1[(3, 3)]
    assert round(2.0 / printed[2] ** 2, 6) != PAPER_TABLE_1[(5, 5)]


def test_in_plane_modes_are_decoupled_from_nutation(craft):
    """zeta2 alone: w2 = sqrt(2 / m44), the paper's second frequency."""
    m = craft.system().m
    assert np.sqrt(2.0 / m[3, 3]) == pytest.approx(PAPER_FREQUENCIES[1], rel=2e-6)


def test_replace_returns_a_new_spacecraft(craft):
    faster = craft.replace(spin_rate=10.0)
    assert faster.spin_rate == 10.0 and craft.spin_rate == paper_1979.SPIN_RATE
    with pytest.raises(TypeError, match="unknown parameter"):
        craft.replace(spin=1.0)


@pytest.mark.parametrize(
    "changes, error, message",
    [
        ({"spin_rate": 0.0}, ValueError, "spin_rate must be nonzero"),
        ({"spin_rate": "fast"}, TypeError, "spin_rate must be a real number"),
        (
            {"rotor_axial_inertia": 300.0},
            ValueError,
            r"rotor_axial_inertia \(C_R = 300\) must exceed",
        ),
        (
            {"rotor_transverse_inertia": -1.0},
            ValueError,
            "rotor_transverse_inertia must be positive",
        ),
        ({"inertia": (1.0, 2.0)}, ValueError, "inertia has length 2; expected 3"),
        ({"inertia": (1.0, -2.0, 3.0)}, ValueError, r"inertia \(B\) must be positive"),
        (
            {"appendage_frequencies": np.zeros(6)},
            ValueError,
            "appendage_frequencies must be positive",
        ),
        ({"modal_masses": np.ones(5)}, ValueError, "modal_masses has length 5; expected 6"),
        ({"a": [1.0, 0, 3.0, 0, 0, 0]}, ValueError, "a3 must be 0"),
        ({"b": [1.0, 0, 0, 0, 0, 0]}, ValueError, "b1 must be 0"),
        ({"appendage_frequencies": [1, 2, np.nan, 4, 5, 6]}, ValueError, "non-finite"),
    ],
)
def test_bad_parameters_are_rejected(craft, changes, error, message):
    with pytest.raises(error, match=message):
        craft.replace(**changes)


def test_arrays_are_read_only(craft):
    for name in ("appendage_frequencies", "modal_masses", "a", "b"):
        assert not getattr(craft, name).flags.writeable
