"""The comparison's figures read right: few curves per axes, legends clear of
the data, the Bode phase wrapped, units from the actuators, rounded legends."""

import dataclasses
import re

import matplotlib
import numpy as np
import pytest
from conftest import PAPER_DESIGN
from matplotlib.backends.backend_agg import FigureCanvasAgg

from workbench import Actuators, compare, load_design
from workbench.analysis.figures import signal_label
from workbench.analysis.frequency import frequency_responses, wrapped_phase
from workbench.analysis.locus import damping_gain_locus, spin_rate_locus
from workbench.analysis.plots import (
    bode_figure,
    campbell_figure,
    comparison_phase_plane_figure,
    comparison_response_figure,
    families,
    locus_figure,
)
from workbench.errors import ArgumentError, ArgumentTypeError, DesignFileError, DimensionError

matplotlib.use("Agg")

PAIRS = [("Q_theta1", "theta1"), ("Q_zeta1", "zeta1"), ("T_theta1", "zeta1")]


@pytest.fixture(scope="module")
def paper():
    design = load_design(PAPER_DESIGN)
    modes = design.modes()
    comparison = compare(design, modes)
    result = frequency_responses(
        modes.system,
        design.actuators,
        PAIRS,
        designs=comparison.designs,
        frequencies=modes.frequencies,
    )
    return design, modes, comparison, result


@pytest.fixture(scope="module")
def figures(paper):
    """The figures the report makes of the paper's design (and the Bode
    plots split by design family), by name."""
    design, modes, comparison, result = paper
    made = {
        f"response_{signal}": comparison_response_figure(comparison, signal)
        for signal in ("theta2_dot", "zeta1", "T_theta1")
    }
    for mode in (1, 3):
        made[f"phase_plane_{mode}"] = comparison_phase_plane_figure(comparison, mode, 0.001)
    for source, target in PAIRS:
        made[f"bode_{source}_{target}"] = bode_figure(result, source, target)
        made[f"bode_{source}_{target}_by_family"] = bode_figure(
            result, source, target, designs=comparison.designs
        )
    rates = np.linspace(0.0, 2.0, 21)
    realized = comparison.designs["modal_proportional"]
    made["locus_damping"] = locus_figure(
        [damping_gain_locus(modes, rates), damping_gain_locus(modes, rates, realization=realized)]
    )
    nominal = design.spin_rate
    spin_rates = np.linspace(0.5 * nominal, 1.5 * nominal, 5)
    made["locus_spin_rate"] = locus_figure(
        [
            spin_rate_locus(lambda rate: design.system(spin_rate=rate), spin_rates, item)
            for item in (realized, comparison.designs["lqr"])
        ]
    )
    campbell = spin_rate_locus(
        lambda rate: design.system(spin_rate=rate), np.linspace(0.25, 2.0, 15) * nominal
    )
    made["campbell"] = campbell_figure(campbell, nominal)
    for figure in made.values():
        FigureCanvasAgg(figure)
        figure.set_dpi(150)
        figure.canvas.draw()
    return made


def data_lines(axes):
    """The data lines: helper lines (axhline, axvline) have two points."""
    return [line for line in axes.get_lines() if len(line.get_xdata()) > 2]


def displayed_points(axes, markers=False):
    """Every plotted vertex and scatter point (`markers`: those of lines
    drawn with a marker, and scatter points), in display coordinates, that
    lies inside the axes."""
    chunks = [np.empty((0, 2))]
    for line in axes.get_lines():
        x = np.ma.filled(np.ma.asarray(line.get_xdata(), dtype=float), np.nan)
        y = np.ma.filled(np.ma.asarray(line.get_ydata(), dtype=float), np.nan)
        if markers and line.get_marker() in ("None", "none", "", " ", None):
            continue
        if line.get_visible() and len(x):
            with np.errstate(all="ignore"):
                chunks.append(line.get_transform().transform(np.column_stack([x, y])))
    for collection in axes.collections:
        offsets = np.asarray(collection.get_offsets(), dtype=float)
        if len(offsets):
            chunks.append(collection.get_offset_transform().transform(offsets))
    points = np.vstack(chunks)
    box = axes.bbox
    inside = (
        np.isfinite(points).all(axis=1)
        & (points[:, 0] >= box.x0)
        & (points[:, 0] <= box.x1)
        & (points[:, 1] >= box.y0)
        & (points[:, 1] <= box.y1)
    )
    return points[inside]


def covered(points, box):
    return int(
        (
            (points[:, 0] >= box.x0)
            & (points[:, 0] <= box.x1)
            & (points[:, 1] >= box.y0)
            & (points[:, 1] <= box.y1)
        ).sum()
    )


def legend_cover(figure):
    """``[(axes title, points under its legend, points plotted, markers
    under it)]`` for each legend inside its axes (the figure drawn); asserts
    that every legend outside its axes overlaps no axes and lies within the
    figure."""
    figure.canvas.draw()
    shares = []
    for axes in figure.axes:
        legend = axes.get_legend()
        if legend is None:
            continue
        box = legend.get_window_extent()
        assert figure.bbox.contains(box.x0, box.y0) and figure.bbox.contains(box.x1, box.y1), (
            "legend cut off",
            axes.get_title(),
        )
        if box.overlaps(axes.bbox):
            points = displayed_points(axes)
            markers = covered(displayed_points(axes, markers=True), box)
            shares.append((axes.get_title(), covered(points, box), len(points), markers))
        else:
            others = [other for other in figure.axes if other.bbox.overlaps(box)]
            assert not others, ("an outside legend covers an axes", axes.get_title())
    return shares


def test_at_most_five_curves_per_axes(figures):
    for name, figure in figures.items():
        if name.startswith(("locus", "campbell")):
            continue  # one colour per locus: its branches are one curve family
        for axes in figure.axes:
            assert len(data_lines(axes)) <= 5, (name, axes.get_title(), len(data_lines(axes)))


def test_panels_by_design_family(paper, figures):
    _, _, comparison, _ = paper
    designs = comparison.designs
    panels = families(designs)
    assert [title for title, _ in panels] == ["modal designs", "coupled designs"]
    for title, names in panels:
        assert {designs[name].kind for name in names} == {title.split()[0]}
    for name in ("phase_plane_3", "response_zeta1"):
        left, right = figures[name].axes
        assert left.get_title() == "modal designs" and right.get_title() == "coupled designs"
        assert left.get_shared_x_axes().joined(left, right)
        assert left.get_shared_y_axes().joined(left, right)
        # through an observer dashed, the others solid; a design keeps its colour everywhere
        for axes, (_, names) in zip((left, right), panels, strict=True):
            lines = data_lines(axes)
            assert [line.get_label() for line in lines] == names
            for line in lines:
                assert line.get_linestyle() == (
                    "--" if designs[line.get_label()].uses_observer else "-"
                )
    colours = {
        line.get_label(): line.get_color()
        for axes in figures["response_zeta1"].axes
        for line in data_lines(axes)
    }
    for axes in figures["phase_plane_3"].axes:
        for line in data_lines(axes):
            assert line.get_color() == colours[line.get_label()]


def test_lines_are_the_result_arrays(paper, figures):
    _, modes, comparison, _ = paper
    row = modes.system.state_names.index("zeta1")
    for axes in figures["phase_plane_3"].axes:
        for line in data_lines(axes):
            response = comparison.responses[line.get_label()]
            np.testing.assert_array_equal(line.get_xdata(), response.w[4])
            np.testing.assert_array_equal(line.get_ydata(), response.w[5])
        switches = [collection.get_label() for collection in axes.collections]
        assert all(re.fullmatch(r"\w+: switches \(\d+\)", label) for label in switches)
    for axes in figures["response_zeta1"].axes:
        for line in data_lines(axes):
            response = comparison.responses[line.get_label()]
            np.testing.assert_array_equal(line.get_xdata(), response.time)
            np.testing.assert_array_equal(line.get_ydata(), response.x[row])


def test_legends_hide_no_data(figures):
    """At most 2 % of the plotted points, and no marker (start, switches, the
    ends of a locus), under a legend inside the axes."""
    for name, figure in figures.items():
        for title, under, total, markers in legend_cover(figure):
            assert under <= 0.02 * total and markers == 0, (name, title, under, total, markers)


def test_the_start_marker_is_not_under_a_legend(figures):
    for name in ("phase_plane_1", "phase_plane_3"):
        figure = figures[name]
        figure.canvas.draw()
        for axes in figure.axes:
            (start,) = [line for line in axes.get_lines() if line.get_label() == "start"]
            point = start.get_transform().transform(
                np.column_stack([start.get_xdata(), start.get_ydata()])
            )[0]
            assert not axes.get_legend().get_window_extent().contains(*point), (name, axes)


def test_bode_phase_is_wrapped(paper, figures):
    """The collocated, undamped path Q_theta1 -> theta1 stays at 0 or -180
    degrees (its response is real), where the unwrapped phase climbed."""
    _, _, _, result = paper
    values = result.responses[("open loop", "Q_theta1", "theta1")]
    assert np.degrees(np.unwrap(np.angle(values))).max() > 180.0  # what the figure showed before
    for name in ("bode_Q_theta1_theta1", "bode_Q_theta1_theta1_by_family"):
        figure = figures[name]
        phase_axes = figure.axes[len(figure.axes) // 2 :]
        assert "−180° ≤ φ < 180°" in phase_axes[0].get_ylabel()
        for axes in phase_axes:
            (open_loop, *_) = data_lines(axes)
            phase = np.ma.asarray(open_loop.get_ydata())
            assert phase.min() >= -180.0 and phase.max() < 180.0
            assert phase[0] == pytest.approx(0.0, abs=1e-6)  # the static gain is positive
            off = np.abs((np.ma.compressed(phase) + 90.0) % 180.0 - 90.0)
            assert off.max() < 1e-6  # 0 or -180: the response is real
            for line in data_lines(axes):
                shown = np.ma.asarray(line.get_ydata())
                assert shown.min() >= -180.0 and shown.max() < 180.0
    for closed in result.responses.values():
        wrapped = wrapped_phase(closed)
        assert wrapped.min() >= -180.0 and wrapped.max() < 180.0
        np.testing.assert_allclose(
            np.exp(1j * np.radians(wrapped)), closed / np.abs(closed), atol=2e-3
        )
    table = result.to_pandas()  # the data beside the figure: the same phase
    chosen = table[(table["system"] == "open loop") & (table["input"] == "Q_theta1")]
    chosen = chosen[chosen["output"] == "theta1"]
    np.testing.assert_array_equal(chosen["phase [deg]"].to_numpy(), wrapped_phase(values))


def test_bode_by_family_splits_modal_and_coupled(paper, figures):
    _, _, comparison, _ = paper
    figure = figures["bode_T_theta1_zeta1_by_family"]
    modal, coupled = figure.axes[:2]
    assert modal.get_title() == "modal designs" and coupled.get_title() == "coupled designs"
    for axes in (modal, coupled):
        labels = [line.get_label() for line in data_lines(axes)]
        assert labels[0] == "open loop"
        kinds = {comparison.designs[name].kind for name in labels[1:]}
        assert kinds == {axes.get_title().split()[0]}
        assert all(comparison.designs[name].is_linear for name in labels[1:])


UNITS = {"T_theta1": "N·m", "F_zeta1": "N"}


class _WithActuators:
    """A design of the comparison acting through other `Actuators` (their units)."""

    def __init__(self, design, actuators):
        self._design, self.actuators = design, actuators

    def __getattr__(self, name):
        return getattr(self._design, name)


def _with_units(actuators):
    return Actuators(
        actuators.names,
        actuators.influence,
        actuators.limits,
        [UNITS.get(name) for name in actuators.names],
    )


def test_actuator_units_label_the_figures(paper):
    design, modes, comparison, result = paper
    actuators = _with_units(design.actuators)
    assert actuators.unit_of("T_theta1") == "N·m" and actuators.unit_of("F_zeta2") is None
    assert design.actuators.unit_of("T_theta1") == "kg·cm²/s²"  # the paper's design file
    assert signal_label("T_theta1", modes.system, actuators) == "T_theta1 [N·m]"
    assert signal_label("F_zeta2", modes.system, actuators) == "F_zeta2 [force units]"
    assert signal_label("zeta1", modes.system, actuators) == "zeta1 [-]"
    designs = {name: _WithActuators(item, actuators) for name, item in comparison.designs.items()}
    with_units = dataclasses.replace(comparison, designs=designs)
    axes = comparison_response_figure(with_units, "T_theta1").axes[0]
    assert axes.get_ylabel() == "T_theta1 [N·m]"
    assert comparison_response_figure(comparison, "T_theta1").axes[0].get_ylabel() == (
        "T_theta1 [kg·cm²/s²]"
    )
    magnitude = bode_figure(result, "T_theta1", "zeta1", actuators=actuators).axes[0]
    assert magnitude.get_ylabel().split("\n") == ["|zeta1 / T_theta1|", "[- per N·m]"]
    magnitude = bode_figure(result, "T_theta1", "zeta1", designs=designs).axes[0]
    assert "[- per N·m]" in magnitude.get_ylabel()
    magnitude = bode_figure(result, "T_theta1", "zeta1").axes[0]
    assert "[- per force unit]" in magnitude.get_ylabel()


def test_design_file_unit_key(tmp_path):
    text = PAPER_DESIGN.read_text(encoding="utf-8").replace('unit = "kg·cm²/s²"\n', "")
    file = tmp_path / "units.toml"
    file.write_text(
        text.replace("[actuators.T_theta1]\n", '[actuators.T_theta1]\nunit = "N·m"\n'),
        encoding="utf-8",
    )
    actuators = load_design(file).actuators
    assert actuators.unit_of("T_theta1") == "N·m"
    assert actuators.unit_of("T_theta2") is None
    for value, match in (
        ("5", "actuators.T_theta1.unit: expected a string"),
        ('"N\\u0007"', "actuators.T_theta1.unit: control character"),
        ('""', "actuators.T_theta1.unit: expected a unit"),
    ):
        file.write_text(
            text.replace("[actuators.T_theta1]\n", f"[actuators.T_theta1]\nunit = {value}\n"),
            encoding="utf-8",
        )
        with pytest.raises(DesignFileError, match=re.escape(match)):
            load_design(file)


@pytest.mark.parametrize(
    "units, error, match",
    [
        ("N", ArgumentTypeError, "units must be a sequence of one unit per actuator"),
        (["N"], DimensionError, "units has 1 entries; expected 2"),
        (["N", 3], ArgumentTypeError, "units: the unit of 'b' must be a string or None"),
        (["N", " "], ArgumentError, "units: the unit of 'b' must be a non-blank string"),
        (["N\n", None], ArgumentError, "units: the unit of 'a' must be a non-blank string"),
    ],
)
def test_actuators_reject_bad_units(units, error, match):
    with pytest.raises(error, match=re.escape(match)):
        Actuators(["a", "b"], np.eye(2), units=units)


def test_actuators_units_default_unknown():
    actuators = Actuators(["a", "b"], np.eye(2), units=["N", None])
    assert actuators.units == ("N", None)
    assert actuators.unit_of("a") == "N" and actuators.unit_of("b") is None
    assert Actuators(["a"], np.eye(1)).unit_of("a") is None
    with pytest.raises(ArgumentError, match="name must be one of the actuators"):
        actuators.unit_of("c")


_NUMBER = re.compile(r"(?<![\w.])[-+]?\d+\.\d+(?:e[-+]?\d+)?|(?<![\w.])\d+e[-+]?\d+")


def significant_digits(token):
    mantissa = token.lstrip("+-").split("e")[0].replace(".", "").lstrip("0")
    return len(mantissa)


def test_legend_numbers_are_rounded(figures):
    texts = [
        text.get_text()
        for figure in figures.values()
        for axes in figure.axes
        if axes.get_legend() is not None
        for text in axes.get_legend().get_texts()
    ]
    numbers = [token for text in texts for token in _NUMBER.findall(text)]
    assert numbers  # the spin rates, the design spin rate
    assert all(significant_digits(token) <= 4 for token in numbers), numbers
    spin = [text for text in texts if "spin rate [rad/s] =" in text]
    assert spin and all(text.endswith(("= 3.14", "= 9.42")) for text in spin), spin


def test_stability_figure_marks_each_onset():
    from workbench.analysis.locus import LocusResult
    from workbench.analysis.plots import stability_figure
    from workbench.analysis.stability_map import StabilityMap

    rates = np.linspace(0.0, 10.0, 11)
    zeta = np.column_stack([0.05 - 0.01 * rates, 0.1 + 0 * rates])
    open_map = StabilityMap(rates, np.ones((11, 2)), zeta, onset=5.0)
    growth = np.column_stack([-0.5 + 0.1 * rates + 1j, -1.0 + 0j * rates])
    open_loop = LocusResult("spin rate [rad/s]", rates, growth, "open loop", 5.0)
    closed = LocusResult("spin rate [rad/s]", rates, growth - 2.0, "lqr", None)
    figure = stability_figure(open_map, [open_loop, closed], nominal=7.0)
    left, right = figure.axes[:2]
    vertical = [
        line.get_xdata()[0]
        for line in left.get_lines() + right.get_lines()
        if line.get_linestyle() == ":"
    ]
    assert vertical == [5.0, 5.0]  # the open loop's onset on both; the stable closed loop none
    curves = {line.get_label(): line for line in right.get_lines()}
    np.testing.assert_allclose(curves["open loop"].get_ydata(), -0.5 + 0.1 * rates)
    np.testing.assert_allclose(curves["lqr"].get_ydata(), -2.5 + 0.1 * rates)
    assert "open loop: onset 5" in curves
