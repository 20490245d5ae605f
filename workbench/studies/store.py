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
- a file that is not a workbench store (not a regular file, empty, not
  SQLite, or no matching ``application_id``) is refused and never modified;
  a new store is built beside its path and linked in whole, so an empty file
  is never one the workbench left;
- a damaged store (SQLite reports it malformed, or a row is not the JSON the
  workbench wrote) is refused in one line naming the file and what to do,
  and never written: a writer runs ``PRAGMA quick_check`` before its first
  write;
- reading needs no write: a store opened with ``read_only=True`` is read
  through SQLite's ``mode=ro`` (while a writer runs) or, when no writer holds
  the lock and no write-ahead log is left, as ``immutable`` under a shared
  lock, so that nothing is created beside it (a read-only folder or mount
  is enough).
"""

import fcntl
import hashlib
import io
import json
import math
import os
import sqlite3
import stat
import time
from collections.abc import Collection, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Self

import pandas as pd

from .. import __version__
from ..checks import check_flag
from ..display import clip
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
    read_only : bool
        Read an existing store without writing to it or beside it (a
        read-only folder or mount is enough); no `writer`.

    Raises
    ------
    OutputError
        If the path is a folder, not a regular file, empty, not a workbench
        store, or damaged (with what to do); or, read-only, missing.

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

    def __init__(
        self, path: str | os.PathLike[str], study: str, *, read_only: bool = False
    ) -> None:
        if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)):
            raise ArgumentTypeError(f"path must be a str or os.PathLike; got {type(path).__name__}")
        if not isinstance(study, str) or not study:
            raise ArgumentTypeError(f"study must be a nonempty string; got {study!r}")
        read_only = check_flag(read_only, "read_only")
        self.path, self.study, self.read_only = Path(path), study, read_only
        self._lock: io.BufferedReader | None = None
        self._shared: io.BufferedReader | None = None
        if self.path.is_dir():
            raise OutputError(f"{self.path}: is a folder, not a results store")
        if not self.path.parent.is_dir():
            raise OutputError(f"{self.path}: its folder does not exist")
        if os.path.lexists(self.path):
            self._check_foreign()
        elif read_only:
            raise OutputError(f"{self.path}: no such results store")
        else:
            self._create()
        if read_only:
            self._connection = self._open_read_only()
            return
        with self._sql("open"):
            self._connection = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
        try:
            with self._sql("open"):
                self._connection.execute("PRAGMA journal_mode=WAL")
                self._connection.execute("PRAGMA synchronous=NORMAL")
        except BaseException:
            self._connection.close()  # the last connection removes the -wal and -shm files
            raise

    def _create(self) -> None:
        """A new empty store at `path`, built beside it and linked in whole
        (a store stopped while being made leaves no file behind)."""
        partial = self.path.with_name(f".{self.path.name}.partial-{os.getpid()}")
        try:
            with self._sql("create"):
                connection = sqlite3.connect(partial, isolation_level=None)
                try:
                    connection.execute(f"PRAGMA application_id={APPLICATION_ID}")
                    connection.execute(f"PRAGMA user_version={LAYOUT}")
                    connection.executescript(_SCHEMA)
                    connection.execute("PRAGMA journal_mode=WAL")
                finally:
                    connection.close()
            os.link(partial, self.path)
        except FileExistsError:  # made meanwhile by another run: check it as any file
            self._check_foreign()
        except OSError as error:
            raise OutputError(
                f"{self.path}: cannot create the results store: {error.strerror or error}"
            ) from None
        finally:
            for suffix in ("", "-wal", "-shm", "-journal"):
                Path(f"{partial}{suffix}").unlink(missing_ok=True)

    def _open_read_only(self) -> sqlite3.Connection:
        """A connection that cannot write the store nor create files beside it.

        SQLite's ``mode=ro`` still creates the ``-wal`` and ``-shm`` files of a
        WAL store; they are needed only while a writer runs. Without one (the
        shared lock taken) and with no log left by a killed one, the database
        file is the whole store and, under the lock, stays so: read it as
        ``immutable``, which touches nothing."""
        try:
            handle = open(self.path, "rb")  # noqa: SIM115 - held for the lock's lifetime
        except OSError as error:
            raise OutputError(
                f"{self.path}: cannot read the results store: {error.strerror or error}"
            ) from None
        try:
            fcntl.flock(handle, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:  # a writer runs: read what it has committed
            handle.close()
            mode = "mode=ro"
        else:
            if os.path.lexists(f"{self.path}-wal"):
                mode = "mode=ro"
                handle.close()
            else:
                mode = "immutable=1"
                self._shared = handle
        uri = f"{self.path.resolve().as_uri()}?{mode}"
        try:
            with self._sql("read"):
                connection = sqlite3.connect(uri, uri=True, timeout=30.0, isolation_level=None)
                connection.execute("PRAGMA query_only=1")
                connection.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()
        except BaseException:
            self._release()
            raise
        return connection

    @contextmanager
    def _sql(self, action: str) -> Iterator[None]:
        """Turn SQLite's errors into one line naming the store (a damaged
        one: what to do)."""
        try:
            yield
        except sqlite3.Error as error:
            code = getattr(error, "sqlite_errorcode", 0) & 0xFF
            if code in (sqlite3.SQLITE_CORRUPT, sqlite3.SQLITE_NOTADB):
                raise self._damaged(str(error)) from None
            raise OutputError(f"{self.path}: cannot {action} the results store: {error}") from None

    def _damaged(self, what: str) -> OutputError:
        name = clip(self.path, 80)
        return OutputError(
            f"{name}: the results store is damaged ({clip(what, 80)}); left as is: "
            f"give a new store (--store), or recover its rows with `sqlite3 {name} .recover`"
        )

    def _check_foreign(self) -> None:
        """Refuse a file that is not a workbench store, without writing to it."""
        try:
            status = os.stat(self.path)
        except OSError as error:
            raise OutputError(
                f"{self.path}: cannot read the results store: {error.strerror or error}"
            ) from None
        if not stat.S_ISREG(status.st_mode):
            raise OutputError(
                f"{self.path}: not a regular file, not a workbench results store; left as is"
            )
        if status.st_size == 0:
            raise OutputError(
                f"{self.path}: an empty file, not a workbench results store; left as is "
                "(remove it, or give another store)"
            )
        try:
            with open(self.path, "rb") as file:
                header = file.read(100)
        except OSError as error:
            raise OutputError(
                f"{self.path}: cannot read the results store: {error.strerror or error}"
            ) from None
        if not header.startswith(b"SQLite format 3\x00"):
            raise OutputError(
                f"{self.path}: not a workbench results store (not SQLite); left as is"
            )
        if len(header) < 100:
            raise self._damaged(f"{len(header)} bytes, shorter than an SQLite header")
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
        """Release the store's lock (if held) and close the database."""
        self._release()
        self._connection.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @contextmanager
    def writer(self) -> Iterator[Self]:
        """Hold the store's exclusive writer lock (`StoreBusyError` if taken),
        once SQLite's ``quick_check`` finds the store sound (a damaged store
        is refused before anything is written to it)."""
        if self.read_only:
            raise OutputError(f"{self.path}: opened read-only (read_only=True); no writer")
        handle = open(self.path, "rb")  # noqa: SIM115 - held for the lock's lifetime
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            raise StoreBusyError(
                f"{self.path}: another process is writing this results store (or reading it); "
                "wait for it to finish (or stop it), then run again: the cases it recorded are kept"
            ) from None
        self._lock = handle
        try:
            with self._sql("check"):
                verdict = self._connection.execute("PRAGMA quick_check(1)").fetchone()[0]
            if verdict != "ok":
                raise self._damaged(
                    "quick_check: " + verdict.replace("*** in database main ***", "").strip()
                )
            yield self
        finally:
            self._release()

    def _release(self) -> None:
        for handle in (self._lock, self._shared):
            if handle is not None:
                fcntl.flock(handle, fcntl.LOCK_UN)
                handle.close()
        self._lock = self._shared = None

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
        with self._sql("write"):
            cursor = self._connection.execute(
                "INSERT OR IGNORE INTO cases VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)", row
            )
        return cursor.rowcount == 1

    @contextmanager
    def transaction(self) -> Iterator[Self]:
        """Record several cases in one transaction: all of them or none."""
        if self._lock is None:
            raise OutputError(f"{self.path}: transaction needs the writer lock (store.writer())")
        with self._sql("write"):
            self._connection.execute("BEGIN IMMEDIATE")
        try:
            yield self
        except BaseException:
            if self._connection.in_transaction:
                with self._sql("write"):
                    self._connection.execute("ROLLBACK")
            raise
        with self._sql("write"):
            self._connection.execute("COMMIT")

    def statuses(self) -> dict[str, str]:
        """``{key: status}`` of this study's recorded cases."""
        with self._sql("read"):
            return dict(
                self._connection.execute(
                    "SELECT key, status FROM cases WHERE study = ?", (self.study,)
                )
            )

    def done_keys(self) -> set[str]:
        """Keys of this study's recorded cases (done or failed)."""
        with self._sql("read"):
            rows = self._connection.execute("SELECT key FROM cases WHERE study = ?", (self.study,))
            return {key for (key,) in rows}

    def counts(self) -> dict[str, int]:
        """``{"done": ..., "failed": ...}`` for this study."""
        counts = {"done": 0, "failed": 0}
        with self._sql("read"):
            rows = self._connection.execute(
                "SELECT status, COUNT(*) FROM cases WHERE study = ? GROUP BY status", (self.study,)
            )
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
        with self._sql("read"):
            rows = self._connection.execute(
                "SELECT key, parameters, metrics, status, error, seconds FROM cases "
                "WHERE study = ? ORDER BY rowid",
                (self.study,),
            ).fetchall()
        records = []
        for key, parameters, metrics, status, error, seconds in rows:
            if keys is not None and key not in keys:
                continue
            record = {"key": key, **self._table(key, "parameters", parameters)}
            for name, value in self._table(key, "metrics", metrics).items():
                record[f"metric.{name}"] = value
            record.update(status=status, error=error, seconds=seconds)
            records.append(record)
        frame = pd.DataFrame.from_records(records)
        return frame.set_index("key") if len(frame) else frame

    def _table(self, key: object, column: str, text: object) -> dict[str, Any]:
        """A row's `column` (JSON of a table; null for no metrics) as a dict,
        or the store is damaged."""
        if text is None and column == "metrics":
            return {}
        try:
            value = json.loads(text) if isinstance(text, str) else None
        except ValueError:
            value = None
        if not isinstance(value, dict):
            raise self._damaged(f"the {column} of case {clip(key, 16)} are not a JSON table")
        return value

    def integrity(self) -> str:
        """SQLite's ``PRAGMA integrity_check``: ``"ok"`` for a sound store."""
        with self._sql("check"):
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
