"""Pole utilities shared by the designs: checks, pairing, tables, stability.

Every design of `workbench.laws` asks for poles (pole placement, the
observers) or has them (the closed loops); this module checks requested
poles, pairs achieved with requested ones, tabulates them and applies the
stability policy: poles in the closed right half-plane are refused unless
the caller allows unstable designs explicitly.
"""

import numpy as np
import pandas as pd
import scipy.optimize

from ..errors import (
    ArgumentError,
    DimensionError,
    NonFiniteError,
    NumericalError,
    UnstableDesignError,
)
from ..numerics.stability import MARGINAL_RTOL, unstable_poles

__all__ = [
    "MARGINAL_RTOL",
    "check_placed",
    "check_poles",
    "check_stable",
    "format_poles",
    "matched",
    "pole_table",
    "sorted_poles",
    "unstable_poles",
]


def check_poles(poles, n, multiplicity, what="sensor"):
    """Requested poles as a complex array, checked: 2n finite values in
    conjugate pairs, none repeated more than `multiplicity` times (the
    number of independent sensors or actuators, named by `what`)."""
    poles = np.atleast_1d(np.asarray(poles, dtype=complex))
    if poles.ndim != 1 or poles.size != 2 * n:
        raise DimensionError(f"poles has {poles.size} entries; expected 2n = {2 * n}")
    if not np.all(np.isfinite(poles)):
        raise NonFiniteError("poles must be finite")
    complex_poles = poles[poles.imag != 0]
    upper = np.sort_complex(complex_poles[complex_poles.imag > 0])
    lower = np.sort_complex(np.conj(complex_poles[complex_poles.imag < 0]))
    if upper.size != lower.size or not np.allclose(upper, lower, rtol=1e-12, atol=0):
        raise ArgumentError("poles must come in complex-conjugate pairs (a real system)")
    values, counts = np.unique(np.round(poles, 12), return_counts=True)
    if counts.max() > multiplicity:
        pole = values[np.argmax(counts)]
        raise ArgumentError(
            f"pole {format_poles([pole])} is requested {counts.max()} times; {multiplicity} "
            f"{what}(s) allow a multiplicity of at most {multiplicity}"
        )
    return poles


def format_poles(poles, limit=4):
    """``"-1+2j, -1-2j, ... (6 in all)"``: a short list for messages."""
    poles = np.asarray(poles, dtype=complex).ravel()

    def one(pole):
        return f"{pole.real:.4g}" if pole.imag == 0 else f"{pole.real:.4g}{pole.imag:+.4g}j"

    shown = ", ".join(one(pole) for pole in poles[:limit])
    return shown + (f", ... ({poles.size} in all)" if poles.size > limit else "")


def check_stable(poles, what, allow_unstable=False, rtol=MARGINAL_RTOL):
    """Refuse poles in the closed right half-plane (`UnstableDesignError`).

    Parameters
    ----------
    poles : array_like of complex
    what : str
        What the poles are of, for the message (``"observer poles"``).
    allow_unstable : bool
        Accept them (for studies of unstable cases).
    rtol : float
        `unstable_poles`'s tolerance for the imaginary axis.

    Returns
    -------
    ndarray
        The unstable poles (empty if none).
    """
    bad = unstable_poles(poles, rtol)
    if bad.size and not allow_unstable:
        on_axis = bool(np.all(bad.real <= rtol * np.maximum(np.abs(bad), 1e-300)))
        where = (
            f"on the imaginary axis (undamped: real part within {rtol:g} |pole| of 0)"
            if on_axis
            else "in the right half-plane"
        )
        raise UnstableDesignError(
            f"{what} {where}: {format_poles(bad[np.lexsort((-bad.imag, -bad.real))])}; a stable "
            "design needs every "
            "real part negative (pass allow_unstable=True, or allow_unstable = true in the "
            "design file, to study unstable designs)"
        )
    return bad


def matched(requested, achieved):
    """`achieved` reordered to pair with `requested` (least total distance)."""
    requested = np.asarray(requested, dtype=complex)
    achieved = np.asarray(achieved, dtype=complex)
    cost = np.abs(requested[:, None] - achieved[None, :])
    _, columns = scipy.optimize.linear_sum_assignment(cost)
    return achieved[columns]


def sorted_poles(poles):
    """Poles ordered by ``|imaginary part|`` (pairs together, upper first
    within a pair after the real ones of equal size)."""
    poles = np.asarray(poles, dtype=complex)
    return poles[np.lexsort((poles.imag, np.round(np.abs(poles.imag), 9)))]


def pole_table(requested, achieved):
    """Poles as a `pandas.DataFrame`: requested (if given) and achieved re/im
    columns, ``|error|``, natural frequency and damping ratio."""
    achieved = np.asarray(achieved, dtype=complex)
    frame = pd.DataFrame(
        {"achieved re": achieved.real, "achieved im": achieved.imag},
        index=pd.RangeIndex(1, achieved.size + 1, name="pole"),
    )
    if requested is not None:
        requested = np.asarray(requested, dtype=complex)
        frame.insert(0, "requested im", requested.imag)
        frame.insert(0, "requested re", requested.real)
        frame["|error|"] = np.abs(achieved - requested)
    magnitude = np.abs(achieved)
    frame["natural frequency [rad/s]"] = magnitude
    frame["damping ratio"] = -achieved.real / np.where(magnitude > 0, magnitude, 1.0)
    return frame


def check_placed(requested, achieved, what, allow_unstable=False):
    """Check what a placement achieved: finite, and stable if asked for.

    A placement that returns non-finite poles, or unstable ones where only
    stable ones were requested (`requested` None: a design that must be
    stable, such as LQR), failed numerically (`NumericalError`); its
    accuracy otherwise is reported by the design (``max_pole_error``), not
    refused.
    """
    achieved = np.asarray(achieved, dtype=complex)
    if not np.all(np.isfinite(achieved)):
        raise NumericalError(f"{what}: the design failed numerically (non-finite poles)")
    expected_stable = requested is None or not unstable_poles(requested).size
    bad = unstable_poles(achieved)
    if bad.size and expected_stable and not allow_unstable:
        error = (
            ""
            if requested is None
            else f" (largest error {np.abs(achieved - np.asarray(requested)).max():.3g})"
        )
        raise NumericalError(
            f"{what}: the design missed its poles and left {format_poles(bad)} "
            f"in the closed right half-plane{error}"
        )
    return achieved
