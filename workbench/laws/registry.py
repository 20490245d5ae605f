"""The modal laws by kind: what the design files, the comparison, the report
and the studies know.

Adding a law is one class (a `ModalLaw`) and one entry here: the design-file
reader takes its `ModalLaw.design_keys`, the comparison realizes it through
the actuators as ``modal_<name>`` (and ``modal_<name>_observer``), the
simulation and the report go through its declared members.
"""

from __future__ import annotations

from .imsc import OptimalModalControl
from .modal import ModalDamping, ModalLaw, RelayControl

__all__ = ["LAWS", "law_class"]

#: Law kind (``[laws.<name>] kind``) to its class, in the comparison's order.
LAWS: dict[str, type[ModalLaw]] = {
    law.kind: law for law in (ModalDamping, RelayControl, OptimalModalControl)
}


def law_class(kind: str) -> type[ModalLaw]:
    """The law class of a design-file kind.

    Parameters
    ----------
    kind : str
        ``"modal_damping"``, ``"relay"``, ``"imsc"``, ...

    Returns
    -------
    type
        A `ModalLaw` subclass.

    Raises
    ------
    KeyError
        If no law has this kind.
    """
    return LAWS[kind]
