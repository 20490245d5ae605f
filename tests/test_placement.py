"""Sec. V: panel shapes and Eq. (62), actuators by location (Eqs. 39-50), and
the placement search (workbench/plant/panel.py, plant/locations.py,
analysis/placement.py).

The routes checked against each other:

- the closed-form integrals of Eq. (62) against Gauss-Legendre quadrature
  of the shapes themselves (converged: two orders agree);
- each ``B_q`` column of Eqs. (50) against the virtual work of a unit force
  computed from its definition, ``F . (delta theta x r_P + delta u(P))``
  with ``delta theta_3`` of Eq. (47) (Eq. 39);
- every fast placement score against a direct computation from scratch
  (least squares, `realize`, a Lyapunov solve, `eig` of the realized loop);
- the greedy + swap search against the exhaustive one.
"""

import json
import math

import numpy as np
import pytest
import scipy.linalg
from conftest import ROOT

import workbench as wb
from workbench.analysis.placement import (
    CRITERIA,
    evaluate_placement,
    placement_curve,
    placement_problem,
    search_placement,
)
from workbench.cli import main
from workbench.errors import ArgumentError, DesignFileError
from workbench.laws import realize
from workbench.plant.locations import ForceAt, TorqueOn, influence_column, spin_axis_influence
from workbench.plant.panel import MODE_FAMILIES, CantileverPanel, ShapeTable

PANEL_DESIGN = ROOT / "designs" / "dual_spin_panels.toml"
CHAIN_DESIGN = ROOT / "designs" / "spinning_chain.toml"

#: The panel of designs/dual_spin_panels.toml.
PANEL = CantileverPanel(60.0, 20.0, 1.0, 20.0, 70181.78593, 188896.447, 24942.70213)

CRAFT = wb.DualSpinSpacecraft.from_panel(
    PANEL,
    rotor_transverse_inertia=400.0,
    rotor_axial_inertia=2000.0,
    inertia=(2500.0, 8000.0, 12000.0),
    spin_rate=6.279995832,
)


def gauss_nodes(panel, along, across):
    """Gauss-Legendre nodes on the panel and their mass weights (one panel)."""
    x, wx = np.polynomial.legendre.leggauss(along)
    y, wy = np.polynomial.legendre.leggauss(across)
    x = (x + 1.0) / 2.0 * panel.length
    y = y / 2.0 * panel.width
    density = panel.mass / (panel.length * panel.width)
    points = np.array([[xi, yj] for xi in x for yj in y])
    weights = np.array(
        [wi * wj * density * panel.length * panel.width / 4.0 for wi in wx for wj in wy]
    )
    return points, weights


def quadrature_integrals(panel, along, across):
    """Eq. (62) over both panels by quadrature of `panel.values`."""
    points, weights = gauss_nodes(panel, along, across)
    u_y, u_z = panel.values(points)
    shapes = u_y + u_z
    x, y = points[:, 0], points[:, 1]
    masses = 2.0 * (shapes**2 * weights).sum(axis=1)
    cross = 2.0 * ((u_y * weights) @ u_y.T + (u_z * weights) @ u_z.T)
    a = 2.0 * (shapes * (panel.root_radius + x) * weights).sum(axis=1)
    b = 2.0 * (shapes * y * weights).sum(axis=1)
    return masses, a, b, cross


def test_panel_integrals_match_converged_quadrature():
    integrals = PANEL.integrals()
    coarse = quadrature_integrals(PANEL, 40, 4)
    fine = quadrature_integrals(PANEL, 80, 6)
    for closed, low, high in zip(
        (integrals.modal_masses, integrals.a, integrals.b), coarse[:3], fine[:3], strict=True
    ):
        scale = np.abs(closed).max()
        assert np.abs(low - high).max() <= 1e-13 * scale  # converged
        assert np.abs(closed - high).max() <= 1e-10 * scale
    cross = fine[3]
    assert np.abs(cross - np.diag(np.diag(cross))).max() <= 1e-12 * np.diag(cross).max()


def test_paper_zero_pattern_and_stiffness_normalization():
    integrals = PANEL.integrals()
    assert [integrals.a[i] for i in (2, 5)] == [0.0, 0.0]  # a3, a6: torsion
    assert [integrals.b[i] for i in (0, 1, 3, 4)] == [0.0] * 4  # b1, b2, b4, b5: bending
    # the paper's normalization: m_i Lambda_i^2 = 2 (unit modal stiffness, two panels)
    np.testing.assert_allclose(integrals.modal_masses * PANEL.frequencies() ** 2, 2.0, rtol=1e-12)


def test_modal_stiffness_from_the_shapes_curvature():
    """``EI int phi''^2 dx = 1`` and ``GJ int Theta'^2 dx = 1`` per panel, by
    finite differences of the shapes: the frequencies and the normalization
    agree with the rigidities."""
    x, wx = np.polynomial.legendre.leggauss(60)
    x = (x + 1.0) / 2.0 * PANEL.length * (1 - 2e-3) + 1e-3 * PANEL.length
    weights = wx * PANEL.length * (1 - 2e-3) / 2.0
    h = 1e-3 * PANEL.length

    def shapes(xs, y=0.0):
        points = np.column_stack([xs, np.full_like(xs, y)])
        u_y, u_z = PANEL.values(points)
        return u_y + u_z

    curvature = (shapes(x + h) - 2 * shapes(x) + shapes(x - h)) / h**2
    half = PANEL.width / 2.0
    twist = (shapes(x + h / 2, half) - shapes(x - h / 2, half)) / h / half  # Theta'
    for i, (family, _) in enumerate(MODE_FAMILIES):
        if family == "torsion":
            stiffness = PANEL.torsional_rigidity * (twist[i] ** 2 * weights).sum()
        else:
            rigidity = (
                PANEL.out_of_plane_rigidity if family == "out_of_plane" else PANEL.in_plane_rigidity
            )
            stiffness = rigidity * (curvature[i] ** 2 * weights).sum()
        # the integral misses [0, 1e-3 L] and [L - 1e-3 L, L]: a few 1e-3 at most
        assert stiffness == pytest.approx(1.0, rel=5e-3), (i, stiffness)


def virtual_work_column(craft, point, components):
    """Eq. (39) from its definition: for each unit virtual displacement
    ``delta q = e_j``, the work ``F . delta R_P`` of a unit force at P."""
    x, y = point
    r = np.array([craft.shapes.root_radius + x, y, 0.0])
    force = np.array([0.0, *components])
    u_y, u_z = craft.shapes.values([point])
    in_plane = np.array([family == "in_plane" for family, _ in MODE_FAMILIES])
    column = np.zeros(8)
    for j in range(8):
        dq = np.zeros(8)
        dq[j] = 1.0
        dzeta = dq[2:]
        # Eq. (47): delta theta_3 = -(1/C) int (R + x) delta u_y dm
        dtheta3 = -(craft.a[in_plane] @ dzeta[in_plane]) / craft.inertia[2]
        dtheta = np.array([dq[0], dq[1], dtheta3])
        du = np.array([0.0, u_y[:, 0] @ dzeta, u_z[:, 0] @ dzeta])
        column[j] = force @ (np.cross(dtheta, r) + du)
    return column


@pytest.mark.parametrize(
    "point", [(60.0, 10.0), (60.0, 0.0), (33.3, -7.5), (5.0, 9.9), (47.0, 2.0)]
)
@pytest.mark.parametrize("direction", ["y", "z", "yz", (0.3, -0.9)])
def test_force_columns_are_the_virtual_work(point, direction):
    actuator = ForceAt(point, direction)
    column = influence_column(actuator, CRAFT)
    expected = virtual_work_column(CRAFT, point, actuator.components)
    assert np.abs(column - expected).max() <= 1e-12 * np.abs(expected).max()


def test_torque_columns():
    np.testing.assert_array_equal(influence_column(TorqueOn("x"), CRAFT), np.eye(8)[0])
    np.testing.assert_array_equal(influence_column(TorqueOn("y"), CRAFT), np.eye(8)[1])


@pytest.mark.parametrize("y", [-10.0, -3.0, 0.0, 6.0])
def test_a_force_on_the_root_line_is_a_rigid_body_torque(y):
    """At x = 0 every shape vanishes: F_z is the torque r x F on the platform,
    F_y the spin-axis torque R F_y, which reaches the panels through theta_3."""
    radius = CRAFT.shapes.root_radius
    torque_x, torque_y = (influence_column(TorqueOn(axis), CRAFT) for axis in "xy")
    out_of_plane = influence_column(ForceAt((0.0, y), "z"), CRAFT)
    np.testing.assert_allclose(out_of_plane, y * torque_x - radius * torque_y, atol=1e-15)
    in_plane = influence_column(ForceAt((0.0, y), "y"), CRAFT)
    spin_axis_torque = np.concatenate([[0.0, 0.0], spin_axis_influence(CRAFT)])  # M_z = 1
    np.testing.assert_allclose(in_plane, radius * spin_axis_torque, atol=1e-15)


def test_panel_design_file_builds_the_same_plant_and_columns():
    design = wb.load_design(PANEL_DESIGN)
    craft = design.plant
    np.testing.assert_allclose(craft.a, CRAFT.a, rtol=1e-12)
    np.testing.assert_allclose(craft.appendage_frequencies, CRAFT.appendage_frequencies, rtol=1e-12)
    # the first frequency of each family is the paper's
    np.testing.assert_allclose(
        craft.appendage_frequencies[:3], [2.004177049462264, 3.28803, 5.5472358289993995], rtol=1e-9
    )
    expected = {
        "T_x": TorqueOn("x"),
        "T_y": TorqueOn("y"),
        "F_tip_z": ForceAt((60.0, 10.0), "z"),
        "F_tip_y": ForceAt((60.0, 0.0), "y"),
    }
    for name, actuator in expected.items():
        column = design.actuators.influence[:, design.actuators.names.index(name)]
        np.testing.assert_allclose(column, influence_column(actuator, craft), rtol=0, atol=1e-15)
    assert design.actuators.unit_of("F_tip_z") == "kg·cm/s²"


def test_panel_design_modes_from_modal_analysis():
    """The frequencies come from `modal_analysis`, and agree with the
    eigenvalues of the first-order state matrix."""
    design = wb.load_design(PANEL_DESIGN)
    modes = design.modes()
    system = design.system()
    eigenvalues = np.linalg.eigvals(system.state_matrices("Q")[0])
    np.testing.assert_allclose(
        np.sort(np.abs(eigenvalues.imag))[::2], modes.frequencies, rtol=1e-10
    )
    residuals = modes.residuals()
    assert residuals.orthonormality < 1e-12 and residuals.decoupling < 1e-12


def shape_table_of(panel, along=60, across=4, **options):
    points, weights = gauss_nodes(panel, along, across)
    u_y, u_z = panel.values(points)
    return ShapeTable(points, weights, u_y, u_z, panel.root_radius, **options)


def test_shape_table_integrals_and_checks():
    table = shape_table_of(PANEL)
    integrals, closed = table.integrals(), PANEL.integrals()
    for got, want in zip(
        (integrals.modal_masses, integrals.a, integrals.b),
        (closed.modal_masses, closed.a, closed.b),
        strict=True,
    ):
        assert np.abs(got - want).max() <= 1e-10 * np.abs(want).max()
    craft = CRAFT.replace(shapes=table)  # a, b, m_i of the panel: accepted
    node = tuple(table.points[17])
    np.testing.assert_allclose(
        influence_column(ForceAt(node, "z"), craft),
        influence_column(ForceAt(node, "z"), CRAFT),
        rtol=1e-12,
        atol=1e-15,
    )
    with pytest.raises(ArgumentError, match="not a node of the shape table"):
        influence_column(ForceAt((12.3456, 0.1), "z"), craft)
    wrong_a = CRAFT.a.copy()
    wrong_a[0] *= 1.01
    with pytest.raises(
        ArgumentError,
        match=r"the plant.s a: a1 is 50.1825 in the plant and 49.6856 from the shapes",
    ):
        CRAFT.replace(a=wrong_a, shapes=table)
    mixed = np.array(table.u_z)
    mixed[0] += 0.1 * mixed[3]  # mode 1 no longer orthogonal to mode 4
    with pytest.raises(ArgumentError, match="zeta1 and zeta4 are not orthogonal|disagree"):
        wb.DualSpinSpacecraft(
            **{
                **_values(CRAFT),
                "shapes": ShapeTable(table.points, table.masses, table.u_y, mixed, 20.0),
            }
        )
    impure = np.array(table.u_y)
    impure[0] = 1e-3  # an out-of-plane mode with in-plane motion
    with pytest.raises(ArgumentError, match="zeta1 .* must have u_z only"):
        ShapeTable(table.points, table.masses, impure, table.u_z, 20.0)


def _values(craft):
    return {
        name: getattr(craft, name)
        for name in (
            "rotor_transverse_inertia",
            "rotor_axial_inertia",
            "inertia",
            "spin_rate",
            "appendage_frequencies",
            "modal_masses",
            "a",
            "b",
        )
    }


def _shape_design(tmp_path, scale_a=1.0):
    """A design file with [plant.shapes] sampled from the panel (FE-like data)."""
    table = shape_table_of(PANEL, along=30, across=3)

    def numbers(values):
        return "[" + ", ".join(repr(float(v)) for v in values) + "]"

    rows = lambda matrix: "[" + ", ".join(numbers(row) for row in matrix) + "]"  # noqa: E731
    a = CRAFT.a * np.array([scale_a, 1, 1, 1, 1, 1])
    text = f"""
name = "shapes"
[plant]
model = "dual_spin"
rotor_transverse_inertia = 400.0
rotor_axial_inertia = 2000.0
inertia = [2500.0, 8000.0, 12000.0]
spin_rate = 6.279995832
appendage_frequencies = {numbers(CRAFT.appendage_frequencies)}
modal_masses = {numbers(CRAFT.modal_masses)}
a = {numbers(a)}
b = {numbers(CRAFT.b)}
[plant.shapes]
root_radius = 20.0
points = {rows(table.points)}
masses = {numbers(table.masses)}
u_y = {rows(table.u_y)}
u_z = {rows(table.u_z)}
[actuators.F]
kind = "force"
point = {numbers(table.points[-1])}
direction = "z"
[placement]
torques = ["x", "y"]
[placement.candidates.F_node]
kind = "force"
point = {numbers(table.points[40])}
direction = "yz"
"""
    path = tmp_path / "shapes.toml"
    path.write_text(text)
    return path, table


def test_design_file_with_shapes_as_data(tmp_path):
    path, table = _shape_design(tmp_path)
    design = wb.load_design(path)
    assert isinstance(design.plant.shapes, ShapeTable)
    np.testing.assert_allclose(
        design.actuators.influence[:, 0],
        influence_column(ForceAt(tuple(table.points[-1]), "z"), CRAFT),
        rtol=1e-9,
        atol=1e-12,
    )
    assert design.placement.candidates.names == ("Tx", "Ty", "F_node")
    bad, _ = _shape_design(tmp_path, scale_a=1.001)
    with pytest.raises(DesignFileError, match=r"plant.shapes: their integrals .* a1"):
        wb.load_design(bad)


@pytest.mark.parametrize(
    "actuator, message",
    [
        ('kind = "jet"', 'expected "torque" .* or "force"'),
        ('kind = "torque"\naxis = "z"', "axis: expected one of 'x', 'y'"),
        ('kind = "force"\npoint = [61.0, 0.0]\ndirection = "z"', r"off the panel \(0 <= x <= 60"),
        ('kind = "force"\npoint = [30.0, 0.0]\ndirection = "x"', "direction: expected one of"),
        ('kind = "force"\npoint = [30.0, 0.0]\ndirection = [0.0, 0.0]', "nonzero"),
        ('kind = "force"\npoint = [30.0]\ndirection = "y"', "expected 2 numbers"),
        ('kind = "torque"\naxis = "x"\ninfluence = { theta1 = 1.0 }', "unknown key"),
    ],
)
def test_bad_located_actuators(tmp_path, actuator, message):
    text = PANEL_DESIGN.read_text()
    start = text.index("[actuators.T_x]")
    end = text.index("[actuators.T_y]")
    path = tmp_path / "bad.toml"
    path.write_text(text[:start] + f"[actuators.T_x]\n{actuator}\n" + text[end:])
    with pytest.raises(DesignFileError, match=message) as caught:
        wb.load_design(path)
    assert "\n" not in str(caught.value)


def test_located_actuators_need_a_dual_spin_plant_with_shapes(tmp_path):
    rotor = (ROOT / "designs" / "rotor.toml").read_text()
    path = tmp_path / "rotor.toml"
    path.write_text(rotor + '\n[actuators.T]\nkind = "torque"\naxis = "x"\n')
    with pytest.raises(DesignFileError, match="need a dual_spin plant"):
        wb.load_design(path)
    paper = (ROOT / "designs" / "dual_spin_actuators.toml").read_text()
    path.write_text(
        paper + '\n[actuators.F]\nkind = "force"\npoint = [1.0, 0.0]\ndirection = "z"\n'
    )
    with pytest.raises(
        DesignFileError, match=r"needs the panels' mode shapes: give \[plant.panel\]"
    ):
        wb.load_design(path)
    path.write_text(paper + "\n[placement]\ngrid = [3, 2]\n")
    with pytest.raises(DesignFileError, match="placement.grid: a grid of candidate points needs"):
        wb.load_design(path)


@pytest.fixture(scope="module")
def panel_problem():
    return placement_problem(wb.load_design(PANEL_DESIGN))


def _random_sets(problem, k, count, seed):
    rng = np.random.default_rng(seed)
    return np.array([rng.choice(problem.candidates.p, k, replace=False) for _ in range(count)])


@pytest.mark.parametrize("designed", [8, 5])
def test_fast_scores_match_direct_computations(panel_problem, designed):
    design = wb.load_design(PANEL_DESIGN)
    problem = placement_problem(design, designed_modes=designed)
    modes, rows = problem.modes, 2 * designed
    closed = (modes.A + problem.law.gain(modes.n))[:rows, :rows]
    checked = 0
    for k in (1, 2, 3, 4, 6):
        sets = _random_sets(problem, k, 12, seed=k)
        fast = {criterion: problem.scores(sets, criterion) for criterion in CRITERIA}
        reached = problem.reaches_all(sets)
        for index, chosen in enumerate(sets):
            columns = problem.candidates.influence[:, chosen]
            modal = modes.P.T @ np.vstack([columns, np.zeros_like(columns)])  # from scratch
            singular = np.linalg.svd(modal[:rows], compute_uv=False)
            if singular[-1] < 1e-4 * singular[0]:
                continue  # near the rank cut-off the two routes may keep different ranks
            forces = np.linalg.lstsq(modal[:rows], problem.gain, rcond=None)[0]
            realized = modal @ forces  # 2n x 2r
            intended = np.zeros_like(realized)
            intended[:rows] = problem.gain
            residual = np.linalg.norm(intended - realized) / np.linalg.norm(problem.gain)
            # both routes solve least-squares problems of condition up to 1e4 (the cut-off
            # above): they agree to about 1e4 eps relative (2.4e-11 seen on a residual of 58)
            assert fast["realization"][index] == pytest.approx(residual, rel=1e-9, abs=1e-9)
            loop = np.array(modes.A)
            loop[:, :rows] += realized
            largest = np.linalg.eigvals(loop).real.max()
            assert fast["max_real_part"][index] == pytest.approx(largest, abs=1e-9)
            if reached[index]:  # and through `realize` (which refuses unreachable sets)
                actuators = wb.Actuators([f"a{j}" for j in range(k)], columns)
                realization = realize(modes, actuators, problem.law, designed_modes=designed)
                assert fast["realization"][index] == pytest.approx(
                    realization.residual, rel=1e-9, abs=1e-9
                )
            gramian = scipy.linalg.solve_continuous_lyapunov(closed, -modal[:rows] @ modal[:rows].T)
            smallest = np.linalg.eigvalsh(gramian)
            assert abs(fast["gramian"][index] - smallest[0]) <= 1e-9 * smallest[-1]
            pair = np.sqrt((modal[:rows] ** 2).reshape(designed, -1).sum(axis=1))
            assert fast["reach"][index] == pytest.approx(pair.min(), rel=1e-12)
            checked += 1
    assert checked >= 15


def test_realization_residual_bound(panel_problem):
    """With equal rates on every mode, k actuators realize at most k of the n
    modal forces: residual >= sqrt(1 - k/n) (the top k singular values)."""
    for k in (1, 2, 3):
        scores = panel_problem.scores(_random_sets(panel_problem, k, 300, seed=10 + k))
        assert scores.min() >= math.sqrt(1 - k / 8) - 1e-12


@pytest.mark.parametrize("criterion", list(CRITERIA))
@pytest.mark.parametrize("k", [1, 2, 3])
def test_greedy_swap_agrees_with_exhaustive_on_small_cases(panel_problem, criterion, k):
    """On the panel design (56 candidates): up to 27,720 sets."""
    exhaustive = search_placement(panel_problem, k, criterion, method="exhaustive")
    greedy = search_placement(panel_problem, k, criterion, method="greedy+swap")
    assert exhaustive.tried == math.comb(panel_problem.candidates.p, k)
    assert all(len(names) == k for names, _ in greedy.best + exhaustive.best)
    assert greedy.score == pytest.approx(exhaustive.score, rel=1e-9, abs=1e-12)
    # and the exhaustive optimum is the best of every set (brute force)
    sets = np.array(
        list(__import__("itertools").combinations(range(panel_problem.candidates.p), k))
    )
    values = panel_problem.scores(sets, criterion)
    values = np.where(panel_problem.reaches_all(sets), values, np.nan)
    best = np.nanmin(values) if CRITERIA[criterion][0] == "min" else np.nanmax(values)
    assert exhaustive.score == pytest.approx(best, rel=1e-12, abs=1e-15)


def test_search_on_a_matrices_design_with_a_candidate_table():
    design = wb.load_design(CHAIN_DESIGN)
    problem = placement_problem(design)
    for criterion in ("gramian", "realization", "reach"):
        for k in (2, 3):
            exhaustive = search_placement(problem, k, criterion, method="exhaustive")
            greedy = search_placement(problem, k, criterion, method="greedy+swap")
            assert greedy.score == pytest.approx(exhaustive.score, rel=1e-9)
    assert problem.designed_modes == design.placement.designed_modes


def test_unreachable_sets_do_not_compete(panel_problem):
    """Forces in y reach only the in-plane modes: no single y or z force
    reaches every mode, so with reach_all no such set wins."""
    result = search_placement(panel_problem, 1, "realization")
    assert result.actuators[0].startswith("Fyz_")
    loose = search_placement(panel_problem, 1, "realization", reach_all=False)
    assert loose.score <= result.score
    z_only = wb.Actuators(
        ["Tx", "Ty"],
        panel_problem.candidates.influence[
            :, [panel_problem.names.index("Tx"), panel_problem.names.index("Ty")]
        ],
    )
    design = wb.load_design(PANEL_DESIGN)
    with pytest.raises(ArgumentError, match="no set of 2 of the 2 candidates reaches every"):
        search_placement(placement_problem(design, z_only), 2)


def test_curve_and_evaluation(panel_problem):
    design = wb.load_design(PANEL_DESIGN)
    curve = placement_curve(design, range(1, 4), "gramian", problem=panel_problem)
    scores = curve["gramian"].to_numpy()
    assert np.all(np.diff(scores) > 0)  # more actuators, a better best
    best = curve.loc[1, "best set"].split(", ")
    evaluation = evaluate_placement(design, best, problem=panel_problem)
    assert list(evaluation.index) == ["modal_proportional", "lqr"]
    assert evaluation.loc["lqr", "max real part"] < 0  # one actuator stabilizes everything


def test_place_command(capsys):
    status = main(["place", str(PANEL_DESIGN), "--count", "2", "--json"])
    out, err = capsys.readouterr()
    assert status == 0, err
    record = json.loads(out)
    assert set(record) >= {"count", "criterion", "best", "tried", "seconds"}
    assert record["count"] == 2 and len(record["best"][0]["actuators"]) == 2
    assert record["tried"] == math.comb(56, 2)
    status = main(["place", str(CHAIN_DESIGN), "--curve", "--count", "3"])
    out, err = capsys.readouterr()
    assert status == 0, err
    assert "best gramian against the number of actuators" in out
    status = main(["place", str(ROOT / "designs" / "rotor.toml")])
    _, err = capsys.readouterr()
    assert status == 2 and err.count("\n") == 1 and "needs a [placement] table" in err
    status = main(["place", str(PANEL_DESIGN), "--count", "57"])
    _, err = capsys.readouterr()
    assert status == 2 and "--count must be in 1..56" in err


def test_placement_repr_is_short(panel_problem):
    result = search_placement(panel_problem, 2, "gramian")
    text = repr(result)
    assert len(text) <= 300 and "gramian" in text and "exhaustive" in text
    assert "<table" in result._repr_html_()
    assert len(repr(panel_problem)) <= 300


def test_report_section_and_panel_map(tmp_path):
    """The report's placement section: the curve for k = 1..6, the panel map
    marking exactly the chosen set, the closed loops through the best sets."""
    import pandas as pd

    from workbench.report import write_report

    out = tmp_path / "report"
    write_report(PANEL_DESIGN, out)
    curve = pd.read_csv(out / "data" / "placement_curve.csv", index_col=0)
    assert list(curve.index) == [1, 2, 3, 4, 5, 6]
    assert curve["gramian"].is_monotonic_increasing
    assert curve["realization"].is_monotonic_decreasing
    panel_map = pd.read_csv(out / "data" / "figure_panel_map.csv")
    design = wb.load_design(PANEL_DESIGN)
    assert len(panel_map) == design.placement.candidates.p
    assert panel_map["chosen"].sum() == design.placement.count
    evaluation = pd.read_csv(out / "data" / "placement_evaluation.csv", index_col=0)
    assert "k = 1, gramian: lqr" in evaluation.index
    markdown = (out / "report.md").read_text(encoding="utf-8")
    assert "One actuator can realize at most one of the 8 designed modal forces" in markdown


def test_too_many_candidates_are_refused_before_any_work(tmp_path):
    path = tmp_path / "big.toml"
    path.write_text(PANEL_DESIGN.read_text().replace("grid = [6, 3]", "grid = [200, 200]"))
    with pytest.raises(DesignFileError, match=r"placement.grid: 200 x 200 points x 3 directions"):
        wb.load_design(path)


@pytest.mark.parametrize(
    "placement, message",
    [
        ("grid = [6, 3]\ndirections = []", "placement.directions: expected at least one of"),
        ('grid = [6, 3]\ndirections = ["y", "y"]', "placement.directions: repeated: 'y'"),
        ('torques = ["x", "x"]', "placement.torques: repeated: 'x'"),
        ('torques = ["z"]', "placement.torques: expected some of 'x', 'y'; got 'z'"),
        ('torques = ["x"]\nforce_unit = " "', "placement.force_unit: expected a unit"),
        ('grid = [6, 3]\ndirections = ["x"]', "placement.directions: expected some of"),
    ],
)
def test_bad_placement_tables(tmp_path, placement, message):
    text = PANEL_DESIGN.read_text()
    path = tmp_path / "bad.toml"
    path.write_text(text[: text.index("[placement]")] + "[placement]\n" + placement + "\n")
    with pytest.raises(DesignFileError, match=message) as caught:
        wb.load_design(path)
    assert "\n" not in str(caught.value)


def test_gramian_of_an_undamped_designed_mode_is_refused(tmp_path, capsys):
    path = tmp_path / "undamped.toml"
    path.write_text(
        PANEL_DESIGN.read_text().replace(
            "rates = 0.4 ", "rates = [0.4, 0.4, 0.4, 0.4, 0.4, 0.4, 0.4, 0.0] "
        )
    )
    status = main(["place", str(path), "--criterion", "gramian"])
    _, err = capsys.readouterr()
    assert status == 2 and err.count("\n") == 1
    assert "mode 8 has rate 2 zeta w = 0, so its gramian is unbounded" in err
    status = main(["place", str(path), "--criterion", "realization"])  # the others still work
    assert status == 0


def test_scores_check_their_sets(panel_problem):
    with pytest.raises(ArgumentError, match="must not repeat a candidate"):
        panel_problem.scores(np.array([[1, 1]]))
    with pytest.raises(ArgumentError, match=r"candidate indices in 0..55"):
        panel_problem.scores(np.array([[0, 56]]))
    with pytest.raises(ArgumentError, match="integer array"):
        panel_problem.scores(np.array([[0.0, 1.0]]))


def test_unreachable_error_names_the_widest_candidate(panel_problem):
    """y and z forces only: no single one reaches all 8 modes; the message says
    how many the best one reaches."""
    keep = [i for i, name in enumerate(panel_problem.names) if not name.startswith("Fyz")]
    candidates = wb.Actuators(
        [panel_problem.names[i] for i in keep], panel_problem.candidates.influence[:, keep]
    )
    problem = placement_problem(wb.load_design(PANEL_DESIGN), candidates)
    with pytest.raises(ArgumentError, match=r"one candidate reaches at most 6 of the 8, Fz_"):
        search_placement(problem, 1)


def test_shape_table_errors_name_their_key(tmp_path):
    path, _ = _shape_design(tmp_path)
    text = path.read_text()
    path.write_text(text.replace("\nmasses = [", "\nmasses = [1.0, ", 1))
    with pytest.raises(DesignFileError, match=r"plant.shapes.masses: masses has 91 entries"):
        wb.load_design(path)
    path.write_text(text.replace("point = [", "point = [12.3456, 0.1] #", 1))
    with pytest.raises(
        DesignFileError, match=r"actuators.F.point: the point \(12.3456, 0.1\) is not"
    ):
        wb.load_design(path)


def test_curve_refuses_a_bad_argument_rather_than_reporting_no_set(panel_problem):
    """Only "no set reaches every mode" becomes a NaN row; other errors surface."""
    design = wb.load_design(PANEL_DESIGN)
    with pytest.raises(ArgumentError, match="criterion must be one of"):
        placement_curve(design, range(1, 3), "fuel", problem=panel_problem)
    with pytest.raises(ArgumentError, match="exhaustive_limit must be a positive integer"):
        placement_curve(design, range(1, 3), "gramian", problem=panel_problem, exhaustive_limit=0)


def test_the_criteria_lists_agree():
    """The design-file schema, the analysis and the command line (which
    imports only the standard library) name the same criteria."""
    from workbench import cli, schema
    from workbench.analysis import placement

    assert schema.PLACEMENT_CRITERIA == tuple(placement.CRITERIA) == cli.CRITERIA


@pytest.mark.parametrize(
    "edits, expected",
    [
        (  # no single y or z force reaches every mode: [placement] count = 1 has no set
            [
                ('directions = ["y", "z", "yz"]', 'directions = ["y", "z"]'),
                ("count = 2", "count = 1"),
            ],
            "No best set of 1 (`[placement] count`): no set of 1 of the 38 candidates",
        ),
        (  # an undamped designed mode: the gramian has no value
            [
                ("rates = 0.4 ", "rates = [0.4, 0.4, 0.4, 0.4, 0.4, 0.4, 0.4, 0.0] "),
                ('name = "dual_spin_panels"', 'name = "dual_spin_panels"\nallow_unstable = true'),
            ],
            "The gramian criterion is left out",
        ),
    ],
)
def test_report_section_says_what_it_cannot_show(tmp_path, edits, expected):
    """A valid design whose placement has no answer for some question still
    gets its report, which says so (it used to fail with one line)."""
    from workbench.report import build_report

    text = PANEL_DESIGN.read_text()
    for old, new in edits:
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / "design.toml"
    path.write_text(text)
    report = build_report(wb.load_design(path))
    texts = [block.markdown for block in report.blocks if hasattr(block, "markdown")]
    assert any(expected in markdown for markdown in texts), texts[-3:]


def test_the_entry_points_want_a_design():
    from workbench.errors import ArgumentTypeError

    for call in (
        lambda: wb.place_actuators("designs/dual_spin_panels.toml", 2),
        lambda: wb.placement_problem({"plant": None}),
        lambda: wb.placement_curve(None),
    ):
        with pytest.raises(ArgumentTypeError, match="design must be a Design"):
            call()
