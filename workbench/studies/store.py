"""The results store of a study: one SQLite database, one row per case.

A case is keyed by a hash of its parameters and the workbench version
(`case_key`), so that a study run again finds the cases already computed and
computes only the missing ones, and a new workbench version recomputes
everything. Each row holds the parameters and the metrics (JSON), the
status (``"done"`` or ``"failed"``), the error text of a failed case and the
case's own seconds.

Safety:

- the database is SQLite in WAL mode, written in transactions: a process
  killed during a write leaves the store at its last committed state
  (``PRAGMA integrity_check`` passes; `ResultStore.integrity`);
- a case is recorded once: recording a key already present keeps the first
  row and says so (the return value), never duplicates or overwrites it;
- one writer at a time: `ResultStore.writer` takes an exclusive lock on the
  database file (``flock``, released when the process ends, even by
  SIGKILL); a second writer is refused with a message naming the store;
- a file that is not a workbench store (no matching ``application_id``) is
  refused and never modified.
"""

import fcntl
import hashlib
import io
import json
import math
import os
import sqlite3
import time
from collections.abc import Collection, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Self

import pandas as pd

from .. import __version__
from ..errors import ArgumentError, ArgumentTypeError, OutputError

__all__ = ["APPLICATION_ID", "ResultStore", "StoreBusyError", "case_key"]

#: ``PRAGMA application_id`` of a workbench store ("WBST").
APPLICATION_ID = 0x57425354

#: Layout version of the store (``PRAGMA user_version``).
LAYOUT = 1

_SCHEMA = """
CREATE TABLE IF NOT EXISTS cases (
    key TEXT PRIMARY KEY,
    study TEXT NOT NULL,
    version TEXT NOT NULL,
    parameters TEXT NOT NULL,
    metrics TEXT,
    status TEXT NOT NULL CHECK (status IN ('done', 'failed')),
    error TEXT,
    seconds REAL NOT NULL,
    finished REAL NOT NULL
);
CREATE INDEX IF NOT EXISTS cases_by_study ON cases (study, status);
"""


class StoreBusyError(OutputError):
    """Another process is writing the store."""


def _canonical(value: object, name: str = "parameters") -> str:
    """`value` as canonical JSON (sorted keys, no spaces); finite numbers only."""
    try:
        return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)
    except ValueError:
        raise ArgumentError(f"{name} must hold finite numbers only; got {value!r:.80}") from None
    except TypeError as error:
        raise ArgumentTypeError(
            f"{name} must be JSON data (numbers, strings, lists, tables); {error}"
        ) from None


def case_key(parameters: Mapping[str, Any], version: str = __version__) -> str:
    """The key of a case: SHA-256 of its canonical parameters and the version.

    Parameters
    ----------
    parameters : dict
        JSON data (finite numbers, strings, lists, tables).
    version : str
        The workbench version; default this one.

    Returns
    -------
    str
        64 hexadecimal digits.
    """
    if not isinstance(parameters, dict):
        raise ArgumentTypeError(f"parameters must be a dict; got {type(parameters).__name__}")
    text = _canonical({"parameters": parameters, "version": version})
    return hashlib.sha256(text.encode()).hexdigest()


class ResultStore:
    """The SQLite store of a study's cases (see the module).

    Parameters
    ----------
    path : str or os.PathLike
        The database file; created if missing (its folder must exist).
    study : str
        The study's name: its rows are those with this name.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     store = ResultStore(pathlib.Path(folder, "study.sqlite"), "demo")
    ...     with store.writer():
    ...         store.record({"spin_rate": 6.28}, {"settling": 2.0}, seconds=0.1)
    ...     print(len(store.done_keys()), store.integrity())
    ...     store.close()
    True
    1 ok
    """

    def __init__(self, path: str | os.PathLike[str], study: str) -> None:
        if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)):
            raise ArgumentTypeError(f"path must be a str or os.PathLike; got {type(path).__name__}")
        if not isinstance(study, str) or not study:
            raise ArgumentTypeError(f"study must be a nonempty string; got {study!r}")
        self.path, self.study = Path(path), study
        if self.path.is_dir():
            raise OutputError(f"{self.path}: is a folder, not a results store")
        if not self.path.parent.is_dir():
            raise OutputError(f"{self.path}: its folder does not exist")
        existed = self.path.exists() and self.path.stat().st_size > 0
        if existed:
            self._check_foreign()
        try:
            self._connection = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
            if not existed:  # in the rollback journal: the header reaches the file itself
                self._connection.execute(f"PRAGMA application_id={APPLICATION_ID}")
                self._connection.execute(f"PRAGMA user_version={LAYOUT}")
                self._connection.executescript(_SCHEMA)
            self._connection.execute("PRAGMA journal_mode=WAL")
            self._connection.execute("PRAGMA synchronous=NORMAL")
        except sqlite3.Error as error:
            raise OutputError(f"{self.path}: cannot open the results store: {error}") from None
        self._lock: io.BufferedReader | None = None

    def _check_foreign(self) -> None:
        """Refuse a file that is not a workbench store, without writing to it."""
        with open(self.path, "rb") as file:
            header = file.read(100)
        if not header.startswith(b"SQLite format 3\x00"):
            raise OutputError(
                f"{self.path}: not a workbench results store (not SQLite); left as is"
            )
        application = int.from_bytes(header[68:72], "big")
        layout = int.from_bytes(header[60:64], "big")
        if application != APPLICATION_ID:
            raise OutputError(
                f"{self.path}: an SQLite database that is not a workbench results store; left as is"
            )
        if layout != LAYOUT:
            raise OutputError(
                f"{self.path}: a results store of layout {layout}; this workbench reads {LAYOUT}"
            )

    def __repr__(self) -> str:
        return f"ResultStore({str(self.path)!r}, study={self.study!r})"

    def close(self) -> None:
        """Release the writer lock (if held) and close the database."""
        self._release()
        self._connection.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @contextmanager
    def writer(self) -> Iterator[Self]:
        """Hold the store's exclusive writer lock (`StoreBusyError` if taken)."""
        handle = open(self.path, "rb")  # noqa: SIM115 - held for the lock's lifetime
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            raise StoreBusyError(
                f"{self.path}: another process is writing this results store; wait for it to "
                "finish (or stop it), then run again: the cases it recorded are kept"
            ) from None
        self._lock = handle
        try:
            yield self
        finally:
            self._release()

    def _release(self) -> None:
        if self._lock is not None:
            fcntl.flock(self._lock, fcntl.LOCK_UN)
            self._lock.close()
            self._lock = None

    def record(
        self,
        parameters: Mapping[str, Any],
        metrics: dict[str, Any] | None = None,
        *,
        error: object = None,
        seconds: float = 0.0,
        key: str | None = None,
    ) -> bool:
        """Record one case: its metrics (done) or its error text (failed).

        Returns True if the row was written, False if the key was already in
        the store (the first row is kept). Needs the writer lock.

        Parameters
        ----------
        parameters : dict
            The case's parameters (JSON data).
        metrics : dict, optional
            A done case's metrics (JSON data).
        error : str, optional
            A failed case's error (its text is recorded).
        seconds : float
            The case's own seconds.
        key : str, optional
            Default `case_key` of `parameters`.

        Returns
        -------
        bool
            Whether the row was written.
        """
        if self._lock is None:
            raise OutputError(f"{self.path}: record needs the writer lock (store.writer())")
        if (metrics is None) == (error is None):
            raise ArgumentError(
                "give exactly one of metrics (a done case) and error (a failed one)"
            )
        if not isinstance(seconds, (int, float)) or not math.isfinite(seconds) or seconds < 0:
            raise ArgumentError(f"seconds must be a finite number >= 0; got {seconds!r}")
        key = case_key(parameters) if key is None else key
        row = (
            key,
            self.study,
            __version__,
            _canonical(parameters),
            None if metrics is None else _canonical(metrics, "metrics"),
            "done" if error is None else "failed",
            None if error is None else str(error),
            float(seconds),
            time.time(),
        )
        cursor = self._connection.execute(
            "INSERT OR IGNORE INTO cases VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)", row
        )
        return cursor.rowcount == 1

    @contextmanager
    def transaction(self) -> Iterator[Self]:
        """Record several cases in one transaction: all of them or none."""
        if self._lock is None:
            raise OutputError(f"{self.path}: transaction needs the writer lock (store.writer())")
        self._connection.execute("BEGIN IMMEDIATE")
        try:
            yield self
        except BaseException:
            self._connection.execute("ROLLBACK")
            raise
        self._connection.execute("COMMIT")

    def statuses(self) -> dict[str, str]:
        """``{key: status}`` of this study's recorded cases."""
        rows = self._connection.execute(
            "SELECT key, status FROM cases WHERE study = ?", (self.study,)
        )
        return dict(rows)

    def done_keys(self) -> set[str]:
        """Keys of this study's recorded cases (done or failed)."""
        rows = self._connection.execute("SELECT key FROM cases WHERE study = ?", (self.study,))
        return {key for (key,) in rows}

    def counts(self) -> dict[str, int]:
        """``{"done": ..., "failed": ...}`` for this study."""
        rows = self._connection.execute(
            "SELECT status, COUNT(*) FROM cases WHERE study = ? GROUP BY status", (self.study,)
        )
        counts = {"done": 0, "failed": 0}
        counts.update(dict(rows))
        return counts

    def results(self, keys: Collection[str] | None = None) -> pd.DataFrame:
        """This study's cases as a `pandas.DataFrame`, one row per case (those
        of `keys` only, if given: the columns are those of these rows).

        Columns: the parameters, the metrics (``metric.<name>``), status,
        error, seconds; indexed by key.

        Parameters
        ----------
        keys : collection of str, optional
            The cases to read (a set is fastest); default all of the study's.

        Returns
        -------
        pandas.DataFrame
            In the order the cases were recorded.
        """
        rows = self._connection.execute(
            "SELECT key, parameters, metrics, status, error, seconds FROM cases "
            "WHERE study = ? ORDER BY rowid",
            (self.study,),
        ).fetchall()
        records = []
        for key, parameters, metrics, status, error, seconds in rows:
            if keys is not None and key not in keys:
                continue
            record = {"key": key, **json.loads(parameters)}
            for name, value in (json.loads(metrics) if metrics else {}).items():
                record[f"metric.{name}"] = value
            record.update(status=status, error=error, seconds=seconds)
            records.append(record)
        frame = pd.DataFrame.from_records(records)
        return frame.set_index("key") if len(frame) else frame

    def integrity(self) -> str:
        """SQLite's ``PRAGMA integrity_check``: ``"ok"`` for a sound store."""
        return self._connection.execute("PRAGMA integrity_check").fetchone()[0]

    def to_csv(self, path: str | os.PathLike[str], results: pd.DataFrame | None = None) -> Path:
        """Write this study's results (or `results`, a table of them) as CSV:
        a new file, whole or not at all (written beside it, then linked in;
        an existing file is refused).

        Parameters
        ----------
        path : str or os.PathLike
            The new file.
        results : pandas.DataFrame, optional
            Default `results` of the whole study.

        Returns
        -------
        pathlib.Path
            `path`.
        """
        return _export(path, self.results() if results is None else results, "csv")

    def to_parquet(self, path: str | os.PathLike[str], results: pd.DataFrame | None = None) -> Path:
        """As `to_csv`, in Parquet (through pyarrow); metrics of mixed kinds
        (numbers and text) are written as text.

        Parameters
        ----------
        path : str or os.PathLike
            The new file.
        results : pandas.DataFrame, optional
            Default `results` of the whole study.

        Returns
        -------
        pathlib.Path
            `path`.
        """
        return _export(path, self.results() if results is None else results, "parquet")


def _export(path: str | os.PathLike[str], table: pd.DataFrame, kind: str) -> Path:
    path = Path(path)
    if path.exists():
        raise OutputError(f"{path}: exists; the workbench does not overwrite it")
    partial = path.with_name(f".{path.name}.partial-{os.getpid()}")
    try:
        if kind == "csv":
            table.to_csv(partial)
        else:
            table = table.copy()
            for column in table.columns:
                if table[column].dtype == object:
                    kinds = {type(v) for v in table[column] if v is not None}
                    if len(kinds) > 1:
                        table[column] = table[column].map(lambda v: None if v is None else str(v))
            table.to_parquet(partial)
        os.link(partial, path)  # fails if the file appeared meanwhile: nothing overwritten
    except FileExistsError:
        raise OutputError(f"{path}: exists; the workbench does not overwrite it") from None
    except OSError as error:
        raise OutputError(f"{path}: cannot write it: {error.strerror or error}") from None
    finally:
        partial.unlink(missing_ok=True)
    return path
