"""Design files: the paper's design, the schema, and every kind of bad file."""

import textwrap

import numpy as np
import pytest
from conftest import PAPER_DESIGN

from workbench import DesignFileError, DualSpinSpacecraft, GyroscopicSystem, load_design

PAPER_TEXT = PAPER_DESIGN.read_text()


def write(tmp_path, text, name="design.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def edited(old, new):
    assert old in PAPER_TEXT, old
    return PAPER_TEXT.replace(old, new, 1)


def test_paper_design_is_the_papers_spacecraft():
    design = load_design(PAPER_DESIGN)
    assert design.name == "dual_spin_1979" and design.path == PAPER_DESIGN
    reference = DualSpinSpacecraft.paper_1979()
    for name in ("rotor_transverse_inertia", "rotor_axial_inertia", "inertia", "spin_rate"):
        assert getattr(design.plant, name) == getattr(reference, name)
    for name in ("appendage_frequencies", "modal_masses", "a", "b"):
        np.testing.assert_allclose(
            getattr(design.plant, name), getattr(reference, name), rtol=1e-15, atol=0
        )
    assert design.calibration.parameters == ("spin_rate",)
    assert design.calibration.targets.size == 8
    assert design.calibration.bounds == {"spin_rate": (0.5, 20.0)}
    assert isinstance(design.system(), GyroscopicSystem)


def test_matrices_model(tmp_path):
    path = write(
        tmp_path,
        """
        name = "rotor"
        [plant]
        model = "matrices"
        coordinates = ["x", "y"]
        m = [[1.0, 0.0], [0.0, 1.0]]
        g = [[0, 1], [-1, 0]]
        k = [[4.0, 0.0], [0.0, 4.0]]
        """,
    )
    design = load_design(path)
    assert design.system().coordinates == ("x", "y")
    assert design.spin_rate is None
    with pytest.raises(DesignFileError, match="has no \\[calibration\\] table"):
        design.calibrate()


@pytest.mark.parametrize(
    "text, message",
    [
        ("name = 'x'\n[plant\n", r"not valid TOML"),
        ("[plant]\nmodel = 'dual_spin'\n", r"missing required key\(s\): name"),
        (PAPER_TEXT + "\ncolour = 'blue'\n", r"unknown key\(s\): colour"),
        (
            edited('model = "dual_spin"', 'model = "tensegrity"'),
            r"plant.model: unknown model 'tensegrity'",
        ),
        (
            edited("spin_rate = 6.279995832", 'spin_rate = "fast"'),
            r"plant.spin_rate: expected a number; got a string",
        ),
        (
            edited("spin_rate = 6.279995832", "spin_rate = true"),
            r"plant.spin_rate: expected a number; got a boolean",
        ),
        (
            edited("spin_rate = 6.279995832", "spin_rate = 0.0"),
            r"plant.spin_rate: expected a nonzero number",
        ),
        (
            edited("spin_rate = 6.279995832", "spin_rate = nan"),
            r"plant.spin_rate: expected a finite number",
        ),
        (edited("spin_rate = 6.279995832\n", ""), r"plant: missing required key\(s\): spin_rate"),
        (
            edited(
                "stiffness_normalization = 2.0", "stiffness_normalization = 2.0\nnormalisation = 2"
            ),
            r"plant: unknown key\(s\): normalisation",
        ),
        (
            edited("inertia = [2500.0, 8000.0, 12000.0]", "inertia = [2500.0, -8000.0, 12000.0]"),
            r"plant.inertia\[1\]: expected a positive number; got -8000",
        ),
        (
            edited("inertia = [2500.0, 8000.0, 12000.0]", "inertia = [2500.0, 8000.0]"),
            r"plant.inertia: expected 3 numbers; got 2",
        ),
        (
            edited("inertia = [2500.0, 8000.0, 12000.0]", "inertia = 2500.0"),
            r"plant.inertia: expected an array of numbers; got float",
        ),
        (
            edited(
                "stiffness_normalization = 2.0",
                "stiffness_normalization = 2.0\nmodal_masses = [1, 1, 1, 1, 1, 1]",
            ),
            r"plant: give exactly one of modal_masses and stiffness_normalization",
        ),
        (
            edited("rotor_axial_inertia = 2000.0", "rotor_axial_inertia = 200.0"),
            r"plant: rotor_axial_inertia \(C_R = 200\) must exceed",
        ),
        (
            edited('parameters = ["spin_rate"]', 'parameters = ["colour"]'),
            r"calibration.parameters: 'colour' is not a scalar parameter",
        ),
        (
            edited("spin_rate = [0.5, 20.0]", "spin_rate = [20.0, 0.5]"),
            r"calibration.bounds.spin_rate: expected \[low, high\] with low < high",
        ),
        (
            edited(
                "target_frequencies = [1.66942, 3.31079", "target_frequencies = [3.31079, 1.66942"
            ),
            r"calibration.target_frequencies: expected a nonempty, ascending list",
        ),
        ("name = 1\n[plant]\nmodel = 'matrices'\n", r"name: expected a string; got int"),
        ("name = 'x'\nplant = 3\n", r"plant: expected a table; got int"),
        (
            "name = 'x'\n[plant]\nmodel = 'matrices'\nm = [[1.0]]\ng = [[0.0]]\nk = [[-1.0]]\n",
            r"plant: k is not positive definite \(smallest eigenvalue -1.0e\+00\)",
        ),
        (
            "name = 'x'\n[plant]\nmodel = 'matrices'\n"
            "m = [[1.0, 0], [0]]\ng = [[0.0]]\nk = [[1.0]]\n",
            r"plant.m: rows have different lengths",
        ),
        (
            edited("rates = 0.4", "rates = -0.4"),
            r"laws.proportional.rates: expected nonnegative values",
        ),
        (
            edited("rates = 0.4", "rates = [0.4, 0.4]"),
            r"laws.proportional.rates: expected one number or 8",
        ),
        (
            edited('kind = "relay"', 'kind = "bang-bang"'),
            r"laws.relay.kind: unknown kind 'bang-bang'",
        ),
        (
            edited("deadbands = 0.001", "deadbands = 0.001\ngains = 1.0"),
            r"laws.relay: give exactly one of gains and gain_coefficients",
        ),
        (
            edited("deadbands = 0.001", "deadband = 0.001"),
            r"laws.relay: unknown key\(s\): deadband",
        ),
        (
            edited("initial_state = [1e-4, 1e-4,", "initial_state = [1e-4,"),
            r"simulation.initial_state: expected 16 numbers; got 15",
        ),
        (
            edited("duration = 30.0", "duration = -30.0"),
            r"simulation.duration: expected a positive number",
        ),
        (
            edited('phase = "realizable"', 'phase = "random"'),
            r"simulation.phase: unknown phase convention 'random'",
        ),
        (
            edited('plant = "modal"', 'plant = "hybrid"'),
            r"simulation.plant: expected one of modal, coupled",
        ),
    ],
)
def test_bad_design_files_name_the_file_and_the_key(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(DesignFileError, match=message) as caught:
        load_design(path)
    assert str(caught.value).startswith(str(path))
    assert "\n" not in str(caught.value)


def test_unreadable_files(tmp_path):
    with pytest.raises(DesignFileError, match="no such file"):
        load_design(tmp_path / "missing.toml")
    with pytest.raises(DesignFileError, match="cannot read the design file"):
        load_design(tmp_path)
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\xff\xfe\x00name")
    with pytest.raises(DesignFileError, match="cannot read the design file"):
        load_design(binary)


def test_nothing_in_a_design_file_is_executed(tmp_path):
    marker = tmp_path / "executed"
    text = edited(
        "spin_rate = 6.279995832",
        f"spin_rate = \"__import__('pathlib').Path('{marker}').touch() or 6.28\"",
    )
    with pytest.raises(DesignFileError, match="plant.spin_rate: expected a number; got a string"):
        load_design(write(tmp_path, text))
    assert not marker.exists()
