r"""Modal laws realized through physical actuators, by least squares.

A modal law asks for modal forces ``W = [Y1, Z1, ...]``; the actuators
give ``B_w F`` with ``B_w = P^T [B_q; 0]``. The forces closest to the
law's, in the modal (energy) norm, are

.. math:: F = B_w^+ W, \qquad B_w F = \Pi W, \quad \Pi = B_w B_w^+,

so the loop actually closed is ``w' = A w + \Pi W(w)``. What ``\Pi`` drops
is the realization residual ``(I - \Pi) W``; what it adds on modes other
than the one a force was meant for is the spillover. With as many
independent actuators as coordinates ``range B_w`` is every force of the
form ``P^T [Q; 0]``, so the residual of a unit ``Z_r`` is the
unrealizable share of laws/realizability.py (zero for ``g = 0``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import control
import numpy as np
import pandas as pd
import scipy.linalg

from ..checks import described, instance_of, optional_instance_of, read_only
from ..display import (
    clip,
    fmt,
    fmt_pole,
    html_table,
    one_line,
    pole_figures,
    poles_summary,
    short_names,
)
from ..errors import ArgumentError, ArgumentTypeError, DimensionError
from ..numerics.held_recursion import HeldRecursion, held_recursion
from ..numerics.metrics import RunMetrics, held_run
from ..numerics.threads import blas_threads_for
from ..plant import Actuators, GyroscopicSystem, ModalBasis
from ..types import ArrayLike, BoolArray, ComplexArray, FloatArray
from .actuated import ActuatedDesign, Trajectory, actuated_loop, check_plant
from .modal import ModalLaw, modal_force_names, static_gain
from .observer import ObserverDesign
from .poles import matched, pole_table, sorted_poles
from .structure import check_controllable

__all__ = ["ModalRealization", "realization_table", "realize"]


def _block_diagonal_mask(n: int) -> BoolArray:
    return np.kron(np.eye(n, dtype=bool), np.ones((2, 2), dtype=bool))


def realization_table(modes: ModalBasis, actuators: Actuators) -> pd.DataFrame:
    """What the actuators make of a unit force ``Z_r`` on each mode alone.

    Columns: ``lost`` ``|(I - Pi) e_Zr|`` (the realization residual),
    ``Y_r`` and ``Z_r`` the realized force on the mode itself, and
    ``other modes`` the norm of what lands on the others (spillover).

    Parameters
    ----------
    modes : ModalBasis
        The plant's modal analysis.
    actuators : Actuators
        The actuators that realize the forces.

    Returns
    -------
    pandas.DataFrame
        One row per mode.
    """
    instance_of(modes, "modes", ModalBasis)
    instance_of(actuators, "actuators", Actuators)
    influence = actuators.modal_influence(modes)
    projector = influence @ np.linalg.pinv(influence)
    n = modes.n
    realized = projector[:, 1::2]  # column r: Pi e_Zr
    own_y, own_z = realized[0::2].diagonal(), realized[1::2].diagonal()
    mask = _block_diagonal_mask(n)[:, 1::2]
    other = np.sqrt(np.where(mask, 0.0, realized**2).sum(axis=0))
    lost = np.linalg.norm(np.eye(2 * n)[:, 1::2] - realized, axis=0)  # |(I - Pi) e_Zr|
    return pd.DataFrame(
        {
            "frequency [rad/s]": modes.frequencies,
            "lost": lost,
            "Y_r": own_y,
            "Z_r": own_z,
            "other modes": other,
        },
        index=pd.RangeIndex(1, n + 1, name="mode"),
    )


def _zoh(a: FloatArray, b: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
    """``(e^{A dt}, int_0^dt e^{A s} ds B)``: exact under inputs held over dt."""
    size, inputs = a.shape[0], b.shape[1]
    block = np.zeros((size + inputs, size + inputs))
    block[:size, :size], block[:size, size:] = a * dt, b * dt
    exponential = scipy.linalg.expm(block)
    return exponential[:size, :size], exponential[:size, size:]


def _samples_per_step(timepts: FloatArray, sample_time: float) -> int:
    """How many samples of `sample_time` make one output step.

    Raises
    ------
    ArgumentError
        If `sample_time` does not divide the output step.
    """
    step = timepts[1] - timepts[0]
    every = round(step / sample_time)
    if every < 1 or abs(step / sample_time - every) > 1e-9 * every:
        raise ArgumentError(
            f"sample_time ({sample_time:g} s) must divide the output step ({step:g} s)"
        )
    return every


@dataclass(frozen=True, eq=False)
class ModalRealization(ActuatedDesign):
    """A modal law realized through physical actuators (returned by `realize`).

    Attributes
    ----------
    law : ModalLaw
        The law as designed (modes beyond `designed_modes` uncontrolled).
    modes : ModalBasis
        The modal analysis it was designed on.
    actuators : Actuators
        The actuators that realize the law's forces.
    influence : ndarray, shape (2n, p)
        ``B_w = P^T [B_q; 0]``.
    allocation : ndarray, shape (p, 2n)
        ``F = allocation @ W``: ``B_w^+`` on the designed modes.
    designed_modes : int
        The law and the allocation use the lowest `designed_modes` modes only.
    observer : ObserverDesign or None
        The modal observer the law acts through, if any.
    design_time : float
        Seconds spent on the allocation.
    """

    law: ModalLaw
    modes: ModalBasis = field(repr=False)
    actuators: Actuators = field(repr=False)
    influence: FloatArray = field(repr=False)
    allocation: FloatArray = field(repr=False)
    designed_modes: int
    observer: ObserverDesign | None = field(default=None, repr=False)
    design_time: float = 0.0

    kind = "modal"

    @property
    def name(self) -> str:
        """``modal_<law>``, with ``_observer`` through an observer."""
        return f"modal_{self.law.name}" + ("_observer" if self.observer is not None else "")

    @property
    def is_linear(self) -> bool:
        """True if the law is linear."""
        return self.law.is_linear

    @property
    def uses_observer(self) -> bool:
        """True if the law acts on a modal observer's estimate."""
        return self.observer is not None

    @property
    def system(self) -> GyroscopicSystem:
        """The design plant (the modal analysis's)."""
        return self.modes.system

    @property
    def modal_gain(self) -> FloatArray:
        """``K_m`` with ``W = K_m w`` (linear laws; Eq. 16)."""
        if not self.is_linear:
            raise ArgumentTypeError(f"a {self.law.name} law has no gain matrix")
        return self.law.linear_gain(self.modes.frequencies, blocks=self.modes.blocks)

    @property
    def gain(self) -> FloatArray:
        """``K`` of ``F = -K x`` (linear law, no observer): ``-B_w^+ K_m P^T M``."""
        if self.observer is not None:
            raise ArgumentTypeError("a law acting through an observer has no state-feedback gain")
        return -self.allocation @ self.modal_gain @ self.modes.to_modal_matrix

    @cached_property
    def projector(self) -> FloatArray:
        """``Pi = B_w B_w^+``: the modal forces realized for the intended ones."""
        return read_only(self.influence @ self.allocation)

    @property
    def residual(self) -> float:
        """``|(I - Pi) K_m|_F / |K_m|_F``: the share of the law's forces lost."""
        gain = self.modal_gain
        return float(np.linalg.norm(gain - self.projector @ gain) / np.linalg.norm(gain))

    @property
    def spillover(self) -> float:
        """``|offdiag(Pi K_m)|_F / |K_m|_F``: forces put on other modes than intended."""
        realized = self.projector @ self.modal_gain
        off = np.where(_block_diagonal_mask(self.modes.n), 0.0, realized)
        return float(np.linalg.norm(off) / np.linalg.norm(self.modal_gain))

    @property
    def intended_poles(self) -> ComplexArray:
        """The law's poles (Eq. 17), with the observer's if any (separation)."""
        if not self.is_linear:
            raise ArgumentTypeError(f"a {self.law.name} law has no closed-loop poles")
        poles = self.law.poles(self.modes.frequencies, blocks=self.modes.blocks)
        if self.observer is not None:
            poles = np.concatenate([poles, self.observer.achieved])
        return poles

    @cached_property
    def controller(self) -> control.InputOutputSystem:
        """From the plant's signals to ``F``: a `control.StateSpace` or a
        nonlinear interconnection (relay)."""
        return self._controller(None)

    def _controller(self, dt: float | None) -> control.InputOutputSystem:
        modes, system, n = self.modes, self.modes.system, self.modes.n
        forces = modal_force_names(n)
        allocation = static_gain(self.allocation, forces, self.actuators.names, "allocation")
        if self.observer is None and self.is_linear:
            return static_gain(-self.gain, system.state_names, self.actuators.names, "controller")
        if self.observer is None:
            sensor = static_gain(
                modes.to_modal_matrix, system.state_names, modes.state_names, "sensor"
            )
            law = self.law.to_system(modes.frequencies, blocks=modes.blocks)
            blocks, inputs = [sensor, law, allocation], list(system.state_names)
        else:
            observer = self.observer
            # Eq. (24) driven by the actuators: w_hat' = A0 w_hat + B0 z' + N0 B_w F,
            # z' the measured velocities (d/dt q = q' under actuator forces)
            states = [f"{s}_hat" for s in modes.state_names]
            inputs = [f"{name}_dot" for name in observer.sensors]
            estimator = control.ss(
                observer.A0,
                np.hstack([observer.B0, observer.N0 @ self.influence]),
                np.eye(2 * n),
                np.zeros((2 * n, len(inputs) + self.actuators.p)),
                inputs=inputs + list(self.actuators.names),
                states=states,
                outputs=states,
                name="observer",
            )
            if dt is not None:
                estimator = control.c2d(
                    estimator,
                    dt,
                    method="zoh",
                    name="observer",
                    inputs=estimator.input_labels,
                    states=states,
                    outputs=states,
                )
            law = self.law.to_system(modes.frequencies, suffix="_hat", blocks=modes.blocks)
            blocks = [estimator, law, allocation]
        return control.interconnect(
            blocks,
            inplist=inputs,
            outlist=list(self.actuators.names),
            inputs=inputs,
            outputs=list(self.actuators.names),
            name="controller",
        )

    def sampled_closed_loop(self, dt: float) -> control.InterconnectedSystem:
        """The sampled-data loop: forces computed every `dt` [s] and held.

        The plant is python-control's exact zero-order-hold discretization,
        the observer (if any) too, as in the paper's Sec. VII.C (``Delta T``).

        Parameters
        ----------
        dt : float
            The sampling interval [s].

        Returns
        -------
        control.InterconnectedSystem
            Discrete, timebase `dt`; outputs ``x`` and ``F``.
        """
        return actuated_loop(
            self.modes.system,
            self.actuators,
            self._controller(dt),
            name=f"{self.name}_sampled_loop",
            dt=dt,
        )

    def sampled_response(
        self, x0: ArrayLike, dt: float, steps: int, plant: GyroscopicSystem | None = None
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Exact run of `sampled_closed_loop` (held forces, exact between samples),
        on the design plant or on another `plant` (the law still reading the
        design's modal coordinates).

        The plant and the observer advance together,
        ``s_{k+1} = Phi s_k + Gamma F_k`` with ``s = [x; w_hat]``; a law with
        discrete levels (`ModalLaw.level_form`: the relay) is advanced a
        block of samples at a time between level changes
        (`numerics.held_recursion`), any other law sample by sample.

        Parameters
        ----------
        x0 : array_like, shape (2n,)
            The physical initial state ``[q'(0); q(0)]``.
        dt : float
            The sampling interval [s].
        steps : int
            Number of samples after the initial one.
        plant : GyroscopicSystem, optional
            The plant the law runs on (default: the design plant).

        Returns
        -------
        x : ndarray, shape (2n, steps + 1)
            Plant state at the samples.
        forces : ndarray, shape (p, steps + 1)
            Actuator forces held from each sample (the last one repeated).
        seen : ndarray, shape (2n, steps + 1)
            The modal state the law acted on (``w`` or the estimate).
        """
        phi, gamma, read = self._sampled_matrices(dt, plant)
        size = 2 * self.modes.n
        s0 = np.zeros(phi.shape[0])
        s0[:size] = x0
        form = self.law.level_form(self.modes.frequencies, blocks=self.modes.blocks)
        if form is None:
            states, forces = self._sample_by_sample(phi, gamma, read, s0, steps)
        else:
            allocation = self.allocation
            states, forces = held_recursion(
                HeldRecursion.of(phi, gamma),
                read,
                form.levels,
                lambda level: allocation @ form.forces(level),
                s0,
                steps,
            )
        return states[:size], forces, read @ states

    def _sampled_matrices(
        self, dt: float, plant: GyroscopicSystem | None
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(Phi, Gamma, R)`` of the sampled loop on `plant`: ``s = [x; w_hat]``
        (``x`` alone without an observer) advances as ``Phi s + Gamma F``
        over a sample, and the law reads ``R s``."""
        modes, n = self.modes, self.modes.n
        true = modes.system if plant is None else plant
        a, _ = true.state_matrices("Q")
        transition, held = _zoh(a, self.actuators.input_matrix(true), dt)
        if self.observer is None:
            return transition, held, modes.to_modal_matrix
        observer = self.observer
        coordinates = modes.system.coordinates
        rows = [coordinates.index(name) for name in observer.sensors]
        inputs = np.hstack([observer.B0, observer.N0 @ self.influence])
        estimate_step, estimate_held = _zoh(observer.A0, inputs, dt)
        sensed = len(rows)
        size = 2 * n
        phi = np.zeros((2 * size, 2 * size))
        phi[:size, :size] = transition
        phi[size:, rows] = estimate_held[:, :sensed]  # the rates measured at the sample
        phi[size:, size:] = estimate_step
        gamma = np.vstack([held, estimate_held[:, sensed:]])
        read = np.hstack([np.zeros((size, size)), np.eye(size)])
        return phi, gamma, read

    def _sample_by_sample(
        self, phi: FloatArray, gamma: FloatArray, read: FloatArray, s0: FloatArray, steps: int
    ) -> tuple[FloatArray, FloatArray]:
        """The sampled loop one sample at a time, for a law without levels."""
        force_of = self._force_function()
        states = np.empty((s0.size, steps + 1))
        forces = np.empty((self.actuators.p, steps + 1))
        states[:, 0] = s0
        for k in range(steps + 1):
            forces[:, k] = force_of(read @ states[:, k])
            if k < steps:
                states[:, k + 1] = phi @ states[:, k] + gamma @ forces[:, k]
        return states, forces

    def _force_function(self) -> Callable[[FloatArray], FloatArray]:
        """``w -> F = B_w^+ W(w)`` on plain arrays (Eqs. 16, 19), the law's
        constants taken out of the loop (`ModalLaw.force_function`)."""
        allocation = self.allocation
        if self.is_linear:
            gain = allocation @ self.law.linear_gain(
                self.modes.frequencies, blocks=self.modes.blocks
            )
            return lambda w: gain @ w
        force = self.law.force_function(self.modes.frequencies, blocks=self.modes.blocks)
        return lambda w: allocation @ force(w)

    def respond(
        self,
        x0: ArrayLike,
        timepts: FloatArray,
        sample_time: float | None = None,
        band: ArrayLike = 1e-3,
        plant: GyroscopicSystem | None = None,
    ) -> Trajectory:
        """The run from `x0` (see `ActuatedDesign.respond`), on the design
        plant or on another `plant`.

        A nonlinear law (the relay) runs as a digital law: computed every `sample_time` [s]
        (which must divide the output step) and held, the plant and observer
        exact between samples (`sampled_response`); energy and fuel are the
        exact sums of the held forces, the settling is found between the
        samples on the exact solution (`held_run`), and the realization
        residual and spillover are those of the whole force history.

        Parameters
        ----------
        x0 : array_like, shape (2n,)
            The physical initial state ``[q'(0); q(0)]``.
        timepts : ndarray
            Uniformly spaced output times from 0 [s].
        sample_time : float, optional
            A nonlinear law's sampling interval [s] (required there).
        band : float or array_like
            The settling band on every mode's amplitude.
        plant : GyroscopicSystem, optional
            The plant the loop is closed on (default: the design plant).

        Returns
        -------
        Trajectory

        Raises
        ------
        ArgumentError
            A nonlinear law without `sample_time`, or one that does not
            divide the output step.
        """
        if self.is_linear:
            return super().respond(x0, timepts, sample_time, band, plant)
        if sample_time is None:
            raise ArgumentError(
                f"a {self.law.name} design needs sample_time (the digital law's interval)"
            )
        every = _samples_per_step(timepts, sample_time)
        if plant is not None:
            check_plant(plant, self.actuators)
        with blas_threads_for(4 * self.system.n):  # a few dozen states: one BLAS thread
            return self._sampled_run(x0, timepts, sample_time, every, band, plant)

    def _sampled_run(
        self,
        x0: ArrayLike,
        timepts: FloatArray,
        sample_time: float,
        every: int,
        band: ArrayLike,
        plant: GyroscopicSystem | None,
    ) -> Trajectory:
        """`respond` of a nonlinear law, sampled every `sample_time`."""
        system = self.system if plant is None else plant
        fine_x, fine_forces, fine_seen = self.sampled_response(
            x0, sample_time, (timepts.size - 1) * every, plant
        )
        to_modal = self.to_modal_matrix()
        run = self._held_metrics(system, fine_x, fine_forces, to_modal, sample_time, band)
        points = self._switch_points(fine_x, fine_seen, to_modal, sample_time)
        residual, spillover = self._history_realization(fine_seen[:, :-1])
        x, seen = fine_x[:, ::every], fine_seen[:, ::every]
        return Trajectory(
            name=self.name,
            time=timepts,
            x=x,
            w=to_modal @ x,
            forces=fine_forces[:, ::every],
            signal_names=self.signal_names(),
            run=run,
            switches=len(points),
            switch_points=points,
            intended=self.law.forces(self.modes.frequencies, seen, blocks=self.modes.blocks),
            realization_residual=residual,
            spillover=spillover,
        )

    def _held_metrics(
        self,
        system: GyroscopicSystem,
        fine_x: FloatArray,
        fine_forces: FloatArray,
        to_modal: FloatArray,
        sample_time: float,
        band: ArrayLike,
    ) -> RunMetrics:
        """The metrics of a sampled run on `system` (`held_run`)."""
        a, _ = system.state_matrices("Q")
        return held_run(
            a,
            self.actuators.input_matrix(system),
            fine_x,
            fine_forces,
            to_modal,
            sample_time,
            band,
            what="its run at comparison.sample_time",
        )

    def _switch_points(
        self, fine_x: FloatArray, fine_seen: FloatArray, to_modal: FloatArray, sample_time: float
    ) -> pd.DataFrame:
        """Every level change of a sampled run (`Trajectory.switch_points`):
        time, mode, the new level and the plant's ``xi_r, eta_r`` there."""
        levels = self.law.switching_levels(
            self.modes.frequencies, fine_seen, blocks=self.modes.blocks
        )
        if levels is None:  # a nonlinear law without levels: its Z forces' changes
            levels = self.law.forces(self.modes.frequencies, fine_seen, blocks=self.modes.blocks)[
                1::2
            ]
        changed_modes, changed_steps = np.nonzero(np.diff(levels, axis=1))
        after = changed_steps + 1
        at_switch = to_modal @ fine_x[:, after]
        columns = np.arange(after.size)
        return pd.DataFrame(
            {
                "time": after * sample_time,
                "mode": changed_modes + 1,
                "level": levels[changed_modes, after],
                "xi": at_switch[2 * changed_modes, columns],
                "eta": at_switch[2 * changed_modes + 1, columns],
            }
        ).sort_values(["time", "mode"], ignore_index=True)

    def describe(self) -> str:
        """The law realized by least squares, through the observer if any.

        Returns
        -------
        str
        """
        through = (
            " acting on the decoupled observer's estimate (Eq. 24)" if self.uses_observer else ""
        )
        return f"{self.law.description} realized by least squares through the actuators{through}"

    def _extra_fields(self, states: FloatArray) -> dict[str, Any]:
        n = self.modes.n
        seen = (
            states[2 * n : 4 * n]
            if self.observer is not None
            else self.to_modal_matrix() @ states[: 2 * n]
        )
        return {
            "intended": self.law.forces(self.modes.frequencies, seen, blocks=self.modes.blocks),
            "realization_residual": self.residual,
            "spillover": self.spillover,
        }

    def _history_realization(self, seen: FloatArray) -> tuple[float, float]:
        """Residual and spillover of the forces the law asked for over a run
        (held: sums), rather than of a gain."""
        intended = self.law.forces(self.modes.frequencies, seen, blocks=self.modes.blocks)
        realized = self.projector @ intended
        total = (intended**2).sum()
        if total == 0:
            return 0.0, 0.0
        lost = ((intended - realized) ** 2).sum()
        # what the forces meant for one mode put on the others: Pi off its diagonal blocks
        crossing = np.where(_block_diagonal_mask(self.modes.n), 0.0, self.projector)
        off = crossing @ intended
        return float(np.sqrt(lost / total)), float(np.sqrt((off**2).sum() / total))

    @cached_property
    def poles(self) -> ComplexArray:
        """Closed-loop poles obtained, paired with `intended_poles` (linear laws)."""
        if not self.is_linear:
            raise ArgumentTypeError(f"a {self.law.name} law has no closed-loop poles")
        obtained = self.closed_loop.poles()
        if self.designed_modes < self.modes.n:
            return read_only(sorted_poles(obtained))
        return read_only(matched(self.intended_poles, obtained))

    def pole_table(self) -> pd.DataFrame:
        """Intended and obtained closed-loop poles as a `pandas.DataFrame`.

        Returns
        -------
        pandas.DataFrame
            One row per pole (`poles.pole_table`; the intended ones only if
            every mode was designed).
        """
        full = self.designed_modes == self.modes.n
        return pole_table(self.intended_poles if full else None, self.poles)

    def _law_summary(self) -> str:
        """``"proportional, rates 0.4"``, ``"relay, gains 0.0056 to 0.07, deadbands 0.001"``."""
        return self.law.summary(self.modes.n)

    def _figures(self) -> dict[str, Any]:
        """Key figures as text, for `__repr__` and `_repr_html_`."""
        figures: dict[str, Any] = {
            "law": self._law_summary(),
            "actuators": f"{self.actuators.p} actuators",
            "designed modes": f"{self.designed_modes} of {self.modes.n} modes designed",
            "observer": None
            if self.observer is None
            else f"through an observer of {len(self.observer.sensors)} sensors",
        }
        if self.is_linear:
            figures["residual"] = fmt(self.residual)
            figures["spillover"] = fmt(self.spillover)
            figures["poles"] = self.poles
        return figures

    def __repr__(self) -> str:
        figures = self._figures()
        parts = [
            f"{clip(self.name, 40)!r}: {figures['law']}",
            f"{figures['actuators']}, {figures['designed modes']}",
            figures["observer"],
        ]
        if self.is_linear:
            parts.append(f"residual {figures['residual']}, spillover {figures['spillover']}")
            parts.append(poles_summary(figures["poles"]))
        else:
            parts.append(f"{self.law.name}: residual and spillover per run")
        return one_line("ModalRealization", parts)

    def _repr_html_(self) -> str:
        figures = self._figures()
        rows = [
            ("name", self.name),
            ("law", figures["law"]),
            ("actuators", f"{self.actuators.p}: {short_names(self.actuators.names, limit=10)}"),
            ("designed modes", f"{self.designed_modes} of {self.modes.n}"),
            ("observer", "none" if figures["observer"] is None else figures["observer"]),
        ]
        if self.is_linear:
            slowest, damping = pole_figures(figures["poles"])
            rows += [
                ("realization residual", figures["residual"]),
                ("spillover", figures["spillover"]),
                ("slowest pole", "none" if slowest is None else fmt_pole(slowest)),
                ("worst damping ratio", fmt(damping, 3)),
            ]
        else:
            rows.append(("realization residual, spillover", f"per run ({self.law.name} law)"))
        return html_table(rows, caption="ModalRealization")


def realize(
    modes: ModalBasis,
    actuators: Actuators,
    law: ModalLaw,
    *,
    observer: ObserverDesign | None = None,
    designed_modes: int | None = None,
) -> ModalRealization:
    """Realize a modal law with the physical actuators (least squares).

    Parameters
    ----------
    modes : ModalBasis
        The plant's modal analysis.
    actuators : Actuators
        The actuators that realize the law's forces.
    law : ModalLaw
        The modal law (any law of `workbench.laws.registry`).
    observer : ObserverDesign, optional
        Act on this modal observer's estimate (Eq. 24, driven by the
        realized forces ``B_w F``).
    designed_modes : int, optional
        Design on the lowest r modes only: the law leaves the others alone
        and the allocation ``B_{w,r}^+`` sees only the designed modes (the
        others receive whatever spills over). Default: all modes.

    Returns
    -------
    ModalRealization

    Raises
    ------
    UncontrollableError
        If the actuators cannot reach some mode (they are named).
    """
    instance_of(modes, "modes", ModalBasis)
    instance_of(actuators, "actuators", Actuators)
    instance_of(
        law,
        "law",
        ModalLaw,
        "a ModalDamping or a RelayControl (any ModalLaw of workbench.laws.registry)",
    )
    optional_instance_of(observer, "observer", ObserverDesign)
    if observer is not None and observer.modes is not modes:
        raise ArgumentError("observer was designed for another ModalBasis than modes")
    n = modes.n
    designed = n if designed_modes is None else designed_modes
    if (
        isinstance(designed, bool)
        or not isinstance(designed, (int, np.integer))
        or not 1 <= designed <= n
    ):
        raise DimensionError(
            f"designed_modes must be an integer in 1..{n}; got {described(designed_modes)}"
        )
    designed = int(designed)
    influence = actuators.modal_influence(modes)
    if designed == n:
        check_controllable(modes, actuators)
    start = time.perf_counter()
    allocation = np.zeros((actuators.p, 2 * n))
    allocation[:, : 2 * designed] = np.linalg.pinv(influence[: 2 * designed])
    elapsed = time.perf_counter() - start
    return ModalRealization(
        law=law.truncated(np.arange(n) < designed),
        modes=modes,
        actuators=actuators,
        influence=read_only(influence),
        allocation=read_only(allocation),
        designed_modes=designed,
        observer=observer,
        design_time=elapsed,
    )
