r"""Real block-diagonal modal form of a general second-order plant.

The plant ``m q'' + d q' + s q = Q`` with ``d = g + c`` (gyroscopic plus
damping) and ``s = k + h`` (stiffness plus circulatory), in the state
``x = [q'; q]``, has the state matrix

.. math:: A = \begin{bmatrix} -m^{-1} d & -m^{-1} s \\ I & 0 \end{bmatrix}.

Its real block-diagonal form ``A V = V J`` (``J = blockdiag(J_r)``, 2 x 2
blocks) holds three kinds of block:

- ``"oscillatory"``: ``J_r = [[sigma, omega], [-omega, sigma]]`` for the
  eigenvalues ``sigma +- i omega`` (``omega > 0``); ``V_r = [a, b]`` with
  ``a + i b`` the eigenvector of ``sigma + i omega``;
- ``"rigid"``: the Jordan block ``[[0, 1], [0, 0]]`` of a rigid-body mode
  ``r`` (``s r = 0``) that has a chain, ``V_r = [[0; r], [r; t]]`` with
  ``s t = -d r``: position and velocity along ``r``;
- ``"real"``: ``diag(l1, l2)`` for two real eigenvalues (overdamped modes,
  and the zero eigenvalues of rigid-body modes without a chain, e.g. a
  spinning free body whose velocities nutate).

How it is computed: the rigid-body directions are the null space of ``s``
(an n x n singular value decomposition) and the chains follow from the
solvability of ``s t = -d r`` on it, both exact where the state matrix's
eigensolver smears a defective zero eigenvalue over ``sqrt(eps)``; every
other eigenvalue and eigenvector is one ``scipy.linalg.eig`` of ``A``
(right vectors only). The left modal matrix ``W`` with ``W^T V = I`` is
``V^{-T}`` (one LU of V), biorthogonal by construction.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from ...errors import NumericalError
from ...types import ComplexArray, FloatArray

__all__ = [
    "GeneralModes",
    "BLOCK_KINDS",
    "general_modes",
    "lowest_general_modes",
    "state_matrix",
    "rank_tolerance",
]

#: The kinds of 2 x 2 block of the real modal form.
BLOCK_KINDS = ("rigid", "real", "oscillatory")

#: Singular values of ``s`` below this times ``n eps ||s||`` count as zero
#: (the same margin as the definiteness checks of the plant).
_RANK_RTOL = 1e3


@dataclass(frozen=True)
class GeneralModes:
    """The real block-diagonal modal form ``A V = V J`` of a state matrix.

    Attributes
    ----------
    blocks : ndarray, shape (n, 2, 2)
        The 2 x 2 blocks ``J_r``, ordered rigid, then by the modulus of
        their eigenvalues.
    right : ndarray, shape (2n, 2n)
        ``V``, two columns per block.
    eigenvalues : ndarray of complex, shape (n, 2)
        The two eigenvalues of each block (``sigma + i omega`` first).
    kinds : tuple of str
        The kind of each block, one of `BLOCK_KINDS`.
    rigid_body_directions : int
        ``n - rank(s)``: the rigid-body displacement directions.
    """

    blocks: FloatArray
    right: FloatArray
    eigenvalues: ComplexArray
    kinds: tuple[str, ...]
    rigid_body_directions: int


def state_matrix(m: FloatArray, d: FloatArray, s: FloatArray) -> FloatArray:
    """``A = [[-m^-1 d, -m^-1 s], [I, 0]]`` of ``m q'' + d q' + s q = Q``.

    Parameters
    ----------
    m : ndarray, shape (n, n)
        Symmetric positive definite mass matrix.
    d, s : ndarray, shape (n, n)
        The velocity (``g + c``) and displacement (``k + h``) matrices.

    Returns
    -------
    ndarray, shape (2n, 2n)
    """
    n = m.shape[0]
    factor = scipy.linalg.cho_factor(m, lower=True)
    m_inv_d, m_inv_s = np.hsplit(scipy.linalg.cho_solve(factor, np.hstack([d, s])), 2)
    return np.block([[-m_inv_d, -m_inv_s], [np.eye(n), np.zeros((n, n))]])


def rank_tolerance(singular_values: FloatArray, n: int) -> float:
    """The threshold below which a singular value of an n x n matrix is zero.

    Parameters
    ----------
    singular_values : ndarray
        The matrix's singular values, descending.
    n : int
        Its order.

    Returns
    -------
    float
    """
    largest = float(singular_values[0]) if singular_values.size else 0.0
    return _RANK_RTOL * n * np.finfo(float).eps * largest


def _rigid_directions(
    m: FloatArray, d: FloatArray, s: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Rigid-body directions of ``s``: (with a chain, their chain vectors, without).

    Directions are m-orthonormal; ``s t = -d r`` is solved for each direction
    that has a chain (its right side in the range of ``s``).
    """
    n = m.shape[0]
    u, sigma, vt = scipy.linalg.svd(s)
    rank = int(np.sum(sigma > rank_tolerance(sigma, n)))
    if rank == n:
        empty = np.zeros((n, 0))
        return empty, empty, empty
    null, left_null = vt[rank:].T, u[:, rank:]
    # d r must lie in the range of s (orthogonal to its left null space) for a chain
    coupling = left_null.T @ d @ null
    _, c_sigma, c_vt = scipy.linalg.svd(coupling)
    scale = max(float(np.linalg.norm(d, 2)), np.finfo(float).tiny)
    c_rank = int(np.sum(c_sigma > _RANK_RTOL * n * np.finfo(float).eps * scale))
    chained = null @ c_vt[c_rank:].T
    free = null @ c_vt[:c_rank].T

    def m_orthonormal(vectors: FloatArray) -> FloatArray:
        if not vectors.shape[1]:
            return vectors
        gram = vectors.T @ m @ vectors
        return vectors @ np.linalg.inv(np.linalg.cholesky(gram)).T

    chained, free = m_orthonormal(chained), m_orthonormal(free)
    inverse = np.where(sigma[:rank] > 0, 1.0 / np.where(sigma[:rank] > 0, sigma[:rank], 1.0), 0)
    chains = -(vt[:rank].T * inverse) @ (u[:, :rank].T @ (d @ chained))
    return chained, chains, free


def _oscillatory(vector: ComplexArray, weight: FloatArray) -> FloatArray:
    """``[a, b]`` of an eigenvector ``a + i b``: turned so that ``a`` and ``b``
    are orthogonal in `weight` with ``|a| >= |b|``, scaled to ``|a|^2 + |b|^2 = 2``,
    the largest displacement entry of ``a`` positive."""
    turn = np.exp(-0.5j * np.angle(vector @ (weight * vector)))
    vector = vector * turn
    vector = vector * np.sqrt(2.0 / np.real(np.vdot(vector, weight * vector)))
    a, b = vector.real, vector.imag
    n = a.size // 2
    top = a[n + np.argmax(np.abs(a[n:]))]
    sign = -1.0 if top < 0 else 1.0
    return np.column_stack([sign * a, sign * b])


def general_modes(m: FloatArray, d: FloatArray, s: FloatArray) -> GeneralModes:
    """The real block-diagonal modal form of ``m q'' + d q' + s q = Q``.

    Parameters
    ----------
    m : ndarray, shape (n, n)
        Symmetric positive definite mass matrix.
    d : ndarray, shape (n, n)
        The velocity matrix ``g + c``.
    s : ndarray, shape (n, n)
        The displacement matrix ``k + h`` (singular for rigid-body modes).

    Returns
    -------
    GeneralModes

    Raises
    ------
    NumericalError
        If the zero eigenvalues the rigid-body directions imply are not
        among the state matrix's smallest ones (a defect beyond the 2 x 2
        Jordan blocks of rigid-body modes).
    """
    n = m.shape[0]
    a = state_matrix(m, d, s)
    chained, chains, free = _rigid_directions(m, d, s)
    rigid_columns = [
        *(np.r_[np.zeros(n), r] for r in chained.T),
        *(np.r_[r, t] for r, t in zip(chained.T, chains.T, strict=True)),
        *(np.r_[np.zeros(n), f] for f in free.T),
    ]
    values, vectors = _deflated_eig(a, rigid_columns)
    radius = float(np.abs(values).max()) if values.size else 0.0
    weight_m = np.diag(m).copy()
    blocks, columns, pairs, kinds = [], [], [], []
    for index in range(chained.shape[1]):
        r, t = chained[:, index], chains[:, index]
        blocks.append(np.array([[0.0, 1.0], [0.0, 0.0]]))
        columns.append(np.column_stack([np.r_[np.zeros(n), r], np.r_[r, t]]))
        pairs.append((0.0, 0.0))
        kinds.append("rigid")
    reals: list[tuple[float, FloatArray]] = [
        (0.0, np.r_[np.zeros(n), free[:, index]]) for index in range(free.shape[1])
    ]
    for value, vector in zip(values, vectors.T, strict=True):
        if value.imag > 0:
            weight = np.r_[weight_m, abs(value) ** 2 * weight_m]
            blocks.append(np.array([[value.real, value.imag], [-value.imag, value.real]]))
            columns.append(_oscillatory(vector, weight))
            pairs.append((value, np.conj(value)))
            kinds.append("oscillatory")
        elif value.imag == 0:
            real = vector.real / np.linalg.norm(vector.real)
            reals.append((float(value.real), real))
    if len(reals) % 2:
        raise NumericalError(f"an odd number ({len(reals)}) of real eigenvalues")
    reals.sort(key=lambda item: (abs(item[0]), item[0]))
    for (first, u), (second, v) in zip(reals[0::2], reals[1::2], strict=True):
        blocks.append(np.diag([first, second]))
        columns.append(np.column_stack([u, v]))
        pairs.append((first, second))
        kinds.append("real")
    rank = {"rigid": 0, "real": 1, "oscillatory": 1}
    moduli = [max(abs(p[0]), abs(p[1])) for p in pairs]
    arrangement = sorted(range(len(blocks)), key=lambda i: (rank[kinds[i]], moduli[i]))
    if len(blocks) != n:
        raise NumericalError(f"{len(blocks)} blocks for n = {n} (radius {radius:.3g})")
    return GeneralModes(
        blocks=np.array([blocks[i] for i in arrangement]),
        right=np.hstack([columns[i] for i in arrangement]),
        eigenvalues=np.array([pairs[i] for i in arrangement], dtype=complex),
        kinds=tuple(kinds[i] for i in arrangement),
        rigid_body_directions=chained.shape[1] + free.shape[1],
    )


def _deflated_eig(a: FloatArray, invariant: list[FloatArray]) -> tuple[ComplexArray, ComplexArray]:
    """The eigenpairs of `a` outside the invariant subspace spanned by `invariant`.

    A defective zero eigenvalue (a rigid-body mode's Jordan block) costs
    every eigenvector of a plain ``eig`` of ``A`` about ``sqrt(eps)`` of
    accuracy; with the rigid-body subspace known exactly it is deflated
    instead: in an orthonormal basis ``[Q_r, Q_c]`` with ``Q_r`` spanning
    it, ``A`` is block upper triangular, ``eig`` of ``A_cc = Q_c^T A Q_c``
    gives the other eigenvalues and ``y``, and each eigenvector of ``A`` is
    ``Q_c y + Q_r z`` with ``(l I - A_rr) z = A_rc y``.
    """
    if not invariant:
        return scipy.linalg.eig(a, check_finite=False)
    count = len(invariant)
    q, _ = np.linalg.qr(np.column_stack(invariant), mode="complete")
    q_r, q_c = q[:, :count], q[:, count:]
    a_q = a @ q
    a_rr, a_rc, a_cc = q_r.T @ a_q[:, :count], q_r.T @ a_q[:, count:], q_c.T @ a_q[:, count:]
    values, y = scipy.linalg.eig(a_cc, check_finite=False)
    shifted = values[:, None, None] * np.eye(count) - a_rr  # nonsingular: A_rr is nilpotent
    z = np.linalg.solve(shifted, (a_rc @ y).T[:, :, None])[:, :, 0].T
    return values, q_c @ y + q_r @ z


def _turned(vector: ComplexArray, weight: FloatArray) -> tuple[ComplexArray, complex]:
    """The eigenvector scaled as `_oscillatory` scales it, and the factor used."""
    factor = np.exp(-0.5j * np.angle(vector @ (weight * vector)))
    turned = vector * factor
    scale = np.sqrt(2.0 / np.real(np.vdot(turned, weight * turned)))
    factor *= scale
    turned = turned * scale
    n = turned.size // 2
    if turned.real[n + np.argmax(np.abs(turned.real[n:]))] < 0:
        factor, turned = -factor, -turned
    return turned, complex(factor)


def lowest_general_modes(
    m: Any, d: Any, s: Any, count: int, *, tol: float = 0.0
) -> tuple[GeneralModes, FloatArray]:
    """The `count` lowest oscillatory blocks of a sparse plant, by shift-invert.

    ``eigs`` (ARPACK) on ``A^{-1} B`` of the pencil ``A x = l B x``,
    ``A = [[-d, -s], [I, 0]]``, ``B = blockdiag(m, I)``: one sparse LU of
    ``s`` (``A [u; v] = [f; g]`` gives ``u = g``, ``v = -s^{-1} (f + d g)``),
    for the right vectors, and the same LU transposed for the left ones
    (``A^T y = l B y``). The left modal rows ``W^T`` follow from the left
    vectors ``l = B y`` normalized so that ``l^T x = 1``: ``xi = 2 Re(l)^T x``,
    ``eta = -2 Im(l)^T x``.

    Parameters
    ----------
    m, d, s : scipy.sparse arrays, shape (n, n)
        Mass (symmetric positive definite), velocity and displacement
        matrices; `s` nonsingular (no rigid-body modes).
    count : int
        Number of lowest blocks (complex pairs) wanted.
    tol : float
        ARPACK's relative tolerance (0: machine precision).

    Returns
    -------
    modes : GeneralModes
        The lowest blocks, their right vectors (2n x 2 count).
    left : ndarray, shape (2n, 2 count)
        ``W`` with ``W^T V = I``.

    Raises
    ------
    NumericalError
        If a lowest eigenvalue is real (an overdamped mode: dense route), or
        a left vector does not match a right one.
    """
    import scipy.sparse  # noqa: PLC0415 - the dense route needs neither
    import scipy.sparse.linalg  # noqa: PLC0415

    n = m.shape[0]
    # s = k + h is structurally symmetric: a minimum-degree ordering of s + s^T halves the fill
    lu = scipy.sparse.linalg.splu(scipy.sparse.csc_array(s), permc_spec="MMD_AT_PLUS_A")
    d_csr, d_t = scipy.sparse.csr_array(d), scipy.sparse.csr_array(d.T)

    def right(x: FloatArray) -> FloatArray:
        f, g = m @ x[:n], x[n:]
        return np.concatenate([g, -lu.solve(f + d_csr @ g)])

    def left(x: FloatArray) -> FloatArray:
        f, g = m @ x[:n], x[n:]
        u = -lu.solve(g, trans="T")
        return np.concatenate([u, f + d_t @ u])

    wanted = 2 * count + 2
    ncv = min(2 * n, max(2 * wanted + 1, 40))
    results = []
    for apply in (right, left):
        operator = scipy.sparse.linalg.LinearOperator((2 * n, 2 * n), matvec=apply, dtype=float)
        mu, vectors = scipy.sparse.linalg.eigs(operator, k=wanted, which="LM", ncv=ncv, tol=tol)
        results.append((1.0 / mu, vectors))
    (values, vectors), (left_values, left_vectors) = results
    order = np.argsort(np.abs(values), kind="stable")
    upper = [i for i in order if values[i].imag > 0][:count]
    if any(abs(values[i].imag) == 0 for i in order[: 2 * count]):
        raise NumericalError(
            "a lowest eigenvalue is real (an overdamped mode): use the dense route"
        )
    mass_diagonal = m.diagonal()
    blocks, columns, rows, pairs = [], [], [], []
    for index in upper:
        value = values[index]
        match = int(np.argmin(np.abs(left_values - value)))
        if abs(left_values[match] - value) > 1e-6 * abs(value):
            raise NumericalError(f"no left vector for the eigenvalue {value:.6g}")
        y = left_vectors[:, match]
        l_vector = np.concatenate([m @ y[:n], y[n:]])  # l = B y
        weight = np.r_[mass_diagonal, abs(value) ** 2 * mass_diagonal]
        turned, factor = _turned(vectors[:, index], weight)
        l_vector = l_vector / (l_vector @ turned)  # l^T x = 1 for the turned x
        blocks.append(np.array([[value.real, value.imag], [-value.imag, value.real]]))
        columns.append(np.column_stack([turned.real, turned.imag]))
        rows.append(np.column_stack([2.0 * l_vector.real, -2.0 * l_vector.imag]))
        pairs.append((value, np.conj(value)))
    modes = GeneralModes(
        blocks=np.array(blocks),
        right=np.hstack(columns),
        eigenvalues=np.array(pairs, dtype=complex),
        kinds=("oscillatory",) * len(blocks),
        rigid_body_directions=0,
    )
    return modes, np.hstack(rows)
