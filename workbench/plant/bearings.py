r"""Bearing coefficients, constant or tabulated against the spin rate.

A fluid-film bearing or a seal acts on the two lateral coordinates ``x``,
``y`` of one node with the forces

.. math:: -\begin{bmatrix} f_x \\ f_y \end{bmatrix}
          = K_b(\Omega) \begin{bmatrix} x \\ y \end{bmatrix}
          + C_b(\Omega) \begin{bmatrix} \dot x \\ \dot y \end{bmatrix},
          \qquad K_b = \begin{bmatrix} k_{xx} & k_{xy} \\ k_{yx} & k_{yy} \end{bmatrix},
          \quad C_b = \begin{bmatrix} c_{xx} & c_{xy} \\ c_{yx} & c_{yy} \end{bmatrix},

its eight coefficients tabulated against the spin rate ``Omega`` as
rotordynamics codes give them (ROSS's ``BearingElement(n, kxx, cxx, ...,
frequency=[...])``). `BearingCoefficients` holds one bearing and
interpolates its table (`INTERPOLATIONS`):

- ``"linear"`` (the default): each coefficient piecewise linear between the
  rows (`numpy.interp`), so that it passes through every row and never
  leaves the range of its two neighbours: direct damping nonnegative at
  the rows stays nonnegative between them;
- ``"ross"``: ROSS's own rule (``BearingElement._process_coefficient``):
  two rows linear and three the quadratic through them
  (``scipy.interpolate.interp1d(frequency, coefficient, kind=len(frequency)
  - 1)``), four or more ``scipy.interpolate.UnivariateSpline(frequency,
  coefficient)``, a cubic smoothing spline whose default smoothing bounds
  the sum of squared residuals at the rows by the number of rows, in the
  coefficient's own units (it need not pass through them): the matrices
  ROSS's ``K(frequency)`` and ``C(frequency)`` give.

One row (or none) is a constant bearing, and a coefficient equal at every
row is that number at every spin rate in either rule. A spin rate outside
the table is refused, naming the bearing and the range: ROSS extrapolates
(``fill_value="extrapolate"``, ``UnivariateSpline``'s ``ext=0``); a
bearing's coefficients beyond the speeds they were computed at are not
known, and a spline's extrapolation can turn a direct damping negative.
Direct damping ``cxx``, ``cyy`` must be nonnegative at every row; stiffness
may be of either sign (a magnetic bearing's negative position stiffness),
the plant's own checks judge the sums.

`with_bearings` adds bearings to a plant as
`GyroscopicSystem.from_second_order` splits an exported model: the
symmetric part of ``K_b`` to ``k``, its skew part to ``h`` (cross-coupled
stiffness, circulatory), the symmetric part of ``C_b`` to ``c`` and its
skew part to ``g`` (cross-coupled damping ``c_xy != c_yx`` does no work,
as a gyroscopic force).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.sparse

from ..checks import as_real_array, described, read_only
from ..display import listed, quoted
from ..errors import ArgumentError, ArgumentTypeError, DimensionError
from ..types import ArrayLike, FloatArray
from .gyroscopic import GyroscopicSystem

__all__ = [
    "COEFFICIENTS",
    "INTERPOLATIONS",
    "BearingCoefficients",
    "added",
    "bearing_range",
    "bearing_terms",
    "checked_bearings",
    "with_bearings",
]

#: The eight coefficients of a bearing, stiffness then damping, each row-wise.
COEFFICIENTS = ("kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy")

#: The interpolations of a bearing table (module docstring): piecewise
#: linear, or ROSS's ``interp1d`` / ``UnivariateSpline`` rule.
INTERPOLATIONS = ("linear", "ross")

#: The direct damping coefficients, which must be nonnegative.
_DIRECT_DAMPING = ("cxx", "cyy")

#: A spin rate this many rounding units of the table's largest rate beyond
#: its ends is taken as the end: a grid ``linspace(low, high)`` or a product
#: ``factor * nominal`` may land an ulp outside a table that ends there.
_RANGE_ULPS = 8


@dataclass(frozen=True, eq=False)
class BearingCoefficients:
    """One bearing: its 2 x 2 stiffness and damping on two coordinates.

    Parameters
    ----------
    coordinates : (int or str, int or str)
        The coordinates ``x`` and ``y`` it acts on: 0-based indices, or
        names of the plant's coordinates.
    spin_rates : array_like, shape (N,), optional
        The spin rates [rad/s] the coefficients are tabulated at, strictly
        increasing; None (or one rate): the coefficients do not depend on
        the spin rate.
    kxx, kxy, kyx, kyy : float or array_like, shape (N,)
        Stiffness coefficients: a number (the same at every spin rate) or
        one per spin rate; default 0.
    cxx, cxy, cyx, cyy : float or array_like, shape (N,)
        Damping coefficients, likewise; the direct ones ``cxx``, ``cyy``
        nonnegative.
    interpolation : {"linear", "ross"}
        How the table is interpolated between its rows (module docstring):
        piecewise linear (default), or ROSS's ``interp1d`` /
        ``UnivariateSpline`` rule.
    name : str, optional
        Names the bearing in messages (a design file's
        ``plant.bearings[i]``); default from its coordinates.

    Raises
    ------
    ArgumentError
        For spin rates that are not finite and strictly increasing, a
        coefficient with another number of values than there are spin rates
        or a value that is not finite (naming it), a negative direct damping
        (naming it and the spin rate), an unknown `interpolation`, or
        coordinates that are not two distinct ones.

    Notes
    -----
    Once constructed, each coefficient holds one value per row (a
    read-only array of `rows` values, a number repeated), `spin_rates` a
    read-only array or None.

    Examples
    --------
    A bearing whose cross-coupled stiffness grows with the spin rate:

    >>> from workbench.plant.bearings import BearingCoefficients
    >>> bearing = BearingCoefficients(
    ...     (0, 1), spin_rates=[0.0, 100.0], kxx=1e6, kyy=1e6,
    ...     kxy=[0.0, 2e4], kyx=[0.0, -2e4], cxx=200.0, cyy=200.0)
    >>> stiffness, damping = bearing.coefficients(50.0)
    >>> stiffness
    array([[1000000.,   10000.],
           [ -10000., 1000000.]])
    >>> bearing.spin_rate_range
    (0.0, 100.0)
    """

    coordinates: tuple[int | str, int | str]
    spin_rates: FloatArray | None = field(default=None, kw_only=True)
    kxx: FloatArray = field(default=0.0, kw_only=True)  # type: ignore[arg-type]
    kxy: FloatArray = field(default=0.0, kw_only=True)  # type: ignore[arg-type]
    kyx: FloatArray = field(default=0.0, kw_only=True)  # type: ignore[arg-type]
    kyy: FloatArray = field(default=0.0, kw_only=True)  # type: ignore[arg-type]
    cxx: FloatArray = field(default=0.0, kw_only=True)  # type: ignore[arg-type]
    cxy: FloatArray = field(default=0.0, kw_only=True)  # type: ignore[arg-type]
    cyx: FloatArray = field(default=0.0, kw_only=True)  # type: ignore[arg-type]
    cyy: FloatArray = field(default=0.0, kw_only=True)  # type: ignore[arg-type]
    interpolation: str = field(default="linear", kw_only=True)
    name: str | None = field(default=None, kw_only=True)
    # per coefficient: None (the same at every row) or, for "ross", its
    # scipy interpolant; empty for a constant bearing
    _interpolants: tuple[Any, ...] = field(init=False, repr=False)

    if TYPE_CHECKING:

        def __init__(
            self,
            coordinates: Sequence[int | str],
            *,
            spin_rates: ArrayLike | None = None,
            kxx: float | ArrayLike = 0.0,
            kxy: float | ArrayLike = 0.0,
            kyx: float | ArrayLike = 0.0,
            kyy: float | ArrayLike = 0.0,
            cxx: float | ArrayLike = 0.0,
            cxy: float | ArrayLike = 0.0,
            cyx: float | ArrayLike = 0.0,
            cyy: float | ArrayLike = 0.0,
            interpolation: str = "linear",
            name: str | None = None,
        ) -> None: ...

    def __post_init__(self) -> None:
        if self.name is not None and not isinstance(self.name, str):
            raise ArgumentTypeError(f"name must be a string or None; got {described(self.name)}")
        object.__setattr__(self, "coordinates", _pair(self.coordinates))
        rates = None
        if self.spin_rates is not None:
            rates = as_real_array(self.spin_rates, "spin_rates", ndim=1)
            if rates.size == 0:
                raise DimensionError("spin_rates must hold at least one spin rate; got none")
            if np.any(np.diff(rates) <= 0):
                raise ArgumentError(
                    f"spin_rates must be strictly increasing; got {_shown(rates)} [rad/s]"
                )
            object.__setattr__(self, "spin_rates", read_only(rates))
        if self.interpolation not in INTERPOLATIONS:
            raise ArgumentError(
                f"interpolation must be one of {listed(INTERPOLATIONS, quote=True)}; "
                f"got {described(self.interpolation)}"
            )
        rows = 1 if rates is None else rates.size
        table = np.empty((rows, len(COEFFICIENTS)))
        for column, key in enumerate(COEFFICIENTS):
            table[:, column] = _column(getattr(self, key), key, rows, rates is not None)
            object.__setattr__(self, key, read_only(table[:, column].copy()))
        for key in _DIRECT_DAMPING:
            values = table[:, COEFFICIENTS.index(key)]
            if np.any(values < 0):
                row = int(np.argmax(values < 0))
                at = "" if rates is None else f" at spin rate {rates[row]:g} rad/s"
                raise ArgumentError(
                    f"{key} must be nonnegative (direct damping) [N s/m]; got {values[row]:g}{at}"
                )
        interpolants: list[Any] = []
        if rows > 1:
            assert rates is not None  # tabulated
            for index in range(len(COEFFICIENTS)):
                values = table[:, index]
                if np.all(values == values[0]) or self.interpolation == "linear":
                    interpolants.append(None)
                else:
                    interpolants.append(_ross_interpolant(rates, values))
        object.__setattr__(self, "_interpolants", tuple(interpolants))

    @property
    def rows(self) -> int:
        """The number of tabulated spin rates (1 for a constant bearing)."""
        return 1 if self.spin_rates is None else int(self.spin_rates.size)

    @property
    def is_tabulated(self) -> bool:
        """True if the coefficients depend on the spin rate (two or more rows)."""
        return self.rows > 1

    @property
    def spin_rate_range(self) -> tuple[float, float] | None:
        """``(lowest, highest)`` tabulated spin rate [rad/s]; None for a constant bearing."""
        if not self.is_tabulated:
            return None
        assert self.spin_rates is not None  # tabulated
        return float(self.spin_rates[0]), float(self.spin_rates[-1])

    @property
    def label(self) -> str:
        """The bearing in messages: its `name`, or its coordinates."""
        where = f"on {self.coordinates[0]}, {self.coordinates[1]}"
        return f"bearing {where}" if self.name is None else f"{self.name} ({where})"

    def coefficients(self, spin_rate: float | None = None) -> tuple[FloatArray, FloatArray]:
        """The 2 x 2 stiffness ``K_b`` and damping ``C_b`` at `spin_rate`.

        Parameters
        ----------
        spin_rate : float, optional
            [rad/s]; needed by a tabulated bearing, ignored by a constant one.

        Returns
        -------
        stiffness, damping : ndarray, shape (2, 2)
            ``[[kxx, kxy], [kyx, kyy]]`` and ``[[cxx, cxy], [cyx, cyy]]``.

        Raises
        ------
        ArgumentError
            For a tabulated bearing, if `spin_rate` is None or outside the
            tabulated range (naming the bearing and the range).
        """
        values = np.empty(len(COEFFICIENTS))
        if not self._interpolants:
            for column, key in enumerate(COEFFICIENTS):
                values[column] = getattr(self, key)[0]
            return values[:4].reshape(2, 2), values[4:].reshape(2, 2)
        assert self.spin_rates is not None  # tabulated
        rate = self._within(spin_rate)
        for column, (key, interpolant) in enumerate(
            zip(COEFFICIENTS, self._interpolants, strict=True)
        ):
            table = getattr(self, key)
            if np.all(table == table[0]):  # bit for bit the constant it is
                values[column] = table[0]
            elif interpolant is None:
                values[column] = np.interp(rate, self.spin_rates, table)
            else:
                values[column] = float(interpolant(rate))
        return values[:4].reshape(2, 2), values[4:].reshape(2, 2)

    def _within(self, spin_rate: float | None) -> float:
        """`spin_rate` checked against the table (an end to rounding is the end)."""
        low, high = self.spin_rate_range or (-np.inf, np.inf)
        if spin_rate is None:
            raise ArgumentError(
                f"{self.label}: its coefficients are tabulated for spin rates {low:g} to "
                f"{high:g} rad/s; give the spin_rate"
            )
        rate = float(spin_rate)
        slack = _RANGE_ULPS * np.finfo(float).eps * max(abs(low), abs(high))
        if not low - slack <= rate <= high + slack:
            raise ArgumentError(
                f"{self.label}: its coefficients are tabulated for spin rates {low:g} to "
                f"{high:g} rad/s; got spin_rate {rate:g} rad/s (a bearing table is "
                "interpolated, never extrapolated)"
            )
        return min(max(rate, low), high)

    def indices(self, n: int, names: Sequence[str] | None = None) -> tuple[int, int]:
        """The 0-based indices of the bearing's two coordinates in a plant.

        Parameters
        ----------
        n : int
            The plant's number of coordinates.
        names : sequence of str, optional
            The plant's coordinate names (for coordinates given by name).

        Returns
        -------
        (int, int)

        Raises
        ------
        ArgumentError
            For an index out of range or a name the plant does not have.
        """
        found = []
        for coordinate in self.coordinates:
            if isinstance(coordinate, str):
                if names is None or coordinate not in names:
                    known = "none given" if names is None else listed(names)
                    raise ArgumentError(
                        f"{self.label}: coordinates: no coordinate {quoted(coordinate)} in the "
                        f"plant (its coordinates: {known})"
                    )
                found.append(list(names).index(coordinate))
            elif not 0 <= coordinate < n:
                raise ArgumentError(
                    f"{self.label}: coordinates: index {coordinate} is out of range for a "
                    f"plant of {n} coordinates (0-based: 0 to {n - 1})"
                )
            else:
                found.append(coordinate)
        if found[0] == found[1]:
            raise ArgumentError(
                f"{self.label}: coordinates: x and y are the same coordinate ({found[0]})"
            )
        return found[0], found[1]

    def matrices(
        self, spin_rate: float | None, n: int, names: Sequence[str] | None = None
    ) -> tuple[FloatArray, FloatArray]:
        """The bearing's n x n stiffness and damping matrices at `spin_rate`.

        The 2 x 2 blocks of `coefficients` placed at the bearing's
        coordinates, zeros elsewhere.

        Parameters
        ----------
        spin_rate : float or None
            [rad/s] (None: a constant bearing).
        n : int
            The plant's number of coordinates.
        names : sequence of str, optional
            The plant's coordinate names (for coordinates given by name).

        Returns
        -------
        stiffness, damping : ndarray, shape (n, n)
        """
        index = self.indices(n, names)
        where = np.ix_(index, index)
        stiffness, damping = np.zeros((n, n)), np.zeros((n, n))
        block_k, block_c = self.coefficients(spin_rate)
        stiffness[where], damping[where] = block_k, block_c
        return stiffness, damping

    def to_table(self) -> dict[str, Any]:
        """The bearing as a design file's ``[[plant.bearings]]`` table.

        Plain Python values (a TOML writer's input, ``tomli_w.dumps``): its
        coordinates, its ``spin_rates`` and ``interpolation`` if tabulated,
        and every nonzero coefficient, a number if the same at every row,
        else one per spin rate. `load_design` reads it back to the same
        bearing (floats are written exactly).

        Returns
        -------
        dict
        """
        table: dict[str, Any] = {"coordinates": list(self.coordinates)}
        if self.is_tabulated:
            assert self.spin_rates is not None  # tabulated
            table["spin_rates"] = [float(rate) for rate in self.spin_rates]
            table["interpolation"] = self.interpolation
        for key in COEFFICIENTS:
            values = getattr(self, key)
            if not np.all(values == values[0]):
                table[key] = [float(value) for value in values]
            elif values[0] != 0:
                table[key] = float(values[0])
        if not set(COEFFICIENTS) & set(table):  # a design file's table names one at least
            table["kxx"] = 0.0
        return table

    def __repr__(self) -> str:
        rows = "constant" if not self.is_tabulated else f"{self.rows} spin rates"
        how = "" if self.interpolation == "linear" or not self.is_tabulated else ", ross"
        return f"BearingCoefficients({self.label}, {rows}{how})"


def _pair(coordinates: object) -> tuple[int | str, int | str]:
    """`coordinates` as two indices or names."""
    if isinstance(coordinates, (str, bytes)) or not isinstance(coordinates, Iterable):
        raise ArgumentTypeError(
            f"coordinates must be two coordinates (x, y: indices or names); "
            f"got {described(coordinates)}"
        )
    items = tuple(coordinates)
    if len(items) != 2:
        raise DimensionError(
            f"coordinates must be two coordinates (x, y); got {len(items)}: "
            f"{listed(map(str, items))}"
        )
    pair: list[int | str] = []
    for item in items:
        if isinstance(item, (bool, np.bool_)) or not isinstance(item, (int, np.integer, str)):
            raise ArgumentTypeError(
                f"coordinates must be indices (integers) or names (strings); got {described(item)}"
            )
        pair.append(item if isinstance(item, str) else int(item))
    if pair[0] == pair[1]:
        raise ArgumentError(f"coordinates must be two distinct coordinates; got {pair[0]} twice")
    return pair[0], pair[1]


def _ross_interpolant(rates: FloatArray, values: FloatArray) -> Any:
    """ROSS's interpolant of one coefficient's column (``_process_coefficient``)."""
    import scipy.interpolate  # here: a design without a bearing table need not import it

    if rates.size >= 4:
        # ROSS silences FITPACK's warnings about the smoothing condition too
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return scipy.interpolate.UnivariateSpline(rates, values)
    return scipy.interpolate.interp1d(rates, values, kind=rates.size - 1)


def _column(value: object, key: str, rows: int, tabulated: bool) -> FloatArray:
    """A coefficient as `rows` values: a number repeated, or one per spin rate."""
    if np.ndim(value) == 0:  # type: ignore[arg-type]
        return np.full(rows, float(as_real_array(value, key, ndim=0)))  # type: ignore[arg-type]
    values = as_real_array(value, key, ndim=1)  # type: ignore[arg-type]
    if values.size != rows:
        expected = f"{rows} (one per spin rate)" if tabulated else "a number (no spin_rates)"
        raise DimensionError(f"{key} has {values.size} values; expected {expected}")
    return values


def _shown(values: FloatArray) -> str:
    """A short list of numbers for a message."""
    shown = ", ".join(f"{v:g}" for v in values[:6])
    return f"[{shown}{', ...' if values.size > 6 else ''}]"


def bearing_range(bearings: Iterable[BearingCoefficients]) -> tuple[float, float] | None:
    """The spin rates every tabulated bearing of `bearings` covers.

    Parameters
    ----------
    bearings : iterable of BearingCoefficients

    Returns
    -------
    (float, float) or None
        ``(low, high)``, the intersection of their tables' ranges (low > high
        if two tables do not overlap); None if none is tabulated.
    """
    ranges = [b.spin_rate_range for b in bearings if b.spin_rate_range is not None]
    if not ranges:
        return None
    return max(low for low, _ in ranges), min(high for _, high in ranges)


def bearing_terms(
    bearings: Sequence[BearingCoefficients],
    spin_rate: float | None,
    n: int,
    names: Sequence[str] | None = None,
    sparse: bool = False,
) -> dict[str, Any]:
    """The bearings' parts of ``g``, ``k``, ``c`` and ``h`` at `spin_rate`.

    ``K_b`` and ``C_b`` (all bearings, n x n) split as
    `GyroscopicSystem.from_second_order` splits an exported model:
    ``k``: ``(K_b + K_b^T) / 2``, ``h``: ``(K_b - K_b^T) / 2``, ``c``:
    ``(C_b + C_b^T) / 2``, ``g``: ``(C_b - C_b^T) / 2``.

    Parameters
    ----------
    bearings : sequence of BearingCoefficients
    spin_rate : float or None
        [rad/s]; needed if any bearing is tabulated.
    n : int
        The plant's number of coordinates.
    names : sequence of str, optional
        The plant's coordinate names (for bearings on named coordinates).
    sparse : bool
        Give `scipy.sparse.csr_array` matrices (for a sparse plant).

    Returns
    -------
    dict
        ``{"g": ..., "k": ..., "c": ..., "h": ...}``, n x n each.
    """
    rows: list[int] = []
    cols: list[int] = []
    stiffness: list[float] = []
    damping: list[float] = []
    for bearing in checked_bearings(bearings):
        where = bearing.indices(n, names)
        block_k, block_c = bearing.coefficients(spin_rate)
        for i in range(2):
            for j in range(2):
                rows.append(where[i])
                cols.append(where[j])
                stiffness.append(float(block_k[i, j]))
                damping.append(float(block_c[i, j]))

    def assembled(values: list[float]) -> Any:
        # two bearings on one node add up (the COO conversion sums duplicates)
        matrix = scipy.sparse.coo_array((values, (rows, cols)), shape=(n, n)).tocsr()
        return matrix if sparse else matrix.toarray()

    k_b, c_b = assembled(stiffness), assembled(damping)
    return {
        "g": 0.5 * (c_b - c_b.T),
        "k": 0.5 * (k_b + k_b.T),
        "c": 0.5 * (c_b + c_b.T),
        "h": 0.5 * (k_b - k_b.T),
    }


def added(matrix: Any, extra: Any) -> Any:
    """``matrix + extra``, or `extra` where `matrix` is None (no c or h yet).

    Parameters
    ----------
    matrix : ndarray, sparse matrix or None
    extra : ndarray or sparse matrix

    Returns
    -------
    ndarray or sparse matrix
    """
    return extra if matrix is None else matrix + extra


def with_bearings(
    system: GyroscopicSystem,
    bearings: Sequence[BearingCoefficients],
    spin_rate: float | None = None,
) -> GyroscopicSystem:
    """`system` with the bearings' stiffness and damping at `spin_rate` added.

    The terms of `bearing_terms` (the symmetric and skew parts of ``K_b``
    and ``C_b``) added to ``g``, ``k``, ``c`` and ``h``; a sparse system gets
    sparse bearing matrices.

    Parameters
    ----------
    system : GyroscopicSystem
        The plant without the bearings (the shaft, disks, seals ...).
    bearings : sequence of BearingCoefficients
        Their coordinates by index, or by the names of `system`'s coordinates.
    spin_rate : float, optional
        [rad/s]; needed if any bearing is tabulated.

    Returns
    -------
    GyroscopicSystem
        `system` itself if there are no bearings; the checks of
        `GyroscopicSystem` apply to the sums (``k`` must stay positive
        semidefinite, ``c`` too).
    """
    if not checked_bearings(bearings):
        return system
    terms = bearing_terms(bearings, spin_rate, system.n, system.coordinates, system.is_sparse)
    return GyroscopicSystem(
        system.m,
        added(system.g, terms["g"]),
        added(system.k, terms["k"]),
        c=added(system.c, terms["c"]),
        h=added(system.h, terms["h"]),
        coordinates=system.coordinates,
        units=system.units,
    )


def checked_bearings(value: object, name: str = "bearings") -> tuple[BearingCoefficients, ...]:
    """`value` as a tuple of `BearingCoefficients` (None: none).

    Parameters
    ----------
    value : object
        A sequence of bearings, or None.
    name : str
        The argument's name, for the message.

    Returns
    -------
    tuple of BearingCoefficients
    """
    if value is None:
        return ()
    if isinstance(value, BearingCoefficients) or not isinstance(value, (tuple, list)):
        raise ArgumentTypeError(
            f"{name} must be a sequence of BearingCoefficients; got {type(value).__name__}"
        )
    for item in value:
        if not isinstance(item, BearingCoefficients):
            raise ArgumentTypeError(
                f"{name} must hold BearingCoefficients; got {type(item).__name__}"
            )
    return tuple(value)
