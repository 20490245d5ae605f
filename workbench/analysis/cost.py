"""Design cost: seconds to design the modal route and the coupled LQR.

Used by the report (small orders) and by benchmarks/design_cost.py (up to
n = 500, with `control.place` too).
"""

import time

import control
import numpy as np
import pandas as pd

from ..laws import ModalDamping, design_observer
from ..plant import Actuators, modal_analysis
from ..plant.synthetic import random_system

__all__ = ["design_cost_table", "median_time", "time_lqr", "time_modal_route"]


def time_modal_route(system, actuators, rate=0.4):
    """Seconds for the modal route, in two parts.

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
    law = ModalDamping(rate)
    law.gain(modes.n)
    np.linalg.pinv(actuators.modal_influence(modes))
    middle = time.perf_counter()
    poles = [complex(-1.0, s * w) for w in modes.frequencies for s in (1, -1)]
    observer = design_observer(modes, system.coordinates, poles)
    end = time.perf_counter()
    return middle - start, end - middle, observer.max_pole_error, modes, law


def time_lqr(system, actuators):
    """Seconds for `control.lqr` on the coupled plant (``Q = M``, ``R = I``)."""
    a, _ = system.state_matrices("Q")
    b = actuators.input_matrix(system)
    start = time.perf_counter()
    control.lqr(a, b, system.M, np.eye(actuators.p))
    return time.perf_counter() - start


def median_time(measure, minimum=0.2, at_most=50):
    """Medians of repeated measurements, repeated until they add up to
    `minimum` seconds (at least three, at most `at_most`): robust against
    a machine's other load, unlike one short timing.

    `measure()` returns a tuple of seconds; so does this function.
    """
    samples = []
    while len(samples) < 3 or (np.sum(samples) < minimum and len(samples) < at_most):
        samples.append(measure())
    return tuple(float(value) for value in np.median(samples, axis=0))


def design_cost_table(orders=(8, 50, 100), minimum=0.2):
    """Modal route against `control.lqr` on `random_system` plants, one
    actuator per coordinate: a `pandas.DataFrame`, one row per order.

    Each cell is the median of repeated runs adding up to `minimum` seconds
    (`median_time`); the figures are this machine's, under its load."""
    rows = []
    for n in orders:
        system = random_system(n)
        actuators = Actuators([f"u{i}" for i in range(n)], np.eye(n))
        gains, observer = median_time(
            lambda system=system, actuators=actuators: time_modal_route(system, actuators)[:2],
            minimum,
        )
        (lqr,) = median_time(
            lambda system=system, actuators=actuators: (time_lqr(system, actuators),), minimum
        )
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
