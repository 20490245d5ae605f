r"""Meirovitch's real-symmetric modal analysis of gyroscopic systems, Sec. II.

The 2n state equations ``M x' + G x = X`` (Eq. 2) are decoupled by the
M-orthonormal modal matrix ``P = [y1 z1 ... yn zn]`` (Eq. 8):
``P^T M P = I`` and ``P^T G P = -A`` (Eq. 10) with
``A = blockdiag(w_r [[0, 1], [-1, 0]])`` (Eq. 11), so that ``x = P w``
(Eq. 9), ``w = P^T M x`` (Eq. 13) and ``w' = A w + P^T X`` (Eq. 12).

How it is computed (see docs/theory.md). With the Cholesky factors
``m = L_m L_m^T``, ``k = L_k L_k^T`` and ``L = blockdiag(L_m, L_k)``, the
substitution ``v = L^T x`` turns Eq. (2) into ``v' = -S v`` with the real
skew-symmetric

.. math:: S = L^{-1} G L^{-T}
          = \begin{bmatrix} S_g & B \\ -B^T & 0 \end{bmatrix}, \quad
          S_g = L_m^{-1} g L_m^{-T}, \quad B = L_m^{-1} L_k .

``S^T S`` is Meirovitch's real symmetric matrix (``G^T M^{-1} G`` against
``M``) in standard form: its eigenvalues are the ``w_r^2``, each twice,
and every eigenvector ``y`` gives its partner ``z = S y / w``. Where the
``w_r^2`` spread widely (strongly gyroscopic systems) the symmetric
problem is ``F = S^T S / L - l (S^T S)^{-1}`` instead, whose eigenvalues
resolve the low frequencies relative to themselves. The eigenvalues are
grouped into clusters separated by relative gaps above `CLUSTER_RTOL`. A
cluster that is a single pair is oriented by one row of ``S y`` (or of
``S^{-1} z``), or by a Rayleigh quotient where the eigenvalue gives ``w_r``
poorly; a larger cluster (repeated or close frequencies) is resolved on
``S`` projected on it: in closed form when its frequencies are equal,
else recursively, down to the Hermitian eigenproblem of ``i S``
(`workbench.numerics.eigen.skew_modes`). For
``g = 0`` the singular value decomposition of ``B`` (n x n) gives
everything: ``w_r = sigma_r``, ``y_r = [0; L_k^{-T} w_r]``,
``z_r = [L_m^{-T} u_r; 0]``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from ..checks import as_real_array, described, read_only
from ..display import fmt, html_grid, one_line
from ..errors import ArgumentError, ArgumentTypeError, DimensionError
from ..numerics.eigen.general_modes import (
    BLOCK_KINDS,
    GeneralModes,
    general_modes,
    lowest_general_modes,
    state_matrix,
)
from ..numerics.eigen.quadratic_modes import lowest_pairs_quadratic
from ..numerics.eigen.skew_modes import (  # noqa: F401  (CLUSTER_RTOL: documented here)
    CLUSTER_RTOL,
    gyroscopic_modes,
    lower_inverse,
    nongyroscopic_modes,
)
from ..numerics.eigen.sparse_modes import pair_residuals
from ..numerics.eigen.strided_blas import lower_solve, lower_times
from ..types import ArrayLike, ComplexArray, FloatArray, Matrix
from .gyroscopic import GyroscopicSystem

if TYPE_CHECKING:  # python-control is imported where a system is built
    import control
    import pandas as pd

__all__ = ["ModalBasis", "ModalResiduals", "modal_analysis", "PHASE_CONVENTIONS", "BLOCK_KINDS"]

#: Relative anisotropy of a pair's potential energy below which the
#: ``"realizable"`` convention falls back on the largest component.
_CIRCULAR_RTOL = 1e-8

#: BLAS plane rotation ``(x, y) <- (c x + s y, c y - s x)``.
_DROT = scipy.linalg.blas.drot

#: Names of the phase conventions for the rotation of each pair.
PHASE_CONVENTIONS = ("realizable", "largest")

#: Largest n whose repr computes the residuals (O(n^3)).
_REPR_RESIDUALS_MAX_N = 500


def _rotate_pairs(
    p: FloatArray, angles: FloatArray, signs: FloatArray, chunk: int = 64
) -> FloatArray:
    """Rotate each pair ``(y_r, z_r)``: ``c' = sign exp(-i angle) c``.

    In place: for a writeable F-ordered float64 `p` (contiguous columns) by
    BLAS ``drot`` on each pair, one pass over the matrix; otherwise a block
    of pairs at a time so that temporaries stay small.
    """
    cos, sin = signs * np.cos(angles), signs * np.sin(angles)
    if p.flags.f_contiguous and p.flags.writeable and p.dtype == np.float64:
        for index in range(angles.size):
            y, z = p[:, 2 * index], p[:, 2 * index + 1]
            y_new, z_new = _DROT(y, z, cos[index], sin[index], overwrite_x=1, overwrite_y=1)
            if not np.shares_memory(y_new, y):  # not in place after all: write back
                y[...], z[...] = y_new, z_new
        return p
    for start in range(0, angles.size, chunk):
        pairs = slice(start, start + chunk)
        y = p[:, 2 * start : 2 * (start + chunk) : 2]
        z = p[:, 2 * start + 1 : 2 * (start + chunk) : 2]
        z_sin = z * sin[pairs]
        z *= cos[pairs]
        z -= y * sin[pairs]
        y *= cos[pairs]
        y += z_sin
    return p


def _energy_gram(
    y_energy: FloatArray, z_energy: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(|y|^2, |z|^2, y.z)`` of each pair's columns, for `_phase`."""
    return (
        np.einsum("ij,ij->j", y_energy, y_energy),
        np.einsum("ij,ij->j", z_energy, z_energy),
        np.einsum("ij,ij->j", y_energy, z_energy),
    )


def _stiffness_gram(k: Matrix, p: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """`_energy_gram` in the stiffness inner product of the displacements of `p`."""
    n = k.shape[0]
    k_q = k @ p[n:]
    q = p[n:]
    return (
        np.einsum("ij,ij->j", q[:, 0::2], k_q[:, 0::2]),
        np.einsum("ij,ij->j", q[:, 1::2], k_q[:, 1::2]),
        np.einsum("ij,ij->j", q[:, 0::2], k_q[:, 1::2]),
    )


def _phase(
    p: FloatArray, energy: tuple[FloatArray, ...], k_diagonal: FloatArray, convention: str
) -> tuple[FloatArray, FloatArray]:
    """Angles and signs of a phase convention (see `modal_analysis`).

    `energy` is ``(y_q^T k y_q, z_q^T k z_q, y_q^T k z_q)`` per pair.
    """
    n = k_diagonal.size
    scale = np.sqrt(k_diagonal)[:, None]
    y_displacement, z_displacement = p[n:, 0::2] * scale, p[n:, 1::2] * scale
    columns = np.arange(y_displacement.shape[1])
    if convention == "realizable":
        w11, w22, w12 = energy
        angles = 0.5 * np.arctan2(2.0 * w12, w11 - w22)
        largest = np.flatnonzero(np.hypot(w11 - w22, 2.0 * w12) <= _CIRCULAR_RTOL * (w11 + w22))
    else:
        angles = np.zeros(columns.size)
        largest = columns
    if largest.size:  # make the largest complex displacement real, positive
        modulus = np.hypot(y_displacement[:, largest], z_displacement[:, largest])
        rows = np.argmax(modulus, axis=0)
        angles[largest] = np.arctan2(z_displacement[rows, largest], y_displacement[rows, largest])
    rotated = y_displacement  # y cos + z sin, in place
    rotated *= np.cos(angles)
    z_displacement *= np.sin(angles)
    rotated += z_displacement
    top = rotated[np.argmax(np.abs(rotated, out=z_displacement), axis=0), columns]
    return angles, np.where(top < 0, -1.0, 1.0)


def _scaled_max(error: FloatArray, diagonal_scale: FloatArray) -> float:
    """``max |E_rs| / sqrt(d_r d_s)``."""
    root = np.sqrt(np.maximum(diagonal_scale, np.finfo(float).tiny))
    return float((error / root[:, None] / root[None, :]).max())


@dataclass(frozen=True)
class ModalResiduals:
    """Residuals of the orthonormality relations, Eq. (10).

    Attributes
    ----------
    orthonormality : float
        ``max |P^T M P - I|``; for the general route the biorthogonality
        ``max |W^T V - I|``.
    decoupling : float
        ``max |P^T G P + A| / max(w_r)``; for the general route
        ``max |W^T A_x V - A| / rho(A_x)`` (the state matrix ``A_x``).
    orthonormality_scaled : float
        ``max |P^T M P - I|_rs / sqrt(d_r d_s)`` with
        ``d = diag(|P|^T |M| |P|)``, the scale of the rounding errors in
        evaluating ``P^T M P``: the measure to use when M is
        ill-conditioned, where the plain residual cannot fall below about
        ``eps cond(M)`` whatever P is.
    """

    orthonormality: float
    decoupling: float
    orthonormality_scaled: float

    @property
    def worst(self) -> float:
        """The larger of the two plain residuals."""
        return max(self.orthonormality, self.decoupling)


@dataclass(frozen=True, eq=False)
class ModalBasis:
    r"""Gyroscopic modal basis of a `GyroscopicSystem`, Eqs. (7)-(13).

    Returned by `modal_analysis`; not meant to be built by hand.

    Attributes
    ----------
    system : GyroscopicSystem
        The analysed system.
    frequencies : ndarray, shape (n,)
        Natural frequencies ``w_r`` [rad/s], ascending.
    P : ndarray, shape (2n, 2n), or (2n, 2r) for a truncated basis
        Modal matrix ``[y1 z1 ... yn zn]`` (Eq. 8), M-orthonormal.
    phase : str
        The phase convention fixing the rotation of each pair.
    route : str
        ``"gyroscopic"`` (2n symmetric eigenproblem),
        ``"nongyroscopic"`` (n x n singular value decomposition),
        ``"sparse"`` (the Krylov iteration of
        `workbench.numerics.eigen.quadratic_modes` for the lowest pairs), or
        ``"general"`` (a damped, circulatory or free plant:
        `workbench.numerics.eigen.general_modes`).
    blocks : ndarray, shape (n, 2, 2), or None
        The general route's 2 x 2 blocks of ``A`` (None: Eq. 11's).
    left : ndarray, shape (2n, 2n), or None
        The general route's left modal matrix ``W`` (``W^T V = I``,
        ``w = W^T x``); None: ``W^T = P^T M`` (Eq. 13).
    block_eigenvalues : ndarray of complex, shape (n, 2), or None
        The general route's eigenvalues of each block.
    kinds : tuple of str, or None
        The general route's kind of each block (`BLOCK_KINDS`).
    """

    system: GyroscopicSystem
    frequencies: FloatArray
    P: FloatArray
    phase: str = "realizable"
    route: str = "gyroscopic"
    blocks: FloatArray | None = None
    left: FloatArray | None = None
    block_eigenvalues: ComplexArray | None = None
    kinds: tuple[str, ...] | None = None

    @property
    def is_conservative(self) -> bool:
        """True for Meirovitch's real-symmetric basis (Eqs. 7-13), False for
        the general route's block form."""
        return self.blocks is None

    def require_conservative(self, what: str) -> None:
        """Refuse `what` on a general (damped, circulatory or free) basis.

        Parameters
        ----------
        what : str
            What needs the conservative basis, for the message.

        Raises
        ------
        ArgumentTypeError
            For a basis of the general route.
        """
        if not self.is_conservative:
            raise ArgumentTypeError(
                f"{what} acts on the modes of a conservative plant so far; this plant has "
                f"{self.system.nonconservative_terms()} (its modes: workbench modes, "
                "modal_analysis)"
            )

    @property
    def eigenvalues(self) -> ComplexArray:
        """The 2n (2r) eigenvalues, two per block: ``+-i w_r`` for Eq. (11)'s,
        ``sigma +- i omega`` (or two real ones) for the general route's."""
        if self.block_eigenvalues is not None:
            return self.block_eigenvalues.ravel()
        return np.column_stack([1j * self.frequencies, -1j * self.frequencies]).ravel()

    @property
    def damping_ratios(self) -> FloatArray:
        """``-Re(l) / |l|`` of each block's first eigenvalue, shape (n,): 0 for
        Eq. (11)'s blocks, NaN for rigid-body blocks; above 1 for an
        overdamped pair (``-(l1 + l2) / (2 sqrt(l1 l2))``)."""
        if self.block_eigenvalues is None:
            return np.zeros(self.n)
        first, second = self.block_eigenvalues[:, 0], self.block_eigenvalues[:, 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = -(first + second).real / (2.0 * np.sqrt(np.abs(first * second)))
        return np.where(self.frequencies > 0, ratio, np.nan)

    @property
    def damped_frequencies(self) -> FloatArray:
        """``omega`` of each oscillatory block [rad/s] (0 for the others), shape (n,)."""
        if self.block_eigenvalues is None:
            return self.frequencies
        return np.abs(self.block_eigenvalues[:, 0].imag)

    @property
    def rigid_body_modes(self) -> int:
        """``n - rank(k + h)``: the rigid-body displacement directions (0 for a
        conservative plant)."""
        return 0 if self.is_conservative else self.system.rigid_body_directions

    @property
    def n(self) -> int:
        """Number of mode pairs (degrees of freedom)."""
        return self.frequencies.size

    @property
    def A(self) -> FloatArray:
        """Block-diagonal ``blockdiag(w_r [[0, 1], [-1, 0]])``, Eq. (11); the
        general route's blocks otherwise."""
        if self.blocks is not None:
            return read_only(scipy.linalg.block_diag(*self.blocks))
        a = np.zeros((2 * self.n, 2 * self.n))
        index = np.arange(self.n)
        a[2 * index, 2 * index + 1] = self.frequencies
        a[2 * index + 1, 2 * index] = -self.frequencies
        return read_only(a)

    @cached_property
    def to_modal_matrix(self) -> FloatArray:
        """The matrix of ``w = T x``: ``P^T M`` (Eq. 13), or the general
        route's ``W^T``; shape (2r, 2n)."""
        if self.left is not None:
            return read_only(np.ascontiguousarray(self.left.T))
        return read_only(np.asarray(self.P.T @ self.system.M))

    def force_influence(self, influence: ArrayLike) -> FloatArray:
        """Modal forces per generalized force: ``[Y; Z] = B_w F``.

        ``B_w = P^T [B_q; 0]`` (Eq. 12 with ``X = [B_q F; 0]``), or for the
        general route ``W^T [m^{-1} B_q; 0]`` (the state equation
        ``x' = A x + [m^{-1} Q; 0]``).

        Parameters
        ----------
        influence : array_like, shape (n, p)
            ``B_q``: the generalized forces of each of p inputs.

        Returns
        -------
        ndarray, shape (2r, p)
        """
        b_q = np.asarray(influence, dtype=float)
        n = self.system.n
        if self.left is None:
            return np.asarray(self.P[:n].T @ b_q)
        mass = self.system.m
        forced = (
            scipy.sparse.linalg.spsolve(scipy.sparse.csc_matrix(mass), b_q)
            if scipy.sparse.issparse(mass)
            else np.linalg.solve(mass, b_q)
        )
        return np.asarray(self.left[:n].T @ np.asarray(forced).reshape(n, -1))

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the modal state ``w = [xi1, eta1, ...]``, Eq. (7)."""
        return tuple(name for r in range(1, self.n + 1) for name in (f"xi{r}", f"eta{r}"))

    @property
    def truncated(self) -> bool:
        """True if the basis holds fewer pairs than the system has coordinates
        (``modal_analysis(..., count=r)``)."""
        return self.n < self.system.n

    def _as_states(self, value: ArrayLike, name: str, size: int) -> FloatArray:
        array = as_real_array(value, name, ndim=np.ndim(value))
        if array.ndim not in (1, 2) or array.shape[0] != size:
            raise DimensionError(
                f"{name} has shape {array.shape}; expected ({size},) or ({size}, N)"
            )
        return array

    def to_modal(self, x: ArrayLike) -> FloatArray:
        """Modal coordinates ``w = P^T M x`` of physical states, Eq. (13).

        Parameters
        ----------
        x : array_like, shape (2n,) or (2n, N)
            States ``[q'; q]``, one column per time point. For a truncated
            basis, the projection on its r pairs (2r rows).

        Returns
        -------
        ndarray, shape (2n,) or (2n, N)
            ``w``; 2r rows for a truncated basis.
        """
        n = self.system.n
        x = self._as_states(x, "x", 2 * n)
        if self.left is not None:
            return self.left.T @ x
        mx = np.concatenate([self.system.m @ x[:n], self.system.k @ x[n:]])
        return self.P.T @ mx

    def to_physical(self, w: ArrayLike) -> FloatArray:
        """Physical states ``x = P w`` of modal coordinates, Eq. (9).

        Parameters
        ----------
        w : array_like, shape (2n,) or (2n, N)
            Modal states, one column per time point (2r rows for a truncated
            basis).

        Returns
        -------
        ndarray, shape (2n,) or (2n, N)
            ``x = [q'; q]``.
        """
        return self.P @ self._as_states(w, "w", 2 * self.n)

    def pair_residuals(self) -> FloatArray:
        """Relative residual of each pair as an eigenpair of ``(G, M)``, shape (r,).

        ``w_r ||T v_r - (i / w_r) v_r||_M / ||v_r||_M`` for
        ``v_r = y_r + i z_r`` and ``T = G^{-1} M``
        (`workbench.numerics.eigen.sparse_modes.pair_residuals`).

        Returns
        -------
        ndarray, shape (r,)
        """
        if not self.is_conservative:
            v = self.P
            error = state_times(self.system, v) - v @ self.A
            per_column = np.linalg.norm(error, axis=0) / np.maximum(
                np.linalg.norm(v, axis=0), np.finfo(float).tiny
            )
            radius = max(float(np.abs(self.eigenvalues).max()), np.finfo(float).tiny)
            return np.maximum(per_column[0::2], per_column[1::2]) / radius
        return pair_residuals(self.system, self.frequencies, self.P)

    def residuals(self) -> ModalResiduals:
        """Residuals of ``P^T M P = I`` and ``P^T G P = -A``, Eq. (10).

        Returns
        -------
        ModalResiduals
        """
        if self.left is not None:
            identity = np.eye(2 * self.n)
            bi = np.abs(self.left.T @ self.P - identity)
            radius = max(float(np.abs(self.eigenvalues).max()), np.finfo(float).tiny)
            decoupled = self.left.T @ state_times(self.system, self.P)
            return ModalResiduals(
                orthonormality=float(bi.max()),
                decoupling=float(np.abs(decoupled - self.A).max() / radius),
                orthonormality_scaled=float(bi.max()),
            )
        system, n = self.system, self.system.n
        top, bottom = self.P[:n], self.P[n:]
        k_bottom = system.k @ bottom
        gram = top.T @ (system.m @ top) + bottom.T @ k_bottom
        gyro = top.T @ (system.g @ top + k_bottom) - k_bottom.T @ top
        abs_top, abs_bottom = np.abs(top), np.abs(bottom)
        abs_k_bottom = np.abs(system.k) @ abs_bottom
        gram_scale = np.einsum("ij,ij->j", abs_top, np.abs(system.m) @ abs_top) + np.einsum(
            "ij,ij->j", abs_bottom, abs_k_bottom
        )
        gram_error = np.abs(gram - np.eye(2 * self.n))
        gyro_error = np.abs(gyro + self.A)
        tiny = np.finfo(float).tiny
        return ModalResiduals(
            orthonormality=float(gram_error.max()),
            decoupling=float(gyro_error.max() / max(self.frequencies.max(), tiny)),
            orthonormality_scaled=_scaled_max(gram_error, gram_scale),
        )

    def to_statespace(
        self, inputs: str = "Q", outputs: str = "x", name: str = "modal_plant"
    ) -> control.StateSpace:
        """The decoupled plant ``w' = A w + P^T X`` (Eq. 12) as StateSpace.

        Parameters
        ----------
        inputs : {'Q', 'U'}
            ``'Q'``: generalized forces (``X = [Q; 0]``, input matrix the
            first n rows of P, transposed); ``'U'``: the 2n generalized
            input of Eq. (14) (input matrix ``P^T``).
        outputs : {'x', 'w'}
            ``'x'``: physical states ``x = P w`` named like the plant's;
            ``'w'``: the modal state itself.
        name : str
            System name for `control.interconnect`.

        Returns
        -------
        control.StateSpace
            States ``w`` named ``xi<r>``, ``eta<r>``.
        """
        n, system = self.system.n, self.system
        if inputs == "Q" and self.left is not None:
            b, input_names = mass_solve(system, self.left[:n]).T, system.force_names
        elif inputs == "Q":
            b, input_names = self.P[:n].T, system.force_names
        elif inputs == "U" and self.left is not None:
            raise ArgumentTypeError(
                "inputs='U' (the generalized input of Eq. 14) is defined for a conservative "
                f"plant; this one has {system.nonconservative_terms()}: use inputs='Q'"
            )
        elif inputs == "U":
            b, input_names = self.P.T, system.generalized_input_names
        else:
            raise ArgumentError(f"inputs must be 'Q' or 'U'; got {described(inputs)}")
        if outputs == "x":
            c, output_names = self.P, system.state_names
        elif outputs == "w":
            c, output_names = np.eye(2 * n), self.state_names
        else:
            raise ArgumentError(f"outputs must be 'x' or 'w'; got {described(outputs)}")
        import control

        return control.ss(
            self.A,
            b,
            c,
            np.zeros((c.shape[0], b.shape[1])),
            states=list(self.state_names),
            inputs=list(input_names),
            outputs=list(output_names),
            name=name,
        )

    def rotated(self, angles: ArrayLike) -> ModalBasis:
        """The basis with each pair turned in its plane by ``angles`` [rad].

        ``y' = cos a y + sin a z``, ``z' = -sin a y + cos a z`` (the complex
        mode times ``exp(-i a)``): ``P`` stays M-orthonormal and ``A``
        unchanged. A scalar turns every pair alike.

        Parameters
        ----------
        angles : float or array_like, shape (n,)
            One angle for all pairs, or one per pair [rad].

        Returns
        -------
        ModalBasis
            Its phase ``"rotated"``.
        """
        self.require_conservative("rotated")
        angles = as_real_array(angles, "angles", ndim=np.ndim(angles))
        if angles.ndim > 1 or angles.size not in (1, self.n):
            raise DimensionError(
                f"angles has shape {angles.shape}; expected a scalar or ({self.n},)"
            )
        angles = np.broadcast_to(angles, (self.n,))
        p = _rotate_pairs(np.array(self.P), angles.copy(), np.ones(self.n))
        return ModalBasis(
            system=self.system,
            frequencies=self.frequencies,
            P=read_only(p),
            phase="rotated",
            route=self.route,
        )

    def energy_shares(self) -> FloatArray:
        """Share of each coordinate in each mode's energy, shape (n, n).

        For a truncated basis, shape (n, r). Entry ``[j, r]`` is
        ``(m_jj |v_j|^2 + k_jj |q_j|^2) / sum`` for the complex mode
        ``y_r + i z_r = [v; q]``; columns sum to one.

        Returns
        -------
        ndarray, shape (n, n) or (n, r)
        """
        n, system = self.system.n, self.system
        complex_modes = self.P[:, 0::2] + 1j * self.P[:, 1::2]
        if not self.is_conservative:  # kinetic against |l|^2 m: equal parts for an undamped mode
            mass = system.m.diagonal()[:, None]
            energy = mass * np.abs(complex_modes[:n]) ** 2 + mass * (
                self.frequencies[None, :] ** 2 * np.abs(complex_modes[n:]) ** 2
            )
            return energy / np.maximum(energy.sum(axis=0), np.finfo(float).tiny)
        energy = (
            system.m.diagonal()[:, None] * np.abs(complex_modes[:n]) ** 2
            + system.k.diagonal()[:, None] * np.abs(complex_modes[n:]) ** 2
        )
        return energy / energy.sum(axis=0)

    def to_pandas(self) -> pd.DataFrame:
        """Table of the modes: frequencies and dominant coordinate.

        Returns
        -------
        pandas.DataFrame
            One row per mode pair (index ``mode``, from 1).
        """
        shares = self.energy_shares()
        dominant = np.argmax(shares, axis=0)
        columns: dict[str, object] = {
            "frequency [rad/s]": self.frequencies,
            "frequency [Hz]": self.frequencies / (2.0 * np.pi),
        }
        with np.errstate(divide="ignore"):
            columns["period [s]"] = 2.0 * np.pi / self.frequencies
        if not self.is_conservative:
            columns["damped frequency [rad/s]"] = self.damped_frequencies
            columns["damping ratio"] = self.damping_ratios
            columns["kind"] = list(self.kinds or ())
        columns["dominant coordinate"] = [self.system.coordinates[j] for j in dominant]
        columns["energy share"] = shares[dominant, np.arange(self.n)]
        import pandas as pd

        return pd.DataFrame(columns, index=pd.RangeIndex(1, self.n + 1, name="mode"))

    def _summary(self) -> str:
        """Frequency range and residuals, one line (for `__repr__` and the HTML caption)."""
        size = f"{self.n} of n={self.system.n} pairs" if self.truncated else f"n={self.n}"
        parts = [f"{size}, route={self.route!r}, phase={self.phase!r}"]
        if self.rigid_body_modes:
            parts.append(f"{self.rigid_body_modes} rigid-body")
        if self.n:
            parts.append(
                f"frequencies {fmt(self.frequencies[0])} to {fmt(self.frequencies[-1])} rad/s"
            )
        if self.system.n <= _REPR_RESIDUALS_MAX_N or (
            self.truncated and self.n <= _REPR_RESIDUALS_MAX_N
        ):
            residuals = self.residuals()
            parts.append(
                f"residuals: orthonormality {fmt(residuals.orthonormality, 2)}, "
                f"decoupling {fmt(residuals.decoupling, 2)}"
            )
        return ", ".join(parts)

    def _repr_html_(self) -> str:
        frame = self.to_pandas()
        columns = ["mode", *frame.columns]
        rows = [
            (index, *values)
            for index, values in zip(frame.index, frame.to_numpy().tolist(), strict=True)
        ]
        return html_grid(columns, rows, caption=f"ModalBasis({self._summary()})")

    def __repr__(self) -> str:
        return one_line("ModalBasis", [self._summary()])


def mass_solve(system: GyroscopicSystem, rhs: FloatArray) -> FloatArray:
    """``m^{-1} rhs`` with the plant's own factor (dense or sparse).

    Parameters
    ----------
    system : GyroscopicSystem
        The plant.
    rhs : ndarray, shape (n,) or (n, k)
        Right-hand side(s).

    Returns
    -------
    ndarray, the shape of `rhs`
    """
    factor = system.m_factor
    if isinstance(factor, np.ndarray):
        return scipy.linalg.cho_solve((factor, True), rhs)
    return factor.solve(rhs)


def state_times(system: GyroscopicSystem, x: FloatArray) -> FloatArray:
    """``A_x x`` without forming ``A_x``: ``[-m^{-1} ((g + c) v + (k + h) q); v]``.

    Parameters
    ----------
    system : GyroscopicSystem
        The plant (dense or sparse).
    x : ndarray, shape (2n,) or (2n, k)
        States ``[v; q]``.

    Returns
    -------
    ndarray, the shape of `x`
    """
    n = system.n
    top, bottom = x[:n], x[n:]
    force = system.velocity_matrix @ top + system.stiffness_matrix @ bottom
    return np.concatenate([-mass_solve(system, force), top])


def state_matrix_of(system: GyroscopicSystem) -> FloatArray:
    """The state matrix ``A_x`` of a dense plant, ``x' = A_x x + B Q``.

    Parameters
    ----------
    system : GyroscopicSystem
        A dense plant.

    Returns
    -------
    ndarray, shape (2n, 2n)
    """
    return state_matrix(np.asarray(system.m), system.velocity_matrix, system.stiffness_matrix)


def _general_basis(system: GyroscopicSystem, count: int | None) -> ModalBasis:
    """The general route: the real block form of a damped, circulatory or free plant
    (its lowest `count` blocks by shift-invert for a large sparse one)."""
    if system.is_sparse and count is not None and count <= sparse_pair_limit(system.n):
        modes, left_matrix = lowest_general_modes(
            system.m, system.velocity_matrix, system.stiffness_matrix, count
        )
        route = "general sparse"
    else:
        dense = system.dense()
        modes = general_modes(np.asarray(dense.m), dense.velocity_matrix, dense.stiffness_matrix)
        left_matrix = np.asarray(np.linalg.solve(modes.right, np.eye(2 * system.n)).T, dtype=float)
        route = "general"
        if count is not None:  # the lowest blocks: W^T V = I holds on any subset
            keep = slice(0, 2 * count)
            modes = GeneralModes(
                blocks=modes.blocks[:count],
                right=modes.right[:, keep],
                eigenvalues=modes.eigenvalues[:count],
                kinds=modes.kinds[:count],
                rigid_body_directions=modes.rigid_body_directions,
            )
            left_matrix = left_matrix[:, keep]
    right = read_only(np.ascontiguousarray(modes.right))
    left = read_only(np.ascontiguousarray(left_matrix))
    pairs = modes.eigenvalues
    natural = np.sqrt(np.abs(pairs[:, 0] * pairs[:, 1]))
    return ModalBasis(
        system=system,
        frequencies=read_only(natural),
        P=right,
        phase="general",
        route=route,
        blocks=read_only(modes.blocks),
        left=left,
        block_eigenvalues=read_only(pairs),
        kinds=modes.kinds,
    )


def _pair_count(count: object, n: int) -> int | None:
    """`count` checked: None or an integer from 1 to n."""
    if count is None:
        return None
    if not isinstance(count, (int, np.integer)) or isinstance(count, bool):
        raise ArgumentTypeError(f"count must be an integer number of pairs; got {described(count)}")
    if not 1 <= count <= n:
        raise ArgumentError(f"count must be between 1 and n = {n} pairs; got {count}")
    return int(count)


def sparse_pair_limit(n: int) -> int:
    """The most pairs `modal_analysis` computes by the sparse route (beyond, dense is cheaper).

    Parameters
    ----------
    n : int
        The order of a sparse system.

    Returns
    -------
    int
        0 for a system small enough to be analysed densely.
    """
    return (n - 1) // 4 if n > 200 else 0


def _dense_pairs(
    system: GyroscopicSystem,
) -> tuple[FloatArray, FloatArray, tuple[FloatArray, ...], str]:
    """The full dense analysis: frequencies, P (not yet phased), energy Gram, route."""
    n = system.n
    m_factor, k_factor = system.m_factor, system.k_factor
    # a dense system: its factors are the dense Cholesky factors
    assert isinstance(m_factor, np.ndarray) and isinstance(k_factor, np.ndarray)
    m_inverse = lower_inverse(m_factor)
    if system.is_gyroscopic:
        frequencies, modal = gyroscopic_modes(m_inverse, k_factor, system.g)
        route = "gyroscopic"
    else:
        frequencies, modal = nongyroscopic_modes(m_inverse, k_factor)
        route = "nongyroscopic"
    order = np.argsort(frequencies, kind="stable")
    if np.any(order != np.arange(n)):
        columns = np.column_stack([2 * order, 2 * order + 1]).ravel()
        frequencies, modal = frequencies[order], modal[:, columns]
    energy = _energy_gram(modal[n:, 0::2], modal[n:, 1::2])  # L_k^T q: energy norm
    p = np.asfortranarray(modal)  # x = L^{-T} v, in place
    lower_times(m_inverse, p[:n], transpose=True)
    lower_solve(k_factor, p[n:], transpose=True)
    return frequencies, p, energy, route


def _checked_count(system: object, phase: object, count: object) -> int | None:
    """`modal_analysis`'s arguments checked: the pair count (None: all)."""
    if not isinstance(system, GyroscopicSystem):
        raise ArgumentTypeError(f"system must be a GyroscopicSystem; got {described(system)}")
    if phase not in PHASE_CONVENTIONS:
        raise ArgumentError(
            f"phase must be one of {', '.join(map(repr, PHASE_CONVENTIONS))}; "
            f"got {described(phase)}"
        )
    return _pair_count(count, system.n)


def _unphased_pairs(
    system: GyroscopicSystem, count: int | None
) -> tuple[FloatArray, FloatArray, tuple[FloatArray, ...], FloatArray, str]:
    """The lowest `count` pairs (None: all) before their phase is fixed.

    Returns the frequencies, ``P`` (F-ordered, writeable), the energy Gram
    of `_phase`, the diagonal of ``k`` and the route.
    """
    if system.is_sparse and count is not None and count <= sparse_pair_limit(system.n):
        frequencies, p = lowest_pairs_quadratic(system, count)
        energy: tuple[FloatArray, ...] = _stiffness_gram(system.k, p)
        k_diagonal = system.k.diagonal()
        route = "sparse"
    else:
        dense = system.dense()
        frequencies, p, energy, route = _dense_pairs(dense)
        k_diagonal = np.diag(dense.k)
        if count is not None:
            columns = slice(0, 2 * count)
            frequencies, p = frequencies[:count], np.array(p[:, columns], order="F")
            energy = tuple(part[:count] for part in energy)
    return frequencies, p, energy, k_diagonal, route


def modal_analysis(
    system: GyroscopicSystem, *, phase: str = "realizable", count: int | None = None
) -> ModalBasis:
    """Meirovitch's gyroscopic modal analysis of `system`, Sec. II.

    Parameters
    ----------
    system : GyroscopicSystem
        The plant; `m` and `k` positive definite (checked at its
        construction).
    count : int, optional
        Number r of lowest pairs wanted (default: all n).
    phase : {'realizable', 'largest'}
        Convention for the rotation of each pair ``(y_r, z_r)`` in its own
        plane, which leaves ``P`` M-orthonormal and ``A`` unchanged
        (docs/theory.md, "The phase of each pair").

        ``'realizable'``: the rotation that minimizes the potential energy
        ``z_q^T k z_q`` of the displacement part of ``z_r`` (equivalently,
        maximizes that of ``y_r``: the mode "as real as possible"). A modal
        force ``Z_r`` along ``z_r`` needs the generalized input
        ``U = M z_r Z_r`` of Eq. (14), whose distance from the realizable
        form ``[Q; 0]`` in the norm ``U^T M^{-1} U`` is exactly
        ``|Z_r| sqrt(z_q^T k z_q)``: this convention makes the paper's laws
        (``Y_r = 0``) as realizable as a rotation can. For ``g = 0`` it
        gives ``y_r = [0; phi_r]``, ``z_r = [w_r phi_r; 0]``, fully
        realizable. Sign: the largest stiffness-scaled displacement of
        ``y_r`` is positive. Where the energy does not depend on the
        rotation (circular modes), as ``'largest'``.

        ``'largest'``: the rotation that makes the largest stiffness-scaled
        complex displacement ``sqrt(k_jj) (y_q + i z_q)_j`` real and
        positive (the usual normalization of complex eigenvectors).

    Returns
    -------
    ModalBasis
        Frequencies (ascending), ``P`` (Eq. 8) and ``A`` (Eq. 11), with
        ``P^T M P = I`` and ``P^T G P = -A`` (Eq. 10); with `count`, the
        lowest r pairs (``P`` of shape 2n x 2r, a truncated basis).

    Notes
    -----
    For ``g != 0`` the cost is one symmetric eigendecomposition of order
    2n plus a few n x n matrix products; for ``g = 0``, one n x n singular
    value decomposition. See the module docstring and docs/theory.md.
    A sparse system with `count` (below about n/4, n > 200) takes the
    sparse route (``"sparse"``): a Krylov iteration on ``T = G^{-1} M`` that
    keeps n-size vectors only (`workbench.numerics.eigen.quadratic_modes`), which
    never forms a dense 2n x 2n matrix; without `count` it is analysed
    densely (refused above `DENSE_LIMIT`).

    Examples
    --------
    Two uncoupled oscillators with frequencies 1 and 2 rad/s:

    >>> import numpy as np
    >>> from workbench import GyroscopicSystem, modal_analysis
    >>> modes = modal_analysis(GyroscopicSystem(np.eye(2), np.zeros((2, 2)),
    ...                                         np.diag([4.0, 1.0])))
    >>> modes.frequencies
    array([1., 2.])
    >>> modes.residuals().worst < 1e-14
    True
    >>> modes.P[2:, 0]  # y_1 = [0; phi_1] for g = 0
    array([0., 1.])
    """
    count = _checked_count(system, phase, count)
    if not system.is_conservative:
        return _general_basis(system, count)
    frequencies, p, energy, k_diagonal, route = _unphased_pairs(system, count)
    angles, signs = _phase(p, energy, k_diagonal, phase)
    _rotate_pairs(p, angles, signs)
    return ModalBasis(
        system=system,
        frequencies=read_only(frequencies),
        P=read_only(p),
        phase=phase,
        route=route,
    )
