r"""What a design through physical actuators is: the interface every design
of the comparison declares, its closed loop, and its run from an initial state.

Every design -- a modal law realized through the actuators
(`ModalRealization`), full-state feedback (`StateFeedbackDesign`: LQR, pole
placement), feedback through a coupled observer (`ObserverBasedDesign`) --
is an `ActuatedDesign`:

- ``name``, ``kind`` (``"modal"`` or ``"coupled"``), ``system``,
  ``actuators``, ``is_linear``, ``uses_observer``, ``design_time``;
- ``controller``: a python-control system from the plant's signals to the
  actuator forces;
- ``closed_loop_on(system)``, ``closed_loop``, ``closed_loop_matrix_on``;
- ``poles`` and ``pole_table()`` (linear designs);
- ``respond(x0, timepts, sample_time, band)``: a `Trajectory`, the run on
  the output times with its metrics computed on the solution itself
  (`workbench.numerics.metrics`);
- ``law`` (the modal law of a modal design, None for the coupled ones) and
  ``describe()``, one sentence for the report.

Callers dispatch on these members, never on names or classes.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import control
import numpy as np
import pandas as pd
import scipy.linalg

from ..display import clip, fmt, html_table, listed, one_line
from ..errors import ArgumentError, ArgumentTypeError, DimensionError, NumericalError
from ..numerics.metrics import RunMetrics, linear_run, transition_states
from ..numerics.threads import blas_threads_for
from ..plant import Actuators, GyroscopicSystem, ModalBasis
from ..plant.gyroscopic import SIGNAL_NAMES, signal_clashes
from ..runs import Response
from ..types import ArrayLike, ComplexArray, FloatArray
from .modal import ModalLaw

__all__ = ["ActuatedDesign", "Trajectory", "actuated_loop", "check_plant"]

_SWITCH_COLUMNS = ["time", "mode", "level", "xi", "eta"]


def check_plant(system: GyroscopicSystem, actuators: Actuators, dense: bool = False) -> None:
    """Refuse a system and actuators that do not belong together (and, with
    `dense`, a system stored sparse: the coupled designs are dense).

    Parameters
    ----------
    system : GyroscopicSystem
        The plant.
    actuators : Actuators
        The actuators, which must act on the plant's coordinates.
    dense : bool
        Also refuse a system stored sparse.

    Raises
    ------
    ArgumentTypeError, ArgumentError, DimensionError
        Not a `GyroscopicSystem` and `Actuators`; a sparse system (with
        `dense`), or actuator names that clash with the plant's signals;
        actuators on another number of coordinates.
    """
    if not isinstance(system, GyroscopicSystem):
        raise ArgumentTypeError(f"system must be a GyroscopicSystem; got {type(system).__name__}")
    if dense and system.is_sparse:
        raise ArgumentError(
            f"system is stored sparse (n = {system.n}); the coupled designs work on dense "
            "matrices: pass system.dense() (and its modal analysis)"
        )
    if not isinstance(actuators, Actuators):
        raise ArgumentTypeError(f"actuators must be an Actuators; got {type(actuators).__name__}")
    if actuators.n != system.n:
        raise DimensionError(
            f"the actuators act on {actuators.n} coordinates; the system has {system.n}"
        )
    clash = signal_clashes(actuators.names, system)
    if clash:
        raise ArgumentError(f"actuator names must differ from {SIGNAL_NAMES}; got {listed(clash)}")


def actuated_loop(
    system: GyroscopicSystem,
    actuators: Actuators,
    controller: control.InputOutputSystem,
    name: str = "loop",
    disturbances: Sequence[str] = (),
    input_disturbances: bool = False,
    dt: float | None = None,
) -> control.InterconnectedSystem:
    """Close `controller` around the actuated plant with `control.interconnect`.

    `controller` is any I/O system whose inputs are plant outputs (the
    state ``x`` names) and whose outputs include the actuator names. The
    loop's outputs are ``x`` and the actuator forces ``F``; its inputs the
    disturbance generalized forces ``Q_<q>`` of the coordinates named in
    `disturbances` (none by default) and, with `input_disturbances`, the
    disturbances ``d_<actuator>`` added at the actuators. With `dt` the
    plant is python-control's exact zero-order-hold discretization (a
    sampled-data loop; the controller must be discrete or static).

    Parameters
    ----------
    system : GyroscopicSystem
        The plant.
    actuators : Actuators
        The actuators the controller's forces drive.
    controller : control.InputOutputSystem
        From plant outputs to (at least) the actuator forces.
    name : str
        The loop's name.
    disturbances : sequence of str
        Coordinates that receive a disturbance generalized force
        ``Q_<q>``, an input of the loop each.
    input_disturbances : bool
        Also an input ``d_<actuator>`` per actuator, added to its force.
    dt : float, optional
        Sampling interval [s] of a sampled-data loop (None: continuous).

    Returns
    -------
    control.InterconnectedSystem
        A `control.LinearICSystem` for a linear controller; outputs ``x``
        and ``F``.
    """
    check_plant(system, actuators)
    plant = actuators.to_statespace(
        system, disturbances=disturbances, input_disturbances=input_disturbances
    )
    if dt is not None:
        plant = control.c2d(
            plant,
            dt,
            method="zoh",
            name="plant",
            inputs=plant.input_labels,
            outputs=plant.output_labels,
            states=plant.state_labels,
        )
    outputs = [*system.state_names, *actuators.names]
    inputs = [f"Q_{q}" for q in disturbances]
    if input_disturbances:
        inputs += [f"d_{name}" for name in actuators.names]
    return control.interconnect(
        [plant, controller],
        inplist=inputs,
        inputs=inputs,
        outlist=outputs,
        outputs=outputs,
        name=name,
    )


@dataclass(frozen=True, eq=False, kw_only=True)
class Trajectory(Response):
    """One design's run from an initial state (returned by ``respond``).

    A `workbench.runs.Response`: its `forces` are the actuator forces and
    its `run` the `RunMetrics` (also `metrics`).

    Attributes
    ----------
    name : str
        The design's name.
    time : ndarray, shape (N,)
        The output times [s].
    x : ndarray, shape (2n, N)
        Physical state ``[q'; q]`` at the output times.
    w : ndarray, shape (2n, N)
        Modal state ``P^T M x``.
    forces : ndarray, shape (p, N)
        Actuator forces.
    signal_names : tuple of str
        The modal state's, the physical state's and the actuators' names.
    run : RunMetrics
        Settling (per mode), energy, fuel, peaks: on the solution itself.
    switches : int
        Level changes of a switching law, all modes together (0 for linear
        laws).
    switch_points : pandas.DataFrame
        Every level change: time, mode, the new level and the plant's
        ``xi_r, eta_r`` there (empty for linear laws).
    intended : ndarray or None
        A modal law's forces before realization, shape (2n, N).
    estimate : ndarray or None
        An observer's estimate, if the run keeps one (None for the runs
        through actuators).
    realization_residual, spillover : float
        How much of the modal law's forces the actuators lose, and put on
        other modes (NaN for coupled designs).
    """

    switch_points: pd.DataFrame | None = field(default=None, repr=False)
    intended: FloatArray | None = field(default=None, repr=False)

    @property
    def metrics(self) -> RunMetrics:
        """The run's `RunMetrics` (`run`)."""
        return self.run

    def __repr__(self) -> str:
        settled = self.settling_time
        when = "not settled" if np.isnan(settled) else f"settles at {settled:.4g} s"
        switches = f", {self.switches} switches" if self.switches else ""
        return one_line(
            "Trajectory",
            [
                f"{clip(self.name, 40)}: {self.time.size} points to {self.time[-1]:g} s, {when}, "
                f"energy {self.run.energy:.4g}, fuel {self.run.fuel.sum():.4g}{switches}"
            ],
        )

    def _repr_html_(self) -> str:
        metrics = self.run
        settled = self.settling_time
        peak = metrics.peak_force
        rows = [
            ("points", f"{self.time.size}, {fmt(self.time[0])} to {fmt(self.time[-1])} s"),
            ("settling time", "not settled" if np.isnan(settled) else f"{fmt(settled)} s"),
            ("control energy", fmt(metrics.energy)),
            ("fuel", fmt(float(metrics.fuel.sum()))),
            (
                "peak force",
                f"{fmt(float(peak.max()))} (actuator {int(np.argmax(peak)) + 1} of {peak.size})"
                if peak.size
                else "none",
            ),
            ("switches", self.switches),
        ]
        if not np.isnan(self.realization_residual):
            rows.append(("realization residual", fmt(self.realization_residual)))
        if not np.isnan(self.spillover):
            rows.append(("spillover", fmt(self.spillover)))
        return html_table(rows, caption=f"Trajectory {clip(self.name, 80)}")


def no_switches() -> pd.DataFrame:
    """The empty switch-point table of a linear law.

    Returns
    -------
    pandas.DataFrame
        No rows; the columns of `Trajectory.switch_points`.
    """
    return pd.DataFrame(columns=_SWITCH_COLUMNS)


class ActuatedDesign(ABC):
    """The interface of every design through actuators (see the module).

    Subclasses hold ``name``, ``kind``, ``system``, ``modes`` (the plant's
    `ModalBasis`), ``actuators``, ``is_linear``, ``uses_observer``,
    ``observer``, ``law`` and ``design_time`` (as fields, class attributes
    or properties), and implement ``controller``, ``poles``,
    ``pole_table()`` and ``describe()``. The loop, its state matrix on any
    plant and the linear run are implemented here.
    """

    if TYPE_CHECKING:  # declared for the checker; subclasses hold them as fields or properties

        @property
        def name(self) -> str:
            """The design's name in the comparison (``"modal_relay"``, ``"lqr"``)."""

        @property
        def system(self) -> GyroscopicSystem:
            """The design plant."""

        @property
        def modes(self) -> ModalBasis:
            """The design plant's modal analysis."""

        @property
        def actuators(self) -> Actuators:
            """The actuators the design acts through."""

        @property
        def is_linear(self) -> bool:
            """True unless the law is nonlinear (the relay)."""

        @property
        def uses_observer(self) -> bool:
            """True if the design acts through an observer."""

        @property
        def observer(self) -> object | None:
            """The observer it acts through (modal or coupled), or None."""

        @property
        def law(self) -> ModalLaw | None:
            """The modal law of a modal design; None for a coupled one."""

        @property
        def design_time(self) -> float:
            """Seconds spent designing [s]."""

    @property
    @abstractmethod
    def controller(self) -> control.InputOutputSystem:
        """From the plant's signals to the actuator forces (python-control)."""

    @property
    @abstractmethod
    def poles(self) -> ComplexArray:
        """Closed-loop poles (linear designs)."""

    @abstractmethod
    def pole_table(self) -> pd.DataFrame:
        """Closed-loop poles (and the intended ones) as a table.

        Returns
        -------
        pandas.DataFrame
        """

    @abstractmethod
    def describe(self) -> str:
        """What the design is, in one phrase for the report.

        Returns
        -------
        str
        """

    #: ``"modal"`` or ``"coupled"``.
    kind: str = "coupled"

    def closed_loop_on(
        self,
        system: GyroscopicSystem,
        disturbances: Sequence[str] = (),
        input_disturbances: bool = False,
    ) -> control.InterconnectedSystem:
        """The same controller closed around another plant (say, another spin
        rate), optionally with disturbance inputs ``Q_<q>`` and ``d_<actuator>``
        (`actuated_loop`).

        Parameters
        ----------
        system : GyroscopicSystem
            The plant to close the loop on.
        disturbances : sequence of str
            Coordinates that receive a disturbance generalized force
            ``Q_<q>``.
        input_disturbances : bool
            Also a disturbance input ``d_<actuator>`` per actuator.

        Returns
        -------
        control.InterconnectedSystem
            Named ``<name>_loop``; outputs ``x`` and ``F``.
        """
        return actuated_loop(
            system,
            self.actuators,
            self.controller,
            name=f"{self.name}_loop",
            disturbances=disturbances,
            input_disturbances=input_disturbances,
        )

    def closed_loop_matrix_on(self, system: GyroscopicSystem) -> FloatArray:
        """The state matrix of `closed_loop_on` (linear designs), without
        `control.interconnect`: for sweeps over many plants.

        State ``[x; controller state]``: ``[[A + B D_c S, B C_c], [B_c S, A_c]]``
        with ``S`` selecting the controller's inputs from ``x``.

        Parameters
        ----------
        system : GyroscopicSystem
            The plant to close the loop on.

        Returns
        -------
        ndarray, shape (2n + controller states, 2n + controller states)

        Raises
        ------
        ArgumentTypeError
            For a nonlinear design.
        """
        return self._closed_loop_matrices_on(system)[0]

    def _closed_loop_matrices_on(self, system: GyroscopicSystem) -> tuple[FloatArray, FloatArray]:
        """``(A, C)`` of `closed_loop_on` (linear designs): the state matrix
        and the outputs ``[x; F]``, ``C = [[I, 0], [D_c S, C_c]]``."""
        if not self.is_linear:
            raise ArgumentTypeError(f"{self.name} is not linear: it has no closed-loop matrix")
        check_plant(system, self.actuators)
        a, _ = system.state_matrices("Q")
        b = self.actuators.input_matrix(system)
        controller = self.controller
        if list(controller.output_labels) != list(self.actuators.names):
            raise ArgumentError("the controller's outputs are not the actuators, in order")
        size = 2 * system.n
        select = np.eye(size)[[system.state_names.index(name) for name in controller.input_labels]]
        a_c, b_c = np.asarray(controller.A), np.asarray(controller.B)
        c_c, d_c = np.asarray(controller.C), np.asarray(controller.D)
        if controller.nstates == 0:
            return a + b @ d_c @ select, np.vstack([np.eye(size), d_c @ select])
        matrix = np.block([[a + b @ d_c @ select, b @ c_c], [b_c @ select, a_c]])
        outputs = np.block(
            [[np.eye(size), np.zeros((size, controller.nstates))], [d_c @ select, c_c]]
        )
        return matrix, outputs

    @cached_property
    def closed_loop(self) -> control.InterconnectedSystem:
        """The interconnected closed loop on the design plant; outputs ``x`` and ``F``."""
        return self.closed_loop_on(self.system)

    def to_modal_matrix(self) -> FloatArray:
        """``P^T M`` of the design plant's modal analysis (``w = P^T M x``).

        Returns
        -------
        ndarray, shape (2n, 2n)
        """
        return self.modes.to_modal_matrix

    def respond(
        self,
        x0: ArrayLike,
        timepts: FloatArray,
        sample_time: float | None = None,
        band: ArrayLike = 1e-3,
        plant: GyroscopicSystem | None = None,
    ) -> Trajectory:
        """The run from the physical initial state `x0` over `timepts`.

        Linear designs are propagated exactly on the output times
        (``s_{k+1} = e^{A_cl h} s_k``, the loop's other states starting at 0)
        and measured on the solution itself (`linear_run`); `sample_time` is
        used by sampled (relay) designs only. With `plant`, the same
        controller runs on another plant (the true one of a robustness
        study), the modes still measured in the design plant's modal
        coordinates ``w = P^T M x``, which the band refers to.

        Parameters
        ----------
        x0 : array_like, shape (2n,)
            The physical initial state ``[q'(0); q(0)]``.
        timepts : ndarray
            Uniformly spaced output times from 0 [s].
        sample_time : float, optional
            Relay designs: the interval at which the law is computed and held.
        band : float or array_like
            The settling band on every mode's amplitude.
        plant : GyroscopicSystem, optional
            The plant the loop is closed on (default: the design plant).

        Returns
        -------
        Trajectory
        """
        with blas_threads_for(4 * self.system.n):  # a few dozen states: one BLAS thread
            return self._linear_response(x0, timepts, band, plant)

    def _linear_response(
        self,
        x0: ArrayLike,
        timepts: FloatArray,
        band: ArrayLike,
        plant: GyroscopicSystem | None,
    ) -> Trajectory:
        """`respond` of a linear design."""
        a_loop, c = self._closed_loop_matrices_on(self.system if plant is None else plant)
        n = self.system.n
        x0 = np.asarray(x0, dtype=float)
        state0 = np.zeros(a_loop.shape[0])
        state0[: x0.size] = x0  # the plant's states come first in every loop
        transition = scipy.linalg.expm(a_loop * (timepts[1] - timepts[0]))
        with np.errstate(over="raise", invalid="raise"):
            try:
                states = transition_states(transition, state0, timepts.size - 1)
            except FloatingPointError:
                raise NumericalError(
                    "the response overflows within the horizon (an unstable design)"
                ) from None
        outputs = c @ states
        to_modal = self.to_modal_matrix()
        run = linear_run(
            a_loop,
            state0,
            to_modal @ c[: 2 * n],
            c[2 * n :],
            float(timepts[-1]),
            band,
            what="its run",
        )
        x = outputs[: 2 * n]
        return Trajectory(
            name=self.name,
            time=timepts,
            x=x,
            w=to_modal @ x,
            forces=outputs[2 * n :],
            signal_names=self.signal_names(),
            run=run,
            switch_points=no_switches(),
            **self._extra_fields(states),
        )

    def signal_names(self) -> tuple[str, ...]:
        """Names of a run's rows ``[w; x; F]`` (`Trajectory.signal_names`).

        Returns
        -------
        tuple of str
        """
        return (
            *self.modes.state_names,
            *self.system.state_names,
            *self.actuators.names,
        )

    def _extra_fields(self, states: FloatArray) -> dict[str, Any]:
        """More fields of a linear run's `Trajectory` from the loop's states
        (modal designs: the intended forces and the realization figures)."""
        return {}
