"""Sampled loops advanced a block of samples at a time (numerics/held_recursion.py)
against the per-sample loops they replaced (tests/reference_loops.py, and the
per-sample `exact.sampled_observer_loop` / `exact.sampled_block_loop` kept for
laws without levels), and the Monte Carlo study against a store written by
the per-sample code (commit 578ca9d)."""

import shutil
from functools import cache
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from reference_loops import sampled_response as reference_response

import workbench as wb
from workbench.errors import NumericalError
from workbench.numerics.held_recursion import MAX_BLOCK, HeldRecursion, held_recursion
from workbench.simulation import exact

ROOT = Path(__file__).resolve().parents[1]
DESIGNS = ROOT / "designs"
#: Relative agreement of the block route with the per-sample loop (rounding).
RTOL = 1e-12


def relative(new, old):
    """Largest difference relative to the reference's largest entry."""
    scale = np.abs(old).max()
    return np.abs(new - old).max() / (scale if scale > 0 else 1.0)


@cache
def relay_designs(name):
    """The comparison's realized relay designs of a shipped design file."""
    from workbench.analysis.comparison import build_designs, plan_comparison

    design = wb.load_design(DESIGNS / f"{name}.toml")
    plan = plan_comparison(design, design.modes(), None)
    designs, _ = build_designs(plan)
    relays = {key: item for key, item in designs.items() if key.startswith("modal_relay")}
    return design, relays, plan.spec.sample_time


def test_stacked_powers_are_the_matrix_powers():
    rng = np.random.default_rng(5)
    phi = rng.normal(size=(6, 6)) / 3.0
    gamma = rng.normal(size=(6, 2))
    steps = HeldRecursion.of(phi, gamma, block=37)
    for j in (1, 2, 5, 16, 17, 37):
        power = np.linalg.matrix_power(phi, j)
        total = sum(np.linalg.matrix_power(phi, i) for i in range(j)) @ gamma
        assert np.allclose(steps.powers[j - 1], power, rtol=1e-13, atol=1e-13 * np.abs(power).max())
        assert np.allclose(steps.sums[j - 1], total, rtol=1e-13, atol=1e-13 * np.abs(total).max())


def _naive(phi, gamma, read, levels, forces, s0, count):
    states = np.empty((s0.size, count + 1))
    held = np.empty((gamma.shape[1], count + 1))
    states[:, 0] = s0
    for k in range(count + 1):
        held[:, k] = forces(levels((read @ states[:, k])[:, None])[:, 0])
        if k < count:
            states[:, k + 1] = phi @ states[:, k] + gamma @ held[:, k]
    return states, held


def _relay_of(deadband, gain):
    def levels(values):
        return np.where(values > deadband, -gain, np.where(values < -deadband, gain, 0.0))

    return levels


@pytest.mark.parametrize("count", [1, 7, 300, 3 * MAX_BLOCK + 5])
def test_a_random_relay_loop_equals_the_naive_recursion(count):
    rng = np.random.default_rng(count)
    rotation = scipy.linalg.expm(0.05 * np.array([[0.0, 1.0], [-1.0, -0.02]]))
    phi = scipy.linalg.block_diag(rotation, rotation.T @ rotation * 0.99)
    gamma = rng.normal(size=(4, 2)) * 0.05
    read = rng.normal(size=(2, 4))
    levels = _relay_of(0.05, 1.0)
    s0 = np.array([1.0, 0.0, 0.3, -0.2])
    new = held_recursion(HeldRecursion.of(phi, gamma), read, levels, lambda u: u, s0, count)
    old = _naive(phi, gamma, read, levels, lambda u: u, s0, count)
    assert np.array_equal(new[1], old[1])  # the same level at every sample
    assert relative(new[0], old[0]) < RTOL


def test_an_unstable_loop_is_refused_as_overflowing():
    phi = np.array([[3.0]])
    with pytest.raises(NumericalError, match="overflows"):
        held_recursion(
            HeldRecursion.of(phi, np.ones((1, 1))),
            np.eye(1),
            lambda values: np.zeros((0, values.shape[1])),
            lambda level: np.zeros(1),
            np.ones(1),
            1000,
        )


@pytest.mark.parametrize(
    ("name", "key"),
    [
        ("dual_spin_1979", "modal_relay"),
        ("dual_spin_1979", "modal_relay_observer"),
        ("spinning_chain", "modal_relay"),
        ("spinning_chain", "modal_relay_observer"),
        ("dual_spin_panels", "modal_relay"),  # it has no observer
        ("free_flyer", "modal_relay"),  # a rigid-body mode: the relay on its parabola
        ("magnetic_bearing_rotor", "modal_relay"),  # damped, open loop unstable
        ("magnetic_bearing_rotor", "modal_relay_observer"),
    ],
)
def test_the_realized_relay_equals_the_per_sample_loop(name, key):
    design, relays, dt = relay_designs(name)
    item = relays[key]
    x0 = np.asarray(design.simulation.initial_state, dtype=float)
    steps = 8000
    new = item.sampled_response(x0, dt, steps)
    old = reference_response(item, x0, dt, steps)
    changes = np.flatnonzero(np.any(np.diff(old[1], axis=1) != 0, axis=0))
    assert changes.size > 3  # the relay switches in this run
    assert np.array_equal(new[1], old[1])
    assert relative(new[0], old[0]) < RTOL and relative(new[2], old[2]) < RTOL


@pytest.mark.parametrize("observer", [False, True])
def test_a_switching_on_the_last_sample_and_on_none(observer):
    design, relays, dt = relay_designs("dual_spin_1979")
    item = relays["modal_relay_observer" if observer else "modal_relay"]
    x0 = np.asarray(design.simulation.initial_state, dtype=float)
    full = reference_response(item, x0, dt, 3000)[1]
    last = int(np.flatnonzero(np.any(np.diff(full, axis=1) != 0, axis=0))[2]) + 1
    new = item.sampled_response(x0, dt, last)  # the third switching on the last sample
    old = reference_response(item, x0, dt, last)
    assert np.any(old[1][:, -1] != old[1][:, -2])
    assert np.array_equal(new[1], old[1]) and relative(new[0], old[0]) < RTOL
    quiet = 1e-6 * x0  # inside every deadband: no switching at all
    new = item.sampled_response(quiet, dt, 2000)
    old = reference_response(item, quiet, dt, 2000)
    assert not np.any(np.diff(old[1], axis=1))
    assert np.array_equal(new[1], old[1]) and relative(new[0], old[0]) < RTOL


@pytest.mark.parametrize("name", ["dual_spin_1979", "magnetic_bearing_rotor"])
def test_the_simulated_sampled_observer_loop_equals_the_per_sample_loop(name):
    """`simulate`'s sampled route (pairs, and a damped plant's general blocks)."""
    from workbench.laws.modal import RelayControl

    design = wb.load_design(DESIGNS / f"{name}.toml")
    modes = design.modes()
    laws = (design.law(key, modes) for key in design.laws)
    law = next(law for law in laws if isinstance(law, RelayControl))
    observer = design.design_observer(modes)
    dt = 1e-3
    sampled = observer.to_statespace(dt=dt)
    observer_step = (np.asarray(sampled.A), np.asarray(sampled.B))
    frequencies, blocks = modes.frequencies, modes.blocks
    form = law.level_form(frequencies, blocks=blocks)
    w0 = modes.to_modal_matrix @ np.asarray(design.simulation.initial_state, dtype=float)
    zero, steps = np.zeros(w0.size), 6000

    def force(w):
        return law.forces(frequencies, w, blocks=blocks)

    if blocks is None:
        old = exact.sampled_observer_loop(
            frequencies, force, observer.C, modes.A, observer_step, w0, zero, steps, dt
        )
        plant_step, a = exact.pair_step_matrices(frequencies, dt), modes.A
    else:
        old = exact.sampled_block_loop(
            blocks, force, observer.C, observer_step, w0, zero, steps, dt
        )
        transition, held = exact.held_block_step(blocks, dt)
        plant_step = (scipy.linalg.block_diag(*transition), scipy.linalg.block_diag(*held))
        a = scipy.linalg.block_diag(*blocks)
    new = exact.sampled_level_loop(plant_step, form, observer.C, a, observer_step, w0, zero, steps)
    assert np.any(np.diff(old[2], axis=1))  # it switches
    assert np.array_equal(new[2], old[2])
    assert relative(new[0], old[0]) < RTOL and relative(new[1], old[1]) < RTOL


def test_the_monte_carlo_study_is_unchanged_against_the_per_sample_store(tmp_path):
    """The first 8 cases of the shipped study, against a store the per-sample
    code wrote (tests/data/monte_carlo_578ca9d.sqlite): every metric to 1e-9."""
    study_file = DESIGNS / "studies" / "dual_spin_monte_carlo.toml"
    stored = tmp_path / "old.sqlite"
    shutil.copy(Path(__file__).parent / "data" / "monte_carlo_578ca9d.sqlite", stored)
    old = wb.Study.from_file(study_file, store=stored).head(8).results()
    study = wb.Study.from_file(study_file, store=tmp_path / "new.sqlite").head(8)
    study.run(workers=0)
    new = study.results()
    assert list(new.index) == list(old.index) and len(new) == 8
    metrics = [column for column in old.columns if column.startswith("metric.")]
    assert len(metrics) == 42
    for column in metrics:
        for key in old.index:
            before, after = old.at[key, column], new.at[key, column]
            if before is None or (isinstance(before, float) and np.isnan(before)):
                assert after is None or np.isnan(after), (column, key)
            else:
                assert after == pytest.approx(before, rel=1e-9, abs=1e-300), (column, key)


def test_the_per_sample_loop_of_a_law_without_levels_agrees():
    """The loop a nonlinear law without levels takes (`_sample_by_sample`,
    here driven by the relay's own forces) gives the block route's run."""
    design, relays, dt = relay_designs("dual_spin_1979")
    item = relays["modal_relay_observer"]
    x0 = np.asarray(design.simulation.initial_state, dtype=float)
    x, forces, _ = item.sampled_response(x0, dt, 3000)
    phi, gamma, read = item._sampled_matrices(dt, None)
    s0 = np.zeros(phi.shape[0])
    s0[: x0.size] = x0
    states, one_by_one = item._sample_by_sample(phi, gamma, read, s0, 3000)
    assert np.array_equal(forces, one_by_one)
    assert relative(x, states[: x0.size]) < RTOL


def test_bad_input_to_the_recursion_is_refused_by_name():
    from workbench.errors import ArgumentError, DimensionError, NonFiniteError

    with pytest.raises(DimensionError, match="phi has shape"):
        HeldRecursion.of(np.ones((2, 3)), np.ones((2, 1)))
    with pytest.raises(DimensionError, match="gamma has 3 rows; phi has 2"):
        HeldRecursion.of(np.eye(2), np.ones((3, 1)))
    with pytest.raises(NonFiniteError, match="phi contains non-finite"):
        HeldRecursion.of(np.array([[np.nan, 0.0], [0.0, 1.0]]), np.ones((2, 1)))
    with pytest.raises(ArgumentError, match="block must be in"):
        HeldRecursion.of(np.eye(2), np.ones((2, 1)), block=0)
    steps = HeldRecursion.of(np.eye(2), np.ones((2, 1)), block=4)

    def run(read=None, s0=None, count=3):
        read = np.eye(2) if read is None else read
        s0 = np.zeros(2) if s0 is None else s0
        return held_recursion(steps, read, _relay_of(0.1, 1.0), lambda u: u[:1], s0, count)

    with pytest.raises(DimensionError, match="read has 3 columns; the state has 2"):
        run(read=np.eye(3))
    with pytest.raises(DimensionError, match="s0"):
        run(s0=np.zeros(3))
    with pytest.raises(NonFiniteError, match="s0"):
        run(s0=np.array([np.inf, 0.0]))
    with pytest.raises(ArgumentError, match="count must be in"):
        run(count=-1)
    assert run()[0].shape == (2, 4)
