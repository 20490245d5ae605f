r"""Modal control laws of Sec. III, and what every modal law declares.

A modal law acts on the conjugate pairs of Eq. (5),
``xi_r' - w_r eta_r = Y_r``, ``eta_r' + w_r xi_r = Z_r``, with ``Y_r = 0``
and a force ``Z_r`` that depends on the pair's own state alone, so that the
closed loop stays decoupled pair by pair. `ModalLaw` is that contract; every
caller (the loops, the realization through actuators, the simulation, the
figures, the design files) goes through it, never through a law's class:

- `ModalLaw.forces` and `ModalLaw.force_function`: ``[Y; Z]`` from ``w``;
- `ModalLaw.is_linear`, `ModalLaw.linear_gain` and `ModalLaw.poles`: the
  gain ``K`` with ``[Y; Z] = K w`` of a linear law and its closed-loop poles;
- `ModalLaw.on_off`: the per-mode gains and deadbands of an on-off law
  (Eqs. 18-19), whose exact solution the simulation knows;
- `ModalLaw.to_system`: the law as a python-control system;
- `ModalLaw.parameters`, `ModalLaw.truncated`, `ModalLaw.summary` and the
  design-file keys (`ModalLaw.design_keys`, `ModalLaw.from_design`).

The laws themselves are registered by kind in `workbench.laws.registry`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar, cast

import numpy as np

from ..checks import as_real_array, read_only
from ..display import fmt
from ..errors import ArgumentError, ArgumentTypeError, DimensionError
from ..types import ArrayLike, BoolArray, ComplexArray, FloatArray

if TYPE_CHECKING:  # python-control is imported where a system is built
    import control

__all__ = [
    "LevelForm",
    "DesignKey",
    "ModalDamping",
    "ModalLaw",
    "OnOff",
    "RelayControl",
    "diagonal_blocks",
    "modal_force_names",
    "modal_state_names",
    "nonnegative_values",
    "per_mode",
    "pair_blocks",
    "plant_blocks",
    "relay_levels",
    "relay_scales",
    "rigid_blocks",
    "switching_values",
    "static_gain",
]


def modal_force_names(n: int) -> tuple[str, ...]:
    """Names of the modal forces ``[Y1, Z1, ..., Yn, Zn]`` (Eq. 15).

    Parameters
    ----------
    n : int
        Number of modes.

    Returns
    -------
    tuple of str
    """
    return tuple(name for r in range(1, n + 1) for name in (f"Y{r}", f"Z{r}"))


def modal_state_names(n: int) -> tuple[str, ...]:
    """Names of the modal state ``[xi1, eta1, ..., xin, etan]`` (Eq. 5).

    Parameters
    ----------
    n : int
        Number of modes.

    Returns
    -------
    tuple of str
    """
    return tuple(name for r in range(1, n + 1) for name in (f"xi{r}", f"eta{r}"))


def static_gain(
    gain: ArrayLike,
    inputs: tuple[str, ...] | list[str],
    outputs: tuple[str, ...] | list[str],
    name: str,
) -> control.StateSpace:
    """A static gain as a `control.StateSpace` of no fixed timebase.

    ``dt=None`` lets it join continuous and sampled loops alike.

    Parameters
    ----------
    gain : array_like, shape (outputs, inputs)
        ``D`` of ``y = D u``.
    inputs, outputs : sequence of str
        Signal names.
    name : str
        System name for `control.interconnect`.

    Returns
    -------
    control.StateSpace
    """
    import control

    return control.ss(
        [], [], [], gain, inputs=list(inputs), outputs=list(outputs), name=name, dt=None
    )


def diagonal_blocks(gain: FloatArray) -> FloatArray:
    """The 2 x 2 diagonal blocks ``K_r`` of a modal gain, pair by pair.

    Parameters
    ----------
    gain : ndarray, shape (2n, 2n)
        A modal gain ``K`` (``[Y; Z] = K w``).

    Returns
    -------
    ndarray, shape (n, 2, 2)
        A new array.
    """
    n = gain.shape[0] // 2
    index = np.arange(n)
    return gain.reshape(n, 2, n, 2)[index, :, index, :].copy()


def plant_blocks(frequencies: ArrayLike, blocks: ArrayLike | None = None) -> FloatArray:
    """The plant's 2 x 2 modal blocks ``A_r``, shape (n, 2, 2).

    Parameters
    ----------
    frequencies : array_like, shape (n,)
        ``w_r`` [rad/s]: Eq. (11)'s blocks ``[[0, w_r], [-w_r, 0]]``.
    blocks : array_like, shape (n, 2, 2), optional
        The general route's blocks (`ModalBasis.blocks`: ``[[sigma, omega],
        [-omega, sigma]]``, the rigid-body Jordan block ``[[0, 1], [0, 0]]``
        or ``diag(l1, l2)``); they take the place of Eq. (11)'s.

    Returns
    -------
    ndarray, shape (n, 2, 2)
        A new array.
    """
    if blocks is not None:
        return np.array(blocks, dtype=float)
    frequencies = np.asarray(frequencies, dtype=float)
    result = np.zeros((frequencies.size, 2, 2))
    result[:, 0, 1] = frequencies
    result[:, 1, 0] = -frequencies
    return result


def rigid_blocks(blocks: FloatArray) -> BoolArray:
    """Which blocks are a rigid-body mode's Jordan block ``[[0, 1], [0, 0]]``.

    Parameters
    ----------
    blocks : ndarray, shape (n, 2, 2)

    Returns
    -------
    ndarray of bool, shape (n,)
    """
    return cast(
        BoolArray,
        (blocks[:, 1, 0] == 0.0)
        & (blocks[:, 0, 1] != 0.0)
        & (blocks[:, 0, 0] == 0.0)
        & (blocks[:, 1, 1] == 0.0),
    )


def pair_blocks(
    frequencies: ArrayLike, gain: FloatArray, blocks: ArrayLike | None = None
) -> FloatArray:
    """The closed-loop 2 x 2 block of each pair, ``A_r + K_r`` (Eq. 12).

    Parameters
    ----------
    frequencies : array_like, shape (n,)
        ``w_r`` [rad/s].
    gain : ndarray, shape (2n, 2n)
        A block-diagonal modal gain ``K`` (``[Y; Z] = K w``).
    blocks : array_like, shape (n, 2, 2), optional
        The plant's general blocks (see `plant_blocks`).

    Returns
    -------
    ndarray, shape (n, 2, 2)
        ``[[0, w_r], [-w_r, 0]] + K_r``, or ``A_r + K_r``.
    """
    return plant_blocks(frequencies, blocks) + diagonal_blocks(gain)


def switching_values(w: ArrayLike, gains: FloatArray, blocks: FloatArray | None) -> FloatArray:
    """What the relay of each mode switches on, shape (n,) or (n, N).

    ``eta_r`` for an oscillatory pair (Eq. 19); for a rigid-body mode's
    Jordan block (``xi_r'' = u_r``: ``xi_r`` its displacement, ``eta_r``
    its rate) the time-optimal switching parabola
    ``s_r = xi_r + eta_r |eta_r| / (2 k_r)``: outside the deadband the relay
    drives the mode onto the parabola through the band's edge and brakes
    along it, so that it comes to rest at the edge (attitude bang-bang with
    a deadband; docs/theory.md).

    Parameters
    ----------
    w : array_like, shape (2n,) or (2n, N)
        Modal state.
    gains : ndarray, shape (n,)
        ``k_r``.
    blocks : ndarray, shape (n, 2, 2), or None
        The plant's blocks (None: Eq. 11's, all oscillatory).

    Returns
    -------
    ndarray
    """
    w = np.asarray(w, dtype=float)
    eta = w[1::2]
    if blocks is None:
        return eta
    rigid = rigid_blocks(blocks) & (gains > 0)
    if not rigid.any():
        return eta
    shape = (gains.size,) + (1,) * (w.ndim - 1)
    k = np.where(rigid, gains, 1.0).reshape(shape)
    parabola = w[0::2] + eta * np.abs(eta) / (2.0 * k)
    return np.where(rigid.reshape(shape), parabola, eta)


def relay_scales(
    frequencies: ArrayLike, gains: FloatArray, blocks: FloatArray | None
) -> FloatArray:
    """``omega_r`` of ``Z_r = u_r / omega_r``: each block's upper coupling.

    ``w_r`` for Eq. (11)'s blocks, the damped frequency for an oscillatory
    block ``[[sigma, omega], [-omega, sigma]]`` (so that ``u_r`` is the
    force on the mode's oscillator ``xi'' - 2 sigma xi' + |l|^2 xi = u``), 1
    for a rigid-body Jordan block (``xi'' = u``).

    Parameters
    ----------
    frequencies : array_like, shape (n,)
        The modes' natural frequencies ``w_r`` [rad/s].
    gains : ndarray, shape (n,)
        The relay gains per mode (a mode with gain 0 is left alone).
    blocks : ndarray, shape (n, 2, 2) or None
        The modal blocks (`ModalBasis.blocks`); None for Eq. (11)'s.

    Returns
    -------
    ndarray, shape (n,)
        ``omega_r`` per mode.

    Raises
    ------
    ArgumentError
        For a relay gain on a block of two real eigenvalues (an overdamped
        mode), which has no such coupling.
    """
    scales = plant_blocks(frequencies, blocks)[:, 0, 1]
    real = (scales == 0.0) & (gains > 0)
    if real.any():
        raise ArgumentError(
            "the relay acts on oscillatory and rigid-body modes; mode(s) "
            f"{(np.flatnonzero(real) + 1).tolist()} have two real eigenvalues (overdamped): "
            "give them gain 0"
        )
    return np.where(scales == 0.0, 1.0, scales)


def relay_levels(eta: ArrayLike, gains: FloatArray, deadbands: FloatArray) -> FloatArray:
    """``u_r`` of Eq. (19): ``-k_r`` above the deadband, ``+k_r`` below, 0 inside.

    The one statement of the on-off rule; every caller goes through it.

    Parameters
    ----------
    eta : array_like, shape (n,) or (n, N)
        ``eta_r``, one row per mode.
    gains, deadbands : ndarray, shape (n,)
        ``k_r`` and ``d_r``.

    Returns
    -------
    ndarray, the shape of `eta`
    """
    eta = np.asarray(eta, dtype=float)
    shape = (gains.size,) + (1,) * (eta.ndim - 1)
    k, d = gains.reshape(shape), deadbands.reshape(shape)
    return np.where(eta > d, -k, np.where(eta < -d, k, 0.0)) + 0.0  # no negative zeros


def nonnegative_values(value: ArrayLike, name: str) -> FloatArray:
    """A scalar or 1-D array of finite, nonnegative numbers, read-only.

    Parameters
    ----------
    value : float or array_like
        One number for all modes or one per mode.
    name : str
        The argument's name, for the messages.

    Returns
    -------
    ndarray, shape () or (n,)
        A read-only copy.

    Raises
    ------
    DimensionError
        If `value` has more than one dimension.
    ArgumentError
        If an entry is negative.
    """
    array = as_real_array(value, name, ndim=np.ndim(value))
    if array.ndim > 1:
        raise DimensionError(
            f"{name} must be a scalar or a 1-D array (one per mode); got shape {array.shape}"
        )
    negative = np.flatnonzero(array.ravel() < 0)
    if negative.size:
        where = "" if array.ndim == 0 else f" (mode {negative[0] + 1})"
        raise ArgumentError(
            f"{name} must be nonnegative; got {float(array.ravel()[negative[0]])!r}{where}"
        )
    return read_only(array)


def per_mode(array: FloatArray, name: str, n: int) -> FloatArray:
    """Broadcast a scalar, or check a per-mode array, against n modes.

    Parameters
    ----------
    array : ndarray, shape () or (n,)
        The value, one for all modes or one per mode.
    name : str
        Its name, for the message.
    n : int
        Number of modes.

    Returns
    -------
    ndarray, shape (n,)
        A new array.

    Raises
    ------
    DimensionError
        If `array` has another number of entries than `n`.
    """
    if array.ndim == 0:
        return np.full(n, float(array))
    if array.size != n:
        raise DimensionError(f"{name} has {array.size} entries; the plant has {n} modes")
    return np.array(array, dtype=float)


def _spread(values: FloatArray) -> str:
    """``"0.4"`` or ``"0.0056 to 0.07"``: the range of the nonzero values."""
    shown = values[values != 0] if np.any(values != 0) else values
    low, high = float(shown.min()), float(shown.max())
    return fmt(low) if low == high else f"{fmt(low)} to {fmt(high)}"


@dataclass(frozen=True)
class DesignKey:
    """One entry of a law's design-file table (``[laws.<name>]``).

    Attributes
    ----------
    names : tuple of str
        The key, or alternatives of which exactly one must be given
        (``("gains", "gain_coefficients")``).
    positive : bool
        The values must be positive (not only nonnegative).
    """

    names: tuple[str, ...]
    positive: bool = False


@dataclass(frozen=True)
class OnOff:
    """The per-mode structure of an on-off law, Eqs. (18)-(19).

    ``Z_r = u_r / w_r`` with ``u_r = relay_levels(eta_r, gains, deadbands)``:
    what the exact simulation solves event by event.

    Attributes
    ----------
    gains, deadbands : ndarray, shape (n,)
        ``k_r`` and ``d_r``.
    """

    gains: FloatArray
    deadbands: FloatArray


@dataclass(frozen=True, eq=False)
class LevelForm:
    """A law whose forces hold while its discrete levels do: ``W(w) = forces(levels(w))``.

    What a sampled loop needs to advance between level changes in blocks
    (numerics/held_recursion.py): the force is constant while the levels are.

    Attributes
    ----------
    levels : callable
        ``w`` of shape (2n, K) to the levels, shape (n, K) (`relay_levels`).
    forces : callable
        Levels of shape (n,) or (n, K) to ``[Y; Z]``, shape (2n,) or (2n, K).
    """

    levels: Callable[[FloatArray], FloatArray]
    forces: Callable[[FloatArray], FloatArray]


class ModalLaw(ABC):
    """What every modal law declares (see the module docstring).

    Subclasses set the class attributes `kind` (the design-file kind and
    the registry key), `name` (the comparison's design name is
    ``modal_<name>``), `title` (``"modal damping"``: "the modal damping
    law"), `is_linear`, `description` (one phrase for the report) and
    `design_keys`, and implement `forces`, `parameters`,
    `with_parameters` and `from_design`; linear laws implement
    `linear_gain`, on-off laws `on_off`.
    """

    kind: ClassVar[str]
    name: ClassVar[str]
    title: ClassVar[str]
    is_linear: ClassVar[bool]
    description: ClassVar[str]
    design_keys: ClassVar[tuple[DesignKey, ...]]

    @abstractmethod
    def forces(
        self, frequencies: ArrayLike, w: ArrayLike, *, blocks: ArrayLike | None = None
    ) -> FloatArray:
        """Modal forces ``[Y1, Z1, ...]`` for the modal state `w`.

        Parameters
        ----------
        frequencies : array_like, shape (n,)
            The plant's natural frequencies ``w_r`` [rad/s].
        w : array_like, shape (2n,) or (2n, N)
            Modal state, one column per time point.
        blocks : array_like, shape (n, 2, 2), optional
            The plant's general modal blocks (`ModalBasis.blocks`; None:
            Eq. 11's of `frequencies`).

        Returns
        -------
        ndarray, the shape of `w`
        """

    @abstractmethod
    def parameters(self, n: int) -> dict[str, FloatArray]:
        """The law's per-mode parameters by name, for n modes.

        Parameters
        ----------
        n : int
            Number of modes.

        Returns
        -------
        dict
            Name (``"rates"``, ``"gains"``, ...) to an array of shape (n,).
        """

    @abstractmethod
    def with_parameters(self, values: Mapping[str, FloatArray]) -> ModalLaw:
        """The same kind of law with these per-mode parameters.

        Parameters
        ----------
        values : mapping
            As `parameters` returns them.

        Returns
        -------
        ModalLaw
        """

    @classmethod
    @abstractmethod
    def from_design(cls, values: Mapping[str, ArrayLike], frequencies: FloatArray) -> ModalLaw:
        """The law from its design-file values (checked by the reader).

        Parameters
        ----------
        values : mapping
            Key of `design_keys` to a number or one number per mode.
        frequencies : ndarray, shape (n,)
            The plant's natural frequencies [rad/s].

        Returns
        -------
        ModalLaw
        """

    #: Which parameter a mode left uncontrolled sets to zero (`truncated`).
    control_parameter: ClassVar[str]

    def linear_gain(self, frequencies: ArrayLike, *, blocks: ArrayLike | None = None) -> FloatArray:
        """The 2n x 2n block-diagonal gain ``K`` with ``[Y; Z] = K w``.

        Parameters
        ----------
        frequencies : array_like, shape (n,)
            Natural frequencies [rad/s].
        blocks : array_like, shape (n, 2, 2), optional
            The plant's general modal blocks (`ModalBasis.blocks`; None:
            Eq. 11's of `frequencies`).

        Returns
        -------
        ndarray, shape (2n, 2n)

        Raises
        ------
        ArgumentTypeError
            For a law that is not linear.
        """
        raise ArgumentTypeError(f"a {self.name} law is not linear: it has no gain matrix")

    def on_off(self, n: int) -> OnOff | None:
        """The on-off structure of Eqs. (18)-(19), or None for other laws.

        Parameters
        ----------
        n : int
            Number of modes.

        Returns
        -------
        OnOff or None
        """
        return None

    def band_for(self, n: int) -> FloatArray | None:
        """The band the law itself holds each mode in, or None.

        An on-off law's deadbands; a continuous law has none (a settling band
        must then be given).

        Parameters
        ----------
        n : int
            Number of modes.

        Returns
        -------
        ndarray, shape (n,), or None
        """
        structure = self.on_off(n)
        return None if structure is None else structure.deadbands

    def switching_levels(
        self, frequencies: ArrayLike, w: ArrayLike, *, blocks: ArrayLike | None = None
    ) -> FloatArray | None:
        """The per-mode levels of a switching law (``u_r``), or None.

        Parameters
        ----------
        frequencies : array_like, shape (n,)
            Natural frequencies [rad/s].
        w : array_like, shape (2n,) or (2n, N)
            Modal state.
        blocks : array_like, shape (n, 2, 2), optional
            The plant's general modal blocks (`ModalBasis.blocks`; None:
            Eq. 11's of `frequencies`).

        Returns
        -------
        ndarray, shape (n,) or (n, N), or None
        """
        form = self.level_form(frequencies, blocks=blocks)
        return None if form is None else form.levels(np.asarray(w, dtype=float))

    def poles(self, frequencies: ArrayLike, *, blocks: ArrayLike | None = None) -> ComplexArray:
        """Closed-loop poles on the decoupled modal plant, mode by mode.

        The eigenvalues of each pair's block ``A_r + K_r`` (Eq. 17 for
        proportional damping), the upper one first.

        Parameters
        ----------
        frequencies : array_like, shape (n,)
            Natural frequencies [rad/s].
        blocks : array_like, shape (n, 2, 2), optional
            The plant's general modal blocks (`ModalBasis.blocks`; None:
            Eq. 11's of `frequencies`).

        Returns
        -------
        ndarray of complex, shape (2n,)

        Raises
        ------
        ArgumentTypeError
            For a law that is not linear.
        """
        closed = pair_blocks(frequencies, self.linear_gain(frequencies, blocks=blocks), blocks)
        half_trace = 0.5 * (closed[:, 0, 0] + closed[:, 1, 1])
        determinant = closed[:, 0, 0] * closed[:, 1, 1] - closed[:, 0, 1] * closed[:, 1, 0]
        root = np.sqrt((half_trace**2 - determinant).astype(complex))
        poles = np.column_stack([half_trace + root, half_trace - root]).ravel()
        return np.where(np.abs(poles.imag) > 0, poles, poles.real + 0j)

    def fastest_rate(self, frequencies: ArrayLike, *, blocks: ArrayLike | None = None) -> float:
        """The largest ``|eigenvalue|`` of the loop's linear part [rad/s].

        Parameters
        ----------
        frequencies : array_like, shape (n,)
            Natural frequencies [rad/s].
        blocks : array_like, shape (n, 2, 2), optional
            The plant's general modal blocks (`ModalBasis.blocks`; None:
            Eq. 11's of `frequencies`).

        Returns
        -------
        float
        """
        rate = float(np.max(frequencies))
        if self.is_linear:
            rate = max(rate, float(np.abs(self.poles(frequencies, blocks=blocks)).max()))
        return rate

    def force_function(
        self, frequencies: ArrayLike, *, blocks: ArrayLike | None = None
    ) -> Callable[[FloatArray], FloatArray]:
        """``w -> [Y; Z]`` on plain arrays, with the law's constants taken out.

        For loops that call the law once per sample.

        Parameters
        ----------
        frequencies : array_like, shape (n,)
            Natural frequencies [rad/s].
        blocks : array_like, shape (n, 2, 2), optional
            The plant's general modal blocks (`ModalBasis.blocks`; None:
            Eq. 11's of `frequencies`).

        Returns
        -------
        callable
        """
        frequencies = np.array(frequencies, dtype=float)
        if self.is_linear:
            gain = self.linear_gain(frequencies, blocks=blocks)
            return lambda w: gain @ w
        form = self.level_form(frequencies, blocks=blocks)
        if form is None:
            return lambda w: self.forces(frequencies, w, blocks=blocks)
        return lambda w: form.forces(form.levels(w))

    def level_form(
        self, frequencies: ArrayLike, *, blocks: ArrayLike | None = None
    ) -> LevelForm | None:
        """The law as discrete levels and the forces they hold, or None.

        An on-off law (`on_off`): levels ``u_r`` of Eq. (19) on
        `switching_values`, forces ``Z_r = u_r / omega_r`` (`relay_scales`).
        None for a linear law or one whose forces are not piecewise constant.

        Parameters
        ----------
        frequencies : array_like, shape (n,)
            Natural frequencies [rad/s].
        blocks : array_like, shape (n, 2, 2), optional
            The plant's general modal blocks (`ModalBasis.blocks`; None:
            Eq. 11's of `frequencies`).

        Returns
        -------
        LevelForm or None
        """
        frequencies = np.array(frequencies, dtype=float)
        n = frequencies.size
        structure = None if self.is_linear else self.on_off(n)
        if structure is None:
            return None
        gains, deadbands = structure.gains, structure.deadbands
        plant = None if blocks is None else plant_blocks(frequencies, blocks)
        scales = frequencies if plant is None else relay_scales(frequencies, gains, plant)

        def levels(w: FloatArray) -> FloatArray:
            return relay_levels(switching_values(w, gains, plant), gains, deadbands)

        def forces(level: FloatArray) -> FloatArray:
            result = np.zeros((2 * n,) + level.shape[1:])
            result[1::2] = level / scales.reshape((n,) + (1,) * (level.ndim - 1))
            return result

        return LevelForm(levels=levels, forces=forces)

    def to_system(
        self,
        frequencies: ArrayLike,
        name: str = "law",
        suffix: str = "",
        *,
        blocks: ArrayLike | None = None,
    ) -> control.InputOutputSystem:
        """The law as a static python-control system ``w -> [Y; Z]``.

        A `control.StateSpace` for a linear law, a `control.NonlinearIOSystem`
        otherwise; no fixed timebase, so that it fits continuous and sampled
        loops alike.

        Parameters
        ----------
        frequencies : array_like, shape (n,)
            Natural frequencies [rad/s].
        name : str
            System name.
        suffix : str
            Appended to the input names (``"_hat"``: the law acts on an
            observer's estimate ``xi<r>_hat, eta<r>_hat``).
        blocks : array_like, shape (n, 2, 2), optional
            The plant's general modal blocks (`ModalBasis.blocks`; None:
            Eq. 11's of `frequencies`).

        Returns
        -------
        control.InputOutputSystem
        """
        frequencies = np.array(frequencies, dtype=float)
        n = frequencies.size
        inputs = [f"{state}{suffix}" for state in modal_state_names(n)]
        if self.is_linear:
            gain = self.linear_gain(frequencies, blocks=blocks)
            return static_gain(gain, inputs, modal_force_names(n), name)
        self.parameters(n)  # check the sizes now
        force = self.force_function(frequencies, blocks=blocks)

        def output(t: float, x: FloatArray, u: FloatArray, params: dict) -> FloatArray:
            return force(np.asarray(u, dtype=float))

        import control

        return control.nlsys(
            None,
            output,
            inputs=inputs,
            outputs=list(modal_force_names(n)),
            dt=None,
            name=name,
        )

    def truncated(self, keep: BoolArray) -> ModalLaw:
        """The law with the modes not in `keep` left uncontrolled.

        Parameters
        ----------
        keep : ndarray of bool, shape (n,)
            The modes the law still controls.

        Returns
        -------
        ModalLaw
            Itself if every mode is kept.
        """
        if np.all(keep):
            return self
        values = self.parameters(keep.size)
        values[self.control_parameter] = np.where(keep, values[self.control_parameter], 0.0)
        return self.with_parameters(values)

    def summary(self, n: int) -> str:
        """``"proportional, rates 0.4"``: the law and its parameters' ranges.

        Parameters
        ----------
        n : int
            Number of modes.

        Returns
        -------
        str
        """
        values = self.parameters(n)
        return ", ".join([self.name, *(f"{key} {_spread(v)}" for key, v in values.items())])

    def __repr__(self) -> str:
        fields = ", ".join(
            f"{key}={np.asarray(getattr(self, key)).tolist()}" for key in self._fields()
        )
        return f"{type(self).__name__}({fields})"

    def _fields(self) -> tuple[str, ...]:
        return tuple(self.__dataclass_fields__)  # type: ignore[attr-defined]


@dataclass(frozen=True, eq=False, repr=False)
class ModalDamping(ModalLaw):
    r"""Proportional modal control, Eq. (16): artificial damping.

    ``Y_r = 0``, ``Z_r = -(2 zeta_r w_r) eta_r``: each pair becomes
    ``[[0, w_r], [-w_r, -2 zeta_r w_r]]``, with poles
    ``-zeta_r w_r +- i w_r sqrt(1 - zeta_r^2)`` (Eq. 17; the print's
    ``w_dr = (1 - zeta_r^2)^{1/2} w_r^2`` is a misprint for ``w_r``).

    Parameters
    ----------
    rates : float or array_like
        The products ``2 zeta_r w_r`` [1/s], one for all modes or one per
        mode; 0 leaves a mode uncontrolled.

    Examples
    --------
    >>> import numpy as np
    >>> from workbench import ModalDamping
    >>> ModalDamping(0.4).rates_for(3)
    array([0.4, 0.4, 0.4])
    """

    rates: FloatArray

    kind: ClassVar[str] = "modal_damping"
    name: ClassVar[str] = "proportional"
    title: ClassVar[str] = "modal damping"
    is_linear: ClassVar[bool] = True
    description: ClassVar[str] = "proportional modal damping (Eq. 16)"
    design_keys: ClassVar[tuple[DesignKey, ...]] = (DesignKey(("rates",)),)
    control_parameter: ClassVar[str] = "rates"

    def __post_init__(self) -> None:
        object.__setattr__(self, "rates", nonnegative_values(self.rates, "rates"))

    @classmethod
    def from_design(cls, values: Mapping[str, ArrayLike], frequencies: FloatArray) -> ModalDamping:
        """The law of ``[laws.<name>] kind = "modal_damping"``.

        Parameters
        ----------
        values : mapping
            ``rates``.
        frequencies : ndarray, shape (n,)
            Natural frequencies [rad/s] (not used).

        Returns
        -------
        ModalDamping
        """
        return cls(cast(FloatArray, values["rates"]))  # __post_init__ checks and converts

    def rates_for(self, n: int) -> FloatArray:
        """The per-mode rates ``2 zeta_r w_r`` for n modes.

        Parameters
        ----------
        n : int
            Number of modes.

        Returns
        -------
        ndarray, shape (n,)
        """
        return per_mode(self.rates, "rates", n)

    def parameters(self, n: int) -> dict[str, FloatArray]:
        """``{"rates": ...}`` for n modes.

        Parameters
        ----------
        n : int
            Number of modes.

        Returns
        -------
        dict
        """
        return {"rates": self.rates_for(n)}

    def with_parameters(self, values: Mapping[str, FloatArray]) -> ModalDamping:
        """Proportional damping at these rates.

        Parameters
        ----------
        values : mapping
            ``{"rates": ...}``.

        Returns
        -------
        ModalDamping
        """
        return ModalDamping(values["rates"])

    def gain(self, n: int) -> FloatArray:
        """The 2n x 2n gain ``K`` with ``[Y; Z] = K w``.

        Parameters
        ----------
        n : int
            Number of modes.

        Returns
        -------
        ndarray, shape (2n, 2n)
        """
        gain = np.zeros((2 * n, 2 * n))
        index = 2 * np.arange(n) + 1
        gain[index, index] = -self.rates_for(n)
        return gain

    def linear_gain(self, frequencies: ArrayLike, *, blocks: ArrayLike | None = None) -> FloatArray:
        """`gain` for the plant of these frequencies: the rate adds to each
        block's decay, whatever the block.

        Parameters
        ----------
        frequencies : array_like, shape (n,)
            Natural frequencies [rad/s].
        blocks : array_like, shape (n, 2, 2), optional
            The plant's general modal blocks (`ModalBasis.blocks`; None:
            Eq. 11's of `frequencies`).

        Returns
        -------
        ndarray, shape (2n, 2n)
        """
        return self.gain(np.size(frequencies))

    def forces(
        self, frequencies: ArrayLike, w: ArrayLike, *, blocks: ArrayLike | None = None
    ) -> FloatArray:
        """Modal forces ``[Y1, Z1, ...]`` for the modal state `w` (Eq. 16).

        Parameters
        ----------
        frequencies : array_like, shape (n,)
            Natural frequencies [rad/s].
        w : array_like, shape (2n,) or (2n, N)
            Modal state, one column per time point.
        blocks : array_like, shape (n, 2, 2), optional
            The plant's general modal blocks (`ModalBasis.blocks`; None:
            Eq. 11's of `frequencies`).

        Returns
        -------
        ndarray, the shape of `w`
        """
        w = np.asarray(w, dtype=float)
        n = np.size(frequencies)
        result = np.zeros_like(w)
        result[1::2] = -self.rates_for(n).reshape((n,) + (1,) * (w.ndim - 1)) * w[1::2]
        return result

    def damping_ratios(self, frequencies: ArrayLike) -> FloatArray:
        """``zeta_r = rate_r / (2 w_r)``.

        Parameters
        ----------
        frequencies : array_like, shape (n,)
            Natural frequencies [rad/s].

        Returns
        -------
        ndarray, shape (n,)
        """
        frequencies = np.asarray(frequencies, dtype=float)
        return self.rates_for(frequencies.size) / (2.0 * frequencies)

    def poles(self, frequencies: ArrayLike, *, blocks: ArrayLike | None = None) -> ComplexArray:
        """Closed-loop poles, Eq. (17): the roots of ``s^2 + c_r s + w_r^2``.

        ``-zeta_r w_r +- i w_r sqrt(1 - zeta_r^2)`` for each mode (two real
        roots when ``zeta_r > 1``), ordered mode by mode; on general blocks
        the eigenvalues of ``A_r + K_r``.

        Parameters
        ----------
        frequencies : array_like, shape (n,)
            Natural frequencies [rad/s].
        blocks : array_like, shape (n, 2, 2), optional
            The plant's general modal blocks (`ModalBasis.blocks`; None:
            Eq. 11's of `frequencies`).

        Returns
        -------
        ndarray of complex, shape (2n,)
        """
        if blocks is not None:
            return super().poles(frequencies, blocks=blocks)
        frequencies = np.asarray(frequencies, dtype=float)
        rates = self.rates_for(frequencies.size)
        root = np.sqrt((rates**2 - 4 * frequencies**2).astype(complex))
        poles = np.column_stack([(-rates + root) / 2, (-rates - root) / 2]).ravel()
        return np.where(np.abs(poles.imag) > 0, poles, poles.real + 0j)


@dataclass(frozen=True, eq=False, repr=False)
class RelayControl(ModalLaw):
    r"""On-off modal control with deadband, Eqs. (18)-(19).

    ``Y_r = 0``, ``Z_r = u_r / w_r`` with ``u_r = -k_r`` for
    ``eta_r > d_r``, ``0`` for ``|eta_r| <= d_r`` and ``+k_r`` for
    ``eta_r < -d_r``.

    Parameters
    ----------
    gains : float or array_like
        ``k_r >= 0``, one for all modes or one per mode; 0 leaves a mode
        uncontrolled.
    deadbands : float or array_like
        ``d_r >= 0``, one for all modes or one per mode.

    Examples
    --------
    >>> from workbench import RelayControl
    >>> law = RelayControl([0.1, 0.0], 0.001)
    >>> law.forces([2.0, 3.0], [0.5, 0.002, 0.2, 0.7])  # [Y1, Z1, Y2, Z2]
    array([ 0.  , -0.05,  0.  ,  0.  ])
    """

    gains: FloatArray
    deadbands: FloatArray

    kind: ClassVar[str] = "relay"
    name: ClassVar[str] = "relay"
    title: ClassVar[str] = "relay"
    is_linear: ClassVar[bool] = False
    description: ClassVar[str] = "on-off relay control with deadband (Eqs. 18-19)"
    design_keys: ClassVar[tuple[DesignKey, ...]] = (
        DesignKey(("gains", "gain_coefficients")),
        DesignKey(("deadbands",)),
    )
    control_parameter: ClassVar[str] = "gains"

    def __post_init__(self) -> None:
        object.__setattr__(self, "gains", nonnegative_values(self.gains, "gains"))
        object.__setattr__(self, "deadbands", nonnegative_values(self.deadbands, "deadbands"))
        if self.gains.ndim and self.deadbands.ndim and self.gains.size != self.deadbands.size:
            raise DimensionError(
                f"gains has {self.gains.size} entries but deadbands {self.deadbands.size}"
            )

    @classmethod
    def from_frequency_squared(
        cls, coefficients: ArrayLike, deadbands: ArrayLike, frequencies: ArrayLike
    ) -> RelayControl:
        """Gains ``k_r = c_r w_r^2``, as the paper gives them (Sec. VII.B).

        Parameters
        ----------
        coefficients : float or array_like
            ``c_r >= 0``, one for all modes or one per mode.
        deadbands : float or array_like
            ``d_r >= 0``.
        frequencies : array_like, shape (n,)
            Natural frequencies [rad/s].

        Returns
        -------
        RelayControl
        """
        checked = nonnegative_values(coefficients, "coefficients")
        frequencies = np.asarray(frequencies, dtype=float)
        gains = per_mode(checked, "coefficients", frequencies.size) * frequencies**2
        return cls(gains, cast(FloatArray, deadbands))  # __post_init__ checks and converts

    @classmethod
    def from_design(cls, values: Mapping[str, ArrayLike], frequencies: FloatArray) -> RelayControl:
        """The law of ``[laws.<name>] kind = "relay"``.

        Parameters
        ----------
        values : mapping
            ``gains`` (or ``gain_coefficients``, ``k_r = c_r w_r^2``) and
            ``deadbands``.
        frequencies : ndarray, shape (n,)
            Natural frequencies [rad/s].

        Returns
        -------
        RelayControl
        """
        if "gains" in values:  # __post_init__ checks and converts
            return cls(cast(FloatArray, values["gains"]), cast(FloatArray, values["deadbands"]))
        return cls.from_frequency_squared(
            values["gain_coefficients"], values["deadbands"], frequencies
        )

    def gains_for(self, n: int) -> FloatArray:
        """Per-mode gains ``k_r``.

        Parameters
        ----------
        n : int
            Number of modes.

        Returns
        -------
        ndarray, shape (n,)
        """
        return per_mode(self.gains, "gains", n)

    def deadbands_for(self, n: int) -> FloatArray:
        """Per-mode deadbands ``d_r``.

        Parameters
        ----------
        n : int
            Number of modes.

        Returns
        -------
        ndarray, shape (n,)
        """
        return per_mode(self.deadbands, "deadbands", n)

    def parameters(self, n: int) -> dict[str, FloatArray]:
        """``{"gains": ..., "deadbands": ...}`` for n modes.

        Parameters
        ----------
        n : int
            Number of modes.

        Returns
        -------
        dict
        """
        return {"gains": self.gains_for(n), "deadbands": self.deadbands_for(n)}

    def with_parameters(self, values: Mapping[str, FloatArray]) -> RelayControl:
        """A relay with these gains and deadbands.

        Parameters
        ----------
        values : mapping
            ``{"gains": ..., "deadbands": ...}``.

        Returns
        -------
        RelayControl
        """
        return RelayControl(values["gains"], values["deadbands"])

    def on_off(self, n: int) -> OnOff:
        """The gains and deadbands of Eqs. (18)-(19) for n modes.

        Parameters
        ----------
        n : int
            Number of modes.

        Returns
        -------
        OnOff
        """
        return OnOff(self.gains_for(n), self.deadbands_for(n))

    def relay_levels(self, eta: ArrayLike, n: int) -> FloatArray:
        """``u_r`` of Eq. (19) for the values ``eta`` (n, or n x N).

        Parameters
        ----------
        eta : array_like, shape (n,) or (n, N)
            ``eta_r``, one row per mode.
        n : int
            Number of modes.

        Returns
        -------
        ndarray, the shape of `eta`
        """
        return relay_levels(eta, self.gains_for(n), self.deadbands_for(n))

    def forces(
        self, frequencies: ArrayLike, w: ArrayLike, *, blocks: ArrayLike | None = None
    ) -> FloatArray:
        """Modal forces ``[Y1, Z1, ...]`` for the modal state `w` (Eq. 18).

        Parameters
        ----------
        frequencies : array_like, shape (n,)
            Natural frequencies [rad/s].
        w : array_like, shape (2n,) or (2n, N)
            Modal state, one column per time point.
        blocks : array_like, shape (n, 2, 2), optional
            The plant's general modal blocks (`ModalBasis.blocks`; None:
            Eq. 11's of `frequencies`).

        Returns
        -------
        ndarray, the shape of `w`
        """
        return self.force_function(frequencies, blocks=blocks)(np.asarray(w, dtype=float))
