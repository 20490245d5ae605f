r"""Example structures for the design files (designs/write_examples.py).

Three small `GyroscopicSystem` builders, all in SI units (kg, N/m, rad/s):

- `spinning_chain`: point masses on springs spinning about the chain's
  axis, written in the rotating frame (gyroscopic, n = 2 x masses);
- `shear_building`: a shear building moving in two horizontal directions
  (``g = 0``, n = 2 x stories);
- `oscillator`: one mass on one spring (n = 1).
"""

from collections.abc import Sequence

import numpy as np

from ..types import ArrayLike, FloatArray
from .gyroscopic import GyroscopicSystem

__all__ = ["oscillator", "shear_building", "spinning_chain"]

#: The rotation generator ``J = [[0, -1], [1, 0]]`` (``J v = e_z x v``).
J = np.array([[0.0, -1.0], [1.0, 0.0]])


def _chain_stiffness(springs: ArrayLike) -> FloatArray:
    """N x N stiffness of the N + 1 springs ``k_0 .. k_N`` of a line of N masses.

    ``springs[j]`` joins mass j to mass j + 1 (masses numbered 1..N; masses
    0 and N + 1 are the ground): ``K[j-1, j-1] = k_{j-1} + k_j``,
    ``K[j-1, j] = -k_j``. A zero ``k_N`` leaves the last mass free.
    """
    springs = np.asarray(springs, dtype=float)
    inner = springs[1:-1]
    return np.diag(springs[:-1] + springs[1:]) - np.diag(inner, 1) - np.diag(inner, -1)


def spinning_chain(
    masses: int = 15,
    spin_rate: float = 1.5,
    stiffness: float = 1000.0,
    anisotropy: float = 0.05,
    mass_step: float = 0.1,
) -> GyroscopicSystem:
    r"""A spinning chain of point masses, in the rotating frame.

    N point masses ``m_i = 1 + mass_step i`` [kg] (i = 1..N) lie on the
    spin axis, each joined to its neighbours and, at both ends, to the
    ground (the spinning frame) by N + 1 springs that resist transverse
    motion with stiffness `stiffness` [N/m] in the body x direction and
    ``stiffness (1 + anisotropy)`` in y. Each mass has the transverse
    coordinates ``x_i, y_i`` [m], ordered ``q = [x1, y1, x2, y2, ...]``.
    Spinning at ``Omega`` [rad/s] about the axis and written in the frame
    that spins with it (Coriolis and centrifugal terms),

    .. math:: m \ddot q + 2 \Omega \,\mathrm{blockdiag}(m_i J)\, \dot q
              + (K - \Omega^2 m) q = Q, \qquad J = \begin{bmatrix} 0 & -1 \\ 1 & 0 \end{bmatrix},

    with ``m = blockdiag(m_i I_2)`` and ``K`` the springs' stiffness. ``k =
    K - Omega^2 m`` is positive definite only while ``Omega`` is below the
    lowest non-spinning frequency ``sqrt(min eig(K, m))``.

    Parameters
    ----------
    masses : int
        Number of masses N (n = 2N coordinates).
    spin_rate : float
        ``Omega`` [rad/s]; 0 gives the non-spinning chain (``g = 0``).
    stiffness : float
        Each spring's x stiffness [N/m].
    anisotropy : float
        Relative excess of the y stiffness over x (> -1); nonzero splits
        each x/y pair of modes.
    mass_step : float
        Mass increment [kg] from one mass to the next.

    Returns
    -------
    GyroscopicSystem
        Coordinates ``x1, y1, ..., xN, yN``; raises
        `NotPositiveDefiniteError` if ``Omega`` is too high.

    Examples
    --------
    >>> from workbench.plant.structures import spinning_chain
    >>> chain = spinning_chain()
    >>> chain.n, chain.coordinates[:3], chain.is_gyroscopic
    (30, ('x1', 'y1', 'x2'), True)
    """
    mass = 1.0 + mass_step * np.arange(1, masses + 1)
    springs = np.full(masses + 1, float(stiffness))
    m = np.kron(np.diag(mass), np.eye(2))
    k_struct = np.kron(_chain_stiffness(springs), np.diag([1.0, 1.0 + anisotropy]))
    g = 2.0 * spin_rate * np.kron(np.diag(mass), J)
    coordinates = tuple(f"{axis}{i}" for i in range(1, masses + 1) for axis in "xy")
    return GyroscopicSystem(m, g, k_struct - spin_rate**2 * m, coordinates=coordinates)


def shear_building(
    stories: int = 3,
    story_masses: Sequence[float] = (6.0, 5.0, 4.0),
    stiffness_x: Sequence[float] = (3.0e4, 2.5e4, 2.0e4),
    stiffness_y: Sequence[float] = (3.6e4, 2.9e4, 2.4e4),
) -> GyroscopicSystem:
    r"""A shear building moving in two horizontal directions (``g = 0``).

    Rigid floors of masses ``m_j`` [kg] on massless columns: story j (between
    floor j - 1 and floor j, floor 0 the ground) has the lateral stiffness
    ``kx_j``, ``ky_j`` [N/m]; each floor translates by ``ux_j, uy_j`` [m]
    (no torsion), so x and y decouple:

    .. math:: m \ddot q + k q = Q, \quad m = \mathrm{blockdiag}(m_j I_2), \quad
              k = K_x \otimes e_x e_x^T + K_y \otimes e_y e_y^T,

    ``K_x`` the tridiagonal stiffness of the stories in x (likewise y),
    ``q = [ux1, uy1, ux2, ...]``. The defaults are a laboratory-scale
    three-story frame (frequencies 34 to 132 rad/s).

    Parameters
    ----------
    stories : int
        Number of stories (n = 2 x stories); the sequences below need
        that many entries.
    story_masses : sequence of float
        Floor masses [kg], from the ground up.
    stiffness_x, stiffness_y : sequence of float
        Story stiffnesses [N/m] in x and y, from the ground up.

    Returns
    -------
    GyroscopicSystem
        Coordinates ``ux1, uy1, ..., uxN, uyN``; ``g = 0``.

    Examples
    --------
    >>> from workbench.plant.structures import shear_building
    >>> building = shear_building()
    >>> building.n, building.is_gyroscopic
    (6, False)
    """
    mass = np.asarray(story_masses, dtype=float)[:stories]
    kx = _chain_stiffness(np.append(np.asarray(stiffness_x, dtype=float)[:stories], 0.0))
    ky = _chain_stiffness(np.append(np.asarray(stiffness_y, dtype=float)[:stories], 0.0))
    m = np.kron(np.diag(mass), np.eye(2))
    k = np.kron(kx, np.diag([1.0, 0.0])) + np.kron(ky, np.diag([0.0, 1.0]))
    coordinates = tuple(f"u{axis}{j}" for j in range(1, stories + 1) for axis in "xy")
    return GyroscopicSystem(m, np.zeros_like(m), k, coordinates=coordinates)


def oscillator(mass: float = 2.0, stiffness: float = 50.0) -> GyroscopicSystem:
    r"""One mass on one spring: ``m u'' + k u = Q`` (n = 1).

    Parameters
    ----------
    mass : float
        ``m`` [kg] (default 2).
    stiffness : float
        ``k`` [N/m] (default 50: ``w = 5`` rad/s).

    Returns
    -------
    GyroscopicSystem
        The coordinate ``u``.

    Examples
    --------
    >>> from workbench.plant.structures import oscillator
    >>> oscillator().coordinates, float(oscillator().k[0, 0])
    (('u',), 50.0)
    """
    return GyroscopicSystem([[mass]], [[0.0]], [[stiffness]], coordinates=("u",))
