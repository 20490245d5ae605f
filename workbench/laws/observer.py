r"""The decoupled Luenberger observer of Sec. IV, by pole placement.

The sensors measure the rates ``z' = C w'`` of Eq. (23) of chosen
generalized coordinates: ``z = S [0 | I] x = S [0 | I] P w`` with ``S``
selecting the sensed coordinates, so ``z'`` is their velocities
``q'_j`` (the paper senses all of them: ``C = [0 | I] P``). The observer
of Eq. (24),

.. math:: \hat w' = A_0 \hat w + B_0 z' + N_0 P^T (X + U), \qquad
          A_0 = (I - B_0 C) A = A - B_0 (C A), \quad N_0 = I - B_0 C,

(Eqs. 27a-b) has the estimation error ``e' = A_0 e`` (Eq. 28), so
``B_0`` is found by placing the eigenvalues of ``A - B_0 (C A)``: on the
block-diagonal modal ``A`` itself, each requested pair assigned to a mode
(`gains.modal_gain`, O(n^3)), or by `control.place` on the dual pair
``(A^T, (C A)^T)`` (YT, robust eigenvectors but slow beyond a few dozen
modes), or by a Sylvester placement with a random free parameter; by
default YT up to `AUTO_PLACE_MODES` modes, the modal placement beyond
(``method``). The achieved poles are always checked on the computed
``A0``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import control
import numpy as np
import pandas as pd

from ..checks import check_flag, check_names, described, read_only
from ..display import (
    fmt,
    fmt_pole,
    html_table,
    listed,
    one_line,
    pole_figures,
    poles_summary,
    short_names,
)
from ..errors import ArgumentError, ArgumentTypeError, NumericalError
from ..plant import ModalBasis
from ..types import ArrayLike, ComplexArray, FloatArray
from .gains import ModalPlacement, modal_gain, robust_place, sylvester_gain
from .poles import (
    check_placed,
    check_poles,
    check_stable,
    matched,
    pole_table,
    similarity_poles,
)
from .structure import check_observable

__all__ = ["ObserverDesign", "design_observer", "sensor_matrix"]


def sensor_matrix(modes: ModalBasis, sensors: Sequence[str]) -> FloatArray:
    """``C = S [0 | I] P`` (Eq. 23) for the sensed coordinates.

    Parameters
    ----------
    modes : ModalBasis
        The plant's modal analysis.
    sensors : sequence of str
        Coordinate names whose velocities are measured.

    Returns
    -------
    ndarray, shape (m, 2n)
    """
    coordinates = modes.system.coordinates
    sensors = check_names(sensors, "sensors", "coordinate names")
    if not sensors:
        raise ArgumentError("sensors is empty; name at least one coordinate")
    unknown = [name for name in sensors if name not in coordinates]
    if unknown:
        raise ArgumentError(
            f"sensors name unknown coordinate(s) {listed(unknown, quote=True)} "
            f"(known: {listed(coordinates)})"
        )
    repeated = sorted({name for name in sensors if sensors.count(name) > 1})
    if repeated:
        raise ArgumentError(f"sensors must be unique; repeated: {listed(repeated)}")
    n = modes.n
    rows = [n + coordinates.index(name) for name in sensors]  # z = q_j, z' = q'_j
    return modes.P[rows]


@dataclass(frozen=True, eq=False)
class ObserverDesign:
    """A decoupled observer designed by `design_observer`.

    Attributes
    ----------
    modes : ModalBasis
        The modal analysis it was designed on.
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
        paired (by `numpy.linalg.eigvals`, or for more than
        `EIGVALS_STATES` states by the similarity check of
        `poles.similarity_poles`, within `pole_error_bound` of them).
    pole_error_bound : float or None
        The modal placement's certificate: every eigenvalue of the
        computed ``A0`` lies within this distance of its requested pole
        (Gershgorin discs of ``Z A0 Z^{-1}``, ``Z`` the left eigenvectors
        the placement built); None for the other methods, or if the discs
        overlap (then `achieved` is `numpy.linalg.eigvals`' alone).
    method : str
        The placement that computed ``B0``: ``'modal'``, ``'place'`` or
        ``'sylvester'`` (``'auto'`` resolved).
    """

    modes: ModalBasis = field(repr=False)
    sensors: tuple[str, ...]
    C: FloatArray = field(repr=False)
    B0: FloatArray = field(repr=False)
    A0: FloatArray = field(repr=False)
    N0: FloatArray = field(repr=False)
    requested: ComplexArray = field(repr=False)
    achieved: ComplexArray = field(repr=False)
    pole_error_bound: float | None = field(default=None, repr=False)
    method: str = field(default="modal", repr=False)

    @property
    def rate_names(self) -> tuple[str, ...]:
        """Names of the measured rates, ``zdot_<q>``."""
        return tuple(f"zdot_{name}" for name in self.sensors)

    @property
    def max_pole_error(self) -> float:
        """``max |achieved - requested|``."""
        return float(np.abs(self.achieved - self.requested).max())

    def __repr__(self) -> str:
        sensors = self.sensors
        return one_line(
            "ObserverDesign",
            [
                f"{len(sensors)} sensors: {short_names(sensors, count=False)}",
                f"n={self.modes.n}, max pole error {fmt(self.max_pole_error, 2)}, "
                f"{poles_summary(self.achieved)}",
            ],
        )

    def _repr_html_(self) -> str:
        slowest, damping = pole_figures(self.achieved)
        return html_table(
            [
                ("sensors", f"{len(self.sensors)}: {short_names(self.sensors, limit=10)}"),
                ("n", self.modes.n),
                ("max pole error", fmt(self.max_pole_error, 2)),
                ("slowest pole", "none" if slowest is None else fmt_pole(slowest)),
                ("worst damping ratio", fmt(damping, 3)),
            ],
            caption="ObserverDesign",
        )

    def pole_table(self) -> pd.DataFrame:
        """Requested and achieved poles, error, natural frequency, damping.

        Real and imaginary parts in columns of their own, so that the table
        renders as Markdown (``.to_markdown()``), HTML or CSV unchanged.

        Returns
        -------
        pandas.DataFrame
            One row per pole (`poles.pole_table`).
        """
        return pole_table(self.requested, self.achieved)

    def to_statespace(self, dt: float | None = None, name: str = "observer") -> control.StateSpace:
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
        name : str
            The system's name (for `control.interconnect`).

        Returns
        -------
        control.StateSpace
            Continuous, or discrete with timebase `dt`.

        Raises
        ------
        ArgumentError
            If `dt` is not a positive number.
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
        system = control.ss(
            self.A0,
            b,
            c,
            np.zeros((c.shape[0], b.shape[1])),
            inputs=inputs,
            outputs=outputs,
            states=states,
            name=name,
        )
        if dt is None:
            return system
        if not np.isfinite(dt) or dt <= 0:
            raise ArgumentError(f"dt must be a positive sampling interval [s]; got {dt!r}")
        return control.c2d(
            system, dt, method="zoh", name=name, inputs=inputs, outputs=outputs, states=states
        )


#: The placement methods of `design_observer`, the default first.
PLACEMENT_METHODS = ("auto", "modal", "place", "sylvester")

#: ``method="auto"`` (the default of `design_observer` and of the coupled
#: comparators) runs YT (`control.place`) up to this many modes, where it
#: is fast, and the modal placement beyond: YT's cost grows fast with n
#: (docs/performance.md).
AUTO_PLACE_MODES = 10

#: Up to this many states (2n) the achieved poles are `numpy.linalg.eigvals`';
#: beyond, the modal placement's similarity check gives them (eigvals,
#: O(n^3) with a large constant, costs several times the placement itself
#: there; docs/performance.md), falling back to eigvals if its Gershgorin
#: discs overlap.
EIGVALS_STATES = 200


def _modal_times(a: FloatArray, c: FloatArray) -> FloatArray:
    """``C A`` for the block-diagonal modal ``A`` (any ``C`` of 2n columns):
    columns swapped and scaled, one rounding an entry."""
    w = np.diag(a, 1)[0::2]
    h = np.empty_like(c)
    h[:, 0::2] = -c[:, 1::2] * w
    h[:, 1::2] = c[:, 0::2] * w
    return h


def _times_a(modes: ModalBasis, c: FloatArray) -> FloatArray:
    """``C A`` on the modal ``A``: `_modal_times` for Eq. (11)'s blocks, a
    product with the general route's blocks."""
    if modes.is_conservative:
        return _modal_times(modes.A, c)
    return np.asarray(c @ modes.A)


def _placed_gain(
    modes: ModalBasis, c: FloatArray, requested: ComplexArray, method: str
) -> tuple[FloatArray, ModalPlacement | None]:
    """``(B0, placement)``: the gain of `design_observer` and, for the modal
    method, its `ModalPlacement` (None otherwise)."""
    a = modes.A
    h = _times_a(modes, c)
    if method == "modal":
        try:
            placement = modal_gain(np.diag(a, 1)[0::2], h, requested)
        except NumericalError:
            # a requested pole at an eigenvalue of A (allow_unstable): YT copes
            return robust_place(a.T, h.T, requested).T, None
        return placement.gain, placement
    if method == "place":
        return robust_place(a.T, h.T, requested).T, None
    return sylvester_gain(a, h, requested), None


def achieved_poles(
    a0: FloatArray, requested: ComplexArray, placement: ModalPlacement | None
) -> tuple[ComplexArray, float | None]:
    """``(achieved, bound)``: the eigenvalues of `a0` paired with
    `requested`, and the similarity check's bound (None without one).

    With a `ModalPlacement` the similarity check (`similarity_poles`) runs
    first; `numpy.linalg.eigvals` gives the poles up to `EIGVALS_STATES`
    states, or whenever the check cannot pair them.

    Parameters
    ----------
    a0 : ndarray, shape (2n, 2n)
        The computed ``A0``.
    requested : ndarray of complex, shape (2n,)
        The poles asked for.
    placement : ModalPlacement or None
        The modal placement that computed ``B0``, if that one did.

    Returns
    -------
    achieved : ndarray of complex, shape (2n,)
        Paired with `requested`.
    bound : float or None
        The largest distance of an eigenvalue from its requested pole
        (similarity check), or None.
    """
    estimates: ComplexArray | None = None
    bound: float | None = None
    if placement is not None:
        with np.errstate(all="ignore"):  # an overflow only fails the check
            estimates, bounds = similarity_poles(
                a0, placement.left, placement.factor, placement.placed
            )
        if bounds is not None:
            bound = float(bounds.max())
    if estimates is None or a0.shape[0] <= EIGVALS_STATES:
        return matched(requested, np.linalg.eigvals(a0)), bound
    return matched(requested, estimates), bound


def resolved_method(method: str, n: int, conservative: bool = True) -> str:
    """``'auto'`` made ``'place'`` (up to `AUTO_PLACE_MODES` modes) or ``'modal'``.

    Parameters
    ----------
    method : str
        A placement method (``'auto'``, ``'modal'``, ``'place'``, ...).
    n : int
        Number of modes.
    conservative : bool
        False for the general route's blocks, where the modal placement
        (closed-form rows for Eq. 11's blocks) does not apply: ``'auto'``
        is then ``'place'`` up to `AUTO_PLACE_MODES` modes and
        ``'sylvester'`` beyond.

    Returns
    -------
    str
        `method` itself unless it is ``'auto'``.

    Raises
    ------
    ArgumentError
        For ``'modal'`` on a general basis.
    """
    if method == "modal" and not conservative:
        raise ArgumentError(
            "method='modal' places on the blocks [[0, w], [-w, 0]] of a conservative plant; "
            "this plant's modes are damped, circulatory or rigid: use 'place' or 'sylvester'"
        )
    if method != "auto":
        return method
    if n <= AUTO_PLACE_MODES:
        return "place"
    return "modal" if conservative else "sylvester"


def _checked_request(
    modes: ModalBasis,
    sensors: Sequence[str],
    poles: ArrayLike,
    method: str,
    allow_unstable: bool,
) -> tuple[FloatArray, ComplexArray]:
    """``(C, requested)``: `design_observer`'s arguments checked, in its order
    (the plant, the sensors, the poles, their stability, observability, the
    method)."""
    if not isinstance(modes, ModalBasis):
        raise ArgumentTypeError(f"modes must be a ModalBasis; got {described(modes)}")
    c = sensor_matrix(modes, sensors)
    requested = check_poles(poles, modes.n, c.shape[0])
    check_stable(requested, "observer poles", allow_unstable)
    check_observable(modes, c, sensors)
    if method not in PLACEMENT_METHODS:
        raise ArgumentError(
            f"method must be one of {', '.join(map(repr, PLACEMENT_METHODS))}; "
            f"got {described(method)}"
        )
    return c, requested


def design_observer(
    modes: ModalBasis,
    sensors: Sequence[str],
    poles: ArrayLike,
    *,
    method: str = "auto",
    allow_unstable: bool = False,
) -> ObserverDesign:
    """Place the eigenvalues of ``A0 = (I - B0 C) A``, Eqs. (24)-(28).

    Parameters
    ----------
    modes : ModalBasis
        The plant's modal analysis.
    sensors : sequence of str
        Coordinates whose velocities are measured (Eq. 23).
    poles : array_like of complex, shape (2n,)
        Requested observer eigenvalues, in conjugate pairs.
    method : {'auto', 'modal', 'place', 'sylvester'}
        ``'modal'``: the placement on the block-diagonal modal ``A``, each
        requested pair assigned to a mode (`gains.modal_gain`:
        closed-form eigenvector rows, one O(n^3) solve; poles to 1e-14
        relative for 500 modes with every velocity sensed), checked by
        similarity beyond `EIGVALS_STATES` states; ``'place'``:
        `control.place` on ``(A^T, (C A)^T)`` (the YT method, robust
        eigenvectors, but its cost grows fast with n and becomes
        prohibitive beyond a few dozen modes: docs/performance.md);
        ``'sylvester'``: a
        Sylvester-equation placement with a random free parameter, O(n^3)
        with a large constant, whose accuracy follows the condition of its
        eigenvector matrix (check ``max_pole_error``); ``'auto'`` (the
        default): ``'place'`` up to `AUTO_PLACE_MODES` modes, ``'modal'``
        beyond. `ObserverDesign.method` is the one that ran (``'modal'``
        falls back on ``'place'`` for a pole requested at an eigenvalue
        ``+-i w_r`` of ``A``).
    allow_unstable : bool
        Accept requested poles in the closed right half-plane (for studies
        of unstable observers); refused by default.

    Returns
    -------
    ObserverDesign

    Raises
    ------
    UnobservableError
        If the sensors leave modes unobservable (they are named).
    UnstableDesignError
        If a requested pole has a real part at or above zero (unless
        `allow_unstable`).
    NumericalError
        If the placement fails or misses into the right half-plane.
    ArgumentError, DimensionError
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
    allow_unstable = check_flag(allow_unstable, "allow_unstable")
    c, requested = _checked_request(modes, sensors, poles, method, allow_unstable)
    resolved = resolved_method(method, modes.n, modes.is_conservative)
    return _placed_observer(modes, sensors, c, requested, resolved, allow_unstable)


def _placed_observer(
    modes: ModalBasis,
    sensors: Sequence[str],
    c: FloatArray,
    requested: ComplexArray,
    method: str,
    allow_unstable: bool,
) -> ObserverDesign:
    """`design_observer`'s placement by `method` (resolved), its poles checked."""
    n = modes.n
    try:
        with np.errstate(over="raise", invalid="raise"):
            b0, placement = _placed_gain(modes, c, requested, method)
            n0 = np.eye(2 * n) - b0 @ c
            a0 = _times_a(modes, n0)  # N0 A, A block diagonal
        achieved, bound = achieved_poles(a0, requested, placement)
    except (ArithmeticError, np.linalg.LinAlgError, ValueError) as error:
        raise NumericalError(f"observer placement failed numerically: {error}") from None
    check_placed(requested, achieved, "observer", allow_unstable)
    return ObserverDesign(
        modes=modes,
        sensors=tuple(sensors),
        C=read_only(c),
        B0=read_only(b0),
        A0=read_only(a0),
        N0=read_only(n0),
        requested=read_only(requested),
        achieved=read_only(achieved),
        pole_error_bound=bound,
        method=method if placement is not None or method != "modal" else "place",
    )
