"""The terms of the general plant beyond the paper's: damping, circulatory
forces and a singular stiffness (rigid-body modes).

``m q'' + (g + c) q' + (k + h) q = Q`` with ``c`` symmetric positive
semidefinite, ``h`` skew-symmetric and ``k`` symmetric positive
semidefinite: the checks `GyroscopicSystem` applies to ``c``, ``h`` and a
singular ``k``.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ..checks import (
    NEAR_SINGULAR_CAUSES,
    RIGID_BODY_ADVICE,
    SINGULARITY_RTOL,
    as_square_matrix,
    cholesky_factor,
    symmetrized,
)
from ..errors import NotPositiveDefiniteError, SingularStiffnessError
from ..numerics.eigen.general_modes import rank_tolerance
from ..types import ArrayLike, FloatArray

__all__ = [
    "damping_matrix",
    "circulatory_matrix",
    "stiffness_factor",
    "rigid_body_count",
    "rayleigh_damping",
    "modal_damping",
]

#: Eigenvalues of c above ``-SEMIDEFINITE_RTOL n eps max|eig|`` count as
#: nonnegative.
SEMIDEFINITE_RTOL = 1e3


def damping_matrix(c: ArrayLike | None, n: int) -> FloatArray | None:
    """`c` checked: symmetric positive semidefinite, or None (also for zeros).

    Parameters
    ----------
    c : array_like, shape (n, n), or None
        The damping matrix.
    n : int
        The plant's order.

    Returns
    -------
    ndarray or None
        None if `c` is None or exactly zero.

    Raises
    ------
    NotPositiveDefiniteError
        If `c` has a negative eigenvalue (beyond rounding).
    """
    if c is None:
        return None
    matrix = symmetrized(as_square_matrix(c, "c", size=n, size_from="m"), "c")
    if not np.any(matrix):
        return None
    eigenvalues = scipy.linalg.eigvalsh(matrix)
    threshold = SEMIDEFINITE_RTOL * n * np.finfo(float).eps * float(np.abs(eigenvalues).max())
    if eigenvalues[0] < -threshold:
        raise NotPositiveDefiniteError(
            f"c (damping) must be positive semidefinite; its smallest eigenvalue is "
            f"{eigenvalues[0]:.3g} (largest {eigenvalues[-1]:.3g})"
        )
    return matrix


def circulatory_matrix(h: ArrayLike | None, n: int) -> FloatArray | None:
    """`h` checked: skew-symmetric, or None (also for zeros).

    Parameters
    ----------
    h : array_like, shape (n, n), or None
        The circulatory matrix.
    n : int
        The plant's order.

    Returns
    -------
    ndarray or None
        None if `h` is None or exactly zero.
    """
    if h is None:
        return None
    matrix = symmetrized(as_square_matrix(h, "h", size=n, size_from="m"), "h", skew=True)
    return matrix if np.any(matrix) else None


def stiffness_factor(k: FloatArray) -> FloatArray | None:
    """The Cholesky factor of `k`, or None where `k` is singular and positive
    semidefinite (rigid-body modes).

    A `k` that is only ill-conditioned (its small eigenvalues exact, as on a
    diagonal with entries 2 and 1e15) is not rigid: the null space its
    eigendecomposition suggests must satisfy ``k r = 0`` componentwise, to
    rounding (``|k r| <= RIGID_RTOL n eps |k| |r|``).

    Parameters
    ----------
    k : ndarray, shape (n, n)
        Symmetric stiffness matrix.

    Returns
    -------
    ndarray or None

    Raises
    ------
    NotPositiveDefiniteError
        If `k` has a negative eigenvalue; `SingularStiffnessError` if it is
        singular to working precision without rigid-body directions.
    """
    try:
        return cholesky_factor(k, "k", stiffness=True)
    except SingularStiffnessError as error:
        if not _has_rigid_null_space(k):
            text = str(error).replace(NEAR_SINGULAR_CAUSES, ILL_CONDITIONED_ADVICE)
            raise SingularStiffnessError(
                text.replace(RIGID_BODY_ADVICE, ILL_CONDITIONED_ADVICE)
            ) from None
        return None
    except NotPositiveDefiniteError:
        if not np.any(k):  # k = 0: every coordinate a rigid-body one
            return None
        raise


#: Componentwise residual of ``k r = 0`` below which ``r`` is a rigid-body
#: direction (times ``n eps``).
RIGID_RTOL = 1e3

ILL_CONDITIONED_ADVICE = (
    "its small eigenvalues are not rigid-body modes (k r is not zero to rounding for their "
    "vectors), only too small against the largest for the modal analysis; rescale the "
    "coordinates or check the model"
)


def _has_rigid_null_space(k: FloatArray) -> bool:
    """True if the eigenvectors of `k`'s near-zero eigenvalues give ``k r = 0``
    componentwise to rounding."""
    n = k.shape[0]
    values, vectors = scipy.linalg.eigh(k)
    threshold = SINGULARITY_RTOL * n * np.finfo(float).eps * max(abs(values[-1]), 1e-300)
    null = vectors[:, values <= threshold]
    if not null.shape[1]:
        return False
    residual = np.abs(k @ null)
    scale = np.abs(k) @ np.abs(null)
    bound = RIGID_RTOL * n * np.finfo(float).eps * np.maximum(scale, np.finfo(float).tiny)
    return bool(np.all(residual <= bound))


def rigid_body_count(s: FloatArray) -> int:
    """``n - rank(s)`` with the rank tolerance of the modal analysis.

    Parameters
    ----------
    s : ndarray, shape (n, n)
        The displacement matrix ``k + h``.

    Returns
    -------
    int
    """
    sigma = scipy.linalg.svdvals(s)
    return int(s.shape[0] - np.sum(sigma > rank_tolerance(sigma, s.shape[0])))


def rayleigh_damping(m: FloatArray, k: FloatArray, alpha: float, beta: float) -> FloatArray:
    """Rayleigh (proportional) damping ``c = alpha m + beta k``.

    Each mode of the non-gyroscopic plant then has the damping ratio
    ``zeta_r = alpha / (2 w_r) + beta w_r / 2``.

    Parameters
    ----------
    m, k : ndarray, shape (n, n)
        Mass and stiffness matrices.
    alpha : float
        Mass-proportional coefficient [1/s], nonnegative.
    beta : float
        Stiffness-proportional coefficient [s], nonnegative.

    Returns
    -------
    ndarray, shape (n, n)
    """
    return alpha * m + beta * k


def modal_damping(m: FloatArray, k: FloatArray, ratios: FloatArray) -> FloatArray:
    """The damping matrix that gives each undamped mode of ``(k, m)`` its ratio.

    ``c = m Phi diag(2 zeta_r w_r) Phi^T m`` with ``Phi`` the m-orthonormal
    modes of ``k phi = w^2 m phi``: the non-gyroscopic plant's poles are then
    ``-zeta_r w_r +- i w_r sqrt(1 - zeta_r^2)``. Rigid-body modes (``w_r =
    0``) get none.

    Parameters
    ----------
    m, k : ndarray, shape (n, n)
        Mass and stiffness matrices (k positive semidefinite).
    ratios : ndarray, shape (n,)
        The damping ratio of each mode, lowest frequency first.

    Returns
    -------
    ndarray, shape (n, n)
    """
    squares, shapes = scipy.linalg.eigh(k, m)
    frequencies = np.sqrt(np.maximum(squares, 0.0))
    weighted = m @ shapes
    c = (weighted * (2.0 * ratios * frequencies)) @ weighted.T
    return 0.5 * (c + c.T)
