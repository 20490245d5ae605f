"""Every command on every kind of design: the test matrix.

Nine design files -- the paper's two and its flexible-panel variant, a 2-DOF
rotor, a 30-DOF spinning chain with three actuators and an observer, a
non-gyroscopic building
(g = 0), a 1-DOF oscillator, a damped free-flying spacecraft with a
rigid-body attitude mode and a rotor on damped, cross-coupled bearings above
its onset of instability -- through ``modes``, ``calibrate``, ``observe``,
``simulate`` (each law, with ``--out``, and through the observer),
``compare``, ``report`` and ``campbell``, in this process (`workbench.cli.main`). Each run
must succeed where the design has what the command needs, and otherwise end
in one line naming what is missing; its outputs are checked.
benchmarks/command_matrix.py prints the wall time of each cell.
"""

import json
import os
import re

import pandas as pd
import pytest
from conftest import ROOT

from workbench import load_design
from workbench.cli import main
from workbench.laws.registry import LAWS

DESIGNS = [
    "dual_spin_1979",
    "dual_spin_actuators",
    "dual_spin_panels",
    "rotor",
    "spinning_chain",
    "shear_building",
    "oscillator",
    "free_flyer",
    "magnetic_bearing_rotor",
]


def path_of(name):
    return ROOT / "designs" / f"{name}.toml"


def run(capsys, *argv):
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _check_files(folder):
    """Every file written is non-empty and has the umask's mode."""
    files = [path for path in folder.rglob("*") if path.is_file()]
    assert files
    for path in files:
        assert path.stat().st_size > 0, path
        assert path.stat().st_mode & 0o777 == 0o666 & ~_umask(), path
    return files


@pytest.mark.parametrize("name", DESIGNS)
def test_modes(name, capsys):
    status, out, err = run(capsys, "modes", path_of(name), "--json")
    assert status == 0, err
    record = json.loads(out)
    assert len(record["frequencies"]) == load_design(path_of(name)).system().n
    assert record["orthonormality_residual"] < 1e-10
    status, out, _ = run(capsys, "modes", path_of(name))
    assert status == 0 and "frequency [rad/s]" in out


@pytest.mark.parametrize("name", DESIGNS)
def test_calibrate_where_it_applies(name, capsys):
    status, out, err = run(capsys, "calibrate", path_of(name))
    if load_design(path_of(name)).calibration is None:
        assert status == 2 and err.count("\n") == 1 and "no [calibration] table" in err
    else:
        assert status == 0 and "fitted" in out


@pytest.mark.parametrize("name", DESIGNS)
def test_observe(name, capsys):
    status, out, err = run(capsys, "observe", path_of(name), "--json")
    if load_design(path_of(name)).observer is None:
        assert status == 2 and err.count("\n") == 1 and "no [observer] table" in err
        return
    assert status == 0, err
    record = json.loads(out)
    assert record["max_error"] < 1e-6 * max(abs(complex(*p)) for p in record["requested"])


def _simulations():
    for name in DESIGNS:
        design = load_design(path_of(name))
        for law in design.laws:
            yield name, law, False
            if design.observer is not None:
                yield name, law, True


@pytest.mark.parametrize(
    ("name", "law", "observer"),
    list(_simulations()),
    ids=[f"{n}-{law}{'-observer' if o else ''}" for n, law, o in _simulations()],
)
def test_simulate_writes_its_figures(name, law, observer, capsys, tmp_path):
    design = load_design(path_of(name))
    argv = ["simulate", path_of(name), "--law", law, "--out", tmp_path, "--json"]
    status, out, err = run(capsys, *(argv + (["--observer"] if observer else [])))
    assert status == 0, err
    record = json.loads(out)
    assert len(record["modes"]) == design.system().n
    assert all(("settled" in mode) for mode in record["modes"])
    files = {path.name for path in _check_files(tmp_path)}
    figures = {name for name in files if name.endswith(".png")}
    assert figures, files
    states = set(design.system().state_names)
    for figure in figures:  # each figure is of a state of this plant, or a phase plane
        signal = re.sub(r"^.*?_(?=(phase_plane_\d+|[^_]+(_dot)?)\.png$)", "", figure)[:-4]
        assert signal in states or signal.startswith("phase_plane_"), figure
    assert any(name.endswith("_metrics.csv") for name in files)


@pytest.mark.parametrize("name", DESIGNS)
def test_compare(name, capsys):
    status, out, err = run(capsys, "compare", path_of(name), "--json")
    assert status == 0, err
    records = json.loads(out)
    design = load_design(path_of(name))
    expected = {"lqr"}
    laws = {spec.kind for spec in design.laws.values()}
    expected |= {f"modal_{LAWS[kind].name}" for kind in laws}
    if any(LAWS[kind].is_linear for kind in laws):
        expected.add("pole_placement")
    if design.observer is not None:
        expected |= {f"{e}_observer" for e in expected if e != "lqr"}
    assert {record["design"] for record in records} == expected
    for record in records:
        assert record["settled"] == (record["settling time [s]"] is not None)


@pytest.mark.parametrize("name", DESIGNS)
def test_report(name, capsys, tmp_path):
    out = tmp_path / "report"
    status, _, err = run(capsys, "report", path_of(name), "--out", out)
    assert status == 0, err
    _check_files(out)
    markdown = (out / "report.md").read_text(encoding="utf-8")
    comparison = pd.read_csv(out / "data" / "comparison.csv", index_col=0)
    for design in comparison.index:  # the report names every design of the comparison
        assert design in markdown, design
    paper = name in ("dual_spin_1979", "dual_spin_actuators")  # the paper's own plant
    assert ("The paper's misprints" in markdown) == paper
    assert ("## Actuator placement" in markdown) == (
        load_design(path_of(name)).placement is not None
    )
    assert "Design cost" not in markdown  # no timings unless asked
    for figure in (out / "figures").glob("response_*.png"):  # each figure has its signals
        signal = figure.stem.removeprefix("response_")
        data = pd.read_csv(out / "data" / f"figure_{figure.stem}.csv")
        assert signal in data.columns
        assert set(data["design"]) == set(comparison.index)
    assert len(list((out / "figures").glob("*.png"))) >= 4


@pytest.mark.parametrize("name", DESIGNS)
def test_campbell(name, capsys):
    design = load_design(path_of(name))
    status, out, err = run(capsys, "campbell", path_of(name), "--points", 11, "--json")
    if design.spin_rate is None:
        assert status == 2 and err.count("\n") == 1 and "no spin rate" in err
        return
    assert status == 0, err
    record = json.loads(out)
    assert len(record["spin_rates"]) == 11
    if name == "magnetic_bearing_rotor":  # designs/magnetic_bearing_rotor.toml: 382.59 rad/s
        assert record["onset"] == pytest.approx(382.58995621466556, rel=1e-8)


@pytest.mark.parametrize("name", DESIGNS)
def test_place(name, capsys):
    design = load_design(path_of(name))
    status, out, err = run(capsys, "place", path_of(name), "--json")
    if design.placement is None:
        assert status == 2 and err.count("\n") == 1 and "needs a [placement] table" in err
        return
    assert status == 0, err
    record = json.loads(out)
    assert record["count"] == design.placement.count
    assert all(len(best["actuators"]) == record["count"] for best in record["best"])
    assert set(record["best"][0]["actuators"]) <= set(design.placement.candidates.names)


def test_nothing_outside_the_papers_modules_names_its_coordinates():
    """The package names the paper's coordinates only in its modules of the
    dual-spin spacecraft (Secs. V-VII: plant/spacecraft.py, plant/panel.py,
    plant/locations.py, plant/paper_1979.py) and the paper's design files."""
    package = ROOT / "workbench"
    allowed = {
        package / "plant" / name
        for name in ("spacecraft.py", "paper_1979.py", "panel.py", "locations.py")
    }
    found = [
        f"{path.relative_to(ROOT)}:{number}"
        for path in package.rglob("*.py")
        if path not in allowed
        for number, line in enumerate(path.read_text().splitlines(), 1)
        if re.search(r"\b(theta[12]|zeta[1-6])(_dot)?\b", line)
    ]
    assert found == []
