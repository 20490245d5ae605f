"""Control laws: modal laws of Sec. III, the observer of Sec. IV, coupled comparators."""

from typing import TYPE_CHECKING

from ..lazy import lazy_exports

if TYPE_CHECKING:  # the names as the type checker sees them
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

#: Public name -> the module that defines it (imported on first use, PEP 562:
#: the laws that need python-control import it only when asked for).
_EXPORTS = {
    "UncontrollableError": "..errors",
    "UnobservableError": "..errors",
    "ActuatedDesign": ".actuated",
    "Trajectory": ".actuated",
    "actuated_loop": ".actuated",
    "CoupledObserverDesign": ".coupled",
    "ObserverBasedDesign": ".coupled",
    "StateFeedbackDesign": ".coupled",
    "design_coupled_observer": ".coupled",
    "design_lqr": ".coupled",
    "design_pole_placement": ".coupled",
    "quadratic_cost": ".coupled",
    "place": ".gains",
    "ModalDamping": ".modal",
    "RelayControl": ".modal",
    "ObserverDesign": ".observer",
    "design_observer": ".observer",
    "sensor_matrix": ".observer",
    "ModalRealization": ".realization",
    "realization_table": ".realization",
    "realize": ".realization",
    "uncontrollable_modes": ".structure",
    "unobservable_modes": ".structure",
}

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

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
