"""Pole utilities shared by the designs: checks, pairing, tables, stability.

Every design of `workbench.laws` asks for poles (pole placement, the
observers) or has them (the closed loops); this module checks requested
poles, pairs achieved with requested ones, tabulates them and applies the
stability policy: poles in the closed right half-plane are refused unless
the caller allows unstable designs explicitly.
"""

from __future__ import annotations

import numbers
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg
import scipy.linalg.lapack

from ..checks import described
from ..errors import (
    ArgumentError,
    ArgumentTypeError,
    DimensionError,
    NonFiniteError,
    NumericalError,
    UnstableDesignError,
)
from ..numerics.stability import MARGINAL_RTOL, unstable_poles
from ..types import ArrayLike, ComplexArray, FloatArray, IntArray

if TYPE_CHECKING:  # pandas is imported where a table is made
    import pandas as pd

__all__ = [
    "MARGINAL_RTOL",
    "check_placed",
    "check_poles",
    "check_stable",
    "format_poles",
    "matched",
    "pole_table",
    "similarity_poles",
    "sorted_poles",
    "unstable_poles",
]


def check_poles(poles: ArrayLike, n: int, multiplicity: int, what: str = "sensor") -> ComplexArray:
    """Requested poles as a complex array, checked: 2n finite values in
    conjugate pairs, none repeated more than `multiplicity` times (the
    number of independent sensors or actuators, named by `what`).

    Parameters
    ----------
    poles : array_like of complex, shape (2n,)
        The requested poles.
    n : int
        Number of modes.
    multiplicity : int
        How often one pole may be requested: the number of independent
        sensors or actuators.
    what : str
        ``"sensor"`` or ``"actuator"``, for the message.

    Returns
    -------
    ndarray of complex, shape (2n,)

    Raises
    ------
    DimensionError, NonFiniteError, ArgumentError
        Not 2n poles; a pole not finite; poles not in conjugate pairs, or
        one repeated more than `multiplicity` times.
    """
    poles = _complex_array(poles)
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


def _complex_array(poles: object) -> ComplexArray:
    """`poles` as a 1-D complex array, refusing what is not numbers: strings
    (numpy would parse ``"1+2j"``), bytes, booleans, None and other objects."""
    if isinstance(poles, (str, bytes)) or poles is None:
        raise ArgumentTypeError(f"poles must be an array of numbers; got {described(poles)}")
    try:
        raw = np.asarray(poles)
    except (TypeError, ValueError):
        raise ArgumentTypeError(
            f"poles must be an array of numbers (a list of complex); got {described(poles)}"
        ) from None
    if raw.dtype.kind == "O":
        wrong = [v for v in raw.flat if not _is_number(v)][:1]
        if wrong:
            got = f"got {described(poles)}" if raw.ndim == 0 else f"it holds {described(wrong[0])}"
            raise ArgumentTypeError(f"poles must be an array of numbers; {got}")
    elif raw.dtype.kind not in "iufc":
        kind = {"U": "strings", "S": "bytes", "b": "booleans"}.get(raw.dtype.kind, raw.dtype.name)
        first = f" ({described(raw.flat[0].item())} first)" if raw.size else ""
        raise ArgumentTypeError(f"poles must be an array of numbers; got {kind}{first}")
    try:
        return np.atleast_1d(raw.astype(complex))
    except OverflowError:
        raise NonFiniteError("poles holds a number too large for a float") from None
    except (TypeError, ValueError):
        raise ArgumentTypeError(
            f"poles must be an array of numbers (a list of complex); got {described(poles)}"
        ) from None


def _is_number(value: object) -> bool:
    """A Python or numpy number, not a bool."""
    return isinstance(value, (numbers.Number, np.number)) and not isinstance(
        value, (bool, np.bool_)
    )


def format_poles(poles: ArrayLike, limit: int = 4) -> str:
    """``"-1+2j, -1-2j, ... (6 in all)"``: a short list for messages.

    Parameters
    ----------
    poles : array_like of complex
        The poles to list.
    limit : int
        How many are shown.

    Returns
    -------
    str
    """
    poles = np.asarray(poles, dtype=complex).ravel()

    def one(pole: complex) -> str:
        return f"{pole.real:.4g}" if pole.imag == 0 else f"{pole.real:.4g}{pole.imag:+.4g}j"

    shown = ", ".join(one(pole) for pole in poles[:limit])
    return shown + (f", ... ({poles.size} in all)" if poles.size > limit else "")


def check_stable(
    poles: ArrayLike, what: str, allow_unstable: bool = False, rtol: float = MARGINAL_RTOL
) -> ComplexArray:
    """Refuse poles in the closed right half-plane (`UnstableDesignError`).

    Parameters
    ----------
    poles : array_like of complex
        The poles checked.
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


def matched(requested: ArrayLike, achieved: ArrayLike) -> ComplexArray:
    """`achieved` reordered to pair with `requested` (least total distance).

    Parameters
    ----------
    requested, achieved : array_like of complex, shape (N,)
        The poles asked for and those obtained.

    Returns
    -------
    ndarray of complex, shape (N,)
        `achieved`, reordered.
    """
    requested = np.asarray(requested, dtype=complex)
    achieved = np.asarray(achieved, dtype=complex)
    cost = np.abs(requested[:, None] - achieved[None, :])
    import scipy.optimize  # here: reading a design file need not import it

    _, columns = scipy.optimize.linear_sum_assignment(cost)
    return achieved[columns]


def sorted_poles(poles: ArrayLike) -> ComplexArray:
    """Poles ordered by ``|imaginary part|`` (pairs together, upper first
    within a pair after the real ones of equal size).

    Parameters
    ----------
    poles : array_like of complex
        The poles to order.

    Returns
    -------
    ndarray of complex
    """
    poles = np.asarray(poles, dtype=complex)
    return poles[np.lexsort((poles.imag, np.round(np.abs(poles.imag), 9)))]


def pole_table(requested: ArrayLike | None, achieved: ArrayLike) -> pd.DataFrame:
    """Poles as a `pandas.DataFrame`: requested (if given) and achieved re/im
    columns, ``|error|``, natural frequency and damping ratio.

    Parameters
    ----------
    requested : array_like of complex, or None
        The poles asked for, paired with `achieved` (None: none asked for).
    achieved : array_like of complex
        The poles obtained.

    Returns
    -------
    pandas.DataFrame
        One row per pole, indexed from 1.
    """
    achieved = np.asarray(achieved, dtype=complex)
    import pandas as pd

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


def check_placed(
    requested: ArrayLike | None, achieved: ArrayLike, what: str, allow_unstable: bool = False
) -> ComplexArray:
    """Check what a placement achieved: finite, and stable if asked for.

    A placement that returns non-finite poles, or unstable ones where only
    stable ones were requested (`requested` None: a design that must be
    stable, such as LQR), failed numerically (`NumericalError`); its
    accuracy otherwise is reported by the design (``max_pole_error``), not
    refused.

    Parameters
    ----------
    requested : array_like of complex, or None
        The poles asked for, paired with `achieved`; None for a design that
        must be stable.
    achieved : array_like of complex
        The poles obtained.
    what : str
        The design, for the messages.
    allow_unstable : bool
        Accept achieved poles in the closed right half-plane.

    Returns
    -------
    ndarray of complex
        `achieved` as a complex array.

    Raises
    ------
    NumericalError
        Non-finite poles, or unstable ones where stable ones were expected.
    """
    achieved = np.asarray(achieved, dtype=complex)
    if not np.all(np.isfinite(achieved)):
        raise NumericalError(f"{what}: the design failed numerically (non-finite poles)")
    expected_stable = requested is None or not unstable_poles(requested).size
    bad = unstable_poles(achieved)
    if bad.size and expected_stable and not allow_unstable:
        if requested is None:
            raise NumericalError(
                f"{what}: the closed loop has {format_poles(bad)} in the closed right "
                f"half-plane (real part at or above -{MARGINAL_RTOL:.0e} |pole|: undamped to "
                "rounding, or unstable)"
            )
        error = np.abs(achieved - np.asarray(requested)).max()
        raise NumericalError(
            f"{what}: the design missed its poles and left {format_poles(bad)} "
            f"in the closed right half-plane (largest error {error:.3g})"
        )
    return achieved


def _pair_blocks(matrix: FloatArray, placed: ComplexArray) -> ComplexArray:
    """The 2 x 2 diagonal blocks of `matrix` in the complex basis of `placed`.

    Rows ``2r, 2r + 1`` hold a mode's poles (`gains.ModalPlacement`): a
    complex pair ``lambda, conj(lambda)`` in real form, brought to
    ``diag(lambda, conj(lambda))`` by ``Q = [[1, 1], [-i, i]] / sqrt 2``
    (``Q^H [[a, -b], [b, a]] Q = diag(a + ib, a - ib)``), or two real poles
    (``Q = I``). Returns the blocks ``Q^H M_rr Q``, shape (n, 2, 2).
    """
    size = matrix.shape[0]
    index = np.arange(0, size, 2)
    blocks = np.empty((index.size, 2, 2), dtype=complex)
    for row in range(2):
        for column in range(2):
            blocks[:, row, column] = matrix[index + row, index + column]
    pair = placed[index].imag > 0
    q = np.array([[1.0, 1.0], [-1j, 1j]]) * np.sqrt(0.5)
    blocks[pair] = q.conj().T @ blocks[pair] @ q
    return blocks


def _check_rounding(
    matrix: FloatArray,
    left: FloatArray,
    factor: tuple[FloatArray, IntArray],
    row_sums: FloatArray,
) -> FloatArray:
    """The rounding of `similarity_poles`' check itself, row by row:
    ``2 N eps ||Z^{-1}||_inf ((|Z| |A0|)_c + ||Z||_inf max_c sum |E_c|)``."""
    size = matrix.shape[0]
    gamma = 2.0 * size * np.finfo(float).eps
    left_norm = np.abs(left).sum(axis=1).max()
    rcond, _ = scipy.linalg.lapack.dgecon(factor[0], left_norm, norm="I")
    inverse_norm = 1.0 / max(rcond * left_norm, np.finfo(float).tiny)
    products = np.abs(left) @ np.abs(matrix).sum(axis=1)
    return gamma * inverse_norm * (products + left_norm * row_sums.max())


def similarity_poles(
    matrix: FloatArray,
    left: FloatArray,
    factor: tuple[FloatArray, IntArray],
    placed: ComplexArray,
) -> tuple[ComplexArray, FloatArray] | tuple[None, None]:
    r"""Eigenvalues of `matrix` and a bound on their error, by similarity.

    A placement that knows the left eigenvectors it built (`left` = ``Z``,
    real; `placed` the pole of each row, as `gains.ModalPlacement`) checks
    the matrix it produced without an eigenvalue solver: ``T = Z A0 Z^{-1}
    = Lambda + E`` with ``E = (Z A0 - Lambda Z) Z^{-1}`` (one product and
    one solve with ``Z``'s LU `factor`, a fraction of `numpy.linalg.eigvals`'s
    cost), brought to complex diagonal form pair by pair (``Q``, unitary 2 x
    2 blocks). By Gershgorin's theorem every eigenvalue of ``A0`` lies in a
    disc about ``lambda_j + (Q^H E Q)_jj`` of radius ``sum_{k != j}
    |(Q^H E Q)_jk|``; when the discs are disjoint, each holds exactly one.
    The radius outside the pole's own 2 x 2 block is bounded, without
    forming ``Q^H E Q``, by the absolute sum of the block's two real rows of
    ``E`` outside the block (a pair; ``sqrt 2`` times its own row for a real
    pole), and widened by the rounding of the
    check itself: ``2 N eps (|Z| |A0|)_c ||Z^{-1}||_inf`` on each row c
    (``N = 2n``, ``||Z^{-1}||`` from LAPACK's condition estimate) plus the
    solve's ``2 N eps cond(Z) ||E||_inf``.

    Parameters
    ----------
    matrix : ndarray, shape (N, N)
        ``A0``.
    left, factor, placed : ndarray, tuple, ndarray of complex
        As in `workbench.laws.gains.ModalPlacement`: the left eigenvector
        rows ``Z``, their LU factors and the pole of each row.

    Returns
    -------
    estimates : ndarray of complex, shape (N,), or None
        ``lambda_j + (Q^H E Q)_jj``, in the order of `placed`; None if the
        discs are not disjoint (the check cannot pair the eigenvalues: use
        `numpy.linalg.eigvals`).
    bounds : ndarray, shape (N,), or None
        ``|eigenvalue - placed_j|`` is at most ``bounds[j]`` for the
        eigenvalue in disc j.
    """
    size = matrix.shape[0]
    pairs = np.flatnonzero(placed.imag > 0)
    shifted = placed.real[:, None] * left  # Lambda Z, pair by pair
    imaginary = placed.imag[pairs][:, None]
    shifted[pairs] -= imaginary * left[pairs + 1]
    shifted[pairs + 1] += imaginary * left[pairs]
    residual = left @ matrix - shifted
    error = scipy.linalg.lu_solve(factor, residual.T, trans=1, check_finite=False).T
    magnitude = np.abs(error)
    row_sums = magnitude.sum(axis=1)
    rounding = _check_rounding(matrix, left, factor, row_sums)
    # the diagonal blocks exactly, the rest bounded by the real rows
    blocks = _pair_blocks(error, placed)
    index = np.arange(0, size, 2)
    in_block = np.empty(size)
    in_block[index] = magnitude[index, index] + magnitude[index, index + 1]
    in_block[index + 1] = magnitude[index + 1, index] + magnitude[index + 1, index + 1]
    outside = row_sums - in_block + rounding
    pair = placed[index].imag > 0
    both = outside[index] + outside[index + 1]
    # |Q| entries: 1/sqrt 2 on a pair's rows, 1 on a real pole's; a column
    # block sums its |Q| to sqrt 2 (pair) or 1 (real pole)
    radii = np.where(np.repeat(pair, 2), np.repeat(both, 2), np.sqrt(2.0) * outside)
    radii[index] += np.abs(blocks[:, 0, 1])
    radii[index + 1] += np.abs(blocks[:, 1, 0])
    diagonal = np.empty(size, dtype=complex)
    diagonal[index], diagonal[index + 1] = blocks[:, 0, 0], blocks[:, 1, 1]
    centres = placed + diagonal
    gaps = np.abs(centres[:, None] - centres[None, :]) - (radii[:, None] + radii[None, :])
    np.fill_diagonal(gaps, np.inf)
    finite = np.all(np.isfinite(radii)) and np.all(np.isfinite(centres))
    if not finite or gaps.min() <= 0:
        return None, None
    return centres, np.abs(diagonal) + radii
