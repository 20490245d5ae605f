"""``[actuators]``: each actuator by location, by a files plant's column, or by
its influence on the coordinates.

`actuator_entry` reads one actuator table; ``[placement.candidates]``
(`workbench.schema.placement`) takes the same tables.
"""

from __future__ import annotations

import difflib
from typing import TypeAlias, cast

from ..display import listed, quoted, shortened
from ..errors import WorkbenchError
from ..io.reader import Reader
from ..plant import Actuators, DualSpinSpacecraft
from ..plant.coordinates import Coordinates
from ..plant.gyroscopic import SIGNAL_NAMES, PlantModel, signal_clashes
from ..plant.locations import ForceAt, TorqueOn, influence_column
from ..plant.model_files import FilesModel
from .values import choice

__all__ = ["LOCATED_UNITS", "Column", "actuator_entry", "read_actuators"]

#: One actuator's generalized force ``Q`` by coordinate name (a column of ``B_q``).
Column: TypeAlias = dict[str, float]

#: Default units of located actuators (SI; ``unit`` overrides them).
LOCATED_UNITS = {"torque": "N·m", "force": "N"}


def read_actuators(
    reader: Reader, table: object, system: Coordinates, plant: PlantModel | None = None
) -> Actuators:
    """``[actuators]``: one ``[actuators.<name>]`` table per actuator.

    Parameters
    ----------
    reader : Reader
        Names the file in errors.
    table : object
        The parsed ``[actuators]`` table.
    system : Coordinates
        The coordinates the actuators act on (the full plant's).
    plant : object, optional
        The design's plant: a `DualSpinSpacecraft` for actuators by
        location, a `FilesModel` with columns for actuators by column.

    Returns
    -------
    Actuators
    """
    if not isinstance(table, dict) or not table:
        raise reader.error("actuators", "expected a table of actuator tables by name")
    columns: dict[str, Column] = {}
    limits: dict[str, float] = {}
    units: dict[str, str] = {}
    for name, spec in table.items():
        columns[name], unit, limit, _ = actuator_entry(
            reader, spec, f"actuators.{name}", system, plant, LOCATED_UNITS
        )
        if unit is not None:
            units[name] = unit
        if limit is not None:
            limits[name] = limit
    clash = signal_clashes(columns, system)
    if clash:
        raise reader.error(
            "actuators",
            f"actuator names must differ from {SIGNAL_NAMES}; got {listed(clash)}",
        )
    try:
        return Actuators.from_columns(system, columns, limits, units)
    except ValueError as error:
        raise reader.error("actuators", str(error)) from None


def actuator_entry(
    reader: Reader,
    spec: object,
    key: str,
    system: Coordinates,
    plant: PlantModel | None,
    located_units: dict[str, str],
) -> tuple[Column, str | None, float | None, TorqueOn | ForceAt | None]:
    """One actuator table (``[actuators.<name>]``, ``[placement.candidates.<name>]``).

    The table gives a ``kind`` (a torque or a force at a location), a
    ``column`` of a files plant, or an ``influence`` by coordinate; and
    optionally a ``limit`` and a ``unit``.

    Parameters
    ----------
    reader : Reader
        Names the file in errors.
    spec : object
        The parsed table.
    key : str
        Its key path (``actuators.<name>``).
    system : Coordinates
        The coordinates the actuator acts on.
    plant : object
        The design's plant (`DualSpinSpacecraft` for a location,
        `FilesModel` for a column).
    located_units : dict
        The unit of a located actuator without ``unit``, by kind
        (``"torque"``, ``"force"``).

    Returns
    -------
    column : dict
        The generalized force by coordinate name.
    unit : str or None
        None for a raw ``influence`` without a ``unit``, or a column of
        unknown unit.
    limit : float or None
        None if not given.
    location : TorqueOn, ForceAt or None
        None for a raw ``influence`` or a column.
    """
    unit: str | None
    location: TorqueOn | ForceAt | None
    if isinstance(spec, dict) and "kind" in spec:
        entry = spec
        column, location = _located_actuator(reader, entry, key, system, plant)
        unit = located_units[location.kind]
    elif isinstance(spec, dict) and "column" in spec:
        entry = reader.table(spec, key, required=("column",), optional=("limit", "unit"))
        column, unit = _file_column(reader, entry["column"], f"{key}.column", plant)
        location = None
    else:
        entry = reader.table(spec, key, required=("influence",), optional=("limit", "unit"))
        column = _influence_table(reader, entry["influence"], f"{key}.influence", system)
        unit = location = None
    limit = (
        reader.number(entry["limit"], f"{key}.limit", positive=True) if "limit" in entry else None
    )
    if "unit" in entry:
        unit = reader.string(entry["unit"], f"{key}.unit")
        if not unit.strip():
            raise reader.error(f"{key}.unit", 'expected a unit ("N", "N·m"); got ""')
    return column, unit, limit, location


def _file_column(
    reader: Reader, value: object, key: str, plant: PlantModel | None
) -> tuple[Column, str | None]:
    """``column = "<name>"``: a column of a files plant's ``[plant.columns]``."""
    name = reader.string(value, key)
    if not isinstance(plant, FilesModel) or not plant.p:
        raise reader.error(
            key,
            "a column needs a files plant with [plant.columns] (a columns file); give this "
            "actuator's influence instead",
        )
    names = cast(tuple[str, ...], plant.column_names)  # a tuple once the model is built
    if name not in names:
        close = difflib.get_close_matches(name, names, n=1)
        known = listed(names, 12)
        raise reader.error(
            key,
            f"no column {quoted(name)} in {plant.paths['columns']}"
            + (f" (did you mean {shortened(close[0])}?)" if close else "")
            + f"; known: {known}",
        )
    return plant.column(name), plant.column_unit(name)


def _influence_table(reader: Reader, table: object, key: str, system: Coordinates) -> Column:
    """``influence = { coordinate = value, ... }``: one column of ``B_q``."""
    influence = reader.table(table, key, optional=system.coordinates)
    if not influence:
        raise reader.error(key, "expected at least one coordinate")
    return {
        coordinate: reader.number(value, f"{key}.{coordinate}")
        for coordinate, value in influence.items()
    }


def _located_actuator(
    reader: Reader, spec: dict[str, object], key: str, system: Coordinates, plant: PlantModel | None
) -> tuple[Column, TorqueOn | ForceAt]:
    """An actuator given by ``kind`` (Sec. V, Eqs. 50): its column and location."""
    kind = reader.string(spec["kind"], f"{key}.kind")
    actuator: TorqueOn | ForceAt
    if kind == "torque":
        reader.table(spec, key, required=("kind", "axis"), optional=("limit", "unit"))
        actuator = TorqueOn(choice(reader, spec["axis"], f"{key}.axis", ("x", "y")))
    elif kind == "force":
        reader.table(spec, key, required=("kind", "point", "direction"), optional=("limit", "unit"))
        point = reader.numbers(spec["point"], f"{key}.point", 2)
        direction = _direction(reader, spec["direction"], f"{key}.direction")
        actuator = ForceAt(tuple(point), direction)
    else:
        raise reader.error(
            f"{key}.kind",
            'expected "torque" (on the platform) or "force" (at a panel point); '
            f"got {quoted(kind)}",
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


def _direction(reader: Reader, value: object, key: str) -> str | tuple[float, float]:
    """A force direction: "y", "z", "yz" or ``[c_y, c_z]``."""
    if isinstance(value, list):
        pair = reader.numbers(value, key, 2)
        if not pair.any():
            raise reader.error(key, "expected a nonzero [c_y, c_z]; got [0, 0]")
        return (float(pair[0]), float(pair[1]))
    return choice(reader, value, key, ("y", "z", "yz"))
