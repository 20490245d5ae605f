"""Figures like the paper's: time responses (Figs. 3-4) and phase planes (Fig. 5).

Each function returns a `matplotlib.figure.Figure` built without pyplot,
so it works in scripts, notebooks and headless runs alike; the data of
every line are the arrays of the `SimulationResult` it was given.

`place_legend` puts every legend of these figures and of `.plots` where it
hides no data: in the corner of the axes that holds the fewest plotted
points, or outside the axes (right of them) when the legend is long or
every corner is busy.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.legend import Legend

from ..drawing import ShownFigure
from ..errors import ArgumentError, ArgumentTypeError
from ..types import FloatArray

if TYPE_CHECKING:
    from ..plant import Actuators, GyroscopicSystem
    from ..simulation import SimulationResult

__all__ = [
    "draw_deadband",
    "observer_figure",
    "phase_plane_figure",
    "place_legend",
    "place_legends",
    "response_figure",
    "signal_label",
]

_STYLES = {"uncontrolled": "--"}


_MODAL = re.compile(r"^(xi|eta)(\d+)$")


def signal_label(
    name: str, system: GyroscopicSystem | None = None, actuators: Actuators | None = None
) -> str:
    """Axis label with its unit for a signal name.

    Modal coordinates ``xi<r>, eta<r>`` are in the energy norm (shown as
    ``[energy norm]``); a coordinate or its velocity ``<q>_dot`` takes the
    plant's unit for it (`GyroscopicSystem.units`, per second for a
    velocity), ``[model units]`` where the plant gives none; an actuator's
    force (a name of `actuators`) takes `Actuators.unit_of`, ``[force
    units]`` where it is unknown.

    Parameters
    ----------
    name : str
        A signal name (``q2_dot``, ``eta3``, an actuator's name).
    system : GyroscopicSystem, optional
        The plant whose units the coordinates take.
    actuators : Actuators, optional
        The actuators whose names are forces.

    Returns
    -------
    str
        ``"<name> [<unit>]"`` (``"dq2/dt [rad/s]"`` for a velocity).
    """
    if actuators is not None and name in actuators.names:
        return f"{name} [{actuators.unit_of(name) or 'force units'}]"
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


def draw_deadband(axes: Axes, deadband: float, reach: float, style: str) -> None:
    """The deadband edges ``eta = +-d`` as horizontal lines, unless they lie
    far outside the data (``reach``: the largest ``|eta|`` plotted), where
    drawing them would squash the trajectories (the legend says so).

    Parameters
    ----------
    axes : matplotlib.axes.Axes
        A phase plane (``eta`` vertical).
    deadband : float
        The deadband ``d``.
    reach : float
        The largest ``|eta|`` plotted.
    style : str
        The edges' line style (``"--"``, ``":"``).
    """
    if deadband <= 10.0 * max(reach, np.finfo(float).tiny):
        for edge in (deadband, -deadband):
            axes.axhline(edge, color="gray", linestyle=style, linewidth=1.0)
        axes.plot([], [], color="gray", linestyle=style, label=f"deadband ±{deadband:.4g}")
    else:
        axes.plot(
            [], [], color="gray", linestyle=style, label=f"deadband ±{deadband:.4g} (off the plot)"
        )


#: A corner of the axes, as matplotlib's ``loc`` names it.
Corner = Literal["upper right", "upper left", "lower left", "lower right"]

#: The corners `place_legend` tries, in order of preference on a tie.
CORNERS: tuple[Corner, ...] = ("upper right", "upper left", "lower left", "lower right")

#: A legend with more entries than this goes outside the axes.
MAX_INSIDE_ENTRIES = 5

#: A corner holding more than this share of the plotted points is not free.
FREE_SHARE = 0.01

#: Spacing [axes fraction] at which drawn lines are sampled for `plotted_points`.
_SPACING = 0.005


def _drawn(value: object) -> bool:
    return value not in (None, "None", "none", "", " ")


def _inside(points: FloatArray) -> FloatArray:
    keep = np.isfinite(points).all(axis=1) & (points >= 0).all(axis=1) & (points <= 1).all(axis=1)
    return points[keep]


def plotted_points(axes: Axes) -> tuple[FloatArray, FloatArray]:
    """The plotted points of `axes` in axes coordinates, inside the axes:
    ``(line points, marker points)``, two arrays (N, 2).

    Line points: the vertices of every drawn line, and the data lines
    (more than two vertices) also sampled along their length every 0.5 %
    of the axes, so that a stretch with few vertices (a coarse locus
    branch) counts for the ink it puts down; helper lines of two vertices
    (``axhline``, ``axvline``) count their two ends only: a legend may
    cover part of them. Marker points: the vertices of lines drawn with a
    marker and the offsets of collections (scatter). The axes must have
    been drawn (`Figure.draw_without_rendering`) for the limits and the
    layout to be final.

    Parameters
    ----------
    axes : matplotlib.axes.Axes
        Drawn axes.

    Returns
    -------
    lines : ndarray, shape (N, 2)
        The line points.
    markers : ndarray, shape (M, 2)
        The marker points.
    """
    to_axes = axes.transAxes.inverted()
    lines: list[FloatArray] = [np.empty((0, 2))]
    markers: list[FloatArray] = [np.empty((0, 2))]
    for line in axes.get_lines():
        if not line.get_visible():
            continue
        x: FloatArray = np.ma.filled(np.ma.asarray(line.get_xdata(), dtype=float), np.nan)
        y: FloatArray = np.ma.filled(np.ma.asarray(line.get_ydata(), dtype=float), np.nan)
        if not len(x):
            continue
        with np.errstate(all="ignore"):
            points = to_axes.transform(line.get_transform().transform(np.column_stack([x, y])))
        points = points[np.isfinite(points).all(axis=1)]
        if _drawn(line.get_marker()):
            markers.append(points)
        if not _drawn(line.get_linestyle()):
            continue
        lines.append(points)
        if len(points) <= 2:
            continue
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
        if arc[-1] > 0:
            samples = np.linspace(0.0, arc[-1], int(np.ceil(arc[-1] / _SPACING)) + 1)
            lines.append(
                np.column_stack(
                    [np.interp(samples, arc, points[:, 0]), np.interp(samples, arc, points[:, 1])]
                )
            )
    for collection in axes.collections:
        offsets: FloatArray = np.ma.filled(
            np.ma.asarray(collection.get_offsets(), dtype=float), np.nan
        )
        if collection.get_visible() and len(offsets):
            with np.errstate(all="ignore"):
                markers.append(
                    to_axes.transform(collection.get_offset_transform().transform(offsets))
                )
    return _inside(np.vstack(lines)), _inside(np.vstack(markers))


def _corner_box(corner: Corner, width: float, height: float) -> tuple[float, float, float, float]:
    """``(x0, y0, x1, y1)`` of a `width` x `height` box in `corner` (axes fraction)."""
    x0, x1 = (1.0 - width, 1.0) if corner.endswith("right") else (0.0, width)
    y0, y1 = (1.0 - height, 1.0) if corner.startswith("upper") else (0.0, height)
    return x0, y0, x1, y1


def _count(points: FloatArray, box: tuple[float, float, float, float]) -> int:
    x0, y0, x1, y1 = box
    x, y = points[:, 0], points[:, 1]
    return int(((x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)).sum())


def corner_counts(
    axes: Axes, legend: Legend, renderer: Any = None
) -> tuple[dict[Corner, tuple[int, int]], int]:
    """What a box the size of `legend` (with its padding from the axes'
    edge) would cover in each of the four corners: ``({corner: (markers,
    line points)}, line points in all)`` of `plotted_points`. A legend
    wider or taller than 60 % of the axes fits no corner: it covers all.
    The figure must have been drawn.

    Parameters
    ----------
    axes : matplotlib.axes.Axes
        Drawn axes.
    legend : matplotlib.legend.Legend
        Its legend, whose size is measured.
    renderer : matplotlib renderer, optional
        The one drawing the figure (default: the figure's canvas's).

    Returns
    -------
    counts : dict
        Corner of `CORNERS` to ``(markers, line points)`` covered there.
    total : int
        The line points in all.
    """
    box, frame = legend.get_window_extent(renderer), axes.bbox
    pad = legend.borderaxespad * legend.prop.get_size_in_points() * axes.figure.dpi / 72.0
    width = (box.width + 2 * pad) / frame.width
    height = (box.height + 2 * pad) / frame.height
    lines, markers = plotted_points(axes)
    if width > 0.6 or height > 0.6:
        return dict.fromkeys(CORNERS, (len(markers), len(lines))), len(lines)
    counts: dict[Corner, tuple[int, int]] = {}
    for corner in CORNERS:
        corner_box = _corner_box(corner, width, height)
        counts[corner] = (_count(markers, corner_box), _count(lines, corner_box))
    return counts, len(lines)


def _axes_of_one_figure(axes_list: Axes | Iterable[Axes]) -> list[Axes]:
    """`axes_list` as a list, checked to hold matplotlib axes of one figure."""
    if isinstance(axes_list, Axes):
        axes_list = [axes_list]
    try:
        listed = list(axes_list)
    except TypeError:
        raise ArgumentTypeError(
            f"axes_list must be a sequence of matplotlib Axes; got {type(axes_list).__name__}"
        ) from None
    for index, axes in enumerate(listed):
        if not isinstance(axes, Axes):
            raise ArgumentTypeError(
                f"axes_list[{index}] must be a matplotlib Axes; got {type(axes).__name__}"
            )
    figures = {id(axes.figure) for axes in listed}
    if len(figures) > 1:
        raise ArgumentError(
            f"axes_list must hold axes of one figure (one draw measures them all); "
            f"got axes of {len(figures)} figures"
        )
    return listed


def place_legend(
    axes: Axes, *, fontsize: str | float = "small", outside: bool | None = None, **kwargs: Any
) -> Legend | None:
    """The legend of `axes` where it hides no data; returns the legend.

    Inside the axes, in the corner covering the fewest markers, then the
    fewest line points (`corner_counts`, ties in the order of `CORNERS`),
    as long as that corner holds no marker and at most `FREE_SHARE` of the
    line points; otherwise, or with more than `MAX_INSIDE_ENTRIES` entries,
    or if `outside` is true, outside the axes on their right
    (``loc="upper left", bbox_to_anchor=(1.02, 1)``; the figure's
    constrained layout leaves room for it). Call it after
    everything is plotted in the figure: the corner is chosen when the
    figure is first drawn (`place_legends`), with no drawing of its own.
    No legend (None) if nothing has a label.

    Parameters
    ----------
    axes : matplotlib.axes.Axes
        Axes with everything plotted.
    fontsize : str or float
        The legend's font size (``"small"``, ``"x-small"``, points).
    outside : bool, optional
        True: outside the axes; False: in a free corner if there is one
        (else outside), however many entries; None (default): as False, but
        outside with more than `MAX_INSIDE_ENTRIES` entries.
    **kwargs
        Given to `matplotlib.axes.Axes.legend` (``markerscale``, ...).

    Returns
    -------
    matplotlib.legend.Legend or None
        None if nothing has a label.

    Raises
    ------
    ArgumentTypeError
        If `axes` is not a matplotlib ``Axes``.
    """
    if not isinstance(axes, Axes):
        raise ArgumentTypeError(f"axes must be a matplotlib Axes; got {type(axes).__name__}")
    return place_legends([axes], fontsize=fontsize, outside=outside, **kwargs)[0]


def place_legends(
    axes_list: Axes | Iterable[Axes],
    *,
    fontsize: str | float = "small",
    outside: bool | None = None,
    **kwargs: Any,
) -> list[Legend | None]:
    """`place_legend` for each of `axes_list` (axes of one figure); returns
    the legends (None where nothing has a label).

    No drawing here: each legend starts in its axes' upper right corner, and
    the figure's first draw (a ``savefig``, a notebook's display), once its
    layout is done, moves each to the corner it hides least, or outside on
    the right, where the layout is then run again to leave room for it.
    The figure is drawn once, as any figure is; the legends are the
    objects returned, moved in place.

    Parameters
    ----------
    axes_list : sequence of matplotlib.axes.Axes
        Axes of one figure (or one ``Axes``), everything plotted.
    fontsize : str or float
        The legends' font size.
    outside : bool, optional
        As in `place_legend`, for every legend.
    **kwargs
        Given to every `matplotlib.axes.Axes.legend` call.

    Returns
    -------
    list of matplotlib.legend.Legend or None
        One per axes, in order; None where nothing has a label.

    Raises
    ------
    ArgumentTypeError
        If an item is not a matplotlib ``Axes``.
    ArgumentError
        If the axes belong to different figures (their legends are placed
        in one figure's draw).
    """
    axes_list = _axes_of_one_figure(axes_list)
    legends: list[Legend | None] = [None] * len(axes_list)
    pending: list[Legend] = []
    for index, axes in enumerate(axes_list):
        handles, labels = axes.get_legend_handles_labels()
        if not handles:
            continue
        legend = axes.legend(handles, labels, loc="upper right", fontsize=fontsize, **kwargs)
        legends[index] = legend
        if outside or (outside is None and len(handles) > MAX_INSIDE_ENTRIES):
            _put_outside(legend)
        else:
            pending.append(legend)
    if pending:
        figure = axes_list[0].figure
        assert isinstance(figure, Figure), "axes of a subfigure"  # placed in the figure's draw
        figure.add_artist(_LegendCorners(pending))
    return legends


def _put_outside(legend: Legend) -> None:
    """Move `legend` outside its axes, on the right, top-aligned."""
    legend.set_loc("upper left")
    legend.set_bbox_to_anchor((1.02, 1.0), transform=legend.axes.transAxes)
    legend.borderaxespad = 0.0


class _LegendCorners(Artist):
    """Draws nothing; drawn first in its figure's draw, after the layout, it
    moves each pending legend to its corner or outside (once)."""

    #: `workbench.drawing.lay_out` calls it after the layout.
    finishes_layout = True

    def __init__(self, legends: list[Legend]) -> None:
        super().__init__()
        self.legends = legends
        self.set_zorder(-1e9)  # before the axes, whose legends it moves

    def draw(self, renderer: Any) -> None:
        if not self.legends:
            return
        moved = False
        for legend in self.legends:
            counts, total = corner_counts(legend.axes, legend, renderer)
            corner = min(CORNERS, key=lambda name: (*counts[name], CORNERS.index(name)))
            markers, points = counts[corner]
            if markers == 0 and points <= FREE_SHARE * max(total, 1):
                legend.set_loc(corner)
            else:
                _put_outside(legend)
                moved = True
        self.legends = []
        figure = self.figure
        if moved and isinstance(figure, Figure):  # room for the legends now outside
            engine = figure.get_layout_engine()
            if engine is not None:
                engine.execute(figure)


def _system_of(
    results: SimulationResult | Iterable[SimulationResult],
) -> GyroscopicSystem | None:
    """The plant of the first result (for the units of the labels)."""
    listed = [results] if hasattr(results, "loop") else list(results)
    return listed[0].loop.modes.system if listed else None


def _actuators_of(results: SimulationResult | Iterable[SimulationResult]) -> Actuators | None:
    """The `Actuators` of the first result's law, if it acts through some."""
    listed = [results] if hasattr(results, "loop") else list(results)
    return getattr(listed[0].loop.law, "actuators", None) if listed else None


def response_figure(
    results: Sequence[SimulationResult], signal: str, *, title: str | None = None
) -> Figure:
    """Time response of one signal for several results, Figs. 3-4 and 6.

    Parameters
    ----------
    results : sequence of SimulationResult
        Plotted in order; the uncontrolled one dashed, the others solid.
    signal : str
        A signal name (``q2_dot``, ``q1``, ``eta3``, ...).
    title : str, optional
        The axes' title (default: the signal and the laws).

    Returns
    -------
    matplotlib.figure.Figure
    """
    figure = ShownFigure(figsize=(7.0, 3.6), layout="constrained")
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
    axes.set_ylabel(signal_label(signal, _system_of(results), _actuators_of(results)))
    laws = " and ".join(dict.fromkeys(result.law for result in results))
    axes.set_title(title or f"{signal_label(signal).split(' [')[0]}: {laws}")
    axes.grid(True, alpha=0.3)
    place_legend(axes, fontsize="medium")
    return figure


def observer_figure(result: SimulationResult, signal: str, *, title: str | None = None) -> Figure:
    """A plant signal and its observer estimate, Fig. 6a-b.

    The plant solid, the observer's estimate (``<signal>_hat``) dashed.

    Parameters
    ----------
    result : SimulationResult
        Of a loop through an observer.
    signal : str
        A plant signal estimated by the observer (``q1``, ``q2_dot``).
    title : str, optional
        The axes' title (default: the signal and the law).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ArgumentError
        If `result` has no observer estimate.
    """
    if result.estimate is None:
        raise ArgumentError(
            "the result has no observer estimate (simulate a loop with an observer)"
        )
    figure = ShownFigure(figsize=(7.0, 3.6), layout="constrained")
    axes = figure.subplots()
    axes.plot(result.time, result.signal(signal), "-", linewidth=1.2, label="plant")
    axes.plot(result.time, result.signal(f"{signal}_hat"), "--", linewidth=1.2, label="observer")
    axes.set_xlabel("time [s]")
    axes.set_ylabel(signal_label(signal, result.loop.modes.system))
    axes.set_title(
        title or f"{signal_label(signal).split(' [')[0]}: {result.law} through the observer"
    )
    axes.grid(True, alpha=0.3)
    place_legend(axes, fontsize="medium")
    return figure


def phase_plane_figure(result: SimulationResult, mode: int, *, title: str | None = None) -> Figure:
    """Phase plane ``eta_r`` against ``xi_r`` (Fig. 5) with the deadband.

    The deadband edges ``eta = +-d_r`` are dashed, the relay switchings
    marked (``on`` as triangles, ``off`` as circles) and the Filippov
    slides drawn thick along the edge.

    Parameters
    ----------
    result : SimulationResult
        The run; a relay law's switchings and slides are marked.
    mode : int
        Mode number r, from 1.
    title : str, optional
        The axes' title (default: the mode).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ArgumentError
        If `mode` is not a mode of the run.
    """
    n = result.w.shape[0] // 2
    if not 1 <= mode <= n:
        raise ArgumentError(f"mode must be between 1 and {n}; got {mode}")
    xi, eta = result.w[2 * mode - 2], result.w[2 * mode - 1]
    figure = ShownFigure(figsize=(5.6, 5.0), layout="constrained")
    axes = figure.subplots()
    axes.plot(xi, eta, "-", linewidth=1.0, label=f"trajectory ({result.law})")
    axes.plot(xi[:1], eta[:1], "ks", label="start")
    law = result.loop.law
    structure = None if law is None else law.on_off(n)
    if structure is not None:
        draw_deadband(axes, float(structure.deadbands[mode - 1]), float(np.abs(eta).max()), "--")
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
    place_legend(axes)
    return figure
