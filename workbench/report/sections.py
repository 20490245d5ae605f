"""The report's sections: one short builder each, returning typed blocks.

Every builder takes the `Context` (the design, its modes, the comparison if
the design has one, the resolved `ReportSettings`) and returns a list of
`Heading`, `Text`, `Table` and `Figure` blocks; a section with nothing to
show returns an empty list and is left out. Designs are told apart by their
declared interface (``kind``, ``is_linear``, ``uses_observer``,
``observer``), never by their names.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import TypeAlias, cast

import control
import numpy as np
import pandas as pd

from .. import __version__
from ..analysis.comparison import Comparison
from ..analysis.cost import design_cost_table
from ..analysis.frequency import frequency_responses
from ..analysis.locus import (
    LocusResult,
    damping_gain_locus,
    observer_gain_locus,
    siso_damping_check,
    spin_rate_locus,
)
from ..analysis.plots import (
    bode_figure,
    campbell_figure,
    comparison_phase_plane_figure,
    comparison_response_figure,
    locus_figure,
    stability_figure,
)
from ..analysis.stability_map import stability_map
from ..designs import Design
from ..laws import (
    ActuatedDesign,
    CoupledObserverDesign,
    ModalRealization,
    ObserverBasedDesign,
    ObserverDesign,
    Trajectory,
)
from ..laws.poles import format_poles, matched
from ..numerics.stability import unstable_poles
from ..plant import Actuators, GyroscopicSystem, ModalBasis, paper_1979
from ..runs import METRICS
from ..schema import ComparisonSettings
from ..types import ArrayLike, ComplexArray, FloatArray
from .blocks import Data, Figure, Heading, Table, Text, md_escape
from .placement_section import placement_section
from .settings import ReportSettings
from .tables import pole_text

__all__ = ["Context", "SECTIONS"]

#: What a section builder returns a list of, in reading order.
Block: TypeAlias = Heading | Text | Table | Data | Figure

#: An observer a design acts through: the modal one or a coupled one.
_Observer: TypeAlias = ObserverDesign | CoupledObserverDesign


@dataclass(frozen=True, eq=False)
class Context:
    """What every section builder reads.

    Attributes
    ----------
    design : Design
        The design the report is of.
    modes : ModalBasis
        Its modal analysis.
    comparison : Comparison or None
        Its comparison; None without ``[actuators]`` and ``[simulation]``.
    settings : ReportSettings
        What the report shows, resolved.
    summary : dict
        The report's headline numbers (``summary.json``): the sections add
        to it.
    timings : dict
        The report's run-dependent numbers: the sections add to it.
    """

    design: Design
    modes: ModalBasis
    comparison: Comparison | None
    settings: ReportSettings
    summary: dict[str, object] = field(default_factory=dict)
    timings: dict[str, object] = field(default_factory=dict)


def _label(key: str) -> str:
    """The rendered label of a metric of `METRICS`."""
    return METRICS[key].label


def _spec(comparison: Comparison) -> ComparisonSettings:
    """The comparison's settings (`compare` always records them)."""
    spec = comparison.spec
    assert spec is not None, "a Comparison without its settings"
    return spec


def _actuators(design: Design) -> Actuators:
    """The actuators of a design that has a comparison."""
    actuators = design.actuators
    assert actuators is not None, "a comparison without [actuators]"
    return actuators


def _names(names: Iterable[str], limit: int = 8) -> str:
    names = list(names)
    shown = ", ".join(names[:limit]) + (
        f" and {len(names) - limit} more" if len(names) > limit else ""
    )  # no parentheses: the callers put the list in parentheses
    return md_escape(shown)


def introduction(context: Context) -> list[Block]:
    """The design, the versions, and a warning about unstable designs.

    Parameters
    ----------
    context : Context
        The design and its comparison.

    Returns
    -------
    list
        `Text` blocks.
    """
    design = context.design
    source = f" — design file {md_escape(design.path.name)}" if design.path else ""
    text: list[Block] = [
        Text(
            f"{md_escape(design.description)}{source}, workbench {__version__}, "
            f"python-control {control.__version__}."
        )
    ]
    comparison = context.comparison
    if comparison is None:
        return text
    unstable = [
        name
        for name, item in comparison.designs.items()
        if item.is_linear and unstable_poles(item.poles).size
    ]
    observer = (
        np.empty(0, complex) if design.observer is None else unstable_poles(design.observer.poles)
    )
    if design.allow_unstable and (unstable or len(observer)):
        parts = [
            f"`{name}` (max Re {comparison.value(name, 'max_real_part'):+.3g})" for name in unstable
        ]
        if len(observer):
            parts.append(f"the observer (poles {format_poles(observer)})")
        text.append(
            Text(
                "**Warning: unstable designs.** The design file sets "
                "`allow_unstable = true`, and these are not asymptotically stable: "
                f"{', '.join(parts)}. Their metrics describe a response that does not "
                "decay."
            )
        )
    return text


def plant(context: Context) -> list[Block]:
    """The plant and its modes: the modal table, a reduction's accuracy, the
    Campbell diagram.

    Parameters
    ----------
    context : Context
        The design and its modes; the residuals (and a reduction's accuracy)
        go into the summary.

    Returns
    -------
    list
        A `Heading`, then `Text`, `Table` and `Figure` blocks.
    """
    design, modes = context.design, context.modes
    residuals = modes.residuals()
    spin = (
        "no spin rate" if design.spin_rate is None else f"spin rate {design.spin_rate:.10g} rad/s"
    )
    kind = "gyroscopic" if modes.system.is_gyroscopic else "non-gyroscopic (g = 0)"
    if not modes.system.is_conservative:
        kind += f", with {modes.system.nonconservative_terms()}"
    relations = (
        ("|PᵀMP − I|", "|PᵀGP + A|/ω_max")
        if modes.is_conservative
        else ("|WᵀV − I|", "|WᵀAV − J|/ρ(A)")
    )
    coordinates = modes.system.coordinates
    assert coordinates is not None  # named by GyroscopicSystem on construction
    context.summary["residuals"] = {
        "orthonormality": residuals.orthonormality,
        "decoupling": residuals.decoupling,
    }
    blocks: list[Block] = [
        Heading("The plant and its modes"),
        Text(
            ("The reduced model: " if design.reduction is not None else "")
            + f"{modes.n} coordinates ({_names(coordinates)}), {kind}; {spin}. "
            f"Modal analysis residuals: {relations[0]} = {residuals.orthonormality:.1e}, "
            f"{relations[1]} = {residuals.decoupling:.1e}."
        ),
        Table(
            "modes",
            modes.to_pandas(),
            "Natural frequencies and the dominant coordinate of each mode (energy shares).",
            digits=7,
        ),
    ]
    blocks += _reduction_blocks(context)
    blocks += _campbell_blocks(context)
    return blocks


def _reduction_blocks(context: Context) -> list[Block]:
    """A reduced model's size and frequencies against the full model's."""
    reduction = context.design.reduction
    if reduction is None:
        return []
    accuracy = reduction.accuracy()
    context.summary["reduction"] = {
        "full_n": reduction.full.n,
        "largest_relative_difference": float(accuracy["relative difference"].abs().max()),
    }
    return [
        Text(
            f"The design runs on a reduced model ([reduction]) of the {reduction.full.n}-"
            f"coordinate plant: {len(reduction.retained)} retained coordinates (where the "
            "actuators push and the sensors read) and "
            f"{reduction.interior_frequencies.size} fixed-interface modes (Craig-Bampton). "
            "Its frequencies against the full model's lowest pairs, computed on the "
            "sparse model (shift-invert Arnoldi):"
        ),
        Table(
            "reduction",
            accuracy,
            "The reduced model's frequencies lie above the full model's (Rayleigh-Ritz); "
            "the difference grows with the mode.",
            digits=7,
        ),
    ]


def _campbell_blocks(context: Context) -> list[Block]:
    """The Campbell diagram of a spinning plant."""
    design = context.design
    if design.spin_rate is None:
        return []
    low, high = context.settings.campbell_factors
    nominal = design.spin_rate
    start, stop = design.spin_rates_within(low * nominal, high * nominal)  # bearing tables
    campbell = spin_rate_locus(
        lambda rate: design.system(spin_rate=rate), np.linspace(start, stop, 141)
    )
    blocks: list[Block] = [
        Figure(
            "campbell",
            campbell_figure(campbell, nominal),
            campbell.to_pandas(),
            "Campbell diagram: the open-loop natural frequencies against the "
            "rotor spin rate; the dashed line is the design's spin rate.",
        )
    ]
    if not context.modes.is_conservative:  # damped: its modes can turn unstable with the spin
        blocks += _stability_blocks(context, campbell)
    return blocks


def _fixed_designs(comparison: Comparison | None) -> list[ActuatedDesign]:
    """The first linear realized modal design and the first coupled one
    without an observer: controllers that can be held fixed over the spin rate."""
    if comparison is None:
        return []
    return [
        item
        for item in (
            _first(comparison, _linear_realized),
            _first(comparison, lambda item: item.kind == "coupled" and item.observer is None),
        )
        if item is not None
    ]


def _stability_blocks(context: Context, campbell: LocusResult) -> list[Block]:
    """Damping over the spin rate and the onset of instability, open and closed loop."""
    design = context.design
    nominal = design.spin_rate
    assert nominal is not None  # a spinning plant: `_campbell_blocks` checked
    rates = campbell.values

    def system_at(rate: float) -> GyroscopicSystem:
        return design.system(spin_rate=rate)

    open_map = stability_map(system_at, rates)
    closed = [
        spin_rate_locus(system_at, rates, item) for item in _fixed_designs(context.comparison)
    ]
    open_loop = LocusResult(
        campbell.parameter, rates, campbell.branches, "open loop", campbell.onset
    )
    context.summary["onset_of_instability"] = campbell.onset
    context.summary["closed_loop_onsets"] = {item.name: item.onset for item in closed}

    def onset(result: LocusResult) -> str:
        return (
            "stable throughout"
            if result.onset is None
            else f"unstable from {result.onset:.6g} rad/s"
        )

    low, high = rates[0], rates[-1]
    words = "; ".join(f"`{item.name}` (closed loop, fixed): {onset(item)}" for item in closed)
    return [
        Figure(
            "stability_map",
            stability_figure(open_map, [open_loop, *closed], nominal),
            open_map.to_pandas(),
            "Damping ratio of each open-loop mode (above) and the largest real part "
            "of the open and closed loops (below) against the spin rate; dotted: "
            "the onsets of instability, root-found.",
        ),
        Text(
            f"Between {low:.4g} and {high:.4g} rad/s the open loop is {onset(open_loop)}"
            + (f"; {words}" if words else "")
            + f". The design spins at {nominal:.4g} rad/s. "
            "`workbench campbell` prints each mode's damping ratio over the spin rate."
        ),
    ]


def _describe(name: str, item: ActuatedDesign) -> str:
    return f"`{name}`: {item.describe()}"


def _feedback_of(item: ActuatedDesign, items: dict[str, ActuatedDesign]) -> ActuatedDesign | None:
    """The design whose feedback `item` closes through an observer (or None)."""
    if item.kind == "coupled":  # a coupled design through an observer
        return cast(ObserverBasedDesign, item).feedback
    return next(
        (
            other
            for other in items.values()
            if other.kind == "modal" and other.observer is None and other.law is item.law
        ),
        None,
    )


def _pairs(poles: ArrayLike) -> ComplexArray:
    """One pole per conjugate pair (upper half-plane, and real ones), by frequency."""
    values = np.asarray(poles, dtype=complex)
    chosen = values[values.imag >= 0]
    return chosen[np.lexsort((chosen.real, np.abs(chosen)))]


def _pole_blocks(comparison: Comparison) -> list[Block]:
    """One compact table of closed-loop pole pairs, a column per design or
    observer; a design through an observer whose poles are its feedback's
    and its observer's (the separation principle, checked here to 1e-6) is
    not repeated. The full per-design tables are written as data, and shown
    folded."""
    items = comparison.designs
    columns: dict[str, ComplexArray] = {}
    merged: list[tuple[str, str]] = []
    observers: dict[int, tuple[str, _Observer]] = {}
    for name, item in items.items():
        if not item.is_linear:
            continue
        if item.observer is not None:
            observer = cast(_Observer, item.observer)
            observers.setdefault(id(observer), (f"{item.kind} observer", observer))
            feedback = _feedback_of(item, items)
            if feedback is not None:
                union = np.concatenate([feedback.poles, observer.achieved])
                gap = np.abs(matched(union, item.poles) - union).max()
                if gap <= 1e-6 * max(np.abs(union).max(), 1.0):
                    merged.append((name, feedback.name))
                    continue
        columns[name] = _pairs(item.poles)
    for label, observer in observers.values():
        columns[label] = _pairs(observer.achieved)
    if not columns:
        return []
    length = max(values.size for values in columns.values())
    frame = pd.DataFrame(
        {
            name: [pole_text(v) for v in values] + [""] * (length - values.size)
            for name, values in columns.items()
        },
        index=pd.RangeIndex(1, length + 1, name="pair"),
    )
    note = (
        ""
        if not merged
        else " Not repeated: "
        + "; ".join(
            f"`{name}` has the poles of `{feedback}` and of its observer"
            for name, feedback in merged
        )
        + " (the separation principle, checked to 1e-6)."
    )
    blocks: list[Block] = [
        Table(
            "poles",
            frame,
            "Closed-loop poles, one per conjugate pair (re ± im j), "
            "lowest frequency first; the observers' eigenvalues as "
            f"achieved.{note}",
        )
    ]
    for name, table in comparison.pole_tables().items():
        blocks.append(Data(f"poles_{name}", table))
    for label, observer in observers.values():
        blocks.append(
            Table(
                f"{label.replace(' ', '_')}_poles",
                observer.pole_table(),
                f"The {label}'s eigenvalues requested and achieved, with the error.",
                folded=True,
            )
        )
    return blocks


def designs(context: Context) -> list[Block]:
    """The compared designs, one sentence each, and their closed-loop poles.

    Parameters
    ----------
    context : Context
        The comparison (none: the section is left out).

    Returns
    -------
    list
        A `Heading`, a `Text`, the pole `Table` blocks and their `Data`.
    """
    comparison = context.comparison
    if comparison is None:
        return []
    items = comparison.designs
    blocks: list[Block] = [
        Heading("The designs"),
        Text(
            f"All designs act through the same physical actuators "
            f"({_names(_actuators(context.design).names)}); relay laws run as digital relays "
            f"sampled every {_spec(comparison).sample_time:g} s.\n\n"
            + "\n".join(f"- {_describe(name, item)}" for name, item in items.items())
        ),
    ]
    blocks += _pole_blocks(comparison)
    return blocks


def _response_data(
    comparison: Comparison, signal: str, values: Callable[[Trajectory], FloatArray]
) -> pd.DataFrame:
    return pd.concat(
        [
            pd.DataFrame({"time [s]": trajectory.time, "design": name, signal: values(trajectory)})
            for name, trajectory in comparison.responses.items()
        ],
        ignore_index=True,
    )


def _state_of(row: int) -> Callable[[Trajectory], FloatArray]:
    """A trajectory's physical state ``x[row]``."""
    return lambda trajectory: trajectory.x[row]


def _force_of(column: int) -> Callable[[Trajectory], FloatArray]:
    """A trajectory's actuator force ``F[column]``."""
    return lambda trajectory: trajectory.forces[column]


def time_responses(context: Context) -> list[Block]:
    """Every design's response of each signal of ``[report] signals``.

    Parameters
    ----------
    context : Context
        The comparison (none: the section is left out) and the signals.

    Returns
    -------
    list
        A `Heading` and one `Figure` per signal.
    """
    comparison = context.comparison
    if comparison is None or not context.settings.signals:
        return []
    system, actuators = context.modes.system, _actuators(context.design)
    blocks: list[Block] = [Heading("Time responses")]
    for signal in context.settings.signals:
        if signal in system.state_names:
            values = _state_of(system.state_names.index(signal))
            what = f"{md_escape(signal)} of every design"
        else:
            values = _force_of(actuators.names.index(signal))
            what = f"Force of actuator {md_escape(signal)} for every design"
        blocks.append(
            Figure(
                f"response_{signal}",
                comparison_response_figure(comparison, signal),
                _response_data(comparison, signal, values),
                f"{what} from the same initial state, modal designs left, coupled "
                "right (dashed: through an observer).",
            )
        )
    return blocks


def _phase_data(comparison: Comparison, mode: int) -> pd.DataFrame:
    return pd.concat(
        [
            pd.DataFrame(
                {
                    "time [s]": trajectory.time,
                    "design": name,
                    f"xi{mode}": trajectory.w[2 * mode - 2],
                    f"eta{mode}": trajectory.w[2 * mode - 1],
                }
            )
            for name, trajectory in comparison.responses.items()
        ],
        ignore_index=True,
    )


def phase_planes(context: Context) -> list[Block]:
    """Every design's phase plane of each mode of ``[report] phase_plane_modes``.

    Parameters
    ----------
    context : Context
        The comparison (none: the section is left out) and the modes.

    Returns
    -------
    list
        A `Heading`, a `Text` if the relays never switched, and one `Figure`
        per mode.
    """
    comparison = context.comparison
    if comparison is None or not context.settings.phase_plane_modes:
        return []
    n = context.modes.n
    relays = [  # the on-off structure of every relay design's law
        structure
        for item in comparison.designs.values()
        if item.law is not None and (structure := item.law.on_off(n)) is not None
    ]
    deadbands = relays[0].deadbands if relays else None
    points = [
        trajectory.switch_points.assign(design=name)
        for name, trajectory in comparison.responses.items()
        if trajectory.switch_points is not None and len(trajectory.switch_points)
    ]
    blocks: list[Block] = [Heading("Phase planes")]
    if relays and not points:
        blocks.append(Text("The relays never switched: every mode stayed inside its deadband."))
    for mode in context.settings.phase_plane_modes:
        deadband = None if deadbands is None else float(deadbands[mode - 1])
        edges = (
            ""
            if deadband is None
            else f", the relay deadband ±{deadband:.3g} dotted and "
            "the relay switching points marked (all of them: data/switch_points.csv)"
        )
        blocks.append(
            Figure(
                f"phase_plane_{mode}",
                comparison_phase_plane_figure(comparison, mode, deadband),
                _phase_data(comparison, mode),
                f"Phase plane of mode {mode} (ξ{mode}, η{mode}) for every design{edges}.",
            )
        )
    return blocks


def switch_points(context: Context) -> dict[str, pd.DataFrame]:
    """The relays' switching points, as data only (data/switch_points.csv).

    Parameters
    ----------
    context : Context
        The comparison.

    Returns
    -------
    dict
        ``{"switch_points": DataFrame}``, the switches of every design; empty
        without a comparison or a switch.
    """
    comparison = context.comparison
    if comparison is None:
        return {}
    frames = [
        trajectory.switch_points.assign(design=name)
        for name, trajectory in comparison.responses.items()
        if trajectory.switch_points is not None and len(trajectory.switch_points)
    ]
    if not frames:
        return {}
    return {"switch_points": pd.concat(frames, ignore_index=True)}


def frequency(context: Context) -> list[Block]:
    """Bode plots of each pair of ``[report] frequency_pairs``: the open loop
    and every linear closed loop.

    Parameters
    ----------
    context : Context
        The design (no actuators: the section is left out), its modes and
        comparison, and the pairs.

    Returns
    -------
    list
        A `Heading` and one `Figure` per pair.
    """
    pairs = context.settings.frequency_pairs
    if not pairs or context.design.actuators is None:
        return []
    modes = context.modes
    designs = {} if context.comparison is None else context.comparison.designs
    result = frequency_responses(
        modes.system,
        context.design.actuators,
        pairs,
        designs=designs,
        frequencies=modes.frequencies,
    )
    data = result.to_pandas()
    blocks: list[Block] = [Heading("Frequency responses")]
    for source, target in pairs:
        chosen = data[(data["input"] == source) & (data["output"] == target)]
        closed = (
            ""
            if source.startswith("Q_")
            else " (closed loops: a disturbance added at the actuator)"
        )
        blocks.append(
            Figure(
                f"bode_{source}_{target}",
                bode_figure(result, source, target, designs=designs),
                chosen,
                f"Frequency response from {md_escape(source)} to "
                f"{md_escape(target)}: the open loop and every linear "
                f"closed loop{closed}; modal frequencies dotted.",
            )
        )
    return blocks


def _first(comparison: Comparison, test: Callable[[ActuatedDesign], bool]) -> ActuatedDesign | None:
    return next((item for item in comparison.designs.values() if test(item)), None)


def _linear_realized(item: ActuatedDesign) -> bool:
    """A linear modal law realized through the actuators, without observer."""
    return item.kind == "modal" and item.is_linear and not item.uses_observer


def _damping_locus(context: Context) -> list[Block]:
    """The heading, the modal damping locus (ideal and realized) and its SISO check."""
    modes, settings, comparison = context.modes, context.settings, context.comparison
    if not modes.is_conservative:  # the modal laws act on a conservative plant's modes so far
        return []
    low, high = settings.damping_rates
    rates = np.linspace(low, high, 81)
    ideal = damping_gain_locus(modes, rates)
    branches = [ideal]
    realized = None if comparison is None else _first(comparison, _linear_realized)
    if realized is not None:
        # a linear modal design without an observer is a realization through the actuators
        branches.append(
            damping_gain_locus(modes, rates, realization=cast(ModalRealization, realized))
        )
    check = siso_damping_check(modes.frequencies[0], rates)
    context.summary["siso_root_locus_gap"] = check
    through = (
        ": ideal modal forces and forces realized through the actuators"
        if realized is not None
        else " (ideal modal forces)"
    )
    return [
        Heading("Root loci"),
        Figure(
            "locus_damping",
            locus_figure(branches, f"Modal damping rate 2ζω from {low:.3g} to {high:.3g} 1/s"),
            pd.concat([item.to_pandas().assign(locus=item.name) for item in branches]),
            f"Poles of modal proportional control as its rate 2ζω grows from {low:.3g} (×) to "
            f"{high:.3g} 1/s (○){through}.",
        ),
        Text(
            f"SISO check: for one mode the damping locus is the root locus of s/(s² + ω²); "
            f"python-control's root_locus_map and the state-space locus agree to {check:.1e}."
        ),
    ]


def _observer_locus(comparison: Comparison | None) -> list[Block]:
    """The modal observer's eigenvalues as its gain is scaled (if a design uses it)."""
    observed = (
        None
        if comparison is None
        else _first(comparison, lambda item: item.kind == "modal" and item.uses_observer)
    )
    if observed is None:
        return []
    modal_observer = cast(ObserverDesign, observed.observer)  # a modal design's is modal
    scale = observer_gain_locus(modal_observer, np.linspace(0.0, 1.0, 101))
    return [
        Figure(
            "locus_observer",
            locus_figure(scale, "Observer gain scale κ from 0 to 1"),
            scale.to_pandas(),
            "Eigenvalues of A − κB0CA: κ = 0 the open loop (×), κ = 1 the designed observer (○).",
        )
    ]


def _spin_rate_locus(context: Context) -> list[Block]:
    """Fixed designs' closed-loop poles over the plant's spin rate (spinning plants)."""
    design = context.design
    fixed = _fixed_designs(context.comparison)
    if design.spin_rate is None or not fixed:
        return []
    low, high = context.settings.spin_rate_factors
    nominal = design.spin_rate
    start, stop = design.spin_rates_within(low * nominal, high * nominal)  # bearing tables
    closed = [
        spin_rate_locus(
            lambda rate: design.system(spin_rate=rate), np.linspace(start, stop, 61), item
        )
        for item in fixed
    ]
    if not closed:
        return []
    return [
        Figure(
            "locus_spin_rate",
            locus_figure(closed, "Closed loops over the spin rate"),
            pd.concat([item.to_pandas().assign(locus=item.name) for item in closed]),
            "Closed-loop poles of fixed designs (designed at the nominal "
            f"spin rate) as the plant's spin rate goes from {low:g} to "
            f"{high:g} times nominal"
            + (
                "."
                if (start, stop) == (low * nominal, high * nominal)
                else f", within its bearings' tables: {start:.4g} to {stop:.4g} rad/s."
            ),
        )
    ]


def loci(context: Context) -> list[Block]:
    """Root loci: modal damping (ideal and realized), the observer gain, and
    the fixed designs over the spin rate.

    Parameters
    ----------
    context : Context
        The design, its modes and comparison, and the loci's ranges; the
        SISO check's gap goes into the summary.

    Returns
    -------
    list
        A `Heading`, the damping locus `Figure` and its `Text`, then a
        `Figure` for each further locus the design has.
    """
    return [
        *_damping_locus(context),
        *_observer_locus(context.comparison),
        *_spin_rate_locus(context),
    ]


def comparison_tables(context: Context) -> list[Block]:
    """The comparison's tables: metrics, realization, robustness, spillover.

    Parameters
    ----------
    context : Context
        The comparison (none: the section is left out); the design times go
        into the timings.

    Returns
    -------
    list
        A `Heading` and `Table` blocks.
    """
    comparison = context.comparison
    if comparison is None:
        return []
    table = comparison.to_pandas()
    design_time = _label("design_time")
    metrics = table.drop(columns=[design_time])
    context.timings[design_time] = table[design_time].to_dict()
    simulation = context.design.simulation
    assert simulation is not None, "a comparison without [simulation]"
    blocks: list[Block] = [
        Heading("Comparison"),
        Table(
            "comparison",
            metrics,
            f"Every design from the same initial state over "
            f"{simulation.duration:g} s; settling into the band "
            f"{_spec(comparison).band:.3g} on every mode's amplitude; "
            "energy ∫FᵀF dt, fuel ∫Σ|F_j| dt; spin-rate robustness and spillover columns as in "
            "docs/comparison.md."
            + (
                " Every controller designed on the undamped model (without c and h) and "
                "run on the damped plant ([comparison] design_undamped)."
                if _spec(comparison).design_undamped
                else ""
            ),
        ),
        Table(
            "realization",
            comparison.realization,
            "What the actuators make of a unit modal force Z_r on each mode (least squares): "
            "lost share, the realized Y_r, Z_r and what lands on other modes.",
        ),
    ]
    if len(comparison.robustness):
        blocks.append(
            Table(
                "robustness",
                comparison.robustness.pivot(
                    index="design", columns="spin rate error", values="max real part"
                ),
                "Largest real part of the closed-loop poles when the plant's spin rate is "
                "Ω₀(1 + δ), the designs fixed at Ω₀.",
            )
        )
    if len(comparison.reduced):
        blocks.append(
            Table(
                "spillover",
                comparison.reduced.set_index("design"),
                "Designs on the lowest modes closed around the full plant: through "
                "the modal filter and through a reduced observer of the velocity "
                "sensors.",
            )
        )
    if comparison.spillover is not None:
        has_observer = context.design.observer is not None
        through = "the reduced observer" if has_observer else "the modal filter"
        blocks.append(
            Table(
                "spillover-by-mode",
                comparison.spillover,
                f"Every mode's largest closed-loop real part [1/s] under the designs on the "
                f"lowest {int(comparison.spillover['designed'].sum())} modes, read through "
                f"{through}: the designed modes show the control, the next ones what spilled "
                "into them (0: untouched; above 0: destabilized).",
            )
        )
    return blocks


def findings(
    metrics: pd.DataFrame, robustness: pd.DataFrame, reduced: pd.DataFrame | None = None
) -> str:
    """Sentences read off the comparison's tables (no number typed in).

    Parameters
    ----------
    metrics : pandas.DataFrame
        `Comparison.metrics` (the design time may be dropped).
    robustness : pandas.DataFrame
        `Comparison.robustness`.
    reduced : pandas.DataFrame, optional
        `Comparison.reduced`.

    Returns
    -------
    str
        A Markdown list, one sentence per item.
    """
    sentences = []
    settled = metrics[_label("settling_time")].dropna()
    if len(settled):
        sentences.append(
            f"Fastest into the band: `{settled.idxmin()}` ({settled.min():.3g} s); "
            f"slowest: `{settled.idxmax()}` ({settled.max():.3g} s)."
        )
    modal = metrics.index[metrics["kind"] == "modal"]
    if len(settled) and len(modal) and settled.idxmin() not in modal:
        fastest, reference = settled.idxmin(), modal[0]
        fuel = _label("fuel")
        ratio = metrics.loc[reference, fuel] / metrics.loc[fastest, fuel]
        more = f"{ratio:.3g}× less fuel" if ratio >= 1 else f"{1 / ratio:.3g}× more fuel"
        sentences.append(f"The fastest, `{fastest}`, uses {more} than `{reference}`.")
    never = list(metrics.index[metrics[_label("settling_time")].isna()])
    if never:
        sentences.append(
            "Not settled within the horizon: " + ", ".join(f"`{name}`" for name in never) + "."
        )
    for column, what in ((_label("fuel"), "fuel"), (_label("control_energy"), "energy")):
        sentences.append(
            f"Least {what}: `{metrics[column].idxmin()}` "
            f"({metrics[column].min():.3g}); most: `{metrics[column].idxmax()}` "
            f"({metrics[column].max():.3g})."
        )
    limit = _label("peak_force_ratio")
    over = metrics.index[metrics[limit] > 1]
    sentences.append(
        "Over the force limits: "
        + (", ".join(f"`{name}` ({metrics.loc[name, limit]:.3g}×)" for name in over) or "none")
        + "."
    )
    if len(robustness):
        worst = robustness.groupby("design")["max real part"].max()
        unstable = worst[worst >= 0]
        sentences.append(
            "Unstable for some spin-rate error of the range: "
            + (
                ", ".join(f"`{name}` (max Re {value:+.3g})" for name, value in unstable.items())
                or "none"
            )
            + "."
        )
    if reduced is not None and len(reduced):
        column = "max Re, reduced design + reduced observer"
        unstable = reduced[reduced[column] >= 0]
        if reduced[column].notna().any():
            sentences.append(
                f"Designed on the lowest {int(reduced['designed modes'].iloc[0])} modes and read "
                "through a reduced observer, unstable: "
                + (
                    ", ".join(
                        f"`{row.design}` (max Re {row[column]:+.3g})"
                        for _, row in unstable.iterrows()
                    )
                    or "none"
                )
                + "."
            )
    return "\n".join(f"- {sentence}" for sentence in sentences)


def findings_section(context: Context) -> list[Block]:
    """The findings read off the comparison (`findings`).

    Parameters
    ----------
    context : Context
        The comparison (none: the section is left out).

    Returns
    -------
    list
        A `Heading` and a `Text`.
    """
    comparison = context.comparison
    if comparison is None:
        return []
    metrics = comparison.metrics.drop(columns=[_label("design_time")])
    return [Heading("Findings"), Text(findings(metrics, comparison.robustness, comparison.reduced))]


def design_cost(context: Context) -> list[Block]:
    """Seconds to design on synthetic plants, when timings are asked for.

    Parameters
    ----------
    context : Context
        The settings (no timings: the section is left out); the table goes
        into the timings.

    Returns
    -------
    list
        A `Heading` and a `Table`.
    """
    if not context.settings.timings:
        return []
    cost = design_cost_table()
    context.timings["design_cost"] = cost.to_dict(orient="records")
    return [
        Heading("Design cost"),
        Table(
            "design_cost",
            cost,
            "Seconds to design on synthetic plants with one actuator "
            "per coordinate, each the median of repeated runs (machine-dependent: this "
            "machine, this run). benchmarks/design_cost.py measures up to n = 500 with "
            "control.place too.",
        ),
    ]


def paper_notes(context: Context) -> list[Block]:
    """The paper's misprints, for the paper's own plant only.

    Parameters
    ----------
    context : Context
        The design (another plant: the section is left out).

    Returns
    -------
    list
        A `Heading` and a `Table`.
    """
    if not paper_1979.applies_to(context.design.plant):
        return []
    return [
        Heading("The paper's misprints found on the way"),
        Table(
            "misprints",
            pd.DataFrame(
                paper_1979.MISPRINTS,
                columns=["where", "as printed", "as implemented", "checked by"],
            ),
            "Misprints and garbled equations of the 1979 print.",
        ),
    ]


#: The sections in reading order, with the progress message each starts with.
SECTIONS: tuple[tuple[str, Callable[[Context], list[Block]]], ...] = (
    ("introduction", introduction),
    ("plant and modes", plant),
    ("designs", designs),
    ("time responses", time_responses),
    ("phase planes", phase_planes),
    ("frequency responses", frequency),
    ("root loci", loci),
    ("comparison", comparison_tables),
    ("findings", findings_section),
    ("actuator placement", placement_section),
    ("design cost", design_cost),
    ("the paper's notes", paper_notes),
)
