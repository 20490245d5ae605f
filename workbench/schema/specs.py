"""The frozen values the readers make: one ``*Spec`` per table of a design file.

Each holds a table's checked values (the plant and the actuators are made
by their own classes); the readers of the sibling modules build them and
`Design` (workbench/designs.py) keeps them. `ReductionSpec` lives with its
reader in `workbench.schema.reduction`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import DesignFileError
from ..laws.modal import ModalLaw
from ..laws.registry import law_class
from ..plant import Actuators
from ..plant.locations import ForceAt, TorqueOn
from ..types import ComplexArray, FloatArray

__all__ = [
    "CalibrationSpec",
    "ComparisonSpec",
    "LawSpec",
    "ObserverSpec",
    "PlacementSpec",
    "ReportSpec",
    "SimulationSpec",
    "whole_steps",
]


@dataclass(frozen=True, eq=False)
class CalibrationSpec:
    """What to fit to which reported frequencies (``[calibration]``).

    Attributes
    ----------
    parameters : tuple of str
        Names of the plant parameters to fit.
    targets : ndarray
        Reported natural frequencies [rad/s], lowest first.
    bounds : dict
        ``{name: (low, high)}`` for the coarse search.
    """

    parameters: tuple[str, ...]
    targets: FloatArray
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class LawSpec:
    """A modal law as the design file gives it (``[laws.<name>]``).

    Attributes
    ----------
    kind : str
        A kind of `workbench.laws.registry.LAWS` (``"modal_damping"``,
        ``"relay"``, ``"imsc"``).
    values : dict
        The law's design keys (`ModalLaw.design_keys`): a number, or an
        array of one number per mode.
    """

    kind: str
    values: dict[str, float | FloatArray]

    @property
    def law_class(self) -> type[ModalLaw]:
        """The `ModalLaw` subclass of `kind`."""
        return law_class(self.kind)

    def build(self, frequencies: FloatArray) -> ModalLaw:
        """The law for a plant with these natural frequencies.

        Parameters
        ----------
        frequencies : ndarray, shape (n,)
            Natural frequencies [rad/s].

        Returns
        -------
        ModalLaw
        """
        return self.law_class.from_design(self.values, frequencies)


@dataclass(frozen=True, eq=False)
class SimulationSpec:
    """Simulation settings (``[simulation]``).

    Attributes
    ----------
    initial_state : ndarray
        ``x(0) = [q'(0); q(0)]``.
    duration, time_step : float
        Horizon and output spacing [s].
    band : float
        Tolerance band on each mode's amplitude for linear laws.
    phase : str
        Phase convention of the modal analysis.
    plant : {'modal', 'coupled'}
        Where the loops are closed.
    full_state : bool
        `initial_state` is a state of a reduced design's full plant (the
        design reduces it, `Design.simulation`).
    """

    initial_state: FloatArray
    duration: float
    time_step: float
    band: float
    phase: str = "realizable"
    plant: str = "modal"
    full_state: bool = False

    def timepts(self, step: float | None = None) -> FloatArray:
        """``0, h, ..., duration`` with ``h`` the time step (or `step`).

        The step divides the duration (the loader checks it), so the last
        point is the duration itself.

        Parameters
        ----------
        step : float, optional
            The spacing [s] (default: `time_step`).

        Returns
        -------
        ndarray
            The output times [s].

        Raises
        ------
        DesignFileError
            If `step` does not divide the duration.
        """
        step = self.time_step if step is None else step
        count = whole_steps(self.duration, step)
        if count is None:
            raise DesignFileError(
                f"the step {step:g} s does not divide the duration {self.duration:g} s"
            )
        return np.linspace(0.0, self.duration, count + 1)


@dataclass(frozen=True, eq=False)
class ObserverSpec:
    """The observer of a design (``[observer]``).

    Attributes
    ----------
    sensors : tuple of str
        Coordinates whose velocities are measured.
    poles : ndarray of complex, shape (2n,)
        Requested eigenvalues of ``A0`` (each ``[re, im]`` entry with
        ``im != 0`` of the file stands for the pair ``re +- i im``).
    dt : float or None
        Sampling interval of the discrete observer [s].
    """

    sensors: tuple[str, ...]
    poles: ComplexArray
    dt: float | None = None


@dataclass(frozen=True, eq=False)
class ComparisonSpec:
    """Settings of the modal-against-coupled comparison (``[comparison]``).

    Attributes
    ----------
    band : float or None
        Settling band on every mode's amplitude ``sqrt(xi_r^2 + eta_r^2)``
        (None: 2 % of the largest initial mode amplitude).
    state_weight : float
        LQR's ``Q = q M`` (the energy norm, scaled).
    control_weight : float or ndarray
        LQR's ``R``: a number times the identity, or the diagonal.
    spin_rate_errors : ndarray
        Relative spin-rate errors ``delta``: the loops designed at ``Omega_0``
        are evaluated at ``Omega_0 (1 + delta)``.
    designed_modes : int or None
        Design on the lowest r modes for the spillover study (None: skip).
    sample_time : float or None
        Relay laws are computed every `sample_time` [s] and held (None: the
        largest divisor of the output step not above 1 ms).
    design_undamped : bool
        Design every controller on the plant without its damping ``c`` and
        circulatory forces ``h`` (the undamped design model) and run each on
        the full plant, as a controller designed on an FE model meets the
        structure's real damping.
    """

    band: float | None = None
    state_weight: float = 1.0
    control_weight: float | FloatArray = 1.0
    spin_rate_errors: FloatArray = field(default_factory=lambda: np.array([-0.1, 0.1]))
    designed_modes: int | None = None
    sample_time: float | None = None
    design_undamped: bool = False


@dataclass(frozen=True, eq=False)
class ComparisonSettings:
    """The ``[comparison]`` settings with every default resolved
    (`workbench.analysis.comparison.settings`).

    Attributes
    ----------
    band : float
        The settling band on every mode's amplitude.
    state_weight : float
        LQR's ``Q = q M``.
    control_weight : float or ndarray
        LQR's ``R``: a number times the identity, or the diagonal.
    spin_rate_errors : ndarray
        The relative spin-rate errors of the robustness table.
    designed_modes : int or None
        The modes the spillover study designs on (None: none).
    sample_time : float
        The interval nonlinear laws are computed at and held [s].
    design_undamped : bool
        The controllers are designed on the undamped design model and run on
        the full plant.
    """

    band: float
    state_weight: float
    control_weight: float | FloatArray
    spin_rate_errors: FloatArray
    designed_modes: int | None
    sample_time: float
    design_undamped: bool = False


@dataclass(frozen=True, eq=False)
class PlacementSpec:
    """Candidate actuators and the placement search (``[placement]``).

    Attributes
    ----------
    candidates : Actuators
        Every candidate, one column of ``B_q`` each.
    locations : tuple
        Per candidate its `TorqueOn` or `ForceAt` (None for a raw
        ``influence`` or a files plant's column).
    count : int
        Default number of actuators to choose (``workbench place``).
    criterion : str
        Default criterion (docs/placement.md).
    designed_modes : int or None
        The modes the criteria look at (the lowest r; None: all).
    exhaustive_limit : int
        Search every combination up to this many; greedy + swap beyond.
    method : str
        The search's route ('auto': by `exhaustive_limit`).
    """

    candidates: Actuators
    locations: tuple[TorqueOn | ForceAt | None, ...]
    count: int = 1
    criterion: str = "realization"
    designed_modes: int | None = None
    exhaustive_limit: int = 20000
    method: str = "auto"


@dataclass(frozen=True, eq=False)
class ReportSpec:
    """What the report shows (``[report]``); None: derived from the plant.

    Attributes
    ----------
    signals : tuple of str or None
        Time responses: state names (``<q>``, ``<q>_dot``) or actuator names.
    phase_plane_modes : tuple of int or None
        Modes (from 1) shown in phase planes.
    frequency_pairs : tuple of (str, str) or None
        ``(input, output)``: an actuator or ``Q_<q>``, and a state name.
    damping_rates : (float, float) or None
        Range of the modal damping locus ``2 zeta w`` [1/s].
    spin_rate_factors : (float, float) or None
        Range of the spin-rate loci, as factors of the nominal spin rate.
    timings : bool
        Include machine timings (the design-cost table); default False.
    """

    signals: tuple[str, ...] | None = None
    phase_plane_modes: tuple[int, ...] | None = None
    frequency_pairs: tuple[tuple[str, str], ...] | None = None
    damping_rates: tuple[float, float] | None = None
    spin_rate_factors: tuple[float, float] | None = None
    timings: bool = False


def whole_steps(total: float, step: float) -> int | None:
    """``total / step`` if it is a whole number (to 1e-9 relative), else None.

    Parameters
    ----------
    total : float
        A horizon [s].
    step : float
        A positive step [s].

    Returns
    -------
    int or None
        The number of steps in `total`, None if `step` does not divide it.
    """
    ratio = total / step
    count = round(ratio)
    return count if count >= 1 and abs(ratio - count) <= 1e-9 * ratio else None
