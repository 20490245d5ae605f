"""The linear designs' controllers exported with the report (controllers.mat,
data/controllers.csv, summary.json): each closed loop rebuilt from the files
alone, by signal names, has the design's poles."""

import json

import numpy as np
import pandas as pd
import pytest
import scipy.io

from workbench.analysis.controllers import matlab_name


@pytest.fixture(scope="module")
def exported(paper_report):
    folder, report = paper_report
    return folder, report


def _names(cell):
    return [str(item[0]) if np.ndim(item) else str(item) for item in np.ravel(cell)]


def _closed_loop(plant, controller):
    """``[[A + B D S, B C], [B_c S, A_c]]`` from the matrices and names alone."""
    a, b = plant["A"], plant["B"]
    states = _names(plant["StateName"])
    assert _names(controller["OutputName"]) == _names(plant["InputName"])  # forces, in order
    select = np.eye(len(states))[[states.index(name) for name in _names(controller["InputName"])]]
    d = np.atleast_2d(controller["D"])
    if controller["A"].size == 0:
        return a + b @ d @ select
    a_c, b_c, c_c = (np.atleast_2d(controller[key]) for key in ("A", "B", "C"))
    return np.block([[a + b @ d @ select, b @ c_c], [b_c @ select, a_c]])


def _distance(found, expected):
    """The largest distance between two sets of poles, paired one to one."""
    import scipy.optimize

    cost = np.abs(np.subtract.outer(found, expected))
    rows, columns = scipy.optimize.linear_sum_assignment(cost)
    return cost[rows, columns].max()


def test_controllers_mat_rebuilds_every_closed_loop(exported):
    folder, report = exported
    loaded = scipy.io.loadmat(folder / "controllers.mat", squeeze_me=True, struct_as_record=False)
    plant = {key: getattr(loaded["plant"], key) for key in loaded["plant"]._fieldnames}
    linear = {name: item for name, item in report_designs(report).items() if item.is_linear}
    assert len(linear) == 5
    for name, item in linear.items():
        struct = loaded[matlab_name(name, set())]
        controller = {key: getattr(struct, key) for key in struct._fieldnames}
        rebuilt = np.linalg.eigvals(_closed_loop(plant, controller))
        expected = np.linalg.eigvals(item.closed_loop_matrix_on(item.system))
        scale = np.abs(expected).max()
        assert _distance(rebuilt, expected) <= 1e-10 * scale, name
        poles = item.closed_loop.poles()  # python-control's interconnection
        assert _distance(rebuilt, poles) <= 1e-8 * scale, name


def test_the_csv_and_the_summary_hold_the_same_matrices(exported):
    folder, _ = exported
    table = pd.read_csv(folder / "data" / "controllers.csv")
    summary = json.loads((folder / "summary.json").read_text())["controllers"]
    assert summary["files"] == ["controllers.mat", "data/controllers.csv"]
    for name, entry in summary["designs"].items():
        for matrix, rows, columns in (
            ("D", entry["outputs"], entry["inputs"]),
            ("C", entry["outputs"], entry["states"]),
        ):
            values = np.array(entry[matrix]).reshape(len(rows), len(columns))
            part = table[(table.design == name) & (table.matrix == matrix)]
            dense = np.zeros_like(values)
            for row in part.itertuples():
                dense[rows.index(row.row), columns.index(row.column)] = row.value
            assert np.array_equal(dense, values), (name, matrix)


def test_a_design_name_becomes_a_matlab_name():
    taken = {"plant"}
    assert matlab_name("lqr", taken) == "lqr"
    assert matlab_name("2-step law", taken) == "c_2_step_law"
    assert matlab_name("plant", taken) == "plant_2"
    assert len(matlab_name("x" * 80, taken)) <= 63


def report_designs(report):
    """The designs the report's comparison made (the comparison is not kept
    on the report: made again, the same designs)."""
    from conftest import PAPER_DESIGN

    import workbench as wb

    return wb.compare(wb.load_design(PAPER_DESIGN)).designs


@pytest.mark.parametrize(
    "name",
    [
        "rotor",  # its own coordinate names and actuators, 2 DOF
        "magnetic_bearing_rotor",  # damped, cross-coupled, open loop unstable
        "free_flyer",  # a rigid-body mode
    ],
)
def test_controllers_of_other_structures_rebuild_their_closed_loops(name, tmp_path):
    """The export on designs that are not the paper's: written by the report's
    own writer (`matlab_file`), loaded with scipy.io, every linear design's
    closed loop rebuilt by names."""
    import io

    from conftest import ROOT

    import workbench as wb
    from workbench.analysis.controllers import controller_matrices, matlab_variables
    from workbench.report.render import matlab_file

    design = wb.load_design(ROOT / "designs" / f"{name}.toml")
    designs = wb.compare(design).designs
    controllers = controller_matrices(designs)
    assert controllers, name
    first = next(iter(designs.values()))
    system, actuators = first.system, first.actuators
    a, _ = system.state_matrices("Q")
    variables = matlab_variables(
        controllers, (a, actuators.input_matrix(system), system.state_names, actuators.names)
    )
    loaded = scipy.io.loadmat(
        io.BytesIO(matlab_file(variables)), squeeze_me=True, struct_as_record=False
    )
    plant = {key: getattr(loaded["plant"], key) for key in loaded["plant"]._fieldnames}
    assert _names(plant["StateName"]) == list(system.state_names)
    for key in controllers:
        struct = loaded[matlab_name(key, set())]
        controller = {field: getattr(struct, field) for field in struct._fieldnames}
        rebuilt = np.linalg.eigvals(_closed_loop(plant, controller))
        expected = np.linalg.eigvals(designs[key].closed_loop_matrix_on(system))
        assert _distance(rebuilt, expected) <= 1e-10 * np.abs(expected).max(), (name, key)
