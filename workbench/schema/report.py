"""``[report]``: which signals, modes, frequency responses and loci the report
shows; every key optional (the report derives what is not given).
"""

from __future__ import annotations

from ..display import listed
from ..io.reader import Reader
from ..plant import Actuators
from ..plant.coordinates import Coordinates
from .specs import ReportSpec

__all__ = ["read_report"]


def _range(
    reader: Reader, table: dict[str, object], key: str, positive_low: bool = False
) -> tuple[float, float] | None:
    """``report.<key> = [low, high]`` with ``0 <= low < high`` (or ``0 < low``), if given."""
    if key not in table:
        return None
    low, high = reader.numbers(table[key], f"report.{key}", length=2)
    if not 0 <= low < high or (positive_low and low <= 0):
        bound = "0 <" if positive_low else "0 <="
        raise reader.error(
            f"report.{key}",
            f"expected [low, high] with {bound} low < high; got [{low:g}, {high:g}]",
        )
    return float(low), float(high)


def read_report(
    reader: Reader, table: object, system: Coordinates, actuators: Actuators | None
) -> ReportSpec:
    """``[report]``: every key optional (docs/designs.md).

    Parameters
    ----------
    reader : Reader
        Names the file in errors.
    table : object
        The parsed ``[report]`` table.
    system : Coordinates
        The (reduced, if the design is) plant's coordinates: the state and
        force names signals and frequency pairs are among.
    actuators : Actuators or None
        The design's actuators, whose names are signals and inputs too.

    Returns
    -------
    ReportSpec
        None for each key not given.
    """
    report = reader.table(
        table,
        "report",
        optional=(
            "signals",
            "phase_plane_modes",
            "frequency_pairs",
            "damping_rates",
            "spin_rate_factors",
            "timings",
        ),
    )
    names = [*system.state_names, *(actuators.names if actuators is not None else ())]
    signals = None
    if "signals" in report:
        signals = reader.strings(report["signals"], "report.signals")
        unknown = [name for name in signals if name not in names]
        if unknown:
            raise reader.error(
                "report.signals",
                f"unknown signal(s) {listed(unknown)}; known: {listed(names, 12)}",
            )
    modes = None
    if "phase_plane_modes" in report:
        values = report["phase_plane_modes"]
        if not isinstance(values, list):
            raise reader.error("report.phase_plane_modes", "expected an array of mode numbers")
        modes = tuple(
            reader.integer(value, f"report.phase_plane_modes[{index}]", 1, system.n)
            for index, value in enumerate(values)
        )
    pairs = None
    if "frequency_pairs" in report:
        values = report["frequency_pairs"]
        if not isinstance(values, list):
            raise reader.error("report.frequency_pairs", "expected an array of [input, output]")
        inputs = [*(actuators.names if actuators is not None else ()), *system.force_names]
        checked: list[tuple[str, str]] = []
        for index, value in enumerate(values):
            key = f"report.frequency_pairs[{index}]"
            pair = reader.strings(value, key)
            if len(pair) != 2 or pair[0] not in inputs or pair[1] not in system.state_names:
                raise reader.error(
                    key,
                    f"expected [input, output] with an input among "
                    f"{listed(inputs, 12)} and a state name as output; "
                    f"got {listed(pair, quote=True)}",
                )
            checked.append((pair[0], pair[1]))
        pairs = tuple(checked)
    timings = reader.boolean(report.get("timings", False), "report.timings")
    return ReportSpec(
        signals=signals,
        phase_plane_modes=modes,
        frequency_pairs=pairs,
        damping_rates=_range(reader, report, "damping_rates"),
        spin_rate_factors=_range(reader, report, "spin_rate_factors", positive_low=True),
        timings=timings,
    )
