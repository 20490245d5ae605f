"""Design files: TOML data describing a plant (and, later, its control).

A design file is data only: it is parsed with `tomllib` and checked key
by key against the schema of docs/designs.md; nothing in it is executed.
Every error names the file and the key path.
"""

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import DesignFileError
from .plant import DualSpinSpacecraft, GyroscopicSystem, calibrate

__all__ = ["CalibrationSpec", "Design", "load_design"]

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
    """

    name: str
    description: str
    plant: object
    calibration: CalibrationSpec = None
    path: Path = None

    def system(self):
        """The plant as a `GyroscopicSystem`."""
        if isinstance(self.plant, GyroscopicSystem):
            return self.plant
        return self.plant.system()

    @property
    def spin_rate(self):
        """The rotor spin rate [rad/s], or None for a matrices plant."""
        return getattr(self.plant, "spin_rate", None)

    def calibrate(self):
        """Run the design's ``[calibration]``: a `CalibrationResult`."""
        if self.calibration is None:
            raise DesignFileError(f"{self.path}: the design has no [calibration] table")
        spec = self.calibration
        return calibrate(self.plant, spec.targets, spec.parameters, bounds=spec.bounds)


class _Reader:
    """Checks values of one parsed file, naming the file and key path."""

    def __init__(self, path):
        self.path = path

    def error(self, key, message):
        where = f"{key}: " if key else ""
        return DesignFileError(f"{self.path}: {where}{message}")

    def table(self, value, key, required=(), optional=()):
        if not isinstance(value, dict):
            raise self.error(key, f"expected a table; got {_kind(value)}")
        missing = [name for name in required if name not in value]
        if missing:
            raise self.error(key, f"missing required key(s): {', '.join(missing)}")
        unknown = sorted(set(value) - set(required) - set(optional))
        if unknown:
            allowed = ", ".join(sorted([*required, *optional]))
            raise self.error(key, f"unknown key(s): {', '.join(unknown)} (allowed: {allowed})")
        return value

    def string(self, value, key):
        if not isinstance(value, str):
            raise self.error(key, f"expected a string; got {_kind(value)}")
        return value

    def number(self, value, key, positive=False, nonzero=False):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(key, f"expected a number; got {_kind(value)}")
        value = float(value)
        if not math.isfinite(value):
            raise self.error(key, f"expected a finite number; got {value}")
        if positive and value <= 0:
            raise self.error(key, f"expected a positive number; got {value:g}")
        if nonzero and value == 0:
            raise self.error(key, "expected a nonzero number; got 0")
        return value

    def numbers(self, value, key, length=None, positive=False):
        if not isinstance(value, list):
            raise self.error(key, f"expected an array of numbers; got {_kind(value)}")
        if length is not None and len(value) != length:
            raise self.error(key, f"expected {length} numbers; got {len(value)}")
        return np.array(
            [self.number(v, f"{key}[{i}]", positive=positive) for i, v in enumerate(value)]
        )

    def strings(self, value, key):
        if not isinstance(value, list):
            raise self.error(key, f"expected an array of strings; got {_kind(value)}")
        return tuple(self.string(v, f"{key}[{i}]") for i, v in enumerate(value))

    def matrix(self, value, key):
        if not isinstance(value, list) or not value:
            raise self.error(key, f"expected a matrix (array of rows); got {_kind(value)}")
        rows = [self.numbers(row, f"{key}[{i}]") for i, row in enumerate(value)]
        if len({row.size for row in rows}) != 1:
            raise self.error(key, "rows have different lengths")
        return np.vstack(rows)


def _kind(value):
    names = {str: "a string", bool: "a boolean", list: "an array", dict: "a table"}
    for kind, name in names.items():
        if isinstance(value, kind):
            return f"{name} {value!r:.40}" if kind is str else name
    return type(value).__name__


def _dual_spin(reader, plant):
    reader.table(
        plant,
        "plant",
        required=("model", *_DUAL_SPIN_NUMBERS, *_DUAL_SPIN_VECTORS),
        optional=("modal_masses", "stiffness_normalization"),
    )
    values = {
        name: reader.number(plant[name], f"plant.{name}", positive=name != "spin_rate",
                            nonzero=True)
        for name in _DUAL_SPIN_NUMBERS
    }
    for name, length in _DUAL_SPIN_VECTORS.items():
        values[name] = reader.numbers(
            plant[name], f"plant.{name}", length, positive=name in ("inertia", "appendage_frequencies")
        )
    given = [key for key in ("modal_masses", "stiffness_normalization") if key in plant]
    if len(given) != 1:
        raise reader.error(
            "plant", "give exactly one of modal_masses and stiffness_normalization "
            f"(m_i Lambda_i^2); got {' and '.join(given) if given else 'neither'}"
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
        return DualSpinSpacecraft(**values)
    except (TypeError, ValueError) as error:
        raise reader.error("plant", str(error)) from None


def _matrices(reader, plant):
    reader.table(plant, "plant", required=("model", "m", "g", "k"), optional=("coordinates",))
    matrices = {name: reader.matrix(plant[name], f"plant.{name}") for name in "mgk"}
    coordinates = None
    if "coordinates" in plant:
        coordinates = reader.strings(plant["coordinates"], "plant.coordinates")
    try:
        return GyroscopicSystem(**matrices, coordinates=coordinates)
    except (TypeError, ValueError) as error:
        raise reader.error("plant", str(error)) from None


_PLANT_MODELS = {"dual_spin": _dual_spin, "matrices": _matrices}


def _calibration(reader, table, plant):
    reader.table(table, "calibration", required=("parameters", "target_frequencies"),
                 optional=("bounds",))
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
    targets = reader.numbers(table["target_frequencies"], "calibration.target_frequencies",
                             positive=True)
    if targets.size == 0 or np.any(np.diff(targets) < 0):
        raise reader.error("calibration.target_frequencies",
                           "expected a nonempty, ascending list of frequencies")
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


def load_design(path):
    """Read and check a design file.

    Parameters
    ----------
    path : str or os.PathLike
        A TOML file following docs/designs.md.

    Returns
    -------
    Design

    Raises
    ------
    DesignFileError
        If the file cannot be read, is not TOML, or breaks the schema
        (unknown keys, wrong types, missing fields, out-of-range values);
        the message names the file and the key path.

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
    path = Path(path)
    reader = _Reader(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise reader.error(None, "cannot read the design file: no such file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise reader.error(None, f"cannot read the design file: {error}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise reader.error(None, f"not valid TOML: {error}") from None
    reader.table(data, None, required=("name", "plant"), optional=("description", "calibration"))
    name = reader.string(data["name"], "name")
    description = reader.string(data.get("description", ""), "description")
    plant_table = reader.table(data["plant"], "plant", required=("model",),
                               optional=tuple(data["plant"]) if isinstance(data["plant"], dict) else ())
    model = reader.string(plant_table["model"], "plant.model")
    if model not in _PLANT_MODELS:
        raise reader.error("plant.model",
                           f"unknown model {model!r} (known: {', '.join(_PLANT_MODELS)})")
    plant = _PLANT_MODELS[model](reader, plant_table)
    calibration = None
    if "calibration" in data:
        calibration = _calibration(reader, data["calibration"], plant)
    return Design(name=name, description=description, plant=plant,
                  calibration=calibration, path=path)
