r"""The relay with deadband on one general 2 x 2 modal block, exactly.

`exact.relay_segments` solves the paper's relay on an undamped pair. The
general modal form (`workbench.numerics.eigen.general_modes`) also holds
damped or unstable oscillatory blocks and the Jordan blocks of rigid-body
modes; each pair evolves alone, ``[xi, eta]' = J [xi, eta] + [0, Z]``.
These kernels solve the relay on one such block, event by event, on plain
floats and arrays, into the same `exact.Segment` pieces.

Oscillatory block ``J = [[sigma, omega], [-omega, sigma]]`` (``omega > 0``,
``sigma`` of either sign)
    The force is ``Z = u / omega``, so that
    ``xi'' - 2 sigma xi' + (sigma^2 + omega^2) xi = u``: ``u`` is the force
    on the modal oscillator, as in the paper. The relay switches on ``eta``
    with the paper's rule and deadband (`workbench.laws.modal.relay_levels`):
    ``u = -k`` for ``eta > d``, ``+k`` for ``eta < -d``, 0 inside. With
    ``sigma = 0`` every result is `exact`'s.

    Between switchings the pair turns clockwise at ``omega`` and decays
    (grows) as ``exp(sigma t)`` about the centre ``c = -J^{-1} [0, Z] =
    (u, -sigma u / omega) / (sigma^2 + omega^2)`` of its level:
    ``x(t) = c + exp(sigma t) R(omega t) (x0 - c)``. In polar form about the
    centre, ``eta(t) = c_eta + rho exp(sigma t) sin(phi - omega t)``, whose
    rate vanishes where ``phi + beta - omega t = pi/2 (mod pi)``, ``tan beta =
    sigma / omega``: between those instants, half a period apart, ``eta`` is
    monotone, so the first crossing of an edge ``eta = +-d`` is the root of
    the first such piece whose ends bracket it (`scipy.optimize.brentq`).
    A growing spiral skips the half-turns in which its envelope
    ``rho exp(sigma t)`` cannot reach the edge; a crossing that passes the
    edge by less than ``1e-12 d`` is a tangency and does not switch.

    Where both vector fields point at an edge (on ``eta = d``:
    ``0 < -omega xi + sigma d < k / omega``) the Filippov solution slides
    along it: the equivalent force holds ``eta' = 0``,
    ``Z_eq = omega xi - sigma d`` (level ``u_eq = omega Z_eq``), and
    ``xi' = sigma xi + omega d``, an exponential (linear for ``sigma = 0``)
    towards or away from ``-omega d / sigma``. The slide ends in closed form
    where ``u_eq`` leaves ``[-k, 0]``: at ``u_eq = 0`` into the band, at
    ``u_eq = -k`` (possible for ``sigma != 0``) above it. On ``eta = -d``
    everything is mirrored.

Rigid block ``J = [[0, 1], [0, 0]]`` (``xi`` position-like, ``eta``
velocity-like)
    The force is ``Z = u`` (``xi'' = u``), the attitude bang-bang with
    deadband: it switches on the phase plane's time-optimal parabola,
    ``s = xi + eta |eta| / (2 k)``, ``u = -k`` for ``s > d``, ``+k`` for
    ``s < -d``, 0 for ``|s| <= d`` (the closed band). Under ``u = -k`` with
    ``eta > 0`` the state rides a parabola of constant ``s``: the braking
    arc lies on a switching curve. On every arc ``xi`` is quadratic in
    time, so each switching instant is a root of a quadratic, in closed
    form. The regimes:

    - ``"above"`` (``u = -k``, ``s > d``): ``s`` constant until ``eta = 0``
      at the apex ``A = xi + eta^2 / (2k)``, then ``s = A - k t'^2``: reaches
      ``s = d`` with ``eta = -sqrt(k (A - d))`` and coasts;
    - ``"inside"`` (``u = 0``): ``eta`` constant, ``s`` moves at ``eta``
      to the edge ahead (``s = d`` for ``eta > 0``), where it brakes; at
      rest (``eta = 0``) it stays;
    - ``"brake+"`` (``u = -k``, ``eta > 0`` on ``s = d``): rides the edge
      (``u = 0`` would leave the band at once, ``u = -k`` keeps ``s = d``)
      until ``eta = 0``, and rests at ``xi = d``;
    - ``"below"`` and ``"brake-"``: the mirror images.

    From ``s > d`` the state thus reaches ``s = d``, coasts through the band
    to ``s = -d``, brakes along it and rests at ``(-d, 0)``. The braking
    arcs are regimes of their own, so nothing chatters: the relay rule at a
    point of the edge reads 0, the braking level is the limit of the rule
    just outside it.

A zero gain leaves the block uncontrolled: one ``"inside"`` piece (the
free spiral; a rigid block drifts, ``xi = xi0 + eta0 t``).

Regimes: ``"inside"``, ``"above"``, ``"below"``, ``"slide+"``, ``"slide-"``
(`exact`'s, the same meanings) and, for the rigid block, `BRAKE_UPPER`
(``"brake+"``) and `BRAKE_LOWER` (``"brake-"``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Protocol

import numpy as np
import scipy.optimize

from ..errors import ArgumentError, DimensionError, ResourceLimitError
from ..numerics import metrics
from ..types import ArrayLike, FloatArray
from .exact import ABOVE, BELOW, INSIDE, MAX_SEGMENTS, SLIDE_LOWER, SLIDE_UPPER, Segment

__all__ = [
    "BLOCK_RELAY_KINDS",
    "BRAKE_UPPER",
    "BRAKE_LOWER",
    "block_relay_segments",
    "evaluate_block_segments",
    "block_segment_metrics",
    "block_relay_settling",
]

#: The kinds of block the relay is solved on (``"real"`` blocks are not).
BLOCK_RELAY_KINDS = ("oscillatory", "rigid")

#: A rigid block braking on ``s = +d`` (``u = -k``, ``eta > 0``) / on
#: ``s = -d`` (``u = +k``, ``eta < 0``).
BRAKE_UPPER, BRAKE_LOWER = "brake+", "brake-"

#: A crossing passing an edge by less than this times d is a tangency (as
#: `exact`: a pair inside on a circle of radius up to d (1 + this) stays).
_TANGENT_RTOL = 1e-12

#: Monotone pieces of a rotation searched for the first crossing after the
#: skipped ones: a decaying spiral crosses within three, a growing one
#: within two more half-turns once its envelope reaches the edge.
_PIECES = 8

#: Relative tolerance of the switching instants.
_XTOL = 1e-14

_MIRRORED = {BRAKE_LOWER: BRAKE_UPPER, BRAKE_UPPER: BRAKE_LOWER}

_EPS4 = 4.0 * np.finfo(float).eps  # the smallest rtol brentq accepts

#: The rotation's edges by direction of ``eta`` (-1 falling, +1 rising).
_TARGETS = {ABOVE: {-1: 1.0}, BELOW: {1: -1.0}, INSIDE: {-1: -1.0, 1: 1.0}}


class _Block(Protocol):
    """What the drivers ask of a block (oscillatory or rigid)."""

    @property
    def gain(self) -> float: ...

    def initial_regime(self, xi: float, eta: float) -> str: ...

    def next_event(
        self, regime: str, xi: float, eta: float, horizon: float
    ) -> tuple[float, float, float, str]: ...

    def evaluate(
        self, segment: Segment, tau: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]: ...

    def integrals(self, segment: Segment) -> tuple[float, float, float]: ...

    def last_above(self, segment: Segment, limit: float) -> float | None: ...


def _block(block: ArrayLike, kind: str, gain: float, deadband: float) -> _Block:
    """The block's kernel, after checking its form and the relay's parameters."""
    if kind not in BLOCK_RELAY_KINDS:
        raise ArgumentError(f"kind is {kind!r}; expected one of {BLOCK_RELAY_KINDS}")
    matrix = np.asarray(block, dtype=float)
    if matrix.shape != (2, 2):
        raise DimensionError(f"block has shape {matrix.shape}; expected (2, 2)")
    k, d = float(gain), float(deadband)
    if not (math.isfinite(k) and k >= 0.0 and math.isfinite(d) and d >= 0.0):
        raise ArgumentError(f"gain {k!r} and deadband {d!r} must be finite and >= 0")
    slack = 1e-12 * float(np.abs(matrix).max())
    if kind == "rigid":
        if np.abs(matrix - [[0.0, 1.0], [0.0, 0.0]]).max() > slack:
            raise ArgumentError(f"a rigid block is [[0, 1], [0, 0]]; got {matrix.tolist()}")
        return _Rigid(k, d)
    sigma, omega = float(matrix[0, 0]), float(matrix[0, 1])
    unlike = max(abs(matrix[1, 1] - sigma), abs(matrix[1, 0] + omega))
    if not (omega > 0.0 and unlike <= slack and math.isfinite(sigma)):
        raise ArgumentError(
            f"an oscillatory block is [[sigma, omega], [-omega, sigma]] with omega > 0; "
            f"got {matrix.tolist()}"
        )
    return _Oscillatory(sigma, omega, k, d)


def block_relay_segments(
    block: ArrayLike,
    kind: str,
    gain: float,
    deadband: float,
    xi0: float,
    eta0: float,
    duration: float,
    *,
    max_segments: int = MAX_SEGMENTS,
) -> list[Segment]:
    """The exact relay solution of one block over ``[0, duration]``.

    Parameters
    ----------
    block : array_like, shape (2, 2)
        ``J``: ``[[sigma, omega], [-omega, sigma]]`` (``omega > 0``
        [rad/s], ``sigma`` [1/s]) or ``[[0, 1], [0, 0]]``.
    kind : str
        ``"oscillatory"`` or ``"rigid"`` (`BLOCK_RELAY_KINDS`).
    gain, deadband : float
        ``k >= 0`` and ``d >= 0``.
    xi0, eta0 : float
        Initial state.
    duration : float
        Final time [s].
    max_segments : int, optional
        The most pieces the solution may have (`exact.MAX_SEGMENTS`): a
        relay far too weak for an unstable block switches without end.

    Returns
    -------
    list of Segment
        Consecutive pieces covering ``[0, duration]``.

    Raises
    ------
    ResourceLimitError
        If the solution needs more than `max_segments` pieces.
    """
    kernel = _block(block, kind, gain, deadband)
    t, xi, eta = 0.0, float(xi0), float(eta0)
    if kernel.gain == 0.0:  # uncontrolled: one free motion
        return [Segment(0.0, duration, INSIDE, xi, eta)]
    segments: list[Segment] = []
    regime = kernel.initial_regime(xi, eta)
    while t < duration:
        if len(segments) >= max_segments:
            raise ResourceLimitError(
                f"more than {max_segments} relay segments before t = {t:g} s (gain "
                f"{kernel.gain:g} is very weak for this {kind} block)"
            )
        tau, xi_end, eta_end, following = kernel.next_event(regime, xi, eta, duration - t)
        stop = min(t + tau, duration)
        if stop > t or not segments:
            segments.append(Segment(t, stop, regime, xi, eta))
        if t + tau >= duration:
            break
        t, xi, eta, regime = t + tau, xi_end, eta_end, following
    return segments


def evaluate_block_segments(
    block: ArrayLike,
    kind: str,
    gain: float,
    deadband: float,
    segments: Sequence[Segment],
    times: ArrayLike,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """State and relay level of one block at `times`.

    Parameters
    ----------
    block : array_like, shape (2, 2)
        ``J`` of the block.
    kind : str
        ``"oscillatory"`` or ``"rigid"``.
    gain, deadband : float
        ``k >= 0`` and ``d >= 0``.
    segments : sequence of Segment
        The block's solution (`block_relay_segments`).
    times : array_like
        Times from the start of the solution [s].

    Returns
    -------
    xi, eta, level : ndarray
        ``level`` is ``u`` (the Filippov equivalent ``u_eq`` while sliding,
        the braking level on a braking arc); the modal force is
        ``Z = level / omega`` (oscillatory) or ``Z = level`` (rigid).
    """
    kernel = _block(block, kind, gain, deadband)
    times = np.asarray(times, dtype=float)
    starts = np.array([s.start for s in segments])
    index = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(segments) - 1)
    xi, eta, level = np.empty_like(times), np.empty_like(times), np.empty_like(times)
    for number in np.unique(index):
        segment = segments[number]
        chosen = index == number
        xi[chosen], eta[chosen], level[chosen] = kernel.evaluate(
            segment, times[chosen] - segment.start
        )
    return xi, eta, level


def block_segment_metrics(
    block: ArrayLike, kind: str, gain: float, deadband: float, segments: Sequence[Segment]
) -> tuple[float, float, float]:
    """Exact ``int |Z| dt``, ``int Z^2 dt`` and ``max |Z|`` of one block.

    As `exact.segment_metrics`: ``Z`` is constant on every piece but a
    slide, where the relay chatters so fast that the pair follows the
    Filippov solution; with ``d > 0`` it fires at full force ``k / omega``
    for the fraction ``|Z_eq| / (k / omega)`` of the time, so
    ``int |Z| = int |Z_eq|`` and ``int Z^2 = (k / omega) int |Z_eq|``, in
    closed form for the exponential ``xi`` of the slide; with ``d = 0`` it
    chatters between ``-k`` and ``+k``, ``|Z| = k / omega`` throughout.

    Parameters
    ----------
    block : array_like, shape (2, 2)
        ``J`` of the block.
    kind : str
        ``"oscillatory"`` or ``"rigid"``.
    gain, deadband : float
        ``k >= 0`` and ``d >= 0``.
    segments : sequence of Segment
        The block's solution (`block_relay_segments`).

    Returns
    -------
    fuel, energy, peak : float
        ``int |Z| dt``, ``int Z^2 dt`` and ``max |Z|``.
    """
    kernel = _block(block, kind, gain, deadband)
    fuel = energy = peak = 0.0
    for segment in segments:
        piece_fuel, piece_energy, piece_peak = kernel.integrals(segment)
        fuel, energy, peak = fuel + piece_fuel, energy + piece_energy, max(peak, piece_peak)
    return fuel, energy, peak


def block_relay_settling(
    block: ArrayLike,
    kind: str,
    gain: float,
    deadband: float,
    segments: Sequence[Segment],
    band: float,
) -> float:
    """Exact time a relay-controlled block enters its band for good.

    The last instant the amplitude ``hypot(xi, eta)`` is above
    ``band (1 + metrics.BAND_RTOL)``, as `exact.relay_settling`: the
    segments are searched from the last one back. On a rigid arc or a
    slide the squared amplitude is monotone between closed-form instants;
    on a rotation about ``c != 0`` it is bounded by its ends and its
    curvature (``|g''| <= 2 |J|^2 r (2 r + |c|)``, ``r`` the distance from
    the centre) on bisected pieces, and the crossing is found by
    root-finding where its rate is proven negative.

    Parameters
    ----------
    block : array_like, shape (2, 2)
        ``J`` of the block.
    kind : str
        ``"oscillatory"`` or ``"rigid"``.
    gain, deadband : float
        ``k >= 0`` and ``d >= 0``.
    segments : sequence of Segment
        The block's solution (`block_relay_segments`).
    band : float
        The band on the amplitude ``sqrt(xi^2 + eta^2)``.

    Returns
    -------
    float
        0 if never outside, NaN if outside at the end of the last segment.
    """
    kernel = _block(block, kind, gain, deadband)
    limit = (float(band) * (1.0 + metrics.BAND_RTOL)) ** 2
    for number, segment in enumerate(reversed(segments)):
        last = kernel.last_above(segment, limit)
        if last is None:
            continue
        if last >= segment.stop - segment.start:
            return math.nan if number == 0 else segment.stop
        return segment.start + last
    return 0.0


# --- the oscillatory block -------------------------------------------------------------


@dataclass(frozen=True)
class _Oscillatory:
    """``J = [[sigma, omega], [-omega, sigma]]`` under the relay on ``eta``."""

    sigma: float
    omega: float
    gain: float
    deadband: float

    def level(self, regime: str) -> float:
        """``u`` of a rotation regime."""
        return {ABOVE: -self.gain, BELOW: self.gain}.get(regime, 0.0)

    def spiral(self, regime: str, xi: float, eta: float) -> _Spiral:
        """The rotation of `regime` from ``(xi, eta)``."""
        scale = self.level(regime) / (self.sigma**2 + self.omega**2)
        centre_xi, centre_eta = scale, -self.sigma * scale / self.omega
        return _Spiral(
            self.sigma, self.omega, centre_xi, centre_eta, xi - centre_xi, eta - centre_eta, eta
        )

    def initial_regime(self, xi: float, eta: float) -> str:
        """The regime a state in the band (or outside it) starts or lands in."""
        w, s, k, d = self.omega, self.sigma, self.gain, self.deadband
        if eta > d:
            return ABOVE
        if eta < -d:
            return BELOW
        if eta == d:
            rate = -w * xi + s * d  # eta' under u = 0: > 0 leaves the band
            if rate > 0.0:
                return SLIDE_UPPER if rate - k / w < 0.0 else ABOVE
        if eta == -d:
            rate = -w * xi - s * d
            if rate < 0.0:
                return SLIDE_LOWER if rate + k / w > 0.0 else BELOW
        return INSIDE

    def next_event(
        self, regime: str, xi: float, eta: float, horizon: float
    ) -> tuple[float, float, float, str]:
        """Time to the next switching, the state there, and the next regime."""
        if regime in (SLIDE_UPPER, SLIDE_LOWER):
            return self._slide_event(regime, xi)
        d = self.deadband
        if (
            regime == INSIDE
            and self.sigma <= 0.0
            and math.hypot(xi, eta) <= d * (1.0 + _TANGENT_RTOL)
        ):
            return math.inf, xi, eta, INSIDE  # a circle or inward spiral within the band
        spiral = self.spiral(regime, xi, eta)
        targets = {direction: sign * d for direction, sign in _TARGETS[regime].items()}
        tau, edge = spiral.first_crossing(targets, horizon, _TANGENT_RTOL * d)
        if not math.isfinite(tau):
            return math.inf, xi, eta, regime
        xi_end, _ = spiral.at(tau)
        return tau, xi_end, edge, self.initial_regime(xi_end, edge)

    def _slide_event(self, regime: str, xi: float) -> tuple[float, float, float, str]:
        w, s = self.omega, self.sigma
        sign = 1.0 if regime == SLIDE_UPPER else -1.0
        edge = sign * self.deadband
        rate = s * xi + w * edge  # xi' on the slide
        released = s * edge / w  # u_eq = 0 here: the slide ends into the band
        saturated = released - sign * self.gain / w**2  # u_eq = -+k: ends outside
        if rate == 0.0:  # the slide's equilibrium
            return math.inf, xi, edge, regime
        if (rate > 0.0) == (released > saturated):
            target, following = released, INSIDE
        else:
            target, following = saturated, (ABOVE if sign > 0.0 else BELOW)
        return _slide_time(s, xi, rate, target), target, edge, following

    def evaluate(
        self, segment: Segment, tau: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """State and level on one piece, ``tau`` from its start."""
        if segment.regime in (SLIDE_UPPER, SLIDE_LOWER):
            edge, rate = self._slide(segment)
            xi = segment.xi + rate * _phi1(self.sigma, tau)
            level = self.omega * (self.omega * xi - self.sigma * edge)
            return xi, np.full_like(tau, edge), level
        xi, eta = self.spiral(segment.regime, segment.xi, segment.eta).at_array(tau)
        return xi, eta, np.full_like(tau, self.level(segment.regime))

    def _slide(self, segment: Segment) -> tuple[float, float]:
        """The edge of a slide and the rate of ``xi`` at its start."""
        edge = self.deadband if segment.regime == SLIDE_UPPER else -self.deadband
        return edge, self.sigma * segment.xi + self.omega * edge

    def integrals(self, segment: Segment) -> tuple[float, float, float]:
        """``int |Z|``, ``int Z^2`` and ``max |Z|`` of one piece."""
        span = segment.stop - segment.start
        full = self.gain / self.omega
        if segment.regime not in (SLIDE_UPPER, SLIDE_LOWER):
            force = abs(self.level(segment.regime)) / self.omega
            return force * span, force**2 * span, (force if span > 0 else 0.0)
        if self.deadband == 0.0:  # chatters between -k and +k
            return full * span, full**2 * span, full
        edge, rate = self._slide(segment)
        # int xi = xi0 T + rate T^2 phi2(sigma T); Z_eq = omega xi - sigma edge keeps its sign
        integral_xi = segment.xi * span + rate * span**2 * _phi2(self.sigma * span)
        average = abs(self.omega * integral_xi - self.sigma * edge * span)
        return average, full * average, full

    def last_above(self, segment: Segment, limit: float) -> float | None:
        """The last ``tau`` of a piece with ``xi^2 + eta^2 > limit``, or None."""
        span = segment.stop - segment.start
        if segment.regime in (SLIDE_UPPER, SLIDE_LOWER):
            edge, rate = self._slide(segment)
            squared = partial(_slide_squared, xi=segment.xi, rate=rate, sigma=self.sigma, edge=edge)
            candidates = [0.0, span]  # |xi| is monotone but where xi passes 0
            if rate != 0.0 and segment.xi * rate < 0.0:
                zero = _slide_time(self.sigma, segment.xi, rate, 0.0)
                candidates = sorted({0.0, span, *([zero] if 0.0 < zero < span else [])})
            return _last_above_candidates(squared, candidates, limit, span)
        if self.level(segment.regime) == 0.0:
            return _last_above_inside(math.hypot(segment.xi, segment.eta), self.sigma, span, limit)
        return self.spiral(segment.regime, segment.xi, segment.eta).last_above(span, limit)


@dataclass(frozen=True)
class _Spiral:
    """``x(tau) = c + exp(sigma tau) R(omega tau) p``: a rotation about ``c``."""

    sigma: float
    omega: float
    centre_xi: float
    centre_eta: float
    p_xi: float
    p_eta: float
    eta0: float  # the start's eta itself, which c_eta + p_eta may miss by an ulp

    def at(self, tau: float) -> tuple[float, float]:
        """``(xi, eta)`` at ``tau``."""
        grow = math.exp(self.sigma * tau)
        cos, sin = math.cos(self.omega * tau), math.sin(self.omega * tau)
        return (
            self.centre_xi + grow * (self.p_xi * cos + self.p_eta * sin),
            self.centre_eta + grow * (self.p_eta * cos - self.p_xi * sin),
        )

    def at_array(self, tau: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(xi, eta)`` at the array `tau`."""
        grow = np.exp(self.sigma * tau)
        cos, sin = np.cos(self.omega * tau), np.sin(self.omega * tau)
        return (
            self.centre_xi + grow * (self.p_xi * cos + self.p_eta * sin),
            self.centre_eta + grow * (self.p_eta * cos - self.p_xi * sin),
        )

    def gap(self, tau: float, edge: float) -> float:
        """``eta(tau) - edge``, exactly ``eta0 - edge`` at the start."""
        return self.eta0 - edge if tau == 0.0 else self.at(tau)[1] - edge

    def first_crossing(
        self, targets: dict[int, float], horizon: float, tol: float
    ) -> tuple[float, float]:
        """The first ``tau`` at which ``eta`` crosses an edge, and that edge.

        `targets` maps the direction of ``eta`` (-1 falling, +1 rising) to
        the edge it can cross so; a crossing must pass the edge by more than
        `tol` at the end of its monotone piece. ``(inf, 0)`` if none begins
        before `horizon`.
        """
        rho = math.hypot(self.p_xi, self.p_eta)
        if rho == 0.0:  # at the centre: an equilibrium
            return math.inf, 0.0
        w = self.omega
        half = math.pi / w
        phase = math.atan2(self.p_eta, self.p_xi) + math.atan2(self.sigma, w)
        first = ((phase - 0.5 * math.pi) % math.pi) / w  # the first instant eta' = 0
        first = first if first > 0.0 else half
        start = self._skipped(targets, rho, first, half)
        for number in range(start, start + _PIECES):
            low = 0.0 if number == 0 else first + (number - 1) * half
            high = first + number * half
            if low >= horizon:
                break
            # eta' = -rho exp(sigma t) |J| cos(phase - w t): its sign at the middle
            direction = -1 if math.cos(phase - w * 0.5 * (low + high)) > 0.0 else 1
            edge = targets.get(direction)
            if edge is None:
                continue
            gap = partial(self.gap, edge=edge)
            if direction * gap(low) < 0.0 and direction * gap(high) > tol:
                root = scipy.optimize.brentq(gap, low, high, xtol=_XTOL * high, rtol=_EPS4)
                return root, edge
        return math.inf, 0.0

    def _skipped(self, targets: dict[int, float], rho: float, first: float, half: float) -> int:
        """Monotone pieces a growing spiral's envelope cannot reach an edge in."""
        if self.sigma <= 0.0:
            return 0
        reach = min(abs(edge - self.centre_eta) for edge in targets.values())
        if reach <= rho:
            return 0
        time = math.log(reach / rho) / self.sigma  # |eta - c_eta| <= rho exp(sigma t)
        return max(0, int((time - first) / half))

    def squared(self, tau: float) -> float:
        """``xi^2 + eta^2`` at ``tau``."""
        xi, eta = self.at(tau)
        return xi * xi + eta * eta

    def squared_rate(self, tau: float) -> float:
        """``d/dtau (xi^2 + eta^2) = 2 x . J (x - c)``."""
        xi, eta = self.at(tau)
        u, v = xi - self.centre_xi, eta - self.centre_eta
        return 2.0 * (
            xi * (self.sigma * u + self.omega * v) + eta * (self.sigma * v - self.omega * u)
        )

    def curvature(self, low: float, high: float) -> float:
        """A bound of ``|g''|`` on ``[low, high]``: ``2 |J|^2 r (2 r + |c|)``."""
        r = math.hypot(self.p_xi, self.p_eta) * math.exp(
            self.sigma * (high if self.sigma > 0 else low)
        )
        norm = self.sigma**2 + self.omega**2
        return 2.0 * norm * r * (2.0 * r + math.hypot(self.centre_xi, self.centre_eta))

    def last_above(self, span: float, limit: float) -> float | None:
        """The last ``tau`` in ``[0, span]`` with ``xi^2 + eta^2 > limit``, or None.

        Depth first, the later half first: a piece whose ends and curvature
        keep it below the limit is dropped; one that starts above and ends
        below with a proven negative rate holds the crossing.
        """
        if self.squared(span) > limit:
            return span
        smallest = 1e-13 * max(span, math.pi / self.omega)
        pieces = [(0.0, span)]
        while pieces:
            low, high = pieces.pop()
            width, g_low = high - low, self.squared(low)
            curvature = self.curvature(low, high)
            if max(g_low, self.squared(high)) + curvature * width**2 / 8.0 <= limit:
                continue
            falling = self.squared_rate(high) + curvature * width < 0.0
            if g_low > limit and (falling or width <= smallest):
                return scipy.optimize.brentq(
                    lambda tau: self.squared(tau) - limit,
                    low,
                    high,
                    xtol=1e-14 * max(span, 1.0),
                    rtol=1e-14,
                )
            if width > smallest:
                middle = 0.5 * (low + high)
                pieces += [(low, middle), (middle, high)]
        return None


def _slide_time(sigma: float, xi: float, rate: float, target: float) -> float:
    """Time for ``xi' = sigma xi + b`` (``rate`` at the start) to reach `target`."""
    distance = target - xi
    if sigma == 0.0:
        return max(distance / rate, 0.0)
    ratio = sigma * distance / rate  # exp(sigma tau) - 1
    if ratio <= -1.0:  # the slide's equilibrium lies before the target
        return math.inf
    return max(math.log1p(ratio) / sigma, 0.0)


def _phi1(sigma: float, tau: FloatArray) -> FloatArray:
    """``(exp(sigma tau) - 1) / sigma`` (``tau`` for ``sigma = 0``)."""
    return np.expm1(sigma * tau) / sigma if sigma != 0.0 else np.asarray(tau, dtype=float)


def _phi2(x: float) -> float:
    """``(exp(x) - 1 - x) / x^2``, by its series near 0."""
    if abs(x) < 0.5:
        term = total = 0.5
        for n in range(3, 24):
            term *= x / n
            total += term
        return total
    return (math.expm1(x) - x) / x**2


def _slide_squared(tau: float, xi: float, rate: float, sigma: float, edge: float) -> float:
    """Squared amplitude on a slide: ``xi`` exponential along ``eta = edge``."""
    grown = math.expm1(sigma * tau) / sigma if sigma != 0.0 else tau
    return (xi + rate * grown) ** 2 + edge**2


def _last_above_inside(radius: float, sigma: float, span: float, limit: float) -> float | None:
    """The last time above on a spiral about the origin: ``r exp(sigma tau)``."""
    start = radius**2
    if start * math.exp(2.0 * sigma * span) > limit:
        return span
    if sigma >= 0.0 or start <= limit:  # below at the end and never falling: below throughout
        return None
    return math.log(limit / start) / (2.0 * sigma)


def _last_above_candidates(
    squared: Callable[[float], float], candidates: Sequence[float], limit: float, span: float
) -> float | None:
    """The last time above for a squared amplitude monotone between `candidates`."""
    values = [squared(tau) > limit for tau in candidates]
    if not any(values):
        return None
    last = max(i for i, above in enumerate(values) if above)
    if last == len(candidates) - 1:
        return candidates[-1]
    return float(
        scipy.optimize.brentq(
            lambda tau: squared(tau) - limit,
            candidates[last],
            candidates[last + 1],
            xtol=1e-14 * max(span, 1.0),
            rtol=1e-14,
        )
    )


# --- the rigid block -------------------------------------------------------------------


@dataclass(frozen=True)
class _Rigid:
    """``J = [[0, 1], [0, 0]]`` under the relay on ``s = xi + eta |eta| / (2 k)``."""

    gain: float
    deadband: float

    def level(self, regime: str) -> float:
        """``u`` of a regime."""
        k = self.gain
        return {ABOVE: -k, BRAKE_UPPER: -k, BELOW: k, BRAKE_LOWER: k}.get(regime, 0.0)

    def switching(self, xi: float, eta: float) -> float:
        """``s = xi + eta |eta| / (2 k)``."""
        return xi + eta * abs(eta) / (2.0 * self.gain)

    def initial_regime(self, xi: float, eta: float) -> str:
        """The regime a state starts in."""
        s, d = self.switching(xi, eta), self.deadband
        if s > d:
            return ABOVE
        if s < -d:
            return BELOW
        if eta > 0.0 and s == d:  # coasting would leave the band at once
            return BRAKE_UPPER
        if eta < 0.0 and s == -d:
            return BRAKE_LOWER
        return INSIDE

    def next_event(
        self, regime: str, xi: float, eta: float, horizon: float
    ) -> tuple[float, float, float, str]:
        """Time to the next switching, the state there, and the next regime."""
        k, d = self.gain, self.deadband
        if regime == ABOVE:
            return self._reach_edge(xi, eta)
        if regime == BELOW:  # the mirror image of "above"
            tau, xi_end, eta_end, following = self._reach_edge(-xi, -eta)
            return tau, -xi_end, -eta_end, _MIRRORED.get(following, following)
        if regime in (BRAKE_UPPER, BRAKE_LOWER):  # along the edge until eta = 0: rest
            return abs(eta) / k, (d if regime == BRAKE_UPPER else -d), 0.0, INSIDE
        if eta == 0.0:  # at rest in the band
            return math.inf, xi, eta, INSIDE
        sign = 1.0 if eta > 0.0 else -1.0  # coasting to the edge ahead
        tau = max((sign * d - self.switching(xi, eta)) / eta, 0.0)
        xi_end = sign * d - sign * eta**2 / (2.0 * k)  # on that edge
        return tau, xi_end, eta, (BRAKE_UPPER if sign > 0.0 else BRAKE_LOWER)

    def _reach_edge(self, xi: float, eta: float) -> tuple[float, float, float, str]:
        """Under ``u = -k`` from ``s > d``: the instant ``s = d``.

        ``s`` stays at the apex ``A = xi + eta^2 / (2k)`` while ``eta > 0``,
        then falls as ``A - k (t - eta0 / k)^2``: ``t = (eta0 + sqrt(k (A - d))) / k``,
        for ``eta0 < 0`` as ``(s0 - d) / (sqrt(k (A - d)) - eta0)`` (no cancellation).
        """
        k, d = self.gain, self.deadband
        apex = xi + eta * eta / (2.0 * k)
        speed = math.sqrt(max(k * (apex - d), 0.0))  # |eta| on reaching s = d
        if eta >= 0.0:
            tau = (eta + speed) / k
        else:
            tau = max(self.switching(xi, eta) - d, 0.0) / (speed - eta)
        # without a band there is nothing to coast through: braking at once
        return tau, 0.5 * (apex + d), -speed, (INSIDE if d > 0.0 else BRAKE_LOWER)

    def evaluate(
        self, segment: Segment, tau: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """State and level on one piece, ``tau`` from its start."""
        u = self.level(segment.regime)
        xi = segment.xi + segment.eta * tau + 0.5 * u * tau**2
        return xi, segment.eta + u * tau, np.full_like(tau, u)

    def integrals(self, segment: Segment) -> tuple[float, float, float]:
        """``int |Z|``, ``int Z^2`` and ``max |Z|`` of one piece (``Z = u``)."""
        span = segment.stop - segment.start
        force = abs(self.level(segment.regime))
        return force * span, force**2 * span, (force if span > 0 else 0.0)

    def last_above(self, segment: Segment, limit: float) -> float | None:
        """The last ``tau`` of a piece with ``xi^2 + eta^2 > limit``, or None.

        ``g = xi^2 + eta^2`` has ``g' = 2 eta (xi + u)``: monotone between
        the roots of ``eta`` (linear) and of ``xi + u`` (quadratic).
        """
        span = segment.stop - segment.start
        u, xi0, eta0 = self.level(segment.regime), segment.xi, segment.eta
        if u != 0.0:
            roots = [-eta0 / u, *_quadratic_roots(0.5 * u, eta0, xi0 + u)]
        else:
            roots = [-xi0 / eta0] if eta0 != 0.0 else []
        candidates = sorted({0.0, span, *(r for r in roots if 0.0 < r < span)})

        def squared(tau: float) -> float:
            xi, eta = xi0 + eta0 * tau + 0.5 * u * tau**2, eta0 + u * tau
            return xi * xi + eta * eta

        return _last_above_candidates(squared, candidates, limit, span)


def _quadratic_roots(a: float, b: float, c: float) -> list[float]:
    """The real roots of ``a x^2 + b x + c`` (``a != 0``), without cancellation."""
    discriminant = b * b - 4.0 * a * c
    if discriminant < 0.0:
        return []
    q = -0.5 * (b + math.copysign(math.sqrt(discriminant), b))
    return [q / a, c / q] if q != 0.0 else [0.0]
