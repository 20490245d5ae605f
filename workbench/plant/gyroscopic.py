"""The linear gyroscopic plant ``m q'' + g q' + k q = Q`` of Eq. (1)."""

from __future__ import annotations

import re
from abc import ABC, abstractmethod
from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, cast

import numpy as np
import scipy.linalg
import scipy.sparse

from ..checks import as_square_matrix, cholesky_factor, described, read_only, symmetrized
from ..display import listed, quoted, short_names, shortened
from ..errors import (
    ArgumentError,
    ArgumentTypeError,
    DimensionError,
    NotPositiveDefiniteError,
    ResourceLimitError,
)
from ..io.reader import MAX_MAGNITUDE, MIN_MAGNITUDE
from ..numerics.sparse import SparseCholesky, as_sparse_square, is_sparse, sparse_symmetrized
from ..types import ArrayLike, FloatArray, Matrix, SparseMatrix
from .coordinates import Coordinates
from .second_order import circulatory_matrix, damping_matrix, rigid_body_count, stiffness_factor

if TYPE_CHECKING:  # python-control is imported where a system is built
    import control

__all__ = ["DENSE_LIMIT", "GyroscopicSystem", "PlantModel", "no_spin_rate"]

#: Largest order n of a sparse plant whose dense forms (state matrices,
#: StateSpace, full modal analysis) are built; beyond it they are refused
#: (2n x 2n dense matrices of 2n = 4000 already take 128 MB).
DENSE_LIMIT = 2000

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")

#: Signal names the workbench gives the loops besides the coordinates: the
#: modal coordinates ``xi<r>``, ``eta<r>`` and the estimates ``<name>_hat``.
_MODAL_SIGNAL = re.compile(r"^(xi|eta)[0-9]+(_hat)?$")


def _derived_signals(coordinates: Iterable[str]) -> set[str]:
    """The velocity and estimate names of `coordinates`: ``<q>_dot``,
    ``<q>_hat``, ``<q>_dot_hat``."""
    return {f"{name}{suffix}" for name in coordinates for suffix in ("_dot", "_hat", "_dot_hat")}


def signal_clashes(names: Iterable[str], system: GyroscopicSystem | Coordinates) -> list[str]:
    """Those of `names` (actuators, candidates) that are already a signal of
    `system`'s loops: a state name (``<q>``, ``<q>_dot``), a modal coordinate
    (``xi<r>``, ``eta<r>``) or an estimate of either (``_hat``).

    Parameters
    ----------
    names : iterable of str
        The names to check.
    system : GyroscopicSystem
        The plant whose coordinates name the loops' signals.

    Returns
    -------
    list of str
        The clashing names, sorted, each once.
    """
    taken = set(system.coordinates) | _derived_signals(system.coordinates)
    return sorted(name for name in set(names) if name in taken or _MODAL_SIGNAL.match(name))


#: What `signal_clashes` refuses, for the messages.
SIGNAL_NAMES = "the state names <q>, <q>_dot, the modal coordinates xi<r>, eta<r> and their _hat"


def _coordinate_names(coordinates: Iterable[str] | None, n: int) -> tuple[str, ...]:
    if coordinates is None:
        return tuple(f"q{i + 1}" for i in range(n))
    if isinstance(coordinates, str):
        raise ArgumentTypeError(
            f"coordinates must be a sequence of {n} names; got the string {quoted(coordinates)}"
        )
    names = tuple(coordinates)
    if len(names) != n:
        raise DimensionError(f"coordinates has {len(names)} names; expected {n}")
    for name in names:
        if not isinstance(name, str) or not _NAME.match(name):
            raise ArgumentError(
                "coordinates must be identifiers (letters, digits, '_'; not "
                f"starting with a digit); got {described(name)}"
            )
    duplicates = sorted(name for name, times in Counter(names).items() if times > 1)
    if duplicates:
        raise ArgumentError(f"coordinates must be unique; repeated: {listed(duplicates)}")
    derived = _derived_signals(names)
    clashes = [name for name in names if _MODAL_SIGNAL.match(name) or name in derived]
    if clashes:
        raise ArgumentError(
            "coordinates must differ from the signal names the workbench derives (xi<r>, eta<r>: "
            "the modal coordinates; <q>_dot, <q>_hat: velocities and estimates); got "
            + short_names(clashes)
        )
    return names


def _check_scale(matrix: Matrix, name: str) -> None:
    """Refuse a matrix whose largest entry is of a magnitude outside
    `MIN_MAGNITUDE` .. `MAX_MAGNITUDE` (0 is left to the definiteness checks).

    The bounds of a design file's numbers: with the scales of m, g and k
    within them, the products and squares that the modal analysis, the
    state matrices (``m^-1 k``, ``m^-1 g``) and the control laws form stay
    within float64; beyond them, what overflows or underflows is refused
    before anything is computed.
    """
    values: Any = matrix.data if is_sparse(matrix) else matrix  # the entries
    largest = float(max(values.max(initial=0.0), -values.min(initial=0.0)))
    if largest > MAX_MAGNITUDE or 0.0 < largest < MIN_MAGNITUDE:
        raise ArgumentError(
            f"{name}: its largest entry is {largest:.3g} in magnitude; expected one between "
            f"{MIN_MAGNITUDE:g} and {MAX_MAGNITUDE:g}, so that the products and squares of "
            "m, g and k stay within float64: change the units"
        )


def _units(units: str | Iterable[str] | None, n: int) -> tuple[str, ...] | None:
    if units is None:
        return None
    if isinstance(units, str):
        units = (units,) * n
    units = tuple(units)
    if len(units) != n or not all(isinstance(unit, str) and unit.isprintable() for unit in units):
        raise DimensionError(
            f"units must be one unit (a string) for all coordinates or {n}; "
            f"got {shortened(repr(units))}"
        )
    return units


class PlantModel(ABC):
    """What a design asks of its plant (``Design.plant``), whatever the model.

    A dual-spin spacecraft from its physical parameters, the matrices
    themselves (a `GyroscopicSystem` is its own model), matrices read from
    files, an FE rotor: each gives the plant as a `GyroscopicSystem`, at its
    own spin rate or at another, and a copy with some values changed; each
    names its coordinates and their units. Subclasses set `model` (the
    design file's ``[plant] model``) and hold `coordinates`, `units` and
    `spin_rate` as fields or properties.
    """

    #: The design file's ``[plant] model`` of this kind of plant.
    model: ClassVar[str]

    if TYPE_CHECKING:  # declared for the checker; subclasses hold them as fields or properties

        @property
        def coordinates(self) -> tuple[str, ...] | None:
            """The generalized coordinates' names."""

        @property
        def units(self) -> str | tuple[str, ...] | None:
            """Their units (None: unknown)."""

        @property
        def spin_rate(self) -> float | None:
            """The spin rate ``Omega`` [rad/s] the model is at (None: none to vary)."""

    @property
    def spin_rate_range(self) -> tuple[float, float] | None:
        """The spin rates [rad/s] the model can be taken to (bearing
        coefficients tabulated against the spin rate are not extrapolated);
        None: any."""
        return None

    @abstractmethod
    def system(self, spin_rate: float | None = None) -> GyroscopicSystem:
        """The plant, at the model's own spin rate or at `spin_rate`.

        Parameters
        ----------
        spin_rate : float, optional
            Another spin rate ``Omega`` [rad/s]; refused by a model without one.

        Returns
        -------
        GyroscopicSystem
        """

    @abstractmethod
    def replace(self, **changes: Any) -> PlantModel:
        """A copy with some of the model's values changed.

        Parameters
        ----------
        **changes
            Values by name (``spin_rate=...``, ``inertia=...``); unknown
            names are refused.

        Returns
        -------
        PlantModel
        """


def no_spin_rate(model: str, spin_rate: float | None) -> None:
    """Refuse another spin rate for a model that has none.

    Parameters
    ----------
    model : str
        The model's name, for the message.
    spin_rate : float or None
        The spin rate asked for.

    Raises
    ------
    ArgumentError
        If `spin_rate` is not None.
    """
    if spin_rate is not None:
        raise ArgumentError(
            f"a {model} plant has no spin rate to vary; got spin_rate={described(spin_rate)}"
        )


@dataclass(frozen=True, eq=False)
class GyroscopicSystem(PlantModel):
    r"""Linear gyroscopic system, Eq. (1), and its general damped form.

    .. math:: m \ddot q + g \dot q + k q = Q

    with `m` and `k` symmetric positive definite (mass and stiffness, the
    latter including centrifugal effects) and `g` skew-symmetric (Coriolis
    effects): the paper's conservative plant. The general plant adds
    damping and circulatory forces and lets `k` be singular (rigid-body
    modes), ``m q'' + (g + c) q' + (k + h) q = Q`` with `c` symmetric
    positive semidefinite and `h` skew-symmetric; it is analysed by the
    general route of `modal_analysis` (`is_conservative` False). In the
    state ``x = [q'; q]`` (2n) the conservative plant reads Eq. (2),
    ``M x' + G x = X`` with ``X = [Q; 0]`` and, Eq. (3),

    .. math:: M = \begin{bmatrix} m & 0 \\ 0 & k \end{bmatrix}, \qquad
              G = \begin{bmatrix} g & k \\ -k & 0 \end{bmatrix}.

    Parameters
    ----------
    m, g, k : array_like or scipy.sparse matrix, shape (n, n)
        Mass, gyroscopic and stiffness matrices. They are copied; entries
        within a relative defect of 1e-8 of (skew-)symmetry are
        symmetrized, larger defects are rejected. If any of them is a
        `scipy.sparse` matrix the system is sparse (all three stored as
        CSR, definiteness checked by a sparse Cholesky factorization):
        its lowest modes come from ``modal_analysis(system, count=r)``
        and its dense forms are refused above `DENSE_LIMIT`.
    coordinates : sequence of str, optional
        Names of the n generalized coordinates (identifiers); default
        ``q1 .. qn``.
    units : str or sequence of str, optional
        The unit of each coordinate (``"m"``, ``"rad"``; ``"-"`` for a
        dimensionless one), for labels; default unknown.
    c : array_like or scipy.sparse matrix, shape (n, n), optional
        Damping matrix, symmetric positive semidefinite (for a sparse plant
        checked for symmetry and a nonnegative diagonal only).
    h : array_like or scipy.sparse matrix, shape (n, n), optional
        Circulatory matrix, skew-symmetric: cross-coupled bearing stiffness,
        internal damping ``Omega c_i J``.

    Raises
    ------
    TypeError
        If a matrix is not real numeric data.
    DimensionError
        If a matrix is not square or the sizes disagree.
    NonFiniteError
        If a matrix has NaN or infinite entries.
    NotSymmetricError
        If `m` or `k` is not symmetric, or `g` not skew-symmetric.
    NotPositiveDefiniteError
        If `m` is not positive definite, `k` not positive semidefinite, or
        `c` not positive semidefinite. A singular `k` is taken (rigid-body
        modes; dense plants; a sparse one raises `SingularStiffnessError`).
    ArgumentError
        If the largest entry of `m`, `g` or `k` is of a magnitude outside
        1e-30 .. 1e30 (the bounds of a design file's numbers,
        `workbench.io.reader.MIN_MAGNITUDE` and ``MAX_MAGNITUDE``; `g` may
        be zero): products of such matrices would overflow or underflow.
        Within them the modal analysis does not depend on the units (its
        thresholds are relative): scaled matrices give scaled frequencies.

    Examples
    --------
    A spinning symmetric rotor on isotropic springs:

    >>> import numpy as np
    >>> from workbench import GyroscopicSystem
    >>> system = GyroscopicSystem(np.eye(2), [[0, 1], [-1, 0]], 4 * np.eye(2))
    >>> system.n, system.coordinates
    (2, ('q1', 'q2'))
    >>> system.G.shape
    (4, 4)
    """

    m: Matrix
    g: Matrix
    k: Matrix
    # Given None (q1 .. qn) or a string (one unit for all), __post_init__ stores the names and
    # the units per coordinate: the fields hold those, the constructor takes what it converts.
    coordinates: tuple[str, ...] = field(default=None, kw_only=True)  # type: ignore[arg-type]
    units: tuple[str, ...] | None = field(default=None, kw_only=True)
    c: Matrix | None = field(default=None, kw_only=True)
    h: Matrix | None = field(default=None, kw_only=True)
    m_factor: FloatArray | SparseCholesky = field(init=False, repr=False)
    # None: k is singular (rigid-body modes)
    k_factor: FloatArray | SparseCholesky | None = field(init=False, repr=False)

    if TYPE_CHECKING:

        def __init__(
            self,
            m: ArrayLike | SparseMatrix,
            g: ArrayLike | SparseMatrix,
            k: ArrayLike | SparseMatrix,
            *,
            coordinates: Iterable[str] | None = None,
            units: str | Iterable[str] | None = None,
            c: ArrayLike | SparseMatrix | None = None,
            h: ArrayLike | SparseMatrix | None = None,
        ) -> None: ...

    def __post_init__(self) -> None:
        if any(is_sparse(value) for value in (self.m, self.g, self.k, self.c, self.h)):
            self._sparse_init()
            return
        m = as_square_matrix(self.m, "m")
        n = m.shape[0]
        g = as_square_matrix(self.g, "g", size=n, size_from="m")
        k = as_square_matrix(self.k, "k", size=n, size_from="m")
        for matrix, name in ((m, "m"), (g, "g"), (k, "k")):
            _check_scale(matrix, name)
        m = symmetrized(m, "m")
        k = symmetrized(k, "k")
        g = symmetrized(g, "g", skew=True)
        c = damping_matrix(self.c, n)
        h = circulatory_matrix(self.h, n)
        for extra, name in ((c, "c"), (h, "h")):
            if extra is not None:
                _check_scale(extra, name)
        self._store(m, g, k, cholesky_factor(m, "m"), stiffness_factor(k))
        object.__setattr__(self, "c", c)
        object.__setattr__(self, "h", h)

    def _store(
        self,
        m: Matrix,
        g: Matrix,
        k: Matrix,
        m_factor: FloatArray | SparseCholesky,
        k_factor: FloatArray | SparseCholesky | None,
    ) -> None:
        """Set the checked matrices, names and factors, arrays read-only."""
        n = m.shape[0]
        values: dict[str, Any] = {
            "m": m,
            "g": g,
            "k": k,
            "coordinates": _coordinate_names(self.coordinates, n),
            "units": _units(self.units, n),
            "m_factor": m_factor,
            "k_factor": k_factor,
        }
        for name, value in values.items():
            if isinstance(value, np.ndarray):
                read_only(value)
            elif is_sparse(value):
                for part in (value.data, value.indices, value.indptr):
                    read_only(part)
            object.__setattr__(self, name, value)

    def _sparse_init(self) -> None:
        def sparse(value: Matrix, name: str, size: int | None = None) -> SparseMatrix:
            if not is_sparse(value):
                value = scipy.sparse.csr_array(
                    as_square_matrix(value, name, size=size, size_from="m")
                )
            return as_sparse_square(value, name, size=size, size_from="m")

        m = sparse(self.m, "m")
        n = m.shape[0]
        g, k = sparse(self.g, "g", n), sparse(self.k, "k", n)
        for matrix, name in ((m, "m"), (g, "g"), (k, "k")):
            _check_scale(matrix, name)
        g = sparse_symmetrized(g, "g", skew=True)
        k = sparse_symmetrized(k, "k")
        m = sparse_symmetrized(m, "m")
        self._store(m, g, k, SparseCholesky(m, "m"), SparseCholesky(k, "k", stiffness=True))
        # c: symmetric with a nonnegative diagonal (a sparse definiteness test of a
        # semidefinite matrix has no pivot rule); an indefinite c shows as growing modes
        for name, skew in (("c", False), ("h", True)):
            value = getattr(self, name)
            if value is None:
                continue
            matrix = sparse_symmetrized(sparse(value, name, n), name, skew=skew)
            if not matrix.nnz:
                matrix = None
            elif not skew and np.any(matrix.diagonal() < 0):
                raise NotPositiveDefiniteError(
                    "c (damping) must be positive semidefinite; it has a negative diagonal entry"
                )
            object.__setattr__(self, name, matrix)

    @classmethod
    def from_second_order(
        cls,
        m: ArrayLike,
        d: ArrayLike,
        k: ArrayLike,
        *,
        coordinates: Iterable[str] | None = None,
        units: str | Iterable[str] | None = None,
    ) -> GyroscopicSystem:
        """The plant ``m q'' + d q' + k q = Q`` as FE and rotordynamics codes export it.

        ``d = C + Omega G`` (damping plus gyroscopic, ROSS's ``C() + speed *
        G()``) and ``k`` (with cross-coupled bearing terms ``k_xy != k_yx``)
        are split into their symmetric and skew-symmetric parts:
        ``c = (d + d^T) / 2``, ``g = (d - d^T) / 2``, ``k_s = (k + k^T) / 2``,
        ``h = (k - k^T) / 2``.

        Parameters
        ----------
        m : array_like, shape (n, n)
            Symmetric positive definite mass matrix.
        d : array_like, shape (n, n)
            The velocity matrix.
        k : array_like, shape (n, n)
            The displacement matrix; its symmetric part positive semidefinite.
        coordinates : sequence of str, optional
            Names of the coordinates.
        units : str or sequence of str, optional
            Units of the coordinates.

        Returns
        -------
        GyroscopicSystem
        """
        m_array = as_square_matrix(m, "m")
        n = m_array.shape[0]
        d_array = as_square_matrix(d, "d", size=n, size_from="m")
        k_array = as_square_matrix(k, "k", size=n, size_from="m")
        return cls(
            m_array,
            0.5 * (d_array - d_array.T),
            0.5 * (k_array + k_array.T),
            c=0.5 * (d_array + d_array.T),
            h=0.5 * (k_array - k_array.T),
            coordinates=coordinates,
            units=units,
        )

    @property
    def is_conservative(self) -> bool:
        """True for the paper's plant: no damping, no circulatory forces and
        ``k`` positive definite (Meirovitch's real-symmetric analysis applies)."""
        return self.c is None and self.h is None and self.k_factor is not None

    @property
    def rigid_body_directions(self) -> int:
        """``n - rank(k + h)``: the rigid-body displacement directions (0 when k
        is positive definite)."""
        if self.k_factor is not None:
            return 0
        return rigid_body_count(self.stiffness_matrix)

    @property
    def velocity_matrix(self) -> Any:
        """``g + c``, the matrix of ``q'`` (sparse CSR for a sparse system)."""
        return self.g if self.c is None else self.g + self.c

    @property
    def stiffness_matrix(self) -> Any:
        """``k + h``, the matrix of ``q`` (sparse CSR for a sparse system)."""
        return self.k if self.h is None else self.k + self.h

    def _conservative_only(self, what: str) -> None:
        if not self.is_conservative:
            raise ArgumentTypeError(
                f"{what} is defined for a conservative plant (no damping c, no circulatory h, "
                f"k positive definite); this one has {self.nonconservative_terms()}"
            )

    def nonconservative_terms(self) -> str:
        """What makes the plant non-conservative, for messages ("damping c, rigid-body modes").

        Returns
        -------
        str
            Empty for a conservative plant.
        """
        terms = []
        if self.c is not None:
            terms.append("damping c")
        if self.h is not None:
            terms.append("circulatory forces h")
        if self.k_factor is None:
            terms.append("rigid-body modes (k singular)")
        return ", ".join(terms)

    @property
    def n(self) -> int:
        """Number of generalized coordinates."""
        return self.m.shape[0]

    @property
    def is_sparse(self) -> bool:
        """True if `m`, `g` and `k` are stored as `scipy.sparse` matrices."""
        return is_sparse(self.m)

    @property
    def is_gyroscopic(self) -> bool:
        """True unless the gyroscopic matrix `g` is exactly zero."""
        if self.is_sparse:
            return bool(cast(SparseMatrix, self.g).nnz)
        return bool(np.any(self.g))

    @property
    def M(self) -> Matrix:
        """The 2n x 2n symmetric positive definite matrix of Eq. (3)
        (sparse for a sparse system; conservative plants only)."""
        self._conservative_only("M of Eq. (3)")
        if self.is_sparse:
            return scipy.sparse.block_diag([self.m, self.k], format="csr")
        return read_only(scipy.linalg.block_diag(self.m, self.k))

    @property
    def M_factor(self) -> FloatArray:
        """The lower triangular Cholesky factor ``L`` of `M`, ``M = L L^T``:
        ``diag(L_m, L_k)``, the factors computed (and checked) at construction.

        Raises
        ------
        ArgumentTypeError
            For a sparse system, whose factors are sparse factorizations:
            use ``system.dense().M_factor``.
        """
        if self.is_sparse:
            raise ArgumentTypeError(
                "M_factor is the dense Cholesky factor of a dense system; this one is stored "
                "sparse: use system.dense().M_factor"
            )
        self._conservative_only("M_factor")
        assert isinstance(self.k_factor, np.ndarray)  # conservative and dense
        return read_only(scipy.linalg.block_diag(self.m_factor, self.k_factor))

    @property
    def energy_matrix(self) -> FloatArray:
        """``E = blockdiag(m, k_e)``: ``x^T E x / 2`` the kinetic and potential
        energy, the default state weight of the coupled LQR.

        ``k_e = k`` (`M` of Eq. 3) when k is positive definite. With
        rigid-body modes, ``k_e = m Phi diag(l') Phi^T m`` from the modes
        ``k Phi = m Phi diag(l)`` (``Phi^T m Phi = I``), each rigid-body
        ``l = 0`` raised to the lowest flexible one: the rigid-body
        displacements weigh as much as a displacement of the slowest
        flexible mode, and the flexible modes' energy is unchanged (their
        shapes are m-orthogonal to the rigid ones). Dense plants only.

        Returns
        -------
        ndarray, shape (2n, 2n)
        """
        if self.is_sparse:
            return self.dense().energy_matrix
        if self.k_factor is not None:
            return read_only(scipy.linalg.block_diag(self.m, self.k))
        values, shapes = scipy.linalg.eigh(self.k, self.m)
        rigid = values <= 1e-9 * max(float(np.abs(values).max()), np.finfo(float).tiny)
        floor = float(values[~rigid].min()) if np.any(~rigid) else 1.0
        raised = np.where(rigid, floor, values)
        m_phi = self.m @ shapes
        k_e = (m_phi * raised) @ m_phi.T
        return read_only(scipy.linalg.block_diag(self.m, 0.5 * (k_e + k_e.T)))

    @property
    def energy_factor(self) -> FloatArray:
        """The lower Cholesky factor of `energy_matrix` (`M_factor` when k is
        positive definite).

        Returns
        -------
        ndarray, shape (2n, 2n)
        """
        if self.k_factor is not None and not self.is_sparse:
            return read_only(scipy.linalg.block_diag(self.m_factor, self.k_factor))
        return read_only(np.asarray(np.linalg.cholesky(self.energy_matrix), dtype=float))

    @property
    def G(self) -> Matrix:
        """The 2n x 2n skew-symmetric matrix of Eq. (3) (sparse for a sparse system;
        conservative plants only)."""
        self._conservative_only("G of Eq. (3)")
        if self.is_sparse:
            return scipy.sparse.bmat([[self.g, self.k], [-self.k, None]], format="csr")
        zero = np.zeros_like(self.k)
        return read_only(np.block([[self.g, self.k], [-self.k, zero]]))

    model: ClassVar[str] = "matrices"

    @property
    def spin_rate(self) -> None:
        """None: a matrices plant is at no particular spin rate."""
        return None

    def system(self, spin_rate: float | None = None) -> GyroscopicSystem:
        """The system itself (a matrices plant is its own model).

        Parameters
        ----------
        spin_rate : None
            Refused: the matrices have no spin rate to vary.

        Returns
        -------
        GyroscopicSystem
        """
        no_spin_rate(self.model, spin_rate)
        return self

    def replace(self, **changes: Any) -> GyroscopicSystem:
        """A copy with some of ``m``, ``g``, ``k``, ``c``, ``h``, ``coordinates``, ``units``
        changed.

        Parameters
        ----------
        **changes
            New values by name.

        Returns
        -------
        GyroscopicSystem
        """
        unknown = sorted(set(changes) - {"m", "g", "k", "c", "h", "coordinates", "units"})
        if unknown:
            raise ArgumentTypeError(f"unknown value(s): {listed(unknown)}")
        return GyroscopicSystem(
            changes.get("m", self.m),
            changes.get("g", self.g),
            changes.get("k", self.k),
            coordinates=changes.get("coordinates", self.coordinates),
            units=changes.get("units", self.units),
            c=changes.get("c", self.c),
            h=changes.get("h", self.h),
        )

    def dense(self) -> GyroscopicSystem:
        """This system with dense matrices (itself if it is dense).

        Returns
        -------
        GyroscopicSystem
            Dense, with the same coordinates and units.

        Raises
        ------
        ResourceLimitError
            For a sparse system of order above `DENSE_LIMIT`.
        """
        if not self.is_sparse:
            return self
        if self.n > DENSE_LIMIT:
            raise ResourceLimitError(
                f"the plant has n = {self.n} coordinates, stored sparse; its dense "
                f"2n x 2n forms are built only up to n = {DENSE_LIMIT}: use its lowest "
                "modes (modal_analysis(system, count=r)) instead"
            )

        def dense(matrix: Any) -> Any:
            return None if matrix is None else cast(SparseMatrix, matrix).toarray()

        return GyroscopicSystem(
            dense(self.m),
            dense(self.g),
            dense(self.k),
            c=dense(self.c),
            h=dense(self.h),
            coordinates=self.coordinates,
            units=self.units,
        )

    def unit_of(self, name: str) -> str | None:
        """The unit of a coordinate or state name (``<q>_dot``: per second),
        or None if the plant's units are unknown.

        Parameters
        ----------
        name : str
            A coordinate ``<q>`` or a velocity ``<q>_dot``.

        Returns
        -------
        str or None
            None also for a name that is not the plant's.
        """
        return self.names.unit_of(name)

    @property
    def names(self) -> Coordinates:
        """The coordinates' names and units, and the signal names derived from them."""
        return Coordinates(self.coordinates, self.units)

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state ``x = [q'; q]``: ``<q>_dot`` then ``<q>``."""
        return self.names.state_names

    @property
    def force_names(self) -> tuple[str, ...]:
        """Names of the generalized forces Q, ``Q_<q>``."""
        return self.names.force_names

    @property
    def generalized_input_names(self) -> tuple[str, ...]:
        """Names of the 2n generalized input U of Eq. (14), ``U_<state>``."""
        return self.names.generalized_input_names

    def state_matrices(self, inputs: str = "Q") -> tuple[FloatArray, FloatArray]:
        """State-space matrices ``(A, B)`` of ``x' = A x + B u``.

        ``A = -M^{-1} G = [[-m^{-1} g, -m^{-1} k], [I, 0]]``, and for the
        general plant ``[[-m^{-1} (g + c), -m^{-1} (k + h)], [I, 0]]``; for
        ``inputs="Q"`` ``B = [m^{-1}; 0]`` (n columns), for ``inputs="U"``
        ``B = M^{-1}`` (2n columns, Eq. 14; conservative plants only). A
        sparse system is converted by `dense` (refused above `DENSE_LIMIT`).

        Parameters
        ----------
        inputs : {'Q', 'U'}
            The generalized forces (n) or the full generalized input (2n).

        Returns
        -------
        a : ndarray, shape (2n, 2n)
        b : ndarray, shape (2n, n) or (2n, 2n)
        """
        if self.is_sparse:
            return self.dense().state_matrices(inputs)
        n = self.n
        velocity, displacement = self.velocity_matrix, self.stiffness_matrix
        m_inv_g, m_inv_k, m_inv = np.hsplit(
            scipy.linalg.cho_solve(
                (self.m_factor, True), np.hstack([velocity, displacement, np.eye(n)])
            ),
            3,
        )
        a = np.block([[-m_inv_g, -m_inv_k], [np.eye(n), np.zeros((n, n))]])
        if inputs == "Q":
            b = np.vstack([m_inv, np.zeros((n, n))])
        elif inputs == "U":
            self._conservative_only("the generalized input U of Eq. (14)")
            k_inv = scipy.linalg.cho_solve((self.k_factor, True), np.eye(n))
            b = scipy.linalg.block_diag(m_inv, k_inv)
        else:
            raise ArgumentError(f"inputs must be 'Q' or 'U'; got {described(inputs)}")
        return a, b

    def to_statespace(self, inputs: str = "Q", name: str = "plant") -> control.StateSpace:
        """The plant as a `control.StateSpace` in the state ``x = [q'; q]``.

        Parameters
        ----------
        inputs : {'Q', 'U'}
            ``'Q'``: the n generalized forces of Eq. (1), named ``Q_<q>``;
            ``'U'``: the full 2n generalized input of Eq. (14), named
            ``U_<state>`` (its first n entries are the generalized forces).
        name : str
            System name for `control.interconnect`.

        Returns
        -------
        control.StateSpace
            States and outputs ``x``, named ``<q>_dot`` and ``<q>``.
        """
        a, b = self.state_matrices(inputs)
        input_names = self.force_names if inputs == "Q" else self.generalized_input_names
        states = list(self.state_names)
        import control

        return control.ss(
            a,
            b,
            np.eye(2 * self.n),
            np.zeros((2 * self.n, b.shape[1])),
            states=states,
            inputs=list(input_names),
            outputs=states,
            name=name,
        )

    def __repr__(self) -> str:
        kind = "gyroscopic" if self.is_gyroscopic else "nongyroscopic"
        if self.is_sparse:
            kind += ", sparse"
        if not self.is_conservative:
            kind += ", " + self.nonconservative_terms()
        names = ", ".join(self.coordinates[:4]) + (", ..." if self.n > 4 else "")
        return f"GyroscopicSystem(n={self.n}, {kind}, coordinates=({names}))"
