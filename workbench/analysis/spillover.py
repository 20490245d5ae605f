r"""Spillover: designs on the lowest modes closed around the full plant.

Modal control exists to control a few modes of a large structure; the
designs here are made on the reduced model of the lowest r modes and
evaluated on the whole plant (`reduced_study`).
"""

from __future__ import annotations

from collections.abc import Callable

import control
import numpy as np
import pandas as pd

from ..designs import ObserverSpec
from ..laws import place, realize
from ..laws.gains import weight_matrix
from ..laws.modal import ModalLaw
from ..plant import Actuators, GyroscopicSystem, ModalBasis
from ..schema import ComparisonSettings
from ..types import ComplexArray, FloatArray, IntArray

__all__ = ["REDUCED_COLUMNS", "reduced_study", "reduced_tables", "spillover_by_mode"]

#: Columns of `reduced_study`'s table.
REDUCED_COLUMNS = [
    "design",
    "designed modes",
    "max Re, designed modes",
    "max Re, reduced design",
    "max Re, reduced design + reduced observer",
]


def _reduced_gains(
    modes: ModalBasis,
    actuators: Actuators,
    designed: int,
    spec: ComparisonSettings,
    proportional: ModalLaw | None,
) -> tuple[FloatArray, FloatArray, dict[str, FloatArray]]:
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


def reduced_study(
    modes: ModalBasis,
    actuators: Actuators,
    spec: ComparisonSettings,
    proportional: ModalLaw | None = None,
    observer: ObserverSpec | None = None,
) -> pd.DataFrame:
    """Designs on the lowest r modes closed around the full plant.

    Two ways of reading ``w_r``: the modal filter ``P_r^T M x`` (it sees no
    other mode, so the left-out modes' poles cannot move: control spillover
    alone does not destabilize) and a reduced observer of the velocity
    sensors, ``w_r_hat' = A_r w_r_hat + B_r F + L_r (y - C_y P_r w_r_hat)``,
    whose measurement contains every mode (observation spillover).

    Parameters
    ----------
    modes : ModalBasis
        The full plant's modal analysis.
    actuators : Actuators
        The actuators every design acts through.
    spec : ComparisonSettings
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
    return _study_table(_ReducedLoops(modes, actuators, spec, proportional, observer))


def reduced_tables(
    modes: ModalBasis,
    actuators: Actuators,
    spec: ComparisonSettings,
    proportional: ModalLaw | None = None,
    observer: ObserverSpec | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """`reduced_study` and `spillover_by_mode` from one design of the reduced loops.

    Parameters
    ----------
    modes, actuators, spec, proportional, observer
        As in `reduced_study`.

    Returns
    -------
    study : pandas.DataFrame
        The table of `reduced_study`.
    by_mode : pandas.DataFrame
        The table of `spillover_by_mode`.
    """
    loops = _ReducedLoops(modes, actuators, spec, proportional, observer)
    return _study_table(loops), _spillover_table(loops, modes)


def _study_table(loops: _ReducedLoops) -> pd.DataFrame:
    """The table of `reduced_study`."""
    rows = []
    for name, gain in loops.gains.items():
        row: dict[str, object] = {
            "design": name,
            "designed modes": loops.r,
            "max Re, designed modes": float(
                np.linalg.eigvals(loops.a_r - loops.b_r @ gain).real.max()
            ),
            "max Re, reduced design": float(np.linalg.eigvals(loops.filtered(gain)).real.max()),
            "max Re, reduced design + reduced observer": np.nan,
        }
        if loops.observer_gain is not None:
            row["max Re, reduced design + reduced observer"] = float(
                np.linalg.eigvals(loops.observed(gain)).real.max()
            )
        rows.append(row)
    return pd.DataFrame(rows)


class _ReducedLoops:
    """The designs of `reduced_study` and the loops they close around the plant."""

    r: int
    system: GyroscopicSystem
    observer_gain: FloatArray | None
    c_y: FloatArray  # set with an observer only

    def __init__(
        self,
        modes: ModalBasis,
        actuators: Actuators,
        spec: ComparisonSettings,
        proportional: ModalLaw | None,
        observer: ObserverSpec | None,
    ) -> None:
        assert spec.designed_modes is not None  # the callers study designed_modes only
        self.r, n = spec.designed_modes, modes.n
        self.a_r, self.b_r, self.gains = _reduced_gains(
            modes, actuators, self.r, spec, proportional
        )
        self.system = system = modes.system
        self.a, _ = system.state_matrices("Q")
        self.b = actuators.input_matrix(system)
        self.p_r = modes.P[:, : 2 * self.r]
        self.observer_gain = None
        if observer is not None:
            coordinates = system.coordinates
            assert coordinates is not None  # named by GyroscopicSystem on construction
            rows = [coordinates.index(name) for name in observer.sensors]
            self.c_y = np.eye(2 * n)[rows]
            poles = observer.poles[: 2 * self.r]
            self.observer_gain = place(self.a_r.T, (self.c_y @ self.p_r).T, poles).T

    def filtered(self, gain: FloatArray) -> FloatArray:
        """The loop through the modal filter ``P_r^T M x``."""
        return self.a - self.b @ gain @ self.p_r.T @ self.system.M

    def observed(self, gain: FloatArray) -> FloatArray:
        """The loop through the reduced observer (plant and observer states)."""
        assert self.observer_gain is not None  # called with an observer only
        lower = self.observer_gain @ self.c_y
        return np.block(
            [
                [self.a, -self.b @ gain],
                [lower, self.a_r - self.b_r @ gain - lower @ self.p_r],
            ]
        )


def _mode_of_each_pole(vectors: ComplexArray, modes: ModalBasis) -> IntArray:
    """The mode whose modal coordinates carry most of each closed-loop eigenvector
    (its plant part ``x``: the energy ``|w_r|^2`` of ``w = P^T M x`` by pair)."""
    system = modes.system
    content = np.abs(modes.P.T @ (system.M @ vectors[: 2 * system.n])) ** 2
    return np.argmax(content[0::2] + content[1::2], axis=0)


def spillover_by_mode(
    modes: ModalBasis,
    actuators: Actuators,
    spec: ComparisonSettings,
    proportional: ModalLaw | None = None,
    observer: ObserverSpec | None = None,
) -> pd.DataFrame:
    """Closed-loop real part of every mode under designs on the lowest r modes.

    The designs of `reduced_study` (r = ``spec.designed_modes``) closed
    around the whole plant, read through the reduced observer where the
    design has one (observation spillover), else through the modal filter;
    each closed-loop pole is given to the mode that carries most of its
    eigenvector. The designed modes' real parts show the control, the
    others' what spilled into them (0: untouched, > 0: destabilized).

    Parameters
    ----------
    modes, actuators, spec, proportional, observer
        As in `reduced_study`.

    Returns
    -------
    pandas.DataFrame
        One row per mode (index ``mode``): ``frequency [rad/s]``,
        ``designed`` (bool) and, per design, ``Re <design>`` [1/s], the
        largest real part among its poles.
    """
    return _spillover_table(_ReducedLoops(modes, actuators, spec, proportional, observer), modes)


def _spillover_table(loops: _ReducedLoops, modes: ModalBasis) -> pd.DataFrame:
    """The table of `spillover_by_mode`."""
    n = modes.n
    table = pd.DataFrame(
        {"frequency [rad/s]": modes.frequencies, "designed": np.arange(n) < loops.r},
        index=pd.RangeIndex(1, n + 1, name="mode"),
    )
    for name, gain in loops.gains.items():
        through: Callable[[FloatArray], FloatArray] = (
            loops.filtered if loops.observer_gain is None else loops.observed
        )
        values, vectors = np.linalg.eig(through(gain))
        owner = _mode_of_each_pole(vectors, modes)
        largest = np.full(n, -np.inf)
        np.maximum.at(largest, owner, values.real)
        table[f"Re {name}"] = np.where(np.isfinite(largest), largest, np.nan)
    return table
