"""Figures of the placement study: the panel map and the score against k.

`panel_map_figure` draws the panel (one small multiple per force
direction), every candidate point coloured by its score alone and the
chosen set ringed; platform torques and candidates given as data (no
location) are listed beside it as bars. `placement_curve_figure` draws the
best score against the number of actuators.
"""

from collections.abc import Mapping, Sequence
from typing import cast

import numpy as np
import pandas as pd
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Colormap, Normalize
from matplotlib.figure import Figure

from ..drawing import ShownFigure
from ..plant.locations import ForceAt, TorqueOn
from ..types import FloatArray
from .figures import place_legend, place_legends
from .placement import CRITERIA, Placement

__all__ = ["panel_map_figure", "placement_curve_figure"]

_MARKERS = {"y": ">", "z": "o", "yz": "D"}


def _direction_label(direction: object) -> str:
    """A force direction (`ForceAt.direction`: a name, or a unit pair) as text."""
    if isinstance(direction, str):
        return {"y": "in plane (y)", "z": "out of plane (z)", "yz": "both (45°)"}[direction]
    pair = cast("tuple[float, float]", direction)  # ForceAt normalizes the others to a pair
    return f"({pair[0]:.2g}, {pair[1]:.2g})"


def panel_map_figure(
    placement: Placement,
    locations: Sequence[ForceAt | TorqueOn | None],
    outline: FloatArray,
) -> Figure:
    """The candidates on the panel, coloured by their single score.

    Parameters
    ----------
    placement : Placement
        Its `single` scores colour the points; its best set is ringed.
    locations : sequence
        Per candidate (in `placement.single`'s order) a `ForceAt`, a
        `TorqueOn` or None.
    outline : ndarray, shape (m, 2)
        The panel's outline in its frame (``CantileverPanel.outline``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    single: pd.Series = placement.single  # set by `search_placement`
    names = list(single.index)
    scores = single.to_numpy()
    forces = {
        name: location
        for name, location in zip(names, locations, strict=True)
        if isinstance(location, ForceAt)
    }
    others = [name for name in names if name not in forces]
    directions: list[object] = []
    for location in forces.values():
        if location.direction not in directions:  # a name, or a normalized (c_y, c_z) tuple
            directions.append(location.direction)
    panels = max(len(directions) + (1 if others else 0), 1)
    heights = [1.0] * len(directions) + ([0.35 + 0.12 * len(others)] if others else [])
    figure = ShownFigure(figsize=(7.6, 0.9 + sum(1.75 * h for h in heights)), layout="constrained")
    axes_list = np.atleast_1d(
        figure.subplots(panels, 1, squeeze=False, height_ratios=heights or None)[:, 0]
    )
    finite = scores[np.isfinite(scores)]
    low = float(finite.min()) if finite.size else 0.0
    high = float(finite.max()) if finite.size else 1.0
    norm = Normalize(vmin=low, vmax=high)
    cmap = colormaps["viridis"]
    goal, meaning = CRITERIA[placement.criterion]
    for axes, direction in zip(axes_list, directions, strict=False):
        members = [name for name, location in forces.items() if location.direction == direction]
        _force_panel(axes, direction, members, forces, placement, outline, cmap, norm)
    if directions:
        axes_list[len(directions) - 1].set_xlabel("x from the root")
    if others:
        _others_panel(axes_list[-1], others, placement, cmap, norm, low, high)
    colorbar = figure.colorbar(
        ScalarMappable(norm=norm, cmap=cmap),
        ax=list(axes_list[: max(len(directions), 1)]),
        shrink=0.9,
    )
    colorbar.set_label(f"{placement.criterion} of the candidate alone ({goal}imize)")
    figure.suptitle(f"Candidate actuators: {meaning}", fontsize="medium")
    return figure


def _force_panel(
    axes: Axes,
    direction: object,
    members: list[str],
    forces: Mapping[str, ForceAt],
    placement: Placement,
    outline: FloatArray,
    cmap: Colormap,
    norm: Normalize,
) -> None:
    """One panel of `panel_map_figure`: the forces `members` along
    `direction` on the outline, coloured by score, the chosen ones ringed."""
    single: pd.Series = placement.single  # set by `search_placement`
    chosen = set(placement.actuators)
    axes.plot(outline[:, 0], outline[:, 1], color="0.3", linewidth=1.0)
    points = np.array([forces[name].point for name in members])
    values = np.array([single[name] for name in members])
    axes.scatter(
        points[:, 0],
        points[:, 1],
        c=values,
        cmap=cmap,
        norm=norm,
        marker=_MARKERS.get(direction, "s") if isinstance(direction, str) else "s",
        s=46,
        edgecolors="0.2",
        linewidths=0.4,
    )
    labelled = False
    for name, point in zip(members, points, strict=True):
        if name in chosen:
            axes.scatter(
                [point[0]],
                [point[1]],
                s=230,
                facecolors="none",
                edgecolors="crimson",
                linewidths=1.6,
                label=None if labelled else f"chosen (k = {placement.count})",
            )
            labelled = True
            axes.annotate(
                name,
                point,
                xytext=(0, 9),
                textcoords="offset points",
                ha="center",
                fontsize="x-small",
                color="crimson",
            )
    axes.set_title(f"forces {_direction_label(direction)}", fontsize="small")
    (x0, y0), (x1, y1) = outline.min(axis=0), outline.max(axis=0)
    margin = 0.08 * max(x1 - x0, y1 - y0)
    axes.set_xlim(x0 - margin, x1 + margin)
    axes.set_ylim(y0 - margin, y1 + margin)
    axes.set_aspect("equal", adjustable="box")
    axes.set_ylabel("y")
    axes.grid(True, alpha=0.25)
    handles, _ = axes.get_legend_handles_labels()
    if handles:
        place_legend(axes, fontsize="x-small", outside=True)


def _others_panel(
    axes: Axes,
    others: list[str],
    placement: Placement,
    cmap: Colormap,
    norm: Normalize,
    low: float,
    high: float,
) -> None:
    """The last panel of `panel_map_figure`: the candidates without a point
    (platform torques, data) as bars of their score, between `low` and `high`."""
    single: pd.Series = placement.single  # set by `search_placement`
    chosen = set(placement.actuators)
    values = np.array([single[name] for name in others])
    colors = [cmap(norm(v)) if np.isfinite(v) else "0.8" for v in values]
    bars = axes.barh(others, values, color=colors, edgecolor="0.2", linewidth=0.4)
    for bar, name, value in zip(bars, others, values, strict=True):
        if name in chosen:
            bar.set_edgecolor("crimson")
            bar.set_linewidth(1.8)
        axes.annotate(
            f" {value:.3g}",
            (max(value, 0.0), bar.get_y() + bar.get_height() / 2),
            va="center",
            fontsize="x-small",
        )
    axes.invert_yaxis()
    axes.set_xlim(min(low, 0.0), high * 1.2 if high > 0 else 1.0)
    axes.set_xlabel(f"{placement.criterion} alone")
    axes.set_title("platform torques and others", fontsize="small")
    axes.tick_params(axis="y", labelsize="x-small")
    axes.grid(True, axis="x", alpha=0.25)


def placement_curve_figure(
    curves: Mapping[str, pd.DataFrame], ideal: Mapping[str, float] | None = None
) -> Figure:
    """The best score against the number of actuators, one axes per criterion.

    Parameters
    ----------
    curves : mapping
        Criterion name to the `placement_curve` DataFrame.
    ideal : mapping, optional
        Criterion name to the value of the ideal modal forces (a dashed line).

    Returns
    -------
    matplotlib.figure.Figure
    """
    curves = dict(curves)
    figure = ShownFigure(figsize=(3.6 * len(curves) + 0.6, 3.6), layout="constrained")
    axes_list = np.atleast_1d(figure.subplots(1, len(curves), squeeze=False)[0])
    for axes, (criterion, curve) in zip(axes_list, curves.items(), strict=True):
        counts = curve.index.to_numpy()
        values = curve[criterion].to_numpy(dtype=float)
        exhaustive = curve["search"].to_numpy() == "exhaustive"
        axes.plot(counts, values, "-", color="C0", linewidth=1.2)
        axes.plot(counts[exhaustive], values[exhaustive], "o", color="C0", label="exhaustive")
        axes.plot(
            counts[~exhaustive],
            values[~exhaustive],
            "s",
            color="C0",
            markerfacecolor="white",
            label="greedy + swap",
        )
        if ideal and criterion in ideal:
            axes.axhline(
                ideal[criterion],
                color="gray",
                linestyle="--",
                linewidth=0.9,
                label="ideal modal forces",
            )
        goal, _ = CRITERIA[criterion]
        axes.set_xlabel("number of actuators k")
        axes.set_ylabel(f"best {criterion} ({goal}imize)")
        axes.set_xticks(counts)
        axes.grid(True, alpha=0.3)
    place_legends(axes_list, fontsize="x-small")
    figure.suptitle("How good a job k actuators can do", fontsize="medium")
    return figure
