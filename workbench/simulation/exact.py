r"""Closed-form modal solutions: Eq. (17) and Eqs. (20a)-(20c), event by event.

Kernels on plain floats and arrays. Every pair ``(xi, eta)`` of a closed
loop under the modal laws evolves alone:

- proportional damping (and no control, ``c = 0``): the 2 x 2 exponential
  of ``[[0, w], [-w, -c]]`` (Eq. 17, all damping ratios);
- relay with deadband: between switchings the pair turns clockwise at ``w``
  about the centre ``(u / w^2, 0)`` of its relay level ``u`` (Eqs.
  20a-20c), so each switching instant solves ``R sin(theta0 - w t) = +-d``
  in closed form; where the relay would chatter on an edge of the
  deadband, the Filippov solution slides along it (``eta = +-d``,
  ``xi' = +-w d``, equivalent level ``u = w^2 xi``) until ``xi = 0``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg
import scipy.optimize

from ..errors import ResourceLimitError
from ..numerics import metrics
from ..numerics.held_recursion import HeldRecursion, held_recursion
from ..types import ArrayLike, FloatArray

if TYPE_CHECKING:
    from ..laws.modal import LevelForm

__all__ = [
    "Segment",
    "held_block_step",
    "held_pair_step",
    "pair_step_matrices",
    "sampled_block_loop",
    "sampled_level_loop",
    "sampled_observer_loop",
    "damped_response",
    "pair_response",
    "relay_segments",
    "evaluate_segments",
    "segment_metrics",
    "MAX_SEGMENTS",
    "relay_settling",
]

#: Guard against a runaway event loop. Each excursion outside the band
#: lasts a finite time and a slide ends a pair's excursions for good, but a
#: relay far too weak for its pair (k / w^2 tiny against the amplitude)
#: needs about amplitude / (k / w^2) excursions: past this many pieces the
#: solution raises instead of running on.
MAX_SEGMENTS = 1_000_000

#: A pair inside the band on a circle of radius up to d (1 + this) never
#: leaves it (the circle after a slide touches the edges tangentially).
_TANGENT_RTOL = 1e-12

INSIDE, ABOVE, BELOW, SLIDE_UPPER, SLIDE_LOWER = "inside", "above", "below", "slide+", "slide-"


@dataclass(frozen=True)
class Segment:
    """One piece of a relay solution: a regime from `start` to `stop`.

    Attributes
    ----------
    start, stop : float
        Time interval [s].
    regime : str
        ``"inside"`` (``u = 0``), ``"above"`` (``u = -k``), ``"below"``
        (``u = +k``), ``"slide+"`` / ``"slide-"`` (Filippov sliding on
        ``eta = +d`` / ``-d``); `block_relay` adds ``"brake+"`` /
        ``"brake-"`` for a rigid block braking along its switching curve.
    xi, eta : float
        The pair's state at `start`.
    """

    start: float
    stop: float
    regime: str
    xi: float
    eta: float


def pair_response(blocks: FloatArray, w0: FloatArray, times: ArrayLike) -> FloatArray:
    r"""``w(t)`` of decoupled pairs ``w_r' = B_r w_r`` for real 2 x 2 blocks ``B_r``.

    With ``s = tr(B) / 2``, ``a = -s`` and ``b^2 = det(B) - s^2``,
    ``exp(B t) = exp(-a t) [cos(b t) I + (sin(b t) / b) (B - s I)]`` (cosh
    and sinh for ``b^2 < 0``, ``1`` and ``t`` for ``b = 0``). For the
    proportional law's ``[[0, w], [-w, -c]]`` this is Eq. (17) with the
    damped frequency ``w_d = w sqrt(1 - zeta^2)``; every linear modal law's
    closed loop is such a set of blocks (`workbench.laws.modal.pair_blocks`).

    Parameters
    ----------
    blocks : ndarray, shape (n, 2, 2)
        ``B_r``, one per pair.
    w0 : ndarray, shape (2n,)
        Initial modal state ``[xi1, eta1, ...]``.
    times : array_like, shape (N,)
        From the initial time [s].

    Returns
    -------
    ndarray, shape (2n, N)
    """
    b11, b12 = blocks[:, 0, 0, None], blocks[:, 0, 1, None]
    b21, b22 = blocks[:, 1, 0, None], blocks[:, 1, 1, None]
    t = np.asarray(times, dtype=float)[None, :]
    xi0, eta0 = w0[0::2, None], w0[1::2, None]
    a = -0.5 * (b11 + b22)
    determinant = b11 * b22 - b12 * b21
    b_squared = determinant - a**2
    b = np.sqrt(np.abs(b_squared))
    bt = b * t
    with np.errstate(over="ignore", under="ignore", invalid="ignore", divide="ignore"):
        decay = np.exp(-a * t)
        safe_b = np.where(b > 0, b, 1.0)
        small = bt < 1e-8  # sin(bt)/b = sinh(bt)/b = t to machine precision
        oscillating = b_squared > 0
        strong = ~oscillating & (bt > 1.0) & (a > 0)
        capped = np.where(strong, np.minimum(bt, 1.0), bt)
        cosine = decay * np.where(oscillating, np.cos(bt), np.cosh(capped))
        sine_over_b = decay * np.where(
            small, t, np.where(oscillating, np.sin(bt), np.sinh(capped)) / safe_b
        )
        # strongly overdamped (b t > 1): exp(-a t) cosh(b t) and exp(-a t) sinh(b t) / b
        # as two real decays, exp(-(a - b) t) with a - b = det / (a + b), exp(-(a + b) t),
        # which neither overflow nor cancel
        slow = np.exp(-(determinant / (a + b)) * t)
        fast = np.exp(-(a + b) * t)
        cosine = np.where(strong, 0.5 * (slow + fast), cosine)
        sine_over_b = np.where(strong, (slow - fast) / (2.0 * safe_b), sine_over_b)
    result = np.empty((w0.size, t.shape[1]))
    result[0::2] = cosine * xi0 + sine_over_b * ((b11 + a) * xi0 + b12 * eta0)
    result[1::2] = cosine * eta0 + sine_over_b * (b21 * xi0 + (b22 + a) * eta0)
    return result


def damped_response(
    frequencies: FloatArray, rates: FloatArray, w0: FloatArray, times: ArrayLike
) -> FloatArray:
    r"""Eq. (17): ``w(t)`` of ``xi' = w eta``, ``eta' = -w xi - c eta``.

    `pair_response` of the blocks ``[[0, w_r], [-w_r, -c_r]]``; for
    ``c = 2 zeta w`` with ``zeta < 1`` this is Eq. (17) with the damped
    frequency ``w_d = w sqrt(1 - zeta^2)``.

    Parameters
    ----------
    frequencies, rates : ndarray, shape (n,)
        ``w_r`` [rad/s] and ``c_r = 2 zeta_r w_r`` [1/s].
    w0 : ndarray, shape (2n,)
        Initial modal state.
    times : array_like, shape (N,)
        From the initial time [s].

    Returns
    -------
    ndarray, shape (2n, N)
    """
    frequencies = np.asarray(frequencies, dtype=float)
    blocks = np.zeros((frequencies.size, 2, 2))
    blocks[:, 0, 1], blocks[:, 1, 0] = frequencies, -frequencies
    blocks[:, 1, 1] = -np.asarray(rates, dtype=float)
    return pair_response(blocks, w0, times)


def held_pair_step(
    frequencies: FloatArray, dt: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Exact step of ``w' = A w + f`` over ``dt`` with ``f`` held.

    Per pair, ``e^{A dt}`` is the rotation ``[[c, s], [-s, c]]`` and
    ``int_0^dt e^{A t} dt`` is ``(1 / w) [[s, 1 - c], [c - 1, s]]``, with
    ``c, s = cos(w dt), sin(w dt)``. Returns ``(c, s, (1 - c) / w, s / w)``.

    Parameters
    ----------
    frequencies : ndarray, shape (n,)
        ``w_r`` [rad/s].
    dt : float
        The step [s].

    Returns
    -------
    cos, sin, one_minus_cos_over_w, sin_over_w : ndarray, shape (n,)
        ``c``, ``s``, ``(1 - c) / w`` and ``s / w``.
    """
    angle = frequencies * dt
    cos, sin = np.cos(angle), np.sin(angle)
    return cos, sin, (1.0 - cos) / frequencies, sin / frequencies


def sampled_observer_loop(
    frequencies: FloatArray,
    force_law: Callable[[FloatArray], FloatArray],
    c: FloatArray,
    a: FloatArray,
    observer_step: tuple[FloatArray, FloatArray],
    w0: FloatArray,
    estimate0: FloatArray,
    steps: int,
    dt: float,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The sampled-data loop: exact plant between samples, discrete observer.

    At each sample ``t_k``: the law's forces ``f_k = force_law(w_hat_k)``
    are held over the step; the measured rate is
    ``z'_k = C (A w_k + f_k)`` (Eq. 23); the plant advances exactly
    (`held_pair_step`); the observer by its zero-order-hold matrices,
    ``w_hat_{k+1} = Phi0 w_hat_k + Gamma0 [z'_k; f_k]``.

    Parameters
    ----------
    frequencies : ndarray, shape (n,)
        ``w_r`` [rad/s].
    force_law : callable
        ``w_hat -> [Y; Z]``, the law on plain arrays.
    c : ndarray, shape (m, 2n)
        The sensors' ``C`` (Eq. 23).
    a : ndarray, shape (2n, 2n)
        The modal ``A``.
    observer_step : tuple of ndarray
        ``(Phi0, Gamma0)``, the observer's zero-order-hold matrices.
    w0, estimate0 : ndarray, shape (2n,)
        Initial modal state and estimate.
    steps : int
        Number of samples after the initial one.
    dt : float
        The sampling interval [s].

    Returns
    -------
    w, estimate, forces : ndarray, shape (2n, steps + 1)
        At the samples; the force at the last sample is the law's there.
    """
    cos, sin, one_minus_cos, sin_over = held_pair_step(frequencies, dt)

    def advance(state: FloatArray, force: FloatArray, out: FloatArray) -> None:
        xi, eta, f_xi, f_eta = state[0::2], state[1::2], force[0::2], force[1::2]
        out[0::2] = cos * xi + sin * eta + sin_over * f_xi + one_minus_cos * f_eta
        out[1::2] = -sin * xi + cos * eta - one_minus_cos * f_xi + sin_over * f_eta

    return _sampled_loop(advance, force_law, c, a, observer_step, w0, estimate0, steps)


def _sampled_loop(
    advance: Callable[[FloatArray, FloatArray, FloatArray], None],
    force_law: Callable[[FloatArray], FloatArray],
    c: FloatArray,
    a: FloatArray,
    observer_step: tuple[FloatArray, FloatArray],
    w0: FloatArray,
    estimate0: FloatArray,
    steps: int,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The sampled loop of `sampled_observer_loop` with the plant's exact
    step under held forces given as ``advance(w_k, force_k, out=w_{k+1})``."""
    phi0, gamma0 = observer_step
    size = w0.size
    w, estimate, forces = (np.empty((size, steps + 1)) for _ in range(3))
    w[:, 0], estimate[:, 0] = w0, estimate0
    ca = c @ a
    for k in range(steps + 1):
        state, guess = w[:, k], estimate[:, k]
        force = force_law(guess)
        forces[:, k] = force
        if k == steps:
            break
        rate = ca @ state + c @ force
        advance(state, force, w[:, k + 1])
        estimate[:, k + 1] = phi0 @ guess + gamma0 @ np.concatenate([rate, force])
    return w, estimate, forces


def pair_step_matrices(frequencies: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
    """`held_pair_step` as block-diagonal matrices ``(e^{A dt}, int_0^dt e^{A t} dt)``.

    Parameters
    ----------
    frequencies : ndarray, shape (n,)
        ``w_r`` [rad/s].
    dt : float
        The step [s].

    Returns
    -------
    transition, held : ndarray, shape (2n, 2n)
    """
    cos, sin, one_minus_cos, sin_over = held_pair_step(frequencies, dt)
    transition = np.stack([np.stack([cos, sin], -1), np.stack([-sin, cos], -1)], -2)
    held = np.stack(
        [np.stack([sin_over, one_minus_cos], -1), np.stack([-one_minus_cos, sin_over], -1)], -2
    )
    return scipy.linalg.block_diag(*transition), scipy.linalg.block_diag(*held)


def sampled_level_loop(
    plant_step: tuple[FloatArray, FloatArray],
    form: LevelForm,
    c: FloatArray,
    a: FloatArray,
    observer_step: tuple[FloatArray, FloatArray],
    w0: FloatArray,
    estimate0: FloatArray,
    steps: int,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The sampled loop of `sampled_observer_loop` for a law with levels
    (`ModalLaw.level_form`), a block of samples at a time between level
    changes (`numerics.held_recursion`).

    Plant and observer advance together: with ``s = [w; w_hat]``,
    ``Phi = [[T, 0], [G_z C A, Phi0]]`` and
    ``Gamma = [[H], [G_z C + G_f]]``, ``Gamma0 = [G_z, G_f]``.

    Parameters
    ----------
    plant_step : tuple of ndarray
        ``(T, H)``: the plant's exact step under held forces, shape (2n, 2n)
        each (`pair_step_matrices`, or the blocks' `held_block_step`).
    form : LevelForm
        The law's levels and forces.
    c : ndarray, shape (m, 2n)
        The sensors' ``C`` (Eq. 23).
    a : ndarray, shape (2n, 2n)
        The modal ``A``.
    observer_step : tuple of ndarray
        ``(Phi0, Gamma0)``, the observer's zero-order-hold matrices.
    w0, estimate0 : ndarray, shape (2n,)
        Initial modal state and estimate.
    steps : int
        Number of samples after the initial one.

    Returns
    -------
    w, estimate, forces : ndarray, shape (2n, steps + 1)
    """
    transition, held = plant_step
    phi0, gamma0 = observer_step
    size, sensed = w0.size, c.shape[0]
    g_z, g_f = gamma0[:, :sensed], gamma0[:, sensed:]
    phi = np.block([[transition, np.zeros((size, size))], [g_z @ (c @ a), phi0]])
    gamma = np.vstack([held, g_z @ c + g_f])
    read = np.hstack([np.zeros((size, size)), np.eye(size)])
    states, forces = held_recursion(
        HeldRecursion.of(phi, gamma),
        read,
        form.levels,
        form.forces,
        np.concatenate([w0, estimate0]),
        steps,
    )
    return states[:size], states[size:], forces


def held_block_step(blocks: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
    """Exact step of ``w' = J w + f`` over ``dt`` with ``f`` held, for
    general 2 x 2 blocks ``J_r``: ``(e^{J dt}, int_0^dt e^{J s} ds)``, each
    block's from the exponential of ``[[J_r, I], [0, 0]] dt``.

    Parameters
    ----------
    blocks : ndarray, shape (n, 2, 2)
        ``J_r``, one per pair.
    dt : float
        The step [s].

    Returns
    -------
    transition, held : ndarray, shape (n, 2, 2)
    """
    n = blocks.shape[0]
    augmented = np.zeros((n, 4, 4))
    augmented[:, :2, :2] = blocks * dt
    augmented[:, :2, 2:] = np.eye(2) * dt
    exponential = np.stack([scipy.linalg.expm(block) for block in augmented])
    return exponential[:, :2, :2], exponential[:, :2, 2:]


def sampled_block_loop(
    blocks: FloatArray,
    force_law: Callable[[FloatArray], FloatArray],
    c: FloatArray,
    observer_step: tuple[FloatArray, FloatArray],
    w0: FloatArray,
    estimate0: FloatArray,
    steps: int,
    dt: float,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """`sampled_observer_loop` on general blocks (damped, rigid-body): the
    plant advances by `held_block_step`, exactly under the held forces.

    Parameters
    ----------
    blocks : ndarray, shape (n, 2, 2)
        The modal blocks ``J_r``.
    force_law : callable
        ``w_hat -> [Y; Z]``, the law on plain arrays.
    c : ndarray, shape (m, 2n)
        The sensors' ``C`` (Eq. 23).
    observer_step : tuple of ndarray
        ``(Phi0, Gamma0)``, the observer's zero-order-hold matrices.
    w0, estimate0 : ndarray, shape (2n,)
        Initial modal state and estimate.
    steps : int
        Number of samples after the initial one.
    dt : float
        The sampling interval [s].

    Returns
    -------
    w, estimate, forces : ndarray, shape (2n, steps + 1)
    """
    transition, held = held_block_step(blocks, dt)
    n = blocks.shape[0]

    def advance(state: FloatArray, force: FloatArray, out: FloatArray) -> None:
        advanced = np.einsum("rij,rj->ri", transition, state.reshape(n, 2))
        advanced += np.einsum("rij,rj->ri", held, force.reshape(n, 2))
        out[:] = advanced.ravel()

    a = scipy.linalg.block_diag(*blocks)
    return _sampled_loop(advance, force_law, c, a, observer_step, w0, estimate0, steps)


def relay_segments(
    frequency: float, gain: float, deadband: float, xi0: float, eta0: float, duration: float
) -> list[Segment]:
    """The exact relay solution of one pair over ``[0, duration]``.

    Parameters
    ----------
    frequency, gain, deadband : float
        ``w_r > 0``, ``k_r >= 0``, ``d_r >= 0``.
    xi0, eta0 : float
        Initial state.
    duration : float
        Final time [s].

    Returns
    -------
    list of Segment
        Consecutive pieces covering ``[0, duration]``.
    """
    w, k, d = float(frequency), float(gain), float(deadband)
    if k == 0.0:  # an uncontrolled pair: one rotation about the origin
        return [Segment(0.0, duration, INSIDE, float(xi0), float(eta0))]
    offset = k / w**2  # centre of the rotation outside the band
    segments: list[Segment] = []
    t, xi, eta = 0.0, float(xi0), float(eta0)
    regime = _initial_regime(xi, eta, d, offset)
    while t < duration:
        if len(segments) >= MAX_SEGMENTS:
            raise ResourceLimitError(
                f"more than {MAX_SEGMENTS} relay segments before t = {t:g} s (gain {k:g} is "
                f"very weak for this pair: k / w^2 = {offset:.3g})"
            )
        tau, xi_end, eta_end, following = _next_event(regime, xi, eta, w, d, offset)
        stop = min(t + tau, duration)
        if stop > t or not segments:
            segments.append(Segment(t, stop, regime, xi, eta))
        if t + tau >= duration:
            break
        t, xi, eta, regime = t + tau, xi_end, eta_end, following
    return segments


def _initial_regime(xi: float, eta: float, d: float, offset: float) -> str:
    if eta > d:
        return ABOVE
    if eta < -d:
        return BELOW
    if eta == d and -offset < xi < 0.0:
        return SLIDE_UPPER
    if eta == -d and 0.0 < xi < offset:
        return SLIDE_LOWER
    return INSIDE


def _next_event(
    regime: str, xi: float, eta: float, w: float, d: float, offset: float
) -> tuple[float, float, float, str]:
    """Time to the next switching, the state there, and the next regime."""
    if regime == SLIDE_UPPER:  # xi' = w d until xi = 0
        tau = math.inf if d == 0.0 else -xi / (w * d)
        return tau, 0.0, d, INSIDE
    if regime == SLIDE_LOWER:
        tau = math.inf if d == 0.0 else xi / (w * d)
        return tau, 0.0, -d, INSIDE
    if regime == INSIDE:
        radius = math.hypot(xi, eta)
        if radius <= d * (1.0 + _TANGENT_RTOL):
            return math.inf, xi, eta, INSIDE
        a = math.asin(min(d / radius, 1.0))
        theta = math.atan2(eta, xi)
        if xi >= 0.0:  # right arc, theta in [-a, a]: leaves through eta = -d
            tau = (_clamp(theta, -a, a) + a) / w
            xi_end = radius * math.cos(a)
            following = SLIDE_LOWER if xi_end < offset else BELOW
            return tau, xi_end, -d, following
        # left arc, theta in [pi - a, pi + a]: leaves through eta = +d
        theta = _clamp(theta % (2.0 * math.pi), math.pi - a, math.pi + a)
        tau = (theta - (math.pi - a)) / w
        xi_end = -radius * math.cos(a)
        following = SLIDE_UPPER if xi_end > -offset else ABOVE
        return tau, xi_end, d, following
    if regime == ABOVE:  # turns about (-offset, 0) until eta = +d, downwards
        radius = math.hypot(xi + offset, eta)
        if radius == 0.0:  # at the centre (only possible for d = 0): an equilibrium
            return math.inf, xi, eta, ABOVE
        a = math.asin(min(d / radius, 1.0))
        theta = _clamp(math.atan2(eta, xi + offset), a, math.pi - a)
        tau = (theta - a) / w
        xi_end = -offset + radius * math.cos(a)
        return tau, xi_end, d, (SLIDE_UPPER if xi_end < 0.0 else INSIDE)
    # BELOW: turns about (+offset, 0) until eta = -d, upwards
    radius = math.hypot(xi - offset, eta)
    if radius == 0.0:
        return math.inf, xi, eta, BELOW
    a = math.asin(min(d / radius, 1.0))
    theta = _clamp(math.atan2(eta, xi - offset), -math.pi + a, -a)
    tau = (theta - (-math.pi + a)) / w
    xi_end = offset - radius * math.cos(a)
    return tau, xi_end, -d, (SLIDE_LOWER if xi_end > 0.0 else INSIDE)


def _clamp(value: float, low: float, high: float) -> float:
    return min(max(value, low), high)


_CENTRE_SIGN = {INSIDE: 0.0, ABOVE: -1.0, BELOW: 1.0}


def evaluate_segments(
    frequency: float,
    gain: float,
    deadband: float,
    segments: Sequence[Segment],
    times: ArrayLike,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """State and relay level of one pair at `times`.

    Parameters
    ----------
    frequency, gain, deadband : float
        ``w_r > 0``, ``k_r >= 0``, ``d_r >= 0``.
    segments : sequence of Segment
        The pair's solution (`relay_segments`).
    times : array_like
        Times from the start of the solution [s].

    Returns
    -------
    xi, eta, level : ndarray
        ``level`` is ``u_r`` of Eq. (19), or the Filippov equivalent
        ``w^2 xi`` while sliding; the modal force is ``Z_r = level / w``.
    """
    w, offset = float(frequency), float(gain) / float(frequency) ** 2
    times = np.asarray(times, dtype=float)
    starts = np.array([s.start for s in segments])
    index = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(segments) - 1)
    xi, eta, level = np.empty_like(times), np.empty_like(times), np.empty_like(times)
    for number in np.unique(index):
        segment = segments[number]
        chosen = index == number
        tau = times[chosen] - segment.start
        if segment.regime in _CENTRE_SIGN:
            centre = _CENTRE_SIGN[segment.regime] * offset
            cos, sin = np.cos(w * tau), np.sin(w * tau)
            xi[chosen] = centre + (segment.xi - centre) * cos + segment.eta * sin
            eta[chosen] = -(segment.xi - centre) * sin + segment.eta * cos
            level[chosen] = centre * w**2
        else:
            direction = 1.0 if segment.regime == SLIDE_UPPER else -1.0
            edge = direction * float(deadband)
            xi[chosen] = segment.xi + w * edge * tau
            eta[chosen] = edge
            level[chosen] = w**2 * xi[chosen]
    return xi, eta, level


def segment_metrics(
    frequency: float, gain: float, deadband: float, segments: Sequence[Segment]
) -> tuple[float, float, float]:
    """Exact ``int |Z| dt``, ``int Z^2 dt`` and ``max |Z|`` of one pair.

    ``Z = u / w`` is constant on a rotation. On a slide the relay chatters
    between its levels so fast that the pair follows the Filippov solution,
    whose equivalent force ``Z_eq = w xi`` is the average of the chattering
    one: the relay fires at full level ``k / w`` for the fraction
    ``|Z_eq| / (k / w)`` of the time (deadband ``d > 0``: between ``0`` and
    ``-+k``), so ``int |Z| = int |Z_eq|`` and ``int Z^2 = (k / w) int |Z_eq|``
    (exact, ``xi`` being linear on a slide); with ``d = 0`` it chatters
    between ``-k`` and ``+k``, ``|Z| = k / w`` throughout.

    Parameters
    ----------
    frequency, gain, deadband : float
        ``w_r > 0``, ``k_r >= 0``, ``d_r >= 0``.
    segments : sequence of Segment
        The pair's solution (`relay_segments`).

    Returns
    -------
    fuel, energy, peak : float
        ``int |Z| dt``, ``int Z^2 dt`` and ``max |Z|``.
    """
    w, offset = float(frequency), float(gain) / float(frequency) ** 2
    level = offset * w  # k / w
    fuel = energy = peak = 0.0
    for segment in segments:
        span = segment.stop - segment.start
        if segment.regime in _CENTRE_SIGN:
            force = abs(_CENTRE_SIGN[segment.regime]) * level
            fuel += force * span
            energy += force**2 * span
            peak = max(peak, force if span > 0 else 0.0)
        elif float(deadband) == 0.0:
            fuel += level * span
            energy += level**2 * span
            peak = max(peak, level)
        else:
            direction = 1.0 if segment.regime == SLIDE_UPPER else -1.0
            first = w * segment.xi
            last = w * (segment.xi + w * direction * abs(segment.eta) * span)
            average = 0.5 * abs(first + last) * span  # int |Z_eq| dt, Z_eq linear
            fuel += average
            energy += level * average
            peak = max(peak, level)
    return fuel, energy, peak


def _slide_squared(tau: float, xi: float, w: float, edge: float) -> float:
    """Squared amplitude on a slide: ``xi`` moves at ``w edge`` along ``eta = edge``."""
    return (xi + w * edge * tau) ** 2 + edge**2


def _rotation_squared(tau: float, centre: float, radius: float, angle: float, w: float) -> float:
    """Squared amplitude on a rotation about ``(centre, 0)``:
    ``c^2 + R^2 + 2 c R cos(w tau - psi)``."""
    return centre**2 + radius**2 + 2.0 * centre * radius * math.cos(w * tau - angle)


def relay_settling(
    frequency: float, gain: float, deadband: float, segments: Sequence[Segment], band: float
) -> float:
    """Exact time a relay-controlled pair enters its band for good.

    On a rotation about the centre ``c`` of its relay level the squared
    amplitude is ``c^2 + R^2 + 2 c R cos(w tau - psi)`` (``R``, ``psi`` of
    the start relative to the centre), on a slide ``xi(tau)^2 + d^2`` with
    ``xi`` linear: both in closed form, monotone between the ends of a
    segment and its extremes. The segments are searched from the last one
    back; the crossing is refined by root-finding on the closed form.

    Parameters
    ----------
    frequency, gain, deadband : float
        ``w_r > 0``, ``k_r >= 0``, ``d_r >= 0``.
    segments : sequence of Segment
        The pair's solution (`relay_segments`).
    band : float
        The band on the pair's amplitude ``sqrt(xi^2 + eta^2)``.

    Returns
    -------
    float
        0 if never outside, NaN if outside at the end of the last segment.
    """
    w, offset = float(frequency), float(gain) / float(frequency) ** 2
    limit = (float(band) * (1.0 + metrics.BAND_RTOL)) ** 2

    centres = {"inside": 0.0, "above": -offset, "below": offset}
    for number, segment in enumerate(reversed(segments)):
        span = segment.stop - segment.start
        if segment.regime in (SLIDE_UPPER, SLIDE_LOWER):
            edge = float(deadband) if segment.regime == SLIDE_UPPER else -float(deadband)

            squared = partial(_slide_squared, xi=segment.xi, w=w, edge=edge)

            candidates = [0.0, span]  # |xi| is monotone on a slide: the ends bound it
        else:
            centre = centres[segment.regime]
            u, v = segment.xi - centre, segment.eta
            radius, angle = math.hypot(u, v), math.atan2(v, u)

            squared = partial(_rotation_squared, centre=centre, radius=radius, angle=angle, w=w)

            if centre == 0.0 or radius == 0.0 or not math.isfinite(span):
                candidates = [0.0]  # constant amplitude
            else:  # the ends and the extremes (w tau - psi a multiple of pi) between them:
                # the squared amplitude is monotone between consecutive candidates
                first = math.ceil(-angle / math.pi)
                last_turn = math.floor((w * span - angle) / math.pi)
                extremes = [(angle + k * math.pi) / w for k in range(first, last_turn + 1)]
                candidates = sorted({0.0, span, *(t for t in extremes if 0.0 < t < span)})
        values = [squared(tau) > limit for tau in candidates]
        if not any(values):
            continue
        if number == 0 and (values[-1] if math.isfinite(span) else values[0]):
            return math.nan  # outside at the end of the run
        if len(candidates) == 1:
            return segment.stop
        last = max(i for i, above in enumerate(values) if above)
        if last == len(candidates) - 1:
            return segment.stop
        low, high = candidates[last], candidates[last + 1]
        crossing = scipy.optimize.brentq(
            lambda tau, squared=squared: squared(tau) - limit,
            low,
            high,
            xtol=1e-14 * max(span, 1.0),
            rtol=1e-14,
        )
        return segment.start + crossing
    return 0.0
