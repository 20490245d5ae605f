"""Modal laws, the observer and the coupled comparators on general plants.

Damped (``c``), circulatory (``h``) and free (``k`` singular) plants: the
modal laws act on the general route's 2 x 2 blocks (`ModalBasis.blocks`),
checked against the eigenvalues of the interconnected python-control
systems and against python-control's simulation.
"""

from pathlib import Path

import control
import numpy as np
import pytest
import scipy.linalg

from workbench import (
    Actuators,
    GyroscopicSystem,
    ModalDamping,
    OptimalModalControl,
    RelayControl,
    closed_loop,
    design_lqr,
    design_observer,
    design_pole_placement,
    modal_analysis,
    realize,
    simulate,
)
from workbench.laws.modal import plant_blocks
from workbench.runs import METRICS

DESIGNS = Path(__file__).resolve().parent.parent / "designs"


def _damped_gyroscopic():
    m = np.diag([1.0, 2.0, 1.5])
    k = np.array([[4.0, -1.0, 0.0], [-1.0, 3.0, -1.0], [0.0, -1.0, 2.0]])
    g = np.array([[0.0, 0.5, 0.0], [-0.5, 0.0, 0.2], [0.0, -0.2, 0.0]])
    h = 0.03 * np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    return GyroscopicSystem(m, g, k, c=0.02 * k + 0.01 * m, h=h)


def _free_chain():
    """A free-free chain of three masses with light stiffness-proportional damping."""
    m = np.diag([2.0, 1.0, 1.0])
    k = 5.0 * np.array([[2.0, -1.0, -1.0], [-1.0, 1.0, 0.0], [-1.0, 0.0, 1.0]])
    return GyroscopicSystem(m, np.zeros((3, 3)), k, c=0.01 * k)


def _sorted(values):
    values = np.asarray(values, dtype=complex)
    return values[np.lexsort((values.imag.round(6), values.real.round(6)))]


@pytest.mark.parametrize("plant", ["modal", "coupled"])
@pytest.mark.parametrize(
    "law", [ModalDamping(0.3), OptimalModalControl(2.0, 0.5)], ids=["damping", "imsc"]
)
def test_linear_modal_laws_on_general_blocks(plant, law):
    modes = modal_analysis(_damped_gyroscopic())
    assert not modes.is_conservative
    loop = closed_loop(modes, law, plant=plant)
    predicted = law.poles(modes.frequencies, blocks=modes.blocks)
    achieved = np.linalg.eigvals(np.asarray(loop.system.A))
    scale = np.abs(predicted).max()
    assert np.abs(_sorted(predicted) - _sorted(achieved)).max() < 1e-10 * scale


def test_proportional_damping_adds_its_rate_to_each_blocks_decay():
    modes = modal_analysis(_damped_gyroscopic())
    rate = 0.3
    poles = ModalDamping(rate).poles(modes.frequencies, blocks=modes.blocks).reshape(-1, 2)
    open_loop = modes.block_eigenvalues
    # the trace of each block falls by the rate: the sum of its eigenvalues
    assert np.allclose(poles.sum(axis=1).real, open_loop.sum(axis=1).real - rate, atol=1e-13)


def test_imsc_on_general_blocks_is_each_blocks_lqr():
    modes = modal_analysis(_free_chain())
    law = OptimalModalControl(3.0, 0.7)
    gain = law.linear_gain(modes.frequencies, blocks=modes.blocks)
    for r, block in enumerate(plant_blocks(modes.frequencies, modes.blocks)):
        k, _, _ = control.lqr(block, [[0.0], [1.0]], 3.0 * np.eye(2), [[0.7]])
        assert np.allclose(-gain[2 * r + 1, 2 * r : 2 * r + 2], np.asarray(k)[0], rtol=1e-10)


def test_exact_route_agrees_with_python_control_on_a_damped_plant():
    system = _damped_gyroscopic()
    modes = modal_analysis(system)
    x0 = np.r_[np.zeros(3), 0.1, 0.0, -0.05]
    times = np.linspace(0.0, 20.0, 401)
    loop = closed_loop(modes, ModalDamping(0.3))
    exact = simulate(loop, x0, times, band=1e-2)
    reference = simulate(loop, x0, times, band=1e-2, method="python-control")
    assert np.abs(exact.x - reference.x).max() < 1e-8 * np.abs(exact.x).max()
    settle = exact.metrics["time_in_band [s]"].to_numpy()
    assert np.all(np.isfinite(settle))
    # python-control's settling is read on its grid: within one of its steps
    assert np.abs(settle - reference.metrics["time_in_band [s]"].to_numpy()).max() < 0.05


def test_decoupled_observer_on_a_damped_plant():
    system = _damped_gyroscopic()
    modes = modal_analysis(system)
    poles = [complex(-1.0, s * w) for w in modes.damped_frequencies for s in (1, -1)]
    observer = design_observer(modes, system.coordinates, poles)
    achieved = np.linalg.eigvals(observer.A0)
    assert np.abs(_sorted(achieved) - _sorted(poles)).max() < 1e-9
    # A0 = (I - B0 C) A with the block-diagonal damped A (sigma != 0)
    assert np.allclose(observer.A0, (np.eye(6) - observer.B0 @ observer.C) @ modes.A, atol=1e-12)
    with pytest.raises(ValueError, match="method='modal'.*'place' or 'sylvester'"):
        design_observer(modes, system.coordinates, poles, method="modal")


def test_rigid_body_displacement_is_unobservable_from_rates():
    modes = modal_analysis(_free_chain())
    poles = [complex(-1.0, s * w) for w in (0.5, 2.0, 3.0) for s in (1, -1)]
    with pytest.raises(Exception, match="unobservable: mode 1"):
        design_observer(modes, ["q1", "q2", "q3"], poles)


def test_coupled_comparators_and_realization_on_a_free_plant():
    system = _free_chain()
    modes = modal_analysis(system)
    assert modes.kinds[0] == "rigid"
    actuators = Actuators(["F1", "F2"], np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]))
    lqr = design_lqr(system, actuators, modes=modes)
    assert lqr.poles.real.max() < 0
    # the Riccati solution in the energy weight (k raised on the rigid mode)
    a, _ = system.state_matrices("Q")
    b = actuators.input_matrix(system)
    k, _, _ = control.lqr(a, b, system.energy_matrix, np.eye(2))
    assert np.allclose(lqr.gain, k, rtol=1e-8, atol=1e-10)
    requested = [complex(-0.5, s * w) for w in (0.3, 1.0, 2.0) for s in (1, -1)]
    placement = design_pole_placement(system, actuators, requested, modes=modes)
    assert np.abs(_sorted(placement.poles) - _sorted(requested)).max() < 1e-8
    realized = realize(modes, actuators, OptimalModalControl(1.0, 1.0))
    closed = np.linalg.eigvals(realized.closed_loop_matrix_on(system))
    assert closed.real.max() < 0  # the attitude too: IMSC acts on the Jordan block


def test_energy_matrix_keeps_the_flexible_modes_energy():
    system = _free_chain()
    energy = system.energy_matrix
    values, shapes = scipy.linalg.eigh(system.k, system.m)
    flexible = shapes[:, 1:]
    k_e = energy[3:, 3:]
    assert np.allclose(flexible.T @ k_e @ flexible, flexible.T @ system.k @ flexible, atol=1e-12)
    assert np.linalg.eigvalsh(k_e).min() > 0
    conservative = GyroscopicSystem(system.m, system.g, system.k + np.eye(3))
    assert np.array_equal(conservative.energy_matrix, conservative.M)


def test_relay_refuses_an_overdamped_mode():
    system = GyroscopicSystem(np.eye(1), np.zeros((1, 1)), np.eye(1), c=3.0 * np.eye(1))
    modes = modal_analysis(system)
    assert modes.kinds == ("real",)
    with pytest.raises(ValueError, match="two real eigenvalues.*gain 0"):
        RelayControl(0.1, 0.01).forces(modes.frequencies, np.ones(2), blocks=modes.blocks)


def _two_mass_chain(damping=0.0):
    m1, m2, spring = 2.0, 1.0, 3.0
    k = spring * np.array([[1.0, -1.0], [-1.0, 1.0]])
    c = damping * k if damping else None
    return GyroscopicSystem(np.diag([m1, m2]), np.zeros((2, 2)), k, c=c), m1, m2, spring


def test_free_free_chain_has_one_jordan_block_and_its_pair():
    system, m1, m2, spring = _two_mass_chain()
    modes = modal_analysis(system)
    assert modes.kinds == ("rigid", "oscillatory")
    assert modes.rigid_body_modes == 1
    assert np.array_equal(modes.blocks[0], [[0.0, 1.0], [0.0, 0.0]])
    values = np.sort_complex(modes.eigenvalues)
    assert np.abs(values[1:3]).max() == 0.0  # the double zero in one Jordan block
    omega = np.sqrt(spring * (1 / m1 + 1 / m2))
    assert modes.damped_frequencies[1] == pytest.approx(omega, rel=1e-12)
    # the decoupling of the state matrix into the block form
    a = modes.A
    assert np.abs(a - scipy.linalg.block_diag(*modes.blocks)).max() == 0.0


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_relay_on_the_rigid_body_mode_switches_at_the_closed_form_instants(sign):
    """From xi0 > d at rest: accelerate, coast, brake along the parabola, rest at -d."""
    system, *_ = _two_mass_chain()
    modes = modal_analysis(system)
    gain, deadband, start = 0.2, 0.05, 0.5
    law = RelayControl([gain, 0.0], [deadband, 1.0])
    x0 = modes.to_physical(np.array([sign * start, 0.0, 0.0, 0.0]))
    times = np.linspace(0.0, 20.0, 201)
    result = simulate(closed_loop(modes, law), x0, times, band=[2 * deadband, 1.0])
    accelerate = np.sqrt((start - deadband) / gain)
    coast = accelerate + 2 * deadband / (gain * accelerate)
    rest = coast + accelerate
    events = result.events[result.events["mode"] == result.events["mode"].iloc[0]]
    instants = events["time"].to_numpy()
    np.testing.assert_allclose(instants[:3], [accelerate, coast, rest], rtol=1e-10)
    # at rest on the deadband's far edge: xi = -d, eta = 0
    final = result.w[:, -1]
    np.testing.assert_allclose(final[:2], [-sign * deadband, 0.0], atol=1e-10)
    fuel = result.metrics["fuel"].to_numpy()[0]
    assert fuel == pytest.approx(2 * gain * accelerate, rel=1e-10)


def test_exact_relay_on_a_damped_free_chain_agrees_with_python_control():
    system, *_ = _two_mass_chain(damping=0.02)
    modes = modal_analysis(system)
    law = RelayControl([0.2, 0.3], [0.05, 0.01])
    x0 = modes.to_physical(np.array([0.4, 0.0, 0.3, -0.2]))
    # up to the oscillatory mode's first Filippov slide (3.56 s), on which an
    # integrator chatters; the rigid mode brakes along its parabola from 1.70 s
    times = np.linspace(0.0, 3.4, 341)
    loop = closed_loop(modes, law)
    exact = simulate(loop, x0, times)
    assert list(exact.events["event"]) == ["off", "on", "off", "on", "off", "on", "off"]
    solver = {"rtol": 1e-9, "atol": 1e-12, "method": "RK45"}
    reference = simulate(loop, x0, times, method="python-control", solver=solver)
    # the integrator steps over the relay's discontinuities: its error, not the exact route's
    assert np.abs(exact.w - reference.w).max() < 3e-4 * np.abs(exact.w).max()


def test_design_undamped_designs_on_the_undamped_model_and_runs_on_the_plant(tmp_path):
    from workbench import compare, load_design

    text = (DESIGNS / "free_flyer.toml").read_text()
    path = tmp_path / "free_flyer_undamped.toml"
    path.write_text(text.replace("[comparison]\n", "[comparison]\ndesign_undamped = true\n", 1))
    plain = compare(load_design(DESIGNS / "free_flyer.toml"), only=["lqr"])
    comparison = compare(load_design(path), only=["lqr"])
    truth = load_design(path).system()
    item = comparison.designs["lqr"]
    assert comparison.spec.design_undamped and not plain.spec.design_undamped
    assert item.system.c is None and truth.c is not None
    # designed on the undamped model: LQR of its matrices, not of the damped plant's
    # (the workbench solves the Riccati equation in modal coordinates; its
    # lightly damped poles, zeta ~ 6e-4, leave the two solutions 1e-6 apart)
    a, _ = item.system.state_matrices("Q")
    b = item.actuators.input_matrix(item.system)
    expected, _, _ = control.lqr(a, b, item.system.energy_matrix, item.control_weight)
    assert np.abs(item.gain - expected).max() < 1e-5 * np.abs(expected).max()
    assert not np.allclose(item.gain, plain.designs["lqr"].gain, rtol=1e-3)
    # run on the damped plant: the trajectory is exp((A - B K) t) x0 of the truth
    closed = item.closed_loop_matrix_on(truth)
    label = METRICS["max_real_part"].label
    assert comparison.metrics.loc["lqr", label] == np.linalg.eigvals(closed).real.max()
    response = comparison.responses["lqr"]
    x0 = response.x[:, 0]
    for index in (100, 1000, 3000):
        t = response.time[index] - response.time[0]
        expected_x = scipy.linalg.expm(closed * t) @ x0
        assert np.abs(response.x[:, index] - expected_x).max() < 1e-8 * np.abs(x0).max()
    # and the undamped model's loop, run on itself, would differ
    own = scipy.linalg.expm(item.closed_loop_matrix_on(item.system) * 20.0) @ x0
    assert np.abs(own - response.x[:, 1000]).max() > 1e-4 * np.abs(x0).max()


def test_design_undamped_is_refused_on_an_undamped_plant(tmp_path):
    from workbench import compare, load_design
    from workbench.errors import DesignFileError

    text = (DESIGNS / "rotor.toml").read_text()
    path = tmp_path / "rotor.toml"
    if "[comparison]\n" in text:
        text = text.replace("[comparison]\n", "[comparison]\ndesign_undamped = true\n", 1)
    else:
        text += "\n[comparison]\ndesign_undamped = true\n"
    path.write_text(text)
    with pytest.raises(DesignFileError, match="design_undamped.*has neither"):
        compare(load_design(path))


def test_design_undamped_must_be_a_boolean(tmp_path):
    from workbench import load_design
    from workbench.errors import DesignFileError

    text = (DESIGNS / "free_flyer.toml").read_text()
    path = tmp_path / "free_flyer.toml"
    path.write_text(text.replace("[comparison]\n", '[comparison]\ndesign_undamped = "yes"\n', 1))
    with pytest.raises(DesignFileError, match=r"comparison\.design_undamped.*true or false.*'yes'"):
        load_design(path)
