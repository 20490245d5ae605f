"""Renderers of a `Report`: Markdown, a self-contained HTML page, and files.

`render_markdown` and `render_html` read the same blocks; `write_folder`
writes ``report.md``, ``report.html``, ``figures/*.png``, ``data/*.csv``
and ``summary.json`` into a folder (`write_report` publishes it atomically).

The HTML page is one file with no outside loads: a table of contents, text
rendered from Markdown by markdown-it (raw HTML disabled), tables formatted
by `workbench.report.tables` (four significant figures, one notation per
column, wide tables split into column groups, each scrolled inside its own
box with the first column kept visible, never widening the page), figures
embedded as PNG, and a print style sheet.
"""

import base64
import html
import io
import json
import math
import multiprocessing
import os
import re
import sys
import threading
import warnings
from collections.abc import Iterator, Mapping
from multiprocessing.connection import Connection
from pathlib import Path

import pandas as pd
from markdown_it import MarkdownIt
from matplotlib.figure import Figure as MatplotlibFigure

from .. import __version__
from ..drawing import figure_png
from ..progress import ProgressLike
from .blocks import Block, Figure, Heading, Report, Table, Text, md_escape
from .tables import column_groups, format_table

__all__ = ["figure_png", "matlab_file", "render_html", "render_markdown", "write_folder"]

_MARKDOWN = MarkdownIt("commonmark", {"html": False})


def matlab_file(variables: Mapping[str, object]) -> bytes:
    """A MATLAB 5 file of `variables` (`scipy.io.savemat`) with a fixed header
    text: scipy writes the time into it, and the same report must be the
    same bytes (loaders read only the header's version and byte order).

    Parameters
    ----------
    variables : mapping
        Variable name to value, as `scipy.io.savemat` takes them.

    Returns
    -------
    bytes
    """
    import scipy.io

    buffer = io.BytesIO()
    scipy.io.savemat(buffer, dict(variables), long_field_names=True)
    data = bytearray(buffer.getvalue())
    text = f"MATLAB 5.0 MAT-file, written by workbench {__version__}".encode("ascii")
    data[:116] = text.ljust(116, b" ")  # the descriptive text; then offsets, version, order
    return bytes(data)


def _slug(text: str, taken: set[str]) -> str:
    base = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "section"
    slug, number = base, 2
    while slug in taken:
        slug, number = f"{base}-{number}", number + 1
    taken.add(slug)
    return slug


def _numbered(report: Report) -> Iterator[tuple[Block, str]]:
    """``(block, label)`` pairs: tables and figures numbered in order (the
    other blocks' label empty)."""
    counts = {"Table": 0, "Figure": 0}
    for block in report.blocks:
        label = ""
        if isinstance(block, Table):
            counts["Table"] += 1
            label = f"Table {counts['Table']}: {block.caption} (data/{block.name}.csv)"
        elif isinstance(block, Figure):
            counts["Figure"] += 1
            label = f"Figure {counts['Figure']}: {block.caption} (data/figure_{block.name}.csv)"
        yield block, label


def _markdown_cell(text: str) -> str:
    return text.replace("|", "\\|")


def _markdown_table(frame: pd.DataFrame, digits: int) -> list[str]:
    lines = []
    formatted = format_table(frame, digits)
    for group in column_groups(formatted):
        lines.append("| " + " | ".join(_markdown_cell(cell) for cell in group.header) + " |")
        lines.append("|" + "|".join("---:" if number else "---" for number in group.numeric) + "|")
        lines += [
            "| " + " | ".join(_markdown_cell(cell) for cell in row) + " |" for row in group.rows
        ]
        lines.append("")
    lines += [f"{note}" for note in formatted.footnotes]
    return lines


def render_markdown(report: Report) -> str:
    """The report as Markdown (figures linked from ``figures/``).

    Parameters
    ----------
    report : Report

    Returns
    -------
    str
        The text of ``report.md``.
    """
    lines = [f"# {md_escape(report.title)}", ""]
    for block, label in _numbered(report):
        if isinstance(block, Heading):
            lines += [f"{'#' * block.level} {block.text}", ""]
        elif isinstance(block, Text):
            lines += [block.markdown, ""]
        elif isinstance(block, Table):
            lines += [f"*{label}*", "", *_markdown_table(block.frame, block.digits), ""]
        elif isinstance(block, Figure):
            lines += [f"![{block.caption}](figures/{block.name}.png)", "", f"*{label}*", ""]
    return "\n".join(lines)


_STYLE = """
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;max-width:60rem;margin:2rem auto;
padding:0 1rem;line-height:1.45;color:#222}
h1{font-size:1.7rem;margin-bottom:.3rem}h2{margin-top:2.2rem;border-bottom:1px solid #ddd}
nav.toc{background:#f6f7f9;border:1px solid #e2e4e8;padding:.5rem 1rem;margin:1rem 0}
nav.toc ol{margin:.2rem 0;padding-left:1.4rem;columns:2}
figure{margin:1.2rem 0}figcaption{font-style:italic;font-size:.92rem;margin:.3rem 0}
img{max-width:100%;height:auto;display:block}
.scroll{overflow-x:auto;max-width:100%;display:inline-block;vertical-align:top;
border:1px solid #eee;margin:0 0 .5rem}
table{border-collapse:collapse;font-size:.85rem;font-variant-numeric:tabular-nums}
th,td{padding:.2rem .55rem;border-bottom:1px solid #e6e6e6;white-space:nowrap;text-align:left}
th{white-space:normal;max-width:8rem;vertical-align:bottom}
td.num,th.num{text-align:right}
thead th{background:#f6f7f9;position:sticky;top:0}
th:first-child,td:first-child{position:sticky;left:0;background:#fff;text-align:left;
border-right:1px solid #e6e6e6}
thead th:first-child{background:#f6f7f9}
.notes{font-size:.85rem;color:#555;margin:.2rem 0}
details{margin:.8rem 0}summary{cursor:pointer;font-style:italic}
code{font-size:.9em;background:#f3f3f3;padding:0 .2em;border-radius:3px}
@media print{body{max-width:none}nav.toc ol{columns:1}.scroll{overflow:visible;border:none}
th:first-child,td:first-child,thead th{position:static}figure{break-inside:avoid}}
"""


def _breakable(markup: str) -> str:
    """`markup` with a line-break opportunity (``<wbr>``) after each
    underscore of its text, and each dot before a letter: a header
    ``modal_proportional_observer`` or ``metric.lqr.fuel`` wraps between its
    words, never inside one (nor inside a number such as 0.05)."""
    parts = re.split(r"(<[^>]*>)", markup)
    return "".join(
        part if part.startswith("<") else re.sub(r"(_|\.(?=[A-Za-z]))", r"\1<wbr>", part)
        for part in parts
    )


def _html_cell(cell: str, number: bool, tag: str) -> str:
    """A cell: numbers as text, words as inline Markdown (code spans);
    headers break only between words (`_breakable`)."""
    text = html.escape(cell) if number else _MARKDOWN.renderInline(cell)
    if tag == "th":
        text = _breakable(text)
    return f'<{tag} class="num">{text}</{tag}>' if number else f"<{tag}>{text}</{tag}>"


def _html_table(frame: pd.DataFrame, digits: int) -> str:
    formatted = format_table(frame, digits)
    parts = []
    for group in column_groups(formatted):
        head = "".join(
            _html_cell(cell, number, "th")
            for cell, number in zip(group.header, group.numeric, strict=True)
        )
        rows = [
            "<tr>"
            + "".join(
                _html_cell(cell, number, "td")
                for cell, number in zip(row, group.numeric, strict=True)
            )
            + "</tr>"
            for row in group.rows
        ]
        parts.append(
            f'<div class="scroll"><table><thead><tr>{head}</tr></thead><tbody>'
            + "".join(rows)
            + "</tbody></table></div>"
        )
    notes = "".join(f'<p class="notes">{html.escape(note)}</p>' for note in formatted.footnotes)
    return "".join(parts) + notes


def _inline(text: str) -> str:
    """A caption (Markdown: code spans, escapes) as inline HTML."""
    return _MARKDOWN.renderInline(text)


def render_html(report: Report, pngs: Mapping[str, bytes]) -> str:
    """One self-contained HTML page (see the module).

    Parameters
    ----------
    report : Report
    pngs : mapping
        Figure name to its PNG bytes (`figure_png`), embedded in the page.

    Returns
    -------
    str
        The text of ``report.html``.
    """
    taken: set[str] = set()
    toc: list[str] = []
    body: list[str] = []
    for block, label in _numbered(report):
        if isinstance(block, Heading):
            slug = _slug(block.text, taken)
            toc.append(f'<li><a href="#{slug}">{html.escape(block.text)}</a></li>')
            body.append(f'<h{block.level} id="{slug}">{html.escape(block.text)}</h{block.level}>')
        elif isinstance(block, Text):
            body.append(_MARKDOWN.render(block.markdown).strip())
        elif isinstance(block, Table):
            table = _html_table(block.frame, block.digits)
            if block.folded:
                body.append(f"<details><summary>{_inline(label)}</summary>{table}</details>")
            else:
                body.append(f"<figure><figcaption>{_inline(label)}</figcaption>{table}</figure>")
        elif isinstance(block, Figure):
            encoded = base64.b64encode(pngs[block.name]).decode("ascii")
            alt = html.escape(re.sub(r"[`*\\]", "", block.caption), quote=True)
            body.append(
                f'<figure><img alt="{alt}" src="data:image/png;base64,{encoded}">'
                f"<figcaption>{_inline(label)}</figcaption></figure>"
            )
    nav = f'<nav class="toc"><strong>Contents</strong><ol>{"".join(toc)}</ol></nav>' if toc else ""
    title = html.escape(report.title)
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{title}</title><style>{_STYLE}</style></head><body>\n"
        f"<h1>{title}</h1>\n{nav}\n" + "\n".join(body) + "\n</body></html>\n"
    )


def plain(value: object) -> object:
    """A JSON-ready number: numpy scalars as Python ones, NaN and inf as None.

    Parameters
    ----------
    value : object
        A number (numpy or Python), or any other value (returned as is).

    Returns
    -------
    object
        The Python number, None for NaN and inf.
    """
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


#: Fewest figures worth a helper process.
_HELPER_FIGURES = 4

#: Seconds the helper may go without sending a figure before it is stopped
#: and its figures drawn here.
_HELPER_PATIENCE = 300.0

FigureData = tuple[MatplotlibFigure, pd.DataFrame]


def _figure_files(figure: MatplotlibFigure, data: pd.DataFrame) -> tuple[bytes, str]:
    """A figure's PNG and its data's CSV text."""
    return figure_png(figure), data.to_csv(index=False)


def _draw_for(connection: Connection, figures: Mapping[str, FigureData], names: list[str]) -> None:
    """The helper's work: each figure's files sent back as drawn (nothing on disk)."""
    for name in names:
        connection.send((name, *_figure_files(*figures[name])))
    connection.close()


class _FigureHelper:
    """A forked process drawing some of the figures beside this one (drawing
    is most of a report's writing, and each figure is drawn alone); it sends
    the files back through a pipe and this process writes them."""

    def __init__(self, figures: Mapping[str, FigureData], names: list[str]) -> None:
        for stream in (sys.stdout, sys.stderr):  # or the child would flush a copy of them
            stream.flush()
        context = multiprocessing.get_context("fork")  # the child has the figures already
        self.names = names
        self.receiver, sender = context.Pipe(duplex=False)
        self.process = context.Process(target=_draw_for, args=(sender, figures, names))
        self.process.daemon = True
        with warnings.catch_warnings():
            # Python 3.12 warns of fork beside other threads; the only one allowed here is
            # tqdm's monitor (`_figure_helper`), and the child only draws, sends and exits
            warnings.filterwarnings("ignore", category=DeprecationWarning, message=".*fork")
            self.process.start()
        sender.close()

    def results(self) -> Iterator[tuple[str, bytes, str]]:
        """The helper's figures as they come; stops early if it dies or falls
        silent for `_HELPER_PATIENCE` seconds (it is then stopped)."""
        for _ in self.names:
            try:
                if not self.receiver.poll(_HELPER_PATIENCE):
                    self.process.terminate()
                    break
                yield self.receiver.recv()
            except (EOFError, OSError):
                break
        self.receiver.close()
        self.process.join()


def _figure_helper(figures: Mapping[str, FigureData], names: list[str]) -> _FigureHelper | None:
    """A `_FigureHelper` for `names`, or None where there is one core, few
    figures, no ``fork``, or no process to be had."""
    others = [
        thread
        for thread in threading.enumerate()
        if thread is not threading.main_thread() and type(thread).__name__ != "TMonitor"
    ]
    if (
        len(figures) < _HELPER_FIGURES
        or (os.cpu_count() or 1) < 2
        or "fork" not in multiprocessing.get_all_start_methods()
        or multiprocessing.current_process().daemon  # a daemon may not have children
        or others  # a fork beside other threads (Dask's, a notebook's) could deadlock
    ):
        return None
    try:
        return _FigureHelper(figures, names)
    except OSError:
        return None


def _write_figure(folder: Path, name: str, png: bytes, csv: str) -> None:
    (folder / "figures" / f"{name}.png").write_bytes(png)
    (folder / "data" / f"figure_{name}.csv").write_text(csv, encoding="utf-8")


def write_folder(report: Report, folder: Path, progress: ProgressLike) -> None:
    """Every file of the report into the (empty) `folder`.

    Parameters
    ----------
    report : Report
    folder : pathlib.Path
        An existing, empty folder.
    progress : Progress
        Shows the writing of the figures (`workbench.progress.Progress`, or
        `workbench.progress.QUIET`).
    """
    (folder / "figures").mkdir()
    (folder / "data").mkdir()
    figures = report.figures
    progress("writing", total=len(figures), unit="figure")
    names = list(figures)
    # the busiest figures first, dealt in turn: half the drawing each
    dealt = sorted(names, key=lambda name: -len(figures[name][0].axes))
    helper = _figure_helper(figures, dealt[1::2])
    pngs: dict[str, bytes] = {}
    for name in dealt[0::2] if helper is not None else dealt:
        png, csv = _figure_files(*figures[name])
        _write_figure(folder, name, png, csv)
        pngs[name] = png
        progress.advance()
    if helper is not None:
        for name, png, csv in helper.results():
            _write_figure(folder, name, png, csv)
            pngs[name] = png
            progress.advance()
        for name in dealt[1::2]:  # what a failed helper did not draw, drawn here
            if name not in pngs:
                png, csv = _figure_files(*figures[name])
                _write_figure(folder, name, png, csv)
                pngs[name] = png
                progress.advance()
    pngs = {name: pngs[name] for name in names}  # the report's order
    for name, frame in report.tables.items():
        frame.to_csv(folder / "data" / f"{name}.csv")
    if report.matlab:
        (folder / "controllers.mat").write_bytes(matlab_file(report.matlab))
    (folder / "report.md").write_text(render_markdown(report), encoding="utf-8")
    (folder / "report.html").write_text(render_html(report, pngs), encoding="utf-8")
    summary = {"workbench_report": __version__, **report.summary, "timings": report.timings}
    (folder / "summary.json").write_text(
        json.dumps(summary, indent=2, default=plain), encoding="utf-8"
    )
    progress.close()
