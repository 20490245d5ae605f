"""Tables as a reader sees them: formatted cells, column groups, footnotes.

`format_table` turns a DataFrame into a header and rows of strings: numbers
at four significant figures with one notation per column (fixed, or
scientific where the column holds magnitudes below 1e-3 or from 1e5 up, or
spans three decades, so that no value loses its figures),
booleans as yes/no, "not settled" where a settling time is NaN and an em
dash where a value does not apply (with the footnote that says so), and no
pandas index column unless the index means something (it has a name).
`column_groups` splits a wide table into groups that fit a page, the first
column repeated in each.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..types import FloatArray

__all__ = ["FormattedTable", "column_groups", "format_table", "pole_text"]

#: Characters a column group may take (about a page's width): wider tables are
#: split into groups, the first column repeated in each.
GROUP_WIDTH = 140

#: Header cells wrap after this many characters (they are wrapped on the page).
HEADER_WRAP = 14

NOT_APPLICABLE = "—"
NOT_SETTLED = "not settled"
FOOTNOTE = (
    f"{NOT_APPLICABLE}: not applicable to that row (for instance a relay has no poles, a "
    "coupled design no realization residual)."
)


@dataclass(frozen=True)
class FormattedTable:
    """A table as strings: ``header`` (one row), ``rows``, which columns
    hold numbers, and the footnotes its cells need.

    Attributes
    ----------
    header : tuple of str
        The column names (the index's first, where it is shown).
    rows : tuple of tuple of str
        The cells, row by row.
    numeric : tuple of bool
        Per column: it holds numbers (right-aligned).
    footnotes : tuple of str
        What the cells' marks mean (the em dash of `NOT_APPLICABLE`).
    """

    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    numeric: tuple[bool, ...]
    footnotes: tuple[str, ...]


def _notation(values: FloatArray, digits: int = 4) -> Callable[[float], str]:
    """A formatter for one numeric column (`digits` significant figures of its
    largest value, one notation for the whole column)."""
    finite = values[np.isfinite(values)]
    if finite.size and np.all(finite == np.round(finite)) and np.abs(finite).max() < 1e15:
        return lambda v: f"{int(v):d}"
    magnitudes = np.abs(finite[finite != 0])
    if magnitudes.size and (
        magnitudes.min() < 1e-3
        or magnitudes.max() >= 1e5
        or magnitudes.max() >= 1e3 * magnitudes.min()
    ):
        return lambda v: f"{v:.{digits - 1}e}"
    largest = magnitudes.max() if magnitudes.size else 1.0
    decimals = max(0, digits - 1 - math.floor(math.log10(largest)))
    return lambda v: f"{v:.{decimals}f}"


def pole_text(pole: complex) -> str:
    """``"−0.1241 ± 1.669j"`` for a pole of a conjugate pair, ``"−0.5"`` for a real one.

    Parameters
    ----------
    pole : complex
        A pole (of the upper half-plane, for a pair).

    Returns
    -------
    str
    """
    pole = complex(pole)
    text = f"{pole.real:.4g}" if pole.imag == 0 else f"{pole.real:.4g} ± {abs(pole.imag):.4g}j"
    return text.replace("-", "−")


def format_table(frame: pd.DataFrame, digits: int = 4) -> FormattedTable:
    """The cells of `frame` as strings (see the module); numbers with
    `digits` significant figures.

    Parameters
    ----------
    frame : pandas.DataFrame
        The table (its index shown where it has a name, or is not a
        `pandas.RangeIndex`).
    digits : int
        Significant figures of the largest value of each numeric column.

    Returns
    -------
    FormattedTable
    """
    named = frame.index.name is not None or not isinstance(frame.index, pd.RangeIndex)
    data = frame.reset_index() if named else frame
    header = tuple("" if column is None else str(column) for column in data.columns)
    columns: list[list[str]] = []
    numeric: list[bool] = []
    used: set[str] = set()
    for name in data.columns:
        series = data[name]
        is_number = pd.api.types.is_numeric_dtype(series) and not pd.api.types.is_bool_dtype(series)
        numeric.append(is_number)
        if pd.api.types.is_bool_dtype(series):
            columns.append(["yes" if value else "no" for value in series])
            continue
        if not is_number:
            columns.append(["" if value is None else str(value) for value in series])
            continue
        values = series.to_numpy(dtype=float)
        formatter = _notation(values, digits)
        cells = []
        for value in values:
            if np.isnan(value):
                settling = "settling" in str(name)
                cells.append(NOT_SETTLED if settling else NOT_APPLICABLE)
                used.add("settled" if settling else "applicable")
            elif np.isinf(value):
                cells.append("∞" if value > 0 else "−∞")
            else:
                cells.append(formatter(value).replace("-", "−"))
        columns.append(cells)
    rows = tuple(tuple(column[i] for column in columns) for i in range(len(data)))
    notes = (FOOTNOTE,) if "applicable" in used else ()
    return FormattedTable(header=header, rows=rows, numeric=tuple(numeric), footnotes=notes)


def _width(table: FormattedTable, column: int) -> int:
    header = table.header[column]
    head = min(len(header), HEADER_WRAP) if " " in header else len(header)
    return max([head, *(len(row[column]) for row in table.rows)]) + 2


def column_groups(table: FormattedTable, width: int = GROUP_WIDTH) -> list[FormattedTable]:
    """`table` split into tables of at most about `width` characters, each
    with the first column (the row names) repeated.

    Parameters
    ----------
    table : FormattedTable
    width : int
        The characters a group may take.

    Returns
    -------
    list of FormattedTable
        `table` itself if it fits.
    """
    widths = [_width(table, column) for column in range(len(table.header))]
    if sum(widths) <= width:
        return [table]
    groups: list[list[int]] = []
    current: list[int] = []
    used = widths[0]
    for column in range(1, len(widths)):
        if current and used + widths[column] > width:
            groups.append(current)
            current, used = [], widths[0]
        current.append(column)
        used += widths[column]
    groups.append(current)
    return [
        FormattedTable(
            header=tuple(table.header[i] for i in (0, *chosen)),
            rows=tuple(tuple(row[i] for i in (0, *chosen)) for row in table.rows),
            numeric=tuple(table.numeric[i] for i in (0, *chosen)),
            footnotes=table.footnotes,
        )
        for chosen in groups
    ]
