r"""An FE-like gyroscopic rotor: Timoshenko beam elements, rigid disks, bearings.

`fe_rotor` builds the finite-element model of a uniform circular shaft
spinning about its axis z, of any number of elements, in SI units:

.. math:: m \ddot q + \Omega G \dot q + k q = B_q F,

with `m` the consistent mass (translation and rotary inertia), ``G`` the
gyroscopic matrix per unit spin rate (skew: the shaft's and the disks'
polar inertia), `k` the shaft's bending stiffness plus the bearings'
springs, and ``B_q`` a few force columns (forces at actuator stations,
such as magnetic bearings). All three matrices are `scipy.sparse` CSR.

Coordinates, four per node ``i = 1 .. elements + 1`` (ROSS's and Friswell
et al.'s order, *Dynamics of Rotating Machines*, 2010, Ch. 5):

- ``x<i>``, ``y<i>``: lateral displacements [m];
- ``rx<i>``, ``ry<i>``: small rotations about x and y [rad], with
  ``ry = du_x/dz`` and ``rx = -du_y/dz`` for a slender shaft.

The shaft element is the Timoshenko element with interdependent
interpolation (shear factor ``Phi = 12 E I / (kappa G_s A L_e^2)``; the
stiffness, translational and rotary mass matrices of Friswell et al.,
Eqs. 5.113-5.115): exact for the static beam and, unlike an
Euler-Bernoulli element, sound when elements are shorter than the shaft
is thick -- which a model of thousands of coordinates needs. ``shear=False``
gives the Euler-Bernoulli element (``Phi = 0``), ``rotary_inertia=False``
drops the shaft's rotary inertia and gyroscopic terms (the disks keep
theirs): both for checks against closed forms.

The model is in the stationary frame with speed-independent, undamped
bearings, so `k` does not depend on the spin rate and ``g = Omega G`` --
the convention of a ROSS export (docs/designs.md, the ``files`` model).
"""

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Any, ClassVar, Self

import numpy as np
import scipy.sparse

from ..checks import integer_in_range, positive_number
from ..display import listed
from ..errors import ArgumentError, ArgumentTypeError
from ..types import FloatArray, SparseMatrix
from .gyroscopic import GyroscopicSystem, PlantModel

__all__ = ["Bearing", "Disk", "FERotor", "Station", "beam_element", "fe_rotor"]

#: The four coordinates of a node, in order, and their units.
NODE_COORDINATES = ("x", "y", "rx", "ry")
NODE_UNITS = ("m", "m", "rad", "rad")

#: Local indices, in an element's 8 coordinates ``[x1, y1, rx1, ry1, x2, y2,
#: rx2, ry2]``, of the x-z plane ``[x1, ry1, x2, ry2]`` and of the y-z plane
#: ``[y1, rx1, y2, rx2]``.
_XZ = np.array([0, 3, 4, 7])
_YZ = np.array([1, 2, 5, 6])

#: In the y-z plane the slope is ``dv/dz = -rx``: ``[v, dv/dz] = T [v, rx]``.
_FLIP = np.diag([1.0, -1.0, 1.0, -1.0])

#: Most elements a model may have (n = 4 (elements + 1) coordinates).
MAX_ELEMENTS = 250_000


@dataclass(frozen=True)
class Disk:
    """A rigid disk at a node.

    Attributes
    ----------
    position : float
        Distance from the shaft's left end [m] (snapped to the nearest node).
    mass : float
        [kg].
    polar_inertia, diametral_inertia : float
        ``I_p`` about the spin axis and ``I_d`` about a diameter [kg m^2].
    """

    position: float
    mass: float
    polar_inertia: float
    diametral_inertia: float

    @classmethod
    def solid(
        cls, position: float, diameter: float, thickness: float, density: float = 7850.0
    ) -> Self:
        """A solid steel (by default) disk of `diameter` and `thickness` [m].

        Parameters
        ----------
        position : float
            Distance from the shaft's left end [m].
        diameter, thickness : float
            [m].
        density : float
            [kg/m^3].

        Returns
        -------
        Disk
        """
        radius = 0.5 * diameter
        mass = density * np.pi * radius**2 * thickness
        polar = 0.5 * mass * radius**2
        diametral = 0.25 * mass * radius**2 + mass * thickness**2 / 12.0
        return cls(position, float(mass), float(polar), float(diametral))


@dataclass(frozen=True)
class Bearing:
    """Undamped, speed-independent bearing springs at a node.

    Attributes
    ----------
    position : float
        Distance from the left end [m] (snapped to the nearest node).
    kxx, kyy : float
        Stiffness in x and y [N/m] (unequal: anisotropic bearings split the
        pairs of modes).
    """

    position: float
    kxx: float
    kyy: float


@dataclass(frozen=True)
class Station:
    """An actuator station: a force in x and one in y at a node.

    Attributes
    ----------
    name : str
        The columns are named ``<name>_x`` and ``<name>_y``.
    position : float
        Distance from the left end [m] (snapped to the nearest node).
    """

    name: str
    position: float


#: A laboratory rotor: a 1.5 m steel shaft of 50 mm on two bearings at its
#: ends, two disks, and three force stations (two magnetic bearings near the
#: ends and one at midspan).
DEFAULT_DISKS = (Disk.solid(0.5, 0.30, 0.04), Disk.solid(1.0, 0.25, 0.04))
DEFAULT_BEARINGS = (Bearing(0.0, 1.0e7, 1.5e7), Bearing(1.5, 1.0e7, 1.5e7))
DEFAULT_STATIONS = (Station("MB1", 0.2), Station("MB2", 1.3), Station("mid", 0.75))


@dataclass(frozen=True, eq=False)
class FERotor(PlantModel):
    """The matrices of an FE rotor (`fe_rotor`).

    Attributes
    ----------
    m, G, k : scipy.sparse.csr_array, shape (n, n)
        Mass [kg, kg m^2], gyroscopic matrix per unit spin rate
        [kg s/rad ... : ``g = Omega G``] and stiffness [N/m, N m/rad].
    columns : scipy.sparse.csr_array, shape (n, p)
        Force influence columns ``B_q`` (a unit force at a station).
    coordinates : tuple of str
        ``x1, y1, rx1, ry1, x2, ...``.
    units : tuple of str
        ``"m"`` or ``"rad"`` per coordinate.
    column_names : tuple of str
        The stations' names, one per column.
    nodes : ndarray
        Node positions along the shaft [m].
    spin_rate : float or None
        The rotor's own spin rate [rad/s] (`system` without one); None:
        `system` needs one.
    """

    m: SparseMatrix
    G: SparseMatrix
    k: SparseMatrix
    columns: SparseMatrix
    coordinates: tuple[str, ...]
    units: tuple[str, ...]
    column_names: tuple[str, ...]
    nodes: FloatArray
    spin_rate: float | None = None

    model: ClassVar[str] = "fe_rotor"

    @property
    def n(self) -> int:
        """Number of coordinates, ``4 (elements + 1)``."""
        return self.m.shape[0]

    def system(self, spin_rate: float | None = None) -> GyroscopicSystem:
        """The `GyroscopicSystem` at `spin_rate` [rad/s] (sparse matrices).

        Parameters
        ----------
        spin_rate : float, optional
            ``Omega`` [rad/s]: ``g = Omega G`` (default: the rotor's own).

        Returns
        -------
        GyroscopicSystem
            Sparse, with the rotor's coordinates and units.

        Raises
        ------
        ArgumentError
            Without a spin rate, given or the rotor's own.
        """
        rate = self.spin_rate if spin_rate is None else spin_rate
        if rate is None:
            raise ArgumentError(
                "an FE rotor's gyroscopic matrix is per unit spin rate: give spin_rate [rad/s]"
            )
        return GyroscopicSystem(
            self.m,
            rate * self.G,
            self.k,
            coordinates=self.coordinates,
            units=self.units,
        )

    def replace(self, **changes: Any) -> Self:
        """A copy with some values changed (``spin_rate=...``; the matrices shared).

        Parameters
        ----------
        **changes
            New values of the fields by name.

        Returns
        -------
        FERotor
        """
        names = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise ArgumentTypeError(f"unknown value(s): {listed(unknown)}")
        return dataclasses.replace(self, **changes)


def beam_element(
    length: float,
    diameter: float,
    density: float,
    modulus: float,
    poisson: float = 0.3,
    shear: bool = True,
    rotary_inertia: bool = True,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    r"""The 4 x 4 matrices of one shaft element in one bending plane.

    In the plane's coordinates ``[w1, s1, w2, s2]`` (displacement and slope
    ``s = dw/dz`` at both ends), for a solid circular section of `diameter`.

    Parameters
    ----------
    length, diameter : float
        The element's length and the shaft's diameter [m].
    density, modulus, poisson : float
        [kg/m^3], Young's modulus [Pa], Poisson's ratio.
    shear : bool
        Timoshenko shear (``Phi`` from `poisson`); else Euler-Bernoulli.
    rotary_inertia : bool
        Include the rotary inertia.

    Returns
    -------
    mass, stiffness, rotary : ndarray, shape (4, 4)
        The consistent mass (translation plus, if `rotary_inertia`, rotary
        inertia), the stiffness, and the rotary inertia alone ``rho I int
        N_s^T N_s`` (the gyroscopic matrix couples the planes by ``2 rotary``,
        the polar area moment being ``2 I``); Timoshenko with shear factor
        ``Phi`` if `shear`, Euler-Bernoulli (``Phi = 0``) otherwise.
    """
    L = length
    area = np.pi * diameter**2 / 4.0
    inertia = np.pi * diameter**4 / 64.0
    if shear:
        kappa = 6.0 * (1.0 + poisson) / (7.0 + 6.0 * poisson)  # solid circle
        shear_modulus = modulus / (2.0 * (1.0 + poisson))
        phi = 12.0 * modulus * inertia / (kappa * shear_modulus * area * L**2)
    else:
        phi = 0.0
    stiffness = (modulus * inertia / ((1.0 + phi) * L**3)) * np.array(
        [
            [12.0, 6.0 * L, -12.0, 6.0 * L],
            [6.0 * L, (4.0 + phi) * L**2, -6.0 * L, (2.0 - phi) * L**2],
            [-12.0, -6.0 * L, 12.0, -6.0 * L],
            [6.0 * L, (2.0 - phi) * L**2, -6.0 * L, (4.0 + phi) * L**2],
        ]
    )
    m1 = 312.0 + 588.0 * phi + 280.0 * phi**2
    m2 = (44.0 + 77.0 * phi + 35.0 * phi**2) * L
    m3 = 108.0 + 252.0 * phi + 140.0 * phi**2
    m4 = -(26.0 + 63.0 * phi + 35.0 * phi**2) * L
    m5 = (8.0 + 14.0 * phi + 7.0 * phi**2) * L**2
    m6 = -(6.0 + 14.0 * phi + 7.0 * phi**2) * L**2
    translation = (density * area * L / (840.0 * (1.0 + phi) ** 2)) * np.array(
        [
            [m1, m2, m3, m4],
            [m2, m5, -m4, m6],
            [m3, -m4, m1, -m2],
            [m4, m6, -m2, m5],
        ]
    )
    r1 = 36.0
    r2 = (3.0 - 15.0 * phi) * L
    r3 = (4.0 + 5.0 * phi + 10.0 * phi**2) * L**2
    r4 = (-1.0 - 5.0 * phi + 5.0 * phi**2) * L**2
    rotary = (density * inertia / (30.0 * (1.0 + phi) ** 2 * L)) * np.array(
        [
            [r1, r2, -r1, r2],
            [r2, r3, -r2, r4],
            [-r1, -r2, r1, -r2],
            [r2, r4, -r2, r3],
        ]
    )
    if not rotary_inertia:
        rotary = np.zeros((4, 4))
    return translation + rotary, stiffness, rotary


def _element_matrices(
    mass: FloatArray, stiffness: FloatArray, rotary: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The element's 8 x 8 ``m``, ``G`` (per unit spin rate) and ``k``."""
    m8, k8, g8 = (np.zeros((8, 8)) for _ in range(3))
    for index, flip in ((_XZ, np.eye(4)), (_YZ, _FLIP)):
        m8[np.ix_(index, index)] = flip @ mass @ flip
        k8[np.ix_(index, index)] = flip @ stiffness @ flip
    # the spin's kinetic energy term -rho J Omega int ry' rx dz, J = 2 I:
    # g[xz, yz] = 2 rotary T, g[yz, xz] = -(2 rotary T)^T
    coupling = 2.0 * rotary @ _FLIP
    g8[np.ix_(_XZ, _YZ)] = coupling
    g8[np.ix_(_YZ, _XZ)] = -coupling.T
    return m8, g8, k8


def _node(position: float, length: float, elements: int, what: str) -> int:
    position = float(position)
    if not -1e-12 * length <= position <= length * (1 + 1e-12):
        raise ArgumentError(f"{what} at {position:g} m is off the shaft (0 to {length:g} m)")
    return int(round(position / length * elements))


#: Entries (rows, columns, values) added to an assembled matrix.
_Entries = tuple[list[int], list[int], list[float]]


def fe_rotor(
    elements: int = 1250,
    *,
    length: float = 1.5,
    diameter: float = 0.05,
    density: float = 7850.0,
    modulus: float = 2.1e11,
    poisson: float = 0.3,
    disks: Sequence[Disk] = DEFAULT_DISKS,
    bearings: Sequence[Bearing] | None = DEFAULT_BEARINGS,
    stations: Sequence[Station] = DEFAULT_STATIONS,
    shear: bool = True,
    rotary_inertia: bool = True,
) -> FERotor:
    r"""The FE model of a spinning shaft with disks, bearings and force stations.

    Parameters
    ----------
    elements : int
        Number of equal shaft elements; n = 4 (elements + 1) coordinates
        (1250 elements: n = 5004).
    length, diameter : float
        Shaft length and diameter [m] (solid circular section).
    density, modulus, poisson : float
        [kg/m^3], Young's modulus [Pa], Poisson's ratio (steel by default).
    disks : sequence of Disk
    bearings : sequence of Bearing
        None: a free-free shaft (then `k` is singular: for checks only).
    stations : sequence of Station
        Force columns ``<name>_x``, ``<name>_y`` (unit forces at the node).
    shear, rotary_inertia : bool
        Timoshenko shear and the shaft's rotary inertia and gyroscopic terms.

    Returns
    -------
    FERotor
        ``m``, ``G`` (per unit spin rate, ``g = Omega G``) and ``k`` as
        `scipy.sparse.csr_array`, the columns, the coordinate names and units.

    Examples
    --------
    >>> from workbench.plant.fe_rotor import fe_rotor
    >>> rotor = fe_rotor(20)
    >>> rotor.n, rotor.coordinates[:4], rotor.column_names[:2]
    (84, ('x1', 'y1', 'rx1', 'ry1'), ('MB1_x', 'MB1_y'))
    >>> abs(rotor.G + rotor.G.T).max()
    np.float64(0.0)
    """
    elements = integer_in_range(elements, "elements", 1, MAX_ELEMENTS)
    length = positive_number(length, "length")
    diameter = positive_number(diameter, "diameter")
    density = positive_number(density, "density")
    modulus = positive_number(modulus, "modulus")
    if not 0.0 <= poisson < 0.5:
        raise ArgumentError(f"poisson must be in [0, 0.5); got {poisson!r}")
    nodes = elements + 1
    n = 4 * nodes
    element = beam_element(
        length / elements, diameter, density, modulus, poisson, shear, rotary_inertia
    )
    m, g, k = _assembled(_element_matrices(*element), elements, length, disks, bearings)
    names, columns = _station_columns(stations, length, elements, n)
    coordinates = tuple(f"{name}{i}" for i in range(1, nodes + 1) for name in NODE_COORDINATES)
    return FERotor(
        m=m,
        G=g,
        k=k,
        columns=columns,
        coordinates=coordinates,
        units=NODE_UNITS * nodes,
        column_names=tuple(names),
        nodes=np.linspace(0.0, length, nodes),
    )


def _assembled(
    blocks: tuple[FloatArray, FloatArray, FloatArray],
    elements: int,
    length: float,
    disks: Sequence[Disk],
    bearings: Sequence[Bearing] | None,
) -> tuple[SparseMatrix, SparseMatrix, SparseMatrix]:
    """The shaft's ``m``, ``G`` and ``k`` (CSR): `elements` equal elements of
    the 8 x 8 `blocks` (``m``, ``G``, ``k``), the disks and the bearings."""
    m8, g8, k8 = blocks
    n = 4 * (elements + 1)
    # element e spans the coordinates 4e .. 4e + 7; every element is the same
    first = 4 * np.arange(elements)
    local_rows, local_cols = np.meshgrid(np.arange(8), np.arange(8), indexing="ij")
    rows = (first[:, None, None] + local_rows[None]).ravel()
    cols = (first[:, None, None] + local_cols[None]).ravel()

    def assemble(block: FloatArray, extra: _Entries) -> SparseMatrix:
        extra_rows, extra_cols, extra_values = extra
        data = np.concatenate([np.tile(block.ravel(), elements), np.asarray(extra_values, float)])
        r = np.concatenate([rows, np.asarray(extra_rows, dtype=np.int64)])
        c = np.concatenate([cols, np.asarray(extra_cols, dtype=np.int64)])
        matrix = scipy.sparse.coo_array((data, (r, c)), shape=(n, n)).tocsr()
        matrix.sum_duplicates()
        matrix.eliminate_zeros()
        return matrix

    m_extra, g_extra, k_extra = _disks_and_bearings(disks, bearings, length, elements)
    m = assemble(m8, m_extra)
    g = assemble(g8, g_extra)
    k = assemble(k8, k_extra)
    # exact symmetry (assembly sums in one order; rounding may differ by an ulp)
    m = scipy.sparse.csr_array(0.5 * (m + m.T))
    k = scipy.sparse.csr_array(0.5 * (k + k.T))
    g = scipy.sparse.csr_array(0.5 * (g - g.T))
    return m, g, k


def _disks_and_bearings(
    disks: Sequence[Disk], bearings: Sequence[Bearing] | None, length: float, elements: int
) -> tuple[_Entries, _Entries, _Entries]:
    """The entries the disks add to ``m`` and ``G`` and the bearings to ``k``."""
    m_extra: _Entries = ([], [], [])
    g_extra: _Entries = ([], [], [])
    k_extra: _Entries = ([], [], [])

    def add(target: _Entries, row: int, col: int, value: float) -> None:
        target[0].append(row)
        target[1].append(col)
        target[2].append(value)

    for disk in disks:
        base = 4 * _node(disk.position, length, elements, "a disk")
        for offset, value in ((0, disk.mass), (1, disk.mass)):
            add(m_extra, base + offset, base + offset, value)
        for offset in (2, 3):
            add(m_extra, base + offset, base + offset, disk.diametral_inertia)
        # I_d rx'' + I_p Omega ry' = M_x,  I_d ry'' - I_p Omega rx' = M_y
        add(g_extra, base + 2, base + 3, disk.polar_inertia)
        add(g_extra, base + 3, base + 2, -disk.polar_inertia)
    for bearing in bearings or ():
        base = 4 * _node(bearing.position, length, elements, "a bearing")
        add(k_extra, base, base, bearing.kxx)
        add(k_extra, base + 1, base + 1, bearing.kyy)
    return m_extra, g_extra, k_extra


def _station_columns(
    stations: Sequence[Station], length: float, elements: int, n: int
) -> tuple[list[str], SparseMatrix]:
    """The column names ``<name>_x``, ``<name>_y`` and the unit-force columns
    (n x p, CSR) of the stations."""
    names: list[str] = []
    column_rows: list[int] = []
    for station in stations:
        base = 4 * _node(station.position, length, elements, f"station {station.name}")
        for offset, axis in ((0, "x"), (1, "y")):
            names.append(f"{station.name}_{axis}")
            column_rows.append(base + offset)
    columns = scipy.sparse.csr_array(
        (np.ones(len(names)), (np.array(column_rows, dtype=np.int64), np.arange(len(names)))),
        shape=(n, len(names)),
    )
    return names, columns
