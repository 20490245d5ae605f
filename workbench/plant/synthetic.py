"""Synthetic gyroscopic plants for scaling studies and benchmarks."""

import numpy as np
import scipy.sparse

from ..checks import integer_in_range, positive_number, real_number
from ..errors import ArgumentError
from ..types import FloatArray, SparseMatrix
from .gyroscopic import GyroscopicSystem

#: Largest number of lattice masses (n = 2 rows cols coordinates) `spinning_lattice` builds.
MAX_LATTICE_NODES = 2_500_000

__all__ = ["random_system", "spinning_lattice"]


def _spd(rng: np.random.Generator, n: int, condition: float) -> FloatArray:
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return (q * np.geomspace(1.0, condition, n)) @ q.T


def random_system(
    n: int, seed: int = 0, *, mass_condition: float = 10.0, stiffness_condition: float = 100.0
) -> GyroscopicSystem:
    """A random undamped gyroscopic system of order n (reproducible by `seed`).

    ``m`` and ``k`` symmetric positive definite with eigenvalues spread
    geometrically over the given condition numbers, ``g`` skew-symmetric
    with entries of order ``1/sqrt(2n)``.

    Parameters
    ----------
    n : int
        Number of coordinates.
    seed : int
        Seed of the random numbers.
    mass_condition, stiffness_condition : float
        Condition numbers of ``m`` and ``k``.

    Returns
    -------
    GyroscopicSystem
        Dense.

    Examples
    --------
    >>> from workbench.plant.synthetic import random_system
    >>> random_system(5).is_gyroscopic
    True
    """
    rng = np.random.default_rng(seed)
    m = _spd(rng, n, mass_condition)
    c = rng.standard_normal((n, n))
    k = _spd(rng, n, stiffness_condition)
    return GyroscopicSystem(m, (c - c.T) / np.sqrt(2 * n), k)


def _path_laplacian(size: int) -> SparseMatrix:
    """Stiffness of `size` unit springs in a line, both ends held (Dirichlet)."""
    return scipy.sparse.diags_array(
        [2.0 * np.ones(size), -np.ones(size - 1), -np.ones(size - 1)], offsets=[0, 1, -1]
    )


def _checked_lattice(
    rows: int, cols: int, spin_rate: float | None, stiffness: float, anisotropy: float
) -> tuple[int, int, float | None, float, float]:
    """`spinning_lattice`'s arguments checked (as numbers)."""
    rows = integer_in_range(rows, "rows", 1, MAX_LATTICE_NODES)
    cols = integer_in_range(cols, "cols", 1, MAX_LATTICE_NODES)
    nodes = rows * cols
    if nodes > MAX_LATTICE_NODES:
        raise ArgumentError(
            f"rows * cols must be at most {MAX_LATTICE_NODES} masses; got {rows} x {cols} = {nodes}"
        )
    stiffness = positive_number(stiffness, "stiffness")
    anisotropy = real_number(anisotropy, "anisotropy")
    if anisotropy <= -1.0:
        raise ArgumentError(f"anisotropy must be above -1 (positive y springs); got {anisotropy}")
    if spin_rate is not None:
        spin_rate = real_number(spin_rate, "spin_rate")
    return rows, cols, spin_rate, stiffness, anisotropy


def spinning_lattice(
    rows: int,
    cols: int,
    *,
    spin_rate: float | None = None,
    stiffness: float = 1.0e4,
    anisotropy: float = 0.05,
    seed: int = 0,
) -> GyroscopicSystem:
    r"""A sparse FE-like gyroscopic model: a spinning lattice of point masses.

    ``rows x cols`` point masses on a rectangular lattice in the plane of
    the spin, each with in-plane coordinates ``x, y`` [m] (n = 2 rows cols),
    joined to their four neighbours and, along the border, to a rigid
    spinning frame by springs of `stiffness` [N/m] in x and
    ``stiffness (1 + anisotropy)`` in y; masses ``1 + 0.2 u`` [kg], u
    uniform on [0, 1) (seeded). Written in the frame spinning at ``Omega``
    (as `workbench.plant.structures.spinning_chain`, of which it is the
    two-dimensional version):

    .. math:: m \ddot q + 2 \Omega\, \mathrm{blockdiag}(m_i J)\, \dot q
              + (K - \Omega^2 m) q = Q .

    By default ``Omega`` is half the lowest non-spinning frequency's lower
    bound ``sqrt(stiffness lambda_1 / max m_i)``, ``lambda_1 = 4 sin^2(pi /
    (2 (rows + 1))) + 4 sin^2(pi / (2 (cols + 1)))`` the lowest eigenvalue
    of the grid's Laplacian, so that ``k`` stays positive definite.

    The matrices are `scipy.sparse` (5 nonzeros per row of ``K``), the
    stiffness condition number grows as ``(rows^2 + cols^2)``: the scaling
    of a second-order FE discretization, without the ill-conditioning of a
    finely meshed beam.

    Parameters
    ----------
    rows, cols : int
        Masses along each side of the lattice.
    spin_rate : float, optional
        ``Omega`` [rad/s]; default half the lower bound above.
    stiffness : float
        Each spring's x stiffness [N/m].
    anisotropy : float
        Relative excess of the y stiffness over x (> -1).
    seed : int
        Seed of the masses.

    Returns
    -------
    GyroscopicSystem
        Sparse; coordinates ``x1, y1, x2, ...``.

    Examples
    --------
    >>> from workbench.plant.synthetic import spinning_lattice
    >>> lattice = spinning_lattice(20, 25)
    >>> lattice.n, lattice.is_sparse, lattice.is_gyroscopic
    (1000, True, True)
    """
    rows, cols, spin_rate, stiffness, anisotropy = _checked_lattice(
        rows, cols, spin_rate, stiffness, anisotropy
    )
    nodes = rows * cols
    mass = 1.0 + 0.2 * np.random.default_rng(seed).random(nodes)
    if spin_rate is None:
        lowest = sum(4.0 * np.sin(np.pi / (2.0 * (size + 1))) ** 2 for size in (rows, cols))
        spin_rate = 0.5 * np.sqrt(stiffness * lowest / mass.max())
    grid = scipy.sparse.kronsum(_path_laplacian(cols), _path_laplacian(rows), format="csr")
    directions = scipy.sparse.diags_array([1.0, 1.0 + anisotropy])
    rotation = scipy.sparse.csr_array(np.array([[0.0, -1.0], [1.0, 0.0]]))
    m = scipy.sparse.kron(scipy.sparse.diags_array(mass), scipy.sparse.eye_array(2), format="csr")
    k = scipy.sparse.kron(stiffness * grid, directions, format="csr") - spin_rate**2 * m
    g = scipy.sparse.kron(scipy.sparse.diags_array(2.0 * spin_rate * mass), rotation, format="csr")
    coordinates = tuple(f"{axis}{i}" for i in range(1, nodes + 1) for axis in "xy")
    return GyroscopicSystem(m, g, k, coordinates=coordinates)
