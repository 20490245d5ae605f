"""Bearing coefficients tabulated against the spin rate (``[[plant.bearings]]``):
the interpolation ROSS uses, the plant they assemble, the onset they move and
the design-file errors that name their keys."""

import json
import pickle

import numpy as np
import pytest
import scipy.interpolate
import scipy.sparse

from workbench import DesignFileError, GyroscopicSystem, load_design, modal_analysis
from workbench.analysis.locus import spin_rate_locus
from workbench.analysis.stability_map import stability_map
from workbench.cli import main
from workbench.errors import ArgumentError, DimensionError
from workbench.plant.bearings import (
    COEFFICIENTS,
    BearingCoefficients,
    bearing_terms,
    with_bearings,
)
from workbench.plant.model_files import FilesModel
from workbench.plant.spinning import SpinningMatrices

J = np.array([[0.0, 1.0], [-1.0, 0.0]])


def _table(rows, seed=0):
    """A bearing of `rows` spin rates with every coefficient varying."""
    rng = np.random.default_rng(seed)
    rates = np.sort(rng.uniform(0.0, 400.0, rows)) if rows > 1 else np.array([150.0])
    values = {key: 1e3 * rng.uniform(0.5, 2.0, rows) for key in COEFFICIENTS}
    return rates, values


@pytest.mark.parametrize("rows", [2, 3, 6])
def test_linear_interpolation_is_numpy_interp_at_the_rows_and_between(rows):
    rates, values = _table(rows)
    bearing = BearingCoefficients((0, 1), spin_rates=rates, **values)
    assert bearing.interpolation == "linear"
    for row, rate in enumerate(rates):  # the rows themselves, exactly
        stiffness, damping = bearing.coefficients(rate)
        got = np.concatenate([stiffness.ravel(), damping.ravel()])
        assert np.array_equal(got, [values[key][row] for key in COEFFICIENTS])
    for rate in np.linspace(rates[0], rates[-1], 37)[1:-1]:
        stiffness, damping = bearing.coefficients(rate)
        got = np.concatenate([stiffness.ravel(), damping.ravel()])
        expected = [np.interp(rate, rates, values[key]) for key in COEFFICIENTS]
        assert np.array_equal(got, expected)
        # and within its two neighbours (no overshoot: direct damping stays >= 0)
        row = np.searchsorted(rates, rate)
        for key, value in zip(COEFFICIENTS, got, strict=True):
            pair = values[key][row - 1 : row + 1]
            assert pair.min() <= value <= pair.max()


@pytest.mark.parametrize("rows", [2, 3, 6])
def test_ross_interpolation_is_rosss_rule(rows):
    """ROSS's BearingElement._process_coefficient: interp1d of kind rows - 1
    for two or three rows, UnivariateSpline with its default smoothing for
    four or more."""
    rates, values = _table(rows, seed=3)
    bearing = BearingCoefficients((0, 1), spin_rates=rates, interpolation="ross", **values)
    if rows < 4:
        reference = {
            key: scipy.interpolate.interp1d(rates, values[key], kind=rows - 1)
            for key in COEFFICIENTS
        }
    else:
        reference = {
            key: scipy.interpolate.UnivariateSpline(rates, values[key]) for key in COEFFICIENTS
        }
    for rate in np.concatenate([rates, np.linspace(rates[0], rates[-1], 23)]):
        stiffness, damping = bearing.coefficients(rate)
        got = np.concatenate([stiffness.ravel(), damping.ravel()])
        expected = np.array([float(reference[key](rate)) for key in COEFFICIENTS])
        assert np.abs(got - expected).max() <= 1e-12 * np.abs(expected).max()


def test_rosss_smoothing_spline_leaves_the_rows_of_a_table_in_small_units():
    """UnivariateSpline's default smoothing, s = len(rows), is absolute: a
    damping table of a few N s/m is not passed through; the linear rule is."""
    rates = np.array([0.0, 50.0, 100.0, 150.0, 200.0, 250.0])
    cxx = np.array([3.0, 1.0, 4.0, 1.5, 5.0, 2.0])
    ross = BearingCoefficients((0, 1), spin_rates=rates, cxx=cxx, interpolation="ross")
    linear = BearingCoefficients((0, 1), spin_rates=rates, cxx=cxx)
    at_rows = np.array([ross.coefficients(rate)[1][0, 0] for rate in rates])
    assert np.abs(at_rows - cxx).max() > 0.1
    assert np.array_equal([linear.coefficients(rate)[1][0, 0] for rate in rates], cxx)


@pytest.mark.parametrize("interpolation", ["linear", "ross"])
def test_a_speed_independent_table_gives_the_constant_bearings_plant_bit_for_bit(interpolation):
    m, k, g_unit, c, h_unit = _plant_pieces()
    coefficients = {"kxx": 1.3e5, "kxy": 2.2e3, "kyx": -1.7e3, "kyy": 1.1e5}
    coefficients |= {"cxx": 81.0, "cxy": 3.3, "cyx": -2.1, "cyy": 74.0}
    rates = [0.0, 70.0, 150.0, 230.0, 300.0]
    flat = BearingCoefficients(
        (0, 1),
        spin_rates=rates,
        interpolation=interpolation,
        **{key: [value] * len(rates) for key, value in coefficients.items()},
    )
    constant = BearingCoefficients((0, 1), **coefficients)
    pieces = {"g_per_rate": g_unit, "h_per_rate": h_unit, "c": c, "spin_rate": 120.0}
    tabulated = SpinningMatrices(m, np.zeros_like(m), k, bearings=(flat,), **pieces)
    plain = SpinningMatrices(m, np.zeros_like(m), k, bearings=(constant,), **pieces)
    for rate in (0.0, 37.3, 70.0, 120.0, 299.9, 300.0):
        ours, theirs = tabulated.system(rate), plain.system(rate)
        for name in ("m", "g", "k", "c", "h"):
            assert np.array_equal(getattr(ours, name), getattr(theirs, name))


def test_one_row_and_no_table_are_constant():
    one = BearingCoefficients(("x", "y"), spin_rates=[120.0], kxx=[5e5], kxy=[1e4], cyy=[30.0])
    plain = BearingCoefficients(("x", "y"), kxx=5e5, kxy=1e4, cyy=30.0)
    for bearing in (one, plain):
        assert not bearing.is_tabulated and bearing.spin_rate_range is None
        for rate in (None, -1e4, 0.0, 120.0, 1e6):  # any rate: a constant is not extrapolated
            stiffness, damping = bearing.coefficients(rate)
            assert np.array_equal(stiffness, [[5e5, 1e4], [0.0, 0.0]])
            assert np.array_equal(damping, [[0.0, 0.0], [0.0, 30.0]])


def test_a_spin_rate_outside_the_table_is_refused_naming_the_bearing_and_the_range():
    bearing = BearingCoefficients(
        ("x3", "y3"), spin_rates=[100.0, 200.0, 300.0], kxx=[1e6, 1.1e6, 1.2e6], name="NDE"
    )
    for rate in (99.0, 300.5):
        with pytest.raises(
            ArgumentError,
            match=r"^NDE \(on x3, y3\): .*tabulated for spin rates "
            r"100 to 300 rad/s; got spin_rate .* never extrapolated\)$",
        ):
            bearing.coefficients(rate)
    with pytest.raises(ArgumentError, match="100 to 300 rad/s; give the spin_rate"):
        bearing.coefficients(None)
    # the ends themselves, and a rounding unit beyond them, are within
    assert bearing.coefficients(300.0 * (1 + 2e-16))[0][0, 0] == pytest.approx(1.2e6, rel=1e-15)
    assert bearing.coefficients(100.0)[0][0, 0] == pytest.approx(1e6, rel=1e-15)
    rotor = SpinningMatrices(
        np.eye(2),
        np.zeros((2, 2)),
        np.zeros((2, 2)),
        spin_rate=150.0,
        bearings=(bearing,),
        coordinates=("x3", "y3"),
    )
    with pytest.raises(ArgumentError, match=r"NDE .*100 to 300 rad/s; got spin_rate 400"):
        rotor.system(400.0)
    with pytest.raises(ArgumentError, match=r"100 to 300 rad/s; got spin_rate 50"):
        rotor.replace(spin_rate=50.0)


@pytest.mark.parametrize(
    ("arguments", "error", "message"),
    [
        ({"spin_rates": [1.0, 1.0]}, ArgumentError, "strictly increasing"),
        ({"spin_rates": [], "kxx": 1.0}, DimensionError, "at least one spin rate"),
        (
            {"spin_rates": [0.0, 1.0, 2.0], "kxy": [1.0, 2.0]},
            DimensionError,
            r"^kxy has 2 values; expected 3 \(one per spin rate\)$",
        ),
        ({"kxx": [1.0, 2.0]}, DimensionError, r"kxx has 2 values; expected a number"),
        ({"cyx": float("nan")}, ArgumentError, "cyx contains non-finite"),
        ({"spin_rates": [0.0, 1.0], "kxy": [0.0, np.nan]}, ArgumentError, "kxy contains non-f"),
        ({"spin_rates": [0.0, np.nan]}, ArgumentError, "spin_rates contains non-finite"),
        ({"spin_rates": [2.0, 1.0, 3.0]}, ArgumentError, r"increasing; got \[2, 1, 3\] \[rad/s\]$"),
        (
            {"spin_rates": [0.0, 10.0, 20.0], "cyy": [5.0, -1.0, 2.0]},
            ArgumentError,
            r"^cyy must be nonnegative \(direct damping\) \[N s/m\]; got -1 at spin rate 10 "
            r"rad/s$",
        ),
        ({"cxx": -0.5}, ArgumentError, r"^cxx must be nonnegative .*; got -0\.5$"),
        ({"interpolation": "cubic"}, ArgumentError, r"one of 'linear', 'ross'; got 'cubic'$"),
    ],
)
def test_bearing_arguments_are_checked_by_name(arguments, error, message):
    with pytest.raises(error, match=message) as raised:
        BearingCoefficients((0, 1), **arguments)
    assert "\n" not in str(raised.value)
    # negative cross-coupled damping and stiffness of either sign are physical
    BearingCoefficients((0, 1), cxy=-3.0, cyx=-4.0, kxx=-1e3)


def test_coordinates_are_two_distinct_ones_of_the_plant():
    with pytest.raises(ArgumentError, match="two distinct"):
        BearingCoefficients((1, 1), kxx=1.0)
    with pytest.raises(DimensionError, match="two coordinates"):
        BearingCoefficients((0, 1, 2), kxx=1.0)
    bearing = BearingCoefficients(("x", "z"), kxx=1.0)
    with pytest.raises(
        ArgumentError, match=r"no coordinate 'z' in the plant \(its coordinates: x, y\)"
    ):
        bearing.indices(2, ("x", "y"))
    with pytest.raises(ArgumentError, match="index 2 is out of range"):
        BearingCoefficients((0, 2), kxx=1.0).matrices(None, 2)


def _plant_pieces(n=4, seed=5):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, n))
    m = a @ a.T + n * np.eye(n)
    k = np.diag(rng.uniform(1e5, 2e5, n))
    skew = rng.normal(size=(n, n))
    skew = skew - skew.T
    return m, k, 0.01 * skew, 0.5 * np.eye(n), 0.02 * skew.T


def test_assembled_plant_splits_the_bearings_as_from_second_order():
    m, k, g_unit, c, h_unit = _plant_pieces()
    tabulated = BearingCoefficients(
        (0, 1),
        spin_rates=[0.0, 100.0, 200.0, 300.0],
        kxx=[1e5, 1.2e5, 1.5e5, 1.9e5],
        kxy=[0.0, 2e3, 5e3, 9e3],
        kyx=[0.0, -1e3, -3e3, -4e3],
        kyy=1.1e5,
        cxx=[80.0, 70.0, 65.0, 62.0],
        cxy=[3.0, 4.0, 6.0, 9.0],
        cyx=-2.0,
        cyy=75.0,
    )
    constant = BearingCoefficients((3, 2), kxx=5e4, kxy=700.0, kyy=6e4, cxx=20.0, cyx=5.0, cyy=25.0)
    rotor = SpinningMatrices(
        m,
        np.zeros_like(m),
        k,
        spin_rate=120.0,
        g_per_rate=g_unit,
        h_per_rate=h_unit,
        c=c,
        bearings=(tabulated, constant),
    )
    for rate in (0.0, 120.0, 173.0, 300.0):
        k_b, c_b = (
            sum(parts)
            for parts in zip(tabulated.matrices(rate, 4), constant.matrices(rate, 4), strict=True)
        )
        system = rotor.system(rate)
        scale_k, scale_c = np.abs(k + k_b).max(), np.abs(c_b).max()
        assert np.abs(system.k - (k + 0.5 * (k_b + k_b.T))).max() <= 1e-14 * scale_k
        assert np.abs(system.h - (rate * h_unit + 0.5 * (k_b - k_b.T))).max() <= 1e-14 * scale_k
        assert np.abs(system.c - (c + 0.5 * (c_b + c_b.T))).max() <= 1e-14 * scale_c
        assert np.abs(system.g - (rate * g_unit + 0.5 * (c_b - c_b.T))).max() <= 1e-14 * scale_c
        # what a rotordynamics code exports at that speed, split by from_second_order
        exported = GyroscopicSystem.from_second_order(
            m, rate * g_unit + c + c_b, k + rate * h_unit + k_b
        )
        for name in ("velocity_matrix", "stiffness_matrix"):
            ours, theirs = getattr(system, name), getattr(exported, name)
            assert np.abs(ours - theirs).max() <= 1e-14 * np.abs(theirs).max()
    # the 2 x 2 blocks at the bearing's coordinates, placed as given (3 is x, 2 is y)
    stiffness, _ = constant.matrices(None, 4)
    assert np.array_equal(stiffness[np.ix_([3, 2], [3, 2])], [[5e4, 700.0], [0.0, 6e4]])
    assert not rotor.is_affine_in_spin_rate and rotor.spin_rate_range == (0.0, 300.0)
    without = rotor.replace(bearings=(constant,))
    assert without.is_affine_in_spin_rate and without.spin_rate_range is None


def test_bearings_make_a_free_shaft_a_supported_plant_and_keep_an_undamped_one_conservative():
    free = np.zeros((2, 2))  # the shaft alone: a rigid body until the bearing holds it
    bearing = BearingCoefficients((0, 1), kxx=400.0, kyy=900.0)
    system = with_bearings(GyroscopicSystem(np.eye(2), free, free), [bearing])
    assert system.is_conservative and np.allclose(modal_analysis(system).frequencies, [20, 30])
    rotor = SpinningMatrices(np.eye(2), free, free, spin_rate=1.0, bearings=(bearing,))
    assert rotor.system().is_conservative
    assert pickle.loads(pickle.dumps(rotor)).system(3.0).k[1, 1] == 900.0


def test_sparse_plant_gets_sparse_bearing_terms():
    m, k, g_unit, _, _ = _plant_pieces()
    bearing = BearingCoefficients((1, 2), spin_rates=[0.0, 10.0], kxy=[0.0, 50.0], cxx=[1.0, 3.0])
    dense = with_bearings(GyroscopicSystem(m, 5.0 * g_unit, k), [bearing], 5.0)
    sparse = with_bearings(
        GyroscopicSystem(*(scipy.sparse.csr_array(a) for a in (m, 5.0 * g_unit, k))), [bearing], 5.0
    )
    assert sparse.is_sparse and scipy.sparse.issparse(sparse.h)
    for name in ("g", "k", "c", "h"):
        assert np.allclose(
            getattr(sparse, name).toarray(), getattr(dense, name), rtol=0, atol=1e-13
        )
    terms = bearing_terms([bearing], 5.0, 4, sparse=True)
    assert terms["h"][1, 2] == pytest.approx(12.5) and terms["c"][1, 1] == pytest.approx(2.0)


# --- a Jeffcott rotor on a bearing whose cross-coupled stiffness grows with speed --------

MASS, STIFFNESS, DAMPING, GROWTH = 2.0, 800.0, 0.8, 0.2  # q(W) = GROWTH * W
WN = np.sqrt(STIFFNESS / MASS)
ONSET = DAMPING * WN / GROWTH  # unstable exactly when q(W) > c w_n: W* = c w_n / q1 = 80


def _jeffcott(cross_coupling, spin_rate=30.0):
    free = np.zeros((2, 2))
    return SpinningMatrices(
        MASS * np.eye(2),
        free,
        free,
        spin_rate=spin_rate,
        bearings=(cross_coupling,),
        coordinates=("x", "y"),
    )


def _bearing(rates, cross):
    # kxx constant: w_n does not move with the speed; only q does
    return BearingCoefficients(
        ("x", "y"),
        spin_rates=rates,
        kxx=STIFFNESS,
        kyy=STIFFNESS,
        kxy=cross,
        kyx=-np.asarray(cross),
        cxx=DAMPING,
        cyy=DAMPING,
    )


def test_speed_dependent_cross_coupling_has_the_closed_form_onset():
    rates = np.array([0.0, 40.0, 90.0, 130.0, 200.0])
    rotor = _jeffcott(_bearing(rates, GROWTH * rates))  # a cubic spline holds a line exactly
    grid = np.linspace(0.0, 150.0, 16)  # the onset, 80, is a grid point: move the grid off it
    grid = grid + 0.37
    locus = spin_rate_locus(rotor.system, grid)
    assert locus.onset == pytest.approx(ONSET, rel=1e-8)
    assert stability_map(rotor.system, grid).onset == pytest.approx(ONSET, rel=1e-8)
    # the same bearing frozen at its value at 30 rad/s (q = 6 < c w_n = 16): stable throughout
    frozen = _jeffcott(_bearing(None, GROWTH * 30.0))
    assert spin_rate_locus(frozen.system, grid).onset is None
    # frozen at 150 rad/s (q = 30 > 16): unstable from the start of the range
    assert spin_rate_locus(_jeffcott(_bearing(None, GROWTH * 150.0)).system, grid).onset == grid[0]


def test_campbell_diagram_follows_a_tabulated_direct_stiffness():
    """Undamped and isotropic: the frequencies are sqrt(kxx(W) / m) at every
    rate, so the sweep cannot have taken the plant at one speed."""
    rates = np.array([0.0, 100.0, 200.0, 300.0])
    kxx = np.array([400.0, 600.0, 1000.0, 1500.0])
    bearing = BearingCoefficients(("x", "y"), spin_rates=rates, kxx=kxx, kyy=kxx)
    rotor = _jeffcott(bearing, spin_rate=150.0)
    grid = np.linspace(0.0, 300.0, 13)
    locus = spin_rate_locus(rotor.system, grid)
    expected = np.sqrt(np.interp(grid, rates, kxx) / MASS)
    upper = np.sort(locus.branches.imag, axis=1)[:, -1]
    assert np.allclose(upper, expected, rtol=1e-10, atol=0)
    assert locus.onset is None


JEFFCOTT = """
name = "jeffcott on a fluid-film bearing"
[plant]
model = "matrices"
coordinates = ["x", "y"]
m = [[2.0, 0.0], [0.0, 2.0]]
g = [[0.0, 0.0], [0.0, 0.0]]
k = [[0.0, 0.0], [0.0, 0.0]]
spin_rate = 30.0

[[plant.bearings]]
coordinates = ["x", "y"]
spin_rates = [0.0, 40.0, 90.0, 130.0, 200.0]
kxx = 800.0
kyy = 800.0
kxy = [0.0, 8.0, 18.0, 26.0, 40.0]
kyx = [0.0, -8.0, -18.0, -26.0, -40.0]
cxx = 0.8
cyy = 0.8
"""


def test_design_file_bearings_give_the_onset(tmp_path, capsys):
    path = tmp_path / "jeffcott.toml"
    path.write_text(JEFFCOTT)
    design = load_design(path)
    assert isinstance(design.plant, SpinningMatrices) and len(design.plant.bearings) == 1
    assert design.plant.bearings[0].name == "plant.bearings[0]"
    assert np.allclose(design.system().h, 6.0 * J, rtol=1e-14)
    assert main(["campbell", str(path), "--range", "0", "150", "--points", "16", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["onset"] == pytest.approx(ONSET, rel=1e-8)
    # the default range, 0.25 to 2 times 30 rad/s, lies within the table as it is
    assert main(["campbell", str(path)]) == 0
    assert "7.5 to 60 rad/s" in capsys.readouterr().out
    assert main(["campbell", str(path), "--range", "0", "250"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "tabulated for spin rates 0 to 200 rad/s" in err


def test_default_sweeps_stay_within_the_table(tmp_path, capsys):
    path = tmp_path / "jeffcott.toml"
    path.write_text(JEFFCOTT.replace("spin_rate = 30.0", "spin_rate = 120.0"))
    assert main(["campbell", str(path), "--json"]) == 0  # 0.25 to 2 times 120: 30 to 200
    record = json.loads(capsys.readouterr().out)
    assert record["spin_rates"][0] == 30.0 and record["spin_rates"][-1] == 200.0
    assert record["onset"] == pytest.approx(ONSET, rel=1e-8)
    assert load_design(path).spin_rates_within(-10.0, 500.0) == (0.0, 200.0)


def test_constant_bearings_need_no_spin_rate(tmp_path):
    text = (
        JEFFCOTT.replace("spin_rate = 30.0\n", "")
        .replace("spin_rates = [0.0, 40.0, 90.0, 130.0, 200.0]\n", "")
        .replace(
            "kxy = [0.0, 8.0, 18.0, 26.0, 40.0]\nkyx = [0.0, -8.0, -18.0, -26.0, -40.0]\n",
            "kxy = 8.0\nkyx = -8.0\ncxy = 0.1\n",
        )
    )
    path = tmp_path / "constant.toml"
    path.write_text(text)
    design = load_design(path)
    assert isinstance(design.plant, GyroscopicSystem) and design.spin_rate is None
    system = design.system()
    assert np.array_equal(system.k, 800.0 * np.eye(2)) and np.array_equal(system.h, 8.0 * J)
    assert np.array_equal(system.g, 0.05 * J) and np.array_equal(
        system.c, [[0.8, 0.05], [0.05, 0.8]]
    )


BEARING_ERRORS = [
    (
        "kxy = [0.0, 8.0, 18.0, 26.0, 40.0]",
        "kxy = [0.0, 8.0, 18.0, 26.0]",
        r"plant\.bearings\[0\]\.kxy: has 4 values; expected 5 \(one per spin rate\)$",
    ),
    ("cxx = 0.8", "cxx = 0.8\nkzz = 1.0", r"plant\.bearings\[0\]: unknown key\(s\): kzz"),
    (
        'coordinates = ["x", "y"]\nspin_rates',
        'coordinates = ["x", "z"]\nspin_rates',
        r"plant\.bearings\[0\]\.coordinates: no coordinate 'z' in the plant "
        r"\(its coordinates: x, y\)",
    ),
    (
        'coordinates = ["x", "y"]\nspin_rates',
        'coordinates = ["x"]\nspin_rates',
        r"plant\.bearings\[0\]\.coordinates: expected the two coordinates",
    ),
    (
        "spin_rates = [0.0, 40.0, 90.0, 130.0, 200.0]",
        "spin_rates = [0.0, 40.0, 40.0, 130.0, 200.0]",
        r"plant\.bearings\[0\]\.spin_rates: expected strictly increasing spin rates",
    ),
    (
        "spin_rates = [0.0, 40.0, 90.0, 130.0, 200.0]\n",
        "",
        r"plant\.bearings\[0\]\.kxy: has 5 values; expected a number",
    ),
    ("kxx = 800.0", 'kxx = "stiff"', r"plant\.bearings\[0\]\.kxx: expected a number; got a string"),
    (
        "kyx = [0.0, -8.0, -18.0, -26.0, -40.0]",
        "kyx = [0.0, -8.0, -18.0, true, -40.0]",
        r"plant\.bearings\[0\]\.kyx\[3\]: expected a number",
    ),
    (
        "spin_rate = 30.0\n",
        "",
        r"plant\.spin_rate: plant\.bearings\[0\] is tabulated against the "
        r"spin rate \(5 spin_rates, 0 to 200 rad/s\): give the spin_rate too",
    ),
    (
        "spin_rate = 30.0",
        "spin_rate = 250.0",
        r"plant\.spin_rate: 250 rad/s is outside "
        r"plant\.bearings\[0\]\.spin_rates \(0 to 200 rad/s\)",
    ),
    (
        "cxx = 0.8",
        "cxx = -5.0",
        r"plant\.bearings\[0\]\.cxx: expected a nonnegative direct damping \[N s/m\]; got -5$",
    ),
    (
        "cxx = 0.8",
        "cxx = [0.8, 0.8, -0.1, 0.8, 0.8]",
        r"plant\.bearings\[0\]\.cxx: expected a nonnegative direct damping \[N s/m\]; "
        r"got -0\.1 at spin_rates\[2\] = 90 rad/s$",
    ),
    ("kxx = 800.0", "kxx = nan", r"plant\.bearings\[0\]\.kxx: expected a finite number"),
    (
        "kxy = [0.0, 8.0, 18.0, 26.0, 40.0]",
        "kxy = [0.0, 8.0, inf, 26.0, 40.0]",
        r"plant\.bearings\[0\]\.kxy\[2\]: expected a finite number",
    ),
    (
        "spin_rates = [0.0, 40.0, 90.0, 130.0, 200.0]",
        "spin_rates = [0.0, 90.0, 40.0, 130.0, 200.0]",
        r"plant\.bearings\[0\]\.spin_rates: expected strictly increasing spin rates "
        r"\[rad/s\]; got \[0, 90, 40, 130, 200\]$",
    ),
    (
        "cxx = 0.8",
        'cxx = 0.8\ninterpolation = "cubic"',
        r"plant\.bearings\[0\]\.interpolation: expected one of 'linear', 'ross'; got 'cubic'$",
    ),
    (
        "cxx = 0.8",
        "cxx = 0.8\ncxy = 5.0\ncyx = 5.0",  # (C_b + C_b^T) / 2 indefinite
        r"plant: c \(damping\) must be positive semidefinite.*at spin_rate 30",
    ),
]


@pytest.mark.parametrize(("old", "new", "message"), BEARING_ERRORS)
def test_design_file_bearing_errors_name_the_key(tmp_path, capsys, old, new, message):
    assert old in JEFFCOTT
    path = tmp_path / "bad.toml"
    path.write_text(JEFFCOTT.replace(old, new, 1))
    with pytest.raises(DesignFileError, match=message):
        load_design(path)
    assert main(["modes", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err


@pytest.mark.parametrize(
    ("bearings", "message"),
    [
        ("bearings = 3", r"plant\.bearings: expected an array of tables"),
        ("bearings = []", r"plant\.bearings: expected at least one bearing"),
        (
            '[[plant.bearings]]\ncoordinates = ["x", "y"]',
            r"plant\.bearings\[1\]: give at least one coefficient",
        ),
    ],
)
def test_design_file_bearings_table_shape(tmp_path, bearings, message):
    text = JEFFCOTT + "\n" + bearings + "\n"
    if bearings.startswith("bearings ="):  # a key of [plant], not a second table
        text = JEFFCOTT[: JEFFCOTT.index("[[plant.bearings]]")] + bearings + "\n"
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(DesignFileError, match=message):
        load_design(path)


def test_files_model_takes_bearings(tmp_path):
    m, k, g_unit, _, _ = _plant_pieces()
    np.savez(tmp_path / "rotor.npz", m=m, g=g_unit, k=k)
    scipy.sparse.save_npz(tmp_path / "k_sparse.npz", scipy.sparse.csr_array(k))
    table = """
[[plant.bearings]]
coordinates = ["a", "b"]
spin_rates = [0.0, 100.0, 200.0]
kxx = [1e5, 1.5e5, 1.8e5]
kxy = [0.0, 1e3, 4e3]
cxx = 50.0
cyy = 60.0
cxy = [0.0, 2.0, 3.0]
"""
    plant = (
        '[plant]\nmodel = "files"\nm = "rotor.npz"\ng = "rotor.npz"\nk = "{k}"\n'
        'spin_rate = 120.0\ncoordinates = ["a", "b", "c", "d"]\n'
    )
    systems = []
    for k_file in ("rotor.npz", "k_sparse.npz"):
        path = tmp_path / "design.toml"
        path.write_text('name = "files"\n' + plant.format(k=k_file) + table)
        design = load_design(path)
        assert isinstance(design.plant, FilesModel) and design.plant.spin_rate_range == (0.0, 200.0)
        assert not design.plant.is_affine_in_spin_rate
        systems.append(design.system(spin_rate=150.0))
    reference = SpinningMatrices(
        m,
        np.zeros_like(m),
        k,
        g_per_rate=g_unit,
        spin_rate=120.0,
        coordinates="abcd",
        bearings=(
            BearingCoefficients(
                ("a", "b"),
                spin_rates=[0.0, 100.0, 200.0],
                kxx=[1e5, 1.5e5, 1.8e5],
                kxy=[0.0, 1e3, 4e3],
                cxx=50.0,
                cyy=60.0,
                cxy=[0.0, 2.0, 3.0],
            ),
        ),
    ).system(150.0)
    for system in systems:
        for name in ("g", "k", "c", "h"):
            theirs = getattr(reference, name)
            assert np.abs(getattr(system, name) - theirs).max() <= 1e-14 * np.abs(theirs).max()
    path.write_text(
        'name = "files"\n'
        + plant.format(k="rotor.npz").replace("spin_rate = 120.0\n", "")
        + table.replace("spin_rates = [0.0, 100.0, 200.0]\n", "")
    )
    with pytest.raises(DesignFileError, match=r"plant\.bearings\[0\]\.kxx: has 3 values"):
        load_design(path)


def test_a_reduction_of_a_plant_with_bearings_is_refused(tmp_path):
    path = tmp_path / "reduced.toml"
    n = 4
    rows = ", ".join(str([float(i == j) for j in range(n)]) for i in range(n))
    zeros = ", ".join(str([0.0] * n) for _ in range(n))
    path.write_text(
        f'name = "reduced"\n[plant]\nmodel = "matrices"\ncoordinates = ["x", "y", "u", "v"]\n'
        f"m = [{rows}]\ng = [{zeros}]\nk = [{rows}]\nspin_rate = 10.0\n"
        '[[plant.bearings]]\ncoordinates = ["x", "y"]\nspin_rates = [0.0, 20.0]\n'
        "kxx = [1.0, 2.0]\nkyy = 1.0\n"
        '[reduction]\nretain = ["x"]\nmodes = 1\n'
    )
    with pytest.raises(DesignFileError, match=r"reduction: .*bearings tabulated against the spin"):
        load_design(path)


@pytest.mark.parametrize("interpolation", ["linear", "ross"])
def test_design_file_round_trip_of_a_bearing_table(tmp_path, interpolation):
    """Python bearing -> to_table -> TOML -> load_design: the same table,
    and the same plant bit for bit at the rows and between them."""
    tomli_w = pytest.importorskip("tomli_w")
    _, values = _table(6, seed=11)
    rates = np.linspace(0.0, 400.0, 6)  # evenly spaced: ROSS's spline does not swing
    values["cyx"] = np.full(6, 0.0)  # left out of the file: zero
    values["kxx"], values["kyy"] = 10.0 * values["kxx"], np.full(6, 1.7e4)  # kyy: one number
    values["cxy"] = 0.1 * values["cxy"]  # c = (C_b + C_b^T) / 2 positive definite
    bearing = BearingCoefficients(
        ("x", "y"), spin_rates=rates, interpolation=interpolation, **values
    )
    table = bearing.to_table()
    assert "cyx" not in table and table["kyy"] == 1.7e4 and len(table["kxy"]) == 6
    plant = {
        "model": "matrices",
        "coordinates": ["x", "y"],
        "m": [[2.0, 0.0], [0.0, 2.0]],
        "g": [[0.0, 0.0], [0.0, 0.0]],
        "k": [[0.0, 0.0], [0.0, 0.0]],
        "spin_rate": float(rates[2]),
        "bearings": [table],
    }
    path = tmp_path / "round_trip.toml"
    path.write_text(tomli_w.dumps({"name": "round trip", "plant": plant}))
    assert "[[plant.bearings]]" in path.read_text()
    read = load_design(path).plant
    assert isinstance(read, SpinningMatrices)
    (again,) = read.bearings
    assert again.interpolation == interpolation and np.array_equal(again.spin_rates, rates)
    for key in COEFFICIENTS:
        assert np.array_equal(getattr(again, key), values[key])
    rotor = SpinningMatrices(
        2.0 * np.eye(2),
        np.zeros((2, 2)),
        np.zeros((2, 2)),
        spin_rate=float(rates[2]),
        bearings=(bearing,),
        coordinates=("x", "y"),
    )
    for rate in np.concatenate([rates, np.linspace(rates[0], rates[-1], 9)]):
        ours, theirs = read.system(rate), rotor.system(rate)
        for name in ("g", "k", "c", "h"):
            assert np.array_equal(getattr(ours, name), getattr(theirs, name))
    constant = BearingCoefficients((0, 1), cxy=-2.0).to_table()
    assert constant == {"coordinates": [0, 1], "cxy": -2.0}
