"""A design on a reduced model of a sparse plant read from files, end to end."""

import json

import numpy as np
import pytest
import scipy.sparse

from workbench import compare, load_design
from workbench.cli import main
from workbench.errors import DesignFileError
from workbench.plant.synthetic import spinning_lattice

DESIGN = """
name = "lattice"

[plant]
model = "files"
m = "m.npz"
g = "g.npz"
k = "k.npz"
coordinates = {names}

[reduction]
modes = 6

[laws.damp]
kind = "modal_damping"
rates = 0.4

[simulation]
initial_state = {state}
duration = 20.0
time_step = 0.05

[observer]
sensors = ["x1", "y1", "x60", "y60"]
poles = {poles}

[actuators.Fx]
influence = {{ x1 = 1.0 }}

[actuators.Fy]
influence = {{ y1 = 1.0 }}

[actuators.Gx]
influence = {{ x60 = 1.0 }}

[comparison]
designed_modes = 3
sample_time = 0.05
"""


def write(folder, lattice, state, poles):
    for name in "mgk":
        scipy.sparse.save_npz(
            folder / f"{name}.npz", scipy.sparse.csr_array(getattr(lattice, name))
        )
    text = DESIGN.format(
        state=json.dumps(state), poles=json.dumps(poles), names=json.dumps(lattice.coordinates)
    )
    (folder / "lattice.toml").write_text(text, encoding="utf-8")
    return folder / "lattice.toml"


@pytest.fixture(scope="module")
def design(tmp_path_factory):
    folder = tmp_path_factory.mktemp("lattice")
    lattice = spinning_lattice(8, 10)  # n = 160
    state = [0.0] * lattice.n + [0.01 * np.sin(0.1 * j) for j in range(lattice.n)]
    # 4 retained coordinates + 6 interior modes: 10 modes, one pole pair each
    poles = [[-0.5, 0.5 + 0.5 * r] for r in range(10)]
    return load_design(write(folder, lattice, state, poles))


def test_the_design_runs_on_the_reduced_model(design):
    assert design.full_system().n == 160 and design.system().n == 10
    assert design.system().coordinates[:4] == ("x1", "y1", "x60", "y60")
    assert design.actuators.influence.shape == (10, 3)
    assert design.modes().n == 10


def test_every_law_simulates_on_the_reduced_model(design, capsys):
    """The interior coordinates are named apart from the modal coordinates
    (cb<r>, not eta<r>): every signal of a closed loop has its own name, and
    `workbench simulate` runs the law; `workbench observe` designs the observer."""
    assert design.system().coordinates[4:] == tuple(f"cb{r}" for r in range(1, 7))
    labels = design.closed_loop("damp").system.output_labels
    assert len(set(labels)) == len(labels)
    assert main(["simulate", str(design.path), "--law", "damp", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert len(record["w_final"]) == 20  # the 10 modes of the reduced model
    assert [mode["mode"] for mode in record["modes"]] == list(range(1, 11))
    assert main(["observe", str(design.path)]) == 0


def test_compare_shows_the_spillover_into_the_modes_not_designed(design):
    comparison = compare(design)
    table = comparison.spillover
    assert len(table) == design.system().n  # one row per mode of the reduced model
    assert table["designed"].tolist() == [True] * 3 + [False] * 7
    # LQR on the lowest 3 modes damps them; the others keep (near) zero real parts
    lqr = table["Re lqr"].to_numpy()
    assert np.all(lqr[:3] < -1e-3)
    # the same poles, by a second route: the reduced observer loop's eigenvalues
    assert np.isclose(
        lqr.max(),
        comparison.reduced.set_index("design").loc[
            "lqr", "max Re, reduced design + reduced observer"
        ],
        rtol=1e-9,
        atol=1e-12,
    )


def test_modes_lists_the_reduced_model_against_the_full_one(design, capsys):
    assert main(["modes", str(design.path), "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    reduced = np.array(record["frequencies"])
    full = np.array(record["reduction"]["full_frequencies"])
    assert record["reduction"]["full_n"] == 160 and reduced.size == full.size == 10
    assert np.all(reduced >= full * (1 - 1e-9))  # Rayleigh-Ritz: from above
    assert abs(reduced[0] / full[0] - 1) < 1e-3


def test_an_unknown_coordinate_of_a_large_plant_gets_a_short_message(tmp_path):
    lattice = spinning_lattice(8, 10)
    path = write(tmp_path, lattice, [0.0] * 320, [[-0.5, 1.0]] * 10)
    path.write_text(path.read_text().replace("x60 = 1.0", "x999 = 1.0"), encoding="utf-8")
    with pytest.raises(DesignFileError, match=r"unknown key\(s\): x999") as error:
        load_design(path)
    assert len(str(error.value)) < 400 and "(160 in all)" in str(error.value)


def test_a_large_plant_without_reduction_is_refused(tmp_path):
    lattice = spinning_lattice(40, 30)  # n = 2400, above DENSE_LIMIT
    for name in "mgk":
        scipy.sparse.save_npz(
            tmp_path / f"{name}.npz", scipy.sparse.csr_array(getattr(lattice, name))
        )
    (tmp_path / "big.toml").write_text(
        'name = "big"\n[plant]\nmodel = "files"\nm = "m.npz"\ng = "g.npz"\nk = "k.npz"\n',
        encoding="utf-8",
    )
    with pytest.raises(DesignFileError, match=r"plant: the plant has n = 2400 .*\[reduction\]"):
        load_design(tmp_path / "big.toml")


def test_the_report_lists_the_reduction_and_the_spillover_by_mode(design, tmp_path):
    out = tmp_path / "report"
    assert main(["report", str(design.path), "--out", str(out)]) == 0
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "reduced model ([reduction]) of the 160-coordinate plant" in html
    reduction = (out / "data" / "reduction.csv").read_text().splitlines()
    spillover = (out / "data" / "spillover-by-mode.csv").read_text().splitlines()
    assert len(reduction) == 1 + 10 and len(spillover) == 1 + 10  # never 2n rows
    assert spillover[0].startswith("mode,frequency [rad/s],designed,Re ")
