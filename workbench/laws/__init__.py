"""Control laws: modal laws of Sec. III, the observer of Sec. IV, coupled comparators."""

from ..errors import UncontrollableError, UnobservableError
from .actuated import ActuatedDesign, Trajectory, actuated_loop
from .coupled import (
    CoupledObserverDesign,
    ObserverBasedDesign,
    StateFeedbackDesign,
    design_coupled_observer,
    design_lqr,
    design_pole_placement,
    quadratic_cost,
)
from .gains import place
from .modal import ModalDamping, RelayControl
from .observer import ObserverDesign, design_observer, sensor_matrix
from .realization import ModalRealization, realization_table, realize
from .structure import uncontrollable_modes, unobservable_modes

__all__ = [
    "ActuatedDesign",
    "Trajectory",
    "CoupledObserverDesign",
    "ModalDamping",
    "ModalRealization",
    "ObserverBasedDesign",
    "ObserverDesign",
    "RelayControl",
    "StateFeedbackDesign",
    "UncontrollableError",
    "UnobservableError",
    "actuated_loop",
    "design_coupled_observer",
    "design_lqr",
    "design_observer",
    "design_pole_placement",
    "place",
    "quadratic_cost",
    "realization_table",
    "realize",
    "sensor_matrix",
    "uncontrollable_modes",
    "unobservable_modes",
]
