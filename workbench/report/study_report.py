"""The report of a design study: `workbench study STUDY --report DIR`.

Built from the study's store (`Study.results`), so it can be written at
the end of a run or at any time after: the study and its parameters, the
shares of cases each design keeps stable and settled (robustness studies),
a statistical summary of every metric, the failures grouped by their
error, figures (each quantity against each varied parameter, the Pareto
front of two quantities, histograms of a Monte Carlo's outcomes), and the
results table (shown for small studies; always in ``data/results.csv``).
Written like `workbench report`: Markdown, a self-contained HTML page,
PNG figures and CSV data in a folder published atomically.
"""

import os
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .. import __version__
from ..analysis.study_figures import (
    histogram_figure,
    metric_groups,
    numeric_metrics,
    parameter_figure,
    pareto_figure,
)
from ..io.output import publish_folder
from ..progress import QUIET, ProgressLike
from ..studies import Study, StudySpec
from .blocks import Block, Data, Figure, Heading, Report, Table, Text, md_escape
from .render import write_folder

__all__ = ["build_study_report", "write_study_report"]

#: Studies with at most this many cases show their results table.
SHOWN_CASES = 60

#: Quantities drawn: at most this many, those of `FIRST` first.
MAX_QUANTITIES = 3
FIRST = ("settling_time", "fuel", "score", "max_real_part", "frequency", "control_energy")

#: Quantities that are shares (0 or 1 per case): tabled, not drawn.
SHARES = ("stable", "settled")


@dataclass(frozen=True, eq=False)
class StudyContext:
    """What every section builder of the study report reads.

    Attributes
    ----------
    spec : StudySpec
        The study.
    results : pandas.DataFrame
        `Study.results`: the study's cases in its store.
    done, failed : int
        How many of them were computed, and how many failed.
    summary : dict
        The report's headline numbers (`Report.summary`), which the
        sections add to.
    progress : Progress
        Shows the figures being drawn (`workbench.progress.Progress`).
    """

    spec: StudySpec
    results: pd.DataFrame
    done: int
    failed: int
    summary: dict[str, Any]
    progress: ProgressLike = QUIET

    @property
    def cases(self) -> int:
        """The study's cases (computed or not)."""
        return self.spec.count

    @property
    def computed(self) -> int:
        """The cases in the store: done or failed."""
        return self.done + self.failed

    @property
    def partial(self) -> str:
        """The words a caption adds when the store lacks some cases."""
        if self.computed == self.cases:
            return ""
        return f" (of the study's {self.cases:,}; the rest not computed yet)"

    @cached_property
    def ok(self) -> pd.DataFrame:
        """The done cases."""
        return self.results[self.results["status"] == "done"]

    @cached_property
    def names(self) -> list[str]:
        """The metrics that hold numbers (`numeric_metrics`)."""
        return numeric_metrics(self.ok)

    @cached_property
    def groups(self) -> dict[str, dict[str, str]]:
        """The metrics by quantity and series (`metric_groups`)."""
        return metric_groups(self.names)

    @cached_property
    def quantities(self) -> list[str]:
        """The quantities drawn: up to `MAX_QUANTITIES`, those of `FIRST` first."""
        return sorted(
            (q for q in self.groups if q not in SHARES),
            key=lambda q: FIRST.index(q) if q in FIRST else len(FIRST),
        )[:MAX_QUANTITIES]

    @cached_property
    def numeric_parameters(self) -> list[tuple[str, bool, bool]]:
        """``(key, is_random, log)`` of the parameters with a number in every done case."""
        return [
            (p.key, p.is_random, p.log)
            for p in self.spec.parameters
            if pd.to_numeric(self.ok[p.key], errors="coerce").notna().all()
        ]


def _parameters_table(spec: StudySpec) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "parameter": [p.key for p in spec.parameters],
            "values": [p.describe() for p in spec.parameters],
        }
    ).set_index("parameter")


def _shares(
    results: pd.DataFrame, groups: dict[str, dict[str, str]], cases: int
) -> pd.DataFrame | None:
    rows: dict[str, dict[str, float]] = {}
    for quantity in SHARES:
        for series, name in groups.get(quantity, {}).items():
            values = pd.to_numeric(results[f"metric.{name}"], errors="coerce")
            rows.setdefault(series, {})[f"{quantity} [%]"] = (
                100.0 * float(values.fillna(0).sum()) / cases if values.notna().any() else np.nan
            )
    if not rows:
        return None
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.index.name = "design"
    return table


def _summary(results: pd.DataFrame, names: list[str]) -> pd.DataFrame:
    """Per metric with a value in some case: how many, and its quantiles."""
    rows: dict[str, dict[str, Any]] = {}
    for name in names:
        values = pd.to_numeric(results[f"metric.{name}"], errors="coerce").dropna()
        if values.size:
            rows[name] = {
                "values": int(values.size),
                "min": values.min(),
                "5 %": values.quantile(0.05),
                "median": values.median(),
                "95 %": values.quantile(0.95),
                "max": values.max(),
            }
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.index.name = "metric"
    return table


def _failures(results: pd.DataFrame) -> pd.DataFrame | None:
    failed = results[results["status"] == "failed"]
    if failed.empty:
        return None
    errors = (
        failed["error"]
        .fillna("")
        .map(lambda text: text if len(text) <= 160 else text[:157] + "...")
    )
    table = errors.value_counts().rename("cases").to_frame()
    table.index.name = "error"
    return table


def introduction(context: StudyContext) -> list[Block]:
    """The study's description and what of it is in the store.

    Parameters
    ----------
    context : StudyContext

    Returns
    -------
    list of Block
    """
    spec, cases, done, failed = context.spec, context.cases, context.done, context.failed
    blocks: list[Block] = [Text(md_escape(spec.description))] if spec.description else []
    blocks.append(
        Text(
            f"Base design: {md_escape(spec.design_path.name)}. {cases:,} cases, of which "
            f"{done:,} computed and {failed:,} failed are in the store"
            + (f"; {cases - done - failed:,} not computed yet." if done + failed < cases else ".")
        )
    )
    return blocks


def parameters(context: StudyContext) -> list[Block]:
    """The varied parameters.

    Parameters
    ----------
    context : StudyContext

    Returns
    -------
    list of Block
    """
    return [
        Heading("Parameters"),
        Table("parameters", _parameters_table(context.spec), "The varied parameters"),
    ]


def nothing_computed(context: StudyContext) -> list[Block]:
    """A line saying so when the store holds no case of the study.

    Parameters
    ----------
    context : StudyContext

    Returns
    -------
    list of Block
        Empty when some case is in the store.
    """
    if not context.results.empty:
        return []
    return [Text("No case of the study has been computed yet.")]


def failures(context: StudyContext) -> list[Block]:
    """The failed cases, grouped by their error.

    Parameters
    ----------
    context : StudyContext

    Returns
    -------
    list of Block
        Empty when no case failed.
    """
    if context.results.empty:
        return []
    table = _failures(context.results)
    if table is None:
        return []
    failed, computed = context.failed, context.computed
    return [
        Heading("Failures"),
        Text(
            f"{failed:,} of the {computed:,} computed cases "
            f"({100 * failed / computed:.1f} %) raised an error; each is recorded with "
            "its error and the rest of the study went on."
        ),
        Table("failures", table, "Failed cases by error"),
    ]


def outcomes(context: StudyContext) -> list[Block]:
    """The shares of cases each design keeps stable and settled (robustness
    studies), and a statistical summary of every metric.

    Parameters
    ----------
    context : StudyContext

    Returns
    -------
    list of Block
        Empty when no case was computed.
    """
    if context.done == 0:
        return []
    ok, groups, computed, partial = context.ok, context.groups, context.computed, context.partial
    blocks: list[Block] = [Heading("Outcomes")]
    shares = _shares(ok, groups, computed)
    if shares is not None:
        context.summary["shares [%]"] = {
            name: {key: (None if np.isnan(v) else float(v)) for key, v in row.items()}
            for name, row in shares.iterrows()
        }
        blocks += [
            Text(
                f"Share of the {computed:,} computed cases{partial} in which each design is "
                "stable (linear designs: every closed-loop pole in the open left "
                "half-plane) and settles within its band over the run (failed cases count "
                "as neither)."
            ),
            Table("shares", shares, "Cases kept stable and settled, per design"),
        ]
    drawn = [name for name in context.names if metric_groups([name]).keys() - set(SHARES)]
    summary = _summary(ok, drawn)
    empty = [name for name in drawn if name not in summary.index]
    blocks.append(
        Table("summary", summary, f"Every metric over the {context.done:,} computed cases{partial}")
    )
    if empty:
        blocks.append(
            Text(f"Without a value in any case (left out): {md_escape(', '.join(empty))}.")
        )
    return blocks


def against_parameters(context: StudyContext) -> list[Block]:
    """Each quantity drawn against each varied parameter with a number in
    every done case.

    Parameters
    ----------
    context : StudyContext

    Returns
    -------
    list of Block
        Empty when no case was computed or no parameter is a number.
    """
    if context.done == 0:
        return []
    ok, groups, progress = context.ok, context.groups, context.progress
    quantities, numeric_parameters = context.quantities, context.numeric_parameters
    progress("study report: figures", total=len(quantities), unit="figure")
    blocks: list[Block] = [Heading("Metrics against the parameters")] if numeric_parameters else []
    for quantity in quantities if numeric_parameters else []:
        series = groups[quantity]
        figure = parameter_figure(ok, quantity, series, numeric_parameters)
        data = ok[[p[0] for p in numeric_parameters] + [f"metric.{n}" for n in series.values()]]
        blocks.append(
            Figure(
                f"against_parameters_{quantity}",
                figure,
                data.reset_index(drop=True),
                f"{quantity.replace('_', ' ')} against each varied parameter (a point per case, "
                "the lines joining the medians of the cases with a value)",
            )
        )
        progress.advance()
    return blocks


def trade_off(context: StudyContext) -> list[Block]:
    """The Pareto front of two quantities (``[report] pareto``, else
    settling time and fuel where both were computed).

    Parameters
    ----------
    context : StudyContext

    Returns
    -------
    list of Block
        Empty when no case was computed or there are no two quantities to draw.
    """
    if context.done == 0:
        return []
    ok, groups = context.ok, context.groups
    pareto = context.spec.report.get("pareto")
    if pareto is None and {"settling_time", "fuel"} <= set(groups):
        pareto = ["settling_time", "fuel"]
    if pareto is None or not set(pareto) <= set(groups):
        return []
    x, y = pareto
    columns = [
        f"metric.{groups[q][s]}"
        for q in pareto
        for s in groups[q]
        if s in groups[x] and s in groups[y]
    ]
    return [
        Heading("Trade-off"),
        Figure(
            "pareto",
            pareto_figure(ok, x, y, groups),
            ok[columns].reset_index(drop=True),
            f"{y.replace('_', ' ')} against {x.replace('_', ' ')}, with each design's "
            "Pareto front (both smaller is better)",
        ),
    ]


def monte_carlo(context: StudyContext) -> list[Block]:
    """Histograms of the quantities drawn, for studies with random parameters.

    Parameters
    ----------
    context : StudyContext

    Returns
    -------
    list of Block
        Empty when no case was computed or no parameter is random.
    """
    if context.done == 0 or not any(p.is_random for p in context.spec.parameters):
        return []
    ok, groups = context.ok, context.groups
    blocks: list[Block] = [Heading("Monte Carlo outcomes")]
    for quantity in context.quantities:
        series = groups[quantity]
        blocks.append(
            Figure(
                f"histogram_{quantity}",
                histogram_figure(ok, quantity, series, context.computed),
                ok[[f"metric.{n}" for n in series.values()]].reset_index(drop=True),
                f"{quantity.replace('_', ' ')} over the cases, per design; each title "
                "gives the share of cases without a value (failed or, for a settling "
                "time, not settled)",
            )
        )
    return blocks


def results_table(context: StudyContext) -> list[Block]:
    """Every case, one row each: shown for studies of at most `SHOWN_CASES`
    cases, else in ``data/results.csv`` only.

    Parameters
    ----------
    context : StudyContext

    Returns
    -------
    list of Block
        Empty when no case was computed.
    """
    if context.done == 0:
        return []
    results = context.results
    table = results.reset_index(drop=True)
    table.index = pd.RangeIndex(1, len(table) + 1, name="case")
    if len(results) <= SHOWN_CASES:
        return [Heading("Results"), Table("results", table, "Every case")]
    return [
        Heading("Results"),
        Text(f"The {len(results):,} cases, one row each, are in `data/results.csv`."),
        Data("results", table),
    ]


#: The sections in reading order.
SECTIONS: tuple[Callable[[StudyContext], list[Block]], ...] = (
    introduction,
    parameters,
    nothing_computed,
    failures,
    outcomes,
    against_parameters,
    trade_off,
    monte_carlo,
    results_table,
)


def build_study_report(study: Study, progress: ProgressLike = QUIET) -> Report:
    """The `Report` of `study` from its store (see the module).

    Parameters
    ----------
    study : Study
        Its store may hold all, some or none of its cases.
    progress : Progress, optional
        Shows each stage on a terminal (`workbench.progress.Progress`);
        quiet by default.

    Returns
    -------
    Report
    """
    spec = study.spec
    progress("study report: results")
    results = study.results()
    done = int((results["status"] == "done").sum()) if len(results) else 0
    failed = int((results["status"] == "failed").sum()) if len(results) else 0
    report = Report(title=f"Design study: {spec.name}")
    report.summary.update(
        {
            "study": spec.name,
            "cases": spec.count,
            "done": done,
            "failed": failed,
            "store": str(study.store_path),
            "workbench": __version__,
        }
    )
    context = StudyContext(
        spec=spec,
        results=results,
        done=done,
        failed=failed,
        summary=report.summary,
        progress=progress,
    )
    for section in SECTIONS:
        report.extend(section(context))
    progress.close()
    return report


def write_study_report(
    study: Study,
    out: str | os.PathLike[str],
    progress: ProgressLike = QUIET,
    *,
    force: bool = False,
) -> Report:
    """Build the study's report and publish it in the folder `out`, atomically
    (`workbench.io.output.publish_folder`, as `write_report`; errors name the
    folder as ``workbench study --report`` does).

    Parameters
    ----------
    study : Study
    out : str or os.PathLike
        The report's folder: new, empty, or one an earlier run wrote.
    progress : Progress, optional
        Shows each stage on a terminal; quiet by default.
    force : bool, optional
        Replace `out` even if it holds files the workbench did not write
        (they are kept).

    Returns
    -------
    Report
    """
    built: list[Report] = []

    def write(folder: Path) -> None:
        report = build_study_report(study, progress)
        write_folder(report, folder, progress)
        built.append(report)

    publish_folder(out, write, force=force, version=__version__, option="--report")
    return built[0]
