r"""Plants from matrix files: ``model = "files"`` of a design file.

`FilesModel` holds ``m``, ``g`` and ``k`` of ``m q'' + g q' + k q = Q``
read from NumPy ``.npz`` or Matrix Market ``.mtx`` files, with the
coordinate names, their units and, optionally, candidate actuator columns
``B_q`` (an n x p matrix from a file, with names), and bearings whose
coefficients may be tabulated against the spin rate
(`workbench.plant.bearings`). docs/designs.md (the
``files`` model) documents the design-file keys and the conventions for
models exported from rotordynamics and structural FE codes.

The files are read by `workbench.io.matrix_files` (`load_matrix`,
`load_names`): data only, bounded, regular files. `FilesModel.from_files`
reads every matrix file's headers first (`matrix_header`): the shapes
against each other, and the memory reading them all takes (plus the dense
forms of a sparse plant small enough to be converted, `DENSE_LIMIT`)
against one limit, ``max_memory`` (a design file's ``[limits]
memory_mb``), before any entry is read.

A matrix comes back dense (`numpy.ndarray`) if the file stores it dense,
and as a `scipy.sparse.csr_array` otherwise; `FilesModel.system` passes
either on to `GyroscopicSystem`, which checks the shapes, the
(skew-)symmetry and the definiteness (a sparse Cholesky attempt for
sparse matrices); `FilesModel.check` names the key and the file of any
matrix it refuses.
"""

import functools
import math
import os
import re
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, ClassVar, Self

import numpy as np
import scipy.sparse

from ..errors import ArgumentError, ArgumentTypeError, DesignFileError, WorkbenchError
from ..io.matrix_files import (
    MAX_COLUMNS,
    MatrixHeader,
    file_error,
    load_matrix,
    load_names,
    matrix_header,
)
from ..limits import MAX_MEMORY, format_bytes
from ..types import Matrix
from .bearings import BearingCoefficients, bearing_range, bearing_terms, checked_bearings
from .gyroscopic import DENSE_LIMIT, GyroscopicSystem, PlantModel

__all__ = ["FilesModel"]

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")

#: A names argument of `FilesModel.from_files`: a names file, or the names.
_Names = str | os.PathLike[str] | tuple[str, ...] | None

#: Units: one for all (a string) or one each.
_Units = str | tuple[str, ...] | None


def _shape(matrix: Matrix) -> tuple[int, ...]:
    return tuple(int(v) for v in matrix.shape)


@dataclass(frozen=True, eq=False)
class FilesModel(PlantModel):
    r"""A plant read from matrix files (``model = "files"``).

    ``m q'' + g q' + k q = Q`` with ``g = spin_rate * g_file`` if a spin
    rate is given (the file then holds ``g`` per unit spin rate, as
    rotordynamics tools export it: ROSS's ``G()``), and ``g = g_file``
    otherwise (zero without a file). `k` does not depend on the spin rate
    (the shaft in the stationary frame); `bearings` add stiffness and
    damping that may (`workbench.plant.bearings.bearing_terms`).

    Use `from_files` to read the files; the constructor takes matrices
    already read.

    Attributes
    ----------
    m, k : ndarray or scipy.sparse.csr_array, shape (n, n)
    g_file : ndarray, scipy.sparse.csr_array or None
        The gyroscopic matrix as read (per unit spin rate if `spin_rate`
        is not None); None for ``g = 0``.
    spin_rate : float or None
        ``Omega`` [rad/s]; None if ``g`` is not scaled.
    coordinates : tuple of str
        Default ``q1 .. qn``.
    units : tuple of str or None
    columns : ndarray, scipy.sparse.csr_array or None, shape (n, p)
        Candidate actuator columns ``B_q``.
    column_names : tuple of str
        Default ``b1 .. bp``.
    column_units : tuple of str or None
    paths : dict
        ``{key: pathlib.Path}`` of the files read (``"m"``, ``"g"``,
        ``"k"``, ``"coordinates"``, ``"columns"``, ``"column_names"``).
    prefix : str
        Prefix of the keys named in errors (``"plant."``).
    bearings : tuple of BearingCoefficients
        Bearings on named coordinates, added at the spin rate (a tabulated
        one needs `spin_rate`, within its table).
    """

    m: Matrix = field(repr=False)
    k: Matrix = field(repr=False)
    g_file: Matrix | None = field(default=None, repr=False)
    spin_rate: float | None = None
    coordinates: tuple[str, ...] | None = None
    units: _Units = None
    columns: Matrix | None = field(default=None, repr=False)
    column_names: tuple[str, ...] | None = None
    column_units: _Units = None
    paths: dict[str, Path] = field(default_factory=dict)
    prefix: str = field(default="", repr=False)
    bearings: tuple[BearingCoefficients, ...] = field(default=(), kw_only=True)

    def __post_init__(self) -> None:
        object.__setattr__(self, "bearings", checked_bearings(self.bearings))
        n = _shape(self.m)[0]
        self._check_shapes(n)
        self._check_spin_rate()
        self._store_coordinates(n)
        if self.columns is None:
            if self.column_names or self.column_units is not None:
                raise self._error("columns", "column names or units without a columns file")
            object.__setattr__(self, "column_names", ())
            return
        self._store_columns(n)

    def _check_shapes(self, n: int) -> None:
        """`m`, `k` and `g_file` are n x n."""
        for name in ("m", "k", "g_file"):
            matrix = getattr(self, name)
            if matrix is None:
                continue
            label = "g" if name == "g_file" else name
            problem = _shape_problem(label, _shape(matrix), n)
            if problem:
                raise self._error(label, problem)

    def _check_spin_rate(self) -> None:
        """`spin_rate` checked (a finite number, with a g file) and made a float."""
        if self.spin_rate is not None:
            if isinstance(self.spin_rate, bool) or not isinstance(
                self.spin_rate, (int, float, np.floating)
            ):
                raise ArgumentTypeError(
                    "spin_rate must be a number [rad/s] or None; got "
                    f"{type(self.spin_rate).__name__}"
                )
            if not math.isfinite(self.spin_rate):
                raise ArgumentError(f"spin_rate must be finite; got {self.spin_rate}")
            if self.g_file is None:
                raise self._error(
                    "spin_rate",
                    "a spin rate scales the gyroscopic matrix per unit spin rate: give the "
                    "g file too",
                    with_path=False,
                )
            object.__setattr__(self, "spin_rate", float(self.spin_rate))

    def _store_coordinates(self, n: int) -> None:
        """`coordinates` (default ``q1 .. qn``) and `units`, one per coordinate."""
        coordinates = (
            tuple(f"q{i + 1}" for i in range(n))
            if self.coordinates is None
            else tuple(self.coordinates)
        )
        if len(coordinates) != n:
            raise self._error(
                "coordinates", f"expected {n} names (one per row of m); got {len(coordinates)}"
            )
        object.__setattr__(self, "coordinates", coordinates)
        if self.units is not None:
            units = (self.units,) * n if isinstance(self.units, str) else tuple(self.units)
            if len(units) != n:
                raise self._error(
                    "units", f"expected one unit for all or {n}; got {len(units)}", False
                )
            object.__setattr__(self, "units", units)

    def _store_columns(self, n: int) -> None:
        """`columns` checked (n x p), `column_names` (default ``b1 .. bp``:
        identifiers, unique) and `column_units`, one per column."""
        assert self.columns is not None  # the caller's case
        rows, p = _shape(self.columns)
        problem = _shape_problem("columns", (rows, p), n)
        if problem:
            raise self._error("columns", problem)
        if p > MAX_COLUMNS:
            raise self._error("columns", f"{p} columns; at most {MAX_COLUMNS}")
        names = (
            tuple(f"b{j + 1}" for j in range(p))
            if self.column_names is None
            else tuple(self.column_names)
        )
        if len(names) != p:
            raise self._error(
                "column_names", f"expected {p} names (one per column); got {len(names)}"
            )
        for name in names:
            if not isinstance(name, str) or not _NAME.match(name):
                raise self._error(
                    "column_names",
                    "column names must be identifiers (letters, digits, '_'; not starting "
                    f"with a digit); got {name!r:.40}",
                )
        repeated = sorted({name for name in names if names.count(name) > 1})
        if repeated:
            raise self._error(
                "column_names", f"names must be unique; repeated: {', '.join(repeated[:5])}"
            )
        object.__setattr__(self, "column_names", names)
        if self.column_units is not None:
            units = (
                (self.column_units,) * p
                if isinstance(self.column_units, str)
                else tuple(self.column_units)
            )
            if len(units) != p:
                raise self._error(
                    "column_units", f"expected one unit for all or {p}; got {len(units)}", False
                )
            object.__setattr__(self, "column_units", units)

    def _error(self, name: str, message: str, with_path: bool = True) -> DesignFileError:
        path = self.paths.get(name) if with_path else None
        key = f"{self.prefix}{_KEYS.get(name, name)}"
        return DesignFileError(f"{key}: {path}: {message}" if path else f"{key}: {message}")

    @classmethod
    def from_files(
        cls,
        m: str | os.PathLike[str],
        k: str | os.PathLike[str],
        g: str | os.PathLike[str] | None = None,
        *,
        spin_rate: float | None = None,
        coordinates: _Names = None,
        units: _Units = None,
        columns: str | os.PathLike[str] | None = None,
        column_names: _Names = None,
        column_units: _Units = None,
        base: str | os.PathLike[str] | None = None,
        prefix: str = "",
        max_memory: int = MAX_MEMORY,
        limit_name: str = "max_memory",
        bearings: tuple[BearingCoefficients, ...] = (),
    ) -> Self:
        """Read the model's files.

        Every matrix file's headers are read first: the shapes are checked
        against each other, and the memory reading all of them takes
        (`workbench.io.matrix_files.MatrixHeader.memory`, plus ``3 n^2 x 8``
        bytes for the dense forms of a sparse plant of n up to
        `DENSE_LIMIT`, which the design routes and a full modal analysis
        build) against `max_memory`, before any entry is read.

        Parameters
        ----------
        m, k, g : str or os.PathLike
            Matrix files (``.npz``, ``.mtx``); `g` optional (``g = 0``).
        spin_rate : float, optional
            [rad/s]: `g` holds the gyroscopic matrix per unit spin rate.
        coordinates : str, os.PathLike or sequence of str, optional
            A ``.txt`` names file (``name [unit]`` a line) or the names.
        units : str or sequence of str, optional
            One unit for all coordinates or one each (not with units in the
            coordinates file).
        columns : str or os.PathLike, optional
            A matrix file of candidate actuator columns (n x p).
        column_names : str, os.PathLike or sequence of str, optional
            A names file (``name [unit]`` a line) or the names.
        column_units : str or sequence of str, optional
            One unit for all columns or one each (not with units in the
            names file).
        base : str or os.PathLike, optional
            Folder that relative paths are relative to (a design file's
            folder); default the working directory.
        prefix : str
            Prefix of the keys named in errors (``"plant."``).
        max_memory : int
            Limit on the memory reading the matrix files takes [bytes]
            (default `workbench.limits.MAX_MEMORY`, 500 MB, as a design
            file's ``[limits] memory_mb``).
        limit_name : str
            How to raise `max_memory`, for the message (``"[limits]
            memory_mb"`` for a design file).
        bearings : tuple of BearingCoefficients
            Bearings added to the matrices read (on the coordinates' names
            or indices), interpolated at the spin rate.

        Returns
        -------
        FilesModel
            The matrices as read (not yet checked: `system`, `check`).

        Raises
        ------
        DesignFileError
            For a file that cannot be read or does not fit (naming the key
            and the path).
        """
        files = _Files(base, prefix, max_memory, limit_name)
        given = {"m": m, "k": k, "g": g, "columns": columns}
        files.check_headers({name: value for name, value in given.items() if value is not None})
        m_matrix = files.matrix(m, "m")
        n = _shape(m_matrix)[0]
        k_matrix = files.matrix(k, "k")
        g_matrix = None if g is None else files.matrix(g, "g")
        coordinates, units = files.names(
            coordinates, units, "coordinates", "units", n, "coordinates file"
        )
        columns_matrix = None if columns is None else files.matrix(columns, "columns")
        count = None if columns_matrix is None else _shape(columns_matrix)[1]
        column_names, column_units = files.names(
            column_names, column_units, "column_names", "column_units", count, "names file"
        )
        return cls(
            m=m_matrix,
            k=k_matrix,
            g_file=g_matrix,
            spin_rate=spin_rate,
            coordinates=coordinates,
            units=units,
            columns=columns_matrix,
            column_names=column_names,
            column_units=column_units,
            paths=files.paths,
            prefix=prefix,
            bearings=bearings,
        )

    @property
    def n(self) -> int:
        """Number of coordinates."""
        return _shape(self.m)[0]

    @property
    def p(self) -> int:
        """Number of actuator columns (0 without a columns file)."""
        return 0 if self.columns is None else _shape(self.columns)[1]

    @property
    def is_sparse(self) -> bool:
        """True if any of m, g, k was stored sparse."""
        return any(scipy.sparse.issparse(a) for a in (self.m, self.k, self.g_file))

    @property
    def g(self) -> Matrix:
        """The gyroscopic matrix of the plant: ``spin_rate * g_file`` (or
        `g_file`, or zero)."""
        if self.g_file is None:
            n = self.n
            return scipy.sparse.csr_array((n, n)) if self.is_sparse else np.zeros((n, n))
        if self.spin_rate is None:
            return self.g_file
        return self.spin_rate * self.g_file

    model: ClassVar[str] = "files"

    def system(self, spin_rate: float | None = None) -> GyroscopicSystem:
        """The plant as a `GyroscopicSystem` (built once; sparse matrices stay sparse).

        Parameters
        ----------
        spin_rate : float, optional
            Another spin rate [rad/s] (`replace`; the model's `g` must be per
            unit spin rate).

        Returns
        -------
        GyroscopicSystem

        Raises
        ------
        WorkbenchError
            The class `GyroscopicSystem` raises (`NotSymmetricError`,
            `NotPositiveDefiniteError` ...), the message naming the key and
            the file of the matrix.
        """
        if spin_rate is not None:
            return self.replace(spin_rate=spin_rate).system()
        return self._system

    def check(self) -> Self:
        """Build the system now (`system`); returns self.

        Returns
        -------
        FilesModel
            This model.
        """
        self.system()
        return self

    @property
    def is_affine_in_spin_rate(self) -> bool:
        """True if the plant's matrices are affine in the spin rate (``g =
        spin_rate g_file``, the rest fixed); False with a bearing tabulated
        against the spin rate (its coefficients interpolated at each rate)."""
        return not any(bearing.is_tabulated for bearing in self.bearings)

    @property
    def spin_rate_range(self) -> tuple[float, float] | None:
        """The spin rates [rad/s] every tabulated bearing covers; None: any."""
        return bearing_range(self.bearings)

    def _with_bearings(self) -> dict[str, Matrix | None]:
        """``g``, ``k``, ``c``, ``h`` with the bearings at the spin rate added
        (before `GyroscopicSystem` checks ``k``: the shaft alone may be free)."""
        matrices: dict[str, Matrix | None] = {"g": self.g, "k": self.k, "c": None, "h": None}
        if not self.bearings:
            return matrices
        terms = bearing_terms(self.bearings, self.spin_rate, self.n, self.coordinates, True)
        for name, term in terms.items():
            matrix = matrices[name]
            if matrix is None:
                matrices[name] = term if self.is_sparse else term.toarray()
            else:  # sparse stays sparse; a dense matrix is small enough to add a dense term
                dense = not scipy.sparse.issparse(matrix)
                matrices[name] = matrix + (term.toarray() if dense else term)
        return matrices

    @functools.cached_property
    def _system(self) -> GyroscopicSystem:
        matrices = self._with_bearings()
        try:
            return GyroscopicSystem(
                self.m,
                matrices["g"],
                matrices["k"],
                c=matrices["c"],
                h=matrices["h"],
                coordinates=self.coordinates,
                units=self.units,
            )
        except WorkbenchError as error:
            message = str(error)
            name = next(
                (
                    label
                    for label in ("m", "g", "k", "coordinates", "units")
                    if message.startswith(f"{label} ") or message.startswith(f"{label}:")
                ),
                None,
            )
            if name is None and self.bearings and message.startswith(("c ", "h ")):
                # only the bearings give a files plant damping or circulatory forces
                raise type(error)(
                    f"{self.prefix}bearings: {message} (the bearings' coefficients at spin_rate "
                    f"{self.spin_rate})"
                ) from None
            if name is None:
                raise
            if name == "g" and self.spin_rate is not None:
                message += f" (g = spin_rate {self.spin_rate:g} x the file's g)"
            if name in ("g", "k") and self.bearings:
                message += " (with the bearings' coefficients added)"
            path = self.paths.get(name)
            where = f"{self.prefix}{name}: " + (f"{path}: " if path else "")
            raise type(error)(f"{where}{message}") from None

    def __getstate__(self) -> dict[str, Any]:
        # the built system (its factorizations) is rebuilt after unpickling, not shipped
        state = dict(self.__dict__)
        state.pop("_system", None)
        return state

    def column(self, name: str) -> dict[str, float]:
        """``{coordinate: value}`` of the nonzero entries of the column `name`.

        Parameters
        ----------
        name : str
            One of `column_names`.

        Returns
        -------
        dict of str to float
        """
        # construction sets the names (() without columns) and the coordinates
        assert self.column_names is not None and self.coordinates is not None
        if name not in self.column_names:
            raise ArgumentError(
                f"no column {name!r} in the columns file (known: "
                f"{', '.join(self.column_names[:12]) or 'none'}"
                f"{' ...' if len(self.column_names) > 12 else ''})"
            )
        j = self.column_names.index(name)
        assert self.columns is not None  # a column name comes with the columns
        if scipy.sparse.issparse(self.columns):
            column = scipy.sparse.csc_array(self.columns[:, [j]])
            rows, values = column.indices, column.data
        else:
            values = self.columns[:, j]
            rows = np.flatnonzero(values)
            values = values[rows]
        return {self.coordinates[i]: float(v) for i, v in zip(rows, values, strict=True) if v}

    def column_unit(self, name: str) -> str | None:
        """The unit of column `name`'s force, or None if unknown.

        Parameters
        ----------
        name : str
            One of `column_names`.

        Returns
        -------
        str or None
        """
        if self.column_units is None:
            return None
        assert self.column_names is not None  # units come with the columns' names
        return self.column_units[self.column_names.index(name)]

    def replace(self, **changes: Any) -> Self:
        """A copy with some values changed (the matrices are shared, not read again).

        ``replace(spin_rate=...)`` is how a design varies the spin rate: it
        needs a model whose `g` is per unit spin rate (`spin_rate` given).

        Parameters
        ----------
        **changes
            New values of fields (``spin_rate=2.0``).

        Returns
        -------
        FilesModel
        """
        allowed = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - allowed)
        if unknown:
            raise ArgumentTypeError(f"unknown value(s): {', '.join(unknown)}")
        if "spin_rate" in changes and self.spin_rate is None:
            raise ArgumentError(
                f"{self.prefix}spin_rate: this model has no spin rate to vary: its g is not "
                "per unit spin rate (give spin_rate with g per unit spin rate)"
            )
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return type(self)(**values)

    def __repr__(self) -> str:
        spin = "" if self.spin_rate is None else f", spin_rate={self.spin_rate:g}"
        kind = "sparse" if self.is_sparse else "dense"
        files = ", ".join(f"{name}={path.name!r}" for name, path in self.paths.items())
        bearings = f", bearings={len(self.bearings)}" if self.bearings else ""
        return (
            f"FilesModel(n={self.n}, {kind}{spin}, p={self.p}{bearings}"
            + (f", {files}" if files else "")
            + ")"
        )


def _shape_problem(label: str, shape: tuple[int, ...], n: int) -> str | None:
    """What is wrong with the shape of the matrix `label` of a plant of n
    coordinates (``m`` fixes n: it only has to be square), or None."""
    rows, cols = shape
    if label == "columns":
        if rows == n:
            return None
        return (
            f"expected an n x p matrix with n = {n} rows (one per coordinate); got {rows} x {cols}"
        )
    if shape == (n, n):
        return None
    expected = (
        "a square (n x n) matrix"
        if label == "m"
        else f"a square matrix of the size of m ({n} x {n})"
    )
    return f"expected {expected}; got {rows} x {cols}"


class _Files:
    """Where `FilesModel.from_files` reads: paths resolved against `base` and
    recorded by name, the design keys its errors name, and the memory limit."""

    def __init__(
        self,
        base: str | os.PathLike[str] | None,
        prefix: str,
        max_memory: int = MAX_MEMORY,
        limit_name: str = "max_memory",
    ) -> None:
        self.base = Path(base) if base is not None else None
        self.prefix = prefix
        self.paths: dict[str, Path] = {}
        if isinstance(max_memory, bool) or not isinstance(max_memory, (int, np.integer)):
            raise ArgumentTypeError(
                f"max_memory must be an integer number of bytes; got {type(max_memory).__name__}"
            )
        if max_memory <= 0:
            raise ArgumentError(f"max_memory must be positive [bytes]; got {max_memory}")
        self.max_memory, self.limit_name = int(max_memory), limit_name

    def resolve(self, value: str | os.PathLike[str], name: str) -> Path:
        """The path of the file for `name` (recorded in `paths`)."""
        path = Path(value)
        path = self.base / path if self.base is not None and not path.is_absolute() else path
        self.paths[name] = path
        return path

    def key(self, name: str) -> str:
        """The design key of `name`, for errors (``"plant.columns.file"``)."""
        return f"{self.prefix}{_KEYS.get(name, name)}"

    def _columns_limit(self, name: str) -> dict[str, int]:
        return {"max_columns": MAX_COLUMNS} if name == "columns" else {}

    def check_headers(self, values: dict[str, str | os.PathLike[str]]) -> None:
        """The matrix files of `values` (``{name: file}``, m first) checked
        from their headers: shapes against m's and each other, and the memory
        reading them takes, all together, against the limit."""
        headers: dict[str, MatrixHeader] = {}
        for name, value in values.items():
            header = matrix_header(
                self.resolve(value, name), self.key(name), array=name, **self._columns_limit(name)
            )
            headers[name] = header
            if header.memory > self.max_memory:
                raise file_error(
                    self.key(name),
                    self.paths[name],
                    f"{header.describe()} would take {format_bytes(header.memory)}; the limit is "
                    f"{format_bytes(self.max_memory)} ({self.limit_name})",
                )
        n = headers["m"].shape[0]
        for name, header in headers.items():
            problem = _shape_problem(name, header.shape, n)
            if problem:
                raise file_error(self.key(name), self.paths[name], problem)
        parts = {
            f"{self.key(name)} {self.paths[name].name} {format_bytes(header.memory)}": header.memory
            for name, header in headers.items()
        }
        plant = [header.sparse for name, header in headers.items() if name != "columns"]
        if n <= DENSE_LIMIT and any(plant):
            parts[f"the dense m, g, k of n = {n} {format_bytes(24 * n * n)}"] = 24 * n * n
        total = sum(parts.values())
        if total > self.max_memory:
            keys = ", ".join(self.key(name) for name in headers)
            raise DesignFileError(
                f"{keys}: the model's matrix files would take {format_bytes(total)} together "
                f"({', '.join(parts)}); the limit is {format_bytes(self.max_memory)} "
                f"({self.limit_name})"
            )

    def matrix(self, value: str | os.PathLike[str], name: str) -> Matrix:
        """The matrix file for `name` read (`load_matrix`, its array `name`)."""
        return load_matrix(
            self.resolve(value, name),
            self.key(name),
            array=name,
            max_memory=self.max_memory,
            limit_name=self.limit_name,
            **self._columns_limit(name),
        )

    def names(
        self,
        value: _Names,
        units: _Units,
        name: str,
        units_name: str,
        count: int | None,
        what: str,
    ) -> tuple[tuple[str, ...] | None, _Units]:
        """The names `value` (read from the names file it names, if it does,
        `count` of them) and their `units` (from the file if it gives them)."""
        if isinstance(value, (str, os.PathLike)):
            value, file_units = load_names(self.resolve(value, name), self.key(name), count=count)
            if file_units is not None:
                if units is not None:
                    raise file_error(
                        self.key(units_name),
                        self.paths[name],
                        f"units are given both here and in the {what}; give them once",
                    )
                units = file_units
        return value, units


#: Design keys of the names used in errors.
_KEYS = {
    "columns": "columns.file",
    "column_names": "columns.names",
    "column_units": "columns.units",
}
