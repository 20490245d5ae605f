r"""Spillover: designs on the lowest modes closed around the full plant.

Modal control exists to control a few modes of a large structure; the
designs here are made on the reduced model of the lowest r modes and
evaluated on the whole plant (`reduced_study`).
"""

import control
import numpy as np
import pandas as pd

from ..laws import place, realize
from ..laws.gains import weight_matrix

__all__ = ["REDUCED_COLUMNS", "reduced_study"]

#: Columns of `reduced_study`'s table.
REDUCED_COLUMNS = [
    "design",
    "designed modes",
    "max Re, designed modes",
    "max Re, reduced design",
    "max Re, reduced design + reduced observer",
]


def _reduced_gains(modes, actuators, designed, spec, proportional):
    """Gains ``F = -K_r w_r`` designed on the lowest `designed` modes only.

    The reduced model is ``w_r' = A_r w_r + B_{w,r} F``: the modal law
    realized by ``B_{w,r}^+``, LQR with the energy weight ``q I`` and pole
    placement at the modal law's poles of those modes (without a modal law:
    LQR alone).
    """
    a_r = modes.A[: 2 * designed, : 2 * designed]
    b_r = actuators.modal_influence(modes)[: 2 * designed]
    r_weight = weight_matrix(
        spec.control_weight, "control_weight", np.eye(actuators.p), semidefinite=False
    )
    lqr_gain, _, _ = control.lqr(a_r, b_r, spec.state_weight * np.eye(2 * designed), r_weight)
    gains = {"lqr": np.asarray(lqr_gain)}
    if proportional is not None:
        realized = realize(modes, actuators, proportional, designed_modes=designed)
        reduced = slice(0, 2 * designed)
        poles = proportional.poles(modes.frequencies)[reduced]
        gains = {
            "modal_proportional": -realized.allocation[:, reduced]
            @ realized.modal_gain[reduced, reduced],
            **gains,
            "pole_placement": place(a_r, b_r, poles),
        }
    return a_r, b_r, gains


def reduced_study(modes, actuators, spec, proportional=None, observer=None):
    """Designs on the lowest r modes closed around the full plant.

    Two ways of reading ``w_r``: the modal filter ``P_r^T M x`` (it sees no
    other mode, so the left-out modes' poles cannot move: control spillover
    alone does not destabilize) and a reduced observer of the velocity
    sensors, ``w_r_hat' = A_r w_r_hat + B_r F + L_r (y - C_y P_r w_r_hat)``,
    whose measurement contains every mode (observation spillover).

    Parameters
    ----------
    modes : ModalBasis
    actuators : Actuators
    spec : ComparisonSpec
        ``designed_modes`` (r), the LQR weights.
    proportional : ModalDamping, optional
        The modal law (its realization and its poles for the placement);
        without it only LQR is studied.
    observer : ObserverSpec, optional
        Sensors and poles (the first 2r) of the reduced observer.

    Returns
    -------
    pandas.DataFrame
        One row per design: the largest real part of the reduced model's
        own loop, through the modal filter, and through the reduced observer.
    """
    r, n = spec.designed_modes, modes.n
    a_r, b_r, gains = _reduced_gains(modes, actuators, r, spec, proportional)
    system = modes.system
    a, _ = system.state_matrices("Q")
    b = actuators.input_matrix(system)
    p_r = modes.P[:, : 2 * r]
    observer_gain = None
    if observer is not None:
        rows = [system.coordinates.index(name) for name in observer.sensors]
        c_y = np.eye(2 * n)[rows]
        poles = observer.poles[: 2 * r]
        observer_gain = place(a_r.T, (c_y @ p_r).T, poles).T
    rows = []
    for name, gain in gains.items():
        filtered = np.linalg.eigvals(a - b @ gain @ p_r.T @ system.M)
        row = {
            "design": name,
            "designed modes": r,
            "max Re, designed modes": float(np.linalg.eigvals(a_r - b_r @ gain).real.max()),
            "max Re, reduced design": float(filtered.real.max()),
            "max Re, reduced design + reduced observer": np.nan,
        }
        if observer_gain is not None:
            loop = np.block(
                [
                    [a, -b @ gain],
                    [observer_gain @ c_y, a_r - b_r @ gain - observer_gain @ c_y @ p_r],
                ]
            )
            row["max Re, reduced design + reduced observer"] = float(
                np.linalg.eigvals(loop).real.max()
            )
        rows.append(row)
    return pd.DataFrame(rows)
