"""A design study: its cases, run in one process or on Dask, into a store.

`Study.from_file` reads a study file (`workbench.studies.spec`); `Study.run`
computes the cases its store does not hold yet -- in this process
(``workers=0``), on a local `dask.distributed` cluster of this machine's
cores (the default), or on a running Dask cluster (`client`, or the
scheduler's address) -- and records each as it arrives; `Study.results`
reads the store.

The store (`ResultStore`) is written by this process only, the one that
holds its writer lock; workers compute and send their results back. A
case's key is the hash of its parameters, the base design's data and
``[compute]`` (`StudySpec.fingerprint`) and the workbench version, so a run
stopped at any point and started again computes only the missing cases, and
an edited base design or a new version computes them all again.
"""

import math
import os
import re
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Self, TypeAlias, cast

import pandas as pd

from ..display import clip, html_table, one_line
from ..errors import ArgumentError, ArgumentTypeError, OutputError
from ..progress import QUIET, ProgressLike
from .evaluate import Plan, evaluate_batch
from .spec import StudySpec, read_study
from .store import ResultStore, case_key

if TYPE_CHECKING:
    from distributed import Client, LocalCluster
    from distributed.core import PooledRPCCall, rpc

__all__ = ["Study", "StudyRun", "local_cluster"]

#: Largest batch the run makes by itself (cases per task).
MAX_BATCH = 256

#: The seconds of compute a task aims at when the run sizes the batches.
TASK_SECONDS = 1.0

#: Seconds to wait for a worker on a cluster that has none.
WORKER_WAIT = 30.0

#: Default seconds a scheduler's address has to answer as a Dask scheduler
#: (`Study.run`'s ``connect_timeout``, ``--connect-timeout``).
CONNECT_TIMEOUT = 10.0

#: Most local worker processes per core: beyond, the processes only compete
#: for the cores while their memory adds up.
WORKERS_PER_CORE = 4

#: A scheduler's address: ``tcp://HOST:PORT`` (an IPv6 host in brackets).
_ADDRESS = re.compile(r"tcp://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):([0-9]{1,5})")

#: A case: its key and its parameters.
_Case: TypeAlias = tuple[str, dict[str, Any]]

#: A computed case (`evaluate_batch`): key, parameters, metrics (None if it
#: failed), error text (None if it did not), seconds.
_Row: TypeAlias = tuple[str, Mapping[str, object], dict[str, object] | None, str | None, float]


def local_cluster(workers: int) -> "LocalCluster":
    """The local Dask cluster a study runs on: `workers` single-threaded
    worker processes, quiet, the dashboard on a free port.

    Dask gives its workers ``MALLOC_TRIM_THRESHOLD_``, which also fixes
    glibc's mmap threshold at 128 kB: every larger temporary of a case is
    then mapped and unmapped again, page faults and all, and a case of the
    shipped Monte Carlo takes several times as long as in one process
    (docs/performance.md). These workers keep glibc's own allocation.

    Parameters
    ----------
    workers : int
        Number of worker processes.

    Returns
    -------
    distributed.LocalCluster
        Started; close it when done.

    Raises
    ------
    ArgumentError
        If `workers` is not a positive integer, at most `WORKERS_PER_CORE`
        per core.
    """
    import logging

    _check_workers(workers)
    if workers == 0:
        raise ArgumentError("workers must be at least 1 for a cluster; got 0")

    import dask
    from distributed import LocalCluster

    with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
        return LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
            silence_logs=logging.ERROR,
        )


@dataclass(frozen=True)
class StudyRun:
    """What `Study.run` did.

    Attributes
    ----------
    cases : int
        The study's cases.
    done, failed : int
        Cases of the study in the store now, computed and failed.
    computed : int
        Cases computed by this run.
    store : pathlib.Path
    """

    cases: int
    done: int
    failed: int
    computed: int
    store: Path

    def to_json(self) -> dict[str, Any]:
        """The counts and the store's path, as JSON data (``--json``)."""
        return {
            "cases": self.cases,
            "done": self.done,
            "failed": self.failed,
            "computed": self.computed,
            "store": str(self.store),
        }


def _default_store(spec: StudySpec) -> Path:
    return Path(f"{spec.name}.sqlite")


class Study:
    """A study: a `StudySpec` and its results store.

    Parameters
    ----------
    spec : StudySpec
        From `read_study` (or use `Study.from_file`).
    store : str or os.PathLike, optional
        The SQLite store; default ``<name>.sqlite`` in the working folder.
    """

    def __init__(self, spec: StudySpec, store: str | os.PathLike[str] | None = None) -> None:
        if not isinstance(spec, StudySpec):
            raise ArgumentTypeError(
                f"spec must be a StudySpec (read_study); got {type(spec).__name__}"
            )
        self.spec = spec
        self.store_path = _default_store(spec) if store is None else Path(store)
        self._cases: list[_Case] | None = None
        self._head = False  # the first cases only (`head`)

    @classmethod
    def from_file(
        cls, path: str | os.PathLike[str], store: str | os.PathLike[str] | None = None
    ) -> Self:
        """Read the study file `path` (see `read_study`).

        Parameters
        ----------
        path : str or os.PathLike
            The study file.
        store : str or os.PathLike, optional
            As `Study`.

        Returns
        -------
        Study
        """
        return cls(read_study(path), store)

    @property
    def name(self) -> str:
        """The study's name."""
        return self.spec.name

    def cases(self) -> list[_Case]:
        """``[(key, parameters), ...]``: every case, in order."""
        if self._cases is None:
            relative = sorted(self.spec.relative)
            self._cases = [
                (
                    case_key({"case": case, "relative": relative, "study": self.spec.fingerprint}),
                    case,
                )
                for case in self.spec.cases()
            ]
        return self._cases

    def head(self, count: int) -> "Study":
        """The same study limited to its first `count` cases (a trial run;
        the same keys, so a full run later reuses them).

        Parameters
        ----------
        count : int
            Positive.

        Returns
        -------
        Study
        """
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise ArgumentError(f"count must be a positive integer; got {count!r}")
        trial = Study(self.spec, self.store_path)
        trial._cases = self.cases()[:count]
        trial._head = True
        return trial

    def plan(self) -> Plan:
        """What a worker needs (`Plan`)."""
        spec = self.spec
        plant_keys = ("plant.", "simulation.phase")
        return Plan(
            fingerprint=spec.fingerprint,
            design_data=spec.design_data,
            design_path=str(spec.design_path),
            compute=spec.compute,
            relative=spec.relative,
            plant_fixed=not any(
                p.key == "plant" or p.key.startswith(plant_keys) for p in spec.parameters
            ),
        )

    def store(self, *, read_only: bool = False) -> ResultStore:
        """The study's `ResultStore` (opened; close it when done).

        Parameters
        ----------
        read_only : bool
            Open an existing store to read it only (see `ResultStore`).

        Returns
        -------
        ResultStore
        """
        return ResultStore(self.store_path, self.spec.name, read_only=read_only)

    def missing(self, store: ResultStore) -> list[_Case]:
        """The cases `store` does not hold yet, in order.

        Parameters
        ----------
        store : ResultStore
            The study's store, open.

        Returns
        -------
        list of (str, dict)
            Each case's key and parameters.
        """
        recorded = store.done_keys()
        return [(key, case) for key, case in self.cases() if key not in recorded]

    def run(
        self,
        client: "Client | None" = None,
        *,
        workers: int | None = None,
        scheduler: str | None = None,
        batch: int | None = None,
        progress: ProgressLike = QUIET,
        connect_timeout: float | None = None,
    ) -> StudyRun:
        """Compute the cases the store lacks and record them.

        Parameters
        ----------
        client : distributed.Client, optional
            Run on this client's cluster.
        workers : int, optional
            Without `client` or `scheduler`: 0 runs in this process; N > 0
            starts a local cluster of N single-threaded worker processes
            (default: this machine's cores; at most `WORKERS_PER_CORE` times
            them), closed at the end.
        scheduler : str, optional
            The address of a running Dask scheduler, ``tcp://HOST:PORT``
            (``tcp://127.0.0.1:8786``); it must answer Dask's handshake
            within `connect_timeout`.
        batch : int, optional
            Cases per task; default the study file's ``batch``, else sized
            as the run goes: one case first, then about a second of compute
            per task at the cost measured so far (at most 256 cases), smaller
            towards the end so that the workers finish together.
        progress : Progress, optional
            A bar of cases (done, failed, rate, time left) on a terminal.
        connect_timeout : float, optional
            With `scheduler`: the seconds it has to answer as a Dask
            scheduler (default `CONNECT_TIMEOUT`).

        Returns
        -------
        StudyRun

        Raises
        ------
        StoreBusyError
            If another process is writing the store.
        ArgumentError
            If `workers` is beyond `WORKERS_PER_CORE` times the cores, or
            `scheduler` is not ``tcp://HOST:PORT`` (before any process starts
            or any connection is made).
        OutputError
            If a Dask cluster cannot be started or reached (`scheduler` did
            not answer as a Dask scheduler), or the store is not a sound
            workbench store.
        """
        if sum(x is not None for x in (client, workers, scheduler)) > 1:
            raise ArgumentError("give at most one of client, workers and scheduler")
        if workers is not None:
            _check_workers(workers)
        if scheduler is not None:
            _check_address(scheduler)
        if connect_timeout is not None:
            if scheduler is None:
                raise ArgumentError("connect_timeout goes with scheduler (an address to reach)")
            _check_seconds(connect_timeout, "connect_timeout")
        if batch is not None and (
            isinstance(batch, bool) or not isinstance(batch, int) or batch < 1
        ):
            raise ArgumentError(f"batch must be a positive integer; got {batch!r}")
        created = not self.store_path.exists()
        with self.store() as store, store.writer():
            try:
                computed, counts = self._run(
                    store, client, workers, scheduler, batch, progress, connect_timeout
                )
            except BaseException:
                if created and not store.statuses():
                    self._remove(store)
                raise
        return StudyRun(
            cases=len(self.cases()),
            done=counts["done"],
            failed=counts["failed"],
            computed=computed,
            store=self.store_path,
        )

    def _remove(self, store: ResultStore) -> None:
        """Remove the empty store this run created, its lock still held (the
        run failed before its first case): nothing half-written is left."""
        store.close()
        for suffix in ("", "-wal", "-shm"):
            Path(f"{self.store_path}{suffix}").unlink(missing_ok=True)

    def _run(
        self,
        store: ResultStore,
        client: "Client | None",
        workers: int | None,
        scheduler: str | None,
        batch: int | None,
        progress: ProgressLike,
        connect_timeout: float | None,
    ) -> tuple[int, dict[str, int]]:
        computed = 0
        todo = self.missing(store)
        counts = self._counts(store)
        progress("cases", total=len(self.cases()), unit="case")
        progress.advance(counts["done"] + counts["failed"])
        failed = counts["failed"]
        if failed:
            progress.note(f"{failed} failed")
        if todo:
            if client is None and scheduler is None and workers == 0:
                computed = self._record(store, self._serial(todo, batch), progress, failed)
            else:
                computed = self._run_dask(
                    store,
                    todo,
                    client,
                    workers,
                    scheduler,
                    batch,
                    progress,
                    failed,
                    connect_timeout,
                )
        counts = self._counts(store)
        progress.close()
        return computed, counts

    def summary(self) -> StudyRun:
        """The study's counts in its store as they are (a `StudyRun` that
        computed nothing)."""
        counts = {"done": 0, "failed": 0}
        if self.store_path.exists():
            with self.store(read_only=True) as store:
                counts = self._counts(store)
        return StudyRun(
            cases=len(self.cases()),
            done=counts["done"],
            failed=counts["failed"],
            computed=0,
            store=self.store_path,
        )

    def _counts(self, store: ResultStore) -> dict[str, int]:
        keys = {key for key, _ in self.cases()}
        table = store.statuses()
        counts = {"done": 0, "failed": 0}
        for key, status in table.items():
            if key in keys:
                counts[status] += 1
        return counts

    def _serial(self, todo: list[_Case], batch: int | None) -> Iterator[list[_Row]]:
        """Each batch's results, computed in this process."""
        plan, sizes = self.plan(), _Sizes(len(todo), 1, batch or self.spec.batch)
        position = 0
        while position < len(todo):
            cases = todo[position : position + sizes.next(position)]
            position += len(cases)
            results = evaluate_batch(plan, cases)
            sizes.observe(results)
            yield results

    def _record(
        self,
        store: ResultStore,
        results: Iterable[list[_Row]],
        progress: ProgressLike,
        failed: int,
    ) -> int:
        computed = 0
        for batch in results:
            with store.transaction():
                for key, parameters, metrics, error, seconds in batch:
                    store.record(parameters, metrics, error=error, seconds=seconds, key=key)
            computed += len(batch)
            failed += sum(error is not None for *_, error, _ in batch)
            progress.advance(len(batch))
            if failed:
                progress.note(f"{failed} failed")
        return computed

    def _run_dask(
        self,
        store: ResultStore,
        todo: list[_Case],
        client: "Client | None",
        workers: int | None,
        scheduler: str | None,
        batch: int | None,
        progress: ProgressLike,
        failed: int,
        connect_timeout: float | None,
    ) -> int:
        from distributed import Client

        cluster = own = None
        try:
            if client is None and scheduler is not None:
                seconds = CONNECT_TIMEOUT if connect_timeout is None else float(connect_timeout)
                _probe(scheduler, seconds)
                try:
                    client = own = Client(scheduler, timeout=f"{seconds}s")
                except (OSError, TimeoutError) as error:
                    raise OutputError(
                        f"cannot reach the Dask scheduler at {scheduler}: {error}"
                    ) from None
            elif client is None:
                cluster = local_cluster(workers or _cores())
                client = own = Client(cluster)
            if not client.scheduler_info().get("workers"):
                try:
                    client.wait_for_workers(1, timeout=WORKER_WAIT)
                except TimeoutError:
                    # connected (scheduler_info answered): the client's rpc is set
                    connected = cast("rpc | PooledRPCCall", client.scheduler)
                    raise OutputError(
                        f"the Dask scheduler at {connected.address} has no workers "
                        f"(waited {WORKER_WAIT:g} s); start some with `dask worker ADDRESS`"
                    ) from None
            count = len(client.scheduler_info().get("workers", {})) or 1
            plan = client.scatter(self.plan(), broadcast=True, hash=False)
            sizes = _Sizes(len(todo), count, batch or self.spec.batch)
            return self._record(
                store, _dispatched(client, plan, todo, sizes, count), progress, failed
            )
        finally:
            if own is not None:
                own.close()
            if cluster is not None:
                cluster.close()

    def results(self) -> pd.DataFrame:
        """The study's cases in its store: a `pandas.DataFrame` (see
        `ResultStore.results`), in the study's order, rows of other runs of
        the same name (another base design, version or ``[compute]``) left out."""
        if not self.store_path.exists():
            return pd.DataFrame()
        keys = [key for key, _ in self.cases()]
        with self.store(read_only=True) as store:
            table = store.results(keys=set(keys))
        if table.empty:
            return table
        order = [key for key in keys if key in table.index]
        parameters = [p.key for p in self.spec.parameters]
        metrics = [column for column in table.columns if column.startswith("metric.")]
        rest = [c for c in table.columns if c not in parameters and c not in metrics]
        return table.loc[order, [*parameters, *metrics, *rest]]

    def _count_text(self) -> str:
        """``"30 cases"``, or ``"the first 4 of 30 cases"`` after `head`."""
        if self._head:
            return f"the first {len(self.cases()):,} of {self.spec.count:,} cases"
        return f"{self.spec.count:,} cases"

    def __repr__(self) -> str:
        spec = self.spec
        parameters = ", ".join(clip(p.key, 24) for p in spec.parameters[:3])
        more = f" +{len(spec.parameters) - 3}" if len(spec.parameters) > 3 else ""
        return one_line(
            "Study",
            [
                f"{clip(spec.name, 40)!r}: {self._count_text()}",
                f"varies {parameters}{more}",
                "computes " + ", ".join(spec.compute),
                f"store {clip(str(self.store_path), 40)}",
            ],
        )

    def _repr_html_(self) -> str:
        spec = self.spec
        rows = [
            ("base design", clip(str(spec.design_path), 80)),
            ("cases", self._count_text()),
            *((clip(p.key, 40), clip(p.describe(), 80)) for p in spec.parameters[:12]),
            ("computes", ", ".join(spec.compute)),
            ("store", clip(str(self.store_path), 80)),
        ]
        return html_table(rows, caption=f"Study {clip(spec.name, 80)}")


def _cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except AttributeError:  # no affinity on this system
        return os.cpu_count() or 1


def _check_workers(workers: object) -> None:
    """Refuse a count of local workers that is not 0..`WORKERS_PER_CORE` x cores,
    before any process starts."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
        raise ArgumentError(f"workers must be an integer >= 0; got {workers!r:.80}")
    cores = _cores()
    if workers > WORKERS_PER_CORE * cores:
        raise ArgumentError(
            f"workers must be at most {WORKERS_PER_CORE} per core: {WORKERS_PER_CORE * cores} "
            f"on this machine's {cores} cores; got {workers:,}"
        )


def _check_address(scheduler: object) -> None:
    """Refuse a scheduler address that is not ``tcp://HOST:PORT``."""
    if not isinstance(scheduler, str):
        raise ArgumentTypeError(
            f"scheduler must be a str (tcp://HOST:PORT); got {type(scheduler).__name__}"
        )
    match = _ADDRESS.fullmatch(scheduler)
    if match is None or len(match[1]) > 253 or not 0 < int(match[2]) < 65536:
        raise ArgumentError(
            f"scheduler must be a Dask scheduler's address tcp://HOST:PORT (a port 1 to 65535); "
            f"got {clip(repr(scheduler), 80)}"
        )


def _check_seconds(value: object, name: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ArgumentTypeError(f"{name} must be a number of seconds; got {type(value).__name__}")
    if not math.isfinite(value) or value <= 0:
        raise ArgumentError(f"{name} must be a finite number of seconds > 0; got {value!r}")


def _probe(address: str, seconds: float) -> None:
    """Refuse `address` unless a Dask scheduler answers there within `seconds`.

    Dask's client waits for the scheduler's handshake with no time limit and
    believes the lengths the other end sends (a server that says nothing
    hangs it; one that sends other bytes makes it allocate what they claim
    and raise from its protocol). Here one connection does the handshake in
    a thread of its own under a deadline, Dask's logs held back, and every
    way it fails is one line; Dask's client connects only to what answered.
    """
    import asyncio
    import threading

    from distributed.comm import connect

    async def handshake() -> None:
        # connect retries the TCP connection up to `seconds`: a refused one
        # ends there (OSError), before the deadline of the whole handshake
        comm = await asyncio.wait_for(
            connect(address, timeout=seconds), timeout=1.1 * seconds + 0.5
        )
        await comm.close()

    outcome: list[BaseException] = []

    def attempt() -> None:
        try:
            asyncio.run(handshake())
        except BaseException as error:  # noqa: BLE001 - each one is a verdict
            outcome.append(error)

    with _quiet_logs():
        thread = threading.Thread(target=attempt, name="workbench-probe", daemon=True)
        thread.start()
        thread.join()
    if not outcome:
        return
    error = outcome[0]
    if isinstance(error, TimeoutError):
        raise OutputError(
            f"{address} did not answer as a Dask scheduler within {seconds:g} s "
            "(--connect-timeout, connect_timeout)"
        )
    if isinstance(error, OSError) and error.__cause__ is not None and "connect" in str(error):
        cause = error.__cause__
        reason = cause.__cause__ if cause.__cause__ is not None else cause
        raise OutputError(
            f"cannot reach the Dask scheduler at {address} within {seconds:g} s: "
            f"{clip(getattr(reason, 'strerror', None) or type(reason).__name__, 80)}"
        )
    raise OutputError(f"{address} did not answer as a Dask scheduler: what it sent is not Dask's")


@contextmanager
def _quiet_logs() -> Iterator[None]:
    """Hold back the logs of Dask, Tornado and asyncio (their tracebacks
    would reach stderr; the caller says what went wrong in one line)."""
    import gc
    import logging

    # each logger by itself: a disabled parent does not stop its children's records
    names = [
        name
        for name in logging.root.manager.loggerDict
        if name.split(".")[0] in ("distributed", "tornado", "asyncio")
    ]
    loggers = [logging.getLogger(name) for name in {*names, "distributed", "tornado", "asyncio"}]
    before = [logger.disabled for logger in loggers]
    for logger in loggers:
        logger.disabled = True
    try:
        yield
    finally:
        gc.collect()  # "exception never retrieved" is logged when a future is collected
        for logger, disabled in zip(loggers, before, strict=True):
            logger.disabled = disabled


class _Sizes:
    """Batch sizes: `fixed` if given; otherwise one case first, then as many
    cases as make about `TASK_SECONDS` of compute at the cost measured so far
    (at most `MAX_BATCH`), and never more than a share of what is left that
    gives every worker two more tasks, so that the run ends evenly."""

    def __init__(self, total: int, workers: int, fixed: int | None = None) -> None:
        self.total, self.workers, self.fixed = total, workers, fixed
        self.per_case: float | None = None

    def next(self, position: int) -> int:
        if self.fixed is not None:
            return self.fixed
        if self.per_case is None:
            return 1
        target = round(TASK_SECONDS / max(self.per_case, 1e-6))
        share = math.ceil((self.total - position) / (2 * self.workers))
        return max(1, min(MAX_BATCH, target, share))

    def observe(self, results: Sequence[_Row]) -> None:
        """Learn the cost per case from a finished batch's own seconds."""
        if not results:
            return
        seconds = sum(row[4] for row in results) / len(results)
        self.per_case = seconds if self.per_case is None else 0.7 * self.per_case + 0.3 * seconds


def _dispatched(
    client: "Client", plan: object, todo: list[_Case], sizes: _Sizes, workers: int
) -> Iterator[list[_Row]]:
    """Each finished batch's results, batches submitted as others finish
    (two per worker in flight); a batch whose workers kept dying
    (``KilledWorker``) comes back as failed cases, and the rest go on."""
    from distributed import KilledWorker, as_completed

    completed, position = as_completed(), 0
    in_flight: dict[Any, list[_Case]] = {}

    def submit() -> None:
        nonlocal position
        cases = todo[position : position + sizes.next(position)]
        position += len(cases)
        future = client.submit(evaluate_batch, plan, cases, pure=False)
        in_flight[future] = cases
        completed.add(future)

    while position < len(todo) and len(in_flight) < 2 * workers:
        submit()
    for future in completed:
        cases = in_flight.pop(future)
        try:
            results = future.result()
        except KilledWorker as error:
            results = [
                (key, parameters, None, f"KilledWorker: the workers running it died ({error})", 0.0)
                for key, parameters in cases
            ]
        else:
            sizes.observe(results)
        if position < len(todo):
            submit()
        yield results
