r"""Batched Campbell diagram: the natural frequencies over the spin rate.

For ``m q'' + Omega g_1 q' + k q = Q`` with `m` and `k` fixed (symmetric
positive definite) and the gyroscopic matrix linear in the spin rate, the
natural frequencies ``w_r(Omega)`` (eigenvalues ``+- i w_r`` of the state
matrix) are computed for many spin rates at once, from blocks factored
once (see docs/theory.md, "Campbell diagram, batched").

With ``m = L_m L_m^T``, ``k = L_k L_k^T`` the state equations become
``v' = -S v`` with the real skew-symmetric

.. math:: S(\Omega) = \begin{bmatrix} \Omega S_1 & B \\ -B^T & 0 \end{bmatrix},
          \quad S_1 = L_m^{-1} g_1 L_m^{-T}, \quad B = L_m^{-1} L_k ,

whose eigenvalues are ``+- i w_r``: the ``w_r`` are its singular values,
each twice. Two routes:

``"planes"``
    When the coordinates split into two sets ("planes") that `m` and `k`
    do not couple and that `g_1` couples only with each other (a rotor on
    bearings without cross-coupling, in the coordinates ``x, y`` and the
    two tilts: `coordinate_planes` finds the split), a permutation turns
    ``S`` into ``[[0, C], [-C^T, 0]]`` with the n x n

    .. math:: C(\Omega) = \begin{bmatrix} \Omega C_{12} & B_1 \\
              -B_2^T & 0 \end{bmatrix}, \quad
              C_{12} = L_{m1}^{-1} g_{12} L_{m2}^{-T}, \quad
              B_i = L_{mi}^{-1} L_{ki},

    and the ``w_r`` are the singular values of ``C``, each once: one n x n
    singular value problem per speed instead of the 2n x 2n nonsymmetric
    eigenvalue problem.
``"general"``
    Otherwise the singular values of the 2n x 2n ``S`` (each twice; the
    two copies are averaged).

The blocks are formed once; each speed costs the assembly of ``C(Omega)``
(``S(Omega)``), a scaled copy, and all speeds go to LAPACK in one stacked
call (`numpy.linalg.svd` without vectors: a bidiagonalization and the
bidiagonal singular values). Nothing is squared: the error of a frequency
is about ``eps w_max`` in absolute terms (the bound of a backward-stable
eigenvalue solver of the state matrix, such as `scipy.linalg.eig`),
including the low, backward-whirl frequencies that fall towards zero at
high spin rates; the symmetric ``C^T C`` (eigenvalues ``w^2``) would err by
``eps w_max^2`` in ``w^2``, a relative error ``eps (w_max / w)^2``.

Damped plants, ``m q'' + (d_0 + Omega d_1) q' + (s_0 + Omega s_1) q = Q``
(damping and circulatory forces; the gyroscopic and the circulatory parts
of internal damping growing with the spin rate), have a spectrum with no
symmetry beyond complex conjugation, so no smaller problem has the same
eigenvalues: each speed is one 2n x 2n nonsymmetric eigenvalue problem of
the state matrix. `damped_campbell_problem` solves with ``m`` once for
``A(Omega) = A_0 + Omega A_1`` (exactly affine in the spin rate), forms
the state matrices of all speeds in one stacked array and sends them to
LAPACK in one `numpy.linalg.eigvals` call (``geev`` without vectors,
balanced): the per-call overhead of a loop goes, the LAPACK work is the
loop's.
"""

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.csgraph
from numpy.typing import NDArray

from ..checks import (
    as_square_matrix,
    as_vector,
    cholesky_factor,
    described,
    read_only,
    symmetrized,
)
from ..errors import ArgumentError
from ..numerics.eigen.skew_modes import skew_congruence
from ..types import ArrayLike, BoolArray, ComplexArray, FloatArray, SparseMatrix

__all__ = [
    "CampbellProblem",
    "DampedCampbellProblem",
    "campbell_frequencies",
    "campbell_problem",
    "coordinate_planes",
    "damped_campbell_problem",
]

#: Entries of `m`, `k` below ``PLANE_RTOL sqrt(|a_ii a_jj|)`` and of
#: ``Omega_max g_1`` below ``PLANE_RTOL (m_ii k_ii m_jj k_jj)^(1/4)`` count as
#: zero when looking for the planes (a change of the size of the rounding
#: of the matrices' own entries, far below the rounding of the solvers).
PLANE_RTOL = 1e-15

#: Largest number of float64 entries of one stacked batch (speeds x n x n).
_BATCH_ENTRIES = 4_000_000

_METHODS = ("auto", "planes", "general")


def coordinate_planes(
    m: FloatArray, g: FloatArray, k: FloatArray, *, scale: float = 1.0, rtol: float = PLANE_RTOL
) -> BoolArray | None:
    """Split the coordinates into two planes, if `m`, `g`, `k` allow it.

    The split is a set of coordinates ``P`` such that `m` and `k` couple no
    coordinate of ``P`` with one outside it and `g` couples none within
    ``P`` or within its complement (a two-colouring of the coordinates in
    which `m`, `k` join equal colours and `g` different ones).

    Parameters
    ----------
    m, g, k : ndarray, shape (n, n)
        Mass (symmetric positive definite), gyroscopic (skew) and
        stiffness (symmetric positive definite) matrices.
    scale : float
        Factor on `g` (the largest spin rate) for the zero test.
    rtol : float
        Relative size below which an entry counts as zero (see
        `PLANE_RTOL`).

    Returns
    -------
    ndarray of bool, shape (n,), or None
        True for the coordinates of the second plane (the first
        coordinate is in the first); None if no split exists.
    """
    m_diagonal, k_diagonal = np.abs(np.diag(m)), np.abs(np.diag(k))
    same = (np.abs(m) > rtol * np.sqrt(np.outer(m_diagonal, m_diagonal))) | (
        np.abs(k) > rtol * np.sqrt(np.outer(k_diagonal, k_diagonal))
    )
    energy = np.sqrt(np.sqrt(m_diagonal * k_diagonal))
    cross = np.abs(scale * g) > rtol * np.outer(energy, energy)
    # the signed double cover: coordinate i as i (colour 0) and i + n (colour 1);
    # m, k join equal colours, g different ones; a split exists iff no i is
    # connected to its own copy i + n
    n = m.shape[0]
    graph = np.block([[same, cross], [cross, same]])
    _, labels = scipy.sparse.csgraph.connected_components(  # symmetric: strong = weak
        scipy.sparse.csr_array(graph), directed=True, connection="strong"
    )
    if np.any(labels[:n] == labels[n:]):
        return None
    second = labels[:n] > labels[n:]  # the same side of its pair for a whole component
    return second ^ second[0]


@dataclass(frozen=True, eq=False)
class CampbellProblem:
    """The factored blocks of a Campbell diagram (made by `campbell_problem`).

    Attributes
    ----------
    n : int
        Number of coordinates (and of frequencies per speed).
    method : str
        ``"planes"`` (n x n problems) or ``"general"`` (2n x 2n).
    second_plane : ndarray of bool or None
        For ``"planes"``, the coordinates of the second plane.
    """

    n: int
    method: str
    second_plane: BoolArray | None
    _blocks: tuple[FloatArray, ...] = field(repr=False)

    def frequencies(self, spin_rates: ArrayLike) -> FloatArray:
        """The natural frequencies at each spin rate.

        Parameters
        ----------
        spin_rates : array_like, shape (N,)
            [rad/s], any sign and order.

        Returns
        -------
        ndarray, shape (N, n)
            Row i: the n frequencies ``w_r > 0`` at ``spin_rates[i]``,
            ascending [rad/s].
        """
        rates = as_vector(spin_rates, "spin_rates")
        size = self.n if self.method == "planes" else 2 * self.n
        result = np.empty((rates.size, self.n))
        chunk = max(1, _BATCH_ENTRIES // (size * size))
        for start in range(0, rates.size, chunk):
            part = slice(start, start + chunk)
            result[part] = self._solve(rates[part])
        return result

    def _solve(self, rates: FloatArray) -> NDArray[np.floating]:
        if self.method == "planes":
            c12, b1, b2 = self._blocks
            n1 = b1.shape[0]
            stack = np.zeros((rates.size, self.n, self.n))
            stack[:, :n1, : self.n - n1] = rates[:, None, None] * c12
            stack[:, :n1, self.n - n1 :] = b1
            stack[:, n1:, : self.n - n1] = -b2.T
            return np.linalg.svd(stack, compute_uv=False)[:, ::-1]
        s1, b = self._blocks
        n = self.n
        stack = np.zeros((rates.size, 2 * n, 2 * n))
        stack[:, :n, :n] = rates[:, None, None] * s1
        stack[:, :n, n:] = b
        stack[:, n:, :n] = -b.T
        values = np.linalg.svd(stack, compute_uv=False)[:, ::-1]
        return 0.5 * (values[:, 0::2] + values[:, 1::2])


def _lower_solve(lower: FloatArray, matrix: FloatArray) -> FloatArray:
    return scipy.linalg.solve_triangular(lower, matrix, lower=True, check_finite=False)


def _plane_blocks(
    m: FloatArray, g: FloatArray, k: FloatArray, second: BoolArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``C_12``, ``B_1``, ``B_2`` of ``C(Omega)`` for the split `second`."""
    one, two = np.flatnonzero(~second), np.flatnonzero(second)
    factors = []
    for plane in (one, two):
        if plane.size == 0:  # no gyroscopic coupling: C = B_1
            factors.append((np.zeros((0, 0)), np.zeros((0, 0))))
            continue
        factors.append(
            (
                cholesky_factor(m[np.ix_(plane, plane)], "m"),
                cholesky_factor(k[np.ix_(plane, plane)], "k", stiffness=True),
            )
        )
    (lm1, lk1), (lm2, lk2) = factors
    b1 = _lower_solve(lm1, lk1)
    if two.size == 0:
        return np.zeros((one.size, 0)), b1, np.zeros((0, 0))
    b2 = _lower_solve(lm2, lk2)
    c12 = _lower_solve(lm2, _lower_solve(lm1, g[np.ix_(one, two)]).T).T
    return c12, b1, b2


def _general_blocks(m: FloatArray, g: FloatArray, k: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``S_1`` and ``B`` of ``S(Omega)``."""
    lm, lk = cholesky_factor(m, "m"), cholesky_factor(k, "k", stiffness=True)
    return skew_congruence(lm, g, solve=True), _lower_solve(lm, lk)


def _dense(value: ArrayLike | SparseMatrix) -> ArrayLike:
    """A `scipy.sparse` matrix as a dense array (the solver is dense); else as is."""
    if scipy.sparse.issparse(value):
        sparse: SparseMatrix = value  # scipy has no stubs: issparse narrows nothing
        return sparse.toarray()
    return value


def campbell_problem(
    m: ArrayLike | SparseMatrix,
    g_unit: ArrayLike | SparseMatrix,
    k: ArrayLike | SparseMatrix,
    *,
    method: str = "auto",
    max_spin_rate: float = 1.0,
) -> CampbellProblem:
    """Factor `m` and `k` once for `CampbellProblem.frequencies`.

    Parameters
    ----------
    m, k : array_like or scipy.sparse matrix, shape (n, n)
        Mass and stiffness, symmetric positive definite, the same at every
        spin rate (sparse input is made dense: the solver is dense).
    g_unit : array_like, shape (n, n)
        The gyroscopic matrix at unit spin rate (skew-symmetric): at spin
        rate ``Omega`` the plant is ``m q'' + Omega g_unit q' + k q = Q``.
    method : {'auto', 'planes', 'general'}
        ``'auto'``: ``'planes'`` where `coordinate_planes` finds a split,
        else ``'general'``; ``'planes'`` raises if there is no split.
    max_spin_rate : float
        The largest ``|Omega|`` to be asked for, for the zero test of
        `coordinate_planes`.

    Returns
    -------
    CampbellProblem

    Raises
    ------
    ArgumentError
        For an unknown `method`, or ``'planes'`` without a split.
    NotPositiveDefiniteError, NotSymmetricError, DimensionError
        For unusable matrices.
    """
    if method not in _METHODS:
        raise ArgumentError(f"method must be one of {_METHODS}; got {described(method)}")
    m, g_unit, k = (_dense(value) for value in (m, g_unit, k))
    m = symmetrized(as_square_matrix(m, "m"), "m")
    n = m.shape[0]
    g = symmetrized(as_square_matrix(g_unit, "g_unit", size=n, size_from="m"), "g_unit", skew=True)
    k = symmetrized(as_square_matrix(k, "k", size=n, size_from="m"), "k")
    second = None
    if method != "general":
        second = coordinate_planes(m, g, k, scale=abs(float(max_spin_rate)))
        if second is None and method == "planes":
            raise ArgumentError(
                "method='planes' needs coordinates that split into two planes "
                "(m, k coupling within each, g only across); these matrices do not split"
            )
    if second is None:
        return CampbellProblem(n, "general", None, _general_blocks(m, g, k))
    return CampbellProblem(n, "planes", read_only(second), _plane_blocks(m, g, k, second))


def campbell_frequencies(
    m: ArrayLike | SparseMatrix,
    g_unit: ArrayLike | SparseMatrix,
    k: ArrayLike | SparseMatrix,
    spin_rates: ArrayLike,
    *,
    method: str = "auto",
) -> FloatArray:
    """Natural frequencies of ``m q'' + Omega g_unit q' + k q = 0`` over Omega.

    The batched Campbell diagram: `m` and `k` are factored once, each
    spin rate costs one singular value problem without vectors (n x n
    where the coordinates split into planes, see `coordinate_planes`; else
    2n x 2n), all speeds in stacked LAPACK calls; see the module docstring
    for the accuracy (an absolute error of about ``eps w_max``, nothing
    squared).

    Parameters
    ----------
    m, g_unit, k : array_like, shape (n, n)
        See `campbell_problem`.
    spin_rates : array_like, shape (N,)
        [rad/s].
    method : {'auto', 'planes', 'general'}
        See `campbell_problem`.

    Returns
    -------
    ndarray, shape (N, n)
        Row i: the frequencies ``w_r > 0`` at ``spin_rates[i]``, ascending
        (the open-loop eigenvalues are ``+- i w_r``).

    Examples
    --------
    A symmetric rotor on isotropic springs splits its frequency 2 into a
    forward and a backward whirl, ``sqrt(4 + Omega^2 / 4) +- Omega / 2``:

    >>> import numpy as np
    >>> from workbench.analysis.campbell import campbell_frequencies
    >>> w = campbell_frequencies(np.eye(2), [[0, 1], [-1, 0]], 4 * np.eye(2), [0.0, 3.0])
    >>> np.round(w, 6)
    array([[2., 2.],
           [1., 4.]])
    """
    rates = as_vector(spin_rates, "spin_rates")
    top = float(np.abs(rates).max()) if rates.size else 1.0
    return campbell_problem(m, g_unit, k, method=method, max_spin_rate=top).frequencies(rates)


@dataclass(frozen=True, eq=False)
class DampedCampbellProblem:
    """The state matrices ``A(Omega) = A_0 + Omega A_1`` of a damped spinning plant.

    Made by `damped_campbell_problem`: ``A_0 = [[-m^-1 d_0, -m^-1 s_0], [I,
    0]]`` and ``A_1 = [[-m^-1 d_1, -m^-1 s_1], [0, 0]]`` in the state
    ``[q'; q]``.

    Attributes
    ----------
    n : int
        Number of coordinates (2n eigenvalues per speed).
    """

    n: int
    _a0: FloatArray = field(repr=False)
    _a1: FloatArray = field(repr=False)

    def state_matrix(self, spin_rate: float) -> FloatArray:
        """``A(Omega) = A_0 + Omega A_1``.

        Parameters
        ----------
        spin_rate : float
            [rad/s].

        Returns
        -------
        ndarray, shape (2n, 2n)
        """
        return self._a0 + float(spin_rate) * self._a1

    def eigenvalues(self, spin_rates: ArrayLike) -> ComplexArray:
        """The 2n eigenvalues of the state matrix at each spin rate.

        Parameters
        ----------
        spin_rates : array_like, shape (N,)
            [rad/s], any sign and order.

        Returns
        -------
        ndarray of complex, shape (N, 2n)
            Row i: the eigenvalues at ``spin_rates[i]`` in LAPACK's order
            (a conjugate pair adjacent, the upper one first; a real
            eigenvalue with an imaginary part of exactly zero).
        """
        rates = as_vector(spin_rates, "spin_rates")
        size = 2 * self.n
        result = np.empty((rates.size, size), dtype=complex)
        chunk = max(1, _BATCH_ENTRIES // (size * size))
        for start in range(0, rates.size, chunk):
            part = rates[start : start + chunk]
            stack = part[:, None, None] * self._a1
            stack += self._a0
            result[start : start + part.size] = np.linalg.eigvals(stack)
        return result


def damped_campbell_problem(
    m: ArrayLike | SparseMatrix,
    d: ArrayLike | SparseMatrix,
    s: ArrayLike | SparseMatrix,
    *,
    d_per_rate: ArrayLike | SparseMatrix | None = None,
    s_per_rate: ArrayLike | SparseMatrix | None = None,
) -> DampedCampbellProblem:
    """Solve with `m` once for the eigenvalues of a damped plant at many spin rates.

    The plant is ``m q'' + (d + Omega d_per_rate) q' + (s + Omega
    s_per_rate) q = Q``: for a `GyroscopicSystem`, ``d = g + c`` (its
    `velocity_matrix`) and ``s = k + h`` (its `stiffness_matrix`) at zero
    spin rate; the parts per unit spin rate are the gyroscopic matrix and
    the circulatory matrix of internal damping (a `SpinningMatrices`'
    ``g_per_rate`` and ``h_per_rate``).

    Parameters
    ----------
    m : array_like or scipy.sparse matrix, shape (n, n)
        Mass, symmetric positive definite (sparse input is made dense: the
        solver is dense).
    d, s : array_like or scipy.sparse matrix, shape (n, n)
        Velocity and displacement matrices at zero spin rate.
    d_per_rate, s_per_rate : array_like or scipy.sparse matrix, shape (n, n), optional
        Their parts per unit spin rate (default zero).

    Returns
    -------
    DampedCampbellProblem

    Raises
    ------
    NotPositiveDefiniteError, NotSymmetricError, DimensionError
        For unusable matrices.

    Examples
    --------
    A Jeffcott rotor with external damping 0.8 and internal damping 0.5
    (``d = c_e + c_i``, ``s_per_rate = c_i J``): its forward whirl turns
    unstable above ``w_n (1 + c_e / c_i) = 52`` rad/s:

    >>> import numpy as np
    >>> from workbench.analysis.campbell import damped_campbell_problem
    >>> J = np.array([[0.0, 1.0], [-1.0, 0.0]])
    >>> problem = damped_campbell_problem(
    ...     2 * np.eye(2), 1.3 * np.eye(2), 800 * np.eye(2), s_per_rate=0.5 * J
    ... )
    >>> growth = problem.eigenvalues([50.0, 52.0, 54.0]).real.max(axis=1)
    >>> bool(growth[0] < 0 and abs(growth[1]) < 1e-12 and growth[2] > 0)
    True
    """
    m = symmetrized(as_square_matrix(_dense(m), "m"), "m")
    n = m.shape[0]
    named = (("d", d), ("s", s), ("d_per_rate", d_per_rate), ("s_per_rate", s_per_rate))
    parts = [
        np.zeros((n, n))
        if value is None
        else as_square_matrix(_dense(value), name, size=n, size_from="m")
        for name, value in named
    ]
    factor = cholesky_factor(m, "m")
    solved = scipy.linalg.cho_solve((factor, True), np.hstack(parts), check_finite=False)
    m_d, m_s, m_d1, m_s1 = np.hsplit(solved, 4)
    a0 = np.block([[-m_d, -m_s], [np.eye(n), np.zeros((n, n))]])
    a1 = np.zeros((2 * n, 2 * n))
    a1[:n, :n], a1[:n, n:] = -m_d1, -m_s1
    return DampedCampbellProblem(n, read_only(a0), read_only(a1))
