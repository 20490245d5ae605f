"""Write output folders without ever losing a file the user put there.

Every folder the workbench writes holds a manifest, `MANIFEST`, listing
each file the workbench wrote there with its size and SHA-256. A file
counts as the workbench's only if it is listed *and* its current size and
hash match; anything else (a file the user added, a listed file the user
edited, a symbolic link, an empty folder of the user's) is the user's, and
is never replaced or deleted without ``force=True`` -- and even then it is
carried over, not deleted.

`publish_folder` builds a whole folder (``workbench report --out``) beside
its target and swaps it in atomically; `write_files` adds files to a folder
that may hold unrelated ones (``workbench simulate --out``).

This module depends only on the standard library and `workbench.errors`.
"""

import ctypes
import errno
import fcntl
import hashlib
import json
import os
import re
import secrets
import shutil
import stat
import tempfile
from collections.abc import Callable, Iterable, Mapping, Sequence
from functools import cache
from pathlib import Path, PurePosixPath
from typing import NoReturn, TypeAlias, TypedDict

from ..errors import ArgumentTypeError, OutputError

__all__ = ["MANIFEST", "check_folder", "foreign_files", "publish_folder", "write_files"]

MANIFEST = ".workbench-manifest.json"

_WRITTEN_BY = "workbench"
_AT_FDCWD = -100
_RENAME_NOREPLACE = 1
_RENAME_EXCHANGE = 2
_UNSUPPORTED = {errno.EINVAL, errno.ENOSYS, errno.EXDEV, errno.ENOTSUP, errno.EOPNOTSUPP}
_RANDOM_CHARS = "abcdefghijklmnopqrstuvwxyz0123456789_"  # what tempfile uses
_SHA256 = re.compile(r"[0-9a-f]{64}")
_MAX_MANIFEST = 64 << 20
_CHUNK = 1 << 20
_SHOWN = 3

#: A path as the functions take it.
_PathLike: TypeAlias = str | os.PathLike[str]


class _Entry(TypedDict):
    """A manifest entry: a file's size [bytes] and SHA-256 (hex)."""

    size: int
    sha256: str


# ---------------------------------------------------------------- small helpers


def _reason(error: OSError) -> str:
    """The short reason of an OSError (its ``strerror`` when it has one)."""
    return getattr(error, "strerror", None) or str(error)


def _umask() -> int:
    """The process umask, read without changing it where Linux allows."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _file_mode() -> int:
    """The mode ``open`` would give a new file: ``0o666 & ~umask``."""
    return 0o666 & ~_umask()


def _sha256(path: _PathLike) -> tuple[int, str] | None:
    """Size and SHA-256 of the regular file `path` (read in chunks).

    Returns ``None`` if `path` is not a regular file (symbolic links are not
    followed, FIFOs are not opened for reading in earnest).
    """
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags)
    except OSError as error:
        if error.errno in (errno.ELOOP, errno.ENXIO):
            return None
        raise
    with os.fdopen(fd, "rb", buffering=0) as handle:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return None
        digest, size = hashlib.sha256(), 0
        while chunk := handle.read(_CHUNK):
            digest.update(chunk)
            size += len(chunk)
        return size, digest.hexdigest()


def _plural(count: int, one: str, many: str) -> str:
    return one if count == 1 else many


def _names(paths: Sequence[str]) -> str:
    """'a, b, c' for up to three paths, ', ...' after them if there are more."""
    shown = ", ".join(paths[:_SHOWN])
    return shown + (", ..." if len(paths) > _SHOWN else "")


# --------------------------------------------------------------------- manifest


def _valid_entry(entry: object) -> bool:
    return (
        isinstance(entry, dict)
        and type(entry.get("size")) is int
        and entry["size"] >= 0
        and isinstance(entry.get("sha256"), str)
        and _SHA256.fullmatch(entry["sha256"]) is not None
    )


def _read_manifest(folder: _PathLike) -> dict[str, _Entry] | None:
    """The valid entries of `folder`'s manifest, ``None`` if it has none.

    A manifest that is missing, not a regular file, too large, not JSON, or
    not written by the workbench gives ``None``; invalid entries are dropped.
    Never raises on bad content.
    """
    path = Path(folder) / MANIFEST
    try:
        info = os.lstat(path)
        if not stat.S_ISREG(info.st_mode) or info.st_size > _MAX_MANIFEST:
            return None
        data = json.loads(path.read_bytes())
    except (OSError, ValueError, RecursionError):
        return None
    if not isinstance(data, dict) or data.get("written_by") != _WRITTEN_BY:
        return None
    files = data.get("files")
    if not isinstance(files, dict):
        return None
    return {
        name: entry
        for name, entry in files.items()
        if isinstance(name, str) and _safe_relative(name) == name and _valid_entry(entry)
    }


def _manifest_bytes(entries: Mapping[str, _Entry], version: str) -> bytes:
    data = {
        "written_by": _WRITTEN_BY,
        "version": str(version),
        "files": dict(sorted(entries.items())),
    }
    return (json.dumps(data, indent=2) + "\n").encode("utf-8")


def _entry(size_and_hash: tuple[int, str]) -> _Entry:
    size, digest = size_and_hash
    return {"size": size, "sha256": digest}


def _is_owned(path: _PathLike, entry: _Entry | None) -> bool:
    """Whether the file at `path` is the one a manifest `entry` describes."""
    if entry is None:
        return False
    try:
        info = os.lstat(path)
        if not stat.S_ISREG(info.st_mode) or info.st_size != entry["size"]:
            return False
        return _sha256(path) == (entry["size"], entry["sha256"])
    except OSError:
        return False


def _ancestors(names: Iterable[str]) -> set[str]:
    """Every folder (posix, relative) that holds one of `names`."""
    folders: set[str] = set()
    for name in names:
        folders.update(str(parent) for parent in PurePosixPath(name).parents)
    folders.discard(".")
    return folders


def _scan(folder: _PathLike) -> list[str]:
    """Relative paths of the entries of `folder` that are not the workbench's.

    Files (and links, FIFOs, ...) that the manifest does not list with
    matching size and hash are reported as they are; a folder is reported
    (with a trailing ``/``) only if it is empty and no listed file lives in
    it. The manifest itself is reported only if it is not a valid one.
    Raises OSError if a folder cannot be read.
    """
    folder = Path(folder)
    entries = _read_manifest(folder)
    listed = entries or {}
    keep = _ancestors(listed)
    foreign: list[str] = []

    def visit(directory: _PathLike, prefix: str) -> bool:
        """Report what is foreign under `directory`; whether it holds anything."""
        with os.scandir(directory) as iterator:
            children = sorted(iterator, key=lambda child: child.name)
        for child in children:
            rel = f"{prefix}{child.name}"
            if child.is_dir(follow_symlinks=False):
                if not visit(child.path, rel + "/") and rel not in keep:
                    foreign.append(rel + "/")
            elif (prefix or child.name != MANIFEST or entries is None) and not _is_owned(
                child.path, listed.get(rel)
            ):
                foreign.append(rel)
        return bool(children)

    visit(folder, "")
    return foreign


def foreign_files(folder: _PathLike) -> list[str]:
    """List what in `folder` the workbench did not write (or was changed since).

    Parameters
    ----------
    folder : str or PathLike
        A folder, usually one the workbench wrote to.

    Returns
    -------
    list of str
        Posix paths relative to `folder`, sorted depth-first: files not
        listed in the folder's manifest, listed files whose size or SHA-256
        no longer match, symbolic links, and empty folders holding no listed
        file (those end in ``/``). A missing or corrupt manifest means
        nothing is the workbench's.

    Raises
    ------
    OSError
        If `folder` or one of its sub-folders cannot be read.
    """
    return _scan(folder)


# ------------------------------------------------------------------- the checks


class _Label(str):
    """The user's spelling of an output path, and the option that gave it
    (``--out``, ``--report``): every message names both."""

    option = "--out"

    @property
    def shown(self) -> str:
        """``--out report``: the option and the path, for messages."""
        return f"{self.option} {self}"


def _label(out: _PathLike, option: str = "--out") -> _Label:
    """The user's spelling of `out`, as a string (for messages and the checks)."""
    try:
        raw = os.fspath(out)
    except TypeError:
        raise ArgumentTypeError(f"{option}: expected a path, got {type(out).__name__}") from None
    label = _Label(os.fsdecode(raw))
    label.option = option
    return label


def _check_name(label: _Label) -> None:
    """Refuse '', '/', '.', '..' and anything ending in them (before pathlib drops them)."""
    last = label.rstrip("/").rsplit("/", 1)[-1]
    if last in ("", ".", ".."):
        raise OutputError(
            f"{label.shown}: name the output folder itself (a new name such as "
            "report), not '.', '..' or '/'"
        )


def _check_parent(label: _Label, parent: Path) -> None:
    try:
        info = os.stat(parent)
    except FileNotFoundError:
        raise OutputError(
            f"{label.shown}: its parent folder {parent} does not exist; "
            "create it first or choose another folder"
        ) from None
    except OSError as error:
        raise OutputError(
            f"{label.shown}: cannot reach its parent folder {parent}: {_reason(error)}"
        ) from None
    if not stat.S_ISDIR(info.st_mode):
        raise OutputError(f"{label.shown}: {parent} is not a folder; choose another folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(
            f"{label.shown}: its parent folder {parent} is not writable; choose another folder"
        )


def _is_cwd_or_ancestor(info: os.stat_result) -> bool:
    """Whether the folder with stat `info` is the working folder or holds it."""
    try:
        here = Path(os.getcwd())
    except OSError:
        return False
    for folder in (here, *here.parents):
        try:
            other = os.stat(folder)
        except OSError:
            continue
        if (other.st_dev, other.st_ino) == (info.st_dev, info.st_ino):
            return True
    return False


def _check_out(label: _Label, path: Path) -> None:
    """Refuse an `out` that must not be replaced (but accept one that is missing)."""
    _check_name(label)
    _check_parent(label, path.parent)
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        return
    except OSError as error:
        raise OutputError(f"{label.shown}: cannot read it: {_reason(error)}") from None
    if stat.S_ISLNK(info.st_mode):
        raise OutputError(
            f"{label.shown}: is a symbolic link; give the folder it points to, or another folder"
        )
    if not stat.S_ISDIR(info.st_mode):
        raise OutputError(f"{label.shown}: exists and is not a folder; choose another name")
    if _is_cwd_or_ancestor(info):
        raise OutputError(
            f"{label.shown}: is the working folder or holds it; name a folder inside it instead"
        )
    if not os.access(path, os.R_OK | os.X_OK):
        raise OutputError(f"{label.shown}: cannot read it; choose another folder")


def _foreign_or_refuse(label: _Label, path: Path) -> list[str]:
    """The non-workbench entries of `out` ([] if missing); OutputError if unreadable."""
    if not os.path.isdir(path):
        return []
    try:
        return _scan(path)
    except OSError as error:
        raise _output_error(label, error, "cannot read it") from None


def _refusal(label: _Label, verb: str, paths: Sequence[str], forced: str) -> OutputError:
    """The one-line refusal naming the user's `paths` (`forced`: what --force does)."""
    count = len(paths)
    them = _plural(count, "it", "them")
    return OutputError(
        f"{label.shown}: {verb} {count} {_plural(count, 'file', 'files')} the workbench did not "
        f"write ({_names(paths)}); move {them} away, choose another folder, or pass --force "
        f"to {forced.format(them=them)}"
    )


def _refuse_foreign(label: _Label, foreign: Sequence[str]) -> NoReturn:
    raise _refusal(
        label,
        "holds",
        foreign,
        "replace the report and keep {them} (an edited "
        "report file is kept beside the new one as <name>.yours)",
    )


# ----------------------------------------------------------------- self-healing


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except (OSError, OverflowError):
        return True  # unsure: treat as alive, leave its folder alone
    return True


def _lock(path: _PathLike, blocking: bool) -> int | None:
    """An fd of the folder `path` holding an exclusive flock, or None if busy."""
    flags = os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_NOFOLLOW", 0)
    fd = os.open(path, flags)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | (0 if blocking else fcntl.LOCK_NB))
    except BlockingIOError:
        os.close(fd)
        return None
    except BaseException:
        os.close(fd)
        raise
    return fd


def _siblings(path: Path) -> list[tuple[str, int, Path]]:
    """Stale-candidate siblings of `path`: (kind, pid, Path) for parsable names."""
    pattern = re.compile(rf"\.{re.escape(path.name)}\.(new|old)-([0-9]+)-[{_RANDOM_CHARS}]+")
    found: list[tuple[str, int, Path]] = []
    try:
        with os.scandir(path.parent) as iterator:
            for child in iterator:
                match = pattern.fullmatch(child.name)
                if match and child.is_dir(follow_symlinks=False) and int(match[2]) > 0:
                    found.append((match[1], int(match[2]), Path(child.path)))
    except OSError:
        return []
    return found


def _heal(path: Path) -> None:
    """Undo what crashed runs left beside `path` (never touching a live run's folders).

    A ``.{name}.new-*`` or ``.{name}.old-*`` sibling is stale only if the
    process named in it is gone *and* nobody holds its flock. If `path` is
    missing, the newest stale ``.old-*`` is renamed back to it (the earlier
    folder, whole) and the other ``.old-*`` are kept; every other stale
    sibling is removed.
    """
    locks: list[int] = []
    try:
        stale: list[tuple[str, Path]] = []
        for kind, pid, candidate in _siblings(path):
            if _pid_alive(pid):
                continue
            try:
                fd = _lock(candidate, blocking=False)
            except OSError:
                continue
            if fd is None:
                continue
            locks.append(fd)
            stale.append((kind, candidate))
        if not os.path.lexists(path):
            # the earlier folders may be the only copies: restore one, keep the rest
            olds = [candidate for kind, candidate in stale if kind == "old"]
            if olds:
                _restore(max(olds, key=_mtime), path)
            stale = [(kind, candidate) for kind, candidate in stale if kind == "new"]
        for _kind, candidate in stale:
            shutil.rmtree(candidate, ignore_errors=True)
    finally:
        for fd in locks:
            os.close(fd)


def _restore(retired: Path, path: Path) -> None:
    """Rename the earlier folder `retired` back to the missing `path`, if still free."""
    try:
        _rename_new(retired, path)
    except OSError:
        pass


def _mtime(path: Path) -> int:
    try:
        return os.lstat(path).st_mtime_ns
    except OSError:
        return -1


# ------------------------------------------------------------------------ renames


@cache
def _renameat2() -> Callable[..., int] | None:
    """libc's renameat2, or None where it is missing (non-Linux, old glibc)."""
    try:
        function = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return None
    function.argtypes = [
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_uint,
    ]
    function.restype = ctypes.c_int
    return function


def _renameat2_call(source: _PathLike, target: _PathLike, flags: int) -> bool:
    """renameat2(source, target, flags): True if done, False if unsupported."""
    function = _renameat2()
    if function is None:
        return False
    if function(_AT_FDCWD, os.fsencode(source), _AT_FDCWD, os.fsencode(target), flags) == 0:
        return True
    code = ctypes.get_errno()
    if code in _UNSUPPORTED:
        return False
    raise OSError(code, os.strerror(code), os.fspath(source), None, os.fspath(target))


def _exchange(first: _PathLike, second: _PathLike) -> bool:
    """Atomically exchange two folders; False if the system cannot."""
    return _renameat2_call(first, second, _RENAME_EXCHANGE)


def _rename_new(source: _PathLike, target: _PathLike) -> None:
    """Rename `source` to a `target` that must not exist (FileExistsError if it does)."""
    if _renameat2_call(source, target, _RENAME_NOREPLACE):
        return
    if os.path.lexists(target):
        raise FileExistsError(errno.EEXIST, "appeared meanwhile", os.fspath(target))
    os.rename(source, target)


def _token() -> str:
    """Eight random characters, as `tempfile` would choose them."""
    return "".join(secrets.choice(_RANDOM_CHARS) for _ in range(8))


def _sibling_name(path: Path, kind: str) -> Path:
    """The hidden sibling ``.{name}.{kind}-{pid}-{random}`` of `path`."""
    return path.parent / f".{path.name}.{kind}-{os.getpid()}-{_token()}"


def _swap_by_renames(label: _Label, staging: Path, path: Path) -> Path:
    """Fallback swap: `path` to ``.{name}.old-*``, `staging` to `path`.

    Between the two renames `path` is missing; a SIGKILL there leaves the
    earlier folder whole in ``.{name}.old-{pid}-*``, and the next run's
    self-healing renames it back. An exception (or KeyboardInterrupt) there
    moves it back at once; should something have appeared at `path`
    meanwhile, the earlier folder is kept under a visible name instead.
    Returns the retired folder.
    """
    retired = _sibling_name(path, "old")
    try:
        os.rename(path, retired)
        os.rename(staging, path)
    except BaseException as error:
        if not os.path.lexists(retired):
            raise
        if not os.path.lexists(path):
            os.rename(retired, path)
            raise
        kept = _keep_earlier(retired, path)
        if not isinstance(error, Exception):
            raise
        raise OutputError(
            f"{label.shown}: something appeared there during the run; the "
            f"earlier folder is kept in {kept}"
        ) from None
    return retired


def _swap(label: _Label, staging: Path, path: Path) -> Path | None:
    """Put `staging` at `path`; returns where the earlier folder now is (or None)."""
    if not os.path.lexists(path):
        _rename_new(staging, path)
        return None
    if _exchange(staging, path):
        return staging
    return _swap_by_renames(label, staging, path)


# ------------------------------------------------------------------- carry over


def _in_the_way(label: _Label, rel: str) -> OutputError:
    return OutputError(
        f"{label.shown}: {rel} is in the way of the workbench's new files; "
        "move it away and run again"
    )


def _make_parents(label: _Label, source_root: Path, target_root: Path, rel: str) -> None:
    """Create the folders holding `rel` in `target_root`, with the source's modes."""
    parts = PurePosixPath(rel.rstrip("/")).parts[:-1]
    for depth in range(1, len(parts) + 1):
        sub = "/".join(parts[:depth])
        target = target_root / sub
        try:
            info = os.lstat(target)
        except FileNotFoundError:
            os.mkdir(target)
            shutil.copymode(source_root / sub, target, follow_symlinks=False)
            continue
        if not stat.S_ISDIR(info.st_mode):
            raise _in_the_way(label, rel)


def _free_name(path: Path, suffix: str) -> Path:
    """``path`` + `suffix` (then ``-2``, ``-3``, ...): the first name not taken."""
    number, candidate = 1, path.with_name(path.name + suffix)
    while os.path.lexists(candidate):
        number += 1
        candidate = path.with_name(f"{path.name}{suffix}-{number}")
    return candidate


def _carry(label: _Label, source_root: Path, target_root: Path, rel: str) -> None:
    """Put the entry `rel` of `source_root` into `target_root` unchanged.

    Regular files (and other non-folders) are hard-linked, regular files
    copied where linking fails; links are re-created, never followed; an
    empty folder is re-created. Where the workbench wrote a file anew at the
    same path (the user edited the earlier one), the user's version is kept
    beside it as ``<name>.yours`` (``.yours-2``, ... if that is taken); an
    entry of another kind is in the way.
    """
    _make_parents(label, source_root, target_root, rel)
    name = rel.rstrip("/")
    source, target = source_root / name, target_root / name
    info = os.lstat(source)
    try:
        existing = os.lstat(target)
    except FileNotFoundError:
        existing = None
    if existing is not None:
        if stat.S_ISDIR(existing.st_mode) != stat.S_ISDIR(info.st_mode):
            raise _in_the_way(label, rel)
        if stat.S_ISDIR(info.st_mode):
            return
        target = _free_name(target, ".yours")
    if stat.S_ISDIR(info.st_mode):
        os.mkdir(target)
        shutil.copymode(source, target)
    elif stat.S_ISLNK(info.st_mode):
        os.symlink(os.readlink(source), target)
    else:
        try:
            os.link(source, target, follow_symlinks=False)
        except OSError:
            if not stat.S_ISREG(info.st_mode):
                raise
            shutil.copy2(source, target, follow_symlinks=False)


def _rescue(label: _Label, retired: Path, path: Path, force: bool) -> bool:
    """Move into `path` what was added to the earlier folder during the swap.

    The check before the swap leaves a window of microseconds; a file the
    user created there is in `retired` now. It is moved into the new folder
    (force: unless something is already at its path). Returns False if a
    file could not be moved: the caller must then keep `retired`.
    """
    try:
        late = _scan(retired)
    except OSError:
        return False
    kept = True
    for rel in late:
        name = rel.rstrip("/")
        if os.path.lexists(path / name):
            kept = kept and force
            continue
        try:
            _make_parents(label, retired, path, rel)
            _rename_new(retired / name, path / name)
        except OSError:
            kept = False
    return kept


def _keep_earlier(retired: Path, path: Path) -> Path:
    """Give the earlier folder a visible name rather than deleting it; returns it."""
    kept = path.parent / f"{path.name}.earlier-{_token()}"
    try:
        _rename_new(retired, kept)
    except OSError:
        return retired
    return kept


# ------------------------------------------------------------------- publishing


def _hash_tree(folder: Path) -> dict[str, _Entry]:
    """Manifest entries for every regular file under `folder` (but the manifest)."""
    entries: dict[str, _Entry] = {}
    for root, dirs, names in os.walk(folder):
        dirs.sort()
        for name in sorted(names):
            full = Path(root, name)
            rel = full.relative_to(folder).as_posix()
            if rel == MANIFEST:
                continue
            size_and_hash = _sha256(full)
            if size_and_hash is not None:
                entries[rel] = _entry(size_and_hash)
    return entries


def _finish_staging(label: _Label, staging: Path, path: Path, force: bool, version: str) -> None:
    """Manifest and the umask's mode; the last check of `out`; the carried-over files."""
    entries = _hash_tree(staging)
    manifest = staging / MANIFEST
    if os.path.isdir(manifest) and not os.path.islink(manifest):
        raise OutputError(f"{label.shown}: the new folder has a folder at {MANIFEST}")
    manifest.unlink(missing_ok=True)  # what `write` may have put there (even a link)
    manifest.write_bytes(_manifest_bytes(entries, version))
    try:  # the earlier folder's permissions (a private report stays private), else the umask's
        mode = stat.S_IMODE(os.lstat(path).st_mode)
    except FileNotFoundError:
        mode = 0o777 & ~_umask()
    os.chmod(staging, mode)
    _check_out(label, path)  # it may have changed during a long run
    foreign = _foreign_or_refuse(label, path)
    if foreign and not force:
        _refuse_foreign(label, foreign)
    for rel in foreign:
        if rel != MANIFEST:
            _carry(label, path, staging, rel)


def check_folder(out: _PathLike, *, force: bool = False, option: str = "--out") -> None:
    """Refuse `out` now, as `publish_folder` would, before a long computation
    whose result it will hold (`OutputError`); nothing is changed.

    Parameters
    ----------
    out : str or PathLike
        The folder to be written, as the user gave it.
    force : bool, optional
        Accept `out` even if it holds files the workbench did not write.
    option : str, optional
        The command-line option that named `out`, for messages (``--out``).

    Raises
    ------
    OutputError
        Where `publish_folder` would refuse `out` before writing anything.
    """
    label = _label(out, option)
    path = Path(label).absolute()
    _check_out(label, path)
    if not force and (foreign := _foreign_or_refuse(label, path)):
        _refuse_foreign(label, foreign)


def publish_folder(
    out: _PathLike,
    write: Callable[[Path], object],
    *,
    force: bool = False,
    version: str = "",
    option: str = "--out",
) -> Path:
    """Build a folder with `write` and put it at `out` atomically, losing no user file.

    The folder is built in a hidden sibling ``.{name}.new-{pid}-{random}``
    (locked with ``flock`` for the run), given a manifest and swapped in.
    On Linux the swap is one ``renameat2(RENAME_EXCHANGE)``: `out` holds
    the earlier folder or the new one, whole, at every instant. Where the
    exchange is unavailable, `out` is first renamed to
    ``.{name}.old-{pid}-{random}`` and the new folder renamed to `out`; a
    crash between those two renames leaves `out` missing for a moment, and
    the next run's self-healing renames the earlier folder back.

    Every run first heals what crashed runs left beside `out`: a sibling
    ``.{name}.new-*`` or ``.{name}.old-*`` whose process is gone and whose
    lock is free is removed; but if `out` is missing, the newest such
    ``.old-*`` is renamed back to `out` and the other ones are kept.

    Parameters
    ----------
    out : str or PathLike
        The folder to write, as the user gave it.
    write : callable
        ``write(folder)`` writes the files into the (empty) `pathlib.Path`
        `folder`; it may create sub-folders.
    force : bool, optional
        Replace `out` even if it holds files the workbench did not write.
        Those (and files the user edited, at paths the new run does not
        write) are carried into the new folder unchanged (hard links, or
        copies); the workbench's new files replace what is at their paths.
    version : str, optional
        Recorded in the manifest (the workbench's version).
    option : str, optional
        The command-line option that named `out`, for messages (``--out``).

    Returns
    -------
    pathlib.Path
        `out`.

    Raises
    ------
    OutputError
        If `out` names ``.`` or ``..``, is a symbolic link, a file, the
        working folder or one holding it, cannot be read, its parent is
        missing or not writable, or (without `force`) it holds files the
        workbench did not write; nothing is changed then. Also if files were
        added to the earlier folder in the instant of the swap and cannot
        be moved into the new one: the earlier folder is then kept, visible,
        as ``{name}.earlier-{random}`` beside `out`.
    """
    label = _label(out, option)
    path = Path(label).absolute()
    _check_out(label, path)
    _heal(path)
    _check_out(label, path)
    if not force and (foreign := _foreign_or_refuse(label, path)):
        _refuse_foreign(label, foreign)
    kept = _build_and_swap(label, path, write, force, version)
    if kept is not None:
        raise OutputError(
            f"{label.shown}: the new folder is in place, but files were added to "
            f"the earlier one during the run; it is kept in {kept}"
        )
    return Path(out)


def _build_and_swap(
    label: _Label, path: Path, write: Callable[[Path], object], force: bool, version: str
) -> Path | None:
    """Build the new folder in a locked staging sibling and swap it in at `path`.

    Returns None, or where the earlier folder was kept (`_publish`); the
    staging folder is removed unless it is that one.
    """
    staging = _make_staging(label, path)
    lock, kept = _hold(staging), None
    try:
        write(staging)
        _finish_staging(label, staging, path, force, version)
        kept = _publish(label, staging, path, force)
    except OSError as error:
        raise _output_error(label, error, "cannot write the folder") from None
    finally:
        if lock is not None:
            os.close(lock)
        if kept != staging:
            shutil.rmtree(staging, ignore_errors=True)  # the earlier folder after an exchange
    return kept


def _hold(staging: Path) -> int | None:
    """Lock the new `staging` folder for the run (None where flock is not supported)."""
    try:
        return _lock(staging, blocking=True)
    except OSError:  # e.g. NFS without flock: the pid in the name still protects it
        return None
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


def _make_staging(label: _Label, path: Path) -> Path:
    """A new hidden, empty sibling ``.{name}.new-{pid}-{random}`` of `path`."""
    try:
        return Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.new-{os.getpid()}-"))
    except OSError as error:
        raise OutputError(
            f"{label.shown}: cannot write in {path.parent}: {_reason(error)}"
        ) from None


def _publish(label: _Label, staging: Path, path: Path, force: bool) -> Path | None:
    """Swap `staging` in, then retire the earlier folder.

    Returns None, or where the earlier folder was kept because files added
    to it during the swap could not be moved into the new one.
    """
    try:
        retired = _swap(label, staging, path)
    except FileExistsError:
        raise OutputError(
            f"{label.shown}: appeared during the run; look at it, then run again"
        ) from None
    if retired is None:
        return None
    if not _rescue(label, retired, path, force):
        return _keep_earlier(retired, path)
    shutil.rmtree(retired, ignore_errors=True)
    return None


def _output_error(label: _Label, error: OSError, what: str) -> OutputError:
    """`error` as an OutputError (unchanged if it is one already)."""
    if isinstance(error, OutputError):
        return error
    where = f" ({error.filename})" if error.filename else ""
    return OutputError(f"{label.shown}: {what}{where}: {_reason(error)}")


# ---------------------------------------------------------------- adding files


def _safe_relative(name: object) -> str | None:
    """`name` normalised if it is a safe relative posix path, else None."""
    if not isinstance(name, str) or not name or "\x00" in name or name.startswith("/"):
        return None
    parts = PurePosixPath(name).parts
    if not parts or ".." in parts:
        return None
    return "/".join(parts)


def _check_files(label: _Label, files: Mapping[str, object]) -> dict[str, bytes]:
    """{relative path: bytes} with every name checked; OutputError on a bad one."""
    checked: dict[str, bytes] = {}
    for name, data in files.items():
        rel = _safe_relative(name)
        if rel is None or rel == MANIFEST:
            raise OutputError(
                f"{label.shown}: cannot write {name!r}: expected a relative path "
                f"inside the folder (no '..', not absolute, not {MANIFEST})"
            )
        if not isinstance(data, (bytes, bytearray, memoryview)):
            raise ArgumentTypeError(f"files[{name!r}]: expected bytes, got {type(data).__name__}")
        if rel in checked:
            raise OutputError(f"{label.shown}: {name!r} is given twice")
        checked[rel] = bytes(data)
    if clash := sorted(set(checked) & _ancestors(checked)):
        raise OutputError(f"{label.shown}: {clash[0]!r} is given both as a file and as a folder")
    return checked


def _check_target(label: _Label, folder: Path, rel: str) -> str:
    """'new' or 'taken' for writing `rel`; OutputError on a folder or link in the way."""
    parts = rel.split("/")
    for depth in range(1, len(parts) + 1):
        sub = "/".join(parts[:depth])
        try:
            info = os.lstat(folder / sub)
        except FileNotFoundError:
            return "new"
        except OSError as error:
            raise OutputError(f"{label.shown}: cannot check {sub}: {_reason(error)}") from None
        last = depth == len(parts)
        if stat.S_ISLNK(info.st_mode):
            raise OutputError(
                f"{label.shown}: {sub} is a symbolic link; move it away or choose another folder"
            )
        if last and not stat.S_ISREG(info.st_mode):
            raise OutputError(
                f"{label.shown}: {sub} exists and is not a file; move it away "
                "or choose another folder"
            )
        if not last and not stat.S_ISDIR(info.st_mode):
            raise OutputError(
                f"{label.shown}: {sub} is not a folder; move it away or choose another folder"
            )
    return "taken"


def _conflicts(
    label: _Label,
    folder: Path,
    files: Mapping[str, bytes],
    entries: Mapping[str, _Entry] | None,
    force: bool,
) -> dict[str, str]:
    """{path: 'new' or 'taken'}; refuses links, folders and (unless force) the user's files."""
    states: dict[str, str] = {}
    taken: list[str] = []
    for rel in [*files, MANIFEST]:
        states[rel] = _check_target(label, folder, rel)
        if states[rel] == "taken":
            owned = (
                entries is not None
                if rel == MANIFEST
                else _is_owned(folder / rel, (entries or {}).get(rel))
            )
            if not owned:
                taken.append(rel)
    if taken and not force:
        raise _refusal(label, "would overwrite", taken, "overwrite {them}")
    return states


def _make_folders(folder: Path, rels: Iterable[str], created: list[Path]) -> None:
    """Create `folder` (with parents) and the sub-folders `rels` need, noting them in `created`."""
    needed = {folder, *folder.parents}
    needed.update(folder / parent for rel in rels for parent in PurePosixPath(rel).parents)
    for directory in sorted(needed, key=lambda path: len(path.parts)):
        if not os.path.lexists(directory):
            os.mkdir(directory)
            created.append(directory)


def _temporary(target: Path, data: bytes, mode: int) -> str:
    """Write `data` to a new temporary file beside `target`; returns its path."""
    fd, name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            os.fchmod(handle.fileno(), mode)
            handle.write(data)
    except BaseException:
        os.unlink(name)
        raise
    return name


def write_files(
    out: _PathLike,
    files: Mapping[str, bytes | bytearray | memoryview],
    *,
    force: bool = False,
    version: str = "",
) -> list[Path]:
    """Write `files` into the folder `out`, overwriting only the workbench's files.

    The folder may hold unrelated files; they are left alone. Each file is
    written to a temporary file beside its target first, and only once all
    are written are they renamed into place (so a failure while writing
    changes nothing); the folder's manifest is updated last.

    Parameters
    ----------
    out : str or PathLike
        The folder; created, with its parents, if missing.
    files : mapping of str to bytes
        Posix paths relative to `out` (no ``..``, not absolute, not
        `MANIFEST`) and their contents.
    force : bool, optional
        Overwrite files at those paths even if the workbench did not write
        them (or they were edited since).
    version : str, optional
        Recorded in the manifest.

    Returns
    -------
    list of pathlib.Path
        The written files, in the order of `files`.

    Raises
    ------
    OutputError
        If a path is unsafe, a target is a folder or a symbolic link,
        (without `force`) a target is a file the workbench did not write,
        or the files cannot be written. Nothing is written then.
    """
    label = _label(out)
    folder = Path(label)
    files = _check_files(label, files)
    info: os.stat_result | None
    try:
        info = os.stat(folder)
    except FileNotFoundError:
        info = None
    except OSError as error:
        raise OutputError(f"{label.shown}: cannot read it: {_reason(error)}") from None
    if info is not None and not stat.S_ISDIR(info.st_mode):
        raise OutputError(f"{label.shown}: exists and is not a folder; choose another name")
    entries = _read_manifest(folder) if info is not None else {}
    states = _conflicts(label, folder, files, entries, force)
    try:
        temporaries = _prepare(folder, files, entries or {}, version)
        _rename_all(temporaries, states)
    except FileExistsError as error:
        raise OutputError(
            f"{label.shown}: {error.filename} appeared during the run; look at it, then run again"
        ) from None
    except OSError as error:
        raise _output_error(label, error, "cannot write") from None
    return [folder / rel for rel in files]


def _prepare(
    folder: Path, files: Mapping[str, bytes], entries: Mapping[str, _Entry], version: str
) -> list[tuple[Path, Path, str]]:
    """Write every file, and the merged manifest, to temporaries beside their targets.

    Returns ``[(temporary, target, rel), ...]``, the manifest last.

    On any failure (or interrupt) the temporaries and the folders created
    for them are removed again.
    """
    created: list[Path] = []
    temporaries: list[tuple[str, str]] = []
    mode = _file_mode()
    merged = dict(entries)
    try:
        _make_folders(folder, files, created)
        for rel, data in files.items():
            temporaries.append((_temporary(folder / rel, data, mode), rel))
            merged[rel] = {"size": len(data), "sha256": hashlib.sha256(data).hexdigest()}
        manifest = _manifest_bytes(merged, version)
        temporaries.append((_temporary(folder / MANIFEST, manifest, mode), MANIFEST))
    except BaseException:
        _discard(name for name, _rel in temporaries)
        for directory in reversed(created):
            try:
                os.rmdir(directory)
            except OSError:
                pass
        raise
    return [(Path(name), folder / rel, rel) for name, rel in temporaries]


def _rename_all(temporaries: list[tuple[Path, Path, str]], states: Mapping[str, str]) -> None:
    """Rename the temporaries into place; a path that was free must still be."""
    done = 0
    try:
        for name, target, rel in temporaries:
            if states[rel] == "new":
                _rename_new(name, target)
            else:
                os.replace(name, target)
            done += 1
    finally:
        _discard(name for name, _target, _rel in temporaries[done:])


def _discard(names: Iterable[_PathLike]) -> None:
    for name in names:
        Path(name).unlink(missing_ok=True)
