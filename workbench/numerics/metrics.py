r"""Metrics of a run computed on the solution itself, never on the output grid.

Settling time, control energy, fuel and peaks are properties of the
trajectory, so they must not move when the user asks for a coarser or a
finer output step. Every route here works on the exact solution:

- **Control energy** ``\int_0^T F^T F dt`` of a linear loop ``s' = A s``,
  ``F = C_F s``: exactly, as the sum over the internal grid of
  ``s_k^T G_h s_k`` with ``G_h = int_0^h e^{A^T t} C_F^T C_F e^{A t} dt``
  (Van Loan's block exponential over one step, which cannot overflow
  whatever the loop's stability). Held (sampled) forces: exact sums.
- **Fuel** ``\int |F_j| dt`` and **peaks**: on an internal grid fixed by
  the dynamics -- step ``h = resolution / rho`` with ``rho`` the largest
  ``|eigenvalue|`` (default ``resolution = 0.1``: a tenth of a radian of
  the fastest mode per step) and the grid ending exactly at ``T`` -- the
  integrand is the cubic Hermite interpolant of ``F`` through the exact
  values and derivatives ``F' = C_F A s`` at the grid points, integrated
  in closed form including its sign changes. Its error is
  ``O((h rho)^4)``: a few 1e-7 relative at most at the default resolution
  (tests/test_metrics.py measures it against the exact energy and a grid
  ten times finer).
- **Settling time** into a band on every mode's amplitude
  ``sqrt(xi_r^2 + eta_r^2)``: the last time any amplitude is above the band
  (relative tolerance 1e-9), found on the same grid through the Hermite
  interpolant of the squared amplitude (exact values and derivatives) and
  then refined on the exact solution by root-finding (`scipy.optimize.brentq`),
  so it is exact to the root finder's tolerance. An excursion above the
  band shorter than a grid step and below about ``(h rho)^4`` of the band
  could go unseen.

The grid's states come from the one-step transition ``T = e^{A h}``:
``T^64`` steps between every 64th state and the 64 stacked powers of ``T``
fill in the states between in one matrix product (`_propagate`), and the
energy's quadratic forms are products too: matrix-matrix products (BLAS 3)
over the chunks rather than a matrix-vector product per step, the cost
still linear in the number of steps (docs/performance.md).

"Not settled" (still outside the band at ``T``) is ``NaN`` everywhere;
"settled from the start" is 0.

A stable loop over a horizon much longer than its decay stops early: with
``(A + alpha I)^T X + X (A + alpha I) = -I`` (``alpha`` half the slowest
decay rate), ``V = s^T X s`` decays at least as ``e^{-2 alpha t}``, so once
``|C_w| sqrt(V / lambda_min(X))`` is inside the band no amplitude leaves it
again, the rest of the fuel is bounded by
``sum_j |c_j| sqrt(V / lambda_min) / alpha`` and the rest of the energy by
``|C_F|^2 V``; the run stops when those bounds are below 1e-12 of the fuel
and energy so far.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np
import scipy.linalg
import scipy.optimize

from ..errors import NumericalError, ResourceLimitError
from ..types import ArrayLike, ComplexArray, FloatArray
from .stability import unstable_poles

__all__ = [
    "BAND_RTOL",
    "MAX_STEPS",
    "RESOLUTION",
    "RunMetrics",
    "held_run",
    "hermite_abs_integral",
    "hermite_extremes",
    "internal_grid",
    "linear_run",
    "step_covariance",
    "step_gramian",
    "transition_states",
]

#: Radians of the fastest mode per internal step.
RESOLUTION = 0.1

#: A mode is outside its band when its amplitude exceeds band * (1 + BAND_RTOL).
BAND_RTOL = 1e-9

#: Largest number of internal steps a run may take.
MAX_STEPS = 5_000_000

_CHUNK = 4096

#: Powers of the one-step transition that `_propagate` stacks (steps filled
#: in by one matrix product between states ``_POWER_BLOCK`` steps apart).
_POWER_BLOCK = 64


def internal_grid(
    duration: float,
    rate: float,
    resolution: float = RESOLUTION,
    max_steps: float = MAX_STEPS,
    what: str = "the run",
) -> tuple[int, float]:
    """``(steps, h)``: a uniform grid of ``[0, duration]`` with ``h rate <= resolution``.

    Parameters
    ----------
    duration : float
        The horizon [s].
    rate : float
        The fastest ``|eigenvalue|`` [rad/s] (0: one step).
    resolution : float
        Radians of the fastest mode per step.
    max_steps : int or float
        The most steps allowed (``inf``: no limit).
    what : str
        What runs, for the message.

    Returns
    -------
    steps : int
        Number of steps.
    h : float
        Step [s].

    Raises
    ------
    ResourceLimitError
        If it would take more than `max_steps` steps.
    """
    rate = float(rate)
    steps = max(1, math.ceil(duration * rate / resolution)) if rate > 0 else 1
    if steps > max_steps:
        raise ResourceLimitError(
            f"{what}: a horizon of {duration:g} s at the fastest pole |lambda| = {rate:.3g} "
            f"rad/s needs {steps:.3g} internal steps of {resolution:g} rad; the limit is "
            f"{max_steps:.3g} (shorten the duration)"
        )
    return steps, duration / steps


def _coefficients(
    y0: FloatArray, y1: FloatArray, d0: FloatArray, d1: FloatArray, h: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Cubic ``c0 + c1 t + c2 t^2 + c3 t^3`` on ``t in [0, 1]`` (Hermite)."""
    c0, c1 = y0, h * d0
    c2 = 3.0 * (y1 - y0) - h * (2.0 * d0 + d1)
    c3 = 2.0 * (y0 - y1) + h * (d0 + d1)
    return c0, c1, c2, c3


def _critical_points(
    c1: FloatArray, c2: FloatArray, c3: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The (up to two) zeros of ``c1 + 2 c2 t + 3 c3 t^2`` in (0, 1); NaN where none."""
    qa, qb, qc = 3.0 * c3, 2.0 * c2, c1
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = qb * qb - 4.0 * qa * qc
        root = np.sqrt(np.where(disc >= 0, disc, np.nan))
        quadratic = np.abs(qa) > 1e-300
        first = np.where(quadratic, (-qb - root) / (2.0 * qa), -qc / qb)
        second = np.where(quadratic, (-qb + root) / (2.0 * qa), np.nan)

    def inside(t: FloatArray) -> FloatArray:
        return np.where((t > 0.0) & (t < 1.0), t, np.nan)

    return inside(first), inside(second)


def _cubic(c: Sequence[FloatArray], t: FloatArray) -> FloatArray:
    return c[0] + t * (c[1] + t * (c[2] + t * c[3]))


def _inner_candidates(
    y0: FloatArray, y1: FloatArray, d0: FloatArray, d1: FloatArray, h: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The critical points inside each interval and the cubic's values there (NaN: none)."""
    c = _coefficients(y0, y1, d0, d1, h)
    first, second = _critical_points(c[1], c[2], c[3])
    return first, second, _cubic(c, first), _cubic(c, second)


def _place(
    extreme: FloatArray,
    y0: FloatArray,
    y1: FloatArray,
    first: FloatArray,
    second: FloatArray,
    at_first: FloatArray,
    at_second: FloatArray,
) -> FloatArray:
    """Where `extreme` is: the first of ``0, 1, t_1, t_2`` with that value."""
    inner = np.where(at_first == extreme, first, second)
    return np.where(y0 == extreme, 0.0, np.where(y1 == extreme, 1.0, inner))


def hermite_extremes(
    y0: FloatArray,
    y1: FloatArray,
    d0: FloatArray,
    d1: FloatArray,
    h: float,
    places: bool = True,
) -> tuple[FloatArray, FloatArray | None, FloatArray, FloatArray | None]:
    """Largest and smallest value of the Hermite cubic on each interval.

    Arrays of equal shape: values and derivatives at the left and right
    ends of each interval of length `h`. The candidates are the ends (their
    values as given) and the critical points inside; ties go to the first of
    ``0, 1, t_1, t_2``.

    Parameters
    ----------
    y0, y1 : ndarray
        Values at the left and right ends.
    d0, d1 : ndarray
        Derivatives at the left and right ends.
    h : float
        Length of the intervals.
    places : bool
        Also return where the extremes are.

    Returns
    -------
    high, high_at, low, low_at : ndarray
        The extremes and where they are (fraction of the interval; None
        without `places`).
    """
    first, second, at_first, at_second = _inner_candidates(y0, y1, d0, d1, h)
    high = np.fmax(np.fmax(y0, y1), np.fmax(at_first, at_second))  # fmax skips NaN
    low = np.fmin(np.fmin(y0, y1), np.fmin(at_first, at_second))
    if not places:
        return high, None, low, None
    inner = (first, second, at_first, at_second)
    return high, _place(high, y0, y1, *inner), low, _place(low, y0, y1, *inner)


def hermite_abs_integral(
    y0: FloatArray,
    y1: FloatArray,
    d0: FloatArray,
    d1: FloatArray,
    h: float,
    extremes: tuple[FloatArray, FloatArray] | None = None,
) -> FloatArray:
    """``sum over intervals of int |H(t)| dt`` per row, H the Hermite cubic.

    Arrays of shape (rows, intervals); returns shape (rows,). Exact for the
    cubic: between its ends and critical points the cubic is monotone, so
    each such piece holds at most one root, found by bisection (vectorized,
    to rounding); the integral of ``|H|`` is then the sum of
    ``|P(b) - P(a)|`` over the pieces between consecutive roots, P the
    antiderivative. `extremes`, if given, is ``(high, low)`` of
    `hermite_extremes` for the same arrays.

    Parameters
    ----------
    y0, y1 : ndarray, shape (rows, intervals)
        Values at the left and right ends.
    d0, d1 : ndarray, shape (rows, intervals)
        Derivatives at the left and right ends.
    h : float
        Length of the intervals.
    extremes : tuple of ndarray, optional
        ``(high, low)`` of `hermite_extremes` for the same arrays.

    Returns
    -------
    ndarray, shape (rows,)
    """
    c = _coefficients(y0, y1, d0, d1, h)
    integral = c[0] + c[1] / 2.0 + c[2] / 3.0 + c[3] / 4.0
    total = np.abs(integral).sum(axis=-1) * h
    if extremes is None:
        high, _, low, _ = hermite_extremes(y0, y1, d0, d1, h, places=False)
    else:
        high, low = extremes
    crossing = (high > 0) & (low < 0)
    if not crossing.any():
        return total
    rows = np.nonzero(crossing)
    k = [coefficient[rows] for coefficient in c]
    first, second = _critical_points(k[1], k[2], k[3])
    zero, one = np.zeros_like(k[0]), np.ones_like(k[0])
    first, second = np.where(np.isnan(first), 0.0, first), np.where(np.isnan(second), 1.0, second)
    points = np.sort(np.stack([zero, first, second, one]), axis=0)
    cuts = [zero]
    for left, right in zip(points[:-1], points[1:], strict=False):
        f_left, f_right = _cubic(k, left), _cubic(k, right)
        change = f_left * f_right < 0
        low_t, high_t = left.copy(), right.copy()
        for _ in range(60):  # bisection on the monotone piece
            middle = 0.5 * (low_t + high_t)
            same = np.sign(_cubic(k, middle)) == np.sign(f_left)
            low_t, high_t = np.where(same, middle, low_t), np.where(same, high_t, middle)
        cuts.append(np.where(change, 0.5 * (low_t + high_t), left))
    cuts.append(one)
    ordered = np.sort(np.stack(cuts), axis=0)

    def antiderivative(t: FloatArray) -> FloatArray:
        return t * (k[0] + t * (k[1] / 2.0 + t * (k[2] / 3.0 + t * k[3] / 4.0)))

    values = antiderivative(ordered)
    pieces = np.abs(np.diff(values, axis=0)).sum(axis=0)
    np.add.at(total, rows[:-1], (pieces - np.abs(integral[rows])) * h)
    return total


def step_gramian(a: FloatArray, weight: FloatArray, h: float) -> FloatArray:
    """``int_0^h e^{A^T t} W e^{A t} dt`` by Van Loan's block exponential.

    Over one internal step (``h |A|`` about 0.1) it neither overflows nor
    loses precision, whatever the loop's stability; the energy over the run
    is then the exact sum ``sum_k s_k^T G_h s_k``.

    Parameters
    ----------
    a : ndarray, shape (ns, ns)
        The state matrix ``A``.
    weight : ndarray, shape (ns, ns)
        ``W`` (for the energy, ``C_F^T C_F``).
    h : float
        The step [s].

    Returns
    -------
    ndarray, shape (ns, ns)
        Symmetric.
    """
    size = a.shape[0]
    block = np.zeros((2 * size, 2 * size))
    block[:size, :size], block[:size, size:], block[size:, size:] = -a.T, weight, a
    exponential = scipy.linalg.expm(block * h)
    gramian = exponential[size:, size:].T @ exponential[:size, size:]
    return (gramian + gramian.T) / 2


def step_covariance(a: FloatArray, q: FloatArray, h: float) -> FloatArray:
    """``int_0^h e^{A t} Q e^{A^T t} dt`` (Van Loan): with ``Q = sum_k s_k s_k^T``
    it is ``int s s^T dt`` over the run, exactly.

    Parameters
    ----------
    a : ndarray, shape (ns, ns)
        The state matrix ``A``.
    q : ndarray, shape (ns, ns)
        ``Q``, the sum of the grid's ``s_k s_k^T``.
    h : float
        The step [s].

    Returns
    -------
    ndarray, shape (ns, ns)
        Symmetric.
    """
    size = a.shape[0]
    block = np.zeros((2 * size, 2 * size))
    block[:size, :size], block[:size, size:], block[size:, size:] = -a, q, a.T
    exponential = scipy.linalg.expm(block * h)
    covariance = exponential[size:, size:].T @ exponential[:size, size:]
    return (covariance + covariance.T) / 2


def _decay_bound(a: FloatArray) -> tuple[FloatArray, float, float] | None:
    """A Lyapunov certificate of decay: ``(X, lambda_min(X), alpha)``.

    With ``sigma = -max Re(eig A) > 0`` and ``alpha = sigma / 2``, ``X``
    solves ``(A + alpha I)^T X + X (A + alpha I) = -I``; then ``V = s^T X s``
    obeys ``V' = -|s|^2 - 2 alpha V``, so ``V(t) <= V(t_0) e^{-2 alpha (t -
    t_0)}`` and ``int |s|^2 dt <= V(t_0)`` after ``t_0``. None where the
    solution is not trustworthy (not positive definite, or a relative
    residual above 1e-10).
    """
    size = a.shape[0]
    sigma = -float(np.linalg.eigvals(a).real.max())
    if not sigma > 0:
        return None
    alpha = sigma / 2
    shifted = a + alpha * np.eye(size)
    try:
        x = scipy.linalg.solve_continuous_lyapunov(shifted.T, -np.eye(size))
    except (ValueError, np.linalg.LinAlgError):
        return None
    x = (x + x.T) / 2
    residual = np.linalg.norm(shifted.T @ x + x @ shifted + np.eye(size)) / (
        2.0 * np.linalg.norm(shifted) * np.linalg.norm(x) + math.sqrt(size)
    )
    extremes = np.linalg.eigvalsh(x)
    if not np.all(np.isfinite(extremes)) or extremes[0] <= 0 or residual > 1e-10:
        return None
    return x, float(extremes[0]), alpha


def _taylor_advance(a: FloatArray, s: FloatArray, tau: float, terms: int = 30) -> FloatArray:
    """``e^{A tau} s`` by its Taylor series (``|A| tau`` small)."""
    result, term = s.copy(), s.copy()
    for k in range(1, terms):
        term = (a @ term) * (tau / k)
        result = result + term
        if np.abs(term).max() <= 1e-17 * max(np.abs(result).max(), 1e-300):
            break
    return result


def _advance(
    a: FloatArray, b: FloatArray | None, s: FloatArray, u: FloatArray | None, tau: float
) -> FloatArray:
    """Exact ``s(tau)`` of ``s' = A s + B u`` (u held) from ``s(0) = s``."""
    if b is None or u is None or not np.any(u):
        if np.abs(a).sum(axis=1).max() * tau <= 0.5:
            return _taylor_advance(a, s, tau)
        return scipy.linalg.expm(a * tau) @ s
    size, inputs = a.shape[0], b.shape[1]
    block = np.zeros((size + inputs, size + inputs))
    block[:size, :size], block[:size, size:] = a, b
    exponential = scipy.linalg.expm(block * tau)
    return exponential[:size, :size] @ s + exponential[:size, size:] @ u


#: Largest condition number of the eigenvectors for `_Flow`'s modal route.
_FLOW_CONDITION = 1e4


class _Flow:
    r"""``s(tau)`` of ``s' = A s + B u`` (``u`` held) for many ``tau``, one
    decomposition for all of them.

    With ``A = V diag(lambda) V^{-1}`` and ``c = V^{-1} s``, ``d = V^{-1} B u``:
    ``s(tau) = V (e^{lambda tau} c + tau phi_1(lambda tau) d)``,
    ``phi_1(z) = (e^z - 1) / z``. Where the eigenvectors are ill-conditioned
    (condition above `_FLOW_CONDITION`: a defective or nearly defective
    ``A``, such as a rigid-body Jordan block) every ``tau`` takes the
    exponential instead (`_advance`).
    """

    def __init__(self, a: FloatArray, b: FloatArray | None) -> None:
        self.a, self.b = a, b
        self.modal: tuple[ComplexArray, ComplexArray, ComplexArray] | None = None
        if a.size == 0:
            return
        eigenvalues, vectors = np.linalg.eig(a)
        if not np.all(np.isfinite(eigenvalues)) or np.linalg.cond(vectors) > _FLOW_CONDITION:
            return
        self.modal = (eigenvalues, vectors, np.linalg.inv(vectors))

    def at(self, s: FloatArray, u: FloatArray | None, tau: float) -> FloatArray:
        """The state at `tau` from `s`, `u` held."""
        if self.modal is None:
            return _advance(self.a, self.b, s, u, tau)
        eigenvalues, vectors, inverse = self.modal
        z = eigenvalues * tau
        coefficients = np.exp(z) * (inverse @ s)
        if self.b is not None and u is not None and np.any(u):
            small = np.abs(z) < 1e-2  # phi_1 by its series where (e^z - 1) / z cancels
            series = np.ones_like(z)
            for k in range(7, 1, -1):  # 1 + z/2 (1 + z/3 (1 + ... z/7)): error below 1e-16
                series = 1.0 + z / k * series
            phi = np.where(small, series, (np.exp(z) - 1.0) / np.where(small, 1.0, z))
            coefficients = coefficients + tau * phi * (inverse @ (self.b @ u))
        return (vectors @ coefficients).real


def _squared_amplitudes(
    c_w: FloatArray, states: FloatArray, derivatives: FloatArray
) -> tuple[FloatArray, FloatArray]:
    w, dw = c_w @ states, c_w @ derivatives
    return w[0::2] ** 2 + w[1::2] ** 2, 2.0 * (w[0::2] * dw[0::2] + w[1::2] * dw[1::2])


#: Margin on the bound of a Hermite cubic's largest value (`_AmplitudeTracker`):
#: far above the rounding of the bound and of the cubic's exact extremes.
_BOUND_MARGIN = 1e-9


class _AmplitudeTracker:
    """The last interval, per mode, where the squared amplitude leaves its band.

    Each interval's largest value is bounded first, ``H(t) <= c0 + |c1| +
    |c2| + |c3|`` on ``[0, 1]``; the exact extremes (`hermite_extremes`)
    are computed only where the bound does not settle the question (could
    the interval leave the band, or hold the peak?), so that a run's long
    stretches well inside its band cost four products per point.
    """

    def __init__(self, band_squared: FloatArray, modes: int) -> None:
        self.limit = band_squared * (1.0 + BAND_RTOL) ** 2
        self.last = np.full(modes, -1)
        #: By mode: (t_k, s_k, u_k, fraction) of that interval.
        self.start: dict[int, tuple[float, FloatArray, FloatArray | None, float]] = {}
        self.highest = 0.0  # the largest squared amplitude so far

    @property
    def peak(self) -> float:
        """The largest amplitude so far."""
        return float(np.sqrt(max(self.highest, 0.0)))

    def update(
        self,
        offset: int,
        times: FloatArray,
        states: FloatArray,
        inputs: FloatArray | None,
        amplitude: FloatArray,
        slope_left: FloatArray,
        slope_right: FloatArray,
        h: float,
    ) -> None:
        """One chunk: squared amplitudes at its points, their slopes at the
        left and right ends of each interval (they differ where a held force
        jumps), the states and the held inputs of each interval."""
        y0, y1 = amplitude[:, :-1], amplitude[:, 1:]
        c = _coefficients(y0, y1, slope_left, slope_right, h)
        bound = (c[0] + np.abs(c[1]) + np.abs(c[2]) + np.abs(c[3])) * (1.0 + _BOUND_MARGIN)
        ends = np.maximum(y0, y1)  # the cubic's largest value is at least these
        floor = max(self.highest, float(ends.max()))
        limit = self.limit[:, None]
        surely_out = ends > limit
        exact = (bound > floor) | ((bound > limit) & ~surely_out)
        outside = surely_out
        if exact.any():
            rows, columns = np.nonzero(exact)
            high, _, _, _ = hermite_extremes(
                y0[rows, columns],
                y1[rows, columns],
                slope_left[rows, columns],
                slope_right[rows, columns],
                h,
                places=False,
            )
            floor = max(floor, float(high.max()))
            outside = surely_out.copy()
            outside[rows, columns] |= high > self.limit[rows]
        self.highest = floor
        for mode in np.flatnonzero(outside.any(axis=1)):
            k = int(np.flatnonzero(outside[mode])[-1])
            _, at, _, _ = hermite_extremes(
                y0[mode, k : k + 1],
                y1[mode, k : k + 1],
                slope_left[mode, k : k + 1],
                slope_right[mode, k : k + 1],
                h,
            )
            self.last[mode] = offset + k
            held = None if inputs is None else inputs[:, k]
            self.start[int(mode)] = (
                times[k],
                states[:, k].copy(),
                held,
                float(cast(FloatArray, at)[0]),
            )

    def settling(
        self,
        a: FloatArray,
        b: FloatArray | None,
        c_w: FloatArray,
        h: float,
        end_amplitude: FloatArray,
    ) -> FloatArray:
        """Per-mode settling times (0: never outside, NaN: outside at the end)."""
        result = np.zeros(self.last.size)
        flow = _Flow(a, b) if np.any(self.last >= 0) else None
        for mode, last in enumerate(self.last):
            if last < 0:
                continue
            if end_amplitude[mode] > self.limit[mode]:
                result[mode] = np.nan
                continue
            start, state, held, fraction = self.start[mode]
            rows = c_w[2 * mode : 2 * mode + 2]

            def excess(
                tau: float,
                state: FloatArray = state,
                held: FloatArray | None = held,
                rows: FloatArray = rows,
                mode: int = mode,
            ) -> float:
                value = rows @ cast(_Flow, flow).at(state, held, tau)
                return float(value @ value) - self.limit[mode]

            low = fraction * h
            if excess(low) <= 0:  # the interpolant's excursion was not real: search it all
                grid = np.linspace(0.0, h, 33)
                above = [tau for tau in grid if excess(tau) > 0]
                if not above:
                    result[mode] = start  # inside throughout to rounding
                    continue
                low = above[-1]
            if excess(h) > 0:
                result[mode] = start + h
                continue
            result[mode] = start + scipy.optimize.brentq(
                excess, low, h, xtol=1e-14 * max(h, 1.0), rtol=1e-14
            )
        return result


@dataclass(frozen=True)
class RunMetrics:
    """Metrics of a run on its exact solution (`linear_run`, `held_run`).

    Attributes
    ----------
    settling : ndarray, shape (n,)
        Per mode, the time it enters its band for good [s] (0: inside from
        the start; NaN: not settled within the horizon).
    energy : float
        ``int F^T F dt``, exact (held forces: the sum).
    fuel : ndarray, shape (p,)
        ``int |F_j| dt`` per actuator.
    peak_force : ndarray, shape (p,)
        ``max |F_j|``.
    peak_amplitude, final_amplitude : float
        Largest mode amplitude over the run, and at ``T``.
    steps, step : int, float
        The internal grid used (steps actually taken, and ``h``; held forces:
        sample intervals times the steps each is split into).
    fuel_tail_bound : float
        Bound on the fuel after an early stop (0 if the grid ran to ``T``).
    covariance : ndarray or None
        ``int_0^T s s^T dt``, if asked for (`linear_run`).
    """

    settling: FloatArray
    energy: float
    fuel: FloatArray
    peak_force: FloatArray
    peak_amplitude: float
    final_amplitude: float
    steps: int
    step: float
    fuel_tail_bound: float = 0.0
    covariance: FloatArray | None = None


def _transition_powers(transition: FloatArray, block: int = _POWER_BLOCK) -> FloatArray:
    """``[T; T^2; ...; T^b]`` stacked, shape ``(b ns, ns)``, for `_propagate`."""
    size = transition.shape[0]
    powers = np.empty((block, size, size))
    powers[0] = transition
    for index in range(1, block):
        powers[index] = powers[index - 1] @ transition
    return powers.reshape(block * size, size)


def _propagate(
    transition: FloatArray, state: FloatArray, count: int, powers: FloatArray | None = None
) -> FloatArray:
    """``s_k = T^k s_0`` for k = 0..count, as columns.

    With `powers` (`_transition_powers`, b of them): ``T^b`` steps from
    ``s_0`` to ``s_b, s_2b, ...``, one by one, then every state between
    from the stacked powers in one matrix product (BLAS 3) instead of
    ``count`` matrix-vector products.
    """
    size = state.size
    states = np.empty((size, count + 1))
    states[:, 0] = state
    if powers is None or count < 2 * (powers.shape[0] // size):
        for k in range(count):
            states[:, k + 1] = transition @ states[:, k]
        return states
    block = powers.shape[0] // size
    coarse_count = -(-count // block)  # blocks, the last one possibly partial
    stride = powers[-size:]  # T^b
    coarse = np.empty((size, coarse_count))
    coarse[:, 0] = state
    for j in range(1, coarse_count):
        coarse[:, j] = stride @ coarse[:, j - 1]
    fine = (powers @ coarse).reshape(block, size, coarse_count)  # [i, :, j] = T^(i+1) s_jb
    filled = fine.transpose(1, 2, 0).reshape(size, coarse_count * block)
    states[:, 1:] = filled[:, :count]
    return states


def transition_states(transition: FloatArray, state: FloatArray, count: int) -> FloatArray:
    """``s_k = T^k s_0`` for ``k = 0 ... count``, as columns (`_propagate`:
    the stacked powers of ``T`` fill the states between every 64th).

    Parameters
    ----------
    transition : ndarray, shape (ns, ns)
        ``T``.
    state : ndarray, shape (ns,)
        ``s_0``.
    count : int
        Number of steps.

    Returns
    -------
    ndarray, shape (ns, count + 1)
    """
    powers = _transition_powers(transition) if count > 2 * _POWER_BLOCK else None
    return _propagate(transition, np.asarray(state, dtype=float), count, powers)


def _overflow(what: str, duration: float) -> NumericalError:
    """The error of a response that overflows within the horizon."""
    return NumericalError(
        f"{what}: the response overflows within the horizon of {duration:g} s (an unstable design)"
    )


def _linear_grid(
    a: FloatArray,
    s0: FloatArray,
    band: FloatArray,
    duration: float,
    resolution: float,
    max_steps: int,
    what: str,
) -> tuple[float, tuple[FloatArray, float, float] | None, int, float]:
    """``(rate, certificate, steps, h)`` of `linear_run`: the fastest
    ``|eigenvalue|``, the decay certificate of a stable loop (`_decay_bound`)
    and the internal grid (unlimited with a certificate, if the decay is fast
    enough for the early stop to come within `max_steps`).

    Raises
    ------
    ResourceLimitError
        If the run would take more than `max_steps` steps.
    """
    eigenvalues = np.linalg.eigvals(a) if a.size else np.zeros(0)
    rate = float(np.abs(eigenvalues).max()) if eigenvalues.size else 0.0
    stable = bool(eigenvalues.size) and not unstable_poles(eigenvalues).size
    certificate = _decay_bound(a) if stable else None
    steps, h = internal_grid(
        duration, rate, resolution, max_steps=np.inf if certificate else max_steps, what=what
    )
    if certificate is not None and steps > max_steps:
        lyapunov, low_x, alpha = certificate  # V decays at least as e^{-2 alpha t}
        start = max(float(s0 @ lyapunov @ s0), 1e-300)
        needed = (math.log(start / (low_x * max(band.min(), 1e-300) ** 2)) + 60.0) / (
            2.0 * alpha * h
        )
        if needed > max_steps:
            raise ResourceLimitError(
                f"{what}: the response decays too slowly for this horizon (slowest decay rate "
                f"{2 * alpha:.3g} 1/s): about {needed:.3g} internal steps of {h:.3g} s are "
                f"needed; the limit is {max_steps:.3g} (shorten the duration)"
            )
    return rate, certificate, steps, h


def _end_amplitudes(
    a: FloatArray, s0: FloatArray, c_w: FloatArray, duration: float, what: str
) -> FloatArray:
    """The squared mode amplitudes at ``T``, from the exact final state."""
    with np.errstate(over="raise", invalid="raise"):
        try:
            final = scipy.linalg.expm(a * duration) @ s0
        except FloatingPointError:
            raise _overflow(what, duration) from None
    w_final = c_w @ final
    return w_final[0::2] ** 2 + w_final[1::2] ** 2


class _EarlyStop:
    """When a stable linear run may stop: the bounds of the module docstring
    on what is left of it, from the Lyapunov certificate ``(X, lambda_min, alpha)``."""

    def __init__(
        self,
        certificate: tuple[FloatArray, float, float],
        c_w: FloatArray,
        c_f: FloatArray,
        band: FloatArray,
    ) -> None:
        self.lyapunov, self.low_x, self.alpha = certificate
        self.reach = np.linalg.norm(c_w, 2) ** 2 / self.low_x
        self.force_norms = np.linalg.norm(c_f, axis=1)
        self.force_gain = np.linalg.norm(c_f, 2) ** 2
        self.band = band

    def tail(self, state: FloatArray, fuel: FloatArray, energy: float) -> float | None:
        """The bound on the fuel after `state` if the run may stop there, else None."""
        value = max(float(state @ self.lyapunov @ state), 0.0)
        tail = float(self.force_norms.sum() * math.sqrt(value / self.low_x) / self.alpha)
        energy_tail = self.force_gain * value  # int |s|^2 dt <= V
        if (
            self.reach * value <= self.band.min() ** 2
            and tail <= 1e-12 * max(fuel.sum(), 1e-300)
            and energy_tail <= 1e-12 * max(energy, 1e-300)
        ):
            return tail
        return None


class _LinearTotals:
    """What a linear run accumulates over its chunks: the energy (exact,
    `step_gramian`), fuel and peaks (Hermite) of the forces ``F = C_F s``,
    the amplitudes' band exits (`_AmplitudeTracker`) and, if asked for, the
    second moment ``sum_k s_k s_k^T``."""

    def __init__(
        self,
        a: FloatArray,
        c_w: FloatArray,
        c_f: FloatArray,
        band: FloatArray,
        h: float,
        covariance: bool,
    ) -> None:
        self.a, self.c_w, self.c_f, self.h = a, c_w, c_f, h
        self.gramian = step_gramian(a, c_f.T @ c_f, h)
        self.tracker = _AmplitudeTracker(band**2, c_w.shape[0] // 2)
        self.fuel, self.peak = np.zeros(c_f.shape[0]), np.zeros(c_f.shape[0])
        self.energy = 0.0
        self.second_moment = np.zeros((a.shape[0], a.shape[0])) if covariance else None

    def add(self, done: int, states: FloatArray) -> None:
        """One chunk: the states at its grid points, from step `done` on."""
        h, left = self.h, states[:, :-1]
        slopes = self.a @ states
        times = (done + np.arange(states.shape[1], dtype=float)) * h
        self.energy += float(np.sum(left * (self.gramian @ left)))
        if self.second_moment is not None:
            self.second_moment += left @ left.T
        forces, force_slopes = self.c_f @ states, self.c_f @ slopes
        ends = (forces[:, :-1], forces[:, 1:], force_slopes[:, :-1], force_slopes[:, 1:])
        high, _, low, _ = hermite_extremes(*ends, h, places=False)
        self.fuel += hermite_abs_integral(*ends, h, extremes=(high, low))
        self.peak = np.maximum(self.peak, np.maximum(high.max(axis=1), -low.min(axis=1)))
        amplitude, slope = _squared_amplitudes(self.c_w, states, slopes)
        self.tracker.update(done, times, states, None, amplitude, slope[:, :-1], slope[:, 1:], h)

    def metrics(self, end_amplitude: FloatArray, steps: int, tail: float) -> RunMetrics:
        """The run's `RunMetrics` after `steps` steps (`tail`: the fuel bound
        after an early stop)."""
        a, h, second_moment = self.a, self.h, self.second_moment
        return RunMetrics(
            settling=self.tracker.settling(a, None, self.c_w, h, end_amplitude),
            energy=self.energy,
            fuel=self.fuel,
            peak_force=self.peak,
            peak_amplitude=max(self.tracker.peak, float(np.sqrt(end_amplitude.max()))),
            final_amplitude=float(np.sqrt(end_amplitude.max())),
            steps=steps,
            step=h,
            fuel_tail_bound=tail,
            covariance=None if second_moment is None else step_covariance(a, second_moment, h),
        )


def linear_run(
    a: ArrayLike,
    s0: ArrayLike,
    c_w: FloatArray,
    c_f: FloatArray,
    duration: float,
    band: ArrayLike,
    *,
    resolution: float = RESOLUTION,
    max_steps: int = MAX_STEPS,
    covariance: bool = False,
    what: str = "the run",
) -> RunMetrics:
    """Settling, energy, fuel and peaks of ``s' = A s`` from ``s0`` over ``[0, duration]``.

    Parameters
    ----------
    a : array_like, shape (ns, ns)
        The closed loop's state matrix.
    s0 : array_like, shape (ns,)
        The initial state.
    c_w : ndarray, shape (2n, ns)
        Modal state ``w = C_w s`` (pairs ``xi_r, eta_r``).
    c_f : ndarray, shape (p, ns)
        Forces ``F = C_F s``.
    duration : float
        The horizon ``T`` [s].
    band : float or ndarray, shape (n,)
        Band on each mode's amplitude.
    resolution, max_steps : float, int
        See `internal_grid`.
    covariance : bool
        Also return ``int_0^T s s^T dt`` (exact, `step_covariance`).
    what : str
        What runs, for messages.

    Returns
    -------
    RunMetrics
    """
    a, s0 = np.asarray(a, dtype=float), np.asarray(s0, dtype=float)
    modes = c_w.shape[0] // 2
    band = np.broadcast_to(np.asarray(band, dtype=float), (modes,))
    rate, certificate, steps, h = _linear_grid(a, s0, band, duration, resolution, max_steps, what)
    end_amplitude = _end_amplitudes(a, s0, c_w, duration, what)
    early = None if certificate is None else _EarlyStop(certificate, c_w, c_f, band)
    transition = scipy.linalg.expm(a * h)
    powers = _transition_powers(transition) if steps > 2 * _POWER_BLOCK else None
    totals = _LinearTotals(a, c_w, c_f, band, h, covariance)
    state, done, tail = s0.copy(), 0, 0.0
    with np.errstate(over="raise", invalid="raise"):
        try:
            while done < steps:
                count = min(_CHUNK, steps - done)
                if done + count > max_steps:
                    raise ResourceLimitError(
                        f"{what}: the response does not decay within {max_steps:.3g} internal "
                        f"steps of {h:.3g} s (fastest pole |lambda| = {rate:.3g} rad/s); shorten "
                        "the duration"
                    )
                states = _propagate(transition, state, count, powers)
                totals.add(done, states)
                state, done = states[:, -1], done + count
                if early is not None and done < steps:
                    bound = early.tail(state, totals.fuel, totals.energy)
                    if bound is not None:
                        tail = bound
                        break
        except FloatingPointError:
            raise _overflow(what, duration) from None
    return totals.metrics(end_amplitude, done, tail)


def _substeps(
    a: FloatArray, dt: float, intervals: int, resolution: float, max_steps: int, what: str
) -> int:
    """Steps each sample interval of `held_run` is split into (``resolution``
    radians of the fastest pole a step).

    Raises
    ------
    ResourceLimitError
        If the run would take more than `max_steps` steps in all.
    """
    rate = float(np.abs(np.linalg.eigvals(a)).max()) if a.size else 0.0
    substeps = max(1, math.ceil(dt * rate / resolution))
    if intervals * substeps > max_steps:
        raise ResourceLimitError(
            f"{what}: {intervals} samples of {dt:g} s, each split into {substeps:.3g} steps to "
            f"follow the fastest pole ({rate:.3g} rad/s), make {intervals * substeps:.3g} internal "
            f"steps; the limit is {max_steps:.3g} (shorten the duration)"
        )
    return substeps


def _held_step(a: FloatArray, b: FloatArray, h: float) -> tuple[FloatArray, FloatArray]:
    """``(e^{A h}, int_0^h e^{A t} dt B)``: one exact step of ``s' = A s + B F``, F held."""
    size = a.shape[0]
    block = np.zeros((size + b.shape[1], size + b.shape[1]))
    block[:size, :size], block[:size, size:] = a, b
    step = scipy.linalg.expm(block * h)
    return step[:size, :size], step[:size, size:]


def _held_amplitudes(
    c_wa: FloatArray, c_wb: FloatArray, c_w: FloatArray, points: FloatArray, spread: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Squared amplitudes at the grid `points` and their slopes at the left
    and right end of each interval, under the forces `spread` held on it
    (the slopes differ where a held force jumps); ``c_wa = C_w A`` and
    ``c_wb = C_w B``, so that ``w' = C_w A s + C_w B F``."""
    w, drift, pushed = c_w @ points, c_wa @ points, c_wb @ spread
    wl, wr = drift[:, :-1] + pushed, drift[:, 1:] + pushed
    amplitude = w[0::2] ** 2 + w[1::2] ** 2
    slope_left = 2.0 * (w[0::2, :-1] * wl[0::2] + w[1::2, :-1] * wl[1::2])
    slope_right = 2.0 * (w[0::2, 1:] * wr[0::2] + w[1::2, 1:] * wr[1::2])
    return amplitude, slope_left, slope_right


def _held_points(
    phi: FloatArray,
    gamma: FloatArray,
    states: FloatArray,
    inputs: FloatArray,
    first: int,
    substeps: int,
) -> FloatArray:
    """The exact states on the internal grid of the sample intervals
    ``first, ..., first + K - 1`` (`inputs` held on each, K columns) and at
    the sample after the last."""
    size, last = phi.shape[0], first + inputs.shape[1]
    if substeps == 1:  # the grid is the samples
        return states[:, first : last + 1]
    grid = np.empty((size, last - first, substeps))
    grid[:, :, 0] = states[:, first:last]
    for j in range(substeps - 1):  # the exact solution inside each interval
        grid[:, :, j + 1] = phi @ grid[:, :, j] + gamma @ inputs
    return np.concatenate([grid.reshape(size, -1), states[:, last : last + 1]], axis=1)


def held_run(
    a: FloatArray,
    b: FloatArray,
    states: FloatArray,
    forces: FloatArray,
    c_w: FloatArray,
    dt: float,
    band: ArrayLike,
    *,
    resolution: float = RESOLUTION,
    max_steps: int = MAX_STEPS,
    what: str = "the run",
) -> RunMetrics:
    """Metrics of ``s' = A s + B F_k`` on ``[t_k, t_k + dt)``, from its samples.

    Energy, fuel and peak force are exact sums of the held forces. The
    squared amplitudes are searched inside each sample interval on a grid of
    ``resolution`` radians of the fastest pole (the exact solution,
    restarted from each sample), chunk by chunk, and the last exit from the
    band refined by root-finding on the exact solution.

    Parameters
    ----------
    a, b : ndarray
        The plant ``s' = A s + B F``.
    states : ndarray, shape (ns, K + 1)
        Exact states at the samples ``t_k = k dt``.
    forces : ndarray, shape (p, K + 1)
        ``F_k`` held over ``[t_k, t_{k+1})`` (the last column, at ``T``, is
        not used).
    c_w : ndarray, shape (2n, ns)
        Modal state ``w = C_w s`` (pairs ``xi_r, eta_r``).
    dt : float
        The sampling interval [s].
    band : float or ndarray, shape (n,)
        Band on each mode's amplitude.
    resolution, max_steps : float, int
        See `internal_grid`.
    what : str
        What runs (the key of its sampling interval), for messages.

    Returns
    -------
    RunMetrics
    """
    modes = c_w.shape[0] // 2
    band = np.broadcast_to(np.asarray(band, dtype=float), (modes,))
    held = forces[:, :-1]
    intervals = held.shape[1]
    substeps = _substeps(a, dt, intervals, resolution, max_steps, what)
    h = dt / substeps
    phi, gamma = _held_step(a, b, h)
    tracker = _AmplitudeTracker(band**2, modes)
    per_chunk = max(1, _CHUNK // substeps)
    c_wa, c_wb = c_w @ a, c_w @ b
    for first in range(0, intervals, per_chunk):
        last = min(first + per_chunk, intervals)
        inputs = held[:, first:last]
        points = _held_points(phi, gamma, states, inputs, first, substeps)
        spread = np.repeat(inputs, substeps, axis=1)
        amplitude, slope_left, slope_right = _held_amplitudes(c_wa, c_wb, c_w, points, spread)
        times = (first * substeps + np.arange(points.shape[1], dtype=float)) * h
        tracker.update(
            first * substeps, times, points, spread, amplitude, slope_left, slope_right, h
        )
    w_end = c_w @ states[:, -1]
    end_amplitude = w_end[0::2] ** 2 + w_end[1::2] ** 2
    settling = tracker.settling(a, b, c_w, h, end_amplitude)
    return RunMetrics(
        settling=settling,
        energy=float(dt * (held**2).sum()),
        fuel=dt * np.abs(held).sum(axis=1),
        peak_force=np.abs(held).max(axis=1),
        peak_amplitude=max(tracker.peak, float(np.sqrt(end_amplitude.max()))),
        final_amplitude=float(np.sqrt(end_amplitude.max())),
        steps=intervals * substeps,
        step=h,
    )
