r"""Coupled comparators: LQR, pole placement and a Luenberger observer.

They act on the physical plant with actuators (`Actuators`),

.. math:: x' = A x + B F, \qquad A = -M^{-1} G, \quad B = M^{-1} [B_q; 0],

through full-state feedback ``F = -K x`` or through an observer of the
velocity sensors ``y = S q'`` (the same physical measurement as the
modal observer's ``z' = C w'``, Eq. 23: with actuators ``d/dt q = q'``).
Every design is a frozen object with its gain, its controller (a
`control.StateSpace` from plant signals to the actuator forces), its
closed loop built with `control.interconnect` and its time to compute.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property, partial
from typing import cast

import control
import numpy as np
import pandas as pd
import scipy.linalg

from ..checks import check_flag, check_names, described, instance_of, read_only
from ..display import (
    clip,
    fmt,
    fmt_pole,
    html_table,
    one_line,
    pole_figures,
    poles_summary,
    short_names,
)
from ..errors import (
    ArgumentError,
    NumericalError,
)
from ..plant import Actuators, GyroscopicSystem, ModalBasis, modal_analysis
from ..types import ArrayLike, ComplexArray, FloatArray
from .actuated import ActuatedDesign, actuated_loop, check_plant
from .gains import energy_coordinates, modal_feedback_gain, modal_gain, place, weight_matrix
from .modal import static_gain
from .observer import resolved_method, sensor_matrix
from .poles import (
    check_placed,
    check_poles,
    check_stable,
    matched,
    pole_table,
    sorted_poles,
)
from .structure import check_controllable, check_observable

__all__ = [
    "ActuatedDesign",
    "CoupledObserverDesign",
    "ObserverBasedDesign",
    "StateFeedbackDesign",
    "actuated_loop",
    "design_coupled_observer",
    "design_lqr",
    "design_pole_placement",
    "quadratic_cost",
]


def quadratic_cost(
    a: FloatArray,
    b: FloatArray,
    gain: FloatArray,
    state_weight: FloatArray,
    control_weight: FloatArray,
) -> FloatArray:
    r"""The matrix ``P_K`` of ``J = \int x^T Q x + F^T R F dt = x_0^T P_K x_0``.

    For ``F = -K x``: ``(A - BK)^T P + P (A - BK) + Q + K^T R K = 0``. A gain
    that does not stabilize has an infinite cost (a matrix of ``inf``).

    Parameters
    ----------
    a : ndarray, shape (2n, 2n)
        The plant's state matrix ``A``.
    b : ndarray, shape (2n, p)
        The input matrix ``B``.
    gain : ndarray, shape (p, 2n)
        ``K`` of ``F = -K x``.
    state_weight : ndarray, shape (2n, 2n)
        ``Q``.
    control_weight : ndarray, shape (p, p)
        ``R``.

    Returns
    -------
    ndarray, shape (2n, 2n)
        ``P_K``; all ``inf`` if ``A - B K`` is not stable.
    """
    closed = a - b @ gain
    if np.linalg.eigvals(closed).real.max() >= 0:
        return np.full_like(closed, np.inf)
    weight = state_weight + gain.T @ control_weight @ gain
    return scipy.linalg.solve_continuous_lyapunov(closed.T, -weight)


@dataclass(frozen=True, eq=False)
class StateFeedbackDesign(ActuatedDesign):
    """Full-state feedback ``F = -K x`` (`design_lqr`, `design_pole_placement`).

    Attributes
    ----------
    name : str
        ``'lqr'``, ``'pole_placement'`` or, for realized modal laws, the law.
    system : GyroscopicSystem
        The plant it was designed on.
    actuators : Actuators
        The actuators it acts through.
    gain : ndarray, shape (p, 2n)
        ``K``.
    requested : ndarray of complex or None
        The poles asked for (pole placement); None for LQR.
    design_time : float
        Seconds spent computing the gain.
    state_weight, control_weight, riccati : ndarray or None
        LQR's ``Q``, ``R`` and the Riccati solution ``S`` (cost
        ``x_0^T S x_0``); None for other designs.
    modes : ModalBasis
        The plant's modal analysis (for the modal state ``w = P^T M x``;
        computed if not given).
    description : str
        How the gain was computed, one phrase for the report (`describe`).
    """

    name: str
    system: GyroscopicSystem = field(repr=False)
    actuators: Actuators = field(repr=False)
    gain: FloatArray = field(repr=False)
    requested: ComplexArray | None = field(default=None, repr=False)
    design_time: float = 0.0
    state_weight: FloatArray | None = field(default=None, repr=False)
    control_weight: FloatArray | None = field(default=None, repr=False)
    riccati: FloatArray | None = field(default=None, repr=False)
    # None (the default) is replaced by modal_analysis(system) in __post_init__
    modes: ModalBasis = field(default=cast(ModalBasis, None), repr=False)

    description: str = "full-state feedback"

    is_linear = True
    uses_observer = False
    observer = None
    law = None

    def __post_init__(self) -> None:
        if self.modes is None:
            object.__setattr__(self, "modes", modal_analysis(self.system))

    @cached_property
    def controller(self) -> control.StateSpace:
        """The static gain ``x -> F = -K x`` as a `control.StateSpace`."""
        return static_gain(
            -np.asarray(self.gain), self.system.state_names, self.actuators.names, "controller"
        )

    @cached_property
    def poles(self) -> ComplexArray:
        """Closed-loop poles, ``eig(A - B K)``, paired with `requested` if given."""
        poles = np.linalg.eigvals(self.closed_loop_matrix_on(self.system))
        return read_only(
            matched(self.requested, poles) if self.requested is not None else sorted_poles(poles)
        )

    def pole_table(self) -> pd.DataFrame:
        """Closed-loop poles (and the requested ones) as a `pandas.DataFrame`.

        Returns
        -------
        pandas.DataFrame
            One row per pole (`poles.pole_table`).
        """
        return pole_table(self.requested, self.poles)

    def describe(self) -> str:
        """`description`: how the gain was computed.

        Returns
        -------
        str
        """
        return self.description

    @property
    def max_pole_error(self) -> float | None:
        """``max |poles - requested|`` (pole placement); None without requested poles."""
        if self.requested is None:
            return None
        return float(np.abs(self.poles - self.requested).max())

    def __repr__(self) -> str:
        return one_line(
            "StateFeedbackDesign",
            _design_parts(self.name, self.actuators, self.poles, self.max_pole_error),
        )

    def _repr_html_(self) -> str:
        return _design_html(
            "StateFeedbackDesign", self.name, self.actuators, self.poles, self.max_pole_error
        )

    def cost(
        self,
        x0: ArrayLike,
        state_weight: FloatArray | None = None,
        control_weight: FloatArray | None = None,
    ) -> float:
        """``J = x_0^T P_K x_0`` on the given weights (default: the design's).

        Parameters
        ----------
        x0 : array_like, shape (2n,)
            The initial state ``[q'(0); q(0)]``.
        state_weight : ndarray, shape (2n, 2n), optional
            ``Q`` (default: the design's, LQR).
        control_weight : ndarray, shape (p, p), optional
            ``R`` (default: the design's, LQR).

        Returns
        -------
        float
            ``inf`` if the gain does not stabilize.

        Raises
        ------
        ArgumentError
            If a weight is neither given nor the design's.
        """
        state_weight = self.state_weight if state_weight is None else state_weight
        control_weight = self.control_weight if control_weight is None else control_weight
        if state_weight is None or control_weight is None:
            raise ArgumentError("cost needs state_weight and control_weight (the design has none)")
        a, _ = self.system.state_matrices("Q")
        b = self.actuators.input_matrix(self.system)
        x0 = np.asarray(x0, dtype=float)
        return float(x0 @ quadratic_cost(a, b, self.gain, state_weight, control_weight) @ x0)


def _design_parts(
    name: str,
    actuators: Actuators,
    poles: ComplexArray,
    error: float | None,
    extra: Sequence[str] = (),
) -> list[str]:
    """The repr parts of a linear design: name, actuators, poles, pole error."""
    parts = [f"{clip(name, 40)!r}: {actuators.p} actuators", *extra]
    parts.append(poles_summary(poles))
    if error is not None:
        parts.append(f"max pole error {fmt(error, 2)}")
    return parts


def _design_html(
    kind: str,
    name: str,
    actuators: Actuators,
    poles: ComplexArray,
    error: float | None,
    extra: Sequence[tuple[str, object]] = (),
) -> str:
    """The HTML summary of a linear design (see `_design_parts`)."""
    slowest, damping = pole_figures(poles)
    rows = [
        ("name", name),
        ("actuators", f"{actuators.p}: {short_names(actuators.names, limit=10)}"),
        *extra,
        ("slowest pole", "none" if slowest is None else fmt_pole(slowest)),
        ("worst damping ratio", fmt(damping, 3)),
    ]
    if error is not None:
        rows.append(("max pole error", fmt(error, 2)))
    return html_table(rows, caption=kind)


def design_lqr(
    system: GyroscopicSystem,
    actuators: Actuators,
    state_weight: ArrayLike | None = None,
    control_weight: ArrayLike | None = None,
    *,
    modes: ModalBasis | None = None,
) -> StateFeedbackDesign:
    r"""LQR on the coupled plant: ``control.lqr(A, B, Q, R)``.

    Minimizes ``J = \int x^T Q x + F^T R F dt``. The Riccati equation is
    solved in the energy coordinates ``x~ = L^T x`` (``M = L L^T``; ``A~`` is
    skew there and the default ``Q~`` is I), the gain and the Riccati matrix
    returned in ``x = [q'; q]``.

    Parameters
    ----------
    system : GyroscopicSystem
        The plant (dense).
    actuators : Actuators
        The actuators the feedback acts through.
    state_weight : float, array_like or None
        ``Q`` (2n x 2n, symmetric positive semidefinite); a number q means
        ``q M``, the energy norm ``x^T M x`` scaled; default ``M``.
    control_weight : float, array_like or None
        ``R`` (p x p, symmetric positive definite); a number means that
        many times the identity, a vector the diagonal; default ``I``.
    modes : ModalBasis, optional
        The plant's modal analysis, if already computed.

    Returns
    -------
    StateFeedbackDesign

    Raises
    ------
    UncontrollableError
        If the actuators leave modes uncontrollable (they are named).
    NotPositiveDefiniteError, NotSymmetricError, DimensionError
        For weights of the wrong kind or size.

    Examples
    --------
    >>> import numpy as np
    >>> from workbench import Actuators, DualSpinSpacecraft, design_lqr
    >>> system = DualSpinSpacecraft.paper_1979().system()
    >>> actuators = Actuators([f"F_{q}" for q in system.coordinates], np.eye(8))
    >>> lqr = design_lqr(system, actuators)
    >>> bool(lqr.poles.real.max() < 0)
    True
    """
    q, r, modes = _lqr_arguments(system, actuators, state_weight, control_weight, modes)
    a, _ = system.state_matrices("Q")
    b = actuators.input_matrix(system)
    start = time.perf_counter()
    # The Riccati equation in the energy coordinates x~ = L^T x (M = L L^T):
    # A~ = L^T A L^-T is skew, Q~ = L^-1 Q L^-T is I for the default Q = M;
    # in x = [q'; q] a stiff plant's Hamiltonian is too badly scaled to solve
    # (docs/comparison.md: CARE residuals 1e-10 to 1e-5 there, 4e-15 to 8e-11 here).
    to_energy, from_energy = energy_coordinates(system)
    a_energy, b_energy = to_energy @ a @ from_energy, to_energy @ b
    q_energy = from_energy.T @ q @ from_energy
    gain_energy, riccati_energy = _lqr(a_energy, b_energy, 0.5 * (q_energy + q_energy.T), r)
    gain = gain_energy @ to_energy  # F = -K~ x~ = -K~ L^T x
    riccati = to_energy.T @ riccati_energy @ to_energy  # x^T X x = x~^T X~ x~
    elapsed = time.perf_counter() - start
    _check_lqr(gain, a_energy, b_energy, gain_energy)
    return StateFeedbackDesign(
        name="lqr",
        system=system,
        actuators=actuators,
        gain=read_only(np.asarray(gain)),
        design_time=elapsed,
        state_weight=read_only(q),
        control_weight=read_only(r),
        riccati=read_only(np.asarray(riccati)),
        modes=modes,
        description="control.lqr on the coupled plant",
    )


def _lqr_arguments(
    system: GyroscopicSystem,
    actuators: Actuators,
    state_weight: ArrayLike | None,
    control_weight: ArrayLike | None,
    modes: ModalBasis | None,
) -> tuple[FloatArray, FloatArray, ModalBasis]:
    """``(Q, R, modes)`` of `design_lqr`, its arguments checked in its order."""
    check_plant(system, actuators, dense=True)
    q = weight_matrix(state_weight, "state_weight", system.energy_matrix, semidefinite=True)
    r = weight_matrix(control_weight, "control_weight", np.eye(actuators.p), semidefinite=False)
    modes = _modes_of(system, modes)
    check_controllable(modes, actuators)
    return q, r, modes


def _check_lqr(
    gain: FloatArray, a_energy: FloatArray, b_energy: FloatArray, gain_energy: FloatArray
) -> None:
    """Refuse a non-finite LQR gain, or a closed loop not stable (`check_placed`)."""
    if not np.all(np.isfinite(gain)):
        raise NumericalError(
            "control.lqr returned a non-finite gain: the weights are too far "
            "apart in size (state_weight, control_weight)"
        )
    # the poles where the closed loop is well scaled (the energy coordinates of design_lqr)
    check_placed(None, np.linalg.eigvals(a_energy - b_energy @ gain_energy), "lqr")


def _lqr(
    a: FloatArray, b: FloatArray, q: FloatArray, r: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """``control.lqr(A, B, Q, R)``'s gain and Riccati solution, its failures
    as `NumericalError`."""
    try:
        with np.errstate(over="raise", invalid="raise"):
            gain, riccati, _ = control.lqr(a, b, q, r)
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as error:
        raise NumericalError(
            f"control.lqr failed ({' '.join(str(error).split())[:160]}): state_weight must make "
            "every mode visible (detectable), and state_weight and control_weight must be of "
            "sizes the Riccati solver can balance"
        ) from None
    return np.asarray(gain), np.asarray(riccati)


def design_pole_placement(
    system: GyroscopicSystem,
    actuators: Actuators,
    poles: ArrayLike,
    *,
    allow_unstable: bool = False,
    modes: ModalBasis | None = None,
    method: str = "auto",
) -> StateFeedbackDesign:
    """Full-state feedback placing ``eig(A - B K)``.

    With ``method='modal'``, in the modal coordinates ``w = P^{-1} x``,
    where ``A`` is the block-diagonal ``blockdiag(w_r J)`` and the input
    matrix the modal influence ``B_w = P^{-1} B = P^T [B_q; 0]``: the
    structured placement `gains.modal_feedback_gain` (each requested pair
    assigned to a mode, O(n^3)) gives ``K_w`` with ``eig(A_w - B_w K_w) =
    poles``, and ``K = K_w P^{-1}``. With ``method='place'``, `control.place`
    (the YT method) in the energy coordinates ``x~ = L^T x`` (``M = L L^T``),
    where YT's robustness measure is physical (its cost grows fast with n:
    docs/performance.md). ``method='auto'`` (the default) is ``'place'`` up
    to `observer.AUTO_PLACE_MODES` modes, ``'modal'`` beyond. Either way the
    achieved poles are ``eig(A - B K)``, checked.

    Parameters
    ----------
    system : GyroscopicSystem
        The plant (dense).
    actuators : Actuators
        The actuators the feedback acts through.
    poles : array_like of complex, shape (2n,)
        In conjugate pairs, none more often than the number of (independent)
        actuators. The comparison uses those of the modal proportional law
        (`ModalDamping.poles`), so the two meet at equal closed-loop poles.
    allow_unstable : bool
        Accept requested poles in the closed right half-plane; refused by
        default.
    modes : ModalBasis, optional
        The plant's modal analysis, if already computed.
    method : {'auto', 'modal', 'place'}
        The placement (above); a truncated modal basis uses ``'place'``.

    Returns
    -------
    StateFeedbackDesign

    Raises
    ------
    UnstableDesignError
        A requested pole at or right of the imaginary axis (unless
        `allow_unstable`).
    NumericalError
        If the placement fails or misses into the right half-plane.
    UncontrollableError, ArgumentError, DimensionError
        Uncontrollable modes (named); poles not in conjugate pairs, too
        many times repeated, or not 2n of them.
    """
    allow_unstable = check_flag(allow_unstable, "allow_unstable")
    a, b, requested, modes = _placement_arguments(
        system, actuators, poles, allow_unstable, modes, method
    )
    start = time.perf_counter()
    modal = partial(_modal_feedback, modes, actuators, requested)
    robust = partial(_robust_feedback, system, a, b, requested)
    gain = _placed(_with_fallback(method, modes, modal, robust), "pole placement")
    elapsed = time.perf_counter() - start
    check_placed(requested, np.linalg.eigvals(a - b @ gain), "pole placement", allow_unstable)
    return StateFeedbackDesign(
        name="pole_placement",
        system=system,
        actuators=actuators,
        gain=read_only(gain),
        requested=read_only(requested),
        design_time=elapsed,
        modes=modes,
        description="pole placement at the requested poles",
    )


def _placement_arguments(
    system: GyroscopicSystem,
    actuators: Actuators,
    poles: ArrayLike,
    allow_unstable: bool,
    modes: ModalBasis | None,
    method: str,
) -> tuple[FloatArray, FloatArray, ComplexArray, ModalBasis]:
    """``(A, B, requested, modes)`` of `design_pole_placement`, its arguments
    checked in its order."""
    check_plant(system, actuators, dense=True)
    _check_method(method)
    a, _ = system.state_matrices("Q")
    b = actuators.input_matrix(system)
    requested = check_poles(poles, system.n, np.linalg.matrix_rank(b), what="actuator")
    check_stable(requested, "requested closed-loop poles", allow_unstable)
    modes = _modes_of(system, modes)
    check_controllable(modes, actuators)
    return a, b, requested, modes


def _modal_feedback(modes: ModalBasis, actuators: Actuators, requested: ComplexArray) -> FloatArray:
    """``K = K_w P^{-1}`` by the structured modal placement (`modal_feedback_gain`)."""
    gain = modal_feedback_gain(modes.frequencies, actuators.modal_influence(modes), requested)
    return _from_modal_right(gain, modes)


def _robust_feedback(
    system: GyroscopicSystem, a: FloatArray, b: FloatArray, requested: ComplexArray
) -> FloatArray:
    """``K`` by `place` (YT) in the energy coordinates ``x~ = L^T x``."""
    to_energy, from_energy = energy_coordinates(system)
    return place(to_energy @ a @ from_energy, to_energy @ b, requested) @ to_energy


#: The placement methods of the coupled comparators, the default first
#: (``'auto'``: YT up to `AUTO_PLACE_MODES` modes, the modal placement beyond).
COUPLED_METHODS = ("auto", "modal", "place")


def _check_method(method: str) -> None:
    if method not in COUPLED_METHODS:
        raise ArgumentError(
            f"method must be one of {', '.join(map(repr, COUPLED_METHODS))}; "
            f"got {described(method)}"
        )


def _with_fallback(
    method: str,
    modes: ModalBasis,
    modal: Callable[[], FloatArray],
    robust: Callable[[], FloatArray],
) -> Callable[[], FloatArray]:
    """The placement to run: `modal` (falling back on `robust` where the
    modal route cannot: a truncated basis, a requested pole at an
    eigenvalue of the plant) or `robust` (``'place'``; ``'auto'`` up to
    `AUTO_PLACE_MODES` modes)."""
    if (
        resolved_method(method, modes.system.n) == "place"
        or modes.truncated
        or not modes.is_conservative  # the modal routes place on Eq. (11)'s blocks
    ):
        return robust

    def compute() -> FloatArray:
        try:
            return modal()
        except NumericalError:
            return robust()

    return compute


def _from_modal_right(gain: FloatArray, modes: ModalBasis) -> FloatArray:
    """``K = K_w P^{-1}`` for a modal gain ``K_w``: ``P^{-1} = P^T M``
    (``M`` symmetric, dense or sparse)."""
    if not modes.is_conservative:  # P^{-1} = W^T
        return np.asarray(gain @ modes.to_modal_matrix)
    return np.asarray(modes.system.M @ (modes.P @ gain.T)).T


def _modes_of(system: GyroscopicSystem, modes: ModalBasis | None) -> ModalBasis:
    """`modes` if given (checked to belong to `system`), else its modal analysis."""
    if modes is None:
        return modal_analysis(system)
    instance_of(modes, "modes", ModalBasis, "a ModalBasis (modal_analysis(system)) or None")
    if modes.system is not system:
        raise ArgumentError("modes must be the ModalBasis of system (modal_analysis(system))")
    return modes


def _placed(compute: Callable[[], FloatArray], what: str) -> FloatArray:
    """Run a placement, turning numerical failures into `NumericalError`."""
    try:
        with np.errstate(over="raise", invalid="raise"):
            gain = compute()
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as error:
        raise NumericalError(
            f"{what} failed numerically: {' '.join(str(error).split())[:160]}"
        ) from None
    if not np.all(np.isfinite(gain)):
        raise NumericalError(f"{what} returned a non-finite gain")
    return gain


@dataclass(frozen=True, eq=False)
class CoupledObserverDesign:
    """A full-order Luenberger observer of the coupled plant.

    ``x_hat' = A x_hat + B F + L (y - C_y x_hat)`` with the velocity
    sensors ``y = C_y x = S q'``.

    Attributes
    ----------
    system : GyroscopicSystem
        The plant it was designed on.
    actuators : Actuators
        The actuators whose forces drive it.
    sensors : tuple of str
        Sensed coordinates (their velocities).
    C : ndarray, shape (m, 2n)
        ``C_y``, rows of the identity.
    L : ndarray, shape (2n, m)
        Observer gain.
    requested, achieved : ndarray of complex
        Eigenvalues of ``A - L C_y`` asked for and obtained, paired.
    design_time : float
        Seconds spent computing the gain.
    """

    system: GyroscopicSystem = field(repr=False)
    actuators: Actuators = field(repr=False)
    sensors: tuple[str, ...]
    C: FloatArray = field(repr=False)
    L: FloatArray = field(repr=False)
    requested: ComplexArray = field(repr=False)
    achieved: ComplexArray = field(repr=False)
    design_time: float = 0.0

    @property
    def measurement_names(self) -> tuple[str, ...]:
        """The measured plant outputs, ``<q>_dot``."""
        return tuple(f"{name}_dot" for name in self.sensors)

    @property
    def max_pole_error(self) -> float:
        """``max |achieved - requested|``."""
        return float(np.abs(self.achieved - self.requested).max())

    def pole_table(self) -> pd.DataFrame:
        """Requested and achieved observer poles as a `pandas.DataFrame`.

        Returns
        -------
        pandas.DataFrame
            One row per pole (`poles.pole_table`).
        """
        return pole_table(self.requested, self.achieved)

    def __repr__(self) -> str:
        return one_line(
            "CoupledObserverDesign",
            [
                f"{len(self.sensors)} sensors: {short_names(self.sensors, count=False)}",
                f"{self.actuators.p} actuators, n={self.system.n}",
                f"max pole error {fmt(self.max_pole_error, 2)}, {poles_summary(self.achieved)}",
            ],
        )

    def _repr_html_(self) -> str:
        slowest, damping = pole_figures(self.achieved)
        return html_table(
            [
                ("sensors", f"{len(self.sensors)}: {short_names(self.sensors, limit=10)}"),
                ("actuators", f"{self.actuators.p}: {short_names(self.actuators.names, limit=10)}"),
                ("n", self.system.n),
                ("max pole error", fmt(self.max_pole_error, 2)),
                ("slowest pole", "none" if slowest is None else fmt_pole(slowest)),
                ("worst damping ratio", fmt(damping, 3)),
            ],
            caption="CoupledObserverDesign",
        )


def design_coupled_observer(
    system: GyroscopicSystem,
    actuators: Actuators,
    sensors: Sequence[str],
    poles: ArrayLike,
    *,
    allow_unstable: bool = False,
    modes: ModalBasis | None = None,
    method: str = "auto",
) -> CoupledObserverDesign:
    """Place ``eig(A - L C_y)`` for velocity sensors.

    In modal coordinates the velocity sensors see ``C_y P = C A`` (``C`` the
    modal observer's Eq. 23, ``A`` the modal matrix), so ``eig(A - L C_y) =
    eig(A_w - (P^{-1} L)(C A))``: the coupled observer is the modal
    observer's gain in physical coordinates, ``L = P B0``. By default
    (``method='modal'``) ``B0`` comes from the structured placement
    `gains.modal_gain` (as `design_observer`'s default); with
    ``method='place'`` `control.place` runs as `design_pole_placement`'s, in
    the energy coordinates ``L^T x``. The achieved poles are ``eig(A - L
    C_y)``, checked.

    Parameters
    ----------
    system : GyroscopicSystem
        The plant (dense).
    actuators : Actuators
        The observer is driven by their forces.
    sensors : sequence of str
        Coordinates whose velocities are measured.
    poles : array_like of complex, shape (2n,)
        The comparison uses the modal observer's (`ObserverSpec.poles`).
    allow_unstable : bool
        Accept requested poles in the closed right half-plane; refused by
        default.
    modes : ModalBasis, optional
        The plant's modal analysis, if already computed.
    method : {'auto', 'modal', 'place'}
        The placement (above); a truncated modal basis uses ``'place'``.

    Returns
    -------
    CoupledObserverDesign

    Raises
    ------
    UnobservableError, UnstableDesignError, NumericalError, ArgumentError
        As `design_observer`.
    """
    allow_unstable = check_flag(allow_unstable, "allow_unstable")
    sensors = check_names(sensors, "sensors", "coordinate names")
    requested, modes = _observer_arguments(
        system, actuators, sensors, poles, allow_unstable, modes, method
    )
    coordinates = system.coordinates
    rows = [coordinates.index(name) for name in sensors]
    c = np.eye(2 * system.n)[rows]
    a, _ = system.state_matrices("Q")
    start = time.perf_counter()
    modal = partial(_modal_observer_gain, modes, rows, requested)
    robust = partial(_robust_observer_gain, system, a, c, requested)
    gain = _placed(_with_fallback(method, modes, modal, robust), "coupled observer placement")
    elapsed = time.perf_counter() - start
    achieved = matched(requested, np.linalg.eigvals(a - gain @ c))
    check_placed(requested, achieved, "coupled observer", allow_unstable)
    return CoupledObserverDesign(
        system=system,
        actuators=actuators,
        sensors=tuple(sensors),
        C=read_only(c),
        L=read_only(gain),
        requested=read_only(requested),
        achieved=read_only(achieved),
        design_time=elapsed,
    )


def _observer_arguments(
    system: GyroscopicSystem,
    actuators: Actuators,
    sensors: Sequence[str],
    poles: ArrayLike,
    allow_unstable: bool,
    modes: ModalBasis | None,
    method: str,
) -> tuple[ComplexArray, ModalBasis]:
    """``(requested, modes)`` of `design_coupled_observer`, its arguments
    checked in its order."""
    check_plant(system, actuators, dense=True)
    _check_method(method)
    modes = _modes_of(system, modes)
    # the modal observer's test: velocity sensors see w through C_y P = C A
    # (in free motion d/dt q = q'), so (A, C_y) and (A, C A) agree
    c_modal = sensor_matrix(modes, sensors)
    requested = check_poles(poles, system.n, c_modal.shape[0])
    check_stable(requested, "coupled observer poles", allow_unstable)
    check_observable(modes, c_modal, sensors)
    return requested, modes


def _modal_observer_gain(modes: ModalBasis, rows: list[int], requested: ComplexArray) -> FloatArray:
    """``L = P B0`` by the structured modal placement (`modal_gain`)."""
    # C_y P: the velocity rows of P
    return modes.P @ modal_gain(modes.frequencies, modes.P[rows], requested).gain


def _robust_observer_gain(
    system: GyroscopicSystem, a: FloatArray, c: FloatArray, requested: ComplexArray
) -> FloatArray:
    """``L`` by `place` (YT) on the dual pair, in the energy coordinates."""
    to_energy, from_energy = energy_coordinates(system)
    return from_energy @ place((to_energy @ a @ from_energy).T, (c @ from_energy).T, requested).T


@dataclass(frozen=True, eq=False)
class ObserverBasedDesign(ActuatedDesign):
    """State feedback acting on a coupled observer's estimate.

    The compensator ``x_hat' = (A - B K - L C_y) x_hat + L y``,
    ``F = -K x_hat``; by separation its closed-loop poles are those of the
    feedback and those of the observer.

    Attributes
    ----------
    feedback : StateFeedbackDesign
        The state feedback ``F = -K x``.
    observer : CoupledObserverDesign
        The observer whose estimate it acts on.
    """

    feedback: StateFeedbackDesign
    observer: CoupledObserverDesign

    def __post_init__(self) -> None:
        if (
            self.feedback.system is not self.observer.system
            or self.feedback.actuators is not self.observer.actuators
        ):
            raise ArgumentError("feedback and observer were designed for different plants")

    is_linear = True
    uses_observer = True
    law = None

    @property
    def name(self) -> str:
        """The feedback's name with ``_observer``."""
        return f"{self.feedback.name}_observer"

    def describe(self) -> str:
        """The feedback through a coupled observer of the velocity sensors.

        Returns
        -------
        str
        """
        return (
            f"the state feedback of `{self.feedback.name}` through a coupled "
            "observer of the velocity sensors at the modal observer's poles"
        )

    @property
    def system(self) -> GyroscopicSystem:
        """The plant, the feedback's (and the observer's)."""
        return self.feedback.system

    @property
    def modes(self) -> ModalBasis:
        """The plant's modal analysis, the feedback's."""
        return self.feedback.modes

    @property
    def actuators(self) -> Actuators:
        """The actuators, the feedback's (and the observer's)."""
        return self.feedback.actuators

    @property
    def design_time(self) -> float:
        """Seconds spent computing the feedback's gain and the observer's."""
        return self.feedback.design_time + self.observer.design_time

    @cached_property
    def controller(self) -> control.StateSpace:
        """The compensator from the measured velocities to ``F``."""
        system, gain, observer = self.system, np.asarray(self.feedback.gain), self.observer
        a, _ = system.state_matrices("Q")
        b = self.actuators.input_matrix(system)
        states = [f"{name}_hat" for name in system.state_names]
        return control.ss(
            a - b @ gain - observer.L @ observer.C,
            observer.L,
            -gain,
            np.zeros((self.actuators.p, len(observer.sensors))),
            inputs=list(observer.measurement_names),
            states=states,
            outputs=list(self.actuators.names),
            name="controller",
        )

    @cached_property
    def poles(self) -> ComplexArray:
        """Closed-loop poles: the feedback's and the observer's (separation), paired."""
        requested = np.concatenate([self.feedback.poles, self.observer.achieved])
        return read_only(matched(requested, self.closed_loop.poles()))

    def pole_table(self) -> pd.DataFrame:
        """Closed-loop poles as a `pandas.DataFrame`.

        Returns
        -------
        pandas.DataFrame
            One row per pole (`poles.pole_table`, no requested columns).
        """
        return pole_table(None, self.poles)

    @property
    def max_pole_error(self) -> float | None:
        """``max |poles - requested|`` over the feedback's requested poles and
        the observer's (separation); None if the feedback requested none (LQR)."""
        if self.feedback.requested is None:
            return None
        requested = np.concatenate([self.feedback.requested, self.observer.requested])
        return float(np.abs(self.poles - requested).max())

    def __repr__(self) -> str:
        sensors = f"{len(self.observer.sensors)} sensors"
        return one_line(
            "ObserverBasedDesign",
            _design_parts(self.name, self.actuators, self.poles, self.max_pole_error, [sensors]),
        )

    def _repr_html_(self) -> str:
        sensors = self.observer.sensors
        return _design_html(
            "ObserverBasedDesign",
            self.name,
            self.actuators,
            self.poles,
            self.max_pole_error,
            [("sensors", f"{len(sensors)}: {short_names(sensors, limit=10)}")],
        )
