"""The comparison report: `workbench report DESIGN --out DIR`.

`build_report` runs the sections of `workbench.report.sections` in order on
a design -- the plant and its modes, the designs and their poles, time
responses, phase planes, frequency responses, root loci, the comparison
and its findings, and the sections that only some designs carry (machine
timings when asked for, the paper's misprints for the paper's plant) --
into a `Report` of typed blocks. `write_report` renders it
(`workbench.report.render`: ``report.md``, a self-contained
``report.html``, ``figures/*.png``, ``data/*.csv``, ``summary.json``) into a
folder published atomically (`workbench.io.output.publish_folder`).
"""

import os
import time
from pathlib import Path
from typing import cast

from .. import __version__
from ..analysis.comparison import Comparison, check_size, compare
from ..analysis.controllers import controller_matrices, controllers_table, matlab_variables
from ..checks import check_flag, described, optional_flag
from ..designs import Design, load_design
from ..errors import ArgumentTypeError
from ..io.output import publish_folder
from ..progress import QUIET, Progress, check_progress
from ..runs import METRICS, metric_record
from .blocks import Figure, Heading, Report, Table, Text, md_escape
from .render import render_html, render_markdown, write_folder
from .sections import SECTIONS, Context, switch_points
from .settings import ReportSettings, report_settings

__all__ = [
    "Figure",
    "Heading",
    "Report",
    "ReportSettings",
    "Table",
    "Text",
    "build_report",
    "md_escape",
    "render_html",
    "render_markdown",
    "report_settings",
    "write_report",
]

#: `QUIET`, the default progress: it does what a `Progress` does, showing nothing.
_QUIET = cast(Progress, QUIET)


def _check_design(design: object) -> None:
    """Refuse a `design` that is neither a `Design` nor a path."""
    if not isinstance(design, (Design, str, os.PathLike)):
        raise ArgumentTypeError(
            f"design must be a Design or the path of a design file; got {described(design)}"
        )


def _as_design(design: Design | str | os.PathLike[str]) -> Design:
    """`design` itself, or the design file it names, read (`load_design`)."""
    _check_design(design)
    return design if isinstance(design, Design) else load_design(design)


def build_report(
    design: Design | str | os.PathLike[str],
    progress: Progress = _QUIET,
    *,
    timings: bool | None = None,
) -> Report:
    """Compute every section of the report for `design`.

    Parameters
    ----------
    design : Design or path
        Any valid design: the sections it cannot fill are left out (no
        comparison without ``[actuators]`` and ``[simulation]``, no Campbell
        diagram without a spin rate, ...).
    progress : Progress, optional
        Shows each stage and its duration on a terminal
        (`workbench.progress.Progress`); quiet by default.
    timings : bool, optional
        Include machine timings (overrides ``[report] timings``).

    Returns
    -------
    Report
    """
    progress = cast(Progress, check_progress(progress))
    timings = optional_flag(timings, "timings")
    design = _as_design(design)
    started = time.perf_counter()
    modes = design.modes()
    runs = design.actuators is not None and design.simulation is not None
    if runs:
        check_size(design, modes, 7)  # before the first progress line: fail fast
    progress("modal analysis")
    comparison: Comparison | None = None
    if runs:
        comparison = compare(design, modes, progress)
    settings = report_settings(design, modes, comparison, timings=timings)
    report = Report(title=f"Modal against coupled control: {design.name}")
    context = Context(
        design=design,
        modes=modes,
        comparison=comparison,
        settings=settings,
        summary=report.summary,
        timings=report.timings,
    )
    for stage, section in SECTIONS:
        progress(stage)
        blocks = section(context)
        if not blocks:  # a section left out: no line for it
            progress.discard()
        report.extend(blocks)
    report.data.update(switch_points(context))
    report.summary.update(
        {
            "design": design.name,
            "spin_rate": design.spin_rate,
            "frequencies": modes.frequencies.tolist(),
        }
    )
    if comparison is not None:
        metrics = comparison.metrics.drop(columns=[METRICS["design_time"].label])
        report.summary["designs"] = {name: metric_record(row) for name, row in metrics.iterrows()}
        _export_controllers(report, comparison)
    report.timings["report [s]"] = time.perf_counter() - started
    progress.close()
    return report


#: Most matrix entries of one controller written into ``summary.json`` (beyond:
#: its shape, and the matrices in ``controllers.mat`` and ``data/controllers.csv``).
SUMMARY_ENTRIES = 10_000


def _export_controllers(report: Report, comparison: Comparison) -> None:
    """The linear designs' controllers into ``data/controllers.csv``,
    ``controllers.mat`` (with the plant they close the loop around) and
    ``summary.json``."""
    controllers = controller_matrices(comparison.designs)
    if not controllers:
        return
    first = next(iter(comparison.designs.values()))
    system, actuators = first.system, first.actuators
    a, _ = system.state_matrices("Q")
    plant = (a, actuators.input_matrix(system), system.state_names, actuators.names)
    report.data["controllers"] = controllers_table(controllers)
    report.matlab.update(matlab_variables(controllers, plant))
    summary: dict[str, object] = {}
    for name, item in controllers.items():
        entry: dict[str, object] = {
            "inputs": list(item.inputs),
            "outputs": list(item.outputs),
            "states": list(item.states),
        }
        matrices = {"A": item.A, "B": item.B, "C": item.C, "D": item.D}
        if sum(matrix.size for matrix in matrices.values()) <= SUMMARY_ENTRIES:
            entry.update({key: matrix.tolist() for key, matrix in matrices.items()})
        else:
            entry["shapes"] = {key: list(matrix.shape) for key, matrix in matrices.items()}
        summary[name] = entry
    report.summary["controllers"] = {
        "files": ["controllers.mat", "data/controllers.csv"],
        "designs": summary,
    }


def write_report(
    design: Design | str | os.PathLike[str],
    out: str | os.PathLike[str],
    progress: Progress = _QUIET,
    *,
    force: bool = False,
    timings: bool | None = None,
) -> Report:
    """Build the report for `design` and write it to the folder `out`, atomically.

    The folder is built beside `out` under a hidden name and swapped in
    atomically (`workbench.io.output.publish_folder`): `out` holds the earlier
    report or the new one, whole, at every instant. `out` must be new,
    empty, or a folder holding only files an earlier run wrote (its
    manifest lists them); a folder with other files is refused before
    anything is computed, unless `force`, which keeps those files (they
    are carried into the new report folder).

    Parameters
    ----------
    design : Design or path
        As `build_report` takes it.
    out : str or os.PathLike
        The report folder.
    progress : Progress, optional
        Shows each stage and its duration on a terminal; quiet by default.
    force : bool, optional
        Replace an earlier report even if the folder holds other files
        (they are kept).
    timings : bool, optional
        Include machine timings (overrides ``[report] timings``).

    Returns
    -------
    Report
        The report written.

    Raises
    ------
    OutputError
        If `out` cannot be written (its parent is missing or not writable,
        it is a file, a symbolic link, ``.`` or the working folder, or it
        holds files the workbench did not write); nothing is changed.
    DesignFileError
        If the design cannot be used.
    """
    force = check_flag(force, "force")
    check_progress(progress)
    optional_flag(timings, "timings")
    _check_design(design)  # all refused before the folder is touched
    built: list[Report] = []

    def write(folder: Path) -> None:
        report = build_report(design, progress, timings=timings)
        write_folder(report, folder, progress)
        built.append(report)

    publish_folder(out, write, force=force, version=__version__)
    return built[0]
