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
from ..progress import QUIET
from .blocks import Data, Figure, Heading, Report, Table, Text, md_escape
from .render import write_folder

__all__ = ["build_study_report", "write_study_report"]

#: Studies with at most this many cases show their results table.
SHOWN_CASES = 60

#: Quantities drawn: at most this many, those of `FIRST` first.
MAX_QUANTITIES = 3
FIRST = ("settling_time", "fuel", "score", "max_real_part", "frequency", "control_energy")

#: Quantities that are shares (0 or 1 per case): tabled, not drawn.
SHARES = ("stable", "settled")


def _parameters_table(spec):
    return pd.DataFrame(
        {
            "parameter": [p.key for p in spec.parameters],
            "values": [p.describe() for p in spec.parameters],
        }
    ).set_index("parameter")


def _shares(results, groups, cases):
    rows = {}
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


def _summary(results, names):
    """Per metric with a value in some case: how many, and its quantiles."""
    rows = {}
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


def _failures(results):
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


def build_study_report(study, progress=QUIET):
    """The `Report` of `study` from its store (see the module)."""
    spec = study.spec
    progress("study report: results")
    results = study.results()
    cases = spec.count
    done = int((results["status"] == "done").sum()) if len(results) else 0
    failed = int((results["status"] == "failed").sum()) if len(results) else 0
    report = Report(title=f"Design study: {spec.name}")
    report.summary.update(
        {
            "study": spec.name,
            "cases": cases,
            "done": done,
            "failed": failed,
            "store": str(study.store_path),
            "workbench": __version__,
        }
    )
    if spec.description:
        report.extend([Text(md_escape(spec.description))])
    report.extend(
        [
            Text(
                f"Base design: {md_escape(spec.design_path.name)}. {cases:,} cases, of which "
                f"{done:,} computed and {failed:,} failed are in the store"
                + (
                    f"; {cases - done - failed:,} not computed yet."
                    if done + failed < cases
                    else "."
                )
            )
        ]
    )
    report.extend(
        [
            Heading("Parameters"),
            Table("parameters", _parameters_table(spec), "The varied parameters"),
        ]
    )
    if results.empty:
        report.extend([Text("No case of the study has been computed yet.")])
        progress.close()
        return report
    computed = done + failed
    failures = _failures(results)
    if failures is not None:
        report.extend(
            [
                Heading("Failures"),
                Text(
                    f"{failed:,} of the {computed:,} computed cases "
                    f"({100 * failed / computed:.1f} %) raised an error; each is recorded with "
                    "its error and the rest of the study went on."
                ),
                Table("failures", failures, "Failed cases by error"),
            ]
        )
    if done == 0:
        progress.close()
        return report
    ok = results[results["status"] == "done"]
    partial = "" if computed == cases else f" (of the study's {cases:,}; the rest not computed yet)"
    names = numeric_metrics(ok)
    groups = metric_groups(names)
    report.extend([Heading("Outcomes")])
    shares = _shares(ok, groups, computed)
    if shares is not None:
        report.summary["shares [%]"] = {
            name: {key: (None if np.isnan(v) else float(v)) for key, v in row.items()}
            for name, row in shares.iterrows()
        }
        report.extend(
            [
                Text(
                    f"Share of the {computed:,} computed cases{partial} in which each design is "
                    "stable (linear designs: every closed-loop pole in the open left "
                    "half-plane) and settles within its band over the run (failed cases count "
                    "as neither)."
                ),
                Table("shares", shares, "Cases kept stable and settled, per design"),
            ]
        )
    drawn = [name for name in names if metric_groups([name]).keys() - set(SHARES)]
    summary = _summary(ok, drawn)
    empty = [name for name in drawn if name not in summary.index]
    report.extend(
        [Table("summary", summary, f"Every metric over the {done:,} computed cases{partial}")]
    )
    if empty:
        report.extend(
            [Text(f"Without a value in any case (left out): {md_escape(', '.join(empty))}.")]
        )
    quantities = sorted(
        (q for q in groups if q not in SHARES),
        key=lambda q: FIRST.index(q) if q in FIRST else len(FIRST),
    )[:MAX_QUANTITIES]
    numeric_parameters = [
        (p.key, p.is_random, p.log)
        for p in spec.parameters
        if pd.to_numeric(ok[p.key], errors="coerce").notna().all()
    ]
    progress("study report: figures", total=len(quantities), unit="figure")
    blocks = [Heading("Metrics against the parameters")] if numeric_parameters else []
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
    report.extend(blocks)
    pareto = spec.report.get("pareto")
    if pareto is None and {"settling_time", "fuel"} <= set(groups):
        pareto = ["settling_time", "fuel"]
    if pareto is not None and set(pareto) <= set(groups):
        x, y = pareto
        columns = [
            f"metric.{groups[q][s]}"
            for q in pareto
            for s in groups[q]
            if s in groups[x] and s in groups[y]
        ]
        report.extend(
            [
                Heading("Trade-off"),
                Figure(
                    "pareto",
                    pareto_figure(ok, x, y, groups),
                    ok[columns].reset_index(drop=True),
                    f"{y.replace('_', ' ')} against {x.replace('_', ' ')}, with each design's "
                    "Pareto front (both smaller is better)",
                ),
            ]
        )
    if any(p.is_random for p in spec.parameters):
        blocks = [Heading("Monte Carlo outcomes")]
        for quantity in quantities:
            series = groups[quantity]
            blocks.append(
                Figure(
                    f"histogram_{quantity}",
                    histogram_figure(ok, quantity, series, computed),
                    ok[[f"metric.{n}" for n in series.values()]].reset_index(drop=True),
                    f"{quantity.replace('_', ' ')} over the cases, per design; each title "
                    "gives the share of cases without a value (failed or, for a settling "
                    "time, not settled)",
                )
            )
        report.extend(blocks)
    table = results.reset_index(drop=True)
    table.index = pd.RangeIndex(1, len(table) + 1, name="case")
    if len(results) <= SHOWN_CASES:
        report.extend([Heading("Results"), Table("results", table, "Every case")])
    else:
        report.extend(
            [
                Heading("Results"),
                Text(f"The {len(results):,} cases, one row each, are in `data/results.csv`."),
                Data("results", table),
            ]
        )
    progress.close()
    return report


def write_study_report(study, out, progress=QUIET, *, force=False):
    """Build the study's report and publish it in the folder `out`, atomically
    (`workbench.io.output.publish_folder`, as `write_report`; errors name the
    folder as ``workbench study --report`` does)."""
    built = []

    def write(folder):
        report = build_study_report(study, progress)
        write_folder(report, folder, progress)
        built.append(report)

    publish_folder(out, write, force=force, version=__version__, option="--report")
    return built[0]
