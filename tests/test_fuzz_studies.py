"""Hostile stores, schedulers and worker counts for `workbench study` (tests/fuzz_studies.py).

Every case ends in one line naming the store or option, exit status 2, no traceback, within
`fuzzing.run_bounded`'s bounds where memory or a hang is at stake, and leaves its folder as it
was (every file's bytes, the listing). Beside them: a store is exported from a read-only folder
without a write, read while a writer runs, and a real Dask scheduler still answers the probe.
No worker process is started to test the workers' bound: the cluster is replaced by one that
fails the test if it is ever reached.
"""

import contextlib
import math
import os
import sqlite3

import distributed
import fuzz_studies
import fuzzing
import pytest

import workbench as wb
from workbench.errors import ArgumentError, ArgumentTypeError, OutputError
from workbench.studies.store import ResultStore

CASES = fuzz_studies.cases()


class _Reached(Exception):
    """The local cluster was about to start."""


@pytest.fixture
def no_cluster(monkeypatch):
    """`distributed.LocalCluster` replaced: reaching it raises `_Reached` (no process starts)."""

    def refuse(*args, **kwargs):
        raise _Reached(kwargs.get("n_workers"))

    monkeypatch.setattr(distributed, "LocalCluster", refuse)


def test_every_surface_has_its_cases():
    surfaces = {case.surface for case in CASES}
    assert surfaces == {"store", "scheduler", "workers"}
    assert len([c for c in CASES if c.surface == "store"]) >= 25
    assert len([c for c in CASES if c.surface == "scheduler"]) >= 15
    assert len({case.name for case in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[f"{c.surface}: {c.name}" for c in CASES])
def test_case(case, tmp_path, no_cluster):
    with contextlib.ExitStack() as stack:
        argv = case.setup(tmp_path, stack)
        before = fuzz_studies.snapshot(tmp_path)
        if case.bounded:
            outcome = fuzzing.run_bounded(argv, tmp_path)
        else:
            outcome = fuzz_studies.run_in_process(argv, tmp_path)
    assert outcome.problem(case.key) is None, (outcome.problem(case.key), outcome.lines[-3:])
    assert fuzz_studies.snapshot(tmp_path) == before


# --- reading needs no write ----------------------------------------------------------------


def _computed_store(folder):
    """The two-case study run in this process into ``folder/store/s.sqlite``."""
    study = fuzz_studies.study_file(folder)
    (folder / "store").mkdir()
    store = folder / "store" / fuzz_studies.STORE
    assert wb.Study.from_file(study, store=store).run(workers=0).done == 2
    return study, store


def test_an_export_from_a_read_only_folder_writes_nothing_there(tmp_path, monkeypatch):
    """The store and its folder made read-only. Root may write there anyway, so the folder's
    listing and bytes are compared after the export and also while the store is open, at each
    read (an SQLite connection that may write makes its ``-wal`` and ``-shm`` files beside the
    store while it is open, and removes them when it closes)."""
    study, store = _computed_store(tmp_path)
    (tmp_path / "out").mkdir()
    seen = []
    for name in ("statuses", "results"):
        read = getattr(ResultStore, name)

        def watched(self, *args, _read=read, **kwargs):
            seen.append(fuzz_studies.snapshot(store.parent))
            return _read(self, *args, **kwargs)

        monkeypatch.setattr(ResultStore, name, watched)
    store.chmod(0o444)
    store.parent.chmod(0o555)
    try:
        before = fuzz_studies.snapshot(store.parent)
        outcome = fuzz_studies.run_in_process(
            [
                "study",
                str(study),
                "--from-store",
                "--store",
                str(store),
                "--csv",
                str(tmp_path / "out" / "r.csv"),
                "--parquet",
                str(tmp_path / "out" / "r.parquet"),
            ],
            tmp_path,
        )
        after = fuzz_studies.snapshot(store.parent)
    finally:
        store.parent.chmod(0o755)
        store.chmod(0o644)
    assert outcome.status == 0, outcome.lines
    assert "2 done" in outcome.stdout
    assert len(seen) >= 2 and all(listing == before for listing in seen)
    assert after == before
    assert len((tmp_path / "out" / "r.csv").read_text().splitlines()) == 3
    with ResultStore(store, "fz", read_only=True) as reader:
        with pytest.raises(OutputError, match="opened read-only"):
            with reader.writer():
                pass
    assert fuzz_studies.snapshot(store.parent) == before


def test_a_store_is_read_while_a_writer_runs(tmp_path):
    """A reader beside a writer that holds the lock reads what it has committed (SQLite's
    ``mode=ro``), and the writer goes on."""
    path = tmp_path / fuzz_studies.STORE
    with ResultStore(path, "fz") as writer, writer.writer():
        writer.record({"i": 1}, {"m": 1.0})
        with ResultStore(path, "fz", read_only=True) as reader:
            assert reader.counts() == {"done": 1, "failed": 0}
            assert list(reader.results()["metric.m"]) == [1.0]
        assert writer.record({"i": 2}, {"m": 2.0})
        assert writer.integrity() == "ok"
    with ResultStore(path, "fz", read_only=True) as reader:
        assert reader.counts() == {"done": 2, "failed": 0}


def test_a_missing_store_is_not_made_by_a_reader(tmp_path):
    with pytest.raises(OutputError, match="no such results store"):
        ResultStore(tmp_path / "none.sqlite", "fz", read_only=True)
    assert list(tmp_path.iterdir()) == []


def test_an_empty_file_is_refused_and_a_new_store_leaves_nothing_beside_it(tmp_path):
    empty = tmp_path / "empty.sqlite"
    empty.write_bytes(b"")
    with pytest.raises(OutputError, match="an empty file, not a workbench results store"):
        ResultStore(empty, "fz")
    assert empty.read_bytes() == b""
    with ResultStore(tmp_path / "new.sqlite", "fz") as store:
        assert store.integrity() == "ok"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty.sqlite", "new.sqlite"]
    with contextlib.closing(sqlite3.connect(tmp_path / "new.sqlite")) as connection:
        assert connection.execute("PRAGMA journal_mode").fetchone() == ("wal",)


def test_a_damaged_store_is_refused_by_the_api_unchanged(tmp_path):
    path = tmp_path / fuzz_studies.STORE
    fuzz_studies.build_store(path)
    fuzz_studies._flip(path, fuzz_studies._page(path))
    before = path.read_bytes()
    with ResultStore(path, "fz") as store:
        with pytest.raises(OutputError, match="the results store is damaged .* .recover"):
            with store.writer():
                pass
    with ResultStore(path, "fz", read_only=True) as store:
        with pytest.raises(OutputError, match="the results store is damaged"):
            store.results()
    assert path.read_bytes() == before


# --- workers --------------------------------------------------------------------------------


def test_workers_are_bounded_by_the_cores_before_any_process(tmp_path, no_cluster):
    study = wb.Study.from_file(fuzz_studies.study_file(tmp_path), store=tmp_path / "s.sqlite")
    bound = 4 * fuzz_studies.cores()
    with pytest.raises(ArgumentError, match=f"at most 4 per core: {bound} on this machine's"):
        study.run(workers=bound + 1)
    for bad in (-1, True, 2.0, "2"):
        with pytest.raises(ArgumentError, match="workers must be an integer >= 0"):
            study.run(workers=bad)
    assert not (tmp_path / "s.sqlite").exists()
    with pytest.raises(_Reached) as reached:  # the bound itself is allowed
        study.run(workers=bound)
    assert reached.value.args == (bound,)
    assert not (tmp_path / "s.sqlite").exists()


# --- the scheduler ----------------------------------------------------------------------------


def test_scheduler_arguments_are_checked_before_the_store(tmp_path):
    study = wb.Study.from_file(fuzz_studies.study_file(tmp_path), store=tmp_path / "s.sqlite")
    with pytest.raises(ArgumentTypeError, match="scheduler must be a str"):
        study.run(scheduler=8786)
    for bad in (0, -1.0, math.nan, math.inf):
        with pytest.raises(ArgumentError, match="connect_timeout must be a finite number"):
            study.run(scheduler="tcp://127.0.0.1:8786", connect_timeout=bad)
    for bad in ("2", True):
        with pytest.raises(ArgumentTypeError, match="connect_timeout must be a number"):
            study.run(scheduler="tcp://127.0.0.1:8786", connect_timeout=bad)
    with pytest.raises(ArgumentError, match="connect_timeout goes with scheduler"):
        study.run(workers=0, connect_timeout=2.0)
    assert not (tmp_path / "s.sqlite").exists()
    outcome = fuzz_studies.run_in_process(
        [
            "study",
            str(tmp_path / "study.toml"),
            "--scheduler",
            "tcp://h:1",
            "--connect-timeout",
            "0",
        ],
        tmp_path,
    )
    assert outcome.status == 2
    assert "--connect-timeout: expected seconds (a number > 0); got '0'" in outcome.lines[-1]


def test_a_dask_scheduler_answers_the_probe(tmp_path):
    """A real scheduler (threads, in this process) passes the handshake and runs the cases."""
    path = fuzz_studies.study_file(tmp_path)
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=False,
        protocol="tcp://",
        host="127.0.0.1",
        dashboard_address=":0",
    ) as cluster:
        run = wb.Study.from_file(path, store=tmp_path / "s.sqlite").run(
            scheduler=cluster.scheduler_address, connect_timeout=30
        )
    assert (run.done, run.computed) == (2, 2)
    assert os.path.exists(tmp_path / "s.sqlite")
