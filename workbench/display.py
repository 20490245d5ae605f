"""Short summaries of result objects: their ``__repr__`` and ``_repr_html_``.

At an IPython prompt or in Jupyter a result should say what it is in a line
or two -- its key figures, never its arrays. These helpers format numbers
to four significant figures, shorten long lists of names
(``x1, y1, ..., y15 (30)``), summarize poles ("slowest pole
-0.124±1.66j, worst damping ratio 0.074") and build small HTML tables
whose every cell is escaped (`html.escape`): no scripts, no style sheets.
"""

import html
import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from .types import ArrayLike

__all__ = [
    "MAX_REPR",
    "MAX_ROWS",
    "clip",
    "fmt",
    "fmt_pole",
    "html_grid",
    "html_table",
    "listed",
    "one_line",
    "pole_figures",
    "poles_summary",
    "quoted",
    "short_names",
    "shortened",
]

#: Rows of a table shown before the rest is summed up as "... k more".
MAX_ROWS = 20

#: Real parts closer than this fraction of the largest pole are equal
#: (`pole_figures`).
_TIE_RTOL = 1e-9

#: Longest one-line summary (`one_line`) [characters].
MAX_REPR = 300

#: Most characters of user text (a name, a key, a file's value) that an
#: error message quotes (`quoted`): a 9 MB name must not make a 9 MB line.
MAX_QUOTED = 80

#: Most names that `listed` shows before "... and k more".
MAX_LISTED = 8


def clip(text: object, width: int = 40) -> str:
    """`text` (any value, as a string on one line) cut to `width` characters.

    Parameters
    ----------
    text : object
        Shown as ``str(text)``, its whitespace runs made single spaces.
    width : int
        Most characters kept (the last three ``...`` when cut).

    Returns
    -------
    str
    """
    text = " ".join(str(text).split())
    return text if len(text) <= width else text[: max(width - 3, 1)] + "..."


def _cut(text: str, limit: int) -> tuple[str, int | None]:
    """`text`, or its first ``limit - 1`` characters and "…" with its length."""
    if len(text) <= limit:
        return text, None
    return text[: max(limit - 1, 1)] + "…", len(text)


def shortened(text: object, limit: int = MAX_QUOTED) -> str:
    """User text cut for a message: `text` itself, or if longer than `limit`
    characters its beginning and length, ``aaaa… (9437184 characters)``;
    control characters escaped as `repr` does (the message stays one line).

    Parameters
    ----------
    text : object
        The text (anything else as ``str(text)``).
    limit : int
        Most characters of `text` shown.

    Returns
    -------
    str
        Unquoted (`quoted` quotes it).
    """
    head, length = _cut(text if isinstance(text, str) else str(text), limit)
    head = "".join(c if c.isprintable() else repr(c)[1:-1] for c in head)
    return head if length is None else f"{head} ({length} characters)"


def quoted(text: object, limit: int = MAX_QUOTED) -> str:
    """User text quoted for a message: ``'text'``, or if longer than `limit`
    characters its beginning and length, ``'aaaa…' (9437184 characters)``.

    Every message that echoes what a user gave (a name, a key, a value read
    from a file) quotes it by this function (or `shortened`, `listed`),
    so that the message stays one short line whatever came.

    Parameters
    ----------
    text : object
        The text (anything else as ``str(text)``; `bytes` as their `repr`).
    limit : int
        Most characters of `text` shown.

    Returns
    -------
    str
        The quoted text, its control characters escaped as `repr` does.
    """
    if isinstance(text, bytes):
        text = repr(text)
    head, length = _cut(text if isinstance(text, str) else str(text), limit)
    return repr(head) if length is None else f"{head!r} ({length} characters)"


def listed(
    names: Iterable[object], limit: int = MAX_LISTED, width: int = 40, quote: bool = False
) -> str:
    """Names (user text) for a message, joined by commas: each `shortened`
    (`quoted` if `quote`) to `width` characters, at most `limit` of them
    (then ``"... and k more"``).

    Parameters
    ----------
    names : iterable
        The names.
    limit : int
        Most names listed.
    width : int
        Most characters of each name.
    quote : bool
        Quote each name (`quoted`).

    Returns
    -------
    str
    """
    names = list(names)
    shorten = quoted if quote else shortened
    shown = ", ".join(shorten(name, width) for name in names[:limit])
    return shown + (f", ... and {len(names) - limit} more" if len(names) > limit else "")


def fmt(value: Any, digits: int = 4) -> str:
    """A number to `digits` significant figures (``"0.01207"``, ``"3.837e-05"``).

    None is ``"none"``, NaN ``"nan"``; integers and booleans print whole,
    complex numbers as ``re+imj``; anything else as its clipped text.

    Parameters
    ----------
    value : object
        A number, None, or anything else (shown by `clip`).
    digits : int
        Significant figures.

    Returns
    -------
    str
    """
    if value is None:
        return "none"
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (complex, np.complexfloating)):
        value = complex(value)
        if value.imag == 0:
            return fmt(value.real, digits)
        sign = "-" if value.imag < 0 else "+"
        return f"{fmt(value.real, digits)}{sign}{fmt(abs(value.imag), digits)}j"
    try:
        number = float(value)
    except (TypeError, ValueError):
        return clip(value)
    if math.isnan(number):
        return "nan"
    return f"{number:.{digits}g}"


def fmt_pole(pole: complex, digits: int = 4) -> str:
    """A pole of a conjugate pair as ``re±imj`` (a real pole as ``re``).

    Parameters
    ----------
    pole : complex
        One pole of the pair (the sign of its imaginary part is not shown).
    digits : int
        Significant figures of each part.

    Returns
    -------
    str
    """
    pole = complex(pole)
    if pole.imag == 0:
        return fmt(pole.real, digits)
    return f"{fmt(pole.real, digits)}±{fmt(abs(pole.imag), digits)}j"


def short_names(
    items: Iterable[object], limit: int = 4, width: int = 16, count: bool = True
) -> str:
    """Names joined, shortened beyond `limit`: ``"x1, y1, ..., y15 (30)"``
    (without the count in parentheses if not `count`).

    Parameters
    ----------
    items : iterable
        The names (each shown by `clip`).
    limit : int
        Most names shown in full; beyond it the first two and the last.
    width : int
        Most characters of each name.
    count : bool
        Append the number of names when shortened.

    Returns
    -------
    str
    """
    items = [clip(item, width) for item in items]
    if len(items) <= limit:
        return ", ".join(items)
    return f"{items[0]}, {items[1]}, ..., {items[-1]}" + (f" ({len(items)})" if count else "")


def one_line(head: str, parts: Iterable[str | None], limit: int = MAX_REPR) -> str:
    """``head(part; part; ...)`` on one line of at most `limit` characters
    (the parts cut short if they would make it longer).

    Parameters
    ----------
    head : str
        What comes before the parentheses (a class name).
    parts : iterable of str
        The parts; empty ones (and None) are left out.
    limit : int
        Most characters of the line.

    Returns
    -------
    str
    """
    body = " ".join("; ".join(part for part in parts if part).split())
    room = max(limit - len(head) - 2, 4)
    return f"{head}({clip(body, room)})"


def pole_figures(poles: ArrayLike) -> tuple[complex, float] | tuple[None, None]:
    """``(slowest pole, worst damping ratio)`` of `poles`, or ``(None, None)``.

    The slowest pole is the one with the largest real part (the upper one
    of a pair; of real parts equal to rounding, the lowest frequency);
    damping ratios are ``-Re p / |p|`` (0 at the origin).

    Parameters
    ----------
    poles : array_like
        Complex poles, any shape.

    Returns
    -------
    slowest : complex or None
        None if there are no poles.
    damping : float or None
    """
    poles = np.asarray(poles, dtype=complex).ravel()
    if poles.size == 0:
        return None, None
    magnitude = np.abs(poles)
    tied = poles[poles.real >= poles.real.max() - _TIE_RTOL * magnitude.max()]
    slowest = tied[np.lexsort((-tied.imag, np.abs(tied.imag)))][0]
    damping = -poles.real / np.where(magnitude > 0, magnitude, 1.0)
    return complex(slowest), float(damping.min()) + 0.0  # no -0


def poles_summary(poles: ArrayLike) -> str:
    """``"slowest pole -0.124±1.66j, worst damping ratio 0.074"``.

    Parameters
    ----------
    poles : array_like
        Complex poles, any shape.

    Returns
    -------
    str
        ``"no poles"`` if there are none.
    """
    slowest, damping = pole_figures(poles)
    if slowest is None:
        return "no poles"
    return f"slowest pole {fmt_pole(slowest)}, worst damping ratio {fmt(damping, 3)}"


def _caption(caption: str | None) -> str:
    return "" if caption is None else f"<caption>{html.escape(str(caption))}</caption>"


def html_table(rows: Iterable[tuple[object, object]], caption: str | None = None) -> str:
    """A two-column key/value HTML table; every key and value escaped.

    Parameters
    ----------
    rows : iterable of (key, value)
        Values that are not strings are formatted by `fmt`.
    caption : str, optional
        The table's caption.

    Returns
    -------
    str
        The ``<table>`` element.
    """
    body = "".join(
        f'<tr><th style="text-align:left">{html.escape(str(key))}</th>'
        f"<td>{html.escape(value if isinstance(value, str) else fmt(value))}</td></tr>"
        for key, value in rows
    )
    return f"<table>{_caption(caption)}{body}</table>"


def html_grid(
    columns: Sequence[object],
    rows: Iterable[Sequence[object]],
    caption: str | None = None,
    limit: int = MAX_ROWS,
) -> str:
    """An HTML table with a header row, at most `limit` rows then "... k more".

    Parameters
    ----------
    columns : sequence of str
        The header row.
    rows : sequence of sequences
        One cell per column; cells that are not strings are formatted by `fmt`.
    caption : str, optional
        The table's caption.
    limit : int
        Most rows shown.

    Returns
    -------
    str
        The ``<table>`` element.
    """
    rows = list(rows)
    head = "".join(f"<th>{html.escape(str(column))}</th>" for column in columns)
    body = "".join(
        "<tr>"
        + "".join(
            f"<td>{html.escape(cell if isinstance(cell, str) else fmt(cell))}</td>" for cell in row
        )
        + "</tr>"
        for row in rows[:limit]
    )
    if len(rows) > limit:
        body += f'<tr><td colspan="{len(columns)}">... {len(rows) - limit} more</td></tr>'
    return f"<table>{_caption(caption)}<tr>{head}</tr>{body}</table>"
