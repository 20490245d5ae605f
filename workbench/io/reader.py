"""Reading TOML data files safely: bounded, never blocking, checked key by key.

Design files (and, later, study files) are data: this module reads one
from a regular file of bounded size, parses it with `tomllib`, and offers
`Reader`, whose accessors check each value's kind and range and raise a
`DesignFileError` naming the file and the key path.

Limits (documented in docs/designs.md):

- the file must be a regular file (not a FIFO, a device or a folder) of at
  most `MAX_FILE_BYTES` (10 MB; ``load_design(path, max_bytes=...)``);
- numbers must be finite and, unless zero, of magnitude between
  `MIN_MAGNITUDE` and `MAX_MAGNITUDE` (1e-30 and 1e30): no physical
  quantity in any unit system is outside that range, and products and
  squares of such numbers stay far from overflow;
- strings may not hold control or format characters, nor line or
  paragraph separators (free text may hold newlines and tabs).
"""

import difflib
import math
import os
import stat
import tomllib
import unicodedata
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..checks import described
from ..display import quoted, shortened
from ..errors import ArgumentTypeError, DesignFileError
from ..types import FloatArray

__all__ = ["MAX_FILE_BYTES", "MAX_MAGNITUDE", "MIN_MAGNITUDE", "Reader", "read_toml"]

MAX_FILE_BYTES = 10_000_000
MAX_MAGNITUDE = 1e30
MIN_MAGNITUDE = 1e-30


#: Allowed keys listed in an unknown-key message; more are counted, not listed.
_LISTED_KEYS = 12

#: Most characters of each part of a key path in a message: the parts are
#: names from the file (a law's, an actuator's), of any length.
MAX_KEY_PART = 60


def file_kind(mode: int) -> str:
    """What a file that is not a regular one is, for messages.

    Parameters
    ----------
    mode : int
        Its `os.stat` mode (``st_mode``).

    Returns
    -------
    str
        ``"a folder"``, ``"a FIFO (named pipe)"``, ... or ``"not a regular
        file"``.
    """
    kinds = (
        (stat.S_ISDIR, "a folder"),
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    )
    return next((name for test, name in kinds if test(mode)), "not a regular file")


def read_toml(
    path: str | os.PathLike[str], max_bytes: int = MAX_FILE_BYTES, what: str = "design file"
) -> tuple[dict[str, Any], "Reader"]:
    """Parse the TOML file at `path`: ``(data, reader)``, with the limits above.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    max_bytes : int
        Largest accepted file size [bytes].
    what : str
        What the file is, for messages (``"design file"``).

    Returns
    -------
    data : dict
        The parsed TOML document.
    reader : Reader
        Checks its values, naming the file in its errors.

    Raises
    ------
    ArgumentTypeError
        If `path` is not a str or os.PathLike.
    DesignFileError
        If the file is missing, not a regular file, larger than
        `max_bytes`, not UTF-8, not TOML, or nested too deeply.
    """
    if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)):
        raise ArgumentTypeError(
            f"path must be a str or os.PathLike naming a {what}; got {described(path)}"
        )
    if isinstance(max_bytes, bool) or not isinstance(max_bytes, int) or max_bytes < 1:
        raise ArgumentTypeError(f"max_bytes must be a positive integer; got {max_bytes!r}")
    path = Path(path)
    reader = Reader(path)
    try:
        info = path.stat()
    except FileNotFoundError:
        raise reader.error(None, f"cannot read the {what}: no such file") from None
    except OSError as error:
        raise reader.error(None, f"cannot read the {what}: {error.strerror or error}") from None
    if not stat.S_ISREG(info.st_mode):
        raise reader.error(
            None, f"cannot read the {what}: it is {file_kind(info.st_mode)}, not a regular file"
        )
    if info.st_size > max_bytes:
        raise reader.error(
            None, f"the {what} is {info.st_size:,} bytes; the limit is {max_bytes:,} (max_bytes)"
        )
    try:
        # O_NONBLOCK: should the path have become a FIFO since the stat, opening
        # it does not wait for a writer; fstat below then refuses it
        descriptor = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as error:
        raise reader.error(None, f"cannot read the {what}: {error.strerror or error}") from None
    with os.fdopen(descriptor, "rb") as handle:
        if not stat.S_ISREG(os.fstat(handle.fileno()).st_mode):
            raise reader.error(None, f"cannot read the {what}: not a regular file")
        data = handle.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise reader.error(
            None, f"the {what} is larger than the limit of {max_bytes:,} bytes (max_bytes)"
        )
    try:
        text = data.decode("utf-8-sig")  # a byte-order mark, if any, is not part of the text
    except UnicodeDecodeError as error:
        raise reader.error(
            None, f"cannot read the {what}: not UTF-8 text (byte {error.start})"
        ) from None
    try:
        return tomllib.loads(text), reader
    except tomllib.TOMLDecodeError as error:
        raise reader.error(None, f"not valid TOML: {error}") from None
    except RecursionError:
        raise reader.error(None, "not valid TOML: arrays or tables nested too deeply") from None


def kind_of(value: object) -> str:
    """A short description of a TOML value's kind, for messages.

    Parameters
    ----------
    value : object
        A parsed TOML value.

    Returns
    -------
    str
        ``"a string 'text'"``, ``"a boolean"``, ``"an array"``, ``"a
        table"``, or the type's name.
    """
    names = {str: "a string", bool: "a boolean", list: "an array", dict: "a table"}
    for kind, name in names.items():
        if isinstance(value, kind):
            return f"{name} {quoted(value)}" if kind is str else name
    return type(value).__name__


#: Unicode categories refused in strings: control and format characters (such
#: as the bidirectional overrides that reorder text on screen) and line and
#: paragraph separators.
_REFUSED_CATEGORIES = ("Cc", "Cf", "Zl", "Zp")


def control_character(text: str, allow_newlines: bool) -> str | None:
    """The first character of `text` that strings may not hold, or None.

    Parameters
    ----------
    text : str
        The string to check.
    allow_newlines : bool
        Allow newlines and tabs (free text).

    Returns
    -------
    str or None
        A control or format character, or a line or paragraph separator.
    """
    allowed = "\n\t" if allow_newlines else ""
    return next(
        (c for c in text if unicodedata.category(c) in _REFUSED_CATEGORIES and c not in allowed),
        None,
    )


class Reader:
    """Checks the values of one parsed file, naming the file and key path.

    Parameters
    ----------
    path : pathlib.Path
        The file, named in every error.
    """

    def __init__(self, path: Path) -> None:
        self.path = path

    def error(self, key: str | None, message: str) -> DesignFileError:
        """The error to raise for the value at `key`.

        Parameters
        ----------
        key : str or None
            The key path (``"plant.m[2]"``); None for the file as a whole.
        message : str
            What is wrong.

        Returns
        -------
        DesignFileError
            Its message names the file, then the key.
        """
        where = (
            f"{'.'.join(shortened(part, MAX_KEY_PART) for part in key.split('.'))}: " if key else ""
        )
        return DesignFileError(f"{self.path}: {where}{message}")

    def table(
        self,
        value: object,
        key: str | None,
        required: Sequence[str] = (),
        optional: Sequence[str] = (),
    ) -> dict[str, Any]:
        """`value` as a table with exactly the `required` keys and some
        `optional` ones; unknown keys are named, with close matches.

        Parameters
        ----------
        value : object
            The parsed value.
        key : str or None
            Its key path, for messages (None: the file's top-level table).
        required, optional : sequence of str
            The keys it must and may hold.

        Returns
        -------
        dict
            `value`.
        """
        if not isinstance(value, dict):
            raise self.error(key, f"expected a table; got {kind_of(value)}")
        allowed = [*required, *optional]
        unknown = sorted(set(value) - set(allowed))
        missing = [name for name in required if name not in value]
        problems = []
        if unknown:
            hints = []
            for name in unknown:
                # a close match of a name far longer than any key is no hint
                close = difflib.get_close_matches(str(name)[:MAX_KEY_PART], allowed, n=1)
                hint = f" (did you mean {shortened(close[0], 40)}?)" if close else ""
                hints.append(f"{shortened(name, 40)}{hint}")
            names = [shortened(name, 40) for name in sorted(allowed)]
            if len(names) > _LISTED_KEYS:  # a table by coordinate of a large plant
                names = [*names[:_LISTED_KEYS], f"... ({len(allowed)} in all)"]
            problems.append(f"unknown key(s): {', '.join(hints[:10])}; allowed: {', '.join(names)}")
        if missing:
            problems.append(f"missing required key(s): {', '.join(missing)}")
        if problems:
            raise self.error(key, "; ".join(problems))
        return value

    def string(self, value: object, key: str, text: bool = False) -> str:
        """A string without control characters (`text`: newlines and tabs allowed).

        Parameters
        ----------
        value : object
            The parsed value.
        key : str
            Its key path, for messages.
        text : bool
            Free text: newlines and tabs allowed.

        Returns
        -------
        str
            `value`.
        """
        if not isinstance(value, str):
            raise self.error(key, f"expected a string; got {kind_of(value)}")
        bad = control_character(value, allow_newlines=text)
        if bad is not None:
            raise self.error(key, f"control character {bad!r} in the string; not allowed")
        return value

    def boolean(self, value: object, key: str) -> bool:
        """`value`, checked to be true or false.

        Parameters
        ----------
        value : object
            The parsed value.
        key : str
            Its key path, for messages.

        Returns
        -------
        bool
            `value`.
        """
        if not isinstance(value, bool):
            raise self.error(key, f"expected true or false; got {kind_of(value)}")
        return value

    def number(
        self, value: object, key: str, positive: bool = False, nonzero: bool = False
    ) -> float:
        """A finite float within the magnitude limits (integers accepted).

        Parameters
        ----------
        value : object
            The parsed value.
        key : str
            Its key path, for messages.
        positive : bool
            Refuse zero and negative numbers.
        nonzero : bool
            Refuse zero.

        Returns
        -------
        float
        """
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(key, f"expected a number; got {kind_of(value)}")
        try:
            number = float(value)
        except OverflowError:
            number = math.inf
        if not math.isfinite(number):
            raise self.error(key, f"expected a finite number; got {_short(value)}")
        if number != 0 and not MIN_MAGNITUDE <= abs(number) <= MAX_MAGNITUDE:
            raise self.error(
                key,
                f"expected 0 or a magnitude between {MIN_MAGNITUDE:g} and "
                f"{MAX_MAGNITUDE:g}; got {number:g}",
            )
        if positive and number <= 0:
            raise self.error(key, f"expected a positive number; got {number:g}")
        if nonzero and number == 0:
            raise self.error(key, "expected a nonzero number; got 0")
        return number

    def integer(self, value: object, key: str, low: int, high: int) -> int:
        """`value`, checked to be an integer (not a boolean) from `low` to `high`.

        Parameters
        ----------
        value : object
            The parsed value.
        key : str
            Its key path, for messages.
        low, high : int
            Smallest and largest accepted value.

        Returns
        -------
        int
            `value`.
        """
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise self.error(key, f"expected an integer in {low}..{high}; got {_short(value)}")
        return value

    def numbers(
        self, value: object, key: str, length: int | None = None, positive: bool = False
    ) -> FloatArray:
        """An array of numbers (each as `number`), optionally of `length`.

        Parameters
        ----------
        value : object
            The parsed value.
        key : str
            Its key path, for messages (entries: ``key[i]``).
        length : int, optional
            Required number of entries.
        positive : bool
            Refuse zero and negative numbers.

        Returns
        -------
        ndarray, shape (length,)
        """
        if not isinstance(value, list):
            raise self.error(key, f"expected an array of numbers; got {kind_of(value)}")
        if length is not None and len(value) != length:
            raise self.error(key, f"expected {length} numbers; got {len(value)}")
        return np.array(
            [self.number(v, f"{key}[{i}]", positive=positive) for i, v in enumerate(value)]
        )

    def strings(self, value: object, key: str) -> tuple[str, ...]:
        """An array of strings (each as `string`).

        Parameters
        ----------
        value : object
            The parsed value.
        key : str
            Its key path, for messages (entries: ``key[i]``).

        Returns
        -------
        tuple of str
        """
        if not isinstance(value, list):
            raise self.error(key, f"expected an array of strings; got {kind_of(value)}")
        return tuple(self.string(v, f"{key}[{i}]") for i, v in enumerate(value))

    def matrix(self, value: object, key: str) -> FloatArray:
        """A nonempty array of rows of numbers, all of one length.

        Parameters
        ----------
        value : object
            The parsed value.
        key : str
            Its key path, for messages (rows: ``key[i]``).

        Returns
        -------
        ndarray, shape (rows, columns)
        """
        if not isinstance(value, list) or not value:
            raise self.error(key, f"expected a matrix (array of rows); got {kind_of(value)}")
        rows = [self.numbers(row, f"{key}[{i}]") for i, row in enumerate(value)]
        if len({row.size for row in rows}) != 1:
            raise self.error(key, "rows have different lengths")
        return np.vstack(rows)


def _short(value: object) -> str:
    """A number as read (an int of many digits shortened; `quoted` for text)."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        return f"an integer of {value.bit_length()} bits"
    return shortened(repr(value), 40)
