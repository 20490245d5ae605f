"""Design cost: seconds to design the modal route and the coupled LQR.

Used by the report (small orders) and by benchmarks/design_cost.py (up to
n = 500, with `control.place` too).
"""

import time
from collections.abc import Callable, Iterable
from functools import partial

import control
import numpy as np
import pandas as pd

from ..laws import ModalDamping, design_observer
from ..plant import Actuators, GyroscopicSystem, ModalBasis, modal_analysis
from ..plant.synthetic import random_system

__all__ = ["design_cost_table", "median_time", "time_lqr", "time_modal_route"]


def time_modal_route(
    system: GyroscopicSystem, actuators: Actuators, rate: float = 0.4
) -> tuple[float, float, float, ModalBasis, ModalDamping]:
    """Seconds for the modal route, in two parts.

    Parameters
    ----------
    system : GyroscopicSystem
        The plant.
    actuators : Actuators
        Its actuators (for the allocation ``B_w^+``).
    rate : float
        The modal damping rate ``2 zeta w`` [1/s] of every mode.

    Returns
    -------
    gains_time : float
        `modal_analysis` + the per-mode gains (`ModalDamping`) + the
        least-squares allocation ``B_w^+``.
    observer_time : float
        The decoupled observer on every velocity (`design_observer`, its
        default placement at ``-1 +- i w_r``).
    observer_error : float
        Its largest pole error.
    modes, law
        The modal analysis and the law, for further use.
    """
    start = time.perf_counter()
    modes = modal_analysis(system)
    law = ModalDamping(np.asarray(rate))
    law.gain(modes.n)
    np.linalg.pinv(actuators.modal_influence(modes))
    middle = time.perf_counter()
    poles = [complex(-1.0, s * w) for w in modes.frequencies for s in (1, -1)]
    observer = design_observer(modes, system.coordinates, poles)
    end = time.perf_counter()
    return middle - start, end - middle, observer.max_pole_error, modes, law


def time_lqr(system: GyroscopicSystem, actuators: Actuators) -> float:
    """Seconds for `control.lqr` on the coupled plant (``Q = M``, ``R = I``).

    Parameters
    ----------
    system : GyroscopicSystem
        The plant.
    actuators : Actuators
        Its actuators (the input matrix).

    Returns
    -------
    float
        The seconds of one `control.lqr` call.
    """
    a, _ = system.state_matrices("Q")
    b = actuators.input_matrix(system)
    start = time.perf_counter()
    control.lqr(a, b, system.M, np.eye(actuators.p))
    return time.perf_counter() - start


def median_time(
    measure: Callable[[], tuple[float, ...]], minimum: float = 0.2, at_most: int = 50
) -> tuple[float, ...]:
    """Medians of repeated measurements, repeated until they add up to
    `minimum` seconds (at least three, at most `at_most`): robust against
    a machine's other load, unlike one short timing.

    `measure()` returns a tuple of seconds; so does this function.

    Parameters
    ----------
    measure : callable
        ``() -> tuple of float``: one measurement, in seconds.
    minimum : float
        The seconds the measurements add up to at least.
    at_most : int
        The most measurements taken.

    Returns
    -------
    tuple of float
        The median of each entry of `measure`'s tuples.
    """
    samples: list[tuple[float, ...]] = []
    while len(samples) < 3 or (np.sum(samples) < minimum and len(samples) < at_most):
        samples.append(measure())
    return tuple(float(value) for value in np.median(samples, axis=0))


def _modal_seconds(system: GyroscopicSystem, actuators: Actuators) -> tuple[float, float]:
    """The two timings of `time_modal_route`."""
    gains, observer, *_ = time_modal_route(system, actuators)
    return gains, observer


def _lqr_seconds(system: GyroscopicSystem, actuators: Actuators) -> tuple[float]:
    """`time_lqr` as a tuple, for `median_time`."""
    return (time_lqr(system, actuators),)


def design_cost_table(orders: Iterable[int] = (8, 50, 100), minimum: float = 0.2) -> pd.DataFrame:
    """Modal route against `control.lqr` on `random_system` plants, one
    actuator per coordinate: a `pandas.DataFrame`, one row per order.

    Each cell is the median of repeated runs adding up to `minimum` seconds
    (`median_time`); the figures depend on the machine that runs it and on
    its load.

    Parameters
    ----------
    orders : iterable of int
        The plants' numbers of coordinates n.
    minimum : float
        The seconds the repeated runs of each cell add up to (`median_time`).

    Returns
    -------
    pandas.DataFrame
        One row per order: n, the seconds of each route, and their ratio.
    """
    rows = []
    for n in orders:
        system = random_system(n)
        actuators = Actuators(tuple(f"u{i}" for i in range(n)), np.eye(n))
        gains, observer = median_time(partial(_modal_seconds, system, actuators), minimum)
        (lqr,) = median_time(partial(_lqr_seconds, system, actuators), minimum)
        rows.append(
            {
                "n": n,
                "modal analysis + gains [s]": gains,
                "modal observer [s]": observer,
                "control.lqr [s]": lqr,
                "lqr / modal gains": lqr / gains,
            }
        )
    return pd.DataFrame(rows)
