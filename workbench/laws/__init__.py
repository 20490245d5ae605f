"""Control laws in modal coordinates, Sec. III."""

from .modal import ModalDamping, RelayControl

__all__ = ["ModalDamping", "RelayControl"]
