"""Hostile model files (``model = "files"``, issue 29): what each must give.

`cases()` lists the cases: matrix files whose headers claim sizes far beyond
the memory limit (a compressed ``.npz`` of a few MB holding an 8 GiB
array, sparse members declaring a 10^9 x 10^9 shape, Matrix Market size
lines claiming huge matrices or entry counts), members of other dtypes,
truncated, empty or foreign members, shapes that disagree between the
files, plants scaled beyond what float64 products hold, and a symmetric
Matrix Market file that lists both triangles. Each builds its files in a
folder and returns the command (arguments after ``workbench``); `key` is
what the one-line refusal (exit 2) must match.

The big files are built cheaply: an ``.npy`` header claiming the shape
followed by few (or no) bytes of data, or by compressed zeros, so that
only a reader that allocates what the header claims pays for it.
`bounded` cases are run under `fuzzing.run_bounded` (an address-space and
a CPU limit); the others in the test process.

``python tests/fuzz_model_files.py`` runs every case under
`fuzzing.run_bounded` and prints a Markdown table (status, first and last
stderr line, CPU seconds, peak MB): with ``PYTHONPATH`` set to another
checkout it measures that one.
"""

import atexit
import hashlib
import io
import os
import shutil
import sys
import tempfile
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse

#: Write the data a `Claimed` header claims, whatever its `data` (to measure
#: what an older reader does with real files: ``FUZZ_MODEL_FILES_FULL=1``).
_FULL = bool(os.environ.get("FUZZ_MODEL_FILES_FULL"))

#: Bytes of zeros written at a time.
_CHUNK = 1 << 22

#: The 2-DOF rotor of designs/rotor.toml: frequencies 9.008 and 13.596 rad/s.
ROTOR_M = np.eye(2)
ROTOR_G = np.array([[0.0, 4.0], [-4.0, 0.0]])
ROTOR_K = np.diag([100.0, 150.0])


# --- building files ---------------------------------------------------------------------


def npy_header(shape, dtype, fortran_order=False):
    """The ``.npy`` header (magic, version 1.0) of an array of `shape` and `dtype`."""
    buffer = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buffer,
        {
            "descr": np.lib.format.dtype_to_descr(np.dtype(dtype)),
            "fortran_order": fortran_order,
            "shape": tuple(int(v) for v in shape),
        },
    )
    return buffer.getvalue()


@dataclass(frozen=True)
class Claimed:
    """An ``.npy`` member written from its header: `shape` and `dtype` as
    claimed, followed by `data` bytes of zeros (None: as many as the header
    claims, compressed in the archive)."""

    shape: tuple
    dtype: str
    data: int | None = 0
    fortran_order: bool = False

    def size(self):
        return int(np.prod(self.shape, dtype=object)) * np.dtype(self.dtype).itemsize


def write_npz(path, members, compress=True):
    """An ``.npz`` at `path`: ``{name: ndarray | Claimed | bytes}``, each member
    ``name + ".npy"`` (bytes: written as they are, under `name` itself)."""
    method = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
    with zipfile.ZipFile(path, "w", compression=method, compresslevel=1) as archive:
        for name, value in members.items():
            if isinstance(value, bytes):
                archive.writestr(name, value)
                continue
            with archive.open(f"{name}.npy", "w", force_zip64=True) as member:
                if isinstance(value, Claimed):
                    member.write(npy_header(value.shape, value.dtype, value.fortran_order))
                    left = (
                        value.size()
                        if value.data is None or (_FULL and not value.data)
                        else value.data
                    )
                    zeros = bytes(min(left, _CHUNK))
                    while left > 0:
                        member.write(zeros[: min(left, _CHUNK)])
                        left -= _CHUNK
                else:  # an object array is pickled: the reader must refuse it unread
                    value = np.asanyarray(value)
                    np.lib.format.write_array(member, value, allow_pickle=value.dtype.hasobject)
    return Path(path)


def sparse_members(fmt, shape, nnz, data="float64", index="int32", data_bytes=0, arrays=None):
    """The members of a `scipy.sparse.save_npz` file, the big ones `Claimed`:
    ``nnz`` entries of dtype `data`, indices of dtype `index` (`data_bytes`
    bytes of zeros each; None: all); `arrays` replaces members by name."""
    rows, cols = shape

    def claimed(length, dtype):
        return Claimed((length,), dtype, data_bytes)

    members = {"format": np.array(fmt), "shape": np.array(shape, dtype=np.int64)}
    members["data"] = claimed(nnz, data)
    if fmt == "coo":
        members["row"], members["col"] = claimed(nnz, index), claimed(nnz, index)
    else:
        members["indices"] = claimed(nnz, index)
        members["indptr"] = claimed((rows if fmt == "csr" else cols) + 1, index)
    members.update(arrays or {})
    return members


def write_design(folder, plant, memory_mb=None, name="design.toml"):
    """A design file: ``[plant]`` of the lines `plant` (a dict of TOML values
    as text) and, with `memory_mb`, ``[limits]``."""
    lines = ['name = "hostile"', "", "[plant]"]
    lines += [f"{key} = {value}" for key, value in plant.items()]
    if memory_mb is not None:
        lines += ["", "[limits]", f"memory_mb = {memory_mb}"]
    path = Path(folder, name)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def files_design(folder, m="m.npz", k="k.npz", g="g.npz", memory_mb=None, **files):
    """A ``files`` design reading `m`, `k`, `g` (None: no g) from `folder`, with
    the rotor's matrices written to those of the names that do not exist yet
    (`files`: more files, ``{name: members}``, written first)."""
    folder = Path(folder)
    for name, members in files.items():
        write_npz(folder / name.replace("__", "."), members)
    for name, matrix in ((m, ROTOR_M), (k, ROTOR_K), (g, ROTOR_G)):
        if name is not None and not (folder / name).exists():
            np.savez(folder / name, matrix)
    plant = {"model": '"files"', "m": f'"{m}"', "k": f'"{k}"'}
    if g is not None:
        plant["g"] = f'"{g}"'
    return write_design(folder, plant, memory_mb)


def matrices_design(folder, m=ROTOR_M, g=ROTOR_G, k=ROTOR_K):
    """A ``matrices`` design of `m`, `g`, `k` written in the file."""

    def toml(matrix):
        return (
            "["
            + ", ".join("[" + ", ".join(repr(float(v)) for v in row) + "]" for row in matrix)
            + "]"
        )

    plant = {"model": '"matrices"', "m": toml(m), "g": toml(g), "k": toml(k)}
    return write_design(folder, plant)


def write_mtx(path, text):
    Path(path).write_text(text, encoding="ascii")
    return Path(path)


# --- the cases --------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """One hostile model file and what must come of it.

    Attributes
    ----------
    name : str
    group : str
        ``"memory"``, ``"dtype"``, ``"member"``, ``"shape"``, ``"scale"``,
        ``"symmetry"``.
    build : callable
        ``build(folder)`` writes the files and returns the arguments after
        ``workbench`` (paths absolute).
    key : str
        Regex the one-line refusal must match (the key, the file, what).
    bounded : bool
        Run under `fuzzing.run_bounded` (memory or time matter); else in
        the test process.
    """

    name: str
    group: str
    build: Callable
    key: str
    bounded: bool = False


def _modes(design):
    return ["modes", str(design)]


#: The refusal of a matrix file whose largest entry is out of range.
_SCALE = (
    r"plant\.{key}: \S*{file}: its largest entry is {value} in magnitude; expected 0 or a "
    r"magnitude between 1e-30 and 1e\+30"
)


def _limit(key, file):
    return rf"plant\.{key}: \S*{file}: .*the limit is [0-9.]+ [kMG]B \(\[limits\] memory_mb\)"


#: Files built once per process (`_built`): {name: path}.
_BUILT = {}


def _built(name, members, target):
    """`target` a copy of the ``.npz`` of `members`, built once per process."""
    if name not in _BUILT:
        folder = tempfile.mkdtemp(prefix="fuzz_model_files_")
        atexit.register(shutil.rmtree, folder, ignore_errors=True)
        _BUILT[name] = write_npz(Path(folder, name), members)
    shutil.copyfile(_BUILT[name], target)
    return Path(target)


def _int8_32768(folder):
    # 1 GiB of int8 zeros, 4.6 MB compressed: 8 GiB as float64
    _built("int8_32768.npz", {"m": Claimed((32768, 32768), "int8", None)}, Path(folder, "m.npz"))
    return _modes(files_design(folder))


def _int8_32768_study(folder):
    _int8_32768(folder)  # m.npz, the big one
    files_design(folder, m="small_m.npz")  # the base design reads the rotor's m
    study = Path(folder, "study.toml")
    study.write_text(
        'name = "hostile_study"\ndesign = "design.toml"\n\n'
        '[parameters."plant.m"]\ndistribution = "list"\nvalues = ["small_m.npz", "m.npz"]\n\n'
        "[compute]\nmodes = true\n",
        encoding="utf-8",
    )
    return ["study", str(study), "--workers", "0", "--store", str(Path(folder, "out.sqlite"))]


def _float16_32768(folder):
    # 2 GiB as stored, 8 GiB as float64: the header is all it takes
    return _modes(files_design(folder, m__npz={"m": Claimed((32768, 32768), "float16")}))


def _int64_10000(folder):
    return _modes(files_design(folder, k__npz={"k": Claimed((10000, 10000), "int64")}))


def _float64_16000_g_shape(folder, memory_mb=None):
    big = Claimed((16000, 16000), "float64")
    return _modes(
        files_design(
            folder,
            memory_mb=memory_mb,
            m__npz={"m": big},
            k__npz={"k": big},
            g__npz={"g": Claimed((15999, 15999), "float64")},
        )
    )


def _coo_1e9(folder):
    members = sparse_members("coo", (10**9, 10**9), 3, data_bytes=None)
    return _modes(files_design(folder, k__npz=members))


def _csc_1e9(folder):
    # indptr's header claims the 10^9 + 1 entries such a matrix needs (4 GB), without them
    members = sparse_members(
        "csc", (10**9, 10**9), 3, data_bytes=None, arrays={"indptr": Claimed((10**9 + 1,), "int32")}
    )
    return _modes(files_design(folder, m__npz=members))


def _coo_int8_densifies(folder):
    # 1.5e8 int8 entries: 1.35 GB as stored (within the old 2 GiB per file), 2.4 GB as CSR
    members = sparse_members("coo", (2000, 2000), 150_000_000, data="int8", index="int32")
    return _modes(files_design(folder, k__npz=members))


def _csr_indptr_mismatch(folder):
    members = sparse_members(
        "csr",
        (1000, 1000),
        3,
        data_bytes=None,
        arrays={"indptr": Claimed((5,), "int32", None)},
    )
    return _modes(files_design(folder, k__npz=members))


def _mtx(folder, text, key="k", memory_mb=None):
    write_mtx(Path(folder, f"{key}.mtx"), text)
    names = {"m": "m.npz", "k": "k.npz", "g": "g.npz", key: f"{key}.mtx"}
    return _modes(files_design(folder, memory_mb=memory_mb, **names))


def _mtx_array_huge(folder):
    return _mtx(folder, "%%MatrixMarket matrix array real general\n20000 20000\n1.0\n")


def _mtx_nnz_huge(folder):
    return _mtx(
        folder, "%%MatrixMarket matrix coordinate real general\n1000 1000 80000000\n1 1 1\n"
    )


def _mtx_nnz_short_file(folder):
    # within a raised limit, but the file cannot hold the entries it declares
    text = "%%MatrixMarket matrix coordinate real symmetric\n1000 1000 60000000\n1 1 1\n"
    write_mtx(Path(folder, "m.mtx"), text)
    scipy.sparse.save_npz(Path(folder, "k.npz"), 100.0 * scipy.sparse.eye_array(1000, format="csr"))
    return _modes(files_design(folder, m="m.mtx", g=None, memory_mb=100000))


def _mtx_rows_huge(folder):
    text = "%%MatrixMarket matrix coordinate real general\n1000000000000 1000000000000 1\n1 1 1\n"
    return _mtx(folder, text)


def _dense(folder, members, key="k"):
    return _modes(files_design(folder, **{f"{key}__npz": members}))


def _scaled(folder, m=1.0, g=1.0, k=1.0):
    np.savez(folder / "m.npz", ROTOR_M * m)
    np.savez(folder / "g.npz", ROTOR_G * g)
    np.savez(folder / "k.npz", ROTOR_K * k)
    return _modes(files_design(folder))


def _symmetric_both_triangles(folder):
    text = (
        "%%MatrixMarket matrix coordinate real symmetric\n2 2 4\n"
        "1 1 100\n2 1 0.3\n1 2 0.3\n2 2 150\n"
    )
    return _mtx(folder, text)


def _skew_diagonal(folder):
    text = "%%MatrixMarket matrix coordinate real skew-symmetric\n2 2 2\n1 1 1.0\n2 1 -4\n"
    return _mtx(folder, text, key="g")


def _skew_upper(folder):
    text = "%%MatrixMarket matrix coordinate real skew-symmetric\n2 2 1\n1 2 4\n"
    return _mtx(folder, text, key="g")


def cases():
    """Every hostile model-file case.

    Returns
    -------
    list of Case
    """
    header = npy_header((2, 2), "float64")
    dtypes = [
        ("bool", np.eye(2, dtype=bool), r"expected real numbers; got dtype bool"),
        ("complex", np.eye(2) + 0j, r"got complex numbers"),
        ("object", np.array([[1.0, None], [None, 1.0]], dtype=object), r"Python objects"),
        ("datetime", np.zeros((2, 2), dtype="datetime64[s]"), r"got dtype datetime64"),
        ("structured", np.zeros((2, 2), dtype=[("a", "f8")]), r"Python objects|dtype"),
        ("string", np.array([["1", "0"], ["0", "1"]]), r"got dtype <U1"),
    ]
    result = [
        Case(
            "int8 32768^2 .npz (8 GiB as float64)",
            "memory",
            _int8_32768,
            _limit("m", "m.npz"),
            True,
        ),
        Case(
            "int8 32768^2 through a study parameter",
            "memory",
            _int8_32768_study,
            r'parameters\."plant\.m".*plant\.m: \S*m\.npz: .*\[limits\] memory_mb',
            True,
        ),
        Case("float16 32768^2 header", "memory", _float16_32768, _limit("m", "m.npz"), True),
        Case("int64 10000^2 header", "memory", _int64_10000, _limit("k", "k.npz"), True),
        Case(
            "float64 16000^2 m and k, g 15999^2, memory_mb raised",
            "shape",
            lambda folder: _float64_16000_g_shape(folder, memory_mb=100000),
            r"plant\.g: \S*g\.npz: expected a square matrix of the size of m \(16000 x 16000\); "
            r"got 15999 x 15999",
            True,
        ),
        Case(
            "float64 16000^2 m and k",
            "memory",
            _float64_16000_g_shape,
            _limit("m", "m.npz"),
            True,
        ),
        Case(
            "sparse coo 10^9 x 10^9",
            "memory",
            _coo_1e9,
            r"plant\.k: \S*k\.npz: the matrix is 1000000000 x 1000000000; the limit is "
            r"1000000 x 1000000",
            True,
        ),
        Case(
            "sparse csc 10^9 x 10^9",
            "memory",
            _csc_1e9,
            r"plant\.m: \S*m\.npz: the matrix is 1000000000 x 1000000000; the limit is",
            True,
        ),
        Case(
            "sparse int8 coo, 1.5e8 entries",
            "memory",
            _coo_int8_densifies,
            _limit("k", "k.npz"),
            True,
        ),
        Case(
            "sparse csr, indptr of another length",
            "member",
            _csr_indptr_mismatch,
            r"plant\.k: \S*k\.npz: .*'indptr'.* 5 entries; .*1001",
        ),
        Case(".mtx array 20000 x 20000", "memory", _mtx_array_huge, _limit("k", "k.mtx"), True),
        Case(".mtx 8e7 entries declared", "memory", _mtx_nnz_huge, _limit("k", "k.mtx"), True),
        Case(
            ".mtx 6e7 entries declared in a short file, memory_mb raised",
            "memory",
            _mtx_nnz_short_file,
            r"plant\.m: \S*m\.mtx: cannot read the matrix file: corrupt \(truncated: the size line "
            r"declares 60000000 entries, but only 6 bytes follow it",
            True,
        ),
        Case(
            ".mtx 10^12 rows",
            "memory",
            _mtx_rows_huge,
            r"plant\.k: \S*k\.mtx: the matrix is 1000000000000 x 1000000000000; the limit",
        ),
    ]
    for name, array, key in dtypes:
        result.append(
            Case(
                f"dtype {name}",
                "dtype",
                lambda f, a=array: _dense(f, {"k": a}),
                rf"plant\.k: \S*k\.npz: .*{key}",
            )
        )
    result += [
        Case(
            "sparse data bool",
            "dtype",
            lambda f: _dense(f, sparse_members("csr", (2, 2), 2, data="bool", data_bytes=None)),
            r"plant\.k: \S*k\.npz: .*'data'.*bool",
        ),
        Case(
            "sparse indices float",
            "dtype",
            lambda f: _dense(f, sparse_members("coo", (2, 2), 2, index="float64", data_bytes=None)),
            r"plant\.k: \S*k\.npz: .*'row'.*expected integers",
        ),
        Case(
            "truncated member",
            "member",
            lambda f: _dense(f, {"k": Claimed((2, 2), "float64", 10)}),
            r"plant\.k: \S*k\.npz: .*'k'.*truncated",
        ),
        Case(
            "zero-length member",
            "member",
            lambda f: _dense(f, {"k.npy": b""}),
            r"plant\.k: \S*k\.npz: array 'k' is an empty member \(0 bytes\)",
        ),
        Case(
            "header only",
            "member",
            lambda f: _dense(f, {"k.npy": header}),
            r"plant\.k: \S*k\.npz: .*'k'.*truncated",
        ),
        Case(
            "member not .npy",
            "member",
            lambda f: _dense(f, {"k.txt": b"1 0\n0 1\n"}),
            r"plant\.k: \S*k\.npz: not a NumPy \.npz file: it holds 'k\.txt'",
        ),
        Case(
            "member .npy that is not",
            "member",
            lambda f: _dense(f, {"k.npy": b"PK\x03\x04 not an array"}),
            r"plant\.k: \S*k\.npz: array 'k' is not a \.npy array",
        ),
        Case(
            "zero-length .npz",
            "member",
            lambda f: (Path(f, "k.npz").write_bytes(b""), _modes(files_design(f)))[1],
            r"plant\.k: \S*k\.npz: not a NumPy \.npz file",
        ),
        Case(
            "k and m of different sizes",
            "shape",
            lambda f: _dense(f, {"k": np.eye(3) * 100}),
            r"plant\.k: \S*k\.npz: expected a square matrix of the size of m \(2 x 2\); got 3 x 3",
        ),
        Case(
            "m scaled by 1e-300 (files)",
            "scale",
            lambda f: _scaled(f, m=1e-300),
            _SCALE.format(key="m", file="m.npz", value="1e-300"),
        ),
        Case(
            "k scaled by 1e300 (files)",
            "scale",
            lambda f: _scaled(f, k=1e300),
            _SCALE.format(key="k", file="k.npz", value=r"1\.5e\+302"),
        ),
        Case(
            "g scaled by 1e100 (files)",
            "scale",
            lambda f: _scaled(f, g=1e100),
            _SCALE.format(key="g", file="g.npz", value=r"4e\+100"),
        ),
        Case(
            "m scaled by 1e-300 (matrices)",
            "scale",
            lambda f: _modes(matrices_design(f, m=ROTOR_M * 1e-300)),
            r"design\.toml: plant\.m\[0\]\[0\]: expected 0 or a magnitude between 1e-30 and "
            r"1e\+30; got 1e-300",
        ),
        Case(
            "k scaled by 1e300 (matrices)",
            "scale",
            lambda f: _modes(matrices_design(f, k=ROTOR_K * 1e300)),
            r"design\.toml: plant\.k\[0\]\[0\]: expected 0 or a magnitude between 1e-30 and "
            r"1e\+30; got 1e\+302",
        ),
        Case(
            "symmetric .mtx listing both triangles",
            "symmetry",
            _symmetric_both_triangles,
            r"plant\.k: \S*k\.mtx: entry \(1, 2\) .*above the diagonal",
        ),
        Case(
            "skew-symmetric .mtx with a diagonal entry",
            "symmetry",
            _skew_diagonal,
            r"plant\.g: \S*g\.mtx: entry \(1, 1\) .*on the diagonal",
        ),
        Case(
            "symmetric .mtx array listing both triangles",
            "symmetry",
            lambda f: _mtx(
                f, "%%MatrixMarket matrix array real symmetric\n2 2\n100\n0.3\n0.3\n150\n"
            ),
            r"plant\.k: \S*k\.mtx: cannot read the matrix file: corrupt \(ValueError: Line 6: Too "
            r"many values",
        ),
        Case(
            "hermitian .mtx",
            "symmetry",
            lambda f: _mtx(f, "%%MatrixMarket matrix coordinate real hermitian\n2 2 1\n1 1 1\n"),
            r"plant\.k: \S*k\.mtx: Matrix Market symmetry 'hermitian'",
        ),
        Case(
            "skew-symmetric .mtx with an entry above the diagonal",
            "symmetry",
            _skew_upper,
            r"plant\.g: \S*g\.mtx: entry \(1, 2\) .*above the diagonal",
        ),
    ]
    return result


def folder_state(folder):
    """``{relative path: sha256}`` of every file under `folder` (to compare before and after)."""
    folder = Path(folder)
    return {
        str(path.relative_to(folder)): hashlib.sha256(path.read_bytes()).hexdigest()
        for path in sorted(folder.rglob("*"))
        if path.is_file()
    }


def main():
    """Run every case under `fuzzing.run_bounded`; print the Markdown table."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import fuzzing  # noqa: PLC0415

    print("| case | status | stderr (first / last line) | CPU s | peak MB |")
    print("|---|---|---|---|---|")
    selected = sys.argv[1:]
    for case in cases():
        if selected and not any(word in case.name for word in selected):
            continue
        with tempfile.TemporaryDirectory() as folder:
            argv = case.build(Path(folder))
            outcome = fuzzing.run_bounded(argv, folder, env=dict(os.environ))
        lines = [line.replace(folder, "DIR") for line in outcome.lines] or [""]
        first, last = lines[0][:150], lines[-1][:150]
        shown = first if len(lines) == 1 else f"{first} ... {last}"
        shown = shown.replace("|", "\\|")
        print(
            f"| {case.name} | {outcome.status} | {shown} | {outcome.cpu_seconds:.1f} | "
            f"{outcome.max_rss / 2**20:.0f} |"
        )


if __name__ == "__main__":
    main()
