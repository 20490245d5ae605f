"""Plots of the comparison's analyses: responses side by side, phase planes,
Bode plots, parameter loci and the Campbell diagram.

Compute, then plot: each function takes a result object (`Comparison`,
`FrequencyResult`, `LocusResult`) and returns a `matplotlib.figure.Figure`
built without pyplot. Every axis is labelled with its unit, every figure
has a legend, placed by `figures.place_legend` where it hides no data.

The comparison's figures are small multiples: one panel per design family
(``kind``: modal designs left, coupled designs right; a family of more than
`MAX_CURVES` designs split further), within a panel the designs acting
through an observer dashed, the others solid. A design keeps its colour in
every figure (its place in ``comparison.designs``). Designs are told apart
by their interface (``kind``, ``is_linear``, ``uses_observer``), never by
their names.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..drawing import ShownFigure
from ..laws import ActuatedDesign
from ..plant import Actuators
from ..types import ComplexArray
from .figures import draw_deadband, place_legend, place_legends, signal_label
from .frequency import FrequencyResult, wrapped_phase

if TYPE_CHECKING:
    from .comparison import Comparison
    from .locus import LocusResult
    from .stability_map import StabilityMap

__all__ = [
    "MAX_CURVES",
    "bode_figure",
    "campbell_figure",
    "comparison_phase_plane_figure",
    "comparison_response_figure",
    "locus_figure",
    "stability_figure",
]

#: At most this many designs share one axes.
MAX_CURVES = 5

#: Design families in the order of the panels; other kinds follow.
_KIND_ORDER = ("modal", "coupled")

#: Panels of a figure: ``[(title, [design names])]``.
_Panels = list[tuple[str, list[str]]]


def _style(through_observer: bool) -> str:
    return "--" if through_observer else "-"


def _colors(names: Iterable[str]) -> dict[str, str]:
    """A colour per design name, by its place in `names` (C0, C1, ...)."""
    return {name: f"C{number % 10}" for number, name in enumerate(names)}


def _chunks(title: str, names: list[str]) -> _Panels:
    """`names` in panels of at most `MAX_CURVES`, numbered if more than one."""
    parts = [names[start : start + MAX_CURVES] for start in range(0, len(names), MAX_CURVES)]
    if len(parts) == 1:
        return [(title, parts[0])]
    return [(f"{title} ({number}/{len(parts)})", part) for number, part in enumerate(parts, 1)]


def families(designs: Mapping[str, ActuatedDesign], names: Iterable[str] | None = None) -> _Panels:
    """The panels of a comparison figure: ``[(title, [design names])]``.

    One panel per design ``kind`` (modal, then coupled, then any other, in
    order of appearance), each of at most `MAX_CURVES` designs: a larger
    family is split into its linear designs and its relays (``is_linear``),
    then into numbered chunks.

    Parameters
    ----------
    designs : mapping
        ``name -> design`` (``kind``, ``is_linear``).
    names : sequence of str, optional
        The designs to place (default: all of `designs`), in their order.

    Returns
    -------
    list of (str, list of str)
        Each panel's title and the names of its designs.
    """
    names = list(designs) if names is None else list(names)
    kinds = list(dict.fromkeys(designs[name].kind for name in names))
    kinds.sort(
        key=lambda kind: _KIND_ORDER.index(kind) if kind in _KIND_ORDER else len(_KIND_ORDER)
    )
    panels: _Panels = []
    for kind in kinds:
        members = [name for name in names if designs[name].kind == kind]
        title = f"{kind} designs"
        if len(members) <= MAX_CURVES:
            panels.append((title, members))
            continue
        for linear, what in ((True, "linear"), (False, "relays")):
            part = [name for name in members if bool(designs[name].is_linear) is linear]
            if part:
                panels.extend(_chunks(f"{title}, {what}", part))
    return panels


def comparison_response_figure(comparison: Comparison, signal: str) -> Figure:
    """One signal of every design: one panel per design family (modal left,
    coupled right; `families`), shared axes, through an observer dashed.

    Parameters
    ----------
    comparison : Comparison
    signal : str
        A state name (``q1``, ``q2_dot``, ...), an actuator name (its force,
        labelled with `Actuators.unit_of`), or a modal coordinate (``xi1``,
        ``eta3``, ...).

    Returns
    -------
    matplotlib.figure.Figure
    """
    designs = comparison.designs
    panels = families(designs, list(comparison.responses))
    colors = _colors(designs)
    figure = ShownFigure(figsize=(5.0 * len(panels), 3.8), layout="constrained")
    grid = figure.subplots(1, len(panels), sharex=True, sharey=True, squeeze=False)[0]
    any_design = next(iter(designs.values()))
    state_names = list(any_design.system.state_names)
    actuators = any_design.actuators
    for axes, (title, names) in zip(grid, panels, strict=True):
        for name in names:
            response = comparison.responses[name]
            if signal in state_names:
                values = response.x[state_names.index(signal)]
            elif signal in actuators.names:
                values = response.forces[actuators.names.index(signal)]
            else:
                kind, index = ("xi", 0) if signal.startswith("xi") else ("eta", 1)
                values = response.w[2 * (int(signal[len(kind) :]) - 1) + index]
            axes.plot(
                response.time,
                values,
                _style(designs[name].uses_observer),
                color=colors[name],
                linewidth=1.0,
                label=name,
            )
        axes.set_xlabel("time [s]")
        axes.set_title(title)
        axes.grid(True, alpha=0.3)
    grid[0].set_ylabel(signal_label(signal, any_design.system, actuators))
    place_legends(grid)
    return figure


def comparison_phase_plane_figure(
    comparison: Comparison, mode: int, deadband: float | None = None
) -> Figure:
    """Phase plane ``(xi_r, eta_r)`` of every design, one panel per design
    family (modal left, coupled right; `families`), shared axes: through an
    observer dashed, the start marked in every panel, the relays' switching
    points as dots of their design's colour and, in the panels holding a
    relay (``not is_linear``), the deadband ``eta = +-deadband``.

    Parameters
    ----------
    comparison : Comparison
    mode : int
        The mode r, from 1.
    deadband : float, optional
        The relays' deadband on ``eta_r`` (drawn where given).

    Returns
    -------
    matplotlib.figure.Figure
    """
    designs = comparison.designs
    panels = families(designs, list(comparison.responses))
    colors = _colors(designs)
    figure = ShownFigure(figsize=(5.6 * len(panels) + 1.6, 5.4), layout="constrained")
    grid = figure.subplots(1, len(panels), sharex=True, sharey=True, squeeze=False)[0]
    first = next(iter(comparison.responses.values()))
    reach = max(
        float(np.abs(response.w[2 * mode - 1]).max()) for response in comparison.responses.values()
    )
    relays = [any(not designs[name].is_linear for name in names) for _, names in panels]
    for axes, (title, names), relay in zip(grid, panels, relays, strict=True):
        for name in names:
            response = comparison.responses[name]
            axes.plot(
                response.w[2 * mode - 2],
                response.w[2 * mode - 1],
                _style(designs[name].uses_observer),
                linewidth=0.9,
                color=colors[name],
                label=name,
            )
            points = response.switch_points
            if points is not None and len(points):
                chosen = points[points["mode"] == mode]
                axes.scatter(
                    chosen["xi"],
                    chosen["eta"],
                    s=10,
                    marker="o",
                    color=colors[name],
                    edgecolors="k",
                    linewidths=0.3,
                    zorder=3,
                    label=f"{name}: switches ({len(chosen)})",
                )
        axes.plot(first.w[2 * mode - 2, :1], first.w[2 * mode - 1, :1], "ks", label="start")
        if deadband is not None and (relay or not any(relays)):
            draw_deadband(axes, deadband, reach, ":")
        axes.set_xlabel(f"ξ{mode} [energy norm]")
        axes.set_title(title)
        axes.grid(True, alpha=0.3)
    grid[0].set_ylabel(f"η{mode} [energy norm]")
    figure.suptitle(f"Phase plane of mode {mode}")
    place_legends(grid, fontsize="x-small")
    return figure


def _broken_at_wraps(values: ComplexArray) -> np.ma.MaskedArray:
    """`wrapped_phase` of `values`, masked just after each wrap (a jump of more
    than 200 degrees) so that the line breaks there instead of crossing the
    axes; the jumps of 180 degrees of an undamped path stay drawn."""
    phase = wrapped_phase(values)
    wraps = np.concatenate([[False], np.abs(np.diff(phase)) > 200.0])
    return np.ma.masked_array(phase, mask=wraps)


def _bode_panels(
    result: FrequencyResult, names: list[str], designs: Mapping[str, ActuatedDesign] | None
) -> _Panels:
    """``[(title, names)]`` of the closed loops: by family with `designs`,
    else direct feedback and through an observer (`result.through_observer`)."""
    if designs is not None:
        known = [name for name in names if name in designs]
        panels = families(designs, known)
        other = [name for name in names if name not in designs]
        return panels + (_chunks("other systems", other) if other else [])
    direct = [name for name in names if name not in result.through_observer]
    observed = [name for name in names if name in result.through_observer]
    panels = _chunks("direct feedback", direct) if direct else []
    return panels + (_chunks("through an observer", observed) if observed else [])


def bode_figure(
    result: FrequencyResult,
    source: str,
    target: str,
    *,
    designs: Mapping[str, ActuatedDesign] | None = None,
    actuators: Actuators | None = None,
) -> Figure:
    """Magnitude and phase from `source` to `target`, the open loop (black)
    in every column, the closed loops in small multiples, the modal
    frequencies dotted.

    The phase is wrapped to [-180°, 180°) (`wrapped_phase`; the axis label
    says so), its line broken where it wraps: an undamped collocated path
    stays at 0 or -180° instead of climbing by 180° at every resonance as
    the phase unwrapped from the lowest frequency does.
    (`FrequencyResult.to_pandas` gives the same wrapped phase.)

    Parameters
    ----------
    result : FrequencyResult
    source, target : str
        An input and an output of `result`.
    designs : mapping, optional
        ``name -> design`` of the closed loops (``comparison.designs``): one
        column per design family (modal, coupled; `families`), through an
        observer dashed, each design in its colour of the other figures.
        Without it: the direct feedbacks in one column, those through an
        observer in another.
    actuators : Actuators, optional
        For the unit of an actuator `source` (`Actuators.unit_of`; default:
        the actuators of `designs`); ``per force unit`` where it is unknown.

    Returns
    -------
    matplotlib.figure.Figure
    """
    chosen = {
        name: values
        for (name, s, t), values in result.responses.items()
        if (s, t) == (source, target)
    }
    closed = [name for name in chosen if name != "open loop"]
    panels = _bode_panels(result, closed, designs) or [("open loop", [])]
    colors = _colors(designs if designs is not None else closed)
    figure = ShownFigure(figsize=(4.6 * len(panels) + 2.4, 5.8), layout="constrained")
    grid = figure.subplots(2, len(panels), sharex=True, sharey="row", squeeze=False)
    for column, (title, names) in enumerate(panels):
        lines = [("open loop", "-", "k")] if "open loop" in chosen else []
        for name in names:
            through = (
                designs[name].uses_observer
                if designs is not None and name in designs
                else name in result.through_observer
            )
            lines.append((name, _style(through), colors.get(name, "C9")))
        _bode_column(grid[0, column], grid[1, column], title, result, chosen, lines)
    input_unit, unit = _bode_units(result, source, target, designs, actuators)
    grid[0, 0].set_ylabel(f"|{target} / {source}|\n[{unit} per {input_unit}]")
    grid[1, 0].set_ylabel("phase [deg] (−180° ≤ φ < 180°)")
    figure.suptitle(f"Frequency response {source} → {target}")
    place_legends(grid[0], fontsize="x-small")
    return figure


def _bode_column(
    magnitude_axes: Axes,
    phase_axes: Axes,
    title: str,
    result: FrequencyResult,
    chosen: Mapping[str, ComplexArray],
    lines: list[tuple[str, str, str]],
) -> None:
    """One column of `bode_figure`: the responses `lines` (name, style,
    colour) of `chosen`, the modal frequencies dotted, the axes set up."""
    for name, style, color in lines:
        width = 0.8 if name == "open loop" else 1.1
        values = chosen[name]
        magnitude_axes.loglog(
            result.omega, np.abs(values), style, color=color, linewidth=width, label=name
        )
        phase_axes.semilogx(
            result.omega, _broken_at_wraps(values), style, color=color, linewidth=width
        )
    for number, frequency in enumerate(result.modal_frequencies):
        for axes in (magnitude_axes, phase_axes):
            axes.axvline(
                frequency,
                color="gray",
                linestyle=":",
                linewidth=0.8,
                label="modal frequencies" if number == 0 and axes is magnitude_axes else None,
            )
    magnitude_axes.set_title(title)
    phase_axes.set_xlabel("ω [rad/s]")
    phase_axes.set_ylim(-200.0, 200.0)
    phase_axes.set_yticks(np.arange(-180.0, 181.0, 90.0))
    for axes in (magnitude_axes, phase_axes):
        axes.grid(True, which="both", alpha=0.3)


def _bode_units(
    result: FrequencyResult,
    source: str,
    target: str,
    designs: Mapping[str, ActuatedDesign] | None,
    actuators: Actuators | None,
) -> tuple[str, str]:
    """``(input unit, output unit)`` of `bode_figure`'s magnitude label."""
    if actuators is None and designs is not None:
        found = (getattr(item, "actuators", None) for item in designs.values())
        actuators = next((item for item in found if item), None)
    input_unit = None
    if actuators is not None and source in actuators.names:
        input_unit = actuators.unit_of(source)
    input_unit = input_unit or result.units.get(source) or "force unit"
    unit = result.units.get(target) or (
        "model units/s" if target.endswith("_dot") else "model units"
    )
    return input_unit, unit


def locus_figure(results: LocusResult | Iterable[LocusResult], title: str | None = None) -> Figure:
    """Branches of one or more `LocusResult` in the complex plane: start ×,
    end ○, one colour per result; the parameter values in the legend to
    four significant digits.

    Parameters
    ----------
    results : LocusResult or iterable of LocusResult
        The loci, drawn in one axes.
    title : str, optional
        Default ``"Locus over <parameter>"`` of the first.

    Returns
    -------
    matplotlib.figure.Figure
    """
    results = list(results) if isinstance(results, Iterable) else [results]  # one LocusResult
    figure = ShownFigure(figsize=(7.6, 5.4), layout="constrained")
    axes = figure.subplots()
    for number, result in enumerate(results):
        color = f"C{number}"
        for branch in result.branches.T:
            axes.plot(branch.real, branch.imag, "-", color=color, linewidth=0.9)
        axes.plot(
            result.start.real,
            result.start.imag,
            "x",
            color=color,
            label=f"{result.name}: {result.parameter} = {result.values[0]:.4g}",
        )
        axes.plot(
            result.branches[-1].real,
            result.branches[-1].imag,
            "o",
            color=color,
            markerfacecolor="none",
            label=f"{result.name}: {result.parameter} = {result.values[-1]:.4g}",
        )
    axes.axvline(0.0, color="gray", linewidth=0.8)
    axes.set_xlabel("real part [1/s]")
    axes.set_ylabel("imaginary part [rad/s]")
    axes.set_title(title or f"Locus over {results[0].parameter}")
    axes.grid(True, alpha=0.3)
    place_legend(axes, fontsize="x-small")
    return figure


def campbell_figure(result: LocusResult, nominal: float | None = None) -> Figure:
    """The Campbell diagram: natural frequencies (positive imaginary parts)
    against the spin rate, from an open-loop `spin_rate_locus`; every
    branch in one colour (one legend entry).

    Parameters
    ----------
    result : LocusResult
        An open-loop `spin_rate_locus`.
    nominal : float, optional
        The design's spin rate [rad/s] (a dashed line).

    Returns
    -------
    matplotlib.figure.Figure
    """
    figure = ShownFigure(figsize=(7.0, 4.6), layout="constrained")
    axes = figure.subplots()
    imaginary = result.branches.imag
    upper = [column for column in range(imaginary.shape[1]) if imaginary[:, column].mean() > 0]
    for number, column in enumerate(upper):
        axes.plot(
            result.values,
            imaginary[:, column],
            "-",
            color="C0",
            linewidth=1.0,
            label="natural frequencies" if number == 0 else None,
        )
    if nominal is not None:
        axes.axvline(nominal, color="gray", linestyle="--", label=f"design spin rate {nominal:.4g}")
    axes.set_xlabel("spin rate Ω [rad/s]")
    axes.set_ylabel("ω [rad/s]")
    axes.set_title("Campbell diagram of the open loop")
    axes.grid(True, alpha=0.3)
    place_legend(axes)
    return figure


#: Modes of the stability map named in its legend; the rest drawn in grey.
_NAMED_MODES = 6


def _mark_onset(axes: Axes, onset: float | None, color: str, label: str) -> None:
    """A vertical line at the onset of instability (nothing if there is none)."""
    if onset is not None:
        axes.axvline(onset, color=color, linestyle=":", linewidth=1.2, label=label)


def stability_figure(
    open_loop: StabilityMap,
    largest: Iterable[LocusResult],
    nominal: float | None = None,
) -> Figure:
    """Damping and stability over the spin rate, the onsets marked.

    Above: each open-loop mode's damping ratio against the spin rate (a mode
    below zero grows). Below: the largest real part of the open loop's and
    of each fixed closed loop's eigenvalues; a dotted line where each turns
    unstable (its `onset`).

    Parameters
    ----------
    open_loop : StabilityMap
        The open loop's `stability_map`.
    largest : iterable of LocusResult
        Spin-rate loci (`spin_rate_locus`): the open loop's and the fixed
        designs' closed loops, with their onsets; over any spin rates.
    nominal : float, optional
        The design's spin rate [rad/s] (a dashed line).

    Returns
    -------
    matplotlib.figure.Figure
    """
    figure = ShownFigure(figsize=(7.6, 7.2), layout="constrained")
    ratio_axes, growth_axes = figure.subplots(2, 1, sharex=True)
    zeta = open_loop.damping_ratios
    for mode in range(zeta.shape[1]):
        named = mode < _NAMED_MODES
        ratio_axes.plot(
            open_loop.spin_rates,
            zeta[:, mode],
            "-",
            color=f"C{mode}" if named else "0.7",
            linewidth=1.0,
            label=f"mode {mode + 1}" if named else None,
        )
    ratio_axes.axhline(0.0, color="black", linewidth=0.8)
    _mark_onset(
        ratio_axes, open_loop.onset, "C3", f"onset {open_loop.onset:.5g}" if open_loop.onset else ""
    )
    ratio_axes.set_ylabel("damping ratio ζ")
    ratio_axes.set_title("Open-loop damping of each mode")
    for number, result in enumerate(largest):
        color = "black" if number == 0 else f"C{number}"
        growth_axes.plot(
            result.values,
            result.branches.real.max(axis=1),
            "-" if number else "--",
            color=color,
            linewidth=1.2,
            label=result.name,
        )
        onset = result.onset
        _mark_onset(growth_axes, onset, color, f"{result.name}: onset {onset:.5g}" if onset else "")
    growth_axes.axhline(0.0, color="gray", linewidth=0.8)
    growth_axes.set_ylabel("largest real part [1/s]")
    growth_axes.set_title("Stability, open and closed loop")
    for axes in (ratio_axes, growth_axes):
        if nominal is not None:
            axes.axvline(
                nominal, color="gray", linestyle="--", label=f"design spin rate {nominal:.4g}"
            )
        axes.grid(True, alpha=0.3)
    growth_axes.set_xlabel("spin rate Ω [rad/s]")
    place_legends([ratio_axes, growth_axes], fontsize="x-small")
    return figure
