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

A damped or circulatory plant whose `m` is fixed and whose ``g + c`` and
``k + h`` are affine in the spin rate (`affine_spin_matrices`, checked at
every grid value), with `k` positive definite, takes the batched damped
route: the state matrices of all speeds in one stacked eigenvalue call
(`damped_campbell_problem`), followed as by `parameter_locus`, the onset
root-found on the same state matrices (`damped_campbell_locus`).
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
from ..types import ArrayLike, ComplexArray, FloatArray, IntArray, Matrix, SparseMatrix
from .campbell import DampedCampbellProblem, campbell_problem, damped_campbell_problem

__all__ = [
    "LocusResult",
    "affine_spin_matrices",
    "campbell_locus",
    "damped_campbell_locus",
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


def least_distance_order(previous: _Values, current: _Values) -> IntArray:
    """The order of `current` that matches `previous` at the least total distance.

    Where every value of `previous` has a different nearest value in
    `current`, that matching is the optimum (each term is its row's
    least): no assignment problem is solved; else
    `scipy.optimize.linear_sum_assignment`.

    Parameters
    ----------
    previous, current : ndarray, shape (k,)
        Values (complex or real) to match.

    Returns
    -------
    ndarray of int, shape (k,)
        ``current[order][i]`` is matched to ``previous[i]``.
    """
    distance = np.abs(previous[:, None] - current[None, :])
    nearest = np.argmin(distance, axis=1)
    if np.bincount(nearest, minlength=current.size).max(initial=0) <= 1:
        return nearest
    _, order = scipy.optimize.linear_sum_assignment(distance)
    return np.asarray(order, dtype=np.intp)


def _track(previous: _Values, current: _Values) -> _Values:
    return current[least_distance_order(previous, current)]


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
            # one step: [high] as the formula gives it, without linspace's overhead
            points = (
                np.array([low + (high - low)])
                if steps == 1
                else low + np.linspace(0, 1, steps + 1)[1:] * (high - low)
            )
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


def _dense_general(system: GyroscopicSystem) -> tuple[FloatArray, FloatArray, FloatArray] | None:
    """``(m, g + c, k + h)`` of a system as dense arrays; None if `k` is singular
    (rigid-body modes: their defective zero eigenvalues are left to the modal
    analysis) or the system is sparse beyond the dense limit."""
    if system.k_factor is None:
        return None
    if system.is_sparse:
        if system.n > DENSE_LIMIT:
            return None
        system = system.dense()
    return (
        np.asarray(system.m),
        np.asarray(system.velocity_matrix),
        np.asarray(system.stiffness_matrix),
    )


def affine_spin_matrices(
    systems: Sequence[GyroscopicSystem], rates: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray] | None:
    """``(m, d_0, d_1, s_0, s_1)`` if the plants are affine in the spin rate.

    That is: at every rate, the same `m`, ``g + c = d_0 + rate d_1`` and
    ``k + h = s_0 + rate s_1`` (to rounding, `LINEAR_SPIN_RTOL`: the fit is
    made at the first rate and the one farthest from it, and checked at
    all), `k` positive definite, dense or sparse within `DENSE_LIMIT`, and
    at least one plant damped or circulatory (conservative plants keep
    their own routes). A `SpinningMatrices` plant is affine: ``d_1`` is
    its ``g_per_rate``, ``s_1`` its ``h_per_rate``.

    Parameters
    ----------
    systems : sequence of GyroscopicSystem
        The plant at each rate.
    rates : array_like, shape (N,)
        The spin rates [rad/s], distinct.

    Returns
    -------
    tuple of ndarray, shape (n, n), or None
        None if any condition fails.
    """
    rates = np.asarray(rates, dtype=float)
    if len(systems) != rates.size or not rates.size:
        return None
    if all(system.is_conservative for system in systems):
        return None
    matrices = []
    for system in systems:
        dense = _dense_general(system)
        if dense is None:
            return None
        matrices.append(dense)
    m0 = matrices[0][0]
    if any(matrix.shape != m0.shape for triple in matrices for matrix in triple):
        return None
    far = int(np.argmax(np.abs(rates - rates[0])))
    step = rates[far] - rates[0]
    parts = []
    for position in (1, 2):
        first, last = matrices[0][position], matrices[far][position]
        per_rate = np.zeros_like(first) if step == 0 else (last - first) / step
        parts.extend([first - rates[0] * per_rate, per_rate])
    d0, d1, s0, s1 = parts
    for (m, d, s), rate in zip(matrices, rates, strict=True):
        if not (_close(m, m0) and _close(d, d0 + rate * d1) and _close(s, s0 + rate * s1)):
            return None
    return m0, d0, d1, s0, s1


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


def damped_campbell_locus(
    m: ArrayLike | SparseMatrix,
    d: ArrayLike | SparseMatrix,
    s: ArrayLike | SparseMatrix,
    spin_rates: ArrayLike,
    *,
    d_per_rate: ArrayLike | SparseMatrix | None = None,
    s_per_rate: ArrayLike | SparseMatrix | None = None,
    name: str = "open loop",
    refine: int = 8,
) -> LocusResult:
    """The damped Campbell diagram and onset of ``m q'' + d(Omega) q' + s(Omega) q = Q``, batched.

    ``d(Omega) = d + Omega d_per_rate``, ``s(Omega) = s + Omega s_per_rate``
    (`workbench.analysis.campbell.damped_campbell_problem`): the eigenvalues
    of the state matrices at all spin rates in one stacked LAPACK call, the
    branches followed as `parameter_locus` follows them (its order at the
    first rate, the linear predictor, the least-distance matching, steps
    subdivided up to `refine` halvings where a branch would jump by more
    than a tenth of the spread), and the onset root-found on the same state
    matrices (`stability_onset`).

    Parameters
    ----------
    m, d, s : array_like, shape (n, n)
        Mass (symmetric positive definite), velocity ``g + c`` and
        displacement ``k + h`` matrices at zero spin rate; ``k``, the
        symmetric part of ``s(Omega)``, positive definite over the range
        (no rigid-body modes).
    spin_rates : array_like, shape (N,)
        Strictly monotonic [rad/s].
    d_per_rate, s_per_rate : array_like, shape (n, n), optional
        The parts per unit spin rate.
    name : str
        Label of the result.
    refine : int
        See `parameter_locus`.

    Returns
    -------
    LocusResult
        Branches ``(N, 2n)`` and the `onset`.
    """
    values = _grid(spin_rates, "spin_rates")
    refine = integer_in_range(refine, "refine", 0, MAX_REFINE)
    problem = damped_campbell_problem(m, d, s, d_per_rate=d_per_rate, s_per_rate=s_per_rate)
    return _damped_locus(problem, values, name, refine)


def _damped_locus(
    problem: DampedCampbellProblem, values: FloatArray, name: str, refine: int
) -> LocusResult:
    """`damped_campbell_locus` on a solved problem and a checked grid."""
    grid = problem.eigenvalues(values)
    first = grid[0][np.lexsort((grid[0].real, grid[0].imag))]
    spread = max(np.ptp(first.real) + np.ptp(first.imag), 1e-12)

    def eigenvalues(index: int, points: FloatArray) -> Iterable[_Values]:
        # the grid's own values are computed once, batched; a subdivision at once
        return grid[index : index + 1] if points.size == 1 else problem.eigenvalues(points)

    branches = _follow_branches(
        values, first, eigenvalues, _track, spread, refine, "spin_rate_locus"
    )
    onset = stability_onset(lambda rate: problem.eigenvalues([rate])[0], values, poles=grid)
    return LocusResult(
        parameter="spin rate [rad/s]",
        values=read_only(values),
        branches=read_only(np.array(branches)),
        name=name,
        onset=onset,
    )


def damped_spin_problem(
    systems: Sequence[GyroscopicSystem], rates: FloatArray
) -> DampedCampbellProblem | None:
    """The batched damped problem of plants affine in the spin rate, else None.

    Parameters
    ----------
    systems : sequence of GyroscopicSystem
        The plant at each rate.
    rates : ndarray, shape (N,)
        The spin rates [rad/s].

    Returns
    -------
    DampedCampbellProblem or None
        None where `affine_spin_matrices` is.
    """
    structure = affine_spin_matrices(systems, rates)
    if structure is None:
        return None
    m, d0, d1, s0, s1 = structure
    return damped_campbell_problem(m, d0, s0, d_per_rate=d1, s_per_rate=s1)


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
    `campbell_locus` is taken; for damped or circulatory plants affine in
    the spin rate (`affine_spin_matrices`) that of `damped_campbell_locus`;
    else `parameter_locus` of the state matrices.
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
        problem = damped_spin_problem(systems, values)
        if problem is not None:
            return _damped_locus(problem, values, "open loop", 8)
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


def _growths(poles: ComplexArray) -> FloatArray:
    """`_growth` of each row of `poles`, shape (N, k), at once."""
    if not poles.shape[1]:
        return np.full(poles.shape[0], -np.inf)
    real = poles.real
    # beyond the margin: the unstable poles (`unstable_poles`) off the axis
    beyond = real > MARGINAL_RTOL * np.abs(poles)
    return np.where(
        beyond.any(axis=1),
        np.where(beyond, real, -np.inf).max(axis=1),
        np.minimum(real.max(axis=1), 0.0),
    )


def stability_onset(
    poles_at: Callable[[float], ComplexArray],
    values: ArrayLike,
    rtol: float = 1e-12,
    *,
    poles: ArrayLike | None = None,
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
    poles : array_like of complex, shape (N, k), optional
        The poles at the grid values, computed already (a batched route):
        `poles_at` is then called between grid values only.

    Returns
    -------
    float or None
        The onset; the first grid value if the loop is unstable there; None
        if it is stable or marginal throughout.
    """
    grid = _grid(values, "values")
    if poles is None:
        growths: Iterable[float] = (
            _growth(np.asarray(poles_at(float(value)), dtype=complex)) for value in grid
        )
    else:
        rows = np.asarray(poles, dtype=complex)
        if rows.ndim != 2 or rows.shape[0] != grid.size:
            raise ArgumentError(
                f"poles must have one row per grid value ({grid.size}); got shape {rows.shape}"
            )
        growths = _growths(rows).tolist()
    previous = None
    for index, (value, growth) in enumerate(zip(grid, growths, strict=False)):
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
