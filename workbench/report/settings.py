"""What the report shows: the design's ``[report]`` table, its gaps filled
from the plant and the comparison.

Defaults (docs/designs.md, ``[report]``):

- time responses: the velocity of the dominant coordinate of each of the two
  slowest-settling modes, and the force of up to three actuators (those
  closest to their limits, or with the largest forces);
- phase planes: the two slowest-settling modes under the relay law (or the
  first design);
- frequency responses: from each of those actuators to its most responsive
  coordinate (the largest ``|modal shape| |modal influence|`` over the modes);
- loci: the modal damping rate ``2 zeta w`` from 0 to five times the
  design's largest rate (without a damping law: twice the lowest
  frequency); spin rates from 0.5 to 1.5 times nominal, the Campbell
  diagram from 0.25 to 2;
- timings: off.
"""

from dataclasses import dataclass
from typing import cast

import numpy as np

from ..analysis.comparison import Comparison
from ..designs import Design
from ..laws import Trajectory
from ..plant import Actuators, ModalBasis

__all__ = ["ReportSettings", "report_settings"]

#: How many modes and actuators the defaults pick.
DEFAULT_MODES = 2
DEFAULT_ACTUATORS = 3


@dataclass(frozen=True)
class ReportSettings:
    """The report's choices, resolved (`report_settings`).

    Attributes
    ----------
    signals : tuple of str
        Time responses (state or actuator names).
    phase_plane_modes : tuple of int
    frequency_pairs : tuple of (str, str)
        ``(input, output)``.
    damping_rates, spin_rate_factors, campbell_factors : (float, float)
    timings : bool
    """

    signals: tuple[str, ...]
    phase_plane_modes: tuple[int, ...]
    frequency_pairs: tuple[tuple[str, str], ...]
    damping_rates: tuple[float, float]
    spin_rate_factors: tuple[float, float] = (0.5, 1.5)
    campbell_factors: tuple[float, float] = (0.25, 2.0)
    timings: bool = False


def _slowest_modes(trajectory: Trajectory, count: int) -> tuple[int, ...]:
    """Mode numbers (from 1), slowest to settle first (not settled first of all)."""
    settling = np.where(np.isnan(trajectory.metrics.settling), np.inf, trajectory.metrics.settling)
    order = sorted(range(settling.size), key=lambda r: (-settling[r], r))
    return tuple(r + 1 for r in order[:count])


def _reference(comparison: Comparison, relay: bool = False) -> Trajectory:
    """The trajectory the defaults are read from: the first relay design
    (`relay`) or the first linear modal design, else the first design."""
    for name, item in comparison.designs.items():
        if item.kind == "modal" and item.is_linear != relay and not item.uses_observer:
            return comparison.responses[name]
    return next(iter(comparison.responses.values()))


def _busiest_actuators(comparison: Comparison, actuators: Actuators) -> tuple[str, ...]:
    """Up to `DEFAULT_ACTUATORS` actuator names: closest to their limits over
    every design (or with the largest forces, where none has a limit)."""
    peaks = np.max(
        [trajectory.metrics.peak_force for trajectory in comparison.responses.values()], axis=0
    )
    limits = actuators.limits
    limited = np.isfinite(limits)
    score = peaks / np.where(limited, limits, 1.0) if limited.any() else peaks
    order = np.argsort(-score, kind="stable")[:DEFAULT_ACTUATORS]
    return tuple(actuators.names[j] for j in sorted(order))


def most_responsive(modes: ModalBasis, actuators: Actuators, name: str) -> str:
    """The coordinate whose displacement responds most to actuator `name`:
    the largest ``max_r |phi_q,r| |b_r|`` (modal shape of the displacement
    times the actuator's modal influence, pair r).

    Parameters
    ----------
    modes : ModalBasis
        The plant's modal basis.
    actuators : Actuators
        The plant's actuators.
    name : str
        One of `actuators`.

    Returns
    -------
    str
        The coordinate's name.
    """
    n = modes.n
    influence = actuators.modal_influence(modes)[:, actuators.names.index(name)]
    reach = np.hypot(influence[0::2], influence[1::2])  # per pair
    shapes = np.hypot(modes.P[n:, 0::2], modes.P[n:, 1::2])  # coordinate x pair
    coordinates = modes.system.coordinates
    return coordinates[int(np.argmax((shapes * reach).max(axis=1)))]


def report_settings(
    design: Design,
    modes: ModalBasis,
    comparison: Comparison | None = None,
    *,
    timings: bool | None = None,
) -> ReportSettings:
    """The report's `ReportSettings`: ``design.report`` with its defaults.

    Parameters
    ----------
    design : Design
    modes : ModalBasis
    comparison : Comparison or None
        The runs the defaults for signals and phase planes are read from
        (None: the design has no comparison; those sections are empty).
    timings : bool, optional
        Overrides ``[report] timings`` (the command's ``--timings``).

    Returns
    -------
    ReportSettings
    """
    spec = design.report
    signals: tuple[str, ...] = ()
    phase_modes: tuple[int, ...] = ()
    pairs: tuple[tuple[str, str], ...] = ()
    busiest: tuple[str, ...] = ()
    if comparison is not None and comparison.designs:
        reference = _reference(comparison)
        dominant = modes.to_pandas()["dominant coordinate"]
        actuators = cast(Actuators, design.actuators)  # a comparison needs them
        busiest = _busiest_actuators(comparison, actuators)
        velocities = dict.fromkeys(
            f"{dominant.loc[r]}_dot" for r in _slowest_modes(reference, DEFAULT_MODES)
        )
        signals = (*velocities, *busiest)
        phase_modes = _slowest_modes(_reference(comparison, relay=True), DEFAULT_MODES)
    if design.actuators is not None:
        chosen = busiest or design.actuators.names[:DEFAULT_ACTUATORS]
        pairs = tuple((name, most_responsive(modes, design.actuators, name)) for name in chosen)
    rates = [
        float(np.max(law.values["rates"]))
        for law in design.laws.values()
        if law.kind == "modal_damping"
    ]
    damping = (
        (0.0, 5.0 * max(rates))
        if rates and max(rates) > 0
        else (0.0, 2.0 * float(np.min(modes.frequencies[modes.frequencies > 0], initial=np.inf)))
    )
    return ReportSettings(
        signals=spec.signals if spec.signals is not None else signals,
        phase_plane_modes=spec.phase_plane_modes
        if spec.phase_plane_modes is not None
        else phase_modes,
        frequency_pairs=spec.frequency_pairs if spec.frequency_pairs is not None else pairs,
        damping_rates=spec.damping_rates or damping,
        spin_rate_factors=spec.spin_rate_factors or (0.5, 1.5),
        timings=spec.timings if timings is None else bool(timings),
    )
