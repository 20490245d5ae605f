"""workbench: modal control of gyroscopic flexible structures.

A control-design workbench built on python-control for the modal control
of spinning flexible spacecraft, after "Observer Modal Control of
Dual-Spin Flexible Spacecraft" (Meirovitch et al., 1979).
"""

from .designs import Design, load_design
from .errors import (
    CalibrationError,
    DesignFileError,
    DimensionError,
    NonFiniteError,
    NotPositiveDefiniteError,
    NotSymmetricError,
    SingularStiffnessError,
    WorkbenchError,
)
from .plant import (
    CalibrationResult,
    DualSpinSpacecraft,
    GyroscopicSystem,
    ModalBasis,
    ModalResiduals,
    calibrate,
    modal_analysis,
)

__version__ = "0.1.0"

__all__ = [
    "CalibrationError",
    "CalibrationResult",
    "Design",
    "DesignFileError",
    "DimensionError",
    "DualSpinSpacecraft",
    "GyroscopicSystem",
    "ModalBasis",
    "ModalResiduals",
    "NonFiniteError",
    "NotPositiveDefiniteError",
    "NotSymmetricError",
    "SingularStiffnessError",
    "WorkbenchError",
    "calibrate",
    "load_design",
    "modal_analysis",
]
