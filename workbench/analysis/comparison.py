r"""Modal against coupled control on one plant, through the same actuators.

`plan_comparison` resolves, once, what a comparison needs: the design's
tables checked, its ``[comparison]`` settings with their defaults, the
designs it can build, the initial state and the horizon (a
`ComparisonPlan`). `COMPARATORS` is the registry of the families of
compared designs: every modal law of `workbench.laws.registry.LAWS` the
design has, realized through the actuators (`realize`), with and without
the modal observer, and the coupled comparators (`design_lqr`,
`design_pole_placement` at the first linear modal law's poles, the same
through a coupled observer). `compare` builds and runs each from the same
initial state over the same horizon (`ActuatedDesign.respond`) and reads
the metrics of `workbench.runs.METRICS` off every run.

Linear loops are propagated exactly; nonlinear laws (the relay) run as
digital laws, computed every ``sample_time`` (the paper's ``Delta T``) and
held, the plant (and observer) exact between samples. Every metric is
computed on the solution itself, never on the output step
(`workbench.numerics.metrics`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from abc import ABC, abstractmethod
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import cast

import numpy as np
import pandas as pd

from ..checks import check_names, described, optional_instance_of
from ..designs import ComparisonSpec, Design, SimulationSpec
from ..display import clip, fmt, html_grid, listed, one_line, quoted, short_names
from ..errors import ArgumentError, ArgumentTypeError, DesignFileError, ResourceLimitError
from ..laws import (
    ActuatedDesign,
    ObserverBasedDesign,
    ObserverDesign,
    StateFeedbackDesign,
    Trajectory,
    design_coupled_observer,
    design_lqr,
    design_pole_placement,
    realization_table,
    realize,
)
from ..laws.modal import ModalLaw
from ..laws.poles import check_stable
from ..laws.registry import LAWS
from ..limits import check_memory
from ..numerics.metrics import MAX_STEPS, RESOLUTION
from ..numerics.threads import blas_threads_for
from ..plant import Actuators, GyroscopicSystem, ModalBasis, modal_analysis
from ..progress import QUIET, Progress, check_progress
from ..runs import METRICS, DesignFacts, metric
from ..schema import ComparisonSettings
from ..types import FloatArray
from .spillover import REDUCED_COLUMNS, reduced_tables

__all__ = [
    "COMPARATORS",
    "COMPARISON_METRICS",
    "DESIGN_NAMES",
    "Comparator",
    "Comparison",
    "ComparisonPlan",
    "available_designs",
    "check_design",
    "check_size",
    "compare",
    "comparison_designs",
    "design_facts",
    "first_law",
    "metrics_row",
    "plan_comparison",
    "settings",
]

#: The metrics of `Comparison.metrics`, by `workbench.runs.METRICS` key, in order.
COMPARISON_METRICS = (
    "design_time",
    "settling_time",
    "peak_amplitude",
    "final_amplitude",
    "control_energy",
    "fuel",
    "peak_force",
    "peak_force_ratio",
    "switches",
    "max_real_part",
    "realization_residual",
    "spillover",
)

#: `QUIET`, the default progress: it does what a `Progress` does, showing nothing.
_QUIET = cast(Progress, QUIET)

#: The columns of `Comparison.metrics`: what a design is, then its metrics' labels.
METRIC_COLUMNS = ["kind", "law", "observer", *(METRICS[key].label for key in COMPARISON_METRICS)]


def check_design(design: Design) -> None:
    """Refuse a design that lacks what the comparison needs (one line naming it).

    The comparison needs ``[actuators]`` and ``[simulation]``; the laws, the
    observer and ``[comparison]`` (its settings have defaults) add designs.

    Parameters
    ----------
    design : Design
        As `load_design` returns it.

    Raises
    ------
    ArgumentTypeError
        If `design` is not a `Design`.
    DesignFileError
        If it has no ``[actuators]`` or no ``[simulation]``.
    """
    if not isinstance(design, Design):
        raise ArgumentTypeError(f"design must be a Design (load_design); got {described(design)}")
    missing = [
        f"{article} [{table}] table"
        for article, table, value in (
            ("an", "actuators", design.actuators),
            ("a", "simulation", design.simulation),
        )
        if value is None
    ]
    if missing:
        raise DesignFileError(
            f"{design.path}: the comparison needs {' and '.join(missing)}; the design has none "
            "(docs/designs.md)"
        )


def _simulation_of(design: Design) -> SimulationSpec:
    """``[simulation]`` of a design the comparison takes (`check_design`)."""
    simulation = design.simulation
    assert simulation is not None, "a design without [simulation] (check_design refuses it)"
    return simulation


def _actuators_of(design: Design) -> Actuators:
    """``[actuators]`` of a design the comparison takes (`check_design`)."""
    actuators = design.actuators
    assert actuators is not None, "a design without [actuators] (check_design refuses it)"
    return actuators


def settings(design: Design, modes: ModalBasis) -> ComparisonSettings:
    """The design's ``[comparison]`` settings with its defaults resolved.

    ``band`` (unset): 2 % of the largest initial mode amplitude;
    ``sample_time`` (unset): the largest divisor of the output step not
    above 1 ms.

    Parameters
    ----------
    design : Design
        With ``[simulation]``.
    modes : ModalBasis
        Its modal analysis (the band is read in modal coordinates).

    Returns
    -------
    ComparisonSettings
    """
    spec = design.comparison or ComparisonSpec()
    simulation = _simulation_of(design)
    step = simulation.time_step
    band, sample_time = spec.band, spec.sample_time
    if band is None:
        w0 = modes.to_modal(simulation.initial_state)
        largest = float(np.hypot(w0[0::2], w0[1::2]).max())
        band = 0.02 * largest if largest > 0 else 1e-3
    if sample_time is None:
        sample_time = step / math.ceil(step / 1e-3 - 1e-9)
    return ComparisonSettings(
        band=band,
        state_weight=spec.state_weight,
        control_weight=spec.control_weight,
        spin_rate_errors=spec.spin_rate_errors,
        designed_modes=spec.designed_modes,
        sample_time=sample_time,
        design_undamped=spec.design_undamped,
    )


def first_law(design: Design, kind: str, modes: ModalBasis) -> tuple[ModalLaw | None, str | None]:
    """The design's first law of `kind` and its key, or ``(None, None)``.

    Parameters
    ----------
    design : Design
        Its ``[laws]`` are searched in the file's order.
    kind : str
        A kind of `LAWS`.
    modes : ModalBasis
        The plant's modal analysis (laws given per ``w_r^2`` need it).

    Returns
    -------
    law : ModalLaw or None
    key : str or None
        ``"laws.<name>"``, for error messages.
    """
    name = next((name for name, spec in design.laws.items() if spec.kind == kind), None)
    return (None, None) if name is None else (design.law(name, modes), f"laws.{name}")


def _law_kinds(design: Design) -> list[str]:
    """The kinds of `LAWS` the design has a law of, in registry order."""
    present = {spec.kind for spec in design.laws.values()}
    return [kind for kind in LAWS if kind in present]


def _first_linear_kind(design: Design) -> str | None:
    """The first kind (registry order) of a linear law the design has."""
    return next((kind for kind in _law_kinds(design) if LAWS[kind].is_linear), None)


@dataclass(frozen=True, eq=False)
class ComparisonPlan:
    """What a comparison needs, resolved once (`plan_comparison`).

    Attributes
    ----------
    design : Design
        With ``[actuators]`` and ``[simulation]`` (checked).
    modes : ModalBasis
        Its modal analysis.
    spec : ComparisonSettings
        The ``[comparison]`` settings, defaults resolved (`settings`).
    names : tuple of str
        The designs to build, in `available_designs` order.
    analysis_time : float
        Seconds the modal analysis took (0 when it was given) [s].
    truth : GyroscopicSystem or None
        The plant the designs run on when it is not the one they were
        designed on (``[comparison] design_undamped``: `modes` is then the
        undamped design model's analysis); None: the design plant.
    """

    design: Design
    modes: ModalBasis
    spec: ComparisonSettings
    names: tuple[str, ...]
    analysis_time: float = 0.0
    truth: GyroscopicSystem | None = None

    @property
    def actuators(self) -> Actuators:
        """The design's actuators."""
        return _actuators_of(self.design)

    @property
    def initial_state(self) -> FloatArray:
        """``x(0)`` of ``[simulation]``."""
        return np.asarray(_simulation_of(self.design).initial_state, dtype=float)

    def timepts(self) -> FloatArray:
        """The output times of ``[simulation]`` [s].

        Returns
        -------
        ndarray
        """
        return _simulation_of(self.design).timepts()


class Comparator(ABC):
    """One family of compared designs (an entry of `COMPARATORS`).

    A family says which of its designs a design file allows, from the tables
    alone (`names`), and builds one of them on a plan (`build`), with a
    `Workshop` that shares what several designs use (the modal observer,
    the pole placement).
    """

    @abstractmethod
    def names(self, design: Design) -> list[str]:
        """The names of this family's designs that `design` allows.

        Parameters
        ----------
        design : Design
            A design with its tables read.

        Returns
        -------
        list of str
        """

    @abstractmethod
    def possible(self) -> list[str]:
        """Every name this family can build, for any design.

        Returns
        -------
        list of str
        """

    @abstractmethod
    def build(self, name: str, shop: Workshop) -> ActuatedDesign:
        """Build the design `name` (one of `names`).

        Parameters
        ----------
        name : str
            The design's name.
        shop : Workshop
            The plan and what the designs share.

        Returns
        -------
        ActuatedDesign
        """


@dataclass(eq=False)
class Workshop:
    """A plan and the parts its designs share, each made once.

    Attributes
    ----------
    plan : ComparisonPlan
        What is compared.
    built : dict
        The designs built so far, by name.
    observer_time : float
        Seconds spent on the modal observer [s].
    """

    plan: ComparisonPlan
    built: dict[str, ActuatedDesign] = field(default_factory=dict)
    observer_time: float = 0.0
    _observer: ObserverDesign | None = None
    _placement: StateFeedbackDesign | None = None

    def observer(self) -> ObserverDesign:
        """The design's modal observer, designed on first use.

        Returns
        -------
        ObserverDesign
        """
        if self._observer is None:
            start = time.perf_counter()
            self._observer = self.plan.design.design_observer(self.plan.modes)
            self.observer_time = time.perf_counter() - start
        return self._observer

    def law(self, kind: str) -> tuple[ModalLaw, str]:
        """The design's first law of `kind` and its key.

        Parameters
        ----------
        kind : str
            A kind of `LAWS` the design has.

        Returns
        -------
        law : ModalLaw
        key : str
        """
        law, key = first_law(self.plan.design, kind, self.plan.modes)
        assert law is not None and key is not None, kind  # names() offered only laws it has
        return law, key

    def pole_placement(self) -> StateFeedbackDesign:
        """Pole placement at the first linear modal law's poles, built once.

        Returns
        -------
        StateFeedbackDesign
        """
        if self._placement is None:
            plan = self.plan
            kind = _first_linear_kind(plan.design)
            assert kind is not None
            law, key = self.law(kind)
            with plan.design.keyed(f"{key} (pole_placement at its poles)"):
                placement = design_pole_placement(
                    plan.modes.system,
                    plan.actuators,
                    law.poles(plan.modes.frequencies, blocks=plan.modes.blocks),
                    allow_unstable=plan.design.allow_unstable,
                    modes=plan.modes,
                )
            self._placement = dataclasses.replace(
                placement, description=f"pole placement at the {law.title} law's poles"
            )
        return self._placement


@dataclass(frozen=True)
class RealizedLaws(Comparator):
    """Every modal law of the design realized through the actuators.

    ``modal_<name>`` for the design's first law of each kind of `LAWS`
    (least squares, `realize`); with `observer`, ``modal_<name>_observer``
    through the modal observer, if the design has one.

    Attributes
    ----------
    observer : bool
        Through the design's modal observer (``modal_<name>_observer``).
    """

    observer: bool = False

    def _suffix(self) -> str:
        return "_observer" if self.observer else ""

    def names(self, design: Design) -> list[str]:
        """``modal_<name>`` (or ``modal_<name>_observer``) per law kind present.

        Parameters
        ----------
        design : Design
            A design with its tables read.

        Returns
        -------
        list of str
        """
        if self.observer and design.observer is None:
            return []
        return [f"modal_{LAWS[kind].name}{self._suffix()}" for kind in _law_kinds(design)]

    def possible(self) -> list[str]:
        """``modal_<name>`` (or with ``_observer``) for every kind of `LAWS`.

        Returns
        -------
        list of str
        """
        return [f"modal_{law.name}{self._suffix()}" for law in LAWS.values()]

    def build(self, name: str, shop: Workshop) -> ActuatedDesign:
        """The law of the name's kind, realized (through the observer).

        Parameters
        ----------
        name : str
            ``modal_<name>`` or ``modal_<name>_observer``.
        shop : Workshop
            The plan and the shared observer.

        Returns
        -------
        ModalRealization
        """
        plan = shop.plan
        kind = next(k for k in LAWS if f"modal_{LAWS[k].name}{self._suffix()}" == name)
        law, key = shop.law(kind)
        if self.observer:
            return realize(plan.modes, plan.actuators, law, observer=shop.observer())
        with plan.design.keyed(f"{key} (through [actuators])"):
            return realize(plan.modes, plan.actuators, law)


@dataclass(frozen=True)
class LQRComparator(Comparator):
    """``lqr``: `design_lqr` with the ``[comparison]`` weights."""

    def names(self, design: Design) -> list[str]:
        """``["lqr"]``: every design has it.

        Parameters
        ----------
        design : Design
            A design with its tables read.

        Returns
        -------
        list of str
        """
        return ["lqr"]

    def possible(self) -> list[str]:
        """``["lqr"]``.

        Returns
        -------
        list of str
        """
        return ["lqr"]

    def build(self, name: str, shop: Workshop) -> ActuatedDesign:
        """`design_lqr` on the coupled plant.

        Parameters
        ----------
        name : str
            ``"lqr"``.
        shop : Workshop
            The plan.

        Returns
        -------
        StateFeedbackDesign
        """
        plan = shop.plan
        with plan.design.keyed("comparison.state_weight, comparison.control_weight"):
            return design_lqr(
                plan.modes.system,
                plan.actuators,
                plan.spec.state_weight,
                plan.spec.control_weight,
                modes=plan.modes,
            )


@dataclass(frozen=True)
class PolePlacementComparator(Comparator):
    """``pole_placement`` at the first linear modal law's poles, and with
    `observer` ``pole_placement_observer``, the same through a coupled
    observer at the modal observer's poles.

    Attributes
    ----------
    observer : bool
        Through a coupled observer (``pole_placement_observer``).
    """

    observer: bool = False

    def _name(self) -> str:
        return "pole_placement_observer" if self.observer else "pole_placement"

    def names(self, design: Design) -> list[str]:
        """The name, if the design has a linear modal law (and an observer).

        Parameters
        ----------
        design : Design
            A design with its tables read.

        Returns
        -------
        list of str
        """
        if _first_linear_kind(design) is None or (self.observer and design.observer is None):
            return []
        return [self._name()]

    def possible(self) -> list[str]:
        """``["pole_placement"]`` or ``["pole_placement_observer"]``.

        Returns
        -------
        list of str
        """
        return [self._name()]

    def build(self, name: str, shop: Workshop) -> ActuatedDesign:
        """The placement, or the placement through a coupled observer.

        Parameters
        ----------
        name : str
            ``"pole_placement"`` or ``"pole_placement_observer"``.
        shop : Workshop
            The plan and the shared placement.

        Returns
        -------
        ActuatedDesign
        """
        placement = shop.pole_placement()
        if not self.observer:
            return placement
        plan = shop.plan
        observer = plan.design.observer
        assert observer is not None  # names() offers it only with an [observer]
        with plan.design.keyed("observer.poles (coupled observer)"):
            coupled = design_coupled_observer(
                plan.modes.system,
                plan.actuators,
                observer.sensors,
                observer.poles,
                allow_unstable=plan.design.allow_unstable,
                modes=plan.modes,
            )
        return ObserverBasedDesign(placement, coupled)


#: The families of compared designs, in the comparison's order. A modal law
#: added to `LAWS` needs no entry: `RealizedLaws` realizes every kind.
COMPARATORS: tuple[Comparator, ...] = (
    RealizedLaws(),
    RealizedLaws(observer=True),
    LQRComparator(),
    PolePlacementComparator(),
    PolePlacementComparator(observer=True),
)

#: Every design `comparison_designs` can build, in its order.
DESIGN_NAMES = tuple(name for family in COMPARATORS for name in family.possible())


def available_designs(design: Design) -> list[str]:
    """The names `comparison_designs` builds for `design`, read off its tables
    alone (its laws' kinds, ``[observer]``), in `DESIGN_NAMES` order.

    Parameters
    ----------
    design : Design
        A design with its tables read.

    Returns
    -------
    list of str
    """
    return [name for family in COMPARATORS for name in family.names(design)]


def plan_comparison(
    design: Design, modes: ModalBasis | None = None, only: Iterable[str] | None = None
) -> ComparisonPlan:
    """Resolve, once, what the comparison of `design` needs.

    Parameters
    ----------
    design : Design
        With ``[actuators]`` and ``[simulation]``.
    modes : ModalBasis, optional
        Its modal analysis, if already computed.
    only : iterable of str, optional
        Build only these designs (names of `DESIGN_NAMES`).

    Returns
    -------
    ComparisonPlan

    Raises
    ------
    DesignFileError
        If the design lacks ``[actuators]`` or ``[simulation]``.
    ArgumentError
        If `only` names a design outside `DESIGN_NAMES`.
    """
    check_design(design)
    optional_instance_of(modes, "modes", ModalBasis, "a ModalBasis (design.modes()) or None")
    wanted = set(DESIGN_NAMES if only is None else check_names(only, "only", "design names"))
    unknown = sorted(wanted - set(DESIGN_NAMES))
    if unknown:
        raise ArgumentError(
            f"only must name designs among {', '.join(DESIGN_NAMES)}; got {listed(unknown)}"
        )
    start = time.perf_counter()
    modes = design.modes() if modes is None else modes
    spec = settings(design, modes)
    truth = None
    if spec.design_undamped:
        truth = modes.system
        if truth.c is None and truth.h is None:
            raise DesignFileError(
                f"{design.path}: comparison.design_undamped designs on the plant without its "
                "damping c and circulatory forces h; this plant has neither"
            )
        modes = modal_analysis(truth.replace(c=None, h=None))
    analysis_time = time.perf_counter() - start
    names = tuple(name for name in available_designs(design) if name in wanted)
    return ComparisonPlan(design, modes, spec, names, analysis_time, truth)


def _family(name: str) -> Comparator:
    return next(family for family in COMPARATORS if name in family.possible())


def build_designs(plan: ComparisonPlan) -> tuple[dict[str, ActuatedDesign], dict[str, float]]:
    """Build every design of `plan`, each checked stable unless allowed.

    Parameters
    ----------
    plan : ComparisonPlan
        From `plan_comparison`.

    Returns
    -------
    designs : dict
        Name to `ActuatedDesign`.
    design_times : dict
        Name to the seconds its design took (modal designs: with the modal
        analysis and, if used, the observer).
    """
    shop = Workshop(plan)
    for name in plan.names:
        shop.built[name] = _family(name).build(name, shop)
    system, unstable = plan.modes.system, plan.design.allow_unstable
    for name, item in shop.built.items():
        if item.is_linear:
            with plan.design.keyed(name):
                check_stable(
                    np.linalg.eigvals(item.closed_loop_matrix_on(system)),
                    "closed-loop poles",
                    unstable,
                )
    times: dict[str, float] = {}
    for name, item in shop.built.items():
        seconds = item.design_time
        if item.kind == "modal":
            seconds += plan.analysis_time + (shop.observer_time if item.uses_observer else 0.0)
        times[name] = seconds
    return shop.built, times


def comparison_designs(
    design: Design, modes: ModalBasis | None = None, only: Iterable[str] | None = None
) -> tuple[dict[str, ActuatedDesign], dict[str, float]]:
    """The designs compared, by name, all through the design's actuators.

    Those of `COMPARATORS` the design has the laws and tables for: every
    modal law realized by least squares (``modal_<name>``, for the design's
    first law of each kind), the same through the modal observer
    (``modal_<name>_observer``), ``lqr``, ``pole_placement`` (at the first
    linear modal law's poles) and ``pole_placement_observer`` (through a
    coupled observer at the modal observer's poles). Every linear design
    must be asymptotically stable unless the design allows unstable ones.
    With `only` (names), the others are not built (nor the observers only
    they need).

    Parameters
    ----------
    design : Design
        With ``[actuators]`` and ``[simulation]``.
    modes : ModalBasis, optional
        Its modal analysis, if already computed.
    only : iterable of str, optional
        Names of `DESIGN_NAMES`.

    Returns
    -------
    designs : dict
        Name to `ActuatedDesign`.
    design_times : dict
        Name to the seconds its design took (for modal designs: the modal
        analysis, the allocation and, if used, the observer).
    """
    return build_designs(plan_comparison(design, modes, only))


def check_size(
    design: Design | ComparisonPlan, modes: ModalBasis | None = None, count: int = 0
) -> None:
    """Refuse a comparison too large for the design's limits, before any run.

    Its `count` designs' trajectories must fit the design's ``max_memory``,
    and its nonlinear laws' samples the internal-step limit.

    Parameters
    ----------
    design : Design or ComparisonPlan
        The design (with `modes`), or its plan.
    modes : ModalBasis, optional
        The design's modal analysis (with a `Design`).
    count : int
        The number of designs compared.

    Raises
    ------
    ResourceLimitError
        If a limit would be exceeded.
    """
    plan = design if isinstance(design, ComparisonPlan) else plan_comparison(design, modes)
    design, modes, spec = plan.design, plan.modes, plan.spec
    simulation = _simulation_of(design)
    n, p = modes.n, plan.actuators.p
    points = simulation.duration / simulation.time_step + 1
    check_memory(
        points * count,
        4 * n + p,
        design.max_memory,
        f"{design.path}: simulation.duration {simulation.duration:g} s at "
        f"simulation.time_step {simulation.time_step:g} s for {count} designs",
        "[limits] memory_mb",
    )
    if all(spec_.law_class.is_linear for spec_ in design.laws.values()):
        return
    assert spec.sample_time is not None  # resolved by settings
    fine = simulation.duration / spec.sample_time + 1
    check_memory(
        fine,
        10 * n + p,
        design.max_memory,
        f"{design.path}: simulation.duration {simulation.duration:g} s at "
        f"comparison.sample_time {spec.sample_time:g} s (the relays' samples)",
        "[limits] memory_mb",
    )
    samples = simulation.duration / spec.sample_time
    substeps = max(1, math.ceil(spec.sample_time * modes.frequencies.max() / RESOLUTION))
    if samples * substeps > MAX_STEPS:
        raise ResourceLimitError(
            f"{design.path}: simulation.duration {simulation.duration:g} s at "
            f"comparison.sample_time {spec.sample_time:g} s: the relays' {samples:.3g} samples, "
            f"each searched in {substeps:.3g} steps for the fastest mode "
            f"({modes.frequencies.max():.3g} rad/s), make {samples * substeps:.3g} internal "
            f"steps; the limit is {MAX_STEPS:.3g} (shorten the duration)"
        )


def design_facts(
    item: ActuatedDesign,
    design_time: float,
    actuators: Actuators | None = None,
    plant: GyroscopicSystem | None = None,
) -> DesignFacts:
    """What `item` adds to its run's metrics (`workbench.runs.DesignFacts`).

    Parameters
    ----------
    item : ActuatedDesign
        A built design.
    design_time : float
        Seconds its design took [s].
    actuators : Actuators, optional
        Whose limits the peak force is measured against (default: the
        design's).
    plant : GyroscopicSystem, optional
        The plant the design runs on, if not the one it was designed on
        (``[comparison] design_undamped``): the closed loop's poles are its.

    Returns
    -------
    DesignFacts
    """
    max_real = (
        float(np.linalg.eigvals(item.closed_loop_matrix_on(plant or item.system)).real.max())
        if item.is_linear
        else math.nan
    )
    return DesignFacts(
        design_time=design_time,
        max_real_part=max_real,
        force_limits=(item.actuators if actuators is None else actuators).limits,
    )


def metrics_row(
    item: ActuatedDesign,
    trajectory: Trajectory,
    actuators: Actuators,
    design_time: float,
    plant: GyroscopicSystem | None = None,
) -> dict[str, object]:
    """One row of `Comparison.metrics`: what the design is, and its metrics by label.

    Parameters
    ----------
    item : ActuatedDesign
        The design.
    trajectory : Trajectory
        Its run (`ActuatedDesign.respond`).
    actuators : Actuators
        Whose limits the peak force is measured against.
    design_time : float
        Seconds its design took [s].
    plant : GyroscopicSystem, optional
        The plant it ran on, if not its design plant (`design_facts`).

    Returns
    -------
    dict
        Column of `METRIC_COLUMNS` to value.
    """
    facts = design_facts(item, design_time, actuators, plant)
    return {
        "kind": item.kind,
        "law": "linear" if item.is_linear or item.law is None else item.law.name,
        "observer": item.uses_observer,
        **{METRICS[key].label: METRICS[key].read(trajectory, facts) for key in COMPARISON_METRICS},
    }


@dataclass(frozen=True, eq=False)
class Comparison:
    """Modal against coupled designs on one plant (returned by `compare`).

    Attributes
    ----------
    designs : dict
        Name to `ActuatedDesign` (`ModalRealization`, `StateFeedbackDesign`,
        `ObserverBasedDesign`).
    responses : dict
        Name to `Trajectory`, all from the same initial state and horizon.
    metrics : pandas.DataFrame
        One row per design: what it is (``kind``, ``law``, ``observer``) and
        the `COMPARISON_METRICS` under their labels ("not settled": NaN).
    robustness : pandas.DataFrame
        Tidy: design, relative spin-rate error, largest real part of the
        closed-loop poles at ``Omega_0 (1 + delta)`` (linear designs).
    reduced : pandas.DataFrame
        Designs on the lowest r modes evaluated on the full plant
        (`reduced_study`).
    realization : pandas.DataFrame
        `realization_table` of the actuators.
    spec : ComparisonSettings
        The settings used, defaults resolved (`settings`).
    spillover : pandas.DataFrame or None
        Per mode, the closed-loop real part under the designs on the lowest
        r modes (`spillover_by_mode`); None without ``designed_modes``.
    """

    designs: dict[str, ActuatedDesign]
    responses: dict[str, Trajectory]
    metrics: pd.DataFrame
    robustness: pd.DataFrame
    reduced: pd.DataFrame
    realization: pd.DataFrame
    spec: ComparisonSettings | None = None
    spillover: pd.DataFrame | None = None

    def value(self, name: str, key: str) -> float:
        """One design's metric by its `METRICS` key.

        Parameters
        ----------
        name : str
            A design of `designs`.
        key : str
            A key of `COMPARISON_METRICS`.

        Returns
        -------
        float
        """
        label = metric(key).label
        if not isinstance(name, str) or name not in self.metrics.index:
            raise ArgumentError(
                f"no design {quoted(name)} in the comparison (known: {listed(self.metrics.index)})"
            )
        if label not in self.metrics.columns:
            raise ArgumentError(f"the comparison has no metric {quoted(key)}")
        return float(self.metrics.at[name, label])

    def to_pandas(self) -> pd.DataFrame:
        """All of it in one tidy table, one row per design.

        Returns
        -------
        pandas.DataFrame
        """
        table = self.metrics.copy()
        if not self.robustness.empty:
            wide = self.robustness.pivot(
                index="design", columns="spin rate error", values="max real part"
            )
            wide.columns = [f"max Re, spin rate error {delta:+g}" for delta in wide.columns]
            table = table.join(wide)
        if not self.reduced.empty:
            table = table.join(self.reduced.set_index("design").drop(columns="designed modes"))
        return table

    def pole_tables(self) -> dict[str, pd.DataFrame]:
        """Closed-loop pole table of each linear design.

        Returns
        -------
        dict
            Name to `pandas.DataFrame`.
        """
        return {name: item.pole_table() for name, item in self.designs.items() if item.is_linear}

    def _best(self, key: str) -> str:
        """``"lqr (2.011 s)"``: the design with the least metric `key`, and its value."""
        item = METRICS[key]
        values = self.metrics[item.label]
        if not values.notna().any():
            return "none"
        best = values.idxmin()
        unit = f" {item.unit}" if item.unit else ""
        return f"{clip(best, 32)} ({fmt(values[best])}{unit})"

    def _headline(self) -> list[str]:
        return [
            f"fastest to settle: {self._best('settling_time')}",
            f"least fuel: {self._best('fuel')}",
        ]

    def __repr__(self) -> str:
        listed = short_names(self.designs, limit=4, width=28, count=False)
        return one_line("Comparison", [f"{len(self.designs)} designs: {listed}", *self._headline()])

    def _repr_html_(self) -> str:
        keys = ("settling_time", "control_energy", "fuel", "peak_force_ratio", "max_real_part")
        shown = {key: METRICS[key] for key in keys}
        metrics = self.metrics

        def cell(name: str, key: str) -> object:
            value = float(metrics.at[name, shown[key].label])
            return shown[key].missing if np.isnan(value) else value

        rows = [[clip(name, 40), *(cell(name, key) for key in keys)] for name in metrics.index]
        band = (
            "" if self.spec is None or self.spec.band is None else f"; band {fmt(self.spec.band)}"
        )
        caption = f"Comparison of {len(self.designs)} designs: {'; '.join(self._headline())}{band}"
        return html_grid(
            ["design", *(item.short for item in shown.values())], rows, caption=caption
        )


def _robustness(plan: ComparisonPlan, designs: dict[str, ActuatedDesign]) -> pd.DataFrame:
    design = plan.design
    rows: list[dict[str, object]] = []
    if design.spin_rate is None:
        return pd.DataFrame(rows, columns=["design", "spin rate error", "max real part"])
    for delta in plan.spec.spin_rate_errors:
        with design.keyed(f"comparison.spin_rate_errors ({delta:+g})"):
            perturbed = design.system(spin_rate=design.spin_rate * (1 + delta))
        for name, item in designs.items():
            if item.is_linear:
                poles = np.linalg.eigvals(item.closed_loop_matrix_on(perturbed))
                rows.append(
                    {
                        "design": name,
                        "spin rate error": float(delta),
                        "max real part": float(poles.real.max()),
                    }
                )
    return pd.DataFrame(rows, columns=["design", "spin rate error", "max real part"])


def compare_plan(plan: ComparisonPlan, progress: Progress = _QUIET) -> Comparison:
    """Build, run and measure the designs of a plan.

    Parameters
    ----------
    plan : ComparisonPlan
        From `plan_comparison`.
    progress : Progress, optional
        Shows the stages on a terminal; quiet by default.

    Returns
    -------
    Comparison
    """
    with blas_threads_for(4 * plan.modes.n):  # small dense problems: one BLAS thread
        return _compare_plan(plan, progress)


def _compare_plan(plan: ComparisonPlan, progress: Progress) -> Comparison:
    design, modes, spec = plan.design, plan.modes, plan.spec
    progress("comparison: designs")
    designs, times = build_designs(plan)
    check_size(plan, count=len(designs))
    x0, timepts = plan.initial_state, plan.timepts()
    responses: dict[str, Trajectory] = {}
    rows: list[dict[str, object]] = []
    progress("comparison: runs", total=len(designs), unit="design")
    for name, item in designs.items():
        with design.keyed(name):
            responses[name] = item.respond(
                x0, timepts, spec.sample_time, spec.band, plant=plan.truth
            )
        rows.append(
            {
                "design": name,
                **metrics_row(item, responses[name], plan.actuators, times[name], plan.truth),
            }
        )
        progress.advance()
    metrics = pd.DataFrame(rows, columns=["design", *METRIC_COLUMNS]).set_index("design")
    reduced = pd.DataFrame(columns=REDUCED_COLUMNS)
    by_mode: pd.DataFrame | None = None
    progress("comparison: robustness and spillover")
    if spec.designed_modes is not None and spec.designed_modes < modes.n:
        proportional, _ = first_law(design, "modal_damping", modes)
        with design.keyed("comparison.designed_modes"):
            reduced, by_mode = reduced_tables(
                modes, plan.actuators, spec, proportional, design.observer
            )
    robustness = _robustness(plan, designs)
    progress.close()
    return Comparison(
        designs=designs,
        responses=responses,
        metrics=metrics,
        robustness=robustness,
        reduced=reduced,
        realization=realization_table(modes, plan.actuators),
        spec=spec,
        spillover=by_mode,
    )


def compare(
    design: Design,
    modes: ModalBasis | None = None,
    progress: Progress = _QUIET,
    *,
    only: Iterable[str] | None = None,
) -> Comparison:
    """Run and measure every design of `comparison_designs`.

    Parameters
    ----------
    design : Design
        With ``[actuators]`` and ``[simulation]``; its laws, ``[observer]``
        and ``[comparison]`` decide which designs are compared.
    modes : ModalBasis, optional
        The design's modal analysis, if already computed.
    progress : Progress, optional
        Shows the stages (designs, runs, robustness, spillover) on a
        terminal (`workbench.progress.Progress`); quiet by default.
    only : iterable of str, optional
        Build and run only these designs (names of `DESIGN_NAMES`).

    Returns
    -------
    Comparison

    Examples
    --------
    >>> from workbench import compare, load_design
    >>> comparison = compare(load_design("designs/dual_spin_1979.toml"))  # doctest: +SKIP
    >>> comparison.metrics.loc["lqr", "settling time [s]"]  # doctest: +SKIP
    2.0107...
    """
    progress = cast(Progress, check_progress(progress))
    return compare_plan(plan_comparison(design, modes, only), progress)
