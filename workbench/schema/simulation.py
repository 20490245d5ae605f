"""``[simulation]``, and the tables whose times it sets: ``[observer]`` and
``[comparison]``.

The simulation's time step divides its duration; a discrete observer's
sampling interval divides the duration too, and the comparison's relay
sample time divides the time step.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..display import listed, quoted, shortened
from ..errors import WorkbenchError
from ..io.reader import Reader
from ..laws.poles import check_poles
from ..loops import PLANTS
from ..plant import Actuators
from ..plant.modal import PHASE_CONVENTIONS
from .specs import ComparisonSpec, ObserverSpec, SimulationSpec, whole_steps
from .values import scalar_or_numbers

__all__ = ["read_comparison", "read_observer", "read_simulation"]


def _check_divides(reader: Reader, key: str, step: float, total_key: str, total: float) -> None:
    """Refuse a `step` (at `key`) that does not divide `total` (at `total_key`)."""
    if whole_steps(total, step) is None:
        raise reader.error(
            key,
            f"expected a whole fraction of {total_key} ({total:g} s), so "
            f"that the horizon is exactly {total:g} s; got {step:g} "
            f"({total:g} / {step:g} = {total / step:.6g})",
        )


def read_simulation(
    reader: Reader, table: object, n: int, full_n: int | None = None
) -> SimulationSpec:
    """``[simulation]``: the initial state, the horizon, the band and the loop's plant.

    Parameters
    ----------
    reader : Reader
        Names the file in errors.
    table : object
        The parsed ``[simulation]`` table.
    n : int
        The plant's order (the initial state has 2n numbers).
    full_n : int, optional
        A reduced design's full plant order: an initial state of 2 `full_n`
        numbers is a full state, reduced when the design is (`full_state`).

    Returns
    -------
    SimulationSpec
    """
    simulation = reader.table(
        table,
        "simulation",
        required=("initial_state", "duration", "time_step"),
        optional=("band", "phase", "plant"),
    )
    given = simulation["initial_state"]
    if full_n is not None and isinstance(given, list) and len(given) == 2 * full_n:
        full_state = True
        state = reader.numbers(given, "simulation.initial_state", length=2 * full_n)
    else:
        full_state = False
        if full_n is not None and not (isinstance(given, list) and len(given) == 2 * n):
            raise reader.error(
                "simulation.initial_state",
                f"expected {2 * n} (the reduced model) or {2 * full_n} (the full model) "
                "numbers; got "
                f"{len(given) if isinstance(given, list) else type(given).__name__}",
            )
        state = reader.numbers(given, "simulation.initial_state", length=2 * n)
    duration = reader.number(simulation["duration"], "simulation.duration", positive=True)
    step = reader.number(simulation["time_step"], "simulation.time_step", positive=True)
    _check_divides(reader, "simulation.time_step", step, "simulation.duration", duration)
    band = reader.number(simulation.get("band", 1e-3), "simulation.band", positive=True)
    phase = reader.string(simulation.get("phase", "realizable"), "simulation.phase")
    if phase not in PHASE_CONVENTIONS:
        raise reader.error(
            "simulation.phase",
            f"unknown phase convention {quoted(phase)} (known: {', '.join(PHASE_CONVENTIONS)})",
        )
    plant = reader.string(simulation.get("plant", "modal"), "simulation.plant")
    if plant not in PLANTS:
        raise reader.error(
            "simulation.plant", f"expected one of {', '.join(PLANTS)}; got {quoted(plant)}"
        )
    return SimulationSpec(
        initial_state=state,
        duration=duration,
        time_step=step,
        band=band,
        phase=phase,
        plant=plant,
        full_state=full_state,
    )


def read_observer(
    reader: Reader,
    table: object,
    coordinates: Sequence[str],
    simulation: SimulationSpec | None,
    allow_unstable: bool,
) -> ObserverSpec:
    """``[observer]``: the measured velocities and the observer's poles.

    Parameters
    ----------
    reader : Reader
        Names the file in errors.
    table : object
        The parsed ``[observer]`` table.
    coordinates : sequence of str
        The (reduced, if the design is) plant's coordinates: the sensors
        are among them, and there are twice as many poles.
    simulation : SimulationSpec or None
        The design's simulation: a sampling interval ``dt`` divides its
        duration.
    allow_unstable : bool
        Accept poles with a nonnegative real part (``allow_unstable``).

    Returns
    -------
    ObserverSpec
    """
    observer = reader.table(table, "observer", required=("sensors", "poles"), optional=("dt",))
    sensors = reader.strings(observer["sensors"], "observer.sensors")
    unknown = [name for name in sensors if name not in coordinates]
    if unknown or not sensors or len(set(sensors)) != len(sensors):
        raise reader.error(
            "observer.sensors",
            f"expected distinct coordinates among {listed(coordinates, 8)}; "
            f"got {listed(sensors, quote=True) or 'none'}",
        )
    if not isinstance(observer["poles"], list):
        raise reader.error("observer.poles", "expected an array of [re, im] pairs")
    poles: list[complex] = []
    for index, entry in enumerate(observer["poles"]):
        key = f"observer.poles[{index}]"
        real, imaginary = reader.numbers(entry, key, length=2)
        if real >= 0 and not allow_unstable:
            raise reader.error(
                key,
                f"expected a negative real part (a stable observer); got "
                f"[{real:g}, {imaginary:g}] (set allow_unstable = true at "
                "the top of the design file to study unstable designs)",
            )
        # [re, im] with im != 0 stands for the pair re +- i im
        poles += (
            [complex(real, abs(imaginary)), complex(real, -abs(imaginary))]
            if imaginary
            else [complex(real, 0.0)]
        )
    if len(poles) != 2 * len(coordinates):
        raise reader.error(
            "observer.poles",
            f"expected {2 * len(coordinates)} poles (a pair counts two); got {len(poles)}",
        )
    try:
        check_poles(poles, len(coordinates), len(sensors))
    except WorkbenchError as error:
        raise reader.error("observer.poles", f"{error} (observer.sensors)") from None
    dt = None
    if "dt" in observer:
        dt = reader.number(observer["dt"], "observer.dt", positive=True)
        if simulation is not None:
            _check_divides(reader, "observer.dt", dt, "simulation.duration", simulation.duration)
    return ObserverSpec(sensors=sensors, poles=np.array(poles), dt=dt)


def read_comparison(
    reader: Reader,
    table: object,
    n: int,
    actuators: Actuators | None,
    simulation: SimulationSpec | None,
) -> ComparisonSpec:
    """``[comparison]``: the settling band, the LQR weights, the spin-rate
    errors, the spillover study's modes and the relay sample time.

    Parameters
    ----------
    reader : Reader
        Names the file in errors.
    table : object
        The parsed ``[comparison]`` table.
    n : int
        Number of modes (``designed_modes`` is at most n).
    actuators : Actuators or None
        The design's actuators: a ``control_weight`` array has one entry
        per actuator.
    simulation : SimulationSpec or None
        The design's simulation: ``sample_time`` divides its time step.

    Returns
    -------
    ComparisonSpec
        The keys given; the defaults of `ComparisonSpec` for the others.
    """
    comparison = reader.table(
        table,
        "comparison",
        optional=(
            "band",
            "state_weight",
            "control_weight",
            "spin_rate_errors",
            "designed_modes",
            "sample_time",
            "design_undamped",
        ),
    )
    spec = ComparisonSpec()
    band = (
        reader.number(comparison["band"], "comparison.band", positive=True)
        if "band" in comparison
        else None
    )
    state_weight = reader.number(
        comparison.get("state_weight", spec.state_weight), "comparison.state_weight", positive=True
    )
    control_weight = scalar_or_numbers(
        reader, comparison.get("control_weight", 1.0), "comparison.control_weight"
    )
    if np.any(np.asarray(control_weight) <= 0):
        raise reader.error("comparison.control_weight", "expected positive values")
    if (
        isinstance(control_weight, np.ndarray)  # an array of numbers, not one number
        and actuators is not None
        and control_weight.size != actuators.p
    ):
        raise reader.error(
            "comparison.control_weight",
            f"expected one number or {actuators.p} (one per actuator); got {control_weight.size}",
        )
    errors = reader.numbers(
        comparison.get("spin_rate_errors", list(spec.spin_rate_errors)),
        "comparison.spin_rate_errors",
    )
    if np.any(errors <= -1):
        raise reader.error("comparison.spin_rate_errors", "expected relative errors above -1")
    designed = None
    if "designed_modes" in comparison:
        value = comparison["designed_modes"]
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= n:
            raise reader.error(
                "comparison.designed_modes",
                f"expected an integer in 1..{n}; got {shortened(repr(value), 40)}",
            )
        designed = value
    sample_time = None
    if "sample_time" in comparison:
        sample_time = reader.number(
            comparison["sample_time"], "comparison.sample_time", positive=True
        )
    if simulation is not None and sample_time is not None:
        ratio = simulation.time_step / sample_time
        if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise reader.error(
                "comparison.sample_time",
                f"expected a whole fraction of simulation.time_step "
                f"({simulation.time_step:g} s); got {sample_time:g}",
            )
    undamped = comparison.get("design_undamped", False)
    if not isinstance(undamped, bool):
        raise reader.error(
            "comparison.design_undamped",
            f"expected true or false; got {shortened(repr(undamped), 40)}",
        )
    return ComparisonSpec(
        band=band,
        state_weight=state_weight,
        control_weight=control_weight,
        spin_rate_errors=errors,
        designed_modes=designed,
        sample_time=sample_time,
        design_undamped=undamped,
    )
