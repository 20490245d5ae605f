"""Simulation of closed loops: the exact modal route and python-control's."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeAlias, cast

import control
import numpy as np
import pandas as pd
import scipy.linalg

from ..checks import as_real_array, as_vector, described, integer_in_range, read_only
from ..display import clip, fmt, html_grid, one_line, short_names
from ..errors import ArgumentError, ArgumentTypeError, DimensionError, NumericalError
from ..laws.modal import diagonal_blocks, pair_blocks, relay_scales, rigid_blocks
from ..laws.observer import ObserverDesign
from ..laws.realizability import realizability_from_gramian, unrealizable_share
from ..limits import MAX_MEMORY, check_memory
from ..loops import ClosedLoop
from ..numerics import metrics
from ..numerics.metrics import RunMetrics
from ..plant import ModalBasis
from ..runs import Response
from ..types import ArrayLike, FloatArray
from . import block_relay, exact
from .source import SimulationCase, SimulationSource

__all__ = [
    "DEFAULT_SOLVERS",
    "METHODS",
    "SimulationCase",
    "SimulationResult",
    "SimulationSource",
    "simulate",
]

METHODS = ("exact", "python-control")

#: `solve_ivp` settings of the python-control route. A linear loop is
#: smooth, and DOP853 at tight tolerances meets the exact solution to
#: about 1e-10. The relay's right-hand side jumps, and slides chatter: an
#: adaptive step meets it only to first order in its step, the default
#: error control lets steps grow past whole switchings, and tight
#: tolerances make the steps (and the run) explode in the slides; a
#: bounded step is the compromise (docs/simulation.md).
DEFAULT_SOLVERS = {
    "linear": {"method": "DOP853", "rtol": 1e-11, "atol": 1e-16},
    "relay": {"method": "RK45", "max_step": 1e-2},
}


_EVENT_COLUMNS = ["time", "mode", "event", "xi", "eta", "level_before", "level_after"]
_SLIDE_COLUMNS = ["mode", "edge", "start", "stop", "duration"]


@dataclass(frozen=True, eq=False, kw_only=True)
class SimulationResult(Response):
    """A simulated closed loop: a `workbench.runs.Response` of a modal loop.

    Its `forces` are the modal forces ``[Y1, Z1, ...]`` (Eq. 15), its `run`
    the per-mode settling with the totals of the modal forces (the table
    `metrics` by mode).

    Attributes
    ----------
    name : str
        The law's name (``"relay"``; ``"uncontrolled"``).
    time : ndarray, shape (N,)
        [s].
    x : ndarray, shape (2n, N)
        Physical state ``[q'; q]``.
    w : ndarray, shape (2n, N)
        Modal state ``[xi1, eta1, ...]``.
    forces : ndarray, shape (2n, N)
        Modal control forces ``[Y1, Z1, ...]`` (Eq. 15).
    signal_names : tuple of str
        Names of the rows of `w`, `x`, `forces` (and the estimate): the
        loop's outputs.
    run : RunMetrics
        Per mode the time in band (``settling``), the fuel and the peak of
        ``Z_r`` (``fuel``, ``peak_force``: one entry per mode), and the
        total energy; amplitudes are not computed by this route (NaN).
    switches : int
        Relay switchings (``on`` and ``off`` events), all modes together.
    events : pandas.DataFrame
        Relay switchings (``event``: ``on``, ``off``, ``slide_start``,
        ``slide_end``) with the pair's state and the relay levels ``u_r``
        before and after; empty for linear laws.
    sliding : pandas.DataFrame
        Filippov sliding intervals (exact route): mode, edge (+1 / -1),
        start, stop, duration.
    metrics : pandas.DataFrame
        Per mode: time to enter and stay in the band, switches, fuel
        ``int |Z_r| dt``, energy ``int Z_r^2 dt``, peak ``|Z_r|``, the
        unrealizable share of a force on the mode.
    law, method : str
        The law's name (as `name`) and the route.
    band : ndarray, shape (n,)
        The tolerance band on the mode amplitude ``sqrt(xi^2 + eta^2)``.
    realizability : float
        ``rho`` of the whole force history (`realizability_residual`).
    loop : ClosedLoop
        The loop simulated.
    estimate : ndarray or None
        The observer's estimate ``[w_hat; x_hat]``, if any.
    realization_residual, spillover : float
        NaN: a modal loop's forces act on the modes directly, not through
        actuators (`workbench.runs.Response`).
    """

    events: pd.DataFrame = field(repr=False)
    sliding: pd.DataFrame = field(repr=False)
    metrics: pd.DataFrame = field(repr=False)
    law: str
    method: str
    band: FloatArray = field(repr=False)
    realizability: float
    loop: ClosedLoop = field(repr=False)

    def _slowest_mode(self) -> str:
        """``"mode 3 in band at 12.3 s"`` (the last mode to enter its band),
        or the modes never in band."""
        in_band = self.metrics["time_in_band [s]"].to_numpy(dtype=float)
        if in_band.size == 0:
            return "no modes"
        never = np.flatnonzero(np.isnan(in_band)) + 1
        if never.size:
            listed = short_names([str(mode) for mode in never], limit=4)
            return f"mode{'s' if never.size > 1 else ''} {listed} not in band by the end"
        slowest = int(np.argmax(in_band))
        return f"slowest mode {slowest + 1} in band at {fmt(in_band[slowest])} s"

    def __repr__(self) -> str:
        return one_line(
            "SimulationResult",
            [
                f"law={clip(self.law, 32)!r}, method={self.method!r}, "
                f"t=[{self.time[0]:g}, {self.time[-1]:g}] s, {self.time.size} points, "
                f"{len(self.events)} events",
                self._slowest_mode(),
                f"realizability {fmt(self.realizability)}",
            ],
        )

    def _repr_html_(self) -> str:
        frame = self.metrics
        columns = ["mode", *frame.columns]
        rows = [
            (mode, *values)
            for mode, values in zip(frame.index, frame.to_numpy().tolist(), strict=True)
        ]
        caption = (
            f"SimulationResult: {clip(self.law, 32)} ({self.method}), "
            f"t = {self.time[0]:g} to {self.time[-1]:g} s, {self.time.size} points, "
            f"{len(self.events)} events; {self._slowest_mode()}; "
            f"realizability {fmt(self.realizability)}"
        )
        return html_grid(columns, rows, caption=caption)


def _check_times(timepts: ArrayLike) -> FloatArray:
    times: FloatArray = as_vector(timepts, "timepts")
    if times.size < 2 or np.any(np.diff(times) <= 0):
        raise ArgumentError("timepts must hold at least two strictly increasing times [s]")
    return times


def _band(loop: ClosedLoop, band: ArrayLike | None) -> FloatArray:
    n = loop.modes.n
    if band is None:
        own = None if loop.law is None else loop.law.band_for(n)
        if own is not None:
            return own
        raise ArgumentError("band is needed for a linear law (the relay's is its deadband)")
    given: FloatArray = as_real_array(band, "band", ndim=np.ndim(band))
    if given.ndim > 1 or (given.ndim == 1 and given.size != n):
        raise DimensionError(
            f"band has shape {given.shape}; expected a number or {n} (one per mode)"
        )
    bands = np.broadcast_to(given, (n,)).copy()
    if np.any(bands <= 0):
        raise ArgumentError(
            f"band must be positive (an amplitude band of every mode); got {bands.tolist()}"
        )
    return bands


@dataclass(frozen=True)
class _ModeMetrics:
    """Per-mode integrals of a route, computed on its solution (absolute
    settling times; NaN: not settled), and the forces' Gramian
    ``int [Y; Z][Y; Z]^T dt`` for the realizability."""

    settle: FloatArray
    fuel: FloatArray
    energy: FloatArray
    peak: FloatArray
    gramian: FloatArray


#: What a route returns: ``w``, ``x`` (None: computed from ``w``), the modal
#: forces, the events and slides tables, the per-mode metrics and the
#: observer's estimate (or None).
_Route: TypeAlias = tuple[
    FloatArray,
    FloatArray | None,
    FloatArray,
    pd.DataFrame,
    pd.DataFrame,
    _ModeMetrics,
    FloatArray | None,
]


def _linear_pairs(
    frequencies: FloatArray,
    blocks: FloatArray,
    gains: FloatArray,
    w0: FloatArray,
    start: float,
    duration: float,
    band: FloatArray,
) -> _ModeMetrics:
    """Metrics of each pair ``w_r' = B_r w_r``, ``Z_r = K_r[1] w_r`` on its
    exact solution (Eq. 17 for proportional damping); `gains` are the
    pairs' 2 x 2 gains ``K_r``, `blocks` the closed loops ``A_r + K_r``."""
    n = frequencies.size
    settle, fuel, energy, peak = (np.zeros(n) for _ in range(4))
    controlled = np.any(gains != 0.0, axis=(1, 2))
    rotation = (blocks[:, 0, 0] == 0.0) & (blocks[:, 1, 1] == 0.0)
    rotation &= blocks[:, 0, 1] == -blocks[:, 1, 0]
    for r in range(n):
        pair = w0[2 * r : 2 * r + 2]
        if not controlled[r] and rotation[r]:  # a circle of constant amplitude, no force
            outside = np.hypot(*pair) > band[r] * (1.0 + metrics.BAND_RTOL)
            settle[r] = np.nan if outside else start
            continue
        run = metrics.linear_run(
            blocks[r], pair, np.eye(2), gains[r, 1:2], duration, band[r], what=f"mode {r + 1}"
        )
        settle[r] = start + run.settling[0]
        fuel[r], energy[r], peak[r] = run.fuel[0], run.energy, run.peak_force[0]
    gramian = np.zeros((2 * n, 2 * n))
    damped = np.flatnonzero(controlled)
    if damped.size:  # int w w^T dt of the controlled pairs, jointly (the realizability mixes them)
        rows = np.sort(np.concatenate([2 * damped, 2 * damped + 1]))
        a = scipy.linalg.block_diag(*blocks[damped])
        initial = w0[rows]
        decay = -(blocks[damped, 0, 0] + blocks[damped, 1, 1])  # the rate 2 zeta w
        if _lyapunov_safe(blocks[damped], decay, frequencies[damped]):
            # A Y + Y A^T = w_T w_T^T - w_0 w_0^T, well conditioned for these decay rates
            final = exact.pair_response(blocks[damped], initial, np.array([duration]))[:, 0]
            covariance = scipy.linalg.solve_continuous_lyapunov(
                a, np.outer(final, final) - np.outer(initial, initial)
            )
        else:  # nearly undamped: sums of exact step integrals instead
            covariance = metrics.linear_run(
                a,
                initial,
                np.eye(rows.size),
                np.zeros((1, rows.size)),
                duration,
                band[damped],
                covariance=True,
                what="the realizability",
            ).covariance
        gain = scipy.linalg.block_diag(*gains[damped])
        gramian[np.ix_(rows, rows)] = gain @ covariance @ gain.T
    return _ModeMetrics(settle, fuel, energy, peak, gramian)


def _lyapunov_safe(blocks: FloatArray, decay: FloatArray, frequencies: FloatArray) -> bool:
    """Whether ``A Y + Y A^T = ...`` is well conditioned for these closed
    blocks: each decays at least 1e-6 of its frequency (Eq. 11's pairs
    under a law), every eigenvalue in the left half-plane (general blocks)."""
    eigenvalues = np.linalg.eigvals(blocks)
    if np.any(eigenvalues.real >= 0):
        return False
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(frequencies > 0, decay / frequencies, np.inf)
    return bool(np.min(ratio) >= 1e-6)


def _relay_gramian(
    frequencies: FloatArray,
    gains: FloatArray,
    deadbands: FloatArray,
    segments_by_mode: Sequence[Sequence[exact.Segment]],
    duration: float,
) -> FloatArray:
    """``int Z Z^T dt`` of relay forces, exactly: every force is constant (a
    rotation) or linear (a slide, where it is the Filippov equivalent force
    ``w xi``, the chattering force's average) between the merged segment
    boundaries, so two-point Gauss-Legendre is exact on each piece."""
    n = frequencies.size
    cuts = np.unique(
        np.concatenate(
            [[0.0, duration], *[[seg.start for seg in segments] for segments in segments_by_mode]]
        )
    )
    cuts = cuts[(cuts >= 0.0) & (cuts <= duration)]
    low, high = cuts[:-1], cuts[1:]
    middle, half = (low + high) / 2, (high - low) / 2
    offset = half / np.sqrt(3.0)
    forces = np.zeros((n, 2, low.size))
    for r, segments in enumerate(segments_by_mode):
        for k, points in enumerate((middle - offset, middle + offset)):
            _, _, level = exact.evaluate_segments(
                frequencies[r], gains[r], deadbands[r], segments, points
            )
            forces[r, k] = level / frequencies[r]
    weights = half  # each of the two Gauss points weighs half the interval
    z_gramian = np.einsum("rkt,skt,t->rs", forces, forces, weights)
    gramian = np.zeros((2 * n, 2 * n))
    gramian[1::2, 1::2] = z_gramian
    return gramian


def _exact(loop: ClosedLoop, w0: FloatArray, times: FloatArray, band: FloatArray) -> _Route:
    modes, law = loop.modes, loop.law
    frequencies, n = modes.frequencies, modes.n
    tau = times - times[0]
    duration = float(tau[-1])
    if law is None or law.is_linear:
        gain = (
            np.zeros((2 * n, 2 * n))
            if law is None
            else law.linear_gain(frequencies, blocks=modes.blocks)
        )
        blocks = pair_blocks(frequencies, gain, modes.blocks)
        w = exact.pair_response(blocks, w0, tau)
        forces = _force_law(loop)(w)
        per_mode = _linear_pairs(
            frequencies, blocks, diagonal_blocks(gain), w0, times[0], duration, band
        )
        return w, None, forces, _no_events(), _no_slides(), per_mode, None
    structure = law.on_off(n)
    if structure is None:
        raise ArgumentError(
            f"the exact route knows linear and on-off laws; a {law.name} law runs with "
            "method='python-control'"
        )
    gains, deadbands = structure.gains, structure.deadbands
    if modes.blocks is not None:
        return _block_relay(modes, gains, deadbands, w0, times, band)
    w, forces = np.empty((2 * n, tau.size)), np.zeros((2 * n, tau.size))
    events: list[tuple[Any, ...]] = []
    slides: list[tuple[Any, ...]] = []
    integrals: list[tuple[float, float, float]] = []
    all_segments: list[list[exact.Segment]] = []
    settle = np.zeros(n)
    for r in range(n):
        segments = exact.relay_segments(
            frequencies[r], gains[r], deadbands[r], w0[2 * r], w0[2 * r + 1], duration
        )
        all_segments.append(segments)
        xi, eta, level = exact.evaluate_segments(
            frequencies[r], gains[r], deadbands[r], segments, tau
        )
        w[2 * r], w[2 * r + 1] = xi, eta
        forces[2 * r + 1] = level / frequencies[r]
        integrals.append(exact.segment_metrics(frequencies[r], gains[r], deadbands[r], segments))
        settle[r] = times[0] + exact.relay_settling(
            frequencies[r], gains[r], deadbands[r], segments, band[r]
        )
        events += _segment_events(r, frequencies[r], gains[r], segments, times[0])
        slides += _slide_rows(r, segments, times[0])
    table = pd.DataFrame(events, columns=_EVENT_COLUMNS).sort_values("time", kind="stable")
    table = table.reset_index(drop=True)
    fuel, energy, peak = (np.array(values) for values in zip(*integrals, strict=False))
    per_mode = _ModeMetrics(
        settle,
        fuel,
        energy,
        peak,
        _relay_gramian(frequencies, gains, deadbands, all_segments, duration),
    )
    return w, None, forces, table, pd.DataFrame(slides, columns=_SLIDE_COLUMNS), per_mode, None


#: One mode's relay on its block: the block, its kind, the gain and the deadband.
_BlockRelay = tuple[FloatArray, str, float, float]


def _block_relay(
    modes: ModalBasis,
    gains: FloatArray,
    deadbands: FloatArray,
    w0: FloatArray,
    times: FloatArray,
    band: FloatArray,
) -> _Route:
    """The exact relay on the general route's blocks, mode by mode
    (`workbench.simulation.block_relay`): damped rotations with their
    switchings root-found, rigid-body modes on parabolas in closed form."""
    blocks = cast(FloatArray, modes.blocks)
    n = modes.n
    tau = times - times[0]
    duration = float(tau[-1])
    rigid = rigid_blocks(blocks)
    scales = relay_scales(modes.frequencies, gains, blocks)
    w, forces = np.empty((2 * n, tau.size)), np.zeros((2 * n, tau.size))
    events: list[tuple[Any, ...]] = []
    slides: list[tuple[Any, ...]] = []
    settle, fuel, energy, peak = (np.zeros(n) for _ in range(4))
    solutions: list[tuple[_BlockRelay, list[exact.Segment]]] = []
    for r in range(n):
        args: _BlockRelay = (
            blocks[r],
            "rigid" if rigid[r] else "oscillatory",
            float(gains[r]),
            float(deadbands[r]),
        )
        segments = block_relay.block_relay_segments(
            *args, float(w0[2 * r]), float(w0[2 * r + 1]), duration
        )
        solutions.append((args, segments))
        xi, eta, level = block_relay.evaluate_block_segments(*args, segments, tau)
        w[2 * r], w[2 * r + 1] = xi, eta
        forces[2 * r + 1] = level / scales[r]
        fuel[r], energy[r], peak[r] = block_relay.block_segment_metrics(*args, segments)
        settle[r] = times[0] + block_relay.block_relay_settling(*args, segments, float(band[r]))
        events += _block_events(r, args, segments, times[0])
        slides += _slide_rows(r, segments, times[0])
    table = pd.DataFrame(events, columns=_EVENT_COLUMNS).sort_values("time", kind="stable")
    gramian = _block_gramian(solutions, scales, duration)
    return (
        w,
        None,
        forces,
        table.reset_index(drop=True),
        pd.DataFrame(slides, columns=_SLIDE_COLUMNS),
        _ModeMetrics(settle, fuel, energy, peak, gramian),
        None,
    )


def _block_events(
    r: int, args: _BlockRelay, segments: Sequence[exact.Segment], start: float
) -> list[tuple[Any, ...]]:
    """The switchings of one mode's relay: the level just before and after
    each segment boundary."""
    if len(segments) < 2:
        return []
    boundaries = np.array([segment.start for segment in segments[1:]])
    span = max(float(segments[-1].stop), 1.0)
    nudge = 1e-12 * span
    before = block_relay.evaluate_block_segments(*args, segments, boundaries - nudge)[2]
    after = block_relay.evaluate_block_segments(*args, segments, boundaries + nudge)[2]
    rows = []
    for previous, segment, old, new in zip(segments, segments[1:], before, after, strict=False):
        kind = _event_kind(previous, segment)
        rows.append((start + segment.start, r + 1, kind, segment.xi, segment.eta, old, new))
    return rows


#: Gauss-Legendre points per piece of the general relay's force Gramian:
#: each force is constant, or exponential in time along a slide, on a piece.
_GAUSS_POINTS = 8


def _block_gramian(
    solutions: Sequence[tuple[_BlockRelay, Sequence[exact.Segment]]],
    scales: FloatArray,
    duration: float,
) -> FloatArray:
    """``int Z Z^T dt`` of the general relay's forces, by Gauss-Legendre on
    the merged segment boundaries of every mode."""
    n = len(solutions)
    cuts = np.unique(
        np.concatenate([[0.0, duration], *[[s.start for s in segs] for _, segs in solutions]])
    )
    cuts = cuts[(cuts >= 0.0) & (cuts <= duration)]
    low, high = cuts[:-1], cuts[1:]
    nodes, weights = np.polynomial.legendre.leggauss(_GAUSS_POINTS)
    middle, half = (low + high) / 2, (high - low) / 2
    points = (middle[:, None] + half[:, None] * nodes[None, :]).ravel()
    point_weights = (half[:, None] * weights[None, :]).ravel()
    z = np.empty((n, points.size))
    for r, (args, segments) in enumerate(solutions):
        z[r] = block_relay.evaluate_block_segments(*args, segments, points)[2] / scales[r]
    gramian = np.zeros((2 * n, 2 * n))
    gramian[1::2, 1::2] = (z * point_weights) @ z.T
    return gramian


def _held_pairs(
    modes: ModalBasis,
    w: FloatArray,
    forces: FloatArray,
    dt: float,
    start: float,
    band: FloatArray,
) -> _ModeMetrics:
    """Metrics of the sampled loop: forces held over each step (exact sums),
    settling on the exact solution between the samples."""
    run = metrics.held_run(
        modes.A,
        np.eye(2 * modes.n),
        w,
        forces,
        np.eye(2 * modes.n),
        dt,
        band,
        what=f"the sampled loop (dt = {dt:g} s)",
    )
    held = forces[:, :-1]
    z = held[1::2]
    return _ModeMetrics(
        start + run.settling,
        np.abs(z).sum(axis=1) * dt,
        (z**2).sum(axis=1) * dt,
        np.abs(z).max(axis=1),
        dt * held @ held.T,
    )


def _grid_pairs(
    times: FloatArray, w: FloatArray, forces: FloatArray, band: FloatArray
) -> _ModeMetrics:
    """The python-control route: its solution on an internal grid (trapezoid)."""
    amplitude = np.hypot(w[0::2], w[1::2])
    outside = amplitude > band[:, None] * (1.0 + metrics.BAND_RTOL)
    settle = np.empty(band.size)
    for r in range(band.size):
        index = np.flatnonzero(outside[r])
        if index.size == 0:
            settle[r] = times[0]
        elif index[-1] == times.size - 1:
            settle[r] = np.nan
        else:
            settle[r] = times[index[-1] + 1]
    z = forces[1::2]
    gramian = np.trapezoid(np.einsum("it,jt->ijt", forces, forces), times, axis=2)
    return _ModeMetrics(
        settle,
        cast(FloatArray, np.trapezoid(np.abs(z), times, axis=1)),  # axis=1: one per mode
        cast(FloatArray, np.trapezoid(z**2, times, axis=1)),
        np.abs(z).max(axis=1),
        gramian,
    )


def _level(segment: exact.Segment, frequency: float, gain: float, at_start: bool) -> float:
    """Relay level ``u_r`` at the start (or end) of a segment."""
    if segment.regime == exact.ABOVE:
        return -gain
    if segment.regime == exact.BELOW:
        return gain
    if segment.regime == exact.INSIDE:
        return 0.0
    return frequency**2 * segment.xi if at_start else 0.0  # slide: w^2 xi -> 0


def _segment_events(
    r: int, frequency: float, gain: float, segments: Sequence[exact.Segment], start: float
) -> list[tuple[Any, ...]]:
    events: list[tuple[Any, ...]] = []
    for before, after in zip(segments, segments[1:], strict=False):
        time = start + after.start
        level_before = _level(before, frequency, gain, at_start=False)
        level_after = _level(after, frequency, gain, at_start=True)
        kind = _event_kind(before, after)
        events.append((time, r + 1, kind, after.xi, after.eta, level_before, level_after))
    return events


_SLIDES = (exact.SLIDE_UPPER, exact.SLIDE_LOWER)


def _event_kind(before: exact.Segment, after: exact.Segment) -> str:
    """The event at the boundary of two segments: a slide starts or ends,
    or the relay turns on (any regime with a force) or off."""
    if after.regime in _SLIDES:
        return "slide_start"
    if before.regime in _SLIDES:
        return "slide_end"
    return "on" if after.regime != exact.INSIDE else "off"


def _slide_rows(r: int, segments: Sequence[exact.Segment], start: float) -> list[tuple[Any, ...]]:
    """Rows of `SimulationResult.sliding` for mode ``r + 1``'s Filippov slides."""
    return [
        (
            r + 1,
            1 if s.regime == exact.SLIDE_UPPER else -1,
            start + s.start,
            start + s.stop,
            s.stop - s.start,
        )
        for s in segments
        if s.regime in _SLIDES
    ]


def _force_law(loop: ClosedLoop) -> Callable[[FloatArray], FloatArray]:
    """``w -> [Y; Z]`` of the loop's law, on plain arrays."""
    law = loop.law
    if law is None:
        return np.zeros_like
    frequencies, blocks = loop.modes.frequencies, loop.modes.blocks
    return lambda w: law.forces(frequencies, w, blocks=blocks)


def _sampled_exact(
    loop: ClosedLoop, w0: FloatArray, steps: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    observer = cast(ObserverDesign, loop.observer)  # a sampled loop has one (closed_loop)
    dt = cast(float, loop.dt)
    sampled = observer.to_statespace(dt=dt)
    n2 = 2 * loop.modes.n
    observer_step = (np.asarray(sampled.A), np.asarray(sampled.B))
    law, modes = loop.law, loop.modes
    form = None if law is None else law.level_form(modes.frequencies, blocks=modes.blocks)
    if form is not None:  # a block of samples at a time between level changes
        if modes.blocks is None:
            plant_step = exact.pair_step_matrices(modes.frequencies, dt)
            a = np.asarray(modes.A)
        else:
            transition, held = exact.held_block_step(modes.blocks, dt)
            plant_step = (scipy.linalg.block_diag(*transition), scipy.linalg.block_diag(*held))
            a = scipy.linalg.block_diag(*modes.blocks)
        return exact.sampled_level_loop(
            plant_step, form, observer.C, a, observer_step, w0, np.zeros(n2), steps
        )
    if loop.modes.blocks is not None:  # general blocks: their exact step, by expm
        return exact.sampled_block_loop(
            loop.modes.blocks,
            _force_law(loop),
            observer.C,
            (np.asarray(sampled.A), np.asarray(sampled.B)),
            w0,
            np.zeros(n2),
            steps,
            dt,
        )
    return exact.sampled_observer_loop(
        loop.modes.frequencies,
        _force_law(loop),
        observer.C,
        loop.modes.A,
        (np.asarray(sampled.A), np.asarray(sampled.B)),
        w0,
        np.zeros(n2),
        steps,
        dt,
    )


def _no_events() -> pd.DataFrame:
    return pd.DataFrame(columns=_EVENT_COLUMNS)


def _no_slides() -> pd.DataFrame:
    return pd.DataFrame(columns=_SLIDE_COLUMNS)


#: Radians of the fastest mode per internal step of the python-control route's metrics.
PYTHON_CONTROL_RESOLUTION = 0.02


def _python_control(
    loop: ClosedLoop,
    state0: FloatArray,
    times: FloatArray,
    solver: Mapping[str, Any] | None,
    band: FloatArray,
    max_memory: int,
) -> _Route:
    """`control.input_output_response`, asked for the output times and an
    internal grid fine for the dynamics (``0.02`` rad of the fastest mode
    per step), on which the metrics are computed (trapezoid, about 1e-4
    relative): the metrics do not depend on the output step."""
    settings = dict(DEFAULT_SOLVERS["linear" if loop.is_linear else "relay"])
    if solver is not None:
        settings = dict(solver)
    method = settings.pop("method", None)
    kwargs: dict[str, Any] = {"solve_ivp_method": method} if method else {}
    n2 = 2 * loop.modes.n
    if loop.dt is None:
        duration = float(times[-1] - times[0])
        steps, _ = metrics.internal_grid(
            duration, _fastest_rate(loop), PYTHON_CONTROL_RESOLUTION, what="method='python-control'"
        )
        check_memory(
            steps + times.size,
            loop.system.noutputs + n2,
            max_memory,
            f"method='python-control' over {duration:g} s",
            "max_memory",
        )
        internal = np.linspace(times[0], times[-1], steps + 1)
        grid = np.union1d(times, internal)
    else:  # a sampled loop is exact at its samples: the held forces give the metrics
        internal = grid = times
    try:
        with np.errstate(over="ignore", invalid="ignore"):
            response = control.input_output_response(
                loop.system, grid, 0.0, state0, solve_ivp_kwargs=settings, **kwargs
            )
    except (RuntimeError, ValueError, ArithmeticError) as error:
        raise NumericalError(
            f"method='python-control' failed: {' '.join(str(error).split())} "
            "(an unstable design overflows)"
        ) from None
    outputs = np.atleast_2d(response.outputs)
    if not np.all(np.isfinite(outputs)):
        raise NumericalError(
            "method='python-control': the response overflows within the "
            f"horizon of {times[-1] - times[0]:g} s (an unstable design)"
        )
    chosen = np.searchsorted(grid, times)
    on_internal = np.searchsorted(grid, internal)  # the metrics: on these points only, so that
    fine_w = outputs[:n2, on_internal]  # they do not move with the output times
    fine_forces = outputs[2 * n2 : 3 * n2, on_internal]
    if loop.dt is None:
        per_mode = _grid_pairs(internal, fine_w, fine_forces, band)
    else:
        per_mode = _held_pairs(loop.modes, fine_w, fine_forces, loop.dt, times[0], band)
    outputs = outputs[:, chosen]
    w, x, forces = outputs[:n2], outputs[n2 : 2 * n2], outputs[2 * n2 : 3 * n2]
    estimate = outputs[3 * n2 :] if loop.observer is not None else None
    events = _detected_events(loop, internal, fine_w, fine_forces)
    return w, x, forces, events, _no_slides(), per_mode, estimate


def _fastest_rate(loop: ClosedLoop) -> float:
    """The largest |eigenvalue| of the loop's linear part [rad/s]."""
    frequencies = loop.modes.frequencies
    rate = float(frequencies.max())
    if loop.modes.block_eigenvalues is not None:
        rate = max(rate, float(np.abs(loop.modes.block_eigenvalues).max()))
    if loop.law is not None:
        rate = max(rate, loop.law.fastest_rate(frequencies, blocks=loop.modes.blocks))
    if loop.observer is not None:
        rate = max(rate, float(np.abs(loop.observer.achieved).max()))
    return rate


def _detected_events(
    loop: ClosedLoop, times: FloatArray, w: FloatArray, forces: FloatArray
) -> pd.DataFrame:
    """Relay switchings read off sampled levels.

    Continuous loops: at the crossing of ``eta = +-d`` interpolated within
    the sample interval. Sampled loops (the relay acts on ``eta_hat`` at
    the samples): at the sample where the new level starts.
    """
    modes, law = loop.modes, loop.law
    if loop.is_linear or law is None:  # no law: linear
        return _no_events()
    structure = law.on_off(modes.n)
    if structure is None:
        return _no_events()
    deadbands = structure.deadbands
    scales = (
        modes.frequencies
        if modes.blocks is None
        else relay_scales(modes.frequencies, structure.gains, modes.blocks)
    )
    rows: list[tuple[Any, ...]] = []
    for r in range(modes.n):
        level = forces[2 * r + 1] * scales[r]
        eta = w[2 * r + 1]
        for i in np.flatnonzero(np.diff(level) != 0):
            before, after = level[i], level[i + 1]
            kind = "on" if after != 0 else "off"
            if loop.dt is not None:
                rows.append((times[i + 1], r + 1, kind, np.nan, np.nan, before, after))
                continue
            edge = deadbands[r] * np.sign(eta[i] if after == 0 else eta[i + 1])
            span = eta[i + 1] - eta[i]
            fraction = 0.5 if span == 0 else np.clip((edge - eta[i]) / span, 0.0, 1.0)
            time = times[i] + fraction * (times[i + 1] - times[i])
            rows.append((time, r + 1, kind, np.nan, edge, before, after))
    events = pd.DataFrame(rows, columns=_EVENT_COLUMNS).sort_values("time", kind="stable")
    return events.reset_index(drop=True)


def _run_metrics(per_mode: _ModeMetrics, times: FloatArray) -> RunMetrics:
    """The per-mode integrals as the run's `RunMetrics` (one force per mode:
    its ``Z_r``); this route does not compute amplitudes (NaN)."""
    return RunMetrics(
        settling=read_only(per_mode.settle - times[0]),
        energy=float(per_mode.energy.sum()),
        fuel=read_only(np.asarray(per_mode.fuel, dtype=float)),
        peak_force=read_only(np.asarray(per_mode.peak, dtype=float)),
        peak_amplitude=np.nan,
        final_amplitude=np.nan,
        steps=0,
        step=np.nan,
    )


def _metrics(
    loop: ClosedLoop,
    times: FloatArray,
    events: pd.DataFrame,
    per_mode: _ModeMetrics,
    band: FloatArray,
) -> pd.DataFrame:
    modes = loop.modes
    n = modes.n
    counts = np.zeros(n, dtype=int)
    if len(events):
        switching = events[events["event"].isin(["on", "off"])]
        found = switching.groupby("mode").size()
        counts[found.index.to_numpy(dtype=int) - 1] = found.to_numpy()
    return pd.DataFrame(
        {
            "frequency [rad/s]": modes.frequencies,
            "band": band,
            "time_in_band [s]": per_mode.settle - times[0],
            "switches": counts,
            "fuel": per_mode.fuel,
            "energy": per_mode.energy,
            "peak": per_mode.peak,
            "unrealizable share": unrealizable_share(modes),
        },
        index=pd.RangeIndex(1, n + 1, name="mode"),
    )


def simulate(
    loop: ClosedLoop | SimulationSource,
    x0: ArrayLike | None = None,
    timepts: ArrayLike | None = None,
    *,
    law: str | None = None,
    method: str = "exact",
    band: ArrayLike | None = None,
    solver: Mapping[str, Any] | None = None,
    max_memory: int | None = None,
) -> SimulationResult:
    """Simulate a closed loop from the physical initial state `x0`.

    The metrics (time in band, fuel, energy, peak, realizability) are
    computed on the solution itself, not on `timepts`: in closed form for
    the exact routes (`workbench.numerics.metrics`), on an internal grid
    fine for the dynamics for ``'python-control'``; the output times only
    choose where the trajectory is reported.

    Parameters
    ----------
    loop : ClosedLoop or Design
        From `closed_loop` (or `Design.closed_loop`), or a design whose
        law `law` is closed around its plant (None: uncontrolled), with
        the design's ``[simulation]`` initial state, times and band as
        defaults.
    x0 : array_like, shape (2n,)
        Initial physical state ``[q'(0); q(0)]`` at ``timepts[0]``.
    timepts : array_like
        Strictly increasing output times [s].
    law : str, optional
        With a design: the name of one of its ``[laws]``.
    method : {'exact', 'python-control'}
        ``'exact'``: the closed-form modal solutions, Eq. (17) for linear
        laws and Eqs. (20a)-(20c) event by event, with Filippov sliding,
        for the relay; ``'python-control'``:
        `control.input_output_response` on ``loop.system``.
    band : float or array_like, optional
        Tolerance band on each mode's amplitude ``sqrt(xi^2 + eta^2)`` for
        the time-in-band metric; the deadbands by default for the relay,
        required for linear laws.
    solver : dict, optional
        `scipy.integrate.solve_ivp` settings (``method``, ``rtol``,
        ``atol``, ``max_step``, ...) for ``'python-control'``; default
        `DEFAULT_SOLVERS`.
    max_memory : int, optional
        Refuse a run whose trajectories would take more than this [bytes]
        (default 500 MB, or the design's ``[limits] memory_mb``).

    Returns
    -------
    SimulationResult

    Examples
    --------
    >>> import numpy as np
    >>> from workbench import (DualSpinSpacecraft, ModalDamping, closed_loop,
    ...                        modal_analysis, simulate)
    >>> modes = modal_analysis(DualSpinSpacecraft.paper_1979().system())
    >>> loop = closed_loop(modes, ModalDamping(0.4))
    >>> x0 = np.zeros(16); x0[2] = 0.02
    >>> result = simulate(loop, x0, np.linspace(0, 30, 301), band=1e-3)
    >>> bool(np.abs(result.w[:, -1]).max() < 1e-4)
    True
    """
    if solver is not None and not isinstance(solver, Mapping):
        raise ArgumentTypeError(
            f"solver must be a dict of solve_ivp settings (or None); got {described(solver)}"
        )
    request = _request(loop, x0, timepts, law, method, band, max_memory)
    return _result(request, method, _solve(request, method, solver))


@dataclass(frozen=True)
class _Request:
    """What `simulate` runs, its arguments checked."""

    loop: ClosedLoop
    x0: FloatArray
    w0: FloatArray
    times: FloatArray
    band: FloatArray
    max_memory: int


def _request(
    loop: ClosedLoop | SimulationSource,
    x0: ArrayLike | None,
    timepts: ArrayLike | None,
    law: str | None,
    method: str,
    band: ArrayLike | None,
    max_memory: int | None,
) -> _Request:
    """`simulate`'s arguments, a source's defaults taken, checked in order."""
    if isinstance(loop, SimulationSource):
        case = loop.simulation_case(law, x0=x0, timepts=timepts, band=band, max_memory=max_memory)
        loop, x0, timepts, band, max_memory = (
            case.loop,
            case.x0,
            case.timepts,
            case.band,
            case.max_memory,
        )
    elif law is not None:
        raise ArgumentTypeError(
            "law names a design's law; pass a Design, or a ClosedLoop without law"
        )
    if not isinstance(loop, ClosedLoop):
        raise ArgumentTypeError(f"loop must be a ClosedLoop or a Design; got {described(loop)}")
    if x0 is None or timepts is None:
        raise ArgumentTypeError(
            "x0 and timepts are required (a design without [simulation] has none)"
        )
    if method not in METHODS:
        raise ArgumentError(
            f"method must be one of {', '.join(map(repr, METHODS))}; got {described(method)}"
        )
    limit = (
        MAX_MEMORY if max_memory is None else integer_in_range(max_memory, "max_memory", 1, 2**62)
    )
    modes = loop.modes
    initial: FloatArray = as_vector(x0, "x0")
    if initial.size != 2 * modes.n:
        raise DimensionError(
            f"x0 has length {initial.size}; expected {2 * modes.n} (the state [q'; q])"
        )
    times = _check_times(timepts)
    bands = _band(loop, band)
    w0 = modes.to_modal(initial)
    if loop.dt is not None:
        if not np.allclose(np.diff(times), loop.dt, rtol=1e-9, atol=0):
            raise ArgumentError(f"timepts of a sampled loop must step by its dt = {loop.dt:g} s")
    rows = 8 * modes.n if loop.observer is not None else 6 * modes.n
    check_memory(times.size, rows, limit, f"timepts ({times.size} time points)", "max_memory")
    return _Request(loop, initial, w0, times, bands, limit)


def _solve(request: _Request, method: str, solver: Mapping[str, Any] | None) -> _Route:
    """The route of `method`: its solution on the request's times (``x`` given)."""
    loop, times, band, w0 = request.loop, request.times, request.band, request.w0
    modes = loop.modes
    if method == "exact" and loop.dt is not None:
        with np.errstate(over="ignore", invalid="ignore"):
            w, estimate, forces = _sampled_exact(loop, w0, times.size - 1)
        if not (np.all(np.isfinite(w)) and np.all(np.isfinite(estimate))):
            raise NumericalError(
                f"the response overflows within the horizon of "
                f"{times[-1] - times[0]:g} s (an unstable design)"
            )
        x = modes.to_physical(w)
        estimate = np.vstack([estimate, modes.to_physical(estimate)])
        events, slides = _detected_events(loop, times, w, forces), _no_slides()
        per_mode = _held_pairs(modes, w, forces, loop.dt, times[0], band)
        return w, x, forces, events, slides, per_mode, estimate
    if method == "exact":
        if loop.observer is not None:
            raise ArgumentError(
                "the exact route of a continuous loop through an observer is not built; "
                "use method='python-control', or a sampled loop (dt)"
            )
        w, _, forces, events, slides, per_mode, _ = _exact(loop, w0, times, band)
        return w, modes.to_physical(w), forces, events, slides, per_mode, None  # Eq. (9)
    return _python_control(
        loop, loop.initial_state(request.x0), times, solver, band, request.max_memory
    )


def _result(request: _Request, method: str, route: _Route) -> SimulationResult:
    """The `SimulationResult` of a route's solution."""
    loop, times, band = request.loop, request.times, request.band
    w, x, forces, events, slides, per_mode, estimate = route
    table = _metrics(loop, times, events, per_mode, band)
    return SimulationResult(
        name=loop.name,
        signal_names=tuple(loop.system.output_labels),
        run=_run_metrics(per_mode, times),
        switches=int(table["switches"].sum()),
        time=read_only(times),
        x=read_only(np.array(x)),
        w=read_only(np.array(w)),
        forces=read_only(np.array(forces)),
        events=events,
        sliding=slides,
        metrics=table,
        law=loop.name,
        method=method,
        band=read_only(band),
        realizability=realizability_from_gramian(loop.modes, per_mode.gramian),
        loop=loop,
        estimate=None if estimate is None else read_only(np.array(estimate)),
    )
