"""Renderers of a `Report`: Markdown, a self-contained HTML page, and files.

`render_markdown` and `render_html` read the same blocks; `write_folder`
writes ``report.md``, ``report.html``, ``figures/*.png``, ``data/*.csv``
and ``summary.json`` into a folder (`write_report` publishes it atomically).
"""

import base64
import html
import io
import json
import math

from markdown_it import MarkdownIt

from .. import __version__
from .blocks import Figure, Heading, Table, Text, md_escape

__all__ = ["figure_png", "render_html", "render_markdown", "write_folder"]

_MARKDOWN = MarkdownIt("commonmark", {"html": False})

#: Resolution of the PNG figures.
DPI = 110


def figure_png(figure):
    """A figure as PNG bytes (no timestamp: the same figure, the same bytes)."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=DPI, metadata={"Software": None})
    return buffer.getvalue()


def _numbered(report):
    """``(block, label)`` pairs: tables and figures numbered in order."""
    counts = {"Table": 0, "Figure": 0}
    for block in report.blocks:
        label = None
        if isinstance(block, Table):
            counts["Table"] += 1
            label = f"Table {counts['Table']}: {block.caption} (data/{block.name}.csv)"
        elif isinstance(block, Figure):
            counts["Figure"] += 1
            label = f"Figure {counts['Figure']}: {block.caption} (data/figure_{block.name}.csv)"
        yield block, label


def render_markdown(report):
    """The report as Markdown (figures linked from ``figures/``)."""
    lines = [f"# {md_escape(report.title)}", ""]
    for block, label in _numbered(report):
        if isinstance(block, Heading):
            lines += [f"{'#' * block.level} {block.text}", ""]
        elif isinstance(block, Text):
            lines += [block.markdown, ""]
        elif isinstance(block, Table):
            lines += [f"*{label}*", "", block.frame.to_markdown(floatfmt=".5g"), ""]
        else:
            lines += [f"![{block.caption}](figures/{block.name}.png)", "", f"*{label}*", ""]
    return "\n".join(lines)


_STYLE = (
    "body{font-family:sans-serif;max-width:70em;margin:2em auto;line-height:1.4}"
    "table{border-collapse:collapse;font-size:0.85em}td,th{padding:2px 8px;"
    "border-bottom:1px solid #ddd;text-align:right}img{max-width:100%}"
    "figcaption{font-style:italic;margin:0.3em 0}"
)


def render_html(report, pngs):
    """One self-contained HTML page: figures embedded, no outside loads.

    Text blocks are Markdown rendered by markdown-it with raw HTML disabled;
    everything else is escaped.
    """
    body = [f"<h1>{html.escape(report.title)}</h1>"]
    for block, label in _numbered(report):
        if isinstance(block, Heading):
            body.append(f"<h{block.level}>{html.escape(block.text)}</h{block.level}>")
        elif isinstance(block, Text):
            body.append(_MARKDOWN.render(block.markdown).strip())
        elif isinstance(block, Table):
            table = block.frame.to_html(float_format=lambda v: f"{v:.5g}", border=0)
            body.append(f"<figure><figcaption>{html.escape(label)}</figcaption>{table}</figure>")
        else:
            encoded = base64.b64encode(pngs[block.name]).decode("ascii")
            body.append(
                f'<figure><img alt="{html.escape(block.caption)}" '
                f'src="data:image/png;base64,{encoded}"><figcaption>'
                f"{html.escape(label)}</figcaption></figure>"
            )
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{html.escape(report.title)}</title><style>{_STYLE}</style></head><body>\n"
        + "\n".join(body)
        + "\n</body></html>\n"
    )


def plain(value):
    """A JSON-ready number: numpy scalars as Python ones, NaN and inf as None."""
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_folder(report, folder, progress):
    """Every file of the report into the (empty) `folder`."""
    (folder / "figures").mkdir()
    (folder / "data").mkdir()
    pngs = {}
    figures = report.figures
    progress(f"writing {len(figures)} figures")
    for name, (figure, data) in figures.items():
        pngs[name] = figure_png(figure)
        (folder / "figures" / f"{name}.png").write_bytes(pngs[name])
        data.to_csv(folder / "data" / f"figure_{name}.csv", index=False)
    for name, frame in report.tables.items():
        frame.to_csv(folder / "data" / f"{name}.csv")
    (folder / "report.md").write_text(render_markdown(report), encoding="utf-8")
    (folder / "report.html").write_text(render_html(report, pngs), encoding="utf-8")
    summary = {"workbench_report": __version__, **report.summary, "timings": report.timings}
    (folder / "summary.json").write_text(
        json.dumps(summary, indent=2, default=plain), encoding="utf-8"
    )
