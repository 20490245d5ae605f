"""The design-file schema: one reader per table, and the values they make.

Each ``_<table>`` function checks one table of a parsed design file key by
key (through `workbench.io.reader.Reader`, whose errors name the file and the
key path) and returns the plant or a frozen ``*Spec`` value; `load_design`
(workbench/designs.py) calls them in order. docs/designs.md documents
every key.
"""

import difflib
from dataclasses import dataclass, field

import numpy as np

from .errors import DesignFileError, WorkbenchError
from .io.reader import Reader
from .laws.modal import ModalLaw
from .laws.poles import check_poles
from .laws.registry import LAWS, law_class
from .loops import PLANTS
from .plant import Actuators, DualSpinSpacecraft, GyroscopicSystem
from .plant.coordinates import Coordinates
from .plant.gyroscopic import SIGNAL_NAMES, signal_clashes
from .plant.locations import ForceAt, TorqueOn, influence_column
from .plant.modal import PHASE_CONVENTIONS
from .plant.model_files import FilesModel
from .plant.panel import CantileverPanel, ShapeTable
from .plant.reduction import ReducedModel, craig_bampton
from .types import FloatArray

__all__ = [
    "CalibrationSpec",
    "ComparisonSpec",
    "LawSpec",
    "ObserverSpec",
    "PlacementSpec",
    "ReductionSpec",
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
    kind : str
        A kind of `workbench.laws.registry.LAWS` (``"modal_damping"``,
        ``"relay"``, ``"imsc"``).
    values : dict
        The law's design keys (`ModalLaw.design_keys`): numbers or one per
        mode.
    """

    kind: str
    values: dict[str, float | list[float]]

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

    initial_state: np.ndarray
    duration: float
    time_step: float
    band: float
    phase: str = "realizable"
    plant: str = "modal"
    full_state: bool = False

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
class PlacementSpec:
    """Candidate actuators and the placement search (``[placement]``).

    Attributes
    ----------
    candidates : Actuators
        Every candidate, one column of ``B_q`` each.
    locations : tuple
        Per candidate its `TorqueOn` or `ForceAt` (None for a raw
        ``influence``).
    count : int
        Default number of actuators to choose (``workbench place``).
    criterion : str
        Default criterion (docs/placement.md).
    designed_modes : int or None
        The modes the criteria look at (the lowest r; None: all).
    exhaustive_limit : int
        Search every combination up to this many; greedy + swap beyond.
    """

    candidates: Actuators
    locations: tuple
    count: int = 1
    criterion: str = "realization"
    designed_modes: int | None = None
    exhaustive_limit: int = 20000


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


_PANEL_KEYS = (
    "length",
    "width",
    "mass",
    "root_radius",
    "out_of_plane_rigidity",
    "in_plane_rigidity",
    "torsional_rigidity",
)


def read_dual_spin(reader, plant):
    if "panel" in plant:
        return _read_panel_craft(reader, plant)
    reader.table(
        plant,
        "plant",
        required=("model", *_DUAL_SPIN_NUMBERS, *_DUAL_SPIN_VECTORS),
        optional=("modal_masses", "stiffness_normalization", "shapes"),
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
    if "shapes" in plant:
        values["shapes"] = _read_shape_table(reader, plant["shapes"])
    try:
        craft = DualSpinSpacecraft(**values)
    except WorkbenchError as error:
        message = str(error)
        if message.startswith("shapes: "):
            raise reader.error("plant.shapes", message.removeprefix("shapes: ")) from None
        raise reader.error("plant", message) from None
    return _checked_craft(reader, craft)


def _checked_craft(reader, craft):
    try:
        craft.system()
    except WorkbenchError as error:
        raise reader.error("plant", _dual_spin_context(str(error), craft)) from None
    return craft


def _read_panel_craft(reader, plant):
    """``[plant]`` with ``[plant.panel]``: Lambda_i, m_i, a_i, b_i from the panel."""
    reader.table(plant, "plant", required=("model", *_DUAL_SPIN_NUMBERS, "inertia", "panel"))
    table = reader.table(plant["panel"], "plant.panel", required=_PANEL_KEYS)
    panel_values = {
        name: reader.number(table[name], f"plant.panel.{name}", positive=name != "root_radius")
        for name in _PANEL_KEYS
    }
    if panel_values["root_radius"] < 0:
        raise reader.error(
            "plant.panel.root_radius",
            f"expected a number >= 0; got {panel_values['root_radius']:g}",
        )
    values = {
        name: reader.number(
            plant[name], f"plant.{name}", positive=name != "spin_rate", nonzero=True
        )
        for name in _DUAL_SPIN_NUMBERS
    }
    values["inertia"] = reader.numbers(plant["inertia"], "plant.inertia", 3, positive=True)
    try:
        panel = CantileverPanel(**panel_values)
        craft = DualSpinSpacecraft.from_panel(panel, **values)
    except WorkbenchError as error:
        raise reader.error("plant", str(error)) from None
    return _checked_craft(reader, craft)


def _read_shape_table(reader, table):
    """``[plant.shapes]``: the panel modes as data at nodes (`ShapeTable`)."""
    reader.table(
        table,
        "plant.shapes",
        required=("points", "masses", "u_y", "u_z"),
        optional=("root_radius", "tolerance"),
    )
    points = reader.matrix(table["points"], "plant.shapes.points")
    masses = reader.numbers(table["masses"], "plant.shapes.masses", positive=True)
    shapes = {name: reader.matrix(table[name], f"plant.shapes.{name}") for name in ("u_y", "u_z")}
    radius = (
        reader.number(table["root_radius"], "plant.shapes.root_radius")
        if "root_radius" in table
        else 0.0
    )
    tolerance = (
        reader.number(table["tolerance"], "plant.shapes.tolerance", positive=True)
        if "tolerance" in table
        else 1e-6
    )
    try:
        return ShapeTable(points, masses, shapes["u_y"], shapes["u_z"], radius, tolerance)
    except WorkbenchError as error:
        message = str(error)
        field = next(
            (name for name in ("points", "masses", "u_y", "u_z") if message.startswith(name)),
            None,
        )
        key = "plant.shapes" if field is None else f"plant.shapes.{field}"
        raise reader.error(key, message) from None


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


def _file_key(reader, value, key):
    """A path of a file named by a design key (relative to the design file)."""
    path = reader.string(value, key)
    if not path.strip():
        raise reader.error(key, 'expected a file path ("rotor_k.npz"); got ""')
    return path


def _units_value(reader, value, key):
    """``units``: one string for all, or an array of strings."""
    return reader.string(value, key) if isinstance(value, str) else reader.strings(value, key)


def read_files(reader, plant):
    """``model = "files"``: m, g, k (and actuator columns) from matrix files.

    Paths are relative to the design file's folder; the files are read
    by `workbench.plant.model_files` (docs/designs.md, the ``files`` model).
    """
    reader.table(
        plant,
        "plant",
        required=("model", "m", "k"),
        optional=("g", "spin_rate", "coordinates", "units", "columns"),
    )
    files = {
        name: _file_key(reader, plant[name], f"plant.{name}") for name in "mgk" if name in plant
    }
    spin_rate = None
    if "spin_rate" in plant:
        spin_rate = reader.number(plant["spin_rate"], "plant.spin_rate", nonzero=True)
        if "g" not in plant:
            raise reader.error(
                "plant.spin_rate",
                "a spin rate scales the gyroscopic matrix per unit spin rate (g = spin_rate x "
                "the g file): give plant.g too",
            )
    coordinates = units = None
    if "coordinates" in plant:
        value = plant["coordinates"]
        coordinates = (
            _file_key(reader, value, "plant.coordinates")
            if isinstance(value, str)
            else reader.strings(value, "plant.coordinates")
        )
    if "units" in plant:
        units = _units_value(reader, plant["units"], "plant.units")
    columns = {}
    if "columns" in plant:
        table = reader.table(
            plant["columns"], "plant.columns", required=("file",), optional=("names", "units")
        )
        columns["columns"] = _file_key(reader, table["file"], "plant.columns.file")
        if "names" in table:
            value = table["names"]
            columns["column_names"] = (
                _file_key(reader, value, "plant.columns.names")
                if isinstance(value, str)
                else reader.strings(value, "plant.columns.names")
            )
        if "units" in table:
            columns["column_units"] = _units_value(reader, table["units"], "plant.columns.units")
    base = None if reader.path is None else reader.path.parent
    try:
        return FilesModel.from_files(
            files["m"],
            files["k"],
            files.get("g"),
            spin_rate=spin_rate,
            coordinates=coordinates,
            units=units,
            base=base,
            prefix="plant.",
            **columns,
        ).check()
    except WorkbenchError as error:
        raise reader.error(None, str(error)) from None


PLANT_MODELS = {"dual_spin": read_dual_spin, "matrices": read_matrices, "files": read_files}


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


def read_laws(reader: Reader, table: object, n: int) -> dict[str, LawSpec]:
    """``[laws]``: each ``[laws.<name>]`` of a kind of `LAWS`, with its keys.

    Parameters
    ----------
    reader : Reader
        Names the file in errors.
    table : object
        The parsed ``[laws]`` table.
    n : int
        Number of modes (a per-mode value has n entries).

    Returns
    -------
    dict
        Law name to `LawSpec`, in the file's order.
    """
    laws_table = reader.table(
        table, "laws", optional=tuple(table) if isinstance(table, dict) else ()
    )
    laws = {}
    for name, spec in laws_table.items():
        key = f"laws.{name}"
        kind = spec.get("kind") if isinstance(spec, dict) else None
        keys = (
            LAWS[kind].design_keys
            if isinstance(kind, str) and kind in LAWS
            else tuple(entry for law in LAWS.values() for entry in law.design_keys)
        )
        allowed = sorted({option for entry in keys for option in entry.names})
        reader.table(spec, key, required=("kind",), optional=tuple(allowed))
        kind = reader.string(spec["kind"], f"{key}.kind")
        if kind not in LAWS:
            raise reader.error(f"{key}.kind", f"unknown kind {kind!r} (known: {', '.join(LAWS)})")
        values: dict[str, float | list[float]] = {}
        for entry in LAWS[kind].design_keys:
            given = [option for option in entry.names if option in spec]
            if len(entry.names) > 1 and len(given) != 1:
                raise reader.error(key, f"give exactly one of {' and '.join(entry.names)}")
            chosen = given[0] if given else entry.names[0]
            if chosen not in spec:
                reader.table(spec, key, required=("kind", chosen), optional=tuple(allowed))
            values[chosen] = _law_values(reader, spec[chosen], f"{key}.{chosen}", n)
            if entry.positive and np.any(np.asarray(values[chosen]) <= 0):
                raise reader.error(
                    f"{key}.{chosen}", f"expected positive values; got {spec[chosen]}"
                )
        laws[name] = LawSpec(kind=kind, values=values)
    return laws


def _law_values(reader: Reader, value: object, key: str, n: int) -> float | list[float]:
    """A law's nonnegative number, or one per mode."""
    values = _nonnegative_values(reader, value, key)
    if np.ndim(values) == 1 and np.size(values) != n:
        raise reader.error(key, f"expected one number or {n} (one per mode); got {np.size(values)}")
    return values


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


@dataclass(frozen=True)
class ReductionSpec:
    """``[reduction]``: what a Craig-Bampton model of the plant keeps.

    Only names and counts: the model itself is computed by
    `Design.reduction`, once, when first needed.

    Attributes
    ----------
    retained : tuple of str
        The coordinates kept as they are, in the plant's order: those named
        in ``reduction.retain``, and every one an actuator, a placement
        candidate or a sensor acts on or reads.
    modes : int
        The number N of fixed-interface modes.
    """

    retained: tuple[str, ...]
    modes: int

    @property
    def names(self) -> Coordinates:
        """The reduced model's coordinates: the retained ones, then ``cb1 .. cbN``."""
        return Coordinates(self.retained + tuple(f"cb{r}" for r in range(1, self.modes + 1)))

    def build(self, system: GyroscopicSystem) -> ReducedModel:
        """The Craig-Bampton model of `system` (`craig_bampton`).

        Parameters
        ----------
        system : GyroscopicSystem
            The full plant.

        Returns
        -------
        ReducedModel
        """
        return craig_bampton(system, self.retained, self.modes)


def read_reduction(
    reader: Reader, table: object, names: Coordinates, acted_on: set[str]
) -> ReductionSpec:
    """``[reduction]``: the coordinates a Craig-Bampton model keeps, and its modes.

    Parameters
    ----------
    reader : Reader
        Names the file in errors.
    table : object
        The parsed ``[reduction]`` table.
    names : Coordinates
        The full plant's coordinates.
    acted_on : set of str
        Coordinates the actuators, the placement candidates and the
        sensors act on or read: all retained.

    Returns
    -------
    ReductionSpec
    """
    reduction = reader.table(table, "reduction", required=("modes",), optional=("retain",))
    coordinates = names.coordinates

    def known(value: object, key: str) -> list[str]:
        chosen = reader.strings(value, key)
        unknown = [name for name in chosen if name not in set(coordinates)]
        if unknown:
            raise reader.error(key, f"not coordinates of the plant: {', '.join(unknown[:5])}")
        return chosen

    retained = set(acted_on)
    if "retain" in reduction:
        retained.update(known(reduction["retain"], "reduction.retain"))
    if not retained:
        raise reader.error(
            "reduction",
            "nothing to retain: name coordinates in reduction.retain, or give actuators "
            "or observer sensors",
        )
    order = {name: index for index, name in enumerate(coordinates)}
    modes = reader.integer(
        reduction["modes"], "reduction.modes", 1, max(1, names.n - len(retained) - 1)
    )
    return ReductionSpec(tuple(sorted(retained, key=order.__getitem__)), modes)


def acted_on(
    actuators: Actuators | None, placement: PlacementSpec | None, names: Coordinates
) -> set[str]:
    """The coordinates some actuator or placement candidate pushes on.

    Parameters
    ----------
    actuators : Actuators or None
        The design's actuators.
    placement : PlacementSpec or None
        Its placement candidates.
    names : Coordinates
        The coordinates their influence rows stand for.

    Returns
    -------
    set of str
    """
    names_: set[str] = set()
    for item in (actuators, None if placement is None else placement.candidates):
        if item is not None:
            rows = np.flatnonzero(np.any(np.asarray(item.influence) != 0, axis=1))
            names_.update(names.coordinates[j] for j in rows)
    return names_


def restricted(actuators: Actuators, full: Coordinates, names: Coordinates) -> Actuators:
    """`actuators` on the reduced model's coordinates `names`.

    A reduced model keeps every coordinate an actuator acts on, and its
    generalized forces are ``T^T Q``; with ``Q`` zero off the retained
    coordinates these are ``Q`` on them and zero on the ``cb`` ones.

    Parameters
    ----------
    actuators : Actuators
        On the full plant's coordinates `full`.
    full, names : Coordinates
        The full plant's and the reduced model's coordinates.

    Returns
    -------
    Actuators
    """
    influence = np.zeros((names.n, actuators.p))
    for row, name in enumerate(names.coordinates):
        if name in full.coordinates:
            influence[row] = actuators.influence[full.coordinates.index(name)]
    return Actuators(actuators.names, influence, actuators.limits, actuators.units)


def read_simulation(
    reader: Reader, table: object, n: int, full_n: int | None = None
) -> SimulationSpec:
    """``[simulation]``: the initial state, the horizon, the band and the loop's plant.

    Parameters
    ----------
    reader : Reader
        Names the file in errors.
    table : object
        The parsed ``[simulation]`` table.
    n : int
        The plant's order (the initial state has 2n numbers).
    full_n : int, optional
        A reduced design's full plant order: an initial state of 2 `full_n`
        numbers is a full state, reduced when the design is (`full_state`).

    Returns
    -------
    SimulationSpec
    """
    table = reader.table(
        table,
        "simulation",
        required=("initial_state", "duration", "time_step"),
        optional=("band", "phase", "plant"),
    )
    given = table["initial_state"]
    full_state = full_n is not None and isinstance(given, list) and len(given) == 2 * full_n
    if full_state:
        state = reader.numbers(given, "simulation.initial_state", length=2 * full_n)
    else:
        if full_n is not None and not (isinstance(given, list) and len(given) == 2 * n):
            raise reader.error(
                "simulation.initial_state",
                f"expected {2 * n} (the reduced model) or {2 * full_n} (the full model) "
                "numbers; got "
                f"{len(given) if isinstance(given, list) else type(given).__name__}",
            )
        state = reader.numbers(given, "simulation.initial_state", length=2 * n)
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
        initial_state=state,
        duration=duration,
        time_step=step,
        band=band,
        phase=phase,
        plant=plant,
        full_state=full_state,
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


def read_actuators(reader, table, system, plant=None):
    if not isinstance(table, dict) or not table:
        raise reader.error("actuators", "expected a table of actuator tables by name")
    columns, limits, units = {}, {}, {}
    for name, spec in table.items():
        columns[name], unit, limit, _ = _actuator_entry(
            reader, spec, f"actuators.{name}", system, plant, LOCATED_UNITS
        )
        if unit is not None:
            units[name] = unit
        if limit is not None:
            limits[name] = limit
    clash = signal_clashes(columns, system)
    if clash:
        raise reader.error(
            "actuators", f"actuator names must differ from {SIGNAL_NAMES}; got {', '.join(clash)}"
        )
    try:
        return Actuators.from_columns(system, columns, limits, units)
    except ValueError as error:
        raise reader.error("actuators", str(error)) from None


def _actuator_entry(reader, spec, key, system, plant, located_units):
    """One actuator table (``[actuators.<name>]``, ``[placement.candidates.<name>]``):
    ``(column, unit, limit, location)``, the column by coordinate name; unit,
    limit and location None where not given (a raw ``influence`` has no
    location, and no unit unless it says one)."""
    if isinstance(spec, dict) and "kind" in spec:
        column, location = _located_actuator(reader, spec, key, system, plant)
        unit = located_units[location.kind]
    elif isinstance(spec, dict) and "column" in spec:
        reader.table(spec, key, required=("column",), optional=("limit", "unit"))
        column, unit = _file_column(reader, spec["column"], f"{key}.column", plant)
        location = None
    else:
        reader.table(spec, key, required=("influence",), optional=("limit", "unit"))
        column = _influence_table(reader, spec["influence"], f"{key}.influence", system)
        unit = location = None
    limit = reader.number(spec["limit"], f"{key}.limit", positive=True) if "limit" in spec else None
    if "unit" in spec:
        unit = reader.string(spec["unit"], f"{key}.unit")
        if not unit.strip():
            raise reader.error(f"{key}.unit", 'expected a unit ("N", "N·m"); got ""')
    return column, unit, limit, location


def _file_column(reader, value, key, plant):
    """``column = "<name>"``: a column of a files plant's ``[plant.columns]``."""
    name = reader.string(value, key)
    if not isinstance(plant, FilesModel) or not plant.p:
        raise reader.error(
            key,
            "a column needs a files plant with [plant.columns] (a columns file); give this "
            "actuator's influence instead",
        )
    if name not in plant.column_names:
        close = difflib.get_close_matches(name, plant.column_names, n=1)
        known = ", ".join(plant.column_names[:12]) + (
            " ..." if len(plant.column_names) > 12 else ""
        )
        raise reader.error(
            key,
            f"no column {name!r} in {plant.paths['columns']}"
            + (f" (did you mean {close[0]}?)" if close else "")
            + f"; known: {known}",
        )
    return plant.column(name), plant.column_unit(name)


def _influence_table(reader, table, key, system):
    """``influence = { coordinate = value, ... }``: one column of ``B_q``."""
    influence = reader.table(table, key, optional=system.coordinates)
    if not influence:
        raise reader.error(key, "expected at least one coordinate")
    return {
        coordinate: reader.number(value, f"{key}.{coordinate}")
        for coordinate, value in influence.items()
    }


#: Default units of located actuators (SI; ``unit`` overrides them).
LOCATED_UNITS = {"torque": "N·m", "force": "N"}


def _located_actuator(reader, spec, key, system, plant):
    """An actuator given by ``kind`` (Sec. V, Eqs. 50): its column and location."""
    kind = reader.string(spec["kind"], f"{key}.kind")
    if kind == "torque":
        reader.table(spec, key, required=("kind", "axis"), optional=("limit", "unit"))
        actuator = TorqueOn(_choice(reader, spec["axis"], f"{key}.axis", ("x", "y")))
    elif kind == "force":
        reader.table(spec, key, required=("kind", "point", "direction"), optional=("limit", "unit"))
        point = reader.numbers(spec["point"], f"{key}.point", 2)
        direction = _direction(reader, spec["direction"], f"{key}.direction")
        actuator = ForceAt(tuple(point), direction)
    else:
        raise reader.error(
            f"{key}.kind",
            f'expected "torque" (on the platform) or "force" (at a panel point); got {kind!r}',
        )
    if not isinstance(plant, DualSpinSpacecraft):
        raise reader.error(
            f"{key}.kind",
            "actuators by location need a dual_spin plant (Sec. V); give this one's "
            "influence instead",
        )
    if kind == "force" and plant.shapes is None:
        raise reader.error(
            f"{key}.point",
            "a force at a panel point needs the panels' mode shapes: give [plant.panel] "
            "or [plant.shapes]",
        )
    try:
        column = influence_column(actuator, plant)
    except WorkbenchError as error:
        raise reader.error(f"{key}.point", str(error)) from None
    return dict(zip(system.coordinates, column, strict=True)), actuator


def _direction(reader, value, key):
    """A force direction: "y", "z", "yz" or ``[c_y, c_z]``."""
    if isinstance(value, list):
        pair = reader.numbers(value, key, 2)
        if not pair.any():
            raise reader.error(key, "expected a nonzero [c_y, c_z]; got [0, 0]")
        return (float(pair[0]), float(pair[1]))
    return _choice(reader, value, key, ("y", "z", "yz"))


def _distinct_choices(reader, value, key, choices):
    """A nonempty list of distinct strings, each one of `choices`."""
    given = reader.strings(value, key)
    if not given:
        raise reader.error(key, f"expected at least one of {', '.join(map(repr, choices))}")
    for item in given:
        if item not in choices:
            raise reader.error(
                key, f"expected some of {', '.join(map(repr, choices))}; got {item!r}"
            )
    repeated = sorted({item for item in given if given.count(item) > 1})
    if repeated:
        raise reader.error(key, f"repeated: {', '.join(map(repr, repeated))}")
    return given


def _choice(reader, value, key, choices):
    text = reader.string(value, key)
    if text not in choices:
        raise reader.error(key, f"expected one of {', '.join(map(repr, choices))}; got {text!r}")
    return text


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


#: Most placement candidates a design may have (their Gram matrices are c x c).
MAX_CANDIDATES = 2000

#: The placement criteria (workbench/analysis/placement.py documents each).
PLACEMENT_CRITERIA = ("realization", "reach", "gramian", "max_real_part")


def read_placement(reader, table, system, plant):
    """``[placement]``: candidates (a panel grid, platform torques, a table) and defaults."""
    reader.table(
        table,
        "placement",
        optional=(
            "count",
            "criterion",
            "designed_modes",
            "exhaustive_limit",
            "grid",
            "directions",
            "torques",
            "candidates",
            "torque_unit",
            "force_unit",
        ),
    )
    columns, locations, limits = {}, {}, {}
    located_units = dict(LOCATED_UNITS)
    for kind in ("torque", "force"):
        if f"{kind}_unit" in table:
            unit = reader.string(table[f"{kind}_unit"], f"placement.{kind}_unit")
            if not unit.strip():
                raise reader.error(f"placement.{kind}_unit", 'expected a unit ("N", "N·m"); got ""')
            located_units[kind] = unit
    shapes = getattr(plant, "shapes", None)
    if "grid" in table:
        if shapes is None:
            raise reader.error(
                "placement.grid",
                "a grid of candidate points needs the panels' mode shapes: give "
                "[plant.panel] or [plant.shapes] of a dual_spin plant",
            )
        grid = table["grid"]
        if not isinstance(grid, list) or len(grid) != 2:
            raise reader.error(
                "placement.grid", f"expected [along, across], two integers; got {grid!r:.40}"
            )
        along = reader.integer(grid[0], "placement.grid[0]", 1, 200)
        across = reader.integer(grid[1], "placement.grid[1]", 1, 200)
        directions = (
            _distinct_choices(reader, table["directions"], "placement.directions", ("y", "z", "yz"))
            if "directions" in table
            else ("y", "z")
        )
        if along * across * len(directions) > MAX_CANDIDATES:
            raise reader.error(
                "placement.grid",
                f"{along} x {across} points x {len(directions)} directions = "
                f"{along * across * len(directions)} candidates; at most {MAX_CANDIDATES}",
            )
        points = shapes.grid(along, across)
        for index, point in enumerate(points):
            for direction in directions:
                name = f"F{direction}_{index + 1}"
                locations[name] = ForceAt(tuple(point), direction)
    elif "directions" in table:
        raise reader.error("placement.directions", "needs placement.grid")
    if "torques" in table:
        if not isinstance(plant, DualSpinSpacecraft):
            raise reader.error("placement.torques", "platform torques need a dual_spin plant")
        for axis in _distinct_choices(reader, table["torques"], "placement.torques", ("x", "y")):
            locations[f"T{axis}"] = TorqueOn(axis)
    for name, location in locations.items():
        try:
            columns[name] = dict(
                zip(system.coordinates, influence_column(location, plant), strict=True)
            )
        except WorkbenchError as error:
            raise reader.error("placement", f"candidate {name}: {error}") from None
    units = {name: located_units[location.kind] for name, location in locations.items()}
    if "candidates" in table:
        given = table["candidates"]
        if not isinstance(given, dict) or not given:
            raise reader.error(
                "placement.candidates", "expected a table of candidate tables by name"
            )
        for name, spec in given.items():
            key = f"placement.candidates.{name}"
            if name in columns:
                raise reader.error(key, f"the name {name} is taken by a grid or torque candidate")
            columns[name], unit, limit, locations[name] = _actuator_entry(
                reader, spec, key, system, plant, located_units
            )
            if unit is not None:
                units[name] = unit
            if limit is not None:
                limits[name] = limit
    if not columns and isinstance(plant, FilesModel) and plant.p:
        # a files plant's [plant.columns] are the default candidates
        for name in plant.column_names:
            columns[name] = plant.column(name)
            if plant.column_unit(name) is not None:
                units[name] = plant.column_unit(name)
    if not columns:
        raise reader.error(
            "placement",
            "no candidates: give grid (with [plant.panel] or [plant.shapes]), torques, "
            "[placement.candidates.<name>] tables, or a files plant's [plant.columns]",
        )
    clash = signal_clashes(columns, system)
    if clash:
        raise reader.error(
            "placement", f"candidate names must differ from {SIGNAL_NAMES}; got {', '.join(clash)}"
        )
    if len(columns) > MAX_CANDIDATES:
        raise reader.error(
            "placement",
            f"{len(columns)} candidates; at most {MAX_CANDIDATES} (a coarser grid, fewer "
            "directions or fewer [placement.candidates])",
        )
    try:
        candidates = Actuators.from_columns(system, columns, limits, units or None)
    except WorkbenchError as error:
        raise reader.error("placement", str(error)) from None
    located = [locations.get(name) for name in candidates.names]
    settings = {}  # the keys given; PlacementSpec's defaults for the others
    if "count" in table:
        settings["count"] = reader.integer(
            table["count"], "placement.count", 1, min(candidates.p, 64)
        )
    if "criterion" in table:
        settings["criterion"] = _choice(
            reader, table["criterion"], "placement.criterion", PLACEMENT_CRITERIA
        )
    if "designed_modes" in table:
        settings["designed_modes"] = reader.integer(
            table["designed_modes"], "placement.designed_modes", 1, system.n
        )
    if "exhaustive_limit" in table:
        settings["exhaustive_limit"] = reader.integer(
            table["exhaustive_limit"], "placement.exhaustive_limit", 1, 10**7
        )
    return PlacementSpec(candidates=candidates, locations=tuple(located), **settings)
