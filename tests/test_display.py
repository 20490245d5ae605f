"""Short reprs and compact HTML tables of the result objects (workbench/display.py).

len(repr(x)) before -> after this change (paper's design unless "chain";
measured with the same objects at be91d14, before any edit, and after;
the Design's length depends on the path it was loaded from):

    Design (paper)                      1660 -> 235    (6 lines -> 1)
    Design (chain)                      3359 -> 184    (34 lines -> 1)
    ModalBasis (paper / chain)      147, 153 -> 144, 145
    ObserverDesign (paper / chain)    98, 56 -> 134, 125
    ModalRealization modal_proportional   99 -> 191
    ModalRealization modal_relay         234 -> 157
    ModalRealization modal_proportional_observer 98 -> 234
    ModalRealization modal_relay_observer 235 -> 200
    StateFeedbackDesign lqr               65 -> 95
    StateFeedbackDesign pole_placement    73 -> 128
    CoupledObserverDesign                138 -> 154
    ObserverBasedDesign                  252 -> 148
    Trajectory (lqr / modal_relay)    88, 91 -> 88, 105
    Comparison                         21859 -> 145   (328 lines -> 1)
    SimulationResult (relay)              82 -> 138
    LocusResult (21 points, 16 branches) 8306 -> 149   (127 lines -> 1)
    FrequencyResult (200 points, 2 x 3) 47402 -> 132   (645 lines -> 1)
    Report (two headings)                 57 -> 57
    ClosedLoop                            37 -> 37

Every repr is one line of at most 300 characters (`_display.one_line`); the
HTML tables are under 4,000 characters (the per-row tables of ModalBasis,
SimulationResult and Comparison under 8,000, cut at 20 rows).
"""

import html

import numpy as np
import pandas as pd
import pytest
from conftest import PAPER_DESIGN, ROOT

from workbench import GyroscopicSystem, load_design, modal_analysis, simulate
from workbench.analysis.comparison import compare
from workbench.analysis.frequency import frequency_responses
from workbench.analysis.locus import damping_gain_locus, parameter_locus
from workbench.display import MAX_ROWS, clip, fmt, fmt_pole, poles_summary, short_names
from workbench.laws import design_lqr, design_observer, realize
from workbench.report.blocks import Heading, Report, Table, Text

CHAIN_DESIGN = ROOT / "designs" / "spinning_chain.toml"
ROTOR_DESIGN = ROOT / "designs" / "rotor.toml"

HTML_LIMIT = 4000
TABLE_LIMIT = 8000  # ModalBasis, SimulationResult, Comparison: one row per mode or design


def check_display(obj, limit=300, html_limit=HTML_LIMIT):
    """The common checks: a short one-line repr without arrays, a compact
    HTML table without scripts or style sheets. Returns both."""
    text = repr(obj)
    assert len(text) <= limit, (len(text), text)
    assert "\n" not in text and "array(" not in text
    markup = obj._repr_html_()
    assert markup.startswith(("<table", "<div")), markup[:80]
    assert len(markup) < html_limit, len(markup)
    assert "<script" not in markup and "<style" not in markup
    return text, markup


@pytest.fixture(scope="module")
def paper():
    design = load_design(PAPER_DESIGN)
    return design, design.modes()


@pytest.fixture(scope="module")
def chain():
    design = load_design(CHAIN_DESIGN)
    return design, design.modes()


@pytest.fixture(scope="module")
def comparison(paper):
    design, modes = paper
    return compare(design, modes)


@pytest.fixture
def hostile(tmp_path):
    """The rotor's design renamed ``a<b>``, with markup in its description and a law name."""
    text = (
        ROTOR_DESIGN.read_text(encoding="utf-8")
        .replace('name = "rotor"', 'name = "a<b>"')
        .replace(
            'description = "2-DOF gyroscopic rotor"',
            'description = "<script>alert(1)</script> & co"',
        )
        .replace("[laws.damp]", '[laws."d<amp>"]')
    )
    path = tmp_path / "hostile.toml"
    path.write_text(text, encoding="utf-8")
    return load_design(path)


# -- the helpers


def test_helpers_format_to_four_figures_and_shorten_lists():
    assert fmt(0.012071234) == "0.01207"
    assert fmt(3.8374e-5) == "3.837e-05"
    assert fmt(np.float64(2.0)) == "2" and fmt(7) == "7" and fmt(np.int64(7)) == "7"
    assert fmt(None) == "none" and fmt(np.nan) == "nan" and fmt(True) == "True"
    assert fmt(-1 + 2j) == "-1+2j" and fmt(-1 - 2j) == "-1-2j"
    assert fmt_pole(-0.1241 - 1.6571j) == "-0.1241±1.657j" and fmt_pole(-3.0) == "-3"
    assert short_names([f"{a}{i}" for i in range(1, 16) for a in "xy"]) == "x1, y1, ..., y15 (30)"
    assert short_names(["a", "b"]) == "a, b"
    assert clip("x" * 50, 10) == "xxxxxxx..." and clip("a\nb") == "a b"
    poles = [-0.124 + 1.66j, -0.124 - 1.66j, -2.0 + 1.0j, -2.0 - 1.0j, -5.0]
    assert poles_summary(poles) == "slowest pole -0.124±1.66j, worst damping ratio 0.0745"
    assert poles_summary([]) == "no poles"
    # equal real parts: the lowest frequency is the slowest pole shown
    assert poles_summary([-1 + 9j, -1 - 9j, -1 + 2j, -1 - 2j]).startswith("slowest pole -1±2j")


# -- designs and plants


def test_design(paper, chain):
    design, _ = paper
    text, markup = check_display(design)
    for figure in (
        "'dual_spin_1979'",
        "dual_spin n=8",
        "spin rate 6.28 rad/s",
        "proportional (modal_damping)",
        "relay (relay)",
        "observer 8 sensors, dt 0.001 s",
        "actuators 8 (T_theta1, T_theta2, ..., F_zeta6)",
        "[comparison] [report]",
        "dual_spin_1979.toml",
    ):
        assert figure in text, figure
    assert "initial_state" not in text and "description" not in text
    assert "Dual-spin spacecraft with flexible despun panels" in markup
    large, _ = chain
    text, markup = check_display(large)
    assert "'spinning_chain': matrices n=30" in text and "spin rate" not in text
    assert "observer 5 sensors, dt 0.002 s" in text and "actuators 3 (F_x3, F_y7, F_x12)" in text
    assert "[comparison]" in text and "[report]" not in text


def test_design_escapes_its_strings(hostile):
    text, markup = check_display(hostile)
    assert text.startswith("Design('a<b>': matrices n=2")
    assert "a&lt;b&gt;" in markup and "a<b>" not in markup
    assert "d&lt;amp&gt; (modal_damping)" in markup
    assert "&lt;script&gt;alert(1)&lt;/script&gt; &amp; co" in markup


def test_modal_basis(paper, chain):
    for _, modes in (paper, chain):
        text, markup = check_display(modes, html_limit=TABLE_LIMIT)
        residuals = modes.residuals()
        assert text.startswith(f"ModalBasis(n={modes.n}, route='gyroscopic', phase='realizable'")
        assert f"{modes.frequencies[0]:.4g} to {modes.frequencies[-1]:.4g} rad/s" in text
        assert f"orthonormality {residuals.orthonormality:.2g}" in text
        assert f"decoupling {residuals.decoupling:.2g}" in text
        assert markup.startswith("<table") and "frequency [rad/s]" in markup
        shown = min(modes.n, MAX_ROWS)
        assert markup.count("<tr>") == 1 + shown + (modes.n > MAX_ROWS)
    _, large = chain
    assert f"... {large.n - MAX_ROWS} more" in large._repr_html_()


def test_modal_basis_of_200_modes_stays_short():
    system = GyroscopicSystem(np.eye(200), np.zeros((200, 200)), np.diag(np.arange(1.0, 201.0)))
    modes = modal_analysis(system)
    text, markup = check_display(modes, html_limit=TABLE_LIMIT)
    assert "n=200, route='nongyroscopic'" in text and "1 to 14.14 rad/s" in text
    assert "... 180 more" in markup


def test_observer(paper, chain):
    design, modes = paper
    observer = design.design_observer(modes)
    text, markup = check_display(observer)
    assert text.startswith("ObserverDesign(8 sensors: theta1, theta2, ..., zeta6; n=8")
    assert f"max pole error {observer.max_pole_error:.2g}" in text
    assert "slowest pole -1±1.81" in text  # the printed -1 -+ 1.8145i
    assert "dt" not in text
    assert "theta1, theta2, zeta1, zeta2, zeta3, zeta4, zeta5, zeta6" in markup
    large, large_modes = chain
    spec = large.observer
    observer = design_observer(large_modes, spec.sensors, spec.poles, method="sylvester")
    text, _ = check_display(observer)
    assert "5 sensors: x2, y5, ..., x14; n=30" in text
    assert f"max pole error {observer.max_pole_error:.2g}" in text


# -- the designs of the comparison


def test_state_feedback_designs(comparison):
    lqr = comparison.designs["lqr"]
    text, markup = check_display(lqr)
    poles = np.linalg.eigvals(lqr.closed_loop_matrix_on(lqr.system))
    slowest = poles[np.argmax(poles.real)]
    damping = (-poles.real / np.abs(poles)).min()
    assert text.startswith("StateFeedbackDesign('lqr': 8 actuators")
    assert f"slowest pole {slowest.real:.4g}±{abs(slowest.imag):.4g}j" in text
    assert f"worst damping ratio {damping:.3g}" in text
    assert "design_time" not in text and "max pole error" not in text
    assert "design time" not in markup
    placement = comparison.designs["pole_placement"]
    text, _ = check_display(placement)
    error = np.abs(placement.poles - placement.requested).max()
    assert f"max pole error {error:.2g}" in text and "design_time" not in text


def test_coupled_observer_designs(comparison):
    design = comparison.designs["pole_placement_observer"]
    text, markup = check_display(design)
    assert text.startswith("ObserverBasedDesign('pole_placement_observer': 8 actuators; 8 sensors")
    requested = np.concatenate([design.feedback.requested, design.observer.requested])
    assert f"max pole error {np.abs(design.poles - requested).max():.2g}" in text
    assert "slowest pole -0.2±1.657j" in text  # the modal law's -0.2 -+ i sqrt(w1^2 - 0.04)
    assert "design_time" not in text and "pole_placement_observer" in markup
    observer = design.observer
    text, _ = check_display(observer)
    assert text.startswith("CoupledObserverDesign(8 sensors: theta1, theta2, ..., zeta6")
    assert f"max pole error {observer.max_pole_error:.2g}" in text
    assert "design_time" not in text


def test_modal_realizations(comparison, chain):
    proportional = comparison.designs["modal_proportional"]
    text, markup = check_display(proportional)
    assert text.startswith("ModalRealization('modal_proportional': proportional, rates 0.4")
    assert "8 actuators, 8 of 8 modes designed" in text
    assert f"residual {proportional.residual:.4g}, spillover {proportional.spillover:.4g}" in text
    assert poles_summary(proportional.poles) in text
    assert "design_time" not in text and "realization residual" in markup
    relay = comparison.designs["modal_relay_observer"]
    text, _ = check_display(relay)
    assert "relay, gains " in text and "deadbands 0.001" in text
    assert "through an observer of 8 sensors" in text and "slowest pole" not in text
    design, modes = chain
    large = realize(modes, design.actuators, design.law("damping", modes), designed_modes=6)
    text, _ = check_display(large)
    assert "3 actuators, 6 of 30 modes designed" in text
    lqr = design_lqr(modes.system, design.actuators, modes=modes)
    text, _ = check_display(lqr)
    assert text.startswith("StateFeedbackDesign('lqr': 3 actuators; slowest pole")


def test_trajectory(comparison):
    for name in ("lqr", "modal_relay"):
        trajectory = comparison.responses[name]
        text, markup = check_display(trajectory)
        metrics = trajectory.metrics
        assert text.startswith(f"Trajectory({name}: 3001 points to 30 s")
        assert f"settles at {trajectory.settling_time:.4g} s" in text
        for value in (
            trajectory.settling_time,
            metrics.energy,
            metrics.fuel.sum(),
            metrics.peak_force.max(),
        ):
            assert f"<td>{value:.4g}" in markup, value
        assert f"<td>{trajectory.switches}</td>" in markup
    assert "switches" in repr(comparison.responses["modal_relay"])


def test_comparison(comparison):
    text, markup = check_display(comparison, html_limit=TABLE_LIMIT)
    metrics = comparison.metrics
    fastest = metrics["settling time [s]"].idxmin()
    frugal = metrics["fuel"].idxmin()
    assert text.startswith("Comparison(7 designs: modal_proportional, modal_relay, ...")
    assert (
        f"fastest to settle: {fastest} ({metrics.at[fastest, 'settling time [s]']:.4g} s)" in text
    )
    assert f"least fuel: {frugal} ({metrics.at[frugal, 'fuel']:.4g})" in text
    # one row per design, 1 + 5 columns (not the 24 of to_pandas)
    assert markup.count("<tr>") == 1 + len(comparison.designs)
    assert markup.count("<th>") == 6
    for name in comparison.designs:
        assert f"<td>{name}</td>" in markup
    for column in ("settling [s]", "energy", "fuel", "peak force / limit", "max real part"):
        assert f"<th>{column}</th>" in markup
    assert "design time" not in markup and "n/a (relay)" in markup


# -- simulation, loops, analyses, report


def test_simulation_result_and_closed_loop(paper, chain):
    design, modes = paper
    loop = design.closed_loop("relay", modes=modes)
    text, markup = check_display(loop)
    assert text == "ClosedLoop(relay, plant='modal', n=8)"
    assert "RelayControl" in markup and "continuous" in markup
    result = simulate(loop, design.simulation.initial_state, design.simulation.timepts())
    text, markup = check_display(result, html_limit=TABLE_LIMIT)
    in_band = result.metrics["time_in_band [s]"]
    slowest = int(in_band.to_numpy().argmax()) + 1
    assert text.startswith("SimulationResult(law='relay', method='exact', t=[0, 30] s")
    assert f"slowest mode {slowest} in band at {in_band.max():.4g} s" in text
    assert f"realizability {result.realizability:.4g}" in text
    assert markup.count("<tr>") == 1 + modes.n and "time_in_band [s]" in markup
    large, large_modes = chain
    loop = large.closed_loop("relay", modes=large_modes)
    result = simulate(loop, large.simulation.initial_state, np.linspace(0, 15, 151))
    text, markup = check_display(result, html_limit=TABLE_LIMIT)
    assert markup.count("<tr>") == 1 + MAX_ROWS + 1 and "... 10 more" in markup
    observed = design.closed_loop("relay", modes=modes, observer=True)
    text, markup = check_display(observed)
    assert text == "ClosedLoop(relay, plant='modal', n=8, observer of 8 sensors, dt=0.001 s)"
    assert "dt 0.001 s" in markup and "8 sensors: theta1" in markup


def test_locus(paper):
    _, modes = paper
    locus = damping_gain_locus(modes, np.linspace(0.0, 1.0, 21))
    text, markup = check_display(locus)
    assert text.startswith("LocusResult(modal damping: 'rate 2ζω [1/s]' from 0 to 1, 21 points")
    assert "16 branches" in text and "largest real part 0 at rate 2ζω [1/s] = 0" in text
    assert "<td>21</td>" in markup and "<td>16</td>" in markup
    shifted = parameter_locus(
        lambda p: np.diag([p - 1.0, -2.0]), np.linspace(0.0, 0.5, 6), parameter="p", name="a<b>"
    )
    text, markup = check_display(shifted)
    assert "largest real part -0.5 at p = 0.5" in text and "a&lt;b&gt;" in markup


def test_frequency_result(paper, comparison):
    design, modes = paper
    result = frequency_responses(
        modes.system,
        design.actuators,
        design.report.frequency_pairs,
        designs={"lqr": comparison.designs["lqr"]},
        omega=np.geomspace(0.1, 100.0, 200),
    )
    text, markup = check_display(result)
    assert text == (
        "FrequencyResult(0.1 to 100 rad/s, 200 points; 2 systems: open loop, lqr; "
        "3 pairs: Q_theta1->theta1, Q_zeta1->zeta1, T_theta1->zeta1)"
    )
    assert "Q_theta1-&gt;theta1" in markup


def test_report():
    report = Report(
        "a<b> report",
        [
            Text("before any heading"),
            Heading("The plant and its modes"),
            Table("modes", pd.DataFrame({"x": [1.0]}), "Modes"),
            Heading("Comparison"),
        ],
    )
    text, markup = check_display(report)
    assert text == "Report('a<b> report': 2 sections, 1 tables, 0 figures)"
    assert "a&lt;b&gt; report" in markup
    assert "<td>The plant and its modes</td><td>1</td><td>0</td>" in markup
    assert "<td>Comparison</td>" in markup and "(top)" not in markup
    assert "<th>tables shown</th>" in markup
    report.blocks.insert(0, Table("first", pd.DataFrame({"x": [1.0]}), "First"))
    assert "<td>(top)</td><td>1</td><td>0</td>" in report._repr_html_()


def test_reprs_stay_short_for_long_names(tmp_path):
    """A 500-character name, a dozen long law names and a long file name:
    the repr is cut to 300 characters, the HTML stays compact."""
    text = ROTOR_DESIGN.read_text(encoding="utf-8").replace(
        'name = "rotor"', f'name = "{"n" * 500}"'
    )
    for index in range(12):
        text += f'\n[laws.{"law" * 10}{index}]\nkind = "modal_damping"\nrates = 0.5\n'
    path = tmp_path / ("f" * 200 + ".toml")
    path.write_text(text, encoding="utf-8")
    rendered, markup = check_display(load_design(path))
    assert rendered.startswith("Design('" + "n" * 37 + "...'")
    assert html.escape("n" * 77 + "...") in markup


def test_study_objects(tmp_path):
    import workbench as wb

    study = wb.Study.from_file(ROOT / "designs" / "studies" / "dual_spin_monte_carlo.toml")
    text, markup = check_display(study)
    assert text.startswith("Study('dual_spin_monte_carlo': 1,000 cases; varies plant.inertia[0]")
    assert "+3" in text and "plant.spin_rate" in markup  # six parameters: three named, all listed
    spec = repr(study.spec)
    assert len(spec) <= 300 and spec.startswith("StudySpec('dual_spin_monte_carlo': 1,000 cases")
    first, first_markup = check_display(study.head(4))  # the cases it will run, not the file's
    assert first.startswith("Study('dual_spin_monte_carlo': the first 4 of 1,000 cases;")
    assert "the first 4 of 1,000 cases" in first_markup
    placement = ROOT / "designs" / "studies" / "panel_placement.toml"
    run = wb.Study.from_file(placement, store=tmp_path / "s.sqlite").head(1).run(workers=0)
    assert len(repr(run)) <= 300 and "computed=1" in repr(run)
