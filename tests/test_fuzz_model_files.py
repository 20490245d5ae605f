"""Hostile model files (issue 29, tests/fuzz_model_files.py): one line, exit 2,
within bounds, nothing written; and what must still work -- the memory
limit's arithmetic, files within it, other dtypes, symmetric storage, and
plants in other units (the modal analysis does not depend on them)."""

import contextlib
import io
import json
import re
import warnings
from pathlib import Path

import fuzz_model_files as fmf
import fuzzing
import numpy as np
import pytest
import scipy.io
import scipy.sparse

from workbench import GyroscopicSystem, modal_analysis
from workbench.cli import main
from workbench.errors import ArgumentError, DesignFileError, NumericalError
from workbench.io.matrix_files import MAX_MATRIX_BYTES, load_matrix, matrix_header
from workbench.limits import MAX_MEMORY
from workbench.numerics.eigen.skew_modes import gyroscopic_modes
from workbench.plant.model_files import FilesModel

CASES = fmf.cases()
BOUNDED = [case for case in CASES if case.bounded]
IN_PROCESS = [case for case in CASES if not case.bounded]

#: The rotor's frequencies [rad/s] (designs/rotor.toml).
ROTOR_FREQUENCIES = np.array([9.008020386, 13.596160070])


def run(argv):
    """``workbench ARGV`` in this process, RuntimeWarnings as errors:
    ``(status, stdout, stderr lines)``."""
    out, err = io.StringIO(), io.StringIO()
    with (
        contextlib.redirect_stdout(out),
        contextlib.redirect_stderr(err),
        warnings.catch_warnings(),
    ):
        warnings.simplefilter("error", RuntimeWarning)
        status = main([str(arg) for arg in argv])
    return status, out.getvalue(), err.getvalue().strip().splitlines()


def test_every_case_names_its_key_and_file():
    assert len({case.name for case in CASES}) == len(CASES)
    assert {case.group for case in CASES} == {
        "memory",
        "dtype",
        "member",
        "shape",
        "scale",
        "symmetry",
    }
    assert len(BOUNDED) >= 12


@pytest.mark.parametrize("case", BOUNDED, ids=[case.name for case in BOUNDED])
def test_bounded_refusal(case, tmp_path):
    argv = case.build(tmp_path)
    before = fmf.folder_state(tmp_path)
    outcome = fuzzing.run_bounded(argv, tmp_path)
    assert outcome.problem(case.key) is None, outcome.problem(case.key)
    # refused from the headers: far below the bounds, whatever the file claims
    assert outcome.max_rss < 600 * 2**20
    assert fmf.folder_state(tmp_path) == before  # nothing written (no store, no output)


@pytest.mark.parametrize("case", IN_PROCESS, ids=[case.name for case in IN_PROCESS])
def test_in_process_refusal(case, tmp_path):
    argv = case.build(tmp_path)
    before = fmf.folder_state(tmp_path)
    status, out, lines = run(argv)
    assert status == 2 and out == ""
    assert len(lines) == 1 and lines[0].startswith("workbench: error: "), lines
    assert len(lines[0]) <= fuzzing.MAX_LINE
    assert re.search(case.key, lines[0]), lines[0]
    assert fmf.folder_state(tmp_path) == before


# --- the memory limit -------------------------------------------------------------------


def test_documented_defaults():
    """The API readers' limit is the design files' default ``[limits] memory_mb``."""
    import inspect  # noqa: PLC0415

    assert MAX_MATRIX_BYTES == MAX_MEMORY == 500 * 2**20
    assert inspect.signature(load_matrix).parameters["max_memory"].default == MAX_MEMORY
    assert inspect.signature(FilesModel.from_files).parameters["max_memory"].default == MAX_MEMORY
    assert "max_memory" in (FilesModel.from_files.__doc__ or "")


@pytest.mark.parametrize(
    ("dtype", "order", "memory"),
    [
        ("float64", "C", 80_000),  # read as it is
        ("float64", "F", 160_000),  # and made C-ordered
        (">f8", "C", 160_000),  # and byte-swapped
        ("int8", "C", 90_000),  # and made float64
        ("float16", "C", 100_000),
    ],
)
def test_dense_memory_is_what_reading_allocates(tmp_path, dtype, order, memory):
    path = tmp_path / "k.npz"
    np.savez(path, np.asarray(np.eye(100) * 3, dtype=dtype, order=order))
    header = matrix_header(path, "plant.k")
    assert (header.shape, header.sparse, header.memory) == ((100, 100), False, memory)
    matrix = load_matrix(path, "plant.k", max_memory=memory)
    assert matrix.dtype == np.float64 and matrix.flags.c_contiguous
    np.testing.assert_array_equal(matrix, np.eye(100) * 3)
    with pytest.raises(DesignFileError, match=r"plant\.k: .*would take .*\(max_memory\)$"):
        load_matrix(path, "plant.k", max_memory=memory - 1)


def test_sparse_memory_counts_the_csr_matrix(tmp_path):
    path = tmp_path / "k.npz"
    scipy.sparse.save_npz(path, scipy.sparse.eye_array(1000, format="coo", dtype=np.int8))
    header = matrix_header(path)
    # stored: 1000 int8 + 2 x 1000 int32; triplets and CSR: 28 bytes an entry; indptr
    assert header.sparse and header.entries == 1000
    assert header.memory == 9000 + 28 * 1000 + 8 * 1001
    load_matrix(path, max_memory=header.memory)
    with pytest.raises(DesignFileError, match="would take"):
        load_matrix(path, max_memory=header.memory - 1)


def test_matrix_market_memory_counts_the_mirror(tmp_path):
    general, symmetric = tmp_path / "general.mtx", tmp_path / "symmetric.mtx"
    k = scipy.sparse.coo_array(np.array([[4.0, 0.5], [0.5, 3.0]]))
    scipy.io.mmwrite(general, k, symmetry="general")
    scipy.io.mmwrite(symmetric, k, symmetry="symmetric")
    assert matrix_header(general).memory == 4 * 16 + 4 * 12 + 8 * 3
    assert matrix_header(symmetric).memory == 3 * 16 + 6 * 16 + 6 * 12 + 8 * 3
    for path in (general, symmetric):
        np.testing.assert_array_equal(load_matrix(path).toarray(), k.toarray())


def test_the_model_total_against_the_limit(tmp_path):
    """Each file within the limit, all of them together not: refused before reading."""
    for name, matrix in (("m", np.eye(50)), ("k", 100 * np.eye(50)), ("g", np.zeros((50, 50)))):
        np.savez(tmp_path / f"{name}.npz", matrix)
    files = {name: tmp_path / f"{name}.npz" for name in "mkg"}
    each = 50 * 50 * 8
    model = FilesModel.from_files(files["m"], files["k"], files["g"], max_memory=3 * each)
    assert model.n == 50
    with pytest.raises(DesignFileError) as raised:
        FilesModel.from_files(
            files["m"], files["k"], files["g"], prefix="plant.", max_memory=2 * each
        )
    message = str(raised.value)
    assert message.startswith("plant.m, plant.k, plant.g: the model's matrix files would take")
    assert "plant.m m.npz 19.5 kB" in message and message.endswith(
        "the limit is 39.1 kB (max_memory)"
    )


def test_a_small_sparse_plant_counts_its_dense_forms(tmp_path):
    # n <= DENSE_LIMIT: the design routes convert it to dense m, g, k
    scipy.sparse.save_npz(tmp_path / "m.npz", scipy.sparse.eye_array(400, format="csr"))
    scipy.sparse.save_npz(tmp_path / "k.npz", 4.0 * scipy.sparse.eye_array(400, format="csr"))
    with pytest.raises(DesignFileError, match=r"the dense m, g, k of n = 400 3\.66 MB"):
        FilesModel.from_files(tmp_path / "m.npz", tmp_path / "k.npz", max_memory=3 * 2**20)
    FilesModel.from_files(tmp_path / "m.npz", tmp_path / "k.npz", max_memory=4 * 2**20)


def test_the_design_limit_is_memory_mb(tmp_path):
    np.savez(tmp_path / "m.npz", np.eye(100))
    np.savez(tmp_path / "k.npz", 100 * np.eye(100))
    plant = {"model": '"files"', "m": '"m.npz"', "k": '"k.npz"'}
    design = fmf.write_design(tmp_path, plant, memory_mb=0.1)
    status, _, lines = run(["modes", design])
    assert status == 2 and "the limit is 102 kB ([limits] memory_mb)" in lines[0], lines
    fmf.write_design(tmp_path, plant, memory_mb=1)
    status, out, _ = run(["modes", "--json", design])
    assert status == 0 and np.allclose(json.loads(out)["frequencies"], 10.0)


# --- what is read as before -------------------------------------------------------------


@pytest.mark.parametrize("dtype", ["float16", "float32", "longdouble", "int16", "uint8"])
def test_other_real_dtypes_are_read_exactly(tmp_path, dtype):
    np.savez(tmp_path / "m.npz", np.eye(2, dtype=dtype))
    np.savez(tmp_path / "g.npz", fmf.ROTOR_G.astype(np.int8 if "int" in dtype else dtype))
    np.savez(tmp_path / "k.npz", fmf.ROTOR_K.astype(dtype))
    status, out, lines = run(["modes", "--json", fmf.files_design(tmp_path)])
    assert status == 0, lines
    np.testing.assert_allclose(json.loads(out)["frequencies"], ROTOR_FREQUENCIES, rtol=1e-9)


def test_symmetric_matrix_market_lower_triangle(tmp_path):
    """The lower triangle of a symmetric file is mirrored once; a skew one with its sign."""
    path = tmp_path / "k.mtx"
    k = np.array([[100.0, 0.3], [0.3, 150.0]])
    scipy.io.mmwrite(path, scipy.sparse.coo_array(k), symmetry="symmetric")
    np.testing.assert_array_equal(load_matrix(path).toarray(), k)
    fmf.write_mtx(
        path, "%%MatrixMarket matrix coordinate integer skew-symmetric\n3 3 2\n2 1 4\n3 2 5\n"
    )
    np.testing.assert_array_equal(
        load_matrix(path).toarray(), [[0.0, -4.0, 0.0], [4.0, 0.0, -5.0], [0.0, 5.0, 0.0]]
    )


def test_symmetric_both_triangles_not_doubled(tmp_path):
    """The issue's file: read as general it is the intended k (9.0080 rad/s), and
    declared symmetric it is refused, never read with 0.6 off the diagonal."""
    text = "2 2 4\n1 1 100\n2 1 0.3\n1 2 0.3\n2 2 150\n"
    fmf.write_mtx(tmp_path / "k.mtx", "%%MatrixMarket matrix coordinate real general\n" + text)
    names = {"k": "k.mtx"}
    status, out, _ = run(["modes", "--json", fmf.files_design(tmp_path, **names)])
    assert status == 0
    expected = modal_analysis(
        GyroscopicSystem(fmf.ROTOR_M, fmf.ROTOR_G, [[100, 0.3], [0.3, 150]])
    ).frequencies
    np.testing.assert_allclose(json.loads(out)["frequencies"], expected, rtol=1e-12)
    fmf.write_mtx(tmp_path / "k.mtx", "%%MatrixMarket matrix coordinate real symmetric\n" + text)
    with pytest.raises(DesignFileError, match=r"entry \(1, 2\) \(1-based, entry 3 of the file\)"):
        load_matrix(tmp_path / "k.mtx", "plant.k")


# --- units: scale-invariant where exact, refused where float64 is left ---------------------


def _plant(n=30, gyroscopic=1.0, seed=0):
    rng = np.random.default_rng(seed)
    a, b, c = (rng.standard_normal((n, n)) for _ in range(3))
    return a @ a.T + n * np.eye(n), gyroscopic * (c - c.T), 100.0 * (b @ b.T + n * np.eye(n))


@pytest.mark.parametrize("gyroscopic", [0.0, 1.0, 1e4], ids=["g=0", "g", "wide spread"])
@pytest.mark.parametrize(
    ("mass", "stiffness"), [(1e-25, 1e25), (1e25, 1e-28), (3e-10, 7e12), (2.0**-60, 2.0**40)]
)
def test_frequencies_scale_with_the_units(gyroscopic, mass, stiffness):
    """m -> a m, k -> c k, g -> sqrt(a c) g multiplies every frequency by sqrt(c / a)."""
    m, g, k = _plant(gyroscopic=gyroscopic)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        reference = modal_analysis(GyroscopicSystem(m, g, k)).frequencies
        scaled = modal_analysis(
            GyroscopicSystem(mass * m, np.sqrt(mass * stiffness) * g, stiffness * k)
        ).frequencies
    np.testing.assert_allclose(scaled, np.sqrt(stiffness / mass) * reference, rtol=1e-12)


def test_sparse_route_scales_with_the_units():
    n = 240
    main_diagonal, off = 2.0 + np.arange(n) / n, -np.ones(n - 1)
    k = scipy.sparse.diags_array([off, main_diagonal, off], offsets=[-1, 0, 1], format="csr")
    m = scipy.sparse.eye_array(n, format="csr")
    g = scipy.sparse.diags_array([-0.1 * np.ones(n - 1), 0.1 * np.ones(n - 1)], offsets=[-1, 1])
    reference = modal_analysis(GyroscopicSystem(m, g, k), count=6)
    assert reference.route == "sparse"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        scaled = modal_analysis(GyroscopicSystem(1e-20 * m, 1e-5 * g, 1e10 * k), count=6)
    np.testing.assert_allclose(scaled.frequencies, 1e15 * reference.frequencies, rtol=1e-10)


def test_extremes_within_range_are_exact(tmp_path):
    """The largest scales accepted, 1e60 apart, through the API and a files design."""
    m, g, k = 1e-30 * np.eye(2), 1e30 * np.array([[0, 1.0], [-1.0, 0]]), 1e-30 * np.diag([1, 1.5])
    # m q'' + g q' + k q = 0, m = I, k = diag(k1, k2): w^4 - (k1 + k2 + gamma^2) w^2 + k1 k2 = 0
    # in units where m = I: k1 = 1, k2 = 1.5, gamma = 1e60
    total = 2.5 + 1e120
    high = np.sqrt(total)  # the other root is below eps relative
    low = np.sqrt(1.5 / total)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        frequencies = modal_analysis(GyroscopicSystem(m, g, k)).frequencies
    np.testing.assert_allclose(frequencies, [low, high], rtol=1e-12)
    for name, matrix in (("m", m), ("g", g), ("k", k)):
        np.savez(tmp_path / f"{name}.npz", matrix)
    status, out, lines = run(["modes", "--json", fmf.files_design(tmp_path)])
    assert status == 0, lines
    np.testing.assert_allclose(json.loads(out)["frequencies"], [low, high], rtol=1e-12)


@pytest.mark.parametrize(
    ("scales", "name", "value"),
    [
        ({"m": 1e-300}, "m", "1e-300"),
        ({"k": 1e300}, "k", r"1\.5e\+302"),
        ({"g": 1e100}, "g", r"4e\+100"),
        ({"g": 1e-40}, "g", r"4e-40"),
        ({"m": 1e-300, "g": 1e-300, "k": 1e-300}, "m", "1e-300"),
    ],
)
def test_api_refuses_scales_beyond_float64(scales, name, value):
    """Refused at construction, naming the matrix and the range; no RuntimeWarning."""
    matrices = {"m": fmf.ROTOR_M, "g": fmf.ROTOR_G, "k": fmf.ROTOR_K}
    scaled = {key: matrix * scales.get(key, 1.0) for key, matrix in matrices.items()}
    for sparse in (False, True):
        given = {key: scipy.sparse.csr_array(v) if sparse else v for key, v in scaled.items()}
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            with pytest.raises(ArgumentError) as raised:
                GyroscopicSystem(**given)
        assert re.fullmatch(
            rf"{name}: its largest entry is {value} in magnitude; expected one between 1e-30 "
            r"and 1e\+30, so that .*: change the units",
            str(raised.value),
        ), str(raised.value)


@pytest.mark.parametrize("low", [1e-20, 1e-100, 1e-149, 1e-160, 1e-250])
def test_frequencies_spread_beyond_float64_are_refused(low):
    """The dense solver's kernel on m = I, k = diag(1, low^2), a weak g: frequencies
    about ``low`` and 1, resolved up to a spread of 1e150 (its squared problem
    holds the spread squared); beyond, one error, no warning, no zeros or
    infinities."""
    factor = np.asfortranarray(np.diag([1.0, low]))
    g = 1e-3 * np.array([[0.0, 1.0], [-1.0, 0.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        if low < 1e-150:
            with pytest.raises(NumericalError, match=r"spread .*more than 1e\+150"):
                gyroscopic_modes(np.eye(2, order="F"), factor, g)
            return
        frequencies, _ = gyroscopic_modes(np.eye(2, order="F"), factor, g)
    # w^4 - (1 + low^2 + 1e-6) w^2 + low^2 = 0
    total = 1.0 + low**2 + 1e-6
    high = np.sqrt((total + np.sqrt(total**2 - 4 * low**2)) / 2)
    np.testing.assert_allclose(np.sort(frequencies), [low / high, high], rtol=1e-12)


def test_files_design_in_other_units_gives_the_same_plant(tmp_path):
    """mm, g (1e-3 kg), ms: m x 1e-3, k x 1e-9 (N/m in g mm / ms^2 / mm), g x 1e-6."""
    for name, matrix, scale in (
        ("m", fmf.ROTOR_M, 1e-3),
        ("g", fmf.ROTOR_G, 1e-6),
        ("k", fmf.ROTOR_K, 1e-9),
    ):
        np.savez(tmp_path / f"{name}.npz", scale * matrix)
    status, out, _ = run(["modes", "--json", fmf.files_design(tmp_path)])
    assert status == 0
    # per ms: the frequencies in rad/ms, 1e-3 of those in rad/s
    np.testing.assert_allclose(json.loads(out)["frequencies"], 1e-3 * ROTOR_FREQUENCIES, rtol=1e-9)


def test_builders_write_what_they_claim(tmp_path):
    """The cheap files: a header claiming 8 GiB, a few bytes after it."""
    path = fmf.write_npz(tmp_path / "big.npz", {"m": fmf.Claimed((32768, 32768), "float64")})
    assert path.stat().st_size < 2000
    header = matrix_header(path)
    assert header.shape == (32768, 32768) and header.memory == 8 * 2**30
    with pytest.raises(DesignFileError, match=r"truncated: its header declares shape"):
        load_matrix(path, max_memory=2**40)
    assert Path(fmf.files_design(tmp_path, m="big.npz")).read_text().count('"files"') == 1
