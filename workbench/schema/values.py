"""Values read the same way by several tables: a choice among names, a list of
distinct choices, a number or an array of numbers.

Each checks one value through `Reader` (the error names the file and the
key path) and returns it.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..display import listed, quoted
from ..io.reader import Reader
from ..types import FloatArray

__all__ = ["choice", "distinct_choices", "scalar_or_numbers"]


def choice(reader: Reader, value: object, key: str, choices: Sequence[str]) -> str:
    """A string that is one of `choices`.

    Parameters
    ----------
    reader : Reader
        Names the file in errors.
    value : object
        The parsed value.
    key : str
        Its key path, for errors.
    choices : sequence of str
        The allowed strings.

    Returns
    -------
    str
    """
    text = reader.string(value, key)
    if text not in choices:
        raise reader.error(
            key, f"expected one of {listed(choices, 12, quote=True)}; got {quoted(text)}"
        )
    return text


def distinct_choices(
    reader: Reader, value: object, key: str, choices: Sequence[str]
) -> tuple[str, ...]:
    """A nonempty list of distinct strings, each one of `choices`.

    Parameters
    ----------
    reader : Reader
        Names the file in errors.
    value : object
        The parsed value.
    key : str
        Its key path, for errors.
    choices : sequence of str
        The allowed strings.

    Returns
    -------
    tuple of str
        The strings, in the file's order.
    """
    given = reader.strings(value, key)
    if not given:
        raise reader.error(key, f"expected at least one of {listed(choices, 12, quote=True)}")
    for item in given:
        if item not in choices:
            raise reader.error(
                key, f"expected some of {listed(choices, 12, quote=True)}; got {quoted(item)}"
            )
    repeated = sorted({item for item in given if given.count(item) > 1})
    if repeated:
        raise reader.error(key, f"repeated: {listed(repeated, quote=True)}")
    return given


def scalar_or_numbers(reader: Reader, value: object, key: str) -> float | FloatArray:
    """A number, or an array of numbers (a TOML array).

    Parameters
    ----------
    reader : Reader
        Names the file in errors.
    value : object
        The parsed value.
    key : str
        Its key path, for errors.

    Returns
    -------
    float or ndarray
        A float for a number, a 1-D array for an array.
    """
    if isinstance(value, list):
        return reader.numbers(value, key)
    return reader.number(value, key)
