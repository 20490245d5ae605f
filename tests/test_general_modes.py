"""The general plant m q'' + (g + c) q' + (k + h) q = Q: its modal analysis
against scipy.linalg.eig of the state matrix and against closed forms
(Rayleigh and modal damping, the free-free chain, the Jeffcott rotor)."""

import json
from pathlib import Path

import control
import numpy as np
import pytest
import scipy.linalg
import scipy.sparse

from workbench import DesignFileError, GyroscopicSystem, load_design, modal_analysis
from workbench.analysis.locus import spin_rate_locus, stability_onset
from workbench.analysis.stability_map import stability_map
from workbench.cli import main
from workbench.numerics.eigen.general_modes import state_matrix
from workbench.plant.second_order import modal_damping, rayleigh_damping
from workbench.plant.synthetic import spinning_lattice

J = np.array([[0.0, 1.0], [-1.0, 0.0]])
ROTOR = Path(__file__).resolve().parents[1] / "designs" / "rotor.toml"


def _random_plant(rng, n, damped=True, circulatory=True, rigid=0, gyroscopic=True):
    x = rng.normal(size=(n, n))
    m = x @ x.T + n * np.eye(n)
    y = rng.normal(size=(n, n - rigid))
    k = y @ y.T + (0 if rigid else 1) * np.eye(n)
    g = rng.normal(size=(n, n)) if gyroscopic else np.zeros((n, n))
    g = g - g.T
    c = 0.02 * k + 0.01 * m if damped else None
    h = rng.normal(size=(n, n)) * 0.05 if circulatory else None
    if h is not None:
        h = h - h.T
    return GyroscopicSystem(m, g, k, c=c, h=h)


def _matched_error(ours, reference):
    """Largest distance of each reference eigenvalue from the nearest of ours,
    relative to the spectral radius."""
    distance = np.abs(reference[:, None] - ours[None, :]).min(axis=1)
    return float(distance.max() / np.abs(reference).max())


@pytest.mark.parametrize("n", [2, 3, 7, 40, 120])
@pytest.mark.parametrize(
    "kind", ["damped", "circulatory", "damped+circulatory", "nongyroscopic damped"]
)
def test_eigenvalues_match_the_state_matrix_and_the_form_is_block_diagonal(rng, n, kind):
    system = _random_plant(
        rng,
        n,
        damped="damped" in kind,
        circulatory="circulatory" in kind,
        gyroscopic="nongyroscopic" not in kind,
    )
    basis = modal_analysis(system)
    a = system.state_matrices("Q")[0]
    reference = scipy.linalg.eigvals(a)
    assert basis.route == "general" and basis.n == n
    assert _matched_error(basis.eigenvalues, reference) < 1e-10
    assert _matched_error(reference, basis.eigenvalues) < 1e-10
    residuals = basis.residuals()
    assert residuals.decoupling < 1e-10  # W^T A V - J, relative to the spectral radius
    assert residuals.orthonormality < 1e-10  # W^T V = I
    # the blocks: [[s, w], [-w, s]] with the eigenvalues s +- i w
    for block, pair in zip(basis.blocks, basis.block_eigenvalues, strict=True):
        assert block[0, 0] == block[1, 1] == pair[0].real
        assert block[0, 1] == -block[1, 0] == pair[0].imag


@pytest.mark.parametrize("n", [3, 8, 30])
def test_rigid_body_plants(rng, n):
    """Free plants: n - rank(k) rigid-body directions, the rest matches eig."""
    rigid = 2
    system = _random_plant(rng, n, damped=False, circulatory=False, rigid=rigid, gyroscopic=False)
    basis = modal_analysis(system)
    assert basis.rigid_body_modes == rigid == n - np.linalg.matrix_rank(system.k)
    assert basis.kinds[:rigid] == ("rigid",) * rigid
    assert np.all(basis.blocks[:rigid] == np.array([[0.0, 1.0], [0.0, 0.0]]))
    # the null space of the state matrix is spanned by the rigid blocks' position columns
    a = system.state_matrices("Q")[0]
    positions = basis.P[:, 0 : 2 * rigid : 2]
    assert np.abs(a @ positions).max() < 1e-12 * np.abs(a).max()
    assert scipy.linalg.null_space(a).shape[1] == rigid
    flexible = basis.eigenvalues[2 * rigid :]
    reference = scipy.linalg.eigvals(a)
    reference = reference[np.abs(reference) > 1e-6 * np.abs(reference).max()]
    assert _matched_error(flexible, reference) < 1e-10
    assert basis.residuals().decoupling < 1e-10


@pytest.mark.parametrize("n", [3, 8, 30, 120])
def test_damped_rigid_body_plants_decouple_to_rounding(rng, n):
    """Stiffness-proportional damping leaves the rigid-body chains; the rigid
    subspace is deflated before eig, so the flexible modes keep full accuracy
    (a plain eig of the state matrix loses about sqrt(eps) on every vector)."""
    rigid = 2
    plant = _random_plant(rng, n, damped=False, circulatory=False, rigid=rigid, gyroscopic=False)
    system = plant.replace(c=0.02 * plant.k)
    basis = modal_analysis(system)
    assert basis.kinds[:rigid] == ("rigid",) * rigid
    residuals = basis.residuals()
    assert residuals.decoupling < 1e-12 and residuals.orthonormality < 1e-12
    a = system.state_matrices("Q")[0]
    reference = scipy.linalg.eigvals(a)
    reference = reference[np.abs(reference) > 1e-6 * np.abs(reference).max()]
    assert _matched_error(basis.eigenvalues[2 * rigid :], reference) < 1e-10


def test_modal_statespace_is_the_plant(rng):
    system = _random_plant(rng, 5)
    basis = modal_analysis(system)
    modal, coupled = basis.to_statespace(), system.to_statespace()
    # same transfer function from Q to x: compare at a few frequencies
    for s in (0.3j, 1.7j, 0.5 + 2.0j):
        assert np.allclose(modal(s), coupled(s), rtol=1e-10, atol=1e-12)
    a_modal = modal.A
    off = a_modal - scipy.linalg.block_diag(*basis.blocks)
    assert np.abs(off).max() == 0.0
    x = rng.normal(size=2 * system.n)
    assert np.allclose(basis.to_physical(basis.to_modal(x)), x, rtol=1e-12, atol=1e-12)


def test_rayleigh_and_modal_damping_poles_in_closed_form():
    m = np.diag([2.0, 1.0, 3.0])
    k = np.array([[6.0, -2.0, 0.0], [-2.0, 4.0, -1.0], [0.0, -1.0, 5.0]])
    squares, _ = scipy.linalg.eigh(k, m)
    w = np.sqrt(squares)
    for c, zeta in (
        (rayleigh_damping(m, k, 0.05, 0.01), 0.05 / (2 * w) + 0.01 * w / 2),
        (modal_damping(m, k, np.array([0.01, 0.05, 0.2])), np.array([0.01, 0.05, 0.2])),
    ):
        basis = modal_analysis(GyroscopicSystem(m, np.zeros((3, 3)), k, c=c))
        expected = -zeta * w + 1j * w * np.sqrt(1 - zeta**2)
        assert np.allclose(basis.block_eigenvalues[:, 0], expected, rtol=1e-12, atol=0)
        assert np.allclose(basis.damping_ratios, zeta, rtol=1e-12, atol=0)
        assert np.allclose(basis.frequencies, w, rtol=1e-12, atol=0)


def test_free_free_chain_jordan_block_and_closed_form_frequency():
    m1, m2, k = 1.0, 2.0, 3.0
    system = GyroscopicSystem(
        np.diag([m1, m2]), np.zeros((2, 2)), k * np.array([[1.0, -1.0], [-1.0, 1.0]])
    )
    basis = modal_analysis(system)
    assert basis.kinds == ("rigid", "oscillatory")
    assert np.array_equal(basis.blocks[0], [[0.0, 1.0], [0.0, 0.0]])
    assert np.array_equal(basis.eigenvalues[:2], [0, 0])
    expected = np.sqrt(k * (1 / m1 + 1 / m2))
    assert basis.damped_frequencies[1] == pytest.approx(expected, rel=1e-12)
    # the rigid block's columns: position along r = (1, 1) / sqrt(m1 + m2), then its velocity
    r = np.ones(2) / np.sqrt(m1 + m2)
    assert np.allclose(np.abs(basis.P[2:, 0]), r, rtol=1e-12)
    assert np.allclose(np.abs(basis.P[:2, 1]), r, rtol=1e-12)


def test_spinning_free_body_nutates():
    """k = 0 with gyroscopic coupling: two rigid-body directions whose zero
    eigenvalues have no Jordan chain, and an oscillatory nutation."""
    spin = 2.0
    system = GyroscopicSystem(np.eye(2), spin * J, np.zeros((2, 2)))
    basis = modal_analysis(system)
    assert basis.rigid_body_modes == 2
    assert basis.kinds == ("real", "oscillatory")
    assert np.array_equal(basis.blocks[0], np.zeros((2, 2)))
    assert basis.damped_frequencies[1] == pytest.approx(spin, rel=1e-14)


def test_from_second_order_splits_the_exported_matrices():
    m = np.diag([1.0, 1.0])
    c_bearing, g_unit, spin = np.diag([0.3, 0.5]), J * 0.2, 100.0
    k_bearing = np.array([[400.0, 30.0], [-10.0, 500.0]])  # k_xy != k_yx
    system = GyroscopicSystem.from_second_order(m, c_bearing + spin * g_unit, k_bearing)
    assert np.array_equal(system.c, c_bearing)
    assert np.array_equal(system.g, spin * g_unit)
    assert np.array_equal(system.k, np.array([[400.0, 10.0], [10.0, 500.0]]))
    assert np.array_equal(system.h, np.array([[0.0, 20.0], [-20.0, 0.0]]))
    assert np.array_equal(system.velocity_matrix, c_bearing + spin * g_unit)
    assert np.array_equal(system.stiffness_matrix, k_bearing)


def test_undamped_plants_keep_the_conservative_route_bit_for_bit(rng):
    x = rng.normal(size=(4, 4))
    m, k = x @ x.T + 4 * np.eye(4), np.diag([1.0, 2.0, 3.0, 4.0])
    g = rng.normal(size=(4, 4))
    g = g - g.T
    plain = modal_analysis(GyroscopicSystem(m, g, k))
    zeros = modal_analysis(GyroscopicSystem(m, g, k, c=np.zeros((4, 4)), h=np.zeros((4, 4))))
    assert zeros.route == plain.route == "gyroscopic"
    assert np.array_equal(zeros.P, plain.P) and np.array_equal(zeros.frequencies, plain.frequencies)


def test_jeffcott_rotor_onset_of_instability():
    """Internal damping c_i and external c_e: whirl is unstable above
    w_n (1 + c_e / c_i)."""
    m, k, c_e, c_i = 2.0, 800.0, 0.8, 0.5

    def at(rate):
        return GyroscopicSystem(
            m * np.eye(2),
            np.zeros((2, 2)),
            k * np.eye(2),
            c=(c_e + c_i) * np.eye(2),
            h=c_i * rate * J,
        )

    expected = np.sqrt(k / m) * (1 + c_e / c_i)
    locus = spin_rate_locus(at, np.linspace(0.0, 61.0, 17))  # 52 is no grid point
    assert locus.onset == pytest.approx(expected, rel=1e-8)
    assert "unstable from" in repr(locus)
    assert spin_rate_locus(at, np.linspace(0.0, 40.0, 5)).onset is None


def test_cross_coupled_stiffness_is_unstable_exactly_above_c_wn():
    m, k, c = 1.0, 400.0, 0.3
    wn = np.sqrt(k / m)
    for factor, unstable in ((1 - 1e-6, False), (1 + 1e-6, True)):
        system = GyroscopicSystem(
            m * np.eye(2), np.zeros((2, 2)), k * np.eye(2), c=c * np.eye(2), h=factor * c * wn * J
        )
        assert bool(modal_analysis(system).eigenvalues.real.max() > 0) is unstable


def test_onset_of_an_undamped_plant_is_none():
    def poles(rate):
        return np.array([1j * (1 + rate), -1j * (1 + rate)])

    assert stability_onset(poles, np.linspace(0, 10, 11)) is None


def test_general_state_matrix_kernel_matches_python_control():
    rng = np.random.default_rng(3)
    system = _random_plant(rng, 4)
    a = state_matrix(np.asarray(system.m), system.velocity_matrix, system.stiffness_matrix)
    assert np.allclose(
        np.sort_complex(control.poles(system.to_statespace())),
        np.sort_complex(np.linalg.eigvals(a)),
        rtol=1e-10,
    )


JEFFCOTT = """
name = "jeffcott"
description = "a Jeffcott rotor with internal damping"
[plant]
model = "matrices"
coordinates = ["x", "y"]
m = [[2.0, 0.0], [0.0, 2.0]]
g = [[0.0, 0.0], [0.0, 0.0]]
k = [[800.0, 0.0], [0.0, 800.0]]
c = [[1.3, 0.0], [0.0, 1.3]]
h_per_rate = [[0.0, 0.5], [-0.5, 0.0]]
spin_rate = 30.0
"""


def test_design_file_with_damping_and_spin_dependent_circulatory_forces(tmp_path):
    path = tmp_path / "jeffcott.toml"
    path.write_text(JEFFCOTT)
    design = load_design(path)
    assert design.plant.spin_rate == 30.0
    assert np.array_equal(design.system().h, 30.0 * 0.5 * J)
    assert np.array_equal(design.system(spin_rate=10.0).h, 5.0 * J)
    locus = spin_rate_locus(lambda rate: design.system(spin_rate=rate), np.linspace(0, 100, 21))
    assert locus.onset == pytest.approx(20.0 * (1 + 0.8 / 0.5), rel=1e-8)


@pytest.mark.parametrize(
    ("damping", "zeta"),
    [("ratio = 0.02", [0.02, 0.02]), ("ratio = [0.01, 0.05]", [0.01, 0.05])],
)
def test_design_file_modal_damping_ratios(tmp_path, damping, zeta):
    text = JEFFCOTT.replace("c = [[1.3, 0.0], [0.0, 1.3]]\n", "").replace(
        "h_per_rate = [[0.0, 0.5], [-0.5, 0.0]]\nspin_rate = 30.0\n",
        "k = [[400.0, 0.0], [0.0, 900.0]]\n[plant.damping]\n" + damping + "\n",
    )
    text = text.replace("k = [[800.0, 0.0], [0.0, 800.0]]\n", "")
    path = tmp_path / "damped.toml"
    path.write_text(text)
    basis = load_design(path).modes()
    assert np.allclose(basis.damping_ratios, zeta, rtol=1e-12, atol=0)


@pytest.mark.parametrize(
    ("edit", "key"),
    [
        ("[plant.damping]\nratio = 1.5\n", r"plant\.damping\.ratio: expected ratios in \[0, 1\)"),
        ("[plant.damping]\nalpha = -1.0\n", r"plant\.damping\.alpha: expected a nonnegative"),
        ("[plant.damping]\nratio = 0.1\nbeta = 0.1\n", r"plant\.damping: give ratio or alpha"),
    ],
)
def test_design_file_damping_errors_name_the_key(tmp_path, edit, key):
    text = JEFFCOTT.replace("c = [[1.3, 0.0], [0.0, 1.3]]\n", "") + edit
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(DesignFileError, match=key):
        load_design(path)


def test_per_rate_matrices_need_a_spin_rate(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(JEFFCOTT.replace("spin_rate = 30.0\n", ""))
    with pytest.raises(DesignFileError, match=r"plant\.spin_rate: h_per_rate .*give the spin_rate"):
        load_design(path)


def test_stability_map_follows_whirl_and_finds_the_onset(tmp_path):
    path = tmp_path / "jeffcott.toml"
    path.write_text(JEFFCOTT)
    design = load_design(path)
    result = stability_map(lambda rate: design.system(spin_rate=rate), np.linspace(0, 101, 26))
    assert result.onset == pytest.approx(52.0, rel=1e-8)
    # two whirl branches of one damped frequency: one loses damping linearly in the spin
    # rate (zeta = (c - c_i Omega / w_n) / (2 m w_n) to first order), the other gains it
    zeta = result.damping_ratios
    losing = int(np.argmin(zeta[-1]))  # the branches are equal at rest: either may be it
    assert np.all(np.diff(zeta[:, losing]) < 0) and np.all(np.diff(zeta[:, 1 - losing]) > 0)
    unstable = result.spin_rates[zeta[:, losing] < 0]
    assert unstable.min() > 52.0 and result.spin_rates[zeta[:, losing] >= 0].max() < 52.0
    # the log decrement against its definition
    assert np.allclose(result.log_decrements, 2 * np.pi * zeta / np.sqrt(1 - zeta**2))
    assert "unstable from 52" in repr(result)


def test_campbell_command(tmp_path, capsys):
    path = tmp_path / "jeffcott.toml"
    path.write_text(JEFFCOTT)
    assert main(["campbell", str(path), "--range", "0", "100", "--points", "11", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["onset"] == pytest.approx(52.0, rel=1e-8)
    assert len(record["spin_rates"]) == 11 and len(record["damping_ratios"][0]) == 2
    assert main(["campbell", str(path)]) == 0  # default range: 0.25 to 2 times 30 rad/s
    out = capsys.readouterr().out
    assert "unstable from 52 rad/s" in out
    assert main(["campbell", str(ROTOR)]) == 2
    assert "no spin rate to vary" in capsys.readouterr().err


def _damped_lattice(rows, cols):
    lattice = spinning_lattice(rows, cols)
    n = lattice.n
    j = scipy.sparse.kron(scipy.sparse.eye(n // 2), scipy.sparse.csr_array(J), format="csr")
    return GyroscopicSystem(
        lattice.m, lattice.g, lattice.k, c=0.001 * lattice.k + 0.02 * lattice.m, h=0.5 * j
    )


def test_sparse_damped_lowest_modes_by_shift_invert():
    system = _damped_lattice(11, 11)  # n = 242: the sparse route for a few modes
    assert system.is_sparse and not system.is_conservative
    sparse = modal_analysis(system, count=6)
    dense = modal_analysis(system.dense(), count=6)
    assert sparse.route == "general sparse" and dense.route == "general"
    scale = np.abs(dense.eigenvalues).max()
    assert np.abs(sparse.eigenvalues - dense.eigenvalues).max() < 1e-10 * scale
    residuals = sparse.residuals()
    assert residuals.orthonormality < 1e-10 and residuals.decoupling < 1e-10
    assert sparse.pair_residuals().max() < 1e-12
    # the truncated dense basis: W^T V = I on the kept blocks
    assert dense.residuals().orthonormality < 1e-12
    x = np.random.default_rng(0).normal(size=2 * system.n)
    # projecting twice changes nothing: V W^T is a projector
    once = sparse.to_physical(sparse.to_modal(x))
    assert np.allclose(sparse.to_physical(sparse.to_modal(once)), once, rtol=1e-9, atol=1e-12)


def test_report_of_a_damped_spinning_plant_states_its_onset(tmp_path, capsys):
    path = tmp_path / "jeffcott.toml"
    path.write_text(JEFFCOTT)
    assert main(["report", str(path), "--out", str(tmp_path / "r")]) == 0
    text = (tmp_path / "r" / "report.md").read_text()
    assert "the open loop is unstable from 52 rad/s" in text
    figures = {item.name for item in (tmp_path / "r" / "figures").iterdir()}
    # the stability map beside the Campbell diagram; no modal damping locus on the general blocks
    assert figures == {"campbell.png", "stability_map.png"}
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summary["onset_of_instability"] == pytest.approx(52.0, rel=1e-8)
    free = tmp_path / "free.toml"
    free.write_text(
        JEFFCOTT.replace("k = [[800.0, 0.0], [0.0, 800.0]]", "k = [[3.0, -3.0], [-3.0, 3.0]]")
        .replace("c = [[1.3, 0.0], [0.0, 1.3]]\n", "")
        .replace("h_per_rate = [[0.0, 0.5], [-0.5, 0.0]]\nspin_rate = 30.0\n", "")
    )
    assert main(["report", str(free), "--out", str(tmp_path / "f")]) == 0
    assert "rigid" in (tmp_path / "f" / "report.md").read_text()
