r"""The lowest mode pairs of a sparse gyroscopic system, on n-size vectors.

A two-level (TOAR-like) Krylov method for ``T = G^{-1} M`` (Eq. 3,
``T [a; b] = [-b; k^{-1} (m a + g b)]``) that never stores 2n-vectors:
every Krylov vector is ``[V a; V b]`` with one real n x p basis ``V``,
k-orthonormal, so the 2n projection space is ``blockdiag(V, V)`` (twice
the Krylov dimension, and a real basis that holds both the real and the
imaginary parts of the modes ``q``). On it the M-Galerkin projection of
``T`` needs no inverse: ``M G^{-1} M = [[0, -m], [m, g]]``, so with
``V^T k V = I`` and ``V^T m V = L L^T`` the projected skew matrix is
``K = [[0, -L^T], [L, V^T g V]]``, whose eigenvalues ``+-i / w`` are the
Ritz frequencies of the projected gyroscopic system ``(V^T m V, V^T g V,
V^T k V)`` -- by the min-max principle of gyroscopic systems with
``k > 0`` they lie above the true ones and converge from above: no
spurious low values. Each step costs one solve with the sparse factor of
``k`` and BLAS-2 work on n-vectors.

The dense products go to scipy's BLAS (`skew_modes.blas_product`), the
library that also runs the small eigenproblems and SuperLU's kernels:
through numpy's ``@`` (numpy's own OpenBLAS) the two libraries' threads
would compete for the cores.

Accuracy: the k-inner products are never formed from ``k @ v`` (which
cancels for the smooth low modes of a finely meshed beam); each column
of ``V`` is stored with its force ``r = k v``, directions are projected
at force level (``f - R V^T f``, twice) and then solved, so ``R = k V``
holds to the solver's accuracy with no drift. After the Ritz values
settle, the residual forces of the wanted Ritz vectors are solved (a
Davidson / nonlinear-Arnoldi step, ``t = k^{-1} Q(w) q``): their k-norms
are the exact relative residuals (`pair_residuals`' measure) and they
expand the basis until the residuals are below `tol`.
"""

from typing import cast

import numpy as np
import scipy.linalg

from ...errors import NumericalError
from ...types import FloatArray
from ..sparse import SparseCholesky
from .skew_modes import blas_product, skew_pairs
from .sparse_modes import GyroscopicPencil

__all__ = ["lowest_pairs_quadratic"]

_DROP_RTOL = 1e-12

#: The records `lowest_pairs_quadratic` appends to its `stats`: (phase,
#: steps or basis size, basis size or residual, solves).
_Stats = list[tuple[str, int, float, int]]


def _grown(array: FloatArray, size: int) -> FloatArray:
    """A zero-padded copy of the square `array` of order `size`."""
    grown = np.zeros((size, size))
    grown[: array.shape[0], : array.shape[1]] = array
    return grown


class _Basis:
    """k-orthonormal n-size basis ``V`` with ``R = k V`` (forces), ``V^T m V``, ``V^T g V``.

    Every column is a solve of its stored force: directions are projected
    at force level (``f - R V^T f``, twice) before the solve, so ``R = k V``
    holds to the solver's accuracy without drift.
    """

    def __init__(self, system: GyroscopicPencil, capacity: int) -> None:
        self.system = system
        n = system.n
        self._v = np.empty((n, capacity), order="F")
        self._r = np.empty((n, capacity), order="F")
        self._size = 0
        self._m_r = np.empty((capacity, capacity))
        self._g_r = np.empty((capacity, capacity))
        self.solves = 0

    @property
    def size(self) -> int:
        return self._size

    @property
    def v(self) -> FloatArray:
        return self._v[:, : self._size]

    @property
    def r(self) -> FloatArray:
        return self._r[:, : self._size]

    @property
    def m_r(self) -> FloatArray:
        """``V^T m V``."""
        return self._m_r[: self._size, : self._size]

    @property
    def g_r(self) -> FloatArray:
        """``V^T g V``."""
        return self._g_r[: self._size, : self._size]

    def extend(self, force: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Add ``k^{-1} force`` (k-orthogonalized); returns (c, s) with
        ``k^{-1} force = V_old c + V_new s``."""
        c = blas_product(self.v, force, transpose_a=True)
        f = force - blas_product(self.r, c)
        c2 = blas_product(self.v, f, transpose_a=True)
        f -= blas_product(self.r, c2)
        c += c2
        t = cast(SparseCholesky, self.system.k_factor).solve(f)
        self.solves += f.shape[1]
        gram = blas_product(t, f, transpose_a=True)
        values, rotation = scipy.linalg.eigh(0.5 * (gram + gram.T))
        keep = values > _DROP_RTOL * max(values[-1], np.finfo(float).tiny)
        scale = rotation[:, keep] / np.sqrt(values[keep])
        new, k_new = blas_product(t, scale), blas_product(f, scale)
        s = (rotation[:, keep] * np.sqrt(values[keep])).T
        m, g = self.system.m, self.system.g
        m_new, g_new = m @ new, g @ new
        vm = blas_product(self.v, m_new, transpose_a=True)
        vg = blas_product(self.v, g_new, transpose_a=True)
        old, stop = self._size, self._size + new.shape[1]
        if stop > self._v.shape[1]:
            grow = max(stop, 2 * self._v.shape[1])
            self._v = np.asfortranarray(
                np.hstack([self.v, np.empty((self._v.shape[0], grow - self._size))])
            )
            self._r = np.asfortranarray(
                np.hstack([self.r, np.empty((self._r.shape[0], grow - self._size))])
            )
            self._m_r, self._g_r = _grown(self._m_r, grow), _grown(self._g_r, grow)
        self._m_r[:old, old:stop], self._m_r[old:stop, :old] = vm, vm.T
        self._m_r[old:stop, old:stop] = blas_product(new, m_new, transpose_a=True)
        self._g_r[:old, old:stop], self._g_r[old:stop, :old] = vg, -vg.T
        self._g_r[old:stop, old:stop] = blas_product(new, g_new, transpose_a=True)
        self._v[:, self._size : stop] = new
        self._r[:, self._size : stop] = k_new
        self._size = stop
        return c, s

    def ritz(self, columns: int) -> tuple[FloatArray, FloatArray, FloatArray, int]:
        """The `columns` real Ritz vectors of the largest ``1/w`` (pair planes)."""
        p = self.size
        d, u = scipy.linalg.eigh(0.5 * (self.m_r + self.m_r.T))
        keep = d > _DROP_RTOL * d[-1]
        lower = u[:, keep] * np.sqrt(d[keep])  # m_r = L L^T
        q = lower.shape[1]
        size = q + p
        skew = np.zeros((size, size))
        skew[:q, q:] = -lower.T
        skew[q:, :q] = lower
        skew[q:, q:] = 0.5 * (self.g_r - self.g_r.T)
        columns = min(columns, size)
        squared, vectors = scipy.linalg.eigh(
            blas_product(skew, skew, transpose_a=True),
            subset_by_index=[size - columns, size - 1],
            driver="evr",
        )
        squared, vectors = squared[::-1], vectors[:, ::-1]
        return squared, vectors, blas_product(skew, vectors), q

    def residual_forces(
        self, squared: FloatArray, vectors: FloatArray, kv: FloatArray, q: int
    ) -> FloatArray:
        velocity = kv[q:] / squared
        displacement = vectors[q:]
        m, g = self.system.m, self.system.g
        return (
            m @ blas_product(self.v, velocity)
            + g @ blas_product(self.v, displacement)
            - blas_product(self.r, kv[q:])
        )


def lowest_pairs_quadratic(
    system: GyroscopicPencil,
    count: int,
    *,
    tol: float = 1e-10,
    guard: int | None = None,
    block: int = 1,
    check: int = 10,
    max_basis: int | None = None,
    seed: int = 0,
    settle: float = 1e-12,
    stats: _Stats | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Frequencies and modal pairs of the `count` lowest pairs (module docstring).

    Parameters
    ----------
    system : GyroscopicPencil
        Sparse, ``k`` positive definite.
    count : int
        Number r of pairs.
    tol : float
        Largest accepted relative residual (`pair_residuals`' measure).
    guard : int, optional
        Extra pairs kept in the Ritz problem (default ``max(4, r // 4)``).
    block, check, max_basis, seed, settle
        Krylov block size, steps between Ritz checks, basis cap, seed of
        the random start, relative change of the Ritz values at which the
        Krylov phase stops.
    stats : list, optional
        Appended with (phase, steps/basis size, residual, solves) records.

    Returns
    -------
    frequencies : ndarray, shape (r,)
        Ascending.
    p : ndarray, shape (2n, 2r)
        Columns ``y_1, z_1, ...``, ``G y_r = w_r M z_r``, M-orthonormal.
    """
    n = system.n
    if guard is None:
        guard = max(4, count // 4)
    wanted = min(count + guard, n // 2)
    if max_basis is None:
        max_basis = min(n, 400)
    basis = _Basis(system, min(n, 4 * wanted + 80))
    rng = np.random.default_rng(seed)
    step = _krylov(basis, rng, count, wanted, block, check, max_basis, settle)
    if stats is not None:
        stats.append(("krylov", step, basis.size, basis.solves))
    vectors, kv, q = _refine(basis, count, wanted, tol, stats)
    return _modal_pairs(basis, vectors, kv, q, count)


def _krylov(
    basis: _Basis,
    rng: np.random.Generator,
    count: int,
    wanted: int,
    block: int,
    check: int,
    max_basis: int,
    settle: float,
) -> int:
    """The Krylov phase: grow `basis` until the wanted Ritz values settle.

    Each step applies ``T`` to the last Arnoldi block, expands the basis by
    its solve, and M-orthonormalizes the new block (twice) against the
    earlier ones. Returns the number of steps.
    """
    n, m, g = basis.system.n, basis.system.m, basis.system.g
    c, s = basis.extend(m @ rng.standard_normal((n, block)))
    # Arnoldi block of the 2n Krylov space, as coefficients on V (velocity, displacement)
    a_blk = np.zeros((basis.size, s.shape[0]))
    b_blk = np.eye(basis.size)
    capacity = basis._v.shape[1] + 8 * block
    qa_all, qb_all = np.zeros((capacity, capacity)), np.zeros((capacity, capacity))
    width = a_blk.shape[1]
    qa_all[: basis.size, :width], qb_all[: basis.size, :width] = a_blk, b_blk
    previous: FloatArray | None = None
    last_change = np.inf
    step = 0
    while True:
        step += 1
        # T [V a; V b] = [-V b; k^{-1} (m V a + g V b)]
        force = m @ blas_product(basis.v, a_blk) + g @ blas_product(basis.v, b_blk)
        old = basis.size
        c, s = basis.extend(force)
        p = basis.size
        new_a = np.zeros((p, b_blk.shape[1]))
        new_a[:old] = -b_blk
        new_b = np.zeros((p, b_blk.shape[1]))
        new_b[:old] = c
        new_b[old:] = s
        if p > qa_all.shape[0] or width + b_blk.shape[1] > qa_all.shape[1]:
            size = 2 * max(p, width + b_blk.shape[1])
            qa_all, qb_all = _grown(qa_all, size), _grown(qb_all, size)
        qa, qb = qa_all[:p, :width], qb_all[:p, :width]
        for _ in range(2):
            h = blas_product(qa, blas_product(basis.m_r, new_a), transpose_a=True)
            h += blas_product(qb, new_b, transpose_a=True)
            new_a -= blas_product(qa, h)
            new_b -= blas_product(qb, h)
        gram = blas_product(new_a, blas_product(basis.m_r, new_a), transpose_a=True)
        gram += blas_product(new_b, new_b, transpose_a=True)
        values, rotation = scipy.linalg.eigh(0.5 * (gram + gram.T))
        keep = values > 1e-20 * max(values[-1], 1e-300)
        if not keep.any():
            break
        scale = rotation[:, keep] / np.sqrt(values[keep])
        a_blk, b_blk = blas_product(new_a, scale), blas_product(new_b, scale)
        qa_all[:p, width : width + a_blk.shape[1]] = a_blk
        qb_all[:p, width : width + b_blk.shape[1]] = b_blk
        width += a_blk.shape[1]
        if p >= 2 * wanted and step % check == 0:
            squared, _, _, _ = basis.ritz(2 * wanted)
            current = squared[: 2 * count]
            if previous is not None:
                change = np.abs(current / previous[: current.size] - 1).max()
                # settled, or stagnating at the model's rounding floor
                if change < settle or (change < 1e-9 and change > 0.5 * last_change):
                    break
                last_change = change
            previous = squared
        if p >= max_basis:
            break
    return step


def _refine(
    basis: _Basis, count: int, wanted: int, tol: float, stats: _Stats | None
) -> tuple[FloatArray, FloatArray, int]:
    """Refinement and check: residual solves of the wanted Ritz vectors.

    Returns the last Ritz problem's ``(vectors, K vectors, q)``, whose
    residuals are below `tol`.

    Raises
    ------
    NumericalError
        If they are not after 20 refinements.
    """
    for _ in range(20):
        squared, vectors, kv, q = basis.ritz(2 * wanted)
        forces = basis.residual_forces(squared, vectors, kv, q)
        old = basis.size
        c, s = basis.extend(forces)
        # residual of column j: ||k^{-1} f_j - V V^T R ... ||_k (f projected then solved)
        t_new = blas_product(basis.v[:, old:], s)
        norms = np.sqrt(np.maximum(np.sum(t_new * blas_product(basis.r[:, old:], s), axis=0), 0.0))
        residual = norms / np.sqrt(squared)
        if stats is not None:
            stats.append(("refine", basis.size, residual[: 2 * count].max(), basis.solves))
        if residual[: 2 * count].max() <= tol:
            break
    else:
        raise NumericalError("no convergence")
    # the last residual solves are in the basis already: one more Ritz problem on it
    # (no solve) leaves residuals several times below the accepted ones
    _, vectors, kv, q = basis.ritz(2 * wanted)
    return vectors, kv, q


def _modal_pairs(
    basis: _Basis, vectors: FloatArray, kv: FloatArray, q: int, count: int
) -> tuple[FloatArray, FloatArray]:
    """The `count` lowest pairs from the Ritz problem: ascending frequencies
    and the pairs ``[y_r, z_r]`` on the 2n coordinates, M-orthonormal."""
    projected = blas_product(vectors, kv, transpose_a=True)
    frequencies_inv, modal = skew_pairs(0.5 * (projected - projected.T))
    frequencies = 1.0 / frequencies_inv
    swapped = np.empty_like(modal)
    swapped[:, 0::2], swapped[:, 1::2] = modal[:, 1::2], modal[:, 0::2]
    order = np.argsort(frequencies, kind="stable")[:count]
    cols = np.column_stack([2 * order, 2 * order + 1]).ravel()
    frequencies = frequencies[order]
    coeff = blas_product(vectors, swapped[:, cols])
    k_coeff = blas_product(kv, swapped[:, cols])
    inverse_squares = np.repeat(1.0 / frequencies**2, 2)
    v_old = basis.v[:, : coeff.shape[0] - q]
    p_out = np.vstack(
        [blas_product(v_old, k_coeff[q:] / inverse_squares), blas_product(v_old, coeff[q:])]
    )
    return frequencies, p_out
