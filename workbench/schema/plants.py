"""``[plant]`` by its model, and ``[calibration]`` (which fits the plant's parameters).

`PLANT_MODELS` maps each ``model`` of a design file to its reader:
``dual_spin`` (the spacecraft's physical parameters, or a panel or a shape
table for its modes), ``matrices`` (``m``, ``g`` and ``k`` in the file) and
``files`` (matrices in files beside the design file); either of the last
two takes ``[[plant.bearings]]``, bearing coefficients tabulated against the
spin rate (`read_bearings`). Errors a plant class raises are reported on the
keys that built the value.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..display import listed, quoted
from ..errors import WorkbenchError
from ..io.reader import Reader, kind_of
from ..limits import MAX_MEMORY
from ..plant import DualSpinSpacecraft, GyroscopicSystem
from ..plant.bearings import COEFFICIENTS, INTERPOLATIONS, BearingCoefficients, with_bearings
from ..plant.gyroscopic import PlantModel
from ..plant.model_files import FilesModel
from ..plant.panel import CantileverPanel, ShapeTable
from ..plant.second_order import modal_damping, rayleigh_damping
from ..plant.spinning import SpinningMatrices
from ..types import FloatArray
from .specs import CalibrationSpec
from .values import choice

__all__ = [
    "PLANT_MODELS",
    "read_bearings",
    "read_calibration",
    "read_dual_spin",
    "read_files",
    "read_matrices",
]

#: The scalar parameters of a dual-spin plant (and those a calibration may fit).
_DUAL_SPIN_NUMBERS = ("rotor_transverse_inertia", "rotor_axial_inertia", "spin_rate")

#: The vectors of a dual-spin plant, with their lengths.
_DUAL_SPIN_VECTORS = {"inertia": 3, "appendage_frequencies": 6, "a": 6, "b": 6}

#: The keys of ``[plant.panel]`` (`CantileverPanel`).
_PANEL_KEYS = (
    "length",
    "width",
    "mass",
    "root_radius",
    "out_of_plane_rigidity",
    "in_plane_rigidity",
    "torsional_rigidity",
)


def read_dual_spin(reader: Reader, plant: object) -> DualSpinSpacecraft:
    """``model = "dual_spin"``: the spacecraft of the paper, checked.

    The modes are given by their frequencies, ``a``, ``b`` and modal masses
    (or ``stiffness_normalization``), with an optional ``[plant.shapes]``
    table of mode shapes; or by a ``[plant.panel]`` from which they are
    computed.

    Parameters
    ----------
    reader : Reader
        Names the file in errors.
    plant : object
        The parsed ``[plant]`` table.

    Returns
    -------
    DualSpinSpacecraft
        A plant whose matrices are usable (`DualSpinSpacecraft.system`).
    """
    if isinstance(plant, dict) and "panel" in plant:
        return _read_panel_craft(reader, plant)
    table = reader.table(
        plant,
        "plant",
        required=("model", *_DUAL_SPIN_NUMBERS, *_DUAL_SPIN_VECTORS),
        optional=("modal_masses", "stiffness_normalization", "shapes"),
    )
    values: dict[str, Any] = {  # the constructor's arguments, checked by it
        name: reader.number(
            table[name], f"plant.{name}", positive=name != "spin_rate", nonzero=True
        )
        for name in _DUAL_SPIN_NUMBERS
    }
    for name, length in _DUAL_SPIN_VECTORS.items():
        values[name] = reader.numbers(
            table[name],
            f"plant.{name}",
            length,
            positive=name in ("inertia", "appendage_frequencies"),
        )
    given = [key for key in ("modal_masses", "stiffness_normalization") if key in table]
    if len(given) != 1:
        raise reader.error(
            "plant",
            "give exactly one of modal_masses and stiffness_normalization "
            f"(m_i Lambda_i^2); got {' and '.join(given) if given else 'neither'}",
        )
    if given[0] == "modal_masses":
        values["modal_masses"] = reader.numbers(
            table["modal_masses"], "plant.modal_masses", 6, positive=True
        )
    else:
        normalization = reader.number(
            table["stiffness_normalization"], "plant.stiffness_normalization", positive=True
        )
        values["modal_masses"] = normalization / values["appendage_frequencies"] ** 2
    if "shapes" in table:
        values["shapes"] = _read_shape_table(reader, table["shapes"])
    try:
        craft = DualSpinSpacecraft(**values)
    except WorkbenchError as error:
        message = str(error)
        if message.startswith("shapes: "):
            raise reader.error("plant.shapes", message.removeprefix("shapes: ")) from None
        raise reader.error("plant", message) from None
    return _checked_craft(reader, craft)


def _checked_craft(reader: Reader, craft: DualSpinSpacecraft) -> DualSpinSpacecraft:
    """`craft`, once its matrices are built (an error names the keys behind them)."""
    try:
        craft.system()
    except WorkbenchError as error:
        raise reader.error("plant", _dual_spin_context(str(error), craft)) from None
    return craft


def _read_panel_craft(reader: Reader, plant: object) -> DualSpinSpacecraft:
    """``[plant]`` with ``[plant.panel]``: Lambda_i, m_i, a_i, b_i from the panel."""
    table = reader.table(
        plant, "plant", required=("model", *_DUAL_SPIN_NUMBERS, "inertia", "panel")
    )
    panel_table = reader.table(table["panel"], "plant.panel", required=_PANEL_KEYS)
    panel_values = {
        name: reader.number(
            panel_table[name], f"plant.panel.{name}", positive=name != "root_radius"
        )
        for name in _PANEL_KEYS
    }
    if panel_values["root_radius"] < 0:
        raise reader.error(
            "plant.panel.root_radius",
            f"expected a number >= 0; got {panel_values['root_radius']:g}",
        )
    values: dict[str, Any] = {  # the constructor's arguments, checked by it
        name: reader.number(
            table[name], f"plant.{name}", positive=name != "spin_rate", nonzero=True
        )
        for name in _DUAL_SPIN_NUMBERS
    }
    values["inertia"] = reader.numbers(table["inertia"], "plant.inertia", 3, positive=True)
    try:
        panel = CantileverPanel(**panel_values)
        craft = DualSpinSpacecraft.from_panel(panel, **values)
    except WorkbenchError as error:
        raise reader.error("plant", str(error)) from None
    return _checked_craft(reader, craft)


def _read_shape_table(reader: Reader, table: object) -> ShapeTable:
    """``[plant.shapes]``: the panel modes as data at nodes (`ShapeTable`)."""
    shapes_table = reader.table(
        table,
        "plant.shapes",
        required=("points", "masses", "u_y", "u_z"),
        optional=("root_radius", "tolerance"),
    )
    points = reader.matrix(shapes_table["points"], "plant.shapes.points")
    masses = reader.numbers(shapes_table["masses"], "plant.shapes.masses", positive=True)
    shapes = {
        name: reader.matrix(shapes_table[name], f"plant.shapes.{name}") for name in ("u_y", "u_z")
    }
    radius = (
        reader.number(shapes_table["root_radius"], "plant.shapes.root_radius")
        if "root_radius" in shapes_table
        else 0.0
    )
    tolerance = (
        reader.number(shapes_table["tolerance"], "plant.shapes.tolerance", positive=True)
        if "tolerance" in shapes_table
        else 1e-6
    )
    try:
        return ShapeTable(points, masses, shapes["u_y"], shapes["u_z"], radius, tolerance)
    except WorkbenchError as error:
        message = str(error)
        # the key the message starts with, if it names one of the table's arrays
        field = next(
            (name for name in ("points", "masses", "u_y", "u_z") if message.startswith(name)),
            None,
        )
        key = "plant.shapes" if field is None else f"plant.shapes.{field}"
        raise reader.error(key, message) from None


def _dual_spin_context(message: str, craft: DualSpinSpacecraft) -> str:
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


def read_matrices(reader: Reader, plant: object) -> GyroscopicSystem | SpinningMatrices:
    """``model = "matrices"``: ``m``, ``g`` and ``k`` written in the design file.

    With ``spin_rate`` (and ``g_per_rate``, ``h_per_rate``: the gyroscopic and
    circulatory matrices per unit spin rate) the plant is a
    `SpinningMatrices`, whose spin rate the Campbell diagram and the
    robustness vary.

    Parameters
    ----------
    reader : Reader
        Names the file in errors.
    plant : object
        The parsed ``[plant]`` table.

    Returns
    -------
    GyroscopicSystem or SpinningMatrices
    """
    table = reader.table(
        plant,
        "plant",
        required=("model", "m", "g", "k"),
        optional=(
            "coordinates",
            "units",
            "c",
            "h",
            "damping",
            "spin_rate",
            "g_per_rate",
            "h_per_rate",
            "bearings",
        ),
    )
    matrices = {name: reader.matrix(table[name], f"plant.{name}") for name in "mgk"}
    extra = {name: reader.matrix(table[name], f"plant.{name}") for name in "ch" if name in table}
    per_rate = {
        name: reader.matrix(table[name], f"plant.{name}")
        for name in ("g_per_rate", "h_per_rate")
        if name in table
    }
    if per_rate and "spin_rate" not in table:
        raise reader.error(
            "plant.spin_rate",
            f"{' and '.join(per_rate)} give matrices per unit spin rate: give the spin_rate too",
        )
    coordinates = units = None
    if "coordinates" in table:
        coordinates = reader.strings(table["coordinates"], "plant.coordinates")
    if "units" in table:
        units = _units_value(reader, table["units"], "plant.units")
    if "damping" in table and "c" in extra:
        raise reader.error("plant.damping", "give c or [plant.damping], not both")
    try:
        # one unit for all is a string: GyroscopicSystem takes it (and stores the tuple)
        system = GyroscopicSystem(**matrices, **extra, coordinates=coordinates, units=units)
    except WorkbenchError as error:
        raise reader.error("plant", str(error)) from None
    if "damping" in table:  # of the structure as given: m and k before any bearings
        dense_m, dense_k = np.asarray(system.m), np.asarray(system.k)
        system = system.replace(c=_read_damping(reader, table["damping"], dense_m, dense_k))
    rate = reader.number(table["spin_rate"], "plant.spin_rate") if "spin_rate" in table else None
    bearings = (
        read_bearings(reader, table["bearings"], system.coordinates, rate)
        if "bearings" in table
        else ()
    )
    if rate is None:
        try:  # constant bearings only (read_bearings refuses tables without a spin rate)
            return with_bearings(system, bearings)
        except WorkbenchError as error:
            raise reader.error("plant.bearings", f"with the bearings added: {error}") from None
    try:
        return SpinningMatrices(
            system.m,
            system.g,
            system.k,
            c=system.c,
            h=system.h,
            spin_rate=rate,
            bearings=bearings,
            coordinates=system.coordinates,
            units=system.units,
            **per_rate,
        )
    except WorkbenchError as error:
        raise reader.error("plant", str(error)) from None


def read_bearings(
    reader: Reader, value: object, names: Sequence[str], spin_rate: float | None
) -> tuple[BearingCoefficients, ...]:
    """``[[plant.bearings]]``: bearing coefficients, constant or tabulated against the spin rate.

    Each table names the two coordinates it acts on (``coordinates = ["x3",
    "y3"]``), optionally the ``spin_rates`` it is tabulated at, and any of
    ``kxx``, ``kxy``, ``kyx``, ``kyy``, ``cxx``, ``cxy``, ``cyx``, ``cyy`` (a
    number, or one per spin rate; absent: 0; the direct damping ``cxx``,
    ``cyy`` nonnegative) and the ``interpolation`` between the rows
    (``"linear"``, the default, or ``"ross"``: ROSS's rule).

    Parameters
    ----------
    reader : Reader
        Names the file in errors.
    value : object
        The parsed ``plant.bearings`` (an array of tables).
    names : sequence of str
        The plant's coordinate names.
    spin_rate : float or None
        The plant's ``spin_rate``: a tabulated bearing needs one, within its
        table.

    Returns
    -------
    tuple of BearingCoefficients
        Each named ``plant.bearings[i]`` (for the messages of a spin rate
        outside its table).
    """
    if not isinstance(value, list) or not all(isinstance(item, dict) for item in value):
        raise reader.error(
            "plant.bearings",
            "expected an array of tables ([[plant.bearings]] blocks, or "
            f"bearings = [{{coordinates = [...], kxx = ...}}]); got {kind_of(value)}",
        )
    if not value:
        raise reader.error("plant.bearings", "expected at least one bearing; got none")
    return tuple(
        _read_bearing(reader, item, f"plant.bearings[{index}]", names, spin_rate)
        for index, item in enumerate(value)
    )


def _read_bearing(
    reader: Reader, value: object, key: str, names: Sequence[str], spin_rate: float | None
) -> BearingCoefficients:
    """One ``[[plant.bearings]]`` table, checked key by key."""
    table = reader.table(
        value,
        key,
        required=("coordinates",),
        optional=("spin_rates", "interpolation", *COEFFICIENTS),
    )
    coordinates = reader.strings(table["coordinates"], f"{key}.coordinates")
    if len(coordinates) != 2:
        raise reader.error(
            f"{key}.coordinates",
            f"expected the two coordinates [x, y] the bearing acts on; got {len(coordinates)}",
        )
    for coordinate in coordinates:
        if coordinate not in names:
            raise reader.error(
                f"{key}.coordinates",
                f"no coordinate {quoted(coordinate)} in the plant (its coordinates: "
                f"{listed(names)})",
            )
    if coordinates[0] == coordinates[1]:
        raise reader.error(
            f"{key}.coordinates", f"x and y must differ; got {quoted(coordinates[0])} twice"
        )
    rates = None
    if "spin_rates" in table:
        rates = reader.numbers(table["spin_rates"], f"{key}.spin_rates")
        if rates.size == 0:
            raise reader.error(f"{key}.spin_rates", "expected at least one spin rate; got none")
        if np.any(np.diff(rates) <= 0):
            raise reader.error(
                f"{key}.spin_rates",
                f"expected strictly increasing spin rates [rad/s]; got {_shown(rates)}",
            )
    rows = 1 if rates is None else rates.size
    given = [name for name in COEFFICIENTS if name in table]
    if not given:
        raise reader.error(key, f"give at least one coefficient ({', '.join(COEFFICIENTS)})")
    coefficients: dict[str, float | FloatArray] = {}
    for name in given:
        raw = table[name]
        if not isinstance(raw, list):
            coefficients[name] = reader.number(raw, f"{key}.{name}")
            continue
        if rates is None:
            raise reader.error(
                f"{key}.{name}",
                f"has {len(raw)} values; expected a number (a list needs {key}.spin_rates, "
                "one value per spin rate)",
            )
        if len(raw) != rows:
            raise reader.error(
                f"{key}.{name}", f"has {len(raw)} values; expected {rows} (one per spin rate)"
            )
        coefficients[name] = reader.numbers(raw, f"{key}.{name}")
    for name in ("cxx", "cyy"):  # direct damping: a bearing takes energy out
        values = np.atleast_1d(coefficients.get(name, 0.0))
        if np.any(values < 0):
            row = int(np.argmax(values < 0))
            at = ""
            if rates is not None and values.size > 1:
                at = f" at spin_rates[{row}] = {rates[row]:g} rad/s"
            raise reader.error(
                f"{key}.{name}",
                f"expected a nonnegative direct damping [N s/m]; got {values[row]:g}{at}",
            )
    interpolation = (
        choice(reader, table["interpolation"], f"{key}.interpolation", INTERPOLATIONS)
        if "interpolation" in table
        else "linear"
    )
    if rows > 1:
        low, high = float(rates[0]), float(rates[-1])  # type: ignore[index]
        if spin_rate is None:
            raise reader.error(
                "plant.spin_rate",
                f"{key} is tabulated against the spin rate ({rows} spin_rates, {low:g} to "
                f"{high:g} rad/s): give the spin_rate too",
            )
        if not low <= spin_rate <= high:
            raise reader.error(
                "plant.spin_rate",
                f"{spin_rate:g} rad/s is outside {key}.spin_rates ({low:g} to {high:g} rad/s): "
                "a bearing table is interpolated, never extrapolated",
            )
    try:
        return BearingCoefficients(
            coordinates, spin_rates=rates, interpolation=interpolation, name=key, **coefficients
        )
    except WorkbenchError as error:
        raise reader.error(key, str(error)) from None


def _shown(values: FloatArray) -> str:
    """A short list of numbers for a message."""
    return "[" + ", ".join(f"{v:g}" for v in values[:6]) + (", ...]" if values.size > 6 else "]")


def _read_damping(reader: Reader, value: object, m: FloatArray, k: FloatArray) -> FloatArray:
    """``[plant.damping]``: ``ratio`` (one, or per mode) or Rayleigh ``alpha``, ``beta``."""
    table = reader.table(value, "plant.damping", optional=("ratio", "alpha", "beta"))
    if "ratio" in table and ("alpha" in table or "beta" in table):
        raise reader.error("plant.damping", "give ratio or alpha/beta (Rayleigh), not both")
    if not table:
        raise reader.error("plant.damping", "give ratio, or alpha and/or beta")
    n = m.shape[0]
    if "ratio" in table:
        raw = table["ratio"]
        ratios = (
            np.full(n, reader.number(raw, "plant.damping.ratio"))
            if not isinstance(raw, list)
            else reader.numbers(raw, "plant.damping.ratio", length=n)
        )
        if np.any(ratios < 0) or np.any(ratios >= 1):
            raise reader.error(
                "plant.damping.ratio",
                f"expected ratios in [0, 1); got {ratios.min():g} to {ratios.max():g}",
            )
        return modal_damping(m, k, ratios)
    alpha = reader.number(table.get("alpha", 0.0), "plant.damping.alpha")
    beta = reader.number(table.get("beta", 0.0), "plant.damping.beta")
    for name, number in (("alpha", alpha), ("beta", beta)):
        if number < 0:
            raise reader.error(
                f"plant.damping.{name}", f"expected a nonnegative number; got {number:g}"
            )
    return rayleigh_damping(m, k, alpha, beta)


def _file_key(reader: Reader, value: object, key: str) -> str:
    """A path of a file named by a design key (relative to the design file)."""
    path = reader.string(value, key)
    if not path.strip():
        raise reader.error(key, 'expected a file path ("rotor_k.npz"); got ""')
    return path


def _units_value(reader: Reader, value: object, key: str) -> str | tuple[str, ...]:
    """``units``: one string for all, or an array of strings."""
    return reader.string(value, key) if isinstance(value, str) else reader.strings(value, key)


def _names_value(reader: Reader, value: object, key: str) -> str | tuple[str, ...]:
    """Names as a file holding them (a string), or an array of strings."""
    return _file_key(reader, value, key) if isinstance(value, str) else reader.strings(value, key)


def read_files(reader: Reader, plant: object, max_memory: int = MAX_MEMORY) -> FilesModel:
    """``model = "files"``: m, g, k (and actuator columns) from matrix files.

    Paths are relative to the design file's folder; the files are read
    by `workbench.plant.model_files` (docs/designs.md, the ``files`` model),
    their headers checked against `max_memory` before their entries are read.

    Parameters
    ----------
    reader : Reader
        Names the file in errors; its folder is where the paths start.
    plant : object
        The parsed ``[plant]`` table.
    max_memory : int
        The design's ``[limits] memory_mb`` [bytes].

    Returns
    -------
    FilesModel
        The model, its system built (`FilesModel.check`).
    """
    table = reader.table(
        plant,
        "plant",
        required=("model", "m", "k"),
        optional=("g", "spin_rate", "coordinates", "units", "columns", "bearings"),
    )
    files = {
        name: _file_key(reader, table[name], f"plant.{name}") for name in "mgk" if name in table
    }
    spin_rate = None
    if "spin_rate" in table:
        spin_rate = reader.number(table["spin_rate"], "plant.spin_rate", nonzero=True)
        if "g" not in table:
            raise reader.error(
                "plant.spin_rate",
                "a spin rate scales the gyroscopic matrix per unit spin rate (g = spin_rate x "
                "the g file): give plant.g too",
            )
    coordinates = units = None
    if "coordinates" in table:
        coordinates = _names_value(reader, table["coordinates"], "plant.coordinates")
    if "units" in table:
        units = _units_value(reader, table["units"], "plant.units")
    columns: dict[str, Any] = {}  # from_files' keyword arguments
    if "columns" in table:
        columns_table = reader.table(
            table["columns"], "plant.columns", required=("file",), optional=("names", "units")
        )
        columns["columns"] = _file_key(reader, columns_table["file"], "plant.columns.file")
        if "names" in columns_table:
            columns["column_names"] = _names_value(
                reader, columns_table["names"], "plant.columns.names"
            )
        if "units" in columns_table:
            columns["column_units"] = _units_value(
                reader, columns_table["units"], "plant.columns.units"
            )
    base = None if reader.path is None else reader.path.parent
    try:
        model = FilesModel.from_files(
            files["m"],
            files["k"],
            files.get("g"),
            spin_rate=spin_rate,
            coordinates=coordinates,
            units=units,
            base=base,
            prefix="plant.",
            max_memory=max_memory,
            limit_name="[limits] memory_mb",
            **columns,
        )
    except WorkbenchError as error:
        raise reader.error(None, str(error)) from None
    if "bearings" in table:  # on the names the coordinates file gave
        assert model.coordinates is not None  # construction names every coordinate
        bearings = read_bearings(reader, table["bearings"], model.coordinates, spin_rate)
        model = model.replace(bearings=bearings)
    try:
        return model.check()
    except WorkbenchError as error:
        raise reader.error(None, str(error)) from None


#: The reader of each ``[plant] model``.
PLANT_MODELS: dict[str, Callable[[Reader, object], PlantModel]] = {
    "dual_spin": read_dual_spin,
    "matrices": read_matrices,
    "files": read_files,
}


def read_calibration(reader: Reader, table: object, plant: PlantModel) -> CalibrationSpec:
    """``[calibration]``: which scalar parameters of a dual-spin plant to fit to
    which reported frequencies, and the bounds of the coarse search.

    Parameters
    ----------
    reader : Reader
        Names the file in errors.
    table : object
        The parsed ``[calibration]`` table.
    plant : object
        The design's plant (only a `DualSpinSpacecraft` has parameters to fit).

    Returns
    -------
    CalibrationSpec
    """
    calibration = reader.table(
        table, "calibration", required=("parameters", "target_frequencies"), optional=("bounds",)
    )
    parameters = reader.strings(calibration["parameters"], "calibration.parameters")
    if not parameters:
        raise reader.error("calibration.parameters", "expected at least one parameter")
    for name in parameters:
        if name not in _DUAL_SPIN_NUMBERS or not isinstance(plant, DualSpinSpacecraft):
            raise reader.error(
                "calibration.parameters",
                f"{quoted(name)} is not a scalar parameter of the plant "
                f"(one of: {', '.join(_DUAL_SPIN_NUMBERS)})",
            )
    targets = reader.numbers(
        calibration["target_frequencies"], "calibration.target_frequencies", positive=True
    )
    if targets.size == 0 or np.any(np.diff(targets) < 0):
        raise reader.error(
            "calibration.target_frequencies", "expected a nonempty, ascending list of frequencies"
        )
    bounds: dict[str, tuple[float, float]] = {}
    if "bounds" in calibration:
        reader.table(calibration["bounds"], "calibration.bounds", optional=parameters)
        for name, pair in calibration["bounds"].items():
            key = f"calibration.bounds.{name}"
            low, high = reader.numbers(pair, key, length=2)
            if not low < high:
                raise reader.error(key, f"expected [low, high] with low < high; got {pair}")
            bounds[name] = (float(low), float(high))
    return CalibrationSpec(parameters=parameters, targets=targets, bounds=bounds)
