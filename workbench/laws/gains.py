"""Gain computations shared by the designs: weights, placement, coordinates.

- `weight_matrix`: LQR weights from a number, a diagonal or a matrix;
- `place`: `control.place` on a column-compressed input matrix;
- `sylvester_gain`: pole placement through a Sylvester equation, O(n^3);
- `energy_coordinates`: ``x~ = L^T x`` with ``|x~|^2 = x^T M x``.
"""

import warnings

import control
import numpy as np
import scipy.linalg

from .._checks import as_real_array
from ..errors import DimensionError, NotPositiveDefiniteError, NotSymmetricError

__all__ = ["energy_coordinates", "place", "robust_place", "sylvester_gain", "weight_matrix"]


def weight_matrix(value, name, default, semidefinite):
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


def energy_coordinates(system):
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


def robust_place(a, b, poles):
    """`control.place` (the YT method) as it is, its "convergence was not
    reached" warning silenced: the caller checks the achieved poles and
    reports their error instead (the YT iteration stops at a robustness
    tolerance, not at pole accuracy, which is usually near rounding)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Convergence was not reached")
        return np.asarray(control.place(a, b, poles))


def sylvester_gain(a, r, poles):
    """``K`` with ``eig(A - K R) = poles`` through a Sylvester equation.

    With ``F`` real block diagonal carrying the poles and a fixed (seeded)
    ``G``, ``X`` solves ``A^T X - X F = R^T G`` and ``K = (G X^{-1})^T``:
    then ``(A^T - R^T K^T) X = X F``. O(n^3), where `control.place` (the
    YT method) grows far faster with the order.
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
