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
from .laws import (
    CoupledObserverDesign,
    ModalDamping,
    ModalRealization,
    ObserverBasedDesign,
    ObserverDesign,
    RelayControl,
    StateFeedbackDesign,
    UncontrollableError,
    UnobservableError,
    design_coupled_observer,
    design_lqr,
    design_observer,
    design_pole_placement,
    realization_table,
    realize,
)
from .laws.realizability import realizability_residual, unrealizable_share
from .loops import ClosedLoop, closed_loop
from .plant import (
    Actuators,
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
    "Actuators",
    "CalibrationError",
    "CalibrationResult",
    "ClosedLoop",
    "CoupledObserverDesign",
    "Design",
    "DesignFileError",
    "DimensionError",
    "DualSpinSpacecraft",
    "GyroscopicSystem",
    "ModalBasis",
    "ModalDamping",
    "ModalRealization",
    "ModalResiduals",
    "NonFiniteError",
    "NotPositiveDefiniteError",
    "NotSymmetricError",
    "ObserverBasedDesign",
    "ObserverDesign",
    "RelayControl",
    "SimulationResult",
    "SingularStiffnessError",
    "StateFeedbackDesign",
    "UncontrollableError",
    "UnobservableError",
    "WorkbenchError",
    "calibrate",
    "closed_loop",
    "design_coupled_observer",
    "design_lqr",
    "design_observer",
    "design_pole_placement",
    "load_design",
    "modal_analysis",
    "realizability_residual",
    "realization_table",
    "realize",
    "simulate",
    "unrealizable_share",
]
