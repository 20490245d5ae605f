"""Control laws in modal coordinates, Sec. III."""

from .modal import ModalDamping, RelayControl
from .observer import ObserverDesign, UnobservableError, design_observer, sensor_matrix

__all__ = [
    "ModalDamping",
    "ObserverDesign",
    "RelayControl",
    "UnobservableError",
    "design_observer",
    "sensor_matrix",
]
