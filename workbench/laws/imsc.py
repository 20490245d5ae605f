r"""Optimal modal control: each mode's own LQR (IMSC).

Independent modal-space control (Meirovitch and Baruh, "Optimal Control of
Damped Flexible Gyroscopic Systems", J. Guidance and Control 4 (2), 1981)
designs each mode pair's control by its own linear-quadratic regulator. On
the pairs of Eq. (5), with the control acting through ``Z_r`` alone as the
paper's other laws do (``Y_r = 0``, Sec. III),

.. math:: w_r' = A_r w_r + b Z_r, \qquad
          A_r = \begin{bmatrix} 0 & \omega_r \\ -\omega_r & 0 \end{bmatrix},
          \quad b = \begin{bmatrix} 0 \\ 1 \end{bmatrix},

the law minimizing ``J_r = \int (q_r w_r^T w_r + \rho_r Z_r^2) dt`` (``w_r^T
w_r`` is twice the pair's energy, ``w`` being energy coordinates) is
``Z_r = -k_r^T w_r`` with ``k_r = P_r b / \rho_r`` and ``P_r`` the 2 x 2
solution of ``A_r^T P + P A_r - P b b^T P / \rho_r + q_r I = 0``. Its
entries in closed form, ``P_r = [[a, \beta], [\beta, c]]``:

.. math:: \beta = \frac{q_r \rho_r}{\omega_r \rho_r + \sqrt{\omega_r^2 \rho_r^2 + q_r \rho_r}},
          \quad c = \sqrt{\rho_r (q_r + 2 \omega_r \beta)}, \quad
          a = c \left(1 + \frac{\beta}{\omega_r \rho_r}\right),

so ``Z_r = -(\beta \xi_r + c \eta_r) / \rho_r``, and each pair's closed loop
``[[0, w_r], [-(w_r + beta / rho_r), -c / rho_r]]`` is stable for ``q_r > 0``
(trace ``-c / rho_r < 0``, determinant ``w_r (w_r + beta / rho_r) > 0``);
``q_r = 0`` leaves the mode uncontrolled. The decoupled modal plant's LQR
with the block-diagonal weights ``diag(q_r I)``, ``diag(rho_r)`` is the
same law (its Riccati equation splits by pairs); tests/test_imsc.py checks
both against `control.lqr`. docs/theory.md ("Optimal modal control") states
what was and was not checked against the reference.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar, cast

import numpy as np
import scipy.linalg

from ..errors import ArgumentError
from ..types import ArrayLike, FloatArray
from .modal import DesignKey, ModalLaw, nonnegative_values, per_mode

__all__ = ["OptimalModalControl"]


@dataclass(frozen=True, eq=False, repr=False)
class OptimalModalControl(ModalLaw):
    r"""Each mode's own LQR on its pair (IMSC; see the module docstring).

    Parameters
    ----------
    state_weights : float or array_like
        ``q_r >= 0`` on ``w_r^T w_r``, one for all modes or one per mode; 0
        leaves a mode uncontrolled.
    control_weights : float or array_like
        ``rho_r > 0`` on ``Z_r^2``, one for all modes or one per mode.

    Examples
    --------
    >>> import numpy as np
    >>> from workbench import OptimalModalControl
    >>> law = OptimalModalControl(1.0, 1.0)
    >>> law.riccati([1.0])[0].round(6)  # P_1 for w_1 = 1 rad/s
    array([[1.91229 , 0.414214],
           [0.414214, 1.352193]])
    """

    state_weights: FloatArray
    control_weights: FloatArray

    kind: ClassVar[str] = "imsc"
    name: ClassVar[str] = "optimal"
    title: ClassVar[str] = "optimal modal"
    is_linear: ClassVar[bool] = True
    description: ClassVar[str] = (
        "optimal modal control, each mode's own LQR (IMSC, Meirovitch and Baruh 1981)"
    )
    design_keys: ClassVar[tuple[DesignKey, ...]] = (
        DesignKey(("state_weights",)),
        DesignKey(("control_weights",), positive=True),
    )
    control_parameter: ClassVar[str] = "state_weights"

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "state_weights", nonnegative_values(self.state_weights, "state_weights")
        )
        weights = nonnegative_values(self.control_weights, "control_weights")
        if np.any(weights <= 0):
            raise ArgumentError(
                f"control_weights must be positive; got {np.asarray(weights).tolist()}"
            )
        object.__setattr__(self, "control_weights", weights)

    @classmethod
    def from_design(
        cls, values: Mapping[str, ArrayLike], frequencies: FloatArray
    ) -> OptimalModalControl:
        """The law of ``[laws.<name>] kind = "imsc"``.

        Parameters
        ----------
        values : mapping
            ``state_weights`` and ``control_weights``.
        frequencies : ndarray, shape (n,)
            Natural frequencies [rad/s] (not used).

        Returns
        -------
        OptimalModalControl
        """
        return cls(  # __post_init__ checks and converts
            cast(FloatArray, values["state_weights"]), cast(FloatArray, values["control_weights"])
        )

    def parameters(self, n: int) -> dict[str, FloatArray]:
        """``{"state_weights": ..., "control_weights": ...}`` for n modes.

        Parameters
        ----------
        n : int
            Number of modes.

        Returns
        -------
        dict
        """
        return {
            "state_weights": per_mode(self.state_weights, "state_weights", n),
            "control_weights": per_mode(self.control_weights, "control_weights", n),
        }

    def with_parameters(self, values: Mapping[str, FloatArray]) -> OptimalModalControl:
        """The law with these weights.

        Parameters
        ----------
        values : mapping
            ``{"state_weights": ..., "control_weights": ...}``.

        Returns
        -------
        OptimalModalControl
        """
        return OptimalModalControl(values["state_weights"], values["control_weights"])

    def riccati(self, frequencies: ArrayLike, *, blocks: ArrayLike | None = None) -> FloatArray:
        """Each pair's Riccati solution ``P_r``, in closed form.

        On general blocks (damped, rigid-body) each pair's 2 x 2 equation
        ``A_r^T P + P A_r - P b b^T P / rho_r + q_r I = 0`` by
        `scipy.linalg.solve_continuous_are` instead.

        Parameters
        ----------
        frequencies : array_like, shape (n,)
            Natural frequencies ``w_r > 0`` [rad/s].
        blocks : array_like, shape (n, 2, 2), optional
            The plant's general modal blocks (`ModalBasis.blocks`): each
            pair's Riccati equation is solved on its own block.

        Returns
        -------
        ndarray, shape (n, 2, 2)
            ``[[a, beta], [beta, c]]`` per mode; the optimal cost from
            ``w_r(0)`` is ``w_r(0)^T P_r w_r(0)``.
        """
        w = np.asarray(frequencies, dtype=float)
        values = self.parameters(w.size)
        q, rho = values["state_weights"], values["control_weights"]
        if blocks is not None:
            return _block_riccati(np.asarray(blocks, dtype=float), q, rho)
        if np.any(w <= 0):
            raise ArgumentError(
                "the optimal modal law needs positive natural frequencies; got "
                f"{w[w <= 0].tolist()} rad/s"
            )
        beta = q * rho / (w * rho + np.sqrt((w * rho) ** 2 + q * rho))
        c = np.sqrt(rho * (q + 2.0 * w * beta))
        a = c * (1.0 + beta / (w * rho))
        result = np.empty((w.size, 2, 2))
        result[:, 0, 0], result[:, 0, 1], result[:, 1, 0], result[:, 1, 1] = a, beta, beta, c
        return result

    def pair_gains(self, frequencies: ArrayLike, *, blocks: ArrayLike | None = None) -> FloatArray:
        """Each pair's gain ``k_r^T = b^T P_r / rho_r`` (``Z_r = -k_r^T w_r``).

        Parameters
        ----------
        frequencies : array_like, shape (n,)
            Natural frequencies [rad/s].
        blocks : array_like, shape (n, 2, 2), optional
            The plant's general modal blocks (`ModalBasis.blocks`): each
            pair's Riccati equation is solved on its own block.

        Returns
        -------
        ndarray, shape (n, 2)
        """
        rho = self.parameters(np.size(frequencies))["control_weights"]
        return self.riccati(frequencies, blocks=blocks)[:, 1, :] / rho[:, None]

    def linear_gain(self, frequencies: ArrayLike, *, blocks: ArrayLike | None = None) -> FloatArray:
        """The 2n x 2n gain ``K`` with ``[Y; Z] = K w``: ``-k_r^T`` in each Z row.

        Parameters
        ----------
        frequencies : array_like, shape (n,)
            Natural frequencies [rad/s].
        blocks : array_like, shape (n, 2, 2), optional
            The plant's general modal blocks (`ModalBasis.blocks`): each
            pair's Riccati equation is solved on its own block.

        Returns
        -------
        ndarray, shape (2n, 2n)
        """
        gains = self.pair_gains(frequencies, blocks=blocks)
        n = gains.shape[0]
        gain = np.zeros((2 * n, 2 * n))
        rows = 2 * np.arange(n) + 1
        gain[rows, rows - 1] = -gains[:, 0]
        gain[rows, rows] = -gains[:, 1]
        return gain

    def forces(
        self, frequencies: ArrayLike, w: ArrayLike, *, blocks: ArrayLike | None = None
    ) -> FloatArray:
        """Modal forces ``[Y1, Z1, ...] = K w``.

        Parameters
        ----------
        frequencies : array_like, shape (n,)
            Natural frequencies [rad/s].
        w : array_like, shape (2n,) or (2n, N)
            Modal state, one column per time point.
        blocks : array_like, shape (n, 2, 2), optional
            The plant's general modal blocks (`ModalBasis.blocks`): each
            pair's Riccati equation is solved on its own block.

        Returns
        -------
        ndarray, the shape of `w`
        """
        return self.linear_gain(frequencies, blocks=blocks) @ np.asarray(w, dtype=float)

    def cost(self, frequencies: ArrayLike, w0: ArrayLike) -> float:
        """The optimal cost ``sum_r w_r(0)^T P_r w_r(0)`` from the modal state `w0`.

        Parameters
        ----------
        frequencies : array_like, shape (n,)
            Natural frequencies [rad/s].
        w0 : array_like, shape (2n,)
            Initial modal state.

        Returns
        -------
        float
        """
        pairs = np.asarray(w0, dtype=float).reshape(-1, 2)
        return float(np.einsum("ri,rij,rj->", pairs, self.riccati(frequencies), pairs))


def _block_riccati(blocks: FloatArray, q: FloatArray, rho: FloatArray) -> FloatArray:
    """Each pair's 2 x 2 Riccati solution on its own block (0 for ``q_r = 0``)."""
    b = np.array([[0.0], [1.0]])
    result = np.zeros((blocks.shape[0], 2, 2))
    for r, block in enumerate(blocks):
        if q[r] > 0:
            result[r] = scipy.linalg.solve_continuous_are(
                block, b, q[r] * np.eye(2), np.array([[rho[r]]])
            )
    return result
