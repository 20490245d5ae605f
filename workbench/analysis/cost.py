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

__all__ = ["time_lqr", "time_modal_route", "design_cost_table"]


def time_modal_route(system, actuators, rate=0.4):
    """Seconds for the modal route, in two parts.

    Returns
    -------
    gains_time : float
        `modal_analysis` + the per-mode gains (`ModalDamping`) + the
        least-squares allocation ``B_w^+``.
    observer_time : float
        The decoupled observer on every velocity (`design_observer`,
        Sylvester placement at ``-1 +- i w_r``).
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
    observer = design_observer(modes, system.coordinates, poles, method="sylvester")
    end = time.perf_counter()
    return middle - start, end - middle, observer.max_pole_error, modes, law


def time_lqr(system, actuators):
    """Seconds for `control.lqr` on the coupled plant (``Q = M``, ``R = I``)."""
    a, _ = system.state_matrices("Q")
    b = actuators.input_matrix(system)
    start = time.perf_counter()
    control.lqr(a, b, system.M, np.eye(actuators.p))
    return time.perf_counter() - start


def design_cost_table(orders=(8, 50, 100)):
    """Modal route against `control.lqr` on `random_system` plants, one
    actuator per coordinate: a `pandas.DataFrame`, one row per order."""
    rows = []
    for n in orders:
        system = random_system(n)
        actuators = Actuators([f"u{i}" for i in range(n)], np.eye(n))
        gains, observer, _, _, _ = time_modal_route(system, actuators)
        lqr = time_lqr(system, actuators)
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
