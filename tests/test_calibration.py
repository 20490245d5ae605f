"""calibrate: recovers known parameters, refits the paper, rejects ill-posed fits."""

from dataclasses import dataclass, replace

import numpy as np
import pytest
from conftest import PAPER_DESIGN

from workbench import (
    CalibrationError,
    DualSpinSpacecraft,
    GyroscopicSystem,
    calibrate,
    load_design,
    modal_analysis,
)
from workbench.plant import paper_1979


@dataclass(frozen=True)
class Oscillators:
    """Two uncoupled oscillators; `mass` and `stiffness` (of the first)
    enter only as their ratio, `second` is the second's stiffness."""

    stiffness: float = 4.0
    mass: float = 1.0
    second: float = 9.0

    def replace(self, **changes):
        return replace(self, **changes)

    def system(self):
        return GyroscopicSystem(
            np.diag([self.mass, 1.0]), np.zeros((2, 2)), np.diag([self.stiffness, self.second])
        )


def test_recovers_a_known_spin_rate_from_far_away():
    truth = DualSpinSpacecraft.paper_1979().replace(spin_rate=3.7)
    targets = modal_analysis(truth.system()).frequencies
    fit = calibrate(
        truth.replace(spin_rate=15.0), targets, "spin_rate", bounds={"spin_rate": (0.5, 20.0)}
    )
    assert fit.parameters["spin_rate"] == pytest.approx(3.7, rel=1e-10)
    assert fit.max_relative_residual < 1e-12
    assert fit.model.spin_rate == fit.parameters["spin_rate"]


def test_fits_two_parameters_jointly():
    truth = Oscillators(stiffness=2.5, second=7.0)
    targets = modal_analysis(truth.system()).frequencies
    fit = calibrate(Oscillators(), targets, ["stiffness", "second"])
    assert fit.parameters["stiffness"] == pytest.approx(2.5, rel=1e-10)
    assert fit.parameters["second"] == pytest.approx(7.0, rel=1e-10)


def test_paper_spin_rate_is_the_recorded_fit():
    """The spin rate in the design file and in paper_1979 is what the fit gives."""
    design = load_design(PAPER_DESIGN)
    fit = design.calibrate()
    assert fit.parameters["spin_rate"] == pytest.approx(design.spin_rate, rel=1e-9)
    assert design.spin_rate == paper_1979.SPIN_RATE
    assert fit.max_relative_residual < 1e-5
    # from a start far from the answer too
    far = calibrate(
        design.plant.replace(spin_rate=1.0),
        design.calibration.targets,
        "spin_rate",
        bounds=design.calibration.bounds,
    )
    assert far.parameters["spin_rate"] == pytest.approx(design.spin_rate, rel=1e-9)
    table = fit.to_pandas()
    assert list(table.columns) == ["target [rad/s]", "model [rad/s]", "relative residual"]


def test_more_parameters_than_targets_is_ill_posed():
    with pytest.raises(CalibrationError, match="2 parameters .* cannot be fitted to 1 target"):
        calibrate(Oscillators(), [2.0], ["stiffness", "second"])


def test_parameters_that_enter_only_together_are_not_identifiable():
    targets = modal_analysis(Oscillators(stiffness=3.0).system()).frequencies
    with pytest.raises(CalibrationError, match="do not determine stiffness, mass separately"):
        calibrate(Oscillators(), targets, ["stiffness", "mass"])


def test_bad_arguments():
    with pytest.raises(TypeError, match="'nothing' is not a scalar attribute"):
        calibrate(Oscillators(), [2.0, 3.0], "nothing")
    with pytest.raises(ValueError, match="positive and ascending"):
        calibrate(Oscillators(), [3.0, 2.0], "stiffness")
    with pytest.raises(ValueError, match="bounds name parameters not being fitted: mass"):
        calibrate(Oscillators(), [2.0, 3.0], "stiffness", bounds={"mass": (1, 2)})
    with pytest.raises(CalibrationError, match="parameters is empty"):
        calibrate(Oscillators(), [2.0, 3.0], [])
