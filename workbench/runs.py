"""A run's result, and the one vocabulary of what is read off it.

`Response` is what every route returns: the exact modal solutions and
python-control's (`workbench.simulate`, a `SimulationResult`), and every
design's run through its actuators (`ActuatedDesign.respond`, a
`Trajectory`): the output times, the physical and modal states, the control
forces, the run's `RunMetrics` computed on the solution itself, with
`Response.to_pandas`, `Response.signal` and `Response.plot` in the manner of
python-control's ``TimeResponseData``.

`METRICS` is the registry of what the comparison, the studies, the command
line, the report and the JSON call a metric: one key (``settling_time``),
its label (``"settling time [s]"``, the column of `Comparison.metrics` and
the JSON key), a short header, its unit, whether lower or higher is better,
and how it is read off a run (`Metric.read`, from the `Response` and the
design's `DesignFacts`). Labels appear only where a table is rendered.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np
import pandas as pd

from .display import listed, quoted
from .errors import ArgumentError
from .numerics.metrics import RunMetrics
from .types import FloatArray

if TYPE_CHECKING:  # matplotlib is imported by `Response.plot` only
    from matplotlib.figure import Figure

__all__ = [
    "METRICS",
    "DesignFacts",
    "Metric",
    "Response",
    "finite_or_none",
    "metric",
    "metric_record",
]


@dataclass(frozen=True, eq=False, kw_only=True)
class Response:
    """One run from an initial state: times, signals and their metrics.

    Attributes
    ----------
    name : str
        The design's or the law's name.
    time : ndarray, shape (N,)
        The output times [s].
    x : ndarray, shape (2n, N)
        Physical state ``[q'; q]``.
    w : ndarray, shape (2n, N)
        Modal state ``[xi1, eta1, ...]`` (``P^T M x``).
    forces : ndarray, shape (m, N)
        The control forces: the modal forces ``[Y1, Z1, ...]`` of a modal
        loop, the actuator forces of a design through actuators.
    signal_names : tuple of str
        Names of the rows of ``[w; x; forces]`` (and of the estimate, if
        any), as the loop's outputs are named.
    run : RunMetrics
        Settling per mode, energy, fuel and peaks, on the solution itself.
    switches : int
        Level changes of a switching law, all modes together (0 for linear
        laws).
    estimate : ndarray or None
        An observer's estimate ``[w_hat; x_hat]``, if the loop has one.
    realization_residual, spillover : float
        How much of a modal law's forces the actuators lose, and put on
        other modes (NaN where it does not apply).
    """

    name: str
    time: FloatArray = field(repr=False)
    x: FloatArray = field(repr=False)
    w: FloatArray = field(repr=False)
    forces: FloatArray = field(repr=False)
    signal_names: tuple[str, ...] = field(repr=False)
    run: RunMetrics = field(repr=False)
    switches: int = 0
    estimate: FloatArray | None = field(default=None, repr=False)
    realization_residual: float = math.nan
    spillover: float = math.nan

    @property
    def settling_time(self) -> float:
        """When every mode is in its band for good [s] (NaN: not settled)."""
        settling = np.asarray(self.run.settling, dtype=float)
        if settling.size == 0 or np.isnan(settling).any():
            return math.nan
        return float(settling.max())

    def _rows(self) -> FloatArray:
        blocks = [self.w, self.x, self.forces]
        if self.estimate is not None:
            blocks.append(self.estimate)
        return np.vstack(blocks)

    def to_pandas(self) -> pd.DataFrame:
        """Time series: one row per output time, a column per signal.

        Returns
        -------
        pandas.DataFrame
            Indexed by ``time``; columns `signal_names`.
        """
        return pd.DataFrame(
            self._rows().T, columns=list(self.signal_names), index=pd.Index(self.time, name="time")
        )

    def signal(self, name: str) -> FloatArray:
        """One named signal (``q2_dot``, ``eta3``, ``Z1``, ``q1_hat``, ...).

        Parameters
        ----------
        name : str
            One of `signal_names`.

        Returns
        -------
        ndarray, shape (N,)

        Raises
        ------
        ArgumentError
            If no signal has this name.
        """
        names = self.signal_names
        if name not in names:
            raise ArgumentError(f"no signal {quoted(name)}; known: {listed(names, 12)}")
        return self._rows()[names.index(name)]

    def value(self, key: str, facts: DesignFacts | None = None) -> float:
        """A metric of `METRICS` read off this run.

        Parameters
        ----------
        key : str
            A key (or alias) of `METRICS`.
        facts : DesignFacts, optional
            What the design adds (design time, poles, force limits); the
            metrics that need it are NaN without.

        Returns
        -------
        float
        """
        return metric(key).value(self, facts)

    def plot(self, signals: Sequence[str] | None = None, title: str | None = None) -> Figure:
        """The named signals against time, one axes: a matplotlib `Figure`.

        Parameters
        ----------
        signals : sequence of str, optional
            Names of `signal_names`; default the modal state ``w``.
        title : str, optional
            The axes' title (default: the run's name).

        Returns
        -------
        matplotlib.figure.Figure
        """
        from .drawing import ShownFigure

        names = list(self.signal_names[: self.w.shape[0]]) if signals is None else list(signals)
        figure = ShownFigure(figsize=(7.0, 4.0), layout="constrained")
        axes = figure.subplots()
        for name in names:
            axes.plot(self.time, self.signal(name), linewidth=1.0, label=name)
        axes.set_xlabel("time [s]")
        axes.set_title(self.name if title is None else title)
        axes.grid(True, alpha=0.3)
        if len(names) <= 8:
            axes.legend(loc="best", fontsize="small")
        return figure


@dataclass(frozen=True)
class DesignFacts:
    """What a design adds to its run for the metrics: read by `Metric.read`.

    Attributes
    ----------
    design_time : float
        Seconds spent designing [s].
    max_real_part : float
        Largest real part of the closed-loop poles [1/s] (NaN: nonlinear).
    force_limits : ndarray, shape (p,)
        The actuators' force limits.
    """

    design_time: float = math.nan
    max_real_part: float = math.nan
    force_limits: FloatArray | None = None


def _peak_ratio(response: Response, facts: DesignFacts | None) -> float:
    if facts is None or facts.force_limits is None:
        return math.nan
    return float((response.run.peak_force / facts.force_limits).max())


def _fact(name: str) -> Callable[[Response, DesignFacts | None], float]:
    def read(response: Response, facts: DesignFacts | None) -> float:
        return math.nan if facts is None else float(getattr(facts, name))

    return read


def _stable(response: Response, facts: DesignFacts | None) -> float:
    real = math.nan if facts is None else facts.max_real_part
    return math.nan if math.isnan(real) else float(real < 0)


@dataclass(frozen=True)
class Metric:
    """One metric of the vocabulary (`METRICS`).

    Attributes
    ----------
    key : str
        The name in code, study files and JSON keys of studies
        (``settling_time``).
    label : str
        The column of `Comparison.metrics`, the report's tables and the
        comparison's JSON (``"settling time [s]"``).
    short : str
        The header of narrow tables (``"settling [s]"``).
    unit : str or None
        ``"s"``, ``"1/s"``; None for counts and ratios.
    better : {'lower', 'higher'} or None
        Which way is better (None: neither, a property).
    read : callable
        ``read(response, facts) -> float``: the value off a run (NaN where
        it does not apply).
    missing : str
        What NaN means in a rendered table (``"not settled"``).
    aliases : tuple of str
        Other keys study files may use (``energy`` for ``control_energy``).
    of_design : bool
        Read off the design alone (`DesignFacts`), not off a run.
    without_run : float
        The value when there is no run (a robustness case whose loop
        diverged): NaN, or 0 for ``settled``.
    console : str or None
        The header of the command line's 100-column tables where it is
        narrower than `short` (``"F / limit"``); None: `short`.
    """

    key: str
    label: str
    short: str
    unit: str | None
    better: Literal["lower", "higher"] | None
    read: Callable[[Response, DesignFacts | None], float] = field(repr=False)
    missing: str = "nan"
    aliases: tuple[str, ...] = ()
    of_design: bool = False
    without_run: float = math.nan
    console: str | None = None

    @property
    def console_header(self) -> str:
        """`console`, or `short` where the metric has no narrower header."""
        return self.short if self.console is None else self.console

    def value(self, response: Response | None, facts: DesignFacts | None = None) -> float:
        """The metric of a run (or of a design without a run).

        Parameters
        ----------
        response : Response or None
            The run; None when there is none (the loop diverged).
        facts : DesignFacts, optional
            What the design adds.

        Returns
        -------
        float
        """
        if response is None and not self.of_design:
            return self.without_run
        return self.read(response, facts)  # type: ignore[arg-type]  # of_design: unread


#: The metrics by key, in the order of `Comparison.metrics`' columns.
METRICS: dict[str, Metric] = {
    item.key: item
    for item in (
        Metric(
            "design_time",
            "design time [s]",
            "design [s]",
            "s",
            "lower",
            _fact("design_time"),
            of_design=True,
        ),
        Metric(
            "settling_time",
            "settling time [s]",
            "settling [s]",
            "s",
            "lower",
            lambda r, f: r.settling_time,
            missing="not settled",
        ),
        Metric(
            "peak_amplitude",
            "peak amplitude",
            "peak amplitude",
            None,
            "lower",
            lambda r, f: float(r.run.peak_amplitude),
        ),
        Metric(
            "final_amplitude",
            "final amplitude",
            "final amplitude",
            None,
            "lower",
            lambda r, f: float(r.run.final_amplitude),
        ),
        Metric(
            "control_energy",
            "control energy",
            "energy",
            None,
            "lower",
            lambda r, f: float(r.run.energy),
            aliases=("energy",),
        ),
        Metric("fuel", "fuel", "fuel", None, "lower", lambda r, f: float(np.sum(r.run.fuel))),
        Metric(
            "peak_force",
            "peak force",
            "peak force",
            None,
            "lower",
            lambda r, f: float(np.max(r.run.peak_force)) if np.size(r.run.peak_force) else 0.0,
            aliases=("peak",),
        ),
        Metric(
            "peak_force_ratio",
            "peak force / limit",
            "peak force / limit",
            None,
            "lower",
            _peak_ratio,
            console="F / limit",
        ),
        Metric("switches", "switches", "switches", None, None, lambda r, f: r.switches),
        Metric(
            "max_real_part",
            "max real part",
            "max real part",
            "1/s",
            "lower",
            _fact("max_real_part"),
            missing="n/a (relay)",
            of_design=True,
            console="max Re",
        ),
        Metric(
            "realization_residual",
            "realization residual",
            "residual",
            None,
            "lower",
            lambda r, f: float(r.realization_residual),
        ),
        Metric(
            "spillover", "spillover", "spillover", None, "lower", lambda r, f: float(r.spillover)
        ),
        Metric("stable", "stable", "stable", None, "higher", _stable, of_design=True),
        Metric(
            "settled",
            "settled",
            "settled",
            None,
            "higher",
            lambda r, f: float(math.isfinite(r.settling_time)),
            without_run=0.0,
        ),
    )
}

_BY_ALIAS = {alias: item for item in METRICS.values() for alias in (item.key, *item.aliases)}


def metric(key: str) -> Metric:
    """The metric of a key or alias.

    Parameters
    ----------
    key : str
        ``"settling_time"``, ``"control_energy"`` (or ``"energy"``), ...

    Returns
    -------
    Metric

    Raises
    ------
    ArgumentError
        If no metric has this key.
    """
    try:
        return _BY_ALIAS[key]
    except (KeyError, TypeError):  # TypeError: an unhashable key
        raise ArgumentError(f"no metric {quoted(key)} (known: {', '.join(METRICS)})") from None


def finite_or_none(value: object) -> object:
    """A JSON value: finite floats, ints, bools and strings; None for NaN and inf.

    Parameters
    ----------
    value : object
        A number (numpy or not) or anything JSON takes.

    Returns
    -------
    object
    """
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def metric_record(row: Mapping[str, object]) -> dict[str, object]:
    """A comparison row as JSON: its values by label, and ``"settled"``.

    "Not settled" is ``null`` with ``"settled": false``.

    Parameters
    ----------
    row : mapping
        Label (`Metric.label`, or a descriptor such as ``"kind"``) to value.

    Returns
    -------
    dict
    """
    settling = METRICS["settling_time"].label
    value = row.get(settling)
    settled = isinstance(value, (int, float, np.floating)) and math.isfinite(float(value))
    return {
        **{key: finite_or_none(item) for key, item in row.items()},
        "settled": bool(settled),
    }
