"""Fit scalar model parameters to reported natural frequencies."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

import numpy as np

from ..checks import as_vector, check_names, described, integer_in_range, read_only, real_number
from ..display import listed, quoted
from ..errors import ArgumentError, ArgumentTypeError, CalibrationError
from ..types import ArrayLike, FloatArray
from .gyroscopic import GyroscopicSystem
from .modal import modal_analysis

if TYPE_CHECKING:  # pandas is imported where a table is made
    import pandas as pd

__all__ = ["CalibrationResult", "calibrate"]

#: A fit whose scaled Jacobian has a condition number above this does not
#: determine its parameters separately.
IDENTIFIABILITY_LIMIT = 1e8


class _Model(Protocol):
    """What `calibrate` fits: a frozen parameter set (`DualSpinSpacecraft`)."""

    def replace(self, **changes: float) -> _Model:
        """A copy with some parameters changed."""
        ...

    def system(self) -> GyroscopicSystem:
        """The plant at these parameters."""
        ...


@dataclass(frozen=True, eq=False)
class CalibrationResult:
    """Outcome of `calibrate`.

    Attributes
    ----------
    parameters : dict
        Fitted value of each parameter, by name.
    model : object
        The model with the fitted parameters.
    targets, frequencies : ndarray
        Reported frequencies and the fitted model's lowest ones [rad/s].
    residuals : ndarray
        Relative residuals ``(frequencies - targets) / targets``.
    jacobian_condition : float
        Condition number of the Jacobian of the residuals with respect to
        relative parameter changes, at the fit.
    evaluations : int
        Number of model evaluations (modal analyses).
    """

    parameters: dict[str, float]
    model: _Model = field(repr=False)
    targets: FloatArray = field(repr=False)
    frequencies: FloatArray = field(repr=False)
    residuals: FloatArray = field(repr=False)
    jacobian_condition: float
    evaluations: int

    @property
    def max_relative_residual(self) -> float:
        """Largest ``|residual|``."""
        return float(np.max(np.abs(self.residuals)))

    def to_pandas(self) -> pd.DataFrame:
        """Table of targets, fitted frequencies and relative residuals.

        Returns
        -------
        pandas.DataFrame
            One row per target (index ``mode``, from 1).
        """
        import pandas as pd

        return pd.DataFrame(
            {
                "target [rad/s]": self.targets,
                "model [rad/s]": self.frequencies,
                "relative residual": self.residuals,
            },
            index=pd.RangeIndex(1, self.targets.size + 1, name="mode"),
        )

    def __repr__(self) -> str:
        values = ", ".join(f"{k}={v:.10g}" for k, v in self.parameters.items())
        return (
            f"CalibrationResult({values}, max_relative_residual="
            f"{self.max_relative_residual:.2e}, evaluations={self.evaluations})"
        )


#: Most grid points per parameter of `calibrate`'s coarse search.
MAX_GRID = 1000


def _starting_points(
    initial: FloatArray,
    bounds: Mapping[str, tuple[float, float]],
    names: Sequence[str],
    grid: int,
) -> Iterator[FloatArray]:
    """The current values, then a grid inside the bounds (if all are set)."""
    yield initial
    if grid < 2 or not all(name in bounds for name in names):
        return
    axes = [np.linspace(*bounds[name], grid + 2)[1:-1] for name in names]
    yield from (np.array(point) for point in itertools.product(*axes))


def calibrate(
    model: _Model,
    targets: ArrayLike,
    parameters: str | Sequence[str],
    *,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    grid: int = 24,
) -> CalibrationResult:
    """Fit scalar parameters of `model` to reported natural frequencies.

    Minimizes the relative residuals ``(w_r(p) - target_r) / target_r``
    of the lowest ``len(targets)`` natural frequencies by
    `scipy.optimize.least_squares`, each evaluation a `modal_analysis` of
    ``model.replace(**p).system()``. With bounds on every parameter the
    fit starts from the best point of a coarse grid as well as from the
    model's current values, so that it does not lock onto a wrong mode
    ordering.

    Parameters
    ----------
    model : object
        A frozen parameter set with ``replace(**changes)`` and
        ``system() -> GyroscopicSystem`` (e.g. `DualSpinSpacecraft`).
    targets : array_like
        Reported natural frequencies [rad/s], ascending, matched to the
        model's lowest ones.
    parameters : str or sequence of str
        Names of scalar attributes of `model` to fit.
    bounds : dict, optional
        ``{name: (low, high)}``.
    grid : int
        Grid points per parameter for the coarse search (bounded fits).

    Returns
    -------
    CalibrationResult

    Raises
    ------
    CalibrationError
        If there are more parameters than targets, the targets do not
        determine the parameters separately (rank-deficient Jacobian), or
        the fit fails.

    Examples
    --------
    >>> from workbench import DualSpinSpacecraft, calibrate, modal_analysis
    >>> truth = DualSpinSpacecraft.paper_1979()
    >>> reported = modal_analysis(truth.system()).frequencies[:3]
    >>> fit = calibrate(truth.replace(spin_rate=3.0), reported, "spin_rate",
    ...                 bounds={"spin_rate": (1.0, 12.0)})
    >>> abs(fit.parameters["spin_rate"] / truth.spin_rate - 1) < 1e-9
    True
    """
    names, targets, initial, bounds = _checked_fit(model, targets, parameters, bounds)
    grid = integer_in_range(grid, "grid", 0, MAX_GRID)
    evaluations = _Evaluations(model, names, targets)
    fitted, condition = _fit(evaluations.residuals, initial, bounds, names, grid)
    fitted_model = model.replace(**dict(zip(names, map(float, fitted), strict=False)))
    computed = evaluations.frequencies(fitted)
    return CalibrationResult(
        parameters=dict(zip(names, map(float, fitted), strict=False)),
        model=fitted_model,
        targets=read_only(targets),
        frequencies=read_only(computed),
        residuals=read_only(computed / targets - 1.0),
        jacobian_condition=condition,
        evaluations=evaluations.count,
    )


def _checked_bounds(bounds: object) -> dict[str, tuple[float, float]]:
    """`calibrate`'s bounds checked: ``{name: (low, high)}`` of real numbers."""
    if bounds is None:
        return {}
    if not isinstance(bounds, Mapping):
        raise ArgumentTypeError(
            f"bounds must be a dict of parameter name -> (low, high); got {described(bounds)}"
        )
    checked = {}
    for name, pair in bounds.items():
        key = f"bounds[{quoted(name)}]"
        if isinstance(pair, (str, bytes)) or not isinstance(pair, Sequence) or len(pair) != 2:
            raise ArgumentTypeError(f"{key} must be a pair (low, high); got {described(pair)}")
        checked[name] = (real_number(pair[0], f"{key}[0]"), real_number(pair[1], f"{key}[1]"))
    return checked


def _checked_fit(
    model: _Model,
    targets: ArrayLike,
    parameters: str | Sequence[str],
    bounds: Mapping[str, tuple[float, float]] | None,
) -> tuple[tuple[str, ...], FloatArray, FloatArray, dict[str, tuple[float, float]]]:
    """`calibrate`'s arguments checked: the parameter names, the targets, the
    model's current values of the parameters and the bounds."""
    names = (
        (parameters,)
        if isinstance(parameters, str)
        else check_names(parameters, "parameters", "parameter names")
    )
    if not names:
        raise CalibrationError("parameters is empty; name at least one parameter to fit")
    targets = as_vector(targets, "targets")
    if np.any(targets <= 0) or np.any(np.diff(targets) < 0):
        raise ArgumentError("targets must be positive and ascending [rad/s]")
    if len(names) > targets.size:
        raise CalibrationError(
            f"{len(names)} parameters ({listed(names)}) cannot be fitted to "
            f"{targets.size} target frequencies: the fit is ill-posed"
        )
    current: list[float] = []
    for name in names:
        value = getattr(model, name, None)
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            raise ArgumentTypeError(
                f"parameter {quoted(name)} is not a scalar attribute of the model"
            )
        current.append(float(value))
    initial = np.array(current)
    checked = _checked_bounds(bounds)
    unknown = sorted(set(checked) - set(names))
    if unknown:
        raise ArgumentError(f"bounds name parameters not being fitted: {listed(unknown)}")
    for name, (low, high) in checked.items():
        if not low < high:
            raise ArgumentError(
                f"bounds for {quoted(name)} must have low < high; got ({low}, {high})"
            )
    return names, targets, initial, checked


class _Evaluations:
    """The model's lowest frequencies at parameter values, and how many were computed."""

    def __init__(self, model: _Model, names: tuple[str, ...], targets: FloatArray) -> None:
        self.model, self.names, self.targets = model, names, targets
        self.count = 0

    def frequencies(self, values: FloatArray) -> FloatArray:
        """The lowest ``len(targets)`` frequencies of the model at `values`."""
        self.count += 1
        candidate = self.model.replace(**dict(zip(self.names, map(float, values), strict=False)))
        computed = modal_analysis(candidate.system()).frequencies
        if computed.size < self.targets.size:
            raise CalibrationError(
                f"{self.targets.size} targets but the model has {computed.size} frequencies"
            )
        return computed[: self.targets.size]

    def residuals(self, values: FloatArray) -> FloatArray:
        """The relative residuals at `values` (1e3 where the model refuses them)."""
        try:
            return self.frequencies(values) / self.targets - 1.0
        except CalibrationError:
            raise
        except ValueError:  # parameters outside the model's valid range
            return np.full(self.targets.size, 1e3)


def _fit(
    residuals: Callable[[FloatArray], FloatArray],
    initial: FloatArray,
    bounds: Mapping[str, tuple[float, float]],
    names: tuple[str, ...],
    grid: int,
) -> tuple[FloatArray, float]:
    """The least-squares fit from the best starting point: the fitted values
    and the condition number of the scaled Jacobian there."""
    lower = np.array([bounds.get(n, (-np.inf, np.inf))[0] for n in names])
    upper = np.array([bounds.get(n, (-np.inf, np.inf))[1] for n in names])
    starts = list(_starting_points(initial, bounds, names, grid))
    starts = [s for s in starts if np.all(s >= lower) and np.all(s <= upper)]
    if not starts:
        raise ArgumentError("the model's current parameter values lie outside the bounds")
    best_start = min(starts, key=lambda s: float(np.sum(residuals(s) ** 2)))
    scale = np.where(best_start != 0, np.abs(best_start), 1.0)
    import scipy.optimize  # here: reading a design file need not import it

    solution = scipy.optimize.least_squares(
        residuals,
        best_start,
        bounds=(lower, upper),
        x_scale=scale,
        xtol=1e-14,
        ftol=1e-14,
        gtol=1e-14,
    )
    if not solution.success:
        raise CalibrationError(f"the fit did not converge: {solution.message}")
    fitted = solution.x
    singular = np.linalg.svd(solution.jac * scale, compute_uv=False)
    condition = math.inf if singular[-1] == 0 else float(singular[0] / singular[-1])
    if condition > IDENTIFIABILITY_LIMIT:
        raise CalibrationError(
            f"the targets do not determine {listed(names)} separately: the "
            f"Jacobian of the residuals is rank deficient (condition {condition:.1e})"
        )
    return fitted, condition
