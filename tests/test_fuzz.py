"""The fuzz suite: hostile design files, commands and API calls (tests/fuzzing.py).

Every design-file case must end as it states: one line naming the key and
exit status 2, or success with its check; never a traceback, a hang, memory
beyond the limit, a silently wrong number or a lost file. Every bad API
call raises a `WorkbenchError` that is also the built-in its kind implies.
"""

import re
from pathlib import Path

import fuzzing
import numpy as np
import pytest
from conftest import PAPER_DESIGN

import workbench as wb
from workbench import errors
from workbench.analysis.comparison import compare
from workbench.analysis.frequency import frequency_responses
from workbench.analysis.locus import parameter_locus
from workbench.report import write_report

CASES = fuzzing.design_cases()


@pytest.fixture(scope="module")
def rotor_reference(tmp_path_factory):
    return fuzzing.rotor_reference(fuzzing.run_case, tmp_path_factory.mktemp("reference"))


def test_there_are_enough_generated_design_files():
    files = [case for case in CASES if case.text is not None]
    assert len(files) >= 60
    assert {case.group for case in CASES} >= {
        "data loss",
        "grid",
        "unstable",
        "resources",
        "traceback",
        "escaping",
        "schema",
    }


@pytest.mark.parametrize("case", CASES, ids=[f"{c.group}: {c.name}" for c in CASES])
def test_design_case(case, tmp_path, rotor_reference):
    if case.special == "fifo" or case.special == "dev_zero":
        # run these in a subprocess: were the loader to block, the test times out, not the suite
        outcome = fuzzing.run_case_subprocess(case, tmp_path, rotor_reference)
    else:
        outcome = fuzzing.run_case(case, tmp_path, rotor_reference)
    assert outcome.expected, (outcome.verdict, outcome.detail, outcome.lines[-3:])


@pytest.fixture(scope="module")
def paper():
    design = wb.load_design(PAPER_DESIGN)
    modes = design.modes()
    return design, modes


def _api_cases(paper):
    design, modes = paper
    system = modes.system
    actuators = design.actuators
    sensors = design.observer.sensors
    stable = design.observer.poles
    right = stable.copy()
    right[:2] = [1.0 + 1.8j, 1.0 - 1.8j]
    axis = stable.copy()
    axis[:2] = [1.8j, -1.8j]
    loop = design.closed_loop("proportional", modes=modes)
    x0, times = design.simulation.initial_state, np.linspace(0.0, 1.0, 11)
    return [
        (
            "load_design(None)",
            lambda: wb.load_design(None),
            errors.ArgumentTypeError,
            "path must be a str or os.PathLike",
        ),
        ("load_design(123)", lambda: wb.load_design(123), errors.ArgumentTypeError, "got int 123"),
        (
            "load_design(max_bytes=0)",
            lambda: wb.load_design(PAPER_DESIGN, max_bytes=0),
            errors.ArgumentTypeError,
            "max_bytes must be a positive integer",
        ),
        (
            "load_design(max_bytes=100)",
            lambda: wb.load_design(PAPER_DESIGN, max_bytes=100),
            errors.DesignFileError,
            "the limit is 100",
        ),
        (
            "GyroscopicSystem of strings",
            lambda: wb.GyroscopicSystem([["1"]], [[0]], [[1]]),
            errors.ArgumentTypeError,
            "m must be an array of real numbers",
        ),
        (
            "GyroscopicSystem of booleans",
            lambda: wb.GyroscopicSystem([[True]], [[0]], [[1]]),
            errors.ArgumentTypeError,
            "not strings or booleans",
        ),
        (
            "ModalDamping('0.4')",
            lambda: wb.ModalDamping("0.4"),
            errors.ArgumentTypeError,
            "rates must be",
        ),
        (
            "RelayControl(True, 0.1)",
            lambda: wb.RelayControl(True, 0.1),
            errors.ArgumentTypeError,
            "gains must be",
        ),
        (
            "RelayControl(0.1, '0.001')",
            lambda: wb.RelayControl(0.1, "0.001"),
            errors.ArgumentTypeError,
            "deadbands must be",
        ),
        (
            "Actuators of strings",
            lambda: wb.Actuators(["u"], [["1"]]),
            errors.ArgumentTypeError,
            "influence must be",
        ),
        (
            "modal_analysis('x')",
            lambda: wb.modal_analysis("x"),
            errors.ArgumentTypeError,
            "GyroscopicSystem",
        ),
        (
            "observer poles right",
            lambda: wb.design_observer(modes, sensors, right),
            errors.UnstableDesignError,
            r"in the right half-plane: 1\+1.8j, 1-1.8j",
        ),
        (
            "observer poles on the axis",
            lambda: wb.design_observer(modes, sensors, axis),
            errors.UnstableDesignError,
            "on the imaginary axis",
        ),
        (
            "placement right",
            lambda: wb.design_pole_placement(system, actuators, right),
            errors.UnstableDesignError,
            "requested closed-loop poles in the right half-plane",
        ),
        (
            "coupled observer right",
            lambda: wb.design_coupled_observer(system, actuators, sensors, right),
            errors.UnstableDesignError,
            "coupled observer poles in the right half-plane",
        ),
        (
            "simulate band of 3",
            lambda: wb.simulate(loop, x0, times, band=[1.0, 2.0, 3.0]),
            errors.DimensionError,
            r"band has shape \(3,\); expected a number or 8",
        ),
        (
            "simulate band 'x'",
            lambda: wb.simulate(loop, x0, times, band="x"),
            errors.ArgumentTypeError,
            "band must be an array of real numbers",
        ),
        (
            "simulate max_memory",
            lambda: wb.simulate(loop, x0, times, band=0.1, max_memory=1000),
            errors.ResourceLimitError,
            "would need .* the limit is 1000 bytes",
        ),
        (
            "closed_loop('modes')",
            lambda: wb.closed_loop("modes", None),
            errors.ArgumentTypeError,
            "modes must be a ModalBasis",
        ),
        ("compare(123)", lambda: compare(123), errors.ArgumentTypeError, "design must be a Design"),
        (
            "write_report to '.'",
            lambda: write_report(design, "."),
            errors.OutputError,
            "name the output folder itself",
        ),
        (
            "frequency_responses omega < 0",
            lambda: frequency_responses(system, actuators, [("Q_theta1", "theta1")], omega=[-1.0]),
            errors.ArgumentError,
            "omega must be positive",
        ),
        (
            "parameter_locus not monotonic",
            lambda: parameter_locus(lambda p: np.eye(2) * p, [1.0, 0.0, 2.0]),
            errors.ArgumentError,
            "strictly monotonic",
        ),
        (
            "design_lqr control_weight '1'",
            lambda: wb.design_lqr(system, actuators, control_weight="1"),
            errors.ArgumentTypeError,
            "control_weight must be",
        ),
        (
            "realize designed_modes=True",
            lambda: wb.realize(modes, actuators, wb.ModalDamping(0.4), designed_modes=True),
            errors.DimensionError,
            "designed_modes must be an integer",
        ),
        (
            "observer dt < 0",
            lambda: wb.design_observer(modes, sensors, stable).to_statespace(dt=-1.0),
            errors.ArgumentError,
            "dt must be a positive",
        ),
        (
            "spacecraft spin_rate 'fast'",
            lambda: wb.DualSpinSpacecraft.paper_1979().replace(spin_rate="fast"),
            errors.ArgumentTypeError,
            "spin_rate must be a real number",
        ),
        (
            "spacecraft spin_rate 1e6",
            lambda: wb.DualSpinSpacecraft.paper_1979().replace(spin_rate=1e6).system(),
            errors.SingularStiffnessError,
            "singular to working precision",
        ),
        (
            "simulation signal unknown",
            lambda: wb.simulate(loop, x0, times, band=0.1).signal("omega"),
            errors.ArgumentError,
            "no signal 'omega'",
        ),
    ]


def test_api_cases(paper):
    """Each bad call raises a WorkbenchError of the right built-in kind, with
    a message naming the argument."""
    for label, call, kind, match in _api_cases(paper):
        with pytest.raises(kind, match=match) as caught:
            call()
        assert isinstance(caught.value, errors.WorkbenchError), label
        builtin = (
            TypeError
            if issubclass(kind, TypeError)
            else (OSError if issubclass(kind, OSError) else (ValueError, ArithmeticError))
        )
        assert isinstance(caught.value, builtin), label
        assert "\n" not in str(caught.value), label


def test_allow_unstable_accepts_what_it_says(paper):
    design, modes = paper
    right = design.observer.poles.copy()
    right[:2] = [1.0 + 1.8j, 1.0 - 1.8j]
    observer = wb.design_observer(modes, design.observer.sensors, right, allow_unstable=True)
    assert observer.achieved.real.max() == pytest.approx(1.0, abs=1e-6)


def test_no_builtin_error_is_raised_bare():
    """Every error the package raises on purpose is a WorkbenchError."""
    package = Path(wb.__file__).parent
    bare = re.compile(
        r"raise (ValueError|TypeError|KeyError|RuntimeError|NotImplementedError|"
        r"IndexError|np\.linalg\.LinAlgError)\("
    )
    found = [
        f"{path.name}:{number}"
        for path in package.rglob("*.py")
        for number, line in enumerate(path.read_text().splitlines(), 1)
        if bare.search(line)
    ]
    assert found == []


@pytest.mark.parametrize("surface", fuzzing.SURFACES)
def test_every_surface_has_its_cases_and_tests(surface):
    module = __import__(surface)
    assert len(module.cases()) >= 20
    assert (Path(__file__).parent / f"test_{surface}.py").is_file()
