"""Damping and stability over the spin rate: each mode's damped frequency,
damping ratio and logarithmic decrement, and the onset of instability.

The Campbell diagram (`campbell_locus`) shows the frequencies of an
undamped plant; a damped rotor also needs how each mode's damping changes
with the spin rate, and where the first one crosses into the right
half-plane (internal damping, cross-coupled bearings). `stability_map`
computes both at each spin rate, modes ordered by damped frequency
(rigid-body blocks left out): for plants affine in the spin rate with
`k` positive definite (`affine_spin_matrices`: a `SpinningMatrices`
plant), from the eigenvalues of the state matrices of all rates in one
stacked LAPACK call (`damped_campbell_problem`); else from the general
modal analysis at each rate.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..checks import instance_of, read_only
from ..display import fmt, one_line
from ..errors import ArgumentError
from ..plant import GyroscopicSystem, ModalBasis, modal_analysis
from ..types import ArrayLike, ComplexArray, FloatArray
from .locus import damped_spin_problem, least_distance_order, stability_onset

__all__ = ["StabilityMap", "stability_map"]


@dataclass(frozen=True, eq=False)
class StabilityMap:
    """Each mode's damping over the spin rate, and the onset of instability.

    Attributes
    ----------
    spin_rates : ndarray, shape (N,)
        [rad/s], ascending.
    frequencies : ndarray, shape (N, r)
        Damped frequency ``omega`` of each mode [rad/s]; column j is one mode
        followed over the spin rates (ascending in frequency at the first).
    damping_ratios : ndarray, shape (N, r)
        ``-sigma / |lambda|`` (negative: the mode grows).
    onset : float or None
        The lowest spin rate at which a mode turns unstable, root-found
        (`stability_onset`); None if none does in the range.
    """

    spin_rates: FloatArray
    frequencies: FloatArray
    damping_ratios: FloatArray
    onset: float | None

    @property
    def log_decrements(self) -> FloatArray:
        """``delta = 2 pi zeta / sqrt(1 - zeta^2)``, shape (N, r)."""
        zeta = self.damping_ratios
        with np.errstate(invalid="ignore", divide="ignore"):
            return 2.0 * np.pi * zeta / np.sqrt(1.0 - zeta**2)

    def to_pandas(self) -> pd.DataFrame:
        """Tidy: one row per spin rate and mode.

        Returns
        -------
        pandas.DataFrame
            Columns ``spin rate [rad/s]``, ``mode``, ``damped frequency
            [rad/s]``, ``damping ratio``, ``log decrement``.
        """
        count, modes = self.frequencies.shape
        return pd.DataFrame(
            {
                "spin rate [rad/s]": np.repeat(self.spin_rates, modes),
                "mode": np.tile(np.arange(1, modes + 1), count),
                "damped frequency [rad/s]": self.frequencies.ravel(),
                "damping ratio": self.damping_ratios.ravel(),
                "log decrement": self.log_decrements.ravel(),
            }
        )

    def __repr__(self) -> str:
        count, modes = self.frequencies.shape
        parts = [
            f"{modes} modes at {count} spin rates from {fmt(self.spin_rates[0])} to "
            f"{fmt(self.spin_rates[-1])} rad/s",
            f"least damping ratio {fmt(float(np.nanmin(self.damping_ratios)))}",
            "no mode turns unstable"
            if self.onset is None
            else f"unstable from {fmt(self.onset)} rad/s",
        ]
        return one_line("StabilityMap", parts)


def _oscillatory(basis: ModalBasis) -> ComplexArray:
    """The upper eigenvalue ``sigma + i omega`` of each oscillatory block, by frequency."""
    if basis.block_eigenvalues is None:  # conservative: +- i w_r
        return np.asarray(1j * basis.frequencies, dtype=complex)
    keep = basis.damped_frequencies > 0
    upper = basis.block_eigenvalues[keep, 0]
    return np.asarray(upper[np.argsort(upper.imag, kind="stable")], dtype=complex)


def _upper(values: ComplexArray) -> ComplexArray:
    """The upper eigenvalue ``sigma + i omega`` of each complex pair, by frequency
    (as `_oscillatory` takes them from a modal analysis: real ones left out)."""
    upper = values[values.imag > 0]
    return np.asarray(upper[np.argsort(upper.imag, kind="stable")], dtype=complex)


def _tracked(rows: list[ComplexArray], rates: FloatArray) -> ComplexArray:
    """The eigenvalues of each rate ordered as branches: matched to a linear
    prediction from the two rates before (so that modes of one damped frequency,
    forward and backward whirl, keep their identity where their damping differs)."""
    tracked = [rows[0]]
    for index in range(1, len(rows)):
        last = tracked[-1]
        predicted = last
        if index > 1:
            step = (rates[index] - rates[index - 1]) / (rates[index - 1] - rates[index - 2])
            predicted = last + (last - tracked[-2]) * step
        tracked.append(rows[index][least_distance_order(predicted, rows[index])])
    return np.array(tracked)


def _same_count(rows: list[ComplexArray]) -> None:
    """Refuse rows of different numbers of oscillatory modes."""
    sizes = {row.size for row in rows}
    if len(sizes) != 1:
        raise ArgumentError(
            f"the number of oscillatory modes changes over the spin rates ({sorted(sizes)}): "
            "a mode turns overdamped in the range; narrow it"
        )


def stability_map(
    system_at: Callable[[float], GyroscopicSystem], spin_rates: ArrayLike
) -> StabilityMap:
    """Damped frequencies, damping ratios and the onset over `spin_rates`.

    Parameters
    ----------
    system_at : callable
        ``spin_rate -> GyroscopicSystem`` (a design: ``design.system(spin_rate=...)``).
    spin_rates : array_like, shape (N,)
        Ascending spin rates [rad/s], at least two.

    Returns
    -------
    StabilityMap

    Raises
    ------
    ArgumentError
        If the rates are not ascending and finite, or the number of
        oscillatory modes changes over the range (a mode turning overdamped).
    """
    rates = np.asarray(spin_rates, dtype=float)
    if rates.ndim != 1 or rates.size < 2 or not np.all(np.isfinite(rates)):
        raise ArgumentError(
            f"spin_rates must be at least two finite rates; got shape {rates.shape}"
        )
    if np.any(np.diff(rates) <= 0):
        raise ArgumentError("spin_rates must be ascending")
    systems = [
        instance_of(system_at(float(rate)), f"system_at({rate:g})", GyroscopicSystem)
        for rate in rates
    ]
    problem = damped_spin_problem(systems, rates)
    if problem is not None:
        grid = problem.eigenvalues(rates)
        rows = [_upper(row) for row in grid]
        _same_count(rows)
        onset = stability_onset(lambda rate: problem.eigenvalues([rate])[0], rates, poles=grid)
    else:
        bases = {
            float(rate): modal_analysis(system) for rate, system in zip(rates, systems, strict=True)
        }

        def poles_at(rate: float) -> ComplexArray:
            basis = bases.get(float(rate))
            poles = (modal_analysis(system_at(rate)) if basis is None else basis).eigenvalues
            return poles[poles != 0]

        rows = [_oscillatory(bases[float(rate)]) for rate in rates]
        _same_count(rows)
        onset = stability_onset(poles_at, rates)
    branches = _tracked(rows, rates)
    return StabilityMap(
        spin_rates=read_only(rates.copy()),
        frequencies=read_only(branches.imag.copy()),
        damping_ratios=read_only(-branches.real / np.abs(branches) + 0.0),  # no negative zeros
        onset=onset,
    )
