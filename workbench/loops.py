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

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .checks import as_vector, described
from .display import clip, fmt, html_table, one_line, short_names
from .errors import ArgumentError, ArgumentTypeError
from .laws.modal import ModalLaw, modal_force_names, static_gain
from .plant import ModalBasis
from .types import ArrayLike, FloatArray

if TYPE_CHECKING:  # python-control and the observer are imported where a loop is built
    import control

    from .laws.observer import ObserverDesign

__all__ = ["ClosedLoop", "closed_loop"]

PLANTS = ("modal", "coupled")


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """A plant closed by a modal law (returned by `closed_loop`).

    Attributes
    ----------
    modes : ModalBasis
        The plant's modal analysis.
    law : ModalLaw or None
        None for the uncontrolled plant.
    plant : {'modal', 'coupled'}
        The plant's coordinates: the modal state ``w`` or the physical
        state ``x``.
    system : control.InputOutputSystem
        The interconnection: a `control.LinearICSystem` (a StateSpace) for
        linear laws, a nonlinear `control.InterconnectedSystem` for the
        relay.
    observer : ObserverDesign or None
        The observer the law acts through, if any; its state ``w_hat``
        follows the plant's in the loop state.
    dt : float or None
        Sampling interval of a sampled-data loop (None: continuous).
    """

    modes: ModalBasis
    law: ModalLaw | None
    plant: str
    system: control.InterconnectedSystem
    observer: ObserverDesign | None = None
    dt: float | None = None

    @property
    def name(self) -> str:
        """``"uncontrolled"``, ``"proportional"`` or ``"relay"``."""
        return "uncontrolled" if self.law is None else self.law.name

    @property
    def is_linear(self) -> bool:
        """True unless the law is nonlinear (the relay)."""
        return self.law is None or self.law.is_linear

    def initial_state(self, x0: ArrayLike, estimate: ArrayLike | None = None) -> FloatArray:
        """The loop's state vector for the physical initial state `x0`.

        With an observer, `estimate` is its initial ``w_hat`` (default 0).

        Parameters
        ----------
        x0 : array_like, shape (2n,)
            The physical initial state ``[q'(0); q(0)]``.
        estimate : array_like, shape (2n,), optional
            The observer's initial estimate ``w_hat`` (default 0).

        Returns
        -------
        ndarray
            ``w`` (modal plant) or ``x`` (coupled plant), then ``w_hat``
            with an observer.
        """
        physical: FloatArray = as_vector(x0, "x0", length=2 * self.modes.n)
        state = self.modes.to_modal(physical) if self.plant == "modal" else physical
        if self.observer is None:
            return state
        guess: FloatArray = (
            np.zeros(2 * self.modes.n)
            if estimate is None
            else as_vector(estimate, "estimate", length=2 * self.modes.n)
        )
        return np.concatenate([state, guess])

    def __repr__(self) -> str:
        parts = [f"{self.name}, plant={self.plant!r}, n={self.modes.n}"]
        if self.observer is not None:
            parts[0] += f", observer of {len(self.observer.sensors)} sensors"
        if self.dt is not None:
            parts[0] += f", dt={fmt(self.dt)} s"
        return one_line("ClosedLoop", parts)

    def _repr_html_(self) -> str:
        system = self.system
        observer = self.observer
        rows = [
            ("law", "uncontrolled" if self.law is None else clip(repr(self.law), 80)),
            ("plant", self.plant),
            ("n", self.modes.n),
            (
                "observer",
                "none"
                if observer is None
                else f"{len(observer.sensors)} sensors: {short_names(observer.sensors, limit=10)}",
            ),
            ("sampling", "continuous" if self.dt is None else f"dt {fmt(self.dt)} s"),
            (
                "system",
                f"{clip(system.name, 40)}: {system.nstates} states, {system.ninputs} inputs, "
                f"{system.noutputs} outputs",
            ),
        ]
        return html_table(rows, caption=f"ClosedLoop {self.name}")


def _modal_plant(modes: ModalBasis, dt: float | None = None) -> control.StateSpace:
    """``w' = A w + [Y; Z]`` with outputs ``w`` and ``x = P w``.

    With `dt`, python-control's zero-order-hold sampling of it (exact under
    forces held over each step).
    """
    import control

    n = modes.n
    names = {
        "states": list(modes.state_names),
        "inputs": list(modal_force_names(n)),
        "outputs": list(modes.state_names) + list(modes.system.state_names),
        "name": "plant",
    }
    plant = control.ss(
        modes.A,
        np.eye(2 * n),
        np.vstack([np.eye(2 * n), modes.P]),
        np.zeros((4 * n, 2 * n)),
        **names,
    )
    return plant if dt is None else control.c2d(plant, dt, method="zoh", **names)


def _coupled_plant(modes: ModalBasis) -> list[control.StateSpace]:
    """The physical plant and the map from modal forces to its input.

    Conservative: `GyroscopicSystem.to_statespace` with Eq. (14)'s ``U``,
    driven by ``U = M P [Y; Z]``; general: ``x' = A x + u`` with
    ``u = V f`` (``W^T V = I``: the modal forces ``f`` exactly).
    """
    import control

    system = modes.system
    forces = modal_force_names(modes.n)
    if modes.is_conservative:
        big_m_p = system.M @ modes.P
        actuator = static_gain(big_m_p, forces, system.generalized_input_names, "actuator")
        return [system.to_statespace(inputs="U"), actuator]
    a = system.state_matrices()[0]
    size = 2 * system.n
    states = list(system.state_names)
    physical = control.ss(
        a,
        np.eye(size),
        np.eye(size),
        np.zeros((size, size)),
        states=states,
        inputs=list(system.generalized_input_names),
        outputs=states,
        name="plant",
    )
    return [physical, static_gain(modes.P, forces, system.generalized_input_names, "actuator")]


def _rate_sensors(modes: ModalBasis, observer: ObserverDesign, plant: str) -> control.StateSpace:
    """``z' = C w'`` of Eq. (23), from the plant's state and input.

    Modal plant: ``C (A w + [Y; Z])``; coupled: ``w' = P^T M x'`` with
    ``x' = -M^{-1} G x + M^{-1} U``, so ``C P^T (-G x + U)``. This is the
    paper's measurement; velocity sensors read ``[I | 0] x`` instead, which
    equals it only while the modal forces are realizable (docs/observer.md).
    """
    c, system = observer.C, modes.system
    if plant == "modal":
        gain = np.hstack([c @ modes.A, c])
        inputs = [*modes.state_names, *modal_force_names(modes.n)]
    elif modes.is_conservative:
        gain = np.hstack([-(c @ modes.P.T @ system.G), c @ modes.P.T])
        inputs = [*system.state_names, *system.generalized_input_names]
    else:  # w' = W^T x' = W^T (A x + u), u the state's input
        to_modal = c @ modes.to_modal_matrix
        gain = np.hstack([to_modal @ system.state_matrices()[0], to_modal])
        inputs = [*system.state_names, *system.generalized_input_names]
    return static_gain(gain, inputs, observer.rate_names, "rate_sensors")


def _check_loop(
    modes: ModalBasis,
    law: ModalLaw | None,
    plant: str,
    observer: ObserverDesign | None,
    dt: float | None,
) -> None:
    """Refuse the arguments of `closed_loop` that do not make a loop."""
    from .laws.observer import ObserverDesign

    if not isinstance(modes, ModalBasis):
        raise ArgumentTypeError(f"modes must be a ModalBasis; got {type(modes).__name__}")
    if law is not None and not isinstance(law, ModalLaw):
        raise ArgumentTypeError(
            "law must be a ModalDamping, a RelayControl or None (any ModalLaw of "
            f"workbench.laws.registry); got {type(law).__name__}"
        )
    if plant not in PLANTS:
        raise ArgumentError(
            f"plant must be one of {', '.join(map(repr, PLANTS))}; got {described(plant)}"
        )
    if observer is not None and not isinstance(observer, ObserverDesign):
        raise ArgumentTypeError(
            f"observer must be an ObserverDesign; got {type(observer).__name__}"
        )
    if observer is not None and observer.modes is not modes:
        raise ArgumentError("observer was designed for another ModalBasis than modes")
    if dt is not None:
        if observer is None or plant != "modal":
            raise ArgumentError(
                "dt makes a sampled-data loop: it needs an observer and plant='modal'"
            )
        if not np.isfinite(dt) or dt <= 0:
            raise ArgumentError(f"dt must be a positive sampling interval [s]; got {dt!r}")


def closed_loop(
    modes: ModalBasis,
    law: ModalLaw | None,
    *,
    plant: str = "modal",
    observer: ObserverDesign | None = None,
    dt: float | None = None,
) -> ClosedLoop:
    """Close `law` around the plant of `modes` with `control.interconnect`.

    Parameters
    ----------
    modes : ModalBasis
        The plant's modal analysis.
    law : ModalLaw or None
        The modal law; None gives the uncontrolled plant.
    plant : {'modal', 'coupled'}
        ``'modal'``: the decoupled plant of Eq. (12), state ``w``;
        ``'coupled'``: `GyroscopicSystem.to_statespace` with the
        generalized input U, state ``x``, the law seeing ``w = P^T M x``
        and acting through ``U = M P [Y; Z]``.
    observer : ObserverDesign, optional
        Close the law through this continuous observer (Sec. VII.D): the
        measured rates ``z' = C w'`` (Eq. 23) and the modal forces drive it
        (Eq. 24), and the law acts on its estimate ``xi<r>_hat, eta<r>_hat``.
    dt : float, optional
        With an observer: the sampling interval [s] of a sampled-data loop
        (Sec. VII.C-D, ``Delta T``). The observer is its exact
        zero-order-hold discretization, the measured rates and the law's
        forces are sampled and held, and the (modal) plant is sampled
        exactly under the held forces, so the discrete loop is exact at the
        sampling instants.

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
    import control

    _check_loop(modes, law, plant, observer, dt)
    n, system = modes.n, modes.system
    forces = modal_force_names(n)
    suffix = "" if observer is None else "_hat"
    if law is None:
        law_system = static_gain(
            np.zeros((2 * n, 2 * n)), [f"{s}{suffix}" for s in modes.state_names], forces, "law"
        )
    else:
        law_system = law.to_system(modes.frequencies, suffix=suffix, blocks=modes.blocks)
    if plant == "modal":
        blocks = [_modal_plant(modes, dt), law_system]
    else:
        blocks = [
            *_coupled_plant(modes),
            static_gain(modes.to_modal_matrix, system.state_names, modes.state_names, "sensor"),
            law_system,
        ]
    outputs = [*modes.state_names, *system.state_names, *forces]
    if observer is not None:
        blocks.append(_rate_sensors(modes, observer, plant))
        blocks.append(observer.to_statespace(dt=dt))
        outputs += [f"{s}_hat" for s in modes.state_names]
        outputs += [f"{s}_hat" for s in system.state_names]
    interconnection = control.interconnect(
        blocks, inplist=[], outlist=outputs, outputs=outputs, name=f"{law_system.name}_loop"
    )
    return ClosedLoop(
        modes=modes, law=law, plant=plant, system=interconnection, observer=observer, dt=dt
    )
