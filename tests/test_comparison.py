"""The modal-against-coupled comparison, its design-file tables and `workbench compare`."""

import json

import control
import numpy as np
import pytest
import scipy.integrate
from conftest import PAPER_DESIGN, ROOT

from workbench import DesignFileError, load_design
from workbench.analysis.comparison import compare
from workbench.cli import main

SMALL_DESIGN = ROOT / "designs" / "dual_spin_actuators.toml"


@pytest.fixture(scope="module")
def comparison():
    return compare(load_design(PAPER_DESIGN))


def test_one_row_per_design(comparison):
    table = comparison.to_pandas()
    assert list(table.index) == [
        "modal_proportional",
        "modal_relay",
        "modal_proportional_observer",
        "modal_relay_observer",
        "lqr",
        "pole_placement",
        "pole_placement_observer",
    ]
    for column in (
        "settling time [s]",
        "control energy",
        "fuel",
        "peak force / limit",
        "switches",
        "max real part",
        "realization residual",
        "spillover",
        "max Re, spin rate error +0.1",
        "max Re, reduced design",
    ):
        assert column in table.columns
    linear = table[table["law"] == "linear"]
    assert (linear["max real part"] < 0).all()  # every linear design stable
    assert (table.loc[["modal_relay", "modal_relay_observer"], "switches"] > 0).all()
    assert (linear["switches"] == 0).all()
    # the pole placement is at the modal law's poles: Re = -rate / 2
    assert table.loc["pole_placement", "max real part"] == pytest.approx(-0.2, abs=1e-9)


def test_metrics_match_their_definitions(comparison):
    """Energy and fuel recomputed from the stored response; settling is the
    last exit from the band."""
    design = load_design(PAPER_DESIGN)
    response = comparison.responses["lqr"]
    row = comparison.metrics.loc["lqr"]
    # python-control's simulation on a grid 100 times finer than the output's
    loop = comparison.designs["lqr"].closed_loop
    times = np.linspace(0.0, design.simulation.duration, 300_001)
    fine = control.initial_response(loop, times, design.simulation.initial_state)
    forces = fine.outputs[16:]
    energy = scipy.integrate.trapezoid((forces**2).sum(axis=0), times)
    fuel = scipy.integrate.trapezoid(np.abs(forces).sum(axis=0), times)
    assert row["control energy"] == pytest.approx(energy, rel=1e-7)
    assert row["fuel"] == pytest.approx(fuel, rel=1e-6)
    modes = comparison.designs["modal_proportional"].modes
    w = modes.P.T @ modes.system.M @ fine.outputs[:16]
    amplitude = np.hypot(w[0::2], w[1::2]).max(axis=0)
    last_outside = times[np.flatnonzero(amplitude > design.comparison.band)[-1]]
    assert row["settling time [s]"] == pytest.approx(last_outside, abs=times[1] + 1e-9)
    coarse = np.hypot(response.w[0::2], response.w[1::2]).max(axis=0)
    assert (coarse[response.time >= row["settling time [s]"]] <= design.comparison.band).all()


def test_linear_runs_agree_with_python_control(comparison):
    """Exact propagation against control.initial_response on the same loop."""
    design = load_design(PAPER_DESIGN)
    item = comparison.designs["pole_placement_observer"]
    times = np.linspace(0, 5, 501)
    trajectory = item.respond(design.simulation.initial_state, times, band=1e-3)
    outputs = np.vstack([trajectory.x, trajectory.forces])
    state0 = np.zeros(item.closed_loop.nstates)
    state0[:16] = design.simulation.initial_state
    reference = control.initial_response(item.closed_loop, times, state0)
    scale = np.abs(reference.outputs).max()
    np.testing.assert_allclose(outputs, reference.outputs, atol=1e-9 * scale)


@pytest.mark.parametrize("name", ["modal_relay", "modal_relay_observer"])
def test_sampled_relay_agrees_with_python_control(comparison, name):
    """The exact sampled route against python-control's discrete interconnection."""
    design = load_design(PAPER_DESIGN)
    item = comparison.designs[name]
    dt, steps = comparison.spec.sample_time, 800
    x, forces, _ = item.sampled_response(design.simulation.initial_state, dt, steps)
    loop = item.sampled_closed_loop(dt)
    state0 = np.zeros(loop.nstates)
    state0[:16] = design.simulation.initial_state
    reference = control.input_output_response(loop, np.arange(steps + 1) * dt, 0, state0)
    np.testing.assert_allclose(x, reference.outputs[:16], atol=1e-12, rtol=1e-9)
    np.testing.assert_allclose(forces, reference.outputs[16:], atol=1e-12, rtol=1e-9)


def test_spin_rate_robustness_at_zero_error_is_the_nominal_loop(comparison):
    robustness = comparison.robustness
    assert set(robustness["design"]) == {
        "modal_proportional",
        "modal_proportional_observer",
        "lqr",
        "pole_placement",
        "pole_placement_observer",
    }
    design = load_design(PAPER_DESIGN)
    item = comparison.designs["lqr"]
    nominal = item.closed_loop_on(design.system(spin_rate=design.spin_rate))
    assert np.linalg.eigvals(nominal.A).real.max() == pytest.approx(
        comparison.metrics.loc["lqr", "max real part"], abs=1e-12
    )
    assert len(robustness) == 5 * design.comparison.spin_rate_errors.size


def test_reduced_designs_spill_over_only_through_observation(comparison):
    """Designs on modes 1-5 read through the modal filter leave modes 6-8 on
    the imaginary axis (control spillover alone cannot move them); through a
    reduced observer the full loop goes unstable (observation spillover)."""
    reduced = comparison.reduced.set_index("design")
    assert (reduced["max Re, reduced design"].abs() < 1e-9).all()
    assert (reduced["max Re, reduced design + reduced observer"] > 0).all()


def test_small_actuator_set_runs(capsys):
    status = main(["compare", str(SMALL_DESIGN), "--json"])
    out, err = capsys.readouterr()
    assert status == 0
    records = json.loads(out)
    assert [r["design"] for r in records][:2] == ["modal_proportional", "modal_relay"]
    lqr = next(r for r in records if r["design"] == "lqr")
    assert lqr["max real part"] < 0
    modal = records[0]
    assert modal["realization residual"] > 0.5  # four actuators for eight modes


def test_compare_text(capsys):
    status = main(["compare", str(PAPER_DESIGN)])
    out, _ = capsys.readouterr()
    assert status == 0
    assert "7 designs through 8 actuators (T_theta1, T_theta2" in out
    assert "Realization of a unit Z_r force" in out


def test_compare_needs_actuators(tmp_path, capsys):
    text = PAPER_DESIGN.read_text()
    trimmed = text[: text.index("# Physical actuators")]
    file = tmp_path / "no_actuators.toml"
    file.write_text(trimmed)
    status = main(["compare", str(file)])
    _, err = capsys.readouterr()
    assert status == 2
    assert err.count("\n") == 1
    assert "the comparison needs an [actuators] table; the design has none" in err


@pytest.mark.parametrize(
    "replace, message",
    [
        (
            "influence = { theta1 = 1.0 }",
            "influence = { phi = 1.0 }",
        ),
        ("limit = 0.5", "limit = -0.5"),
        ("designed_modes = 5", "designed_modes = 9"),
        ("control_weight = 1.0 ", "control_weight = [1.0, 2.0] "),
        ("designed_modes = 5 ", "designed_modes = 5\nsample_time = 0.004 "),
    ],
)
def test_bad_actuator_and_comparison_tables(tmp_path, replace, message):
    text = PAPER_DESIGN.read_text().replace(replace, message, 1)
    file = tmp_path / "bad.toml"
    file.write_text(text)
    with pytest.raises(DesignFileError, match=r"(actuators|comparison)\."):
        load_design(file)
