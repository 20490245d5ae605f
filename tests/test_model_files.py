"""Plants from matrix files (``model = "files"``), the FE rotor generator and
designs/make_large_rotor.py."""

import doctest
import json
import os
import runpy
import zipfile
from pathlib import Path

import numpy as np
import pytest
import scipy.io
import scipy.linalg
import scipy.sparse

from workbench import design_lqr, load_design
from workbench.errors import (
    DesignFileError,
    NotPositiveDefiniteError,
    NotSymmetricError,
    SingularStiffnessError,
)
from workbench.plant import fe_rotor as fe_module
from workbench.plant.fe_rotor import Bearing, Disk, fe_rotor
from workbench.plant.model_files import FilesModel, load_matrix, load_names

SCRIPT = Path(__file__).resolve().parents[1] / "designs" / "make_large_rotor.py"

# steel shaft of the generator's defaults
LENGTH, DIAMETER, RHO, E, NU = 1.5, 0.05, 7850.0, 2.1e11, 0.3
AREA, INERTIA = np.pi * DIAMETER**2 / 4, np.pi * DIAMETER**4 / 64


def spd(n=4, seed=0):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((n, n))
    return a @ a.T + n * np.eye(n)


def skew(n=4, seed=1):
    a = np.random.default_rng(seed).standard_normal((n, n))
    return a - a.T


@pytest.fixture
def small(tmp_path):
    """A 4-coordinate plant's matrices in files beside a design file's folder."""
    m, g, k = np.diag([1.0, 2.0, 3.0, 4.0]), skew(), spd()
    np.savez(tmp_path / "m.npz", m)
    scipy.sparse.save_npz(tmp_path / "g.npz", scipy.sparse.csr_array(g))
    scipy.io.mmwrite(tmp_path / "k.mtx", scipy.sparse.coo_array(k), symmetry="symmetric")
    np.savez(tmp_path / "b.npz", columns=np.eye(4)[:, :3])
    return tmp_path, m, g, k


def write_design(folder, plant, extra="", name="design.toml"):
    text = f'name = "files"\n\n[plant]\nmodel = "files"\n{plant}\n{extra}'
    path = Path(folder, name)
    path.write_text(text, encoding="utf-8")
    return path


# --- reading one matrix -----------------------------------------------------------------


def dense(matrix):
    return matrix.toarray() if scipy.sparse.issparse(matrix) else np.asarray(matrix)


@pytest.mark.parametrize("kind", ["savez", "savez_named", "csr", "csc", "coo", "mtx_sym", "mtx"])
def test_round_trips(tmp_path, kind):
    k = spd(6)
    path = tmp_path / ("k.mtx" if kind.startswith("mtx") else "k.npz")
    if kind == "savez":
        np.savez_compressed(path, k)
    elif kind == "savez_named":
        np.savez(path, m=np.eye(6), k=k, g=np.zeros((6, 6)))
    elif kind in ("csr", "csc", "coo"):
        scipy.sparse.save_npz(path, scipy.sparse.csr_array(k).asformat(kind))
    elif kind == "mtx_sym":
        scipy.io.mmwrite(path, scipy.sparse.coo_array(k), symmetry="symmetric", precision=17)
    else:
        scipy.io.mmwrite(path, k, precision=17)  # array (dense) format
    matrix = load_matrix(path, "plant.k")
    assert scipy.sparse.issparse(matrix) == (kind in ("csr", "csc", "coo", "mtx_sym"))
    if scipy.sparse.issparse(matrix):
        assert matrix.format == "csr"
    assert dense(matrix).dtype == float
    np.testing.assert_array_equal(dense(matrix), k)


def test_integer_entries_become_floats(tmp_path):
    np.savez(tmp_path / "a.npz", np.array([[2, 1], [1, 2]]))
    scipy.io.mmwrite(tmp_path / "a.mtx", scipy.sparse.coo_array(np.array([[2, 1], [1, 2]])))
    for name in ("a.npz", "a.mtx"):
        matrix = dense(load_matrix(tmp_path / name))
        assert matrix.dtype == float and matrix[0, 0] == 2.0


def refusal(path, key="plant.k", **options):
    with pytest.raises(DesignFileError) as caught:
        load_matrix(path, key, **options)
    message = str(caught.value)
    assert message.startswith(f"{key}: {path}: "), message
    return message


def test_missing_file(tmp_path):
    assert "no such file" in refusal(tmp_path / "k.npz")


def test_folder_refused(tmp_path):
    (tmp_path / "k.npz").mkdir()
    assert "it is a folder, not a regular file" in refusal(tmp_path / "k.npz")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="FIFOs need POSIX")
def test_fifo_refused_without_opening(tmp_path, monkeypatch):
    fifo = tmp_path / "k.npz"
    os.mkfifo(fifo)
    opened = []
    real_open = os.open
    monkeypatch.setattr(os, "open", lambda *a, **k: opened.append(a) or real_open(*a, **k))
    assert "a FIFO (named pipe), not a regular file" in refusal(fifo)
    assert not opened  # refused on os.stat: never opened, so never blocks


def test_device_refused():
    if not os.path.exists("/dev/null"):
        pytest.skip("no /dev/null")
    with pytest.raises(DesignFileError, match="character device, not a regular file"):
        load_matrix("/dev/null", "plant.k")


@pytest.mark.parametrize("name", ["k.npy", "k.csv", "k", "k.npz.txt"])
def test_wrong_extension(tmp_path, name):
    np.save(tmp_path / "data.npy", np.eye(2))
    (tmp_path / name).write_bytes((tmp_path / "data.npy").read_bytes())
    message = refusal(tmp_path / name)
    assert "expected a matrix file ending in .npz or .mtx" in message and repr(name) in message


def test_file_size_limit(tmp_path):
    np.savez(tmp_path / "k.npz", spd(20))
    message = refusal(tmp_path / "k.npz", max_bytes=1000)
    assert "bytes" in message and "the limit is 1,000" in message


def test_memory_limit_from_headers(tmp_path):
    # compressed zeros: a small file holding a large array -- refused before reading it
    np.savez_compressed(tmp_path / "k.npz", np.zeros((1000, 1000)))
    assert (tmp_path / "k.npz").stat().st_size < 100_000
    message = refusal(tmp_path / "k.npz", max_memory=1_000_000)
    assert "would take 7.63 MB; the limit is 977 kB" in message


def test_sparse_memory_limit(tmp_path):
    scipy.sparse.save_npz(tmp_path / "k.npz", scipy.sparse.eye_array(20000, format="csr"))
    assert "would take" in refusal(tmp_path / "k.npz", max_memory=100_000)


def test_row_limit(tmp_path):
    scipy.sparse.save_npz(tmp_path / "k.npz", scipy.sparse.eye_array(50, format="csr"))
    assert "the matrix is 50 x 50; the limit is 10 x 10" in refusal(
        tmp_path / "k.npz", max_rows=10, max_columns=10
    )
    scipy.io.mmwrite(tmp_path / "k.mtx", scipy.sparse.eye_array(50, format="coo"))
    assert "the matrix is 50 x 50; the limit is 10 x 10" in refusal(
        tmp_path / "k.mtx", max_rows=10, max_columns=10
    )


def test_object_arrays_refused(tmp_path):
    np.savez(tmp_path / "k.npz", np.array([[1.0, None]], dtype=object))
    message = refusal(tmp_path / "k.npz")
    assert "holds Python objects" in message and "allow_pickle=False" in message


def test_pickle_never_loaded(tmp_path, monkeypatch):
    import pickle

    np.savez(tmp_path / "k.npz", np.array([[1.0, None]], dtype=object))
    monkeypatch.setattr(pickle, "load", lambda *a, **k: pytest.fail("unpickled"))
    monkeypatch.setattr(pickle, "loads", lambda *a, **k: pytest.fail("unpickled"))
    refusal(tmp_path / "k.npz")


@pytest.mark.parametrize(
    "array, expected",
    [
        (np.eye(2) * 1j, "complex numbers"),
        (np.array([["a", "b"], ["c", "d"]]), "dtype <U1"),
        (np.eye(2, dtype=bool), "dtype bool"),
    ],
)
def test_non_numeric_dtype(tmp_path, array, expected):
    np.savez(tmp_path / "k.npz", array)
    message = refusal(tmp_path / "k.npz")
    assert "expected real numbers" in message and expected in message


def test_complex_sparse_refused(tmp_path):
    scipy.sparse.save_npz(tmp_path / "k.npz", scipy.sparse.csr_array(np.eye(2) * (1 + 1j)))
    assert "complex" in refusal(tmp_path / "k.npz")


@pytest.mark.parametrize("shape", [(4,), (2, 2, 2), ()])
def test_not_two_dimensional(tmp_path, shape):
    np.savez(tmp_path / "k.npz", np.ones(shape))
    assert "expected a 2-D matrix" in refusal(tmp_path / "k.npz")


def test_non_finite_entries(tmp_path):
    k = np.eye(3)
    k[1, 2] = np.nan
    np.savez(tmp_path / "k.npz", k)
    assert "expected finite entries; got nan at [1, 2]" in refusal(tmp_path / "k.npz")
    scipy.sparse.save_npz(tmp_path / "s.npz", scipy.sparse.csr_array(k))
    assert "got nan at [1, 2]" in refusal(tmp_path / "s.npz")


def test_several_arrays_need_the_key(tmp_path):
    np.savez(tmp_path / "all.npz", mass=np.eye(2), stiffness=np.eye(2))
    message = refusal(tmp_path / "all.npz")
    assert "expected one array, or one named 'k'" in message and "mass, stiffness" in message


@pytest.mark.parametrize(
    "content, expected",
    [
        (b"not a zip at all", "not a NumPy .npz file (not a zip archive)"),
        (b"", "not a NumPy .npz file"),
    ],
)
def test_corrupt_npz(tmp_path, content, expected):
    (tmp_path / "k.npz").write_bytes(content)
    assert expected in refusal(tmp_path / "k.npz")


def test_truncated_npz(tmp_path):
    np.savez(tmp_path / "full.npz", spd(30))
    data = (tmp_path / "full.npz").read_bytes()
    (tmp_path / "k.npz").write_bytes(data[: len(data) // 2])  # the zip directory is lost
    assert "not a NumPy .npz file (not a zip archive)" in refusal(tmp_path / "k.npz")


def test_damaged_npz_member(tmp_path):
    np.savez(tmp_path / "full.npz", spd(30))
    data = bytearray((tmp_path / "full.npz").read_bytes())
    data[200:260] = b"\x00" * 60  # inside the array's data: a CRC error
    (tmp_path / "k.npz").write_bytes(bytes(data))
    assert "corrupt" in refusal(tmp_path / "k.npz")


def test_zip_with_other_files(tmp_path):
    with zipfile.ZipFile(tmp_path / "k.npz", "w") as archive:
        archive.writestr("script.py", "print('never run')")
    assert "it holds 'script.py', not a .npy array" in refusal(tmp_path / "k.npz")


def test_unsupported_sparse_format(tmp_path):
    scipy.sparse.save_npz(tmp_path / "k.npz", scipy.sparse.dia_array(np.eye(3)))
    assert "sparse format 'dia' is not read; save the matrix as csr" in refusal(tmp_path / "k.npz")


def test_sparse_indices_out_of_range(tmp_path):
    np.savez(
        tmp_path / "k.npz",
        format=np.array(b"csr"),
        shape=np.array([2, 2]),
        data=np.array([1.0, 1.0]),
        indices=np.array([0, 7]),
        indptr=np.array([0, 1, 2]),
    )
    assert "corrupt" in refusal(tmp_path / "k.npz")


@pytest.mark.parametrize(
    "text, expected",
    [
        ("hello\n", "not a Matrix Market file"),
        ("%%MatrixMarket matrix coordinate complex general\n2 2 1\n1 1 1 0\n", "complex"),
        ("%%MatrixMarket matrix coordinate pattern general\n2 2 1\n1 1\n", "a pattern"),
        ("%%MatrixMarket matrix coordinate real hermitian\n2 2 1\n1 1 1\n", "hermitian"),
        ("%%MatrixMarket matrix coordinate real general\n", "ends before its size line"),
        ("%%MatrixMarket matrix coordinate real general\n2 two 1\n", "size line is not"),
        ("%%MatrixMarket matrix coordinate real general\n2 2\n", "expected 3 nonnegative"),
        ("%%MatrixMarket matrix coordinate real general\n2 2 1\n1 9 1.0\n", "corrupt"),
        ("%%MatrixMarket matrix coordinate real general\n2 2 2\n1 1 1.0\n", "corrupt"),
        ("%%MatrixMarket matrix array real general\n1 3\n1\n2\n3\n", "got 1 x 3"),
    ],
)
def test_matrix_market_refusals(tmp_path, text, expected):
    path = tmp_path / "k.mtx"
    path.write_text(text)
    if expected.startswith("got"):  # readable, but not square: the model refuses it
        np.savez(tmp_path / "m.npz", np.eye(3))
        with pytest.raises(DesignFileError, match=f"plant.k: {path}: expected a square"):
            FilesModel.from_files(tmp_path / "m.npz", path, prefix="plant.")
        return
    assert expected in refusal(path)


def test_matrix_market_declared_size_limit(tmp_path):
    path = tmp_path / "k.mtx"
    path.write_text("%%MatrixMarket matrix coordinate real general\n100 100 99999999\n1 1 1\n")
    assert "would take" in refusal(path, max_memory=10**6)


# --- names files ------------------------------------------------------------------------


def test_names_file(tmp_path):
    path = tmp_path / "names.txt"
    path.write_text("# coordinate unit\nx1 m\n\nrx1  rad\nv N m\n", encoding="utf-8")
    assert load_names(path, "plant.coordinates") == (("x1", "rx1", "v"), ("m", "rad", "N m"))
    path.write_text("a\nb\n")
    assert load_names(path, count=2) == (("a", "b"), None)


@pytest.mark.parametrize(
    "text, expected",
    [
        ("a m\nb\n", "give a unit on every line or on none"),
        ("a\nb\nc\n", r"expected 2 names \(one a line\); got 3"),
        ("a\u202e\nb\n", "control character"),
    ],
)
def test_names_file_refusals(tmp_path, text, expected):
    path = tmp_path / "names.txt"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(DesignFileError, match=f"plant.coordinates: {path}: .*{expected}"):
        load_names(path, "plant.coordinates", count=2)


def test_names_file_must_be_text(tmp_path):
    (tmp_path / "names.txt").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(DesignFileError, match="not UTF-8"):
        load_names(tmp_path / "names.txt", "plant.coordinates")
    (tmp_path / "names.csv").write_text("a\n")
    with pytest.raises(DesignFileError, match=r"ending in \.txt"):
        load_names(tmp_path / "names.csv", "plant.coordinates")


# --- the model ----------------------------------------------------------------------------


def test_files_model(small):
    folder, m, g, k = small
    model = FilesModel.from_files(
        "m.npz",
        "k.mtx",
        "g.npz",
        spin_rate=3.0,
        coordinates=["a", "b", "c", "d"],
        units="m",
        columns="b.npz",
        column_names=["Fa", "Fb", "Fc"],
        column_units="N",
        base=folder,
    )
    assert model.n == 4 and model.p == 3 and model.spin_rate == 3.0
    np.testing.assert_allclose(dense(model.g), 3.0 * g)
    system = model.system()
    assert system is model.system()  # built once
    np.testing.assert_allclose(dense(system.k), k)
    np.testing.assert_allclose(dense(system.m), m)
    assert system.coordinates == ("a", "b", "c", "d") and system.units == ("m",) * 4
    assert model.column("Fb") == {"b": 1.0} and model.column_unit("Fb") == "N"
    faster = model.replace(spin_rate=6.0)
    np.testing.assert_allclose(dense(faster.system().g), 6.0 * g)
    assert faster.m is model.m  # not read again
    assert model.paths["k"] == folder / "k.mtx"
    assert "FilesModel(n=4" in repr(model)


def test_files_model_pickles_without_its_factorizations(small):
    import pickle

    folder = small[0]
    model = FilesModel.from_files("m.npz", "k.mtx", "g.npz", spin_rate=2.0, base=folder)
    model.system()
    copy = pickle.loads(pickle.dumps(model))
    assert "_system" not in copy.__dict__ and copy.spin_rate == 2.0
    np.testing.assert_allclose(dense(copy.system().g), dense(model.system().g))


def test_unscaled_g_has_no_spin_rate(small):
    folder, _, g, _ = small
    model = FilesModel.from_files("m.npz", "k.mtx", "g.npz", base=folder)
    assert model.spin_rate is None
    np.testing.assert_allclose(dense(model.g), g)
    with pytest.raises(ValueError, match="no spin rate to vary"):
        model.replace(spin_rate=2.0)
    without_g = FilesModel.from_files("m.npz", "k.mtx", base=folder)
    assert not without_g.system().is_gyroscopic


def test_model_shape_errors(small, tmp_path):
    folder = small[0]
    np.savez(folder / "k3.npz", spd(3))
    with pytest.raises(
        DesignFileError,
        match=r"plant.k: .*k3.npz: expected a square matrix of the size of m \(4 x 4\); got 3 x 3",
    ):
        FilesModel.from_files("m.npz", "k3.npz", base=folder, prefix="plant.")
    np.savez(folder / "b5.npz", np.ones((5, 2)))
    with pytest.raises(
        DesignFileError, match=r"plant.columns.file: .*b5.npz: expected an n x p matrix with n = 4"
    ):
        FilesModel.from_files("m.npz", "k.mtx", columns="b5.npz", base=folder, prefix="plant.")
    with pytest.raises(DesignFileError, match="plant.coordinates: expected 4 names"):
        FilesModel.from_files("m.npz", "k.mtx", coordinates=["a"], base=folder, prefix="plant.")
    with pytest.raises(DesignFileError, match="plant.columns.names: expected 3 names"):
        FilesModel.from_files(
            "m.npz", "k.mtx", columns="b.npz", column_names=["a"], base=folder, prefix="plant."
        )
    with pytest.raises(DesignFileError, match="plant.spin_rate: .*give the g file too"):
        FilesModel.from_files("m.npz", "k.mtx", spin_rate=2.0, base=folder, prefix="plant.")


@pytest.mark.parametrize("store", ["dense", "sparse"])
def test_definiteness_and_symmetry_errors_name_the_file(tmp_path, store):
    def save(name, matrix):
        if store == "dense":
            np.savez(tmp_path / name, matrix)
        else:
            scipy.sparse.save_npz(tmp_path / name, scipy.sparse.csr_array(matrix))

    save("m.npz", np.eye(3))
    save("k.npz", np.diag([1.0, 2.0, 3.0]))
    save("kneg.npz", np.diag([1.0, -2.0, 3.0]))
    save("kzero.npz", np.diag([1.0, 0.0, 3.0]))
    save("kasym.npz", np.array([[2.0, 1.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]]))
    save("gsym.npz", np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]))
    cases = [
        ("kneg.npz", None, NotPositiveDefiniteError, "plant.k: .*kneg.npz: k is not positive"),
        ("kzero.npz", None, None, None),  # rigid-body modes: a general plant (dense only)
        ("kasym.npz", None, NotSymmetricError, "plant.k: .*kasym.npz: k is not symmetric"),
        ("k.npz", "gsym.npz", NotSymmetricError, "plant.g: .*gsym.npz: g is not skew"),
    ]
    for k, g, error, message in cases:
        model = FilesModel.from_files("m.npz", k, g, base=tmp_path, prefix="plant.")
        if error is None and store == "dense":
            assert model.system().rigid_body_directions == 1
            continue
        if error is None:
            error, message = SingularStiffnessError, "plant.k: .*kzero.npz: k is singular"
        with pytest.raises(error, match=message):
            model.check()


# --- design files ---------------------------------------------------------------------------


PLANT = """\
m = "m.npz"
g = "g.npz"
k = "k.mtx"
spin_rate = 2.0
coordinates = ["a", "b", "c", "d"]
units = "m"

[plant.columns]
file = "b.npz"
names = ["Fa", "Fb", "Fc"]
units = "N"
"""


def test_design_relative_paths(small, tmp_path, monkeypatch):
    folder, m, g, k = small
    design_path = write_design(folder, PLANT, '[actuators.A]\ncolumn = "Fa"\nlimit = 3.0\n')
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # the paths are relative to the design file, not here
    design = load_design(design_path)
    assert isinstance(design.plant, FilesModel) and design.spin_rate == 2.0
    np.testing.assert_allclose(dense(design.system().g), 2.0 * g)
    np.testing.assert_allclose(dense(design.system(spin_rate=4.0).g), 4.0 * g)
    assert design.actuators.names == ("A",) and design.actuators.unit_of("A") == "N"
    np.testing.assert_array_equal(design.actuators.influence[:, 0], [1.0, 0.0, 0.0, 0.0])
    assert design.actuators.limits[0] == 3.0


def test_design_columns_and_placement_defaults(small):
    folder = small[0]
    extra = """
[actuators.A]
column = "Fc"
unit = "kN"

[actuators.B]
influence = { b = 0.5 }

[placement]
count = 2
"""
    design = load_design(write_design(folder, PLANT, extra))
    assert design.actuators.names == ("A", "B")
    assert design.actuators.unit_of("A") == "kN"
    np.testing.assert_array_equal(design.actuators.influence[:, 1], [0.0, 0.5, 0.0, 0.0])
    assert design.placement.candidates.names == ("Fa", "Fb", "Fc")
    assert design.placement.candidates.unit_of("Fa") == "N"
    extra = '[placement.candidates.C]\ncolumn = "Fb"\n'
    design = load_design(write_design(folder, PLANT, extra))
    assert design.placement.candidates.names == ("C",)


def test_design_coordinates_file(small):
    folder = small[0]
    (folder / "coordinates.txt").write_text("a m\nb m\nth1 rad\nth2 rad\n")
    plant = 'm = "m.npz"\nk = "k.mtx"\ncoordinates = "coordinates.txt"\n'
    design = load_design(write_design(folder, plant))
    assert design.system().coordinates == ("a", "b", "th1", "th2")
    assert design.system().units == ("m", "m", "rad", "rad")
    assert design.spin_rate is None


@pytest.mark.parametrize(
    "plant, extra, expected",
    [
        (
            'm = "m.npz"\nk = "nope.npz"\n',
            "",
            r"plant.k: .*nope.npz: cannot read the matrix file: no such file",
        ),
        ('m = "m.npz"\nk = "."\n', "", "plant.k: .*: cannot read the matrix file: it is a folder"),
        ('m = "m.npz"\nk = 3\n', "", "plant.k: expected a string"),
        ('m = "m.npz"\nk = ""\n', "", "plant.k: expected a file path"),
        ('m = "m.npz"\n', "", "missing required key.*: k"),
        ('m = "m.npz"\nk = "k.mtx"\nstiffness = 1\n', "", "unknown key.*stiffness"),
        ('m = "m.npz"\nk = "k.mtx"\nspin_rate = 2.0\n', "", "plant.spin_rate: .*give plant.g"),
        (
            'm = "m.npz"\nk = "k.mtx"\ng = "g.npz"\nspin_rate = 0\n',
            "",
            "plant.spin_rate: expected a nonzero",
        ),
        (
            'm = "m.npz"\nk = "m.npz"\ncoordinates = ["a", "b"]\n',
            "",
            "plant.coordinates: expected 4 names",
        ),
        (
            'm = "m.npz"\nk = "k.mtx"\ncoordinates = ["a", "b", "c", "1d"]\n',
            "",
            "plant.coordinates: coordinates must be identifiers",
        ),
        (
            'm = "m.npz"\nk = "k.mtx"\n',
            '[actuators.A]\ncolumn = "Fa"\n',
            r"actuators.A.column: a column needs a files plant with \[plant.columns\]",
        ),
        (
            PLANT,
            '[actuators.A]\ncolumn = "Fbb"\n',
            r"actuators.A.column: no column 'Fbb' in .*b.npz \(did you mean Fb\?\); "
            "known: Fa, Fb, Fc",
        ),
        (
            PLANT,
            '[actuators.A]\ncolumn = "Fa"\ninfluence = { a = 1.0 }\n',
            "actuators.A: unknown key.*influence",
        ),
        (
            PLANT.replace('names = ["Fa", "Fb", "Fc"]', 'names = ["Fa", "Fb", "a_dot"]'),
            "[placement]\n",
            "candidate names must differ from the state names",
        ),
        (
            PLANT,
            '[actuators.eta2]\ncolumn = "Fa"\n',
            "actuators: actuator names must differ from .*modal coordinates.*got eta2",
        ),
        (PLANT.replace('"Fc"]', '"Fc", "Fd"]'), "", "plant.columns.names: expected 3 names"),
    ],
)
def test_design_refusals(small, plant, extra, expected):
    folder = small[0]
    path = write_design(folder, plant, extra)
    with pytest.raises(DesignFileError, match=expected) as caught:
        load_design(path)
    assert str(caught.value).startswith(f"{path}: ")


def test_matrices_design_column_refused(small):
    folder = small[0]
    text = (
        'name = "x"\n[plant]\nmodel = "matrices"\nm = [[1.0]]\ng = [[0.0]]\nk = [[1.0]]\n'
        '[actuators.A]\ncolumn = "F"\n'
    )
    (folder / "matrices.toml").write_text(text)
    with pytest.raises(DesignFileError, match="actuators.A.column: a column needs a files plant"):
        load_design(folder / "matrices.toml")


def test_design_definiteness_error_names_design_key_and_file(tmp_path):
    np.savez(tmp_path / "m.npz", np.eye(2))
    scipy.sparse.save_npz(tmp_path / "k.npz", scipy.sparse.csr_array(np.diag([1.0, -1.0])))
    path = write_design(tmp_path, 'm = "m.npz"\nk = "k.npz"\n')
    with pytest.raises(
        DesignFileError, match=rf"{path}: plant.k: {tmp_path / 'k.npz'}: k is not positive definite"
    ):
        load_design(path)


# --- the FE rotor generator -------------------------------------------------------------


def test_fe_rotor_docstring_examples():
    result = doctest.testmod(fe_module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_fe_rotor_matrices():
    rotor = fe_rotor(12)
    assert rotor.n == 4 * 13 and rotor.coordinates[4:8] == ("x2", "y2", "rx2", "ry2")
    assert all(scipy.sparse.issparse(a) and a.format == "csr" for a in (rotor.m, rotor.G, rotor.k))
    m, g, k = rotor.m.toarray(), rotor.G.toarray(), rotor.k.toarray()
    np.testing.assert_array_equal(m, m.T)
    np.testing.assert_array_equal(k, k.T)
    np.testing.assert_array_equal(g, -g.T)
    assert np.linalg.eigvalsh(m)[0] > 0 and np.linalg.eigvalsh(k)[0] > 0
    assert rotor.columns.shape == (rotor.n, 6)
    assert rotor.column_names == ("MB1_x", "MB1_y", "MB2_x", "MB2_y", "mid_x", "mid_y")
    # a unit force in x at the first station's node
    node = round(0.2 / 1.5 * 12)
    assert rotor.columns.toarray()[4 * node, 0] == 1.0 and rotor.columns.nnz == 6
    # the disks' polar inertia couples rx and ry at their nodes: I_d rx'' + I_p W ry' = M_x
    disk = Disk.solid(0.5, 0.30, 0.04)
    bare = fe_rotor(12, stations=(), bearings=None, disks=())
    node = round(0.5 / 1.5 * 12)
    extra = g - fe_rotor(12, disks=(Disk.solid(1.0, 0.25, 0.04),)).G.toarray()
    assert extra[4 * node + 2, 4 * node + 3] == pytest.approx(disk.polar_inertia)
    assert extra[4 * node + 3, 4 * node + 2] == pytest.approx(-disk.polar_inertia)
    assert np.abs(bare.k.toarray() - k).max() == pytest.approx(1.5e7)  # the bearings


def test_fe_rotor_total_mass():
    rotor = fe_rotor(30, disks=(Disk(0.75, 10.0, 0.1, 0.05),), bearings=None, stations=())
    ones = np.zeros(rotor.n)
    ones[0::4] = 1.0  # a rigid translation in x
    assert ones @ (rotor.m @ ones) == pytest.approx(RHO * AREA * LENGTH + 10.0, rel=1e-12)
    assert np.abs(rotor.k @ ones).max() < 1e-6 * np.abs(rotor.k.data).max()  # free: no force


def pinned(rotor):
    """k, m with the end nodes' displacements removed (pinned-pinned)."""
    n = rotor.n
    keep = [i for i in range(n) if i not in (0, 1, n - 4, n - 3)]
    return (a.toarray()[np.ix_(keep, keep)] for a in (rotor.k, rotor.m))


def test_euler_bernoulli_pinned_pinned():
    """Euler-Bernoulli (no shear, no rotary inertia): w_j = (j pi / L)^2 sqrt(E I / rho A),
    each twice (the x-z and y-z planes); 40 cubic elements give the lowest four to 1e-5."""
    rotor = fe_rotor(40, disks=(), bearings=None, stations=(), shear=False, rotary_inertia=False)
    frequencies = np.sqrt(scipy.linalg.eigvalsh(*pinned(rotor)))
    wavenumbers = np.arange(1, 5) * np.pi / LENGTH
    exact = wavenumbers**2 * np.sqrt(E * INERTIA / (RHO * AREA))
    np.testing.assert_allclose(frequencies[0:8:2], exact, rtol=1e-5)
    np.testing.assert_allclose(frequencies[1:8:2], exact, rtol=1e-5)


def test_euler_bernoulli_free_free():
    """Free-free: four rigid-body modes, then (beta_j L)^2 / L^2 sqrt(E I / rho A)."""
    rotor = fe_rotor(40, disks=(), bearings=None, stations=(), shear=False, rotary_inertia=False)
    values = scipy.linalg.eigvalsh(rotor.k.toarray(), rotor.m.toarray())
    assert np.all(np.abs(values[:4]) < 1e-6 * values[4])
    frequencies = np.sqrt(values[4:10:2])
    beta_l = np.array([4.730040745, 7.853204624, 10.99560784])
    exact = beta_l**2 / LENGTH**2 * np.sqrt(E * INERTIA / (RHO * AREA))
    np.testing.assert_allclose(frequencies, exact, rtol=1e-5)


def test_rayleigh_and_timoshenko_pinned_pinned():
    """Rotary inertia (Rayleigh): w^2 = E I k^4 / (rho A + rho I k^2); with shear
    (Timoshenko) the lower root of
    rho^2 I / (kappa G) w^4 - (rho A + rho I k^2 (1 + E / (kappa G))) w^2 + E I k^4 = 0."""
    wavenumbers = np.arange(1, 5) * np.pi / LENGTH
    rayleigh = fe_rotor(40, disks=(), bearings=None, stations=(), shear=False)
    frequencies = np.sqrt(scipy.linalg.eigvalsh(*pinned(rayleigh)))[0:8:2]
    exact = np.sqrt(E * INERTIA * wavenumbers**4 / (RHO * AREA + RHO * INERTIA * wavenumbers**2))
    np.testing.assert_allclose(frequencies, exact, rtol=1e-5)
    timoshenko = fe_rotor(40, disks=(), bearings=None, stations=())
    frequencies = np.sqrt(scipy.linalg.eigvalsh(*pinned(timoshenko)))[0:8:2]
    kappa_g = 6 * (1 + NU) / (7 + 6 * NU) * E / (2 * (1 + NU))
    a = RHO**2 * INERTIA / kappa_g
    b = -(RHO * AREA + RHO * INERTIA * wavenumbers**2 * (1 + E / kappa_g))
    c = E * INERTIA * wavenumbers**4
    exact = np.sqrt((-b - np.sqrt(b * b - 4 * a * c)) / (2 * a))
    np.testing.assert_allclose(frequencies, exact, rtol=3e-4)
    assert np.all(frequencies < exact * (1 + 3e-4)) and frequencies[0] < 283.6  # shear softens


def test_spinning_splits_the_pairs():
    """An isotropic rotor's x/y pairs split under spin: one frequency falls (backward
    whirl), one rises (forward) -- the gyroscopic matrix acts."""
    bearings = (Bearing(0.0, 1e7, 1e7), Bearing(1.5, 1e7, 1e7))
    rotor = fe_rotor(10, bearings=bearings)
    m, g, k = (a.toarray() for a in (rotor.m, rotor.G, rotor.k))
    n = rotor.n

    def lowest(spin):
        a = np.block(
            [[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(m, k), -np.linalg.solve(m, spin * g)]]
        )
        w = np.sort(np.abs(np.linalg.eigvals(a).imag))[::2]
        return w[:2]

    still, spinning = lowest(0.0), lowest(300.0)
    assert still[1] - still[0] < 1e-6 * still[0]
    assert spinning[0] < still[0] < still[1] < spinning[1]


def test_large_fe_rotor_is_quick_and_definite():
    from workbench.numerics.sparse import SparseCholesky

    rotor = fe_rotor(1250)
    assert rotor.n == 5004 and rotor.k.nnz < 30 * rotor.n
    assert abs(rotor.G + rotor.G.T).max() == 0.0
    SparseCholesky(rotor.m, "m")
    SparseCholesky(rotor.k, "k", stiffness=True)


def test_fe_rotor_arguments():
    with pytest.raises(ValueError, match="off the shaft"):
        fe_rotor(4, disks=(Disk(2.0, 1.0, 0.1, 0.1),))
    with pytest.raises(ValueError, match="elements must be in"):
        fe_rotor(0)
    with pytest.raises(TypeError, match="elements must be an integer"):
        fe_rotor(4.0)


# --- designs/make_large_rotor.py --------------------------------------------------------------


@pytest.fixture(scope="module")
def script():
    return runpy.run_path(str(SCRIPT), run_name="make_large_rotor")


@pytest.mark.parametrize("fmt", ["npz", "mtx"])
def test_script_writes_a_design(script, tmp_path, fmt):
    out = tmp_path / "rotor"
    assert script["main"]([str(out), "--elements", "6", "--format", fmt]) == 0
    names = sorted(os.listdir(out))
    assert names == sorted(
        [".make_large_rotor.json", "large_rotor.toml", "large_rotor_coordinates.txt"]
        + [f"large_rotor_{key}.{fmt}" for key in ("m", "g", "k", "columns")]
    )
    design = load_design(out / "large_rotor.toml")
    assert isinstance(design.plant, FilesModel) and design.system().n == 28
    assert design.spin_rate == 250.0
    assert design.actuators.names == ("MB1_x", "MB1_y", "MB2_x", "MB2_y")
    assert design.placement.candidates.p == 6
    assert set(design.laws) == {"damping", "relay"} and design.observer is not None
    assert design.comparison.designed_modes == 8
    rotor = fe_rotor(6)
    np.testing.assert_allclose(dense(design.system().g), 250.0 * rotor.G.toarray(), rtol=1e-15)
    np.testing.assert_allclose(dense(design.system().k), rotor.k.toarray(), rtol=1e-15)
    assert "[reduction]" not in (out / "large_rotor.toml").read_text()  # n = 28: none
    # read sparse, designed dense (no reduction): the comparison's LQR takes it
    assert scipy.sparse.issparse(design.plant.system().k) and not design.system().is_sparse
    assert design_lqr(design.system(), design.actuators).poles.real.max() < 0


def test_script_writes_a_reduced_design_that_every_command_takes(script, tmp_path):
    import tomllib

    out = tmp_path / "rotor"
    assert script["main"]([str(out), "--elements", "30", "--interior-modes", "6"]) == 0
    data = tomllib.loads((out / "large_rotor.toml").read_text())
    assert data["reduction"] == {"modes": 6}
    design = load_design(out / "large_rotor.toml")
    reduction = design.reduction
    # retained: the 6 column coordinates (actuators and candidates) and the sensors
    retained = {reduction.full.coordinates[j] for j in reduction.retained}
    assert set(design.observer.sensors) <= retained and len(retained) == design.system().n - 6
    assert design.full_system().n == 124 and design.system() is reduction.system
    assert len(data["observer"]["poles"]) == design.system().n  # one pair per reduced mode
    assert design.simulation.initial_state.shape == (2 * design.system().n,)


def test_script_refuses_foreign_files(script, tmp_path, capsys):
    out = tmp_path / "rotor"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert script["main"]([str(out), "--elements", "4"]) == 2
    assert "not this script's output" in capsys.readouterr().err
    assert os.listdir(out) == ["notes.txt"] and (out / "notes.txt").read_text() == "mine"


def test_script_reruns_over_its_own_output_only(script, tmp_path, capsys):
    out = tmp_path / "rotor"
    assert script["main"]([str(out), "--elements", "4"]) == 0
    assert script["main"]([str(out), "--elements", "5"]) == 0  # its own, unchanged: replaced
    record = json.loads((out / ".make_large_rotor.json").read_text())
    assert set(record["files"]) == set(os.listdir(out)) - {".make_large_rotor.json"}
    assert load_design(out / "large_rotor.toml").system().n == 24
    (out / "large_rotor.toml").write_text("# edited by hand\n")
    assert script["main"]([str(out), "--elements", "4"]) == 2
    assert "changed since this script wrote it" in capsys.readouterr().err
    assert (out / "large_rotor.toml").read_text() == "# edited by hand\n"
    (out / "large_rotor.toml").unlink()
    (out / "extra.npz").write_bytes(b"x")
    assert script["main"]([str(out), "--elements", "4"]) == 2
    assert "extra.npz was not written by this script" in capsys.readouterr().err
