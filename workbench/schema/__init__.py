"""The design-file schema: one reader per table, and the values they make.

Each ``read_<table>`` function checks one table of a parsed design file key
by key (through `workbench.io.reader.Reader`, whose errors name the file and
the key path) and returns the plant, the actuators or a frozen ``*Spec``
value; `load_design` (workbench/designs.py) calls them in order.
docs/designs.md documents every key.

Modules:

- `specs`: the ``*Spec`` values and `whole_steps`;
- `plants`: ``[plant]`` by model (`PLANT_MODELS`) and ``[calibration]``;
- `laws`: ``[laws]``;
- `simulation`: ``[simulation]``, ``[observer]`` and ``[comparison]``;
- `actuators`: ``[actuators]`` and the actuator tables;
- `placement`: ``[placement]``;
- `reduction`: ``[reduction]``, and the actuators carried over to it;
- `report`: ``[report]``;
- `values`: values read alike by several tables.
"""

from .actuators import read_actuators
from .laws import read_laws
from .placement import PLACEMENT_CRITERIA, read_placement
from .plants import PLANT_MODELS, read_calibration
from .reduction import ReductionSpec, acted_on, read_reduction, restricted
from .report import read_report
from .simulation import read_comparison, read_observer, read_simulation
from .specs import (
    CalibrationSpec,
    ComparisonSettings,
    ComparisonSpec,
    LawSpec,
    ObserverSpec,
    PlacementSpec,
    ReportSpec,
    SimulationSpec,
    whole_steps,
)

__all__ = [
    "PLACEMENT_CRITERIA",
    "PLANT_MODELS",
    "CalibrationSpec",
    "ComparisonSettings",
    "ComparisonSpec",
    "LawSpec",
    "ObserverSpec",
    "PlacementSpec",
    "ReductionSpec",
    "ReportSpec",
    "SimulationSpec",
    "acted_on",
    "read_actuators",
    "read_calibration",
    "read_comparison",
    "read_laws",
    "read_observer",
    "read_placement",
    "read_reduction",
    "read_report",
    "read_simulation",
    "restricted",
    "whole_steps",
]
