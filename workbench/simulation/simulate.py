"""Simulation of closed loops: the exact modal route and python-control's."""

from dataclasses import dataclass, field

import control
import numpy as np
import pandas as pd

from .._checks import as_vector, read_only
from ..errors import DimensionError
from ..laws import RelayControl
from ..laws.realizability import realizability_residual, unrealizable_share
from ..loops import ClosedLoop
from . import exact

__all__ = ["SimulationResult", "simulate", "METHODS", "DEFAULT_SOLVERS"]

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


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """A simulated closed loop.

    Attributes
    ----------
    time : ndarray, shape (N,)
        [s].
    x : ndarray, shape (2n, N)
        Physical state ``[q'; q]``.
    w : ndarray, shape (2n, N)
        Modal state ``[xi1, eta1, ...]``.
    forces : ndarray, shape (2n, N)
        Modal control forces ``[Y1, Z1, ...]`` (Eq. 15).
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
    band : ndarray, shape (n,)
        The tolerance band on the mode amplitude ``sqrt(xi^2 + eta^2)``.
    realizability : float
        ``rho`` of the whole force history (`realizability_residual`).
    loop : ClosedLoop
    """

    time: np.ndarray
    x: np.ndarray
    w: np.ndarray
    forces: np.ndarray
    events: pd.DataFrame = field(repr=False)
    sliding: pd.DataFrame = field(repr=False)
    metrics: pd.DataFrame = field(repr=False)
    law: str
    method: str
    band: np.ndarray = field(repr=False)
    realizability: float
    loop: ClosedLoop = field(repr=False)
    estimate: np.ndarray = field(default=None, repr=False)

    @property
    def signal_names(self):
        """Names of the rows of `w`, `x`, `forces` (and the estimate)."""
        return tuple(self.loop.system.output_labels)

    def _rows(self):
        blocks = [self.w, self.x, self.forces]
        if self.estimate is not None:
            blocks.append(self.estimate)
        return np.vstack(blocks)

    def to_pandas(self):
        """Time series: one row per time point, a column per signal."""
        return pd.DataFrame(
            self._rows().T, columns=list(self.signal_names), index=pd.Index(self.time, name="time")
        )

    def signal(self, name):
        """One named signal (``theta2_dot``, ``eta3``, ``Z1``, ``zeta1_hat``, ...)."""
        names = self.signal_names
        if name not in names:
            raise KeyError(f"no signal {name!r}; known: {', '.join(names)}")
        return self._rows()[names.index(name)]

    def __repr__(self):
        return (
            f"SimulationResult(law={self.law!r}, method={self.method!r}, "
            f"t=[{self.time[0]:g}, {self.time[-1]:g}] s, {self.time.size} points, "
            f"{len(self.events)} events)"
        )


def _check_times(timepts):
    times = as_vector(timepts, "timepts")
    if times.size < 2 or np.any(np.diff(times) <= 0):
        raise ValueError("timepts must hold at least two strictly increasing times [s]")
    return times


def _band(loop, band):
    n = loop.modes.n
    if band is None:
        if isinstance(loop.law, RelayControl):
            return loop.law.deadbands_for(n)
        raise ValueError("band is needed for a linear law (the relay's is its deadband)")
    band = np.broadcast_to(np.asarray(band, dtype=float), (n,)).copy()
    if np.any(~np.isfinite(band)) or np.any(band < 0):
        raise ValueError(f"band must be finite and nonnegative; got {band.tolist()}")
    return band


def _exact(loop, w0, times):
    modes, law = loop.modes, loop.law
    frequencies, n = modes.frequencies, modes.n
    tau = times - times[0]
    duration = float(tau[-1])
    if not isinstance(law, RelayControl):
        rates = np.zeros(n) if law is None else law.rates_for(n)
        w = exact.damped_response(frequencies, rates, w0, tau)
        forces = _force_law(loop)(w)
        return w, None, forces, _no_events(), _no_slides(), None, None
    gains, deadbands = law.gains_for(n), law.deadbands_for(n)
    w, forces = np.empty((2 * n, tau.size)), np.zeros((2 * n, tau.size))
    events, slides, integrals = [], [], []
    for r in range(n):
        segments = exact.relay_segments(
            frequencies[r], gains[r], deadbands[r], w0[2 * r], w0[2 * r + 1], duration
        )
        xi, eta, level = exact.evaluate_segments(
            frequencies[r], gains[r], deadbands[r], segments, tau
        )
        w[2 * r], w[2 * r + 1] = xi, eta
        forces[2 * r + 1] = level / frequencies[r]
        integrals.append(exact.segment_metrics(frequencies[r], gains[r], deadbands[r], segments))
        events += _segment_events(r, frequencies[r], gains[r], segments, times[0])
        slides += [
            (r + 1, 1 if s.regime == exact.SLIDE_UPPER else -1, times[0] + s.start,
             times[0] + s.stop, s.stop - s.start)
            for s in segments
            if s.regime in (exact.SLIDE_UPPER, exact.SLIDE_LOWER)
        ]
    events = pd.DataFrame(events, columns=_EVENT_COLUMNS).sort_values("time", kind="stable")
    events = events.reset_index(drop=True)
    return w, None, forces, events, pd.DataFrame(slides, columns=_SLIDE_COLUMNS), integrals, None


def _level(segment, frequency, gain, at_start):
    """Relay level ``u_r`` at the start (or end) of a segment."""
    if segment.regime == exact.ABOVE:
        return -gain
    if segment.regime == exact.BELOW:
        return gain
    if segment.regime == exact.INSIDE:
        return 0.0
    return frequency**2 * segment.xi if at_start else 0.0  # slide: w^2 xi -> 0


def _segment_events(r, frequency, gain, segments, start):
    events = []
    for before, after in zip(segments, segments[1:]):
        time = start + after.start
        level_before = _level(before, frequency, gain, at_start=False)
        level_after = _level(after, frequency, gain, at_start=True)
        if after.regime in (exact.SLIDE_UPPER, exact.SLIDE_LOWER):
            kind = "slide_start"
        elif before.regime in (exact.SLIDE_UPPER, exact.SLIDE_LOWER):
            kind = "slide_end"
        else:
            kind = "on" if after.regime != exact.INSIDE else "off"
        events.append((time, r + 1, kind, after.xi, after.eta, level_before, level_after))
    return events


def _force_law(loop):
    """``w -> [Y; Z]`` of the loop's law, on plain arrays."""
    if loop.law is None:
        return np.zeros_like
    frequencies = loop.modes.frequencies
    return lambda w: loop.law.forces(frequencies, w)


def _sampled_exact(loop, w0, steps):
    sampled = loop.observer.to_statespace(dt=loop.dt)
    n2 = 2 * loop.modes.n
    return exact.sampled_observer_loop(
        loop.modes.frequencies, _force_law(loop), loop.observer.C, loop.modes.A,
        (np.asarray(sampled.A), np.asarray(sampled.B)), w0, np.zeros(n2), steps, loop.dt,
    )


def _no_events():
    return pd.DataFrame(columns=_EVENT_COLUMNS)


def _no_slides():
    return pd.DataFrame(columns=_SLIDE_COLUMNS)


def _python_control(loop, state0, times, solver):
    settings = dict(DEFAULT_SOLVERS["linear" if loop.is_linear else "relay"])
    if solver is not None:
        settings = dict(solver)
    method = settings.pop("method", None)
    kwargs = {"solve_ivp_method": method} if method else {}
    response = control.input_output_response(
        loop.system, times, 0.0, state0, solve_ivp_kwargs=settings, **kwargs
    )
    n2 = 2 * loop.modes.n
    outputs = np.atleast_2d(response.outputs)
    w, x, forces = outputs[:n2], outputs[n2 : 2 * n2], outputs[2 * n2 : 3 * n2]
    estimate = outputs[3 * n2 :] if loop.observer is not None else None
    events = _detected_events(loop, times, w, forces)
    return w, x, forces, events, _no_slides(), None, estimate


def _detected_events(loop, times, w, forces):
    """Relay switchings read off sampled levels.

    Continuous loops: at the crossing of ``eta = +-d`` interpolated within
    the sample interval. Sampled loops (the relay acts on ``eta_hat`` at
    the samples): at the sample where the new level starts.
    """
    if loop.is_linear:
        return _no_events()
    modes, law = loop.modes, loop.law
    deadbands = law.deadbands_for(modes.n)
    rows = []
    for r in range(modes.n):
        level = forces[2 * r + 1] * modes.frequencies[r]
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


def _metrics(loop, times, w, forces, events, integrals, band):
    modes = loop.modes
    n = modes.n
    amplitude = np.hypot(w[0::2], w[1::2])
    outside = amplitude > band[:, None] * (1.0 + 1e-9)
    settle = np.empty(n)
    for r in range(n):
        index = np.flatnonzero(outside[r])
        if index.size == 0:
            settle[r] = times[0]
        elif index[-1] == times.size - 1:
            settle[r] = np.nan  # still outside at the end
        else:
            settle[r] = times[index[-1] + 1]
    z = forces[1::2]
    if loop.dt is not None:  # forces held over each step
        held = z[:, :-1]
        fuel = np.abs(held).sum(axis=1) * loop.dt
        energy = (held**2).sum(axis=1) * loop.dt
        peak = np.abs(z).max(axis=1)
    elif integrals is None:
        fuel = np.trapezoid(np.abs(z), times, axis=1)
        energy = np.trapezoid(z**2, times, axis=1)
        peak = np.abs(z).max(axis=1)
    else:
        fuel, energy, peak = (np.array(values) for values in zip(*integrals))
    counts = np.zeros(n, dtype=int)
    if len(events):
        switching = events[events["event"].isin(["on", "off"])]
        found = switching.groupby("mode").size()
        counts[found.index.to_numpy(dtype=int) - 1] = found.to_numpy()
    return pd.DataFrame(
        {
            "frequency [rad/s]": modes.frequencies,
            "band": band,
            "time_in_band [s]": settle - times[0],
            "switches": counts,
            "fuel": fuel,
            "energy": energy,
            "peak": peak,
            "unrealizable share": unrealizable_share(modes),
        },
        index=pd.RangeIndex(1, n + 1, name="mode"),
    )


def simulate(loop, x0=None, timepts=None, *, law=None, method="exact", band=None,
             solver=None):
    """Simulate a closed loop from the physical initial state `x0`.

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
    if hasattr(loop, "closed_loop") and hasattr(loop, "simulation"):  # a Design
        design, spec = loop, loop.simulation
        loop = design.closed_loop(law)
        if spec is not None:
            x0 = spec.initial_state if x0 is None else x0
            timepts = spec.timepts() if timepts is None else timepts
            if band is None and not isinstance(loop.law, RelayControl):
                band = spec.band
    elif law is not None:
        raise TypeError("law names a design's law; pass a Design, or a ClosedLoop without law")
    if not isinstance(loop, ClosedLoop):
        raise TypeError(f"loop must be a ClosedLoop or a Design; got {type(loop).__name__}")
    if x0 is None or timepts is None:
        raise TypeError("x0 and timepts are required (a design without [simulation] has none)")
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(map(repr, METHODS))}; got {method!r}")
    modes = loop.modes
    x0 = as_vector(x0, "x0")
    if x0.size != 2 * modes.n:
        raise DimensionError(
            f"x0 has length {x0.size}; expected {2 * modes.n} (the state [q'; q])"
        )
    times = _check_times(timepts)
    band = _band(loop, band)
    w0 = modes.to_modal(x0)
    if loop.dt is not None:
        steps = times.size - 1
        if not np.allclose(np.diff(times), loop.dt, rtol=1e-9, atol=0):
            raise ValueError(
                f"timepts of a sampled loop must step by its dt = {loop.dt:g} s"
            )
    if method == "exact" and loop.dt is not None:
        w, estimate, forces = _sampled_exact(loop, w0, steps)
        x = modes.to_physical(w)
        estimate = np.vstack([estimate, modes.to_physical(estimate)])
        events, slides, integrals = _detected_events(loop, times, w, forces), _no_slides(), None
    elif method == "exact":
        if loop.observer is not None:
            raise NotImplementedError(
                "the exact route of a continuous loop through an observer is not built; "
                "use method='python-control', or a sampled loop (dt)"
            )
        w, x, forces, events, slides, integrals, estimate = _exact(loop, w0, times)
        x = modes.to_physical(w)  # Eq. (9)
    else:
        w, x, forces, events, slides, integrals, estimate = _python_control(
            loop, loop.initial_state(x0), times, solver
        )
    metrics = _metrics(loop, times, w, forces, events, integrals, band)
    return SimulationResult(
        time=read_only(times),
        x=read_only(np.array(x)),
        w=read_only(np.array(w)),
        forces=read_only(np.array(forces)),
        events=events,
        sliding=slides,
        metrics=metrics,
        law=loop.name,
        method=method,
        band=read_only(band),
        realizability=realizability_residual(modes, forces, times),
        loop=loop,
        estimate=None if estimate is None else read_only(np.array(estimate)),
    )
