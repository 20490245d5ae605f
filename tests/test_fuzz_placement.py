"""Placement searches bounded before they start, reductions refused when read
(issue 29, points 5 and 6; the cases are tests/fuzz_placement.py).

Each hostile case ends in one line naming its key and exit status 2, with
nothing written; the cases that ran for minutes or took gigabytes before
run as subprocesses under `fuzzing.run_bounded`, their CPU time and memory
measured in the child. The API refuses the same searches, and bad
arguments, with the workbench's own errors; what fits still runs, and its
count is what was estimated.
"""

import contextlib
import hashlib
import io
import json
import math
import re

import fuzz_placement
import fuzzing
import numpy as np
import pytest

import workbench as wb
from workbench.analysis import placement
from workbench.analysis.placement import (
    placement_curve,
    placement_estimate,
    placement_problem,
    search_placement,
)
from workbench.cli import main
from workbench.errors import ArgumentError, ArgumentTypeError, ResourceLimitError
from workbench.plant.reduction import ACCURACY_PAIRS, ReducedModel, craig_bampton
from workbench.plant.synthetic import spinning_lattice
from workbench.progress import Progress

CASES = fuzz_placement.cases()

#: CPU seconds a refusal may take in the child, imports included (about 3 s).
REFUSAL_CPU = 10


def _files(folder):
    """Every file under `folder` with its SHA-256."""
    return {
        path.relative_to(folder): hashlib.sha256(path.read_bytes()).hexdigest()
        for path in sorted(folder.rglob("*"))
        if path.is_file()
    }


@pytest.mark.parametrize("case", CASES, ids=[case.name for case in CASES])
def test_hostile_case_is_refused_in_one_line_before_any_work(case, tmp_path):
    argv = fuzz_placement.prepare(case, tmp_path)
    before = _files(tmp_path)
    if case.bounded:
        outcome = fuzzing.run_bounded(argv, tmp_path, cpu_seconds=REFUSAL_CPU)
        assert outcome.problem(case.key, cpu_seconds=REFUSAL_CPU) is None, outcome.stderr[-600:]
    else:
        stderr, stdout = io.StringIO(), io.StringIO()
        with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(stdout):
            status = main(argv)
        lines = stderr.getvalue().splitlines()
        assert status == 2 and len(lines) == 1, lines[:3]
        assert lines[0].startswith("workbench: error: "), lines
        assert re.search(case.key, lines[0]), lines[0]
        assert len(lines[0]) <= fuzzing.MAX_LINE
    assert _files(tmp_path) == before  # nothing written, no --out folder
    assert not (tmp_path / "out").exists()


@pytest.fixture(scope="module")
def panel():
    return wb.load_design(fuzz_placement.PANEL)


@pytest.fixture(scope="module")
def panel_problem(panel):
    return placement_problem(panel)


@pytest.fixture(scope="module")
def big_grid(tmp_path_factory):
    """The panel design with 1,922 candidates (read, never analysed here)."""
    folder = tmp_path_factory.mktemp("grid")
    return wb.load_design(fuzz_placement.panel(fuzz_placement.BIG_GRID)(folder))


def test_the_api_refuses_the_same_searches_before_the_modal_analysis(big_grid, panel):
    assert big_grid.placement.candidates.p == 1922
    with pytest.raises(ResourceLimitError, match=r"choosing 64 of 1922 .*placement_sets"):
        wb.place_actuators(big_grid, 64, "gramian")
    with pytest.raises(ResourceLimitError, match=r"the curve for k = 1\.\.56 of 56 .*fits"):
        placement_curve(panel, range(1, 57), "gramian")
    with pytest.raises(ResourceLimitError, match=r"limit is 1,000 "):
        wb.place_actuators(panel, 4, "gramian", max_sets=1000)
    # an unbounded iterable of counts is read only up to the candidates
    with pytest.raises(ResourceLimitError, match=r"k = 1\.\.56"):
        placement_curve(panel, range(1, 10**12), "gramian")
    assert "_dense_plant" not in vars(big_grid)  # refused from the counts alone: no plant built


def test_what_fits_runs_and_scores_what_was_estimated(panel, panel_problem):
    c = panel_problem.candidates.p
    exhaustive = search_placement(panel_problem, 2, "gramian")
    estimate = placement_estimate(panel, 2, "gramian")
    assert estimate.route(2) == exhaustive.method == "exhaustive"
    assert estimate.sets == exhaustive.tried + c == math.comb(c, 2) + c
    greedy = search_placement(panel_problem, 4, "gramian")
    estimate = placement_estimate(panel, 4, "gramian")
    assert greedy.method == "greedy+swap"
    assert 0.8 < (greedy.tried + c) / estimate.sets < 1.2, (greedy.tried, estimate.sets)
    # the limit is the estimate, counted by cost: just below refuses, at it runs
    assert estimate.work > estimate.sets  # a set of 4 gramians counts 1.125
    with pytest.raises(ResourceLimitError):
        search_placement(panel_problem, 4, "gramian", max_sets=int(estimate.work) - 1)
    again = search_placement(panel_problem, 4, "gramian", max_sets=math.ceil(estimate.work))
    assert again.best == greedy.best


def test_a_raised_limit_in_the_design_file_lets_the_search_run(tmp_path):
    def design(limit):
        append = f"\n[limits]\nplacement_sets = {limit}\n"
        return str(fuzz_placement.panel(append=append)(tmp_path))

    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr):
        assert main(["place", design(30000), "--count", "4", "--json"]) == 2
    assert "would score about 34,627 sets (38,940 counted" in stderr.getvalue()
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        assert main(["place", design(40000), "--count", "4", "--json"]) == 0
    # the swap passes' count follows the scores' rounding: the estimate's ballpark, under the limit
    tried = json.loads(stdout.getvalue())["tried"]
    assert 0.8 * 34627 < tried < 40000, tried


def test_greedy_alone_is_the_cheap_route_for_many_actuators(tmp_path):
    """`[placement] method = "greedy"`, the route the refusal of --count 64
    suggests: the greedy sets only, sum over i < k of (c - i)."""
    edits = (*fuzz_placement.BIG_GRID, ("[placement]", '[placement]\nmethod = "greedy"'))
    path = fuzz_placement.panel(edits)(tmp_path)
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        assert main(["place", str(path), "--count", "12", "--json"]) == 0
    record = json.loads(stdout.getvalue())
    assert record["method"] == "greedy" and len(record["best"][0]["actuators"]) == 12
    assert record["tried"] == sum(1922 - i for i in range(12))


def test_the_estimate_is_the_progress_line(panel_problem):
    stream = io.StringIO()
    progress = Progress("workbench place", stream=stream, enabled=True)
    search_placement(panel_problem, 2, "gramian", progress=progress)
    lines = [line for line in stream.getvalue().splitlines() if "s to evaluate" in line]
    assert any(
        line.startswith(
            "workbench place: placement: exhaustive, about 1,596 sets to evaluate (1596 sets): "
        )
        for line in lines
    ), stream.getvalue()[-400:]


def test_a_search_far_beyond_its_estimate_is_stopped(panel_problem, monkeypatch):
    """Were the swaps to take many more passes than estimated, the search
    stops past the limit and twice its estimate (here the estimate is made
    to count one start of the 33 the search makes)."""
    monkeypatch.setattr(placement, "RESTARTS", 0)
    estimate = placement.SearchEstimate(56, (4,), "gramian", 8, 8)
    with pytest.raises(ResourceLimitError, match="far beyond its estimate"):
        search_placement(panel_problem, 4, "gramian", max_sets=math.ceil(estimate.work))


@pytest.mark.parametrize(
    "call, error, message",
    [
        (lambda p: search_placement(p, 2, ["gramian"]), ArgumentError, "criterion must be"),
        (lambda p: search_placement(p, 2, method=None), ArgumentError, "method must be one of"),
        (lambda p: search_placement(p, 2, keep=10**9), ArgumentError, "keep must be at most"),
        (lambda p: search_placement(p, 2, reach_all="no"), ArgumentTypeError, "reach_all must"),
        (lambda p: search_placement(p, 2, progress=None), ArgumentTypeError, "progress must"),
        (lambda p: search_placement(p, 2, max_sets=0), ArgumentError, "max_sets must be a pos"),
        (lambda p: search_placement(p, True), ArgumentError, r"count must be an integer in"),
        (lambda p: search_placement(p, 2.0), ArgumentError, r"count must be an integer in"),
        (lambda p: search_placement(p, 57), ArgumentError, r"in 1\.\.56 \(the candidates\)"),
    ],
)
def test_bad_search_arguments(panel_problem, call, error, message):
    with pytest.raises(error, match=message):
        call(panel_problem)


@pytest.mark.parametrize(
    "counts, error, message",
    [
        ("abc", ArgumentTypeError, "counts must be an iterable of integers"),
        (3, ArgumentTypeError, "counts must be an iterable of integers"),
        ([3, 1], ArgumentError, "counts must increase; got 1 after 3"),
        ([1.5], ArgumentError, "counts must be positive integers"),
        ([0, 1], ArgumentError, "counts must be positive integers"),
    ],
)
def test_bad_curve_counts(panel, panel_problem, counts, error, message):
    with pytest.raises(error, match=message):
        placement_curve(panel, counts, "gramian", problem=panel_problem)


def test_a_curve_of_counts_above_the_candidates_is_empty(panel, panel_problem):
    curve = placement_curve(panel, range(100, 200), "gramian", problem=panel_problem)
    assert len(curve) == 0 and curve.index.name == "actuators (k)"


@pytest.fixture(scope="module")
def lattice():
    return spinning_lattice(*fuzz_placement.LATTICE, spin_rate=1.0)  # n = 2100, sparse


def test_craig_bampton_refuses_a_reduced_plant_above_the_dense_limit(lattice):
    retained = ["x1", "y1", "x2", "y2"]
    with pytest.raises(ResourceLimitError, match=r"4 retained coordinates \+ 1997 modes = 2001"):
        craig_bampton(lattice, retained, 1997)
    with pytest.raises(ResourceLimitError, match=r"the limit is 1 kB \(no mode fits\)"):
        craig_bampton(lattice, retained, 10, max_memory=1024)


def test_the_accuracy_compares_what_the_sparse_route_gives(lattice):
    """A reduced model of a sparse plant above the dense limit: its accuracy
    asks the full model only for pairs its sparse route computes (a quarter
    of n; it used to ask for all of the reduced plant's, refused after the
    reduced plant's own analysis), and by default at most `ACCURACY_PAIRS`."""
    order = 600  # a stand-in reduced plant: the count is checked before any analysis
    system = wb.GyroscopicSystem(
        np.eye(order), np.zeros((order, order)), np.diag(np.arange(1.0, order + 1))
    )
    reduced = ReducedModel(lattice, system, np.zeros((lattice.n, order)), (0,), np.ones(1))
    with pytest.raises(ArgumentError, match=r"count must be in 1\.\.524 \(the pairs both"):
        reduced.accuracy(count=525)
    with pytest.raises(ArgumentError, match="count must be an integer"):
        reduced.accuracy(count=2.0)
    small = craig_bampton(lattice, ["x1"], 6)
    table = small.accuracy()
    assert len(table) == min(7, ACCURACY_PAIRS)
    assert np.all(table["relative difference"] > -1e-9)  # Rayleigh-Ritz: from above


def test_a_curve_row_without_a_set_is_null_in_json(tmp_path):
    """No single y or z force reaches every mode: k = 1 has no set. `place
    --curve --json` gave a traceback (int of NaN); its row is nulls."""
    path = fuzz_placement.panel((('"y", "z", "yz"', '"y", "z"'),))(tmp_path)
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        assert main(["place", str(path), "--count", "2", "--curve", "--json"]) == 0
    first, second = json.loads(stdout.getvalue())["curve"]
    assert first == {"count": 1, "score": None, "actuators": [], "method": None, "tried": None}
    assert second["method"] == "exhaustive" and len(second["actuators"]) == 2
