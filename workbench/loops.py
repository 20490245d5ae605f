"""Closed loops of a plant and a modal law, built with `control.interconnect`.

The signals are named, and `control.interconnect` connects them by name:

- the plant's modal state ``xi1, eta1, ...`` (measured, or computed from
  the physical state by ``w = P^T M x``, Eq. 13) goes into the law;
- the law's modal forces ``Y1, Z1, ...`` go into the plant, directly
  (modal plant, Eq. 12 with ``P^T U = [Y; Z]``) or through the 2n
  generalized input ``U = M P [Y; Z]`` of Eq. (14) (coupled plant).

Every loop offers the outputs ``w`` (``xi<r>, eta<r>``), ``x``
(``<q>_dot, <q>``) and the modal forces.
"""

from dataclasses import dataclass

import control
import numpy as np

from ._checks import as_vector
from .laws import ModalDamping, RelayControl
from .laws.modal import modal_force_names
from .plant import ModalBasis

__all__ = ["ClosedLoop", "closed_loop"]

PLANTS = ("modal", "coupled")


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """A plant closed by a modal law (returned by `closed_loop`).

    Attributes
    ----------
    modes : ModalBasis
    law : ModalDamping or RelayControl or None
        None for the uncontrolled plant.
    plant : {'modal', 'coupled'}
        The plant's coordinates: the modal state ``w`` or the physical
        state ``x``.
    system : control.InputOutputSystem
        The interconnection: a `control.LinearICSystem` (a StateSpace) for
        linear laws, a nonlinear `control.InterconnectedSystem` for the
        relay.
    """

    modes: ModalBasis
    law: object
    plant: str
    system: object

    @property
    def name(self):
        """``"uncontrolled"``, ``"proportional"`` or ``"relay"``."""
        return "uncontrolled" if self.law is None else self.law.name

    @property
    def is_linear(self):
        return not isinstance(self.law, RelayControl)

    def initial_state(self, x0):
        """The loop's state vector for the physical initial state `x0`."""
        x0 = as_vector(x0, "x0", length=2 * self.modes.n)
        return self.modes.to_modal(x0) if self.plant == "modal" else x0

    def __repr__(self):
        return f"ClosedLoop({self.name}, plant={self.plant!r}, n={self.modes.n})"


def _modal_plant(modes):
    """``w' = A w + [Y; Z]`` with outputs ``w`` and ``x = P w``."""
    n = modes.n
    return control.ss(
        modes.A,
        np.eye(2 * n),
        np.vstack([np.eye(2 * n), modes.P]),
        np.zeros((4 * n, 2 * n)),
        states=list(modes.state_names),
        inputs=list(modal_force_names(n)),
        outputs=list(modes.state_names) + list(modes.system.state_names),
        name="plant",
    )


def _static(gain, inputs, outputs, name):
    return control.ss([], [], [], gain, inputs=list(inputs), outputs=list(outputs), name=name)


def closed_loop(modes, law, *, plant="modal"):
    """Close `law` around the plant of `modes` with `control.interconnect`.

    Parameters
    ----------
    modes : ModalBasis
        The plant's modal analysis.
    law : ModalDamping, RelayControl or None
        The modal law; None gives the uncontrolled plant.
    plant : {'modal', 'coupled'}
        ``'modal'``: the decoupled plant of Eq. (12), state ``w``;
        ``'coupled'``: `GyroscopicSystem.to_statespace` with the
        generalized input U, state ``x``, the law seeing ``w = P^T M x``
        and acting through ``U = M P [Y; Z]``.

    Returns
    -------
    ClosedLoop

    Examples
    --------
    >>> from workbench import DualSpinSpacecraft, ModalDamping, closed_loop, modal_analysis
    >>> modes = modal_analysis(DualSpinSpacecraft.paper_1979().system())
    >>> loop = closed_loop(modes, ModalDamping(0.4))
    >>> bool(max(loop.system.poles().real) < -0.19)
    True
    """
    if not isinstance(modes, ModalBasis):
        raise TypeError(f"modes must be a ModalBasis; got {type(modes).__name__}")
    if law is not None and not isinstance(law, (ModalDamping, RelayControl)):
        raise TypeError(
            f"law must be a ModalDamping, a RelayControl or None; got {type(law).__name__}"
        )
    if plant not in PLANTS:
        raise ValueError(f"plant must be one of {', '.join(map(repr, PLANTS))}; got {plant!r}")
    n, system = modes.n, modes.system
    forces = modal_force_names(n)
    if law is None:
        law_system = _static(np.zeros((2 * n, 2 * n)), modes.state_names, forces, "law")
    elif isinstance(law, ModalDamping):
        law_system = law.to_system(n)
    else:
        law_system = law.to_system(modes.frequencies)
    if plant == "modal":
        blocks = [_modal_plant(modes), law_system]
    else:
        big_m_p = system.M @ modes.P
        blocks = [
            system.to_statespace(inputs="U"),
            _static(big_m_p.T, system.state_names, modes.state_names, "sensor"),
            law_system,
            _static(big_m_p, forces, system.generalized_input_names, "actuator"),
        ]
    outputs = [*modes.state_names, *system.state_names, *forces]
    interconnection = control.interconnect(
        blocks, inplist=[], outlist=outputs, outputs=outputs, name=f"{law_system.name}_loop"
    )
    return ClosedLoop(modes=modes, law=law, plant=plant, system=interconnection)
