"""The design-file schema: one reader per table, and the values they make.

Each ``_<table>`` function checks one table of a parsed design file key by
key (through `workbench._reader.Reader`, whose errors name the file and the
key path) and returns the plant or a frozen ``*Spec`` value; `load_design`
(workbench/designs.py) calls them in order. docs/designs.md documents
every key.
"""

from dataclasses import dataclass, field

import numpy as np

from .errors import DesignFileError, WorkbenchError
from .laws import ModalDamping, RelayControl
from .laws.poles import check_poles
from .loops import PLANTS
from .plant import Actuators, DualSpinSpacecraft, GyroscopicSystem
from .plant.modal import PHASE_CONVENTIONS

__all__ = [
    "CalibrationSpec",
    "ComparisonSpec",
    "LawSpec",
    "ObserverSpec",
    "ReportSpec",
    "SimulationSpec",
    "whole_steps",
]

_DUAL_SPIN_NUMBERS = ("rotor_transverse_inertia", "rotor_axial_inertia", "spin_rate")
_DUAL_SPIN_VECTORS = {"inertia": 3, "appendage_frequencies": 6, "a": 6, "b": 6}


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

    parameters: tuple
    targets: np.ndarray
    bounds: dict = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class LawSpec:
    """A modal law as the design file gives it (``[laws.<name>]``).

    Attributes
    ----------
    kind : {'modal_damping', 'relay'}
    values : dict
        ``rates`` for modal damping; ``gains`` or ``gain_coefficients``
        (``k_r = c_r w_r^2``) and ``deadbands`` for the relay; numbers or
        one per mode.
    """

    kind: str
    values: dict

    def build(self, frequencies):
        """The law for a plant with these natural frequencies."""
        if self.kind == "modal_damping":
            return ModalDamping(self.values["rates"])
        if "gains" in self.values:
            return RelayControl(self.values["gains"], self.values["deadbands"])
        return RelayControl.from_frequency_squared(
            self.values["gain_coefficients"], self.values["deadbands"], frequencies
        )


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
    """

    initial_state: np.ndarray
    duration: float
    time_step: float
    band: float
    phase: str = "realizable"
    plant: str = "modal"

    def timepts(self, step=None):
        """``0, h, ..., duration`` with ``h`` the time step (or `step`).

        The step divides the duration (the loader checks it), so the last
        point is the duration itself.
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

    sensors: tuple
    poles: np.ndarray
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
    """

    band: float | None = None
    state_weight: float = 1.0
    control_weight: object = 1.0
    spin_rate_errors: np.ndarray = field(default_factory=lambda: np.array([-0.1, 0.1]))
    designed_modes: int | None = None
    sample_time: float | None = None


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

    signals: tuple | None = None
    phase_plane_modes: tuple | None = None
    frequency_pairs: tuple | None = None
    damping_rates: tuple | None = None
    spin_rate_factors: tuple | None = None
    timings: bool = False


def read_dual_spin(reader, plant):
    reader.table(
        plant,
        "plant",
        required=("model", *_DUAL_SPIN_NUMBERS, *_DUAL_SPIN_VECTORS),
        optional=("modal_masses", "stiffness_normalization"),
    )
    values = {
        name: reader.number(
            plant[name], f"plant.{name}", positive=name != "spin_rate", nonzero=True
        )
        for name in _DUAL_SPIN_NUMBERS
    }
    for name, length in _DUAL_SPIN_VECTORS.items():
        values[name] = reader.numbers(
            plant[name],
            f"plant.{name}",
            length,
            positive=name in ("inertia", "appendage_frequencies"),
        )
    given = [key for key in ("modal_masses", "stiffness_normalization") if key in plant]
    if len(given) != 1:
        raise reader.error(
            "plant",
            "give exactly one of modal_masses and stiffness_normalization "
            f"(m_i Lambda_i^2); got {' and '.join(given) if given else 'neither'}",
        )
    if given[0] == "modal_masses":
        values["modal_masses"] = reader.numbers(
            plant["modal_masses"], "plant.modal_masses", 6, positive=True
        )
    else:
        normalization = reader.number(
            plant["stiffness_normalization"], "plant.stiffness_normalization", positive=True
        )
        values["modal_masses"] = normalization / values["appendage_frequencies"] ** 2
    try:
        craft = DualSpinSpacecraft(**values)
    except WorkbenchError as error:
        raise reader.error("plant", str(error)) from None
    try:
        craft.system()
    except WorkbenchError as error:
        raise reader.error("plant", _dual_spin_context(str(error), craft)) from None
    return craft


def _dual_spin_context(message, craft):
    """Say which keys built the matrix a plant error is about."""
    if message.startswith("m "):
        return (
            "the mass matrix m of Eqs. (66)-(67a), built from inertia, a, b and the modal "
            f"masses, is not usable: {message}"
        )
    if message.startswith("k "):
        centrifugal = craft.spin_rate**2 * (
            craft.rotor_axial_inertia - craft.rotor_transverse_inertia
        )
        return (
            "the stiffness matrix k of Eq. (67c), built from spin_rate, the rotor inertias, "
            "appendage_frequencies and the modal masses (centrifugal stiffness "
            f"spin_rate^2 (C_R - A_R) = {centrifugal:.3g} at spin_rate = "
            f"{craft.spin_rate:g} rad/s), is not usable: {message}"
        )
    return message


def read_matrices(reader, plant):
    reader.table(
        plant, "plant", required=("model", "m", "g", "k"), optional=("coordinates", "units")
    )
    matrices = {name: reader.matrix(plant[name], f"plant.{name}") for name in "mgk"}
    coordinates = units = None
    if "coordinates" in plant:
        coordinates = reader.strings(plant["coordinates"], "plant.coordinates")
    if "units" in plant:
        units = plant["units"]
        units = (
            reader.string(units, "plant.units")
            if isinstance(units, str)
            else reader.strings(units, "plant.units")
        )
    try:
        return GyroscopicSystem(**matrices, coordinates=coordinates, units=units)
    except WorkbenchError as error:
        raise reader.error("plant", str(error)) from None


PLANT_MODELS = {"dual_spin": read_dual_spin, "matrices": read_matrices}


def read_calibration(reader, table, plant):
    reader.table(
        table, "calibration", required=("parameters", "target_frequencies"), optional=("bounds",)
    )
    parameters = reader.strings(table["parameters"], "calibration.parameters")
    if not parameters:
        raise reader.error("calibration.parameters", "expected at least one parameter")
    for name in parameters:
        if name not in _DUAL_SPIN_NUMBERS or not isinstance(plant, DualSpinSpacecraft):
            raise reader.error(
                "calibration.parameters",
                f"{name!r} is not a scalar parameter of the plant "
                f"(one of: {', '.join(_DUAL_SPIN_NUMBERS)})",
            )
    targets = reader.numbers(
        table["target_frequencies"], "calibration.target_frequencies", positive=True
    )
    if targets.size == 0 or np.any(np.diff(targets) < 0):
        raise reader.error(
            "calibration.target_frequencies", "expected a nonempty, ascending list of frequencies"
        )
    bounds = {}
    if "bounds" in table:
        reader.table(table["bounds"], "calibration.bounds", optional=parameters)
        for name, pair in table["bounds"].items():
            key = f"calibration.bounds.{name}"
            low, high = reader.numbers(pair, key, length=2)
            if not low < high:
                raise reader.error(key, f"expected [low, high] with low < high; got {pair}")
            bounds[name] = (float(low), float(high))
    return CalibrationSpec(parameters=parameters, targets=targets, bounds=bounds)


def _scalar_or_numbers(reader, value, key):
    if isinstance(value, list):
        return reader.numbers(value, key)
    return reader.number(value, key)


def _nonnegative_values(reader, value, key):
    values = _scalar_or_numbers(reader, value, key)
    if np.any(np.asarray(values) < 0):
        raise reader.error(key, f"expected nonnegative values; got {value}")
    return values


def read_laws(reader, table, n):
    reader.table(table, "laws", optional=tuple(table) if isinstance(table, dict) else ())
    laws = {}
    for name, spec in table.items():
        key = f"laws.{name}"
        reader.table(
            spec,
            key,
            required=("kind",),
            optional=("rates", "gains", "gain_coefficients", "deadbands"),
        )
        kind = reader.string(spec["kind"], f"{key}.kind")
        if kind == "modal_damping":
            reader.table(spec, key, required=("kind", "rates"))
            values = {"rates": _nonnegative_values(reader, spec["rates"], f"{key}.rates")}
        elif kind == "relay":
            given = [g for g in ("gains", "gain_coefficients") if g in spec]
            if len(given) != 1:
                raise reader.error(key, "give exactly one of gains and gain_coefficients")
            reader.table(spec, key, required=("kind", given[0], "deadbands"))
            values = {
                given[0]: _nonnegative_values(reader, spec[given[0]], f"{key}.{given[0]}"),
                "deadbands": _nonnegative_values(reader, spec["deadbands"], f"{key}.deadbands"),
            }
        else:
            raise reader.error(
                f"{key}.kind", f"unknown kind {kind!r} (known: modal_damping, relay)"
            )
        for label, value in values.items():
            if np.ndim(value) == 1 and np.size(value) != n:
                raise reader.error(
                    f"{key}.{label}",
                    f"expected one number or {n} (one per mode); got {np.size(value)}",
                )
        laws[name] = LawSpec(kind=kind, values=values)
    return laws


def whole_steps(total, step):
    """``total / step`` if it is a whole number (to 1e-9 relative), else None."""
    ratio = total / step
    count = round(ratio)
    return count if count >= 1 and abs(ratio - count) <= 1e-9 * ratio else None


def _check_divides(reader, key, step, total_key, total):
    if whole_steps(total, step) is None:
        raise reader.error(
            key,
            f"expected a whole fraction of {total_key} ({total:g} s), so "
            f"that the horizon is exactly {total:g} s; got {step:g} "
            f"({total:g} / {step:g} = {total / step:.6g})",
        )


def read_simulation(reader, table, n):
    reader.table(
        table,
        "simulation",
        required=("initial_state", "duration", "time_step"),
        optional=("band", "phase", "plant"),
    )
    state = reader.numbers(table["initial_state"], "simulation.initial_state", length=2 * n)
    duration = reader.number(table["duration"], "simulation.duration", positive=True)
    step = reader.number(table["time_step"], "simulation.time_step", positive=True)
    _check_divides(reader, "simulation.time_step", step, "simulation.duration", duration)
    band = reader.number(table.get("band", 1e-3), "simulation.band", positive=True)
    phase = reader.string(table.get("phase", "realizable"), "simulation.phase")
    if phase not in PHASE_CONVENTIONS:
        raise reader.error(
            "simulation.phase",
            f"unknown phase convention {phase!r} (known: {', '.join(PHASE_CONVENTIONS)})",
        )
    plant = reader.string(table.get("plant", "modal"), "simulation.plant")
    if plant not in PLANTS:
        raise reader.error(
            "simulation.plant", f"expected one of {', '.join(PLANTS)}; got {plant!r}"
        )
    return SimulationSpec(
        initial_state=state, duration=duration, time_step=step, band=band, phase=phase, plant=plant
    )


def read_observer(reader, table, coordinates, simulation, allow_unstable):
    reader.table(table, "observer", required=("sensors", "poles"), optional=("dt",))
    sensors = reader.strings(table["sensors"], "observer.sensors")
    unknown = [name for name in sensors if name not in coordinates]
    if unknown or not sensors or len(set(sensors)) != len(sensors):
        raise reader.error(
            "observer.sensors",
            f"expected distinct coordinates among {', '.join(coordinates)}; got {list(sensors)}",
        )
    if not isinstance(table["poles"], list):
        raise reader.error("observer.poles", "expected an array of [re, im] pairs")
    poles = []
    for index, entry in enumerate(table["poles"]):
        key = f"observer.poles[{index}]"
        real, imaginary = reader.numbers(entry, key, length=2)
        if real >= 0 and not allow_unstable:
            raise reader.error(
                key,
                f"expected a negative real part (a stable observer); got "
                f"[{real:g}, {imaginary:g}] (set allow_unstable = true at "
                "the top of the design file to study unstable designs)",
            )
        poles += (
            [complex(real, abs(imaginary)), complex(real, -abs(imaginary))]
            if imaginary
            else [complex(real, 0.0)]
        )
    if len(poles) != 2 * len(coordinates):
        raise reader.error(
            "observer.poles",
            f"expected {2 * len(coordinates)} poles (a pair counts two); got {len(poles)}",
        )
    try:
        check_poles(poles, len(coordinates), len(sensors))
    except WorkbenchError as error:
        raise reader.error("observer.poles", f"{error} (observer.sensors)") from None
    dt = None
    if "dt" in table:
        dt = reader.number(table["dt"], "observer.dt", positive=True)
        if simulation is not None:
            _check_divides(reader, "observer.dt", dt, "simulation.duration", simulation.duration)
    return ObserverSpec(sensors=sensors, poles=np.array(poles), dt=dt)


def read_actuators(reader, table, system):
    if not isinstance(table, dict) or not table:
        raise reader.error("actuators", "expected a table of actuator tables by name")
    columns, limits, units = {}, {}, {}
    for name, spec in table.items():
        key = f"actuators.{name}"
        reader.table(spec, key, required=("influence",), optional=("limit", "unit"))
        influence = reader.table(spec["influence"], f"{key}.influence", optional=system.coordinates)
        if not influence:
            raise reader.error(f"{key}.influence", "expected at least one coordinate")
        columns[name] = {
            coordinate: reader.number(value, f"{key}.influence.{coordinate}")
            for coordinate, value in influence.items()
        }
        if "limit" in spec:
            limits[name] = reader.number(spec["limit"], f"{key}.limit", positive=True)
        if "unit" in spec:
            unit = reader.string(spec["unit"], f"{key}.unit")
            if not unit.strip():
                raise reader.error(f"{key}.unit", 'expected a unit ("N", "N·m"); got ""')
            units[name] = unit
    clash = sorted(set(columns) & set(system.state_names))
    if clash:
        raise reader.error(
            "actuators", f"actuator names must differ from the state names; got {', '.join(clash)}"
        )
    try:
        return Actuators.from_columns(system, columns, limits, units)
    except ValueError as error:
        raise reader.error("actuators", str(error)) from None


def read_comparison(reader, table, n, actuators, simulation):
    reader.table(
        table,
        "comparison",
        optional=(
            "band",
            "state_weight",
            "control_weight",
            "spin_rate_errors",
            "designed_modes",
            "sample_time",
        ),
    )
    spec = ComparisonSpec()
    band = (
        reader.number(table["band"], "comparison.band", positive=True) if "band" in table else None
    )
    state_weight = reader.number(
        table.get("state_weight", spec.state_weight), "comparison.state_weight", positive=True
    )
    control_weight = _scalar_or_numbers(
        reader, table.get("control_weight", 1.0), "comparison.control_weight"
    )
    if np.any(np.asarray(control_weight) <= 0):
        raise reader.error("comparison.control_weight", "expected positive values")
    if (
        np.ndim(control_weight) == 1
        and actuators is not None
        and control_weight.size != actuators.p
    ):
        raise reader.error(
            "comparison.control_weight",
            f"expected one number or {actuators.p} (one per actuator); got {control_weight.size}",
        )
    errors = reader.numbers(
        table.get("spin_rate_errors", list(spec.spin_rate_errors)), "comparison.spin_rate_errors"
    )
    if np.any(errors <= -1):
        raise reader.error("comparison.spin_rate_errors", "expected relative errors above -1")
    designed = None
    if "designed_modes" in table:
        value = table["designed_modes"]
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= n:
            raise reader.error(
                "comparison.designed_modes", f"expected an integer in 1..{n}; got {value!r}"
            )
        designed = value
    sample_time = None
    if "sample_time" in table:
        sample_time = reader.number(table["sample_time"], "comparison.sample_time", positive=True)
    if simulation is not None and sample_time is not None:
        ratio = simulation.time_step / sample_time
        if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise reader.error(
                "comparison.sample_time",
                f"expected a whole fraction of simulation.time_step "
                f"({simulation.time_step:g} s); got {sample_time:g}",
            )
    return ComparisonSpec(
        band=band,
        state_weight=state_weight,
        control_weight=control_weight,
        spin_rate_errors=errors,
        designed_modes=designed,
        sample_time=sample_time,
    )


def _range(reader, table, key, positive_low=False):
    if key not in table:
        return None
    low, high = reader.numbers(table[key], f"report.{key}", length=2)
    if not 0 <= low < high or (positive_low and low <= 0):
        bound = "0 <" if positive_low else "0 <="
        raise reader.error(
            f"report.{key}",
            f"expected [low, high] with {bound} low < high; got [{low:g}, {high:g}]",
        )
    return float(low), float(high)


def read_report(reader, table, system, actuators):
    """``[report]``: every key optional (docs/designs.md)."""
    reader.table(
        table,
        "report",
        optional=(
            "signals",
            "phase_plane_modes",
            "frequency_pairs",
            "damping_rates",
            "spin_rate_factors",
            "timings",
        ),
    )
    names = [*system.state_names, *(actuators.names if actuators is not None else ())]
    signals = None
    if "signals" in table:
        signals = reader.strings(table["signals"], "report.signals")
        unknown = [name for name in signals if name not in names]
        if unknown:
            raise reader.error(
                "report.signals",
                f"unknown signal(s) {', '.join(unknown)}; known: {', '.join(names)}",
            )
    modes = None
    if "phase_plane_modes" in table:
        values = table["phase_plane_modes"]
        if not isinstance(values, list):
            raise reader.error("report.phase_plane_modes", "expected an array of mode numbers")
        modes = tuple(
            reader.integer(value, f"report.phase_plane_modes[{index}]", 1, system.n)
            for index, value in enumerate(values)
        )
    pairs = None
    if "frequency_pairs" in table:
        values = table["frequency_pairs"]
        if not isinstance(values, list):
            raise reader.error("report.frequency_pairs", "expected an array of [input, output]")
        inputs = [*(actuators.names if actuators is not None else ()), *system.force_names]
        pairs = []
        for index, value in enumerate(values):
            key = f"report.frequency_pairs[{index}]"
            pair = reader.strings(value, key)
            if len(pair) != 2 or pair[0] not in inputs or pair[1] not in system.state_names:
                raise reader.error(
                    key,
                    f"expected [input, output] with an input among "
                    f"{', '.join(inputs)} and a state name as output; "
                    f"got {list(pair)}",
                )
            pairs.append(tuple(pair))
        pairs = tuple(pairs)
    timings = reader.boolean(table.get("timings", False), "report.timings")
    return ReportSpec(
        signals=signals,
        phase_plane_modes=modes,
        frequency_pairs=pairs,
        damping_rates=_range(reader, table, "damping_rates"),
        spin_rate_factors=_range(reader, table, "spin_rate_factors", positive_low=True),
        timings=timings,
    )
