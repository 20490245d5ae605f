"""Design studies: study files, runs in one process and on Dask, resuming,
failures, lost workers, the CLI and the study report (issue 14).

No test waits a fixed time for something to happen: the runs are watched
through the trace file every process writes (``WORKBENCH_STUDY_TRACE``) or
the store, polled until the awaited line or row appears.
"""

import json
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import threading
import time
from contextlib import closing
from pathlib import Path

import numpy as np
import pytest

import workbench as wb
from workbench.errors import DesignFileError
from workbench.studies import ResultStore, read_study

ROOT = Path(__file__).resolve().parents[1]
DESIGNS = ROOT / "designs"

ROTOR_STUDY = f"""
name = "rotor_sweep"
design = "{DESIGNS / "rotor.toml"}"

[parameters."plant.g"]
distribution = "grid"
start = 0.5
stop = 2.0
count = 4
relative = true

[parameters."laws.damp.rates"]
distribution = "list"
values = [0.4, 0.8, 1.6]

[compute]
modes = true
comparison = {{ designs = ["modal_proportional", "lqr"], metrics = ["settling_time", "fuel"] }}
simulation = {{ law = "damp", metrics = ["settling_time", "energy"] }}
"""


def _write(folder, text, name="study.toml"):
    path = Path(folder, name)
    path.write_text(textwrap.dedent(text))
    return path


def _rows(path):
    """Every row of a store but its timings, by key."""
    with closing(sqlite3.connect(path)) as connection:
        rows = connection.execute(
            "SELECT key, study, version, parameters, metrics, status, error FROM cases"
        ).fetchall()
    return {row[0]: row[1:] for row in rows}


def _trace(path):
    if not path.exists():
        return []
    # event, key, pid (the time dropped)
    return [line.split()[:3] for line in path.read_text().splitlines() if line.strip()]


def _wait(condition, what, timeout=300.0):
    """Poll `condition` until true (a generous bound: the machine may be loaded)."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def _cli(*args, env=None, **kwargs):
    return subprocess.run(
        [sys.executable, "-m", "workbench", *map(str, args)],
        capture_output=True,
        text=True,
        env={**os.environ, **(env or {})},
        **kwargs,
    )


# --- the study file ---------------------------------------------------------


def test_cases_are_the_grid_product_in_file_order(tmp_path):
    spec = read_study(_write(tmp_path, ROTOR_STUDY))
    cases = spec.cases()
    assert spec.count == len(cases) == 12
    assert [case["plant.g"] for case in cases[::3]] == pytest.approx([0.5, 1.0, 1.5, 2.0])
    assert [case["laws.damp.rates"] for case in cases[:3]] == [0.4, 0.8, 1.6]


def test_random_cases_are_seeded_and_bounded(tmp_path):
    text = f"""
    name = "draws"
    design = "{DESIGNS / "rotor.toml"}"
    samples = 500
    seed = 7
    [parameters."plant.k[0][0]"]
    distribution = "normal"
    mean = 100.0
    std = 20.0
    low = 80.0
    high = 110.0
    [parameters."laws.damp.rates"]
    distribution = "log_uniform"
    low = 0.1
    high = 10.0
    [compute]
    modes = true
    """
    first = read_study(_write(tmp_path, text)).cases()
    again = read_study(_write(tmp_path, text)).cases()
    assert first == again
    k = np.array([case["plant.k[0][0]"] for case in first])
    rates = np.array([case["laws.damp.rates"] for case in first])
    assert k.min() >= 80.0 and k.max() <= 110.0
    assert rates.min() >= 0.1 and rates.max() <= 10.0
    # log-uniform: about half the draws below the geometric mean, 1
    assert 0.4 < np.mean(rates < 1.0) < 0.6
    reseeded = read_study(_write(tmp_path, text.replace("seed = 7", "seed = 8"))).cases()
    assert reseeded != first


def test_a_relative_parameter_scales_the_base_value(tmp_path):
    from workbench.designs import design_from_data
    from workbench.studies.spec import apply_case, case_values

    spec = read_study(_write(tmp_path, ROTOR_STUDY))
    case = spec.cases()[-1]  # g x 2, rates 1.6
    design = design_from_data(
        apply_case(spec.design_data, case_values(spec, case)), spec.design_path
    )
    base = wb.load_design(DESIGNS / "rotor.toml")
    assert np.allclose(design.system().g, 2.0 * base.system().g, rtol=0, atol=1e-12)
    assert np.all(design.laws["damp"].values["rates"] == 1.6)


@pytest.mark.parametrize(
    ("edit", "key"),
    [
        ('distribution = "list"', 'parameters."plant.g".distribution'),
        ('stop = "two"', 'parameters."plant.g".stop'),
        ('[parameters."plant.gg"]', "plant.gg"),
        ('metrics = ["settling_time", "fuel"] }', None),
        ("modes = true", None),
    ],
)
def test_a_malformed_study_file_is_one_line_naming_the_key(tmp_path, edit, key):
    broken = {
        'distribution = "list"': ROTOR_STUDY.replace(
            'distribution = "grid"', 'distribution = "gird"'
        ),
        'stop = "two"': ROTOR_STUDY.replace("stop = 2.0", 'stop = "two"'),
        '[parameters."plant.gg"]': ROTOR_STUDY.replace(
            '[parameters."plant.g"]', '[parameters."plant.gg"]'
        ),
        'metrics = ["settling_time", "fuel"] }': ROTOR_STUDY.replace(
            '"settling_time", "fuel"', '"settling_time", "fuell"'
        ),
        "modes = true": ROTOR_STUDY.replace("modes = true", "modes = 1"),
    }[edit]
    path = _write(tmp_path, broken)
    result = _cli("study", path, "--workers", "0", "--store", tmp_path / "s.sqlite")
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("workbench: error: ")
    assert str(path) in lines[0]
    expected = {
        'distribution = "list"': ('parameters."plant.g".distribution', "gird"),
        'stop = "two"': ('parameters."plant.g".stop', "expected a number"),
        '[parameters."plant.gg"]': ('parameters."plant.gg"', "the base design has no plant.gg"),
        'metrics = ["settling_time", "fuel"] }': ("compute.comparison.metrics", "fuell"),
        "modes = true": ("compute.modes", "expected true or false"),
    }[edit]
    for part in expected:
        assert part in lines[0]
    assert not (tmp_path / "s.sqlite").exists()  # refused before the store is made


def test_random_parameters_need_samples_and_seed(tmp_path):
    text = ROTOR_STUDY.replace(
        'distribution = "grid"\nstart = 0.5\nstop = 2.0\ncount = 4',
        'distribution = "uniform"\nlow = 0.5\nhigh = 2.0',
    )
    with pytest.raises(DesignFileError, match=r"samples: required with random parameters"):
        read_study(_write(tmp_path, text))


def test_robustness_may_vary_the_plant_only(tmp_path):
    text = f"""
    name = "r"
    design = "{DESIGNS / "rotor.toml"}"
    [parameters."laws.damp.rates"]
    distribution = "list"
    values = [0.4]
    [compute.robustness]
    designs = ["lqr"]
    """
    with pytest.raises(DesignFileError, match=r"compute.robustness: .*only plant parameters"):
        read_study(_write(tmp_path, text))


# --- runs ----------------------------------------------------------------------


def test_one_process_and_two_workers_give_identical_stores(tmp_path):
    path = _write(tmp_path, ROTOR_STUDY)
    serial = wb.Study.from_file(path, store=tmp_path / "serial.sqlite").run(workers=0)
    parallel = wb.Study.from_file(path, store=tmp_path / "parallel.sqlite").run(workers=2)
    assert serial.computed == parallel.computed == 12
    assert serial.done == parallel.done == 12 and serial.failed == parallel.failed == 0
    assert _rows(tmp_path / "serial.sqlite") == _rows(tmp_path / "parallel.sqlite")
    results = wb.Study.from_file(path, store=tmp_path / "serial.sqlite").results()
    assert len(results) == 12 and (results["status"] == "done").all()
    # a second route to one case: the same design loaded and compared by hand
    design = wb.load_design(DESIGNS / "rotor.toml")
    row = results[(results["plant.g"] == 1.0) & (results["laws.damp.rates"] == 0.8)].iloc[0]
    comparison = wb.compare(design)
    assert row["metric.lqr.settling_time"] == pytest.approx(
        comparison.metrics.loc["lqr", "settling time [s]"], rel=1e-12
    )
    assert row["metric.frequency.1"] == pytest.approx(design.modes().frequencies[0], rel=1e-12)


def test_a_run_again_computes_nothing_and_an_edited_base_everything(tmp_path):
    design = tmp_path / "rotor.toml"
    design.write_text((DESIGNS / "rotor.toml").read_text())
    path = _write(tmp_path, ROTOR_STUDY.replace(str(DESIGNS / "rotor.toml"), "rotor.toml"))
    store = tmp_path / "s.sqlite"
    assert wb.Study.from_file(path, store=store).run(workers=0).computed == 12
    assert wb.Study.from_file(path, store=store).run(workers=0).computed == 0
    design.write_text(design.read_text().replace("rates = 0.8", "rates = 0.9"))
    again = wb.Study.from_file(path, store=store).run(workers=0)
    assert again.computed == 12 and again.done == 12  # the old rows are not this study's
    assert len(wb.Study.from_file(path, store=store).results()) == 12


def test_a_failing_case_is_recorded_and_the_rest_complete(tmp_path):
    # each value is a valid design (checked when the file is read); a 1e5 s run
    # is refused by the memory limit only when it is about to run
    text = f"""
    name = "fails"
    design = "{DESIGNS / "rotor.toml"}"
    [parameters."simulation.duration"]
    distribution = "list"
    values = [20.0, 100000.0, 10.0]
    [parameters."laws.damp.rates"]
    distribution = "list"
    values = [0.4, 0.8]
    [compute]
    modes = true
    simulation = {{ law = "damp", metrics = ["settling_time"] }}
    """
    study = wb.Study.from_file(_write(tmp_path, text), store=tmp_path / "s.sqlite")
    run = study.run(workers=0)
    assert (run.cases, run.done, run.failed, run.computed) == (6, 4, 2, 6)
    results = study.results()
    failed = results[results["status"] == "failed"]
    assert set(failed["simulation.duration"]) == {100000.0}
    assert failed["error"].str.startswith("ResourceLimitError: ").all()
    assert failed["error"].str.contains("the limit is 500 MB").all()
    assert results.loc[results["status"] == "done", "metric.frequency.1"].notna().all()
    from workbench.report.study_report import write_study_report

    report = write_study_report(study, tmp_path / "report")
    text = (tmp_path / "report" / "report.md").read_text()
    assert "2 of the 6 computed cases (33.3 %) raised an error" in text
    assert report.tables["failures"]["cases"].sum() == 2


def _alive(pid):
    """Whether process `pid` still runs (a zombie, ended but not reaped, does not)."""
    try:
        state = Path(f"/proc/{int(pid)}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError, IndexError):
        return False
    return state != "Z"


def _stored(path):
    """Rows in the store at `path` now (0 if it is not there yet)."""
    if not path.exists():
        return 0
    try:
        with closing(sqlite3.connect(f"file:{path}?mode=ro", uri=True)) as connection:
            return connection.execute("SELECT COUNT(*) FROM cases").fetchone()[0]
    except sqlite3.OperationalError:  # created, the table not yet
        return 0


@pytest.mark.parametrize("workers", ["0", "2"])
def test_sigkill_mid_run_then_again_computes_each_case_once(tmp_path, workers):
    # 40 cases: the run is still going when the third is stored, even on an idle machine
    path = _write(
        tmp_path,
        ROTOR_STUDY.replace("count = 4", "count = 40").replace(
            '"laws.damp.rates"]\ndistribution = "list"\nvalues = [0.4, 0.8, 1.6]',
            '"laws.damp.rates"]\ndistribution = "list"\nvalues = [0.8]',
        ),
    )
    store, trace = tmp_path / "s.sqlite", tmp_path / "trace"
    env = {"WORKBENCH_STUDY_TRACE": str(trace)}
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "workbench",
            "study",
            str(path),
            "--workers",
            workers,
            "--batch",
            "1",
            "--store",
            str(store),
        ],
        env={**os.environ, **env},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        _wait(lambda: _stored(store) >= 3, "three cases in the store")
        os.kill(process.pid, signal.SIGKILL)
    finally:
        process.wait()
    with ResultStore(store, "rotor_sweep") as opened:
        assert opened.integrity() == "ok"
        kept = opened.done_keys()
    assert 3 <= len(kept) < 40
    # the killed run's worker processes may finish the case they hold: wait until
    # they are gone, so that every trace line after this point is the new run's
    _wait(lambda: not any(_alive(pid) for _, _, pid in _trace(trace)), "the old workers to end")
    first = len(_trace(trace))
    result = _cli("study", path, "--workers", workers, "--store", store, "--json", env=env)
    assert result.returncode == 0, result.stderr
    record = json.loads(result.stdout)
    assert record == {
        "cases": 40,
        "done": 40,
        "failed": 0,
        "computed": 40 - len(kept),
        "store": str(store),
    }
    second = [key for event, key, _ in _trace(trace)[first:] if event == "end"]
    assert len(second) == len(set(second)) == 40 - len(kept)
    assert not set(second) & kept  # nothing the store held was computed again
    assert set(second) | kept == set(_rows(store))
    assert len(_rows(store)) == 40


def test_a_worker_killed_mid_case_is_recovered(tmp_path, monkeypatch):
    from distributed import Client, LocalCluster

    text = f"""
    name = "slow"
    design = "{DESIGNS / "dual_spin_1979.toml"}"
    batch = 1
    [parameters."plant.spin_rate"]
    distribution = "grid"
    start = 0.95
    stop = 1.05
    count = 8
    relative = true
    [compute.robustness]
    designs = ["modal_relay"]
    metrics = ["settled", "fuel"]
    """
    trace = tmp_path / "trace"
    monkeypatch.setenv("WORKBENCH_STUDY_TRACE", str(trace))
    study = wb.Study.from_file(_write(tmp_path, text), store=tmp_path / "s.sqlite")
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
        ) as cluster,
        Client(cluster) as client,
    ):
        outcome = {}
        runner = threading.Thread(target=lambda: outcome.update(run=study.run(client)))
        runner.start()
        killed = None
        try:
            for _ in range(20):  # until a worker is killed while a case of it runs
                _wait(lambda: any(line[0] == "start" for line in _trace(trace)), "a case")

                def running():
                    last = {}
                    for event, key, pid in _trace(trace):
                        last[pid] = (event, key)
                    return [(pid, key) for pid, (event, key) in last.items() if event == "start"]

                _wait(lambda: running() or not runner.is_alive(), "a running case")
                if not runner.is_alive():
                    break
                pid, key = running()[0]
                os.kill(int(pid), signal.SIGKILL)
                lines = _trace(trace)
                if [event for event, _, p in lines if p == pid][-1] == "start":
                    killed = (pid, key)
                    break
        finally:
            runner.join()
    assert killed is not None, "no worker was killed during a case"
    run = outcome["run"]
    assert (run.done, run.failed, run.computed) == (8, 0, 8)
    starts = [key for event, key, _ in _trace(trace) if event == "start"]
    ends = [key for event, key, _ in _trace(trace) if event == "end"]
    assert starts.count(killed[1]) >= 2  # computed again elsewhere
    assert sorted(set(ends)) == sorted(_rows(tmp_path / "s.sqlite"))


def test_robustness_at_the_nominal_plant_is_the_comparison(tmp_path):
    text = f"""
    name = "nominal"
    design = "{DESIGNS / "dual_spin_1979.toml"}"
    [parameters."plant.spin_rate"]
    distribution = "list"
    values = [1.0, 1.05]
    relative = true
    [compute.robustness]
    designs = ["lqr", "modal_proportional"]
    """
    study = wb.Study.from_file(_write(tmp_path, text), store=tmp_path / "s.sqlite")
    study.run(workers=0)
    results = study.results().set_index("plant.spin_rate")
    design = wb.load_design(DESIGNS / "dual_spin_1979.toml")
    comparison = wb.compare(design)
    for name in ("lqr", "modal_proportional"):
        metrics = comparison.metrics.loc[name]
        assert results.at[1.0, f"metric.{name}.settling_time"] == pytest.approx(
            metrics["settling time [s]"], rel=1e-9
        )
        assert results.at[1.0, f"metric.{name}.fuel"] == pytest.approx(metrics["fuel"], rel=1e-9)
        assert results.at[1.0, f"metric.{name}.max_real_part"] == pytest.approx(
            metrics["max real part"], rel=1e-9
        )
        # the perturbed plant: the controller's loop closed by hand on it
        item = comparison.designs[name]
        poles = np.linalg.eigvals(
            item.closed_loop_matrix_on(design.system(spin_rate=1.05 * design.spin_rate))
        )
        assert results.at[1.05, f"metric.{name}.max_real_part"] == pytest.approx(
            poles.real.max(), rel=1e-9
        )
        assert results.at[1.05, f"metric.{name}.stable"] == float(poles.real.max() < 0)


# --- the command line, exports and the report -----------------------------------


def test_a_second_writer_is_refused_with_one_line(tmp_path):
    path = _write(tmp_path, ROTOR_STUDY)
    store = tmp_path / "s.sqlite"
    with ResultStore(store, "rotor_sweep") as held, held.writer():
        result = _cli("study", path, "--workers", "0", "--store", store)
    assert result.returncode == 2
    assert "another process is writing this results store" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_the_cli_runs_exports_and_reports(tmp_path):
    path = _write(tmp_path, ROTOR_STUDY)
    store, out = tmp_path / "s.sqlite", tmp_path / "report"
    result = _cli(
        "study",
        path,
        "--workers",
        "0",
        "--store",
        store,
        "--report",
        out,
        "--csv",
        tmp_path / "r.csv",
        "--parquet",
        tmp_path / "r.parquet",
        "--json",
    )
    assert result.returncode == 0, result.stderr
    record = json.loads(result.stdout)
    assert (record["cases"], record["done"], record["computed"]) == (12, 12, 12)
    import pandas as pd

    csv = pd.read_csv(tmp_path / "r.csv", index_col="key")
    parquet = pd.read_parquet(tmp_path / "r.parquet")
    assert len(csv) == len(parquet) == 12
    assert np.allclose(csv["metric.lqr.fuel"], parquet.loc[csv.index, "metric.lqr.fuel"])
    html = (out / "report.html").read_text()
    assert "Design study: rotor_sweep" in html and "Metrics against the parameters" in html
    assert (out / "figures" / "pareto.png").exists()
    # an export never overwrites a file, and refuses before any work
    again = _cli("study", path, "--workers", "0", "--store", store, "--csv", tmp_path / "r.csv")
    assert again.returncode == 2 and "does not overwrite" in again.stderr


def test_the_report_from_a_partial_store_says_what_is_missing(tmp_path):
    path = _write(tmp_path, ROTOR_STUDY)
    study = wb.Study.from_file(path, store=tmp_path / "s.sqlite")
    plan = study.plan()
    from workbench.studies.evaluate import evaluate_batch

    with study.store() as store, store.writer():
        for key, parameters, metrics, error, seconds in evaluate_batch(plan, study.cases()[:5]):
            store.record(parameters, metrics, error=error, seconds=seconds, key=key)
    result = _cli(
        "study",
        path,
        "--store",
        tmp_path / "s.sqlite",
        "--from-store",
        "--report",
        tmp_path / "out",
        "--json",
    )
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["computed"] == 0
    text = (tmp_path / "out" / "report.md").read_text()
    assert "12 cases, of which 5 computed and 0 failed are in the store; 7 not computed yet" in text
    assert "the rest not computed yet" in text


def test_an_unreachable_scheduler_is_one_line_and_leaves_no_store(tmp_path):
    import socket

    with socket.socket() as probe:  # a port nothing listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    path = _write(tmp_path, ROTOR_STUDY)
    store = tmp_path / "s.sqlite"
    result = _cli("study", path, "--scheduler", f"tcp://127.0.0.1:{port}", "--store", store)
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1
    assert result.stderr.startswith(
        f"workbench: error: cannot reach the Dask scheduler at tcp://127.0.0.1:{port}"
    )
    assert not list(tmp_path.glob("s.sqlite*"))


# --- found in review: wrong numbers that must not be stored, and refusals -------------


def _refused(tmp_path, text, *parts):
    path = _write(tmp_path, text, name="refused.toml")
    with pytest.raises(DesignFileError) as raised:
        read_study(path)
    for part in parts:
        assert part in str(raised.value), str(raised.value)


def test_toggling_relative_computes_again(tmp_path):
    text = f"""
    name = "rel"
    design = "{DESIGNS / "rotor.toml"}"
    [parameters."plant.k[0][0]"]
    distribution = "list"
    values = [0.9, 1.1]
    relative = true
    [compute]
    modes = true
    """
    store = tmp_path / "s.sqlite"
    scaled = wb.Study.from_file(_write(tmp_path, text), store=store)
    assert scaled.run(workers=0).computed == 2
    plain = wb.Study.from_file(
        _write(tmp_path, text.replace("relative = true", "relative = false")), store=store
    )
    assert plain.run(workers=0).computed == 2
    frequencies = plain.results()["metric.frequency.1"].to_numpy()
    base = wb.load_design(DESIGNS / "rotor.toml").system()
    expected = []
    for value in (0.9, 1.1):  # k[0][0] set to the value itself: the state matrix's eigenvalues
        k = base.k.copy()
        k[0, 0] = value
        a = np.block(
            [
                [-np.linalg.solve(base.m, base.g), -np.linalg.solve(base.m, k)],
                [np.eye(2), np.zeros((2, 2))],
            ]
        )
        expected.append(np.sort(np.abs(np.linalg.eigvals(a).imag))[0])
    assert frequencies == pytest.approx(expected, rel=1e-9)
    assert "metric.frequency.1" in scaled.results()  # the earlier rows are kept apart


def test_results_hold_only_the_current_rows_columns(tmp_path):
    store = tmp_path / "s.sqlite"
    first = _write(tmp_path, ROTOR_STUDY)
    wb.Study.from_file(first, store=store).run(workers=0)
    other = ROTOR_STUDY.replace('[parameters."plant.g"]', '[parameters."plant.k[1][1]"]')
    other = other.replace("comparison = {", "# comparison = {")
    study = wb.Study.from_file(_write(tmp_path, other, name="other.toml"), store=store)
    summary = study.summary()
    assert (summary.done, summary.failed) == (0, 0) and study.results().empty
    result = _cli(
        "study",
        tmp_path / "other.toml",
        "--store",
        store,
        "--from-store",
        "--csv",
        tmp_path / "r.csv",
    )
    assert result.returncode == 0, result.stderr
    study.run(workers=0)
    columns = study.results().columns
    assert "plant.k[1][1]" in columns and "plant.g" not in columns
    assert not any(column.startswith("metric.lqr") for column in columns)


def test_study_files_refused_when_read(tmp_path):
    rotor = DESIGNS / "rotor.toml"
    head = f'name = "x"\ndesign = "{rotor}"\n'
    modes = "[compute]\nmodes = true\n"
    _refused(
        tmp_path,
        head + '[parameters."plant.k[0][0]\\n"]\ndistribution = "list"\nvalues = [1.0]\n' + modes,
        "a parameter's key is a path",
    )
    _refused(
        tmp_path,
        head
        + '[parameters."plant.k[0][0]"]\ndistribution = "list"\nvalues = [100.0, "abc"]\n'
        + modes,
        "parameters.\"plant.k[0][0]\" = 'abc' does not make a valid design",
    )
    _refused(
        tmp_path,
        head + '[parameters."plant.k[0][0]"]\ndistribution = "list"\nvalues = [50.0]\n'
        '[parameters."plant.k[0][00]"]\ndistribution = "list"\nvalues = [60.0]\n' + modes,
        "sets the same value as",
    )
    _refused(
        tmp_path,
        head + '[parameters."plant.k"]\ndistribution = "grid"\nstart = 1.0\nstop = 2.0\n'
        'count = 2\nrelative = true\n[parameters."plant.k[0][0]"]\ndistribution = "list"\n'
        "values = [60.0]\n" + modes,
        "overlaps",
    )
    _refused(
        tmp_path,
        head + '[parameters."plant.k[0][0]"]\ndistribution = "grid"\nstart = 100.0\n'
        "stop = 100.00000000000003\ncount = 6\n" + modes,
        "values repeat",
    )
    _refused(
        tmp_path,
        head + '[parameters."plant.k[0][0]"]\ndistribution = "list"\nvalues = [1, 1.0]\n' + modes,
        "values repeat",
    )
    _refused(
        tmp_path,
        head + '[parameters."name.x"]\ndistribution = "list"\nvalues = ["a"]\n' + modes,
        "name is a string",
    )
    _refused(
        tmp_path,
        head + '[parameters."plant.k[0][0]"]\ndistribution = "list"\nvalues = [1.0]\n'
        "[compute.comparison]\n[compute.robustness]\n",
        "run them as two studies",
    )
    oscillator = f'name = "x"\ndesign = "{DESIGNS / "oscillator.toml"}"\n'
    _refused(
        tmp_path,
        oscillator + '[parameters."plant.k[0][0]"]\ndistribution = "list"\nvalues = [1.0]\n'
        '[compute.robustness]\ndesigns = ["lqr", "modal_proportional_observer"]\n',
        "compute.robustness.designs: the base design makes no modal_proportional_observer",
    )
    _refused(
        tmp_path,
        'name = "x"\ndesign = "nope.toml"\n[parameters."a"]\n'
        'distribution = "list"\nvalues = [1]\n' + modes,
        "refused.toml: design: ",
    )


def test_an_integer_grid_gives_integers(tmp_path):
    text = f"""
    name = "counts"
    design = "{DESIGNS / "dual_spin_panels.toml"}"
    [parameters."placement.count"]
    distribution = "grid"
    start = 1
    stop = 3
    count = 3
    [compute.placement]
    metrics = ["score"]
    """
    spec = read_study(_write(tmp_path, text))
    assert [case["placement.count"] for case in spec.cases()] == [1, 2, 3]
    assert all(type(case["placement.count"]) is int for case in spec.cases())


def test_exports_are_refused_before_the_run(tmp_path):
    path = _write(tmp_path, ROTOR_STUDY)
    store = tmp_path / "s.sqlite"
    for args, message in (
        (("--csv", tmp_path / "missing" / "r.csv"), "its folder does not exist"),
        (("--csv", tmp_path / "r.out", "--parquet", tmp_path / "r.out"), "the same file"),
        (("--csv", store), "is the results store"),
    ):
        result = _cli("study", path, "--workers", "0", "--store", store, *args)
        assert result.returncode == 2 and message in result.stderr, result.stderr
        assert not store.exists()  # refused before the run made it
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("mine")
    result = _cli("study", path, "--workers", "0", "--store", store, "--report", tmp_path / "mine")
    assert result.returncode == 2 and result.stderr.startswith("workbench: error: --report ")
    assert (tmp_path / "mine" / "notes.txt").read_text() == "mine" and not store.exists()


@pytest.mark.parametrize(
    "name", ["rotor", "oscillator", "shear_building", "dual_spin_panels", "dual_spin_1979"]
)
def test_the_designs_a_study_may_name_are_those_the_comparison_builds(name):
    """`available_designs` reads off the tables what `comparison_designs` builds."""
    from workbench.analysis.comparison import available_designs, comparison_designs

    design = wb.load_design(DESIGNS / f"{name}.toml")
    assert available_designs(design) == list(comparison_designs(design)[0])


@pytest.mark.parametrize("workers", [0, -1, 10**6, 1.5, True])
def test_a_local_cluster_of_no_or_too_many_workers_is_refused_before_it_starts(workers):
    from workbench.errors import ArgumentError
    from workbench.studies.study import local_cluster

    with pytest.raises(ArgumentError, match="workers must"):
        local_cluster(workers)
