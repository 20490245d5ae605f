r"""Matrix and names files read under bounds: what ``model = "files"`` reads.

Files are data: nothing in them is executed. Each file

- must be a regular file (a folder, a device, a FIFO or a socket is
  refused after `os.stat`, before it is opened; it is opened without
  blocking and checked again on the open descriptor);
- must end in ``.npz`` or ``.mtx`` (names files: ``.txt``) and be at most
  `MAX_MATRIX_FILE_BYTES` (2 GiB; names files `MAX_NAMES_FILE_BYTES`);
- ``.npz``: a zip of ``.npy`` arrays, read with ``allow_pickle=False``
  (object arrays are refused unread); either `scipy.sparse.save_npz`
  output (``csr``, ``csc`` or ``coo``) or `numpy.savez` output with
  exactly one array or an array named after the key (``m``, ``g``, ``k``,
  ``columns``), so that ``numpy.savez("rotor.npz", m=m, g=g, k=k)``
  serves all three keys;
- ``.mtx``: ``matrix`` of ``coordinate`` or ``array`` format, field
  ``real``, ``double`` or ``integer``, symmetry ``general``,
  ``symmetric`` or ``skew-symmetric`` (a symmetric file lists the lower
  triangle only: an entry above the diagonal, or on it in a
  skew-symmetric file, is refused, naming it);
- must hold a finite, real, 2-D matrix of at most `MAX_COORDINATES` rows
  whose largest entry is 0 or of a magnitude between `MIN_MAGNITUDE` and
  `MAX_MAGNITUDE` (as every number of a design file).

Nothing is read before the headers are checked: `matrix_header` reads the
``.npy`` headers (shape, dtype, the sparse arrays' lengths, against each
other and against the member sizes the zip records) or the Matrix Market
banner and size line (against the bytes the file holds), and gives the
memory reading the matrix takes (`MatrixHeader.memory`: the arrays as
stored plus the float64 matrix made of them); `load_matrix` refuses a file
whose memory exceeds its `max_memory` (default `MAX_MATRIX_BYTES`, the
default of a design file's ``[limits] memory_mb``) before it reads the
data.

A matrix comes back dense (`numpy.ndarray`) if the file stores it dense,
and as a `scipy.sparse.csr_array` otherwise.
"""

import io
import math
import os
import re
import stat
import zipfile
import zlib
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO, cast

import numpy as np
import scipy.io
import scipy.sparse

from ..errors import ArgumentTypeError, DesignFileError
from ..limits import MAX_MEMORY, format_bytes
from ..types import Matrix, SparseMatrix
from .reader import MAX_FILE_BYTES, MAX_MAGNITUDE, MIN_MAGNITUDE, control_character, file_kind

__all__ = [
    "MATRIX_SUFFIXES",
    "MAX_COLUMNS",
    "MAX_COORDINATES",
    "MAX_MATRIX_BYTES",
    "MAX_MATRIX_FILE_BYTES",
    "MAX_NAMES_FILE_BYTES",
    "MatrixHeader",
    "load_matrix",
    "load_names",
    "matrix_header",
]

#: Largest matrix file [bytes] (2 GiB).
MAX_MATRIX_FILE_BYTES = 2 * 2**30

#: Default limit on the memory reading one matrix file may take [bytes]:
#: `workbench.limits.MAX_MEMORY` (500 MB), the default of a design file's
#: ``[limits] memory_mb``; checked from the headers, before any data is
#: read (a compressed ``.npz`` may be much smaller than what it holds).
MAX_MATRIX_BYTES = MAX_MEMORY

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

#: Fewest bytes a Matrix Market entry takes, with its separator: ``"1 1 1\n"``
#: (coordinate), ``"1\n"`` (array).
_MTX_ENTRY_BYTES = {"coordinate": 6, "array": 2}

#: Arrays of a `scipy.sparse.save_npz` file, by format (beside format, shape, data).
_SPARSE_ARRAYS = {"csr": ("indices", "indptr"), "csc": ("indices", "indptr"), "coo": ("row", "col")}

#: Bytes per entry of the float64 CSR matrix a sparse file becomes (value,
#: column index) and of its triplets while it is built (value, row, column).
_CSR_ENTRY_BYTES, _TRIPLET_BYTES = 12, 16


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


@dataclass(frozen=True)
class MatrixHeader:
    """What a matrix file holds, read from its headers only (`matrix_header`).

    Attributes
    ----------
    shape : tuple of int
        ``(rows, columns)``.
    sparse : bool
        True if the file stores the matrix sparse (it is read as a
        `scipy.sparse.csr_array`).
    dtype : str
        The entries' type as stored (``"int8"``, ``"float64"``; Matrix
        Market: ``"real"`` or ``"integer"``).
    entries : int
        Entries stored (``rows x columns`` for a dense file; the nonzero
        entries listed for a sparse one).
    memory : int
        Bytes reading the file takes: the arrays as stored plus the
        float64 matrix made of them (dense: ``8 rows columns``; sparse:
        its triplets and CSR arrays, each entry twice for a symmetric
        Matrix Market file).
    """

    shape: tuple[int, int]
    sparse: bool
    dtype: str
    entries: int
    memory: int

    def describe(self) -> str:
        """``"the 32768 x 32768 int8 matrix"``, for messages.

        Returns
        -------
        str
        """
        kind = "sparse " if self.sparse else ""
        return f"the {self.shape[0]} x {self.shape[1]} {kind}{self.dtype} matrix"


def _path_of(path: object) -> Path:
    if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)):
        raise ArgumentTypeError(
            f"path must be a str or os.PathLike naming a matrix file; got {type(path).__name__}"
        )
    return Path(path)


def matrix_header(
    path: str | os.PathLike[str],
    key: str = "",
    *,
    array: str | None = None,
    max_bytes: int = MAX_MATRIX_FILE_BYTES,
    max_rows: int = MAX_COORDINATES,
    max_columns: int = MAX_COORDINATES,
) -> MatrixHeader:
    """The shape, kind and reading cost of a matrix file, from its headers.

    Reads the ``.npy`` headers of an ``.npz`` (and a sparse file's small
    ``format`` and ``shape`` arrays) or the banner and size line of a
    ``.mtx``, never the entries: the checks `load_matrix` makes before it
    reads, without the memory limit, so that a model's files can be
    checked against each other and against one limit first.

    Parameters
    ----------
    path : str or os.PathLike
        The matrix file.
    key : str
        The design key the file is for (``"plant.k"``), named in errors.
    array : str, optional
        The array to take from a `numpy.savez` file holding several (by
        default the last part of `key`).
    max_bytes : int
        Limit on the file's size [bytes].
    max_rows, max_columns : int
        Limits on the matrix's shape.

    Returns
    -------
    MatrixHeader

    Raises
    ------
    DesignFileError
        As `load_matrix`, for anything its headers show.
    """
    path = _path_of(path)
    array = array if array is not None else key.rpartition(".")[2] or None
    with _open_regular(path, key, "matrix file", max_bytes, MATRIX_SUFFIXES) as handle:
        with _reading(path, key):
            header, _ = _inspect(handle, path, key, array, max_rows, max_columns)
    return header


def load_matrix(
    path: str | os.PathLike[str],
    key: str = "",
    *,
    array: str | None = None,
    max_bytes: int = MAX_MATRIX_FILE_BYTES,
    max_memory: int = MAX_MATRIX_BYTES,
    max_rows: int = MAX_COORDINATES,
    max_columns: int = MAX_COORDINATES,
    limit_name: str = "max_memory",
) -> Matrix:
    """Read one real 2-D matrix from a ``.npz`` or ``.mtx`` file.

    Its headers are checked first (`matrix_header`), and the memory
    reading it takes against `max_memory`, before any entry is read.

    Parameters
    ----------
    path : str or os.PathLike
        The matrix file.
    key : str
        The design key the file is for (``"plant.k"``), named in errors.
    array : str, optional
        The array to take from a `numpy.savez` file holding several (by
        default the last part of `key`: ``"k"`` for ``"plant.k"``).
    max_bytes : int
        Limit on the file's size [bytes].
    max_memory : int
        Limit on the memory reading it takes [bytes] (`MatrixHeader.memory`;
        default `MAX_MATRIX_BYTES`, 500 MB).
    max_rows, max_columns : int
        Limits on the matrix's shape.
    limit_name : str
        How to raise `max_memory`, for the message (``"[limits] memory_mb"``
        for a design file).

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
    path = _path_of(path)
    array = array if array is not None else key.rpartition(".")[2] or None
    with _open_regular(path, key, "matrix file", max_bytes, MATRIX_SUFFIXES) as handle:
        with _reading(path, key):
            header, read = _inspect(handle, path, key, array, max_rows, max_columns)
            if header.memory > max_memory:
                raise file_error(
                    key,
                    path,
                    f"{header.describe()} would take {format_bytes(header.memory)}; "
                    f"the limit is {format_bytes(max_memory)} ({limit_name})",
                )
            matrix = read()
    return _checked_matrix(matrix, path, key)


@contextmanager
def _reading(path: Path, key: str) -> Iterator[None]:
    """A reader's own exceptions as one `DesignFileError` naming the file."""
    try:
        yield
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


#: What `_inspect` gives: the header, and how to read the matrix it describes.
_Inspected = tuple[MatrixHeader, Callable[[], "np.ndarray[Any, Any] | SparseMatrix"]]


def _inspect(
    handle: BinaryIO, path: Path, key: str, array: str | None, max_rows: int, max_columns: int
) -> _Inspected:
    """The header of the file open at `handle`, its shape checked, and its reader."""
    if path.name.lower().endswith(".npz"):
        header, read = _inspect_npz(handle, path, key, array)
    else:
        header, read = _inspect_mtx(handle, path, key)
    rows, cols = header.shape
    if rows > max_rows or cols > max_columns:
        raise file_error(
            key, path, f"the matrix is {rows} x {cols}; the limit is {max_rows} x {max_columns}"
        )
    if rows == 0 or cols == 0:
        raise file_error(key, path, f"the matrix is empty (shape {header.shape})")
    return header, read


def _brief(error: BaseException) -> str:
    """A short, content-free description of a reader's exception."""
    text = str(error).splitlines()[0] if str(error) else ""
    return f"{type(error).__name__}: {text[:80]}" if text else type(error).__name__


def _checked_matrix(matrix: np.ndarray[Any, Any] | SparseMatrix, path: Path, key: str) -> Matrix:
    """`matrix` as a reader returned it, checked and made float64 (sparse: CSR).

    Its shape and dtype were checked from the headers; here the entries:
    finite, and the largest of them 0 or within `MIN_MAGNITUDE` ..
    `MAX_MAGNITUDE`.
    """
    if scipy.sparse.issparse(matrix):
        matrix = scipy.sparse.csr_array(matrix, dtype=float)
        matrix.sum_duplicates()
        values = matrix.data
    else:  # no copy of a float64 array already in C order
        matrix = np.asarray(matrix, dtype=float, order="C")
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
    largest = float(max(values.max(initial=0.0), -values.min(initial=0.0)))
    if largest > MAX_MAGNITUDE or 0.0 < largest < MIN_MAGNITUDE:
        raise file_error(
            key,
            path,
            f"its largest entry is {largest:.3g} in magnitude; expected 0 or a magnitude "
            f"between {MIN_MAGNITUDE:g} and {MAX_MAGNITUDE:g}, as every number of a design "
            "file (products and squares of the plant's matrices must stay within float64): "
            "change the units",
        )
    return matrix


# --- .npz -------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Member:
    """An ``.npy`` member of an archive, from its header."""

    info: zipfile.ZipInfo
    name: str
    shape: tuple[int, ...]
    dtype: np.dtype[Any]
    fortran_order: bool
    held: int  # bytes of data the zip records after the header

    @property
    def count(self) -> int:
        return math.prod(self.shape)

    @property
    def size(self) -> int:
        """Bytes of its data."""
        return self.count * self.dtype.itemsize


_KIND_NAMES = {
    "fiu": "real numbers",
    "iu": "integers",
    "SU": "a string",
    "b": "a boolean",
    "fiuc": "numbers",
}


def _npy_header(
    archive: zipfile.ZipFile, info: zipfile.ZipInfo, path: Path, key: str, kinds: str
) -> _Member:
    """One ``.npy`` member's header, checked: a plain dtype of `kinds`; and
    how much data the zip records after it (`_npy_array` refuses a truncated
    member before it allocates the array)."""
    name = info.filename.removesuffix(".npy")
    if info.file_size == 0:
        raise file_error(
            key, path, f"array {name!r} is an empty member (0 bytes), not a .npy array"
        )
    with archive.open(info) as handle:
        try:
            version = np.lib.format.read_magic(handle)
        except ValueError:
            raise file_error(
                key, path, f"array {name!r} is not a .npy array (no .npy magic string)"
            ) from None
        if version == (1, 0):
            shape, fortran_order, dtype = np.lib.format.read_array_header_1_0(handle)
        elif version == (2, 0):
            shape, fortran_order, dtype = np.lib.format.read_array_header_2_0(handle)
        else:
            raise file_error(
                key, path, f"array {name!r}: unsupported .npy format version {version}"
            )
        offset = handle.tell()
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
    return _Member(info, name, tuple(shape), dtype, bool(fortran_order), info.file_size - offset)


def _npy_array(
    archive: zipfile.ZipFile, member: _Member, path: Path, key: str
) -> np.ndarray[Any, Any]:
    """The array of `member`, unless the zip records less data than its
    header declares (refused before the array is allocated)."""
    if member.held < member.size:
        raise file_error(
            key,
            path,
            f"cannot read the matrix file: corrupt (array {member.name!r} is truncated: its "
            f"header declares shape {member.shape} of {member.dtype}, {member.size:,} bytes of "
            f"data; the member holds {member.held:,})",
        )
    with archive.open(member.info) as handle:
        return np.lib.format.read_array(handle, allow_pickle=False)


def _inspect_npz(handle: BinaryIO, path: Path, key: str, array: str | None) -> _Inspected:
    try:
        archive = zipfile.ZipFile(handle)
    except zipfile.BadZipFile:
        raise file_error(key, path, "not a NumPy .npz file (not a zip archive)") from None
    members: dict[str, zipfile.ZipInfo] = {}
    for info in archive.infolist():
        if info.is_dir() or not info.filename.endswith(".npy"):
            raise file_error(
                key,
                path,
                f"not a NumPy .npz file: it holds {info.filename[:80]!r}, not a .npy array",
            )
        members[info.filename.removesuffix(".npy")] = info
    if not members:
        raise file_error(key, path, "the .npz file holds no arrays")
    if {"format", "shape", "data"} <= set(members):
        return _inspect_sparse_npz(archive, members, path, key)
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
            f"got {len(members)} arrays: {names[:200]}",
        )
    member = _npy_header(archive, info, path, key, "fiu")
    if len(member.shape) != 2:
        raise file_error(
            key, path, f"array {member.name!r}: expected a 2-D matrix; got shape {member.shape}"
        )
    # the float64 C-ordered matrix, unless the array is one already
    as_is = member.dtype == np.dtype(np.float64) and not member.fortran_order
    memory = member.size + (0 if as_is else 8 * member.count)
    rows, cols = member.shape
    header = MatrixHeader((rows, cols), False, str(member.dtype), member.count, memory)
    return header, lambda: _npy_array(archive, member, path, key)


def _inspect_sparse_npz(
    archive: zipfile.ZipFile, members: dict[str, zipfile.ZipInfo], path: Path, key: str
) -> _Inspected:
    """A `scipy.sparse.save_npz` file (csr, csc, coo): its shape, and the
    lengths of its arrays against it and against each other, from the headers."""
    format_member = _npy_header(archive, members["format"], path, key, "SU")
    if format_member.size > 64:
        raise file_error(key, path, "a sparse .npz file whose 'format' is not a short string")
    text = _npy_array(archive, format_member, path, key)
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
    shape_member = _npy_header(archive, members["shape"], path, key, "iu")
    if shape_member.size > 1024:
        raise file_error(key, path, "a sparse .npz file whose 'shape' is not two integers")
    shape = tuple(int(v) for v in _npy_array(archive, shape_member, path, key).ravel())
    if len(shape) != 2 or min(shape) < 0:
        raise file_error(key, path, f"expected a 2-D sparse matrix; got shape {shape}")
    rows, cols = shape
    headers = {
        name: _npy_header(archive, members[name], path, key, "fiu" if name == "data" else "iu")
        for name in ("data", *parts)
    }
    data = headers["data"]
    if len(data.shape) != 1:
        raise file_error(key, path, f"array 'data': expected 1-D; got shape {data.shape}")
    nnz = data.count
    expected = {
        "row": (nnz,),
        "col": (nnz,),
        "coords": (2, nnz),
        "indices": (nnz,),
        "indptr": ((rows if fmt == "csr" else cols) + 1,),
    }
    for name in parts:
        if headers[name].shape != expected[name]:
            got = headers[name].shape
            raise file_error(
                key,
                path,
                f"array {name!r} has {got[0] if len(got) == 1 else got} entries; a {rows} x "
                f"{cols} {fmt} matrix of {nnz} stored entries needs "
                f"{expected[name][0] if len(expected[name]) == 1 else expected[name]}",
            )
    stored = sum(member.size for member in headers.values())
    memory = stored + nnz * (_TRIPLET_BYTES + _CSR_ENTRY_BYTES) + 8 * (rows + 1)
    header = MatrixHeader((rows, cols), True, str(data.dtype), nnz, memory)

    def read() -> SparseMatrix:
        arrays = {name: _npy_array(archive, headers[name], path, key) for name in headers}
        values = arrays["data"]
        if fmt in ("csr", "csc"):
            kind = scipy.sparse.csr_array if fmt == "csr" else scipy.sparse.csc_array
            matrix = kind((values, arrays["indices"], arrays["indptr"]), shape=shape)
            matrix.check_format(full_check=True)
        else:
            if "row" in arrays:
                row, col = arrays["row"], arrays["col"]
            else:
                row, col = arrays["coords"]
            matrix = scipy.sparse.coo_array((values, (row, col)), shape=shape)
        return scipy.sparse.csr_array(matrix)

    return header, read


# --- .mtx -------------------------------------------------------------------------------


class _Rebannered(io.RawIOBase):
    """A Matrix Market file read with another banner (first line): its
    entries as they are stored, whatever symmetry the file declares."""

    def __init__(self, banner: bytes, rest: BinaryIO) -> None:
        super().__init__()
        self._banner, self._rest = banner, rest

    def readable(self) -> bool:
        return True

    def readinto(self, buffer: Any) -> int:
        view = memoryview(buffer).cast("B")
        if self._banner:
            count = min(len(view), len(self._banner))
            view[:count] = self._banner[:count]
            self._banner = self._banner[count:]
            return count
        data = self._rest.read(len(view))
        view[: len(data)] = data
        return len(data)


def _inspect_mtx(handle: BinaryIO, path: Path, key: str) -> _Inspected:
    """A Matrix Market file: banner, size line and the bytes left for its
    entries checked; its reader (entries as stored, then symmetry applied)."""
    banner = handle.readline(1024).decode("ascii", "replace").split()
    if len(banner) != 5 or banner[0] != "%%MatrixMarket" or banner[1].lower() != "matrix":
        raise file_error(
            key,
            path,
            "not a Matrix Market file: expected the first line '%%MatrixMarket matrix "
            "<coordinate|array> <real|integer> <general|symmetric|skew-symmetric>'",
        )
    after_banner = handle.tell()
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
    if symmetry != "general" and rows != cols:
        raise file_error(
            key, path, f"a {symmetry} Matrix Market file of {rows} x {cols}: not square"
        )
    if layout == "coordinate":
        entries = sizes[2]
        mirrored = entries if symmetry == "general" else 2 * entries
        # the entries as stored, their mirror images, the CSR matrix
        memory = (
            entries * _TRIPLET_BYTES
            + (0 if symmetry == "general" else mirrored * _TRIPLET_BYTES)
            + mirrored * _CSR_ENTRY_BYTES
            + 8 * (rows + 1)
        )
    else:
        triangle = {"general": rows * cols, "symmetric": rows * (rows + 1) // 2}
        entries = triangle.get(symmetry, rows * (rows - 1) // 2)
        memory = 8 * rows * cols * (2 if kind == "integer" else 1)
    after_sizes = handle.tell()
    header = MatrixHeader((rows, cols), layout == "coordinate", kind, entries, memory)

    def read() -> np.ndarray[Any, Any] | SparseMatrix:
        # before the reader allocates what the size line declares
        held = os.fstat(handle.fileno()).st_size - after_sizes
        if entries and held < entries * _MTX_ENTRY_BYTES[layout] - 1:
            raise file_error(
                key,
                path,
                "cannot read the matrix file: corrupt (truncated: the size line declares "
                f"{entries} entries, but only {held:,} bytes follow it, at least "
                f"{_MTX_ENTRY_BYTES[layout]} an entry)",
            )
        if layout == "array":
            handle.seek(0)
            return scipy.io.mmread(handle)
        handle.seek(after_banner)
        general = f"%%MatrixMarket matrix coordinate {kind} general\n".encode("ascii")
        stored = scipy.io.mmread(io.BufferedReader(_Rebannered(general, handle)))
        if symmetry == "general":
            return scipy.sparse.csr_array(stored)
        return _mirrored(stored, symmetry, path, key)

    return header, read


def _mirrored(stored: Any, symmetry: str, path: Path, key: str) -> SparseMatrix:
    """The full matrix of a (skew-)symmetric file's stored triangle, once the
    file is checked to list only entries below the diagonal (and on it, if
    symmetric): an entry above would be counted twice."""
    row, col, data = stored.row, stored.col, stored.data
    wrong = (
        np.flatnonzero(row <= col) if symmetry == "skew-symmetric" else np.flatnonzero(row < col)
    )
    if wrong.size:
        first = int(wrong[0])
        i, j = int(row[first]) + 1, int(col[first]) + 1
        where = "on the diagonal" if i == j else "above the diagonal"
        lists = (
            "the entries below the diagonal only (its diagonal is zero)"
            if symmetry == "skew-symmetric"
            else "the lower triangle only, each off-diagonal entry once"
        )
        raise file_error(
            key,
            path,
            f"entry ({i}, {j}) (1-based, entry {first + 1} of the file) is {where}: a "
            f"{symmetry} Matrix Market file lists {lists}; write the lower triangle "
            f"(scipy.io.mmwrite(file, matrix, symmetry={symmetry!r})) or declare it general",
        )
    off = row != col
    sign = -1.0 if symmetry == "skew-symmetric" else 1.0
    matrix = scipy.sparse.coo_array(
        (
            np.concatenate([data, sign * data[off]]),
            (np.concatenate([row, col[off]]), np.concatenate([col, row[off]])),
        ),
        shape=stored.shape,
    )
    return scipy.sparse.csr_array(matrix)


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
