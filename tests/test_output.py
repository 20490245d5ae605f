"""Output folders: no user file is ever lost, and `--out` is always whole.

No test sleeps or times anything: processes are synchronised through the
marker lines they print.
"""

import ctypes
import errno
import hashlib
import json
import os
import random
import signal
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from workbench.errors import OutputError, WorkbenchError
from workbench.io import output as _output
from workbench.io.output import MANIFEST, foreign_files, publish_folder, write_files

PACKAGE = Path(_output.__file__).resolve().parents[1]  # the workbench package folder

REPORT = {
    "report.md": b"# report\n",
    "report.html": b"<html></html>\n",
    "figures/response.png": b"\x89PNG fake\n",
    "data/response.csv": b"t,y\n0,1\n",
}


# ----------------------------------------------------------------- helpers


def writer(files):
    """A `write` function that writes `files` ({relative path: bytes})."""

    def write(folder):
        for name, data in files.items():
            target = folder / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)

    return write


def snapshot(root):
    """Everything under `root`: file bytes, link targets, folders."""
    state = {}
    for path in sorted(Path(root).rglob("*")):
        rel = path.relative_to(root).as_posix()
        if path.is_symlink():
            state[rel] = ("link", os.readlink(path))
        elif path.is_dir():
            state[rel] = ("dir",)
        else:
            state[rel] = ("file", path.read_bytes())
    return state


def siblings(out):
    out = Path(out)
    return sorted(p.name for p in out.parent.iterdir() if p.name.startswith(f".{out.name}."))


def manifest_of(folder):
    return json.loads((Path(folder) / MANIFEST).read_bytes())


def files_under(folder):
    folder = Path(folder)
    return {
        p.relative_to(folder).as_posix()
        for p in folder.rglob("*")
        if p.is_file() and p.name != MANIFEST
    }


def assert_whole(folder):
    """`folder` holds exactly the files of its manifest, each with its hash."""
    manifest = manifest_of(folder)
    assert manifest["written_by"] == "workbench"
    assert files_under(folder) == set(manifest["files"])
    for name, entry in manifest["files"].items():
        data = (Path(folder) / name).read_bytes()
        assert (len(data), hashlib.sha256(data).hexdigest()) == (entry["size"], entry["sha256"])
    return manifest


def dead_pid():
    process = subprocess.Popen([sys.executable, "-c", "pass"])
    process.wait()
    return process.pid


@pytest.fixture
def report(tmp_path):
    out = tmp_path / "r"
    publish_folder(out, writer(REPORT), version="1")
    return out


# ------------------------------------------------------------ the manifest


def test_publish_writes_a_manifest_and_the_umask_mode(tmp_path):
    umask = os.umask(0o027)
    try:
        out = publish_folder(tmp_path / "r", writer(REPORT), version="9.9")
    finally:
        os.umask(umask)
    manifest = assert_whole(out)
    assert manifest["version"] == "9.9" and set(manifest["files"]) == set(REPORT)
    assert stat.S_IMODE(os.stat(out).st_mode) == 0o750
    assert foreign_files(out) == []
    assert siblings(out) == []


def test_output_error_is_a_workbench_error_and_an_os_error(tmp_path):
    with pytest.raises(OutputError) as caught:
        publish_folder(tmp_path / "missing" / "r", writer(REPORT))
    assert isinstance(caught.value, WorkbenchError) and isinstance(caught.value, OSError)
    message = str(caught.value)
    assert message.startswith(f"--out {tmp_path / 'missing' / 'r'}: ") and "\n" not in message


def test_corrupt_manifest_trusts_nothing(report):
    for content in (
        b"not json",
        b"[1, 2]",
        b'{"written_by": "someone", "files": {}}',
        b"\xff\xfe",
        b'{"written_by": "workbench", "files": []}',
    ):
        (report / MANIFEST).write_bytes(content)
        assert set(foreign_files(report)) == set(REPORT) | {MANIFEST}
    # a manifest of the workbench's with a bad entry: that entry is not trusted
    (report / MANIFEST).write_bytes(
        b'{"written_by": "workbench", "files": {"report.md": {"size": "x", "sha256": "0"}}}'
    )
    assert set(foreign_files(report)) == set(REPORT)


def test_empty_folders_of_the_user_are_foreign(report):
    (report / "figures" / "response.png").unlink()
    (report / "scratch" / "deeper").mkdir(parents=True)
    assert foreign_files(report) == ["scratch/deeper/"]


# ----------------------------------------------------- user files survive


def test_user_files_survive(report, tmp_path):
    (report / "my_notes.txt").write_bytes(b"mine\n")
    (report / "figures" / "annotated.png").write_bytes(b"annotated\n")
    before = snapshot(tmp_path)
    with pytest.raises(OutputError, match=r"holds 2 files the workbench did not write") as caught:
        publish_folder(report, writer({"report.md": b"new\n"}))
    message = str(caught.value)
    assert "my_notes.txt" in message and "figures/annotated.png" in message
    assert "--force" in message and "\n" not in message
    assert snapshot(tmp_path) == before
    assert siblings(report) == []


def test_many_foreign_files_are_counted(report):
    for index in range(5):
        (report / f"mine_{index}.txt").write_bytes(b"x")
    shown = r"\(mine_0.txt, mine_1.txt, mine_2.txt, \.\.\.\)"
    with pytest.raises(OutputError, match=rf"holds 5 files .*{shown}"):
        publish_folder(report, writer(REPORT))


def test_an_edited_listed_file_is_the_users(report, tmp_path):
    (report / "report.md").write_bytes(b"# report\nmy remarks\n")
    before = snapshot(tmp_path)
    with pytest.raises(OutputError, match=r"holds 1 file .*\(report.md\); move it away"):
        publish_folder(report, writer(REPORT))
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("extra", [{"holiday.jpg": b"jpeg"}, {}])
def test_the_legacy_marker_is_not_trusted(tmp_path, extra):
    out = tmp_path / "r"
    out.mkdir()
    for name, data in {".workbench-report": b"written by workbench report\n", **extra}.items():
        (out / name).write_bytes(data)
    before = snapshot(tmp_path)
    with pytest.raises(OutputError, match=r"did not write \(.*\.workbench-report"):
        publish_folder(out, writer(REPORT))
    assert snapshot(tmp_path) == before


def test_a_manifest_only_folder_is_replaced(report):
    (report / "figures" / "response.png").unlink()  # an empty folder left: still fine
    publish_folder(report, writer({"report.md": b"v2\n", "data/other.csv": b"a\n"}), version="2")
    manifest = assert_whole(report)
    assert set(manifest["files"]) == {"report.md", "data/other.csv"}
    assert manifest["version"] == "2"
    assert (report / "report.md").read_bytes() == b"v2\n"
    assert not (report / "report.html").exists() and not (report / "figures").exists()
    assert siblings(report) == []


def test_force_carries_the_users_files_over(report):
    notes = report / "my_notes.txt"
    notes.write_bytes(b"mine\n")
    (report / "figures" / "annotated.png").write_bytes(b"annotated\n")
    (report / "report.html").write_bytes(b"<html>edited</html>\n")  # not written anew
    (report / "figures" / "response.png").write_bytes(b"edited png\n")  # written anew
    (report / "link").symlink_to("my_notes.txt")
    (report / "scratch").mkdir()
    inode = notes.stat().st_ino
    new = {"report.md": b"v2\n", "figures/response.png": b"v2 png\n"}
    publish_folder(report, writer(new), force=True, version="2")
    assert notes.read_bytes() == b"mine\n" and notes.stat().st_ino == inode
    assert (report / "figures" / "annotated.png").read_bytes() == b"annotated\n"
    assert (report / "report.html").read_bytes() == b"<html>edited</html>\n"
    assert (report / "figures" / "response.png").read_bytes() == b"v2 png\n"
    # the user's edit of a file written anew is kept beside it
    assert (report / "figures" / "response.png.yours").read_bytes() == b"edited png\n"
    assert (report / "link").is_symlink() and os.readlink(report / "link") == "my_notes.txt"
    assert (report / "scratch").is_dir()
    assert set(manifest_of(report)["files"]) == set(new)
    assert foreign_files(report) == [
        "figures/annotated.png",
        "figures/response.png.yours",
        "link",
        "my_notes.txt",
        "report.html",
        "scratch/",
    ]
    assert not (report / "data").exists()  # the workbench's old-only files are gone
    assert siblings(report) == []


def test_a_private_folder_stays_private(report):
    os.chmod(report, 0o700)
    publish_folder(report, writer({"report.md": b"v2\n"}))
    assert report.stat().st_mode & 0o777 == 0o700


def test_force_copies_where_hard_links_fail(report, monkeypatch):
    (report / "my_notes.txt").write_bytes(b"mine\n")

    def no_link(*args, **kwargs):
        raise OSError(errno.EPERM, "no hard links here")

    monkeypatch.setattr(os, "link", no_link)
    publish_folder(report, writer(REPORT), force=True)
    assert (report / "my_notes.txt").read_bytes() == b"mine\n"


def test_a_user_file_in_the_way_of_a_new_folder_is_refused_even_with_force(report, tmp_path):
    (report / "notes").write_bytes(b"mine\n")
    before = snapshot(tmp_path)
    with pytest.raises(OutputError, match=r"notes is in the way"):
        publish_folder(report, writer({"notes/report.md": b"x"}), force=True)
    assert snapshot(tmp_path) == before
    assert siblings(report) == []


def test_a_file_added_during_the_run_is_refused(report, tmp_path):
    def write(folder):
        (report / "added_meanwhile.txt").write_bytes(b"mine\n")
        writer(REPORT)(folder)

    before = snapshot(report)
    with pytest.raises(OutputError, match=r"added_meanwhile.txt"):
        publish_folder(report, write)
    assert snapshot(report) == {**before, "added_meanwhile.txt": ("file", b"mine\n")}
    assert siblings(report) == []
    publish_folder(report, write, force=True)
    assert (report / "added_meanwhile.txt").read_bytes() == b"mine\n"


# ------------------------------------------------------------ refused outs


def _make_out(kind, tmp_path):
    """An `out` of the given kind, the working folder being tmp_path/work/here."""
    work = tmp_path / "work"
    if kind == ".":
        return "."
    if kind == "..":
        return ".."
    if kind == "$PWD/.":
        return f"{os.getcwd()}/."
    if kind == "dots/":
        return "sub/../"
    if kind == "symlink":
        (work / "target").mkdir()
        (work / "link").symlink_to(work / "target")
        return str(work / "link")
    if kind == "file":
        (work / "file").write_bytes(b"x")
        return str(work / "file")
    if kind == "missing parent":
        return str(work / "missing" / "r")
    if kind == "parent is a file":
        (work / "file").write_bytes(b"x")
        return str(work / "file" / "r")
    if kind == "cwd":
        return os.getcwd()
    if kind == "ancestor of cwd":
        return str(work)
    raise AssertionError(kind)


@pytest.mark.parametrize(
    "kind",
    [
        ".",
        "..",
        "$PWD/.",
        "dots/",
        "symlink",
        "file",
        "missing parent",
        "parent is a file",
        "cwd",
        "ancestor of cwd",
    ],
)
def test_refused_outs_create_nothing(kind, tmp_path, monkeypatch):
    here = tmp_path / "work" / "here"
    here.mkdir(parents=True)
    monkeypatch.chdir(here)
    out = _make_out(kind, tmp_path)
    before = snapshot(tmp_path)
    called = []
    with pytest.raises(OutputError) as caught:
        publish_folder(out, lambda folder: called.append(folder))
    assert str(caught.value).startswith(f"--out {out}: ") and "\n" not in str(caught.value)
    assert called == [] and snapshot(tmp_path) == before


def test_an_unwritable_parent_is_refused(tmp_path, monkeypatch):
    # as root, permissions do not bite: ask os.access the way the module does
    real = os.access
    monkeypatch.setattr(
        os,
        "access",
        lambda path, mode, **kw: False if Path(path) == tmp_path else real(path, mode, **kw),
    )
    with pytest.raises(OutputError, match=r"is not writable"):
        publish_folder(tmp_path / "r", writer(REPORT))
    assert list(tmp_path.iterdir()) == []


def test_a_pathlike_and_a_trailing_slash_are_accepted(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert publish_folder("r/", writer(REPORT)) == Path("r")
    assert publish_folder(Path("r"), writer(REPORT)) == Path("r")
    assert_whole(tmp_path / "r")


# ---------------------------------------------------------- failures inside write


@pytest.mark.parametrize("error", [RuntimeError("boom"), KeyboardInterrupt()])
def test_an_exception_in_write_keeps_the_earlier_folder(report, tmp_path, error):
    before = snapshot(tmp_path)

    def write(folder):
        writer({"report.md": b"half"})(folder)
        raise error

    with pytest.raises(type(error)):
        publish_folder(report, write)
    assert snapshot(tmp_path) == before and siblings(report) == []


def test_an_os_error_in_write_becomes_an_output_error(report, tmp_path):
    before = snapshot(tmp_path)

    def write(folder):
        raise OSError(errno.ENOSPC, "No space left on device", str(folder / "x"))

    with pytest.raises(OutputError, match=r"No space left on device"):
        publish_folder(report, write)
    assert snapshot(tmp_path) == before and siblings(report) == []


# ------------------------------------------------------------------ the swap


def test_the_exchange_works_here(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    (tmp_path / "a" / "in_a").touch()
    if not _output._exchange(tmp_path / "a", tmp_path / "b"):
        pytest.skip("renameat2(RENAME_EXCHANGE) is not available here")
    assert os.listdir(tmp_path / "b") == ["in_a"] and os.listdir(tmp_path / "a") == []


def test_the_fallback_swap_by_two_renames(report, monkeypatch):
    monkeypatch.setattr(_output, "_exchange", lambda first, second: False)
    publish_folder(report, writer({"report.md": b"v2\n"}))
    assert set(assert_whole(report)["files"]) == {"report.md"}
    assert siblings(report) == []


def test_an_unsupported_renameat2_falls_back(report, monkeypatch):
    def unsupported(*args):
        ctypes.set_errno(errno.EINVAL)
        return -1

    monkeypatch.setattr(_output, "_renameat2", lambda: unsupported)
    publish_folder(report, writer({"report.md": b"v2\n"}))
    assert set(assert_whole(report)["files"]) == {"report.md"}
    assert siblings(report) == []


@pytest.mark.parametrize("error", [OSError(errno.EIO, "I/O error"), KeyboardInterrupt()])
def test_a_failed_second_rename_puts_the_earlier_folder_back(report, tmp_path, monkeypatch, error):
    monkeypatch.setattr(_output, "_exchange", lambda first, second: False)
    real = os.rename

    def rename(source, target, **kwargs):
        if ".r.new-" in os.fspath(source) and Path(target) == report:
            raise error
        return real(source, target, **kwargs)

    monkeypatch.setattr(os, "rename", rename)
    before = snapshot(tmp_path)
    with pytest.raises(OutputError if isinstance(error, OSError) else KeyboardInterrupt):
        publish_folder(report, writer({"report.md": b"v2\n"}))
    assert snapshot(tmp_path) == before and siblings(report) == []


def test_an_out_that_appears_during_the_run_is_refused(tmp_path):
    out = tmp_path / "r"

    def write(folder):
        out.mkdir()
        (out / "theirs.txt").write_bytes(b"theirs\n")
        writer(REPORT)(folder)

    with pytest.raises(OutputError, match=r"theirs.txt|appeared"):
        publish_folder(out, write)
    assert (out / "theirs.txt").read_bytes() == b"theirs\n" and siblings(out) == []


def _adding_during_the_swap(monkeypatch, name, data):
    """Make the swap find `name` added to the earlier folder just after the last check."""
    real = _output._exchange

    def exchange(first, second):
        (Path(second) / name).write_bytes(data)
        return real(first, second)

    monkeypatch.setattr(_output, "_exchange", exchange)


def test_a_file_added_during_the_swap_is_moved_into_the_new_folder(report, monkeypatch):
    _adding_during_the_swap(monkeypatch, "late.txt", b"late\n")
    publish_folder(report, writer({"report.md": b"v2\n"}))
    assert (report / "late.txt").read_bytes() == b"late\n"
    assert (report / "report.md").read_bytes() == b"v2\n"
    assert foreign_files(report) == ["late.txt"] and siblings(report) == []


def test_an_edit_during_the_swap_keeps_the_earlier_folder(report, tmp_path, monkeypatch):
    _adding_during_the_swap(monkeypatch, "report.md", b"edited late\n")
    with pytest.raises(OutputError, match=r"the new folder is in place.*kept in"):
        publish_folder(report, writer({"report.md": b"v2\n"}))
    assert (report / "report.md").read_bytes() == b"v2\n"
    [kept] = [p for p in tmp_path.iterdir() if p.name.startswith("r.earlier-")]
    assert (kept / "report.md").read_bytes() == b"edited late\n"
    assert siblings(report) == []


# ------------------------------------------------------------- self-healing

LOCKER = """
import fcntl, os, sys
parent, dead = sys.argv[1], sys.argv[2]
fds = []
for name in (f".r.new-{os.getpid()}-live", f".r.old-{dead}-locked"):
    os.mkdir(os.path.join(parent, name))
    fds.append(os.open(os.path.join(parent, name), os.O_RDONLY))
    fcntl.flock(fds[-1], fcntl.LOCK_EX)
print("locked", flush=True)
sys.stdin.read()
"""


def test_stale_siblings_are_removed(report):
    pid = dead_pid()
    for name in (f".r.new-{pid}-x", f".r.old-{pid}-y", f".r.new-{pid}-z"):
        (report.parent / name / "figures").mkdir(parents=True)
        (report.parent / name / "figures" / "a.png").write_bytes(b"x")
    unparsable = [".r.new-abc", ".r.old--x", ".r.new-0-x", f".r.other-{pid}-x", f".r.new-{pid}-a.b"]
    for name in unparsable:
        (report.parent / name).mkdir()
    publish_folder(report, writer(REPORT))
    assert siblings(report) == sorted(unparsable)


def test_live_runs_are_left_alone(report, tmp_path):
    pid = dead_pid()
    alive_unlocked = tmp_path / f".r.new-{os.getpid()}-alive"
    alive_unlocked.mkdir()
    script = tmp_path / "locker.py"
    script.write_text(LOCKER)
    with subprocess.Popen(
        [sys.executable, str(script), str(tmp_path), str(pid)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    ) as locker:
        assert locker.stdout.readline().strip() == "locked"
        alive_and_locked = tmp_path / f".r.new-{locker.pid}-live"
        dead_but_locked = tmp_path / f".r.old-{pid}-locked"
        publish_folder(report, writer({"report.md": b"v2\n"}))
        assert alive_unlocked.is_dir() and alive_and_locked.is_dir() and dead_but_locked.is_dir()
        locker.stdin.close()
        locker.wait()
    publish_folder(report, writer(REPORT))  # the locks are gone, the locker's pid too
    assert alive_unlocked.is_dir() and not dead_but_locked.exists()
    assert set(siblings(report)) <= {alive_unlocked.name, alive_and_locked.name}  # pid reuse


def test_a_missing_out_is_restored_from_a_stale_old(report, tmp_path):
    pid = dead_pid()
    before = snapshot(report)
    report.rename(tmp_path / f".r.old-{pid}-y")
    (tmp_path / f".r.new-{pid}-x").mkdir()
    seen = []

    def write(folder):
        seen.append(snapshot(report))
        raise RuntimeError("stop before replacing it")

    with pytest.raises(RuntimeError):
        publish_folder(report, write)
    assert seen == [before] and snapshot(report) == before
    assert siblings(report) == []


def test_several_stale_olds_restore_the_newest_and_keep_the_others(report, tmp_path):
    pid = dead_pid()
    older = tmp_path / f".r.old-{pid}-older"
    older.mkdir()
    (older / "older.txt").write_bytes(b"older")
    os.utime(older, ns=(1, 1))
    before = snapshot(report)
    report.rename(tmp_path / f".r.old-{pid}-newer")
    with pytest.raises(RuntimeError):
        publish_folder(report, lambda folder: (_ for _ in ()).throw(RuntimeError("stop")))
    assert snapshot(report) == before and siblings(report) == [older.name]


# ------------------------------------------------------------- SIGKILL loop

HELPER = """
import os, sys, types
package = types.ModuleType("workbench")  # skip workbench/__init__ (numpy, control, ...)
package.__path__ = [{package!r}]
sys.modules["workbench"] = package
from workbench.io import output as _output

out, token, fallback, stop = sys.argv[1], sys.argv[2], sys.argv[3] == "1", sys.argv[4]


def say(marker):
    print(marker, flush=True)
    if marker == stop:
        sys.stdin.read()  # wait here for the SIGKILL: the kill point is exact


real_exchange, real_rename = _output._exchange, os.rename


def exchange(first, second):
    say("swap")
    done = False if fallback else real_exchange(first, second)
    if done:
        say("swapped")
    return done


def rename(source, target, **kwargs):
    real_rename(source, target, **kwargs)
    say("between" if ".old-" in os.fspath(target) else "swapped")


_output._exchange = exchange
os.rename = rename


def write(folder):
    for index in range(30):
        say(f"step {{index}}")
        target = folder / f"part{{index % 3}}" / f"file{{index:02d}}.txt"
        target.parent.mkdir(exist_ok=True)
        target.write_text(f"{{token}} {{index}}\\n" * 50)


_output.publish_folder(out, write, version=token)
say("published")
"""


def _kill_at(script, out, token, marker, fallback, log):
    with subprocess.Popen(
        [sys.executable, str(script), str(out), token, fallback, marker],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=log,
        text=True,
    ) as child:
        for line in child.stdout:
            if line.strip() == marker:
                break
        else:
            pytest.fail(f"the helper ended before {marker!r}; see {log.name}")
        os.kill(child.pid, signal.SIGKILL)
        child.wait()
    return child.returncode


def _earlier_or_new(out, earlier, token):
    """'earlier' or 'new': which whole folder `out` is (AssertionError if neither)."""
    manifest = assert_whole(out)
    if manifest["files"] == earlier:
        return "earlier"
    assert manifest["version"] == token and len(manifest["files"]) == 30
    assert all((out / name).read_text().startswith(token) for name in manifest["files"])
    return "new"


@pytest.mark.parametrize("fallback", ["0", "1"], ids=["exchange", "fallback"])
def test_sigkill_leaves_out_whole_and_the_next_run_heals(tmp_path, fallback):
    script = tmp_path / "helper.py"
    script.write_text(HELPER.format(package=str(PACKAGE)))
    out = tmp_path / "r"
    publish_folder(out, writer(REPORT), version="first")
    if fallback == "0":
        steps = [0, 5, 15, 29, *random.Random(1979).sample(range(1, 29), 3)]
        markers = [f"step {k}" for k in steps] + ["swap", "swapped"]
    else:
        markers = ["step 0", "step 29", "swap", "between", "swapped"]
    with open(tmp_path / "helper.log", "w") as log:
        for run, marker in enumerate(markers):
            earlier = manifest_of(out)["files"]
            token = f"run{run}"
            assert _kill_at(script, out, token, marker, fallback, log) == -signal.SIGKILL
            kinds = sorted(name.split("-")[0] for name in siblings(out))
            if marker == "between":  # the fallback's window: healed below
                assert not out.exists() and kinds == [".r.new", ".r.old"]
            else:  # whole, and which one is known exactly
                expected = "new" if marker == "swapped" else "earlier"
                assert _earlier_or_new(out, earlier, token) == expected
                retired = ".r.old" if marker == "swapped" and fallback == "1" else ".r.new"
                assert kinds == [retired]
            seen = []

            def write(folder, token=token, earlier=earlier):
                seen.append(_earlier_or_new(out, earlier, token))  # noqa: B023 - whole once healed
                writer({"next.txt": f"after {token}".encode()})(folder)

            publish_folder(out, write, version=f"after-{token}")
            assert seen == ["new" if marker == "swapped" else "earlier"]
            assert siblings(out) == []
            assert set(assert_whole(out)["files"]) == {"next.txt"}


# --------------------------------------------------------------- write_files


def test_write_files_refuses_to_overwrite_a_users_file(tmp_path):
    out = tmp_path / "sim"
    out.mkdir()
    (out / "relay_metrics.csv").write_bytes(b"the user's\n")
    (out / "unrelated.txt").write_bytes(b"left alone\n")
    before = snapshot(tmp_path)
    with pytest.raises(OutputError, match=r"overwrite 1 file .*\(relay_metrics.csv\).*--force"):
        write_files(out, {"relay_metrics.csv": b"new\n", "relay_events.csv": b"e\n"})
    assert snapshot(tmp_path) == before


def test_write_files_overwrites_its_own_files_and_with_force(tmp_path):
    out = tmp_path / "sim"
    written = write_files(out, {"relay_metrics.csv": b"v1\n"}, version="1")
    assert written == [out / "relay_metrics.csv"]
    (out / "unrelated.txt").write_bytes(b"left alone\n")
    write_files(out, {"relay_metrics.csv": b"v2\n"})
    assert (out / "relay_metrics.csv").read_bytes() == b"v2\n"
    (out / "relay_metrics.csv").write_bytes(b"edited\n")
    with pytest.raises(OutputError):
        write_files(out, {"relay_metrics.csv": b"v3\n"})
    write_files(out, {"relay_metrics.csv": b"v3\n"}, force=True)
    assert (out / "relay_metrics.csv").read_bytes() == b"v3\n"
    assert (out / "unrelated.txt").read_bytes() == b"left alone\n"
    assert foreign_files(out) == ["unrelated.txt"]
    assert [p.name for p in out.iterdir() if p.name.startswith(".") and p.name != MANIFEST] == []


@pytest.mark.parametrize("umask", [0o022, 0o027, 0o002])
def test_write_files_follow_the_umask(tmp_path, umask):
    previous = os.umask(umask)
    try:
        write_files(tmp_path / "sim", {"a.csv": b"a", "deep/b.png": b"b"})
    finally:
        os.umask(previous)
    for name in ("a.csv", "deep/b.png", MANIFEST):
        assert stat.S_IMODE(os.stat(tmp_path / "sim" / name).st_mode) == 0o666 & ~umask


@pytest.mark.parametrize(
    "error", [OSError(errno.ENOSPC, "No space left on device"), KeyboardInterrupt()]
)
def test_a_failure_while_preparing_changes_nothing(tmp_path, monkeypatch, error):
    out = tmp_path / "sim"
    write_files(out, {"a.csv": b"v1"})
    fresh = tmp_path / "fresh" / "deep"
    before = snapshot(tmp_path)
    real, calls = _output._temporary, []

    def temporary(target, data, mode):
        calls.append(target)
        if len(calls) == 2:
            raise error
        return real(target, data, mode)

    monkeypatch.setattr(_output, "_temporary", temporary)
    for folder in (out, fresh):
        calls.clear()
        with pytest.raises(OutputError if isinstance(error, OSError) else KeyboardInterrupt):
            write_files(folder, {"a.csv": b"v2", "sub/b.csv": b"b", "c.csv": b"c"})
        assert snapshot(tmp_path) == before


def test_write_files_merges_the_manifest(tmp_path):
    out = tmp_path / "sim"
    write_files(out, {"lqr_metrics.csv": b"1", "figures/lqr.png": b"2"})
    write_files(out, {"relay_metrics.csv": b"3"})
    manifest = assert_whole(out)
    assert set(manifest["files"]) == {"lqr_metrics.csv", "figures/lqr.png", "relay_metrics.csv"}
    assert foreign_files(out) == []


def test_write_files_refuses_folders_links_and_bad_names(tmp_path):
    out = tmp_path / "sim"
    (out / "a_folder.csv").mkdir(parents=True)
    (out / "target.csv").write_bytes(b"elsewhere")
    (out / "link.csv").symlink_to("target.csv")
    before = snapshot(tmp_path)
    for name, pattern in (
        ("a_folder.csv", "not a file"),
        ("link.csv", "symbolic link"),
        ("link.csv/x", "symbolic link"),
        ("../x.csv", "relative path"),
        ("/abs.csv", "relative path"),
        (MANIFEST, "relative path"),
        ("", "relative path"),
    ):
        with pytest.raises(OutputError, match=pattern):
            write_files(out, {name: b"x"}, force=True)
    assert snapshot(tmp_path) == before


def test_write_files_does_not_trust_a_foreign_manifest(tmp_path):
    out = tmp_path / "sim"
    out.mkdir()
    (out / MANIFEST).write_bytes(b"my own json, not yours")
    with pytest.raises(OutputError, match=MANIFEST.replace(".", r"\.")):
        write_files(out, {"a.csv": b"a"})
    write_files(out, {"a.csv": b"a"}, force=True)
    assert assert_whole(out)["files"].keys() == {"a.csv"}


def test_write_files_refuses_a_file_as_the_folder_and_clashing_names(tmp_path):
    (tmp_path / "file").write_bytes(b"x")
    with pytest.raises(OutputError, match=r"exists and is not a folder"):
        write_files(tmp_path / "file", {"a.csv": b"a"})
    with pytest.raises(OutputError, match=r"both as a file and as a folder"):
        write_files(tmp_path / "sim", {"a": b"a", "a/b.csv": b"b"})
    with pytest.raises(OutputError, match=r"given twice"):
        write_files(tmp_path / "sim", {"a.csv": b"a", "./a.csv": b"b"})
    assert sorted(os.listdir(tmp_path)) == ["file"]


def test_write_files_adds_to_a_published_folder(report):
    write_files(report, {"extra.csv": b"e"})
    assert set(assert_whole(report)["files"]) == set(REPORT) | {"extra.csv"}
    publish_folder(report, writer(REPORT))  # all of it the workbench's: replaced
    assert set(assert_whole(report)["files"]) == set(REPORT)
