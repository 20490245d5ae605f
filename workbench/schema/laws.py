"""``[laws]``: the modal laws of a design, each of a kind of the registry.

The keys a law takes are its class's `ModalLaw.design_keys`
(workbench/laws/registry.py); their values are a nonnegative number, or
one per mode.
"""

from __future__ import annotations

import numpy as np

from ..display import quoted
from ..io.reader import Reader
from ..laws.registry import LAWS
from ..types import FloatArray
from .specs import LawSpec
from .values import scalar_or_numbers

__all__ = ["read_laws"]


def read_laws(reader: Reader, table: object, n: int) -> dict[str, LawSpec]:
    """``[laws]``: each ``[laws.<name>]`` of a kind of `LAWS`, with its keys.

    Parameters
    ----------
    reader : Reader
        Names the file in errors.
    table : object
        The parsed ``[laws]`` table.
    n : int
        Number of modes (a per-mode value has n entries).

    Returns
    -------
    dict
        Law name to `LawSpec`, in the file's order.
    """
    laws_table = reader.table(
        table, "laws", optional=tuple(table) if isinstance(table, dict) else ()
    )
    laws: dict[str, LawSpec] = {}
    for name, spec in laws_table.items():
        key = f"laws.{name}"
        kind = spec.get("kind") if isinstance(spec, dict) else None
        # the keys of the kind given; of every kind while the kind is unknown
        keys = (
            LAWS[kind].design_keys
            if isinstance(kind, str) and kind in LAWS
            else tuple(entry for law in LAWS.values() for entry in law.design_keys)
        )
        allowed = sorted({option for entry in keys for option in entry.names})
        reader.table(spec, key, required=("kind",), optional=tuple(allowed))
        kind = reader.string(spec["kind"], f"{key}.kind")
        if kind not in LAWS:
            raise reader.error(
                f"{key}.kind", f"unknown kind {quoted(kind)} (known: {', '.join(LAWS)})"
            )
        values: dict[str, float | FloatArray] = {}
        for entry in LAWS[kind].design_keys:
            given = [option for option in entry.names if option in spec]
            if len(entry.names) > 1 and len(given) != 1:
                raise reader.error(key, f"give exactly one of {' and '.join(entry.names)}")
            chosen = given[0] if given else entry.names[0]
            if chosen not in spec:  # a missing key, reported as the table's
                reader.table(spec, key, required=("kind", chosen), optional=tuple(allowed))
            values[chosen] = _law_values(reader, spec[chosen], f"{key}.{chosen}", n)
            if entry.positive and np.any(np.asarray(values[chosen]) <= 0):
                raise reader.error(
                    f"{key}.{chosen}", f"expected positive values; got {spec[chosen]}"
                )
        laws[name] = LawSpec(kind=kind, values=values)
    return laws


def _law_values(reader: Reader, value: object, key: str, n: int) -> float | FloatArray:
    """A law's nonnegative number, or one per mode."""
    values = _nonnegative_values(reader, value, key)
    if np.ndim(values) == 1 and np.size(values) != n:
        raise reader.error(key, f"expected one number or {n} (one per mode); got {np.size(values)}")
    return values


def _nonnegative_values(reader: Reader, value: object, key: str) -> float | FloatArray:
    """A nonnegative number, or an array of them."""
    values = scalar_or_numbers(reader, value, key)
    if np.any(np.asarray(values) < 0):
        raise reader.error(key, f"expected nonnegative values; got {value}")
    return values
