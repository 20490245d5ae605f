"""Which poles count as unstable: the one definition every module uses.

A pole whose real part is at or above ``-MARGINAL_RTOL * |pole|`` is in the
closed right half-plane: on the imaginary axis to rounding (undamped: its
mode never settles) or beyond.
"""

import numpy as np

from ..types import ArrayLike, ComplexArray

__all__ = ["MARGINAL_RTOL", "unstable_poles"]

#: Relative distance from the imaginary axis under which a pole counts as on it.
MARGINAL_RTOL = 1e-9


def unstable_poles(poles: ArrayLike, rtol: float = MARGINAL_RTOL) -> ComplexArray:
    """The poles in the closed right half-plane: real part at or above
    ``-rtol * |pole|`` (on the imaginary axis to rounding, or beyond).

    Parameters
    ----------
    poles : array_like
        Complex poles, any shape.
    rtol : float
        Relative distance from the imaginary axis under which a pole counts
        as on it.

    Returns
    -------
    ndarray of complex, shape (k,)
        The unstable poles, in the order given.
    """
    poles = np.asarray(poles, dtype=complex).ravel()
    return poles[poles.real >= -rtol * np.maximum(np.abs(poles), np.finfo(float).tiny)]
