"""Figures like the paper's: time responses (Figs. 3-4) and phase planes (Fig. 5).

Each function returns a `matplotlib.figure.Figure` built without pyplot,
so it works in scripts, notebooks and headless runs alike; the data of
every line are the arrays of the `SimulationResult` it was given.
"""

import re

import numpy as np
from matplotlib.figure import Figure

from ..errors import ArgumentError

__all__ = [
    "draw_deadband",
    "observer_figure",
    "phase_plane_figure",
    "response_figure",
    "signal_label",
]

_STYLES = {"uncontrolled": "--"}


_MODAL = re.compile(r"^(xi|eta)(\d+)$")


def signal_label(name, system=None):
    """Axis label with its unit for a signal name.

    Modal coordinates ``xi<r>, eta<r>`` are in the energy norm (shown as
    ``[energy norm]``); a coordinate or its velocity ``<q>_dot`` takes the
    plant's unit for it (`GyroscopicSystem.units`, per second for a
    velocity), ``[model units]`` where the plant gives none.
    """
    modal = _MODAL.match(name)
    if modal:
        greek = "ξ" if modal.group(1) == "xi" else "η"
        return f"{greek}{modal.group(2)} [energy norm]"
    rate = name.endswith("_dot")
    base = name[:-4] if rate else name
    unit = None if system is None else system.unit_of(name)
    if unit is None:
        unit = "model units/s" if rate else "model units"
    return f"{'d' + base + '/dt' if rate else base} [{unit}]"


def draw_deadband(axes, deadband, reach, style):
    """The deadband edges ``eta = +-d`` as horizontal lines, unless they lie
    far outside the data (``reach``: the largest ``|eta|`` plotted), where
    drawing them would squash the trajectories (the legend says so)."""
    if deadband <= 10.0 * max(reach, np.finfo(float).tiny):
        for edge in (deadband, -deadband):
            axes.axhline(edge, color="gray", linestyle=style, linewidth=1.0)
        axes.plot([], [], color="gray", linestyle=style, label=f"deadband ±{deadband:.3g}")
    else:
        axes.plot(
            [], [], color="gray", linestyle=style, label=f"deadband ±{deadband:.3g} (off the plot)"
        )


def _system_of(results):
    """The plant of the first result (for the units of the labels)."""
    results = [results] if hasattr(results, "loop") else list(results)
    return results[0].loop.modes.system if results else None


def response_figure(results, signal, *, title=None):
    """Time response of one signal for several results, Figs. 3-4 and 6.

    Parameters
    ----------
    results : sequence of SimulationResult
        Plotted in order; the uncontrolled one dashed, the others solid.
    signal : str
        A signal name (``q2_dot``, ``q1``, ``eta3``, ...).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    figure = Figure(figsize=(7.0, 3.6), layout="constrained")
    axes = figure.subplots()
    for result in results:
        axes.plot(
            result.time,
            result.signal(signal),
            _STYLES.get(result.law, "-"),
            label=f"{result.law} ({result.method})",
            linewidth=1.2,
        )
    axes.set_xlabel("time [s]")
    axes.set_ylabel(signal_label(signal, _system_of(results)))
    laws = " and ".join(dict.fromkeys(result.law for result in results))
    axes.set_title(title or f"{signal_label(signal).split(' [')[0]}: {laws}")
    axes.grid(True, alpha=0.3)
    axes.legend(loc="upper right")
    return figure


def observer_figure(result, signal, *, title=None):
    """A plant signal and its observer estimate, Fig. 6a-b.

    The plant solid, the observer's estimate (``<signal>_hat``) dashed.

    Parameters
    ----------
    result : SimulationResult
        Of a loop through an observer.
    signal : str
    """
    if result.estimate is None:
        raise ArgumentError(
            "the result has no observer estimate (simulate a loop with an observer)"
        )
    figure = Figure(figsize=(7.0, 3.6), layout="constrained")
    axes = figure.subplots()
    axes.plot(result.time, result.signal(signal), "-", linewidth=1.2, label="plant")
    axes.plot(result.time, result.signal(f"{signal}_hat"), "--", linewidth=1.2, label="observer")
    axes.set_xlabel("time [s]")
    axes.set_ylabel(signal_label(signal, result.loop.modes.system))
    axes.set_title(
        title or f"{signal_label(signal).split(' [')[0]}: {result.law} through the observer"
    )
    axes.grid(True, alpha=0.3)
    axes.legend(loc="upper right")
    return figure


def phase_plane_figure(result, mode, *, title=None):
    """Phase plane ``eta_r`` against ``xi_r`` (Fig. 5) with the deadband.

    The deadband edges ``eta = +-d_r`` are dashed, the relay switchings
    marked (``on`` as triangles, ``off`` as circles) and the Filippov
    slides drawn thick along the edge.

    Parameters
    ----------
    result : SimulationResult
    mode : int
        Mode number r, from 1.

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = result.w.shape[0] // 2
    if not 1 <= mode <= n:
        raise ArgumentError(f"mode must be between 1 and {n}; got {mode}")
    xi, eta = result.w[2 * mode - 2], result.w[2 * mode - 1]
    figure = Figure(figsize=(5.6, 5.0), layout="constrained")
    axes = figure.subplots()
    axes.plot(xi, eta, "-", linewidth=1.0, label=f"trajectory ({result.law})")
    axes.plot(xi[:1], eta[:1], "ks", label="start")
    law = result.loop.law
    if hasattr(law, "deadbands_for"):
        draw_deadband(axes, float(law.deadbands_for(n)[mode - 1]), float(np.abs(eta).max()), "--")
    events = result.events[result.events["mode"] == mode]
    for kind, marker in (("on", "^"), ("off", "o")):
        chosen = events[events["event"] == kind]
        if len(chosen):
            at = np.interp(chosen["time"], result.time, xi)
            axes.plot(at, chosen["eta"], marker, linestyle="none", label=f"switch {kind}")
    slides = result.sliding[result.sliding["mode"] == mode]
    for number, (_, slide) in enumerate(slides.iterrows()):
        inside = (result.time >= slide["start"]) & (result.time <= slide["stop"])
        axes.plot(
            xi[inside],
            eta[inside],
            color="C3",
            linewidth=3.0,
            label="sliding" if number == 0 else None,
        )
    axes.set_xlabel(f"ξ{mode} [energy norm]")
    axes.set_ylabel(f"η{mode} [energy norm]")
    axes.set_title(title or f"Phase plane of mode {mode}: ξ{mode}-η{mode}")
    axes.grid(True, alpha=0.3)
    axes.legend(loc="best", fontsize="small")
    return figure
