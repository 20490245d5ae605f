"""Design files: TOML data describing a plant, its laws, observer, actuators,
the comparison and the report.

A design file is data only: it is parsed with `tomllib` and checked key
by key against the schema of docs/designs.md (workbench/schema/);
nothing in it is executed. Every error names the file and the key path.
"""

from __future__ import annotations

import dataclasses
import functools
import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .checks import check_flag, instance_of
from .display import clip, fmt, html_table, listed, one_line, quoted, short_names
from .errors import ArgumentTypeError, DesignFileError, WorkbenchError
from .io.reader import MAX_FILE_BYTES, Reader, read_toml
from .limits import MAX_MEMORY, check_memory
from .plant import (
    Actuators,
    CalibrationResult,
    GyroscopicSystem,
    ModalBasis,
    calibrate,
    modal_analysis,
)
from .plant.coordinates import Coordinates
from .plant.gyroscopic import DENSE_LIMIT, SIGNAL_NAMES, PlantModel, signal_clashes
from .plant.reduction import ReducedModel
from .schema import (
    PLANT_MODELS,
    CalibrationSpec,
    ComparisonSpec,
    LawSpec,
    ObserverSpec,
    PlacementSpec,
    ReductionSpec,
    ReportSpec,
    SimulationSpec,
    acted_on,
    read_actuators,
    read_calibration,
    read_comparison,
    read_laws,
    read_observer,
    read_placement,
    read_reduction,
    read_report,
    read_simulation,
    restricted,
    whole_steps,
)
from .schema.placement import MAX_PLACEMENT_SETS
from .schema.plants import read_files
from .simulation.source import SimulationCase, SimulationSource
from .types import ArrayLike

if TYPE_CHECKING:  # the laws and loops (python-control) are imported where used
    from .laws import ObserverDesign
    from .laws.modal import ModalLaw
    from .loops import ClosedLoop

__all__ = [
    "CalibrationSpec",
    "ComparisonSpec",
    "Design",
    "LawSpec",
    "ObserverSpec",
    "PlacementSpec",
    "ReportSpec",
    "SimulationSpec",
    "design_from_data",
    "load_design",
    "whole_steps",
]


@dataclass(frozen=True, eq=False)
class Design(SimulationSource):
    """A design read from a file by `load_design`.

    Attributes
    ----------
    name, description : str
        The design's name (it names the reports) and a sentence about it.
    plant : PlantModel
        The plant's model (``[plant] model``): the physical parameters
        (``"dual_spin"``, a `DualSpinSpacecraft`), the matrices themselves
        (``"matrices"``, a `GyroscopicSystem`) or matrices read from files
        (``"files"``, a `FilesModel`).
    calibration : CalibrationSpec or None
        ``[calibration]``: what to fit to which frequencies.
    laws : dict
        ``[laws]``: law name to `LawSpec`, in the file's order.
    observer : ObserverSpec or None
        ``[observer]``: its sensors, poles and sampling interval.
    actuators : Actuators or None
        ``[actuators]``: the physical actuators (on the reduced model's
        coordinates for a reduced design).
    comparison : ComparisonSpec or None
        ``[comparison]``: the comparison's settings (defaults: `settings`).
    report : ReportSpec
        ``[report]``: what the report shows (None fields: derived).
    placement : PlacementSpec or None
        Candidate actuators and the search's defaults (``[placement]``).
    path : pathlib.Path or None
        The file it came from.
    allow_unstable : bool
        Accept designs with poles in the closed right half-plane (top-level
        ``allow_unstable = true``); refused by default.
    max_memory : int
        Limit on the memory a run's trajectories may take [bytes]
        (``[limits] memory_mb``).
    max_placement_sets : int
        Limit on the sets a placement search may score, counted by their
        cost (``[limits] placement_sets``; workbench/analysis/placement.py).
    simulation_spec : SimulationSpec or None
        ``[simulation]`` as read (`simulation`: the same, its initial state
        reduced for a reduced design).
    reduction_spec : ReductionSpec or None
        ``[reduction]``: what the Craig-Bampton model keeps (`reduction`
        builds it); None: the design runs on the plant itself.
    """

    name: str
    description: str
    plant: PlantModel
    calibration: CalibrationSpec | None = None
    laws: dict[str, LawSpec] = field(default_factory=dict)
    simulation_spec: SimulationSpec | None = None
    observer: ObserverSpec | None = None
    actuators: Actuators | None = None
    comparison: ComparisonSpec | None = None
    placement: PlacementSpec | None = None
    report: ReportSpec = field(default_factory=ReportSpec)
    path: Path | None = None
    allow_unstable: bool = False
    max_memory: int = MAX_MEMORY
    reduction_spec: ReductionSpec | None = None
    max_placement_sets: int = MAX_PLACEMENT_SETS

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "allow_unstable", check_flag(self.allow_unstable, "allow_unstable")
        )

    def _modes(self, modes: ModalBasis | None) -> ModalBasis:
        """`modes` checked, or the design's own (None)."""
        if modes is None:
            return self.modes()
        return instance_of(modes, "modes", ModalBasis, "a ModalBasis (design.modes()) or None")

    @functools.cached_property
    def reduction(self) -> ReducedModel | None:
        """``[reduction]``: the Craig-Bampton model every command designs on and
        runs (`system` returns its plant), computed once on first use; None:
        the plant itself."""
        if self.reduction_spec is None:
            return None
        full = self.plant.system()
        with self.keyed("reduction"):
            return self.reduction_spec.build(full)

    @functools.cached_property
    def simulation(self) -> SimulationSpec | None:
        """``[simulation]``, its initial state on the design's plant (a full
        plant's state reduced, `ReducedModel.reduce_state`)."""
        spec = self.simulation_spec
        if spec is None or not spec.full_state or self.reduction is None:
            return spec
        return dataclasses.replace(
            spec, initial_state=self.reduction.reduce_state(spec.initial_state), full_state=False
        )

    def system(self, spin_rate: float | None = None) -> GyroscopicSystem:
        """The plant as a dense `GyroscopicSystem`; with a ``[reduction]``, the reduced plant.

        A ``files`` plant read sparse is converted (`GyroscopicSystem.dense`):
        without a reduction every design route is dense, and the plant has at
        most `DENSE_LIMIT` coordinates (checked on reading).

        Parameters
        ----------
        spin_rate : float, optional
            Another spin rate [rad/s] (a robustness case); default the plant's.

        Returns
        -------
        GyroscopicSystem

        Raises
        ------
        DesignFileError
            For another spin rate of a plant without one.
        """
        if spin_rate is not None:
            if self.spin_rate is None:
                raise DesignFileError(
                    f"{self.path}: a {self.plant.model} plant without a spin rate has no spin "
                    "rate to vary"
                )
            full = self.plant.system(spin_rate)
            return full.dense() if self.reduction is None else self.reduction.reduce(full)
        if self.reduction is not None:
            return self.reduction.system
        return self._dense_plant

    @functools.cached_property
    def _full_n(self) -> int:
        return self.plant.system().n

    @functools.cached_property
    def _dense_plant(self) -> GyroscopicSystem:
        return self.plant.system().dense()

    def full_system(self) -> GyroscopicSystem:
        """The plant as given, before any ``[reduction]``.

        Returns
        -------
        GyroscopicSystem
        """
        if self.reduction is not None:
            return self.reduction.full
        return self.system()

    @property
    def spin_rate(self) -> float | None:
        """The rotor spin rate [rad/s], or None for a plant without one."""
        return self.plant.spin_rate

    def spin_rates_within(self, low: float, high: float) -> tuple[float, float]:
        """`low` and `high` moved into the spin rates the plant can be taken to.

        A plant whose bearings are tabulated against the spin rate
        (``[[plant.bearings]]``) is refused outside their tables: a default
        range of a sweep (the Campbell diagram's multiples of the nominal
        spin rate) is clipped to them.

        Parameters
        ----------
        low, high : float
            The range's ends [rad/s], in the sweep's order.

        Returns
        -------
        (float, float)
            The ends, each clipped to `PlantModel.spin_rate_range` (as they
            are if the plant has no such range).
        """
        span = self.plant.spin_rate_range
        if span is None:
            return low, high
        return min(max(low, span[0]), span[1]), min(max(high, span[0]), span[1])

    def modes(self) -> ModalBasis:
        """The plant's `ModalBasis`, with the design's phase convention.

        Returns
        -------
        ModalBasis
        """
        phase = self.simulation.phase if self.simulation else "realizable"
        return modal_analysis(self.system(), phase=phase)

    def law(self, name: str, modes: ModalBasis | None = None) -> ModalLaw:
        """The law ``[laws.<name>]`` for this plant.

        Parameters
        ----------
        name : str
            A name of ``[laws]``.
        modes : ModalBasis, optional
            The plant's modal analysis, if already computed.

        Returns
        -------
        ModalLaw

        Raises
        ------
        DesignFileError
            If the design has no such law.
        """
        instance_of(name, "name", str, "a str (a name of [laws])")
        if name not in self.laws:
            known = listed(self.laws) or "none"
            raise DesignFileError(f"{self.path}: no law {quoted(name)} in [laws] (known: {known})")
        return self.laws[name].build(self._modes(modes).frequencies)

    def closed_loop(
        self,
        name: str | None,
        plant: str | None = None,
        modes: ModalBasis | None = None,
        observer: bool = False,
    ) -> ClosedLoop:
        """`closed_loop` of the law ``name`` (None: uncontrolled).

        Parameters
        ----------
        name : str or None
            A name of ``[laws]``; None for the uncontrolled plant.
        plant : {'modal', 'coupled'}, optional
            Where the loop is closed (default ``[simulation] plant``).
        modes : ModalBasis, optional
            The plant's modal analysis, if already computed.
        observer : bool
            The law acts through the design's ``[observer]``, sampled at its
            ``dt`` if it has one.

        Returns
        -------
        ClosedLoop
        """
        from .loops import closed_loop

        observer = check_flag(observer, "observer")
        modes = self._modes(modes)
        law = None if name is None else self.law(name, modes)
        if plant is None:
            plant = self.simulation.plant if self.simulation else "modal"
        if not observer:
            return closed_loop(modes, law, plant=plant)
        return closed_loop(
            modes,
            law,
            plant=plant,
            observer=self.design_observer(modes),
            dt=self._observer_spec().dt,
        )

    def simulation_case(
        self,
        law: str | None,
        *,
        x0: ArrayLike | None = None,
        timepts: ArrayLike | None = None,
        band: ArrayLike | None = None,
        max_memory: int | None = None,
    ) -> SimulationCase:
        """The loop of the law `law` and the ``[simulation]`` defaults (`simulate`).

        Parameters
        ----------
        law : str or None
            A name of ``[laws]`` (None: uncontrolled).
        x0, timepts, band : array_like, optional
            Given to `simulate`; the ``[simulation]`` initial state, times
            and band (for a law without a band of its own) otherwise.
        max_memory : int, optional
            Given to `simulate`; ``[limits] memory_mb`` otherwise.

        Returns
        -------
        SimulationCase
        """
        loop = self.closed_loop(law)
        spec = self.simulation
        if spec is not None:
            x0 = spec.initial_state if x0 is None else x0
            if timepts is None:
                self.check_run_size(spec.time_step, 8 * loop.modes.n)
                timepts = spec.timepts()
            own = None if loop.law is None else loop.law.band_for(loop.modes.n)
            if band is None and own is None:
                band = spec.band
        return SimulationCase(
            loop, x0, timepts, band, self.max_memory if max_memory is None else max_memory
        )

    def _observer_spec(self) -> ObserverSpec:
        if self.observer is None:
            raise DesignFileError(f"{self.path}: the design has no [observer] table")
        return self.observer

    def design_observer(self, modes: ModalBasis | None = None) -> ObserverDesign:
        """The design's ``[observer]``: an `ObserverDesign`.

        Parameters
        ----------
        modes : ModalBasis, optional
            The plant's modal analysis, if already computed.

        Returns
        -------
        ObserverDesign

        Raises
        ------
        DesignFileError
            If the design has no ``[observer]``, or its poles cannot be placed.
        """
        from .laws.observer import design_observer

        spec = self._observer_spec()
        modes = self._modes(modes)
        with self.keyed("observer.poles"):
            return design_observer(
                modes, spec.sensors, spec.poles, allow_unstable=self.allow_unstable
            )

    def check_run_size(self, step: float, signals: int, key: str = "simulation.time_step") -> None:
        """Refuse a run too large for ``[limits] memory_mb``, before any array is made.

        Parameters
        ----------
        step : float
            The run's time step [s] over ``[simulation] duration``.
        signals : int
            Values kept per time point.
        key : str
            The design key of `step`, for the message.

        Raises
        ------
        ResourceLimitError
            If the run's trajectories would exceed the limit.
        DesignFileError
            If the design has no ``[simulation]``.
        """
        if self.simulation is None:
            raise DesignFileError(f"{self.path}: the design has no [simulation] table")
        duration = self.simulation.duration
        check_memory(
            duration / step + 1,
            signals,
            self.max_memory,
            f"{self.path}: simulation.duration {duration:g} s at {key} {step:g} s",
            "[limits] memory_mb",
        )

    @contextmanager
    def keyed(self, key: str) -> Iterator[None]:
        """Report workbench errors raised inside as errors of the key `key`.

        A number that the loader accepts can still make a computation fail
        (an LQR weight too small for the Riccati solver): inside
        ``with design.keyed("comparison.control_weight"):`` such an error
        becomes a `DesignFileError` naming the file and the key.

        Parameters
        ----------
        key : str
            The design key the computation inside reads.

        Yields
        ------
        None
        """
        try:
            yield
        except DesignFileError:
            raise
        except WorkbenchError as error:
            raise DesignFileError(f"{self.path}: {key}: {error}") from None

    def calibrate(self) -> CalibrationResult:
        """Run the design's ``[calibration]``.

        Returns
        -------
        CalibrationResult
        """
        if self.calibration is None:
            raise DesignFileError(f"{self.path}: the design has no [calibration] table")
        spec = self.calibration
        return calibrate(self.plant, spec.targets, spec.parameters, bounds=spec.bounds)

    def _figures(self) -> dict[str, Any]:
        """The key figures of the design, as text: for `__repr__` and `_repr_html_`."""
        model = self.plant.model
        report = self.report
        has_report = report.timings or any(
            value is not None
            for value in (
                report.signals,
                report.phase_plane_modes,
                report.frequency_pairs,
                report.damping_rates,
                report.spin_rate_factors,
            )
        )
        observer = self.observer
        placement = (
            None
            if self.placement is None
            else f"[placement] ({self.placement.candidates.p} candidates)"
        )
        return {
            "model": model,
            "n": self.system().n
            if self.reduction_spec is None
            else f"{self.reduction_spec.names.n} (reduced from {self._full_n})",
            "spin rate": None if self.spin_rate is None else f"{fmt(self.spin_rate)} rad/s",
            "laws": [f"{clip(name, 16)} ({spec.kind})" for name, spec in self.laws.items()],
            "observer": None
            if observer is None
            else (
                f"{len(observer.sensors)} sensors, "
                + ("continuous" if observer.dt is None else f"dt {fmt(observer.dt)} s")
            ),
            "sensors": () if observer is None else observer.sensors,
            "actuators": () if self.actuators is None else self.actuators.names,
            "tables": [
                table
                for table, present in (
                    ("[comparison]", self.comparison is not None),
                    (placement, self.placement is not None),
                    ("[report]", has_report),
                )
                if present
            ],
            "file": None if self.path is None else self.path.name,
        }

    def __repr__(self) -> str:
        figures = self._figures()
        parts = [f"{figures['model']} n={figures['n']}"]
        if figures["spin rate"] is not None:
            parts[0] += f", spin rate {figures['spin rate']}"
        parts.append(
            "laws " + short_names(figures["laws"], limit=3, width=34)
            if figures["laws"]
            else "no laws"
        )
        if figures["observer"] is not None:
            parts.append(f"observer {figures['observer']}")
        actuators = figures["actuators"]
        if actuators:
            parts.append(
                f"actuators {len(actuators)} ({short_names(actuators, limit=3, count=False)})"
            )
        if figures["tables"]:
            parts.append(" ".join(figures["tables"]))
        if figures["file"] is not None:
            parts.append(clip(figures["file"], 32))
        return one_line("Design", [f"{clip(self.name, 40)!r}: {parts[0]}", *parts[1:]])

    def _repr_html_(self) -> str:
        figures = self._figures()
        rows = [
            ("description", clip(self.description, 120)),
            ("plant", f"{figures['model']}, n = {figures['n']}"),
        ]
        if figures["spin rate"] is not None:
            rows.append(("spin rate", figures["spin rate"]))
        rows.append(("laws", short_names(figures["laws"], limit=8, width=34) or "none"))
        if figures["observer"] is not None:
            rows.append(
                ("observer", f"{figures['observer']}: {short_names(figures['sensors'], limit=8)}")
            )
        actuators = figures["actuators"]
        rows.append(
            (
                "actuators",
                f"{len(actuators)}: {short_names(actuators, limit=8)}" if actuators else "none",
            )
        )
        if self.simulation is not None:
            rows.append(
                (
                    "simulation",
                    f"{fmt(self.simulation.duration)} s, step {fmt(self.simulation.time_step)} s",
                )
            )
        rows.append(("tables", " ".join(figures["tables"]) or "none"))
        if self.allow_unstable:
            rows.append(("allow_unstable", "true"))
        rows.append(("file", "none" if figures["file"] is None else clip(figures["file"], 80)))
        return html_table(rows, caption=f"Design {clip(self.name, 80)}")


def load_design(path: str | os.PathLike[str], *, max_bytes: int = MAX_FILE_BYTES) -> Design:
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
    return _design(data, reader, Path(path))


def design_from_data(data: dict[str, Any], path: str | os.PathLike[str]) -> Design:
    """Check design data already parsed (a dict, as `tomllib` gives it).

    The route of `load_design` after parsing, for data made by a program:
    a study's case is its base design's data with the case's values set
    (`workbench.studies`). Errors name `path` and the key, as for a file.

    Parameters
    ----------
    data : dict
        The design's tables, as in a design file.
    path : str or os.PathLike
        The file the data stands for (relative paths in it are not read;
        it names the design in errors and results).

    Returns
    -------
    Design
    """
    if not isinstance(data, dict):
        raise ArgumentTypeError(f"data must be a dict of design tables; got {type(data).__name__}")
    return _design(data, Reader(Path(path)), Path(path))


def _design(data: dict, reader: Reader, path: Path) -> Design:
    """Every table of a design's data, read in order, into a `Design`."""
    reader.table(data, None, required=("name", "plant"), optional=_TABLES)
    name = reader.string(data["name"], "name")
    description = reader.string(data.get("description", ""), "description", text=True)
    allow_unstable = reader.boolean(data.get("allow_unstable", False), "allow_unstable")
    max_memory = _read_limits(reader, data)
    plant = _read_plant(reader, data, max_memory)
    calibration = (
        read_calibration(reader, data["calibration"], plant) if "calibration" in data else None
    )
    full = plant.system()
    full_names = Coordinates(full.coordinates, full.units)
    names, reduction, actuators, placement = full_names, None, None, None
    if "reduction" in data:  # the tables it keeps coordinates for, read on the full plant
        _check_reducible(reader, plant, full)
        actuators = _actuators(reader, data, full_names, plant)
        placement = _placement(reader, data, full_names, plant)
        sensors = _sensor_names(data)
        reduction = read_reduction(
            reader,
            data["reduction"],
            full_names,
            acted_on(actuators, placement, full_names) | sensors,
            max_memory,
        )
        names = reduction.names
        actuators, placement = _on_reduced(reader, data, actuators, placement, full_names, names)
    elif full.n > DENSE_LIMIT:
        raise reader.error(
            "plant",
            f"the plant has n = {full.n} coordinates, above the {DENSE_LIMIT} that the "
            "dense design routes take: add a [reduction] table (docs/designs.md) to design "
            "on a reduced model",
        )
    n = names.n
    laws = read_laws(reader, data["laws"], n) if "laws" in data else {}
    simulation = (
        read_simulation(reader, data["simulation"], n, None if reduction is None else full.n)
        if "simulation" in data
        else None
    )
    observer = (
        read_observer(reader, data["observer"], names.coordinates, simulation, allow_unstable)
        if "observer" in data
        else None
    )
    if reduction is None:
        actuators = _actuators(reader, data, names, plant)
        placement = _placement(reader, data, names, plant)
    comparison = (
        read_comparison(reader, data["comparison"], n, actuators, simulation)
        if "comparison" in data
        else None
    )
    report = (
        read_report(reader, data["report"], names, actuators) if "report" in data else ReportSpec()
    )
    return Design(
        name=name,
        description=description,
        plant=plant,
        calibration=calibration,
        laws=laws,
        simulation_spec=simulation,
        observer=observer,
        actuators=actuators,
        comparison=comparison,
        placement=placement,
        report=report,
        path=path,
        allow_unstable=allow_unstable,
        max_memory=max_memory,
        reduction_spec=reduction,
        max_placement_sets=_read_placement_sets(reader, data),
    )


def _check_reducible(reader: Reader, plant: PlantModel, full: GyroscopicSystem) -> None:
    """Refuse a ``[reduction]`` of a plant the Craig-Bampton model would
    misrepresent: it keeps ``m``, ``g`` and ``k`` (damping and circulatory
    forces would be dropped), and it is built once, at one spin rate
    (bearings tabulated against the spin rate change ``k`` with it)."""
    terms = [
        term
        for term, present in (
            ("damping c", full.c is not None),
            ("circulatory forces h", full.h is not None),
            ("bearings tabulated against the spin rate", plant.spin_rate_range is not None),
        )
        if present
    ]
    if terms:
        raise reader.error(
            "reduction",
            "the Craig-Bampton model keeps m, g and k at one spin rate; this plant has "
            f"{', '.join(terms)}: drop [reduction] (or those terms)",
        )


#: The top-level keys of a design file besides ``name`` and ``plant``.
_TABLES = (
    "description",
    "calibration",
    "laws",
    "simulation",
    "observer",
    "actuators",
    "comparison",
    "placement",
    "report",
    "reduction",
    "allow_unstable",
    "limits",
)


def _read_limits(reader: Reader, data: dict) -> int:
    """``[limits] memory_mb`` in bytes (default `MAX_MEMORY`)."""
    if "limits" not in data:
        return MAX_MEMORY
    limits = reader.table(data["limits"], "limits", optional=("memory_mb", "placement_sets"))
    if "memory_mb" not in limits:
        return MAX_MEMORY
    return int(reader.number(limits["memory_mb"], "limits.memory_mb", positive=True) * 2**20)


def _read_placement_sets(reader: Reader, data: dict) -> int:
    """``[limits] placement_sets`` (default `MAX_PLACEMENT_SETS`; the table
    checked by `_read_limits`)."""
    limits = data.get("limits", {})
    if "placement_sets" not in limits:
        return MAX_PLACEMENT_SETS
    return reader.integer(limits["placement_sets"], "limits.placement_sets", 1, 10**15)


def _read_plant(reader: Reader, data: dict, max_memory: int) -> PlantModel:
    """``[plant]`` by its model (`PLANT_MODELS`); a ``files`` model's files
    read within `max_memory` (``[limits] memory_mb``)."""
    plant_table = reader.table(
        data["plant"],
        "plant",
        required=("model",),
        optional=tuple(data["plant"]) if isinstance(data["plant"], dict) else (),
    )
    model = reader.string(plant_table["model"], "plant.model")
    if model not in PLANT_MODELS:
        raise reader.error(
            "plant.model", f"unknown model {quoted(model)} (known: {', '.join(PLANT_MODELS)})"
        )
    if model == "files":
        return read_files(reader, plant_table, max_memory)
    return PLANT_MODELS[model](reader, plant_table)


def _actuators(
    reader: Reader, data: dict, names: Coordinates, plant: PlantModel
) -> Actuators | None:
    if "actuators" not in data:
        return None
    return read_actuators(reader, data["actuators"], names, plant)


def _placement(
    reader: Reader, data: dict, names: Coordinates, plant: PlantModel
) -> PlacementSpec | None:
    if "placement" not in data:
        return None
    return read_placement(reader, data["placement"], names, plant)


def _sensor_names(data: dict) -> set[str]:
    """The observer's sensors, as far as they are names (checked when read)."""
    observer = data.get("observer")
    if not isinstance(observer, dict) or not isinstance(observer.get("sensors"), list):
        return set()
    return {name for name in observer["sensors"] if isinstance(name, str)}


def _on_reduced(
    reader: Reader,
    data: dict,
    actuators: Actuators | None,
    placement: PlacementSpec | None,
    full: Coordinates,
    names: Coordinates,
) -> tuple[Actuators | None, PlacementSpec | None]:
    """The actuators and the placement on the reduced model's coordinates."""
    if actuators is not None:
        actuators = restricted(actuators, full, names)
        clash = signal_clashes(actuators.names, names)
        if clash:
            raise reader.error(
                "actuators",
                f"actuator names must differ from {SIGNAL_NAMES}; got {listed(clash)}",
            )
    if placement is not None:
        if placement.designed_modes is not None:  # within the reduced model's modes
            reader.integer(
                data["placement"]["designed_modes"], "placement.designed_modes", 1, names.n
            )
        placement = dataclasses.replace(
            placement, candidates=restricted(placement.candidates, full, names)
        )
    return actuators, placement
