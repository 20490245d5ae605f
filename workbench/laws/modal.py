r"""Modal control laws of Sec. III: proportional damping and on-off relay.

Both act on the conjugate pairs of Eq. (5),
``xi_r' - w_r eta_r = Y_r``, ``eta_r' + w_r xi_r = Z_r``, with ``Y_r = 0``
and a force ``Z_r`` that depends on ``eta_r`` alone, so that the closed
loop stays decoupled pair by pair.
"""

from dataclasses import dataclass

import control
import numpy as np

from ..checks import as_real_array, read_only
from ..errors import ArgumentError, DimensionError

__all__ = ["ModalDamping", "RelayControl", "modal_force_names"]


def modal_force_names(n):
    """Names of the modal forces ``[Y1, Z1, ..., Yn, Zn]`` (Eq. 15)."""
    return tuple(name for r in range(1, n + 1) for name in (f"Y{r}", f"Z{r}"))


def static_gain(gain, inputs, outputs, name):
    """A static gain as a `control.StateSpace` of no fixed timebase (``dt=None``),
    so that it joins continuous and sampled loops alike."""
    return control.ss(
        [], [], [], gain, inputs=list(inputs), outputs=list(outputs), name=name, dt=None
    )


def _modal_state_names(n):
    return tuple(name for r in range(1, n + 1) for name in (f"xi{r}", f"eta{r}"))


def _nonnegative(value, name):
    """A scalar or 1-D array of finite, nonnegative numbers, read-only."""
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


def _per_mode(array, name, n):
    """Broadcast a scalar or check a per-mode array against n modes."""
    if array.ndim == 0:
        return np.full(n, float(array))
    if array.size != n:
        raise DimensionError(f"{name} has {array.size} entries; the plant has {n} modes")
    return np.array(array, dtype=float)


@dataclass(frozen=True, eq=False)
class ModalDamping:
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

    rates: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "rates", _nonnegative(self.rates, "rates"))

    name = "proportional"

    def rates_for(self, n):
        """The per-mode rates ``2 zeta_r w_r`` for n modes."""
        return _per_mode(self.rates, "rates", n)

    def gain(self, n):
        """The 2n x 2n gain ``K`` with ``[Y; Z] = K w``."""
        gain = np.zeros((2 * n, 2 * n))
        index = 2 * np.arange(n) + 1
        gain[index, index] = -self.rates_for(n)
        return gain

    def forces(self, frequencies, w):
        """Modal forces ``[Y1, Z1, ...]`` for the modal state ``w`` (Eq. 16).

        ``w`` is (2n,) or (2n, N), one column per time point.
        """
        w = np.asarray(w, dtype=float)
        n = np.size(frequencies)
        result = np.zeros_like(w)
        result[1::2] = -self.rates_for(n).reshape((n,) + (1,) * (w.ndim - 1)) * w[1::2]
        return result

    def damping_ratios(self, frequencies):
        """``zeta_r = rate_r / (2 w_r)``."""
        frequencies = np.asarray(frequencies, dtype=float)
        return self.rates_for(frequencies.size) / (2.0 * frequencies)

    def poles(self, frequencies):
        """Closed-loop poles, Eq. (17): the roots of ``s^2 + c_r s + w_r^2``.

        ``-zeta_r w_r +- i w_r sqrt(1 - zeta_r^2)`` for each mode (two real
        roots when ``zeta_r > 1``), ordered mode by mode.
        """
        frequencies = np.asarray(frequencies, dtype=float)
        rates = self.rates_for(frequencies.size)
        root = np.sqrt((rates**2 - 4 * frequencies**2).astype(complex))
        poles = np.column_stack([(-rates + root) / 2, (-rates - root) / 2]).ravel()
        return np.where(np.abs(poles.imag) > 0, poles, poles.real + 0j)

    def to_system(self, n, name="law", suffix=""):
        """The law as a static `control.StateSpace` ``w -> [Y; Z]``.

        `suffix` is appended to the input names (``"_hat"``: the law acts on
        an observer's estimate ``xi<r>_hat, eta<r>_hat``).
        """
        return static_gain(
            self.gain(n),
            [f"{name_}{suffix}" for name_ in _modal_state_names(n)],
            modal_force_names(n),
            name,
        )

    def __repr__(self):
        return f"ModalDamping(rates={self.rates.tolist()})"


@dataclass(frozen=True, eq=False)
class RelayControl:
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

    gains: np.ndarray
    deadbands: np.ndarray

    name = "relay"

    def __post_init__(self):
        object.__setattr__(self, "gains", _nonnegative(self.gains, "gains"))
        object.__setattr__(self, "deadbands", _nonnegative(self.deadbands, "deadbands"))
        if self.gains.ndim and self.deadbands.ndim and self.gains.size != self.deadbands.size:
            raise DimensionError(
                f"gains has {self.gains.size} entries but deadbands {self.deadbands.size}"
            )

    @classmethod
    def from_frequency_squared(cls, coefficients, deadbands, frequencies):
        """Gains ``k_r = c_r w_r^2``, as the paper gives them (Sec. VII.B)."""
        coefficients = _nonnegative(coefficients, "coefficients")
        frequencies = np.asarray(frequencies, dtype=float)
        return cls(
            _per_mode(coefficients, "coefficients", frequencies.size) * frequencies**2, deadbands
        )

    def gains_for(self, n):
        """Per-mode gains ``k_r``."""
        return _per_mode(self.gains, "gains", n)

    def deadbands_for(self, n):
        """Per-mode deadbands ``d_r``."""
        return _per_mode(self.deadbands, "deadbands", n)

    def relay_levels(self, eta, n):
        """``u_r`` of Eq. (19) for the values ``eta`` (n, or n x N)."""
        eta = np.asarray(eta, dtype=float)
        gains, deadbands = self.gains_for(n), self.deadbands_for(n)
        shape = (n,) + (1,) * (eta.ndim - 1)
        gains, deadbands = gains.reshape(shape), deadbands.reshape(shape)
        levels = np.where(eta > deadbands, -gains, np.where(eta < -deadbands, gains, 0.0))
        return levels + 0.0  # no negative zeros

    def forces(self, frequencies, w):
        """Modal forces ``[Y1, Z1, ...]`` for the modal state ``w``."""
        frequencies = np.asarray(frequencies, dtype=float)
        w = np.asarray(w, dtype=float)
        n = frequencies.size
        result = np.zeros_like(w)
        levels = self.relay_levels(w[1::2], n)
        result[1::2] = levels / frequencies.reshape((n,) + (1,) * (w.ndim - 1))
        return result

    def to_system(self, frequencies, name="law", suffix=""):
        """The law as a static `control.NonlinearIOSystem` ``w -> [Y; Z]``.

        `suffix` is appended to the input names, as for `ModalDamping`.
        """
        frequencies = np.array(frequencies, dtype=float)
        n = frequencies.size
        self.gains_for(n), self.deadbands_for(n)  # check the sizes now

        def output(t, x, u, params):
            return self.forces(frequencies, u)

        return control.nlsys(
            None,
            output,
            inputs=[f"{name_}{suffix}" for name_ in _modal_state_names(n)],
            outputs=list(modal_force_names(n)),
            dt=None,  # static: fits continuous and sampled loops alike
            name=name,
        )

    def __repr__(self):
        return f"RelayControl(gains={self.gains.tolist()}, deadbands={self.deadbands.tolist()})"
