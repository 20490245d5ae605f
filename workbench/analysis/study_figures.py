"""Figures of a design study, from its results table (`Study.results`).

A study's metric names are ``<series>.<quantity>`` (``lqr.settling_time``,
``simulation.fuel``, ``frequency.3``): `metric_groups` gathers them by
quantity, one series per design. `parameter_figure` draws one quantity
against each varied parameter (every case a point, the medians joined),
`pareto_figure` two quantities against each other with each series'
Pareto front (both minimized), and
`histogram_figure` a Monte Carlo's outcomes per series, each panel titled
with the share of cases without a value (failed, or not settled).
"""

import math
from collections.abc import Iterable, Mapping, Sequence

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.legend import Legend
from matplotlib.ticker import FixedLocator, FuncFormatter, NullFormatter

from ..drawing import ShownFigure
from ..types import ArrayLike, FloatArray, IntArray
from .figures import place_legend

__all__ = [
    "histogram_figure",
    "metric_groups",
    "numeric_metrics",
    "pareto_figure",
    "pareto_front",
    "parameter_figure",
]

#: Most panels in a row of small multiples.
COLUMNS = 3


def numeric_metrics(results: pd.DataFrame) -> list[str]:
    """The metric columns of `results` that hold numbers (``metric.`` dropped).

    Parameters
    ----------
    results : pandas.DataFrame
        `Study.results`.

    Returns
    -------
    list of str
        The metric names, in the order of the columns.
    """
    names = []
    for column in results.columns:
        if column.startswith("metric."):
            values = pd.to_numeric(results[column], errors="coerce")
            if values.notna().any() or results[column].isna().all():
                if not (values.isna() & results[column].notna()).any():
                    names.append(column.removeprefix("metric."))
    return names


def _split(name: str) -> tuple[str, str]:
    series, _, quantity = name.rpartition(".")
    if series == "frequency":  # frequency.<r>: one quantity, a series per mode
        return "frequency", f"mode {quantity}"
    return quantity, series or quantity


def metric_groups(names: Iterable[str]) -> dict[str, dict[str, str]]:
    """``{quantity: {series: metric name}}`` in first-seen order.

    Parameters
    ----------
    names : iterable of str
        Metric names ``<series>.<quantity>`` (`numeric_metrics`).

    Returns
    -------
    dict
        Quantity to ``{series: metric name}``.
    """
    groups: dict[str, dict[str, str]] = {}
    for name in names:
        quantity, series = _split(name)
        groups.setdefault(quantity, {})[series] = name
    return groups


def _values(results: pd.DataFrame, name: str) -> FloatArray:
    return pd.to_numeric(results[f"metric.{name}"], errors="coerce").to_numpy(dtype=float)


def _grid(count: int) -> tuple[int, int]:
    columns = min(COLUMNS, count)
    return math.ceil(count / columns), columns


def parameter_figure(
    results: pd.DataFrame,
    quantity: str,
    series: Mapping[str, str],
    parameters: Sequence[tuple[str, bool, bool]],
) -> Figure:
    """`quantity` of each series against each varied parameter.

    Parameters
    ----------
    results : pandas.DataFrame
        `Study.results` (done cases carry the metrics).
    quantity : str
        The quantity drawn (a key of `metric_groups`).
    series : dict
        Series name to metric name (`metric_groups`).
    parameters : sequence of (key, is_random, log)
        The varied parameters; a grid or list parameter's points are
        joined by the median of the cases at each value; `log` draws the
        parameter's axis on a log scale.

    Returns
    -------
    matplotlib.figure.Figure
    """
    rows, columns = _grid(len(parameters))
    figure = ShownFigure(figsize=(3.3 * columns + 1.6, 2.7 * rows + 0.4), layout="constrained")
    axes_grid = np.atleast_1d(figure.subplots(rows, columns, squeeze=False)).ravel()
    for axes, (key, is_random, log) in zip(axes_grid, parameters, strict=False):
        x_all = pd.to_numeric(results[key], errors="coerce").to_numpy(dtype=float)
        for number, (label, name) in enumerate(series.items()):
            y = _values(results, name)
            color = f"C{number % 10}"
            keep = np.isfinite(x_all) & np.isfinite(y)
            axes.plot(
                x_all[keep],
                y[keep],
                ".",
                color=color,
                alpha=0.35 if is_random else 0.8,
                markersize=3 if is_random else 5,
                label=label,
            )
            if keep.any():
                x_line, y_line = _medians(x_all[keep], y[keep], is_random, log)
                axes.plot(x_line, y_line, "-", color=color, linewidth=1.4)
        if log:
            _log_x(axes, x_all)
        _scale_y(axes, [_values(results, name) for name in series.values()])
        axes.set_xlabel(key, fontsize="small")
        axes.set_ylabel(quantity.replace("_", " "), fontsize="small")
        axes.tick_params(labelsize="small")
        axes.grid(True, alpha=0.3)
    for axes in axes_grid[len(parameters) :]:
        axes.set_visible(False)
    figure.suptitle(
        f"{quantity.replace('_', ' ')} against the varied parameters", fontsize="medium"
    )
    if len(series) > 1:
        _legend(axes_grid[min(len(parameters), columns) - 1])
    return figure


#: Bins of a random parameter's median line.
BINS = 10


def _medians(
    x: FloatArray, y: FloatArray, is_random: bool, log: bool
) -> tuple[FloatArray, FloatArray]:
    """The median of `y` at each value of `x` (grid, list), or in `BINS` bins
    of equal width (on a log scale if `log`) of a random `x`, at the bins' median `x`."""
    frame = pd.DataFrame({"x": x, "y": y})
    if not is_random:
        line = frame.groupby("x")["y"].median()
        return line.index.to_numpy(), line.to_numpy()
    scaled = np.log(x) if log else x
    edges = np.linspace(scaled.min(), scaled.max(), BINS + 1)
    frame["bin"] = np.clip(np.searchsorted(edges, scaled, side="right") - 1, 0, BINS - 1)
    groups = frame.groupby("bin")
    return groups["x"].median().to_numpy(), groups["y"].median().to_numpy()


def _legend(axes: Axes, scale: float = 3.0) -> Legend | None:
    """The legend outside, its markers enlarged `scale` times and opaque (the
    points are small)."""
    legend = place_legend(axes, outside=True, markerscale=scale)
    if legend is not None:
        for handle in legend.legend_handles:
            if handle is not None:
                handle.set_alpha(1.0)
    return legend


def _log_x(axes: Axes, x: FloatArray) -> None:
    """A log x axis labelled at a grid's values (or by decades), no minor labels."""
    axes.set_xscale("log")
    axes.xaxis.set_minor_formatter(NullFormatter())
    values = np.unique(x[np.isfinite(x)])
    if 1 < values.size <= 8:
        # matplotlib's stub asks a Sequence; FixedLocator takes any array (np.asarray)
        axes.xaxis.set_major_locator(FixedLocator(values))  # type: ignore[arg-type]
        axes.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:.2g}"))


def _scale_y(axes: Axes, columns: Iterable[FloatArray]) -> None:
    """A log y axis for positive values spread over more than two decades."""
    values = np.concatenate([column[np.isfinite(column)] for column in columns])
    if values.size and values.min() > 0 and values.max() > 100 * values.min():
        axes.set_yscale("log")


def pareto_front(x: ArrayLike, y: ArrayLike) -> IntArray:
    """Indices of the points of (x, y) no other point beats in both (minimized).

    Parameters
    ----------
    x, y : array_like, shape (N,)
        The two quantities of each point (NaN: left out).

    Returns
    -------
    ndarray of int
        The front's points, by increasing `x`.
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    order = np.lexsort((y, x))
    front, best = [], np.inf
    for index in order:
        if np.isfinite(x[index]) and np.isfinite(y[index]) and y[index] < best:
            front.append(index)
            best = y[index]
    return np.array(front, dtype=int)


def pareto_figure(
    results: pd.DataFrame,
    x_quantity: str,
    y_quantity: str,
    groups: Mapping[str, Mapping[str, str]],
) -> Figure:
    """`y_quantity` against `x_quantity` per series, with each Pareto front.

    Parameters
    ----------
    results : pandas.DataFrame
        `Study.results` (done cases carry the metrics).
    x_quantity, y_quantity : str
        Two quantities of `groups`.
    groups : mapping
        `metric_groups`: the series drawn are those with both quantities.

    Returns
    -------
    matplotlib.figure.Figure
    """
    x_series, y_series = groups[x_quantity], groups[y_quantity]
    names = [name for name in x_series if name in y_series]
    figure = ShownFigure(figsize=(7.2, 4.4), layout="constrained")
    axes = figure.subplots()
    for number, label in enumerate(names):
        x, y = _values(results, x_series[label]), _values(results, y_series[label])
        color = f"C{number % 10}"
        axes.plot(x, y, "o", color=color, alpha=0.45, markersize=4, label=f"{label}: cases")
        front = pareto_front(x, y)
        if front.size:
            axes.step(
                x[front],
                y[front],
                where="post",
                color=color,
                linewidth=1.4,
                label=f"{label}: Pareto front ({front.size})",
            )
    _scale_y(axes, [_values(results, y_series[label]) for label in names])
    axes.set_xlabel(x_quantity.replace("_", " "))
    axes.set_ylabel(y_quantity.replace("_", " "))
    axes.grid(True, alpha=0.3)
    axes.set_title(
        f"{y_quantity.replace('_', ' ')} against {x_quantity.replace('_', ' ')}", fontsize="medium"
    )
    _legend(axes, scale=1.5)
    return figure


def histogram_figure(
    results: pd.DataFrame, quantity: str, series: Mapping[str, str], cases: int
) -> Figure:
    """Histograms of `quantity` per series over the study's `cases`, each
    titled with the share of cases without a value (failed or none).

    Parameters
    ----------
    results : pandas.DataFrame
        `Study.results` (done cases carry the metrics).
    quantity : str
        The quantity drawn (a key of `metric_groups`).
    series : mapping
        Series name to metric name (`metric_groups`).
    cases : int
        The computed cases, the shares' denominator.

    Returns
    -------
    matplotlib.figure.Figure
    """
    rows, columns = _grid(len(series))
    figure = ShownFigure(figsize=(3.3 * columns, 2.5 * rows + 0.4), layout="constrained")
    axes_grid = np.atleast_1d(figure.subplots(rows, columns, squeeze=False)).ravel()
    for number, (axes, (label, name)) in enumerate(zip(axes_grid, series.items(), strict=False)):
        y = _values(results, name)
        finite = y[np.isfinite(y)]
        missing = 1.0 - finite.size / cases if cases else 0.0
        if finite.size:
            axes.hist(
                finite,
                bins=min(40, max(5, int(math.sqrt(finite.size)))),
                color=f"C{number % 10}",
                alpha=0.8,
            )
        else:
            axes.text(0.5, 0.5, "no values", ha="center", va="center", transform=axes.transAxes)
        axes.set_title(f"{label}\n{100 * missing:.1f} % without a value", fontsize="small")
        axes.set_xlabel(quantity.replace("_", " "), fontsize="small")
        axes.set_ylabel("cases", fontsize="small")
        axes.tick_params(labelsize="small")
    for axes in axes_grid[len(series) :]:
        axes.set_visible(False)
    figure.suptitle(
        f"{quantity.replace('_', ' ')} over {cases:,} computed cases", fontsize="medium"
    )
    return figure
