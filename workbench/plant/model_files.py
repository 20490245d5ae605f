r"""Plants from matrix files: ``model = "files"`` of a design file.

`FilesModel` holds ``m``, ``g`` and ``k`` of ``m q'' + g q' + k q = Q``
read from NumPy ``.npz`` or Matrix Market ``.mtx`` files, with the
coordinate names, their units and, optionally, candidate actuator columns
``B_q`` (an n x p matrix from a file, with names). docs/designs.md (the
``files`` model) documents the design-file keys and the conventions for
models exported from rotordynamics and structural FE codes.

Files are data: nothing in them is executed. Each file

- must be a regular file (a folder, a device, a FIFO or a socket is
  refused after `os.stat`, before it is opened; it is opened without
  blocking and checked again on the open descriptor);
- must end in ``.npz`` or ``.mtx`` (names files: ``.txt``) and be at most
  `MAX_MATRIX_FILE_BYTES` (2 GiB; names files `MAX_NAMES_FILE_BYTES`);
- ``.npz``: a zip of ``.npy`` arrays, read with ``allow_pickle=False``
  (object arrays are refused); either `scipy.sparse.save_npz` output
  (``csr``, ``csc`` or ``coo``) or `numpy.savez` output with exactly one
  array or an array named after the key (``m``, ``g``, ``k``,
  ``columns``), so that ``numpy.savez("rotor.npz", m=m, g=g, k=k)`` serves
  all three keys; each array's header is checked (dtype, shape, size
  against `MAX_MATRIX_BYTES`) before its data is read;
- ``.mtx``: ``matrix`` of ``coordinate`` or ``array`` format, field
  ``real``, ``double`` or ``integer``, symmetry ``general``,
  ``symmetric`` or ``skew-symmetric``; its header and size line are
  checked before `scipy.io.mmread` reads the entries;
- must hold a finite, real, 2-D matrix of at most `MAX_COORDINATES` rows.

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
import stat
import zipfile
import zlib
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
import scipy.io
import scipy.sparse

from .._limits import format_bytes
from .._reader import MAX_FILE_BYTES, _control_character, _file_kind
from ..errors import ArgumentError, ArgumentTypeError, DesignFileError, WorkbenchError

__all__ = [
    "MATRIX_SUFFIXES",
    "MAX_COLUMNS",
    "MAX_COORDINATES",
    "MAX_MATRIX_BYTES",
    "MAX_MATRIX_FILE_BYTES",
    "MAX_NAMES_FILE_BYTES",
    "FilesModel",
    "load_matrix",
    "load_names",
]

#: Largest matrix file [bytes] (2 GiB).
MAX_MATRIX_FILE_BYTES = 2 * 2**30

#: Largest memory the arrays read from one matrix file may take [bytes]
#: (2 GiB; checked from the headers, before any data is read: a compressed
#: ``.npz`` may be much smaller than what it holds).
MAX_MATRIX_BYTES = 2 * 2**30

#: Most coordinates n a model read from files may have.
MAX_COORDINATES = 1_000_000

#: Most actuator columns p a columns file may hold.
MAX_COLUMNS = 2000

#: Largest names file (coordinates, column names) [bytes].
MAX_NAMES_FILE_BYTES = MAX_FILE_BYTES

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")

#: File name endings of matrix files.
MATRIX_SUFFIXES = (".npz", ".mtx")

#: Most header and comment lines read before a Matrix Market size line.
_MTX_HEADER_LINES = 10_000

_MTX_FIELDS = ("real", "double", "integer")
_MTX_SYMMETRIES = ("general", "symmetric", "skew-symmetric")

#: Arrays of a `scipy.sparse.save_npz` file, by format (beside format, shape, data).
_SPARSE_ARRAYS = {"csr": ("indices", "indptr"), "csc": ("indices", "indptr"), "coo": ("row", "col")}


def _error(key, path, message):
    where = f"{key}: " if key else ""
    return DesignFileError(f"{where}{path}: {message}")


def _open_regular(path, key, what, max_bytes, suffixes):
    """`path` opened for binary reading: checked to be a regular file whose
    name ends in one of `suffixes`, of at most `max_bytes`, by `os.stat`
    before it is opened (a FIFO is never opened), opened without blocking,
    and checked again on the descriptor."""
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise _error(key, path, f"cannot read the {what}: no such file") from None
    except OSError as error:
        raise _error(key, path, f"cannot read the {what}: {error.strerror or error}") from None
    if not stat.S_ISREG(info.st_mode):
        raise _error(
            key,
            path,
            f"cannot read the {what}: it is {_file_kind(info.st_mode)}, not a regular file",
        )
    _check_suffix(path, key, suffixes, what)
    if info.st_size > max_bytes:
        raise _error(
            key,
            path,
            f"the {what} is {info.st_size:,} bytes ({format_bytes(info.st_size)}); the limit "
            f"is {max_bytes:,} ({format_bytes(max_bytes)})",
        )
    try:
        descriptor = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as error:
        raise _error(key, path, f"cannot read the {what}: {error.strerror or error}") from None
    handle = os.fdopen(descriptor, "rb")
    details = os.fstat(handle.fileno())
    if not stat.S_ISREG(details.st_mode) or details.st_size > max_bytes:
        handle.close()
        raise _error(key, path, f"cannot read the {what}: not a regular file within the limit")
    return handle


def _check_suffix(path, key, suffixes, what):
    name = Path(path).name.lower()
    if not any(name.endswith(suffix) for suffix in suffixes):
        raise _error(
            key,
            path,
            f"expected a {what} ending in {' or '.join(suffixes)}; got {Path(path).name!r}",
        )


def load_matrix(
    path,
    key="",
    *,
    array=None,
    max_bytes=MAX_MATRIX_FILE_BYTES,
    max_memory=MAX_MATRIX_BYTES,
    max_rows=MAX_COORDINATES,
    max_columns=MAX_COORDINATES,
):
    """Read one real 2-D matrix from a ``.npz`` or ``.mtx`` file.

    Parameters
    ----------
    path : str or os.PathLike
    key : str
        The design key the file is for (``"plant.k"``), named in errors.
    array : str, optional
        The array to take from a `numpy.savez` file holding several (by
        default the last part of `key`: ``"k"`` for ``"plant.k"``).
    max_bytes, max_memory : int
        Limits on the file's size and on the memory its arrays take [bytes].
    max_rows, max_columns : int
        Limits on the matrix's shape.

    Returns
    -------
    numpy.ndarray or scipy.sparse.csr_array
        float64, finite; dense if the file stores it dense.

    Raises
    ------
    DesignFileError
        If the file is missing, not a regular file, too large, of another
        kind, corrupt, or holds something else than a finite real 2-D
        matrix within the limits; the message names `key` and the path.
    """
    if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)):
        raise ArgumentTypeError(
            f"path must be a str or os.PathLike naming a matrix file; got {type(path).__name__}"
        )
    path = Path(path)
    if array is None:
        array = key.rpartition(".")[2] or None
    with _open_regular(path, key, "matrix file", max_bytes, MATRIX_SUFFIXES) as handle:
        try:
            if path.name.lower().endswith(".npz"):
                matrix = _read_npz(handle, path, key, array, max_memory)
            else:
                matrix = _read_mtx(handle, path, key, max_memory, max_rows, max_columns)
        except DesignFileError:
            raise
        except (
            ValueError,
            TypeError,
            OSError,
            EOFError,
            KeyError,
            IndexError,
            OverflowError,
            RuntimeError,
            zipfile.BadZipFile,
            zlib.error,
        ) as error:
            raise _error(
                key, path, f"cannot read the matrix file: corrupt ({_brief(error)})"
            ) from None
        except MemoryError:
            raise _error(key, path, "cannot read the matrix file: out of memory") from None
    return _checked_matrix(matrix, path, key, max_rows, max_columns)


def _brief(error):
    """A short, content-free description of a reader's exception."""
    text = str(error).splitlines()[0] if str(error) else ""
    return f"{type(error).__name__}: {text[:80]}" if text else type(error).__name__


def _checked_matrix(matrix, path, key, max_rows, max_columns):
    if matrix.ndim != 2:
        raise _error(key, path, f"expected a 2-D matrix; got an array of shape {matrix.shape}")
    rows, cols = matrix.shape
    if rows > max_rows or cols > max_columns:
        raise _error(
            key,
            path,
            f"the matrix is {rows} x {cols}; the limit is {max_rows} x {max_columns}",
        )
    if rows == 0 or cols == 0:
        raise _error(key, path, f"the matrix is empty (shape {matrix.shape})")
    values = matrix.data if scipy.sparse.issparse(matrix) else matrix
    if values.dtype.kind == "c":
        raise _error(key, path, f"expected a real matrix; got complex entries ({values.dtype})")
    if values.dtype.kind not in "fiu":
        raise _error(key, path, f"expected a matrix of real numbers; got dtype {values.dtype}")
    if scipy.sparse.issparse(matrix):
        matrix = scipy.sparse.csr_array(matrix, dtype=float)
        matrix.sum_duplicates()
        values = matrix.data
    else:
        matrix = np.array(matrix, dtype=float, order="C")
        values = matrix
    if not np.all(np.isfinite(values)):
        if scipy.sparse.issparse(matrix):
            coo = matrix.tocoo()
            bad = int(np.flatnonzero(~np.isfinite(coo.data))[0])
            where, value = (int(coo.row[bad]), int(coo.col[bad])), coo.data[bad]
        else:
            where = tuple(int(i) for i in np.argwhere(~np.isfinite(matrix))[0])
            value = matrix[where]
        raise _error(
            key,
            path,
            f"expected finite entries; got {value} at [{where[0]}, {where[1]}] (0-based)",
        )
    return matrix


def _npy_header(archive, info, path, key, kinds, max_memory):
    """``(shape, dtype)`` of one ``.npy`` member, read from its header only."""
    with archive.open(info) as handle:
        version = np.lib.format.read_magic(handle)
        if version == (1, 0):
            shape, _, dtype = np.lib.format.read_array_header_1_0(handle)
        elif version == (2, 0):
            shape, _, dtype = np.lib.format.read_array_header_2_0(handle)
        else:
            raise _error(
                key, path, f"array {info.filename!r}: unsupported .npy format version {version}"
            )
    name = info.filename.removesuffix(".npy")
    if dtype.hasobject or dtype.fields is not None:
        raise _error(
            key,
            path,
            f"array {name!r} holds Python objects (dtype {dtype}); refused: pickled data is "
            "never loaded (allow_pickle=False), save plain numbers",
        )
    if dtype.kind not in kinds:
        got = "complex numbers" if dtype.kind == "c" else f"dtype {dtype}"
        raise _error(key, path, f"array {name!r}: expected {_KIND_NAMES[kinds]}; got {got}")
    size = math.prod(shape) * dtype.itemsize
    if size > max_memory:
        raise _error(
            key,
            path,
            f"array {name!r} of shape {shape} would take {format_bytes(size)}; the limit is "
            f"{format_bytes(max_memory)}",
        )
    return shape, dtype, size


_KIND_NAMES = {
    "fiu": "real numbers",
    "iu": "integers",
    "SU": "a string",
    "b": "a boolean",
    "fiuc": "numbers",
}


def _npy_array(archive, info):
    with archive.open(info) as handle:
        return np.lib.format.read_array(handle, allow_pickle=False)


def _read_npz(handle, path, key, array, max_memory):
    try:
        archive = zipfile.ZipFile(handle)
    except zipfile.BadZipFile:
        raise _error(key, path, "not a NumPy .npz file (not a zip archive)") from None
    with archive:
        members = {}
        for info in archive.infolist():
            if info.is_dir() or not info.filename.endswith(".npy"):
                raise _error(
                    key,
                    path,
                    f"not a NumPy .npz file: it holds {info.filename!r}, not a .npy array",
                )
            members[info.filename.removesuffix(".npy")] = info
        if not members:
            raise _error(key, path, "the .npz file holds no arrays")
        if {"format", "shape", "data"} <= set(members):
            return _read_sparse_npz(archive, members, path, key, max_memory)
        if len(members) == 1:
            (info,) = members.values()
        elif array in members:
            info = members[array]
        else:
            names = ", ".join(sorted(members)[:12]) + (" ..." if len(members) > 12 else "")
            wanted = f", or one named {array!r}" if array else ""
            raise _error(
                key,
                path,
                f"expected one array{wanted} (numpy.savez(file, {array or 'name'}=...)); "
                f"got {len(members)} arrays: {names}",
            )
        shape, _, _ = _npy_header(archive, info, path, key, "fiu", max_memory)
        if len(shape) != 2:
            raise _error(
                key,
                path,
                f"array {info.filename.removesuffix('.npy')!r}: expected a 2-D matrix; got "
                f"shape {shape}",
            )
        return _npy_array(archive, info)


def _read_sparse_npz(archive, members, path, key, max_memory):
    """A `scipy.sparse.save_npz` file (csr, csc, coo), checked array by array."""
    _npy_header(archive, members["format"], path, key, "SU", 64)
    text = _npy_array(archive, members["format"])
    if text.ndim != 0:
        raise _error(key, path, "a sparse .npz file whose 'format' is not one string")
    fmt = text.item()
    fmt = fmt.decode("ascii", "replace") if isinstance(fmt, bytes) else str(fmt)
    if fmt not in _SPARSE_ARRAYS:
        raise _error(
            key,
            path,
            f"sparse format {fmt[:10]!r} is not read; save the matrix as csr, csc or coo "
            "(scipy.sparse.save_npz(file, matrix.tocsr()))",
        )
    parts = ("coords",) if fmt == "coo" and "row" not in members else _SPARSE_ARRAYS[fmt]
    missing = [name for name in parts if name not in members]
    if missing:
        raise _error(
            key, path, f"a sparse {fmt} .npz file without the array(s) {', '.join(missing)}"
        )
    shape_header, _, _ = _npy_header(archive, members["shape"], path, key, "iu", 1024)
    shape = tuple(int(v) for v in _npy_array(archive, members["shape"]).ravel())
    if len(shape) != 2 or min(shape) < 0:
        raise _error(key, path, f"expected a 2-D sparse matrix; got shape {shape}")
    total = 0
    for name in ("data", *parts):
        _, _, size = _npy_header(
            archive, members[name], path, key, "fiu" if name == "data" else "iu", max_memory
        )
        total += size
    if total > max_memory:
        raise _error(
            key,
            path,
            f"the sparse matrix's arrays would take {format_bytes(total)}; the limit is "
            f"{format_bytes(max_memory)}",
        )
    arrays = {name: _npy_array(archive, members[name]) for name in ("data", *parts)}
    data = arrays["data"]
    if data.dtype.kind == "c":
        raise _error(key, path, f"expected a real matrix; got complex entries ({data.dtype})")
    if fmt in ("csr", "csc"):
        kind = scipy.sparse.csr_array if fmt == "csr" else scipy.sparse.csc_array
        matrix = kind((data, arrays["indices"], arrays["indptr"]), shape=shape)
        matrix.check_format(full_check=True)
    else:
        rows, cols = (arrays["row"], arrays["col"]) if "row" in arrays else tuple(arrays["coords"])
        matrix = scipy.sparse.coo_array((data, (rows, cols)), shape=shape)
    return scipy.sparse.csr_array(matrix)


def _read_mtx(handle, path, key, max_memory, max_rows, max_columns):
    """A Matrix Market file: header and size line checked, then `scipy.io.mmread`."""
    banner = handle.readline(1024).decode("ascii", "replace").split()
    if len(banner) != 5 or banner[0] != "%%MatrixMarket" or banner[1].lower() != "matrix":
        raise _error(
            key,
            path,
            "not a Matrix Market file: expected the first line '%%MatrixMarket matrix "
            "<coordinate|array> <real|integer> <general|symmetric|skew-symmetric>'",
        )
    layout, kind, symmetry = (word.lower() for word in banner[2:])
    if layout not in ("coordinate", "array"):
        raise _error(
            key, path, f"Matrix Market format {layout[:20]!r}: expected coordinate or array"
        )
    if kind not in _MTX_FIELDS:
        why = {
            "complex": "complex entries; expected a real matrix",
            "pattern": "a pattern (no values); expected a matrix of real numbers",
        }.get(kind, f"field {kind[:20]!r}; expected real, double or integer")
        raise _error(key, path, f"the Matrix Market file holds {why}")
    if symmetry not in _MTX_SYMMETRIES:
        raise _error(
            key,
            path,
            f"Matrix Market symmetry {symmetry[:20]!r}: expected general, symmetric or "
            "skew-symmetric",
        )
    for _ in range(_MTX_HEADER_LINES):
        line = handle.readline(4096)
        if not line:
            raise _error(key, path, "the Matrix Market file ends before its size line")
        text = line.decode("ascii", "replace").strip()
        if text and not text.startswith("%"):
            break
    else:
        raise _error(key, path, f"more than {_MTX_HEADER_LINES} comment lines before the size line")
    try:
        sizes = [int(word) for word in text.split()]
    except ValueError:
        raise _error(key, path, "the Matrix Market size line is not integers") from None
    expected = 3 if layout == "coordinate" else 2
    if len(sizes) != expected or min(sizes) < 0:
        raise _error(
            key,
            path,
            f"the Matrix Market size line: expected {expected} nonnegative integers "
            f"({'rows columns entries' if expected == 3 else 'rows columns'})",
        )
    rows, cols = sizes[:2]
    if rows > max_rows or cols > max_columns:
        raise _error(
            key, path, f"the matrix is {rows} x {cols}; the limit is {max_rows} x {max_columns}"
        )
    if layout == "coordinate":
        # row and column indices and a value per entry, twice for symmetric storage
        need = sizes[2] * 24 * (1 if symmetry == "general" else 2)
    else:
        need = rows * cols * 8
    if need > max_memory:
        raise _error(
            key,
            path,
            f"the {rows} x {cols} matrix would take {format_bytes(need)}; the limit is "
            f"{format_bytes(max_memory)}",
        )
    handle.seek(0)
    matrix = scipy.io.mmread(handle)
    if scipy.sparse.issparse(matrix):
        matrix = scipy.sparse.csr_array(matrix)
    return matrix


def load_names(path, key="", *, count=None, max_bytes=MAX_NAMES_FILE_BYTES):
    """Names (and units) from a text file: one ``name [unit]`` a line.

    Blank lines and lines starting with ``#`` are skipped; the first word
    of a line is the name, the rest of the line (if any) its unit.

    Returns
    -------
    names : tuple of str
    units : tuple of str or None
        None if no line gives a unit; every line must, if one does.

    Raises
    ------
    DesignFileError
        If the file is missing, not a regular file, too large, not UTF-8,
        holds control characters, gives units on some lines only, or holds
        not `count` names; the message names `key` and the path.
    """
    path = Path(path)
    with _open_regular(path, key, "names file", max_bytes, (".txt",)) as handle:
        data = handle.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise _error(key, path, f"the names file is larger than the limit of {max_bytes:,} bytes")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise _error(key, path, f"not UTF-8 text (byte {error.start})") from None
    names, units = [], []
    for number, line in enumerate(text.splitlines(), start=1):
        bad = _control_character(line, allow_newlines=False)
        if bad is not None and bad != "\t":
            raise _error(key, path, f"line {number}: control character {bad!r}; not allowed")
        words = line.strip()
        if not words or words.startswith("#"):
            continue
        name, _, unit = words.partition(" ") if " " in words else words.partition("\t")
        names.append(name)
        units.append(unit.strip() or None)
    given = [unit is not None for unit in units]
    if any(given) and not all(given):
        line = given.index(False) if given[0] else given.index(True)
        raise _error(
            key,
            path,
            f"give a unit on every line or on none; entry {line + 1} ({names[line]!r}) "
            + ("has none" if given[0] else "has one, the first has none"),
        )
    if count is not None and len(names) != count:
        raise _error(key, path, f"expected {count} names (one a line); got {len(names)}")
    return tuple(names), (tuple(units) if any(given) else None)


def _shape(matrix):
    return tuple(int(v) for v in matrix.shape)


@dataclass(frozen=True, eq=False)
class FilesModel:
    r"""A plant read from matrix files (``model = "files"``).

    ``m q'' + g q' + k q = Q`` with ``g = spin_rate * g_file`` if a spin
    rate is given (the file then holds ``g`` per unit spin rate, as
    rotordynamics tools export it: ROSS's ``G()``), and ``g = g_file``
    otherwise (zero without a file). `k` does not depend on the spin rate
    (a stationary-frame rotor on speed-independent bearings).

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
    """

    m: object = field(repr=False)
    k: object = field(repr=False)
    g_file: object = field(default=None, repr=False)
    spin_rate: float | None = None
    coordinates: tuple | None = None
    units: tuple | None = None
    columns: object = field(default=None, repr=False)
    column_names: tuple | None = None
    column_units: tuple | None = None
    paths: dict = field(default_factory=dict)
    prefix: str = field(default="", repr=False)

    def __post_init__(self):
        n = _shape(self.m)[0]
        for name in ("m", "k", "g_file"):
            matrix = getattr(self, name)
            if matrix is None:
                continue
            shape = _shape(matrix)
            if shape != (n, n):
                label = "g" if name == "g_file" else name
                expected = (
                    "a square (n x n) matrix"
                    if name == "m"
                    else f"a square matrix of the size of m ({n} x {n})"
                )
                raise self._error(label, f"expected {expected}; got {shape[0]} x {shape[1]}")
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
        if self.columns is None:
            if self.column_names or self.column_units is not None:
                raise self._error("columns", "column names or units without a columns file")
            object.__setattr__(self, "column_names", ())
            return
        rows, p = _shape(self.columns)
        if rows != n:
            raise self._error(
                "columns",
                f"expected an n x p matrix with n = {n} rows (one per coordinate); got "
                f"{rows} x {p}",
            )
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

    def _error(self, name, message, with_path=True):
        path = self.paths.get(name) if with_path else None
        key = f"{self.prefix}{_KEYS.get(name, name)}"
        return DesignFileError(f"{key}: {path}: {message}" if path else f"{key}: {message}")

    @classmethod
    def from_files(
        cls,
        m,
        k,
        g=None,
        *,
        spin_rate=None,
        coordinates=None,
        units=None,
        columns=None,
        column_names=None,
        column_units=None,
        base=None,
        prefix="",
    ):
        """Read the model's files.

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
        base : str or os.PathLike, optional
            Folder that relative paths are relative to (a design file's
            folder); default the working directory.
        prefix : str
            Prefix of the keys named in errors (``"plant."``).

        Raises
        ------
        DesignFileError
            For a file that cannot be read or does not fit (naming the key
            and the path).
        """
        base = Path(base) if base is not None else None
        paths = {}

        def resolve(value, name):
            path = Path(value)
            path = base / path if base is not None and not path.is_absolute() else path
            paths[name] = path
            return path

        def key(name):
            return f"{prefix}{_KEYS.get(name, name)}"

        m_matrix = load_matrix(resolve(m, "m"), key("m"), array="m")
        n = _shape(m_matrix)[0]
        k_matrix = load_matrix(resolve(k, "k"), key("k"), array="k")
        g_matrix = None if g is None else load_matrix(resolve(g, "g"), key("g"), array="g")
        if coordinates is not None and isinstance(coordinates, (str, os.PathLike)):
            coordinates, file_units = load_names(
                resolve(coordinates, "coordinates"), key("coordinates"), count=n
            )
            if file_units is not None:
                if units is not None:
                    raise _error(
                        key("units"),
                        paths["coordinates"],
                        "units are given both here and in the coordinates file; give them once",
                    )
                units = file_units
        columns_matrix = None
        if columns is not None:
            columns_matrix = load_matrix(
                resolve(columns, "columns"),
                key("columns"),
                array="columns",
                max_columns=MAX_COLUMNS,
            )
        if column_names is not None and isinstance(column_names, (str, os.PathLike)):
            count = None if columns_matrix is None else _shape(columns_matrix)[1]
            column_names, file_units = load_names(
                resolve(column_names, "column_names"), key("column_names"), count=count
            )
            if file_units is not None:
                if column_units is not None:
                    raise _error(
                        key("column_units"),
                        paths["column_names"],
                        "units are given both here and in the names file; give them once",
                    )
                column_units = file_units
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
            paths=paths,
            prefix=prefix,
        )

    @property
    def n(self):
        """Number of coordinates."""
        return _shape(self.m)[0]

    @property
    def p(self):
        """Number of actuator columns (0 without a columns file)."""
        return 0 if self.columns is None else _shape(self.columns)[1]

    @property
    def is_sparse(self):
        """True if any of m, g, k was stored sparse."""
        return any(scipy.sparse.issparse(a) for a in (self.m, self.k, self.g_file))

    @property
    def g(self):
        """The gyroscopic matrix of the plant: ``spin_rate * g_file`` (or
        `g_file`, or zero)."""
        if self.g_file is None:
            n = self.n
            return scipy.sparse.csr_array((n, n)) if self.is_sparse else np.zeros((n, n))
        if self.spin_rate is None:
            return self.g_file
        return self.spin_rate * self.g_file

    def system(self):
        """The plant as a `GyroscopicSystem` (built once; sparse matrices stay sparse).

        Raises
        ------
        WorkbenchError
            The class `GyroscopicSystem` raises (`NotSymmetricError`,
            `NotPositiveDefiniteError` ...), the message naming the key and
            the file of the matrix.
        """
        return self._system

    def check(self):
        """Build the system now (`system`); returns self."""
        self.system()
        return self

    @functools.cached_property
    def _system(self):
        from .gyroscopic import GyroscopicSystem

        try:
            return GyroscopicSystem(
                self.m, self.g, self.k, coordinates=self.coordinates, units=self.units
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
            if name is None:
                raise
            if name == "g" and self.spin_rate is not None:
                message += f" (g = spin_rate {self.spin_rate:g} x the file's g)"
            path = self.paths.get(name)
            where = f"{self.prefix}{name}: " + (f"{path}: " if path else "")
            raise type(error)(f"{where}{message}") from None

    def __getstate__(self):
        # the built system (its factorizations) is rebuilt after unpickling, not shipped
        state = dict(self.__dict__)
        state.pop("_system", None)
        return state

    def column(self, name):
        """``{coordinate: value}`` of the nonzero entries of the column `name`."""
        if name not in self.column_names:
            raise ArgumentError(
                f"no column {name!r} in the columns file (known: "
                f"{', '.join(self.column_names[:12]) or 'none'}"
                f"{' ...' if len(self.column_names) > 12 else ''})"
            )
        j = self.column_names.index(name)
        if scipy.sparse.issparse(self.columns):
            column = scipy.sparse.csc_array(self.columns[:, [j]])
            rows, values = column.indices, column.data
        else:
            values = self.columns[:, j]
            rows = np.flatnonzero(values)
            values = values[rows]
        return {self.coordinates[i]: float(v) for i, v in zip(rows, values, strict=True) if v}

    def column_unit(self, name):
        """The unit of column `name`'s force, or None if unknown."""
        if self.column_units is None:
            return None
        return self.column_units[self.column_names.index(name)]

    def replace(self, **changes):
        """A copy with some values changed (the matrices are shared, not read again).

        ``replace(spin_rate=...)`` is how a design varies the spin rate: it
        needs a model whose `g` is per unit spin rate (`spin_rate` given).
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

    def __repr__(self):
        spin = "" if self.spin_rate is None else f", spin_rate={self.spin_rate:g}"
        kind = "sparse" if self.is_sparse else "dense"
        files = ", ".join(f"{name}={path.name!r}" for name, path in self.paths.items())
        return (
            f"FilesModel(n={self.n}, {kind}{spin}, p={self.p}"
            + (f", {files}" if files else "")
            + ")"
        )


#: Design keys of the names used in errors.
_KEYS = {
    "columns": "columns.file",
    "column_names": "columns.names",
    "column_units": "columns.units",
}
