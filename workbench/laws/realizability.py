r"""How far the paper's modal forces are from physical generalized forces.

A modal force vector ``Qhat = [Y1, Z1, ...]`` is produced by the 2n
generalized input ``U = M P Qhat`` of Eq. (14) (``P^T U = Qhat`` because
``P^T M P = I``). Physical generalized forces have the form ``U = [Q; 0]``.
In the norm ``|U|^2 = U^T M^{-1} U`` (which equals ``|Qhat|^2``, the
energy norm of the modal forces) the distance of U from that form is the
norm of its lower half ``k P_q Qhat`` in ``k^{-1}``:

.. math:: \rho(\hat Q)^2 = \frac{(P_q \hat Q)^T k (P_q \hat Q)}{\hat Q^T \hat Q}

with ``P_q`` the displacement rows of P. ``rho = 0`` means the law needs
only generalized forces; for ``g = 0`` and ``Y_r = 0`` it is exactly 0.
"""

from __future__ import annotations

import numpy as np

from ..checks import as_real_array, as_vector
from ..errors import ArgumentError, ArgumentTypeError, DimensionError
from ..plant import ModalBasis
from ..types import ArrayLike, FloatArray

__all__ = ["realizability_from_gramian", "realizability_residual", "unrealizable_share"]


def unrealizable_share(modes: ModalBasis) -> FloatArray:
    """``rho`` of a unit force ``Z_r`` on each mode alone: ``sqrt(z_q^T k z_q)``.

    Parameters
    ----------
    modes : ModalBasis
        The plant's modal analysis.

    Returns
    -------
    ndarray, shape (n,)
        Between 0 (realizable by generalized forces) and 1.
    """
    if not isinstance(modes, ModalBasis):
        raise ArgumentTypeError(f"modes must be a ModalBasis; got {type(modes).__name__}")
    n = modes.n
    if not modes.is_conservative:
        lower, total = _energy_weights(modes)
        odd = slice(1, None, 2)
        return np.sqrt(np.diagonal(lower)[odd] / np.diagonal(total)[odd])
    z_q = modes.P[n:, 1::2]
    return np.sqrt(np.einsum("ij,ij->j", z_q, modes.system.k @ z_q))


def _energy_weights(modes: ModalBasis) -> tuple[FloatArray, FloatArray]:
    """``(P_q^T k_e P_q, P^T E P)`` of a general basis: the energy of a modal
    force's unrealizable part (``x' = ... + P f``, whose displacement rows no
    force reaches) and of the whole, in `GyroscopicSystem.energy_matrix`
    (for the paper's plant ``P_q^T k P_q`` and ``I``, Eq. 10)."""
    system = modes.system
    energy = system.energy_matrix
    n = system.n
    lower = modes.P[n:]
    return lower.T @ energy[n:, n:] @ lower, modes.P.T @ energy @ modes.P


def realizability_residual(
    modes: ModalBasis, forces: ArrayLike, time: ArrayLike | None = None
) -> float:
    """``rho`` of a modal force history, aggregated over time.

    ``sqrt(int |k-part|^2 dt / int |Qhat|^2 dt)`` (trapezoidal rule), or
    the instantaneous ratio for a single force vector.

    Parameters
    ----------
    modes : ModalBasis
        The plant's modal analysis.
    forces : array_like, shape (2n,) or (2n, N)
        Modal forces ``[Y1, Z1, ...]``, one column per time point.
    time : array_like, shape (N,), optional
        Time points (needed for a history).

    Returns
    -------
    float
        0 when the forces vanish.
    """
    if not isinstance(modes, ModalBasis):
        raise ArgumentTypeError(f"modes must be a ModalBasis; got {type(modes).__name__}")
    n = modes.n
    history: FloatArray = as_real_array(forces, "forces", ndim=np.ndim(forces))
    if history.ndim not in (1, 2) or history.shape[0] != 2 * n:
        raise DimensionError(
            f"forces has shape {history.shape}; expected ({2 * n},) or ({2 * n}, N)"
        )
    times: FloatArray | None = None
    if history.ndim == 2 and time is not None:
        times = as_vector(time, "time", length=history.shape[1])
    if modes.is_conservative:
        lower = modes.P[n:] @ history  # P_q Qhat
        unrealizable = np.einsum("i...,i...->...", lower, modes.system.k @ lower)
        total = np.einsum("i...,i...->...", history, history)
    else:
        lower_weight, total_weight = _energy_weights(modes)
        unrealizable = np.einsum("i...,ij,j...->...", history, lower_weight, history)
        total = np.einsum("i...,ij,j...->...", history, total_weight, history)
    if history.ndim == 2:
        if times is None:
            raise ArgumentError("time is needed for a force history")
        unrealizable, total = np.trapezoid(unrealizable, times), np.trapezoid(total, times)
    return float(np.sqrt(unrealizable / total)) if total > 0 else 0.0


def realizability_from_gramian(modes: ModalBasis, gramian: ArrayLike) -> float:
    """``rho`` of a force history from its Gramian ``G = int Qhat Qhat^T dt``.

    ``sqrt(trace(P_q^T k P_q G) / trace(G))``: the same aggregate as
    `realizability_residual`, from integrals computed exactly (closed form,
    or sums of held forces) instead of on time points.

    Parameters
    ----------
    modes : ModalBasis
        The plant's modal analysis.
    gramian : array_like, shape (2n, 2n)
        ``G = int Qhat Qhat^T dt`` of the modal forces.

    Returns
    -------
    float
        0 when the forces vanish.
    """
    if not isinstance(modes, ModalBasis):
        raise ArgumentTypeError(f"modes must be a ModalBasis; got {type(modes).__name__}")
    n = modes.n
    matrix: FloatArray = as_real_array(gramian, "gramian", ndim=2)
    if matrix.shape != (2 * n, 2 * n):
        raise DimensionError(f"gramian has shape {matrix.shape}; expected ({2 * n}, {2 * n})")
    if not modes.is_conservative:
        lower_weight, total_weight = _energy_weights(modes)
        total = float(np.trace(total_weight @ matrix))
        if total <= 0:
            return 0.0
        unrealizable = float(np.trace(lower_weight @ matrix))
        return float(np.sqrt(max(unrealizable, 0.0) / total))
    lower = modes.P[n:]
    total = float(np.trace(matrix))
    if total <= 0:
        return 0.0
    unrealizable = float(np.trace(lower.T @ modes.system.k @ lower @ matrix))
    return float(np.sqrt(max(unrealizable, 0.0) / total))
