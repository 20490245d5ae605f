"""Gain computations shared by the designs: weights, placement, coordinates.

- `weight_matrix`: LQR weights from a number, a diagonal or a matrix;
- `place`: `control.place` on a column-compressed input matrix;
- `sylvester_gain`: pole placement through a Sylvester equation, O(n^3);
- `modal_gain`, `modal_feedback_gain`: placement on the block-diagonal
  modal matrix ``A = blockdiag(w_r [[0, 1], [-1, 0]])``, each requested
  pair assigned to a mode (a structured Sylvester solve in closed form,
  O(n^2 m), then one O(n^3) linear solve);
- `energy_coordinates`: ``x~ = L^T x`` with ``|x~|^2 = x^T M x``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

import control
import numpy as np
import scipy.linalg
import scipy.optimize

from ..checks import as_real_array
from ..errors import DimensionError, NotPositiveDefiniteError, NotSymmetricError, NumericalError
from ..types import ArrayLike, ComplexArray, FloatArray, IntArray

if TYPE_CHECKING:
    from ..plant import GyroscopicSystem

__all__ = [
    "ModalPlacement",
    "energy_coordinates",
    "modal_feedback_gain",
    "modal_gain",
    "place",
    "robust_place",
    "sylvester_gain",
    "weight_matrix",
]


def weight_matrix(
    value: ArrayLike | None, name: str, default: FloatArray, semidefinite: bool
) -> FloatArray:
    """A scalar (times `default`), a diagonal, or a symmetric matrix weight.

    Parameters
    ----------
    value : float, array_like or None
        A number (times `default`), a diagonal (1-D) or a symmetric matrix;
        None for `default` itself.
    name : str
        The argument's name, for the messages.
    default : ndarray, shape (N, N)
        The weight of None, and the scale of a number.
    semidefinite : bool
        Accept a positive semidefinite weight (else positive definite).

    Returns
    -------
    ndarray, shape (N, N)

    Raises
    ------
    DimensionError, NotSymmetricError, NotPositiveDefiniteError
        A weight of the wrong size, not symmetric, or not (semi)definite.
    """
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
    if (
        eigenvalues.min() < floor
        or (not semidefinite and eigenvalues.min() <= 0)
        or not eigenvalues.max() > 0
    ):
        kind = "positive semidefinite" if semidefinite else "positive definite"
        raise NotPositiveDefiniteError(
            f"{name} is not {kind} (smallest eigenvalue {eigenvalues.min():.3g})"
        )
    return matrix


def energy_coordinates(system: GyroscopicSystem) -> tuple[FloatArray, FloatArray]:
    """``L^T`` and ``L^{-T}`` (``M = L L^T``): ``x~ = L^T x`` has ``|x~|^2 = x^T M x``.

    In these coordinates ``A~ = -L^{-1} G L^{-T}`` is skew-symmetric and the
    robust (YT) placement's eigenvector conditioning means something
    physical; in ``x = [q'; q]`` (inertias of 1e4 beside stiffnesses of
    order 1) it does not, and `control.place` returns gains a hundred times
    larger for the same poles (docs/comparison.md).

    Parameters
    ----------
    system : GyroscopicSystem
        A dense plant (its factor ``L`` of ``M``).

    Returns
    -------
    to_energy, from_energy : ndarray, shape (2n, 2n)
        ``L^T`` and ``L^{-T}``.
    """
    # the system's own factors, checked at its construction (M_factor for the paper's plant)
    factor = system.energy_factor
    return factor.T, scipy.linalg.solve_triangular(factor, np.eye(2 * system.n), lower=True).T


def place(a: FloatArray, b: FloatArray, poles: ArrayLike) -> FloatArray:
    """`control.place` on a column-compressed ``B``; returns ``K``.

    ``B = U_k S_k V_k^T`` (the singular values above ``1e-10 s_max``):
    placing with ``U_k S_k`` and returning ``K = V_k K_k`` gives the same
    ``A - B K`` and lets dependent actuators share a gain instead of failing.
    python-control's "convergence was not reached" warning of the YT
    iteration is silenced: the achieved poles are returned for checking.

    Parameters
    ----------
    a : ndarray, shape (N, N)
        The state matrix ``A``.
    b : ndarray, shape (N, p)
        The input matrix ``B``.
    poles : array_like of complex, shape (N,)
        The requested eigenvalues of ``A - B K``.

    Returns
    -------
    ndarray, shape (p, N)
        ``K``.
    """
    u, singular, vt = np.linalg.svd(b, full_matrices=False)
    rank = int(np.sum(singular > 1e-10 * singular[0]))
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Convergence was not reached")
        gain = np.asarray(control.place(a, u[:, :rank] * singular[:rank], poles))
    return vt[:rank].T @ gain


def robust_place(a: FloatArray, b: FloatArray, poles: ArrayLike) -> FloatArray:
    """`control.place` (the YT method) as it is, its "convergence was not
    reached" warning silenced: the caller checks the achieved poles and
    reports their error instead (the YT iteration stops at a robustness
    tolerance, not at pole accuracy, which is usually near rounding).

    Parameters
    ----------
    a : ndarray, shape (N, N)
        The state matrix ``A``.
    b : ndarray, shape (N, p)
        The input matrix ``B``.
    poles : array_like of complex, shape (N,)
        The requested eigenvalues of ``A - B K``.

    Returns
    -------
    ndarray, shape (p, N)
        ``K``.
    """
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Convergence was not reached")
        return np.asarray(control.place(a, b, poles))


def sylvester_gain(a: FloatArray, r: FloatArray, poles: ComplexArray) -> FloatArray:
    """``K`` with ``eig(A - K R) = poles`` through a Sylvester equation.

    With ``F`` real block diagonal carrying the poles and a fixed (seeded)
    ``G``, ``X`` solves ``A^T X - X F = R^T G`` and ``K = (G X^{-1})^T``:
    then ``(A^T - R^T K^T) X = X F``. O(n^3), where `control.place` (the
    YT method) grows far faster with the order.

    Parameters
    ----------
    a : ndarray, shape (N, N)
        The state matrix ``A``.
    r : ndarray, shape (m, N)
        ``R`` (the output matrix, for an observer).
    poles : ndarray of complex, shape (N,)
        In conjugate pairs.

    Returns
    -------
    ndarray, shape (N, m)
        ``K``.
    """
    size = a.shape[0]
    blocks, index = np.zeros((size, size)), 0
    for pole in poles[poles.imag > 0]:
        blocks[index : index + 2, index : index + 2] = [
            [pole.real, pole.imag],
            [-pole.imag, pole.real],
        ]
        index += 2
    for pole in poles[poles.imag == 0]:
        blocks[index, index] = pole.real
        index += 1
    g = np.random.default_rng(0).standard_normal((r.shape[0], size))
    x = scipy.linalg.solve_sylvester(a.T, -blocks, r.T @ g)
    return np.linalg.solve(x.T, g.T)


@dataclass(frozen=True, eq=False)
class ModalPlacement:
    """What `modal_gain` computed.

    Attributes
    ----------
    gain : ndarray, shape (2n, m)
        ``L`` with ``eig(A - L H) = poles``.
    left : ndarray, shape (2n, 2n)
        ``Z``, real, rows of unit length: ``Z (A - L H) = Lambda Z`` with
        ``Lambda`` real block diagonal (`placed`); the rows of a complex
        pair ``lambda = a + ib`` are the real and imaginary parts ``x, y``
        of a left eigenvector, ``[x; y] A0 = [[a, -b], [b, a]] [x; y]``.
    factor : tuple
        ``scipy.linalg.lu_factor(left)``, for the check of the poles.
    placed : ndarray of complex, shape (2n,)
        The pole of each row of `left`: ``lambda`` then ``conj(lambda)``
        for a pair (rows ``2r, 2r + 1``, the mode r it was assigned to),
        two real poles on the rows of a mode otherwise.
    """

    gain: FloatArray
    left: FloatArray
    factor: tuple[FloatArray, IntArray]
    placed: ComplexArray


def _assign(
    frequencies: FloatArray, poles: ArrayLike
) -> tuple[ComplexArray, IntArray, FloatArray, IntArray]:
    """Each requested pair (and each two real poles) to one mode.

    Returns ``(upper, modes_of_upper, real, modes_of_real)``: the poles of
    positive imaginary part and the mode each goes to (least total
    ``|lambda - i w_r|``, `scipy.optimize.linear_sum_assignment`), the real
    poles ascending and their modes (two per mode, the modes left over in
    ascending frequency).
    """
    poles = np.asarray(poles, dtype=complex)
    upper = poles[poles.imag > 0]
    real = np.sort(poles[poles.imag == 0].real)
    n = frequencies.size
    if 2 * upper.size + real.size != 2 * n:
        raise DimensionError(f"expected 2n = {2 * n} poles in conjugate pairs; got {poles.size}")
    cost = np.abs(upper[:, None] - 1j * frequencies[None, :])
    rows, columns = scipy.optimize.linear_sum_assignment(cost)
    upper = upper[rows]
    left_over = np.setdiff1d(np.arange(n), columns)
    return upper, columns, real, np.repeat(left_over, 2)


def _free_rows(
    h: FloatArray, upper_modes: IntArray, real: FloatArray, real_modes: IntArray
) -> ComplexArray:
    """The free rows ``g`` of `modal_gain`, of unit length, pairs first.

    A requested pair's is the conjugate of its mode's image
    ``h_r = (H_r [1, i]^T) / sqrt 2`` under the sensors (the PBH column);
    two real poles on a mode take the mode's leading singular directions.
    """
    m = h.shape[0]
    images = (h[:, 0::2] + 1j * h[:, 1::2]) / np.sqrt(2.0)  # m x n, the PBH columns
    free = np.conj(images[:, upper_modes]).T  # one row g per pair
    real_free = np.empty((real.size, m))
    for k in range(0, real.size, 2):
        u, singular, _ = np.linalg.svd(h[:, 2 * real_modes[k] : 2 * real_modes[k] + 2])
        real_free[k] = u[:, 0]
        # a second real pole on the mode: the second direction if the first
        # would make the two rows nearly parallel (a repeated pole)
        close = abs(real[k + 1] - real[k]) <= 1e-3 * max(abs(real[k]), 1e-300)
        second = m > 1 and (close or singular[1] > 0.1 * singular[0])
        real_free[k + 1] = u[:, 1] if second else u[:, 0]
    g = np.vstack([free, real_free.astype(complex)])
    g /= np.linalg.norm(g, axis=1, keepdims=True)
    return g


def _eigenvector_rows(
    frequencies: FloatArray, h: FloatArray, lam: ComplexArray, g: ComplexArray
) -> tuple[ComplexArray, ComplexArray]:
    """``(z, g)``: the left eigenvector rows ``z = g H (A - lambda I)^{-1}``,
    block by block, each scaled (with its ``g``) to unit length.

    Raises
    ------
    NumericalError
        If a pole is an eigenvalue ``+-i w_r`` of the modal ``A``.
    """
    image = g.real @ h + 1j * (g.imag @ h)
    first, second = image[:, 0::2], image[:, 1::2]
    lam_column = lam[:, None]
    denominator = frequencies[None, :] ** 2 + lam_column**2
    if np.any(np.abs(denominator) <= 1e-14 * (frequencies[None, :] ** 2 + np.abs(lam_column) ** 2)):
        raise NumericalError("a requested pole is an eigenvalue of the modal matrix")
    z = np.empty_like(image)
    z[:, 0::2] = -(lam_column * first - frequencies * second) / denominator
    z[:, 1::2] = -(frequencies * first + lam_column * second) / denominator
    scale = np.linalg.norm(z, axis=1)
    z /= scale[:, None]
    g /= scale[:, None]
    return z, g


def modal_gain(frequencies: ArrayLike, h: ArrayLike, poles: ArrayLike) -> ModalPlacement:
    r"""``L`` with ``eig(A - L H) = poles`` for the modal ``A = blockdiag(w_r J)``.

    ``J = [[0, 1], [-1, 0]]``: the dual of the Sylvester method
    (`sylvester_gain`) written out on the block-diagonal ``A``. A left
    eigenvector ``z`` of ``A0 = A - L H`` for ``lambda`` solves
    ``z (A - lambda I) = g H`` with ``g = z L`` free (one row of ``m``
    entries per pole); ``A`` being block diagonal, ``z`` is in closed form
    block by block,

    .. math:: z_r = -\frac{(g H_r) (w_r J + \lambda I)}{w_r^2 + \lambda^2},

    (``H_r`` the columns ``2r, 2r + 1`` of ``H``), O(n m) a pole; the rows
    ``z`` of all the poles stacked in ``Z`` and ``G``, ``L = Z^{-1} G`` is
    one real O(n^3) solve. The free ``g`` is chosen from the modal
    structure: each requested pair is assigned to a mode (least total
    distance ``|lambda - i w_r|``) and ``g`` is the conjugate of the mode's
    image ``h_r = (H_r [1, i]^T) / sqrt 2`` under the sensors (the vector of
    its PBH test), which makes ``z`` largest on its own mode: the
    eigenvectors of ``A0`` stay close to the modes and ``Z`` well
    conditioned (cond(Z) of 1.3 to 70 on the shipped designs and on
    synthetic plants up to n = 500 with every velocity sensed, where a
    random ``g`` gives 1e5 and more). Two real poles share a mode, ``g``
    real (the mode's leading singular directions).

    Parameters
    ----------
    frequencies : array_like, shape (n,)
        ``w_r``.
    h : array_like, shape (m, 2n)
        ``H`` (for the observer of Eq. 28, ``C A``).
    poles : array_like of complex, shape (2n,)
        In conjugate pairs (checked by `check_poles`).

    Returns
    -------
    ModalPlacement

    Raises
    ------
    numpy.linalg.LinAlgError
        If a requested pole is an eigenvalue ``+-i w_r`` of ``A`` (the
        closed form divides by zero) or ``Z`` is singular.
    """
    frequencies = np.asarray(frequencies, dtype=float)
    h = np.asarray(h, dtype=float)
    n, m = frequencies.size, h.shape[0]
    upper, upper_modes, real, real_modes = _assign(frequencies, poles)
    free = _free_rows(h, upper_modes, real, real_modes)
    lam = np.concatenate([upper, real.astype(complex)])
    z, g = _eigenvector_rows(frequencies, h, lam, free)
    left, right = np.empty((2 * n, 2 * n)), np.empty((2 * n, m))
    placed = np.empty(2 * n, dtype=complex)
    count = upper.size
    rows = 2 * upper_modes
    left[rows], left[rows + 1] = z[:count].real, z[:count].imag
    right[rows], right[rows + 1] = g[:count].real, g[:count].imag
    placed[rows], placed[rows + 1] = upper, np.conj(upper)
    rows = 2 * real_modes[0::2]
    left[rows], left[rows + 1] = z[count::2].real, z[count + 1 :: 2].real
    right[rows], right[rows + 1] = g[count::2].real, g[count + 1 :: 2].real
    placed[rows], placed[rows + 1] = real[0::2], real[1::2]
    if not np.all(np.isfinite(left)):
        raise NumericalError("the eigenvector rows are not finite")
    with warnings.catch_warnings():
        warnings.simplefilter("error", scipy.linalg.LinAlgWarning)
        try:
            factor = scipy.linalg.lu_factor(left, check_finite=False)
        except scipy.linalg.LinAlgWarning as warning:
            raise NumericalError(f"the eigenvector matrix is singular ({warning})") from None
    gain = scipy.linalg.lu_solve(factor, right, check_finite=False)
    return ModalPlacement(gain=gain, left=left, factor=factor, placed=placed)


def modal_feedback_gain(frequencies: ArrayLike, b: ArrayLike, poles: ArrayLike) -> FloatArray:
    """``K`` with ``eig(A - B K) = poles`` for the modal ``A`` (`modal_gain`'s dual).

    ``A^T = E A E`` with ``E = diag(1, -1, 1, -1, ...)``, so
    ``eig(A - B K) = eig(A - (E K^T)(B^T E))``: `modal_gain` on
    ``H = B^T E`` gives ``L = E K^T``.

    Parameters
    ----------
    frequencies : array_like, shape (n,)
        ``w_r``.
    b : array_like, shape (2n, p)
        The modal input matrix ``B_w``.
    poles : array_like of complex, shape (2n,)
        In conjugate pairs.

    Returns
    -------
    ndarray, shape (p, 2n)
    """
    b = np.asarray(b, dtype=float)
    flip = np.tile([1.0, -1.0], b.shape[0] // 2)
    gain = modal_gain(frequencies, b.T * flip, poles).gain
    return gain.T * flip
