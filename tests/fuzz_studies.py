"""Hostile inputs for `workbench study`: results stores, scheduler addresses, worker counts.

`cases()` lists them (issue 29, points 3, 4 and 5's workers): damaged, truncated, empty and
foreign stores, a folder, a FIFO or a dangling link given as ``--store``; scheduler addresses
where something other than Dask answers (garbage bytes, lengths that claim exabytes, a server
that says nothing, an HTTP server, a closed port) or that are not ``tcp://HOST:PORT``; worker
counts beyond what the cores can run. Each must end as one line on stderr (``workbench: error:
...``) naming the file or option, exit status 2, no traceback, within the CPU and memory bounds
of `fuzzing.run_bounded`, and with the folder as it was: every file's bytes and the listing.

Every case builds what it needs in its folder (a small study of ``designs/rotor.toml``, a store
of a few hundred rows) and starts its fake servers itself, in threads of this process, on
127.0.0.1 at a port the system chooses. ``python tests/fuzz_studies.py [PYTHONPATH]`` runs every
case as a subprocess (of the workbench on ``PYTHONPATH``, default this checkout) and prints the
table of docs/reliability.md's before/after notes.
"""

import contextlib
import hashlib
import http.server
import os
import socket
import sqlite3
import stat
import sys
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ROTOR = ROOT / "designs" / "rotor.toml"

#: A study of two cheap cases (the rotor's modes at two gyroscopic scales).
STUDY = f"""
name = "fz"
design = "{ROTOR}"

[parameters."plant.g"]
distribution = "list"
values = [0.5, 1.0]
relative = true

[compute]
modes = true
"""

#: The store's file name in a case's folder (the key the line must name).
STORE = "s.sqlite"

#: The connect timeout the scheduler cases give (seconds): what a silent server gets.
TIMEOUT = "2"


def study_file(folder: Path) -> Path:
    """The two-case study in `folder`."""
    path = folder / "study.toml"
    path.write_text(STUDY)
    return path


def build_store(path: Path, rows: int = 400) -> Path:
    """A sound workbench store of `rows` cases of the study (several b-tree pages)."""
    from workbench.studies.store import ResultStore

    with ResultStore(path, "fz") as store, store.writer(), store.transaction():
        for i in range(rows):
            store.record({"i": i, "pad": "x" * 100}, {"m": float(i)}, seconds=0.1)
    return path


def _flip(path: Path, offset: int, count: int = 64) -> None:
    data = bytearray(path.read_bytes())
    data[offset : offset + count] = bytes(b ^ 0xFF for b in data[offset : offset + count])
    path.write_bytes(bytes(data))


def _page(path: Path) -> int:
    with contextlib.closing(sqlite3.connect(path)) as connection:
        return connection.execute("PRAGMA page_size").fetchone()[0]


def snapshot(folder: Path) -> dict[str, str]:
    """Every entry under `folder`: a regular file's SHA-256, else its kind (a FIFO is never
    opened)."""
    found = {}
    for path in sorted(folder.rglob("*")):
        mode = path.lstat().st_mode
        if stat.S_ISREG(mode):
            found[str(path.relative_to(folder))] = hashlib.sha256(path.read_bytes()).hexdigest()
        else:
            found[str(path.relative_to(folder))] = stat.filemode(mode)
    return found


# --- fake servers ---------------------------------------------------------------------------


@contextlib.contextmanager
def fake_server(kind: str) -> Iterator[int]:
    """A server on 127.0.0.1 that is not a Dask scheduler; yields its port.

    ``garbage``: sends 0xff bytes (a frame length of 2^64 - 1) and waits; ``huge``: a length of
    2^40 bytes, then a little data, and waits; ``garbage_close``: a few bytes, then closes;
    ``silent``: accepts and says nothing until the client goes; ``http``: an HTTP server.
    """
    if kind == "http":
        server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _QuietHandler)
        server.daemon_threads = True
        thread = threading.Thread(target=server.serve_forever, daemon=True)
        thread.start()
        try:
            yield server.server_address[1]
        finally:
            server.shutdown()
            server.server_close()
        return
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(16)
    stop = threading.Event()

    def handle(connection: socket.socket) -> None:
        with connection:
            try:
                if kind == "garbage":
                    connection.sendall(b"\xff" * 64)
                elif kind == "huge":
                    connection.sendall((2**40).to_bytes(8, "little") + b"x" * 100)
                elif kind == "garbage_close":
                    connection.sendall(b"\x00\x01\x02garbage" * 10)
                    return
                while connection.recv(65536):  # until the client closes
                    pass
            except OSError:
                pass

    def serve() -> None:
        while not stop.is_set():
            try:
                connection, _ = listener.accept()
            except OSError:
                return
            threading.Thread(target=handle, args=(connection,), daemon=True).start()

    threading.Thread(target=serve, daemon=True).start()
    try:
        yield listener.getsockname()[1]
    finally:
        stop.set()
        with contextlib.suppress(OSError):
            listener.shutdown(socket.SHUT_RDWR)
        listener.close()


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:  # noqa: A002 - the base's name
        pass


def closed_port() -> int:
    """A port nothing listens on (bound, then released)."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


# --- the cases ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """One hostile `workbench study` command and what must come of it.

    Attributes
    ----------
    name : str
    surface : str
        ``"store"``, ``"scheduler"`` or ``"workers"``.
    key : str
        A regex the one line must match.
    setup : callable
        ``setup(folder, stack) -> argv``: builds the case's files in `folder`, enters its
        servers into `stack` (a `contextlib.ExitStack`), returns the arguments after
        ``workbench``.
    bounded : bool
        Run it as a subprocess under `fuzzing.run_bounded` (memory or a hang at stake);
        otherwise in this process (`workbench.cli.main`).
    """

    name: str
    surface: str
    key: str
    setup: Callable[[Path, contextlib.ExitStack], list[str]]
    bounded: bool = False


def _run(store_setup: Callable[[Path], object]) -> Callable[[Path, contextlib.ExitStack], list]:
    def setup(folder: Path, stack: contextlib.ExitStack) -> list[str]:
        store_setup(folder / STORE)
        return ["study", str(study_file(folder)), "--workers", "0", "--store", STORE]

    return setup


def _export(store_setup: Callable[[Path], object]) -> Callable[[Path, contextlib.ExitStack], list]:
    def setup(folder: Path, stack: contextlib.ExitStack) -> list[str]:
        store_setup(folder / STORE)
        out = folder / "out"
        out.mkdir()
        return [
            "study",
            str(study_file(folder)),
            "--from-store",
            "--csv",
            str(out / "results.csv"),
            "--store",
            STORE,
        ]

    return setup


def _flipped_page(path: Path) -> None:
    build_store(path)
    _flip(path, _page(path))  # the first b-tree page after the schema's: its header


def _flipped_middle(path: Path) -> None:
    build_store(path)
    _flip(path, path.stat().st_size // 2)


def _flipped_schema(path: Path) -> None:
    build_store(path)
    _flip(path, _page(path) - 96, 90)  # the schema's text, at the end of page 1


def _truncated(size: Callable[[int], int]) -> Callable[[Path], None]:
    def make(path: Path) -> None:
        build_store(path)
        data = path.read_bytes()
        path.write_bytes(data[: size(len(data))])

    return make


def _not_json(path: Path) -> None:
    """The study's own store, one of its rows' metrics cut short (sound to SQLite)."""
    import workbench as wb

    wb.Study.from_file(study_file(path.parent), store=path).run(workers=0)
    with contextlib.closing(sqlite3.connect(path)) as connection:
        connection.execute("UPDATE cases SET metrics = substr(metrics, 1, 9) WHERE rowid = 2")
        connection.commit()


def _foreign(path: Path) -> None:
    with contextlib.closing(sqlite3.connect(path)) as connection:
        connection.execute("CREATE TABLE mine (x)")
        connection.execute("INSERT INTO mine VALUES (1)")
        connection.commit()


def _layout_2(path: Path) -> None:
    build_store(path, rows=3)
    with contextlib.closing(sqlite3.connect(path)) as connection:
        connection.execute("PRAGMA user_version = 2")
    # the connection above was in WAL: its header change is checkpointed on close


def _fifo(path: Path) -> None:
    os.mkfifo(path)


def _dangling(path: Path) -> None:
    path.symlink_to(path.with_name("nowhere.sqlite"))


DAMAGED = rf"{STORE}: the results store is damaged \(.*\); left as is: .*sqlite3 {STORE} \.recover"
FOREIGN = rf"{STORE}: .*not a workbench results store.*; left as is"


def _store_cases() -> list[Case]:
    makers = [
        ("flipped bytes in a b-tree page", _flipped_page, DAMAGED),
        ("flipped bytes in the middle", _flipped_middle, DAMAGED),
        ("flipped bytes in the schema", _flipped_schema, DAMAGED),
        ("truncated to half", _truncated(lambda n: n // 2), DAMAGED),
        ("truncated off a page boundary", _truncated(lambda n: n // 2 + 777), DAMAGED),
        ("truncated to its header", _truncated(lambda n: 100), DAMAGED),
        ("truncated inside its header", _truncated(lambda n: 50), DAMAGED),
        ("a foreign SQLite database", _foreign, FOREIGN),
        ("a text file", lambda p: p.write_text("my notes\n"), FOREIGN),
        ("a 0-byte file", lambda p: p.write_bytes(b""), rf"{STORE}: an empty file, not a"),
        ("a folder", lambda p: p.mkdir(), rf"{STORE}: is a folder"),
        ("a dangling link", _dangling, rf"{STORE}: (cannot read the|no such) results store"),
        ("a store of another layout", _layout_2, rf"{STORE}: a results store of layout 2"),
    ]
    found = []
    for name, make, key in makers:
        found.append(Case(f"run: {name}", "store", key, _run(make)))
        found.append(Case(f"export: {name}", "store", key, _export(make)))
    # a run reads the keys only: the rows' text is read by an export
    found.append(Case("export: a row's metrics not JSON", "store", DAMAGED, _export(_not_json)))
    # were the store opened for reading, the command would block: under the hang guard
    found.append(Case("run: a FIFO", "store", rf"{STORE}: not a regular file", _run(_fifo), True))
    return found


def _scheduler(kind: str | None, address: str | None = None) -> Callable:
    def setup(folder: Path, stack: contextlib.ExitStack) -> list[str]:
        if address is not None:
            target = address
        elif kind is None:
            target = f"tcp://127.0.0.1:{closed_port()}"
        else:
            target = f"tcp://127.0.0.1:{stack.enter_context(fake_server(kind))}"
        return [
            "study",
            str(study_file(folder)),
            "--scheduler",
            target,
            "--connect-timeout",
            TIMEOUT,
            "--store",
            STORE,
        ]

    return setup


def _scheduler_cases() -> list[Case]:
    answer = r"tcp://127\.0\.0\.1:\d+ did not answer as a Dask scheduler"
    found = [
        Case("garbage bytes (a length of 2^64)", "scheduler", answer, _scheduler("garbage"), True),
        Case("a length of 2^40 bytes", "scheduler", answer, _scheduler("huge"), True),
        Case("garbage, then closed", "scheduler", answer, _scheduler("garbage_close"), True),
        Case(
            "a silent server",
            "scheduler",
            answer + rf" within {TIMEOUT} s",
            _scheduler("silent"),
            True,
        ),
        Case("an HTTP server", "scheduler", answer, _scheduler("http"), True),
        Case(
            "a closed port",
            "scheduler",
            r"cannot reach the Dask scheduler at tcp://127\.0\.0\.1:\d+ within 2 s",
            _scheduler(None),
            True,
        ),
    ]
    for address in [
        "127.0.0.1:8786",
        "http://127.0.0.1:8786",
        "tcp://127.0.0.1",
        "tcp://127.0.0.1:99999",
        "tcp://127.0.0.1:0",
        "tcp://:8786",
        "tcp://127.0.0.1:87a6",
        "inproc://127.0.0.1/1/1",
        "tcp://127.0.0.1:8786/path",
        "tcp://" + "h" * 5000 + ":8786",
        "",
    ]:
        found.append(
            Case(
                f"address {address[:30]!r}",
                "scheduler",
                r"scheduler must be a Dask scheduler's address tcp://HOST:PORT",
                _scheduler("address", address),
            )
        )
    return found


def cores() -> int:
    """The cores the workbench counts for the workers' bound."""
    return len(os.sched_getaffinity(0))


def _workers(count: int) -> Callable:
    def setup(folder: Path, stack: contextlib.ExitStack) -> list[str]:
        return ["study", str(study_file(folder)), "--workers", str(count), "--store", STORE]

    return setup


def _workers_cases() -> list[Case]:
    bound = rf"workers must be at most 4 per core: {4 * cores()} on this machine's {cores()} cores"
    return [
        Case("--workers 1000", "workers", bound + "; got 1,000", _workers(1000)),
        Case(f"--workers {4 * cores() + 1}", "workers", bound, _workers(4 * cores() + 1)),
        Case("--workers 10**12", "workers", bound, _workers(10**12)),
    ]


def cases() -> list[Case]:
    """Every case: the store's, the scheduler's, the workers'."""
    return [*_store_cases(), *_scheduler_cases(), *_workers_cases()]


# --- running them ---------------------------------------------------------------------------


def run_in_process(argv: list[str], folder: Path):
    """``workbench.cli.main(argv)`` in `folder`: a `fuzzing.Bounded` (no cost measured)."""
    import io

    import fuzzing

    from workbench.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), contextlib.chdir(folder):
        try:
            status = main(argv)
        except SystemExit as exit_:
            status = exit_.code
        except Exception:  # noqa: BLE001 - a traceback is a verdict here
            import traceback

            traceback.print_exc()
            status = 1
    return fuzzing.Bounded(status, out.getvalue(), err.getvalue(), 0.0, 0)


def main() -> None:
    """Run every case as a subprocess and print the table (exit, line, CPU s, MB, whether the
    folder is as it was)."""
    import tempfile

    sys.path.insert(0, str(Path(__file__).parent))
    import fuzzing

    path = sys.argv[1] if len(sys.argv) > 1 else str(ROOT)
    env = {**os.environ, "PYTHONPATH": path}
    base = "--base" in sys.argv
    print("| surface | case | exit | stderr (first / last line) | CPU s | MB | folder |")
    print("|---|---|---:|---|---:|---:|---|")
    for case in cases():
        if case.surface == "workers" and base:
            continue  # the old workbench would start them
        with tempfile.TemporaryDirectory() as name, contextlib.ExitStack() as stack:
            folder = Path(name)
            argv = case.setup(folder, stack)
            if base and "--connect-timeout" in argv:
                at = argv.index("--connect-timeout")
                argv = argv[:at] + argv[at + 2 :]
            before = snapshot(folder)
            outcome = fuzzing.run_bounded(argv, folder, env=env)
            same = "same" if snapshot(folder) == before else "changed"
        lines = outcome.lines or [""]
        text = lines[0][:70] if len(lines) == 1 else f"{lines[0][:40]} / {lines[-1][:60]}"
        text = text.replace("|", "\\|")
        status = "hang" if outcome.status is None else outcome.status
        print(
            f"| {case.surface} | {case.name} | {status} | {text} | "
            f"{outcome.cpu_seconds:.1f} | {outcome.max_rss / 2**20:.0f} | {same} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
