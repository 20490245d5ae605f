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
from .laws import ModalDamping, ObserverDesign, RelayControl, UnobservableError, design_observer
from .laws.realizability import realizability_residual, unrealizable_share
from .loops import ClosedLoop, closed_loop
from .plant import (
    CalibrationResult,
    DualSpinSpacecraft,
    GyroscopicSystem,
    ModalBasis,
    ModalResiduals,
    calibrate,
    modal_analysis,
)
from .simulation import SimulationResult, simulate

__version__ = "0.1.0"

__all__ = [
    "CalibrationError",
    "CalibrationResult",
    "ClosedLoop",
    "Design",
    "DesignFileError",
    "DimensionError",
    "DualSpinSpacecraft",
    "GyroscopicSystem",
    "ModalBasis",
    "ModalDamping",
    "ModalResiduals",
    "ObserverDesign",
    "NonFiniteError",
    "NotPositiveDefiniteError",
    "NotSymmetricError",
    "RelayControl",
    "SimulationResult",
    "SingularStiffnessError",
    "UnobservableError",
    "WorkbenchError",
    "calibrate",
    "closed_loop",
    "design_observer",
    "load_design",
    "modal_analysis",
    "realizability_residual",
    "simulate",
    "unrealizable_share",
]
