"""The comparison report: `workbench report DESIGN --out DIR`.

`build_report` computes everything from a design file -- modes, the
comparison of modal against coupled control, frequency responses, loci,
phase planes, a small design-cost measurement and the paper's misprints --
into a `Report`: an ordered list of blocks (headings, text, tables,
figures) with the data behind every table and figure. `write_report`
renders it as ``report.md``, a self-contained ``report.html`` (figures
embedded), ``figures/*.png``, ``data/*.csv`` and ``summary.json``, and
writes the whole folder atomically: it is built in a hidden sibling folder
and swapped in by renames, so an interrupted run leaves an earlier report
intact.
"""

import base64
import html
import io
import json
import math
import time
from dataclasses import dataclass, field

import control
import numpy as np
import pandas as pd
from markdown_it import MarkdownIt

from . import __version__
from ._output import publish_folder
from .analysis.comparison import check_design, check_size, compare
from .analysis.cost import design_cost_table
from .analysis.frequency import frequency_responses
from .analysis.locus import (
    damping_gain_locus,
    observer_gain_locus,
    siso_damping_check,
    spin_rate_locus,
)
from .analysis.plots import (
    bode_figure,
    campbell_figure,
    comparison_phase_plane_figure,
    comparison_response_figure,
    locus_figure,
)
from .designs import Design, load_design
from .laws.poles import format_poles, unstable_poles
from .plant.paper_1979 import MISPRINTS

__all__ = ["Report", "build_report", "write_report"]


@dataclass
class Report:
    """An ordered report: blocks, and the tables, figures and data they show.

    Attributes
    ----------
    title : str
    blocks : list of tuple
        ``("heading", level, text)``, ``("text", text)``,
        ``("table", name, caption)``, ``("figure", name, caption)``.
    tables : dict
        Name to `pandas.DataFrame` (each also written as ``data/<name>.csv``).
    figures : dict
        Name to ``(matplotlib Figure, data DataFrame)``; the data are written
        as ``data/figure_<name>.csv``.
    summary : dict
        The headline numbers, written as ``summary.json``.
    timings : dict
        Run-dependent numbers (seconds), kept apart from the rest.
    """

    title: str
    blocks: list = field(default_factory=list)
    tables: dict = field(default_factory=dict)
    figures: dict = field(default_factory=dict)
    summary: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)

    def heading(self, text, level=2):
        self.blocks.append(("heading", level, text))

    def text(self, text):
        self.blocks.append(("text", text))

    def table(self, name, frame, caption):
        self.tables[name] = frame
        self.blocks.append(("table", name, caption))

    def figure(self, name, figure, data, caption):
        self.figures[name] = (figure, data)
        self.blocks.append(("figure", name, caption))


def _progress(message):
    pass


def _response_data(comparison, signal, values):
    """Tidy time, design and `signal` (``values(response)``) of every design."""
    return pd.concat(
        [
            pd.DataFrame({"time [s]": response.time, "design": name, signal: values(response)})
            for name, response in comparison.responses.items()
        ],
        ignore_index=True,
    )


def _phase_data(comparison, mode):
    frames = []
    for name, response in comparison.responses.items():
        frames.append(
            pd.DataFrame(
                {
                    "time [s]": response.time,
                    "design": name,
                    f"xi{mode}": response.w[2 * mode - 2],
                    f"eta{mode}": response.w[2 * mode - 1],
                }
            )
        )
    return pd.concat(frames, ignore_index=True)


def _findings(metrics, robustness):
    """A few sentences read off the comparison table (no number typed in)."""
    settled = metrics["settling time [s]"].dropna()
    sentences = []
    if len(settled):
        sentences.append(
            f"Fastest into the band: {settled.idxmin()} ({settled.min():.3g} s); "
            f"slowest: {settled.idxmax()} ({settled.max():.3g} s)."
        )
    never = list(metrics.index[metrics["settling time [s]"].isna()])
    if never:
        sentences.append(f"Not settled within the horizon: {', '.join(never)}.")
    sentences.append(
        f"Least fuel: {metrics['fuel'].idxmin()} ({metrics['fuel'].min():.3g}); "
        f"most: {metrics['fuel'].idxmax()} ({metrics['fuel'].max():.3g})."
    )
    over = metrics.index[metrics["peak force / limit"] > 1]
    sentences.append(
        "Over the force limits: "
        + (
            ", ".join(f"{name} ({metrics.loc[name, 'peak force / limit']:.3g}×)" for name in over)
            or "none"
        )
        + "."
    )
    if len(robustness):
        worst = robustness.groupby("design")["max real part"].max()
        unstable = worst[worst >= 0]
        sentences.append(
            "Unstable for some spin-rate error of the range: "
            + (
                ", ".join(f"{name} (max Re {value:+.3g})" for name, value in unstable.items())
                or "none"
            )
            + "."
        )
    return " ".join(sentences)


def build_report(design, progress=_progress):
    """Compute every analysis of the report for `design`.

    Parameters
    ----------
    design : Design or path
        With ``[actuators]``, ``[simulation]``, ``[comparison]``, a
        modal-damping and a relay law (and, for the observer designs,
        ``[observer]``).
    progress : callable, optional
        Called with a short message before each long step.

    Returns
    -------
    Report
    """
    if not isinstance(design, Design):
        design = load_design(design)
    started = time.perf_counter()
    report = Report(title=f"Modal against coupled control: {design.name}")
    modes = design.modes()
    check_design(design)
    check_size(design, modes, 7)  # before the first progress line: fail fast
    progress("modal analysis")
    system, actuators = modes.system, design.actuators
    source = f" — design file {_md_escape(design.path.name)}" if design.path else ""
    report.text(
        f"{_md_escape(design.description)}{source}, "
        f"workbench {__version__}, python-control {control.__version__}."
    )

    report.heading("The plant and its modes")
    residuals = modes.residuals()
    spin = (
        "no spin rate (a matrices plant)"
        if design.spin_rate is None
        else f"spin rate {design.spin_rate:.10g} rad/s"
    )
    report.text(
        f"{modes.n} coordinates ({_md_escape(', '.join(system.coordinates))}); {spin}. "
        f"Modal analysis residuals: |PᵀMP − I| = "
        f"{residuals.orthonormality:.1e}, |PᵀGP + A|/ω_max = {residuals.decoupling:.1e}."
    )
    report.table(
        "modes",
        modes.to_pandas(),
        "Natural frequencies and the dominant coordinate of each mode (energy shares).",
    )

    progress("comparison: designs and runs")
    comparison = compare(design, modes)
    designs = comparison.designs
    unstable = [
        name for name, item in designs.items() if item.is_linear and unstable_poles(item.poles).size
    ]
    if design.allow_unstable:
        observer_poles = [] if design.observer is None else unstable_poles(design.observer.poles)
        if len(unstable) or len(observer_poles):
            parts = [
                f"{name} (max Re {comparison.metrics.loc[name, 'max real part']:+.3g})"
                for name in unstable
            ]
            if len(observer_poles):
                parts.append(f"the observer (poles {format_poles(observer_poles)})")
            report.text(
                "**Warning: unstable designs.** The design file sets `allow_unstable = "
                f"true`, and these are not asymptotically stable: {', '.join(parts)}. "
                "Their metrics describe a response that does not decay."
            )

    nominal = design.spin_rate
    system_at = lambda rate: design.system(spin_rate=rate)  # noqa: E731
    if nominal is not None:
        progress("spin-rate loci")
        campbell = spin_rate_locus(system_at, np.linspace(0.25 * nominal, 2.0 * nominal, 141))
        report.figure(
            "campbell",
            campbell_figure(campbell, nominal),
            campbell.to_pandas(),
            "Campbell diagram: the open-loop natural frequencies against the rotor "
            "spin rate; the dashed line is the design's spin rate.",
        )

    report.heading("The designs")
    report.text(
        "All designs act through the same physical actuators "
        f"({_md_escape(', '.join(actuators.names))}). `modal_proportional` and `modal_relay` are "
        "the paper's laws (Eqs. 16, 18-19) realized by least squares through the actuators; the "
        "`_observer` variants act on the decoupled observer's estimate (Eq. 24); `lqr` is "
        f"control.lqr with Q = {design.comparison.state_weight:g}·M; `pole_placement` is "
        "control.place at the modal proportional law's poles; `pole_placement_observer` acts "
        "through a coupled observer at the modal observer's poles. Relay laws run as digital "
        "relays sampled every "
        f"{design.comparison.sample_time:g} s."
    )
    for name, table in comparison.pole_tables().items():
        report.table(
            f"poles_{name}",
            table,
            f"Closed-loop poles of {name}"
            + (" (requested where given)." if "requested re" in table else "."),
        )
    if design.observer is not None:
        observer = designs["modal_relay_observer"].observer
        report.table(
            "observer_poles",
            observer.pole_table(),
            "Decoupled observer: eigenvalues of A0 requested and achieved (Sec. VII.C).",
        )
        coupled = designs["pole_placement_observer"].observer
        report.table(
            "coupled_observer_poles",
            coupled.pole_table(),
            "Coupled observer: eigenvalues of A − LC requested and achieved.",
        )

    report.heading("Time responses")
    for signal in ("theta2_dot", "zeta1"):
        if signal in system.state_names:
            row = system.state_names.index(signal)
            report.figure(
                f"response_{signal}",
                comparison_response_figure(comparison, signal),
                _response_data(comparison, signal, lambda r, row=row: r.x[row]),
                f"{signal} of every design from the same initial state, modal designs "
                "left, coupled right (dashed: through an observer).",
            )
    first = actuators.names[0]
    report.figure(
        f"force_{first}",
        comparison_response_figure(comparison, first),
        _response_data(comparison, first, lambda r: r.forces[0]),
        f"Force of actuator {first} for every design.",
    )

    report.heading("Phase planes")
    deadbands = designs["modal_relay"].law.deadbands_for(modes.n)
    switch_points = [
        r.switch_points.assign(design=name)
        for name, r in comparison.responses.items()
        if r.switch_points is not None and len(r.switch_points)
    ]
    report.tables["switch_points"] = (
        pd.concat(switch_points, ignore_index=True)
        if switch_points
        else pd.DataFrame(columns=["time", "mode", "level", "xi", "eta", "design"])
    )
    if not switch_points:
        report.text("The relays never switched: every mode stayed inside its deadband.")
    for mode in (1, 3):
        if mode <= modes.n:
            deadband = float(deadbands[mode - 1])
            report.figure(
                f"phase_plane_{mode}",
                comparison_phase_plane_figure(comparison, mode, deadband),
                _phase_data(comparison, mode),
                f"Phase plane of mode {mode} (ξ{mode}, η{mode}) for every design, the "
                f"relay deadband ±{deadband:g} dotted and the relay switching points "
                "marked (all switching points: data/switch_points.csv).",
            )

    progress("frequency responses")
    report.heading("Frequency responses")
    # a rigid coordinate and an elastic one (the paper's theta1 and zeta1)
    rigid = system.coordinates[0]
    elastic = next((q for q in system.coordinates if q.startswith("zeta")), system.coordinates[-1])
    pairs = [(f"Q_{rigid}", rigid), (f"Q_{elastic}", elastic), (first, elastic)]
    bode = frequency_responses(
        system, actuators, pairs, designs=designs, frequencies=modes.frequencies
    )
    bode_data = bode.to_pandas()
    for source, target in pairs:
        chosen = bode_data[(bode_data["input"] == source) & (bode_data["output"] == target)]
        closed = (
            ""
            if source.startswith("Q_")
            else " (closed loops: a disturbance added at the actuator)"
        )
        report.figure(
            f"bode_{source}_{target}",
            bode_figure(bode, source, target),
            chosen,
            f"Frequency response from {source} to {target}: the open loop and every "
            f"linear closed loop{closed}; modal frequencies dotted.",
        )

    progress("root loci")
    report.heading("Root loci")
    rates = np.linspace(0.0, 2.0, 81)
    ideal = damping_gain_locus(modes, rates)
    realized = damping_gain_locus(modes, rates, realization=designs["modal_proportional"])
    report.figure(
        "locus_damping",
        locus_figure([ideal, realized], "Modal damping gain 2ζω from 0 to 2"),
        pd.concat(
            [
                ideal.to_pandas().assign(locus=ideal.name),
                realized.to_pandas().assign(locus=realized.name),
            ]
        ),
        "Poles of modal proportional control as its rate 2ζω grows from 0 (the "
        "open-loop ±iω_r, ×) to 2 (○): ideal modal forces and forces realized through "
        "the actuators.",
    )
    check = siso_damping_check(modes.frequencies[0], rates)
    report.text(
        f"SISO check: for one mode the damping locus is the root locus of s/(s² + ω²); "
        f"python-control's root_locus_map and the state-space locus agree to {check:.1e}."
    )
    if design.observer is not None:
        scale = observer_gain_locus(
            designs["modal_relay_observer"].observer, np.linspace(0.0, 1.0, 101)
        )
        report.figure(
            "locus_observer",
            locus_figure(scale, "Observer gain scale κ from 0 to 1"),
            scale.to_pandas(),
            "Eigenvalues of A − κB0CA: κ = 0 the open loop (×), κ = 1 the designed observer (○).",
        )
    if nominal is not None:
        closed = [
            spin_rate_locus(system_at, np.linspace(0.5 * nominal, 1.5 * nominal, 61), designs[name])
            for name in ("modal_proportional", "lqr")
        ]
        report.figure(
            "locus_spin_rate",
            locus_figure(closed, "Closed loops over the spin rate"),
            pd.concat([item.to_pandas().assign(locus=item.name) for item in closed]),
            "Closed-loop poles of two fixed designs (designed at the nominal spin "
            "rate) as the plant's spin rate goes from 0.5 to 1.5 times nominal.",
        )
    report.summary["siso_root_locus_gap"] = check
    report.summary["residuals"] = {
        "orthonormality": residuals.orthonormality,
        "decoupling": residuals.decoupling,
    }

    report.heading("Comparison")
    table = comparison.to_pandas()
    metrics = table.drop(columns=["design time [s]"])
    report.table(
        "comparison",
        metrics,
        "Every design from the same initial state over "
        f"{design.simulation.duration:g} s; settling into the band "
        f"{design.comparison.band:g} on every mode's amplitude; energy ∫FᵀF dt, fuel "
        "∫Σ|F_j| dt; spin-rate robustness and spillover columns as in docs/comparison.md.",
    )
    report.text(_findings(metrics, comparison.robustness))
    report.table(
        "realization",
        comparison.realization,
        "What the actuators make of a unit modal force Z_r on each mode (least squares): "
        "lost share, the realized Y_r, Z_r and what lands on other modes.",
    )
    report.table(
        "robustness",
        comparison.robustness.pivot(
            index="design", columns="spin rate error", values="max real part"
        ),
        "Largest real part of the closed-loop poles when the plant's spin rate is "
        "Ω₀(1 + δ), the designs fixed at Ω₀.",
    )
    if len(comparison.reduced):
        report.table(
            "spillover",
            comparison.reduced.set_index("design"),
            "Designs on the lowest modes closed around the full plant: through the modal "
            "filter and through a reduced observer of the velocity sensors.",
        )

    progress("design cost")
    report.heading("Design cost")
    cost = design_cost_table()
    report.table(
        "design_cost",
        cost,
        "Seconds to design on synthetic plants with one actuator "
        "per coordinate (this run; timings vary from run to run). "
        "benchmarks/design_cost.py measures up to n = 500 with control.place too.",
    )
    report.timings["design_cost"] = cost.to_dict(orient="records")
    report.timings["design time [s]"] = table["design time [s]"].to_dict()

    report.heading("The paper's misprints found on the way")
    report.table(
        "misprints",
        pd.DataFrame(MISPRINTS, columns=["where", "as printed", "as implemented", "checked by"]),
        "Misprints and garbled equations of the 1979 print.",
    )

    report.summary.update(
        {
            "design": design.name,
            "spin_rate": design.spin_rate,
            "frequencies": modes.frequencies.tolist(),
            "designs": {
                name: {
                    **{key: _plain(value) for key, value in row.items()},
                    "settled": bool(np.isfinite(row["settling time [s]"])),
                }
                for name, row in metrics.iterrows()
            },
        }
    )
    report.timings["report [s]"] = time.perf_counter() - started
    return report


def _plain(value):
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _figure_png(figure):
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110, metadata={"Software": None})
    return buffer.getvalue()


_MARKDOWN_SPECIAL = set("\\`*_{}[]()#+-.!|<>~&")


def _md_escape(text):
    """`text` as literal Markdown: every punctuation character Markdown could
    read as markup backslash-escaped (CommonMark), newlines as spaces."""
    text = " ".join(str(text).split())
    return "".join(f"\\{c}" if c in _MARKDOWN_SPECIAL else c for c in text)


_MARKDOWN = MarkdownIt("commonmark", {"html": False})


def _render(report, pngs):
    """``(markdown, html)`` of the report.

    Text blocks are Markdown, with every string that comes from the design
    file escaped where it was inserted (`_md_escape`); the HTML renders them
    with markdown-it (raw HTML disabled), and escapes everything else.
    """
    md = [f"# {_md_escape(report.title)}", ""]
    body = [f"<h1>{html.escape(report.title)}</h1>"]
    numbers = {"figure": 0, "table": 0}
    for block in report.blocks:
        kind = block[0]
        if kind == "heading":
            _, level, text = block
            md += [f"{'#' * level} {text}", ""]
            body.append(f"<h{level}>{html.escape(text)}</h{level}>")
        elif kind == "text":
            md += [block[1], ""]
            body.append(_MARKDOWN.render(block[1]).strip())
        elif kind == "table":
            _, name, caption = block
            numbers["table"] += 1
            label = f"Table {numbers['table']}: {caption} (data/{name}.csv)"
            frame = report.tables[name]
            md += [f"*{label}*", "", frame.to_markdown(floatfmt=".5g"), ""]
            body.append(
                f"<figure><figcaption>{html.escape(label)}</figcaption>"
                f"{frame.to_html(float_format=lambda v: f'{v:.5g}', border=0)}</figure>"
            )
        else:
            _, name, caption = block
            numbers["figure"] += 1
            label = f"Figure {numbers['figure']}: {caption} (data/figure_{name}.csv)"
            md += [f"![{caption}](figures/{name}.png)", "", f"*{label}*", ""]
            encoded = base64.b64encode(pngs[name]).decode("ascii")
            body.append(
                f'<figure><img alt="{html.escape(caption)}" '
                f'src="data:image/png;base64,{encoded}"><figcaption>'
                f"{html.escape(label)}</figcaption></figure>"
            )
    style = (
        "body{font-family:sans-serif;max-width:70em;margin:2em auto;line-height:1.4}"
        "table{border-collapse:collapse;font-size:0.85em}td,th{padding:2px 8px;"
        "border-bottom:1px solid #ddd;text-align:right}img{max-width:100%}"
        "figcaption{font-style:italic;margin:0.3em 0}"
    )
    page = (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{html.escape(report.title)}</title><style>{style}</style></head><body>\n"
        + "\n".join(body)
        + "\n</body></html>\n"
    )
    return "\n".join(md), page


def _write_folder(report, folder, progress):
    (folder / "figures").mkdir()
    (folder / "data").mkdir()
    pngs = {}
    progress(f"writing {len(report.figures)} figures")
    for name, (figure, data) in report.figures.items():
        pngs[name] = _figure_png(figure)
        (folder / "figures" / f"{name}.png").write_bytes(pngs[name])
        data.to_csv(folder / "data" / f"figure_{name}.csv", index=False)
    for name, frame in report.tables.items():
        frame.to_csv(folder / "data" / f"{name}.csv")
    markdown, page = _render(report, pngs)
    (folder / "report.md").write_text(markdown, encoding="utf-8")
    (folder / "report.html").write_text(page, encoding="utf-8")
    summary = {"workbench_report": __version__, **report.summary, "timings": report.timings}
    (folder / "summary.json").write_text(
        json.dumps(summary, indent=2, default=_plain), encoding="utf-8"
    )


def write_report(design, out, progress=_progress, *, force=False):
    """Build the report for `design` and write it to the folder `out`, atomically.

    The folder is built beside `out` under a hidden name and swapped in
    atomically (`workbench._output.publish_folder`): `out` holds the earlier
    report or the new one, whole, at every instant. `out` must be new,
    empty, or a folder holding only files an earlier run wrote (its
    manifest lists them); a folder with other files is refused before
    anything is computed, unless `force`, which keeps those files (they
    are carried into the new report folder).

    Raises
    ------
    OutputError
        If `out` cannot be written (its parent is missing or not writable,
        it is a file, a symbolic link, ``.`` or the working folder, or it
        holds files the workbench did not write); nothing is changed.
    DesignFileError
        If the design cannot be used.
    """
    built = []

    def write(folder):
        report = build_report(design, progress)
        _write_folder(report, folder, progress)
        built.append(report)

    publish_folder(out, write, force=force, version=__version__)
    return built[0]
