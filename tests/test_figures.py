"""The paper's figures: their data, labels and legends."""

import numpy as np
import pytest
from conftest import PAPER_DESIGN, ROOT

from workbench import load_design, simulate
from workbench.analysis import phase_plane_figure, response_figure, signal_label


@pytest.fixture(scope="module")
def runs():
    design = load_design(PAPER_DESIGN)
    spec, modes = design.simulation, design.modes()
    timepts = np.linspace(0, 10, 1001)
    free = simulate(design.closed_loop(None, modes=modes), spec.initial_state, timepts, band=1e-3)
    relay = simulate(design.closed_loop("relay", modes=modes), spec.initial_state, timepts)
    return free, relay


def test_response_figure_plots_the_results(runs):
    free, relay = runs
    figure = response_figure([free, relay], "theta2_dot")
    axes = figure.axes[0]
    lines = axes.get_lines()
    assert len(lines) == 2
    np.testing.assert_array_equal(lines[0].get_xdata(), free.time)
    np.testing.assert_array_equal(lines[0].get_ydata(), free.signal("theta2_dot"))
    np.testing.assert_array_equal(lines[1].get_ydata(), relay.signal("theta2_dot"))
    assert lines[0].get_linestyle() == "--" and lines[1].get_linestyle() == "-"
    assert axes.get_xlabel() == "time [s]" and axes.get_ylabel() == "dtheta2/dt [rad/s]"
    labels = [text.get_text() for text in axes.get_legend().get_texts()]
    assert labels == ["uncontrolled (exact)", "relay (exact)"]


def test_phase_plane_marks_deadband_switches_and_slides(runs):
    _, relay = runs
    figure = phase_plane_figure(relay, 3)
    axes = figure.axes[0]
    lines = axes.get_lines()
    np.testing.assert_array_equal(lines[0].get_xdata(), relay.w[4])
    np.testing.assert_array_equal(lines[0].get_ydata(), relay.w[5])
    edges = sorted(
        line.get_ydata()[0]
        for line in lines
        if line.get_linestyle() == "--" and len(line.get_ydata()) == 2
    )
    assert edges == [-1e-3, 1e-3]
    events = relay.events[(relay.events["mode"] == 3) & relay.events["event"].isin(["on", "off"])]
    markers = [line for line in lines if line.get_marker() in ("^", "o")]
    assert sum(len(line.get_xdata()) for line in markers) == len(events)
    labels = [text.get_text() for text in axes.get_legend().get_texts()]
    assert "sliding" in labels and "deadband ±0.001" in labels
    assert axes.get_xlabel().startswith("ξ3 [") and axes.get_ylabel().startswith("η3 [")
    with pytest.raises(ValueError, match="mode must be between 1 and 8; got 9"):
        phase_plane_figure(relay, 9)


def test_signal_labels_carry_the_plants_units():
    system = load_design(PAPER_DESIGN).system()
    assert signal_label("theta1", system) == "theta1 [rad]"
    assert signal_label("zeta1", system) == "zeta1 [-]"
    assert signal_label("zeta3_dot", system) == "dzeta3/dt [1/s]"
    assert signal_label("theta2_dot", system) == "dtheta2/dt [rad/s]"
    assert signal_label("eta3") == "η3 [energy norm]"
    assert signal_label("q1") == "q1 [model units]"  # a plant that gives no units


def test_legends_sit_clear_of_the_data(runs):
    """A legend inside the axes covers at most 2 % of the plotted points, one
    outside them no axes (the same check as the comparison's figures)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from test_plots import legend_cover

    free, relay = runs
    for figure in (
        response_figure([free, relay], "theta2_dot"),
        phase_plane_figure(relay, 3),
        phase_plane_figure(relay, 1),
    ):
        FigureCanvasAgg(figure)
        figure.set_dpi(150)
        for title, under, total, markers in legend_cover(figure):
            assert under <= 0.02 * total and markers == 0, (title, under, total, markers)


def test_legends_of_one_figure_are_placed_in_its_own_draw(monkeypatch):
    """`place_legends` draws nothing; the figure's one draw puts each legend
    where `place_legend` would: clear of the data inside, or outside for a
    long legend or when every corner is busy."""
    from matplotlib.figure import Figure

    from workbench.analysis.figures import corner_counts, place_legends

    figure = Figure(figsize=(14.0, 3.5), layout="constrained")
    rising, long, busy, empty = figure.subplots(1, 4)
    x = np.linspace(0.0, 1.0, 200)
    rising.plot(x, x**4, label="rising")  # upper left and lower right free
    for number in range(6):  # more entries than MAX_INSIDE_ENTRIES
        long.plot(x, x + number, label=f"line {number}")
    busy.scatter(*np.meshgrid(x[::10], x[::10]), label="everywhere")
    empty.plot(x, x)  # no label: no legend
    draws = []
    original = Figure.draw_without_rendering
    monkeypatch.setattr(
        Figure, "draw_without_rendering", lambda self: draws.append(1) or original(self)
    )
    legends = place_legends([rising, long, busy, empty])
    assert not draws  # no measuring draw
    assert legends[3] is None and empty.get_legend() is None
    original(figure)  # the figure's one draw places them
    assert [axes.get_legend() for axes in (rising, long, busy)] == legends[:3]
    outside = [legend.get_window_extent().x0 >= legend.axes.bbox.x1 for legend in legends[:3]]
    assert outside == [False, True, True]
    counts, total = corner_counts(rising, legends[0])  # the inside legend covers no data
    box, frame = legends[0].get_window_extent(), rising.bbox
    corner = ("upper" if box.y1 > frame.y0 + 0.5 * frame.height else "lower") + (
        " right" if box.x1 > frame.x0 + 0.5 * frame.width else " left"
    )
    assert corner in ("upper left", "lower right")
    markers, points = counts[corner]
    assert markers == 0 and points <= 0.01 * total


def test_place_legends_refuses_what_it_cannot_measure():
    """Anything but axes, or axes of two figures (one draw measures one), is
    refused at the call with the argument named, before any legend is made."""
    from matplotlib.figure import Figure

    from workbench.analysis.figures import place_legend, place_legends
    from workbench.errors import ArgumentError, ArgumentTypeError

    first, second = Figure().subplots(), Figure().subplots()
    first.plot([0, 1], label="a")
    second.plot([0, 1], label="b")
    with pytest.raises(ArgumentTypeError, match=r"axes must be a matplotlib Axes; got Figure"):
        place_legend(first.figure)
    with pytest.raises(ArgumentTypeError, match=r"axes_list\[1\] must be a matplotlib Axes"):
        place_legends([first, "not axes"])
    with pytest.raises(ArgumentTypeError, match=r"axes_list must be a sequence"):
        place_legends(3)
    with pytest.raises(ArgumentError, match=r"axes of one figure .* got axes of 2 figures"):
        place_legends([first, second])
    assert first.get_legend() is None and second.get_legend() is None
    assert place_legends(first)[0] is first.get_legend()  # a single Axes is one figure


def test_a_figure_shows_itself_whatever_the_backend(rng):
    """Every figure function returns a `ShownFigure`: IPython asks it for
    ``_repr_png_`` (no ``%matplotlib inline``), and it gives the PNG the
    report writes for it."""
    from matplotlib.figure import Figure

    import workbench as wb
    from workbench.analysis import response_figure
    from workbench.drawing import ShownFigure, figure_png

    design = wb.load_design(ROOT / "designs" / "oscillator.toml")
    law = next(iter(design.laws))
    result = wb.simulate(design, law=law)
    for figure in (result.plot(), response_figure([result], result.signal_names[0])):
        assert isinstance(figure, ShownFigure) and isinstance(figure, Figure)
        png = figure._repr_png_()
        assert png.startswith(b"\x89PNG\r\n\x1a\n") and len(png) > 1000
    again = response_figure([result], result.signal_names[0])
    assert again._repr_png_() == figure_png(response_figure([result], result.signal_names[0]))


def test_figure_png_refuses_what_is_not_a_figure_or_a_resolution():
    from workbench.drawing import ShownFigure, figure_png
    from workbench.errors import ArgumentError, ArgumentTypeError

    with pytest.raises(ArgumentTypeError, match="figure must be a matplotlib Figure"):
        figure_png("not a figure")
    for dpi in (0, -5, float("nan"), float("inf")):
        with pytest.raises(ArgumentError, match="dpi must be positive and finite"):
            figure_png(ShownFigure(), dpi=dpi)
