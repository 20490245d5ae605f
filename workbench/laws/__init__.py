"""Control laws: modal laws of Sec. III, the observer of Sec. IV, coupled comparators."""

from importlib import import_module as _import_module
from typing import TYPE_CHECKING
from typing import Any as _Any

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


def __getattr__(name: str) -> _Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'workbench.laws' has no attribute {name!r}")
    value = getattr(_import_module(_EXPORTS[name], __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
