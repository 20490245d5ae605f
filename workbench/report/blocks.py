"""The report's typed blocks: what a section returns and a renderer reads.

A section builder returns a list of these frozen values, in reading order;
`Report` collects them. Text is Markdown, with every string that comes from
the design file escaped where it was inserted (`md_escape`).
"""

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any, TypeAlias

import pandas as pd
from matplotlib.figure import Figure as MatplotlibFigure

from ..display import clip, html_grid, one_line

__all__ = ["Block", "Data", "Figure", "Heading", "Report", "Table", "Text", "md_escape"]

_MARKDOWN_SPECIAL = set("\\`*_{}[]()#+-.!|<>~&")


def md_escape(text: object) -> str:
    """`text` as literal Markdown: every punctuation character Markdown could
    read as markup backslash-escaped (CommonMark), newlines as spaces.

    Parameters
    ----------
    text : object
        Any value (its `str`), typically a string from the design file.

    Returns
    -------
    str
    """
    text = " ".join(str(text).split())
    return "".join(f"\\{c}" if c in _MARKDOWN_SPECIAL else c for c in text)


@dataclass(frozen=True)
class Heading:
    """A section heading (level 2 by default).

    Parameters
    ----------
    text : str
        Plain text (escaped by each renderer).
    level : int
        The heading's level (1 is the report's title).
    """

    text: str
    level: int = 2


@dataclass(frozen=True)
class Text:
    """A paragraph of Markdown.

    Parameters
    ----------
    markdown : str
        The paragraph, strings from the design file escaped (`md_escape`).
    """

    markdown: str


@dataclass(frozen=True, eq=False)
class Table:
    """A table, written as ``data/<name>.csv`` and shown with `caption`
    (`folded`: behind a summary line the reader opens; numbers with `digits`
    significant figures).

    Parameters
    ----------
    name : str
        The file name's stem.
    frame : pandas.DataFrame
        The table (its index shown where it has a name).
    caption : str
        Markdown.
    folded : bool
        Shown behind a summary line (HTML ``<details>``).
    digits : int
        Significant figures of the numbers shown.
    """

    name: str
    frame: pd.DataFrame = field(repr=False)
    caption: str
    folded: bool = False
    digits: int = 4


@dataclass(frozen=True, eq=False)
class Data:
    """A table written as ``data/<name>.csv`` only, not shown.

    Parameters
    ----------
    name : str
        The file name's stem.
    frame : pandas.DataFrame
        The table.
    """

    name: str
    frame: pd.DataFrame = field(repr=False)


@dataclass(frozen=True, eq=False)
class Figure:
    """A figure, written as ``figures/<name>.png`` with its data as
    ``data/figure_<name>.csv``.

    Parameters
    ----------
    name : str
        The file names' stem.
    figure : matplotlib.figure.Figure
        The figure.
    data : pandas.DataFrame
        What it draws.
    caption : str
        Markdown.
    """

    name: str
    figure: MatplotlibFigure = field(repr=False)
    data: pd.DataFrame = field(repr=False)
    caption: str


#: What a section builder returns a list of.
Block: TypeAlias = Heading | Text | Table | Data | Figure


@dataclass(eq=False)
class Report:
    """An ordered report: its blocks, and the headline numbers.

    Attributes
    ----------
    title : str
        Plain text (escaped by each renderer).
    blocks : list of Block
        `Heading`, `Text`, `Table`, `Data` and `Figure` values in reading order.
    data : dict
        Tables written to ``data/`` without being shown (name to DataFrame).
    summary : dict
        The headline numbers, written as ``summary.json``.
    timings : dict
        Run-dependent numbers (seconds), kept apart from the rest.
    matlab : dict
        Variables of ``controllers.mat`` (`scipy.io.savemat`; empty: no file).
    """

    title: str
    blocks: list[Block] = field(default_factory=list)
    data: dict[str, pd.DataFrame] = field(default_factory=dict)
    summary: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, object] = field(default_factory=dict)
    matlab: dict[str, Any] = field(default_factory=dict)

    @property
    def tables(self) -> dict[str, pd.DataFrame]:
        """Name to DataFrame of every table, shown or not."""
        written = {
            block.name: block.frame for block in self.blocks if isinstance(block, (Table, Data))
        }
        return {**written, **self.data}

    @property
    def figures(self) -> dict[str, tuple[MatplotlibFigure, pd.DataFrame]]:
        """Name to (matplotlib Figure, data DataFrame) of every figure."""
        return {
            block.name: (block.figure, block.data)
            for block in self.blocks
            if isinstance(block, Figure)
        }

    @property
    def headings(self) -> list[str]:
        """The text of every heading, in reading order."""
        return [block.text for block in self.blocks if isinstance(block, Heading)]

    def extend(self, blocks: Iterable[Block]) -> None:
        """Append `blocks` (a section's) in their order.

        Parameters
        ----------
        blocks : iterable of Block
            `Heading`, `Text`, `Table`, `Data` and `Figure` values.
        """
        self.blocks.extend(blocks)

    def __repr__(self) -> str:
        return one_line(
            "Report",
            [
                f"{clip(self.title, 60)!r}: {len(self.headings)} sections, {len(self.tables)} "
                f"tables, {len(self.figures)} figures"
            ],
        )

    def _sections(self) -> list[tuple[str, int, int]]:
        """``[(heading, tables, figures), ...]`` in reading order (blocks
        before the first heading under ``"(top)"``)."""
        sections: list[tuple[str, int, int]] = []
        for block in self.blocks:
            if isinstance(block, Heading):
                sections.append((block.text, 0, 0))
                continue
            if not sections:
                sections.append(("(top)", 0, 0))
            text, tables, figures = sections[-1]
            if isinstance(block, Table):
                sections[-1] = (text, tables + 1, figures)
            elif isinstance(block, Figure):
                sections[-1] = (text, tables, figures + 1)
        if sections and sections[0] == ("(top)", 0, 0):
            del sections[0]  # text before the first heading: nothing to count
        return sections

    def _repr_html_(self) -> str:
        rows = [[clip(text, 80), tables, figures] for text, tables, figures in self._sections()]
        caption = (
            f"Report {clip(self.title, 80)}: {len(self.headings)} sections, "
            f"{len(self.tables)} tables, {len(self.figures)} figures"
        )
        return html_grid(["section", "tables shown", "figures"], rows, caption=caption, limit=30)
