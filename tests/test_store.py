"""The results store of studies (workbench/studies/store.py): SQLite, one row
per case, resumable, one writer at a time, sound after a kill."""

import signal
import sqlite3
import subprocess
import sys
import textwrap

import pytest
from conftest import ROOT, default_signals

from workbench.errors import ArgumentError, OutputError
from workbench.studies.store import ResultStore, StoreBusyError, case_key


def test_record_results_and_resume(tmp_path):
    path = tmp_path / "study.sqlite"
    with ResultStore(path, "mc") as store, store.writer():
        assert store.record({"spin_rate": 6.0, "law": "relay"}, {"settling": 2.5}, seconds=0.2)
        assert store.record({"spin_rate": 7.0, "law": "relay"}, error="LinAlgError: singular")
        # the same case again: the first row is kept
        assert not store.record({"law": "relay", "spin_rate": 6.0}, {"settling": 9.9})
    with ResultStore(path, "mc") as store:  # reopened: what a rerun sees
        assert store.counts() == {"done": 1, "failed": 1}
        assert store.done_keys() == {
            case_key({"spin_rate": 6.0, "law": "relay"}),
            case_key({"spin_rate": 7.0, "law": "relay"}),
        }
        frame = store.results()
        assert list(frame["spin_rate"]) == [6.0, 7.0]
        assert frame["metric.settling"].iloc[0] == 2.5
        assert frame["status"].tolist() == ["done", "failed"]
        assert frame["error"].iloc[1] == "LinAlgError: singular"
        assert store.integrity() == "ok"
    with ResultStore(path, "other") as store:  # another study in the same store
        assert store.done_keys() == set()


def test_keys_are_order_free_and_change_with_the_version():
    assert case_key({"a": 1, "b": [1, 2]}) == case_key({"b": [1, 2], "a": 1})
    assert case_key({"a": 1}) != case_key({"a": 1.5})
    assert case_key({"a": 1}, version="0.1.0") != case_key({"a": 1}, version="0.2.0")
    with pytest.raises(ArgumentError, match="finite numbers only"):
        case_key({"a": float("nan")})


def test_recording_needs_the_writer_lock_and_one_outcome(tmp_path):
    with ResultStore(tmp_path / "s.sqlite", "mc") as store:
        with pytest.raises(OutputError, match="needs the writer lock"):
            store.record({"a": 1}, {"m": 1.0})
        with store.writer():
            with pytest.raises(ArgumentError, match="exactly one of metrics"):
                store.record({"a": 1}, {"m": 1.0}, error="boom")
            with pytest.raises(ArgumentError, match="finite numbers only"):
                store.record({"a": 1}, {"m": float("inf")})


def test_foreign_files_are_refused_and_left_as_they_are(tmp_path):
    text = tmp_path / "notes.sqlite"
    text.write_text("my notes\n")
    with pytest.raises(OutputError, match="not a workbench results store"):
        ResultStore(text, "mc")
    assert text.read_text() == "my notes\n"
    other = tmp_path / "other.sqlite"
    connection = sqlite3.connect(other)
    connection.execute("CREATE TABLE mine (x)")
    connection.commit()
    connection.close()
    before = other.read_bytes()
    with pytest.raises(OutputError, match="an SQLite database that is not a workbench"):
        ResultStore(other, "mc")
    assert other.read_bytes() == before
    with pytest.raises(OutputError, match="is a folder"):
        ResultStore(tmp_path, "mc")


def _child(script):
    """A Python child whose stdout is read line by line (markers, no sleeps)."""
    return subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(script)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        preexec_fn=default_signals,
    )


def test_a_second_writer_is_refused_until_the_first_is_gone(tmp_path):
    path = tmp_path / "s.sqlite"
    ResultStore(path, "mc").close()
    holder = _child(
        f"""
        import sys
        from workbench.studies.store import ResultStore
        store = ResultStore({str(path)!r}, "mc")
        with store.writer():
            print("locked", flush=True)
            sys.stdin.readline()
        """
    )
    assert holder.stdout.readline().strip() == "locked"
    with ResultStore(path, "mc") as store:
        with pytest.raises(StoreBusyError, match="another process is writing this results store"):
            with store.writer():
                pass
        holder.send_signal(signal.SIGKILL)  # a killed writer releases its lock
        holder.wait(timeout=60)
        with store.writer():
            assert store.record({"a": 1}, {"m": 1.0})


def test_a_kill_during_writes_leaves_a_sound_store(tmp_path):
    """SIGKILL a writer recording case after case (after it reports 200
    commits): the store passes SQLite's integrity check and holds every case
    reported committed, each once."""
    path = tmp_path / "s.sqlite"
    writer = _child(
        f"""
        from workbench.studies.store import ResultStore
        store = ResultStore({str(path)!r}, "mc")
        with store.writer():
            for i in range(100000):
                store.record({{"i": i}}, {{"value": float(i), "text": "x" * 500}})
                print(i, flush=True)
        """
    )
    committed = -1
    for line in writer.stdout:
        committed = int(line)
        if committed >= 200:
            break
    writer.send_signal(signal.SIGKILL)
    writer.wait(timeout=60)
    with ResultStore(path, "mc") as store:
        assert store.integrity() == "ok"
        frame = store.results()
        assert frame["i"].is_unique
        assert set(range(committed + 1)) <= set(frame["i"])
        assert (frame["metric.value"] == frame["i"]).all()


def test_csv_export_is_new_and_whole(tmp_path):
    with ResultStore(tmp_path / "s.sqlite", "mc") as store:
        with store.writer():
            store.record({"a": 1}, {"m": 2.0})
        out = store.to_csv(tmp_path / "results.csv")
        assert out.read_text().splitlines()[0] == "key,a,metric.m,status,error,seconds"
        mine = tmp_path / "mine.csv"
        mine.write_text("my data\n")
        with pytest.raises(OutputError, match="exists; the workbench does not overwrite it"):
            store.to_csv(mine)
        assert mine.read_text() == "my data\n"
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []
