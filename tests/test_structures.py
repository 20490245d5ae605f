"""The example structures and their design files: generated, loadable, physical."""

import importlib.util

import numpy as np
import pytest
import scipy.linalg
from conftest import ROOT

from workbench import load_design, modal_analysis
from workbench.laws import sensor_matrix, uncontrollable_modes, unobservable_modes
from workbench.plant.structures import J, oscillator, shear_building, spinning_chain

DESIGNS = ROOT / "designs"
FILES = ("spinning_chain.toml", "shear_building.toml", "oscillator.toml")


def _generator():
    spec = importlib.util.spec_from_file_location("write_examples", DESIGNS / "write_examples.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def texts():
    return _generator().texts()


@pytest.fixture(scope="module")
def designs():
    return {name: load_design(DESIGNS / name) for name in FILES}


def test_generator_reproduces_the_files(texts):
    assert sorted(texts) == sorted(FILES)
    for name, text in texts.items():
        assert (DESIGNS / name).read_bytes() == text.encode("utf-8"), (
            f"designs/{name} is not what designs/write_examples.py writes; run it"
        )
    assert _generator().texts() == texts  # deterministic


def test_files_load(designs):
    sizes = {"spinning_chain.toml": 30, "shear_building.toml": 6, "oscillator.toml": 1}
    for name, design in designs.items():
        assert design.system().n == sizes[name]
        assert design.simulation is not None and design.comparison is not None
        assert {spec.kind for spec in design.laws.values()} == {"modal_damping", "relay"}
        assert (design.observer is not None) == (name == "spinning_chain.toml")


def test_chain_at_rest_frequencies_two_routes():
    """Omega = 0: w_r^2 are the eigenvalues of m^-1 K (generalized eigh)."""
    chain = spinning_chain(spin_rate=0.0)
    assert not chain.is_gyroscopic
    expected = np.sqrt(scipy.linalg.eigh(chain.k, chain.m, eigvals_only=True))
    np.testing.assert_allclose(modal_analysis(chain).frequencies, expected, rtol=1e-10, atol=0)


def test_chain_rotating_frame_form():
    """g = 2 Omega blockdiag(m_i J) (skew), k = K - Omega^2 m (SPD)."""
    spin = 1.5
    chain, rest = spinning_chain(spin_rate=spin), spinning_chain(spin_rate=0.0)
    np.testing.assert_array_equal(chain.m, rest.m)
    np.testing.assert_allclose(chain.k + spin**2 * chain.m, rest.k, rtol=1e-14, atol=1e-12)
    masses = np.diag(chain.m)[::2]
    np.testing.assert_allclose(masses, 1.0 + 0.1 * np.arange(1, 16), rtol=1e-15)
    expected_g = 2.0 * spin * scipy.linalg.block_diag(*[mass * J for mass in masses])
    np.testing.assert_allclose(chain.g, expected_g, rtol=1e-15, atol=0)
    assert chain.coordinates[:4] == ("x1", "y1", "x2", "y2") and chain.n == 30
    # the spin stays well below the lowest frequency at rest
    assert spin < 0.5 * modal_analysis(rest).frequencies[0]


def test_chain_file_modal_analysis(designs):
    system = designs["spinning_chain.toml"].system()
    assert system.is_gyroscopic
    np.testing.assert_array_equal(system.g, -system.g.T)
    assert np.linalg.eigvalsh(system.k).min() > 0 and np.linalg.eigvalsh(system.m).min() > 0
    modes = modal_analysis(system)
    residuals = modes.residuals()
    assert residuals.orthonormality < 1e-10 and residuals.decoupling < 1e-10
    assert np.all(np.diff(modes.frequencies) > 0)  # distinct: the x/y pairs split
    # the file holds the function's matrices to its 12 digits
    np.testing.assert_allclose(system.k, spinning_chain().k, rtol=1e-11, atol=1e-9)


def test_shear_building_is_not_gyroscopic(designs):
    system = designs["shear_building.toml"].system()
    assert not system.is_gyroscopic and not shear_building().is_gyroscopic
    expected = np.sqrt(scipy.linalg.eigh(system.k, system.m, eigvals_only=True))
    np.testing.assert_allclose(modal_analysis(system).frequencies, expected, rtol=1e-12, atol=0)
    assert system.coordinates == ("ux1", "uy1", "ux2", "uy2", "ux3", "uy3")


def test_oscillator():
    system = oscillator()
    assert system.n == 1 and system.coordinates == ("u",) and not system.is_gyroscopic
    assert modal_analysis(system).frequencies == pytest.approx([5.0], rel=1e-14)


@pytest.mark.parametrize("name", FILES)
def test_every_mode_controllable(designs, name):
    design = designs[name]
    assert uncontrollable_modes(design.modes(), design.actuators) == []


def test_chain_sensors_see_every_mode(designs):
    design = designs["spinning_chain.toml"]
    modes = design.modes()
    assert unobservable_modes(modes, sensor_matrix(modes, design.observer.sensors)) == []
    poles = design.observer.poles
    assert np.unique(np.round(poles, 9)).size == poles.size  # all distinct
