"""The report's "Actuator placement" section (designs with ``[placement]``).

The best set for every k from 1 to `MAX_COUNT` by two criteria (the
realization residual of the paper's question, and the damped gramian), the
panel map of the candidates, the closed-loop results through the best
single actuator and the best set of ``[placement] count``, and the
sentences read off them (docs/placement.md).
"""

from collections.abc import Iterable, Mapping, Sequence
from typing import Any, Protocol

import numpy as np
import pandas as pd

from ..analysis.placement import (
    Placement,
    PlacementProblem,
    evaluate_placement,
    placement_curve,
    placement_problem,
    search_placement,
)
from ..analysis.placement_figures import panel_map_figure, placement_curve_figure
from ..designs import Design
from ..errors import UncontrollableError
from ..plant import ModalBasis
from ..plant.locations import ForceAt, TorqueOn
from ..schema import PlacementSpec
from .blocks import Block, Figure, Heading, Table, Text, md_escape

__all__ = ["placement_section"]

#: The curve runs k = 1 .. MAX_COUNT (or the number of candidates).
MAX_COUNT = 6

#: The criteria of the curve: the paper's question, and controllability.
CURVE_CRITERIA = ("realization", "gramian")


class _Context(Protocol):
    """What the section reads of the report's `Context` (`workbench.report.sections`),
    which types its members as ``object``: the section takes them as a `Design`
    and its `ModalBasis`."""

    @property
    def design(self) -> Any: ...

    @property
    def modes(self) -> Any: ...


def _location_text(location: ForceAt | TorqueOn | None) -> str:
    if location is None:
        return "given as data"
    if isinstance(location, ForceAt):
        x, y = location.point
        return f"force {location.direction} at ({x:g}, {y:g})"
    return f"torque about {location.axis}"


def _map_data(placement: Placement, locations: Sequence[ForceAt | TorqueOn | None]) -> pd.DataFrame:
    """The panel map's data: per candidate, where it acts and its score alone."""
    single: pd.Series = placement.single  # set by `search_placement`
    rows = []
    for name, location in zip(single.index, locations, strict=True):
        point = location.point if isinstance(location, ForceAt) else (np.nan, np.nan)
        rows.append(
            {
                "candidate": name,
                "where": _location_text(location),
                "x": point[0],
                "y": point[1],
                f"{placement.criterion} alone": single[name],
                "chosen": name in placement.actuators,
            }
        )
    return pd.DataFrame(rows)


def _evaluations(
    design: Design, problem: PlacementProblem, sets: Iterable[tuple[str, list[str]]]
) -> pd.DataFrame:
    """`evaluate_placement` of each ``(label, names)`` of `sets`, in one table."""
    frames = []
    for label, names in sets:
        frame = evaluate_placement(design, names, problem=problem)
        frame.index = [f"{label}: {design_name}" for design_name in frame.index]
        frame.insert(0, "actuators", ", ".join(names))
        frames.append(frame)
    table = pd.concat(frames)
    table.index.name = "set: design"
    return table


def _settles(row: pd.Series) -> str:
    value = row["settling time [s]"]
    return "does not settle" if not np.isfinite(value) else f"settles in {value:.3g} s"


def _answer(
    problem: PlacementProblem,
    curves: Mapping[str, pd.DataFrame],
    evaluation: pd.DataFrame,
    fewest: int,
) -> str:
    """The single actuator's answer to the paper's question, in numbers."""
    curve = curves["realization"]
    residual = float(curve.loc[fewest, "realization"])
    r = problem.designed_modes
    bound = np.sqrt(max(1.0 - fewest / r, 0.0))
    ideal = -0.5 * float(problem.law.rates_for(problem.modes.n)[:r].min())
    name = curve.loc[fewest, "best set"]
    if fewest == 1:
        sentences = [
            f"One actuator can realize at most one of the {r} designed modal forces of an "
            f"equal-rate law (residual ≥ √(1 − 1/{r}) = {bound:.3g}); the best single "
            f"candidate, `{name}`, realizes {1 - residual**2:.1%} of their ‖K‖² (residual "
            f"{residual:.4g})."
        ]
    else:
        sentences = [
            f"No single candidate reaches every designed mode; the fewest that do are "
            f"{fewest}, and the best of them, `{name}`, realize {1 - residual**2:.1%} of the "
            f"ideal modal forces' ‖K‖² (residual {residual:.4g}, bound {bound:.3g})."
        ]
    for criterion in curves:
        label = f"k = {fewest}, {criterion}"
        if f"{label}: lqr" not in evaluation.index:
            continue
        modal, lqr = evaluation.loc[f"{label}: modal_proportional"], evaluation.loc[f"{label}: lqr"]
        through = f"Through `{modal['actuators']}` (best by {criterion})"
        if np.isfinite(modal["max real part"]):
            sentences.append(
                f"{through} the realized modal law's slowest pole has real part "
                f"{modal['max real part']:.3g} against {ideal:.3g} for the ideal modal forces "
                f"(Eq. 17), and it {_settles(modal)}"
                + (
                    f"; LQR {_settles(lqr)} (slowest pole {lqr['max real part']:.3g}, fuel "
                    f"{lqr['fuel']:.3g})."
                    if np.isfinite(lqr["max real part"])
                    else "."
                )
            )
    notes = [row["note"] for _, row in evaluation.iterrows() if row["note"]]
    if notes:
        sentences.append("Not made: " + "; ".join(md_escape(note) for note in notes) + ".")
    return " ".join(sentences)


def placement_section(context: _Context) -> list[Block]:
    """The "Actuator placement" section (see the module).

    Parameters
    ----------
    context : Context
        The report's `workbench.report.sections.Context`: its design (with
        or without ``[placement]``) and modes.

    Returns
    -------
    list of Block
        Empty for a design without ``[placement]``.
    """
    design: Design = context.design
    modes: ModalBasis = context.modes
    spec = design.placement
    if spec is None:
        return []
    problem = placement_problem(design, modes=modes)
    counts = range(1, min(MAX_COUNT, problem.candidates.p) + 1)
    rates = problem.law.rates_for(problem.modes.n)[: problem.designed_modes]
    damped = bool((rates > 0).all())  # else the gramian is unbounded
    notes = (
        []
        if damped
        else [
            "The gramian criterion is left out: the modal damping law leaves a designed mode "
            "undamped, so its gramian is unbounded."
        ]
    )
    criteria = [c for c in CURVE_CRITERIA if damped or c != "gramian"]
    curves = {
        criterion: placement_curve(design, counts, criterion, problem=problem)
        for criterion in criteria
    }
    table = _curve_table(curves, criteria)
    count = min(spec.count, problem.candidates.p)
    chosen = _best_set(problem, spec, count, damped, notes)
    blocks: list[Block] = [
        Heading("Actuator placement"),
        Text(
            f"{problem.candidates.p} candidate actuators; the criteria look at the lowest "
            f"{problem.designed_modes} modes, with the design's modal damping law as the "
            "ideal modal forces (docs/placement.md: realization = the share of those forces "
            "lost by least squares, gramian = the smallest eigenvalue of the controllability "
            "gramian of the damped modes; sets that leave a designed mode untouched do not "
            "compete)." + "".join(f" {note}" for note in notes)
        ),
        Table(
            "placement_curve",
            table,
            "The best set of k candidates for each k, by each criterion "
            "(exhaustive search up to "
            f"{spec.exhaustive_limit} combinations, greedy + swap beyond).",
        ),
        Figure(
            "placement_curve",
            placement_curve_figure(curves, ideal={"realization": 0.0}),
            table.reset_index(),
            "The best score against the number of actuators (filled: exhaustive; open: "
            "greedy + swap).",
        ),
    ]
    shapes = getattr(design.plant, "shapes", None)
    if shapes is not None and chosen is not None:
        blocks.append(
            Figure(
                "panel_map",
                panel_map_figure(chosen, spec.locations, shapes.outline()),
                _map_data(chosen, spec.locations),
                f"The candidates on the panel coloured by their {chosen.criterion} alone, "
                f"and the best set of {count} ringed: {md_escape(', '.join(chosen.actuators))}.",
            )
        )
    return blocks + _evaluation_blocks(design, problem, curves, chosen, count)


def _curve_table(curves: Mapping[str, pd.DataFrame], criteria: Sequence[str]) -> pd.DataFrame:
    """The curves side by side: per k, each criterion's best score and set."""
    table = pd.concat(
        [
            curves[criterion][[criterion, "best set"]].rename(
                columns={"best set": f"best set ({criterion})"}
            )
            for criterion in criteria
        ],
        axis=1,
    )
    table["search"] = curves[criteria[0]]["search"]
    return table


def _best_set(
    problem: PlacementProblem, spec: PlacementSpec, count: int, damped: bool, notes: list[str]
) -> Placement | None:
    """The best set of `count` by ``[placement] criterion``; None (and a line
    added to `notes` if none reaches every designed mode) where there is none."""
    if not (damped or spec.criterion != "gramian"):
        return None
    try:
        return search_placement(
            problem, count, spec.criterion, exhaustive_limit=spec.exhaustive_limit
        )
    except UncontrollableError as error:
        notes.append(f"No best set of {count} (`[placement] count`): {md_escape(str(error))}.")
        return None


def _evaluation_blocks(
    design: Design,
    problem: PlacementProblem,
    curves: Mapping[str, pd.DataFrame],
    chosen: Placement | None,
    count: int,
) -> list[Block]:
    """The closed loops through the fewest actuators that reach every
    designed mode (and through `chosen`), and the answer read off them;
    none without ``[simulation]`` or such a set."""
    valid = curves["realization"]["realization"].dropna()
    if design.simulation is None or not len(valid):
        return []
    fewest = int(valid.index[0])
    sets: dict[tuple[str, ...], str] = {}
    for criterion in curves:
        names = curves[criterion].loc[fewest, "best set"].split(", ")
        sets.setdefault(tuple(names), f"k = {fewest}, {criterion}")
    if chosen is not None and count > fewest:
        sets.setdefault(tuple(chosen.actuators), f"k = {count}, {chosen.criterion}")
    evaluation = _evaluations(
        design, problem, [(label, list(names)) for names, label in sets.items()]
    )
    return [
        Table(
            "placement_evaluation",
            evaluation.drop(columns="note"),
            "Closed loops through the best sets: the realized modal damping law and LQR, "
            "from the design's initial state over its horizon (set: k and the criterion "
            "that chose it).",
        ),
        Text(_answer(problem, curves, evaluation, fewest)),
    ]
