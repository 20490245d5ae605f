"""``[placement]``: the candidate actuators of the placement search, and its settings.

Candidates come, in this order, from a grid of panel points (``grid`` and
``directions``), from platform torques (``torques``) and from
``[placement.candidates.<name>]`` tables (as ``[actuators.<name>]``); a
files plant's ``[plant.columns]`` are the candidates when none of these is
given. The search itself is `workbench.analysis.placement`.
"""

from __future__ import annotations

from typing import TypedDict, cast

from ..display import listed, shortened
from ..errors import WorkbenchError
from ..io.reader import Reader
from ..plant import Actuators, DualSpinSpacecraft
from ..plant.coordinates import Coordinates
from ..plant.gyroscopic import SIGNAL_NAMES, PlantModel, signal_clashes
from ..plant.locations import ForceAt, TorqueOn, influence_column
from ..plant.model_files import FilesModel
from .actuators import LOCATED_UNITS, Column, actuator_entry
from .specs import PlacementSpec
from .values import choice, distinct_choices

__all__ = [
    "MAX_CANDIDATES",
    "MAX_PLACEMENT_SETS",
    "PLACEMENT_CRITERIA",
    "PLACEMENT_METHODS",
    "read_placement",
]

#: Most placement candidates a design may have (their Gram matrices are c x c).
MAX_CANDIDATES = 2000

#: Default of ``[limits] placement_sets``: the most sets a placement search
#: may score, each counted by its cost (workbench/analysis/placement.py):
#: at most a few minutes of scoring on one core.
MAX_PLACEMENT_SETS = 10_000_000

#: The placement criteria (workbench/analysis/placement.py documents each).
PLACEMENT_CRITERIA = ("realization", "reach", "gramian", "max_real_part")

#: The search routes (workbench.analysis.placement.search_placement).
PLACEMENT_METHODS = ("auto", "exhaustive", "greedy+swap", "greedy")

#: The keys of ``[placement]``.
_PLACEMENT_KEYS = (
    "count",
    "criterion",
    "designed_modes",
    "exhaustive_limit",
    "method",
    "grid",
    "directions",
    "torques",
    "candidates",
    "torque_unit",
    "force_unit",
)


class _Settings(TypedDict, total=False):
    """The search settings a ``[placement]`` table gives (`PlacementSpec`'s
    defaults for the others)."""

    count: int
    criterion: str
    designed_modes: int
    exhaustive_limit: int
    method: str


def read_placement(
    reader: Reader, table: object, system: Coordinates, plant: PlantModel
) -> PlacementSpec:
    """``[placement]``: candidates (a panel grid, platform torques, a table) and defaults.

    Parameters
    ----------
    reader : Reader
        Names the file in errors.
    table : object
        The parsed ``[placement]`` table.
    system : Coordinates
        The coordinates the candidates act on (the full plant's).
    plant : object
        The design's plant: a grid needs a `DualSpinSpacecraft` with mode
        shapes, torques a `DualSpinSpacecraft`; a `FilesModel`'s columns are
        the default candidates.

    Returns
    -------
    PlacementSpec
        The candidates, each with its location (None for an ``influence``
        table or a column), and the search settings given.
    """
    placement = reader.table(table, "placement", optional=_PLACEMENT_KEYS)
    located_units = _located_units(reader, placement)
    located: dict[str, TorqueOn | ForceAt] = {
        **_grid_candidates(reader, placement, plant),
        **_torque_candidates(reader, placement, plant),
    }
    columns = _located_columns(reader, located, system, plant)
    units = {name: located_units[location.kind] for name, location in located.items()}
    locations: dict[str, TorqueOn | ForceAt | None] = dict(located)
    limits: dict[str, float] = {}
    if "candidates" in placement:
        _table_candidates(
            reader,
            placement["candidates"],
            system,
            plant,
            located_units,
            columns,
            units,
            limits,
            locations,
        )
    if not columns:  # no candidate (so no unit) yet: a files plant's columns, if any
        columns, units = _files_candidates(plant)
    candidates = _checked_candidates(reader, columns, limits, units, system)
    return PlacementSpec(
        candidates=candidates,
        locations=tuple(locations.get(name) for name in candidates.names),
        **_search_settings(reader, placement, candidates, system),
    )


def _located_units(reader: Reader, placement: dict[str, object]) -> dict[str, str]:
    """The unit of each kind of located candidate: `LOCATED_UNITS`, or
    ``torque_unit`` and ``force_unit``."""
    located_units = dict(LOCATED_UNITS)
    for kind in ("torque", "force"):
        if f"{kind}_unit" in placement:
            unit = reader.string(placement[f"{kind}_unit"], f"placement.{kind}_unit")
            if not unit.strip():
                raise reader.error(f"placement.{kind}_unit", 'expected a unit ("N", "N·m"); got ""')
            located_units[kind] = unit
    return located_units


def _grid_candidates(
    reader: Reader, placement: dict[str, object], plant: PlantModel
) -> dict[str, ForceAt]:
    """``grid = [along, across]`` and ``directions``: a force at each grid point
    of the panels, along each direction (``F<direction>_<point>``)."""
    if "grid" not in placement:
        if "directions" in placement:
            raise reader.error("placement.directions", "needs placement.grid")
        return {}
    shapes = plant.shapes if isinstance(plant, DualSpinSpacecraft) else None
    if shapes is None:
        raise reader.error(
            "placement.grid",
            "a grid of candidate points needs the panels' mode shapes: give "
            "[plant.panel] or [plant.shapes] of a dual_spin plant",
        )
    grid = placement["grid"]
    if not isinstance(grid, list) or len(grid) != 2:
        raise reader.error(
            "placement.grid",
            f"expected [along, across], two integers; got {shortened(repr(grid), 40)}",
        )
    along = reader.integer(grid[0], "placement.grid[0]", 1, 200)
    across = reader.integer(grid[1], "placement.grid[1]", 1, 200)
    directions = (
        distinct_choices(reader, placement["directions"], "placement.directions", ("y", "z", "yz"))
        if "directions" in placement
        else ("y", "z")
    )
    if along * across * len(directions) > MAX_CANDIDATES:
        raise reader.error(
            "placement.grid",
            f"{along} x {across} points x {len(directions)} directions = "
            f"{along * across * len(directions)} candidates; at most {MAX_CANDIDATES}",
        )
    locations: dict[str, ForceAt] = {}
    for index, point in enumerate(shapes.grid(along, across)):
        for direction in directions:
            locations[f"F{direction}_{index + 1}"] = ForceAt(tuple(point), direction)
    return locations


def _torque_candidates(
    reader: Reader, placement: dict[str, object], plant: PlantModel
) -> dict[str, TorqueOn]:
    """``torques = ["x", "y"]``: a torque on the platform about each axis (``T<axis>``)."""
    if "torques" not in placement:
        return {}
    if not isinstance(plant, DualSpinSpacecraft):
        raise reader.error("placement.torques", "platform torques need a dual_spin plant")
    axes = distinct_choices(reader, placement["torques"], "placement.torques", ("x", "y"))
    return {f"T{axis}": TorqueOn(axis) for axis in axes}


def _located_columns(
    reader: Reader, located: dict[str, TorqueOn | ForceAt], system: Coordinates, plant: PlantModel
) -> dict[str, Column]:
    """The column of ``B_q`` of each grid or torque candidate (Eqs. 50)."""
    columns: dict[str, Column] = {}
    craft = cast(DualSpinSpacecraft, plant)  # grid and torque candidates need a dual_spin plant
    for name, location in located.items():
        try:
            columns[name] = dict(
                zip(system.coordinates, influence_column(location, craft), strict=True)
            )
        except WorkbenchError as error:
            raise reader.error("placement", f"candidate {name}: {error}") from None
    return columns


def _table_candidates(
    reader: Reader,
    given: object,
    system: Coordinates,
    plant: PlantModel,
    located_units: dict[str, str],
    columns: dict[str, Column],
    units: dict[str, str],
    limits: dict[str, float],
    locations: dict[str, TorqueOn | ForceAt | None],
) -> None:
    """``[placement.candidates.<name>]``: actuator tables (`actuator_entry`),
    added to the candidates so far (`columns`, `units`, `limits` and
    `locations` by name); a name may not be a grid or torque candidate's."""
    if not isinstance(given, dict) or not given:
        raise reader.error("placement.candidates", "expected a table of candidate tables by name")
    for name, spec in given.items():
        key = f"placement.candidates.{name}"
        if name in columns:
            raise reader.error(key, f"the name {name} is taken by a grid or torque candidate")
        columns[name], unit, limit, locations[name] = actuator_entry(
            reader, spec, key, system, plant, located_units
        )
        if unit is not None:
            units[name] = unit
        if limit is not None:
            limits[name] = limit


def _files_candidates(plant: PlantModel) -> tuple[dict[str, Column], dict[str, str]]:
    """A files plant's ``[plant.columns]``, the default candidates (none for
    another plant), and the units of those whose unit is known."""
    columns: dict[str, Column] = {}
    units: dict[str, str] = {}
    if isinstance(plant, FilesModel) and plant.p:
        for name in cast(tuple[str, ...], plant.column_names):  # a tuple once built
            columns[name] = plant.column(name)
            unit = plant.column_unit(name)
            if unit is not None:
                units[name] = unit
    return columns, units


def _checked_candidates(
    reader: Reader,
    columns: dict[str, Column],
    limits: dict[str, float],
    units: dict[str, str],
    system: Coordinates,
) -> Actuators:
    """The candidates as `Actuators`: some, none named as a signal, at most
    `MAX_CANDIDATES`."""
    if not columns:
        raise reader.error(
            "placement",
            "no candidates: give grid (with [plant.panel] or [plant.shapes]), torques, "
            "[placement.candidates.<name>] tables, or a files plant's [plant.columns]",
        )
    clash = signal_clashes(columns, system)
    if clash:
        raise reader.error(
            "placement",
            f"candidate names must differ from {SIGNAL_NAMES}; got {listed(clash)}",
        )
    if len(columns) > MAX_CANDIDATES:
        raise reader.error(
            "placement",
            f"{len(columns)} candidates; at most {MAX_CANDIDATES} (a coarser grid, fewer "
            "directions or fewer [placement.candidates])",
        )
    try:
        return Actuators.from_columns(system, columns, limits, units or None)
    except WorkbenchError as error:
        raise reader.error("placement", str(error)) from None


def _search_settings(
    reader: Reader, placement: dict[str, object], candidates: Actuators, system: Coordinates
) -> _Settings:
    """``count``, ``criterion``, ``designed_modes``, ``exhaustive_limit`` and
    ``method``, those given."""
    settings: _Settings = {}
    if "count" in placement:
        settings["count"] = reader.integer(
            placement["count"], "placement.count", 1, min(candidates.p, 64)
        )
    if "criterion" in placement:
        settings["criterion"] = choice(
            reader, placement["criterion"], "placement.criterion", PLACEMENT_CRITERIA
        )
    if "designed_modes" in placement:
        settings["designed_modes"] = reader.integer(
            placement["designed_modes"], "placement.designed_modes", 1, system.n
        )
    if "exhaustive_limit" in placement:
        settings["exhaustive_limit"] = reader.integer(
            placement["exhaustive_limit"], "placement.exhaustive_limit", 1, 10**7
        )
    if "method" in placement:
        settings["method"] = choice(
            reader, placement["method"], "placement.method", PLACEMENT_METHODS
        )
    return settings
