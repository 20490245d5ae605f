"""Plants: the gyroscopic system, its modal analysis, the dual-spin spacecraft."""

from .actuators import Actuators
from .calibration import CalibrationResult, calibrate
from .gyroscopic import GyroscopicSystem
from .modal import ModalBasis, ModalResiduals, modal_analysis
from .spacecraft import DualSpinSpacecraft

__all__ = [
    "Actuators",
    "CalibrationResult",
    "DualSpinSpacecraft",
    "GyroscopicSystem",
    "ModalBasis",
    "ModalResiduals",
    "calibrate",
    "modal_analysis",
]
