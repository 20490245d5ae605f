r"""The decoupled Luenberger observer of Sec. IV, by pole placement.

The sensors measure the rates ``z' = C w'`` of Eq. (23) of chosen
generalized coordinates: ``z = S [0 | I] x = S [0 | I] P w`` with ``S``
selecting the sensed coordinates, so ``z'`` is their velocities
``q'_j`` (the paper senses all of them: ``C = [0 | I] P``). The observer
of Eq. (24),

.. math:: \hat w' = A_0 \hat w + B_0 z' + N_0 P^T (X + U), \qquad
          A_0 = (I - B_0 C) A = A - B_0 (C A), \quad N_0 = I - B_0 C,

(Eqs. 27a-b) has the estimation error ``e' = A_0 e`` (Eq. 28), so
``B_0`` is found by placing the eigenvalues of ``A - B_0 (C A)``: the dual
problem ``place(A^T, (C A)^T)``.
"""

from dataclasses import dataclass, field

import control
import numpy as np
import pandas as pd
import scipy.linalg
import scipy.optimize

from .._checks import read_only
from ..errors import DimensionError, WorkbenchError
from ..plant import ModalBasis

__all__ = ["ObserverDesign", "UnobservableError", "design_observer", "sensor_matrix"]

#: Frequencies closer than this (relative) are one eigenvalue for the
#: observability test.
_REPEATED_RTOL = 1e-9


class UnobservableError(WorkbenchError, ValueError):
    """Some modes cannot be seen by the chosen sensors."""


def sensor_matrix(modes, sensors):
    """``C = S [0 | I] P`` (Eq. 23) for the sensed coordinates.

    Parameters
    ----------
    modes : ModalBasis
    sensors : sequence of str
        Coordinate names whose velocities are measured.

    Returns
    -------
    ndarray, shape (m, 2n)
    """
    coordinates = modes.system.coordinates
    if isinstance(sensors, str):
        raise TypeError(f"sensors must be a sequence of coordinate names; got the string {sensors!r}")
    sensors = tuple(sensors)
    if not sensors:
        raise ValueError("sensors is empty; name at least one coordinate")
    unknown = [name for name in sensors if name not in coordinates]
    if unknown:
        raise ValueError(
            f"sensors name unknown coordinate(s) {', '.join(map(repr, unknown))} "
            f"(known: {', '.join(coordinates)})"
        )
    repeated = sorted({name for name in sensors if sensors.count(name) > 1})
    if repeated:
        raise ValueError(f"sensors must be unique; repeated: {', '.join(repeated)}")
    n = modes.n
    rows = [n + coordinates.index(name) for name in sensors]  # z = q_j, z' = q'_j
    return modes.P[rows]


def unobservable_modes(modes, c):
    """Groups of mode numbers (from 1) that the sensors ``C`` cannot see.

    PBH test at each ``i w`` (modes of equal frequency tested together):
    the pair eigenvectors ``e_2r + i e_2r+1`` of A must have linearly
    independent images under ``C A``, i.e. the columns
    ``C[:, 2r] + i C[:, 2r+1]`` of the group must have full rank.
    """
    frequencies = modes.frequencies
    groups, start = [], 0
    for r in range(1, modes.n + 1):
        if r == modes.n or frequencies[r] - frequencies[r - 1] > _REPEATED_RTOL * frequencies[r]:
            groups.append(list(range(start, r)))
            start = r
    blind = []
    for group in groups:
        columns = np.column_stack([c[:, 2 * r] + 1j * c[:, 2 * r + 1] for r in group])
        scale = max(np.abs(c).max(), np.finfo(float).tiny)
        singular = np.linalg.svd(columns, compute_uv=False)
        rank = int(np.sum(singular > 1e-10 * scale * np.sqrt(c.shape[0])))
        if rank < len(group):
            blind.append([r + 1 for r in group])
    return blind


def pole_table(requested, achieved):
    """Poles as a `pandas.DataFrame`: requested (if given) and achieved re/im
    columns, ``|error|``, natural frequency and damping ratio."""
    frame = pd.DataFrame({"achieved re": achieved.real, "achieved im": achieved.imag},
                         index=pd.RangeIndex(1, achieved.size + 1, name="pole"))
    if requested is not None:
        frame.insert(0, "requested im", requested.imag)
        frame.insert(0, "requested re", requested.real)
        frame["|error|"] = np.abs(achieved - requested)
    magnitude = np.abs(achieved)
    frame["natural frequency [rad/s]"] = magnitude
    frame["damping ratio"] = -achieved.real / np.where(magnitude > 0, magnitude, 1.0)
    return frame


def _listed_modes(modes, groups):
    """``"mode 2 (3.31 rad/s); mode 5 (...), mode 6 (...)"`` for PBH groups."""
    return "; ".join(
        ", ".join(f"mode {r} ({modes.frequencies[r - 1]:.6g} rad/s)" for r in group)
        for group in groups
    )


def _check_observable(modes, c, sensors):
    blind = unobservable_modes(modes, c)
    if blind:
        raise UnobservableError(
            f"the sensors {', '.join(sensors)} leave unobservable: {_listed_modes(modes, blind)}"
        )


def _check_poles(poles, n, sensors, what="sensor"):
    poles = np.atleast_1d(np.asarray(poles, dtype=complex))
    if poles.ndim != 1 or poles.size != 2 * n:
        raise DimensionError(f"poles has {poles.size} entries; expected 2n = {2 * n}")
    if not np.all(np.isfinite(poles)):
        raise ValueError("poles must be finite")
    complex_poles = poles[poles.imag != 0]
    upper = np.sort_complex(complex_poles[complex_poles.imag > 0])
    lower = np.sort_complex(np.conj(complex_poles[complex_poles.imag < 0]))
    if upper.size != lower.size or not np.allclose(upper, lower, rtol=1e-12, atol=0):
        raise ValueError("poles must come in complex-conjugate pairs (a real system)")
    values, counts = np.unique(np.round(poles, 12), return_counts=True)
    if counts.max() > sensors:
        pole = values[np.argmax(counts)]
        shown = f"{pole.real:.6g}" if pole.imag == 0 else f"{pole:.6g}"
        raise ValueError(
            f"pole {shown} is requested {counts.max()} times; {sensors} {what}(s) allow a "
            f"multiplicity of at most {sensors}"
        )
    return poles


def _sylvester_gain(a, r, poles):
    """``K`` with ``eig(A - K R) = poles`` through a Sylvester equation.

    With ``F`` real block diagonal carrying the poles and a fixed (seeded)
    ``G``, ``X`` solves ``A^T X - X F = R^T G`` and ``K = (G X^{-1})^T``:
    then ``(A^T - R^T K^T) X = X F``. O(n^3), where `control.place` (the
    YT method) grows far faster with the order.
    """
    size = a.shape[0]
    blocks, index = np.zeros((size, size)), 0
    for pole in poles[poles.imag > 0]:
        blocks[index : index + 2, index : index + 2] = [[pole.real, pole.imag],
                                                      [-pole.imag, pole.real]]
        index += 2
    for pole in poles[poles.imag == 0]:
        blocks[index, index] = pole.real
        index += 1
    g = np.random.default_rng(0).standard_normal((r.shape[0], size))
    x = scipy.linalg.solve_sylvester(a.T, -blocks, r.T @ g)
    return np.linalg.solve(x.T, g.T)


def _matched(requested, achieved):
    """`achieved` reordered to pair with `requested` (least total distance)."""
    cost = np.abs(requested[:, None] - achieved[None, :])
    _, columns = scipy.optimize.linear_sum_assignment(cost)
    return achieved[columns]


@dataclass(frozen=True, eq=False)
class ObserverDesign:
    """A decoupled observer designed by `design_observer`.

    Attributes
    ----------
    modes : ModalBasis
    sensors : tuple of str
        The coordinates whose velocities are measured.
    C : ndarray, shape (m, 2n)
        Eq. (23).
    B0 : ndarray, shape (2n, m)
        Observer gain.
    A0, N0 : ndarray, shape (2n, 2n)
        Eqs. (27a)-(27b).
    requested, achieved : ndarray, shape (2n,)
        Requested eigenvalues of ``A0`` and those of the computed ``A0``,
        paired.
    """

    modes: ModalBasis = field(repr=False)
    sensors: tuple
    C: np.ndarray = field(repr=False)
    B0: np.ndarray = field(repr=False)
    A0: np.ndarray = field(repr=False)
    N0: np.ndarray = field(repr=False)
    requested: np.ndarray = field(repr=False)
    achieved: np.ndarray = field(repr=False)

    @property
    def rate_names(self):
        """Names of the measured rates, ``zdot_<q>``."""
        return tuple(f"zdot_{name}" for name in self.sensors)

    @property
    def max_pole_error(self):
        """``max |achieved - requested|``."""
        return float(np.abs(self.achieved - self.requested).max())

    def pole_table(self):
        """Requested and achieved poles, error, natural frequency, damping.

        Real and imaginary parts in columns of their own, so that the table
        renders as Markdown (``.to_markdown()``), HTML or CSV unchanged.
        """
        return pole_table(self.requested, self.achieved)

    def to_statespace(self, dt=None, name="observer"):
        """The observer of Eq. (24) as a `control.StateSpace`.

        Inputs: the measured rates ``z' = C w'`` (Eq. 23), named
        ``zdot_<q>``, then the modal forces ``Y1, Z1, ...`` (``P^T U``);
        states ``xi<r>_hat, eta<r>_hat``; outputs ``w_hat`` and
        ``x_hat = P w_hat`` (Eq. 38, ``<state>_hat``).

        Parameters
        ----------
        dt : float, optional
            None for the continuous observer; a sampling interval [s] for
            its exact zero-order-hold discretization (inputs held over each
            interval), the paper's discrete-time solution of Eq. (36).
        """
        modes = self.modes
        n = modes.n
        b = np.hstack([self.B0, self.N0])
        c = np.vstack([np.eye(2 * n), modes.P])
        inputs = list(self.rate_names) + [
            f"{kind}{r}" for r in range(1, n + 1) for kind in ("Y", "Z")
        ]
        states = [f"{s}_hat" for s in modes.state_names]
        outputs = states + [f"{s}_hat" for s in modes.system.state_names]
        system = control.ss(self.A0, b, c, np.zeros((c.shape[0], b.shape[1])),
                            inputs=inputs, outputs=outputs, states=states, name=name)
        if dt is None:
            return system
        if not np.isfinite(dt) or dt <= 0:
            raise ValueError(f"dt must be a positive sampling interval [s]; got {dt!r}")
        return control.c2d(system, dt, method="zoh", name=name, inputs=inputs,
                           outputs=outputs, states=states)


PLACEMENT_METHODS = ("place", "sylvester")


def design_observer(modes, sensors, poles, *, method="place"):
    """Place the eigenvalues of ``A0 = (I - B0 C) A``, Eqs. (24)-(28).

    Parameters
    ----------
    modes : ModalBasis
    sensors : sequence of str
        Coordinates whose velocities are measured (Eq. 23).
    poles : array_like of complex, shape (2n,)
        Requested observer eigenvalues, in conjugate pairs.
    method : {'place', 'sylvester'}
        ``'place'``: `control.place` on ``(A^T, (C A)^T)`` (the YT method,
        robust but slow beyond a few dozen modes: 150 s for 50 modes on
        our machine); ``'sylvester'``: a Sylvester-equation placement,
        O(n^3) (0.2 s for 200 modes), whose accuracy follows the condition
        of its eigenvector matrix (check ``max_pole_error``).

    Returns
    -------
    ObserverDesign

    Raises
    ------
    UnobservableError
        If the sensors leave modes unobservable (they are named).
    ValueError, DimensionError
        Poles not in conjugate pairs, repeated more often than the number
        of sensors, or not 2n of them; unknown sensors.

    Examples
    --------
    >>> from workbench import DualSpinSpacecraft, design_observer, modal_analysis
    >>> modes = modal_analysis(DualSpinSpacecraft.paper_1979().system())
    >>> sensors = modes.system.coordinates
    >>> poles = [complex(-1.0, s * w) for w in modes.frequencies for s in (1, -1)]
    >>> observer = design_observer(modes, sensors, poles)
    >>> observer.max_pole_error < 1e-8
    True
    """
    if not isinstance(modes, ModalBasis):
        raise TypeError(f"modes must be a ModalBasis; got {type(modes).__name__}")
    c = sensor_matrix(modes, sensors)
    n, m = modes.n, c.shape[0]
    requested = _check_poles(poles, n, m)
    _check_observable(modes, c, sensors)
    if method not in PLACEMENT_METHODS:
        raise ValueError(f"method must be one of {', '.join(map(repr, PLACEMENT_METHODS))}; "
                         f"got {method!r}")
    a = modes.A
    if method == "place":
        b0 = np.asarray(control.place(a.T, (c @ a).T, requested)).T
    else:
        b0 = _sylvester_gain(a, c @ a, requested)
    n0 = np.eye(2 * n) - b0 @ c
    a0 = n0 @ a
    achieved = _matched(requested, np.linalg.eigvals(a0))
    return ObserverDesign(
        modes=modes,
        sensors=tuple(sensors),
        C=read_only(c),
        B0=read_only(b0),
        A0=read_only(a0),
        N0=read_only(n0),
        requested=read_only(requested),
        achieved=read_only(achieved),
    )
