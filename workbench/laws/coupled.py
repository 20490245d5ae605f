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

import time
import warnings
from dataclasses import dataclass, field
from functools import cached_property

import control
import numpy as np
import scipy.linalg

from .._checks import as_real_array, read_only
from ..errors import DimensionError, NotPositiveDefiniteError, NotSymmetricError, WorkbenchError
from ..plant import Actuators, GyroscopicSystem, modal_analysis
from .modal import static_gain
from .observer import (
    _check_observable,
    _check_poles,
    _listed_modes,
    _matched,
    pole_table,
    sensor_matrix,
    unobservable_modes,
)

__all__ = [
    "ActuatedDesign",
    "CoupledObserverDesign",
    "ObserverBasedDesign",
    "StateFeedbackDesign",
    "UncontrollableError",
    "actuated_loop",
    "design_coupled_observer",
    "design_lqr",
    "design_pole_placement",
    "place",
    "quadratic_cost",
    "uncontrollable_modes",
]


class UncontrollableError(WorkbenchError, ValueError):
    """Some modes cannot be moved by the chosen actuators."""


def uncontrollable_modes(modes, actuators):
    """Groups of mode numbers (from 1) the actuators cannot control.

    PBH test on the modal influence ``B_w = P^T [B_q; 0]``: pair r is
    controllable iff its rows ``B_w[2r] + i B_w[2r+1]`` (with the others of
    equal frequency) have full rank -- the dual of the observability test.
    """
    return unobservable_modes(modes, actuators.modal_influence(modes).T)


def _check_plant(system, actuators):
    if not isinstance(system, GyroscopicSystem):
        raise TypeError(f"system must be a GyroscopicSystem; got {type(system).__name__}")
    if not isinstance(actuators, Actuators):
        raise TypeError(f"actuators must be an Actuators; got {type(actuators).__name__}")
    if actuators.n != system.n:
        raise DimensionError(
            f"the actuators act on {actuators.n} coordinates; the system has {system.n}")
    clash = sorted(set(actuators.names) & set(system.state_names))
    if clash:
        raise ValueError(f"actuator names must differ from the plant's state names; "
                         f"both have {', '.join(clash)}")


def _check_controllable(modes, actuators):
    blind = uncontrollable_modes(modes, actuators)
    if blind:
        raise UncontrollableError(f"the actuators {', '.join(actuators.names)} leave "
                                  f"uncontrollable: {_listed_modes(modes, blind)}")


def _weight(value, name, default, semidefinite):
    """A scalar (times `default`), a diagonal, or a symmetric matrix weight."""
    size = default.shape[0]
    if value is None:
        matrix = np.array(default, dtype=float)
    else:
        array = as_real_array(value, name, ndim=np.ndim(value))
        if array.ndim == 0:
            matrix = float(array) * default
        elif array.ndim == 1:
            if array.size != size:
                raise DimensionError(f"{name} has {array.size} entries; expected {size}")
            matrix = np.diag(array)
        elif array.shape != (size, size):
            raise DimensionError(f"{name} has shape {array.shape}; expected ({size}, {size})")
        else:
            defect = np.abs(array - array.T).max()
            if defect > 1e-10 * max(np.abs(array).max(), np.finfo(float).tiny):
                raise NotSymmetricError(f"{name} is not symmetric (largest defect {defect:.3g})")
            matrix = (array + array.T) / 2
    eigenvalues = np.linalg.eigvalsh(matrix)
    floor = -1e-12 * np.abs(eigenvalues).max() if semidefinite else 0.0
    if eigenvalues.min() < floor or (not semidefinite and eigenvalues.min() <= 0) \
            or not eigenvalues.max() > 0:
        kind = "positive semidefinite" if semidefinite else "positive definite"
        raise NotPositiveDefiniteError(
            f"{name} is not {kind} (smallest eigenvalue {eigenvalues.min():.3g})")
    return matrix


def actuated_loop(system, actuators, controller, name="loop", disturbances=(),
                  input_disturbances=False, dt=None):
    """Close `controller` around the actuated plant with `control.interconnect`.

    `controller` is any I/O system whose inputs are plant outputs (the
    state ``x`` names) and whose outputs include the actuator names. The
    loop's outputs are ``x`` and the actuator forces ``F``; its inputs the
    disturbance generalized forces ``Q_<q>`` of the coordinates named in
    `disturbances` (none by default) and, with `input_disturbances`, the
    disturbances ``d_<actuator>`` added at the actuators. With `dt` the
    plant is python-control's exact zero-order-hold discretization (a
    sampled-data loop; the controller must be discrete or static).
    """
    _check_plant(system, actuators)
    plant = actuators.to_statespace(system, disturbances=disturbances,
                                    input_disturbances=input_disturbances)
    if dt is not None:
        plant = control.c2d(plant, dt, method="zoh", name="plant", inputs=plant.input_labels,
                            outputs=plant.output_labels, states=plant.state_labels)
    outputs = [*system.state_names, *actuators.names]
    inputs = [f"Q_{q}" for q in disturbances]
    if input_disturbances:
        inputs += [f"d_{name}" for name in actuators.names]
    return control.interconnect([plant, controller], inplist=inputs, inputs=inputs,
                                outlist=outputs, outputs=outputs, name=name)


def quadratic_cost(a, b, gain, state_weight, control_weight):
    r"""The matrix ``P_K`` of ``J = \int x^T Q x + F^T R F dt = x_0^T P_K x_0``.

    For ``F = -K x``: ``(A - BK)^T P + P (A - BK) + Q + K^T R K = 0``. A gain
    that does not stabilize has an infinite cost (a matrix of ``inf``).
    """
    closed = a - b @ gain
    if np.linalg.eigvals(closed).real.max() >= 0:
        return np.full_like(closed, np.inf)
    weight = state_weight + gain.T @ control_weight @ gain
    return scipy.linalg.solve_continuous_lyapunov(closed.T, -weight)


def _energy_coordinates(system):
    """``L^T`` and ``L^{-T}`` (``M = L L^T``): ``x~ = L^T x`` has ``|x~|^2 = x^T M x``.

    In these coordinates ``A~ = -L^{-1} G L^{-T}`` is skew-symmetric and the
    robust (YT) placement's eigenvector conditioning means something
    physical; in ``x = [q'; q]`` (inertias of 1e4 beside stiffnesses of
    order 1) it does not, and `control.place` returns gains a hundred times
    larger for the same poles (docs/comparison.md).
    """
    factor = np.linalg.cholesky(system.M)
    return factor.T, scipy.linalg.solve_triangular(factor, np.eye(2 * system.n), lower=True).T


def place(a, b, poles):
    """`control.place` on a column-compressed ``B``; returns ``K``.

    ``B = U_k S_k V_k^T`` (the singular values above ``1e-10 s_max``):
    placing with ``U_k S_k`` and returning ``K = V_k K_k`` gives the same
    ``A - B K`` and lets dependent actuators share a gain instead of failing.
    python-control's "convergence was not reached" warning of the YT
    iteration is silenced: the achieved poles are returned for checking.
    """
    u, singular, vt = np.linalg.svd(b, full_matrices=False)
    rank = int(np.sum(singular > 1e-10 * singular[0]))
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Convergence was not reached")
        gain = np.asarray(control.place(a, u[:, :rank] * singular[:rank], poles))
    return vt[:rank].T @ gain


def _sorted_poles(poles):
    poles = np.asarray(poles, dtype=complex)
    return poles[np.lexsort((poles.imag, np.round(np.abs(poles.imag), 9)))]


class ActuatedDesign:
    """What every design through actuators offers: its loop, on any plant.

    Subclasses provide ``name``, ``system``, ``actuators`` and
    ``controller`` (plant signals to actuator forces).
    """

    def closed_loop_on(self, system, disturbances=(), input_disturbances=False):
        """The same controller closed around another plant (say, another spin
        rate), optionally with disturbance inputs ``Q_<q>`` and ``d_<actuator>``
        (`actuated_loop`)."""
        return actuated_loop(system, self.actuators, self.controller, name=f"{self.name}_loop",
                             disturbances=disturbances, input_disturbances=input_disturbances)

    def closed_loop_matrix_on(self, system):
        """The state matrix of `closed_loop_on` (linear designs), without
        `control.interconnect`: for sweeps over many plants.

        State ``[x; controller state]``: ``[[A + B D_c S, B C_c], [B_c S, A_c]]``
        with ``S`` selecting the controller's inputs from ``x``.
        """
        if not self.is_linear:
            raise TypeError(f"{self.name} is not linear: it has no closed-loop matrix")
        _check_plant(system, self.actuators)
        a, _ = system.state_matrices("Q")
        b = self.actuators.input_matrix(system)
        controller = self.controller
        if list(controller.output_labels) != list(self.actuators.names):
            raise ValueError("the controller's outputs are not the actuators, in order")
        select = np.eye(2 * system.n)[[system.state_names.index(name)
                                       for name in controller.input_labels]]
        a_c, b_c = np.asarray(controller.A), np.asarray(controller.B)
        c_c, d_c = np.asarray(controller.C), np.asarray(controller.D)
        if controller.nstates == 0:
            return a + b @ d_c @ select
        return np.block([[a + b @ d_c @ select, b @ c_c], [b_c @ select, a_c]])

    @cached_property
    def closed_loop(self):
        """The interconnected closed loop on the design plant; outputs ``x`` and ``F``."""
        return self.closed_loop_on(self.system)


@dataclass(frozen=True, eq=False)
class StateFeedbackDesign(ActuatedDesign):
    """Full-state feedback ``F = -K x`` (`design_lqr`, `design_pole_placement`).

    Attributes
    ----------
    name : str
        ``'lqr'``, ``'pole_placement'`` or, for realized modal laws, the law.
    system : GyroscopicSystem
    actuators : Actuators
    gain : ndarray, shape (p, 2n)
        ``K``.
    requested : ndarray of complex or None
        The poles asked for (pole placement); None for LQR.
    design_time : float
        Seconds spent computing the gain.
    state_weight, control_weight, riccati : ndarray or None
        LQR's ``Q``, ``R`` and the Riccati solution ``S`` (cost
        ``x_0^T S x_0``); None for other designs.
    """

    name: str
    system: GyroscopicSystem = field(repr=False)
    actuators: Actuators = field(repr=False)
    gain: np.ndarray = field(repr=False)
    requested: np.ndarray = field(default=None, repr=False)
    design_time: float = 0.0
    state_weight: np.ndarray = field(default=None, repr=False)
    control_weight: np.ndarray = field(default=None, repr=False)
    riccati: np.ndarray = field(default=None, repr=False)

    is_linear = True
    uses_observer = False

    @cached_property
    def controller(self):
        """The static gain ``x -> F = -K x`` as a `control.StateSpace`."""
        return static_gain(-np.asarray(self.gain), self.system.state_names, self.actuators.names,
                           "controller")

    @cached_property
    def poles(self):
        """Closed-loop poles, ``eig(A - B K)``, paired with `requested` if given."""
        poles = np.linalg.eigvals(self.closed_loop_matrix_on(self.system))
        return read_only(_matched(self.requested, poles) if self.requested is not None
                         else _sorted_poles(poles))

    def pole_table(self):
        """Closed-loop poles (and the requested ones) as a `pandas.DataFrame`."""
        return pole_table(self.requested, self.poles)

    def cost(self, x0, state_weight=None, control_weight=None):
        """``J = x_0^T P_K x_0`` on the given weights (default: the design's)."""
        state_weight = self.state_weight if state_weight is None else state_weight
        control_weight = self.control_weight if control_weight is None else control_weight
        if state_weight is None or control_weight is None:
            raise ValueError("cost needs state_weight and control_weight (the design has none)")
        a, _ = self.system.state_matrices("Q")
        b = self.actuators.input_matrix(self.system)
        x0 = np.asarray(x0, dtype=float)
        return float(x0 @ quadratic_cost(a, b, self.gain, state_weight, control_weight) @ x0)


def design_lqr(system, actuators, state_weight=None, control_weight=None):
    r"""LQR on the coupled plant: ``control.lqr(A, B, Q, R)``.

    Minimizes ``J = \int x^T Q x + F^T R F dt``.

    Parameters
    ----------
    system : GyroscopicSystem
    actuators : Actuators
    state_weight : float, array_like or None
        ``Q`` (2n x 2n, symmetric positive semidefinite); a number q means
        ``q M``, the energy norm ``x^T M x`` scaled; default ``M``.
    control_weight : float, array_like or None
        ``R`` (p x p, symmetric positive definite); a number means that
        many times the identity, a vector the diagonal; default ``I``.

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
    _check_plant(system, actuators)
    q = _weight(state_weight, "state_weight", system.M, semidefinite=True)
    r = _weight(control_weight, "control_weight", np.eye(actuators.p), semidefinite=False)
    _check_controllable(modal_analysis(system), actuators)
    a, _ = system.state_matrices("Q")
    b = actuators.input_matrix(system)
    start = time.perf_counter()
    try:
        gain, riccati, _ = control.lqr(a, b, q, r)
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as error:
        raise ValueError(
            f"control.lqr failed ({error}); state_weight must make every mode visible "
            "(detectable)") from None
    elapsed = time.perf_counter() - start
    return StateFeedbackDesign(
        name="lqr", system=system, actuators=actuators, gain=read_only(np.asarray(gain)),
        design_time=elapsed, state_weight=read_only(q), control_weight=read_only(r),
        riccati=read_only(np.asarray(riccati)),
    )


def design_pole_placement(system, actuators, poles):
    """Full-state feedback placing ``eig(A - B K)`` by `control.place`.

    The placement runs in the energy coordinates ``x~ = L^T x``
    (``M = L L^T``), where YT's robustness measure is physical; the gain is
    returned for ``x``.

    Parameters
    ----------
    system : GyroscopicSystem
    actuators : Actuators
    poles : array_like of complex, shape (2n,)
        In conjugate pairs, none more often than the number of (independent)
        actuators. The comparison uses those of the modal proportional law
        (`ModalDamping.poles`), so the two meet at equal closed-loop poles.

    Returns
    -------
    StateFeedbackDesign

    Raises
    ------
    UncontrollableError, ValueError, DimensionError
        Uncontrollable modes (named); poles not in conjugate pairs, too
        many times repeated, or not 2n of them.
    """
    _check_plant(system, actuators)
    a, _ = system.state_matrices("Q")
    b = actuators.input_matrix(system)
    requested = _check_poles(poles, system.n, np.linalg.matrix_rank(b), what="actuator")
    _check_controllable(modal_analysis(system), actuators)
    start = time.perf_counter()
    to_energy, from_energy = _energy_coordinates(system)
    gain = place(to_energy @ a @ from_energy, to_energy @ b, requested) @ to_energy
    elapsed = time.perf_counter() - start
    return StateFeedbackDesign(name="pole_placement", system=system, actuators=actuators,
                               gain=read_only(gain), requested=read_only(requested),
                               design_time=elapsed)


@dataclass(frozen=True, eq=False)
class CoupledObserverDesign:
    """A full-order Luenberger observer of the coupled plant.

    ``x_hat' = A x_hat + B F + L (y - C_y x_hat)`` with the velocity
    sensors ``y = C_y x = S q'``.

    Attributes
    ----------
    system, actuators
    sensors : tuple of str
        Sensed coordinates (their velocities).
    C : ndarray, shape (m, 2n)
        ``C_y``, rows of the identity.
    L : ndarray, shape (2n, m)
        Observer gain.
    requested, achieved : ndarray of complex
        Eigenvalues of ``A - L C_y`` asked for and obtained, paired.
    design_time : float
        Seconds in `control.place`.
    """

    system: GyroscopicSystem = field(repr=False)
    actuators: Actuators = field(repr=False)
    sensors: tuple
    C: np.ndarray = field(repr=False)
    L: np.ndarray = field(repr=False)
    requested: np.ndarray = field(repr=False)
    achieved: np.ndarray = field(repr=False)
    design_time: float = 0.0

    @property
    def measurement_names(self):
        """The measured plant outputs, ``<q>_dot``."""
        return tuple(f"{name}_dot" for name in self.sensors)

    @property
    def max_pole_error(self):
        return float(np.abs(self.achieved - self.requested).max())

    def pole_table(self):
        return pole_table(self.requested, self.achieved)


def design_coupled_observer(system, actuators, sensors, poles):
    """Place ``eig(A - L C_y)`` for velocity sensors by `control.place`.

    As `design_pole_placement`, in the energy coordinates ``L^T x``.

    Parameters
    ----------
    system : GyroscopicSystem
    actuators : Actuators
        The observer is driven by their forces.
    sensors : sequence of str
        Coordinates whose velocities are measured.
    poles : array_like of complex, shape (2n,)
        The comparison uses the modal observer's (`ObserverSpec.poles`).

    Returns
    -------
    CoupledObserverDesign

    Raises
    ------
    UnobservableError, ValueError, DimensionError
        As `design_observer`.
    """
    _check_plant(system, actuators)
    modes = modal_analysis(system)
    # the modal observer's test: velocity sensors see w through C_y P = C A
    # (in free motion d/dt q = q'), so (A, C_y) and (A, C A) agree
    c_modal = sensor_matrix(modes, sensors)
    requested = _check_poles(poles, system.n, c_modal.shape[0])
    _check_observable(modes, c_modal, sensors)
    rows = [system.coordinates.index(name) for name in sensors]
    c = np.eye(2 * system.n)[rows]
    a, _ = system.state_matrices("Q")
    start = time.perf_counter()
    to_energy, from_energy = _energy_coordinates(system)
    gain = from_energy @ place((to_energy @ a @ from_energy).T, (c @ from_energy).T, requested).T
    elapsed = time.perf_counter() - start
    achieved = _matched(requested, np.linalg.eigvals(a - gain @ c))
    return CoupledObserverDesign(system=system, actuators=actuators, sensors=tuple(sensors),
                                 C=read_only(c), L=read_only(gain), requested=read_only(requested),
                                 achieved=read_only(achieved), design_time=elapsed)


@dataclass(frozen=True, eq=False)
class ObserverBasedDesign(ActuatedDesign):
    """State feedback acting on a coupled observer's estimate.

    The compensator ``x_hat' = (A - B K - L C_y) x_hat + L y``,
    ``F = -K x_hat``; by separation its closed-loop poles are those of the
    feedback and those of the observer.
    """

    feedback: StateFeedbackDesign
    observer: CoupledObserverDesign

    def __post_init__(self):
        if self.feedback.system is not self.observer.system \
                or self.feedback.actuators is not self.observer.actuators:
            raise ValueError("feedback and observer were designed for different plants")

    is_linear = True
    uses_observer = True

    @property
    def name(self):
        return f"{self.feedback.name}_observer"

    @property
    def system(self):
        return self.feedback.system

    @property
    def actuators(self):
        return self.feedback.actuators

    @property
    def design_time(self):
        return self.feedback.design_time + self.observer.design_time

    @cached_property
    def controller(self):
        """The compensator from the measured velocities to ``F``."""
        system, gain, observer = self.system, np.asarray(self.feedback.gain), self.observer
        a, _ = system.state_matrices("Q")
        b = self.actuators.input_matrix(system)
        states = [f"{name}_hat" for name in system.state_names]
        return control.ss(a - b @ gain - observer.L @ observer.C, observer.L, -gain,
                          np.zeros((self.actuators.p, len(observer.sensors))),
                          inputs=list(observer.measurement_names), states=states,
                          outputs=list(self.actuators.names), name="controller")

    @cached_property
    def poles(self):
        requested = np.concatenate([self.feedback.poles, self.observer.achieved])
        return read_only(_matched(requested, self.closed_loop.poles()))

    def pole_table(self):
        return pole_table(None, self.poles)
