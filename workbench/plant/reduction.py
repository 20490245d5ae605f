r"""Reduced models of large structures: Craig-Bampton with retained coordinates.

Modal control of a large FE model is designed on a small model that keeps
the coordinates the actuators push and the sensors read, and the lowest
modes of the rest. With the coordinates split into retained ``b`` and
interior ``i``,

.. math:: q = T \begin{bmatrix} q_b \\ \eta \end{bmatrix}, \qquad
          T = \begin{bmatrix} I & 0 \\ \Psi & \Phi \end{bmatrix}, \qquad
          \Psi = -k_{ii}^{-1} k_{ib},

``Psi`` the static (constraint) modes and ``Phi`` the lowest N modes of
``k_ii phi = w^2 m_ii phi`` with the retained coordinates held
(fixed-interface modes, mass-normalized). The reduced plant
``T^T m T, T^T g T, T^T k T`` is again gyroscopic (congruences keep
symmetry, skew-symmetry and definiteness), of order ``b + N``, dense and
small: every command runs on it unchanged, its coordinates the retained
physical ones (sensors and actuators keep their names) and ``cb1 ..
cbN``, the amplitudes of the fixed-interface modes (not ``eta<r>``: the
workbench's name of a modal coordinate). A force on retained coordinates
enters it exactly (``T^T B = [B_b; 0]``). Its modes approximate the full
model's from above in frequency (Rayleigh-Ritz); `ReducedModel.accuracy`
compares its lowest frequencies with the full model's exact lowest pairs
(`modal_analysis(full, count=r)`, the sparse route), the second route.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from ..checks import check_names, described, instance_of, positive_number
from ..display import listed
from ..errors import ArgumentError, NumericalError, ResourceLimitError
from ..limits import MAX_MEMORY, format_bytes
from ..numerics.sparse import SparseCholesky
from ..types import ArrayLike, FloatArray, Matrix, SparseMatrix
from .gyroscopic import DENSE_LIMIT, GyroscopicSystem

if TYPE_CHECKING:
    import pandas as pd

    from .modal import ModalBasis

__all__ = [
    "ACCURACY_PAIRS",
    "REDUCTION_COPIES",
    "ReducedModel",
    "craig_bampton",
    "reduction_size_problem",
]

#: Most pairs `ReducedModel.accuracy` compares by default: the full model's
#: pairs come from its sparse route, whose cost grows quickly with the count.
ACCURACY_PAIRS = 100

#: n x (b + N) arrays a reduction holds at its peak: the basis, the
#: fixed-interface shapes, the eigensolver's Krylov vectors (about 2N) and a
#: product of the congruence.
REDUCTION_COPIES = 6


@dataclass(frozen=True, eq=False)
class ReducedModel:
    """A Craig-Bampton reduced model of a large `GyroscopicSystem`.

    Attributes
    ----------
    full : GyroscopicSystem
        The large (usually sparse) model.
    system : GyroscopicSystem
        The reduced plant, order ``b + N``; coordinates: the retained ones,
        then ``cb1 .. cbN``.
    basis : ndarray, shape (n, b + N)
        ``T``: full displacements ``q = T q_r``.
    retained : tuple of int
        Indices of the retained coordinates in the full model.
    interior_frequencies : ndarray, shape (N,)
        Frequencies of the fixed-interface modes [rad/s].
    """

    full: GyroscopicSystem
    system: GyroscopicSystem
    basis: FloatArray
    retained: tuple[int, ...]
    interior_frequencies: FloatArray

    @property
    def n(self) -> int:
        """Order of the reduced plant."""
        return self.system.n

    def reduce(self, full: GyroscopicSystem) -> GyroscopicSystem:
        """The reduced plant of another full system with the same `m` and `k`
        (the same structure at another spin rate: ``g`` changes).

        Parameters
        ----------
        full : GyroscopicSystem
            Of the order of `full`, with its `m` and `k`.

        Returns
        -------
        GyroscopicSystem
            With the reduced plant's coordinates.
        """
        for name in "mk":
            mine, theirs = getattr(self.full, name), getattr(full, name)
            if mine is not theirs and abs(mine - theirs).max() != 0:
                raise ArgumentError(
                    f"full has another {name} than the reduced model's: reduce it anew "
                    "(craig_bampton)"
                )
        basis = self.basis
        return GyroscopicSystem(
            self.system.m,
            basis.T @ (full.g @ basis),
            self.system.k,
            coordinates=self.system.coordinates,
        )

    def reduce_state(self, x: ArrayLike) -> FloatArray:
        """Reduced state ``[q_r'; q_r]`` closest to a full state ``[q'; q]``.

        Velocities in the kinetic and displacements in the strain energy
        norm: ``q_r = (T^T k T)^{-1} T^T k q`` (exact for any q the basis
        holds, a static deflection under forces on retained coordinates
        among them).

        Parameters
        ----------
        x : array_like, shape (2 n_full,)
            The full state.

        Returns
        -------
        ndarray, shape (2 n,)
        """
        x = np.asarray(x, dtype=float)
        n, basis = self.full.n, self.basis
        if x.shape != (2 * n,):
            raise ArgumentError(f"x has shape {x.shape}; expected ({2 * n},)")
        velocity = np.linalg.solve(self.system.m, basis.T @ (self.full.m @ x[:n]))
        displacement = np.linalg.solve(self.system.k, basis.T @ (self.full.k @ x[n:]))
        return np.concatenate([velocity, displacement])

    def accuracy(
        self, count: int | None = None, full_modes: ModalBasis | None = None
    ) -> pd.DataFrame:
        """The reduced plant's lowest frequencies against the full model's.

        Parameters
        ----------
        count : int, optional
            Pairs compared: at most ``n_full - 1`` and those of the reduced
            plant, and for a sparse full model above `DENSE_LIMIT` what its
            sparse route computes (`sparse_pair_limit`); default all of
            them up to `ACCURACY_PAIRS`.
        full_modes : ModalBasis, optional
            The full model's lowest pairs, if already computed.

        Returns
        -------
        pandas.DataFrame
            One row per mode: both frequencies [rad/s] and their relative
            difference.
        """
        from .modal import modal_analysis, sparse_pair_limit  # modal imports this module's siblings

        largest = min(self.system.n, self.full.n - 1)
        if self.full.is_sparse and self.full.n > DENSE_LIMIT:  # only the sparse route takes it
            largest = min(largest, sparse_pair_limit(self.full.n))
        if count is None:
            count = min(largest, ACCURACY_PAIRS)
        elif isinstance(count, bool) or not isinstance(count, (int, np.integer)):
            raise ArgumentError(f"count must be an integer; got {type(count).__name__}")
        elif not 1 <= count <= largest:
            raise ArgumentError(
                f"count must be in 1..{largest} (the pairs both models give); got {count}"
            )
        reduced = modal_analysis(self.system).frequencies
        if full_modes is None or full_modes.n < count:
            full_modes = modal_analysis(self.full, count=count)
        exact = full_modes.frequencies[:count]
        import pandas as pd

        return pd.DataFrame(
            {
                "full model [rad/s]": exact,
                "reduced model [rad/s]": reduced[:count],
                "relative difference": reduced[:count] / exact - 1.0,
            },
            index=pd.RangeIndex(1, count + 1, name="mode"),
        )

    def __repr__(self) -> str:
        return (
            f"ReducedModel(n={self.n} of {self.full.n}: {len(self.retained)} retained "
            f"coordinates + {self.interior_frequencies.size} fixed-interface modes)"
        )


def _fixed_interface_modes(
    m_ii: SparseMatrix, k_ii: SparseMatrix, count: int
) -> tuple[FloatArray, FloatArray]:
    """The lowest `count` mass-normalized modes of ``(k_ii, m_ii)``."""
    size = k_ii.shape[0]
    if count >= size - 1 or size <= 200:
        values, vectors = scipy.linalg.eigh(k_ii.toarray(), m_ii.toarray())
        return values[:count], vectors[:, :count]
    factor = SparseCholesky(k_ii, "k (interior coordinates)", stiffness=True)
    operator = scipy.sparse.linalg.LinearOperator(
        (size, size), matvec=factor.solve, matmat=factor.solve, dtype=float
    )
    start = np.random.default_rng(0).standard_normal(size)
    try:
        values, vectors = scipy.sparse.linalg.eigsh(
            k_ii, k=count, M=m_ii, sigma=0.0, OPinv=operator, which="LM", v0=start
        )
    except scipy.sparse.linalg.ArpackNoConvergence:
        raise NumericalError("the fixed-interface modes did not converge") from None
    order = np.argsort(values)
    vectors = vectors[:, order]
    vectors /= np.sqrt(np.einsum("ij,ij->j", vectors, m_ii @ vectors))
    return values[order], vectors


def reduction_size_problem(
    n: int, retained: int, modes: int, max_memory: float = MAX_MEMORY
) -> str | None:
    """Why a Craig-Bampton model of this size is not built, or None.

    Known before any work: the reduced plant's order ``b + N`` (its dense
    forms, which every design route takes, exist only up to `DENSE_LIMIT`)
    and the memory of the reduction (`REDUCTION_COPIES` arrays of
    ``n x (b + N)`` numbers).

    Parameters
    ----------
    n : int
        The full model's order.
    retained, modes : int
        b and N.
    max_memory : int or float
        The memory the reduction may take [bytes].

    Returns
    -------
    str or None
        What is too large, with the numbers and the most modes that fit.
    """
    order = retained + modes
    if order > DENSE_LIMIT:
        fits = f"at most {DENSE_LIMIT - retained} modes" if retained < DENSE_LIMIT else "none"
        return (
            f"the reduced plant would have {retained} retained coordinates + {modes} modes = "
            f"{order} coordinates; its dense forms, which every design route takes, are "
            f"built only up to n = {DENSE_LIMIT} ({fits} fit)"
        )
    need = REDUCTION_COPIES * 8.0 * n * order
    if need > max_memory:
        most = int(max_memory // (REDUCTION_COPIES * 8.0 * n)) - retained
        fits = f"at most {most} modes fit" if most >= 1 else "no mode fits"
        return (
            f"reducing the {n}-coordinate plant to {retained} retained coordinates + {modes} "
            f"modes would need about {format_bytes(need)} ({REDUCTION_COPIES} arrays of "
            f"{n} x {order}); the limit is {format_bytes(max_memory)} ({fits})"
        )
    return None


def craig_bampton(
    system: GyroscopicSystem,
    retained: Collection[str],
    modes: int,
    *,
    max_memory: float = MAX_MEMORY,
) -> ReducedModel:
    """Reduce `system`, keeping the `retained` coordinates and `modes` interior modes.

    Parameters
    ----------
    system : GyroscopicSystem
        The full model (sparse or dense).
    retained : collection of str
        Coordinate names kept as they are (where actuators push and
        sensors read); at least one.
    modes : int
        Number N of fixed-interface modes, ``1 <= N < n - b``.
    max_memory : int or float
        The memory the reduction may take [bytes] (`reduction_size_problem`).

    Returns
    -------
    ReducedModel

    Raises
    ------
    ArgumentError
        Unknown or repeated coordinates, or a number of modes out of range.
    ResourceLimitError
        Before any work, if the reduced plant would be larger than
        `DENSE_LIMIT` or the reduction would need more than `max_memory`.
    """
    instance_of(system, "system", GyroscopicSystem)
    retained = check_names(retained, "retained", "coordinate names")
    names = system.coordinates
    assert names is not None  # construction names every coordinate
    index = {name: position for position, name in enumerate(names)}
    unknown = [name for name in retained if name not in index]
    if unknown:
        raise ArgumentError(f"retained coordinates not in the plant: {listed(unknown, 5)}")
    b = sorted({index[name] for name in retained})
    if not b:
        raise ArgumentError("retained must name at least one coordinate")
    n = system.n
    interior = np.setdiff1d(np.arange(n), b)
    if not isinstance(modes, (int, np.integer)) or not 1 <= modes < interior.size:
        raise ArgumentError(
            f"modes must be an integer from 1 to {interior.size - 1} (the interior "
            f"coordinates less one); got {described(modes)}"
        )
    max_memory = positive_number(max_memory, "max_memory")
    problem = reduction_size_problem(n, len(b), int(modes), max_memory)
    if problem is not None:
        raise ResourceLimitError(f"{problem}: fewer modes or retained coordinates")
    m: SparseMatrix
    g: SparseMatrix
    k: SparseMatrix
    m, g, k = (
        scipy.sparse.csr_array(matrix) if not scipy.sparse.issparse(matrix) else matrix
        for matrix in (system.m, system.g, system.k)
    )
    k_ii, k_ib = k[interior][:, interior], k[interior][:, b]
    m_ii = m[interior][:, interior]
    factor = SparseCholesky(scipy.sparse.csr_array(k_ii), "k (interior coordinates)")
    constraint = -factor.solve(k_ib.toarray())
    squares, shapes = _fixed_interface_modes(
        scipy.sparse.csr_array(m_ii), scipy.sparse.csr_array(k_ii), int(modes)
    )
    basis = np.zeros((n, len(b) + int(modes)))
    basis[b, np.arange(len(b))] = 1.0
    basis[np.ix_(interior, np.arange(len(b)))] = constraint
    basis[interior, len(b) :] = shapes

    def congruence(matrix: Matrix) -> FloatArray:
        return basis.T @ (matrix @ basis)

    coordinates = tuple([names[j] for j in b] + [f"cb{r}" for r in range(1, int(modes) + 1)])
    reduced = GyroscopicSystem(  # units: the cb are modal, mass-normalized
        congruence(m), congruence(g), congruence(k), coordinates=coordinates
    )
    return ReducedModel(
        full=system,
        system=reduced,
        basis=basis,
        retained=tuple(b),
        interior_frequencies=np.sqrt(np.maximum(squares, 0.0)),
    )
