"""Plots of the comparison's analyses: responses side by side, phase planes,
Bode plots, parameter loci and the Campbell diagram.

Compute, then plot: each function takes a result object (`Comparison`,
`FrequencyResult`, `LocusResult`) and returns a `matplotlib.figure.Figure`
built without pyplot. Every axis is labelled with its unit, every figure
has a legend.
"""

import numpy as np
from matplotlib.figure import Figure

from .figures import draw_deadband, signal_label

__all__ = [
    "bode_figure",
    "campbell_figure",
    "comparison_phase_plane_figure",
    "comparison_response_figure",
    "locus_figure",
]


def _style(through_observer):
    return "--" if through_observer else "-"


def comparison_response_figure(comparison, signal):
    """One signal of every design, modal designs left, coupled right, shared axes.

    Parameters
    ----------
    comparison : Comparison
    signal : str
        A state name (``q1``, ``q2_dot``, ...), an actuator name, or a modal
        coordinate (``xi1``, ``eta3``, ...).
    """
    figure = Figure(figsize=(10.0, 3.8), layout="constrained")
    left, right = figure.subplots(1, 2, sharex=True, sharey=True)
    any_design = next(iter(comparison.designs.values()))
    state_names = list(any_design.system.state_names)
    actuator_names = list(any_design.actuators.names)
    for name, response in comparison.responses.items():
        if signal in state_names:
            values = response.x[state_names.index(signal)]
        elif signal in actuator_names:
            values = response.forces[actuator_names.index(signal)]
        else:
            kind, index = ("xi", 0) if signal.startswith("xi") else ("eta", 1)
            values = response.w[2 * (int(signal[len(kind) :]) - 1) + index]
        item = comparison.designs[name]
        axes = left if item.kind == "modal" else right
        axes.plot(response.time, values, _style(item.uses_observer), linewidth=1.0, label=name)
    label = (
        signal_label(signal, any_design.system)
        if signal not in actuator_names
        else f"{signal} [force units]"
    )
    for axes, title in ((left, "modal designs"), (right, "coupled designs")):
        axes.set_xlabel("time [s]")
        axes.set_title(title)
        axes.grid(True, alpha=0.3)
        axes.legend(loc="upper right", fontsize="small")
    left.set_ylabel(label)
    return figure


def comparison_phase_plane_figure(comparison, mode, deadband=None):
    """Phase plane ``(xi_r, eta_r)`` of every design, with the deadband and
    the relay switching points."""
    figure = Figure(figsize=(6.4, 5.4), layout="constrained")
    axes = figure.subplots()
    for number, (name, response) in enumerate(comparison.responses.items()):
        xi, eta = response.w[2 * mode - 2], response.w[2 * mode - 1]
        axes.plot(
            xi,
            eta,
            _style(comparison.designs[name].uses_observer),
            linewidth=0.9,
            color=f"C{number}",
            label=name,
        )
        points = response.switch_points
        if points is not None and len(points):
            chosen = points[points["mode"] == mode]
            axes.plot(
                chosen["xi"],
                chosen["eta"],
                ".",
                color=f"C{number}",
                markersize=4,
                label=f"{name}: switches ({len(chosen)})",
            )
    first = next(iter(comparison.responses.values()))
    axes.plot(first.w[2 * mode - 2, :1], first.w[2 * mode - 1, :1], "ks", label="start")
    if deadband is not None:
        reach = max(
            float(np.abs(response.w[2 * mode - 1]).max())
            for response in comparison.responses.values()
        )
        draw_deadband(axes, deadband, reach, ":")
    axes.set_xlabel(f"ξ{mode} [energy norm]")
    axes.set_ylabel(f"η{mode} [energy norm]")
    axes.set_title(f"Phase plane of mode {mode}")
    axes.grid(True, alpha=0.3)
    axes.legend(loc="best", fontsize="x-small")
    return figure


def bode_figure(result, source, target):
    """Magnitude and phase from `source` to `target` for every system in
    `result`, the modal frequencies dotted."""
    figure = Figure(figsize=(7.5, 5.6), layout="constrained")
    magnitude_axes, phase_axes = figure.subplots(2, 1, sharex=True)
    for (name, s, t), values in result.responses.items():
        if (s, t) != (source, target):
            continue
        style = "k-" if name == "open loop" else _style(name in result.through_observer)
        magnitude_axes.loglog(result.omega, np.abs(values), style, linewidth=1.0, label=name)
        phase_axes.semilogx(
            result.omega, np.degrees(np.unwrap(np.angle(values))), style, linewidth=1.0, label=name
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
    unit = result.units.get(target) or (
        "model units/s" if target.endswith("_dot") else "model units"
    )
    magnitude_axes.set_ylabel(f"|{target} / {source}| [{unit} per force unit]")
    phase_axes.set_ylabel("phase [deg]")
    phase_axes.set_xlabel("ω [rad/s]")
    magnitude_axes.set_title(f"Frequency response {source} → {target}")
    for axes in (magnitude_axes, phase_axes):
        axes.grid(True, which="both", alpha=0.3)
    magnitude_axes.legend(loc="lower left", fontsize="x-small")
    return figure


def locus_figure(results, title=None):
    """Branches of one or more `LocusResult` in the complex plane: start ×, end ○."""
    results = [results] if hasattr(results, "branches") else list(results)
    figure = Figure(figsize=(7.0, 5.4), layout="constrained")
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
            label=f"{result.name}: {result.parameter} = {result.values[0]:g}",
        )
        axes.plot(
            result.branches[-1].real,
            result.branches[-1].imag,
            "o",
            color=color,
            markerfacecolor="none",
            label=f"{result.name}: {result.parameter} = {result.values[-1]:g}",
        )
    axes.axvline(0.0, color="gray", linewidth=0.8)
    axes.set_xlabel("real part [1/s]")
    axes.set_ylabel("imaginary part [rad/s]")
    axes.set_title(title or f"Locus over {results[0].parameter}")
    axes.grid(True, alpha=0.3)
    axes.legend(loc="best", fontsize="x-small")
    return figure


def campbell_figure(result, nominal=None):
    """The Campbell diagram: natural frequencies (positive imaginary parts)
    against the spin rate, from an open-loop `spin_rate_locus`."""
    figure = Figure(figsize=(7.0, 4.6), layout="constrained")
    axes = figure.subplots()
    imaginary = result.branches.imag
    upper = [column for column in range(imaginary.shape[1]) if imaginary[:, column].mean() > 0]
    for number, column in enumerate(upper):
        axes.plot(
            result.values,
            imaginary[:, column],
            "-",
            linewidth=1.0,
            label="natural frequencies" if number == 0 else None,
        )
    if nominal is not None:
        axes.axvline(nominal, color="gray", linestyle="--", label=f"design spin rate {nominal:.4g}")
    axes.set_xlabel("spin rate Ω [rad/s]")
    axes.set_ylabel("ω [rad/s]")
    axes.set_title("Campbell diagram of the open loop")
    axes.grid(True, alpha=0.3)
    axes.legend(loc="best", fontsize="small")
    return figure
