r"""State-space parameter loci: closed-loop eigenvalues as one parameter varies.

python-control's `root_locus` handles a single-input single-output loop
under a scalar gain. The loops here are multivariable, so `parameter_locus`
takes any matrix function ``A(p)`` and follows its eigenvalues over a grid of
``p``, keeping each branch continuous: the eigenvalues at each step are
matched to the previous step's by the assignment of least total distance
(`scipy.optimize.linear_sum_assignment`) after a linear prediction from
the two previous steps, so that branches pass straight through crossings
instead of bouncing off them; never by sorting. (An avoided crossing
narrower than about one grid step is followed as a crossing: refine the
grid where branches come close.)

Ready-made loci: the modal damping gain (`damping_gain_locus`), the observer
gain scale ``B_0 -> kappa B_0`` (`observer_gain_locus`) and the spin rate
(`spin_rate_locus`: for the open loop the Campbell diagram, for a closed
loop a fixed design evaluated over ``Omega``).

The open-loop Campbell diagram of a plant whose `m` and `k` do not depend
on the spin rate and whose `g` is proportional to it (checked at every
grid value) takes the batched route of `workbench.analysis.campbell`: one
symmetric eigenvalue problem per speed, all speeds in one stacked LAPACK
call, and the branches followed by the same predictor and matching (in one
dimension, where the least-distance assignment is the matching in sorted
order); `campbell_locus` is that route for given ``(m, g_unit, k)``.
"""

import warnings
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import TypeAlias

import control
import numpy as np
import pandas as pd
import scipy.optimize
import scipy.sparse
from numpy.typing import NDArray

from ..checks import (
    as_real_array,
    check_callable,
    instance_of,
    integer_in_range,
    optional_instance_of,
    read_only,
)
from ..display import clip, fmt, html_table, one_line
from ..errors import ArgumentError, DimensionError, NonFiniteError
from ..laws import ActuatedDesign, ModalDamping, ModalRealization, ObserverDesign
from ..numerics.stability import MARGINAL_RTOL, unstable_poles
from ..plant import GyroscopicSystem, ModalBasis, modal_analysis
from ..plant.gyroscopic import DENSE_LIMIT
from ..types import ArrayLike, ComplexArray, FloatArray, Matrix, SparseMatrix
from .campbell import campbell_problem

__all__ = [
    "LocusResult",
    "campbell_locus",
    "siso_damping_check",
    "damping_gain_locus",
    "observer_gain_locus",
    "parameter_locus",
    "spin_rate_locus",
    "stability_onset",
]

#: The values a locus follows: eigenvalues (complex) or frequencies (real).
_Values: TypeAlias = NDArray[np.inexact]


@dataclass(frozen=True, eq=False)
class LocusResult:
    """Eigenvalue branches over a parameter grid (returned by the loci).

    Attributes
    ----------
    parameter : str
        What varies, with its unit (``"spin rate [rad/s]"``).
    values : ndarray, shape (N,)
        The grid.
    branches : ndarray of complex, shape (N, k)
        Column j is branch j, continuous in the parameter.
    name : str
        What the locus is of (``"open loop"``, a design's name).
    onset : float or None
        For a spin-rate locus: the lowest spin rate of the range at which a
        branch's real part crosses zero into the right half-plane,
        root-found (`stability_onset`); None when no branch does (or for
        other loci).
    """

    parameter: str
    values: FloatArray
    branches: ComplexArray
    name: str = ""
    onset: float | None = None

    @property
    def start(self) -> ComplexArray:
        """The eigenvalues at the first parameter value."""
        return self.branches[0]

    def largest_jump(self) -> float:
        """Largest step of any branch between neighbouring parameter values."""
        return float(np.abs(np.diff(self.branches, axis=0)).max()) if self.values.size > 1 else 0.0

    def _figures(self) -> dict[str, str | int]:
        """Key figures as text: range, sizes, the rightmost point and where."""
        count, k = self.branches.shape
        figures: dict[str, str | int] = {
            "parameter": clip(self.parameter, 40),
            "range": f"{fmt(self.values[0])} to {fmt(self.values[-1])}" if count else "empty",
            "points": count,
            "branches": k,
        }
        if count and k:
            real = self.branches.real
            # of real parts equal to rounding, the first in the upper half-plane
            tied = real >= real.max() - 1e-9 * np.abs(self.branches).max()
            upper = tied & (self.branches.imag >= 0)
            step, branch = np.argwhere(upper if upper.any() else tied)[0]
            figures["largest real part"] = fmt(real[step, branch])
            figures["at"] = (
                f"{figures['parameter']} = {fmt(self.values[step])} "
                f"(pole {fmt(self.branches[step, branch])}, branch {branch + 1})"
            )
        return figures

    def __repr__(self) -> str:
        figures = self._figures()
        parts = [
            f"{figures['parameter']!r} from {figures['range']}, {figures['points']} points, "
            f"{figures['branches']} branches"
        ]
        if self.name:
            parts[0] = f"{clip(self.name, 40)}: {parts[0]}"
        if "at" in figures:
            parts.append(f"largest real part {figures['largest real part']} at {figures['at']}")
        if self.onset is not None:
            parts.append(f"unstable from {fmt(self.onset)}")
        return one_line("LocusResult", parts)

    def _repr_html_(self) -> str:
        figures = self._figures()
        rows = [("of", clip(self.name, 80) or "-")]
        rows += [
            (key, value if isinstance(value, str) else fmt(value)) for key, value in figures.items()
        ]
        return html_table(rows, caption="LocusResult")

    def to_pandas(self) -> pd.DataFrame:
        """Tidy: one row per parameter value and branch (re, im)."""
        count, k = self.branches.shape
        return pd.DataFrame(
            {
                self.parameter: np.repeat(self.values, k),
                "branch": np.tile(np.arange(1, k + 1), count),
                "re": self.branches.real.ravel(),
                "im": self.branches.imag.ravel(),
            }
        )


#: Most halvings of a grid step (`parameter_locus`'s refine): each halves
#: the step where a branch jumps, up to ``2**refine`` evaluations in one step.
MAX_REFINE = 30


def _grid(values: ArrayLike, name: str = "values") -> FloatArray:
    """`values` as a finite, strictly monotonic 1-D float array."""
    try:
        values = as_real_array(values, name, ndim=1)
    except (DimensionError, NonFiniteError) as error:
        raise ArgumentError(f"{name} must be a 1-D array of finite numbers: {error}") from None
    if values.size < 1:
        raise ArgumentError(f"{name} must be a 1-D array of finite numbers; got none")
    if values.size > 1 and not (np.all(np.diff(values) > 0) or np.all(np.diff(values) < 0)):
        raise ArgumentError(f"{name} must be strictly monotonic")
    return values


def _track(previous: _Values, current: _Values) -> _Values:
    distance = np.abs(previous[:, None] - current[None, :])
    _, order = scipy.optimize.linear_sum_assignment(distance)
    return current[order]


def _follow_branches(
    values: FloatArray,
    first: _Values,
    evaluate: Callable[[int, FloatArray], Iterable[_Values]],
    match: Callable[[_Values, _Values], _Values],
    spread: float,
    refine: int,
    caller: str,
) -> list[_Values]:
    """Branches over the grid `values`, matched step by step from `first`.

    `evaluate(index, points)` gives the eigenvalues (or frequencies) at the
    `points` between ``values[index - 1]`` and ``values[index]`` (an
    iterable, consumed in order); `match(predicted, current)` orders
    `current` as the branches of `predicted` (a linear prediction from the
    last two accepted points). Where a branch would move by more than a
    tenth of `spread` in a step, the interval is subdivided, up to `refine`
    halvings, then a warning names `caller`. Returns the list of the
    branches at each grid value.
    """
    tracked = [first]
    # the last accepted point (p, eigenvalues) and the one before, for the predictor
    previous, before = (values[0], first), None
    for index in range(1, values.size):
        low, high = values[index - 1], values[index]
        steps = 1
        while True:  # subdivide until every branch moves by a small amount
            points = low + np.linspace(0, 1, steps + 1)[1:] * (high - low)
            last, earlier, ok = previous, before, True
            for value, current in zip(points, evaluate(index, points), strict=False):
                predicted = (
                    last[1]
                    if earlier is None
                    else last[1]
                    + (last[1] - earlier[1]) * ((value - last[0]) / (last[0] - earlier[0]))
                )
                nxt = match(predicted, current)
                if np.abs(nxt - last[1]).max() > 0.1 * spread:
                    if steps < 2**refine:
                        ok = False
                        break
                    warnings.warn(
                        f"{caller}: a branch jumps by {np.abs(nxt - last[1]).max():.3g} near "
                        f"{value:g} even after {refine} halvings; use a finer grid there",
                        stacklevel=3,
                    )
                last, earlier = (value, nxt), last
            if ok:
                break
            steps *= 2
        previous, before = last, earlier
        tracked.append(last[1])
    return tracked


def parameter_locus(
    matrix: Callable[[float], FloatArray],
    values: ArrayLike,
    *,
    parameter: str = "parameter",
    name: str = "",
    refine: int = 8,
) -> LocusResult:
    """Eigenvalues of ``matrix(p)`` for p over `values`, branch by branch.

    Parameters
    ----------
    matrix : callable
        ``p -> A(p)``, a square array.
    values : array_like, shape (N,)
        Increasing (or decreasing) parameter values.
    parameter, name : str
        Labels for the result.
    refine : int
        Where a branch would jump by more than a tenth of the spread of the
        eigenvalues between two grid values, the step is subdivided (up to
        `refine` halvings) so that the matching follows the branches through
        near-crossings.

    Returns
    -------
    LocusResult
    """
    check_callable(matrix, "matrix", "a function of the parameter returning a square matrix")
    values = _grid(values)
    refine = integer_in_range(refine, "refine", 0, MAX_REFINE)
    first = np.linalg.eigvals(matrix(values[0]))
    first = first[np.lexsort((first.real, first.imag))]
    spread = max(np.ptp(first.real) + np.ptp(first.imag), 1e-12)

    def eigenvalues(_: int, points: FloatArray) -> Iterable[_Values]:
        # lazily: a jump stops the evaluations of a subdivision
        return (np.linalg.eigvals(matrix(value)) for value in points)

    branches = _follow_branches(
        values, first, eigenvalues, _track, spread, refine, "parameter_locus"
    )
    return LocusResult(
        parameter=parameter,
        values=read_only(values),
        branches=read_only(np.array(branches)),
        name=name,
    )


def damping_gain_locus(
    modes: ModalBasis, rates: ArrayLike, *, realization: ModalRealization | None = None
) -> LocusResult:
    """Poles of modal proportional control as its rate ``2 zeta w`` varies.

    Parameters
    ----------
    modes : ModalBasis
    rates : array_like
        The rates ``2 zeta_r w_r`` [1/s], the same for every mode; 0 gives
        the open loop.
    realization : ModalRealization, optional
        Realize the forces through its actuators (``w' = (A + Pi K_m) w``);
        default the ideal modal forces (``A + K_m``, Eq. 17 per pair).

    Returns
    -------
    LocusResult
    """
    instance_of(modes, "modes", ModalBasis)
    rates = _grid(rates, "rates")
    optional_instance_of(realization, "realization", ModalRealization)
    n = modes.n
    projector = np.eye(2 * n) if realization is None else np.asarray(realization.projector)
    a = modes.A
    name = "modal damping" + ("" if realization is None else " through the actuators")
    return parameter_locus(
        lambda c: a + projector @ ModalDamping(np.asarray(c)).gain(n),
        rates,
        parameter="rate 2ζω [1/s]",
        name=name,
    )


def observer_gain_locus(observer: ObserverDesign, scales: ArrayLike) -> LocusResult:
    """Eigenvalues of ``A - kappa B_0 (C A)`` as the observer gain is scaled.

    ``kappa = 0`` is the open loop, ``kappa = 1`` the designed ``A_0`` (Eq. 27a).

    Parameters
    ----------
    observer : ObserverDesign
        The designed observer (its modes, ``B_0`` and ``C``).
    scales : array_like, shape (N,)
        The factors ``kappa`` on the gain, strictly monotonic.

    Returns
    -------
    LocusResult
    """
    instance_of(observer, "observer", ObserverDesign)
    scales = _grid(scales, "scales")
    a, gain = observer.modes.A, observer.B0 @ observer.C @ observer.modes.A
    return parameter_locus(
        lambda kappa: a - kappa * gain, scales, parameter="observer gain scale κ", name="observer"
    )


#: Entrywise relative difference (with the same floor relative to the
#: largest entry) below which `m`, `k` count as the same at two spin rates
#: and `g` as proportional to the spin rate: rounding, not physics.
LINEAR_SPIN_RTOL = 64 * np.finfo(float).eps


def _close(a: FloatArray, b: FloatArray, rtol: float = LINEAR_SPIN_RTOL) -> bool:
    if np.array_equal(a, b):
        return True
    scale = np.abs(b)
    return bool(np.all(np.abs(a - b) <= rtol * (scale + scale.max())))


def _dense_matrices(system: GyroscopicSystem) -> tuple[FloatArray, FloatArray, FloatArray] | None:
    """``(m, g, k)`` of a system as dense arrays; None if it has none, has
    damping, circulatory forces or rigid-body modes (which the batched
    Campbell route does not hold), or is sparse beyond the dense limit (left
    to the general route and its message)."""
    if not all(hasattr(system, name) for name in ("m", "g", "k")):
        return None
    if not system.is_conservative:
        return None
    matrices: tuple[Matrix, ...] = (system.m, system.g, system.k)
    if any(scipy.sparse.issparse(a) for a in matrices):
        if system.m.shape[0] > DENSE_LIMIT:
            return None
        matrices = tuple(_toarray(a) if scipy.sparse.issparse(a) else a for a in matrices)
    m, g, k = (np.asarray(a) for a in matrices)
    return m, g, k


def _toarray(sparse: SparseMatrix) -> FloatArray:
    """A `scipy.sparse` matrix as a dense array."""
    return sparse.toarray()


def _linear_in_spin(
    systems: Sequence[GyroscopicSystem], rates: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray] | None:
    """``(m, g_unit, k)`` if `m`, `k` are fixed and ``g = rate g_unit``, else None."""
    matrices = []
    for system in systems:
        dense = _dense_matrices(system)
        if dense is None:
            return None
        matrices.append(dense)
    m0, _, k0 = matrices[0]
    reference = int(np.argmax(np.abs(rates)))
    top = rates[reference]
    g_unit = np.zeros_like(m0) if top == 0 else matrices[reference][1] / top
    for (m, g, k), rate in zip(matrices, rates, strict=True):
        if m.shape != m0.shape or g.shape != m0.shape or k.shape != m0.shape:
            return None
        if not (_close(m, m0) and _close(k, k0) and _close(g, rate * g_unit)):
            return None
    return m0, g_unit, k0


def _match_sorted(predicted: _Values, current: _Values) -> _Values:
    """The least-distance matching of real values: in sorted order."""
    matched = np.empty_like(current)
    matched[np.argsort(predicted, kind="stable")] = np.sort(current)
    return matched


def campbell_locus(
    m: ArrayLike | SparseMatrix,
    g_unit: ArrayLike | SparseMatrix,
    k: ArrayLike | SparseMatrix,
    spin_rates: ArrayLike,
    *,
    name: str = "open loop",
    refine: int = 8,
    method: str = "auto",
) -> LocusResult:
    """The Campbell diagram of ``m q'' + Omega g_unit q' + k q = Q``, batched.

    The open-loop eigenvalues ``+- i w_r(Omega)`` of `spin_rate_locus`, for
    fixed `m` and `k` and a gyroscopic matrix proportional to the spin
    rate, from `workbench.analysis.campbell` (one symmetric eigenvalue
    problem per speed, stacked), the branches followed as in
    `parameter_locus` (a linear predictor, the least-distance matching,
    steps subdivided up to `refine` halvings where a branch would jump by
    more than a tenth of the spread).

    Parameters
    ----------
    m, g_unit, k : array_like, shape (n, n)
        Mass, gyroscopic matrix at unit spin rate and stiffness.
    spin_rates : array_like, shape (N,)
        Strictly monotonic [rad/s].
    name : str
        Label of the result.
    refine : int
        See `parameter_locus`.
    method : {'auto', 'planes', 'general'}
        See `workbench.analysis.campbell.campbell_problem`.

    Returns
    -------
    LocusResult
        Branches ``(N, 2n)``: ``-i w_n .. -i w_1, +i w_1 .. +i w_n`` at the
        first spin rate (the order of `parameter_locus`), real parts zero.
    """
    values = _grid(spin_rates, "spin_rates")
    refine = integer_in_range(refine, "refine", 0, MAX_REFINE)
    problem = campbell_problem(
        m, g_unit, k, method=method, max_spin_rate=float(np.abs(values).max())
    )
    grid = problem.frequencies(values)

    def frequencies(index: int, points: FloatArray) -> Iterable[_Values]:
        # the grid's own values are computed once, batched
        return grid[index : index + 1] if points.size == 1 else problem.frequencies(points)

    tracked = _follow_branches(
        values, grid[0], frequencies, _match_sorted, 2.0 * grid[0].max(), refine, "campbell_locus"
    )
    upper = np.array(tracked)
    branches = np.hstack([-1j * upper[:, ::-1], 1j * upper])
    return LocusResult(
        parameter="spin rate [rad/s]",
        values=read_only(values),
        branches=read_only(branches),
        name=name,
    )


def spin_rate_locus(
    system_at: Callable[[float], GyroscopicSystem],
    spin_rates: ArrayLike,
    design: ActuatedDesign | None = None,
) -> LocusResult:
    """Open-loop or closed-loop eigenvalues over the spin rate.

    Parameters
    ----------
    system_at : callable
        ``spin_rate -> GyroscopicSystem`` (for a design file:
        ``design.system(spin_rate=...)``).
    spin_rates : array_like
        [rad/s].
    design : linear design through actuators, optional
        Its controller, fixed, closed around each plant
        (`closed_loop_matrix_on`); None: the open loop, whose eigenvalues
        ``+- i w_r(Omega)`` are the Campbell diagram.

    Returns
    -------
    LocusResult
        With its `onset` (`stability_onset`): the lowest spin rate of the
        range at which the open (or closed) loop turns unstable.

    Notes
    -----
    For the open loop, `system_at` is evaluated at every grid value; if
    `m` and `k` are the same at all of them and `g` is proportional to the
    spin rate (to rounding, `LINEAR_SPIN_RTOL`), the batched route of
    `campbell_locus` is taken, else `parameter_locus` of the state
    matrices.
    """
    check_callable(
        system_at, "system_at", "a function of the spin rate returning a GyroscopicSystem"
    )
    optional_instance_of(design, "design", ActuatedDesign, "a linear design (or None)")
    values = _grid(spin_rates, "spin_rates")
    if design is None:
        systems = [
            instance_of(system_at(rate), f"system_at({rate:g})", GyroscopicSystem)
            for rate in values
        ]
        structure = _linear_in_spin(systems, values)
        if structure is not None:  # conservative throughout: no onset
            return campbell_locus(*structure, values)
        known = dict(zip(values.tolist(), systems, strict=True))

        def system(rate: float) -> GyroscopicSystem:
            found = known.get(float(rate))
            return system_at(rate) if found is None else found

        locus = parameter_locus(
            lambda rate: system(rate).state_matrices("Q")[0],
            values,
            parameter="spin rate [rad/s]",
            name="open loop",
        )
        onset = stability_onset(lambda rate: _open_loop_poles(system(rate)), values)
    else:
        locus = parameter_locus(
            lambda rate: design.closed_loop_matrix_on(system_at(rate)),
            values,
            parameter="spin rate [rad/s]",
            name=design.name,
        )
        onset = stability_onset(
            lambda rate: np.asarray(
                np.linalg.eigvals(design.closed_loop_matrix_on(system_at(rate))), dtype=complex
            ),
            locus.values,
        )
    return LocusResult(locus.parameter, locus.values, locus.branches, locus.name, onset=onset)


def _open_loop_poles(system: GyroscopicSystem) -> ComplexArray:
    """The plant's poles from its modal analysis, rigid-body ones (exactly zero)
    left out: a defective zero eigenvalue is exact there, not smeared over
    ``sqrt(eps)`` as by an eigensolver of the state matrix."""
    poles = modal_analysis(system).eigenvalues
    return poles[poles != 0]


def _growth(poles: ComplexArray) -> float:
    """The largest real part of `poles` that counts as unstable
    (`numerics.stability`), else the largest real part, negative or zero."""
    if not poles.size:
        return -np.inf
    unstable = unstable_poles(poles)
    beyond = unstable[unstable.real > MARGINAL_RTOL * np.abs(unstable)]
    return float(beyond.real.max()) if beyond.size else float(min(poles.real.max(), 0.0))


def stability_onset(
    poles_at: Callable[[float], ComplexArray], values: ArrayLike, rtol: float = 1e-12
) -> float | None:
    """The lowest parameter value of a grid at which a pole enters the right
    half-plane, root-found between grid points.

    A pole is unstable where its real part exceeds ``MARGINAL_RTOL |pole|``
    (on the imaginary axis to rounding is marginal, not unstable: an
    undamped plant never has an onset). The first grid interval that turns
    unstable is refined by Brent's method on the largest real part, to
    `rtol` relative.

    Parameters
    ----------
    poles_at : callable
        ``value -> poles`` (complex array).
    values : array_like, shape (N,)
        The grid, ascending.
    rtol : float
        Relative tolerance of the root.

    Returns
    -------
    float or None
        The onset; the first grid value if the loop is unstable there; None
        if it is stable or marginal throughout.
    """
    grid = _grid(values, "values")
    previous = None
    for index, value in enumerate(grid):
        growth = _growth(np.asarray(poles_at(float(value)), dtype=complex))
        if growth > 0:
            if index == 0:
                return float(value)
            low = float(grid[index - 1])
            if previous is None or previous >= 0:
                return low  # marginal at the grid point before: the onset is there
            return float(
                scipy.optimize.brentq(
                    lambda rate: float(np.max(np.asarray(poles_at(rate)).real)),
                    low,
                    float(value),
                    xtol=np.finfo(float).tiny,
                    rtol=max(rtol, 4 * np.finfo(float).eps),
                )
            )
        previous = growth
    return None


def siso_damping_check(frequency: float, rates: ArrayLike) -> float:
    """One mode under modal damping, by both routes; returns the largest gap.

    The pair ``[[0, w], [-w, -c]]`` is the SISO loop ``G(s) = s / (s^2 + w^2)``
    under the gain c (characteristic polynomial ``s^2 + c s + w^2``), so
    python-control's `root_locus_map` and `parameter_locus` must give the
    same branches.

    Parameters
    ----------
    frequency : float
        The mode's natural frequency ``w`` [rad/s].
    rates : array_like, shape (N,)
        The gains ``c`` (the rate ``2 zeta w`` [1/s]), strictly monotonic.

    Returns
    -------
    float
        The largest distance between the two routes' poles at any gain.
    """
    rates = np.asarray(rates, dtype=float)
    reference = control.root_locus_map(control.tf([1.0, 0.0], [1.0, 0.0, frequency**2]), rates)
    locus = parameter_locus(lambda c: np.array([[0.0, frequency], [-frequency, -c]]), rates)
    gaps = [
        np.abs(np.sort_complex(a) - np.sort_complex(b)).max()
        for a, b in zip(locus.branches, reference.loci, strict=False)
    ]
    return float(max(gaps))
