r"""Matrix and names files read under bounds: what ``model = "files"`` reads.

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
and as a `scipy.sparse.csr_array` otherwise.
"""

import math
import os
import re
import stat
import zipfile
import zlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any, BinaryIO, cast

import numpy as np
import scipy.io
import scipy.sparse

from ..errors import ArgumentTypeError, DesignFileError
from ..limits import format_bytes
from ..types import Matrix, SparseMatrix
from .reader import MAX_FILE_BYTES, control_character, file_kind

__all__ = [
    "MATRIX_SUFFIXES",
    "MAX_COLUMNS",
    "MAX_COORDINATES",
    "MAX_MATRIX_BYTES",
    "MAX_MATRIX_FILE_BYTES",
    "MAX_NAMES_FILE_BYTES",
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


def file_error(key: str, path: str | os.PathLike[str], message: str) -> DesignFileError:
    """The error to raise for the file at `path`, given for the design key `key`.

    Parameters
    ----------
    key : str
        The design key (``"plant.k"``); empty for none.
    path : str or os.PathLike
        The file.
    message : str
        What is wrong.

    Returns
    -------
    DesignFileError
        Its message names the key, then the path.
    """
    where = f"{key}: " if key else ""
    return DesignFileError(f"{where}{path}: {message}")


def _open_regular(
    path: Path, key: str, what: str, max_bytes: int, suffixes: Sequence[str]
) -> BinaryIO:
    """`path` opened for binary reading: checked to be a regular file whose
    name ends in one of `suffixes`, of at most `max_bytes`, by `os.stat`
    before it is opened (a FIFO is never opened), opened without blocking,
    and checked again on the descriptor."""
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise file_error(key, path, f"cannot read the {what}: no such file") from None
    except OSError as error:
        raise file_error(key, path, f"cannot read the {what}: {error.strerror or error}") from None
    if not stat.S_ISREG(info.st_mode):
        raise file_error(
            key,
            path,
            f"cannot read the {what}: it is {file_kind(info.st_mode)}, not a regular file",
        )
    _check_suffix(path, key, suffixes, what)
    if info.st_size > max_bytes:
        raise file_error(
            key,
            path,
            f"the {what} is {info.st_size:,} bytes ({format_bytes(info.st_size)}); the limit "
            f"is {max_bytes:,} ({format_bytes(max_bytes)})",
        )
    try:
        descriptor = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as error:
        raise file_error(key, path, f"cannot read the {what}: {error.strerror or error}") from None
    handle = os.fdopen(descriptor, "rb")
    details = os.fstat(handle.fileno())
    if not stat.S_ISREG(details.st_mode) or details.st_size > max_bytes:
        handle.close()
        raise file_error(key, path, f"cannot read the {what}: not a regular file within the limit")
    return handle


def _check_suffix(path: Path, key: str, suffixes: Sequence[str], what: str) -> None:
    name = Path(path).name.lower()
    if not any(name.endswith(suffix) for suffix in suffixes):
        raise file_error(
            key,
            path,
            f"expected a {what} ending in {' or '.join(suffixes)}; got {Path(path).name!r}",
        )


def load_matrix(
    path: str | os.PathLike[str],
    key: str = "",
    *,
    array: str | None = None,
    max_bytes: int = MAX_MATRIX_FILE_BYTES,
    max_memory: int = MAX_MATRIX_BYTES,
    max_rows: int = MAX_COORDINATES,
    max_columns: int = MAX_COORDINATES,
) -> Matrix:
    """Read one real 2-D matrix from a ``.npz`` or ``.mtx`` file.

    Parameters
    ----------
    path : str or os.PathLike
        The matrix file.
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
            raise file_error(
                key, path, f"cannot read the matrix file: corrupt ({_brief(error)})"
            ) from None
        except MemoryError:
            raise file_error(key, path, "cannot read the matrix file: out of memory") from None
    return _checked_matrix(matrix, path, key, max_rows, max_columns)


def _brief(error: BaseException) -> str:
    """A short, content-free description of a reader's exception."""
    text = str(error).splitlines()[0] if str(error) else ""
    return f"{type(error).__name__}: {text[:80]}" if text else type(error).__name__


def _checked_matrix(
    matrix: np.ndarray[Any, Any] | SparseMatrix,
    path: Path,
    key: str,
    max_rows: int,
    max_columns: int,
) -> Matrix:
    """`matrix` as a reader returned it, checked and made float64 (sparse: CSR)."""
    if matrix.ndim != 2:
        raise file_error(key, path, f"expected a 2-D matrix; got an array of shape {matrix.shape}")
    rows, cols = matrix.shape
    if rows > max_rows or cols > max_columns:
        raise file_error(
            key,
            path,
            f"the matrix is {rows} x {cols}; the limit is {max_rows} x {max_columns}",
        )
    if rows == 0 or cols == 0:
        raise file_error(key, path, f"the matrix is empty (shape {matrix.shape})")
    values: Any = matrix.data if scipy.sparse.issparse(matrix) else matrix  # the entries
    if values.dtype.kind == "c":
        raise file_error(key, path, f"expected a real matrix; got complex entries ({values.dtype})")
    if values.dtype.kind not in "fiu":
        raise file_error(key, path, f"expected a matrix of real numbers; got dtype {values.dtype}")
    if scipy.sparse.issparse(matrix):
        matrix = scipy.sparse.csr_array(matrix, dtype=float)
        matrix.sum_duplicates()
        values = matrix.data
    else:
        matrix = np.array(matrix, dtype=float, order="C")
        values = matrix
    if not np.all(np.isfinite(values)):
        where: tuple[int, ...]
        if scipy.sparse.issparse(matrix):
            coo = cast(SparseMatrix, matrix).tocoo()
            bad = int(np.flatnonzero(~np.isfinite(coo.data))[0])
            where, value = (int(coo.row[bad]), int(coo.col[bad])), coo.data[bad]
        else:
            where = tuple(int(i) for i in np.argwhere(~np.isfinite(matrix))[0])
            value = matrix[where]
        raise file_error(
            key,
            path,
            f"expected finite entries; got {value} at [{where[0]}, {where[1]}] (0-based)",
        )
    return matrix


def _npy_header(
    archive: zipfile.ZipFile,
    info: zipfile.ZipInfo,
    path: Path,
    key: str,
    kinds: str,
    max_memory: int,
) -> tuple[tuple[int, ...], np.dtype[Any], int]:
    """``(shape, dtype)`` of one ``.npy`` member, read from its header only."""
    with archive.open(info) as handle:
        version = np.lib.format.read_magic(handle)
        if version == (1, 0):
            shape, _, dtype = np.lib.format.read_array_header_1_0(handle)
        elif version == (2, 0):
            shape, _, dtype = np.lib.format.read_array_header_2_0(handle)
        else:
            raise file_error(
                key, path, f"array {info.filename!r}: unsupported .npy format version {version}"
            )
    name = info.filename.removesuffix(".npy")
    if dtype.hasobject or dtype.fields is not None:
        raise file_error(
            key,
            path,
            f"array {name!r} holds Python objects (dtype {dtype}); refused: pickled data is "
            "never loaded (allow_pickle=False), save plain numbers",
        )
    if dtype.kind not in kinds:
        got = "complex numbers" if dtype.kind == "c" else f"dtype {dtype}"
        raise file_error(key, path, f"array {name!r}: expected {_KIND_NAMES[kinds]}; got {got}")
    size = math.prod(shape) * dtype.itemsize
    if size > max_memory:
        raise file_error(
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


def _npy_array(archive: zipfile.ZipFile, info: zipfile.ZipInfo) -> np.ndarray[Any, Any]:
    with archive.open(info) as handle:
        return np.lib.format.read_array(handle, allow_pickle=False)


def _read_npz(handle: BinaryIO, path: Path, key: str, array: str | None, max_memory: int) -> Matrix:
    try:
        archive = zipfile.ZipFile(handle)
    except zipfile.BadZipFile:
        raise file_error(key, path, "not a NumPy .npz file (not a zip archive)") from None
    with archive:
        members: dict[str, zipfile.ZipInfo] = {}
        for info in archive.infolist():
            if info.is_dir() or not info.filename.endswith(".npy"):
                raise file_error(
                    key,
                    path,
                    f"not a NumPy .npz file: it holds {info.filename!r}, not a .npy array",
                )
            members[info.filename.removesuffix(".npy")] = info
        if not members:
            raise file_error(key, path, "the .npz file holds no arrays")
        if {"format", "shape", "data"} <= set(members):
            return _read_sparse_npz(archive, members, path, key, max_memory)
        if len(members) == 1:
            (info,) = members.values()
        elif array in members:
            info = members[array]
        else:
            names = ", ".join(sorted(members)[:12]) + (" ..." if len(members) > 12 else "")
            wanted = f", or one named {array!r}" if array else ""
            raise file_error(
                key,
                path,
                f"expected one array{wanted} (numpy.savez(file, {array or 'name'}=...)); "
                f"got {len(members)} arrays: {names}",
            )
        shape, _, _ = _npy_header(archive, info, path, key, "fiu", max_memory)
        if len(shape) != 2:
            raise file_error(
                key,
                path,
                f"array {info.filename.removesuffix('.npy')!r}: expected a 2-D matrix; got "
                f"shape {shape}",
            )
        return _npy_array(archive, info)


def _read_sparse_npz(
    archive: zipfile.ZipFile,
    members: dict[str, zipfile.ZipInfo],
    path: Path,
    key: str,
    max_memory: int,
) -> SparseMatrix:
    """A `scipy.sparse.save_npz` file (csr, csc, coo), checked array by array."""
    _npy_header(archive, members["format"], path, key, "SU", 64)
    text = _npy_array(archive, members["format"])
    if text.ndim != 0:
        raise file_error(key, path, "a sparse .npz file whose 'format' is not one string")
    fmt = text.item()
    fmt = fmt.decode("ascii", "replace") if isinstance(fmt, bytes) else str(fmt)
    if fmt not in _SPARSE_ARRAYS:
        raise file_error(
            key,
            path,
            f"sparse format {fmt[:10]!r} is not read; save the matrix as csr, csc or coo "
            "(scipy.sparse.save_npz(file, matrix.tocsr()))",
        )
    parts = ("coords",) if fmt == "coo" and "row" not in members else _SPARSE_ARRAYS[fmt]
    missing = [name for name in parts if name not in members]
    if missing:
        raise file_error(
            key, path, f"a sparse {fmt} .npz file without the array(s) {', '.join(missing)}"
        )
    shape_header, _, _ = _npy_header(archive, members["shape"], path, key, "iu", 1024)
    shape = tuple(int(v) for v in _npy_array(archive, members["shape"]).ravel())
    if len(shape) != 2 or min(shape) < 0:
        raise file_error(key, path, f"expected a 2-D sparse matrix; got shape {shape}")
    total = 0
    for name in ("data", *parts):
        _, _, size = _npy_header(
            archive, members[name], path, key, "fiu" if name == "data" else "iu", max_memory
        )
        total += size
    if total > max_memory:
        raise file_error(
            key,
            path,
            f"the sparse matrix's arrays would take {format_bytes(total)}; the limit is "
            f"{format_bytes(max_memory)}",
        )
    arrays = {name: _npy_array(archive, members[name]) for name in ("data", *parts)}
    data = arrays["data"]
    if data.dtype.kind == "c":
        raise file_error(key, path, f"expected a real matrix; got complex entries ({data.dtype})")
    if fmt in ("csr", "csc"):
        kind = scipy.sparse.csr_array if fmt == "csr" else scipy.sparse.csc_array
        matrix = kind((data, arrays["indices"], arrays["indptr"]), shape=shape)
        matrix.check_format(full_check=True)
    else:
        rows, cols = (arrays["row"], arrays["col"]) if "row" in arrays else tuple(arrays["coords"])
        matrix = scipy.sparse.coo_array((data, (rows, cols)), shape=shape)
    return scipy.sparse.csr_array(matrix)


def _read_mtx(
    handle: BinaryIO, path: Path, key: str, max_memory: int, max_rows: int, max_columns: int
) -> Matrix:
    """A Matrix Market file: header and size line checked, then `scipy.io.mmread`."""
    banner = handle.readline(1024).decode("ascii", "replace").split()
    if len(banner) != 5 or banner[0] != "%%MatrixMarket" or banner[1].lower() != "matrix":
        raise file_error(
            key,
            path,
            "not a Matrix Market file: expected the first line '%%MatrixMarket matrix "
            "<coordinate|array> <real|integer> <general|symmetric|skew-symmetric>'",
        )
    layout, kind, symmetry = (word.lower() for word in banner[2:])
    if layout not in ("coordinate", "array"):
        raise file_error(
            key, path, f"Matrix Market format {layout[:20]!r}: expected coordinate or array"
        )
    if kind not in _MTX_FIELDS:
        why = {
            "complex": "complex entries; expected a real matrix",
            "pattern": "a pattern (no values); expected a matrix of real numbers",
        }.get(kind, f"field {kind[:20]!r}; expected real, double or integer")
        raise file_error(key, path, f"the Matrix Market file holds {why}")
    if symmetry not in _MTX_SYMMETRIES:
        raise file_error(
            key,
            path,
            f"Matrix Market symmetry {symmetry[:20]!r}: expected general, symmetric or "
            "skew-symmetric",
        )
    for _ in range(_MTX_HEADER_LINES):
        line = handle.readline(4096)
        if not line:
            raise file_error(key, path, "the Matrix Market file ends before its size line")
        text = line.decode("ascii", "replace").strip()
        if text and not text.startswith("%"):
            break
    else:
        raise file_error(
            key, path, f"more than {_MTX_HEADER_LINES} comment lines before the size line"
        )
    try:
        sizes = [int(word) for word in text.split()]
    except ValueError:
        raise file_error(key, path, "the Matrix Market size line is not integers") from None
    expected = 3 if layout == "coordinate" else 2
    if len(sizes) != expected or min(sizes) < 0:
        raise file_error(
            key,
            path,
            f"the Matrix Market size line: expected {expected} nonnegative integers "
            f"({'rows columns entries' if expected == 3 else 'rows columns'})",
        )
    rows, cols = sizes[:2]
    if rows > max_rows or cols > max_columns:
        raise file_error(
            key, path, f"the matrix is {rows} x {cols}; the limit is {max_rows} x {max_columns}"
        )
    if layout == "coordinate":
        # row and column indices and a value per entry, twice for symmetric storage
        need = sizes[2] * 24 * (1 if symmetry == "general" else 2)
    else:
        need = rows * cols * 8
    if need > max_memory:
        raise file_error(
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


def load_names(
    path: str | os.PathLike[str],
    key: str = "",
    *,
    count: int | None = None,
    max_bytes: int = MAX_NAMES_FILE_BYTES,
) -> tuple[tuple[str, ...], tuple[str, ...] | None]:
    """Names (and units) from a text file: one ``name [unit]`` a line.

    Blank lines and lines starting with ``#`` are skipped; the first word
    of a line is the name, the rest of the line (if any) its unit.

    Parameters
    ----------
    path : str or os.PathLike
        The names file (``.txt``).
    key : str
        The design key the file is for, named in errors.
    count : int, optional
        Required number of names.
    max_bytes : int
        Largest accepted file size [bytes].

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
        raise file_error(
            key, path, f"the names file is larger than the limit of {max_bytes:,} bytes"
        )
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise file_error(key, path, f"not UTF-8 text (byte {error.start})") from None
    names: list[str] = []
    units: list[str | None] = []
    for number, line in enumerate(text.splitlines(), start=1):
        bad = control_character(line, allow_newlines=False)
        if bad is not None and bad != "\t":
            raise file_error(key, path, f"line {number}: control character {bad!r}; not allowed")
        words = line.strip()
        if not words or words.startswith("#"):
            continue
        name, _, unit = words.partition(" ") if " " in words else words.partition("\t")
        names.append(name)
        units.append(unit.strip() or None)
    given = [unit is not None for unit in units]
    if any(given) and not all(given):
        entry = given.index(False) if given[0] else given.index(True)
        raise file_error(
            key,
            path,
            f"give a unit on every line or on none; entry {entry + 1} ({names[entry]!r}) "
            + ("has none" if given[0] else "has one, the first has none"),
        )
    if count is not None and len(names) != count:
        raise file_error(key, path, f"expected {count} names (one a line); got {len(names)}")
    # units given on some lines only were refused above: all of them are strings here
    return tuple(names), (cast(tuple[str, ...], tuple(units)) if any(given) else None)
