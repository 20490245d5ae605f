"""Optimal modal control (IMSC, workbench.laws.imsc): each mode's own LQR.

The closed-form 2 x 2 Riccati solutions against `control.lqr` on each pair
and on the whole decoupled modal plant, the optimal cost against a Lyapunov
equation, the exact route against python-control's, and the law through
every command that takes a law from the registry (compare, report,
simulate --law, a study).
"""

import json

import control
import numpy as np
import pytest
import scipy.linalg
from conftest import PAPER_DESIGN, ROOT

import workbench as wb
from workbench.cli import main
from workbench.laws.modal import pair_blocks
from workbench.laws.registry import LAWS
from workbench.simulation.simulator import PYTHON_CONTROL_RESOLUTION

ROTOR = ROOT / "designs" / "rotor_optimal.toml"
STUDY = ROOT / "designs" / "studies" / "rotor_optimal_weights.toml"


@pytest.fixture(scope="module")
def paper_modes():
    return wb.load_design(PAPER_DESIGN).modes()


def _weights(n, rng):
    return rng.uniform(0.1, 10.0, n), rng.uniform(0.05, 5.0, n)


def test_the_law_is_registered_by_its_kind():
    assert LAWS["imsc"] is wb.OptimalModalControl
    assert wb.OptimalModalControl.is_linear and wb.OptimalModalControl.name == "optimal"


def test_each_pair_gain_is_control_lqr_on_its_block(paper_modes):
    rng = np.random.default_rng(0)
    frequencies = paper_modes.frequencies
    q, rho = _weights(frequencies.size, rng)
    law = wb.OptimalModalControl(q, rho)
    riccati, gains = law.riccati(frequencies), law.pair_gains(frequencies)
    for r, w in enumerate(frequencies):
        a = np.array([[0.0, w], [-w, 0.0]])
        b = np.array([[0.0], [1.0]])
        expected, solution, _ = control.lqr(a, b, q[r] * np.eye(2), rho[r])
        np.testing.assert_allclose(gains[r], np.ravel(expected), rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(riccati[r], solution, rtol=1e-10, atol=1e-12)


def test_the_gain_is_control_lqr_on_the_decoupled_modal_plant(paper_modes):
    """The modal plant w' = A w + B_Z Z with block-diagonal weights: its LQR
    splits by pairs into the law's gains."""
    rng = np.random.default_rng(1)
    n, frequencies = paper_modes.n, paper_modes.frequencies
    q, rho = _weights(n, rng)
    law = wb.OptimalModalControl(q, rho)
    inputs = np.zeros((2 * n, n))
    inputs[2 * np.arange(n) + 1, np.arange(n)] = 1.0  # the Z_r channels
    expected, _, _ = control.lqr(
        paper_modes.A, inputs, np.kron(np.diag(q), np.eye(2)), np.diag(rho)
    )
    gain = law.linear_gain(frequencies)
    np.testing.assert_allclose(-gain[1::2], expected, rtol=1e-10, atol=1e-10)
    assert not np.any(gain[0::2])  # Y_r = 0, as the paper's laws
    closed = paper_modes.A + gain
    np.testing.assert_allclose(
        np.sort_complex(np.linalg.eigvals(closed)),
        np.sort_complex(law.poles(frequencies)),
        rtol=1e-10,
    )
    assert np.linalg.eigvals(closed).real.max() < 0


def test_the_optimal_cost_solves_the_closed_loop_lyapunov_equation(paper_modes):
    """J = w0^T P w0 against (A - B K)^T X + X (A - B K) + Q + K^T R K = 0."""
    rng = np.random.default_rng(2)
    n, frequencies = paper_modes.n, paper_modes.frequencies
    q, rho = _weights(n, rng)
    law = wb.OptimalModalControl(q, rho)
    gain = law.linear_gain(frequencies)
    closed = paper_modes.A + gain
    weight = np.kron(np.diag(q), np.eye(2)) + gain[1::2].T @ np.diag(rho) @ gain[1::2]
    x = scipy.linalg.solve_continuous_lyapunov(closed.T, -weight)
    w0 = rng.normal(size=2 * n)
    assert law.cost(frequencies, w0) == pytest.approx(w0 @ x @ w0, rel=1e-10)


def test_a_zero_state_weight_leaves_a_mode_alone_and_weights_are_checked():
    law = wb.OptimalModalControl([0.0, 2.0], 1.0)
    gains = law.pair_gains([3.0, 5.0])
    assert not np.any(gains[0]) and np.all(gains[1] > 0)
    blocks = pair_blocks([3.0, 5.0], law.linear_gain([3.0, 5.0]))
    np.testing.assert_array_equal(blocks[0], [[0.0, 3.0], [-3.0, 0.0]])
    with pytest.raises(ValueError, match="control_weights must be positive"):
        wb.OptimalModalControl(1.0, 0.0)
    with pytest.raises(ValueError, match="state_weights must be nonnegative"):
        wb.OptimalModalControl(-1.0, 1.0)


def test_exact_route_meets_python_control(paper_modes):
    law = wb.OptimalModalControl(0.5, 2.0)
    loop = wb.closed_loop(paper_modes, law)
    x0 = np.zeros(2 * paper_modes.n)
    x0[2] = 0.02
    times = np.linspace(0.0, 20.0, 201)
    exact = wb.simulate(loop, x0, times, band=1e-3)
    other = wb.simulate(loop, x0, times, band=1e-3, method="python-control")
    scale = np.abs(exact.w).max()
    np.testing.assert_allclose(other.w, exact.w, atol=1e-8 * scale)
    columns = ["fuel", "energy"]
    np.testing.assert_allclose(
        other.metrics[columns].to_numpy(), exact.metrics[columns].to_numpy(), rtol=2e-4
    )
    # python-control's settling is on its internal grid: within one step of it
    step = PYTHON_CONTROL_RESOLUTION / law.fastest_rate(paper_modes.frequencies)
    np.testing.assert_allclose(
        other.metrics["time_in_band [s]"], exact.metrics["time_in_band [s]"], atol=1.01 * step
    )
    # the exact route's energy is the Z part of the cost's integral
    assert exact.run.energy == pytest.approx(exact.metrics["energy"].sum(), rel=1e-12)


def test_the_design_file_kind_and_its_checks(tmp_path):
    design = wb.load_design(ROTOR)
    law = design.law("optimal")
    assert isinstance(law, wb.OptimalModalControl)
    text = ROTOR.read_text().replace("control_weights = 1.0", "control_weights = 0.0")
    (tmp_path / "bad.toml").write_text(text)
    with pytest.raises(wb.DesignFileError, match=r"laws.optimal.control_weights: expected pos"):
        wb.load_design(tmp_path / "bad.toml")
    text = ROTOR.read_text().replace("control_weights = 1.0", "rates = 1.0")
    (tmp_path / "wrong.toml").write_text(text)
    with pytest.raises(wb.DesignFileError, match=r"laws.optimal: unknown key\(s\): rates"):
        wb.load_design(tmp_path / "wrong.toml")


def test_compare_realizes_the_law_with_and_without_the_observer():
    comparison = wb.compare(wb.load_design(ROTOR))
    names = list(comparison.designs)
    assert names[:3] == ["modal_proportional", "modal_relay", "modal_optimal"]
    assert "modal_optimal_observer" in names
    item = comparison.designs["modal_optimal"]
    assert item.is_linear and item.describe().startswith("optimal modal control")
    np.testing.assert_allclose(
        np.sort_complex(item.poles),
        np.sort_complex(np.linalg.eigvals(item.closed_loop_matrix_on(item.system))),
        rtol=1e-9,
    )
    assert comparison.value("modal_optimal", "max_real_part") < 0
    assert np.isfinite(comparison.value("modal_optimal", "settling_time"))


def test_simulate_report_and_a_study_through_the_command_line(tmp_path, capsys):
    assert main(["simulate", str(ROTOR), "--law", "optimal", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["law"] == "optimal" and all(mode["settled"] for mode in record["modes"])
    out = tmp_path / "report"
    assert main(["report", str(ROTOR), "--out", str(out), "--quiet"]) == 0
    capsys.readouterr()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["designs"]["modal_optimal"]["settled"] is True
    assert "optimal modal control" in (out / "report.md").read_text()
    store = tmp_path / "store.sqlite"
    assert main(["study", str(STUDY), "--store", str(store), "--workers", "0", "--json"]) == 0
    run = json.loads(capsys.readouterr().out)
    assert run["done"] == run["cases"] == 9 and run["failed"] == 0
