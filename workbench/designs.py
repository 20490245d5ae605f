"""Design files: TOML data describing a plant (and, later, its control).

A design file is data only: it is parsed with `tomllib` and checked key
by key against the schema of docs/designs.md; nothing in it is executed.
Every error names the file and the key path.
"""

from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._limits import MAX_MEMORY, check_memory
from ._reader import MAX_FILE_BYTES, read_toml
from .errors import DesignFileError, WorkbenchError
from .laws import ModalDamping, RelayControl, design_observer
from .laws.poles import check_poles
from .loops import PLANTS, closed_loop
from .plant import (
    Actuators,
    DualSpinSpacecraft,
    GyroscopicSystem,
    calibrate,
    modal_analysis,
)
from .plant.modal import PHASE_CONVENTIONS

__all__ = [
    "CalibrationSpec",
    "ComparisonSpec",
    "Design",
    "LawSpec",
    "ObserverSpec",
    "SimulationSpec",
    "load_design",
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
    dt: float = None


@dataclass(frozen=True, eq=False)
class ComparisonSpec:
    """Settings of the modal-against-coupled comparison (``[comparison]``).

    Attributes
    ----------
    band : float
        Settling band on every mode's amplitude ``sqrt(xi_r^2 + eta_r^2)``.
    state_weight : float
        LQR's ``Q = q M`` (the energy norm, scaled).
    control_weight : float or ndarray
        LQR's ``R``: a number times the identity, or the diagonal.
    spin_rate_errors : ndarray
        Relative spin-rate errors ``delta``: the loops designed at ``Omega_0``
        are evaluated at ``Omega_0 (1 + delta)``.
    designed_modes : int or None
        Design on the lowest r modes for the spillover study (None: skip).
    sample_time : float
        Relay laws are computed every `sample_time` [s] and held.
    """

    band: float = 2e-3
    state_weight: float = 1.0
    control_weight: object = 1.0
    spin_rate_errors: np.ndarray = field(default_factory=lambda: np.array([-0.1, 0.1]))
    designed_modes: int = None
    sample_time: float = 1e-3


@dataclass(frozen=True, eq=False)
class Design:
    """A design read from a file by `load_design`.

    Attributes
    ----------
    name, description : str
    plant : DualSpinSpacecraft or GyroscopicSystem
        The physical parameters (``model = "dual_spin"``) or the matrices
        themselves (``model = "matrices"``).
    calibration : CalibrationSpec or None
    path : pathlib.Path or None
        The file it came from.
    allow_unstable : bool
        Accept designs with poles in the closed right half-plane (top-level
        ``allow_unstable = true``); refused by default.
    max_memory : int
        Limit on the memory a run's trajectories may take [bytes]
        (``[limits] memory_mb``).
    """

    name: str
    description: str
    plant: object
    calibration: CalibrationSpec = None
    laws: dict = field(default_factory=dict)
    simulation: SimulationSpec = None
    observer: ObserverSpec = None
    actuators: Actuators = None
    comparison: ComparisonSpec = None
    path: Path = None
    allow_unstable: bool = False
    max_memory: int = MAX_MEMORY

    def system(self, spin_rate=None):
        """The plant as a `GyroscopicSystem` (optionally at another spin rate [rad/s])."""
        if spin_rate is not None:
            if isinstance(self.plant, GyroscopicSystem):
                raise DesignFileError(f"{self.path}: a matrices plant has no spin rate to vary")
            return self.plant.replace(spin_rate=spin_rate).system()
        if isinstance(self.plant, GyroscopicSystem):
            return self.plant
        return self.plant.system()

    @property
    def spin_rate(self):
        """The rotor spin rate [rad/s], or None for a matrices plant."""
        return getattr(self.plant, "spin_rate", None)

    def modes(self):
        """The plant's `ModalBasis`, with the design's phase convention."""
        phase = self.simulation.phase if self.simulation else "realizable"
        return modal_analysis(self.system(), phase=phase)

    def law(self, name, modes=None):
        """The law ``[laws.<name>]`` for this plant."""
        if name not in self.laws:
            known = ", ".join(self.laws) or "none"
            raise DesignFileError(f"{self.path}: no law {name!r} in [laws] (known: {known})")
        modes = self.modes() if modes is None else modes
        return self.laws[name].build(modes.frequencies)

    def closed_loop(self, name, plant=None, modes=None, observer=False):
        """`closed_loop` of the law ``name`` (None: uncontrolled).

        With ``observer=True`` the law acts through the design's
        ``[observer]``, sampled at its ``dt`` if it has one.
        """
        modes = self.modes() if modes is None else modes
        law = None if name is None else self.law(name, modes)
        if plant is None:
            plant = self.simulation.plant if self.simulation else "modal"
        if not observer:
            return closed_loop(modes, law, plant=plant)
        return closed_loop(
            modes, law, plant=plant, observer=self.design_observer(modes), dt=self.observer.dt
        )

    def design_observer(self, modes=None):
        """The design's ``[observer]``: an `ObserverDesign`."""
        if self.observer is None:
            raise DesignFileError(f"{self.path}: the design has no [observer] table")
        modes = self.modes() if modes is None else modes
        with self.keyed("observer.poles"):
            return design_observer(
                modes,
                self.observer.sensors,
                self.observer.poles,
                allow_unstable=self.allow_unstable,
            )

    def check_run_size(self, step, signals, key="simulation.time_step"):
        """Refuse a run over ``[simulation].duration`` at `step` [s] keeping
        `signals` values per time point beyond ``max_memory`` (before any
        array is made)."""
        duration = self.simulation.duration
        check_memory(
            duration / step + 1,
            signals,
            self.max_memory,
            f"{self.path}: simulation.duration {duration:g} s at {key} {step:g} s",
            "[limits] memory_mb",
        )

    @contextmanager
    def keyed(self, key):
        """Report workbench errors raised inside as errors of the key `key`.

        A number that the loader accepts can still make a computation fail
        (an LQR weight too small for the Riccati solver): inside
        ``with design.keyed("comparison.control_weight"):`` such an error
        becomes a `DesignFileError` naming the file and the key.
        """
        try:
            yield
        except DesignFileError:
            raise
        except WorkbenchError as error:
            raise DesignFileError(f"{self.path}: {key}: {error}") from None

    def calibrate(self):
        """Run the design's ``[calibration]``: a `CalibrationResult`."""
        if self.calibration is None:
            raise DesignFileError(f"{self.path}: the design has no [calibration] table")
        spec = self.calibration
        return calibrate(self.plant, spec.targets, spec.parameters, bounds=spec.bounds)


def _dual_spin(reader, plant):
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


def _matrices(reader, plant):
    reader.table(plant, "plant", required=("model", "m", "g", "k"), optional=("coordinates",))
    matrices = {name: reader.matrix(plant[name], f"plant.{name}") for name in "mgk"}
    coordinates = None
    if "coordinates" in plant:
        coordinates = reader.strings(plant["coordinates"], "plant.coordinates")
    try:
        return GyroscopicSystem(**matrices, coordinates=coordinates)
    except WorkbenchError as error:
        raise reader.error("plant", str(error)) from None


_PLANT_MODELS = {"dual_spin": _dual_spin, "matrices": _matrices}


def _calibration(reader, table, plant):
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


def _laws(reader, table, n):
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


def _simulation(reader, table, n):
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


def _observer(reader, table, coordinates, simulation, allow_unstable):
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


def _actuators(reader, table, system):
    if not isinstance(table, dict) or not table:
        raise reader.error("actuators", "expected a table of actuator tables by name")
    columns, limits = {}, {}
    for name, spec in table.items():
        key = f"actuators.{name}"
        reader.table(spec, key, required=("influence",), optional=("limit",))
        influence = reader.table(spec["influence"], f"{key}.influence", optional=system.coordinates)
        if not influence:
            raise reader.error(f"{key}.influence", "expected at least one coordinate")
        columns[name] = {
            coordinate: reader.number(value, f"{key}.influence.{coordinate}")
            for coordinate, value in influence.items()
        }
        if "limit" in spec:
            limits[name] = reader.number(spec["limit"], f"{key}.limit", positive=True)
    clash = sorted(set(columns) & set(system.state_names))
    if clash:
        raise reader.error(
            "actuators", f"actuator names must differ from the state names; got {', '.join(clash)}"
        )
    try:
        return Actuators.from_columns(system, columns, limits)
    except ValueError as error:
        raise reader.error("actuators", str(error)) from None


def _comparison(reader, table, n, actuators, simulation):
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
    band = reader.number(table.get("band", spec.band), "comparison.band", positive=True)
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
    sample_time = reader.number(
        table.get("sample_time", spec.sample_time), "comparison.sample_time", positive=True
    )
    if simulation is not None:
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


def load_design(path, *, max_bytes=MAX_FILE_BYTES):
    """Read and check a design file.

    Parameters
    ----------
    path : str or os.PathLike
        A TOML file following docs/designs.md: a regular file (not a pipe
        or a device), read with a bound on its size.
    max_bytes : int
        Refuse files larger than this [bytes] (default 10 MB).

    Returns
    -------
    Design

    Raises
    ------
    DesignFileError
        If the file cannot be read, is not a regular file, is too large, is
        not TOML, or breaks the schema (unknown keys, wrong types, missing
        fields, out-of-range values); the message names the file and the
        key path.
    ArgumentTypeError
        If `path` is not a str or os.PathLike.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from workbench import load_design
    >>> text = '''name = "rotor"
    ... [plant]
    ... model = "matrices"
    ... m = [[1.0, 0.0], [0.0, 1.0]]
    ... g = [[0.0, 1.0], [-1.0, 0.0]]
    ... k = [[4.0, 0.0], [0.0, 4.0]]
    ... '''
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     file = pathlib.Path(folder, "rotor.toml")
    ...     _ = file.write_text(text)
    ...     design = load_design(file)
    >>> design.system().n
    2
    """
    data, reader = read_toml(path, max_bytes)
    reader.table(
        data,
        None,
        required=("name", "plant"),
        optional=(
            "description",
            "calibration",
            "laws",
            "simulation",
            "observer",
            "actuators",
            "comparison",
            "allow_unstable",
            "limits",
        ),
    )
    name = reader.string(data["name"], "name")
    description = reader.string(data.get("description", ""), "description", text=True)
    allow_unstable = reader.boolean(data.get("allow_unstable", False), "allow_unstable")
    max_memory = MAX_MEMORY
    if "limits" in data:
        reader.table(data["limits"], "limits", optional=("memory_mb",))
        if "memory_mb" in data["limits"]:
            max_memory = int(
                reader.number(data["limits"]["memory_mb"], "limits.memory_mb", positive=True)
                * 2**20
            )
    plant_table = reader.table(
        data["plant"],
        "plant",
        required=("model",),
        optional=tuple(data["plant"]) if isinstance(data["plant"], dict) else (),
    )
    model = reader.string(plant_table["model"], "plant.model")
    if model not in _PLANT_MODELS:
        raise reader.error(
            "plant.model", f"unknown model {model!r} (known: {', '.join(_PLANT_MODELS)})"
        )
    plant = _PLANT_MODELS[model](reader, plant_table)
    calibration = None
    if "calibration" in data:
        calibration = _calibration(reader, data["calibration"], plant)
    system = plant if isinstance(plant, GyroscopicSystem) else plant.system()
    n = system.n
    laws = _laws(reader, data["laws"], n) if "laws" in data else {}
    simulation = _simulation(reader, data["simulation"], n) if "simulation" in data else None
    observer = (
        _observer(reader, data["observer"], system.coordinates, simulation, allow_unstable)
        if "observer" in data
        else None
    )
    actuators = _actuators(reader, data["actuators"], system) if "actuators" in data else None
    comparison = (
        _comparison(reader, data["comparison"], n, actuators, simulation)
        if "comparison" in data
        else None
    )
    return Design(
        name=name,
        description=description,
        plant=plant,
        calibration=calibration,
        laws=laws,
        simulation=simulation,
        observer=observer,
        actuators=actuators,
        comparison=comparison,
        path=Path(path),
        allow_unstable=allow_unstable,
        max_memory=max_memory,
    )
